// `beamcast bench --suite models`: the real models (scenes/models/*.toml,
// fidget's tapes in models/) at 512^2 and 1024^2, beamcast beside the peers
// of ../shared/peers/ (fidget's JIT, libfive) in the same run.
//
// Every measurement is a process of its own: beamcast runs itself as a
// worker (`--worker SCENE`) per model and round, rendering every size after
// one compile; a peer runs per model, size and round. So each gets a time
// limit (a model whose compile does not end is stopped, not waited on) and
// its own peak resident memory (wait4): for beamcast that of the process
// that rendered every size, the same on each size's row.
// Rounds: every (model, size) is measured by each renderer in turn, the order
// reversed every other round, so the shared machine's slow and fast spells
// fall on all of them alike; the summary gives medians over rounds and the
// ratios. Threads: beamcast's lavapipe is given LP_NUM_THREADS, the peers
// their thread flag, all the same --threads.
//
// What each time includes: beamcast's frame_ms is the device time of one
// frame (the median of --frames frames after a warm-up frame), its wall_ms
// the same frames' wall time (submission, the wait, the read-back);
// compile_ms the Renderer's construction (pipeline creation and its
// one-pixel warm-up frame). fidget's frame_ms is its "ms/frame", the mean
// of -N frames in one process after the shape is built (JIT compile
// excluded); libfive's the median of its driver's timed Heightmap::render
// calls (tree building excluded).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "app/args.h"
#include "app/bench_common.h"
#include "app/bench_peers.h"
#include "app/commands.h"
#include "expr/expr.h"
#include "image/image_io.h"
#include "render/renderer.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace beamcast::app {

namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Models beamcast does not run unless asked (--skip none, or --skip with
// another list), with the reason the output gives: Prospero's 7591 nodes do
// not compile in a time worth waiting for yet (issue 19's compile work).
// The peers still run them.
const std::map<std::string, std::string> kDefaultSkip = {
    {"prospero", "its compile does not finish in reasonable time yet"}};

// Models of the models folder without a scene in the suite, and why.
const std::map<std::string, std::string> kNotBenchmarked = {
    {"hi.vm", "56 ops in 2D (the letters \"hi\"): a test model"},
    {"quarter.vm", "9 ops in 2D (a quarter disc): a test model"}};

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string num(double v) {
  if (std::isnan(v)) return "";
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}
std::string jnum(double v) { return std::isnan(v) ? "null" : num(v); }
std::string jstr(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) o += c;
  }
  return o + "\"";
}
template <class T>
std::string joined(const std::vector<T>& v, const char* sep) {
  std::ostringstream os;
  os.precision(6);
  for (size_t i = 0; i < v.size(); ++i) os << (i ? sep : "") << v[i];
  return os.str();
}

// ---- the worker: one model at every size, in a process of its own --------

