// The viewer application: one window, the camera, the panel, hot reload,
// screenshots and the benchmark mode, over a RenderWorker that renders and a
// Presenter that shows. The UI thread never waits for a render, so a frame of
// the UI costs the same whatever the scene: input, ImGui, one blit.
//
// Quality: while the camera moves (a drag, the wheel, or within kSettle of
// the last change) the UI asks for previews at a reduced resolution chosen by
// a PreviewSchedule so a preview takes about its budget, with 1 beam per pixel, shown
// upscaled by the blit. When it stops, it asks for the full resolution at 1
// beam per pixel, then (with 4 beams per pixel chosen) the final image.
#pragma once
#include <chrono>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "viewer/orbit_camera.h"
#include "viewer/presenter.h"
#include "viewer/preview_schedule.h"
#include "viewer/render_worker.h"
#include "viewer/window.h"

namespace beamcast::viewer {

struct ViewerOptions {
  std::string scene_path;    // empty: <scenes>/default.toml, else the built-in scene
  std::string scenes_dir;    // the panel's scene list; empty: the scene's folder, else ./scenes
  int width = 640, height = 480;
  bool vsync = true;
  bool validate = false;
  std::string device;
  std::string method;        // overrides the scene's
  int bpp = 0;               // 1 or 4 overrides the scene's
  int screenshot_after = 0;  // save a screenshot after this many frames at full quality (0: never)
  std::string screenshot;    // base name of screenshot files (.png and .exr added)
  std::string window_shot;   // also save the whole window (panel included) as this PNG
  bool quit_after_screenshot = false;
  int bench_frames = 0;      // benchmark: orbit for this many frames, then measure still frames, print, quit
  bool hide_panel = false;
  bool heat = false;         // start with the heat map shown
  int render_nice = kRenderNice;  // the renderer's CPU priority below the UI's (0: the same)
};

class Viewer {
 public:
  explicit Viewer(const ViewerOptions& opts);
  ~Viewer();
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;
  // Runs until the window is closed (or a close is requested); returns the exit code.
  int run();
  // Asks the main loop to close (async-signal-safe: sets a flag).
  static void request_close();
  // Asks for another screenshot once the view is at full quality (async-signal-safe).
  static void request_screenshot();

 private:
  using Clock = std::chrono::steady_clock;
  struct ParamSlider {
    float value, lo, hi;
  };
  struct BenchState;

  // main loop steps (viewer.cpp)
  void wait_events();
  void poll_scene_file();
  void handle_input();
  void take_output();
  void update_job();
  void maybe_screenshot(bool full_quality_frame);
  // the benchmark mode (viewer_bench.cpp)
  void bench_record(const RenderOutput& out);  // a render it measures
  void bench_step();                           // once per UI frame
  // changes of what is rendered
  void view_changed(bool motion);
  bool load_scene_file(const std::string& path, bool reload);
  void apply_formula();
  void apply_params();
  void cycle_method();
  void toggle_bpp();
  void toggle_heat();
  void show_output();  // last_ on the window: its heat image or its shaded one
  bool heat_wanted() const { return heat_ && method_ == Method::Beam; }
  void save_screenshot(const std::string& base);
  bool full_quality_shown() const;
  // the panel (panel.cpp)
  void draw_panel();
  void draw_hud();
  void draw_surface_section();
  void draw_scene_section();
  void draw_heat_section();

  ViewerOptions opts_;
  // Owners, in construction order (destroyed in reverse): the engine's
  // context outlives the worker that renders on it and is destroyed after the
  // window's, so its pipeline cache is the one saved last.
  std::unique_ptr<GlfwSession> glfw_;
  std::unique_ptr<Window> window_;
  std::unique_ptr<vk::Context> engine_ctx_;
  std::unique_ptr<RenderWorker> worker_;
  std::unique_ptr<vk::Context> ui_ctx_;
  std::unique_ptr<Surface> surface_;
  bool imgui_glfw_ = false;  // ImGui context and its GLFW backend are up
  std::unique_ptr<Presenter> presenter_;

  // what is rendered
  Scene scene_;                   // the scene with the user's edits (formula, params)
  std::string scene_path_;        // empty: built-in
  std::filesystem::file_time_type scene_mtime_{};
  Clock::time_point last_poll_{};
  Scene file_scene_;              // the file as last loaded (to see what a reload changed)
  std::string scene_error_;       // the last scene file that failed to load, why
  OrbitCamera camera_;
  Method method_ = Method::Beam;
  int bpp_ = 1;
  bool heat_ = false;             // H: show the work heat map instead of the shaded image
  std::vector<Method> methods_;   // those this engine knows (method_by_name)
  std::vector<std::string> scene_list_;
  std::string scenes_dir_;

  // job bookkeeping
  uint64_t generation_ = 1;
  std::optional<std::pair<uint64_t, Stage>> posted_, shown_;
  std::optional<RenderOutput> last_;  // the output on screen
  Clock::time_point last_motion_{};
  PreviewSchedule preview_;  // the preview's resolution while moving

  // input
  bool orbiting_ = false, panning_ = false;
  double cursor_x_ = 0, cursor_y_ = 0;
  double wheel_ = 0.0;
  std::deque<int> keys_;
  bool show_panel_ = true;

  // panel edits
  std::string formula_edit_;
  bool formula_pending_ = false;
  Clock::time_point formula_edit_time_{};
  std::map<std::string, ParamSlider> sliders_;
  std::string message_;  // last screenshot / status line

  // Redraws: the window is drawn only when something on it changed (a new
  // image, input, the worker's status), for this many more frames; on a
  // software device every UI frame takes CPU time the renderer needs.
  int redraw_ = 2;
  std::string last_status_;  // the worker's status as last drawn
  // frame timing (UI), screenshots, benchmark
  Clock::time_point last_present_{};
  std::deque<Clock::time_point> presents_;  // recent presents, for the HUD's rate
  std::deque<double> work_ms_;               // recent loop iterations' work (waiting excluded)
  int full_frames_ = 0;
  bool shot_done_ = false;
  int shot_counter_ = 0;
  std::unique_ptr<BenchState> bench_;
};

}  // namespace beamcast::viewer
