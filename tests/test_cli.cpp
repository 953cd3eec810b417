// The `beamcast` command line as a user sees it: each test runs the built
// binary as a subprocess (fork/exec, stdout and stderr captured separately,
// the exit status checked) and asserts exit codes (engine/util/error.h: 2
// usage, 3 formula, 4 scene, 5 I/O, 6 Vulkan), the key words of messages and
// the files written (docs/spec.md §2 "Command line", "Outputs").
//
// Children get BEAMCAST_CACHE_DIR set to a temporary folder (the user's cache
// is never touched), run in a temporary working directory, and are given
// --validate wherever the command accepts it, so a Vulkan validation message
// fails the command and hence the test.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_fixture.h"
#include "scene/knobs.h"

namespace {

namespace fs = std::filesystem;

const char* const kBinary = beamcast::test::kBeamcastBinary;

struct Result {
  int status = 0;  // as from waitpid
  std::string out, err;
  bool exited() const { return WIFEXITED(status); }
  int code() const { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }
  // For failure messages.
  std::string describe() const {
    std::ostringstream os;
    if (WIFEXITED(status)) os << "exit " << WEXITSTATUS(status);
    else if (WIFSIGNALED(status)) os << "killed by signal " << WTERMSIG(status);
    else os << "status " << status;
    os << "\n--- stdout ---\n" << out << "\n--- stderr ---\n" << err;
    return os.str();
  }
};

const auto read_file = beamcast::test::slurp;

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string l;
  while (std::getline(ss, l)) v.push_back(l);
  return v;
}

bool contains(const std::string& hay, const std::string& needle) { return hay.find(needle) != std::string::npos; }

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "beamcast-cli-XXXXXX").string();
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    ASSERT_NE(mkdtemp(buf.data()), nullptr) << std::strerror(errno);
    dir_ = buf.data();
    fs::create_directories(dir_ / "cache");
    const char* old = std::getenv("BEAMCAST_CACHE_DIR");
    had_cache_env_ = old != nullptr;
    if (old) old_cache_env_ = old;
    setenv("BEAMCAST_CACHE_DIR", (dir_ / "cache").c_str(), 1);
    ASSERT_TRUE(fs::exists(kBinary)) << kBinary << " is not built";
  }

  void TearDown() override {
    if (had_cache_env_) setenv("BEAMCAST_CACHE_DIR", old_cache_env_.c_str(), 1);
    else unsetenv("BEAMCAST_CACHE_DIR");
    std::error_code ec;
    if (!dir_.empty()) fs::remove_all(dir_, ec);
  }

  // Runs `beamcast ARGS...` in the temporary directory, with `env` added to
  // (or replacing entries of) this process's environment. A child that runs
  // longer than 120 s is killed by SIGALRM (and the test then fails as a signal).
  Result run(const std::vector<std::string>& args, const std::map<std::string, std::string>& env = {}) {
    beamcast::test::CliOutcome o = beamcast::test::run_beamcast(dir_, args, env);
    return Result{o.status, o.out, o.err};
  }

  // A failure as a user should see it: a normal exit with `code`, a message
  // on stderr that starts with "beamcast:" and holds every key word.
  static void expect_error(const Result& r, int code, std::initializer_list<const char*> words) {
    ASSERT_TRUE(r.exited()) << r.describe();
    EXPECT_EQ(r.code(), code) << r.describe();
    EXPECT_FALSE(r.err.empty()) << r.describe();
    EXPECT_EQ(r.err.rfind("beamcast:", 0), 0u) << "stderr does not start with 'beamcast:'\n" << r.describe();
    for (const char* w : words) EXPECT_TRUE(contains(r.err, w)) << "stderr lacks '" << w << "'\n" << r.describe();
    EXPECT_FALSE(contains(r.out, "wrote")) << r.describe();
  }

  // A formula error: names the column, shows the formula and a caret line
  // whose '^' stands under the character at that column.
  static void expect_caret(const Result& r, const std::string& formula, int column) {
    EXPECT_TRUE(contains(r.err, "column " + std::to_string(column))) << r.describe();
    auto ls = lines(r.err);
    bool found = false;
    for (size_t i = 0; i + 1 < ls.size(); ++i) {
      size_t f = ls[i].find(formula);
      const std::string& c = ls[i + 1];
      size_t caret = c.find('^');
      if (f == std::string::npos || caret == std::string::npos) continue;
      if (c.find_first_not_of(' ') != caret || c.find_last_not_of(' ') != caret) continue;
      found = true;
      EXPECT_EQ(caret, f + static_cast<size_t>(column - 1)) << "caret not under column " << column << "\n"
                                                          << r.describe();
    }
    EXPECT_TRUE(found) << "no formula line with a caret line under it\n" << r.describe();
  }

  fs::path path(const std::string& name) const { return dir_ / name; }

  fs::path write(const std::string& name, const std::string& text) const {
    fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

  fs::path dir_;

 private:
  bool had_cache_env_ = false;
  std::string old_cache_env_;
};

// --- eval ----------------------------------------------------------------------

struct Enclosure {
  bool ok = false, empty = false;
  double lo = 0, hi = 0;
};

