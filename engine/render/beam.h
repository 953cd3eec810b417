// The beam caster's scheduler on the host (`--method beam`). Its parts:
// beam.cpp (the pipelines and their variants), beam_schedule.cpp (the
// buffers and the grids of one frame), beam_shading.cpp (shading's passes),
// beam_work_map.cpp (the per-beam work map).
#pragma once
#include <functional>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "codegen/glsl.h"
#include "pass/pass_kernel.h"
#include "render/beam_options.h"
#include "pass/gpu_types.h"
#include "vk/compute.h"

namespace beamcast {

// The casts' pipeline variants (cast.comp's BC_CAST_FORM; the last grid or
// another is CastPass::last_grid, a push constant).
// The enclosure of F over a piece: the natural extension alone, with the
// mean-value form, or a polynomial's affine form.
enum class CastForm { Natural = BC_CAST_FORM_NATURAL, MeanValue = BC_CAST_FORM_MEAN_VALUE, Affine = BC_CAST_FORM_AFFINE };
// The probe's (probe.comp's BC_PROBE_HITS_QUEUE): it writes the samples it
// settles, or, with one sample per pixel, queues their pixels for shading.
enum class ProbeOutput { Samples = 0, HitsQueue = 1 };

// Formulas of more nodes than this take the natural extension alone in
// the casts and shading's search, not the mean-value form (beam.cpp).
inline constexpr size_t kMeanValueMaxNodes = 400;

class BeamScheduler {
 public:
  BeamScheduler(const vk::Context& ctx, const Expr& e, const ShaderOptions& so, const BeamOptions& bo);
  ~BeamScheduler();

  // Records one frame: the successive grids of beams, then shading, into
  // `rec`. `params` (FrameParams), `pixels` (Pixel per pixel) and `counters`
  // are the renderer's; the queues and samples are sized here from the image.
  // With `work_map`, every beam and every shaded pixel also records its
  // evaluation counts (read them with work_map() after the frame).
  void record(vk::Recorder& rec, const vk::Buffer& params, const vk::Buffer& pixels, const vk::Buffer& counters,
              uint32_t width, uint32_t height, uint32_t samples_per_side, bool work_map = false);
  // Beams cast on each grid, from the counters after the frame.
  std::vector<uint64_t> beams_per_level(const uint32_t* counters) const;
  // Samples the centre-ray probe settled (no one-sample beam cast).
  uint64_t probe_resolved(const uint32_t* counters) const;
  std::vector<uint64_t> evals_per_level(const uint32_t* counters) const;
  // Pruning's counts per grid (empty where the casts do not prune): the ops
  // the casts' evaluations ran, and the beams' region evaluations (which record the choices). full_ops: the ops of one unpruned evaluation (0 without pruning).
  std::vector<uint64_t> ops_per_level(const uint32_t* counters) const;
  std::vector<uint64_t> prune_evals_per_level(const uint32_t* counters) const;
  uint32_t full_ops() const { return prune_ops_; }
  // Per pixel of the last frame recorded with a work map: the interval
  // evaluations spent on it (natural and mean-value; each beam's spread evenly
  // over the pixels it covers, plus shading's) and shading's point evaluations.
  struct WorkMap {
    std::vector<float> interval, point;
  };
  WorkMap work_map() const;
  uint64_t memory_bytes() const;
  // The last frame's coverage plane: per pixel (row by row) the coverage
  // shading wrote with the pixel, 0 where it wrote none (a miss: the pixel
  // buffer holds whatever it held there).
  const float* covered() const;
  // Builds, in parallel, the pipelines that frames of `spp` samples per pixel
  // side use and that are not built yet (record() calls it too).
  void require(uint32_t spp);
  // The pipelines described and not built yet, with the frames that use
  // them (samples per pixel side; 0: all): for measuring what each costs
  // to build (scripts/compile_cost.cpp).
  std::vector<std::pair<PassKernelSpec, uint32_t>> pending_specs() const;
  // The time spent building pipelines so far (the description at
  // construction and every require() that built some).
  double compile_ms() const { return compile_ms_; }
  bool from_cache() const { return from_cache_; }
  const BeamOptions& options() const { return opts_; }
  // Every knob but `pruning` is a uniform or the host's schedule: no
  // pipeline changes. A new `pruning` throws Usage (it needs a new Renderer).
  void set_options(const BeamOptions& bo);
  // New values of the formula's [params] for later frames: a write to the
  // parameter buffer, no pipeline built (set_param_values, expr/expr.h,
  // says what it refuses). Not while a recorded frame is in flight.
  void set_params(const std::map<std::string, double>& params);
  const Expr& expr() const { return expr_; }
  // Pipelines built so far (the description at construction builds none).
  uint64_t pipelines_built() const { return pipelines_built_; }

