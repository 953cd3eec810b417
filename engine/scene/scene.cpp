// Scene files (docs/spec.md §2 "Scene file"): TOML via toml++, strict about
// tables, keys, types and array lengths; every message names the file and the
// full key (`scene.toml: camera.fovy: expected a number, got a string`).
#include "scene/scene.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "expr/expr.h"
#include "interval/interval.h"
#include "util/error.h"

namespace beamcast {
namespace {

using Vec3 = std::array<double, 3>;

std::string fmt(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& what) {
  throw Error(ErrorKind::Scene, source + ": " + key + ": " + what);
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::none: return "nothing";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
  }
  return "an unknown value";
}

std::string join(const std::vector<std::string_view>& names) {
  std::string s;
  for (auto n : names) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

// Typed access to TOML nodes; every failure names the source and the full key.
class Reader {
 public:
  explicit Reader(const std::string& source) : src_(source) {}

  double number(const toml::node& n, const std::string& key) const {
    if (auto i = n.as_integer()) return static_cast<double>(i->get());
    if (auto f = n.as_floating_point()) return f->get();
    fail(src_, key, "expected a number, got " + type_name(n));
  }

  // An integer; a float with an integral value (512.0) is accepted too.
  int integer(const toml::node& n, const std::string& key) const {
    int64_t v = 0;
    if (auto i = n.as_integer()) {
      v = i->get();
    } else if (auto f = n.as_floating_point()) {
      const double d = f->get();
      if (!(std::fabs(d) < 1e18) || d != std::trunc(d)) fail(src_, key, "expected an integer, got " + fmt(d));
      v = static_cast<int64_t>(d);
    } else {
      fail(src_, key, "expected an integer, got " + type_name(n));
    }
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      fail(src_, key, "value " + std::to_string(v) + " is out of range");
    return static_cast<int>(v);
  }

  bool boolean(const toml::node& n, const std::string& key) const {
    if (auto b = n.as_boolean()) return b->get();
    fail(src_, key, "expected a boolean, got " + type_name(n));
  }

  // A knob's value as RenderSettings holds it (KnobSetting).
  template <class S>
  S setting(const toml::node& n, const std::string& key) const {
    if constexpr (std::is_same_v<S, bool>) return boolean(n, key);
    else if constexpr (std::is_same_v<S, int>) return integer(n, key);
    else return number(n, key);
  }

  std::string string(const toml::node& n, const std::string& key) const {
    if (auto s = n.as_string()) return s->get();
    fail(src_, key, "expected a string, got " + type_name(n));
  }

  template <size_t N>
  std::array<double, N> numbers(const toml::node& n, const std::string& key) const {
    const std::string want = "expected an array of " + std::to_string(N) + " numbers";
    auto a = n.as_array();
    if (!a) fail(src_, key, want + ", got " + type_name(n));
    if (a->size() != N) fail(src_, key, want + ", got " + std::to_string(a->size()) + " elements");
    std::array<double, N> out{};
    for (size_t i = 0; i < N; ++i) out[i] = number(*a->get(i), key + "[" + std::to_string(i) + "]");
    return out;
  }

  using Handler = std::function<void(const toml::node&, const std::string& key)>;

  // Calls the handler of each key of `t` (named `prefix`); a key without a
  // handler is an error.
  void each(const toml::node& n, const std::string& prefix,
            const std::vector<std::pair<std::string_view, Handler>>& handlers) const {
    auto t = n.as_table();
    if (!t) fail(src_, prefix, "expected a table, got " + type_name(n));
    for (auto&& [k, v] : *t) {
      const std::string key = prefix + "." + std::string(k.str());
      const Handler* h = nullptr;
      std::vector<std::string_view> names;
      for (auto& [name, handler] : handlers) {
        names.push_back(name);
        if (name == k.str()) h = &handler;
      }
      if (!h) fail(src_, key, "unknown key (expected one of " + join(names) + ")");
      (*h)(v, key);
    }
  }

 private:
  const std::string& src_;
};

bool is_identifier(const std::string& s) {
  auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (s.empty() || !alpha(s[0])) return false;
  for (char c : s)
    if (!alpha(c) && !(c >= '0' && c <= '9')) return false;
  return true;
}

bool is_reserved(const std::string& s) {
  static const char* const kReserved[] = {"x",   "y",   "z",   "pi",  "e",    "sqrt", "exp",
                                          "log", "sin", "cos", "tan", "atan", "abs",  "min",
                                          "max", "pow"};
  for (const char* r : kReserved)
    if (s == r) return true;
  return false;
}

template <size_t N>
bool all_finite(const std::array<double, N>& a) {
  for (double v : a)
    if (!std::isfinite(v)) return false;
  return true;
}

template <size_t N>
std::string show(const std::array<double, N>& a) {
  std::string s = "[";
  for (size_t i = 0; i < N; ++i) s += (i ? ", " : "") + fmt(a[i]);
  return s + "]";
}

// Every number of the scene reaches the device as a float. Positions,
// sizes and colours stay within kMaxSceneMagnitude, float's range (3.4e38)
// with room for the differences and quotients of the ray setup (box minus
// eye over a direction component); parameters, which only enter the
// formula's interval arithmetic, within float's range itself.
template <size_t N>
void check_magnitude(const std::string& src, const std::string& key, const std::array<double, N>& a,
                     double limit = kMaxSceneMagnitude) {
  for (double v : a)
    if (!(std::fabs(v) <= limit))
      fail(src, key,
           (N == 1 ? fmt(v) : show(a)) + " is too large for the device's float arithmetic (each number at most " +
               fmt(limit) + " in magnitude)");
}
void check_magnitude(const std::string& src, const std::string& key, double v, double limit = kMaxSceneMagnitude) {
  check_magnitude<1>(src, key, std::array<double, 1>{v}, limit);
}

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double norm(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// The one range check of every knob (scene/knobs.h), blaming the key.
template <class S>
void check_knob(const std::optional<S>& v, Knob knob, const std::string& src) {
  if (!v) return;
  const KnobInfo& k = knob_info(knob);
  const std::string problem = knob_problem(k, static_cast<double>(*v));
  if (!problem.empty()) fail(src, "render." + std::string(k.key.empty() ? k.name : k.key), problem);
}

void validate_render(const RenderSettings& rs, const std::string& src) {
#define BC_KNOB(name, ...) check_knob(rs.name, Knob::name, src);
#include "scene/knobs.def"
#undef BC_KNOB
}

// surface.model is relative to the scene file's folder.
std::string model_path(const std::string& source, const std::string& m) {
  const std::filesystem::path p(m);
  if (p.is_absolute()) return m;
  return (std::filesystem::path(source).parent_path() / p).lexically_normal().string();
}

}  // namespace

Scene parse_scene(const std::string& toml_text, const std::string& source, const TapeReader& read_tape) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw Error(ErrorKind::Scene, source + ":" + std::to_string(b.line) + ":" +
                                      std::to_string(b.column) + ": " + std::string(e.description()));
  }

