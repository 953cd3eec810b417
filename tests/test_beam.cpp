// The beam caster against independent references: analytic surfaces
// (conservative coverage: no sample the reference hits is missed, no hit
// farther than a pixel from the surface; depth 1e-4; normals 1 degree), thin
// features that point sampling misses, a zero set without a sign change, a
// node budget too small to decide a tile (still no pixel lost), and the ray
// method (every pixel it hits, the beam caster hits too).
#include <gtest/gtest.h>

#include <cmath>
#include <queue>

#include "analytic.h"
#include "cpu/reference.h"
#include "device_fixture.h"
#include "metrics/metrics.h"

namespace beamcast {
namespace {

RenderResult render(const Scene& s, Method m = Method::Beam) {
  RenderOptions ro;
  ro.method = m;
  Renderer r(test::device(), s, ro);
  return r.render(s);
}

void expect_beam_matches(const Scene& s, const test::FirstHit& hit) {
  RenderResult r = render(s);
  test::expect_clean(test::compare(s, r.frame, hit, test::Expect::Conservative));
  EXPECT_EQ(r.stats.undecided, 0u);
  EXPECT_EQ(r.stats.overflows, 0u);
  test::expect_no_validation();
}

TEST(BeamRender, DefaultTorus) { expect_beam_matches(default_scene(), test::torus_hit(1.0, 0.4)); }

TEST(BeamRender, TorusFourBeamsPerPixel) {
  Scene s = default_scene();
  s.image.width = 160;
  s.image.height = 120;
  s.image.beams_per_pixel = 4;
  expect_beam_matches(s, test::torus_hit(1.0, 0.4));
}

TEST(BeamRender, TorusOrthographic) {
  Scene s = default_scene();
  s.camera.projection = Projection::Orthographic;
  s.camera.height = 3.2;
  s.camera.eye = {0.3, -2.5, 3.0};
  s.image.width = s.image.height = 200;  // not a multiple of the 16-pixel tiles
  expect_beam_matches(s, test::torus_hit(1.0, 0.4));
}

TEST(BeamRender, SpherePerspective) {
  expect_beam_matches(test::sphere_scene(), test::ellipsoid_hit(1, 1, 1));
}

TEST(BeamRender, EllipsoidOrthographicFourBeams) {
  Scene s = test::ellipsoid_ortho_scene();
  s.image.beams_per_pixel = 4;
  expect_beam_matches(s, test::ellipsoid_hit(1.2, 0.7, 0.5));
}

// A beam that runs out of its node budget is undecided: counted and drawn
// as a possible hit, so no pixel of the surface is lost however small the
// budget.
TEST(BeamBudget, UndecidedBeamsAreCountedAndKeptAsHits) {
  Scene s = default_scene();
  s.image.width = s.image.height = 64;
  RenderOptions ro;
  ro.budget = 3;  // fewer nodes than a 16-px tile needs to reach its precision limit
  Renderer r(test::device(), s, ro);
  RenderResult res = r.render(s);
  test::Mismatch m = test::compare(s, res.frame, test::torus_hit(1.0, 0.4), test::Expect::Conservative);
  EXPECT_GT(m.pixels_hit, 0);
  EXPECT_EQ(m.missed, 0);
  EXPECT_EQ(m.nan, 0);
  // Every tile of the first grid that passed on was undecided: its depth
  // range needs more than 3 bisections to reach a 16-px beam's precision
  // limit, so it pushed its four children only by running out of budget.
  // The casts' count is kept apart from shading's searches (which run out
  // of a budget of 3 too), so a lost count in the casts fails here.
  ASSERT_GE(res.stats.beams_per_level.size(), 2u);
  EXPECT_GT(res.stats.beams_per_level[1], 0u);
  EXPECT_GE(res.stats.undecided_beams, res.stats.beams_per_level[1] / 4);
  EXPECT_GT(res.stats.undecided, res.stats.undecided_beams);
  test::expect_no_validation();
}

// A wire (a cylinder) a fifth of a pixel in diameter, crossing the image at
// 70 degrees: every pixel row it crosses must be hit by the beam caster. The
// ray method samples pixel centres, so it misses most rows.
TEST(BeamThinFeatures, SubPixelWireIsHitInEveryRow) {
  const int N = 128;
  const test::WireScene wire = test::wire_scene(N);
  const Scene& sc = wire.scene;
  RenderResult beam = render(sc), ray = render(sc, Method::Ray);
  const int rows = wire.rows_crossed(), beam_rows = wire.rows_hit(beam.frame), ray_rows = wire.rows_hit(ray.frame);
  ASSERT_GT(rows, 20);
  EXPECT_EQ(beam_rows, rows) << "the beam caster must hit every row the wire crosses";
  EXPECT_LT(ray_rows, rows / 2) << "point sampling at pixel centres should miss most of a 1/5-pixel wire";
  RecordProperty("rows", rows);
  RecordProperty("ray_rows", ray_rows);
  test::expect_no_validation();
}

// (x^2 + y^2 - 0.64)^2 + z^2 vanishes on a circle and is positive elsewhere:
// no sign change anywhere. It must be drawn as one connected curve through
// every pixel the circle projects into.
TEST(BeamThinFeatures, ZeroSetWithoutSignChangeIsAConnectedCurve) {
  Scene sc = test::circle_scene(128);
  RenderResult r = render(sc);
  const int N = 128;
  auto hit = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < N && j < N && r.frame.rgba[4 * (static_cast<size_t>(j) * N + i) + 3] > 0.0f;
  };
  // Every pixel the circle passes through is hit.
  CameraFrame cam = make_camera(sc);
  int on_curve = 0, missed = 0, si = -1, sj = -1;
  for (int k = 0; k < 2000; ++k) {
    double t = 2.0 * M_PI * k / 2000.0;
    glm::dvec3 p(0.8 * std::cos(t), 0.8 * std::sin(t), 0.0), v = p - cam.eye;
    double w = glm::dot(v, cam.f);
    double sx = glm::dot(v, cam.r) / (w * cam.k * cam.aspect), sy = glm::dot(v, cam.u) / (w * cam.k);
    int i = static_cast<int>(std::floor((sx + 1.0) * 0.5 * N)), j = static_cast<int>(std::floor((1.0 - sy) * 0.5 * N));
    ++on_curve;
    if (!hit(i, j)) ++missed;
    si = i;
    sj = j;
  }
  EXPECT_EQ(missed, 0) << "of " << on_curve << " points of the circle";
  // One 8-connected component of hit pixels.
  std::vector<char> seen(static_cast<size_t>(N) * N, 0);
  std::queue<std::pair<int, int>> q;
  q.push({si, sj});
  seen[static_cast<size_t>(sj) * N + si] = 1;
  int component = 0, total = 0;
  while (!q.empty()) {
    auto [i, j] = q.front();
    q.pop();
    ++component;
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di)
        if (hit(i + di, j + dj) && !seen[static_cast<size_t>(j + dj) * N + i + di]) {
          seen[static_cast<size_t>(j + dj) * N + i + di] = 1;
          q.push({i + di, j + dj});
        }
  }
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) total += hit(i, j);
  EXPECT_EQ(component, total) << "hit pixels must form one connected curve";
  EXPECT_LT(total, N * N / 8) << "a curve, not a filled region";
  test::expect_no_validation();
}

