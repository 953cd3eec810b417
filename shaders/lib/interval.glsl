// Interval op library: i_NAME(...) for every op of engine/ops/ops.h.
//
// Theory (docs/spec.md §3). An interval is a vec2 (lo, hi). GLSL has no directed
// rounding, so every computed bound is moved outward by at least the op's
// error bound:
//  - add, sub, mul: correctly rounded in Vulkan, so one step suffices. Two
//    widenings exist (BC_WIDEN_EXACT picks): the exact next float (bit step),
//    or the cheaper v -/+ (|v|*2^-23 + FLT_MIN), which is at least one ulp of v.
//    By default (not BC_WIDEN_EXACT) formulas of +, -, *, integer powers and
//    constants (and of sqrt, exp, sin, cos, atan, abs, min, max, which stay
//    per-op) skip the per-op widening altogether: the generated evaluator
//    computes the end points in round-to-nearest (u_* below), tracks a bound
//    on every quantity's magnitude, and widens its result once by the a
//    priori rounding error that bound allows (engine/codegen/interval_emit.cpp),
//    which saves most of the per-op widenings' cost.
//  - div 2.5 ulp, sqrt (= 1/inversesqrt) ~4.5 ulp, exp 3+2|x| ulp, log 3 ulp or
//    2^-21 absolute on [0.5, 2], atan 4096 ulp: the Vulkan specification's
//    bounds ("Precision and Operation of SPIR-V Instructions"), each widened
//    by one more ulp for the rounding of the widening itself.
//  - sin, cos, tan: our own range reduction and polynomials (below), whose
//    bound holds on any device because they only use add and mul.
// The FLT_MIN absolute term keeps bounds sound where denormals are flushed.
// Invariants: lo < +inf, hi > -inf, never NaN (0*inf in a product is 0).
// Domain: an op on an argument partly outside its domain is evaluated on the
// part inside; wholly outside sets bc_empty, and F is then empty on the box
// (every node of F must be defined for F to be).
// File format: "//@section NAME [needs A B ...]" starts the fragment of op NAME;
// engine/codegen assembles only the sections a formula uses.

//@section common
#define IV_INF uintBitsToFloat(0x7f800000u)
#define IV_MAXF uintBitsToFloat(0x7f7fffffu)  // largest finite float
#define IV_MINN uintBitsToFloat(0x00800000u)  // FLT_MIN = 2^-126, smallest normal
#define IV_EPS uintBitsToFloat(0x34000000u)   // 2^-23: one ulp of 1
#define IV_EMPTY vec2(IV_INF, -IV_INF)
#define IV_ENTIRE vec2(-IV_INF, IV_INF)
bool bc_empty = false;

bool iv_is_empty(vec2 a) { return !(a.x <= a.y); }
// Sign tests by the bits, so a denormal keeps its sign where denormals are
// flushed: v >= 0 (+0, -0 or a positive number), v <= 0 (likewise).
bool iv_nonneg(float v) { uint b = floatBitsToUint(v); return (b >> 31) == 0u || (b & 0x7fffffffu) == 0u; }
bool iv_nonpos(float v) { uint b = floatBitsToUint(v); return (b >> 31) == 1u || (b & 0x7fffffffu) == 0u; }
bool iv_has_zero(vec2 a) { return a.x <= 0.0 && 0.0 <= a.y; }
float iv_mag(vec2 a) { return max(abs(a.x), abs(a.y)); }
// A float point of box T and of box B, given that they meet (both hold the
// point some bound is about): T's midpoint clamped into T (rounding and
// flushes aside it is in T) and then into B, which per axis keeps it in T.
vec3 iv_point_in(vec2 TX, vec2 TY, vec2 TZ, vec2 BX, vec2 BY, vec2 BZ) {
  vec3 lo = vec3(TX.x, TY.x, TZ.x), hi = vec3(TX.y, TY.y, TZ.y);
  vec3 m = clamp(0.5 * (lo + hi), lo, hi);
  return clamp(m, vec3(BX.x, BY.x, BZ.x), vec3(BX.y, BY.y, BZ.y));
}

