// A scene's model (docs/spec.md §2 "Models as tapes"): surface.model is
// resolved against the scene file's folder, read into the scene's formula
// (which parses to the tape's DAG), optionally under surface.f over
// `model`; each mistake names the file and the key (and the tape's line).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "cpu/evaluate.h"
#include "expr/expr.h"
#include "expr/vm.h"
#include "scene/scene.h"
#include "tests/tape_oracle.h"
#include "util/error.h"

namespace {

using namespace beamcast;
namespace fs = std::filesystem;

const std::string kQuarterPath = BC_SOURCE_DIR "/models/quarter.vm";

// A reader that serves one tape and records what it was asked for.
struct FakeReader {
  std::string text = beamcast::test::read_text(kQuarterPath);
  std::vector<std::string> asked;
  TapeReader reader() {
    return [this](const std::string& p) {
      asked.push_back(p);
      return text;
    };
  }
};

std::string scene_text(const std::string& surface, const std::string& extra = "") {
  return "[surface]\n" + surface + "\nbounds = [-1, 1, -1, 1, -1, 1]\n" + extra;
}

// The message and kind parse_scene throws (a failure if none).
std::pair<ErrorKind, std::string> scene_error(const std::string& text, FakeReader& r) {
  try {
    parse_scene(text, "scenes/s.toml", r.reader());
  } catch (const Error& e) {
    return {e.kind(), e.what()};
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {ErrorKind::Internal, ""};
}

TEST(SceneModel, PathIsRelativeToTheSceneFilesFolder) {
  FakeReader r;
  Scene s = parse_scene(scene_text("model = \"../models/q.vm\""), "scenes/sub/s.toml", r.reader());
  ASSERT_EQ(r.asked.size(), 1u);
  EXPECT_EQ(r.asked[0], "scenes/models/q.vm");
  EXPECT_EQ(s.model, "scenes/models/q.vm");
  EXPECT_TRUE(s.model_formula.empty());
  s = parse_scene(scene_text("model = \"q.vm\""), "s.toml", r.reader());
  EXPECT_EQ(r.asked.back(), "q.vm");
  s = parse_scene(scene_text("model = \"/abs/q.vm\""), "scenes/s.toml", r.reader());
  EXPECT_EQ(r.asked.back(), "/abs/q.vm");
}

TEST(SceneModel, TheFormulaIsTheTapesDag) {
  FakeReader r;
  const Scene s = parse_scene(scene_text("model = \"q.vm\""), "s.toml", r.reader());
  const Expr from_scene = parse(s.formula, s.params);
  const Expr from_tape = read_tape(r.text, "q.vm").expr;
  ASSERT_EQ(from_scene.nodes.size(), from_tape.nodes.size());
  for (size_t i = 0; i < from_tape.nodes.size(); ++i) EXPECT_EQ(from_scene.nodes[i].op, from_tape.nodes[i].op);
  EXPECT_EQ(eval_point(from_scene, 0.1, -0.3, 0), eval_point(from_tape, 0.1, -0.3, 0));
}

TEST(SceneModel, LoadsFromFilesAsAUserWould) {
  const fs::path dir = fs::path(BC_BINARY_DIR) / "test-out" / "scene_model";
  fs::create_directories(dir / "scenes");
  fs::create_directories(dir / "models");
  fs::copy_file(kQuarterPath, dir / "models" / "quarter.vm", fs::copy_options::overwrite_existing);
  {
    std::ofstream(dir / "scenes" / "q.toml") << scene_text("model = \"../models/quarter.vm\"");
  }
  const Scene s = load_scene((dir / "scenes" / "q.toml").string());
  EXPECT_EQ(fs::path(s.model), (dir / "models" / "quarter.vm").lexically_normal());
  const beamcast::test::TapeOracle oracle(beamcast::test::read_text(kQuarterPath));
  const Expr e = parse(s.formula, s.params);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const double x = u(rng), y = u(rng), z = u(rng);
    EXPECT_NEAR(eval_point(e, x, y, z), oracle(x, y, z), 1e-12);
  }
}

TEST(SceneModel, AFormulaOverTheModel) {
  FakeReader r;
  const Scene s = parse_scene(scene_text("model = \"q.vm\"\nf = \"max(model, abs(z) - h)\"", "[params]\nh = 0.2\n"),
                              "s.toml", r.reader());
  EXPECT_EQ(s.model_formula, "max(model, abs(z) - h)");
  const beamcast::test::TapeOracle oracle(r.text);
  const Expr e = parse(s.formula, s.params);
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const double x = u(rng), y = u(rng), z = u(rng);
    EXPECT_NEAR(eval_point(e, x, y, z), std::fmax(oracle(x, y, z), std::fabs(z) - 0.2), 1e-12);
  }
}

