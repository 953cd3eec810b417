// The mean-value form: for a box B with midpoint m,
//   F(B) is inside F(m) + dF/dx(B) (X - m.x) + dF/dy(B) (Y - m.y) + dF/dz(B) (Z - m.z),
// since F(p) = F(m) + grad F(xi) . (p - m) for some xi in B. Its excess over
// the true range shrinks with the square of B's size, the natural
// extension's only linearly, so for the small boxes near a surface it is
// much tighter. The result is intersected with the natural extension (both
// enclose F(B)). Needs the interval, interval-gradient and point-bound
// evaluators (F(m) from the last).
vec2 bc_f_mean_value(vec2 X, vec2 Y, vec2 Z) {
  IG g = bc_f_interval_gradient(X, Y, Z);
  if (bc_empty) return IV_EMPTY;
  vec2 nat = g.v;
  vec3 m = vec3(0.5 * (X.x + X.y), 0.5 * (Y.x + Y.y), 0.5 * (Z.x + Z.y));
#if BC_WIDEN_EXACT
  // F over a box an ulp around m, not over [m, m]: on a box it can see is a
  // point, lavapipe 22.3 returned [hi, lo] for -x * y with exact widening.
  vec2 fm = bc_f_interval(vec2(dn(m.x), up(m.x)), vec2(dn(m.y), up(m.y)), vec2(dn(m.z), up(m.z)));
#else
  vec2 fm = bc_f_point_bound(m);
#endif
  if (iv_is_empty(fm)) return nat;  // the midpoint is outside F's domain: no mean-value form
  vec2 mvf = i_add(fm, i_add(i_add(i_mul(g.x, i_sub(X, vec2(m.x))), i_mul(g.y, i_sub(Y, vec2(m.y)))),
                             i_mul(g.z, i_sub(Z, vec2(m.z)))));
  return vec2(max(nat.x, mvf.x), min(nat.y, mvf.y));
}
