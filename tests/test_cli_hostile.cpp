// Hostile inputs as a user might write them (issue 20's sweep): scene files
// with odd TOML, paths that are folders, missing or the command's own
// inputs, each answered with its exit code and a message naming the problem
// and its place, and no output written. Runs the built binary
// (tests/cli_fixture.h).
#include <gtest/gtest.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_fixture.h"

namespace {

namespace fs = std::filesystem;
using beamcast::test::CliOutcome;

const std::string kBase =
    "[surface]\nf = \"x^2 + y^2 + z^2 - 1\"\nbounds = [-1.2, 1.2, -1.2, 1.2, -1.2, 1.2]\n[image]\nwidth = 8\nheight = 8\n";

class CliHostile : public beamcast::test::TempDirTest {
 protected:
  CliOutcome run(std::vector<std::string> args) {
    return beamcast::test::run_beamcast(dir_, std::move(args), {{"BEAMCAST_CACHE_DIR", (dir_ / "cache").string()}});
  }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir_ / name, std::ios::binary) << text; }
  // `args` fails with `code`, its message naming every word, and writes nothing.
  void expect_error(const std::vector<std::string>& args, int code, const std::vector<std::string>& words) {
    CliOutcome r = run(args);
    EXPECT_EQ(r.code, code) << r.describe();
    EXPECT_EQ(r.err.rfind("beamcast: ", 0), 0u) << r.describe();
    for (const std::string& w : words) EXPECT_NE(r.err.find(w), std::string::npos) << "lacks '" << w << "'\n" << r.describe();
    EXPECT_FALSE(fs::exists(dir_ / "a.png")) << r.describe();
  }
};

