// One grid of the beam caster (docs/spec.md §1, the slides' "casting step"):
// one invocation per beam. A beam is a square of the sample grid, `side`
// samples wide (a sample is a pixel, or a quarter pixel with 4 beams per
// pixel), and a depth range; its frustum piece is boxed by the interval
// extension of the inverse projection, clipped to the scene box, and
// discarded when F's interval over that box excludes 0 (root containment).
//
// Theory. Along depth, [w0, w1] (the depths at which the beam can meet the
// scene box, beam_box_depths, from its parent's piece on) is the root of a
// binary tree of pieces, nearer half first. The depth-first search keeps its
// whole state in the heap-numbered node n (root 1, children 2n, 2n+1):
// descend n <- 2n when a piece passes the test and is not yet small; after a
// rejected piece strip the trailing 1-bits of n and add one; the search ends
// when that carries back to the root. A piece is small at the beam's
// precision limit: its depth extent is at most `precision` times the beam's
// width at that depth, since bisecting further in depth no longer tightens
// the world box. The first small piece that passes is the beam's
// approximation of the surface. (Grids above the last stop at
// BeamOptions::coarse_precision of that, half: their pieces are only where
// their children start, and a tighter start saves the children's and the
// probe's steps.)
// The root containment test's enclosure of F over a piece (BC_CAST_FORM,
// the host's choice per pipeline):
//  affine: polynomial formulas, every grid: the affine form of F in the beam's
//     own coordinates (depth, x and y across the beam; af_coord below,
//     shaders/lib/affine.glsl), whose excess shrinks with the square of the
//     piece, from one pass over the formula, intersected with the natural
//     extension (see piece_may_hold_surface);
//  mean-value: other formulas, beams up to BeamOptions::mean_value_max_side samples
//     wide: the natural extension, and where it keeps 0 the mean-value form
//     (see mean_value_in_beam), whose excess also shrinks with the square of
//     the piece but needs an interval gradient;
//  natural: other formulas, wider beams: the natural extension alone (the inlined
//     interval-gradient code would slow every node of their searches).
// Without a quadratic form a one-pixel beam's piece can pass 20-30 piece
// lengths in front of the surface, fattening silhouettes and leaving the
// depth to a long search.
// A beam that found a piece pushes its four 2x2 children into the next
// grid's queue, each to search from the piece's near end (everything nearer
// was proven empty for the parent, so for the children). A child's surface
// is most likely inside its parent's piece, so a child searches segments of
// growing length from there: the parent piece's length, then a quarter
// longer each time (kSegmentGrowth), each segment one tree of the
// depth-first search; on the last grid (one-sample beams) it writes the
// piece to the samples buffer for shading.
// Children of one beam are pushed together, so neighbouring beams share a
// subgroup (divergence costs per 8-lane subgroup on lavapipe).
#if BC_CAST_REFILL
#extension GL_KHR_shader_subgroup_ballot : require
#extension GL_KHR_shader_subgroup_vote : require
#endif
layout(local_size_x = kLocalSize1D) in;
layout(std140, set = 0, binding = kBeamBindParams) uniform U { FrameParams fp; };
// The camera's fields, read from a storage buffer copy (see FrameParams).
layout(std430, set = 0, binding = kBeamBindCamera) readonly buffer Cam { FrameParams cam; };
layout(std430, set = 0, binding = kBeamBindQueue) buffer Q { uvec2 queue[]; };  // QueueLayout's regions
layout(std430, set = 0, binding = kBeamBindCounters) buffer C { uint counters[]; };
layout(std430, set = 0, binding = kBeamBindSamples) buffer S { vec2 samples[]; };  // found piece per sample; x < 0: none
// Work map (pc.work_map == 1): per grid, one cell per beam of that grid, set
// by that beam alone: its interval evaluations, natural plus mean-value.
layout(std430, set = 0, binding = kBeamBindWork) writeonly buffer Wk { uint work[]; };
layout(push_constant) uniform P { CastPass pc; };

