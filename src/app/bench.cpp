// `whitted bench SCENE...`: device traversal throughput per ray kind, BVH statistics and the
// full Whitted frame time, against Intel Embree on the same machine in the same run when Embree
// was found at build time (src/bench/embree_bench.h).
//
// This file is the command: its options, the loop over scenes, the JSON line and the table.
// The ray lists are bench/rays.h, the device runs bench/gpu_trace.h (shaders/bench_trace.comp);
// Embree traces the very same lists.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/commands.h"
#include "bench/bench_types.h"
#include "bench/gpu_trace.h"
#include "bench/rays.h"
#include "bvh/bvh.h"
#include "render/gpu_scene.h"
#include "render/renderer.h"
#include "util/cancel.h"
#include "util/parse.h"
#include "util/stats.h"
#ifdef WHITTED_HAVE_EMBREE
#include "bench/embree_bench.h"
#endif

namespace whitted::app {

namespace {

using bench::BenchRay;
using bench::GpuBench;
using bench::RaySets;

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// ---- Options -----------------------------------------------------------------------------

// The device runs' options (runs, warmup, wgX, wgY) are TraceOptions.
struct BenchOptions : bench::TraceOptions {
  std::vector<std::string> scenes;
  int frameRuns = -1;    // -1: as runs; 0: skip the full frame
  int frameWarmup = -1;  // -1: as warmup
  std::string json;
  bool embree = true;
  bool packets = true;
  int threads = 0;               // Embree threads, 0 = hardware concurrency
  std::string order = "linear";  // linear | tile (Morton order inside 8x8 tiles)
  bool specialize = true;        // kFeatures of the scene (false: kFeatureAll)
};

// --workgroup WxH.
Status parseWorkgroup(const std::string& s, uint32_t& x, uint32_t& y) {
  size_t cross = s.find('x');
  auto w = parseInteger("--workgroup", s.substr(0, cross), 1, 1024);
  auto h = parseInteger("--workgroup", cross == std::string::npos ? "" : s.substr(cross + 1), 1, 1024);
  if (!w || !h || *w * *h > 1024) return Error{"--workgroup: expected WxH with W*H <= 1024, got '" + s + "'"};
  x = static_cast<uint32_t>(*w), y = static_cast<uint32_t>(*h);
  return okStatus();
}

double agreement(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, uint64_t* same = nullptr) {
  uint64_t n = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) n += a[i] == b[i];
  if (same) *same = n;
  return a.empty() ? 1.0 : double(n) / double(a.size());
}

// The depth of closest-hit rays against Embree's: the share of rays that both miss or both hit
// at distances within `rel` of each other (relative to Embree's distance), for each tolerance
// of kDepthTolerances; and the largest relative difference where both hit.
constexpr double kDepthTolerances[] = {1e-6, 1e-5, 1e-4, 1e-3};
constexpr int kDepthLevels = int(std::size(kDepthTolerances));
struct DepthAgreement {
  double share[kDepthLevels] = {1.0, 1.0, 1.0, 1.0};
  double maxRel = 0.0;
};
DepthAgreement depthAgreement(const std::vector<uint8_t>& hitA, const std::vector<float>& tA,
                              const std::vector<uint8_t>& hitB, const std::vector<float>& tB) {
  DepthAgreement d;
  const size_t n = std::min({hitA.size(), tA.size(), hitB.size(), tB.size()});
  if (n == 0) return d;
  uint64_t within[kDepthLevels] = {};
  for (size_t i = 0; i < n; ++i) {
    double rel = 0.0;
    if (hitA[i] != hitB[i]) rel = INFINITY;
    else if (hitA[i]) rel = std::fabs(double(tA[i]) - double(tB[i])) / std::max(double(tB[i]), 1e-30);
    if (std::isfinite(rel)) d.maxRel = std::max(d.maxRel, rel);
    for (int k = 0; k < kDepthLevels; ++k) within[k] += rel <= kDepthTolerances[k];
  }
  for (int k = 0; k < kDepthLevels; ++k) d.share[k] = double(within[k]) / double(n);
  return d;
}

double mrays(size_t count, double ms) { return ms > 0 ? double(count) / (ms * 1e3) : 0.0; }

// ---- One scene ---------------------------------------------------------------------------

struct KindResult {
  const char* name;
  size_t rays = 0;
  double ms = 0, mrays = 0;
  double embreeMs = -1, embreeMrays = 0, packetMs = -1, packetMrays = 0;
  double agreement = 1.0;
  uint64_t same = 0;
};

int benchScene(vk::Context& ctx, const BenchOptions& opt, const RenderSettings& base, const std::string& path,
               FILE* json, FILE* table, bool& agreementFailed) {
  auto tLoad = std::chrono::steady_clock::now();
  auto scene = loadSceneFor(path, base);
  if (!scene) {
    std::fprintf(stderr, "whitted: %s\n", scene.error().message.c_str());
    return 1;
  }
  double loadMs = msSince(tLoad);
  RenderSettings s = base;
  auto compiled = compileScene(*scene, s);
  if (!compiled) {
    std::fprintf(stderr, "whitted: %s\n", compiled.error().message.c_str());
    return 1;
  }
  auto camera = resolveCamera(*scene, *compiled, s);
  if (!camera) {
    std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), camera.error().message.c_str());
    return 1;
  }
  if (s.width <= 0) s.width = 1280;
  if (s.height <= 0) s.height = 720;
  auto gpuScene = uploadScene(ctx, *compiled);
  if (!gpuScene) {
    std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), gpuScene.error().message.c_str());
    return 1;
  }
  Renderer renderer(ctx, *compiled, *gpuScene);
  gpu::GpuFrame frame = renderer.frameFor(*camera, s, s.width, s.height);

  auto tRays = std::chrono::steady_clock::now();
  RaySets sets = bench::makeRays(*compiled, frame, s.width, s.height, opt.order == "tile");
  double rayGenMs = msSince(tRays);

  uint32_t features = kernelFeatures(*compiled, opt.specialize);
  GpuBench gpuBench{ctx, *gpuScene, features, opt, {}};
  KindResult kinds[4] = {{"primary"}, {"shadow"}, {"secondary"}, {"diffuse"}};
  const std::vector<BenchRay>* lists[4] = {&sets.primary, &sets.shadow, &sets.secondary, &sets.diffuse};

  bool haveEmbree = false;
  double embreeBuildMs = -1;
  std::string embreeVersion;
  int embreeThreads = 0;
  // Each primitive once: a spatially split tree references some from several leaves.
  const std::vector<gpu::GpuPrim> uniquePrims = bvh::uniquePrimitives(compiled->bvh);
