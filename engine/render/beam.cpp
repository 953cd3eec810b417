// Beam casting on successive grids (docs/spec.md §1; the slides' "spatial
// subdivision" and "casting step"): the pipelines and their variants.
//
// Theory. The first grid casts large beams (tiles of `tile` pixels); each
// either proves its frustum empty (background, done) or finds the nearest
// piece of its frustum that may hold surface. A beam that found a piece is
// split 2x2 for the next grid, and each child searches from the piece's near
// end. Grids halve the beam side down to one sample (a pixel, or a quarter
// pixel with 4 beams per pixel), so only beams near the surface get small.
// The last grid's pieces go to shading. Grids of beams at most
// BeamOptions::probe_side samples wide are first probed
// (shaders/beam/probe.comp): a beam whose every sample's centre ray changes
// sign near its start is settled by point evaluation, without being cast.
//
// Practice. The whole frame is one command buffer: no read-back between
// grids. Each grid reads its beams from one half of a ping-pong queue and
// appends its children to the other; a one-invocation pass turns the count
// into the next grid's indirect dispatch arguments (beam_schedule.cpp, with
// the queue's regions: gpu::QueueLayout). Shading runs as up to four
// compacted passes (beam_shading.cpp). lavapipe runs every branch's code on
// every lane, so code a pass cannot take still costs: each variant is its
// own pipeline, built here once per formula. The casts: per enclosure
// (CastForm); the last grid and the others share one (CastPass::last_grid),
// since each cast pipeline carries a whole evaluator, whose compile grows
// with the formula (docs/platform.md).
#include "render/beam.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>

#include "codegen/interval_emit.h"
#include "pass/pass_kernel.h"

