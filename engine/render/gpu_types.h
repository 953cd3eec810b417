// The host side of shaders/common/types.h, with the layout checks: every
// member is a 16-byte vec4/uvec4, so std140/std430 match C++ exactly.
#pragma once
#include "shaders/common/types.h"

namespace beamcast::gpu {
static_assert(sizeof(vec4) == 16 && sizeof(uvec4) == 16);
static_assert(sizeof(FrameParams) == 12 * 16, "FrameParams must be a whole number of vec4");
static_assert(sizeof(BeamPass) == 5 * 16 && sizeof(BeamPass) <= 128, "push constants: 128 bytes are guaranteed");
static_assert(sizeof(EvalParams) == 16);
static_assert(sizeof(Pixel) == 32);
}  // namespace beamcast::gpu
