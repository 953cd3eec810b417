// Affine-form op library: af_NAME(...) on AF = c + s . e + [-r, r], where
// e are noise symbols each in [-1, 1] and r >= 0 bounds everything the
// linear part does not carry: the nonlinear remainders and every rounding
// error. BC_AF_DIM symbols (set by the pass; 3 by default): 3 for a box or
// a beam's piece (the beam caster: depth, x and y across the beam), 1 for
// a segment of a ray (its depth). For polynomial formulas (+, -, *,
// integer powers >= 0, constants), and rules for every other op of the
// table, each a linearisation with its error term (below, from "Beyond
// polynomials").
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

//@section lin
// Beyond polynomials (Stolfi and de Figueiredo, "Self-validated numerical
// methods and applications", 1997): a unary f over the argument's range
// A = [a, b] (af_range, rounded outward) is replaced by the line al x + z
// and an error term d with |f(x) - al x - z| <= d for every x in A, so
//   f(x) = al c + z + al s . e + [-(|al| r + d), |al| r + d]   (af_lin).
// Soundness never rests on al: any slope gives a valid d, which af_cvx and
// af_taylor bound from rigorous enclosures of f and f' at float points
// (the interval library's i_NAME, with the Vulkan bounds). The slope only
// decides how tight d is. Where the argument's range is partly outside f's
// domain, the rule holds on the part inside (points outside leave F
// undefined: no surface); wholly outside, bc_empty is set, as the interval
// evaluator does, and the generated evaluator returns the empty form. Where
// no line pays (unbounded or wide ranges), the op's interval over A enters
// as a fresh, independent term (af_hull; r is such a term).
// A is the form's range met with the argument's interval X, which the
// generated code carries next to the form for every argument of these
// rules (interval ops on the intervals of its own arguments): x^2 of a
// range about 0 is [0, b^2] there, where the form's range dips below 0, so
// a domain's edge (log, sqrt, 1/x near 0) is judged as the interval
// evaluator judges it. Each rule returns its op's interval over A in H,
// the interval of its own result.
//
// The terms a device test drops (BC_AF_DROP, tests/test_device_affine.cpp:
// each must make it fail) are compiled only when it asks.
#ifndef BC_AF_DROP
#define BC_AF_DROP 0
#endif
#define AF_TINY uintBitsToFloat(0x0d800000u)  // 2^-100: the rules' domain inside float's
#define AF_HUGE uintBitsToFloat(0x71800000u)  // 2^100
// The form of the interval h, as one independent term (empty h: empty F).
AF af_hull(vec2 h) {
  if (iv_is_empty(h)) {
    bc_empty = true;
    return af_const(0.0, 0.0);
  }
  float m = 0.5 * h.x + 0.5 * h.y, r = iv_radius(h, m);
  return (r < IV_INF && !isnan(m)) ? AF(m, AF_S(0.0), r) : AF(0.0, AF_S(0.0), IV_INF);
}
// al x + z, with |f - al x - z| <= d. Rounding: the centre (a product and
// a sum) within an ulp of |al c| + |c'|, each slope product within one of
// itself, FLT_MIN per product for a flush; an overflow makes r inf.
AF af_lin(AF x, float al, float z, float d) {
  float c = al * x.c + z, ac = abs(al * x.c);
  AF_S s = al * x.s;
  float r = abs(al) * x.r + d + IV_EPS * (ac + abs(c) + abs(al) * af_l1(x.s)) + 5.0 * IV_MINN;
  return AF(c, s, af_up(r));
}
// The linearisation l of an op, unless it gives up or spans more than twice
// the op's interval over the argument's range (wide ranges), where that
// interval alone is kept.
AF af_pick(AF l, vec2 h) {
  AF k = af_hull(h);
  float wl = af_l1(l.s) + l.r;
  return (wl <= 2.0 * k.r && !isnan(l.c)) ? l : k;
}
// Two enclosures of one quantity (its form's range, its interval): their
// intersection (both hold every value, so it is not empty but for rounding
// of an empty box; then the interval).
vec2 af_meet(vec2 a, vec2 b) {
  vec2 m = vec2(max(a.x, b.x), min(a.y, b.y));
  return m.x <= m.y ? m : b;
}
// 1/v for v > 0 in [2^-126, 2^126] (Vulkan: 2.5 ulp), else the whole line.
vec2 af_rcp_iv(vec2 v) {
  if (!(v.x >= IV_MINN && v.y <= uintBitsToFloat(0x7e800000u))) return IV_ENTIRE;
  return vec2(dnw(1.0 / v.y, 3.5, 0.0), upw(1.0 / v.x, 3.5, 0.0));
}

