// The GLSL sin/cos of shaders/lib/interval.glsl (section "trig"): iv_sincos
// reduces x by a three-part Cody-Waite k*pi/2 and evaluates Cephes' sinf/cosf
// polynomials, in float add and mul only, and claims |error| <= IV_TRIG_ERR =
// 2^-22 for |x| <= IV_TRIG_MAX = 8192. Here iv_sincos is re-implemented in C++
// float arithmetic operation for operation (same constants, same order, one
// rounding per operation, nothing contracted into an fma) and compared with
// double-precision std::sin / std::cos on ~2e7 floats of [-8192, 8192]:
// a uniform grid, the floats around every multiple of pi/4 (where the
// reduction cancels most and where k changes), the top binade's end, and
// random floats (uniform in value and uniform in bit pattern).
//
// The mirror is tied to the shader text: TrigMirror.MatchesTheShaderSource
// fails when iv_sincos in the GLSL changes, so that this file is updated too.

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

// No fused multiply-add: GLSL's `precise` forbids it, so the mirror must not
// have one either (each step below is also its own statement).
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

namespace {

// glslang reads a float literal as a double and converts it to float when it
// emits the SPIR-V constant; do the same.
constexpr float glsl_float(double d) { return static_cast<float>(d); }

// The constants of the trig section, spelled as in the shader.
const float kPio2_1 = glsl_float(1.5703125);
const float kPio2_2 = glsl_float(4.837512969970703125e-4);
const float kPio2_3 = glsl_float(7.54978995489188216e-8);
const float kTwoOverPi = glsl_float(0.636619772367581343);
const float kTrigMax = glsl_float(8192.0);
const double kTrigErr = std::ldexp(1.0, -22);  // uintBitsToFloat(0x34800000u)
// Polynomial coefficients (the literals of iv_sincos; S1 is written negated).
const float kS1 = -glsl_float(1.9515295891e-4);
const float kS2 = glsl_float(8.3321608736e-3);
const float kS3 = glsl_float(1.6666654611e-1);
const float kC1 = glsl_float(2.443315711809948e-5);
const float kC2 = glsl_float(1.388731625493765e-3);
const float kC3 = glsl_float(4.166664568298827e-2);

struct SinCos {
  float s, c;
};

// iv_sincos of interval.glsl, one float operation per statement:
//   precise float k = floor(x * IV_TWO_OVER_PI + 0.5);
//   precise float r = ((x - k * IV_PIO2_1) - k * IV_PIO2_2) - k * IV_PIO2_3;
//   precise float z = r * r;
//   precise float s = r + r * z * ((-1.9515295891e-4 * z + 8.3321608736e-3) * z - 1.6666654611e-1);
//   precise float c = 1.0 - 0.5 * z + z * z * ((2.443315711809948e-5 * z - 1.388731625493765e-3) * z
//                     + 4.166664568298827e-2);
//   int q = int(k - 4.0 * floor(k * 0.25));
SinCos iv_sincos(float x) {
  // k = floor(x * IV_TWO_OVER_PI + 0.5)
  float t0 = x * kTwoOverPi;
  float t1 = t0 + 0.5f;
  float k = std::floor(t1);
  // r = ((x - k * IV_PIO2_1) - k * IV_PIO2_2) - k * IV_PIO2_3
  float kp1 = k * kPio2_1;
  float r1 = x - kp1;
  float kp2 = k * kPio2_2;
  float r2 = r1 - kp2;
  float kp3 = k * kPio2_3;
  float r = r2 - kp3;
  // z = r * r
  float z = r * r;
  // s = r + ((r * z) * (((S1 * z + S2) * z) - S3))
  float sa = kS1 * z;
  float sb = sa + kS2;
  float sc = sb * z;
  float sd = sc - kS3;
  float rz = r * z;
  float se = rz * sd;
  float s = r + se;
  // c = (1.0 - 0.5 * z) + ((z * z) * (((C1 * z - C2) * z) + C3))
  float hz = 0.5f * z;
  float ca = 1.0f - hz;
  float zz = z * z;
  float cb = kC1 * z;
  float cc = cb - kC2;
  float cd = cc * z;
  float ce = cd + kC3;
  float cf = zz * ce;
  float c = ca + cf;
  // q = int(k - 4.0 * floor(k * 0.25))
  float k4 = k * 0.25f;
  float fk4 = std::floor(k4);
  float m4 = 4.0f * fk4;
  int q = static_cast<int>(k - m4);
  if (q == 0) return {s, c};
  if (q == 1) return {c, -s};
  if (q == 2) return {-s, -c};
  return {-c, s};
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// Collapses runs of white space to one space.
std::string squeeze(const std::string& s) {
  std::string out;
  bool space = false;
  for (char ch : s) {
    if (ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r') {
      space = true;
      continue;
    }
    if (space && !out.empty()) out += ' ';
    space = false;
    out += ch;
  }
  return out;
}

TEST(TrigMirror, MatchesTheShaderSource) {
  const std::string src = read_file(std::string(BC_SOURCE_DIR) + "/shaders/lib/interval.glsl");
  ASSERT_FALSE(src.empty()) << "cannot read shaders/lib/interval.glsl";
  size_t sec = src.find("//@section trig");
  ASSERT_NE(sec, std::string::npos);
  size_t begin = src.find("vec2 iv_sincos(float x) {", sec);
  ASSERT_NE(begin, std::string::npos);
  size_t end = src.find("\n}\n", begin);
  ASSERT_NE(end, std::string::npos);
  const std::string body = squeeze(src.substr(begin, end + 2 - begin));
  const std::string mirrored = squeeze(R"(vec2 iv_sincos(float x) {
  precise float k = floor(x * IV_TWO_OVER_PI + 0.5);
  precise float r = ((x - k * IV_PIO2_1) - k * IV_PIO2_2) - k * IV_PIO2_3;
  precise float z = r * r;
  precise float s = r + r * z * ((-1.9515295891e-4 * z + 8.3321608736e-3) * z - 1.6666654611e-1);
  precise float c = 1.0 - 0.5 * z + z * z * ((2.443315711809948e-5 * z - 1.388731625493765e-3) * z + 4.166664568298827e-2);
  int q = int(k - 4.0 * floor(k * 0.25));  // k mod 4, also for negative k
  if (q == 0) return vec2(s, c);
  if (q == 1) return vec2(c, -s);
  if (q == 2) return vec2(-s, -c);
  return vec2(-c, s);
})");
  EXPECT_EQ(body, mirrored) << "iv_sincos changed in interval.glsl: update the C++ mirror in this file";

  const std::string section = squeeze(src.substr(sec, begin - sec));
  for (const char* line : {"const float IV_PIO2_1 = 1.5703125;",
                           "const float IV_PIO2_2 = 4.837512969970703125e-4;",
                           "const float IV_PIO2_3 = 7.54978995489188216e-8;",
                           "const float IV_TWO_OVER_PI = 0.636619772367581343;",
                           "const float IV_TRIG_MAX = 8192.0;",
                           "#define IV_TRIG_ERR uintBitsToFloat(0x34800000u)"})
    EXPECT_NE(section.find(line), std::string::npos) << "constant changed in interval.glsl: " << line;
  // 0x34800000 is 2^-22.
  uint32_t bits = 0x34800000u;
  float err;
  std::memcpy(&err, &bits, sizeof err);
  EXPECT_EQ(static_cast<double>(err), kTrigErr);
}

// The reduction's premise: k*PIO2_1 and k*PIO2_2 are exact for |k| <= 2^13,
// which covers |x| <= 8192 (|k| <= 5215), and the three parts sum to pi/2.
TEST(TrigMirror, ReductionConstants) {
  for (int k = -8192; k <= 8192; ++k) {
    float fk = static_cast<float>(k);
    ASSERT_EQ(static_cast<double>(fk * kPio2_1), k * static_cast<double>(kPio2_1)) << k;
    ASSERT_EQ(static_cast<double>(fk * kPio2_2), k * static_cast<double>(kPio2_2)) << k;
  }
  long double sum = static_cast<long double>(kPio2_1) + kPio2_2 + kPio2_3;
  EXPECT_LT(std::fabs(sum - 1.57079632679489661923132169163975144L), 2e-15L);
  float kmax = std::floor(kTrigMax * kTwoOverPi + 0.5f);
  EXPECT_EQ(kmax, 5215.0f);
}

struct ErrStats {
  double max_s = 0.0, max_c = 0.0;
  float arg_s = 0.0f, arg_c = 0.0f;
  long count = 0;
  long non_finite = 0;  // NaN or inf results
  float arg_bad = 0.0f;
  void merge(const ErrStats& o) {
    if (o.max_s > max_s) max_s = o.max_s, arg_s = o.arg_s;
    if (o.max_c > max_c) max_c = o.max_c, arg_c = o.arg_c;
    if (o.non_finite > 0 && non_finite == 0) arg_bad = o.arg_bad;
    count += o.count;
    non_finite += o.non_finite;
  }
};

inline void check(float x, ErrStats& st) {
  SinCos sc = iv_sincos(x);
  double xd = x;
  double es = std::fabs(static_cast<double>(sc.s) - std::sin(xd));
  double ec = std::fabs(static_cast<double>(sc.c) - std::cos(xd));
  ++st.count;
  if (!std::isfinite(es) || !std::isfinite(ec)) {
    if (st.non_finite++ == 0) st.arg_bad = x;
    return;
  }
  if (es > st.max_s) st.max_s = es, st.arg_s = x;
  if (ec > st.max_c) st.max_c = ec, st.arg_c = x;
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

std::string fmt_stats(const char* name, const ErrStats& st) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%-22s %9ld points: max |sin err| %.4g (%.3f x 2^-22) at x = %.9g, "
                "max |cos err| %.4g (%.3f x 2^-22) at x = %.9g",
                name, st.count, st.max_s, st.max_s / kTrigErr, static_cast<double>(st.arg_s), st.max_c,
                st.max_c / kTrigErr, static_cast<double>(st.arg_c));
  return buf;
}

