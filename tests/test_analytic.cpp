// The analytic method (`--method analytic`, shaders/analytic/analytic.comp)
// against independent answers: the sphere, the ellipsoid and the torus
// intersected in double (tests/analytic.h), depth to 1e-5 of itself; the
// degree-4 gallery scenes against the CPU reference (no pixel it covers
// fully is missed, no false hit, depth p99 within 1e-5); a tangent zero
// (a double plane) found by the solver's extremum test; and the formulas it
// does not take refused with the formula's error, naming why.
#include <gtest/gtest.h>

#include <cmath>

#include "analytic.h"
#include "cpu/reference.h"
#include "device_fixture.h"
#include "expr/degree.h"
#include "metrics/metrics.h"

namespace beamcast {
namespace {

RenderOptions analytic_method() {
  RenderOptions ro;
  ro.method = Method::Analytic;
  return ro;
}

RenderResult render(const Scene& s) {
  Renderer r(test::device(), s, analytic_method());
  return r.render(s);
}

// Every pixel whose sample rays all agree with the closed form: the same
// hits away from the silhouette, depth within 1e-5 relative.
void expect_analytic_matches(const Scene& s, const test::FirstHit& ref) {
  RenderResult r = render(s);
  test::Mismatch m = test::compare(s, r.frame, ref, test::Expect::Exact);
  test::expect_clean(m);
  EXPECT_LT(m.worst_depth, 1e-5) << "depth error relative to depth";
  EXPECT_EQ(r.stats.interval_evals, 0u) << "no interval arithmetic";
  EXPECT_EQ(r.stats.method, "analytic");
  // One evaluation of the formula per sample ray that meets the box.
  const int spp = s.image.beams_per_pixel;
  EXPECT_GT(r.stats.point_evals, 0u);
  EXPECT_LE(r.stats.point_evals, static_cast<uint64_t>(s.image.width) * s.image.height * spp);
  test::expect_no_validation();
}

TEST(AnalyticRender, DefaultTorusMatchesTheAnalyticIntersection) {
  Scene s = default_scene();
  s.image.width = s.image.height = 192;
  expect_analytic_matches(s, test::torus_hit(1.0, 0.4));
}

TEST(AnalyticRender, TorusFourBeamsPerPixel) {
  Scene s = default_scene();
  s.image.width = 96;
  s.image.height = 72;
  s.image.beams_per_pixel = 4;
  expect_analytic_matches(s, test::torus_hit(1.0, 0.4));
}

TEST(AnalyticRender, SpherePerspective) { expect_analytic_matches(test::sphere_scene(), test::ellipsoid_hit(1, 1, 1)); }

// Divisions by constants are scalings: the ellipsoid's formula is a quadric.
TEST(AnalyticRender, EllipsoidOrthographic) {
  expect_analytic_matches(test::ellipsoid_ortho_scene(), test::ellipsoid_hit(1.2, 0.7, 0.5));
}

// A zero without a sign change: (z - 0.3)^2 touches 0 on the plane z = 0.3
// and is positive elsewhere. Every ray that crosses the plane inside the box
// meets it there, as a double root, which only the extremum test finds.
TEST(AnalyticRender, DoubleRootOfATangentZeroIsFound) {
  Scene s = default_scene();
  s.formula = "(z - 0.3)^2";
  s.params.clear();
  s.bounds = {-1, 1, -1, 1, -1, 1};
  s.camera.eye = {0.2, -0.1, 3.0};
  s.camera.target = {0, 0, 0};
  s.camera.up = {0, 1, 0};
  s.image.width = s.image.height = 48;
  RenderResult r = render(s);
  CameraFrame cam = make_camera(s);
  int checked = 0, missed = 0, off = 0;
  for (int j = 0; j < 48; ++j)
    for (int i = 0; i < 48; ++i) {
      Ray ray = camera_ray(cam, i + 0.5, j + 0.5);
      const double w = (0.3 - ray.o.z) / ray.d.z;  // the plane, in view depth
      glm::dvec3 p = ray.o + w * ray.d;
      if (std::fabs(p.x) > 0.95 || std::fabs(p.y) > 0.95) continue;  // clear of the box's sides
      ++checked;
      const size_t k = static_cast<size_t>(j) * 48 + i;
      if (r.frame.rgba[4 * k + 3] == 0.0f) {
        ++missed;
        continue;
      }
      const double z = glm::length(p - cam.eye);
      if (std::fabs(r.frame.depth[k] - z) > 1e-4 * z) ++off;
    }
  EXPECT_GT(checked, 500);
  EXPECT_EQ(missed, 0) << "of " << checked << " rays that meet the plane";
  EXPECT_EQ(off, 0) << "hits farther than 1e-4 of the depth from the plane";
  test::expect_no_validation();
}

// The gallery's polynomials of degree <= 4 against the CPU reference: a
// cross-check of the two, which share no code (double interval bisection
// there, a float quartic here).
class AnalyticGallery : public ::testing::TestWithParam<const char*> {};

TEST_P(AnalyticGallery, AgreesWithTheReference) {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/" + GetParam() + ".toml");
  s.image.width = s.image.height = 64;
  ASSERT_TRUE(analytic_supported(parse(s.formula, s.params))) << GetParam();
  RenderResult r = render(s);
  ReferenceOptions ro = reference_options_for(s);
  ro.rays_per_side = 4;  // coverage from 4x4 rays: enough to tell interior pixels
  Frame ref = render_reference(s, ro);
  Metrics m = compare(r.frame, ref);
  EXPECT_EQ(m.missed_full, 0u) << "pixels the reference covers fully, missed";
  EXPECT_EQ(m.false_hits, 0u);
  EXPECT_EQ(m.nan_pixels, 0u);
  EXPECT_EQ(m.z_inconsistent, 0u);
  EXPECT_GT(m.full_both, 200u) << "too few pixels to judge depth on";
  EXPECT_LT(m.depth_error_p99, 1e-5) << "depth relative to depth, 99th percentile";
  EXPECT_LT(m.normal_error_p99_deg, 1.0);
  test::expect_no_validation();
}

INSTANTIATE_TEST_SUITE_P(Quartics, AnalyticGallery,
                         ::testing::Values("torus", "sphere", "tangle", "mitchell", "kummer", "clebsch", "steiner",
                                           "whitney", "dingdong"));

// The degree analysis (no device): sums take the larger degree, products
// the sum, divisions by constants and functions of constants nothing.
TEST(AnalyticDegree, OfFormulas) {
  auto degree = [](const char* f) {
    Expr e = parse(f);
    return node_degrees(e)[e.root];
  };
  EXPECT_EQ(degree("x^2 + y^2 + z^2 - 1"), 2);
  EXPECT_EQ(degree("(x^2 + y^2 + z^2 + 0.84)^2 - 4*(x^2 + y^2)"), 4);
  EXPECT_EQ(degree("x*y*z + x^3"), 3);
  EXPECT_EQ(degree("x/3 + sqrt(2)*y"), 1);
  EXPECT_EQ(degree("-(x - y)^2 * z^2"), 4);
  EXPECT_EQ(degree("x^5 + y"), 5);
  EXPECT_EQ(degree("sqrt(x^2 + 1)"), -1);
  EXPECT_EQ(degree("1/x"), -1);
  EXPECT_EQ(degree("x^-2"), -1);
  EXPECT_EQ(degree("min(x, y)"), -1);
  EXPECT_EQ(degree("x^1073741824"), kMaxIntPower) << "capped, not overflowed";
  EXPECT_TRUE(analytic_supported(parse("(x^2 + y^2 + z^2 + 0.84)^2 - 4*(x^2 + y^2)")));
  EXPECT_FALSE(analytic_supported(parse("x^2*y^2*z + 1")));
  EXPECT_FALSE(analytic_supported(parse("abs(x) + y^2 + z^2 - 1")));
}

// What the method does not take is the formula's error (exit code 3), at
// the node that leaves the method, saying why.
TEST(AnalyticDegree, OtherFormulasAreRefused) {
  struct Case {
    const char* formula;
    const char* why;
    int column;
  };
  for (const Case& c : {Case{"x^2 + y^2 + z^5 - 1", "degree 5", 14}, Case{"x^2*y^2*z + 1", "degree 5", 8},
                        Case{"sqrt(x^2 + y^2) - 1 + z", "'sqrt' of a non-constant", 1},
                        Case{"x^2 + y^2 + 1/z", "division by a non-constant", 14}}) {
    Scene s = default_scene();
    s.formula = c.formula;
    s.params.clear();
    try {
      Renderer r(test::device(), s, analytic_method());
      ADD_FAILURE() << c.formula << ": accepted";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::Parse);
      EXPECT_NE(e.reason().find(c.why), std::string::npos) << c.formula << ": " << e.what();
      EXPECT_NE(e.reason().find("at most 4"), std::string::npos) << e.what();
      EXPECT_EQ(e.column(), c.column) << c.formula << ": " << e.what();
    }
  }
  test::expect_no_validation();
}

}  // namespace
}  // namespace beamcast
