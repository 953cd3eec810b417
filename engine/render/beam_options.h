// The beam caster's knobs (`--method beam`): every one is a uniform or the
// host's schedule, so changing one needs no new pipeline.
#pragma once
#include <cstdint>

namespace beamcast {

struct BeamOptions {
  // Side of the first grid's beams, in pixels (a power of two). On lavapipe
  // at 512^2 (`beamcast bench --suite tiles`) 8 and 16 are within noise of
  // each other and 32, 64 slower.
  uint32_t tile = 16;
  // A piece is small when its depth extent is at most this many times the
  // beam's width at that depth (DESIGN.md §1 "precision limit").
  float precision = 1.0f;
  // Grids of beams wider than one sample stop at this fraction of it: their
  // pieces are where their children (and the probe) start, so a tighter
  // piece saves those steps. Measured at 512^2 against 1 (frames
  // interleaved, ABBA runs of 15 frames): Barth 5.5% and Kummer 4.3%
  // faster frames (the probe's point evaluations -14%, interval
  // evaluations -7%), torus, tangle and blobs level; 0.25, 0.35 and
  // per-level 1/side no better.
  float coarse_precision = 0.5f;
  // The last level's centre ray looks for the root up to this many piece
  // depths past the piece (a thinner feature gets the piece's middle). At
  // grazing incidence the surface's depth varies across a pixel by many
  // piece depths: 32 covers the torus rim at 512^2 (4 left 3.8k pixels short).
  float window = 32.0f;
  // Non-polynomial formulas (polynomials take the affine form on every grid,
  // ShaderOptions::affine): beams up to this many pixels wide confirm
  // pieces with the mean-value form (tighter near the surface, ~6 natural
  // evaluations each; 0: never).
  // Measured: ~10% faster than 16 or 2 on the gallery; since the interval
  // gradient is specialised (engine/codegen/interval_emit.cpp), 8 and 16 are
  // within noise of 4 (Kummer, Barth, torus at 512^2, frames interleaved).
  float mean_value_max_side = 4.0f;
  // Grids of beams up to `probe_side` samples wide (0: none; at most
  // kMaxProbeSide, and side^2 at most the device's subgroup size) are
  // probed first (shaders/beam/probe.comp): a beam whose every sample's
  // centre ray changes sign within its parent's piece and `probe_steps` more
  // steps of one sample's precision length is settled without being cast.
  // Measured (512^2, 1 bpp, lavapipe, A/B with frames interleaved), frame
  // time without -> with the probe: torus 81 -> 57 ms, Kummer 156 -> 123,
  // Barth 111 -> 90, tangle 83 -> 53, blobs 161 -> 74. Wider probes (4, 8)
  // settle few beams.
  uint32_t probe_side = 2;
  float probe_steps = 16.0f;
  // Workgroups a grid's cast is dispatched with at most; each invocation
  // then casts every L-th beam (cast.comp: persistent invocations, so the
  // lanes of a subgroup stay busy while searches differ in length). 0: one
  // invocation per beam. -1: from the device (a CPU device gets 2 groups
  // per host thread; a GPU one invocation per beam, as its many lanes are
  // rarely all busy at these beam counts).
  int32_t cast_groups = -1;
};

// Throws Usage when a knob is out of its range.
void validate(const BeamOptions& bo);

}  // namespace beamcast
