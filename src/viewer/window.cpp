// GLFW: the display, the window, its surface and callbacks, the camera input (window.h).
#include "viewer/window.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <cstdlib>

#include "vk/vk_check.h"

namespace whitted::viewer {

namespace {

std::string gGlfwError;
void onGlfwError(int, const char* text) { gGlfwError = text ? text : "unknown GLFW error"; }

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

}  // namespace

Display::~Display() {
  if (window_) glfwDestroyWindow(window_);
  if (initialised_) glfwTerminate();
}

Status Display::open() {
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((!display || !*display) && (!wayland || !*wayland))
    return Error{
        "view needs a display, and DISPLAY is not set (for a virtual one: tools/xvfb-run.sh whitted view "
        "...)"};
  glfwSetErrorCallback(onGlfwError);
  if (!glfwInit())
    return Error{"view cannot open the display '" + std::string(display ? display : wayland) +
                 "': " + gGlfwError};
  initialised_ = true;
  if (!glfwVulkanSupported())
    return Error{"view: the display offers no Vulkan presentation (no loader or surface extension)"};
  return okStatus();
}

Result<std::vector<const char*>> Display::instanceExtensions() const {
  uint32_t n = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&n);
  if (!names) return Error{"view: GLFW found no Vulkan surface extensions: " + gGlfwError};
  return std::vector<const char*>(names, names + n);
}

Status Display::openWindow(int width, int height, const std::string& title) {
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!window_) return Error{"view cannot create a window: " + gGlfwError};
  return okStatus();
}

void Display::setTitle(const std::string& title) {
  if (window_) glfwSetWindowTitle(window_, title.c_str());
}

bool Display::waitEvents(double seconds) {
  glfwWaitEventsTimeout(seconds);
  return window_ && (glfwWindowShouldClose(window_) || glfwGetKey(window_, GLFW_KEY_ESCAPE) == GLFW_PRESS);
}

Result<VkSurfaceKHR> Display::createWindow(VkInstance instance, int width, int height,
                                           const std::string& title) {
  if (!window_) {
    Status st = openWindow(width, height, title);
    if (!st) return st.error();
  } else {
    int w = 0, h = 0;
    glfwGetWindowSize(window_, &w, &h);
    if (w != width || h != height) {
      // (The window system resizes when it gets to it: wait for it, briefly.)
      glfwSetWindowSize(window_, width, height);
      for (int k = 0; k < 50 && (w != width || h != height); ++k) {
        glfwWaitEventsTimeout(0.01);
        glfwGetWindowSize(window_, &w, &h);
      }
    }
    glfwSetWindowTitle(window_, title.c_str());
  }
  VkSurfaceKHR surface = VK_NULL_HANDLE;
  VkResult r = glfwCreateWindowSurface(instance, window_, nullptr, &surface);
  if (r != VK_SUCCESS)
    return Error{std::string("view cannot create a Vulkan surface for the window: ") + vk::resultName(r)};
  glfwSetWindowUserPointer(window_, &events_);
  glfwSetKeyCallback(window_, onKey);
  glfwSetScrollCallback(window_, onScroll);
  glfwSetFramebufferSizeCallback(window_, onResize);
  return surface;
}

RigInput Display::rigInput() {
  RigInput in;
  double mx = 0, my = 0;
  glfwGetCursorPos(window_, &mx, &my);
  if (mouseValid_) in.drag = {static_cast<float>(mx - mouseX_), static_cast<float>(my - mouseY_)};
  mouseX_ = mx, mouseY_ = my;
  mouseValid_ = true;
  in.orbit = glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
  in.look = !in.orbit && glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
  in.scroll = static_cast<float>(events_.scroll);
  events_.scroll = 0.0;
  auto down = [&](int k) { return glfwGetKey(window_, k) == GLFW_PRESS; };
  if (down(GLFW_KEY_W)) in.fly.z += 1.0f;
  if (down(GLFW_KEY_S)) in.fly.z -= 1.0f;
  if (down(GLFW_KEY_D)) in.fly.x += 1.0f;
  if (down(GLFW_KEY_A)) in.fly.x -= 1.0f;
  if (down(GLFW_KEY_E)) in.fly.y += 1.0f;
  if (down(GLFW_KEY_Q)) in.fly.y -= 1.0f;
  if (down(GLFW_KEY_LEFT_SHIFT) || down(GLFW_KEY_RIGHT_SHIFT)) in.fly *= 4.0f;
  return in;
}

}  // namespace whitted::viewer
