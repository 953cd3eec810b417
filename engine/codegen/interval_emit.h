// The generated interval evaluators (bc_f_interval, bc_f_interval_gradient),
// specialised at generation time: see interval_emit.cpp.
#pragma once
#include <string>

#include "expr/expr.h"

namespace beamcast::codegen {

// A GLSL expression for exactly the float f (GLSL has no hex floats: spell the bits).
std::string float_lit(float f);
// The largest float <= v and the smallest float >= v.
float float_down(double v);
float float_up(double v);
// A double interval's float middle and a float radius rounded up so that
// middle +- radius holds it: how the affine and point evaluators take a
// constant, written or a parameter slot's.
struct FloatMidRad {
  float mid, rad;
};
FloatMidRad float_mid_rad(double lo, double hi);

// bc_f_interval(X, Y, Z), or with `gradient` bc_f_interval_gradient(X, Y, Z).
std::string generate_interval_evaluator(const Expr& e, bool gradient);
// bc_f_point_bound(p): F's enclosure at the float point p (see glsl.h).
std::string generate_point_bound_evaluator(const Expr& e);

}  // namespace beamcast::codegen
