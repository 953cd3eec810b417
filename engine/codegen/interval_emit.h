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

// The natural evaluator pruned by choices (docs/soundness.md, "Pruning"):
// per min/max node 2 bits, 1 the left side live, 2 the right, 3 both; the
// code only one side reaches runs in a block its bit guards, and the node
// takes the live side as it is. Globals bc_ch0.. hold the choices, 16 a
// word; bc_choices_all() makes every side live; bc_f_interval_pruned(X, Y,
// Z, record) evaluates F over the box with them, and with record set
// clears the bits of the sides it proves never win over the box (so
// choices recorded over a region hold on every box inside it); bc_ops
// counts the ops it evaluated. Empty text where F has no min or max.
struct PrunedEvaluator {
  std::string text;
  int choices = 0, words = 0;
  int ops = 0;  // the ops of one evaluation with every side live, as bc_ops counts them
};
PrunedEvaluator generate_pruned_interval_evaluator(const Expr& e);

}  // namespace beamcast::codegen
