// Accuracy of a rendered frame against the CPU reference, exactly as
// docs/spec.md §4 defines it; the one implementation used by the tests and by
// `beamcast bench` / `beamcast compare`, so a number means the same
// everywhere.
//
// Inputs are two Frames of the same size (engine/image/image_io.h: RGBA with
// A = coverage, Z = eye→hit distance, +inf on a miss, N = unit normal). The
// reference is the CPU reference of the same scene, made with
// reference_options_for(scene) (engine/cpu/reference.h; cached_reference in
// engine/cpu/reference_cache.h avoids recomputing it): coverage from 8x8 rays
// per pixel (a multiple of 1/64), Z and N along the rays the render samples
// (the pixel centre for 1 beam per pixel, the quarter-pixel centres for 4).
// Against a reference whose Z is the nearest of all 64 rays instead, the
// depth error would measure the surface's depth variation across a pixel,
// not the method.
//
// Typical use (the benchmark):
//   Frame ref = cached_reference(scene, reference_options_for(scene), cache_dir());
//   Metrics m = compare(render(scene), ref);
//   Scene turned = scene; turned.camera = rotate_camera(scene.camera, kTemporalRotationDeg);
//   m.temporal_instability = temporal_instability(render(scene), render(turned));
//   csv << to_csv_row(m);   // after metrics_csv_header()
//
// Definitions (all counts are pixels):
// - hit: A > 0 (see pixel_hit). Coverage is what §4's definitions speak of,
//   and it is what the colour shows; a finite Z with A == 0 is a method
//   inconsistency, counted apart (z_inconsistent) rather than silently taken
//   as either answer. A non-finite A is no hit (and a NaN pixel).
// - missed: reference A > 0 and the method reports no hit.
// - false hit: method hit, reference A == 0, and no pixel of the reference's
//   8-neighbourhood is a hit. A hit next to a reference hit is the one-pixel
//   silhouette fattening expected of a conservative method; it is counted in
//   `fattened`, not as an error.
// - coverage error: mean over all pixels of |A − A_ref| (a non-finite A is
//   taken as 0).
// - conservative coverage error: the coverage error an exactly conservative
//   method with the render's samples per pixel would score from the
//   reference's own rays: A = 1 wherever any ray hits (1 sample per pixel),
//   or the fraction of quarters any ray hits (4: the reference's R channel).
//   coverage_error_ratio is coverage error over it: 1 for such a method, more
//   for one that fattens further (NaN where the reference has no partial
//   pixel).
// - depth error: |Z − Z_ref| / Z_ref over the pixels with A == 1 in both
//   ("fully covered", counted in `full_both`), median and 99th percentile.
//   A non-finite error (Z NaN or inf on a full pixel) counts as +inf.
// - normal error: the angle in degrees between N and N_ref over the same
//   pixels, median and p99; a zero or non-finite normal counts as 180°.
// - percentiles are nearest-rank: the p-th percentile of n sorted values is
//   v[ceil(p/100 · n) − 1], always one of the values (median = p50, the lower
//   middle value for even n). NaN when the set is empty (JSON null, CSV empty).
// - NaN pixel: any non-finite value in R G B A or N, or a NaN Z (Z = +inf is
//   the defined miss value).
// - temporal instability: see temporal_instability below.
#pragma once
#include <cstdint>
#include <limits>
#include <string>

#include "image/image_io.h"
#include "scene/scene.h"

namespace beamcast {

struct MetricsOptions {
  // Silhouette fattening exempted from false hits, in pixels of Chebyshev
  // distance: §4 expects one pixel of a conservative method.
  int fattening_radius = 1;
  // The render's samples (beams) per pixel, 1 or 4: the conservative method
  // the coverage error is scored against.
  int samples_per_pixel = 1;
};

struct Metrics {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

  int width = 0, height = 0;
  uint64_t pixels = 0;          // width * height
  uint64_t reference_hits = 0;  // reference A > 0
  uint64_t method_hits = 0;     // method A > 0
  uint64_t missed = 0;
  // Missed pixels the reference covers fully (all n x n rays hit): a method
  // that traces one ray per pixel misses silhouette pixels it only partly
  // covers by design, but never these.
  uint64_t missed_full = 0;
  uint64_t false_hits = 0;
  uint64_t fattened = 0;        // method hit, reference A == 0, a reference hit within the radius
  uint64_t full_both = 0;       // A == 1 in both: the depth and normal error set
  uint64_t nan_pixels = 0;
  uint64_t z_inconsistent = 0;  // method: hit status by A disagrees with Z finite
  double coverage_error = 0.0;  // mean |A - A_ref|
  double conservative_coverage_error = 0.0;  // the same for an exactly conservative method
  double coverage_error_ratio = kNone;        // coverage_error / conservative_coverage_error
  double depth_error_median = kNone, depth_error_p99 = kNone;          // relative
  double normal_error_median_deg = kNone, normal_error_p99_deg = kNone;  // degrees
  // Not computed by compare(): the caller fills it from temporal_instability
  // of two renders of the method, so one record holds every §4 metric.
  double temporal_instability = kNone;
};

// The metrics of `image` against `reference`. Throws Error(Usage) when the
// sizes differ and Error(Internal) when a frame's buffers do not match its size.
Metrics compare(const Frame& image, const Frame& reference, const MetricsOptions& opts = {});

// The hit definition used throughout: pixel k (row-major) has A > 0.
bool pixel_hit(const Frame& f, size_t k);

// Fraction of pixels whose hit status (pixel_hit) differs between a and b,
// two renders of one method with the camera moved slightly (rotate_camera).
// Hit status rather than a threshold on |ΔA|: methods quantise coverage
// differently (1 beam per pixel: {0, 1}; 4: quarters; the reference: 64ths),
// so any |ΔA| threshold would count each sub-sample crossing of a smooth
// silhouette for fine quantisations and never for coarse ones, ranking methods
// by sample count rather than stability; a pixel appearing or vanishing is the
// flicker a viewer sees. A smooth silhouette moving by δ pixels flips about
// δ x (silhouette length in pixels) pixels for a stable method; more means
// features that come and go. Throws like compare().
double temporal_instability(const Frame& a, const Frame& b);

// §4's rotation for temporal stability: the camera turned by `deg` degrees
// about the target, around the camera's own up axis u (docs/spec.md §2,
// u = r x f, perpendicular to the view direction), right-handed. The distance
// eye→target is kept and the view direction turns by exactly `deg`; the
// returned up is u itself, so the frame (r, u) turns rigidly with no roll.
Camera rotate_camera(const Camera& c, double deg);
// §4's angle.
inline constexpr double kTemporalRotationDeg = 0.01;

// One JSON object with every field above (NaN as null), keys as the names
// of the members.
std::string to_json(const Metrics& m);
// CSV: the header line and one row, same column order, no trailing newline,
// NaN as an empty field. Columns are the JSON keys.
std::string metrics_csv_header();
std::string to_csv_row(const Metrics& m);

}  // namespace beamcast
