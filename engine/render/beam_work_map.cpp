// The beam caster's work map (RenderOptions::work_map): one cell per beam
// of each grid (its interval evaluations), one per sample for the probe
// (its point evaluations), then two per pixel for shading; spread back over
// the image's pixels after the frame.
#include <algorithm>

#include "render/beam.h"

namespace beamcast {

uint64_t BeamScheduler::lay_out_work_map() {
  const FrameSize& f = frame_;
  work_offsets_.clear();
  uint64_t cells = 0;
  for (uint32_t l = 0; l < f.levels; ++l) {  // grid l: ceil(ws / side) x ceil(hs / side)
    const uint32_t side = f.tile >> l;
    work_offsets_.push_back(static_cast<uint32_t>(cells));
    cells += static_cast<uint64_t>((f.ws + side - 1) / side) * ((f.hs + side - 1) / side);
  }
  work_offsets_.push_back(static_cast<uint32_t>(cells));  // the probe's cells: one per sample
  cells += static_cast<uint64_t>(f.ws) * f.hs;
  work_offsets_.push_back(static_cast<uint32_t>(cells));  // shading's: two per pixel
  cells += 2ull * f.width * f.height;
  return cells;
}

BeamScheduler::WorkMap BeamScheduler::work_map() const {
  if (!work_recorded_) throw Error(ErrorKind::Internal, "work_map: the last frame was recorded without one");
  const FrameSize& f = frame_;
  const uint32_t* w = work_->as<uint32_t>();
  const uint32_t ws = f.ws, hs = f.hs, spp = f.spp;
  const size_t n = static_cast<size_t>(f.width) * f.height;
  WorkMap m{std::vector<float>(n, 0.0f), std::vector<float>(n, 0.0f)};
  // Spread each beam's count evenly over the pixels it covers (clipped to the
  // image: edge beams are smaller), then add shading's per-pixel counts.
  for (uint32_t l = 0; l < f.levels; ++l) {
    const uint32_t side = f.tile >> l, row = (ws + side - 1) / side;
    for (uint32_t cy = 0; cy * side < hs; ++cy)
      for (uint32_t cx = 0; cx * side < ws; ++cx) {
        uint32_t v = w[work_offsets_[l] + cy * row + cx];
        if (v == 0) continue;
        uint32_t x1 = std::min(ws, (cx + 1) * side), y1 = std::min(hs, (cy + 1) * side);
        float per_sample = static_cast<float>(v) / static_cast<float>((x1 - cx * side) * (y1 - cy * side));
        for (uint32_t y = cy * side; y < y1; ++y)
          for (uint32_t x = cx * side; x < x1; ++x) m.interval[(y / spp) * f.width + x / spp] += per_sample;
      }
  }
  // The probe's point evaluations, per sample.
  for (uint32_t y = 0; y < hs; ++y)
    for (uint32_t x = 0; x < ws; ++x)
      m.point[(y / spp) * f.width + x / spp] += static_cast<float>(w[work_offsets_[f.levels] + y * ws + x]);
  const uint32_t shading = work_offsets_[f.levels + 1];
  for (size_t i = 0; i < n; ++i) {
    m.interval[i] += static_cast<float>(w[shading + i]);
    m.point[i] += static_cast<float>(w[shading + n + i]);
  }
  return m;
}

}  // namespace beamcast