  Scene s;
  s.source = source;
  bool have_f = false, have_model = false;
  const Reader r(source);
  Camera& c = s.camera;

  for (auto&& [k, v] : root) {
    const std::string key(k.str());
    if (key == "surface") {
      r.each(v, key, {{"f", [&](auto& n, auto& kk) {
                        s.formula = r.string(n, kk);
                        have_f = true;
                      }},
                      {"model", [&](auto& n, auto& kk) {
                         const std::string m = r.string(n, kk);
                         if (m.empty()) fail(source, kk, "is empty (expected the path of a .vm tape)");
                         s.model = model_path(source, m);
                         have_model = true;
                       }},
                      {"bounds", [&](auto& n, auto& kk) { s.bounds = r.numbers<6>(n, kk); }}});
    } else if (key == "params") {
      auto t = v.as_table();
      if (!t) fail(source, key, "expected a table, got " + type_name(v));
      for (auto&& [pk, pv] : *t) {
        const std::string name(pk.str());
        s.params[name] = r.number(pv, key + "." + name);
      }
    } else if (key == "camera") {
      r.each(v, key,
             {{"eye", [&](auto& n, auto& kk) { c.eye = r.numbers<3>(n, kk); }},
              {"target", [&](auto& n, auto& kk) { c.target = r.numbers<3>(n, kk); }},
              {"up", [&](auto& n, auto& kk) { c.up = r.numbers<3>(n, kk); }},
              {"fovy", [&](auto& n, auto& kk) { c.fovy_deg = r.number(n, kk); }},
              {"projection",
               [&](auto& n, auto& kk) {
                 const std::string p = r.string(n, kk);
                 if (p == "perspective") c.projection = Projection::Perspective;
                 else if (p == "orthographic") c.projection = Projection::Orthographic;
                 else fail(source, kk, "unknown projection \"" + p + "\" (expected \"perspective\" or \"orthographic\")");
               }},
              {"height", [&](auto& n, auto& kk) { c.height = r.number(n, kk); }},
              {"near", [&](auto& n, auto& kk) { c.near = r.number(n, kk); }}});
    } else if (key == "image") {
      r.each(v, key,
             {{"width", [&](auto& n, auto& kk) { s.image.width = r.integer(n, kk); }},
              {"height", [&](auto& n, auto& kk) { s.image.height = r.integer(n, kk); }},
              {"beams_per_pixel", [&](auto& n, auto& kk) { s.image.beams_per_pixel = r.integer(n, kk); }}});
    } else if (key == "shading") {
      r.each(v, key,
             {{"color", [&](auto& n, auto& kk) { s.shading.color = r.numbers<3>(n, kk); }},
              {"background", [&](auto& n, auto& kk) { s.shading.background = r.numbers<3>(n, kk); }},
              {"light", [&](auto& n, auto& kk) { s.shading.light = r.numbers<3>(n, kk); }}});
    } else if (key == "render") {
      RenderSettings& rs = s.render;
      std::vector<std::pair<std::string_view, Reader::Handler>> handlers{
          {"method", [&](auto& n, auto& kk) {
             try {
               rs.method = method_by_name(r.string(n, kk));
             } catch (const Error& e) {
               if (e.kind() != ErrorKind::Usage) throw;
               fail(source, kk, e.what());
             }
           }}};
      // Each knob with a key, read as its type (integers accept 512.0).
#define BC_KNOB(name, owner, type, def, lo, hi, rule, methods, flag, metavar, key_, help)                \
  if (!std::string_view(key_).empty())                                                                    \
    handlers.emplace_back(key_, [&](auto& n, auto& kk) { rs.name = r.setting<KnobSetting<type>>(n, kk); });
#include "scene/knobs.def"
#undef BC_KNOB
      r.each(v, key, handlers);
    } else {
      fail(source, key,
           std::string(v.is_table() ? "unknown table" : "unknown key") +
               " (expected one of the tables surface, params, camera, image, shading, render)");
    }
  }
  if (!have_f && !have_model)
    fail(source, "surface.f", "missing (a scene needs a formula, surface.f, or a model, surface.model)");
  if (have_model) {
    if (have_f && s.formula.find_first_not_of(" \t\r\n") == std::string::npos)
      fail(source, "surface.f", "is empty (with surface.model, leave it out for the model alone)");
    const std::string path = s.model, f = have_f ? s.formula : "";
    s.formula.clear();
    validate_scene(s);
    set_model(s, path, f, source + ": surface.model: ", read_tape);
    return s;
  }
  validate_scene(s);
  check_formula(s, "surface.f");
  return s;
}

