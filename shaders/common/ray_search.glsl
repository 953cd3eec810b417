// Centre-ray search, shared by `--method ray` (shaders/ray/ray.comp) and the
// beam caster's last level (shaders/beam/shade_common.glsl). Expects `fp`
// (FrameParams) and `counters` declared by the including pass.
//
// Theory. A ray o + t*d is clipped to the scene box and to t >= near, giving
// [t0, t1]. The segment is the root of a binary tree of sub-segments (heap
// numbering: root 1, children 2n, 2n+1, nearer first). A depth-first search
// keeps its whole state in the node number n: descend n <- 2n when the
// interval extension of F over the segment's world box contains 0; otherwise
// advance to the next node by stripping the trailing 1-bits and adding one;
// the search is over when that carries back to the root. A search may also
// start at node 2^L, the nearest segment of level L: the advance then
// climbs as it carries (2^L, its sibling 2^L + 1, then 2^(L-1) + 1, ...,
// 3), so [t0, t1] is tiled from its near end by segments 1/2^L, 1/2^L,
// 1/2^(L-1), ..., 1/2 of its length, each searched as its own tree, the
// nearest first. That skips the nodes above them, which near the surface
// keep 0 anyway, and tests segments a node above would have rejected
// (which they almost always reject too). A segment no longer than tol * t
// is a leaf. The first leaf that keeps 0 and where F changes sign is the
// hit, refined by bisection on the sign of F; leaves that keep 0 without a
// sign change are candidates (see kCandidateWindow).

#include "common/ray_common.glsl"

// How far past a leaf that keeps 0 without a sign change (a candidate) to
// look for a sign change, in leaves. Interval overestimation keeps 0 in boxes
// up to ~30 leaves in front of the surface on the gallery quartics; past 64
// leaves the first candidate is the hit (a zero without a sign change, such
// as F = G^2 or a sliver thinner than a leaf, has no sign change to find).
const float kCandidateWindow = 64.0;

vec2 f_on_segment(vec3 o, vec3 d, vec2 t) {
  g_interval_evals++;
#if BC_RAY_MEAN_VALUE && BC_RAY_AFFINE
  // A polynomial's affine form in the ray's depth (shaders/lib/affine.glsl):
  // its linear part is dG/dt at the middle, its excess shrinks with the
  // square of the segment as the mean-value form's does, from one pass over
  // the formula.
  return af_segment_range(o, d, t);
#else
  vec2 X = i_add(vec2(o.x), i_mul_s(t, d.x));
  vec2 Y = i_add(vec2(o.y), i_mul_s(t, d.y));
  vec2 Z = i_add(vec2(o.z), i_mul_s(t, d.z));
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
  // G(m) = F(q), q = o + m d exact, inside the segment's box B and the tiny
  // box T around it: F at a float point of T and B plus |grad F(B)| times
  // T's widths (as in cast.comp's mean_value_in_beam).
  vec2 TX = i_add(vec2(o.x), i_mul_s(vec2(m), d.x)), TY = i_add(vec2(o.y), i_mul_s(vec2(m), d.y)),
       TZ = i_add(vec2(o.z), i_mul_s(vec2(m), d.z));
#if BC_WIDEN_EXACT
  vec2 gm = bc_f_interval(TX, TY, TZ);  // the per-op reference: F over T itself
  if (iv_is_empty(gm)) return f;
#else
  vec2 gm = bc_f_point_bound(iv_point_in(TX, TY, TZ, X, Y, Z));
  if (iv_is_empty(gm) || !(max(max(iv_mag(g.x), iv_mag(g.y)), iv_mag(g.z)) < IV_INF)) return f;
  // 3 widths, 3 products, 2 sums of nonnegative terms: 8 ulps, FLT_MIN per op.
  float et = upw(iv_mag(g.x) * (TX.y - TX.x) + iv_mag(g.y) * (TY.y - TY.x) + iv_mag(g.z) * (TZ.y - TZ.x), 8.0,
                 8.0 * IV_MINN);
  gm = vec2(dn(gm.x - et), up(gm.y + et));
#endif
  vec2 mvf = i_add(gm, i_mul(dg, i_sub(t, vec2(m))));
  return vec2(max(f.x, mvf.x), min(f.y, mvf.y));
#else
  return bc_f_interval(X, Y, Z);
#endif
#endif
}