// Move v down / up by `ulps` ulps of v plus `abs_err` (and FLT_MIN).
float dnw(float v, float ulps, float abs_err) {
  float r = v - (abs(v) * (ulps * IV_EPS) + (abs_err + IV_MINN));
  return v == IV_INF ? IV_MAXF : r;
}
float upw(float v, float ulps, float abs_err) {
  float r = v + (abs(v) * (ulps * IV_EPS) + (abs_err + IV_MINN));
  return v == -IV_INF ? -IV_MAXF : r;
}
// The half-width of v about m (its middle, in float): the larger of the two
// differences (each within half an ulp) moved up by an ulp and FLT_MIN, so
// [m - r, m + r] holds v. (The forms' symmetric offsets: cast.comp,
// affine.glsl.)
float iv_radius(vec2 v, float m) { return upw(max(m - v.x, v.y - m), 1.0, 0.0); }

#if BC_WIDEN_EXACT
// The next float below / above v; within FLT_MIN of 0 step to -/+FLT_MIN.
float dn(float v) {
  if (v == IV_INF) return IV_MAXF;
  if (v == -IV_INF) return v;
  if (abs(v) < IV_MINN) return -IV_MINN;
  int b = floatBitsToInt(v);
  return intBitsToFloat(v > 0.0 ? b - 1 : b + 1);
}
float up(float v) {
  if (v == -IV_INF) return -IV_MAXF;
  if (v == IV_INF) return v;
  if (abs(v) < IV_MINN) return IV_MINN;
  int b = floatBitsToInt(v);
  return intBitsToFloat(v > 0.0 ? b + 1 : b - 1);
}
#else
float dn(float v) { return dnw(v, 1.0, 0.0); }
float up(float v) { return upw(v, 1.0, 0.0); }
#endif

//@section neg
vec2 i_neg(vec2 a) { return vec2(-a.y, -a.x); }

//@section add
vec2 i_add(vec2 a, vec2 b) { return vec2(dn(a.x + b.x), up(a.y + b.y)); }

//@section sub
vec2 i_sub(vec2 a, vec2 b) { return vec2(dn(a.x - b.y), up(a.y - b.x)); }

//@section mul
// An end-point product; 0 * inf is 0 ([0,1] * [1,inf] = [0,inf]).
float iv_prod(float a, float b) {
  float p = a * b;
  return isnan(p) ? 0.0 : p;
}
vec2 i_mul(vec2 a, vec2 b) {
  float p0 = iv_prod(a.x, b.x), p1 = iv_prod(a.x, b.y);
  float p2 = iv_prod(a.y, b.x), p3 = iv_prod(a.y, b.y);
  return vec2(dn(min(min(p0, p1), min(p2, p3))), up(max(max(p0, p1), max(p2, p3))));
}
// Products with a constant c of known sign, which the code generator picks
// (engine/codegen/interval_emit.cpp): the end points pair up, so a float c
// takes 2 products and an interval c 4 and 2 comparisons, where i_mul takes
// 4, 6 and the NaN checks (c is finite and nonzero: no 0 * inf).
vec2 i_mul_pos(vec2 a, float c) { return vec2(dn(a.x * c), up(a.y * c)); }
vec2 i_mul_neg(vec2 a, float c) { return vec2(dn(a.y * c), up(a.x * c)); }
vec2 i_mul_pos(vec2 a, vec2 c) { return vec2(dn(min(a.x * c.x, a.x * c.y)), up(max(a.y * c.x, a.y * c.y))); }
vec2 i_mul_neg(vec2 a, vec2 c) { return vec2(dn(min(a.y * c.x, a.y * c.y)), up(max(a.x * c.x, a.x * c.y))); }
// A product with a float s of any sign (a point interval [s, s]): the same
// bounds as i_mul(a, vec2(s)) from 2 products instead of 4.
vec2 i_mul_s(vec2 a, float s) {
  float p0 = iv_prod(a.x, s), p1 = iv_prod(a.y, s);
  return vec2(dn(min(p0, p1)), up(max(p0, p1)));
}

