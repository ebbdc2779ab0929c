// `whitted tradeoff`: the speed/accuracy trade of every quality knob (issue 6).
//
// Knob sweep: for each scene a reference image is rendered with every knob at its accurate end
// (referenceSettings, sample counts adjustable with --ref-*), cached in HDR keyed by a hash of
// the scene file's bytes, the camera, the settings and the render kernel's SPIR-V. Then each
// sweep point is rendered (warm-up runs, then --runs timed runs; the time is the median of the
// GPU timestamps around the dispatches) and compared with the reference: RMSE and PSNR on linear
// HDR, SSIM on the tone-mapped image. A second reference with another seed measures the noise
// left in the reference itself. Output per scene: STEM.csv, STEM.json and STEM_reference.png.
//
// This file holds the command's options, the sweep points and the knob sweep; the reference
// cache is src/tradeoff/cache.h, the BVH sweep (--bvh) src/tradeoff/bvh_sweep.h, and what they
// share (timed renders, CSV and JSON numbers) src/tradeoff/sweep.h.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/commands.h"
#include "budget/ladder.h"
#include "budget/pilot.h"
#include "render/gpu_scene.h"
#include "render/renderer.h"
#include "tradeoff/bvh_sweep.h"
#include "tradeoff/cache.h"
#include "tradeoff/sweep.h"
#include "util/cancel.h"
#include "util/parse.h"
#include "util/stats.h"

namespace whitted::app {

namespace {

namespace fs = std::filesystem;
using namespace tradeoff;

// ---- The sweep points.

struct Point {
  std::string name;   // label on the plot
  std::string group;  // which knob it varies
  RenderSettings s;
};

// The points of the sweep; `features` (the scene's kFeature* bits) and its estimate (budget/estimate.h)
// choose the rungs of the quality ladder (budget/ladder.h) that are swept with them, group "ladder", to be
// drawn against the front of the others.
std::vector<Point> sweepPoints(const RenderSettings& base, uint32_t features,
                               const budget::SceneEstimate& est) {
  std::vector<Point> pts;
  auto add = [&](const std::string& name, const std::string& group, auto&& edit) {
    RenderSettings s = base;
    edit(s);
    pts.push_back({name, group, s});
  };
  add("paper default", "default", [](RenderSettings&) {});
  for (int n : {2, 4, 8, 16}) add("spp " + std::to_string(n), "spp", [n](RenderSettings& s) { s.spp = n; });
  add("hard shadows", "shadows", [](RenderSettings& s) { s.shadows = ShadowMode::Hard; });
  for (int n : {1, 4, 16, 64})
    add("area x" + std::to_string(n), "shadows", [n](RenderSettings& s) {
      s.shadows = ShadowMode::Area;
      s.lightSamples = n;
    });
  add("ambient constant", "ambient", [](RenderSettings& s) { s.ambient = AmbientMode::Constant; });
  add("ambient exact", "ambient", [](RenderSettings& s) { s.ambient = AmbientMode::Exact; });
  for (int n : {4, 16, 64})
    add("traced x" + std::to_string(n), "ambient", [n](RenderSettings& s) {
      s.ambient = AmbientMode::Traced;
      s.ambientSamples = n;
    });
  for (int d : {1, 2, 4, 16})
    add("depth " + std::to_string(d), "depth", [d](RenderSettings& s) { s.maxDepth = d; });
  for (float w : {0.0f, 0.1f, 0.3f}) {
    std::ostringstream n;
    n << "min-weight " << w;
    add(n.str(), "min-weight", [w](RenderSettings& s) { s.minWeight = w; });
  }
  add("specialize off", "specialize", [](RenderSettings& s) { s.specialize = false; });
  add("metal schlick", "metal", [](RenderSettings& s) { s.metalSchlick = true; });
  // Combinations: the classic Whitted cheap end, and steps towards the reference.
  add("cheap: hard+constant", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Hard;
    s.ambient = AmbientMode::Constant;
  });
  add("cheap spp 4", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Hard;
    s.ambient = AmbientMode::Constant;
    s.spp = 4;
  });
  add("soft+exact spp 4", "combo", [](RenderSettings& s) {
    s.ambient = AmbientMode::Exact;
    s.spp = 4;
  });
  add("area x4+traced x4 spp 4", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Area;
    s.lightSamples = 4;
    s.ambient = AmbientMode::Traced;
    s.ambientSamples = 4;
    s.spp = 4;
  });
  add("area x16+traced x16 spp 4", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Area;
    s.lightSamples = 16;
    s.ambient = AmbientMode::Traced;
    s.ambientSamples = 16;
    s.spp = 4;
  });
  add("area x4+traced x4 spp 16", "combo", [](RenderSettings& s) {
    s.shadows = ShadowMode::Area;
    s.lightSamples = 4;
    s.ambient = AmbientMode::Traced;
    s.ambientSamples = 4;
    s.spp = 16;
  });
  for (const budget::Rung& r : budget::sceneLadder(base, features, est))
    if (r.name != "reference") pts.push_back({"ladder: " + r.name, "ladder", r.s});
  return pts;
}

