// The real-time viewer (`whitted view`): a GLFW window and a swapchain; each frame the render
// kernel adds samples to the HDR accumulation buffer (or, in frameless mode, updates a
// quasi-random subset of its pixels), present.comp tone-maps it into packed 8-bit texels, and a
// copy puts them into the acquired swapchain image. GLFW is included from this file only, and
// only `view` initialises it, so `render` stays headless.
//
// Frames in flight: two, each with its command buffer, fence, image-acquired semaphore, frame
// uniform slot of the render target and texel buffer; one "render finished" semaphore per
// swapchain image (vk/swapchain.h). The accumulation buffer is shared by both frames: every
// frame begins with a barrier, so on the one queue its work runs after the previous frame's.
#include <vulkan/vulkan.h>
#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <glm/gtx/rotate_vector.hpp>

#include "app/cli.h"
#include "app/commands.h"
#include "app/frameless.h"
#include "render/gpu_scene.h"
#include "render/image.h"
#include "render/renderer.h"
#include "util/cancel.h"
#include "vk/buffer.h"
#include "vk/pipeline.h"
#include "vk/swapchain.h"
#include "vk/vk_check.h"

namespace whitted::app {

namespace {

using Clock = std::chrono::steady_clock;

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

int fail(const std::string& message) {
  std::fprintf(stderr, "whitted: %s\n", message.c_str());
  return 1;
}

// Tests run with --validation and fail on any message.
int verdict(const vk::Context& ctx, int rc) {
  if (ctx.validationEnabled && ctx.validationMessages.load() > 0) {
    std::fprintf(stderr, "whitted: the validation layer reported %u message(s)\n",
                 ctx.validationMessages.load());
    return rc == 0 ? 1 : rc;
  }
  return rc;
}

struct ViewOptions {
  bool vsync = true;
  int frames = 0;  // 0: until the window closes
  std::string screenshot;
  bool accumulate = false;
  float scale = 1.0f;
  bool frameless = false;
  float blend = 0.0f;
  double targetMs = 33.0;
  std::string study;
  double studyMs = 2000.0;
  int studyRefSpp = 64;
};

constexpr float kScales[] = {0.25f, 0.5f, 0.75f, 1.0f};
constexpr uint32_t kChunk = 64;  // frameless: pixels per chunk of the Hilbert order
constexpr uint32_t kMinListPixels = 1024;
constexpr int kMaxSppPerFrame = 64;

// The key bindings as --help and the README state them (handleInput implements them).
std::vector<std::pair<std::string, std::string>> keyBindings() {
  std::string scales;
  for (float f : kScales) scales += (scales.empty() ? "" : ", ") + numberText(f);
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
      {", .", "resolution scale down / up (" + scales + ")"},
      {"M", "frameless mode on / off"},
      {"P", "screenshot (whitted-DATE-TIME.png)"},
      {"Esc", "quit"},
  };
}

// ---- Camera rig ---------------------------------------------------------------------------
// Orbit and look both turn a direction about the scene's up axis (yaw) and change its
// elevation above the horizontal plane (pitch), clamped short of the poles so that the camera
// basis of frameFor (cross(w, up)) never degenerates.

constexpr float kMaxElevation = 1.55f;  // radians, about 89 degrees

glm::vec3 turn(glm::vec3 dir, glm::vec3 up, float yaw, float pitch) {
  float len = glm::length(dir);
  if (!(len > 0.0f)) return dir;
  glm::vec3 d = dir / len;
  float elevation = std::asin(std::clamp(glm::dot(d, up), -1.0f, 1.0f));
  glm::vec3 h = d - glm::dot(d, up) * up;
  if (glm::length(h) < 1e-6f) {
    h = glm::cross(up, std::abs(up.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0));
  }
  h = glm::rotate(glm::normalize(h), yaw, up);
  float e = std::clamp(elevation + pitch, -kMaxElevation, kMaxElevation);
  return len * (std::cos(e) * h + std::sin(e) * up);
}

struct CameraRig {
  Camera camera, home;
  glm::vec3 boundsMin{0.0f}, boundsMax{0.0f};

