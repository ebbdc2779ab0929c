// The cost model's arithmetic and the quality ladder (src/budget/): predictions from hand-made
// pilot rows against values worked by hand, the fits against the costs that made their rows,
// the cache's JSON, the per-scene ladder and the choice of a rung for a budget. No device.
#include <gtest/gtest.h>

#include <cmath>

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

// A model with one pilot row of `target`'s variant: `ms` in one submission, the given rays.
CostModel oneRow(const RenderSettings& target, double ms, std::array<double, kRayKinds> rays) {
  CostModel m;
  m.submitMs = 0.5;
  const RenderSettings p = pilotSettings(target);
  m.rows.push_back({pilotKey(target), p.width, p.height, ms, 1.0, rays});
  return m;
}

TEST(CostModel, VariantKeyIgnoresWhatThePredictionScales) {
  RenderSettings a = sized(1280, 720), b = sized(640, 360);
  b.spp = 16;
  b.tileSize = 64;
  b.seed = 7;
  EXPECT_EQ(pilotKey(a), pilotKey(b));  // same aspect, knobs the prediction scales
  b.shadows = ShadowMode::Hard;
  EXPECT_NE(pilotKey(a), pilotKey(b));
  RenderSettings c = sized(640, 480);  // another aspect: another pilot (another framing)
  EXPECT_NE(pilotKey(a), pilotKey(c));
  EXPECT_EQ(pilotSettings(a).width, kPilotWidth);
  EXPECT_EQ(pilotSettings(a).height, kPilotWidth * 9 / 16);
  EXPECT_EQ(pilotSettings(a).spp, 1);
}

TEST(CostModel, PredictionScalesThePilotByPixelsAndSamples) {
  RenderSettings t = sized(1280, 720);
  t.spp = 2;
  t.tileSize = 128;
  const RenderSettings pilot = pilotSettings(t);
  const double pilotPx = double(pilot.width) * pilot.height;
  CostModel m = oneRow(t, 10.0, {pilotPx, 2 * pilotPx, 0, 0});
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
  EXPECT_NEAR(p->parts[1 + kShadowRays].count, 2 * pilotPx * scale, 1e-6);
}

TEST(CostModel, CoherenceLowersThePerPixelCostWithTheResolution) {
  RenderSettings t = sized(640, 360);
  CostModel m = oneRow(t, 10.0, {14400, 0, 0, 0});
  m.edge = 60.0;
  auto p = predict(m, t);
  ASSERT_TRUE(p.ok());
  const RenderSettings pilot = pilotSettings(t);
  const double want =
      (1.0 + 60.0 / std::sqrt(640.0 * 360.0)) / (1.0 + 60.0 / std::sqrt(double(pilot.width) * pilot.height));
  EXPECT_NEAR(p->coherence, want, 1e-12);
  EXPECT_LT(p->coherence, 1.0);
  // fitEdge recovers the edge term of w = a p (1 + e / sqrt p).
  auto w = [](double px) { return 3e-4 * px * (1.0 + 45.0 / std::sqrt(px)); };
  EXPECT_NEAR(fitEdge(14400, w(14400), 57600, w(57600)), 45.0, 1e-9);
  EXPECT_EQ(fitEdge(14400, 1.0, 57600, 8.0), 0.0);  // per-pixel cost rising: no edge term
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
    m.rows.push_back({"v" + std::to_string(i++), 160, 90, work + 2 * m.submitMs, 1.0, rays});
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
  m.edge = 12.5;
  auto back = modelFromJson(toJson(m));
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->device, "dev");
  EXPECT_EQ(back->edge, 12.5);
  ASSERT_EQ(back->rows.size(), 1u);
  EXPECT_EQ(back->rows[0].variant, m.rows[0].variant);
  EXPECT_EQ(back->rows[0].rays, m.rows[0].rays);
  nlohmann::json old = toJson(m);
  old["version"] = kModelVersion + 1;
  EXPECT_FALSE(modelFromJson(old).ok());
  EXPECT_FALSE(modelFromJson(nlohmann::json{{"version", kModelVersion}}).ok());
}

TEST(QualityLadder, RunsFromDraftToTheReference) {
  RenderSettings base = sized(320, 240);
  std::vector<Rung> l = fullLadder(base);
  ASSERT_GE(l.size(), 4u);
  EXPECT_EQ(l.front().name, "draft");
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
  std::vector<Rung> m = sceneLadder(base, matte);
  EXPECT_LT(m.size(), fullLadder(base).size());
  for (size_t i = 1; i < m.size(); ++i) EXPECT_FALSE(m[i].s == m[i - 1].s) << m[i].name;
  // Draft and interactive differ only in depth, cutoff and light samples: one rung here.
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

TEST(QualityLadder, ChoosesTheHighestRungWithinTheBudget) {
  const std::vector<double> p = {10, 20, 40, -1, 5};
  EXPECT_EQ(chooseRung(p, 25), 1);
  EXPECT_EQ(chooseRung(p, 40), 2);
  EXPECT_EQ(chooseRung(p, 1e9), 2);  // unknown stops the climb
  EXPECT_EQ(chooseRung(p, 9.9), -1);
  EXPECT_EQ(chooseRung({}, 100), -1);
}

}  // namespace
