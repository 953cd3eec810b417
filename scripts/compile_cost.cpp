// What each pipeline of a formula costs to build, stage by stage
// (docs/platform.md "What a model's size costs"): for every pipeline the beam
// caster builds for a scene (or, with --eval, each evaluator alone through
// shaders/eval/eval.comp, one call site each), the time of
// in CPU milliseconds of the process:
//   glslang   GLSL -> SPIR-V (beamcast's SPIR-V cache bypassed),
//   create    vkCreateComputePipelines (lavapipe: SPIR-V -> NIR, its passes),
//   dispatch  the pipeline's first dispatch, of zero workgroups (llvmpipe
//             compiles the NIR with LLVM there; set
//             MESA_SHADER_CACHE_DISABLE=true, or the disk cache answers),
// one pipeline at a time, a row each as it finishes. Built and run by
// scripts/compile_cost.sh.
//
//   compile_cost SCENE.toml|MODEL.vm|FORMULA-FILE [--eval] [--only S] [--skip S] [--spp 1|2]
#include <unistd.h>

#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "codegen/compiler.h"
#include "codegen/glsl.h"
#include "expr/expr.h"
#include "pass/gpu_types.h"
#include "render/beam.h"
#include "scene/scene.h"
#include "util/error.h"
#include "vk/compute.h"

using namespace beamcast;

namespace {
// CPU time of the whole process (the driver compiles at a dispatch on its
// own queue thread), which a machine shared with other work disturbs far
// less than the wall clock.
double cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

Scene scene_of(const std::string& path) {
  if (path.size() > 5 && path.substr(path.size() - 5) == ".toml") return load_scene(path);
  Scene s = default_scene();
  if (path.size() > 3 && path.substr(path.size() - 3) == ".vm") {
    set_model(s, path, "model", "--model: ");
    return s;
  }
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  s.formula = ss.str();
  return s;
}

std::string defines_of(const ShaderOptions& o) {
  std::string d;
  for (const auto& [k, v] : o.defines)
    if (k != "BC_AF_DIM" && k != "BC_CAST_REFILL") d += (d.empty() ? "" : " ") + k.substr(3) + "=" + v;
  return d;
}
}  // namespace

int main(int argc, char** argv) try {
  if (argc < 2) {
    std::fprintf(stderr, "usage: compile_cost SCENE.toml|MODEL.vm|FORMULA-FILE [--eval] [--only S] [--spp 1|2]\n");
    return 2;
  }
  std::string only, skip;
  bool eval = false, exact = false;
  uint32_t spp = 1;
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--eval") eval = true;
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else if (a == "--exact") exact = true;
    else if (a == "--skip" && i + 1 < argc) skip = argv[++i];
    else if (a == "--spp" && i + 1 < argc) spp = static_cast<uint32_t>(std::atoi(argv[++i]));
  }
  char dir[] = "/tmp/compile_cost.XXXXXX";
  if (!mkdtemp(dir)) return 5;
  setenv("BEAMCAST_CACHE_DIR", dir, 1);  // every glslang compile is timed, none read from the cache

  Scene scene = scene_of(argv[1]);
  Expr e = parse(scene.formula, scene.params);
  vk::Context ctx;
  ShaderOptions so;
  so.widen_exact = exact;
  std::vector<PassKernelSpec> specs;
  if (eval) {
    std::vector<VkDescriptorType> bindings(gpu::kEvalBindings, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
    bindings[gpu::kEvalBindParams] = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    struct M {
      const char* name;
      const char* mode;
      std::vector<Evaluator> evs;
    };
    std::vector<M> modes = {{"interval", "0", {Evaluator::Interval}},
                            {"point", "1", {Evaluator::Point}},
                            {"gradient", "2", {Evaluator::Gradient}},
                            {"point bound", "6", {Evaluator::Interval, Evaluator::PointBound}},
                            {"interval gradient", "5",
                             {Evaluator::Interval, Evaluator::IntervalGradient, Evaluator::PointBound}}};
    if (affine_supported(e)) modes.push_back({"affine", "7", {Evaluator::Affine}});
    for (const M& m : modes) {
      PassKernelSpec s{"eval/eval.comp", m.evs, so, bindings, m.name, 0};
      s.options.defines = {{"BC_EVAL_MODE", m.mode}, {"BC_AF_DIM", "3"}};
      specs.push_back(std::move(s));
    }
  } else {
    BeamScheduler beam(ctx, e, so, BeamOptions{});
    for (auto& [s, frames] : beam.pending_specs())
      if (frames == 0 || frames == spp) specs.push_back(s);
  }
  std::printf("# %s: %zu nodes, %zu pipelines\n", argv[1], e.nodes.size(), specs.size());
  std::printf("%-20s %-44s %9s %9s %10s %10s %10s\n", "pipeline", "variant", "glsl kB", "spv kB", "glslang ms",
              "create ms", "dispatch ms");
  std::fflush(stdout);
  vk::Buffer dummy(ctx, 1 << 16,
                   VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT |
                       VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT);
  std::vector<char> push(256, 0);
  double sum[3] = {0, 0, 0};
  for (const PassKernelSpec& s : specs) {
    const std::string what = s.pass + " " + s.name + " " + defines_of(s.options);
    if (!only.empty() && what.find(only) == std::string::npos) continue;
    if (!skip.empty() && what.find(skip) != std::string::npos) continue;
    std::string glsl = assemble_shader(e, s.pass, s.evaluators, s.options);
    double t0 = cpu_ms();
    CompileResult spv = compile_compute(glsl, s.pass);
    double glslang = cpu_ms() - t0;
    t0 = cpu_ms();
    vk::Kernel k(ctx, spv.spirv, s.bindings, s.name, s.push_bytes);
    double create = cpu_ms() - t0;
    std::vector<const vk::Buffer*> bound(s.bindings.size(), &dummy);
    k.bind(bound);
    t0 = cpu_ms();
    {
      vk::Recorder rec(ctx);
      rec.dispatch_indirect(k, dummy, 0, s.push_bytes ? push.data() : nullptr);  // zeros: no workgroup
      rec.submit_and_wait();
    }
    double dispatch = cpu_ms() - t0;
    sum[0] += glslang;
    sum[1] += create;
    sum[2] += dispatch;
    std::string label = eval ? s.name : s.pass.substr(s.pass.find('/') + 1);
    std::printf("%-20s %-44s %9.1f %9.1f %10.1f %10.1f %10.1f\n", label.c_str(), defines_of(s.options).c_str(),
                glsl.size() / 1024.0, spv.spirv.size() * 4 / 1024.0, glslang, create, dispatch);
    std::fflush(stdout);
  }
  std::printf("%-20s %-44s %9s %9s %10.1f %10.1f %10.1f\n", "total", "", "", "", sum[0], sum[1], sum[2]);
  return 0;
} catch (const std::exception& ex) {
  std::fprintf(stderr, "compile_cost: %s\n", ex.what());
  return 1;
}
