// The device side of `whitted bench`: a ray list traced by shaders/bench_trace.comp, one
// pipeline per specialization (scene features, ray kind, workgroup, texel access), timed by GPU timestamps
// over warm-up and timed runs; the hit flags read back for the agreement with Embree and the CPU reference.
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bench/bench_types.h"
#include "render/gpu_scene.h"
#include "render/passes.h"
#include "shared/gpu_types.h"
#include "util/cancel.h"
#include "util/result.h"
#include "util/stats.h"
#include "vk/buffer.h"
#include "vk/pipeline.h"
#include "vk/vk_check.h"

namespace whitted::bench {

// The options of the device runs (part of `whitted bench`'s options).
struct TraceOptions {
  int runs = 5;
  int warmup = 1;
  uint32_t wgX = 8, wgY = 8;
};

struct GpuBench {
  vk::Context& ctx;
  const GpuScene& scene;
  uint32_t features;
  const TraceOptions& opt;
  std::vector<std::pair<std::vector<uint32_t>, std::unique_ptr<vk::ComputePipeline>>> pipelines;

  vk::ComputePipeline& pipeline(bool shadow) {
    // As the renderer: texel views unless the scene is too large for them.
    std::vector<uint32_t> spec = {features, shadow ? 1u : 0u, opt.wgX, opt.wgY, scene.texelAccess ? 1u : 0u};
    for (auto& [k, p] : pipelines)
      if (k == spec) return *p;
    vk::PipelineDesc d;
    d.shader = "bench_trace";
    d.bindings.assign(4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
    d.bindings[2] = d.bindings[3] = vk::kSceneArrayDescriptor;
    d.specialization = spec;
    d.pushConstantBytes = 32;
    d.maxSets = 16;
    auto p = vk::createComputePipeline(ctx, d);
    if (!p) throw vk::VulkanError(p.error().message, VK_ERROR_INITIALIZATION_FAILED);
    pipelines.emplace_back(spec, std::make_unique<vk::ComputePipeline>(std::move(p.value())));
    return *pipelines.back().second;
  }

  // Traces `rays` warmup + runs times; returns the median GPU time in ms and the hit flags,
  // and in *t (closest rays, optional) each ray's hit distance (tMax on a miss).
  // `afterRun(run)` is called after each run (the CPU tracers run there, interleaved with the
  // device runs, so that both see the same machine load).
  Result<double> trace(const std::vector<BenchRay>& rays, bool shadow, int rowWidth,
                       std::vector<uint8_t>& hit, const std::function<void(int)>& afterRun,
                       std::vector<float>* t = nullptr) {
    hit.assign(rays.size(), 0);
    if (rays.empty()) return 0.0;
    // bench_trace.comp binds the list and the results whole: a clipped binding would leave
    // the rays past it untraced.
    const VkDeviceSize range = ctx.properties.limits.maxStorageBufferRange;
    if (rays.size() * sizeof(BenchRay) > range)
      return Error{"bench: " + std::to_string(rays.size()) + " rays of " + std::to_string(sizeof(BenchRay)) +
                   " bytes pass the device's storage-buffer range of " + std::to_string(range) +
                   " bytes; bench a smaller image (--width, --height)"};
    auto rayBuf = vk::createBufferWith(ctx, rays);
    if (!rayBuf) return rayBuf.error();
    auto hitBuf = vk::createBuffer(ctx, rays.size() * 8, 0, vk::MemoryKind::DeviceLocal);
    if (!hitBuf) return hitBuf.error();
    auto ts = vk::Timestamps::create(ctx, 2);
    if (!ts) return ts.error();
    vk::ComputePipeline& p = pipeline(shadow);
    VkDescriptorSet set = p.makeSet(ctx, {&*rayBuf, &*hitBuf, &scene.nodes, &scene.prims});
    struct Push {  // BenchPush of bench_trace.comp
      gpu::uvec2 nodes, prims;
      uint32_t count, rowWidth, groupStride, pad1;
    } push{};
    static_assert(sizeof(Push) == 32, "BenchPush is 8 words");
    push.nodes = gpu::addressWords(scene.nodes.address);
    push.prims = gpu::addressWords(scene.prims.address);
    push.count = uint32_t(rays.size());
    push.rowWidth = uint32_t(rowWidth);
    uint32_t rows = uint32_t((rays.size() + size_t(rowWidth) - 1) / size_t(rowWidth));
    uint32_t gx = (uint32_t(rowWidth) + opt.wgX - 1) / opt.wgX, gy = (rows + opt.wgY - 1) / opt.wgY;
    push.groupStride = groupStrideFor(gy);  // the renderer's permutation of workgroup rows
    std::vector<double> ms;
    for (int run = 0; run < opt.warmup + opt.runs; ++run) {
      if (cancelRequested()) return Error{"bench interrupted"};
      vk::submitAndWait(ctx, [&](VkCommandBuffer cmd) {
        ts->reset(cmd);
        ts->write(cmd, 0);
        recordDispatch(cmd, p, set, push, glm::uvec3(gx, gy, 1));
        ts->write(cmd, 1);
        vk::computeBarrier(cmd);
      });
      if (run >= opt.warmup) ms.push_back(ts->elapsedNs(ctx, 0, 1) * 1e-6);
      if (afterRun) afterRun(run);
    }
    std::vector<glm::vec2> out = vk::readback<glm::vec2>(ctx, *hitBuf, rays.size());
    if (t && !shadow) t->resize(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) {
      uint32_t prim;
      std::memcpy(&prim, &out[i].y, 4);
      hit[i] = shadow ? (out[i].x == 0.0f ? 1 : 0) : (prim != 0xffffffffu ? 1 : 0);
      if (t && !shadow) (*t)[i] = out[i].x;
    }
    return median(ms);
  }
};

}  // namespace whitted::bench
