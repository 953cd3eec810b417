// `beamcast render` with several scenes or a folder (docs/spec.md §2
// "Command line"): one process renders every scene to NAME.png (NAME.exr,
// NAME.json) exactly as one render per scene would; clashes are usage errors
// before any render; a scene that fails is named and the others still come
// out. And the image module is loaded only by commands that read or write
// an image.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_fixture.h"
#include "image/image_io.h"

namespace {

using namespace beamcast;
using beamcast::test::run_beamcast;
using beamcast::test::slurp;
namespace fs = std::filesystem;

bool contains(const std::string& hay, const std::string& needle) { return hay.find(needle) != std::string::npos; }

// Three small scenes unlike each other: a perspective sphere, an
// orthographic torus, and a polynomial seen at 4 beams per pixel.
const char* const kSphere = R"toml([surface]
f = "x^2 + y^2 + z^2 - 1"
bounds = [-2, 2, -2, 2, -2, 2]
[camera]
eye = [0, 0, 4]
target = [0, 0, 0]
up = [0, 1, 0]
fovy = 40
[image]
width = 40
height = 32
)toml";
const char* const kTorus = R"toml([surface]
f = "(x^2 + y^2 + z^2 + 0.84)^2 - 4*(x^2 + y^2)"
bounds = [-1.5, 1.5, -1.5, 1.5, -0.5, 0.5]
[camera]
eye = [0, -3, 2]
target = [0, 0, 0]
up = [0, 0, 1]
projection = "orthographic"
height = 3.2
[image]
width = 36
height = 36
)toml";
const char* const kGyroid = R"toml([surface]
f = "sin(3*x)*cos(3*y) + sin(3*y)*cos(3*z) + sin(3*z)*cos(3*x)"
bounds = [-1, 1, -1, 1, -1, 1]
[camera]
eye = [2.5, -3, 2]
target = [0, 0, 0]
up = [0, 0, 1]
fovy = 35
[image]
width = 24
height = 24
beams_per_pixel = 4
)toml";

class CliBatch : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(BC_BINARY_DIR) / "test-out" / "cli_batch" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "cache");
    env_ = {{"BEAMCAST_CACHE_DIR", (dir_ / "cache").string()}};
  }
  void write(const fs::path& rel, const std::string& text) {
    fs::create_directories((dir_ / rel).parent_path());
    std::ofstream(dir_ / rel) << text;
  }
  test::CliOutcome run(std::vector<std::string> args, std::map<std::string, std::string> extra = {}) {
    std::map<std::string, std::string> env = env_;
    env.insert(extra.begin(), extra.end());
    return run_beamcast(dir_, std::move(args), env, 600);
  }
  fs::path dir_;
  std::map<std::string, std::string> env_;
};

void expect_same_frame(const fs::path& a, const fs::path& b) {
  const Frame fa = read_exr(a.string()), fb = read_exr(b.string());
  ASSERT_EQ(fa.width, fb.width);
  ASSERT_EQ(fa.height, fb.height);
  EXPECT_EQ(fa.rgba, fb.rgba) << a << " vs " << b;
  // +inf depths compare equal; a NaN would fail, as it should.
  EXPECT_EQ(fa.depth, fb.depth) << a << " vs " << b;
  EXPECT_EQ(fa.normal, fb.normal) << a << " vs " << b;
}

// A folder and a file in one batch: every output exists under its scene's
// name and equals that scene's own render, pixel for pixel and byte for byte.
TEST_F(CliBatch, OutputsEqualSingleRenders) {
  write("scenes/sphere.toml", kSphere);
  write("scenes/torus.toml", kTorus);
  write("scenes/notes.txt", "not a scene");
  write("more/gyroid.toml", kGyroid);
  test::CliOutcome b = run({"render", "scenes", "more/gyroid.toml", "--out-dir", "batch", "--exr-dir", "batch-exr",
                            "--stats-dir", "batch-stats", "--validate"});
  ASSERT_EQ(b.code, 0) << b.describe();
  for (const char* name : {"sphere", "torus", "gyroid"}) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(contains(b.out, std::string("batch/") + name + ".png")) << b.describe();
    const std::string scene = std::string(name == std::string("gyroid") ? "more/" : "scenes/") + name + ".toml";
    test::CliOutcome s = run({"render", scene, "-o", std::string("one/") + name + ".png", "--exr",
                              std::string("one/") + name + ".exr", "--validate"});
    ASSERT_EQ(s.code, 0) << s.describe();
    const fs::path png = dir_ / "batch" / (std::string(name) + ".png");
    ASSERT_TRUE(fs::exists(png));
    EXPECT_EQ(slurp(png), slurp(dir_ / "one" / (std::string(name) + ".png")));
    expect_same_frame(dir_ / "batch-exr" / (std::string(name) + ".exr"), dir_ / "one" / (std::string(name) + ".exr"));
    EXPECT_TRUE(contains(slurp(dir_ / "batch-stats" / (std::string(name) + ".json")), "\"device_ms\""));
  }
  EXPECT_FALSE(fs::exists(dir_ / "batch" / "notes.png"));
}

