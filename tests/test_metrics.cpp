// The accuracy metrics of docs/spec.md §4 (engine/metrics/metrics.h) on cases
// whose answers are known by hand: an image against itself, a disc shifted
// by one pixel, constructed misses and false hits around the one-pixel
// fattening exemption, depth and normal errors with known percentiles, NaN
// pixels, temporal instability, and the 0.01° camera rotation. Then on real
// renders: the CPU reference against itself under that rotation, and the
// beam caster against the reference (it must miss nothing).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cpu/reference.h"
#include "device_fixture.h"
#include "metrics/metrics.h"
#include "scene/camera.h"
#include "render/renderer.h"
#include "util/error.h"

namespace beamcast {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// A w x h frame with no hit anywhere (A = 0, Z = +inf, N = 0).
Frame blank(int w, int h) {
  Frame f;
  f.width = w;
  f.height = h;
  const size_t n = static_cast<size_t>(w) * h;
  f.rgba.assign(4 * n, 0.0f);
  f.depth.assign(n, kInf);
  f.normal.assign(3 * n, 0.0f);
  return f;
}

void set(Frame& f, int i, int j, float a, float z = 1.0f, glm::vec3 n = {0, 0, 1}) {
  const size_t k = static_cast<size_t>(j) * f.width + i;
  f.rgba[4 * k + 0] = f.rgba[4 * k + 1] = f.rgba[4 * k + 2] = 0.5f * a;
  f.rgba[4 * k + 3] = a;
  f.depth[k] = z;
  for (int c = 0; c < 3; ++c) f.normal[3 * k + c] = n[c];
}

// A binary disc of radius r centred at (cx, cy): a pixel is covered when its
// centre is inside. Depth and normal vary over the disc, as on a real render.
Frame disc(int w, int h, double cx, double cy, double r) {
  Frame f = blank(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const double dx = i + 0.5 - cx, dy = j + 0.5 - cy;
      if (dx * dx + dy * dy <= r * r)
        set(f, i, j, 1.0f, static_cast<float>(5.0 + 0.01 * i),
            glm::normalize(glm::vec3(static_cast<float>(dx), static_cast<float>(dy), 4.0f)));
    }
  return f;
}

TEST(Metrics, AnImageAgainstItselfHasNoError) {
  Frame f = disc(32, 32, 16.0, 16.0, 8.0);
  set(f, 3, 3, 0.25f, 7.0f);  // partial coverage too
  Metrics m = compare(f, f);
  EXPECT_EQ(m.pixels, 1024u);
  EXPECT_GT(m.reference_hits, 100u);
  EXPECT_EQ(m.method_hits, m.reference_hits);
  EXPECT_EQ(m.missed, 0u);
  EXPECT_EQ(m.false_hits, 0u);
  EXPECT_EQ(m.fattened, 0u);
  EXPECT_EQ(m.nan_pixels, 0u);
  EXPECT_EQ(m.z_inconsistent, 0u);
  EXPECT_EQ(m.coverage_error, 0.0);
  EXPECT_EQ(m.full_both, m.reference_hits - 1);
  EXPECT_EQ(m.depth_error_median, 0.0);
  EXPECT_EQ(m.depth_error_p99, 0.0);
  EXPECT_EQ(m.normal_error_median_deg, 0.0);
  EXPECT_EQ(m.normal_error_p99_deg, 0.0);
  EXPECT_EQ(temporal_instability(f, f), 0.0);
}

TEST(Metrics, DiscShiftedByOnePixel) {
  // Reference disc centred at x = 16, the image's at x = 17, radius 8. Each
  // covered row is a run of consecutive pixels; shifting a run by one changes
  // exactly its two end pixels. Rows j whose centre j + 0.5 lies in (8, 24)
  // are covered: j = 8..23, 16 rows, so 32 pixels differ, each by |ΔA| = 1.
  const Frame ref = disc(32, 32, 16.0, 16.0, 8.0), img = disc(32, 32, 17.0, 16.0, 8.0);
  int xor_pixels = 0;
  for (size_t k = 0; k < ref.depth.size(); ++k) xor_pixels += pixel_hit(ref, k) != pixel_hit(img, k);
  ASSERT_EQ(xor_pixels, 32);
  Metrics m = compare(img, ref);
  EXPECT_EQ(m.coverage_error, 32.0 / 1024.0);  // exact: a sum of ones over a power of two
  // Left ends of the reference's runs are missed; right ends of the image's
  // runs lie next to a reference hit: fattening, not false hits.
  EXPECT_EQ(m.missed, 16u);
  EXPECT_EQ(m.fattened, 16u);
  EXPECT_EQ(m.false_hits, 0u);
  EXPECT_EQ(temporal_instability(img, ref), 32.0 / 1024.0);
}

TEST(Metrics, MissedAndFalseHitsAroundTheOnePixelExemption) {
  Frame ref = blank(16, 16), img = blank(16, 16);
  set(ref, 10, 10, 1.0f);
  set(img, 10, 10, 1.0f);  // matched
  set(img, 11, 11, 1.0f);  // diagonal neighbour of a reference hit: fattened
  set(img, 12, 10, 1.0f);  // two pixels away: a false hit
  set(ref, 1, 1, 1.0f / 64.0f);  // one reference ray of 64 hit: still coverage > 0
  set(img, 0, 0, 1.0f);          // corner pixel next to it: fattened (neighbourhood clipped at the border)
  set(ref, 5, 5, 1.0f);          // the image reports nothing there: missed
  set(img, 15, 0, 0.25f);        // any coverage is a hit: far from everything, a false hit
  Metrics m = compare(img, ref);
  EXPECT_EQ(m.missed, 2u);  // (1, 1) and (5, 5)
  EXPECT_EQ(m.fattened, 2u);
  EXPECT_EQ(m.false_hits, 2u);
  EXPECT_EQ(m.reference_hits, 3u);
  EXPECT_EQ(m.method_hits, 5u);

  MetricsOptions wider;
  wider.fattening_radius = 2;
  Metrics w = compare(img, ref, wider);
  EXPECT_EQ(w.false_hits, 1u);  // only (15, 0) is beyond two pixels
  EXPECT_EQ(w.fattened, 3u);
}

TEST(Metrics, HitIsCoverageNotDepth) {
  // A finite Z without coverage is not a hit; it is counted as inconsistent.
  Frame ref = blank(4, 4), img = blank(4, 4);
  set(ref, 1, 1, 1.0f);
  set(img, 1, 1, 0.0f, 2.0f);  // A = 0, Z finite
  set(img, 2, 2, 1.0f, kInf);  // A = 1, Z = inf
  Metrics m = compare(img, ref);
  EXPECT_EQ(m.missed, 1u);
  EXPECT_EQ(m.z_inconsistent, 2u);
  EXPECT_EQ(m.method_hits, 1u);
  EXPECT_EQ(m.fattened, 1u);  // (2, 2) touches (1, 1)
}

TEST(Metrics, DepthAndNormalErrorsHaveKnownPercentiles) {
  // 100 full pixels in both, at shuffled places. Pixel number k = 1..100 has
  // Z_ref = 1024, Z = 1024 + k (relative error k/1024, exact in float) and N
  // turned by k/10 degrees. Nearest rank: the median is the 50th value, p99
  // the 99th.
  Frame ref = blank(20, 20), img = blank(20, 20);
  std::vector<int> place(400);
  for (int p = 0; p < 400; ++p) place[p] = p;
  std::shuffle(place.begin(), place.end(), std::mt19937(7));
  for (int k = 1; k <= 100; ++k) {
    const int p = place[k], i = p % 20, j = p / 20;
    const double a = k * 0.1 * M_PI / 180.0;
    set(ref, i, j, 1.0f, 1024.0f, {0, 0, 1});
    set(img, i, j, 1.0f, 1024.0f + k, {0, static_cast<float>(std::sin(a)), static_cast<float>(std::cos(a))});
  }
  // Pixels not full in both are outside the set, however wrong.
  set(ref, place[200] % 20, place[200] / 20, 1.0f, 1.0f);
  set(img, place[200] % 20, place[200] / 20, 0.5f, 1000.0f, {1, 0, 0});
  set(ref, place[201] % 20, place[201] / 20, 0.75f, 1.0f);
  set(img, place[201] % 20, place[201] / 20, 1.0f, 1000.0f, {1, 0, 0});
  Metrics m = compare(img, ref);
  EXPECT_EQ(m.full_both, 100u);
  EXPECT_EQ(m.depth_error_median, 50.0 / 1024.0);
  EXPECT_EQ(m.depth_error_p99, 99.0 / 1024.0);
  EXPECT_NEAR(m.normal_error_median_deg, 5.0, 1e-4);  // float normals: ~1e-5 degrees
  EXPECT_NEAR(m.normal_error_p99_deg, 9.9, 1e-4);
}

TEST(Metrics, InfiniteErrorsAndEmptySets) {
  Frame ref = blank(4, 4), img = blank(4, 4);
  set(ref, 0, 0, 1.0f, 2.0f);
  set(img, 0, 0, 1.0f, kNaN, {0, 0, 0});  // a full pixel with no depth and no normal
  Metrics m = compare(img, ref);
  EXPECT_EQ(m.full_both, 1u);
  EXPECT_EQ(m.depth_error_median, INFINITY);
  EXPECT_EQ(m.normal_error_p99_deg, 180.0);
  EXPECT_EQ(m.nan_pixels, 1u);  // NaN Z

  Metrics e = compare(blank(4, 4), blank(4, 4));
  EXPECT_EQ(e.full_both, 0u);
  EXPECT_TRUE(std::isnan(e.depth_error_median));
  EXPECT_TRUE(std::isnan(e.normal_error_p99_deg));
  const std::string j = to_json(e);
  EXPECT_NE(j.find("\"depth_error_median\": null"), std::string::npos) << j;
  EXPECT_NE(j.find("\"temporal_instability\": null"), std::string::npos) << j;
}

TEST(Metrics, CountsNanPixels) {
  Frame ref = blank(8, 1), img = blank(8, 1);
  auto px = [&](int i) { return static_cast<size_t>(i); };
  img.rgba[4 * px(0) + 0] = kNaN;  // R
  img.rgba[4 * px(1) + 1] = kInf;  // G infinite: also non-finite
  img.rgba[4 * px(2) + 3] = kNaN;  // A
  img.normal[3 * px(3) + 0] = kNaN;
  img.depth[px(4)] = kNaN;
  img.depth[px(5)] = kInf;                   // the miss value: fine
  img.rgba[4 * px(6) + 0] = -0.0f;           // fine
  img.rgba[4 * px(7) + 2] = kNaN;            // B, and
  img.normal[3 * px(7) + 2] = -kInf;         // N.Z in the same pixel: one pixel
  Metrics m = compare(img, ref);
  EXPECT_EQ(m.nan_pixels, 6u);  // pixels 0, 1, 2, 3, 4 and 7
  EXPECT_EQ(m.method_hits, 0u);      // NaN coverage is no hit
  EXPECT_EQ(m.coverage_error, 0.0);  // and counts as coverage 0, not as NaN
}

TEST(Metrics, TemporalInstabilityCountsHitStatusChanges) {
  Frame a = blank(10, 10), b = blank(10, 10);
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 3; ++j) {
      set(a, i, j, 1.0f);
      set(b, i, j, 1.0f);
    }
  set(b, 0, 0, 0.0f);   // vanished
  set(b, 1, 0, 0.0f);   // vanished
  set(b, 2, 0, 0.5f);   // still a hit: a coverage change alone does not count
  set(b, 5, 5, 0.25f);  // appeared
  set(b, 6, 5, 1.0f);   // appeared
  EXPECT_DOUBLE_EQ(temporal_instability(a, b), 4.0 / 100.0);
  EXPECT_DOUBLE_EQ(temporal_instability(b, a), 4.0 / 100.0);
}

