// The analytic method (`--method analytic`), after Loop and Blinn 2006,
// "Real-time GPU rendering of piecewise algebraic surfaces": for a formula
// that is a polynomial of degree at most 4 in x, y, z (engine/expr/degree.h),
// F along a sample ray is a polynomial of degree at most 4 in depth, whose
// first root in the ray's box segment is the hit. No interval arithmetic
// and no search: one evaluation of the formula per ray.
//
// Theory. The ray is clipped to the box (and to t >= near) as the other
// methods clip it, giving [t0, t1]. With tm its middle and h its half
// length, t = tm + h s maps s in [-1, 1] onto it, and the generated
// bc_f_poly (engine/codegen/poly_emit.cpp) gives the coefficients of
// F(c + s e), c = o + tm d, e = h d: expanded about the segment's middle,
// with s of order 1, they stay of the scale of F in the box (expanded about
// the eye, each coefficient would carry powers of the eye's distance that
// cancel in the sum). The first root in [-1, 1] is isolated by the
// derivatives (shaders/analytic/quartic.glsl); the normal is the gradient
// there. The coefficients are rounded at F's scale in the box, not at the
// hit's; on the gallery that leaves the depth as close to the reference as
// the other methods' (docs/results.md), so no step on F itself follows.
layout(local_size_x = kLocalSide2D, local_size_y = kLocalSide2D) in;
layout(std140, set = 0, binding = kRayBindParams) uniform U { FrameParams fp; };
// The camera's fields, read from a storage buffer copy (see FrameParams).
layout(std430, set = 0, binding = kRayBindCamera) readonly buffer Cam { FrameParams cam; };
layout(std430, set = 0, binding = kRayBindPixels) writeonly buffer Out { Pixel pixels[]; };
layout(std430, set = 0, binding = kRayBindCounters) buffer C { uint counters[]; };

#include "common/ray_common.glsl"
#include "analytic/quartic.glsl"

// The first root of F on o + t d in [t0, t1], or -1; g: F's value and
// gradient there.
float analytic_root(vec3 o, vec3 d, float t0, float t1, out vec4 g) {
  float tm = 0.5 * (t0 + t1), h = 0.5 * (t1 - t0);
  float q[kPolySize];
  g_point_evals++;
  bc_f_poly(o + tm * d, h * d, q);
  float s = first_root(q);
  g = vec4(0.0);
  if (s > 1.0) return -1.0;
  float t = tm + h * s;
  g = bc_f_gradient(o + t * d);
  return t;
}

void main() {
  load_camera();
  uvec2 px = gl_GlobalInvocationID.xy;
  if (px.x >= fp.size.x || px.y >= fp.size.y) return;
  uint s = fp.samples_per_side;
  vec3 rgb = vec3(0.0);
  float hits = 0.0, zmin = uintBitsToFloat(0x7f800000u);
  vec3 nmin = vec3(0.0);
  for (uint j = 0u; j < s; ++j)
    for (uint i = 0u; i < s; ++i) {
      vec2 pix = vec2(px) + (vec2(i, j) + 0.5) / float(s);
      vec3 o, d;
      make_ray(pix, o, d);
      float t0, t1, t = -1.0;
      vec4 g;
      if (clip(o, d, t0, t1)) t = analytic_root(o, d, t0, t1, g);
      if (t < 0.0) {
        rgb += fp.background;
        continue;
      }
      vec3 p = o + t * d;
      // The normal from the gradient at the root (surface_normal's rule,
      // without a second evaluation: a root to float resolution has no
      // Newton step to take).
      float len = length(g.yzw);
      bool matte = !gradient_trusted(g, len, pixel_footprint(t));
      if (matte) g_weak++;
      vec3 nrm = unit_or_fallback(g.yzw, len, d);
      rgb += shade(nrm, d, matte);
      hits += 1.0;
      float z = length(p - g_eye);
      if (z < zmin) { zmin = z; nmin = nrm; }
    }
  float ns = float(s * s);
  pixels[px.y * fp.size.x + px.x] = Pixel(vec4(rgb / ns, hits / ns), vec4(zmin, nmin));
  flush_counters();
}
