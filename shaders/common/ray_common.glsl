// What every per-ray pass shares (`--method ray` and `sample`, and the beam
// caster's shading): the sample ray of a pixel position, its clip to the
// scene box, point evaluation along it (counted), the normal and the shade,
// and the counters. Expects `fp` (FrameParams) and `counters` declared by
// the including pass; calls only the point and gradient evaluators.

uint g_interval_evals = 0u, g_point_evals = 0u, g_undecided = 0u, g_singular = 0u, g_weak = 0u;

// The loop allowance (kLoopAllowance, shaders/common/types.h) as a pass
// spends it. g_search_cap: nodes one search may visit, the budget or the
// pass's share of the allowance, whichever is less (search_cap; a pass that
// never sets it leaves every search undecided, which shows). g_loops and
// g_loop_cap: the persistent passes count their subgroup's iterations in
// g_loops and stop every search once it reaches g_loop_cap (the rest of the
// allowance pays for finishing the lanes' remaining pixels undecided).
uint g_search_cap = 0u, g_loops = 0u, g_loop_cap = 0xffffffffu;

// The node cap of each of `searches` searches of one invocation, with
// `other` iterations of its other loops: the allowance shared out, less
// each search's refinement and the step that ends it.
uint search_cap(uint searches, uint other) {
  uint share = (kLoopAllowance - other) / searches - (kRefineIterations + 2u);
  return min(fp.budget, share);
}

#include "common/camera.glsl"

void make_ray(vec2 pix, out vec3 o, out vec3 d) {
  float sx = 2.0 * pix.x / float(fp.size.x) - 1.0;
  float sy = 1.0 - 2.0 * pix.y / float(fp.size.y);
  float a = fp.aspect, k = fp.half_height;
  if (fp.ortho == 0u) {
    o = g_eye;
    d = g_forward + sx * k * a * g_right + sy * k * g_up;
  } else {
    o = g_eye + sx * k * a * g_right + sy * k * g_up;
    d = g_forward;
  }
}

// Clip o + t d to the box and to t >= near; false if nothing is left.
bool clip(vec3 o, vec3 d, out float t0, out float t1) {
  vec3 inv = 1.0 / d;  // +-inf for axis-parallel rays: the slab test still works
  vec3 ta = (fp.box_lo - o) * inv, tb = (fp.box_hi - o) * inv;
  vec3 tmin = min(ta, tb), tmax = max(ta, tb);
  t0 = max(max(max(tmin.x, tmin.y), tmin.z), fp.near);
  t1 = min(min(tmax.x, tmax.y), tmax.z);
  // Widen by a relative 2^-20 so rounding in the slab test never cuts surface
  // points on the box faces.
  float slack = 1e-6 * max(abs(t0), abs(t1));
  t0 = max(t0 - slack, fp.near);
  t1 = t1 + slack;
  return t0 <= t1;
}

float f_at(vec3 o, vec3 d, float t) {
  g_point_evals++;
  return bc_f_point(o + t * d);
}

// The root of a sign change of F on [ta, tb] (F(ta) = fa, F(tb) = fb, fa * fb
// <= 0) to float resolution (a bracket of 2^-23 of its depth), by the
// Illinois variant of regula falsi: the secant point of the bracket, and the
// end that stayed twice in a row has its F halved, so both ends converge
// (superlinearly on a simple root: ~6 evaluations where bisection took 23).
// Where the secant point is not strictly inside (a flat or infinite end) the
// step bisects; at most 40 steps.
float refine_sign_change(vec3 o, vec3 d, float ta, float tb, float fa, float fb) {
  if (fa == 0.0) return ta;
  if (fb == 0.0) return tb;
  int kept = 0;  // -1: ta was kept last step, +1: tb was
  for (int i = 0; i < 40 && tb - ta > abs(tb) * IV_EPS; ++i) {
    float tm = ta + fa * (tb - ta) / (fa - fb);
    if (!(tm > ta && tm < tb)) tm = 0.5 * (ta + tb);
    float fm = f_at(o, d, tm);
    if (fm == 0.0) return tm;
    if (fa * fm < 0.0) {  // the root is in [ta, tm]
      tb = tm;
      fb = fm;
      if (kept == -1) fa *= 0.5;
      kept = -1;
    } else {  // in [tm, tb] (or F is NaN at tm: move on past it)
      ta = tm;
      fa = fm;
      if (kept == 1) fb *= 0.5;
      kept = 1;
    }
  }
  return 0.5 * (ta + tb);
}