nlohmann::ordered_json settingsJson(const RenderSettings& s) {
  return {{"spp", s.spp},
          {"shadows", toString(s.shadows)},
          {"light_samples", s.lightSamples},
          {"ambient", toString(s.ambient)},
          {"ambient_samples", s.ambientSamples},
          {"max_depth", s.maxDepth},
          {"min_weight", jsonNum(s.minWeight)},
          {"specialize", s.specialize},
          {"metal", s.metalSchlick ? "schlick" : "paper"},
          {"seed", s.seed}};
}

// ---- The knob sweep of one scene.

int sweepScene(vk::Context& ctx, const TradeoffOptions& opt, const RenderSettings& userBase,
               const std::string& path) {
  auto bytes = readBytes(path);
  if (!bytes) return std::fprintf(stderr, "whitted: %s\n", bytes.error().message.c_str()), 1;
  auto scene = loadSceneFor(path, userBase);
  if (!scene) return std::fprintf(stderr, "whitted: %s\n", scene.error().message.c_str()), 1;
  RenderSettings base = userBase;
  glm::ivec2 size = resolveSize(*scene, base);
  base.width = size.x, base.height = size.y;

  std::map<bool, std::unique_ptr<Loaded>> variants;  // by metalSchlick
  auto variant = [&](const RenderSettings& s) -> Result<Loaded*> {
    auto it = variants.find(s.metalSchlick);
    if (it != variants.end()) return it->second.get();
    auto l = compileAndUpload(ctx, *scene, s);
    if (!l) return l.error();
    Loaded* p = l->get();
    variants.emplace(s.metalSchlick, std::move(l.value()));
    return p;
  };
  auto first = variant(base);
  if (!first)
    return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), first.error().message.c_str()), 1;
  auto cam = resolveCamera(*scene, (*first)->compiled, base);
  if (!cam) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), cam.error().message.c_str()), 1;

  RenderSettings ref = referenceSettings(base);
  if (opt.refSpp > 0) ref.spp = opt.refSpp;
  if (opt.refLight > 0) ref.lightSamples = opt.refLight;
  if (opt.refAmbient > 0) ref.ambientSamples = opt.refAmbient;
  if (opt.refDepth >= 0) ref.maxDepth = opt.refDepth;
  if (opt.refMinWeight >= 0.0f) ref.minWeight = opt.refMinWeight;
  ref.seed = static_cast<uint32_t>(opt.refSeed);
  ref.specialize = true;

  const std::string cacheDir = opt.cache.empty() ? defaultCacheDir() : opt.cache;
  auto refImg = cachedRender(*(*first)->renderer, cacheDir, *bytes, *cam, ref, stemOf(path) + " reference");
  if (!refImg)
    return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), refImg.error().message.c_str()), 1;
  const Image& R = refImg->image;

  // Convergence of the reference: the same settings with another seed.
  ImageError check{};
  double checkSsim = -1;
  if (opt.refCheck) {
    RenderSettings ref2 = ref;
    ref2.seed = ref.seed + 1;
    auto img2 =
        cachedRender(*(*first)->renderer, cacheDir, *bytes, *cam, ref2, stemOf(path) + " reference (seed 2)");
    if (!img2)
      return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), img2.error().message.c_str()), 1;
    check = compareImages(R, img2->image);
    checkSsim = ssim(R, img2->image);
  }

  std::error_code ec;
  fs::create_directories(opt.out, ec);
  const std::string stem = stemOf(path);
  Status pngSt = writePng(opt.out + "/" + stem + "_reference.png", R);
  if (!pngSt) return std::fprintf(stderr, "whitted: %s\n", pngSt.error().message.c_str()), 1;

  struct Row {
    Point p;
    Timed t;
    ImageError e;
    double ssim = 0;
    bool pareto = false;
    uint64_t lost = 0;  // camera rays missing from width * height * spp
  };
  std::vector<Row> rows;
  // The cost model's pilot: the scene estimate that shapes the ladder's points, and --budgets.
  auto pilot = budget::CostPilot::open(ctx, *(*first)->renderer, *cam, path);
  if (!pilot)
    return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), pilot.error().message.c_str()), 1;
  auto est = pilot->estimate(base);
  if (!est) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), est.error().message.c_str()), 1;
  for (const Point& p : sweepPoints(base, (*first)->compiled.features, *est)) {
    if (!opt.only.empty() && p.name.find(opt.only) == std::string::npos && p.group != opt.only &&
        p.group != "default")
      continue;
    if (cancelRequested()) return 130;
    auto l = variant(p.s);
    if (!l) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), l.error().message.c_str()), 1;
    auto t = timedRender(*(*l)->renderer, *cam, p.s, opt.warmup, opt.runs);
    if (!t)
      return std::fprintf(stderr, "whitted: %s: %s: %s\n", path.c_str(), p.name.c_str(),
                          t.error().message.c_str()),
             1;
    Row r{p, std::move(t.value()), {}, 0, false, 0};
    r.e = compareImages(r.t.last.color, R);
    r.ssim = ssim(r.t.last.color, R);
    r.lost = expectedPrimary(p.s) - std::min(expectedPrimary(p.s), r.t.last.rays.primary);
    std::fprintf(stderr, "whitted: tradeoff: %-12s %-28s %9.2f ms  rmse %.5f  psnr %6.2f  ssim %.4f%s\n",
                 stem.c_str(), p.name.c_str(), r.t.gpuMs, r.e.rmse, r.e.psnr, r.ssim,
                 r.lost ? "  (LOST SAMPLES)" : "");
    if (opt.images) {
      std::string name = p.name;
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      (void)writePng(opt.out + "/" + stem + "_" + name + ".png", r.t.last.color);
    }
    r.t.last.depth = Image();
    r.t.last.normal = Image();
    r.t.last.color = Image();
    rows.push_back(std::move(r));
  }
  // Kernel specialisation, A/B interleaved (on, off, on, off, ...) so that a change in the
  // machine's load hits both alike; the ratio of the medians is what specialisation buys.
  double abOn = -1, abOff = -1;
  int abPairs = 0;
  if (opt.only.empty() || opt.only == "specialize") {
    RenderSettings on = base, off = base;
    off.specialize = false;
    auto l = variant(base);
    if (!l) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), l.error().message.c_str()), 1;
    std::vector<double> tOn, tOff;
    abPairs = std::max(5, 2 * opt.runs);
    for (int i = 0; i < abPairs; ++i)
      for (const RenderSettings* s : {&on, &off}) {
        auto t = timedRender(*(*l)->renderer, *cam, *s, i == 0 ? opt.warmup : 0, 1);
        if (!t) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), t.error().message.c_str()), 1;
        (s == &on ? tOn : tOff).push_back(t->gpuMs);
      }
    abOn = median(tOn), abOff = median(tOff);
    std::fprintf(stderr,
                 "whitted: tradeoff: %-12s specialize A/B (%d pairs): on %.2f ms, off %.2f ms, off/on %.3f\n",
                 stem.c_str(), abPairs, abOn, abOff, abOff / abOn);
  }
  // Pareto front of the sweep (the ladder's rungs are measured against it, not part of it): no
  // other point is at least as fast and at least as accurate, and better in one.
  auto onLadder = [](const Row& r) { return r.p.group == "ladder"; };
  for (Row& a : rows) {
    a.pareto = !onLadder(a);
    for (const Row& b : rows)
      if (a.pareto && &a != &b && !onLadder(b) && b.t.gpuMs <= a.t.gpuMs && b.e.rmse <= a.e.rmse &&
          (b.t.gpuMs < a.t.gpuMs || b.e.rmse < a.e.rmse))
        a.pareto = false;
  }
  // The sweep's most accurate point (not a rung) within `ms`, or none.
  auto bestWithin = [&](double ms) {
    const Row* best = nullptr;
    for (const Row& b : rows)
      if (!onLadder(b) && b.t.gpuMs <= ms && (!best || b.e.rmse < best->e.rmse)) best = &b;
    return best;
  };
  // Each rung beside the best error of the sweep within the rung's time (issue 29's "budget
  // spent well": at most 1.25x).
  nlohmann::ordered_json ladder = nlohmann::ordered_json::array();
  for (const Row& r : rows) {
    if (!onLadder(r)) continue;
    const Row* b = bestWithin(r.t.gpuMs);
    const double best = b ? b->e.rmse : -1.0;
    ladder.push_back({{"name", r.p.name},
                      {"gpu_ms", jsonNum(r.t.gpuMs)},
                      {"rmse", jsonNum(r.e.rmse)},
                      {"best_sweep_rmse_within_time", jsonNum(best)},
                      {"ratio", jsonNum(best > 0 ? r.e.rmse / best : -1.0)}});
    std::fprintf(stderr, "whitted: tradeoff: %-12s %-28s rmse %.5f, the sweep's best within %.2f ms: %s\n",
                 stem.c_str(), r.p.name.c_str(), r.e.rmse, r.t.gpuMs,
                 best > 0 ? std::to_string(best).c_str() : "none as fast");
  }

  // --budgets: what `render --budget-ms T` chooses, timed like the sweep's points, beside the
  // sweep's best error within T (issue 29: "the budget is kept", at most 1.25 T, and "spent
  // well", at most 1.25x that error).
  nlohmann::ordered_json budgetRows = nlohmann::ordered_json::array();
  if (opt.budgetsAuto || !opt.budgets.empty()) {
    std::vector<double> list = opt.budgets;
    if (list.empty()) {
      double cheapest = -1, paper = -1;
      for (const Row& r : rows) {
        if (onLadder(r)) continue;
        if (cheapest < 0 || r.t.gpuMs < cheapest) cheapest = r.t.gpuMs;
        if (r.p.group == "default") paper = r.t.gpuMs;
      }
      for (double t = 1.25 * cheapest; t > 0 && t < 4 * paper; t *= 2) list.push_back(t);
      if (paper > 0) list.push_back(4 * paper);
    }
    for (double T : list) {
      auto choice = budget::chooseForBudget(*pilot, base, (*first)->compiled.features, T);
      if (!choice)
        return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), choice.error().message.c_str()), 1;
      auto t = timedRender(*(*first)->renderer, *cam, choice->rung.s, opt.warmup, opt.runs);
      if (!t) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), t.error().message.c_str()), 1;
      const ImageError e = compareImages(t->last.color, R);
      const Row* b = bestWithin(T);
      const double best = b ? b->e.rmse : -1.0;
      const std::string bestName = b ? b->p.name : "";
      budgetRows.push_back({{"budget_ms", jsonNum(T)},
                            {"rung", choice->rung.name},
                            {"spp", choice->rung.s.spp},
                            {"fits", choice->fits},
                            {"predicted_ms", jsonNum(choice->predictedMs)},
                            {"gpu_ms", jsonNum(t->gpuMs)},
                            {"rmse", jsonNum(e.rmse)},
                            {"best_sweep_rmse_within_budget", jsonNum(best)},
                            {"best_sweep_point", bestName},
                            {"ratio", jsonNum(best > 0 ? e.rmse / best : -1.0)},
                            {"kept", t->gpuMs <= 1.25 * T}});
      std::fprintf(
          stderr,
          "whitted: tradeoff: %-12s budget %8.2f ms: %s (spp %d)%s, predicted %.2f, took %.2f ms (%.2f T), "
          "rmse %.5f; the sweep's best within it %s%s%s\n",
          stem.c_str(), T, choice->rung.name.c_str(), choice->rung.s.spp, choice->fits ? "" : " (none fits)",
          choice->predictedMs, t->gpuMs, t->gpuMs / T, e.rmse,
          best > 0 ? std::to_string(best).c_str() : "none as fast", best > 0 ? " " : "",
          best > 0 ? ("(" + bestName + ", ratio " + std::to_string(e.rmse / best) + ")").c_str() : "");
    }
  }

  std::ostringstream csv;
  csv << "name,group,spp,shadows,light_samples,ambient,ambient_samples,max_depth,min_weight,specialize,metal,"
         "gpu_ms,gpu_ms_min,gpu_ms_max,wall_ms,rays,rmse,psnr,ssim,max_abs,pareto,lost_samples\n";
  for (const Row& r : rows) {
    const RenderSettings& s = r.p.s;
    csv << '"' << r.p.name << "\"," << r.p.group << ',' << s.spp << ',' << toString(s.shadows) << ','
        << s.lightSamples << ',' << toString(s.ambient) << ',' << s.ambientSamples << ',' << s.maxDepth << ','
        << csvNum(s.minWeight) << ',' << (s.specialize ? "on" : "off") << ','
        << (s.metalSchlick ? "schlick" : "paper") << ',' << csvNum(r.t.gpuMs) << ',' << csvNum(r.t.gpuMin)
        << ',' << csvNum(r.t.gpuMax) << ',' << csvNum(r.t.wallMs) << ',' << r.t.last.rays.total() << ','
        << csvNum(r.e.rmse) << ',' << csvNum(r.e.psnr) << ',' << csvNum(r.ssim) << ',' << csvNum(r.e.maxAbs)
        << ',' << (r.pareto ? 1 : 0) << ',' << r.lost << '\n';
  }
  nlohmann::ordered_json js = jsonHeader(ctx, path, base.width, base.height, opt.runs);
  js["warmup"] = opt.warmup;
  js["time"] = "median of the GPU timestamps around all dispatches of a render, ms";
  nlohmann::ordered_json& reference = js["reference"];
  reference["settings"] = settingsJson(ref);
  reference["describe"] = describe(ref);
  // The file's name in the cache directory: a committed table names no folder of a machine.
  reference["cache"] = std::filesystem::path(refImg->path).filename().string();
  reference["from_cache"] = refImg->fromCache;
  reference["render_ms"] = jsonNum(refImg->renderMs);
  if (opt.refCheck)
    reference["seed_check"] = {
        {"rmse", jsonNum(check.rmse)},
        {"psnr", jsonNum(check.psnr)},
        {"ssim", jsonNum(checkSsim)},
        {"noise_rmse", jsonNum(check.rmse / std::sqrt(2.0))},
        {"note", "rmse between two seeds of the reference; one reference's own noise is rmse/sqrt(2)"}};
  js["specialize_ab"] = {{"pairs", abPairs},
                         {"on_ms", jsonNum(abOn)},
                         {"off_ms", jsonNum(abOff)},
                         {"off_over_on", jsonNum(abOn > 0 ? abOff / abOn : -1.0)},
                         {"features", (*first)->compiled.features}};
  js["estimate"] = budget::toJson(*est);
  js["ladder"] = ladder;
  if (!budgetRows.empty()) js["budgets"] = budgetRows;
  js["points"] = nlohmann::ordered_json::array();
  for (const Row& r : rows)
    js["points"].push_back({{"name", r.p.name},
                            {"group", r.p.group},
                            {"settings", settingsJson(r.p.s)},
                            {"gpu_ms", jsonNum(r.t.gpuMs)},
                            {"gpu_ms_min", jsonNum(r.t.gpuMin)},
                            {"gpu_ms_max", jsonNum(r.t.gpuMax)},
                            {"wall_ms", jsonNum(r.t.wallMs)},
                            {"rays", r.t.last.rays.total()},
                            {"rmse", jsonNum(r.e.rmse)},
                            {"psnr", jsonNum(r.e.psnr)},
                            {"ssim", jsonNum(r.ssim)},
                            {"max_abs", jsonNum(r.e.maxAbs)},
                            {"pareto", r.pareto},
                            {"lost_samples", r.lost}});
  for (auto [file, text] : {std::pair{opt.out + "/" + stem + ".csv", csv.str()},
                            std::pair{opt.out + "/" + stem + ".json", jsonText(js)}}) {
    Status st = writeText(file, text);
    if (!st) return std::fprintf(stderr, "whitted: %s\n", st.error().message.c_str()), 1;
  }
  std::fprintf(stderr, "whitted: tradeoff: %s: wrote %s/%s.{csv,json}; reference noise rmse %.5f\n",
               stem.c_str(), opt.out.c_str(), stem.c_str(), check.rmse / std::sqrt(2.0));
  return 0;
}

