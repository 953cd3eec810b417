// `beamcast bench --suite quick|gallery|full|stress|tiny`: speed against accuracy.
//
// For every surface x image size x beams per pixel, the CPU reference
// (engine/cpu/reference_cache.h: computed once, then cached by scene hash);
// for every method x quality setting, one Renderer per (surface, method)
// (the settings are uniforms, set_options, so no recompiles), a warm-up frame,
// --frames timed frames (median device time and wall time), the accuracy
// metrics of docs/spec.md §4 against the reference (engine/metrics/metrics.h,
// the same function the tests use), and a second frame with the camera
// turned by 0.01 degrees for temporal stability. The beam caster's default
// setting also records its per-pixel work map (a PFM under raw/).
//
// Writes <out>/<suite>.json and .csv with the device, driver, commit and
// date; then, when Debian's matplotlib is there, bench/charts.py draws the
// charts and the Markdown report beside them (and, with --results-md, the
// page docs/results.md). A benchmark, not a test: only ratios measured side
// by side in one run are reported.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "app/args.h"
#include "app/bench_common.h"
#include "app/commands.h"
#include "cpu/reference_cache.h"
#include "expr/degree.h"
#include "metrics/metrics.h"
#include "render/renderer.h"
#include "util/atomic_file.h"
#include "util/cache.h"
#include "util/progress.h"

namespace beamcast::app {

namespace {

struct Setting {
  Method method;
  std::string label;
  bool is_default = false;
  RenderOptions ro;
};

struct Suite {
  std::string name;
  std::vector<std::string> scenes;  // paths
  std::vector<int> sizes, bpps;
  std::vector<Setting> settings;
};

Setting beam(float precision, bool def) {
  Setting s{Method::Beam, "precision " + std::to_string(precision).substr(0, 4), def, {}};
  s.ro.method = Method::Beam;
  s.ro.beam.precision = precision;
  return s;
}
Setting ray(int log2_tol, bool def) {
  Setting s{Method::Ray, "tol 2^-" + std::to_string(log2_tol), def, {}};
  s.ro.method = Method::Ray;
  s.ro.depth_tol = std::ldexp(1.0, -log2_tol);
  return s;
}
Setting sample(uint32_t steps, bool def) {
  Setting s{Method::Sample, std::to_string(steps) + " steps", def, {}};
  s.ro.method = Method::Sample;
  s.ro.samples = steps;
  return s;
}

// The analytic method has no quality knob: one setting, its default. It
// runs on the scenes whose formula is a polynomial of degree <= 4, and is
// skipped on the others.
Setting analytic() {
  Setting s{Method::Analytic, "quartic", true, {}};
  s.ro.method = Method::Analytic;
  return s;
}

// The suites. Settings: each method's default (marked) and points either side
// of it on its quality knob, so the charts show what the knob buys.
Suite make_suite(const std::string& name, const std::string& dir) {
  Suite s{name, {}, {}, {}, {}};
  auto gallery = [&](std::vector<std::string> names) {
    for (auto& n : names) s.scenes.push_back(dir + "/" + n + ".toml");
  };
  if (name == "quick") {
    // Short once the references are cached: the five surfaces of the
    // beam-vs-ray benchmark at 256^2, both anti-aliasing modes.
    gallery({"torus", "kummer", "barth", "tangle", "blobs"});
    s.sizes = {256};
    s.bpps = {1, 4};
    s.settings = {beam(1, true),    beam(4, false),    ray(16, true), ray(10, false),
                  sample(64, false), sample(256, true), analytic()};
  } else if (name == "gallery") {
    // Every surface of docs/spec.md §5 at 128^2, 1 beam per pixel, the quick
    // suite's settings: every method on every standard surface (analytic on
    // those of degree <= 4) in minutes (the full suite's 1024^2 references
    // take hours here).
    gallery({"torus", "sphere", "tangle", "mitchell", "kummer", "clebsch", "barth", "chmutov", "heart", "steiner",
             "whitney", "dingdong", "blobs", "gyroid"});
    s.sizes = {128};
    s.bpps = {1};
    s.settings = {beam(1, true),    beam(4, false),    ray(16, true), ray(10, false),
                  sample(64, false), sample(256, true), analytic()};
  } else if (name == "full") {
    // For the record: the slides' table (512^2, 1024^2 x 1, 4 beams per
    // pixel) on every gallery surface, more settings per method.
    gallery({"torus", "sphere", "tangle", "mitchell", "kummer", "clebsch", "barth", "chmutov", "heart", "steiner",
             "whitney", "dingdong", "blobs", "gyroid"});
    s.sizes = {512, 1024};
    s.bpps = {1, 4};
    s.settings = {beam(0.5f, false), beam(1, true), beam(2, false), beam(4, false),
                  ray(20, false),    ray(16, true),  ray(13, false), ray(10, false),
                  sample(32, false), sample(128, false), sample(256, true), sample(1024, false), sample(4096, false),
                  analytic()};
  } else if (name == "stress") {
    // Where methods fail: every scene of scenes/stress, at the size they are
    // drawn for (the wire is 0.4 pixel wide at 64^2), small because their
    // references are slow (Chmutov's octic most); each method at its default.
    std::error_code ec;
    for (const auto& f : std::filesystem::directory_iterator(dir + "/stress", ec))
      if (f.path().extension() == ".toml") s.scenes.push_back(f.path().string());
    std::sort(s.scenes.begin(), s.scenes.end());
    if (s.scenes.empty()) throw Error(ErrorKind::Io, "no scenes in " + dir + "/stress");
    s.sizes = {64};
    s.bpps = {1};
    s.settings = {beam(1, true), ray(16, true), sample(256, true), analytic()};
  } else if (name == "tiny") {
    // The test's suite (tests/test_bench.cpp): the sphere and the sub-pixel
    // wire at 64^2, each method at its default.
    s.scenes = {dir + "/sphere.toml", dir + "/stress/wire.toml"};
    s.sizes = {64};
    s.bpps = {1};
    s.settings = {beam(1, true), ray(16, true), sample(256, true)};
  } else {
    throw Error(ErrorKind::Usage, "--suite: unknown suite '" + name + "' (known: methods, tiles, quick, gallery, full, stress, tiny, models)");
  }
  return s;
}

// Leading '#' comment lines of a scene file: what it shows or stresses.
std::string scene_description(const std::string& path) {
  std::ifstream in(path);
  std::string line, out;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') {
    size_t b = line.find_first_not_of("# ");
    if (!out.empty()) out += ' ';
    out += b == std::string::npos ? "" : line.substr(b);
  }
  return out;
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    o += c;
  }
  return o;
}

