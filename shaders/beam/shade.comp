// Last step of the beam caster: one invocation per pixel. Each of the
// pixel's samples that the last grid marked with a found piece is a hit
// (the beam proved the surface may be in its frustum, even where it misses
// the sample's centre ray); one the probe settled (shaders/beam/probe.comp)
// is a hit at the root it found. A cast piece's depth is refined along the
// centre ray from the piece's near end: F is sampled on the centre ray at
// steps of one piece length through the piece and a window past it (at
// grazing incidence the centre ray's root can lie many piece lengths behind
// the nearest point of the frustum), and the first sign change is refined
// to float resolution. (Growing the steps was cheaper but jumped over lobes
// thinner than a step, into a later root.) With no sign change (a zero
// without one, such as F = G^2, or a lobe thinner than a step), the interval
// search of shaders/common/ray_search.glsl over the window and then on to
// the box's far side. Where the centre ray finds no root at all (a feature
// thinner than the beam), the piece's middle is the depth. Coverage is the
// fraction of hit samples, the colour the coverage-weighted shade over the
// background. Only pixels with a hit sample are written, each with its
// coverage in the coverage plane, which the host fills with zeros first; a
// pixel of coverage 0 there is the background (Pixel in
// shaders/common/types.h).
//
// Four passes, each its own pipeline holding only the code it runs
// (BC_SHADE_PASS): lavapipe runs all the code a shader holds on every lane,
// whatever the lanes' branches take (measured: the march compiled out of
// the per-pixel pass made it 10 ms faster at 512^2), and divergence costs
// per subgroup. In the order they run:
//  0: every pixel (2D grid): a pixel with a cast piece is appended to the
//     march queue, the others with a hit sample to the hits queue. With one
//     sample per pixel there is no pass 0: the probe and the last grid
//     queued the hits;
//  3: the hits queue (1D, indirect): shading at the probe's roots;
//  1: the march queue: the march along the centre ray; a pixel whose march
//     finds no sign change goes on to the search queue;
//  2: the search queue: the march again for every sample, then the
//     interval search for the samples whose march found no sign change;
//  5: instead of 2 with one sample per pixel (and subgroup ballots): the
//     interval searches in persistent invocations that refill.
// The hits pass is built for 1 or 2 samples per pixel side (BC_SHADE_SPP,
// the host's choice per frame): straight-line code, without loops over the
// pixel's samples. Measured at 512^2 (then in the per-pixel pass), the same
// frames bit for bit in 46-71% of the time: at 1 bpp torus 14.0 -> 8.5 ms,
// Kummer 17.4 -> 8.1, blobs 12.9 -> 5.9; at 4 bpp Kummer 27.6 -> 14.5,
// torus 37.8 -> 26.7. The samples per side are a uniform lavapipe did not
// specialise on, and its loops cost per iteration whatever they hold.
// (Passes 1 and 2, over a few thousand pixels, gained nothing at 1 bpp:
// BC_SHADE_SPP 0, loops. Pass 0 runs only with 2 samples per side, and is
// built for it.)
#if BC_SHADE_PASS == 5
#extension GL_KHR_shader_subgroup_ballot : require
#extension GL_KHR_shader_subgroup_vote : require
#endif
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(std140, set = 0, binding = 0) uniform U { FrameParams fp; };
// The camera's fields, read from a storage buffer copy (see FrameParams).
layout(std430, set = 0, binding = 6) readonly buffer Cam { FrameParams cam; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { Pixel pixels[]; };
layout(std430, set = 0, binding = 2) buffer C { uint counters[]; };
layout(std430, set = 0, binding = 3) readonly buffer S { vec2 samples[]; };
// Pixel queues: read at bp.queue.x (passes 3, 1, 2) counted in slot
// bp.slots.x; appended at bp.queue.y (passes 0, 1) counting in slot
// bp.slots.y, and by pass 0 at bp.queue.w counting in slot bp.slots.z.
layout(std430, set = 0, binding = 4) buffer Q { uvec2 queue[]; };
// Work map (bp.work.x == 1): per pixel, shading's interval evaluations at
// bp.work.y and its point evaluations one image further; pass 0 sets them (with
// one sample per pixel the work map's fill does), the later passes add their own
// (each pixel has one writer per pass).
layout(std430, set = 0, binding = 5) buffer Wk { uint work[]; };
layout(push_constant) uniform P { BeamPass bp; };
// The coverage plane: one float per pixel, zero unless the pixel is written.
layout(std430, set = 0, binding = 7) writeonly buffer Cov { float covered[]; };

// Writes pixel px and its coverage.
void write_pixel(uvec2 px, vec4 rgba, vec4 zn) {
  uint k = px.y * fp.size.x + px.x;
  pixels[k] = Pixel(rgba, zn);
  covered[k] = rgba.w;
}

#include "common/ray_search.glsl"
#include "common/grid.glsl"

// This invocation's tallies: to the frame's counters and the work map.
void flush_work(uvec2 px) {
  flush_counters();
  if (bp.work.x != 1u) return;
  uint k = bp.work.y + px.y * fp.size.x + px.x, n = fp.size.x * fp.size.y;
  if (BC_SHADE_PASS != 0) {  // not the pixel's first pass
    work[k] += g_interval_evals;
    work[k + n] += g_point_evals;
  } else {
    work[k] = g_interval_evals;
    work[k + n] = g_point_evals;
  }
}

// Appends pixel px to the queue at `offset` counted in counter slot `slot`
// (a queue that holds every pixel, each appended once, so it is never full:
// false if it were, and the next pass's argument pass counts it, args.comp).
bool append(uint offset, uint slot, uvec2 px) {
  uint at = atomicAdd(counters[slot], 1u);
  if (at >= bp.queue.z) return false;
  queue[offset + at] = uvec2(px.y * fp.size.x + px.x, 0u);
  return true;
}

// Sample k (row by row) of a pixel with s x s samples: its column and row
// (s is 1 or 2, so k % s and k / s are a mask and a shift: common/grid.glsl),
// and where it lies in the pixel.
uvec2 sample_xy_in_pixel(uint k, uint s) { return uvec2(k & (s - 1u), k >> (s - 1u)); }
vec2 sample_offset(uint k, uint s) { return (vec2(sample_xy_in_pixel(k, s)) + 0.5) / float(s); }

// A piece the last grid cast (x, y >= 0), not a root the probe found (y < 0)
// nor the background (x < 0).
bool is_cast_piece(vec2 piece) { return piece.x >= 0.0 && piece.y >= 0.0; }

// What a pixel's samples add up to.
struct Acc {
  vec3 rgb;
  float hits, zmin;
  vec3 nmin;
};

#if BC_SHADE_PASS == 1 || BC_SHADE_PASS == 2 || BC_SHADE_PASS == 5
// The part of a cast piece's centre ray o + t d to look at: from the piece's
// near end through a window of fp.window piece lengths past it (c), and the
// ray's exit from the box (t1). False if the ray misses the box.
bool piece_window(vec3 o, vec3 d, vec2 piece, out float a, out float c, out float t1) {
  float t0;
  bool in_box = clip(o, d, t0, t1);
  a = max(piece.x, t0);
  c = min(piece.y + fp.window * (piece.y - piece.x), t1);
  return in_box && a <= c;
}

// The march: F at steps of one piece length through the window, the first
// sign change refined to float resolution (after the march: inside it,
// lavapipe would run the refinement's code at every step). -1 if none; then
// `more` says the interval search should look (the window is not empty).
float march_depth(vec3 o, vec3 d, vec2 piece, out bool more) {
  float a, c, t1;
  more = false;
  if (!piece_window(o, d, piece, a, c, t1)) return -1.0;
  float step = piece.y - piece.x;
  float ta = a, fa = f_at(o, d, a), tb = a, fb = fa;
  bool change = false;
  for (;;) {
    tb = min(ta + step, c);
    fb = f_at(o, d, tb);
    change = fa * fb <= 0.0;
    if (change || tb >= c) break;
    ta = tb;
    fa = fb;
  }
  if (change) return refine_sign_change(o, d, ta, tb, fa, fb);
  more = true;
  return -1.0;
}
#endif

#if BC_SHADE_PASS == 2 || BC_SHADE_PASS == 5
// The level a search of a segment `len` long starts at (shaders/common/
// ray_search.glsl): its nearest segment at least `per` piece lengths long
// (piece_len each), level 4 at most; the segments after it double in
// length. A window search starts with 2 piece lengths, a far search with
// 16: the window's centre ray passes within a pixel of the surface at the
// piece, where the nodes above keep 0 and the search must descend through
// them anyway. Measured at 512^2, 1 bpp, against searches from the root
// (the same frames bit for bit on the five benchmark scenes: the leaves met
// were the same): the search pass's interval evaluations 16% fewer on Barth
// and the torus, 14% on Kummer, and the pass 10-18% faster (Barth 7.7 ->
// 6.9 ms, Kummer 6.7 -> 5.8, blobs 2.2 -> 1.8, in a slow spell). A first
// segment of 1 piece length in the window, or of 4, 8 or 32 in the far
// search, was no better. A NaN ratio compares false: level 0.
const float kWindowFirstSegment = 2.0, kFarFirstSegment = 16.0;  // piece lengths
uint start_level(float len, float piece_len, float per) {
  float r = len / (per * piece_len);
  return uint(r >= 2.0) + uint(r >= 4.0) + uint(r >= 8.0) + uint(r >= 16.0);
}
#endif

#if BC_SHADE_PASS == 2
// The interval search: the first root in the window, if any. None: the
// piece may be a false one (interval overestimation near a singular point
// or in a fold) in front of the surface the centre ray does meet, so search
// on to the box's far side before settling for the piece's middle (which
// made 1% of Kummer's fully covered pixels 10-30% too near). One call site
// in a loop: each call inlines the whole search, and the second runs only
// where a lane needs it.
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
#endif

// Adds a hit sample to the pixel's sums: the shade at depth t on its centre
// ray (no root, t < 0: the piece's middle).
void shade_sample(vec3 o, vec3 d, vec2 piece, float t, inout Acc acc) {
  if (t < 0.0) t = 0.5 * (piece.x + piece.y);
  vec3 p = o + t * d;
  vec3 nrm = surface_normal(p, d);
  acc.rgb += shade(nrm, d);
  acc.hits += 1.0;
  float z = length(p - g_eye);
  if (z < acc.zmin) {
    acc.zmin = z;
    acc.nmin = nrm;
  }
}

// Adds the sample at `offset` in pixel px, whose piece is `piece`: the
// background, or the shade at its depth on the sample's centre ray (the
// probe's root; in pass 1 the march from a cast piece). False if pass 1
// deferred the pixel to the search (no sign change).
bool add_sample(uvec2 px, vec2 offset, vec2 piece, inout Acc acc) {
  if (piece.x < 0.0) {
    acc.rgb += fp.background;
    return true;
  }
  vec3 o, d;
  make_ray(vec2(px) + offset, o, d);
  float t = piece.y < 0.0 ? piece.x : -1.0;  // a root the probe found
#if BC_SHADE_PASS == 1
  bool more = false;
  if (t < 0.0) t = march_depth(o, d, piece, more);
  if (more && append(bp.queue.y, bp.slots.y, px)) {
    flush_work(px);
    return false;
  }
#endif
  // (The hits pass meets a cast piece only if the march queue was full.)
  shade_sample(o, d, piece, t, acc);
  return true;
}

#if BC_SHADE_PASS == 0
// Pass 0: a pixel with a cast piece goes to the march queue (bp.queue.y,
// counted in slot bp.slots.y), one whose every hit sample is a root the
// probe found to the hits queue (bp.queue.w, slot bp.slots.z); one with no
// hit sample is not written (coverage 0: the background). This pass runs no
// evaluator: lavapipe runs all of a shader's code on every lane, so shading
// the hits in the same pass cost every background pixel the gradient's and
// the shade's code. (Reading the samples is most of this pass's time: with
// one sample per pixel it does not run.)
void main() {
  uvec2 px = gl_GlobalInvocationID.xy;
  if (px.x >= fp.size.x || px.y >= fp.size.y) return;
#if BC_SHADE_SPP != 2
#error "pass 0 runs with 2 samples per pixel side (with 1, the probe and the last grid queue the hits)"
#endif
  // Straight-line reads of the four samples (loops over them on the
  // uniform samples per side took 8-30% longer: Kummer 17.3 -> 11.7 ms at
  // 4 bpp, torus 12.8 -> 11.8, Barth 12.5 -> 11.5, the same frames).
  uint row = 2u * fp.size.x, k = 2u * px.y * row + 2u * px.x;
  vec2 p00 = samples[k], p10 = samples[k + 1u], p01 = samples[k + row], p11 = samples[k + row + 1u];
  bool hit = p00.x >= 0.0 || p10.x >= 0.0 || p01.x >= 0.0 || p11.x >= 0.0;
  bool cast_piece = is_cast_piece(p00) || is_cast_piece(p10) || is_cast_piece(p01) || is_cast_piece(p11);
  bool queued = hit && append(cast_piece ? bp.queue.y : bp.queue.w, cast_piece ? bp.slots.y : bp.slots.z, px);
  if (hit && !queued)
    // (A full queue, which cannot happen, leaves a hit pixel flat: the surface colour, covered.)
    write_pixel(px, vec4(fp.color, 1.0), vec4(0.0, 0.0, 0.0, 1.0));
  flush_work(px);
}
#elif BC_SHADE_PASS == 5
// Pass 5, the search pass with one sample per pixel: the searches of pass 2
// (search_depth: the window, then on to the box's far side), each pixel's
// a state its lane steps (RaySearch, shaders/common/ray_search.glsl), in
// persistent invocations that refill as the casts do (cast.comp's main):
// once at most bp.level.w lanes still search, the idle ones take their next
// pixel or go on to their far search. One invocation per pixel left 53-61%
// of the lanes' search steps idle (Barth, Kummer 512^2): searches differ in
// length by tens of nodes, and most go on to the far search.
void main() {
  load_camera();
  uint count = min(counters[bp.slots.x], bp.grid.w);
  uint lanes = gl_NumWorkGroups.x * (kLocalSide2D * kLocalSide2D);
  uint i = gl_WorkGroupID.x * (kLocalSide2D * kLocalSide2D) + gl_LocalInvocationIndex;
  bool live = false, fin = false;
  RaySearch srch;
  uvec2 px = uvec2(0u);
  vec2 piece = vec2(0.0);
  float c = 0.0, t1 = 0.0;
  bool far = false;
  uint iv0 = 0u, pt0 = 0u;  // this invocation's evaluation counts when the pixel started
  for (;;) {
    if (!live && i < count) {
      uint pixel = queue[bp.queue.x + i].x;
      i += lanes;
      px = grid_xy(pixel, fp.size.x);
      piece = samples[pixel];
      vec3 o, d;
      make_ray(vec2(px) + 0.5, o, d);
      float a;
      piece_window(o, d, piece, a, c, t1);  // not empty: the march pass queued the pixel
      srch = search_begin(o, d, a, c, start_level(c - a, piece.y - piece.x, kWindowFirstSegment));
      far = false;
      iv0 = g_interval_evals;
      pt0 = g_point_evals;
      live = true;
    }
    if (subgroupAll(!live)) break;
    if (live) {
      for (;;) {
        fin = search_step(srch);
        if (fin || subgroupBallotBitCount(subgroupBallot(true)) <= bp.level.w) break;
      }
    }
    if (fin) {
      fin = false;
      float t = search_end(srch);
      if (t < 0.0 && !far && c < t1) {  // nothing in the window: on to the far side
        srch = search_begin(srch.o, srch.d, c, t1, start_level(t1 - c, piece.y - piece.x, kFarFirstSegment));
        far = true;
        continue;
      }
      Acc acc = Acc(vec3(0.0), 0.0, uintBitsToFloat(0x7f800000u), vec3(0.0));
      shade_sample(srch.o, srch.d, piece, t, acc);
      write_pixel(px, vec4(acc.rgb, acc.hits), vec4(acc.zmin, acc.nmin));
      if (bp.work.x == 1u) {
        uint k = bp.work.y + px.y * fp.size.x + px.x;
        work[k] += g_interval_evals - iv0;
        work[k + fp.size.x * fp.size.y] += g_point_evals - pt0;
      }
      live = false;
    }
  }
  flush_counters();
}
#else
// Passes 3 (hits), 1 (march) and 2 (search): one pixel of the queue at
// bp.queue.x (counted in slot bp.slots.x) per invocation.
void main() {
  load_camera();
  uint q = gl_WorkGroupID.x * (kLocalSide2D * kLocalSide2D) + gl_LocalInvocationIndex;
  if (q >= min(counters[bp.slots.x], bp.grid.w)) return;
  uvec2 entry = queue[bp.queue.x + q];
  // With one sample per pixel the march queue holds an entry per beam of the
  // last grid, ~0u where the beam found nothing (see finish_beam in cast.comp).
  if (entry.x == ~0u) return;
  uvec2 px = grid_xy(entry.x, fp.size.x);
  Acc acc = Acc(vec3(0.0), 0.0, uintBitsToFloat(0x7f800000u), vec3(0.0));
#if BC_SHADE_SPP == 1
  // Only the hits pass is built for one sample per pixel: the probe queued
  // the pixel with its root.
  add_sample(px, vec2(0.5), vec2(uintBitsToFloat(entry.y), -1.0), acc);
  float ns = 1.0;
#elif BC_SHADE_SPP == 2
  // The four samples in the order of the loops below (row by row).
  uint row = 2u * fp.size.x, k = 2u * px.y * row + 2u * px.x;
  vec2 p00 = samples[k], p10 = samples[k + 1u], p01 = samples[k + row], p11 = samples[k + row + 1u];
  if (!add_sample(px, vec2(0.25, 0.25), p00, acc) || !add_sample(px, vec2(0.75, 0.25), p10, acc) ||
      !add_sample(px, vec2(0.25, 0.75), p01, acc) || !add_sample(px, vec2(0.75, 0.75), p11, acc))
    return;
  float ns = 4.0;
#elif BC_SHADE_PASS == 2
  // The search pass: first every sample's march, then the interval search
  // for the samples that need it, one at a time (the loop runs as often as
  // the subgroup's lane with the most such samples, where a search inside
  // the loop over all samples ran the search's code for every sample), then
  // the shading. Measured at 4 bpp, 512^2, the same frames: the pass took
  // 22.5 -> 14.7 ms on Kummer, 28.2 -> 16.3 on Barth, 4.3 -> 2.2 on torus,
  // 9.6 -> 4.7 on tangle, 6.7 -> 3.6 on blobs; at 1 bpp level.
  uint s = fp.samples_per_side, n = s * s, need = 0u;
  vec2 pieces[4];
  float ts[4];
  for (uint k = 0u; k < n; ++k) {
    uvec2 sample_xy = px * s + sample_xy_in_pixel(k, s);
    pieces[k] = samples[sample_xy.y * (fp.size.x * s) + sample_xy.x];
    ts[k] = -1.0;
    if (!is_cast_piece(pieces[k])) continue;
    if (s == 1u) {
      // The march pass queued the pixel because its one sample's march found
      // nothing: no need to march again (Barth, Kummer 512^2: the pass took
      // 0.2-0.3 ms less, the same frames).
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
#else
#if BC_SHADE_PASS == 3
#error "the hits pass is built for 1 or 2 samples per pixel side (BC_SHADE_SPP)"
#endif
  uint s = fp.samples_per_side;
  for (uint j = 0u; j < s; ++j)
    for (uint i = 0u; i < s; ++i) {
      uvec2 sample_xy = px * s + uvec2(i, j);
      vec2 piece = samples[sample_xy.y * (fp.size.x * s) + sample_xy.x];
      if (!add_sample(px, sample_offset(j * s + i, s), piece, acc)) return;
    }
  float ns = float(s * s);
#endif
  write_pixel(px, vec4(acc.rgb / ns, acc.hits / ns), vec4(acc.zmin, acc.nmin));
  flush_work(px);
}
#endif