// --bins / --leaves / --splits: a comma-separated list of values in [lo, hi] (integers for an
// int list).
template <class T>
Status parseList(const std::string& flag, const std::string& v, double lo, double hi, std::vector<T>& dst) {
  std::vector<T> out;
  std::stringstream ss(v);
  std::string part;
  while (std::getline(ss, part, ',')) {
    Result<T> x = [&]() -> Result<T> {
      if constexpr (std::is_integral_v<T>) {
        auto i = parseInteger(flag, part, static_cast<long long>(lo), static_cast<long long>(hi));
        if (!i) return i.error();
        return static_cast<T>(*i);
      } else {
        auto d = parseNumber(flag, part, lo, hi);
        if (!d) return d.error();
        return static_cast<T>(*d);
      }
    }();
    if (!x) return Error{x.error().message + " (in the list '" + v + "')"};
    out.push_back(*x);
  }
  if (out.empty()) return Error{flag + ": empty list"};
  dst = out;
  return okStatus();
}

template <class T>
std::string listText(const std::vector<T>& v) {
  std::string s;
  for (T x : v) {  // not `"," + std::to_string(x)`: GCC 12's -Wrestrict false positive (PR 105329)
    if (!s.empty()) s += ',';
    if constexpr (std::is_integral_v<T>) s += std::to_string(x);
    else s += numberText(x);
  }
  return s;
}

