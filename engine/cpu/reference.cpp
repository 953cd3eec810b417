// CPU reference renderer (see reference.h).
//
// A ray's segment in the box is searched depth-first, nearer half first; a
// segment whose interval enclosure of F excludes 0 holds no root. A leaf
// (no longer than depth_tol * depth) that keeps 0 is a root where F changes
// sign across it (refined by bisection); one that keeps 0 without a sign
// change is a candidate, taken when no sign change follows within 64 leaves
// (a zero without a sign change, as for F = G^2).
//
// Frustum culling (ReferenceOptions::cull). The rays through an image
// rectangle (a tile of kTile x kTile pixels, then one pixel) form a Span: per
// axis, o in an interval and d in an interval, the hull of the four corner
// rays, widened for camera_ray's rounding. At view depth w >= 0 the span's
// points lie in [o.lo + w d.lo, o.hi + w d.hi] per axis, so the box of a depth
// piece [wa, wb] is the min/max over its 8 corner points (the AABB of a convex
// hull is its vertices' AABB; perspective and orthographic alike), computed
// by the same seg_coord as a ray's segment and clipped to the scene box. The
// span's depth range is clipped to the box by the same clip as a ray (an
// interval version: every ray's range lies inside the span's). The range is
// split depth-first; a piece whose enclosure excludes 0 holds no point of
// the surface, for any ray of the span. A piece no deeper than it is wide is
// "maybe": splitting it further along depth alone would not shrink its box.
// A tile with no maybe piece has A = 0 on every pixel; otherwise each pixel
// repeats the test on the tile's maybe pieces, and one with none skips its
// rays (A = 0, Z = +inf, N = 0). Those rays would have missed too: their
// whole segments lie in boxes where F excludes 0 (see reference.h for the
// one theoretical gap). Within a pixel the coverage rays form a quadtree of
// groups, each tested on its parent's maybe pieces: a group with none is all
// misses; one whose F is continuous and changes strict sign between two
// cross-sections inside the box is all hits (every_ray_hits: then each ray's
// own search must end in a hit, exactly); otherwise its quadrants are tried,
// down to single rays, which are cast. Threads take tiles, in rows.
//
// Where the time goes (counted evaluations): the unculled reference spends
// most of them on coverage rays and the rest on first-root searches (for
// the centre depth rays, and for the coverage rays of silhouette pixels
// whose centre ray misses). Culling cuts the coverage part, down to the
// tests themselves and the near misses within a pixel of the silhouette,
// which only their own search can decide, and the fallback casts only the
// rays known to hit. The first-root searches are left as they are:
// their result depends on every leaf of their tree, so any pruning or range
// change could move Z by an ulp.
#include "cpu/reference.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "cpu/evaluate.h"
#include "cpu/frustum.h"

