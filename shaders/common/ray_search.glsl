// Centre-ray search, shared by `--method ray` (shaders/ray/ray.comp) and the
// beam caster's last level (shaders/beam/shade.comp). Expects `fp`
// (FrameParams) and `counters` declared by the including pass.
//
// Theory. A ray o + t*d is clipped to the scene box and to t >= near, giving
// [t0, t1]. The segment is the root of a binary tree of sub-segments (heap
// numbering: root 1, children 2n, 2n+1, nearer first). A depth-first search
// keeps its whole state in the node number n: descend n <- 2n when the
// interval extension of F over the segment's world box contains 0; otherwise
// advance to the next node by stripping the trailing 1-bits and adding one;
// the search is over when that carries back to the root. A segment no longer
// than tol * t is a leaf. The first leaf that keeps 0 and where F changes sign
// is the hit, refined by bisection on the sign of F; leaves that keep 0
// without a sign change are candidates (see kCandidateWindow).

#include "common/ray_common.glsl"

// How far past a leaf that keeps 0 without a sign change (a candidate) to
// look for a sign change, in leaves. Interval overestimation keeps 0 in boxes
// up to ~30 leaves in front of the surface on the gallery quartics; past 64
// leaves the first candidate is the hit (a zero without a sign change, such
// as F = G^2 or a sliver thinner than a leaf, has no sign change to find).
const float kCandidateWindow = 64.0;

vec2 f_on_segment(vec3 o, vec3 d, vec2 t) {
  vec2 X = i_add(vec2(o.x), i_mul_s(t, d.x));
  vec2 Y = i_add(vec2(o.y), i_mul_s(t, d.y));
  vec2 Z = i_add(vec2(o.z), i_mul_s(t, d.z));
  g_interval_evals++;
#if BC_RAY_MEAN_VALUE
  // The natural extension is the interval gradient's value part (a separate
  // natural evaluation first saves nothing on lavapipe, which runs both
  // sides of a branch: see cast.comp). Confirm with the mean-value form
  // along the ray, G(t) = F(o + t d): G(T) is inside G(m) + (grad F(B) .
  // d)(T - m). Its excess shrinks with the square of the segment, so leaves
  // in front of the surface are rejected instead of piling up as candidates.
  IG g = bc_f_interval_gradient(X, Y, Z);
  vec2 f = bc_empty ? IV_EMPTY : g.v;  // bc_empty: F undefined on the whole box
  if (iv_is_empty(f) || !iv_has_zero(f)) return f;
  vec2 dg = i_add(i_add(i_mul_s(g.x, d.x), i_mul_s(g.y, d.y)), i_mul_s(g.z, d.z));
  float m = 0.5 * (t.x + t.y);
  vec2 gm = bc_f_interval(i_add(vec2(o.x), i_mul_s(vec2(m), d.x)), i_add(vec2(o.y), i_mul_s(vec2(m), d.y)),
                          i_add(vec2(o.z), i_mul_s(vec2(m), d.z)));
  if (iv_is_empty(gm)) return f;
  vec2 mvf = i_add(gm, i_mul(dg, i_sub(t, vec2(m))));
  return vec2(max(f.x, mvf.x), min(f.y, mvf.y));
#else
  return bc_f_interval(X, Y, Z);
#endif
}

// First t in [t0, t1] where the surface is (or may be), or -1. A segment
// no longer than fp.tol.x * t is a leaf; a leaf's sign change is refined to
// float resolution.
float search(vec3 o, vec3 d, float t0, float t1) {
  float span = t1 - t0;
  uint n = 1u;
  uint budget = uint(fp.tol.y);
  float candidate = -1.0;  // first leaf that kept 0 without a sign change
  float last_t = 0.0, last_f = 0.0;  // end of the last candidate leaf, F there
  // The search ends with a bracket of a sign change to refine (after the
  // loop: inside it, lavapipe ran both refinements' code at every node) or
  // with `found` (a candidate, or -1). Measured with shading's search pass
  // and march (512^2, the same frames): Kummer 6.6 -> 5.6 and 1.1 -> 0.8 ms,
  // Barth 7.6 -> 6.6 and 1.1 -> 0.9 ms.
  vec4 bracket = vec4(0.0);  // (ta, tb, F(ta), F(tb))
  bool refine = false;
  float found = -1.0;
  for (uint iter = 0u;; ++iter) {
    uint level = uint(findMSB(n));
    float w = span * exp2(-float(level));
    float ta = t0 + float(n - (1u << level)) * w, tb = ta + w;
    if (iter >= budget) {  // out of budget: undecided, conservatively a hit
      g_undecided++;
      found = candidate >= 0.0 ? candidate : ta;
      break;
    }
    vec2 f = f_on_segment(o, d, vec2(ta, tb));
    if (!iv_is_empty(f) && iv_has_zero(f)) {
      if (w > fp.tol.x * max(ta, 0.0) && level < kMaxSearchLevel) {
        n = 2u * n;  // descend, nearer half first
        continue;
      }
      if (candidate >= 0.0 && ta > last_t + kCandidateWindow * w) {
        found = candidate;
        break;
      }
      // Leaf: a root where F changes sign. The sign is also compared with
      // the last candidate's end, in case rounding hid the change inside
      // that leaf.
      float fa = f_at(o, d, ta), fb = f_at(o, d, tb);
      refine = candidate >= 0.0 && last_f * fa <= 0.0;
      if (refine) {
        bracket = vec4(last_t, ta, last_f, fa);
        break;
      }
      refine = fa * fb <= 0.0;
      if (refine) {
        bracket = vec4(ta, tb, fa, fb);
        break;
      }
      if (candidate < 0.0) candidate = 0.5 * (ta + tb);
      last_t = tb;
      last_f = fb;
    }
    n = (n >> uint(findLSB(~n))) + 1u;  // strip trailing 1-bits, add one
    if (n == 1u) {  // carried past the root: searched it all
      found = candidate;
      break;
    }
  }
  return refine ? refine_sign_change(o, d, bracket.x, bracket.y, bracket.z, bracket.w) : found;
}
