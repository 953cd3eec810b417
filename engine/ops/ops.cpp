#include "ops/ops.h"

namespace beamcast {

std::optional<Op> function_by_name(std::string_view name) {
  for (int i = 0; i < kOpCount; ++i)
    if (kOpInfo[i].kind == OpKind::Function && kOpInfo[i].name == name) return static_cast<Op>(i);
  return std::nullopt;
}

}  // namespace beamcast
