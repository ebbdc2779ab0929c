// Dispatches and barriers the application records outside the renderer (passes.h).
#include "render/passes.h"

#include <cmath>
#include <numeric>

namespace whitted {

uint32_t groupStrideFor(uint32_t rows) {
  if (rows <= 2) return 1;
  auto s = static_cast<uint32_t>(std::lround(rows * 0.6180339887498949));
  while (std::gcd(s, rows) != 1) ++s;
  return s % rows;
}

uint32_t groupStrideFor(uint32_t columns, uint32_t rows) {
  return rows == 1 ? groupStrideFor(columns) : groupStrideFor(rows);
}

void recordDispatch(VkCommandBuffer cmd, const vk::ComputePipeline& p, VkDescriptorSet set, const void* push,
                    uint32_t pushBytes, glm::uvec3 groups) {
  p.bind(cmd, set);
  if (pushBytes > 0) p.push(cmd, push, pushBytes);
  vkCmdDispatch(cmd, groups.x, groups.y, groups.z);
}

VkBufferMemoryBarrier2 bufferBarrier(VkBuffer buffer, Access src, Access dst) {
  VkBufferMemoryBarrier2 b{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER_2};
  b.srcStageMask = src.stage;
  b.srcAccessMask = src.access;
  b.dstStageMask = dst.stage;
  b.dstAccessMask = dst.access;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.buffer = buffer;
  b.size = VK_WHOLE_SIZE;
  return b;
}

VkImageMemoryBarrier2 imageBarrier(VkImage image, VkImageLayout from, VkImageLayout to, Access src,
                                   Access dst) {
  VkImageMemoryBarrier2 b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
  b.srcStageMask = src.stage;
  b.srcAccessMask = src.access;
  b.dstStageMask = dst.stage;
  b.dstAccessMask = dst.access;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  return b;
}

void recordBarriers(VkCommandBuffer cmd, std::initializer_list<VkBufferMemoryBarrier2> buffers,
                    std::initializer_list<VkImageMemoryBarrier2> images) {
  VkDependencyInfo di{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  di.bufferMemoryBarrierCount = static_cast<uint32_t>(buffers.size());
  di.pBufferMemoryBarriers = buffers.begin();
  di.imageMemoryBarrierCount = static_cast<uint32_t>(images.size());
  di.pImageMemoryBarriers = images.begin();
  vkCmdPipelineBarrier2(cmd, &di);
}

}  // namespace whitted
