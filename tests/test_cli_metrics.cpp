// `beamcast reference` and `beamcast compare` as a user runs them: the built
// binary in a subprocess (tests/cli_fixture.h), in a temporary folder with
// BEAMCAST_CACHE_DIR pointing into it, exit codes checked (engine/util/error.h).
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_fixture.h"
#include "image/image_io.h"

namespace {

namespace fs = std::filesystem;
using beamcast::Frame;

const std::string kSphere = std::string(BC_SOURCE_DIR) + "/scenes/sphere.toml";

using beamcast::test::slurp;

bool contains(const std::string& hay, const std::string& needle) { return hay.find(needle) != std::string::npos; }

using Outcome = beamcast::test::CliOutcome;

class CliMetrics : public beamcast::test::TempDirTest {
 protected:
  CliMetrics() : TempDirTest("beamcast-cli-metrics") {}
  void SetUp() override {
    TempDirTest::SetUp();
    ASSERT_TRUE(fs::exists(beamcast::test::kBeamcastBinary)) << beamcast::test::kBeamcastBinary << " is not built";
  }

  // Runs `beamcast ARGS...` in the temporary folder; stdin is /dev/null and
  // stderr a file, so the progress bar must stay silent (not a terminal).
  Outcome run(std::vector<std::string> args) {
    return beamcast::test::run_beamcast(dir_, std::move(args), {{"BEAMCAST_CACHE_DIR", (dir_ / "cache").string()}});
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  size_t cached_files() const {
    size_t n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir_ / "cache" / "reference", ec)) n += e.path().extension() == ".entry";
    return n;
  }

};

// `beamcast ARGS...` in `dir` with its address space limited to `bytes`.
Outcome run_with_address_limit(const fs::path& dir, std::vector<std::string> args, rlim_t bytes) {
  return beamcast::test::run_beamcast(dir, std::move(args), {{"BEAMCAST_CACHE_DIR", (dir / "cache").string()}}, 120,
                                      bytes);
}

// A small, fast reference: the sphere scene at 16x16 with 2x2 rays per pixel.
std::vector<std::string> small_reference(const std::string& out) {
  return {"reference", kSphere, "--width", "16", "--height", "16", "--rays", "2", "-o", out};
}

TEST_F(CliMetrics, ReferenceWritesTheExrAndCachesIt) {
  Outcome a = run(small_reference("ref.exr"));
  ASSERT_EQ(a.code, 0) << a.describe();
  EXPECT_TRUE(contains(a.out, "wrote ref.exr (16x16, 2x2 rays per pixel), computed")) << a.describe();
  EXPECT_EQ(a.err, "") << "no progress bar when stderr is not a terminal";
  Frame f = beamcast::read_exr(path("ref.exr"));
  EXPECT_EQ(f.width, 16);
  EXPECT_EQ(f.height, 16);
  int hits = 0;
  for (size_t k = 0; k < f.depth.size(); ++k) hits += f.rgba[4 * k + 3] > 0.0f;
  EXPECT_GT(hits, 20);
  EXPECT_EQ(cached_files(), 1u);

  Outcome b = run(small_reference("again.exr"));
  ASSERT_EQ(b.code, 0) << b.describe();
  EXPECT_TRUE(contains(b.out, "from the cache")) << b.describe();
  EXPECT_EQ(slurp(path("again.exr")).size() > 0, true);

  Outcome c = run({"reference", kSphere, "--width", "16", "--height", "16", "--rays", "2", "--no-cache", "-o", "x.exr"});
  ASSERT_EQ(c.code, 0) << c.describe();
  EXPECT_TRUE(contains(c.out, "computed")) << c.describe();
  // Another size is another key.
  Outcome d = run({"reference", kSphere, "--width", "8", "--height", "16", "--rays", "2", "-o", "y.exr"});
  ASSERT_EQ(d.code, 0) << d.describe();
  EXPECT_TRUE(contains(d.out, "computed")) << d.describe();
  EXPECT_EQ(cached_files(), 2u);
}

