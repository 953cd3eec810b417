// [params] live in a buffer (issue 19, item 4): a renderer given new values
// (Renderer::set_params, or a scene with new values) draws exactly the frame
// a renderer built at those values draws, builds no pipeline for it, and
// misses no pixel the CPU reference covers; the generated code, and so every
// pipeline and SPIR-V cache key, does not depend on the values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <string>

#include "codegen/glsl.h"
#include "cpu/evaluate.h"
#include "cpu/reference.h"
#include "device_fixture.h"
#include "metrics/metrics.h"
#include "render/renderer.h"

namespace beamcast {
namespace {

Scene small(Scene s, int side) {
  s.image.width = s.image.height = side;
  return s;
}

Scene gallery(const std::string& name, int side) {
  return small(load_scene(std::string(BC_SOURCE_DIR) + "/scenes/" + name + ".toml"), side);
}

// Bit for bit: colour, depth and normal of every pixel.
void expect_same_frame(const Frame& a, const Frame& b, const std::string& what) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  size_t differ = 0;
  for (size_t k = 0; k < a.depth.size(); ++k) {
    bool same = std::memcmp(&a.rgba[4 * k], &b.rgba[4 * k], 16) == 0 &&
                std::memcmp(&a.depth[k], &b.depth[k], 4) == 0 &&
                std::memcmp(&a.normal[3 * k], &b.normal[3 * k], 12) == 0;
    differ += !same;
  }
  EXPECT_EQ(differ, 0u) << what << ": pixels differ from a renderer built at the new values";
}

size_t hits(const Frame& f) {
  size_t n = 0;
  for (size_t k = 0; k < f.depth.size(); ++k) n += pixel_hit(f, k);
  return n;
}

struct LiveCase {
  const char* scene;
  std::map<std::string, double> b;  // the new values
};

class LiveParams : public ::testing::TestWithParam<std::tuple<LiveCase, Method, int>> {};

// A -> B through the new API equals a fresh renderer at B; back to A equals
// the first frame; no pipeline built; nothing the reference covers missed.
TEST_P(LiveParams, NewValuesDrawTheFrameOfARendererBuiltAtThem) {
  const auto& [c, method, bpp] = GetParam();
  Scene a = gallery(c.scene, 48);
  a.image.beams_per_pixel = bpp;
  Scene b = a;
  for (const auto& [name, v] : c.b) b.params.at(name) = v;
  RenderOptions ro;
  ro.method = method;

  Renderer live(test::device(), a, ro);
  const RenderResult at_a = live.render(a);
  const uint64_t built = at_a.stats.pipelines_built;
  EXPECT_GT(built, 0u);
  live.set_params(b.params);
  const RenderResult at_b = live.render(b);  // (b's values are current: render() sets nothing)
  EXPECT_EQ(at_b.stats.pipelines_built, built) << "a new value built pipelines";
  const RenderResult fresh_b = Renderer(test::device(), b, ro).render(b);
  expect_same_frame(at_b.frame, fresh_b.frame, "A -> B");
  EXPECT_NE(hits(at_a.frame), hits(at_b.frame)) << "the new values must change the picture, or this test shows nothing";
  // Back to A, this time through render(scene) alone.
  const RenderResult again_a = live.render(a);
  expect_same_frame(again_a.frame, at_a.frame, "B -> A");
  EXPECT_EQ(again_a.stats.pipelines_built, built);

  if (method == Method::Beam) {  // conservative: no pixel the reference covers is missed
    const Metrics m = compare(at_b.frame, render_reference(b, {}));
    EXPECT_EQ(m.missed, 0u) << to_json(m);
  }
  test::expect_no_validation();
}

const LiveCase kLive[] = {
    {"torus", {{"R", 0.8}, {"r", 0.55}}},
    {"kummer", {{"mu2", 2.0}}},
    {"blobs", {{"a", 2.0}, {"T", 0.3}, {"c1x", 0.6}}},
    {"barth", {{"phi", 1.5}}},
};

INSTANTIATE_TEST_SUITE_P(Gallery, LiveParams,
                         ::testing::Combine(::testing::ValuesIn(kLive),
                                            ::testing::Values(Method::Beam, Method::Ray),
                                            ::testing::Values(1, 4)),
                         [](const auto& p) {
                           return std::string(std::get<0>(p.param).scene) + "_" +
                                  method_name(std::get<1>(p.param)) + "_bpp" +
                                  std::to_string(std::get<2>(p.param));
                         });

// The analytic method reads the parameter slots as the point evaluator
// does, on the gallery's quartics.
const LiveCase kLiveQuartic[] = {
    {"torus", {{"R", 0.8}, {"r", 0.55}}},
    {"kummer", {{"mu2", 2.0}}},
};
INSTANTIATE_TEST_SUITE_P(Quartics, LiveParams,
                         ::testing::Combine(::testing::ValuesIn(kLiveQuartic), ::testing::Values(Method::Analytic),
                                            ::testing::Values(1)),
                         [](const auto& p) { return std::string(std::get<0>(p.param).scene) + "_analytic"; });

// The shader text of every evaluator, and so every pipeline and SPIR-V
// cache key, is the same at any values; only the buffer's contents differ.
TEST(ParamCode, GeneratedShadersDoNotDependOnTheValues) {
  const std::string f = "(x^2 + y^2 + z^2 + R^2 - r^2)^2 - 4*R^2*(x^2 + y^2) + sqrt(R)*sin(r*x)";
  const Expr a = parse(f, {{"R", 1.0}, {"r", 0.4}}), b = parse(f, {{"R", 2.5}, {"r", -0.1}});
  for (Evaluator w : {Evaluator::Interval, Evaluator::Point, Evaluator::Gradient, Evaluator::IntervalGradient})
    EXPECT_EQ(generate_evaluator(a, w), generate_evaluator(b, w)) << static_cast<int>(w);
  const std::string poly = "(x^2 + y^2 + z^2 + R^2 - r^2)^2 - 4*R^2*(x^2 + y^2)";
  const Expr pa = parse(poly, {{"R", 1.0}, {"r", 0.4}}), pb = parse(poly, {{"R", 3.0}, {"r", 1e-3}});
  for (Evaluator w : {Evaluator::Interval, Evaluator::PointBound, Evaluator::Affine})
    EXPECT_EQ(generate_evaluator(pa, w), generate_evaluator(pb, w)) << static_cast<int>(w);
  EXPECT_NE(param_buffer_data(pa), param_buffer_data(pb));
  // A parameter reached by an exponent is folded into the code.
  const Expr n2 = parse("x^n + y", {{"n", 2}}), n3 = parse("x^n + y", {{"n", 3}});
  EXPECT_TRUE(n2.param_structural.at(0));
  EXPECT_NE(generate_evaluator(n2, Evaluator::Interval), generate_evaluator(n3, Evaluator::Interval));
}

// The buffer holds each slot as the code generator holds a constant: the
// float enclosure rounded outward from the folded double interval.
TEST(ParamCode, SlotsAreFoldedAndRoundedOutwardAsConstants) {
  const Expr e = parse("x + R^2 - 4*R^2*y + r", {{"R", 0.4}, {"r", 1e-40}});
  const ParamSlots s = param_slots(e);
  const std::vector<Interval> v = slot_values(e, s);
  const std::vector<float> d = param_buffer_data(e);
  ASSERT_EQ(d.size(), 4 * (1 + v.size()));
  EXPECT_EQ(d[2], static_cast<float>(v.size()));
  const Interval sq = iv::apply(Op::PowI, {0.4, 0.4}, {}, 2);
  bool saw_square = false;
  for (size_t k = 0; k < v.size(); ++k) {
    const float lo = d[4 * (1 + k)], hi = d[4 * (1 + k) + 1];
    EXPECT_LE(static_cast<double>(lo), v[k].lo);
    EXPECT_GE(static_cast<double>(hi), v[k].hi);
    // No denormal end point: a device flushing them still reads an enclosure.
    for (float f : {lo, hi}) EXPECT_TRUE(f == 0.0f || std::fabs(f) >= std::numeric_limits<float>::min()) << f;
    saw_square |= v[k].lo == sq.lo && v[k].hi == sq.hi;
  }
  EXPECT_TRUE(saw_square) << "R^2 is one slot, folded as the parser folds a constant";
  // r's middle is a denormal float, which a device may flush: the deferred
  // point arithmetic must not count it as one rounding.
  EXPECT_EQ(d[0], 0.0f);
  EXPECT_EQ(param_buffer_data(parse("x + R^2 - 4*R^2*y", {{"R", 0.4}}))[0], 1.0f)
      << "every slot's middle is within one rounding";
}

// What set_params refuses, and that a refusal changes nothing.
TEST(ParamApi, RefusalsLeaveTheRendererAsItWas) {
  Scene s = small(default_scene(), 32);
  s.formula = "x^2 + y^2 + z^2 - sqrt(r) + 0*z^n";
  s.params = {{"r", 1.0}, {"n", 2.0}};
  RenderOptions ro;
  ro.method = Method::Ray;
  Renderer r(test::device(), s, ro);
  const Frame before = r.render(s).frame;
  auto code_of = [&](const std::map<std::string, double>& p) {
    try {
      r.set_params(p);
    } catch (const Error& e) {
      return e.kind();
    }
    return ErrorKind::Internal;  // (not refused)
  };
  EXPECT_EQ(code_of({{"r", 1.0}}), ErrorKind::Usage);                          // one missing
  EXPECT_EQ(code_of({{"r", 1.0}, {"n", 2.0}, {"q", 1.0}}), ErrorKind::Usage);  // one unknown
  EXPECT_EQ(code_of({{"r", 1.0}, {"n", 3.0}}), ErrorKind::Usage);              // an exponent's
  EXPECT_EQ(code_of({{"r", -1.0}, {"n", 2.0}}), ErrorKind::Parse);             // sqrt of a negative
  expect_same_frame(r.render(s).frame, before, "after refusals");
  test::expect_no_validation();
}

// The CPU evaluators read the values in the Expr: set_param_values is a new
// function, equal to a fresh parse at the new values.
TEST(ParamCpu, NewValuesEvaluateAsAFreshParse) {
  const std::string f = "exp(-a*((x - c)^2 + y^2)) - T + sqrt(a)*z";
  Expr e = parse(f, {{"a", 3.0}, {"c", 0.5}, {"T", 0.4}});
  set_param_values(e, {{"a", 1.5}, {"c", -0.25}, {"T", 0.1}});
  const Expr fresh = parse(f, {{"a", 1.5}, {"c", -0.25}, {"T", 0.1}});
  for (double x : {-1.0, 0.0, 0.3})
    for (double y : {-0.5, 0.7}) {
      EXPECT_EQ(eval_point(e, x, y, 0.2), eval_point(fresh, x, y, 0.2));
      const Interval i = eval_interval(e, {x, x + 0.1}, {y, y + 0.1}, {0.1, 0.2});
      const Interval j = eval_interval(fresh, {x, x + 0.1}, {y, y + 0.1}, {0.1, 0.2});
      EXPECT_EQ(i.lo, j.lo);
      EXPECT_EQ(i.hi, j.hi);
    }
  EXPECT_THROW(set_param_values(e, {{"a", -1.0}, {"c", 0.0}, {"T", 0.0}}), ParseError);
  EXPECT_EQ(e.param_values, fresh.param_values) << "a refused value leaves the Expr as it was";
}

}  // namespace
}  // namespace beamcast