// Both methods are interval methods; the beam caster tests whole frustums,
// so it must hit every pixel whose centre ray the ray method hits.
class BeamCoversRay : public ::testing::TestWithParam<const char*> {};

TEST_P(BeamCoversRay, EveryRayHitIsABeamHit) {
  Scene sc = default_scene();
  sc.formula = GetParam();
  sc.params.clear();
  sc.bounds = {-3, 3, -3, 3, -3, 3};
  sc.camera.eye = {4.0, -6.0, 5.0};
  sc.image.width = sc.image.height = 96;
  RenderResult beam = render(sc), ray = render(sc, Method::Ray);
  int ray_hits = 0, missed = 0;
  for (size_t k = 0; k < beam.frame.depth.size(); ++k) {
    bool rh = ray.frame.rgba[4 * k + 3] > 0.0f;
    ray_hits += rh;
    missed += rh && !(beam.frame.rgba[4 * k + 3] > 0.0f);
  }
  EXPECT_GT(ray_hits, 100);
  EXPECT_EQ(missed, 0) << "of " << ray_hits << " pixels the ray method hits";
  EXPECT_EQ(beam.stats.undecided, 0u);
  test::expect_no_validation();
}

INSTANTIATE_TEST_SUITE_P(
    Gallery, BeamCoversRay,
    ::testing::Values("x^4 - 5*x^2 + y^4 - 5*y^2 + z^4 - 5*z^2 + 11.8",
                      "(x^2 + y^2 + z^2 - 1.3)^2 - ((3*1.3 - 1)/(3 - 1.3)) * (1 - z - sqrt(2)*x) * "
                      "(1 - z + sqrt(2)*x) * (1 + z + sqrt(2)*y) * (1 + z - sqrt(2)*y)",
                      "x^2 - y^2*z", "sin(3*x)*cos(3*y) + sin(3*y)*cos(3*z) + sin(3*z)*cos(3*x)"));

