// The present pass: tone map, copy into the swapchain image, screenshot readback (present.h).
#include "viewer/present.h"

#include "render/passes.h"
#include "shared/gpu_types.h"

namespace whitted::viewer {

Status PresentPass::create(vk::Context& ctx) {
  vk::PipelineDesc d;
  d.shader = "present";
  d.bindings = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
  d.pushConstantBytes = sizeof(gpu::GpuPresentPush);
  d.maxSets = 8;
  auto p = vk::createComputePipeline(ctx, d);
  if (!p) return p.error();
  pipeline_ = std::make_unique<vk::ComputePipeline>(std::move(p.value()));
  return okStatus();
}

VkDescriptorSet PresentPass::makeSet(vk::Context& ctx, const vk::Buffer& accum, const vk::Buffer& texels) {
  return pipeline_->makeSet(ctx, {&accum, &texels});
}

void PresentPass::freeSet(vk::Context& ctx, VkDescriptorSet& set) const {
  if (set) vkFreeDescriptorSets(ctx.device, pipeline_->pool, 1, &set);
  set = VK_NULL_HANDLE;
}

void PresentPass::record(VkCommandBuffer cmd, VkDescriptorSet set, const vk::Buffer& texels,
                         VkDeviceAddress accum, int srcWidth, int srcHeight, const vk::Swapchain& swapchain,
                         uint32_t image, const vk::Buffer* readback) const {
  VkExtent2D e = swapchain.extent();
  gpu::GpuPresentPush push{};
  push.srcWidth = static_cast<uint32_t>(srcWidth);
  push.srcHeight = static_cast<uint32_t>(srcHeight);
  push.dstWidth = e.width;
  push.dstHeight = e.height;
  push.exposure = 1.0f;
  push.flags = swapchain.bgra() ? gpu::kPresentFlagBgra : 0u;
  push.accum = gpu::addressWords(accum);
  recordDispatch(cmd, *pipeline_, set, push, {(e.width + 7) / 8, (e.height + 7) / 8, 1});

  VkImage img = swapchain.images()[image];
  // UNDEFINED -> TRANSFER_DST after the acquire semaphore, which the submission waits for at
  // the copy stage: the source stage COPY chains this barrier to that wait.
  recordBarriers(cmd, {bufferBarrier(texels.buffer, kComputeWrite, kCopyRead)},
                 {imageBarrier(img, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                               kCopyNone, kCopyWrite)});

  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {e.width, e.height, 1};
  vkCmdCopyBufferToImage(cmd, texels.buffer, img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);

  // The present waits on a semaphore: no destination stage.
  VkImageMemoryBarrier2 toPresent = imageBarrier(img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                                                 VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, kCopyWrite, Access{});
  if (!readback) {
    recordBarriers(cmd, {}, {toPresent});
    return;
  }
  if (swapchain.canReadBack()) {
    // What was presented, read back from the swapchain image itself.
    recordBarriers(cmd, {},
                   {imageBarrier(img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                                 VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, kCopyWrite, kCopyRead)});
    vkCmdCopyImageToBuffer(cmd, img, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback->buffer, 1, &region);
    toPresent.srcAccessMask = VK_ACCESS_2_NONE;  // reads only since the last barrier
    toPresent.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  } else {
    // The surface forbids TRANSFER_SRC: the same bytes, from the buffer they were copied from.
    VkBufferCopy bc{0, 0, size_t(e.width) * e.height * 4};
    vkCmdCopyBuffer(cmd, texels.buffer, readback->buffer, 1, &bc);
  }
  recordBarriers(cmd, {bufferBarrier(readback->buffer, kCopyWrite, kHostRead)}, {toPresent});
}

}  // namespace whitted::viewer
