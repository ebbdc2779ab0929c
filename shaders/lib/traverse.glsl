// BVH traversal: closest hit and shadow queries over the four-wide BVH of
// shaders/shared/gpu_types.h (GpuWideNode contract) and the leaf-ordered GpuPrim array, both
// reached through texel buffers or buffer references. The CPU reference is src/bvh/traverse.cpp
// (the same loop over the same arrays); tests/shader/test_geom_traverse.cpp compares the two.
//
// The including shader enables GL_EXT_buffer_reference and GL_EXT_buffer_reference_uvec2.
// Specialization constant 0 is the scene's feature mask (kFeature*): a scene without spheres
// compiles no sphere code, one without triangles no triangle code.
//
// One stack-based loop serves all queries. A node visit tests its four boxes as vector
// operations (the boxes are stored by plane) and sorts the children hit by entry distance; a
// leaf's primitives are tested one per iteration. Every iteration does at most one node visit
// and one primitive test (see the loop for why that matters on lavapipe). A visit pushes at
// most 3 children, so the stack holds at most 3 entries per level, within kBvhStackSize for
// trees of depth kBvhMaxDepth / 2 (gpu_types.h; the builder keeps to it).
#ifndef WHITTED_TRAVERSE_GLSL
#define WHITTED_TRAVERSE_GLSL

#include "shared/gpu_types.h"
#include "lib/intersect.glsl"

// (A shader unit test may compile other defaults: WHITTED_DEFAULT_FEATURES.)
#ifndef WHITTED_DEFAULT_FEATURES
#define WHITTED_DEFAULT_FEATURES kFeatureAll
#endif
layout(constant_id = 0) const uint kFeatures = WHITTED_DEFAULT_FEATURES;

layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer NodeBuffer {
  GpuWideNode nodes[];
};
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer PrimBuffer {
  GpuPrim prims[];
};
// The same array of a kFeatureCompactSpheres scene: one GpuSphere per primitive.
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer SphereBuffer {
  vec4 spheres[];
};

// Whether the primitives are GpuSphere texels (gpu_types.h, kFeatureCompactSpheres).
const bool kCompactSpheres = (kFeatures & kFeatureCompactSpheres) != 0u;

// The GpuPrim a compact sphere stands for: kind sphere, kPrimFlagLast from the radius's sign,
// the material left 0 (primMaterial reads it from the runs: the traversal never needs it).
GpuPrim compactSphere(vec4 s) {
  GpuPrim p;
  p.p0 = s.xyz;
  p.kindMaterial = (kPrimSphere << 24) | (s.w < 0.0 ? kPrimFlagLast : 0u);
  p.p1 = vec3(abs(s.w), 0.0, 0.0);
  p.id = 0u;
  p.p2 = vec3(0.0);
  p.original = 0u;
  return p;
}

