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

// Sign-change refinement steps: a leaf is <= 2^-16 of its depth, so 8 halvings
// reach 2^-24, float's own resolution of that depth.
const int kRefineSteps = 8;
// How far past a leaf that keeps 0 without a sign change (a candidate) to
// look for a sign change, in leaves. Interval overestimation keeps 0 in boxes
// up to ~30 leaves in front of the surface on the gallery quartics; past 64
// leaves the first candidate is the hit (a zero without a sign change, such
// as F = G^2 or a sliver thinner than a leaf, has no sign change to find).
const float kCandidateWindow = 64.0;

uint g_interval_evals = 0u, g_point_evals = 0u, g_undecided = 0u, g_singular = 0u;

void make_ray(vec2 pix, out vec3 o, out vec3 d) {
  float sx = 2.0 * pix.x / float(fp.size.x) - 1.0;
  float sy = 1.0 - 2.0 * pix.y / float(fp.size.y);
  float a = fp.right.w, k = fp.forward.w;
  if (fp.eye.w == 0.0) {
    o = fp.eye.xyz;
    d = fp.forward.xyz + sx * k * a * fp.right.xyz + sy * k * fp.up.xyz;
  } else {
    o = fp.eye.xyz + sx * k * a * fp.right.xyz + sy * k * fp.up.xyz;
    d = fp.forward.xyz;
  }
}

// Clip o + t d to the box and to t >= near; false if nothing is left.
bool clip(vec3 o, vec3 d, out float t0, out float t1) {
  vec3 inv = 1.0 / d;  // +-inf for axis-parallel rays: the slab test still works
  vec3 ta = (fp.box_lo.xyz - o) * inv, tb = (fp.box_hi.xyz - o) * inv;
  vec3 tmin = min(ta, tb), tmax = max(ta, tb);
  t0 = max(max(max(tmin.x, tmin.y), tmin.z), fp.up.w);
  t1 = min(min(tmax.x, tmax.y), tmax.z);
  // Widen by a relative 2^-20 so rounding in the slab test never cuts surface
  // points on the box faces.
  float slack = 1e-6 * max(abs(t0), abs(t1));
  t0 = max(t0 - slack, fp.up.w);
  t1 = t1 + slack;
  return t0 <= t1;
}

vec2 f_on_segment(vec3 o, vec3 d, vec2 t) {
  vec2 X = i_add(vec2(o.x), i_mul(t, vec2(d.x)));
  vec2 Y = i_add(vec2(o.y), i_mul(t, vec2(d.y)));
  vec2 Z = i_add(vec2(o.z), i_mul(t, vec2(d.z)));
  g_interval_evals++;
  vec2 f = bc_f_interval(X, Y, Z);
#if BC_RAY_MEAN_VALUE
  // Confirm with the mean-value form along the ray, G(t) = F(o + t d):
  // G(T) is inside G(m) + (grad F(B) . d)(T - m). Its excess shrinks with the
  // square of the segment, so leaves in front of the surface are rejected
  // instead of piling up as candidates.
  if (iv_is_empty(f) || !iv_has_zero(f)) return f;
  IG g = bc_f_interval_gradient(X, Y, Z);
  if (bc_empty) return f;
  vec2 dg = i_add(i_add(i_mul(g.x, vec2(d.x)), i_mul(g.y, vec2(d.y))), i_mul(g.z, vec2(d.z)));
  float m = 0.5 * (t.x + t.y);
  vec2 gm = bc_f_interval(i_add(vec2(o.x), i_mul(vec2(m), vec2(d.x))), i_add(vec2(o.y), i_mul(vec2(m), vec2(d.y))),
                          i_add(vec2(o.z), i_mul(vec2(m), vec2(d.z))));
  if (iv_is_empty(gm)) return f;
  vec2 mvf = i_add(gm, i_mul(dg, i_sub(t, vec2(m))));
  f = vec2(max(f.x, mvf.x), min(f.y, mvf.y));
#endif
  return f;
}

float f_at(vec3 o, vec3 d, float t) {
  g_point_evals++;
  return bc_f_point(o + t * d);
}

