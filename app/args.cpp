#include "app/args.h"

#include <cctype>
#include <cerrno>
#include <cfenv>
#include <cfloat>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <algorithm>
#include <filesystem>
#include <string_view>
#include <type_traits>

#include "scene/knobs.h"
#include "util/error.h"

namespace beamcast::app {

namespace {

// "-1.5" and ".5" are values or positional arguments, not options.
bool looks_like_option(const std::string& a) {
  return a.size() > 1 && a[0] == '-' && !std::isdigit(static_cast<unsigned char>(a[1])) && a[1] != '.';
}

// strtod and strtol skip leading blanks; a value is the whole argument.
bool starts_blank(const std::string& s) { return !s.empty() && std::isspace(static_cast<unsigned char>(s[0])); }

}  // namespace

Args::Args(int argc, char** argv, int first, const std::set<std::string>& flags,
           const std::set<std::string>& switches) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (!looks_like_option(a)) {
      positional_.push_back(a);
      continue;
    }
    std::string value;
    bool inline_value = false;
    if (auto eq = a.find('='); eq != std::string::npos) {
      value = a.substr(eq + 1);
      a = a.substr(0, eq);
      inline_value = true;
    }
    if (switches.count(a)) {
      if (inline_value) throw Error(ErrorKind::Usage, "option " + a + " takes no value, got '" + value + "'");
      switches_.insert(a);
    } else if (flags.count(a)) {
      if (!inline_value) {
        if (i + 1 >= argc) throw Error(ErrorKind::Usage, "option " + a + " needs a value");
        value = argv[++i];
        // `-o --exr x.exr`: the value was forgotten, not a file called --exr.
        const std::string next = value.substr(0, value.find('='));
        if (looks_like_option(value) && (flags.count(next) || switches.count(next)))
          throw Error(ErrorKind::Usage, "option " + a + " needs a value, got the option " + next);
      }
      if (value.empty()) throw Error(ErrorKind::Usage, "option " + a + " needs a value, got an empty one");
      values_[a] = value;
    } else {
      throw Error(ErrorKind::Usage, "unknown option " + a);
    }
  }
}

std::optional<std::string> Args::get(const std::string& flag) const {
  auto it = values_.find(flag);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

int Args::get_int(const std::string& flag, int fallback, int lo, int hi) const {
  auto v = get(flag);
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(v->c_str(), &end, 10);
  if (end == v->c_str() || *end != '\0' || starts_blank(*v))
    throw Error(ErrorKind::Usage, "option " + flag + " expects an integer, got '" + *v + "'");
  if (errno == ERANGE || n < lo || n > hi)
    throw Error(ErrorKind::Usage, flag + " must be from " + std::to_string(lo) + " to " + std::to_string(hi) +
                                      ", got " + *v);
  return static_cast<int>(n);
}

double Args::get_number(const std::string& flag, double fallback) const {
  auto v = get(flag);
  return v ? parse_number(*v, flag) : fallback;
}

namespace {

// Whether two paths name one regular file (which would keep only the last
// output written to it); a stream such as /dev/null may take several. A
// relative path is made absolute first: weakly_canonical leaves a path none
// of whose folders exists as it is ("a.png" against "./a.png").
bool same_file(const std::string& x, const std::string& y) {
  std::error_code e1, e2;
  const std::filesystem::path px = std::filesystem::weakly_canonical(std::filesystem::absolute(x, e1), e1),
                              py = std::filesystem::weakly_canonical(std::filesystem::absolute(y, e2), e2);
  if (e1 || e2 || px != py) return false;
  return !std::filesystem::exists(px, e1) || std::filesystem::is_regular_file(px, e1);
}

}  // namespace

void check_distinct_files(const std::vector<std::pair<std::string, std::string>>& outputs,
                          const std::vector<std::pair<std::string, std::string>>& inputs) {
  for (size_t i = 0; i < outputs.size(); ++i) {
    for (size_t j = 0; j < i; ++j)
      if (same_file(outputs[i].second, outputs[j].second))
        throw Error(ErrorKind::Usage, outputs[j].first + " and " + outputs[i].first + " name the same file " +
                                          outputs[i].second);
    for (const auto& [what, path] : inputs)
      if (same_file(outputs[i].second, path))
        throw Error(ErrorKind::Usage, outputs[i].first + " " + outputs[i].second + " is " + what +
                                          ": it would be replaced");
  }
}

double parse_number(const std::string& s, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || starts_blank(s) || !std::isfinite(v))
    throw Error(ErrorKind::Usage, what + ": '" + s + "' is not a finite number");
  return v;
}