//@section deferred
// Deferred rounding (engine/codegen/interval_emit.cpp), for formulas of
// +, -, *, integer powers and constants: the end points of add, sub, mul
// and powi in float's round-to-nearest, without widening each; the
// generated code tracks a bound on the magnitude of every quantity (u_*
// callers) and widens the result once by the rounding error that bound
// allows (u_widen). The end points are chosen as i_* chooses them, so the
// result differs from exact interval arithmetic on the same end points only
// by rounding.
#define IV_MAG_FLOOR uintBitsToFloat(0x0c800000u)  // 2^-102 = FLT_MIN / 2^-24: see interval_emit.cpp
vec2 u_add(vec2 a, vec2 b) { return a + b; }
vec2 u_sub(vec2 a, vec2 b) { return vec2(a.x - b.y, a.y - b.x); }
vec2 u_mul(vec2 a, vec2 b) {
  vec4 p = a.xxyy * b.xyxy;
  return vec2(min(min(p.x, p.y), min(p.z, p.w)), max(max(p.x, p.y), max(p.z, p.w)));
}
vec2 u_mul_pos(vec2 a, float c) { return a * c; }
vec2 u_mul_neg(vec2 a, float c) { return a.yx * c; }
vec2 u_mul_pos(vec2 a, vec2 c) { return vec2(min(a.x * c.x, a.x * c.y), max(a.y * c.x, a.y * c.y)); }
vec2 u_mul_neg(vec2 a, vec2 c) { return vec2(min(a.y * c.x, a.y * c.y), max(a.x * c.x, a.x * c.y)); }
float u_pow(float v, int n) {  // v^n by n - 1 products (n >= 1)
  float r = v;
  for (int i = 1; i < n; ++i) r *= v;
  return r;
}
// a^n, n >= 1: even powers from the magnitudes (0 where a straddles 0),
// odd ones end point by end point (monotone).
vec2 u_powi(vec2 a, int n) {
  if ((n & 1) == 1) return vec2(u_pow(a.x, n), u_pow(a.y, n));
  float lo = (a.x <= 0.0 && a.y >= 0.0) ? 0.0 : min(abs(a.x), abs(a.y));
  return vec2(u_pow(lo, n), u_pow(max(abs(a.x), abs(a.y)), n));
}
// The magnitude bound of a product and of a power: never below
// IV_MAG_FLOOR, so a result that flushes to 0 stays within the bound.
float u_mag_mul(float ma, float mb) { return ma * mb + IV_MAG_FLOOR; }
float u_mag_pow(float m, int n) {
  float r = m;
  for (int i = 1; i < n; ++i) r = r * m + IV_MAG_FLOOR;
  return r;
}
// The magnitude bound of an input end point pair.
float u_mag(vec2 a) { return max(max(abs(a.x), abs(a.y)), IV_MAG_FLOOR); }
// The bound of a sum of two exact operands (interval_emit.cpp's rebasing):
// the ideal sum is within an ulp of the computed one, and each operand's
// flush and the result's within FLT_MIN (3 IV_MAG_FLOOR, times 2^-24).
float u_mag_rebased(vec2 s) { return max(abs(s.x), abs(s.y)) * (1.0 + 2.0 * IV_EPS) + 3.0 * IV_MAG_FLOOR; }
// v widened by c times its magnitude bound m (c: the generator's error
// factor for v's depth), each end point moved by one more ulp for the
// widening's own rounding.
vec2 u_widen(vec2 v, float m, float c) {
  float w = m * c;
  return vec2(dnw(v.x, 1.0, w), upw(v.y, 1.0, w));
}
// A quantity the generator proved >= 0 (an even power, sums and products
// of such): its lower bound no lower than 0.
vec2 u_nonneg(vec2 v) { return vec2(max(v.x, 0.0), v.y); }
// The same for the point arithmetic of bc_f_point_bound (one float per
// quantity, the value at a float point): its magnitude bounds, and its
// result widened into an interval.
float u_mag_p(float a) { return max(abs(a), IV_MAG_FLOOR); }
float u_mag_rebased_p(float s) { return abs(s) * (1.0 + 2.0 * IV_EPS) + 3.0 * IV_MAG_FLOOR; }
vec2 u_widen_p(float v, float m, float c) {
  float w = m * c;
  return vec2(dnw(v, 1.0, w), upw(v, 1.0, w));
}

