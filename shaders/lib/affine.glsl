// Affine-form op library: af_NAME(...) on AF = c + s . e + [-r, r], where
// e are noise symbols each in [-1, 1] and r >= 0 bounds everything the
// linear part does not carry: the nonlinear remainders and every rounding
// error. BC_AF_DIM symbols (set by the pass; 3 by default): 3 for a box or
// a beam's piece (the beam caster: depth, x and y across the beam), 1 for
// a segment of a ray (its depth). For polynomial formulas (+, -, *,
// integer powers >= 0, constants: affine_supported in engine/codegen/glsl.h).
//
// Theory. A product of two forms is c_a c_b + (c_a s_b + c_b s_a) . e plus
// (s_a . e)(s_b . e), within |s_a|_1 |s_b|_1, plus the remainders' cross
// terms. So a form's linear part is F's exact derivative at the centre and
// its remainder shrinks with the square of the box, as the mean-value form's
// excess does, but from one pass over the formula with three floats of
// slope per quantity, where the mean-value form needs an interval gradient
// (four intervals per quantity, interval products of each). Rounding: every
// float op of a component is within half an ulp of its result, so a
// component computed in k ops is within k ulps (IV_EPS) of the sum of its
// terms' magnitudes; each op adds that bound for its components to r, and
// FLT_MIN per product for a flush to 0. r itself is summed from
// nonnegative terms and scaled up by 16 ulps for its own roundings.
// An overflow makes r inf or NaN; the range is then the whole line.

