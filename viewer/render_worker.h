// The viewer's render thread. The UI thread never waits for the engine: it
// posts jobs (the newest replaces any not yet started) and takes finished
// images when there are any. A full-quality frame of a gallery scene, and
// more so building a new surface's pipelines, takes far longer on lavapipe
// than a UI frame may, so both happen here.
//
// The worker renders on its own Vulkan context (a second logical device on
// the window's physical device): lavapipe has one queue, and on a shared queue
// the window's small blit would wait behind a whole render.
#pragma once
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "viewer/heat_map.h"
#include "viewer/surface_editor.h"

namespace beamcast::viewer {

// How a job renders.
enum class Stage {
  Preview,  // the camera is moving: reduced resolution, 1 beam per pixel
  Full1,    // still: full resolution, 1 beam per pixel (the first refinement)
  Full,     // still: full resolution at the chosen beams per pixel (final)
};

struct RenderJob {
  uint64_t generation = 0;  // the UI's view state this job is for (camera, size, surface, method, bpp)
  Stage stage = Stage::Full;
  Scene scene;              // wanted surface, view, and image size and beams per pixel to render
  RenderOptions options;    // the method and its knobs; work_map: also make the heat image
};

struct RenderOutput {
  uint64_t generation = 0;
  Stage stage = Stage::Full;
  Frame frame;                 // linear RGBA etc., for screenshots
  std::vector<uint8_t> rgba8;  // sRGB-encoded RGBA8, for the window
  // With the job's options.work_map and the beam method: the heat image of
  // the interval evaluations per pixel (same size as the frame). Empty for
  // the other methods, which record no per-pixel work.
  std::optional<HeatImage> heat;
  RenderStats stats;
  uint64_t surface_version = 0;  // SurfaceEditor::version() of the surface rendered
};

// The surface state as the panel shows it.
struct SurfaceStatus {
  bool building = false;               // a new surface is being compiled now
  std::optional<SurfaceError> error;   // the latest request failed (the previous surface is shown)
  std::string formula;                 // the formula on screen
  uint64_t version = 0;
};

class RenderWorker {
 public:
  // `wake` is called (from the worker thread) when an output is ready or the
  // status changed; glfwPostEmptyEvent is the window's.
  // `nice`: how much lower than its creator's the render thread's CPU
  // priority is (the viewer passes kRenderNice).
  RenderWorker(const vk::Context& ctx, std::function<void()> wake, int nice = 0);
  ~RenderWorker();  // finishes the render in progress, then joins
  RenderWorker(const RenderWorker&) = delete;
  RenderWorker& operator=(const RenderWorker&) = delete;

  void post(RenderJob job);
  // The newest finished output not taken yet.
  std::optional<RenderOutput> take();
  SurfaceStatus status() const;
  // True while a job is pending or rendering.
  bool busy() const;
  // Rethrows an error that stopped the worker (a Vulkan error, a validation
  // message); the UI thread calls it every frame.
  void rethrow() const;

 private:
  void run();
  const vk::Context& ctx_;
  std::function<void()> wake_;
  int nice_ = 0;
  SurfaceEditor editor_;  // used only by the worker thread
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::optional<RenderJob> pending_;
  std::optional<RenderOutput> done_;
  SurfaceStatus status_;
  bool rendering_ = false, stop_ = false;
  std::exception_ptr fatal_;
  std::thread thread_;  // last: started once everything above exists
};

// sRGB-encoded RGBA8 of a frame (alpha 255: the colour is composited).
std::vector<uint8_t> to_rgba8(const Frame& f);

// The renderer's scheduling priority relative to the UI's: nice +10, whose
// CFS weight (110) is about a tenth of the UI's (1024), so on a software
// device the window's own small share of work (the blit, ImGui, the present)
// runs as soon as it is ready instead of queueing behind a render for the
// CPU. A render still gets the whole CPU while the UI idles.
constexpr int kRenderNice = 10;

// Creates the engine's context on a thread `nice` levels below the caller
// (the viewer's --render-nice, default kRenderNice): a software device's
// worker threads (lavapipe's thread pool and queue thread) are created with
// the context and inherit its creator's priority. Errors propagate.
std::unique_ptr<vk::Context> make_render_context(const vk::ContextOptions& opts, int nice);

}  // namespace beamcast::viewer