  glm::vec3 up() const { return glm::normalize(camera.up); }
  float diagonal() const { return std::max(glm::length(boundsMax - boundsMin), 1e-3f); }
  // Left drag: the scene follows the mouse.
  void orbit(float dx, float dy) {
    camera.from = camera.at + turn(camera.from - camera.at, up(), -dx * 0.006f, dy * 0.006f);
  }
  // Right drag: the view direction follows the mouse, the camera stays.
  void look(float dx, float dy) {
    camera.at = camera.from + turn(camera.at - camera.from, up(), -dx * 0.003f, -dy * 0.003f);
  }
  // Fly: `local` = (right, up, forward) in units of the speed, for `seconds`.
  void fly(glm::vec3 local, float seconds) {
    glm::vec3 forward = glm::normalize(camera.at - camera.from);
    glm::vec3 right = glm::normalize(glm::cross(forward, up()));
    // Speed scales with the scene: a quarter of its bounding-box diagonal per second.
    glm::vec3 delta = (local.x * right + local.y * up() + local.z * forward) * (0.25f * diagonal() * seconds);
    camera.from += delta;
    camera.at += delta;
  }
  void dolly(float steps) {
    glm::vec3 offset = camera.from - camera.at;
    float dist = std::max(glm::length(offset) * std::pow(0.85f, steps), 1e-4f * diagonal());
    camera.from = camera.at + glm::normalize(offset) * dist;
  }
  // The whole bounding sphere of the scene in view, looking along the current direction.
  void frameAll(float aspect) {
    glm::vec3 centre = 0.5f * (boundsMin + boundsMax);
    float radius = 0.5f * diagonal();
    float tanY = std::tan(glm::radians(camera.fovY) * 0.5f);
    float halfFov = std::atan(std::min(tanY, tanY * aspect));
    float dist = radius / std::sin(halfFov) * 1.05f;
    glm::vec3 forward = glm::normalize(camera.at - camera.from);
    camera.at = centre;
    camera.from = centre - forward * dist;
  }
};

// ---- GLFW owners --------------------------------------------------------------------------

std::string gGlfwError;
void onGlfwError(int, const char* text) { gGlfwError = text ? text : "unknown GLFW error"; }

struct GlfwLibrary {
  bool initialised = false;
  ~GlfwLibrary() {
    if (initialised) glfwTerminate();
  }
};

struct GlfwWindow {
  GLFWwindow* window = nullptr;
  ~GlfwWindow() {
    if (window) glfwDestroyWindow(window);
  }
};

// What the callbacks collect between frames.
struct InputEvents {
  std::vector<int> keys;  // presses, in order
  double scroll = 0.0;
  bool resized = false;
};

void onKey(GLFWwindow* w, int key, int, int action, int) {
  if (action != GLFW_PRESS && action != GLFW_REPEAT) return;
  static_cast<InputEvents*>(glfwGetWindowUserPointer(w))->keys.push_back(key);
}
void onScroll(GLFWwindow* w, double, double y) {
  static_cast<InputEvents*>(glfwGetWindowUserPointer(w))->scroll += y;
}
void onResize(GLFWwindow* w, int, int) {
  static_cast<InputEvents*>(glfwGetWindowUserPointer(w))->resized = true;
}

// ---- Images -------------------------------------------------------------------------------

// The average of the accumulation buffer (rgb sum / sample count), as linear RGB.
Image averageOf(vk::Context& ctx, const RenderTarget& t) {
  size_t n = size_t(t.width) * t.height;
  std::vector<glm::vec4> sum = vk::readback<glm::vec4>(ctx, t.accum, n);
  Image img(t.width, t.height, 3);
  for (size_t i = 0; i < n; ++i) {
    float inv = sum[i].w > 0.0f ? 1.0f / sum[i].w : 0.0f;
    for (int c = 0; c < 3; ++c) img.pixels[i * 3 + c] = sum[i][c] * inv;
  }
  return img;
}

// Packed 8-bit sRGB texels (as present.comp writes them) to a linear image for writePng, which
// encodes them back to the same bytes.
Image fromTexels(const uint32_t* texels, int width, int height, bool bgra) {
  Image img(width, height, 3);
  for (size_t i = 0; i < size_t(width) * height; ++i) {
    uint32_t t = texels[i];
    uint32_t c0 = t & 0xffu, c1 = (t >> 8) & 0xffu, c2 = (t >> 16) & 0xffu;
    uint32_t rgb[3] = {bgra ? c2 : c0, c1, bgra ? c0 : c2};
    for (int c = 0; c < 3; ++c) img.pixels[i * 3 + c] = srgbToLinear(float(rgb[c]) / 255.0f);
  }
  return img;
}

std::string screenshotName() {
  std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char buf[64];
  std::strftime(buf, sizeof(buf), "whitted-%Y%m%d-%H%M%S.png", &local);
  return buf;
}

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
  Viewer(vk::Context& ctx, vk::Swapchain& swapchain, Renderer& renderer, GLFWwindow* window,
         const CameraRig& rig, const RenderSettings& settings, const ViewOptions& options,
         std::string sceneName)
      : ctx_(ctx),
        swapchain_(swapchain),
        renderer_(renderer),
        window_(window),
        rig_(rig),
        settings_(settings),
        options_(options),
        sceneName_(std::move(sceneName)) {
    scripted_ = options.frames > 0 && !options.accumulate;
    frameless_ = options.frameless;
    scaleIndex_ = 3;
    for (int i = 0; i < 4; ++i)
      if (std::abs(kScales[i] - options.scale) < 1e-3f) scaleIndex_ = i;
    scale_ = options.scale;
    if (!scripted_) settings_.spp = std::clamp(settings_.spp, 1, kMaxSppPerFrame);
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
    vk::PipelineDesc d;
    d.shader = "present";
    d.bindings = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
    d.pushConstantBytes = sizeof(gpu::GpuPresentPush);
    d.maxSets = 8;
    auto p = vk::createComputePipeline(ctx_, d);
    if (!p) return p.error();
    present_ = std::make_unique<vk::ComputePipeline>(std::move(p.value()));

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
      if (events_.resized) {
        events_.resized = false;
        if (!recreate()) break;
      }

      if (!renderer_.kernelsReady(settings_)) {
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
      bool capture = !capturePath_.empty() && captureSlot_ < 0;
      record(f, image, capture);
      if (capture) captureSlot_ = static_cast<int>(slot_);
      submit(f, image);
      // The frame is waited for before it is presented, handling window events meanwhile:
      // lavapipe's present copies the image on the CPU and blocks until the frame is done (and
      // a knob change's first frame includes seconds of kernel compilation), which froze the
      // window for as long. The price elsewhere is one frame in flight instead of two.
      waitSlot(f);
      r = swapchain_.present(image);
      if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR || stale) events_.resized = true;

      // Frame time: the interval between frame starts, which with frames in flight is the
      // throughput once the pipeline is full. Frame 0 (kernel compilation) is excluded.
      double ms = msBetween(frameStart_, now);
      frameStart_ = now;
      if (frame_ >= 2) frameMs_ = frameMs_ > 0.0 ? 0.7 * frameMs_ + 0.3 * ms : ms;
      if (frame_ == 1) steadyStart = now;
      if (frameless_ && frame_ >= 2)
        perFrame_ = adaptPixelCount(perFrame_, frameMs_, options_.targetMs, kMinListPixels, listSize());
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
    if (options_.frames > 0) {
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
      if (frameless_) std::printf("whitted view: frameless, %u pixels per frame at the end\n", perFrame_);
    }
    return rc;
  }

