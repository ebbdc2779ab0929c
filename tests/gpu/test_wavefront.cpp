// The wavefront renderer against the megakernel: the same image (to float rounding; the tree is
// summed in another order), the same ray counts, the same AOVs, on scenes of every material
// class, and queue overflow handled by rerunning passes without changing the image.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <ostream>

#include "render/wavefront.h"
#include "render_util.h"

namespace {

using whitted::RenderOutput;
using whitted::RenderSettings;
using whitted::Scene;

Scene load(const std::string& rel) { return whitted::test::loadRepoScene(rel); }

RenderSettings small() {
  RenderSettings rs;
  rs.width = 64;
  rs.height = 48;
  return rs;
}

struct Pair {
  RenderOutput mega, wave;
  whitted::WavefrontInfo info;
};

// One compiled, uploaded scene and its renderer, rendered by either kernel.
struct Rig {
  whitted::CompiledScene compiled;
  whitted::GpuScene gpuScene;
  std::optional<whitted::Renderer> renderer;
  whitted::Camera cam;
  RenderSettings rs;

  Rig(const Scene& scene, RenderSettings settings) : rs(settings) {
    auto c = whitted::compileScene(scene, rs);
    if (!c) throw std::runtime_error(c.error().message);
    compiled = std::move(c.value());
    auto camera = whitted::resolveCamera(scene, compiled, rs);
    if (!camera) throw std::runtime_error(camera.error().message);
    cam = camera.value();
    auto g = whitted::uploadScene(whitted::test::gpu(), compiled);
    if (!g) throw std::runtime_error(g.error().message);
    gpuScene = std::move(g.value());
    glm::ivec2 size = whitted::resolveSize(scene, rs);
    rs.width = size.x;
    rs.height = size.y;
    renderer.emplace(whitted::test::gpu(), compiled, gpuScene);
  }
  RenderOutput mega(bool aov) {
    rs.wavefront = false;
    auto out = renderer->render(cam, rs, aov);
    if (!out) throw std::runtime_error(out.error().message);
    return std::move(out.value());
  }
  RenderOutput wave(bool aov, whitted::WavefrontInfo* info, uint32_t queueFactor = 2) {
    rs.wavefront = true;
    auto out = whitted::renderWavefront(whitted::test::gpu(), *renderer, cam, rs, aov, {}, info, queueFactor);
    if (!out) throw std::runtime_error(out.error().message);
    return std::move(out.value());
  }
};

// Both renders of one compiled, uploaded scene.
Pair renderBoth(const Scene& scene, RenderSettings rs, bool aov = false, uint32_t queueFactor = 2) {
  Rig rig(scene, rs);
  Pair p;
  p.mega = rig.mega(aov);
  p.wave = rig.wave(aov, &p.info, queueFactor);
  return p;
}

float maxAbsDiff(const whitted::Image& a, const whitted::Image& b) {
  EXPECT_EQ(a.pixels.size(), b.pixels.size());
  float m = 0.0f;
  for (size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i) {
    float d = std::fabs(a.pixels[i] - b.pixels[i]);
    if (!(d <= m)) m = std::isnan(d) ? INFINITY : d;
  }
  return m;
}

void expectSameCounts(const whitted::RayCounts& a, const whitted::RayCounts& b) {
  EXPECT_EQ(a.primary, b.primary);
  EXPECT_EQ(a.shadow, b.shadow);
  EXPECT_EQ(a.reflection, b.reflection);
  EXPECT_EQ(a.refraction, b.refraction);
  EXPECT_EQ(a.other, b.other);
}

struct Case {
  const char* scene;
  whitted::ShadowMode shadows;
  whitted::AmbientMode ambient;
};

// How gtest (and so ctest's test name) shows a case: "scenes/glass.json hard exact". Without it
// the name held the bytes of the case, the scene pointer's address among them, which ASLR moves.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.scene << ' ' << whitted::toString(c.shadows) << ' ' << whitted::toString(c.ambient);
}

class RenderWavefrontScenes : public whitted::test::GpuTest, public ::testing::WithParamInterface<Case> {};