TEST(Metrics, DifferentSizesAreAUsageError) {
  try {
    compare(blank(4, 4), blank(4, 5));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Usage);
    EXPECT_NE(std::string(e.what()).find("4x5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(temporal_instability(blank(4, 4), blank(5, 4)), Error);
  Frame broken = blank(4, 4);
  broken.depth.pop_back();
  try {
    compare(broken, blank(4, 4));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Internal);
  }
}

TEST(Metrics, JsonAndCsvHoldTheSameFields) {
  Metrics m = compare(disc(16, 16, 8.5, 8, 4), disc(16, 16, 8, 8, 4));
  m.temporal_instability = 0.125;
  const std::string header = metrics_csv_header(), row = to_csv_row(m), json = to_json(m);
  auto count = [](const std::string& s, char c) { return std::count(s.begin(), s.end(), c); };
  EXPECT_EQ(count(header, ','), count(row, ','));
  EXPECT_EQ(header.rfind("width,height,pixels,", 0), 0u) << header;
  EXPECT_EQ(row.rfind("16,16,256,", 0), 0u) << row;
  // Every CSV column is a JSON key.
  std::stringstream ss(header);
  for (std::string col; std::getline(ss, col, ',');)
    EXPECT_NE(json.find("\"" + col + "\": "), std::string::npos) << col;
  EXPECT_NE(json.find("\"temporal_instability\": 0.125"), std::string::npos) << json;
  EXPECT_EQ(to_csv_row(Metrics{}).back(), ',');  // the last field, NaN, is empty
}

// --- the 0.01° rotation ----------------------------------------------------------

glm::dvec3 v3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

double angle_deg(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)) * 180.0 / M_PI;
}

