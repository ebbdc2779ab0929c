#include "render/wavefront.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <memory>

#include "util/cancel.h"
#include "vk/vk_check.h"

namespace whitted {

static_assert(sizeof(gpu::GpuWaveRay) == 80);
static_assert(sizeof(gpu::GpuWaveHit) == 32);
static_assert(sizeof(gpu::GpuWavePush) == 48);
static_assert(gpu::kMaxMedia == 4, "GpuWaveRay::media holds four media");

namespace {

constexpr uint32_t kStages = 5;
constexpr uint32_t kControlWords = 8;
constexpr uint32_t kEndStamps = 62;  // timestamps for the last tile's submissions (retries)

// One sample of the tile-local pixels [begin, begin + count).
struct Pass {
  uint32_t begin = 0, count = 0, sample = 0;
  bool commit = false;
};

}  // namespace

WavefrontKernels& Renderer::wavefrontKernels(const KernelKey& key) {
  for (auto& [k, w] : wavefront_)
    if (k == key) return *w;
  auto kernels = std::make_unique<WavefrontKernels>();
  for (uint32_t stage = 0; stage < kStages; ++stage) {
    vk::PipelineDesc d;
    d.shader = "wavefront_kernels";
    // Frame, accumulation, AOVs, counters, control, queue, hits, radiance; then the seven
    // scene arrays as texel views (wavefront_kernels.comp, WHITTED_SCENE_TEXEL_BINDING 8).
    d.bindings.assign(8 + gpu::kSceneArrayCount, vk::kSceneArrayDescriptor);
    for (uint32_t i = 0; i < 8; ++i) d.bindings[i] = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    // Only the shade kernel depends on the shadow and ambient modes.
    bool shade = stage == gpu::kWaveStageShade;
    d.specialization = {key.features, shade ? key.shadowMode : 0u, shade ? key.ambientMode : 0u, stage,
                        scene_.texelAccess ? 1u : 0u};
    d.pushConstantBytes = sizeof(gpu::GpuWavePush);
    d.maxSets = 4;
    auto p = vk::createComputePipeline(ctx_, d);
    if (!p) throw vk::VulkanError(p.error().message, VK_ERROR_INITIALIZATION_FAILED);
    kernels->pipelines[stage] = std::make_unique<vk::ComputePipeline>(std::move(p.value()));
  }
  wavefront_.emplace_back(key, std::move(kernels));
  return *wavefront_.back().second;
}

namespace {

uint32_t groupsFor(uint32_t n) { return (n + gpu::kWaveLocalSize - 1) / gpu::kWaveLocalSize; }

// The sample slots of one hit, as lib/whitted_shade.glsl numbers them (hitSampleSlots): the
// traced ambient's samples, then a stride per light that holds its shadow samples.
uint32_t hitSampleSlots(const KernelKey& key, const gpu::GpuFrame& frame) {
  bool traced = key.ambientMode == gpu::kAmbientTraced;
  bool area = key.shadowMode == gpu::kShadowArea && (key.features & gpu::kFeatureSphereLights) != 0;
  return (traced ? frame.ambientSamples : 0u) + frame.lightCount * (area ? frame.lightSamples : 1u);
}

// Visibility queries one shade invocation traces per dispatch: the loop budget over the
// iterations a query is assumed to take (kQueryIterations), at least one.
constexpr uint32_t kQueryIterations = 64;
uint32_t slotsPerChunk(const gpu::GpuFrame& frame) {
  return std::max(1u, frame.loopBudget / kQueryIterations);
}

}  // namespace

Result<RenderOutput> renderWavefront(vk::Context& ctx, Renderer& renderer, const Camera& camera,
                                     const RenderSettings& s, bool aov,
                                     const std::function<void(int, int)>& progress, WavefrontInfo* infoOut,
                                     uint32_t queueFactor) {
  auto wall0 = std::chrono::steady_clock::now();
  if (s.width <= 0 || s.height <= 0) return Error{"render: image size not resolved"};
  if (std::string problem = regionProblem(s); !problem.empty()) return Error{problem};
  const glm::ivec4 region = imageRegion(s);
  int width = region.z - region.x, height = region.w - region.y;  // the target: the region
  size_t pixels = size_t(width) * height;
  WavefrontInfo info;

  auto target = renderer.createTarget(width, height, aov);
  if (!target) return target.error();
  gpu::GpuFrame frame = renderer.frameFor(camera, s, s.width, s.height);
  if (aov) frame.flags |= gpu::kFrameFlagWriteAov;
  renderer.setFrame(*target, 0, frame);

  // Queues sized for the largest tile: queueFactor rays per pixel in each half.
  int tile = s.tileSize;
  uint32_t tilePixels = static_cast<uint32_t>(std::min(tile, width) * std::min(tile, height));
  uint32_t capacity = tilePixels * std::max(1u, queueFactor);
  info.queueCapacity = capacity;
  uint32_t slots = static_cast<uint32_t>(std::clamp(s.spp, 16, 4096));
  auto control = vk::createBuffer(ctx, kControlWords * 4, VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT,
                                  vk::MemoryKind::DeviceLocal);
  if (!control) return control.error();
  auto queue = vk::createBuffer(ctx, VkDeviceSize(2) * capacity * sizeof(gpu::GpuWaveRay), 0,
                                vk::MemoryKind::DeviceLocal);
  if (!queue) return queue.error();
  auto hits =
      vk::createBuffer(ctx, VkDeviceSize(capacity) * sizeof(gpu::GpuWaveHit), 0, vk::MemoryKind::DeviceLocal);
  if (!hits) return hits.error();
  auto radiance = vk::createBuffer(ctx, VkDeviceSize(tilePixels) * gpu::kWaveRadianceWords * 4, 0,
                                   vk::MemoryKind::DeviceLocal);
  if (!radiance) return radiance.error();
  auto passStats =
      vk::createBuffer(ctx, VkDeviceSize(slots) * gpu::kStatCount * 4, 0, vk::MemoryKind::HostVisible);
  if (!passStats) return passStats.error();

  KernelKey key = renderer.keyFor(s);
  WavefrontKernels& kernels = renderer.wavefrontKernels(key);
  // The shade stage runs once per chunk of each hit's sample slots (bounded work per invocation).
  uint32_t slotCount = std::max(1u, hitSampleSlots(key, frame));
  uint32_t chunk = slotsPerChunk(frame);
  const GpuScene& sc = renderer.gpuScene();
  std::array<VkDescriptorSet, kStages> sets{};
  for (uint32_t stage = 0; stage < kStages; ++stage)
    sets[stage] = kernels.pipelines[stage]->makeSet(
        ctx, {&target->frames[0], &target->accum, &target->aov, &*passStats, &*control, &*queue, &*hits,
              &*radiance, &sc.nodes, &sc.prims, &sc.shading, &sc.materials, &sc.lights, &sc.textures,
              &sc.texels, &sc.objects});
  struct FreeSets {  // the sets go back to their pools on every return
    vk::Context& ctx;
    WavefrontKernels& k;
    std::array<VkDescriptorSet, kStages>& sets;
    ~FreeSets() {
      for (uint32_t i = 0; i < kStages; ++i)
        vkFreeDescriptorSets(ctx.device, k.pipelines[i]->pool, 1, &sets[i]);
    }
  } freeSets{ctx, kernels, sets};
  auto timestamps = vk::Timestamps::create(ctx, 2 + kEndStamps);
  if (!timestamps) return timestamps.error();

  auto dispatch = [&](VkCommandBuffer cmd, uint32_t stage, const gpu::GpuWavePush& push, uint32_t groups,
                      bool indirect) {
    const vk::ComputePipeline& p = *kernels.pipelines[stage];
    p.bind(cmd, sets[stage]);
    p.push(cmd, &push, sizeof(push));
    if (indirect) vkCmdDispatchIndirect(cmd, control->buffer, gpu::kWaveControlArgs * 4);
    else vkCmdDispatch(cmd, groups, 1, 1);
    vk::computeBarrier(cmd);
  };
  uint32_t maxDepth = static_cast<uint32_t>(s.maxDepth);
  auto recordPass = [&](VkCommandBuffer cmd, uint32_t tx, uint32_t ty, uint32_t tw, const Pass& pass,
                        uint32_t slot) {
    gpu::GpuWavePush push{};
    push.tileX = tx;
    push.tileY = ty;
    push.tileWidth = tw;
    push.passBegin = pass.begin;
    push.passCount = pass.count;
    push.sampleIndex = pass.sample;
    push.statSlot = slot;
    push.capacity = capacity;
    push.commit = pass.commit ? 1u : 0u;
    dispatch(cmd, gpu::kWaveStageGenerate, push, groupsFor(pass.count), false);
    for (uint32_t level = 0; level <= maxDepth; ++level) {
      push.parity = level & 1u;
      dispatch(cmd, gpu::kWaveStageTrace, push, 0, true);
      for (uint32_t begin = 0; begin < slotCount; begin += chunk) {
        push.slotBegin = begin;
        push.slotEnd = std::min(slotCount, begin + chunk);
        dispatch(cmd, gpu::kWaveStageShade, push, 0, true);
      }
      push.slotBegin = push.slotEnd = 0;
      if (level == maxDepth) break;  // no children at the maximum depth
      push.parity = (level & 1u) ^ 1u;
      dispatch(cmd, gpu::kWaveStageAdvance, push, 1, false);
    }
    dispatch(cmd, gpu::kWaveStageResolve, push, groupsFor(pass.count), false);
  };

  RenderOutput out;
  int tilesX = (width + tile - 1) / tile, tilesY = (height + tile - 1) / tile;
  int total = tilesX * tilesY;
  uint32_t endStamps = 0;
  bool first = true;
  auto* counters = static_cast<uint32_t*>(passStats->mapped);
  for (int t = 0; t < total; ++t) {
    if (cancelRequested()) return Error{"render interrupted"};
    // Tile origins in the image's pixels (the region's tiles).
    uint32_t tx = static_cast<uint32_t>(region.x + (t % tilesX) * tile);
    uint32_t ty = static_cast<uint32_t>(region.y + (t / tilesX) * tile);
    uint32_t tw = static_cast<uint32_t>(std::min(tile, region.z - int(tx)));
    uint32_t th = static_cast<uint32_t>(std::min(tile, region.w - int(ty)));
    std::deque<Pass> work;
    for (int k = 0; k < s.spp; ++k) work.push_back({0, tw * th, static_cast<uint32_t>(k), false});
    bool lastTile = t + 1 == total;
    while (!work.empty()) {
      // One submission per batch of passes (a tile's samples, or the retries of its passes).
      std::vector<Pass> batch;
      while (!work.empty() && batch.size() < slots) {
        batch.push_back(work.front());
        work.pop_front();
      }
      std::memset(counters, 0, size_t(slots) * gpu::kStatCount * 4);
      vk::submitAndWait(ctx, [&](VkCommandBuffer cmd) {
        if (first) {
          timestamps->reset(cmd);
          renderer.recordClear(cmd, *target);
          timestamps->write(cmd, 0);
        }
        for (uint32_t i = 0; i < batch.size(); ++i) recordPass(cmd, tx, ty, tw, batch[i], i);
        if (lastTile && endStamps < kEndStamps) timestamps->write(cmd, 1 + endStamps++);
      });
      first = false;
      for (uint32_t i = 0; i < batch.size(); ++i) {
        const uint32_t* c = counters + size_t(i) * gpu::kStatCount;
        uint32_t dropped = c[gpu::kWaveStatDropped];
        const Pass& p = batch[i];
        if (dropped == 0 || p.commit) {
          out.rays.primary += c[gpu::kStatPrimary];
          out.rays.shadow += c[gpu::kStatShadow];
          out.rays.reflection += c[gpu::kStatReflection];
          out.rays.refraction += c[gpu::kStatRefraction];
          out.rays.other += c[gpu::kStatOther];
          out.rays.truncated += c[gpu::kStatTruncated];
          info.droppedRays += dropped;
          ++info.passes;
          continue;
        }
        // A queue overflowed: nothing of the pass was resolved; rerun it as two halves, and a
        // single pixel that still overflows with the drops counted.
        ++info.retriedPasses;
        if (p.count > 1) {
          uint32_t half = p.count / 2;
          work.push_back({p.begin, half, p.sample, false});
          work.push_back({p.begin + half, p.count - half, p.sample, false});
        } else {
          work.push_back({p.begin, 1, p.sample, true});
        }
      }
    }
    if (progress) progress(t + 1, total);
  }
  if (info.droppedRays > 0)
    std::fprintf(stderr, "whitted: wavefront: %llu child rays dropped for full queues (capacity %u)\n",
                 static_cast<unsigned long long>(info.droppedRays), capacity);

  out.gpuMs = timestamps->valid() && endStamps > 0 ? timestamps->elapsedNs(ctx, 0, endStamps) * 1e-6 : -1.0;
  std::vector<glm::vec4> sum = vk::readback<glm::vec4>(ctx, target->accum, pixels);
  out.color = Image(width, height, 3);
  for (size_t i = 0; i < pixels; ++i) {
    float inv = sum[i].w > 0.0f ? 1.0f / sum[i].w : 0.0f;
    for (int c = 0; c < 3; ++c) out.color.pixels[i * 3 + c] = sum[i][c] * inv;
  }
  if (aov) {
    std::vector<glm::vec4> a = vk::readback<glm::vec4>(ctx, target->aov, pixels);
    out.depth = Image(width, height, 1);
    out.normal = Image(width, height, 3);
    for (size_t i = 0; i < pixels; ++i) {
      out.depth.pixels[i] = a[i].w;
      for (int c = 0; c < 3; ++c) out.normal.pixels[i * 3 + c] = a[i][c];
    }
  }
  renderer.releaseTarget(*target);
  if (infoOut) *infoOut = info;
  out.wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace whitted
