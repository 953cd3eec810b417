// The affine form's rules past the polynomial ones (shaders/lib/affine.glsl:
// abs, min, max, sqrt, exp, log, division, real and negative powers, sin,
// cos, atan, tan), on the device: at random points of random boxes and ray
// segments, with end points at the rules' edges (0 of both signs, denormals,
// the domains' edges, huge and tiny values), the exact F(p), enclosed in
// double by the CPU reference, must lie in the form's range. Each rule's
// error term is necessary: compiled without it (BC_AF_DROP), the same test
// finds violations. The form must not give up (the whole line) where the
// natural extension does not. And the rules must pay: where a formula cancels itself,
// the form is far narrower than the natural extension on small boxes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "cpu/evaluate.h"
#include "device_fixture.h"
#include "eval/device_eval.h"
#include "interval/interval.h"

namespace beamcast {
namespace {

struct RuleCase {
  const char* name;
  const char* formula;
  float scale;  // boxes mostly inside [-scale, scale]^3
  int drop;     // the BC_AF_DROP term its rules rest on (0: none tested here)
  // The formula that shows the term's loss, if not this one, and its
  // scale: a range alone holds f's values at the ends, which a line
  // without its error term still gives for a monotone f, so the loss shows
  // where a linear part cancels f's (e^x - x about 0).
  const char* cancelling = nullptr;
  float cancelling_scale = 1;
};

const RuleCase kRules[] = {
    {"abs", "abs(x) - abs(y*z - 1) + abs(x - y)", 3, 1},
    {"min", "min(x*x, y) - min(z, x + y)", 3, 1},
    {"max", "max(x, -x) - max(y*y, z) + max(x*y, 1)", 3, 1},
    {"minmax_close", "min(x, x + 1e-6*y) + max(z, 1.0000001*z)", 2, 0},
    {"csg", "max(sqrt(x^2 + y^2 + z^2) - 1, 0.7 - sqrt((x - 0.5)^2 + y^2 + z^2))", 2, 0},
    {"sqrt", "sqrt(x) + sqrt(y*y + z*z) - sqrt(x*y)", 4, 2},
    {"sqrt_edge", "sqrt(x - 1) + sqrt(1e-30*y) + sqrt(z*z)", 2, 0},
    {"exp", "exp(x) - exp(2*y - z)", 30, 3, "exp(x) - x + 0*y*z", 1},
    {"exp_blend", "exp(-4*(x*x + y*y)) + exp(-4*((x - 0.5)^2 + z*z)) - 0.5", 3, 0},
    {"log", "log(x) - log(y*y + z)", 4, 2, "log(x) - x + 0*y*z", 2},
    {"rcp", "1/x + y/(z - 1) - 3/(x*y)", 3, 2},
    {"div_const", "x/3 - y/(-7) + z/1e-3", 3, 0},
    {"neg_powers", "x^-1 + y^-2 - z^-3 + (x*y)^-64", 2, 2, "x^-1 + x + 0*y*z", 2},
    {"large_powers", "x^65 - y^-70 + z^1000", 1.05f, 0},
    {"pow", "pow(x, 0.5) + pow(y, z) - (x*x + 1)^(1/3)", 4, 2, "pow(x, 0.5) - 0.5*x + 0*y*z", 2},
    {"sin", "sin(x) + sin(y*z)", 20, 3},
    {"cos", "cos(x) - cos(y + z)", 20, 3},
    {"atan", "atan(x) + atan(y/z)", 30, 3},
    {"tan", "tan(x) + tan(2*y)", 4, 0},
    {"trig_large", "sin(1000*x) + cos(3000*y) + atan(1e6*z)", 3, 0},
    {"gyroid", "sin(x)*cos(y) + sin(y)*cos(z) + sin(z)*cos(x)", 10, 3},
    {"sheet", "abs(z - 0.25*sin(2*x)*cos(2*y)) - 0.002", 2, 0},
    {"domain_sqrt", "sqrt(x) + sqrt(y) + sqrt(z) - 1", 2, 0},
    {"log_axis", "log(x^2 + y^2) - z", 2, 0},
    {"pole", "1/x + y", 2, 0},
};

constexpr int kBoxes = 4096;
constexpr int kPoints = 8;

// End points at the rules' edges: zeros, denormals, FLT_MIN, the floats
// beside 0 and 1, the domains' and the trig reduction's edges, huge values.
float edge(std::mt19937& rng) {
  static const float kVals[] = {0.0f,   -0.0f,       1e-30f,  -1e-30f,  1.17549435e-38f, -1.17549435e-38f,
                                1e-40f, -1e-40f,     1.0f,    -1.0f,    0.99999994f,     1.0000001f,
                                1e-20f, 7.8886e-31f, 88.0f,   -88.0f,   1.5707964f,      -1.5707964f,
                                3.1415927f, 8192.0f, 1e5f,    -1e5f,    1e30f,           -1e30f};
  return kVals[std::uniform_int_distribution<size_t>(0, std::size(kVals) - 1)(rng)];
}

void random_axis(std::mt19937& rng, float scale, float& lo, float& hi) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), u01(0.0f, 1.0f);
  float c = scale * u(rng);
  float w = scale * std::pow(10.0f, -7.0f * u01(rng));
  lo = c - 0.5f * w;
  hi = c + 0.5f * w;
  float r = u01(rng);
  if (r < 0.10f) lo = edge(rng);
  else if (r < 0.20f) hi = edge(rng);
  else if (r < 0.25f) hi = lo;
  else if (r < 0.30f) {  // a box just past an edge
    lo = edge(rng);
    hi = lo + w;
  }
  if (lo > hi) std::swap(lo, hi);
}

