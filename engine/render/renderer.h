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

// Method, method_by_name and method_name are in scene/knobs.h (a scene's
// [render] table names its method).

struct RenderOptions {
  Method method = Method::Beam;
  BeamOptions beam;  // --method beam's knobs
  bool widen_exact = false;  // exact next-float widening instead of the cheaper sound one
  bool affine = true;        // ShaderOptions::affine (--form affine|mean-value)
  // The knobs of scene/knobs.def owned by Render (samples, depth_tol, budget,
  // work_map), each with the table's default; see their rows.
#define BC_KNOB(name, owner, type, def, ...) BC_KNOB_FIELD_Render_##owner(type, name, def)
#include "scene/knobs.def"
#undef BC_KNOB
};

// The renderer's options for a scene: the scene's [render] table
// (RenderSettings) over the defaults above. The command line, the benchmark
// and the viewer all build their options here.
RenderOptions render_options(const Scene& scene);

// Any knob of `o` by its row, as a double (every knob's type converts
// exactly): for code that walks the table, such as the viewer's key.
double knob_value(const RenderOptions& o, Knob k);
// Sets a knob, converted to its field's type.
void set_knob(RenderOptions& o, Knob k, double v);
// Throws Usage naming the first knob out of its range (knob_problem).
void validate(const RenderOptions& o);

struct RenderStats {
  std::string method, device, driver;
  int width = 0, height = 0, beams_per_pixel = 1;
  // pipelines_built: the pipelines this renderer has built so far (a new
  // sample count builds some; a new parameter value, camera or knob none).
  uint64_t pipelines_built = 0;
  // compile_ms: building the pipelines, at construction and for a frame
  // whose sample count needed more; warmup_ms: the one-pixel frame at
  // construction that runs each pipeline once (the driver's lazy work),
  // so that the frames' device time is the method's.
  double device_ms = 0.0, wall_ms = 0.0, compile_ms = 0.0, warmup_ms = 0.0;
  bool spirv_from_cache = false;
  // undecided: searches that ran out of budget, beams and centre rays; of them
  // undecided_beams the beam caster's beams (the rest its shading's searches).
  uint64_t interval_evals = 0, point_evals = 0, undecided = 0, singular = 0;
  // Hits whose gradient was not trusted at the pixel's scale (docs/spec.md
  // §1 "Hit, depth, normal"), shaded without the highlight; singular ones included.
  uint64_t weak_normals = 0;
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
  // beam, where the casts prune (BeamOptions::pruning; else empty and 0):
  // per grid the ops its evaluations ran (its beams' region evaluations,
  // which record their choices, among them) and those region evaluations
  // (apart from interval_evals_per_level); the ops of one unpruned evaluation.
  std::vector<uint64_t> ops_per_level, prune_evals_per_level;
  uint64_t full_ops = 0;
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
  // image size, shading and the values of [params] may differ: new values
  // go through set_params).
  RenderResult render(const Scene& scene);
  // New values of the formula's [params] for the next frame: a write to the
  // parameter buffer the pipelines read, nothing built. The names must be
  // the formula's, a parameter in an exponent must keep its value, and the
  // values must keep every op in its domain (expr.h set_param_values:
  // Usage or Parse errors; the renderer is unchanged on error).
  void set_params(const std::map<std::string, double>& params);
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
  double compile_ms_ = 0.0, warmup_ms_ = 0.0;
  bool from_cache_ = false;
  std::unique_ptr<vk::Kernel> ray_;        // --method ray, sample or analytic: one per-pixel pass
  std::unique_ptr<BeamScheduler> beam_;    // --method beam
  std::unique_ptr<ParamBuffer> ray_params_;  // the per-pixel pass's (the beam caster has its own)
  bool same_params(const std::map<std::string, double>& params) const;
  std::unique_ptr<vk::Buffer> params_, pixels_, counters_;
};

}  // namespace beamcast
