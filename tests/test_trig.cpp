// The GLSL sin and cos of shaders/lib/interval.glsl (section "trig"), tested
// as the device runs them, through the evaluation pass: iv_sincos reduces x by
// a three-part Cody-Waite k*pi/2 and evaluates Cephes' sinf/cosf polynomials,
// and i_sin / i_cos widen its values by IV_TRIG_ERR, for |x| <= IV_TRIG_MAX.
// The enclosures of sin(x) and cos(x) on point boxes [x, x] must hold the
// double-precision std::sin / std::cos of x on ~2e7 floats of [-8192, 8192]
// (a uniform grid, the floats around every multiple of pi/4, where the
// reduction cancels most and where k changes, the top binade's end, random
// floats uniform in value and in bit pattern, and small arguments), and be
// no wider than that widening needs; on seeded random and adversarial boxes
// they must hold the exact range. The constants the reduction relies on are
// read from the shader's text, so there is no second copy of them here.

#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "device_fixture.h"
#include "eval/device_eval.h"

namespace beamcast {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

const std::string& trig_section() {
  static const std::string section = [] {
    const std::string src = read_file(std::string(BC_SOURCE_DIR) + "/shaders/lib/interval.glsl");
    size_t begin = src.find("//@section trig");
    size_t end = begin == std::string::npos ? begin : src.find("//@section", begin + 1);
    return begin == std::string::npos ? std::string() : src.substr(begin, end - begin);
  }();
  return section;
}

// `const float NAME = literal;` of the trig section, as glslang makes it: the
// literal read as a double, then rounded to float. NaN where absent.
float shader_constant(const char* name) {
  const std::string& s = trig_section();
  const std::string key = std::string("const float ") + name + " = ";
  size_t at = s.find(key);
  if (at == std::string::npos) return NAN;
  return static_cast<float>(std::strtod(s.c_str() + at + key.size(), nullptr));
}

// IV_TRIG_ERR, spelled `uintBitsToFloat(0x...u)` in the shader. NaN where absent.
float shader_trig_err() {
  const std::string& s = trig_section();
  const std::string key = "#define IV_TRIG_ERR uintBitsToFloat(0x";
  size_t at = s.find(key);
  if (at == std::string::npos) return NAN;
  uint32_t bits = static_cast<uint32_t>(std::strtoul(s.c_str() + at + key.size(), nullptr, 16));
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

float float_from_bits(uint32_t b) {
  float f;
  std::memcpy(&f, &b, sizeof f);
  return f;
}
uint32_t bits_of(float f) {
  uint32_t b;
  std::memcpy(&b, &f, sizeof b);
  return b;
}

// The reduction's premise: k*PIO2_1 and k*PIO2_2 are exact for |k| <= 2^13,
// which covers |x| <= IV_TRIG_MAX, and the three parts sum to pi/2.
TEST(TrigConstants, TheReductionIsExactUpToTrigMax) {
  ASSERT_FALSE(trig_section().empty()) << "no section trig in shaders/lib/interval.glsl";
  const float pio2_1 = shader_constant("IV_PIO2_1"), pio2_2 = shader_constant("IV_PIO2_2"),
              pio2_3 = shader_constant("IV_PIO2_3"), two_over_pi = shader_constant("IV_TWO_OVER_PI"),
              trig_max = shader_constant("IV_TRIG_MAX");
  for (float c : {pio2_1, pio2_2, pio2_3, two_over_pi, trig_max}) ASSERT_TRUE(std::isfinite(c));
  for (int k = -8192; k <= 8192; ++k) {
    float fk = static_cast<float>(k);
    ASSERT_EQ(static_cast<double>(fk * pio2_1), k * static_cast<double>(pio2_1)) << k;
    ASSERT_EQ(static_cast<double>(fk * pio2_2), k * static_cast<double>(pio2_2)) << k;
  }
  long double sum = static_cast<long double>(pio2_1) + pio2_2 + pio2_3;
  EXPECT_LT(std::fabs(sum - 1.57079632679489661923132169163975144L), 2e-15L);
  EXPECT_NEAR(static_cast<double>(two_over_pi), 0.636619772367581343, 1e-7);
  float kmax = std::floor(trig_max * two_over_pi + 0.5f);
  EXPECT_LE(kmax, 8192.0f) << "IV_TRIG_MAX reaches k beyond the exact products";
  const float err = shader_trig_err();
  EXPECT_TRUE(err > 0.0f && err < 1e-6f) << "IV_TRIG_ERR = " << err;
}

const long double kPiL = 3.14159265358979323846264338327950288L;

// The device's enclosures of sin(x) and cos(x) over boxes, in batches that
// keep the buffers small.
class TrigEvaluators {
 public:
  explicit TrigEvaluators(bool exact) {
    ShaderOptions so;
    so.widen_exact = exact;
    sin_ = std::make_unique<DeviceEvaluator>(test::device(), parse("sin(x)"), Evaluator::Interval, so);
    cos_ = std::make_unique<DeviceEvaluator>(test::device(), parse("cos(x)"), Evaluator::Interval, so);
  }
  // For each [lo[i], hi[i]]: the enclosures of sin and of cos.
  void run(const std::vector<float>& lo, const std::vector<float>& hi, std::vector<glm::vec2>& s,
           std::vector<glm::vec2>& c) {
    s.clear();
    c.clear();
    const size_t kBatch = size_t(1) << 20;
    std::vector<Box> boxes;
    for (size_t at = 0; at < lo.size(); at += kBatch) {
      size_t n = std::min(kBatch, lo.size() - at);
      boxes.resize(n);
      for (size_t i = 0; i < n; ++i) boxes[i] = Box{{lo[at + i], 0.0f, 0.0f}, {hi[at + i], 0.0f, 0.0f}};
      std::vector<glm::vec2> rs = sin_->intervals(boxes), rc = cos_->intervals(boxes);
      s.insert(s.end(), rs.begin(), rs.end());
      c.insert(c.end(), rc.begin(), rc.end());
    }
  }

 private:
  std::unique_ptr<DeviceEvaluator> sin_, cos_;
};

// Point boxes: the enclosure holds the double value, and it is no wider than
// the widening by IV_TRIG_ERR needs (each end within 2 IV_TRIG_ERR and a
// rounding of the value), except that an end may be the extremum itself
// near a maximum or minimum (i_sin's extremum test errs towards yes).
struct PointStats {
  long count = 0, violations = 0, loose = 0;
  double max_err = 0.0;  // of the value the enclosure is centred on (within 2^-25 of iv_sincos')
  float arg_err = 0.0f;
  std::string first, first_loose;
  void check(const char* fn, float x, double exact, glm::vec2 got, double err) {
    ++count;
    const double lo = got.x, hi = got.y;
    char buf[256];
    if (!(lo <= exact && exact <= hi)) {
      if (++violations == 1) {
        std::snprintf(buf, sizeof buf, "%s(%.9g) = %.17g not in [%.9g, %.9g]", fn, static_cast<double>(x), exact, lo,
                      hi);
        first = buf;
      }
      return;
    }
    const double slack = 2.0 * err + std::ldexp(1.0, -24);
    bool lo_ok = lo >= exact - slack || (lo == -1.0 && exact <= -1.0 + 1e-4);
    bool hi_ok = hi <= exact + slack || (hi == 1.0 && exact >= 1.0 - 1e-4);
    if (!(lo_ok && hi_ok) && ++loose == 1) {
      std::snprintf(buf, sizeof buf, "%s(%.9g) = %.17g: [%.9g, %.9g] is wider than 2 IV_TRIG_ERR", fn,
                    static_cast<double>(x), exact, lo, hi);
      first_loose = buf;
    }
    double centre = hi < 1.0 ? hi - err : lo > -1.0 ? lo + err : exact;
    if (std::fabs(centre - exact) > max_err) max_err = std::fabs(centre - exact), arg_err = x;
  }
};

void check_points(TrigEvaluators& dev, const char* what, const std::vector<float>& xs, float err, long& total) {
  std::vector<glm::vec2> s, c;
  dev.run(xs, xs, s, c);
  ASSERT_EQ(s.size(), xs.size());
  PointStats ps, pc;
  for (size_t i = 0; i < xs.size(); ++i) {
    const double x = xs[i];
    ps.check("sin", xs[i], std::sin(x), s[i], err);
    pc.check("cos", xs[i], std::cos(x), c[i], err);
  }
  total += ps.count;
  std::printf("[ trig     ] %-14s %9ld points: max |sin err| %.3g at x = %.9g, max |cos err| %.3g at x = %.9g "
              "(IV_TRIG_ERR %.3g)\n",
              what, ps.count, ps.max_err, static_cast<double>(ps.arg_err), pc.max_err,
              static_cast<double>(pc.arg_err), static_cast<double>(err));
  std::fflush(stdout);
  for (const PointStats* st : {&ps, &pc}) {
    EXPECT_EQ(st->violations, 0) << what << ": " << st->violations << " of " << st->count
                                 << " points outside the enclosure; first: " << st->first;
    EXPECT_EQ(st->loose, 0) << what << ": " << st->loose << " of " << st->count
                            << " enclosures too wide; first: " << st->first_loose;
  }
}

TEST(DeviceTrig, PointEnclosuresHoldSinAndCosOnMinus8192To8192) {
  const float trig_max = shader_constant("IV_TRIG_MAX"), err = shader_trig_err();
  ASSERT_EQ(trig_max, 8192.0f) << "the point sets below cover [-8192, 8192]";
  ASSERT_TRUE(err > 0.0f);
  TrigEvaluators dev(false);
  long total = 0;
  std::vector<float> xs;

  // (1) A uniform grid of 8e6 + 1 points, both ends included.
  const int kGrid = 8000000;
  for (int i = 0; i <= kGrid; ++i) xs.push_back(static_cast<float>(-8192.0 + 16384.0 * i / kGrid));
  check_points(dev, "uniform grid", xs, err, total);

  // (2) The 257 floats around each multiple of pi/4 (odd: where k changes;
  //     even: multiples of pi/2, where x - k*pi/2 cancels most).
  xs.clear();
  const long double kPio4 = kPiL / 4;
  const int kMaxM = static_cast<int>(8192.0L / kPio4);
  for (int m = -kMaxM; m <= kMaxM; ++m) {
    float x0 = static_cast<float>(m * kPio4), lo = x0, hi = x0;
    for (int j = 0; j < 128; ++j) lo = std::nextafter(lo, -INFINITY), hi = std::nextafter(hi, INFINITY);
    for (float x = lo;; x = std::nextafter(x, INFINITY)) {
      if (std::fabs(x) <= trig_max) xs.push_back(x);
      if (x == hi) break;
    }
  }
  check_points(dev, "near k*pi/4", xs, err, total);

  // (3) Every float of [8064, 8192] and [-8192, -8064]: the largest k.
  xs.clear();
  for (uint32_t b = bits_of(8064.0f); b <= bits_of(8192.0f); ++b) {
    xs.push_back(float_from_bits(b));
    xs.push_back(-float_from_bits(b));
  }
  check_points(dev, "[8064, 8192]", xs, err, total);

  // (4) Random floats, uniform in value and uniform in bit pattern.
  xs.clear();
  std::mt19937 g(0x5eedu);
  const uint32_t max_bits = bits_of(trig_max);
  for (int i = 0; i < 3000000; ++i) {
    double u = (static_cast<double>(g()) + 0.5) / 4294967296.0;
    xs.push_back(static_cast<float>(-8192.0 + 16384.0 * u));
    float f = float_from_bits(g() % (max_bits + 1));
    xs.push_back((g() & 1u) ? -f : f);
  }
  check_points(dev, "random", xs, err, total);

  // (5) Small arguments: k = 0, r = x, including denormals and zeros.
  xs = {0.0f, -0.0f};
  for (float x = FLT_TRUE_MIN; x < 1.0f; x = std::fmax(x * 1.0001f, std::nextafter(x, INFINITY))) {
    xs.push_back(x);
    xs.push_back(-x);
  }
  check_points(dev, "small |x| < 1", xs, err, total);

  RecordProperty("points", static_cast<int>(total));
  EXPECT_GE(total, 20000000L);
  test::expect_no_validation();
}

// Signs and quadrants at multiples of pi/2 and a few known values.
TEST(DeviceTrig, QuadrantsAndKnownValues) {
  const float err = shader_trig_err();
  TrigEvaluators dev(false);
  std::vector<float> xs = {0.0f, 1.0f, -1.0f, 3.0f, -4.0f, 6.0f, 100.0f, -8192.0f, 8192.0f};
  for (int m = -8; m <= 8; ++m) xs.push_back(static_cast<float>(m * (kPiL / 2)));
  long total = 0;
  check_points(dev, "known values", xs, err, total);
  test::expect_no_validation();
}

// The exact range of sin (cos: phase 0) over [a, b]: the end points' values
// and +-1 where the box holds a maximum or minimum, in long double (where a
// float end point is within long double's rounding of an extremum, its value
// rounds to +-1 in double anyway).
void exact_range(long double a, long double b, bool cosine, double& lo, double& hi) {
  const long double two_pi = 2 * kPiL, peak = cosine ? 0.0L : kPiL / 2;
  auto f = [&](long double x) { return static_cast<double>(cosine ? std::cos(x) : std::sin(x)); };
  auto holds = [&](long double off) { return std::ceil((a - off) / two_pi) * two_pi + off <= b; };
  lo = std::fmin(f(a), f(b));
  hi = std::fmax(f(a), f(b));
  if (b - a >= two_pi || holds(peak)) hi = 1.0;
  if (b - a >= two_pi || holds(peak + kPiL)) lo = -1.0;
}

// An end point that breaks careless trig code: within a few ulps of k pi/2
// (where the reduction cancels, the quadrant turns and the extremum test
// decides), at IV_TRIG_MAX and just past it, zeros, denormals, huge.
float adversarial(std::mt19937& rng) {
  std::uniform_int_distribution<int> pick(0, 9), k(-5215, 5215), ulps(-4, 4);
  switch (pick(rng)) {
    case 0: return 8192.0f;
    case 1: return -8192.0f;
    case 2: return std::nextafter(8192.0f, INFINITY);
    case 3: return (rng() & 1u) ? 0.0f : -0.0f;
    case 4: return (rng() & 1u) ? 1e-40f : -1e-30f;
    case 5: return (rng() & 1u) ? 1e5f : -3e38f;
    default: {
      float x = static_cast<float>(k(rng) * (kPiL / 2));
      for (int n = ulps(rng); n != 0; n += n > 0 ? -1 : 1) x = std::nextafter(x, n > 0 ? INFINITY : -INFINITY);
      return x;
    }
  }
}

// Random boxes, mostly inside [-8192, 8192], with widths from 7 down to 1e-7
// of the scale, adversarial end points and point boxes: the device's
// enclosures hold the exact range, in both widening modes.
TEST(DeviceTrig, BoxEnclosuresHoldTheRange) {
  for (bool exact : {false, true}) {
    TrigEvaluators dev(exact);
    std::mt19937 rng(exact ? 271828u : 314159u);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f), u01(0.0f, 1.0f);
    const int kBoxes = 1 << 20;
    std::vector<float> lo(kBoxes), hi(kBoxes);
    for (int i = 0; i < kBoxes; ++i) {
      float scale = u01(rng) < 0.5f ? 8192.0f : 10.0f;
      float c = scale * u(rng), w = 7.0f * std::pow(10.0f, -8.0f * u01(rng));
      float a = c - 0.5f * w, b = c + 0.5f * w, r = u01(rng);
      if (r < 0.15f) a = adversarial(rng);
      else if (r < 0.30f) b = adversarial(rng);
      else if (r < 0.40f) a = b = adversarial(rng);
      else if (r < 0.45f) b = a;
      else if (r < 0.55f) b = std::nextafter(a = adversarial(rng), INFINITY);  // one ulp wide across k pi/2
      if (a > b) std::swap(a, b);
      lo[i] = a;
      hi[i] = b;
    }
    std::vector<glm::vec2> s, c;
    dev.run(lo, hi, s, c);
    long violations = 0;
    std::string first;
    for (int i = 0; i < kBoxes; ++i)
      for (bool cosine : {false, true}) {
        double elo, ehi;
        exact_range(lo[i], hi[i], cosine, elo, ehi);
        glm::vec2 got = cosine ? c[i] : s[i];
        if (got.x <= elo && ehi <= got.y) continue;
        if (++violations == 1) {
          char buf[256];
          std::snprintf(buf, sizeof buf, "%s over [%.9g, %.9g]: range [%.17g, %.17g], device [%.9g, %.9g]",
                        cosine ? "cos" : "sin", static_cast<double>(lo[i]), static_cast<double>(hi[i]), elo, ehi,
                        static_cast<double>(got.x), static_cast<double>(got.y));
          first = buf;
        }
      }
    EXPECT_EQ(violations, 0) << (exact ? "exact" : "fast") << " widening: " << violations << " of " << 2 * kBoxes
                             << " enclosures miss the range; first: " << first;
  }
  test::expect_no_validation();
}

}  // namespace
}  // namespace beamcast
