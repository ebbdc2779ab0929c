// lib/shading.glsl on the device against src/ref/shading.cpp: shadeDirect, shadeAmbient,
// reflectionWeight, phongHighlight, coupledMatte and maxComponent for all four classes, over
// random configurations, grazing and back-facing lights, l = -v, and NaN / Inf inputs.
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "harness.h"
#include "ref/shading.h"

namespace {

using glm::vec3;
using glm::vec4;
namespace ref = whitted::ref;
using whitted::test::near;

struct ShadeIn {
  gpu::GpuMaterial m;
  vec4 kdS{0.0f};
  vec4 n{0.0f};
  vec4 v{0.0f};
  vec4 l{0.0f};
  vec4 le{0.0f};
  vec4 la{0.0f};
};
struct ShadeOut {
  vec4 direct;
  vec4 ambient;
  vec4 reflect;
};
static_assert(sizeof(ShadeIn) == 176 && sizeof(ShadeOut) == 48);

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

vec3 randomUnit(std::mt19937& g) {
  std::normal_distribution<float> nd(0.0f, 1.0f);
  for (;;) {
    vec3 v(nd(g), nd(g), nd(g));
    float l = glm::length(v);
    if (l > 1e-3f) return v / l;
  }
}

// A unit vector at angle acos(c) from the unit n.
vec3 atCosine(vec3 n, float c, std::mt19937& g) {
  vec3 t = randomUnit(g);
  t = glm::normalize(t - glm::dot(t, n) * n);
  return glm::normalize(c * n + std::sqrt(std::max(0.0f, 1.0f - c * c)) * t);
}

gpu::GpuMaterial material(uint32_t cls, std::mt19937& g) {
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const float exponents[] = {0.0f, 1.0f, 8.0f, 100.0f, 128.0f, 1000.0f};
  gpu::GpuMaterial m{};
  m.kd = vec3(u01(g), u01(g), u01(g));
  m.cls = cls;
  m.ks = vec3(u01(g), u01(g), u01(g));
  m.phong = g() % 3 == 0 ? 1.0f + 999.0f * u01(g) : exponents[g() % 6];
  m.absorption = vec3(0.0f);
  m.ior = 1.5f;
  m.r0 = g() % 2 ? 0.05f : u01(g);
  m.textureIndex = -1;
  m.flags = g() % 2 ? gpu::kMaterialFlagMetalSchlick : 0u;
  // Classic materials have unit highlight and mirror scales; glTF ones (lib/pbr.glsl) others.
  bool pbr = g() % 3 == 0;
  m.highlight = pbr ? 10.0f * u01(g) : 1.0f;
  m.mirror = pbr ? u01(g) : 1.0f;
  return m;
}

using ShaderShadeLocal = whitted::test::GpuTest;

TEST_F(ShaderShadeLocal, EveryClassMatchesReference) {
  std::mt19937 g(2024);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::vector<ShadeIn> in;
  for (int i = 0; i < 60000; ++i) {
    ShadeIn s;
    s.m = material(static_cast<uint32_t>(i % 4), g);
    vec3 n = randomUnit(g);
    float s0 = i % 10 == 0 ? 0.0f : (i % 10 == 1 ? 1.0f : u01(g));
    s.kdS = vec4(u01(g), u01(g), u01(g), s0);
    s.n = vec4(n, 0.0f);
    // v in front; l anywhere, grazing or near the mirror direction some of the time.
    float cv = i % 6 == 0 ? std::pow(10.0f, -6.0f * u01(g)) : u01(g);
    vec3 v = atCosine(n, cv, g);
    vec3 l;
    switch (i % 5) {
      case 0: l = atCosine(n, std::pow(10.0f, -7.0f * u01(g)), g); break;  // grazing light
      case 1: l = glm::normalize(ref::mirrorReflect(-v, n) + 0.05f * u01(g) * randomUnit(g)); break;
      case 2: l = atCosine(n, -u01(g), g); break;  // behind the surface
      default: l = atCosine(n, u01(g), g); break;
    }
    s.v = vec4(v, 0.0f);
    s.l = vec4(l, 0.0f);
    s.le = vec4(10.0f * u01(g), 10.0f * u01(g), 10.0f * u01(g), 0.0f);
    s.la = vec4(u01(g), u01(g), u01(g), 0.0f);
    in.push_back(s);
  }
  // Hand-picked: l = v = n (h = n exactly), l = -v, l on the horizon, unknown class, and each
  // input in turn NaN or infinite.
  const size_t edgeFirst = in.size();
  for (uint32_t cls = 0; cls < 5; ++cls) {
    ShadeIn s;
    s.m = material(cls, g);
    s.m.phong = 128.0f;
    s.kdS = vec4(0.5f, 0.6f, 0.7f, 1.0f);
    s.n = vec4(0.0f, 0.0f, 1.0f, 0.0f);
    s.v = s.n;
    s.l = s.n;
    s.le = vec4(1.0f);
    s.la = vec4(0.25f);
    in.push_back(s);
    ShadeIn t = s;
    t.v = vec4(0.6f, 0.0f, 0.8f, 0.0f);
    t.l = vec4(-0.6f, 0.0f, -0.8f, 0.0f);
    in.push_back(t);
    t.l = vec4(1.0f, 0.0f, 0.0f, 0.0f);
    in.push_back(t);
    for (float bad : {kNaN, kInf, -kInf}) {
      for (int field = 0; field < 7; ++field) {
        ShadeIn b = s;
        switch (field) {
          case 0: b.kdS.x = bad; break;
          case 1: b.kdS.w = bad; break;
          case 2: b.n.y = bad; break;
          case 3: b.v.x = bad; break;
          case 4: b.l.z = bad; break;
          case 5: b.le.y = bad; break;
          default: b.m.phong = bad; break;
        }
        b.la.x = bad;
        in.push_back(b);
      }
    }
  }
  auto dev = whitted::test::runShader<ShadeIn, ShadeOut>("test_shade_local", in);

  // Tolerances. Everything but pow is products, sums, one sqrt and one division, which the
  // device computed bit for bit like the CPU (measured worst below; a driver that fuses
  // multiply-adds would differ by a few ulps). pow(x, N) is exp2(N log2 x) on lavapipe, and
  // its log2 is accurate to a few 2^-24 in absolute terms, not relative ones: near h.n = 1 an
  // absolute error δ becomes a relative error N δ ln 2 of the result. Measured: about 8 ulps
  // at N = 1 and 2 N ulps at N = 1000 (printed below in units of (1 + N) 2^-24). Tolerance:
  // relative 8 (1 + N) 2^-24, plus absolute 1e-37 for results flushed to zero.
  // The pow-free outputs (ambient, reflection weight, coupled factor) get relative 8 ulps,
  // room for a fusing driver; lavapipe matches them exactly.
  const float kExactRel = 0x1p-21f;
  double worstUnits = 0.0;
  size_t bad = 0, inexact = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    const ShadeIn& s = in[i];
    vec3 kd(s.kdS), n(s.n), v(s.v), l(s.l);
    vec3 direct = ref::shadeDirect(s.m.cls, s.m, kd, n, v, l, vec3(s.le), s.kdS.w);
    float phong = ref::phongHighlight(n, v, l, s.m.phong);
    vec3 ambient = ref::shadeAmbient(s.m.cls, kd, n, v, vec3(s.la));
    float matte = ref::coupledMatte(glm::dot(n, v));
    vec3 refl = ref::reflectionWeight(s.m.cls, s.m, n, v);
    float maxc = ref::maxComponent(direct);
    const ShadeOut& o = dev[i];
    for (const vec4& w : {o.direct, o.ambient, o.reflect})
      for (int k = 0; k < 4; ++k)
        ASSERT_TRUE(std::isfinite(w[k]) && w[k] >= 0.0f)
            << "input " << i << " gives " << w[k] << " " << whitted::test::words(s);
    double exponent = std::isfinite(s.m.phong) ? std::max(0.0f, s.m.phong) : 0.0;
    float rel = float(8.0 * (1.0 + exponent) * 0x1p-24);
    bool ok = near(o.direct.w, phong, rel, 1e-37f);
    ok = ok && near(o.reflect.w, maxc, rel, 1e-37f) && near(o.ambient.w, matte, kExactRel, 0.0f);
    inexact += (o.ambient.w != matte) + (vec3(o.ambient) != ambient) + (vec3(o.reflect) != refl);
    for (int k = 0; k < 3; ++k) {
      ok = ok && near(o.direct[k], direct[k], rel, 1e-37f) &&
           near(o.ambient[k], ambient[k], kExactRel, 0.0f) && near(o.reflect[k], refl[k], kExactRel, 0.0f);
      if (direct[k] > 1e-30f)
        worstUnits = std::max(worstUnits, std::fabs(double(o.direct[k]) - direct[k]) / direct[k] /
                                              ((1.0 + exponent) * 0x1p-24));
    }
    if (i >= edgeFirst && s.m.cls > gpu::kMaterialPolished) {
      ok = ok && vec3(o.direct) == vec3(0.0f) && vec3(o.ambient) == vec3(0.0f) &&
           vec3(o.reflect) == vec3(0.0f);
    }
    if (!ok && ++bad <= 8)
      ADD_FAILURE() << "shading mismatch at input " << i << " (class " << s.m.cls
                    << "): " << whitted::test::words(s) << "\n  device " << whitted::test::words(o)
                    << "\n  cpu direct " << direct.x << " " << direct.y << " " << direct.z << " phong "
                    << phong << " ambient " << ambient.x << " matte " << matte << " refl " << refl.x
                    << " max " << maxc;
  }
  EXPECT_EQ(bad, 0u);
  std::printf(
      "  [measured] shadeDirect / phongHighlight worst relative error %.3g x (1 + N) 2^-24;"
      " shadeAmbient, reflectionWeight, coupledMatte: %zu of %zu results not bit-identical\n",
      worstUnits, inexact, 3 * in.size());
}