 private:
  uint32_t listSize() const { return static_cast<uint32_t>(target_.width * target_.height); }

  void freeSet(FrameSlot& f) {
    if (f.presentSet) vkFreeDescriptorSets(ctx_.device, present_->pool, 1, &f.presentSet);
    f.presentSet = VK_NULL_HANDLE;
  }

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
    rays_ += renderer_.takeRayCounts(target_);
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
      f.presentSet = present_->makeSet(ctx_, {&target_.accum, &f.texels});
    }
    auto rb = vk::createBuffer(ctx_, bytes, 0, vk::MemoryKind::HostVisible);
    if (!rb) return rb.error();
    readback_ = std::move(rb.value());
    targetNew_ = true;
    perFrame_ = std::max(kMinListPixels, listSize() / 16);
    return okStatus();
  }

  void ensureList() {
    if (listUploaded_) return;
    std::vector<uint32_t> list = framelessOrder(target_.width, target_.height, kChunk, settings_.seed);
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

  void handleInput(float dt) {
    std::vector<int> keys;
    keys.swap(events_.keys);
    bool changed = false;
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
          int i = std::clamp(scaleIndex_ + (key == GLFW_KEY_PERIOD ? 1 : -1), 0, 3);
          if (i != scaleIndex_ || std::abs(scale_ - kScales[i]) > 1e-3f) {
            scaleIndex_ = i;
            scale_ = kScales[i];
            vkDeviceWaitIdle(ctx_.device);
            for (FrameSlot& f : slots_) waitSlot(f);
            Status st = rebuild();
            if (!st) throw std::runtime_error(st.error().message);
          }
          break;
        }
        case GLFW_KEY_M: frameless_ = !frameless_, changed = true; break;
        case GLFW_KEY_P:
          if (capturePath_.empty()) capturePath_ = screenshotName();
          break;
        case GLFW_KEY_F: rig_.frameAll(float(target_.width) / float(target_.height)), changed = true; break;
        case GLFW_KEY_R: rig_.camera = rig_.home, changed = true; break;
        default: break;
      }
    }

    // Mouse: drags since the last frame.
    double mx = 0, my = 0;
    glfwGetCursorPos(window_, &mx, &my);
    float dx = static_cast<float>(mx - mouseX_), dy = static_cast<float>(my - mouseY_);
    mouseX_ = mx, mouseY_ = my;
    bool left = glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
    bool right = glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
    if ((dx != 0.0f || dy != 0.0f) && mouseValid_) {
      if (left) rig_.orbit(dx, dy), changed = true;
      else if (right) rig_.look(dx, dy), changed = true;
    }
    mouseValid_ = true;
    if (events_.scroll != 0.0) {
      rig_.dolly(static_cast<float>(events_.scroll));
      events_.scroll = 0.0;
      changed = true;
    }
    glm::vec3 move(0.0f);
    auto down = [&](int k) { return glfwGetKey(window_, k) == GLFW_PRESS; };
    if (down(GLFW_KEY_W)) move.z += 1.0f;
    if (down(GLFW_KEY_S)) move.z -= 1.0f;
    if (down(GLFW_KEY_D)) move.x += 1.0f;
    if (down(GLFW_KEY_A)) move.x -= 1.0f;
    if (down(GLFW_KEY_E)) move.y += 1.0f;
    if (down(GLFW_KEY_Q)) move.y -= 1.0f;
    if (move != glm::vec3(0.0f)) {
      if (down(GLFW_KEY_LEFT_SHIFT) || down(GLFW_KEY_RIGHT_SHIFT)) move *= 4.0f;
      rig_.fly(move, dt);
      changed = true;
    }
    if (changed) restart();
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
    } else if (scripted_) {
      // Every frame is the render `whitted render` makes of these settings.
      renderer_.recordClear(cmd, target_);
      renderer_.setFrame(target_, slot, frame);
      for (int t = 0; t < tiles; ++t)
        renderer_.recordTile(cmd, target_, slot, settings_, t, 0, static_cast<uint32_t>(settings_.spp));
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
          renderer_.recordTile(cmd, target_, slot, settings_, t, progressiveSampleIndex(samples_ + k), 1);
      samples_ += n;
    }
    targetNew_ = restart_ = false;

    VkExtent2D e = swapchain_.extent();
    gpu::GpuPresentPush push{};
    push.srcWidth = static_cast<uint32_t>(target_.width);
    push.srcHeight = static_cast<uint32_t>(target_.height);
    push.dstWidth = e.width;
    push.dstHeight = e.height;
    push.exposure = 1.0f;
    push.flags = swapchain_.bgra() ? gpu::kPresentFlagBgra : 0u;
    present_->bind(cmd, f.presentSet);
    present_->push(cmd, &push, sizeof(push));
    vkCmdDispatch(cmd, (e.width + 7) / 8, (e.height + 7) / 8, 1);

    VkImage img = swapchain_.images()[image];
    VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    VkBufferMemoryBarrier2 texelsReady{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER_2};
    texelsReady.srcStageMask = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
    texelsReady.srcAccessMask = VK_ACCESS_2_SHADER_WRITE_BIT;
    texelsReady.dstStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
    texelsReady.dstAccessMask = VK_ACCESS_2_TRANSFER_READ_BIT;
    texelsReady.srcQueueFamilyIndex = texelsReady.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    texelsReady.buffer = f.texels.buffer;
    texelsReady.size = VK_WHOLE_SIZE;
    // UNDEFINED -> TRANSFER_DST after the acquire semaphore, which the submission waits for at
    // the copy stage: the source stage COPY chains this barrier to that wait.
    VkImageMemoryBarrier2 toDst{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
    toDst.srcStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
    toDst.srcAccessMask = VK_ACCESS_2_NONE;
    toDst.dstStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
    toDst.dstAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT;
    toDst.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    toDst.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    toDst.srcQueueFamilyIndex = toDst.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    toDst.image = img;
    toDst.subresourceRange = range;
    barrier(cmd, {texelsReady}, {toDst});

    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {e.width, e.height, 1};
    vkCmdCopyBufferToImage(cmd, f.texels.buffer, img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);

    VkImageMemoryBarrier2 toPresent = toDst;
    toPresent.srcStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
    toPresent.srcAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT;
    toPresent.dstStageMask = VK_PIPELINE_STAGE_2_NONE;  // the present waits on a semaphore
    toPresent.dstAccessMask = VK_ACCESS_2_NONE;
    toPresent.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    toPresent.newLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
    if (capture) {
      captureExtent_ = e;
      VkBufferMemoryBarrier2 toHost{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER_2};
      toHost.srcStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
      toHost.srcAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT;
      toHost.dstStageMask = VK_PIPELINE_STAGE_2_HOST_BIT;
      toHost.dstAccessMask = VK_ACCESS_2_HOST_READ_BIT;
      toHost.srcQueueFamilyIndex = toHost.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
      toHost.buffer = readback_.buffer;
      toHost.size = VK_WHOLE_SIZE;
      if (swapchain_.canReadBack()) {
        // What was presented, read back from the swapchain image itself.
        VkImageMemoryBarrier2 toSrc = toDst;
        toSrc.srcStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
        toSrc.srcAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT;
        toSrc.dstStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
        toSrc.dstAccessMask = VK_ACCESS_2_TRANSFER_READ_BIT;
        toSrc.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
        toSrc.newLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
        barrier(cmd, {}, {toSrc});
        vkCmdCopyImageToBuffer(cmd, img, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback_.buffer, 1, &region);
        toPresent.srcAccessMask = VK_ACCESS_2_NONE;  // reads only since the last barrier
        toPresent.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
      } else {
        // The surface forbids TRANSFER_SRC: the same bytes, from the buffer they were copied from.
        VkBufferCopy bc{0, 0, size_t(e.width) * e.height * 4};
        vkCmdCopyBuffer(cmd, f.texels.buffer, readback_.buffer, 1, &bc);
      }
      barrier(cmd, {toHost}, {toPresent});
    } else {
      barrier(cmd, {}, {toPresent});
    }
    VK_CHECK(vkEndCommandBuffer(cmd));
  }

  static void barrier(VkCommandBuffer cmd, const std::vector<VkBufferMemoryBarrier2>& buffers,
                      const std::vector<VkImageMemoryBarrier2>& images) {
    VkDependencyInfo di{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
    di.bufferMemoryBarrierCount = static_cast<uint32_t>(buffers.size());
    di.pBufferMemoryBarriers = buffers.data();
    di.imageMemoryBarrierCount = static_cast<uint32_t>(images.size());
    di.pImageMemoryBarriers = images.data();
    vkCmdPipelineBarrier2(cmd, &di);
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
    else title += " - " + std::to_string(samples_) + " spp";
    title += " - " + describe(settings_);
    glfwSetWindowTitle(window_, title.c_str());
  }

 public:
  InputEvents events_;

 private:
  vk::Context& ctx_;
  vk::Swapchain& swapchain_;
  Renderer& renderer_;
  GLFWwindow* window_;
  CameraRig rig_;
  RenderSettings settings_;
  ViewOptions options_;
  std::string sceneName_;
  bool scripted_ = false;
  bool frameless_ = false;
  int scaleIndex_ = 3;
  float scale_ = 1.0f;

  std::unique_ptr<vk::ComputePipeline> present_;
  vk::CommandPool pool_;
  FrameSlot slots_[2];
  vk::Buffer readback_;
  RenderTarget target_;

  uint32_t slot_ = 0;
  int frame_ = 0;
  bool targetNew_ = true, restart_ = true;
  uint32_t samples_ = 0;  // progressive samples per pixel so far
  // Frameless: the running list position, the end of the first pass after the last change,
  // and the pixels per frame.
  bool listUploaded_ = false;
  uint64_t position_ = 0, freshEnd_ = 0;
  uint32_t perFrame_ = kMinListPixels;

  std::string capturePath_;
  int captureSlot_ = -1;
  bool captureFailed_ = false;
  VkExtent2D captureExtent_{0, 0};
  double mouseX_ = 0, mouseY_ = 0;
  bool mouseValid_ = false;
  double frameMs_ = 0.0;
  Clock::time_point frameStart_ = Clock::now();
  bool inLoop_ = false;  // in the frame loop: waits handle window events (waitSlot)
  Clock::time_point lastPoll_{};
  double stallMs_ = 0.0;  // longest interval between two event polls in the frame loop
  double waitMs_ = 0.0;   // longest wait for one frame slot
  RayCounts rays_;
};

