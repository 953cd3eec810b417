// The viewer's CPU preview (engine/cpu/preview.h) and its tape evaluator
// (engine/cpu/preview_tape.h), against independent answers: the tape's
// enclosure equals eval_interval's (engine/cpu/evaluate.h) and holds every
// point value eval_point gives inside the box, over every op of the table
// and the models, on seeded random boxes; a tape pruned on a box holds the
// point values on boxes inside it; a deliberately broken rule is caught by
// the same checks; and the preview image covers every pixel the CPU
// reference covers at the same size.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "cpu/evaluate.h"
#include "cpu/preview.h"
#include "cpu/reference.h"
#include "scene/scene.h"

namespace beamcast {
namespace {

// One formula per op or more (the test checks the table is covered).
const std::vector<std::string> kOpFormulas = {
    "-x + y*z - 0.5",   "x/y + 1",         "x^2 + y^3 - z^-2", "x^7 - y^4",       "x^y + 0.25",
    "sqrt(x) - y",      "exp(x) - y*z",    "log(x) + z",       "sin(3*x) + cos(y*z)", "tan(x) - y",
    "atan(x*y) - z",    "abs(x) - y",      "min(x, y) - z",    "max(x*x, y) - z", "min(max(x, y), z) + p",
    "x^66 - y",         "(x + 1)^(y*y) - 1",
};

struct Box {
  Interval c[3];
};

// A random box inside [-lim, lim]^3 with sides from 1e-4 to 2 lim.
Box random_box(std::mt19937_64& rng, double lim) {
  std::uniform_real_distribution<double> u(-lim, lim), e(-4.0, std::log10(2.0 * lim));
  Box b;
  for (auto& c : b.c) {
    const double w = std::pow(10.0, e(rng)), lo = u(rng);
    c = {lo, lo + w};
  }
  return b;
}

Box sub_box(std::mt19937_64& rng, const Box& b) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Box s;
  for (int a = 0; a < 3; ++a) {
    double p = b.c[a].lo + u(rng) * (b.c[a].hi - b.c[a].lo), q = b.c[a].lo + u(rng) * (b.c[a].hi - b.c[a].lo);
    s.c[a] = {std::fmin(p, q), std::fmax(p, q)};
  }
  return s;
}

// Failures of the tape on e over `boxes` random boxes: an enclosure that
// differs from eval_interval's, a point value outside it, and (pruned on
// the box, evaluated on a box inside) a point value outside the pruned
// tape's enclosure. Counts the boxes where pruning shortened the tape.
struct Failures {
  long differ = 0, point_outside = 0, pruned_outside = 0, pruned = 0;
};
Failures check(const Expr& e, int boxes, double lim, uint64_t seed) {
  const PreviewTape t = make_preview_tape(e);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Interval> scratch;
  std::vector<Choice> choices;
  Failures f;
  auto point_in = [&](const Box& b) {
    double p[3];
    for (int a = 0; a < 3; ++a) p[a] = b.c[a].lo + u(rng) * (b.c[a].hi - b.c[a].lo);
    return std::array<double, 3>{p[0], p[1], p[2]};
  };
  for (int k = 0; k < boxes; ++k) {
    const Box b = random_box(rng, lim);
    const Interval want = eval_interval(e, b.c[0], b.c[1], b.c[2]);
    const Interval got = eval_tape(t, b.c[0], b.c[1], b.c[2], scratch, &choices);
    const bool same = want.is_empty() ? got.is_empty() : (got.lo == want.lo && got.hi == want.hi);
    f.differ += !same;
    for (int s = 0; s < 8; ++s) {
      const auto p = point_in(b);
      const double v = eval_point(e, p[0], p[1], p[2]);
      if (!std::isnan(v) && !got.contains(v)) ++f.point_outside;
    }
    if (got.is_empty()) continue;
    const PreviewTape pt = prune_tape(t, choices);
    f.pruned += pt.size() < t.size();
    for (int s = 0; s < 4; ++s) {
      const Box c = sub_box(rng, b);
      const Interval pv = eval_tape(pt, c.c[0], c.c[1], c.c[2], scratch);
      for (int q = 0; q < 4; ++q) {
        const auto p = point_in(c);
        const double v = eval_point(e, p[0], p[1], p[2]);
        if (!std::isnan(v) && !pv.contains(v)) ++f.pruned_outside;
      }
    }
  }
  return f;
}

std::vector<Scene> model_scenes() {
  std::vector<Scene> out;
  std::vector<std::string> files;
  for (const auto& f : std::filesystem::directory_iterator(std::string(BC_SOURCE_DIR) + "/scenes/models"))
    if (f.path().extension() == ".toml") files.push_back(f.path().string());
  std::sort(files.begin(), files.end());
  for (const auto& p : files) out.push_back(load_scene(p));
  return out;
}

TEST(PreviewTape, EqualsTheReferenceEnclosureOnEveryOp) {
  std::set<Op> seen;
  uint64_t seed = 1;
  for (const std::string& formula : kOpFormulas) {
    const Expr e = parse(formula, {{"p", 0.125}});
    for (Op op : e.ops_used()) seen.insert(op);
    const Failures f = check(e, 3000, 3.0, seed++);
    EXPECT_EQ(f.differ, 0) << formula;
    EXPECT_EQ(f.point_outside, 0) << formula;
    EXPECT_EQ(f.pruned_outside, 0) << formula;
  }
  // Param folds to a constant in the tape; every other op must be exercised.
  for (int i = 0; i < kOpCount; ++i) EXPECT_TRUE(seen.count(static_cast<Op>(i))) << kOpInfo[i].name << " untested";
}

TEST(PreviewTape, EqualsTheReferenceEnclosureOnTheModels) {
  uint64_t seed = 100;
  for (const Scene& s : model_scenes()) {
    const Expr e = parse(s.formula, s.params);
    const double lim = std::fmax(std::fabs(s.bounds[0]), std::fabs(s.bounds[1]));
    const Failures f = check(e, 400, lim, seed++);
    EXPECT_EQ(f.differ, 0) << s.source;
    EXPECT_EQ(f.point_outside, 0) << s.source;
    EXPECT_EQ(f.pruned_outside, 0) << s.source;
    if (s.source.find("colonnade") != std::string::npos) {
      EXPECT_GT(f.pruned, 0) << "pruning never shortened the tape";
    }
  }
}

// The checks above catch a broken rule: pruning decided by the lower ends
// alone (unsound: the dropped side can still be F's value), and an addition
// that loses the top half of its range.
TEST(PreviewTape, ABrokenRuleIsCaught) {
  struct Mutation {  // on for its scope
    explicit Mutation(int id) { g_preview_tape_mutation = id; }
    ~Mutation() { g_preview_tape_mutation = 0; }
  };
  const Expr csg = parse("min(max(abs(x) - 1, abs(y) - 0.5), sqrt(x^2 + y^2 + z^2) - 0.8)");
  {
    Mutation m(1);
    const Failures f = check(csg, 2000, 2.0, 7);
    EXPECT_EQ(f.differ, 0);  // the enclosure itself is unchanged
    EXPECT_GT(f.pruned_outside, 0);
  }
  {
    Mutation m(2);
    const Failures f = check(parse("x + y - z"), 500, 2.0, 8);
    EXPECT_GT(f.differ, 0);
    EXPECT_GT(f.point_outside, 0);
  }
}

// Every pixel the reference covers, the preview covers (at the same size).
void expect_conservative(Scene s, int side) {
  const double aspect = static_cast<double>(s.image.width) / s.image.height;
  s.image.width = side;
  s.image.height = std::max(1, static_cast<int>(std::lround(side / aspect)));
  s.image.beams_per_pixel = 1;
  const Expr e = parse(s.formula, s.params);
  Frame p;
  ASSERT_TRUE(render_preview(e, make_preview_tape(e), s, p));
  const Frame r = render_reference(s, reference_options_for(s));
  long missed = 0, ref_hits = 0, extra = 0;
  std::vector<double> depth_err;
  for (size_t k = 0; k < r.depth.size(); ++k) {
    const bool ref = r.rgba[4 * k + 3] > 0.0f, pre = p.rgba[4 * k + 3] > 0.0f;
    ref_hits += ref;
    missed += ref && !pre;
    extra += pre && !ref;
    EXPECT_EQ(pre, std::isfinite(p.depth[k]));
    if (ref && pre && r.rgba[4 * k + 3] == 1.0f && std::isfinite(r.depth[k]))
      depth_err.push_back(std::fabs(p.depth[k] - r.depth[k]) / r.depth[k]);
  }
  EXPECT_EQ(missed, 0) << s.source << ": " << missed << " of " << ref_hits << " covered pixels missed";
  EXPECT_GT(ref_hits, 0) << s.source;
  // Depth is approximate, within about a pixel's depth: the median is far inside 2%.
  ASSERT_FALSE(depth_err.empty());
  std::nth_element(depth_err.begin(), depth_err.begin() + depth_err.size() / 2, depth_err.end());
  EXPECT_LT(depth_err[depth_err.size() / 2], 0.02) << s.source;
  std::printf("  %s %dx%d: %ld covered, %ld extra in the preview\n", s.source.c_str(), s.image.width, s.image.height,
              ref_hits, extra);
}

class PreviewGallery : public ::testing::TestWithParam<std::string> {};
TEST_P(PreviewGallery, CoversEveryPixelTheReferenceCovers) {
  // The models' reference is slow (the colonnade at 64^2 takes a minute): 32^2.
  const bool model = GetParam().rfind("models/", 0) == 0;
  expect_conservative(load_scene(std::string(BC_SOURCE_DIR) + "/scenes/" + GetParam() + ".toml"), model ? 32 : 64);
}
INSTANTIATE_TEST_SUITE_P(Scenes, PreviewGallery, ::testing::Values("torus", "kummer", "csg", "gyroid", "heart",
                                                                   "models/colonnade"),
                         [](const auto& param_info) {
                           std::string n = param_info.param;
                           for (char& c : n) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return n;
                         });

TEST(Preview, CancelStopsIt) {
  Scene s = default_scene();
  s.image.width = s.image.height = 64;
  const Expr e = parse(s.formula, s.params);
  std::atomic<bool> cancel{true};
  PreviewOptions o;
  o.cancel = &cancel;
  Frame f;
  EXPECT_FALSE(render_preview(e, make_preview_tape(e), s, f, o));
  cancel = false;
  EXPECT_TRUE(render_preview(e, make_preview_tape(e), s, f, o));
}

TEST(PreviewSize, FirstFitsTheBudgetThenDoublesUpToTheView) {
  int w = 0, h = 0;
  preview_size(0.01, 100.0, 640, 480, 0, w, h);  // 0.01 ms a pixel: 10^4 pixels in 100 ms
  EXPECT_NEAR(static_cast<double>(w) * h, 1e4, 400.0);
  EXPECT_NEAR(static_cast<double>(w) / h, 640.0 / 480.0, 0.05);
  int w1 = 0, h1 = 0;
  preview_size(0.01, 100.0, 640, 480, 1, w1, h1);
  EXPECT_NEAR(w1, 2 * w, 1);
  preview_size(0.01, 100.0, 640, 480, 10, w, h);
  EXPECT_EQ(w, 640);
  EXPECT_EQ(h, 480);
  preview_size(100.0, 100.0, 640, 480, 0, w, h);  // never below 64 pixels
  EXPECT_GE(w * h, 56);
}

}  // namespace
}  // namespace beamcast