#ifdef WHITTED_HAVE_EMBREE
  std::unique_ptr<bench::EmbreeTracer> tracer;
  if (opt.embree) {
    std::string error;
    int threads = opt.threads > 0 ? opt.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    tracer = bench::EmbreeTracer::create(uniquePrims, threads, &error);
    if (!tracer) {
      std::fprintf(stderr, "whitted: %s: Embree: %s\n", path.c_str(), error.c_str());
      return 1;
    }
    haveEmbree = true;
    embreeBuildMs = tracer->buildMs;
    embreeVersion = tracer->version;
    embreeThreads = tracer->threads;
  }
#endif
  uint64_t same = 0, total = 0;
  std::vector<uint8_t> gpuHit[4], embreePrimaryHit;
  std::vector<float> gpuPrimaryT, embreePrimaryT;  // the primary rays' hit distances
  for (int k = 0; k < 4; ++k) {
    std::vector<uint8_t> embreeHit, packetHit;
    std::vector<double> singleMs, packetMs;
    auto afterRun = [&](int run) {
#ifdef WHITTED_HAVE_EMBREE
      if (!tracer) return;
      double t1 = tracer->trace(*lists[k], k == 1, false, embreeHit, k == 0 ? &embreePrimaryT : nullptr);
      double t8 = opt.packets ? tracer->trace(*lists[k], k == 1, true, packetHit) : -1.0;
      if (run >= opt.warmup) singleMs.push_back(t1), packetMs.push_back(t8);
#else
      (void)run;
#endif
    };
    auto ms =
        gpuBench.trace(*lists[k], k == 1, s.width, gpuHit[k], afterRun, k == 0 ? &gpuPrimaryT : nullptr);
    if (!ms) {
      std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), ms.error().message.c_str());
      return 1;
    }
    KindResult& r = kinds[k];
    r.rays = lists[k]->size();
    r.ms = *ms;
    r.mrays = mrays(r.rays, *ms);
    if (haveEmbree && !lists[k]->empty()) {
      r.embreeMs = median(singleMs);
      r.embreeMrays = mrays(r.rays, r.embreeMs);
      if (opt.packets) {
        r.packetMs = median(packetMs);
        r.packetMrays = mrays(r.rays, r.packetMs);
      }
      r.agreement = agreement(gpuHit[k], embreeHit, &r.same);
      if (k == 0) embreePrimaryHit = embreeHit;
      if (std::getenv("WHITTED_BENCH_DEBUG")) {
        int shown = 0;
        for (size_t i = 0; i < embreeHit.size() && shown < 8; ++i)
          if (gpuHit[k][i] != embreeHit[i]) {
            const BenchRay& b = (*lists[k])[i];
            std::fprintf(
                stderr,
                "  %s ray %zu: whitted %d embree %d  o (%.9g %.9g %.9g) d (%.9g %.9g %.9g) t [%g %g]\n",
                r.name, i, gpuHit[k][i], embreeHit[i], b.origin.x, b.origin.y, b.origin.z, b.dir.x, b.dir.y,
                b.dir.z, b.tMin, b.tMax);
            ++shown;
          }
      }
      same += r.same;
      total += r.rays;
    }
  }
  uint64_t refSame = 0;
  double refAgreement = agreement(gpuHit[0], sets.primaryRefHit, &refSame);
  double totalAgreement = haveEmbree ? (total ? double(same) / double(total) : 1.0) : refAgreement;
  if (totalAgreement < 0.999) agreementFailed = true;
  const DepthAgreement depth = depthAgreement(gpuHit[0], gpuPrimaryT, embreePrimaryHit, embreePrimaryT);

  // The full Whitted frame, default settings (the bench's size and camera knobs applied).
  int frameRuns = opt.frameRuns < 0 ? opt.runs : opt.frameRuns;
  std::vector<double> frameMs;
  RayCounts frameRays;
  if (frameRuns > 0) {
    int frameWarmup = opt.frameWarmup < 0 ? opt.warmup : opt.frameWarmup;
    for (int run = 0; run < frameWarmup + frameRuns; ++run) {
      auto out = renderer.render(*camera, s, false);
      if (!out) {
        std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), out.error().message.c_str());
        return 1;
      }
      if (run >= frameWarmup) frameMs.push_back(out->gpuMs > 0 ? out->gpuMs : out->wallMs);
      frameRays = out->rays;
    }
  }
  double frame_ms = median(frameMs);
  // The full frame's effective throughput, and the time Embree's single rays would take for
  // the same frame's rays, each kind at its measured rate (reflection and refraction rays as
  // the secondary set, the traced ambient's sky rays as the diffuse set).
  double frameMrays = frame_ms > 0 ? frameRays.total() / (frame_ms * 1e3) : 0.0;
  double embreeFrameMs = 0.0;
  if (haveEmbree && frameRuns > 0) {
    const double counts[4] = {double(frameRays.primary), double(frameRays.shadow),
                              double(frameRays.reflection + frameRays.refraction), double(frameRays.other)};
    for (int k = 0; k < 4; ++k)
      if (counts[k] > 0 && kinds[k].embreeMrays > 0)
        embreeFrameMs += counts[k] / (kinds[k].embreeMrays * 1e3);
  }

  const bvh::BvhStats& st = compiled->bvh.stats;
  size_t nodeBytes = st.nodeBytes;
  size_t primBytes = compiled->primitiveBytes();
  std::string name =
      path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);

  nlohmann::ordered_json j;
  j["scene"] = name;
  j["path"] = path;
  j["width"] = s.width;
  j["height"] = s.height;
  j["primitives"] = uniquePrims.size();
  j["references"] = compiled->bvh.prims.size();
  j["triangles"] = scene->triangleCount();
  j["spheres"] = scene->spheres.size();
  j["load_ms"] = loadMs;
  j["build_ms"] = compiled->buildMs;
  j["sah_cost"] = st.sahCost;
  j["depth"] = st.depth;
  j["wide_depth"] = st.wideDepth;
  j["nodes"] = compiled->bvh.wide.size();
  j["node_bytes"] = nodeBytes;
  j["prim_bytes"] = primBytes;
  j["features"] = features;
  j["runs"] = opt.runs;
  j["warmup"] = opt.warmup;
  j["workgroup"] = std::to_string(opt.wgX) + "x" + std::to_string(opt.wgY);
  j["order"] = opt.order;
  j["raygen_ms"] = rayGenMs;
  j["refraction_rays"] = sets.refraction;
  for (const KindResult& k : kinds) {
    const std::string kind = k.name;
    j[kind + "_rays"] = k.rays;
    j[kind + "_ms"] = k.ms;
    j[kind + "_mrays"] = k.mrays;
  }
  j["agreement_ref_primary"] = refAgreement;
  // The tree's work per camera ray, in the CPU twin of the traversal (no load changes it).
  double primaries = std::max<double>(1.0, double(sets.primary.size()));
  j["primary_node_visits"] = double(sets.primaryRefWork.nodeVisits) / primaries;
  j["primary_prim_tests"] = double(sets.primaryRefWork.primTests) / primaries;
  j["primary_instance_entries"] = double(sets.primaryRefWork.instanceEntries) / primaries;
  j["frame_ms"] = frame_ms;
  j["frame_runs"] = frameRuns;
  j["frame_rays"] = frameRays.total();
  j["frame_mrays"] = frameMrays;
  if (haveEmbree) {
    j["embree_version"] = embreeVersion;
    j["embree_threads"] = embreeThreads;
    j["embree_build_ms"] = embreeBuildMs;
    for (const KindResult& k : kinds) {
      const std::string kind = k.name;
      j["embree_" + kind + "_mrays"] = k.embreeMrays;
      j["embree_packet_" + kind + "_mrays"] = k.packetMrays;
      j["ratio_" + kind] = k.embreeMrays > 0 ? k.mrays / k.embreeMrays : 0.0;
      j["agreement_" + kind] = k.agreement;
    }
    j["agreement"] = totalAgreement;
    // Depth: the primary rays within 1e-4 relative of Embree's distance (and at each tolerance).
    j["depth_agreement_primary"] = depth.share[2];
    nlohmann::ordered_json byTolerance;
    for (int k = 0; k < kDepthLevels; ++k) {
      char key[16];
      std::snprintf(key, sizeof key, "%g", kDepthTolerances[k]);
      byTolerance[key] = depth.share[k];
    }
    j["depth_agreement_primary_by_tolerance"] = byTolerance;
    j["depth_max_rel_diff_primary"] = depth.maxRel;
    j["embree_frame_ms"] = embreeFrameMs;
    j["ratio_frame"] = frame_ms > 0 ? embreeFrameMs / frame_ms : 0.0;
  }
  j["device"] = ctx.deviceName();
  if (json) {
    // A path that is not UTF-8 must not throw: its bad bytes become U+FFFD.
    std::fprintf(json, "%s\n",
                 j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
    std::fflush(json);
  }

  std::fprintf(table,
               "\n%s: %zu prims (%zu references), %dx%d, build %.1f ms, SAH %.2f, depth %u, nodes %.2f MiB, "
               "prims %.2f MiB\n",
               name.c_str(), uniquePrims.size(), compiled->bvh.prims.size(), s.width, s.height,
               compiled->buildMs, st.sahCost, st.depth, nodeBytes / 1048576.0, primBytes / 1048576.0);
  std::fprintf(table, "  %-10s %9s %10s %12s %12s %8s %10s\n", "rays", "count", "whitted", "embree-1",
               "embree-8", "ratio", "agree");
  for (const KindResult& k : kinds) {
    if (haveEmbree)
      std::fprintf(table, "  %-10s %9zu %8.2f M %10.2f M %10.2f M %8.3f %9.4f%%\n", k.name, k.rays, k.mrays,
                   k.embreeMrays, k.packetMrays, k.embreeMrays > 0 ? k.mrays / k.embreeMrays : 0.0,
                   100.0 * k.agreement);
    else
      std::fprintf(table, "  %-10s %9zu %8.2f M %12s %12s %8s %10s\n", k.name, k.rays, k.mrays, "-", "-", "-",
                   "-");
  }
  std::fprintf(table, "  primary vs CPU reference: %.4f%%; full Whitted frame: %.1f ms (median of %d)%s\n",
               100.0 * refAgreement, frame_ms, frameRuns,
               haveEmbree && totalAgreement < 0.999 ? "  AGREEMENT LOW" : "");
  if (haveEmbree)
    std::fprintf(
        table,
        "  primary depth vs Embree within 1e-6 / 1e-5 / 1e-4 / 1e-3 relative: %.4f%% / %.4f%% / %.4f%% / "
        "%.4f%% (largest difference where both hit %.3g)\n",
        100.0 * depth.share[0], 100.0 * depth.share[1], 100.0 * depth.share[2], 100.0 * depth.share[3],
        depth.maxRel);
  if (frameRuns > 0)
    std::fprintf(table, "  full frame: %llu rays, %.2f M rays/s\n",
                 static_cast<unsigned long long>(frameRays.total()), frameMrays);
  if (haveEmbree && frameRuns > 0)
    std::fprintf(table, "  the same rays by Embree-1 at its measured rates: %.1f ms (ratio %.3f)\n",
                 embreeFrameMs, frame_ms > 0 ? embreeFrameMs / frame_ms : 0.0);
  std::fflush(table);
  return 0;
}

