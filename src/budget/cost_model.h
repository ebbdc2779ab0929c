// The cost model of issue 29: the render time of a settings point on this device and scene,
// predicted from pilot renders (docs/quality.md, "The cost model").
//
// A pilot renders the settings point at a small size (CostModel::pilotWidth wide), one sample
// per pixel, in one tile, after a warm-up (lavapipe compiles a pipeline at its first dispatch,
// inside the timestamps: ../shared/docs/LAVAPIPE.md). Its time less its submissions is the work
// of those pixels; a render of W x H pixels and N samples is predicted as
//
//   submissions x submitMs  +  pilot work x (W H N / pilot pixels) x coherence(W H) / coherence(pilot)
//
// where coherence(P) = 1 + edge / sqrt(P): the per-pixel cost falls with the resolution because
// the lanes of a SIMD group diverge at the image's edges, whose pixels grow as sqrt(P) (glass.json
// at 128x72, 256x144, 640x360 and 1280x720: 1003, 859, 709 and 696 ns per pixel). The pilot's
// ray counts by kind, scaled the same way, split the work into what it is made of, at per-kind
// costs fitted over all pilots of the scene. All of it is multiplied by a load factor: the time
// of the calibration's pilot now over its time when the model was made (a machine shared with
// other work renders the same pixels up to 2-3x slower from one minute to the next).
//
// This file is arithmetic only (no device): the pilots are run by budget/pilot.h.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/settings.h"
#include "util/result.h"

namespace whitted::budget {

// Bumped whenever what a cached model means changes: an older file is measured again.
constexpr int kModelVersion = 5;

// The ray kinds of the split (render --stats "rays"; reflection and refraction together).
enum RayKind { kPrimaryRays = 0, kShadowRays = 1, kSecondaryRays = 2, kSkyRays = 3, kRayKinds = 4 };
const char* rayKindName(int kind);

// What one pilot render measured.
struct PilotRow {
  std::string variant;  // variantKey of its settings
  int width = 0, height = 0;
  double ms = 0;           // GPU time (median of the timed runs) at the calibration's load
  double submissions = 0;  // per tile and sample: 1 + the resume submissions
  std::array<double, kRayKinds> rays{};
};

struct CostModel {
  int version = kModelVersion;
  std::string device, sceneSha;
  double submitMs = 0;                  // one submission: record, submit, wait, and the dispatch's tail
  double edge = 0;                      // the coherence term's sqrt(pixels) (0: per-pixel cost flat)
  double probeMs = 0;                   // the calibration's pilot (the fastest run) when the model was made
  int probeWidth = 0, probeHeight = 0;  // its size
  std::vector<PilotRow> rows;
  const PilotRow* find(const std::string& variant) const;
};

// One line of a prediction: `count` things at `unitMs` each.
struct Component {
  std::string name;
  double count = 0, unitMs = 0, ms = 0;
};
struct Prediction {
  double ms = 0;
  double coherence = 1;  // coherence(target) / coherence(pilot), applied to the ray work
  double load = 1;       // the load factor the parts include
  std::vector<Component> parts;
};

// A pilot is this many pixels wide, with the target's aspect (8 to 640 rows).
constexpr int kPilotWidth = 256;
// The pilot of a target's settings: the pilot's size, one sample per pixel, one tile, no region.
RenderSettings pilotSettings(RenderSettings target);
// The key of a target's pilot row: the variant and the pilot's size.
std::string pilotKey(const RenderSettings& target);

// The settings that a pilot must match: every knob but the image's size, region, samples per
// pixel, tile and seed (which the prediction scales or which change no cost).
std::string variantKey(const RenderSettings& s);
// Tiles of the settings' region (or whole image) at its tile size.
long long tilesOf(const RenderSettings& s);
// Pilot work (ms less its submissions and the last timestamp's), never below zero.
double pilotWork(const CostModel& m, const PilotRow& r);
// coherence(P) = 1 + edge / sqrt(P).
double coherence(double edge, double pixels);
// The edge term from the work of the same settings at two sizes (pixels p1 < p2), clamped to
// [0, 1e4]: w/p = a (1 + e/sqrt(p)) at both.
double fitEdge(double p1, double w1, double p2, double w2);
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