// ---- Frameless study ------------------------------------------------------------------------
// Offscreen (no window): the camera orbits by 10 degrees at t = 0 after the image converged at
// the old position; then each mode renders frames for `studyMs` of measured device time, and
// after each frame the image a display would show is compared with a converged render of the
// new position (RMSE, linear). Full frames: the display keeps the old image until the first
// full frame of the new view is done, then accumulates 1 jittered spp per frame. Frameless: each
// frame updates N pixels of the Hilbert/chunk order (first visits replace, later ones blend
// with --blend), N adapted to --target-ms.

int runStudy(vk::Context& ctx, Renderer& renderer, const CameraRig& rig, RenderSettings s,
             const ViewOptions& o, const std::string& sceneName) {
  s.spp = 1;
  Camera before = rig.camera;
  Camera after = before;
  after.from = after.at + turn(after.from - after.at, glm::normalize(after.up), glm::radians(10.0f), 0.0f);

  RenderSettings refSettings = s;
  refSettings.spp = o.studyRefSpp;
  std::fprintf(stderr, "whitted: study: reference render of the new view at %d spp...\n", o.studyRefSpp);
  auto ref = renderer.render(after, refSettings, false);
  if (!ref) return fail(ref.error().message);

  int w = s.width, h = s.height;
  auto target = renderer.createTarget(w, h, false, 1, static_cast<uint32_t>(w * h));
  if (!target) return fail(target.error().message);
  std::vector<uint32_t> list = framelessOrder(w, h, kChunk, s.seed);
  vk::uploadBytes(ctx, target->pixelList, list.data(), list.size() * 4);
  uint32_t size = static_cast<uint32_t>(list.size());
  int tiles = renderer.tileCount(*target, s);

  auto timeIt = [&](auto&& rec) {
    auto t0 = Clock::now();
    vk::submitAndWait(ctx, rec);
    return msBetween(t0, Clock::now());
  };
  // The converged old view: 16 jittered samples.
  auto settle = [&]() {
    gpu::GpuFrame f = renderer.frameFor(before, s, w, h);
    f.spp = kProgressiveStrata;
    renderer.setFrame(*target, 0, f);
    vk::submitAndWait(ctx, [&](VkCommandBuffer cmd) {
      renderer.recordClear(cmd, *target);
      for (uint32_t k = 0; k < 16; ++k)
        for (int t = 0; t < tiles; ++t)
          renderer.recordTile(cmd, *target, 0, s, t, progressiveSampleIndex(k), 1);
    });
    renderer.takeRayCounts(*target);
  };
  // Warm-up: compiles the kernel outside the timings.
  settle();

  struct Row {
    const char* mode;
    int frame;
    double timeMs, frameMs;
    uint32_t pixels;
    double rmse;
  };
  std::vector<Row> rows;
  double rmse0 = 0.0;

  for (int mode = 0; mode < 2; ++mode) {
    bool frameless = mode == 1;
    settle();
    rmse0 = compareImages(averageOf(ctx, *target), ref->color).rmse;
    rows.push_back({frameless ? "frameless" : "full", 0, 0.0, 0.0, 0, rmse0});
    double t = 0.0;
    uint32_t perFrame = std::max(kMinListPixels, size / 16), samples = 0;
    uint64_t position = 0, freshEnd = size;
    double ema = 0.0;
    for (int frame = 1; t < o.studyMs; ++frame) {
      gpu::GpuFrame f = renderer.frameFor(after, s, w, h);
      uint32_t count = perFrame;
      double ms;
      if (frameless) {
        f.spp = kProgressiveStrata;
        f.flags |= gpu::kFrameFlagPixelList;
        renderer.setFrame(*target, 0, f);
        ms = timeIt([&](VkCommandBuffer cmd) {
          for (const ListSegment& seg : framelessSegments(position, count, size, freshEnd))
            renderer.recordPixelList(cmd, *target, 0, s, seg.offset, seg.count,
                                     progressiveSampleIndex(seg.sampleBase), seg.fresh ? 1.0f : o.blend);
        });
        position += count;
        ema = ema > 0.0 ? 0.7 * ema + 0.3 * ms : ms;
        perFrame = adaptPixelCount(perFrame, ema, o.targetMs, kMinListPixels, size);
      } else {
        count = size;
        f.spp = samples == 0 ? 1u : kProgressiveStrata;
        renderer.setFrame(*target, 0, f);
        ms = timeIt([&](VkCommandBuffer cmd) {
          if (samples == 0) renderer.recordClear(cmd, *target);
          for (int tile = 0; tile < tiles; ++tile)
            renderer.recordTile(cmd, *target, 0, s, tile, progressiveSampleIndex(samples), 1);
        });
        ++samples;
      }
      renderer.takeRayCounts(*target);
      t += ms;
      double err = compareImages(averageOf(ctx, *target), ref->color).rmse;
      rows.push_back({frameless ? "frameless" : "full", frame, t, ms, count, err});
    }
  }

  std::ofstream csv(o.study);
  if (!csv) return fail(o.study + ": cannot write");
  csv << "mode,frame,time_ms,frame_ms,pixels_updated,rmse\n";
  for (const Row& r : rows)
    csv << r.mode << ',' << r.frame << ',' << r.timeMs << ',' << r.frameMs << ',' << r.pixels << ',' << r.rmse
        << '\n';
  csv.close();
  if (!csv) return fail(o.study + ": write failed");

  // What a display refreshing every target-ms shows: the latest frame finished by then.
  auto shownAt = [&](const char* mode, double when) {
    double e = rmse0;
    for (const Row& r : rows)
      if (std::strcmp(r.mode, mode) == 0 && r.timeMs <= when) e = r.rmse;
    return e;
  };
  double fullMs = 0, fullN = 0;
  for (const Row& r : rows)
    if (std::strcmp(r.mode, "full") == 0 && r.frame > 0) fullMs += r.frameMs, fullN += 1;
  std::printf(
      "whitted view --frameless-study: %s at %dx%d, %s, camera orbits 10 deg at t=0, reference %d spp\n",
      sceneName.c_str(), w, h, describe(s).c_str(), o.studyRefSpp);
  std::printf(
      "full frame: %.1f ms on average; frameless target %.1f ms, blend %.2f; RMSE before the move %.4f\n",
      fullN > 0 ? fullMs / fullN : 0.0, o.targetMs, o.blend, rmse0);
  std::printf("%10s %12s %12s\n", "t (ms)", "full", "frameless");
  for (double when : {33.0, 67.0, 100.0, 167.0, 250.0, 333.0, 500.0, 750.0, 1000.0, 1500.0, 2000.0}) {
    if (when > o.studyMs) break;
    std::printf("%10.0f %12.4f %12.4f\n", when, shownAt("full", when), shownAt("frameless", when));
  }
  std::printf("per-frame rows: %s\n", o.study.c_str());
  renderer.releaseTarget(*target);
  return verdict(ctx, 0);
}

