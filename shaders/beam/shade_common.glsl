// Last step of the beam caster, shared by its shading passes
// (shade_pixels, shade_hits, shade_march, shade_search,
// shade_search_refill.comp). Expects `pc` (the pass's push constants, with
// work_map and work_offset) declared by the including pass.
//
// Theory. Each of a pixel's samples that the last grid marked with a found
// piece is a hit (the beam proved the surface may be in its frustum, even
// where it misses the sample's centre ray); one the probe settled
// (shaders/beam/probe.comp) is a hit at the root it found. A cast piece's
// depth is refined along the centre ray from the piece's near end: F is
// sampled on the centre ray at steps of one piece length through the piece
// and a window past it (at grazing incidence the centre ray's root can lie
// many piece lengths behind the nearest point of the frustum), and the
// first sign change is refined to float resolution. (Growing the steps
// jumped over lobes thinner than a step, into a later root.) With no sign
// change (a zero without one, such as F = G^2, or a lobe thinner than a
// step), the interval search of shaders/common/ray_search.glsl over the
// window and then on to the box's far side. Where the centre ray finds no
// root at all (a feature thinner than the beam), the piece's middle is the
// depth. Coverage is the fraction of hit samples, the colour the
// coverage-weighted shade over the background.
//
// Practice. Only pixels with a hit sample are written, each with its
// coverage in the coverage plane, which the host fills with zeros first; a
// pixel of coverage 0 there is the background (Pixel in
// shaders/common/types.h). Each pass is its own pipeline holding only the
// code it runs: lavapipe runs all the code a shader holds on every lane,
// whatever the lanes' branches take, and divergence costs per subgroup. In
// the order they run:
//  shade_pixels: every pixel, with 2x2 samples per pixel: a pixel with a
//    cast piece goes to the march queue, the others with a hit sample to
//    the hits queue (with one sample per pixel the probe and the last grid
//    queue them, so no pass reads every pixel's samples);
//  shade_hits: the hits queue: shading at the probe's roots;
//  shade_march: the march along the centre ray; a pixel whose march finds
//    no sign change goes on to the search queue;
//  shade_search: the march again for every sample, then the interval
//    search for the samples whose march found no sign change;
//  shade_search_refill: instead, with one sample per pixel (and subgroup
//    ballots): the interval searches in persistent invocations that refill.
layout(std140, set = 0, binding = kBeamBindParams) uniform U { FrameParams fp; };
// The camera's fields, read from a storage buffer copy (see FrameParams).
layout(std430, set = 0, binding = kBeamBindCamera) readonly buffer Cam { FrameParams cam; };
layout(std430, set = 0, binding = kBeamBindPixels) writeonly buffer Out { Pixel pixels[]; };
layout(std430, set = 0, binding = kBeamBindCounters) buffer C { uint counters[]; };
layout(std430, set = 0, binding = kBeamBindSamples) readonly buffer S { vec2 samples[]; };
// Pixel queues (QueueLayout): a pass reads its input at pc.in_queue
// (counted in slot pc.count_slot) and appends to the next pass's.
layout(std430, set = 0, binding = kBeamBindQueue) buffer Q { uvec2 queue[]; };
// Work map (pc.work_map == 1): per pixel, shading's interval evaluations at
// pc.work_offset and its point evaluations one image further; the first
// pass sets them (with one sample per pixel the work map's fill does), the
// later passes add their own (each pixel has one writer per pass).
layout(std430, set = 0, binding = kBeamBindWork) buffer Wk { uint work[]; };
// The coverage plane: one float per pixel, zero unless the pixel is written
// (the search's retry reads it: ShadeSearchPass::skip_written).
layout(std430, set = 0, binding = kBeamBindCoverage) buffer Cov { float covered[]; };

// Writes pixel px and its coverage.
void write_pixel(uvec2 px, vec4 rgba, vec4 zn) {
  uint k = px.y * fp.size.x + px.x;
  pixels[k] = Pixel(rgba, zn);
  covered[k] = rgba.w;
}

#include "common/ray_search.glsl"
#include "common/grid.glsl"

