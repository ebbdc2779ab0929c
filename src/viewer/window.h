// The viewer's window: GLFW and one window, owned together (the window is destroyed before
// GLFW is terminated); the events its callbacks queue between frames; the camera input of a
// frame, sampled from the mouse and keyboard. GLFW is included from src/viewer/ only, and only
// `view` opens a display, so every other command stays headless.
#pragma once

#include <vulkan/vulkan.h>

#include <string>
#include <vector>

#include "util/result.h"
#include "viewer/camera_rig.h"

struct GLFWwindow;

namespace whitted::viewer {

// What the callbacks collect between frames.
struct InputEvents {
  std::vector<int> keys;  // presses and repeats, in order (GLFW key codes)
  double scroll = 0.0;
  bool resized = false;
};

class Display {
 public:
  Display() = default;
  ~Display();
  Display(const Display&) = delete;
  Display& operator=(const Display&) = delete;

  // Initialises GLFW on the display DISPLAY or WAYLAND_DISPLAY names. The error says which
  // was missing or why it failed, for the message "whitted: ERROR".
  Status open();
  // The instance extensions a window surface needs.
  Result<std::vector<const char*>> instanceExtensions() const;
  // Opens the window (no client API; its callbacks queue into events()) before there is
  // anything to show in it: the viewer's window is up while the scene loads.
  Status openWindow(int width, int height, const std::string& title);
  // The window's surface: the window opened now, or the one openWindow opened, set to this
  // size and title.
  Result<VkSurfaceKHR> createWindow(VkInstance instance, int width, int height, const std::string& title);
  void setTitle(const std::string& title);
  // Handles the window's events for at most `seconds`; true when its closing was asked for
  // (the close button or Esc) while it waited.
  bool waitEvents(double seconds);

  GLFWwindow* window() const { return window_; }
  InputEvents& events() { return events_; }
  // The camera input since the last call: the mouse's drag with the buttons held, the queued
  // scroll (taken), and the fly keys W A S D Q E (Shift: 4x).
  RigInput rigInput();

 private:
  bool initialised_ = false;
  GLFWwindow* window_ = nullptr;
  InputEvents events_;
  double mouseX_ = 0, mouseY_ = 0;
  bool mouseValid_ = false;  // a position was read before: the next motion is a drag
};

}  // namespace whitted::viewer
