// The viewer's logic without a window: SurfaceEditor (the panel's formula box,
// parameter sliders and hot reload all go through it) keeps the last good
// surface and reports a malformed formula with its column; the RenderWorker
// that runs it reports the same; OrbitCamera returns the scene's camera
// exactly until moved. Device tests run on a headless context, validation on.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "../device_fixture.h"
#include "viewer/orbit_camera.h"
#include "viewer/render_worker.h"
#include "worker_wait.h"
#include "viewer/surface_editor.h"

namespace beamcast::viewer {
namespace {

Scene small_scene(const std::string& formula) {
  Scene s = default_scene();
  s.formula = formula;
  // 32x32 keeps each render to a few milliseconds on lavapipe.
  s.image.width = 32;
  s.image.height = 32;
  return s;
}

RenderOptions ray_options() {
  // The ray method builds one pipeline (the beam caster several), so the
  // tests compile less.
  RenderOptions o;
  o.method = Method::Ray;
  return o;
}

size_t hits(const Frame& f) {
  size_t n = 0;
  for (size_t i = 0; i < f.depth.size(); ++i) n += std::isfinite(f.depth[i]) ? 1 : 0;
  return n;
}

TEST(SurfaceEditor, MalformedFormulaKeepsTheLastGoodSurfaceAndNamesTheColumn) {
  SurfaceEditor ed(test::device());
  Scene good = small_scene("x^2 + y^2 + z^2 - 1");
  ASSERT_TRUE(ed.apply(good, ray_options()));
  ASSERT_TRUE(ed.has_surface());
  Renderer* before = &ed.renderer();
  uint64_t version = ed.version();
  size_t hits_before = hits(ed.render(good).frame);
  EXPECT_GT(hits_before, 0u);

  Scene bad = small_scene("x^2 + * y");  // column 7: '*' where an operand was expected
  EXPECT_FALSE(ed.apply(bad, ray_options()));
  ASSERT_TRUE(ed.error().has_value());
  EXPECT_EQ(ed.error()->kind, ErrorKind::Parse);
  EXPECT_EQ(ed.error()->column, 7);
  EXPECT_NE(ed.error()->message.find("^"), std::string::npos) << ed.error()->message;
  // The previous renderer and surface are current; a render of the bad
  // request's view shows the good surface.
  EXPECT_EQ(&ed.renderer(), before);
  EXPECT_EQ(ed.surface().formula, good.formula);
  EXPECT_EQ(ed.version(), version);
  EXPECT_EQ(hits(ed.render(bad).frame), hits_before);
  // The same bad request again keeps the error (and is not retried).
  EXPECT_FALSE(ed.apply(bad, ray_options()));
  EXPECT_TRUE(ed.error().has_value());

  // Fixing it makes it current and clears the error.
  Scene fixed = small_scene("x^2 + y^2 + z^2 - 0.25");
  EXPECT_TRUE(ed.apply(fixed, ray_options()));
  EXPECT_FALSE(ed.error().has_value());
  EXPECT_EQ(ed.surface().formula, fixed.formula);
  EXPECT_GT(ed.version(), version);
  EXPECT_LT(hits(ed.render(fixed).frame), hits_before);  // the smaller sphere covers fewer pixels
  test::expect_no_validation();
}

TEST(SurfaceEditor, UnknownNameIsAFormulaErrorAndParamsAreLive) {
  int built = 0;
  SurfaceEditor ed([&](const Scene& sc, const RenderOptions& o) {
    ++built;
    return std::make_unique<Renderer>(test::device(), sc, o);
  });
  Scene s = small_scene("x^2 + y^2 + z^2 - r^2");
  s.params["r"] = 1.0;
  ASSERT_TRUE(ed.apply(s, ray_options()));
  Scene typo = s;
  typo.formula = "x^2 + y^2 + z^2 - q^2";
  EXPECT_FALSE(ed.apply(typo, ray_options()));
  ASSERT_TRUE(ed.error().has_value());
  EXPECT_EQ(ed.error()->kind, ErrorKind::Parse);
  EXPECT_EQ(ed.error()->column, 19);
  EXPECT_EQ(ed.surface().formula, s.formula);
  // A new parameter value reaches the same renderer (apply_params' path,
  // every slider move): nothing built, the next frame shows it.
  Renderer* before = &ed.renderer();
  const size_t hits_before = hits(ed.render(s).frame);
  const int built_before = built;
  Scene smaller = s;
  smaller.params["r"] = 0.5;
  EXPECT_EQ(SurfaceEditor::key(smaller, ray_options()), SurfaceEditor::key(s, ray_options()));
  EXPECT_TRUE(ed.apply(smaller, ray_options()));
  EXPECT_EQ(ed.surface().params.at("r"), 0.5);
  EXPECT_EQ(&ed.renderer(), before);
  EXPECT_EQ(built, built_before);
  EXPECT_EQ(ed.param_changes(), 1u);
  EXPECT_LT(hits(ed.render(smaller).frame), hits_before);
  // A value outside an op's domain is refused; the last good values stay.
  Scene root = small_scene("x^2 + y^2 + z^2 - sqrt(r)");
  root.params["r"] = 1.0;
  ASSERT_TRUE(ed.apply(root, ray_options()));
  Scene negative = root;
  negative.params["r"] = -1.0;
  EXPECT_FALSE(ed.apply(negative, ray_options()));
  ASSERT_TRUE(ed.error().has_value());
  EXPECT_EQ(ed.error()->kind, ErrorKind::Parse);
  EXPECT_EQ(ed.surface().params.at("r"), 1.0);
  test::expect_no_validation();
}

TEST(SurfaceEditor, KeptRenderersAreReusedWithoutRebuilding) {
  int built = 0;
  SurfaceEditor ed([&](const Scene& s, const RenderOptions& o) {
    ++built;
    return std::make_unique<Renderer>(test::device(), s, o);
  });
  Scene a = small_scene("x^2 + y^2 + z^2 - 1"), b = small_scene("x^2 + y^2 + z^2 - 0.5");
  ASSERT_TRUE(ed.apply(a, ray_options()));
  ASSERT_TRUE(ed.apply(b, ray_options()));
  ASSERT_TRUE(ed.apply(a, ray_options()));  // back to a: from the cache
  EXPECT_EQ(built, 2);
  EXPECT_EQ(ed.surface().formula, a.formula);
  test::expect_no_validation();
}

// knobs_key walks the table: a change to any knob reaches set_options, and
// none of them is part of the pipelines' key.
TEST(SurfaceEditor, EveryKnobIsInTheKnobsKey) {
  const RenderOptions base = ray_options();
  const Scene s = small_scene("x^2 + y^2 + z^2 - 1");
  for (const KnobInfo& k : kKnobs) {
    RenderOptions o = base;
    set_knob(o, k.knob, k.type == KnobType::Bool ? 1.0 - k.def : (k.def != k.hi ? k.hi : k.lo));
    EXPECT_NE(SurfaceEditor::knobs_key(o), SurfaceEditor::knobs_key(base)) << k.name << " is not in knobs_key";
    EXPECT_EQ(SurfaceEditor::key(s, o), SurfaceEditor::key(s, base)) << k.name << " would rebuild the pipelines";
  }
}

// The render worker (the thread the panel's edits go to) reports the error
// and keeps rendering the last good surface.
TEST(RenderWorker, MalformedFormulaIsReportedAndTheGoodSurfaceRendered) {
  RenderWorker worker(test::device(), [] {});
  auto wait_output = [&] { return test::wait_full_output(worker); };
  RenderJob job;
  job.generation = 1;
  job.scene = small_scene("x^2 + y^2 + z^2 - 1");
  job.options = ray_options();
  worker.post(job);
  auto first = wait_output();
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->generation, 1u);
  EXPECT_EQ(first->rgba8.size(), 32u * 32u * 4u);
  EXPECT_FALSE(worker.status().error.has_value());

