// Two-level trees (gpu_types.h, kFeatureInstances): a bottom-level tree per instanced mesh in
// its own space and one over the world's own geometry, a top level over the instances' world
// boxes, and the arrays the device reads: top-level nodes, instance records, then every bottom
// tree relocated to its place (node indices, leaf primitive ranges, shading records).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "bvh/bvh.h"

namespace whitted::bvh {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The box of a tree's root (empty for an empty tree).
void treeBounds(const Bvh& t, glm::vec3& lo, glm::vec3& hi) {
  lo = glm::vec3(INFINITY);
  hi = glm::vec3(-INFINITY);
  if (t.nodes.empty()) return;
  const gpu::GpuBvhNode& r = t.nodes[0];
  if (r.aMin.x <= r.aMax.x) lo = glm::min(lo, r.aMin), hi = glm::max(hi, r.aMax);
  if (r.bMin.x <= r.bMax.x) lo = glm::min(lo, r.bMin), hi = glm::max(hi, r.bMax);
}

// The world box of a box under an affine map: its eight corners mapped.
void mapBox(const glm::dmat4& m, glm::vec3 lo, glm::vec3 hi, glm::vec3& outLo, glm::vec3& outHi) {
  outLo = glm::vec3(INFINITY);
  outHi = glm::vec3(-INFINITY);
  for (int c = 0; c < 8; ++c) {
    glm::dvec3 p(c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z);
    glm::vec3 w(m * glm::dvec4(p, 1.0));
    outLo = glm::min(outLo, w);
    outHi = glm::max(outHi, w);
  }
}

// The rows of the 3x4 part of an affine map (GpuInstance: p'[k] = dot(row[k].xyz, p) + row[k].w).
void rowsOf(const glm::dmat4& m, glm::vec4& r0, glm::vec4& r1, glm::vec4& r2) {
  glm::vec4* rows[3] = {&r0, &r1, &r2};
  for (int k = 0; k < 3; ++k)
    *rows[k] = glm::vec4(float(m[0][k]), float(m[1][k]), float(m[2][k]), float(m[3][k]));
}

// Writes shading records to dst with their GpuTriExtra indices moved by `base`: a record is
// followed by its two GpuTriExtra halves when its w names one (primsFromScene).
void relocateShading(const std::vector<gpu::GpuTriShading>& src, uint32_t base, gpu::GpuTriShading* dst) {
  for (size_t i = 0; i < src.size();) {
    gpu::GpuTriShading s = src[i];
    uint32_t extra;
    std::memcpy(&extra, &s.v1u2v2.w, 4);
    size_t records = 1;
    if (extra != 0xffffffffu) {
      extra += base;
      std::memcpy(&s.v1u2v2.w, &extra, 4);
      records = 3;
    }
    dst[i] = s;
    for (size_t k = 1; k < records && i + k < src.size(); ++k) dst[i + k] = src[i + k];
    i += records;
  }
}

// Appends a bottom tree to the arrays: nodes relocated by nodeBase (interior children) and by
// the primitive base (leaf ranges), primitives with their shading records moved by the shading
// base and `original` by the unique base, shading records with their GpuTriExtra indices moved.
void appendTree(const Bvh& t, Bvh& out, uint32_t uniqueBase) {
  uint32_t nodeBase = static_cast<uint32_t>(out.wide.size());
  uint32_t primBase = static_cast<uint32_t>(out.prims.size());
  uint32_t shadingBase = static_cast<uint32_t>(out.shading.size());
  for (gpu::GpuWideNode n : t.wide) {
    for (int k = 0; k < 4; ++k) {
      uint32_t c = n.child[k];
      if (c & gpu::kWideLeaf) c = gpu::kWideLeaf | ((c & gpu::kWideFirstMask) + primBase);
      else c += nodeBase;  // (bottom trees hold no instances; their primitives stay below 2^30)
      n.child[k] = c;
    }
    out.wide.push_back(n);
  }
  for (gpu::GpuPrim p : t.prims) {
    if (((p.kindMaterial >> 24) & gpu::kPrimKindMask) != gpu::kPrimSphere && p.id != 0xffffffffu)
      p.id += shadingBase;
    p.original += uniqueBase;
    out.prims.push_back(p);
  }
  size_t shadingAt = out.shading.size();
  out.shading.resize(shadingAt + t.shading.size());
  relocateShading(t.shading, shadingBase, out.shading.data() + shadingAt);
  if (t.objects.size() == t.prims.size())
    out.objects.insert(out.objects.end(), t.objects.begin(), t.objects.end());
  else out.objects.insert(out.objects.end(), t.prims.size(), 0xffffffffu);
}

// The tree of one mesh in its own space, its primitives' objects unused (the instance's).
Bvh meshTree(const Scene& scene, const Mesh& mesh, const BvhBuildOptions& o) {
  std::vector<gpu::GpuTriShading> shading;
  std::vector<gpu::GpuPrim> prims;
  uint32_t dropped = appendMeshPrims(scene, mesh, 0xffffffffu, prims, &shading, nullptr);
  Bvh t = buildBvh(std::move(prims), o);
  t.shading = std::move(shading);
  t.stats.droppedTriangles = dropped;
  return t;
}

// Whether two arrays hold the same bytes (empty ones included: memcmp must not see their null data).
template <class T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

constexpr uint32_t kWorld = 0xffffffffu;  // the item of the world's own geometry

// The world box of an item: its tree's box under its map.
void itemBox(const Scene& scene, const BottomLevelCache& cache, uint32_t item, glm::vec3& lo, glm::vec3& hi) {
  if (item == kWorld) {
    lo = cache.worldLo;
    hi = cache.worldHi;
    return;
  }
  glm::vec3 a, b;
  treeBounds(cache.meshes[scene.instances[item].mesh], a, b);
  lo = glm::vec3(INFINITY);
  hi = glm::vec3(-INFINITY);
  if (!(a.x <= b.x)) return;  // an empty mesh: no box
  mapBox(glm::dmat4(scene.instances[item].toWorld), a, b, lo, hi);
  // A finite map may still carry a finite mesh past the float range (the builder bins centroids).
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(lo[k]) || !std::isfinite(hi[k]))
      throw std::length_error("instance " + std::to_string(item) + ": placed beyond the float range");
}

