// The beam caster's scheduler on the host (`--method beam`).
#pragma once
#include <memory>
#include <vector>

#include "codegen/glsl.h"
#include "render/beam_options.h"
#include "vk/compute.h"

namespace beamcast {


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
  double compile_ms() const { return compile_ms_; }
  bool from_cache() const { return from_cache_; }
  const BeamOptions& options() const { return opts_; }
  // Every knob is a uniform or the host's schedule: no pipeline changes.
  void set_options(const BeamOptions& bo);

 private:
  const vk::Context& ctx_;
  BeamOptions opts_;
  double compile_ms_ = 0.0;
  bool from_cache_ = true;
  // The casts: [mean-value form][last grid] (BC_CAST_MEAN_VALUE, BC_CAST_LAST).
  std::unique_ptr<vk::Kernel> cast_[2][2];  // [second form][last grid]; with affine_ only [1]
  bool affine_ = false;  // the casts and the search use the affine form (a polynomial formula)
  std::unique_ptr<vk::Kernel> args_kernel_;
  // The probe: [1] with one sample per pixel (BC_PROBE_HITS_QUEUE), [0] otherwise.
  std::unique_ptr<vk::Kernel> probe_[2];
  // Shading: every pixel (queuing hits from the samples; more than one
  // sample per pixel only), the hits at the probe's roots (at 1 and 2
  // samples per pixel side), the march, the interval search.
  std::unique_ptr<vk::Kernel> shade_pixels_, shade_hits_[2], shade_march_, shade_search_;
  std::unique_ptr<vk::Kernel> shade_search_refill_;  // one sample per pixel, refilling (needs subgroup ballots)
  std::unique_ptr<vk::Buffer> queue_, samples_, covered_, args_;
  // The work map: one cell per beam of each grid, one per sample for the
  // probe, then 2 per pixel for shading.
  std::unique_ptr<vk::Buffer> work_;
  // The frame the buffers and descriptor sets are set up for.
  uint32_t levels_ = 0, tiles_ = 0, capacity_ = 0, cast_capacity_ = 0;
  uint32_t width_ = 0, height_ = 0, spp_ = 1, tile_samples_ = 0;
  bool work_recorded_ = false;
  uint32_t probe_from_ = 0;   // the first probed grid (levels_: none); every later one is too
  uint32_t refill_lanes_ = 0;  // cast.comp's refill threshold on probed grids (BeamPass::level.w; 0: none)
  uint32_t probe_limit_ = 0;  // widest beams the device's subgroups let the probe settle (0: none)
  uint32_t cast_groups_ = 0;  // resolved BeamOptions::cast_groups
  std::vector<uint32_t> work_offsets_;  // per grid, then the probe, then shading
  const vk::Buffer *bound_params_ = nullptr, *bound_pixels_ = nullptr, *bound_counters_ = nullptr;
};

}  // namespace beamcast