void check_formula(const Scene& s, const std::string& key) {
  try {
    check_float_constants(parse(s.formula, s.params));
  } catch (const ParseError& e) {
    throw ParseError(shown_formula(s.formula), e.column(), s.source + ": " + key + ": " + e.reason());
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::Parse) throw;
    throw Error(ErrorKind::Parse, s.source + ": " + key + ": " + e.what());
  }
}

namespace {
// The largest magnitude F's double enclosure reaches over the scene box,
// from a 4 x 4 x 4 split of the box (splitting tightens the enclosure of
// formulas with cancellation); +inf where any part is unbounded, -1 where
// F is undefined on every part.
double max_magnitude(const Expr& e, const std::array<double, 6>& b) {
  constexpr int kSplit = 4;
  auto part = [&](int axis, int k) {
    const double lo = b[2 * axis], hi = b[2 * axis + 1], w = (hi - lo) / kSplit;
    return Interval{std::fmin(lo + k * w, hi), k == kSplit - 1 ? hi : std::fmin(lo + (k + 1) * w, hi)};
  };
  std::vector<Interval> v(e.nodes.size());
  double m = -1.0;
  iv::RoundUpward up;
  for (int c = 0; c < kSplit * kSplit * kSplit; ++c) {
    const Interval box[3] = {part(0, c % kSplit), part(1, c / kSplit % kSplit), part(2, c / (kSplit * kSplit))};
    bool empty = false;
    for (size_t i = 0; i < e.nodes.size() && !empty; ++i) {
      const Node& n = e.nodes[i];
      switch (n.op) {
        case Op::Const: v[i] = {n.lo, n.hi}; break;
        case Op::Param: v[i] = {e.param_values[n.n], e.param_values[n.n]}; break;
        case Op::VarX: v[i] = box[0]; break;
        case Op::VarY: v[i] = box[1]; break;
        case Op::VarZ: v[i] = box[2]; break;
        default: v[i] = iv::apply_upward(n.op, v[n.a], n.b >= 0 ? v[n.b] : Interval{}, n.n); break;
      }
      empty = v[i].is_empty();
    }
    if (!empty) m = std::fmax(m, std::fmax(std::fabs(v[e.root].lo), std::fabs(v[e.root].hi)));
  }
  return m;
}
}  // namespace

