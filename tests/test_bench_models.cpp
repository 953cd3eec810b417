// `beamcast bench --suite models` (app/bench_models.cpp), cheaply: never
// timing, and never the big models' compile.
//   - its plan (--list) and the repository agree: one scene per file of
//     scenes/models, each on a tape of models/, and every tape of models/
//     either benchmarked or named as left out;
//   - on small tapes at 32^2 and 40^2, with a stand-in for fidget that
//     records how it was called, every row's fields are filled as its tool
//     and status say: beamcast's evaluations, levels, pool, memory and
//     times, the peer's time as it printed it, blanks where a tool has no
//     such figure, a skipped model and an absent peer said so; the peers
//     are called with the same size, threads and view flags; the tape the
//     suite writes for a formula over a model evaluates as the scene's
//     formula does (an independent reading, tests/tape_oracle.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "cli_fixture.h"
#include "cpu/evaluate.h"
#include "expr/expr.h"
#include "scene/scene.h"
#include "tape_oracle.h"

namespace beamcast {
namespace {

namespace fs = std::filesystem;
using test::read_csv;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, sep);) out.push_back(item);
  return out;
}

void write_file(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

fs::path temp_dir() {
  std::string tmpl = (fs::temp_directory_path() / "beamcast-bench-models-XXXXXX").string();
  EXPECT_NE(mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
  return tmpl;
}

TEST(BenchModels, ListAgreesWithTheModelsFolder) {
  const fs::path src = BC_SOURCE_DIR, dir = temp_dir();
  auto r = test::run_beamcast(dir, {"bench", "--suite", "models", "--list", "--scenes", (src / "scenes").string(),
                                    "--models", (src / "models").string()});
  ASSERT_EQ(r.code, 0) << r.describe();
  std::set<std::string> listed, scene_files, tapes_named, tapes_left_out, tapes;
  for (const std::string& line : split(r.out, '\n')) {
    auto w = split(line, ' ');
    if (w.size() >= 5 && w[0] == "scene") {  // scene NAME FILE model TAPE nodes N [skipped: ...]
      listed.insert(w[1]);
      EXPECT_EQ(w[3], "model");
      tapes_named.insert(fs::canonical(src / w[4]).string());
    } else if (w.size() >= 3 && w[0] == "model") {
      EXPECT_EQ(w[2], "not");
      tapes_left_out.insert(fs::canonical(src / w[1]).string());
    }
  }
  for (const auto& f : fs::directory_iterator(src / "scenes" / "models"))
    if (f.path().extension() == ".toml") scene_files.insert(f.path().stem().string());
  for (const auto& f : fs::directory_iterator(src / "models"))
    if (f.path().extension() == ".vm") tapes.insert(fs::canonical(f.path()).string());
  EXPECT_EQ(listed, scene_files);
  std::set<std::string> both = tapes_named;
  for (const auto& t : tapes_left_out) EXPECT_TRUE(both.insert(t).second) << t << " both benchmarked and left out";
  EXPECT_EQ(both, tapes) << "every tape of models/ is benchmarked or named as left out";
  for (const auto& t : tapes_named) EXPECT_EQ(fs::path(t).parent_path(), fs::canonical(src / "models")) << t;
}

TEST(BenchModels, RowsAreFilledConsistently) {
  const fs::path src = BC_SOURCE_DIR, dir = temp_dir();
  const std::string quarter = (src / "models" / "quarter.vm").string(), hi = (src / "models" / "hi.vm").string();
  fs::create_directories(dir / "scenes" / "models");
  auto scene = [&](const std::string& name, const std::string& surface) {
    write_file(dir / "scenes" / "models" / (name + ".toml"),
                     "[surface]\n" + surface + "bounds = [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0]\n[camera]\n"
                     "eye = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\n"
                     "projection = \"orthographic\"\nheight = 2.0\n");
  };
  // A formula over a model (the peers get a tape the suite writes: powers,
  // a negative one, abs and max to translate), and a model alone on --skip
  // (the peers read its file; beamcast does not run it).
  const std::string f = "max(model, z^4 - 0.0016 + 0.001 * (1 + x^2)^-3)";
  scene("slab", "model = \"" + quarter + "\"\nf = \"" + f + "\"\n");
  scene("skipme", "model = \"" + hi + "\"\n");
  // fidget's stand-in: what a real one prints, and its arguments recorded.
  const fs::path fidget = dir / "peers" / "fidget" / "target" / "release" / "fidget-cli";
  fs::create_directories(fidget.parent_path());
  write_file(dir / "peers" / "fidget" / ".commit", "0123456789abcdef\n");
  write_file(fidget, "#!/bin/sh\necho \"$@\" >> '" + (dir / "calls.txt").string() +
                               "'\necho '[INFO] Rendered 1\xc3\x97 at 12.5 ms/frame' >&2\n");
  fs::permissions(fidget, fs::perms::owner_all);

  const int rounds = 1;  // each beamcast run compiles for seconds
  auto r = test::run_beamcast(
      dir,
      {"bench", "--suite", "models", "--scenes", (dir / "scenes").string(), "--models", (src / "models").string(),
       "--peers", (dir / "peers").string(), "--sizes", "32,40", "--rounds", std::to_string(rounds), "--frames", "1",
       "--skip", "skipme", "--out", (dir / "results").string(), "--no-charts"},
      {{"BEAMCAST_CACHE_DIR", (dir / "cache").string()}}, 900);
  ASSERT_EQ(r.code, 0) << r.describe();
  EXPECT_NE(r.out.find("skipme: beamcast skipped"), std::string::npos) << r.out;
  const std::string js = test::slurp(dir / "results" / "models.json");
  for (const char* key : {"\"device\"", "\"driver\"", "\"commit\"", "\"summary\"", "\"pool\"", "\"measures\""})
    EXPECT_NE(js.find(key), std::string::npos) << key;

  std::map<std::string, size_t> nodes;
  for (const char* s : {"slab"}) {
    Scene sc = load_scene((dir / "scenes" / "models" / (std::string(s) + ".toml")).string());
    nodes[s] = parse(sc.formula, sc.params).nodes.size();
  }
  std::map<std::string, int> count;
  for (const auto& row : read_csv(dir / "results" / "models.csv")) {
    const std::string tool = row.at("tool"), scene_name = row.at("scene"), status = row.at("status");
    ++count[tool + "/" + scene_name + "/" + status];
    auto number = [&](const char* k) { return std::stod(row.at(k)); };
    auto blank = [&](const char* k) { EXPECT_EQ(row.at(k), "") << tool << " " << scene_name << " " << k; };
    if (status != "ok") {
      EXPECT_NE(row.at("note"), "") << tool << " " << scene_name << " " << status;
      for (const char* k : {"frame_ms", "wall_ms", "interval_evals_per_px", "pool_used"}) blank(k);
      continue;
    }
    const int size = std::stoi(row.at("size"));
    const double px = static_cast<double>(size) * size;
    EXPECT_TRUE(size == 32 || size == 40);
    EXPECT_GT(number("frame_ms"), 0.0);
    EXPECT_GT(number("wall_ms"), 0.0);
    EXPECT_GT(number("peak_rss_mb"), 0.0);
    EXPECT_GT(number("process_ms"), 0.0);
    if (tool == "fidget") {  // as the stand-in printed it
      EXPECT_EQ(number("frame_ms"), 12.5);
      EXPECT_EQ(number("wall_ms"), 12.5);
      for (const char* k : {"compile_ms", "first_frame_ms", "interval_evals_per_px", "nodes", "ops_per_eval_by_level",
                            "pool_used", "device_memory_mb"})
        blank(k);
      continue;
    }
    ASSERT_EQ(tool, "beamcast");
    EXPECT_NE(scene_name, "skipme");
    EXPECT_GT(number("compile_ms"), 0.0);
    EXPECT_GT(number("first_frame_ms"), 0.0);
    EXPECT_GE(number("process_ms"), number("compile_ms") + number("first_frame_ms"));
    EXPECT_GT(number("device_memory_mb"), 0.0);
    EXPECT_EQ(number("pool_used"), 0.0) << "no pruning pool yet";
    EXPECT_EQ(number("nodes"), static_cast<double>(nodes.at(scene_name)));
    const auto frames = split(row.at("frames_ms"), ';');
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_EQ(std::stod(frames[0]), number("frame_ms")) << "one frame: the median is it";
    // Per grid: the ops an evaluation ran (the whole model, no pruning yet)
    // where there were evaluations; the levels' evaluations are the beam
    // caster's part of all interval evaluations (shading has the rest).
    const auto ops = split(row.at("ops_per_eval_by_level"), ';');
    const auto evals = split(row.at("interval_evals_by_level"), ';');
    const auto beams = split(row.at("beams_by_level"), ';');
    ASSERT_FALSE(evals.empty());
    ASSERT_EQ(ops.size(), evals.size());
    EXPECT_EQ(beams.size(), evals.size());
    double level_evals = 0;
    for (size_t l = 0; l < evals.size(); ++l) {
      const double e = std::stod(evals[l]);
      level_evals += e;
      EXPECT_EQ(std::stod(ops[l]), e > 0 ? static_cast<double>(nodes.at(scene_name)) : 0.0) << "level " << l;
    }
    EXPECT_GT(level_evals, 0.0);
    EXPECT_LE(level_evals / px, number("interval_evals_per_px") + 1e-9);
    EXPECT_GT(number("point_evals_per_px"), 0.0);
    EXPECT_GT(number("covered_px"), 0.0);
    EXPECT_LT(number("covered_px"), px);
  }
  EXPECT_EQ(count["beamcast/slab/ok"], 2 * rounds);
  EXPECT_EQ(count["fidget/slab/ok"], 2 * rounds);
  EXPECT_EQ(count["beamcast/skipme/skipped"], 2) << "one row per size says so";
  EXPECT_EQ(count["fidget/skipme/ok"], 2 * rounds) << "the peers still run a model beamcast skips";
  int libfive_rows = 0, libfive_absent = 0;
  for (const auto& row : read_csv(dir / "results" / "models.csv"))
    if (row.at("tool") == "libfive") ++libfive_rows, libfive_absent += row.at("status") == "absent";
  EXPECT_EQ(libfive_rows, 1);
  EXPECT_EQ(libfive_absent, 1) << "one row says libfive is absent, none pretends it ran";

  // The peer was called with the suite's size, threads and fidget's
  // orthographic default view, on the model's own file or the written tape.
  std::map<std::string, int> calls;
  const std::string slab_tape = (dir / "results" / "raw" / "models_slab.vm").string();
  for (const std::string& line : split(test::slurp(dir / "calls.txt"), '\n')) {
    if (line.empty()) continue;
    EXPECT_NE(line.find("render3d -i "), std::string::npos) << line;
    EXPECT_NE(line.find(" --isometric --eval jit -t 2 --mode heightmap -N 1"), std::string::npos) << line;
    for (const std::string& in : {slab_tape, hi})
      for (const char* s : {"32", "40"})
        if (line.find("-i " + in + " -s " + s + " ") != std::string::npos) ++calls[in + "@" + s];
  }
  for (const char* s : {"32", "40"}) {
    EXPECT_EQ(calls[slab_tape + "@" + s], rounds);
    EXPECT_EQ(calls[hi + "@" + s], rounds);
  }
  // The written tape is the scene's surface: the same values at seeded
  // random points (near the box, and away from the slab's pole-free terms).
  Scene slab = load_scene((dir / "scenes" / "models" / "slab.toml").string());
  const Expr e = parse(slab.formula, slab.params);
  const test::TapeOracle oracle(test::slurp(slab_tape));
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int i = 0; i < 500; ++i) {
    const double x = u(rng), y = u(rng), z = u(rng);
    const double want = eval_point(e, x, y, z), got = oracle(x, y, z);
    EXPECT_NEAR(got, want, 1e-12 * (1 + std::fabs(want))) << x << " " << y << " " << z;
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
}

}  // namespace
}  // namespace beamcast
