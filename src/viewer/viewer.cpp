// The viewer's frame loop: each frame the render kernel adds samples to the HDR accumulation
// buffer (or, in frameless mode, updates a quasi-random subset of its pixels: frameless.h), the
// present pass tone-maps it into the acquired swapchain image (present.h), and the window's keys
// change the knobs while the camera rig follows the mouse and the fly keys (camera_rig.h).
//
// Frames in flight: two, each with its command buffer, fence, image-acquired semaphore, frame
// uniform slot of the render target and texel buffer; one "render finished" semaphore per
// swapchain image (vk/swapchain.h). The accumulation buffer is shared by both frames: every
// frame begins with a barrier, so on the one queue its work runs after the previous frame's.
#include "viewer/viewer.h"

#include <GLFW/glfw3.h>
#include <vulkan/vulkan.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "render/image.h"
#include "util/cancel.h"
#include "util/stats.h"
#include "viewer/capture.h"
#include "viewer/frameless.h"
#include "viewer/present.h"
#include "vk/buffer.h"
#include "vk/swapchain.h"
#include "vk/vk_check.h"

namespace whitted::viewer {

namespace {

using Clock = std::chrono::steady_clock;

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Eighths from a quarter: a step of at most 1.56x in pixels (0.5 -> 0.625), so that a scene whose
// cheapest rung holds the rate at a scale of 0.6 is not rendered at 0.25 (Sponza at 640x360 did,
// at 52 fps against the 20 asked for, when the steps were quarters).
constexpr float kScales[] = {0.25f, 0.375f, 0.5f, 0.625f, 0.75f, 0.875f, 1.0f};
constexpr int kScaleCount = int(sizeof(kScales) / sizeof(kScales[0]));
constexpr int kFullScale = kScaleCount - 1;
constexpr int kMaxSppPerFrame = 64;

// ---- The viewer ---------------------------------------------------------------------------

struct FrameSlot {
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  vk::Fence fence;
  vk::Semaphore acquired;
  vk::Buffer texels;  // present.comp output at the swapchain size
  VkDescriptorSet presentSet = VK_NULL_HANDLE;
  bool pending = false;  // submitted, fence not yet waited for
};

class Viewer {
 public:
  Viewer(vk::Context& ctx, vk::Swapchain& swapchain, Renderer& renderer, ScenePlayer* player,
         Display& display, const CameraRig& rig, const RenderSettings& settings, const ViewOptions& options,
         std::string sceneName)
      : ctx_(ctx),
        swapchain_(swapchain),
        renderer_(renderer),
        player_(player && player->animated() ? player : nullptr),
        display_(display),
        window_(display.window()),
        events_(display.events()),
        rig_(rig),
        settings_(settings),
        options_(options),
        sceneName_(std::move(sceneName)) {
    scripted_ = options.frames > 0 && !options.accumulate && !options.untilReference;
    frameless_ = options.frameless;
    scaleIndex_ = kFullScale;
    for (int i = 0; i < kScaleCount; ++i)
      if (std::abs(kScales[i] - options.scale) < 1e-3f) scaleIndex_ = i;
    scale_ = options.scale;
    if (!scripted_) settings_.spp = std::clamp(settings_.spp, 1, kMaxSppPerFrame);
    playing_ = player_ && !options.paused;
    if (player_) time_ = firstTime_ = player_->time();
    userSettings_ = settings_;
    autoRung_ = options.targetFps > 0.0 && (!options.rungs.empty() || options.reference);
    baseScaleIndex_ = scaleIndex_;
    rungUse_.assign(options.rungs.size(), 0);
    // The first rung for moving frames: the highest predicted to hold the rate, else the cheapest.
    for (size_t i = 0; i < options.rungs.size(); ++i)
      if (options.rungs[i].predictedMs <= 1000.0 / options.targetFps) rung_ = static_cast<int>(i);
    rung_ = std::max(rung_, 0);
    // No rung predicted to hold it: the largest resolution scale at which the cheapest is (its
    // time taken as proportional to the pixels), else the smallest.
    if (autoRung_ && !options.rungs.empty() && options.rungs[0].predictedMs > 1000.0 / options.targetFps) {
      const double need = 1000.0 / options.targetFps / options.rungs[0].predictedMs;
      scaleIndex_ = 0;
      for (int i = 0; i < kScaleCount; ++i)
        if (kScales[i] <= options.scale &&
            double(kScales[i] * kScales[i]) / (options.scale * options.scale) <= need)
          scaleIndex_ = i;
      scale_ = kScales[scaleIndex_];
    }
  }

  ~Viewer() {
    // Closing mid-frame: nothing may be destroyed while the device still uses it.
    vkDeviceWaitIdle(ctx_.device);
    renderer_.releaseTarget(target_);
    for (FrameSlot& f : slots_) freeSet(f);
    for (FrameSlot& f : slots_)
      if (f.cmd) vkFreeCommandBuffers(ctx_.device, pool_, 1, &f.cmd);
  }

