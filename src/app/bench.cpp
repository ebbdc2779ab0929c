// `whitted bench SCENE...`: device traversal throughput per ray kind, BVH statistics and the
// full Whitted frame time, against Intel Embree on the same machine in the same run when Embree
// was found at build time (src/bench/embree_bench.h).
//
// Ray sets are generated once on the host: primary rays from the camera exactly as render.comp
// makes them (pixel centres), then from the primary hits of the CPU reference traversal
// (bvh::closestHit): a hard shadow ray to the first light (where the light is on the hit's
// side), a mirror reflection ray, a refraction ray at dielectric hits, and one cosine-
// distributed diffuse ray. Every secondary origin goes through the offset policy
// (ref::offsetRayOrigin). whitted traces the lists with shaders/bench_trace.comp (or the
// experimental shaders/bench_trace_exp.comp) and Embree traces the very same lists.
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
#include "bvh/bvh.h"
#include "ref/geometry.h"
#include "render/gpu_scene.h"
#include "render/renderer.h"
#include "util/cancel.h"
#include "util/parse.h"
#include "vk/buffer.h"
#include "vk/pipeline.h"
#include "vk/vk_check.h"
#ifdef WHITTED_HAVE_EMBREE
#include "bench/embree_bench.h"
#endif

namespace whitted::app {

namespace {

using bench::BenchRay;

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// ---- Options -----------------------------------------------------------------------------

struct ExpKnobs {  // specialization of bench_trace_exp.comp
  bool ordered = true;
  bool earlyExit = true;
  uint32_t stack = gpu::kBvhStackSize;
  bool ssbo = false;
};

struct BenchOptions {
  std::vector<std::string> scenes;
  int runs = 5;
  int warmup = 1;
  int frameRuns = -1;    // -1: as runs; 0: skip the full frame
  int frameWarmup = -1;  // -1: as warmup
  std::string json;
  bool embree = true;
  bool packets = true;
  int threads = 0;              // Embree threads, 0 = hardware concurrency
  std::string kernel = "prod";  // --trace-kernel prod | exp
  ExpKnobs exp;
  uint32_t wgX = 8, wgY = 8;
  std::string order = "linear";  // linear | tile (Morton order inside 8x8 tiles)
  bool specialize = true;        // kFeatures of the scene (false: kFeatureAll)
};

// Parses "key=value,..." into the experimental kernel's knobs.
Status parseExp(const std::string& s, ExpKnobs& k) {
  const Error bad{"--exp: expected ordered=0|1,early-exit=0|1,stack=N,ssbo=0|1, got '" + s + "'"};
  size_t pos = 0;
  while (pos < s.size()) {
    size_t comma = s.find(',', pos);
    std::string item = s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    pos = comma == std::string::npos ? s.size() : comma + 1;
    size_t eq = item.find('=');
    if (eq == std::string::npos) return bad;
    std::string key = item.substr(0, eq);
    auto v = parseInteger("--exp", item.substr(eq + 1), key == "stack" ? 2 : 0, 1024);
    if (!v) return bad;
    if (key == "ordered") k.ordered = *v != 0;
    else if (key == "early-exit") k.earlyExit = *v != 0;
    else if (key == "stack") k.stack = static_cast<uint32_t>(*v);
    else if (key == "ssbo") k.ssbo = *v != 0;
    else return bad;
  }
  return okStatus();
}

// --workgroup WxH.
Status parseWorkgroup(const std::string& s, uint32_t& x, uint32_t& y) {
  size_t cross = s.find('x');
  auto w = parseInteger("--workgroup", s.substr(0, cross), 1, 1024);
  auto h = parseInteger("--workgroup", cross == std::string::npos ? "" : s.substr(cross + 1), 1, 1024);
  if (!w || !h || *w * *h > 1024) return Error{"--workgroup: expected WxH with W*H <= 1024, got '" + s + "'"};
  x = static_cast<uint32_t>(*w), y = static_cast<uint32_t>(*h);
  return okStatus();
}

// ---- Ray generation ----------------------------------------------------------------------

// Ray list positions of the image's pixels: row-major, or Morton order inside 8x8 tiles (so
// that eight consecutive rays, one lavapipe subgroup, cover a 4x2 pixel block).
std::vector<uint32_t> pixelOrder(int width, int height, bool tiled) {
  std::vector<uint32_t> order;
  order.reserve(size_t(width) * height);
  if (!tiled) {
    for (int i = 0; i < width * height; ++i) order.push_back(uint32_t(i));
    return order;
  }
  for (int ty = 0; ty < height; ty += 8)
    for (int tx = 0; tx < width; tx += 8)
      for (uint32_t m = 0; m < 64; ++m) {
        uint32_t x = (m & 1) | ((m >> 1) & 2) | ((m >> 2) & 4);
        uint32_t y = ((m >> 1) & 1) | ((m >> 2) & 2) | ((m >> 3) & 4);
        int px = tx + int(x), py = ty + int(y);
        if (px < width && py < height) order.push_back(uint32_t(py * width + px));
      }
  return order;
}

uint32_t hash32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

struct RaySets {
  std::vector<BenchRay> primary, shadow, secondary, diffuse;
  uint64_t primaryHits = 0, refraction = 0;
  std::vector<uint8_t> primaryRefHit;  // CPU reference hit/miss of every primary ray
  double refMs = 0;
};

template <class F>
void parallelFor(size_t n, const F& body) {
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  size_t chunk = (n + threads - 1) / threads;
  for (unsigned t = 0; t < threads; ++t) {
    size_t b = t * chunk, e = std::min(n, b + chunk);
    if (b >= e) break;
    pool.emplace_back([&body, b, e]() {
      for (size_t i = b; i < e; ++i) body(i);
    });
  }
  for (std::thread& t : pool) t.join();
}

RaySets makeRays(const CompiledScene& compiled, const gpu::GpuFrame& frame, int width, int height,
                 bool tiled) {
  RaySets sets;
  std::vector<uint32_t> order = pixelOrder(width, height, tiled);
  sets.primary.resize(order.size());
  for (size_t i = 0; i < order.size(); ++i) {
    uint32_t px = order[i] % uint32_t(width), py = order[i] / uint32_t(width);
    // render.comp cameraRay(pixel + 0.5), operation for operation.
    glm::vec2 pos = glm::vec2(float(px), float(py)) + 0.5f;
    glm::vec2 ndc = 2.0f * pos / glm::vec2(float(width), float(height)) - 1.0f;
    BenchRay& r = sets.primary[i];
    r.origin = frame.camOrigin;
    r.dir = glm::normalize(frame.camW + ndc.x * frame.camU - ndc.y * frame.camV);
    r.tMin = 0.0f;
    r.tMax = 3.0e38f;
  }
  const bvh::Bvh& tree = compiled.bvh;
  std::vector<bvh::Hit> hits(sets.primary.size());
  auto t0 = std::chrono::steady_clock::now();
  parallelFor(sets.primary.size(), [&](size_t i) {
    bvh::Ray ray{sets.primary[i].origin, sets.primary[i].dir};
    hits[i] = bvh::closestHit(tree, ray, sets.primary[i].tMin, sets.primary[i].tMax);
  });
  sets.refMs = msSince(t0);
  sets.primaryRefHit.resize(hits.size());
  const float scale = frame.sceneScale;
  const bool haveLight = !compiled.lights.empty();
  const glm::vec3 light = haveLight ? compiled.lights[0].position : glm::vec3(0.0f);
  for (size_t i = 0; i < hits.size(); ++i) {
    sets.primaryRefHit[i] = hits[i].hit ? 1 : 0;
    if (!hits[i].hit) continue;
    ++sets.primaryHits;
    const BenchRay& pr = sets.primary[i];
    const gpu::GpuPrim& p = tree.prims[hits[i].prim];
    glm::vec3 pos, ng;
    if ((p.kindMaterial >> 24) == gpu::kPrimSphere) {
      pos = ref::sphereHitPoint(pr.origin, pr.dir, hits[i].t, p.p0, p.p1.x);
      ng = (pos - p.p0) / p.p1.x;
    } else {
      pos = ref::triangleHitPoint(p.p0, p.p1, p.p2, glm::vec2(hits[i].u, hits[i].v));
      ng = glm::cross(p.p1 - p.p0, p.p2 - p.p0);
    }
    float len = glm::length(ng);
    if (!(len > 0.0f) || !std::isfinite(len)) continue;
    ng /= len;
    bool front = glm::dot(ng, pr.dir) < 0.0f;
    if (!front) ng = -ng;  // facing the incoming ray
    if (haveLight) {
      glm::vec3 toLight = light - pos;
      float dist = glm::length(toLight);
      if (dist > 0.0f && glm::dot(ng, toLight) > 0.0f) {
        glm::vec3 l = toLight / dist;
        sets.shadow.push_back({ref::offsetRayOrigin(pos, ng, l, scale), 0.0f, l, dist});
      }
    }
    glm::vec3 refl = pr.dir - 2.0f * glm::dot(pr.dir, ng) * ng;
    sets.secondary.push_back({ref::offsetRayOrigin(pos, ng, refl, scale), 0.0f, refl, 3.0e38f});
    uint32_t material = p.kindMaterial & 0xffffffu;
    if (material < compiled.materials.size() &&
        compiled.materials[material].cls == gpu::kMaterialDielectric) {
      float ior = compiled.materials[material].ior;
      float eta = front ? 1.0f / ior : ior;
      float cosi = -glm::dot(pr.dir, ng);
      float k = 1.0f - eta * eta * (1.0f - cosi * cosi);
      if (k >= 0.0f) {
        glm::vec3 tdir = glm::normalize(eta * pr.dir + (eta * cosi - std::sqrt(k)) * ng);
        sets.secondary.push_back({ref::offsetRayOrigin(pos, ng, tdir, scale), 0.0f, tdir, 3.0e38f});
        ++sets.refraction;
      }
    }
    // Cosine-distributed direction about ng (Malley's method on a hashed sample).
    uint32_t h1 = hash32(uint32_t(i) * 2u + 0x9e3779b9u), h2 = hash32(h1 ^ 0x85ebca6bu);
    float u1 = float(h1 >> 8) * (1.0f / 16777216.0f), u2 = float(h2 >> 8) * (1.0f / 16777216.0f);
    float rr = std::sqrt(u1), phi = 6.28318530718f * u2;
    glm::vec3 a = std::fabs(ng.x) > 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    glm::vec3 tx = glm::normalize(glm::cross(a, ng)), ty = glm::cross(ng, tx);
    glm::vec3 d = glm::normalize(rr * std::cos(phi) * tx + rr * std::sin(phi) * ty +
                                 std::sqrt(std::max(0.0f, 1.0f - u1)) * ng);
    sets.diffuse.push_back({ref::offsetRayOrigin(pos, ng, d, scale), 0.0f, d, 3.0e38f});
  }
  return sets;
}

// ---- Device tracing ----------------------------------------------------------------------

struct GpuBench {
  vk::Context& ctx;
  const GpuScene& scene;
  uint32_t features;
  const BenchOptions& opt;
  std::vector<std::pair<std::vector<uint32_t>, std::unique_ptr<vk::ComputePipeline>>> pipelines;