//@section div needs mul
// Vulkan bounds division by 2.5 ulp for |divisor| in [2^-126, 2^126]. Divisor
// end points below 2^-126 in magnitude (denormals, which may be flushed) get
// the one-sided or whole-line rules; above 2^126, the whole line.
#define IV_DIV_MAX uintBitsToFloat(0x7e800000u)  // 2^126
vec2 i_div(vec2 a, vec2 b) {
  if (b.x >= IV_MINN || b.y <= -IV_MINN) {  // 0 not in b, and no denormal divisor
    if (max(abs(b.x), abs(b.y)) > IV_DIV_MAX) return IV_ENTIRE;
    float q0 = a.x / b.x, q1 = a.x / b.y, q2 = a.y / b.x, q3 = a.y / b.y;
    return vec2(dnw(min(min(q0, q1), min(q2, q3)), 3.5, 0.0),
                upw(max(max(q0, q1), max(q2, q3)), 3.5, 0.0));
  }
  if (((floatBitsToUint(b.x) | floatBitsToUint(b.y)) & 0x7fffffffu) == 0u) {
    bc_empty = true;  // b = [0, 0]: a/b is undefined everywhere
    return vec2(0.0);
  }
  if (iv_nonneg(b.x) && b.y >= IV_MINN) {  // b in [0, b.y]: 1/b in [1/b.y, inf]
    float r = b.y > IV_DIV_MAX ? 0.0 : max(0.0, dnw(1.0 / b.y, 3.5, 0.0));
    return i_mul(a, vec2(r, IV_INF));
  }
  if (iv_nonpos(b.y) && b.x <= -IV_MINN) {  // b in [b.x, 0]: 1/b in [-inf, 1/b.x]
    float r = b.x < -IV_DIV_MAX ? 0.0 : min(0.0, upw(1.0 / b.x, 3.5, 0.0));
    return i_mul(a, vec2(-IV_INF, r));
  }
  return IV_ENTIRE;  // 0 inside b, or b within 2^-126 of 0
}

//@section powi needs div
// v^n for v >= 0, n >= 1, rounded down / up after every multiply (monotone
// in v). Up to n = 64 by n - 1 products; beyond, by repeated squaring
// (O(log n) products: any integer power is a power, docs/spec.md §2). The
// generated evaluators call these loops unrolled (engine/codegen/powers.h).
float iv_pow_large(float v, int n, bool upward) {
  float r = 1.0, sq = v;
  for (; n > 0; n >>= 1) {
    if ((n & 1) == 1) r = upward ? up(r * sq) : max(0.0, dn(r * sq));
    if (n > 1) sq = upward ? up(sq * sq) : max(0.0, dn(sq * sq));
  }
  return r;
}
float iv_pow_dn(float v, int n) {
  if (n > 64) return iv_pow_large(v, n, false);
  float r = v;
  for (int i = 1; i < n; ++i) r = max(0.0, dn(r * v));
  return r;
}
float iv_pow_up(float v, int n) {
  if (n > 64) return iv_pow_large(v, n, true);
  float r = v;
  for (int i = 1; i < n; ++i) r = up(r * v);
  return r;
}
// x^n, n an integer constant: even powers fold the sign ([-1,2]^2 = [0,4]),
// odd powers are monotone, negative powers are 1/x^|n|, x^0 is 1.
vec2 i_powi(vec2 a, int n) {
  int m = abs(n);
  if (m == 0) return vec2(1.0);
  vec2 r;
  if ((m & 1) == 0) {
    float lo = (a.x <= 0.0 && a.y >= 0.0) ? 0.0 : min(abs(a.x), abs(a.y));
    r = vec2(iv_pow_dn(lo, m), iv_pow_up(max(abs(a.x), abs(a.y)), m));
  } else {
    r.x = a.x >= 0.0 ? iv_pow_dn(a.x, m) : -iv_pow_up(-a.x, m);
    r.y = a.y >= 0.0 ? iv_pow_up(a.y, m) : -iv_pow_dn(-a.y, m);
  }
  return n < 0 ? i_div(vec2(1.0), r) : r;
}
// i_powi(a, 2) without its loops, for the library code the generated
// evaluators call (ig_tan, ig_atan), which holds no loop either.
vec2 i_powi2(vec2 a) {
  float lo = (a.x <= 0.0 && a.y >= 0.0) ? 0.0 : min(abs(a.x), abs(a.y)), hi = max(abs(a.x), abs(a.y));
  return vec2(max(0.0, dn(lo * lo)), up(hi * hi));
}

