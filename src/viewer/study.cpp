// The frameless study: full frames against frameless after a camera move (study.h).
#include "viewer/study.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include "render/image.h"
#include "viewer/capture.h"
#include "viewer/frameless.h"
#include "vk/buffer.h"

namespace whitted::viewer {

namespace {

using Clock = std::chrono::steady_clock;

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

Status runStudy(vk::Context& ctx, Renderer& renderer, const CameraRig& rig, RenderSettings s,
                const ViewOptions& o, const std::string& sceneName) {
  s.spp = 1;
  Camera before = rig.camera;
  Camera after = before;
  after.from = after.at + turn(after.from - after.at, glm::normalize(after.up), glm::radians(10.0f), 0.0f);

  RenderSettings refSettings = s;
  refSettings.spp = o.studyRefSpp;
  std::fprintf(stderr, "whitted: study: reference render of the new view at %d spp...\n", o.studyRefSpp);
  auto ref = renderer.render(after, refSettings, false);
  if (!ref) return ref.error();

  int w = s.width, h = s.height;
  auto target = renderer.createTarget(w, h, false, 1, static_cast<uint32_t>(w * h));
  if (!target) return target.error();
  std::vector<uint32_t> list = framelessOrder(w, h, kFramelessChunk, s.seed);
  vk::uploadBytes(ctx, target->pixelList, list.data(), list.size() * 4);
  uint32_t size = static_cast<uint32_t>(list.size());
  int tiles = renderer.tileCount(*target, s);

  auto timeIt = [&](auto&& rec) {
    auto t0 = Clock::now();
    vk::submitAndWait(ctx, rec);
    return msBetween(t0, Clock::now());
  };
  // The converged old view: 16 jittered samples.
  auto settle = [&]() {
    gpu::GpuFrame f = renderer.frameFor(before, s, w, h);
    f.spp = kProgressiveStrata;
    renderer.setFrame(*target, 0, f);
    vk::submitAndWait(ctx, [&](VkCommandBuffer cmd) {
      renderer.recordClear(cmd, *target);
      for (uint32_t k = 0; k < 16; ++k)
        for (int t = 0; t < tiles; ++t)
          renderer.recordTile(cmd, *target, 0, s, t, progressiveSampleIndex(k), 1);
    });
    renderer.takeRayCounts(*target);
  };
  // Warm-up: compiles the kernel outside the timings.
  settle();

  struct Row {
    const char* mode;
    int frame;
    double timeMs, frameMs;
    uint32_t pixels;
    double rmse;
  };
  std::vector<Row> rows;
  double rmse0 = 0.0;

  for (int mode = 0; mode < 2; ++mode) {
    bool frameless = mode == 1;
    settle();
    rmse0 = compareImages(averageOf(ctx, *target), ref->color).rmse;
    rows.push_back({frameless ? "frameless" : "full", 0, 0.0, 0.0, 0, rmse0});
    double t = 0.0;
    uint32_t perFrame = std::max(kFramelessMinPixels, size / 16), samples = 0;
    uint64_t position = 0, freshEnd = size;
    double ema = 0.0;
    for (int frame = 1; t < o.studyMs; ++frame) {
      gpu::GpuFrame f = renderer.frameFor(after, s, w, h);
      uint32_t count = perFrame;
      double ms;
      if (frameless) {
        f.spp = kProgressiveStrata;
        f.flags |= gpu::kFrameFlagPixelList;
        renderer.setFrame(*target, 0, f);
        ms = timeIt([&](VkCommandBuffer cmd) {
          for (const ListSegment& seg : framelessSegments(position, count, size, freshEnd))
            renderer.recordPixelList(cmd, *target, 0, s, seg.offset, seg.count,
                                     progressiveSampleIndex(seg.sampleBase), seg.fresh ? 1.0f : o.blend);
        });
        position += count;
        ema = ema > 0.0 ? 0.7 * ema + 0.3 * ms : ms;
        perFrame = adaptPixelCount(perFrame, ema, o.targetMs, kFramelessMinPixels, size);
      } else {
        count = size;
        f.spp = samples == 0 ? 1u : kProgressiveStrata;
        renderer.setFrame(*target, 0, f);
        ms = timeIt([&](VkCommandBuffer cmd) {
          if (samples == 0) renderer.recordClear(cmd, *target);
          for (int tile = 0; tile < tiles; ++tile)
            renderer.recordTile(cmd, *target, 0, s, tile, progressiveSampleIndex(samples), 1);
        });
        ++samples;
      }
      renderer.takeRayCounts(*target);
      t += ms;
      double err = compareImages(averageOf(ctx, *target), ref->color).rmse;
      rows.push_back({frameless ? "frameless" : "full", frame, t, ms, count, err});
    }
  }

  std::ofstream csv(o.study);
  if (!csv) return Error{o.study + ": cannot write"};
  csv << "mode,frame,time_ms,frame_ms,pixels_updated,rmse\n";
  for (const Row& r : rows)
    csv << r.mode << ',' << r.frame << ',' << r.timeMs << ',' << r.frameMs << ',' << r.pixels << ',' << r.rmse
        << '\n';
  csv.close();
  if (!csv) return Error{o.study + ": write failed"};

  // What a display refreshing every target-ms shows: the latest frame finished by then.
  auto shownAt = [&](const char* mode, double when) {
    double e = rmse0;
    for (const Row& r : rows)
      if (std::strcmp(r.mode, mode) == 0 && r.timeMs <= when) e = r.rmse;
    return e;
  };
  double fullMs = 0, fullN = 0;
  for (const Row& r : rows)
    if (std::strcmp(r.mode, "full") == 0 && r.frame > 0) fullMs += r.frameMs, fullN += 1;
  std::printf(
      "whitted view --frameless-study: %s at %dx%d, %s, camera orbits 10 deg at t=0, reference %d spp\n",
      sceneName.c_str(), w, h, describe(s).c_str(), o.studyRefSpp);
  std::printf(
      "full frame: %.1f ms on average; frameless target %.1f ms, blend %.2f; RMSE before the move %.4f\n",
      fullN > 0 ? fullMs / fullN : 0.0, o.targetMs, o.blend, rmse0);
  std::printf("%10s %12s %12s\n", "t (ms)", "full", "frameless");
  for (double when : {33.0, 67.0, 100.0, 167.0, 250.0, 333.0, 500.0, 750.0, 1000.0, 1500.0, 2000.0}) {
    if (when > o.studyMs) break;
    std::printf("%10.0f %12.4f %12.4f\n", when, shownAt("full", when), shownAt("frameless", when));
  }
  std::printf("per-frame rows: %s\n", o.study.c_str());
  renderer.releaseTarget(*target);
  return okStatus();
}

}  // namespace whitted::viewer
