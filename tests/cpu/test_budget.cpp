// The cost model's arithmetic and the quality ladder (src/budget/): predictions from hand-made
// pilot rows against values worked by hand, the fits against the costs that made their rows,
// the cache's JSON, the per-scene ladder and the choice of a rung for a budget. No device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include "budget/cost_model.h"
#include "budget/ladder.h"
#include "shared/gpu_types.h"

namespace {

using namespace whitted;
using namespace whitted::budget;

RenderSettings sized(int w, int h) {
  RenderSettings s;
  s.width = w;
  s.height = h;
  return s;
}

// A model with one pilot row of `target`'s variant: `ms` in one submission, the given rays, over
// the pixels of the target's pilot bands.
CostModel oneRow(const RenderSettings& target, double ms, std::array<double, kRayKinds> rays) {
  CostModel m;
  m.submitMs = 0.5;
  double px = 0;
  for (const RenderSettings& b : pilotBands(target)) {
    const glm::ivec4 r = imageRegion(b);
    px += double(r.z - r.x) * (r.w - r.y);
  }
  m.rows.push_back({pilotKey(target), target.width, target.height, ms, 1.0, rays, 1, 1, px});
  return m;
}

TEST(CostModel, PilotKeyIgnoresWhatThePredictionScales) {
  RenderSettings a = sized(1280, 720), b = a;
  b.spp = 16;
  b.seed = 7;
  b.region = glm::ivec4(0, 0, 640, 360);
  EXPECT_EQ(pilotKey(a), pilotKey(b));  // samples, seed and region are scaled or change no cost
  RenderSettings c = a;
  c.shadows = ShadowMode::Hard;
  EXPECT_NE(pilotKey(a), pilotKey(c));
  // Another size or tile: another pilot (the cost of a pixel depends on the resolution, and
  // --primary-pass auto plans by tiles).
  EXPECT_NE(pilotKey(a), pilotKey(sized(640, 360)));
  RenderSettings d = a;
  d.tileSize = 64;
  EXPECT_NE(pilotKey(a), pilotKey(d));
}

TEST(CostModel, PilotBandsSampleTheImageAtItsSize) {
  for (auto [w, h] : {std::pair{640, 360}, {1280, 720}, {1920, 1080}, {333, 2000}}) {
    RenderSettings t = sized(w, h);
    t.spp = 8;
    t.tileSize = 64;
    const std::vector<RenderSettings> bands = pilotBands(t);
    ASSERT_GE(bands.size(), size_t(kPilotMinBands)) << w << "x" << h;
    double px = 0;
    int last = -1;
    for (const RenderSettings& b : bands) {
      EXPECT_EQ(b.width, w);
      EXPECT_EQ(b.height, h);
      EXPECT_EQ(b.spp, 1);
      EXPECT_EQ(b.tileSize, 64);
      EXPECT_TRUE(regionProblem(b).empty()) << regionProblem(b);
      const glm::ivec4 r = imageRegion(b);
      EXPECT_EQ(r.x, 0);
      EXPECT_EQ(r.z, w);  // whole rows
      EXPECT_EQ(r.y % kPilotBandRows, 0);
      EXPECT_EQ(r.w - r.y, kPilotBandRows);
      EXPECT_GT(r.y, last);  // in order, not overlapping
      last = r.w - 1;
      px += double(r.z - r.x) * (r.w - r.y);
    }
    // Spread down the image: the first band in its top quarter, the last in its bottom quarter.
    EXPECT_LT(imageRegion(bands.front()).y, h / 4);
    EXPECT_GT(imageRegion(bands.back()).w, 3 * h / 4);
    EXPECT_GE(px, 0.9 * kPilotPixels) << w << "x" << h;
    // About kPilotPixels, or kPilotMinBands bands where the image is wide.
    EXPECT_LE(px, std::max(2.0 * kPilotPixels, double(kPilotMinBands * kPilotBandRows) * w) + 8.0 * w)
        << w << "x" << h;
  }
  // A small image is its own pilot, whole.
  const std::vector<RenderSettings> small = pilotBands(sized(160, 120));
  ASSERT_EQ(small.size(), 1u);
  EXPECT_EQ(imageRegion(small[0]), glm::ivec4(0, 0, 160, 120));
}

TEST(CostModel, PredictionScalesThePilotByPixelsAndSamples) {
  RenderSettings t = sized(1280, 720);
  t.spp = 2;
  t.tileSize = 128;
  CostModel m = oneRow(t, 10.0, {1000, 2000, 0, 0});
  const double pilotPx = m.rows[0].pixels;
  auto p = predict(m, t);
  ASSERT_TRUE(p.ok()) << p.error().message;
  // Submissions: 10 x 6 tiles x 2 samples + the last timestamp's = 121, at 0.5 ms.
  ASSERT_EQ(p->parts.size(), 1u + kRayKinds);
  EXPECT_EQ(p->parts[0].name, "submissions");
  EXPECT_DOUBLE_EQ(p->parts[0].count, 121.0);
  EXPECT_DOUBLE_EQ(p->parts[0].ms, 60.5);
  // Work: 10 ms less two submissions = 9 ms for the pilot's pixels, times the target's pixel
  // samples over them.
  const double scale = 1280.0 * 720.0 * 2 / pilotPx;
  EXPECT_NEAR(p->ms, 60.5 + 9.0 * scale, 1e-9);
  double sum = 0;
  for (const Component& c : p->parts) sum += c.ms;
  EXPECT_NEAR(sum, p->ms, 1e-9);
  // One row cannot tell the kinds apart: one cost per ray, so the shadow rays (twice as many)
  // take two thirds of the work.
  EXPECT_NEAR(p->parts[1 + kShadowRays].ms, 6.0 * scale, 1e-9);
  EXPECT_NEAR(p->parts[1 + kShadowRays].count, 2000 * scale, 1e-6);
  // A region of the image: its pixels only, in its own tiles.
  RenderSettings half = t;
  half.region = glm::ivec4(0, 0, 640, 720);
  auto q = predict(m, half);
  ASSERT_TRUE(q.ok());
  EXPECT_DOUBLE_EQ(q->parts[0].count, 5.0 * 6 * 2 + 1);
  EXPECT_NEAR(q->ms - q->parts[0].ms, 9.0 * scale / 2, 1e-9);
}

TEST(CostModel, KindCostsRecoverTheCostsThatMadeTheRows) {
  const std::array<double, kRayKinds> c = {2e-4, 1e-4, 3e-4, 5e-5};
  CostModel m;
  m.submitMs = 0.25;
  const std::array<double, kRayKinds> mixes[] = {{14400, 20000, 9000, 0},
                                                 {14400, 80000, 9000, 0},
                                                 {14400, 20000, 30000, 0},
                                                 {14400, 20000, 9000, 60000},
                                                 {14400, 5000, 0, 0}};
  int i = 0;
  for (const auto& rays : mixes) {
    double work = 0;
    for (int k = 0; k < kRayKinds; ++k) work += c[k] * rays[k];
    m.rows.push_back({"v" + std::to_string(i++), 160, 90, work + 2 * m.submitMs, 1.0, rays, 1, 1, 14400});
  }
  std::array<double, kRayKinds> got = kindCosts(m);
  // Within the pull of the ridge term towards one shared cost.
  for (int k = 0; k < kRayKinds; ++k) EXPECT_NEAR(got[k], c[k], 0.1 * c[k]) << rayKindName(k);
}

TEST(CostModel, MissingPilotAndBadFilesAreErrors) {
  RenderSettings t = sized(320, 180);
  CostModel m = oneRow(t, 10.0, {14400, 0, 0, 0});
  RenderSettings other = t;
  other.ambient = AmbientMode::Traced;
  EXPECT_FALSE(predict(m, other).ok());
  RenderSettings unsized;
  EXPECT_FALSE(predict(m, unsized).ok());
  m.device = "dev";
  m.sceneSha = "abc";
  m.rows[0].renders = 6;
  m.estimate = {0.002, 0.001, 0.0005, 0.003, 0.2, 0.004, 0.25, 0.006};
  auto back = modelFromJson(toJson(m));
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->device, "dev");
  EXPECT_EQ(back->rows[0].renders, 6);
  EXPECT_EQ(back->rows[0].pixels, m.rows[0].pixels);
  ASSERT_EQ(back->rows.size(), 1u);
  EXPECT_EQ(back->rows[0].variant, m.rows[0].variant);
  EXPECT_EQ(back->rows[0].rays, m.rows[0].rays);
  EXPECT_EQ(back->estimate.exactMse, 0.002);
  EXPECT_EQ(back->estimate.rayVariance, 0.0005);
  EXPECT_EQ(back->estimate.rayCost, 0.2);
  EXPECT_EQ(back->estimate.cutoffCost, 0.25);
  EXPECT_EQ(back->estimate.depthMse, 0.006);
  m.estimate = {};
  EXPECT_FALSE(modelFromJson(toJson(m))->estimate.measured());  // a model without one measures it
  nlohmann::json old = toJson(m);
  old["version"] = kModelVersion + 1;
  EXPECT_FALSE(modelFromJson(old).ok());
  EXPECT_FALSE(modelFromJson(nlohmann::json{{"version", kModelVersion}}).ok());
}

