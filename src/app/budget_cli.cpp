// `render --budget-ms`, `render --quality` and `info --predict` (budget_cli.h).
#include "app/budget_cli.h"

#include <cstdio>

#include "app/cli.h"
#include "app/commands.h"
#include "budget/pilot.h"
#include "render/gpu_scene.h"

namespace whitted::app {

namespace {

// The knobs a rung sets (budget::fullLadder): given with --quality or --budget-ms they would be
// overridden, so they are refused instead.
const char* const kRungKnobs[] = {"--spp",     "--max-depth",     "--min-weight",     "--shadows",
                                  "--ambient", "--light-samples", "--ambient-samples"};

void copyRungKnobs(RenderSettings& dst, const RenderSettings& rung) {
  dst.spp = rung.spp;
  dst.maxDepth = rung.maxDepth;
  dst.minWeight = rung.minWeight;
  dst.shadows = rung.shadows;
  dst.lightSamples = rung.lightSamples;
  dst.ambient = rung.ambient;
  dst.ambientSamples = rung.ambientSamples;
}

}  // namespace

void addBudgetOptions(CLI::App& cmd, BudgetArgs& a) {
  const char* group = "Quality";
  addNumber(cmd, "--budget-ms", a.budgetMs, 0.001, 1e9,
            "render the most accurate rung of the quality ladder that the cost model predicts to take at "
            "most this many GPU milliseconds at the requested size, with as many samples per pixel as are "
            "predicted to fit (pilots run once per scene and device, then cached; docs/quality.md)",
            "none")
      .group(group);
  addChoice(cmd, "--quality", a.quality, budget::kQualityNames,
            "a named rung of the quality ladder: draft (spp 1, min-weight 0.3, hard shadows), interactive "
            "(min-weight 0.1, area x4), final (spp 16, area x4, traced x4) or reference (the trade-off "
            "study's accurate end)")
      .group(group);
}

std::string budgetUsageProblem(const BudgetArgs& a) {
  if (a.budgetMs > 0 && !a.quality.empty()) return "--budget-ms and --quality: give one or the other";
  if (a.budgetMs <= 0 && a.quality.empty()) return "";
  const char* by = a.budgetMs > 0 ? "--budget-ms" : "--quality";
  for (size_t i = 0; i < a.given.size(); i += 2)
    for (const char* k : kRungKnobs)
      if (a.given[i] == k) return a.given[i] + ": set by " + by + " (give one or the other)";
  return "";
}

Result<RungReport> applyRung(const BudgetArgs& a, vk::Context& ctx, Renderer& renderer, const Camera& camera,
                             const std::string& scenePath, RenderSettings& s) {
  RungReport r;
  if (a.budgetMs <= 0 && a.quality.empty()) return r;
  r.active = true;
  const uint32_t features = renderer.compiled().features;
  if (!a.quality.empty()) {
    auto rung = budget::namedRung(a.quality, s);
    if (!rung) return rung.error();
    copyRungKnobs(s, budget::effectiveSettings(rung->s, features));
    r.rung = rung->name;
    r.spp = r.rungSpp = s.spp;
    return r;
  }
  auto pilot = budget::CostPilot::open(ctx, renderer, camera, scenePath);
  if (!pilot) return pilot.error();
  auto choice = budget::chooseForBudget(*pilot, s, features, a.budgetMs);
  if (!choice) return choice.error();
  copyRungKnobs(s, choice->rung.s);
  r.rung = choice->rung.name;
  r.spp = choice->rung.s.spp;
  r.rungSpp = choice->rungSpp;
  r.budgetMs = a.budgetMs;
  r.predictedMs = choice->predictedMs;
  r.fits = choice->fits;
  r.pilots = pilot->pilotsRun();
  r.pilotWallMs = pilot->pilotWallMs();
  r.load = pilot->load();
  r.estimate = pilot->model().estimate;
  if (!r.fits)
    std::fprintf(stderr, "whitted: %s: no rung is predicted to fit %g ms; the cheapest (%s) is %.1f ms\n",
                 scenePath.c_str(), a.budgetMs, r.rung.c_str(), r.predictedMs);
  return r;
}

void addRungStats(nlohmann::ordered_json& j, const RungReport& r) {
  if (!r.active) return;
  j["rung"] = r.rung;
  j["spp"] = r.spp;
  if (r.budgetMs <= 0) return;
  j["rung_spp"] = r.rungSpp;
  j["budget_ms"] = r.budgetMs;
  j["predicted_ms"] = r.predictedMs;
  j["budget_fits"] = r.fits;
  j["pilot_renders"] = r.pilots;
  j["pilot_wall_ms"] = r.pilotWallMs;
  j["load_factor"] = r.load;
  if (r.estimate.measured()) j["estimate"] = budget::toJson(r.estimate);
}

std::string infoKnobProblem(const std::vector<std::string>& given, bool predict) {
  if (predict) return "";
  for (size_t i = 0; i < given.size(); i += 2)
    for (const KnobInfo& k : knobTable())
      if (given[i] == k.flag && (k.use & (kKnobScene | kKnobBvh)) == 0u)
        return given[i] + ": info takes the render knobs only with --predict";
  return "";
}

int printPrediction(const std::string& scenePath, const RenderSettings& settings,
                    const vk::ContextOptions& co) {
  auto fail = [&](const std::string& m) {
    std::fprintf(stderr, "whitted: %s\n", m.c_str());
    return 1;
  };
  RenderSettings s = settings;
  auto scene = loadSceneFor(scenePath, s);
  if (!scene) return fail(scene.error().message);
  auto compiled = compileScene(*scene, s);
  if (!compiled) return fail(compiled.error().message);
  auto camera = resolveCamera(*scene, *compiled, s);
  if (!camera) return fail(scenePath + ": " + camera.error().message);
  const glm::ivec2 size = resolveSize(*scene, s);
  s.width = size.x;
  s.height = size.y;
  if (std::string problem = regionProblem(s); !problem.empty()) return usageError(problem);
  auto ctx = vk::createContext(co);
  if (!ctx) return fail(ctx.error().message);
  auto gpuScene = uploadScene(**ctx, *compiled);
  if (!gpuScene) return validationVerdict(**ctx, fail(scenePath + ": " + gpuScene.error().message));
  Renderer renderer(**ctx, *compiled, *gpuScene);
  auto pilot = budget::CostPilot::open(**ctx, renderer, *camera, scenePath);
  if (!pilot) return validationVerdict(**ctx, fail(pilot.error().message));
  auto p = pilot->predict(s);
  if (!p) return validationVerdict(**ctx, fail(scenePath + ": " + p.error().message));
  const budget::CostModel& m = pilot->model();
  const budget::PilotRow* row = m.find(budget::pilotKey(s));
  std::printf("predicted %.1f ms: %s %dx%d, %s\n", p->ms, scenePath.c_str(), s.width, s.height,
              describe(s).c_str());
  for (const budget::Component& c : p->parts)
    std::printf("  %-15s %12.0f x %9.6f ms = %9.2f ms\n", c.name.c_str(), c.count, c.unitMs, c.ms);
  std::printf("  pilot %.0f pixels of %dx%d in %d render(s): %.2f ms measured; load factor %.2f; %s\n",
              row ? row->pixels : 0.0, row ? row->width : 0, row ? row->height : 0, row ? row->renders : 0,
              row ? row->ms : 0.0, p->load,
              pilot->pilotsRun() > 0
                  ? ("measured now: " + std::to_string(pilot->pilotsRun()) + " pilot renders").c_str()
                  : "from the cache");
  if (const budget::SceneEstimate& e = m.estimate; e.measured())
    std::printf(
        "  the cheap rungs' shortcuts (squared error): sky exact %.3g, constant %.3g, one traced ray's "
        "variance %.3g (+%.0f %% time a ray); draft's cutoff %.3g (finer +%.0f %% time); preview's "
        "one bounce %.3g; one sample a pixel %.3g\n",
        e.exactMse, e.constantMse, e.rayVariance, 100 * e.rayCost, e.cutoffMse, 100 * e.cutoffCost,
        e.depthMse, e.pixelMse);
  std::printf("  model %s\n", pilot->path().c_str());
  return validationVerdict(**ctx, 0);
}

}  // namespace whitted::app
