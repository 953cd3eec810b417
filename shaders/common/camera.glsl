// The camera of a pass, in registers: every pass's main() calls
// load_camera() first, before any branch. Expects `cam` (FrameParams as a
// storage buffer, see shaders/common/types.h) declared by the including
// pass. lavapipe loads a storage buffer once per subgroup only where every
// lane runs the load; inside a branch or a loop it loads lane by lane, which
// in a search loop costs more than the search.
vec3 g_eye, g_forward, g_right, g_up;
vec2 g_depths;  // smallest and largest view depth of the scene box's corners
void load_camera() {
  g_eye = cam.eye;
  g_forward = cam.forward;
  g_right = cam.right;
  g_up = cam.up;
  g_depths = cam.box_depths;
}
