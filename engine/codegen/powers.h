// Loop-free integer powers for the generated evaluators.
//
// The op libraries (shaders/lib/*.glsl) compute x^n with a loop over n
// (a chain of products up to 64, repeated squaring past it).
// n is a constant at every call site, so the driver inlines each call and
// unrolls its loop, but lavapipe's NIR passes cost far more per loop than
// per instruction, and the loops grow with the formula: a few hundred
// squares cost seconds of pipeline creation (docs/platform.md). So the
// generator calls one straight-line helper per power it uses instead, each
// the library function's own arithmetic in the same order (the same
// results), defined once in the shader (a guard per helper) ahead of the
// evaluator that first calls it. Loops also cost at run time: lavapipe
// ends a subgroup's loops after 65535 iterations in all (docs/spec.md §7),
// so generated code holds none, whatever the power.
#pragma once
#include <string>

namespace beamcast::codegen {

// The kinds of power the evaluators call (see shaders/lib/*.glsl).
enum class PowKind {
  Interval,   // i_powi(vec2 a, n): per-op rounded, any n (|n| <= kMaxIntPower)
  Deferred,   // u_powi(vec2 a, n), 1 <= n <= 64 (deferred rounding)
  DeferredP,  // u_pow(float v, n), 1 <= n <= 64 (the point bound's arithmetic)
  MagPow,     // u_mag_pow(float m, n), 1 <= n <= 64
  Point,      // p_powi(float a, n), 1 <= |n| <= 64; p_powi_large otherwise
  Gradient,   // g_powi(vec4 a, n), 1 <= |n| <= 64; g_powi_large otherwise
  Affine,     // af_powi(AF a, n), 0 <= n <= 64
};

// The call of the helper for `kind` and `n` on the GLSL expression `arg`;
// the helper's definition goes to `defs` (once per shader: guarded).
std::string pow_call(PowKind kind, int n, const std::string& arg, std::string& defs);

}  // namespace beamcast::codegen
