// Two-level trees (src/bvh/two_level.cpp): the CPU twin of the device's traversal over the
// arrays of a two-level build, against brute force over the same scene flattened; the layout of
// the arrays; the stack bound; bottom trees kept across builds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "bvh/bvh.h"

namespace {

using glm::vec3;
using whitted::Mesh;
using whitted::MeshInstance;
using whitted::Scene;
namespace bvh = whitted::bvh;

struct Rng {
  std::mt19937 gen;
  explicit Rng(uint32_t seed) : gen(seed) {}
  float uni(float a, float b) { return std::uniform_real_distribution<float>(a, b)(gen); }
  vec3 inBox(float h) { return {uni(-h, h), uni(-h, h), uni(-h, h)}; }
  vec3 dir() {
    std::normal_distribution<float> g;
    for (;;) {
      vec3 d(g(gen), g(gen), g(gen));
      float l = glm::length(d);
      if (l > 1e-3f) return d / l;
    }
  }
};

// A closed, lumpy mesh around the origin: a latitude-longitude sphere with radius noise.
Mesh lumpy(Rng& rng, int rings, int segments) {
  Mesh m;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      float th = 3.14159265f * float(i) / float(rings), ph = 6.2831853f * float(j) / float(segments);
      float r = 1.0f + rng.uni(-0.15f, 0.15f) * (i > 0 && i < rings ? 1.0f : 0.0f);
      m.positions.push_back(r * vec3(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)));
    }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      uint32_t a = uint32_t(i * segments + j), b = uint32_t(i * segments + (j + 1) % segments);
      uint32_t c = a + uint32_t(segments), d = b + uint32_t(segments);
      m.indices.push_back({a, c, b});
      m.indices.push_back({b, c, d});
    }
  return m;
}

// A random affine map with a positive determinant: rotation, scale (uniform or not), translation.
glm::mat4 randomMap(Rng& rng, float spread, bool uniform) {
  glm::mat4 m = glm::translate(glm::mat4(1.0f), rng.inBox(spread));
  m = glm::rotate(m, rng.uni(0.0f, 6.28f), rng.dir());
  float s = rng.uni(0.2f, 1.5f);
  return glm::scale(m, uniform ? vec3(s) : vec3(s, rng.uni(0.2f, 1.5f), rng.uni(0.2f, 1.5f)));
}

Scene instancedScene(Rng& rng, int instances, bool uniform) {
  Scene s;
  s.materials.resize(1);
  s.instanceMeshes.push_back(lumpy(rng, 10, 14));
  s.instanceMeshes.push_back(lumpy(rng, 4, 6));
  for (int i = 0; i < instances; ++i) s.instances.push_back({uint32_t(i % 2), randomMap(rng, 8.0f, uniform)});
  // The world's own geometry beside them: a mesh and spheres.
  Mesh floor;
  floor.positions = {{-12, -9, -12}, {12, -9, -12}, {12, -9, 12}, {-12, -9, 12}};
  floor.indices = {{0, 2, 1}, {0, 3, 2}};
  s.meshes.push_back(floor);
  for (int i = 0; i < 20; ++i) s.spheres.push_back({rng.inBox(9.0f), rng.uni(0.1f, 0.8f), 0});
  return s;
}

std::vector<gpu::GpuPrim> flatPrims(const Scene& scene) {
  Scene flat = scene;
  whitted::flattenInstances(flat);
  return bvh::primsFromScene(flat, nullptr);
}

// The primitives a two-level build stores: the world's and each instanced mesh's once (the
// lumpy meshes' pole triangles have zero area and are dropped).
size_t storedPrims(const Scene& scene) {
  std::vector<gpu::GpuPrim> prims = bvh::primsFromScene(scene, nullptr);
  for (const Mesh& m : scene.instanceMeshes) bvh::appendMeshPrims(scene, m, 0, prims, nullptr, nullptr);
  return prims.size();
}

