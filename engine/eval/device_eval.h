// Runs one evaluator of a formula on the device over many inputs: the
// enclosure of F over boxes, or F / grad F at points. Used by `beamcast eval`
// and by the soundness property tests (shaders/eval/eval.comp).
#pragma once
#include <array>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "codegen/glsl.h"
#include "pass/pass_kernel.h"
#include "vk/compute.h"

namespace beamcast {

struct Box {
  glm::vec3 lo, hi;
};
// The points o + t d of a ray, t in [t0, t1].
struct Segment {
  glm::vec3 o;
  float t0;
  glm::vec3 d;
  float t1;
};

class DeviceEvaluator {
 public:
  // `throughput`: the interval kernel evaluates 64 sub-boxes of each box
  // (eval.comp mode 3) and returns their hull: for measuring evaluations/s.
  // `with_gradients` (Evaluator::IntervalGradient only): interval_gradients()
  // in place of the mean-value form (eval.comp mode 5). `segments`
  // (Evaluator::Affine only): segment_ranges() with one noise symbol, the
  // form shading's search uses, in place of intervals() over boxes.
  DeviceEvaluator(const vk::Context& ctx, const Expr& e, Evaluator which, const ShaderOptions& opts = {},
                  bool throughput = false, bool with_gradients = false, bool segments = false);
  ~DeviceEvaluator();
  // Interval mode: (lo, hi) per box; an empty enclosure is (+inf, -inf).
  // With Evaluator::IntervalGradient: the mean-value form's enclosure; with
  // Evaluator::Affine: the affine form's range (the whole line on overflow).
  std::vector<glm::vec2> intervals(const std::vector<Box>& boxes);
  // Affine mode with `segments`: the range of the form of F along each segment.
  std::vector<glm::vec2> segment_ranges(const std::vector<Segment>& segs);
  // Interval-gradient mode (with_gradients): per box the enclosures of F,
  // dF/dx, dF/dy, dF/dz (all empty where F is undefined on the whole box).
  std::vector<std::array<glm::vec2, 4>> interval_gradients(const std::vector<Box>& boxes);
  // Point mode: F(p); gradient mode: (F, dF/dx, dF/dy, dF/dz).
  std::vector<float> points(const std::vector<glm::vec3>& pts);
  std::vector<glm::vec4> gradients(const std::vector<glm::vec3>& pts);
  // Pruned mode (Evaluator::IntervalPruned; F must have a min or max): per
  // pair, the choices recorded over regions[i], then boxes[i]'s pruned and
  // full natural enclosures and the ops of the pruned evaluation
  // (eval.comp mode 9; the define BC_PRUNE_FLIP=1 in opts turns every
  // decided choice to the wrong side).
  struct Pruned {
    glm::vec2 pruned, full;
    float ops, region_ops;
  };
  std::vector<Pruned> pruned_intervals(const std::vector<Box>& regions, const std::vector<Box>& boxes);
  // Point-bound mode: F's enclosure at each point, (+inf, -inf) if undefined.
  std::vector<glm::vec2> point_bounds(const std::vector<glm::vec3>& pts);
  double compile_ms() const { return compile_ms_; }
  bool spirv_from_cache() const { return from_cache_; }
  double last_device_ms() const { return last_device_ms_; }

 private:
  void run(const std::vector<glm::vec4>& in, uint32_t count, std::vector<glm::vec4>& out);
  const vk::Context& ctx_;
  Evaluator which_;
  bool with_gradients_ = false, segments_ = false;
  double compile_ms_ = 0.0, last_device_ms_ = 0.0;
  bool from_cache_ = false;
  std::unique_ptr<vk::Kernel> kernel_;
  std::unique_ptr<vk::Buffer> params_, in_, out_;
  std::unique_ptr<ParamBuffer> param_buffer_;
};

}  // namespace beamcast
