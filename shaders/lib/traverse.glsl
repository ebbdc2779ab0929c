// BVH traversal: closest hit and shadow queries over the flattened two-box BVH of
// shaders/shared/gpu_types.h (GpuBvhNode contract) and the leaf-ordered GpuPrim array, both
// reached through buffer references. The CPU reference is src/bvh/traverse.cpp (the same loop
// over the same arrays); tests/shader/test_geom_traverse.cpp compares the two.
//
// The including shader enables GL_EXT_buffer_reference and GL_EXT_buffer_reference_uvec2.
// Specialization constant 0 is the scene's feature mask (kFeature*): a scene without spheres
// compiles no sphere code, one without triangles no triangle code.
//
// One loop serves all queries (stack-based, after Aila and Laine 2009, "Understanding the
// Efficiency of Ray Traversal on GPUs"): both child boxes of a node are tested, the nearer
// child hit is taken and the other pushed, leaf or not; a leaf's primitives are then tested one
// per iteration, so an iteration holds at most one node visit and one primitive test (see the
// loop for why that matters on lavapipe). At most one entry is pushed per level below the
// root, so the stack never holds more than the tree depth; the builder keeps the depth
// <= kBvhStackSize - 2 (BvhBuildOptions::maxDepth), so kBvhStackSize entries never overflow.
#ifndef WHITTED_TRAVERSE_GLSL
#define WHITTED_TRAVERSE_GLSL

#include "shared/gpu_types.h"
#include "lib/intersect.glsl"

layout(constant_id = 0) const uint kFeatures = kFeatureAll;

layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer NodeBuffer {
  GpuBvhNode nodes[];
};
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer PrimBuffer {
  GpuPrim prims[];
};

// Where the traversal reads nodes and primitives. By default through the buffer references
// (any size). A kernel that defines WHITTED_SCENE_TEXEL_BINDING N before including this file
// also binds the scene arrays as uniform texel buffers N .. N + kSceneArrayCount - 1
// (gpu_types.h, kScene*) and reads those while the specialization constant kSceneTexel
// (constant_id WHITTED_SCENE_TEXEL_CONSTANT_ID, default 3) is true: on lavapipe a per-lane
// texelFetch costs about a ninth of a storage-buffer load (../shared/docs/LAVAPIPE.md).
// The host sets it false when an array is larger than a texel view may address.
#ifdef WHITTED_SCENE_TEXEL_BINDING
#include "lib/scene_texels.glsl"
// (if/else rather than ?: : glslang emits an invalid OpSelect between two struct types.)
GpuBvhNode loadNode(NodeBuffer nodes, uint i) {
  if (kSceneTexel) {
    int b = int(i) * 4;
    uvec4 t0 = texelFetch(texSceneNodes, b), t1 = texelFetch(texSceneNodes, b + 1);
    uvec4 t2 = texelFetch(texSceneNodes, b + 2), t3 = texelFetch(texSceneNodes, b + 3);
    GpuBvhNode n;
    n.aMin = uintBitsToFloat(t0.xyz);
    n.aIndex = t0.w;
    n.aMax = uintBitsToFloat(t1.xyz);
    n.aCount = t1.w;
    n.bMin = uintBitsToFloat(t2.xyz);
    n.bIndex = t2.w;
    n.bMax = uintBitsToFloat(t3.xyz);
    n.bCount = t3.w;
    return n;
  }
  return nodes.nodes[i];
}
GpuPrim loadPrim(PrimBuffer prims, uint i) {
  if (kSceneTexel) {
    int b = int(i) * 3;
    uvec4 t0 = texelFetch(texScenePrims, b), t1 = texelFetch(texScenePrims, b + 1);
    uvec4 t2 = texelFetch(texScenePrims, b + 2);
    GpuPrim p;
    p.p0 = uintBitsToFloat(t0.xyz);
    p.kindMaterial = t0.w;
    p.p1 = uintBitsToFloat(t1.xyz);
    p.id = t1.w;
    p.p2 = uintBitsToFloat(t2.xyz);
    p.original = t2.w;
    return p;
  }
  return prims.prims[i];
}
#else
GpuBvhNode loadNode(NodeBuffer nodes, uint i) { return nodes.nodes[i]; }
GpuPrim loadPrim(PrimBuffer prims, uint i) { return prims.prims[i]; }
#endif

// A closest hit: distance, primitive index in leaf order (prims[prim]), barycentrics (u, v)
// weighting p1 and p2 for triangles (0 for spheres).
struct HitInfo {
  float t;
  uint prim;
  float u;
  float v;
};

// Kernels that shade glTF materials define WHITTED_TRAVERSE_FILTER and define this function
// (lib/whitted_shade.glsl): the transmittance of an alpha-tested or blended triangle where the
// ray crosses it. Single-sided triangles (kPrimFlagSingleSided) are culled from behind here,
// for closest-hit queries only.
#ifdef WHITTED_TRAVERSE_FILTER
float surfaceTransmittance(uint primIndex, GpuPrim p, vec2 bary, bool shadow);
#endif