TEST(TwoLevel, ClosestHitsAndShadowsMatchBruteForceOverTheFlattenedScene) {
  Rng rng(7);
  Scene scene = instancedScene(rng, 60, false);
  bvh::Bvh tree = bvh::buildTwoLevelBvh(scene);
  ASSERT_EQ(tree.instances, 60u);
  std::vector<gpu::GpuPrim> flat = flatPrims(scene);
  int hits = 0, mismatches = 0, rays = 4000;
  for (int i = 0; i < rays; ++i) {
    bvh::Ray ray{rng.inBox(14.0f), rng.dir()};
    bvh::Hit a = bvh::closestHit(tree, ray, 0.0f, 1e30f);
    bvh::Hit b = bvh::closestHitBruteForce(flat, ray, 0.0f, 1e30f);
    // Rounding in the instance's space may move an edge or a grazing hit: rare, and counted.
    if (a.hit != b.hit || (a.hit && std::fabs(a.t - b.t) > 1e-3f * std::max(1.0f, b.t))) {
      ++mismatches;
      continue;
    }
    if (!a.hit) continue;
    ++hits;
    // The hit names its instance (or the world's geometry) and a primitive there.
    ASSERT_LT(a.prim, tree.prims.size());
    if (a.inst != gpu::kNoInstance) {
      ASSERT_GE(a.inst, tree.instanceBase);
      ASSERT_LT(a.inst, tree.instanceBase + tree.instances);
    }
    float sa = bvh::shadowQuery(tree, ray.origin, ray.dir, 0.5f * b.t, 0.0f, false);
    float sb = bvh::shadowQueryBruteForce(flat, ray.origin, ray.dir, 0.5f * b.t, 0.0f, false);
    if (sa != sb) ++mismatches;
  }
  EXPECT_GT(hits, rays / 5);
  EXPECT_LE(mismatches, rays / 500) << mismatches << " of " << rays;
}

TEST(TwoLevel, SoftShadowsMatchBruteForceUnderUniformScale) {
  // The soft-shadow terms are taken in the instance's space with the light radius and distance
  // scaled alike: exact for a similarity (docs/instances.md).
  Rng rng(11);
  Scene scene = instancedScene(rng, 30, true);
  bvh::Bvh tree = bvh::buildTwoLevelBvh(scene);
  std::vector<gpu::GpuPrim> flat = flatPrims(scene);
  int bad = 0, rays = 2000;
  double worst = 0.0;
  for (int i = 0; i < rays; ++i) {
    vec3 o = rng.inBox(14.0f), d = rng.dir();
    float dist = rng.uni(1.0f, 20.0f), radius = rng.uni(0.0f, 1.0f);
    float a = bvh::shadowQuery(tree, o, d, dist, radius, true);
    float b = bvh::shadowQueryBruteForce(flat, o, d, dist, radius, true);
    double e = std::fabs(double(a) - double(b));
    worst = std::max(worst, e);
    if (e > 1e-3) ++bad;
  }
  EXPECT_LE(bad, rays / 500) << "worst " << worst;
}

TEST(TwoLevel, ArraysFollowTheLayout) {
  Rng rng(3);
  Scene scene = instancedScene(rng, 9, false);
  bvh::Bvh tree = bvh::buildTwoLevelBvh(scene);
  // Every top-level leaf is one instance record; every record's root is a node past the records.
  uint32_t records = 0;
  for (uint32_t j = 0; j < tree.instances; ++j) {
    gpu::GpuInstance r;
    std::memcpy(&r, &tree.wide.at(tree.instanceBase + j), sizeof r);
    EXPECT_GE(r.info.x, tree.instanceBase + tree.instances);
    EXPECT_LT(r.info.x, tree.wide.size());
    // toObject is the inverse of toWorld.
    glm::mat4 w = glm::transpose(glm::mat4(r.toWorld0, r.toWorld1, r.toWorld2, glm::vec4(0, 0, 0, 1)));
    glm::mat4 o = glm::transpose(glm::mat4(r.toObject0, r.toObject1, r.toObject2, glm::vec4(0, 0, 0, 1)));
    glm::mat4 id = o * w;
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(id[c][k], c == k ? 1.0f : 0.0f, 1e-4f);
    ++records;
  }
  EXPECT_EQ(records, 9u) << "a record per instance";
  int worldRoots = 0;
  for (uint32_t n = 0; n < tree.instanceBase; ++n)
    for (int k = 0; k < 4; ++k) {
      uint32_t c = tree.wide[n].child[k];
      if (!(tree.wide[n].loX[k] <= tree.wide[n].hiX[k])) continue;
      if (c & gpu::kWideLeaf) {
        EXPECT_NE(c & gpu::kWideInstance, 0u) << "the top level's leaves are instances";
        EXPECT_GE(c & gpu::kWideNodeMask, tree.instanceBase);
        EXPECT_LT(c & gpu::kWideNodeMask, tree.instanceBase + tree.instances);
      } else if (c >= tree.instanceBase) {
        ++worldRoots;  // the world's tree, grafted
        EXPECT_GE(c, tree.instanceBase + tree.instances);
      }
    }
  EXPECT_EQ(worldRoots, 1);
  // Each instanced mesh is stored once, however many instances draw it.
  EXPECT_EQ(bvh::uniquePrimitives(tree).size(), storedPrims(scene));
}