// Deterministic modes: the same image to 1e-4, the same rays.
TEST_P(RenderWavefrontScenes, MatchesTheMegakernel) {
  Case c = GetParam();
  RenderSettings rs = small();
  rs.shadows = c.shadows;
  rs.ambient = c.ambient;
  auto p = renderBoth(load(c.scene), rs);
  EXPECT_LE(maxAbsDiff(p.mega.color, p.wave.color), 1e-4f);
  expectSameCounts(p.mega.rays, p.wave.rays);
  EXPECT_GT(p.wave.rays.primary, 0u);
  EXPECT_EQ(p.info.droppedRays, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, RenderWavefrontScenes,
    ::testing::Values(
        Case{"scenes/default.json", whitted::ShadowMode::Soft, whitted::AmbientMode::Paper},
        Case{"scenes/glass.json", whitted::ShadowMode::Soft, whitted::AmbientMode::Paper},
        Case{"scenes/glass.json", whitted::ShadowMode::Hard, whitted::AmbientMode::Exact},
        Case{"scenes/cornell.json", whitted::ShadowMode::Hard, whitted::AmbientMode::Constant},
        Case{"scenes/soft_shadows.json", whitted::ShadowMode::Soft, whitted::AmbientMode::Paper},
        Case{"scenes/spd/balls_s1.nff", whitted::ShadowMode::Soft, whitted::AmbientMode::Paper},
        Case{"scenes/spd/teapot_s2.nff", whitted::ShadowMode::Hard, whitted::AmbientMode::Paper},
        Case{"scenes/gltf/BoxTextured/BoxTextured.glb", whitted::ShadowMode::Soft,
             whitted::AmbientMode::Exact}));

using RenderWavefront = whitted::test::GpuTest;

// Several samples per pixel: the stratified offsets are keyed alike, so the image still agrees.
TEST_F(RenderWavefront, JitteredSamplesMatch) {
  RenderSettings rs = small();
  rs.spp = 4;
  rs.tileSize = 24;  // partial tiles at the right and bottom edges
  auto p = renderBoth(load("scenes/glass.json"), rs);
  EXPECT_LE(maxAbsDiff(p.mega.color, p.wave.color), 1e-4f);
  expectSameCounts(p.mega.rays, p.wave.rays);
}

// The AOVs come from the same pixel-centre ray.
TEST_F(RenderWavefront, AovsMatch) {
  auto p = renderBoth(load("scenes/default.json"), small(), true);
  EXPECT_LE(maxAbsDiff(p.mega.normal, p.wave.normal), 1e-6f);
  size_t differ = 0;
  for (size_t i = 0; i < p.mega.depth.pixels.size(); ++i) {
    float a = p.mega.depth.pixels[i], b = p.wave.depth.pixels[i];
    if (!(a == b || std::fabs(a - b) <= 1e-6f * std::fabs(a))) ++differ;
  }
  EXPECT_EQ(differ, 0u);
}

// Stochastic modes: the camera ray draws the megakernel's random numbers, so with no secondary
// rays the estimates agree exactly; deeper rays draw streams of their own, so the image agrees
// in the mean and the ray counts (which do not depend on the draws) exactly.
TEST_F(RenderWavefront, StochasticModes) {
  RenderSettings rs = small();
  rs.shadows = whitted::ShadowMode::Area;
  rs.lightSamples = 4;
  rs.ambient = whitted::AmbientMode::Traced;
  rs.ambientSamples = 4;
  rs.maxDepth = 0;
  auto flat = renderBoth(load("scenes/default.json"), rs);
  EXPECT_LE(maxAbsDiff(flat.mega.color, flat.wave.color), 1e-4f);
  expectSameCounts(flat.mega.rays, flat.wave.rays);

  rs.maxDepth = 8;
  rs.spp = 4;
  auto deep = renderBoth(load("scenes/glass.json"), rs);
  expectSameCounts(deep.mega.rays, deep.wave.rays);
  double sumMega = 0, sumWave = 0;
  for (size_t i = 0; i < deep.mega.color.pixels.size(); ++i) {
    sumMega += deep.mega.color.pixels[i];
    sumWave += deep.wave.color.pixels[i];
  }
  EXPECT_GT(sumMega, 0.0);
  EXPECT_NEAR(sumWave / sumMega, 1.0, 0.02);
}

// Queues of one ray per pixel overflow on a deep glass tree without pruning: the passes that
// overflow are rerun in halves until they fit, and the image and counts do not change.
TEST_F(RenderWavefront, QueueOverflowIsRerunNotLost) {
  RenderSettings rs = small();
  rs.minWeight = 0.0f;
  rs.maxDepth = 6;
  rs.tileSize = 32;
  auto p = renderBoth(load("scenes/glass.json"), rs, false, 1);
  EXPECT_GT(p.info.retriedPasses, 0u) << "the case should overflow a queue of one ray per pixel";
  EXPECT_EQ(p.info.droppedRays, 0u);
  EXPECT_LE(maxAbsDiff(p.mega.color, p.wave.color), 1e-4f);
  expectSameCounts(p.mega.rays, p.wave.rays);
}

// The same image to the bit in every run: a pixel's contributions are summed in integers
// (fixed point), so the order in which the invocations add them does not matter. Summed as
// floats in that order, four runs of this case gave four different images.
TEST_F(RenderWavefront, SameImageInEveryRun) {
  RenderSettings rs;
  rs.width = 160;
  rs.height = 120;
  rs.spp = 2;
  Rig rig(load("scenes/glass.json"), rs);
  whitted::WavefrontInfo info;
  RenderOutput first = rig.wave(false, &info);
  for (int run = 1; run < 4; ++run) {
    RenderOutput again = rig.wave(false, &info);
    ASSERT_EQ(first.color.pixels.size(), again.color.pixels.size());
    EXPECT_EQ(std::memcmp(first.color.pixels.data(), again.color.pixels.data(),
                          first.color.pixels.size() * sizeof(float)),
              0)
        << "run " << run << " differs from the first";
  }
}

// The knob selects the kernel.
TEST_F(RenderWavefront, KernelKnob) {
  RenderSettings rs;
  bool known = false;
  EXPECT_TRUE(whitted::applyKnob(rs, "--kernel", "wavefront", &known));
  EXPECT_TRUE(known);
  EXPECT_TRUE(rs.wavefront);
  EXPECT_TRUE(whitted::applyKnob(rs, "--kernel", "mega", &known));
  EXPECT_FALSE(rs.wavefront);
  EXPECT_FALSE(whitted::applyKnob(rs, "--kernel", "other", &known));
}

}  // namespace
