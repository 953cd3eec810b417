// The CPU reference renderer (DESIGN.md §4): double precision with directed
// rounding. Per sample ray, the first root by interval bisection to a tight
// tolerance (engine/cpu/interval.h), then sign-change refinement; per pixel,
// n x n stratified rays (8 x 8 by default) for coverage. The independent
// answer the tests and the benchmark measure every method against.
#pragma once
#include <functional>

#include "expr/expr.h"
#include "image/image_io.h"
#include "render/camera.h"
#include "scene/scene.h"

namespace beamcast {

struct ReferenceOptions {
  int rays_per_side = 8;   // n: n x n stratified rays per pixel
  // Leaf extent relative to depth: 2^-30 is far below float's 2^-24, so the
  // reference is tighter than anything it judges.
  double depth_tol = 1.0 / (1 << 30);
  long budget = 1 << 22;   // nodes per ray before it is undecided (taken as a hit)
  int threads = 0;         // 0: hardware concurrency
};

struct ReferenceHit {
  double w = -1.0;         // view depth of the first root, or -1
  bool undecided = false;  // ran out of budget
};

// The first root of F along o + w d, w in the scene box and >= near.
ReferenceHit reference_first_hit(const Expr& e, const std::array<double, 6>& bounds, const Ray& ray, double near,
                                 const ReferenceOptions& opts);

// Renders the scene's coverage (A), depth (Z) and normal (N) on the CPU;
// colour channels are left at 0. `pixel_filter`, if given, selects the pixels
// to compute (others stay empty); `progress` is called with the fraction done.
Frame render_reference(const Scene& scene, const ReferenceOptions& opts,
                       const std::function<bool(int, int)>& pixel_filter = {},
                       const std::function<void(double)>& progress = {});

}  // namespace beamcast