TEST(RotateCamera, KeepsTheDistanceAndTurnsByTheAngle) {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/sphere.toml");  // eye off every axis
  s.camera.target = {0.1, -0.2, 0.3};
  for (double deg : {kTemporalRotationDeg, 1.0, 30.0, -7.5}) {
    Camera c = rotate_camera(s.camera, deg);
    const glm::dvec3 t = v3(s.camera.target), e0 = v3(s.camera.eye) - t, e1 = v3(c.eye) - t;
    EXPECT_NEAR(glm::length(e1), glm::length(e0), 1e-14 * glm::length(e0)) << deg;
    EXPECT_NEAR(angle_deg(e0, e1), std::fabs(deg), 1e-9) << deg;
    EXPECT_EQ(c.target, s.camera.target);
    // The camera's frame turns rigidly about u: u unchanged, f and r turned by deg.
    Scene s1 = s;
    s1.camera = c;
    CameraFrame f0 = make_camera(s), f1 = make_camera(s1);
    EXPECT_LT(glm::length(f1.u - f0.u), 1e-14) << deg;
    EXPECT_NEAR(angle_deg(f0.f, f1.f), std::fabs(deg), 1e-9) << deg;
    EXPECT_NEAR(angle_deg(f0.r, f1.r), std::fabs(deg), 1e-9) << deg;
    EXPECT_NEAR(glm::dot(f1.r, f0.u), 0.0, 1e-14) << "no roll";
  }
}

