// `beamcast bench --suite tiny` end to end (the sphere and the sub-pixel
// wire at 64^2, every method at its default): it writes the JSON, CSV,
// charts and report, and its metrics are right on cases with known answers,
// recomputed here from the images it saved (--save-images):
//   - a render compared with itself has zero error;
//   - the reference shifted by one pixel has the coverage error counted by
//     hand;
//   - the CSV's numbers are those of compare() on the saved images;
//   - point sampling misses the sub-pixel wire, the beam caster misses
//     nothing on either scene.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "cli_fixture.h"
#include "image/image_io.h"
#include "metrics/metrics.h"

namespace beamcast {
namespace {

namespace fs = std::filesystem;
using test::read_csv;

// `f` moved right by one pixel; the first column is empty.
Frame shift_right(const Frame& f) {
  Frame g = f;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      size_t k = static_cast<size_t>(y) * f.width + x;
      for (int c = 0; c < 4; ++c) g.rgba[4 * k + c] = x > 0 ? f.rgba[4 * (k - 1) + c] : 0.0f;
      g.depth[k] = x > 0 ? f.depth[k - 1] : INFINITY;
      for (int c = 0; c < 3; ++c) g.normal[3 * k + c] = x > 0 ? f.normal[3 * (k - 1) + c] : 0.0f;
    }
  return g;
}

class BenchTiny : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string tmpl = (fs::temp_directory_path() / "beamcast-bench-XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
    dir_ = tmpl;
    const std::string src = BC_SOURCE_DIR;
    outcome_ = test::run_beamcast(dir_,
                                  {"bench", "--suite", "tiny", "--scenes", src + "/scenes", "--out", "results",
                                   "--save-images", "images", "--frames", "1", "--charts", src + "/bench/charts.py"},
                                  {{"BEAMCAST_CACHE_DIR", (dir_ / "cache").string()}}, 600);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  static Frame image(const std::string& name) { return read_exr((dir_ / "images" / name).string()); }
  void results_charts_and_report();
  void metrics_have_the_known_answers();
  void point_sampling_misses_the_wire_and_the_beam_caster_nothing();

  static fs::path dir_;
  static test::CliOutcome outcome_;
};
fs::path BenchTiny::dir_;
test::CliOutcome BenchTiny::outcome_;

// One test, so that ctest (a process per test) runs the suite once.
TEST_F(BenchTiny, EndToEnd) {
  ASSERT_EQ(outcome_.code, 0) << outcome_.describe();
  results_charts_and_report();
  metrics_have_the_known_answers();
  point_sampling_misses_the_wire_and_the_beam_caster_nothing();
}

void BenchTiny::results_charts_and_report() {
  for (const char* f : {"tiny.json", "tiny.csv", "tiny_report.md", "tiny_pareto_sphere.png", "tiny_pareto_wire.svg",
                        "tiny_fps.png", "tiny_evals.png", "tiny_work_sphere.png"})
    EXPECT_TRUE(fs::exists(dir_ / "results" / f)) << f << "\n" << outcome_.describe();
  std::string js = test::slurp(dir_ / "results" / "tiny.json");
  for (const char* key : {"\"device\"", "\"driver\"", "\"commit\"", "\"date\"", "\"metrics\"", "\"missed\""})
    EXPECT_NE(js.find(key), std::string::npos) << key;
}

void BenchTiny::metrics_have_the_known_answers() {
  auto rows = read_csv(dir_ / "results" / "tiny.csv");
  ASSERT_EQ(rows.size(), 6u) << "2 scenes x 3 methods";
  int i = 0;
  for (const auto& r : rows) {
    const std::string base = r.at("scene") + "_64_bpp1_";
    Frame img = image(base + r.at("method") + "_" + std::to_string(i++ % 3) + ".exr");
    Frame ref = image(base + "ref.exr");
    // Itself: no error of any kind.
    Metrics self = compare(img, img);
    EXPECT_EQ(self.missed + self.false_hits + self.fattened + self.nan_pixels, 0u) << base;
    EXPECT_EQ(self.coverage_error, 0.0) << base;
    if (self.full_both > 0) {
      EXPECT_EQ(self.depth_error_p99, 0.0);
      EXPECT_EQ(self.normal_error_p99_deg, 0.0);
    }
    // The bench's numbers are compare()'s on what it saved.
    Metrics m = compare(img, ref);
    EXPECT_EQ(std::stoull(r.at("missed")), m.missed) << base << r.at("method");
    EXPECT_EQ(std::stoull(r.at("false_hits")), m.false_hits) << base << r.at("method");
    EXPECT_NEAR(std::stod(r.at("coverage_error")), m.coverage_error, 1e-6) << base << r.at("method");
    EXPECT_EQ(std::stoull(r.at("nan_pixels")), 0u) << base << r.at("method");
  }
  // The reference shifted by one pixel: the coverage error is the mean of
  // |A(x-1) - A(x)| (A = 0 left of the image), counted here by hand.
  Frame ref = image("sphere_64_bpp1_ref.exr");
  double sum = 0;
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x) {
      size_t k = static_cast<size_t>(y) * ref.width + x;
      float left = x > 0 ? ref.rgba[4 * (k - 1) + 3] : 0.0f;
      sum += std::fabs(left - ref.rgba[4 * k + 3]);
    }
  Metrics shifted = compare(shift_right(ref), ref);
  EXPECT_NEAR(shifted.coverage_error, sum / (ref.width * ref.height), 1e-12);
  EXPECT_GT(shifted.coverage_error, 0.0);
}

void BenchTiny::point_sampling_misses_the_wire_and_the_beam_caster_nothing() {
  std::map<std::string, uint64_t> missed, ref_hits;
  for (const auto& r : read_csv(dir_ / "results" / "tiny.csv")) {
    missed[r.at("scene") + "/" + r.at("method")] = std::stoull(r.at("missed"));
    ref_hits[r.at("scene")] = std::stoull(r.at("reference_hits"));
  }
  EXPECT_EQ(missed.at("sphere/beam"), 0u);
  EXPECT_EQ(missed.at("wire/beam"), 0u);
  ASSERT_GT(ref_hits.at("wire"), 0u);
  // The wire is 0.4 pixel wide here: a centre sample falls inside it in
  // fewer than half of its pixels.
  EXPECT_GT(missed.at("wire/sample"), ref_hits.at("wire") / 2);
}

// `bench --suite edit` refuses a size that is not an image side before any
// work (exit 2, naming the flag).
TEST(BenchEdit, BadSizeIsAUsageError) {
  std::string tmpl = (fs::temp_directory_path() / "beamcast-bench-edit-XXXXXX").string();
  ASSERT_NE(mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
  const fs::path dir = tmpl;
  for (const char* bad : {"0", "abc", "32,-1"}) {
    test::CliOutcome r = test::run_beamcast(
        dir, {"bench", "--suite", "edit", "--no-compile", "--scenes", std::string(BC_SOURCE_DIR) + "/scenes", "--sizes", bad});
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--sizes"), std::string::npos) << r.err;
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
}

}  // namespace
}  // namespace beamcast
