// Grid indexing without integer division. lavapipe (LLVM on AVX2) has no
// vector integer divide: a `/` or `%` by a value the compiler does not know
// runs lane by lane, ~25 cycles per lane, on every invocation. Measured at
// 512^2 (the same frames bit for bit, A/B with frames interleaved): the
// 2-px probe's six divisions by its beam's sample count took it 10.1 ->
// 8.5 ms on the torus and 6.4 -> 5.5 on Barth; the two in shading's hits
// pass (a pixel index back to x, y) 2.8 -> 2.5 ms on Kummer, 5.2 -> 4.8
// on the torus. So passes index with shifts where the divisor is a power
// of two, and with grid_xy where it is not.

// Row-major index i of a grid w cells wide -> (x, y), w >= 1. The float
// quotient is within 1 of i / w: float(i) and float(w) are each within
// 2^-24 relative, the division within 3 ulps, and i / w is a row, below
// 2^15 (kMaxImageSide 16384, 2 samples per side), so the error is below
// 0.01. One step corrects it; the remainder's sign says which way.
uvec2 grid_xy(uint i, uint w) {
  uint y = uint(float(i) / float(w));
  int r = int(i - y * w);  // in (-w, 2w)
  if (r < 0) y -= 1u;
  else if (r >= int(w)) y += 1u;
  return uvec2(i - y * w, y);
}
