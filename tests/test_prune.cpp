// Per-beam pruning (docs/soundness.md, "Pruning"; shaders/beam/cast.comp's
// BC_CAST_PRUNE): the choices a region's evaluation records must leave, on
// every box inside the region, exactly the full natural enclosure.
//   - generated code: a formula without min or max has no pruned evaluator;
//     with them, one choice per min/max, no loop, and its op count is the
//     full evaluator's;
//   - on the device, for the models (bear, colonnade) and random CSG
//     formulas, over many seeded random regions and random boxes inside
//     them: the pruned enclosure equals the full one bit for bit (and holds
//     F at a point of the box, by the CPU's directed-rounding reference),
//     and pruning runs fewer ops on most small regions; every decided
//     choice turned to the wrong side (BC_PRUNE_FLIP) must break equality,
//     so the check can fail;
//   - renders of the models at 128^2 (the colonnade at 64^2), 1 and 4 beams per pixel, with pruning:
//     no pixel missed against the CPU reference, and the same frame as
//     without pruning.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>
#include <string>

#include "codegen/glsl.h"
#include "codegen/interval_emit.h"
#include "cpu/evaluate.h"
#include "cpu/reference.h"
#include "device_fixture.h"
#include "eval/device_eval.h"
#include "expr/expr.h"
#include "metrics/metrics.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace beamcast {
namespace {

std::string model_formula(const char* name) {
  return load_scene(std::string(BC_SOURCE_DIR) + "/scenes/models/" + name + ".toml").formula;
}

// A random CSG formula: spheres and boxes (sqrt, abs, max) joined by min,
// max and differences, with products and sums of the coordinates inside.
std::string random_csg(std::mt19937& rng, int depth) {
  std::uniform_real_distribution<double> c(-0.8, 0.8), r(0.05, 0.6);
  std::ostringstream os;
  os.precision(4);
  if (depth <= 0) {
    switch (rng() % 3) {
      case 0:
        os << "(sqrt((x - " << c(rng) << ")^2 + (y - " << c(rng) << ")^2 + (z - " << c(rng) << ")^2) - " << r(rng)
           << ")";
        break;
      case 1:
        os << "max(max(abs(x - " << c(rng) << ") - " << r(rng) << ", abs(y - " << c(rng) << ") - " << r(rng)
           << "), abs(z - " << c(rng) << ") - " << r(rng) << ")";
        break;
      default: os << "(x * y - " << c(rng) << " * z + " << c(rng) << ")"; break;
    }
    return os.str();
  }
  const std::string a = random_csg(rng, depth - 1), b = random_csg(rng, depth - 1 - static_cast<int>(rng() % 2));
  switch (rng() % 3) {
    case 0: return "min(" + a + ", " + b + ")";
    case 1: return "max(" + a + ", " + b + ")";
    default: return "max(" + a + ", -" + b + ")";
  }
}

int count_min_max(const Expr& e) {
  int n = 0;
  for (const Node& node : e.nodes) n += node.op == Op::Min || node.op == Op::Max;
  return n;
}

TEST(PruneCodegen, OneChoicePerMinMaxAndNoLoop) {
  EXPECT_EQ(codegen::generate_pruned_interval_evaluator(parse("x^2 + y^2 + z^2 - 1")).choices, 0);
  EXPECT_TRUE(codegen::generate_pruned_interval_evaluator(parse("sin(x) * y - z")).text.empty());
  std::mt19937 rng(7);
  for (int t = 0; t < 20; ++t) {
    const Expr e = parse(random_csg(rng, 4));
    const codegen::PrunedEvaluator p = codegen::generate_pruned_interval_evaluator(e);
    EXPECT_EQ(p.choices, count_min_max(e)) << e.formula;
    EXPECT_EQ(p.words, (p.choices + 15) / 16);
    const std::string text = generate_evaluator(e, Evaluator::IntervalPruned);
    EXPECT_EQ(text.find("for ("), std::string::npos);
    EXPECT_EQ(text.find("while"), std::string::npos);
  }
}

struct Pairs {
  std::vector<Box> regions, boxes;
};
// Regions in [-1, 1]^3 (the models' box) from a hundredth of it to the
// whole, and a random box inside each (a point one time in eight).
Pairs random_pairs(std::mt19937& rng, size_t n) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Pairs p;
  for (size_t i = 0; i < n; ++i) {
    Box r, b;
    const float size = std::pow(2.0f, -7.0f * u(rng)) * 2.0f;
    for (int a = 0; a < 3; ++a) {
      const float lo = -1.0f + (2.0f - size) * u(rng);
      r.lo[a] = lo;
      r.hi[a] = lo + size;
      float s0 = lo + size * u(rng), s1 = lo + size * u(rng);
      if (s0 > s1) std::swap(s0, s1);
      if (rng() % 8 == 0) s1 = s0;
      b.lo[a] = s0;
      b.hi[a] = s1;
    }
    p.regions.push_back(r);
    p.boxes.push_back(b);
  }
  return p;
}