// A one-channel little-endian PFM, top row last (the format's order).
void write_pfm(const std::string& path, const std::vector<float>& v, int w, int h) {
  std::string bytes = "Pf\n" + std::to_string(w) + " " + std::to_string(h) + "\n-1.0\n";
  for (int y = h - 1; y >= 0; --y)
    bytes.append(reinterpret_cast<const char*>(&v[static_cast<size_t>(y) * w]), 4 * static_cast<size_t>(w));
  write_file_atomically(path, bytes);
}

struct Row {
  std::string scene, method, setting, work_map;
  bool is_default = false;
  bool has_reference = true;  // false: the reference ran past --reference-limit
  int width = 0, height = 0, bpp = 1;
  RenderStats stats;  // of the median frame
  double wall_ms = 0;
  Metrics metrics;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::string row_json(const Row& r) {
  double px = static_cast<double>(r.width) * r.height;
  std::ostringstream os;
  os.precision(6);
  os << "{\"scene\": \"" << json_escape(r.scene) << "\", \"method\": \"" << r.method << "\", \"setting\": \""
     << r.setting << "\", \"default_setting\": " << (r.is_default ? "true" : "false")
     << ", \"has_reference\": " << (r.has_reference ? "true" : "false") << ", \"width\": " << r.width
     << ", \"height\": " << r.height << ", \"beams_per_pixel\": " << r.bpp << ", \"device_ms\": " << r.stats.device_ms
     << ", \"wall_ms\": " << r.wall_ms << ", \"compile_ms\": " << r.stats.compile_ms
     << ", \"interval_evals_per_px\": " << r.stats.interval_evals / px
     << ", \"mean_value_evals_per_px\": " << r.stats.mean_value_evals / px
     << ", \"point_evals_per_px\": " << r.stats.point_evals / px << ", \"undecided\": " << r.stats.undecided
     << ", \"overflows\": " << r.stats.overflows << ", \"device_memory_bytes\": " << r.stats.device_memory_bytes;
  if (!r.work_map.empty()) os << ", \"work_map\": \"" << json_escape(r.work_map) << "\"";
  os << ", \"passes\": [";
  for (size_t p = 0; p < r.stats.passes.size(); ++p)
    os << (p ? ", " : "") << "{\"name\": \"" << r.stats.passes[p].name
       << "\", \"device_ms\": " << r.stats.passes[p].device_ms << "}";
  std::string m = to_json(r.metrics);
  while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
  os << "], \"metrics\": " << m << "}";
  return os.str();
}

}  // namespace

