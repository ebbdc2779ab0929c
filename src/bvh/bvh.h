// The BVH: binned SAH build, flattening into the 64-byte two-child nodes of
// shaders/shared/gpu_types.h (GpuBvhNode contract), the collapse into the four-wide nodes the
// device traverses (GpuWideNode), statistics, and the CPU reference traversal over the very
// arrays the device reads (shaders/lib/traverse.glsl is the same loop).
//
// Flattened layout (the contract of gpu_types.h, made concrete): node 0 is the root; nodes are
// numbered depth-first, child a's subtree before child b's. A child with count > 0 is a leaf
// over prims [index, index + count); count == 0 is the interior node `index`. The unused child
// of a root that is itself a leaf (1 .. maxLeafSize primitives), and both children of the root
// of an empty tree, are empty: box min = +1e18, max = -1e18 (ref::kEmptyBox*), index 0,
// count 1; an inverted box is never entered, so the count is never read.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene.h"
#include "shared/gpu_types.h"

namespace whitted::bvh {

struct BvhBuildOptions {
  // Binned SAH (Wald 2007, "On fast Construction of SAH-based Bounding Volume Hierarchies"):
  // bins per axis, all three axes evaluated.
  int bins = 16;
  int maxLeafSize = 4;
  float traversalCost = 1.0f;     // SAH cost of visiting a node, relative to ...
  float intersectionCost = 1.0f;  // ... intersecting one primitive
  // Deepest leaf, counting the root's children as depth 1. At most gpu::kBvhMaxDepth: the
  // device's traversal stack is sized for it (gpu_types.h). Near the bound the builder
  // switches to median splits (each halves the count), so the bound holds for up to
  // maxLeafSize * 2^(maxDepth - 1) primitives (~2.8e14 with the defaults).
  uint32_t maxDepth = gpu::kBvhMaxDepth;
  // Spatial splits (Stich et al. 2009; build.cpp): the references they may add, as a fraction
  // of the primitive count (0: none, a plain object-split tree). A triangle split by a plane
  // is referenced from both sides, each reference the whole triangle under the box of its
  // part, so Bvh::prims then holds it more than once.
  float spatialSplitBudget = 0.0f;
  // Threads the build may use (0: one per core). The tree is the same for any number: which
  // subtrees are built as tasks depends on their size alone (build.cpp, kTaskRefs).
  int threads = 0;
  // Whether Bvh::nodes keeps the binary tree once the four-wide one is made from it (the
  // reference traversal and the two-level builder read it; the device does not).
  bool keepBinaryNodes = true;
  // Two-level trees (updateTwoLevelBvh): whether a world whose primitives moved may have its
  // tree refitted. false: rebuilt, as a fresh render of the pose builds it (a refitted tree
  // keeps its last build's leaf order, which decides exact ties between primitives).
  bool refitWorld = true;
};

struct BvhStats {
  uint32_t nodeCount = 0;
  uint32_t leafCount = 0;
  uint32_t depth = 0;               // deepest leaf (root's children: 1)
  uint32_t wideNodeCount = 0;       // four-wide nodes (Bvh::wide)
  uint32_t wideDepth = 0;           // deepest leaf of the four-wide tree
  std::vector<uint32_t> leafSizes;  // leafSizes[k]: number of leaves with k primitives
  double sahCost = 0.0;             // see sahCost()
  double buildMs = 0.0;
  uint64_t nodeBytes = 0;  // of the four-wide nodes, what the device holds
  uint64_t primBytes = 0;
  uint32_t droppedTriangles = 0;  // zero-area triangles left out (primsFromScene)
  uint32_t medianSplits = 0;      // splits that fell back to the median
  uint32_t spatialSplits = 0;     // nodes split by a plane (BvhBuildOptions::spatialSplitBudget)
  uint32_t references = 0;        // primitive references in the leaves (Bvh::prims)
  // Two-level trees (buildTwoLevelBvh): instances (the world's own included), bottom-level
  // trees (one per instanced mesh, and the world's), and the top level's share of buildMs.
  uint32_t instances = 0;
  uint32_t bottomTrees = 0;
  double topBuildMs = 0.0;    // or the refit's
  double worldRefitMs = 0.0;  // the world tree's refit (its primitives moved), 0 if none
  uint32_t topRefits = 0;     // refits of the top level since it was last built
};

struct Bvh {
  std::vector<gpu::GpuBvhNode> nodes;       // the binary tree (SAH, statistics)
  std::vector<gpu::GpuWideNode> wide;       // the same tree, four-wide: what the device traverses
  std::vector<gpu::GpuPrim> prims;          // leaf order
  std::vector<gpu::GpuTriShading> shading;  // indexed by GpuPrim::id of triangles
  // The object of each primitive (leaf order), filled by buildSceneBvh: mesh m is object m,
  // sphere k is object (meshes + k). Media are tracked by object (docs/MODEL.md, "Media").
  std::vector<uint32_t> objects;
  // A two-level tree (gpu_types.h, kFeatureInstances): the number of instance records in
  // `wide`. `nodes` then holds the top level's binary tree only.
  uint32_t instances = 0;
  uint32_t instanceBase = 0;  // the node index of the first record
  bool twoLevel = false;      // the layout of a two-level tree (with or without instances)
  // What the last updateTwoLevelBvh changed of the arrays it was given: the first
  // `changedNodes` of `wide` (the rest as they were), and whether prims, shading and objects
  // changed. A build changes everything; a refit of a still world only the top level and the
  // records, so that a pose uploads those alone (uploadGeometry).
  size_t changedNodes = SIZE_MAX;
  bool changedPrims = true;
  BvhStats stats;
};

// One GpuPrim per triangle and per sphere of the scene (triangles of every mesh first, then the
// spheres). Triangles: p0..p2, kindMaterial = kPrimTriangle << 24 | material, id = index into
// *shading (appended) or 0xffffffff when the mesh has neither normals nor uvs, original =
// running index over all primitives. Spheres: kPrimSphere, p0 = centre, p1.x = radius, id =
// sphere index. Triangles with non-finite vertices (validateScene refuses them) and exactly
// zero-area ones (the cross product of the edges, in double, is zero) are dropped and counted
// in *dropped: the watertight test cannot be relied on to miss them (collinear vertices stop
// being collinear once the ray shear rounds them), and they would only cost time.
// *objects (optional) receives the object of each primitive, in the returned order.
std::vector<gpu::GpuPrim> primsFromScene(const Scene& scene, std::vector<gpu::GpuTriShading>* shading,
                                         uint32_t* dropped = nullptr,
                                         std::vector<uint32_t>* objects = nullptr);

// Builds the tree over `prims` (any order; `original` is kept). Binned SAH over the centroid
// bounds, median split by index when all centroids coincide or no SAH split beats a leaf of an
// over-full node; leaves hold at most maxLeafSize primitives; depth <= maxDepth.
Bvh buildBvh(std::vector<gpu::GpuPrim> prims, const BvhBuildOptions& options = {});
// buildBvh over n primitives that primAt(i) makes where the build needs them (the references,
// the spatial splits' clipping, the leaf order's gather), instead of an array held through the
// build: 48 bytes a primitive less at a large scene's peak. primAt is called from several
// threads at once.
Bvh buildBvhMaking(size_t n, const std::function<gpu::GpuPrim(size_t)>& primAt,
                   const BvhBuildOptions& options);

// primsFromScene + buildBvh, with shading and droppedTriangles filled in; the primitives are
// made from the scene where the build needs them (buildBvhMaking), not held.
Bvh buildSceneBvh(const Scene& scene, const BvhBuildOptions& options = {});

// Appends the GpuPrims of one mesh (as primsFromScene does for each of Scene::meshes, with the
// scene's materials), its shading records to *shading and `object` to *objects per primitive.
// Returns the triangles dropped.
uint32_t appendMeshPrims(const Scene& scene, const Mesh& mesh, uint32_t object,
                         std::vector<gpu::GpuPrim>& prims, std::vector<gpu::GpuTriShading>* shading,
                         std::vector<uint32_t>* objects);

// The two-level tree of a scene with instances (Scene::instances; gpu_types.h,
// kFeatureInstances): a bottom-level tree per instanced mesh, in its own space, and one over
// the world's own geometry (Scene::meshes and spheres) under the identity; a top level over
// the instances' world boxes. Objects: world mesh m is m, sphere k is meshes + k, instance i
// is meshes + spheres + i. Throws std::length_error past the format's limits (primitives and
// records below 2^25, instances within the top level's depth).
Bvh buildTwoLevelBvh(const Scene& scene, const BvhBuildOptions& options = {});

// What a two-level build keeps across frames (an animated scene's poses): the bottom-level
// tree of every instanced mesh, built once, and the shape of the last tree made with it, which
// updateTwoLevelBvh refits in place while the same instances draw the same meshes.
struct BottomLevelCache {
  std::vector<Bvh> meshes;  // one per Scene::instanceMeshes, in its own space
  bool valid = false;
  // The last tree: the instance of each record (kNoInstance: the world's), what each instance
  // drew, the world's geometry and where its tree lies in the arrays (last), and the top
  // level's cost when it was last rebuilt (box areas over the root's).
  bool built = false;
  bool hadWorld = false;
  std::vector<uint32_t> itemOfRecord;
  std::vector<uint32_t> meshOfInstance;
  std::vector<gpu::GpuPrim> worldPrims;  // as primsFromScene makes them (before the build's order)
  std::vector<gpu::GpuTriShading> worldShading;
  glm::vec3 worldLo{0.0f}, worldHi{0.0f};
  uint32_t worldNodeBase = 0, worldPrimBase = 0, worldShadingBase = 0, worldUniqueBase = 0;
  double topCost = 0.0;
  double worldCost = 0.0;  // the world tree's box areas over its root's, as last built
  uint32_t refits = 0;
};
// Makes `tree` the two-level tree of the scene: where `tree` is the last one made with `cache`
// and the scene has the same instances of the same meshes, the top level is refitted in place
// (records and boxes; the world's tree rebuilt only if its geometry changed) unless its cost has
// grown past 1.5 times the cost it was built with; else the top level is built anew.
void updateTwoLevelBvh(const Scene& scene, const BvhBuildOptions& options, BottomLevelCache& cache,
                       Bvh& tree);
Bvh buildTwoLevelBvh(const Scene& scene, const BvhBuildOptions& options, BottomLevelCache* cache);

// The four-wide tree of a flattened binary tree (src/bvh/wide.cpp); *depth (optional) gets
// its deepest leaf. Throws std::length_error for a leaf beyond the node's encoding (primitives
// at 2^31 and above, nodes at 2^30: buildBvh's callers refuse such scenes first).
std::vector<gpu::GpuWideNode> collapseWide(const std::vector<gpu::GpuBvhNode>& binary,
                                           uint32_t* depth = nullptr);

// A sphere's GpuSphere texel for a kFeatureCompactSpheres scene (gpu_types.h): its centre, and
// its radius negated where it ends a leaf.
inline gpu::GpuSphere compactSphere(const gpu::GpuPrim& p) {
  return {p.p0, (p.kindMaterial & gpu::kPrimFlagLast) != 0u ? -p.p1.x : p.p1.x};
}

// The primitive range [first, end) of a leaf child reference of a GpuWideNode: from its first
// to the one flagged kPrimFlagLast (gpu_types.h). An unused child's (an inverted box) is never
// entered; its range is what the primitive at 0 begins.
inline glm::uvec2 wideLeafSpan(uint32_t child, const std::vector<gpu::GpuPrim>& prims) {
  uint32_t first = child & gpu::kWideFirstMask, end = first;
  while (end < prims.size() && (prims[end].kindMaterial & gpu::kPrimFlagLast) == 0u) ++end;
  return glm::uvec2(first, std::min<size_t>(end + 1, prims.size()));
}
inline bool isSpherePrim(const gpu::GpuPrim& p) {
  return ((p.kindMaterial >> 24) & gpu::kPrimKindMask) == gpu::kPrimSphere;
}

// The leaf-order index (into Bvh::prims) of every primitive's first reference, ascending: each
// primitive once, where a spatially split tree references some from several leaves.
std::vector<uint32_t> firstReferences(const Bvh& bvh);
// The primitives of firstReferences, in order of `original`.
std::vector<gpu::GpuPrim> uniquePrimitives(const Bvh& bvh);

// SAH cost of a flattened tree: sum over interior nodes of area/rootArea * traversalCost plus
// sum over leaves of area/rootArea * count * intersectionCost (root area: union of the root's
// child boxes; the root node counts 1 * traversalCost).
double sahCost(const Bvh& bvh, const BvhBuildOptions& options = {});

// Bounds of one primitive (a sphere's box is centre +- radius).
void primBounds(const gpu::GpuPrim& p, glm::vec3& lo, glm::vec3& hi);

// ---- CPU reference traversal (the loop of shaders/lib/traverse.glsl).
struct Ray {
  glm::vec3 origin{0.0f};
  glm::vec3 dir{0.0f, 0.0f, 1.0f};
};

struct Hit {
  float t = 0.0f;
  uint32_t prim = 0xffffffffu;  // index into Bvh::prims (leaf order)
  float u = 0.0f;
  float v = 0.0f;
  uint32_t inst = gpu::kNoInstance;  // the instance record of a two-level tree's hit
  bool hit = false;
  // The query's work: interior nodes visited, primitives tested, instances entered (a figure
  // of the tree's quality that no load on the machine changes; bench reports it).
  uint32_t nodeVisits = 0;
  uint32_t primTests = 0;
  uint32_t instanceEntries = 0;
};

// Nearest hit in (tMin, tMax); on a miss hit = false, t = tMax, prim = 0xffffffff.
Hit closestHit(const Bvh& bvh, const Ray& ray, float tMin, float tMax);
// Shadow term towards a light at `dist` along unit `dir` (traceShadow of traverse.glsl):
// hard: 0 if anything is hit in (0, dist), else 1; soft: min over occluders of the docs/MODEL.md
// terms, nodes enlarged by lightRadius.
float shadowQuery(const Bvh& bvh, glm::vec3 origin, glm::vec3 dir, float dist, float lightRadius, bool soft);
// The same queries over the arrays only (what the device gets); twoLevel: the arrays of a
// two-level tree.
Hit closestHit(const std::vector<gpu::GpuWideNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
               const Ray& ray, float tMin, float tMax, bool twoLevel = false);
float shadowQuery(const std::vector<gpu::GpuWideNode>& nodes, const std::vector<gpu::GpuPrim>& prims,
                  glm::vec3 origin, glm::vec3 dir, float dist, float lightRadius, bool soft,
                  bool twoLevel = false);

// Brute force over every primitive, for tests (the same intersection functions; ties between
// equal t go to the lower index here, so compare t, not prim, where ties are possible).
Hit closestHitBruteForce(const std::vector<gpu::GpuPrim>& prims, const Ray& ray, float tMin, float tMax);
float shadowQueryBruteForce(const std::vector<gpu::GpuPrim>& prims, glm::vec3 origin, glm::vec3 dir,
                            float dist, float lightRadius, bool soft);

}  // namespace whitted::bvh
