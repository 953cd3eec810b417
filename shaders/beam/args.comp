// Turns the beam count of the next grid into its indirect dispatch
// arguments (niagara-style: the GPU writes the next grid's size, clamped to
// the queue's capacity (bp.grid.w), so the host never reads back between grids).
layout(local_size_x = 1) in;
layout(std430, set = 0, binding = 0) readonly buffer C { uint counters[]; };
layout(std430, set = 0, binding = 1) writeonly buffer A { uvec4 args[]; };  // per level: groups x, y, z, -
layout(push_constant) uniform P { BeamPass bp; };

void main() {
  // slots.w invocations per queued beam (the probe's samples per beam; 0: 1).
  // grid.x: at most this many groups (0: no limit; persistent invocations).
  // (Persistent passes: no more than kPersistentItems per lane, see types.h.)
  uint count = min(counters[bp.slots.y], bp.grid.w) * max(bp.slots.w, 1u);
  uint groups = (count + kLocalSize1D - 1u) / kLocalSize1D;
  uint per_group = kLocalSize1D * kPersistentItems;
  uint persistent = max(bp.grid.x, (count + per_group - 1u) / per_group);
  args[bp.slots.z] = uvec4(bp.grid.x > 0u ? min(groups, persistent) : groups, 1u, 1u, 0u);
}