//@section cvx needs lin
// f convex (cvx) or concave on A = [a, b]: e(x) = f(x) - al x is too, so on
// A it lies between its values at the ends (max(e(a), e(b)) above, for
// convex f) and its tangent at any t of f's domain: e(x) >= e(t) + e'(t)
// (x - t), whose least value on A is at an end (below). Chebyshev's line
// (the callers' al: the secant, t where f'(t) = al) makes the two sides
// meet: d = (e(a) - e(t*)) / 2, a quarter of the min-range line's.
// Fa, Fb, Ft: enclosures of f at a, b, t; Dt of f'(t).
AF af_cvx(AF x, vec2 A, float al, vec2 Fa, vec2 Fb, float t, vec2 Ft, vec2 Dt, bool cvx) {
  vec2 Ea = i_sub(Fa, i_mul_s(vec2(A.x), al)), Eb = i_sub(Fb, i_mul_s(vec2(A.y), al));
#if BC_AF_DROP == 2  // the tangent side: the ends alone
  vec2 T = cvx ? vec2(min(Ea.x, Eb.x)) : vec2(max(Ea.y, Eb.y));
#else
  vec2 T = i_add(i_sub(Ft, i_mul_s(vec2(t), al)), i_mul(i_sub(Dt, vec2(al)), i_sub(A, vec2(t))));
#endif
  float lo = cvx ? T.x : min(Ea.x, Eb.x), hi = cvx ? max(Ea.y, Eb.y) : T.y;
  float z = 0.5 * lo + 0.5 * hi;
  return af_lin(x, al, z, iv_radius(vec2(lo, hi), z));
}

//@section taylor needs lin
// f over A = m +- h, with f'(m) within de of al and f'' in M2 on A: by
// Taylor's theorem f(x) - al x lies in f(m) - al m +- de h plus
// [min(M2.x, 0), max(M2.y, 0)] h^2 / 2, one-sided where f'' keeps a sign
// (then as tight as Chebyshev's line to first order). Fm: f(m)'s enclosure.
AF af_taylor(AF x, vec2 A, float m, vec2 Fm, float al, float de, vec2 M2) {
  float h = iv_radius(A, m);
  vec2 E = i_sub(Fm, i_mul_s(vec2(m), al));
#if BC_AF_DROP == 3  // the second-order term
  M2 = vec2(0.0);
#endif
  // The offsets are sums of nonnegative terms, rounded up, so that each end
  // is one rounding of E's (no cancellation inside the bound).
  float hh = upw(0.5 * h * h, 2.0, 0.0), q = de * h;
  float dl = upw(q + max(-M2.x, 0.0) * hh, 3.0, 0.0), dh = upw(q + max(M2.y, 0.0) * hh, 3.0, 0.0);
  float lo = dnw(E.x - dl, 1.0, 0.0), hi = upw(E.y + dh, 1.0, 0.0);
  float z = 0.5 * lo + 0.5 * hi;
  return af_lin(x, al, z, iv_radius(vec2(lo, hi), z));
}

//@section relu needs lin
// max(x, 0) over A straddling 0: the secant al = b / (b - a) of [a, b] in
// [0, 1], so max(x, 0) - al x is 0 at 0 and largest at an end.
AF af_relu(AF x, vec2 A) {
  if (iv_nonpos(A.y)) return af_const(0.0, 0.0);
  if (iv_nonneg(A.x)) return x;
  if (!(A.x > -IV_INF && A.y < IV_INF)) return af_hull(vec2(0.0, A.y));
  float al = clamp(A.y / (A.y - A.x), 0.0, 1.0);
  float e = max(upw(-A.x * al, 1.0, 0.0), upw(A.y * (1.0 - al), 2.0, 0.0));
#if BC_AF_DROP == 1  // the remainder
  e = 0.0;
#endif
  return af_lin(x, al, 0.5 * e, 0.5 * e + IV_MINN);
}

//@section abs needs lin
// |x|: the identity or its negation where A keeps a sign; else the secant
// al = (a + b) / (b - a) in [-1, 1], so |x| - al x is 0 at 0 and largest
// at an end.
AF af_abs(AF x, vec2 X, out vec2 H) {
  vec2 A = af_meet(af_range(x), X);
  H = i_abs(A);
  if (iv_nonneg(A.x)) return x;
  if (iv_nonpos(A.y)) return af_neg(x);
  if (!(A.x > -IV_INF && A.y < IV_INF)) return af_hull(H);
  float al = clamp((A.x + A.y) / (A.y - A.x), -1.0, 1.0);
  float e = max(upw(-A.x * (1.0 + al), 2.0, 0.0), upw(A.y * (1.0 - al), 2.0, 0.0));
#if BC_AF_DROP == 1
  e = 0.0;
#endif
  return af_lin(x, al, 0.5 * e, 0.5 * e + IV_MINN);
}

