// Scene files (docs/spec.md §2 "Scene file"): every key round-trips, integers
// stand for floats, and each kind of broken scene is rejected with a message
// naming the file and the key (or the line and column of a syntax error).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <string>

#include "scene/scene.h"
#include "util/error.h"

namespace {

using namespace beamcast;

const char* const kFull = R"(
[surface]
f = "x^2 + y^2 + z^2 - a^2"
bounds = [-1.25, 1.5, -2.5, 2.75, -3.0, 3.5]

[params]
a = 0.75
b_2 = -3.5

[camera]
eye = [1.5, -4.0, 2.5]
target = [0.25, 0.5, -0.125]
up = [0.0, 1.0, 1.0]
fovy = 55.5
projection = "orthographic"
height = 4.5
near = 0.5

[image]
width = 320
height = 200
beams_per_pixel = 4

[shading]
color = [0.1, 0.2, 0.3]
background = [0.4, 0.5, 0.6]
light = [-1.0, 2.0, 3.0]
)";

// The error message parse_scene gives for `text` (and a failure if none).
std::string scene_error(const std::string& text) {
  try {
    parse_scene(text, "scene.toml");
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Scene) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "accepted a broken scene:\n" << text;
  return {};
}

std::filesystem::path out_dir() {
  auto d = std::filesystem::path(BC_BINARY_DIR) / "test-out" / "scene";
  std::filesystem::create_directories(d);
  return d;
}

TEST(Scene, FullSceneRoundTripsEveryKey) {
  const Scene s = parse_scene(kFull, "full.toml");
  EXPECT_EQ(s.source, "full.toml");
  EXPECT_EQ(s.formula, "x^2 + y^2 + z^2 - a^2");
  EXPECT_EQ(s.bounds, (std::array<double, 6>{-1.25, 1.5, -2.5, 2.75, -3.0, 3.5}));
  EXPECT_EQ(s.params, (std::map<std::string, double>{{"a", 0.75}, {"b_2", -3.5}}));
  EXPECT_EQ(s.camera.eye, (std::array<double, 3>{1.5, -4.0, 2.5}));
  EXPECT_EQ(s.camera.target, (std::array<double, 3>{0.25, 0.5, -0.125}));
  EXPECT_EQ(s.camera.up, (std::array<double, 3>{0.0, 1.0, 1.0}));
  EXPECT_EQ(s.camera.fovy_deg, 55.5);
  EXPECT_EQ(s.camera.projection, Projection::Orthographic);
  EXPECT_EQ(s.camera.height, 4.5);
  EXPECT_EQ(s.camera.near, 0.5);
  EXPECT_EQ(s.image.width, 320);
  EXPECT_EQ(s.image.height, 200);
  EXPECT_EQ(s.image.beams_per_pixel, 4);
  EXPECT_EQ(s.shading.color, (std::array<double, 3>{0.1, 0.2, 0.3}));
  EXPECT_EQ(s.shading.background, (std::array<double, 3>{0.4, 0.5, 0.6}));
  EXPECT_EQ(s.shading.light, (std::array<double, 3>{-1.0, 2.0, 3.0}));
}

TEST(Scene, OnlyFormulaGivesDefaults) {
  const Scene s = parse_scene("[surface]\nf = \"x + y\"\n", "min.toml");
  const Scene d;
  EXPECT_EQ(s.formula, "x + y");
  EXPECT_EQ(s.bounds, d.bounds);
  EXPECT_TRUE(s.params.empty());
  EXPECT_EQ(s.camera.eye, d.camera.eye);
  EXPECT_EQ(s.camera.projection, Projection::Perspective);
  EXPECT_EQ(s.camera.fovy_deg, 40.0);
  EXPECT_EQ(s.image.width, 512);
  EXPECT_EQ(s.image.height, 512);
  EXPECT_EQ(s.image.beams_per_pixel, 1);
  EXPECT_EQ(s.shading.light, d.shading.light);
}

