// Beam casting on successive grids (DESIGN.md §1; the slides' "spatial
// subdivision" and "casting step").
//
// Theory. The first grid casts large beams (tiles of `tile` pixels); each
// either proves its frustum empty (background, done) or finds the nearest
// piece of its frustum that may hold surface. A beam that found a piece is
// split 2x2 for the next grid, and each child searches from the piece's near
// end. Grids halve the beam side down to one sample (a pixel, or a quarter
// pixel with 4 beams per pixel). Regions far from the surface are discarded
// by large beams; only beams near the surface get small (image-space
// adaptation). The last grid's pieces go to the shading pass. Grids of
// beams at most BeamOptions::probe_side samples wide are first probed
// (shaders/beam/probe.comp): a beam whose every sample's centre ray changes
// sign near its start is settled by point evaluation, without being cast
// or split further.
//
// Practice. The whole frame is one command buffer recorded here: no read-back
// between grids. Each grid reads its beams from one half of a ping-pong queue
// and appends its children to the other; a one-invocation pass turns the
// appended count into the next grid's indirect dispatch arguments, clamped to
// the queue's capacity. The capacity is the number of cells of the finest
// grid (sized from the image at run time), which bounds every grid, and each
// cell has one parent, which pushes it once, so no queue is ever full. (A
// push past the capacity, a broken invariant, is not stored; the argument
// pass counts it, and Renderer::render throws rather than return the
// incomplete frame. A fallback in the pushing passes cost 5-10% of the
// casts' time on lavapipe, which runs the code of branches no lane takes.) A
// probed grid reads its queue in the probe, which appends the beams it did
// not settle to a cast queue (a third region of a quarter of the capacity:
// a grid of 2-sample beams has no more; on the last grid the free half),
// and the grid casts that. A fourth region holds shading's pixel queues
// (hits and march, up to a pixel each: twice the capacity bounds both).
// Expensive, long-lived: the pipelines (per formula). Per image size:
// the queue, samples and argument buffers and the descriptor sets. Per frame:
// the frame parameters and the recorded command buffer. Shading writes only
// the hit pixels, each with its coverage in a coverage plane that starts
// the frame as zeros (the host reads the rest as the background, see
// Pixel), in up to four passes: every pixel (queuing the hits from
// the samples), then, indirect and compacted, the hits at the probe's
// roots, those with a cast piece to march from, and the few whose centre
// ray needs the interval search, so each runs on full subgroups and only
// with the code it needs. With one sample per pixel there is no per-pixel
// pass: the probe queues its pixels as it settles them, and the last grid
// writes one march entry per beam at the beam's index (the march skips the
// empty ones), which keeps the grid's order though refills finish beams
// out of it. The
// casts come in four pipelines, with or without the mean-value form, and
// for the last grid or the others (which push children): lavapipe runs
// every branch's code on every lane, so code a grid cannot take still costs.
#include "render/beam.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include "pass/pass_kernel.h"
#include "render/gpu_types.h"