float inside(std::mt19937& rng, float lo, float hi) {
  float r = std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
  if (r < 0.125f) return lo;
  if (r < 0.25f) return hi;
  float p = lo + (hi - lo) * std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
  return std::fmin(std::fmax(p, lo), hi);
}

struct Result {
  long pairs = 0, violations = 0, useful = 0, natural_useful = 0;
  std::string first;
};

bool contains(glm::vec2 got, const Interval& ref) { return got.x <= ref.lo && ref.hi <= got.y; }
// Finite, or empty (F undefined on the whole box): the form did not give up.
bool useful(glm::vec2 r) { return (std::isfinite(r.x) && std::isfinite(r.y)) || r.x > r.y; }

Result check_boxes(const char* formula, float scale, const ShaderOptions& so, unsigned seed) {
  Expr e = parse(formula);
  DeviceEvaluator ev(test::device(), e, Evaluator::Affine, so);
  std::mt19937 rng(seed);
  std::vector<Box> boxes(kBoxes);
  for (Box& b : boxes)
    for (int a = 0; a < 3; ++a) random_axis(rng, scale, b.lo[a], b.hi[a]);
  std::vector<glm::vec2> got = ev.intervals(boxes);
  std::vector<glm::vec2> nat = DeviceEvaluator(test::device(), e, Evaluator::Interval).intervals(boxes);
  Result res;
  for (size_t i = 0; i < boxes.size(); ++i) {
    res.useful += useful(got[i]);
    res.natural_useful += useful(nat[i]);
    for (int k = 0; k < kPoints; ++k) {
      const Box& b = boxes[i];
      float p[3];
      for (int a = 0; a < 3; ++a) p[a] = inside(rng, b.lo[a], b.hi[a]);
      Interval ref = eval_interval(e, Interval::point(p[0]), Interval::point(p[1]), Interval::point(p[2]));
      ++res.pairs;
      if (ref.is_empty() || contains(got[i], ref)) continue;  // (undefined at p: nothing to enclose)
      if (++res.violations == 1) {
        char buf[512];
        std::snprintf(buf, sizeof buf,
                      "box [%.9g,%.9g]x[%.9g,%.9g]x[%.9g,%.9g] point (%.9g,%.9g,%.9g): exact in [%.17g, %.17g], "
                      "form [%.9g, %.9g]",
                      b.lo.x, b.hi.x, b.lo.y, b.hi.y, b.lo.z, b.hi.z, p[0], p[1], p[2], ref.lo, ref.hi, got[i].x,
                      got[i].y);
        res.first = buf;
      }
    }
  }
  return res;
}

