// The ray method's image against an independent reference: the torus
// intersected analytically (tests/analytic.h), pixel by pixel. Checks depth
// (1e-4 relative wherever both hit), normals (1 degree where the pixel is
// fully covered away from the silhouette), coverage (exact except where the
// silhouette crosses the pixel), and the output conventions (no NaN; Z = +inf
// exactly on misses).
#include <gtest/gtest.h>

#include "analytic.h"
#include "device_fixture.h"

namespace beamcast {
namespace {

RenderOptions ray_method() {
  RenderOptions ro;
  ro.method = Method::Ray;
  return ro;
}

void expect_matches_torus(const Scene& scene, const RenderOptions& ro = ray_method()) {
  Renderer renderer(test::device(), scene, ro);
  RenderResult r = renderer.render(scene);
  test::expect_clean(test::compare(scene, r.frame, test::torus_hit(1.0, 0.4), test::Expect::Exact));
  EXPECT_EQ(r.stats.undecided, 0u);
  EXPECT_GT(r.stats.interval_evals, 0u);
  test::expect_no_validation();
}

TEST(RayRender, DefaultTorusMatchesTheAnalyticIntersection) {
  expect_matches_torus(default_scene());  // the default scene as `beamcast render` draws it: 512x512
}

TEST(RayRender, FourBeamsPerPixelCoverageMatches) {
  Scene s = default_scene();
  s.image.width = 96;
  s.image.height = 72;  // not square: the aspect ratio must be honoured
  s.image.beams_per_pixel = 4;
  expect_matches_torus(s);
}

TEST(RayRender, OrthographicCameraMatches) {
  Scene s = default_scene();
  s.camera.projection = Projection::Orthographic;
  s.camera.height = 3.2;
  s.camera.eye = {0.3, -2.5, 3.0};
  s.image.width = s.image.height = 128;
  expect_matches_torus(s);
}

TEST(RayRender, ExactWideningGivesTheSameImage) {
  Scene s = default_scene();
  s.image.width = s.image.height = 64;
  RenderOptions exact = ray_method();
  exact.widen_exact = true;
  expect_matches_torus(s, exact);
}

TEST(RayRender, ChangingTheCameraNeedsNoRecompile) {
  Scene s = default_scene();
  s.image.width = s.image.height = 64;
  Renderer renderer(test::device(), s, ray_method());
  renderer.render(s);
  s.camera.eye = {2.5, -2.0, 1.0};
  s.image.width = 80;  // a new size reallocates the pixel buffer
  test::expect_clean(test::compare(s, renderer.render(s).frame, test::torus_hit(1.0, 0.4), test::Expect::Exact));
  test::expect_no_validation();
}

// The sample method's steps against the loop allowance (kLoopAllowance,
// shaders/common/types.h): lavapipe ends every loop of a subgroup once its
// loops have run 65535 iterations in all, and the `samples` knob allows
// 65536 steps per ray, four rays per pixel. A plane just in front of the
// box's far face puts every root at the last steps of its rays: each must
// still be found.
TEST(SampleLoopAllowance, RootsAtTheLastOfTheMostStepsAreFound) {
  Scene s = default_scene();
  s.formula = "z + 0.9999";
  s.params.clear();
  s.bounds = {-1, 1, -1, 1, -1, 1};
  s.camera.eye = {0.0, 0.0, 5.0};
  s.camera.target = {0.0, 0.0, 0.0};
  s.camera.up = {0.0, 1.0, 0.0};
  s.camera.fovy_deg = 10.0;  // every ray leaves the box through its far face
  s.image.width = s.image.height = 8;
  s.image.beams_per_pixel = 4;
  RenderOptions ro;
  ro.method = Method::Sample;
  ro.samples = 65536;
  RenderResult r = Renderer(test::device(), s, ro).render(s);
  for (size_t k = 0; k < 64; ++k) EXPECT_EQ(r.frame.rgba[4 * k + 3], 1.0f) << "pixel " << k;
  test::expect_no_validation();
}

}  // namespace
}  // namespace beamcast
