#include "vk/buffer.h"

#include "util/memory.h"

#include <algorithm>

#include "util/fault.h"
#include "vk/vk_check.h"

namespace whitted::vk {

Result<Buffer> createBuffer(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, MemoryKind kind) {
  Buffer out;
  out.size = std::max<VkDeviceSize>(size, 16);
  VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bci.size = out.size;
  bci.usage = usage | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
              VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
  bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer b;
  VkResult r = vkCreateBuffer(ctx.device, &bci, nullptr, &b);
  if (r != VK_SUCCESS)
    return Error{std::string("cannot create a buffer of ") + std::to_string(out.size) +
                 " bytes: " + resultName(r)};
  out.buffer = Buffer_(ctx.device, b);

  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(ctx.device, b, &req);
  VkMemoryPropertyFlags required = kind == MemoryKind::HostVisible ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                                                                         VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                                                   : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
  VkMemoryPropertyFlags preferred =
      kind == MemoryKind::HostVisible
          ? VkMemoryPropertyFlags(0)
          : VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  int type = ctx.findMemoryType(req.memoryTypeBits, required, preferred);
  if (type < 0 && kind == MemoryKind::DeviceLocal) type = ctx.findMemoryType(req.memoryTypeBits, 0);
  if (type < 0) return Error{"no suitable memory type for a buffer"};

  VkMemoryAllocateFlagsInfo flags{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO};
  flags.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.pNext = &flags;
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = static_cast<uint32_t>(type);
  VkDeviceMemory m;
  r = fault::deviceOutOfMemory(req.size)  // a test hook (util/fault.h)
          ? VK_ERROR_OUT_OF_DEVICE_MEMORY
          : vkAllocateMemory(ctx.device, &mai, nullptr, &m);
  if (r != VK_SUCCESS)
    return Error{"device memory exhausted: cannot allocate " + std::to_string(req.size >> 20) + " MiB (" +
                 resultName(r) + ")"};
  out.memory = Memory(ctx.device, m);
  VK_CHECK(vkBindBufferMemory(ctx.device, b, m, 0));
  if (ctx.memory.memoryTypes[type].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT)
    VK_CHECK(vkMapMemory(ctx.device, m, 0, VK_WHOLE_SIZE, 0, &out.mapped));
  VkBufferDeviceAddressInfo ai{VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO};
  ai.buffer = b;
  out.address = vkGetBufferDeviceAddress(ctx.device, &ai);
  return out;
}

bool createTexelView(Context& ctx, Buffer& buffer, VkFormat format, uint32_t texelBytes) {
  VkDeviceSize maxBytes = VkDeviceSize(ctx.properties.limits.maxTexelBufferElements) * texelBytes;
  VkDeviceSize bytes = std::min(buffer.size, maxBytes) / texelBytes * texelBytes;
  VkBufferViewCreateInfo vi{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  vi.buffer = buffer.buffer;
  vi.format = format;
  vi.offset = 0;
  vi.range = bytes;
  VkBufferView view;
  VK_CHECK(vkCreateBufferView(ctx.device, &vi, nullptr, &view));
  buffer.view = BufferView(ctx.device, view);
  buffer.viewBytes = bytes;
  return bytes == buffer.size;
}

bool supportsSceneTexelFormat(Context& ctx, VkFormat format) {
  VkFormatProperties props;
  vkGetPhysicalDeviceFormatProperties(ctx.physical, format, &props);
  return (props.bufferFeatures & VK_FORMAT_FEATURE_STORAGE_TEXEL_BUFFER_BIT) != 0;
}

VkCommandBuffer beginOneTime(Context& ctx) {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = ctx.commandPool;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cmd;
  VK_CHECK(vkAllocateCommandBuffers(ctx.device, &ai, &cmd));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(cmd, &bi));
  return cmd;
}

void submitCommandBuffer(Context& ctx, VkCommandBuffer cmd) {
  VK_CHECK(vkEndCommandBuffer(cmd));
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence f;
  VK_CHECK(vkCreateFence(ctx.device, &fci, nullptr, &f));
  Fence fence(ctx.device, f);
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  VkResult r = vkQueueSubmit(ctx.queue, 1, &si, f);
  if (r == VK_SUCCESS) {
    // Long enough for any single tile on a slow CPU driver; a real hang becomes an error.
    constexpr uint64_t kTimeoutNs = 120ull * 1000 * 1000 * 1000;
    r = vkWaitForFences(ctx.device, 1, &f, VK_TRUE, kTimeoutNs);
  }
  if (r == VK_SUCCESS && fault::deviceLostOnSubmit()) r = VK_ERROR_DEVICE_LOST;  // a test hook
  vkFreeCommandBuffers(ctx.device, ctx.commandPool, 1, &cmd);
  if (r == VK_TIMEOUT) throw VulkanError("the device did not finish its work within 120 s", r);
  if (r == VK_ERROR_DEVICE_LOST)
    throw VulkanError("the device was lost (VK_ERROR_DEVICE_LOST): the driver reset or the GPU hung", r);
  if (r != VK_SUCCESS) throwVkError("vkQueueSubmit/vkWaitForFences", r, __FILE__, __LINE__);
}

void computeBarrier(VkCommandBuffer cmd) {
  VkMemoryBarrier2 mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
  mb.srcStageMask = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_TRANSFER_BIT;
  mb.srcAccessMask = VK_ACCESS_2_SHADER_WRITE_BIT | VK_ACCESS_2_TRANSFER_WRITE_BIT;
  mb.dstStageMask = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_TRANSFER_BIT |
                    VK_PIPELINE_STAGE_2_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_2_HOST_BIT;
  mb.dstAccessMask = VK_ACCESS_2_SHADER_READ_BIT | VK_ACCESS_2_SHADER_WRITE_BIT |
                     VK_ACCESS_2_TRANSFER_READ_BIT | VK_ACCESS_2_TRANSFER_WRITE_BIT |
                     VK_ACCESS_2_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_2_HOST_READ_BIT;
  VkDependencyInfo di{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  di.memoryBarrierCount = 1;
  di.pMemoryBarriers = &mb;
  vkCmdPipelineBarrier2(cmd, &di);
}

void uploadFilled(Context& ctx, Buffer& dst, size_t bytes, const FillBytes& fill, VkDeviceSize offset) {
  if (bytes == 0) return;
  if (dst.mapped) {
    // A large array's first touch of fresh memory: huge pages where the driver's memory takes
    // them (lavapipe's does: a 10M-sphere scene's 865 MB uploaded in 1.8 s with 4 KiB pages).
    char* out = static_cast<char*>(dst.mapped) + offset;
    adviseHugePages(out, bytes);
    fill(out, 0, bytes);
    return;
  }
  auto staging = createBuffer(ctx, std::min(bytes, kStagingChunk), 0, MemoryKind::HostVisible);
  if (!staging)
    throw VulkanError("staging upload: " + staging.error().message, VK_ERROR_OUT_OF_DEVICE_MEMORY);
  for (size_t begin = 0; begin < bytes; begin += kStagingChunk) {
    size_t end = std::min(bytes, begin + kStagingChunk);
    fill(staging->mapped, begin, end);
    submitAndWait(ctx, [&](VkCommandBuffer cmd) {
      VkBufferCopy c{0, offset + begin, end - begin};
      vkCmdCopyBuffer(cmd, staging->buffer, dst.buffer, 1, &c);
      computeBarrier(cmd);
    });
  }
}

void uploadBytes(Context& ctx, Buffer& dst, const void* data, size_t bytes, VkDeviceSize offset) {
  uploadFilled(
      ctx, dst, bytes,
      [data](void* out, size_t begin, size_t end) {
        std::memcpy(out, static_cast<const char*>(data) + begin, end - begin);
      },
      offset);
}

void readbackBytes(Context& ctx, const Buffer& src, void* data, size_t bytes, VkDeviceSize offset) {
  if (bytes == 0) return;
  if (src.mapped) {
    std::memcpy(data, static_cast<const char*>(src.mapped) + offset, bytes);
    return;
  }
  auto staging = createBuffer(ctx, bytes, 0, MemoryKind::HostVisible);
  if (!staging)
    throw VulkanError("staging readback: " + staging.error().message, VK_ERROR_OUT_OF_DEVICE_MEMORY);
  submitAndWait(ctx, [&](VkCommandBuffer cmd) {
    VkBufferCopy c{offset, 0, bytes};
    vkCmdCopyBuffer(cmd, src.buffer, staging->buffer, 1, &c);
    computeBarrier(cmd);
  });
  std::memcpy(data, staging->mapped, bytes);
}

}  // namespace whitted::vk