// Each scene is a scene error (exit 4) naming the file and the key or the
// line and column.
TEST_F(CliHostile, OddTomlNamesTheFileAndKey) {
  struct Case {
    const char* name;
    std::string text;
    std::vector<std::string> words;
  };
  const std::vector<Case> cases{
      {"dupkey", kBase + "[camera]\nfovy = 40\nfovy = 50\n", {"dupkey.toml:9:", "fovy"}},
      {"duptable", kBase + "[image]\nwidth = 9\n", {"duptable.toml:7:", "image"}},
      {"bounds_string", "[surface]\nf = \"x\"\nbounds = \"abc\"\n", {"surface.bounds", "6 numbers", "string"}},
      {"bounds_short", "[surface]\nf = \"x\"\nbounds = [1, 2, 3]\n", {"surface.bounds", "got 3 elements"}},
      {"bounds_long", "[surface]\nf = \"x\"\nbounds = [1, 2, 3, 4, 5, 6, 7]\n", {"surface.bounds", "got 7 elements"}},
      {"bounds_nan", "[surface]\nf = \"x\"\nbounds = [nan, 1, -1, 1, -1, 1]\n", {"surface.bounds", "finite"}},
      {"bounds_inf", "[surface]\nf = \"x\"\nbounds = [-inf, 1, -1, 1, -1, 1]\n", {"surface.bounds", "finite"}},
      {"bounds_item", "[surface]\nf = \"x\"\nbounds = [-1, \"1\", -1, 1, -1, 1]\n", {"surface.bounds[1]", "string"}},
      {"bounds_table", "[surface]\nf = \"x\"\nbounds = {a = 1}\n", {"surface.bounds", "table"}},
      {"bounds_inverted", "[surface]\nf = \"x\"\nbounds = [1, -1, -1, 1, -1, 1]\n", {"surface.bounds", "empty box"}},
      {"int_64bit", kBase + "[render]\nbudget = 99999999999999999999999\n", {"int_64bit.toml:8:", "64 bits"}},
      {"int_huge", "[surface]\nf = \"x\"\n[image]\nwidth = 9223372036854775807\n", {"image.width", "range"}},
      {"width_negative", "[surface]\nf = \"x\"\n[image]\nwidth = -5\n", {"image.width", "-5"}},
      {"width_float", "[surface]\nf = \"x\"\n[image]\nwidth = 8.5\n", {"image.width", "integer"}},
      {"width_bool", "[surface]\nf = \"x\"\n[image]\nwidth = true\n", {"image.width", "boolean"}},
      {"fovy_date", kBase + "[camera]\nfovy = 1979-05-27\n", {"camera.fovy", "date"}},
      {"empty", "", {"empty.toml", "surface.f", "missing"}},
      {"binary", std::string("\x00\x01\x02\xff\xfe", 5), {"binary.toml:1:", "utf-8"}},
      {"utf8_in_f", "[surface]\nf = \"x \xff y\"\n", {"utf8_in_f.toml:2:", "utf-8"}},
      {"eye_nan", kBase + "[camera]\neye = [nan, 0, 0]\n", {"camera.eye", "finite"}},
      {"eye_target", kBase + "[camera]\neye = [0, 0, 0]\ntarget = [0, 0, 0]\n", {"camera.target", "camera.eye"}},
      {"fovy_0", kBase + "[camera]\nfovy = 0\n", {"camera.fovy", "(0, 180)"}},
      {"fovy_180", kBase + "[camera]\nfovy = 180\n", {"camera.fovy", "(0, 180)"}},
      {"up_zero", kBase + "[camera]\nup = [0, 0, 0]\n", {"camera.up", "zero"}},
      {"color_string", kBase + "[shading]\ncolor = \"red\"\n", {"shading.color", "3 numbers"}},
      {"color_short", kBase + "[shading]\ncolor = [1, 0]\n", {"shading.color", "2 elements"}},
      {"param_string", kBase + "[params]\na = \"x\"\n", {"params.a", "number"}},
      {"param_nan", kBase + "[params]\na = nan\n", {"params.a", "finite"}},
      {"param_reserved", "[surface]\nf = \"x - a\"\n[params]\nx = 1\na = 1\n", {"params.x", "reserved"}},
      {"f_integer", "[surface]\nf = 5\n", {"surface.f", "string", "integer"}},
      {"f_array", "[surface]\nf = [\"x\"]\n", {"surface.f", "array"}},
      {"f_empty", "[surface]\nf = \"\"\n", {"surface.f", "empty"}},
      {"unknown_table", kBase + "[cameras]\nfovy = 3\n", {"cameras", "unknown table"}},
      {"nested_table", kBase + "[camera.sub]\na = 1\n", {"camera.sub", "unknown key"}},
      {"bpp_3", "[surface]\nf = \"x\"\n[image]\nbeams_per_pixel = 3\n", {"image.beams_per_pixel"}},
      {"method", kBase + "[render]\nmethod = \"magic\"\n", {"render.method", "magic"}},
      {"key_non_ascii", kBase + "[camera]\nf\xc3\xb6v = 3\n", {"key_non_ascii.toml:8:"}},
      {"cr_alone", "[surface]\r\nf = \"x\"\r", {"cr_alone.toml:2:"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string file = std::string(c.name) + ".toml";
    write(file, c.text);
    std::vector<std::string> words = c.words;
    expect_error({"render", file, "-o", "a.png"}, 4, words);
  }
}

// Paths: a folder or a missing file as the scene, an output that is a
// folder or the command's own input, two outputs naming one file.
TEST_F(CliHostile, PathsNameTheProblem) {
  write("ok.toml", kBase);
  fs::create_directories(dir_ / "adir");
  // A folder is a batch of its scenes, which one -o cannot serve.
  expect_error({"render", "adir", "-o", "a.png"}, 2, {"-o", "adir", "folder", "--out-dir"});
  expect_error({"render", "nope.toml", "-o", "a.png"}, 5, {"nope.toml"});
  expect_error({"render", "ok.toml", "-o", "adir"}, 5, {"adir", "folder"});
  expect_error({"render", "ok.toml", "-o", "adir/"}, 5, {"adir/", "folder"});
  expect_error({"reference", "ok.toml", "-o", "adir"}, 5, {"adir", "folder"});
  // One file for two outputs, also when one path is spelled differently
  // and the file does not exist yet.
  expect_error({"render", "ok.toml", "-o", "a.png", "--stats", "./a.png"}, 2, {"-o", "--stats", "same file"});
  expect_error({"render", "ok.toml", "-o", "a.png", "--exr", "adir/../a.png"}, 2, {"-o", "--exr", "same file"});
  // An output that is the command's input would replace it.
  const std::string scene = beamcast::test::slurp(dir_ / "ok.toml");
  expect_error({"render", "ok.toml", "-o", "./ok.toml"}, 2, {"-o", "scene file"});
  expect_error({"render", "ok.toml", "-o", "b.png", "--exr", "ok.toml"}, 2, {"--exr", "scene file"});
  expect_error({"reference", "ok.toml", "-o", "ok.toml"}, 2, {"-o", "scene file"});
  EXPECT_EQ(beamcast::test::slurp(dir_ / "ok.toml"), scene);
  write("i.exr", "not an image");
  expect_error({"compare", "i.exr", "r.exr", "--json", "i.exr"}, 2, {"--json", "IMAGE"});
  expect_error({"compare", "r.exr", "i.exr", "--csv", "./i.exr"}, 2, {"--csv", "REFERENCE"});
  expect_error({"compare", "r.exr", "s.exr", "--json", "j.json", "--csv", "j.json"}, 2, {"--json", "--csv"});
  EXPECT_EQ(beamcast::test::slurp(dir_ / "i.exr"), "not an image");
  // Inputs that are not images: I/O errors naming the file.
  expect_error({"compare", "i.exr", "i.exr"}, 5, {"i.exr"});
  expect_error({"compare", "ok.toml", "ok.toml"}, 5, {"ok.toml"});
  expect_error({"compare", "missing.exr", "missing.exr"}, 5, {"missing.exr"});
}

}  // namespace
