// Turns a queue's count into its indirect dispatch arguments
// (niagara-style: the GPU writes the next pass's size, clamped to the
// queue's capacity, so the host never reads back between grids). Every
// append to a queue counts in the queue's slot, stored or not (past the
// capacity it is not), so with pc.count_overflow this pass also counts the
// entries that found no room. (The appending passes do not count them one
// by one: an atomic a lane might take, and the fallback after it, would
// cost every lane of every subgroup on lavapipe, which runs the code of
// branches no lane takes.)
layout(local_size_x = 1) in;
layout(std430, set = 0, binding = kArgsBindCounters) buffer C { uint counters[]; };
// Per entry: groups x, y, z, -.
layout(std430, set = 0, binding = kArgsBindArgs) writeonly buffer A { uvec4 args[]; };
layout(push_constant) uniform P { ArgsPass pc; };

void main() {
  // pc.per_item invocations per queued item (the probe's samples per beam;
  // 0: 1); at most pc.max_groups groups (0: no limit; persistent
  // invocations, no more than kPersistentItems per lane, see types.h).
  uint queued = counters[pc.count_slot];
  if (pc.count_overflow == 1u && queued > pc.capacity) atomicAdd(counters[kCounterOverflow], queued - pc.capacity);
  uint count = min(queued, pc.capacity) * max(pc.per_item, 1u);
  uint groups = (count + kLocalSize1D - 1u) / kLocalSize1D;
  uint per_group = kLocalSize1D * kPersistentItems;
  uint persistent = max(pc.max_groups, (count + per_group - 1u) / per_group);
  args[pc.entry] = uvec4(pc.max_groups > 0u ? min(groups, persistent) : groups, 1u, 1u, 0u);
}