TEST(QualityLadder, RunsFromThePreviewToTheReference) {
  RenderSettings base = sized(320, 240);
  std::vector<Rung> l = fullLadder(base);
  ASSERT_GE(l.size(), 5u);
  EXPECT_EQ(l.front().name, "preview");
  EXPECT_EQ(l.front().s.maxDepth, 1);  // one bounce
  EXPECT_EQ(draftRung(base).name, "draft");
  EXPECT_EQ(l[1].name, "draft");
  EXPECT_EQ(l.back().name, "reference");
  EXPECT_TRUE(l.back().s == referenceSettings(base));
  for (const Rung& r : l) EXPECT_EQ(r.s.width, 320);
  for (size_t i = 1; i < l.size(); ++i) EXPECT_GE(l[i].s.spp, l[i - 1].s.spp) << l[i].name;
  for (const char* name : {"draft", "interactive", "final", "reference"}) {
    auto r = namedRung(name, base);
    ASSERT_TRUE(r.ok()) << name;
    EXPECT_EQ(r->name, name);
  }
  auto bad = namedRung("ultra", base);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("--quality"), std::string::npos);
}

TEST(QualityLadder, SkipsTheRungsThatBuyTheSceneNothing) {
  RenderSettings base = sized(320, 240);
  const uint32_t glass =
      gpu::kFeatureTriangles | gpu::kFeatureDiffuse | gpu::kFeatureDielectric | gpu::kFeatureSphereLights;
  const uint32_t matte = gpu::kFeatureSpheres | gpu::kFeatureDiffuse;  // point lights, no children
  EXPECT_EQ(sceneLadder(base, glass).size(), fullLadder(base).size());
  EXPECT_EQ(sceneLadder(base, glass).front().name, "preview");  // glass: one bounce is cheaper
  std::vector<Rung> m = sceneLadder(base, matte);
  EXPECT_LT(m.size(), fullLadder(base).size());
  for (size_t i = 1; i < m.size(); ++i) EXPECT_FALSE(m[i].s == m[i - 1].s) << m[i].name;
  // Preview, draft and interactive differ only in depth, cutoff and light samples: one rung here.
  EXPECT_EQ(m.front().name, "interactive");
  EXPECT_EQ(m.back().name, "reference");
  for (const Rung& r : m) {
    EXPECT_EQ(r.s.shadows, ShadowMode::Hard) << r.name;
    EXPECT_EQ(r.s.maxDepth, 1) << r.name;
  }
  RenderSettings deep = effectiveSettings(referenceSettings(base), glass);
  EXPECT_EQ(deep.maxDepth, 16);
  EXPECT_EQ(deep.shadows, ShadowMode::Area);
}