bool same(glm::vec2 a, glm::vec2 b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Outcome {
  size_t unequal = 0, pruned_fewer = 0, outside = 0;
  float max_ops = 0.0f;
};

// Equal where the evaluators round per op (exact: BC_WIDEN_EXACT), bit for
// bit; with deferred rounding within 2^-20 of the magnitude, since the
// driver reassociates float sums (docs/soundness.md, "Open") and does so
// differently in the pruned code's blocks.
bool agree(glm::vec2 a, glm::vec2 b, bool exact) {
  if (exact) return same(a, b);
  auto near = [](float u, float v) {
    return u == v || std::fabs(u - v) <= std::ldexp(1.0f, -20) * std::fmax(1.0f, std::fabs(v));
  };
  return near(a.x, b.x) && near(a.y, b.y);
}

Outcome check(const std::string& formula, bool flip, uint64_t seed, size_t n, bool exact) {
  const Expr e = parse(formula);
  ShaderOptions o;
  o.widen_exact = exact;
  if (flip) o.defines.emplace_back("BC_PRUNE_FLIP", "1");
  DeviceEvaluator ev(test::device(), e, Evaluator::IntervalPruned, o);
  std::mt19937 rng(static_cast<uint32_t>(seed));
  const Pairs p = random_pairs(rng, n);
  const std::vector<DeviceEvaluator::Pruned> r = ev.pruned_intervals(p.regions, p.boxes);
  const float full_ops = static_cast<float>(codegen::generate_pruned_interval_evaluator(e).ops);
  Outcome out;
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (size_t i = 0; i < n; ++i) {
    const bool empty_full = !(r[i].full.x <= r[i].full.y);
    // Equal, or both empty (any spelling of it).
    if (!agree(r[i].pruned, r[i].full, exact) && !(empty_full && !(r[i].pruned.x <= r[i].pruned.y))) {
      if (out.unequal++ < 3 && std::getenv("BC_PRUNE_DEBUG"))
        std::fprintf(stderr, "box %g %g %g .. %g %g %g: pruned [%.9g, %.9g] full [%.9g, %.9g]\n", p.boxes[i].lo.x,
                     p.boxes[i].lo.y, p.boxes[i].lo.z, p.boxes[i].hi.x, p.boxes[i].hi.y, p.boxes[i].hi.z,
                     r[i].pruned.x, r[i].pruned.y, r[i].full.x, r[i].full.y);
    }
    out.pruned_fewer += r[i].ops < full_ops;
    out.max_ops = std::max(out.max_ops, r[i].ops);
    if (empty_full) continue;
    // F at a point of the box, enclosed in double with directed rounding.
    const Box& b = p.boxes[i];
    glm::dvec3 q;
    for (int a = 0; a < 3; ++a) q[a] = b.lo[a] + (static_cast<double>(b.hi[a]) - b.lo[a]) * u(rng);
    const Interval f = eval_interval(e, {q.x, q.x}, {q.y, q.y}, {q.z, q.z});
    if (f.lo <= f.hi && (f.hi < r[i].pruned.x || f.lo > r[i].pruned.y)) ++out.outside;
  }
  return out;
}

class PruneModels : public ::testing::TestWithParam<const char*> {};

TEST_P(PruneModels, PrunedEnclosureIsTheFullOneInsideTheRegion) {
  const size_t n = 6000;
  // Exact widening on the bear only: each mode is two pipelines of the whole
  // model, minutes of compile for the colonnade.
  for (bool exact : {false, true}) {
    if (exact && std::string(GetParam()) != "bear") continue;
    const Outcome o = check(model_formula(GetParam()), false, 19, n, exact);
    EXPECT_EQ(o.unequal, 0u) << "of " << n << ", exact widening " << exact;
    EXPECT_EQ(o.outside, 0u);
    EXPECT_GT(o.pruned_fewer, n / 2) << "small regions prune most of a CSG model";
    const Outcome wrong = check(model_formula(GetParam()), true, 19, n, exact);
    EXPECT_GT(wrong.unequal, n / 100) << "wrong choices must show";
  }
  test::expect_no_validation();
}

INSTANTIATE_TEST_SUITE_P(Models, PruneModels, ::testing::Values("bear", "colonnade"));

TEST(PruneRandom, PrunedEnclosureIsTheFullOneOnRandomCsg) {
  std::mt19937 rng(2020);
  size_t flipped_unequal = 0;
  for (int t = 0; t < 12; ++t) {
    const std::string f = random_csg(rng, 2 + t % 4);
    const bool exact = t % 3 == 0;
    const Outcome o = check(f, false, 100 + t, 3000, exact);
    EXPECT_EQ(o.unequal, 0u) << f << ", exact widening " << exact;
    EXPECT_EQ(o.outside, 0u) << f;
    flipped_unequal += check(f, true, 100 + t, 3000, exact).unequal;
  }
  EXPECT_GT(flipped_unequal, 100u) << "wrong choices must show";
  test::expect_no_validation();
}

// The models with pruning: no missed pixel against the CPU
// reference, and the frame pruning off renders (the enclosures are equal).
class PruneRender : public ::testing::TestWithParam<std::tuple<const char*, uint32_t>> {};

TEST_P(PruneRender, NoMissedPixelAndTheUnprunedFrame) {
  const auto [name, bpp] = GetParam();
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/models/" + name + ".toml");
  // The colonnade at 64^2: its reference and its two compiles at 128^2 take
  // minutes each, more than the rest of the suite's cases together (the
  // 128^2 check is a manual one, CHANGELOG issue 19).
  s.image.width = s.image.height = std::string(name) == "colonnade" ? 64 : 128;
  s.image.beams_per_pixel = bpp;
  RenderOptions on = render_options(s), off = on;
  on.beam.pruning = true;
  off.beam.pruning = false;
  Renderer pruned(test::device(), s, on);
  const RenderResult a = pruned.render(s);
  ASSERT_FALSE(a.stats.ops_per_level.empty()) << "the model's casts prune";
  uint64_t ops = 0, evals = 0;
  for (size_t l = 0; l < a.stats.ops_per_level.size(); ++l)
    ops += a.stats.ops_per_level[l], evals += a.stats.interval_evals_per_level[l] + a.stats.prune_evals_per_level[l];
  EXPECT_LT(ops, evals * a.stats.full_ops) << "pruning evaluates less than the whole model";
  Metrics m = compare(a.frame, render_reference(s, reference_options_for(s)));
  EXPECT_EQ(m.missed, 0u) << to_json(m);
  Renderer full(test::device(), s, off);
  const RenderResult b = full.render(s);
  EXPECT_TRUE(b.stats.ops_per_level.empty());
  size_t differ = 0;
  for (size_t k = 0; k < a.frame.rgba.size(); ++k) differ += a.frame.rgba[k] != b.frame.rgba[k];
  EXPECT_EQ(differ, 0u);
  test::expect_no_validation();
}

INSTANTIATE_TEST_SUITE_P(Models, PruneRender,
                         ::testing::Combine(::testing::Values("bear", "colonnade"), ::testing::Values(1u, 4u)));

}  // namespace
}  // namespace beamcast