// This invocation's tallies, added to the frame's counters once at its end
// (an atomic at the budget check, a branch no lane takes, would still cost
// at every node).
uint g_interval_evals = 0u, g_mean_value_evals = 0u, g_undecided = 0u;
#if BC_CAST_PRUNE
// Pruning (natural form; BC_CAST_PRUNE where F has a min or max), on two
// levels: each beam first evaluates F once over its whole search region,
// from its start depth to the far side of the scene box, with g_record set,
// which records in the choices (bc_ch*, the generated bc_f_interval_pruned)
// the sides of each min/max that win nowhere in that region (a region
// whose enclosure excludes 0 ends the beam); then the root of each
// segment's tree (the whole segment) records from those choices what wins
// nowhere in the segment. Every piece of a tree lies in its segment, every
// segment in the region, so there the pruned enclosure is the full one
// (docs/soundness.md, "Pruning"). g_prune_evals: the regions' evaluations,
// counted apart from the search's interval evaluations.
bool g_record = false;
uint g_prune_evals = 0u;
#endif
// The loop allowance (kLoopAllowance, shaders/common/types.h): the loop
// iterations counted so far (the subgroup's, with refills: see main), and
// the count at which every search still going is left undecided. After it,
// each beam a lane still has costs an outer and an inner iteration, which
// the rest of the allowance pays for.
uint g_loops = 0u;
const uint kCastLoopCap = kLoopAllowance - 2u * (kPersistentItems + 2u);
#include "common/camera.glsl"
#include "common/grid.glsl"
vec3 g_lat0, g_lat1;  // k*a*r and k*u (the lateral steps of a ray per unit sx, sy), in float

// A beam's world points are A + w B with A, B interval vectors fixed per beam:
// perspective A = E, B = f + sx*k*a*r + sy*k*u; orthographic A = E +
// sx*(h/2)*a*r + sy*(h/2)*u, B = f. Computed once per beam, outside the
// depth search.
struct BeamRays {
  vec2 ax, ay, az, bx, by, bz;
  vec3 ma, mb;  // the magnitudes of A's and B's coordinates (for ray_box)
};
BeamRays beam_rays(vec2 SX, vec2 SY) {
  vec3 e = g_eye, f = g_forward, lat0 = g_lat0, lat1 = g_lat1;
  vec2 ox = i_add(i_mul_s(SX, lat0.x), i_mul_s(SY, lat1.x));
  vec2 oy = i_add(i_mul_s(SX, lat0.y), i_mul_s(SY, lat1.y));
  vec2 oz = i_add(i_mul_s(SX, lat0.z), i_mul_s(SY, lat1.z));
  BeamRays r;
  if (fp.ortho == 0u)
    r = BeamRays(vec2(e.x), vec2(e.y), vec2(e.z), i_add(vec2(f.x), ox), i_add(vec2(f.y), oy), i_add(vec2(f.z), oz),
                 vec3(0.0), vec3(0.0));
  else
    r = BeamRays(i_add(vec2(e.x), ox), i_add(vec2(e.y), oy), i_add(vec2(e.z), oz), vec2(f.x), vec2(f.y), vec2(f.z),
                 vec3(0.0), vec3(0.0));
  r.ma = vec3(iv_mag(r.ax), iv_mag(r.ay), iv_mag(r.az));
  r.mb = vec3(iv_mag(r.bx), iv_mag(r.by), iv_mag(r.bz));
  return r;
}

// The depths w >= 0 at which the beam's points A + w B can lie in the
// scene box, one axis at a time (so an outer bound): on axis i the
// coordinates form [a.x + w b.x, a.y + w b.y], which meets [lo, hi] where
// w b.x <= hi - a.x and w b.y >= lo - a.y, a half-line each. Each bound
// is rounded outward. Empty (x > y) where the beam misses the box. (Tighter
// than the box's depth range: the clip in piece_may_hold_surface would
// reject the pieces beyond the box's exit one by one.)
vec2 beam_box_depths(BeamRays br) {
  vec2 wr = vec2(0.0, IV_INF);
  vec2 A[3] = vec2[3](br.ax, br.ay, br.az), B[3] = vec2[3](br.bx, br.by, br.bz);
  for (int i = 0; i < 3; ++i) {
    float lo = fp.box_lo[i], hi = fp.box_hi[i];
    vec2 a = A[i], b = B[i];
    float p = up(hi - a.x), q = dn(lo - a.y);
    if (b.x > 0.0) wr.y = min(wr.y, up(p / b.x));
    else if (b.x < 0.0) wr.x = max(wr.x, dn(p / b.x));
    else if (p < 0.0) wr = vec2(1.0, 0.0);
    if (b.y > 0.0) wr.x = max(wr.x, dn(q / b.y));
    else if (b.y < 0.0) wr.y = min(wr.y, up(q / b.y));
    else if (q > 0.0) wr = vec2(1.0, 0.0);
  }
  return wr;
}