int cmd_bench_accuracy(int argc, char** argv) {
  Args a(argc, argv, 2,
         {"--suite", "--scenes", "--frames", "--out", "--device", "--sizes", "--bpp", "--only", "--save-images",
          "--results-md", "--charts", "--reference-limit"},
         {"--no-charts", "--no-cache", "--defaults-only"});
  const std::string dir = a.get("--scenes").value_or("scenes");
  Suite suite = make_suite(a.get("--suite").value_or("quick"), dir);
  const int frames = a.get_int("--frames", 3);
  if (frames < 1 || frames > 100) throw Error(ErrorKind::Usage, "--frames must be in [1, 100]");
  if (auto v = a.get("--sizes")) suite.sizes = split_ints(*v, "--sizes");
  if (auto v = a.get("--bpp")) {
    suite.bpps = split_ints(*v, "--bpp");
    for (int b : suite.bpps)
      if (b != 1 && b != 4) throw Error(ErrorKind::Usage, "--bpp: beams per pixel are 1 or 4");
  }
  if (auto v = a.get("--only")) {  // a subset of the suite's scenes, by file stem
    std::vector<std::string> keep;
    for (const std::string& want : split(*v)) {
      auto it = std::find_if(suite.scenes.begin(), suite.scenes.end(), [&](const std::string& p) {
        return std::filesystem::path(p).stem() == want;
      });
      if (it == suite.scenes.end()) throw Error(ErrorKind::Usage, "--only: no scene '" + want + "' in this suite");
      keep.push_back(*it);
    }
    suite.scenes = keep;
  }
  if (a.has("--defaults-only"))  // each method at its default setting: the headline table
    suite.settings.erase(std::remove_if(suite.settings.begin(), suite.settings.end(),
                                        [](const Setting& st) { return !st.is_default; }),
                         suite.settings.end());
  // Seconds one reference may take before the scene is measured without it
  // (NaN pixels, undecided beams, stability and time still are). The stress
  // suite's expanded far sphere defeats interval arithmetic in double too:
  // its 64^2 reference runs for hours. 0: no limit.
  const double ref_limit = a.get_number("--reference-limit", suite.name == "stress" ? 90.0 : 0.0);
  if (!(ref_limit >= 0.0)) throw Error(ErrorKind::Usage, "--reference-limit: expects seconds >= 0");
  const std::string out = a.get("--out").value_or("bench/results");
  const std::string images = a.get("--save-images").value_or("");
  const std::string cache = a.has("--no-cache") ? std::string() : cache_dir();

  // Load every scene and check every output folder first: a broken file or
  // an unwritable folder fails before minutes of work.
  std::vector<Scene> scenes;
  for (const std::string& p : suite.scenes) scenes.push_back(load_scene(p));
  for (const char* ext : {".json", ".csv"}) check_output_path(out + "/" + suite.name + ext);
  if (!images.empty()) check_output_path(images + "/" + suite.name + "_ref.exr");
  if (auto md = a.get("--results-md")) check_output_path(*md);  // written by the chart script, after the work

  const std::unique_ptr<vk::Context> device = open_device(a.get("--device").value_or(""), false);
  vk::Context& ctx = *device;
  std::printf("beamcast bench --suite %s on %s (%s): %zu scenes x %zu sizes x %zu bpp x %zu settings, median of %d\n",
              suite.name.c_str(), ctx.info().name.c_str(), ctx.info().driver.c_str(), scenes.size(),
              suite.sizes.size(), suite.bpps.size(), suite.settings.size(), frames);
  std::printf("%-10s %5s %3s %-7s %-15s %9s %8s %7s %6s %6s %9s %6s %9s %9s %7s\n", "scene", "size", "bpp", "method",
              "setting", "device ms", "iv/px", "pt/px", "missed", "false", "cov err", "/cons", "depth p99", "normal99",
              "unstable");
  std::vector<Row> rows;
  std::ostringstream scene_js;
  for (size_t si = 0; si < scenes.size(); ++si) {
    const std::string name = std::filesystem::path(suite.scenes[si]).stem().string();
    double ref_ms = 0;
    // One Renderer per method: the settings change only uniforms.
    std::map<Method, std::unique_ptr<Renderer>> renderers;
    const bool quartic = analytic_supported(parse(scenes[si].formula, scenes[si].params));
    for (int size : suite.sizes)
      for (int bpp : suite.bpps) {
        Scene s = scenes[si];
        s.image.width = s.image.height = size;
        s.image.beams_per_pixel = bpp;
        auto t0 = std::chrono::steady_clock::now();
        bool hit = false, has_ref = true;
        ProgressBar bar("reference " + name + " " + std::to_string(size) + "^2");
        ReferenceOptions refo = reference_options_for(s);
        refo.time_limit_s = ref_limit;
        Frame ref;
        try {
          ref = cached_reference(s, refo, cache, bar.callback(), &hit);
        } catch (const TimeLimitExceeded& e) {
          bar.finish();
          std::printf("%s: no reference (%s); measured without it\n", name.c_str(), e.what());
          has_ref = false;
        }
        bar.finish();
        ref_ms += hit ? 0.0 : ms_since(t0);
        if (!images.empty() && has_ref)
          write_exr(ref, images + "/" + name + "_" + std::to_string(size) + "_bpp" + std::to_string(bpp) + "_ref.exr");
        Scene turned = s;
        turned.camera = rotate_camera(s.camera, kTemporalRotationDeg);
        for (const Setting& st : suite.settings) {
          if (st.method == Method::Analytic && !quartic) continue;
          auto& r = renderers[st.method];
          if (!r) r = std::make_unique<Renderer>(ctx, s, st.ro);
          RenderOptions ro = st.ro;
          ro.work_map = st.method == Method::Beam && st.is_default && size == suite.sizes.back() && bpp == 1;
          r->set_options(ro);
          r->render(s);  // warm-up: lavapipe compiles a pipeline at its first dispatch
          std::vector<RenderResult> runs;
          for (int i = 0; i < frames; ++i) runs.push_back(r->render(s));
          std::vector<double> wall;
          for (const auto& x : runs) wall.push_back(x.stats.wall_ms);
          std::sort(runs.begin(), runs.end(), [](const RenderResult& x, const RenderResult& y) {
            return x.stats.device_ms < y.stats.device_ms;
          });
          RenderResult& med = runs[runs.size() / 2];
          MetricsOptions metrics_options;
          metrics_options.samples_per_pixel = bpp;
          Row row{name, method_name(st.method), st.label, "", st.is_default, has_ref, size, size, bpp, med.stats,
                  median(wall), compare(med.frame, has_ref ? ref : med.frame, metrics_options)};
          if (!has_ref) {  // only what needs no reference: NaN pixels, hits
            row.metrics.coverage_error = row.metrics.coverage_error_ratio = Metrics::kNone;
            row.metrics.conservative_coverage_error = Metrics::kNone;
            row.metrics.fattened = row.metrics.reference_hits = 0;
            row.metrics.depth_error_median = row.metrics.depth_error_p99 = Metrics::kNone;
            row.metrics.normal_error_median_deg = row.metrics.normal_error_p99_deg = Metrics::kNone;
          }
          if (ro.work_map) {
            row.work_map = "raw/" + suite.name + "_work_" + name + "_" + std::to_string(size) + ".pfm";
            write_pfm(out + "/" + row.work_map, med.work_interval, size, size);
          }
          RenderOptions plain = ro;
          plain.work_map = false;
          r->set_options(plain);
          row.metrics.temporal_instability = temporal_instability(med.frame, r->render(turned).frame);
          if (!images.empty())
            write_exr(med.frame, images + "/" + name + "_" + std::to_string(size) + "_bpp" + std::to_string(bpp) +
                                     "_" + row.method + "_" + std::to_string(&st - suite.settings.data()) + ".exr");
          const Metrics& m = row.metrics;
          std::printf("%-10s %5d %3d %-7s %-15s %9.1f %8.2f %7.1f %6llu %6llu %9.2e %6.2f %9.2e %9.2e %7.4f\n",
                      name.c_str(), size, bpp, row.method.c_str(), st.label.c_str(), row.stats.device_ms,
                      (row.stats.interval_evals + row.stats.mean_value_evals) / double(size * size),
                      row.stats.point_evals / double(size * size), static_cast<unsigned long long>(m.missed),
                      static_cast<unsigned long long>(m.false_hits), m.coverage_error, m.coverage_error_ratio, m.depth_error_p99,
                      m.normal_error_p99_deg, m.temporal_instability);
          std::fflush(stdout);
          rows.push_back(std::move(row));
        }
      }
    scene_js << (si ? ",\n" : "") << "    \"" << json_escape(name) << "\": {\"file\": \""
             << json_escape(suite.scenes[si]) << "\", \"description\": \""
             << json_escape(scene_description(suite.scenes[si])) << "\", \"reference_ms\": " << ref_ms << "}";
  }

  std::ostringstream cmdline;
  for (int i = 0; i < argc; ++i) cmdline << (i ? " " : "") << (i == 0 ? "build/beamcast" : argv[i]);
  std::ostringstream js, csv;
  js << "{\n" << run_metadata_json(ctx) << ",\n  \"suite\": \"" << suite.name << "\",\n  \"frames\": " << frames
     << ",\n  \"command\": \"" << json_escape(cmdline.str()) << "\",\n  \"scenes\": {\n"
     << scene_js.str() << "\n  },\n  \"results\": [\n";
  csv << "scene,width,height,beams_per_pixel,method,setting,default_setting,has_reference,device_ms,wall_ms,compile_ms,"
         "interval_evals_per_px,mean_value_evals_per_px,point_evals_per_px,undecided,overflows,device_memory_bytes,"
      << metrics_csv_header() << "\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    double px = static_cast<double>(r.width) * r.height;
    js << "    " << row_json(r) << (i + 1 < rows.size() ? ",\n" : "\n");
    csv << r.scene << "," << r.width << "," << r.height << "," << r.bpp << "," << r.method << "," << r.setting << ","
        << (r.is_default ? 1 : 0) << "," << (r.has_reference ? 1 : 0) << "," << r.stats.device_ms << "," << r.wall_ms << "," << r.stats.compile_ms << ","
        << r.stats.interval_evals / px << "," << r.stats.mean_value_evals / px << "," << r.stats.point_evals / px
        << "," << r.stats.undecided << "," << r.stats.overflows << "," << r.stats.device_memory_bytes << ","
        << to_csv_row(r.metrics) << "\n";
  }
  js << "  ]\n}\n";
  const std::string json_path = out + "/" + suite.name + ".json";
  write_text_files({{json_path, js.str()}, {out + "/" + suite.name + ".csv", csv.str()}});
  std::printf("wrote %s and .csv\n", json_path.c_str());

  if (a.has("--no-charts")) return 0;
  return draw_charts(a.get("--charts").value_or("bench/charts.py"), json_path, a.get("--results-md"));
}

}  // namespace beamcast::app
