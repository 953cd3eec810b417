// The polynomial evaluator of the analytic method (glsl.h's
// Evaluator::Polynomial): F along a ray as a polynomial in the ray's
// parameter, one coefficient per degree.
#pragma once
#include <string>

#include "expr/expr.h"

namespace beamcast::codegen {

// void bc_f_poly(vec3 c, vec3 e, out float q[5]): F(c + s e) = sum q[k] s^k
// for a formula check_analytic (expr/degree.h) takes; throws Internal for
// any other.
std::string generate_polynomial_evaluator(const Expr& e);

}  // namespace beamcast::codegen
