// The viewer's main loop: input, hot reload, the quality schedule, jobs for
// the render worker, presentation and screenshots. The panel is drawn in
// panel.cpp, the benchmark mode runs in viewer_bench.cpp.
#include "viewer/viewer.h"

#include "viewer/viewer_bench.h"

#include <OpenImageIO/imageio.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_vulkan.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <thread>

namespace beamcast::viewer {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_close_requested{false};
std::atomic<bool> g_shot_requested{false};

// The camera counts as moving this long after its last change: long enough
// to bridge the gaps between mouse events of one drag, short enough that
// refinement starts as soon as the hand stops.
constexpr auto kSettle = std::chrono::milliseconds(150);
// The preview's resolution while moving: viewer/preview_schedule.h (a ladder
// of scales, 1 to 4, and a cost model aiming at its budget). The budget can
// be overridden for experiments with BEAMCAST_VIEW_PREVIEW_MS.
double preview_budget_ms() {
  const char* e = std::getenv("BEAMCAST_VIEW_PREVIEW_MS");
  double v = e ? std::atof(e) : 0.0;
  return v > 0.0 ? v : PreviewSchedule().budget_ms();
}
// A formula in the text box is compiled this long after the last keystroke
// (or at once on Enter): typing a formula does not start a compile per key.
constexpr auto kFormulaDebounce = std::chrono::milliseconds(600);
// The scene file's modification time is polled twice a second.
constexpr auto kPollInterval = std::chrono::milliseconds(500);
// With vsync on, the UI loop runs at most at 60 Hz even where presentation
// does not block (a virtual display): its frames would only take CPU time
// from the renderer on a software device.
constexpr double kVsyncFrameMs = 1000.0 / 60.0;
// While idle (nothing moving, rendering or pending) the loop still wakes
// this often to poll the scene file.
constexpr double kIdleWaitS = 0.25;
// UI frames kept for the HUD's rates.
constexpr size_t kFrameHistory = 60;
// Frames drawn after an input event: ImGui reacts to a click or a hover over
// the next frame or two.
constexpr int kRedrawFrames = 3;

bool same_camera(const Camera& a, const Camera& b) {
  return a.eye == b.eye && a.target == b.target && a.up == b.up && a.projection == b.projection &&
         a.fovy_deg == b.fovy_deg && a.height == b.height && a.near == b.near;
}

Viewer* self(GLFWwindow* win) { return static_cast<Viewer*>(glfwGetWindowUserPointer(win)); }

void write_rgb_png(const WindowCapture& c, const std::string& path) {
  auto out = OIIO::ImageOutput::create(path);
  OIIO::ImageSpec spec(c.width, c.height, 3, OIIO::TypeDesc::UINT8);
  if (!out || !out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, c.rgb.data()) || !out->close())
    throw Error(ErrorKind::Io, "cannot write " + path);
}

}  // namespace

void Viewer::request_close() { g_close_requested = true; }
void Viewer::request_screenshot() { g_shot_requested = true; }