std::vector<std::string> formula_warnings(const Scene& s) {
  std::vector<std::string> out;
  const Expr e = parse(s.formula, s.params);
  const double m = max_magnitude(e, s.bounds);
  if (m >= 0.0 && m < kMinFormulaScale) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3g", m);
    const std::string what = s.model.empty() ? "surface.f: the formula"
                             : s.model_formula.empty() ? "surface.model: the model " + s.model
                                                       : "surface.f: the formula over the model " + s.model;
    out.push_back(s.source + ": " + what + " is at most " + buf +
                  " in magnitude over surface.bounds, too close to float's smallest normal number (1.2e-38) "
                  "for the device's interval arithmetic, which would report surface everywhere; multiply it "
                  "by a large constant (the surface F = 0 stays the same)");
  }
  return out;
}

Scene load_scene(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(ErrorKind::Io, path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::Io, path + ": cannot open for reading: " + std::generic_category().message(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(ErrorKind::Io, path + ": read error");
  return parse_scene(text.str(), path);
}

Scene default_scene() {
  Scene s;
  s.formula = "(x^2 + y^2 + z^2 + R^2 - r^2)^2 - 4*R^2*(x^2 + y^2)";
  s.params = {{"R", 1.0}, {"r", 0.4}};
  s.bounds = {-1.5, 1.5, -1.5, 1.5, -0.5, 0.5};
  s.camera.eye = {0.0, -3.0, 2.0};
  s.camera.target = {0.0, 0.0, 0.0};
  s.camera.up = {0.0, 0.0, 1.0};
  s.camera.fovy_deg = 40.0;
  return s;
}

void validate_scene(const Scene& s) {
  const std::string& src = s.source;
  // (With a model the formula is the tape's, set after these checks.)
  if (s.model.empty() && s.formula.find_first_not_of(" \t\r\n") == std::string::npos)
    fail(src, "surface.f", "is empty");
  if (!s.model.empty() && s.params.count("model"))
    fail(src, "params.model", "\"model\" names the value of surface.model in surface.f");

  if (!all_finite(s.bounds)) fail(src, "surface.bounds", "must be finite numbers, got " + show(s.bounds));
  check_magnitude(src, "surface.bounds", s.bounds);
  static const char* const kAxis[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    const double lo = s.bounds[2 * i], hi = s.bounds[2 * i + 1];
    if (!(lo < hi))
      fail(src, "surface.bounds",
           std::string("empty box: ") + kAxis[i] + "min (" + fmt(lo) + ") must be less than " + kAxis[i] +
               "max (" + fmt(hi) + ")");
    if (!(static_cast<float>(lo) < static_cast<float>(hi)))
      fail(src, "surface.bounds",
           std::string("empty box in float: ") + kAxis[i] + "min (" + fmt(lo) + ") and " + kAxis[i] + "max (" +
               fmt(hi) + ") are the same float on the device");
  }

  for (const auto& [name, value] : s.params) {
    const std::string key = "params." + name;
    if (!is_identifier(name)) fail(src, key, "\"" + name + "\" is not a valid name (letters, digits, _)");
    if (is_reserved(name)) fail(src, key, "\"" + name + "\" is reserved (a variable, constant or function)");
    if (!std::isfinite(value)) fail(src, key, "must be a finite number, got " + fmt(value));
    check_magnitude(src, key, value, std::numeric_limits<float>::max());
  }

  const Camera& c = s.camera;
  for (auto [key, v] : {std::pair{"camera.eye", &c.eye}, {"camera.target", &c.target}, {"camera.up", &c.up}})
    if (!all_finite(*v)) fail(src, key, "must be finite numbers, got " + show(*v));
  // Magnitudes first: the tests below would overflow and blame the wrong key.
  for (auto [key, v] : {std::pair{"camera.eye", &c.eye}, {"camera.target", &c.target}, {"camera.up", &c.up}})
    check_magnitude(src, key, *v);
  const Vec3 dir = sub(c.target, c.eye);
  const double dist = norm(dir);
  if (dist == 0.0) fail(src, "camera.target", "equals camera.eye, so there is no view direction");
  const double up_len = norm(c.up);
  if (up_len == 0.0) fail(src, "camera.up", "must not be zero");
  if (norm(cross(dir, c.up)) <= 1e-9 * dist * up_len)
    fail(src, "camera.up", show(c.up) + " is parallel to the view direction");
  if (!(c.fovy_deg > 0.0 && c.fovy_deg < 180.0))
    fail(src, "camera.fovy", "must be in (0, 180) degrees, got " + fmt(c.fovy_deg));
  // The device takes tan(fovy/2) (perspective) or height/2 (orthographic)
  // as a float: it must not flush to 0.
  const float kMinNormal = std::numeric_limits<float>::min();
  if (!(static_cast<float>(std::tan(0.5 * c.fovy_deg * M_PI / 180.0)) >= kMinNormal))
    fail(src, "camera.fovy", fmt(c.fovy_deg) + " degrees is too small for the device's float arithmetic");
  if (!(c.height > 0.0 && std::isfinite(c.height)))
    fail(src, "camera.height", "must be a positive number, got " + fmt(c.height));
  check_magnitude(src, "camera.height", c.height);
  if (!(static_cast<float>(0.5 * c.height) >= kMinNormal))
    fail(src, "camera.height", fmt(c.height) + " is too small for the device's float arithmetic");
  if (!(c.near >= 0.0 && std::isfinite(c.near)))
    fail(src, "camera.near", "must be a finite number >= 0, got " + fmt(c.near));
  check_magnitude(src, "camera.near", c.near);

  const std::string range = "must be between 1 and " + std::to_string(kMaxImageSide) + ", got ";
  if (s.image.width < 1 || s.image.width > kMaxImageSide)
    fail(src, "image.width", range + std::to_string(s.image.width));
  if (s.image.height < 1 || s.image.height > kMaxImageSide)
    fail(src, "image.height", range + std::to_string(s.image.height));
  if (s.image.beams_per_pixel != 1 && s.image.beams_per_pixel != 4)
    fail(src, "image.beams_per_pixel", "must be 1 or 4, got " + std::to_string(s.image.beams_per_pixel));

  const Shading& sh = s.shading;
  for (auto [key, v] : {std::pair{"shading.color", &sh.color}, {"shading.background", &sh.background}}) {
    if (!all_finite(*v)) fail(src, key, "must be finite numbers, got " + show(*v));
    for (double x : *v)
      if (x < 0.0) fail(src, key, "components must be >= 0, got " + show(*v));
    check_magnitude(src, key, *v);
  }
  if (!all_finite(sh.light)) fail(src, "shading.light", "must be finite numbers, got " + show(sh.light));
  check_magnitude(src, "shading.light", sh.light);
  if (norm(sh.light) == 0.0) fail(src, "shading.light", "must not be zero");

  validate_render(s.render, src);
}

}  // namespace beamcast
