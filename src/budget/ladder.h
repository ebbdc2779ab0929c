// The quality ladder of issue 29: settings points ordered from the cheapest that still shows the
// scene to the reference, read off the measured Pareto fronts of docs/tradeoff (the rungs and
// their evidence: docs/quality.md). `render --budget-ms` climbs it as far as the cost model
// predicts the budget allows; `--quality` names four of its rungs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "budget/estimate.h"
#include "render/settings.h"
#include "util/result.h"

namespace whitted::budget {

struct Rung {
  std::string name;  // "draft", "interactive", ... or a description of the step
  RenderSettings s;
  // A rung of a closed-form sky: the most rays a hit of the traced sky it takes instead where the
  // scene's estimate predicts that closer (estimate.h, chooseSky); 0 for the traced rungs.
  int skyRays = 0;
  // The draft's: the weight cutoff of the rung above, which it takes where the estimate predicts
  // that closer at equal time (chooseFinerCutoff); 0 for the others.
  float finerCutoff = 0.0f;
};

// Every rung, cheapest first, with the knobs the rungs do not set (size, camera, tile, seed,
// BVH, kernel) taken from `base`.
std::vector<Rung> fullLadder(const RenderSettings& base);

// The draft rung of fullLadder, whose tree the scene's estimate renders (estimate.h).
Rung draftRung(const RenderSettings& base);

// The knobs that change nothing in a scene of these features (kFeature* bits) set to one value,
// so that points rendering the same image compare equal: shadows hard with one sample where no
// light has a radius (every shadow mode then traces the same ray), and depth 1 and the default
// weight cutoff where no material spawns a child ray (metal, polished, dielectric, blend).
RenderSettings effectiveSettings(RenderSettings s, uint32_t features);

// The ladder for a scene: fullLadder with effectiveSettings applied, the cheap rungs shaped by
// the scene's estimate (estimate.h): each closed-form rung's sky the closed form closer to the
// traced sky, or a traced sky of the rung's skyRays where that is predicted closer at equal time
// (chooseSky), and the draft's finer cutoff where chooseFinerCutoff says so; the name says which
// ("draft, min-weight 0.1, traced sky x1", "spp 4, constant sky"). Where that makes the draft
// dearer, the draft with its own cutoff and the closer closed form stays below it, unless the
// preview is closer to the finer draft than that (previewCloserThanDraft). A rung equal to the
// one below it is merged into it (the merged rung keeps the higher name: it is as accurate).
// Without an estimate the rungs are fullLadder's.
std::vector<Rung> sceneLadder(const RenderSettings& base, uint32_t features, const SceneEstimate& sky = {});

// The four named rungs of --quality.
constexpr const char* kQualityNames = "draft|interactive|final|reference";
// The rung of `name`, from the full ladder (an error naming --quality otherwise).
Result<Rung> namedRung(const std::string& name, const RenderSettings& base);

// The index of the most accurate rung (the highest) whose predicted time is at most `budgetMs`,
// among predictions given cheapest first; a negative prediction means unknown and stops the
// climb there. -1 when not even the first fits.
int chooseRung(const std::vector<double>& predictedMs, double budgetMs);

// Samples per pixel that fill a budget: the prediction is affine in spp (submissions and work
// per sample, plus the last timestamp), so from its value at n0 and 2 n0 the largest n with
// a + b n <= budgetMs, at least n0 and at most kMaxFillSpp.
constexpr int kMaxFillSpp = 1024;
int fillSamples(int n0, double msAtN0, double msAt2N0, double budgetMs);

}  // namespace whitted::budget
