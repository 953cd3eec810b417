// The first root in [-1, 1] of a polynomial of degree at most 4, for the
// analytic method (shaders/analytic/analytic.comp).
//
// Theory. Between consecutive real roots of its derivative a polynomial is
// monotone, so it changes sign at most once there, and the change is
// bracketed by the piece's ends. The roots of q'' (a quadratic, in closed
// form) split [-1, 1] into at most three pieces where q' is monotone, so
// each holds at most one root of q' (found by Newton's method kept inside
// the bracket: a step that leaves it bisects instead), which splits it
// into at most two pieces where q is monotone, solved the same way. Walked
// in order, every root with a sign change is found, and the first is the
// answer. A zero without a sign change (a
// tangent ray, F = G^2) is a local extremum of q, so it sits on a piece's
// end: an end where |q| is within the rounding of its evaluation counts as
// a root. Most rays that cross the box miss the surface: the Bernstein
// coefficients settle them first (no_root).

const int kPolySize = 5;  // coefficients: degree kAnalyticMaxDegree (engine/expr/degree.h)
// Newton's steps stop below these (absolute steps in s): the hit's at a few
// float units of the segment's ends (converging quadratically, the last
// step leaves far less); the roots of q', which only bound the pieces,
// coarser (an end off by e changes q there by O(e^2): q is flat near its
// extremum). At most kSolveIterations steps.
const float kRootStep = 1.0 / 4194304.0;  // 2^-22
const float kSplitStep = 1.0 / 4096.0;    // 2^-12
const int kSolveIterations = 32;
// |q| at a piece's end counts as zero up to this many float units of the
// sum of |q_k| (every term of q on [-1, 1] is at most its coefficient): the
// rounding of the coefficients, which the formula's nodes carry into them,
// and of the evaluation.
const float kTangentUlps = 64.0;
// no_root's margin, in tangent tolerances: the Bernstein conversion's
// rounding stays below it (its terms are at most 3^4 times the sum of |q_k|).
const float kBernsteinMargin = 16.0;

float poly_at(float q[kPolySize], float s) { return (((q[4] * s + q[3]) * s + q[2]) * s + q[1]) * s + q[0]; }

void derivative(float q[kPolySize], out float d[kPolySize]) {
  d[0] = q[1];
  d[1] = 2.0 * q[2];
  d[2] = 3.0 * q[3];
  d[3] = 4.0 * q[4];
  d[4] = 0.0;
}

bool opposite(float a, float b) { return (a < 0.0 && b > 0.0) || (a > 0.0 && b < 0.0); }

// The root of f's sign change on [a, b] (f(a) = fa and f(b) = fb of
// opposite signs, the only root there; g = f'), to steps below `step`.
float monotone_root(float f[kPolySize], float g[kPolySize], float a, float b, float fa, float fb, float step) {
  float x = a + (b - a) * (fa / (fa - fb));  // the secant point
  if (!(x > a && x < b)) x = 0.5 * (a + b);
  for (int i = 0; i < kSolveIterations; ++i) {
    float fx = poly_at(f, x);
    if (fx == 0.0) return x;
    if ((fx < 0.0) == (fa < 0.0)) {
      a = x;
      fa = fx;
    } else {
      b = x;
    }
    float xn = x - fx / poly_at(g, x);
    if (!(xn >= a && xn <= b)) xn = 0.5 * (a + b);  // outside the bracket, or NaN
    bool done = abs(xn - x) <= step || b - a <= step;
    x = xn;
    if (done) break;
  }
  return x;
}

