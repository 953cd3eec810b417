#include "vk/context.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "util/cache.h"

namespace beamcast::vk {

const char* result_name(VkResult r) {
  switch (r) {
#define BC_R(x) \
  case x: return #x;
    BC_R(VK_SUCCESS) BC_R(VK_NOT_READY) BC_R(VK_TIMEOUT) BC_R(VK_INCOMPLETE)
    BC_R(VK_ERROR_OUT_OF_HOST_MEMORY) BC_R(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    BC_R(VK_ERROR_INITIALIZATION_FAILED) BC_R(VK_ERROR_DEVICE_LOST) BC_R(VK_ERROR_MEMORY_MAP_FAILED)
    BC_R(VK_ERROR_LAYER_NOT_PRESENT) BC_R(VK_ERROR_EXTENSION_NOT_PRESENT)
    BC_R(VK_ERROR_FEATURE_NOT_PRESENT) BC_R(VK_ERROR_INCOMPATIBLE_DRIVER)
    BC_R(VK_ERROR_TOO_MANY_OBJECTS) BC_R(VK_ERROR_FORMAT_NOT_SUPPORTED)
#undef BC_R
    default: return "VK_ERROR (unknown code)";
  }
}

void check(VkResult r, const char* call) {
  if (r == VK_SUCCESS) return;
  std::string msg = std::string(call) + " failed: " + result_name(r);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER || r == VK_ERROR_INITIALIZATION_FAILED)
    msg += " (is a Vulkan driver installed? On Debian: apt-get install mesa-vulkan-drivers)";
  throw Error(ErrorKind::Vulkan, msg);
}

static bool env_flag(const char* name) {
  const char* v = std::getenv(name);
  return v && *v && std::strcmp(v, "0") != 0;
}

// --- Instance ---------------------------------------------------------------

VKAPI_ATTR VkBool32 VKAPI_CALL Instance::on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                    VkDebugUtilsMessageTypeFlagsEXT,
                                                    const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                    void* user) {
  auto* self = static_cast<Instance*>(user);
  std::string m = data && data->pMessage ? data->pMessage : "(no message)";
  std::cerr << "vulkan validation: " << m << "\n";
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    std::lock_guard<std::mutex> lock(self->mu_);
    self->messages_.push_back(m);
  }
  return VK_FALSE;
}

Instance::Instance(bool validate, const std::vector<const char*>& extensions) {
  validate = validate || env_flag("BEAMCAST_VALIDATE");
  std::vector<const char*> layers, exts(extensions);
  if (validate) {
    uint32_t n = 0;
    vkEnumerateInstanceLayerProperties(&n, nullptr);
    std::vector<VkLayerProperties> props(n);
    vkEnumerateInstanceLayerProperties(&n, props.data());
    bool found = std::any_of(props.begin(), props.end(), [](const VkLayerProperties& p) {
      return std::strcmp(p.layerName, "VK_LAYER_KHRONOS_validation") == 0;
    });
    if (!found)
      throw Error(ErrorKind::Vulkan,
                  "validation requested but VK_LAYER_KHRONOS_validation is not installed "
                  "(Debian: apt-get install vulkan-validationlayers)");
    layers.push_back("VK_LAYER_KHRONOS_validation");
    exts.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "beamcast";
  app.pEngineName = "beamcast";
  app.apiVersion = VK_API_VERSION_1_2;
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  ci.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = static_cast<uint32_t>(exts.size());
  ci.ppEnabledExtensionNames = exts.data();
  VkDebugUtilsMessengerCreateInfoEXT mi{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  mi.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                   VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  mi.pfnUserCallback = &Instance::on_message;
  mi.pUserData = this;
  if (validate) ci.pNext = &mi;  // also catches messages of vkCreate/DestroyInstance
  check(vkCreateInstance(&ci, nullptr, &instance_), "vkCreateInstance");
  if (validate) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
    if (!create || create(instance_, &mi, nullptr, &messenger_) != VK_SUCCESS) {
      vkDestroyInstance(instance_, nullptr);
      throw Error(ErrorKind::Vulkan, "could not install the validation message callback");
    }
  }
}

Instance::~Instance() {
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  vkDestroyInstance(instance_, nullptr);
}

std::vector<std::string> Instance::messages() const {
  std::lock_guard<std::mutex> lock(mu_);
  return messages_;
}

void Instance::clear_messages() const {
  std::lock_guard<std::mutex> lock(mu_);
  messages_.clear();
}

// --- Device -------------------------------------------------------------------

Device::Device(VkPhysicalDevice pd, uint32_t queue_family, const std::vector<const char*>& extensions) {
  float priority = 1.0f;
  VkDeviceQueueCreateInfo qi{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qi.queueFamilyIndex = queue_family;
  qi.queueCount = 1;
  qi.pQueuePriorities = &priority;
  VkDeviceCreateInfo ci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  ci.queueCreateInfoCount = 1;
  ci.pQueueCreateInfos = &qi;
  ci.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  ci.ppEnabledExtensionNames = extensions.data();
  check(vkCreateDevice(pd, &ci, nullptr, &device_), "vkCreateDevice");
}

Device::~Device() {
  vkDeviceWaitIdle(device_);
  vkDestroyDevice(device_, nullptr);
}

// --- device selection ----------------------------------------------------------

namespace {

const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}
// Preference of the default choice: discrete, integrated, virtual, CPU (lavapipe).
int type_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
  }
}

