// The interval search (shade_common.glsl): one pixel of the search queue
// per invocation, each of its samples marched again, then searched where
// the march found no sign change.
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(push_constant) uniform P { ShadeSearchPass pc; };
#include "beam/shade_common.glsl"

// The interval search: the first root in the window, if any. None: the
// piece may be a false one (interval overestimation near a singular point
// or in a fold) in front of the surface the centre ray does meet, so search
// on to the box's far side before settling for the piece's middle (which
// would leave some fully covered pixels too near). One call site in a loop:
// each call inlines the whole search, and the second runs only where a
// lane needs it.
float search_depth(vec3 o, vec3 d, vec2 piece) {
  float a, c, t1, t = -1.0, pl = piece.y - piece.x;
  piece_window(o, d, piece, a, c, t1);
  for (int k = 0; k < 2 && t < 0.0; ++k) {
    if (k == 1 && !(c < t1)) break;
    float t0 = k == 0 ? a : c, t2 = k == 0 ? c : t1;
    t = search(o, d, t0, t2, start_level(t2 - t0, pl, k == 0 ? kWindowFirstSegment : kFarFirstSegment));
  }
  return t;
}

void main() {
  load_camera();
  uvec2 entry;
  if (!queue_entry(pc.in_queue, pc.count_slot, pc.in_capacity, entry)) return;
  uvec2 px = grid_xy(entry.x, fp.size.x);
  if (pc.skip_written == 1u && covered[entry.x] != 0.0) return;
  Acc acc = no_samples();
  // First every sample's march, then the interval search for the samples
  // that need it, one at a time (the loop runs as often as the subgroup's
  // lane with the most such samples, where a search inside the loop over
  // all samples would run the search's code for every sample), then the
  // shading.
  uint s = fp.samples_per_side, n = s * s, need = 0u;
  // The allowance shared by the samples' two searches each, after their
  // marches, refinements and normals and the loops over the samples: each
  // search's outcome is its own, whatever pixels share its subgroup.
  g_search_cap = search_cap(2u * n, n * (kMaxMarchSteps + kRefineIterations + kNormalSteps + 8u) + 8u);
  vec2 pieces[4];
  float ts[4];
  for (uint k = 0u; k < n; ++k) {
    uvec2 sample_xy = px * s + sample_xy_in_pixel(k, s);
    pieces[k] = samples[sample_xy.y * (fp.size.x * s) + sample_xy.x];
    ts[k] = -1.0;
    if (!is_cast_piece(pieces[k])) continue;
    if (s == 1u) {
      // The march pass queued the pixel because its one sample's march found
      // nothing: no need to march again.
      need = 1u;
      continue;
    }
    vec3 o, d;
    make_ray(vec2(px) + sample_offset(k, s), o, d);
    bool more;
    ts[k] = march_depth(o, d, pieces[k], more);
    if (more) need |= 1u << k;
  }
  while (need != 0u) {
    uint k = uint(findLSB(need));
    need &= need - 1u;
    vec3 o, d;
    make_ray(vec2(px) + sample_offset(k, s), o, d);
    ts[k] = search_depth(o, d, pieces[k]);
  }
  for (uint k = 0u; k < n; ++k) {
    if (pieces[k].x < 0.0) {
      acc.rgb += fp.background;
      continue;
    }
    vec3 o, d;
    make_ray(vec2(px) + sample_offset(k, s), o, d);
    shade_sample(o, d, pieces[k], pieces[k].y < 0.0 ? pieces[k].x : ts[k], acc);
  }
  float ns = float(n);
  write_pixel(px, vec4(acc.rgb / ns, acc.hits / ns), vec4(acc.zmin, acc.nmin));
  flush_work(px);
}
