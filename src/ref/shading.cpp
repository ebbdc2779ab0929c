// CPU twins of shaders/lib/{shade_math,fresnel,shading,ambient,random,sampling}.glsl. Sources
// and conventions are documented beside the GLSL; this file follows it operation by operation
// (same order of float operations, same guards), so only the driver's exp/pow/sin/cos/sqrt and
// any fused multiply-adds separate the two.
#include "ref/shading.h"

#include <algorithm>
#include <cmath>

namespace whitted::ref {

using glm::vec2;
using glm::vec3;
using glm::vec4;

// ---- shade_math.glsl

float pow5(float x) {
  float x2 = x * x;
  return x2 * x2 * x;
}

bool isFinite(float x) { return std::isfinite(x); }
bool isFinite(vec3 v) { return isFinite(v.x) && isFinite(v.y) && isFinite(v.z); }
vec3 finiteOrZero(vec3 c) { return isFinite(c) ? c : vec3(0.0f); }
float clampCosine(float c) { return std::isnan(c) ? 0.0f : std::clamp(c, 0.0f, 1.0f); }

// ---- fresnel.glsl

vec3 mirrorReflect(vec3 d, vec3 n) { return d - 2.0f * glm::dot(d, n) * n; }

float schlickR0(float ni, float nt) {
  float r = (nt - ni) / (nt + ni);
  return r * r;
}

float schlick(float k0, float c) { return k0 + (1.0f - k0) * pow5(1.0f - clampCosine(c)); }

vec3 schlickMetal(vec3 ks, float cosTheta) {
  if (std::isnan(cosTheta)) return vec3(0.0f);
  return ks + (1.0f - ks) * pow5(1.0f - clampCosine(cosTheta));
}

Fresnel fresnelDielectric(vec3 d, vec3 n, float ni, float nt) {
  Fresnel f;
  if (!isFinite(d) || !isFinite(n) || !(ni > 0.0f) || !(nt > 0.0f) || std::isinf(ni) || std::isinf(nt))
    return f;
  if (ni == nt) {
    f.kt = 1.0f;
    f.t = d;
    return f;
  }
  float cosI = clampCosine(-glm::dot(d, n));
  float eta = ni / nt;
  float k = 1.0f - eta * eta * (1.0f - cosI * cosI);
  if (k < 0.0f) {
    f.ks = 1.0f;
    f.tir = true;
    return f;
  }
  float cosT = std::sqrt(k);
  f.t = eta * (d + n * cosI) - n * cosT;
  f.ks = schlick(schlickR0(ni, nt), std::min(cosI, cosT));
  f.kt = 1.0f - f.ks;
  return f;
}

vec3 beerAttenuation(vec3 kappa, float x) {
  if (std::isnan(x)) return vec3(0.0f);
  float dist = std::max(x, 0.0f);
  vec3 a;
  for (int i = 0; i < 3; ++i) {
    a[i] = std::exp(-kappa[i] * dist);
    if (dist == 0.0f) a[i] = 1.0f;
    if (kappa[i] <= 0.0f) a[i] = 1.0f;
    if (std::isnan(kappa[i])) a[i] = 0.0f;
  }
  return a;
}

// ---- shading.glsl

float phongHighlight(vec3 n, vec3 v, vec3 l, float exponent) {
  if (!(glm::dot(n, l) > 0.0f) || !(exponent >= 0.0f) || std::isinf(exponent)) return 0.0f;
  vec3 hv = l + v;
  float len2 = glm::dot(hv, hv);
  if (!(len2 > 1e-12f)) return 0.0f;
  float hn = glm::dot(hv, n) / std::sqrt(len2);
  if (!(hn > 0.0f)) return 0.0f;
  return std::pow(std::min(hn, 1.0f), exponent);
}

float coupledMatte(float cosTheta) { return 1.0f - pow5(1.0f - clampCosine(cosTheta)); }

vec3 shadeDirect(uint32_t cls, const gpu::GpuMaterial& m, vec3 kd, vec3 n, vec3 v, vec3 l, vec3 le, float s) {
  vec3 c(0.0f);
  if (cls == gpu::kMaterialDiffuse) {
    c = s * kd * le * clampCosine(glm::dot(n, l));
  } else if (cls == gpu::kMaterialMetal) {
    c = s * m.ks * le * (m.highlight * phongHighlight(n, v, l, m.phong));
  } else if (cls == gpu::kMaterialDielectric) {
    c = s * le * (m.highlight * phongHighlight(n, v, l, m.phong));
  } else if (cls == gpu::kMaterialPolished) {
    float matte = coupledMatte(glm::dot(n, v)) * coupledMatte(glm::dot(n, l));
    if (m.flags & gpu::kMaterialFlagPolishedNl) matte *= clampCosine(glm::dot(n, l));
    c = s * le * (kd * matte + m.highlight * phongHighlight(n, v, l, m.phong));
  }
  if (cls == gpu::kMaterialMetal || cls == gpu::kMaterialDielectric)
    c += s * kd * le * clampCosine(glm::dot(n, l));
  return finiteOrZero(c);
}

vec3 shadeAmbient(uint32_t cls, vec3 kd, vec3 n, vec3 v, vec3 la) {
  vec3 c(0.0f);
  if (cls == gpu::kMaterialDiffuse || cls == gpu::kMaterialMetal || cls == gpu::kMaterialDielectric) {
    c = kd * la;
  } else if (cls == gpu::kMaterialPolished) {
    c = kd * coupledMatte(glm::dot(n, v)) * la;
  }
  return finiteOrZero(c);
}

vec3 reflectionWeight(uint32_t cls, const gpu::GpuMaterial& m, vec3 n, vec3 v) {
  vec3 w(0.0f);
  if (cls == gpu::kMaterialMetal) {
    w = (m.flags & gpu::kMaterialFlagMetalSchlick) != 0u ? schlickMetal(m.ks, glm::dot(n, v)) : m.ks;
  } else if (cls == gpu::kMaterialPolished) {
    w = vec3(schlick(m.r0, glm::dot(n, v)));
  }
  return finiteOrZero(w * m.mirror);
}

float maxComponent(vec3 c) { return std::max(c.x, std::max(c.y, c.z)); }

// ---- ambient.glsl

vec3 ambientConstant(vec3 a, vec3 b) { return 0.5f * (a + b); }

vec3 ambientPaper(vec3 n, vec3 up, vec3 a, vec3 b) {
  float c = glm::dot(n, up);
  if (std::isnan(c)) return vec3(0.0f);
  c = std::clamp(c, -1.0f, 1.0f);
  float halfSin = 0.5f * std::sqrt(std::max(1.0f - c * c, 0.0f));
  vec3 la = c > 0.0f ? (1.0f - halfSin) * a + halfSin * b : halfSin * a + (1.0f - halfSin) * b;
  return finiteOrZero(la);
}

vec3 ambientExact(vec3 n, vec3 up, vec3 a, vec3 b) {
  float c = glm::dot(n, up);
  if (std::isnan(c)) return vec3(0.0f);
  c = std::clamp(c, -1.0f, 1.0f);
  return finiteOrZero((0.5f + 0.5f * c) * a + (0.5f - 0.5f * c) * b);
}

vec3 skyRadiance(vec3 dir, vec3 up, vec3 a, vec3 b) { return glm::dot(dir, up) > 0.0f ? a : b; }

vec3 ambientIllumination(uint32_t mode, vec3 n, vec3 up, vec3 a, vec3 b) {
  if (mode == gpu::kAmbientConstant) return ambientConstant(a, b);
  if (mode == gpu::kAmbientPaper) return ambientPaper(n, up, a, b);
  return ambientExact(n, up, a, b);
}

// ---- random.glsl

glm::uvec4 pcg4d(glm::uvec4 v) {
  v = v * 1664525u + 1013904223u;
  v.x += v.y * v.w;
  v.y += v.z * v.x;
  v.z += v.x * v.y;
  v.w += v.y * v.z;
  v ^= v >> 16u;
  v.x += v.y * v.w;
  v.y += v.z * v.x;
  v.z += v.x * v.y;
  v.w += v.y * v.z;
  return v;
}

uint32_t rngStream(uint32_t seed, uint32_t dimension) { return (seed << 16u) ^ dimension; }

float unitFloat(uint32_t u) { return static_cast<float>(u >> 8u) * (1.0f / 16777216.0f); }

vec4 random4(glm::uvec4 key) {
  glm::uvec4 h = pcg4d(key);
  return vec4(unitFloat(h.x), unitFloat(h.y), unitFloat(h.z), unitFloat(h.w));
}
vec2 random2(glm::uvec4 key) { return vec2(random4(key)); }
float random1(glm::uvec4 key) { return random4(key).x; }

// ---- sampling.glsl

glm::mat3 basisFromNormal(vec3 n) {
  float sgn = n.z >= 0.0f ? 1.0f : -1.0f;
  float a = -1.0f / (sgn + n.z);
  float b = n.x * n.y * a;
  vec3 t(1.0f + sgn * n.x * n.x * a, sgn * b, -sgn * n.x);
  vec3 bt(b, sgn + n.y * n.y * a, -n.y);
  return glm::mat3(t, bt, n);
}

vec2 concentricDisk(vec2 u) {
  vec2 p = 2.0f * u - 1.0f;
  if (p.x == 0.0f && p.y == 0.0f) return vec2(0.0f);
  float r;
  float phi;
  if (std::fabs(p.x) > std::fabs(p.y)) {
    r = p.x;
    phi = (0.25f * kShadePi) * (p.y / p.x);
  } else {
    r = p.y;
    phi = 0.5f * kShadePi - (0.25f * kShadePi) * (p.x / p.y);
  }
  return r * vec2(std::cos(phi), std::sin(phi));
}

vec3 cosineHemisphereLocal(vec2 u) {
  vec2 d = concentricDisk(u);
  return vec3(d, std::sqrt(std::max(1.0f - glm::dot(d, d), 0.0f)));
}

vec3 sampleCosineHemisphere(vec3 n, vec2 u) {
  return finiteOrZero(basisFromNormal(n) * cosineHemisphereLocal(u));
}

vec3 sampleCone(vec3 axis, float sin2Max, vec2 u) {
  float s2 = std::clamp(sin2Max, 0.0f, 1.0f);
  float oneMinusCosMax = s2 / (1.0f + std::sqrt(1.0f - s2));
  float oneMinusCos = u.x * oneMinusCosMax;
  float cosT = 1.0f - oneMinusCos;
  float sinT = std::sqrt(std::max(oneMinusCos * (2.0f - oneMinusCos), 0.0f));
  float phi = 2.0f * kShadePi * u.y;
  vec3 local(std::cos(phi) * sinT, std::sin(phi) * sinT, cosT);
  return finiteOrZero(basisFromNormal(axis) * local);
}

vec4 sampleSphereLight(vec3 p, vec3 c, float r, vec2 u) {
  vec3 oc = c - p;
  float dist2 = glm::dot(oc, oc);
  if (!isFinite(oc) || !isFinite(r) || !(dist2 > 0.0f)) return vec4(0.0f);
  float dist = std::sqrt(dist2);
  vec3 axis = oc / dist;
  vec3 dir = sampleCone(axis, r * r / dist2, u);
  float tca = glm::dot(oc, dir);
  vec3 off = oc - tca * dir;
  float thc = std::sqrt(std::max(r * r - glm::dot(off, off), 0.0f));
  float t = std::max(tca - thc, 0.0f);
  return isFinite(t) ? vec4(dir, t) : vec4(0.0f);
}

vec2 stratifiedOffset(uint32_t sampleIndex, uint32_t spp, vec2 jitter) {
  for (int k = 0; k < 2; ++k)
    if (std::isnan(jitter[k])) jitter[k] = 0.5f;
  uint32_t n = std::clamp(spp, 1u, 16777216u);
  auto nx = static_cast<uint32_t>(std::sqrt(static_cast<float>(n)));
  while (nx * nx > n) nx--;
  while ((nx + 1u) * (nx + 1u) <= n) nx++;
  uint32_t ny = n / nx;
  uint32_t i = sampleIndex % n;
  vec2 o = jitter;
  if (i < nx * ny)
    o = (vec2(static_cast<float>(i % nx), static_cast<float>(i / nx)) + jitter) /
        vec2(static_cast<float>(nx), static_cast<float>(ny));
  return glm::min(o, vec2(kShadeOneMinusEpsilon));
}

}  // namespace whitted::ref
