#include "budget/estimate.h"

#include <algorithm>
#include <cmath>

#include "budget/ladder.h"

namespace whitted::budget {

namespace {

double mse(const Image& a, const Image& b) {
  const double r = compareImages(a, b).rmse;
  return r * r;
}

// The equal-time rule of estimate.h: a choice that costs `timeRatio` times the shortcut's time and
// adds `ownError` is closer than the shortcut with its error `shortcutError`, the shortcut
// spending the difference on samples (pixel error a at n samples a pixel against a / (r n)).
bool closerAtEqualTime(const SceneEstimate& e, int spp, double timeRatio, double ownError,
                       double shortcutError) {
  const double n = std::max(1, spp);
  return e.pixelMse / n + ownError < e.pixelMse / (timeRatio * n) + shortcutError;
}

}  // namespace

SceneEstimate estimateScene(const EstimateRenders& r) {
  SceneEstimate e;
  const double varK = mse(r.tracedA, r.tracedB) / 2.0;
  // Against either traced render the closed form's squared error is its bias squared plus the
  // traced render's variance: the average of both, less that variance.
  auto bias = [&](const Image& closed) {
    return std::max(0.0, (mse(closed, r.tracedA) + mse(closed, r.tracedB)) / 2.0 - varK);
  };
  e.exactMse = bias(r.exact);
  e.constantMse = bias(r.constant);
  e.rayVariance = varK * std::max(1, r.rays);
  // The four jittered samples' mean is off the pixel's area by about a quarter of one sample's
  // squared error.
  e.pixelMse = mse(r.exact, r.exact4) / 1.25;
  e.rayCost = r.exactMs > 0 ? std::max(0.0, (r.tracedMs / r.exactMs - 1.0) / std::max(1, r.rays)) : -1.0;
  e.cutoffMse = mse(r.exact, r.finer);
  e.cutoffCost = r.exactMs > 0 ? std::max(0.0, r.finerMs / r.exactMs - 1.0) : -1.0;
  e.depthMse = mse(r.shallow, r.finer);
  for (double v : {e.exactMse, e.constantMse, e.rayVariance, e.pixelMse, e.cutoffMse, e.depthMse})
    if (!std::isfinite(v)) return SceneEstimate{};  // images of another size (compareImages: inf)
  return e;
}

RenderSettings estimateSettings(const RenderSettings& probe, AmbientMode form, bool second, int spp,
                                float minWeight, int maxDepth) {
  RenderSettings s = draftRung(probe).s;  // the draft rung's tree
  if (minWeight > 0.0f) s.minWeight = minWeight;
  if (maxDepth > 0) s.maxDepth = maxDepth;
  s.spp = spp;  // one: the pixel centre, no pixel jitter between the renders
  s.shadows = ShadowMode::Hard;
  s.lightSamples = RenderSettings{}.lightSamples;
  s.ambient = form;
  s.ambientSamples = form == AmbientMode::Traced ? kEstimateSkyRays : RenderSettings{}.ambientSamples;
  s.seed = second ? 2u : 1u;
  return s;
}

SkyChoice chooseSky(const SceneEstimate& e, int maxRays, int spp) {
  SkyChoice c;
  if (!e.measured()) return c;
  // Exact unless the constant form is closer (it is when the sky is blocked in many directions:
  // the exact form's large unblocked sky then overshoots further than the flat term).
  double closed = e.exactMse;
  if (e.constantMse < e.exactMse) c.form = AmbientMode::Constant, closed = e.constantMse;
  if (maxRays <= 0) return c;
  // At equal time a traced sky of k rays is (1 + k c)(a + V / k) / n: least at k = sqrt(V / (c a)),
  // taken as the power of two nearest in ratio.
  const double best =
      e.rayCost > 0 && e.pixelMse > 0 ? std::sqrt(e.rayVariance / (e.rayCost * e.pixelMse)) : 1e9;
  int rays = 1;
  while (rays < maxRays && best > rays * std::sqrt(2.0)) rays *= 2;
  rays = std::min(rays, maxRays);
  const double noise = e.rayVariance / (double(rays) * std::max(1, spp));
  if (closerAtEqualTime(e, spp, 1.0 + rays * e.rayCost, noise, closed))
    c.form = AmbientMode::Traced, c.rays = rays;
  return c;
}

bool chooseFinerCutoff(const SceneEstimate& e, int spp) {
  return e.measured() && closerAtEqualTime(e, spp, 1.0 + e.cutoffCost, 0.0, e.cutoffMse);
}

bool previewCloserThanDraft(const SceneEstimate& e) { return e.measured() && e.depthMse < e.cutoffMse; }

nlohmann::json toJson(const SceneEstimate& e) {
  return {{"exact_mse", e.exactMse},     {"constant_mse", e.constantMse}, {"ray_variance", e.rayVariance},
          {"pixel_mse", e.pixelMse},     {"ray_cost", e.rayCost},         {"cutoff_mse", e.cutoffMse},
          {"cutoff_cost", e.cutoffCost}, {"depth_mse", e.depthMse}};
}

Result<SceneEstimate> estimateFromJson(const nlohmann::json& j) {
  try {
    SceneEstimate e;
    e.exactMse = j.at("exact_mse").get<double>();
    e.constantMse = j.at("constant_mse").get<double>();
    e.rayVariance = j.at("ray_variance").get<double>();
    e.pixelMse = j.at("pixel_mse").get<double>();
    e.rayCost = j.at("ray_cost").get<double>();
    e.cutoffMse = j.at("cutoff_mse").get<double>();
    e.cutoffCost = j.at("cutoff_cost").get<double>();
    e.depthMse = j.at("depth_mse").get<double>();
    return e;
  } catch (const nlohmann::json::exception& ex) {
    return Error{std::string("scene estimate: ") + ex.what()};
  }
}

}  // namespace whitted::budget
