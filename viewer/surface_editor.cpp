// SurfaceEditor: see surface_editor.h.
#include "viewer/surface_editor.h"

#include <cstdio>
#include <iterator>
#include <vector>

namespace beamcast::viewer {

SurfaceEditor::SurfaceEditor(const vk::Context& ctx)
    : factory_([&ctx](const Scene& s, const RenderOptions& o) { return std::make_unique<Renderer>(ctx, s, o); }) {}

SurfaceEditor::SurfaceEditor(Factory factory) : factory_(std::move(factory)) {}

SurfaceEditor::~SurfaceEditor() { wait_build(); }

namespace {
// %.17g round-trips a double: two keys are equal exactly when the values are.
void append_num(std::string& k, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "|%.17g", v);
  k += buf;
}


// The parameters an exponent reaches (Expr::param_structural), whose values
// choose the code; which they are depends on the formula and the names
// alone, so one parse per formula and set of names (the last one kept).
std::vector<char> structural(const Scene& s) {
  if (s.params.empty()) return {};  // nothing to tell apart: no parse (a large model's costs tens of ms)
  thread_local std::string last;
  thread_local std::vector<char> flags;
  std::string names = s.formula;
  for (const auto& [name, value] : s.params) names += "|" + name;
  if (names == last) return flags;
  try {
    flags = parse(s.formula, s.params).param_structural;
  } catch (const Error&) {
    flags.assign(s.params.size(), 1);  // (the build reports the error; every value in the key meanwhile)
  }
  last = names;
  return flags;
}
// What a parse depends on: the formula and every parameter's value.
std::string parsed_key(const Scene& s) {
  std::string k = s.formula + "|params";
  for (const auto& [name, value] : s.params) {
    k += "|" + name;
    append_num(k, value);
  }
  return k;
}
}  // namespace

// A parameter's value is not in the key, since the pipelines read it from
// the parameter buffer (Renderer::set_params), unless it is structural.
std::string SurfaceEditor::key(const Scene& s, const RenderOptions& o) {
  std::string k = s.formula;
  k += "|params";
  const std::vector<char> st = structural(s);
  size_t i = 0;
  for (const auto& [name, value] : s.params) {
    k += "|" + name;
    if (i < st.size() && st[i]) append_num(k, value);
    ++i;
  }
  k += "|bounds";
  for (double b : s.bounds) append_num(k, b);
  k += "|";
  k += method_name(o.method);
  append_num(k, o.widen_exact ? 1 : 0);
  append_num(k, o.affine ? 1 : 0);
  return k;
}

std::string SurfaceEditor::knobs_key(const RenderOptions& o) {
  std::string k;
  for (const KnobInfo& knob : kKnobs) append_num(k, knob_value(o, knob.knob));  // every row: none forgotten
  return k;
}

void SurfaceEditor::set_knobs(const RenderOptions& opts) {
  if (knobs_key(opts) == knobs_key(current_->options)) return;
  current_->renderer->set_options(opts);
  current_->options = opts;
  ++knob_changes_;
}

bool SurfaceEditor::make_current(std::list<Entry>::iterator it, const Scene& want, const RenderOptions& opts) {
  cache_.splice(cache_.begin(), cache_, it);
  const bool changed = current_ != &cache_.front();
  current_ = &cache_.front();
  if (changed) ++version_;
  if (!set_params(want)) return false;
  set_knobs(opts);
  error_.reset();
  failed_key_.clear();
  return true;
}

void SurfaceEditor::insert(Entry e) {
  cache_.push_front(std::move(e));
  // The oldest go, never the current one (a background build may finish
  // while an older surface is current).
  while (cache_.size() > kCacheSize) {
    auto last = std::prev(cache_.end());
    cache_.erase(&*last == current_ ? std::prev(last) : last);
  }
}

namespace {
// The error of the exception being handled, if it is the user's (a formula,
// scene or shader-compile error); rethrows any other.
SurfaceError user_error() {
  try {
    throw;
  } catch (const ParseError& e) {
    return SurfaceError{ErrorKind::Parse, e.column(), e.reason(), e.what()};
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::Compile && e.kind() != ErrorKind::Scene && e.kind() != ErrorKind::Usage) throw;
    return SurfaceError{e.kind(), 0, e.what(), e.what()};
  }
}
}  // namespace

void SurfaceEditor::record_failure(const std::string& k) {
  error_ = user_error();
  failed_key_ = k;
}

