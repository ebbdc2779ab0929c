// Buffers: device-local storage with staging upload and readback, host-visible buffers,
// and buffer device addresses.
#pragma once

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <vector>

#include "util/result.h"
#include "vk/context.h"
#include "vk/handle.h"

namespace whitted::vk {

enum class MemoryKind {
  DeviceLocal,  // fastest for the device; filled by staging copies (host-visible if available)
  HostVisible,  // mapped, coherent: uniforms, readback
};

struct Buffer {
  Buffer_ buffer;
  Memory memory;
  VkDeviceSize size = 0;
  VkDeviceAddress address = 0;
  void* mapped = nullptr;  // non-null when the memory is host visible
  // A texel view of the buffer (createTexelView), bound to kSceneArrayDescriptor descriptors.
  BufferView view;
  VkDeviceSize viewBytes = 0;  // bytes the view covers (the whole buffer unless clipped)

  explicit operator bool() const { return static_cast<bool>(buffer); }
};

// Creates a buffer of `size` bytes (at least 16). Storage, transfer and device-address usage
// are always added. Out-of-memory is returned as an error, not thrown.
Result<Buffer> createBuffer(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, MemoryKind kind);

// Creates the buffer's texel view of `format` (texelBytes per texel) over at most
// maxTexelBufferElements texels. Returns whether the view covers the whole buffer: a larger
// array is clipped, and kernels must then read it through its device address instead. The
// buffer needs VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT.
bool createTexelView(Context& ctx, Buffer& buffer, VkFormat format, uint32_t texelBytes);
// The descriptor type of the scene arrays' texel views (shaders/lib/scene_texels.glsl: read-only
// storage texel buffers, whose loads lavapipe compiles inline).
inline constexpr VkDescriptorType kSceneArrayDescriptor = VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER;
// Whether the device can read `format` through kSceneArrayDescriptor views.
bool supportsSceneTexelFormat(Context& ctx, VkFormat format);

// Writes `bytes` bytes into a buffer at an offset, made by fill(out, begin, end), which writes
// bytes [begin, end) of the array to `out`: straight into the memory when it is mapped, else
// through a staging buffer of at most kStagingChunk bytes, chunk by chunk. A large array is so
// never held twice on the host, and may be made as it goes (a packed layout, from the records
// it packs).
using FillBytes = std::function<void(void* out, size_t begin, size_t end)>;
inline constexpr size_t kStagingChunk = size_t(64) << 20;
void uploadFilled(Context& ctx, Buffer& dst, size_t bytes, const FillBytes& fill, VkDeviceSize offset = 0);
// Copies bytes into a buffer at an offset (uploadFilled from `data`).
void uploadBytes(Context& ctx, Buffer& dst, const void* data, size_t bytes, VkDeviceSize offset = 0);
// Reads bytes back, through a staging buffer when needed.
void readbackBytes(Context& ctx, const Buffer& src, void* data, size_t bytes, VkDeviceSize offset = 0);

template <class T>
Result<Buffer> createBufferWith(Context& ctx, const std::vector<T>& data, VkBufferUsageFlags usage = 0,
                                MemoryKind kind = MemoryKind::DeviceLocal) {
  auto b = createBuffer(ctx, std::max<VkDeviceSize>(16, data.size() * sizeof(T)), usage, kind);
  if (b && !data.empty()) uploadBytes(ctx, *b, data.data(), data.size() * sizeof(T));
  return b;
}

template <class T>
std::vector<T> readback(Context& ctx, const Buffer& src, size_t count) {
  std::vector<T> out(count);
  if (count) readbackBytes(ctx, src, out.data(), count * sizeof(T));
  return out;
}

// Records `record` into a one-time command buffer, submits it and waits for it (with a
// timeout: a hung or lost device becomes a VulkanError, never a hang).
template <class F>
void submitAndWait(Context& ctx, F&& record);
void submitCommandBuffer(Context& ctx, VkCommandBuffer cmd);
VkCommandBuffer beginOneTime(Context& ctx);

template <class F>
void submitAndWait(Context& ctx, F&& record) {
  VkCommandBuffer cmd = beginOneTime(ctx);
  record(cmd);
  submitCommandBuffer(ctx, cmd);
}

// A full memory barrier: compute and transfer writes before compute, transfer, indirect-argument
// and host reads.
void computeBarrier(VkCommandBuffer cmd);

}  // namespace whitted::vk