// Where the traversal reads nodes and primitives. By default through the buffer references
// (any size). A kernel that defines WHITTED_SCENE_TEXEL_BINDING N before including this file
// also binds the scene arrays as read-only storage texel buffers N .. N + kSceneArrayCount - 1
// (gpu_types.h, kScene*; lib/scene_texels.glsl) and reads those while the specialization
// constant kSceneTexel (constant_id WHITTED_SCENE_TEXEL_CONSTANT_ID, default 3) is true: on
// lavapipe a per-lane texel load costs about a ninth of a storage-buffer load
// (../shared/docs/LAVAPIPE.md).
// The host sets it false when an array is larger than a texel view may address.
#ifdef WHITTED_SCENE_TEXEL_BINDING
#include "lib/scene_texels.glsl"
// (if/else rather than ?: : glslang emits an invalid OpSelect between two struct types.)
GpuWideNode loadNode(NodeBuffer nodes, uint i) {
  if (kSceneTexel) {
    int b = int(i) * 7;
    GpuWideNode n;
    n.loX = uintBitsToFloat(sceneFetch(texSceneNodes, b));
    n.loY = uintBitsToFloat(sceneFetch(texSceneNodes, b + 1));
    n.loZ = uintBitsToFloat(sceneFetch(texSceneNodes, b + 2));
    n.hiX = uintBitsToFloat(sceneFetch(texSceneNodes, b + 3));
    n.hiY = uintBitsToFloat(sceneFetch(texSceneNodes, b + 4));
    n.hiZ = uintBitsToFloat(sceneFetch(texSceneNodes, b + 5));
    n.child = sceneFetch(texSceneNodes, b + 6);
    return n;
  }
  return nodes.nodes[i];
}
GpuPrim loadPrim(PrimBuffer prims, uint i) {
  if (kCompactSpheres) {
    if (kSceneTexel) return compactSphere(uintBitsToFloat(sceneFetch(texScenePrims, int(i))));
    return compactSphere(SphereBuffer(uvec2(prims)).spheres[i]);
  }
  if (kSceneTexel) {
    int b = int(i) * 3;
    uvec4 t0 = sceneFetch(texScenePrims, b), t1 = sceneFetch(texScenePrims, b + 1);
    uvec4 t2 = sceneFetch(texScenePrims, b + 2);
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
GpuWideNode loadNode(NodeBuffer nodes, uint i) { return nodes.nodes[i]; }
GpuPrim loadPrim(PrimBuffer prims, uint i) {
  if (kCompactSpheres) return compactSphere(SphereBuffer(uvec2(prims)).spheres[i]);
  return prims.prims[i];
}
#endif

// Whether the tree has two levels (gpu_types.h, kFeatureInstances).
const bool kInstances = (kFeatures & kFeatureInstances) != 0u;

// The instance record at node slot i (GpuInstance, as the node's seven texels).
GpuInstance loadInstance(NodeBuffer nodes, uint i) {
  GpuWideNode n = loadNode(nodes, i);
  GpuInstance r;
  r.toObject0 = n.loX;
  r.toObject1 = n.loY;
  r.toObject2 = n.loZ;
  r.toWorld0 = n.hiX;
  r.toWorld1 = n.hiY;
  r.toWorld2 = n.hiZ;
  r.info = n.child;
  return r;
}

// A point and a direction through the rows of an affine map.
vec3 mapPoint(vec4 r0, vec4 r1, vec4 r2, vec3 p) {
  return vec3(dot(r0.xyz, p) + r0.w, dot(r1.xyz, p) + r1.w, dot(r2.xyz, p) + r2.w);
}
vec3 mapVector(vec4 r0, vec4 r1, vec4 r2, vec3 v) { return vec3(dot(r0.xyz, v), dot(r1.xyz, v), dot(r2.xyz, v)); }
// A normal of the object's space into world space: the transpose of the world-to-object rows
// (the inverse transpose of the object-to-world map), not normalised.
vec3 mapNormal(GpuInstance r, vec3 n) { return n.x * r.toObject0.xyz + n.y * r.toObject1.xyz + n.z * r.toObject2.xyz; }

// A closest hit: distance, primitive index in leaf order (prims[prim]), barycentrics (u, v)
// weighting p1 and p2 for triangles (0 for spheres), and the instance record it lies in
// (kNoInstance: the world's geometry, or a one-level tree). t is in world units.
struct HitInfo {
  float t;
  uint prim;
  float u;
  float v;
  uint inst;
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

// The soft-shadow enlargement of a box. An occluder inside the box darkens the ray only where
// the ray passes within the penumbra half-width b(t) = rL t / dL of it (docs/MODEL.md; t is where
// the width is taken: the sphere's centre, the triangle's plane crossing). A ray point within
// b(t) of the box has t <= tFar + b(t), tFar = the box centre's distance plus half its
// diagonal, so t <= tFar dL / (dL - rL) and b(t) <= rL tFar / (dL - rL): a pad of that much
// finds every such occluder. Near the shading point it is far below the light radius rL, the
// pad at the light.
// (Component k: child k of the node.)
vec4 penumbraPad4(RayInfo ray, GpuWideNode n, float rL, float dL) {
  vec4 ex = n.hiX - n.loX, ey = n.hiY - n.loY, ez = n.hiZ - n.loZ;
  vec4 cx = 0.5 * (n.loX + n.hiX), cy = 0.5 * (n.loY + n.hiY), cz = 0.5 * (n.loZ + n.hiZ);
  vec4 tFar = (cx - ray.origin.x) * ray.dir.x + (cy - ray.origin.y) * ray.dir.y + (cz - ray.origin.z) * ray.dir.z +
              0.5 * sqrt(ex * ex + ey * ey + ez * ez);
  float reach = dL - rL;
  return reach > 0.0 ? rL * clamp(tFar / reach, 0.0, 1.0) * 1.0001 : vec4(rL);
}

// The slab test of intersectAabb on the four boxes [lo - pad, hi + pad] of a node, operation
// for operation (so each component agrees with the one-box test and the CPU reference).
// Returns each box's entry distance, or kMissed() (+inf) where the ray misses it.
float kMissed() { return uintBitsToFloat(0x7f800000u); }
vec4 intersectBoxes4(RayInfo ray, GpuWideNode n, vec4 pad, float tMin, float tMax) {
  bvec3 pos = greaterThanEqual(ray.invDir, vec3(0.0));
  vec4 nearX = pos.x ? n.loX - pad : n.hiX + pad, farX = pos.x ? n.hiX + pad : n.loX - pad;
  vec4 nearY = pos.y ? n.loY - pad : n.hiY + pad, farY = pos.y ? n.hiY + pad : n.loY - pad;
  vec4 nearZ = pos.z ? n.loZ - pad : n.hiZ + pad, farZ = pos.z ? n.hiZ + pad : n.loZ - pad;
  precise vec4 tnx = (nearX - ray.origin.x) * ray.invDir.x - ray.slabBias.x;
  precise vec4 tny = (nearY - ray.origin.y) * ray.invDir.y - ray.slabBias.y;
  precise vec4 tnz = (nearZ - ray.origin.z) * ray.invDir.z - ray.slabBias.z;
  precise vec4 tfx = (farX - ray.origin.x) * ray.invDir.x + ray.slabBias.x;
  precise vec4 tfy = (farY - ray.origin.y) * ray.invDir.y + ray.slabBias.y;
  precise vec4 tfz = (farZ - ray.origin.z) * ray.invDir.z + ray.slabBias.z;
  vec4 tn = max(max(tnx, tny), max(tnz, vec4(tMin)));
  precise vec4 tf = min(min(tfx, tfy), tfz) * kSlabPad;
  tf = min(tf, vec4(tMax));
  return mix(vec4(kMissed()), tn, lessThanEqual(tn, tf));
}

// One comparator of the sorting network: the nearer of children i and j first.
void orderPair(inout float ti, inout float tj, inout uint ci, inout uint cj) {
  bool swap = tj < ti;
  float t = ti;
  uint c = ci;
  ti = swap ? tj : ti;
  tj = swap ? t : tj;
  ci = swap ? cj : ci;
  cj = swap ? c : cj;
}

const uint kNoNode = 0xffffffffu;
// The leaf slot: a leaf child without kWideLeaf, the primitive being tested (or, in a two-level
// tree, kWideInstance | the record of an instance to enter), or kNoLeaf, empty.
const uint kNoLeaf = 0xffffffffu;

// The traversal stack, one for every query of the invocation (queries do not nest): one
// array that the kernel's entry zero-fills once, where a local array per inlined call site was
// zero-filled once per site on lavapipe.
// Two-level trees also keep the world ray and limits there, above the stack (kWorldSave):
// in this array, which is indexed per lane and so lives in memory, they are no registers of the
// step loop, which they are not needed in (the step loop of a two-level tree spilled with them,
// 1.7-1.9x the time per sample of a still scene).
const uint kWorldSave = kBvhStackSize;
uint gBvhStack[kBvhStackSize + 9u];

// Visits interior node `index`: the children the ray enters (boxes enlarged by the soft
// shadow's pad; within [tMin, tBest]), nearest first. The nearest takes the slot of its kind
// (an interior child -> `node`, which the caller has emptied to kNoNode; a leaf or an instance
// -> the leaf slot `cur`, empty when a node is visited), the others are pushed, nearer above
// farther.
void visitNode(NodeBuffer nodes, RayInfo ray, uint index, bool soft, float rL, float tMin, float tMax, float tBest,
               inout uint node, inout uint cur, inout uint sp) {
  GpuWideNode n = loadNode(nodes, index);
  vec4 pad = soft ? penumbraPad4(ray, n, rL, tMax) : vec4(0.0);
  vec4 tn = intersectBoxes4(ray, n, pad, tMin, tBest);
  // The children hit, nearest first (the five comparators of a four-input sorting network;
  // equal distances keep the node's order).
  float t0 = tn.x, t1 = tn.y, t2 = tn.z, t3 = tn.w;
  uint c0 = n.child.x, c1 = n.child.y, c2 = n.child.z, c3 = n.child.w;
  orderPair(t0, t1, c0, c1);
  orderPair(t2, t3, c2, c3);
  orderPair(t0, t2, c0, c2);
  orderPair(t1, t3, c1, c3);
  orderPair(t1, t2, c1, c2);
  // The nearest child hit takes its slot; the other children hit are pushed, and refillSlot
  // takes the top into the other slot if it fits. Choosing a slot for each child, or pushing
  // only under a condition, measured 5-10 % slower on lavapipe, which runs every store of the
  // path one lane at a time: each push is a store at sp, kept only by the lanes that hit the
  // child (the misses sort last). A visit starts with sp + 3 <= kBvhStackSize (the bound above),
  // so the stores stay inside the stack.
  if (t0 < kMissed()) {
    if ((c0 & kWideLeaf) != 0u) cur = c0 & kWideFirstMask;
    else node = c0;
  }
  gBvhStack[sp] = c3;
  sp += t3 < kMissed() ? 1u : 0u;
  gBvhStack[sp] = c2;
  sp += t2 < kMissed() ? 1u : 0u;
  gBvhStack[sp] = c1;
  sp += t1 < kMissed() ? 1u : 0u;
}

// A crossing of an alpha-tested or blended triangle (kPrimFlagAlpha) whose transmittance the
// traversal has still to ask for (surfaceTransmittance).
struct AlphaCandidate {
  bool pending;
  uint prim;
  float t;
  vec2 uv;
};

// The instance the traversal is in (two-level trees): its record (kNoInstance outside, or the
// world's instance), and how many object-space units one unit of the world ray's length is.
uint gInstance = kNoInstance;
float gInstanceScale = 1.0;
float gInstanceInvScale = 1.0;  // 1 / gInstanceScale: world distances of the hits

// Records the hit of primitive i at distance t (in the current space), barycentrics uv.
void acceptHit(uint i, float t, vec2 uv, inout float tBest, inout HitInfo hit, inout bool found) {
  tBest = t;
  hit.t = kInstances ? t * gInstanceInvScale : t;
  hit.prim = i;
  hit.u = uv.x;
  hit.v = uv.y;
  hit.inst = kInstances ? gInstance : kNoInstance;
  found = true;
}

// Tests primitive i (leaf order) for the query `mode`. Closest: tBest shrinks to a nearer hit
// in (tMin, tBest), recorded in `hit`. Shadow: s falls by the primitive's occlusion. `last`:
// whether i ends its leaf (kPrimFlagLast). Returns true when a shadow query is decided (s = 0:
// an opaque occluder).
// Ties: a closest hit at exactly tBest replaces the one found when its primitive comes first in
// leaf order, so the closest hit is the least (t, primitive) whatever order the traversal
// visits the primitives in (a ray through an edge shared by two triangles hits both at one t).
bool testPrim(PrimBuffer prims, RayInfo ray, uint i, uint mode, float rL, float tMin, float tMax,
              inout float tBest, inout float s, inout HitInfo hit, inout bool found, inout AlphaCandidate ask,
              out bool last) {
  bool shadow = mode != kTraceClosest;
  bool soft = mode == kTraceShadowSoft;
  // The open interval (tMin, tLimit) holds tBest itself once a hit is found (the next float up).
  uint bits = floatBitsToUint(tBest);
  float tLimit = !shadow && found ? uintBitsToFloat(tBest > 0.0 ? bits + 1u : (tBest < 0.0 ? bits - 1u : 1u)) : tBest;
  GpuPrim p = loadPrim(prims, i);
  last = (p.kindMaterial & kPrimFlagLast) != 0u;
  bool sphere = (kFeatures & kFeatureSpheres) != 0u && ((p.kindMaterial >> 24) & kPrimKindMask) == kPrimSphere;
  if (sphere) {
    if (soft) {
      s = min(s, sphereShadowTerm(ray.origin, ray.dir, tMax, rL, p.p0, p.p1.x));
    } else {
      float t;
      if (intersectSphere(ray.origin, ray.dir, p.p0, p.p1.x, tMin, tLimit, t) && (t < tBest || i < hit.prim)) {
        if (shadow) s = 0.0;
        acceptHit(i, t, vec2(0.0), tBest, hit, found);
      }
    }
  } else if ((kFeatures & kFeatureTriangles) != 0u) {
    // A triangle the traversal must ask about (alpha, single-sided) gets the exact test in
    // every mode: soft shadows do not widen cut-outs.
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
      bool crossed = intersectTriangle(ray, p.p0, p.p1, p.p2, tMin, tLimit, t, uv) && (t < tBest || i < hit.prim);
#ifdef WHITTED_TRAVERSE_FILTER
      if (crossed && asked) {
        // Seen from behind by a closest-hit ray: not there. Shadow rays are blocked from
        // either side (light does not leak through a single-sided wall).
        if ((kFeatures & kFeatureSingleSided) != 0u && (p.kindMaterial & kPrimFlagSingleSided) != 0u && !shadow &&
            dot(cross(p.p1 - p.p0, p.p2 - p.p0), ray.dir) > 0.0)
          crossed = false;
        // An alpha-tested or blended triangle is decided outside the step loop (traverseBvh,
        // resolveCandidate): the crossing becomes the lane's candidate, and its loop ends.
        if ((kFeatures & kFeatureAlpha) != 0u && (p.kindMaterial & kPrimFlagAlpha) != 0u && crossed) {
          ask.pending = true;
          ask.prim = i;
          ask.t = t;
          ask.uv = uv;
          crossed = false;
        }
      }
#endif
      if (crossed) {
        if (shadow) s = 0.0;
        acceptHit(i, t, uv, tBest, hit, found);
      }
    }
  }
  return s == 0.0;
}

#ifdef WHITTED_TRAVERSE_FILTER
// Decides the pending candidate with its transmittance `pass` (surfaceTransmittance): a shadow
// query's s falls by it, a closest-hit query takes the crossing as its hit unless the surface
// lets the ray through (pass 1). Returns true when a shadow query is decided (s = 0).
bool resolveCandidate(PrimBuffer prims, bool shadow, inout AlphaCandidate ask, inout float tBest, inout float s,
                      inout HitInfo hit, inout bool found) {
  float pass = surfaceTransmittance(ask.prim, loadPrim(prims, ask.prim), ask.uv, shadow);
  if (shadow) s *= pass;
  else if (pass < 1.0) acceptHit(ask.prim, ask.t, ask.uv, tBest, hit, found);
  ask.pending = false;
  return s == 0.0;
}
#endif

// Takes the top of the stack into the empty slot it fits (interior -> node, leaf or instance ->
// cur). Entries at or below `stackFloor` stay: in a two-level tree the instance's kInstanceExit
// lies at stackFloor - 1, and leaving the instance pops it (traverseBvh); a one-level tree's
// floor is 0.
void refillSlot(inout uint node, inout uint cur, inout uint sp, uint stackFloor) {
  bool leafFree = cur == kNoLeaf;
  uint e = gBvhStack[max(sp, 1u) - 1u];  // loaded whatever the branch decides: measured faster
  if ((node == kNoNode || leafFree) && sp > stackFloor) {
    bool leaf = (e & kWideLeaf) != 0u;
    if (leaf && leafFree) {
      cur = e & kWideFirstMask;
      sp -= 1u;
    } else if (!leaf && node == kNoNode) {
      node = e;
      sp -= 1u;
    }
  }
}

// An instance in the leaf slot becomes the instance to enter: `enter` set, `record` its
// record, the slot emptied. Selects, no branch (see traverseBvh).
void takeInstance(inout bool enter, inout uint record, inout uint cur) {
  bool instance = (cur & (kWideLeaf | kWideInstance)) == kWideInstance;
  enter = enter || instance;
  record = instance ? cur & kWideNodeMask : record;
  cur = instance ? kNoLeaf : cur;
}

// Enters the instance whose record is node `record` (a top-level leaf): the slots (a top-level
// node still to visit, what remains of a leaf) and kInstanceExit are pushed, `node` becomes the
// root of the instance's tree, and origin and dir (the world ray's) the ray in the instance's
// space with a unit direction; returns the direction's length there (distances along it are
// the world's times that).
float enterInstance(NodeBuffer nodes, uint record, inout vec3 origin, inout vec3 dir, inout uint node, inout uint cur,
                    inout uint sp) {
  GpuInstance r = loadInstance(nodes, record);
  gBvhStack[sp] = node;
  sp += node != kNoNode ? 1u : 0u;
  gBvhStack[sp] = kWideLeaf | cur;  // what remains of the leaf slot
  sp += cur != kNoLeaf ? 1u : 0u;
  cur = kNoLeaf;
  gBvhStack[sp] = kInstanceExit;
  sp += 1u;
  node = r.info.x;
  vec3 d = mapVector(r.toObject0, r.toObject1, r.toObject2, dir);
  float len = length(d);
  origin = mapPoint(r.toObject0, r.toObject1, r.toObject2, origin);
  dir = d / len;
  return len;
}

// Runs the query `mode` on the ray. Closest: tBest shrinks to the nearest hit in
// (tMin, tBest) and `hit` records it. Hard shadow: returns 0 at the first hit in (tMin, tMax),
// else 1. Soft shadow: boxes enlarged by `pad` (the light radius, the largest penumbra
// half-width b = rL t / dL of docs/MODEL.md), s = min over occluders of their terms, 0 at once on
// an opaque hit. Returns s for shadow queries, 1 or 0 (found) for closest.
// `steps` grows by the loop iterations the query ran (each at most one node visit and one
// primitive test): the kernels charge them against the driver's loop budget
// (../shared/docs/LAVAPIPE.md).
float traverseBvh(NodeBuffer nodes, PrimBuffer prims, RayInfo ray, float tMin, float tMax,
                  uint mode, float rL, inout HitInfo hit, inout uint steps) {
  if (!ray.valid) return mode == kTraceClosest ? 0.0 : 1.0;
  bool shadow = mode != kTraceClosest;
  bool soft = mode == kTraceShadowSoft;
  float tBest = tMax;
  float s = 1.0;
  bool found = false;
  uint sp = 0u;
  // Two slots: the interior node to visit next (kNoNode: none) and the leaf being tested, one
  // primitive per iteration (cur, up to the one flagged kPrimFlagLast; kNoLeaf: none).
  uint node = 0u;
  uint cur = kNoLeaf;
  // The step loop, and every iteration does at most one node visit and one primitive test: a
  // driver that runs both sides of a branch (lavapipe) pays for both in every iteration
  // whatever the lanes need, where loops over the leaves inside the node loop would cost their
  // body at least once per node visit even when no lane was at a leaf. A node is visited when
  // no leaf is being tested, and the leaf it finds is tested from the same iteration on.
  // (Visiting the next node while a leaf is tested, both slots busy, measured no faster.)
  // The transmittance of an alpha-tested or blended triangle (a texture sample) is asked for
  // outside it, for the same reason: a lane that crosses one leaves the step loop with the
  // crossing as its candidate, the candidates are decided together, and those lanes go on
  // where they left off. The order of the tests is unchanged, so are the results; the sample's
  // code runs once per round instead of once per step. (Steps and rounds are both tested at the
  // bottom: lavapipe runs a loop's body once more, masked, after its last lane has left at the
  // top; ../shared/docs/LAVAPIPE.md.)
  AlphaCandidate ask;
  ask.pending = false;
  ask.prim = 0u;
  ask.t = 0.0;
  ask.uv = vec2(0.0);
  // Two-level trees (kInstances): a top-level child kWideInstance | record is an instance (the
  // world's own geometry is an ordinary subtree of the top level: no move, no round). Entering
  // an instance (enterInstance) and leaving it (both slots empty, kInstanceExit on top) are done
  // outside the step loop, as the alpha candidates are: a lane that must enter or leave ends
  // its step loop, the lanes do so together, and go on. In the loop only the tests remain; the
  // transform's code (a record of seven texels, the mapped ray, makeRay's divisions) runs once
  // per round, where in the loop lavapipe ran it, masked, in every step of every lane. tMin,
  // tMax, tBest and rL are in the instance's units inside it; the world ray and the world's
  // limits wait at kWorldSave. (Not while an alpha candidate waits: its hit is the instance's.)
  bool inside = false, enter = false;
  uint record = 0u;      // the instance to enter (enter)
  uint stackFloor = 0u;  // inside an instance: the stack height just above its kInstanceExit
  gInstance = kNoInstance;
  gInstanceScale = 1.0;
  gInstanceInvScale = 1.0;
  if (kInstances) {  // the world ray and limits, for every entry and exit of the query
    gBvhStack[kWorldSave] = floatBitsToUint(ray.origin.x);
    gBvhStack[kWorldSave + 1u] = floatBitsToUint(ray.origin.y);
    gBvhStack[kWorldSave + 2u] = floatBitsToUint(ray.origin.z);
    gBvhStack[kWorldSave + 3u] = floatBitsToUint(ray.dir.x);
    gBvhStack[kWorldSave + 4u] = floatBitsToUint(ray.dir.y);
    gBvhStack[kWorldSave + 5u] = floatBitsToUint(ray.dir.z);
    gBvhStack[kWorldSave + 6u] = floatBitsToUint(tMin);
    gBvhStack[kWorldSave + 7u] = floatBitsToUint(tMax);
    gBvhStack[kWorldSave + 8u] = floatBitsToUint(rL);
  }
  bool more = true;
  do {
    if (more && !enter) do {
      steps += 1u;
      if (node != kNoNode && cur == kNoLeaf) {
        uint visit = node;
        node = kNoNode;
        visitNode(nodes, ray, visit, soft, rL, tMin, tMax, tBest, node, cur, sp);
      }
      // An instance does not stay in the leaf slot: it is the instance to enter. (Selects, not
      // a branch around the test below: that branch cost a fifth of a still scene's time.)
      if (kInstances) takeInstance(enter, record, cur);
      if (cur != kNoLeaf) {
        bool last;
        if (testPrim(prims, ray, cur, mode, rL, tMin, tMax, tBest, s, hit, found, ask, last)) return 0.0;
        cur = last ? kNoLeaf : cur + 1u;
      }
      refillSlot(node, cur, sp, stackFloor);
      if (kInstances && !enter) takeInstance(enter, record, cur);  // (else it waits: pushed back)
      more = node != kNoNode || cur != kNoLeaf || enter;
    } while (more && !ask.pending && !enter);
#ifdef WHITTED_TRAVERSE_FILTER
    if ((kFeatures & kFeatureAlpha) != 0u && ask.pending) {
      steps += 1u;
      if (resolveCandidate(prims, shadow, ask, tBest, s, hit, found)) return 0.0;
    }
#endif
    // Entering an instance and leaving one share their code (lavapipe runs every line of it
    // for every lane): the world ray, mapped into the instance's space or as it is, made once.
    // Inside an instance the slots run empty with kInstanceExit on top (refillSlot leaves it):
    // the instance is done.
    bool leave = kInstances && inside && node == kNoNode && cur == kNoLeaf && sp == stackFloor;
    if (kInstances && (enter || leave)) {
      steps += 1u;
      vec3 origin = uintBitsToFloat(uvec3(gBvhStack[kWorldSave], gBvhStack[kWorldSave + 1u], gBvhStack[kWorldSave + 2u]));
      vec3 dir = uintBitsToFloat(uvec3(gBvhStack[kWorldSave + 3u], gBvhStack[kWorldSave + 4u], gBvhStack[kWorldSave + 5u]));
      float k = 1.0;
      if (enter) {
        k = enterInstance(nodes, record, origin, dir, node, cur, sp);
        tBest *= k;
        stackFloor = sp;
        gInstance = record;
      } else {
        sp -= 1u;
        tBest = found ? hit.t : uintBitsToFloat(gBvhStack[kWorldSave + 7u]);
        stackFloor = 0u;
        gInstance = kNoInstance;
      }
      ray = makeRay(origin, dir);
      tMin = uintBitsToFloat(gBvhStack[kWorldSave + 6u]) * k;
      tMax = uintBitsToFloat(gBvhStack[kWorldSave + 7u]) * k;
      rL = uintBitsToFloat(gBvhStack[kWorldSave + 8u]) * k;
      gInstanceScale = k;
      gInstanceInvScale = 1.0 / k;
      inside = enter;
      enter = false;
      if (leave) {
        refillSlot(node, cur, sp, stackFloor);
        more = node != kNoNode || cur != kNoLeaf;
        if (!more) break;
        takeInstance(enter, record, cur);  // the next instance, straight from the stack
      }
    }
  } while (more);
  return shadow ? s : (found ? 1.0 : 0.0);
}

// Closest hit in (tMin, tMax). On a miss hit.t = tMax, hit.prim = 0xffffffff.
bool traceClosest(NodeBuffer nodes, PrimBuffer prims, vec3 origin, vec3 dir, float tMin,
                  float tMax, out HitInfo hit) {
  hit.t = tMax;
  hit.prim = 0xffffffffu;
  hit.u = 0.0;
  hit.v = 0.0;
  hit.inst = kNoInstance;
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
  unused.inst = kNoInstance;
  uint mode = soft ? kTraceShadowSoft : kTraceShadowHard;
  uint steps = 0u;
  return traverseBvh(nodes, prims, makeRay(origin, dir), 0.0, dist, mode, max(lightRadius, 0.0),
                     unused, steps);
}

#endif