double outward_bound(const std::string& text, bool lower, bool to_float, const std::string& what) {
  parse_number(text, what);  // the syntax, and a value nearest to it that is finite
  // glibc's strtod rounds in the current rounding mode, so the double is on
  // the outer side of the decimal.
  const int mode = std::fegetround();
  std::fesetround(lower ? FE_DOWNWARD : FE_UPWARD);
  const double d = std::strtod(text.c_str(), nullptr);
  std::fesetround(mode);
  const char* precision = to_float ? "a float (the device evaluates boxes of floats)" : "a double";
  const std::string beyond = what + ": " + text + " is beyond the range of " + precision;
  if (!std::isfinite(d)) throw Error(ErrorKind::Usage, beyond);
  if (!to_float) return d;
  // Out of float's range the conversion is undefined: the outer side is
  // either float's largest value or nothing.
  if (d > FLT_MAX) {
    if (lower) return FLT_MAX;
    throw Error(ErrorKind::Usage, beyond);
  }
  if (d < -FLT_MAX) {
    if (!lower) return -FLT_MAX;
    throw Error(ErrorKind::Usage, beyond);
  }
  float f = static_cast<float>(d);
  if (lower && static_cast<double>(f) > d) f = std::nextafter(f, -INFINITY);
  if (!lower && static_cast<double>(f) < d) f = std::nextafter(f, INFINITY);
  return f;
}

Scene scene_from_args(const Args& a, const char* command, const SceneLoader& load, const TapeReader& read_model) {
  if (a.positional().size() > 1)
    throw Error(ErrorKind::Usage, std::string(command) + " takes at most one scene file, got '" +
                                      a.positional()[1] + "' too");
  Scene scene = a.positional().empty() ? default_scene() : load(a.positional()[0]);
  const auto f = a.get("--expr"), m = a.get("--model");
  if (f && m) throw Error(ErrorKind::Usage, "--expr and --model are exclusive: each replaces the scene's surface");
  if (f) {
    scene.formula = *f;
    scene.model.clear();
    scene.model_formula.clear();
  }
  if (m) set_model(scene, *m, "", "--model: ", read_model);
  scene.image.width = a.get_int("--width", scene.image.width, 1, kMaxImageSide);
  scene.image.height = a.get_int("--height", scene.image.height, 1, kMaxImageSide);
  if (a.get("--bpp")) {
    scene.image.beams_per_pixel = a.get_int("--bpp", 1);
    if (scene.image.beams_per_pixel != 1 && scene.image.beams_per_pixel != 4)
      throw Error(ErrorKind::Usage, "--bpp must be 1 or 4, got " + std::to_string(scene.image.beams_per_pixel));
  }
  return scene;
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

std::set<std::string> render_flags() {
  std::set<std::string> flags{"-o",       "--exr",  "--stats", "--width", "--height", "--bpp",
                              "--method", "--expr", "--model", "--widen", "--form", "--device",
                              "--out-dir", "--exr-dir", "--stats-dir"};
  for (const KnobInfo& k : kKnobs)
    if (!k.flag.empty()) flags.insert(std::string(k.flag));
  return flags;
}

}  // namespace

RenderCommandLine parse_render_command_line(int argc, char** argv, const SceneLoader& load,
                                            const TapeReader& read_model) {
  RenderCommandLine c{Args(argc, argv, 2, render_flags(), {"--validate", "--help", "-h", "--help-knobs-markdown"})};
  const Args& a = c.args;
  if (a.has("--help") || a.has("-h")) {
    c.help = RenderCommandLine::Help::Usage;
    return c;
  }
  if (a.has("--help-knobs-markdown")) {
    c.help = RenderCommandLine::Help::KnobsMarkdown;
    return c;
  }
  // Several scenes, or a folder: a batch. Its scenes are read in turn by
  // the command; a flag that names one output file cannot serve them all.
  const std::vector<std::string>& pos = a.positional();
  std::error_code ec;
  if (pos.size() > 1 || (pos.size() == 1 && std::filesystem::is_directory(pos[0], ec))) {
    for (const char* flag : {"-o", "--exr", "--stats"})
      if (a.get(flag))
        throw Error(ErrorKind::Usage,
                    std::string(flag) + " names one file, but " +
                        (pos.size() == 1 ? pos[0] + " is a folder, a batch of scenes" : std::string("a batch renders several scenes")) +
                        ": use --out-dir, --exr-dir and --stats-dir");
    c.batch = expand_scene_inputs(pos);
    // The flags once, on the built-in scene: a bad flag is one usage error
    // before any scene is read, not a failure of every scene in turn.
    (void)render_scene(a.with_positional({}), load, read_model);
  } else {
    c.scene = render_scene(a, load, read_model);
  }
  if (a.get("-o") && a.get("--out-dir")) throw Error(ErrorKind::Usage, "-o and --out-dir both name the image's place");
  if (a.get("--exr") && a.get("--exr-dir")) throw Error(ErrorKind::Usage, "--exr and --exr-dir both name the EXR's place");
  if (a.get("--stats") && a.get("--stats-dir"))
    throw Error(ErrorKind::Usage, "--stats and --stats-dir both name the statistics' place");
  const std::string widen = a.get("--widen").value_or("fast");
  if (widen != "fast" && widen != "exact")
    throw Error(ErrorKind::Usage, "--widen expects fast or exact, got '" + widen + "'");
  c.widen_exact = widen == "exact";
  const std::string form = a.get("--form").value_or("affine");
  if (form != "affine" && form != "mean-value")
    throw Error(ErrorKind::Usage, "--form expects affine or mean-value, got '" + form + "'");
  c.affine = form == "affine";
  return c;
}

