// The CPU reference's supporting parts: depth along a method's own rays
// (ReferenceOptions::depth_rays_per_side), the on-disk cache keyed by
// everything that determines the frame (engine/cpu/reference_cache.h; hits,
// misses, damaged entries of every kind, stale files, atomic writes), and the
// terminal progress bar (engine/util/progress.h).
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "cpu/reference_cache.h"
#include "util/atomic_file.h"
#include "util/cache.h"
#include "util/progress.h"

namespace beamcast {
namespace {

namespace fs = std::filesystem;

Scene small_sphere() {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/sphere.toml");
  s.image.width = s.image.height = 12;
  return s;
}

ReferenceOptions quick() {
  ReferenceOptions o;
  o.rays_per_side = 2;  // 4 rays per pixel keeps each render at a few ms
  return o;
}

void expect_same_frame(const Frame& a, const Frame& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  auto bits = [](const std::vector<float>& v) {
    std::vector<uint32_t> out;
    for (float x : v) out.push_back(std::bit_cast<uint32_t>(x));
    return out;
  };
  EXPECT_EQ(bits(a.rgba), bits(b.rgba));
  EXPECT_EQ(bits(a.depth), bits(b.depth));
  EXPECT_EQ(bits(a.normal), bits(b.normal));
}

// A fresh cache root per test, removed afterwards.
class ReferenceCache : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::path(BC_BINARY_DIR) / "test-out" / "reference-cache" /
            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  std::vector<fs::path> files() const {
    std::vector<fs::path> out;
    if (fs::exists(root_ / "reference"))
      for (const auto& e : fs::directory_iterator(root_ / "reference")) out.push_back(e.path());
    return out;
  }
  fs::path root_;
};

TEST(ReferenceDepthRays, DepthFollowsTheMethodsRaysAndCoverageTheDenseOnes) {
  Scene s = small_sphere();
  ReferenceOptions centre = quick();
  centre.depth_rays_per_side = 1;
  ReferenceOptions one;
  one.rays_per_side = 1;
  const Frame f = render_reference(s, centre), dense = render_reference(s, quick()), c = render_reference(s, one);
  int checked = 0;
  for (size_t k = 0; k < f.depth.size(); ++k) {
    EXPECT_EQ(f.rgba[4 * k + 3], dense.rgba[4 * k + 3]) << k;   // coverage from the 2x2 rays
    EXPECT_EQ(std::isfinite(f.depth[k]), f.rgba[4 * k + 3] > 0.0f) << k;  // Z finite exactly where covered
    if (!std::isfinite(c.depth[k]) || !(f.rgba[4 * k + 3] > 0.0f)) continue;
    EXPECT_EQ(f.depth[k], c.depth[k]) << k;  // the centre ray's depth where it hits
    for (int a = 0; a < 3; ++a) EXPECT_EQ(f.normal[3 * k + a], c.normal[3 * k + a]) << k;
    ++checked;
  }
  EXPECT_GT(checked, 20);
  EXPECT_EQ(reference_options_for(s).depth_rays_per_side, 1);
  s.image.beams_per_pixel = 4;
  EXPECT_EQ(reference_options_for(s).depth_rays_per_side, 2);
}

TEST(ReferenceCacheKey, HoldsWhatDeterminesTheFrameAndNothingElse) {
  const Scene s = small_sphere();
  const ReferenceOptions o = quick();
  const std::string base = reference_cache_key(s, o);
  auto differs = [&](auto change) {
    Scene t = s;
    ReferenceOptions p = o;
    change(t, p);
    return reference_cache_key(t, p) != base;
  };
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.formula += " + 0"; }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.params["R"] = 1.0; }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.bounds[3] = std::nextafter(t.bounds[3], 9.0); }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.camera.eye[0] += 1e-15; }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.camera.target[2] = 0.5; }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.camera.up = {0, 1, 0}; }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.camera.fovy_deg = 34.0; }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.camera.projection = Projection::Orthographic; }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.camera.near = 0.1; }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.image.width = 13; }));
  EXPECT_TRUE(differs([](Scene& t, ReferenceOptions&) { t.image.height = 13; }));
  EXPECT_TRUE(differs([](Scene&, ReferenceOptions& p) { p.rays_per_side = 3; }));
  EXPECT_TRUE(differs([](Scene&, ReferenceOptions& p) { p.depth_tol *= 2.0; }));
  EXPECT_TRUE(differs([](Scene&, ReferenceOptions& p) { p.budget += 1; }));
  EXPECT_TRUE(differs([](Scene&, ReferenceOptions& p) { p.depth_rays_per_side = 2; }));
  EXPECT_FALSE(differs([](Scene& t, ReferenceOptions&) { t.image.beams_per_pixel = 4; }));
  EXPECT_FALSE(differs([](Scene& t, ReferenceOptions&) { t.shading.color = {1, 0, 0}; }));
  EXPECT_FALSE(differs([](Scene& t, ReferenceOptions&) { t.source = "elsewhere.toml"; }));
  EXPECT_FALSE(differs([](Scene&, ReferenceOptions& p) { p.threads = 1; }));
  EXPECT_NE(base.find("v" + std::to_string(kReferenceCacheVersion)), std::string::npos) << base;
  // The formula is length-prefixed: no formula can pose as another field.
  Scene a = s, b = s;
  a.formula = "x";
  b.formula = "x param R=1";
  EXPECT_NE(reference_cache_key(a, o), reference_cache_key(b, o));
}

