#include "budget/ladder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>

#include "shared/gpu_types.h"

namespace whitted::budget {

namespace {

// One rung's knobs (the rest from the base).
struct Step {
  const char* name;
  int spp, depth;
  float minWeight;
  ShadowMode shadows;
  int lightSamples;
  AmbientMode ambient;
  int ambientSamples;
  int skyRays;       // Rung::skyRays
  bool finerCutoff;  // Rung::finerCutoff: the cutoff of the step above
};

// The rungs and why each is there: docs/quality.md (figures of docs/tradeoff/*.csv, 160x120).
// 0 (preview): one bounce (depth 1) at the finer cutoff, the cheap end of glass's front (15.4 ms,
//    RMSE 0.227, against the draft's 18.7 ms, 0.064; depth 2, 19.8 ms and 0.105, is off that
//    front), for budgets below the draft; where no material spawns a child ray it is the draft.
// 1: the ray tree cut by weight, not depth: on glass a cutoff of 0.3 at depth 8 (18.7 ms,
//    RMSE 0.064) beats depth 2 (19.8 ms, 0.105), and it keeps what deep glass needs (deep_glass,
//    which the ladder was not read from: depth 2 0.166, 4 0.091, cutoff 0.3 0.073); hard
//    shadows and the exact ambient are the cheapest forms (exact costs what paper does and is
//    3x closer on an unoccluded sky).
// 2: cutoff 0.1 (glass: 23.2 ms, 0.058, against depth 4's 27.6 ms, 0.068), area x4
//    (soft_shadows 0.052 -> 0.034 for +14 % of the time).
// 3: spp 4 ("soft+exact spp 4" is on the front of balls_s1, BoxTextured, tradeoff_ambient).
// 4-6: "area x4+traced x4 spp 4", "area x16+traced x16 spp 4", "area x4+traced x4 spp 16",
//    the fronts' accurate ends in soft_shadows, glass and balls_s1.
// 7: the sweep's own reference without its spp (not on a measured front: interpolated).
// 8: referenceSettings().
// Where the scene's estimate favours them (sceneLadder), the closed-form rungs take a traced sky
// of up to 16 rays a hit (the number that the estimate predicts best at equal time), and
// the draft the cutoff of the rung above (teapot_s12, which the ladder was not read from: its
// floor and teapot reflect with weights between 0.1 and 0.3, and cutoff 0.3, RMSE 0.079, is
// worse than depth 1, 0.033, where cutoff 0.1 is 0.031 for 25 % more time).
constexpr Step kSteps[] = {
    {"preview", 1, 1, 0.1f, ShadowMode::Hard, 1, AmbientMode::Exact, 1, 0, false},
    {"draft", 1, 8, 0.3f, ShadowMode::Hard, 1, AmbientMode::Exact, 1, 16, true},
    {"interactive", 1, 8, 0.1f, ShadowMode::Area, 4, AmbientMode::Exact, 1, 16, false},
    {"spp 4", 4, 8, 0.1f, ShadowMode::Area, 4, AmbientMode::Exact, 1, 16, false},
    {"spp 4, traced x4", 4, 8, 0.02f, ShadowMode::Area, 4, AmbientMode::Traced, 4, 0, false},
    {"spp 4, x16", 4, 8, 0.02f, ShadowMode::Area, 16, AmbientMode::Traced, 16, 0, false},
    {"final", 16, 8, 0.02f, ShadowMode::Area, 4, AmbientMode::Traced, 4, 0, false},
    {"spp 16, x32, depth 16", 16, 16, 0.001f, ShadowMode::Area, 32, AmbientMode::Traced, 32, 0, false},
};
// The draft's place: it keeps its plain form below a shaped one (sceneLadder), and the scene's
// estimate is made with its tree (estimate.h).
constexpr size_t kDraft = 1;
static_assert(kSteps[0].minWeight == kSteps[kDraft + 1].minWeight, "the preview: the draft's finer cutoff");

}  // namespace

std::vector<Rung> fullLadder(const RenderSettings& base) {
  std::vector<Rung> out;
  for (size_t i = 0; i < std::size(kSteps); ++i) {
    const Step& st = kSteps[i];
    RenderSettings s = base;
    s.spp = st.spp;
    s.maxDepth = st.depth;
    s.minWeight = st.minWeight;
    s.shadows = st.shadows;
    s.lightSamples = st.lightSamples;
    s.ambient = st.ambient;
    s.ambientSamples = st.ambientSamples;
    const bool finer = st.finerCutoff && i + 1 < std::size(kSteps);
    out.push_back({st.name, s, st.skyRays, finer ? kSteps[i + 1].minWeight : 0.0f});
  }
  out.push_back({"reference", referenceSettings(base)});
  return out;
}

RenderSettings effectiveSettings(RenderSettings s, uint32_t features) {
  // The sample counts of a mode that does not use them.
  if (s.shadows != ShadowMode::Area) s.lightSamples = RenderSettings{}.lightSamples;
  if (s.ambient != AmbientMode::Traced) s.ambientSamples = RenderSettings{}.ambientSamples;
  if ((features & gpu::kFeatureSphereLights) == 0u) {
    s.shadows = ShadowMode::Hard;
    s.lightSamples = RenderSettings{}.lightSamples;
  }
  const uint32_t spawning =
      gpu::kFeatureMetal | gpu::kFeaturePolished | gpu::kFeatureDielectric | gpu::kFeatureBlend;
  if ((features & spawning) == 0u) {
    s.maxDepth = 1;
    s.minWeight = RenderSettings{}.minWeight;
  }
  return s;
}

Rung draftRung(const RenderSettings& base) {
  static_assert(kSteps[kDraft].finerCutoff, "kDraft: the draft's step");
  return fullLadder(base)[kDraft];
}

std::vector<Rung> sceneLadder(const RenderSettings& base, uint32_t features, const SceneEstimate& est) {
  std::vector<Rung> out;
  auto add = [&](Rung r) {
    r.s = effectiveSettings(r.s, features);
    if (!out.empty() && out.back().s == r.s) out.back().name = r.name;
    else out.push_back(r);
  };
  const std::vector<Rung> full = fullLadder(base);
  for (size_t i = 0; i < full.size(); ++i) {
    const Rung& r = full[i];
    Rung cheap = r;  // its own cutoff, the closed form closer to the traced sky
    const bool closedForm = r.s.ambient != AmbientMode::Traced;
    if (closedForm && chooseSky(est, 0, r.s.spp).form == AmbientMode::Constant) {
      cheap.s.ambient = AmbientMode::Constant;
      cheap.name += ", constant sky";
    }
    if (r.skyRays == 0 && r.finerCutoff == 0.0f) {
      add(cheap);
      continue;
    }
    Rung chosen = r;
    if (r.finerCutoff > 0.0f && chooseFinerCutoff(est, r.s.spp)) {
      chosen.s.minWeight = r.finerCutoff;
      char cut[32];
      std::snprintf(cut, sizeof cut, ", min-weight %g", double(r.finerCutoff));
      chosen.name += cut;
    }
    if (r.skyRays > 0) {
      const SkyChoice c = chooseSky(est, r.skyRays, r.s.spp);
      chosen.s.ambient = c.form;
      if (c.form == AmbientMode::Traced) chosen.s.ambientSamples = c.rays;
      if (c.form == AmbientMode::Constant) chosen.name += ", constant sky";
      if (c.form == AmbientMode::Traced) chosen.name += ", traced sky x" + std::to_string(c.rays);
    }
    // The draft stays as cheap as it was below its shortcuts: budgets that their price does not
    // fit still get the closest image without them. Not where the preview is closer (its one
    // bounce at the finer cutoff against the coarse cutoff: teapot_s12's floor), which then is
    // the cheap end alone.
    if (i == kDraft && !(chosen.s == cheap.s) && !previewCloserThanDraft(est)) add(cheap);
    add(chosen);
  }
  return out;
}

Result<Rung> namedRung(const std::string& name, const RenderSettings& base) {
  for (Rung& r : fullLadder(base))
    if (r.name == name) return r;
  return Error{"--quality: expected draft, interactive, final or reference, got '" + name + "'"};
}

int chooseRung(const std::vector<double>& predictedMs, double budgetMs) {
  int best = -1;
  for (size_t i = 0; i < predictedMs.size(); ++i) {
    if (predictedMs[i] < 0.0) break;
    if (predictedMs[i] <= budgetMs) best = static_cast<int>(i);
  }
  return best;
}

int fillSamples(int n0, double msAtN0, double msAt2N0, double budgetMs) {
  n0 = std::max(1, n0);
  const double perSample = (msAt2N0 - msAtN0) / n0, fixed = msAtN0 - perSample * n0;
  if (!(perSample > 0.0) || !(budgetMs >= msAtN0)) return n0;
  const double n = std::floor((budgetMs - fixed) / perSample);
  return static_cast<int>(std::clamp(n, double(n0), double(std::max(n0, kMaxFillSpp))));
}

}  // namespace whitted::budget