// What would make outputs clash, or cannot serve several scenes, is a usage
// error before any render, naming what clashes.
TEST_F(CliBatch, ClashesAreUsageErrors) {
  write("a/sphere.toml", kSphere);
  write("b/sphere.toml", kTorus);
  write("b/torus.toml", kTorus);
  write("empty/readme.txt", "no scenes here");
  test::CliOutcome same_name = run({"render", "a", "b", "--out-dir", "out1"});
  EXPECT_EQ(same_name.code, 2) << same_name.describe();
  EXPECT_TRUE(contains(same_name.err, "a/sphere.toml") && contains(same_name.err, "b/sphere.toml"))
      << same_name.describe();
  EXPECT_FALSE(fs::exists(dir_ / "out1"));
  for (const char* flag : {"-o", "--exr", "--stats"}) {
    test::CliOutcome one_file = run({"render", "a/sphere.toml", "b/torus.toml", flag, "x.out"});
    EXPECT_EQ(one_file.code, 2) << one_file.describe();
    EXPECT_TRUE(contains(one_file.err, flag) && contains(one_file.err, "batch")) << one_file.describe();
  }
  test::CliOutcome folder_o = run({"render", "b", "-o", "x.png"});
  EXPECT_EQ(folder_o.code, 2) << folder_o.describe();
  test::CliOutcome empty = run({"render", "empty"});
  EXPECT_EQ(empty.code, 2) << empty.describe();
  EXPECT_TRUE(contains(empty.err, "empty") && contains(empty.err, "no scene")) << empty.describe();
  test::CliOutcome both = run({"render", "a/sphere.toml", "-o", "x.png", "--out-dir", "d"});
  EXPECT_EQ(both.code, 2) << both.describe();
  EXPECT_FALSE(fs::exists(dir_ / "x.png"));
}

// A broken scene in a folder is reported with its file; the scenes after it
// are still rendered, and the exit status is the failure's (a scene error).
TEST_F(CliBatch, GoesOnPastAFailedScene) {
  write("s/a_sphere.toml", kSphere);
  write("s/b_broken.toml", "[surface]\nf = \"x^2 +\"\n[camera\n");
  write("s/c_torus.toml", kTorus);
  test::CliOutcome r = run({"render", "s", "--out-dir", "o", "--validate"});
  EXPECT_EQ(r.code, 4) << r.describe();
  EXPECT_TRUE(contains(r.err, "b_broken.toml")) << r.describe();
  EXPECT_TRUE(contains(r.err, "1 of 3 scenes failed")) << r.describe();
  EXPECT_TRUE(fs::exists(dir_ / "o" / "a_sphere.png"));
  EXPECT_TRUE(fs::exists(dir_ / "o" / "c_torus.png"));
  EXPECT_FALSE(fs::exists(dir_ / "o" / "b_broken.png"));
}

// A bad flag is the command's fault, not a scene's: it is a usage error
// said once, before any scene is read or rendered, not one failure per scene.
TEST_F(CliBatch, ABadFlagIsOneUsageErrorUpFront) {
  write("s/a_sphere.toml", kSphere);
  write("s/b_torus.toml", kTorus);
  for (std::vector<std::string> bad : {std::vector<std::string>{"--method", "foo"}, {"--bpp", "3"}, {"--width", "0"}}) {
    SCOPED_TRACE(bad[0]);
    std::vector<std::string> args = {"render", "s", "--out-dir", "o"};
    args.insert(args.end(), bad.begin(), bad.end());
    test::CliOutcome r = run(args);
    EXPECT_EQ(r.code, 2) << r.describe();
    size_t first = r.err.find(bad[0]);
    ASSERT_NE(first, std::string::npos) << r.describe();
    EXPECT_EQ(r.err.find(bad[0], first + 1), std::string::npos) << "said more than once: " << r.describe();
    EXPECT_FALSE(contains(r.err, "a_sphere.toml")) << r.describe();
    EXPECT_FALSE(fs::exists(dir_ / "o"));
  }
}

// The dynamic loader's record of the files it opens (LD_DEBUG=files, on
// stderr): `devices` and `eval` never open the image module or OpenImageIO;
// a render, which writes a PNG, does (so the check can see a load at all).
TEST_F(CliBatch, ImageModuleLoadsOnlyForImages) {
  const std::map<std::string, std::string> trace{{"LD_DEBUG", "files"}};
  auto opened = [](const test::CliOutcome& r, const char* lib) {
    return contains(r.err, std::string("file=") + lib) || contains(r.err, std::string("/") + lib);
  };
  test::CliOutcome devices = run({"devices"}, trace);
  ASSERT_EQ(devices.code, 0) << devices.describe();
  ASSERT_TRUE(contains(devices.err, "file=")) << "LD_DEBUG=files printed nothing: " << devices.describe();
  test::CliOutcome eval = run({"eval", "--expr", "x^2", "--box", "-1,2,0,0,0,0"}, trace);
  ASSERT_EQ(eval.code, 0) << eval.describe();
  for (const test::CliOutcome* r : {&devices, &eval}) {
    EXPECT_FALSE(opened(*r, "beamcast_image_oiio")) << r->err.substr(0, 2000);
    EXPECT_FALSE(opened(*r, "libOpenImageIO")) << r->err.substr(0, 2000);
  }
  write("sphere.toml", kSphere);
  test::CliOutcome render = run({"render", "sphere.toml", "-o", "s.png"}, trace);
  ASSERT_EQ(render.code, 0) << render.describe();
  EXPECT_TRUE(opened(render, "beamcast_image_oiio"));
  EXPECT_TRUE(opened(render, "libOpenImageIO"));
}

}  // namespace