const uint kTraceClosest = 0u;
const uint kTraceShadowHard = 1u;
const uint kTraceShadowSoft = 2u;

// Runs the query `mode` on the ray. Closest: tBest shrinks to the nearest hit in
// (tMin, tBest) and `hit` records it. Hard shadow: returns 0 at the first hit in (tMin, tMax),
// else 1. Soft shadow: boxes enlarged by `pad` (the light radius, the largest penumbra
// half-width b = rL t / dL of docs/MODEL.md), s = min over occluders of their terms, 0 at once on
// an opaque hit. Returns s for shadow queries, 1 or 0 (found) for closest.
// `steps` grows by the loop iterations the query ran (node visits plus primitive tests): the
// kernels charge them against the driver's loop budget (../shared/docs/LAVAPIPE.md).
// The soft-shadow enlargement of a box. An occluder inside the box darkens the ray only where
// the ray passes within the penumbra half-width b(t) = rL t / dL of it (docs/MODEL.md; t is where
// the width is taken: the sphere's centre, the triangle's plane crossing). A ray point within
// b(t) of the box has t <= tFar + b(t), tFar = the box centre's distance plus half its
// diagonal, so t <= tFar dL / (dL - rL) and b(t) <= rL tFar / (dL - rL): a pad of that much
// finds every such occluder. Near the shading point it is far below the light radius rL, the
// pad at the light.
float penumbraPad(RayInfo ray, vec3 bmin, vec3 bmax, float rL, float dL) {
  vec3 c = 0.5 * (bmin + bmax);
  float tFar = dot(c - ray.origin, ray.dir) + 0.5 * length(bmax - bmin);
  float reach = dL - rL;
  return reach > 0.0 ? rL * clamp(tFar / reach, 0.0, 1.0) * 1.0001 : rL;
}

// The leaf range [first, first + count) of child `side` (0 a, 1 b) of node `node`: two texels
// of the node record when the nodes are texels.
uvec2 leafRange(NodeBuffer nodes, uint node, uint side) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) {
    int b = int(node) * 4 + int(side) * 2;
    return uvec2(texelFetch(texSceneNodes, b).w, texelFetch(texSceneNodes, b + 1).w);
  }
#endif
  GpuBvhNode n = loadNode(nodes, node);
  return side == 0u ? uvec2(n.aIndex, n.aCount) : uvec2(n.bIndex, n.bCount);
}

// A stack entry is an interior node's index, or (bit 31 set) a leaf child waiting to be
// tested: (parent node << 1) | side, whose range leafRange reads again when it is popped.
const uint kStackLeaf = 0x80000000u;

