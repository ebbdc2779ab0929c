// CPU reference traversal: the loop of shaders/lib/traverse.glsl, statement for statement, over
// the same flattened arrays, with the reference intersection functions of src/ref/geometry.cpp.
#include <algorithm>

#include "bvh/bvh.h"
#include "ref/geometry.h"

namespace whitted::bvh {

namespace {

enum class Mode { Closest, ShadowHard, ShadowSoft };

bool isSphere(const gpu::GpuPrim& p) { return (p.kindMaterial >> 24) == gpu::kPrimSphere; }

// The children of a node as (box, index, count): two of a binary node, four of a four-wide one.
constexpr int arity(const gpu::GpuBvhNode*) { return 2; }
constexpr int arity(const gpu::GpuBvh4Node*) { return 4; }
gpu::GpuBvh4Child child(const gpu::GpuBvhNode& n, int c) {
  return c == 0 ? gpu::GpuBvh4Child{n.aMin, n.aIndex, n.aMax, n.aCount}
                : gpu::GpuBvh4Child{n.bMin, n.bIndex, n.bMax, n.bCount};
}
gpu::GpuBvh4Child child(const gpu::GpuBvh4Node& n, int c) { return n.c[c]; }

// sortPair of traverse.glsl.
void sortPair(float& ka, uint32_t& ia, float& kb, uint32_t& ib) {
  if (kb < ka) std::swap(ka, kb), std::swap(ia, ib);
}

// traverseBvh of traverse.glsl, statement for statement (for the four-wide tree; the binary
// tree's two children go through the same steps).
template <class Node>
float traverse(const std::vector<Node>& nodes, const std::vector<gpu::GpuPrim>& prims,
               const ref::RayInfo& ray, float tMin, float tMax, Mode mode, float rL, Hit& hit) {
  constexpr int W = arity(static_cast<const Node*>(nullptr));
  if (!ray.valid || nodes.empty()) return mode == Mode::Closest ? 0.0f : 1.0f;
  bool shadow = mode != Mode::Closest;
  bool soft = mode == Mode::ShadowSoft;
  // penumbraPad of traverse.glsl.
  auto padFor = [&](glm::vec3 bmin, glm::vec3 bmax) {
    if (!soft) return glm::vec3(0.0f);
    glm::vec3 c = 0.5f * (bmin + bmax);
    float tFar = glm::dot(c - ray.origin, ray.dir) + 0.5f * glm::length(bmax - bmin);
    float reach = tMax - rL;
    return glm::vec3(reach > 0.0f ? rL * std::clamp(tFar / reach, 0.0f, 1.0f) * 1.0001f : rL);
  };
  float tBest = tMax;
  float s = 1.0f;
  bool found = false;
  uint32_t stack[gpu::kBvh4StackSize];
  uint32_t sp = 0;
  uint32_t node = 0;
  for (;;) {
    const Node& n = nodes[node];
    float tn[4];
    bool hitC[4];
    gpu::GpuBvh4Child ch[4];
    for (int c = 0; c < W; ++c) {
      ch[c] = child(n, c);
      glm::vec3 pad = padFor(ch[c].lo, ch[c].hi);
      float tf;
      hitC[c] = ref::intersectAabb(ray, ch[c].lo - pad, ch[c].hi + pad, tMin, tBest, tn[c], tf);
    }
    for (int c = 0; c < W; ++c) {
      if (!(hitC[c] && ch[c].count > 0)) continue;
      uint32_t first = ch[c].index;
      uint32_t end = first + ch[c].count;
      for (uint32_t i = first; i < end; ++i) {
        const gpu::GpuPrim& p = prims[i];
        if (isSphere(p)) {
          if (soft) {
            s = std::min(s, ref::sphereShadowTerm(ray.origin, ray.dir, tMax, rL, p.p0, p.p1.x));
          } else {
            float t;
            if (ref::intersectSphere(ray.origin, ray.dir, p.p0, p.p1.x, tMin, tBest, t)) {
              if (shadow) return 0.0f;
              tBest = t;
              hit.t = t;
              hit.prim = i;
              hit.u = 0.0f;
              hit.v = 0.0f;
              found = true;
            }
          }
        } else {
          if (soft) {
            s = std::min(s, ref::triangleShadowTerm(ray, tMax, rL, p.p0, p.p1, p.p2));
          } else {
            float t;
            glm::vec2 uv;
            if (ref::intersectTriangle(ray, p.p0, p.p1, p.p2, tMin, tBest, t, uv)) {
              if (shadow) return 0.0f;
              tBest = t;
              hit.t = t;
              hit.prim = i;
              hit.u = uv.x;
              hit.v = uv.y;
              found = true;
            }
          }
        }
        if (s == 0.0f) return 0.0f;
      }
    }
    float key[4] = {3.4e38f, 3.4e38f, 3.4e38f, 3.4e38f};
    uint32_t idx[4] = {0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu};
    for (int c = 0; c < W; ++c) {
      bool inner = hitC[c] && ch[c].count == 0;
      key[c] = inner ? tn[c] : 3.4e38f;
      idx[c] = inner ? ch[c].index : 0xffffffffu;
    }
    sortPair(key[0], idx[0], key[1], idx[1]);
    sortPair(key[2], idx[2], key[3], idx[3]);
    sortPair(key[0], idx[0], key[2], idx[2]);
    sortPair(key[1], idx[1], key[3], idx[3]);
    sortPair(key[1], idx[1], key[2], idx[2]);
    for (int c = 3; c >= 1; --c) {
      stack[sp] = idx[c];
      sp += idx[c] != 0xffffffffu ? 1 : 0;
    }
    if (idx[0] != 0xffffffffu) {
      node = idx[0];
    } else if (sp == 0) {
      break;
    } else {
      node = stack[--sp];
    }
  }
  return shadow ? s : (found ? 1.0f : 0.0f);
}

template <class Node>
Hit closestHitOf(const std::vector<Node>& nodes, const std::vector<gpu::GpuPrim>& prims, const Ray& ray,
                 float tMin, float tMax) {
  Hit hit;
  hit.t = tMax;
  hit.hit =
      traverse(nodes, prims, ref::makeRay(ray.origin, ray.dir), tMin, tMax, Mode::Closest, 0.0f, hit) != 0.0f;
  return hit;
}

template <class Node>
float shadowQueryOf(const std::vector<Node>& nodes, const std::vector<gpu::GpuPrim>& prims, glm::vec3 origin,
                    glm::vec3 dir, float dist, float lightRadius, bool soft) {
  Hit unused;
  return traverse(nodes, prims, ref::makeRay(origin, dir), 0.0f, dist,
                  soft ? Mode::ShadowSoft : Mode::ShadowHard, std::max(lightRadius, 0.0f), unused);
}

}  // namespace

Hit closestHit(const std::vector<gpu::GpuBvhNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
               const Ray& ray, float tMin, float tMax) {
  return closestHitOf(nodes, prims, ray, tMin, tMax);
}

float shadowQuery(const std::vector<gpu::GpuBvhNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
                  glm::vec3 origin, glm::vec3 dir, float dist, float lightRadius, bool soft) {
  return shadowQueryOf(nodes, prims, origin, dir, dist, lightRadius, soft);
}

Hit closestHit(const std::vector<gpu::GpuBvh4Node>& nodes, const std::vector<gpu::GpuPrim>& prims,
               const Ray& ray, float tMin, float tMax) {
  return closestHitOf(nodes, prims, ray, tMin, tMax);
}

float shadowQuery(const std::vector<gpu::GpuBvh4Node>& nodes, const std::vector<gpu::GpuPrim>& prims,
                  glm::vec3 origin, glm::vec3 dir, float dist, float lightRadius, bool soft) {
  return shadowQueryOf(nodes, prims, origin, dir, dist, lightRadius, soft);
}

// The device's tree.
Hit closestHit(const Bvh& bvh, const Ray& ray, float tMin, float tMax) {
  return closestHit(bvh.nodes4, bvh.prims, ray, tMin, tMax);
}

float shadowQuery(const Bvh& bvh, glm::vec3 origin, glm::vec3 dir, float dist, float lightRadius, bool soft) {
  return shadowQuery(bvh.nodes4, bvh.prims, origin, dir, dist, lightRadius, soft);
}

Hit closestHitBruteForce(const std::vector<gpu::GpuPrim>& prims, const Ray& ray, float tMin, float tMax) {
  ref::RayInfo r = ref::makeRay(ray.origin, ray.dir);
  Hit hit;
  hit.t = tMax;
  for (uint32_t i = 0; i < prims.size(); ++i) {
    const gpu::GpuPrim& p = prims[i];
    float t;
    glm::vec2 uv(0.0f);
    bool h = isSphere(p) ? ref::intersectSphere(r.origin, r.dir, p.p0, p.p1.x, tMin, hit.t, t)
                         : ref::intersectTriangle(r, p.p0, p.p1, p.p2, tMin, hit.t, t, uv);
    if (r.valid && h) {
      hit.t = t;
      hit.prim = i;
      hit.u = uv.x;
      hit.v = uv.y;
      hit.hit = true;
    }
  }
  return hit;
}

float shadowQueryBruteForce(const std::vector<gpu::GpuPrim>& prims, glm::vec3 origin, glm::vec3 dir,
                            float dist, float lightRadius, bool soft) {
  ref::RayInfo r = ref::makeRay(origin, dir);
  if (!r.valid) return 1.0f;
  float s = 1.0f;
  float rL = std::max(lightRadius, 0.0f);
  for (const gpu::GpuPrim& p : prims) {
    float t;
    glm::vec2 uv;
    if (soft) {
      s = std::min(s, isSphere(p) ? ref::sphereShadowTerm(r.origin, r.dir, dist, rL, p.p0, p.p1.x)
                                  : ref::triangleShadowTerm(r, dist, rL, p.p0, p.p1, p.p2));
    } else if (isSphere(p) ? ref::intersectSphere(r.origin, r.dir, p.p0, p.p1.x, 0.0f, dist, t)
                           : ref::intersectTriangle(r, p.p0, p.p1, p.p2, 0.0f, dist, t, uv)) {
      s = 0.0f;
    }
  }
  return s;
}

}  // namespace whitted::bvh
