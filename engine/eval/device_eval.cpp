#include "eval/device_eval.h"

#include <chrono>
#include <cstring>

#include "pass/pass_kernel.h"
#include "pass/gpu_types.h"

namespace beamcast {

DeviceEvaluator::DeviceEvaluator(const vk::Context& ctx, const Expr& e, Evaluator which, const ShaderOptions& opts,
                                 bool throughput, bool with_gradients, bool segments)
    : ctx_(ctx), which_(which), with_gradients_(with_gradients), segments_(segments) {
  if (throughput && which != Evaluator::Interval) throw Error(ErrorKind::Internal, "throughput mode is interval only");
  if (with_gradients && which != Evaluator::IntervalGradient)
    throw Error(ErrorKind::Internal, "interval gradients need the interval-gradient evaluator");
  if (segments && which != Evaluator::Affine) throw Error(ErrorKind::Internal, "segments need the affine evaluator");
  auto t0 = std::chrono::steady_clock::now();
  ShaderOptions o = opts;
  // Modes of shaders/eval/eval.comp: the interval-gradient evaluator through
  // the mean-value form it serves (mode 4), or its own enclosures (mode 5).
  const char* mode = throughput                               ? "3"
                     : with_gradients                         ? "5"
                     : segments                               ? "8"
                     : which == Evaluator::Affine             ? "7"
                     : which == Evaluator::IntervalGradient   ? "4"
                     : which == Evaluator::Gradient           ? "2"
                     : which == Evaluator::Point              ? "1"
                     : which == Evaluator::PointBound         ? "6"
                     : which == Evaluator::IntervalPruned     ? "9"
                                                              : "0";
  o.defines.emplace_back("BC_EVAL_MODE", mode);
  o.defines.emplace_back("BC_AF_DIM", segments ? "1" : "3");
  std::vector<Evaluator> evs =
      which == Evaluator::IntervalGradient
          ? std::vector<Evaluator>{Evaluator::Interval, Evaluator::IntervalGradient, Evaluator::PointBound}
      : which == Evaluator::PointBound ? std::vector<Evaluator>{Evaluator::Interval, Evaluator::PointBound}
      : which == Evaluator::IntervalPruned ? std::vector<Evaluator>{Evaluator::Interval, Evaluator::IntervalPruned}
                                       : std::vector<Evaluator>{which};
  std::vector<VkDescriptorType> bindings(gpu::kEvalBindings, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
  bindings[gpu::kEvalBindParams] = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
  PassKernel k = build_pass_kernel(ctx, e, "eval/eval.comp", evs, o, std::move(bindings), "eval");
  kernel_ = std::move(k.kernel);
  from_cache_ = k.spirv_from_cache;
  params_ = std::make_unique<vk::Buffer>(ctx, sizeof(gpu::EvalParams), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
  param_buffer_ = std::make_unique<ParamBuffer>(ctx, e);  // e's [params] values
  kernel_->bind_params(param_buffer_->buffer());
  compile_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

DeviceEvaluator::~DeviceEvaluator() = default;

void DeviceEvaluator::run(const std::vector<glm::vec4>& in, uint32_t count, std::vector<glm::vec4>& out) {
  const uint32_t per = with_gradients_ || which_ == Evaluator::IntervalPruned ? 2 : 1;  // output vec4s per input
  out.assign(per * count, glm::vec4(0.0f));
  if (count == 0) return;
  VkDeviceSize in_bytes = in.size() * sizeof(glm::vec4), out_bytes = per * count * sizeof(glm::vec4);
  bool rebind = false;
  if (!in_ || in_->size() < in_bytes) {
    in_ = std::make_unique<vk::Buffer>(ctx_, in_bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    rebind = true;
  }
  if (!out_ || out_->size() < out_bytes) {
    out_ = std::make_unique<vk::Buffer>(ctx_, out_bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    rebind = true;
  }
  if (rebind) {
    std::vector<const vk::Buffer*> bound(gpu::kEvalBindings);
    bound[gpu::kEvalBindParams] = params_.get();
    bound[gpu::kEvalBindInputs] = in_.get();
    bound[gpu::kEvalBindOutputs] = out_.get();
    kernel_->bind(bound);
  }
  *params_->as<gpu::EvalParams>() = gpu::EvalParams{count, 0, 0, 0};
  std::memcpy(in_->data(), in.data(), in_bytes);
  vk::Recorder rec(ctx_);
  rec.dispatch(*kernel_, {count, 1, 1});
  rec.submit_and_wait();
  last_device_ms_ = rec.total_device_ms();
  std::memcpy(out.data(), out_->data(), out_bytes);
}

namespace {
std::vector<glm::vec4> box_inputs(const std::vector<Box>& boxes) {
  std::vector<glm::vec4> in;
  in.reserve(2 * boxes.size());
  for (const Box& b : boxes) {
    in.emplace_back(b.lo, 0.0f);
    in.emplace_back(b.hi, 0.0f);
  }
  return in;
}
// The (lo, hi) in each output's first two components.
std::vector<glm::vec2> ranges_of(const std::vector<glm::vec4>& out) {
  std::vector<glm::vec2> r(out.size());
  for (size_t i = 0; i < out.size(); ++i) r[i] = {out[i].x, out[i].y};
  return r;
}
}  // namespace

std::vector<std::array<glm::vec2, 4>> DeviceEvaluator::interval_gradients(const std::vector<Box>& boxes) {
  if (!with_gradients_) throw Error(ErrorKind::Internal, "not an interval-gradient evaluator");
  std::vector<glm::vec4> out;
  run(box_inputs(boxes), static_cast<uint32_t>(boxes.size()), out);
  std::vector<std::array<glm::vec2, 4>> r(boxes.size());
  for (size_t i = 0; i < boxes.size(); ++i) {
    const glm::vec4 &a = out[2 * i], &b = out[2 * i + 1];
    r[i] = {glm::vec2(a.x, a.y), glm::vec2(a.z, a.w), glm::vec2(b.x, b.y), glm::vec2(b.z, b.w)};
  }
  return r;
}

std::vector<glm::vec2> DeviceEvaluator::segment_ranges(const std::vector<Segment>& segs) {
  if (!segments_) throw Error(ErrorKind::Internal, "not a segment evaluator");
  std::vector<glm::vec4> in, out;
  in.reserve(2 * segs.size());
  for (const Segment& s : segs) {
    in.emplace_back(s.o, s.t0);
    in.emplace_back(s.d, s.t1);
  }
  run(in, static_cast<uint32_t>(segs.size()), out);
  return ranges_of(out);
}

std::vector<glm::vec2> DeviceEvaluator::intervals(const std::vector<Box>& boxes) {
  if ((which_ != Evaluator::Interval && which_ != Evaluator::IntervalGradient && which_ != Evaluator::Affine) ||
      with_gradients_ || segments_)
    throw Error(ErrorKind::Internal, "not an interval evaluator");
  std::vector<glm::vec4> out;
  run(box_inputs(boxes), static_cast<uint32_t>(boxes.size()), out);
  return ranges_of(out);
}

std::vector<DeviceEvaluator::Pruned> DeviceEvaluator::pruned_intervals(const std::vector<Box>& regions,
                                                                        const std::vector<Box>& boxes) {
  if (which_ != Evaluator::IntervalPruned || regions.size() != boxes.size())
    throw Error(ErrorKind::Internal, "not a pruned evaluator, or not a region per box");
  std::vector<glm::vec4> in, out;
  in.reserve(4 * boxes.size());
  for (size_t i = 0; i < boxes.size(); ++i) {
    in.emplace_back(regions[i].lo, 0.0f);
    in.emplace_back(regions[i].hi, 0.0f);
    in.emplace_back(boxes[i].lo, 0.0f);
    in.emplace_back(boxes[i].hi, 0.0f);
  }
  run(in, static_cast<uint32_t>(boxes.size()), out);
  std::vector<Pruned> r(boxes.size());
  for (size_t i = 0; i < boxes.size(); ++i) {
    const glm::vec4 &a = out[2 * i], &b = out[2 * i + 1];
    r[i] = {{a.x, a.y}, {a.z, a.w}, b.x, b.y};
  }
  return r;
}

std::vector<float> DeviceEvaluator::points(const std::vector<glm::vec3>& pts) {
  if (which_ != Evaluator::Point) throw Error(ErrorKind::Internal, "not a point evaluator");
  std::vector<glm::vec4> in(pts.size()), out;
  for (size_t i = 0; i < pts.size(); ++i) in[i] = glm::vec4(pts[i], 0.0f);
  run(in, static_cast<uint32_t>(pts.size()), out);
  std::vector<float> r(out.size());
  for (size_t i = 0; i < out.size(); ++i) r[i] = out[i].x;
  return r;
}

std::vector<glm::vec2> DeviceEvaluator::point_bounds(const std::vector<glm::vec3>& pts) {
  if (which_ != Evaluator::PointBound) throw Error(ErrorKind::Internal, "not a point-bound evaluator");
  std::vector<glm::vec4> in(pts.size()), out;
  for (size_t i = 0; i < pts.size(); ++i) in[i] = glm::vec4(pts[i], 0.0f);
  run(in, static_cast<uint32_t>(pts.size()), out);
  return ranges_of(out);
}

std::vector<glm::vec4> DeviceEvaluator::gradients(const std::vector<glm::vec3>& pts) {
  if (which_ != Evaluator::Gradient) throw Error(ErrorKind::Internal, "not a gradient evaluator");
  std::vector<glm::vec4> in(pts.size()), out;
  for (size_t i = 0; i < pts.size(); ++i) in[i] = glm::vec4(pts[i], 0.0f);
  run(in, static_cast<uint32_t>(pts.size()), out);
  return out;
}

}  // namespace beamcast
