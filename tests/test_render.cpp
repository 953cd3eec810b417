// The ray method's image against an independent reference: the torus
// intersected analytically (sphere tracing its exact distance function in
// double), pixel by pixel. Checks depth (1e-4 relative wherever both hit),
// normals (1 degree where the pixel is fully covered away from the
// silhouette), coverage (exact except where the silhouette crosses the
// pixel), and the output conventions (no NaN; Z = +inf exactly on misses).
#include <gtest/gtest.h>

#include <cmath>

#include "cpu/interval.h"
#include "device_fixture.h"
#include "render/camera.h"
#include "render/renderer.h"

namespace beamcast {
namespace {

constexpr double kR = 1.0, kr = 0.4;  // the default scene's torus

// Distance from p to the torus (exact): |(|p.xy| - R, p.z)| - r.
double torus_sdf(const glm::dvec3& p) { return glm::length(glm::dvec2(glm::length(glm::dvec2(p)) - kR, p.z)) - kr; }

// First hit of the ray by sphere tracing, as view depth w (or -1).
double torus_hit(const Ray& ray) {
  double len = glm::length(ray.d);
  double w = 0.0;
  for (int i = 0; i < 20000 && w * len < 20.0; ++i) {
    double dist = torus_sdf(ray.o + w * ray.d);
    if (dist < 1e-12) return w;
    w += dist / len;
  }
  return -1.0;
}

// Whether the pixel's corners and a 5x5 grid inside agree on hit/miss: if
// not, the silhouette crosses the pixel and coverage may differ there.
bool silhouette_crosses(const CameraFrame& c, int i, int j) {
  int hits = 0;
  for (int b = 0; b <= 4; ++b)
    for (int a = 0; a <= 4; ++a) hits += torus_hit(camera_ray(c, i + a / 4.0, j + b / 4.0)) >= 0.0;
  return hits != 0 && hits != 25;
}

struct Mismatch {
  int coverage = 0, depth = 0, normal = 0, nan = 0, z_convention = 0;
  double worst_depth = 0.0, worst_normal_deg = 0.0;
};

Mismatch compare_to_torus(const Scene& scene, const Frame& f) {
  CameraFrame cam = make_camera(scene);
  Expr e = parse(scene.formula, scene.params);
  Mismatch m;
  int s = scene.image.beams_per_pixel == 4 ? 2 : 1;
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i) {
      size_t k = static_cast<size_t>(j) * f.width + i;
      float A = f.rgba[4 * k + 3], Z = f.depth[k];
      for (int c = 0; c < 4; ++c) m.nan += !std::isfinite(f.rgba[4 * k + c]);
      for (int c = 0; c < 3; ++c) m.nan += !std::isfinite(f.normal[3 * k + c]);
      if ((A == 0.0f) != (std::isinf(Z) && Z > 0)) ++m.z_convention;
      // Reference coverage: the same sample positions as the device.
      int ref_hits = 0;
      double ref_z = INFINITY;
      glm::dvec3 ref_n(0.0);
      for (int b = 0; b < s; ++b)
        for (int a = 0; a < s; ++a) {
          Ray r = camera_ray(cam, i + (a + 0.5) / s, j + (b + 0.5) / s);
          double w = torus_hit(r);
          if (w < 0.0) continue;
          ++ref_hits;
          glm::dvec3 p = r.o + w * r.d;
          double z = glm::length(p - cam.eye);
          if (z < ref_z) {
            ref_z = z;
            Gradient g = eval_gradient(e, p.x, p.y, p.z);
            ref_n = glm::normalize(glm::dvec3(g.dx, g.dy, g.dz));
          }
        }
      double ref_A = static_cast<double>(ref_hits) / (s * s);
      bool same_coverage = std::fabs(A - ref_A) <= 1e-6;
      // Only a pixel whose coverage differs needs the (costly) crossing test.
      if (!same_coverage && !silhouette_crosses(cam, i, j)) ++m.coverage;
      // Depth wherever both hit the same samples, silhouettes included.
      if (same_coverage && ref_hits > 0) {
        double rel = std::fabs(Z - ref_z) / ref_z;
        m.worst_depth = std::max(m.worst_depth, rel);
        if (rel > 1e-4) ++m.depth;
      }
      if (ref_A == 1.0 && A == 1.0 && !silhouette_crosses(cam, i, j)) {
        glm::dvec3 n(f.normal[3 * k], f.normal[3 * k + 1], f.normal[3 * k + 2]);
        double deg = std::acos(std::clamp(glm::dot(n, ref_n), -1.0, 1.0)) * 180.0 / M_PI;
        m.worst_normal_deg = std::max(m.worst_normal_deg, deg);
        if (deg > 1.0) ++m.normal;
      }
    }
  return m;
}

RenderOptions ray_method() {
  RenderOptions ro;
  ro.method = Method::Ray;
  return ro;
}

void expect_matches_torus(Scene scene, const RenderOptions& ro = ray_method()) {
  Renderer renderer(test::device(), scene, ro);
  RenderResult r = renderer.render(scene);
  Mismatch m = compare_to_torus(scene, r.frame);
  EXPECT_EQ(m.coverage, 0) << "pixels whose coverage differs from the analytic torus away from the silhouette";
  EXPECT_EQ(m.depth, 0) << "pixels with depth error > 1e-4; worst " << m.worst_depth;
  EXPECT_EQ(m.normal, 0) << "pixels with normal error > 1 degree; worst " << m.worst_normal_deg;
  EXPECT_EQ(m.nan, 0) << "NaN or inf in RGBA or N";
  EXPECT_EQ(m.z_convention, 0) << "Z must be +inf exactly where coverage is 0";
  EXPECT_EQ(r.stats.undecided, 0u);
  EXPECT_GT(r.stats.interval_evals, 0u);
  ::testing::Test::RecordProperty("worst_depth_rel", std::to_string(m.worst_depth));
  ::testing::Test::RecordProperty("worst_normal_deg", std::to_string(m.worst_normal_deg));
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
  Mismatch m = compare_to_torus(s, renderer.render(s).frame);
  EXPECT_EQ(m.coverage + m.depth + m.normal + m.nan + m.z_convention, 0);
  test::expect_no_validation();
}

}  // namespace
}  // namespace beamcast