// One coordinate of the box of A + w B over w in W (W >= 0), with ma, mb
// the magnitudes of A's and B's: the end points a + w b in float (two
// roundings each: within 2^-23 (ma + W.y mb) of exact, and FLT_MIN per
// flushed product), widened once by twice that and an ulp. It replaced
// an interval product and sum, each rounded outward (see the deferred
// rounding note above mean_value_in_beam).
vec2 ray_box(vec2 a, vec2 b, float ma, float mb, vec2 W) {
  float lo = a.x + min(W.x * b.x, W.y * b.x), hi = a.y + max(W.x * b.y, W.y * b.y);
  float e = (ma + W.y * mb) * (2.0 * IV_EPS) + 2.0 * IV_MINN;
  return vec2(dnw(lo, 1.0, e), upw(hi, 1.0, e));
}

// What the form needs of the beam alone, set once per beam (start_beam):
// lavapipe runs a loop's whole body at every step, so per-beam work left in
// the search costs at every node.
struct BeamCentre {
  BeamRays mr;  // the rays through the rectangle's centre (m_sx, m_sy): point intervals (mean-value form)
  float hx, hy;  // half-widths of the rectangle: SX - m_sx and SY - m_sy lie in [-h, h]
  vec2 m;  // (m_sx, m_sy)
};

#if BC_CAST_FORM != BC_CAST_FORM_NATURAL
BeamCentre beam_centre(vec2 SX, vec2 SY) {
  vec2 m = vec2(0.5 * (SX.x + SX.y), 0.5 * (SY.x + SY.y));
  vec2 dx = i_sub(SX, vec2(m.x)), dy = i_sub(SY, vec2(m.y));
#if BC_CAST_FORM == BC_CAST_FORM_MEAN_VALUE
  BeamRays mr = beam_rays(vec2(m.x), vec2(m.y));
#else
  BeamRays mr;
#endif
  return BeamCentre(mr, max(-dx.x, dx.y), max(-dy.x, dy.y), m);
}
#endif

#if BC_CAST_FORM == BC_CAST_FORM_AFFINE
// One world coordinate of the piece as an affine form in the symbols
// (depth, sx, sy): w = mw + hw e0, sx = m.x + hx e1, sy = m.y + hy e2. e, f,
// l0, l1: that coordinate of the eye, the forward axis and the two lateral
// steps. Perspective: e + w (f + sx l0 + sy l1), whose product w * (hx e1
// l0 + hy e2 l1) leaves hw (|hx l0| + |hy l1|) to the remainder;
// orthographic: e + sx l0 + sy l1 + w f, exactly linear. Rounding: each
// component within 4 ulps of its terms' magnitudes (at most 4 ops deep).
AF af_coord(float e, float f, float l0, float l1, BeamCentre c, float mw, float hw) {
  float bx = c.hx * l0, by = c.hy * l1;
  if (fp.ortho == 0u) {
    float b = f + c.m.x * l0 + c.m.y * l1;
    float mb = abs(f) + abs(c.m.x * l0) + abs(c.m.y * l1);
    AF a = AF(e + mw * b, vec3(hw * b, mw * bx, mw * by), 0.0);
    float t = abs(e) + mw * mb + hw * mb + mw * (abs(bx) + abs(by));
    a.r = af_up(hw * (abs(bx) + abs(by)) + (4.0 * IV_EPS) * t);
    return a;
  }
  float t = abs(e) + abs(c.m.x * l0) + abs(c.m.y * l1) + abs(mw * f);
  AF a = AF(e + c.m.x * l0 + c.m.y * l1 + mw * f, vec3(hw * f, bx, by), 0.0);
  a.r = af_up((4.0 * IV_EPS) * (t + af_l1(a.s)));
  return a;
}
#endif

