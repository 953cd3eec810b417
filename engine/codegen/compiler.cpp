#include "codegen/compiler.h"

#include <glslang/Public/ResourceLimits.h>
#include <glslang/Public/ShaderLang.h>
#include <glslang/SPIRV/GlslangToSpv.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <cstring>

#include "util/cache.h"
#include "util/error.h"

namespace beamcast {
namespace fs = std::filesystem;

namespace {

// glslang's process-wide tables are built once (building them is a good part of the first compile).
void init_glslang() {
  static std::once_flag once;
  std::call_once(once, [] {
    glslang::InitializeProcess();
    std::atexit([] { glslang::FinalizeProcess(); });
  });
}

std::string numbered_context(const std::string& src, const std::string& log) {
  // glslang reports "ERROR: NAME:LINE: ..."; show the lines around the first one.
  size_t p = log.find("ERROR: ");
  if (p == std::string::npos) return {};
  size_t colon = log.find(':', p + 7);
  if (colon == std::string::npos) return {};
  int line = std::atoi(log.c_str() + colon + 1);
  if (line <= 0) return {};
  std::istringstream in(src);
  std::string l, out;
  for (int i = 1; std::getline(in, l); ++i)
    if (i >= line - 3 && i <= line + 2) out += std::to_string(i) + (i == line ? " > " : " | ") + l + "\n";
  return out;
}

}  // namespace

CompileResult compile_compute(const std::string& glsl, const std::string& name) {
  auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  CompileResult r;
  // Key: the source and the compiler version, so a glslang upgrade recompiles.
  std::string version = std::to_string(glslang::GetVersion().major) + "." +
                        std::to_string(glslang::GetVersion().minor) + "." +
                        std::to_string(glslang::GetVersion().patch);
  // The full key text is stored in the entry, so a hash collision recompiles.
  const std::string key_text = "glslang " + version + "\n" + glsl;
  const uint64_t key = fnv1a(glsl.data(), glsl.size(), fnv1a(version.data(), version.size()));
  const std::string dir = cache_dir();
  std::string cached;
  if (!dir.empty()) {
    cached = (fs::path(dir) / "spirv" / (hex64(key) + ".entry")).string();
    // A damaged entry (truncated, a flipped byte, unreadable) is recompiled
    // and replaced below; even a whole one must hold SPIR-V, since the driver
    // trusts what it is given.
    CacheEntry e = read_cache_entry(cached, key_text);
    if (e.status == CacheStatus::Hit && !e.payload.empty() && e.payload.size() % 4 == 0) {
      r.spirv.resize(e.payload.size() / 4);
      std::memcpy(r.spirv.data(), e.payload.data(), e.payload.size());
      if (r.spirv[0] == 0x07230203u) {  // the SPIR-V magic number
        r.from_cache = true;
        r.ms = elapsed();
        return r;
      }
      r.spirv.clear();
    }
  }

  init_glslang();
  glslang::TShader shader(EShLangCompute);
  const char* src = glsl.c_str();
  const char* names[] = {name.c_str()};
  shader.setStringsWithLengthsAndNames(&src, nullptr, names, 1);
  shader.setEnvInput(glslang::EShSourceGlsl, EShLangCompute, glslang::EShClientVulkan, 100);
  shader.setEnvClient(glslang::EShClientVulkan, glslang::EShTargetVulkan_1_2);
  shader.setEnvTarget(glslang::EShTargetSpv, glslang::EShTargetSpv_1_5);
  auto messages = static_cast<EShMessages>(EShMsgSpvRules | EShMsgVulkanRules);
  if (!shader.parse(GetDefaultResources(), 450, false, messages))
    throw Error(ErrorKind::Compile, "GLSL compile of " + name + " failed:\n" + shader.getInfoLog() +
                                        numbered_context(glsl, shader.getInfoLog()));
  glslang::TProgram program;
  program.addShader(&shader);
  if (!program.link(messages))
    throw Error(ErrorKind::Compile, "GLSL link of " + name + " failed:\n" + std::string(program.getInfoLog()));
  glslang::SpvOptions opt;
  opt.disableOptimizer = true;  // spirv-opt adds compile time and gains nothing on lavapipe (docs/spec.md §6)
  glslang::GlslangToSpv(*program.getIntermediate(EShLangCompute), r.spirv, &opt);

  if (!cached.empty())  // whole or absent; a failed write only costs the next run a compile
    write_cache_entry(cached, key_text,
                      std::string_view(reinterpret_cast<const char*>(r.spirv.data()), r.spirv.size() * 4));
  r.ms = elapsed();
  return r;
}

}  // namespace beamcast