// Bisection on the sign of F in [ta, tb], where F(ta) = fa and F(tb) has the other sign.
float refine_steps(vec3 o, vec3 d, float ta, float tb, float fa, int steps) {
  for (int i = 0; i < steps; ++i) {
    float tm = 0.5 * (ta + tb), fm = f_at(o, d, tm);
    if (fa * fm <= 0.0) { tb = tm; } else { ta = tm; fa = fm; }
  }
  return 0.5 * (ta + tb);
}
float refine(vec3 o, vec3 d, float ta, float tb, float fa) { return refine_steps(o, d, ta, tb, fa, kRefineSteps); }

// First t in [t0, t1] where the surface is (or may be), or -1.
float search(vec3 o, vec3 d, float t0, float t1) {
  float span = t1 - t0;
  uint n = 1u;
  uint budget = uint(fp.tol.y);
  float candidate = -1.0;  // first leaf that kept 0 without a sign change
  float last_t = 0.0, last_f = 0.0;  // end of the last candidate leaf, F there
  for (uint iter = 0u;; ++iter) {
    uint level = uint(findMSB(n));
    float w = span * exp2(-float(level));
    float ta = t0 + float(n - (1u << level)) * w, tb = ta + w;
    if (iter >= budget) {  // out of budget: undecided, conservatively a hit
      g_undecided++;
      return candidate >= 0.0 ? candidate : ta;
    }
    vec2 f = f_on_segment(o, d, vec2(ta, tb));
    if (!iv_is_empty(f) && iv_has_zero(f)) {
      if (w > fp.tol.x * max(ta, 0.0) && level < kMaxSearchLevel) {
        n = 2u * n;  // descend, nearer half first
        continue;
      }
      if (candidate >= 0.0 && ta > last_t + kCandidateWindow * w) return candidate;
      // Leaf: a root where F changes sign, refined by bisection. The sign is
      // also compared with the last candidate's end, in case rounding hid the
      // change inside that leaf.
      float fa = f_at(o, d, ta), fb = f_at(o, d, tb);
      if (candidate >= 0.0 && last_f * fa <= 0.0) return refine(o, d, last_t, ta, last_f);
      if (fa * fb <= 0.0) return refine(o, d, ta, tb, fa);
      if (candidate < 0.0) candidate = 0.5 * (ta + tb);
      last_t = tb;
      last_f = fb;
    }
    n = (n >> uint(findLSB(~n))) + 1u;  // strip trailing 1-bits, add one
    if (n == 1u) return candidate;      // carried past the root: searched it all
  }
}

vec3 shade(vec3 nrm, vec3 d) {
  vec3 v = -normalize(d);
  vec3 ns = dot(nrm, v) < 0.0 ? -nrm : nrm;  // light the side the eye sees
  vec3 l = fp.light.xyz;
  float diffuse = max(dot(ns, l), 0.0);
  // Blinn-Phong: exponent 48 and weight 0.35 give a small, soft highlight.
  float spec = 0.35 * pow(max(dot(ns, normalize(l + v)), 0.0), 48.0);
  return fp.color.xyz * (0.15 + 0.85 * diffuse) + vec3(spec);
}


// Adds this invocation's tallies to the frame's counters.
void flush_counters() {
  if (g_interval_evals > 0u) atomicAdd(counters[kCounterIntervalEvals], g_interval_evals);
  if (g_point_evals > 0u) atomicAdd(counters[kCounterPointEvals], g_point_evals);
  if (g_undecided > 0u) atomicAdd(counters[kCounterUndecided], g_undecided);
  if (g_singular > 0u) atomicAdd(counters[kCounterSingular], g_singular);
}

// The unit normal at p (the normalised gradient), or a fallback facing the
// eye where the gradient vanishes or is not finite (counted).
vec3 surface_normal(vec3 p, vec3 d) {
  vec4 g = bc_f_gradient(p);
  float len = length(g.yzw);
  if (len > 0.0 && !isinf(len) && !isnan(len)) return g.yzw / len;
  g_singular++;
  return -normalize(d);
}
