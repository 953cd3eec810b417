// Accuracy metrics of docs/spec.md §4 (definitions in metrics.h).
#include "metrics/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <type_traits>
#include <vector>

#include <glm/glm.hpp>

#include "scene/camera.h"
#include "util/error.h"

namespace beamcast {
namespace {

void check_buffers(const Frame& f, const char* what) {
  const size_t n = static_cast<size_t>(std::max(f.width, 0)) * static_cast<size_t>(std::max(f.height, 0));
  if (f.width <= 0 || f.height <= 0 || f.rgba.size() != 4 * n || f.depth.size() != n || f.normal.size() != 3 * n)
    throw Error(ErrorKind::Internal, std::string(what) + " frame's buffers do not match its size " +
                                         std::to_string(f.width) + "x" + std::to_string(f.height));
}

void check_pair(const Frame& a, const Frame& b, const char* what_a, const char* what_b) {
  check_buffers(a, what_a);
  check_buffers(b, what_b);
  if (a.width != b.width || a.height != b.height)
    throw Error(ErrorKind::Usage, std::string("cannot compare images of different sizes: ") + what_a + " " +
                                      std::to_string(a.width) + "x" + std::to_string(a.height) + ", " + what_b + " " +
                                      std::to_string(b.width) + "x" + std::to_string(b.height));
}

float coverage(const Frame& f, size_t k) {
  const float a = f.rgba[4 * k + 3];
  return std::isfinite(a) ? a : 0.0f;
}

glm::dvec3 normal_at(const Frame& f, size_t k) {
  return {f.normal[3 * k], f.normal[3 * k + 1], f.normal[3 * k + 2]};
}

bool is_nan_pixel(const Frame& f, size_t k) {
  for (int c = 0; c < 4; ++c)
    if (!std::isfinite(f.rgba[4 * k + c])) return true;
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(f.normal[3 * k + c])) return true;
  return std::isnan(f.depth[k]);
}

// Relative depth error; +inf where it is not a finite number.
double depth_error(float z, float z_ref) {
  const double e = std::fabs(static_cast<double>(z) - z_ref) / z_ref;
  return std::isfinite(e) ? e : INFINITY;
}

// Angle between two normals in degrees; 180 for a zero or non-finite one.
double normal_error_deg(const glm::dvec3& n, const glm::dvec3& m) {
  const double ln = glm::length(n), lm = glm::length(m);
  if (!(ln > 0.0 && lm > 0.0) || !std::isfinite(ln) || !std::isfinite(lm)) return 180.0;
  // atan2(|n x m|, n . m): accurate near 0 and 180 degrees, where acos is not,
  // and needs neither vector normalised.
  return std::atan2(glm::length(glm::cross(n, m)), glm::dot(n, m)) * (180.0 / M_PI);
}

// Nearest-rank percentile of `v` (sorted in place); NaN for an empty set.
double percentile(std::vector<double>& v, double p) {
  if (v.empty()) return Metrics::kNone;
  std::sort(v.begin(), v.end());
  // Rank ceil(p/100 n), 1-based; computed in integers so p99 of 100 values is exactly rank 99.
  const size_t n = v.size();
  const size_t rank = std::max<size_t>(1, (static_cast<size_t>(std::llround(p * 100.0)) * n + 9999) / 10000);
  return v[std::min(rank, n) - 1];
}

// The fields of Metrics in output order, as (name, integer) or (name, double).
template <class F>
void for_each_field(const Metrics& m, F&& f) {
  f("width", static_cast<uint64_t>(m.width));
  f("height", static_cast<uint64_t>(m.height));
  f("pixels", m.pixels);
  f("reference_hits", m.reference_hits);
  f("method_hits", m.method_hits);
  f("missed", m.missed);
  f("missed_full", m.missed_full);
  f("false_hits", m.false_hits);
  f("fattened", m.fattened);
  f("full_both", m.full_both);
  f("nan_pixels", m.nan_pixels);
  f("z_inconsistent", m.z_inconsistent);
  f("coverage_error", m.coverage_error);
  f("conservative_coverage_error", m.conservative_coverage_error);
  f("coverage_error_ratio", m.coverage_error_ratio);
  f("depth_error_median", m.depth_error_median);
  f("depth_error_p99", m.depth_error_p99);
  f("normal_error_median_deg", m.normal_error_median_deg);
  f("normal_error_p99_deg", m.normal_error_p99_deg);
  f("temporal_instability", m.temporal_instability);
}

std::string format_value(uint64_t v) { return std::to_string(v); }
// %.9g: nine significant digits are more than any metric's meaning needs and
// keep the files readable. NaN and inf are the callers' business (JSON has
// neither).
std::string format_value(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

bool pixel_hit(const Frame& f, size_t k) { return f.rgba[4 * k + 3] > 0.0f; }

Metrics compare(const Frame& image, const Frame& reference, const MetricsOptions& opts) {
  check_pair(image, reference, "image", "reference");
  const int W = image.width, H = image.height, R = std::max(opts.fattening_radius, 0);
  Metrics m;
  m.width = W;
  m.height = H;
  m.pixels = static_cast<uint64_t>(W) * static_cast<uint64_t>(H);

  auto ref_hit_near = [&](int i, int j) {
    for (int y = std::max(j - R, 0); y <= std::min(j + R, H - 1); ++y)
      for (int x = std::max(i - R, 0); x <= std::min(i + R, W - 1); ++x)
        if (pixel_hit(reference, static_cast<size_t>(y) * W + x)) return true;
    return false;
  };

  if (opts.samples_per_pixel != 1 && opts.samples_per_pixel != 4)
    throw Error(ErrorKind::Usage, "samples per pixel must be 1 or 4, not " + std::to_string(opts.samples_per_pixel));
  double coverage_sum = 0.0, conservative_sum = 0.0;
  std::vector<double> depth_err, normal_err;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      const size_t k = static_cast<size_t>(j) * W + i;
      const bool hit = pixel_hit(image, k), ref_hit = pixel_hit(reference, k);
      m.reference_hits += ref_hit;
      m.method_hits += hit;
      m.nan_pixels += is_nan_pixel(image, k);
      m.z_inconsistent += hit != std::isfinite(image.depth[k]);
      if (ref_hit && !hit) {
        ++m.missed;
        m.missed_full += reference.rgba[4 * k + 3] == 1.0f;
      }
      if (hit && !ref_hit) ++(ref_hit_near(i, j) ? m.fattened : m.false_hits);
      const double a_ref = coverage(reference, k);
      coverage_sum += std::fabs(static_cast<double>(coverage(image, k)) - a_ref);
      // A conservative method covers at least what the rays hit, so |c - A_ref| = c - A_ref
      // (max: a reference written before R held the quarters has R = 0 there).
      if (ref_hit)
        conservative_sum += (opts.samples_per_pixel == 1 ? 1.0 : std::max<double>(reference.rgba[4 * k], a_ref)) - a_ref;
      // Depth and normal only where both cover the whole pixel.
      if (image.rgba[4 * k + 3] == 1.0f && reference.rgba[4 * k + 3] == 1.0f) {
        ++m.full_both;
        depth_err.push_back(depth_error(image.depth[k], reference.depth[k]));
        normal_err.push_back(normal_error_deg(normal_at(image, k), normal_at(reference, k)));
      }
    }
  m.coverage_error = coverage_sum / static_cast<double>(m.pixels);
  m.conservative_coverage_error = conservative_sum / static_cast<double>(m.pixels);
  if (conservative_sum > 0.0) m.coverage_error_ratio = coverage_sum / conservative_sum;
  m.depth_error_median = percentile(depth_err, 50.0);
  m.depth_error_p99 = percentile(depth_err, 99.0);
  m.normal_error_median_deg = percentile(normal_err, 50.0);
  m.normal_error_p99_deg = percentile(normal_err, 99.0);
  return m;
}

double temporal_instability(const Frame& a, const Frame& b) {
  check_pair(a, b, "first", "second");
  const size_t n = a.depth.size();
  size_t changed = 0;
  for (size_t k = 0; k < n; ++k) changed += pixel_hit(a, k) != pixel_hit(b, k);
  return static_cast<double>(changed) / static_cast<double>(n);
}

Camera rotate_camera(const Camera& c, double deg) {
  Scene s;
  s.camera = c;
  const CameraFrame cf = make_camera(s);
  const glm::dvec3 t(c.target[0], c.target[1], c.target[2]);
  const glm::dvec3 k = cf.u, v = cf.eye - t;
  // Rotate the eye about the target by Rodrigues' formula around the unit axis u:
  // v' = v cos θ + (u x v) sin θ + u (u . v)(1 − cos θ).
  const double th = deg * (M_PI / 180.0), ct = std::cos(th), st = std::sin(th);
  const glm::dvec3 v2 = v * ct + glm::cross(k, v) * st + k * glm::dot(k, v) * (1.0 - ct);
  Camera out = c;
  for (int a = 0; a < 3; ++a) {
    out.eye[a] = t[a] + v2[a];
    out.up[a] = k[a];  // u is fixed by the rotation; f' x u = R(f x u) keeps r' = R r (no roll)
  }
  return out;
}

std::string to_json(const Metrics& m) {
  std::string out = "{";
  bool first = true;
  for_each_field(m, [&](const char* name, auto v) {
    out += first ? "\n  \"" : ",\n  \"";
    first = false;
    out += name;
    out += "\": ";
    if constexpr (std::is_same_v<decltype(v), double>) {
      // JSON has neither NaN nor inf: NaN (an empty set) is null, inf (an
      // infinitely wrong depth) is written as the largest double.
      if (std::isnan(v)) out += "null";
      else out += format_value(std::isinf(v) ? std::copysign(1.7976931348623157e308, v) : v);
    } else {
      out += format_value(v);
    }
  });
  return out + "\n}\n";
}

std::string metrics_csv_header() {
  std::string out;
  for_each_field(Metrics{}, [&](const char* name, auto) {
    if (!out.empty()) out += ',';
    out += name;
  });
  return out;
}

std::string to_csv_row(const Metrics& m) {
  std::string out;
  bool first = true;
  for_each_field(m, [&](const char*, auto v) {
    if (!first) out += ',';
    first = false;
    if constexpr (std::is_same_v<decltype(v), double>) {
      if (!std::isnan(v)) out += format_value(v);  // %g writes inf as "inf", which CSV readers accept
    } else {
      out += format_value(v);
    }
  });
  return out;
}

}  // namespace beamcast
