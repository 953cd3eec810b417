// Normals the gradient cannot be trusted for (issue 21 item 4; docs/spec.md
// §1 "Hit, depth, normal"): a hit whose point is off the surface (the centre
// ray found no root, the fattened pixels of a conservative method) or whose
// gradient is too small for F's value at the pixel's scale is counted in
// weak_normals and shaded without the highlight; off the surface, the normal
// is the silhouette's, perpendicular to the ray. Checked against the CPU
// reference: which pixels the rays miss says where a weak normal may be.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <glm/glm.hpp>

#include "cpu/reference.h"
#include "device_fixture.h"
#include "render/renderer.h"
#include "scene/camera.h"
#include "scene/scene.h"

namespace beamcast {
namespace {

Scene small(const char* formula, int size) {
  Scene s = load_scene(std::string(BC_SOURCE_DIR) + "/scenes/sphere.toml");
  s.formula = formula;
  s.image.width = s.image.height = size;
  return s;
}

struct Tally {
  int hits = 0, full = 0, partial_or_fattened = 0, fattened = 0;
  double worst_fattened_along = 0.0;  // largest |n . ray| on a fattened pixel
  std::string worst_at;
};

// Where render and reference agree and differ, and how far the fattened
// pixels' normals lean along their centre rays.
Tally tally(const Scene& s, const Frame& img, const Frame& ref) {
  Tally t;
  const CameraFrame cam = make_camera(s);
  for (int j = 0; j < img.height; ++j)
    for (int i = 0; i < img.width; ++i) {
      const size_t k = static_cast<size_t>(j) * img.width + i;
      if (!(img.rgba[4 * k + 3] > 0.0f)) continue;
      ++t.hits;
      const float a_ref = ref.rgba[4 * k + 3];
      if (a_ref == 1.0f) ++t.full;
      else ++t.partial_or_fattened;
      if (a_ref > 0.0f) continue;
      ++t.fattened;
      const Ray r = camera_ray(cam, i + 0.5, j + 0.5);
      const glm::dvec3 n(img.normal[3 * k], img.normal[3 * k + 1], img.normal[3 * k + 2]);
      const double along = std::fabs(glm::dot(n, glm::normalize(r.d)));
      if (along > t.worst_fattened_along) {
        t.worst_fattened_along = along;
        t.worst_at = "(" + std::to_string(i) + ", " + std::to_string(j) + ")";
      }
    }
  return t;
}

// On smooth surfaces a weak normal is a pixel the reference does not cover
// fully (a fattened pixel's piece middle, a silhouette sample whose centre
// ray misses): never more of them than such pixels, and some, since a
// conservative method fattens. A footprint too small by far flags interior
// pixels; one too large, or no check, flags none.
TEST(WeakNormals, OnSmoothSurfacesOnlyWherePixelsAreNotFullyCovered) {
  for (const char* f : {"x^2 + y^2 + z^2 - 1", "(x^2 + y^2 + z^2 + 1 - 0.16)^2 - 4*(x^2 + y^2)"}) {
    Scene s = small(f, 64);
    const Frame ref = render_reference(s, reference_options_for(s));
    Renderer r(test::device(), s);
    const RenderResult out = r.render(s);
    const Tally t = tally(s, out.frame, ref);
    EXPECT_GT(t.full, 500) << f;
    EXPECT_GT(t.fattened, 0) << f << ": nothing fattened to check";
    EXPECT_GT(out.stats.weak_normals, 0u) << f;
    EXPECT_LE(out.stats.weak_normals, static_cast<uint64_t>(t.partial_or_fattened)) << f;
    EXPECT_EQ(out.stats.singular, 0u) << f;
  }
  test::expect_no_validation();
}

// A fattened pixel's ray misses the surface; where the surface is nearest to
// it, its normal is perpendicular to the ray: the silhouette's, shaded as
// the rim next to it is (the gradient at the piece's middle leans by the
// piece's offset from that point, and lit the pixel brighter than its rim).
TEST(WeakNormals, AFattenedPixelTakesTheSilhouettesNormal) {
  for (const char* f : {"x^2 + y^2 + z^2 - 1", "(x^2 + y^2 + z^2 + 1 - 0.16)^2 - 4*(x^2 + y^2)"})
    for (int bpp : {1, 4}) {
      Scene s = small(f, 48);
      s.image.beams_per_pixel = bpp;
      const Frame ref = render_reference(s, reference_options_for(s));
      Renderer r(test::device(), s);
      const Tally t = tally(s, r.render(s).frame, ref);
      ASSERT_GT(t.fattened, 0) << f << " bpp " << bpp;
      // The tilt toward the eye's side (a hundredth) and the quarter-pixel
      // rays of 4 beams per pixel are all that may lean along the centre ray.
      EXPECT_LT(t.worst_fattened_along, bpp == 1 ? 0.02 : 0.1) << f << " bpp " << bpp << " at " << t.worst_at;
    }
  test::expect_no_validation();
}

}  // namespace
}  // namespace beamcast
