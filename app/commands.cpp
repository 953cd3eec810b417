// The commands of `beamcast` (docs/spec.md §2 "Command line").
#include "app/commands.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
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

static vk::ContextOptions context_options(const Args& a) {
  vk::ContextOptions o;
  o.validate = a.has("--validate");
  o.device = a.get("--device").value_or("");
  return o;
}


// --- render's outputs (docs/spec.md §7 "Outputs and caches") ----------------

// Whether two output paths name one regular file (which would keep only the
// last output written to it); a stream such as /dev/null may take several.
static bool same_file(const std::string& x, const std::string& y) {
  std::error_code e1, e2;
  const std::filesystem::path px = std::filesystem::weakly_canonical(x, e1), py = std::filesystem::weakly_canonical(y, e2);
  if (e1 || e2 || px != py) return false;
  return !std::filesystem::exists(px, e1) || std::filesystem::is_regular_file(px, e1);
}

// The paths of -o, --exr and --stats, each checked before the render.
static void check_render_outputs(const Args& a, const std::string& png) {
  std::vector<std::pair<std::string, std::string>> outs{{"-o", png}};
  for (const char* flag : {"--exr", "--stats"})
    if (auto p = a.get(flag)) outs.emplace_back(flag, *p);
  for (size_t i = 0; i < outs.size(); ++i) {
    check_output_path(outs[i].second);
    for (size_t j = 0; j < i; ++j)
      if (same_file(outs[i].second, outs[j].second))
        throw Error(ErrorKind::Usage, outs[j].first + " and " + outs[i].first + " name the same file " + outs[i].second);
  }
}

// All of them staged, then renamed together: a failure (a full disk while
// writing the EXR) replaces none of them.
static void write_render_outputs(const Args& a, const std::string& png, const RenderResult& r) {
  OutputFiles files;
  files.stage(png, encode_color_image(r.frame, png));
  if (auto exr = a.get("--exr")) files.stage(*exr, encode_exr(r.frame));
  if (auto st = a.get("--stats")) files.stage(*st, to_json(r.stats));
  files.commit();
}

const char* const kRenderUsage =
    "usage: beamcast render [SCENE] [-o out.png] [--exr out.exr] [--stats out.json]\n"
    "                       [--width N] [--height N] [--bpp 1|4] [--expr F | --model M.vm]\n"
    "                       [--method beam|ray|sample] [quality knobs]\n"
    "                       [--widen fast|exact] [--form affine|mean-value] [--device NAME|INDEX] [--validate]\n"
    "  --form F         beam: a polynomial's tight enclosure, its affine form (default) or the\n"
    "                   mean-value form that other formulas use\n"
    "  --help-knobs-markdown  the table of the knobs below in Markdown (the README's)\n"
    "quality knobs (each overrides the scene's [render] key of the same name, - as _):\n";

std::string knob_flags_usage() {
  std::string s;
  for (const KnobInfo& k : kKnobs)
    if (!k.flag.empty()) s += (s.empty() ? "[" : " [") + std::string(k.flag) + " " + std::string(k.metavar) + "]";
  return s;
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
  Scene& scene = cl.scene;
  RenderOptions ro = render_options(scene);
  ro.widen_exact = cl.widen_exact;
  ro.affine = cl.affine;

  std::string stem = a.positional().empty() ? "default" : std::filesystem::path(a.positional()[0]).stem().string();
  std::string png = a.get("-o").value_or("out/" + stem + ".png");
  check_render_outputs(a, png);  // an unwritable output fails before the render, not after it

  Expr checked = parse(scene.formula, scene.params);  // formula errors before any Vulkan work
  (void)checked;
  for (const std::string& w : formula_warnings(scene)) std::cerr << "beamcast: warning: " << w << "\n";
  vk::Context ctx(context_options(a));
  Renderer renderer(ctx, scene, ro);
  RenderResult r = renderer.render(scene);
  write_render_outputs(a, png, r);
  const RenderStats& s = r.stats;
  double px = static_cast<double>(s.width) * s.height;
  std::printf("wrote %s (%dx%d, %d beam%s/pixel, method %s) on %s\n", png.c_str(), s.width, s.height,
              s.beams_per_pixel, s.beams_per_pixel > 1 ? "s" : "", s.method.c_str(), s.device.c_str());
  std::printf("  device %.2f ms, wall %.2f ms, compile %.1f ms%s\n", s.device_ms, s.wall_ms, s.compile_ms,
              s.spirv_from_cache ? " (SPIR-V from cache)" : "");
  std::printf("  %.1f interval + %.1f point evaluations per pixel, %llu undecided\n", s.interval_evals / px,
              s.point_evals / px, static_cast<unsigned long long>(s.undecided));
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
  vk::Context ctx(context_options(a));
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
