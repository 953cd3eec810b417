// Structs and constants shared by the C++ host and the GLSL passes: one
// definition, included by both (niagara-style). Members are vec4/uvec4 only,
// so std140/std430 and C++ agree without padding rules; the host
// static_asserts the sizes (engine/render/gpu_types.h).
#ifndef BC_TYPES_H
#define BC_TYPES_H

#ifdef __cplusplus
#include <glm/glm.hpp>
namespace beamcast::gpu {
using vec4 = glm::vec4;
using uvec4 = glm::uvec4;
#define BC_CONST inline constexpr unsigned
#else
#define BC_CONST const uint
#endif

// Invocations per workgroup for 1D passes; 64 = 8 subgroups of lavapipe's 8
// lanes, and a common multiple of NVIDIA's 32 and AMD's 64.
BC_CONST kLocalSize1D = 64;
// Workgroup side for 2D (per-pixel) passes: 8x8 = 64 invocations, square so a
// subgroup holds neighbouring pixels (less divergence).
BC_CONST kLocalSide2D = 8;

// Persistent passes (the casts, shading's refilling search) give each lane
// at most this many beams or pixels: lavapipe ends every loop of an
// invocation once its loops have run 65535 iterations in all
// (LP_MAX_TGSI_LOOP_ITERATIONS, Mesa 22.3), so a lane must not sum too many
// searches; 64 keeps ~30-step searches at ~2000 iterations and leaves
// typical 512^2 grids on the host's group count (BeamOptions::cast_groups).
BC_CONST kPersistentItems = 64;

// Deepest level of a depth-first search along depth (ray segments and beam
// pieces): at 24, node offsets idx * width stay exact in float (idx < 2^24),
// so neighbouring pieces share their end point bit for bit.
BC_CONST kMaxSearchLevel = 24;
// Interval evaluations per invocation of the throughput mode of
// shaders/eval/eval.comp (`beamcast bench-eval`): enough to hide the cost of
// the invocation and its one store.
BC_CONST kThroughputEvals = 64;

// Slots of the counter buffer (uint atomics), read back for the statistics.
BC_CONST kCounterIntervalEvals = 0;
BC_CONST kCounterPointEvals = 1;
BC_CONST kCounterUndecided = 2;  // beams whose search ran out of budget (the beam caster's casts)
BC_CONST kCounterSingular = 3;   // hits whose gradient vanished (fallback normal)
BC_CONST kCounterOverflow = 4;   // queue entries that found no room (counted by the argument passes, args.comp)
BC_CONST kCounterMeanValueEvals = 5;  // the casts' tight-form evaluations: mean-value (an interval gradient) or affine
// Samples the centre-ray probe settled (no beam cast for them), with more
// than one sample per pixel; with one, shading's hits queue counts them.
BC_CONST kCounterProbeResolved = 6;
// Centre-ray searches that ran out of budget (`--method ray`, the beam
// caster's shading): counted apart from the beams, so each is checked alone.
BC_CONST kCounterUndecidedSearch = 7;
BC_CONST kCounterQueue = 8;      // + level: beams pushed into the queue of that level
// Grids of the beam caster: 16-sample tiles refine to 1 sample in 5 levels;
// 16 slots leave room for 2^15-sample tiles.
BC_CONST kMaxBeamLevels = 16;
// Queue-count slots (and args entries) of shading's march, search and hits
// queues (shaders/beam/shade.comp): no grid uses the last three levels.
BC_CONST kMarchSlot = kMaxBeamLevels - 1;
BC_CONST kSearchSlot = kMaxBeamLevels - 2;
BC_CONST kShadeSlot = kMaxBeamLevels - 3;
BC_CONST kCounterLevelEvals = kCounterQueue + kMaxBeamLevels;  // + level: interval evaluations of that grid
// + level: beams of a probed grid that the probe could not settle (then cast)
BC_CONST kCounterProbeCast = kCounterLevelEvals + kMaxBeamLevels;
BC_CONST kCounterCount = kCounterProbeCast + kMaxBeamLevels;
// Widest beams the centre-ray probe handles (the device's subgroups may allow
// fewer: a beam's samples must fit one subgroup, see beam.cpp).
BC_CONST kMaxProbeSide = 8;

// Per-frame parameters of a render pass, bound twice: as a uniform buffer
// (fp) and as a read-only storage buffer (cam). Shaders read the camera's
// fields (eye, forward, right and up .xyz, tol.zw) from cam only. lavapipe
// specialises a shader on the uniform values its loops and branches read
// ("inline uniforms", ~2.5x faster frames) and recompiles when they change:
// read from the uniform buffer, a moving camera cost a 1.5 s recompile per
// frame (torus, 512^2). The other fields change only with the settings.
// Passes copy the camera into registers at the top of main (load_camera in
// shaders/common/camera.glsl): see there why.
struct FrameParams {
  vec4 eye;         // xyz: eye E; w: 0 perspective, 1 orthographic
  vec4 forward;     // xyz: f; w: k = tan(fovy/2) (perspective) or height/2 (ortho)
  vec4 right;       // xyz: r; w: aspect W/H
  vec4 up;          // xyz: u; w: near (rays start at view depth w >= near)
  vec4 box_lo;      // xyz: bounds minimum
  vec4 box_hi;      // xyz: bounds maximum
  vec4 color;       // xyz: surface colour (linear)
  vec4 background;  // xyz: background colour (linear)
  vec4 light;       // xyz: unit direction towards the light
  uvec4 size;       // x: width, y: height, z: samples per pixel side (1 or 2),
                    // w: uniform steps along each ray (--method sample)
  vec4 tol;         // x: leaf depth extent relative to depth; y: search budget (nodes);
                    // z, w: smallest and largest view depth of the scene box's corners
  vec4 beam;        // x: precision-limit factor (a piece is small when its depth extent
                    //    is at most x times the beam's width there); y: centre-ray window;
                    // z: the factor for grids of beams wider than one sample
                    //    (BeamOptions::coarse_precision times x)
};

// Push constants of one beam-casting pass (shaders/beam/cast.comp, args.comp).
struct BeamPass {
  uvec4 level;  // x: level (0 = the first grid), y: beam side in samples,
                // z: 1 on the first grid (beams come from the tile grid, not a queue),
                // w: refill threshold: a subgroup starts new beams in its idle lanes
                //    once at most w lanes still search (0: when none does; cast.comp)
  uvec4 queue;  // x: offset of the input queue, y: offset of the output queue,
                // z: capacity of the output queue, w: first-grid tiles per row
  uvec4 grid;   // x: first-grid tile count, y, z: sample grid width, height (pixels * side),
                // w: capacity of the input queue
  uvec4 work;   // per-beam work map (RenderOptions::work_map): x: 1 to record it;
                // y: this pass's offset in the work buffer; z: cells per row of this grid;
                // w (one sample per pixel, cast and probe): where shading's pixel queues
                // begin in the queue buffer (hits, then march, width * height each); 0: none
  uvec4 slots;  // x: the counter slot holding a queue-fed pass's beam count;
                // y, z, w: args.comp turns counter slot y, times w invocations per
                // beam (0: 1), into the indirect arguments at entry z
};

// Parameters of the evaluation pass (`beamcast eval`, property tests).
struct EvalParams {
  uvec4 count;  // x: number of boxes / points
};

// One output pixel of a render. The beam caster writes only hit pixels,
// each with its coverage in a plane of one float per pixel that starts the
// frame as zeros; the host reads a pixel whose coverage there is 0 as the
// background colour, Z = +inf, N = 0, whatever the pixel holds
// (Renderer::render, BeamScheduler::covered).
struct Pixel {
  vec4 rgba;  // linear colour composited over the background; a: coverage
  vec4 zn;    // x: distance eye→hit (+inf on a miss); yzw: unit normal (0 on a miss)
};

#ifdef __cplusplus
}  // namespace beamcast::gpu
#endif
#endif
