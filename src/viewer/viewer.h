// The interactive viewer (`whitted view`): a window's swapchain and the frame loop that renders
// into it, and the offscreen frameless study (viewer/study.h). The rooms of the viewer:
//   window.*      GLFW: the display, the window and its surface, queued events, camera input
//   camera_rig.*  the camera's moves (orbit, look, fly, dolly, frame all)
//   viewer.cpp    the frame loop: frame slots, keys, what each frame renders, submit, present
//   present.*     the present pass: tone map into texels, copy into the swapchain image
//   frameless.*   frameless scheduling: the pixel order, per-frame segments, pixels per frame
//   capture.*     images taken from the device: accumulation average, screenshot texels
//   study.*       the frameless study (no window): image error after a camera move
// The command line (src/app/view.cpp) parses the options, loads the scene and calls in here.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "render/renderer.h"
#include "render/scene_player.h"
#include "render/settings.h"
#include "util/result.h"
#include "viewer/camera_rig.h"
#include "viewer/window.h"
#include "vk/context.h"

namespace whitted::viewer {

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
  bool paused = false;  // an animated scene starts paused (Space plays)
  // Holding a frame rate (issue 29): while the camera moves, the highest rung of `rungs` that
  // holds targetFps; when it stops, the `reference` rung's settings, accumulated frame after
  // frame (each frame sized to 1000 / targetFps ms) up to its samples per pixel. 0: off. A
  // knob key turns it off for the session (the given settings then, accumulating).
  double targetFps = 20.0;
  // The scene's reference rung (budget::sceneLadder's last, at the window's size): filled by
  // the command line; without it a still camera accumulates the given settings.
  std::optional<RenderSettings> reference;
  // Exit once the reference rung's image is reached (printing the seconds it took); with
  // `screenshot`, that image is saved.
  bool untilReference = false;
  double orbitDegPerS = 0.0;  // a scripted orbit about the camera's target, every frame
  // The quality ladder's rungs for moving frames (one sample per pixel), cheapest first, with
  // their predicted frame times at the render size: filled by the command line from the cost
  // model (budget/pilot.h), which the viewer's room does not link.
  struct MovingRung {
    std::string name;
    RenderSettings s;
    double predictedMs = 0;
  };
  std::vector<MovingRung> rungs;
};

// The key bindings as --help and docs/cli.md state them (the frame loop implements them).
std::vector<std::pair<std::string, std::string>> keyBindings();

// Creates the window on `display` (opened, its instance extensions in `ctx`) at the scene's
// size, its swapchain and the present pass, and runs the frame loop until the window closes,
// Esc, a signal or options.frames. The exit code: 0, or 1 when a screenshot failed; an error
// when the window, the swapchain or the pass could not be created.
// `player` (null, or one that is not animated: a still scene) plays the scene's animation.
Result<int> runWindow(vk::Context& ctx, Display& display, Renderer& renderer, ScenePlayer* player,
                      const CameraRig& rig, const RenderSettings& settings, const ViewOptions& options,
                      const std::string& sceneName);

}  // namespace whitted::viewer
