// Turns the beam count of the next grid into its indirect dispatch
// arguments (niagara-style: the GPU writes the next grid's size, clamped to
// the queue's capacity (bp.grid.w), so the host never reads back between grids).
// Every append to a queue counts in the queue's slot, stored or not (past
// the capacity it is not), so with bp.level.x == 1 this pass also counts
// the entries that found no room: the count past the capacity. (The
// appending passes no longer count them one by one: an atomic a lane
// might take, and the fallback after it, cost every lane of every
// subgroup on lavapipe, which runs the code of branches no lane takes.)
layout(local_size_x = 1) in;
layout(std430, set = 0, binding = 0) buffer C { uint counters[]; };
layout(std430, set = 0, binding = 1) writeonly buffer A { uvec4 args[]; };  // per level: groups x, y, z, -
layout(push_constant) uniform P { BeamPass bp; };

void main() {
  // slots.w invocations per queued beam (the probe's samples per beam; 0: 1).
  // grid.x: at most this many groups (0: no limit; persistent invocations).
  // (Persistent passes: no more than kPersistentItems per lane, see types.h.)
  uint queued = counters[bp.slots.y];
  if (bp.level.x == 1u && queued > bp.grid.w) atomicAdd(counters[kCounterOverflow], queued - bp.grid.w);
  uint count = min(queued, bp.grid.w) * max(bp.slots.w, 1u);
  uint groups = (count + kLocalSize1D - 1u) / kLocalSize1D;
  uint per_group = kLocalSize1D * kPersistentItems;
  uint persistent = max(bp.grid.x, (count + per_group - 1u) / per_group);
  args[bp.slots.z] = uvec4(bp.grid.x > 0u ? min(groups, persistent) : groups, 1u, 1u, 0u);
}
