#include "vk/compute.h"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <exception>
#include <thread>

namespace beamcast::vk {

// --- Buffer -------------------------------------------------------------------

Buffer::Buffer(const Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage) : size_(size) {
  VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bi.size = size;
  bi.usage = usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT;
  bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer b;
  check(vkCreateBuffer(ctx.device(), &bi, nullptr, &b), "vkCreateBuffer");
  BufferHandle buffer(ctx.device(), b);
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(ctx.device(), b, &req);
  const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  uint32_t type;
  try {
    type = ctx.find_memory(req.memoryTypeBits, host | VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  } catch (const Error&) {
    type = ctx.find_memory(req.memoryTypeBits, host);
  }
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = type;
  VkDeviceMemory m;
  check(vkAllocateMemory(ctx.device(), &ai, nullptr, &m), "vkAllocateMemory");
  memory_ = MemoryHandle(ctx.device(), m);
  check(vkBindBufferMemory(ctx.device(), b, m, 0), "vkBindBufferMemory");
  check(vkMapMemory(ctx.device(), m, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
  // Touched once here, on the host: where the memory is the host's (a CPU
  // device) its pages are otherwise faulted in by the first pass that
  // writes them, inside the first frame's device time.
  if (ctx.info().type == "CPU") std::memset(mapped_, 0, static_cast<size_t>(size));
  buffer_ = std::move(buffer);
}

Buffer::~Buffer() = default;  // unmapped implicitly when the memory is freed

// --- Kernel -------------------------------------------------------------------

namespace {
// The LocalSize execution mode of a SPIR-V compute module.
std::array<uint32_t, 3> local_size_of(const std::vector<uint32_t>& spv) {
  constexpr uint32_t kOpExecutionMode = 16, kLocalSize = 17;
  for (size_t i = 5; i < spv.size();) {
    uint32_t words = spv[i] >> 16, op = spv[i] & 0xffffu;
    if (words == 0) break;
    if (op == kOpExecutionMode && words >= 6 && spv[i + 2] == kLocalSize) return {spv[i + 3], spv[i + 4], spv[i + 5]};
    i += words;
  }
  return {1, 1, 1};
}
}  // namespace

Kernel::Kernel(const Context& ctx, const std::vector<uint32_t>& spirv, std::vector<VkDescriptorType> bindings,
               std::string name, uint32_t push_bytes, bool param_set)
    : device_(ctx.device()),
      name_(std::move(name)),
      push_bytes_(push_bytes),
      types_(std::move(bindings)),
      local_(local_size_of(spirv)) {
  std::vector<VkDescriptorSetLayoutBinding> lb;
  for (uint32_t i = 0; i < types_.size(); ++i)
    lb.push_back({i, types_[i], 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
  VkDescriptorSetLayoutCreateInfo sli{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  sli.bindingCount = static_cast<uint32_t>(lb.size());
  sli.pBindings = lb.data();
  VkDescriptorSetLayout sl;
  check(vkCreateDescriptorSetLayout(device_, &sli, nullptr, &sl), "vkCreateDescriptorSetLayout");
  set_layout_ = SetLayoutHandle(device_, sl);
  VkDescriptorSetLayout layouts[2] = {sl, VK_NULL_HANDLE};
  if (param_set) {  // set 1: the parameter buffer alone
    VkDescriptorSetLayoutBinding pb{0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo pli1{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    pli1.bindingCount = 1;
    pli1.pBindings = &pb;
    check(vkCreateDescriptorSetLayout(device_, &pli1, nullptr, &layouts[1]), "vkCreateDescriptorSetLayout");
    param_layout_ = SetLayoutHandle(device_, layouts[1]);
  }

  VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pli.setLayoutCount = param_set ? 2 : 1;
  pli.pSetLayouts = layouts;
  VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes};
  if (push_bytes > 0) {
    pli.pushConstantRangeCount = 1;
    pli.pPushConstantRanges = &range;
  }
  VkPipelineLayout pl;
  check(vkCreatePipelineLayout(device_, &pli, nullptr, &pl), "vkCreatePipelineLayout");
  layout_ = PipelineLayoutHandle(device_, pl);

  VkShaderModuleCreateInfo smi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  smi.codeSize = spirv.size() * 4;
  smi.pCode = spirv.data();
  VkShaderModule sm;
  check(vkCreateShaderModule(device_, &smi, nullptr, &sm), "vkCreateShaderModule");
  ShaderModuleHandle module(device_, sm);  // only needed while the pipeline is made

  VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  ci.stage.module = sm;
  ci.stage.pName = "main";
  ci.layout = pl;
  VkPipeline p;
  check(vkCreateComputePipelines(device_, ctx.pipeline_cache(), 1, &ci, nullptr, &p), "vkCreateComputePipelines");
  pipeline_ = PipelineHandle(device_, p);

  std::vector<VkDescriptorPoolSize> sizes;
  for (VkDescriptorType t : types_) sizes.push_back({t, 1});
  if (param_set) sizes.push_back({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1});
  VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  dpi.maxSets = param_set ? 2 : 1;
  dpi.poolSizeCount = static_cast<uint32_t>(sizes.size());
  dpi.pPoolSizes = sizes.data();
  VkDescriptorPool dp;
  check(vkCreateDescriptorPool(device_, &dpi, nullptr, &dp), "vkCreateDescriptorPool");
  pool_ = DescriptorPoolHandle(device_, dp);
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = dp;
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &sl;
  check(vkAllocateDescriptorSets(device_, &ai, &set_), "vkAllocateDescriptorSets");
  if (param_set) {
    ai.pSetLayouts = &layouts[1];
    check(vkAllocateDescriptorSets(device_, &ai, &param_set_), "vkAllocateDescriptorSets");
  }
}

void Kernel::bind_params(const Buffer& params) {
  if (param_set_ == VK_NULL_HANDLE) throw Error(ErrorKind::Internal, name_ + ": no parameter set");
  VkDescriptorBufferInfo info{params.get(), 0, VK_WHOLE_SIZE};
  VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  w.dstSet = param_set_;
  w.dstBinding = 0;
  w.descriptorCount = 1;
  w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  w.pBufferInfo = &info;
  vkUpdateDescriptorSets(device_, 1, &w, 0, nullptr);
  params_bound_ = true;
}

void Kernel::bind(const std::vector<const Buffer*>& buffers) {
  if (buffers.size() != types_.size())
    throw Error(ErrorKind::Internal, name_ + ": " + std::to_string(buffers.size()) + " buffers for " +
                                         std::to_string(types_.size()) + " bindings");
  std::vector<VkDescriptorBufferInfo> infos(buffers.size());
  std::vector<VkWriteDescriptorSet> writes(buffers.size());
  for (uint32_t i = 0; i < buffers.size(); ++i) {
    infos[i] = {buffers[i]->get(), 0, VK_WHOLE_SIZE};
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set_;
    writes[i].dstBinding = i;
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = types_[i];
    writes[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(device_, static_cast<uint32_t>(writes.size()), writes.data(), 0, nullptr);
}

// --- batches of kernels ---------------------------------------------------------

namespace {
// The cores this process may run on (taskset, a container's CPU set), which
// std::thread::hardware_concurrency does not see.
unsigned usable_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}
}  // namespace

void run_parallel(size_t n, const std::function<void(size_t)>& body, unsigned threads) {
  if (threads == 0) threads = usable_cores();
  const size_t workers = std::min<size_t>(threads, n);
  std::vector<std::exception_ptr> errors(n);
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i; (i = next++) < n;) {
      try {
        body(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < workers; ++t) pool.emplace_back(work);
  work();  // this thread is one of the workers
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

// --- Recorder -----------------------------------------------------------------

Recorder::Recorder(const Context& ctx) : ctx_(ctx) {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = ctx.command_pool();
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  check(vkAllocateCommandBuffers(ctx.device(), &ai, &cmd_), "vkAllocateCommandBuffers");
  if (ctx.has_timestamps()) {
    VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = 2 * kMaxPasses;
    VkQueryPool q;
    check(vkCreateQueryPool(ctx.device(), &qi, nullptr, &q), "vkCreateQueryPool");
    queries_ = QueryPoolHandle(ctx.device(), q);
  }
  VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence f;
  check(vkCreateFence(ctx.device(), &fi, nullptr, &f), "vkCreateFence");
  fence_ = FenceHandle(ctx.device(), f);
}

Recorder::~Recorder() {
  vkFreeCommandBuffers(ctx_.device(), ctx_.command_pool(), 1, &cmd_);
}

void Recorder::begin() {
  if (recording_) return;
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  check(vkBeginCommandBuffer(cmd_, &bi), "vkBeginCommandBuffer");
  if (queries_.get()) vkCmdResetQueryPool(cmd_, queries_.get(), 0, 2 * kMaxPasses);
  names_.clear();
  recording_ = true;
}

void Recorder::barrier() {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_HOST_READ_BIT |
                     VK_ACCESS_INDIRECT_COMMAND_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_HOST_BIT |
                           VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT,
                       0, 1, &mb, 0, nullptr, 0, nullptr);
}

void Recorder::fill(const Buffer& b, uint32_t value, const std::string& label) {
  uint32_t q = begin_pass(label);
  vkCmdFillBuffer(cmd_, b.get(), 0, VK_WHOLE_SIZE, value);
  end_pass(q);
}

uint32_t Recorder::begin_pass(const std::string& name) {
  begin();
  if (names_.size() >= kMaxPasses) throw Error(ErrorKind::Internal, "too many passes in one submission");
  uint32_t q = static_cast<uint32_t>(names_.size());
  names_.push_back(name);
  if (queries_.get()) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_.get(), 2 * q);
  return q;
}

void Recorder::end_pass(uint32_t q) {
  if (queries_.get()) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_.get(), 2 * q + 1);
  barrier();
}

void Recorder::bind(const Kernel& k, const void* push) {
  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, k.pipeline());
  VkDescriptorSet sets[2] = {k.set(), k.param_set()};
  const bool params = sets[1] != VK_NULL_HANDLE;
  if (params && !k.params_bound()) throw Error(ErrorKind::Internal, k.name() + ": the parameter buffer is not bound");
  vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, k.layout(), 0, params ? 2 : 1, sets, 0, nullptr);
  if ((push != nullptr) != (k.push_bytes() > 0))
    throw Error(ErrorKind::Internal, k.name() + ": push constants given " + (push ? "but not declared" : "are missing"));
  if (push) vkCmdPushConstants(cmd_, k.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, k.push_bytes(), push);
}

void Recorder::dispatch(const Kernel& k, std::array<uint32_t, 3> threads, const void* push, const std::string& label) {
  uint32_t q = begin_pass(label.empty() ? k.name() : label);
  bind(k, push);
  auto local = k.local_size();
  std::array<uint32_t, 3> groups;
  for (int i = 0; i < 3; ++i) {
    groups[i] = (threads[i] + local[i] - 1) / local[i];
    if (groups[i] > ctx_.limits().maxComputeWorkGroupCount[i])
      throw Error(ErrorKind::Internal, k.name() + ": " + std::to_string(groups[i]) +
                                           " workgroups exceed the device limit in dimension " + std::to_string(i));
  }
  if (groups[0] && groups[1] && groups[2]) vkCmdDispatch(cmd_, groups[0], groups[1], groups[2]);
  end_pass(q);
}

void Recorder::dispatch_indirect(const Kernel& k, const Buffer& args, VkDeviceSize offset, const void* push,
                                 const std::string& label) {
  uint32_t q = begin_pass(label.empty() ? k.name() : label);
  bind(k, push);
  vkCmdDispatchIndirect(cmd_, args.get(), offset);
  end_pass(q);
}

std::vector<PassTime> Recorder::submit_and_wait() {
  begin();
  recording_ = false;
  check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer");
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  VkFence f = fence_.get();
  check(vkResetFences(ctx_.device(), 1, &f), "vkResetFences");
  check(vkQueueSubmit(ctx_.queue(), 1, &si, f), "vkQueueSubmit");
  check(vkWaitForFences(ctx_.device(), 1, &f, VK_TRUE, UINT64_MAX), "vkWaitForFences");
  std::vector<PassTime> out;
  total_ms_ = 0.0;
  if (queries_.get() && !names_.empty()) {
    std::vector<uint64_t> ts(2 * names_.size());
    check(vkGetQueryPoolResults(ctx_.device(), queries_.get(), 0, static_cast<uint32_t>(ts.size()),
                                ts.size() * sizeof(uint64_t), ts.data(), sizeof(uint64_t),
                                VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults");
    double ns = ctx_.limits().timestampPeriod;
    for (size_t i = 0; i < names_.size(); ++i)
      out.push_back({names_[i], static_cast<double>(ts[2 * i + 1] - ts[2 * i]) * ns * 1e-6});
    total_ms_ = static_cast<double>(ts.back() - ts.front()) * ns * 1e-6;
  } else {
    for (const auto& n : names_) out.push_back({n, 0.0});
  }
  check(vkResetCommandBuffer(cmd_, 0), "vkResetCommandBuffer");
  ctx_.check_validation();
  return out;
}

}  // namespace beamcast::vk
