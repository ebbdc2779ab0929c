// lib/pbr.glsl on the device against src/ref/pbr.cpp: the glTF-to-class mapping of
// docs/MODEL.md ("glTF") for random and hand-picked samples, and the mapping's rules checked
// on the reference with values worked by hand.
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "harness.h"
#include "ref/pbr.h"

namespace {

namespace ref = whitted::ref;
using glm::vec3;

static_assert(sizeof(ref::PbrSample) == 80 && sizeof(gpu::GpuMaterial) == 80);

using ShaderShadePbr = whitted::test::GpuTest;

TEST_F(ShaderShadePbr, MappingMatchesReference) {
  std::mt19937 g(14);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const float grid[] = {0.0f, 0.25f, 0.4999f, 0.5f, 0.6f, 1.0f};
  std::vector<ref::PbrSample> in;
  for (int i = 0; i < 4000; ++i) {
    ref::PbrSample p;
    bool onGrid = i % 2 == 0;
    auto pick = [&]() { return onGrid ? grid[g() % 6] : u01(g); };
    p.base = vec3(u01(g), u01(g), u01(g)) * (i % 7 == 0 ? 2.0f : 1.0f);  // out of range too
    p.metallic = pick();
    p.roughness = pick();
    p.transmission = pick();
    p.ior = i % 11 == 0 ? 0.5f : 1.0f + 1.5f * u01(g);
    p.specular = u01(g) * 2.0f;
    p.specularColor = vec3(u01(g), u01(g), u01(g));
    p.clearcoat = i % 3 == 0 ? pick() : 0.0f;
    p.clearcoatRoughness = pick();
    p.attenuation = vec3(u01(g), u01(g), u01(g));
    p.flags = g() % 2 ? gpu::kPbrFlagThin : 0u;
    in.push_back(p);
  }
  whitted::test::HarnessPush push;
  push.pad = gpu::kMaterialFlagPolishedNl;
  auto dev = whitted::test::runShader<ref::PbrSample, gpu::GpuMaterial>("test_shade_pbr", in, push);
  size_t bad = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    gpu::GpuMaterial want = ref::pbrMaterial(in[i], push.pad);
    const gpu::GpuMaterial& got = dev[i];
    // Products, sums, one division and clamps: bit-identical on a driver that does not fuse.
    bool same = got.cls == want.cls && got.flags == want.flags && got.textureIndex == want.textureIndex;
    auto near = [](float a, float b) { return std::fabs(a - b) <= 4e-7f * std::max(1.0f, std::fabs(b)); };
    for (int k = 0; k < 3; ++k)
      same = same && near(got.kd[k], want.kd[k]) && near(got.ks[k], want.ks[k]) &&
             near(got.absorption[k], want.absorption[k]);
    same = same && near(got.phong, want.phong) && near(got.ior, want.ior) && near(got.r0, want.r0) &&
           near(got.highlight, want.highlight) && near(got.mirror, want.mirror);
    if (!same && ++bad <= 5)
      ADD_FAILURE() << "sample " << i << ": device class " << got.cls << " highlight " << got.highlight
                    << " mirror " << got.mirror << ", reference class " << want.cls << " highlight "
                    << want.highlight << " mirror " << want.mirror;
  }
  EXPECT_EQ(bad, 0u);
}