Viewer::Viewer(const ViewerOptions& opts) : opts_(opts), preview_(preview_budget_ms()) {
  for (const char* name : {"beam", "ray", "sample", "analytic"}) {
    try {
      methods_.push_back(method_by_name(name));
    } catch (const Error&) {
      // not in this engine (yet)
    }
  }
  scene_path_ = opts.scene_path;
  if (scene_path_.empty() && fs::exists("scenes/default.toml")) scene_path_ = "scenes/default.toml";
  scenes_dir_ = opts.scenes_dir;
  if (scenes_dir_.empty())
    scenes_dir_ = !scene_path_.empty() ? fs::path(scene_path_).parent_path().string() : std::string("scenes");
  if (scenes_dir_.empty()) scenes_dir_ = ".";
  if (fs::is_directory(scenes_dir_))
    for (const auto& e : fs::directory_iterator(scenes_dir_))
      if (e.path().extension() == ".toml") scene_list_.push_back(e.path().string());
  std::sort(scene_list_.begin(), scene_list_.end());

  if (!scene_path_.empty()) {
    Scene s = load_scene(scene_path_);  // a broken file at start-up is an error (exit 4)
    scene_mtime_ = fs::last_write_time(scene_path_);
    scene_ = s;
  } else {
    scene_ = default_scene();
  }
  file_scene_ = scene_;
  if (!opts.method.empty()) scene_.render.method = method_by_name(opts.method);
  if (opts.bpp) scene_.image.beams_per_pixel = opts.bpp;
  method_ = scene_.render.method;
  bpp_ = scene_.image.beams_per_pixel;
  camera_.reset(scene_.camera);
  formula_edit_ = scene_.formula;
  for (const auto& [name, v] : scene_.params) {
    float r = static_cast<float>(std::max(1.0, std::fabs(v)));
    sliders_[name] = {static_cast<float>(v), static_cast<float>(v) - r, static_cast<float>(v) + r};
  }
  show_panel_ = !opts.hide_panel;
  heat_ = opts.heat;

  glfw_ = std::make_unique<GlfwSession>();
  std::string title = "beamcast-view: " + (scene_path_.empty() ? std::string("built-in torus") : scene_path_);
  window_ = std::make_unique<Window>(opts.width, opts.height, title);
  ui_ctx_ = std::make_unique<vk::Context>(presentation_options(opts.validate, opts.device));
  vk::ContextOptions eo;
  eo.validate = opts.validate;
  eo.device = std::to_string(ui_ctx_->info().index);
  engine_ctx_ = make_render_context(eo, opts.render_nice);
  if (engine_ctx_->info().name != ui_ctx_->info().name)
    throw Error(ErrorKind::Vulkan, "the engine's device (" + engine_ctx_->info().name + ") is not the window's (" +
                                       ui_ctx_->info().name + ")");
  worker_ = std::make_unique<RenderWorker>(*engine_ctx_, [] { glfwPostEmptyEvent(); }, opts.render_nice);
  surface_ = std::make_unique<Surface>(ui_ctx_->instance(), window_->get());

  // Our callbacks first: ImGui's GLFW backend chains to them.
  GLFWwindow* w = window_->get();
  glfwSetWindowUserPointer(w, this);
  glfwSetKeyCallback(w, [](GLFWwindow* win, int key, int, int action, int) {
    if (action == GLFW_PRESS) self(win)->keys_.push_back(key);
    self(win)->redraw_ = kRedrawFrames;
  });
  glfwSetCharCallback(w, [](GLFWwindow* win, unsigned) { self(win)->redraw_ = kRedrawFrames; });
  glfwSetScrollCallback(w, [](GLFWwindow* win, double, double dy) {
    self(win)->wheel_ += dy;
    self(win)->redraw_ = kRedrawFrames;
  });
  glfwSetMouseButtonCallback(w, [](GLFWwindow* win, int, int, int) { self(win)->redraw_ = kRedrawFrames; });
  // Motion redraws only where the panel may react (hover); a camera drag
  // shows nothing new until the next image.
  glfwSetCursorPosCallback(w, [](GLFWwindow* win, double, double) {
    if (!self(win)->orbiting_ && !self(win)->panning_) self(win)->redraw_ = kRedrawFrames;
  });
  glfwSetWindowRefreshCallback(w, [](GLFWwindow* win) { self(win)->redraw_ = kRedrawFrames; });
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini written into the working folder
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForVulkan(w, true);
  imgui_glfw_ = true;
  presenter_ = std::make_unique<Presenter>(*ui_ctx_, surface_->get(), *window_, opts.vsync);
  presenter_->set_background(scene_.shading.background);
  if (opts.bench_frames > 0) bench_ = std::make_unique<BenchState>();
  glfwGetCursorPos(w, &cursor_x_, &cursor_y_);
}

Viewer::~Viewer() {
  presenter_.reset();
  if (imgui_glfw_) {
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
}

// --- what is rendered --------------------------------------------------------

void Viewer::view_changed(bool motion) {
  ++generation_;
  if (motion) last_motion_ = Clock::now();
}

bool Viewer::load_scene_file(const std::string& path, bool reload) {
  Scene s;
  try {
    s = load_scene(path);
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::Scene && e.kind() != ErrorKind::Io) throw;
    scene_error_ = e.what();  // the scene on screen stays
    return false;
  }
  scene_error_.clear();
  std::error_code ec;
  scene_mtime_ = fs::last_write_time(path, ec);
  // On a reload, the camera, method and beams per pixel follow the file only
  // where the file changed them: the user's view survives an edit of the formula.
  if (!reload || !same_camera(s.camera, file_scene_.camera)) camera_.reset(s.camera);
  if (!reload || s.render.method != file_scene_.render.method) method_ = s.render.method;
  if (!reload || s.image.beams_per_pixel != file_scene_.image.beams_per_pixel) bpp_ = s.image.beams_per_pixel;
  file_scene_ = s;
  scene_ = s;
  scene_path_ = path;
  formula_edit_ = s.formula;
  formula_pending_ = false;
  sliders_.clear();
  for (const auto& [name, v] : s.params) {
    float r = static_cast<float>(std::max(1.0, std::fabs(v)));
    sliders_[name] = {static_cast<float>(v), static_cast<float>(v) - r, static_cast<float>(v) + r};
  }
  presenter_->set_background(s.shading.background);
  glfwSetWindowTitle(window_->get(), ("beamcast-view: " + path).c_str());
  message_ = (reload ? "reloaded " : "loaded ") + path;
  if (reload) {
    std::printf("beamcast-view: %s\n", message_.c_str());
    std::fflush(stdout);
  }
  view_changed(false);
  return true;
}

