// glTF 2.0 metallic-roughness materials mapped, per hit, onto the four material classes of
// docs/MODEL.md ("glTF"): the class and every coefficient come from the values at the hit
// (factors times texels), so one surface may be metal in one place and polished in another.
// CPU twin: src/ref/pbr.cpp (tests/shader/test_shade_pbr.cpp compares the two).
//
//   r = roughness, N = clamp(2 / max(r^4, 1e-4) - 2, 1, 10000)   Blinn-Phong of a Beckmann
//                                                                  lobe with alpha = r^2
//   g = (1 - min(r / 0.6, 1))^2                                    the mirror fade
//   F0 = ((ior - 1) / (ior + 1))^2 specular specularColor          clamped to [0, 1]
//   transmission >= 0.5, metallic < 0.5:  dielectric, mirror g, kd = (1 - g) C, ks = C (tint of
//                                         the transmitted ray), highlight max(F0) (N + 2) / 8
//   metallic >= 0.5:                      metal, ks = C (Schlick per channel), mirror g,
//                                         kd = (1 - g) C, highlight (N + 2) / 8
//   otherwise, g > 0 or clearcoat > 0:    polished, kd = C, r0 = max(max(F0), 0.04 clearcoat),
//                                         highlight r0 (N + 2) / 8, mirror g
//   otherwise:                            diffuse, kd = C
// The remainder kd of a rough metal or dielectric stands for its blurred reflection of the
// lights and the ambient (lib/shading.glsl, kFeaturePbr); (N + 2) / 8 is the normalisation
// of the Blinn-Phong lobe, so a rough surface's highlight is broad and dim, a smooth one's
// small and bright.
#ifndef WHITTED_LIB_PBR_GLSL
#define WHITTED_LIB_PBR_GLSL

#include "shared/gpu_types.h"

// The glTF values at one hit, after the textures and the vertex colour.
struct PbrSample {
  vec3 base;  // linear base colour
  float metallic;
  float roughness;
  float transmission;
  float ior;
  float specular;  // KHR_materials_specular: scales F0
  vec3 specularColor;
  float clearcoat;
  vec3 attenuation;  // Beer kappa of the volume
  uint flags;        // kPbrFlagThin
  float clearcoatRoughness;
};

float pbrPhong(float r) {
  float r4 = r * r * r * r;
  return clamp(2.0 / max(r4, 1e-4) - 2.0, 1.0, 10000.0);
}

float pbrMirrorFade(float r) {
  float x = 1.0 - min(r / 0.6, 1.0);
  return x * x;
}

// `flags`: the kMaterialFlag* switches of the render (they apply to every material).
GpuMaterial pbrMaterial(PbrSample p, uint flags) {
  vec3 base = clamp(p.base, vec3(0.0), vec3(1.0));
  float r = clamp(p.roughness, 0.0, 1.0);
  float metallic = clamp(p.metallic, 0.0, 1.0);
  float ior = p.ior >= 1.0 && p.ior < 10.0 ? p.ior : 1.5;
  float f = (ior - 1.0) / (ior + 1.0);
  vec3 f0 = clamp(f * f * max(p.specular, 0.0) * p.specularColor, vec3(0.0), vec3(1.0));
  float f0max = max(f0.x, max(f0.y, f0.z));
  float g = pbrMirrorFade(r);
  float n = pbrPhong(r);
  float norm = (n + 2.0) / 8.0;
  GpuMaterial m;
  m.kd = base;
  m.cls = kMaterialDiffuse;
  m.ks = vec3(0.0);
  m.phong = n;
  m.absorption = vec3(0.0);
  m.ior = ior;
  m.r0 = 0.0;
  m.textureIndex = -1;
  m.flags = (flags & ~kMaterialFlagThin) | kMaterialFlagPbr;
  m.pad = 0.0;
  m.highlight = 0.0;
  m.mirror = g;
  m.pbr = 0xffffffffu;
  m.pad1 = 0u;
  float clearcoat = clamp(p.clearcoat, 0.0, 1.0);
  if (p.transmission >= 0.5 && metallic < 0.5) {
    m.cls = kMaterialDielectric;
    m.ks = base;
    m.kd = (1.0 - g) * base;
    m.highlight = f0max * norm;
    bool thin = (p.flags & kPbrFlagThin) != 0u;
    if (thin) m.flags |= kMaterialFlagThin;
    m.absorption = thin ? vec3(0.0) : max(p.attenuation, vec3(0.0));
  } else if (metallic >= 0.5) {
    m.cls = kMaterialMetal;
    m.ks = base;
    m.kd = (1.0 - g) * base;
    m.highlight = norm;
    m.flags |= kMaterialFlagMetalSchlick;
  } else if (g > 0.0 || clearcoat > 0.0) {
    m.cls = kMaterialPolished;
    float cr = clamp(p.clearcoatRoughness, 0.0, 1.0);
    // A clear coat is a smoother polish over the same base: its own fade and lobe win.
    float gc = clearcoat > 0.0 ? clearcoat * pbrMirrorFade(cr) : 0.0;
    if (gc > g) {
      m.mirror = gc;
      m.phong = pbrPhong(cr);
      norm = (m.phong + 2.0) / 8.0;
    }
    m.r0 = max(f0max, 0.04 * clearcoat);
    m.highlight = m.r0 * norm;
  } else {
    m.mirror = 0.0;
  }
  return m;
}

#endif
