// The pilots of the cost model (cost_model.h) on the device, the model's cache, and the choice
// of a rung for a time budget (ladder.h).
//
// The model is kept as JSON in cacheDir("cost") (util/cache_dir.h), one file per device,
// driver, scene file (its SHA-256), render kernel (its SPIR-V) and model version: a pilot is
// run once per settings variant and scene on a machine, and later processes predict without
// rendering.
#pragma once

#include <string>
#include <vector>

#include "budget/cost_model.h"
#include "budget/ladder.h"
#include "render/renderer.h"

namespace whitted::budget {

class CostPilot {
 public:
  // The model of this device and scene: from the cache when there, else empty. `cache` is the
  // folder ("" for cacheDir("cost")).
  static Result<CostPilot> open(vk::Context& ctx, Renderer& renderer, const Camera& camera,
                                const std::string& scenePath, const std::string& cache = "");

  // The prediction for `s` (size resolved), running the calibration and the pilot of its
  // variant first where the model lacks them (and saving the model).
  Result<Prediction> predict(const RenderSettings& s);
  // The scene estimate (estimate.h), rendered at the load probe's size from `target`'s camera
  // the first time (and saved with the model).
  Result<SceneEstimate> estimate(const RenderSettings& target);

  const CostModel& model() const { return model_; }
  int pilotsRun() const { return pilots_; }            // pilot renders run for the model by this object
  double pilotWallMs() const { return pilotWallMs_; }  // their wall time and the load probe's
  const std::string& path() const { return path_; }
  // The load factor of this process's predictions (1 before the first, and when the model was
  // calibrated by this process).
  double load() const { return load_ > 0 ? load_ : 1.0; }

 private:
  CostPilot(Renderer& r, const Camera& c) : renderer_(&r), camera_(&c) {}
  Status calibrate(const RenderSettings& s);
  Status probeLoad(const RenderSettings& s);
  void noteProbe(double ms);
  // One render of `s`, its wall time added to pilotWallMs_.
  Result<RenderOutput> run(const RenderSettings& s);
  // run, counted in pilots_, and an error naming `what` where the driver cut an invocation short.
  Result<RenderOutput> counted(const RenderSettings& s, const char* what);
  Result<PilotRow> measure(const std::vector<RenderSettings>& bands, const RenderSettings& probe);
  Status save() const;

  Renderer* renderer_;
  const Camera* camera_;
  CostModel model_;
  bool calibrated_ = false;
  double load_ = -1;  // not probed yet
  // The fastest load probe this process has timed (a pilot's probes too): -1 before any.
  double fastestProbe_ = -1;
  std::string path_;
  int pilots_ = 0;
  double pilotWallMs_ = 0;
};

// What --budget-ms chose.
struct BudgetChoice {
  Rung rung;                        // its spp raised to fill the budget (fillSamples)
  int rungSpp = 1;                  // the rung's own spp
  int index = -1;                   // in the scene's ladder
  double predictedMs = 0;           // of the chosen rung
  bool fits = false;                // predicted within the budget (else the cheapest rung is taken)
  std::vector<double> predictions;  // per rung, cheapest first; -1: not predicted (above the budget)
};

// The most accurate rung of the scene's ladder (sceneLadder of `base`, `features` and the pilot's
// scene estimate) whose
// predicted time is at most `budgetMs`; rungs are predicted cheapest first until one exceeds the
// budget. Without any that fits, the cheapest. The chosen rung (but the reference) takes as many
// samples per pixel as are predicted to fit: the rungs' spp step 4x, and without the fill a
// budget between two rungs was spent down to a quarter (docs/quality.md).
Result<BudgetChoice> chooseForBudget(CostPilot& pilot, const RenderSettings& base, uint32_t features,
                                     double budgetMs);

}  // namespace whitted::budget