//@section sqrt
vec2 i_sqrt(vec2 a) {
  if (a.y < 0.0) {
    bc_empty = true;
    return vec2(0.0);
  }
  float lo = a.x < IV_MINN ? 0.0 : max(0.0, dnw(sqrt(a.x), 6.0, 0.0));
  return vec2(lo, upw(sqrt(max(a.y, IV_MINN)), 6.0, 0.0));
}

//@section exp
// Vulkan: exp is within 3 + 2|x| ulp; beyond |x| = 128 exp is 0 or inf anyway.
vec2 i_exp(vec2 a) {
  float ulo = 4.0 + 2.0 * min(abs(a.x), 128.0), uhi = 4.0 + 2.0 * min(abs(a.y), 128.0);
  return vec2(max(0.0, dnw(exp(a.x), ulo, 0.0)), upw(exp(a.y), uhi, 0.0));
}

//@section log
// Vulkan: log is within 3 ulp outside [0.5, 2] and 2^-21 absolute inside.
#define IV_LOG_ABS uintBitsToFloat(0x35000000u)  // 2^-21
vec2 i_log(vec2 a) {
  if (iv_nonpos(a.y)) {
    bc_empty = true;
    return vec2(0.0);
  }
  float lo = a.x < IV_MINN ? -IV_INF : dnw(log(a.x), 4.0, IV_LOG_ABS);
  return vec2(lo, upw(log(max(a.y, IV_MINN)), 4.0, IV_LOG_ABS));
}

//@section pow needs exp log mul
// x^y for real y is exp(y log x): defined for x > 0 (docs/spec.md §2).
vec2 i_pow(vec2 a, vec2 b) { return i_exp(i_mul(b, i_log(a))); }

//@section trig
// sin and cos of a float: r = x - k*pi/2 by a three-part Cody-Waite reduction
// (k*PIO2_1 and k*PIO2_2 are exact for |k| < 2^13, hence |x| <= 8192), then
// minimax polynomials on [-pi/4, pi/4] (Cephes' sinf/cosf coefficients). Only
// add and mul, so the error bound IV_TRIG_ERR holds on every device; it is
// checked against double precision in tests/test_trig.cpp.
const float IV_PIO2_1 = 1.5703125;
const float IV_PIO2_2 = 4.837512969970703125e-4;
const float IV_PIO2_3 = 7.54978995489188216e-8;
const float IV_TWO_OVER_PI = 0.636619772367581343;
const float IV_TRIG_MAX = 8192.0;
#define IV_TRIG_ERR uintBitsToFloat(0x34800000u)  // 2^-22, above the largest error tests/test_trig.cpp finds
const float IV_PI = 3.14159265358979;
// (sin x, cos x), each within IV_TRIG_ERR.
vec2 iv_sincos(float x) {
  precise float k = floor(x * IV_TWO_OVER_PI + 0.5);
  precise float r = ((x - k * IV_PIO2_1) - k * IV_PIO2_2) - k * IV_PIO2_3;
  precise float z = r * r;
  precise float s = r + r * z * ((-1.9515295891e-4 * z + 8.3321608736e-3) * z - 1.6666654611e-1);
  precise float c = 1.0 - 0.5 * z + z * z * ((2.443315711809948e-5 * z - 1.388731625493765e-3) * z + 4.166664568298827e-2);
  int q = int(k - 4.0 * floor(k * 0.25));  // k mod 4, also for negative k
  if (q == 0) return vec2(s, c);
  if (q == 1) return vec2(c, -s);
  if (q == 2) return vec2(-s, -c);
  return vec2(-c, s);
}
// Does [a.x, a.y] contain off + k*period for an integer k? Errs towards yes:
// k may come out one too small (then the answer is yes) and the test point
// gets a relative slack of 2^-20 for its own rounding.
bool iv_contains_mod(vec2 a, float off, float period) {
  float t = (a.x - off) / period;
  float k = ceil(t - (1e-5 + 1e-6 * abs(t)));
  return off + k * period <= a.y + (1e-5 + 1e-6 * abs(a.y));
}
// Trig over wide or huge intervals is the whole range. 6 < 2*pi leaves room
// for the rounding of a.y - a.x.
bool iv_trig_wide(vec2 a, float width) {
  return !(a.y - a.x < width) || max(abs(a.x), abs(a.y)) > IV_TRIG_MAX;
}

