// The quality ladder of issue 29: settings points ordered from the cheapest that still shows the
// scene to the reference, read off the measured Pareto fronts of docs/tradeoff (the rungs and
// their evidence: docs/quality.md). `render --budget-ms` climbs it as far as the cost model
// predicts the budget allows; `--quality` names four of its rungs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "render/settings.h"
#include "util/result.h"

namespace whitted::budget {

struct Rung {
  std::string name;  // "draft", "interactive", ... or a description of the step
  RenderSettings s;
};

// Every rung, cheapest first, with the knobs the rungs do not set (size, camera, tile, seed,
// BVH, kernel) taken from `base`.
std::vector<Rung> fullLadder(const RenderSettings& base);

// The knobs that change nothing in a scene of these features (kFeature* bits) set to one value,
// so that points rendering the same image compare equal: shadows hard with one sample where no
// light has a radius (every shadow mode then traces the same ray), and depth 1 and the default
// weight cutoff where no material spawns a child ray (metal, polished, dielectric, blend).
RenderSettings effectiveSettings(RenderSettings s, uint32_t features);

// The ladder for a scene: fullLadder with effectiveSettings applied, and a rung equal to the one
// below it merged into it (the merged rung keeps the higher name: it is as accurate).
std::vector<Rung> sceneLadder(const RenderSettings& base, uint32_t features);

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
