// The viewer's benchmark mode (beamcast-view --bench-frames N): orbit for N UI
// frames, let the camera settle, render a few still full-quality images,
// print the rates, quit. Viewer::BenchState is its bookkeeping.
#pragma once
#include <vector>

#include "viewer/viewer.h"

namespace beamcast::viewer {

struct Viewer::BenchState {
  enum Phase { WarmUp, Moving, Settling, Still, Done } phase = WarmUp;
  int frames = 0, presents = 0;
  Clock::time_point t0;
  double max_frame_ms = 0.0;  // the longest loop iteration's work: how long input waited at worst
  double moving_presents = 0.0;
  // moving
  int images = 0;
  std::vector<double> preview_wall, preview_device;
  double pixels = 0.0;
  double moving_s = 0.0, moving_ui_fps = 0.0;
  // still
  int still = 0;
  std::vector<double> still_wall, still_device;
  double settle_ms = 0.0;
  int still_frames = 0;
};

}  // namespace beamcast::viewer
