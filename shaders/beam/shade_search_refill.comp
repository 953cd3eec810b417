// The interval search with one sample per pixel (shade_common.glsl): the
// searches of shade_search.comp (the window, then on to the box's far
// side), each pixel's a state its lane steps (RaySearch,
// shaders/common/ray_search.glsl), in persistent invocations that refill as
// the casts do (cast.comp's main): once at most pc.refill_lanes lanes still
// search, the idle ones take their next pixel or go on to their far search.
// Searches differ in length by tens of nodes, and most go on to the far
// search: with one invocation per pixel, most of the lanes' steps idle.
#extension GL_KHR_shader_subgroup_ballot : require
#extension GL_KHR_shader_subgroup_vote : require
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(push_constant) uniform P { ShadeSearchPass pc; };
#include "beam/shade_common.glsl"

// Loop allowance: every lane runs every iteration of both loops (a lane with
// nothing to step idles in the inner one), so g_loops counts the subgroup's
// iterations, as lavapipe's limit does, and is the same on every lane. Each
// outer iteration also passes the refinement's loop (search_end below): at
// least one iteration of the limit's even where no lane refines, as every
// loop in a branch no lane takes, and the normal's (surface_normal). Once g_loops reaches kRefillLoopCap the
// invocation stops, leaving its pixel in progress and those it has not taken
// unwritten; the retry pass (shade_search.comp, one pixel per invocation)
// searches every pixel of the queue this pass did not write, from its start
// under the same node cap. So a pixel's outcome does not depend on which
// pixels shared its subgroup (which follows thread timing), and a subgroup
// the device's limit cuts short of the count (loops no pass counts: see
// loop_allowance_spent) loses no pixel either.
const uint kRefillLoopCap = kLoopAllowance - 2u * (kRefineIterations + kNormalSteps + 2u);

void main() {
  load_camera();
  // shade_search.comp's cap with one sample per pixel, the retry's.
  g_search_cap = search_cap(2u, kMaxMarchSteps + kRefineIterations + kNormalSteps + 16u);
  uint count = min(counters[pc.count_slot], pc.in_capacity);
  uint lanes = gl_NumWorkGroups.x * (kLocalSide2D * kLocalSide2D);
  uint i = gl_WorkGroupID.x * (kLocalSide2D * kLocalSide2D) + gl_LocalInvocationIndex;
  bool live = false, fin = false;
  RaySearch srch;
  uint pixel = 0u;
  uvec2 px = uvec2(0u);
  vec2 piece = vec2(0.0);
  float c = 0.0, t1 = 0.0;
  bool far = false;
  uint iv0 = 0u, pt0 = 0u;  // this invocation's evaluation counts when the pixel started
  for (;;) {
    g_loops += 2u + kNormalSteps;  // this iteration, the refinement loop's pass and the normal's
    if (g_loops >= kRefillLoopCap) break;
    if (!live && i < count) {
      pixel = queue[pc.in_queue + i].x;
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
    // The lanes that step are those of the original refill: a lane leaves
    // off when its search is over, all once at most pc.refill_lanes step
    // (or the allowance is spent).
    for (;;) {
      g_loops++;
      if (live && !fin) fin = search_step(srch);
      if (subgroupBallotBitCount(subgroupBallot(live && !fin)) <= pc.refill_lanes || g_loops >= kRefillLoopCap) break;
    }
    if (subgroupAny(fin && srch.refine)) g_loops += kRefineIterations;
    if (fin) {
      fin = false;
      float t = search_end(srch);
      if (t < 0.0 && !far && c < t1) {  // nothing in the window: on to the far side
        srch = search_begin(srch.o, srch.d, c, t1, start_level(t1 - c, piece.y - piece.x, kFarFirstSegment));
        far = true;
        continue;
      }
      Acc acc = no_samples();
      shade_sample(srch.o, srch.d, piece, t, acc);
      write_pixel(px, vec4(acc.rgb, acc.hits), vec4(acc.zmin, acc.nmin));
      if (pc.work_map == 1u) {
        uint k = pc.work_offset + px.y * fp.size.x + px.x;
        work[k] += g_interval_evals - iv0;
        work[k + fp.size.x * fp.size.y] += g_point_evals - pt0;
      }
      live = false;
    }
  }
  flush_counters();
}