// The depth-first search of one segment, as a state a caller can step
// (search() runs it to the end; the beam caster's search pass interleaves
// many, see shaders/beam/shade_common.glsl). Over: `refine` (a bracket of a sign
// change to refine after the loop: inside it, lavapipe ran both
// refinements' code at every node) or `found` (a candidate, or -1).
struct RaySearch {
  vec3 o, d;
  float t0, span;
  uint n, iter;
  float candidate;        // first leaf that kept 0 without a sign change
  float last_t, last_f;   // end of the last candidate leaf, F there
  vec4 bracket;           // (ta, tb, F(ta), F(tb))
  bool refine;
  float found;
};

// A search of [t0, t1] from node 2^first_level (0: the root; see above).
RaySearch search_begin(vec3 o, vec3 d, float t0, float t1, uint first_level) {
  return RaySearch(o, d, t0, t1 - t0, 1u << first_level, 0u, -1.0, 0.0, 0.0, vec4(0.0), false, -1.0);
}

// One node; true when the search is over.
bool search_step(inout RaySearch s) {
  uint level = uint(findMSB(s.n));
  float w = s.span * exp2(-float(level));
  float ta = s.t0 + float(s.n - (1u << level)) * w, tb = ta + w;
  // Out of budget, or of the invocation's loop allowance: undecided,
  // conservatively a hit (never a miss).
  if (s.iter++ >= g_search_cap || g_loops >= g_loop_cap) {
    g_undecided++;
    s.found = s.candidate >= 0.0 ? s.candidate : ta;
    return true;
  }
  vec2 f = f_on_segment(s.o, s.d, vec2(ta, tb));
  if (!iv_is_empty(f) && iv_has_zero(f)) {
    if (w > fp.depth_tol * max(ta, 0.0) && level < kMaxSearchLevel) {
      s.n = 2u * s.n;  // descend, nearer half first
      return false;
    }
    if (s.candidate >= 0.0 && ta > s.last_t + kCandidateWindow * w) {
      s.found = s.candidate;
      return true;
    }
    // Leaf: a root where F changes sign. The sign is also compared with
    // the last candidate's end, in case rounding hid the change inside
    // that leaf.
    float fa = f_at(s.o, s.d, ta), fb = f_at(s.o, s.d, tb);
    s.refine = s.candidate >= 0.0 && s.last_f * fa <= 0.0;
    if (s.refine) {
      s.bracket = vec4(s.last_t, ta, s.last_f, fa);
      return true;
    }
    s.refine = fa * fb <= 0.0;
    if (s.refine) {
      s.bracket = vec4(ta, tb, fa, fb);
      return true;
    }
    if (s.candidate < 0.0) s.candidate = 0.5 * (ta + tb);
    s.last_t = tb;
    s.last_f = fb;
  }
  s.n = (s.n >> uint(findLSB(~s.n))) + 1u;  // strip trailing 1-bits, add one
  if (s.n == 1u) {  // carried past the root: searched it all
    s.found = s.candidate;
    return true;
  }
  return false;
}

// A search whose loop the device may have cut (loop_allowance_spent) and
// that found nothing: undecided, as at its cap in search_step: its first
// candidate, else the near end of the node it stopped at (everything nearer
// was proven empty), never "no root".
void search_cut(inout RaySearch s) {
  if (s.refine || s.found >= 0.0) return;
  g_undecided++;
  uint level = uint(findMSB(s.n));
  s.found = s.candidate >= 0.0 ? s.candidate : s.t0 + float(s.n - (1u << level)) * (s.span * exp2(-float(level)));
}

// The search's answer: its bracket refined to float resolution, or `found`.
float search_end(RaySearch s) {
  return s.refine ? refine_sign_change(s.o, s.d, s.bracket.x, s.bracket.y, s.bracket.z, s.bracket.w) : s.found;
}

// First t in [t0, t1] where the surface is (or may be), or -1, searched
// from node 2^first_level. A segment no longer than fp.depth_tol * t is a leaf;
// a leaf's sign change is refined to float resolution. At most g_search_cap
// + 1 steps and a refinement (kRefineIterations) of loop iterations.
float search(vec3 o, vec3 d, float t0, float t1, uint first_level) {
  RaySearch s = search_begin(o, d, t0, t1, first_level);
  while (!search_step(s)) {}
  if (loop_allowance_spent()) search_cut(s);
  return search_end(s);
}
