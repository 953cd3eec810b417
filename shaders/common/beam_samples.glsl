// Shared by the beam caster's cast and probe passes (shaders/beam/cast.comp,
// probe.comp). Expects `bp` (BeamPass) and the `samples`, `queue` and
// `counters` buffers declared by the including pass.

// With one sample per pixel (bp.work.w != 0), the passes that settle a
// sample queue its pixel for shading themselves, so no shading pass reads
// every pixel's sample (on lavapipe, reading them took most of a per-pixel
// pass's time): the probe's roots go to the hits queue (at bp.work.w), and
// the last grid writes one march-queue entry per beam it casts (width *
// height further, at the beam's index: see finish_beam in cast.comp). The
// queues hold every pixel, and each sample is settled once, so they cannot
// be full.

// A pixel settled by the fallback below: to the hits queue, shaded at the
// piece's middle (the march queue's entries belong to the last grid's beams).
void queue_fallback_pixel(uint pixel, vec2 piece) {
  if (bp.work.w == 0u) return;
  uint at = atomicAdd(counters[kCounterQueue + kShadeSlot], 1u);
  queue[bp.work.w + at] = uvec2(pixel, floatBitsToUint(0.5 * (piece.x + piece.y)));
}

// Marks every sample of a square of the sample grid with a piece: the
// fallback for a beam with no room in the next queue (a coarser, still
// conservative answer; the caller counts it as an overflow).
void write_samples(uvec2 origin, uint side, vec2 piece) {
  for (uint y = origin.y; y < min(origin.y + side, bp.grid.z); ++y)
    for (uint x = origin.x; x < min(origin.x + side, bp.grid.y); ++x) {
      samples[y * bp.grid.y + x] = piece;
      queue_fallback_pixel(y * bp.grid.y + x, piece);
    }
}
