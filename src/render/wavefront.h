// The wavefront renderer (docs/wavefront.md): the megakernel's ray tree split into separate
// generate, trace, shade, advance and resolve kernels over device-side ray queues, one level of
// the tree per trace/shade pair, with indirect dispatches sized on the device (no host round
// trip per level). Selected by RenderSettings::wavefront (--kernel wavefront); renders the same
// image as render.comp.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>

#include "render/renderer.h"

namespace whitted {

// What the wavefront render did besides the image, for tests and logs.
struct WavefrontInfo {
  uint32_t queueCapacity = 0;  // rays per queue half
  uint64_t passes = 0;         // passes resolved (one sample of a range of a tile's pixels)
  uint64_t retriedPasses = 0;  // passes that overflowed a queue and were split and rerun
  uint64_t droppedRays = 0;    // child rays lost in single-pixel passes that still overflowed
};

// The five pipelines of one kernel key, created once per Renderer and key
// (Renderer::wavefrontKernels), so that a render compiles nothing it compiled before.
struct WavefrontKernels {
  std::array<std::unique_ptr<vk::ComputePipeline>, 5> pipelines;  // by kWaveStage*
};

// Renders like Renderer::render (same target, frame, tiles, counters and timestamps), with the
// wavefront kernels. `queueFactor` sizes each queue half to queueFactor x the tile's pixels.
Result<RenderOutput> renderWavefront(vk::Context& ctx, Renderer& renderer, const Camera& camera,
                                     const RenderSettings& settings, bool aov,
                                     const std::function<void(int, int)>& progress = {},
                                     WavefrontInfo* info = nullptr, uint32_t queueFactor = 2);

}  // namespace whitted
