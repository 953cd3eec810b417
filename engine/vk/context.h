// The Vulkan compute context: a headless instance (validation layers on with
// ContextOptions::validate or BEAMCAST_VALIDATE=1), one physical device chosen
// by name or index (default: discrete GPU, then integrated, virtual, CPU),
// one compute queue, a command pool and an on-disk pipeline cache.
// A front end that presents (the viewer) adds instance and device extensions
// and asks for a queue family that can also present; by default none are
// added and the context stays headless.
#pragma once
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "vk/handle.h"

namespace beamcast::vk {

struct DeviceInfo {
  uint32_t index = 0;
  std::string name, type, driver, api_version;
  bool usable = false;   // Vulkan 1.2 and a compute queue
  std::string why_not;   // when not usable
};

struct ContextOptions {
  bool validate = false;  // also on when BEAMCAST_VALIDATE=1
  std::string device;     // name (substring, case-insensitive) or index; empty: best
  // Presentation (all empty for the headless engine): extra instance
  // extensions (e.g. glfwGetRequiredInstanceExtensions), extra device
  // extensions (VK_KHR_swapchain), and a test the chosen queue family must
  // pass besides compute (e.g. glfwGetPhysicalDevicePresentationSupport).
  // A device with no family passing it is not usable.
  std::vector<const char*> instance_extensions;
  std::vector<const char*> device_extensions;
  std::function<bool(VkInstance, VkPhysicalDevice, uint32_t family)> queue_filter;
};

// Owns the VkInstance (and the debug messenger).
class Instance {
 public:
  explicit Instance(bool validate, const std::vector<const char*>& extensions = {});
  ~Instance();
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;
  VkInstance get() const { return instance_; }
  bool validating() const { return messenger_ != VK_NULL_HANDLE; }
  std::vector<std::string> messages() const;
  void clear_messages() const;

 private:
  static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT,
                                                   VkDebugUtilsMessageTypeFlagsEXT,
                                                   const VkDebugUtilsMessengerCallbackDataEXT*, void*);
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  mutable std::mutex mu_;
  mutable std::vector<std::string> messages_;
};

// Owns the VkDevice.
class Device {
 public:
  Device(VkPhysicalDevice pd, uint32_t queue_family, const std::vector<const char*>& extensions = {});
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;
  VkDevice get() const { return device_; }

 private:
  VkDevice device_ = VK_NULL_HANDLE;
};

class Context {
 public:
  explicit Context(const ContextOptions& opts = {});
  ~Context();  // saves the pipeline cache

  // Every device the loader sees (for `beamcast devices`).
  static std::vector<DeviceInfo> list_devices();

  VkInstance instance() const { return instance_->get(); }
  VkDevice device() const { return device_->get(); }
  VkPhysicalDevice physical() const { return physical_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  VkCommandPool command_pool() const { return pool_.get(); }
  VkPipelineCache pipeline_cache() const { return cache_.get(); }
  const DeviceInfo& info() const { return info_; }
  const VkPhysicalDeviceLimits& limits() const { return limits_; }
  bool has_timestamps() const { return timestamps_; }
  uint32_t subgroup_size() const { return subgroup_size_; }
  // Compute shaders may use subgroup votes and ballots (GL_KHR_shader_subgroup_vote, _ballot).
  bool subgroup_ballot() const { return subgroup_ballot_; }

  // A memory type with `want` among `type_bits`; throws if none.
  uint32_t find_memory(uint32_t type_bits, VkMemoryPropertyFlags want) const;

  // Validation messages so far; check_validation throws if there are any.
  std::vector<std::string> validation_messages() const { return instance_->messages(); }
  bool validating() const { return instance_->validating(); }
  void check_validation() const;
  // Forgets the messages so far (a batch's next scene reports only its own).
  void clear_validation() const { instance_->clear_messages(); }

 private:
  std::string cache_path() const;
  // Declaration order = construction order; destruction runs backwards.
  std::unique_ptr<Instance> instance_;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  DeviceInfo info_;
  VkPhysicalDeviceLimits limits_{};
  VkPhysicalDeviceMemoryProperties memory_{};
  uint32_t queue_family_ = 0;
  bool timestamps_ = false;
  uint32_t subgroup_size_ = 1;
  bool subgroup_ballot_ = false;
  std::unique_ptr<Device> device_;
  VkQueue queue_ = VK_NULL_HANDLE;
  CommandPoolHandle pool_;
  PipelineCacheHandle cache_;
};

}  // namespace beamcast::vk