#if BC_CAST_FORM == BC_CAST_FORM_MEAN_VALUE
// The mean-value form of G = F o P^-1 in the beam's own coordinates: with
// grad F over the piece's world box, G's partial derivatives are
// dG/dw = grad F . B, dG/dsx = grad F . (k*a*r) w (orthographic: without w),
// dG/dsy = grad F . (k*u) w, and
//   G(S) is inside G(m) + dG/dw (W - m_w) + dG/dsx (SX - m_sx) + dG/dsy (SY - m_sy).
// The widths are the beam's (a sample by a sample by the piece's depth), not
// the world box's, which for a slanted beam is several times wider. Each
// offset from the centre lies in a symmetric [-h, h], so each term is
// [-|dG| h, |dG| h] with |dG| the magnitude of the derivative's enclosure
// (exactly what the interval product gives), and the form is G(m) + [-R, R]
// with R = |dG/dw| h_w + |dG/dsx| h_x + |dG/dsy| h_y: nonnegative float
// products and sums, rounded up at the end, where interval products took
// 4 products and 6 comparisons each. (The derivatives themselves stay
// interval dot products: their terms cancel for rays along the surface.)
//
// Deferred rounding for the beam's own arithmetic (as the generated
// evaluators do, engine/codegen/interval_emit.cpp): end points in float,
// widened once by a bound on their rounding error, where interval
// products and sums would each round outward, 16 of them per node.
//
// The magnitude of the interval dot product of three terms (px, py, pz:
// each term's enclosure, its end points products in float): 3 products
// and 2 sums per bound, each off by at most half an ulp of s (the sum of
// the terms' magnitudes), and FLT_MIN per op where tiny products flush to 0.
float mag_of_dot(vec2 px, vec2 py, vec2 pz) {
  vec2 ax = abs(px), ay = abs(py), az = abs(pz);
  float s = max(ax.x, ax.y) + max(ay.x, ay.y) + max(az.x, az.y);
  float lo = min(px.x, px.y) + min(py.x, py.y) + min(pz.x, pz.y);
  float hi = max(px.x, px.y) + max(py.x, py.y) + max(pz.x, pz.y);
  return max(-lo, hi) + (s * (4.0 * IV_EPS) + 8.0 * IV_MINN);
}
// A term's enclosure: an interval times a float, and two intervals.
vec2 prod_s(vec2 a, float b) {
  vec2 p = a * b;
  return vec2(min(p.x, p.y), max(p.x, p.y));
}
vec2 prod_i(vec2 a, vec2 b) {
  vec4 p = a.xxyy * b.xyxy;
  return vec2(min(min(p.x, p.y), min(p.z, p.w)), max(max(p.x, p.y), max(p.z, p.w)));
}
// G(m) = F(q) at the exact centre q = P^-1(m) (inside the piece's box B0
// = X0 x Y0 x Z0, and inside the tiny box T = ray_box at m_w): F at a float
// point p of T and B0 (iv_point_in: so the segment from p to q lies in
// B0), where F(q) = F(p) + grad F(xi) . (q - p) with grad F(xi)
// in g: F(q) is within F(p)'s point bound and sum |g_i| width(T_i). The
// point bound is a float evaluation and its rounding error (a polynomial:
// one float op and one magnitude op per node where the interval evaluation
// on T takes 2-9). (Exact widening keeps the per-op reference: F over T.)
vec2 mean_value_in_beam(vec2 W, BeamRays br, BeamCentre c, IG g, vec2 X0, vec2 Y0, vec2 Z0) {
  // An unbounded derivative: no form (and no 0 * inf in the products below).
  if (!(max(max(iv_mag(g.x), iv_mag(g.y)), iv_mag(g.z)) < IV_INF)) return IV_ENTIRE;
  vec3 l0 = g_lat0, l1 = g_lat1;
  float gr = mag_of_dot(prod_s(g.x, l0.x), prod_s(g.y, l0.y), prod_s(g.z, l0.z));
  float gu = mag_of_dot(prod_s(g.x, l1.x), prod_s(g.y, l1.y), prod_s(g.z, l1.z));
  float dw = mag_of_dot(prod_i(g.x, br.bx), prod_i(g.y, br.by), prod_i(g.z, br.bz));
  float mw = 0.5 * (W.x + W.y);
  // W >= 0 (see piece_may_hold_surface); W.y - mw is exact (Sterbenz).
  float hw = iv_radius(W, mw), sw = fp.ortho == 0u ? W.y : 1.0;
  // 4 roundings at most on the longest chain (sw * hx, * gr, two sums), each
  // within half an ulp: 16 ulps more, and FLT_MIN per op where products
  // of tiny values flush to 0, bound the rest.
  float r = upw(dw * hw + gr * (sw * c.hx) + gu * (sw * c.hy), 16.0, 8.0 * IV_MINN);
  if (isnan(r)) r = IV_INF;  // an unbounded derivative (inf * 0 cannot occur: every h > 0)
  // A tiny box around P^-1(m).
  vec2 TX = ray_box(c.mr.ax, c.mr.bx, c.mr.ma.x, c.mr.mb.x, vec2(mw)),
       TY = ray_box(c.mr.ay, c.mr.by, c.mr.ma.y, c.mr.mb.y, vec2(mw)),
       TZ = ray_box(c.mr.az, c.mr.bz, c.mr.ma.z, c.mr.mb.z, vec2(mw));
#if BC_WIDEN_EXACT
  vec2 gm = bc_f_interval(TX, TY, TZ);  // the per-op reference: F over T itself
  if (iv_is_empty(gm)) return IV_ENTIRE;
  return vec2(dn(gm.x - r), up(gm.y + r));
#else
  vec2 gm = bc_f_point_bound(iv_point_in(TX, TY, TZ, X0, Y0, Z0));
  if (iv_is_empty(gm)) return IV_ENTIRE;
  // 3 widths, 3 products and 3 sums of nonnegative terms, each within half
  // an ulp of the total: 8 ulps more, and FLT_MIN per op for flushes.
  float et = upw(iv_mag(g.x) * (TX.y - TX.x) + iv_mag(g.y) * (TY.y - TY.x) + iv_mag(g.z) * (TZ.y - TZ.x) + r, 8.0,
                 8.0 * IV_MINN);
  return vec2(dn(gm.x - et), up(gm.y + et));
#endif
}
#endif

