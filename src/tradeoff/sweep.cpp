// What the trade-off study's sweeps share (sweep.h).
#include "tradeoff/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "render/image.h"
#include "util/stats.h"

namespace whitted::tradeoff {

Result<std::unique_ptr<Loaded>> compileAndUpload(vk::Context& ctx, const Scene& scene,
                                                 const RenderSettings& s) {
  auto compiled = compileScene(scene, s);
  if (!compiled) return compiled.error();
  auto l = std::make_unique<Loaded>();
  l->compiled = std::move(compiled.value());
  auto g = uploadScene(ctx, l->compiled);
  if (!g) return g.error();
  l->gpu = std::move(g.value());
  l->renderer = std::make_unique<Renderer>(ctx, l->compiled, l->gpu);
  return l;
}

uint64_t expectedPrimary(const RenderSettings& s) { return uint64_t(s.width) * s.height * s.spp; }

Result<Timed> timedRender(Renderer& r, const Camera& cam, const RenderSettings& s, int warmup, int runs) {
  for (int i = 0; i < warmup; ++i) {
    auto o = r.render(cam, s, false);
    if (!o) return o.error();
  }
  Timed t;
  std::vector<double> gpu, wall;
  for (int i = 0; i < std::max(1, runs); ++i) {
    auto o = r.render(cam, s, false);
    if (!o) return o.error();
    gpu.push_back(o->gpuMs > 0 ? o->gpuMs : o->wallMs);
    wall.push_back(o->wallMs);
    t.last = std::move(o.value());
  }
  t.gpuMs = median(gpu);
  t.gpuMin = *std::min_element(gpu.begin(), gpu.end());
  t.gpuMax = *std::max_element(gpu.begin(), gpu.end());
  t.wallMs = median(wall);
  return t;
}

namespace {

std::string sixDigits(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

std::string csvNum(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  return sixDigits(v);
}

nlohmann::ordered_json jsonNum(double v) {
  if (!std::isfinite(v)) return nullptr;
  return std::strtod(sixDigits(v).c_str(), nullptr);
}

nlohmann::ordered_json jsonHeader(const vk::Context& ctx, const std::string& path, int width, int height,
                                  int runs) {
  nlohmann::ordered_json j;
  j["scene"] = path;
  j["stem"] = stemOf(path);
  j["device"] = ctx.deviceName();
  j["width"] = width;
  j["height"] = height;
  j["runs"] = runs;
  return j;
}

std::string jsonText(const nlohmann::ordered_json& j) {
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

Status writeText(const std::string& path, const std::string& text) {
  return writeFileAtomic(path, std::vector<uint8_t>(text.begin(), text.end()));
}

std::string stemOf(const std::string& path) { return std::filesystem::path(path).stem().string(); }

}  // namespace whitted::tradeoff
