// The viewer's "try to compile, keep the last good surface" logic, without a
// window: the panel's formula box, its parameter sliders, a hot-reloaded
// scene file and the method keys all go through apply(). A request whose
// formula does not parse (or whose shader does not build) leaves the current
// Renderer in place and records the error, with its column for a formula
// error, for the panel to show under the text box.
//
// Built renderers are kept in a small cache keyed by what a Renderer's
// pipelines are built from (formula, the names of the params, bounds,
// method, widening; a parameter's value only where an exponent reaches it),
// so
// switching method or undoing an edit is instant instead of a new compile of
// the pipelines. The quality knobs (every row of scene/knobs.def, the work
// map included) are not part of the key: a request that changes only those
// reaches the current renderer through Renderer::set_options, with no
// rebuild, and a request that changes only parameter values reaches it
// through Renderer::set_params: the next frame shows them, nothing is built.
//
// Background builds (request/poll, the render worker's path): a new surface's
// Renderer is built on a thread of its own, so the worker can show a CPU
// preview of it meanwhile (cpu/preview.h). A build cannot be stopped midway,
// so at most one runs and one waits (the newest request: a newer one
// replaces it); a finished build goes into the cache, and becomes current if
// it is still the newest request. While one runs, the builder uses the
// Vulkan context's queue (a Renderer renders a warm-up frame when built), so
// the caller must not render with the context until building() is false.
#pragma once
#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <list>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "render/renderer.h"
#include "util/error.h"

namespace beamcast::viewer {

// Why the last request was refused.
struct SurfaceError {
  ErrorKind kind = ErrorKind::Internal;
  int column = 0;       // 1-based column in the formula for a formula error; 0 otherwise
  std::string reason;   // one line: what was expected (formula error) or what went wrong
  std::string message;  // the full message (a formula error: the formula with a caret under the column)
};

class SurfaceEditor {
 public:
  // Builds a Renderer for a scene's surface; the default builds a real one
  // on `ctx`. Tests may pass their own.
  using Factory = std::function<std::unique_ptr<Renderer>(const Scene& surface, const RenderOptions&)>;
  explicit SurfaceEditor(const vk::Context& ctx);
  explicit SurfaceEditor(Factory factory);
  ~SurfaceEditor();  // waits for a build in progress
  SurfaceEditor(const SurfaceEditor&) = delete;
  SurfaceEditor& operator=(const SurfaceEditor&) = delete;

  // Makes `want`'s surface (formula, params, bounds) with `opts` current.
  // Returns true when it is current afterwards (already, or newly built).
  // On a formula, scene or shader-compile error the previous surface stays
  // current and error() says why; the same failing request is not retried
  // until something in it changes. Vulkan and internal errors propagate:
  // they are not the user's formula's fault.
  bool apply(const Scene& want, const RenderOptions& opts);

  // The same without waiting for a compile (a failed request leaves the
  // newest good one to become current when built): Current when `want` is current
  // now (as apply would make it: cached, or only params or knobs changed),
  // Failed on a formula error (error() says why; parsed here, at once) or an
  // unchanged request that failed, else Building: its build runs or waits
  // (see the top of this file). Errors of the build itself show in poll().
  enum class Request { Current, Building, Failed };
  Request request(const Scene& want, const RenderOptions& opts);
  // The DAG request() parsed `s`'s formula and params into, if it was the
  // latest it parsed (the worker's preview reuses it: a large model's parse
  // is tens of milliseconds); null otherwise.
  const Expr* parsed(const Scene& s) const;
  // Takes a finished build into the cache (current if it is the newest
  // request; its error in error() if it failed) and starts the waiting one.
  // Returns true if the current surface changed. Vulkan and internal errors
  // of the build propagate, as from apply.
  bool poll();
  // A build runs or waits: do not render (see the top of this file).
  bool building() const { return in_flight_.has_value(); }
  // Called on the builder thread when a build ends (the worker wakes to poll).
  void set_on_built(std::function<void()> f) { on_built_ = std::move(f); }
  // Waits for the running build to end (not taken in: poll does that).
  void wait_build() {
    if (builder_.joinable()) builder_.join();
  }
  // How many builds have started (tests: a superseded request never does).
  uint64_t builds_started() const { return builds_started_; }

  bool has_surface() const { return current_ != nullptr; }
  // The current renderer (has_surface() must be true).
  Renderer& renderer() const { return *current_->renderer; }
  // The scene the current renderer was built from (its formula, params and bounds).
  const Scene& surface() const { return current_->surface; }
  const RenderOptions& options() const { return current_->options; }
  // Set while the latest request failed; cleared by a request that succeeds.
  const std::optional<SurfaceError>& error() const { return error_; }
  // Counts successful changes of the current surface (0: none yet).
  uint64_t version() const { return version_; }

  // Renders `view` (camera, image, shading) with the current surface: the
  // formula, params and bounds of `view` are replaced by the current ones.
  RenderResult render(Scene view);

  // A key naming everything a Renderer's pipelines depend on (exposed for tests).
  static std::string key(const Scene& surface, const RenderOptions& opts);
  // The knobs Renderer::set_options changes: every row of scene/knobs.def.
  static std::string knobs_key(const RenderOptions& opts);
  // How many requests changed only the knobs (applied by set_options).
  uint64_t knob_changes() const { return knob_changes_; }
  // How many requests gave the current renderer new parameter values.
  uint64_t param_changes() const { return param_changes_; }

 private:
  struct Entry {
    std::string key;
    Scene surface;
    RenderOptions options;
    std::unique_ptr<Renderer> renderer;
  };
  // Renderers kept: the current one plus a few previous ones (each holds a
  // few MiB of buffers at the default window size), enough to flip between
  // the three methods and back.
  static constexpr size_t kCacheSize = 4;

  Factory factory_;
  std::list<Entry> cache_;     // most recently used first
  Entry* current_ = nullptr;   // points into cache_
  std::string failed_key_;     // the last request that failed
  std::optional<SurfaceError> error_;
  uint64_t version_ = 0, knob_changes_ = 0, param_changes_ = 0;
  struct Build {
    std::string key;
    Scene surface;
    RenderOptions options;
  };
  std::optional<Build> in_flight_, waiting_;
  std::string latest_key_;  // the newest request's key
  std::thread builder_;
  std::atomic<bool> built_{false};
  std::unique_ptr<Renderer> result_;  // written by the builder, read after its join
  std::exception_ptr build_error_;
  std::function<void()> on_built_;
  uint64_t builds_started_ = 0;
  std::string parsed_key_;  // formula and params of parsed_
  Expr parsed_;
  void start(Build b);
  // Makes a cached key current (params and knobs from the request); false
  // (error() says why) if a parameter value is refused.
  bool make_current(std::list<Entry>::iterator it, const Scene& want, const RenderOptions& opts);
  void insert(Entry e);  // at the front of the cache, evicting the oldest but the current
  void record_failure(const std::string& key);  // the current exception, if it is the user's
  void set_knobs(const RenderOptions& opts);  // on the current renderer
  // want's parameter values on the current renderer; false (error() says
  // why) where a value takes an op outside its domain.
  bool set_params(const Scene& want);
};

}  // namespace beamcast::viewer
