// Point op library: p_NAME(...) evaluates an op of engine/ops/ops.h at a
// float point (the sign-change refinement of a hit). Outside an op's domain
// the result is NaN, which the caller treats as "no sign information".
// Same section format as interval.glsl.

//@section common
#define P_NAN uintBitsToFloat(0x7fc00000u)

//@section neg
float p_neg(float a) { return -a; }
//@section add
float p_add(float a, float b) { return a + b; }
//@section sub
float p_sub(float a, float b) { return a - b; }
//@section mul
float p_mul(float a, float b) { return a * b; }
//@section div
float p_div(float a, float b) { return a / b; }
//@section powi
float p_powi(float a, int n) {
  float r = 1.0;
  for (int i = 0; i < abs(n); ++i) r *= a;
  return n < 0 ? 1.0 / r : r;
}
// n = 0 or |n| > 64, by repeated squaring (the generated evaluators call
// these loops unrolled: engine/codegen/powers.h).
float p_powi_large(float a, int n) {
  float r = 1.0;
  for (int m = abs(n); m > 0; m >>= 1) {
    if ((m & 1) == 1) r *= a;
    a *= a;
  }
  return n < 0 ? 1.0 / r : r;
}
//@section pow
float p_pow(float a, float b) { return a > 0.0 ? pow(a, b) : P_NAN; }
//@section sqrt
float p_sqrt(float a) { return a >= 0.0 ? sqrt(a) : P_NAN; }
//@section exp
float p_exp(float a) { return exp(a); }
//@section log
float p_log(float a) { return a > 0.0 ? log(a) : P_NAN; }
//@section sin
float p_sin(float a) { return sin(a); }
//@section cos
float p_cos(float a) { return cos(a); }
//@section tan
float p_tan(float a) { return tan(a); }
//@section atan
float p_atan(float a) { return atan(a); }
//@section abs
float p_abs(float a) { return abs(a); }
//@section min
float p_min(float a, float b) { return min(a, b); }
//@section max
float p_max(float a, float b) { return max(a, b); }
