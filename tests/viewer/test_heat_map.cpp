// The viewer's work heat map (`H`, viewer/heat_map.h): the colour mapping is
// monotonic in the work and total (zeros, negatives, NaN, infinity), and the
// heat image of a real beam-cast render is brighter where the caster works
// hardest, on the silhouette, than on the background far from the surface.
// Also: quality knobs and the work map reach the current renderer through
// Renderer::set_options, with no rebuild, and the render worker returns a
// heat image for the beam method only.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "../device_fixture.h"
#include "scene/scene.h"
#include "viewer/heat_map.h"
#include "viewer/render_worker.h"
#include "worker_wait.h"
#include "viewer/surface_editor.h"

namespace beamcast::viewer {
namespace {

// Relative luminance of an sRGB-encoded colour (Rec. 709 weights, decoded).
double luminance(const uint8_t* c) {
  auto dec = [](uint8_t v) {
    double x = v / 255.0;
    return x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4);
  };
  return 0.2126 * dec(c[0]) + 0.7152 * dec(c[1]) + 0.0722 * dec(c[2]);
}
double luminance(const std::array<uint8_t, 3>& c) { return luminance(c.data()); }

// Within a ramp segment the channels may step in opposite directions (blue
// down one 8-bit step before red rounds up): luminance may then dip by that
// step, well under what an eye sees (the 2% steps below are strict).
constexpr double kQuantumDip = 3e-3;  // one 8-bit step of red near white: ~2.6e-3

TEST(HeatMap, RampIsMonotonicInLuminanceFromBlackToPale) {
  for (size_t i = 1; i < kHeatRamp.size(); ++i)
    EXPECT_GT(luminance(kHeatRamp[i]), luminance(kHeatRamp[i - 1])) << "stop " << i;
  double prev = -1.0;
  for (int i = 0; i <= 1000; ++i) {
    double y = luminance(heat_colour(i / 1000.0f));
    EXPECT_GE(y, prev - kQuantumDip) << "t = " << i / 1000.0;
    prev = y;
  }
  // Strictly brighter at every 2% step.
  for (int i = 1; i <= 50; ++i)
    EXPECT_GT(luminance(heat_colour(i / 50.0f)), luminance(heat_colour((i - 1) / 50.0f))) << i;
  EXPECT_LT(luminance(heat_colour(0.0f)), 0.01);
  EXPECT_GT(luminance(heat_colour(1.0f)), 0.8);
  // Out of range and NaN are clamped, not garbage.
  EXPECT_EQ(heat_colour(-3.0f), heat_colour(0.0f));
  EXPECT_EQ(heat_colour(7.0f), heat_colour(1.0f));
  EXPECT_EQ(heat_colour(std::numeric_limits<float>::quiet_NaN()), heat_colour(0.0f));
}

TEST(HeatMap, LogScaleIsMonotonicAndHandlesZerosAndNaN) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  std::vector<float> work{0.0f, 0.05f, 0.5f, 5.0f, 50.0f, 500.0f, nan, -1.0f, inf};
  HeatRange r = heat_range(work);
  EXPECT_FLOAT_EQ(r.lo, 0.05f);  // NaN, negatives, zeros and infinity ignored
  EXPECT_FLOAT_EQ(r.hi, 500.0f);
  // Equal steps on the log scale: 4 decades in 4 equal steps.
  EXPECT_FLOAT_EQ(heat_position(0.05f, r), 0.0f);
  EXPECT_NEAR(heat_position(0.5f, r), 0.25f, 1e-6);
  EXPECT_NEAR(heat_position(50.0f, r), 0.75f, 1e-6);
  EXPECT_FLOAT_EQ(heat_position(500.0f, r), 1.0f);
  EXPECT_EQ(heat_position(0.0f, r), 0.0f);
  EXPECT_EQ(heat_position(nan, r), 0.0f);
  EXPECT_EQ(heat_position(-1.0f, r), 0.0f);
  EXPECT_EQ(heat_position(inf, r), 1.0f);
  // Non-decreasing over a fine sweep, the colour's luminance too.
  float prev_t = -1.0f;
  double prev_y = -1.0;
  for (int i = 0; i <= 2000; ++i) {
    float v = 1e-3f * std::pow(10.0f, i * 7.0f / 2000.0f);  // 1e-3 .. 1e4
    float t = heat_position(v, r);
    double y = luminance(heat_colour(t));
    EXPECT_GE(t, prev_t) << v;
    EXPECT_GE(y, prev_y - kQuantumDip) << v;
    prev_t = t;
    prev_y = y;
  }
  // The image: zeros and NaN are black, the maximum is the top colour.
  HeatImage h = heat_image(work);
  ASSERT_EQ(h.rgba8.size(), 4 * work.size());
  EXPECT_EQ(h.rgba8[3], 255);
  EXPECT_LT(luminance(&h.rgba8[4 * 0]), 0.01);
  EXPECT_LT(luminance(&h.rgba8[4 * 6]), 0.01);
  EXPECT_GT(luminance(&h.rgba8[4 * 5]), 0.8);
  EXPECT_FLOAT_EQ(h.min, -1.0f);
  EXPECT_FLOAT_EQ(h.max, 500.0f);
  // Degenerate images: all zero, empty, flat.
  EXPECT_TRUE(heat_range(std::vector<float>(10, 0.0f)).empty());
  EXPECT_TRUE(heat_image({}).rgba8.empty());
  HeatRange flat = heat_range(std::vector<float>(4, 3.0f));
  EXPECT_EQ(heat_position(3.0f, flat), 1.0f);
  // A vanishing share does not stretch the scale past kHeatDecades.
  HeatRange wide = heat_range({1e-9f, 100.0f});
  EXPECT_NEAR(wide.lo, 100.0f * std::pow(10.0f, -kHeatDecades), 1e-6);
}

