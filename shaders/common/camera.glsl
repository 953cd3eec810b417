// The camera of a pass, in registers: every pass's main() calls
// load_camera() first, before any branch. Expects `cam` (FrameParams as a
// storage buffer, see shaders/common/types.h) declared by the including
// pass. lavapipe loads a storage buffer once per subgroup only where every
// lane runs the load; inside a branch or a loop it loads lane by lane.
// Measured at 512^2: shading's per-pixel pass 12.9 -> 6.4 ms on the torus
// (make_ray read cam), the 2-px probe 16.8 -> 11.4 ms (one read of cam.tol
// after its barrier); in the cast, a read in the search loop had cost 4x
// the 1-pixel grid's time.
vec3 g_eye, g_forward, g_right, g_up;
vec2 g_depths;  // smallest and largest view depth of the scene box's corners
void load_camera() {
  g_eye = cam.eye.xyz;
  g_forward = cam.forward.xyz;
  g_right = cam.right.xyz;
  g_up = cam.up.xyz;
  g_depths = cam.tol.zw;
}
