// The renderer: fills the frame parameters from the camera
// (scene/camera.h), records the method's passes (the per-pixel ray pass, or
// the beam caster's grids, BeamScheduler in render/beam.h), and reads the
// pixels and counters back into a Frame and RenderStats.
#include "render/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>

#include "expr/degree.h"
#include "pass/pass_kernel.h"
#include "scene/camera.h"
#include "pass/gpu_types.h"

namespace beamcast {

RenderOptions render_options(const Scene& scene) {
  const RenderSettings& rs = scene.render;
  RenderOptions o;
  o.method = rs.method;
#define BC_KNOB(name, owner, type, ...) \
  if (rs.name) BC_KNOB_IN_##owner(o).name = static_cast<type>(*rs.name);
#include "scene/knobs.def"
#undef BC_KNOB
  return o;
}

double knob_value(const RenderOptions& o, Knob k) {
  switch (k) {
#define BC_KNOB(name, owner, ...) \
  case Knob::name: return static_cast<double>(BC_KNOB_IN_##owner(o).name);
#include "scene/knobs.def"
#undef BC_KNOB
  }
  return 0.0;
}

void set_knob(RenderOptions& o, Knob k, double v) {
  switch (k) {
#define BC_KNOB(name, owner, type, ...)                      \
  case Knob::name:                                           \
    BC_KNOB_IN_##owner(o).name = static_cast<type>(v);       \
    return;
#include "scene/knobs.def"
#undef BC_KNOB
  }
}

void validate(const RenderOptions& o) {
  for (const KnobInfo& k : kKnobs) {
    if (k.owner != KnobOwner::Render) continue;
    const std::string problem = knob_problem(k, knob_value(o, k.knob));
    if (!problem.empty()) throw Error(ErrorKind::Usage, "render option " + std::string(k.name) + ": " + problem);
  }
  validate(o.beam);
}

Renderer::Renderer(const vk::Context& ctx, const Scene& scene, const RenderOptions& opts)
    : ctx_(ctx), opts_(opts), expr_(parse(scene.formula, scene.params)), bounds_(scene.bounds) {
  validate(opts);
  auto t0 = std::chrono::steady_clock::now();
  ShaderOptions so;
  so.widen_exact = opts.widen_exact;
  so.affine = opts.affine;
  // The per-pixel passes' bindings (types.h's kRayBind*): the params a
  // uniform, the rest (the camera's copy of them among them) storage.
  std::vector<VkDescriptorType> per_pixel_bindings(gpu::kRayBindings, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
  per_pixel_bindings[gpu::kRayBindParams] = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
  // One per-pixel pass (ray, sample, analytic): its kernel and whether its SPIR-V came from the cache.
  auto per_pixel = [&](const char* main, std::vector<Evaluator> evaluators, const char* name) {
    PassKernel k = build_pass_kernel(ctx, expr_, main, evaluators, so, per_pixel_bindings, name);
    ray_ = std::move(k.kernel);
    from_cache_ = k.spirv_from_cache;
  };
  switch (opts.method) {
    case Method::Ray:
      per_pixel("ray/ray.comp", {Evaluator::Interval, Evaluator::Point, Evaluator::Gradient}, "ray");
      break;
    case Method::Sample:  // point sampling needs no interval code at all: a smaller shader
      per_pixel("sample/sample.comp", {Evaluator::Point, Evaluator::Gradient}, "sample");
      break;
    case Method::Analytic:
      // Polynomials of degree <= 4 only: anything else is the formula's
      // error (ParseError at the node that leaves the method).
      check_analytic(expr_);
      per_pixel("analytic/analytic.comp", {Evaluator::Point, Evaluator::Gradient, Evaluator::Polynomial}, "analytic");
      break;
    case Method::Beam:
      beam_ = std::make_unique<BeamScheduler>(ctx, expr_, so, opts.beam);
      // The pipelines this scene's frames use; another sample count builds its own when first rendered.
      beam_->require(scene.image.beams_per_pixel == 4 ? 2u : 1u);
      from_cache_ = beam_->from_cache();
      break;
  }
  if (ray_) {
    ray_params_ = std::make_unique<ParamBuffer>(ctx, expr_);
    ray_->bind_params(ray_params_->buffer());
  }
  // Bound as a uniform buffer and, for the camera's fields, as a storage
  // buffer (see FrameParams in shaders/common/types.h).
  params_ = std::make_unique<vk::Buffer>(ctx, sizeof(gpu::FrameParams),
                                         VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  counters_ = std::make_unique<vk::Buffer>(ctx, gpu::kCounterCount * sizeof(uint32_t),
                                           VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  compile_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // lavapipe finishes each pipeline's code when a dispatch first runs it
  // (and its first buffer fill), so the first frame would pay that: a frame
  // of one pixel of this scene runs every pass its frames run (the grids
  // depend on the tile, not the image), and its time is the warm-up's.
  auto w0 = std::chrono::steady_clock::now();
  Scene pixel = scene;
  pixel.image.width = pixel.image.height = 1;
  render(pixel);
  warmup_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
}

Renderer::~Renderer() = default;

void Renderer::set_options(const RenderOptions& opts) {
  if (opts.method != opts_.method || opts.widen_exact != opts_.widen_exact || opts.affine != opts_.affine)
    throw Error(ErrorKind::Usage, "set_options: the method, the widening and the form need a new Renderer");
  validate(opts);
  if (beam_) beam_->set_options(opts.beam);
  opts_ = opts;
}

void Renderer::set_params(const std::map<std::string, double>& params) {
  if (beam_) beam_->set_params(params);
  set_param_values(expr_, params);  // (the scheduler checked them: the same formula)
  if (ray_params_) ray_params_->write(expr_);
}

bool Renderer::same_params(const std::map<std::string, double>& params) const {
  if (params.size() != expr_.param_names.size()) return false;
  size_t k = 0;
  for (const auto& [name, value] : params) {
    // (bit for bit: a value that compares equal but differs, -0, is new)
    if (name != expr_.param_names[k] || std::memcmp(&value, &expr_.param_values[k], sizeof value) != 0) return false;
    ++k;
  }
  return true;
}

RenderResult Renderer::render(const Scene& scene) {
  validate_scene(scene);
  if (!same_params(scene.params)) set_params(scene.params);
  auto t0 = std::chrono::steady_clock::now();
  const int W = scene.image.width, H = scene.image.height;
  VkDeviceSize bytes = static_cast<VkDeviceSize>(W) * H * sizeof(gpu::Pixel);
  if (bytes > ctx_.limits().maxStorageBufferRange)
    throw Error(ErrorKind::Usage, "image " + std::to_string(W) + "x" + std::to_string(H) +
                                      " needs a " + std::to_string(bytes >> 20) +
                                      " MiB buffer, more than this device's storage buffer limit");
  if (!pixels_ || pixels_->size() != bytes) {
    pixels_ = std::make_unique<vk::Buffer>(ctx_, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    if (ray_) {
      std::vector<const vk::Buffer*> bound(gpu::kRayBindings);
      bound[gpu::kRayBindParams] = params_.get();
      bound[gpu::kRayBindPixels] = pixels_.get();
      bound[gpu::kRayBindCounters] = counters_.get();
      bound[gpu::kRayBindCamera] = params_.get();
      ray_->bind(bound);
    }
  }

  CameraFrame cam = make_camera(scene);
  auto a3 = [](const std::array<double, 3>& a) { return glm::dvec3(a[0], a[1], a[2]); };
  auto to_f = [](double v) { return static_cast<float>(v); };
  gpu::FrameParams fp{};
  fp.eye = gpu::vec3(cam.eye);
  fp.ortho = cam.ortho ? 1u : 0u;
  fp.forward = gpu::vec3(cam.f);
  fp.half_height = to_f(cam.k);
  fp.right = gpu::vec3(cam.r);
  fp.aspect = to_f(cam.aspect);
  fp.up = gpu::vec3(cam.u);
  fp.near = to_f(cam.near);
  fp.box_lo = gpu::vec3(to_f(bounds_[0]), to_f(bounds_[2]), to_f(bounds_[4]));
  fp.box_hi = gpu::vec3(to_f(bounds_[1]), to_f(bounds_[3]), to_f(bounds_[5]));
  fp.color = gpu::vec3(a3(scene.shading.color));
  fp.background = gpu::vec3(a3(scene.shading.background));
  fp.light = gpu::vec3(glm::normalize(a3(scene.shading.light)));
  uint32_t side = scene.image.beams_per_pixel == 4 ? 2u : 1u;
  fp.size = gpu::uvec2(W, H);
  fp.samples_per_side = side;
  fp.ray_steps = opts_.samples;
  // View depths of the scene box: every point of it lies between the depths
  // of its nearest and farthest corners (rounded outward for float).
  double wmin = INFINITY, wmax = -INFINITY;
  for (int c = 0; c < 8; ++c) {
    glm::dvec3 corner(bounds_[c & 1], bounds_[2 + ((c >> 1) & 1)], bounds_[4 + ((c >> 2) & 1)]);
    double w = glm::dot(corner - cam.eye, cam.f);
    wmin = std::min(wmin, w);
    wmax = std::max(wmax, w);
  }
  wmin = std::max(wmin - 1e-6 * std::fabs(wmin), cam.near);
  wmax = wmax + 1e-6 * std::fabs(wmax) + 1e-30;
  fp.depth_tol = to_f(opts_.depth_tol);
  fp.budget = opts_.budget;
  fp.box_depths = gpu::vec2(to_f(wmin), to_f(wmax));
  fp.fine_precision = opts_.beam.precision;
  fp.window = opts_.beam.window;
  fp.coarse_precision = opts_.beam.coarse_precision * opts_.beam.precision;
  fp.probe_steps = opts_.beam.probe_steps;
  *params_->as<gpu::FrameParams>() = fp;

  vk::Recorder rec(ctx_);
  rec.fill(*counters_, 0, "clear counters");
  if (ray_) rec.dispatch(*ray_, {static_cast<uint32_t>(W), static_cast<uint32_t>(H), 1});
  else {
    const double built = beam_->compile_ms();  // a new sample count builds its pipelines now
    beam_->record(rec, *params_, *pixels_, *counters_, static_cast<uint32_t>(W), static_cast<uint32_t>(H), side,
                  opts_.work_map);
    compile_ms_ += beam_->compile_ms() - built;
    from_cache_ = beam_->from_cache();
  }
  RenderResult r;
  r.stats.passes = rec.submit_and_wait();
  r.stats.device_ms = rec.total_device_ms();

  Frame& f = r.frame;
  f.width = W;
  f.height = H;
  size_t n = static_cast<size_t>(W) * H;
  f.rgba.resize(4 * n);
  f.depth.resize(n);
  f.normal.resize(3 * n);
  const gpu::Pixel* px = pixels_->as<gpu::Pixel>();
  // The beam caster writes only hit pixels (see Pixel); the per-pixel
  // passes (ray, sample, analytic) write every pixel.
  const float* covered = beam_ ? beam_->covered() : nullptr;
  for (size_t i = 0; i < n; ++i) {
    if (covered && covered[i] == 0.0f) {  // a miss, whatever the pixel holds; a NaN coverage shows
      f.rgba[4 * i + 0] = fp.background.x;
      f.rgba[4 * i + 1] = fp.background.y;
      f.rgba[4 * i + 2] = fp.background.z;
      f.rgba[4 * i + 3] = 0.0f;
      f.depth[i] = INFINITY;
      f.normal[3 * i + 0] = f.normal[3 * i + 1] = f.normal[3 * i + 2] = 0.0f;
      continue;
    }
    std::memcpy(&f.rgba[4 * i], &px[i].rgba, 16);
    f.depth[i] = px[i].zn.x;
    f.normal[3 * i + 0] = px[i].zn.y;
    f.normal[3 * i + 1] = px[i].zn.z;
    f.normal[3 * i + 2] = px[i].zn.w;
  }
  const uint32_t* c = counters_->as<uint32_t>();
  RenderStats& s = r.stats;
  s.method = method_name(opts_.method);
  s.device = ctx_.info().name;
  s.driver = ctx_.info().driver;
  s.width = W;
  s.height = H;
  s.beams_per_pixel = scene.image.beams_per_pixel;
  s.interval_evals = c[gpu::kCounterIntervalEvals];
  s.point_evals = c[gpu::kCounterPointEvals];
  s.mean_value_evals = c[gpu::kCounterMeanValueEvals];
  s.undecided_beams = c[gpu::kCounterUndecided];
  s.undecided = s.undecided_beams + c[gpu::kCounterUndecidedSearch];
  s.singular = c[gpu::kCounterSingular];
  s.weak_normals = c[gpu::kCounterWeakNormal];
  s.compile_ms = compile_ms_;
  s.pipelines_built = beam_ ? beam_->pipelines_built() : 1;
  s.warmup_ms = warmup_ms_;
  s.spirv_from_cache = from_cache_;
  s.overflows = c[gpu::kCounterOverflow];
  // Every queue holds all the cells of its grid (BeamScheduler), so an entry
  // with no room is a bug, and the frame lacks its pixels.
  if (s.overflows > 0)
    throw Error(ErrorKind::Internal, "beam caster: " + std::to_string(s.overflows) +
                                         " queue entries found no room; the frame is incomplete");
  s.beams_per_level = beam_ ? beam_->beams_per_level(c) : std::vector<uint64_t>{static_cast<uint64_t>(n) * side * side};
  if (beam_) {
    s.interval_evals_per_level = beam_->evals_per_level(c);
    s.ops_per_level = beam_->ops_per_level(c);
    s.prune_evals_per_level = beam_->prune_evals_per_level(c);
    s.full_ops = beam_->full_ops();
  }
  if (beam_) s.probe_resolved = beam_->probe_resolved(c);
  if (beam_) s.fallback_pixels = c[gpu::kCounterQueue + gpu::kSearchSlot];
  s.device_memory_bytes = pixels_->size() + params_->size() + counters_->size() + (beam_ ? beam_->memory_bytes() : 0);
  if (beam_ && opts_.work_map) {
    BeamScheduler::WorkMap w = beam_->work_map();
    r.work_interval = std::move(w.interval);
    r.work_point = std::move(w.point);
  }
  s.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

static std::string json_str(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\';
    if (static_cast<unsigned char>(ch) < 0x20) continue;
    o += ch;
  }
  return o + "\"";
}

std::string to_json(const RenderStats& s) {
  std::ostringstream os;
  os.precision(6);
  os << "{\n  \"method\": " << json_str(s.method) << ",\n  \"device\": " << json_str(s.device)
     << ",\n  \"driver\": " << json_str(s.driver) << ",\n  \"width\": " << s.width << ",\n  \"height\": " << s.height
     << ",\n  \"beams_per_pixel\": " << s.beams_per_pixel << ",\n  \"device_ms\": " << s.device_ms
     << ",\n  \"wall_ms\": " << s.wall_ms << ",\n  \"compile_ms\": " << s.compile_ms << ",\n  \"pipelines_built\": " << s.pipelines_built
     << ",\n  \"warmup_ms\": " << s.warmup_ms
     << ",\n  \"spirv_from_cache\": " << (s.spirv_from_cache ? "true" : "false")
     << ",\n  \"interval_evals\": " << s.interval_evals << ",\n  \"mean_value_evals\": " << s.mean_value_evals
     << ",\n  \"point_evals\": " << s.point_evals
     << ",\n  \"undecided\": " << s.undecided << ",\n  \"undecided_beams\": " << s.undecided_beams
     << ",\n  \"singular_normals\": " << s.singular << ",\n  \"weak_normals\": " << s.weak_normals
     << ",\n  \"queue_overflows\": " << s.overflows << ",\n  \"probe_resolved\": " << s.probe_resolved
     << ",\n  \"fallback_pixels\": " << s.fallback_pixels
     << ",\n  \"device_memory_bytes\": " << s.device_memory_bytes << ",\n  \"beams_per_level\": [";
  for (size_t i = 0; i < s.beams_per_level.size(); ++i) os << (i ? ", " : "") << s.beams_per_level[i];
  os << "],\n  \"interval_evals_per_level\": [";
  for (size_t i = 0; i < s.interval_evals_per_level.size(); ++i) os << (i ? ", " : "") << s.interval_evals_per_level[i];
  os << "],\n  \"ops_per_level\": [";
  for (size_t i = 0; i < s.ops_per_level.size(); ++i) os << (i ? ", " : "") << s.ops_per_level[i];
  os << "],\n  \"prune_evals_per_level\": [";
  for (size_t i = 0; i < s.prune_evals_per_level.size(); ++i) os << (i ? ", " : "") << s.prune_evals_per_level[i];
  os << "],\n  \"full_ops\": " << s.full_ops;
  os << ",\n  \"passes\": [";
  for (size_t i = 0; i < s.passes.size(); ++i)
    os << (i ? ", " : "") << "{\"name\": " << json_str(s.passes[i].name) << ", \"device_ms\": " << s.passes[i].device_ms
       << "}";
  os << "]\n}\n";
  return os.str();
}

}  // namespace beamcast
