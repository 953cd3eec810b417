// A formula edit shows at once: the render worker builds the new surface's
// renderer in the background and meanwhile renders the new surface on the
// CPU (cpu/preview.h); the compiled renderer's frame then replaces it, and
// an edit during a build supersedes the one waiting. The factory here waits
// for the test to open a gate, so "before the compile ends" is a fact of the
// test, not a timing.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../device_fixture.h"
#include "cpu/reference.h"
#include "viewer/render_worker.h"
#include "worker_wait.h"

namespace beamcast::viewer {
namespace {

// A factory whose builds wait until opened; records what it was asked to build.
struct GatedFactory {
  std::mutex mu;
  std::condition_variable cv;
  bool open = false;
  std::vector<std::string> built;  // formulas, in order

  SurfaceEditor::Factory factory() {
    return [this](const Scene& s, const RenderOptions& o) {
      {
        std::unique_lock<std::mutex> lock(mu);
        built.push_back(s.formula);
        cv.wait(lock, [&] { return open; });
      }
      return std::make_unique<Renderer>(test::device(), s, o);
    };
  }
  void set(bool v) {
    {
      std::lock_guard<std::mutex> lock(mu);
      open = v;
    }
    cv.notify_all();
  }
  size_t started() {
    std::lock_guard<std::mutex> lock(mu);
    return built.size();
  }
};

RenderJob job_for(uint64_t generation, const std::string& formula) {
  RenderJob job;
  job.generation = generation;
  job.stage = Stage::Full;
  job.scene = default_scene();
  job.scene.formula = formula;
  job.scene.image.width = job.scene.image.height = 32;
  job.options.method = Method::Ray;  // one pipeline: the tests compile less
  return job;
}

// The next output of `formula` (for a job of `generation` or later); empty
// after wait_output's limit.
std::optional<RenderOutput> wait_for(RenderWorker& w, const std::string& formula, bool cpu_preview,
                                     uint64_t generation = 0) {
  for (;;) {
    std::optional<RenderOutput> out = test::wait_output(w);
    if (!out) return out;
    if (out->formula == formula && out->cpu_preview == cpu_preview && out->generation >= generation) return out;
  }
}

size_t covered(const Frame& f) {
  size_t n = 0;
  for (size_t i = 0; i < f.depth.size(); ++i) n += f.rgba[4 * i + 3] > 0.0f;
  return n;
}

const std::string kSurfaceA = "x^2 + y^2 + z^2 - 1", kSurfaceB = "x^2 + y^2 + z^2 - 0.25";

// Surface A compiled and shown (job 1), then B posted (job 2) with its
// compile held by the gate: B's first CPU preview, if it came.
std::optional<RenderOutput> a_shown_b_building(GatedFactory& gate, RenderWorker& worker) {
  gate.set(true);
  worker.post(job_for(1, kSurfaceA));
  if (!wait_for(worker, kSurfaceA, false)) return std::nullopt;
  gate.set(false);  // B's compile now waits for the test
  worker.post(job_for(2, kSurfaceB));
  return wait_for(worker, kSurfaceB, true);
}

TEST(BackgroundBuild, APreviewOfTheNewSurfaceComesBeforeItsCompileAndTheCompiledFrameReplacesIt) {
  GatedFactory gate;
  RenderWorker worker(test::device(), [] {}, 0, gate.factory());
  const std::string &a = kSurfaceA, &b = kSurfaceB;
  std::optional<RenderOutput> pre = a_shown_b_building(gate, worker);
  ASSERT_TRUE(pre.has_value());
  EXPECT_EQ(pre->generation, 2u);
  EXPECT_TRUE(worker.status().building);
  // b's build runs (its thread may reach the factory just after the preview
  // is out) and cannot have finished: the gate is shut.
  for (int i = 0; i < 1000 && gate.started() < 2; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(gate.started(), 2u);
  // The preview is of b, not a: it covers what b's reference covers at its size, and less than a.
  Scene sb = job_for(2, b).scene;
  sb.image.width = pre->frame.width;
  sb.image.height = pre->frame.height;
  const Frame ref = render_reference(sb, reference_options_for(sb));
  for (size_t i = 0; i < ref.depth.size(); ++i) {
    if (ref.rgba[4 * i + 3] > 0.0f) {
      ASSERT_GT(pre->frame.rgba[4 * i + 3], 0.0f) << "pixel " << i;
    }
  }
  Scene sa = sb;
  sa.formula = a;
  EXPECT_LT(covered(pre->frame), covered(render_reference(sa, reference_options_for(sa))));

  gate.set(true);
  std::optional<RenderOutput> full = wait_for(worker, b, false);
  ASSERT_TRUE(full.has_value());
  EXPECT_EQ(full->generation, 2u);
  EXPECT_EQ(full->frame.width, 32);
  EXPECT_FALSE(worker.status().building);
  EXPECT_EQ(worker.status().formula, b);
  test::expect_no_validation();
}

TEST(BackgroundBuild, AnEditDuringABuildSupersedesTheOneWaiting) {
  GatedFactory gate;
  RenderWorker worker(test::device(), [] {}, 0, gate.factory());
  const std::string b = "x^2 + y^2 + z^2 - 0.5", c = "x^2 + y^2 - 0.5", d = "x^2 + z^2 - 0.5";
  worker.post(job_for(1, b));  // nothing compiled yet: its preview first
  ASSERT_TRUE(wait_for(worker, b, true).has_value());
  worker.post(job_for(2, c));
  ASSERT_TRUE(wait_for(worker, c, true).has_value());  // c waits behind b's build
  worker.post(job_for(3, d));
  std::optional<RenderOutput> pd = wait_for(worker, d, true, 3);  // d replaces c
  ASSERT_TRUE(pd.has_value());
  EXPECT_EQ(pd->generation, 3u);
  gate.set(true);
  std::optional<RenderOutput> full = wait_for(worker, d, false);
  ASSERT_TRUE(full.has_value());
  EXPECT_EQ(full->generation, 3u);
  // b was built (a build cannot stop), then d; c never was.
  std::lock_guard<std::mutex> lock(gate.mu);
  EXPECT_EQ(gate.built, (std::vector<std::string>{b, d}));
  test::expect_no_validation();
}

// A typo while the last good edit builds: the error shows, the preview stays
// that edit's, and its build still becomes current when it lands (as a
// synchronous build would have left it).
TEST(BackgroundBuild, ATypoDuringABuildKeepsTheBuildingSurface) {
  GatedFactory gate;
  RenderWorker worker(test::device(), [] {}, 0, gate.factory());
  const std::string& b = kSurfaceB;
  ASSERT_TRUE(a_shown_b_building(gate, worker).has_value());
  worker.post(job_for(3, "x^2 + y^2 + z^2 - 0.25 +"));
  std::optional<RenderOutput> pre = wait_for(worker, b, true, 3);
  ASSERT_TRUE(pre.has_value());
  EXPECT_EQ(pre->generation, 3u);
  ASSERT_TRUE(worker.status().error.has_value());
  EXPECT_EQ(worker.status().error->kind, ErrorKind::Parse);
  gate.set(true);
  std::optional<RenderOutput> full = wait_for(worker, b, false);
  ASSERT_TRUE(full.has_value());
  EXPECT_EQ(full->generation, 3u);
  EXPECT_EQ(worker.status().formula, b);
  test::expect_no_validation();
}

TEST(BackgroundBuild, AFormulaErrorIsReportedAtOnceWithoutABuild) {
  GatedFactory gate;
  gate.set(true);
  RenderWorker worker(test::device(), [] {}, 0, gate.factory());
  worker.post(job_for(1, "x^2 + y^2 + z^2 - 1"));
  ASSERT_TRUE(wait_for(worker, "x^2 + y^2 + z^2 - 1", false).has_value());
  worker.post(job_for(2, "x^2 + (y"));
  std::optional<RenderOutput> out = test::wait_full_output(worker);
  ASSERT_TRUE(out.has_value());
  EXPECT_EQ(out->generation, 2u);
  EXPECT_EQ(out->formula, "x^2 + y^2 + z^2 - 1");
  ASSERT_TRUE(worker.status().error.has_value());
  EXPECT_EQ(worker.status().error->kind, ErrorKind::Parse);
  EXPECT_EQ(gate.started(), 1u);
}

}  // namespace
}  // namespace beamcast::viewer
