#include "vk/context.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <unistd.h>

#include "vk/vk_check.h"

namespace whitted::vk {

const char* resultName(VkResult r) {
  switch (r) {
#define WHITTED_CASE(x) \
  case x: return #x;
    WHITTED_CASE(VK_SUCCESS)
    WHITTED_CASE(VK_NOT_READY)
    WHITTED_CASE(VK_TIMEOUT)
    WHITTED_CASE(VK_INCOMPLETE)
    WHITTED_CASE(VK_SUBOPTIMAL_KHR)
    WHITTED_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    WHITTED_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    WHITTED_CASE(VK_ERROR_INITIALIZATION_FAILED)
    WHITTED_CASE(VK_ERROR_DEVICE_LOST)
    WHITTED_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    WHITTED_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    WHITTED_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    WHITTED_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    WHITTED_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    WHITTED_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    WHITTED_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    WHITTED_CASE(VK_ERROR_SURFACE_LOST_KHR)
    WHITTED_CASE(VK_ERROR_NATIVE_WINDOW_IN_USE_KHR)
    WHITTED_CASE(VK_ERROR_OUT_OF_DATE_KHR)
    WHITTED_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
#undef WHITTED_CASE
    default: return "VK_ERROR_(unknown)";
  }
}

void throwVkError(const char* call, VkResult r, const char* file, int line) {
  const char* base = std::strrchr(file, '/');
  throw VulkanError(std::string(call) + " failed with " + resultName(r) + " (" + (base ? base + 1 : file) +
                        ":" + std::to_string(line) + ")",
                    r);
}

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

VKAPI_ATTR VkBool32 VKAPI_CALL onValidationMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                   void* user) {
  auto* ctx = static_cast<Context*>(user);
  if (severity < VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) return VK_FALSE;
  ctx->validationMessages.fetch_add(1);
  std::string text = data && data->pMessage ? data->pMessage : "(no message)";
  if (ctx->printValidationMessages) std::fprintf(stderr, "vulkan validation: %s\n", text.c_str());
  std::lock_guard<std::mutex> lock(ctx->messageMutex);
  if (ctx->messages.size() < 64) ctx->messages.push_back(std::move(text));
  return VK_FALSE;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool hasDeviceExtension(VkPhysicalDevice pd, const char* name) {
  uint32_t n = 0;
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr);
  std::vector<VkExtensionProperties> props(n);
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, props.data());
  return std::any_of(props.begin(), props.end(),
                     [&](const VkExtensionProperties& p) { return std::strcmp(p.extensionName, name) == 0; });
}

int computeQueueFamily(VkPhysicalDevice pd) {
  uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
  std::vector<VkQueueFamilyProperties> families(n);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, families.data());
  // Prefer a family with graphics too: the viewer presents from the same queue.
  for (uint32_t i = 0; i < n; ++i)
    if ((families[i].queueFlags & (VK_QUEUE_COMPUTE_BIT | VK_QUEUE_GRAPHICS_BIT)) ==
        (VK_QUEUE_COMPUTE_BIT | VK_QUEUE_GRAPHICS_BIT))
      return static_cast<int>(i);
  for (uint32_t i = 0; i < n; ++i)
    if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) return static_cast<int>(i);
  return -1;
}

Result<VkPhysicalDevice> pickDevice(VkInstance instance, const std::string& selector) {
  uint32_t n = 0;
  vkEnumeratePhysicalDevices(instance, &n, nullptr);
  std::vector<VkPhysicalDevice> devices(n);
  vkEnumeratePhysicalDevices(instance, &n, devices.data());
  if (devices.empty()) return Error{"no Vulkan device found (is mesa-vulkan-drivers installed?)"};
  std::vector<VkPhysicalDevice> usable;
  std::string names;
  for (VkPhysicalDevice pd : devices) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(pd, &p);
    names += std::string(names.empty() ? "" : ", ") + p.deviceName;
    if (p.apiVersion >= VK_API_VERSION_1_3 && computeQueueFamily(pd) >= 0) usable.push_back(pd);
  }
  if (usable.empty()) return Error{"no Vulkan 1.3 device with a compute queue among: " + names};
  if (selector.empty()) {
    for (VkPhysicalDevice pd : usable) {
      VkPhysicalDeviceProperties p;
      vkGetPhysicalDeviceProperties(pd, &p);
      if (p.deviceType == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU) return pd;
    }
    return usable.front();
  }
  bool numeric =
      std::all_of(selector.begin(), selector.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  if (numeric) {
    size_t index = std::strtoul(selector.c_str(), nullptr, 10);
    if (index < usable.size()) return usable[index];
    return Error{"device index " + selector + " out of range (" + std::to_string(usable.size()) +
                 " usable: " + names + ")"};
  }
  for (VkPhysicalDevice pd : usable) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(pd, &p);
    if (lower(p.deviceName).find(lower(selector)) != std::string::npos) return pd;
  }
  return Error{"no Vulkan device matches '" + selector + "' (devices: " + names + ")"};
}

}  // namespace

