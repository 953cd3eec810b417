// Grid indexing without integer division. lavapipe (LLVM on AVX2) has no
// vector integer divide: a `/` or `%` by a value the compiler does not know
// runs lane by lane, ~25 cycles per lane, on every invocation. So passes
// index with shifts where the divisor is a power of two, and with grid_xy
// where it is not.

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
