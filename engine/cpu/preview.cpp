// The CPU preview: see preview.h.
//
// A region's test is the reference's frustum test (cpu/reference.cpp
// frustum_maybe) on the region's tape: its depth range is split depth-first,
// nearer half first; a piece whose box's enclosure excludes 0 (or is empty:
// F undefined there) is dropped, one no deeper than the region is wide is
// kept for the quadrants. Past the budget the rest are kept untested. The
// quadrants test only the kept pieces, so a region's work is spent where its
// parent could not decide. The hull of the kept pieces' boxes holds every
// point of every ray of the region that may meet the surface, so the tape
// pruned on it is sound for the quadrants' tests (preview_tape.h).
#include "cpu/preview.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "cpu/evaluate.h"
#include "cpu/frustum.h"

namespace beamcast {

namespace {

using frustum::Piece;
using frustum::Span;

// Pruning pays for its own pass over the tape only on tapes with a few
// min/max to decide; below this length the region keeps its parent's tape.
constexpr size_t kPruneMinOps = 12;
// The centre ray's depth search: a kept piece split down to 1/kDepthSplit
// of its depth, at most kDepthEvals enclosures a pixel.
constexpr double kDepthSplit = 8.0;
constexpr int kDepthEvals = 32;

struct Ctx {
  const Expr& e;
  const Scene& scene;
  CameraFrame cam;
  const PreviewOptions& opts;
  Frame& f;
  PreviewStats st;
  std::vector<Interval> scratch;
  std::vector<Choice> choices;
  std::vector<Piece> ray_stack;

  Interval eval(const PreviewTape& t, const Interval c[3], std::vector<Choice>* ch = nullptr) {
    ++st.interval_evals;
    st.ops += static_cast<long>(t.size());
    return eval_tape(t, c[0], c[1], c[2], scratch, ch);
  }

  // The span's pieces of `in` that may hold surface, into `out` (nearest
  // first), and the hull of their boxes; false if none.
  bool test(const PreviewTape& t, const Span& s, const std::vector<Piece>& in, std::vector<Piece>& out,
            Interval hull[3]) {
    out.clear();
    double t0, t1, slack;
    if (!frustum::clip(scene.bounds, s, cam.near, frustum::kSpanClip, t0, t1, &slack)) return false;
    std::array<double, 6> box = scene.bounds;
    for (int a = 0; a < 3; ++a) {
      const double m = slack * std::fmax(std::fabs(s.d[a].lo), std::fabs(s.d[a].hi)) + 1e-300;
      box[2 * a] -= m;
      box[2 * a + 1] += m;
    }
    for (int a = 0; a < 3; ++a) hull[a] = Interval::empty();
    auto piece_box = [&](const Piece& p, Interval c[3]) {
      for (int a = 0; a < 3; ++a) {
        c[a] = frustum::seg_coord(s, a, p.a, p.b);
        c[a] = {std::fmax(c[a].lo, box[2 * a]), std::fmin(c[a].hi, box[2 * a + 1])};
        if (!(c[a].lo <= c[a].hi)) return false;
      }
      return true;
    };
    auto keep = [&](const Piece& p, const Interval c[3]) {
      out.push_back(p);
      for (int a = 0; a < 3; ++a) hull[a] = {std::fmin(hull[a].lo, c[a].lo), std::fmax(hull[a].hi, c[a].hi)};
    };
    std::vector<Piece> stack;
    for (auto it = in.rbegin(); it != in.rend(); ++it) {
      Piece p{std::fmax(it->a, t0), std::fmin(it->b, t1)};
      if (p.a <= p.b) stack.push_back(p);
    }
    for (long nodes = 0; !stack.empty();) {
      Piece p = stack.back();
      stack.pop_back();
      Interval c[3];
      if (!piece_box(p, c)) continue;
      if (++nodes > opts.piece_budget) {  // out of budget: keep it untested
        keep(p, c);
        continue;
      }
      double width = 0.0;  // the span's largest lateral extent at the far end
      for (int a = 0; a < 3; ++a) width = std::fmax(width, (s.o[a].hi - s.o[a].lo) + p.b * (s.d[a].hi - s.d[a].lo));
      const Interval v = eval(t, c);
      if (v.is_empty() || !v.contains(0.0)) continue;
      if (p.b - p.a <= width) {
        keep(p, c);
        continue;
      }
      const double m = 0.5 * (p.a + p.b);
      stack.push_back({m, p.b});
      stack.push_back({p.a, m});
    }
    return !out.empty();
  }

