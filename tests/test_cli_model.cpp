// `--model` on render, eval and reference, and `[surface] model` in a scene
// file, run as a user would (tests/cli_fixture.h):
//  - CliModelUsage (no device; the sanitizer build runs them): the flag's
//    exclusions, a bad or missing tape's exit code and message, and
//    `eval --model --cpu` enclosing the tape read line by line.
//  - CliModel: render and reference of a model on the device.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "tests/cli_fixture.h"
#include "tests/tape_oracle.h"

namespace {

namespace fs = std::filesystem;
using beamcast::test::CliOutcome;

const std::string kModels = BC_SOURCE_DIR "/models/";

class CliModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(BC_BINARY_DIR) / "test-out" / "cli_model" / info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  CliOutcome run(std::vector<std::string> args) {
    return beamcast::test::run_beamcast(dir_, std::move(args), {{"BEAMCAST_CACHE_DIR", (dir_ / "cache").string()}});
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) {
    fs::create_directories((dir_ / name).parent_path());
    std::ofstream(dir_ / name) << text;
  }
  static void expect_error(const CliOutcome& r, int code, const std::vector<std::string>& says) {
    EXPECT_EQ(r.code, code) << r.describe();
    for (const std::string& s : says) EXPECT_NE(r.err.find(s), std::string::npos) << "no '" << s << "' in\n" << r.describe();
  }
  fs::path dir_;
};

using CliModelUsage = CliModelTest;
using CliModel = CliModelTest;

TEST_F(CliModelUsage, ExprAndModelAreExclusive) {
  const std::string q = kModels + "quarter.vm";
  expect_error(run({"render", "--expr", "x", "--model", q, "-o", path("a.png")}), 2, {"--expr", "--model"});
  expect_error(run({"reference", "--expr", "x", "--model", q}), 2, {"--expr", "--model"});
  expect_error(run({"eval", "--expr", "x", "--model", q, "--box", "0,1,0,1,0,1", "--cpu"}), 2,
               {"--expr", "--model"});
  expect_error(run({"eval", "--box", "0,1,0,1,0,1", "--cpu"}), 2, {"--expr", "--model"});
  expect_error(run({"render", "--model", "", "-o", path("a.png")}), 2, {"--model", "empty"});
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliModelUsage, ABadTapeIsASceneErrorNamingItsLine) {
  write("bad.vm", "_0 var-x\n_1 const 1.2.3\n_2 add _0 _1\n");
  expect_error(run({"eval", "--model", "bad.vm", "--box", "0,1,0,1,0,1", "--cpu"}), 4,
               {"bad.vm:2: malformed constant '1.2.3'"});
  expect_error(run({"render", "--model", "bad.vm", "-o", path("a.png")}), 4,
               {"--model: bad.vm:2: malformed constant"});
  expect_error(run({"reference", "--model", "bad.vm"}), 4, {"bad.vm:2:"});
  // In a scene file: the scene, the key, the tape and the line.
  write("scenes/s.toml", "[surface]\nmodel = \"../bad.vm\"\n");
  expect_error(run({"render", "scenes/s.toml", "-o", path("a.png")}), 4,
               {"scenes/s.toml: surface.model: bad.vm:2: malformed constant"});
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliModelUsage, AMissingTapeIsAnIoError) {
  expect_error(run({"eval", "--model", "none.vm", "--box", "0,1,0,1,0,1", "--cpu"}), 5, {"none.vm", "cannot open"});
  expect_error(run({"render", "--model", "none.vm", "-o", path("a.png")}), 5, {"--model: none.vm"});
}

TEST_F(CliModelUsage, EvalOnTheCpuEnclosesTheTape) {
  for (const char* name : {"quarter.vm", "hi.vm", "bear.vm"}) {
    SCOPED_TRACE(name);
    const beamcast::test::TapeOracle oracle(beamcast::test::read_text(kModels + name));
    const CliOutcome r = run({"eval", "--model", kModels + name, "--box", "-0.5,0.25,-0.25,0.5,0,0.125", "--cpu"});
    ASSERT_EQ(r.code, 0) << r.describe();
    double lo = 0, hi = 0;
    ASSERT_EQ(std::sscanf(r.out.c_str(), "[%lf, %lf]", &lo, &hi), 2) << r.describe();
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 200; ++i) {
      const double x = -0.5 + 0.75 * u(rng), y = -0.25 + 0.75 * u(rng), z = 0.125 * u(rng);
      const double v = oracle(x, y, z);
      EXPECT_LE(lo, v + 1e-12);
      EXPECT_GE(hi, v - 1e-12);
    }
  }
}

TEST_F(CliModel, RendersAModelFromTheFlagAndFromAScene) {
  const CliOutcome a =
      run({"render", "--model", kModels + "quarter.vm", "--width", "32", "--height", "32", "-o", path("a.png"),
           "--validate"});
  ASSERT_EQ(a.code, 0) << a.describe();
  EXPECT_TRUE(fs::exists(path("a.png")));
  fs::create_directories(dir_ / "models");
  fs::copy_file(kModels + "hi.vm", dir_ / "models" / "hi.vm");
  write("scenes/hi.toml",
        "[surface]\nmodel = \"../models/hi.vm\"\nf = \"max(model, abs(z) - 0.2)\"\nbounds = [-1, 1, -1, 1, -1, 1]\n"
        "[camera]\neye = [0, 0, 3]\nup = [0, 1, 0]\nprojection = \"orthographic\"\nheight = 2\n"
        "[image]\nwidth = 32\nheight = 32\n");
  const CliOutcome b = run({"render", "scenes/hi.toml", "-o", path("b.png"), "--validate"});
  ASSERT_EQ(b.code, 0) << b.describe();
  const CliOutcome c = run({"reference", "scenes/hi.toml", "-o", path("c.exr"), "--rays", "1", "--width", "16",
                            "--height", "16"});
  ASSERT_EQ(c.code, 0) << c.describe();
  EXPECT_TRUE(fs::exists(path("c.exr")));
}

TEST_F(CliModel, EvalOnTheDeviceEnclosesTheTape) {
  const std::string q = kModels + "hi.vm";
  const beamcast::test::TapeOracle oracle(beamcast::test::read_text(q));
  const CliOutcome r = run({"eval", "--model", q, "--box", "-0.5,0.25,-0.25,0.5,0,0.125", "--validate"});
  ASSERT_EQ(r.code, 0) << r.describe();
  double lo = 0, hi = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str(), "[%lf, %lf]", &lo, &hi), 2) << r.describe();
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const double x = -0.5 + 0.75 * u(rng), y = -0.25 + 0.75 * u(rng), z = 0.125 * u(rng);
    const double v = oracle(x, y, z);
    EXPECT_LE(lo, v);
    EXPECT_GE(hi, v);
  }
}

}  // namespace
