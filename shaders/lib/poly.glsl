// Polynomial evaluator library (Evaluator::Polynomial, the analytic
// method): the generated bc_f_poly (engine/codegen/poly_emit.cpp) is
// straight-line float arithmetic on the coefficients, and takes the ops of
// its constant subexpressions from the point library (shaders/lib/point.glsl),
// which a pass that calls it lists too. Same section format as interval.glsl.

//@section common
