// Last step of the beam caster: one invocation per pixel. Each of the
// pixel's samples that the last grid marked with a found piece is a hit
// (the beam proved the surface may be in its frustum, even where it misses
// the sample's centre ray). Its depth is refined along the centre ray from
// the piece's near end: F is sampled on the centre ray at steps of one piece
// length through the piece and a window past it, and the first sign change
// is refined by bisection (a second root inside one step would be a sheet
// thinner than a sample, which the beam itself has already found); with no
// sign change, the interval search of shaders/common/ray_search.glsl. Where the centre ray finds no root
// close to the piece (a feature thinner than the beam), the piece's middle
// is the depth. Coverage is the fraction of hit samples, the colour the
// coverage-weighted shade over the background.
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(std140, set = 0, binding = 0) uniform U { FrameParams fp; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { Pixel pixels[]; };
layout(std430, set = 0, binding = 2) buffer C { uint counters[]; };
layout(std430, set = 0, binding = 3) readonly buffer S { vec2 samples[]; };

#include "common/ray_search.glsl"

// A piece is about one sample wide at its depth (~2^-9 of the depth at 512
// pixels); 16 halvings reach 2^-25 of the depth, float's resolution.
const int kPieceRefineSteps = 16;

void main() {
  uvec2 px = gl_GlobalInvocationID.xy;
  if (px.x >= fp.size.x || px.y >= fp.size.y) return;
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
      // Look for the root on the centre ray in the piece, then in a window past it.
      float reach = piece.y + fp.beam.y * (piece.y - piece.x);
      float t0, t1, t = -1.0;
      if (clip(o, d, t0, t1)) {
        float a = max(piece.x, t0), c = min(reach, t1), step = piece.y - piece.x;
        if (a <= c) {
          float ta = a, fa = f_at(o, d, a);
          for (float tb = min(a + step, c); t < 0.0; tb = min(tb + step, c)) {
            float fb = f_at(o, d, tb);
            if (fa * fb <= 0.0) t = refine_steps(o, d, ta, tb, fa, kPieceRefineSteps);
            if (tb >= c) break;
            ta = tb;
            fa = fb;
          }
          if (t < 0.0) t = search(o, d, a, c);
        }
      }
      if (t < 0.0) t = 0.5 * (piece.x + piece.y);
      vec3 p = o + t * d;
      vec3 nrm = surface_normal(p, d);
      rgb += shade(nrm, d);
      hits += 1.0;
      float z = length(p - fp.eye.xyz);
      if (z < zmin) { zmin = z; nmin = nrm; }
    }
  float ns = float(s * s);
  pixels[px.y * fp.size.x + px.x] = Pixel(vec4(rgb / ns, hits / ns), vec4(zmin, nmin));
  flush_counters();
}