// The rules of docs/MODEL.md ("glTF") with numbers worked by hand.
TEST(ShaderShadePbrReference, ClassesAndCoefficientsFollowTheModel) {
  ref::PbrSample p;
  p.base = vec3(0.8f, 0.6f, 0.4f);
  // Smooth metal: a Schlick mirror of the base colour, no remainder.
  p.metallic = 1.0f;
  p.roughness = 0.0f;
  gpu::GpuMaterial m = ref::pbrMaterial(p, 0);
  EXPECT_EQ(m.cls, gpu::kMaterialMetal);
  EXPECT_EQ(m.ks, p.base);
  EXPECT_EQ(m.mirror, 1.0f);
  EXPECT_EQ(m.kd, vec3(0.0f));
  EXPECT_NE(m.flags & gpu::kMaterialFlagMetalSchlick, 0u);
  EXPECT_EQ(m.phong, 10000.0f);
  EXPECT_NEAR(m.highlight, 10002.0f / 8.0f, 1e-3f);
  // Rough metal (the glTF default, metallic 1 roughness 1): not a mirror; its colour is lit
  // as a diffuse remainder and its highlight is the broad N = 1 lobe.
  p.roughness = 1.0f;
  m = ref::pbrMaterial(p, 0);
  EXPECT_EQ(m.cls, gpu::kMaterialMetal);
  EXPECT_EQ(m.mirror, 0.0f);
  EXPECT_EQ(m.kd, p.base);
  EXPECT_EQ(m.phong, 1.0f);
  EXPECT_NEAR(m.highlight, 3.0f / 8.0f, 1e-7f);
  // Half way (r = 0.3): fade (1 - 0.5)^2 = 0.25.
  p.roughness = 0.3f;
  m = ref::pbrMaterial(p, 0);
  EXPECT_NEAR(m.mirror, 0.25f, 1e-6f);
  EXPECT_NEAR(m.kd.x, 0.75f * 0.8f, 1e-6f);
  // Rough plastic: diffuse. Smoother plastic: polished, r0 = F0 = 0.04 at ior 1.5.
  p.metallic = 0.0f;
  p.roughness = 0.8f;
  EXPECT_EQ(ref::pbrMaterial(p, 0).cls, gpu::kMaterialDiffuse);
  EXPECT_EQ(ref::pbrMaterial(p, 0).kd, p.base);
  p.roughness = 0.2f;
  m = ref::pbrMaterial(p, 0);
  EXPECT_EQ(m.cls, gpu::kMaterialPolished);
  EXPECT_NEAR(m.r0, 0.04f, 1e-7f);
  EXPECT_NEAR(m.highlight, 0.04f * (ref::pbrPhong(0.2f) + 2.0f) / 8.0f, 1e-6f);
  // KHR_materials_specular scales F0; a clear coat makes a rough plastic polished.
  p.specular = 0.5f;
  EXPECT_NEAR(ref::pbrMaterial(p, 0).r0, 0.02f, 1e-7f);
  p.specular = 1.0f;
  p.roughness = 1.0f;
  p.clearcoat = 1.0f;
  p.clearcoatRoughness = 0.0f;
  m = ref::pbrMaterial(p, 0);
  EXPECT_EQ(m.cls, gpu::kMaterialPolished);
  EXPECT_EQ(m.mirror, 1.0f);
  EXPECT_EQ(m.phong, 10000.0f);
  // Transmission: a dielectric tinted by the base colour; thin-walled ones absorb nothing.
  p.clearcoat = 0.0f;
  p.transmission = 1.0f;
  p.roughness = 0.0f;
  p.attenuation = vec3(0.5f);
  p.flags = 0;
  m = ref::pbrMaterial(p, 0);
  EXPECT_EQ(m.cls, gpu::kMaterialDielectric);
  EXPECT_EQ(m.ks, p.base);
  EXPECT_EQ(m.absorption, vec3(0.5f));
  EXPECT_EQ(m.flags & gpu::kMaterialFlagThin, 0u);
  p.flags = gpu::kPbrFlagThin;
  m = ref::pbrMaterial(p, 0);
  EXPECT_EQ(m.absorption, vec3(0.0f));
  EXPECT_NE(m.flags & gpu::kMaterialFlagThin, 0u);
  // A transmissive metal is a metal.
  p.metallic = 1.0f;
  EXPECT_EQ(ref::pbrMaterial(p, 0).cls, gpu::kMaterialMetal);
}

}  // namespace
