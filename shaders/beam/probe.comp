// The centre-ray probe (a shortcut into docs/spec.md §1's last step), run on
// the queue of a grid of small beams (BeamOptions::probe_side samples wide
// at most, and no more samples than a subgroup has lanes) before that grid
// is cast. A sign change of F along a sample's centre ray proves a
// surface point inside the sample's frustum, so its one-sample beam would
// find a piece there: the sample is a hit without any beam.
//
// Theory. One invocation per sample of each queued beam. F is sampled on
// the centre ray from the beam's start (its parent's piece's near end:
// everything nearer is proven empty) at steps of one sample's
// precision-limit length, over the parent's piece (2 x side steps) and
// fp.probe_steps steps more, up to the first sign change. When every sample of a
// beam finds one, the beam is settled: its samples take those roots, refined
// to float resolution (shading uses them as found), and it is not cast.
// Otherwise (a silhouette, a feature thinner than a sample, a root further
// back, a zero without a sign change) the beam goes on unchanged to this
// grid's cast queue. So the hit samples are those the beams alone report,
// while the inside of a smooth surface costs a few point evaluations per
// sample instead of a dozen interval and mean-value evaluations on each grid
// below. (Probing beams wider than 2 samples settles few of them: their
// starts come from grids without the mean-value form, many pieces in front
// of the surface.)
#extension GL_KHR_shader_subgroup_vote : require
#extension GL_KHR_shader_subgroup_ballot : require
layout(local_size_x = kLocalSize1D) in;
layout(std140, set = 0, binding = kBeamBindParams) uniform U { FrameParams fp; };
layout(std430, set = 0, binding = kBeamBindQueue) buffer Q { uvec2 queue[]; };  // in: pc.in_queue; to cast: pc.cast_queue
layout(std430, set = 0, binding = kBeamBindCounters) buffer C { uint counters[]; };
layout(std430, set = 0, binding = kBeamBindSamples) writeonly buffer S { vec2 samples[]; };  // (t, -1): a root found
// Work map (pc.work_map == 1): the probe's point evaluations, one cell per
// sample, summed over the grids that probed it.
layout(std430, set = 0, binding = kBeamBindWork) buffer Wk { uint work[]; };
// The camera's fields, read from a storage buffer copy (see FrameParams).
layout(std430, set = 0, binding = kBeamBindCamera) readonly buffer Cam { FrameParams cam; };
layout(push_constant) uniform P { ProbePass pc; };

#include "common/ray_common.glsl"

// The centre ray through sample `cell` (o + t d) and the first step of it,
// from depth w0 at `steps` steps of the one-sample precision length, over
// which F changes sign: br = (ta, tb, F(ta), F(tb)); false if none.
bool probe_ray(uvec2 cell, float w0, float steps, out vec3 o, out vec3 d, out vec4 br) {
  // A one-sample beam's width at depth w is w * slope (perspective) or slope
  // (orthographic), as in cast.comp.
  bool ortho = fp.ortho != 0u;
  float slope = 2.0 * fp.half_height / (float(fp.samples_per_side) * float(fp.size.y));
  float step = fp.fine_precision * (ortho ? slope : slope * max(w0, 0.0));
  make_ray((vec2(cell) + 0.5) / float(fp.samples_per_side), o, d);
  br = vec4(0.0);
  float t0, t1;
  if (!(step > 0.0) || !clip(o, d, t0, t1)) return false;
  float a = max(w0, t0), c = min(w0 + steps * step, t1);
  if (!(a < c)) return false;
  float ta = a, fa = f_at(o, d, a);
  for (;;) {
    float tb = min(ta + step, c), fb = f_at(o, d, tb);
    if (fa * fb <= 0.0) {
      br = vec4(ta, tb, fa, fb);
      return true;
    }
    if (tb >= c) return false;
    ta = tb;
    fa = fb;
  }
}