// One Renderer for every size (a frame's size is not compiled in), so the
// model's compile, seconds for the big ones, is paid once a process.
int run_worker(const Args& a) {
  Scene s = load_scene(*a.get("--worker"));
  const int frames = a.get_int("--frames", 5, 1, 100);
  const std::vector<int> sizes = split_ints(a.get("--sizes").value_or("512"), "--sizes");
  s.image.width = s.image.height = sizes.front();
  s.image.beams_per_pixel = 1;
  const size_t nodes = parse(s.formula, s.params).nodes.size();
  const std::unique_ptr<vk::Context> device = open_device(a.get("--device").value_or(""), false);
  auto t0 = std::chrono::steady_clock::now();
  RenderOptions ro;
  ro.beam.pruning = !a.has("--no-pruning");
  Renderer r(*device, s, ro);
  const double compile_ms = ms_since(t0);
  const std::string prefix = *a.get("--out");
  for (int size : sizes) {
    s.image.width = s.image.height = size;
    RenderResult first = r.render(s);  // at the first size its device time still pays lavapipe's lazy compile
    std::vector<RenderResult> runs;
    for (int i = 0; i < frames; ++i) runs.push_back(r.render(s));
    std::vector<double> wall, dev;
    for (const auto& x : runs) wall.push_back(x.stats.wall_ms), dev.push_back(x.stats.device_ms);
    std::sort(runs.begin(), runs.end(),
              [](const RenderResult& x, const RenderResult& y) { return x.stats.device_ms < y.stats.device_ms; });
    const RenderResult& med = runs[runs.size() / 2];
    const RenderStats& m = med.stats;
    const double px = static_cast<double>(size) * size;
    // Evaluated ops per interval evaluation, per grid: where the casts
    // prune, the ops their evaluations ran (the beams' region evaluations
    // among them) over those evaluations, else the whole model's nodes.
    std::vector<double> ops_per_eval;
    for (size_t l = 0; l < m.interval_evals_per_level.size(); ++l) {
      const uint64_t e = m.interval_evals_per_level[l];
      if (m.ops_per_level.empty()) {
        ops_per_eval.push_back(e ? static_cast<double>(nodes) : 0.0);
        continue;
      }
      const uint64_t all = e + m.prune_evals_per_level[l];  // the beams' region evaluations too
      ops_per_eval.push_back(all ? static_cast<double>(m.ops_per_level[l]) / static_cast<double>(all) : 0.0);
    }
    uint64_t hits = 0;
    for (size_t k = 0; k < px; ++k) hits += med.frame.rgba[4 * k + 3] > 0.0f;
    std::ostringstream os;
    os.precision(9);
    os << "nodes " << nodes << "\ncompile_ms " << compile_ms << "\nfirst_frame_ms " << first.stats.wall_ms
       << "\nframe_ms " << m.device_ms << "\nwall_ms " << median(wall) << "\nframes_ms " << joined(dev, ";")
       << "\ninterval_evals_per_px " << m.interval_evals / px << "\nmean_value_evals_per_px "
       << m.mean_value_evals / px << "\npoint_evals_per_px " << m.point_evals / px << "\ninterval_evals_by_level "
       << joined(m.interval_evals_per_level, ";") << "\nbeams_by_level " << joined(m.beams_per_level, ";")
       << "\nops_per_eval_by_level " << joined(ops_per_eval, ";") << "\nfull_ops "
       << (m.full_ops ? static_cast<double>(m.full_ops) : static_cast<double>(nodes)) << "\npruning "
       << (m.ops_per_level.empty() ? 0 : 1) << "\npool_used 0\ndevice_memory_mb "
       << m.device_memory_bytes / 1048576.0 << "\nundecided " << m.undecided << "\ncovered_px " << hits << "\n";
    write_text_file(prefix + "_" + std::to_string(size) + ".txt", os.str());
    if (a.has("--images")) write_color_image(med.frame, prefix + "_" + std::to_string(size) + ".png");
  }
  return 0;
}

std::map<std::string, std::string> read_kv(const std::string& path) {
  std::map<std::string, std::string> kv;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    size_t sp = line.find(' ');
    if (sp != std::string::npos) kv[line.substr(0, sp)] = line.substr(sp + 1);
  }
  return kv;
}

// ---- the suite --------------------------------------------------------------

struct Model {
  std::string name, scene, tape;  // tape: the file the peers read
  size_t nodes = 0;
  std::string skip;  // why beamcast does not run it (empty: it does)
};

struct Row {
  std::string tool, scene;
  int size = 0, round = 0;
  std::string status = "ok", note;  // ok | timed out | failed | skipped | absent
  double frame_ms = kNaN, wall_ms = kNaN, process_ms = kNaN, compile_ms = kNaN, first_frame_ms = kNaN;
  double peak_rss_mb = kNaN, device_memory_mb = kNaN, pool_used = kNaN;
  double interval_pp = kNaN, mean_value_pp = kNaN, point_pp = kNaN;
  double nodes = kNaN, covered_px = kNaN, full_ops = kNaN, pruning = kNaN;
  std::string frames_ms, interval_evals_by_level, beams_by_level, ops_per_eval_by_level;
};