// Whether the frustum piece of normalised rectangle SX x SY and depths W may
// hold surface: it meets the scene box and F's enclosure there holds 0.
bool piece_may_hold_surface(vec2 W, BeamRays br, BeamCentre c) {
  W.x = max(W.x, 0.0);  // depths are >= near >= 0 (W.x is rounded down from one)
  vec2 X = ray_box(br.ax, br.bx, br.ma.x, br.mb.x, W), Y = ray_box(br.ay, br.by, br.ma.y, br.mb.y, W),
       Z = ray_box(br.az, br.bz, br.ma.z, br.mb.z, W);
#if BC_CAST_FORM == BC_CAST_FORM_MEAN_VALUE
  vec2 X0 = X, Y0 = Y, Z0 = Z;  // the whole piece's box, for the mean-value form
#endif
  // Clip to the scene box: points outside are never surface.
  X = vec2(max(X.x, fp.box_lo.x), min(X.y, fp.box_hi.x));
  Y = vec2(max(Y.x, fp.box_lo.y), min(Y.y, fp.box_hi.y));
  Z = vec2(max(Z.x, fp.box_lo.z), min(Z.y, fp.box_hi.z));
  if (X.x > X.y || Y.x > Y.y || Z.x > Z.y) return false;
  g_interval_evals++;
#if BC_CAST_FORM == BC_CAST_FORM_AFFINE
  // The affine form bounds F over the whole piece, not only its part inside
  // the scene box: a piece that excludes 0 everywhere excludes it there too.
  // It is intersected with the natural extension over the clipped box: on
  // wide pieces a high power of a form whose range is wide (the heart's
  // cube) leaves a remainder far wider than the interval power, and there
  // the natural extension rejects what the form keeps. (Counted as an
  // interval and a mean-value evaluation, as the mean-value form's two are.)
  g_mean_value_evals++;
  float mw = 0.5 * (W.x + W.y), hw = iv_radius(W, mw);
  vec3 e = g_eye, f = g_forward, l0 = g_lat0, l1 = g_lat1;
  vec2 range = af_range(bc_f_affine(af_coord(e.x, f.x, l0.x, l1.x, c, mw, hw), af_coord(e.y, f.y, l0.y, l1.y, c, mw, hw),
                                    af_coord(e.z, f.z, l0.z, l1.z, c, mw, hw)));
  vec2 nat = bc_f_interval(X, Y, Z);
  range = vec2(max(range.x, nat.x), min(range.y, nat.y));
#elif BC_CAST_FORM == BC_CAST_FORM_MEAN_VALUE
  // The natural extension over the whole piece's box is the interval
  // gradient's value part, then the mean-value form in the beam's
  // coordinates confirms. The form bounds G over the whole piece, so its
  // gradient bound is taken over the whole piece's box, not the clipped one:
  // a piece that excludes 0 everywhere excludes it inside the scene box too.
  // (Taking the natural answer on pieces that cross the box's faces fattened
  // silhouettes near them by several pixels, e.g. above the torus's rim, 0.1
  // below its box's top.) lavapipe runs both sides of a branch whatever the
  // lanes take, so a separate natural evaluation on the clipped box first
  // would save nothing and cost one evaluation per node. (Each evaluator
  // call is inlined: one call site each keeps lavapipe's pipeline compile
  // short.)
  g_mean_value_evals++;
  IG g = bc_f_interval_gradient(X0, Y0, Z0);
  // bc_empty: F is undefined on the whole box (some node's argument lies
  // wholly outside its domain), so on the clipped box too.
  if (bc_empty || iv_is_empty(g.v) || !iv_has_zero(g.v)) return false;
  vec2 range = mean_value_in_beam(W, br, c, g, X0, Y0, Z0);
#elif BC_CAST_PRUNE
  vec2 range = bc_f_interval_pruned(X, Y, Z, g_record);
#else
  vec2 range = bc_f_interval(X, Y, Z);
#endif
  return !iv_is_empty(range) && iv_has_zero(range);
}

