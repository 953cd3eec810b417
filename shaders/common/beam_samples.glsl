// Shared by the beam caster's cast and probe passes (shaders/beam/cast.comp,
// probe.comp). Expects `bp` (BeamPass) and the `samples`, `queue` and
// `counters` buffers declared by the including pass.

// With one sample per pixel (bp.work.w != 0), the passes that settle a
// sample queue its pixel for shading themselves: the probe's roots to the
// hits queue (at bp.work.w), cast pieces to the march queue (width * height
// further), so no shading pass reads every pixel's sample (on lavapipe,
// reading them took most of a per-pixel pass's time). The queues hold
// every pixel, and each sample is settled once, so they cannot be full.
void queue_pixel_to_march(uint pixel) {
  if (bp.work.w == 0u) return;
  uint at = atomicAdd(counters[kCounterQueue + kMarchSlot], 1u);
  queue[bp.work.w + bp.grid.y * bp.grid.z + at] = uvec2(pixel, 0u);
}

// Marks every sample of a square of the sample grid with a piece: the
// fallback for a beam with no room in the next queue (a coarser, still
// conservative answer; the caller counts it as an overflow).
void write_samples(uvec2 origin, uint side, vec2 piece) {
  for (uint y = origin.y; y < min(origin.y + side, bp.grid.z); ++y)
    for (uint x = origin.x; x < min(origin.x + side, bp.grid.y); ++x) {
      samples[y * bp.grid.y + x] = piece;
      queue_pixel_to_march(y * bp.grid.y + x);
    }
}
