// RenderWorker: one thread, one pending job (newest wins), one finished
// output (newest wins). See render_worker.h.
#include "viewer/render_worker.h"

#include <sys/resource.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace beamcast::viewer {

namespace {
// Lowers the calling thread's priority by `nice` (on Linux, `who` 0 of
// PRIO_PROCESS is the calling thread). Best effort: a failure only costs
// responsiveness.
void lower_priority(int nice) {
  if (nice <= 0) return;
  errno = 0;
  int now = getpriority(PRIO_PROCESS, 0);
  if (errno == 0) setpriority(PRIO_PROCESS, 0, std::min(now + nice, 19));  // 19: the lowest priority
}
}  // namespace

std::unique_ptr<vk::Context> make_render_context(const vk::ContextOptions& opts, int nice) {
  std::unique_ptr<vk::Context> ctx;
  std::exception_ptr error;
  std::thread t([&] {
    lower_priority(nice);
    try {
      ctx = std::make_unique<vk::Context>(opts);
    } catch (...) {
      error = std::current_exception();
    }
  });
  t.join();
  if (error) std::rethrow_exception(error);
  return ctx;
}

std::vector<uint8_t> to_rgba8(const Frame& f) {
  // A table of the transfer function at 4096 points is much cheaper than
  // pow() per channel (1.2 M channels at 640x480) and, at 12 bits of input,
  // lands within one 8-bit step of it.
  constexpr int kLut = 4096;
  static const std::vector<uint8_t> lut = [] {
    std::vector<uint8_t> t(kLut + 1);
    for (int i = 0; i <= kLut; ++i)
      t[i] = static_cast<uint8_t>(std::lround(255.0f * linear_to_srgb(static_cast<float>(i) / kLut)));
    return t;
  }();
  size_t n = static_cast<size_t>(f.width) * f.height;
  std::vector<uint8_t> out(4 * n);
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      float v = f.rgba[4 * i + c];
      v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
      out[4 * i + c] = lut[static_cast<size_t>(std::lround(v * kLut))];
    }
    out[4 * i + 3] = 255;
  }
  return out;
}

RenderWorker::RenderWorker(const vk::Context& ctx, std::function<void()> wake, int nice, SurfaceEditor::Factory factory)
    : ctx_(ctx),
      wake_(std::move(wake)),
      nice_(nice),
      editor_(factory ? SurfaceEditor(std::move(factory)) : SurfaceEditor(ctx)),
      thread_([this] { run(); }) {}

RenderWorker::~RenderWorker() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cancel_ = true;
  cv_.notify_all();
  thread_.join();
  editor_.wait_build();  // its callback uses mu_ and cv_, which go first
}

void RenderWorker::post(RenderJob job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    pending_ = std::move(job);
  }
  cancel_ = true;
  cv_.notify_all();
}

std::optional<RenderOutput> RenderWorker::take() {
  std::lock_guard<std::mutex> lock(mu_);
  std::optional<RenderOutput> out = std::move(done_);
  done_.reset();
  return out;
}

SurfaceStatus RenderWorker::status() const {
  std::lock_guard<std::mutex> lock(mu_);
  return status_;
}

bool RenderWorker::busy() const {
  std::lock_guard<std::mutex> lock(mu_);
  return rendering_ || pending_.has_value() || status_.building || more_preview_;
}

void RenderWorker::rethrow() const {
  std::lock_guard<std::mutex> lock(mu_);
  if (fatal_) std::rethrow_exception(fatal_);
}