TEST_F(ReferenceCache, SecondCallReadsTheFirstCallsFrame) {
  const Scene s = small_sphere();
  bool hit = true;
  int progress_calls = 0;
  const Frame a = cached_reference(s, quick(), root_.string(), [&](double) { ++progress_calls; }, &hit);
  EXPECT_FALSE(hit);
  EXPECT_GT(progress_calls, 0);
  ASSERT_EQ(files().size(), 1u);  // no temporary left behind
  EXPECT_EQ(files()[0].extension(), ".entry");
  EXPECT_EQ(files()[0].string(), reference_cache_path(root_.string(), s, quick()));
  progress_calls = 0;
  const Frame b = cached_reference(s, quick(), root_.string(), [&](double) { ++progress_calls; }, &hit);
  EXPECT_TRUE(hit);
  EXPECT_EQ(progress_calls, 0);
  expect_same_frame(a, b);
  expect_same_frame(a, render_reference(s, quick()));
}

TEST_F(ReferenceCache, AnEmptyRootMeansNoCache) {
  bool hit = true;
  cached_reference(small_sphere(), quick(), "", {}, &hit);
  EXPECT_FALSE(hit);
  EXPECT_TRUE(files().empty());
}

TEST_F(ReferenceCache, CorruptOrTruncatedFilesAreRecomputedAndReplaced) {
  const Scene s = small_sphere();
  const Frame good = cached_reference(s, quick(), root_.string());
  const fs::path path = reference_cache_path(root_.string(), s, quick());
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  ASSERT_GT(bytes.size(), 200u);
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x04);  // a pixel's bit
  const std::vector<std::string> damaged = {
      "not an image at all",
      bytes.substr(0, bytes.size() / 2),  // truncated mid-pixels
      bytes.substr(0, 40),                // truncated in the header
      bytes.substr(0, bytes.size() - 8),  // only the checksum missing
      flipped,
      bytes + "trailing",
      "",
  };
  // And things that are not files: each must be read as a miss and replaced.
  const size_t kFolder = damaged.size(), kPipe = damaged.size() + 1;
  for (size_t d = 0; d <= kPipe; ++d) {
    if (d == kFolder || d == kPipe) {
      fs::remove_all(path);
      if (d == kFolder) fs::create_directories(path / "inside");
      else ASSERT_EQ(::mkfifo(path.c_str(), 0644), 0);
    } else {
      std::ofstream(path, std::ios::binary | std::ios::trunc) << damaged[d];
    }
    bool hit = true;
    const Frame f = cached_reference(s, quick(), root_.string(), {}, &hit);
    EXPECT_FALSE(hit) << "damage " << d;
    expect_same_frame(f, good);
    // Replaced by a good file: the next call reads it.
    cached_reference(s, quick(), root_.string(), {}, &hit);
    EXPECT_TRUE(hit) << "damage " << d;
    EXPECT_EQ(files().size(), 1u) << "damage " << d;
  }
}

TEST_F(ReferenceCache, AFailedWriteReturnsTheFrameAndKeepsTheOldEntry) {
  const Scene s = small_sphere();
  const Frame good = cached_reference(s, quick(), root_.string());
  const fs::path path = reference_cache_path(root_.string(), s, quick());
  std::ofstream(path, std::ios::binary | std::ios::trunc) << "damaged";
  set_write_limit_for_testing(64);  // a full disk: the entry cannot be rewritten
  bool hit = true;
  const Frame f = cached_reference(s, quick(), root_.string(), {}, &hit);
  set_write_limit_for_testing(-1);
  EXPECT_FALSE(hit);
  expect_same_frame(f, good);
  ASSERT_EQ(files().size(), 1u);  // no temporary left behind
  std::ifstream in(path, std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "damaged");
}