namespace beamcast {

namespace {

// The coverage an exactly conservative method with 4 samples per pixel gets
// from these n x n rays (hit[b * n + a]): the fraction of the pixel's 2 x 2
// quarters that any of its rays hits. A ray on a quarter's edge (odd n)
// belongs to both quarters it touches.
float conservative_quarters(const std::vector<char>& hit, int n) {
  int quarters = 0;
  for (int qb = 0; qb < 2; ++qb)
    for (int qa = 0; qa < 2; ++qa) {
      bool any = false;
      // Ray a's centre (a + 0.5) / n is in quarter q's closed half [q/2, (q+1)/2].
      auto in = [n](int a, int q) { return q == 0 ? 2 * a + 1 <= n : 2 * a + 1 >= n; };
      for (int b = 0; b < n && !any; ++b)
        for (int a = 0; a < n && !any; ++a) any = in(a, qa) && in(b, qb) && hit[b * n + a];
      quarters += any;
    }
  return static_cast<float>(quarters) / 4.0f;
}

using namespace frustum;  // Span, Piece, seg_coord, clip, span_of (cpu/frustum.h)

Interval f_seg(const Expr& e, const Span& s, double ta, double tb) {
  return eval_interval(e, seg_coord(s, 0, ta, tb), seg_coord(s, 1, ta, tb), seg_coord(s, 2, ta, tb));
}

// A ray search's step after a piece kept 0: push its halves (nearer on top)
// unless it is a leaf, no longer than depth_tol of its depth; true if split.
bool split_unless_leaf(std::vector<Piece>& stack, const Piece& p, double depth_tol) {
  double w = p.b - p.a;
  if (!(w > depth_tol * std::fmax(p.a, 1e-300) && w > 1e-300)) return false;
  double m = 0.5 * (p.a + p.b);
  stack.push_back({m, p.b});
  stack.push_back({p.a, m});
  return true;
}

// The frustum test: whether the span's rays may meet the surface at depths
// in `in` (nearest first). Pieces are split depth-first, nearer half first;
// one whose box (clipped to the scene box) has an enclosure of F without 0
// is discarded, one no deeper than the span is wide at its far end is
// "maybe". Without `maybe` the test stops at the first maybe piece (put in
// `first`, if given); with it, it collects every maybe piece, nearest first.
// After `budget` pieces the rest count as maybe.
bool frustum_maybe(const Expr& e, const std::array<double, 6>& bounds, const Span& s, double near,
                   const std::vector<Piece>& in, long budget, std::vector<Piece>* maybe, Piece* first = nullptr) {
  double t0, t1, slack;
  if (!clip(bounds, s, near, kSpanClip, t0, t1, &slack)) return false;
  // The rays run up to their clip slack (below this span's) past the box:
  // clip piece boxes to the box widened that far along each axis.
  std::array<double, 6> box = bounds;
  for (int a = 0; a < 3; ++a) {
    const double m = slack * std::fmax(std::fabs(s.d[a].lo), std::fabs(s.d[a].hi)) + 1e-300;
    box[2 * a] -= m;
    box[2 * a + 1] += m;
  }
  std::vector<Piece> stack;
  for (auto it = in.rbegin(); it != in.rend(); ++it) {
    Piece p{std::fmax(it->a, t0), std::fmin(it->b, t1)};
    if (p.a <= p.b) stack.push_back(p);
  }
  bool any = false;
  for (long nodes = 0; !stack.empty();) {
    Piece p = stack.back();
    stack.pop_back();
    if (++nodes > budget) {
      if (first) *first = p;
      if (!maybe) return true;
      maybe->push_back(p);
      maybe->insert(maybe->end(), stack.rbegin(), stack.rend());
      return true;
    }
    Interval c[3];
    bool outside = false;
    double width = 0.0;  // the span's largest lateral extent at the far end
    for (int a = 0; a < 3; ++a) {
      c[a] = seg_coord(s, a, p.a, p.b);
      c[a] = {std::fmax(c[a].lo, box[2 * a]), std::fmin(c[a].hi, box[2 * a + 1])};
      outside |= !(c[a].lo <= c[a].hi);
      width = std::fmax(width, (s.o[a].hi - s.o[a].lo) + p.b * (s.d[a].hi - s.d[a].lo));
    }
    if (outside) continue;
    Interval f = eval_interval(e, c[0], c[1], c[2]);
    if (f.is_empty() || !f.contains(0.0)) continue;
    // Depth along f is world length (|d| >= 1 and d . f = 1, or d = f).
    if (p.b - p.a <= width) {
      if (first && !any) *first = p;
      if (!maybe) return true;
      maybe->push_back(p);
      any = true;
      continue;
    }
    double m = 0.5 * (p.a + p.b);
    stack.push_back({m, p.b});
    stack.push_back({p.a, m});
  }
  return any;
}

// Whether F is continuous and defined everywhere: no op with a pole, a
// domain edge or a jump (/, x^-n, x^y, sqrt, log, tan).
bool continuous_everywhere(const Expr& e) {
  const ParamSlots ps = param_slots(e);
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& nd = e.nodes[i];
    if (ps.inside[i] || ps.slot_of_node[i] >= 0) continue;  // one value over all space: (3*mu2 - 1)/(3 - mu2)
    switch (nd.op) {
      case Op::Div: case Op::Pow: case Op::Sqrt: case Op::Log: case Op::Tan: return false;
      case Op::PowI: if (nd.n < 0) return false; break;
      default: break;
    }
  }
  return true;
}

// Whether every ray of the span provably meets the surface, with F
// continuous everywhere: F's enclosure on the span's cross-section at depth
// wa has one strict sign and at some wb > wa the other, both cross-sections
// inside the box and wa >= near (so inside every ray's clipped segment). By
// continuity each ray then has a root in (wa, wb), so its search, whose
// enclosures contain that root's 0, ends in a hit. wa is the near end of the
// span's first maybe piece (in front of any surface); wb steps 1, 2, 4, ...
// piece depths beyond it: kProbes = 8 reaches 128 pieces (pixel widths),
// beyond any surface that covers the pixel, for 8 evaluations against the
// coverage rays' hundreds.
constexpr int kProbes = 8;
bool every_ray_hits(const Expr& e, const std::array<double, 6>& bounds, const Span& s, double near, Piece first) {
  auto section = [&](double w, Interval& f) {
    Interval c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = seg_coord(s, a, w, w);
      if (!(c[a].lo >= bounds[2 * a] && c[a].hi <= bounds[2 * a + 1])) return false;
    }
    f = eval_interval(e, c[0], c[1], c[2]);
    return !f.is_empty();
  };
  Interval fa, fb;
  if (first.a < near || !section(first.a, fa) || fa.contains(0.0)) return false;
  const double step = first.b - first.a;
  for (int k = 0; k < kProbes; ++k) {
    if (!section(first.a + std::ldexp(step, k), fb)) return false;
    if (fa.lo > 0.0 ? fb.hi < 0.0 : fb.lo > 0.0) return true;
  }
  return false;
}

}  // namespace

