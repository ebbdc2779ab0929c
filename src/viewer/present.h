// The viewer's present pass: present.comp tone-maps the accumulation buffer (average of the
// samples, nearest upscale to the swapchain size) into packed 8-bit sRGB texels, a copy puts
// them into the acquired swapchain image, and the image is left in PRESENT_SRC_KHR. For a
// screenshot the same bytes also go to a host-visible buffer: read back from the swapchain
// image where its usage allows, else copied from the texel buffer.
#pragma once

#include <vulkan/vulkan.h>

#include <memory>

#include "util/result.h"
#include "vk/buffer.h"
#include "vk/context.h"
#include "vk/pipeline.h"
#include "vk/swapchain.h"

namespace whitted::viewer {

class PresentPass {
 public:
  Status create(vk::Context& ctx);
  // The descriptor set that reads `accum` and writes `texels` (the swapchain's size, 4 bytes a
  // pixel); freed by freeSet, or with the pass.
  VkDescriptorSet makeSet(vk::Context& ctx, const vk::Buffer& accum, const vk::Buffer& texels);
  void freeSet(vk::Context& ctx, VkDescriptorSet& set) const;

  // Records the tone map of a srcWidth x srcHeight accumulation (read at device address
  // `accum`; `set` binds the rest) into `texels`
  // and the copy into swapchain image `image`, which the submission must wait for (its acquire
  // semaphore) at the copy stage. With `readback`, the presented bytes also go there, visible to
  // the host once the commands finished.
  void record(VkCommandBuffer cmd, VkDescriptorSet set, const vk::Buffer& texels, VkDeviceAddress accum,
              int srcWidth, int srcHeight, const vk::Swapchain& swapchain, uint32_t image,
              const vk::Buffer* readback) const;

 private:
  std::unique_ptr<vk::ComputePipeline> pipeline_;
};

}  // namespace whitted::viewer