double kv_num(const std::map<std::string, std::string>& kv, const char* key) {
  auto it = kv.find(key);
  return it == kv.end() ? kNaN : std::strtod(it->second.c_str(), nullptr);
}

std::string tail(const std::string& s) {
  std::string t = s.size() > 300 ? s.substr(s.size() - 300) : s;
  for (char& c : t)
    if (c == '\n' || c == ',') c = ' ';
  return t;
}

const char* kCsvHeader =
    "tool,scene,size,round,status,frame_ms,wall_ms,process_ms,compile_ms,first_frame_ms,peak_rss_mb,"
    "device_memory_mb,interval_evals_per_px,mean_value_evals_per_px,point_evals_per_px,nodes,"
    "ops_per_eval_by_level,interval_evals_by_level,beams_by_level,pool_used,covered_px,frames_ms,full_ops,pruning,"
    "note";

std::string csv_row(const Row& r) {
  std::ostringstream os;
  os << r.tool << "," << r.scene << "," << r.size << "," << r.round << "," << r.status << "," << num(r.frame_ms)
     << "," << num(r.wall_ms) << "," << num(r.process_ms) << "," << num(r.compile_ms) << "," << num(r.first_frame_ms)
     << "," << num(r.peak_rss_mb) << "," << num(r.device_memory_mb) << "," << num(r.interval_pp) << ","
     << num(r.mean_value_pp) << "," << num(r.point_pp) << "," << num(r.nodes) << "," << r.ops_per_eval_by_level
     << "," << r.interval_evals_by_level << "," << r.beams_by_level << "," << num(r.pool_used) << ","
     << num(r.covered_px) << "," << r.frames_ms << "," << num(r.full_ops) << "," << num(r.pruning) << ","
     << tail(r.note);
  return os.str();
}

std::string json_row(const Row& r) {
  auto list = [](const std::string& s) { return "[" + (s.empty() ? "" : joined(split(s), ", ")) + "]"; };
  auto semis = [](std::string s) {
    std::replace(s.begin(), s.end(), ';', ',');
    return s;
  };
  std::ostringstream os;
  os << "{\"tool\": " << jstr(r.tool) << ", \"scene\": " << jstr(r.scene) << ", \"size\": " << r.size
     << ", \"round\": " << r.round << ", \"status\": " << jstr(r.status) << ", \"frame_ms\": " << jnum(r.frame_ms)
     << ", \"wall_ms\": " << jnum(r.wall_ms) << ", \"process_ms\": " << jnum(r.process_ms)
     << ", \"compile_ms\": " << jnum(r.compile_ms) << ", \"first_frame_ms\": " << jnum(r.first_frame_ms)
     << ", \"peak_rss_mb\": " << jnum(r.peak_rss_mb) << ", \"device_memory_mb\": " << jnum(r.device_memory_mb)
     << ", \"interval_evals_per_px\": " << jnum(r.interval_pp) << ", \"mean_value_evals_per_px\": "
     << jnum(r.mean_value_pp) << ", \"point_evals_per_px\": " << jnum(r.point_pp) << ", \"nodes\": "
     << jnum(r.nodes) << ", \"ops_per_eval_by_level\": " << list(semis(r.ops_per_eval_by_level))
     << ", \"interval_evals_by_level\": " << list(semis(r.interval_evals_by_level))
     << ", \"beams_by_level\": " << list(semis(r.beams_by_level)) << ", \"pool_used\": " << jnum(r.pool_used)
     << ", \"covered_px\": " << jnum(r.covered_px) << ", \"frames_ms\": " << list(semis(r.frames_ms))
     << ", \"full_ops\": " << jnum(r.full_ops) << ", \"pruning\": " << jnum(r.pruning)
     << ", \"note\": " << jstr(r.note) << "}";
  return os.str();
}

