// Code generation: Expr -> GLSL. Emits the evaluators of a formula that a
// pass asks for (enum Evaluator below, one each):
//   vec2  bc_f_interval(vec2 X, vec2 Y, vec2 Z)   enclosure over a box
//   float bc_f_point(vec3 p)                      value at a point
//   vec4  bc_f_gradient(vec3 p)                   (value, dF/dx, dF/dy, dF/dz)
//   IG    bc_f_interval_gradient(vec2 X, Y, Z)    value and gradient enclosures over a box
//                                                 (for the mean-value form, shaders/common/mvf.glsl)
//   vec2  bc_f_point_bound(vec3 p)                enclosure of F at a float point: for a
//                                                 polynomial the point's value in float and its
//                                                 a priori rounding error (far cheaper than an
//                                                 interval evaluation), else bc_f_interval on
//                                                 [p, p]; the mean-value form's centre value.
//                                                 Needs Interval listed before it.
//   AF    bc_f_affine(AF X, AF Y, AF Z)           the affine form of F (shaders/lib/affine.glsl,
//                                                 engine/codegen/affine_emit.cpp)
//   void  bc_f_poly(vec3 c, vec3 e, out float q[5]) F(c + s e) as a polynomial in s, for
//                                                 the formulas check_analytic() takes
//                                                 (codegen/poly_emit.h); needs Point listed
//   vec2  bc_f_interval_pruned(vec2 X, Y, Z, bool record)  the natural extension pruned by the
//                                                 choices of its min/max nodes (codegen/interval_emit.h);
//                                                 only for formulas with a min or max
// and assembles a compute shader from fragments: the version and defines, the
// shared header (shaders/common/types.h), the op library sections the formula
// uses (shaders/lib/*.glsl), the generated evaluators, and the pass's main.
#pragma once
#include <string>
#include <vector>

#include "expr/expr.h"

namespace beamcast {

enum class Evaluator { Interval, Point, Gradient, IntervalGradient, PointBound, Affine, Polynomial, IntervalPruned };

struct ShaderOptions {
  // BC_WIDEN_EXACT: every op widened to the exact next float; else polynomial
  // formulas defer their rounding to one widening of the result and the
  // other ops use the cheaper per-op widening (shaders/lib/interval.glsl).
  bool widen_exact = false;
  // Formulas take the affine form where the beam caster needs a tight
  // enclosure (its casts, shading's search: shaders/lib/affine.glsl);
  // false: the mean-value form.
  bool affine = true;
  std::vector<std::pair<std::string, std::string>> defines;
};

// The most DAG nodes a formula may have to be compiled for the device
// (docs/spec.md §7): past it the driver's compile time, which grows faster
// than linearly in an evaluator's size (docs/platform.md), runs to many
// minutes, so assemble_shader rejects the formula at once as a formula
// error (ErrorKind::Parse) naming its node count and this limit. The
// largest model of models/, the extruded Prospero text, has 7591.
inline constexpr size_t kMaxDeviceNodes = 8192;

// Throws that error for a formula of more than kMaxDeviceNodes nodes.
void check_device_nodes(const Expr& e);

// Whether the affine evaluator takes the formula (AF bc_f_affine(AF X, AF Y,
// AF Z), shaders/lib/affine.glsl): every op of the table has a rule.
bool affine_supported(const Expr& e);
// Whether it takes it with the polynomial rules alone (+, -, *, integer
// powers 0..64, constants: no range tests, no domains).
bool affine_polynomial(const Expr& e);

// The generated body of one evaluator (a GLSL function definition).
std::string generate_evaluator(const Expr& e, Evaluator which);

// A complete compute shader: `pass` is a path under shaders/ (e.g.
// "ray/ray.comp"); `evaluators` lists which evaluators (and library files)
// the pass calls.
std::string assemble_shader(const Expr& e, const std::string& pass, const std::vector<Evaluator>& evaluators,
                            const ShaderOptions& opts);

// The parameter buffer's contents for e at e.param_values (set kParamSet,
// binding kParamBindSlots of shaders/common/types.h): the header, then per
// slot of param_slots(e) its float (lo, hi, mid, radius). Throws
// slot_values' ParseError.
std::vector<float> param_buffer_data(const Expr& e);

// The library sections that `ops` need, in file order (exposed for tests).
std::string library_sections(const std::string& lib_text, const std::vector<std::string>& ops);
// The names of those sections (the closure of `ops` under "needs").
std::vector<std::string> library_closure(const std::string& lib_text, const std::vector<std::string>& ops);

}  // namespace beamcast
