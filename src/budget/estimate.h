// The measured error of the cheap rungs' shortcuts in a scene (issue 29; docs/quality.md, "The
// cheap rungs, shaped by the scene"): which form of the hemisphere ambient term the closed-form
// rungs of the quality ladder take, and whether the draft rung's weight cutoff is too coarse.
//
// The closed forms of the sky (exact, constant: docs/MODEL.md, "Ambient") cost no ray but
// integrate a sky that nothing blocks; the traced sky sees the scene's occlusion but is noisy.
// Which is closer to the traced sky's mean (the reference's) is a trade of bias against variance,
// and both are measured from renders of one sample per pixel at the pixel centre with hard
// shadows, so that the only random numbers are the sky rays': the exact form E, the constant
// form C and the traced sky with K rays a hit at two seeds, Ta and Tb. Over the pixels,
//
//   var_K   = mean (Ta - Tb)^2 / 2                              (the variance of a K-ray sky)
//   mse_E   = (mean (E - Ta)^2 + mean (E - Tb)^2) / 2 - var_K   (the closed form's bias, squared)
//
// and mse_C likewise; a traced sky of k rays a hit at n samples a pixel has an error of about
// K var_K / (k n).
//
// A shortcut's time is bought back as samples per pixel where it is kept (budget::fillSamples),
// so each choice is made at equal time. A render E4 of four jittered samples a pixel measures the
// pixel's own error, a = mean (E - E4)^2 / (1 + 1/4) (one centre sample against the pixel's
// area); the timed renders of E and Ta give the relative cost of a sky ray a hit, c = (t(Ta) /
// t(E) - 1) / K. A traced sky of k rays costs r = 1 + k c times the closed form, and at equal
// time it is closer where
//
//   a / n + K var_K / (k n)  <  a / (r n) + mse_closed        (the closed form at r n samples)
//
// and its error at equal time, (1 + k c)(a + K var_K / k) / n, is least at k = sqrt(K var_K /
// (c a)): few rays where a sky ray is dear or the pixel's own error large, many where the sky
// is noisy.
//
// The draft's weight cutoff likewise: E at the finer cutoff of the rung above (E', timed) differs
// from E by the rays the coarse cutoff drops, mse_cut = mean (E - E')^2, at a time ratio r' =
// t(E') / t(E); the finer cutoff is taken where a / n < a / (r' n) + mse_cut.
//
// And the preview's one bounce: E' at depth 1 (S) differs from E' by what the deeper tree adds,
// mse_depth = mean (S - E')^2. Where mse_depth < mse_cut the preview is closer to the finer
// draft than the coarse draft is, and the coarse draft is not kept between them.
#pragma once

#include <nlohmann/json.hpp>

#include "render/image.h"
#include "render/settings.h"
#include "util/result.h"

namespace whitted::budget {

// Sky rays a hit of the traced renders of the estimate.
constexpr int kEstimateSkyRays = 4;

struct SceneEstimate {
  double exactMse = -1;     // mean squared error of the exact closed form against the traced sky's mean
  double constantMse = -1;  // the same of the constant form
  double rayVariance = -1;  // the variance of a traced sky of one ray a hit, one sample a pixel
  double pixelMse = -1;     // the squared error of one sample a pixel (the centre) against the pixel's area
  double rayCost = -1;      // a sky ray a hit's time over the closed-form render's
  double cutoffMse = -1;    // the draft's cutoff against the finer one: mean squared difference
  double cutoffCost = -1;   // the finer cutoff's time over the draft's, less 1
  double depthMse = -1;     // one bounce at the finer cutoff against the draft's tree at it
  bool measured() const {
    return exactMse >= 0 && constantMse >= 0 && rayVariance >= 0 && pixelMse >= 0 && rayCost >= 0 &&
           cutoffMse >= 0 && cutoffCost >= 0 && depthMse >= 0;
  }
};

// The renders of the estimate (same size; the traced ones with `rays` sky rays a hit, exact4 the
// exact form at four samples a pixel, finer the exact form at the finer cutoff, shallow that at
// depth 1), and the times of exact, tracedA and finer.
struct EstimateRenders {
  Image exact, constant, tracedA, tracedB, exact4, finer, shallow;
  double exactMs = 0, tracedMs = 0, finerMs = 0;
  int rays = kEstimateSkyRays;
};
SceneEstimate estimateScene(const EstimateRenders& r);

// The settings of the estimate's renders, from a probe's (size, camera) and the draft rung's
// (its ray tree): `spp` samples a pixel (one: the centre), hard shadows, the sky in `form`
// (traced: kEstimateSkyRays rays, seed 1 or 2 by `second`), and the draft's weight cutoff or
// `minWeight` where that is positive, its depth or `maxDepth` where that is.
RenderSettings estimateSettings(const RenderSettings& probe, AmbientMode form, bool second = false,
                                int spp = 1, float minWeight = 0.0f, int maxDepth = 0);

// The sky of a rung: the closed form closer to the traced mean, or a traced sky where that is
// predicted closer at equal time, the rung taking `spp` samples a pixel, of the rays a hit (a
// power of two, at most `maxRays`; none: a closed form) that make its error at equal time least.
// The rung's own form (exact) when the estimate is not measured.
struct SkyChoice {
  AmbientMode form = AmbientMode::Exact;
  int rays = 1;  // with a traced form
};
SkyChoice chooseSky(const SceneEstimate& e, int maxRays, int spp);
// Whether a rung of `spp` samples a pixel takes the finer weight cutoff (false when not measured).
bool chooseFinerCutoff(const SceneEstimate& e, int spp);
// Whether the preview's one bounce is closer to the finer draft than the coarse draft's cutoff
// (false when not measured).
bool previewCloserThanDraft(const SceneEstimate& e);

nlohmann::json toJson(const SceneEstimate& e);
Result<SceneEstimate> estimateFromJson(const nlohmann::json& j);

}  // namespace whitted::budget
