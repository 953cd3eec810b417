#include "scene/camera.h"

#include <cmath>

namespace beamcast {

static glm::dvec3 v3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

CameraFrame make_camera(const Scene& s) {
  CameraFrame c;
  c.eye = v3(s.camera.eye);
  c.f = glm::normalize(v3(s.camera.target) - c.eye);
  c.r = glm::normalize(glm::cross(c.f, v3(s.camera.up)));
  c.u = glm::cross(c.r, c.f);
  c.ortho = s.camera.projection == Projection::Orthographic;
  c.k = c.ortho ? 0.5 * s.camera.height : std::tan(0.5 * s.camera.fovy_deg * M_PI / 180.0);
  c.width = s.image.width;
  c.height = s.image.height;
  c.aspect = static_cast<double>(c.width) / c.height;
  c.near = s.camera.near;
  return c;
}

Ray camera_ray(const CameraFrame& c, double px, double py) {
  double sx = 2.0 * px / c.width - 1.0, sy = 1.0 - 2.0 * py / c.height;
  glm::dvec3 offset = sx * c.k * c.aspect * c.r + sy * c.k * c.u;
  if (c.ortho) return {c.eye + offset, c.f};
  return {c.eye, c.f + offset};
}

}  // namespace beamcast
