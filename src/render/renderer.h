// Renderer: the Whitted kernels specialised to a scene and its settings, dispatched in tiles
// into an HDR accumulation buffer (rgb sum, sample count in w), read back as images.
#pragma once

#include <functional>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include "render/gpu_scene.h"
#include "render/image.h"
#include "render/settings.h"
#include "vk/pipeline.h"

namespace whitted {

// Rays actually traced, by kind, and the invocations a driver's loop limit cut short.
struct RayCounts {
  uint64_t primary = 0, shadow = 0, reflection = 0, refraction = 0, other = 0;
  uint64_t truncated = 0;  // invocations whose work was cut (kStatTruncated): never expected
  uint64_t total() const { return primary + shadow + reflection + refraction + other; }
  RayCounts& operator+=(const RayCounts& o) {
    primary += o.primary, shadow += o.shadow, reflection += o.reflection, refraction += o.refraction;
    other += o.other, truncated += o.truncated;
    return *this;
  }
};

struct RenderOutput {
  Image color;   // linear RGB, the average of all samples
  Image depth;   // 1 channel: distance to the first hit along the pixel-centre ray, +inf on a miss
  Image normal;  // 3 channels: world-space shading normal at the first hit, 0 on a miss
  RayCounts rays;
  double gpuMs = -1;               // GPU timestamps around all dispatches, -1 when unavailable
  double wallMs = 0;               // host wall clock of the whole render
  uint64_t resumeSubmissions = 0;  // extra submissions that resumed suspended samples
  double warmupMs = 0;             // wall clock until the warm-up dispatch (pipeline and JIT) finished
};

// The specialization of the render kernel: feature mask and the settings that select code.
struct KernelKey {
  uint32_t features = gpu::kFeatureAll;
  uint32_t shadowMode = gpu::kShadowSoft;
  uint32_t ambientMode = gpu::kAmbientPaper;
  bool resume = false;  // render.comp's resume variant (kResume)
  // The fresh variant suspends samples with their whole state (kSaveState), once this renderer
  // has seen one suspend; until then as restart records (a cheaper kernel on lavapipe).
  bool saveState = false;
  bool aovPass = false;      // render.comp's AOV pass (kAovPass)
  bool primaryPass = false;  // render.comp's primary pass (kPrimaryPass)
  // Entries of render.comp's ray stack (kStackSize, Renderer::freshKeyFor): the depth limit
  // rounded up to a power of two (fewer variants), 1 where no hit has two children.
  uint32_t stackEntries = gpu::kMaxRayDepth;
  bool operator==(const KernelKey&) const = default;
};

// What a sequence of dispatches renders into: the accumulation buffer, AOVs, ray counters, a
// pixel list for frameless updates, and one frame buffer (GpuFrame, read-only in the kernels) per frame in
// flight.
struct RenderTarget {
  int width = 0, height = 0;
  bool writeAov = false;  // recordTile runs the AOV pass before a tile's sample 0
  vk::Buffer accum, aov, stats, pixelList;
  // Suspended samples (render.comp): two banks of contCapacity records, and the indirect
  // arguments of the dispatch that resumes one bank.
  vk::Buffer continuations, resumeArgs;
  uint32_t contCapacity = 0;
  std::vector<vk::Buffer> frames;  // GpuFrame blocks, one per slot
  // Descriptor sets by (pipeline, slot), made on first use.
  struct SetEntry {
    const vk::ComputePipeline* pipeline;
    uint32_t slot;
    VkDescriptorSet set;
  };
  std::vector<SetEntry> sets;
  VkDescriptorSet argsSet = VK_NULL_HANDLE;  // of the resume_args pipeline
};

struct WavefrontKernels;  // render/wavefront.cpp

class Renderer {
 public:
  Renderer(vk::Context& ctx, const CompiledScene& compiled, const GpuScene& scene);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders one image synchronously: clears, dispatches every tile and sample pass, reads
  // back. `aov` also fills depth and normal. `progress(done, total)` is called after each tile.
  // Cancellation (SIGINT/SIGTERM) ends the render with an error.
  Result<RenderOutput> render(const Camera& camera, const RenderSettings& settings, bool aov,
                              const std::function<void(int, int)>& progress = {});