// One --bins / --leaves / --splits option: values of the knob `knobFlag`, within its range.
template <class T>
void addListOption(CLI::App& cmd, const char* flag, const char* knobFlag, std::vector<T>& list,
                   const char* group) {
  const KnobInfo& k = *std::find_if(knobTable().begin(), knobTable().end(),
                                    [&](const KnobInfo& i) { return std::string(i.flag) == knobFlag; });
  addParsed(
      cmd, flag, std::is_integral_v<T> ? "N,..." : "F,...",
      [flag, &k, &list](const std::string& v) { return parseList(flag, v, k.range.lo, k.range.hi, list); },
      std::string("values of ") + knobFlag + " to sweep, each " + knobRangeText(k) + " (default " +
          listText(list) + ")")
      .group(group);
}

struct TradeoffArgs {
  TradeoffOptions opt;
  CommonOptions o;
};

int tradeoff(TradeoffArgs& args) {
  const TradeoffOptions& opt = args.opt;
  CommonOptions& o = args.o;
  if (o.settings.width == 0 && o.settings.height == 0) o.settings.width = 160, o.settings.height = 120;

  auto ctx = vk::createContext(o.context);
  if (!ctx) {
    std::fprintf(stderr, "whitted: %s\n", ctx.error().message.c_str());
    return 1;
  }
  std::fprintf(stderr, "whitted: tradeoff on %s\n", (*ctx)->deviceName().c_str());
  for (const std::string& scene : opt.scenes) {
    int r = opt.bvh ? bvhSweep(**ctx, opt, o.settings, scene) : sweepScene(**ctx, opt, o.settings, scene);
    if (r) return r;
  }
  if ((*ctx)->validationEnabled && (*ctx)->validationMessages.load() > 0) {
    std::fprintf(stderr, "whitted: the validation layer reported %u message(s)\n",
                 (*ctx)->validationMessages.load());
    return 1;
  }
  return 0;
}

}  // namespace

