// The total degree of a formula as a polynomial in x, y, z, for the
// analytic method (shaders/analytic/analytic.comp), which takes F along a
// ray as a polynomial in depth of degree at most kAnalyticMaxDegree.
#pragma once
#include <vector>

#include "expr/expr.h"

namespace beamcast {

// The highest degree the analytic method's root solver takes (a quartic:
// Loop and Blinn 2006).
inline constexpr int kAnalyticMaxDegree = 4;

// Per node, an upper bound on its total degree in x, y, z (a node with no
// variable below it is 0, whatever its op), or -1 where the node is not a
// polynomial: a function (sqrt, min, ...), a division or a real power of a
// non-constant, or a negative power of one. Sums take the larger degree,
// products the sum; degrees are capped at kMaxIntPower, so they never
// overflow.
std::vector<int> node_degrees(const Expr& e);

// Throws ParseError at the first node that puts the formula outside the
// analytic method: one that is not a polynomial (naming its op), or the
// first whose degree exceeds kAnalyticMaxDegree (naming the degree).
void check_analytic(const Expr& e);

// Whether check_analytic would pass (for the benchmark's choice of scenes).
bool analytic_supported(const Expr& e);

}  // namespace beamcast