// Six renders made by hand: the traced sky's mean m, the closed forms off it by a known bias,
// two traced renders with noise of a known variance, four jittered samples off the centre one
// by a known error, a finer cutoff off the draft's by a known difference; and the times of a
// traced render 40 % over the closed form's, of the finer cutoff 25 %.
TEST(SceneEstimate, RecoversTheShortcutsErrorsAndCosts) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> mean(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.2f);  // a 4-ray sky: variance 0.04
  std::normal_distribution<float> area(0.0f, 0.1f);   // the pixel's four samples: 0.01
  EstimateRenders r;
  for (Image* i : {&r.exact, &r.constant, &r.tracedA, &r.tracedB, &r.exact4, &r.finer, &r.shallow})
    *i = Image(200, 150, 3);
  for (size_t i = 0; i < r.exact.pixels.size(); ++i) {
    const float m = mean(rng);
    r.exact.pixels[i] = m + 0.1f;                            // bias 0.1: MSE 0.01
    r.constant.pixels[i] = m + ((i & 1u) ? 0.05f : -0.05f);  // 0.0025
    r.tracedA.pixels[i] = m + noise(rng), r.tracedB.pixels[i] = m + noise(rng);
    r.exact4.pixels[i] = r.exact.pixels[i] + area(rng);
    r.finer.pixels[i] = r.exact.pixels[i] + ((i % 3u) ? 0.0f : 0.3f);    // 0.09 / 3
    r.shallow.pixels[i] = r.finer.pixels[i] - ((i % 4u) ? 0.0f : 0.2f);  // 0.04 / 4
  }
  r.exactMs = 10, r.tracedMs = 14, r.finerMs = 12.5, r.rays = 4;
  const SceneEstimate s = estimateScene(r);
  ASSERT_TRUE(s.measured());
  EXPECT_NEAR(s.exactMse, 0.01, 0.0005);
  EXPECT_NEAR(s.constantMse, 0.0025, 0.0005);
  EXPECT_NEAR(s.rayVariance, 0.16, 0.005);  // one ray a hit: 4x the 4-ray sky's
  EXPECT_NEAR(s.pixelMse, 0.008, 0.0002);   // 0.01 / 1.25
  EXPECT_NEAR(s.rayCost, 0.1, 1e-9);        // 40 % for 4 rays
  EXPECT_NEAR(s.cutoffMse, 0.03, 1e-4);
  EXPECT_NEAR(s.cutoffCost, 0.25, 1e-9);
  EXPECT_NEAR(s.depthMse, 0.01, 1e-4);
  r.tracedB = Image(10, 10, 3);
  EXPECT_FALSE(estimateScene(r).measured());
  // The settings of its renders differ only in the sky and the seed.
  RenderSettings probe = sized(256, 144);
  RenderSettings x = estimateSettings(probe, AmbientMode::Exact);
  RenderSettings y = estimateSettings(probe, AmbientMode::Traced, true);
  EXPECT_EQ(x.spp, 1);
  EXPECT_EQ(x.shadows, ShadowMode::Hard);
  EXPECT_EQ(y.ambientSamples, kEstimateSkyRays);
  EXPECT_NE(x.seed, y.seed);
  y.ambient = x.ambient, y.ambientSamples = x.ambientSamples, y.seed = x.seed;
  EXPECT_TRUE(x == y);
}

