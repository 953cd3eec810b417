// The CPU reference renderer against closed-form answers, and the beam
// caster against the reference on every gallery scene: a conservative method
// misses no pixel the reference covers (DESIGN.md §4 "missed").
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <random>

#include "analytic.h"
#include "cpu/reference.h"
#include "device_fixture.h"

namespace beamcast {
namespace {

TEST(Reference, FirstHitMatchesTheSphereInClosedForm) {
  Expr e = parse("x^2 + y^2 + z^2 - 1");
  std::array<double, 6> box{-2, 2, -2, 2, -2, 2};
  test::FirstHit exact = test::ellipsoid_hit(1, 1, 1);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int hits = 0;
  for (int k = 0; k < 2000; ++k) {
    Ray r{{u(rng), u(rng), 3.0}, {0.3 * u(rng), 0.3 * u(rng), -1.0}};
    ReferenceHit h = reference_first_hit(e, box, r, 0.0, {});
    double w = exact(r);
    ASSERT_EQ(h.w >= 0.0, w >= 0.0) << "ray " << k;
    if (w < 0.0) continue;
    ++hits;
    EXPECT_NEAR(h.w, w, 1e-9 * w);
    EXPECT_FALSE(h.undecided);
  }
  EXPECT_GT(hits, 500);
}

TEST(Reference, FindsAZeroWithoutSignChange) {
  // (x^2 + y^2 + z^2 - 1)^2 touches 0 on the sphere without changing sign.
  Expr e = parse("(x^2 + y^2 + z^2 - 1)^2");
  ReferenceHit h = reference_first_hit(e, {-2, 2, -2, 2, -2, 2}, Ray{{0.3, 0.2, 3.0}, {0, 0, -1}}, 0.0, {});
  EXPECT_NEAR(h.w, 3.0 - std::sqrt(1.0 - 0.09 - 0.04), 1e-6);
}

TEST(Reference, CoverageOfTheTorusMatchesTheAnalyticSamples) {
  Scene s = default_scene();
  s.image.width = 48;
  s.image.height = 32;
  ReferenceOptions o;
  o.rays_per_side = 2;
  Frame f = render_reference(s, o);
  s.image.beams_per_pixel = 4;  // the analytic comparison uses the same 2x2 sample positions
  test::Mismatch m = test::compare(s, f, test::torus_hit(1.0, 0.4), test::Expect::Exact);
  EXPECT_EQ(m.coverage, 0);
  EXPECT_EQ(m.depth, 0) << m.worst_depth;
  EXPECT_EQ(m.normal, 0) << m.worst_normal_deg;
}

std::vector<std::string> gallery() {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& f : std::filesystem::directory_iterator(std::string(BC_SOURCE_DIR) + "/scenes", ec))
    if (f.path().extension() == ".toml") out.push_back(f.path().stem().string());
  std::sort(out.begin(), out.end());
  return out;
}

// Pixels the render left empty whose 8x8 reference rays hit something.
int missed_pixels(const Scene& s, const Frame& f, std::string& first) {
  Frame ref = render_reference(s, {}, [&](int i, int j) {
    return f.rgba[4 * (static_cast<size_t>(j) * f.width + i) + 3] == 0.0f;
  });
  int missed = 0;
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i) {
      size_t k = static_cast<size_t>(j) * f.width + i;
      if (f.rgba[4 * k + 3] == 0.0f && ref.rgba[4 * k + 3] > 0.0f && missed++ == 0)
        first = "(" + std::to_string(i) + ", " + std::to_string(j) + ") reference coverage " +
                std::to_string(ref.rgba[4 * k + 3]);
    }
  return missed;
}

TEST(GalleryContrast, PointSamplingMissesPixelsTheReferenceCovers) {
  // The check below can fail: one centre ray per pixel misses silhouette pixels.
  Scene s = default_scene();
  s.image.width = s.image.height = 128;
  RenderOptions ro;
  ro.method = Method::Ray;
  Renderer renderer(test::device(), s, ro);
  std::string first;
  EXPECT_GT(missed_pixels(s, renderer.render(s).frame, first), 10);
  test::expect_no_validation();
}

class GalleryConservative : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(GalleryConservative, BeamMissesNoPixelTheReferenceCovers) {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/" + std::get<0>(GetParam()) + ".toml");
  s.image.width = s.image.height = 128;
  s.image.beams_per_pixel = std::get<1>(GetParam());
  Renderer renderer(test::device(), s);
  RenderResult r = renderer.render(s);
  const Frame& f = r.frame;
  int hit = 0, nan = 0, z_bad = 0;
  for (size_t k = 0; k < f.depth.size(); ++k) {
    hit += f.rgba[4 * k + 3] > 0.0f;
    for (int c = 0; c < 4; ++c) nan += !std::isfinite(f.rgba[4 * k + c]);
    for (int c = 0; c < 3; ++c) nan += !std::isfinite(f.normal[3 * k + c]);
    z_bad += (f.rgba[4 * k + 3] == 0.0f) != (std::isinf(f.depth[k]) && f.depth[k] > 0);
  }
  EXPECT_GT(hit, 0) << "nothing drawn";
  EXPECT_EQ(nan, 0) << "NaN or inf in RGBA or N";
  EXPECT_EQ(z_bad, 0) << "Z must be +inf exactly on pixels with no hit";
  // The reference only needs the pixels the beam caster left empty: each of
  // their 8x8 reference rays must miss.
  auto t0 = std::chrono::steady_clock::now();
  std::string first;
  int missed = missed_pixels(s, f, first);
  EXPECT_EQ(missed, 0) << "missed pixels; first " << first;
  EXPECT_EQ(r.stats.overflows, 0u);
  RecordProperty("reference_ms",
                 std::to_string(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()));
  test::expect_no_validation();
}

INSTANTIATE_TEST_SUITE_P(Scenes, GalleryConservative,
                         ::testing::Combine(::testing::ValuesIn(gallery()), ::testing::Values(1, 4)),
                         [](const auto& p) {
                           return std::get<0>(p.param) + "_bpp" + std::to_string(std::get<1>(p.param));
                         });

}  // namespace
}  // namespace beamcast
