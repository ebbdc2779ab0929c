// CPU reference traversal: the loop of shaders/lib/traverse.glsl, statement for statement, over
// the same flattened arrays, with the reference intersection functions of src/ref/geometry.cpp.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

#include "bvh/bvh.h"
#include "ref/geometry.h"

namespace whitted::bvh {

namespace {

enum class Mode { Closest, ShadowHard, ShadowSoft };

glm::vec3 mapPoint(const gpu::GpuInstance& r, glm::vec3 p) {
  return {glm::dot(glm::vec3(r.toObject0), p) + r.toObject0.w,
          glm::dot(glm::vec3(r.toObject1), p) + r.toObject1.w,
          glm::dot(glm::vec3(r.toObject2), p) + r.toObject2.w};
}
glm::vec3 mapVector(const gpu::GpuInstance& r, glm::vec3 v) {
  return {glm::dot(glm::vec3(r.toObject0), v), glm::dot(glm::vec3(r.toObject1), v),
          glm::dot(glm::vec3(r.toObject2), v)};
}

// See traverseBvh in traverse.glsl. twoLevel: the arrays of a two-level tree (gpu_types.h,
// kFeatureInstances), whose top-level leaves are instances entered with the ray in their space.
float traverse(const std::vector<gpu::GpuWideNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
               const ref::RayInfo& worldRay, float tMinW, float tMaxW, Mode mode, float rLW, Hit& hit,
               bool twoLevel) {
  if (!worldRay.valid || nodes.empty()) return mode == Mode::Closest ? 0.0f : 1.0f;
  ref::RayInfo ray = worldRay;
  float tMin = tMinW, tMax = tMaxW, rL = rLW;
  bool inside = false;
  uint32_t instance = gpu::kNoInstance;
  float scale = 1.0f;     // object-space units per world unit along the ray
  float invScale = 1.0f;  // 1 / scale, as the device has it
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
  constexpr uint32_t kNoNode = 0xffffffffu;
  constexpr float kMissed = std::numeric_limits<float>::infinity();
  float tBest = tMax;
  float s = 1.0f;
  bool found = false;
  uint32_t stack[gpu::kBvhStackSize];
  uint32_t sp = 0;
  uint32_t node = 0;
  // The leaf slot (leafSlotOf of traverse.glsl): the primitive being tested, one per iteration
  // up to the one flagged kPrimFlagLast, an instance to enter, or kNoLeaf.
  constexpr uint32_t kNoLeaf = 0xffffffffu;
  uint32_t cur = kNoLeaf;
  // Refill an empty slot from the top of the stack when the top fits it (never the marker).
  auto refill = [&] {
    bool leafFree = cur == kNoLeaf;
    if ((node == kNoNode || leafFree) && sp > 0 && !(twoLevel && stack[sp - 1] == gpu::kInstanceExit)) {
      uint32_t e = stack[sp - 1];
      bool leaf = (e & gpu::kWideLeaf) != 0;
      if (leaf && leafFree) {
        cur = e & gpu::kWideFirstMask;
        --sp;
      } else if (!leaf && node == kNoNode) {
        node = e;
        --sp;
      }
    }
  };
  bool enter = false;
  uint32_t record = 0;
  // An instance does not stay in the leaf slot: it is the instance to enter.
  auto takeInstance = [&] {
    if (!twoLevel || (cur & (gpu::kWideLeaf | gpu::kWideInstance)) != gpu::kWideInstance) return;
    enter = true;
    record = cur & gpu::kWideNodeMask;
    cur = kNoLeaf;
  };
  for (;;) {
    if (!enter) {  // one step (its closing brace is the refill's)
      if (node != kNoNode && cur == kNoLeaf) {
        ++hit.nodeVisits;
        const gpu::GpuWideNode& n = nodes[node];
        float tn[4];
        uint32_t child[4];
        for (int k = 0; k < 4; ++k) {
          glm::vec3 lo(n.loX[k], n.loY[k], n.loZ[k]), hi(n.hiX[k], n.hiY[k], n.hiZ[k]);
          glm::vec3 pad = padFor(lo, hi);
          float a, b;
          bool h = ref::intersectAabb(ray, lo - pad, hi + pad, tMin, tBest, a, b);
          tn[k] = h ? a : kMissed;
          child[k] = n.child[k];
        }
        // The children hit, nearest first (the five comparators of a four-input sorting network;
        // equal distances keep the node's order).
        auto order = [&](int i, int j) {
          if (tn[j] < tn[i]) {
            std::swap(tn[i], tn[j]);
            std::swap(child[i], child[j]);
          }
        };
        order(0, 1);
        order(2, 3);
        order(0, 2);
        order(1, 3);
        order(1, 2);
        // The nearest child hit takes its slot (both are free here); the others hit are pushed,
        // nearer above farther, and the refill below takes the top if it fits the other slot.
        node = kNoNode;
        if (tn[0] < kMissed) {
          if (child[0] & gpu::kWideLeaf) cur = child[0] & gpu::kWideFirstMask;
          else node = child[0];
        }
        // (The device has no such check: gpu_types.h's depth bound makes it unnecessary, and
        // this one makes the tests of deep trees prove it.)
        if (sp + 3 > gpu::kBvhStackSize) throw std::logic_error("BVH traversal stack overflow");
        for (int k = 3; k >= 1; --k)
          if (tn[k] < kMissed) stack[sp++] = child[k];
      }
      takeInstance();
      if (cur != kNoLeaf) {
        uint32_t i = cur;
        ++hit.primTests;
        const gpu::GpuPrim& p = prims.at(i);
        cur = (p.kindMaterial & gpu::kPrimFlagLast) != 0 ? kNoLeaf : cur + 1;
        // Ties: a hit at exactly tBest wins when its primitive comes first in leaf order (the
        // least (t, primitive), whatever the visiting order), as in lib/traverse.glsl.
        float tLimit =
            !shadow && found ? std::nextafter(tBest, std::numeric_limits<float>::infinity()) : tBest;
        if (isSpherePrim(p)) {
          if (soft) {
            s = std::min(s, ref::sphereShadowTerm(ray.origin, ray.dir, tMax, rL, p.p0, p.p1.x));
          } else {
            float t;
            if (ref::intersectSphere(ray.origin, ray.dir, p.p0, p.p1.x, tMin, tLimit, t) &&
                (t < tBest || i < hit.prim)) {
              if (shadow) return 0.0f;
              tBest = t;
              hit.t = t * invScale;
              hit.prim = i;
              hit.u = 0.0f;
              hit.v = 0.0f;
              hit.inst = instance;
              found = true;
            }
          }
        } else {
          if (soft) {
            s = std::min(s, ref::triangleShadowTerm(ray, tMax, rL, p.p0, p.p1, p.p2));
          } else {
            float t;
            glm::vec2 uv;
            if (ref::intersectTriangle(ray, p.p0, p.p1, p.p2, tMin, tLimit, t, uv) &&
                (t < tBest || i < hit.prim)) {
              if (shadow) return 0.0f;
              tBest = t;
              hit.t = t * invScale;
              hit.prim = i;
              hit.u = uv.x;
              hit.v = uv.y;
              hit.inst = instance;
              found = true;
            }
          }
        }
        if (s == 0.0f) return 0.0f;
      }
      refill();
      if (!enter) takeInstance();
    }
    if (enter) {
      // Enter the instance whose record is node `record` (enterInstance): the slots and the
      // marker are pushed, the ray is moved into its space.
      ++hit.instanceEntries;
      gpu::GpuInstance r;
      static_assert(sizeof r == sizeof(gpu::GpuWideNode));
      std::memcpy(&r, &nodes.at(record), sizeof r);
      if (sp + 3 > gpu::kBvhStackSize) throw std::logic_error("BVH traversal stack overflow");
      if (node != kNoNode) stack[sp++] = node;
      if (cur != kNoLeaf) stack[sp++] = gpu::kWideLeaf | cur;
      stack[sp++] = gpu::kInstanceExit;
      node = r.info.x;
      cur = kNoLeaf;
      inside = true;
      enter = false;
      glm::vec3 d = mapVector(r, worldRay.dir);
      scale = glm::length(d);
      invScale = 1.0f / scale;
      ray = ref::makeRay(mapPoint(r, worldRay.origin), d / scale);
      instance = record;
      tMin = tMinW * scale;
      tMax = tMaxW * scale;
      tBest *= scale;
      rL = rLW * scale;
    }
    // Leave the instance whose tree is done: back to the world ray and the world's units.
    if (inside && node == kNoNode && cur == kNoLeaf && sp > 0 && stack[sp - 1] == gpu::kInstanceExit) {
      --sp;
      inside = false;
      ray = worldRay;
      tMin = tMinW;
      tMax = tMaxW;
      rL = rLW;
      tBest = found ? hit.t : tMaxW;
      scale = 1.0f;
      invScale = 1.0f;
      instance = gpu::kNoInstance;
      refill();
      takeInstance();
    }
    if (node == kNoNode && cur == kNoLeaf && !inside && !enter) break;
  }
  return shadow ? s : (found ? 1.0f : 0.0f);
}

}  // namespace

Hit closestHit(const std::vector<gpu::GpuWideNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
               const Ray& ray, float tMin, float tMax, bool twoLevel) {
  Hit hit;
  hit.t = tMax;
  hit.hit = traverse(nodes, prims, ref::makeRay(ray.origin, ray.dir), tMin, tMax, Mode::Closest, 0.0f, hit,
                     twoLevel) != 0.0f;
  return hit;
}

float shadowQuery(const std::vector<gpu::GpuWideNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
                  glm::vec3 origin, glm::vec3 dir, float dist, float lightRadius, bool soft, bool twoLevel) {
  Hit unused;
  return traverse(nodes, prims, ref::makeRay(origin, dir), 0.0f, dist,
                  soft ? Mode::ShadowSoft : Mode::ShadowHard, std::max(lightRadius, 0.0f), unused, twoLevel);
}

Hit closestHit(const Bvh& bvh, const Ray& ray, float tMin, float tMax) {
  return closestHit(bvh.wide, bvh.prims, ray, tMin, tMax, bvh.twoLevel);
}

float shadowQuery(const Bvh& bvh, glm::vec3 origin, glm::vec3 dir, float dist, float lightRadius, bool soft) {
  return shadowQuery(bvh.wide, bvh.prims, origin, dir, dist, lightRadius, soft, bvh.twoLevel);
}

Hit closestHitBruteForce(const std::vector<gpu::GpuPrim>& prims, const Ray& ray, float tMin, float tMax) {
  ref::RayInfo r = ref::makeRay(ray.origin, ray.dir);
  Hit hit;
  hit.t = tMax;
  for (uint32_t i = 0; i < prims.size(); ++i) {
    const gpu::GpuPrim& p = prims[i];
    float t;
    glm::vec2 uv(0.0f);
    bool h = isSpherePrim(p) ? ref::intersectSphere(r.origin, r.dir, p.p0, p.p1.x, tMin, hit.t, t)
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
      s = std::min(s, isSpherePrim(p) ? ref::sphereShadowTerm(r.origin, r.dir, dist, rL, p.p0, p.p1.x)
                                      : ref::triangleShadowTerm(r, dist, rL, p.p0, p.p1, p.p2));
    } else if (isSpherePrim(p) ? ref::intersectSphere(r.origin, r.dir, p.p0, p.p1.x, 0.0f, dist, t)
                               : ref::intersectTriangle(r, p.p0, p.p1, p.p2, 0.0f, dist, t, uv)) {
      s = 0.0f;
    }
  }
  return s;
}

}  // namespace whitted::bvh
