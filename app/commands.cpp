// The commands of `beamcast` (docs/spec.md §2 "Command line").
#include "app/commands.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "app/args.h"
#include "cpu/evaluate.h"
#include "eval/device_eval.h"
#include "expr/vm.h"
#include "image/image_io.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace beamcast::app {

std::unique_ptr<vk::Context> open_device(const std::string& device, bool validate) {
  vk::ContextOptions o;
  o.validate = validate;
  o.device = device;
  try {
    return std::make_unique<vk::Context>(o);
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::Usage || device.empty()) throw;
    throw Error(ErrorKind::Usage, "--device: " + std::string(e.what()));
  }
}

static std::unique_ptr<vk::Context> open_device(const Args& a) {
  return open_device(a.get("--device").value_or(""), a.has("--validate"));
}


// --- render's outputs (docs/spec.md §7 "Outputs and caches") ----------------

// Where one scene's outputs go: the image always, the EXR and the
// statistics when asked for.
struct RenderOutputs {
  std::string png;
  std::optional<std::string> exr, stats;
};

// One scene's outputs: -o, --exr and --stats name files (one scene only);
// --out-dir, --exr-dir and --stats-dir name folders that get NAME.png,
// NAME.exr and NAME.json (NAME: the scene file's name, "default" without one).
static RenderOutputs render_outputs(const Args& a, const std::string& name) {
  auto in = [&](const char* dir_flag, const std::string& ext) -> std::optional<std::string> {
    if (auto d = a.get(dir_flag)) return (std::filesystem::path(*d) / (name + ext)).string();
    return std::nullopt;
  };
  RenderOutputs o;
  o.png = a.get("-o").value_or(in("--out-dir", ".png").value_or("out/" + name + ".png"));
  o.exr = a.get("--exr") ? a.get("--exr") : in("--exr-dir", ".exr");
  o.stats = a.get("--stats") ? a.get("--stats") : in("--stats-dir", ".json");
  return o;
}

// The outputs' paths, each checked before the render, each named by its
// flag in messages, and none of them the scene file.
static void check_render_outputs(const Args& a, const RenderOutputs& o, const std::string& scene_file) {
  auto named = [&](const char* file_flag, const char* dir_flag, const char* otherwise) -> std::string {
    return a.get(file_flag) ? file_flag : a.get(dir_flag) ? dir_flag : otherwise;
  };
  std::vector<std::pair<std::string, std::string>> outs{{named("-o", "--out-dir", "the image"), o.png}};
  if (o.exr) outs.emplace_back(named("--exr", "--exr-dir", "the EXR"), *o.exr);
  if (o.stats) outs.emplace_back(named("--stats", "--stats-dir", "the statistics"), *o.stats);
  for (const auto& [flag, path] : outs) check_output_path(path);
  std::vector<std::pair<std::string, std::string>> ins;
  if (!scene_file.empty()) ins.emplace_back("the scene file", scene_file);
  check_distinct_files(outs, ins);
}

// All of them staged, then renamed together: a failure (a full disk while
// writing the EXR) replaces none of them.
static void write_render_outputs(const RenderOutputs& o, const RenderResult& r) {
  OutputFiles files;
  files.stage(o.png, encode_color_image(r.frame, o.png));
  if (o.exr) files.stage(*o.exr, encode_exr(r.frame));
  if (o.stats) files.stage(*o.stats, to_json(r.stats));
  files.commit();
}

const char* const kRenderUsage =
    "usage: beamcast render [SCENE] [-o out.png] [--exr out.exr] [--stats out.json]\n"
    "                       [--width N] [--height N] [--bpp 1|4] [--expr F | --model M.vm]\n"
    "                       [--method beam|ray|sample|analytic] [quality knobs]\n"
    "                       [--widen fast|exact] [--form affine|mean-value] [--device NAME|INDEX] [--validate]\n"
    "       beamcast render SCENE|FOLDER ... [--out-dir DIR] [--exr-dir DIR] [--stats-dir DIR] [the flags above]\n"
    "  --out-dir, --exr-dir, --stats-dir  NAME.png, NAME.exr, NAME.json per scene (NAME: its file's name);\n"
    "                   several scenes or a folder make a batch: a failed scene is reported, the rest go on\n"
    "  --form F         beam: the tight enclosure, the affine form (default) or the mean-value\n"
    "                   form\n"
    "  --help-knobs-markdown  the table of the knobs below in Markdown (the README's)\n"
    "quality knobs (each overrides the scene's [render] key of the same name, - as _):\n";

std::string knob_flags_usage() {
  std::string s;
  for (const KnobInfo& k : kKnobs)
    if (!k.flag.empty()) s += (s.empty() ? "[" : " [") + std::string(k.flag) + " " + std::string(k.metavar) + "]";
  return s;
}

// Renders one scene into its outputs and says what it wrote.
static void render_and_write(const vk::Context& ctx, const RenderCommandLine& cl, const Scene& scene,
                             const RenderOutputs& out) {
  RenderOptions ro = render_options(scene);
  ro.widen_exact = cl.widen_exact;
  ro.affine = cl.affine;
  for (const std::string& w : formula_warnings(scene)) std::cerr << "beamcast: warning: " << w << "\n";
  Renderer renderer(ctx, scene, ro);
  RenderResult r = renderer.render(scene);
  write_render_outputs(out, r);
  const RenderStats& s = r.stats;
  double px = static_cast<double>(s.width) * s.height;
  std::printf("wrote %s (%dx%d, %d beam%s/pixel, method %s) on %s\n", out.png.c_str(), s.width, s.height,
              s.beams_per_pixel, s.beams_per_pixel > 1 ? "s" : "", s.method.c_str(), s.device.c_str());
  std::printf("  device %.2f ms, wall %.2f ms, compile %.1f ms%s, warm-up %.1f ms\n", s.device_ms, s.wall_ms,
              s.compile_ms, s.spirv_from_cache ? " (SPIR-V from cache)" : "", s.warmup_ms);
  std::printf("  %.1f interval + %.1f point evaluations per pixel, %llu undecided\n", s.interval_evals / px,
              s.point_evals / px, static_cast<unsigned long long>(s.undecided));
  std::fflush(stdout);
}