ReferenceHit reference_first_hit(const Expr& e, const std::array<double, 6>& bounds, const Ray& ray, double near,
                                 const ReferenceOptions& opts) {
  ReferenceHit out;
  const Span s = span_of(ray);
  double t0, t1;
  if (!clip(bounds, s, near, kRayClip, t0, t1)) return out;
  auto f_at = [&](double t) {
    glm::dvec3 p = ray.o + t * ray.d;
    return eval_point(e, p.x, p.y, p.z);
  };
  auto refine = [&](double ta, double tb, double fa) {
    for (int i = 0; i < 64 && tb - ta > 1e-15 * std::fabs(tb); ++i) {
      double tm = 0.5 * (ta + tb), fm = f_at(tm);
      if (fa * fm <= 0.0) tb = tm;
      else ta = tm, fa = fm;
    }
    return 0.5 * (ta + tb);
  };
  // Depth-first, nearer half first, with an explicit stack of segments.
  std::vector<Piece> stack{{t0, t1}};
  double candidate = -1.0, last_t = 0.0, last_f = 0.0, last_w = 0.0;
  long nodes = 0;
  while (!stack.empty()) {
    Piece p = stack.back();
    stack.pop_back();
    if (++nodes > opts.budget) {
      out.undecided = true;
      out.w = candidate >= 0.0 ? candidate : p.a;
      return out;
    }
    Interval f = f_seg(e, s, p.a, p.b);
    if (f.is_empty() || !f.contains(0.0)) continue;
    if (split_unless_leaf(stack, p, opts.depth_tol)) continue;
    const double w = p.b - p.a;
    if (candidate >= 0.0 && p.a > last_t + 64.0 * last_w) break;
    double fa = f_at(p.a), fb = f_at(p.b);
    if (candidate >= 0.0 && last_f * fa <= 0.0) {
      out.w = refine(last_t, p.a, last_f);
      return out;
    }
    if (fa * fb <= 0.0) {
      out.w = refine(p.a, p.b, fa);
      return out;
    }
    if (candidate < 0.0) candidate = 0.5 * (p.a + p.b);
    last_t = p.b;
    last_f = fb;
    last_w = w;
  }
  out.w = candidate;
  return out;
}