//@section common
#ifndef BC_AF_DIM
#define BC_AF_DIM 3
#endif
#if BC_AF_DIM == 1
#define AF_S float
float af_l1(float s) { return abs(s); }
#elif BC_AF_DIM == 3
#define AF_S vec3
float af_l1(vec3 s) { return abs(s.x) + abs(s.y) + abs(s.z); }
#else
#error "BC_AF_DIM is 1 or 3"
#endif
struct AF {
  float c;
  AF_S s;
  float r;
};
// r's own rounding, and a flushed product's.
float af_up(float r) { return r * (1.0 + 16.0 * IV_EPS) + 16.0 * IV_MINN; }
AF af_const(float c, float r) { return AF(c, AF_S(0.0), r); }
// Its range: an enclosure of F over the box the symbols span.
vec2 af_range(AF a) {
  float w = af_up(af_l1(a.s) + a.r);
  if (!(w < IV_INF) || isnan(a.c)) return IV_ENTIRE;
  return vec2(dnw(a.c - w, 1.0, 0.0), upw(a.c + w, 1.0, 0.0));
}
#if BC_AF_DIM == 1
// One coordinate o + t d of a ray over t = m + h e0: its centre within 2
// ulps of |o| + |m d|, its slope within one of itself.
AF af_ray(float o, float d, float m, float h) {
  float c = o + m * d, s = h * d;
  return AF(c, s, af_up(IV_EPS * (2.0 * (abs(o) + abs(m * d)) + abs(s))));
}
AF bc_f_affine(AF X, AF Y, AF Z);  // generated after the library (engine/codegen/glsl.cpp)
// F's range along the ray o + t d, t in T: its form in t = m + h e0, h
// rounded up from the larger half-width so that m +- h holds T.
vec2 af_segment_range(vec3 o, vec3 d, vec2 T) {
  float m = 0.5 * (T.x + T.y), h = iv_radius(T, m);
  return af_range(bc_f_affine(af_ray(o.x, d.x, m, h), af_ray(o.y, d.y, m, h), af_ray(o.z, d.z, m, h)));
}
#else
// Coordinate k (0, 1, 2) of a box, [lo, hi] = mid + rad e_k: rad is the
// larger half-width (each within half an ulp) moved up by an ulp and
// FLT_MIN, so mid +- rad holds both ends.
AF af_box(vec2 v, int k) {
  float m = 0.5 * v.x + 0.5 * v.y, rad = iv_radius(v, m);
  vec3 s = vec3(0.0);
  s[k] = rad;
  return AF(m, s, 0.0);
}
#endif
AF af_neg(AF a) { return AF(-a.c, -a.s, a.r); }
AF af_add(AF a, AF b) {
  float c = a.c + b.c;
  AF_S s = a.s + b.s;
  return AF(c, s, af_up(a.r + b.r + IV_EPS * (abs(c) + af_l1(s))));
}
AF af_sub(AF a, AF b) { return af_add(a, af_neg(b)); }
// Times a constant known to lie in [k - kr, k + kr].
AF af_scale(AF a, float k, float kr) {
  float c = k * a.c;
  AF_S s = k * a.s;
  float ra = af_l1(a.s);
  return AF(c, s, af_up(abs(k) * a.r + kr * (abs(a.c) + ra + a.r) + IV_EPS * (abs(c) + af_l1(s))));
}
AF af_mul(AF a, AF b) {
  float ra = af_l1(a.s), rb = af_l1(b.s), ma = abs(a.c) + ra, mb = abs(b.c) + rb;
  float c = a.c * b.c;
  AF_S s = a.c * b.s + b.c * a.s;
  // The quadratic term, the remainders' cross terms, and 3 roundings per
  // slope component (two products and a sum) and one for the centre.
  float r = ra * rb + ma * b.r + mb * a.r + a.r * b.r + (2.0 * IV_EPS) * (abs(a.c) * mb + abs(b.c) * ra);
  return AF(c, s, af_up(r));
}
// a^2: (s . e)^2 lies in [0, |s|_1^2], so its middle moves to the centre.
AF af_sq(AF a) {
  float ra = af_l1(a.s), ma = abs(a.c) + ra;
  float h = 0.5 * ra * ra;
  float c = a.c * a.c + h;
  AF_S s = (2.0 * a.c) * a.s;
  float r = h + (2.0 * ma + a.r) * a.r + (2.0 * IV_EPS) * (ma * ma);
  return AF(c, s, af_up(r));
}
// v^n in float, n >= 0 (n - 1 products).
float af_pow_f(float v, int n) {
  float r = 1.0;
  for (int i = 0; i < n; ++i) r *= v;
  return r;
}
// a^n, n >= 0: around the centre, by Taylor's theorem,
//   x^n = c^n + n c^(n-1) (x - c) + n (n-1)/2 xi^(n-2) (x - c)^2,
// xi between c and x, so |xi| <= M = |c| + R with |x - c| <= R = |s|_1 + r:
// the remainder within q = n (n-1)/2 M^(n-2) R^2, and >= 0 for even n
// (whose middle then moves to the centre, as in af_sq). One pass of float
// powers where repeated squaring took a form product per step (and the
// remainder is no looser). Rounding: c^n within n ulps
// of itself, the slope within n + 2 ulps of n |c^(n-1)| |s|_1, the
// remainder's float powers within n ulps (scaled up by that), and FLT_MIN
// per product flushed to 0.
AF af_powi(AF a, int n) {
  if (n == 0) return af_const(1.0, 0.0);
  if (n == 1) return a;
  if (n == 2) return af_sq(a);
  float ra = af_l1(a.s), R = ra + a.r, M = abs(a.c) + R, fn = float(n);
  float cn1 = af_pow_f(a.c, n - 1), cn = cn1 * a.c, lin = fn * cn1;
  float q = (0.5 * fn * (fn - 1.0)) * af_pow_f(M, n - 2) * (R * R) * (1.0 + fn * IV_EPS);
  bool even = (n & 1) == 0;
  float c = even ? cn + 0.5 * q : cn;
  float r = abs(lin) * a.r + (even ? 0.5 * q : q) + ((fn + 2.0) * IV_EPS) * (abs(cn) + abs(lin) * ra + abs(c)) +
            fn * IV_MINN;
  return AF(c, lin * a.s, af_up(r));
}