struct ViewArgs {
  CommonOptions common;
  ViewOptions o;
  std::string vsync = "on";
};

int view(ViewArgs& args) {
  const CommonOptions& common = args.common;
  ViewOptions& o = args.o;
  o.vsync = args.vsync == "on";
  if (!o.screenshot.empty() && o.frames == 0)
    return usageError("--screenshot needs --frames N (or press P in the viewer)");
  if (!o.screenshot.empty() &&
      (o.screenshot.size() < 4 || strcasecmp(o.screenshot.c_str() + o.screenshot.size() - 4, ".png") != 0))
    return usageError(o.screenshot + ": expected a .png file name");

  // The display first: without one there is nothing to do, whatever the scene.
  bool study = !o.study.empty();
  GlfwLibrary glfw;
  GlfwWindow window;
  if (!study) {
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    if ((!display || !*display) && (!wayland || !*wayland))
      return fail(
          "view needs a display, and DISPLAY is not set (for a virtual one: tools/xvfb-run.sh whitted "
          "view ...)");
    glfwSetErrorCallback(onGlfwError);
    if (!glfwInit())
      return fail("view cannot open the display '" + std::string(display ? display : wayland) +
                  "': " + gGlfwError);
    glfw.initialised = true;
    if (!glfwVulkanSupported())
      return fail("view: the display offers no Vulkan presentation (no loader or surface extension)");
  }

  auto scene = loadSceneFor(common.scene, common.settings);
  if (!scene) return fail(scene.error().message);
  auto compiled = compileScene(*scene, common.settings);
  if (!compiled) return fail(compiled.error().message);
  auto camera = resolveCamera(*scene, *compiled, common.settings);
  if (!camera) return fail(common.scene + ": " + camera.error().message);
  glm::ivec2 size = resolveSize(*scene, common.settings);
  RenderSettings s = common.settings;
  s.width = size.x;
  s.height = size.y;
  std::string sceneName = common.scene.substr(common.scene.find_last_of('/') + 1);

  vk::ContextOptions co = common.context;
  if (!study) {
    uint32_t n = 0;
    const char** names = glfwGetRequiredInstanceExtensions(&n);
    if (!names) return fail("view: GLFW found no Vulkan surface extensions: " + gGlfwError);
    co.instanceExtensions.insert(co.instanceExtensions.end(), names, names + n);
    co.swapchain = true;
  }
  auto ctx = vk::createContext(co);
  if (!ctx) return fail(ctx.error().message);
  vk::Context& c = **ctx;
  auto gpuScene = uploadScene(c, *compiled);
  if (!gpuScene) return verdict(c, fail(common.scene + ": " + gpuScene.error().message));
  Renderer renderer(c, *compiled, *gpuScene);

  CameraRig rig;
  rig.camera = rig.home = *camera;
  rig.boundsMin = compiled->boundsMin;
  rig.boundsMax = compiled->boundsMax;
  if (study) return runStudy(c, renderer, rig, s, o, sceneName);

  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  std::string title = "whitted - " + sceneName;
  window.window = glfwCreateWindow(size.x, size.y, title.c_str(), nullptr, nullptr);
  if (!window.window) return verdict(c, fail("view cannot create a window: " + gGlfwError));
  VkSurfaceKHR surface = VK_NULL_HANDLE;
  VkResult sr = glfwCreateWindowSurface(c.instance, window.window, nullptr, &surface);
  if (sr != VK_SUCCESS)
    return verdict(
        c, fail(std::string("view cannot create a Vulkan surface for the window: ") + vk::resultName(sr)));
  int fbw = 0, fbh = 0;
  glfwGetFramebufferSize(window.window, &fbw, &fbh);
  vk::SwapchainOptions so;
  so.vsync = o.vsync;
  auto swapchain = vk::Swapchain::create(
      c, surface, {static_cast<uint32_t>(std::max(fbw, 1)), static_cast<uint32_t>(std::max(fbh, 1))}, so);
  if (!swapchain) return verdict(c, fail("view: " + swapchain.error().message));

  int result = 0;
  {
    Viewer viewer(c, **swapchain, renderer, window.window, rig, s, o, sceneName);
    glfwSetWindowUserPointer(window.window, &viewer.events_);
    glfwSetKeyCallback(window.window, onKey);
    glfwSetScrollCallback(window.window, onScroll);
    glfwSetFramebufferSizeCallback(window.window, onResize);
    Status st = viewer.init();
    if (!st) return verdict(c, fail("view: " + st.error().message));
    result = viewer.run();
  }
  return verdict(c, result);
}

}  // namespace

