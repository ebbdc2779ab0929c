// The viewer's camera rig: orbit, look, fly, dolly and frame-all moves of a Camera, and the
// input of one frame that drives them (sampled from the window in viewer/window.cpp, so this
// part knows no window system).
//
// Orbit and look both turn a direction about the scene's up axis (yaw) and change its
// elevation above the horizontal plane (pitch), clamped short of the poles so that the camera
// basis of Renderer::frameFor (cross(w, up)) never degenerates.
#pragma once

#include <algorithm>

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace whitted::viewer {

constexpr float kMaxElevation = 1.55f;  // radians, about 89 degrees

// `dir` turned by `yaw` about `up` and tilted by `pitch` (elevation clamped to kMaxElevation);
// its length is kept.
glm::vec3 turn(glm::vec3 dir, glm::vec3 up, float yaw, float pitch);

// What moves the camera in one frame.
struct RigInput {
  glm::vec2 drag{0.0f};  // mouse motion since the last frame, in pixels
  bool orbit = false;    // left button held: the drag orbits
  bool look = false;     // right button held (and not the left): the drag looks around
  float scroll = 0.0f;   // scroll steps: dolly
  glm::vec3 fly{0.0f};   // (right, up, forward) in units of the fly speed (Shift already applied)
};

struct CameraRig {
  Camera camera, home;
  glm::vec3 boundsMin{0.0f}, boundsMax{0.0f};

  glm::vec3 up() const { return glm::normalize(camera.up); }
  float diagonal() const { return std::max(glm::length(boundsMax - boundsMin), 1e-3f); }
  // Left drag: the scene follows the mouse.
  void orbit(float dx, float dy);
  // Right drag: the view direction follows the mouse, the camera stays.
  void look(float dx, float dy);
  // Fly: `local` = (right, up, forward) in units of the speed, for `seconds`.
  void fly(glm::vec3 local, float seconds);
  void dolly(float steps);
  // The whole bounding sphere of the scene in view, looking along the current direction.
  void frameAll(float aspect);
  // One frame's input: drag (orbit or look), then scroll, then fly. Whether the camera moved.
  bool apply(const RigInput& in, float seconds);
};

}  // namespace whitted::viewer
