// The frustum geometry shared by the CPU reference (cpu/reference.cpp) and
// the preview (cpu/preview.cpp): spans of rays, their boxes over a depth
// range, and their clip to the scene box, each enclosed in double against
// rounding (reference.cpp's header comment says why each bound holds).
#pragma once
#include <array>
#include <cmath>

#include "interval/interval.h"
#include "scene/camera.h"

namespace beamcast::frustum {

// Rays o + w d with o and d per axis in intervals, w >= 0: one ray (point
// intervals), or the hull of an image rectangle's rays.
struct Span {
  Interval o[3], d[3];
};

inline Span span_of(const Ray& r) {
  Span s;
  for (int a = 0; a < 3; ++a) s.o[a] = Interval::point(r.o[a]), s.d[a] = Interval::point(r.d[a]);
  return s;
}

// The span's coordinate `a` over w in [ta, tb] (0 <= ta <= tb), enclosed:
// each end point is off by at most an ulp of the product and one of the
// sum, so widen by 2^-51 of |o| + |t d| twice over. (For one ray, o + [ta,
// tb] d; w >= 0 is what makes o.lo + w d.lo the least point of a span.)
inline Interval seg_coord(const Span& s, int a, double ta, double tb) {
  const Interval o = s.o[a], d = s.d[a];
  double lo = std::fmin(o.lo + ta * d.lo, o.lo + tb * d.lo), hi = std::fmax(o.hi + ta * d.hi, o.hi + tb * d.hi);
  double om = std::fmax(std::fabs(o.lo), std::fabs(o.hi)), dm = std::fmax(std::fabs(d.lo), std::fabs(d.hi));
  double slack = 9e-16 * (om + std::fmax(std::fabs(ta), std::fabs(tb)) * dm) + 1e-300;
  return {lo - slack, hi + slack};
}

// The depths [t0, t1] (>= near) at which a span may be inside the box, each
// end widened by rel * max(|t0|, |t1|) (returned in `slack`) against
// rounding; false if none. Per axis the span is inside at w exactly when
// o.lo + w d.lo <= hi and o.hi + w d.hi >= lo. For one ray (rel = kRayClip)
// these are the two slab bounds (lo - o)/d and (hi - o)/d.
constexpr double kRayClip = 1e-12;
inline bool clip(const std::array<double, 6>& bx, const Span& s, double near, double rel, double& t0, double& t1,
          double* slack_out = nullptr) {
  t0 = near;
  t1 = INFINITY;
  for (int a = 0; a < 3; ++a) {
    const double lo = bx[2 * a], hi = bx[2 * a + 1];
    // w d.lo <= hi - o.lo, and w d.hi >= lo - o.hi.
    const double p = s.d[a].lo, pb = hi - s.o[a].lo, q = s.d[a].hi, qb = lo - s.o[a].hi;
    if (p > 0.0) t1 = std::fmin(t1, pb / p);
    else if (p < 0.0) t0 = std::fmax(t0, pb / p);
    else if (pb < 0.0) return false;
    if (q > 0.0) t0 = std::fmax(t0, qb / q);
    else if (q < 0.0) t1 = std::fmin(t1, qb / q);
    else if (qb > 0.0) return false;
  }
  double slack = rel * std::fmax(std::fabs(t0), std::fabs(t1));
  t0 = std::fmax(t0 - slack, near);
  t1 += slack;
  if (slack_out) *slack_out = slack;
  return t0 <= t1;
}

// A span's depth range is widened by 3x a ray's clip slack: once for the
// ray's own, once for a ray whose unslacked range is empty by up to its slack
// (grazing a box edge), and once more for the rounding of the span's slab
// bounds (ulps, far below 1e-12); so every ray's clipped range lies inside.
constexpr double kSpanClip = 3.0 * kRayClip;

// Bounds camera_ray's rounding relative to the magnitudes it adds up (a
// division, three products and two sums, each within half an ulp): 1e-14 is
// about 45 ulps, safely above that and far below a pixel.
constexpr double kCameraRounding = 1e-14;

// The span of the rays through the image rectangle [x0, x1] x [y0, y1]
// (pixel units): o and d are affine in the image point, so every ray inside
// lies in the hull of the four corner rays, once widened for rounding.
inline Span span_of(const CameraFrame& c, double x0, double y0, double x1, double y1) {
  const Ray r[4] = {camera_ray(c, x0, y0), camera_ray(c, x1, y0), camera_ray(c, x0, y1), camera_ray(c, x1, y1)};
  const double lateral = c.k * (c.aspect + 1.0);  // bounds |sx k aspect r + sy k u| per axis (|sx|, |sy| <= 1)
  Span s;
  for (int a = 0; a < 3; ++a) {
    Interval o = Interval::point(r[0].o[a]), d = Interval::point(r[0].d[a]);
    for (const Ray& q : r) {
      o = {std::fmin(o.lo, q.o[a]), std::fmax(o.hi, q.o[a])};
      d = {std::fmin(d.lo, q.d[a]), std::fmax(d.hi, q.d[a])};
    }
    const double eo = kCameraRounding * (std::fmax(std::fabs(o.lo), std::fabs(o.hi)) + lateral);
    const double ed = kCameraRounding * (std::fmax(std::fabs(d.lo), std::fabs(d.hi)) + lateral);
    s.o[a] = {o.lo - eo, o.hi + eo};
    s.d[a] = {d.lo - ed, d.hi + ed};
  }
  return s;
}

struct Piece {
  double a, b;  // view depths, a <= b
};

}  // namespace beamcast::frustum