// The world size of a pixel at depth t along a ray of make_ray: its rays
// fan out by 2 k / height per unit of depth (perspective) or lie that far
// apart (orthographic).
float pixel_footprint(float t) {
  return (fp.ortho == 0u ? t : 1.0) * 2.0 * fp.half_height / float(fp.size.y);
}

// Whether a gradient of length len has a direction: positive and finite.
bool has_direction(float len) { return len > 0.0 && !isinf(len) && !isnan(len); }

// Whether a gradient (value g.x, gradient g.yzw of length len) is trusted at
// the pixel's scale h: the first-order model of F puts its zero within h
// (|F| <= |grad F| h). Not at a point off the surface (a fattened pixel's
// piece middle, a feature thinner than the beam), nor where the gradient
// vanishes against F's own rounding (near a singular point).
bool gradient_trusted(vec4 g, float len, float h) {
  return has_direction(len) && abs(g.x) <= len * h;
}

// The unit normal of a gradient `grad` of length len, or, where it vanishes
// or is not finite, a fallback facing the eye (counted in g_singular).
vec3 unit_or_fallback(vec3 grad, float len, vec3 d) {
  if (has_direction(len)) return grad / len;
  g_singular++;
  return -normalize(d);
}

// The unit normal at o + t d: the normalised gradient where it is trusted
// (gradient_trusted; `root`: t is a root of F on the ray, else, as a
// fattened pixel's piece middle, the point is off the surface and its
// gradient is not the surface's, and the normal is its part across the
// ray, below); elsewhere (counted in g_weak) up to
// kNormalSteps - 1 Newton steps toward F = 0, each at most a pixel so that
// the point stays in the pixel's neighbourhood, for a point where it is
// trusted, else the last gradient's direction with `matte` set, so the
// shade leaves out the highlight a stray direction makes bright. Where the
// gradient vanishes or is not finite, a fallback facing the eye (counted in
// g_singular). One gradient call site, in a loop: each call of an evaluator
// is inlined whole.
vec3 surface_normal(vec3 o, vec3 d, float t, bool root, out bool matte) {
  const float h = pixel_footprint(t);
  vec3 q = o + t * d;
  vec4 g = vec4(0.0);
  float len = 0.0;
  bool trusted = false;
  for (int i = 0; i < kNormalSteps; ++i) {
    g = bc_f_gradient(q);
    len = length(g.yzw);
    trusted = (root || i > 0) && gradient_trusted(g, len, h);
    if (i == 0 && !trusted) g_weak++;
    if (trusted || !has_direction(len)) break;
    q -= clamp(g.x / len, -h, h) * (g.yzw / len);
  }
  matte = !trusted;
  vec3 n = unit_or_fallback(g.yzw, len, d);
  if (root || !has_direction(len)) return n;
  // The ray misses the surface, passing it within the pixel: where the
  // surface is nearest the ray its normal is perpendicular to the ray, so
  // the silhouette's normal is the gradient's part across the ray, tilted
  // toward the side the gradient faces by a hundredth, so that shade()
  // lights the same side of it.
  vec3 e = normalize(d);
  float along = dot(n, e);
  vec3 across = n - along * e;
  float l = length(across);
  return l > 1e-3 ? normalize(across / l + (along < 0.0 ? -1e-2 : 1e-2) * e) : n;
}

// matte: no highlight (a normal surface_normal did not trust).
vec3 shade(vec3 nrm, vec3 d, bool matte) {
  vec3 v = -normalize(d);
  vec3 ns = dot(nrm, v) < 0.0 ? -nrm : nrm;  // light the side the eye sees
  vec3 l = fp.light;
  float diffuse = max(dot(ns, l), 0.0);
  // Blinn-Phong: exponent 48 and weight 0.35 give a small, soft highlight.
  float spec = matte ? 0.0 : 0.35 * pow(max(dot(ns, normalize(l + v)), 0.0), 48.0);
  return fp.color * (0.15 + 0.85 * diffuse) + vec3(spec);
}

// Adds this invocation's tallies to the frame's counters.
void flush_counters() {
  if (g_interval_evals > 0u) atomicAdd(counters[kCounterIntervalEvals], g_interval_evals);
  if (g_point_evals > 0u) atomicAdd(counters[kCounterPointEvals], g_point_evals);
  if (g_undecided > 0u) atomicAdd(counters[kCounterUndecidedSearch], g_undecided);
  if (g_singular > 0u) atomicAdd(counters[kCounterSingular], g_singular);
  if (g_weak > 0u) atomicAdd(counters[kCounterWeakNormal], g_weak);
}
