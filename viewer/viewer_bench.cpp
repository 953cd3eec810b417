#include "viewer/viewer_bench.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

namespace beamcast::viewer {

namespace {
// Degrees of orbit per UI frame while "moving", and the number of
// full-quality images measured while still.
constexpr double kBenchOrbitPx = 1.0 / 0.005 * (M_PI / 180.0);  // 1 degree per frame, in drag pixels
constexpr int kBenchStillImages = 5;
}  // namespace

void Viewer::bench_record(const RenderOutput& out) {
  BenchState& b = *bench_;
  if (b.phase == BenchState::Moving && out.stage == Stage::Preview) {
    ++b.images;
    b.preview_wall.push_back(out.stats.wall_ms);
    b.preview_device.push_back(out.stats.device_ms);
    b.pixels += static_cast<double>(out.frame.width) * out.frame.height;
  } else if (b.phase == BenchState::Still && out.stage == Stage::Full && out.generation == generation_) {
    b.still_wall.push_back(out.stats.wall_ms);
    b.still_device.push_back(out.stats.device_ms);
  }
}

void Viewer::bench_step() {
  BenchState& b = *bench_;
  auto now = Clock::now();
  auto since = [&](Clock::time_point t) { return std::chrono::duration<double>(now - t).count(); };
  switch (b.phase) {
    case BenchState::WarmUp:  // the first full-quality image (compiles included)
      if (full_quality_shown()) {
        b.phase = BenchState::Moving;
        b.t0 = now;
        b.frames = 0;
        b.presents = 0;
        b.max_frame_ms = 0.0;
      }
      break;
    case BenchState::Moving:
      camera_.orbit(kBenchOrbitPx, 0.0);
      view_changed(true);
      if (++b.frames >= opts_.bench_frames) {
        b.moving_s = since(b.t0);
        b.moving_ui_fps = b.frames / b.moving_s;
        b.moving_presents = b.presents / b.moving_s;
        b.phase = BenchState::Settling;
        b.t0 = now;
      }
      break;
    case BenchState::Settling:  // from the last motion to the final image
      if (full_quality_shown()) {
        b.settle_ms = 1000.0 * since(b.t0);
        b.phase = BenchState::Still;
        b.t0 = now;
        b.still_frames = 0;
        b.presents = 0;
        view_changed(false);  // render the same view again, at full quality
      }
      break;
    case BenchState::Still:
      ++b.still_frames;
      if (full_quality_shown()) {
        if (static_cast<int>(b.still_wall.size()) >= kBenchStillImages) {
          b.phase = BenchState::Done;
        } else {
          view_changed(false);
        }
      }
      break;
    case BenchState::Done: break;
  }
  if (b.phase != BenchState::Done) return;
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  int fw = 0, fh = 0;
  window_->framebuffer_size(fw, fh);
  double still_s = since(b.t0);
  double n = std::max(1, b.images);
  std::string name = scene_path_.empty() ? "built-in" : std::filesystem::path(scene_path_).filename().string();
  std::printf("bench %s %dx%d method %s bpp %d present %s render-nice %d\n", name.c_str(), fw, fh,
              method_name(method_), bpp_, presenter_->present_mode_name(), opts_.render_nice);
  std::printf("  moving: %.1f images/s of %.0f px on average (scale now %.2f), median render %.1f ms wall %.1f ms "
              "device; ui: input %.1f/s, %.1f frames drawn/s\n",
              b.images / b.moving_s, b.pixels / n, preview_.scale(), median(b.preview_wall), median(b.preview_device),
              b.moving_ui_fps, b.moving_presents);
  std::printf("  still: full quality %.0f ms after the camera stops; then median render %.1f ms wall %.1f ms device "
              "(%.2f images/s); ui: input %.1f/s, %.1f frames drawn/s\n",
              b.settle_ms, median(b.still_wall), median(b.still_device), 1000.0 / median(b.still_wall),
              b.still_frames / still_s, b.presents / still_s);
  std::printf("  longest ui frame (input to present): %.1f ms\n", b.max_frame_ms);
  std::fflush(stdout);
  glfwSetWindowShouldClose(window_->get(), GLFW_TRUE);
  bench_.reset();
}

}  // namespace beamcast::viewer