// The record of instance `item` (its root filled in by the caller).
gpu::GpuInstance recordOf(const Scene& scene, uint32_t item) {
  gpu::GpuInstance r{};
  glm::dmat4 m(scene.instances[item].toWorld);
  rowsOf(glm::inverse(m), r.toObject0, r.toObject1, r.toObject2);
  rowsOf(m, r.toWorld0, r.toWorld1, r.toWorld2);
  uint32_t objectBase = static_cast<uint32_t>(scene.meshes.size() + scene.spheres.size());
  r.info = glm::uvec4(0u, objectBase + item, scene.instanceMeshes[scene.instances[item].mesh].material, 0u);
  return r;
}

// A top-level child: the one instance whose record is node `record`.
uint32_t instanceChild(uint32_t record) { return gpu::kWideLeaf | gpu::kWideInstance | record; }
bool isInstanceChild(uint32_t c) {
  return (c & (gpu::kWideLeaf | gpu::kWideInstance)) == (gpu::kWideLeaf | gpu::kWideInstance);
}

// The area of a box (0 for an empty one).
double boxArea(glm::vec3 a, glm::vec3 b) {
  glm::dvec3 e = glm::max(glm::dvec3(b) - glm::dvec3(a), glm::dvec3(0.0));
  return 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
}

