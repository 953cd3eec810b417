// The camera model of docs/spec.md §2, in double on the host: the same
// formulas the passes use in float (shaders/ray/ray.comp make_ray).
#pragma once
#include <glm/glm.hpp>

#include "scene/scene.h"

namespace beamcast {

struct CameraFrame {
  glm::dvec3 eye, f, r, u;  // f = normalize(T - E), r = normalize(f x U), u = r x f
  double k = 0.0;           // perspective: tan(fovy/2); orthographic: height/2
  double aspect = 1.0;      // W/H
  bool ortho = false;
  double near = 0.0;
  int width = 0, height = 0;
};

CameraFrame make_camera(const Scene& s);

struct Ray {
  glm::dvec3 o, d;  // point at depth w: o + w*d (d not normalised for perspective)
};
// The ray through image point (px, py) in pixel units (pixel centres at +0.5).
Ray camera_ray(const CameraFrame& c, double px, double py);

}  // namespace beamcast