TEST_F(ReferenceCache, AFileMadeForAnotherKeyIsNotUsed) {
  // Simulate a hash collision or a stale entry: another scene's frame stored
  // under this scene's file name.
  const Scene s = small_sphere();
  Scene other = s;
  other.formula = "x^2 + y^2 + z^2 - 0.5";
  cached_reference(other, quick(), root_.string());
  const fs::path mine = reference_cache_path(root_.string(), s, quick());
  fs::rename(reference_cache_path(root_.string(), other, quick()), mine);
  bool hit = true;
  const Frame f = cached_reference(s, quick(), root_.string(), {}, &hit);
  EXPECT_FALSE(hit);
  expect_same_frame(f, render_reference(s, quick()));
}

TEST(CacheDir, FollowsTheEnvironment) {
  const char* old = std::getenv("BEAMCAST_CACHE_DIR");
  const std::string saved = old ? old : "";
  const fs::path d = fs::path(BC_BINARY_DIR) / "test-out" / "cache-dir-env";
  setenv("BEAMCAST_CACHE_DIR", d.c_str(), 1);
  EXPECT_EQ(cache_dir(), d.string());
  EXPECT_TRUE(fs::is_directory(d));
  if (old) setenv("BEAMCAST_CACHE_DIR", saved.c_str(), 1);
  else unsetenv("BEAMCAST_CACHE_DIR");
  EXPECT_EQ(hex64(0x0123456789abcdefull), "0123456789abcdef");
  EXPECT_EQ(fnv1a("", 0), 0xcbf29ce484222325ull);  // the FNV-1a offset basis
  EXPECT_EQ(fnv1a("a", 1), 0xaf63dc4c8601ec8cull);  // published FNV-1a 64 test vector
}

// --- progress bar ---------------------------------------------------------------

TEST(Progress, FormatsTheLine) {
  EXPECT_EQ(format_progress("", 0.42, 3.14, 10), "[####......] 42% 3.1 s");
  EXPECT_EQ(format_progress("reference", 1.0, 12.0, 4), "reference [####] 100% 12.0 s");
  EXPECT_EQ(format_progress("", 0.999, 0.0, 10), "[#########.] 99% 0.0 s");  // 100% only when done
  EXPECT_EQ(format_progress("", -1.0, 0.0, 4), "[....] 0% 0.0 s");
  EXPECT_EQ(format_progress("", NAN, 0.0, 4), "[....] 0% 0.0 s");
  EXPECT_EQ(format_progress("", 7.0, 0.0, 4), "[####] 100% 0.0 s");
}

std::string contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  for (int c; (c = std::fgetc(f)) != EOF;) s += static_cast<char>(c);
  return s;
}

TEST(Progress, DrawsNothingOnAFileThatIsNotATerminal) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressBar bar("x", f);
    EXPECT_FALSE(bar.enabled());
    bar.update(0.5);
    bar.update(1.0);
  }
  EXPECT_EQ(contents(f), "");
  std::fclose(f);
}

TEST(Progress, ThreadSafeRateLimitedAndEndsAtTheLastFraction) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  {
    ProgressBar bar("work", f, /*force=*/true);
    constexpr int kThreads = 4, kSteps = 20000;
    std::vector<std::thread> pool;
    for (int t = 0; t < kThreads; ++t)
      pool.emplace_back([&, t] {
        for (int i = 1; i <= kSteps; ++i) bar.update((static_cast<double>(i) * kThreads + t - kThreads + 1) /
                                                      (static_cast<double>(kSteps) * kThreads));
      });
    for (auto& th : pool) th.join();
    bar.update(1.0);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string out = contents(f);
  std::fclose(f);
  const long draws = std::count(out.begin(), out.end(), '\r');
  // The first update draws, then at most one per kMinRedrawSeconds, then finish().
  EXPECT_GE(draws, 2);
  EXPECT_LE(draws, 2 + static_cast<long>(s / kMinRedrawSeconds) + 1) << out;
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out.back(), '\n');
  const size_t last = out.rfind('\r');
  EXPECT_EQ(out.substr(last).rfind("\rwork [" + std::string(kProgressBarWidth, '#') + "] 100% ", 0), 0u) << out;
}

}  // namespace
}  // namespace beamcast