// Sets the boxes of the top level's nodes [0, topNodes) from the records' items, children
// before parents (a child's index is above its parent's: depth-first numbering), and returns
// the level's cost: the area of all its boxes over the area of the items' own boxes. That
// does not depend on the shape of the tree (a root grown by one far instance is not cheaper),
// and grows as a refitted tree's nodes come to hold items that have moved apart.
double refitTop(const Scene& scene, const BottomLevelCache& cache, Bvh& tree) {
  uint32_t topNodes = tree.instanceBase;
  std::vector<glm::vec3> lo(topNodes), hi(topNodes);
  double area = 0.0, items = 0.0;
  for (uint32_t n = topNodes; n-- > 0;) {
    gpu::GpuWideNode& node = tree.wide[n];
    glm::vec3 nlo(INFINITY), nhi(-INFINITY);
    for (int k = 0; k < 4; ++k) {
      if (!(node.loX[k] <= node.hiX[k])) continue;  // empty: stays so
      uint32_t c = node.child[k];
      glm::vec3 a, b;
      // An instance, the world's tree (an interior child past the top level), or a node.
      bool leaf = isInstanceChild(c) || c >= topNodes;
      if (isInstanceChild(c))
        itemBox(scene, cache, cache.itemOfRecord[(c & gpu::kWideNodeMask) - topNodes], a, b);
      else if (c >= topNodes) itemBox(scene, cache, kWorld, a, b);
      else a = lo[c], b = hi[c];
      node.loX[k] = a.x, node.loY[k] = a.y, node.loZ[k] = a.z;
      node.hiX[k] = b.x, node.hiY[k] = b.y, node.hiZ[k] = b.z;
      nlo = glm::min(nlo, a);
      nhi = glm::max(nhi, b);
      area += boxArea(a, b);
      if (leaf) items += boxArea(a, b);
    }
    lo[n] = nlo;
    hi[n] = nhi;
  }
  return items > 0.0 ? area / items : 0.0;
}

// Writes every record's maps (the instances moved; their roots stay).
void rewriteRecords(const Scene& scene, const BottomLevelCache& cache, Bvh& tree) {
  for (uint32_t j = 0; j < tree.instances; ++j) {
    gpu::GpuInstance old, r = recordOf(scene, cache.itemOfRecord[j]);
    std::memcpy(&old, &tree.wide[tree.instanceBase + j], sizeof old);
    r.info.x = old.info.x;
    std::memcpy(&tree.wide[tree.instanceBase + j], &r, sizeof r);
  }
}

// The statistics of the arrays as they stand (after a build or a refit).
void arrayStats(Bvh& t) {
  t.stats.wideNodeCount = static_cast<uint32_t>(t.wide.size());
  t.stats.references = static_cast<uint32_t>(t.prims.size());
  t.stats.nodeBytes = t.wide.size() * sizeof(gpu::GpuWideNode);
  t.stats.primBytes = t.prims.size() * sizeof(gpu::GpuPrim);
}

void addTreeStats(const Bvh& t, BvhStats& s) {
  s.depth = std::max(s.depth, t.stats.depth);
  s.wideDepth = std::max(s.wideDepth, t.stats.wideDepth);
  s.leafCount += t.stats.leafCount;
  s.droppedTriangles += t.stats.droppedTriangles;
  s.spatialSplits += t.stats.spatialSplits;
  s.medianSplits += t.stats.medianSplits;
  s.bottomTrees += 1;
}

// Drops the world's tree from the end of the arrays and appends `world` there.
void replaceWorld(BottomLevelCache& cache, const Bvh& world, Bvh& tree) {
  tree.wide.resize(cache.worldNodeBase);
  tree.prims.resize(cache.worldPrimBase);
  tree.shading.resize(cache.worldShadingBase);
  tree.objects.resize(cache.worldPrimBase);
  if (!world.prims.empty()) appendTree(world, tree, cache.worldUniqueBase);
  treeBounds(world, cache.worldLo, cache.worldHi);
}

// The cost of the subtree of wide nodes [first, end) rooted at `first`: the area of all its
// boxes over its root's (grows as a refitted tree's nodes come to hold primitives that have
// moved apart).
double wideCost(const Bvh& tree, size_t first, size_t end) {
  double area = 0.0;
  glm::vec3 rootLo(INFINITY), rootHi(-INFINITY);
  for (size_t n = first; n < end; ++n)
    for (int k = 0; k < 4; ++k) {
      const gpu::GpuWideNode& node = tree.wide[n];
      if (!(node.loX[k] <= node.hiX[k])) continue;
      glm::vec3 a(node.loX[k], node.loY[k], node.loZ[k]), b(node.hiX[k], node.hiY[k], node.hiZ[k]);
      area += boxArea(a, b);
      if (n == first) rootLo = glm::min(rootLo, a), rootHi = glm::max(rootHi, b);
    }
  double root = boxArea(rootLo, rootHi);
  return root > 0.0 ? area / root : 0.0;
}

