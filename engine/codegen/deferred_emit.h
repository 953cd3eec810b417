// Deferred rounding for polynomial formulas (see deferred_emit.cpp): the
// body of an interval evaluator that widens only its outputs, by an a priori
// error bound.
#pragma once
#include <string>

#include "expr/expr.h"

namespace beamcast::codegen {

// The deferred body of bc_f_interval (with `gradient`: of
// bc_f_interval_gradient; with `point`: of bc_f_point_bound) for the largest
// input bound T that keeps every magnitude bound below 2^100, or "" where
// deferred rounding does not apply (the formula has other ops, or T would be
// too small). The power helpers it calls are appended to `defs`.
std::string deferred_body(const Expr& e, bool gradient, bool point, std::string* defs);

struct Capture;
// The same body of bc_f_interval, filed per node into `cap` for the pruned
// evaluator (codegen/chain_rule.h); false where deferred_body gives "".
bool deferred_pruned_body(const Expr& e, Capture& cap);

}  // namespace beamcast::codegen