  job.generation = 2;
  job.scene.formula = "x^2 + (y";
  worker.post(job);
  auto second = wait_output();
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->generation, 2u);
  SurfaceStatus st = worker.status();
  ASSERT_TRUE(st.error.has_value());
  EXPECT_EQ(st.error->kind, ErrorKind::Parse);
  EXPECT_GT(st.error->column, 0);
  EXPECT_EQ(st.formula, "x^2 + y^2 + z^2 - 1");
  EXPECT_EQ(second->rgba8, first->rgba8);  // same view, same (good) surface
  test::expect_no_validation();
}

TEST(OrbitCamera, SceneCameraVerbatimUntilMovedAndResetRestoresIt) {
  Camera home = default_scene().camera;
  OrbitCamera c(home);
  EXPECT_FALSE(c.moved());
  EXPECT_EQ(c.camera().eye, home.eye);
  c.orbit(100, 20);
  EXPECT_TRUE(c.moved());
  Camera moved = c.camera();
  EXPECT_NE(moved.eye, home.eye);
  // Orbiting keeps the distance to the target.
  auto dist = [](const Camera& k) {
    double s = 0;
    for (int i = 0; i < 3; ++i) s += (k.eye[i] - k.target[i]) * (k.eye[i] - k.target[i]);
    return std::sqrt(s);
  };
  EXPECT_NEAR(dist(moved), dist(home), 1e-12);
  c.zoom(1);
  EXPECT_NEAR(dist(c.camera()), 0.9 * dist(home), 1e-12);
  c.pan(10, 0, 480);
  EXPECT_NE(c.camera().target, home.target);
  c.reset(home);
  EXPECT_FALSE(c.moved());
  EXPECT_EQ(c.camera().eye, home.eye);
  EXPECT_EQ(c.camera().target, home.target);
}

TEST(OrbitCamera, ZeroMotionIsNotAMove) {
  // The initial eye reconstructed from yaw/pitch differs from the scene's in
  // the last bits; a zero drag must not switch to it.
  OrbitCamera c(default_scene().camera);
  c.orbit(0, 0);
  c.pan(0, 0, 480);
  c.zoom(0);
  EXPECT_FALSE(c.moved());
}

}  // namespace
}  // namespace beamcast::viewer
