// Bounded work per invocation (docs/work-per-invocation.md): whole ray trees and every
// sample of every knob at its maximum, whatever the driver's loop budget. The megakernel
// suspends a sample before its work reaches RenderSettings::loopBudget and resumes it in a later
// dispatch; these tests check that the split changes nothing and that nothing is lost: ray
// counts against the wavefront (one ray per invocation, so no invocation comes near the limit),
// image means against a render with a sixteenth of the samples, and the truncation detector
// against a budget lavapipe cannot honour.
#include <cmath>

#include "render/wavefront.h"
#include "render_util.h"

namespace {

using whitted::RenderOutput;
using whitted::RenderSettings;
using whitted::Scene;

Scene loadFor(const std::string& rel, const RenderSettings& rs) {
  auto s = whitted::loadSceneFor(std::string(WHITTED_SOURCE_DIR) + "/" + rel, rs);
  if (!s) throw std::runtime_error(s.error().message);
  return std::move(s.value());
}

double mean(const whitted::Image& im) {
  double sum = 0.0;
  for (float v : im.pixels) sum += v;
  return im.pixels.empty() ? 0.0 : sum / double(im.pixels.size());
}

// Megakernel renders of one uploaded scene with several settings.
struct Bench {
  Scene scene;
  whitted::CompiledScene compiled;
  whitted::GpuScene gpu;
  whitted::Camera camera;
  std::unique_ptr<whitted::Renderer> renderer;

