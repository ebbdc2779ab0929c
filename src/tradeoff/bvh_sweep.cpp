// The trade-off study's BVH sweep (bvh_sweep.h).
#include "tradeoff/bvh_sweep.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <utility>
#include <vector>

#include "render/gpu_scene.h"
#include "render/image.h"
#include "util/cancel.h"
#include "util/stats.h"

namespace whitted::tradeoff {

namespace fs = std::filesystem;

int bvhSweep(vk::Context& ctx, const TradeoffOptions& opt, const RenderSettings& userBase,
             const std::string& path) {
  auto scene = loadSceneFor(path, userBase);
  if (!scene) return std::fprintf(stderr, "whitted: %s\n", scene.error().message.c_str()), 1;
  RenderSettings s = userBase;
  glm::ivec2 size = resolveSize(*scene, s);
  s.width = size.x, s.height = size.y;
  // A primary + shadow render: camera rays and one hard shadow ray per light, no secondary rays.
  s.spp = 1;
  s.maxDepth = 0;
  s.shadows = ShadowMode::Hard;
  s.ambient = AmbientMode::Constant;

  struct Row {
    int bins, leaf;
    double splits;
    uint32_t references;
    double buildMs, uploadMs, traceMs, traceMin, traceMax, sah;
    uint32_t nodes, depth;
    uint64_t rays;
    double rmseVsFirst;
  };
  std::vector<Row> rows;
  Image firstImage;
  Camera cam;
  const std::string stem = stemOf(path);
  for (double splits : opt.splits)
    for (int bins : opt.bins)
      for (int leaf : opt.leaves) {
        if (cancelRequested()) return 130;
        RenderSettings b = s;
        b.bvhBins = bins;
        b.bvhLeafSize = leaf;
        b.bvhSplits = static_cast<float>(splits);
        std::vector<double> builds;
        for (int i = 0; i < std::max(1, opt.buildRuns) - 1; ++i) {
          auto c = compileScene(*scene, b);
          if (!c)
            return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), c.error().message.c_str()), 1;
          builds.push_back(c->buildMs);
        }
        auto l = compileAndUpload(ctx, *scene, b);
        if (!l) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), l.error().message.c_str()), 1;
        builds.push_back((*l)->compiled.buildMs);
        if (rows.empty()) {
          auto c = resolveCamera(*scene, (*l)->compiled, b);
          if (!c)
            return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), c.error().message.c_str()), 1;
          cam = *c;
        }
        auto t = timedRender(*(*l)->renderer, cam, b, opt.warmup, opt.runs);
        if (!t) return std::fprintf(stderr, "whitted: %s: %s\n", path.c_str(), t.error().message.c_str()), 1;
        const bvh::BvhStats& st = (*l)->compiled.bvh.stats;
        Row r{bins,
              leaf,
              splits,
              static_cast<uint32_t>((*l)->compiled.bvh.prims.size()),
              median(builds),
              (*l)->gpu.uploadMs,
              t->gpuMs,
              t->gpuMin,
              t->gpuMax,
              st.sahCost,
              st.nodeCount,
              st.depth,
              t->last.rays.total(),
              0.0};
        if (rows.empty()) firstImage = t->last.color;
        r.rmseVsFirst = compareImages(t->last.color, firstImage).rmse;
        std::fprintf(stderr,
                     "whitted: tradeoff: bvh %-12s bins %2d leaf %2d splits %g  build %8.2f ms  trace %8.2f "
                     "ms  sah %8.2f  "
                     "nodes %u\n",
                     stem.c_str(), bins, leaf, splits, r.buildMs, r.traceMs, r.sah, r.nodes);
        rows.push_back(r);
      }
  std::ostringstream csv;
  csv << "bins,leaf,splits,references,build_ms,upload_ms,trace_ms,trace_ms_min,trace_ms_max,static_frame_ms,"
         "rebuild_frame_ms,"
         "sah_cost,nodes,depth,rays,mrays_per_s,rmse_vs_first\n";
  nlohmann::ordered_json js = jsonHeader(ctx, path, s.width, s.height, opt.runs);
  js["build_runs"] = opt.buildRuns;
  js["primitives"] = scene->triangleCount() + scene->spheres.size();
  js["render"] = "spp 1, primary + one hard shadow ray per light (max depth 0)";
  js["rows"] = nlohmann::ordered_json::array();
  for (const Row& r : rows) {
    double mrays = r.traceMs > 0 ? double(r.rays) / (r.traceMs * 1e3) : 0.0;
    double rebuild = r.buildMs + r.uploadMs + r.traceMs;
    csv << r.bins << ',' << r.leaf << ',' << csvNum(r.splits) << ',' << r.references << ','
        << csvNum(r.buildMs) << ',' << csvNum(r.uploadMs) << ',' << csvNum(r.traceMs) << ','
        << csvNum(r.traceMin) << ',' << csvNum(r.traceMax) << ',' << csvNum(r.traceMs) << ','
        << csvNum(rebuild) << ',' << csvNum(r.sah) << ',' << r.nodes << ',' << r.depth << ',' << r.rays << ','
        << csvNum(mrays) << ',' << csvNum(r.rmseVsFirst) << '\n';
    js["rows"].push_back({{"bins", r.bins},
                          {"leaf", r.leaf},
                          {"splits", jsonNum(r.splits)},
                          {"references", r.references},
                          {"build_ms", jsonNum(r.buildMs)},
                          {"upload_ms", jsonNum(r.uploadMs)},
                          {"trace_ms", jsonNum(r.traceMs)},
                          {"trace_ms_min", jsonNum(r.traceMin)},
                          {"trace_ms_max", jsonNum(r.traceMax)},
                          {"static_frame_ms", jsonNum(r.traceMs)},
                          {"rebuild_frame_ms", jsonNum(rebuild)},
                          {"sah_cost", jsonNum(r.sah)},
                          {"nodes", r.nodes},
                          {"depth", r.depth},
                          {"rays", r.rays},
                          {"mrays_per_s", jsonNum(mrays)},
                          {"rmse_vs_first", jsonNum(r.rmseVsFirst)}});
  }
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  for (auto [file, text] : {std::pair{opt.out + "/bvh_" + stem + ".csv", csv.str()},
                            std::pair{opt.out + "/bvh_" + stem + ".json", jsonText(js)}}) {
    Status st = writeText(file, text);
    if (!st) return std::fprintf(stderr, "whitted: %s\n", st.error().message.c_str()), 1;
  }
  std::fprintf(stderr, "whitted: tradeoff: wrote %s/bvh_%s.{csv,json}\n", opt.out.c_str(), stem.c_str());
  return 0;
}

}  // namespace whitted::tradeoff