struct BenchArgs {
  BenchOptions opt;
  CommonOptions o;
};

int bench(const BenchArgs& args) {
  const BenchOptions& opt = args.opt;
  const CommonOptions& o = args.o;
  FILE* json = nullptr;
  bool closeJson = false;
  if (opt.json == "-") {
    json = stdout;
  } else if (!opt.json.empty()) {
    json = std::fopen(opt.json.c_str(), "w");
    if (!json) {
      std::fprintf(stderr, "whitted: cannot write %s: %s\n", opt.json.c_str(), std::strerror(errno));
      return 1;
    }
    closeJson = true;
  }
  FILE* table = json == stdout ? stderr : stdout;

  auto ctx = vk::createContext(o.context);
  if (!ctx) {
    std::fprintf(stderr, "whitted: %s\n", ctx.error().message.c_str());
    return 1;
  }
  std::fprintf(table, "whitted bench: %s, %d run(s) after %d warm-up, workgroup %ux%u, order %s%s\n",
               (*ctx)->deviceName().c_str(), opt.runs, opt.warmup, opt.wgX, opt.wgY, opt.order.c_str(),
#ifdef WHITTED_HAVE_EMBREE
               opt.embree ? ", against Embree" : ", Embree off"
#else
               ", built without Embree"
#endif
  );
  int rc = 0;
  bool agreementFailed = false;
  for (const std::string& path : opt.scenes) {
    int r = benchScene(**ctx, opt, o.settings, path, json, table, agreementFailed);
    if (r) rc = r;
    if (cancelRequested()) break;
  }
  if (closeJson) std::fclose(json);
  if (agreementFailed) {
    std::fprintf(stderr, "whitted: bench: whitted and Embree agree on fewer than 99.9%% of the rays\n");
    if (rc == 0) rc = 1;
  }
  if ((*ctx)->validationEnabled && (*ctx)->validationMessages.load() > 0) {
    std::fprintf(stderr, "whitted: the validation layer reported %u message(s)\n",
                 (*ctx)->validationMessages.load());
    if (rc == 0) rc = 1;
  }
  return rc;
}

}  // namespace

