// Evaluation pass: one invocation per input, for `beamcast eval` and the
// soundness property tests. BC_EVAL_MODE 0: interval over a box (in: lo.xyz,
// hi.xyz as two vec4; out: vec2 (lo, hi), empty = (+inf, -inf));
// 1: point (in: one vec4 point; out: float); 2: gradient (out: vec4);
// 3: throughput: kThroughputEvals interval evaluations per invocation (the
// box cut into slabs along its diagonal, so no sub-expression is loop
// invariant), one store of their hull: measures evaluation, not memory;
// 4: the mean-value form over a box (shaders/common/mvf.glsl), as mode 0;
// 5: the interval gradient over a box (out: two vec4 per box, (v, dF/dx) and
// (dF/dy, dF/dz), all empty where F is undefined on the whole box);
// 6: the point bound (in: one vec4 point; out: vec2 (lo, hi));
// 7: the affine form over a box (BC_AF_DIM 3, a symbol per axis), as mode 0;
// 8: the affine form along a ray segment (BC_AF_DIM 1; in: (o.xyz, t0),
// (d.xyz, t1); out: vec2 (lo, hi)), as shading's search forms it;
// 9: pruning (Evaluator::IntervalPruned; in: a region's lo, hi and a box's
// lo, hi, four vec4): the choices recorded over the region (with
// BC_PRUNE_FLIP every decided one then turned to the wrong side), then out:
// (pruned lo, hi, full lo, hi) over the box, and (ops the pruned evaluation
// ran, ops the region's ran, 0, 0).
#ifndef BC_PRUNE_FLIP
#define BC_PRUNE_FLIP 0
#endif
layout(local_size_x = kLocalSize1D) in;
layout(std140, set = 0, binding = kEvalBindParams) uniform U { EvalParams ep; };
layout(std430, set = 0, binding = kEvalBindInputs) readonly buffer In { vec4 inputs[]; };
layout(std430, set = 0, binding = kEvalBindOutputs) writeonly buffer Out { vec4 outputs[]; };
#if BC_EVAL_MODE == 4
#include "common/mvf.glsl"
#endif

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= ep.count) return;
#if BC_EVAL_MODE == 0
  vec4 lo = inputs[2 * i], hi = inputs[2 * i + 1];
  vec2 r = bc_f_interval(vec2(lo.x, hi.x), vec2(lo.y, hi.y), vec2(lo.z, hi.z));
  outputs[i] = vec4(r, 0.0, 0.0);
#elif BC_EVAL_MODE == 1
  outputs[i] = vec4(bc_f_point(inputs[i].xyz), 0.0, 0.0, 0.0);
#elif BC_EVAL_MODE == 4
  vec4 lo = inputs[2 * i], hi = inputs[2 * i + 1];
  vec2 r = bc_f_mean_value(vec2(lo.x, hi.x), vec2(lo.y, hi.y), vec2(lo.z, hi.z));
  outputs[i] = vec4(r, 0.0, 0.0);
#elif BC_EVAL_MODE == 5
  vec4 lo = inputs[2 * i], hi = inputs[2 * i + 1];
  IG g = bc_f_interval_gradient(vec2(lo.x, hi.x), vec2(lo.y, hi.y), vec2(lo.z, hi.z));
  if (bc_empty) g = IG(IV_EMPTY, IV_EMPTY, IV_EMPTY, IV_EMPTY);
  outputs[2 * i] = vec4(g.v, g.x);
  outputs[2 * i + 1] = vec4(g.y, g.z);
#elif BC_EVAL_MODE == 2
  outputs[i] = bc_f_gradient(inputs[i].xyz);
#elif BC_EVAL_MODE == 6
  outputs[i] = vec4(bc_f_point_bound(inputs[i].xyz), 0.0, 0.0);
#elif BC_EVAL_MODE == 7
  vec4 lo = inputs[2 * i], hi = inputs[2 * i + 1];
  AF v = bc_f_affine(af_box(vec2(lo.x, hi.x), 0), af_box(vec2(lo.y, hi.y), 1), af_box(vec2(lo.z, hi.z), 2));
  outputs[i] = vec4(af_range(v), 0.0, 0.0);
#elif BC_EVAL_MODE == 8
  vec4 o = inputs[2 * i], d = inputs[2 * i + 1];
  outputs[i] = vec4(af_segment_range(o.xyz, d.xyz, vec2(o.w, d.w)), 0.0, 0.0);
#elif BC_EVAL_MODE == 9
  vec4 rlo = inputs[4 * i], rhi = inputs[4 * i + 1], lo = inputs[4 * i + 2], hi = inputs[4 * i + 3];
  bc_choices_all();
  bc_ops = 0u;
  uint ops0 = 0u;
  vec2 p;
  // The region's evaluation, then the box's, through one call site (each
  // inlines the whole evaluator): 2 + pad0 passes (pad0 = 0), a count the
  // compiler cannot unroll.
  for (uint k = 0u; k < 2u + ep.pad0; ++k) {
    vec4 a = k == 0u ? rlo : lo, b = k == 0u ? rhi : hi;
    p = bc_f_interval_pruned(vec2(a.x, b.x), vec2(a.y, b.y), vec2(a.z, b.z), k == 0u);
    if (k == 0u) {
#if BC_PRUNE_FLIP
      bc_choices_flip();
#endif
      ops0 = bc_ops;
    }
  }
  vec2 f = bc_f_interval(vec2(lo.x, hi.x), vec2(lo.y, hi.y), vec2(lo.z, hi.z));
  outputs[2 * i] = vec4(p, f);
  outputs[2 * i + 1] = vec4(float(bc_ops - ops0), float(ops0), 0.0, 0.0);
#else
  vec4 lo = inputs[2 * i], hi = inputs[2 * i + 1];
  vec2 acc = IV_EMPTY;
  for (uint k = 0u; k < kThroughputEvals; ++k) {
    vec3 a = mix(lo.xyz, hi.xyz, float(k) / float(kThroughputEvals));
    vec3 b = mix(lo.xyz, hi.xyz, float(k + 1) / float(kThroughputEvals));
    vec2 r = bc_f_interval(vec2(a.x, b.x), vec2(a.y, b.y), vec2(a.z, b.z));
    acc = vec2(min(acc.x, r.x), max(acc.y, r.y));
  }
  outputs[i] = vec4(acc, 0.0, 0.0);
#endif
}
