// Interval arithmetic in double precision, rounded outward for real
// (fesetround for + - * / sqrt; libm results widened by 2 ulps, since libm
// is faithful but not correctly rounded in directed modes). The parser folds
// constants with it, codegen bounds constants with it, and the CPU reference
// evaluates formulas with it (cpu/evaluate.h).
// The same domain rules as the GPU library (shaders/lib/interval.glsl): an op
// applied partly outside its domain is evaluated on the part inside; wholly
// outside gives the empty interval.
#pragma once
#include <cfenv>
#include <limits>

#include "ops/ops.h"

namespace beamcast {

struct Interval {
  double lo = 0.0, hi = 0.0;
  static Interval empty() {
    return {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  }
  static Interval point(double v) { return {v, v}; }
  bool is_empty() const { return !(lo <= hi); }
  bool contains(double v) const { return lo <= v && v <= hi; }
};

namespace iv {

// An evaluation runs with the rounding mode set upward once (RoundUpward, at
// each entry point), and a lower bound is the negated upper bound of the
// negated operation: down(a + b) = -((-a) + (-b)), down(a * b) = -((-a) * b),
// down(a / b) = -((-a) / b). One mode switch per evaluation instead of two
// per operation keeps the reference fast enough for the renderer.
struct RoundUpward {
  RoundUpward() {
    std::fesetround(FE_UPWARD);
    asm volatile("" ::: "memory");
  }
  ~RoundUpward() {
    asm volatile("" ::: "memory");
    std::fesetround(FE_TONEAREST);
  }
};

// One op with outward rounding; sets the rounding mode itself.
Interval apply(Op op, Interval a, Interval b, int n);
// The same, for a caller that holds a RoundUpward for a whole evaluation.
Interval apply_upward(Op op, Interval a, Interval b, int n);

}  // namespace iv
}  // namespace beamcast