//@section min needs relu
// min(a, b) = a - max(a - b, 0): the side that wins wherever the ranges
// part or the form of a - b keeps a sign (that side as it is), else the
// relu's line.
AF af_min(AF a, AF b, vec2 A0, vec2 B0, out vec2 H) {
  vec2 A = af_meet(af_range(a), A0), B = af_meet(af_range(b), B0);
  H = i_min(A, B);
  if (A.y <= B.x) return a;
  if (B.y <= A.x) return b;
  AF d = af_sub(a, b);
  vec2 D = af_meet(af_range(d), i_sub(A, B));
  if (iv_nonpos(D.y)) return a;
  if (iv_nonneg(D.x)) return b;
  if (!(D.x > -IV_INF && D.y < IV_INF)) return af_hull(H);
  return af_sub(a, af_relu(d, D));
}

//@section max needs relu
// max(a, b) = b + max(a - b, 0), as af_min.
AF af_max(AF a, AF b, vec2 A0, vec2 B0, out vec2 H) {
  vec2 A = af_meet(af_range(a), A0), B = af_meet(af_range(b), B0);
  H = i_max(A, B);
  if (A.y <= B.x) return b;
  if (B.y <= A.x) return a;
  AF d = af_sub(a, b);
  vec2 D = af_meet(af_range(d), i_sub(A, B));
  if (iv_nonpos(D.y)) return b;
  if (iv_nonneg(D.x)) return a;
  if (!(D.x > -IV_INF && D.y < IV_INF)) return af_hull(H);
  return af_add(b, af_relu(d, D));
}

//@section sqrt needs cvx
// Concave on [0, inf): the secant 1 / (sqrt a + sqrt b) (no cancellation),
// tangent where 1 / (2 sqrt t) = al, t = ((sqrt a + sqrt b) / 2)^2;
// f'(t) = 1 / (2 sqrt t) from sqrt t's enclosure.
AF af_sqrt(AF x, vec2 X, out vec2 H) {
  vec2 A = af_meet(af_range(x), X);
  H = vec2(0.0);
  if (A.y < 0.0) {
    bc_empty = true;
    return af_const(0.0, 0.0);
  }
  A.x = max(A.x, 0.0);
  H = i_sqrt(A);
  if (!(A.y >= AF_TINY && A.y < IV_INF)) return af_hull(H);
  float sa = sqrt(A.x), sb = sqrt(A.y), g = 0.5 * (sa + sb);
  float t = max(clamp(g * g, A.x, A.y), AF_TINY);
  vec2 Ft = i_sqrt(vec2(t)), Dt = 0.5 * af_rcp_iv(Ft);
  AF l = af_cvx(x, A, 1.0 / (sa + sb), i_sqrt(vec2(A.x)), i_sqrt(vec2(A.y)), t, Ft, Dt, false);
  return af_pick(l, H);
}

//@section exp needs taylor
// exp'' = exp lies in H, exp's interval over A: Taylor's line at the
// middle, one-sided (two exp evaluations where Chebyshev's line takes six,
// and as tight to first order). al: the middle's enclosure's centre, within
// its width of exp(m).
AF af_exp(AF x, vec2 X, out vec2 H) {
  vec2 A = af_meet(af_range(x), X);
  H = i_exp(A);
  if (!(A.x > -IV_INF && A.y < 88.0)) return af_hull(H);
  float m = 0.5 * A.x + 0.5 * A.y;
  vec2 Fm = i_exp(vec2(m));
  float al = 0.5 * Fm.x + 0.5 * Fm.y;
  return af_pick(af_taylor(x, A, m, Fm, al, upw(Fm.y - Fm.x, 1.0, 0.0), H), H);
}