// Parses the first line of `eval`'s stdout: "[lo, hi]" or "empty".
Enclosure parse_enclosure(const std::string& out) {
  Enclosure e;
  auto ls = lines(out);
  if (ls.empty()) return e;
  const std::string& l = ls[0];
  if (l == "empty") {
    e.ok = e.empty = true;
    return e;
  }
  if (l.size() < 2 || l.front() != '[' || l.back() != ']') return e;
  const char* p = l.c_str() + 1;
  char* end = nullptr;
  e.lo = std::strtod(p, &end);
  if (end == p || std::strncmp(end, ", ", 2) != 0) return e;
  p = end + 2;
  e.hi = std::strtod(p, &end);
  if (end == p || std::string(end) != "]") return e;
  e.ok = true;
  return e;
}

using CliEval = CliTest;

TEST_F(CliEval, SquareOnDevice) {
  Result r = run({"eval", "--expr", "x^2", "--box", "-1,2,0,0,0,0", "--validate"});
  ASSERT_TRUE(r.exited()) << r.describe();
  ASSERT_EQ(r.code(), 0) << r.describe();
  EXPECT_EQ(lines(r.out).size(), 1u) << r.describe();
  Enclosure e = parse_enclosure(r.out);
  ASSERT_TRUE(e.ok && !e.empty) << r.describe();
  EXPECT_EQ(e.lo, 0.0) << r.describe();  // x^2 of [-1, 2] is [0, 4], not [-2, 4]
  EXPECT_GE(e.hi, 4.0) << r.describe();
  EXPECT_LE(e.hi, 4.000002) << r.describe();
}

TEST_F(CliEval, SquareOnCpu) {
  Result r = run({"eval", "--expr", "x^2", "--box", "-1,2,0,0,0,0", "--cpu"});
  ASSERT_TRUE(r.exited()) << r.describe();
  ASSERT_EQ(r.code(), 0) << r.describe();
  EXPECT_EQ(lines(r.out).size(), 1u) << r.describe();
  Enclosure e = parse_enclosure(r.out);
  ASSERT_TRUE(e.ok && !e.empty) << r.describe();
  EXPECT_EQ(e.lo, 0.0) << r.describe();
  EXPECT_EQ(e.hi, 4.0) << r.describe();
}

TEST_F(CliEval, EmptyEnclosure) {
  for (bool cpu : {false, true}) {
    std::vector<std::string> args{"eval", "--expr", "sqrt(x)", "--box", "-2,-1,0,0,0,0", cpu ? "--cpu" : "--validate"};
    Result r = run(args);
    ASSERT_TRUE(r.exited()) << r.describe();
    EXPECT_EQ(r.code(), 0) << (cpu ? "--cpu " : "device ") << r.describe();
    auto ls = lines(r.out);
    ASSERT_FALSE(ls.empty()) << r.describe();
    EXPECT_EQ(ls[0], "empty") << (cpu ? "--cpu " : "device ") << r.describe();
  }
}

TEST_F(CliEval, DeviceAgreesWithCpu) {
  struct Case {
    const char* expr;
    const char* box;
  };
  const Case cases[] = {
      {"(x^2 + y^2 + z^2 + 1 - 0.16)^2 - 4*(x^2 + y^2)", "0.5,1.25,-0.25,0.5,-0.125,0.375"},
      {"sin(x)*cos(y)", "-3,-2.5,4,7,-1,1"},
      {"exp(x)/y", "-1,1,0.5,2,0,0"},
      {"exp(x)/y", "2,3,-4,-0.25,0,0"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.expr) + " over " + c.box);
    Result dev = run({"eval", "--expr", c.expr, "--box", c.box, "--validate"});
    Result cpu = run({"eval", "--expr", c.expr, "--box", c.box, "--cpu"});
    ASSERT_EQ(dev.code(), 0) << dev.describe();
    ASSERT_EQ(cpu.code(), 0) << cpu.describe();
    Enclosure d = parse_enclosure(dev.out), h = parse_enclosure(cpu.out);
    ASSERT_TRUE(d.ok && !d.empty) << dev.describe();
    ASSERT_TRUE(h.ok && !h.empty) << cpu.describe();
    EXPECT_LE(d.lo, d.hi);
    EXPECT_LE(h.lo, h.hi);
    EXPECT_TRUE(d.lo <= h.hi && h.lo <= d.hi) << "device [" << d.lo << ", " << d.hi << "] and cpu [" << h.lo << ", "
                                               << h.hi << "] do not overlap";
    double mid = 0.5 * (h.lo + h.hi);
    EXPECT_TRUE(d.lo <= mid && mid <= d.hi) << "device [" << d.lo << ", " << d.hi << "] misses the cpu midpoint "
                                             << mid;
  }
}

TEST_F(CliEval, MissingBox) {
  expect_error(run({"eval", "--expr", "x^2", "--validate"}), 2, {"--box"});
  expect_error(run({"eval", "--box", "0,1,0,1,0,1", "--validate"}), 2, {"--expr"});
}

TEST_F(CliEval, BadBoxes) {
  expect_error(run({"eval", "--expr", "x", "--box", "-1,2,0,0,0", "--validate"}), 2, {"6 numbers"});
  expect_error(run({"eval", "--expr", "x", "--box", "-1,abc,0,0,0,0", "--validate"}), 2, {"x1", "abc", "number"});
  expect_error(run({"eval", "--expr", "x", "--box", "2,1,0,0,0,0", "--validate"}), 2, {"x0 > x1"});
  expect_error(run({"eval", "--expr", "x", "--box", "0,1e39,0,0,0,0", "--validate"}), 2, {"x1"});
}

