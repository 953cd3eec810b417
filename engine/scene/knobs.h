// The renderer's quality knobs, from the one table scene/knobs.def (as
// ops/ops.h is the one table of operations). Each row generates: a field of
// the renderer's options with its default (RenderOptions in render/renderer.h
// or BeamOptions in render/beam_options.h), an optional field of the scene's
// [render] table (RenderSettings in scene/scene.h) and its reader, a flag of
// `beamcast render` and its --help line, the range check that every way in
// goes through (flag, scene key, options set in code), the viewer's key of
// the knobs (viewer/surface_editor.h) and the README's table of knobs
// (knobs_markdown). Adding a knob is one row plus its use.
//
// The table sits with the scene, the lowest layer that reads knobs; the
// options structs above it expand the same rows into their fields.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>

namespace beamcast {

// The rendering methods (`--method`, render.method).
enum class Method {
  Beam,    // the beam caster (engine/render/beam.h)
  Ray,     // per-pixel interval bisection along the centre ray (shaders/ray/ray.comp)
  Sample,  // point sampling along the ray, root at a sign change (shaders/sample/sample.comp)
  Analytic,  // a quartic's first root along the ray, for polynomials of degree <= 4 (shaders/analytic/analytic.comp)
};
Method method_by_name(const std::string& name);  // throws Usage, naming the known methods
const char* method_name(Method m);

// Sets of methods, for the table's methods column.
inline constexpr unsigned kBeam = 1u << static_cast<int>(Method::Beam);
inline constexpr unsigned kRay = 1u << static_cast<int>(Method::Ray);
inline constexpr unsigned kSample = 1u << static_cast<int>(Method::Sample);
inline constexpr unsigned kAnalytic = 1u << static_cast<int>(Method::Analytic);

enum class Knob : uint8_t {
#define BC_KNOB(name, ...) name,
#include "scene/knobs.def"
#undef BC_KNOB
};

enum class KnobOwner : uint8_t { Render, Beam };
enum class KnobType : uint8_t { Int, Real, Bool };
enum class KnobRule : uint8_t { Range, Pow2 };

template <class T>
constexpr KnobType knob_type_of() {
  static_assert(std::is_arithmetic_v<T>, "a knob is an integer, a float or a bool");
  if constexpr (std::is_same_v<T, bool>) return KnobType::Bool;
  else if constexpr (std::is_integral_v<T>) return KnobType::Int;
  else return KnobType::Real;
}

// What a scene holds for a knob of type T: wide enough that a value out of
// range reaches the range check instead of wrapping.
template <class T>
using KnobSetting =
    std::conditional_t<std::is_same_v<T, bool>, bool, std::conditional_t<std::is_integral_v<T>, int, double>>;

// One row of the table. Every knob's value converts to double exactly (32-bit
// integers, float, double, bool), so one check serves them all.
struct KnobInfo {
  Knob knob;
  std::string_view name;
  KnobOwner owner;
  KnobType type;
  double def, lo, hi;  // def as the field holds it (a float knob's default rounded to float)
  KnobRule rule;
  unsigned methods;  // kBeam | kRay | kSample | kAnalytic
  std::string_view flag, metavar, key, help;  // flag and key "" where there is none
};

inline constexpr KnobInfo kKnobs[] = {
#define BC_KNOB(name, owner, type, def, lo, hi, rule, methods, flag, metavar, key, help)               \
  {Knob::name, #name, KnobOwner::owner, knob_type_of<type>(), static_cast<double>(static_cast<type>(def)), \
   static_cast<double>(lo), static_cast<double>(hi), KnobRule::rule, methods, flag, metavar, key, help},
#include "scene/knobs.def"
#undef BC_KNOB
};
inline constexpr int kKnobCount = sizeof(kKnobs) / sizeof(kKnobs[0]);

constexpr const KnobInfo& knob_info(Knob k) { return kKnobs[static_cast<int>(k)]; }

// Whether `v` is in the knob's range (and a power of two where it must be).
constexpr bool knob_in_range(const KnobInfo& k, double v) {
  if (!(v >= k.lo && v <= k.hi)) return false;  // NaN too
  if (k.rule != KnobRule::Pow2) return true;
  const auto u = static_cast<uint64_t>(v);
  return static_cast<double>(u) == v && u != 0 && (u & (u - 1)) == 0;
}

// The range check: "" when `v` is a valid value of the knob, else what is
// wrong ("must be between 2 and 65536, got 0"); the caller names where the
// value came from (a flag, a scene key, an options field).
std::string knob_problem(const KnobInfo& k, double v);
// `v` as the knob's type writes it, exactly (an integer, the shortest
// round-trip decimal, true/false).
std::string knob_text(const KnobInfo& k, double v);
// The methods a knob changes, "beam, ray, sample" in the order of Method.
std::string knob_methods(const KnobInfo& k);
// A knob with a flag or a scene key; the others are set in code.
constexpr bool knob_exposed(const KnobInfo& k) { return !k.flag.empty() || !k.key.empty(); }

// `beamcast render --help`'s lines for the knobs with a flag.
std::string knobs_help();
// The README's table of the exposed knobs (between its lines
// `<!-- knobs:begin -->` and `<!-- knobs:end -->`), one row each, ending in a
// newline; `beamcast render --help-knobs-markdown` prints it.
std::string knobs_markdown();

// Helpers for the options structs, which expand knobs.def with
//   #define BC_KNOB(name, owner, type, def, ...) BC_KNOB_FIELD_<Struct>_##owner(type, name, def)
// to declare the fields of the knobs they own, and reach any knob of a
// RenderOptions `o` as BC_KNOB_IN_##owner(o).name.
#define BC_KNOB_FIELD_Render_Render(type, name, def) type name = def;
#define BC_KNOB_FIELD_Render_Beam(type, name, def)
#define BC_KNOB_FIELD_Beam_Beam(type, name, def) type name = def;
#define BC_KNOB_FIELD_Beam_Render(type, name, def)
#define BC_KNOB_IN_Render(o) (o)
#define BC_KNOB_IN_Beam(o) (o).beam

namespace knobs_detail {
constexpr bool table_is_sound() {
  for (int i = 0; i < kKnobCount; ++i) {
    const KnobInfo& k = kKnobs[i];
    if (static_cast<int>(k.knob) != i || !(k.lo <= k.hi) || !knob_in_range(k, k.def)) return false;
    if (k.flag.empty() != k.metavar.empty()) return false;
    if (!k.flag.empty() && (k.flag.size() < 3 || k.flag.substr(0, 2) != "--")) return false;
    for (int j = 0; j < i; ++j)
      if ((!k.flag.empty() && kKnobs[j].flag == k.flag) || (!k.key.empty() && kKnobs[j].key == k.key)) return false;
  }
  return true;
}
}  // namespace knobs_detail
// Every default in its range, every flag and key unique, each flag with its metavar.
static_assert(knobs_detail::table_is_sound(), "scene/knobs.def: a row breaks the table's rules");

}  // namespace beamcast