TEST(RotateCamera, IsRightHandedAboutUp) {
  Camera c;
  c.eye = {0, -3, 0};
  c.target = {0, 0, 0};
  c.up = {0, 0, 1};  // level view: u = z
  Camera r = rotate_camera(c, 90.0);
  EXPECT_NEAR(r.eye[0], 3.0, 1e-14);
  EXPECT_NEAR(r.eye[1], 0.0, 1e-14);
  EXPECT_NEAR(r.eye[2], 0.0, 1e-14);
}

// --- real renders ------------------------------------------------------------------

Scene sphere32() {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/sphere.toml");
  s.image.width = s.image.height = 32;
  return s;
}

TEST(MetricsOnRenders, ReferenceUnderTheSmallRotationIsNearlyStable) {
  Scene s = sphere32();
  Frame a = render_reference(s, {});
  Scene t = s;
  t.camera = rotate_camera(s.camera, kTemporalRotationDeg);
  Frame b = render_reference(t, {});
  // At 32 px over 33°, 0.01° moves the image by 0.01 px: a pixel's hit status
  // changes only where one of its 64 rays grazes the silhouette.
  const double inst = temporal_instability(a, b);
  EXPECT_TRUE(std::isfinite(inst));
  EXPECT_GE(inst, 0.0);
  EXPECT_LE(inst, 0.01);
  Metrics m = compare(b, a);
  EXPECT_LT(m.coverage_error, 1e-3);
  EXPECT_LE(m.missed + m.false_hits, 10u);
  EXPECT_EQ(m.false_hits, 0u);
  EXPECT_EQ(m.nan_pixels, 0u);
  EXPECT_GT(m.full_both, 200u);
  EXPECT_LT(m.depth_error_p99, 1e-3);
  RecordProperty("temporal_instability", std::to_string(inst));
}

