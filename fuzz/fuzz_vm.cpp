// libFuzzer entry point: beamcast::fuzz::vm (fuzz/fuzz_targets.h).
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > beamcast::fuzz::kMaxInput) return 0;
  beamcast::fuzz::vm({reinterpret_cast<const char*>(data), size});
  return 0;
}
