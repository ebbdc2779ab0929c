// CPU twin of shaders/lib/pbr.glsl: a glTF metallic-roughness sample mapped onto the four
// material classes (docs/MODEL.md, "glTF"), the same operations in the same order, compared
// with the device by tests/shader/test_shade_pbr.cpp.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>

#include "shared/gpu_types.h"

namespace whitted::ref {

// The glTF values at one hit, after the textures (lib/pbr.glsl, PbrSample). 80 bytes, laid
// out as the device's std430 struct (which rounds its 68 bytes up to 16).
struct PbrSample {
  glm::vec3 base{1.0f};
  float metallic = 1.0f;
  float roughness = 1.0f;
  float transmission = 0.0f;
  float ior = 1.5f;
  float specular = 1.0f;
  glm::vec3 specularColor{1.0f};
  float clearcoat = 0.0f;
  glm::vec3 attenuation{0.0f};
  uint32_t flags = 0;  // gpu::kPbrFlagThin
  float clearcoatRoughness = 0.0f;
  uint32_t pad[3] = {0, 0, 0};
};

float pbrPhong(float roughness);
float pbrMirrorFade(float roughness);
gpu::GpuMaterial pbrMaterial(const PbrSample& p, uint32_t flags);

}  // namespace whitted::ref