void Viewer::apply_formula() {
  formula_pending_ = false;
  if (formula_edit_ == scene_.formula) return;
  scene_.formula = formula_edit_;
  view_changed(false);
}

// Called while a slider moves: the worker hands the new values to the
// current Renderer (SurfaceEditor::set_params, a write to its parameter
// buffer), so the next frame shows them with nothing compiled.
void Viewer::apply_params() {
  bool changed = false;
  for (const auto& [name, s] : sliders_) {
    double v = static_cast<double>(s.value);
    if (scene_.params[name] != v) {
      scene_.params[name] = v;
      changed = true;
    }
  }
  if (changed) view_changed(false);
}

void Viewer::cycle_method() {
  if (methods_.empty()) return;
  auto it = std::find(methods_.begin(), methods_.end(), method_);
  method_ = (it == methods_.end() || std::next(it) == methods_.end()) ? methods_.front() : *std::next(it);
  view_changed(false);
}

void Viewer::toggle_bpp() {
  bpp_ = bpp_ == 1 ? 4 : 1;
  view_changed(false);
}

// The heat map needs the work map, which only the beam caster records and
// which costs a store per beam and a read-back: jobs ask for it only while
// the heat map is on. Turning it off shows the shaded image of the same
// output at once; turning it on re-renders unless the output on screen
// already carries a heat image.
void Viewer::toggle_heat() {
  heat_ = !heat_;
  if (heat_ && method_ != Method::Beam)
    message_ = std::string("heat map: only the beam caster records per-pixel work (method ") + method_name(method_) +
               "; M switches method)";
  else
    message_ = heat_ ? "heat map on: interval evaluations per pixel, log scale" : "heat map off";
  if (heat_wanted() && !(last_ && last_->heat)) view_changed(false);
  show_output();
}

void Viewer::show_output() {
  if (!last_) return;
  if (heat_ && last_->heat) presenter_->set_image(last_->heat->rgba8, last_->frame.width, last_->frame.height);
  else presenter_->set_image(last_->rgba8, last_->frame.width, last_->frame.height);
  redraw_ = std::max(redraw_, 1);
}

bool Viewer::full_quality_shown() const {
  return shown_ && shown_->first == generation_ && shown_->second == Stage::Full;
}

void Viewer::save_screenshot(const std::string& base) {
  if (!last_) {
    message_ = "no image to save yet";
    return;
  }
  write_color_image(last_->frame, base + ".png");
  write_exr(last_->frame, base + ".exr");
  bool heat = heat_ && last_->heat;
  if (heat) {
    WindowCapture c;  // the heat image as RGB
    c.width = last_->frame.width;
    c.height = last_->frame.height;
    c.rgb.reserve(3 * last_->heat->rgba8.size() / 4);
    for (size_t i = 0; i < last_->heat->rgba8.size(); i += 4)
      c.rgb.insert(c.rgb.end(), last_->heat->rgba8.begin() + i, last_->heat->rgba8.begin() + i + 3);
    write_rgb_png(c, base + "-heat.png");
  }
  message_ = "saved " + base + ".png and .exr" + (heat ? " and -heat.png" : "") + " (" +
             std::to_string(last_->frame.width) + "x" + std::to_string(last_->frame.height) +
             (full_quality_shown() ? "" : ", a preview") + ")";
  std::printf("beamcast-view: %s\n", message_.c_str());
  std::fflush(stdout);
}

// --- the main loop -------------------------------------------------------------