void main() {
  load_camera();
  // Invocation j: sample j % side^2 (row-major) of queued beam j / side^2,
  // by shifts and masks (side is a power of two: see common/grid.glsl).
  uint side = pc.side, per_beam = side * side, j = gl_GlobalInvocationID.x;
  uint log_side = uint(findMSB(side)), sub = j & (per_beam - 1u), beam = j >> (2u * log_side);
  bool first = sub == 0u;
  bool valid = beam < min(counters[pc.count_slot], pc.in_capacity);
  uvec2 q = valid ? queue[pc.in_queue + beam] : uvec2(0u);
  uvec2 cell = uvec2(q.x & 0xffffu, q.x >> 16) * side + uvec2(sub & (side - 1u), sub >> log_side);
  bool inside = valid && cell.x < pc.grid_size.x && cell.y < pc.grid_size.y;  // past the image's edge: nothing to do
  float w0 = max(uintBitsToFloat(q.y), g_depths.x);
  vec3 o, d;
  vec4 br;
  bool found = inside && probe_ray(cell, w0, 2.0 * float(side) + fp.probe_steps, o, d, br);
  // Whether every sample of the beam found a root: one ballot, as a beam's
  // samples are consecutive lanes of one subgroup (the host probes beams of
  // at most a subgroup's lanes, a power of two, so they never straddle
  // two), cheaper than counting in shared memory between two barriers.
  // Vulkan does not promise that a
  // subgroup holds consecutive invocations in order; where one does not
  // (every lane's j minus its lane index differs), no beam is settled: all
  // are cast, as without the probe.
  uint lane0 = gl_SubgroupInvocationID - sub;  // the lane of the beam's sample 0
  uvec4 unsettled = subgroupBallot(inside && !found);
  bool in_order = subgroupAllEqual(j - gl_SubgroupInvocationID) &&
                  ((j - gl_SubgroupInvocationID) & (per_beam - 1u)) == 0u && (gl_SubgroupSize & (per_beam - 1u)) == 0u;
  uint mask = per_beam >= 32u ? ~0u : (1u << per_beam) - 1u;
  bool settled = in_order && ((unsettled[(lane0 >> 5) & 3u] >> (lane0 & 31u)) & mask) == 0u;
  if (!valid) return;
  // Only a settled beam's brackets are refined (an unsettled one's samples
  // are probed again, or cast, on the next grid).
  float root = settled && inside ? refine_sign_change(o, d, br.x, br.y, br.z, br.w) : -1.0;
#if BC_PROBE_HITS_QUEUE
  // One sample per pixel (its own pipeline): the settled pixels go to
  // shading's hits queue at pc.hits_queue (see BeamScheduler::record) with
  // their root, so no pass reads their samples, which are not written, and
  // the queue's count is the number of samples settled; one atomic per
  // subgroup. The queue holds a pixel each (the sample grid's cells) and
  // each is settled once; an entry past that would not be stored, and the
  // hits pass's argument pass counts it. (A pipeline per mode: neither runs
  // the other's stores and counter.)
  uvec4 to_hits = subgroupBallot(settled && inside);
  uint n_hits = subgroupBallotBitCount(to_hits), hits0 = 0u;
  if (subgroupElect() && n_hits > 0u) hits0 = atomicAdd(counters[kCounterQueue + kHitsSlot], n_hits);
  hits0 = subgroupBroadcastFirst(hits0);
  uint at_hits = hits0 + subgroupBallotExclusiveBitCount(to_hits);
  if (settled && inside && at_hits < pc.grid_size.x * pc.grid_size.y)
    queue[pc.hits_queue + at_hits] = uvec2(cell.y * pc.grid_size.x + cell.x, floatBitsToUint(root));
#else
  if (settled && inside) samples[cell.y * pc.grid_size.x + cell.x] = vec2(root, -1.0);
#endif
  flush_counters();
  if (inside && pc.work_map == 1u) work[pc.work_offset + cell.y * pc.grid_size.x + cell.x] += g_point_evals;
  if (settled) {
#if !BC_PROBE_HITS_QUEUE
    uvec2 origin = uvec2(q.x & 0xffffu, q.x >> 16) * side;
    uvec2 n = min(uvec2(side), pc.grid_size - origin);  // its samples inside the image
    if (first) atomicAdd(counters[kCounterProbeResolved], n.x * n.y);
#endif
    return;
  }
  if (!first) return;
  // The cast queue holds every cell of this grid, and each is queued once,
  // so it is never full; an entry past the capacity would not be stored,
  // and the cast's argument pass counts it (args.comp).
  uint slot = atomicAdd(counters[pc.cast_slot], 1u);
  if (slot < pc.cast_capacity) queue[pc.cast_queue + slot] = q;
}
