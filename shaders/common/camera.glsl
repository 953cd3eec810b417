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

// Whether this invocation's loop allowance is spent (kLoopAllowance,
// shaders/common/types.h): lavapipe ends every loop of a subgroup silently
// once its loops have run 65535 iterations in all, counting the loops no
// pass counts (an evaluator's that the compiler kept, x^64's; one in a
// branch no lane takes, passed once per iteration of the loop around it).
// Past that point every loop runs its body once, so this loop of two
// iterations, a count the compiler cannot know (g_depths is read at run
// time), runs one. A search loop that ended there was cut, not finished.
bool loop_allowance_spent() {
  uint n = 0u, two = 2u + uint(g_depths.x > g_depths.y);
  for (uint i = 0u; i < two; ++i) n++;
  return n < 2u;
}
