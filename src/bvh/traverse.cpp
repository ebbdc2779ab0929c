// CPU reference traversal: the loop of shaders/lib/traverse.glsl, statement for statement, over
// the same flattened arrays, with the reference intersection functions of src/ref/geometry.cpp.
#include <algorithm>

#include "bvh/bvh.h"
#include "ref/geometry.h"

namespace whitted::bvh {

namespace {

enum class Mode { Closest, ShadowHard, ShadowSoft };

bool isSphere(const gpu::GpuPrim& p) { return (p.kindMaterial >> 24) == gpu::kPrimSphere; }

// See traverseBvh in traverse.glsl.
float traverse(const std::vector<gpu::GpuBvhNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
               const ref::RayInfo& ray, float tMin, float tMax, Mode mode, float rL, Hit& hit) {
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
  // A stack entry is an interior node, or (kStackLeaf) a leaf child (parent << 1 | side).
  constexpr uint32_t kStackLeaf = 0x80000000u;
  uint32_t stack[gpu::kBvhStackSize];
  uint32_t sp = 0;
  uint32_t node = 0;
  uint32_t cur = 0, end = 0;  // the leaf being tested, one primitive per iteration
  for (;;) {
    bool pop = false;
    if (cur >= end) {
      const gpu::GpuBvhNode& n = nodes[node];
      float an, af, bn, bf;
      glm::vec3 padA = padFor(n.aMin, n.aMax), padB = padFor(n.bMin, n.bMax);
      bool hitA = ref::intersectAabb(ray, n.aMin - padA, n.aMax + padA, tMin, tBest, an, af);
      bool hitB = ref::intersectAabb(ray, n.bMin - padB, n.bMax + padB, tMin, tBest, bn, bf);
      bool takeA = hitA && (!hitB || an <= bn);
      uint32_t index = takeA ? n.aIndex : n.bIndex;
      uint32_t count = takeA ? n.aCount : n.bCount;
      if (hitA && hitB) {
        uint32_t otherCount = takeA ? n.bCount : n.aCount;
        uint32_t otherIndex = takeA ? n.bIndex : n.aIndex;
        stack[sp++] = otherCount > 0 ? (kStackLeaf | (node << 1) | (takeA ? 1u : 0u)) : otherIndex;
      }
      if (!(hitA || hitB)) {
        pop = true;
      } else if (count > 0) {
        cur = index;
        end = index + count;
      } else {
        node = index;
      }
    } else {
      uint32_t i = cur++;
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
      pop = cur >= end;
    }
    if (pop) {
      if (sp == 0) break;
      uint32_t e = stack[--sp];
      if (e >= kStackLeaf) {
        const gpu::GpuBvhNode& parent = nodes[(e & ~kStackLeaf) >> 1];
        bool sideB = (e & 1u) != 0;
        cur = sideB ? parent.bIndex : parent.aIndex;
        end = cur + (sideB ? parent.bCount : parent.aCount);
      } else {
        node = e;
      }
    }
  }
  return shadow ? s : (found ? 1.0f : 0.0f);
}

}  // namespace

Hit closestHit(const std::vector<gpu::GpuBvhNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
               const Ray& ray, float tMin, float tMax) {
  Hit hit;
  hit.t = tMax;
  hit.hit =
      traverse(nodes, prims, ref::makeRay(ray.origin, ray.dir), tMin, tMax, Mode::Closest, 0.0f, hit) != 0.0f;
  return hit;
}

float shadowQuery(const std::vector<gpu::GpuBvhNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
                  glm::vec3 origin, glm::vec3 dir, float dist, float lightRadius, bool soft) {
  Hit unused;
  return traverse(nodes, prims, ref::makeRay(origin, dir), 0.0f, dist,
                  soft ? Mode::ShadowSoft : Mode::ShadowHard, std::max(lightRadius, 0.0f), unused);
}

Hit closestHit(const Bvh& bvh, const Ray& ray, float tMin, float tMax) {
  return closestHit(bvh.nodes, bvh.prims, ray, tMin, tMax);
}

float shadowQuery(const Bvh& bvh, glm::vec3 origin, glm::vec3 dir, float dist, float lightRadius, bool soft) {
  return shadowQuery(bvh.nodes, bvh.prims, origin, dir, dist, lightRadius, soft);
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