std::string viewerKeysHelp() {
  std::string out;
  for (const auto& [keys, action] : keyBindings()) {
    std::string line = "  " + keys;
    line.resize(std::max<size_t>(line.size() + 1, 16), ' ');
    out += line + action + "\n";
  }
  return out;
}

void addViewCommand(CLI::App& app, Run& run) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd = addCommand(app, "view", "the interactive viewer (GLFW window, Vulkan swapchain)", run,
                             [a] { return view(*a); });
  addSceneArg(*cmd, a->common.scene);
  ViewOptions& o = a->o;
  const char* group = "Viewer";
  addChoice(*cmd, "--vsync", a->vsync, "on|off", "FIFO (on) or MAILBOX/IMMEDIATE when available (off)")
      .group(group);
  addInt(*cmd, "--frames", o.frames, 1, 1000000000,
         "exit after N frames and print the average frame time; every frame is then a complete render "
         "of the given settings (as `render` makes it) unless --accumulate",
         "until the window closes")
      .group(group);
  addFile(*cmd, "--screenshot", o.screenshot, "FILE.png",
          "with --frames: save the last presented frame (read back from the swapchain)")
      .group(group);
  addFlag(*cmd, "--accumulate", o.accumulate, "with --frames: accumulate jittered samples as interactively")
      .group(group);
  addNumber(*cmd, "--scale", o.scale, 0.25, 1.0, "render at this fraction of the window, nearest upscale")
      .group(group);
  addFlag(*cmd, "--frameless", o.frameless, "start in frameless mode").group(group);
  addNumber(*cmd, "--blend", o.blend, 0.0, 1.0, "frameless: 0 accumulates, else the exponential decay weight")
      .group(group);
  addNumber(*cmd, "--target-ms", o.targetMs, 1.0, 10000.0,
            "frameless: the frame time that the pixels per frame adapt to")
      .group(group);
  addFile(*cmd, "--frameless-study", o.study, "OUT.csv",
          "offscreen, needs no display: image error after a camera move, frameless against full frames, "
          "per frame for --study-ms")
      .group(group);
  addNumber(*cmd, "--study-ms", o.studyMs, 1.0, 600000.0, "frameless study: its length in milliseconds")
      .group(group);
  addInt(*cmd, "--study-ref-spp", o.studyRefSpp, 1, 4096,
         "frameless study: samples per pixel of the reference")
      .group(group);
  addContextOptions(*cmd, a->common.context);
  addKnobs(*cmd, a->common.settings, kKnobAll);
  setFooter(*cmd, "viewer keys:\n" + viewerKeysHelp());
}

}  // namespace whitted::app