bool SurfaceEditor::apply(const Scene& want, const RenderOptions& opts) {
  std::string k = key(want, opts);
  latest_key_ = k;
  if (current_ && current_->key == k) {
    if (!set_params(want)) return false;
    set_knobs(opts);
    error_.reset();
    return true;
  }
  if (k == failed_key_) return false;  // unchanged since it failed: keep showing that error
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if (it->key == k) return make_current(it, want, opts);
  try {
    Entry e;
    e.key = k;
    e.surface.formula = want.formula;
    e.surface.params = want.params;
    e.surface.bounds = want.bounds;
    e.options = opts;
    e.renderer = factory_(want, opts);
    insert(std::move(e));
    current_ = &cache_.front();
    error_.reset();
    failed_key_.clear();
    ++version_;
    return true;
  } catch (...) {
    record_failure(k);
  }
  return false;
}

SurfaceEditor::Request SurfaceEditor::request(const Scene& want, const RenderOptions& opts) {
  const std::string k = key(want, opts);
  // A request that fails does not count as the newest: the build of the
  // last good one still becomes current when it lands, as apply would
  // have left it current.
  if (k == failed_key_) return Request::Failed;
  if (current_ && current_->key == k) {
    latest_key_ = k;
    waiting_.reset();  // superseded by a surface already there
    if (!set_params(want)) return Request::Failed;
    set_knobs(opts);
    error_.reset();
    return Request::Current;
  }
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if (it->key == k) {
      waiting_.reset();
      latest_key_ = k;
      return make_current(it, want, opts) ? Request::Current : Request::Failed;
    }
  // A formula error shows at once, not after a build has started.
  try {
    parsed_key_.clear();
    parsed_ = parse(want.formula, want.params);
    parsed_key_ = parsed_key(want);
  } catch (...) {
    record_failure(k);
    return Request::Failed;
  }
  latest_key_ = k;
  Build b{k, want, opts};
  if (in_flight_ && in_flight_->key == k) waiting_.reset();
  else if (in_flight_) waiting_ = std::move(b);
  else start(std::move(b));
  return Request::Building;
}

const Expr* SurfaceEditor::parsed(const Scene& s) const {
  return !parsed_key_.empty() && parsed_key_ == parsed_key(s) ? &parsed_ : nullptr;
}

void SurfaceEditor::start(Build b) {
  in_flight_ = std::move(b);
  built_ = false;
  result_.reset();
  build_error_ = nullptr;
  ++builds_started_;
  builder_ = std::thread([this, surface = in_flight_->surface, options = in_flight_->options] {
    try {
      result_ = factory_(surface, options);
    } catch (...) {
      build_error_ = std::current_exception();
    }
    built_ = true;
    if (on_built_) on_built_();
  });
}

bool SurfaceEditor::poll() {
  if (!in_flight_ || !built_) return false;
  wait_build();
  Build b = std::move(*in_flight_);
  in_flight_.reset();
  bool changed = false;
  if (build_error_) {
    std::exception_ptr err = build_error_;
    build_error_ = nullptr;
    try {
      std::rethrow_exception(err);
    } catch (...) {
      // A superseded build's error is no longer news; an engine error still is.
      if (b.key == latest_key_) record_failure(b.key);
      else user_error();
    }
  } else {
    Entry e;
    e.key = b.key;
    e.surface.formula = b.surface.formula;
    e.surface.params = b.surface.params;
    e.surface.bounds = b.surface.bounds;
    e.options = b.options;
    e.renderer = std::move(result_);
    insert(std::move(e));
    if (b.key == latest_key_) {
      current_ = &cache_.front();
      ++version_;
      error_.reset();
      failed_key_.clear();
      changed = true;
    }
  }
  if (waiting_) {
    Build next = std::move(*waiting_);
    waiting_.reset();
    start(std::move(next));
  }
  return changed;
}

bool SurfaceEditor::set_params(const Scene& want) {
  if (want.params == current_->surface.params) return true;
  try {
    current_->renderer->set_params(want.params);
  } catch (const ParseError& e) {  // a value outside an op's domain: the last good values stay
    error_ = SurfaceError{ErrorKind::Parse, e.column(), e.reason(), e.what()};
    return false;
  }
  current_->surface.params = want.params;
  ++param_changes_;
  return true;
}

RenderResult SurfaceEditor::render(Scene view) {
  if (!current_) throw Error(ErrorKind::Internal, "SurfaceEditor::render without a surface");
  view.formula = current_->surface.formula;
  view.params = current_->surface.params;
  view.bounds = current_->surface.bounds;
  return current_->renderer->render(view);
}

}  // namespace beamcast::viewer
