// The march along the centre ray (shade_common.glsl): one pixel of the
// march queue per invocation. With one sample per pixel the queue holds an
// entry per beam of the last grid, ~0u where the beam found nothing (see
// finish_beam in cast.comp). A pixel whose march finds no sign change goes
// on to the search queue, unshaded.
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(push_constant) uniform P { ShadeMarchPass pc; };
#include "beam/shade_common.glsl"

// add_sample with the march: false if the pixel went to the search queue.
bool march_sample(uvec2 px, vec2 offset, vec2 piece, inout Acc acc) {
  if (piece.x < 0.0) {
    acc.rgb += fp.background;
    return true;
  }
  vec3 o, d;
  make_ray(vec2(px) + offset, o, d);
  float t = piece.y < 0.0 ? piece.x : -1.0;  // a root the probe found
  bool more = false;
  if (t < 0.0) t = march_depth(o, d, piece, more);
  if (more && append(pc.search_queue, pc.search_slot, pc.search_capacity, px)) {
    flush_work(px);
    return false;
  }
  shade_sample(o, d, piece, t, acc);
  return true;
}

void main() {
  load_camera();
  uvec2 entry;
  if (!queue_entry(pc.in_queue, pc.count_slot, pc.in_capacity, entry)) return;
  if (entry.x == ~0u) return;
  uvec2 px = grid_xy(entry.x, fp.size.x);
  Acc acc = no_samples();
  // (Over a few thousand pixels, straight-line code per samples per side
  // gains nothing over these loops.)
  uint s = fp.samples_per_side;
  for (uint j = 0u; j < s; ++j)
    for (uint i = 0u; i < s; ++i) {
      uvec2 sample_xy = px * s + uvec2(i, j);
      vec2 piece = samples[sample_xy.y * (fp.size.x * s) + sample_xy.x];
      if (!march_sample(px, sample_offset(j * s + i, s), piece, acc)) return;
    }
  float ns = float(s * s);
  write_pixel(px, vec4(acc.rgb / ns, acc.hits / ns), vec4(acc.zmin, acc.nmin));
  flush_work(px);
}