TEST(Scene, IntegersAcceptedWhereFloatsExpected) {
  const Scene s = parse_scene(R"(
[surface]
f = "x - k"
bounds = [-2, 2, -3, 3, -4, 4]
[params]
k = 2
[camera]
eye = [0, -5, 1]
target = [0, 0, 0]
up = [0, 0, 1]
fovy = 45
height = 3
near = 1
[image]
width = 256.0
[shading]
color = [1, 0, 0]
background = [0, 0, 0]
light = [1, 1, 1]
)",
                              "ints.toml");
  EXPECT_EQ(s.bounds, (std::array<double, 6>{-2, 2, -3, 3, -4, 4}));
  EXPECT_EQ(s.params.at("k"), 2.0);
  EXPECT_EQ(s.camera.eye, (std::array<double, 3>{0, -5, 1}));
  EXPECT_EQ(s.camera.fovy_deg, 45.0);
  EXPECT_EQ(s.camera.height, 3.0);
  EXPECT_EQ(s.camera.near, 1.0);
  EXPECT_EQ(s.image.width, 256);
  EXPECT_EQ(s.shading.color, (std::array<double, 3>{1, 0, 0}));
}

TEST(Scene, RenderTableRoundTripsEveryKey) {
  const Scene s = parse_scene(R"([surface]
f = "x"
[render]
method = "sample"
samples = 1024
tile = 32
budget = 4096
precision = 0.5
depth_tol = 1e-5
)",
                              "render.toml");
  EXPECT_EQ(s.render.method, Method::Sample);
  EXPECT_EQ(s.render.samples, 1024);
  EXPECT_EQ(s.render.tile, 32);
  EXPECT_EQ(s.render.budget, 4096);
  EXPECT_EQ(s.render.precision, 0.5);
  EXPECT_EQ(s.render.depth_tol, 1e-5);
  for (const char* m : {"beam", "ray", "sample"}) {
    const Scene t = parse_scene(std::string("[surface]\nf = \"x\"\n[render]\nmethod = \"") + m + "\"\n", "m.toml");
    EXPECT_STREQ(method_name(t.render.method), m);
  }
  // The ends of each range are accepted; integers stand for floats.
  EXPECT_NO_THROW(parse_scene("[surface]\nf = \"x\"\n[render]\nsamples = 2\ntile = 1\nbudget = 1\nprecision = 64\n"
                              "depth_tol = 0.1\n",
                              "lo.toml"));
  EXPECT_NO_THROW(parse_scene("[surface]\nf = \"x\"\n[render]\nsamples = 65536\ntile = 1024\nbudget = 16777216\n"
                              "precision = 0.015625\ndepth_tol = 5.9604644775390625e-08\n",
                              "hi.toml"));
}

TEST(Scene, RenderKnobsUnsetByDefault) {
  const Scene s = parse_scene("[surface]\nf = \"x\"\n", "min.toml");
  EXPECT_EQ(s.render.method, Method::Beam);
  EXPECT_FALSE(s.render.samples || s.render.tile || s.render.budget || s.render.precision || s.render.depth_tol)
      << "unset knobs take the renderer's defaults";
}

TEST(Scene, ValidateCatchesRenderOverrides) {
  Scene s = default_scene();
  s.render.samples = 1;
  try {
    validate_scene(s);
    FAIL() << "samples = 1 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Scene);
    EXPECT_NE(std::string(e.what()).find("render.samples"), std::string::npos) << e.what();
  }
  s = default_scene();
  s.render.tile = 48;
  EXPECT_THROW(validate_scene(s), Error);
}

TEST(Scene, MethodNames) {
  EXPECT_EQ(method_by_name("sample"), Method::Sample);
  EXPECT_EQ(method_by_name("ray"), Method::Ray);
  EXPECT_EQ(method_by_name("beam"), Method::Beam);
  try {
    method_by_name("march");
    FAIL() << "unknown method accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Usage);
    EXPECT_NE(std::string(e.what()).find("sample"), std::string::npos) << e.what();
  }
}