void Viewer::wait_events() {
  int fw = 0, fh = 0;
  window_->framebuffer_size(fw, fh);
  if (fw == 0 || fh == 0) {  // minimised: nothing to draw until restored
    glfwWaitEventsTimeout(kIdleWaitS);
    return;
  }
  if (redraw_ > 0) {
    if (opts_.vsync)
      std::this_thread::sleep_until(last_present_ + std::chrono::duration_cast<Clock::duration>(
                                                        std::chrono::duration<double, std::milli>(kVsyncFrameMs)));
    glfwPollEvents();
    return;
  }
  // Nothing to draw: sleep until an event (input, or the worker's wake-up
  // when an image is ready), waking at the frame rate while something is
  // timed (the end of the camera's motion, the formula's debounce, the
  // benchmark, a pending screenshot).
  bool timed = orbiting_ || panning_ || formula_pending_ || bench_ || Clock::now() - last_motion_ < kSettle ||
               (opts_.screenshot_after > 0 && !shot_done_);
  glfwWaitEventsTimeout(timed ? kVsyncFrameMs / 1000.0 : kIdleWaitS);
}

void Viewer::poll_scene_file() {
  if (scene_path_.empty() || Clock::now() - last_poll_ < kPollInterval) return;
  last_poll_ = Clock::now();
  std::error_code ec;
  auto t = fs::last_write_time(scene_path_, ec);
  if (ec || t == scene_mtime_) return;
  scene_mtime_ = t;
  load_scene_file(scene_path_, true);
}

void Viewer::handle_input() {
  GLFWwindow* w = window_->get();
  ImGuiIO& io = ImGui::GetIO();
  double x, y;
  glfwGetCursorPos(w, &x, &y);
  double dx = x - cursor_x_, dy = y - cursor_y_;
  cursor_x_ = x;
  cursor_y_ = y;
  bool left = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
  bool pan_button = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS ||
                    glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
  // A drag belongs to the camera if it started outside the panel.
  if (!left) orbiting_ = false;
  else if (!orbiting_ && !io.WantCaptureMouse) orbiting_ = true;
  if (!pan_button) panning_ = false;
  else if (!panning_ && !io.WantCaptureMouse) panning_ = true;
  int fw = 0, fh = 0;
  window_->framebuffer_size(fw, fh);
  int ww = 0, wh = 0;
  glfwGetWindowSize(w, &ww, &wh);
  double px_scale = wh > 0 ? static_cast<double>(fh) / wh : 1.0;  // screen coordinates -> pixels
  if (orbiting_ && (dx != 0 || dy != 0)) {
    camera_.orbit(dx, dy);
    view_changed(true);
  } else if (panning_ && (dx != 0 || dy != 0)) {
    camera_.pan(dx * px_scale, dy * px_scale, fh);
    view_changed(true);
  }
  if (wheel_ != 0.0) {
    if (!io.WantCaptureMouse) {
      camera_.zoom(wheel_);
      view_changed(true);
    }
    wheel_ = 0.0;
  }
  while (!keys_.empty()) {
    int key = keys_.front();
    keys_.pop_front();
    if (io.WantCaptureKeyboard && key != GLFW_KEY_F1) continue;  // typing into the panel
    switch (key) {
      case GLFW_KEY_R:
        camera_.reset(file_scene_.camera);
        view_changed(false);
        break;
      case GLFW_KEY_M: cycle_method(); break;
      case GLFW_KEY_B: toggle_bpp(); break;
      case GLFW_KEY_P: save_screenshot("beamcast-view-" + std::to_string(++shot_counter_)); break;
      case GLFW_KEY_H: toggle_heat(); break;
      case GLFW_KEY_F1:
      case GLFW_KEY_TAB: show_panel_ = !show_panel_; break;
      case GLFW_KEY_ESCAPE:
      case GLFW_KEY_Q: glfwSetWindowShouldClose(w, GLFW_TRUE); break;
      default: break;
    }
  }
  if (formula_pending_ && Clock::now() - formula_edit_time_ > kFormulaDebounce) apply_formula();
  // A window resize is motion too: preview while the size changes.
  VkExtent2D e = presenter_->extent();
  if (fw > 0 && fh > 0 && (static_cast<uint32_t>(fw) != e.width || static_cast<uint32_t>(fh) != e.height)) {
    view_changed(true);
    redraw_ = std::max(redraw_, 1);  // the swapchain is rebuilt when a frame is drawn
  }
}

void Viewer::take_output() {
  std::optional<RenderOutput> out = worker_->take();
  if (!out) return;
  if (out->stage == Stage::Preview && !out->cpu_preview) {  // (a CPU preview's time says nothing of the device's)
    int fw = 0, fh = 0;
    window_->framebuffer_size(fw, fh);
    preview_.observe(out->stats.wall_ms, static_cast<double>(out->frame.width) * out->frame.height, fw, fh);
  }
  // A CPU preview is not the stage it stands in for: the worker renders
  // that itself once the surface is compiled.
  shown_ = std::make_pair(out->generation, out->cpu_preview ? Stage::Preview : out->stage);
  if (bench_ && !out->cpu_preview) bench_record(*out);  // the device's frames only
  last_ = std::move(out);
  show_output();
}