TEST(QualityLadder, ShapesTheCheapRungsByTheSceneEstimate) {
  RenderSettings base = sized(320, 240);
  const uint32_t glass =
      gpu::kFeatureTriangles | gpu::kFeatureDiffuse | gpu::kFeatureDielectric | gpu::kFeatureSphereLights;
  const std::vector<Rung> plain = sceneLadder(base, glass);
  for (const Rung& r : plain) EXPECT_TRUE(r.skyRays == 0 || r.s.ambient == AmbientMode::Exact) << r.name;
  // An open sky (the closed forms close, the rays noisy): as without an estimate.
  const std::vector<Rung> open = sceneLadder(base, glass, {0.0001, 0.001, 0.05, 0, 0.1, 0, 0.25, 0.01});
  ASSERT_EQ(open.size(), plain.size());
  for (size_t i = 0; i < open.size(); ++i) EXPECT_TRUE(open[i].s == plain[i].s) << open[i].name;
  // A blocked sky that the constant form fits better than the exact, noisy rays at 10 % of the
  // time each (deep_glass): eight rays are best at equal time (sqrt(0.0036 / (0.1 x 0.0008)) =
  // 6.7), and closer than the constant form at spp 4 but not at spp 1.
  const std::vector<Rung> walls =
      sceneLadder(base, glass, {0.004, 0.0007, 0.0036, 0.0008, 0.1, 0, 0.25, 0.01});
  ASSERT_EQ(walls.size(), plain.size());
  EXPECT_EQ(walls[0].name, "preview, constant sky");
  EXPECT_EQ(walls[0].s.ambient, AmbientMode::Constant);
  EXPECT_EQ(walls[1].name, "draft, constant sky");
  EXPECT_EQ(walls[1].s.ambient, AmbientMode::Constant);
  EXPECT_EQ(walls[2].name, "interactive, constant sky");
  EXPECT_EQ(walls[3].name, "spp 4, traced sky x8");
  EXPECT_EQ(walls[3].s.ambient, AmbientMode::Traced);
  EXPECT_EQ(walls[3].s.ambientSamples, 8);
  // A courtyard (quiet rays at half the time each, far-off closed forms: Sponza): every cheap
  // rung traces one ray, and the closer closed form stays below them as the cheapest rung.
  const std::vector<Rung> yard =
      sceneLadder(base, glass, {0.002, 0.0018, 0.0001, 0.0002, 0.5, 0, 0.25, 0.01});
  ASSERT_EQ(yard.size(), plain.size() + 1);
  EXPECT_EQ(yard[0].name, "preview, constant sky");
  EXPECT_EQ(yard[1].name, "draft, constant sky");
  EXPECT_EQ(yard[2].name, "draft, traced sky x1");
  EXPECT_EQ(yard[2].s.ambientSamples, 1);
  EXPECT_EQ(yard[3].name, "interactive, traced sky x1");
  EXPECT_TRUE(yard.back().s == plain.back().s);  // the reference is the reference
  // At equal time: where the pixel's own error is most of it (sharp edges), the time of four sky
  // rays a hit (40 % more) is worth more as samples per pixel, though the rays alone would be
  // closer than the closed form.
  EXPECT_EQ(chooseSky({0.0001, 0.0002, 0.0002, 0, 0.1, 0, 0.25, 0.01}, 4, 1).form, AmbientMode::Traced);
  EXPECT_EQ(chooseSky({0.0001, 0.0002, 0.0002, 0.004, 0.1, 0, 0.25, 0.01}, 4, 1).form, AmbientMode::Exact);
  // Reflections the draft's cutoff drops (teapot_s12's floor): the finer cutoff, and the coarse
  // draft below it; where they matter less than the pixel's own error, the draft's own.
  const std::vector<Rung> shiny =
      sceneLadder(base, glass, {0.0001, 0.001, 0.05, 0.0006, 0.1, 0.005, 0.25, 0.01});
  ASSERT_EQ(shiny.size(), plain.size() + 1);
  EXPECT_EQ(shiny[0].name, "preview");
  EXPECT_EQ(shiny[1].name, "draft");
  EXPECT_EQ(shiny[1].s.minWeight, 0.3f);
  EXPECT_EQ(shiny[2].name, "draft, min-weight 0.1");
  EXPECT_EQ(shiny[2].s.minWeight, 0.1f);
  // The same floor where one bounce at the finer cutoff keeps it (teapot_s12): the coarse draft
  // is farther from the finer one than the preview is, and is not kept between them.
  const std::vector<Rung> floor =
      sceneLadder(base, glass, {0.0001, 0.001, 0.05, 0.0006, 0.1, 0.005, 0.25, 0.0001});
  ASSERT_EQ(floor.size(), plain.size());
  EXPECT_EQ(floor[0].name, "preview");
  EXPECT_EQ(floor[0].s.maxDepth, 1);
  EXPECT_EQ(floor[0].s.minWeight, 0.1f);
  EXPECT_EQ(floor[1].name, "draft, min-weight 0.1");
  EXPECT_FALSE(chooseFinerCutoff({0.0001, 0.001, 0.05, 0.006, 0.1, 0.0005, 0.25, 0.01}, 1));
  const SkyChoice none = chooseSky({}, 4, 1);
  EXPECT_EQ(none.form, AmbientMode::Exact);
}