namespace beamcast {

namespace {
constexpr VkDescriptorType kU = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, kS = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;

// The cast, probe and shading passes share one binding table (types.h's kBeamBind*).
std::vector<VkDescriptorType> beam_bindings() {
  std::vector<VkDescriptorType> t(gpu::kBeamBindings, kS);
  t[gpu::kBeamBindParams] = kU;
  return t;
}
}  // namespace

void BeamScheduler::set_options(const BeamOptions& bo) {
  validate(bo);
  if (built_ && bo.pruning != opts_.pruning)
    throw Error(ErrorKind::Usage, "set_options: pruning is compiled into the casts and needs a new Renderer");
  opts_ = bo;
  if (bo.cast_groups >= 0) {
    cast_groups_ = static_cast<uint32_t>(bo.cast_groups);
  } else {
    // lavapipe runs one workgroup per thread at a time, 8 lanes wide: 2
    // groups per thread leave each lane ~40 beams of a 10k-beam grid, so
    // its lanes sum many searches each.
    const uint32_t threads = std::max(1u, std::thread::hardware_concurrency());
    cast_groups_ = ctx_.info().type == "CPU" ? 2 * threads : 0;
  }
}

BeamScheduler::BeamScheduler(const vk::Context& ctx, const Expr& e, const ShaderOptions& so, const BeamOptions& bo)
    : ctx_(ctx) {
  set_options(bo);
  // The probe settles a beam by one subgroup ballot over its samples
  // (probe.comp), so it probes beams of at most a subgroup's lanes: side^2
  // <= subgroup size (lavapipe's 8 lanes: 2 samples wide; 32: 4). Without
  // subgroup ballots in compute shaders, no probe.
  probe_limit_ = ctx.subgroup_ballot() ? 1 : 0;
  while (probe_limit_ && 2 * probe_limit_ <= gpu::kMaxProbeSide && 4 * probe_limit_ * probe_limit_ <= ctx.subgroup_size())
    probe_limit_ *= 2;
  // A subgroup refills its lanes when at most 5/8 of them still search (the
  // rest idle): fewer waits longer, more refills too often (start and
  // finish run at every refill). Without subgroup ballots, no refills.
  refill_lanes_ = ctx.subgroup_ballot() ? ctx.subgroup_size() * 5 / 8 : 0;
  auto t0 = std::chrono::steady_clock::now();
  // Each variant is only described here, with the frames that use it (spp:
  // samples per pixel side, 0 for every frame); require() builds them.
  expr_ = e;
  param_buffer_ = std::make_unique<ParamBuffer>(ctx, expr_);
  auto build = [&](const char* pass, std::vector<Evaluator> evs, std::vector<VkDescriptorType> bindings,
                   const char* name, const ShaderOptions& opts, uint32_t push, uint32_t spp,
                   std::function<void(std::unique_ptr<vk::Kernel>)> install) {
    pending_.push_back({{pass, std::move(evs), opts, std::move(bindings), name, push}, spp, std::move(install)});
  };
  auto into = [](std::unique_ptr<vk::Kernel>& slot) {
    return [&slot](std::unique_ptr<vk::Kernel> k) { slot = std::move(k); };
  };
  // The casts' enclosure: the affine form (every op has a rule), intersected
  // with the natural extension, on every grid; else the mean-value form on
  // the narrow beams' grids and the natural extension on the others. A
  // model past kMeanValueMaxNodes keeps the natural extension unless it is
  // a polynomial (the other ops' rules are many times a product's code).
  affine_ = so.affine && affine_supported(e) && (affine_polynomial(e) || e.nodes.size() <= kMeanValueMaxNodes);
  // A model past kMeanValueMaxNodes takes the natural extension alone: the
  // interval gradient is the costliest evaluator to compile, faster than
  // linearly in its size (docs/platform.md), and carried by three
  // pipelines; for the min/max of CSG models its hull of the gradients
  // tightens little.
  mean_value_ = !affine_ && e.nodes.size() <= kMeanValueMaxNodes;
  const std::vector<CastForm> forms = affine_        ? std::vector<CastForm>{CastForm::Affine}
                                      : mean_value_ ? std::vector<CastForm>{CastForm::Natural, CastForm::MeanValue}
                                                    : std::vector<CastForm>{CastForm::Natural};
  // Pruning where the natural extension casts (a min/max model past
  // kMeanValueMaxNodes, or the wide beams of the mean-value form's formulas):
  // the affine and mean-value casts do not prune yet.
  const codegen::PrunedEvaluator pruned =
      bo.pruning && !affine_ ? codegen::generate_pruned_interval_evaluator(e) : codegen::PrunedEvaluator{};
  prune_ops_ = pruned.choices > 0 ? static_cast<uint32_t>(pruned.ops) : 0;
  for (CastForm form : forms) {
    ShaderOptions cso = so;
    cso.defines.emplace_back("BC_CAST_FORM", std::to_string(static_cast<int>(form)));
    cso.defines.emplace_back("BC_CAST_REFILL", ctx.subgroup_ballot() ? "1" : "0");
    const bool prune = form == CastForm::Natural && prune_ops_ > 0;
    cso.defines.emplace_back("BC_CAST_PRUNE", prune ? "1" : "0");
    std::vector<Evaluator> evs = {Evaluator::Interval};
    if (prune) evs.push_back(Evaluator::IntervalPruned);
    if (form == CastForm::MeanValue) evs.insert(evs.end(), {Evaluator::IntervalGradient, Evaluator::PointBound});
    if (form == CastForm::Affine) evs.push_back(Evaluator::Affine);
    build("beam/cast.comp", evs, beam_bindings(), "cast", cso, sizeof(gpu::CastPass), 0,
          [this, form](std::unique_ptr<vk::Kernel> k) { cast_[form] = std::move(k); });
  }
  std::vector<VkDescriptorType> args_bindings(gpu::kArgsBindings, kS);
  build("beam/args.comp", {}, args_bindings, "args", so, sizeof(gpu::ArgsPass), 0, into(args_kernel_));
  // Built only where it runs: its subgroup ballots need the device's support.
  if (probe_limit_ > 0)
    for (ProbeOutput out : {ProbeOutput::Samples, ProbeOutput::HitsQueue}) {
      ShaderOptions pso = so;
      pso.defines.emplace_back("BC_PROBE_HITS_QUEUE", out == ProbeOutput::HitsQueue ? "1" : "0");
      build("beam/probe.comp", {Evaluator::Point, Evaluator::Gradient}, beam_bindings(), "probe", pso,
            sizeof(gpu::ProbePass), out == ProbeOutput::HitsQueue ? 1 : 2,
            [this, out](std::unique_ptr<vk::Kernel> k) { probe_[out] = std::move(k); });
    }
  // Shading (shaders/beam/shade_*.comp). The searches' enclosure along the
  // ray (shaders/common/ray_search.glsl): a polynomial's affine form in the
  // ray's depth, else the natural extension confirmed by the mean-value form.
  auto build_shade = [&](const char* pass, const char* name, bool search, uint32_t push, const char* spp,
                         uint32_t frames, std::function<void(std::unique_ptr<vk::Kernel>)> install) {
    ShaderOptions sso = so;
    if (spp) sso.defines.emplace_back("BC_SHADE_SPP", spp);
    search = search && (affine_ || mean_value_);
    sso.defines.emplace_back("BC_RAY_MEAN_VALUE", search ? "1" : "0");
    std::vector<Evaluator> evs = {Evaluator::Interval, Evaluator::Point, Evaluator::Gradient};
    const bool affine = search && affine_;
    if (affine) evs.push_back(Evaluator::Affine);
    else if (search) evs.insert(evs.end(), {Evaluator::IntervalGradient, Evaluator::PointBound});
    sso.defines.emplace_back("BC_RAY_AFFINE", affine ? "1" : "0");
    sso.defines.emplace_back("BC_AF_DIM", "1");
    build(pass, evs, beam_bindings(), name, sso, push, frames, std::move(install));
  };
  auto hits = [this](uint32_t spp) {
    return [this, spp](std::unique_ptr<vk::Kernel> k) { shade_hits_[spp] = std::move(k); };
  };
  build_shade("beam/shade_pixels.comp", "shade", false, sizeof(gpu::ShadePixelsPass), nullptr, 2, into(shade_pixels_));
  build_shade("beam/shade_hits.comp", "shade hits", false, sizeof(gpu::ShadeHitsPass), "1", 1, hits(1));
  build_shade("beam/shade_hits.comp", "shade hits", false, sizeof(gpu::ShadeHitsPass), "2", 2, hits(2));
  build_shade("beam/shade_march.comp", "shade march", false, sizeof(gpu::ShadeMarchPass), nullptr, 0,
              into(shade_march_));
  build_shade("beam/shade_search.comp", "shade search", true, sizeof(gpu::ShadeSearchPass), nullptr, 0,
              into(shade_search_));
  if (ctx.subgroup_ballot())  // its refills need subgroup ballots; only one sample per pixel refills
    build_shade("beam/shade_search_refill.comp", "shade search", true, sizeof(gpu::ShadeSearchPass), nullptr, 1,
                into(shade_search_refill_));
  // Per grid, then per probed grid's cast queue.
  args_ = std::make_unique<vk::Buffer>(ctx, 2 * gpu::kMaxBeamLevels * sizeof(glm::uvec4),
                                       VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT);
  compile_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  built_ = true;
}

BeamScheduler::~BeamScheduler() = default;

void BeamScheduler::set_params(const std::map<std::string, double>& params) {
  set_param_values(expr_, params);
  param_buffer_->write(expr_);
}

void BeamScheduler::require(uint32_t spp) {
  std::vector<Pending> now;
  for (auto it = pending_.begin(); it != pending_.end();)
    if (it->spp == 0 || it->spp == spp) {
      now.push_back(std::move(*it));
      it = pending_.erase(it);
    } else {
      ++it;
    }
  if (now.empty()) return;
  auto t0 = std::chrono::steady_clock::now();
  std::vector<PassKernelSpec> specs;
  for (const Pending& p : now) specs.push_back(p.spec);
  std::vector<PassKernel> built = build_pass_kernels(ctx_, expr_, specs);
  pipelines_built_ += built.size();
  for (size_t i = 0; i < now.size(); ++i) {
    from_cache_ = from_cache_ && built[i].spirv_from_cache;
    now[i].install(std::move(built[i].kernel));
  }
  bound_params_ = nullptr;  // the new kernels have no buffers bound yet
  compile_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<std::pair<PassKernelSpec, uint32_t>> BeamScheduler::pending_specs() const {
  std::vector<std::pair<PassKernelSpec, uint32_t>> out;
  for (const Pending& p : pending_) out.emplace_back(p.spec, p.spp);
  return out;
}

const vk::Kernel& BeamScheduler::cast_kernel(uint32_t side) const {
  const CastForm form = affine_                                                          ? CastForm::Affine
                        : mean_value_ && side <= opts_.mean_value_max_side * frame_.spp ? CastForm::MeanValue
                                                                                       : CastForm::Natural;
  return *cast_.at(form);
}

std::vector<uint64_t> BeamScheduler::beams_per_level(const uint32_t* counters) const {
  // A probed grid casts only the beams the probe did not settle.
  std::vector<uint64_t> out{frame_.tiles};
  for (uint32_t l = 1; l < frame_.levels; ++l)
    out.push_back(counters[(l >= probe_from_ ? gpu::kCounterProbeCast : gpu::kCounterQueue) + l]);
  return out;
}

uint64_t BeamScheduler::probe_resolved(const uint32_t* counters) const {
  // With one sample per pixel the probe counts none: every sample it
  // settles goes to shading's hits queue, which nothing else fills.
  return counters[frame_.spp == 1 ? gpu::kCounterQueue + gpu::kHitsSlot : gpu::kCounterProbeResolved];
}

std::vector<uint64_t> BeamScheduler::evals_per_level(const uint32_t* counters) const {
  std::vector<uint64_t> out;
  for (uint32_t l = 0; l < frame_.levels; ++l) out.push_back(counters[gpu::kCounterLevelEvals + l]);
  return out;
}

std::vector<uint64_t> BeamScheduler::ops_per_level(const uint32_t* counters) const {
  std::vector<uint64_t> out;
  if (prune_ops_ == 0) return out;
  for (uint32_t l = 0; l < frame_.levels; ++l)
    out.push_back(counters[gpu::kCounterLevelOps + 2 * l] |
                  static_cast<uint64_t>(counters[gpu::kCounterLevelOps + 2 * l + 1]) << 32);
  return out;
}

std::vector<uint64_t> BeamScheduler::prune_evals_per_level(const uint32_t* counters) const {
  std::vector<uint64_t> out;
  if (prune_ops_ == 0) return out;
  for (uint32_t l = 0; l < frame_.levels; ++l) out.push_back(counters[gpu::kCounterPruneEvals + l]);
  return out;
}

const float* BeamScheduler::covered() const {
  if (!covered_) throw Error(ErrorKind::Internal, "covered: no frame recorded");
  return covered_->as<float>();
}

uint64_t BeamScheduler::memory_bytes() const {
  return (queue_ ? queue_->size() + samples_->size() : 0) + (covered_ ? covered_->size() : 0) + args_->size() +
         (work_ ? work_->size() : 0);
}

}  // namespace beamcast