// Sets the boxes of the wide nodes [first, end) of `tree` from their leaves' primitives and
// their children's boxes, children before parents (a child's index is above its parent's);
// rootLo/rootHi get the root's box. Empty slots stay.
void refitBoxes(Bvh& tree, size_t first, size_t end, glm::vec3& rootLo, glm::vec3& rootHi) {
  std::vector<glm::vec3> lo(end - first), hi(end - first);
  for (size_t n = end; n-- > first;) {
    gpu::GpuWideNode& node = tree.wide[n];
    glm::vec3 nlo(INFINITY), nhi(-INFINITY);
    for (int k = 0; k < 4; ++k) {
      if (!(node.loX[k] <= node.hiX[k])) continue;
      uint32_t c = node.child[k];
      glm::vec3 a(INFINITY), b(-INFINITY);
      if (c & gpu::kWideLeaf) {
        for (size_t i = c & gpu::kWideFirstMask;; ++i) {
          glm::vec3 pa, pb;
          primBounds(tree.prims[i], pa, pb);
          a = glm::min(a, pa);
          b = glm::max(b, pb);
          if (tree.prims[i].kindMaterial & gpu::kPrimFlagLast) break;
        }
      } else {
        a = lo[c - first];
        b = hi[c - first];
      }
      node.loX[k] = a.x, node.loY[k] = a.y, node.loZ[k] = a.z;
      node.hiX[k] = b.x, node.hiY[k] = b.y, node.hiZ[k] = b.z;
      nlo = glm::min(nlo, a);
      nhi = glm::max(nhi, b);
    }
    lo[n - first] = nlo;
    hi[n - first] = nhi;
  }
  rootLo = lo.empty() ? glm::vec3(INFINITY) : lo[0];
  rootHi = hi.empty() ? glm::vec3(-INFINITY) : hi[0];
}

// Refits the world's tree where it lies in `tree` to `prims` and `shading` (primsFromScene's,
// in the order it was built from): the same primitives moved (a skin, morph targets, JSON
// motion), each leaf's primitives given their new corners and every world box recomputed.
// False, with nothing changed, where the tree cannot be refitted: another count of
// primitives or records, a primitive of another kind, material or record, or a tree with
// spatial splits (a primitive in several leaves).
bool refitWorld(BottomLevelCache& cache, const std::vector<gpu::GpuPrim>& prims,
                const std::vector<gpu::GpuTriShading>& shading, Bvh& tree) {
  const std::vector<gpu::GpuPrim>& was = cache.worldPrims;
  if (prims.empty() || prims.size() != was.size() || shading.size() != cache.worldShading.size() ||
      tree.prims.size() - cache.worldPrimBase != prims.size() || tree.wide.size() <= cache.worldNodeBase)
    return false;
  for (size_t i = 0; i < prims.size(); ++i)
    if (prims[i].kindMaterial != was[i].kindMaterial || prims[i].id != was[i].id) return false;
  for (size_t j = cache.worldPrimBase; j < tree.prims.size(); ++j) {
    gpu::GpuPrim& leaf = tree.prims[j];
    const gpu::GpuPrim& p = prims[leaf.original - cache.worldUniqueBase];
    leaf.p0 = p.p0;
    leaf.p1 = p.p1;
    leaf.p2 = p.p2;
  }
  relocateShading(shading, cache.worldShadingBase, tree.shading.data() + cache.worldShadingBase);
  refitBoxes(tree, cache.worldNodeBase, tree.wide.size(), cache.worldLo, cache.worldHi);
  cache.worldPrims = prims;
  cache.worldShading = shading;
  return true;
}

}  // namespace

Bvh buildTwoLevelBvh(const Scene& scene, const BvhBuildOptions& options) {
  return buildTwoLevelBvh(scene, options, nullptr);
}

Bvh buildTwoLevelBvh(const Scene& scene, const BvhBuildOptions& options, BottomLevelCache* cache) {
  BottomLevelCache local;
  Bvh out;
  updateTwoLevelBvh(scene, options, cache ? *cache : local, out);
  return out;
}