  vk::ComputePipeline& pipeline(bool shadow) {
    bool exp = opt.kernel == "exp";
    std::vector<uint32_t> spec = {features, shadow ? 1u : 0u, opt.wgX, opt.wgY};
    if (exp) {
      spec.insert(spec.end(), {opt.exp.ordered ? 1u : 0u, opt.exp.earlyExit ? 1u : 0u, opt.exp.stack,
                               opt.exp.ssbo ? 1u : 0u});
    } else {
      // As the renderer: texel views unless the scene is too large for them.
      spec.push_back(scene.texelAccess ? 1u : 0u);
    }
    for (auto& [k, p] : pipelines)
      if (k == spec) return *p;
    vk::PipelineDesc d;
    d.shader = exp ? "bench_trace_exp" : "bench_trace";
    d.bindings.assign(4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
    if (!exp) d.bindings[2] = d.bindings[3] = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    d.specialization = spec;
    d.pushConstantBytes = 32;
    d.maxSets = 16;
    auto p = vk::createComputePipeline(ctx, d);
    if (!p) throw vk::VulkanError(p.error().message, VK_ERROR_INITIALIZATION_FAILED);
    pipelines.emplace_back(spec, std::make_unique<vk::ComputePipeline>(std::move(p.value())));
    return *pipelines.back().second;
  }

  // Traces `rays` warmup + runs times; returns the median GPU time in ms and the hit flags.
  // `afterRun(run)` is called after each run (the CPU tracers run there, interleaved with the
  // device runs, so that both see the same machine load).
  Result<double> trace(const std::vector<BenchRay>& rays, bool shadow, int rowWidth,
                       std::vector<uint8_t>& hit, const std::function<void(int)>& afterRun) {
    hit.assign(rays.size(), 0);
    if (rays.empty()) return 0.0;
    auto rayBuf = vk::createBufferWith(ctx, rays);
    if (!rayBuf) return rayBuf.error();
    auto hitBuf = vk::createBuffer(ctx, rays.size() * 8, 0, vk::MemoryKind::DeviceLocal);
    if (!hitBuf) return hitBuf.error();
    auto ts = vk::Timestamps::create(ctx, 2);
    if (!ts) return ts.error();
    vk::ComputePipeline& p = pipeline(shadow);
    VkDescriptorSet set = p.makeSet(ctx, {&*rayBuf, &*hitBuf, &scene.nodes, &scene.prims});
    struct Push {
      uint32_t nodes[2], prims[2];
      uint32_t count, rowWidth, pad0, pad1;
    } push{};
    push.nodes[0] = uint32_t(scene.nodes.address), push.nodes[1] = uint32_t(scene.nodes.address >> 32);
    push.prims[0] = uint32_t(scene.prims.address), push.prims[1] = uint32_t(scene.prims.address >> 32);
    push.count = uint32_t(rays.size());
    push.rowWidth = uint32_t(rowWidth);
    uint32_t rows = uint32_t((rays.size() + size_t(rowWidth) - 1) / size_t(rowWidth));
    uint32_t gx = (uint32_t(rowWidth) + opt.wgX - 1) / opt.wgX, gy = (rows + opt.wgY - 1) / opt.wgY;
    std::vector<double> ms;
    for (int run = 0; run < opt.warmup + opt.runs; ++run) {
      if (cancelRequested()) return Error{"bench interrupted"};
      vk::submitAndWait(ctx, [&](VkCommandBuffer cmd) {
        ts->reset(cmd);
        ts->write(cmd, 0);
        p.bind(cmd, set);
        p.push(cmd, &push, sizeof(push));
        vkCmdDispatch(cmd, gx, gy, 1);
        ts->write(cmd, 1);
        vk::computeBarrier(cmd);
      });
      if (run >= opt.warmup) ms.push_back(ts->elapsedNs(ctx, 0, 1) * 1e-6);
      if (afterRun) afterRun(run);
    }
    std::vector<glm::vec2> out = vk::readback<glm::vec2>(ctx, *hitBuf, rays.size());
    for (size_t i = 0; i < rays.size(); ++i) {
      uint32_t prim;
      std::memcpy(&prim, &out[i].y, 4);
      hit[i] = shadow ? (out[i].x == 0.0f ? 1 : 0) : (prim != 0xffffffffu ? 1 : 0);
    }
    return median(ms);
  }
};

double agreement(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, uint64_t* same = nullptr) {
  uint64_t n = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) n += a[i] == b[i];
  if (same) *same = n;
  return a.empty() ? 1.0 : double(n) / double(a.size());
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
  RaySets sets = makeRays(*compiled, frame, s.width, s.height, opt.order == "tile");
  double rayGenMs = msSince(tRays);