TEST_F(CliMetrics, CompareAnImageWithItself) {
  ASSERT_EQ(run(small_reference("ref.exr")).code, 0);
  Outcome r = run({"compare", "ref.exr", "ref.exr", "--json", "out/m.json", "--csv", "m.csv", "--temporal", "ref.exr"});
  ASSERT_EQ(r.code, 0) << r.describe();
  EXPECT_TRUE(contains(r.out, "missed 0, false hits 0")) << r.describe();
  EXPECT_TRUE(contains(r.out, "temporal instability 0")) << r.describe();
  const std::string json = slurp(path("out/m.json"));
  for (const char* want : {"\"missed\": 0,", "\"false_hits\": 0,", "\"coverage_error\": 0,", "\"depth_error_p99\": 0,",
                           "\"nan_pixels\": 0,", "\"temporal_instability\": 0\n", "\"pixels\": 256,"})
    EXPECT_TRUE(contains(json, want)) << want << "\n" << json;
  const std::string csv = slurp(path("m.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 2) << csv;
  EXPECT_EQ(csv.rfind("width,height,pixels,", 0), 0u) << csv;
}

TEST_F(CliMetrics, Errors) {
  ASSERT_EQ(run(small_reference("ref.exr")).code, 0);
  ASSERT_EQ(run({"reference", kSphere, "--width", "8", "--height", "8", "--rays", "1", "-o", "small.exr"}).code, 0);
  Outcome one = run({"compare", "ref.exr"});
  EXPECT_EQ(one.code, 2) << one.describe();
  EXPECT_TRUE(contains(one.err, "two EXR files")) << one.describe();
  Outcome missing = run({"compare", "ref.exr", "nothing.exr"});
  EXPECT_EQ(missing.code, 5) << missing.describe();
  EXPECT_TRUE(contains(missing.err, "nothing.exr")) << missing.describe();
  Outcome sizes = run({"compare", "ref.exr", "small.exr"});
  EXPECT_EQ(sizes.code, 2) << sizes.describe();
  EXPECT_TRUE(contains(sizes.err, "different sizes")) << sizes.describe();
  Outcome rays = run({"reference", kSphere, "--rays", "0"});
  EXPECT_EQ(rays.code, 2) << rays.describe();
  EXPECT_TRUE(contains(rays.err, "--rays")) << rays.describe();
  Outcome formula = run({"reference", "--expr", "1 + * x", "--width", "4", "--height", "4"});
  EXPECT_EQ(formula.code, 3) << formula.describe();
  Outcome option = run({"compare", "a.exr", "b.exr", "--bogus", "1"});
  EXPECT_EQ(option.code, 2) << option.describe();
}

// A thread that cannot start (here: no address space for its stack) is an
// error with a message, not std::terminate.
TEST_F(CliMetrics, ThreadStartFailureIsAClearError) {
  const std::vector<std::string> args{"reference", kSphere, "--width", "16", "--height", "16", "--rays", "1",
                                      "--no-cache", "--threads", "256", "-o", "r.exr"};
  // One thread's stack is 8 MiB: 256 of them cannot fit in 1 GiB beside the
  // program's own mappings, while the program alone runs in it.
  Outcome one = run_with_address_limit(dir_, {"reference", kSphere, "--width", "16", "--height", "16", "--rays", "1",
                                              "--no-cache", "--threads", "1", "-o", "one.exr"},
                                       rlim_t{1} << 30);
  ASSERT_EQ(one.code, 0) << "the limit leaves too little for one thread\n" << one.describe();
  Outcome r = run_with_address_limit(dir_, args, rlim_t{1} << 30);
  EXPECT_EQ(r.code, 8) << r.describe();
  EXPECT_TRUE(contains(r.err, "could not start thread")) << r.describe();
  EXPECT_TRUE(contains(r.err, "fewer threads")) << r.describe();
  EXPECT_FALSE(fs::exists(dir_ / "r.exr"));
}

TEST_F(CliMetrics, BeamRenderAgainstTheReferenceMissesNothing) {
  Outcome render = run({"render", kSphere, "--width", "32", "--height", "32", "-o", "img.png", "--exr", "img.exr", "--validate"});
  ASSERT_EQ(render.code, 0) << render.describe();
  Outcome ref = run({"reference", kSphere, "--width", "32", "--height", "32", "-o", "ref.exr"});
  ASSERT_EQ(ref.code, 0) << ref.describe();
  Outcome cmp = run({"compare", "img.exr", "ref.exr", "--json", "m.json"});
  ASSERT_EQ(cmp.code, 0) << cmp.describe();
  const std::string json = slurp(path("m.json"));
  EXPECT_TRUE(contains(json, "\"missed\": 0,")) << json;
  EXPECT_TRUE(contains(json, "\"nan_pixels\": 0,")) << json;
  EXPECT_FALSE(contains(json, "\"full_both\": 0,")) << json;
}

}  // namespace
