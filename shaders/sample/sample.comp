// Point sampling along the ray (`--method sample`), after Singh and
// Narayanan 2009, "Real-time ray tracing of implicit surfaces on the GPU":
// the non-interval comparison method.
//
// Theory. Each sample ray o + t d is clipped to the scene box (and to
// t >= near) as the ray method does, giving [t0, t1]. F is evaluated at
// N + 1 uniformly spaced points t0 + i (t1 - t0) / N (N = fp.ray_steps, the
// `samples` knob); the first pair of consecutive samples whose signs differ
// brackets a root (by the intermediate value theorem, if F is continuous
// there). The bracket is narrowed by bisection on the sign of F until it is
// at most depth_tol (fp.depth_tol) of its depth, and a last secant step through
// the bracket's ends places the root inside it. The normal is the
// normalised gradient there, and shading and outputs are the other methods'.
//
// Where it fails, by construction: a feature thinner than a step (two sign
// changes between consecutive samples cancel), a zero without a sign change
// (F = G^2, a tangency: no sign change ever), and a pole (1/x changes sign
// without a root: a false hit). A NaN sample (outside F's domain) gives no
// sign information and brackets nothing. Interval methods find the first
// two; the stress scenes (scenes/stress/) show all of them.
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(std140, set = 0, binding = kRayBindParams) uniform U { FrameParams fp; };
// The camera's fields, read from a storage buffer copy (see FrameParams).
layout(std430, set = 0, binding = kRayBindCamera) readonly buffer Cam { FrameParams cam; };
layout(std430, set = 0, binding = kRayBindPixels) writeonly buffer Out { Pixel pixels[]; };
layout(std430, set = 0, binding = kRayBindCounters) buffer C { uint counters[]; };

#include "common/ray_common.glsl"

// Bisection halvings at most: 40 take a step of the whole box's depth span
// below float's resolution of any depth inside it (2^-24), even with near = 0
// where the tolerance relative to depth is tiny close to the eye.
const int kMaxHalvings = 40;

// Whether F changes sign from a to b (a zero counts as a change). NaN
// carries no sign: it never brackets a root.
bool sign_change(float a, float b) {
  if (isnan(a) || isnan(b)) return false;
  return a == 0.0 || b == 0.0 || ((a < 0.0) != (b < 0.0));
}

// The root in [ta, tb], where F(ta) = fa and F(tb) = fb change sign.
float refine_root(vec3 o, vec3 d, float ta, float tb, float fa, float fb) {
  if (fa == 0.0) return ta;
  for (int i = 0; i < kMaxHalvings && fb != 0.0 && tb - ta > fp.depth_tol * abs(tb); ++i) {
    float tm = 0.5 * (ta + tb), fm = f_at(o, d, tm);
    if (isnan(fm)) break;  // the bracket straddles a domain edge: keep what we have
    if (sign_change(fa, fm)) {
      tb = tm;
      fb = fm;
    } else {
      ta = tm;
      fa = fm;
    }
    if (fa == 0.0) return ta;
  }
  if (fb == 0.0) return tb;
  // Secant through the ends: exact for a locally linear F, and never outside
  // the bracket (else the bracket's middle, e.g. when an end is infinite).
  float t = ta + fa * (tb - ta) / (fa - fb);
  return (t >= ta && t <= tb) ? t : 0.5 * (ta + tb);
}

// One step of sample_search: F at sample i + k, unless a sign change was
// found or the samples are done (straight-line code, so the loop runs one
// iteration per 8 samples).
#define BC_SAMPLE_STEP(k)                                    \
  if (!change && i + k <= n) {                               \
    tb = i + k == n ? t1 : t0 + float(i + k) * dt;           \
    fb = f_at(o, d, tb);                                     \
    change = sign_change(fa, fb);                            \
    if (!change) {                                           \
      ta = tb;                                               \
      fa = fb;                                               \
    }                                                        \
  }

// First root of F along o + t d in [t0, t1] seen by N uniform samples, or -1.
// Eight samples per iteration: the `samples` knob allows more steps than the
// loop allowance (kLoopAllowance, shaders/common/types.h) has iterations for
// a pixel's rays; the refinement follows the loop.
float sample_search(vec3 o, vec3 d, float t0, float t1) {
  uint n = fp.ray_steps;
  float dt = (t1 - t0) / float(n);
  float ta = t0, fa = f_at(o, d, ta), tb = ta, fb = fa;
  bool change = false;
  for (uint i = 1u; i <= n && !change; i += 8u) {
    BC_SAMPLE_STEP(0u)
    BC_SAMPLE_STEP(1u)
    BC_SAMPLE_STEP(2u)
    BC_SAMPLE_STEP(3u)
    BC_SAMPLE_STEP(4u)
    BC_SAMPLE_STEP(5u)
    BC_SAMPLE_STEP(6u)
    BC_SAMPLE_STEP(7u)
  }
  return change ? refine_root(o, d, ta, tb, fa, fb) : -1.0;
}

void main() {
  load_camera();
  uvec2 px = gl_GlobalInvocationID.xy;
  if (px.x >= fp.size.x || px.y >= fp.size.y) return;
  uint s = fp.samples_per_side;
  vec3 rgb = vec3(0.0);
  float hits = 0.0, zmin = uintBitsToFloat(0x7f800000u);
  vec3 nmin = vec3(0.0);
  for (uint j = 0u; j < s; ++j)
    for (uint i = 0u; i < s; ++i) {
      vec2 pix = vec2(px) + (vec2(i, j) + 0.5) / float(s);
      vec3 o, d;
      make_ray(pix, o, d);
      float t0, t1, t = -1.0;
      if (clip(o, d, t0, t1)) t = sample_search(o, d, t0, t1);
      if (t < 0.0) {
        rgb += fp.background;
        continue;
      }
      vec3 p = o + t * d;
      bool matte;
      vec3 nrm = surface_normal(o, d, t, true, matte);
      rgb += shade(nrm, d, matte);
      hits += 1.0;
      float z = length(p - g_eye);
      if (z < zmin) { zmin = z; nmin = nrm; }
    }
  float ns = float(s * s);
  pixels[px.y * fp.size.x + px.x] = Pixel(vec4(rgb / ns, hits / ns), vec4(zmin, nmin));
  flush_counters();
}
