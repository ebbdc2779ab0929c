#include "ref/pbr.h"

#include <algorithm>

namespace whitted::ref {

float pbrPhong(float r) {
  float r4 = r * r * r * r;
  return std::clamp(2.0f / std::max(r4, 1e-4f) - 2.0f, 1.0f, 10000.0f);
}

float pbrMirrorFade(float r) {
  float x = 1.0f - std::min(r / 0.6f, 1.0f);
  return x * x;
}

gpu::GpuMaterial pbrMaterial(const PbrSample& p, uint32_t flags) {
  glm::vec3 base = glm::clamp(p.base, glm::vec3(0.0f), glm::vec3(1.0f));
  float r = std::clamp(p.roughness, 0.0f, 1.0f);
  float metallic = std::clamp(p.metallic, 0.0f, 1.0f);
  float ior = p.ior >= 1.0f && p.ior < 10.0f ? p.ior : 1.5f;
  float f = (ior - 1.0f) / (ior + 1.0f);
  glm::vec3 f0 =
      glm::clamp(f * f * std::max(p.specular, 0.0f) * p.specularColor, glm::vec3(0.0f), glm::vec3(1.0f));
  float f0max = std::max(f0.x, std::max(f0.y, f0.z));
  float g = pbrMirrorFade(r);
  float n = pbrPhong(r);
  float norm = (n + 2.0f) / 8.0f;
  gpu::GpuMaterial m{};
  m.kd = base;
  m.cls = gpu::kMaterialDiffuse;
  m.ks = glm::vec3(0.0f);
  m.phong = n;
  m.absorption = glm::vec3(0.0f);
  m.ior = ior;
  m.r0 = 0.0f;
  m.textureIndex = -1;
  m.flags = (flags & ~gpu::kMaterialFlagThin) | gpu::kMaterialFlagPbr;
  m.highlight = 0.0f;
  m.mirror = g;
  m.pbr = 0xffffffffu;
  float clearcoat = std::clamp(p.clearcoat, 0.0f, 1.0f);
  if (p.transmission >= 0.5f && metallic < 0.5f) {
    m.cls = gpu::kMaterialDielectric;
    m.ks = base;
    m.kd = (1.0f - g) * base;
    m.highlight = f0max * norm;
    bool thin = (p.flags & gpu::kPbrFlagThin) != 0u;
    if (thin) m.flags |= gpu::kMaterialFlagThin;
    m.absorption = thin ? glm::vec3(0.0f) : glm::max(p.attenuation, glm::vec3(0.0f));
  } else if (metallic >= 0.5f) {
    m.cls = gpu::kMaterialMetal;
    m.ks = base;
    m.kd = (1.0f - g) * base;
    m.highlight = norm;
    m.flags |= gpu::kMaterialFlagMetalSchlick;
  } else if (g > 0.0f || clearcoat > 0.0f) {
    m.cls = gpu::kMaterialPolished;
    float cr = std::clamp(p.clearcoatRoughness, 0.0f, 1.0f);
    float gc = clearcoat > 0.0f ? clearcoat * pbrMirrorFade(cr) : 0.0f;
    if (gc > g) {
      m.mirror = gc;
      m.phong = pbrPhong(cr);
      norm = (m.phong + 2.0f) / 8.0f;
    }
    m.r0 = std::max(f0max, 0.04f * clearcoat);
    m.highlight = m.r0 * norm;
  } else {
    m.mirror = 0.0f;
  }
  return m;
}

}  // namespace whitted::ref
