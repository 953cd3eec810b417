// Thin RAII for Vulkan handles: each handle has exactly one owner, which is
// move-only and destroys it once. In a class, member order fixes destruction
// order (members are destroyed in reverse), so declare parents first.
#pragma once
#include <vulkan/vulkan.h>

#include <string>
#include <utility>

#include "util/error.h"

namespace beamcast::vk {

// Throws Error(Vulkan) naming the call and the result code.
void check(VkResult r, const char* call);
const char* result_name(VkResult r);

// A device-level handle destroyed by Destroy(device, handle, allocator).
template <class H, void (*Destroy)(VkDevice, H, const VkAllocationCallbacks*)>
class Owned {
 public:
  Owned() = default;
  Owned(VkDevice d, H h) : dev_(d), h_(h) {}
  Owned(Owned&& o) noexcept : dev_(o.dev_), h_(std::exchange(o.h_, VK_NULL_HANDLE)) {}
  Owned& operator=(Owned&& o) noexcept {
    if (this != &o) {
      reset();
      dev_ = o.dev_;
      h_ = std::exchange(o.h_, VK_NULL_HANDLE);
    }
    return *this;
  }
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;
  ~Owned() { reset(); }
  void reset() {
    if (h_ != VK_NULL_HANDLE) Destroy(dev_, h_, nullptr);
    h_ = VK_NULL_HANDLE;
  }
  H get() const { return h_; }

 private:
  VkDevice dev_ = VK_NULL_HANDLE;
  H h_ = VK_NULL_HANDLE;
};

using BufferHandle = Owned<VkBuffer, vkDestroyBuffer>;
using MemoryHandle = Owned<VkDeviceMemory, vkFreeMemory>;
using ShaderModuleHandle = Owned<VkShaderModule, vkDestroyShaderModule>;
using PipelineHandle = Owned<VkPipeline, vkDestroyPipeline>;
using PipelineLayoutHandle = Owned<VkPipelineLayout, vkDestroyPipelineLayout>;
using SetLayoutHandle = Owned<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout>;
using DescriptorPoolHandle = Owned<VkDescriptorPool, vkDestroyDescriptorPool>;
using CommandPoolHandle = Owned<VkCommandPool, vkDestroyCommandPool>;
using FenceHandle = Owned<VkFence, vkDestroyFence>;
using QueryPoolHandle = Owned<VkQueryPool, vkDestroyQueryPool>;
using PipelineCacheHandle = Owned<VkPipelineCache, vkDestroyPipelineCache>;

}  // namespace beamcast::vk