// A decimal bound is rounded outward to a float (docs/spec.md §2): the box
// holds [-1.1, 1.1], and each bound printed is a float.
TEST_F(CliEval, BoxRoundsOutwardToFloats) {
  Result r = run({"eval", "--expr", "x", "--box", "-1.1,1.1,0,0,0,0", "--validate"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  Enclosure e = parse_enclosure(r.out);
  ASSERT_TRUE(e.ok && !e.empty) << r.describe();
  // %.9g round-trips a float, so the float is the printed text's nearest.
  const double lo = static_cast<float>(e.lo), hi = static_cast<float>(e.hi);
  EXPECT_LE(lo, -1.1) << r.describe();
  EXPECT_GE(hi, 1.1) << r.describe();
  // The float nearest 0.1 lies above it: the lower bound is the float below.
  Result p = run({"eval", "--expr", "x", "--box", "0.1,0.1,0,0,0,0", "--validate"});
  ASSERT_EQ(p.code(), 0) << p.describe();
  Enclosure t = parse_enclosure(p.out);
  ASSERT_TRUE(t.ok && !t.empty) << p.describe();
  EXPECT_EQ(static_cast<float>(t.lo), std::nextafter(0.1f, 0.0f)) << p.describe();
  EXPECT_EQ(static_cast<float>(t.hi), 0.1f) << p.describe();
}

TEST_F(CliEval, MalformedFormula) {
  for (bool cpu : {false, true}) {
    Result r = run({"eval", "--expr", "1 + * x", "--box", "0,1,0,1,0,1", cpu ? "--cpu" : "--validate"});
    expect_error(r, 3, {"formula", "column"});
    expect_caret(r, "1 + * x", 5);
  }
}

// --- render --------------------------------------------------------------------

struct ImageInfo {
  bool ok = false;
  int width = 0, height = 0, channels = 0;
  std::vector<std::string> names;
  std::vector<float> pixels;  // float, all channels
  std::string error;
};

ImageInfo read_image(const fs::path& p) {
  ImageInfo info;
  auto in = OIIO::ImageInput::open(p.string());
  if (!in) {
    info.error = OIIO::geterror();
    return info;
  }
  const OIIO::ImageSpec& spec = in->spec();
  info.width = spec.width;
  info.height = spec.height;
  info.channels = spec.nchannels;
  info.names = spec.channelnames;
  info.pixels.resize(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  info.ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, info.pixels.data());
  if (!info.ok) info.error = in->geterror();
  in->close();
  return info;
}

// The number after `"key":` in a JSON text, or NaN.
double json_number(const std::string& json, const std::string& key) {
  size_t k = json.find("\"" + key + "\"");
  if (k == std::string::npos) return NAN;
  size_t colon = json.find(':', k);
  if (colon == std::string::npos) return NAN;
  const char* p = json.c_str() + colon + 1;
  char* end = nullptr;
  double v = std::strtod(p, &end);
  return end == p ? NAN : v;
}

const char* const kSphereScene = R"(# a unit sphere seen from +z
[surface]
f = "x^2 + y^2 + z^2 - 1"
bounds = [-2, 2, -2, 2, -2, 2]

[camera]
eye = [0, 0, 4]
target = [0, 0, 0]
up = [0, 1, 0]
fovy = 40

[image]
width = 32
height = 32
)";

using CliRender = CliTest;

TEST_F(CliRender, WritesPngExrAndStats) {
  fs::path png = path("a.png"), exr = path("a.exr"), json = path("a.json");
  Result r = run({"render", "--width", "48", "--height", "32", "-o", png.string(), "--exr", exr.string(), "--stats",
                  json.string(), "--validate"});
  ASSERT_TRUE(r.exited()) << r.describe();
  ASSERT_EQ(r.code(), 0) << r.describe();
  EXPECT_TRUE(contains(r.out, "wrote")) << r.describe();
  EXPECT_TRUE(contains(r.out, png.string())) << r.describe();
  EXPECT_TRUE(contains(r.out, "48x32")) << r.describe();

  ImageInfo p = read_image(png);
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.width, 48);
  EXPECT_EQ(p.height, 32);
  EXPECT_GE(p.channels, 3);

  ImageInfo e = read_image(exr);
  ASSERT_TRUE(e.ok) << e.error;
  EXPECT_EQ(e.width, 48);
  EXPECT_EQ(e.height, 32);
  EXPECT_EQ(e.names, (std::vector<std::string>{"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"}));
  // The default torus fills the middle of the view: some pixel is hit.
  if (e.names.size() == 8) {
    int hits = 0;
    for (size_t i = 0; i < e.pixels.size(); i += 8) hits += e.pixels[i + 3] > 0.0f && std::isfinite(e.pixels[i + 4]);
    EXPECT_GT(hits, 0);
  }

  std::string js = read_file(json);
  ASSERT_FALSE(js.empty()) << json;
  for (const char* key : {"device_ms", "wall_ms", "interval_evals", "point_evals", "undecided", "passes",
                          "beams_per_level", "probe_resolved", "fallback_pixels", "device", "driver"})
    EXPECT_TRUE(contains(js, std::string("\"") + key + "\"")) << "stats lack " << key << "\n" << js;
  EXPECT_GT(json_number(js, "interval_evals"), 0.0) << js;
  EXPECT_GE(json_number(js, "device_ms"), 0.0) << js;
  EXPECT_GT(json_number(js, "wall_ms"), 0.0) << js;
}