bool reference_any_hit(const Expr& e, const std::array<double, 6>& bounds, const Ray& ray, double near,
                       const ReferenceOptions& opts) {
  const Span s = span_of(ray);
  double t0, t1;
  if (!clip(bounds, s, near, kRayClip, t0, t1)) return false;
  // The same tree, order and leaves as reference_first_hit, so the same
  // rays hit: a leaf that keeps 0 is a hit there too (a root, or a zero
  // without a sign change). Stop early where F changes sign across a segment
  // whose enclosure is finite (so F has no pole there): by continuity a root
  // is inside, and no leaf below it needs visiting.
  std::vector<Piece> stack{{t0, t1}};
  long nodes = 0;
  while (!stack.empty()) {
    Piece p = stack.back();
    stack.pop_back();
    if (++nodes > opts.budget) return true;  // undecided: taken as a hit, as there
    Interval f = f_seg(e, s, p.a, p.b);
    if (f.is_empty() || !f.contains(0.0)) continue;
    if (std::isfinite(f.lo) && std::isfinite(f.hi)) {
      glm::dvec3 pa = ray.o + p.a * ray.d, pb = ray.o + p.b * ray.d;
      double fa = eval_point(e, pa.x, pa.y, pa.z), fb = eval_point(e, pb.x, pb.y, pb.z);
      if ((fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0)) return true;
    }
    if (split_unless_leaf(stack, p, opts.depth_tol)) continue;
    return true;  // a leaf that keeps 0
  }
  return false;
}

ReferenceOptions reference_options_for(const Scene& scene) {
  ReferenceOptions o;
  o.depth_rays_per_side = scene.image.beams_per_pixel == 4 ? 2 : 1;  // 2x2 sub-pixel beams, or the centre
  return o;
}

// Threads take tiles of kTile x kTile pixels in rows: at 128² that is 256
// work items (good balance for a few cores), and an empty 8 x 8 region costs
// one frustum test instead of 64 pixel tests.
constexpr int kTile = 8;
// A frustum test may take kTestPerRay evaluations per ray it can save: a
// ray that reaches a test costs far more (a hit's search, more so a near
// miss's), and a smaller budget stops the tests of small ray groups before
// they can cull.
constexpr long kTestPerRay = 16;

