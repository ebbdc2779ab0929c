// The camera rig's moves and the input that drives them (camera_rig.h).
#include "viewer/camera_rig.h"

#include <algorithm>
#include <cmath>

#include <glm/gtx/rotate_vector.hpp>

namespace whitted::viewer {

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

void CameraRig::orbit(float dx, float dy) {
  camera.from = camera.at + turn(camera.from - camera.at, up(), -dx * 0.006f, dy * 0.006f);
}

void CameraRig::look(float dx, float dy) {
  camera.at = camera.from + turn(camera.at - camera.from, up(), -dx * 0.003f, -dy * 0.003f);
}

void CameraRig::fly(glm::vec3 local, float seconds) {
  glm::vec3 forward = glm::normalize(camera.at - camera.from);
  glm::vec3 right = glm::normalize(glm::cross(forward, up()));
  // Speed scales with the scene: a quarter of its bounding-box diagonal per second.
  glm::vec3 delta = (local.x * right + local.y * up() + local.z * forward) * (0.25f * diagonal() * seconds);
  camera.from += delta;
  camera.at += delta;
}

void CameraRig::dolly(float steps) {
  glm::vec3 offset = camera.from - camera.at;
  float dist = std::max(glm::length(offset) * std::pow(0.85f, steps), 1e-4f * diagonal());
  camera.from = camera.at + glm::normalize(offset) * dist;
}

void CameraRig::frameAll(float aspect) {
  glm::vec3 centre = 0.5f * (boundsMin + boundsMax);
  float radius = 0.5f * diagonal();
  float tanY = std::tan(glm::radians(camera.fovY) * 0.5f);
  float halfFov = std::atan(std::min(tanY, tanY * aspect));
  float dist = radius / std::sin(halfFov) * 1.05f;
  glm::vec3 forward = glm::normalize(camera.at - camera.from);
  camera.at = centre;
  camera.from = centre - forward * dist;
}

bool CameraRig::apply(const RigInput& in, float seconds) {
  bool moved = false;
  if (in.drag != glm::vec2(0.0f)) {
    if (in.orbit) orbit(in.drag.x, in.drag.y), moved = true;
    else if (in.look) look(in.drag.x, in.drag.y), moved = true;
  }
  if (in.scroll != 0.0f) dolly(in.scroll), moved = true;
  if (in.fly != glm::vec3(0.0f)) fly(in.fly, seconds), moved = true;
  return moved;
}

}  // namespace whitted::viewer