void Viewer::update_job() {
  int fw = 0, fh = 0;
  window_->framebuffer_size(fw, fh);
  if (fw <= 0 || fh <= 0) return;
  bool moving = orbiting_ || panning_ || Clock::now() - last_motion_ < kSettle;
  Stage want;
  if (moving) {
    want = Stage::Preview;
  } else if (full_quality_shown()) {
    return;
  } else if (bpp_ == 4 && !(shown_ && shown_->first == generation_ && shown_->second == Stage::Full1)) {
    want = Stage::Full1;  // a quick full-resolution image first, then the 4-beam one
  } else {
    want = Stage::Full;
  }
  if (posted_ && posted_->first == generation_ && posted_->second == want) return;
  RenderJob job;
  job.generation = generation_;
  job.stage = want;
  job.scene = scene_;
  job.scene.camera = camera_.camera();
  job.scene.render.method = method_;
  job.options = render_options(job.scene);
  job.options.method = method_;
  job.options.work_map = heat_wanted();
  job.scene.image.width = fw;
  job.scene.image.height = fh;
  job.scene.image.beams_per_pixel = want == Stage::Full ? bpp_ : 1;
  if (want == Stage::Preview) {
    job.scene.image.width = preview_.width(fw);
    job.scene.image.height = preview_.height(fh);
  }
  posted_ = std::make_pair(generation_, want);
  worker_->post(std::move(job));
}

void Viewer::maybe_screenshot(bool full_quality_frame) {
  if (opts_.screenshot_after <= 0 || shot_done_ || !full_quality_frame) return;
  if (++full_frames_ < opts_.screenshot_after) return;
  shot_done_ = true;
  save_screenshot(opts_.screenshot.empty() ? std::string("beamcast-view") : opts_.screenshot);
  if (opts_.quit_after_screenshot) glfwSetWindowShouldClose(window_->get(), GLFW_TRUE);
}

int Viewer::run() {
  GLFWwindow* w = window_->get();
  while (!glfwWindowShouldClose(w)) {
    wait_events();
    auto start = Clock::now();
    if (g_close_requested) glfwSetWindowShouldClose(w, GLFW_TRUE);
    if (g_shot_requested.exchange(false)) {
      // Another screenshot after the same number of full-quality frames.
      shot_done_ = false;
      full_frames_ = 0;
      opts_.screenshot_after = std::max(opts_.screenshot_after, 1);
    }
    worker_->rethrow();
    poll_scene_file();
    handle_input();
    take_output();
    if (bench_) bench_step();
    update_job();
    SurfaceStatus st = worker_->status();
    std::string status = std::to_string(st.building) + (st.error ? st.error->message : "") + std::to_string(st.version);
    if (status != last_status_) {
      last_status_ = status;
      redraw_ = std::max(redraw_, 1);
    }
    bool full = full_quality_shown();
    // Screenshots count frames drawn at full quality: keep drawing until taken.
    if (full && opts_.screenshot_after > 0 && !shot_done_) redraw_ = std::max(redraw_, 1);

    if (redraw_ > 0) {
      --redraw_;
      ImGui_ImplVulkan_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      if (show_panel_) draw_panel();
      ImGui::Render();
        bool capture = full && !opts_.window_shot.empty() && opts_.screenshot_after > 0 && !shot_done_ &&
                     full_frames_ + 1 >= opts_.screenshot_after;
      if (presenter_->begin_frame()) {
            WindowCapture cap;
        presenter_->end_frame(ImGui::GetDrawData(), capture ? &cap : nullptr);
            last_present_ = Clock::now();
        presents_.push_back(last_present_);
        if (presents_.size() > kFrameHistory) presents_.pop_front();
        if (bench_) ++bench_->presents;
        if (capture && cap.width > 0) {
          write_rgb_png(cap, opts_.window_shot);
          std::printf("beamcast-view: saved the window as %s\n", opts_.window_shot.c_str());
        }
        maybe_screenshot(full);
      } else {
        redraw_ = std::max(redraw_, 1);  // minimised or rebuilt: draw when possible
      }
    }
    ui_ctx_->check_validation();
    work_ms_.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    if (work_ms_.size() > kFrameHistory) work_ms_.pop_front();
    if (bench_) bench_->max_frame_ms = std::max(bench_->max_frame_ms, work_ms_.back());
  }
  worker_->rethrow();
  return 0;
}

}  // namespace beamcast::viewer
