// What the trade-off study's sweeps share (`whitted tradeoff`, src/app/tradeoff.cpp): its
// options, a scene compiled and uploaded with its renderer, timed renders, and the numbers and
// files they write. The reference cache is tradeoff/cache.h, the BVH sweep tradeoff/bvh_sweep.h.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/gpu_scene.h"
#include "render/renderer.h"
#include "render/settings.h"
#include "util/result.h"
#include "vk/context.h"

namespace whitted::tradeoff {

struct TradeoffOptions {
  std::vector<std::string> scenes;
  std::string out = "tradeoff-out";
  std::string cache;
  int runs = 3, warmup = 1, buildRuns = 3;
  int refSpp = -1, refLight = -1, refAmbient = -1, refDepth = -1;
  float refMinWeight = -1.0f;
  int refSeed = 1000;
  bool refCheck = true, bvh = false, images = false;
  std::string only;
  // --budgets: render --budget-ms's choice at each (empty with budgetsAuto: from the sweep's
  // cheapest point to four times the paper default's time).
  std::vector<double> budgets;
  bool budgetsAuto = false;
  std::vector<int> bins = {4, 8, 16, 32, 64}, leaves = {1, 2, 4, 8, 16};
  std::vector<double> splits = {0.0, 1.0};  // --bvh-splits values
};

// A scene on the device, compiled once per material variant (metal schlick changes the
// material table) or per BVH setting.
struct Loaded {
  CompiledScene compiled;
  GpuScene gpu;
  std::unique_ptr<Renderer> renderer;
};

Result<std::unique_ptr<Loaded>> compileAndUpload(vk::Context& ctx, const Scene& scene,
                                                 const RenderSettings& s);

// Every sample starts with exactly one camera ray: a primary-ray count below width * height *
// spp means samples were lost on the device (their zero radiance still counted in the average).
uint64_t expectedPrimary(const RenderSettings& s);

struct Timed {
  RenderOutput last;
  double gpuMs = -1, gpuMin = -1, gpuMax = -1, wallMs = -1;
};

// Warm-up renders (pipeline compilation, caches), then `runs` timed renders; the images are
// identical (fixed seed), the last one is kept.
Result<Timed> timedRender(Renderer& r, const Camera& cam, const RenderSettings& s, int warmup, int runs);

// A number for the CSV files: 6 significant digits, inf, -inf and nan spelled out.
std::string csvNum(double v);
// A number for the JSON files: the same 6 significant digits as the CSV; null when not finite
// (the PSNR of identical images).
nlohmann::ordered_json jsonNum(double v);
// The keys both sweeps' JSON files begin with: scene (the path), stem, device, width, height,
// runs.
nlohmann::ordered_json jsonHeader(const vk::Context& ctx, const std::string& path, int width, int height,
                                  int runs);
// `j` indented by two, a path that is not UTF-8 with its bad bytes as U+FFFD.
std::string jsonText(const nlohmann::ordered_json& j);

// Writes a file atomically.
Status writeText(const std::string& path, const std::string& text);
// The file name without directory and extension: the stem of the output files.
std::string stemOf(const std::string& path);

}  // namespace whitted::tradeoff
