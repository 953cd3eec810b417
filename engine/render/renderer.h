// A renderer of one surface: compiles the formula's pass once, then renders
// frames (the camera may change between frames without recompiling).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "expr/expr.h"
#include "image/image_io.h"
#include "render/beam.h"
#include "scene/scene.h"
#include "vk/compute.h"

namespace beamcast {

// Method, method_by_name and method_name are in scene/scene.h (a scene's
// [render] table names its method).

struct RenderOptions {
  Method method = Method::Beam;
  BeamOptions beam;  // --method beam's knobs
  bool widen_exact = false;  // exact next-float widening instead of the cheaper sound one
  bool affine = true;        // ShaderOptions::affine (--form affine|mean-value)
  // Leaf extent of the depth search relative to depth: 2^-16 keeps the depth
  // error of a tangent (no sign change) leaf below 1e-5, 10x under the 1e-4
  // the tests ask, while costing only ~16 levels.
  double depth_tol = 1.0 / 65536.0;
  // Nodes one search may visit before it is "undecided" (then taken as a hit):
  // 2^14 is ~100x the typical 30-150, so it only stops pathological searches.
  uint32_t budget = 1u << 14;
  // --method sample: uniform steps along each ray through the box. A point
  // evaluation costs a third to a fifth of an interval one on lavapipe
  // (DESIGN.md §6: 1.1-1.3 G/s against 270-390 M/s), so 256 steps cost about
  // what the ray method's ~50 interval evaluations per pixel do; a step is
  // then 1/256 of the box's depth (~0.01 on the gallery's boxes), finer than
  // the gallery's features, and anything thinner is missed: the method's
  // known failure, measured by the stress suite.
  uint32_t samples = 256;
  // --method beam: also record each pixel's evaluations (RenderResult::work);
  // costs a store per beam and per pixel, and a buffer of ~1.3 uints per sample.
  bool work_map = false;
};

// The renderer's options for a scene: the scene's [render] table
// (RenderSettings) over the defaults above. The command line, the benchmark
// and the viewer all build their options here.
RenderOptions render_options(const Scene& scene);

struct RenderStats {
  std::string method, device, driver;
  int width = 0, height = 0, beams_per_pixel = 1;
  double device_ms = 0.0, wall_ms = 0.0, compile_ms = 0.0;
  bool spirv_from_cache = false;
  // undecided: searches that ran out of budget, beams and centre rays; of them
  // undecided_beams the beam caster's beams (the rest its shading's searches).
  uint64_t interval_evals = 0, point_evals = 0, undecided = 0, singular = 0;
  uint64_t undecided_beams = 0;
  uint64_t overflows = 0;  // beam: queue entries with no room (render() throws on any: the queues hold every cell)
  // beam: the casts' evaluations of their tight form besides the natural
  // one: the mean-value form's (an interval gradient, ~5 interval
  // evaluations each) or, for a polynomial, the affine form's.
  uint64_t mean_value_evals = 0;
  std::vector<vk::PassTime> passes;
  std::vector<uint64_t> beams_per_level;  // beam: that reached each grid
  uint64_t fallback_pixels = 0;  // beam: pixels whose depth needed the interval search on the centre ray
  uint64_t probe_resolved = 0;  // beam: last-grid beams the centre-ray probe settled without a cast
  std::vector<uint64_t> interval_evals_per_level;  // beam: per grid (the rest is shading)
  uint64_t device_memory_bytes = 0;
};
std::string to_json(const RenderStats& s);

struct RenderResult {
  Frame frame;
  // With RenderOptions::work_map (beam only): per pixel, row-major, the
  // interval evaluations (natural and mean-value) and the point evaluations
  // spent on it; their sums are the stats' interval + mean-value and point
  // counts. Empty otherwise.
  std::vector<float> work_interval, work_point;
  RenderStats stats;
};

class Renderer {
 public:
  Renderer(const vk::Context& ctx, const Scene& scene, const RenderOptions& opts = {});
  ~Renderer();
  // Renders `scene` (same formula and bounds as at construction; camera,
  // image size and shading may differ).
  RenderResult render(const Scene& scene);
  // New quality knobs for later frames, without recompiling: every knob is a
  // uniform or the host's schedule. The method and the widening are fixed at
  // construction (they choose the pipelines); throws Usage if they differ.
  void set_options(const RenderOptions& opts);
  const RenderOptions& options() const { return opts_; }
  const Expr& expr() const { return expr_; }

 private:
  const vk::Context& ctx_;
  RenderOptions opts_;
  Expr expr_;
  std::array<double, 6> bounds_;
  double compile_ms_ = 0.0;
  bool from_cache_ = false;
  std::unique_ptr<vk::Kernel> ray_;        // --method ray or sample: one per-pixel pass
  std::unique_ptr<BeamScheduler> beam_;    // --method beam
  std::unique_ptr<vk::Buffer> params_, pixels_, counters_;
};

}  // namespace beamcast
