// Helpers of the render tests: build small scenes in code, render them on the shared device.
#pragma once

#include <gtest/gtest.h>

#include "harness.h"
#include "render/gpu_scene.h"
#include "render/renderer.h"

namespace whitted::test {

struct Rendered {
  RenderOutput out;
  Camera camera;
  CompiledScene compiled;
};

// A scene of the repository by its path relative to the root; throws on a load error.
inline Scene loadRepoScene(const std::string& rel) {
  auto s = loadScene(std::string(WHITTED_SOURCE_DIR) + "/" + rel);
  if (!s) throw std::runtime_error(s.error().message);
  return std::move(s.value());
}

// Compiles, uploads and renders `scene` with `settings` (size must be set).
inline Rendered renderScene(const Scene& scene, RenderSettings settings, bool aov = false) {
  Rendered r;
  auto compiled = compileScene(scene, settings);
  if (!compiled) throw std::runtime_error(compiled.error().message);
  r.compiled = std::move(compiled.value());
  auto cam = resolveCamera(scene, r.compiled, settings);
  if (!cam) throw std::runtime_error(cam.error().message);
  r.camera = *cam;
  auto gpuScene = uploadScene(gpu(), r.compiled);
  if (!gpuScene) throw std::runtime_error(gpuScene.error().message);
  glm::ivec2 size = resolveSize(scene, settings);
  settings.width = size.x;
  settings.height = size.y;
  Renderer renderer(gpu(), r.compiled, *gpuScene);
  auto out = renderer.render(r.camera, settings, aov);
  if (!out) throw std::runtime_error(out.error().message);
  r.out = std::move(out.value());
  return r;
}

// The primary ray direction of pixel (x, y) + offset, exactly as render.comp computes it, in
// double precision.
inline glm::dvec3 primaryDir(const Camera& cam, int w, int h, double px, double py) {
  glm::dvec3 from(cam.from), at(cam.at), up(cam.up);
  glm::dvec3 wv = glm::normalize(at - from);
  glm::dvec3 u = glm::normalize(glm::cross(wv, up));
  glm::dvec3 v = glm::cross(u, wv);
  double t = std::tan(glm::radians(double(cam.fovY)) * 0.5);
  double nx = 2.0 * px / w - 1.0, ny = 2.0 * py / h - 1.0;
  return glm::normalize(wv + nx * t * (double(w) / h) * u - ny * t * v);
}

inline void addQuad(Scene& s, glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d, uint32_t material) {
  Mesh m;
  m.positions = {a, b, c, d};
  m.indices = {{0, 1, 2}, {0, 2, 3}};
  m.material = material;
  s.meshes.push_back(m);
}

// Sets the scene's camera (from, at, up +y, vertical fov in degrees) and image size.
inline void setView(Scene& s, glm::vec3 from, glm::vec3 at, float fov, int width, int height) {
  s.camera = Camera{from, at, {0.0f, 1.0f, 0.0f}, fov};
  s.hasCamera = true;
  s.width = width;
  s.height = height;
}

// No light but the scene's lights: a black background and no ambient.
inline void darkSurroundings(Scene& s) {
  s.background = glm::vec3(0.0f);
  s.ambient.sky = s.ambient.ground = glm::vec3(0.0f);
}

// An axis-aligned box of 12 triangles.
inline void addBox(Scene& s, glm::vec3 lo, glm::vec3 hi, uint32_t material) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
  m.indices = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
               {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  m.material = material;
  s.meshes.push_back(m);
}

}  // namespace whitted::test