TEST(Scene, DefaultSceneIsTheTorus) {
  const Scene s = default_scene();
  EXPECT_EQ(s.formula, "(x^2 + y^2 + z^2 + R^2 - r^2)^2 - 4*R^2*(x^2 + y^2)");
  EXPECT_EQ(s.params, (std::map<std::string, double>{{"R", 1.0}, {"r", 0.4}}));
  EXPECT_EQ(s.bounds, (std::array<double, 6>{-1.5, 1.5, -1.5, 1.5, -0.5, 0.5}));
  EXPECT_EQ(s.camera.eye, (std::array<double, 3>{0, -3, 2}));
  EXPECT_EQ(s.camera.target, (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(s.camera.up, (std::array<double, 3>{0, 0, 1}));
  EXPECT_EQ(s.camera.fovy_deg, 40.0);
  EXPECT_EQ(s.camera.projection, Projection::Perspective);
  EXPECT_EQ(s.image.width, 512);
  EXPECT_EQ(s.image.beams_per_pixel, 1);
  EXPECT_NO_THROW(validate_scene(s));
}

TEST(Scene, ValidateCatchesOverrides) {
  Scene s = default_scene();
  s.image.width = 0;
  try {
    validate_scene(s);
    FAIL() << "width 0 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Scene);
    EXPECT_NE(std::string(e.what()).find("image.width"), std::string::npos) << e.what();
  }
  s = default_scene();
  s.image.beams_per_pixel = 2;
  EXPECT_THROW(validate_scene(s), Error);
  s = default_scene();
  s.camera.near = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(validate_scene(s), Error);
}

TEST(Scene, LoadSceneReadsFileAndNamesIt) {
  const std::string path = (out_dir() / "full.toml").string();
  std::ofstream(path) << kFull;
  const Scene s = load_scene(path);
  EXPECT_EQ(s.source, path);
  EXPECT_EQ(s.image.width, 320);

  const std::string broken = (out_dir() / "broken.toml").string();
  std::ofstream(broken) << "[surface]\nf = \"x\"\n[image]\nwidth = \"wide\"\n";
  try {
    load_scene(broken);
    FAIL() << "broken scene accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Scene);
    EXPECT_EQ(std::string(e.what()), broken + ": image.width: expected an integer, got a string");
  }
}

TEST(Scene, LoadMissingFileIsIoError) {
  const std::string path = (out_dir() / "does-not-exist.toml").string();
  try {
    load_scene(path);
    FAIL() << "missing file accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Io);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_scene(out_dir().string()), Error);  // a directory
}

// --- formula errors name the file and the key --------------------------------

// The ParseError parse_scene gives for a scene whose surface.f is `f`.
std::optional<ParseError> formula_error(const std::string& f, const std::string& params = "") {
  try {
    parse_scene("[surface]\nf = \"" + f + "\"\n" + params, "dir/scene.toml");
    ADD_FAILURE() << "accepted the formula " << f;
  } catch (const ParseError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ParseError: " << e.what();
  }
  return std::nullopt;
}

TEST(SceneFormula, ErrorNamesFileKeyColumnAndCaret) {
  auto e = formula_error("x + q");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind(), ErrorKind::Parse);
  EXPECT_EQ(e->column(), 5);
  EXPECT_EQ(e->reason(), "dir/scene.toml: surface.f: unknown name 'q'");
  EXPECT_STREQ(e->what(),
               "dir/scene.toml: surface.f: unknown name 'q' at column 5\n"
               "  x + q\n"
               "      ^");
}

TEST(SceneFormula, ParamsAndFloatRangeOfConstants) {
  EXPECT_NO_THROW(parse_scene("[surface]\nf = \"x - k\"\n[params]\nk = 3e38\n", "s.toml"));
  auto folded = formula_error("x - k*k", "[params]\nk = 1e20\n");
  ASSERT_TRUE(folded);
  EXPECT_EQ(folded->reason().rfind("dir/scene.toml: surface.f: the constant 1e+40 is outside float range", 0), 0u)
      << folded->what();
  EXPECT_EQ(folded->column(), 6);
  auto domain = formula_error("x + sqrt(k)", "[params]\nk = -1\n");
  ASSERT_TRUE(domain);
  EXPECT_EQ(domain->reason(), "dir/scene.toml: surface.f: 'sqrt' is undefined for these constant arguments");
}

TEST(SceneFormula, NonAsciiMessageIsValidUtf8) {
  auto e = formula_error("x \xC3\x97 y");  // U+00D7 MULTIPLICATION SIGN
  ASSERT_TRUE(e);
  EXPECT_EQ(e->column(), 3);
  EXPECT_NE(std::string(e->what()).find("  x \xC3\x97 y\n    ^"), std::string::npos) << e->what();
}

// A formula too small for float over the box (1e-39 * sphere) would show
// surface everywhere: a warning naming the file and the key; ordinary and
// merely small formulas get none.
TEST(SceneFormula, UnderflowingScaleIsWarned) {
  auto scene = [](const std::string& f) {
    return parse_scene("[surface]\nf = \"" + f + "\"\nbounds = [-2, 2, -2, 2, -2, 2]\n", "tiny.toml");
  };
  auto w = formula_warnings(scene("1e-39*(x^2 + y^2 + z^2 - 1)"));
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].rfind("tiny.toml: surface.f: the formula is at most 1.1e-38 in magnitude", 0), 0u) << w[0];
  EXPECT_EQ(formula_warnings(scene("1e-39*x^2 + 1e-39*y^2 + 1e-39*z^2 - 1e-39")).size(), 1u);
  EXPECT_TRUE(formula_warnings(scene("x^2 + y^2 + z^2 - 1")).empty());
  EXPECT_TRUE(formula_warnings(scene("1e-20*(x^2 + y^2 + z^2 - 1)")).empty());
  EXPECT_TRUE(formula_warnings(scene("x^2 + y^2 + z^2 - 1e-50")).empty());
  EXPECT_TRUE(formula_warnings(scene("sqrt(-4 - x^2) + y")).empty()) << "undefined everywhere: nothing to scale";
}