// How much longer each segment of a child's search is than the last. A
// long segment's piece is a long sliver, slanted in the world, whose box is
// wide on every axis: near the surface it keeps 0 and its tree descends
// node by node, where shorter segments are rejected whole. A quarter
// longer takes fewer evaluations and false hits than doubling, 1.5 or
// 1.125.
const float kSegmentGrowth = 1.25;

// One beam: its cell, rectangle, rays and width, and the state of its
// depth search (the segment [lo, lo + span] and node n of its tree).
struct Beam {
  uvec2 cell;
  vec2 SX, SY;
  BeamRays br;
  BeamCentre centre;  // mean-value grids only
  float slope, w1, lo, seg_len, span;
  float prec;  // this grid's precision-limit factor (fine on one-sample beams, coarse above)
  uint index, n, iter, evals0;  // index in this grid; evals0: the invocation's evaluation count when it started
  vec2 piece;
  bool record;  // pruning: its region's evaluation is still to come
};

// Sets up beam i of this grid and its search from its start depth.
Beam start_beam(uint i) {
  Beam b;
  b.index = i;
  float w_start = fp.near;  // near
  if (pc.first_grid == 1u) {
    b.cell = grid_xy(i, pc.tiles_per_row);
  } else {
    uvec2 q = queue[pc.in_queue + i];
    b.cell = uvec2(q.x & 0xffffu, q.x >> 16);
    w_start = uintBitsToFloat(q.y);
  }
  uint side = pc.side;
  // The beam's rectangle in normalised coordinates, rounded outward so it
  // holds every sample ray of its pixels.
  float spp = float(fp.samples_per_side);  // samples per pixel side
  vec2 p0 = vec2(b.cell * side) / spp, p1 = vec2((b.cell + 1u) * side) / spp;
  vec2 size = vec2(fp.size);
  b.SX = vec2(dn(2.0 * p0.x / size.x - 1.0), up(2.0 * p1.x / size.x - 1.0));
  b.SY = vec2(dn(1.0 - 2.0 * p1.y / size.y), up(1.0 - 2.0 * p0.y / size.y));
  // Its width at depth w: w * slope (perspective) or slope (orthographic).
  b.slope = max((b.SX.y - b.SX.x) * fp.half_height * fp.aspect, (b.SY.y - b.SY.x) * fp.half_height);
  b.br = beam_rays(b.SX, b.SY);
#if BC_CAST_FORM != BC_CAST_FORM_NATURAL
  b.centre = beam_centre(b.SX, b.SY);
#endif
  vec2 wb = beam_box_depths(b.br);
  float w0 = max(max(w_start, g_depths.x), wb.x);
  b.w1 = min(g_depths.y, wb.y);
  // First segment: the whole range on the first grid; for a child, its
  // parent's piece (its parent, a grid wider than one sample, stops at
  // precision fp.coarse_precision of its width, twice the child's).
  b.seg_len = pc.first_grid == 1u ? b.w1 - w0 : 2.0 * fp.coarse_precision * (fp.ortho != 0u ? b.slope : b.slope * max(w0, 0.0));
  b.prec = pc.side > 1u ? fp.coarse_precision : fp.fine_precision;
  b.lo = w0;
  b.span = min(b.seg_len, b.w1 - w0);
  b.n = 1u;
  b.iter = 0u;
  b.evals0 = g_interval_evals + g_mean_value_evals;
  b.piece = vec2(-1.0);
  b.record = false;
#if BC_CAST_PRUNE
  bc_choices_all();
  b.record = true;
#endif
  return b;
}