Frame render_reference(const Scene& scene, const ReferenceOptions& opts,
                       const std::function<bool(int, int)>& pixel_filter,
                       const std::function<void(double)>& progress) {
  Expr e = parse(scene.formula, scene.params);
  CameraFrame cam = make_camera(scene);
  const int W = scene.image.width, H = scene.image.height, n = opts.rays_per_side;
  Frame f;
  f.width = W;
  f.height = H;
  f.rgba.assign(4 * static_cast<size_t>(W) * H, 0.0f);
  f.depth.assign(static_cast<size_t>(W) * H, INFINITY);
  f.normal.assign(3 * static_cast<size_t>(W) * H, 0.0f);
  const int tiles_x = (W + kTile - 1) / kTile, tiles_y = (H + kTile - 1) / kTile, tiles = tiles_x * tiles_y;
  const long rays = static_cast<long>(n) * n + static_cast<long>(opts.depth_rays_per_side) * opts.depth_rays_per_side;
  // Coverage rays only need hit or miss with depth rays of their own, and
  // then a proof that all of them hit replaces them.
  const bool depth_rays = opts.depth_rays_per_side > 0, prove_hits = opts.cull && depth_rays && continuous_everywhere(e);
  // Whether each coverage ray a in [a0, a1), b in [b0, b1) of pixel (i, j)
  // hits, into hit[b * n + a]; depth pieces `in` (the pixel's maybe pieces)
  // are the only ones that may hold surface. Each group is tested as a span
  // over its rays' hull: none can hit, or (prove_hits) all do; otherwise its
  // quadrants are, down to single rays, which are cast. Smaller groups have
  // smaller boxes, so tighter enclosures: rays off a grazed pixel's surface
  // mostly go here. Returns the number of hits.
  auto cover = [&](auto& self, int i, int j, int a0, int a1, int b0, int b1, const std::vector<Piece>& in,
                   std::vector<char>& hit) -> int {
    const int count = (a1 - a0) * (b1 - b0);
    if (count == 1)
      return hit[b0 * n + a0] = reference_any_hit(
                 e, scene.bounds, camera_ray(cam, i + (a0 + 0.5) / n, j + (b0 + 0.5) / n), cam.near, opts);
    const Span s = span_of(cam, i + (a0 + 0.5) / n, j + (b0 + 0.5) / n, i + (a1 - 0.5) / n, j + (b1 - 0.5) / n);
    std::vector<Piece> maybe;
    if (!frustum_maybe(e, scene.bounds, s, cam.near, in, kTestPerRay * count, &maybe)) return 0;
    if (prove_hits && every_ray_hits(e, scene.bounds, s, cam.near, maybe.front())) {
      for (int b = b0; b < b1; ++b)
        for (int a = a0; a < a1; ++a) hit[b * n + a] = 1;
      return count;
    }
    const int am = (a0 + a1 + 1) / 2, bm = (b0 + b1 + 1) / 2;
    int hits = self(self, i, j, a0, am, b0, bm, maybe, hit);
    if (am < a1) hits += self(self, i, j, am, a1, b0, bm, maybe, hit);
    if (bm < b1) hits += self(self, i, j, a0, am, bm, b1, maybe, hit);
    if (am < a1 && bm < b1) hits += self(self, i, j, am, a1, bm, b1, maybe, hit);
    return hits;
  };
  std::atomic<int> next_tile{0}, tiles_done{0};
  std::atomic<bool> out_of_time{false};
  const auto start = std::chrono::steady_clock::now();
  std::atomic<bool> stopped{false};  // a worker thread failed to start
  auto over_time = [&] {
    if (stopped) return true;
    if (opts.time_limit_s <= 0.0) return false;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > opts.time_limit_s)
      out_of_time = true;
    return out_of_time.load();
  };
  std::mutex progress_mu;
  auto work = [&] {
    std::vector<Piece> tile_maybe;
    for (int t; !over_time() && (t = next_tile++) < tiles;) {
      const int i0 = (t % tiles_x) * kTile, j0 = (t / tiles_x) * kTile;
      const int i1 = std::min(W, i0 + kTile), j1 = std::min(H, j0 + kTile);
      bool live = true;
      if (opts.cull) {
        tile_maybe.clear();
        live = frustum_maybe(e, scene.bounds, span_of(cam, i0, j0, i1, j1), cam.near, {{cam.near, INFINITY}},
                             kTestPerRay * rays * (i1 - i0) * (j1 - j0), &tile_maybe);
      }
      for (int j = j0; j < j1 && live && !over_time(); ++j)
        for (int i = i0; i < i1 && !over_time(); ++i) {
          if (pixel_filter && !pixel_filter(i, j)) continue;
          std::vector<Piece> maybe;
          if (opts.cull && !frustum_maybe(e, scene.bounds, span_of(cam, i, j, i + 1, j + 1), cam.near, tile_maybe,
                                          kTestPerRay * rays, &maybe))
            continue;
          size_t k = static_cast<size_t>(j) * W + i;
          // Keep the nearest hit of the rays through (i + x, j + y), x and y
          // at the centres of an m x m grid; returns the number of hits.
          // With coverage_only, only whether each ray hits (reference_any_hit).
          // With `only`, skip the rays it marks as misses; with `record`,
          // mark the rays that hit in it.
          auto cast = [&](int m, bool coverage_only = false, const std::vector<char>* only = nullptr,
                          std::vector<char>* record = nullptr) {
            int hits = 0;
            for (int b = 0; b < m; ++b)
              for (int a = 0; a < m; ++a) {
                if (only && !(*only)[b * m + a]) continue;
                Ray r = camera_ray(cam, i + (a + 0.5) / m, j + (b + 0.5) / m);
                if (coverage_only) {
                  const bool any = reference_any_hit(e, scene.bounds, r, cam.near, opts);
                  hits += any;
                  if (record) (*record)[b * m + a] = any;
                  continue;
                }
                ReferenceHit h = reference_first_hit(e, scene.bounds, r, cam.near, opts);
                if (h.w < 0.0) continue;
                ++hits;
                if (record) (*record)[b * m + a] = 1;
                glm::dvec3 p = r.o + h.w * r.d;
                double z = glm::length(p - cam.eye);
                if (z < f.depth[k]) {
                  f.depth[k] = static_cast<float>(z);
                  Gradient g = eval_gradient(e, p.x, p.y, p.z);
                  glm::dvec3 nv(g.dx, g.dy, g.dz);
                  double len = glm::length(nv);
                  if (len > 0.0 && std::isfinite(len)) nv /= len;
                  else nv = -glm::normalize(r.d);
                  for (int c = 0; c < 3; ++c) f.normal[3 * k + c] = static_cast<float>(nv[c]);
                }
              }
            return hits;
          };
          // With depth rays, the coverage rays only need hit or miss (most of
          // a first-root search is the descent to the root); depth and normal
          // come from the method's own rays, or from the coverage rays' nearest
          // hit where none of those hits.
          // Culled, the coverage rays that hit are known (a ray whose
          // any-hit search misses has no first root either: the same tree),
          // so the fallback to their nearest hit casts only those, in order.
          std::vector<char> hit(static_cast<size_t>(n) * n, 0);
          const bool culled = opts.cull && depth_rays;
          const int hits = culled ? cover(cover, i, j, 0, n, 0, n, maybe, hit) : cast(n, depth_rays, nullptr, &hit);
          if (hits > 0 && depth_rays && cast(opts.depth_rays_per_side) == 0) cast(n, false, culled ? &hit : nullptr);
          f.rgba[4 * k + 3] = static_cast<float>(hits) / (n * n);
          f.rgba[4 * k] = conservative_quarters(hit, n);
        }
      int done = ++tiles_done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mu);
        progress(static_cast<double>(done) / tiles);
      }
    }
  };
  // Past 256 a thread adds a stack and no core (app/args.h refuses more).
  constexpr int kMaxReferenceThreads = 256;
  const int asked = opts.threads > 0 ? opts.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int threads = std::min(asked, kMaxReferenceThreads);
  std::vector<std::thread> pool;
  std::string no_thread;
  for (int t = 1; t < threads && no_thread.empty(); ++t) {
    try {
      pool.emplace_back(work);
    } catch (const std::system_error& err) {
      // Stop the threads already started (a joinable std::thread left
      // behind would terminate the program), then say why.
      no_thread = "the CPU reference could not start thread " + std::to_string(t + 1) + " of " +
                  std::to_string(threads) + " (" + err.what() + "); ask for fewer threads";
      stopped = true;
    }
  }
  if (no_thread.empty()) work();
  for (auto& t : pool) t.join();
  if (!no_thread.empty()) throw Error(ErrorKind::Internal, no_thread);
  if (out_of_time)
    throw TimeLimitExceeded(ErrorKind::Internal, "the CPU reference of " + scene.source + " ran past its limit of " +
                                                     std::to_string(opts.time_limit_s) + " s");
  return f;
}

}  // namespace beamcast