TEST(BeamStats, GridsShrinkTowardsTheSurface) {
  RenderResult r = render(default_scene());
  const auto& b = r.stats.beams_per_level;
  ASSERT_EQ(b.size(), 5u) << "16, 8, 4, 2, 1 pixel beams";
  EXPECT_EQ(b[0], 32u * 32u);
  for (size_t l = 1; l < b.size(); ++l) EXPECT_LE(b[l], 4 * b[l - 1]) << "a beam has at most 4 children";
  EXPECT_LT(b.back(), 512u * 512u) << "background regions are culled by large beams";
  ASSERT_EQ(r.stats.interval_evals_per_level.size(), b.size());
  test::expect_no_validation();
}

// Conservative but not fat: against the 8x8-ray CPU reference, no pixel
// missed and no false hit (a hit with no reference hit within a pixel,
// docs/spec.md §4) on the torus, whose rim passes 0.1 under its box's top face.
// Pieces crossing a box face once skipped the mean-value form and fattened
// the rim by up to 6 pixels (676 false hits at 128^2).
TEST(BeamSilhouettes, NoFalseHitsNextToTheBoxFaces) {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/torus.toml");
  s.image.width = s.image.height = 96;
  Renderer renderer(test::device(), s);
  Frame beam = renderer.render(s).frame;
  Metrics m = compare(beam, render_reference(s, reference_options_for(s)));
  EXPECT_EQ(m.missed, 0u);
  EXPECT_EQ(m.false_hits, 0u) << "(" << m.fattened << " more within a pixel)";
  test::expect_no_validation();
}

// Depth where the pixel is covered, on a surface with 16 nodes: near them
// interval arithmetic keeps pieces in front of the surface, and the centre
// ray must find the surface behind such a piece rather than report the
// piece's middle (which once made Kummer's depth p99 0.25, normal p99 109°).
TEST(BeamDepth, FalsePiecesInFrontOfTheSurfaceDoNotSetTheDepth) {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/kummer.toml");
  s.image.width = s.image.height = 96;
  Renderer renderer(test::device(), s);
  Metrics m = compare(renderer.render(s).frame, render_reference(s, reference_options_for(s)));
  EXPECT_EQ(m.missed, 0u);
  ASSERT_GT(m.full_both, 1000u);
  EXPECT_LT(m.depth_error_p99, 1e-4);
  EXPECT_LT(m.normal_error_p99_deg, 1.0);
  test::expect_no_validation();
}

// Both tight enclosures of a polynomial (--form: its affine form, the
// default, and the mean-value form other formulas take) against the
// reference, on Kummer's 16 nodes: no pixel missed, depth and normals as
// above, and the affine form thinner than the mean-value one: it keeps
// fewer pieces in front of the surface (here 15 false hits and 193
// fattened pixels against 132 and 328).
TEST(BeamForms, AffineAndMeanValueAreBothConservativeAndAccurate) {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/kummer.toml");
  s.image.width = s.image.height = 96;
  Frame ref = render_reference(s, reference_options_for(s));
  Metrics m[2];
  for (int affine = 0; affine < 2; ++affine) {
    RenderOptions ro = render_options(s);
    ro.affine = affine == 1;
    Renderer renderer(test::device(), s, ro);
    m[affine] = compare(renderer.render(s).frame, ref);
    EXPECT_EQ(m[affine].missed, 0u) << "affine " << affine;
    ASSERT_GT(m[affine].full_both, 1000u);
    EXPECT_LT(m[affine].depth_error_p99, 1e-4) << "affine " << affine;
    EXPECT_LT(m[affine].normal_error_p99_deg, 1.0) << "affine " << affine;
  }
  EXPECT_LT(m[1].false_hits + m[1].fattened, m[0].false_hits + m[0].fattened)
      << "affine " << m[1].false_hits << " + " << m[1].fattened << ", mean-value " << m[0].false_hits << " + "
      << m[0].fattened;
  test::expect_no_validation();
}