// One node of the beam's search; true when the search is over (b.piece is
// the piece found, or x < 0: the frustum is empty).
bool search_step(inout Beam b) {
  if (!(b.lo < b.w1)) return true;  // nothing left (or nothing to begin with)
  uint level = uint(findMSB(b.n));
  float w = b.span * exp2(-float(level));
  float wa = b.lo + float(b.n - (1u << level)) * w, wb = wa + w;
  // Out of budget, or of the invocation's loop allowance: undecided,
  // conservatively found (never a miss).
  if (b.iter++ >= fp.budget || g_loops >= kCastLoopCap) {
    g_undecided++;
    b.piece = vec2(wa, b.w1);
    return true;
  }
#if BC_CAST_PRUNE
  // The region's evaluation, through the one call site of the search's
  // (each call inlines the whole evaluator); then a segment's root narrows
  // the region's choices for its tree.
  g_record = b.record || b.n == 1u;
  if (g_record && !b.record) bc_choices_restore();
  uint evals = g_interval_evals;
  bool hold = piece_may_hold_surface(b.record ? vec2(dn(b.lo), up(b.w1)) : vec2(dn(wa), up(wb)), b.br, b.centre);
  if (b.record) {
    b.record = false;
    bc_choices_save();
    g_prune_evals += g_interval_evals - evals;  // counted apart from the search's
    g_interval_evals = evals;
    b.iter--;
    return !hold;
  }
#else
  bool hold = piece_may_hold_surface(vec2(dn(wa), up(wb)), b.br, b.centre);
#endif
  if (hold) {
    float width = fp.ortho != 0u ? b.slope : b.slope * max(wa, 0.0);
    if (w <= b.prec * width || level >= kMaxSearchLevel) {
      b.piece = vec2(wa, wb);
      return true;
    }
    b.n = 2u * b.n;  // descend, nearer half first
    return false;
  }
  b.n = (b.n >> uint(findLSB(~b.n))) + 1u;  // strip trailing 1-bits, add one
  if (b.n != 1u) return false;
  // Carried past the root: this segment is empty. The next one is a
  // quarter longer (segments never shrink below the first: w0 may be ~0).
  b.seg_len = max(b.seg_len, b.span);
  b.lo += b.seg_len;
  b.seg_len *= kSegmentGrowth;
  b.span = min(b.seg_len, b.w1 - b.lo);
  b.n = 1u;
  return !(b.lo < b.w1);
}

// A finished beam: its work-map cell, then its samples (last grid) or its
// children pushed together into the next grid's queue.
void finish_beam(Beam b) {
  if (pc.work_map == 1u) work[pc.work_offset + b.cell.y * pc.work_row + b.cell.x] = g_interval_evals + g_mean_value_evals - b.evals0;
  if (pc.last_grid == 1u) {
    // One sample per pixel: the beam's entry in shading's march queue, at its
    // own index, so the march and search passes meet the pixels in this
    // grid's (spatially coherent) order, not in the order the beams finished
    // (with refills, see main); ~0u for a background beam (the march pass
    // skips it).
    uint pixel = b.cell.y * pc.grid_size.x + b.cell.x;
    if (pc.march_queue != 0u) queue[pc.march_queue + b.index] = uvec2(b.piece.x < 0.0 ? ~0u : pixel, 0u);
    if (b.piece.x >= 0.0) samples[pixel] = b.piece;
    return;
  }
  if (b.piece.x < 0.0) return;  // background
  // Push the children that lie in the image, together, in row order:
  // (x, y), then (x + 1, y) and (x, y + 1) where they lie in it, then
  // (x + 1, y + 1). Straight-line stores: a loop over the children into a
  // local array would cost at every refill (a finish runs at each).
  // The queue holds every cell of the next grid, and each cell has one
  // parent, so a push always finds room; one past the capacity would not be
  // stored, and the next grid's argument pass counts it (args.comp).
  uint child_side = pc.side / 2u;
  uvec2 k0 = 2u * b.cell;
  bool ex = (k0.x + 1u) * child_side < pc.grid_size.x, ey = (k0.y + 1u) * child_side < pc.grid_size.y;
  uint base = atomicAdd(counters[kCounterQueue + pc.level + 1u], (ex ? 2u : 1u) * (ey ? 2u : 1u));
  uint at = pc.out_queue + base, end = pc.out_queue + pc.out_capacity, start = floatBitsToUint(b.piece.x);
  uint at2 = at + (ex ? 2u : 1u);  // where (x, y + 1) goes
  if (at < end) queue[at] = uvec2(k0.x | (k0.y << 16), start);
  if (ex && at + 1u < end) queue[at + 1u] = uvec2((k0.x + 1u) | (k0.y << 16), start);
  if (ey && at2 < end) queue[at2] = uvec2(k0.x | ((k0.y + 1u) << 16), start);
  if (ex && ey && at + 3u < end) queue[at + 3u] = uvec2((k0.x + 1u) | ((k0.y + 1u) << 16), start);
}

