#include "budget/pilot.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "util/cache_dir.h"
#include "util/sha256.h"
#include "util/stats.h"
#include "vk/spirv.h"

namespace whitted::budget {

namespace {

namespace fs = std::filesystem;

// Timed runs of each calibration render (interleaved rounds) and of a pilot row.
constexpr int kCalibrationRounds = 3;
// A pilot's timed runs: five below 50 ms of warm-up render (the cheap rungs, where the load's
// noise is largest relative to the time), three below 500 ms, else one.
int pilotRuns(double warmMs) { return warmMs < 50 ? 5 : warmMs < 500 ? 3 : 1; }

// The fastest of repeated timings (the calibration's): on a shared machine another process's
// load only ever adds time.
double fastest(const std::vector<double>& v) {
  return v.empty() ? -1.0 : *std::min_element(v.begin(), v.end());
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// What a model's file is keyed by: the device and driver, the scene file, the render kernel
// (a changed shader changes every cost) and the model's version.
std::string modelKey(const vk::Context& ctx, const std::string& sceneSha) {
  Sha256 h;
  std::ostringstream what;
  what << ctx.deviceName() << "\n"
       << ctx.properties.driverVersion << "\n"
       << sceneSha << "\n"
       << kModelVersion;
  const std::string s = what.str();
  h.update(s.data(), s.size());
  if (const vk::SpirvModule* m = vk::findSpirv("render")) h.update(m->words, m->wordCount * 4);
  return h.hex().substr(0, 16);
}

// The calibration's cheap variant of a target: hard shadows, closed-form ambient, depth 2, at
// the pilot's size (or the given one: the probe of a cached model).
RenderSettings probeSettings(const RenderSettings& target, int width = 0, int height = 0) {
  RenderSettings c = pilotSettings(target);
  c.shadows = ShadowMode::Hard;
  c.ambient = AmbientMode::Exact;
  c.maxDepth = 2;
  c.minWeight = RenderSettings{}.minWeight;
  if (width > 0 && height > 0) c.width = width, c.height = height;
  return c;
}

}  // namespace

Result<CostPilot> CostPilot::open(vk::Context& ctx, Renderer& renderer, const Camera& camera,
                                  const std::string& scenePath, const std::string& cache) {
  auto sha = sha256File(scenePath);
  if (!sha) return sha.error();
  CostPilot p(renderer, camera);
  p.path_ = (cache.empty() ? cacheDir("cost") : cache) + "/" + modelKey(ctx, *sha) + ".json";
  p.model_.device = ctx.deviceName();
  p.model_.sceneSha = *sha;
  std::ifstream in(p.path_);
  if (in) {
    // A file that does not parse (or is of another version) is measured again.
    nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (!j.is_discarded())
      if (auto m = modelFromJson(j); m && m->sceneSha == *sha) {
        p.model_ = std::move(m).value();
        p.calibrated_ = true;
      }
  }
  return p;
}

Result<PilotRow> CostPilot::measure(const RenderSettings& pilot) {
  PilotRow row;
  row.width = pilot.width;
  row.height = pilot.height;
  std::vector<double> ms;
  double resumes = 0;
  // The first render compiles the variant's pipelines (inside the timestamps for those it
  // creates after its own warm-up dispatch, e.g. the resume variant): it is not timed.
  int runs = 1;
  for (int run = 0; run <= runs; ++run) {
    auto t0 = std::chrono::steady_clock::now();
    auto out = renderer_->render(*camera_, pilot, false);
    pilotWallMs_ += msSince(t0);
    ++pilots_;
    if (!out) return out.error();
    if (out->rays.truncated > 0) return Error{"pilot: the driver cut invocations short (--loop-budget)"};
    if (run == 0) {
      runs = pilotRuns(out->gpuMs > 0 ? out->gpuMs : out->wallMs);
      continue;
    }
    ms.push_back(out->gpuMs > 0 ? out->gpuMs : out->wallMs);
    resumes += double(out->resumeSubmissions);
    const RayCounts& r = out->rays;
    row.rays = {double(r.primary), double(r.shadow), double(r.reflection + r.refraction), double(r.other)};
  }
  row.ms = median(ms);
  row.submissions = 1.0 + resumes / runs;
  return row;
}

Status CostPilot::calibrate(const RenderSettings& target) {
  RenderSettings c = probeSettings(target);
  RenderSettings tiled = c, large = c;
  tiled.tileSize = 16;
  large.width *= 2;
  large.height *= 2;
  std::vector<double> one, many, big;
  double subsMany = 0, subsOne = 0, subsBig = 0;
  // Warm-up (compiles the variant), then interleaved rounds: the load of a shared machine drifts.
  for (int round = 0; round <= kCalibrationRounds; ++round) {
    for (RenderSettings* s : {&c, &tiled, &large}) {
      auto t0 = std::chrono::steady_clock::now();
      auto out = renderer_->render(*camera_, *s, false);
      pilotWallMs_ += msSince(t0);
      ++pilots_;
      if (!out) return out.error();
      if (round == 0) continue;
      const double ms = out->gpuMs > 0 ? out->gpuMs : out->wallMs;
      const double subs = double(tilesOf(*s) + out->resumeSubmissions) + 1.0;  // + the last timestamp's
      if (s == &c) one.push_back(ms), subsOne = subs;
      else if (s == &tiled) many.push_back(ms), subsMany = subs;
      else big.push_back(ms), subsBig = subs;
    }
  }
  model_.submitMs =
      subsMany > subsOne ? std::max(0.0, (fastest(many) - fastest(one)) / (subsMany - subsOne)) : 0.0;
  const double p1 = double(c.width) * c.height, p2 = double(large.width) * large.height;
  model_.edge = fitEdge(p1, std::max(0.0, fastest(one) - model_.submitMs * subsOne), p2,
                        std::max(0.0, fastest(big) - model_.submitMs * subsBig));
  model_.probeMs = median(one);
  model_.probeWidth = c.width;
  model_.probeHeight = c.height;
  calibrated_ = true;
  load_ = 1.0;
  return okStatus();
}

Status CostPilot::probeLoad(const RenderSettings& target) {
  const RenderSettings c = probeSettings(target, model_.probeWidth, model_.probeHeight);
  std::vector<double> ms;
  for (int run = 0; run <= kCalibrationRounds; ++run) {  // a warm-up, then timed runs
    auto t0 = std::chrono::steady_clock::now();
    auto out = renderer_->render(*camera_, c, false);
    pilotWallMs_ += msSince(t0);
    if (!out) return out.error();
    if (run > 0) ms.push_back(out->gpuMs > 0 ? out->gpuMs : out->wallMs);
  }
  // The median, not the fastest: this is the level of load the render that follows will meet.
  load_ = model_.probeMs > 0 ? std::clamp(median(ms) / model_.probeMs, 0.5, 5.0) : 1.0;
  return okStatus();
}

Status CostPilot::save() const {
  std::error_code ec;
  fs::create_directories(fs::path(path_).parent_path(), ec);
  const std::string tmp = path_ + ".tmp";
  {
    std::ofstream out(tmp);
    out << toJson(model_).dump(1) << "\n";
    if (!out) return Error{tmp + ": cannot write the cost model"};
  }
  fs::rename(tmp, path_, ec);
  if (ec) return Error{path_ + ": " + ec.message()};
  return okStatus();
}

Result<Prediction> CostPilot::predict(const RenderSettings& s) {
  bool changed = false;
  if (!calibrated_) {
    if (Status st = calibrate(s); !st) return st.error();
    changed = true;
  }
  const std::string key = pilotKey(s);
  if (!model_.find(key)) {
    // The machine's load now, then the pilot: its time is kept as at the calibration's load
    // (the load switches between levels for seconds to minutes at a time on a shared machine,
    // and a pilot measured at twice the calibration's load would stay twice too slow).
    if (Status st = probeLoad(s); !st) return st.error();
    auto row = measure(pilotSettings(s));
    if (!row) return row.error();
    row->variant = key;
    row->ms /= load_;
    model_.rows.push_back(*row);
    changed = true;
  }
  // A cache that cannot be written only costs the pilots again next time.
  if (changed)
    if (Status st = save(); !st) std::fprintf(stderr, "whitted: %s\n", st.error().message.c_str());
  if (load_ < 0)
    if (Status st = probeLoad(s); !st) return st.error();
  return budget::predict(model_, s, load_);
}

Result<BudgetChoice> chooseForBudget(CostPilot& pilot, const RenderSettings& base, uint32_t features,
                                     double budgetMs) {
  std::vector<Rung> ladder = sceneLadder(base, features);
  BudgetChoice c;
  c.predictions.assign(ladder.size(), -1.0);
  for (size_t i = 0; i < ladder.size(); ++i) {
    auto p = pilot.predict(ladder[i].s);
    if (!p) return p.error();
    c.predictions[i] = p->ms;
    if (p->ms > budgetMs) break;  // the rungs above cost more still: no pilot for them
  }
  c.index = chooseRung(c.predictions, budgetMs);
  c.fits = c.index >= 0;
  if (c.index < 0) c.index = 0;
  c.rung = ladder[size_t(c.index)];
  c.predictedMs = c.predictions[size_t(c.index)];
  return c;
}

}  // namespace whitted::budget