// The terms docs/MODEL.md lists, checked on the reference with numbers worked by hand.
TEST(ShaderShadeLocalReference, ClassTermsAgreeWithModel) {
  gpu::GpuMaterial m{};
  m.ks = vec3(0.8f, 0.6f, 0.4f);
  m.phong = 2.0f;
  m.r0 = 0.05f;
  m.highlight = 1.0f;
  m.mirror = 1.0f;
  vec3 n(0.0f, 0.0f, 1.0f), kd(0.5f), le(2.0f), la(0.3f), none(0.0f);
  vec3 v = glm::normalize(vec3(1.0f, 0.0f, 1.0f));
  vec3 l = glm::normalize(vec3(-1.0f, 0.0f, 1.0f));
  // h = n, so (h.n)^N = 1; n.l = n.v = 1/sqrt 2.
  const float c = std::sqrt(0.5f);
  EXPECT_NEAR(ref::phongHighlight(n, v, l, 50.0f), 1.0f, 1e-6f);
  EXPECT_EQ(ref::phongHighlight(n, v, -l, 50.0f), 0.0f);  // light behind: no highlight
  vec3 diffuse = ref::shadeDirect(gpu::kMaterialDiffuse, m, kd, n, v, l, le, 0.5f);
  EXPECT_NEAR(diffuse.x, 0.5f * 0.5f * 2.0f * c, 1e-6f);
  // Metals and dielectrics have no diffuse term (kd = 0 but for a glTF rough remainder).
  vec3 metal = ref::shadeDirect(gpu::kMaterialMetal, m, none, n, v, l, le, 1.0f);
  EXPECT_NEAR(metal.y, 0.6f * 2.0f, 1e-5f);
  vec3 glass = ref::shadeDirect(gpu::kMaterialDielectric, m, none, n, v, l, le, 1.0f);
  EXPECT_NEAR(glass.z, 2.0f, 1e-5f);
  // The glTF scales: highlight H, the rough remainder kd le (n.l), the mirror fade.
  gpu::GpuMaterial rough = m;
  rough.highlight = 0.25f;
  rough.mirror = 0.5f;
  EXPECT_NEAR(ref::shadeDirect(gpu::kMaterialMetal, rough, kd, n, v, l, le, 1.0f).y,
              0.6f * 2.0f * 0.25f + 0.5f * 2.0f * c, 1e-5f);
  EXPECT_NEAR(ref::reflectionWeight(gpu::kMaterialMetal, rough, n, v).x, 0.4f, 1e-6f);
  EXPECT_EQ(ref::shadeAmbient(gpu::kMaterialMetal, kd, n, v, la), kd * la);
  float f = 1.0f - std::pow(1.0f - c, 5.0f);
  vec3 polished = ref::shadeDirect(gpu::kMaterialPolished, m, kd, n, v, l, le, 1.0f);
  EXPECT_NEAR(polished.x, 2.0f * (0.5f * f * f + 1.0f), 1e-5f);
  EXPECT_NEAR(ref::shadeAmbient(gpu::kMaterialPolished, kd, n, v, la).x, 0.5f * f * 0.3f, 1e-6f);
  EXPECT_EQ(ref::shadeAmbient(gpu::kMaterialDiffuse, kd, n, v, la), kd * la);
  EXPECT_EQ(ref::shadeAmbient(gpu::kMaterialMetal, none, n, v, la), vec3(0.0f));
  EXPECT_EQ(ref::shadeAmbient(gpu::kMaterialDielectric, none, n, v, la), vec3(0.0f));
  // Reflection weights: the paper's constant metal, rtrt's Schlick metal, polished Schlick.
  EXPECT_EQ(ref::reflectionWeight(gpu::kMaterialMetal, m, n, v), m.ks);
  m.flags = gpu::kMaterialFlagMetalSchlick;
  float w5 = std::pow(1.0f - c, 5.0f);
  EXPECT_NEAR(ref::reflectionWeight(gpu::kMaterialMetal, m, n, v).z, 0.4f + 0.6f * w5, 1e-6f);
  EXPECT_EQ(ref::reflectionWeight(gpu::kMaterialMetal, m, n, n), m.ks);  // normal incidence
  EXPECT_NEAR(ref::reflectionWeight(gpu::kMaterialPolished, m, n, v).x, 0.05f + 0.95f * w5, 1e-6f);
  EXPECT_EQ(ref::reflectionWeight(gpu::kMaterialDiffuse, m, n, v), vec3(0.0f));
  EXPECT_EQ(ref::maxComponent(vec3(0.1f, 0.7f, 0.3f)), 0.7f);
}

}  // namespace