  // The scene with the settings' scene knobs applied (rs.scene, as the command line does).
  Bench(const std::string& path, const RenderSettings& rs) : scene(loadFor(path, rs)) {
    auto c = whitted::compileScene(scene, rs);
    if (!c) throw std::runtime_error(c.error().message);
    compiled = std::move(c.value());
    auto cam = whitted::resolveCamera(scene, compiled, rs);
    if (!cam) throw std::runtime_error(cam.error().message);
    camera = *cam;
    auto g = whitted::uploadScene(whitted::test::gpu(), compiled);
    if (!g) throw std::runtime_error(g.error().message);
    gpu = std::move(g.value());
    renderer = std::make_unique<whitted::Renderer>(whitted::test::gpu(), compiled, gpu);
  }
  RenderOutput render(const RenderSettings& rs) {
    auto out = rs.wavefront ? whitted::renderWavefront(whitted::test::gpu(), *renderer, camera, rs, false)
                            : renderer->render(camera, rs, false);
    if (!out) throw std::runtime_error(out.error().message);
    return std::move(out.value());
  }
};

// The case: 25 absorbing glass spheres before a metal wall, 8 point lights, depth 16,
// no weight cutoff. Before the budget, lavapipe cut the megakernel's trees short and it traced
// 0.38x the wavefront's reflection rays, with nothing reported.
RenderSettings deepTrees() {
  RenderSettings rs;
  rs.width = 48;
  rs.height = 36;
  rs.shadows = whitted::ShadowMode::Hard;
  rs.maxDepth = 16;
  rs.minWeight = 0.0f;
  return rs;
}

using WorkBound = whitted::test::GpuTest;

TEST_F(WorkBound, DeepTreesTraceEveryRayOfTheTree) {
  RenderSettings rs = deepTrees();
  Bench b("scenes/deep_glass.json", rs);
  RenderOutput mega = b.render(rs);
  rs.wavefront = true;
  RenderOutput wave = b.render(rs);
  EXPECT_EQ(mega.rays.truncated, 0u);
  EXPECT_EQ(wave.rays.truncated, 0u);
  EXPECT_EQ(mega.rays.primary, uint64_t(rs.width) * rs.height);
  EXPECT_EQ(mega.rays.reflection, wave.rays.reflection);
  EXPECT_EQ(mega.rays.refraction, wave.rays.refraction);
  EXPECT_EQ(mega.rays.shadow, wave.rays.shadow);
  EXPECT_GT(mega.rays.reflection, 20u * mega.rays.primary);  // the trees really are deep
  EXPECT_GT(mega.resumeSubmissions, 0u);                     // and needed resuming
  EXPECT_NEAR(mean(mega.color), mean(wave.color), 1e-4 * mean(wave.color));
}

// Suspending every few hundred iterations instead of every few thousand: the same rays with the
// same random numbers in the same order, so the same image to the bit.
TEST_F(WorkBound, TheSplitDoesNotChangeTheImage) {
  RenderSettings rs = deepTrees();
  rs.width = 24;
  rs.height = 18;
  rs.shadows = whitted::ShadowMode::Area;  // random numbers drawn along the tree
  rs.lightSamples = 2;
  rs.maxDepth = 10;
  Bench b("scenes/deep_glass.json", rs);
  RenderOutput a = b.render(rs);
  rs.loopBudget = 200;
  RenderOutput c = b.render(rs);
  EXPECT_EQ(a.rays.truncated + c.rays.truncated, 0u);
  EXPECT_EQ(a.rays.shadow, c.rays.shadow);
  EXPECT_EQ(a.rays.reflection, c.rays.reflection);
  EXPECT_GT(c.resumeSubmissions, a.resumeSubmissions);
  ASSERT_EQ(a.color.pixels.size(), c.color.pixels.size());
  size_t diff = 0;
  for (size_t i = 0; i < a.color.pixels.size(); ++i) diff += a.color.pixels[i] != c.color.pixels[i];
  EXPECT_EQ(diff, 0u);
}

// A fresh dispatch suspends a sample as a restart record until its renderer has seen one
// suspend, then with its whole state (Renderer::keyFor, kSaveState): the first render of a
// renderer takes the first path, the second the other. Same rays, same counts, same bits.
TEST_F(WorkBound, RestartRecordsAndWholeStatesGiveTheSameImage) {
  RenderSettings rs = deepTrees();
  rs.width = 24;
  rs.height = 18;
  rs.shadows = whitted::ShadowMode::Area;
  rs.lightSamples = 2;
  rs.maxDepth = 10;
  rs.loopBudget = 200;
  Bench b("scenes/deep_glass.json", rs);
  RenderOutput restarted = b.render(rs);
  RenderOutput saved = b.render(rs);
  EXPECT_GT(restarted.resumeSubmissions, 0u);
  EXPECT_GT(saved.resumeSubmissions, 0u);
  EXPECT_EQ(restarted.rays.truncated + saved.rays.truncated, 0u);
  EXPECT_EQ(restarted.rays.primary, uint64_t(rs.width) * rs.height);
  EXPECT_EQ(restarted.rays.primary, saved.rays.primary);
  EXPECT_EQ(restarted.rays.shadow, saved.rays.shadow);
  EXPECT_EQ(restarted.rays.reflection, saved.rays.reflection);
  EXPECT_EQ(restarted.rays.refraction, saved.rays.refraction);
  ASSERT_EQ(restarted.color.pixels.size(), saved.color.pixels.size());
  size_t diff = 0;
  for (size_t i = 0; i < saved.color.pixels.size(); ++i)
    diff += restarted.color.pixels[i] != saved.color.pixels[i];
  EXPECT_EQ(diff, 0u);
}

// Area-light samples at the knob's maximum: before the budget, 4096 samples rendered 8 % darker
// than 256 on lavapipe. Now the mean agrees to the noise and every sample is traced.
TEST_F(WorkBound, AreaLightSamplesAtTheMaximumKeepTheMean) {
  RenderSettings rs;
  rs.width = 24;
  rs.height = 18;
  rs.shadows = whitted::ShadowMode::Area;
  Bench b("scenes/soft_shadows.json", rs);
  rs.lightSamples = 256;
  RenderOutput few = b.render(rs);
  rs.lightSamples = 4096;
  RenderOutput many = b.render(rs);
  EXPECT_EQ(few.rays.truncated + many.rays.truncated, 0u);
  // Every shading point traces all its samples (a sample from inside the light traces none).
  EXPECT_NEAR(double(many.rays.shadow) / double(few.rays.shadow), 16.0, 0.01);
  EXPECT_NEAR(mean(many.color), mean(few.color), 0.005 * mean(few.color));
}

TEST_F(WorkBound, TracedAmbientSamplesAtTheMaximumKeepTheMean) {
  RenderSettings rs;
  rs.width = 24;
  rs.height = 18;
  rs.ambient = whitted::AmbientMode::Traced;
  rs.shadows = whitted::ShadowMode::Hard;
  Bench b("scenes/soft_shadows.json", rs);
  rs.ambientSamples = 256;
  RenderOutput few = b.render(rs);
  rs.ambientSamples = 4096;
  RenderOutput many = b.render(rs);
  EXPECT_EQ(few.rays.truncated + many.rays.truncated, 0u);
  EXPECT_NEAR(mean(many.color), mean(few.color), 0.005 * mean(few.color));
  EXPECT_GT(many.rays.other, 12u * few.rays.other);
}

// The wavefront traces a hit's visibility samples inline in its shade stage, in chunks of
// loopBudget / 64 queries per dispatch. At both knobs' maximum (8192 queries per hit here: far
// past lavapipe's loop limit in one invocation, which cut them and made the render fail before
// the chunks), every sample is traced, the random numbers are keyed by sample slot so the chunk
// size changes nothing but summation order, and at depth 0 the image is the megakernel's.
TEST_F(WorkBound, WavefrontSampleChunksTraceEverySample) {
  RenderSettings rs;
  rs.width = 16;
  rs.height = 12;
  rs.shadows = whitted::ShadowMode::Area;
  rs.ambient = whitted::AmbientMode::Traced;
  rs.lightSamples = 4096;
  rs.ambientSamples = 4096;
  rs.maxDepth = 0;
  rs.wavefront = true;
  Bench b("scenes/soft_shadows.json", rs);
  RenderOutput chunked = b.render(rs);  // the default budget: 64 queries per chunk
  rs.loopBudget = 64 * 1024;            // 1024 queries per chunk
  RenderOutput coarse = b.render(rs);
  rs.loopBudget = RenderSettings{}.loopBudget;
  rs.wavefront = false;
  RenderOutput mega = b.render(rs);
  for (const RenderOutput* o : {&chunked, &coarse, &mega}) {
    EXPECT_EQ(o->rays.truncated, 0u);
    EXPECT_EQ(o->rays.shadow, mega.rays.shadow);
    EXPECT_EQ(o->rays.other, mega.rays.other);
  }
  // Every camera hit traces all its ambient samples but those below the true surface.
  EXPECT_GT(mega.rays.other, 3000u * mega.rays.primary / 2);
  ASSERT_EQ(chunked.color.pixels.size(), mega.color.pixels.size());
  float worst = 0.0f, worstCoarse = 0.0f;
  for (size_t i = 0; i < mega.color.pixels.size(); ++i) {
    float scale = std::max(1.0f, std::abs(mega.color.pixels[i]));
    worst = std::max(worst, std::abs(chunked.color.pixels[i] - mega.color.pixels[i]) / scale);
    worstCoarse = std::max(worstCoarse, std::abs(chunked.color.pixels[i] - coarse.color.pixels[i]) / scale);
  }
  // Sums of 4096 samples in another order: a few float roundings apart (a wrong key would
  // differ by the noise, about 1/sqrt(4096) = 1.6 %).
  EXPECT_LT(worst, 1e-4f);
  EXPECT_LT(worstCoarse, 1e-4f);
  EXPECT_GT(mean(mega.color), 0.0);
}

// The detector: with a budget far beyond what lavapipe allows, its loop limit cuts the deep
// trees, and the render says so (the command line then exits 1). On a driver without such a
// limit nothing is cut and nothing is reported.
TEST_F(WorkBound, ADriverLoopLimitIsReported) {
  RenderSettings rs = deepTrees();
  rs.width = 8;
  rs.height = 8;
  // Eight shadow rays per light and hit (the lights given a radius): trees of far more than
  // 65535 loop iterations (the hard-shadow trees alone no longer reach it).
  rs.shadows = whitted::ShadowMode::Area;
  rs.lightSamples = 8;
  rs.scene.lightRadius = 0.1f;
  rs.loopBudget = 1 << 30;
  Bench b("scenes/deep_glass.json", rs);
  RenderOutput cut = b.render(rs);
  rs.loopBudget = RenderSettings{}.loopBudget;
  RenderOutput whole = b.render(rs);
  EXPECT_EQ(whole.rays.truncated, 0u);
  bool lavapipe = whitted::test::gpu().deviceName().find("llvmpipe") != std::string::npos;
  if (lavapipe) {
    EXPECT_GT(cut.rays.truncated, 0u);
    EXPECT_LT(cut.rays.reflection, whole.rays.reflection);
  } else {
    EXPECT_EQ(cut.rays.reflection, whole.rays.reflection);
  }
}

}  // namespace
