// For the viewer's tests: wait for a RenderWorker's next output.
#pragma once
#include <chrono>
#include <optional>
#include <thread>

#include "viewer/render_worker.h"

namespace beamcast::test {

// The worker's next finished output, polled every 10 ms for up to 60 s (a
// first compile under validation is slow); rethrows the worker's error;
// empty if none came.
inline std::optional<viewer::RenderOutput> wait_output(viewer::RenderWorker& worker) {
  for (int i = 0; i < 6000; ++i) {
    worker.rethrow();
    if (auto out = worker.take()) return out;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return std::nullopt;
}

// The next output rendered by a compiled renderer, skipping CPU previews
// (shown while a new surface compiles).
inline std::optional<viewer::RenderOutput> wait_full_output(viewer::RenderWorker& worker) {
  for (;;) {
    std::optional<viewer::RenderOutput> out = wait_output(worker);
    if (!out || !out->cpu_preview) return out;
  }
}

}  // namespace beamcast::test