TEST_F(CliRender, SceneFileAndOverrides) {
  fs::path scene = write("sphere.toml", kSphereScene);
  // The scene as written: the sphere's front is 3 from the eye.
  {
    Result r = run({"render", scene.string(), "-o", path("s.png").string(), "--exr", path("s.exr").string(),
                    "--validate"});
    ASSERT_EQ(r.code(), 0) << r.describe();
    EXPECT_TRUE(contains(r.out, "wrote")) << r.describe();
    EXPECT_TRUE(contains(r.out, "32x32")) << r.describe();
    ImageInfo e = read_image(path("s.exr"));
    ASSERT_TRUE(e.ok) << e.error;
    ASSERT_EQ(e.width, 32);
    ASSERT_EQ(e.height, 32);
    ASSERT_EQ(e.channels, 8);
    size_t c = (16u * 32u + 16u) * 8u;  // pixel (16, 16), next to the centre
    EXPECT_GT(e.pixels[c + 3], 0.99f);
    EXPECT_NEAR(e.pixels[c + 4], 3.0, 0.02);
    EXPECT_GT(e.pixels[c + 7], 0.99f);  // the normal faces the eye (+z)
    size_t corner = 0;                  // pixel (0, 0) misses: Z = +inf, A = 0
    EXPECT_EQ(e.pixels[corner + 3], 0.0f);
    EXPECT_TRUE(std::isinf(e.pixels[corner + 4]) && e.pixels[corner + 4] > 0);
    ImageInfo p = read_image(path("s.png"));
    ASSERT_TRUE(p.ok) << p.error;
    EXPECT_EQ(p.width, 32);
    EXPECT_EQ(p.height, 32);
  }
  // --expr replaces the formula (a sphere of radius 0.5: front at 3.5),
  // --bpp 4 the beams per pixel, --width/--height the size.
  {
    Result r = run({"render", scene.string(), "--expr", "x^2 + y^2 + z^2 - 0.25", "--bpp", "4", "--width", "24",
                    "--height", "20", "-o", path("t.png").string(), "--exr", path("t.exr").string(), "--stats",
                    path("t.json").string(), "--validate"});
    ASSERT_EQ(r.code(), 0) << r.describe();
    EXPECT_TRUE(contains(r.out, "24x20")) << r.describe();
    EXPECT_TRUE(contains(r.out, "4 beams/pixel")) << r.describe();
    ImageInfo e = read_image(path("t.exr"));
    ASSERT_TRUE(e.ok) << e.error;
    ASSERT_EQ(e.width, 24);
    ASSERT_EQ(e.height, 20);
    ASSERT_EQ(e.channels, 8);
    size_t c = (10u * 24u + 12u) * 8u;
    EXPECT_GT(e.pixels[c + 3], 0.99f);
    EXPECT_NEAR(e.pixels[c + 4], 3.5, 0.02);
    std::string js = read_file(path("t.json"));
    EXPECT_EQ(json_number(js, "beams_per_pixel"), 4.0) << js;
    EXPECT_EQ(json_number(js, "width"), 24.0) << js;
    EXPECT_EQ(json_number(js, "height"), 20.0) << js;
  }
}