// The work map accounts for every evaluation the counters saw (each beam's
// spread over its pixels, shading's per pixel), at 1 and 4 beams per pixel,
// and it is where the surface is: pixels on the torus cost more than those
// two tiles (32 px) from any hit, which the first grids discard for a
// fraction of an evaluation each.
TEST(BeamWorkMap, SumsToTheCountersAndFollowsTheSurface) {
  for (int bpp : {1, 4}) {
    Scene s = default_scene();
    s.image.width = 160;  // not a multiple of the 16-pixel tile: edge beams are clipped
    s.image.height = 120;
    s.image.beams_per_pixel = bpp;
    s.camera.eye = {0.0, -6.0, 4.0};  // twice as far: background all around the torus
    RenderOptions ro;
    ro.work_map = true;
    Renderer renderer(test::device(), s, ro);
    RenderResult r = renderer.render(s);
    const size_t n = static_cast<size_t>(s.image.width) * s.image.height;
    ASSERT_EQ(r.work_interval.size(), n);
    ASSERT_EQ(r.work_point.size(), n);
    // Far: no hit within 32 pixels (32 rounds of 8-neighbour dilation).
    const int W = s.image.width, H = s.image.height;
    std::vector<char> near(n);
    for (size_t k = 0; k < n; ++k) near[k] = r.frame.rgba[4 * k + 3] > 0.0f;
    for (int round = 0; round < 32; ++round) {
      std::vector<char> grown = near;
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              int u = x + dx, v = y + dy;
              if (u >= 0 && v >= 0 && u < W && v < H && near[static_cast<size_t>(v) * W + u])
                grown[static_cast<size_t>(y) * W + x] = 1;
            }
      near.swap(grown);
    }
    double iv = 0, pt = 0, on = 0, off = 0;
    size_t n_on = 0, n_off = 0;
    for (size_t k = 0; k < n; ++k) {
      iv += r.work_interval[k];
      pt += r.work_point[k];
      EXPECT_GE(r.work_interval[k], 0.0f);
      if (r.frame.rgba[4 * k + 3] == 1.0f) { on += r.work_interval[k]; ++n_on; }
      if (!near[k]) { off += r.work_interval[k]; ++n_off; }
    }
    const double want_iv = static_cast<double>(r.stats.interval_evals + r.stats.mean_value_evals);
    EXPECT_NEAR(iv, want_iv, 1e-4 * want_iv) << "bpp " << bpp;
    EXPECT_NEAR(pt, static_cast<double>(r.stats.point_evals), 1e-4 * r.stats.point_evals) << "bpp " << bpp;
    ASSERT_GT(n_on, 0u);
    ASSERT_GT(n_off, 0u);
    EXPECT_GT(on / n_on, 10.0 * off / n_off) << "bpp " << bpp;
    // The same frame without the map: the image does not depend on it.
    Renderer plain(test::device(), s);
    EXPECT_EQ(plain.render(s).frame.rgba, r.frame.rgba) << "bpp " << bpp;
  }
  test::expect_no_validation();
}

// The centre-ray probe (shaders/beam/probe.comp) is a shortcut, not an
// approximation: a sample it settles has a sign change of F on its centre
// ray, so the beams alone would have hit it too. Against the same frames
// with the probe off: the same coverage (up to samples where the float
// sign change and the sound interval test disagree), the same depth on
// fully covered pixels, and most hit samples settled by the probe.
TEST(BeamProbe, SettlesSamplesWithoutChangingTheImage) {
  for (const char* name : {"torus", "kummer", "barth"})
    for (int bpp : {1, 4}) {
      Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/" + name + ".toml");
      s.image.width = s.image.height = 128;
      s.image.beams_per_pixel = bpp;
      RenderOptions off;
      off.beam.probe_side = 0;
      RenderResult with = render(s), without = Renderer(test::device(), s, off).render(s);
      ASSERT_EQ(without.stats.probe_resolved, 0u);
      const size_t n = with.frame.depth.size();
      size_t differ = 0, lost = 0, full = 0, depth_off = 0;
      double hit_samples = 0;
      for (size_t k = 0; k < n; ++k) {
        float a = with.frame.rgba[4 * k + 3], b = without.frame.rgba[4 * k + 3];
        hit_samples += b * bpp;
        differ += a != b;
        lost += a < b;
        if (a == 1.0f && b == 1.0f) {
          ++full;
          double zw = with.frame.depth[k], zo = without.frame.depth[k];
          depth_off += std::fabs(zw - zo) > 1e-4 * zo;
        }
      }
      SCOPED_TRACE(std::string(name) + " bpp " + std::to_string(bpp));
      EXPECT_EQ(lost, 0u) << "samples the beams hit are hit with the probe";
      EXPECT_LE(differ, n / 1000) << "pixels whose coverage changed";
      ASSERT_GT(full, n / 10);
      EXPECT_LE(depth_off, full / 200) << "of " << full << " fully covered pixels";
      // At 128^2 silhouettes are a large share of the hits: 49% on Barth's
      // sextic, 76% at 512^2.
      EXPECT_GT(static_cast<double>(with.stats.probe_resolved), 0.4 * hit_samples);
      std::printf("%s bpp %d: %zu pixels differ, %zu of %zu full pixels differ in depth, %.0f%% settled\n", name, bpp,
                  differ, depth_off, full, 100.0 * with.stats.probe_resolved / hit_samples);
      EXPECT_EQ(with.stats.overflows, 0u);
    }
  test::expect_no_validation();
}