// This invocation's tallies: to the frame's counters, and added to the
// pixel's work-map cells (a pass after the first).
void flush_work(uvec2 px) {
  flush_counters();
  if (pc.work_map != 1u) return;
  uint k = pc.work_offset + px.y * fp.size.x + px.x, n = fp.size.x * fp.size.y;
  work[k] += g_interval_evals;
  work[k + n] += g_point_evals;
}

// Appends pixel px to the queue at `offset` counted in counter slot `slot`
// (a queue that holds every pixel, each appended once, so it is never full:
// false if it were, and the next pass's argument pass counts it, args.comp).
bool append(uint offset, uint slot, uint capacity, uvec2 px) {
  uint at = atomicAdd(counters[slot], 1u);
  if (at >= capacity) return false;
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
// At most kMaxMarchSteps steps (the loop allowance): a longer window is left
// to the interval search, which covers all of it.
float march_depth(vec3 o, vec3 d, vec2 piece, out bool more) {
  float a, c, t1;
  more = false;
  if (!piece_window(o, d, piece, a, c, t1)) return -1.0;
  float step = piece.y - piece.x;
  float ta = a, fa = f_at(o, d, a), tb = a, fb = fa;
  bool change = false;
  for (uint k = 1u;; ++k) {
    tb = min(ta + step, c);
    fb = f_at(o, d, tb);
    change = fa * fb <= 0.0;
    if (change || tb >= c || k >= kMaxMarchSteps) break;
    ta = tb;
    fa = fb;
  }
  if (change) return refine_sign_change(o, d, ta, tb, fa, fb);
  more = true;
  return -1.0;
}

// The level a search of a segment `len` long starts at (shaders/common/
// ray_search.glsl): its nearest segment at least `per` piece lengths long
// (piece_len each), level 4 at most; the segments after it double in
// length. A window search starts with 2 piece lengths, a far search with
// 16: the window's centre ray passes within a pixel of the surface at the
// piece, where the nodes above keep 0 and the search must descend through
// them anyway (the leaves met are the same as from the root). A NaN ratio
// compares false: level 0.
const float kWindowFirstSegment = 2.0, kFarFirstSegment = 16.0;  // piece lengths
uint start_level(float len, float piece_len, float per) {
  float r = len / (per * piece_len);
  return uint(r >= 2.0) + uint(r >= 4.0) + uint(r >= 8.0) + uint(r >= 16.0);
}

// Adds a hit sample to the pixel's sums: the shade at depth t on its centre
// ray (no root, t < 0: the piece's middle).
void shade_sample(vec3 o, vec3 d, vec2 piece, float t, inout Acc acc) {
  const bool root = t >= 0.0;
  if (!root) t = 0.5 * (piece.x + piece.y);
  vec3 p = o + t * d;
  bool matte;
  vec3 nrm = surface_normal(o, d, t, root, matte);
  acc.rgb += shade(nrm, d, matte);
  acc.hits += 1.0;
  float z = length(p - g_eye);
  if (z < acc.zmin) {
    acc.zmin = z;
    acc.nmin = nrm;
  }
}

// Adds the sample at `offset` in pixel px, whose piece is `piece`: the
// background, or the shade at its depth on the sample's centre ray (the
// probe's root; a cast piece's middle, which the hits pass meets only if
// the march queue was full).
void add_sample(uvec2 px, vec2 offset, vec2 piece, inout Acc acc) {
  if (piece.x < 0.0) {
    acc.rgb += fp.background;
    return;
  }
  vec3 o, d;
  make_ray(vec2(px) + offset, o, d);
  float t = piece.y < 0.0 ? piece.x : -1.0;  // a root the probe found
  shade_sample(o, d, piece, t, acc);
}

// This invocation's entry of a queue pass's input (at `offset`, counted in
// slot `slot`), false past the count.
bool queue_entry(uint offset, uint slot, uint capacity, out uvec2 entry) {
  uint q = gl_WorkGroupID.x * (kLocalSide2D * kLocalSide2D) + gl_LocalInvocationIndex;
  if (q >= min(counters[slot], capacity)) return false;
  entry = queue[offset + q];
  return true;
}

Acc no_samples() { return Acc(vec3(0.0), 0.0, uintBitsToFloat(0x7f800000u), vec3(0.0)); }
