// `beamcast bench-eval`: interval evaluations per second on the device for
// the torus and the Kummer quartic, with both sound widenings, and the
// run-time compile cost of a surface. Writes bench/results/eval_throughput.json
// with the device, driver, commit and date. A benchmark, not a test: numbers
// are medians of repeated dispatches in one run, compared side by side.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <unistd.h>

#include "app/args.h"
#include "app/bench_common.h"
#include "util/atomic_file.h"
#include "app/commands.h"
#include "eval/device_eval.h"
#include "pass/gpu_types.h"

namespace beamcast::app {

namespace {

struct Surface {
  const char* name;
  const char* formula;
};
const Surface kSurfaces[] = {
    {"torus", "(x^2 + y^2 + z^2 + 1 - 0.16)^2 - 4*(x^2 + y^2)"},
    {"kummer",
     "(x^2 + y^2 + z^2 - 1.3)^2 - ((3*1.3 - 1)/(3 - 1.3)) * (1 - z - sqrt(2)*x) * (1 - z + sqrt(2)*x) * "
     "(1 + z + sqrt(2)*y) * (1 + z - sqrt(2)*y)"},
};

}  // namespace

int cmd_bench_eval(int argc, char** argv) {
  Args a(argc, argv, 2, {"--device", "--out", "--boxes", "--repeat"}, {});
  int boxes = a.get_int("--boxes", 1 << 16);
  int repeat = a.get_int("--repeat", 7);
  if (boxes < 1 || boxes > (1 << 22) || repeat < 1 || repeat > 1000)
    throw Error(ErrorKind::Usage, "--boxes must be in [1, 4194304] and --repeat in [1, 1000]");
  std::string out_path = a.get("--out").value_or("bench/results/eval_throughput.json");
  check_output_path(out_path);  // before the measurements, not after them
  // A fresh SPIR-V cache so the compile cost is the first-run cost.
  std::filesystem::path fresh = std::filesystem::temp_directory_path() / ("beamcast-bench-" + std::to_string(getpid()));
  setenv("BEAMCAST_CACHE_DIR", fresh.c_str(), 1);
  const std::unique_ptr<vk::Context> device = open_device(a.get("--device").value_or(""), false);
  vk::Context& ctx = *device;

  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f), w(0.001f, 0.1f);
  std::vector<Box> in(static_cast<size_t>(boxes));
  for (Box& b : in) {
    b.lo = {u(rng), u(rng), u(rng)};
    b.hi = b.lo + glm::vec3(w(rng), w(rng), w(rng));
  }

  std::string json = "{\n" + run_metadata_json(ctx) + ",\n  \"results\": [\n";
  std::printf("%-8s %-6s %12s %12s %14s %14s\n", "surface", "widen", "Mevals/s", "device ms", "compile ms",
              "1st dispatch");
  bool first = true;
  for (const Surface& s : kSurfaces)
    for (bool exact : {false, true}) {
      Expr e = parse(s.formula);
      ShaderOptions so;
      so.widen_exact = exact;
      auto t0 = std::chrono::steady_clock::now();
      DeviceEvaluator ev(ctx, e, Evaluator::Interval, so, true);
      double compile = ms_since(t0);
      t0 = std::chrono::steady_clock::now();
      ev.intervals(in);  // the driver compiles the pipeline lazily at its first dispatch
      double first_dispatch = ms_since(t0);
      std::vector<double> t;
      for (int r = 0; r < repeat; ++r) {
        ev.intervals(in);
        t.push_back(ev.last_device_ms());
      }
      std::sort(t.begin(), t.end());
      double med = t[t.size() / 2];
      double evals = static_cast<double>(boxes) * gpu::kThroughputEvals;
      double rate = evals / (med * 1e-3) / 1e6;
      std::printf("%-8s %-6s %12.1f %12.3f %14.1f %14.1f\n", s.name, exact ? "exact" : "fast", rate, med, compile,
                  first_dispatch);
      char row[512];
      std::snprintf(row, sizeof row,
                    "%s    {\"surface\": \"%s\", \"widen\": \"%s\", \"mevals_per_s\": %.2f, \"device_ms_median\": %.4f, "
                    "\"evals\": %.0f, \"compile_ms\": %.2f, \"first_dispatch_ms\": %.2f}",
                    first ? "" : ",\n", s.name, exact ? "exact" : "fast", rate, med, evals, compile, first_dispatch);
      json += row;
      first = false;
    }
  json += "\n  ]\n}\n";
  std::error_code ec;
  std::filesystem::remove_all(fresh, ec);
  write_text_file(out_path, json);
  std::printf("wrote %s\n", out_path.c_str());
  return 0;
}

}  // namespace beamcast::app
