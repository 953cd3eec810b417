// Interval-gradient op library: ig_NAME(...) on IG = (value, d/dx, d/dy,
// d/dz), each an interval; forward-mode differentiation in interval
// arithmetic, built on the i_ ops of interval.glsl (so it rounds outward as
// they do). Its use is the mean-value form F(m) + grad F(B) . (B - m), whose
// overestimation shrinks with the square of the box size where the natural
// extension's shrinks linearly (shaders/common/mvf.glsl). For abs, min and
// max the derivative is the hull over the box (a generalised gradient), which
// keeps the mean-value form valid for these Lipschitz functions. Where a
// derivative is unbounded (sqrt, log at 0) the form is unbounded and the
// natural extension decides. Same section format as interval.glsl.

//@section common
struct IG {
  vec2 v, x, y, z;
};
IG ig_scale(IG a, vec2 value, vec2 dv) {  // chain rule: (value, a' * dv)
  return IG(value, i_mul(a.x, dv), i_mul(a.y, dv), i_mul(a.z, dv));
}
vec2 ig_hull(vec2 a, vec2 b) { return vec2(min(a.x, b.x), max(a.y, b.y)); }

//@section neg needs neg
IG ig_neg(IG a) { return IG(i_neg(a.v), i_neg(a.x), i_neg(a.y), i_neg(a.z)); }
//@section add needs add
IG ig_add(IG a, IG b) { return IG(i_add(a.v, b.v), i_add(a.x, b.x), i_add(a.y, b.y), i_add(a.z, b.z)); }
//@section sub needs sub
IG ig_sub(IG a, IG b) { return IG(i_sub(a.v, b.v), i_sub(a.x, b.x), i_sub(a.y, b.y), i_sub(a.z, b.z)); }
//@section mul needs mul add
IG ig_mul(IG a, IG b) {
  return IG(i_mul(a.v, b.v), i_add(i_mul(a.x, b.v), i_mul(a.v, b.x)), i_add(i_mul(a.y, b.v), i_mul(a.v, b.y)),
            i_add(i_mul(a.z, b.v), i_mul(a.v, b.z)));
}
//@section div needs div mul sub
// (a/b)' = (a' - (a/b) b') / b
IG ig_div(IG a, IG b) {
  vec2 q = i_div(a.v, b.v);
  return IG(q, i_div(i_sub(a.x, i_mul(q, b.x)), b.v), i_div(i_sub(a.y, i_mul(q, b.y)), b.v),
            i_div(i_sub(a.z, i_mul(q, b.z)), b.v));
}
//@section powi needs powi mul
// (a^n)' = n a^(n-1) a'
IG ig_powi(IG a, int n) {
  vec2 dv = n == 1 ? vec2(1.0) : i_mul(vec2(float(n)), i_powi(a.v, n - 1));
  return ig_scale(a, i_powi(a.v, n), dv);
}
//@section pow needs pow log mul add div
// (a^b)' = a^b (b' log a + b a'/a)
IG ig_pow(IG a, IG b) {
  vec2 p = i_pow(a.v, b.v), l = i_log(a.v), r = i_div(b.v, a.v);
  return IG(p, i_mul(p, i_add(i_mul(b.x, l), i_mul(r, a.x))), i_mul(p, i_add(i_mul(b.y, l), i_mul(r, a.y))),
            i_mul(p, i_add(i_mul(b.z, l), i_mul(r, a.z))));
}
//@section sqrt needs sqrt div mul
IG ig_sqrt(IG a) {
  vec2 s = i_sqrt(a.v);
  return ig_scale(a, s, i_div(vec2(0.5), s));
}
//@section exp needs exp mul
IG ig_exp(IG a) {
  vec2 e = i_exp(a.v);
  return ig_scale(a, e, e);
}
//@section log needs log div mul
IG ig_log(IG a) { return ig_scale(a, i_log(a.v), i_div(vec2(1.0), a.v)); }
//@section sin needs sin cos mul
IG ig_sin(IG a) { return ig_scale(a, i_sin(a.v), i_cos(a.v)); }
//@section cos needs sin cos neg mul
IG ig_cos(IG a) { return ig_scale(a, i_cos(a.v), i_neg(i_sin(a.v))); }
//@section tan needs tan powi add mul
IG ig_tan(IG a) {
  vec2 t = i_tan(a.v);
  return ig_scale(a, t, i_add(vec2(1.0), i_powi2(t)));
}
//@section atan needs atan powi add div mul
IG ig_atan(IG a) { return ig_scale(a, i_atan(a.v), i_div(vec2(1.0), i_add(vec2(1.0), i_powi2(a.v)))); }
//@section abs needs abs mul
IG ig_abs(IG a) {
  vec2 sgn = a.v.x > 0.0 ? vec2(1.0) : a.v.y < 0.0 ? vec2(-1.0) : vec2(-1.0, 1.0);
  return ig_scale(a, i_abs(a.v), sgn);
}
//@section min needs min
IG ig_min(IG a, IG b) {
  if (a.v.y < b.v.x) return a;
  if (b.v.y < a.v.x) return b;
  return IG(i_min(a.v, b.v), ig_hull(a.x, b.x), ig_hull(a.y, b.y), ig_hull(a.z, b.z));
}
//@section max needs max
IG ig_max(IG a, IG b) {
  if (a.v.x > b.v.y) return a;
  if (b.v.x > a.v.y) return b;
  return IG(i_max(a.v, b.v), ig_hull(a.x, b.x), ig_hull(a.y, b.y), ig_hull(a.z, b.z));
}
