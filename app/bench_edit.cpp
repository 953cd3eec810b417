// `beamcast bench --suite edit [--scenes DIR] [--sizes 32,64,...] [--only a,b]
// [--save-images DIR] [--no-compile]`:
// what a formula or model edit in the viewer costs before something is on
// screen. Per gallery scene (DIR/*.toml) and model (DIR/models/*.toml): the
// parse, the preview tape, the CPU preview (engine/cpu/preview.h, one
// thread, as the viewer runs it) at each size (long side, the scene's
// aspect), and the compile of the renderer it stands in for (its
// construction: the pipelines of the scene's method, from a cold cache when
// XDG_CACHE_HOME is fresh), so the table shows the time to the first image
// against the compile it hides, and the tape's throughput alone (enclosures
// and instructions a second). Prospero's compile takes half an hour and
// gigabytes (CHANGELOG.md): leave it out with --only, or --no-compile.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "app/args.h"
#include "app/bench_common.h"
#include "app/commands.h"
#include "cpu/preview.h"
#include "image/image_io.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace beamcast::app {

int cmd_bench_edit(int argc, char** argv) {
  Args a(argc, argv, 2, {"--suite", "--scenes", "--sizes", "--device", "--only", "--save-images"}, {"--no-compile"});
  const std::string dir = a.get("--scenes").value_or("scenes");
  std::vector<int> sizes;
  for (const std::string& v : split(a.get("--sizes").value_or("32,64"))) {
    int n = 0;
    try {
      n = std::stoi(v);
    } catch (const std::exception&) {
    }
    if (n < 1 || n > kMaxImageSide) throw Error(ErrorKind::Usage, "--sizes: '" + v + "' is not an image side");
    sizes.push_back(n);
  }
  std::vector<std::string> only = split(a.get("--only").value_or(""));
  std::vector<std::string> files;
  std::error_code ec;
  for (const std::string& d : {dir, dir + "/models"})
    for (const auto& f : std::filesystem::directory_iterator(d, ec))
      if (f.path().extension() == ".toml") files.push_back(f.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(ErrorKind::Io, "no scenes in " + dir);
  std::unique_ptr<vk::Context> device;
  if (!a.has("--no-compile")) device = open_device(a.get("--device").value_or(""), false);
  const double budget = 100.0;  // the viewer's kFirstPreviewMs (viewer/render_worker.h)
  std::printf("beamcast bench --suite edit: CPU preview on one thread (median of 3) against the compile\n");
  std::printf("first: the size the cost model gives %.0f ms at the scene's size; to screen: parse + tape + that preview\n",
              budget);
  std::printf("%-12s %6s %7s %6s %9s %7s %9s", "scene", "ops", "parse", "tape", "first", "ms", "to screen");
  for (int n : sizes) std::printf(" %7s", (std::to_string(n) + "px").c_str());
  std::printf(" %8s %8s %9s %9s\n", "Mev/s", "Mop/s", "compile", "1st full");
  auto median_ms = [](const Expr& e, const PreviewTape& tape, const Scene& v) {
    std::vector<double> ms;
    Frame f;
    for (int r = 0; r < 3; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      render_preview(e, tape, v, f);
      ms.push_back(ms_since(t0));
    }
    std::sort(ms.begin(), ms.end());
    return ms[1];
  };
  for (const std::string& path : files) {
    const std::string name = std::filesystem::path(path).stem().string();
    if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
    Scene s = load_scene(path);
    auto t0 = std::chrono::steady_clock::now();
    const Expr e = parse(s.formula, s.params);
    const double parse_ms = ms_since(t0);
    t0 = std::chrono::steady_clock::now();
    const PreviewTape tape = make_preview_tape(e);
    const double tape_ms = ms_since(t0);
    Scene first = s;
    preview_size(preview_ms_per_pixel(tape), budget, s.image.width, s.image.height, 0, first.image.width,
                 first.image.height);
    const double first_ms = median_ms(e, tape, first);
    std::printf("%-12s %6zu %7.2f %6.2f %9s %7.1f %9.1f", name.c_str(), tape.size(), parse_ms, tape_ms,
                (std::to_string(first.image.width) + "x" + std::to_string(first.image.height)).c_str(), first_ms,
                parse_ms + tape_ms + first_ms);
    std::fflush(stdout);
    if (auto d = a.get("--save-images")) {  // a quarter-size preview, to look at
      Scene v = first;
      v.image.width = s.image.width / 4;
      v.image.height = s.image.height / 4;
      Frame f;
      render_preview(e, tape, v, f);
      std::filesystem::create_directories(*d);
      write_color_image(f, *d + "/" + name + "-preview.png");
    }
    for (int n : sizes) {
      Scene v = s;
      const double aspect = static_cast<double>(s.image.width) / s.image.height;
      v.image.width = aspect >= 1.0 ? n : std::max(1, static_cast<int>(n * aspect));
      v.image.height = aspect >= 1.0 ? std::max(1, static_cast<int>(n / aspect)) : n;
      std::printf(" %7.1f", median_ms(e, tape, v));
      std::fflush(stdout);
    }
    {  // the tape's throughput alone: enclosures a second on boxes across the scene box, one core
      std::vector<Interval> scratch;
      const int kEvals = 20000;
      double sink = 0.0;
      t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < kEvals; ++k) {
        Interval c[3];
        for (int ax = 0; ax < 3; ++ax) {
          const double lo = s.bounds[2 * ax], w = s.bounds[2 * ax + 1] - lo, u = (k * (7 + 2 * ax) % 97) / 97.0;
          c[ax] = {lo + u * w, lo + u * w + w / 64.0};
        }
        const Interval v = eval_tape(tape, c[0], c[1], c[2], scratch);
        sink += v.is_empty() ? 0.0 : v.hi;
      }
      const double per_ms = kEvals / ms_since(t0) + 0.0 * sink;
      std::printf(" %8.3f %8.1f", per_ms / 1e3, per_ms * tape.size() / 1e3);
    }
    if (device) {
      const RenderOptions ro = render_options(s);
      t0 = std::chrono::steady_clock::now();
      Renderer r(*device, s, ro);
      const double compile_ms = ms_since(t0);
      t0 = std::chrono::steady_clock::now();
      r.render(s);
      std::printf(" %9.0f %9.0f", compile_ms, ms_since(t0));
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace beamcast::app
