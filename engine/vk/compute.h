// Compute building blocks over a Context: host-visible buffers, kernels
// (pipeline + descriptor set from SPIR-V) and a recorder that brackets every
// dispatch with timestamps (niagara-style: dispatch takes thread counts and
// derives group counts from the local size read back from the SPIR-V).
#pragma once
#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vk/context.h"

namespace beamcast::vk {

// A buffer in host-visible, coherent memory, mapped for its whole life.
// (Device-local host-visible memory is preferred where the device has it.)
class Buffer {
 public:
  Buffer(const Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage);
  ~Buffer();
  Buffer(Buffer&&) noexcept = default;
  Buffer& operator=(Buffer&&) noexcept = default;
  VkBuffer get() const { return buffer_.get(); }
  VkDeviceSize size() const { return size_; }
  void* data() const { return mapped_; }
  template <class T>
  T* as() const { return static_cast<T*>(mapped_); }

 private:
  VkDeviceSize size_ = 0;
  MemoryHandle memory_;  // declared before buffer_: the buffer is destroyed first
  BufferHandle buffer_;
  void* mapped_ = nullptr;
};

// A compute pipeline whose bindings 0..n-1 of set 0 have the given types.
class Kernel {
 public:
  // `push_bytes`: size of the push-constant block (0: none). `param_set`:
  // set 1 holds one storage buffer (the formula's parameter buffer,
  // shaders/common/types.h kParamSet), bound with bind_params.
  Kernel(const Context& ctx, const std::vector<uint32_t>& spirv, std::vector<VkDescriptorType> bindings,
         std::string name, uint32_t push_bytes = 0, bool param_set = false);
  // Points binding i at buffers[i] (whole range).
  void bind(const std::vector<const Buffer*>& buffers);
  // Points set 1 at the parameter buffer (whole range).
  void bind_params(const Buffer& params);
  VkDescriptorSet param_set() const { return param_set_; }
  bool params_bound() const { return params_bound_; }
  const std::string& name() const { return name_; }
  std::array<uint32_t, 3> local_size() const { return local_; }
  VkPipeline pipeline() const { return pipeline_.get(); }
  VkPipelineLayout layout() const { return layout_.get(); }
  VkDescriptorSet set() const { return set_; }
  uint32_t push_bytes() const { return push_bytes_; }

 private:
  VkDevice device_;
  std::string name_;
  uint32_t push_bytes_ = 0;
  std::vector<VkDescriptorType> types_;
  std::array<uint32_t, 3> local_{1, 1, 1};
  SetLayoutHandle set_layout_, param_layout_;
  PipelineLayoutHandle layout_;
  PipelineHandle pipeline_;
  DescriptorPoolHandle pool_;
  VkDescriptorSet set_ = VK_NULL_HANDLE;        // freed with pool_
  VkDescriptorSet param_set_ = VK_NULL_HANDLE;  // likewise; none without a parameter set
  bool params_bound_ = false;
};

// Runs body(0) .. body(n-1) on up to `threads` threads (0: one per core),
// each index once; rethrows the first exception (by index) after all ran.
void run_parallel(size_t n, const std::function<void(size_t)>& body, unsigned threads = 0);

struct PassTime {
  std::string name;
  double device_ms = 0.0;
};

// Records one command buffer, submits it and waits.
class Recorder {
 public:
  // Up to 64 timed passes per submission: a frame of the ray or beam method
  // uses fewer than 20.
  static constexpr uint32_t kMaxPasses = 64;
  explicit Recorder(const Context& ctx);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // vkCmdFillBuffer, then a barrier; timed as a pass like a dispatch, so
  // the frame's device time holds it.
  void fill(const Buffer& b, uint32_t value, const std::string& label = "fill");
  // Dispatches enough groups to cover `threads` invocations, timed, then a
  // barrier so the next pass and the host see the results.
  void dispatch(const Kernel& k, std::array<uint32_t, 3> threads, const void* push = nullptr,
                const std::string& label = {});
  // Dispatches the group counts the device wrote at `offset` of `args`
  // (VkDispatchIndirectCommand), timed, then a barrier.
  void dispatch_indirect(const Kernel& k, const Buffer& args, VkDeviceSize offset, const void* push = nullptr,
                         const std::string& label = {});
  // Submits, waits, reads the timestamps; throws on failure or validation messages.
  std::vector<PassTime> submit_and_wait();
  // Device time from the first to the last timestamp of the submission.
  double total_device_ms() const { return total_ms_; }

 private:
  void barrier();
  void bind(const Kernel& k, const void* push);
  uint32_t begin_pass(const std::string& name);
  void end_pass(uint32_t q);
  const Context& ctx_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  QueryPoolHandle queries_;
  FenceHandle fence_;
  std::vector<std::string> names_;
  double total_ms_ = 0.0;
  bool recording_ = false;
  void begin();
};

}  // namespace beamcast::vk