TEST_F(CliRender, DefaultOutputNextToWorkingDirectory) {
  // Without -o the picture goes to out/STEM.png (here in the temporary cwd).
  fs::path scene = write("ball.toml", kSphereScene);
  Result r = run({"render", scene.string(), "--width", "16", "--height", "16", "--validate"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  EXPECT_TRUE(contains(r.out, "wrote")) << r.describe();
  ImageInfo p = read_image(path("out/ball.png"));
  ASSERT_TRUE(p.ok) << p.error << "\n" << r.describe();
  EXPECT_EQ(p.width, 16);
}

// The default method is covered above; the other one by name.
TEST_F(CliRender, OtherMethod) {
  for (const char* m : {"ray", "sample", "analytic"}) {
    Result r = run({"render", "--method", m, "--width", "16", "--height", "12", "-o", path(std::string(m) + ".png").string(),
                    "--validate"});
    ASSERT_EQ(r.code(), 0) << r.describe();
    EXPECT_TRUE(contains(r.out, std::string("method ") + m)) << r.describe();
    ImageInfo p = read_image(path(std::string(m) + ".png"));
    ASSERT_TRUE(p.ok) << p.error;
    EXPECT_EQ(p.width, 16);
    EXPECT_EQ(p.height, 12);
  }
}

// The analytic method takes polynomials of degree <= 4 only: another
// formula is the formula's error, at the node that leaves the method.
TEST_F(CliRender, AnalyticRefusesOtherFormulas) {
  const std::string f = "x^2 + y^2 + sqrt(z^2 + 1) - 2";
  Result r = run({"render", "--method", "analytic", "--expr", f, "--width", "8", "--height", "8", "-o",
                  path("a.png").string()});
  expect_error(r, 3, {"analytic", "'sqrt' of a non-constant", "degree at most 4"});
  expect_caret(r, f, 13);
  const std::string quintic = "x^2 + y^2*z^3 - 1";
  r = run({"render", "--method", "analytic", "--expr", quintic, "-o", path("b.png").string()});
  expect_error(r, 3, {"analytic", "degree 5"});
}

// The quality knobs: flags, the scene's [render] table, and flags over keys.
TEST_F(CliRender, QualityKnobsAsFlagsAndSceneKeys) {
  // Flags for each method's knobs are accepted.
  for (std::vector<std::string> knobs :
       {std::vector<std::string>{"--method", "sample", "--samples", "64", "--depth-tol", "1e-5"},
        {"--method", "ray", "--depth-tol", "0.0001", "--budget", "2000"},
        {"--method", "beam", "--tile", "8", "--budget", "4000", "--precision", "2"}}) {
    std::vector<std::string> args{"render", "--width", "16", "--height", "12", "-o", path("k.png").string(),
                                  "--stats", path("k.json").string(), "--validate"};
    args.insert(args.end(), knobs.begin(), knobs.end());
    Result r = run(args);
    ASSERT_EQ(r.code(), 0) << r.describe();
    EXPECT_TRUE(contains(r.out, "method " + knobs[1])) << r.describe();
  }
  // The sample method counts point evaluations and no interval ones.
  std::string js = read_file(path("k.json"));  // the beam run's
  EXPECT_GT(json_number(js, "interval_evals"), 0.0) << js;
  Result r = run({"render", "--method", "sample", "--width", "16", "--height", "12", "-o", path("s.png").string(),
                  "--stats", path("s.json").string(), "--validate"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  js = read_file(path("s.json"));
  EXPECT_EQ(json_number(js, "interval_evals"), 0.0) << js;
  EXPECT_GT(json_number(js, "point_evals"), 0.0) << js;

  // A scene's [render] table picks the method; a flag overrides it.
  fs::path scene = write("knobs.toml", std::string(kSphereScene) + "\n[render]\nmethod = \"sample\"\nsamples = 32\n");
  r = run({"render", scene.string(), "-o", path("a.png").string(), "--validate"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  EXPECT_TRUE(contains(r.out, "method sample")) << r.describe();
  r = run({"render", scene.string(), "--method", "ray", "-o", path("b.png").string(), "--validate"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  EXPECT_TRUE(contains(r.out, "method ray")) << r.describe();
  // A bad key in the file names the file and the key (even with a flag for
  // it: the file itself is broken).
  fs::path bad = write("bad.toml", std::string(kSphereScene) + "\n[render]\nsamples = 1\n");
  expect_error(run({"render", bad.string(), "-o", path("c.png").string(), "--validate"}), 4,
               {"bad.toml", "render.samples", "between 2 and 65536"});
  expect_error(run({"render", bad.string(), "--samples", "8", "-o", path("c.png").string(), "--validate"}), 4,
               {"bad.toml", "render.samples"});
}

TEST_F(CliRender, HelpListsTheKnobs) {
  Result r = run({"render", "--help"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  for (const char* w : {"usage", "--method beam|ray|sample", "--samples", "--depth-tol", "--budget", "--tile",
                        "--precision", "[render]"})
    EXPECT_TRUE(contains(r.out, w)) << "render --help lacks '" << w << "'\n" << r.describe();
  Result top = run({"--help"});
  EXPECT_TRUE(contains(top.out, "sample")) << top.describe();
  // Both list every knob flag of the table.
  for (const beamcast::KnobInfo& k : beamcast::kKnobs) {
    if (k.flag.empty()) continue;
    EXPECT_TRUE(contains(r.out, std::string(k.flag) + " " + std::string(k.metavar))) << k.flag << "\n" << r.describe();
    EXPECT_TRUE(contains(top.out, "[" + std::string(k.flag) + " ")) << k.flag << "\n" << top.describe();
  }
  // The README's table, printed for regenerating it.
  Result md = run({"render", "--help-knobs-markdown"});
  ASSERT_EQ(md.code(), 0) << md.describe();
  EXPECT_EQ(md.out, beamcast::knobs_markdown());
}

// --- bad input: a message and an exit code, never a crash --------------------------

using CliErrors = CliTest;

TEST_F(CliErrors, QualityKnobsOutOfRange) {
  const std::string png = path("a.png").string();
  // A flag out of range is a usage error naming the flag (the scene is fine).
  expect_error(run({"render", "--samples", "0", "-o", png, "--validate"}), 2,
               {"--samples: must be between 2 and 65536, got 0"});
  expect_error(run({"render", "--samples", "1", "-o", png, "--validate"}), 2, {"--samples", "got 1"});
  expect_error(run({"render", "--samples", "many", "-o", png, "--validate"}), 2, {"--samples", "integer"});
  expect_error(run({"render", "--tile", "12", "-o", png, "--validate"}), 2,
               {"--tile: must be a power of two from 1 to 1024, got 12"});
  expect_error(run({"render", "--budget", "0", "-o", png, "--validate"}), 2, {"--budget: must be between 1 and"});
  expect_error(run({"render", "--precision", "0", "-o", png, "--validate"}), 2, {"--precision: must be between"});
  expect_error(run({"render", "--precision", "fine", "-o", png, "--validate"}), 2, {"--precision", "not a finite number"});
  expect_error(run({"render", "--depth-tol", "1", "-o", png, "--validate"}), 2, {"--depth-tol: must be between"});
  expect_error(run({"render", "--samples"}), 2, {"--samples", "needs a value"});
  EXPECT_FALSE(fs::exists(path("a.png")));
}

// Every knob flag of the table: one past either end of its range is a usage
// error naming the flag, before any Vulkan work.
TEST_F(CliErrors, EveryKnobFlagOutOfRangeNamesTheFlag) {
  const std::string png = path("a.png").string();
  int flags = 0;
  for (const beamcast::KnobInfo& k : beamcast::kKnobs) {
    if (k.flag.empty() || k.type == beamcast::KnobType::Bool) continue;
    ++flags;
    const double step = k.type == beamcast::KnobType::Int ? 1.0 : k.hi;
    for (double v : {k.lo - step, k.hi + step}) {
      const std::string flag(k.flag), text = beamcast::knob_text(k, v);
      const std::string blame = flag + ": must be", got = "got " + text;
      SCOPED_TRACE(flag + " " + text);
      expect_error(run({"render", flag, text, "-o", png, "--validate"}), 2, {blame.c_str(), got.c_str()});
    }
  }
  EXPECT_GE(flags, 5);
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliErrors, MalformedFormulaViaExpr) {
  Result r = run({"render", "--expr", "1 + * x", "--width", "8", "--height", "8", "-o", path("a.png").string(),
                  "--validate"});
  expect_error(r, 3, {"formula error", "column 5"});
  expect_caret(r, "1 + * x", 5);
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliErrors, UnknownFunctionOrVariable) {
  Result r = run({"render", "--expr", "x + w", "--width", "8", "--height", "8", "-o", path("a.png").string(),
                  "--validate"});
  expect_error(r, 3, {"column 5"});
  expect_caret(r, "x + w", 5);
}

TEST_F(CliErrors, BrokenSceneFile) {
  std::string text = kSphereScene;
  text.replace(text.find("fovy = 40"), 9, "fovv = 40");
  fs::path scene = write("bad.toml", text);
  Result r = run({"render", scene.string(), "-o", path("a.png").string(), "--validate"});
  expect_error(r, 4, {"camera.fovv", "unknown key", "bad.toml"});

  fs::path syntax = write("syntax.toml", "[surface\nf = \"x\"\n");
  expect_error(run({"render", syntax.string(), "-o", path("a.png").string(), "--validate"}), 4, {"syntax.toml"});

  std::string wrong_type = kSphereScene;
  wrong_type.replace(wrong_type.find("width = 32"), 10, "width = \"32\"");
  fs::path typed = write("typed.toml", wrong_type);
  expect_error(run({"render", typed.string(), "-o", path("a.png").string(), "--validate"}), 4,
               {"image.width", "integer"});

  fs::path nof = write("nof.toml", "[image]\nwidth = 8\n");
  expect_error(run({"render", nof.string(), "-o", path("a.png").string(), "--validate"}), 4, {"surface.f"});

  // A malformed formula inside a scene file is a formula error.
  std::string badf = kSphereScene;
  badf.replace(badf.find("x^2 + y^2 + z^2 - 1"), 19, "x^2 + + - 1");
  fs::path fbad = write("fbad.toml", badf);
  expect_error(run({"render", fbad.string(), "-o", path("a.png").string(), "--validate"}), 3, {"column"});
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliErrors, MissingSceneFile) {
  Result r = run({"render", path("nope.toml").string(), "-o", path("a.png").string(), "--validate"});
  expect_error(r, 5, {"nope.toml"});
  // A folder is a batch (test_cli_batch.cpp), which -o cannot name.
  expect_error(run({"render", dir_.string(), "-o", path("a.png").string(), "--validate"}), 2, {"-o", "batch"});
}

// A bad size on the command line is a usage error naming the flag (not the
// scene file's image.width, which the user did not write).
TEST_F(CliErrors, ImageSizeOutOfRange) {
  expect_error(run({"render", "--width", "0", "-o", path("a.png").string(), "--validate"}), 2, {"--width", "16384", "0"});
  expect_error(run({"render", "--height", "100000", "-o", path("a.png").string(), "--validate"}), 2,
               {"--height", "100000"});
  expect_error(run({"render", "--bpp", "3", "-o", path("a.png").string(), "--validate"}), 2, {"--bpp", "1 or 4"});
  expect_error(run({"render", "--width", "abc", "-o", path("a.png").string(), "--validate"}), 2,
               {"--width", "integer"});
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliErrors, UsageErrors) {
  expect_error(run({"render", "--frobnicate", "--validate"}), 2, {"unknown option", "--frobnicate"});
  expect_error(run({"render", "-o"}), 2, {"-o", "needs a value"});
  expect_error(run({"frobnicate"}), 2, {"unknown command", "frobnicate", "usage"});
  expect_error(run({"render", "--method", "foo", "-o", path("a.png").string(), "--validate"}), 2,
               {"unknown method", "foo"});
  expect_error(run({"render", "--widen", "slow", "-o", path("a.png").string(), "--validate"}), 2, {"--widen"});
  expect_error(run({"render", "--form", "taylor", "-o", path("a.png").string(), "--validate"}), 2,
               {"--form", "affine or mean-value"});
  // No command at all: the usage on stderr, exit 2; --help: usage on stdout, exit 0.
  Result none = run({});
  EXPECT_EQ(none.code(), 2) << none.describe();
  EXPECT_TRUE(contains(none.err, "usage")) << none.describe();
  Result help = run({"--help"});
  EXPECT_EQ(help.code(), 0) << help.describe();
  EXPECT_TRUE(contains(help.out, "usage")) << help.describe();
  // A command's --help: the usage, not "unknown option".
  for (const char* cmd : {"bench", "compare", "reference", "eval"}) {
    Result h = run({cmd, "--help"});
    EXPECT_EQ(h.code(), 0) << cmd << ": " << h.describe();
    EXPECT_TRUE(contains(h.out, std::string("beamcast ") + cmd)) << cmd << ": " << h.describe();
  }
}

TEST_F(CliErrors, NoSuchDevice) {
  Result r = run({"render", "--device", "99", "--width", "8", "--height", "8", "-o", path("a.png").string(),
                  "--validate"});
  expect_error(r, 2, {"99", "devices:", "0: "});
  Result e = run({"eval", "--expr", "x", "--box", "0,1,0,1,0,1", "--device", "no-such-gpu", "--validate"});
  expect_error(e, 2, {"no-such-gpu", "devices:", "0: "});
}

// Each output (-o, --exr, --stats) into a directory that cannot be created
// is an I/O error (exit 5) naming the path, not an internal error.
TEST_F(CliErrors, UnwritableOutput) {
  expect_error(run({"render", "--width", "8", "--height", "8", "-o", "/proc/nope/a.png", "--validate"}), 5,
               {"/proc/nope/a.png"});
  expect_error(run({"render", "--width", "8", "--height", "8", "-o", path("a.png").string(), "--exr",
                    "/proc/nope/a.exr", "--validate"}),
               5, {"/proc/nope/a.exr"});
  expect_error(run({"render", "--width", "8", "--height", "8", "-o", path("a.png").string(), "--stats",
                    "/proc/nope/a.json", "--validate"}),
               5, {"/proc/nope/a.json"});
}

// --- usage errors that name the flag, before any device work ---------------------
// (These need no Vulkan device: the sanitizer build runs them, Makefile asan-test.)

using CliUsage = CliTest;

TEST_F(CliUsage, EmptyExprNamesTheFlag) {
  const std::string png = path("a.png").string();
  expect_error(run({"render", "--expr", "", "-o", png, "--validate"}), 2, {"--expr", "empty"});
  expect_error(run({"render", "--expr=", "-o", png, "--validate"}), 2, {"--expr", "empty"});
  expect_error(run({"reference", "--expr", ""}), 2, {"--expr", "empty"});
  expect_error(run({"eval", "--expr", "", "--box", "0,1,0,1,0,1", "--cpu"}), 2, {"--expr", "empty"});
  Result r = run({"render", "--expr", "", "-o", png, "--validate"});
  EXPECT_FALSE(contains(r.err, "<built-in>")) << r.describe();
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliUsage, NonNumbersAndTrailingJunkNameTheFlag) {
  const std::string png = path("a.png").string();
  expect_error(run({"render", "--width", "12abc", "-o", png}), 2, {"--width", "integer", "12abc"});
  expect_error(run({"render", "--width", " 12", "-o", png}), 2, {"--width", "integer"});
  expect_error(run({"render", "--height", "1.5", "-o", png}), 2, {"--height", "integer"});
  expect_error(run({"render", "--samples", "16x", "-o", png}), 2, {"--samples", "integer"});
  expect_error(run({"render", "--precision", "0.5x", "-o", png}), 2, {"--precision", "not a finite number"});
  expect_error(run({"render", "--precision", "nan", "-o", png}), 2, {"--precision", "not a finite number"});
  expect_error(run({"render", "--precision", "1e999", "-o", png}), 2, {"--precision", "not a finite number"});
  expect_error(run({"reference", "--rays", "4 ", "-o", path("r.exr").string()}), 2, {"--rays", "integer"});
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliUsage, IntegerOverflowNamesTheFlag) {
  const std::string png = path("a.png").string();
  expect_error(run({"render", "--width", "99999999999999999999", "-o", png}), 2, {"--width", "99999999999999999999"});
  expect_error(run({"render", "--width", "4294967304", "-o", png}), 2, {"--width", "4294967304"});
  expect_error(run({"render", "--budget", "99999999999", "-o", png}), 2, {"--budget", "99999999999"});
  expect_error(run({"render", "--bpp", "-9223372036854775809", "-o", png}), 2, {"--bpp"});
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliUsage, MissingValuesAndStrayValues) {
  const std::string png = path("a.png").string();
  // The value of -o forgotten: not a file called --exr.
  expect_error(run({"render", "-o", "--exr", "x.exr"}), 2, {"-o", "needs a value", "--exr"});
  expect_error(run({"render", "--width", "--validate"}), 2, {"--width", "needs a value", "--validate"});
  expect_error(run({"render", "-o", png, "--width"}), 2, {"--width", "needs a value"});
  expect_error(run({"eval", "--expr", "x", "--box"}), 2, {"--box", "needs a value"});
  expect_error(run({"render", "--validate=1", "-o", png}), 2, {"--validate", "takes no value"});
  expect_error(run({"render", "--widen=", "-o", png}), 2, {"--widen", "empty"});
  expect_error(run({"render", "-o", ""}), 2, {"-o", "empty"});
  expect_error(run({"compare", "a.exr", "b.exr", "--json", ""}), 2, {"--json", "empty"});
  // A negative number is a value, not an unknown option.
  expect_error(run({"render", "--precision", "-1", "-o", png}), 2, {"--precision: must be between"});
  expect_error(run({"render", "--frobnicate=3", "-o", png}), 2, {"unknown option --frobnicate"});
  EXPECT_FALSE(fs::exists(path("a.png")));
}

TEST_F(CliUsage, ArgumentsWhereNoneAreTaken) {
  expect_error(run({"eval", "stray", "--expr", "x", "--box", "0,1,0,1,0,1", "--cpu"}), 2, {"eval", "stray"});
  expect_error(run({"devices", "stray"}), 2, {"devices", "stray"});
  fs::path a = write("a.toml", "[surface]\nf = \"x\"\n"), b = write("b.toml", "[surface]\nf = \"y\"\n");
  expect_error(run({"reference", a.string(), b.string(), "-o", path("a.exr").string()}), 2,
               {"at most one scene file", "b.toml"});
  // Several scenes are a batch (test_cli_batch.cpp), whose outputs one -o cannot name.
  expect_error(run({"render", a.string(), b.string(), "-o", path("a.png").string()}), 2, {"-o", "batch"});
}

TEST_F(CliUsage, ReferenceThreadsAreBounded) {
  const std::string exr = path("r.exr").string();
  expect_error(run({"reference", "--threads", "100000", "-o", exr}), 2, {"--threads", "0 to 256", "100000"});
  expect_error(run({"reference", "--threads", "257", "-o", exr}), 2, {"--threads", "257"});
  expect_error(run({"reference", "--threads", "-1", "-o", exr}), 2, {"--threads", "-1"});
  expect_error(run({"reference", "--threads", "two", "-o", exr}), 2, {"--threads", "integer"});
  expect_error(run({"reference", "--rays", "65", "-o", exr}), 2, {"--rays", "1 to 64"});
  EXPECT_FALSE(fs::exists(exr));
}

TEST_F(CliUsage, BoxSyntax) {
  auto box = [&](const char* b) { return run({"eval", "--expr", "x", "--box", b, "--cpu"}); };
  expect_error(box("0,1,0,1,0,1,"), 2, {"--box", "6 numbers, got 7"});
  expect_error(box("0,1,,1,0,1"), 2, {"--box y0"});
  expect_error(box("0,1,0,1,0,1x"), 2, {"--box z1", "1x"});
  expect_error(box("0,1e999,0,1,0,1"), 2, {"--box x1"});
  expect_error(box("1,0,0,1,0,1"), 2, {"x0 > x1"});
  // In double (--cpu) 1e39 is a bound like any other; on the device it is beyond float.
  Result wide = box("0,1e39,0,0,0,0");
  EXPECT_EQ(wide.code(), 0) << wide.describe();
  expect_error(run({"eval", "--expr", "x", "--box", "0,1e39,0,0,0,0", "--validate"}), 2, {"--box x1", "float"});
  expect_error(run({"eval", "--expr", "x", "--box", "-1e39,0,0,0,0,0", "--validate"}), 2, {"--box x0", "float"});
}

// With --cpu a decimal bound is rounded outward to a double: the double
// nearest 0.1 lies above it, so the box's lower bound is the double below.
TEST_F(CliUsage, EvalBoxRoundsOutwardOnCpu) {
  Result r = run({"eval", "--expr", "x", "--box", "0.1,0.1,0,0,0,0", "--cpu"});
  ASSERT_EQ(r.code(), 0) << r.describe();
  Enclosure e = parse_enclosure(r.out);
  ASSERT_TRUE(e.ok && !e.empty) << r.describe();
  EXPECT_EQ(e.lo, std::nextafter(0.1, 0.0)) << r.describe();
  EXPECT_EQ(e.hi, 0.1) << r.describe();
  Result exact = run({"eval", "--expr", "x", "--box", "0.5,0.5,0,0,0,0", "--cpu"});
  ASSERT_EQ(exact.code(), 0) << exact.describe();
  EXPECT_EQ(lines(exact.out)[0], "[0.5, 0.5]") << exact.describe();
}

// --- devices and the driver ------------------------------------------------------

using CliDevices = CliTest;

TEST_F(CliDevices, ListsDevices) {
  Result r = run({"devices"});
  ASSERT_TRUE(r.exited()) << r.describe();
  ASSERT_EQ(r.code(), 0) << r.describe();
  auto ls = lines(r.out);
  ASSERT_FALSE(ls.empty()) << r.describe();
  bool named = false;
  for (const auto& l : ls) {
    // "INDEX: NAME (TYPE, Vulkan X.Y.Z, DRIVER)"
    size_t colon = l.find(": ");
    if (colon == std::string::npos || colon == 0) continue;
    if (l.find_first_not_of("0123456789") != colon) continue;
    std::string name = l.substr(colon + 2, l.find(" (") - colon - 2);
    if (contains(l, "llvmpipe") || !name.empty()) named = true;
  }
  EXPECT_TRUE(named) << r.describe();
  EXPECT_TRUE(contains(r.out, "Vulkan")) << r.describe();
}

TEST_F(CliDevices, NoDriver) {
  const std::map<std::string, std::string> no_icd = {{"VK_ICD_FILENAMES", "/nonexistent"},
                                                     {"VK_DRIVER_FILES", "/nonexistent"},
                                                     {"BEAMCAST_VALIDATE", "0"}};
  Result r = run({"render", "--width", "8", "--height", "8", "-o", path("a.png").string()}, no_icd);
  expect_error(r, 6, {"mesa-vulkan-drivers"});
  EXPECT_FALSE(fs::exists(path("a.png")));

  Result e = run({"eval", "--expr", "x", "--box", "0,1,0,1,0,1"}, no_icd);
  expect_error(e, 6, {"mesa-vulkan-drivers"});

  // --cpu needs no device.
  Result c = run({"eval", "--expr", "x", "--box", "0,1,0,1,0,1", "--cpu"}, no_icd);
  EXPECT_EQ(c.code(), 0) << c.describe();

  // With validation requested as well: still exit 6 and the hint.
  Result v = run({"render", "--width", "8", "--height", "8", "-o", path("a.png").string(), "--validate"}, no_icd);
  ASSERT_TRUE(v.exited()) << v.describe();
  EXPECT_EQ(v.code(), 6) << v.describe();
  EXPECT_TRUE(contains(v.err, "mesa-vulkan-drivers")) << v.describe();

  Result d = run({"devices"}, no_icd);
  ASSERT_TRUE(d.exited()) << d.describe();
  EXPECT_EQ(d.code(), 6) << d.describe();
  EXPECT_TRUE(contains(d.out + d.err, "mesa-vulkan-drivers")) << d.describe();
}

}  // namespace