TEST(TrigAccuracy, WithinTwoToMinus22OnMinus8192To8192) {
  if (FLT_EVAL_METHOD != 0) GTEST_SKIP() << "float arithmetic is evaluated in higher precision here";
  ErrStats total;

  // (1) A uniform grid of 8e6 + 1 points, both ends included.
  ErrStats grid;
  const int kGrid = 8000000;
  for (int i = 0; i <= kGrid; ++i) {
    double xd = -8192.0 + 16384.0 * static_cast<double>(i) / kGrid;
    check(static_cast<float>(xd), grid);
  }
  check(-kTrigMax, grid);
  check(kTrigMax, grid);

  // (2) The 257 floats around each multiple of pi/4 (odd: where k changes;
  //     even: multiples of pi/2, where x - k*pi/2 cancels most).
  ErrStats near;
  const long double kPio4 = 0.785398163397448309615660845819875721L;
  const int kMaxM = static_cast<int>(8192.0L / kPio4);  // 10430
  for (int m = -kMaxM; m <= kMaxM; ++m) {
    float x0 = static_cast<float>(m * kPio4);
    float lo = x0, hi = x0;
    for (int j = 0; j < 128; ++j) lo = std::nextafter(lo, -INFINITY);
    for (int j = 0; j < 128; ++j) hi = std::nextafter(hi, INFINITY);
    for (float x = lo;; x = std::nextafter(x, INFINITY)) {
      if (std::fabs(x) <= kTrigMax) check(x, near);
      if (x == hi) break;
    }
  }

  // (3) Every float of [8064, 8192] and [-8192, -8064]: the largest k.
  ErrStats top;
  for (uint32_t b = bits_of(8064.0f); b <= bits_of(8192.0f); ++b) {
    check(float_from_bits(b), top);
    check(-float_from_bits(b), top);
  }

  // (4) Random floats, uniform in value and uniform in bit pattern.
  ErrStats rnd;
  std::mt19937 g(0x5eedu);
  const uint32_t max_bits = bits_of(kTrigMax);
  for (int i = 0; i < 3000000; ++i) {
    double u = (static_cast<double>(g()) + 0.5) / 4294967296.0;
    check(static_cast<float>(-8192.0 + 16384.0 * u), rnd);
    uint32_t b = g() % (max_bits + 1);
    float f = float_from_bits(b);
    check((g() & 1u) ? -f : f, rnd);
  }

  // (5) Small arguments: k = 0, r = x, including denormals and zeros.
  ErrStats small;
  check(0.0f, small);
  check(-0.0f, small);
  for (float x = FLT_TRUE_MIN; x < 1.0f; x = std::fmax(x * 1.0001f, std::nextafter(x, INFINITY))) {
    check(x, small);
    check(-x, small);
  }

  for (const ErrStats* s : {&grid, &near, &top, &rnd, &small}) total.merge(*s);
  const std::string lines[] = {fmt_stats("uniform grid", grid), fmt_stats("near k*pi/4", near),
                               fmt_stats("[8064, 8192]", top), fmt_stats("random", rnd),
                               fmt_stats("small |x| < 1", small), fmt_stats("all", total)};
  for (const std::string& l : lines) std::printf("[ trig     ] %s\n", l.c_str());
  std::fflush(stdout);

  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", total.max_s);
  RecordProperty("max_sin_error", buf);
  std::snprintf(buf, sizeof buf, "%.6g", total.max_c);
  RecordProperty("max_cos_error", buf);
  std::snprintf(buf, sizeof buf, "%.6g", kTrigErr);
  RecordProperty("IV_TRIG_ERR", buf);
  RecordProperty("points", static_cast<int>(total.count));

  EXPECT_GE(total.count, 20000000L);
  EXPECT_EQ(total.non_finite, 0) << "first at x = " << total.arg_bad;
  EXPECT_LE(total.max_s, kTrigErr) << lines[5];
  EXPECT_LE(total.max_c, kTrigErr) << lines[5];
}

