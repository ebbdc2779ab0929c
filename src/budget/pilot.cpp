#include "budget/pilot.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "util/cache_dir.h"
#include "util/sha256.h"
#include "util/stats.h"
#include "vk/spirv.h"

namespace whitted::budget {

namespace {

namespace fs = std::filesystem;

// Timed runs of each calibration render (interleaved rounds), and of the load probe.
constexpr int kCalibrationRounds = 3;
constexpr int kProbeRuns = 5;
// A pilot's timed runs: five below 50 ms of warm-up render (the cheap rungs, where the load's
// noise is largest relative to the time), three below 500 ms, else one.
int pilotRuns(double warmMs) { return warmMs < 50 ? 5 : warmMs < 500 ? 3 : 1; }
// Below this many milliseconds (its bands' warm pass, scaled to the image) an image is piloted
// whole, not in bands. Raised from 100 (session 19): teapot_s12's interactive knobs at 640x360
// (a 55 ms render) were piloted in bands when their first, untimed pass scaled to just over
// 100 ms, and the bands' 12.3 ms, less their 48 submissions at that model's 0.135 ms, predicted
// 34.5 ms; piloted whole, 48-52 ms.
constexpr double kWholeImagePilotMs = 200;

// The fastest of repeated timings (the calibration's): on a shared machine another process's
// load only ever adds time.
double fastest(const std::vector<double>& v) {
  return v.empty() ? -1.0 : *std::min_element(v.begin(), v.end());
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// A render's time: its GPU timestamps, or its wall time where the device has none.
double renderMs(const RenderOutput& o) { return o.gpuMs > 0 ? o.gpuMs : o.wallMs; }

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

// The calibration's cheap variant of a target: hard shadows, closed-form ambient, depth 2, one
// sample per pixel, kProbeWidth wide with the target's aspect (or the given size: the probe of a
// cached model), in one tile (whatever the target's tiles: the load probe must repeat the
// calibration's render).
RenderSettings probeSettings(const RenderSettings& target, int width = 0, int height = 0) {
  RenderSettings c = target;
  const double aspect = c.width > 0 && c.height > 0 ? double(c.height) / double(c.width) : 0.75;
  c.width = kProbeWidth;
  c.height = std::clamp(static_cast<int>(std::lround(kProbeWidth * aspect)), 8, 4 * kProbeWidth);
  c.spp = 1;
  c.region = glm::ivec4(0);
  c.tileSize = 4096;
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

Result<RenderOutput> CostPilot::run(const RenderSettings& s) {
  auto t0 = std::chrono::steady_clock::now();
  auto out = renderer_->render(*camera_, s, false);
  pilotWallMs_ += msSince(t0);
  return out;
}

Result<RenderOutput> CostPilot::counted(const RenderSettings& s, const char* what) {
  auto out = run(s);
  ++pilots_;
  if (!out) return out.error();
  if (out->rays.truncated > 0)
    return Error{std::string(what) + ": the driver cut invocations short (--loop-budget)"};
  return out;
}

Result<PilotRow> CostPilot::measure(const std::vector<RenderSettings>& bands, const RenderSettings& probe) {
  PilotRow row;
  row.width = bands.front().width;
  row.height = bands.front().height;
  row.renders = static_cast<int>(bands.size());
  row.tiles = 0;
  for (const RenderSettings& b : bands) {
    const glm::ivec4 r = imageRegion(b);
    row.pixels += double(r.z - r.x) * (r.w - r.y);
    row.tiles += static_cast<int>(tilesOf(b));
  }
  auto timed = [&](const RenderSettings& s) { return counted(s, "pilot"); };
  // All bands once: their time, resume submissions and rays.
  struct Pass {
    double ms = 0, resumes = 0;
    std::array<double, kRayKinds> rays{};
  };
  auto pass = [&]() -> Result<Pass> {
    Pass p;
    for (const RenderSettings& b : bands) {
      auto out = timed(b);
      if (!out) return out.error();
      p.ms += renderMs(*out);
      p.resumes += double(out->resumeSubmissions);
      const RayCounts& r = out->rays;
      p.rays[kPrimaryRays] += double(r.primary);
      p.rays[kShadowRays] += double(r.shadow);
      p.rays[kSecondaryRays] += double(r.reflection + r.refraction);
      p.rays[kSkyRays] += double(r.other);
    }
    return p;
  };
  // The first pass compiles the variants' pipelines (inside the timestamps for those created
  // after their own warm-up dispatch, e.g. the resume variant): it is not timed.
  auto warm = pass();
  if (!warm) return warm.error();
  // A cheap image is its own pilot: its bands' work is then a few milliseconds, about what their
  // submissions are subtracted at, and the difference of the two swung tetra_s6's predictions at
  // 640x360 (a 20-40 ms render, 48 submissions of bands) from -54 % to +105 % between runs.
  const double imagePixels = double(bands.front().width) * bands.front().height;
  if (bands.size() > 1 && warm->ms * imagePixels / row.pixels < kWholeImagePilotMs) {
    RenderSettings whole = bands.front();
    whole.region = glm::ivec4(0);
    return measure({whole}, probe);
  }
  if (auto w = timed(probe); !w) return w.error();
  const int runs = pilotRuns(warm->ms);
  // Each timed pass between two probe renders (the calibration's cheap render): the pilot is
  // kept as at the calibration's load by the probes around it. The load of a shared machine
  // changes within seconds; one probe before all the runs let a pilot meet another load than
  // its probe's (tetra_s6: a pilot stored at 0.55x its time, DamagedHelmet one at 1.6x).
  std::vector<double> probes, ms, kept;
  double resumes = 0;
  for (int i = 0; i <= runs; ++i) {
    auto pr = timed(probe);
    if (!pr) return pr.error();
    probes.push_back(renderMs(*pr));
    noteProbe(probes.back());
    if (i == runs) break;
    auto p = pass();
    if (!p) return p.error();
    ms.push_back(p->ms);
    resumes += p->resumes;
    row.rays = p->rays;
  }
  // A probe faster than the model's own means the calibration's probe met a load: the model's
  // baseline is lowered to it, and the rows kept at the old baseline rescaled with it (a
  // calibration probe of 4.07 ms where later ones took 2.9 stored tetra_s6's pilots 1.4x slow).
  if (const double f = fastest(probes); f > 0 && f < model_.probeMs) {
    for (PilotRow& r : model_.rows) r.ms *= f / model_.probeMs;
    model_.probeMs = f;
  }
  for (size_t i = 0; i < ms.size(); ++i) {
    // The faster of the two: a probe of a few milliseconds now and then takes twice its time on
    // an idle machine (seen: load factors of 1.0 to 2.0 in six processes in a row at load 0.5),
    // and the pilot must not be scaled by that.
    const double around = std::min(probes[i], probes[i + 1]);
    const double load = model_.probeMs > 0 ? std::clamp(around / model_.probeMs, 0.5, 5.0) : 1.0;
    kept.push_back(ms[i] / load);
  }
  row.ms = median(kept);
  row.submissions = 1.0 + resumes / runs / std::max(1, row.tiles);
  return row;
}

Status CostPilot::calibrate(const RenderSettings& target) {
  RenderSettings c = probeSettings(target);
  RenderSettings tiled = c;
  tiled.tileSize = 16;
  std::vector<double> one, many;
  double subsMany = 0, subsOne = 0;
  // Warm-up (compiles the variant), then interleaved rounds: the load of a shared machine drifts.
  for (int round = 0; round <= kCalibrationRounds; ++round) {
    for (RenderSettings* s : {&c, &tiled}) {
      auto out = run(*s);
      ++pilots_;
      if (!out) return out.error();
      if (round == 0) continue;
      const double ms = renderMs(*out);
      const double subs = double(tilesOf(*s) + out->resumeSubmissions) + 1.0;  // + the last timestamp's
      if (s == &c) one.push_back(ms), subsOne = subs;
      else many.push_back(ms), subsMany = subs;
    }
  }
  model_.submitMs =
      subsMany > subsOne ? std::max(0.0, (fastest(many) - fastest(one)) / (subsMany - subsOne)) : 0.0;
  model_.probeMs = fastest(one);
  model_.probeWidth = c.width;
  model_.probeHeight = c.height;
  calibrated_ = true;
  load_ = 1.0;
  return okStatus();
}

void CostPilot::noteProbe(double ms) {
  if (ms > 0 && (fastestProbe_ < 0 || ms < fastestProbe_)) fastestProbe_ = ms;
}

Status CostPilot::probeLoad(const RenderSettings& target) {
  const RenderSettings c = probeSettings(target, model_.probeWidth, model_.probeHeight);
  std::vector<double> ms;
  for (int i = 0; i <= kProbeRuns; ++i) {  // a warm-up, then timed runs
    auto out = run(c);
    if (!out) return out.error();
    if (i > 0) ms.push_back(renderMs(*out));
  }
  // The fastest, as the calibration's probeMs: on an idle machine the median of three took
  // 1.0-2.0x the calibration's in six processes in a row (a render of a few milliseconds
  // sometimes waits for lavapipe's threads), and every prediction of the process with it. A
  // load that lasts slows every run, the fastest too; one that comes and goes is missed. The
  // probes around the pilots this process has just run count too: balls_s4's load probes once
  // read 1.47x where its pilot's probes a second before had not, and the prediction was 60 %
  // over the render.
  for (double m : ms) noteProbe(m);
  load_ = model_.probeMs > 0 ? std::clamp(fastestProbe_ / model_.probeMs, 0.5, 5.0) : 1.0;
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
    // The pilot, kept as at the calibration's load (measure): a pilot measured at twice the
    // calibration's load would otherwise stay twice too slow in the cache.
    auto row = measure(pilotBands(s), probeSettings(s, model_.probeWidth, model_.probeHeight));
    if (!row) return row.error();
    row->variant = key;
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

Result<SceneEstimate> CostPilot::estimate(const RenderSettings& target) {
  if (model_.estimate.measured()) return model_.estimate;
  // Calibrated first: a saved model is a calibrated one.
  if (!calibrated_)
    if (Status st = calibrate(target); !st) return st.error();
  const RenderSettings probe = probeSettings(target, model_.probeWidth, model_.probeHeight);
  EstimateRenders r;
  auto render = [&](const RenderSettings& s, Image* keep) -> Result<double> {
    auto out = counted(s, "scene estimate");
    if (!out) return out.error();
    if (keep) *keep = std::move(out->color);
    return renderMs(*out);
  };
  const RenderSettings exact = estimateSettings(probe, AmbientMode::Exact);
  const RenderSettings traced = estimateSettings(probe, AmbientMode::Traced);
  const RenderSettings finer =
      estimateSettings(probe, AmbientMode::Exact, false, 1, draftRung(probe).finerCutoff);
  // Each variant's first render compiles it (inside the timestamps): the times are of later
  // ones, the fastest of kCalibrationRounds interleaved.
  for (auto [s, img] :
       {std::pair{exact, &r.exact},
        {estimateSettings(probe, AmbientMode::Constant), &r.constant},
        {traced, &r.tracedA},
        {estimateSettings(probe, AmbientMode::Traced, true), &r.tracedB},
        {estimateSettings(probe, AmbientMode::Exact, false, 4), &r.exact4},
        {finer, &r.finer},
        {estimateSettings(probe, AmbientMode::Exact, false, 1, finer.minWeight, 1), &r.shallow}})
    if (auto ms = render(s, img); !ms) return ms.error();
  std::array<std::vector<double>, 3> ms;
  for (int i = 0; i < kCalibrationRounds; ++i)
    for (size_t k = 0; k < ms.size(); ++k) {
      auto m = render(k == 0 ? exact : k == 1 ? traced : finer, nullptr);
      if (!m) return m.error();
      ms[k].push_back(*m);
    }
  r.exactMs = fastest(ms[0]);
  r.tracedMs = fastest(ms[1]);
  r.finerMs = fastest(ms[2]);
  model_.estimate = estimateScene(r);
  if (!model_.estimate.measured()) return Error{"scene estimate: the renders are not comparable"};
  if (Status st = save(); !st) std::fprintf(stderr, "whitted: %s\n", st.error().message.c_str());
  return model_.estimate;
}

Result<BudgetChoice> chooseForBudget(CostPilot& pilot, const RenderSettings& base, uint32_t features,
                                     double budgetMs) {
  auto est = pilot.estimate(base);
  if (!est) return est.error();
  std::vector<Rung> ladder = sceneLadder(base, features, *est);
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
  c.rungSpp = c.rung.s.spp;
  // The budget left above the rung is spent on samples per pixel (the reference keeps its own).
  if (c.fits && size_t(c.index) + 1 < ladder.size()) {
    auto spp = [&](int n) -> Result<double> {
      RenderSettings s = c.rung.s;
      s.spp = n;
      auto p = pilot.predict(s);  // the rung's pilot is there: arithmetic only
      if (!p) return p.error();
      return p->ms;
    };
    const int n0 = c.rung.s.spp;
    auto m2 = spp(2 * n0);
    if (!m2) return m2.error();
    const int n = fillSamples(n0, c.predictedMs, *m2, budgetMs);
    if (n > n0) {
      auto mn = spp(n);
      if (!mn) return mn.error();
      if (*mn <= budgetMs) {
        c.rung.s.spp = n;
        c.predictedMs = *mn;
      }
    }
  }
  return c;
}

}  // namespace whitted::budget
