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
#pragma once
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <optional>
#include <string>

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

  // Makes `want`'s surface (formula, params, bounds) with `opts` current.
  // Returns true when it is current afterwards (already, or newly built).
  // On a formula, scene or shader-compile error the previous surface stays
  // current and error() says why; the same failing request is not retried
  // until something in it changes. Vulkan and internal errors propagate:
  // they are not the user's formula's fault.
  bool apply(const Scene& want, const RenderOptions& opts);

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
  void set_knobs(const RenderOptions& opts);  // on the current renderer
  // want's parameter values on the current renderer; false (error() says
  // why) where a value takes an op outside its domain.
  bool set_params(const Scene& want);
};

}  // namespace beamcast::viewer