//@section sin needs trig
vec2 i_sin(vec2 a) {
  if (iv_trig_wide(a, 6.0)) return vec2(-1.0, 1.0);
  float s0 = iv_sincos(a.x).x, s1 = iv_sincos(a.y).x;
  float lo = min(s0, s1) - IV_TRIG_ERR, hi = max(s0, s1) + IV_TRIG_ERR;
  if (iv_contains_mod(a, 0.5 * IV_PI, 2.0 * IV_PI)) hi = 1.0;
  if (iv_contains_mod(a, -0.5 * IV_PI, 2.0 * IV_PI)) lo = -1.0;
  return vec2(max(lo, -1.0), min(hi, 1.0));
}

//@section cos needs trig
vec2 i_cos(vec2 a) {
  if (iv_trig_wide(a, 6.0)) return vec2(-1.0, 1.0);
  float c0 = iv_sincos(a.x).y, c1 = iv_sincos(a.y).y;
  float lo = min(c0, c1) - IV_TRIG_ERR, hi = max(c0, c1) + IV_TRIG_ERR;
  if (iv_contains_mod(a, 0.0, 2.0 * IV_PI)) hi = 1.0;
  if (iv_contains_mod(a, IV_PI, 2.0 * IV_PI)) lo = -1.0;
  return vec2(max(lo, -1.0), min(hi, 1.0));
}

//@section tan needs trig div
// tan is increasing between its poles pi/2 + k*pi; an end point's value is the
// interval quotient of its sin and cos enclosures.
vec2 iv_tan_point(float x) {
  vec2 sc = iv_sincos(x);
  return i_div(vec2(sc.x - IV_TRIG_ERR, sc.x + IV_TRIG_ERR), vec2(sc.y - IV_TRIG_ERR, sc.y + IV_TRIG_ERR));
}
vec2 i_tan(vec2 a) {
  if (iv_trig_wide(a, 3.0) || iv_contains_mod(a, 0.5 * IV_PI, IV_PI)) return IV_ENTIRE;
  return vec2(iv_tan_point(a.x).x, iv_tan_point(a.y).y);
}

//@section atan
// Vulkan bounds atan by 4096 ulp; |atan| < pi/2.
#define IV_PIO2_UP uintBitsToFloat(0x3fc90fdbu)  // pi/2 rounded up
vec2 i_atan(vec2 a) {
  return vec2(max(dnw(atan(a.x), 4097.0, 0.0), -IV_PIO2_UP), min(upw(atan(a.y), 4097.0, 0.0), IV_PIO2_UP));
}

//@section abs
vec2 i_abs(vec2 a) {
  if (a.x >= 0.0) return a;
  if (a.y <= 0.0) return vec2(-a.y, -a.x);
  return vec2(0.0, max(-a.x, a.y));
}

//@section min
vec2 i_min(vec2 a, vec2 b) { return vec2(min(a.x, b.x), min(a.y, b.y)); }

//@section max
vec2 i_max(vec2 a, vec2 b) { return vec2(max(a.x, b.x), max(a.y, b.y)); }