Scene small_torus() {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/torus.toml");
  s.image.width = 64;
  s.image.height = 48;
  s.image.beams_per_pixel = 1;
  return s;
}

TEST(HeatMap, TorusIsHotterOnItsSilhouetteThanOnFarBackground) {
  Scene s = small_torus();
  RenderOptions o = render_options(s);
  o.method = Method::Beam;
  o.work_map = true;
  Renderer r(test::device(), s, o);
  RenderResult res = r.render(s);
  const int W = s.image.width, H = s.image.height;
  ASSERT_EQ(res.work_interval.size(), static_cast<size_t>(W) * H);
  HeatImage h = heat_image(res.work_interval);
  ASSERT_FALSE(h.range.empty());

  auto hit = [&](int x, int y) { return std::isfinite(res.frame.depth[static_cast<size_t>(y) * W + x]); };
  // Silhouette: a pixel whose hit differs from a 4-neighbour's. Far
  // background: no hit within 6 pixels (Chebyshev distance).
  double sil = 0.0, far = 0.0;
  int n_sil = 0, n_far = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      double lum = luminance(&h.rgba8[4 * (static_cast<size_t>(y) * W + x)]);
      bool edge = false;
      const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        int u = x + dx[k], v = y + dy[k];
        if (u >= 0 && v >= 0 && u < W && v < H && hit(u, v) != hit(x, y)) edge = true;
      }
      bool near = false;
      for (int v = std::max(0, y - 6); v <= std::min(H - 1, y + 6) && !near; ++v)
        for (int u = std::max(0, x - 6); u <= std::min(W - 1, x + 6) && !near; ++u) near = hit(u, v);
      if (edge) {
        sil += lum;
        ++n_sil;
      } else if (!near) {
        far += lum;
        ++n_far;
      }
    }
  ASSERT_GT(n_sil, 50);
  ASSERT_GT(n_far, 50);
  sil /= n_sil;
  far /= n_far;
  EXPECT_GT(sil, 2.0 * far + 0.05) << "silhouette " << sil << " (" << n_sil << " px), far background " << far << " ("
                                   << n_far << " px)";
  test::expect_no_validation();
}

TEST(HeatMap, KnobsAndWorkMapReachTheRendererWithoutARebuild) {
  int built = 0;
  SurfaceEditor ed([&](const Scene& s, const RenderOptions& o) {
    ++built;
    return std::make_unique<Renderer>(test::device(), s, o);
  });
  Scene s = small_torus();
  RenderOptions o = render_options(s);
  o.method = Method::Beam;
  ASSERT_TRUE(ed.apply(s, o));
  EXPECT_TRUE(ed.render(s).work_interval.empty());
  o.work_map = true;
  o.beam.precision = 2.0f;
  ASSERT_TRUE(ed.apply(s, o));
  EXPECT_EQ(built, 1);
  EXPECT_EQ(ed.knob_changes(), 1u);
  EXPECT_EQ(ed.renderer().options().beam.precision, 2.0f);
  EXPECT_EQ(ed.render(s).work_interval.size(), 64u * 48u);
  // Nor does a parameter: its value lives in the parameter buffer.
  s.params["r"] = 0.3;
  ASSERT_TRUE(ed.apply(s, o));
  EXPECT_EQ(built, 1);
  EXPECT_EQ(ed.param_changes(), 1u);
  EXPECT_EQ(ed.render(s).work_interval.size(), 64u * 48u);
  test::expect_no_validation();
}

TEST(HeatMap, RenderWorkerReturnsAHeatImageForTheBeamMethodOnly) {
  RenderWorker worker(test::device(), [] {});
  auto wait_output = [&] { return test::wait_full_output(worker); };
  RenderJob job;
  job.generation = 1;
  job.scene = small_torus();
  job.options = render_options(job.scene);
  job.options.method = Method::Beam;
  job.options.work_map = true;
  worker.post(job);
  auto beam = wait_output();
  ASSERT_TRUE(beam.has_value());
  ASSERT_TRUE(beam->heat.has_value());
  EXPECT_EQ(beam->heat->rgba8.size(), beam->rgba8.size());
  EXPECT_GT(beam->heat->max, 0.0f);
  EXPECT_NE(beam->heat->rgba8, beam->rgba8);

  job.generation = 2;
  job.options.method = Method::Ray;
  worker.post(job);
  auto ray = wait_output();
  ASSERT_TRUE(ray.has_value());
  EXPECT_FALSE(ray->heat.has_value());  // the ray method records no per-pixel work
  test::expect_no_validation();
}

}  // namespace
}  // namespace beamcast::viewer