 private:
  // The image a frame's buffers, layouts and bindings are set up for.
  struct FrameSize {
    uint32_t width = 0, height = 0, spp = 1;  // pixels; samples per pixel side
    uint32_t ws = 0, hs = 0;                  // the sample grid
    uint32_t tile = 0;                        // first-grid beam side, in samples
    uint32_t levels = 0;                      // grids
    uint32_t tiles_x = 0, tiles = 0;          // first-grid tiles per row, in all
  };
  // Sizes the buffers and lays out the queue and the work map for `f`.
  void prepare(const FrameSize& f, bool work_map);
  void bind(const vk::Buffer& params, const vk::Buffer& pixels, const vk::Buffer& counters);
  // Whether grid l is probed before it is cast.
  bool probed(uint32_t l) const;
  // One grid: its probe (if probed) and its cast, and the next grid's arguments.
  void record_grid(vk::Recorder& rec, uint32_t l) const;
  void record_shading(vk::Recorder& rec) const;
  // A pass turning a queue's count into indirect arguments (args.comp).
  void record_args(vk::Recorder& rec, const gpu::ArgsPass& ap) const;
  const vk::Kernel& cast_kernel(uint32_t side) const;
  // The work map's cells: per grid, then the probe's (one per sample), then
  // shading's (two per pixel); sets work_offsets_, returns the cell count.
  uint64_t lay_out_work_map();

  // A pipeline variant described but not built yet: its pass, the frames
  // that use it (samples per pixel side; 0: all) and where it goes.
  struct Pending {
    PassKernelSpec spec;
    uint32_t spp = 0;
    std::function<void(std::unique_ptr<vk::Kernel>)> install;
  };

  const vk::Context& ctx_;
  Expr expr_;
  std::vector<Pending> pending_;
  BeamOptions opts_;
  double compile_ms_ = 0.0;
  uint64_t pipelines_built_ = 0;
  std::unique_ptr<ParamBuffer> param_buffer_;
  bool from_cache_ = true;
  bool affine_ = false;  // the casts and the search use the affine form (a polynomial formula)
  bool mean_value_ = false;
  // The natural casts prune (BeamOptions::pruning and a min or max in F):
  // the ops of one unpruned evaluation, as the pruned evaluator counts them; 0: no pruning.
  uint32_t prune_ops_ = 0;
  bool built_ = false;  // else the mean-value form on narrow beams and in the search (not a large model)
  std::map<CastForm, std::unique_ptr<vk::Kernel>> cast_;
  std::unique_ptr<vk::Kernel> args_kernel_;
  std::map<ProbeOutput, std::unique_ptr<vk::Kernel>> probe_;  // built where the device has subgroup ballots
  // Shading's passes (shaders/beam/shade_*.comp); the hits pass per samples
  // per pixel side (1, 2), the refilling search where subgroup ballots allow.
  std::unique_ptr<vk::Kernel> shade_pixels_, shade_march_, shade_search_, shade_search_refill_;
  std::map<uint32_t, std::unique_ptr<vk::Kernel>> shade_hits_;
  std::unique_ptr<vk::Buffer> queue_, samples_, covered_, args_;
  std::unique_ptr<vk::Buffer> work_;  // the work map (a 16-byte stand-in without one)

  FrameSize frame_;
  gpu::QueueLayout queues_{};
  bool work_recorded_ = false;
  uint32_t probe_from_ = 0;    // the first probed grid (frame_.levels: none); every later one is too
  uint32_t refill_lanes_ = 0;  // the refill threshold of the probed grids' casts (0: none)
  uint32_t probe_limit_ = 0;   // widest beams the device's subgroups let the probe settle (0: none)
  uint32_t cast_groups_ = 0;   // resolved BeamOptions::cast_groups
  std::vector<uint32_t> work_offsets_;  // per grid, then the probe, then shading
  const vk::Buffer *bound_params_ = nullptr, *bound_pixels_ = nullptr, *bound_counters_ = nullptr;
};

}  // namespace beamcast