Result check_segments(const RuleCase& c, unsigned seed) {
  Expr e = parse(c.formula);
  DeviceEvaluator ev(test::device(), e, Evaluator::Affine, {}, false, false, true);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), u01(0.0f, 1.0f);
  std::vector<Segment> segs(kBoxes);
  for (Segment& s : segs) {
    for (int a = 0; a < 3; ++a) {
      s.o[a] = 2.0f * c.scale * u(rng);
      s.d[a] = u(rng);
      float r = u01(rng);
      if (r < 0.05f) s.d[a] = edge(rng) * 1e-5f;  // axis-parallel, tiny and denormal slopes
      else if (r < 0.10f) s.o[a] = edge(rng);     // eyes on the domains' edges
    }
    float t0 = 3.0f * u01(rng), w = 3.0f * std::pow(10.0f, -7.0f * u01(rng));
    s.t0 = t0;
    s.t1 = u01(rng) < 0.05f ? t0 : t0 + w;
  }
  std::vector<glm::vec2> got = ev.segment_ranges(segs);
  Result res;
  for (const Segment& s : segs) {
    size_t i = &s - segs.data();
    res.useful += useful(got[i]);
    for (int k = 0; k < kPoints; ++k) {
      float t = inside(rng, s.t0, s.t1);
      Interval X[3];
      for (int a = 0; a < 3; ++a)
        X[a] = iv::apply(Op::Add, Interval::point(s.o[a]), iv::apply(Op::Mul, Interval::point(t), Interval::point(s.d[a]), 0),
                         0);
      Interval ref = eval_interval(e, X[0], X[1], X[2]);
      ++res.pairs;
      if (ref.is_empty() || contains(got[i], ref)) continue;
      if (++res.violations == 1) {
        char buf[512];
        std::snprintf(buf, sizeof buf,
                      "o (%.9g,%.9g,%.9g) d (%.9g,%.9g,%.9g) t in [%.9g,%.9g] at %.9g: exact in [%.17g, %.17g], "
                      "form [%.9g, %.9g]",
                      s.o.x, s.o.y, s.o.z, s.d.x, s.d.y, s.d.z, s.t0, s.t1, t, ref.lo, ref.hi, got[i].x, got[i].y);
        res.first = buf;
      }
    }
  }
  return res;
}

class DeviceAffineRules : public ::testing::TestWithParam<int> {};

TEST_P(DeviceAffineRules, ExactValueLiesInTheFormOverBoxes) {
  const RuleCase& c = kRules[GetParam()];
  Result r = check_boxes(c.formula, c.scale, {}, 4242u + static_cast<unsigned>(GetParam()));
  EXPECT_EQ(r.violations, 0) << c.name << " (" << c.formula << "): " << r.violations << " of " << r.pairs
                             << " pairs; first: " << r.first;
  EXPECT_GE(r.useful, r.natural_useful * 9 / 10)
      << c.name << ": the form gives up on " << kBoxes - r.useful << " boxes, the natural extension on "
      << kBoxes - r.natural_useful;
  test::expect_no_validation();
}

TEST_P(DeviceAffineRules, ExactValueLiesInTheFormAlongSegments) {
  const RuleCase& c = kRules[GetParam()];
  Result r = check_segments(c, 5151u + static_cast<unsigned>(GetParam()));
  EXPECT_EQ(r.violations, 0) << c.name << " (" << c.formula << "): " << r.violations << " of " << r.pairs
                             << " pairs; first: " << r.first;
  test::expect_no_validation();
}

INSTANTIATE_TEST_SUITE_P(EveryRule, DeviceAffineRules, ::testing::Range(0, static_cast<int>(std::size(kRules))),
                         [](const auto& p) { return std::string(kRules[p.param].name); });

// Without the error term its rules rest on, the form misses exact values:
// the term is necessary, and the test above can see it go.
std::vector<int> drop_cases() {
  std::vector<int> idx;
  for (int i = 0; i < static_cast<int>(std::size(kRules)); ++i)
    if (kRules[i].drop != 0) idx.push_back(i);
  return idx;
}

