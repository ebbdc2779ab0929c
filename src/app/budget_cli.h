// The command line of issue 29: `render --budget-ms T`, `render --quality NAME` and
// `info --predict` (src/budget/: the cost model, the ladder, the pilots).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "budget/estimate.h"
#include "render/renderer.h"

namespace CLI {
class App;
}

namespace whitted::app {

struct BudgetArgs {
  double budgetMs = 0;             // 0: none
  std::string quality;             // "": none
  std::vector<std::string> given;  // the knobs given on the command line, flag and value
};

// What a rung choice did, for --stats.
struct RungReport {
  bool active = false;
  std::string rung;
  int spp = 0, rungSpp = 0;  // samples per pixel rendered, and the rung's own (fewer: the budget filled)
  double budgetMs = 0, predictedMs = -1;
  bool fits = true;
  int pilots = 0;                  // renders the pilots ran in this process
  double pilotWallMs = 0;          // their wall time and the load probe's
  double load = 1;                 // the load factor of the predictions
  budget::SceneEstimate estimate;  // the scene's, which shaped the cheap rungs (budget/estimate.h)
};

// --budget-ms and --quality on `cmd` (render).
void addBudgetOptions(CLI::App& cmd, BudgetArgs& a);
// A usage error of these options ("" when none): both given, or a knob the rung sets.
std::string budgetUsageProblem(const BudgetArgs& a);
// Replaces the knobs a rung sets in `s` (size resolved) by the rung's: the named one, or the
// most accurate one predicted to fit the budget (pilots run here where the model lacks them).
Result<RungReport> applyRung(const BudgetArgs& a, vk::Context& ctx, Renderer& renderer, const Camera& camera,
                             const std::string& scenePath, RenderSettings& s);
// The report's fields in render --stats.
void addRungStats(nlohmann::ordered_json& j, const RungReport& r);

// `info SCENE --predict [knobs]`: the predicted time of the knobs' settings and its parts, one
// line each. Returns the exit code.
int printPrediction(const std::string& scenePath, const RenderSettings& settings,
                    const vk::ContextOptions& co);
// Whether a knob given to `info` needs --predict ("" when not, else the usage problem).
std::string infoKnobProblem(const std::vector<std::string>& given, bool predict);

}  // namespace whitted::app