bool validationLayerAvailable() {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  return std::any_of(layers.begin(), layers.end(), [](const VkLayerProperties& l) {
    return std::strcmp(l.layerName, kValidationLayer) == 0;
  });
}

int Context::findMemoryType(uint32_t typeBits, VkMemoryPropertyFlags required,
                            VkMemoryPropertyFlags preferred) const {
  int fallback = -1;
  for (uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    if (!(typeBits & (1u << i))) continue;
    VkMemoryPropertyFlags f = memory.memoryTypes[i].propertyFlags;
    if ((f & required) != required) continue;
    if ((f & preferred) == preferred) return static_cast<int>(i);
    if (fallback < 0) fallback = static_cast<int>(i);
  }
  return fallback;
}

namespace {

// Where the pipeline cache of a device lives ("" = no cache).
std::string pipelineCacheFile(const VkPhysicalDeviceProperties& p) {
  if (const char* v = std::getenv("WHITTED_PIPELINE_CACHE")) return std::string(v) == "off" ? "" : v;
  std::filesystem::path dir;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) dir = x;
  else if (const char* h = std::getenv("HOME"); h && *h) dir = std::filesystem::path(h) / ".cache";
  else return "";
  char uuid[2 * VK_UUID_SIZE + 1];
  for (uint32_t i = 0; i < VK_UUID_SIZE; ++i) std::snprintf(uuid + 2 * i, 3, "%02x", p.pipelineCacheUUID[i]);
  return (dir / "whitted" / ("pipelines-" + std::string(uuid) + ".bin")).string();
}

// Whether cache data was written for this device and driver (VkPipelineCacheHeaderVersionOne).
bool cacheHeaderMatches(const std::vector<char>& data, const VkPhysicalDeviceProperties& p) {
  if (data.size() < 16 + VK_UUID_SIZE) return false;
  uint32_t words[4];
  std::memcpy(words, data.data(), sizeof words);
  return words[0] >= 16 + VK_UUID_SIZE && words[1] == VK_PIPELINE_CACHE_HEADER_VERSION_ONE &&
         words[2] == p.vendorID && words[3] == p.deviceID &&
         std::memcmp(data.data() + 16, p.pipelineCacheUUID, VK_UUID_SIZE) == 0;
}

void createPipelineCache(Context& ctx) {
  ctx.pipelineCachePath = pipelineCacheFile(ctx.properties);
  std::vector<char> data;
  if (!ctx.pipelineCachePath.empty()) {
    std::ifstream f(ctx.pipelineCachePath, std::ios::binary);
    if (f) data.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    if (!cacheHeaderMatches(data, ctx.properties)) data.clear();
  }
  VkPipelineCacheCreateInfo ci{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
  ci.initialDataSize = data.size();
  ci.pInitialData = data.empty() ? nullptr : data.data();
  if (vkCreatePipelineCache(ctx.device, &ci, nullptr, &ctx.pipelineCache) != VK_SUCCESS) {
    ctx.pipelineCache = VK_NULL_HANDLE;  // a cache is an optimisation: go on without one
  }
}

// Writes the cache's data beside its path and renames it into place; failures are ignored
// (the next process compiles again).
void savePipelineCache(Context& ctx) {
  if (!ctx.pipelineCache || ctx.pipelineCachePath.empty()) return;
  size_t size = 0;
  if (vkGetPipelineCacheData(ctx.device, ctx.pipelineCache, &size, nullptr) != VK_SUCCESS || size == 0)
    return;
  std::vector<char> data(size);
  if (vkGetPipelineCacheData(ctx.device, ctx.pipelineCache, &size, data.data()) != VK_SUCCESS) return;
  std::error_code ec;
  std::filesystem::path path(ctx.pipelineCachePath);
  std::filesystem::create_directories(path.parent_path(), ec);
  std::string tmp = ctx.pipelineCachePath + ".tmp" + std::to_string(static_cast<long>(getpid()));
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return;
    f.write(data.data(), static_cast<std::streamsize>(size));
    if (!f) {
      f.close();
      std::filesystem::remove(tmp, ec);
      return;
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) std::filesystem::remove(tmp, ec);
}

}  // namespace

Context::~Context() {
  if (device) vkDeviceWaitIdle(device);
  commandPool.reset();
  if (pipelineCache) {
    savePipelineCache(*this);
    vkDestroyPipelineCache(device, pipelineCache, nullptr);
  }
  if (device) vkDestroyDevice(device, nullptr);
  if (messenger) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance, messenger, nullptr);
  }
  if (instance) vkDestroyInstance(instance, nullptr);
}

