// The preview resolution while the camera moves: a fixed ladder of scales
// (window pixels per preview pixel, along each side) and a controller that
// picks the finest rung whose predicted render time fits the budget.
// Header-only and windowless: tests/viewer/test_preview_schedule.cpp.
//
// Why a ladder instead of a free scale: the preview size then takes at most
// kPreviewScales.size() values per window size. Each new size reallocates
// the renderer's pixel buffers and the presenter's source image, and a
// driver that specialises shaders on the uniform buffer (lavapipe inlines
// uniforms; the image size is still there) could compile one variant per
// size. On lavapipe a first frame at a new size costs the same as a repeat
// (no recompile), so the ladder is for the allocations and the controller's
// stability: a free multiplicative controller wanders over many sizes in a
// session.
//
// Why a cost model: a beam-cast frame's time on lavapipe is close to linear
// in its pixels, plus a fixed cost that depends on the scene, so a line
// through the times of two rungs predicts them all: the
// controller jumps straight to the right rung instead of stepping once per
// preview, and each rung's time is averaged (timings on a shared CPU are noisy).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>

namespace beamcast::viewer {

inline constexpr std::array<double, 7> kPreviewScales{1.0, 1.25, 1.6, 2.0, 2.5, 3.2, 4.0};

class PreviewSchedule {
 public:
  // budget_ms: the wanted render time of a preview. 40 ms: 25 images/s
  // while moving, which on a 2-core lavapipe machine still leaves the UI its
  // share of the CPU (drawing a UI frame is not free there).
  explicit PreviewSchedule(double budget_ms = 40.0) : budget_ms_(budget_ms) {}

  double scale() const { return kPreviewScales[level_]; }
  int level() const { return level_; }
  double budget_ms() const { return budget_ms_; }
  // The preview's size for a window of w x h (at least 1 x 1).
  int width(int w) const { return std::max(1, static_cast<int>(std::lround(w / scale()))); }
  int height(int h) const { return std::max(1, static_cast<int>(std::lround(h / scale()))); }

  // A preview of `pixels` took `wall_ms`: update the cost model and pick the
  // rung for the next preview of a w x h window.
  void observe(double wall_ms, double pixels, int w, int h) {
    if (!(pixels > 0.0) || !(wall_ms >= 0.0)) return;
    ++count_;
    Rung& r = rungs_[level_];
    // A sample far over the average (a heavier view came into sight) is
    // believed at once; otherwise averaged (timings on a shared CPU are noisy).
    bool fresh = r.seen > 0 && count_ - r.seen <= kMemory;
    r.ms = !fresh || wall_ms > 2.0 * r.ms ? wall_ms : (1.0 - kSmoothing) * r.ms + kSmoothing * wall_ms;
    r.pixels = pixels;
    r.seen = count_;
    // The fixed cost from this rung and the most recently seen other one
    // (the line through two points); the default until there are two.
    const Rung* other = nullptr;
    for (const Rung& o : rungs_)
      if (&o != &r && o.seen > 0 && count_ - o.seen <= kMemory && (!other || o.seen > other->seen)) other = &o;
    if (other && std::fabs(other->pixels - r.pixels) > 0.1 * r.pixels) {
      double f = (r.ms * other->pixels - other->ms * r.pixels) / (other->pixels - r.pixels);
      fixed_ms_ = std::clamp(f, 0.0, 0.8 * std::min(r.ms, other->ms));
    }
    double cost = std::max(r.ms - fixed_ms_, 0.0) / r.pixels;  // ms per pixel
    auto predict = [&](int level) {
      double s = kPreviewScales[level];
      return fixed_ms_ + cost * std::round(w / s) * std::round(h / s);
    };
    int last = static_cast<int>(kPreviewScales.size()) - 1;
    if (predict(level_) > kCoarserAbove * budget_ms_) {
      while (level_ < last && predict(level_) > budget_ms_) ++level_;
    } else {
      while (level_ > 0 && predict(level_ - 1) <= kFinerBelow * budget_ms_) --level_;
    }
  }
  double fixed_ms() const { return fixed_ms_; }

 private:
  // Hysteresis: go coarser when the prediction is 20% over the budget, finer
  // only where the finer rung is predicted 15% under it (a rung is ~1.56x
  // the pixels of the next coarser one), so noise does not flip rungs.
  static constexpr double kCoarserAbove = 1.2, kFinerBelow = 0.85;
  static constexpr double kSmoothing = 0.3;  // weight of the newest sample
  static constexpr long kMemory = 40;        // a rung's average is forgotten after this many previews
  struct Rung {
    double ms = 0.0, pixels = 0.0;
    long seen = 0;  // count_ at its last sample; 0: never
  };
  double budget_ms_;
  // The fixed cost of a frame whatever its size: scene-dependent (more for
  // costlier formulas), estimated from two rungs.
  double fixed_ms_ = 4.0;
  std::array<Rung, kPreviewScales.size()> rungs_{};
  long count_ = 0;
  int level_ = 3;       // 2.0 until the first preview says better
};

}  // namespace beamcast::viewer
