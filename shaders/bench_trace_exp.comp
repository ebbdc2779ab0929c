#version 460
// `whitted bench --kernel exp`: the same job as bench_trace.comp (same ray list, same results)
// traced by an experimental copy of the traversal loop whose design choices are
// specialization constants, so that each choice can be measured against lib/traverse.glsl in
// one run (docs/bench/optimizations.md). Uses the intersection functions of lib/intersect.glsl
// unchanged, so results match the production kernel.
//   constant_id 0 kFeatures, 1 kBenchMode (0 closest, 1 shadow), 2-3 workgroup shape,
//   4 kOrdered: visit the nearer interior child first (else always child a first),
//   5 kEarlyExit: a shadow ray stops at its first hit (else it runs to the closest hit),
//   6 kStackSize: traversal stack entries (must exceed the tree depth - 1),
//   7 kSsbo: read nodes and primitives through storage-buffer bindings 2-3 instead of buffer
//     device addresses.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

#include "shared/gpu_types.h"
#include "lib/traverse.glsl"

layout(constant_id = 1) const uint kBenchMode = 0u;
layout(local_size_x_id = 2, local_size_y_id = 3) in;
layout(constant_id = 4) const bool kOrdered = true;
layout(constant_id = 5) const bool kEarlyExit = true;
layout(constant_id = 6) const uint kStackSize = kBvhStackSize;
layout(constant_id = 7) const bool kSsbo = false;

struct BenchRay {
  vec3 origin;
  float tMin;
  vec3 dir;
  float tMax;
};
layout(std430, binding = 0) readonly buffer BenchRays { BenchRay rays[]; };
layout(std430, binding = 1) writeonly buffer BenchHits { vec2 hits[]; };
layout(std430, binding = 2) readonly buffer BenchNodes { GpuBvhNode ssboNodes[]; };
layout(std430, binding = 3) readonly buffer BenchPrims { GpuPrim ssboPrims[]; };

layout(push_constant) uniform BenchPush {
  uvec2 nodes;
  uvec2 prims;
  uint count;
  uint rowWidth;
  uint pad0;
  uint pad1;
} push;

GpuBvhNode expLoadNode(NodeBuffer nb, uint i) {
  GpuBvhNode n;
  if (kSsbo) {
    n = ssboNodes[i];
  } else {
    n = nb.nodes[i];
  }
  return n;
}
GpuPrim expLoadPrim(PrimBuffer pb, uint i) {
  GpuPrim p;
  if (kSsbo) {
    p = ssboPrims[i];
  } else {
    p = pb.prims[i];
  }
  return p;
}

// Hard queries only (closest or any hit); returns whether something was hit in (tMin, tBest).
bool traverseExp(NodeBuffer nb, PrimBuffer pb, RayInfo ray, float tMin, inout float tBest,
                 bool shadow, out uint bestPrim) {
  bestPrim = 0xffffffffu;
  if (!ray.valid) return false;
  bool found = false;
  uint stack[kStackSize];
  uint sp = 0u;
  uint node = 0u;
  for (;;) {
    GpuBvhNode n = expLoadNode(nb, node);
    float an, af, bn, bf;
    bool hitA = intersectAabb(ray, n.aMin, n.aMax, tMin, tBest, an, af);
    bool hitB = intersectAabb(ray, n.bMin, n.bMax, tMin, tBest, bn, bf);
    for (uint c = 0u; c < 2u; ++c) {
      bool leafHit = c == 0u ? (hitA && n.aCount > 0u) : (hitB && n.bCount > 0u);
      if (!leafHit) continue;
      uint first = c == 0u ? n.aIndex : n.bIndex;
      uint end = first + (c == 0u ? n.aCount : n.bCount);
      for (uint i = first; i < end; ++i) {
        GpuPrim p = expLoadPrim(pb, i);
        bool sphere = (kFeatures & kFeatureSpheres) != 0u && (p.kindMaterial >> 24) == kPrimSphere;
        float t = 0.0;
        bool h = false;
        if (sphere) {
          h = intersectSphere(ray.origin, ray.dir, p.p0, p.p1.x, tMin, tBest, t);
        } else if ((kFeatures & kFeatureTriangles) != 0u) {
          vec2 uv;
          h = intersectTriangle(ray, p.p0, p.p1, p.p2, tMin, tBest, t, uv);
        }
        if (h) {
          if (shadow && kEarlyExit) return true;
          tBest = t;
          bestPrim = i;
          found = true;
        }
      }
    }
    bool innerA = hitA && n.aCount == 0u;
    bool innerB = hitB && n.bCount == 0u;
    if (innerA && innerB) {
      bool aFirst = !kOrdered || an <= bn;
      stack[sp++] = aFirst ? n.bIndex : n.aIndex;
      node = aFirst ? n.aIndex : n.bIndex;
    } else if (innerA) {
      node = n.aIndex;
    } else if (innerB) {
      node = n.bIndex;
    } else {
      if (sp == 0u) break;
      node = stack[--sp];
    }
  }
  return found;
}

void main() {
  uvec2 id = gl_GlobalInvocationID.xy;
  uint index = id.y * push.rowWidth + id.x;
  if (id.x >= push.rowWidth || index >= push.count) return;
  BenchRay r = rays[index];
  NodeBuffer nb = NodeBuffer(push.nodes);
  PrimBuffer pb = PrimBuffer(push.prims);
  bool shadow = kBenchMode != 0u;
  float tBest = r.tMax;
  uint prim;
  bool found = traverseExp(nb, pb, makeRay(r.origin, r.dir), shadow ? 0.0 : r.tMin, tBest, shadow,
                           prim);
  hits[index] = shadow ? vec2(found ? 0.0 : 1.0, 0.0) : vec2(tBest, uintBitsToFloat(prim));
}
