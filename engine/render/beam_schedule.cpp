// The beam caster's frame on the host: the buffers and the queue's regions
// per image size, then the grids of one frame, recorded into one command
// buffer (see beam.cpp for the method).
//
// The queue's capacity is the number of cells of the finest grid (sized
// from the image at run time), which bounds every grid, and each cell has
// one parent, which pushes it once, so no queue is ever full. (A push past
// the capacity, a broken invariant, is not stored; the argument pass counts
// it, and Renderer::render throws rather than return the incomplete frame.
// A fallback in the pushing passes would cost every lane on lavapipe,
// which runs the code of branches no lane takes.) A probed grid reads its
// queue in the probe, which appends the beams it did not settle to a cast
// queue, and the grid casts that.
#include <algorithm>

#include "render/beam.h"

namespace beamcast {

void BeamScheduler::prepare(const FrameSize& f, bool work_map) {
  // The queue's regions (gpu::QueueLayout): two halves, the cast queue (at
  // most one beam per 2x2 samples: a grid of 2-sample beams has no more),
  // shading's pixel queues.
  const uint32_t capacity = f.ws * f.hs;
  gpu::QueueLayout q{};
  q.half_capacity = capacity;
  q.halves[0] = 0;
  q.halves[1] = capacity;
  q.cast_queue = 2 * capacity;
  q.cast_capacity = ((f.ws + 1) / 2) * ((f.hs + 1) / 2);
  q.hits_queue = q.cast_queue + q.cast_capacity;
  q.pixel_capacity = f.width * f.height;
  q.march_queue = q.hits_queue + q.pixel_capacity;
  q.search_queue = q.halves[1];
  // The pixel queues take at most two halves' worth.
  const VkDeviceSize qbytes = (4ull * capacity + q.cast_capacity) * sizeof(glm::uvec2);
  if (qbytes > ctx_.limits().maxStorageBufferRange)
    throw Error(ErrorKind::Usage, "image too large for this device's storage buffers (" +
                                      std::to_string(qbytes >> 20) + " MiB beam queue)");
  q.entries = static_cast<uint32_t>(qbytes / sizeof(glm::uvec2));
  if (!queue_ || capacity != queues_.half_capacity) {
    queue_ = std::make_unique<vk::Buffer>(ctx_, qbytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    samples_ = std::make_unique<vk::Buffer>(ctx_, capacity * sizeof(glm::vec2), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    bound_params_ = nullptr;
  }
  queues_ = q;
  frame_ = f;
  // Without a work map the shaders never touch the buffer, but a descriptor
  // needs one: a 16-byte stand-in.
  const uint64_t cells = lay_out_work_map();
  VkDeviceSize wbytes = work_map ? cells * sizeof(uint32_t) : 16;
  if (wbytes > ctx_.limits().maxStorageBufferRange)
    throw Error(ErrorKind::Usage, "image too large for a work map on this device");
  // The coverage plane: a float per pixel (see covered()).
  const VkDeviceSize cbytes = static_cast<VkDeviceSize>(f.width) * f.height * sizeof(float);
  if (!covered_ || covered_->size() != cbytes) {
    covered_ = std::make_unique<vk::Buffer>(ctx_, cbytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    bound_params_ = nullptr;
  }
  if (!work_ || work_->size() != wbytes) {
    work_ = std::make_unique<vk::Buffer>(ctx_, wbytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    bound_params_ = nullptr;
  }
  work_recorded_ = work_map;
}

void BeamScheduler::bind(const vk::Buffer& params, const vk::Buffer& pixels, const vk::Buffer& counters) {
  if (bound_params_ == &params && bound_pixels_ == &pixels && bound_counters_ == &counters) return;
  std::vector<const vk::Buffer*> b(gpu::kBeamBindings);
  b[gpu::kBeamBindParams] = &params;
  b[gpu::kBeamBindPixels] = &pixels;
  b[gpu::kBeamBindCounters] = &counters;
  b[gpu::kBeamBindSamples] = samples_.get();
  b[gpu::kBeamBindQueue] = queue_.get();
  b[gpu::kBeamBindWork] = work_.get();
  b[gpu::kBeamBindCamera] = &params;  // the camera's fields, as a storage buffer (FrameParams)
  b[gpu::kBeamBindCoverage] = covered_.get();
  for (auto& [variant, k] : cast_) k->bind(b);
  for (auto& [variant, k] : probe_) k->bind(b);
  for (auto& [spp, k] : shade_hits_) k->bind(b);
  for (vk::Kernel* k : {shade_pixels_.get(), shade_march_.get(), shade_search_.get(), shade_search_refill_.get()})
    if (k) k->bind(b);
  std::vector<const vk::Buffer*> a(gpu::kArgsBindings);
  a[gpu::kArgsBindCounters] = &counters;
  a[gpu::kArgsBindArgs] = args_.get();
  args_kernel_->bind(a);
  for (auto& [variant, k] : cast_) k->bind_params(param_buffer_->buffer());
  for (auto& [variant, k] : probe_) k->bind_params(param_buffer_->buffer());
  for (auto& [spp, k] : shade_hits_) k->bind_params(param_buffer_->buffer());
  for (vk::Kernel* k : {shade_pixels_.get(), shade_march_.get(), shade_search_.get(), shade_search_refill_.get(),
                        args_kernel_.get()})
    if (k) k->bind_params(param_buffer_->buffer());
  bound_params_ = &params;
  bound_pixels_ = &pixels;
  bound_counters_ = &counters;
}

bool BeamScheduler::probed(uint32_t l) const {
  // Grids of beams up to probe_side samples wide, never the first.
  return l > 0 && l < frame_.levels && (frame_.tile >> l) <= std::min(opts_.probe_side, probe_limit_);
}

void BeamScheduler::record_args(vk::Recorder& rec, const gpu::ArgsPass& ap) const {
  rec.dispatch(*args_kernel_, {1, 1, 1}, &ap, "args");
}

void BeamScheduler::record(vk::Recorder& rec, const vk::Buffer& params, const vk::Buffer& pixels,
                           const vk::Buffer& counters, uint32_t width, uint32_t height, uint32_t spp,
                           bool work_map) {
  FrameSize f;
  f.width = width;
  f.height = height;
  f.spp = spp;
  f.ws = width * spp;
  f.hs = height * spp;
  f.tile = opts_.tile * spp;
  f.levels = 1;
  while ((f.tile >> (f.levels - 1)) > 1) ++f.levels;
  if (f.levels >= gpu::kHitsSlot) throw Error(ErrorKind::Usage, "beam tile too large");
  f.tiles_x = (f.ws + f.tile - 1) / f.tile;
  f.tiles = f.tiles_x * ((f.hs + f.tile - 1) / f.tile);
  require(spp);
  prepare(f, work_map);
  bind(params, pixels, counters);

  constexpr uint32_t kNoPiece = 0xbf800000u;  // -1.0f: "no piece found" in the samples buffer
  // With one sample per pixel every sample a pass reads was written in this
  // frame (the march and search passes read those of the pixels the last
  // grid queued, which wrote them), so only the per-pixel pass of more
  // samples, which reads them all, needs them cleared.
  if (spp > 1) rec.fill(*samples_, kNoPiece, "clear samples");
  // Shading writes only the hit pixels, each with its coverage in the
  // coverage plane; the plane's other cells stay zero, and the host reads
  // those pixels as the background (covered()): cheaper than clearing the
  // pixel buffer.
  rec.fill(*covered_, 0, "clear coverage");
  if (work_map) rec.fill(*work_, 0, "clear work map");  // cells of beams never cast stay 0
  probe_from_ = f.levels;
  for (uint32_t l = f.levels; l-- > 1;)
    if (probed(l)) probe_from_ = l;
  for (uint32_t l = 0; l < f.levels; ++l) record_grid(rec, l);
  record_shading(rec);
}

void BeamScheduler::record_grid(vk::Recorder& rec, uint32_t l) const {
  const FrameSize& f = frame_;
  const gpu::QueueLayout& q = queues_;
  const uint32_t side = f.tile >> l;
  const bool last = l + 1 == f.levels;
  const std::string unit = f.spp > 1 ? " samples" : " px";
  gpu::CastPass cp{};
  cp.level = l;
  cp.side = side;
  cp.first_grid = l == 0 ? 1u : 0u;
  cp.in_queue = q.halves[l % 2];
  cp.in_capacity = q.half_capacity;
  cp.count_slot = gpu::kCounterQueue + l;
  cp.out_queue = q.halves[(l + 1) % 2];
  cp.out_capacity = q.half_capacity;
  cp.tiles_per_row = f.tiles_x;
  cp.tile_count = f.tiles;
  cp.grid_size = glm::uvec2(f.ws, f.hs);
  cp.work_map = work_recorded_ ? 1u : 0u;
  cp.work_offset = work_offsets_[l];
  cp.work_row = (f.ws + side - 1) / side;
  // With one sample per pixel the last grid writes shading's march queue
  // itself, one entry per beam (so no shading pass reads every pixel's
  // sample); with more, shading's pixel pass queues the pixels.
  cp.march_queue = f.spp == 1 ? q.march_queue : 0u;
  VkDeviceSize args_at = l * sizeof(glm::uvec4);
  if (probed(l)) {
    // The probe reads the grid's queue, settles the beams whose every
    // sample's centre ray finds a root, and appends the rest to the cast
    // queue: the free half on the last grid (no children), else the third
    // region. Args entries past kMaxBeamLevels are the cast queues' (each
    // entry written once per frame: no write-after-read).
    gpu::ProbePass pp{};
    pp.side = side;
    pp.in_queue = cp.in_queue;
    pp.in_capacity = cp.in_capacity;
    pp.count_slot = cp.count_slot;
    pp.grid_size = cp.grid_size;
    pp.cast_queue = last ? cp.out_queue : q.cast_queue;
    pp.cast_capacity = last ? q.half_capacity : q.cast_capacity;
    pp.cast_slot = gpu::kCounterProbeCast + l;
    pp.work_map = cp.work_map;
    pp.work_offset = work_offsets_[f.levels];
    pp.hits_queue = f.spp == 1 ? q.hits_queue : 0u;
    const ProbeOutput out = f.spp == 1 ? ProbeOutput::HitsQueue : ProbeOutput::Samples;
    rec.dispatch_indirect(*probe_.at(out), *args_, args_at, &pp, "probe " + std::to_string(side) + unit);
    gpu::ArgsPass ap{};
    ap.count_slot = pp.cast_slot;
    ap.capacity = pp.cast_capacity;
    ap.entry = gpu::kMaxBeamLevels + l;
    ap.max_groups = cast_groups_;
    ap.count_overflow = 1;
    record_args(rec, ap);
    // The grid casts what the probe left, the searches that differ most in
    // length: there a subgroup refills its idle lanes with new beams once
    // only refill_lanes are still searching (cast.comp). Elsewhere lanes
    // wait for the subgroup's longest search.
    cp.in_queue = pp.cast_queue;
    cp.in_capacity = pp.cast_capacity;
    cp.count_slot = pp.cast_slot;
    cp.refill_lanes = refill_lanes_;
    args_at = ap.entry * sizeof(glm::uvec4);
  }
  const std::string label = "cast " + std::to_string(side) + unit;
  cp.last_grid = last ? 1u : 0u;
  const vk::Kernel& k = cast_kernel(side);
  if (l == 0) {
    // Persistent invocations (BeamOptions::cast_groups), at most
    // kPersistentItems beams per lane.
    const uint32_t threads =
        cast_groups_ ? std::min(f.tiles, std::max(cast_groups_ * gpu::kLocalSize1D,
                                                  (f.tiles + gpu::kPersistentItems - 1) / gpu::kPersistentItems))
                     : f.tiles;
    rec.dispatch(k, {threads, 1, 1}, &cp, label);
  } else {
    rec.dispatch_indirect(k, *args_, args_at, &cp, label);
  }
  if (last) return;
  // The next grid's arguments: one invocation per beam, or per sample of a
  // beam where that grid is probed first.
  const uint32_t next = side / 2;
  gpu::ArgsPass ap{};
  ap.count_slot = gpu::kCounterQueue + l + 1;
  ap.capacity = q.half_capacity;
  ap.entry = l + 1;
  ap.per_item = probed(l + 1) ? next * next : 0u;
  ap.max_groups = probed(l + 1) ? 0u : cast_groups_;
  ap.count_overflow = 1;
  record_args(rec, ap);
}

}  // namespace beamcast
