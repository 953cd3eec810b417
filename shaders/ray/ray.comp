// Per-pixel interval bisection along the centre ray (`--method ray`): the
// baseline of Mitchell 1990 / Knoll et al. 2009 that the beam caster is
// measured against. One invocation per pixel; with 2x2 samples per pixel
// each of the four sample rays is searched in turn. The search itself (the
// packed-integer depth-first bisection) is in shaders/common/ray_search.glsl.
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(std140, set = 0, binding = kRayBindParams) uniform U { FrameParams fp; };
// The camera's fields, read from a storage buffer copy (see FrameParams).
layout(std430, set = 0, binding = kRayBindCamera) readonly buffer Cam { FrameParams cam; };
layout(std430, set = 0, binding = kRayBindPixels) writeonly buffer Out { Pixel pixels[]; };
layout(std430, set = 0, binding = kRayBindCounters) buffer C { uint counters[]; };

#define BC_RAY_MEAN_VALUE 0  // the baseline keeps natural interval arithmetic
#define BC_RAY_AFFINE 0
#include "common/ray_search.glsl"

void main() {
  load_camera();
  uvec2 px = gl_GlobalInvocationID.xy;
  if (px.x >= fp.size.x || px.y >= fp.size.y) return;
  uint s = fp.samples_per_side;
  // The allowance shared by the pixel's searches (the loops over samples
  // and the normals' take a few iterations more): each search's outcome is its own, whatever
  // pixels share its subgroup.
  g_search_cap = search_cap(s * s, 16u + s * s * kNormalSteps);
  vec3 rgb = vec3(0.0);
  float hits = 0.0, zmin = uintBitsToFloat(0x7f800000u);
  vec3 nmin = vec3(0.0);
  for (uint j = 0u; j < s; ++j)
    for (uint i = 0u; i < s; ++i) {
      vec2 pix = vec2(px) + (vec2(i, j) + 0.5) / float(s);
      vec3 o, d;
      make_ray(pix, o, d);
      float t0, t1, t = -1.0;
      if (clip(o, d, t0, t1)) t = search(o, d, t0, t1, 0u);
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
