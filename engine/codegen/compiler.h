// Run-time GLSL → SPIR-V with the glslang library, with an on-disk cache of
// the SPIR-V keyed by a hash of the source (a second run of the same formula
// skips glslang entirely).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace beamcast {

struct CompileResult {
  std::vector<uint32_t> spirv;
  bool from_cache = false;
  double ms = 0.0;  // wall time of the compile (or cache read)
};

// Compiles a compute shader. Throws Error(Compile) with glslang's log and the
// numbered source lines around the first error.
CompileResult compile_compute(const std::string& glsl, const std::string& name);

// The cache folder: $BEAMCAST_CACHE_DIR, else $XDG_CACHE_HOME/beamcast, else
// ~/.cache/beamcast. Empty if none can be made (caching is then off).
std::string cache_dir();

// 64-bit FNV-1a, the cache key.
uint64_t fnv1a(const void* data, size_t n, uint64_t h = 1469598103934665603ull);

}  // namespace beamcast
