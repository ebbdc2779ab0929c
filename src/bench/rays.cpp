// The bench's ray lists (rays.h).
#include "bench/rays.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include "bvh/bvh.h"
#include "ref/geometry.h"

namespace whitted::bench {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

uint32_t hash32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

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

}  // namespace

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
    sets.primaryRefWork.nodeVisits += hits[i].nodeVisits;
    sets.primaryRefWork.primTests += hits[i].primTests;
    sets.primaryRefWork.instanceEntries += hits[i].instanceEntries;
    if (!hits[i].hit) continue;
    ++sets.primaryHits;
    const BenchRay& pr = sets.primary[i];
    const gpu::GpuPrim& p = tree.prims[hits[i].prim];
    glm::vec3 pos, ng;
    if (bvh::isSpherePrim(p)) {
      pos = ref::sphereHitPoint(pr.origin, pr.dir, hits[i].t, p.p0, p.p1.x);
      ng = (pos - p.p0) / p.p1.x;
    } else {
      pos = ref::triangleHitPoint(p.p0, p.p1, p.p2, glm::vec2(hits[i].u, hits[i].v));
      ng = glm::cross(p.p1 - p.p0, p.p2 - p.p0);
    }
    if (hits[i].inst != gpu::kNoInstance) {
      // An instance's triangle is in its mesh's space: the point by the record's object-to-world
      // rows, the normal by the transpose of its world-to-object rows (surfaceAt of the kernels).
      gpu::GpuInstance r;
      std::memcpy(&r, &tree.wide.at(hits[i].inst), sizeof r);
      pos = glm::vec3(glm::dot(glm::vec3(r.toWorld0), pos) + r.toWorld0.w,
                      glm::dot(glm::vec3(r.toWorld1), pos) + r.toWorld1.w,
                      glm::dot(glm::vec3(r.toWorld2), pos) + r.toWorld2.w);
      ng = ng.x * glm::vec3(r.toObject0) + ng.y * glm::vec3(r.toObject1) + ng.z * glm::vec3(r.toObject2);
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

}  // namespace whitted::bench
