// `beamcast bench`: methods side by side in one run, on the same device.
// (The speed-against-accuracy suites quick, gallery, full, stress and tiny are in
// app/bench_accuracy.cpp.)
//   --suite methods (default): beam against ray at 512^2, 1 beam per pixel, on
//     torus, Kummer, Barth sextic, tangle cube and blobs (docs/spec.md §5).
//   --suite tiles: the beam caster's first-grid tile size, 8 to 64 pixels.
// Per configuration: median device time over --frames frames after one
// warm-up frame (the first frame also pays lavapipe's lazy shader compile),
// the configurations' frames interleaved,
// median wall time, evaluations per pixel, device time per pass. Writes
// JSON and CSV into bench/results/ (or --out) with the device, driver and
// commit. A benchmark, never a test: timings on shared machines are noisy,
// so only ratios measured side by side in one run are reported.
#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>

#include "app/args.h"
#include "app/bench_common.h"
#include "app/commands.h"
#include "render/renderer.h"
#include "util/atomic_file.h"

namespace beamcast::app {

namespace {

struct Config {
  std::string label;
  RenderOptions ro;
};

struct Row {
  std::string scene, config;
  double device_ms = 0, wall_ms = 0, compile_ms = 0, interval_pp = 0, mean_value_pp = 0, point_pp = 0;
  uint64_t undecided = 0;
  std::vector<vk::PassTime> passes;  // of the median frame
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Every configuration of one scene, frames interleaved (round i renders
// frame i of each configuration in turn), so that the machine's slow and
// fast spells fall on all of them alike: on a shared machine the same
// frame's time drifts from minute to minute, so configurations measured one
// after the other would compare different spells, not methods.
std::vector<Row> measure(const vk::Context& ctx, const Scene& s, const std::string& name,
                         const std::vector<Config>& configs, int frames) {
  std::vector<std::unique_ptr<Renderer>> renderers;
  std::vector<Row> rows;
  for (const Config& c : configs) {
    auto t0 = std::chrono::steady_clock::now();
    renderers.push_back(std::make_unique<Renderer>(ctx, s, c.ro));
    rows.push_back(Row{name, c.label});
    rows.back().compile_ms = ms_since(t0);
    renderers.back()->render(s);  // warm-up: lavapipe compiles the pipeline at its first dispatch
  }
  std::vector<std::vector<RenderResult>> runs(configs.size());
  for (int i = 0; i < frames; ++i)
    for (size_t k = 0; k < configs.size(); ++k) runs[k].push_back(renderers[k]->render(s));
  const double px = static_cast<double>(s.image.width) * s.image.height;
  for (size_t k = 0; k < configs.size(); ++k) {
    std::sort(runs[k].begin(), runs[k].end(),
              [](const RenderResult& a, const RenderResult& b) { return a.stats.device_ms < b.stats.device_ms; });
    const RenderStats& m = runs[k][runs[k].size() / 2].stats;
    std::vector<double> wall;
    for (const auto& x : runs[k]) wall.push_back(x.stats.wall_ms);
    Row& row = rows[k];
    row.device_ms = m.device_ms;
    row.wall_ms = median(wall);
    row.interval_pp = m.interval_evals / px;
    row.mean_value_pp = m.mean_value_evals / px;
    row.point_pp = m.point_evals / px;
    row.undecided = m.undecided;
    row.passes = m.passes;
  }
  return rows;
}

}  // namespace

int cmd_bench(int argc, char** argv) {
  // The accuracy suites (methods x settings against the CPU reference) live
  // in app/bench_accuracy.cpp.
  for (int i = 2; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--suite") {
      std::string v = argv[i + 1];
      if (v == "quick" || v == "gallery" || v == "full" || v == "stress" || v == "tiny")
        return cmd_bench_accuracy(argc, argv);
      if (v == "models") return cmd_bench_models(argc, argv);
      if (v == "edit") return cmd_bench_edit(argc, argv);
    }
  Args a(argc, argv, 2, {"--suite", "--scenes", "--frames", "--width", "--out", "--device"}, {});
  std::string suite = a.get("--suite").value_or("methods");
  std::string dir = a.get("--scenes").value_or("scenes");
  int frames = a.get_int("--frames", 5), size = a.get_int("--width", 512, 1, kMaxImageSide);
  if (frames < 1 || frames > 100) throw Error(ErrorKind::Usage, "--frames must be in [1, 100]");
  std::vector<std::string> scenes = {"torus", "kummer", "barth", "tangle", "blobs"};
  std::vector<Config> configs;
  if (suite == "methods") {
    Config beam{"beam", {}}, ray{"ray", {}};
    ray.ro.method = Method::Ray;
    configs = {beam, ray};
  } else if (suite == "tiles") {
    for (uint32_t t : {8u, 16u, 32u, 64u}) {
      Config c{"beam tile " + std::to_string(t), {}};
      c.ro.beam.tile = t;
      configs.push_back(c);
    }
  } else {
    throw Error(ErrorKind::Usage, "--suite: unknown suite '" + suite + "' (known: methods, tiles, quick, gallery, full, stress, tiny, models, edit)");
  }
  const std::string out = a.get("--out").value_or("bench/results");
  for (const char* ext : {".json", ".csv"}) check_output_path(out + "/" + suite + ext);  // before the work
  const std::unique_ptr<vk::Context> device = open_device(a.get("--device").value_or(""), false);
  vk::Context& ctx = *device;
  std::printf("beamcast bench --suite %s on %s (%s), %dx%d, median of %d frames\n", suite.c_str(),
              ctx.info().name.c_str(), ctx.info().driver.c_str(), size, size, frames);
  std::printf("%-8s %-14s %10s %10s %10s %9s %9s %9s\n", "scene", "config", "device ms", "wall ms", "compile", "iv/px",
              "mvf/px", "pt/px");
  std::vector<Row> rows;
  for (const std::string& name : scenes) {
    Scene s = load_scene(dir + "/" + name + ".toml");
    s.image.width = s.image.height = size;
    s.image.beams_per_pixel = 1;
    for (const Row& r : measure(ctx, s, name, configs, frames)) {
      std::printf("%-8s %-14s %10.1f %10.1f %10.1f %9.2f %9.2f %9.2f%s\n", r.scene.c_str(), r.config.c_str(),
                  r.device_ms, r.wall_ms, r.compile_ms, r.interval_pp, r.mean_value_pp, r.point_pp,
                  r.undecided ? "  (undecided beams)" : "");
      std::fflush(stdout);
      rows.push_back(r);
    }
  }
  // Ratios against the first configuration of each scene.
  if (suite == "methods") {
    std::printf("\n%-8s %18s %26s\n", "scene", "ray/beam time", "ray/beam interval evals");
    for (size_t i = 0; i + 1 < rows.size(); i += 2)
      std::printf("%-8s %17.2fx %25.2fx\n", rows[i].scene.c_str(), rows[i + 1].device_ms / rows[i].device_ms,
                  rows[i + 1].interval_pp / rows[i].interval_pp);
  }
  std::ostringstream js, csv;
  js.precision(6);
  csv.precision(6);
  js << "{\n" << run_metadata_json(ctx) << ",\n  \"suite\": \"" << suite << "\",\n  \"width\": " << size
     << ",\n  \"height\": " << size << ",\n  \"frames\": " << frames << ",\n  \"results\": [\n";
  csv << "scene,config,device_ms,wall_ms,compile_ms,interval_evals_per_px,mean_value_evals_per_px,point_evals_per_px,"
         "undecided\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    js << "    {\"scene\": \"" << r.scene << "\", \"config\": \"" << r.config << "\", \"device_ms\": " << r.device_ms
       << ", \"wall_ms\": " << r.wall_ms << ", \"compile_ms\": " << r.compile_ms
       << ", \"interval_evals_per_px\": " << r.interval_pp << ", \"mean_value_evals_per_px\": " << r.mean_value_pp
       << ", \"point_evals_per_px\": " << r.point_pp << ", \"undecided\": " << r.undecided << ", \"passes\": [";
    for (size_t p = 0; p < r.passes.size(); ++p)
      js << (p ? ", " : "") << "{\"name\": \"" << r.passes[p].name << "\", \"device_ms\": " << r.passes[p].device_ms
         << "}";
    js << "]}" << (i + 1 < rows.size() ? ",\n" : "\n");
    csv << r.scene << "," << r.config << "," << r.device_ms << "," << r.wall_ms << "," << r.compile_ms << ","
        << r.interval_pp << "," << r.mean_value_pp << "," << r.point_pp << "," << r.undecided << "\n";
  }
  js << "  ]\n}\n";
  write_text_files({{out + "/" + suite + ".json", js.str()}, {out + "/" + suite + ".csv", csv.str()}});
  std::printf("wrote %s/%s.json and .csv\n", out.c_str(), suite.c_str());
  return 0;
}

}  // namespace beamcast::app