  // ---- Building blocks for interactive use (the viewer) and benchmarks.
  Result<RenderTarget> createTarget(int width, int height, bool aov, uint32_t slots = 1,
                                    uint32_t pixelListEntries = 0);
  gpu::GpuFrame frameFor(const Camera& camera, const RenderSettings& s, int width, int height) const;
  // Writes the frame block of `slot` (host-visible; the slot must not be in use by the GPU).
  void setFrame(RenderTarget& target, uint32_t slot, const gpu::GpuFrame& frame) const;
  // Records clearing the accumulation buffer.
  void recordClear(VkCommandBuffer cmd, RenderTarget& target) const;
  // Records the dispatches of tile `tile` (row-major over tiles of settings.tileSize), adding
  // samples [sampleBase, sampleBase + sampleCount). Each sample is followed by
  // resumeRounds dispatches that resume the samples suspended at the loop budget (a resume
  // with nothing suspended dispatches no workgroup); samples still suspended when the next one
  // begins are counted as truncated. render() instead resumes until none is left.
  // kAutoResume: no rounds (and no resume pipeline to create and compile) until a sample of
  // this renderer was left suspended, kResumeRounds from then on.
  static constexpr uint32_t kResumeRounds = 2;
  // render() switches to the fresh variant that saves whole states once a tile suspends one
  // sample in this many of its pixels (kSaveState, resumeSeen_).
  static constexpr size_t kManySuspended = 64;
  static constexpr int kRecordTile = 128;  // a target's records cover a tile of this edge
  static constexpr uint32_t kAutoResume = ~0u;
  // `primary`: the tile takes the primary pass (1), not (0), or as usesPrimaryPass says (-1).
  void recordTile(VkCommandBuffer cmd, RenderTarget& target, uint32_t slot, const RenderSettings& s, int tile,
                  uint32_t sampleBase, uint32_t sampleCount, uint32_t resumeRounds = kAutoResume,
                  int primary = -1);
  // Records a frameless update: pixels [offset, offset + count) of the target's pixel list
  // (the frame of `slot` must carry kFrameFlagPixelList), blended with weight `blend`, then
  // resumeRounds resume rounds (kAutoResume as recordTile's).
  void recordPixelList(VkCommandBuffer cmd, RenderTarget& target, uint32_t slot, const RenderSettings& s,
                       uint32_t offset, uint32_t count, uint32_t sampleBase, float blend,
                       uint32_t resumeRounds = kAutoResume);
  // Records `rounds` (even) resume rounds of the samples an earlier submission left suspended
  // (suspendedSamples), blended with weight `blend`: a caller that cannot wait for the device
  // between rounds (the viewer's frames) resumes them in its next submission, as render() does.
  void recordResumeRounds(VkCommandBuffer cmd, RenderTarget& target, uint32_t slot, const RenderSettings& s,
                          uint32_t rounds, float blend);
  int tileCount(const RenderTarget& target, const RenderSettings& s) const;
  // Frees the target's descriptor sets (before the target is destroyed, when the renderer
  // outlives it).
  void releaseTarget(RenderTarget& target);
  // Reads the ray counters and zeroes them (after the GPU finished the work counted), and the
  // counts of suspended samples with them unless `keepSuspended`: then the next submission
  // resumes those samples (recordResumeRounds), or counts them as truncated when it begins a
  // new one (the viewer, whose frames end with samples suspended).
  RayCounts takeRayCounts(RenderTarget& target, bool keepSuspended = false) const;
  // Samples left suspended after the last finished submission's even number of resume rounds.
  uint32_t suspendedSamples(const RenderTarget& target) const;