// Signs and quadrants at exact multiples of pi/2 and a few known values.
TEST(TrigAccuracy, QuadrantsAndKnownValues) {
  struct C {
    float x;
    double s, c;
  };
  for (C c : {C{0.0f, 0.0, 1.0}, C{1.0f, std::sin(1.0), std::cos(1.0)},
              C{-1.0f, -std::sin(1.0), std::cos(1.0)}, C{3.0f, std::sin(3.0), std::cos(3.0)},
              C{-4.0f, std::sin(-4.0), std::cos(-4.0)}, C{6.0f, std::sin(6.0), std::cos(6.0)},
              C{100.0f, std::sin(100.0), std::cos(100.0)}, C{-8192.0f, std::sin(-8192.0), std::cos(-8192.0)}}) {
    SinCos sc = iv_sincos(c.x);
    EXPECT_NEAR(sc.s, c.s, kTrigErr) << c.x;
    EXPECT_NEAR(sc.c, c.c, kTrigErr) << c.x;
  }
  // Quarter turns: the quadrant logic picks the right sign and function.
  for (int m = -8; m <= 8; ++m) {
    float x = static_cast<float>(m * 1.57079632679489661923);
    SinCos sc = iv_sincos(x);
    EXPECT_NEAR(sc.s, std::sin(static_cast<double>(x)), kTrigErr) << "m = " << m;
    EXPECT_NEAR(sc.c, std::cos(static_cast<double>(x)), kTrigErr) << "m = " << m;
  }
}

}  // namespace