// Persistent invocations: the grid may be dispatched with fewer invocations
// than beams (BeamOptions::cast_groups, see beam.cpp). Invocation j casts
// beams j, j + L, j + 2L, ... (L invocations in all) one after another, so
// the lanes of a subgroup each sum the lengths of many searches and finish
// closer together than with one search each (with one beam per invocation
// half of the lanes' steps idle). (Taking the next beam from an atomic
// counter instead balanced better but lost a few beams per frame on
// lavapipe: an atomic inside this loop.)
// Refills (BC_CAST_REFILL, where the device has subgroup ballots): a lane
// whose search is over waits for the subgroup only until no more than
// pc.refill_lanes lanes still search; then every idle lane starts its next
// beam and the subgroup steps on (0: each lane waits for the subgroup's
// longest search). The host refills on the grids the probe ran on, whose
// beams are the ones it could not settle, with the most uneven searches.
// Start and finish run at every refill, so refilling at every finished
// search is no faster than waiting. Which beam
// a lane takes next does not depend on the other lanes, so the frame does
// not either (nor on whether the subgroup's lanes run together).
void main() {
  load_camera();
#if BC_CAST_PRUNE
  bc_ops = 0u;
#endif
  g_lat0 = (fp.half_height * fp.aspect) * g_right;
  g_lat1 = fp.half_height * g_up;
  uint count = pc.first_grid == 1u ? pc.tile_count : min(counters[pc.count_slot], pc.in_capacity);
  uint lanes = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  // The first grid's beam count, in its slot like every later grid's (the
  // march pass reads the last grid's: with 1-px tiles the first grid is it).
  if (pc.first_grid == 1u && gl_GlobalInvocationID.x == 0u) counters[kCounterQueue] = count;
#if BC_CAST_REFILL
  // Every lane runs every iteration of both loops (a lane with nothing to
  // step idles in the inner one), so g_loops counts the subgroup's
  // iterations, as lavapipe's limit does, and is the same on every lane:
  // the cap then cuts the searches of all lanes at once.
  uint i = gl_GlobalInvocationID.x;
  bool live = false, fin = false;
  Beam b;
  for (;;) {
    g_loops++;
    if (!live && i < count) {
      b = start_beam(i);
      i += lanes;
      live = true;
    }
    if (subgroupAll(!live)) break;
    // The lanes that step are those of a refill: a lane leaves off when its
    // search is over, all once at most pc.refill_lanes step.
    for (;;) {
      g_loops++;
      if (live && !fin) fin = search_step(b);
      if (subgroupBallotBitCount(subgroupBallot(live && !fin)) <= pc.refill_lanes) break;
    }
    if (fin) {
      finish_beam(b);
      live = false;
      fin = false;
    }
  }
  // Cut by the device's own loop limit (loops no pass counts, such as an
  // evaluator's: loop_allowance_spent): the beam in progress is undecided
  // from its segment's start, never lost. (Beams the lane had not taken
  // yet are: docs/spec.md §7.)
  if (live && loop_allowance_spent()) {
    if (!fin) {
      g_undecided++;
      b.piece = vec2(b.lo, b.w1);
    }
    finish_beam(b);
  }
#else
  // Without subgroup votes the count is the lane's own (the device's loops
  // have no known limit; the count still bounds each lane's work).
  for (uint i = gl_GlobalInvocationID.x; i < count; i += lanes) {
    g_loops++;
    Beam b = start_beam(i);
    for (;;) {
      g_loops++;
      if (search_step(b)) break;
    }
    finish_beam(b);
  }
#endif
  if (g_interval_evals > 0u) {
    atomicAdd(counters[kCounterIntervalEvals], g_interval_evals);
    atomicAdd(counters[kCounterLevelEvals + pc.level], g_interval_evals);
  }
  if (g_mean_value_evals > 0u) atomicAdd(counters[kCounterMeanValueEvals], g_mean_value_evals);
#if BC_CAST_PRUNE
  // The ops this grid evaluated, in two words (a frame's can pass 2^32).
  if (bc_ops > 0u) {
    uint old = atomicAdd(counters[kCounterLevelOps + 2u * pc.level], bc_ops);
    if (old + bc_ops < old) atomicAdd(counters[kCounterLevelOps + 2u * pc.level + 1u], 1u);
  }
  if (g_prune_evals > 0u) atomicAdd(counters[kCounterPruneEvals + pc.level], g_prune_evals);
#endif
  if (g_undecided > 0u) atomicAdd(counters[kCounterUndecided], g_undecided);
}