TEST(QualityLadder, FillsTheBudgetWithSamples) {
  // 2 ms fixed + 10 ms a sample: 4 samples 42 ms, 8 samples 82 ms.
  EXPECT_EQ(fillSamples(4, 42, 82, 100), 9);  // 92 ms
  EXPECT_EQ(fillSamples(4, 42, 82, 101.9), 9);
  EXPECT_EQ(fillSamples(4, 42, 82, 102), 10);  // exactly
  EXPECT_EQ(fillSamples(4, 42, 82, 42), 4);
  EXPECT_EQ(fillSamples(4, 42, 82, 30), 4);  // not even the rung: never fewer than its own
  EXPECT_EQ(fillSamples(1, 10, 20, 1e9), kMaxFillSpp);
  EXPECT_EQ(fillSamples(2, 10, 10, 100), 2);  // no cost a sample: nothing to fill
}

TEST(QualityLadder, ChoosesTheHighestRungWithinTheBudget) {
  const std::vector<double> p = {10, 20, 40, -1, 5};
  EXPECT_EQ(chooseRung(p, 25), 1);
  EXPECT_EQ(chooseRung(p, 40), 2);
  EXPECT_EQ(chooseRung(p, 1e9), 2);  // unknown stops the climb
  EXPECT_EQ(chooseRung(p, 9.9), -1);
  EXPECT_EQ(chooseRung({}, 100), -1);
}

}  // namespace
