// The fuzz targets' inputs replayed in every build: each seed of
// fuzz/corpus/<target>/ and each crash the fuzzer found, kept in
// fuzz/regressions/<target>/, must be answered by a beamcast::Error or
// accepted, never a crash or another exception (fuzz/fuzz_targets.h). Under
// the sanitizer build this is where a regression shows as a sanitizer report.
// A crash in code whose fix is pending stays in fuzz/regressions/open/<target>/
// and is replayed only by the DISABLED_ test, so the suite stays green
// meanwhile; its fix moves it up a folder.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz/fuzz_targets.h"

namespace {

namespace fs = std::filesystem;

struct Target {
  const char* name;
  std::function<void(std::string_view)> run;
};

const Target kTargets[] = {
    {"formula", beamcast::fuzz::formula},
    {"vm", beamcast::fuzz::vm},
    {"scene", beamcast::fuzz::scene},
    {"command_line", beamcast::fuzz::command_line},
};

std::vector<fs::path> inputs(const fs::path& dir) {
  std::vector<fs::path> v;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file()) v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Replays every file of `sub` (corpus, regressions, regressions/open) of
// each target; returns how many.
int replay(const char* sub) {
  int n = 0;
  for (const Target& t : kTargets)
    for (const fs::path& p : inputs(fs::path(BC_SOURCE_DIR) / "fuzz" / sub / t.name)) {
      SCOPED_TRACE(p.string());
      EXPECT_NO_THROW(t.run(slurp(p))) << t.name << " on " << p;
      ++n;
    }
  return n;
}

}  // namespace

TEST(FuzzRegressions, SeedCorporaAreAnswered) { EXPECT_GE(replay("corpus"), 4 * 5); }

TEST(FuzzRegressions, CrashesFoundStayFixed) { replay("regressions"); }

// Crashes whose fix belongs to another part (see each file's target and the
// integrator's note): run with --gtest_also_run_disabled_tests.
TEST(FuzzRegressions, DISABLED_OpenCrashes) {
  int n = 0;
  for (const Target& t : kTargets) {
    for (const fs::path& p : inputs(fs::path(BC_SOURCE_DIR) / "fuzz/regressions/open" / t.name)) {
      SCOPED_TRACE(p.string());
      EXPECT_NO_THROW(t.run(slurp(p))) << t.name << " on " << p;
      ++n;
    }
  }
  EXPECT_GE(n, 0);
}