// What a failed child said: its first line naming an error, else its first
// line (a backtrace's last lines name nothing).
std::string first_error(const std::string& out) {
  std::istringstream in(out);
  std::string first;
  for (std::string line; std::getline(in, line);) {
    if (first.empty()) first = line;
    if (line.find("rror") != std::string::npos) return tail(line);
  }
  return tail(first);
}

// The outcome of a child that did not end well, as a row's status.
bool failed(const ChildRun& c, Row& row, double limit_s) {
  row.process_ms = c.wall_ms;
  row.peak_rss_mb = c.started ? c.peak_rss_mb : kNaN;
  if (!c.started) {
    row.status = "failed";
    row.note = c.error;
  } else if (c.timed_out) {
    row.status = "timed out";
    row.note = "stopped after the time limit of " + num(limit_s) + " s";
  } else if (c.exit_code != 0) {
    row.status = "failed";
    row.note = "exit " + std::to_string(c.exit_code) + ": " + first_error(c.output);
  } else {
    return false;
  }
  row.peak_rss_mb = kNaN;  // of a process that did not finish its work
  return true;
}

}  // namespace

int cmd_bench_models(int argc, char** argv) {
  Args a(argc, argv, 2,
         {"--suite", "--scenes", "--models", "--sizes", "--frames", "--rounds", "--threads", "--peers", "--skip",
          "--only", "--time-limit", "--out", "--device", "--charts", "--results-md", "--worker"},
         {"--list", "--no-charts", "--images", "--no-pruning", "--compare-pruning"});
  if (a.get("--worker")) return run_worker(a);
  const std::string dir = a.get("--scenes").value_or("scenes");
  const std::string models_dir = a.get("--models").value_or("models");
  const std::vector<int> sizes = split_ints(a.get("--sizes").value_or("512,1024"), "--sizes");
  const int frames = a.get_int("--frames", 5, 1, 100), rounds = a.get_int("--rounds", 3, 1, 50);
  const int threads = a.get_int("--threads", 2, 1, 256);
  const double limit_s = a.get_number("--time-limit", 300.0);
  if (!(limit_s >= 0)) throw Error(ErrorKind::Usage, "--time-limit: expects seconds >= 0 (0: no limit)");
  std::map<std::string, std::string> skip = kDefaultSkip;
  if (auto v = a.get("--skip")) {
    skip.clear();
    for (const std::string& n : split(*v))
      if (n != "none") skip[n] = "on --skip";
  }
  const char* env_peers = std::getenv("BEAMCAST_PEERS");
  const std::string peers_dir = a.get("--peers").value_or(env_peers ? env_peers : "");

  // The plan: every scene of DIR/models, its tape and its size.
  std::vector<Model> models;
  std::error_code ec;
  std::vector<fs::path> files;
  for (const auto& f : fs::directory_iterator(dir + "/models", ec))
    if (f.path().extension() == ".toml") files.push_back(f.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(ErrorKind::Io, "no scenes in " + dir + "/models");
  std::set<std::string> only;
  if (auto v = a.get("--only"))
    for (const std::string& n : split(*v)) only.insert(n);
  for (const fs::path& f : files) {
    Model m{f.stem().string(), f.string(), "", 0, ""};
    if (!only.empty() && !only.count(m.name)) continue;
    Scene s = load_scene(m.scene);
    if (s.model.empty()) throw Error(ErrorKind::Scene, m.scene + ": a scene of the models suite needs [surface] model");
    m.nodes = parse(s.formula, s.params).nodes.size();
    m.tape = s.model_formula.empty() ? s.model : "";  // else written below from the scene's surface
    if (skip.count(m.name)) m.skip = skip[m.name];
    models.push_back(m);
  }
  for (const std::string& n : only)
    if (std::none_of(models.begin(), models.end(), [&](const Model& m) { return m.name == n; }))
      throw Error(ErrorKind::Usage, "--only: no scene '" + n + "' in " + dir + "/models");
  if (a.has("--list")) {  // the plan only: nothing is rendered
    for (const Model& m : models) {
      Scene s = load_scene(m.scene);
      std::printf("scene %s %s model %s nodes %zu%s%s\n", m.name.c_str(), m.scene.c_str(), s.model.c_str(), m.nodes,
                  m.skip.empty() ? "" : " skipped: ", m.skip.c_str());
    }
    for (const auto& f : fs::directory_iterator(models_dir, ec))
      if (f.path().extension() == ".vm" && kNotBenchmarked.count(f.path().filename().string()))
        std::printf("model %s not benchmarked: %s\n", f.path().string().c_str(),
                    kNotBenchmarked.at(f.path().filename().string()).c_str());
    return 0;
  }

  const std::string out = a.get("--out").value_or("bench/results");
  for (const char* ext : {".json", ".csv"}) check_output_path(out + "/models" + ext);
  if (auto md = a.get("--results-md")) check_output_path(*md);
  const std::string raw = out + "/raw";
  fs::create_directories(raw, ec);
  for (Model& m : models)
    if (m.tape.empty()) {  // the peers read a file: the scene's whole surface as a tape
      Scene s = load_scene(m.scene);
      m.tape = raw + "/models_" + m.name + ".vm";
      write_text_file(m.tape, expr_to_vm(parse(s.formula, s.params)));
    }
  Peer fidget = find_fidget(peers_dir), libfive = find_libfive(peers_dir);

  // The device's name and driver, for the record (the workers open their own).
  const std::unique_ptr<vk::Context> device = open_device(a.get("--device").value_or(""), false);
  std::printf("beamcast bench --suite models on %s (%s): %zu models x %zu sizes x %d rounds, %d frames, %d threads, "
              "time limit %g s\n",
              device->info().name.c_str(), device->info().driver.c_str(), models.size(), sizes.size(), rounds, frames,
              threads, limit_s);
  for (const Peer* p : {&fidget, &libfive})
    std::printf("  %s: %s\n", p->name.c_str(), p->absent.empty() ? (p->exe + " (" + p->commit + ")").c_str()
                                                                 : ("absent: " + p->absent).c_str());
  std::printf("  pruning: each beam's choices over its search region, narrowed per search segment (no pool yet: pool_used is 0)%s\n",
              a.has("--compare-pruning") ? "; beamcast-np: pruning off" : "");
  for (const Model& m : models)
    if (!m.skip.empty())
      std::printf("  %s: beamcast skipped (%s); --skip none runs it under the time limit\n", m.name.c_str(),
                  m.skip.c_str());
  std::printf("%-10s %5s %-8s %2s %-9s %10s %10s %10s %9s %8s\n", "model", "size", "tool", "r", "status", "frame ms",
              "wall ms", "compile ms", "peak MB", "iv/px");
  std::fflush(stdout);

  std::vector<Row> rows;
  auto print = [](const Row& r) {
    const bool why = r.status != "ok" && !r.note.empty();
    std::printf("%-10s %5d %-8s %2d %-9s %10.1f %10.1f %10.1f %9.0f %8.2f%s%s\n", r.scene.c_str(), r.size,
                r.tool.c_str(), r.round, r.status.c_str(), r.frame_ms, r.wall_ms, r.compile_ms, r.peak_rss_mb,
                r.interval_pp, why ? "  " : "", why ? r.note.c_str() : "");
    std::fflush(stdout);
  };
  // Written after every round too, so a run stopped by hand keeps its
  // finished rounds.
  const std::string json_path = out + "/models.json";
  auto write_outputs = [&](int rounds_done, bool final) {
    // Summary: per model and size, the medians over rounds and the ratios.
    std::ostringstream summary_js;
    if (final)
      std::printf("\n%-10s %5s %12s %12s %12s %12s %12s %9s %12s\n", "model", "size", "beam dev ms", "beam wall ms",
                  "fidget ms", "libfive ms", "compile ms", "fidget/beam", "unpruned ms");
    bool first_summary = true;
    for (const Model& m : models)
      for (int size : sizes) {
        std::map<std::string, std::vector<double>> v;
        for (const Row& r : rows)
          if (r.scene == m.name && r.size == size && r.status == "ok") {
            v[r.tool + "/frame"].push_back(r.frame_ms);
            v[r.tool + "/wall"].push_back(r.wall_ms);
            v[r.tool + "/compile"].push_back(r.compile_ms);
            v[r.tool + "/rss"].push_back(r.peak_rss_mb);
          }
        auto med = [&](const std::string& k) { return v.count(k) ? median(v[k]) : kNaN; };
        double b = med("beamcast/frame"), bw = med("beamcast/wall"), f = med("fidget/frame"), l = med("libfive/frame");
        const double np = med("beamcast-np/frame");
        if (final)
          std::printf("%-10s %5d %12.1f %12.1f %12.1f %12.1f %12.0f %9.2f %12.1f\n", m.name.c_str(), size, b, bw, f,
                      l, med("beamcast/compile"), f / b, np);
        summary_js << (first_summary ? "" : ",\n") << "    {\"scene\": " << jstr(m.name) << ", \"size\": " << size
                   << ", \"nodes\": " << m.nodes << ", \"beamcast_frame_ms\": " << jnum(b)
                   << ", \"beamcast_wall_ms\": " << jnum(bw) << ", \"beamcast_compile_ms\": "
                   << jnum(med("beamcast/compile")) << ", \"beamcast_peak_rss_mb\": " << jnum(med("beamcast/rss"))
                   << ", \"fidget_ms\": " << jnum(f) << ", \"fidget_peak_rss_mb\": " << jnum(med("fidget/rss"))
                   << ", \"libfive_ms\": " << jnum(l) << ", \"libfive_peak_rss_mb\": " << jnum(med("libfive/rss"))
                   << ", \"beamcast_unpruned_frame_ms\": " << jnum(np) << ", \"fidget_over_beamcast\": " << jnum(f / b) << ", \"fidget_over_beamcast_wall\": "
                   << jnum(f / bw) << ", \"libfive_over_beamcast\": " << jnum(l / b)
                   << ", \"rounds_ok\": {\"beamcast\": " << v["beamcast/frame"].size()
                   << ", \"fidget\": " << v["fidget/frame"].size() << ", \"libfive\": " << v["libfive/frame"].size()
                   << "}, \"skipped\": " << jstr(m.skip) << "}";
        first_summary = false;
      }

    std::ostringstream cmdline;
    for (int i = 0; i < argc; ++i) cmdline << (i ? " " : "") << (i == 0 ? "build/beamcast" : argv[i]);
    std::ostringstream js, csv;
    js << "{\n" << run_metadata_json(*device) << ",\n  \"suite\": \"models\",\n  \"command\": " << jstr(cmdline.str())
       << ",\n  \"sizes\": [" << joined(sizes, ", ") << "],\n  \"frames\": " << frames << ",\n  \"rounds\": " << rounds_done
       << ",\n  \"threads\": " << threads << ",\n  \"time_limit_s\": " << limit_s
       << ",\n  \"load_average\": " << jstr(shell_line("cut -d' ' -f1-3 /proc/loadavg"))
       << ",\n  \"peers\": {\"fidget\": {\"exe\": " << jstr(fidget.exe) << ", \"commit\": " << jstr(fidget.commit)
       << ", \"absent\": " << jstr(fidget.absent) << ", \"command\": "
       << jstr("fidget-cli render3d -i TAPE -s SIZE --isometric --eval jit -t THREADS --mode heightmap -N FRAMES")
       << "}, \"libfive\": {\"exe\": " << jstr(libfive.exe) << ", \"commit\": " << jstr(libfive.commit)
       << ", \"absent\": " << jstr(libfive.absent) << ", \"command\": " << jstr("lf_vm TAPE SIZE THREADS FRAMES")
       << "}},\n  \"pool\": \"absent: each beam records its choices over its search region, narrowed at each "
          "search segment's root, and keeps them in registers, so pool_used is 0; ops_per_eval_by_level is the mean of the ops a grid's evaluations ran "
          "where it prunes (full_ops: an unpruned evaluation's), else the model's nodes\",\n  \"measures\": {\"frame_ms\": \"beamcast: device time of one frame, the "
          "median of the frames after a warm-up frame; fidget: its ms/frame, the mean of -N frames in one process "
          "after the shape is built; libfive: the median of the driver's timed Heightmap::render calls\", "
          "\"wall_ms\": \"beamcast: wall time of the same frames (submission, wait, read-back); the peers: as "
          "frame_ms\", \"compile_ms\": \"beamcast: the Renderer's construction (pipelines and a one-pixel warm-up "
          "frame)\", \"first_frame_ms\": \"beamcast: wall time of the first frame (lavapipe compiles each pipeline "
          "at its first dispatch)\", \"peak_rss_mb\": \"peak resident memory of the process (wait4); beamcast's process renders every "
          "size after one compile, so its figure (and compile_ms, process_ms) is the same on each size's row\"},\n"
       << "  \"models\": {";
    for (size_t i = 0; i < models.size(); ++i)
      js << (i ? ", " : "") << jstr(models[i].name) << ": {\"scene\": " << jstr(models[i].scene)
         << ", \"tape\": " << jstr(models[i].tape) << ", \"nodes\": " << models[i].nodes
         << ", \"skipped\": " << jstr(models[i].skip) << "}";
    js << "},\n  \"summary\": [\n" << summary_js.str() << "\n  ],\n  \"results\": [\n";
    csv << kCsvHeader << "\n";
    for (size_t i = 0; i < rows.size(); ++i) {
      js << "    " << json_row(rows[i]) << (i + 1 < rows.size() ? ",\n" : "\n");
      csv << csv_row(rows[i]) << "\n";
    }
    js << "  ]\n}\n";
    write_text_files({{json_path, js.str()}, {out + "/models.csv", csv.str()}});
    std::printf("%s %s and .csv (%d of %d rounds)\n", final ? "wrote" : "saved", json_path.c_str(), rounds_done,
                rounds);
    std::fflush(stdout);
  };
  std::map<std::string, std::string> given_up;  // (tool/model) -> why later runs are not tried
  std::map<std::string, ChildRun> worker;       // beamcast's process (per tool) of this round and model
  const std::string self = fs::read_symlink("/proc/self/exe", ec).string();
  const std::string thr = std::to_string(threads);
  for (int round = 0; round < rounds; ++round) {
    for (const Model& m : models)
      for (int size : sizes) {
        // beamcast-np: beamcast with pruning off (--compare-pruning).
        std::vector<std::string> tools = {"beamcast", "fidget", "libfive"};
        if (a.has("--compare-pruning")) tools.insert(tools.begin() + 1, "beamcast-np");
        if (round % 2) std::reverse(tools.begin(), tools.end());
        for (const std::string& tool : tools) {
          Row row{tool, m.name, size, round};
          const std::string key = tool + "/" + m.name, stem = raw + "/models_" + tool + "_" + m.name + "_" +
                                                             std::to_string(size);
          const std::string image = round == 0 ? stem + ".png" : "";
          const Peer* peer = tool == "fidget" ? &fidget : tool == "libfive" ? &libfive : nullptr;
          const bool unpruned = tool == "beamcast-np";
          if (peer && !peer->absent.empty()) {
            if (round == 0 && &m == &models.front() && size == sizes.front()) {
              row.status = "absent";
              row.note = peer->absent;
              rows.push_back(row);
            }
            continue;
          }
          if (!peer && !m.skip.empty()) {
            if (round == 0) {
              row.status = "skipped";
              row.note = m.skip;
              rows.push_back(row);
              print(row);
            }
            continue;
          }
          if (given_up.count(key)) continue;
          ChildRun c;
          if (!peer) {
            // One process for every size (one compile): run at the first
            // size's turn, its rows handed out at each size's.
            const std::string prefix = raw + "/models_" + tool + "_" + m.name;
            if (size == sizes.front()) {
              std::vector<std::string> cmd = {self, "bench", "--suite", "models", "--worker", m.scene, "--sizes",
                                              joined(sizes, ","), "--frames", std::to_string(frames), "--out", prefix};
              if (auto d = a.get("--device")) cmd.insert(cmd.end(), {"--device", *d});
              if (round == 0) cmd.push_back("--images");
              if (unpruned) cmd.push_back("--no-pruning");
              for (int z : sizes) fs::remove(prefix + "_" + std::to_string(z) + ".txt", ec);
              worker[tool] = run_child(cmd, {{"LP_NUM_THREADS", thr}}, prefix + ".log", limit_s);
            }
            c = worker[tool];
            if (!failed(c, row, limit_s)) {
              auto kv = read_kv(prefix + "_" + std::to_string(size) + ".txt");
              row.frame_ms = kv_num(kv, "frame_ms");
              row.wall_ms = kv_num(kv, "wall_ms");
              row.compile_ms = kv_num(kv, "compile_ms");
              row.first_frame_ms = kv_num(kv, "first_frame_ms");
              row.device_memory_mb = kv_num(kv, "device_memory_mb");
              row.interval_pp = kv_num(kv, "interval_evals_per_px");
              row.mean_value_pp = kv_num(kv, "mean_value_evals_per_px");
              row.point_pp = kv_num(kv, "point_evals_per_px");
              row.nodes = kv_num(kv, "nodes");
              row.pool_used = kv_num(kv, "pool_used");
              row.covered_px = kv_num(kv, "covered_px");
              row.full_ops = kv_num(kv, "full_ops");
              row.pruning = kv_num(kv, "pruning");
              row.frames_ms = kv["frames_ms"];
              row.ops_per_eval_by_level = kv["ops_per_eval_by_level"];
              row.interval_evals_by_level = kv["interval_evals_by_level"];
              row.beams_by_level = kv["beams_by_level"];
              if (std::isnan(row.frame_ms)) row.status = "failed", row.note = "the worker wrote no results";
            }
          } else if (tool == "fidget") {
            std::vector<std::string> cmd = {peer->exe, "render3d", "-i", m.tape, "-s", std::to_string(size),
                                            "--isometric", "--eval", "jit", "-t", thr, "--mode", "heightmap",
                                            "-N", std::to_string(frames)};
            if (!image.empty()) cmd.insert(cmd.end(), {"-o", image});
            c = run_child(cmd, {}, stem + ".log", limit_s);
            if (!failed(c, row, limit_s)) {
              row.frame_ms = row.wall_ms = fidget_ms_per_frame(c.output).value_or(kNaN);
              if (std::isnan(row.frame_ms)) row.status = "failed", row.note = "no ms/frame in: " + tail(c.output);
            }
          } else {
            std::vector<std::string> cmd = {peer->exe, m.tape, std::to_string(size), thr, std::to_string(frames)};
            c = run_child(cmd, {}, stem + ".log", limit_s);
            if (!failed(c, row, limit_s)) {
              row.frame_ms = row.wall_ms = libfive_median_ms(c.output).value_or(kNaN);
              if (std::isnan(row.frame_ms)) row.status = "failed", row.note = "no median in: " + tail(c.output);
            }
          }
          // A model that timed out or failed is not tried again (beamcast's
          // once all its sizes' rows are out).
          if (row.status != "ok" && (peer || size == sizes.back())) given_up[key] = row.status;
          rows.push_back(row);
          print(row);
        }
      }
    if (round + 1 < rounds) write_outputs(round + 1, false);
  }

  write_outputs(rounds, true);
  std::fflush(stdout);
  if (a.has("--no-charts")) return 0;
  return draw_charts(a.get("--charts").value_or("bench/charts.py"), json_path, a.get("--results-md"));
}

}  // namespace beamcast::app