// The roots of q'' = c2 s^2 + c1 s + c0 inside (-1, 1), in order, with
// their count: they end the pieces where q' is monotone. In closed form
// (the quadratic formula in its stable arrangement); they only bound pieces.
int quadratic_breaks(float c0, float c1, float c2, out vec2 r) {
  r = vec2(2.0);  // 2: none
  if (c2 == 0.0) {
    if (c1 != 0.0) r.x = -c0 / c1;
  } else {
    float disc = c1 * c1 - 4.0 * c2 * c0;
    if (disc > 0.0) {  // (a double root does not change the sign of q'')
      float w = -0.5 * (c1 + (c1 >= 0.0 ? sqrt(disc) : -sqrt(disc)));  // not 0: disc > 0
      r = vec2(min(w / c2, c0 / w), max(w / c2, c0 / w));
    }
  }
  bool in0 = r.x > -1.0 && r.x < 1.0, in1 = r.y > -1.0 && r.y < 1.0 && r.y > r.x;
  if (!in0) r.x = r.y;
  return int(in0) + int(in1);
}

// Whether q is farther than tol from 0 on all of [-1, 1], with one sign: its
// Bernstein coefficients on [-1, 1] are, and q is their convex combination.
bool no_root(float q[kPolySize], float tol) {
  // q(2u - 1) in powers of u, u in [0, 1] ...
  float a0 = q[0] - q[1] + q[2] - q[3] + q[4];
  float a1 = 2.0 * q[1] - 4.0 * q[2] + 6.0 * q[3] - 8.0 * q[4];
  float a2 = 4.0 * q[2] - 12.0 * q[3] + 24.0 * q[4];
  float a3 = 8.0 * q[3] - 32.0 * q[4];
  float a4 = 16.0 * q[4];
  // ... and in the Bernstein basis of degree 4: b_i = sum_j C(i, j) / C(4, j) a_j.
  float b1 = a0 + 0.25 * a1, b2 = a0 + 0.5 * a1 + a2 / 6.0, b3 = a0 + 0.75 * a1 + 0.5 * a2 + 0.25 * a3;
  float b4 = a0 + a1 + a2 + a3 + a4;
  float lo = min(min(min(a0, b1), min(b2, b3)), b4), hi = max(max(max(a0, b1), max(b2, b3)), b4);
  return lo > tol || hi < -tol;
}

// The first s in [-1, 1] where q is zero (or within its rounding of zero,
// at a local extremum or an end), or 2.0 if there is none. The pieces of q'
// are walked in order, and a root of q' is looked for only in the pieces
// before q's first root.
float first_root(float q[kPolySize]) {
  float tol = kTangentUlps * (1.0 / 16777216.0) * (abs(q[0]) + abs(q[1]) + abs(q[2]) + abs(q[3]) + abs(q[4]));
  if (isnan(tol) || isinf(tol) || no_root(q, kBernsteinMargin * tol)) return 2.0;  // (overflow: no hit)
  float d1[kPolySize], d2[kPolySize];
  derivative(q, d1);
  derivative(d1, d2);
  vec2 r;
  int n = quadratic_breaks(d2[0], d2[1], d2[2], r);
  vec3 ends = vec3(n > 0 ? r.x : 1.0, n > 1 ? r.y : 1.0, 1.0);
  float a = -1.0, fa = poly_at(q, a), ga = poly_at(d1, a);
  if (abs(fa) <= tol) return a;
  for (int i = 0; i < 3; ++i) {  // the pieces of q'
    if (i > n) break;
    float b = ends[i], fb = poly_at(q, b), gb = poly_at(d1, b);
    // q has one extremum here at most: ends of opposite signs bracket
    // exactly one root, and nothing before it touches 0.
    if (opposite(fa, fb)) return monotone_root(q, d1, a, b, fa, fb, kRootStep);
    if (opposite(ga, gb)) {  // q' changes sign once: q is monotone on either side
      float c = monotone_root(d1, d2, a, b, ga, gb, kSplitStep), fc = poly_at(q, c);
      if (opposite(fa, fc)) return monotone_root(q, d1, a, c, fa, fc, kRootStep);
      if (abs(fc) <= tol) return c;  // an extremum within rounding of 0
    }  // (and q(c), q(b) have q(a)'s sign)
    if (abs(fb) <= tol) return b;
    a = b;
    fa = fb;
    ga = gb;
  }
  return 2.0;
}
