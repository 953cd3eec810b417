// Independent references for renders: surfaces intersected analytically in
// double (sphere, ellipsoid in closed form; torus by sphere tracing its exact
// distance function), and the comparison of a rendered Frame against them.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "cpu/evaluate.h"
#include "scene/camera.h"
#include "render/renderer.h"

namespace beamcast::test {

// First hit of a ray as view depth w (point o + w d), or -1.
using FirstHit = std::function<double(const Ray&)>;

inline FirstHit torus_hit(double R, double r) {
  return [R, r](const Ray& ray) {
    auto sdf = [&](const glm::dvec3& p) { return glm::length(glm::dvec2(glm::length(glm::dvec2(p)) - R, p.z)) - r; };
    double len = glm::length(ray.d), w = 0.0;
    for (int i = 0; i < 20000 && w * len < 20.0; ++i) {
      double dist = sdf(ray.o + w * ray.d);
      if (dist < 1e-12) return w;
      w += dist / len;
    }
    return -1.0;
  };
}

// Ellipsoid (x/a)^2 + (y/b)^2 + (z/c)^2 = 1: a sphere after scaling.
inline FirstHit ellipsoid_hit(double a, double b, double c) {
  return [a, b, c](const Ray& ray) {
    glm::dvec3 s(1.0 / a, 1.0 / b, 1.0 / c), o = ray.o * s, d = ray.d * s;
    double A = glm::dot(d, d), B = glm::dot(o, d), C = glm::dot(o, o) - 1.0, disc = B * B - A * C;
    if (disc < 0.0) return -1.0;
    double w = (-B - std::sqrt(disc)) / A;
    return w >= 0.0 ? w : -1.0;
  };
}

// The analytic scenes every method's tests share (tests/test_beam.cpp,
// tests/test_sample.cpp): the unit sphere in perspective at 128^2, and the
// ellipsoid with semi-axes 1.2, 0.7, 0.5 seen orthographically at 96x64.
inline Scene sphere_scene() {
  Scene s = default_scene();
  s.formula = "x^2 + y^2 + z^2 - 1";
  s.params.clear();
  s.bounds = {-1.5, 1.5, -1.5, 1.5, -1.5, 1.5};
  s.image.width = s.image.height = 128;
  return s;
}
// A wire (a cylinder) a fifth of a pixel in diameter, crossing an N x N
// orthographic image at 70 degrees: it crosses about 0.4 pixel per row, so a
// pixel centre lies on it in only ~20% of the rows (tests/test_beam.cpp,
// tests/test_sample.cpp).
struct WireScene {
  Scene scene;
  double pixel = 0;  // a pixel's world size
  double cot = 0;    // the axis is at x = y * cot (world y up, eye on +z)
  // Whether row j's pixel band is crossed by the wire's axis inside the
  // image (x within +-0.9, clear of the box's sides).
  bool crosses(int j) const {
    double y = 1.0 - (j + 0.5) * pixel;  // the row's centre in world y
    return std::fabs(y * cot) <= 0.9;
  }
  int rows_crossed() const {
    int n = 0;
    for (int j = 0; j < scene.image.height; ++j) n += crosses(j);
    return n;
  }
  // Rows the wire crosses in which `f` hits (A > 0) some pixel.
  int rows_hit(const Frame& f) const {
    int n = 0;
    for (int j = 0; j < f.height; ++j) {
      if (!crosses(j)) continue;
      bool h = false;
      for (int i = 0; i < f.width; ++i) h |= f.rgba[4 * (static_cast<size_t>(j) * f.width + i) + 3] > 0.0f;
      n += h;
    }
    return n;
  }
};
inline WireScene wire_scene(int N) {
  const double height = 2.0, px = height / N, radius = 0.1 * px;
  const double a = 70.0 * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  char f[256];
  // Squared distance to the line through the origin along (c, s, 0), minus radius^2.
  std::snprintf(f, sizeof f, "(%.17g*x - %.17g*y)^2 + z^2 - %.17g", s, c, radius * radius);
  Scene sc = default_scene();
  sc.formula = f;
  sc.params.clear();
  sc.bounds = {-1, 1, -1, 1, -0.05, 0.05};
  sc.camera.projection = Projection::Orthographic;
  sc.camera.height = height;
  sc.camera.eye = {0, 0, 3};
  sc.camera.up = {0, 1, 0};
  sc.image.width = sc.image.height = N;
  return {sc, px, c / s};
}

// (x^2 + y^2 - 0.64)^2 + z^2: zero on a circle of radius 0.8 and positive
// elsewhere, a zero set without a sign change, seen from above at N x N.
inline Scene circle_scene(int N) {
  Scene sc = default_scene();
  sc.formula = "(x^2 + y^2 - 0.64)^2 + z^2";
  sc.params.clear();
  sc.bounds = {-1, 1, -1, 1, -0.5, 0.5};
  sc.camera.eye = {0.0, -2.0, 2.0};
  sc.image.width = sc.image.height = N;
  return sc;
}

inline Scene ellipsoid_ortho_scene() {
  Scene s = default_scene();
  s.formula = "(x/1.2)^2 + (y/0.7)^2 + (z/0.5)^2 - 1";
  s.params.clear();
  s.bounds = {-1.5, 1.5, -1, 1, -1, 1};
  s.camera.projection = Projection::Orthographic;
  s.camera.height = 2.6;
  s.image.width = 96;
  s.image.height = 64;
  return s;
}

struct Mismatch {
  int coverage = 0;    // ray method: coverage differs away from the silhouette
  int missed = 0;      // reference coverage > 0 but less coverage in the render
  int false_hits = 0;  // hit, reference empty, and no reference hit within one pixel
  int depth = 0, normal = 0, nan = 0, z_convention = 0;
  double worst_depth = 0.0, worst_normal_deg = 0.0;
  int pixels_hit = 0;
};

enum class Expect {
  Exact,         // a point-sampling method: coverage equals the sample rays' hits
  Conservative,  // a beam method: never less, at most one pixel more
};

// Compares f (rendered from `scene`) with the analytic surface `hit`.
inline Mismatch compare(const Scene& scene, const Frame& f, const FirstHit& hit, Expect expect) {
  CameraFrame cam = make_camera(scene);
  Expr e = parse(scene.formula, scene.params);
  const int s = scene.image.beams_per_pixel == 4 ? 2 : 1, W = f.width, H = f.height;
  // Reference per pixel: the sample rays' hits, nearest depth and its normal.
  std::vector<double> ref_a(static_cast<size_t>(W) * H), ref_z(ref_a.size(), INFINITY);
  std::vector<glm::dvec3> ref_n(ref_a.size());
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      size_t k = static_cast<size_t>(j) * W + i;
      int hits = 0;
      for (int b = 0; b < s; ++b)
        for (int a = 0; a < s; ++a) {
          Ray r = camera_ray(cam, i + (a + 0.5) / s, j + (b + 0.5) / s);
          double w = hit(r);
          if (w < 0.0) continue;
          ++hits;
          glm::dvec3 p = r.o + w * r.d;
          if (double z = glm::length(p - cam.eye); z < ref_z[k]) {
            ref_z[k] = z;
            Gradient g = eval_gradient(e, p.x, p.y, p.z);
            ref_n[k] = glm::normalize(glm::dvec3(g.dx, g.dy, g.dz));
          }
        }
      ref_a[k] = static_cast<double>(hits) / (s * s);
    }
  // Whether a silhouette or an occlusion boundary crosses the pixel: a 5x5
  // grid of rays disagrees on hit or miss, or their depths spread by more
  // than 2% (one surface behind another; the pixel's nearest surface then
  // differs from its centre ray's).
  auto crosses = [&](int i, int j) {
    int hits = 0;
    double wmin = INFINITY, wmax = 0.0;
    for (int b = 0; b <= 4; ++b)
      for (int a = 0; a <= 4; ++a) {
        double w = hit(camera_ray(cam, i + a / 4.0, j + b / 4.0));
        if (w < 0.0) continue;
        ++hits;
        wmin = std::min(wmin, w);
        wmax = std::max(wmax, w);
      }
    return (hits != 0 && hits != 25) || (hits > 0 && wmax > 1.02 * wmin);
  };
  auto near_reference_hit = [&](int i, int j) {
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        int x = i + di, y = j + dj;
        if (x >= 0 && y >= 0 && x < W && y < H && ref_a[static_cast<size_t>(y) * W + x] > 0.0) return true;
      }
    return crosses(i, j);
  };
  Mismatch m;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      size_t k = static_cast<size_t>(j) * W + i;
      float A = f.rgba[4 * k + 3], Z = f.depth[k];
      for (int c = 0; c < 4; ++c) m.nan += !std::isfinite(f.rgba[4 * k + c]);
      for (int c = 0; c < 3; ++c) m.nan += !std::isfinite(f.normal[3 * k + c]);
      if ((A == 0.0f) != (std::isinf(Z) && Z > 0)) ++m.z_convention;
      m.pixels_hit += A > 0.0f;
      bool same = std::fabs(A - ref_a[k]) <= 1e-6;
      if (expect == Expect::Exact) {
        if (!same && !crosses(i, j)) ++m.coverage;
      } else {
        if (A + 1e-6 < ref_a[k]) ++m.missed;
        if (A > 0.0f && ref_a[k] == 0.0 && !near_reference_hit(i, j)) ++m.false_hits;
      }
      // Depth: wherever both hit the same samples (Exact), or away from the
      // silhouette (Conservative, whose extra samples have a beam's depth).
      bool check_depth = same && ref_a[k] > 0.0 &&
                         (expect == Expect::Exact || (ref_a[k] == 1.0 && !crosses(i, j)));
      if (check_depth) {
        double rel = std::fabs(Z - ref_z[k]) / ref_z[k];
        m.worst_depth = std::max(m.worst_depth, rel);
        if (rel > 1e-4) ++m.depth;
      }
      if (ref_a[k] == 1.0 && A == 1.0f && !crosses(i, j)) {
        glm::dvec3 n(f.normal[3 * k], f.normal[3 * k + 1], f.normal[3 * k + 2]);
        double deg = std::acos(std::clamp(glm::dot(n, ref_n[k]), -1.0, 1.0)) * 180.0 / M_PI;
        m.worst_normal_deg = std::max(m.worst_normal_deg, deg);
        if (deg > 1.0) ++m.normal;
      }
    }
  return m;
}

inline void expect_clean(const Mismatch& m) {
  EXPECT_EQ(m.coverage, 0) << "pixels whose coverage differs from the reference away from the silhouette";
  EXPECT_EQ(m.missed, 0) << "pixels with less coverage than the reference (a conservative method must miss none)";
  EXPECT_EQ(m.false_hits, 0) << "hits farther than one pixel from the reference surface";
  EXPECT_EQ(m.depth, 0) << "pixels with depth error > 1e-4; worst " << m.worst_depth;
  EXPECT_EQ(m.normal, 0) << "pixels with normal error > 1 degree; worst " << m.worst_normal_deg;
  EXPECT_EQ(m.nan, 0) << "NaN or inf in RGBA or N";
  EXPECT_EQ(m.z_convention, 0) << "Z must be +inf exactly where coverage is 0";
  EXPECT_GT(m.pixels_hit, 0) << "nothing was drawn";
}

}  // namespace beamcast::test