bool RenderWorker::preview(const RenderJob& job, const Scene& surface, int level, RenderOutput& out) {
  std::string k = surface.formula + "|params";
  for (const auto& [name, value] : surface.params) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "|%.17g", value);  // round-trips: equal exactly when the values are
    k += "|" + name + buf;
  }
  if (k != preview_key_) {
    if (const Expr* e = editor_.parsed(surface)) {
      preview_expr_ = *e;
    } else {
      try {
        preview_expr_ = parse(surface.formula, surface.params);
      } catch (const Error&) {  // (the editor reports it)
        preview_key_.clear();
        return false;
      }
    }
    preview_tape_ = make_preview_tape(preview_expr_);
    preview_key_ = k;
  }
  Scene view = job.scene;
  view.formula = surface.formula;
  view.params = surface.params;
  view.bounds = surface.bounds;
  preview_size(preview_ms_per_pixel(preview_tape_), kFirstPreviewMs, job.scene.image.width, job.scene.image.height, level,
               view.image.width, view.image.height);
  PreviewOptions po;
  po.cancel = &cancel_;
  const auto t0 = std::chrono::steady_clock::now();
  if (!render_preview(preview_expr_, preview_tape_, view, out.frame, po)) return false;
  out.stats.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  out.rgba8 = to_rgba8(out.frame);
  out.cpu_preview = true;
  out.formula = surface.formula;
  out.generation = job.generation;
  out.stage = job.stage;
  out.surface_version = editor_.version();
  larger_preview_ = view.image.width < job.scene.image.width || view.image.height < job.scene.image.height;
  return true;
}

void RenderWorker::run() {
  lower_priority(nice_);
  editor_.set_on_built([this] {
    {
      std::lock_guard<std::mutex> lock(mu_);
      built_ = true;
    }
    cancel_ = true;
    cv_.notify_all();
  });
  for (;;) {
    RenderJob job;
    bool new_job = false;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stop_ || pending_.has_value() || built_ || (more_preview_ && last_job_); });
      if (stop_) return;
      if (pending_) {
        job = std::move(*pending_);
        pending_.reset();
        new_job = true;
      } else if (last_job_) {
        job = *last_job_;  // a build landed, or a larger preview follows
      } else {
        built_ = false;
        continue;
      }
      built_ = more_preview_ = false;
      cancel_ = false;
      rendering_ = true;
    }
    try {
      if (new_job) {
        // A new surface, or a moving camera, starts the previews small again.
        if (job.stage == Stage::Preview || !last_job_ || last_job_->scene.formula != job.scene.formula ||
            last_job_->scene.params != job.scene.params)
          preview_level_ = 0;
        last_job_ = job;
      }
      editor_.poll();
      const SurfaceEditor::Request req = editor_.request(job.scene, job.options);
      {
        std::lock_guard<std::mutex> lock(mu_);
        status_.building = editor_.building();
        status_.error = editor_.error();
        status_.version = editor_.version();
        if (req != SurfaceEditor::Request::Failed) status_.formula = job.scene.formula;
        else if (editor_.has_surface()) status_.formula = editor_.surface().formula;
      }
      wake_();
      std::optional<RenderOutput> out;
      larger_preview_ = false;
      if (req != SurfaceEditor::Request::Failed) good_surface_ = job.scene;
      if (editor_.building()) {
        // The builder holds the device: the newest good surface on the CPU
        // (after a formula error, the one being built or shown).
        if (good_surface_) {
          out.emplace();
          if (preview(job, *good_surface_, preview_level_, *out)) ++preview_level_;
          else out.reset();
        }
      } else if (editor_.has_surface()) {
        RenderResult r = editor_.render(job.scene);
        ctx_.check_validation();
        out.emplace();
        out->generation = job.generation;
        out->stage = job.stage;
        out->rgba8 = to_rgba8(r.frame);
        if (!r.work_interval.empty()) out->heat = heat_image(r.work_interval);
        out->frame = std::move(r.frame);
        out->stats = std::move(r.stats);
        out->surface_version = editor_.version();
        out->formula = editor_.surface().formula;
        last_job_.reset();  // done: nothing to refine until the next job
      }
      std::lock_guard<std::mutex> lock(mu_);
      more_preview_ = editor_.building() && out && out->cpu_preview && larger_preview_;
      if (out) done_ = std::move(out);
      rendering_ = false;
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu_);
      fatal_ = std::current_exception();
      rendering_ = false;
      stop_ = true;
    }
    wake_();
    std::lock_guard<std::mutex> lock(mu_);
    if (stop_) return;
  }
}

}  // namespace beamcast::viewer
