// Formulas past the device's node limit (kMaxDeviceNodes, docs/spec.md §7),
// run as a user would (tests/cli_fixture.h): the reliability cases of issue
// 19, a 5000-term polynomial and a 20000-operation formula, each a formula
// error (exit 3) naming its node count and the limit, from render and from
// eval, with no image written; the CPU evaluator still takes them. The
// node count the message must name is the parser's, counted here.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "codegen/glsl.h"
#include "expr/expr.h"
#include "tests/cli_fixture.h"

namespace {

namespace fs = std::filesystem;
using beamcast::test::CliOutcome;

// n random monomials c x^a y^b z^c (degrees 0..3), as issue 19's polynomial.
std::string polynomial(int n) {
  std::mt19937 rng(19);
  std::uniform_int_distribution<int> deg(0, 3), digits(1, 9999);
  std::string f;
  for (int i = 0; i < n; ++i) {
    f += (i ? " + 0." : "0.") + std::to_string(digits(rng));
    for (const char* v : {"x", "y", "z"}) {
      int d = deg(rng);
      if (d > 0) f += std::string("*") + v + (d > 1 ? "^" + std::to_string(d) : "");
    }
  }
  return f + " - 1";
}

// A min-chain of n/2 half-spaces, named: n operations (a subtraction and a
// min each), every constant distinct so nothing is shared.
std::string min_chain(int ops) {
  std::string f = "a0 = x - 0.5";
  const char* vars[] = {"x", "y", "z"};
  for (int i = 1; i < ops / 2; ++i)
    f += "; a" + std::to_string(i) + " = min(a" + std::to_string(i - 1) + ", " + vars[i % 3] + " - 0." +
         std::to_string(10000 + i) + ")";
  return f + "; a" + std::to_string(ops / 2 - 1);
}

class CliLarge : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(BC_BINARY_DIR) / "test-out" / "cli_large" / info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  CliOutcome run(std::vector<std::string> args) {
    return beamcast::test::run_beamcast(dir_, std::move(args), {{"BEAMCAST_CACHE_DIR", (dir_ / "cache").string()}});
  }
  // A scene file holding formula f (a formula this long would pass the
  // kernel's limit on one command-line argument).
  std::string scene(const std::string& f) {
    const fs::path p = dir_ / "large.toml";
    std::ofstream(p) << "[surface]\nf = \"" << f << "\"\nbounds = [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0]\n";
    return p.string();
  }
  // A formula error naming the formula's node count and the limit.
  static void expect_too_large(const CliOutcome& r, const std::string& f) {
    const size_t nodes = beamcast::parse(f).nodes.size();
    ASSERT_GT(nodes, beamcast::kMaxDeviceNodes);
    EXPECT_EQ(r.code, 3) << r.describe();
    EXPECT_NE(r.err.find(std::to_string(nodes) + " nodes"), std::string::npos) << r.describe();
    EXPECT_NE(r.err.find("limit of " + std::to_string(beamcast::kMaxDeviceNodes)), std::string::npos) << r.describe();
  }
  fs::path dir_;
};

TEST_F(CliLarge, AFiveThousandTermPolynomialIsAFormulaErrorNamingItsSize) {
  const std::string f = polynomial(5000);
  const std::string out = (dir_ / "out.png").string();
  expect_too_large(run({"render", scene(f), "-o", out, "--width", "64", "--height", "64"}), f);
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliLarge, ATwentyThousandOperationFormulaIsAFormulaErrorForEveryMethod) {
  const std::string f = min_chain(20000);
  const std::string s = scene(f);
  for (const char* method : {"beam", "ray", "sample"}) {
    SCOPED_TRACE(method);
    const std::string out = (dir_ / (std::string(method) + ".png")).string();
    expect_too_large(run({"render", s, "-o", out, "--method", method, "--width", "64", "--height", "64"}), f);
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST_F(CliLarge, EvalOnTheDeviceRejectsATapeOfTwentyThousandOperationsAndTheCpuTakesIt) {
  // fidget's tape format (models/): the min-chain of min_chain(20000).
  std::string tape = "_x var-x\n_y var-y\n_z var-z\n_c0 const 0.5\n_a0 sub _x _c0\n";
  const char* vars[] = {"_x", "_y", "_z"};
  for (int i = 1; i < 10000; ++i) {
    const std::string k = std::to_string(i);
    tape += "_c" + k + " const 0." + std::to_string(10000 + i) + "\n_s" + k + " sub " + vars[i % 3] + " _c" + k +
            "\n_a" + k + " min _a" + std::to_string(i - 1) + " _s" + k + "\n";
  }
  std::ofstream(dir_ / "chain.vm") << tape;
  const std::string f = min_chain(20000);  // the same DAG as formula text
  expect_too_large(run({"eval", "--model", (dir_ / "chain.vm").string(), "--box", "0,1,0,1,0,1"}), f);
  CliOutcome cpu = run({"eval", "--model", (dir_ / "chain.vm").string(), "--box", "0,1,0,1,0,1", "--cpu"});
  EXPECT_EQ(cpu.code, 0) << cpu.describe();
}

}  // namespace