// --- broken scenes ------------------------------------------------------------

struct Broken {
  const char* name;
  std::string body;      // appended after a valid [surface] unless it starts with '!'
  std::string expected;  // a substring of the message
};

class SceneBroken : public testing::TestWithParam<Broken> {};

TEST_P(SceneBroken, RejectedWithKeyInMessage) {
  const Broken& b = GetParam();
  const std::string text = b.body[0] == '!' ? b.body.substr(1) : "[surface]\nf = \"x\"\n" + b.body;
  const std::string msg = scene_error(text);
  EXPECT_NE(msg.find(b.expected), std::string::npos) << "message: " << msg;
}

INSTANTIATE_TEST_SUITE_P(
    Scene, SceneBroken,
    testing::Values(
        Broken{"unknown_key", "[camera]\nfov = 40\n", "scene.toml: camera.fov: unknown key"},
        Broken{"unknown_table", "[lights]\nsun = 1\n", "scene.toml: lights: unknown table"},
        Broken{"unknown_root_key", "!f = \"x\"\n", "scene.toml: f: unknown key"},
        Broken{"unknown_surface_key", "box = [0, 1]\n", "scene.toml: surface.box: unknown key"},
        Broken{"wrong_type", "[camera]\nfovy = \"wide\"\n",
               "scene.toml: camera.fovy: expected a number, got a string"},
        Broken{"wrong_type_bool", "[camera]\nheight = true\n",
               "scene.toml: camera.height: expected a number, got a boolean"},
        Broken{"table_not_table", "!surface = 3\n", "scene.toml: surface: expected a table, got an integer"},
        Broken{"formula_not_string", "![surface]\nf = 3\n", "scene.toml: surface.f: expected a string, got an integer"},
        Broken{"param_not_number", "[params]\nR = \"one\"\n",
               "scene.toml: params.R: expected a number, got a string"},
        Broken{"bad_array_length", "bounds = [-1, 1, -1, 1, -1]\n",
               "scene.toml: surface.bounds: expected an array of 6 numbers, got 5 elements"},
        Broken{"not_an_array", "[camera]\neye = 3\n",
               "scene.toml: camera.eye: expected an array of 3 numbers, got an integer"},
        Broken{"bad_element", "[camera]\neye = [0, \"a\", 0]\n",
               "scene.toml: camera.eye[1]: expected a number, got a string"},
        Broken{"syntax_error", "[camera]\nfovy = = 3\n", "scene.toml:4:8: "},
        Broken{"syntax_unclosed_array", "bounds = [1, 2, 3\n", "scene.toml:3:"},
        Broken{"syntax_duplicate_key", "f = \"y\"\n", "scene.toml:3:"},
        Broken{"missing_formula", "![camera]\nfovy = 30\n", "scene.toml: surface.f: missing"},
        Broken{"empty_formula", "![surface]\nf = \"  \"\n", "scene.toml: surface.f: is empty"},
        Broken{"bounds_empty", "bounds = [-1, 1, 2, 2, -1, 1]\n",
               "scene.toml: surface.bounds: empty box: ymin (2) must be less than ymax (2)"},
        Broken{"bounds_inverted", "bounds = [1, -1, -1, 1, -1, 1]\n", "surface.bounds: empty box: xmin"},
        Broken{"bounds_infinite", "bounds = [-inf, 1, -1, 1, -1, 1]\n", "surface.bounds: must be finite"},
        Broken{"width_zero", "[image]\nwidth = 0\n", "scene.toml: image.width: must be between 1 and 16384, got 0"},
        Broken{"width_huge", "[image]\nwidth = 100000\n", "scene.toml: image.width: must be between 1 and 16384, got 100000"},
        Broken{"height_negative", "[image]\nheight = -5\n", "scene.toml: image.height: must be between 1 and"},
        Broken{"width_fraction", "[image]\nwidth = 512.5\n", "scene.toml: image.width: expected an integer, got 512.5"},
        Broken{"width_overflow", "[image]\nwidth = 10000000000\n", "scene.toml: image.width: "},
        Broken{"bpp_3", "[image]\nbeams_per_pixel = 3\n", "scene.toml: image.beams_per_pixel: must be 1 or 4, got 3"},
        Broken{"eye_is_target", "[camera]\neye = [1, 2, 3]\ntarget = [1, 2, 3]\n",
               "scene.toml: camera.target: equals camera.eye"},
        Broken{"up_parallel", "[camera]\neye = [0, -3, 2]\ntarget = [0, 0, 0]\nup = [0, -3, 2]\n",
               "scene.toml: camera.up: "},
        Broken{"up_zero", "[camera]\nup = [0, 0, 0]\n", "scene.toml: camera.up: must not be zero"},
        Broken{"fovy_180", "[camera]\nfovy = 180\n", "scene.toml: camera.fovy: must be in (0, 180)"},
        Broken{"fovy_zero", "[camera]\nfovy = 0.0\n", "scene.toml: camera.fovy: "},
        Broken{"ortho_height_zero", "[camera]\nprojection = \"orthographic\"\nheight = 0\n",
               "scene.toml: camera.height: must be a positive number"},
        Broken{"near_negative", "[camera]\nnear = -1\n", "scene.toml: camera.near: "},
        Broken{"bad_projection", "[camera]\nprojection = \"fisheye\"\n",
               "scene.toml: camera.projection: unknown projection \"fisheye\""},
        Broken{"param_not_identifier", "[params]\n\"2r\" = 1\n", "scene.toml: params.2r: \"2r\" is not a valid name"},
        Broken{"param_is_variable", "[params]\nx = 1\n", "scene.toml: params.x: \"x\" is reserved"},
        Broken{"param_is_constant", "[params]\npi = 3\n", "scene.toml: params.pi: \"pi\" is reserved"},
        Broken{"param_is_function", "[params]\nsin = 1\n", "scene.toml: params.sin: \"sin\" is reserved"},
        Broken{"param_nan", "[params]\nk = nan\n", "scene.toml: params.k: must be a finite number"},
        Broken{"shading_length", "[shading]\ncolor = [1, 0]\n",
               "scene.toml: shading.color: expected an array of 3 numbers, got 2 elements"},
        Broken{"shading_negative", "[shading]\nbackground = [0, -1, 0]\n", "scene.toml: shading.background: "},
        Broken{"light_zero", "[shading]\nlight = [0, 0, 0]\n", "scene.toml: shading.light: must not be zero"},
        // Numbers past what the device's floats hold (docs/spec.md §7).
        Broken{"bounds_past_float", "bounds = [-1e39, 1, -1, 1, -1, 1]\n",
               "scene.toml: surface.bounds: [-1e+39, 1, -1, 1, -1, 1] is too large for the device's float "
               "arithmetic (each number at most 1e+30 in magnitude)"},
        Broken{"bounds_same_float", "bounds = [1, 1.00000001, -1, 1, -1, 1]\n",
               "scene.toml: surface.bounds: empty box in float: xmin (1) and xmax (1.00000001) are the same float"},
        Broken{"eye_1e300", "[camera]\neye = [1e300, 0, 0]\n",
               "scene.toml: camera.eye: [1e+300, 0, 0] is too large for the device's float arithmetic"},
        Broken{"target_past_float", "[camera]\ntarget = [0, 0, -1e31]\n", "scene.toml: camera.target: [0, 0, -1e+31] is too large"},
        Broken{"up_past_float", "[camera]\nup = [0, 0, 1e35]\n", "scene.toml: camera.up: [0, 0, 1e+35] is too large"},
        Broken{"fovy_tiny", "[camera]\nfovy = 1e-40\n",
               "scene.toml: camera.fovy: 1e-40 degrees is too small for the device's float arithmetic"},
        Broken{"height_huge", "[camera]\nprojection = \"orthographic\"\nheight = 1e31\n",
               "scene.toml: camera.height: 1e+31 is too large"},
        Broken{"height_tiny", "[camera]\nprojection = \"orthographic\"\nheight = 1e-40\n",
               "scene.toml: camera.height: 1e-40 is too small for the device's float arithmetic"},
        Broken{"near_huge", "[camera]\nnear = 1e31\n", "scene.toml: camera.near: 1e+31 is too large"},
        Broken{"param_past_float", "[params]\nk = 1e39\n",
               "scene.toml: params.k: 1e+39 is too large for the device's float arithmetic"},
        Broken{"color_huge", "[shading]\ncolor = [1e31, 0, 0]\n", "scene.toml: shading.color: [1e+31, 0, 0] is too large"},
        Broken{"light_1e300", "[shading]\nlight = [1e300, 0, 0]\n", "scene.toml: shading.light: [1e+300, 0, 0] is too large"},
        // [render]: the method and its quality knobs.
        Broken{"render_unknown_key", "[render]\nsteps = 64\n", "scene.toml: render.steps: unknown key"},
        Broken{"render_unknown_method", "[render]\nmethod = \"march\"\n",
               "scene.toml: render.method: unknown method 'march' (known: beam, ray, sample, analytic)"},
        Broken{"render_method_type", "[render]\nmethod = 2\n",
               "scene.toml: render.method: expected a string, got an integer"},
        Broken{"samples_one", "[render]\nsamples = 1\n",
               "scene.toml: render.samples: must be between 2 and 65536, got 1"},
        Broken{"samples_huge", "[render]\nsamples = 100000\n", "scene.toml: render.samples: must be between 2"},
        Broken{"samples_fraction", "[render]\nsamples = 64.5\n",
               "scene.toml: render.samples: expected an integer, got 64.5"},
        Broken{"samples_string", "[render]\nsamples = \"many\"\n",
               "scene.toml: render.samples: expected an integer, got a string"},
        Broken{"tile_not_power", "[render]\ntile = 12\n",
               "scene.toml: render.tile: must be a power of two from 1 to 1024, got 12"},
        Broken{"tile_zero", "[render]\ntile = 0\n", "scene.toml: render.tile: must be a power of two"},
        Broken{"tile_huge", "[render]\ntile = 2048\n", "scene.toml: render.tile: must be a power of two"},
        Broken{"budget_zero", "[render]\nbudget = 0\n",
               "scene.toml: render.budget: must be between 1 and 16777216, got 0"},
        Broken{"budget_huge", "[render]\nbudget = 20000000\n", "scene.toml: render.budget: must be between 1"},
        Broken{"precision_zero", "[render]\nprecision = 0\n",
               "scene.toml: render.precision: must be between 0.015625 and 64, got 0"},
        Broken{"precision_nan", "[render]\nprecision = nan\n", "scene.toml: render.precision: must be between"},
        Broken{"precision_type", "[render]\nprecision = [1]\n",
               "scene.toml: render.precision: expected a number, got an array"},
        Broken{"depth_tol_zero", "[render]\ndepth_tol = 0\n", "scene.toml: render.depth_tol: must be between"},
        Broken{"depth_tol_large", "[render]\ndepth_tol = 0.5\n",
               "scene.toml: render.depth_tol: must be between 5.960464477539063e-08 and 0.1, got 0.5"},
        Broken{"render_not_table", "!render = 3\n[surface]\nf = \"x\"\n",
               "scene.toml: render: expected a table, got an integer"}),
    [](const testing::TestParamInfo<Broken>& p) { return std::string(p.param.name); });

}  // namespace