  uint32_t features = opt.specialize ? compiled->features : gpu::kFeatureAll;
  GpuBench gpuBench{ctx, *gpuScene, features, opt, {}};
  KindResult kinds[4] = {{"primary"}, {"shadow"}, {"secondary"}, {"diffuse"}};
  const std::vector<BenchRay>* lists[4] = {&sets.primary, &sets.shadow, &sets.secondary, &sets.diffuse};

  bool haveEmbree = false;
  double embreeBuildMs = -1;
  std::string embreeVersion;
  int embreeThreads = 0;
#ifdef WHITTED_HAVE_EMBREE
  std::unique_ptr<bench::EmbreeTracer> tracer;
  if (opt.embree) {
    std::string error;
    int threads = opt.threads > 0 ? opt.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    tracer = bench::EmbreeTracer::create(compiled->bvh.prims, threads, &error);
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
  std::vector<uint8_t> gpuHit[4];
  for (int k = 0; k < 4; ++k) {
    std::vector<uint8_t> embreeHit, packetHit;
    std::vector<double> singleMs, packetMs;
    auto afterRun = [&](int run) {
#ifdef WHITTED_HAVE_EMBREE
      if (!tracer) return;
      double t1 = tracer->trace(*lists[k], k == 1, false, embreeHit);
      double t8 = opt.packets ? tracer->trace(*lists[k], k == 1, true, packetHit) : -1.0;
      if (run >= opt.warmup) singleMs.push_back(t1), packetMs.push_back(t8);
#else
      (void)run;
#endif
    };
    auto ms = gpuBench.trace(*lists[k], k == 1, s.width, gpuHit[k], afterRun);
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
  size_t nodeBytes = compiled->bvh.nodes.size() * sizeof(gpu::GpuBvhNode);
  size_t primBytes = compiled->bvh.prims.size() * sizeof(gpu::GpuPrim);
  std::string name =
      path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);

  nlohmann::ordered_json j;
  j["scene"] = name;
  j["path"] = path;
  j["width"] = s.width;
  j["height"] = s.height;
  j["primitives"] = compiled->bvh.prims.size();
  j["triangles"] = scene->triangleCount();
  j["spheres"] = scene->spheres.size();
  j["load_ms"] = loadMs;
  j["build_ms"] = compiled->buildMs;
  j["sah_cost"] = st.sahCost;
  j["depth"] = st.depth;
  j["nodes"] = compiled->bvh.nodes.size();
  j["node_bytes"] = nodeBytes;
  j["prim_bytes"] = primBytes;
  j["features"] = features;
  j["runs"] = opt.runs;
  j["warmup"] = opt.warmup;
  j["kernel"] = opt.kernel;
  j["workgroup"] = std::to_string(opt.wgX) + "x" + std::to_string(opt.wgY);
  j["order"] = opt.order;
  if (opt.kernel == "exp")  // flags as 0/1, as the recorded experiments have them
    j["exp"] = {{"ordered", int(opt.exp.ordered)},
                {"early_exit", int(opt.exp.earlyExit)},
                {"stack", opt.exp.stack},
                {"ssbo", int(opt.exp.ssbo)}};
  j["raygen_ms"] = rayGenMs;
  j["refraction_rays"] = sets.refraction;
  for (const KindResult& k : kinds) {
    const std::string kind = k.name;
    j[kind + "_rays"] = k.rays;
    j[kind + "_ms"] = k.ms;
    j[kind + "_mrays"] = k.mrays;
  }
  j["agreement_ref_primary"] = refAgreement;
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
               "\n%s: %zu prims, %dx%d, build %.1f ms, SAH %.2f, depth %u, nodes %.2f MiB, prims %.2f MiB\n",
               name.c_str(), compiled->bvh.prims.size(), s.width, s.height, compiled->buildMs, st.sahCost,
               st.depth, nodeBytes / 1048576.0, primBytes / 1048576.0);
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
  std::fprintf(table,
               "whitted bench: %s, %d run(s) after %d warm-up, kernel %s, workgroup %ux%u, order %s%s\n",
               (*ctx)->deviceName().c_str(), opt.runs, opt.warmup, opt.kernel.c_str(), opt.wgX, opt.wgY,
               opt.order.c_str(),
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
  addChoice(*cmd, "--trace-kernel", opt.kernel, "prod|exp",
            "the traversal kernel: bench_trace.comp (prod) or the experimental bench_trace_exp.comp")
      .group(group);
  addParsed(
      *cmd, "--exp", "ordered=0|1,early-exit=0|1,stack=N,ssbo=0|1",
      [&opt](const std::string& v) {
        opt.kernel = "exp";
        return parseExp(v, opt.exp);
      },
      "the experimental kernel's specialization (implies --trace-kernel exp)")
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
