// The pipelines a renderer builds: in parallel (vk::run_parallel runs each
// item once and reports the first failure), only those its frames use, the
// others when a frame first needs them, and a warm-up frame that leaves the
// frames themselves unchanged.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "device_fixture.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace {

using namespace beamcast;

TEST(RunParallel, EveryIndexOnceOnEveryThreadCount) {
  for (unsigned threads : {0u, 1u, 2u, 7u, 64u})
    for (size_t n : {size_t{0}, size_t{1}, size_t{5}, size_t{100}}) {
      std::vector<std::atomic<int>> hits(n);
      vk::run_parallel(n, [&](size_t i) { ++hits[i]; }, threads);
      for (size_t i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 1) << "n " << n << " threads " << threads << " i " << i;
    }
}

TEST(RunParallel, RethrowsTheFirstFailureByIndexAfterAllRan) {
  std::atomic<int> ran{0};
  try {
    vk::run_parallel(20, [&](size_t i) {
      ++ran;
      if (i == 13) throw std::runtime_error("thirteen");
      if (i == 4) throw std::runtime_error("four");
    }, 3);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "four");
  }
  EXPECT_EQ(ran.load(), 20);
}

Scene small_scene(int bpp) {
  Scene s = default_scene();  // the torus
  s.image.width = 48;
  s.image.height = 40;
  s.image.beams_per_pixel = bpp;
  return s;
}

void expect_same(const Frame& a, const Frame& b, const char* what) {
  ASSERT_EQ(a.width, b.width) << what;
  ASSERT_EQ(a.height, b.height) << what;
  EXPECT_EQ(a.rgba, b.rgba) << what;
  EXPECT_EQ(a.depth, b.depth) << what;
  EXPECT_EQ(a.normal, b.normal) << what;
}

// A renderer made for one sample count builds the other's pipelines when a
// frame first asks for them; the frame equals that of a renderer made for
// it, and the build shows in the stats' compile time.
TEST(Pipelines, AnotherSampleCountBuildsItsOwnOnFirstUse) {
  for (int made_for : {1, 4}) {
    const int other = made_for == 1 ? 4 : 1;
    Renderer lazy(test::device(), small_scene(made_for), render_options(small_scene(made_for)));
    Renderer direct(test::device(), small_scene(other), render_options(small_scene(other)));
    const RenderResult before = lazy.render(small_scene(made_for));
    const RenderResult r = lazy.render(small_scene(other));
    expect_same(r.frame, direct.render(small_scene(other)).frame, "lazy against direct");
    EXPECT_GT(r.stats.compile_ms, before.stats.compile_ms) << "the other count's pipelines were built already";
    // And back: nothing more to build, the same frame as before.
    const RenderResult again = lazy.render(small_scene(made_for));
    expect_same(again.frame, before.frame, "back to the first count");
    EXPECT_EQ(again.stats.compile_ms, r.stats.compile_ms);
  }
  test::expect_no_validation();
}

// The warm-up frame at construction leaves no trace in the frames: the
// first frame equals the next, for every method.
TEST(Pipelines, FirstFrameEqualsTheNext) {
  for (Method m : {Method::Beam, Method::Ray, Method::Sample, Method::Analytic}) {  // (the torus is a quartic)
    Scene s = small_scene(1);
    s.render.method = m;
    Renderer renderer(test::device(), s, render_options(s));
    const RenderResult first = renderer.render(s);
    EXPECT_GT(first.stats.warmup_ms, 0.0);
    expect_same(first.frame, renderer.render(s).frame, method_name(m));
  }
  test::expect_no_validation();
}

}  // namespace
