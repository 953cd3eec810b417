// Gradient op library: g_NAME(...) on vec4 (value, d/dx, d/dy, d/dz), forward
// mode, for normals. Same section format as interval.glsl.

//@section common
vec4 g_chain(vec4 a, float v, float dv) { return vec4(v, a.yzw * dv); }

//@section neg
vec4 g_neg(vec4 a) { return -a; }
//@section add
vec4 g_add(vec4 a, vec4 b) { return a + b; }
//@section sub
vec4 g_sub(vec4 a, vec4 b) { return a - b; }
//@section mul
vec4 g_mul(vec4 a, vec4 b) { return vec4(a.x * b.x, a.yzw * b.x + a.x * b.yzw); }
//@section div
vec4 g_div(vec4 a, vec4 b) {
  float q = a.x / b.x;
  return vec4(q, (a.yzw - q * b.yzw) / b.x);
}
//@section powi
vec4 g_powi(vec4 a, int n) {
  float r = 1.0;  // a^(|n|-1)
  for (int i = 1; i < abs(n); ++i) r *= a.x;
  if (n > 0) return g_chain(a, r * a.x, float(n) * r);
  float p = 1.0 / (r * a.x);  // a^n
  return g_chain(a, p, float(n) * p / a.x);
}
// n = 0 or |n| > 64, by repeated squaring: a^(|n|-1), then a^n (the
// generated evaluators call these loops unrolled: engine/codegen/powers.h).
vec4 g_powi_large(vec4 a, int n) {
  if (n == 0) return vec4(1.0, 0.0, 0.0, 0.0);
  float r = 1.0, sq = a.x;
  for (int m = abs(n) - 1; m > 0; m >>= 1) {
    if ((m & 1) == 1) r *= sq;
    sq *= sq;
  }
  if (n > 0) return g_chain(a, r * a.x, float(n) * r);
  float p = 1.0 / (r * a.x);  // a^n
  return g_chain(a, p, float(n) * p / a.x);
}
//@section pow
vec4 g_pow(vec4 a, vec4 b) {
  float p = a.x > 0.0 ? pow(a.x, b.x) : uintBitsToFloat(0x7fc00000u);
  return vec4(p, p * (b.yzw * log(a.x) + b.x * a.yzw / a.x));
}
//@section sqrt
vec4 g_sqrt(vec4 a) {
  float s = sqrt(a.x);
  return g_chain(a, s, 0.5 / s);
}
//@section exp
vec4 g_exp(vec4 a) {
  float e = exp(a.x);
  return g_chain(a, e, e);
}
//@section log
vec4 g_log(vec4 a) { return g_chain(a, log(a.x), 1.0 / a.x); }
//@section sin
vec4 g_sin(vec4 a) { return g_chain(a, sin(a.x), cos(a.x)); }
//@section cos
vec4 g_cos(vec4 a) { return g_chain(a, cos(a.x), -sin(a.x)); }
//@section tan
vec4 g_tan(vec4 a) {
  float t = tan(a.x);
  return g_chain(a, t, 1.0 + t * t);
}
//@section atan
vec4 g_atan(vec4 a) { return g_chain(a, atan(a.x), 1.0 / (1.0 + a.x * a.x)); }
//@section abs
vec4 g_abs(vec4 a) { return a.x < 0.0 ? -a : a; }
//@section min
vec4 g_min(vec4 a, vec4 b) { return a.x <= b.x ? a : b; }
//@section max
vec4 g_max(vec4 a, vec4 b) { return a.x >= b.x ? a : b; }