// Persistent invocations (cast.comp): a grid cast by one workgroup, each
// invocation taking every 64th beam, renders the same frame bit for bit as
// one invocation per beam (including the first grid, whose 80 tiles then
// outnumber the invocations), and so does the device default.
TEST(BeamPersistent, FewInvocationsCastTheSameFrame) {
  for (const char* name : {"torus", "kummer"}) {
    Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/" + name + ".toml");
    s.image.width = 160;
    s.image.height = 120;
    s.image.beams_per_pixel = 4;
    RenderOptions one_each, one_group, device_default;
    one_each.beam.cast_groups = 0;
    one_group.beam.cast_groups = 1;
    RenderResult a = Renderer(test::device(), s, one_each).render(s);
    RenderResult b = Renderer(test::device(), s, one_group).render(s);
    RenderResult c = Renderer(test::device(), s, device_default).render(s);
    SCOPED_TRACE(name);
    EXPECT_EQ(a.frame.rgba, b.frame.rgba);
    EXPECT_EQ(a.frame.depth, b.frame.depth);
    EXPECT_EQ(a.frame.rgba, c.frame.rgba);
    EXPECT_EQ(a.stats.beams_per_level, b.stats.beams_per_level);
    EXPECT_EQ(a.stats.interval_evals, b.stats.interval_evals);
  }
  test::expect_no_validation();
}

// The loop allowance (kLoopAllowance, shaders/common/types.h): lavapipe ends
// every loop of a subgroup once its loops have run 65535 iterations in all,
// so a search cut there silently read as "no root". The expanded far sphere
// keeps 0 in every box, so its searches run out of any budget: at budgets
// from 65535 (past the limit) to the knob's 2^24 the searches left must be
// counted undecided and drawn as hits, never as misses. (Small, and a
// reference of one ray per pixel with a small budget, whose undecided rays
// count as hits: the expanded sphere defeats interval arithmetic there too.)
Frame far_sphere_reference(const Scene& s) {
  ReferenceOptions ro = reference_options_for(s);
  ro.rays_per_side = 1;
  ro.depth_rays_per_side = 1;
  ro.budget = 1 << 14;
  return render_reference(s, ro);
}

Scene far_sphere_expanded(int side) {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/stress/far_sphere_expanded.toml");
  s.image.width = s.image.height = side;
  return s;
}

// Renders the expanded far sphere at budgets past the loop limit: undecided
// searches reported, and no pixel missed against the reference.
void expect_undecided_drawn_as_hits(Method m) {
  Scene s = far_sphere_expanded(16);
  Frame ref = far_sphere_reference(s);
  for (uint32_t budget : {65535u, 1u << 20, 1u << 24}) {
    RenderOptions ro;
    ro.method = m;
    ro.budget = budget;
    RenderResult r = Renderer(test::device(), s, ro).render(s);
    Metrics mt = compare(r.frame, ref);
    SCOPED_TRACE("budget " + std::to_string(budget));
    EXPECT_GT(r.stats.undecided, 0u);
    EXPECT_GT(mt.reference_hits, 0u);
    // The old failure: an empty image with 0 undecided.
    EXPECT_GT(mt.method_hits, mt.reference_hits / 2) << to_json(mt);
    EXPECT_EQ(mt.missed, 0u) << to_json(mt);
    EXPECT_EQ(mt.nan_pixels, 0u);
  }
  test::expect_no_validation();
}

