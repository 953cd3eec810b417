// The generated affine evaluator (AF bc_f_affine(AF X, AF Y, AF Z),
// shaders/lib/affine.glsl): one library call per node.
#pragma once
#include <string>
#include <vector>

#include "expr/expr.h"

namespace beamcast::codegen {

std::string generate_affine_evaluator(const Expr& e);
// Sections of the affine library the generated code calls beyond those
// named after its ops (a negative power's reciprocal, a large power's hull).
std::vector<std::string> affine_extra_sections(const Expr& e);

}  // namespace beamcast::codegen