// A batch (docs/spec.md §2): one Vulkan context for every scene; a scene
// that fails (its file, its formula, its outputs, its render) is reported
// with its file and the batch goes on, as one bad file in a folder of
// scenes should not cost the others; the exit status is then the first
// failure's, after a summary naming every failed scene. A context that
// cannot be made fails them all at once.
static int render_batch(const RenderCommandLine& cl) {
  const Args& a = cl.args;
  const std::unique_ptr<vk::Context> device = open_device(a);
  vk::Context& ctx = *device;
  std::vector<std::string> failed;
  int status = 0;
  for (const std::string& file : cl.batch) {
    try {
      const Scene scene = render_scene(a.with_positional({file}));
      const RenderOutputs out = render_outputs(a, scene_output_name(file));
      check_render_outputs(a, out, file);
      render_and_write(ctx, cl, scene, out);
      ctx.check_validation();
    } catch (const Error& e) {
      // Named once: most messages already start with the scene's file.
      const std::string what = e.what();
      std::cerr << "beamcast: " << (what.rfind(file, 0) == 0 ? "" : file + ": ")
                << (e.kind() == ErrorKind::Parse ? "formula error: " : "") << what << "\n";
      if (!status) status = e.exit_code();
      failed.push_back(file);
      ctx.clear_validation();  // the next scene's messages are its own
    } catch (const std::exception& e) {
      std::cerr << "beamcast: " << file << ": internal error: " << e.what() << "\n";
      if (!status) status = static_cast<int>(ErrorKind::Internal);
      failed.push_back(file);
    }
  }
  if (!failed.empty()) {
    std::string names;
    for (const std::string& f : failed) names += (names.empty() ? "" : ", ") + f;
    std::cerr << "beamcast: " << failed.size() << " of " << cl.batch.size() << " scenes failed: " << names << "\n";
  }
  return status;
}

int cmd_render(int argc, char** argv) {
  RenderCommandLine cl = parse_render_command_line(argc, argv);
  const Args& a = cl.args;
  if (cl.help == RenderCommandLine::Help::Usage) {
    std::fputs(kRenderUsage, stdout);
    std::fputs(knobs_help().c_str(), stdout);
    return 0;
  }
  if (cl.help == RenderCommandLine::Help::KnobsMarkdown) {
    std::fputs(knobs_markdown().c_str(), stdout);
    return 0;
  }
  if (!cl.batch.empty()) return render_batch(cl);
  const std::string name = a.positional().empty() ? "default" : scene_output_name(a.positional()[0]);
  const RenderOutputs out = render_outputs(a, name);
  check_render_outputs(a, out, a.positional().empty() ? "" : a.positional()[0]);  // an unwritable output fails before the render, not after it
  Expr checked = parse(cl.scene.formula, cl.scene.params);  // formula errors before any Vulkan work
  (void)checked;
  const std::unique_ptr<vk::Context> device = open_device(a);
  vk::Context& ctx = *device;
  render_and_write(ctx, cl, cl.scene, out);
  ctx.check_validation();
  return 0;
}

int cmd_eval(int argc, char** argv) {
  const EvalCommandLine cl = parse_eval_command_line(argc, argv);
  const Args& a = cl.args;
  const std::array<double, 6>& v = cl.box;
  Expr e = cl.model.empty() ? parse(cl.formula) : read_tape(read_tape_file(cl.model), cl.model).expr;
  if (cl.cpu) {
    Interval r = eval_interval(e, {v[0], v[1]}, {v[2], v[3]}, {v[4], v[5]});
    if (r.is_empty()) std::printf("empty\n");
    else std::printf("[%.17g, %.17g]\n", r.lo, r.hi);
    return 0;
  }
  const std::unique_ptr<vk::Context> device = open_device(a);
  vk::Context& ctx = *device;
  DeviceEvaluator ev(ctx, e, Evaluator::Interval);
  // Each bound is a float already (parse_eval_command_line).
  auto fl = [&](int i) { return static_cast<float>(v[i]); };
  glm::vec2 r = ev.intervals({Box{{fl(0), fl(2), fl(4)}, {fl(1), fl(3), fl(5)}}})[0];
  if (!(r.x <= r.y)) std::printf("empty\n");
  else std::printf("[%.9g, %.9g]\n", static_cast<double>(r.x), static_cast<double>(r.y));
  ctx.check_validation();
  return 0;
}

int cmd_devices(int argc, char** argv) {
  Args a(argc, argv, 2, {}, {});
  if (!a.positional().empty()) throw Error(ErrorKind::Usage, "devices takes no arguments, got '" + a.positional()[0] + "'");
  auto devs = vk::Context::list_devices();
  if (devs.empty()) {
    std::printf("no Vulkan devices (install mesa-vulkan-drivers for the software device, lavapipe)\n");
    return static_cast<int>(ErrorKind::Vulkan);
  }
  for (const auto& d : devs)
    std::printf("%u: %s (%s, Vulkan %s, %s)%s%s\n", d.index, d.name.c_str(), d.type.c_str(), d.api_version.c_str(),
                d.driver.c_str(), d.usable ? "" : " unusable: ", d.why_not.c_str());
  return 0;
}

}  // namespace beamcast::app
