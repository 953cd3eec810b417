// The commands of `beamcast` (docs/spec.md §2 "Command line").
#include "app/commands.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>

#include "app/args.h"
#include "cpu/evaluate.h"
#include "eval/device_eval.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "util/error.h"

namespace beamcast::app {

static vk::ContextOptions context_options(const Args& a) {
  vk::ContextOptions o;
  o.validate = a.has("--validate");
  o.device = a.get("--device").value_or("");
  return o;
}

static double parse_number(const std::string& s, const std::string& what);

const char* const kRenderUsage =
    "usage: beamcast render [SCENE] [-o out.png] [--exr out.exr] [--stats out.json]\n"
    "                       [--width N] [--height N] [--bpp 1|4] [--expr F]\n"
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

namespace {

bool parse_bool(const std::string& s, const std::string& flag) {
  if (s == "true" || s == "on" || s == "1") return true;
  if (s == "false" || s == "off" || s == "0") return false;
  throw Error(ErrorKind::Usage, flag + ": expects true or false, got '" + s + "'");
}

// A knob's flag read as the scene holds the knob (KnobSetting), range checked
// here so that a bad value is blamed on the flag.
template <class S>
S knob_flag(const Args& a, Knob knob) {
  const KnobInfo& k = knob_info(knob);
  const std::string flag(k.flag), text = *a.get(flag);
  S v{};
  if constexpr (std::is_same_v<S, bool>) v = parse_bool(text, flag);
  else if constexpr (std::is_same_v<S, int>) v = a.get_int(flag, 0);
  else v = parse_number(text, flag);
  const std::string problem = knob_problem(k, static_cast<double>(v));
  if (!problem.empty()) throw Error(ErrorKind::Usage, flag + ": " + problem);
  return v;
}

// Each knob flag given overrides the scene's key.
void apply_knob_flags(const Args& a, RenderSettings& rs) {
#define BC_KNOB(name, owner, type, def, lo, hi, rule, methods, flag, ...) \
  if (!std::string_view(flag).empty() && a.get(flag)) rs.name = knob_flag<KnobSetting<type>>(a, Knob::name);
#include "scene/knobs.def"
#undef BC_KNOB
}

}  // namespace

Scene scene_from_args(const Args& a, const char* command) {
  if (a.positional().size() > 1) throw Error(ErrorKind::Usage, std::string(command) + " takes at most one scene file");
  Scene scene = a.positional().empty() ? default_scene() : load_scene(a.positional()[0]);
  if (auto f = a.get("--expr")) scene.formula = *f;
  auto side = [&](const char* flag, int& v) {
    if (!a.get(flag)) return;
    v = a.get_int(flag, v);
    if (v < 1 || v > kMaxImageSide)
      throw Error(ErrorKind::Usage, std::string(flag) + " must be from 1 to " + std::to_string(kMaxImageSide) +
                                        ", got " + std::to_string(v));
  };
  side("--width", scene.image.width);
  side("--height", scene.image.height);
  if (a.get("--bpp")) {
    scene.image.beams_per_pixel = a.get_int("--bpp", 1);
    if (scene.image.beams_per_pixel != 1 && scene.image.beams_per_pixel != 4)
      throw Error(ErrorKind::Usage, "--bpp must be 1 or 4, got " + std::to_string(scene.image.beams_per_pixel));
  }
  return scene;
}

int cmd_render(int argc, char** argv) {
  std::set<std::string> flags{"-o",     "--exr",  "--stats", "--width", "--height", "--bpp",
                              "--method", "--expr", "--widen", "--form",  "--device"};
  for (const KnobInfo& k : kKnobs)
    if (!k.flag.empty()) flags.insert(std::string(k.flag));
  Args a(argc, argv, 2, flags, {"--validate", "--help", "-h", "--help-knobs-markdown"});
  if (a.has("--help") || a.has("-h")) {
    std::fputs(kRenderUsage, stdout);
    std::fputs(knobs_help().c_str(), stdout);
    return 0;
  }
  if (a.has("--help-knobs-markdown")) {
    std::fputs(knobs_markdown().c_str(), stdout);
    return 0;
  }
  Scene scene = scene_from_args(a, "render");
  // Flags override the scene's [render] keys, each checked as it is read.
  RenderSettings& rs = scene.render;
  if (auto m = a.get("--method")) rs.method = method_by_name(*m);
  apply_knob_flags(a, rs);
  validate_scene(scene);
  RenderOptions ro = render_options(scene);
  std::string widen = a.get("--widen").value_or("fast");
  if (widen != "fast" && widen != "exact") throw Error(ErrorKind::Usage, "--widen expects fast or exact");
  ro.widen_exact = widen == "exact";
  std::string form = a.get("--form").value_or("affine");
  if (form != "affine" && form != "mean-value") throw Error(ErrorKind::Usage, "--form expects affine or mean-value");
  ro.affine = form == "affine";

  std::string stem = a.positional().empty() ? "default" : std::filesystem::path(a.positional()[0]).stem().string();
  std::string png = a.get("-o").value_or("out/" + stem + ".png");

  Expr checked = parse(scene.formula, scene.params);  // formula errors before any Vulkan work
  (void)checked;
  for (const std::string& w : formula_warnings(scene)) std::cerr << "beamcast: warning: " << w << "\n";
  vk::Context ctx(context_options(a));
  Renderer renderer(ctx, scene, ro);
  RenderResult r = renderer.render(scene);
  write_color_image(r.frame, png);
  if (auto exr = a.get("--exr")) write_exr(r.frame, *exr);
  if (auto st = a.get("--stats")) {
    std::filesystem::path p(*st);
    std::error_code ec;
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
    if (ec) throw Error(ErrorKind::Io, *st + ": cannot create its folder: " + ec.message());
    std::ofstream out(*st);
    out << to_json(r.stats);
    if (!out) throw Error(ErrorKind::Io, *st + ": could not write the statistics");
  }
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

static double parse_number(const std::string& s, const std::string& what) {
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !std::isfinite(v))
    throw Error(ErrorKind::Usage, what + ": '" + s + "' is not a finite number");
  return v;
}

int cmd_eval(int argc, char** argv) {
  Args a(argc, argv, 2, {"--expr", "--box", "--device"}, {"--cpu", "--validate"});
  auto f = a.get("--expr");
  auto box = a.get("--box");
  if (!f || !box) throw Error(ErrorKind::Usage, "eval needs --expr F and --box x0,x1,y0,y1,z0,z1");
  std::vector<float> v;
  std::stringstream ss(*box);
  std::string item;
  const char* names[] = {"x0", "x1", "y0", "y1", "z0", "z1"};
  while (std::getline(ss, item, ',')) {
    if (v.size() >= 6) throw Error(ErrorKind::Usage, "--box takes exactly 6 numbers");
    double d = parse_number(item, std::string("--box ") + names[v.size()]);
    float fl = static_cast<float>(d);
    if (static_cast<double>(fl) != d || !std::isfinite(fl))
      throw Error(ErrorKind::Usage, std::string("--box ") + names[v.size()] + ": " + item +
                                        " is not exactly a float; the device evaluates boxes of floats");
    v.push_back(fl);
  }
  if (v.size() != 6) throw Error(ErrorKind::Usage, "--box takes exactly 6 numbers, got " + std::to_string(v.size()));
  for (int i = 0; i < 3; ++i)
    if (!(v[2 * i] <= v[2 * i + 1]))
      throw Error(ErrorKind::Usage, std::string("--box: ") + names[2 * i] + " > " + names[2 * i + 1]);
  Expr e = parse(*f);
  if (a.has("--cpu")) {
    Interval r = eval_interval(e, {v[0], v[1]}, {v[2], v[3]}, {v[4], v[5]});
    if (r.is_empty()) std::printf("empty\n");
    else std::printf("[%.17g, %.17g]\n", r.lo, r.hi);
    return 0;
  }
  vk::Context ctx(context_options(a));
  DeviceEvaluator ev(ctx, e, Evaluator::Interval);
  glm::vec2 r = ev.intervals({Box{{v[0], v[2], v[4]}, {v[1], v[3], v[5]}}})[0];
  if (!(r.x <= r.y)) std::printf("empty\n");
  else std::printf("[%.9g, %.9g]\n", static_cast<double>(r.x), static_cast<double>(r.y));
  ctx.check_validation();
  return 0;
}

int cmd_devices(int argc, char** argv) {
  Args a(argc, argv, 2, {}, {});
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
