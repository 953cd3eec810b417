// The CPU reference evaluators of a formula's DAG, in double precision:
//  - eval_interval: an enclosure of F over a box (interval/interval.h's ops,
//    rounded outward); an empty sub-expression makes F empty on the box.
//  - eval_point / eval_gradient: plain double evaluation (forward-mode
//    derivatives for the gradient), NaN where F is undefined.
#pragma once
#include "expr/expr.h"
#include "interval/interval.h"

namespace beamcast {

Interval eval_interval(const Expr& e, Interval x, Interval y, Interval z);
double eval_point(const Expr& e, double x, double y, double z);

struct Gradient {
  double v, dx, dy, dz;
};
Gradient eval_gradient(const Expr& e, double x, double y, double z);

}  // namespace beamcast
