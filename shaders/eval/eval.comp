// Evaluation pass: one invocation per input, for `beamcast eval` and the
// soundness property tests. BC_EVAL_MODE 0: interval over a box (in: lo.xyz,
// hi.xyz as two vec4; out: vec2 (lo, hi), empty = (+inf, -inf));
// 1: point (in: one vec4 point; out: float); 2: gradient (out: vec4).
layout(local_size_x = kLocalSize1D) in;
layout(std140, set = 0, binding = 0) uniform U { EvalParams ep; };
layout(std430, set = 0, binding = 1) readonly buffer In { vec4 inputs[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Out { vec4 outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= ep.count.x) return;
#if BC_EVAL_MODE == 0
  vec4 lo = inputs[2 * i], hi = inputs[2 * i + 1];
  vec2 r = bc_f_interval(vec2(lo.x, hi.x), vec2(lo.y, hi.y), vec2(lo.z, hi.z));
  outputs[i] = vec4(r, 0.0, 0.0);
#elif BC_EVAL_MODE == 1
  outputs[i] = vec4(bc_f_point(inputs[i].xyz), 0.0, 0.0, 0.0);
#else
  outputs[i] = bc_f_gradient(inputs[i].xyz);
#endif
}
