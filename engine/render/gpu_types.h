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
// Shading's queue passes run 2D groups (kLocalSide2D^2 invocations each,
// shaders/beam/shade.comp) on group counts that args.comp derives for
// kLocalSize1D-invocation groups: the two must hold as many invocations, or
// a queue's tail goes unshaded.
static_assert(kLocalSize1D == kLocalSide2D * kLocalSide2D, "1D and 2D groups must hold as many invocations");
}  // namespace beamcast::gpu
