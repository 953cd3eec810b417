// Shared by the beam caster's cast and probe passes (shaders/beam/cast.comp,
// probe.comp). Expects `bp` (BeamPass) and the `samples` buffer declared by
// the including pass.

// Marks every sample of a square of the sample grid with a piece: the
// fallback for a beam with no room in the next queue (a coarser, still
// conservative answer; the caller counts it as an overflow).
void write_samples(uvec2 origin, uint side, vec2 piece) {
  for (uint y = origin.y; y < min(origin.y + side, bp.grid.z); ++y)
    for (uint x = origin.x; x < min(origin.x + side, bp.grid.y); ++x) samples[y * bp.grid.y + x] = piece;
}