namespace beamcast {

namespace {
constexpr VkDescriptorType kU = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, kS = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
}  // namespace


void BeamScheduler::set_options(const BeamOptions& bo) {
  validate(bo);
  opts_ = bo;
  if (bo.cast_groups >= 0) {
    cast_groups_ = static_cast<uint32_t>(bo.cast_groups);
  } else {
    // lavapipe runs one workgroup per thread at a time, 8 lanes wide. 2
    // groups per thread leave each lane ~40 beams of a 10k-beam grid.
    // Measured at 512^2 on 2 threads, A/B with frames interleaved: against
    // one invocation per beam the casts of Kummer's and Barth's 4-, 2- and
    // 1-pixel grids take 5-15% less time (torus, blobs: level); 2 to 16
    // groups in all are within noise of each other.
    const uint32_t threads = std::max(1u, std::thread::hardware_concurrency());
    cast_groups_ = ctx_.info().type == "CPU" ? 2 * threads : 0;
  }
}

BeamScheduler::BeamScheduler(const vk::Context& ctx, const Expr& e, const ShaderOptions& so, const BeamOptions& bo)
    : ctx_(ctx) {
  set_options(bo);
  // The probe settles a beam by one subgroup ballot over its samples
  // (probe.comp), so it probes beams of at most a subgroup's lanes: side^2
  // <= subgroup size (lavapipe's 8 lanes: 2 samples wide; 32: 4). Without
  // subgroup ballots in compute shaders, no probe.
  probe_limit_ = ctx.subgroup_ballot() ? 1 : 0;
  // A subgroup refills its lanes when at most 5/8 of them still search (the
  // rest idle): measured on lavapipe's 8 lanes at 512^2, refilling at 3, 4,
  // 5, 6 or 7 searching lanes took the 1-px cast of Barth 9.8, 8.9, 8.7,
  // 9.3 and 9.7 ms against 11.2-11.5 without refills (two runs; start and
  // finish run at every refill). Without subgroup ballots, no refills.
  refill_lanes_ = ctx.subgroup_ballot() ? ctx.subgroup_size() * 5 / 8 : 0;
  while (probe_limit_ && 2 * probe_limit_ <= gpu::kMaxProbeSide && 4 * probe_limit_ * probe_limit_ <= ctx.subgroup_size())
    probe_limit_ *= 2;
  auto t0 = std::chrono::steady_clock::now();
  const uint32_t push = sizeof(gpu::BeamPass);
  auto build = [&](const char* pass, std::vector<Evaluator> evs, std::vector<VkDescriptorType> bindings,
                   const char* name, const ShaderOptions& opts) {
    PassKernel k = build_pass_kernel(ctx, e, pass, evs, opts, std::move(bindings), name, push);
    from_cache_ = from_cache_ && k.spirv_from_cache;
    return std::move(k.kernel);
  };
  // The casts' enclosure (cast.comp's BC_CAST_FORM): a polynomial's affine
  // form, intersected with the natural extension, on every grid; else the
  // mean-value form on the narrow beams' grids and the natural extension on
  // the others.
  affine_ = so.affine && affine_supported(e);
  for (int mv = 0; mv < 2; ++mv)
    for (int last = 0; last < 2; ++last) {
      if (affine_ && mv == 0) continue;  // not used
      const int form = affine_ ? 2 : mv;
      ShaderOptions cso = so;
      cso.defines.emplace_back("BC_CAST_FORM", std::to_string(form));
      cso.defines.emplace_back("BC_CAST_LAST", std::to_string(last));
      cso.defines.emplace_back("BC_CAST_REFILL", ctx.subgroup_ballot() ? "1" : "0");
      std::vector<Evaluator> evs = {Evaluator::Interval};
      if (form == 1) evs.insert(evs.end(), {Evaluator::IntervalGradient, Evaluator::PointBound});
      if (form == 2) evs.push_back(Evaluator::Affine);
      cast_[mv][last] = build("beam/cast.comp", evs, {kU, kS, kS, kS, kS, kS}, "cast", cso);
    }
  args_kernel_ = build("beam/args.comp", {}, {kS, kS}, "args", so);
  // Built only where it runs: its subgroup ballots need the device's support.
  // Per mode: queuing the samples it settles for shading (one sample per
  // pixel) or writing them to the samples buffer (probe.comp).
  if (probe_limit_ > 0)
    for (int hits_queue = 0; hits_queue < 2; ++hits_queue) {
      ShaderOptions pso = so;
      pso.defines.emplace_back("BC_PROBE_HITS_QUEUE", std::to_string(hits_queue));
      probe_[hits_queue] = build("beam/probe.comp", {Evaluator::Point, Evaluator::Gradient}, {kU, kS, kS, kS, kS, kS},
                                 "probe", pso);
    }
  // Shading (shaders/beam/shade.comp): every pixel (queuing from the
  // samples; not run with one sample per pixel), the hits at
  // the probe's roots, the march, the interval search (confirmed by the
  // mean-value form along the ray). The hits pass is built per samples
  // per pixel side (1 or 2: straight-line code, 1.4-2.2x as fast as loops
  // over the samples; see shade.comp), the others for any.
  struct ShadeBuild {
    int pass, spp;
    std::unique_ptr<vk::Kernel>* kernel;
    const char* name;
  };
  const ShadeBuild shade_builds[] = {{0, 2, &shade_pixels_, "shade"},
                                     {3, 1, &shade_hits_[0], "shade hits"},
                                     {3, 2, &shade_hits_[1], "shade hits"},
                                     {1, 0, &shade_march_, "shade march"},
                                     {2, 0, &shade_search_, "shade search"},
                                     {5, 1, &shade_search_refill_, "shade search"}};
  for (const ShadeBuild& b : shade_builds) {
    if (b.pass == 5 && !ctx.subgroup_ballot()) continue;  // its refills need subgroup ballots
    ShaderOptions sso = so;
    sso.defines.emplace_back("BC_SHADE_PASS", std::to_string(b.pass));
    sso.defines.emplace_back("BC_SHADE_SPP", std::to_string(b.spp));
    const bool search = b.pass == 2 || b.pass == 5;
    sso.defines.emplace_back("BC_RAY_MEAN_VALUE", search ? "1" : "0");
    std::vector<Evaluator> evs = {Evaluator::Interval, Evaluator::Point, Evaluator::Gradient};
    // The search's enclosure along the ray (shaders/common/ray_search.glsl):
    // a polynomial's affine form in the ray's depth, else the natural
    // extension and the mean-value form.
    const bool affine = search && affine_;
    if (affine) evs.push_back(Evaluator::Affine);
    else if (search) evs.insert(evs.end(), {Evaluator::IntervalGradient, Evaluator::PointBound});
    sso.defines.emplace_back("BC_RAY_AFFINE", affine ? "1" : "0");
    sso.defines.emplace_back("BC_AF_DIM", "1");
    *b.kernel = build("beam/shade.comp", evs, {kU, kS, kS, kS, kS, kS, kS, kS}, b.name, sso);
  }
  // Per grid, then per probed grid's cast queue.
  args_ = std::make_unique<vk::Buffer>(ctx, 2 * gpu::kMaxBeamLevels * sizeof(glm::uvec4),
                                       VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT);
  compile_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

BeamScheduler::~BeamScheduler() = default;

void BeamScheduler::record(vk::Recorder& rec, const vk::Buffer& params, const vk::Buffer& pixels,
                           const vk::Buffer& counters, uint32_t width, uint32_t height, uint32_t spp,
                           bool work_map) {
  const uint32_t ws = width * spp, hs = height * spp;  // the sample grid
  const uint32_t tile = opts_.tile * spp;              // first-grid beam side, in samples
  uint32_t levels = 1;
  while ((tile >> (levels - 1)) > 1) ++levels;
  if (levels >= gpu::kShadeSlot) throw Error(ErrorKind::Usage, "beam tile too large");
  const uint32_t tiles_x = (ws + tile - 1) / tile, tiles_y = (hs + tile - 1) / tile;
  const uint32_t capacity = ws * hs;  // cells of the finest grid: bounds every grid

  // Per image size: the queue (two halves, the cast queue, shading's pixel
  // queues) and one piece per sample. Cast queues of probed grids 2 or more
  // samples wide: at most one beam per 2x2 samples.
  const uint32_t cast_capacity = ((ws + 1) / 2) * ((hs + 1) / 2);
  if (!queue_ || capacity != capacity_) {
    VkDeviceSize qbytes = (4ull * capacity + cast_capacity) * sizeof(glm::uvec2);
    if (qbytes > ctx_.limits().maxStorageBufferRange)
      throw Error(ErrorKind::Usage, "image too large for this device's storage buffers (" +
                                        std::to_string(qbytes >> 20) + " MiB beam queue)");
    queue_ = std::make_unique<vk::Buffer>(ctx_, qbytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    samples_ = std::make_unique<vk::Buffer>(ctx_, capacity * sizeof(glm::vec2), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    capacity_ = capacity;
    cast_capacity_ = cast_capacity;
    bound_params_ = nullptr;
  }
  // The work map's layout: grid l's cells (ceil(ws / side) x ceil(hs / side)),
  // then shading's two per-pixel slices. Without a work map the shaders never
  // touch the buffer, but a descriptor needs one: a 16-byte stand-in.
  std::vector<uint32_t> offsets;
  uint64_t cells = 0;
  for (uint32_t l = 0; l < levels; ++l) {
    uint32_t side = tile >> l;
    offsets.push_back(static_cast<uint32_t>(cells));
    cells += static_cast<uint64_t>((ws + side - 1) / side) * ((hs + side - 1) / side);
  }
  offsets.push_back(static_cast<uint32_t>(cells));  // the probe's cells: one per sample
  cells += static_cast<uint64_t>(ws) * hs;
  offsets.push_back(static_cast<uint32_t>(cells));  // shading's: two per pixel
  cells += 2ull * width * height;
  VkDeviceSize wbytes = work_map ? cells * sizeof(uint32_t) : 16;
  if (wbytes > ctx_.limits().maxStorageBufferRange)
    throw Error(ErrorKind::Usage, "image too large for a work map on this device");
  // The coverage plane: a float per pixel (see covered()).
  const VkDeviceSize cbytes = static_cast<VkDeviceSize>(width) * height * sizeof(float);
  if (!covered_ || covered_->size() != cbytes) {
    covered_ = std::make_unique<vk::Buffer>(ctx_, cbytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    bound_params_ = nullptr;
  }
  if (!work_ || work_->size() != wbytes) {
    work_ = std::make_unique<vk::Buffer>(ctx_, wbytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    bound_params_ = nullptr;
  }
  work_offsets_ = offsets;
  work_recorded_ = work_map;
  width_ = width;
  height_ = height;
  spp_ = spp;
  tile_samples_ = tile;
  if (bound_params_ != &params || bound_pixels_ != &pixels || bound_counters_ != &counters) {
    // The last binding is the frame parameters again, as a storage buffer
    // (the camera's fields, see FrameParams in shaders/common/types.h).
    for (auto& by_last : cast_)
      for (auto& k : by_last)
        if (k) k->bind({&params, queue_.get(), &counters, samples_.get(), work_.get(), &params});
    args_kernel_->bind({&counters, args_.get()});
    for (auto& k : probe_)
      if (k) k->bind({&params, queue_.get(), &counters, samples_.get(), work_.get(), &params});
    for (vk::Kernel* k : {shade_pixels_.get(), shade_hits_[0].get(), shade_hits_[1].get(), shade_march_.get(),
                          shade_search_.get(), shade_search_refill_.get()})
      if (k) k->bind({&params, &pixels, &counters, samples_.get(), queue_.get(), work_.get(), &params, covered_.get()});
    bound_params_ = &params;
    bound_pixels_ = &pixels;
    bound_counters_ = &counters;
  }
  levels_ = levels;
  tiles_ = tiles_x * tiles_y;
  // Shading's pixel queues: hits at `shading`, march width * height further.
  // With one sample per pixel (work.w != 0) the passes that settle a sample
  // queue its pixel themselves, so no shading pass reads every pixel's
  // sample (on lavapipe, reading them took most of a per-pixel pass's
  // time): the probe its roots to the hits queue, and the last grid one
  // march entry per beam it casts, at the beam's index (cast.comp's
  // finish_beam). Each sample is settled once and the queues hold every
  // pixel, so they are never full. With more samples, shading's pass 0
  // queues the pixels from every pixel's samples.
  const uint32_t shading = 2 * capacity + cast_capacity_, pixel_count = width * height;
  const uint32_t queue_at_source = spp == 1 ? shading : 0u;

  constexpr uint32_t kNoPiece = 0xbf800000u;  // -1.0f: "no piece found" in the samples buffer
  // With one sample per pixel every sample a pass reads was written in this
  // frame (the march and search passes read those of the pixels the last
  // grid queued, which wrote them), so only the per-pixel pass of more
  // samples, which reads them all, needs them cleared (0.2-0.5 ms at 512^2).
  if (spp > 1) rec.fill(*samples_, kNoPiece, "clear samples");
  // Shading writes only the hit pixels, each with its coverage in the
  // coverage plane; the plane's other cells stay zero, and the host reads
  // those pixels as the background (covered()). Measured at 512^2, 1 bpp:
  // the plane's fill takes 0.1 ms, the pixel buffer's took 0.9-1.1, and a pass
  // writing the background to every pixel 3.5; the same frames bit for bit.
  rec.fill(*covered_, 0, "clear coverage");
  if (work_map) rec.fill(*work_, 0, "clear work map");  // cells of beams never cast stay 0
  // Grids of beams up to probe_side samples wide (never the first grid) are
  // probed before they are cast: the probe reads the grid's queue, settles
  // the beams whose every sample's centre ray finds a root, and appends the
  // rest to a cast queue (a third region, or on the last grid the free half),
  // which the grid then casts. Args entries past kMaxBeamLevels are the cast
  // queues' (each entry written once per frame: no write-after-read).
  const uint32_t probe_max = std::min(opts_.probe_side, probe_limit_);
  auto probed = [&](uint32_t l) { return l > 0 && l < levels && (tile >> l) <= probe_max; };
  probe_from_ = levels;
  for (uint32_t l = levels; l-- > 1;)
    if (probed(l)) probe_from_ = l;
  // count_overflow: the pass counts the entries past `cap` (args.comp); one
  // pass per counter does.
  auto args_pass = [&](uint32_t from_slot, uint32_t to_entry, uint32_t per_beam, uint32_t cap, uint32_t max_groups,
                       bool count_overflow = true) {
    gpu::BeamPass ap{};
    ap.level.x = count_overflow ? 1u : 0u;
    ap.grid.x = max_groups;
    ap.grid.w = cap;
    ap.slots = glm::uvec4(0, from_slot, to_entry, per_beam);
    rec.dispatch(*args_kernel_, {1, 1, 1}, &ap, "args");
  };
  const std::string unit = spp > 1 ? " samples" : " px";
  for (uint32_t l = 0; l < levels; ++l) {
    const uint32_t side = tile >> l;
    const bool last = l + 1 == levels;
    const uint32_t in = (l % 2) * capacity, out = ((l + 1) % 2) * capacity;
    gpu::BeamPass bp{};
    bp.level = glm::uvec4(l, side, l == 0 ? 1u : 0u, 0u);
    // Grids the probe ran on hold the beams it could not settle, whose
    // searches differ most in length: there a subgroup refills its idle
    // lanes with new beams once only refill_lanes are still searching
    // (cast.comp). Elsewhere lanes wait for the subgroup's longest search.
    if (probed(l)) bp.level.w = refill_lanes_;
    bp.queue = glm::uvec4(in, out, capacity, tiles_x);
    bp.grid = glm::uvec4(tiles_, ws, hs, capacity);
    bp.work = glm::uvec4(work_map ? 1u : 0u, offsets[l], (ws + side - 1) / side, queue_at_source);
    bp.slots = glm::uvec4(gpu::kCounterQueue + l, 0, 0, 0);
    VkDeviceSize args_at = l * sizeof(glm::uvec4);
    if (probed(l)) {
      // The cast queue: the free half on the last grid (no children), else
      // the third region, which holds a 2-sample grid's every beam.
      const uint32_t cast_at = last ? out : 2 * capacity, cast_cap = last ? capacity : cast_capacity_;
      gpu::BeamPass pp = bp;
      pp.queue = glm::uvec4(in, cast_at, cast_cap, tiles_x);
      pp.work = glm::uvec4(work_map ? 1u : 0u, offsets[levels], ws, queue_at_source);
      pp.slots.y = gpu::kCounterProbeCast + l;
      rec.dispatch_indirect(*probe_[spp == 1 ? 1 : 0], *args_, args_at, &pp, "probe " + std::to_string(side) + unit);
      args_pass(gpu::kCounterProbeCast + l, gpu::kMaxBeamLevels + l, 0, cast_cap, cast_groups_);
      bp.queue.x = cast_at;
      bp.grid.w = cast_cap;
      bp.slots.x = gpu::kCounterProbeCast + l;
      args_at = (gpu::kMaxBeamLevels + l) * sizeof(glm::uvec4);
    }
    std::string label = "cast " + std::to_string(side) + unit;
    const vk::Kernel& k = *cast_[affine_ || side <= opts_.mean_value_max_side * spp ? 1 : 0][last ? 1 : 0];
    const uint32_t first_threads =
        cast_groups_ ? std::min(tiles_, std::max(cast_groups_ * gpu::kLocalSize1D,
                                                 (tiles_ + gpu::kPersistentItems - 1) / gpu::kPersistentItems))
                     : tiles_;
    if (l == 0) rec.dispatch(k, {first_threads, 1, 1}, &bp, label);
    else rec.dispatch_indirect(k, *args_, args_at, &bp, label);
    // The next grid's arguments: one invocation per beam, or per sample of
    // a beam where that grid is probed first.
    const uint32_t next = side / 2;
    if (!last)
      args_pass(gpu::kCounterQueue + l + 1, l + 1, probed(l + 1) ? next * next : 0u, capacity,
                probed(l + 1) ? 0u : cast_groups_);
  }
  // Shading: with more than one sample per pixel, every pixel (queuing the
  // hits at the probe's roots and the pixels to march); the hits; the
  // march, which queues the pixels to search (at capacity, free since the
  // last grid). Each count becomes the next pass's indirect arguments.
  gpu::BeamPass sp{};
  sp.level = glm::uvec4(0, 1, 0, 1);
  sp.queue = glm::uvec4(0, shading + pixel_count, capacity, shading);
  sp.grid.w = capacity;
  sp.work = glm::uvec4(work_map ? 1u : 0u, offsets[levels + 1], width, 0);
  sp.slots = glm::uvec4(0, gpu::kCounterQueue + gpu::kMarchSlot, gpu::kCounterQueue + gpu::kShadeSlot, 0);
  if (spp > 1) rec.dispatch(*shade_pixels_, {width, height, 1}, &sp, "shade");
  args_pass(gpu::kCounterQueue + gpu::kShadeSlot, gpu::kShadeSlot, 0, capacity, 0);
  sp.queue = glm::uvec4(shading, 0, capacity, 0);
  sp.slots = glm::uvec4(gpu::kCounterQueue + gpu::kShadeSlot, 0, 0, 0);
  rec.dispatch_indirect(*shade_hits_[spp == 1 ? 0 : 1], *args_, gpu::kShadeSlot * sizeof(glm::uvec4), &sp,
                        "shade hits");
  // With one sample per pixel the last grid wrote the march queue, one entry
  // per beam it cast (cast.comp's finish_beam): its count is that grid's.
  const uint32_t last_level = levels - 1;
  const uint32_t march_slot = spp > 1 ? gpu::kCounterQueue + gpu::kMarchSlot
                              : probed(last_level) ? gpu::kCounterProbeCast + last_level
                                                   : gpu::kCounterQueue + last_level;
  // (With one sample per pixel the last grid's argument pass counted its slot.)
  args_pass(march_slot, gpu::kMarchSlot, 0, capacity, 0, spp > 1);
  sp.queue = glm::uvec4(shading + pixel_count, capacity, capacity, 0);
  sp.slots = glm::uvec4(march_slot, gpu::kCounterQueue + gpu::kSearchSlot, 0, 0);
  rec.dispatch_indirect(*shade_march_, *args_, gpu::kMarchSlot * sizeof(glm::uvec4), &sp, "shade march");
  // With one sample per pixel (and subgroup ballots) the search pass runs in
  // persistent invocations that refill (shade.comp's pass 5), as the casts.
  const bool refill_search = spp == 1 && shade_search_refill_;
  args_pass(gpu::kCounterQueue + gpu::kSearchSlot, gpu::kSearchSlot, 0, capacity, refill_search ? cast_groups_ : 0);
  sp.queue = glm::uvec4(capacity, 0, 0, 0);  // the last pass defers nothing
  sp.slots = glm::uvec4(gpu::kCounterQueue + gpu::kSearchSlot, 0, 0, 0);
  if (refill_search) sp.level.w = refill_lanes_;
  rec.dispatch_indirect(refill_search ? *shade_search_refill_ : *shade_search_, *args_, gpu::kSearchSlot * sizeof(glm::uvec4),
                        &sp, "shade search");
}

std::vector<uint64_t> BeamScheduler::beams_per_level(const uint32_t* counters) const {
  // A probed grid casts only the beams the probe did not settle.
  std::vector<uint64_t> out{tiles_};
  for (uint32_t l = 1; l < levels_; ++l)
    out.push_back(counters[(l >= probe_from_ ? gpu::kCounterProbeCast : gpu::kCounterQueue) + l]);
  return out;
}

uint64_t BeamScheduler::probe_resolved(const uint32_t* counters) const {
  // With one sample per pixel the probe counts none: every sample it
  // settles goes to shading's hits queue, which nothing else fills.
  return counters[spp_ == 1 ? gpu::kCounterQueue + gpu::kShadeSlot : gpu::kCounterProbeResolved];
}

std::vector<uint64_t> BeamScheduler::evals_per_level(const uint32_t* counters) const {
  std::vector<uint64_t> out;
  for (uint32_t l = 0; l < levels_; ++l) out.push_back(counters[gpu::kCounterLevelEvals + l]);
  return out;
}

BeamScheduler::WorkMap BeamScheduler::work_map() const {
  if (!work_recorded_) throw Error(ErrorKind::Internal, "work_map: the last frame was recorded without one");
  const uint32_t* w = work_->as<uint32_t>();
  const uint32_t ws = width_ * spp_, hs = height_ * spp_;
  const size_t n = static_cast<size_t>(width_) * height_;
  WorkMap m{std::vector<float>(n, 0.0f), std::vector<float>(n, 0.0f)};
  // Spread each beam's count evenly over the pixels it covers (clipped to the
  // image: edge beams are smaller), then add shading's per-pixel counts.
  for (uint32_t l = 0; l < levels_; ++l) {
    const uint32_t side = tile_samples_ >> l, row = (ws + side - 1) / side;
    for (uint32_t cy = 0; cy * side < hs; ++cy)
      for (uint32_t cx = 0; cx * side < ws; ++cx) {
        uint32_t v = w[work_offsets_[l] + cy * row + cx];
        if (v == 0) continue;
        uint32_t x1 = std::min(ws, (cx + 1) * side), y1 = std::min(hs, (cy + 1) * side);
        float per_sample = static_cast<float>(v) / static_cast<float>((x1 - cx * side) * (y1 - cy * side));
        for (uint32_t y = cy * side; y < y1; ++y)
          for (uint32_t x = cx * side; x < x1; ++x) m.interval[(y / spp_) * width_ + x / spp_] += per_sample;
      }
  }
  // The probe's point evaluations, per sample.
  for (uint32_t y = 0; y < hs; ++y)
    for (uint32_t x = 0; x < ws; ++x)
      m.point[(y / spp_) * width_ + x / spp_] += static_cast<float>(w[work_offsets_[levels_] + y * ws + x]);
  const uint32_t shading = work_offsets_[levels_ + 1];
  for (size_t i = 0; i < n; ++i) {
    m.interval[i] += static_cast<float>(w[shading + i]);
    m.point[i] += static_cast<float>(w[shading + n + i]);
  }
  return m;
}

const float* BeamScheduler::covered() const {
  if (!covered_) throw Error(ErrorKind::Internal, "covered: no frame recorded");
  return covered_->as<float>();
}

uint64_t BeamScheduler::memory_bytes() const {
  return (queue_ ? queue_->size() + samples_->size() : 0) + (covered_ ? covered_->size() : 0) + args_->size() +
         (work_ ? work_->size() : 0);
}

}  // namespace beamcast
