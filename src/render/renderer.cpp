#include "render/renderer.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>

#include "render/coverage.h"
#include "render/passes.h"
#include "render/wavefront.h"
#include "util/cancel.h"
#include "vk/vk_check.h"

namespace whitted {

glm::ivec2 resolveSize(const Scene& scene, const RenderSettings& s) {
  int w = s.width ? s.width : (scene.width > 0 ? scene.width : 640);
  int h = s.height ? s.height : (scene.height > 0 ? scene.height : 480);
  // Only one of the two given: keep the scene's aspect ratio when it has one.
  if (s.width && !s.height && scene.width > 0 && scene.height > 0)
    h = std::max(1, static_cast<int>(std::lround(double(s.width) * scene.height / scene.width)));
  if (s.height && !s.width && scene.width > 0 && scene.height > 0)
    w = std::max(1, static_cast<int>(std::lround(double(s.height) * scene.width / scene.height)));
  return {w, h};
}

Renderer::Renderer(vk::Context& ctx, const CompiledScene& compiled, const GpuScene& scene)
    : ctx_(ctx), compiled_(compiled), scene_(scene) {}

KernelKey Renderer::keyFor(const RenderSettings& s) const {
  KernelKey k;
  k.features = kernelFeatures(compiled_, s.specialize);
  k.shadowMode = static_cast<uint32_t>(s.shadows);
  k.ambientMode = static_cast<uint32_t>(s.ambient);
  return k;
}

// The megakernel's keys add the ray stack's size: a stacked ray waits at each depth of at most
// maxDepth (render.comp, gStack), and only dielectric and blended hits stack one.
static KernelKey withStack(KernelKey k, const RenderSettings& s) {
  uint32_t need = (k.features & (gpu::kFeatureDielectric | gpu::kFeatureBlend)) != 0u
                      ? static_cast<uint32_t>(std::clamp(s.maxDepth, 1, static_cast<int>(gpu::kMaxRayDepth)))
                      : 1u;
  k.stackEntries = std::bit_ceil(need);
  return k;
}

KernelKey Renderer::freshKeyFor(const RenderSettings& s) const {
  KernelKey k = withStack(keyFor(s), s);
  k.saveState = resumeSeen_;
  return k;
}

KernelKey Renderer::aovKeyFor(const RenderSettings& s) const {
  KernelKey k = withStack(keyFor(s), s);
  k.aovPass = true;
  return k;
}

KernelKey Renderer::primaryKeyFor(const RenderSettings& s) const {
  KernelKey k = withStack(keyFor(s), s);
  k.primaryPass = true;  // a hit waits in a record of its own kind (render.comp, kPhaseHit)
  return k;
}

KernelKey Renderer::primaryResumeKeyFor(const RenderSettings& s) const {
  KernelKey k = withStack(keyFor(s), s);
  k.primaryPass = true;
  k.resume = true;
  return k;
}

bool Renderer::usesPrimaryPass(const RenderSettings& s) {
  return s.primaryPass == PrimaryPass::On && s.tileSize <= kRecordTile;
}

std::vector<uint8_t> Renderer::primaryTiles(const gpu::GpuFrame& frame, const RenderSettings& s) const {
  int tilesX = (int(frame.regionWidth) + s.tileSize - 1) / s.tileSize,
      tilesY = (int(frame.regionHeight) + s.tileSize - 1) / s.tileSize;
  std::vector<uint8_t> plan(size_t(tilesX) * tilesY, usesPrimaryPass(s) ? 1 : 0);
  if (s.primaryPass != PrimaryPass::Auto || s.tileSize > kRecordTile) return plan;
  // Each tile takes the plan of the whole image's tile that holds its corner: the tiles of a
  // region (--region, the cost model's bands of 8 rows) are planned as the image's are. Planned
  // by their own coverage, a band's tiles through the background took the pass where the
  // image's tiles, partly covered, did not, and the bands predicted tetra_s6 51 % too fast.
  ScreenCamera cam{frame.camOrigin, frame.camU, frame.camV, frame.camW, int(frame.width), int(frame.height)};
  const int t = s.tileSize, imageTilesX = (int(frame.width) + t - 1) / t;
  std::vector<float> covered = tileCoverage(compiled_.coverage, cam, t);
  for (int ty = 0; ty < tilesY; ++ty)
    for (int tx = 0; tx < tilesX; ++tx) {
      const int x = (int(frame.regionX) + tx * t) / t, y = (int(frame.regionY) + ty * t) / t;
      plan[size_t(ty) * tilesX + tx] = covered[size_t(y) * imageTilesX + x] < kAutoPrimaryCoverage ? 1 : 0;
    }
  return plan;
}

KernelKey Renderer::resumeKeyFor(const RenderSettings& s) const {
  KernelKey k = withStack(keyFor(s), s);
  k.resume = true;
  k.saveState = true;  // the resume variant always stores the whole state
  return k;
}

vk::PipelineDesc Renderer::descFor(const KernelKey& key) const {
  vk::PipelineDesc d;
  d.shader = "render";
  // Bindings of render.comp: frame, accumulation, AOVs, counters, pixel list, the seven scene
  // arrays as texel views (kBindingScene..), the continuations.
  d.bindings.assign(gpu::kBindingContinuations + 1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
  d.bindings[gpu::kBindingFrame] = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;  // render.comp says why
  for (uint32_t i = 0; i < gpu::kSceneArrayCount; ++i)
    d.bindings[gpu::kBindingScene + i] = vk::kSceneArrayDescriptor;
  // The scene arrays through their texel views unless one is too large for a view.
  d.specialization = {key.features,
                      key.shadowMode,
                      key.ambientMode,
                      scene_.texelAccess ? 1u : 0u,
                      key.resume ? 1u : 0u,
                      key.saveState ? 1u : 0u,
                      key.aovPass ? 1u : 0u,
                      key.stackEntries,
                      key.primaryPass ? 1u : 0u};
  d.pushConstantBytes = sizeof(gpu::GpuRenderPush);
  d.maxSets = 256;
  return d;
}

vk::ComputePipeline* Renderer::cached(const KernelKey& key) const {
  for (const auto& [k, p] : pipelines_)
    if (k == key) return p.get();
  return nullptr;
}

vk::ComputePipeline* Renderer::pipelineFor(const KernelKey& key) {
  if (vk::ComputePipeline* p = cached(key)) return p;
  // Being created on the worker thread (kernelsReady): wait for it rather than create it twice.
  Result<vk::ComputePipeline> p =
      pending_.valid() && pendingKey_ == key ? pending_.get() : vk::createComputePipeline(ctx_, descFor(key));
  if (!p) throw vk::VulkanError(p.error().message, VK_ERROR_INITIALIZATION_FAILED);
  pipelines_.emplace_back(key, std::make_unique<vk::ComputePipeline>(std::move(p.value())));
  return pipelines_.back().second.get();
}

bool Renderer::kernelsReady(const RenderSettings& s, bool autoPrimary, bool resumes) {
  // The fresh variant (tiles, or pixel lists whatever the primary pass), the resume variant
  // (recordTile and recordPixelList add resume rounds once a sample suspended, and always after
  // the primary pass), and the primary pass's two variants. With PrimaryPass::Auto, once some
  // tile would take the pass (autoPrimary), the frame waits for none of the pass's variants:
  // they are created in the background after the others, and primaryReady says when tiles
  // may take the pass.
  bool primary = usesPrimaryPass(s);
  bool later = autoPrimary && s.primaryPass == PrimaryPass::Auto && s.tileSize <= kRecordTile;
  const KernelKey keys[4] = {freshKeyFor(s), resumeKeyFor(s), primaryKeyFor(s), primaryResumeKeyFor(s)};
  int needed = primary ? 4 : (resumeSeen_ || resumes ? 2 : 1);
  for (int i = 0; i < (later ? 4 : needed); ++i) {
    if (cached(keys[i])) continue;
    if (pending_.valid()) {
      if (pending_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return i >= needed;
      pipelineFor(pendingKey_);  // adopts the finished pipeline (or throws its error)
      if (cached(keys[i])) continue;
    }
    // Device-level creation is thread-safe in Vulkan, and so is the pipeline cache (created
    // without VK_PIPELINE_CACHE_CREATE_EXTERNALLY_SYNCHRONIZED_BIT).
    pendingKey_ = keys[i];
    pending_ = std::async(std::launch::async,
                          [this, d = descFor(keys[i])] { return vk::createComputePipeline(ctx_, d); });
    return i >= needed;
  }
  return true;
}

bool Renderer::primaryReady(const RenderSettings& s) const {
  return cached(primaryKeyFor(s)) && cached(primaryResumeKeyFor(s)) && cached(resumeKeyFor(s));
}

gpu::GpuFrame Renderer::frameFor(const Camera& cam, const RenderSettings& s, int width, int height) const {
  gpu::GpuFrame f{};
  // Camera basis (docs/cli.md, "Camera convention"): w towards the target, u to the right, v up;
  // u and v scaled so that the image plane at distance 1 spans [-1,1] in both.
  glm::vec3 w = glm::normalize(cam.at - cam.from);
  glm::vec3 u = glm::normalize(glm::cross(w, cam.up));
  glm::vec3 v = glm::cross(u, w);
  float tanHalf = std::tan(glm::radians(cam.fovY) * 0.5f);
  float aspect = float(width) / float(height);
  f.camOrigin = glm::vec3(glm::dvec3(cam.from) - compiled_.origin);
  f.camU = u * (tanHalf * aspect);
  f.camV = v * tanHalf;
  f.camW = w;
  f.width = static_cast<uint32_t>(width);
  f.height = static_cast<uint32_t>(height);
  f.spp = static_cast<uint32_t>(s.spp);
  f.frameSeed = s.seed;
  f.maxDepth = static_cast<uint32_t>(s.maxDepth);
  f.minWeight = s.minWeight;
  f.lightSamples = static_cast<uint32_t>(s.lightSamples);
  f.ambientSamples = static_cast<uint32_t>(s.ambientSamples);
  f.lightCount = static_cast<uint32_t>(compiled_.lights.size());
  f.tileWidth = f.tileHeight = static_cast<uint32_t>(s.tileSize);
  glm::vec3 ext = compiled_.boundsMax - compiled_.boundsMin;
  f.sceneScale = std::max(glm::length(ext), 1e-30f);
  f.ambientUp = compiled_.ambient.up;
  f.ambientSky = compiled_.ambient.sky;
  f.ambientGround = compiled_.ambient.ground;
  f.background = compiled_.background;
  if (compiled_.backgroundSky) f.flags |= gpu::kFrameFlagSkyBackground;
  // The angle one pixel subtends at the centre of the image: the ray cones' spread.
  f.coneSpread = 2.0f * tanHalf / float(height);
  f.nodes = gpu::addressWords(scene_.nodes.address);
  f.prims = gpu::addressWords(scene_.prims.address);
  f.shading = gpu::addressWords(scene_.shading.address);
  f.materials = gpu::addressWords(scene_.materials.address);
  f.lights = gpu::addressWords(scene_.lights.address);
  f.textures = gpu::addressWords(scene_.textures.address);
  f.texels = gpu::addressWords(scene_.texels.address);
  f.objects = gpu::addressWords(scene_.objects.address);
  // A camera inside glass starts with it entered (docs/MODEL.md, "Media").
  std::vector<uint32_t> media = mediaAt(compiled_, f.camOrigin);
  f.cameraMediaCount = static_cast<uint32_t>(media.size());
  for (size_t i = 0; i < media.size(); ++i) f.cameraMedia[static_cast<int>(i)] = media[i];
  f.loopBudget = static_cast<uint32_t>(std::max(64, s.loopBudget));
  // The target's rectangle: the settings' region of this image, else all of it.
  glm::ivec4 r = s.region.z > 0 ? s.region : glm::ivec4(0, 0, width, height);
  f.regionX = static_cast<uint32_t>(r.x);
  f.regionY = static_cast<uint32_t>(r.y);
  f.regionWidth = static_cast<uint32_t>(r.z - r.x);
  f.regionHeight = static_cast<uint32_t>(r.w - r.y);
  return f;
}

Renderer::~Renderer() = default;

Result<RenderTarget> Renderer::createTarget(int width, int height, bool aov, uint32_t slots,
                                            uint32_t pixelListEntries) {
  RenderTarget t;
  t.width = width;
  t.height = height;
  t.writeAov = aov;
  size_t pixels = size_t(width) * height;
  auto accum = vk::createBuffer(ctx_, pixels * 16, 0, vk::MemoryKind::DeviceLocal);
  if (!accum) return accum.error();
  t.accum = std::move(accum.value());
  auto aovBuf = vk::createBuffer(ctx_, aov ? pixels * 16 : 16, 0, vk::MemoryKind::DeviceLocal);
  if (!aovBuf) return aovBuf.error();
  t.aov = std::move(aovBuf.value());
  // Continuation records for every invocation of one dispatch: a tile, or a frameless list
  // dispatch (a larger one counts what does not fit as truncated).
  size_t perDispatch =
      std::max<size_t>(pixelListEntries, std::min<size_t>(pixels, size_t(kRecordTile) * kRecordTile));
  t.contCapacity = static_cast<uint32_t>(std::clamp<size_t>(perDispatch, 64, 32768));
  auto cont = vk::createBuffer(ctx_, VkDeviceSize(2) * t.contCapacity * gpu::kContRecordVec4 * 16, 0,
                               vk::MemoryKind::DeviceLocal);
  if (!cont) return cont.error();
  t.continuations = std::move(cont.value());
  auto args = vk::createBuffer(ctx_, 16, VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT, vk::MemoryKind::DeviceLocal);
  if (!args) return args.error();
  t.resumeArgs = std::move(args.value());
  auto stats = vk::createBuffer(ctx_, gpu::kStatCount * 4, 0, vk::MemoryKind::HostVisible);
  if (!stats) return stats.error();
  t.stats = std::move(stats.value());
  std::memset(t.stats.mapped, 0, gpu::kStatCount * 4);
  auto list = vk::createBuffer(ctx_, std::max<size_t>(16, size_t(pixelListEntries) * 4), 0,
                               vk::MemoryKind::DeviceLocal);
  if (!list) return list.error();
  t.pixelList = std::move(list.value());
  for (uint32_t i = 0; i < slots; ++i) {
    auto f = vk::createBuffer(ctx_, sizeof(gpu::GpuFrame), 0, vk::MemoryKind::HostVisible);
    if (!f) return f.error();
    t.frames.push_back(std::move(f.value()));
  }
  return t;
}

void Renderer::setFrame(RenderTarget& target, uint32_t slot, const gpu::GpuFrame& frame) const {
  gpu::GpuFrame f = frame;
  f.contCapacity = target.contCapacity;
  f.accum = gpu::addressWords(target.accum.address);
  f.aov = gpu::addressWords(target.aov.address);
  std::memcpy(target.frames[slot].mapped, &f, sizeof(f));
}

VkDescriptorSet Renderer::setFor(RenderTarget& t, const vk::ComputePipeline* p, uint32_t slot) {
  for (const auto& e : t.sets)
    if (e.pipeline == p && e.slot == slot) return e.set;
  VkDescriptorSet set = const_cast<vk::ComputePipeline*>(p)->makeSet(
      ctx_, {&t.frames[slot], &t.accum, &t.aov, &t.stats, &t.pixelList, &scene_.nodes, &scene_.prims,
             &scene_.shading, &scene_.materials, &scene_.lights, &scene_.textures, &scene_.texels,
             &scene_.objects, &t.continuations});
  t.sets.push_back({p, slot, set});
  return set;
}

vk::ComputePipeline* Renderer::argsPipeline() {
  if (args_) return args_.get();
  vk::PipelineDesc d;
  d.shader = "resume_args";
  d.bindings = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
  d.pushConstantBytes = 16;
  d.maxSets = 64;
  auto p = vk::createComputePipeline(ctx_, d);
  if (!p) throw vk::VulkanError(p.error().message, VK_ERROR_INITIALIZATION_FAILED);
  args_ = std::make_unique<vk::ComputePipeline>(std::move(p.value()));
  return args_.get();
}

void Renderer::recordArgs(VkCommandBuffer cmd, RenderTarget& t, uint32_t mode, uint32_t bank) {
  vk::ComputePipeline* a = argsPipeline();
  if (!t.argsSet) t.argsSet = a->makeSet(ctx_, {&t.stats, &t.resumeArgs});
  a->bind(cmd, t.argsSet);
  uint32_t push[4] = {mode, bank, t.contCapacity, 0};
  a->push(cmd, push, sizeof(push));
  vkCmdDispatch(cmd, 1, 1, 1);
  vk::computeBarrier(cmd);
}

void Renderer::recordResume(VkCommandBuffer cmd, RenderTarget& t, uint32_t slot, const RenderSettings& s,
                            uint32_t bank, float blend, bool primary) {
  recordArgs(cmd, t, 0, bank);
  vk::ComputePipeline* p = pipelineFor(primary ? primaryResumeKeyFor(s) : resumeKeyFor(s));
  p->bind(cmd, setFor(t, p, slot));
  gpu::GpuRenderPush push{};
  push.resume = bank + 1;
  push.blend = blend;
  p->push(cmd, &push, sizeof(push));
  vkCmdDispatchIndirect(cmd, t.resumeArgs.buffer, 0);
  vk::computeBarrier(cmd);
}

void Renderer::releaseTarget(RenderTarget& t) {
  for (const auto& e : t.sets) vkFreeDescriptorSets(ctx_.device, e.pipeline->pool, 1, &e.set);
  t.sets.clear();
  if (t.argsSet) vkFreeDescriptorSets(ctx_.device, args_->pool, 1, &t.argsSet);
  t.argsSet = VK_NULL_HANDLE;
}

void Renderer::recordClear(VkCommandBuffer cmd, RenderTarget& t) const {
  vkCmdFillBuffer(cmd, t.accum.buffer, 0, VK_WHOLE_SIZE, 0);
  vk::computeBarrier(cmd);
}

int Renderer::tileCount(const RenderTarget& t, const RenderSettings& s) const {
  int tile = s.tileSize;
  return ((t.width + tile - 1) / tile) * ((t.height + tile - 1) / tile);
}

void Renderer::recordTile(VkCommandBuffer cmd, RenderTarget& t, uint32_t slot, const RenderSettings& s,
                          int tileIndex, uint32_t sampleBase, uint32_t sampleCount, uint32_t resumeRounds,
                          int primaryTile) {
  // The primary pass leaves every hit to the resume dispatches: they always run.
  bool primary = primaryTile < 0 ? usesPrimaryPass(s) : primaryTile > 0;
  vk::ComputePipeline* p = pipelineFor(primary ? primaryKeyFor(s) : freshKeyFor(s));
  p->bind(cmd, setFor(t, p, slot));
  const uint32_t local = 8;  // render.comp: local_size 8 x 8
  int tile = s.tileSize;
  int tilesX = (t.width + tile - 1) / tile;
  int tx = tileIndex % tilesX, ty = tileIndex / tilesX;
  const glm::ivec2 region = s.region.z > 0 ? glm::ivec2(s.region) : glm::ivec2(0);  // the target's origin
  uint32_t gx = (static_cast<uint32_t>(std::min(tile, t.width - tx * tile)) + local - 1) / local;
  uint32_t gy = (static_cast<uint32_t>(std::min(tile, t.height - ty * tile)) + local - 1) / local;
  if (resumeRounds == kAutoResume) resumeRounds = resumeSeen_ || primary ? kResumeRounds : 0;
  static_assert(kResumeRounds % 2 == 0, "the live bank is bank 0 after no round and after kResumeRounds");
  if (t.writeAov && sampleBase == 0 && sampleCount > 0) {
    // The AOV pass of the tile's pixel-centre rays, then the samples.
    vk::ComputePipeline* a = pipelineFor(aovKeyFor(s));
    a->bind(cmd, setFor(t, a, slot));
    gpu::GpuRenderPush push{};
    push.tileX = static_cast<uint32_t>(region.x + tx * tile);
    push.tileY = static_cast<uint32_t>(region.y + ty * tile);
    a->push(cmd, &push, sizeof(push));
    vkCmdDispatch(cmd, gx, gy, 1);
    vk::computeBarrier(cmd);
  }
  for (uint32_t k = 0; k < sampleCount; ++k) {
    // Records a sample left suspended by the previous one count as truncated (after the
    // previous sample's rounds, bank 0 holds its suspensions).
    recordArgs(cmd, t, 1, 0);
    p->bind(cmd, setFor(t, p, slot));
    gpu::GpuRenderPush push{};
    push.tileX = static_cast<uint32_t>(region.x + tx * tile);
    push.tileY = static_cast<uint32_t>(region.y + ty * tile);
    push.sampleBase = sampleBase + k;
    push.groupStride = groupStrideFor(gx, gy);
    p->push(cmd, &push, sizeof(push));
    vkCmdDispatch(cmd, gx, gy, 1);
    vk::computeBarrier(cmd);
    // The primary pass's hits are resumed by their own variant, which suspends a sample as a
    // restart record; the normal resume variant runs those again, with their whole state.
    for (uint32_t r = 0; r < resumeRounds; ++r) recordResume(cmd, t, slot, s, r % 2, 0.0f, primary && r == 0);
  }
}

void Renderer::recordPixelList(VkCommandBuffer cmd, RenderTarget& t, uint32_t slot, const RenderSettings& s,
                               uint32_t offset, uint32_t count, uint32_t sampleBase, float blend,
                               uint32_t resumeRounds) {
  vk::ComputePipeline* p = pipelineFor(freshKeyFor(s));
  uint32_t rounds = resumeRounds == kAutoResume ? (resumeSeen_ ? kResumeRounds : 0) : resumeRounds;
  recordArgs(cmd, t, 1, 0);
  p->bind(cmd, setFor(t, p, slot));
  // render.comp reads the list in rows of 64 invocations (8 groups of 8 along x).
  gpu::GpuRenderPush push{};
  push.sampleBase = sampleBase;
  push.listOffset = offset;
  push.listCount = count;
  push.blend = blend;
  uint32_t rows = (count + 63) / 64;
  push.groupStride = groupStrideFor(8, (rows + 7) / 8);
  p->push(cmd, &push, sizeof(push));
  vkCmdDispatch(cmd, 8, (rows + 7) / 8, 1);
  vk::computeBarrier(cmd);
  for (uint32_t r = 0; r < rounds; ++r) recordResume(cmd, t, slot, s, r % 2, blend);
}

void Renderer::recordResumeRounds(VkCommandBuffer cmd, RenderTarget& t, uint32_t slot,
                                  const RenderSettings& s, uint32_t rounds, float blend) {
  for (uint32_t r = 0; r < rounds; ++r) recordResume(cmd, t, slot, s, r % 2, blend);
}

RayCounts Renderer::takeRayCounts(RenderTarget& t, bool keepSuspended) const {
  auto* counters = static_cast<uint32_t*>(t.stats.mapped);
  RayCounts r;
  r.primary = counters[gpu::kStatPrimary];
  r.shadow = counters[gpu::kStatShadow];
  r.reflection = counters[gpu::kStatReflection];
  r.refraction = counters[gpu::kStatRefraction];
  r.other = counters[gpu::kStatOther];
  r.truncated = counters[gpu::kStatTruncated];
  if (r.truncated > 0 || (keepSuspended && suspendedSamples(t) > 0)) resumeSeen_ = true;
  std::memset(counters, 0, (keepSuspended ? gpu::kStatPending : gpu::kStatCount) * 4);
  return r;
}

uint32_t Renderer::suspendedSamples(const RenderTarget& t) const {
  return static_cast<const uint32_t*>(t.stats.mapped)[gpu::kStatPending];
}

Result<RenderOutput> Renderer::render(const Camera& camera, const RenderSettings& s, bool aov,
                                      const std::function<void(int, int)>& progress) {
  if (s.wavefront) return renderWavefront(ctx_, *this, camera, s, aov, progress);
  auto wall0 = std::chrono::steady_clock::now();
  if (s.width <= 0 || s.height <= 0) return Error{"render: image size not resolved"};
  if (std::string problem = regionProblem(s); !problem.empty()) return Error{problem};
  const glm::ivec4 region = imageRegion(s);
  int width = region.z - region.x, height = region.w - region.y;  // the target: the region
  size_t pixels = size_t(width) * height;

  auto target = createTarget(width, height, aov);
  if (!target) return target.error();
  gpu::GpuFrame frame = frameFor(camera, s, s.width, s.height);
  setFrame(*target, 0, frame);  // (the AOVs are the target's: recordTile's AOV pass)
  auto timestamps = vk::Timestamps::create(ctx_, 2);
  if (!timestamps) return timestamps.error();

  // Warm-up: lavapipe turns a pipeline into machine code at its first dispatch (0.1-10 s, or
  // about 0.2 s from Mesa's disk cache), inside whatever the timestamps bracket. One workgroup
  // dispatched first keeps that out of gpuMs (it stays in wallMs); the clear of the first
  // timed submission discards its samples.
  // The tiles that take the primary pass (PrimaryPass::Auto: those mostly background).
  std::vector<uint8_t> primaryPlan = primaryTiles(frame, s);
  bool primary = std::find(primaryPlan.begin(), primaryPlan.end(), 1) != primaryPlan.end();
  bool inlineTiles = std::find(primaryPlan.begin(), primaryPlan.end(), 0) != primaryPlan.end();
  vk::submitAndWait(ctx_, [&](VkCommandBuffer cmd) {
    std::vector<KernelKey> keys;
    if (inlineTiles) keys.push_back(freshKeyFor(s));
    if (primary) keys.insert(keys.end(), {primaryKeyFor(s), primaryResumeKeyFor(s), resumeKeyFor(s)});
    if (aov) keys.push_back(aovKeyFor(s));
    for (const KernelKey& key : keys) {
      vk::ComputePipeline* p = pipelineFor(key);
      p->bind(cmd, setFor(*target, p, 0));
      gpu::GpuRenderPush push{};
      // The primary pass's resume variant resumes its hits in bank 0 and the other resume
      // variant what that suspended into bank 1 (restart records): each reads the records it
      // is made for. The counters are zeroed after the warm-up: nothing of it is counted.
      if (key.resume) push.resume = key.primaryPass ? 1 : 2;
      p->push(cmd, &push, sizeof(push));
      vkCmdDispatch(cmd, 1, 1, 1);
      vk::computeBarrier(cmd);
    }
  });
  RenderOutput out;
  out.warmupMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
  takeRayCounts(*target);
  int total = tileCount(*target, s);
  for (int tile = 0; tile < total; ++tile) {
    if (cancelRequested()) {
      releaseTarget(*target);
      return Error{"render interrupted"};
    }
    // One submission per tile and sample, so that no submission runs long enough to trip a
    // watchdog and progress and cancellation are seen between tiles. Samples still suspended
    // after the recorded resume rounds are resumed by further submissions until none is left.
    for (int k = 0; k < s.spp; ++k) {
      vk::submitAndWait(ctx_, [&](VkCommandBuffer cmd) {
        if (tile == 0 && k == 0) {
          timestamps->reset(cmd);
          recordClear(cmd, *target);
          timestamps->write(cmd, 0);
        }
        // No resume round recorded: the resume variant is created (and compiled) only for a
        // render that suspends (about 150 ms of pipeline creation on lavapipe). The primary
        // pass suspends every hit: its rounds are recorded here.
        bool primaryTile = primaryPlan[size_t(tile)] != 0;
        recordTile(cmd, *target, 0, s, tile, static_cast<uint32_t>(k), 1, primaryTile ? kResumeRounds : 0,
                   primaryTile ? 1 : 0);
      });
      auto* counters = static_cast<uint32_t*>(target->stats.mapped);
      uint32_t bank = 0;  // the new samples suspended into bank 0
      // Later tiles (and renders) save whole states where many samples suspend. A sample
      // suspended as a restart record repeats at most one loop budget of its work in the
      // resume variant, where the saving variant's first dispatch compiles it inside the
      // timestamps (about 0.5 s on lavapipe): teapot_s12 at 640x360 with 16 sky rays a hit,
      // one sample of 230,400 suspending, took 918 ms at spp 2 against 384 ms with none.
      if (counters[gpu::kStatPending] >= std::max<size_t>(1, pixels / size_t(total) / kManySuspended))
        resumeSeen_ = true;
      while (counters[gpu::kStatPending + bank] > 0) {
        if (cancelRequested()) {
          releaseTarget(*target);
          return Error{"render interrupted"};
        }
        vk::submitAndWait(ctx_, [&](VkCommandBuffer cmd) {
          for (uint32_t r = 0; r < kResumeRounds; ++r) recordResume(cmd, *target, 0, s, (bank + r) % 2, 0.0f);
        });
        bank = (bank + kResumeRounds) % 2;
        ++out.resumeSubmissions;
      }
      out.rays += takeRayCounts(*target);
    }
    if (progress) progress(tile + 1, total);
  }
  vk::submitAndWait(ctx_, [&](VkCommandBuffer cmd) { timestamps->write(cmd, 1); });
  releaseTarget(*target);

  out.gpuMs = timestamps->valid() ? timestamps->elapsedNs(ctx_, 0, 1) * 1e-6 : -1.0;
  std::vector<glm::vec4> sum = vk::readback<glm::vec4>(ctx_, target->accum, pixels);
  out.color = Image(width, height, 3);
  for (size_t i = 0; i < pixels; ++i) {
    float inv = sum[i].w > 0.0f ? 1.0f / sum[i].w : 0.0f;
    for (int c = 0; c < 3; ++c) out.color.pixels[i * 3 + c] = sum[i][c] * inv;
  }
  if (aov) {
    std::vector<glm::vec4> a = vk::readback<glm::vec4>(ctx_, target->aov, pixels);
    out.depth = Image(width, height, 1);
    out.normal = Image(width, height, 3);
    for (size_t i = 0; i < pixels; ++i) {
      out.depth.pixels[i] = a[i].w;
      for (int c = 0; c < 3; ++c) out.normal.pixels[i * 3 + c] = a[i][c];
    }
  }
  out.wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace whitted