// The conservative score on a hand-made reference: partly covered pixels
// (A_ref < 1, R the quarters their rays hit) and a full one.
TEST(Metrics, ConservativeScoreIsWhatCoveringTheHitRaysScores) {
  Frame ref = blank(4, 2);
  set(ref, 0, 0, 1.0f);
  set(ref, 1, 0, 0.25f);
  set(ref, 2, 0, 0.0625f);
  ref.rgba[4 * 1] = 0.5f;   // R: the 16 hit rays span two quarters
  ref.rgba[4 * 2] = 0.25f;  // R: the 4 in one quarter
  ref.rgba[4 * 0] = 1.0f;
  const double n = 8.0;      // pixels
  MetricsOptions one, four;
  four.samples_per_pixel = 4;
  Frame conservative1 = blank(4, 2);
  for (int i : {0, 1, 2}) set(conservative1, i, 0, 1.0f);
  Metrics m1 = compare(conservative1, ref, one);
  EXPECT_DOUBLE_EQ(m1.conservative_coverage_error, (0.75 + 0.9375) / n);
  EXPECT_DOUBLE_EQ(m1.coverage_error_ratio, 1.0);
  Frame fat = conservative1;
  set(fat, 3, 0, 1.0f);  // one pixel more
  EXPECT_DOUBLE_EQ(compare(fat, ref, one).coverage_error_ratio, (0.75 + 0.9375 + 1.0) / (0.75 + 0.9375));
  Frame conservative4 = blank(4, 2);
  set(conservative4, 0, 0, 1.0f);
  set(conservative4, 1, 0, 0.5f);
  set(conservative4, 2, 0, 0.25f);
  Metrics m4 = compare(conservative4, ref, four);
  EXPECT_DOUBLE_EQ(m4.conservative_coverage_error, (0.25 + 0.1875) / n);
  EXPECT_DOUBLE_EQ(m4.coverage_error_ratio, 1.0);
  // A method as tight as the rays themselves scores under 1; no reference partial pixel: no ratio.
  EXPECT_DOUBLE_EQ(compare(ref, ref, four).coverage_error_ratio, 0.0);
  Frame full = blank(4, 2);
  set(full, 0, 0, 1.0f);
  full.rgba[0] = 1.0f;
  EXPECT_TRUE(std::isnan(compare(full, full, one).coverage_error_ratio));
  MetricsOptions three;
  three.samples_per_pixel = 3;
  EXPECT_THROW(compare(ref, ref, three), Error);
}

// An interval method misses no ray's hit, at any sample's size, so it can do
// no better than an exactly conservative method: its ratio is at least 1 (a
// reference R wrongly large, or the score taken at the wrong samples per
// pixel, breaks it).
TEST(MetricsOnRenders, BeamIsNoTighterThanAnExactlyConservativeMethod) {
  Scene s = sphere32();
  for (int bpp : {1, 4}) {
    s.image.beams_per_pixel = bpp;
    Frame ref = render_reference(s, reference_options_for(s));
    Renderer renderer(test::device(), s);
    MetricsOptions o;
    o.samples_per_pixel = bpp;
    Metrics m = compare(renderer.render(s).frame, ref, o);
    EXPECT_EQ(m.missed, 0u) << "bpp " << bpp;
    EXPECT_GE(m.coverage_error_ratio, 1.0) << "bpp " << bpp << "\n" << to_json(m);
    EXPECT_LT(m.coverage_error_ratio, 4.0) << "bpp " << bpp << "\n" << to_json(m);
  }
  test::expect_no_validation();
}

TEST(MetricsOnRenders, BeamMissesNothingTheReferenceCovers) {
  Scene s = sphere32();
  for (int bpp : {1, 4}) {
    s.image.beams_per_pixel = bpp;
    Frame ref = render_reference(s, reference_options_for(s));  // depth along the render's own rays
    Renderer renderer(test::device(), s);  // --method beam, the default
    Frame img = renderer.render(s).frame;
    Metrics m = compare(img, ref);
    EXPECT_EQ(m.missed, 0u) << "bpp " << bpp << "\n" << to_json(m);
    EXPECT_EQ(m.nan_pixels, 0u) << "bpp " << bpp;
    EXPECT_EQ(m.z_inconsistent, 0u) << "bpp " << bpp;
    EXPECT_GT(m.full_both, 200u) << "bpp " << bpp;
    EXPECT_LT(m.depth_error_median, 1e-4) << "bpp " << bpp;
  }
  test::expect_no_validation();
}

}  // namespace
}  // namespace beamcast