TEST(TwoLevel, ManyInstancesOfADeepMeshStayWithinTheStack) {
  // 3000 instances of a 20,000-triangle mesh: the CPU twin throws on a stack overflow.
  Rng rng(5);
  Scene s;
  s.materials.resize(1);
  s.instanceMeshes.push_back(lumpy(rng, 100, 100));
  for (int i = 0; i < 3000; ++i) s.instances.push_back({0, randomMap(rng, 60.0f, false)});
  bvh::Bvh tree = bvh::buildTwoLevelBvh(s);
  EXPECT_EQ(bvh::uniquePrimitives(tree).size(), storedPrims(s));
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    bvh::Ray ray{rng.inBox(70.0f), rng.dir()};
    EXPECT_NO_THROW(hits += bvh::closestHit(tree, ray, 0.0f, 1e30f).hit ? 1 : 0);
    EXPECT_NO_THROW(bvh::shadowQuery(tree, ray.origin, ray.dir, 50.0f, 2.0f, true));
  }
  EXPECT_GT(hits, 100);
}

TEST(TwoLevel, BottomTreesAreKeptAcrossBuilds) {
  Rng rng(9);
  Scene scene = instancedScene(rng, 12, false);
  bvh::BottomLevelCache cache;
  bvh::Bvh a = bvh::buildTwoLevelBvh(scene, {}, &cache);
  ASSERT_TRUE(cache.valid);
  ASSERT_EQ(cache.meshes.size(), scene.instanceMeshes.size());
  const void* kept = cache.meshes[0].wide.data();
  // The instances move; the trees stay, and the arrays are those of a build from scratch.
  for (MeshInstance& in : scene.instances)
    in.toWorld = glm::translate(glm::mat4(1.0f), vec3(1, 2, 3)) * in.toWorld;
  bvh::Bvh b = bvh::buildTwoLevelBvh(scene, {}, &cache);
  bvh::Bvh c = bvh::buildTwoLevelBvh(scene, {});
  EXPECT_EQ(cache.meshes[0].wide.data(), kept);
  ASSERT_EQ(b.wide.size(), c.wide.size());
  EXPECT_EQ(std::memcmp(b.wide.data(), c.wide.data(), b.wide.size() * sizeof(gpu::GpuWideNode)), 0);
  ASSERT_EQ(b.prims.size(), c.prims.size());
  EXPECT_EQ(std::memcmp(b.prims.data(), c.prims.data(), b.prims.size() * sizeof(gpu::GpuPrim)), 0);
  EXPECT_NE(std::memcmp(a.wide.data(), b.wide.data(), std::min(a.wide.size(), b.wide.size()) * 112), 0);
}

TEST(TwoLevel, RefitsInPlaceWhileTheInstancesMoveAndRebuildsWhenItPays) {
  Rng rng(13);
  Scene scene = instancedScene(rng, 40, false);
  bvh::BottomLevelCache cache;
  bvh::Bvh tree;
  bvh::updateTwoLevelBvh(scene, {}, cache, tree);
  EXPECT_EQ(tree.stats.topRefits, 0u);
  auto agrees = [&](const char* what) {
    std::vector<gpu::GpuPrim> flat = flatPrims(scene);
    int bad = 0;
    for (int i = 0; i < 1500; ++i) {
      bvh::Ray ray{rng.inBox(14.0f), rng.dir()};
      bvh::Hit a = bvh::closestHit(tree, ray, 0.0f, 1e30f);
      bvh::Hit b = bvh::closestHitBruteForce(flat, ray, 0.0f, 1e30f);
      if (a.hit != b.hit || (a.hit && std::fabs(a.t - b.t) > 1e-3f * std::max(1.0f, b.t))) ++bad;
    }
    EXPECT_LE(bad, 3) << what;
  };
  // A small motion: the top level is refitted (records and boxes), and still finds every hit.
  for (MeshInstance& in : scene.instances)
    in.toWorld = glm::translate(glm::mat4(1.0f), rng.inBox(0.3f)) * in.toWorld;
  bvh::updateTwoLevelBvh(scene, {}, cache, tree);
  EXPECT_EQ(tree.stats.topRefits, 1u);
  agrees("refitted");
  // The world's geometry moves too: its tree is refitted where it lies.
  scene.spheres[0].center += vec3(0.5f, 0.0f, 0.0f);
  bvh::updateTwoLevelBvh(scene, {}, cache, tree);
  EXPECT_EQ(tree.stats.topRefits, 2u);
  EXPECT_GT(tree.stats.worldRefitMs, 0.0);
  agrees("refitted with the world refitted");
  // Not where the options forbid it: rebuilt, replaced at the end of the arrays.
  scene.spheres[1].center += vec3(0.0f, 0.5f, 0.0f);
  bvh::BvhBuildOptions rebuild;
  rebuild.refitWorld = false;
  bvh::updateTwoLevelBvh(scene, rebuild, cache, tree);
  EXPECT_EQ(tree.stats.topRefits, 3u);
  EXPECT_EQ(tree.stats.worldRefitMs, 0.0);
  agrees("refitted with the world rebuilt");
  // Instances scattered far apart: the refitted level would cost too much, so it is rebuilt.
  for (MeshInstance& in : scene.instances) in.toWorld = randomMap(rng, 8.0f, false);
  for (int k = 0; k < 3; ++k)
    scene.instances[k].toWorld = glm::translate(glm::mat4(1.0f), vec3(0, 0, -40.0f * float(k + 1)));
  bvh::updateTwoLevelBvh(scene, {}, cache, tree);
  EXPECT_EQ(tree.stats.topRefits, 0u);
  agrees("rebuilt");
  // Another mesh for an instance: a new shape, built anew.
  scene.instances[5].mesh = 1 - scene.instances[5].mesh;
  bvh::updateTwoLevelBvh(scene, {}, cache, tree);
  EXPECT_EQ(tree.stats.topRefits, 0u);
  agrees("new shape");
}