void addTradeoffCommand(CLI::App& app, Run& run) {
  auto a = std::make_shared<TradeoffArgs>();
  a->o.settings.tileSize = 4096;  // one submission per render: the timestamps bracket the work only
  CLI::App* cmd = addCommand(app, "tradeoff", "speed against accuracy of every knob, against a reference",
                             run, [a] { return tradeoff(*a); });
  addSceneArgs(*cmd, a->opt.scenes);
  TradeoffOptions& opt = a->opt;
  const RenderSettings ref = referenceSettings(RenderSettings{});
  const char* group = "Sweep";
  addFile(*cmd, "--out", opt.out, "DIR", "output directory (default tradeoff-out)").group(group);
  addFile(*cmd, "--cache", opt.cache, "DIR",
          "reference cache (default $WHITTED_CACHE/tradeoff, else ~/.cache/whitted/tradeoff)")
      .group(group);
  addFile(*cmd, "--only", opt.only, "NAME",
          "only the sweep points whose name contains NAME, or of group NAME")
      .group(group);
  addInt(*cmd, "--runs", opt.runs, 1, 1000, "timed renders per point (the median is reported)").group(group);
  addInt(*cmd, "--warmup", opt.warmup, 0, 100, "untimed renders before them").group(group);
  addInt(*cmd, "--ref-spp", opt.refSpp, 1, 4096, "the reference's samples per pixel", std::to_string(ref.spp))
      .group(group);
  addInt(*cmd, "--ref-light-samples", opt.refLight, 1, 4096, "the reference's shadow rays per light",
         std::to_string(ref.lightSamples))
      .group(group);
  addInt(*cmd, "--ref-ambient-samples", opt.refAmbient, 1, 4096, "the reference's sky rays per hit",
         std::to_string(ref.ambientSamples))
      .group(group);
  addInt(*cmd, "--ref-max-depth", opt.refDepth, 0, 16, "the reference's ray-tree depth",
         std::to_string(ref.maxDepth))
      .group(group);
  addNumber(*cmd, "--ref-min-weight", opt.refMinWeight, 0.0, 1.0, "the reference's weight cutoff",
            numberText(ref.minWeight))
      .group(group);
  addInt(*cmd, "--ref-seed", opt.refSeed, 0, 1 << 30, "seed of the reference").group(group);
  addFlag(
      *cmd, "--no-ref-check", [&opt] { opt.refCheck = false; },
      "skip the second reference that measures the reference's own noise")
      .group(group);
  addFlag(*cmd, "--images", opt.images, "also write each point's image").group(group);
  addParsed(
      *cmd, "--budgets", "auto|MS,...",
      [&opt](const std::string& v) {
        if (v == "auto") return opt.budgets.clear(), opt.budgetsAuto = true, okStatus();
        return parseList("--budgets", v, 0.001, 1e9, opt.budgets);
      },
      "also render --budget-ms's choice at each budget (auto: from 1.25x the sweep's cheapest time, "
      "doubling, to 4x the paper default's), beside the sweep's best error within it")
      .group(group);
  const char* bvh = "BVH sweep";
  addFlag(*cmd, "--bvh", opt.bvh, "sweep the BVH builder's bins and leaf sizes instead of the knobs")
      .group(bvh);
  // The lists take the values of the knobs they sweep.
  addListOption(*cmd, "--bins", "--bvh-bins", opt.bins, bvh);
  addListOption(*cmd, "--leaves", "--bvh-leaf", opt.leaves, bvh);
  addListOption(*cmd, "--splits", "--bvh-splits", opt.splits, bvh);
  addInt(*cmd, "--build-runs", opt.buildRuns, 1, 100, "timed builds per point").group(bvh);
  addContextOptions(*cmd, a->o.context);
  addKnobs(*cmd, a->o.settings, kKnobAll);
  setFooter(*cmd, "Here --tile defaults to 4096 (one submission per render) and the size to 160x120.");
}

}  // namespace whitted::app
