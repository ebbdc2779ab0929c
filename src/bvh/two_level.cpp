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
      if (c & gpu::kWideLeaf) c = (c & ~gpu::kWideFirstMask) | ((c & gpu::kWideFirstMask) + primBase);
      else c += nodeBase;
      n.child[k] = c;
    }
    out.wide.push_back(n);
  }
  for (gpu::GpuPrim p : t.prims) {
    if ((p.kindMaterial >> 24) != gpu::kPrimSphere && p.id != 0xffffffffu) p.id += shadingBase;
    p.original += uniqueBase;
    out.prims.push_back(p);
  }
  // A record is followed by its two GpuTriExtra halves when its w names one (primsFromScene).
  for (size_t i = 0; i < t.shading.size();) {
    gpu::GpuTriShading s = t.shading[i];
    uint32_t extra;
    std::memcpy(&extra, &s.v1u2v2.w, 4);
    size_t records = 1;
    if (extra != 0xffffffffu) {
      extra += shadingBase;
      std::memcpy(&s.v1u2v2.w, &extra, 4);
      records = 3;
    }
    out.shading.push_back(s);
    for (size_t k = 1; k < records && i + k < t.shading.size(); ++k) out.shading.push_back(t.shading[i + k]);
    i += records;
  }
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

}  // namespace

Bvh buildTwoLevelBvh(const Scene& scene, const BvhBuildOptions& options) {
  return buildTwoLevelBvh(scene, options, nullptr);
}