Scene render_scene(const Args& a, const SceneLoader& load, const TapeReader& read_model) {
  Scene scene = scene_from_args(a, "render", load, read_model);
  // Flags override the scene's [render] keys, each checked as it is read.
  RenderSettings& rs = scene.render;
  if (auto m = a.get("--method")) {
    try {
      rs.method = method_by_name(*m);
    } catch (const Error& e) {
      throw Error(ErrorKind::Usage, "--method: " + std::string(e.what()));
    }
  }
  apply_knob_flags(a, rs);
  validate_scene(scene);
  return scene;
}

std::string scene_output_name(const std::string& scene_file) {
  return std::filesystem::path(scene_file).stem().string();
}

std::vector<std::string> expand_scene_inputs(const std::vector<std::string>& inputs) {
  std::vector<std::string> files;
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (!std::filesystem::is_directory(in, ec)) {
      files.push_back(in);  // a missing file fails as that scene's error, in its turn
      continue;
    }
    std::vector<std::string> found;
    for (const auto& entry : std::filesystem::directory_iterator(in, ec))
      if (entry.path().extension() == ".toml" && !entry.is_directory(ec)) found.push_back(entry.path().string());
    if (ec) throw Error(ErrorKind::Usage, "cannot list the folder " + in + ": " + ec.message());
    if (found.empty()) throw Error(ErrorKind::Usage, "the folder " + in + " holds no scene (*.toml)");
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  std::map<std::string, std::string> by_name;
  for (const std::string& f : files) {
    auto [it, fresh] = by_name.emplace(scene_output_name(f), f);
    if (!fresh)
      throw Error(ErrorKind::Usage, "the scenes " + it->second + " and " + f + " share the name '" + it->first +
                                        "', so their outputs would clash; render them in separate batches");
  }
  return files;
}

EvalCommandLine parse_eval_command_line(int argc, char** argv) {
  EvalCommandLine c{Args(argc, argv, 2, {"--expr", "--model", "--box", "--device"}, {"--cpu", "--validate"})};
  const Args& a = c.args;
  if (!a.positional().empty())
    throw Error(ErrorKind::Usage, "eval takes no positional arguments, got '" + a.positional()[0] + "'");
  auto f = a.get("--expr");
  auto m = a.get("--model");
  auto box = a.get("--box");
  if (f && m) throw Error(ErrorKind::Usage, "--expr and --model are exclusive: eval takes one surface");
  if ((!f && !m) || !box)
    throw Error(ErrorKind::Usage, "eval needs --expr F (or --model M.vm) and --box x0,x1,y0,y1,z0,z1");
  if (f) c.formula = *f;
  if (m) c.model = *m;
  c.cpu = a.has("--cpu");
  std::vector<std::string> items;
  for (size_t start = 0;;) {
    const size_t comma = box->find(',', start);
    items.push_back(box->substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (items.size() != 6)
    throw Error(ErrorKind::Usage, "--box takes exactly 6 numbers, got " + std::to_string(items.size()));
  const char* names[] = {"x0", "x1", "y0", "y1", "z0", "z1"};
  for (int i = 0; i < 6; ++i)
    c.box[i] = outward_bound(items[i], i % 2 == 0, !c.cpu, std::string("--box ") + names[i]);
  for (int i = 0; i < 3; ++i)
    if (!(c.box[2 * i] <= c.box[2 * i + 1]))
      throw Error(ErrorKind::Usage, std::string("--box: ") + names[2 * i] + " > " + names[2 * i + 1]);
  return c;
}

ReferenceCommandLine parse_reference_command_line(int argc, char** argv, const SceneLoader& load,
                                                  const TapeReader& read_model) {
  ReferenceCommandLine c{Args(argc, argv, 2,
                              {"-o", "--rays", "--width", "--height", "--bpp", "--expr", "--model", "--threads"},
                              {"--no-cache"})};
  const Args& a = c.args;
  c.scene = scene_from_args(a, "reference", load, read_model);
  validate_scene(c.scene);
  if (a.get("--rays")) c.rays_per_side = a.get_int("--rays", 0, 1, kMaxRaysPerSide);
  c.threads = a.get_int("--threads", 0, 0, kMaxThreads);
  return c;
}

}  // namespace beamcast::app