  // A covered pixel. Depth: on the centre ray, the first leaf of the kept
  // pieces (split to 1/kDepthSplit of a piece) whose enclosure keeps 0; the
  // frustum's boxes are a pixel wide, the ray's are not, so this drops what
  // the pixel's neighbours put in front of it. Where the ray finds none
  // (a silhouette pixel, or a piece kept only by overestimation) the pixel
  // is shown half covered at its first piece: still covered, since another
  // of its rays may hit.
  void pixel(int i, int j, const PreviewTape& t, const std::vector<Piece>& pieces) {
    const Ray r = camera_ray(cam, i + 0.5, j + 0.5);
    const Span s = frustum::span_of(r);
    double w = 0.5 * (pieces.front().a + pieces.front().b);
    int evals = 0;
    bool found = false;
    std::vector<Piece>& stack = ray_stack;
    for (const Piece& q : pieces) {
      if (found || evals >= kDepthEvals) break;
      const double tol = (q.b - q.a) / kDepthSplit;
      stack.assign(1, q);
      while (!stack.empty() && evals < kDepthEvals && !found) {
        const Piece p = stack.back();
        stack.pop_back();
        // Clipped to the scene box, as the pieces were: the tape was pruned
        // on their hull, and the surface ends at the box.
        Interval c[3];
        bool outside = false;
        for (int a = 0; a < 3; ++a) {
          c[a] = frustum::seg_coord(s, a, p.a, p.b);
          c[a] = {std::fmax(c[a].lo, scene.bounds[2 * a]), std::fmin(c[a].hi, scene.bounds[2 * a + 1])};
          outside |= !(c[a].lo <= c[a].hi);
        }
        if (outside) continue;
        ++evals;
        const Interval v = eval(t, c);
        if (v.is_empty() || !v.contains(0.0)) continue;
        const double m = 0.5 * (p.a + p.b);
        if (p.b - p.a <= tol) {
          w = m;
          found = true;
        } else {
          stack.push_back({m, p.b});
          stack.push_back({p.a, m});
        }
      }
    }
    const glm::dvec3 pt = r.o + w * r.d;
    const size_t k = static_cast<size_t>(j) * f.width + i;
    f.depth[k] = static_cast<float>(glm::length(pt - cam.eye));
    const Gradient g = eval_gradient(e, pt.x, pt.y, pt.z);
    glm::dvec3 n(g.dx, g.dy, g.dz);
    const double len = glm::length(n);
    const glm::dvec3 view = -glm::normalize(r.d);
    n = len > 0.0 && std::isfinite(len) ? n / len : view;
    for (int c = 0; c < 3; ++c) f.normal[3 * k + c] = static_cast<float>(n[c]);
    // shaders/common/ray_common.glsl shade(): the side the eye sees, diffuse
    // plus a Blinn-Phong highlight.
    const glm::dvec3 ns = glm::dot(n, view) < 0.0 ? -n : n;
    const glm::dvec3 l = glm::normalize(glm::dvec3(scene.shading.light[0], scene.shading.light[1], scene.shading.light[2]));
    const double diffuse = std::fmax(glm::dot(ns, l), 0.0);
    const double spec = 0.35 * std::pow(std::fmax(glm::dot(ns, glm::normalize(l + view)), 0.0), 48.0);
    for (int c = 0; c < 3; ++c) f.rgba[4 * k + c] = static_cast<float>(scene.shading.color[c] * (0.15 + 0.85 * diffuse) + spec);
    const float cover = found ? 1.0f : 0.5f;
    for (int c = 0; c < 3; ++c)
      f.rgba[4 * k + c] = cover * f.rgba[4 * k + c] + (1.0f - cover) * static_cast<float>(scene.shading.background[c]);
    f.rgba[4 * k + 3] = cover;
    ++st.covered;
  }

