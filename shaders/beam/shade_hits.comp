// Shading at the probe's roots (shade_common.glsl): one pixel of the hits
// queue per invocation. Built per samples per pixel side (BC_SHADE_SPP, 1
// or 2, the host's choice per frame): straight-line code, without loops
// over the pixel's samples. The samples per side are a uniform lavapipe
// does not specialise on, and its loops cost per iteration whatever they
// hold.
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(push_constant) uniform P { ShadeHitsPass pc; };
#include "beam/shade_common.glsl"

void main() {
  load_camera();
  uvec2 entry;
  if (!queue_entry(pc.in_queue, pc.count_slot, pc.in_capacity, entry)) return;
  uvec2 px = grid_xy(entry.x, fp.size.x);
  Acc acc = no_samples();
#if BC_SHADE_SPP == 1
  // The probe queued the pixel with its root.
  add_sample(px, vec2(0.5), vec2(uintBitsToFloat(entry.y), -1.0), acc);
  float ns = 1.0;
#elif BC_SHADE_SPP == 2
  // The four samples, row by row.
  uint row = 2u * fp.size.x, k = 2u * px.y * row + 2u * px.x;
  vec2 p00 = samples[k], p10 = samples[k + 1u], p01 = samples[k + row], p11 = samples[k + row + 1u];
  add_sample(px, vec2(0.25, 0.25), p00, acc);
  add_sample(px, vec2(0.75, 0.25), p10, acc);
  add_sample(px, vec2(0.25, 0.75), p01, acc);
  add_sample(px, vec2(0.75, 0.75), p11, acc);
  float ns = 4.0;
#else
#error "the hits pass is built for 1 or 2 samples per pixel side (BC_SHADE_SPP)"
#endif
  write_pixel(px, vec4(acc.rgb / ns, acc.hits / ns), vec4(acc.zmin, acc.nmin));
  flush_work(px);
}
