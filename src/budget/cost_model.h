// The cost model of issue 29: the render time of a settings point on this device and scene,
// predicted from pilot renders (docs/quality.md, "The cost model").
//
// A pilot renders the settings point at the target's own size, one sample per pixel, in bands
// of the image (pilotBands: full-width strips of 8 rows spread down the image, about
// kPilotPixels pixels in all, or the whole image when that is less than twice as many), in the
// target's tiles. Its time less its submissions is the work of those pixels; a render of P
// pixels and N samples is predicted as
//
//   submissions x submitMs  +  pilot work x P N / pilot pixels
//
// The pilot is at the target's size because the cost of a pixel depends on the resolution, and
// by how much depends on the scene and the knobs: the lanes of a SIMD group diverge where a
// silhouette crosses it, whose share of the pixels falls as 1/sqrt(P), and a diverged group pays
// for its most expensive pixel. DamagedHelmet with 4 sky rays a hit costs 0.62x a pixel at
// 640x360 what it costs at 256x144, where a hard-shadowed render of it costs 0.95x; a one-size
// pilot scaled by one fitted coherence term predicted the first 46 % too slow. The pilot's ray
// counts by kind, scaled the same way, split the work into what it is made of, at per-kind costs
// fitted over all pilots of the scene. All of it is multiplied by a load factor: the time of the
// calibration's probe now over its time when the model was made (a machine shared with other
// work renders the same pixels up to 2-3x slower from one minute to the next).
//
// This file is arithmetic only (no device): the pilots are run by budget/pilot.h.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "budget/estimate.h"
#include "render/settings.h"
#include "util/result.h"

namespace whitted::budget {

// Bumped whenever what a cached model means changes: an older file is measured again.
constexpr int kModelVersion = 11;

// The ray kinds of the split (render --stats "rays"; reflection and refraction together).
enum RayKind { kPrimaryRays = 0, kShadowRays = 1, kSecondaryRays = 2, kSkyRays = 3, kRayKinds = 4 };
const char* rayKindName(int kind);

// What one pilot render measured.
struct PilotRow {
  std::string variant;        // pilotKey of its target
  int width = 0, height = 0;  // the target's image
  double ms = 0;           // GPU time of all its bands (median of the timed runs) at the calibration's load
  double submissions = 0;  // per tile and sample: 1 + the resume submissions over the tiles
  std::array<double, kRayKinds> rays{};
  int tiles = 1;      // the pilot's tiles, all bands
  int renders = 1;    // its bands (one render each)
  double pixels = 0;  // its pixels, all bands
};

struct CostModel {
  int version = kModelVersion;
  std::string device, sceneSha;
  double submitMs = 0;                  // one submission: record, submit, wait, and the dispatch's tail
  double probeMs = 0;                   // the calibration's probe (the fastest run) when the model was made
  int probeWidth = 0, probeHeight = 0;  // its size
  std::vector<PilotRow> rows;
  SceneEstimate estimate;  // the error of the cheap rungs' shortcuts (estimate.h), measured with the model's
                           // first ladder
  const PilotRow* find(const std::string& variant) const;
};

// One line of a prediction: `count` things at `unitMs` each.
struct Component {
  std::string name;
  double count = 0, unitMs = 0, ms = 0;
};
struct Prediction {
  double ms = 0;
  double load = 1;  // the load factor the parts include
  std::vector<Component> parts;
};

// A pilot's pixels (about: its bands are whole rows of 8), and the width of the load probe.
constexpr int kPilotPixels = 36864;
constexpr int kProbeWidth = 256;
constexpr int kPilotBandRows = 8;  // render.comp's workgroups are 8x8: bands of whole groups
constexpr int kPilotMinBands = 8;  // the fewest bands (more where the image is narrow)
// The pilot of a target's settings: renders of one sample per pixel at the target's size and
// tiles, each of a band of the image (a region of whole rows), or one of the whole image (size
// resolved; the target's own region is not kept: the pilot samples the image).
std::vector<RenderSettings> pilotBands(const RenderSettings& target);
// The key of a target's pilot row: the variant, the size and the tile.
std::string pilotKey(const RenderSettings& target);

// The settings that a pilot must match: every knob but the image's size, region, samples per
// pixel, tile and seed (which the prediction scales or which change no cost).
std::string variantKey(const RenderSettings& s);
// Tiles of the settings' region (or whole image) at its tile size.
long long tilesOf(const RenderSettings& s);
// Pilot work (ms less its submissions and each render's last timestamp), never below zero.
double pilotWork(const CostModel& m, const PilotRow& r);
// Per-ray costs (ms) by kind, least squares over the rows' work per pixel (pulled towards one
// cost for all kinds by a small ridge term), none negative; a kind no row traces costs 0.
std::array<double, kRayKinds> kindCosts(const CostModel& m);
// The prediction for `s` (size resolved) from its pilot row, every part times `load`; an error
// when the model has none.
Result<Prediction> predict(const CostModel& m, const RenderSettings& s, double load = 1.0);

nlohmann::json toJson(const CostModel& m);
// An error for a file that is not a model of this version.
Result<CostModel> modelFromJson(const nlohmann::json& j);

}  // namespace whitted::budget