void addBenchCommand(CLI::App& app, Run& run) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = addCommand(app, "bench", "traversal Mrays/s against Embree, BVH statistics, frame time",
                             run, [a] { return bench(*a); });
  addSceneArgs(*cmd, a->opt.scenes);
  BenchOptions& opt = a->opt;
  const char* group = "Benchmark";
  addInt(*cmd, "--runs", opt.runs, 1, 1000, "timed runs per measurement (the median is reported)")
      .group(group);
  addInt(*cmd, "--warmup", opt.warmup, 0, 1000, "untimed runs before them").group(group);
  addInt(*cmd, "--frame-runs", opt.frameRuns, 0, 1000, "timed full Whitted frames (0: none)", "as --runs")
      .group(group);
  addInt(*cmd, "--frame-warmup", opt.frameWarmup, 0, 1000, "untimed full frames before them", "as --warmup")
      .group(group);
  addInt(*cmd, "--threads", opt.threads, 0, 1000, "Embree threads", "0: all cores").group(group);
  addFile(*cmd, "--json", opt.json, "FILE|-",
          "also write one JSON line per scene (-: stdout, the table to stderr)")
      .group(group);
  addParsed(
      *cmd, "--workgroup", "WxH",
      [&opt](const std::string& v) { return parseWorkgroup(v, opt.wgX, opt.wgY); },
      "workgroup size of the traversal kernel, W*H <= 1024 (default 8x8)")
      .group(group);
  addChoice(*cmd, "--order", opt.order, "linear|tile",
            "ray order: row-major or Morton order inside 8x8 tiles")
      .group(group);
  addFlag(
      *cmd, "--no-embree", [&opt] { opt.embree = false; }, "skip Embree")
      .group(group);
  addFlag(
      *cmd, "--no-packets", [&opt] { opt.packets = false; }, "skip Embree's 8-wide packets")
      .group(group);
  addFlag(
      *cmd, "--no-specialize", [&opt] { opt.specialize = false; },
      "traversal kernels compiled for every feature, not the scene's")
      .group(group);
  addContextOptions(*cmd, a->o.context);
  addKnobs(*cmd, a->o.settings, kKnobAll);
}

}  // namespace whitted::app
