// The Vulkan instance, the chosen physical device, one logical device with one compute queue,
// and the validation messenger. Knows nothing about ray tracing.
#pragma once

#include <vulkan/vulkan.h>

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "util/result.h"
#include "vk/handle.h"

namespace whitted::vk {

struct ContextOptions {
  bool validation = false;  // enable VK_LAYER_KHRONOS_validation and count messages
  bool synchronizationValidation = false;
  // Picks the physical device: "" = first discrete/integrated GPU, else lavapipe/any;
  // a number = that index in enumeration order; otherwise a case-insensitive substring of the
  // device name. The WHITTED_DEVICE environment variable is used when this is empty.
  std::string device;
  std::vector<const char*> instanceExtensions;  // e.g. what GLFW needs for a surface
  bool swapchain = false;                       // enable VK_KHR_swapchain on the device
  bool printValidationMessages = true;          // echo each message on stderr
};

class Context {
 public:
  Context() = default;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  ~Context();

  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queueFamily = 0;
  VkPhysicalDeviceProperties properties{};
  VkPhysicalDeviceMemoryProperties memory{};
  CommandPool commandPool;
  // Every pipeline is created through this cache; its data is loaded at creation and saved
  // at destruction (atomically) to pipelineCachePath, beside Mesa's shader cache:
  // $WHITTED_PIPELINE_CACHE (a file; "off" disables it), else
  // ${XDG_CACHE_HOME:-~/.cache}/whitted/pipelines-<pipelineCacheUUID>.bin. Data written for
  // another device or driver version is ignored (its header is checked).
  VkPipelineCache pipelineCache = VK_NULL_HANDLE;
  std::string pipelineCachePath;
  bool validationEnabled = false;
  bool printValidationMessages = true;

  // Validation messages (warnings and errors) seen since creation; tests fail on any.
  std::atomic<uint32_t> validationMessages{0};
  std::mutex messageMutex;
  std::vector<std::string> messages;

  std::string deviceName() const { return properties.deviceName; }
  float timestampPeriodNs() const { return properties.limits.timestampPeriod; }
  // Index of a memory type with all of `required` (and `preferred` when one exists).
  int findMemoryType(uint32_t typeBits, VkMemoryPropertyFlags required,
                     VkMemoryPropertyFlags preferred = 0) const;
};

Result<std::unique_ptr<Context>> createContext(const ContextOptions& options);

// Whether the Khronos validation layer is installed.
bool validationLayerAvailable();

}  // namespace whitted::vk