// The first queue family with compute that also passes opts.queue_filter
// (when set); -1 if none.
int compute_family(VkPhysicalDevice pd, VkInstance inst = VK_NULL_HANDLE, const ContextOptions& opts = {}) {
  uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
  std::vector<VkQueueFamilyProperties> fam(n);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, fam.data());
  for (uint32_t i = 0; i < n; ++i)
    if ((fam[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && (!opts.queue_filter || opts.queue_filter(inst, pd, i)))
      return static_cast<int>(i);
  return -1;
}

// The first of `want` the device does not offer; empty if it offers all.
std::string missing_device_extension(VkPhysicalDevice pd, const std::vector<const char*>& want) {
  if (want.empty()) return {};
  uint32_t n = 0;
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr);
  std::vector<VkExtensionProperties> props(n);
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, props.data());
  for (const char* w : want)
    if (std::none_of(props.begin(), props.end(),
                     [&](const VkExtensionProperties& p) { return std::strcmp(p.extensionName, w) == 0; }))
      return w;
  return {};
}

DeviceInfo describe(VkPhysicalDevice pd, uint32_t index, VkInstance inst = VK_NULL_HANDLE,
                    const ContextOptions& opts = {}) {
  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  VkPhysicalDeviceProperties p{};
  vkGetPhysicalDeviceProperties(pd, &p);
  DeviceInfo d;
  d.index = index;
  d.name = p.deviceName;
  d.type = type_name(p.deviceType);
  d.api_version = std::to_string(VK_API_VERSION_MAJOR(p.apiVersion)) + "." +
                  std::to_string(VK_API_VERSION_MINOR(p.apiVersion)) + "." +
                  std::to_string(VK_API_VERSION_PATCH(p.apiVersion));
  if (p.apiVersion >= VK_API_VERSION_1_2) {
    p2.pNext = &driver;
    vkGetPhysicalDeviceProperties2(pd, &p2);
    d.driver = std::string(driver.driverName) + " " + driver.driverInfo;
  }
  if (p.apiVersion < VK_API_VERSION_1_2) d.why_not = "Vulkan " + d.api_version + " < 1.2";
  else if (compute_family(pd) < 0) d.why_not = "no compute queue";
  else if (std::string ext = missing_device_extension(pd, opts.device_extensions); !ext.empty())
    d.why_not = "no " + ext;
  else if (compute_family(pd, inst, opts) < 0) d.why_not = "no compute queue that can present to the window";
  d.usable = d.why_not.empty();
  return d;
}

std::vector<VkPhysicalDevice> physical_devices(VkInstance inst) {
  uint32_t n = 0;
  check(vkEnumeratePhysicalDevices(inst, &n, nullptr), "vkEnumeratePhysicalDevices");
  std::vector<VkPhysicalDevice> pds(n);
  check(vkEnumeratePhysicalDevices(inst, &n, pds.data()), "vkEnumeratePhysicalDevices");
  return pds;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

const char* kNoDevice =
    "no usable Vulkan device (Vulkan 1.2 with a compute queue) was found; for the software "
    "device install Mesa's lavapipe: apt-get install mesa-vulkan-drivers";

}  // namespace

std::vector<DeviceInfo> Context::list_devices() {
  Instance inst(false);
  std::vector<DeviceInfo> out;
  auto pds = physical_devices(inst.get());
  for (uint32_t i = 0; i < pds.size(); ++i) out.push_back(describe(pds[i], i));
  return out;
}

