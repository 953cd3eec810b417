// The CPU reference evaluators, in double precision:
//  - eval_interval: an enclosure of F over a box, rounded outward for real
//    (fesetround for + - * / sqrt; libm results widened by 2 ulps, since libm
//    is faithful but not correctly rounded in directed modes).
//  - eval_point / eval_gradient: plain double evaluation (forward-mode
//    derivatives for the gradient), NaN where F is undefined.
// The same domain rules as the GPU library (shaders/lib/interval.glsl): an op
// applied partly outside its domain is evaluated on the part inside; wholly
// outside gives the empty interval, and then F is empty on the box.
#pragma once
#include <array>
#include <limits>

#include "expr/expr.h"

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

// Interval ops with outward rounding (exposed for tests and constant folding).
namespace iv {
Interval apply(Op op, Interval a, Interval b, int n);
}

Interval eval_interval(const Expr& e, Interval x, Interval y, Interval z);
double eval_point(const Expr& e, double x, double y, double z);

struct Gradient {
  double v, dx, dy, dz;
};
Gradient eval_gradient(const Expr& e, double x, double y, double z);

}  // namespace beamcast
