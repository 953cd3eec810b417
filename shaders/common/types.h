// Structs and constants shared by the C++ host and the GLSL passes: one
// definition, included by both (niagara-style). Members are laid out so
// std140/std430 and C++ agree without hidden padding; the host
// static_asserts the sizes and key offsets (engine/pass/gpu_types.h).
#ifndef BC_TYPES_H
#define BC_TYPES_H

#ifdef __cplusplus
#include <cstdint>

#include <glm/glm.hpp>
namespace beamcast::gpu {
using uint = std::uint32_t;
using vec2 = glm::vec2;
using vec3 = glm::vec3;
using vec4 = glm::vec4;
using uvec2 = glm::uvec2;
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

// The loop allowance of one invocation: lavapipe ends every loop of a
// subgroup (its SIMD vector) once that subgroup's loops have run 65535
// iterations in all (LP_MAX_TGSI_LOOP_ITERATIONS, Mesa 22.3), silently, so a
// search cut there would read as finished with no root: a miss. Every pass
// keeps its loops' sum below this (docs/spec.md §7): a pass with a fixed
// number of searches per invocation caps each search at its share
// (search_cap, shaders/common/ray_common.glsl), and the persistent passes
// count the subgroup's iterations and leave what is past the count undecided.
BC_CONST kLoopAllowance = 65535 - 256;  // 256 iterations spare for the loops a pass does not count
// Iterations the passes count for one refinement of a sign change (its 40
// steps, the step that ends the loop and one more).
BC_CONST kRefineIterations = 42;
// Steps of shading's march per sample at most: past them the window is left
// to the interval search, which covers it whole (the `window` knob allows far
// more steps than the allowance).
BC_CONST kMaxMarchSteps = 512;
// Gradient evaluations of a normal at most (surface_normal,
// shaders/common/ray_common.glsl): the one at the hit and up to two Newton
// steps toward the surface where it is not trusted; the passes count them as
// loop iterations.
BC_CONST kNormalSteps = 3;

// Persistent passes (the casts, shading's refilling search) give each lane
// at most this many beams or pixels: their counted iterations cap the
// searches, and what a lane takes after the cap costs a few iterations
// each, which the cap leaves room for; 64 leaves typical 512^2 grids on the
// host's group count (BeamOptions::cast_groups).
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
// queues (shaders/beam/shade_*.comp): no grid uses the last three levels.
BC_CONST kMarchSlot = kMaxBeamLevels - 1;
BC_CONST kSearchSlot = kMaxBeamLevels - 2;
BC_CONST kHitsSlot = kMaxBeamLevels - 3;
BC_CONST kCounterLevelEvals = kCounterQueue + kMaxBeamLevels;  // + level: interval evaluations of that grid
// + level: beams of a probed grid that the probe could not settle (then cast)
BC_CONST kCounterProbeCast = kCounterLevelEvals + kMaxBeamLevels;
// Hits whose normal was not trusted (surface_normal): shaded without the
// highlight, or with the fallback where the gradient vanished.
BC_CONST kCounterWeakNormal = kCounterProbeCast + kMaxBeamLevels;
// Pruning (shaders/beam/cast.comp, BC_CAST_PRUNE): + 2 level, + 2 level + 1:
// the ops that grid's evaluations ran, low and high word; + level: its
// beams' region evaluations (those that record the choices).
BC_CONST kCounterLevelOps = kCounterWeakNormal + 1;
BC_CONST kCounterPruneEvals = kCounterLevelOps + 2u * kMaxBeamLevels;
BC_CONST kCounterCount = kCounterPruneEvals + kMaxBeamLevels;
// The casts' enclosures of F over a piece (shaders/beam/cast.comp's
// BC_CAST_FORM; the host's CastForm): macros, so the GLSL preprocessor
// picks the code by them.
#define BC_CAST_FORM_NATURAL 0     // the natural interval extension
#define BC_CAST_FORM_MEAN_VALUE 1  // confirmed by the mean-value form
#define BC_CAST_FORM_AFFINE 2      // a polynomial's affine form
// Widest beams the centre-ray probe handles (the device's subgroups may allow
// fewer: a beam's samples must fit one subgroup, see beam.cpp).
BC_CONST kMaxProbeSide = 8;

// Per-frame parameters of a render pass, bound twice: as a uniform buffer
// (fp) and as a read-only storage buffer (cam). Shaders read the camera's
// fields (eye, forward, right, up, box_depths) from cam only: lavapipe
// specialises a shader on the uniform values its loops and branches read
// ("inline uniforms") and recompiles when they change, so a moving camera
// read from the uniform buffer would recompile every frame. The other
// fields change only with the settings. Passes copy the camera into
// registers at the top of main (load_camera in shaders/common/camera.glsl).
// Layout: each vec3 starts a 16-byte row and a scalar fills its fourth
// slot, as std140, std430 and C++ (glm::vec3 is 12 bytes) all agree; the
// host checks the offsets (engine/pass/gpu_types.h).
struct FrameParams {
  vec3 eye;               // the eye E
  uint ortho;             // 0 perspective, 1 orthographic
  vec3 forward;           // f, the view axis
  float half_height;      // k: tan(fovy/2) (perspective) or the view's height/2 (orthographic)
  vec3 right;             // r
  float aspect;           // a = W/H
  vec3 up;                // u
  float near;             // rays start at view depth >= near
  vec3 box_lo;            // the scene box's minimum
  float pad0;
  vec3 box_hi;            // the scene box's maximum
  float pad1;
  vec3 color;             // surface colour (linear)
  float pad2;
  vec3 background;        // background colour (linear)
  float pad3;
  vec3 light;             // unit direction towards the light
  float pad4;
  uvec2 size;             // image width, height in pixels
  uint samples_per_side;  // samples per pixel side (1 or 2)
  uint ray_steps;         // uniform steps along each ray (--method sample)
  float depth_tol;        // a leaf's depth extent relative to its depth (--method ray, shading's search)
  uint budget;            // nodes a search may visit before it is undecided
  vec2 box_depths;        // smallest and largest view depth of the scene box's corners
  // Precision-limit factor of the one-sample beams (a piece is small when
  // its depth extent is at most this times the beam's width there).
  float fine_precision;
  float window;            // shading's centre-ray window past a cast piece, in piece lengths
  // The factor for grids of beams wider than one sample
  // (BeamOptions::coarse_precision times fine_precision).
  float coarse_precision;
  float probe_steps;       // the probe's steps past its beam's parent piece
};

// Push constants, one struct per pass, all scalars (and uvec2 at 8-byte
// offsets) so std430 and C++ agree; at most 128 bytes (gpu_types.h).
// Queue offsets are in entries of the queue buffer (QueueLayout), counter
// slots index the counter buffer (kCounter*).

// One grid of beams (shaders/beam/cast.comp).
struct CastPass {
  uint level;          // 0 = the first grid
  uint side;           // beam side in samples
  uint first_grid;     // 1: beams come from the tile grid, not a queue
  uint refill_lanes;   // a subgroup starts new beams once at most this many lanes search (0: none)
  uint in_queue;       // the beams (queue-fed grids)
  uint in_capacity;    // entries the input queue holds
  uint count_slot;     // the counter holding the input queue's count
  uint out_queue;      // where the children go
  uint out_capacity;   // entries the output queue holds
  uint tiles_per_row;  // first-grid tiles per row
  uint tile_count;     // first-grid tiles
  uint work_map;       // 1: record each beam's evaluations (RenderOptions::work_map)
  uvec2 grid_size;     // the sample grid: width, height (pixels * samples per side)
  uint work_offset;    // this grid's cells in the work buffer
  uint work_row;       // work cells per row of this grid
  // Last grid, one sample per pixel: shading's march queue, one entry per
  // beam at the beam's index (0: none; shading's pixel pass queues instead).
  uint march_queue;
  // 1: the last grid (one-sample beams), whose pieces go to shading; else
  // its beams' children go to the next grid. (A push constant, not a
  // pipeline per grid kind: each cast pipeline carries a whole evaluator,
  // and finish_beam's two sides cost little next to the search.)
  uint last_grid;
};

// The centre-ray probe of a grid (shaders/beam/probe.comp).
struct ProbePass {
  uint side;           // beam side in samples (a power of two)
  uint in_queue;       // the grid's beams
  uint in_capacity;
  uint count_slot;     // the counter holding their count
  uvec2 grid_size;     // the sample grid: width, height
  uint cast_queue;     // the beams it does not settle, for the cast
  uint cast_capacity;
  uint cast_slot;      // the counter of the cast queue
  uint work_map;       // 1: record the point evaluations per sample
  uint work_offset;    // the probe's cells in the work buffer (one per sample)
  // One sample per pixel: shading's hits queue, which takes the settled
  // pixels with their roots (the probe's other pipeline writes the samples).
  uint hits_queue;
};

// Turns a queue's count into indirect dispatch arguments (shaders/beam/args.comp).
struct ArgsPass {
  uint count_slot;      // the counter holding the queue's count
  uint capacity;        // entries the queue holds: the count is clamped to it
  uint entry;           // which VkDispatchIndirectCommand of the args buffer to write
  uint per_item;        // invocations per queued item (0: 1)
  uint max_groups;      // at most this many groups (0: no limit; persistent passes)
  uint count_overflow;  // 1: count the entries past the capacity (one args pass per counter does)
};

// Shading (shaders/beam/shade_*.comp; the shared work-map fields first).
// Every pixel, with more than one sample per pixel (shade_pixels.comp).
struct ShadePixelsPass {
  uint work_map;     // 1: record shading's evaluations per pixel
  uint work_offset;  // shading's cells: interval evaluations, then point evaluations, a pixel each
  uint hits_queue;   // pixels whose hit samples are all the probe's roots
  uint hits_slot;
  uint march_queue;  // pixels with a cast piece
  uint march_slot;
  uint capacity;     // entries each queue holds
};
// The hits at the probe's roots (shade_hits.comp).
struct ShadeHitsPass {
  uint work_map, work_offset;
  uint in_queue, in_capacity, count_slot;
};
// The march along the centre ray (shade_march.comp).
struct ShadeMarchPass {
  uint work_map, work_offset;
  uint in_queue, in_capacity, count_slot;
  uint search_queue;  // pixels whose march found no sign change
  uint search_capacity;
  uint search_slot;
};
// The interval search (shade_search.comp, shade_search_refill.comp).
struct ShadeSearchPass {
  uint work_map, work_offset;
  uint in_queue, in_capacity, count_slot;
  uint refill_lanes;  // the refilling pass's threshold, as CastPass's
  // 1: the retry after the refilling pass (one pixel per invocation over the
  // same queue): a pixel that pass wrote (its coverage is set) is skipped.
  uint skip_written;
};

// The regions of the beam caster's queue buffer (entries of a uvec2),
// laid out once per image size by the host (BeamScheduler), which hands
// each pass its regions in its push constants.
struct QueueLayout {
  // Two ping-pong halves, each a cell per sample of the finest grid, which
  // bounds every grid: grid l reads half l % 2 and pushes to the other.
  uint half_capacity;
  uint halves[2];
  // A probed grid's beams that the probe did not settle (a grid of 2-sample
  // beams has at most one per 2x2 samples; the last grid uses the free half).
  uint cast_queue;
  uint cast_capacity;
  // Shading's pixel queues, a pixel each: the hits, the march (both
  // filled as the grids are cast, with one sample per pixel) and the
  // search (the second half, free once the grids are cast).
  uint hits_queue;
  uint march_queue;
  uint search_queue;
  uint pixel_capacity;
  uint entries;  // the buffer's size
};

// Binding indices (set 0), named once: the passes' `layout(binding = ...)`
// and the host's layouts and bind lists use these.
// The per-pixel methods (shaders/ray/ray.comp, shaders/sample/sample.comp).
BC_CONST kRayBindParams = 0;    // FrameParams, uniform
BC_CONST kRayBindPixels = 1;
BC_CONST kRayBindCounters = 2;
BC_CONST kRayBindCamera = 3;    // FrameParams again, storage (the camera's fields)
BC_CONST kRayBindings = 4;
// The beam caster's cast, probe and shading passes: one table, each pass
// declares the bindings it uses.
BC_CONST kBeamBindParams = 0;   // FrameParams, uniform
BC_CONST kBeamBindPixels = 1;   // Pixel per pixel
BC_CONST kBeamBindCounters = 2;
BC_CONST kBeamBindSamples = 3;  // a piece (vec2) per sample
BC_CONST kBeamBindQueue = 4;    // the queue buffer (QueueLayout)
BC_CONST kBeamBindWork = 5;     // the work map
BC_CONST kBeamBindCamera = 6;   // FrameParams again, storage
BC_CONST kBeamBindCoverage = 7; // a float per pixel
BC_CONST kBeamBindings = 8;
// The argument pass (shaders/beam/args.comp).
BC_CONST kArgsBindCounters = 0;
BC_CONST kArgsBindArgs = 1;     // VkDispatchIndirectCommand per entry (uvec4)
BC_CONST kArgsBindings = 2;
// The evaluation pass (shaders/eval/eval.comp).
BC_CONST kEvalBindParams = 0;   // EvalParams, uniform
BC_CONST kEvalBindInputs = 1;
BC_CONST kEvalBindOutputs = 2;
BC_CONST kEvalBindings = 3;

// The parameter buffer (engine/codegen/glsl.h param_buffer_data): a
// formula's [params] live here, not in its code, so a new value is a write
// to this buffer before the next frame. Every pass declares it (the shader
// assembly does) in a set of its own; the host binds it to every kernel.
// vec4 entries: entry 0 the header (x: 1 if every slot's middle is within
// one rounding of its value, as the deferred point arithmetic needs; y: the
// largest slot magnitude, z: the slot count, both for reading back), then from kParamSlotBase per
// slot (a sub-expression of parameters alone, expr.h ParamSlots) its float
// enclosure lo, hi, its middle and its radius.
BC_CONST kParamSet = 1;
BC_CONST kParamBindSlots = 0;
BC_CONST kParamSlotBase = 1;

// Parameters of the evaluation pass (`beamcast eval`, property tests).
struct EvalParams {
  uint count;  // number of boxes / points
  uint pad0, pad1, pad2;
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
