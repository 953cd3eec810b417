// Shading's first pass with 2x2 samples per pixel (shade_common.glsl):
// every pixel. A pixel with a cast piece goes to the march queue, one whose
// every hit sample is a root the probe found to the hits queue; one with no
// hit sample is not written (coverage 0: the background). This pass runs no
// evaluator: lavapipe runs all of a shader's code on every lane, so shading
// the hits here would cost every background pixel the gradient's and the
// shade's code. (Reading the samples is most of this pass's time: with one
// sample per pixel it does not run.)
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(push_constant) uniform P { ShadePixelsPass pc; };
#include "beam/shade_common.glsl"

void main() {
  uvec2 px = gl_GlobalInvocationID.xy;
  if (px.x >= fp.size.x || px.y >= fp.size.y) return;
  // Straight-line reads of the four samples (a loop over them on the
  // uniform samples per side costs per iteration).
  uint row = 2u * fp.size.x, k = 2u * px.y * row + 2u * px.x;
  vec2 p00 = samples[k], p10 = samples[k + 1u], p01 = samples[k + row], p11 = samples[k + row + 1u];
  bool hit = p00.x >= 0.0 || p10.x >= 0.0 || p01.x >= 0.0 || p11.x >= 0.0;
  bool cast_piece = is_cast_piece(p00) || is_cast_piece(p10) || is_cast_piece(p01) || is_cast_piece(p11);
  bool queued = hit && append(cast_piece ? pc.march_queue : pc.hits_queue, cast_piece ? pc.march_slot : pc.hits_slot,
                              pc.capacity, px);
  if (hit && !queued)
    // (A full queue, which cannot happen, leaves a hit pixel flat: the surface colour, covered.)
    write_pixel(px, vec4(fp.color, 1.0), vec4(0.0, 0.0, 0.0, 1.0));
  // The pixel's first shading pass: it sets the work-map cells.
  flush_counters();
  if (pc.work_map != 1u) return;
  uint w = pc.work_offset + px.y * fp.size.x + px.x, n = fp.size.x * fp.size.y;
  work[w] = g_interval_evals;
  work[w + n] = g_point_evals;
}
