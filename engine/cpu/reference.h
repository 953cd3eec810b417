// The CPU reference renderer (docs/spec.md §4): double precision with directed
// rounding. Per sample ray, the first root by interval bisection to a tight
// tolerance (engine/interval/interval.h), then sign-change refinement; per pixel,
// n x n stratified rays (8 x 8 by default) for coverage. The independent
// answer the tests and the benchmark measure every method against.
//
// Frustum culling (ReferenceOptions::cull, reference.cpp): a tile's, then a
// pixel's frustum is split along depth into pieces boxed in double with
// outward rounding; where every piece's enclosure of F excludes 0 the rays
// are not cast (A = 0, Z = +inf, N = 0). That is sound: no ray of the pixel
// meets the surface. It gives the same frame as casting wherever the rays'
// own search answers correctly there, which the tests check bit for bit;
// the one theoretical gap is a ray search that would report a hit without a
// root: a leaf whose enclosure keeps 0 only by overestimation (on a box far
// smaller than the pieces that excluded 0), a node budget running out, or a
// sign change across a gap in F's domain; culling turns those into misses.
#pragma once
#include <functional>

#include "expr/expr.h"
#include "image/image_io.h"
#include "scene/camera.h"
#include "scene/scene.h"
#include "util/error.h"

namespace beamcast {

struct ReferenceOptions {
  int rays_per_side = 8;   // n: n x n stratified rays per pixel
  // Leaf extent relative to depth: 2^-30 is far below float's 2^-24, so the
  // reference is tighter than anything it judges.
  double depth_tol = 1.0 / (1 << 30);
  long budget = 1 << 22;   // nodes per ray before it is undecided (taken as a hit)
  int threads = 0;         // 0: hardware concurrency
  // Wall-clock limit of one render_reference in seconds (0: none): past it,
  // it stops and throws TimeLimitExceeded. For the stress suite, where a
  // surface such as an expanded far sphere defeats interval arithmetic (the
  // dependency problem keeps 0 in every box) and a reference takes hours.
  // Not part of the result, so not in the cache key.
  double time_limit_s = 0.0;
  // Where Z and N come from. 0: the nearest hit of the n x n coverage rays
  // (docs/spec.md §2's "nearest hit of the pixel"). k > 0: the nearest hit of
  // k x k rays through the centres of a k x k grid over the pixel: the rays a
  // method samples depth along (1: the pixel centre, as with 1 beam per
  // pixel; 2: the quarter-pixel centres, as with 4), falling back to the
  // coverage rays where none of them hits. The metrics' depth and normal
  // errors need k matched to the method: against the 64 coverage rays' nearest
  // hit, a render's centre-ray depth differs by the surface's depth variation
  // across the pixel, which is not an error.
  int depth_rays_per_side = 0;
  // Skip the rays of tiles and pixels whose frustum holds no surface (see
  // above). Not in the cache key: the frame is the same either way.
  bool cull = true;
};

// render_reference ran past ReferenceOptions::time_limit_s.
struct TimeLimitExceeded : Error {
  using Error::Error;
};

// The reference a render of `scene` is judged against (docs/spec.md §4): the
// default 8 x 8 coverage rays, depth and normal along the rays the scene's
// beams_per_pixel samples (depth_rays_per_side 1 or 2).
ReferenceOptions reference_options_for(const Scene& scene);

struct ReferenceHit {
  double w = -1.0;         // view depth of the first root, or -1
  bool undecided = false;  // ran out of budget
};

// The first root of F along o + w d, w in the scene box and >= near.
ReferenceHit reference_first_hit(const Expr& e, const std::array<double, 6>& bounds, const Ray& ray, double near,
                                 const ReferenceOptions& opts);

// Whether o + w d meets the surface at all (w in the box, >= near): where
// reference_first_hit finds a root or a candidate (up to the rounding of F's
// sign at segment ends), found sooner: it stops at the first sign change of
// F across a segment.
bool reference_any_hit(const Expr& e, const std::array<double, 6>& bounds, const Ray& ray, double near,
                       const ReferenceOptions& opts);

// Renders the scene's coverage (A), depth (Z) and normal (N) on the CPU.
// R holds the coverage an exactly conservative method with 4 samples per
// pixel would get from the same rays (the fraction of the pixel's quarters
// any of its rays hits; metrics/metrics.h scores methods against it); G and
// B are 0. Z is finite exactly where A > 0. `pixel_filter`, if given, selects the pixels
// to compute (others stay empty); `progress` is called with the fraction done.
Frame render_reference(const Scene& scene, const ReferenceOptions& opts,
                       const std::function<bool(int, int)>& pixel_filter = {},
                       const std::function<void(double)>& progress = {});

}  // namespace beamcast