TEST(SceneModel, NamesOfTheFormulaDoNotMeetTheTapes) {
  // The user's `_0`, `_1` and a parameter `__2` would be the tape's names
  // under the first prefixes: the reader takes another.
  FakeReader r;
  const Scene s = parse_scene(
      scene_text("model = \"q.vm\"\nf = \"_0 = 2*model; _1 = _0 - __2; _1\"", "[params]\n__2 = 0.5\n"), "s.toml",
      r.reader());
  const beamcast::test::TapeOracle oracle(r.text);
  const Expr e = parse(s.formula, s.params);
  EXPECT_NEAR(eval_point(e, 0.25, -0.5, 0.1), 2 * oracle(0.25, -0.5, 0.1) - 0.5, 1e-12);
}

TEST(SceneModel, MistakesNameTheFileAndTheKey) {
  struct Case {
    std::string surface, extra, says;
    ErrorKind kind = ErrorKind::Scene;
  };
  const std::vector<Case> cases = {
      {"bounds_ = 1", "", "scenes/s.toml: surface.bounds_: unknown key (expected one of f, model, bounds)"},
      {"", "", "scenes/s.toml: surface.f: missing (a scene needs a formula, surface.f, or a model, surface.model)"},
      {"model = 3", "", "scenes/s.toml: surface.model: expected a string, got an integer"},
      {"model = \"\"", "", "scenes/s.toml: surface.model: is empty"},
      {"model = \"q.vm\"\nf = \"x - 1\"", "", "scenes/s.toml: surface.f: does not use `model`"},
      {"model = \"q.vm\"\nf = \"  \"", "", "scenes/s.toml: surface.f: is empty"},
      {"model = \"q.vm\"\nf = \"model\"", "[params]\nmodel = 1\n", "scenes/s.toml: params.model: "},
      {"model = \"q.vm\"\nf = \"max(model, foo)\"", "", "scenes/s.toml: surface.f: unknown name 'foo'",
       ErrorKind::Parse},
      {"model = \"q.vm\"\nf = \"model + 1e39\"", "", "scenes/s.toml: surface.f: the constant 1e+39 is outside float",
       ErrorKind::Parse},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.surface);
    FakeReader r;
    auto [kind, what] = scene_error(scene_text(c.surface, c.extra), r);
    EXPECT_EQ(kind, c.kind);
    EXPECT_EQ(what.rfind(c.says, 0), 0u) << what;
  }
}

TEST(SceneModel, ABadTapeNamesTheSceneTheKeyTheTapeAndTheLine) {
  FakeReader r;
  r.text = "_0 var-x\n# c\n_1 bogus _0\n";
  auto [kind, what] = scene_error(scene_text("model = \"m/x.vm\""), r);
  EXPECT_EQ(kind, ErrorKind::Scene);
  EXPECT_EQ(what.rfind("scenes/s.toml: surface.model: scenes/m/x.vm:3: unknown op 'bogus'", 0), 0u) << what;
  r.text = "_0 var-x\n_1 const 1e39\n_2 add _0 _1\n";
  std::tie(kind, what) = scene_error(scene_text("model = \"x.vm\""), r);
  EXPECT_EQ(what.rfind("scenes/s.toml: surface.model: scenes/x.vm:2: the constant 1e+39 is outside float", 0), 0u)
      << what;
}

TEST(SceneModel, AMissingTapeIsAnIoErrorNamingIt) {
  try {
    parse_scene(scene_text("model = \"no/such.vm\""), "scenes/s.toml");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Io);
    EXPECT_EQ(std::string(e.what()).rfind("scenes/s.toml: surface.model: scenes/no/such.vm: cannot open", 0), 0u)
        << e.what();
  }
}

TEST(SceneModel, AModelTooLargeForAFormulaIsRefusedWithItsSize) {
  FakeReader r;
  r.text = "_0 var-x\n";
  for (int i = 1; i < 100000; ++i) r.text += "_" + std::to_string(i) + " neg _" + std::to_string(i - 1) + "\n";
  auto [kind, what] = scene_error(scene_text("model = \"big.vm\""), r);
  EXPECT_EQ(kind, ErrorKind::Scene);
  EXPECT_NE(what.find("scenes/big.vm: the model (100000 instructions) is too large"), std::string::npos) << what;
}

TEST(SceneModel, TheModelScenesParse) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(BC_SOURCE_DIR) / "scenes" / "models")) {
    if (e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    const Scene s = load_scene(e.path().string());
    EXPECT_FALSE(s.model.empty());
    EXPECT_TRUE(fs::exists(s.model));
    EXPECT_NO_THROW(parse(s.formula, s.params));
    ++n;
  }
  EXPECT_GE(n, 3);
}

}  // namespace
