// Last step of the beam caster: one invocation per pixel. Each of the
// pixel's samples that the last grid marked with a found piece is a hit
// (the beam proved the surface may be in its frustum, even where it misses
// the sample's centre ray); one the probe settled (shaders/beam/probe.comp)
// is a hit at the root it found. A piece's depth is refined along the centre ray from
// the piece's near end: F is sampled on the centre ray at steps of one piece
// length through the piece and a window past it (at grazing incidence the
// centre ray's root can lie many piece lengths behind the nearest point of
// the frustum), and the first sign change is refined by bisection to float
// resolution. (Growing the steps was cheaper but jumped over lobes thinner
// than a step, into a later root.) With no sign change (a zero without one,
// such as F = G^2, or a lobe thinner than a step), the interval search of
// shaders/common/ray_search.glsl over the window and then on to the box's
// far side, in the fallback pass. Where the centre ray finds no root at all
// (a feature thinner than the beam), the piece's middle is the depth. Coverage is the fraction of hit samples, the colour the
// coverage-weighted shade over the background. Pixels that need the interval
// search are shaded in a second, compacted pass (see main).
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(std140, set = 0, binding = 0) uniform U { FrameParams fp; };
// The camera's fields, read from a storage buffer copy (see FrameParams).
layout(std430, set = 0, binding = 6) readonly buffer Cam { FrameParams cam; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { Pixel pixels[]; };
layout(std430, set = 0, binding = 2) buffer C { uint counters[]; };
layout(std430, set = 0, binding = 3) readonly buffer S { vec2 samples[]; };
layout(std430, set = 0, binding = 4) buffer Q { uvec2 queue[]; };  // pixels deferred to the fallback pass
// Work map (bp.work.x == 1): per pixel, shading's interval evaluations at
// bp.work.y and its point evaluations one image further; pass 0 sets them,
// the fallback pass adds its own (each pixel has one writer per pass).
layout(std430, set = 0, binding = 5) buffer Wk { uint work[]; };
layout(push_constant) uniform P { BeamPass bp; };

#include "common/ray_search.glsl"

// This invocation's tallies: to the frame's counters and the work map.
void flush_work(uvec2 px) {
  flush_counters();
  if (bp.work.x != 1u) return;
  uint k = bp.work.y + px.y * fp.size.x + px.x, n = fp.size.x * fp.size.y;
  if (BC_FALLBACK_PASS == 1) {
    work[k] += g_interval_evals;
    work[k + n] += g_point_evals;
  } else {
    work[k] = g_interval_evals;
    work[k + n] = g_point_evals;
  }
}

void main() {
  // Pass 0: every pixel (2D grid). A pixel with a sample that needs the
  // interval search is appended to the fallback queue instead of being
  // written. Pass 1: the queued pixels only (1D, indirect), with the search.
  // Divergence costs per subgroup, so the rare search runs on full subgroups.
  const bool fallback_pass = BC_FALLBACK_PASS == 1;  // two pipelines: pass 0 holds no search code
  uvec2 px;
  if (fallback_pass) {
    uint q = gl_WorkGroupID.x * (kLocalSide2D * kLocalSide2D) + gl_LocalInvocationIndex;
    if (q >= min(counters[bp.slots.x], bp.grid.w)) return;
    uint idx = queue[q].x;
    px = uvec2(idx % fp.size.x, idx / fp.size.x);
  } else {
    px = gl_GlobalInvocationID.xy;
    if (px.x >= fp.size.x || px.y >= fp.size.y) return;
  }
  uint s = fp.size.z;
  vec3 rgb = vec3(0.0);
  float hits = 0.0, zmin = uintBitsToFloat(0x7f800000u);
  vec3 nmin = vec3(0.0);
  for (uint j = 0u; j < s; ++j)
    for (uint i = 0u; i < s; ++i) {
      uvec2 sample_xy = px * s + uvec2(i, j);
      vec2 piece = samples[sample_xy.y * (fp.size.x * s) + sample_xy.x];
      if (piece.x < 0.0) {
        rgb += fp.background.xyz;
        continue;
      }
      vec3 o, d;
      make_ray(vec2(px) + (vec2(i, j) + 0.5) / float(s), o, d);
      // A root the last grid's probe already found (shaders/beam/probe.comp);
      // else look for it on the centre ray in the piece, then in a window past it.
      float reach = piece.y + fp.beam.y * (piece.y - piece.x);
      float t0, t1, t = piece.y < 0.0 ? piece.x : -1.0;
      if (t < 0.0 && clip(o, d, t0, t1)) {
        float a = max(piece.x, t0), c = min(reach, t1), step = piece.y - piece.x;
        if (a <= c) {
          float ta = a, fa = f_at(o, d, a);
          while (t < 0.0) {
            float tb = min(ta + step, c), fb = f_at(o, d, tb);
            if (fa * fb <= 0.0) t = refine_sign_change(o, d, ta, tb, fa, fb);
            if (tb >= c) break;
            ta = tb;
            fa = fb;
          }
          if (t < 0.0) {
#if BC_FALLBACK_PASS
            t = search(o, d, a, c);  // the interval search: the first root in the window, if any
            // None: the piece may be a false one (interval overestimation
            // near a singular point or in a fold) in front of the surface the
            // centre ray does meet, so search on to the box's far side before
            // settling for the piece's middle (which made 1% of Kummer's
            // fully covered pixels 10-30% too near).
            if (t < 0.0 && c < t1) t = search(o, d, c, t1);
#else
            // Defer the whole pixel to pass 1 (the queue holds every pixel,
            // so it cannot be full; if it were, the piece's middle stays).
            uint slot = atomicAdd(counters[kCounterQueue + kFallbackSlot], 1u);
            if (slot < bp.queue.z) {
              queue[slot] = uvec2(px.y * fp.size.x + px.x, 0u);
              flush_work(px);
              return;
            }
            atomicAdd(counters[kCounterOverflow], 1u);
#endif
          }
        }
      }
      if (t < 0.0) t = 0.5 * (piece.x + piece.y);
      vec3 p = o + t * d;
      vec3 nrm = surface_normal(p, d);
      rgb += shade(nrm, d);
      hits += 1.0;
      float z = length(p - cam.eye.xyz);
      if (z < zmin) { zmin = z; nmin = nrm; }
    }
  float ns = float(s * s);
  pixels[px.y * fp.size.x + px.x] = Pixel(vec4(rgb / ns, hits / ns), vec4(zmin, nmin));
  flush_work(px);
}