//@section log needs cvx
// Concave on (0, inf): the secant (log b - log a) / (b - a) (1 / m on a
// narrow range), tangent at t = 1 / al; f'(t) = 1 / t.
AF af_log(AF x, vec2 X, out vec2 H) {
  vec2 A = af_meet(af_range(x), X);
  H = vec2(0.0);
  if (iv_nonpos(A.y)) {
    bc_empty = true;
    return af_const(0.0, 0.0);
  }
  H = i_log(A);
  if (!(A.x >= AF_TINY && A.y <= AF_HUGE)) return af_hull(H);
  float w = A.y - A.x, m = 0.5 * A.x + 0.5 * A.y;
  float al = w > A.x / 1024.0 ? (log(A.y) - log(A.x)) / w : 1.0 / m;
  float t = al > 0.0 ? clamp(1.0 / al, A.x, A.y) : m;
  AF l = af_cvx(x, A, al, i_log(vec2(A.x)), i_log(vec2(A.y)), t, i_log(vec2(t)), af_rcp_iv(vec2(t)), false);
  return af_pick(l, H);
}

//@section rcp needs cvx
// 1/x, convex on (0, inf): the secant -1 / (a b), tangent at t = sqrt(a b)
// (f'(t) = -1/t^2); on (-inf, 0) by 1/x = -1/(-x). A range holding 0 (or
// past the rule's domain) takes i_div's interval: a half-line or the whole
// line, empty for [0, 0].
AF af_rcp(AF x, vec2 X, out vec2 H) {
  vec2 A = af_meet(af_range(x), X);
  H = i_div(vec2(1.0), A);
  bool pos = A.x >= AF_TINY && A.y <= AF_HUGE, neg = A.y <= -AF_TINY && A.x >= -AF_HUGE;
  if (!(pos || neg)) return af_hull(H);
  vec2 P = pos ? A : -A.yx;
  float t = clamp(sqrt(P.x) * sqrt(P.y), P.x, P.y);
  vec2 Ft = af_rcp_iv(vec2(t)), Dt = -i_mul(Ft, Ft).yx;
  AF l = af_cvx(pos ? x : af_neg(x), P, -(1.0 / P.x) * (1.0 / P.y), af_rcp_iv(vec2(P.x)), af_rcp_iv(vec2(P.y)), t,
                Ft, Dt, true);
  return af_pick(pos ? l : af_neg(l), H);
}

//@section div needs rcp

//@section pow needs exp log
// (x^y = exp(y log x), docs/spec.md §2: the generator composes af_log, a
// product and af_exp, as the interval evaluator composes i_pow.)

//@section sin needs taylor
// sin'' = -sin, so f'' on A lies in -H (cos likewise).
AF af_sin(AF x, vec2 X, out vec2 H) {
  vec2 A = af_meet(af_range(x), X);
  H = i_sin(A);
  if (iv_trig_wide(A, 6.0)) return af_hull(H);
  float m = 0.5 * A.x + 0.5 * A.y;
  vec2 sc = iv_sincos(m);
  vec2 Fm = vec2(dnw(sc.x, 1.0, IV_TRIG_ERR), upw(sc.x, 1.0, IV_TRIG_ERR));
  return af_pick(af_taylor(x, A, m, Fm, sc.y, IV_TRIG_ERR, -H.yx), H);
}

//@section cos needs taylor
AF af_cos(AF x, vec2 X, out vec2 H) {
  vec2 A = af_meet(af_range(x), X);
  H = i_cos(A);
  if (iv_trig_wide(A, 6.0)) return af_hull(H);
  float m = 0.5 * A.x + 0.5 * A.y;
  vec2 sc = iv_sincos(m);
  vec2 Fm = vec2(dnw(sc.y, 1.0, IV_TRIG_ERR), upw(sc.y, 1.0, IV_TRIG_ERR));
  return af_pick(af_taylor(x, A, m, Fm, -sc.x, IV_TRIG_ERR, -H.yx), H);
}

//@section atan needs taylor
// atan' = 1 / (1 + x^2), computed within 8 ulps (three ops, the division's
// 2.5 ulp); |atan''| = 2|x| / (1 + x^2)^2 <= 3 sqrt(3) / 8 < 0.65.
AF af_atan(AF x, vec2 X, out vec2 H) {
  vec2 A = af_meet(af_range(x), X);
  H = i_atan(A);
  if (!(A.x > -IV_INF && A.y < IV_INF)) return af_hull(H);
  float m = 0.5 * A.x + 0.5 * A.y, al = 1.0 / (1.0 + m * m);
  return af_pick(af_taylor(x, A, m, i_atan(vec2(m)), al, 8.0 * IV_EPS * al + IV_MINN, vec2(-0.65, 0.65)), H);
}

//@section tan needs lin
// Its poles make a line rarely worth it at the widths the casts meet:
// tan's interval over A.
AF af_tan(AF x, vec2 X, out vec2 H) {
  H = i_tan(af_meet(af_range(x), X));
  return af_hull(H);
}
