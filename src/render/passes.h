// The Vulkan commands the application records besides the renderer's own: one compute
// dispatch of a pipeline with its descriptor set and push constants, and synchronization2
// barriers on whole buffers and on colour images, written as the stage and access on each side.
// The selfcheck kernel (render/selfcheck.h), the viewer's present pass and the bench's
// traversal runs record through these.
#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <initializer_list>

#include <glm/glm.hpp>

#include "vk/pipeline.h"

namespace whitted {

// Binds `p` with `set`, pushes `pushBytes` of `push` (none when 0) and dispatches `groups`.
void recordDispatch(VkCommandBuffer cmd, const vk::ComputePipeline& p, VkDescriptorSet set, const void* push,
                    uint32_t pushBytes, glm::uvec3 groups);
template <class Push>
void recordDispatch(VkCommandBuffer cmd, const vk::ComputePipeline& p, VkDescriptorSet set, const Push& push,
                    glm::uvec3 groups) {
  recordDispatch(cmd, p, set, &push, sizeof(Push), groups);
}

// A stride coprime to `rows`, near rows / golden ratio: a kernel whose workgroup row y renders
// row (y * stride) mod rows spreads every contiguous share of its workgroups over all the rows.
// lavapipe gives thread t of T the t-th contiguous 1/T of a dispatch's workgroups (its compute
// thread pool splits them statically), so without the permutation one thread gets the top of
// the image and another the bottom, and the one done first waits.
uint32_t groupStrideFor(uint32_t rows);
// The stride of a dispatch of columns x rows workgroups for render.comp's permutedGroup: of its
// rows, or of its columns where it has one row. The two shares of a band one workgroup high
// (the cost model's pilots) were otherwise its left and right halves of each tile: 8-row bands
// took 1.2-1.5x the time a pixel of the whole image takes (gears_s4, balls_s4, Sponza,
// default.json at 640x360), 16-row bands about 1.0-1.1x.
uint32_t groupStrideFor(uint32_t columns, uint32_t rows);

// One side of a barrier: the pipeline stage and the memory access there.
struct Access {
  VkPipelineStageFlags2 stage = VK_PIPELINE_STAGE_2_NONE;
  VkAccessFlags2 access = VK_ACCESS_2_NONE;
};
constexpr Access kComputeWrite{VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_WRITE_BIT};
constexpr Access kCopyRead{VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT};
constexpr Access kCopyWrite{VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT};
constexpr Access kCopyNone{VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE};  // orders, makes nothing visible
constexpr Access kHostRead{VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT};

// The whole of `buffer`, no queue family transfer.
VkBufferMemoryBarrier2 bufferBarrier(VkBuffer buffer, Access src, Access dst);
// A layout transition of a colour image's first mip level and array layer.
VkImageMemoryBarrier2 imageBarrier(VkImage image, VkImageLayout from, VkImageLayout to, Access src,
                                   Access dst);
// One vkCmdPipelineBarrier2 with all of them.
void recordBarriers(VkCommandBuffer cmd, std::initializer_list<VkBufferMemoryBarrier2> buffers,
                    std::initializer_list<VkImageMemoryBarrier2> images);

}  // namespace whitted