  bool cancelled() const { return opts.cancel && opts.cancel->load(std::memory_order_relaxed); }

  void region(int x0, int y0, int x1, int y1, const PreviewTape& t, const std::vector<Piece>& in) {
    // Checked in every region: a tile of a large model takes a good part of a
    // second, too long for a stale preview to hold up the next.
    if (cancelled()) return;
    std::vector<Piece> kept;
    Interval hull[3];
    if (!test(t, frustum::span_of(cam, x0, y0, x1, y1), in, kept, hull)) return;
    if (x1 - x0 == 1 && y1 - y0 == 1) return pixel(x0, y0, t, kept);
    const PreviewTape* next = &t;
    PreviewTape pruned;
    if (opts.prune && t.size() >= kPruneMinOps) {
      const Interval v = eval(t, hull, &choices);
      if (!v.is_empty()) {
        pruned = prune_tape(t, choices);
        if (pruned.size() < t.size()) next = &pruned;
      }
    }
    const int xm = x1 - x0 > 1 ? (x0 + x1) / 2 : x1, ym = y1 - y0 > 1 ? (y0 + y1) / 2 : y1;
    region(x0, y0, xm, ym, *next, kept);
    if (xm < x1) region(xm, y0, x1, ym, *next, kept);
    if (ym < y1) region(x0, ym, xm, y1, *next, kept);
    if (xm < x1 && ym < y1) region(xm, ym, x1, y1, *next, kept);
  }
};

}  // namespace

double preview_ms_per_pixel(const PreviewTape& tape) {
  // Fitted to `beamcast bench --suite edit` (docs/architecture.md, "The viewer").
  constexpr double kMsPerPixelOp = 1e-3;
  double ops = 0.0;
  for (const PreviewTape::Ins& in : tape.ins) {
    switch (in.op) {
      case Op::Sin: case Op::Cos: case Op::Tan: case Op::Atan: case Op::Pow: ops += 16.0; break;
      case Op::Exp: case Op::Log: case Op::Div: ops += 3.0; break;
      default: ops += 1.0; break;
    }
  }
  return kMsPerPixelOp * std::max(ops, 1.0);
}

void preview_size(double ms_per_pixel, double budget_ms, int w, int h, int level, int& pw, int& ph) {
  const double pixels = budget_ms / std::max(ms_per_pixel, 1e-9), full = static_cast<double>(w) * h;
  const double scale = std::min(1.0, std::sqrt(std::min(1.0, std::max(pixels, 64.0) / full)) * std::ldexp(1.0, level));
  pw = std::clamp(static_cast<int>(std::lround(w * scale)), 1, w);
  ph = std::clamp(static_cast<int>(std::lround(h * scale)), 1, h);
}

bool render_preview(const Expr& e, const PreviewTape& tape, const Scene& scene, Frame& f, const PreviewOptions& opts,
                    PreviewStats* stats) {
  const int W = scene.image.width, H = scene.image.height;
  const size_t n = static_cast<size_t>(W) * H;
  f.width = W;
  f.height = H;
  f.rgba.assign(4 * n, 0.0f);
  for (size_t k = 0; k < n; ++k)
    for (int c = 0; c < 3; ++c) f.rgba[4 * k + c] = static_cast<float>(scene.shading.background[c]);
  f.depth.assign(n, INFINITY);
  f.normal.assign(3 * n, 0.0f);
  Ctx ctx{e, scene, make_camera(scene), opts, f, {}, {}, {}, {}};
  const std::vector<Piece> all{{ctx.cam.near, INFINITY}};
  bool done = true;
  for (int y = 0; y < H && done; y += kPreviewTile)
    for (int x = 0; x < W; x += kPreviewTile) {
      if (ctx.cancelled()) {
        done = false;
        break;
      }
      if (!tape.empty()) ctx.region(x, y, std::min(W, x + kPreviewTile), std::min(H, y + kPreviewTile), tape, all);
    }
  if (ctx.cancelled()) done = false;  // (a region may have stopped part-way)
  if (stats) *stats = ctx.st;
  return done;
}

}  // namespace beamcast