Bvh buildTwoLevelBvh(const Scene& scene, const BvhBuildOptions& options, BottomLevelCache* cache) {
  auto t0 = std::chrono::steady_clock::now();
  BvhBuildOptions bottom = options;
  bottom.maxDepth = std::min<uint32_t>(options.maxDepth, gpu::kBottomMaxDepth);
  // The world's own geometry, as buildSceneBvh makes it.
  Bvh world = buildSceneBvh(scene, bottom);
  bool hasWorld = !world.prims.empty();
  // One tree per instanced mesh, built once (kept in the cache where the meshes are the same).
  BottomLevelCache local;
  BottomLevelCache& trees = cache ? *cache : local;
  if (!trees.valid || trees.meshes.size() != scene.instanceMeshes.size()) {
    trees.meshes.clear();
    for (const Mesh& m : scene.instanceMeshes) trees.meshes.push_back(meshTree(scene, m, bottom));
    trees.valid = true;
  }
  // The top level's items: every instance of a non-empty mesh, and the world.
  struct Item {
    uint32_t instance;  // into Scene::instances, or kWorld
    glm::dmat4 toWorld;
  };
  constexpr uint32_t kWorld = 0xffffffffu;
  std::vector<Item> items;
  std::vector<gpu::GpuPrim> boxes;
  auto addItem = [&](uint32_t instance, const glm::dmat4& m, const Bvh& t) {
    glm::vec3 lo, hi, wlo, whi;
    treeBounds(t, lo, hi);
    if (!(lo.x <= hi.x)) return;
    mapBox(m, lo, hi, wlo, whi);
    // A box as the triangle (lo, hi, lo), whose bounds are the box: without spatial splits the
    // builder reads nothing else of a primitive.
    gpu::GpuPrim p{};
    p.p0 = wlo;
    p.p1 = whi;
    p.p2 = wlo;
    p.kindMaterial = gpu::kPrimTriangle << 24;
    p.original = static_cast<uint32_t>(items.size());
    boxes.push_back(p);
    items.push_back({instance, m});
  };
  if (hasWorld) addItem(kWorld, glm::dmat4(1.0), world);
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const MeshInstance& in = scene.instances[i];
    if (in.mesh >= trees.meshes.size())
      throw std::length_error("instance " + std::to_string(i) + ": no such mesh");
    addItem(static_cast<uint32_t>(i), glm::dmat4(in.toWorld), trees.meshes[in.mesh]);
  }
  size_t maxItems = size_t(1) << (gpu::kTopMaxDepth - 1);
  if (items.size() > maxItems)
    throw std::length_error(std::to_string(items.size()) + " instances, more than the top level holds (" +
                            std::to_string(maxItems) + ")");
  auto tTop = std::chrono::steady_clock::now();
  BvhBuildOptions topOptions;
  topOptions.bins = options.bins;
  topOptions.maxLeafSize = 1;
  topOptions.maxDepth = gpu::kTopMaxDepth;
  topOptions.traversalCost = options.traversalCost;
  topOptions.intersectionCost = options.intersectionCost;
  Bvh top = buildBvh(std::move(boxes), topOptions);
  double topMs = msSince(tTop);

  Bvh out;
  uint32_t topNodes = static_cast<uint32_t>(top.wide.size());
  uint32_t records = static_cast<uint32_t>(top.prims.size());
  if (size_t(topNodes) + records > size_t(gpu::kWideFirstMask))
    throw std::length_error(std::to_string(records) + " instances, more than the node array addresses");
  out.nodes = top.nodes;
  out.wide.reserve(topNodes + records);
  for (gpu::GpuWideNode n : top.wide) {
    for (int k = 0; k < 4; ++k)
      if (n.child[k] & gpu::kWideLeaf)
        n.child[k] = gpu::kWideLeaf | (topNodes + (n.child[k] & gpu::kWideFirstMask));
    out.wide.push_back(n);
  }
  // The records, in the top level's leaf order; their roots are filled in as the trees go in.
  out.wide.resize(size_t(topNodes) + records);
  uint32_t objectBase = static_cast<uint32_t>(scene.meshes.size() + scene.spheres.size());
  std::vector<uint32_t> recordOfItem(items.size());
  for (uint32_t j = 0; j < records; ++j) {
    const Item& it = items[top.prims[j].original];
    recordOfItem[top.prims[j].original] = topNodes + j;
    gpu::GpuInstance r{};
    glm::dmat4 inv = glm::inverse(it.toWorld);
    rowsOf(inv, r.toObject0, r.toObject1, r.toObject2);
    rowsOf(it.toWorld, r.toWorld0, r.toWorld1, r.toWorld2);
    bool isWorld = it.instance == kWorld;
    uint32_t mesh = isWorld ? 0 : scene.instances[it.instance].mesh;
    r.info = glm::uvec4(0u, isWorld ? 0xffffffffu : objectBase + it.instance,
                        isWorld ? 0u : scene.instanceMeshes[mesh].material,
                        isWorld ? gpu::kInstanceFlagWorld : 0u);
    std::memcpy(&out.wide[topNodes + j], &r, sizeof r);
  }
  // The bottom trees: the world's, then each instanced mesh's that some instance draws.
  uint32_t uniqueBase = 0;
  auto place = [&](const Bvh& t) {
    uint32_t root = static_cast<uint32_t>(out.wide.size());
    appendTree(t, out, uniqueBase);
    uniqueBase += static_cast<uint32_t>(t.prims.empty() ? 0 : uniquePrimitives(t).size());
    out.stats.depth = std::max(out.stats.depth, t.stats.depth);
    out.stats.wideDepth = std::max(out.stats.wideDepth, t.stats.wideDepth);
    out.stats.leafCount += t.stats.leafCount;
    out.stats.droppedTriangles += t.stats.droppedTriangles;
    out.stats.spatialSplits += t.stats.spatialSplits;
    out.stats.medianSplits += t.stats.medianSplits;
    out.stats.bottomTrees += 1;
    return root;
  };
  std::vector<uint32_t> rootOfMesh(trees.meshes.size(), 0xffffffffu);
  uint32_t worldRoot = hasWorld ? place(world) : 0u;
  for (const MeshInstance& in : scene.instances)
    if (rootOfMesh[in.mesh] == 0xffffffffu && !trees.meshes[in.mesh].prims.empty())
      rootOfMesh[in.mesh] = place(trees.meshes[in.mesh]);
  for (size_t k = 0; k < items.size(); ++k) {
    gpu::GpuInstance r;
    std::memcpy(&r, &out.wide[recordOfItem[k]], sizeof r);
    r.info.x = items[k].instance == kWorld ? worldRoot : rootOfMesh[scene.instances[items[k].instance].mesh];
    std::memcpy(&out.wide[recordOfItem[k]], &r, sizeof r);
  }
  if (out.prims.size() > size_t(gpu::kWideFirstMask) + 1 || out.wide.size() > size_t(gpu::kWideLeaf))
    throw std::length_error(std::to_string(out.prims.size()) + " primitives, more than the BVH addresses (" +
                            std::to_string(gpu::kWideFirstMask + 1) + ")");
  out.instances = records;
  out.instanceBase = topNodes;
  out.stats.instances = records;
  out.stats.depth += top.stats.depth;
  out.stats.wideDepth += top.stats.wideDepth;
  out.stats.nodeCount = static_cast<uint32_t>(top.nodes.size());
  out.stats.wideNodeCount = static_cast<uint32_t>(out.wide.size());
  out.stats.leafCount += top.stats.leafCount;
  out.stats.references = static_cast<uint32_t>(out.prims.size());
  out.stats.nodeBytes = out.wide.size() * sizeof(gpu::GpuWideNode);
  out.stats.primBytes = out.prims.size() * sizeof(gpu::GpuPrim);
  out.stats.sahCost = top.stats.sahCost;
  out.stats.topBuildMs = topMs;
  out.stats.buildMs = msSince(t0);
  return out;
}

}  // namespace whitted::bvh