float traverseBvh(NodeBuffer nodes, PrimBuffer prims, RayInfo ray, float tMin, float tMax,
                  uint mode, float rL, inout HitInfo hit, inout uint steps) {
  if (!ray.valid) return mode == kTraceClosest ? 0.0 : 1.0;
  bool shadow = mode != kTraceClosest;
  bool soft = mode == kTraceShadowSoft;
  float tBest = tMax;
  float s = 1.0;
  bool found = false;
  uint stack[kBvhStackSize];
  uint sp = 0u;
  uint node = 0u;
  // The leaf being tested, one primitive per iteration: [cur, end).
  uint cur = 0u, end = 0u;
  // One loop, and every iteration does at most one node visit and one primitive test: a
  // driver that runs both sides of a branch (lavapipe) pays one of each per iteration, where
  // loops over the leaves inside the node loop cost their body at least once per node visit
  // even when no lane was at a leaf. A lane visits a node when it has no leaf to test.
  for (;;) {
    steps += 1u;
    bool inLeaf = cur < end;
    bool pop = false;
    if (!inLeaf) {
      GpuBvhNode n = loadNode(nodes, node);
      float an, af, bn, bf;
      float padA = soft ? penumbraPad(ray, n.aMin, n.aMax, rL, tMax) : 0.0;
      float padB = soft ? penumbraPad(ray, n.bMin, n.bMax, rL, tMax) : 0.0;
      bool hitA = intersectAabb(ray, n.aMin - padA, n.aMax + padA, tMin, tBest, an, af);
      bool hitB = intersectAabb(ray, n.bMin - padB, n.bMax + padB, tMin, tBest, bn, bf);
      // The nearer child hit goes on now, the other waits on the stack (a leaf by reference).
      bool takeA = hitA && (!hitB || an <= bn);
      uint index = takeA ? n.aIndex : n.bIndex;
      uint count = takeA ? n.aCount : n.bCount;
      if (hitA && hitB) {
        uint otherCount = takeA ? n.bCount : n.aCount;
        uint otherIndex = takeA ? n.bIndex : n.aIndex;
        stack[sp++] = otherCount > 0u ? (kStackLeaf | (node << 1u) | (takeA ? 1u : 0u)) : otherIndex;
      }
      if (!(hitA || hitB)) {
        pop = true;
      } else if (count > 0u) {
        cur = index;
        end = index + count;
      } else {
        node = index;
      }
    } else {
      uint i = cur++;
      GpuPrim p = loadPrim(prims, i);
      bool sphere = (kFeatures & kFeatureSpheres) != 0u && (p.kindMaterial >> 24) == kPrimSphere;
      if (sphere) {
        if (soft) {
          s = min(s, sphereShadowTerm(ray.origin, ray.dir, tMax, rL, p.p0, p.p1.x));
        } else {
          float t;
          if (intersectSphere(ray.origin, ray.dir, p.p0, p.p1.x, tMin, tBest, t)) {
            if (shadow) return 0.0;
            tBest = t;
            hit.t = t;
            hit.prim = i;
            hit.u = 0.0;
            hit.v = 0.0;
            found = true;
          }
        }
      } else if ((kFeatures & kFeatureTriangles) != 0u) {
        // A triangle the traversal must ask about (alpha, single-sided) gets the exact test
        // in every mode: soft shadows do not widen cut-outs.
        bool asked = false;
#ifdef WHITTED_TRAVERSE_FILTER
        asked = ((kFeatures & (kFeatureAlpha | kFeatureSingleSided)) != 0u) &&
                (p.kindMaterial & (kPrimFlagAlpha | kPrimFlagSingleSided)) != 0u;
#endif
        if (soft && !asked) {
          s = min(s, triangleShadowTerm(ray, tMax, rL, p.p0, p.p1, p.p2));
        } else {
          float t;
          vec2 uv;
          bool crossed = intersectTriangle(ray, p.p0, p.p1, p.p2, tMin, tBest, t, uv);
          float pass = 0.0;  // the triangle's transmittance where the ray crosses it
#ifdef WHITTED_TRAVERSE_FILTER
          if (crossed && asked) {
            // Seen from behind by a closest-hit ray: not there. Shadow rays are blocked from
            // either side (light does not leak through a single-sided wall).
            if ((kFeatures & kFeatureSingleSided) != 0u && (p.kindMaterial & kPrimFlagSingleSided) != 0u &&
                !shadow && dot(cross(p.p1 - p.p0, p.p2 - p.p0), ray.dir) > 0.0)
              pass = 1.0;
            if ((kFeatures & kFeatureAlpha) != 0u && (p.kindMaterial & kPrimFlagAlpha) != 0u && pass < 1.0)
              pass = surfaceTransmittance(i, p, uv, shadow);
          }
#endif
          if (crossed && shadow && pass > 0.0) {
            s *= pass;  // a partly transparent occluder
            crossed = false;
          }
          if (crossed && pass >= 1.0) crossed = false;
          if (crossed) {
            if (shadow) return 0.0;
            tBest = t;
            hit.t = t;
            hit.prim = i;
            hit.u = uv.x;
            hit.v = uv.y;
            found = true;
          }
        }
      }
      if (s == 0.0) return 0.0;
      pop = cur >= end;
    }
    if (pop) {
      if (sp == 0u) break;
      uint e = stack[--sp];
      if (e >= kStackLeaf) {
        uvec2 range = leafRange(nodes, (e & ~kStackLeaf) >> 1u, e & 1u);
        cur = range.x;
        end = range.x + range.y;
      } else {
        node = e;
      }
    }
  }
  return shadow ? s : (found ? 1.0 : 0.0);
}

// Closest hit in (tMin, tMax). On a miss hit.t = tMax, hit.prim = 0xffffffff.
bool traceClosest(NodeBuffer nodes, PrimBuffer prims, vec3 origin, vec3 dir, float tMin,
                  float tMax, out HitInfo hit) {
  hit.t = tMax;
  hit.prim = 0xffffffffu;
  hit.u = 0.0;
  hit.v = 0.0;
  uint steps = 0u;
  return traverseBvh(nodes, prims, makeRay(origin, dir), tMin, tMax, kTraceClosest, 0.0, hit, steps) !=
         0.0;
}

// Shadow term towards a light at distance `dist` along the unit direction `dir` from an
// offset origin (offset.glsl). Hard (soft = false or lightRadius <= 0 makes no penumbra): 0 if
// anything is hit in (0, dist), else 1. Soft: docs/MODEL.md single-sample soft shadows, s in [0, 1].
float traceShadow(NodeBuffer nodes, PrimBuffer prims, vec3 origin, vec3 dir, float dist,
                  float lightRadius, bool soft) {
  HitInfo unused;
  unused.t = 0.0;
  unused.prim = 0u;
  unused.u = 0.0;
  unused.v = 0.0;
  uint mode = soft ? kTraceShadowSoft : kTraceShadowHard;
  uint steps = 0u;
  return traverseBvh(nodes, prims, makeRay(origin, dir), 0.0, dist, mode, max(lightRadius, 0.0),
                     unused, steps);
}

#endif