Context::Context(const ContextOptions& opts)
    : instance_(std::make_unique<Instance>(opts.validate, opts.instance_extensions)) {
  auto pds = physical_devices(instance_->get());
  if (pds.empty()) throw Error(ErrorKind::Vulkan, kNoDevice);
  std::vector<DeviceInfo> infos;
  for (uint32_t i = 0; i < pds.size(); ++i) infos.push_back(describe(pds[i], i, instance_->get(), opts));
  int pick = -1;
  if (!opts.device.empty()) {
    bool numeric = std::all_of(opts.device.begin(), opts.device.end(), ::isdigit);
    for (const DeviceInfo& d : infos)
      if (numeric ? d.index == static_cast<uint32_t>(std::stoul(opts.device))
                  : lower(d.name).find(lower(opts.device)) != std::string::npos) {
        pick = static_cast<int>(d.index);
        break;
      }
    if (pick < 0) {
      std::string names;
      for (const DeviceInfo& d : infos) names += "\n  " + std::to_string(d.index) + ": " + d.name;
      throw Error(ErrorKind::Usage, "no Vulkan device matches '" + opts.device + "'; devices:" + names);
    }
    if (!infos[pick].usable)
      throw Error(ErrorKind::Vulkan, "device '" + infos[pick].name + "' cannot be used: " + infos[pick].why_not);
  } else {
    int best_rank = 99;
    for (const DeviceInfo& d : infos) {
      VkPhysicalDeviceProperties p;
      vkGetPhysicalDeviceProperties(pds[d.index], &p);
      if (d.usable && type_rank(p.deviceType) < best_rank) {
        best_rank = type_rank(p.deviceType);
        pick = static_cast<int>(d.index);
      }
    }
    if (pick < 0) {
      std::string why = kNoDevice;
      for (const DeviceInfo& d : infos) why += "\n  " + d.name + ": " + d.why_not;
      throw Error(ErrorKind::Vulkan, why);
    }
  }
  physical_ = pds[pick];
  info_ = infos[pick];
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(physical_, &props);
  limits_ = props.limits;
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
  queue_family_ = static_cast<uint32_t>(compute_family(physical_, instance_->get(), opts));
  {
    uint32_t n = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physical_, &n, nullptr);
    std::vector<VkQueueFamilyProperties> fam(n);
    vkGetPhysicalDeviceQueueFamilyProperties(physical_, &n, fam.data());
    timestamps_ = fam[queue_family_].timestampValidBits > 0 && limits_.timestampPeriod > 0.0f;
  }
  VkPhysicalDeviceSubgroupProperties sub{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  p2.pNext = &sub;
  vkGetPhysicalDeviceProperties2(physical_, &p2);
  subgroup_size_ = sub.subgroupSize;
  const VkSubgroupFeatureFlags want = VK_SUBGROUP_FEATURE_VOTE_BIT | VK_SUBGROUP_FEATURE_BALLOT_BIT;
  subgroup_ballot_ = (sub.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) && (sub.supportedOperations & want) == want;

  device_ = std::make_unique<Device>(physical_, queue_family_, opts.device_extensions);
  vkGetDeviceQueue(device(), queue_family_, 0, &queue_);

  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = queue_family_;
  VkCommandPool pool;
  check(vkCreateCommandPool(device(), &pci, nullptr, &pool), "vkCreateCommandPool");
  pool_ = CommandPoolHandle(device(), pool);

  // Pipeline cache: start from the last run's data (the driver ignores
  // data from another device or driver version: its header says which). A
  // damaged entry (util/cache.h: lengths and a checksum) starts empty.
  std::string data;
  if (std::string path = cache_path(); !path.empty()) {
    CacheEntry e = read_cache_entry(path, "vulkan pipelines " + info_.name + " " + info_.driver);
    if (e.status == CacheStatus::Hit) data = std::move(e.payload);
  }
  VkPipelineCacheCreateInfo cci{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
  cci.initialDataSize = data.size();
  cci.pInitialData = data.empty() ? nullptr : data.data();
  VkPipelineCache cache;
  if (vkCreatePipelineCache(device(), &cci, nullptr, &cache) != VK_SUCCESS) {
    cci.initialDataSize = 0;  // corrupt cache file: start empty
    cci.pInitialData = nullptr;
    check(vkCreatePipelineCache(device(), &cci, nullptr, &cache), "vkCreatePipelineCache");
  }
  cache_ = PipelineCacheHandle(device(), cache);
}

std::string Context::cache_path() const {
  std::string dir = cache_dir();
  if (dir.empty()) return {};
  uint64_t h = fnv1a(info_.name.data(), info_.name.size(), fnv1a(info_.driver.data(), info_.driver.size()));
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return dir + "/pipelines-" + hex + ".bin";
}

Context::~Context() {
  if (!cache_.get()) return;
  size_t size = 0;
  if (vkGetPipelineCacheData(device(), cache_.get(), &size, nullptr) != VK_SUCCESS || size == 0) return;
  std::vector<char> data(size);
  if (vkGetPipelineCacheData(device(), cache_.get(), &size, data.data()) != VK_SUCCESS) return;
  std::string path = cache_path();
  if (path.empty()) return;
  write_cache_entry(path, "vulkan pipelines " + info_.name + " " + info_.driver, std::string_view(data.data(), size));
}

uint32_t Context::find_memory(uint32_t type_bits, VkMemoryPropertyFlags want) const {
  for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
    if ((type_bits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & want) == want) return i;
  throw Error(ErrorKind::Vulkan, "no Vulkan memory type with the needed properties");
}

void Context::check_validation() const {
  auto m = validation_messages();
  if (m.empty()) return;
  std::string all = "Vulkan validation reported " + std::to_string(m.size()) + " message(s):";
  for (const auto& s : m) all += "\n  " + s;
  throw Error(ErrorKind::Vulkan, all);
}

}  // namespace beamcast::vk