  Status init() {
    Status pass = present_.create(ctx_);
    if (!pass) return pass;

    VkCommandPoolCreateInfo cpi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    cpi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    cpi.queueFamilyIndex = ctx_.queueFamily;
    VkCommandPool pool;
    VK_CHECK(vkCreateCommandPool(ctx_.device, &cpi, nullptr, &pool));
    pool_ = vk::CommandPool(ctx_.device, pool);
    for (FrameSlot& f : slots_) {
      VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
      ai.commandPool = pool_;
      ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
      ai.commandBufferCount = 1;
      VK_CHECK(vkAllocateCommandBuffers(ctx_.device, &ai, &f.cmd));
      VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
      fi.flags = VK_FENCE_CREATE_SIGNALED_BIT;
      VkFence fence;
      VK_CHECK(vkCreateFence(ctx_.device, &fi, nullptr, &fence));
      f.fence = vk::Fence(ctx_.device, fence);
      VkSemaphoreCreateInfo si{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
      VkSemaphore s;
      VK_CHECK(vkCreateSemaphore(ctx_.device, &si, nullptr, &s));
      f.acquired = vk::Semaphore(ctx_.device, s);
    }
    return rebuild();
  }

  // The frame loop. Returns the exit code.
  int run() {
    auto last = Clock::now();
    auto titleTime = last;
    Clock::time_point steadyStart{};
    double titleRays = 0.0;
    int titleFrames = 0;
    inLoop_ = true;
    lastPoll_ = Clock::now();
    while (!glfwWindowShouldClose(window_) && !cancelRequested()) {
      if (options_.frames > 0 && frame_ >= options_.frames) break;
      // --until-reference: the frame after the one that completed the reference presented it
      // (and took the screenshot).
      if (options_.untilReference && climb_.reached && frame_ > climb_.doneFrame + 1) break;
      pollEvents();
      int fbw = 0, fbh = 0;
      glfwGetFramebufferSize(window_, &fbw, &fbh);
      if (fbw == 0 || fbh == 0 || glfwGetWindowAttrib(window_, GLFW_ICONIFIED)) {  // nothing to present to
        glfwWaitEvents();
        lastPoll_ = Clock::now();  // waiting for events is handling them
        continue;
      }
      auto now = Clock::now();
      float dt = static_cast<float>(std::min(msBetween(last, now), 250.0) * 1e-3);
      last = now;
      handleInput(dt);
      if (playing_) playDt_ += dt;
      else playDt_ = 0.0;
      if (events_.resized) {
        events_.resized = false;
        if (!recreate()) break;
      }

      if (!renderer_.kernelsReady(settings_, autoPrimaryTiles_, climbing_)) {
        // A knob change's kernel is being created on a worker thread: the last frame stays on
        // screen and the window's events are handled until it is ready.
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      FrameSlot& f = slots_[slot_];
      waitSlot(f);
      uint32_t image = 0;
      // A short timeout: a hidden window may hold its images back; events are polled meanwhile.
      VkResult r = swapchain_.acquire(f.acquired, &image, 100'000'000ull);
      if (r == VK_TIMEOUT || r == VK_NOT_READY) continue;
      if (r == VK_ERROR_OUT_OF_DATE_KHR) {
        if (!recreate()) break;
        continue;
      }
      bool stale = r == VK_SUBOPTIMAL_KHR;
      if (options_.frames > 0 && frame_ + 1 == options_.frames && !options_.screenshot.empty() &&
          captureSlot_ < 0)
        capturePath_ = options_.screenshot;
      if (options_.untilReference && climb_.reached && frame_ == climb_.doneFrame + 1 &&
          !options_.screenshot.empty() && captureSlot_ < 0)
        capturePath_ = options_.screenshot;
      bool capture = !capturePath_.empty() && captureSlot_ < 0;
      // The animation moves on: to the pose prepared while the last frame rendered, or by the
      // time since the last frame was recorded.
      if (player_ && player_->prepared()) {
        commitPrepared();
        playDt_ = playing_ ? playDt_ - preparedStep_ : 0.0;  // what the guess missed, played next
      } else if (playing_) {
        advance(playDt_);
        playDt_ = 0.0;
      }
      record(f, image, capture);
      if (capture) captureSlot_ = static_cast<int>(slot_);
      submit(f, image);
      // While it renders, the host poses the next frame (ScenePlayer::prepare: the scene, its
      // BVH refitted or rebuilt, lights and media), one frame interval on; the upload waits for
      // the frame (commitPrepared).
      if (playing_) prepareNext();
      // The frame is waited for before it is presented, handling window events meanwhile:
      // lavapipe's present copies the image on the CPU and blocks until the frame is done (and
      // a knob change's first frame includes seconds of kernel compilation), which froze the
      // window for as long. The price elsewhere is one frame in flight instead of two.
      waitSlot(f);
      r = swapchain_.present(image);
      if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR || stale) events_.resized = true;
      if (climb_.inFrame) afterClimbFrame(msBetween(now, Clock::now()));

      // Frame time: the interval between frame starts, which with frames in flight is the
      // throughput once the pipeline is full. Frame 0 (kernel compilation) is excluded.
      double ms = msBetween(frameStart_, now);
      frameStart_ = now;
      if (frame_ >= 2) frameMs_ = frameMs_ > 0.0 ? 0.7 * frameMs_ + 0.3 * ms : ms;
      if (frame_ >= 2 && (options_.frames > 0 || options_.untilReference)) frameTimes_.push_back(ms);
      if (frame_ == 1) steadyStart = now;
      if (frameless_ && frame_ >= 2)
        perFrame_ = adaptPixelCount(perFrame_, frameMs_, options_.targetMs, kFramelessMinPixels, listSize());
      if (frame_ >= 1) adaptRung(ms);
      ++frame_;
      slot_ = (slot_ + 1) % 2;

      ++titleFrames;
      double sinceTitle = msBetween(titleTime, Clock::now());
      if (sinceTitle > 500.0) {
        double rays = double(rays_.total()) - titleRays;
        titleRays = double(rays_.total());
        updateTitle(sinceTitle / titleFrames, rays / (sinceTitle * 1e3));
        titleTime = Clock::now();
        titleFrames = 0;
      }
    }
    inLoop_ = false;
    vkDeviceWaitIdle(ctx_.device);
    for (FrameSlot& f : slots_) waitSlot(f);
    int rc = finishCapture() && !captureFailed_ ? 0 : 1;
    std::printf(
        "whitted view: longest wait for a frame %.0f ms, longest time without handling window events %.0f "
        "ms\n",
        waitMs_, stallMs_);
    if (climbing_ && !climb_.reached && (options_.frames > 0 || options_.untilReference))
      std::printf("whitted view: still: reference %s after %.1f s (%d frames, %s), not reached\n",
                  climbProgress().c_str(), msBetween(climb_.start, Clock::now()) * 1e-3, climb_.frames,
                  climbPace().c_str());
    if (options_.frames > 0 || options_.untilReference) {
      auto end = Clock::now();
      double total = frame_ > 1 ? msBetween(steadyStart, end) : msBetween(frameStart_, end);
      int counted = std::max(1, frame_ - 1);
      double avg = total / counted;
      std::printf(
          "whitted view: %s, %d frames at %ux%u (render %dx%d), %s, average %.2f ms/frame over "
          "the last %d (%.1f fps), %.2f Mrays/s, present mode %s\n",
          sceneName_.c_str(), frame_, swapchain_.extent().width, swapchain_.extent().height, target_.width,
          target_.height, frameless_ ? "frameless" : "full frames", avg, counted, 1000.0 / avg,
          double(rays_.total()) / std::max(frame_, 1) / (avg * 1e3),
          vk::presentModeName(swapchain_.presentMode()));
      if (!frameTimes_.empty()) {
        const double med = median(frameTimes_);
        std::printf(
            "whitted view: median frame interval %.2f ms (%.1f fps) over %zu frames after the first two\n",
            med, 1000.0 / med, frameTimes_.size());
      }
      if (frameless_) std::printf("whitted view: frameless, %u pixels per frame at the end\n", perFrame_);
      if (options_.targetFps > 0.0 && !options_.rungs.empty()) {
        std::string used;
        for (size_t i = 0; i < rungUse_.size(); ++i)
          if (rungUse_[i] > 0)
            used += (used.empty() ? "" : "; ") + options_.rungs[i].name + ": " + std::to_string(rungUse_[i]) +
                    " frames";
        std::string scales;
        for (int i = 0; i < kScaleCount; ++i)
          if (scaleUse_[size_t(i)] > 0)
            scales += (scales.empty() ? "" : ", ") + std::to_string(scaleUse_[size_t(i)]) + " at " +
                      std::to_string(kScales[i]).substr(0, 5);
        std::printf(
            "whitted view: target %.4g fps: moving frames by rung: %s%s; lowest scale %.2f; by scale: %s\n",
            options_.targetFps, used.empty() ? "none" : used.c_str(),
            autoRung_ ? "" : " (a knob key took over)", lowestScale_,
            scales.empty() ? "none" : scales.c_str());
      }
      if (poses_ > 0)
        std::printf(
            "whitted view: animation played from %.3f to %.3f s, %d poses, %.2f ms per pose (pose, BVH, "
            "upload)\n",
            firstTime_, time_, poses_, poseTotalMs_ / poses_);
    }
    return rc;
  }

 private:
  uint32_t listSize() const { return static_cast<uint32_t>(target_.width * target_.height); }

  void freeSet(FrameSlot& f) { present_.freeSet(ctx_, f.presentSet); }

  // Handles the window's events, and keeps the longest interval without doing so.
  void pollEvents() {
    auto now = Clock::now();
    stallMs_ = std::max(stallMs_, msBetween(lastPoll_, now));
    lastPoll_ = now;
    glfwPollEvents();
  }

  // Waits for a frame slot's commands. In the frame loop the window's events are handled every
  // few milliseconds meanwhile, so that the window stays responsive while the device works:
  // lavapipe compiles a new kernel variant (a knob change) inside the first dispatch, for
  // seconds, and the frame that dispatches it is waited for here. The events are only queued
  // (InputEvents), so handling them here changes nothing of the frame in flight.
  void waitSlot(FrameSlot& f) {
    if (!f.pending) return;
    VkFence fence = f.fence;
    auto start = Clock::now();
    VkResult r = VK_TIMEOUT;
    for (;;) {
      r = vkWaitForFences(ctx_.device, 1, &fence, VK_TRUE, inLoop_ ? 10'000'000ull : 10'000'000'000ull);
      if (r != VK_TIMEOUT || msBetween(start, Clock::now()) >= 10'000.0) break;
      pollEvents();
    }
    waitMs_ = std::max(waitMs_, msBetween(start, Clock::now()));
    if (r == VK_TIMEOUT) throw vk::VulkanError("the device did not finish a frame within 10 s", r);
    VK_CHECK(r);
    f.pending = false;
    RayCounts counts = renderer_.takeRayCounts(target_, true);  // a climb resumes them next frame
    rays_ += counts;
    lastTruncated_ = counts.truncated;
    if (captureSlot_ == static_cast<int>(&f - slots_)) finishCapture();
  }

  // Writes the captured frame, once its commands finished. False when the file failed.
  bool finishCapture() {
    if (captureSlot_ < 0) return true;
    captureSlot_ = -1;
    VkExtent2D e = captureExtent_;
    Image img = fromTexels(static_cast<const uint32_t*>(readback_.mapped), int(e.width), int(e.height),
                           swapchain_.bgra());
    std::string path = capturePath_;
    capturePath_.clear();
    Status st = writePng(path, img);
    if (!st) {
      std::fprintf(stderr, "whitted: %s\n", st.error().message.c_str());
      captureFailed_ = true;
      return false;
    }
    std::fprintf(stderr, "whitted: saved %s (%ux%u)\n", path.c_str(), e.width, e.height);
    return true;
  }

  // Rebuilds what depends on the window or render size: the render target (restarting
  // accumulation), the texel buffers and the readback buffer. The device must be idle.
  Status rebuild() {
    renderer_.releaseTarget(target_);
    for (FrameSlot& f : slots_) freeSet(f);
    VkExtent2D e = swapchain_.extent();
    int rw = std::max(1, static_cast<int>(std::lround(e.width * scale_)));
    int rh = std::max(1, static_cast<int>(std::lround(e.height * scale_)));
    target_ = RenderTarget{};
    auto t = renderer_.createTarget(rw, rh, false, 2, static_cast<uint32_t>(rw * rh));
    if (!t) return t.error();
    target_ = std::move(t.value());
    listUploaded_ = false;
    size_t bytes = size_t(e.width) * e.height * 4;
    for (FrameSlot& f : slots_) {
      auto b = vk::createBuffer(ctx_, bytes, 0, vk::MemoryKind::DeviceLocal);
      if (!b) return b.error();
      f.texels = std::move(b.value());
      f.presentSet = present_.makeSet(ctx_, target_.accum, f.texels);
    }
    auto rb = vk::createBuffer(ctx_, bytes, 0, vk::MemoryKind::HostVisible);
    if (!rb) return rb.error();
    readback_ = std::move(rb.value());
    targetNew_ = true;
    perFrame_ = std::max(kFramelessMinPixels, listSize() / 16);
    return okStatus();
  }

  void ensureList() {
    if (listUploaded_) return;
    std::vector<uint32_t> list =
        framelessOrder(target_.width, target_.height, kFramelessChunk, settings_.seed);
    vk::uploadBytes(ctx_, target_.pixelList, list.data(), list.size() * 4);
    listUploaded_ = true;
    position_ = 0;
    freshEnd_ = listSize();
  }

  // After OUT_OF_DATE, SUBOPTIMAL or a resize. False when the window closed while minimised.
  bool recreate() {
    int w = 0, h = 0;
    glfwGetFramebufferSize(window_, &w, &h);
    while ((w == 0 || h == 0) && !glfwWindowShouldClose(window_)) {
      glfwWaitEvents();
      lastPoll_ = Clock::now();
      glfwGetFramebufferSize(window_, &w, &h);
    }
    if (glfwWindowShouldClose(window_)) return false;
    vkDeviceWaitIdle(ctx_.device);
    for (FrameSlot& f : slots_) waitSlot(f);
    Status st = swapchain_.recreate({static_cast<uint32_t>(w), static_cast<uint32_t>(h)});
    if (!st) throw std::runtime_error(st.error().message);
    st = rebuild();
    if (!st) throw std::runtime_error(st.error().message);
    return true;
  }

  void restart() { restart_ = true; }

  // Playback: the scene's time moves on by dt (looping over the keyframes' span when it has an
  // end), or to `time` when stepping.
  void advance(double dt) { poseAt(playedOn(dt)); }

  // The time dt after the current one, looped over the keyframes' span when it has an end.
  double playedOn(double dt) const {
    double t = time_ + dt;
    double a = player_->start(), b = player_->end();
    if (std::isfinite(b) && b > a && t > b) t = a + std::fmod(t - a, b - a);
    return t;
  }

  // The host's half of the next frame's pose: as far on as the wall time not yet played
  // (playDt_) and one frame interval more (the last ones' average: until the next frame starts).
  void prepareNext() {
    double ahead = frameMs_ > 0.0 ? std::min(frameMs_, 250.0) * 1e-3 : 1.0 / kStepFps;
    double step = std::clamp(playDt_ + ahead, 0.0, 0.25);
    double t = playedOn(step);
    if (t == time_) return;
    Status st = player_->prepare(t);
    if (!st) throw std::runtime_error(st.error().message);
    preparedTime_ = t;
    preparedStep_ = step;
  }

  // The device's half of the prepared pose (poseAt's conditions: no frame in flight).
  void commitPrepared() {
    vkDeviceWaitIdle(ctx_.device);
    for (FrameSlot& f : slots_) waitSlot(f);
    Status st = player_->commit();
    if (!st) throw std::runtime_error(st.error().message);
    posed(preparedTime_);
  }

  // Poses the scene at t: the frames in flight finish first (they read the geometry buffers
  // that the pose replaces), the target's descriptor sets are made anew, accumulation
  // restarts, and the camera follows the scene's until the user moves it.
  void poseAt(double t) {
    if (!player_ || (t == time_ && !player_->prepared())) return;
    Status st = player_->prepare(t);
    if (!st) throw std::runtime_error(st.error().message);
    preparedTime_ = t;
    commitPrepared();
  }

  // After a pose's upload: the target's sets made anew, the figures kept, accumulation
  // restarted, the camera following the scene's.
  void posed(double t) {
    renderer_.releaseTarget(target_);
    time_ = t;
    poseMs_ = player_->lastPoseMs();
    poseTotalMs_ += poseMs_;
    ++poses_;
    const Scene& scene = player_->scene();
    if (followCamera_ && scene.hasCamera) rig_.camera = rig_.home = scene.camera;
    restart();
  }

  void handleInput(float dt) {
    std::vector<int> keys;
    keys.swap(events_.keys);
    bool changed = false;
    // A knob key takes over from the rung choice: the keys change the user's settings.
    for (int key : keys)
      if (autoRung_ && ((key >= GLFW_KEY_1 && key <= GLFW_KEY_7) || key == GLFW_KEY_LEFT_BRACKET ||
                        key == GLFW_KEY_RIGHT_BRACKET || key == GLFW_KEY_MINUS || key == GLFW_KEY_EQUAL)) {
        autoRung_ = climbing_ = false;
        settings_ = userSettings_;
        changed = true;
      }
    for (int key : keys) {
      switch (key) {
        case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(window_, GLFW_TRUE); break;
        case GLFW_KEY_1: settings_.shadows = ShadowMode::Hard, changed = true; break;
        case GLFW_KEY_2: settings_.shadows = ShadowMode::Soft, changed = true; break;
        case GLFW_KEY_3: settings_.shadows = ShadowMode::Area, changed = true; break;
        case GLFW_KEY_4: settings_.ambient = AmbientMode::Constant, changed = true; break;
        case GLFW_KEY_5: settings_.ambient = AmbientMode::Paper, changed = true; break;
        case GLFW_KEY_6: settings_.ambient = AmbientMode::Exact, changed = true; break;
        case GLFW_KEY_7: settings_.ambient = AmbientMode::Traced, changed = true; break;
        case GLFW_KEY_LEFT_BRACKET:
          settings_.maxDepth = std::max(0, settings_.maxDepth - 1), changed = true;
          break;
        case GLFW_KEY_RIGHT_BRACKET:
          settings_.maxDepth = std::min(int(gpu::kMaxRayDepth), settings_.maxDepth + 1), changed = true;
          break;
        case GLFW_KEY_MINUS: settings_.spp = std::max(1, settings_.spp / 2), changed = true; break;
        case GLFW_KEY_EQUAL:
          settings_.spp = std::min(kMaxSppPerFrame, settings_.spp * 2), changed = true;
          break;
        case GLFW_KEY_COMMA:
        case GLFW_KEY_PERIOD: {
          int i = std::clamp(scaleIndex_ + (key == GLFW_KEY_PERIOD ? 1 : -1), 0, kFullScale);
          if (i != scaleIndex_ || std::abs(scale_ - kScales[i]) > 1e-3f) setScale(i);
          break;
        }
        case GLFW_KEY_M: frameless_ = !frameless_, changed = true; break;
        case GLFW_KEY_P:
          if (capturePath_.empty()) capturePath_ = screenshotName();
          break;
        case GLFW_KEY_F: rig_.frameAll(float(target_.width) / float(target_.height)), changed = true; break;
        case GLFW_KEY_R: rig_.camera = rig_.home, changed = true; break;
        case GLFW_KEY_SPACE:
          if (player_) playing_ = !playing_;
          break;
        case GLFW_KEY_LEFT:
        case GLFW_KEY_RIGHT:
          if (player_) {
            playing_ = false;
            poseAt(time_ + (key == GLFW_KEY_RIGHT ? 1.0 : -1.0) / kStepFps);
          }
          break;
        default: break;
      }
    }

    // The camera: mouse drags since the last frame, scroll, the fly keys, the scripted orbit.
    bool moved = rig_.apply(display_.rigInput(), dt);
    if (options_.orbitDegPerS != 0.0) {
      const float yaw = static_cast<float>(glm::radians(options_.orbitDegPerS) * dt);
      rig_.camera.from = rig_.camera.at + turn(rig_.camera.from - rig_.camera.at, rig_.up(), yaw, 0.0f);
      moved = true;
    }
    if (moved) changed = true, followCamera_ = false;
    // The camera or the scene's objects (a playing animation) move.
    const bool moving = moved || (player_ && playing_);
    if (autoRung_) {
      // Moving: the rung that holds the rate (one sample a frame), at the scale it last held
      // it at; still: the reference rung, accumulated up to its samples (startClimb), or where
      // it cannot be (no reference, frameless mode, scripted frames) the settings given,
      // accumulating from a restart.
      if (moving) {
        climbing_ = false;
        if (climbScaled_) setScale(movingScaleIndex_), climbScaled_ = false;
        settings_ = options_.rungs.empty() ? userSettings_ : options_.rungs[size_t(rung_)].s;
      } else if (climbing_ && !canClimb()) {
        climbing_ = false, settings_ = userSettings_, changed = true;
      } else if (!climbing_ && canClimb()) {
        startClimb(), changed = true;
      } else if (moving_ && !climbing_) {
        settings_ = userSettings_, changed = true;
      }
    }
    if (!autoRung_) userSettings_ = settings_;
    moving_ = moving;
    if (changed) {
      restart();
      climb_.start = Clock::now();  // still from now on
    }
  }

  // ---- Climbing to the reference when still ---------------------------------------------
  //
  // When nothing moves the viewer renders the scene's reference rung and accumulates it frame
  // after frame until the pixels have its samples per pixel; then frames only present. The
  // samples are those `render --quality reference` takes (frame.spp = the reference's spp,
  // sample k of every pixel before sample k + 1, the same seed), so the image reached is that
  // render's, not one like it (the order has a price too: render's strata are row-major, so
  // until the last row of strata the pixels' samples lean to one side of the pixel, by up to
  // half a pixel at first). The rungs between the moving rung and the reference are not
  // climbed: every sample of another rung is a sample of another image (another depth and
  // cutoff) or a noisier one (fewer light and sky rays), which the reference's image would
  // have to discard or outweigh, so the fastest way to it is to spend every still frame on
  // its own samples from the first. The price is the first seconds: a few reference samples
  // per pixel are noisier in the pixel's area than many samples of a cheap rung would be
  // (docs/quality.md, "Still: climbing to the reference").
  //
  // A frame's work is a run of (sample, pixel) units in the order of the frameless pixel list
  // (seeded 64-pixel chunks of a Hilbert curve, so a run's cost is about proportional to its
  // length wherever it starts), sized to the frame budget from the measured time per unit of
  // the previous still frames. A pixel's first sample replaces what the moving frames left,
  // so the image fills in over the last moving frame instead of black. Samples that suspend
  // (render.comp's loop budget: the reference's 256 shadow and sky rays a hit suspend a sample
  // some 20 times) are resumed by the rounds after each run; those still suspended at the end
  // of a frame are resumed by the next frame before it begins new ones, and the rounds per run
  // double (up to kMaxClimbRounds) whenever a frame ends with some.

  bool canClimb() const { return autoRung_ && options_.reference && !frameless_ && !scripted_; }

  void startClimb() {
    climbing_ = true;
    settings_ = *options_.reference;
    // The reference is the image at the scale asked for: a scale the moving frames lowered is
    // restored (and taken again when the camera moves).
    if (scaleIndex_ == baseScaleIndex_) return;
    movingScaleIndex_ = scaleIndex_;
    climbScaled_ = true;
    setScale(baseScaleIndex_);
  }

  uint64_t climbTotal() const { return uint64_t(settings_.spp) * listSize(); }

  // "37.5/64 spp": the samples per pixel so far, of the reference's.
  std::string climbProgress() const {
    char text[48];
    std::snprintf(text, sizeof text, "%.1f/%d spp", double(climb_.units) / std::max(listSize(), 1u),
                  settings_.spp);
    return text;
  }

  // "1536 pixel samples a frame, 32 resume rounds a run": the climb's pace at the end.
  std::string climbPace() const {
    char text[96];
    std::snprintf(text, sizeof text, "%llu pixel samples a frame, %u resume rounds a run",
                  static_cast<unsigned long long>(climb_.chunk), climb_.rounds);
    return text;
  }

  // Records a still frame's work of the climb (frame: this frame's uniform block, not yet set).
  void recordClimb(VkCommandBuffer cmd, uint32_t slot, gpu::GpuFrame frame) {
    ensureList();
    if (targetNew_) renderer_.recordClear(cmd, target_);
    if (targetNew_ || restart_) {
      climb_.units = 0;
      climb_.drain = climb_.reached = false;
      climb_.frames = 0;
      climb_.emaMs = climb_.emaUnits = 0.0;
    }
    frame.spp = static_cast<uint32_t>(settings_.spp);
    frame.flags |= gpu::kFrameFlagPixelList;
    renderer_.setFrame(target_, slot, frame);
    climb_.inFrame = true;
    climb_.frameUnits = 0;
    // Samples left suspended by a frame of another kind, or by a climb given up, are counted as
    // truncated when the first run begins: expected, not a sign of too few rounds.
    climb_.expectedTruncated = climb_.drain ? 0u : renderer_.suspendedSamples(target_);
    if (climb_.drain) {
      renderer_.recordResumeRounds(cmd, target_, slot, settings_, climb_.rounds, climb_.lastBlend);
      return;
    }
    const uint64_t end = std::min(climbTotal(), climb_.units + climb_.chunk);
    for (uint64_t u = climb_.units; u < end;) {
      const uint32_t k = static_cast<uint32_t>(u / listSize()),
                     offset = static_cast<uint32_t>(u % listSize());
      // A run is one sample of consecutive list entries, at most one bank of records.
      const uint32_t n = static_cast<uint32_t>(
          std::min<uint64_t>({end - u, uint64_t(listSize() - offset), uint64_t(target_.contCapacity)}));
      climb_.lastBlend = k == 0 ? 1.0f : 0.0f;  // sample 0 replaces, the others add
      renderer_.recordPixelList(cmd, target_, slot, settings_, offset, n, k, climb_.lastBlend, climb_.rounds);
      u += n;
    }
    climb_.frameUnits = end - climb_.units;
    climb_.units = end;
  }

  // After a climb frame finished, `ms` after it began: a truncation (too few rounds before
  // the frame's next run began) restarts the climb with twice the rounds; samples still
  // suspended make the next frame only resume them, and double the rounds; the next frame's
  // run is sized to the budget; the reference reached is announced.
  void afterClimbFrame(double ms) {
    climb_.inFrame = false;
    ++climb_.frames;
    // (At the most rounds a truncation is the driver's loop limit, which more rounds cannot
    // help: the climb goes on without those samples, as render() does.)
    if (lastTruncated_ > climb_.expectedTruncated && climb_.rounds < kMaxClimbRounds) {
      climb_.rounds = std::min(2 * climb_.rounds, kMaxClimbRounds);
      restart();
      return;
    }
    const bool draining = climb_.drain;
    climb_.drain = renderer_.suspendedSamples(target_) > 0;
    if (climb_.drain) climb_.rounds = std::min(2 * climb_.rounds, kMaxClimbRounds);
    // The first two frames may include the kernels' compilation (lavapipe compiles a
    // pipeline at its first dispatch).
    if (climb_.frames > 2 && (climb_.frameUnits > 0 || draining)) {
      climb_.emaMs = climb_.emaMs > 0.0 ? 0.7 * climb_.emaMs + 0.3 * ms : ms;
      climb_.emaUnits = climb_.emaUnits > 0.0 ? 0.7 * climb_.emaUnits + 0.3 * double(climb_.frameUnits)
                                              : double(climb_.frameUnits);
    }
    if (climb_.emaMs > 0.0 && climb_.emaUnits > 0.0) {
      const double fit = 1000.0 / options_.targetFps * climb_.emaUnits / climb_.emaMs;
      climb_.chunk =
          static_cast<uint64_t>(std::clamp(fit, double(climb_.chunk) / 2, double(climb_.chunk) * 4));
      climb_.chunk = std::max<uint64_t>(climb_.chunk, 64);
    }
    if (climb_.reached || climb_.drain || climb_.units < climbTotal()) return;
    climb_.reached = true;
    climb_.doneFrame = frame_;
    climb_.reachedMs = msBetween(climb_.start, Clock::now());
    std::printf(
        "whitted view: reference reached in %.1f s since the camera stopped (%d spp at %dx%d, %d frames, "
        "%s)\n",
        climb_.reachedMs * 1e-3, settings_.spp, target_.width, target_.height, climb_.frames,
        climbPace().c_str());
    std::fflush(stdout);
  }

  // After a moving frame of the rung choice: counts it, and steps the rung down when the frames
  // (after two that may include the new rung's kernel compilation) run slower than 1.1x the
  // target (18.2 fps of 20), up when the next rung, at the ratio of measured to predicted time
  // of this one, is predicted within 0.9x of it; below the cheapest rung the resolution scale
  // steps down, and comes back up first when the frames are fast enough.
  void adaptRung(double ms) {
    if (!autoRung_ || !moving_ || options_.rungs.empty()) return;
    ++rungUse_[size_t(rung_)];
    ++scaleUse_[size_t(scaleIndex_)];
    if (++rungFrames_ <= 2) return;
    rungMs_ = rungFrames_ == 3 ? ms : 0.7 * rungMs_ + 0.3 * ms;
    if (rungMs_ > 0) lowestScale_ = std::min(lowestScale_, scale_);
    if (rungFrames_ < 5) return;
    const double target = 1000.0 / options_.targetFps;
    if (rungMs_ > 1.1 * target) {
      if (rung_ > 0) --rung_;
      else if (scaleIndex_ > 0) setScale(scaleIndex_ - 1);
      else return;
      rungFrames_ = 0;
      return;
    }
    // Fast enough: the resolution comes back first (its time taken as proportional to the
    // pixels), then the rungs climb.
    if (scaleIndex_ < baseScaleIndex_) {
      const double grow = double(kScales[scaleIndex_ + 1] * kScales[scaleIndex_ + 1]) / (scale_ * scale_);
      if (rungMs_ * grow < 0.9 * target) setScale(scaleIndex_ + 1), rungFrames_ = 0;
      return;
    }
    const double ratio = rungMs_ / std::max(1e-3, options_.rungs[size_t(rung_)].predictedMs);
    if (size_t(rung_ + 1) < options_.rungs.size() &&
        options_.rungs[size_t(rung_ + 1)].predictedMs * ratio < 0.9 * target)
      ++rung_, rungFrames_ = 0;
  }

  // The resolution scale kScales[i], the target rebuilt (after the frames in flight).
  void setScale(int i) {
    scaleIndex_ = i;
    scale_ = kScales[i];
    vkDeviceWaitIdle(ctx_.device);
    for (FrameSlot& f : slots_) waitSlot(f);
    Status st = rebuild();
    if (!st) throw std::runtime_error(st.error().message);
  }

  // Records frame work into f.cmd: samples (or frameless pixels), the present kernel, and the
  // copy into swapchain image `image`; with `capture`, also the copy back for a screenshot.
  void record(FrameSlot& f, uint32_t image, bool capture) {
    VkCommandBuffer cmd = f.cmd;
    VK_CHECK(vkResetCommandBuffer(cmd, 0));
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    VK_CHECK(vkBeginCommandBuffer(cmd, &bi));
    // After the previous frame's reads and writes of the shared accumulation buffer.
    vk::computeBarrier(cmd);

    uint32_t slot = slot_;
    gpu::GpuFrame frame = renderer_.frameFor(rig_.camera, settings_, target_.width, target_.height);
    int tiles = renderer_.tileCount(target_, settings_);
    // The tiles that take the primary pass (PrimaryPass::Auto: mostly background), once its
    // kernels are there; until then the inline kernel. Frameless and climb frames (pixel
    // lists) take no plan, and ask for none of the pass's kernels.
    std::vector<uint8_t> primary(size_t(std::max(tiles, 0)), 0);
    autoPrimaryTiles_ = false;
    if (!frameless_ && !climbing_) {
      primary = renderer_.primaryTiles(frame, settings_);
      autoPrimaryTiles_ = std::find(primary.begin(), primary.end(), 1) != primary.end();
      if (settings_.primaryPass == PrimaryPass::Auto && !renderer_.primaryReady(settings_))
        std::fill(primary.begin(), primary.end(), 0);
    }
    if (frameless_ && !scripted_) {
      ensureList();
      if (targetNew_) renderer_.recordClear(cmd, target_);
      if (targetNew_ || restart_) freshEnd_ = position_ + listSize();
      frame.spp = kProgressiveStrata;
      frame.flags |= gpu::kFrameFlagPixelList;
      renderer_.setFrame(target_, slot, frame);
      for (const ListSegment& seg : framelessSegments(position_, perFrame_, listSize(), freshEnd_))
        renderer_.recordPixelList(cmd, target_, slot, settings_, seg.offset, seg.count,
                                  progressiveSampleIndex(seg.sampleBase), seg.fresh ? 1.0f : options_.blend);
      position_ += std::min(perFrame_, listSize());
    } else if (frameless_) {
      // Scripted frameless: a deterministic pass over the whole list with centre samples.
      ensureList();
      renderer_.recordClear(cmd, target_);
      frame.flags |= gpu::kFrameFlagPixelList;
      renderer_.setFrame(target_, slot, frame);
      for (uint32_t off = 0; off < listSize(); off += perFrame_)
        renderer_.recordPixelList(cmd, target_, slot, settings_, off, std::min(perFrame_, listSize() - off),
                                  0, 0.0f);
    } else if (climbing_) {
      recordClimb(cmd, slot, frame);
    } else if (scripted_) {
      // Every frame is the render `whitted render` makes of these settings.
      renderer_.recordClear(cmd, target_);
      renderer_.setFrame(target_, slot, frame);
      for (int t = 0; t < tiles; ++t)
        renderer_.recordTile(cmd, target_, slot, settings_, t, 0, static_cast<uint32_t>(settings_.spp),
                             Renderer::kAutoResume, primary[size_t(t)]);
    } else {
      if (targetNew_ || restart_) {
        renderer_.recordClear(cmd, target_);
        samples_ = 0;
      }
      // Accumulation stops at kProgressiveStrata samples: the image has converged, and the
      // frame only presents.
      uint32_t left = kProgressiveStrata - std::min(samples_, kProgressiveStrata);
      uint32_t n = std::min(static_cast<uint32_t>(settings_.spp), left);
      // The first sample after a restart goes through the pixel centre, as `render --spp 1`.
      frame.spp = samples_ == 0 && n == 1 ? 1u : kProgressiveStrata;
      renderer_.setFrame(target_, slot, frame);
      for (uint32_t k = 0; k < n; ++k)
        for (int t = 0; t < tiles; ++t)
          renderer_.recordTile(cmd, target_, slot, settings_, t, progressiveSampleIndex(samples_ + k), 1,
                               Renderer::kAutoResume, primary[size_t(t)]);
      samples_ += n;
    }
    targetNew_ = restart_ = false;

    if (capture) captureExtent_ = swapchain_.extent();
    present_.record(cmd, f.presentSet, f.texels, target_.accum.address, target_.width, target_.height,
                    swapchain_, image, capture ? &readback_ : nullptr);
    VK_CHECK(vkEndCommandBuffer(cmd));
  }

  void submit(FrameSlot& f, uint32_t image) {
    VkFence fence = f.fence;
    VK_CHECK(vkResetFences(ctx_.device, 1, &fence));
    VkSemaphoreSubmitInfo wait{VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO};
    wait.semaphore = f.acquired;
    wait.stageMask = VK_PIPELINE_STAGE_2_COPY_BIT;  // the compute work need not wait for the image
    VkSemaphoreSubmitInfo signal{VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO};
    signal.semaphore = swapchain_.renderFinished(image);
    signal.stageMask = VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT;
    VkCommandBufferSubmitInfo cb{VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO};
    cb.commandBuffer = f.cmd;
    VkSubmitInfo2 si{VK_STRUCTURE_TYPE_SUBMIT_INFO_2};
    si.waitSemaphoreInfoCount = 1;
    si.pWaitSemaphoreInfos = &wait;
    si.commandBufferInfoCount = 1;
    si.pCommandBufferInfos = &cb;
    si.signalSemaphoreInfoCount = 1;
    si.pSignalSemaphoreInfos = &signal;
    VK_CHECK(vkQueueSubmit2(ctx_.queue, 1, &si, f.fence));
    f.pending = true;
  }

  void updateTitle(double frameMs, double mrays) {
    char head[256];
    std::snprintf(head, sizeof(head), "whitted - %s - %.1f ms, %.1f Mrays/s - %dx%d", sceneName_.c_str(),
                  frameMs, mrays, target_.width, target_.height);
    std::string title = head;
    if (scale_ < 1.0f) title += " (x" + std::to_string(scale_).substr(0, 4) + ")";
    if (frameless_) title += " - frameless " + std::to_string(perFrame_) + " px/frame";
    else if (climbing_) {
      char reached[48] = "";
      if (climb_.reached)
        std::snprintf(reached, sizeof reached, ", reached in %.1f s", climb_.reachedMs * 1e-3);
      title += " - still: reference " + climbProgress() + reached;
    } else title += " - " + std::to_string(samples_) + " spp";
    if (autoRung_ && moving_ && !options_.rungs.empty())
      title += " - moving: " + options_.rungs[size_t(rung_)].name;
    if (player_) {
      char t[96];
      std::snprintf(t, sizeof t, " - t %.2f s%s (pose %.1f ms)", time_, playing_ ? "" : " paused", poseMs_);
      title += t;
    }
    title += " - " + describe(settings_);
    glfwSetWindowTitle(window_, title.c_str());
  }

 private:
  vk::Context& ctx_;
  vk::Swapchain& swapchain_;
  Renderer& renderer_;
  ScenePlayer* player_;  // null for a scene that does not move
  bool playing_ = false;
  bool followCamera_ = true;  // the camera follows the scene's (an animated glTF camera)
  double time_ = 0.0;
  double preparedTime_ = 0.0;  // the time of the pose prepared while the last frame rendered
  double preparedStep_ = 0.0;  // how far on from the time before it (seconds of play)
  double poseMs_ = 0.0, poseTotalMs_ = 0.0, firstTime_ = 0.0;
  double playDt_ = 0.0;  // playing: seconds of wall time not yet played by the poses
  int poses_ = 0;
  static constexpr double kStepFps = 30.0;  // the arrow keys step 1 / kStepFps seconds
  Display& display_;
  GLFWwindow* window_;
  InputEvents& events_;  // the display's, filled by its callbacks
  CameraRig rig_;
  RenderSettings settings_;
  ViewOptions options_;
  std::string sceneName_;
  bool scripted_ = false;
  bool frameless_ = false;
  int scaleIndex_ = kFullScale;
  float scale_ = 1.0f;

  PresentPass present_;
  vk::CommandPool pool_;
  FrameSlot slots_[2];
  vk::Buffer readback_;
  RenderTarget target_;

  uint32_t slot_ = 0;
  int frame_ = 0;
  bool targetNew_ = true, restart_ = true;
  bool autoPrimaryTiles_ = false;  // the last frame had tiles for the primary pass (PrimaryPass::Auto)
  uint32_t samples_ = 0;           // progressive samples per pixel so far
  // Frameless: the running list position, the end of the first pass after the last change,
  // and the pixels per frame.
  bool listUploaded_ = false;
  uint64_t position_ = 0, freshEnd_ = 0;
  uint32_t perFrame_ = kFramelessMinPixels;

  std::string capturePath_;
  int captureSlot_ = -1;
  bool captureFailed_ = false;
  VkExtent2D captureExtent_{0, 0};
  double frameMs_ = 0.0;
  Clock::time_point frameStart_ = Clock::now();
  bool inLoop_ = false;  // in the frame loop: waits handle window events (waitSlot)
  Clock::time_point lastPoll_{};
  double stallMs_ = 0.0;  // longest interval between two event polls in the frame loop
  double waitMs_ = 0.0;   // longest wait for one frame slot
  RayCounts rays_;
  // Holding a frame rate (ViewOptions::targetFps): the settings given, whether the rung choice
  // is on, the rung of moving frames, frames at it, their smoothed time, moving frames by rung.
  RenderSettings userSettings_;
  bool autoRung_ = false, moving_ = false;
  int rung_ = -1, rungFrames_ = 0;
  int baseScaleIndex_ = kFullScale;  // the scale asked for: the rung choice lowers it, and restores it
  float lowestScale_ = 1.0f;         // the lowest scale a moving frame was rendered at
  double rungMs_ = 0.0;
  std::vector<int> rungUse_;
  std::array<int, kScaleCount> scaleUse_{};  // moving frames of the rung choice by resolution scale
  std::vector<double> frameTimes_;           // frame intervals after the first two (--frames summary)
  // The scale of the last moving frames, when the climb restored the base (and then the moving
  // frames take it again).
  int movingScaleIndex_ = kFullScale;
  bool climbScaled_ = false;
  uint32_t lastTruncated_ = 0;  // samples the last finished frame counted as truncated
  // The climb to the reference when still (recordClimb): on, and its state since the camera
  // stopped: (sample, pixel) units recorded and per run, resume rounds per run, whether the
  // next frame only resumes (and the blend of the samples it resumes), the smoothed time and
  // units of a frame, and the reference reached.
  bool climbing_ = false;
  static constexpr uint32_t kMaxClimbRounds = 256;
  struct Climb {
    uint64_t units = 0, chunk = 1024, frameUnits = 0;
    uint32_t rounds = 8, expectedTruncated = 0;
    bool drain = false, inFrame = false, reached = false;
    float lastBlend = 1.0f;
    int frames = 0, doneFrame = -1;
    double emaMs = 0.0, emaUnits = 0.0, reachedMs = 0.0;
    Clock::time_point start = Clock::now();
  } climb_;
};

}  // namespace

std::vector<std::pair<std::string, std::string>> keyBindings() {
  std::ostringstream scales;
  for (const float& f : kScales) scales << (&f == kScales ? "" : ", ") << f;
  return {
      {"left drag", "orbit around the target"},
      {"right drag", "look around (fly)"},
      {"W A S D, Q E",
       "fly forward / left / back / right, down / up (Shift: 4x); speed scales with the scene's size"},
      {"scroll", "dolly toward the target"},
      {"F / R", "frame the whole scene / back to the scene's camera"},
      {"1 2 3", "shadows hard / soft / area"},
      {"4 5 6 7", "ambient constant / paper / exact / traced"},
      {"[ ]", "max depth down / up"},
      {"- =", "samples per pixel per frame down / up (1-" + std::to_string(kMaxSppPerFrame) + ")"},
      {", .", "resolution scale down / up (" + scales.str() + ")"},
      {"M", "frameless mode on / off"},
      {"P", "screenshot (whitted-DATE-TIME.png)"},
      {"Space", "play / pause the scene's animation (glTF animations, JSON motion)"},
      {"Left / Right", "pause and step the animation one frame (1/30 s) back / on"},
      {"Esc", "quit"},
  };
}

Result<int> runWindow(vk::Context& ctx, Display& display, Renderer& renderer, ScenePlayer* player,
                      const CameraRig& rig, const RenderSettings& settings, const ViewOptions& options,
                      const std::string& sceneName) {
  auto surface =
      display.createWindow(ctx.instance, settings.width, settings.height, "whitted - " + sceneName);
  if (!surface) return surface.error();
  int fbw = 0, fbh = 0;
  glfwGetFramebufferSize(display.window(), &fbw, &fbh);
  vk::SwapchainOptions so;
  so.vsync = options.vsync;
  auto swapchain = vk::Swapchain::create(
      ctx, *surface, {static_cast<uint32_t>(std::max(fbw, 1)), static_cast<uint32_t>(std::max(fbh, 1))}, so);
  if (!swapchain) return Error{"view: " + swapchain.error().message};
  Viewer viewer(ctx, **swapchain, renderer, player, display, rig, settings, options, sceneName);
  Status st = viewer.init();
  if (!st) return Error{"view: " + st.error().message};
  return viewer.run();
}

}  // namespace whitted::viewer
