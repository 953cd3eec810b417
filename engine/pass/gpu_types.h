// The host side of shaders/common/types.h, with the layout checks: C++ must
// place every member where std140 (the uniform FrameParams), std430 (its
// storage copy, the push constants) put it.
#pragma once
#include <cstddef>

#include "shaders/common/types.h"

namespace beamcast::gpu {
static_assert(sizeof(vec2) == 8 && sizeof(vec3) == 12 && sizeof(vec4) == 16 && sizeof(uvec2) == 8 &&
              sizeof(uvec4) == 16);
// FrameParams: each vec3 starts a 16-byte row, a scalar in its fourth slot;
// uvec2 and vec2 at 8-byte offsets; the whole a multiple of 16 (std140).
static_assert(sizeof(FrameParams) == 12 * 16, "FrameParams must be a whole number of 16-byte rows");
static_assert(offsetof(FrameParams, eye) == 0 && offsetof(FrameParams, ortho) == 12);
static_assert(offsetof(FrameParams, forward) == 16 && offsetof(FrameParams, half_height) == 28);
static_assert(offsetof(FrameParams, right) == 32 && offsetof(FrameParams, aspect) == 44);
static_assert(offsetof(FrameParams, up) == 48 && offsetof(FrameParams, near) == 60);
static_assert(offsetof(FrameParams, box_lo) == 64 && offsetof(FrameParams, box_hi) == 80);
static_assert(offsetof(FrameParams, color) == 96 && offsetof(FrameParams, background) == 112);
static_assert(offsetof(FrameParams, light) == 128 && offsetof(FrameParams, size) == 144);
static_assert(offsetof(FrameParams, samples_per_side) == 152 && offsetof(FrameParams, ray_steps) == 156);
static_assert(offsetof(FrameParams, depth_tol) == 160 && offsetof(FrameParams, budget) == 164);
static_assert(offsetof(FrameParams, box_depths) == 168 && offsetof(FrameParams, fine_precision) == 176);
static_assert(offsetof(FrameParams, probe_steps) == 188);
// Push constants: 128 bytes are guaranteed; a uvec2 needs an 8-byte offset.
static_assert(sizeof(CastPass) == 18 * 4 && offsetof(CastPass, grid_size) % 8 == 0);
static_assert(sizeof(ProbePass) == 12 * 4 && offsetof(ProbePass, grid_size) % 8 == 0);
static_assert(sizeof(ArgsPass) == 6 * 4);
static_assert(sizeof(ShadePixelsPass) == 7 * 4 && sizeof(ShadeHitsPass) == 5 * 4);
static_assert(sizeof(ShadeMarchPass) == 8 * 4 && sizeof(ShadeSearchPass) == 7 * 4);
static_assert(sizeof(CastPass) <= 128 && sizeof(ProbePass) <= 128, "push constants: 128 bytes are guaranteed");
static_assert(sizeof(EvalParams) == 16);
static_assert(sizeof(Pixel) == 32);
// Shading's queue passes run 2D groups (kLocalSide2D^2 invocations each,
// shaders/beam/shade_*.comp) on group counts that args.comp derives for
// kLocalSize1D-invocation groups: the two must hold as many invocations, or
// a queue's tail goes unshaded.
static_assert(kLocalSize1D == kLocalSide2D * kLocalSide2D, "1D and 2D groups must hold as many invocations");
}  // namespace beamcast::gpu
