// The viewer's render thread. The UI thread never waits for the engine: it
// posts jobs (the newest replaces any not yet started) and takes finished
// images when there are any. A full-quality frame of a gallery scene, and
// more so building a new surface's pipelines, takes far longer on lavapipe
// than a UI frame may, so both happen here.
//
// The worker renders on its own Vulkan context (a second logical device on
// the window's physical device): lavapipe has one queue, and on a shared queue
// the window's small blit would wait behind a whole render.
//
// A new surface compiles in the background (SurfaceEditor::request). Until
// it is ready the worker renders the job's view of the new surface on the
// CPU (cpu/preview.h), at a size predicted to fit kFirstPreviewMs, then at
// twice the side, and so on up to the job's size, each stopped by a newer
// job or the build's arrival; then the compiled renderer renders the newest
// job at full quality. The previous surface is not shown for the new one.
#pragma once
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "cpu/preview.h"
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
  uint64_t surface_version = 0;  // SurfaceEditor::version() of the current (compiled) surface
  // A CPU preview of `formula` while its pipelines compile (smaller than
  // the job's size; the presenter scales it up). Stats hold only wall_ms.
  bool cpu_preview = false;
  std::string formula;  // the formula shown
};

// Wanted time of the first CPU preview after an edit: the 150 ms
// from edit to screen, less the parse and the present.
constexpr double kFirstPreviewMs = 100.0;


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
  // `factory` builds the renderers (tests pass a slow one); empty: real ones on ctx.
  RenderWorker(const vk::Context& ctx, std::function<void()> wake, int nice = 0, SurfaceEditor::Factory factory = {});
  ~RenderWorker();  // finishes the render in progress, then joins
  RenderWorker(const RenderWorker&) = delete;
  RenderWorker& operator=(const RenderWorker&) = delete;

  void post(RenderJob job);
  // The newest finished output not taken yet.
  std::optional<RenderOutput> take();
  SurfaceStatus status() const;
  // True while a job is pending or rendering, or a build or a larger CPU preview is to come.
  bool busy() const;
  // Rethrows an error that stopped the worker (a Vulkan error, a validation
  // message); the UI thread calls it every frame.
  void rethrow() const;

 private:
  void run();
  // The CPU preview of `job`'s surface (`surface`: the job's, or the current
  // one when the job's failed) at preview `level`; false if stopped or the
  // surface does not parse. Sets more_preview_ when a larger one follows.
  bool preview(const RenderJob& job, const Scene& surface, int level, RenderOutput& out);
  const vk::Context& ctx_;
  std::function<void()> wake_;
  int nice_ = 0;
  SurfaceEditor editor_;  // used only by the worker thread
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::optional<RenderJob> pending_;
  std::optional<RenderJob> last_job_;  // worker thread: re-rendered when a build lands
  bool built_ = false, more_preview_ = false;  // wake the worker without a new job
  int preview_level_ = 0;                      // worker thread: the next CPU preview's
  bool larger_preview_ = false;                // worker thread: the last preview was below the job's size
  std::atomic<bool> cancel_{false};            // stops a CPU preview: a new job or a finished build
  std::optional<Scene> good_surface_;          // worker thread: the newest request that did not fail
  std::string preview_key_;                    // worker thread: the surface of preview_expr_
  Expr preview_expr_;
  PreviewTape preview_tape_;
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