// A world mesh that deforms (what a skin or morph targets do to it, pose after pose): its tree
// is refitted (the leaves' triangles given their new corners, every box recomputed) while its
// cost stays within 1.5 times its build's, and finds what brute force finds; a deformation that
// tears its leaves apart is rebuilt instead.
TEST(TwoLevel, AMovingWorldIsRefittedUntilItsTreeGrowsTooCostly) {
  Rng rng(29);
  Scene scene;
  scene.materials.resize(1);
  Mesh rest = lumpy(rng, 24, 32);
  scene.meshes.push_back(rest);
  scene.instanceMeshes.push_back(lumpy(rng, 4, 6));
  scene.instances.push_back({0, glm::translate(glm::mat4(1.0f), vec3(3.0f, 0.0f, 0.0f))});
  bvh::BottomLevelCache cache;
  bvh::Bvh tree;
  bvh::updateTwoLevelBvh(scene, {}, cache, tree);
  auto agrees = [&](const char* what) {
    std::vector<gpu::GpuPrim> flat = flatPrims(scene);
    int bad = 0, hits = 0;
    for (int i = 0; i < 1500; ++i) {
      bvh::Ray ray{rng.inBox(4.0f) + vec3(0.0f, 0.0f, 8.0f), glm::normalize(rng.inBox(1.0f) - vec3(0, 0, 8))};
      bvh::Hit a = bvh::closestHit(tree, ray, 0.0f, 1e30f);
      bvh::Hit b = bvh::closestHitBruteForce(flat, ray, 0.0f, 1e30f);
      hits += b.hit ? 1 : 0;
      if (a.hit != b.hit || (a.hit && std::fabs(a.t - b.t) > 1e-4f * std::max(1.0f, b.t))) ++bad;
    }
    EXPECT_GT(hits, 100) << what;
    EXPECT_EQ(bad, 0) << what;
  };
  // A bend: every vertex turned about the y axis by an angle that grows with its height.
  auto bend = [&](float amount) {
    for (size_t i = 0; i < rest.positions.size(); ++i) {
      vec3 p = rest.positions[i];
      float a = amount * p.y;
      scene.meshes[0].positions[i] =
          vec3(std::cos(a) * p.x + std::sin(a) * p.z, p.y, -std::sin(a) * p.x + std::cos(a) * p.z);
    }
  };
  for (int k = 1; k <= 3; ++k) {
    bend(0.1f * float(k));
    bvh::updateTwoLevelBvh(scene, {}, cache, tree);
    EXPECT_GT(tree.stats.worldRefitMs, 0.0) << "pose " << k;
    agrees("bent, refitted");
  }
  // Every vertex scattered: the refitted tree would cost far more than a new one.
  for (vec3& p : scene.meshes[0].positions) p = rng.inBox(1.0f);
  bvh::updateTwoLevelBvh(scene, {}, cache, tree);
  EXPECT_EQ(tree.stats.worldRefitMs, 0.0);
  agrees("scattered, rebuilt");
}

TEST(TwoLevel, ValidationRefusesBadInstances) {
  Rng rng(1);
  Scene s = instancedScene(rng, 2, false);
  EXPECT_TRUE(whitted::validateScene(s));
  Scene bad = s;
  bad.instances[0].mesh = 7;
  EXPECT_FALSE(whitted::validateScene(bad));
  bad = s;
  bad.instances[1].toWorld = glm::scale(glm::mat4(1.0f), vec3(-1, 1, 1));
  EXPECT_FALSE(whitted::validateScene(bad));
  bad = s;
  bad.instances[1].toWorld[3].x = NAN;
  EXPECT_FALSE(whitted::validateScene(bad));
  // A finite map that carries the mesh past the float range (the fuzzer's find: the top level's
  // centroids became NaN).
  bad = s;
  bad.instances[0].toWorld = glm::scale(glm::mat4(1.0f), vec3(3e38f));
  EXPECT_FALSE(whitted::validateScene(bad));
}

}  // namespace