TEST(BeamLoopAllowance, RayUndecidedBeyondTheLoopLimitIsReportedAndDrawnAsHits) {
  expect_undecided_drawn_as_hits(Method::Ray);
}

// The pixels once missed here (4 of 230 at 16^2, in some runs) were
// shading's: its refilling search's subgroups were cut by the device's
// limit, uncounted loops passed once per iteration, and lost their pixels
// in progress; the search queue's tail, which follows thread timing.
TEST(BeamLoopAllowance, BeamUndecidedBeyondTheLoopLimitIsNeverAMiss) {
  expect_undecided_drawn_as_hits(Method::Beam);
}

// Ray and beam at each budget (0: the default) leave undecided pixels and
// miss none that the reference hits.
void expect_undecided_never_missed(const Scene& s, std::initializer_list<uint32_t> budgets) {
  Frame ref = far_sphere_reference(s);
  for (Method m : {Method::Ray, Method::Beam})
    for (uint32_t budget : budgets) {
      RenderOptions ro;
      ro.method = m;
      if (budget) ro.budget = budget;
      RenderResult r = Renderer(test::device(), s, ro).render(s);
      Metrics mt = compare(r.frame, ref);
      SCOPED_TRACE(std::string(method_name(m)) + " at budget " + std::to_string(budget));
      EXPECT_GT(r.stats.undecided, 0u);
      EXPECT_GT(mt.reference_hits, 0u);
      EXPECT_EQ(mt.missed, 0u) << to_json(mt);
    }
  test::expect_no_validation();
}

// Loops the passes do not count: an evaluator's that the compiler keeps
// spend the device's limit at every node, so the counted caps alone let a
// search be cut and read as "no root". x^64 was such a loop while powers
// called the library's (lavapipe unrolled x^33's, not x^64's: the ray
// method drew this frame empty, 0 undecided); generated powers are now
// straight-line code, and this keeps the render checked. The term is too
// small to move the surface (below 2e-19 in the box).
TEST(BeamLoopAllowance, EvaluatorLoopsNeverTurnUndecidedIntoMisses) {
  Scene s = far_sphere_expanded(16);
  s.formula += " + 1e-30*(x - 1000)^64";
  expect_undecided_never_missed(s, {0u});
}

// Powers past 64, up to 2^30, are straight-line repeated squaring too
// (engine/codegen/powers.h): a loop the compiler kept would spend the
// device's limit at every node, as x^64's chain did above. (lavapipe
// unrolls loops of a few trips, as the library's squarings' at most 31, so
// the shape itself is Codegen.PassesReachNoLoopOutsideTheirOwn's to check;
// this is the render.) At the knob's small and large budgets no pixel the
// reference hits is missed. Terms below 3e-19 in the box, as above: the
// large powers of a base within 0.75.
TEST(BeamLoopAllowance, PowersPast64NeverTurnUndecidedIntoMisses) {
  Scene s = far_sphere_expanded(16);
  s.formula += " + 1e-30*(x - 1000)^65 + 1e-30*(0.5*(y - 1000))^1000 + 1e-30*(0.5*(z - 1000))^1073741823 + "
               "1e-30*(0.5*(x - 1000))^1073741822";
  expect_undecided_never_missed(s, {1u << 14, 1u << 24});
}

// Which pixels share a subgroup depends on the order the queues fill in,
// which depends on thread timing; once a subgroup's searches ran past the
// loop limit, the frame did too (at 256^2 shading's refilling search runs
// tens of thousands of nodes per lane there). Handed to the retry pass
// whole, a pixel's search is its own: the same frame every run.
TEST(BeamLoopAllowance, LongSearchesRenderTheSameFrameEveryRun) {
  Scene s = far_sphere_expanded(256);
  RenderResult a = render(s);
  for (int run = 0; run < 2; ++run) {
    RenderResult b = render(s);
    EXPECT_EQ(a.frame.rgba, b.frame.rgba) << "run " << run;
    EXPECT_EQ(a.frame.depth, b.frame.depth) << "run " << run;
    EXPECT_EQ(a.stats.undecided, b.stats.undecided) << "run " << run;
  }
  test::expect_no_validation();
}

}  // namespace
}  // namespace beamcast