Result<std::unique_ptr<Context>> createContext(const ContextOptions& options) {
  auto ctx = std::make_unique<Context>();
  ctx->printValidationMessages = options.printValidationMessages;

  uint32_t loaderVersion = 0;
  if (vkEnumerateInstanceVersion(&loaderVersion) != VK_SUCCESS || loaderVersion < VK_API_VERSION_1_3)
    return Error{"the Vulkan loader does not support Vulkan 1.3"};

  std::vector<const char*> layers;
  std::vector<const char*> extensions = options.instanceExtensions;
  if (options.validation) {
    if (!validationLayerAvailable())
      return Error{
          "validation requested but VK_LAYER_KHRONOS_validation is not installed "
          "(apt-get install vulkan-validationlayers)"};
    layers.push_back(kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    ctx->validationEnabled = true;
  }

  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "whitted";
  app.apiVersion = VK_API_VERSION_1_3;

  VkDebugUtilsMessengerCreateInfoEXT messengerInfo{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  messengerInfo.messageSeverity =
      VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messengerInfo.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                              VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                              VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  messengerInfo.pfnUserCallback = onValidationMessage;
  messengerInfo.pUserData = ctx.get();

  VkValidationFeatureEnableEXT syncEnable = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
  VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  features.enabledValidationFeatureCount = 1;
  features.pEnabledValidationFeatures = &syncEnable;

  VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ici.pApplicationInfo = &app;
  ici.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ici.ppEnabledLayerNames = layers.data();
  ici.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  ici.ppEnabledExtensionNames = extensions.data();
  if (options.validation) {
    ici.pNext = &messengerInfo;
    if (options.synchronizationValidation) messengerInfo.pNext = &features;
  }
  VkResult r = vkCreateInstance(&ici, nullptr, &ctx->instance);
  if (r != VK_SUCCESS) return Error{std::string("vkCreateInstance failed: ") + resultName(r)};

  if (options.validation) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(ctx->instance, "vkCreateDebugUtilsMessengerEXT"));
    messengerInfo.pNext = nullptr;
    if (!create || create(ctx->instance, &messengerInfo, nullptr, &ctx->messenger) != VK_SUCCESS)
      return Error{"could not create the validation messenger"};
  }

  std::string selector = options.device;
  if (selector.empty()) {
    if (const char* env = std::getenv("WHITTED_DEVICE")) selector = env;
  }
  auto picked = pickDevice(ctx->instance, selector);
  if (!picked) return picked.error();
  ctx->physical = *picked;
  vkGetPhysicalDeviceProperties(ctx->physical, &ctx->properties);
  vkGetPhysicalDeviceMemoryProperties(ctx->physical, &ctx->memory);
  ctx->queueFamily = static_cast<uint32_t>(computeQueueFamily(ctx->physical));

  // Features the renderer relies on: buffer device addresses (scene arrays of any size),
  // and scalar block layout is not needed (gpu_types.h keeps std430-compatible layouts).
  VkPhysicalDeviceVulkan12Features have12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceVulkan13Features have13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
  have12.pNext = &have13;
  VkPhysicalDeviceFeatures2 have{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  have.pNext = &have12;
  vkGetPhysicalDeviceFeatures2(ctx->physical, &have);
  if (!have12.bufferDeviceAddress) return Error{ctx->deviceName() + " lacks the bufferDeviceAddress feature"};
  if (!have13.synchronization2) return Error{ctx->deviceName() + " lacks the synchronization2 feature"};
  if (options.swapchain && !hasDeviceExtension(ctx->physical, VK_KHR_SWAPCHAIN_EXTENSION_NAME))
    return Error{ctx->deviceName() + " cannot present (no VK_KHR_swapchain)"};

  VkPhysicalDeviceVulkan12Features want12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  want12.bufferDeviceAddress = VK_TRUE;
  want12.hostQueryReset = have12.hostQueryReset;
  VkPhysicalDeviceVulkan13Features want13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
  want13.synchronization2 = VK_TRUE;
  want13.maintenance4 = have13.maintenance4;
  want12.pNext = &want13;
  VkPhysicalDeviceFeatures2 want{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  want.pNext = &want12;
  want.features.shaderInt64 = have.features.shaderInt64;

  float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueFamilyIndex = ctx->queueFamily;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  std::vector<const char*> deviceExtensions;
  if (options.swapchain) deviceExtensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  dci.pNext = &want;
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  dci.enabledExtensionCount = static_cast<uint32_t>(deviceExtensions.size());
  dci.ppEnabledExtensionNames = deviceExtensions.data();
  r = vkCreateDevice(ctx->physical, &dci, nullptr, &ctx->device);
  if (r != VK_SUCCESS) return Error{"vkCreateDevice failed on " + ctx->deviceName() + ": " + resultName(r)};
  vkGetDeviceQueue(ctx->device, ctx->queueFamily, 0, &ctx->queue);

  VkCommandPoolCreateInfo cpi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  cpi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  cpi.queueFamilyIndex = ctx->queueFamily;
  VkCommandPool pool;
  r = vkCreateCommandPool(ctx->device, &cpi, nullptr, &pool);
  if (r != VK_SUCCESS) return Error{std::string("vkCreateCommandPool failed: ") + resultName(r)};
  ctx->commandPool = CommandPool(ctx->device, pool);
  createPipelineCache(*ctx);
  return ctx;
}

}  // namespace whitted::vk
