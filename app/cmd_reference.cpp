// `beamcast reference [SCENE] [-o out.exr] [--rays N] [--bpp 1|4] [--no-cache]
// ...`: the CPU reference frame of docs/spec.md §4 (coverage A from N x N rays,
// depth Z and normal N along the rays a render with --bpp samples; colour 0)
// as an EXR, through the reference cache (engine/cpu/reference_cache.h),
// with a progress bar on a terminal.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "app/args.h"
#include "app/commands.h"
#include "app/cmd_metrics.h"
#include "cpu/reference_cache.h"
#include "expr/expr.h"
#include "scene/scene.h"
#include "util/atomic_file.h"
#include "util/cache.h"
#include "util/error.h"
#include "util/progress.h"

namespace beamcast::app {

int cmd_reference(int argc, char** argv) {
  ReferenceCommandLine cl = parse_reference_command_line(argc, argv);
  const Args& a = cl.args;
  const Scene& scene = cl.scene;
  ReferenceOptions ro = reference_options_for(scene);  // depth along the rays a --bpp render samples
  ro.rays_per_side = cl.rays_per_side.value_or(ro.rays_per_side);
  ro.threads = cl.threads;
  parse(scene.formula, scene.params);  // formula errors before any work

  std::string stem = a.positional().empty() ? "default" : std::filesystem::path(a.positional()[0]).stem().string();
  std::string out = a.get("-o").value_or("out/" + stem + "-reference.exr");
  check_output_path(out);  // before minutes of work, not after them
  if (!a.positional().empty()) check_distinct_files({{"-o", out}}, {{"the scene file", a.positional()[0]}});
  const std::string root = a.has("--no-cache") ? std::string() : cache_dir();

  auto t0 = std::chrono::steady_clock::now();
  bool from_cache = false;
  Frame f;
  {
    ProgressBar bar("reference");
    f = cached_reference(scene, ro, root, bar.callback(), &from_cache);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_exr(f, out);
  std::printf("wrote %s (%dx%d, %dx%d rays per pixel), %s in %.2f s\n", out.c_str(), f.width, f.height,
              ro.rays_per_side, ro.rays_per_side, from_cache ? "from the cache" : "computed", s);
  if (from_cache) std::printf("  cache %s\n", reference_cache_path(root, scene, ro).c_str());
  return 0;
}

}  // namespace beamcast::app
