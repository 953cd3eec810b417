// The beam caster's shading passes on the host (shaders/beam/shade_*.comp):
// every pixel (with more than one sample per pixel), then, indirect and
// compacted, the hits at the probe's roots, those with a cast piece to
// march from, and the few whose centre ray needs the interval search, so
// each runs on full subgroups and only with the code it needs. Each queue's
// count becomes the next pass's indirect arguments.
#include "render/beam.h"

namespace beamcast {

void BeamScheduler::record_shading(vk::Recorder& rec) const {
  const FrameSize& f = frame_;
  const gpu::QueueLayout& q = queues_;
  const uint32_t work_map = work_recorded_ ? 1u : 0u, work_offset = work_offsets_[f.levels + 1];
  const uint32_t hits_slot = gpu::kCounterQueue + gpu::kHitsSlot, search_slot = gpu::kCounterQueue + gpu::kSearchSlot;
  auto args = [&](uint32_t count_slot, uint32_t entry, uint32_t max_groups, bool count_overflow) {
    gpu::ArgsPass ap{};
    ap.count_slot = count_slot;
    ap.capacity = q.pixel_capacity;
    ap.entry = entry;
    ap.max_groups = max_groups;
    ap.count_overflow = count_overflow ? 1u : 0u;
    record_args(rec, ap);
  };
  auto args_at = [](uint32_t entry) { return static_cast<VkDeviceSize>(entry) * sizeof(glm::uvec4); };
  // With one sample per pixel the probe queued its roots' pixels to the
  // hits queue and the last grid wrote the march queue (one entry per beam
  // it cast, cast.comp's finish_beam), so the march's count is that grid's;
  // with more, the pixel pass queues both from every pixel's samples.
  const uint32_t last = f.levels - 1;
  const uint32_t march_slot = f.spp > 1     ? gpu::kCounterQueue + gpu::kMarchSlot
                              : probed(last) ? gpu::kCounterProbeCast + last
                                             : gpu::kCounterQueue + last;
  if (f.spp > 1) {
    gpu::ShadePixelsPass pp{};
    pp.work_map = work_map;
    pp.work_offset = work_offset;
    pp.hits_queue = q.hits_queue;
    pp.hits_slot = hits_slot;
    pp.march_queue = q.march_queue;
    pp.march_slot = march_slot;
    pp.capacity = q.pixel_capacity;
    rec.dispatch(*shade_pixels_, {f.width, f.height, 1}, &pp, "shade");
  }
  args(hits_slot, gpu::kHitsSlot, 0, true);
  gpu::ShadeHitsPass hp{};
  hp.work_map = work_map;
  hp.work_offset = work_offset;
  hp.in_queue = q.hits_queue;
  hp.in_capacity = q.pixel_capacity;
  hp.count_slot = hits_slot;
  rec.dispatch_indirect(*shade_hits_.at(f.spp), *args_, args_at(gpu::kHitsSlot), &hp, "shade hits");
  // (With one sample per pixel the last grid's argument pass counted its slot.)
  args(march_slot, gpu::kMarchSlot, 0, f.spp > 1);
  gpu::ShadeMarchPass mp{};
  mp.work_map = work_map;
  mp.work_offset = work_offset;
  mp.in_queue = q.march_queue;
  mp.in_capacity = q.pixel_capacity;
  mp.count_slot = march_slot;
  mp.search_queue = q.search_queue;
  mp.search_capacity = q.pixel_capacity;
  mp.search_slot = search_slot;
  rec.dispatch_indirect(*shade_march_, *args_, args_at(gpu::kMarchSlot), &mp, "shade march");
  // With one sample per pixel (and subgroup ballots) the search runs in
  // persistent invocations that refill, as the casts do.
  const bool refill = f.spp == 1 && shade_search_refill_;
  args(search_slot, gpu::kSearchSlot, refill ? cast_groups_ : 0, true);
  gpu::ShadeSearchPass sp{};
  sp.work_map = work_map;
  sp.work_offset = work_offset;
  sp.in_queue = q.search_queue;
  sp.in_capacity = q.pixel_capacity;
  sp.count_slot = search_slot;
  sp.refill_lanes = refill ? refill_lanes_ : 0u;
  rec.dispatch_indirect(refill ? *shade_search_refill_ : *shade_search_, *args_, args_at(gpu::kSearchSlot), &sp,
                        "shade search");
  if (!refill) return;
  // The pixels the refilling search left unwritten when a subgroup's loop
  // allowance ran out (shade_search_refill.comp), one per invocation over
  // the same queue, from their start: their outcome is then their own.
  // (An args entry no probed grid uses: no grid reaches the search slot's
  // level.)
  const uint32_t retry_entry = gpu::kMaxBeamLevels + gpu::kSearchSlot;
  args(search_slot, retry_entry, 0, false);
  gpu::ShadeSearchPass rp = sp;
  rp.refill_lanes = 0u;
  rp.skip_written = 1u;
  rec.dispatch_indirect(*shade_search_, *args_, args_at(retry_entry), &rp, "shade search retry");
}

}  // namespace beamcast