void updateTwoLevelBvh(const Scene& scene, const BvhBuildOptions& options, BottomLevelCache& cache,
                       Bvh& tree) {
  auto t0 = std::chrono::steady_clock::now();
  tree.stats.worldRefitMs = 0.0;
  BvhBuildOptions bottom = options;
  bottom.maxDepth = std::min<uint32_t>(options.maxDepth, gpu::kBottomMaxDepth);
  // One tree per instanced mesh, built once (kept in the cache where the meshes are the same).
  if (!cache.valid || cache.meshes.size() != scene.instanceMeshes.size()) {
    cache = BottomLevelCache();
    for (const Mesh& m : scene.instanceMeshes) cache.meshes.push_back(meshTree(scene, m, bottom));
    cache.valid = true;
  }
  for (size_t i = 0; i < scene.instances.size(); ++i)
    if (scene.instances[i].mesh >= cache.meshes.size())
      throw std::length_error("instance " + std::to_string(i) + ": no such mesh");
  // The world's own geometry, as buildSceneBvh makes it; its tree is kept while it does not move.
  std::vector<gpu::GpuTriShading> shading;
  uint32_t dropped = 0;
  std::vector<uint32_t> objectOf;
  std::vector<gpu::GpuPrim> worldPrims = primsFromScene(scene, &shading, &dropped, &objectOf);
  bool worldSame =
      cache.built && sameBytes(worldPrims, cache.worldPrims) && sameBytes(shading, cache.worldShading);
  // The world's tree over `prims` (as buildSceneBvh makes it: shading, objects, dropped count).
  auto buildWorld = [&](std::vector<gpu::GpuPrim> prims, std::vector<gpu::GpuTriShading> records) {
    Bvh w = buildBvh(std::move(prims), bottom);
    w.shading = std::move(records);
    w.objects.resize(w.prims.size());
    for (size_t i = 0; i < w.prims.size(); ++i) w.objects[i] = objectOf[w.prims[i].original];
    w.stats.droppedTriangles = dropped;
    return w;
  };
  Bvh world;
  // The same shape of instances (below) over a world whose primitives moved: its tree is
  // refitted where it lies unless its cost has grown past kRebuildGrowth times its build's.
  constexpr double kRebuildGrowth = 1.5;
  bool sameShape = cache.built && tree.instances == cache.itemOfRecord.size() &&
                   tree.instanceBase + tree.instances <= tree.wide.size() &&
                   scene.instances.size() == cache.meshOfInstance.size() &&
                   !worldPrims.empty() == cache.hadWorld;
  for (size_t i = 0; sameShape && i < scene.instances.size(); ++i)
    sameShape = scene.instances[i].mesh == cache.meshOfInstance[i];
  bool worldRefitted = false;
  if (sameShape && !worldSame && cache.hadWorld && options.refitWorld) {
    auto tWorld = std::chrono::steady_clock::now();
    // (One grown too costly is rebuilt below, and replaceWorld writes over it.)
    if (refitWorld(cache, worldPrims, shading, tree) &&
        wideCost(tree, cache.worldNodeBase, tree.wide.size()) <= kRebuildGrowth * cache.worldCost) {
      worldRefitted = true;
      tree.stats.worldRefitMs = msSince(tWorld);
    }
  }
  if (!worldSame && !worldRefitted && !worldPrims.empty()) {
    cache.worldPrims = worldPrims;
    cache.worldShading = shading;
    world = buildWorld(std::move(worldPrims), std::move(shading));
  } else if (!worldSame && !worldRefitted) {
    cache.worldPrims.clear();
    cache.worldShading.clear();
  }
  bool hasWorld = !cache.worldPrims.empty();
  // The same instances of the same meshes over a tree made with this cache: refit the top level
  // in place (records and boxes), unless its cost has grown past kRebuildGrowth times the
  // rebuilt level's; then rebuild it.
  if (sameShape) {
    auto tTop = std::chrono::steady_clock::now();
    if (!worldSame && !worldRefitted) {
      replaceWorld(cache, world, tree);
      cache.worldCost = wideCost(tree, cache.worldNodeBase, tree.wide.size());
    }
    rewriteRecords(scene, cache, tree);
    double cost = refitTop(scene, cache, tree);
    if (cost <= kRebuildGrowth * cache.topCost) {
      tree.changedNodes = worldSame ? size_t(tree.instanceBase) + tree.instances : SIZE_MAX;
      tree.changedPrims = !worldSame;
      cache.refits += 1;
      tree.stats.topBuildMs = msSince(tTop);
      tree.stats.topRefits = cache.refits;
      arrayStats(tree);
      tree.stats.buildMs = msSince(t0);
      return;
    }
    // Grown too costly: a new top level (below), over the world's tree as it now is.
  }
  if ((worldSame || worldRefitted) && hasWorld) {  // kept, but the arrays are made anew: build it again
    world = buildWorld(cache.worldPrims, cache.worldShading);
  }
  treeBounds(world, cache.worldLo, cache.worldHi);

  // The top level's items: every instance of a non-empty mesh, and the world.
  std::vector<uint32_t> items;  // into Scene::instances, or kWorld
  std::vector<gpu::GpuPrim> boxes;
  items.reserve(scene.instances.size() + 1);
  boxes.reserve(scene.instances.size() + 1);
  auto addItem = [&](uint32_t item) {
    glm::vec3 wlo, whi;
    itemBox(scene, cache, item, wlo, whi);
    if (!(wlo.x <= whi.x)) return;
    // A box as the triangle (lo, hi, lo), whose bounds are the box: without spatial splits the
    // builder reads nothing else of a primitive.
    gpu::GpuPrim p{};
    p.p0 = wlo;
    p.p1 = whi;
    p.p2 = wlo;
    p.kindMaterial = gpu::kPrimTriangle << 24;
    p.original = static_cast<uint32_t>(items.size());
    boxes.push_back(p);
    items.push_back(item);
  };
  if (hasWorld) addItem(kWorld);
  for (size_t i = 0; i < scene.instances.size(); ++i) addItem(static_cast<uint32_t>(i));
  size_t maxItems = size_t(1) << (gpu::kTopMaxDepth - 1);
  if (items.size() > maxItems)
    throw std::length_error(std::to_string(items.size()) + " instances, more than the top level holds (" +
                            std::to_string(maxItems) + ")");
  // What the next update compares to decide on a refit (sameShape).
  auto rememberShape = [&](bool withWorld) {
    cache.built = true;
    cache.hadWorld = withWorld;
    cache.meshOfInstance.clear();
    for (const MeshInstance& in : scene.instances) cache.meshOfInstance.push_back(in.mesh);
  };
  if (items.size() == 1 && items[0] == kWorld) {
    // The world alone (a scene without instances, or whose instanced meshes are empty): its
    // tree is the whole of the arrays, as a one-level scene's, with no top-level node to visit.
    tree = Bvh();
    appendTree(world, tree, 0);
    tree.nodes = world.nodes;
    tree.stats = world.stats;
    tree.stats.bottomTrees = 1;
    tree.twoLevel = true;
    cache.itemOfRecord.clear();
    cache.worldNodeBase = cache.worldPrimBase = cache.worldShadingBase = cache.worldUniqueBase = 0;
    rememberShape(true);
    cache.topCost = 0.0;
    cache.worldCost = wideCost(tree, 0, tree.wide.size());
    cache.refits = 0;
    arrayStats(tree);
    tree.stats.buildMs = msSince(t0);
    return;
  }
  auto tTop = std::chrono::steady_clock::now();
  BvhBuildOptions topOptions;
  topOptions.bins = options.bins;
  topOptions.maxLeafSize = 1;
  topOptions.maxDepth = gpu::kTopMaxDepth;
  topOptions.traversalCost = options.traversalCost;
  topOptions.intersectionCost = options.intersectionCost;
  Bvh top = buildBvh(std::move(boxes), topOptions);

  Bvh& out = tree;
  out = Bvh();
  uint32_t topNodes = static_cast<uint32_t>(top.wide.size());
  // One record per instance, in the top level's leaf order; the world's item has none.
  uint32_t records = static_cast<uint32_t>(top.prims.size()) - (hasWorld ? 1u : 0u);
  if (size_t(topNodes) + records > size_t(gpu::kWideNodeMask))
    throw std::length_error(std::to_string(records) + " instances, more than the node array addresses");
  out.stats = BvhStats();
  out.stats.nodeCount = static_cast<uint32_t>(top.nodes.size());
  out.nodes = std::move(top.nodes);
  std::vector<uint32_t> recordOfLeaf(top.prims.size(), kWorld);
  cache.itemOfRecord.clear();
  for (uint32_t j = 0; j < top.prims.size(); ++j) {
    uint32_t item = items[top.prims[j].original];
    if (item == kWorld) continue;
    recordOfLeaf[j] = topNodes + static_cast<uint32_t>(cache.itemOfRecord.size());
    cache.itemOfRecord.push_back(item);
  }
  // The world's leaf becomes the world tree's root (filled in once placed: kWorld for now).
  out.wide.reserve(topNodes + records);
  for (gpu::GpuWideNode n : top.wide) {
    for (int k = 0; k < 4; ++k)
      if ((n.child[k] & gpu::kWideLeaf) && n.loX[k] <= n.hiX[k]) {
        uint32_t record = recordOfLeaf[n.child[k] & gpu::kWideFirstMask];
        n.child[k] = record == kWorld ? kWorld : instanceChild(record);
      }
    out.wide.push_back(n);
  }
  out.wide.resize(size_t(topNodes) + records);
  for (uint32_t j = 0; j < records; ++j) {
    gpu::GpuInstance r = recordOf(scene, cache.itemOfRecord[j]);
    std::memcpy(&out.wide[topNodes + j], &r, sizeof r);
  }
  double topMs = msSince(tTop);
  // The bottom trees: each instanced mesh's that some instance draws, then the world's (last,
  // so that a world that moves is replaced in place: replaceWorld).
  uint32_t uniqueBase = 0;
  auto place = [&](const Bvh& t) {
    uint32_t root = static_cast<uint32_t>(out.wide.size());
    appendTree(t, out, uniqueBase);
    uniqueBase += static_cast<uint32_t>(t.prims.empty() ? 0 : uniquePrimitives(t).size());
    addTreeStats(t, out.stats);
    return root;
  };
  std::vector<uint32_t> rootOfMesh(cache.meshes.size(), 0xffffffffu);
  for (const MeshInstance& in : scene.instances)
    if (rootOfMesh[in.mesh] == 0xffffffffu && !cache.meshes[in.mesh].prims.empty())
      rootOfMesh[in.mesh] = place(cache.meshes[in.mesh]);
  cache.worldNodeBase = static_cast<uint32_t>(out.wide.size());
  cache.worldPrimBase = static_cast<uint32_t>(out.prims.size());
  cache.worldShadingBase = static_cast<uint32_t>(out.shading.size());
  cache.worldUniqueBase = uniqueBase;
  uint32_t worldRoot = hasWorld ? place(world) : 0u;
  cache.worldCost = hasWorld ? wideCost(out, worldRoot, out.wide.size()) : 0.0;
  for (uint32_t n = 0; n < topNodes; ++n)
    for (int k = 0; k < 4; ++k)
      if (out.wide[n].child[k] == kWorld) out.wide[n].child[k] = worldRoot;
  for (uint32_t j = 0; j < records; ++j) {
    gpu::GpuInstance r;
    std::memcpy(&r, &out.wide[topNodes + j], sizeof r);
    r.info.x = rootOfMesh[scene.instances[cache.itemOfRecord[j]].mesh];
    std::memcpy(&out.wide[topNodes + j], &r, sizeof r);
  }
  if (out.prims.size() > size_t(gpu::kWideNodeMask) + 1 || out.wide.size() > size_t(gpu::kWideNodeMask) + 1)
    throw std::length_error(std::to_string(out.prims.size()) +
                            " primitives, more than a two-level BVH addresses (" +
                            std::to_string(gpu::kWideNodeMask + 1) + ")");
  out.instances = records;
  out.instanceBase = topNodes;
  out.twoLevel = true;
  out.changedNodes = SIZE_MAX;
  out.changedPrims = true;
  rememberShape(hasWorld);
  cache.topCost = refitTop(scene, cache, out);  // the boxes as built; its cost
  cache.refits = 0;
  out.stats.instances = records;
  out.stats.depth += top.stats.depth;
  out.stats.wideDepth += top.stats.wideDepth;
  out.stats.leafCount += top.stats.leafCount;
  arrayStats(out);
  out.stats.sahCost = top.stats.sahCost;
  out.stats.topBuildMs = topMs;
  out.stats.buildMs = msSince(t0);
}

}  // namespace whitted::bvh