class DeviceAffineErrorTerms : public ::testing::TestWithParam<int> {};

TEST_P(DeviceAffineErrorTerms, DroppingOneFails) {
  const RuleCase& c = kRules[GetParam()];
  ShaderOptions so;
  so.defines.emplace_back("BC_AF_DROP", std::to_string(c.drop));
  const char* f = c.cancelling ? c.cancelling : c.formula;
  const float scale = c.cancelling ? c.cancelling_scale : c.scale;
  Result r = check_boxes(f, scale, so, 4242u + static_cast<unsigned>(GetParam()));
  EXPECT_GT(r.violations, 0) << c.name << " (" << f << ") passed without error term " << c.drop;
  // And with it, the same formula passes.
  if (c.cancelling) {
    Result ok = check_boxes(f, scale, {}, 4242u + static_cast<unsigned>(GetParam()));
    EXPECT_EQ(ok.violations, 0) << c.name << " (" << f << "): " << ok.violations << "; first: " << ok.first;
  }
  test::expect_no_validation();
}

INSTANTIATE_TEST_SUITE_P(EveryRule, DeviceAffineErrorTerms, ::testing::ValuesIn(drop_cases()),
                         [](const auto& p) { return std::string(kRules[p.param].name); });

// Formulas that cancel themselves: the natural extension's width grows with
// the box, the form's with its square, so on small boxes the rules (which
// carry the correlation through every op) must be far tighter. (Not atan:
// its Vulkan bound, 4096 ulp, is wider than these boxes' ranges.)
struct TightCase {
  const char* name;
  const char* formula;
  float lo, hi;  // boxes inside [lo, hi]^3
};
const TightCase kTight[] = {
    {"sincos", "sin(x)^2 + cos(x)^2 + 0*y*z", -3, 3},
    {"exp", "exp(x)*exp(-x) + 0*y*z", -3, 3},
    {"sqrt", "sqrt(x)^2 - x + 0*y*z", 0.5, 3},
    {"log", "log(exp(x)) - x + 0*y*z", -3, 3},
    {"minmax", "min(x, y) + max(x, y) - x - y + 0*z", -3, 3},
    {"abs", "abs(x) - max(x, -x) + abs(y - 2*z)/(1 + y*y) - abs(y - 2*z)/(1 + y*y)", -3, 3},
};

class DeviceAffineTightness : public ::testing::TestWithParam<int> {};

TEST_P(DeviceAffineTightness, CancellingFormulasAreTighterThanTheNaturalExtension) {
  const TightCase& c = kTight[GetParam()];
  Expr e = parse(c.formula);
  DeviceEvaluator af(test::device(), e, Evaluator::Affine), nat(test::device(), e, Evaluator::Interval);
  std::mt19937 rng(31u + static_cast<unsigned>(GetParam()));
  std::uniform_real_distribution<float> u(c.lo, c.hi), u01(0.0f, 1.0f);
  std::vector<Box> boxes(1024);
  for (Box& b : boxes)
    for (int a = 0; a < 3; ++a) {
      float w = 1e-2f * std::pow(10.0f, -2.0f * u01(rng));  // 1e-4 to 1e-2
      b.lo[a] = std::min(u(rng), c.hi - w);
      b.hi[a] = b.lo[a] + w;
    }
  std::vector<glm::vec2> ga = af.intervals(boxes), gn = nat.intervals(boxes);
  int tighter = 0;
  for (size_t i = 0; i < boxes.size(); ++i) tighter += (ga[i].y - ga[i].x) < 0.25f * (gn[i].y - gn[i].x);
  EXPECT_GT(tighter, 9 * static_cast<int>(boxes.size()) / 10)
      << c.name << " (" << c.formula << "): the form is a quarter of the natural width on only " << tighter << " of "
      << boxes.size() << " boxes";
  test::expect_no_validation();
}

INSTANTIATE_TEST_SUITE_P(Cancelling, DeviceAffineTightness, ::testing::Range(0, static_cast<int>(std::size(kTight))),
                         [](const auto& p) { return std::string(kTight[p.param].name); });

}  // namespace
}  // namespace beamcast