  // The kernel key of the settings (features, shadow and ambient modes), and the megakernel's
  // keys, which add the ray stack's size: its fresh variant (saveState once this renderer has
  // seen a sample suspend), its resume variant and its AOV pass.
  KernelKey keyFor(const RenderSettings& s) const;
  KernelKey freshKeyFor(const RenderSettings& s) const;
  KernelKey resumeKeyFor(const RenderSettings& s) const;
  KernelKey aovKeyFor(const RenderSettings& s) const;      // the AOV pass (recordTile)
  KernelKey primaryKeyFor(const RenderSettings& s) const;  // the primary pass (recordTile)
  // The resume variant of the primary pass's records (hits, restarts).
  KernelKey primaryResumeKeyFor(const RenderSettings& s) const;
  // Whether recordTile traces the tile's camera rays in the primary pass by default: asked for
  // (PrimaryPass::On), and every hit of a tile has a continuation record to wait in (tiles of
  // at most 128 x 128 pixels: a target holds that many, or its whole image).
  static bool usesPrimaryPass(const RenderSettings& s);
  // The tiles (row-major) that take the primary pass in a frame of `frame`'s camera and size:
  // none, all (On), or with PrimaryPass::Auto those that the upper boxes of the scene's BVH
  // cover less than kAutoPrimaryCoverage of (render/coverage.h).
  std::vector<uint8_t> primaryTiles(const gpu::GpuFrame& frame, const RenderSettings& s) const;
  static constexpr float kAutoPrimaryCoverage = 0.25f;
  vk::ComputePipeline* pipelineFor(const KernelKey& key);
  // Whether recording the settings' frame (recordTile, recordPixelList) needs no pipeline to
  // be created. If one is missing, its creation starts on a worker thread (one at a time) and
  // false is returned: a viewer then keeps handling its window instead of freezing in
  // pipelineFor for the second or so lavapipe takes to create the megakernel's pipeline.
  // autoPrimary: with PrimaryPass::Auto, the last frame had tiles for the primary pass.
  // resumes: the frame records resume rounds even before a sample suspended (the viewer's climb).
  bool kernelsReady(const RenderSettings& s, bool autoPrimary = false, bool resumes = false);
  // Whether the primary pass's variants (and the resume variant it needs) are created: with
  // PrimaryPass::Auto a viewer's tiles take the pass only from then on (kernelsReady creates
  // them in the background once a frame has tiles for it).
  bool primaryReady(const RenderSettings& s) const;
  // The wavefront's pipelines for a key, created on first use and kept (render/wavefront.cpp).
  WavefrontKernels& wavefrontKernels(const KernelKey& key);
  const CompiledScene& compiled() const { return compiled_; }
  const GpuScene& gpuScene() const { return scene_; }

 private:
  VkDescriptorSet setFor(RenderTarget& target, const vk::ComputePipeline* p, uint32_t slot);
  vk::ComputePipeline* argsPipeline();
  // The bookkeeping dispatch of resume_args.comp (mode 0: prepare resuming `bank`; 1: begin a
  // sample, counting records still live in `bank` as truncated).
  void recordArgs(VkCommandBuffer cmd, RenderTarget& t, uint32_t mode, uint32_t bank);
  // One resume round: the arguments, then the resume dispatch of `bank` (`primary`: of the
  // primary pass's records).
  void recordResume(VkCommandBuffer cmd, RenderTarget& t, uint32_t slot, const RenderSettings& s,
                    uint32_t bank, float blend, bool primary = false);

  vk::Context& ctx_;
  const CompiledScene& compiled_;
  const GpuScene& scene_;
  vk::PipelineDesc descFor(const KernelKey& key) const;
  vk::ComputePipeline* cached(const KernelKey& key) const;  // null when not created yet

  std::vector<std::pair<KernelKey, std::unique_ptr<vk::ComputePipeline>>> pipelines_;
  // The pipeline kernelsReady is creating on a worker thread, and its key.
  KernelKey pendingKey_;
  std::future<Result<vk::ComputePipeline>> pending_;
  std::unique_ptr<vk::ComputePipeline> args_;
  // A sample suspended (render() saw a record pending, or takeRayCounts one left suspended).
  mutable bool resumeSeen_ = false;
  std::vector<std::pair<KernelKey, std::unique_ptr<WavefrontKernels>>> wavefront_;
};

// Image size from the settings, else the scene's, else 640x480.
glm::ivec2 resolveSize(const Scene& scene, const RenderSettings& s);

}  // namespace whitted
