// BVH builder invariants, CPU traversal against brute force, degenerate inputs, and build speed.
#include <gtest/gtest.h>
#include <cstring>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "bvh/bvh.h"
#include "ref/geometry.h"

namespace {

using glm::vec3;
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

gpu::GpuPrim triangle(vec3 a, vec3 b, vec3 c, uint32_t original) {
  gpu::GpuPrim p{};
  p.p0 = a;
  p.p1 = b;
  p.p2 = c;
  p.kindMaterial = gpu::kPrimTriangle << 24;
  p.id = 0xffffffffu;
  p.original = original;
  return p;
}

gpu::GpuPrim sphere(vec3 c, float r, uint32_t original) {
  gpu::GpuPrim p{};
  p.p0 = c;
  p.p1 = vec3(r, 0.0f, 0.0f);
  p.kindMaterial = gpu::kPrimSphere << 24;
  p.id = original;
  p.original = original;
  return p;
}

// A triangle soup of small triangles and some spheres in a box of half-size h.
std::vector<gpu::GpuPrim> soup(Rng& rng, size_t tris, size_t spheres, float h, float size) {
  std::vector<gpu::GpuPrim> out;
  for (size_t i = 0; i < tris; ++i) {
    vec3 c = rng.inBox(h);
    out.push_back(triangle(c + size * rng.dir(), c + size * rng.dir(), c + size * rng.dir(),
                           static_cast<uint32_t>(out.size())));
  }
  for (size_t i = 0; i < spheres; ++i)
    out.push_back(sphere(rng.inBox(h), rng.uni(0.2f, 2.0f) * size, static_cast<uint32_t>(out.size())));
  return out;
}

// A closed, finely tessellated procedural surface: a bumpy sphere (rings x segments quads).
std::vector<gpu::GpuPrim> bumpySphere(int rings, int segments, vec3 center, float radius) {
  std::vector<vec3> v;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      float th = 3.14159265f * static_cast<float>(i) / static_cast<float>(rings);
      float ph = 6.2831853f * static_cast<float>(j) / static_cast<float>(segments);
      float r = radius * (1.0f + 0.05f * std::sin(7.0f * th) * std::cos(5.0f * ph));
      v.push_back(center + r * vec3(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)));
    }
  std::vector<gpu::GpuPrim> out;
  auto at = [&](int i, int j) { return v[static_cast<size_t>(i * segments + (j % segments))]; };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      if (i > 0)
        out.push_back(triangle(at(i, j), at(i + 1, j), at(i, j + 1), static_cast<uint32_t>(out.size())));
      if (i + 1 < rings)
        out.push_back(
            triangle(at(i, j + 1), at(i + 1, j), at(i + 1, j + 1), static_cast<uint32_t>(out.size())));
    }
  return out;
}

bool boxContains(vec3 lo, vec3 hi, vec3 l, vec3 h) {
  return lo.x <= l.x && lo.y <= l.y && lo.z <= l.z && hi.x >= h.x && hi.y >= h.y && hi.z >= h.z;
}

// Walks the four-wide tree checking the GpuWideNode contract: the binary tree's leaves, each
// once, under boxes that contain them, children after their parent, and a depth within what
// the device's stack is sized for.
void checkWideTree(const bvh::Bvh& b, uint32_t binaryDepth, uint32_t binaryLeaves) {
  ASSERT_FALSE(b.wide.empty());
  std::vector<int> seenPrim(b.prims.size(), 0), seenNode(b.wide.size(), 0);
  struct Item {
    uint32_t node, depth;
  };
  std::vector<Item> todo{{0, 0}};
  seenNode[0] = 1;
  uint32_t maxDepth = 0, leaves = 0;
  while (!todo.empty()) {
    Item it = todo.back();
    todo.pop_back();
    const gpu::GpuWideNode& n = b.wide[it.node];
    for (int c = 0; c < 4; ++c) {
      vec3 lo(n.loX[c], n.loY[c], n.loZ[c]), hi(n.hiX[c], n.hiY[c], n.hiZ[c]);
      uint32_t child = n.child[c];
      if (!(lo.x <= hi.x)) {
        EXPECT_TRUE(lo.x > hi.x && lo.y > hi.y && lo.z > hi.z);
        EXPECT_EQ(child, gpu::kWideLeaf) << "an empty child is a leaf at 0";
        continue;
      }
      uint32_t depth = it.depth + 1;
      if (child & gpu::kWideLeaf) {
        ++leaves;
        maxDepth = std::max(maxDepth, depth);
        glm::uvec2 span = bvh::wideLeafSpan(child, b.prims);
        ASSERT_LE(size_t(span.y), b.prims.size());
        ASSERT_LT(span.x, span.y);
        EXPECT_NE(b.prims[span.y - 1].kindMaterial & gpu::kPrimFlagLast, 0u)
            << "a leaf ends at a flagged primitive";
        for (uint32_t k = span.x; k < span.y; ++k) {
          ++seenPrim[k];
          vec3 l, h;
          bvh::primBounds(b.prims[k], l, h);
          EXPECT_TRUE(boxContains(lo, hi, l, h)) << "prim " << k << " outside its wide leaf box";
        }
      } else {
        ASSERT_LT(child, b.wide.size());
        ASSERT_GT(child, it.node) << "children follow their parent (depth-first)";
        ASSERT_EQ(seenNode[child], 0) << "wide node reached twice";
        seenNode[child] = 1;
        const gpu::GpuWideNode& k = b.wide[child];
        for (int g = 0; g < 4; ++g) {
          vec3 gl(k.loX[g], k.loY[g], k.loZ[g]), gh(k.hiX[g], k.hiY[g], k.hiZ[g]);
          if (gl.x <= gh.x) {
            EXPECT_TRUE(boxContains(lo, hi, gl, gh));
          }
        }
        todo.push_back({child, depth});
      }
    }
  }
  for (size_t i = 0; i < seenPrim.size(); ++i) ASSERT_EQ(seenPrim[i], 1) << "prim " << i;
  for (size_t i = 0; i < seenNode.size(); ++i) ASSERT_EQ(seenNode[i], 1) << "unreachable wide node " << i;
  EXPECT_EQ(leaves, binaryLeaves) << "the collapse keeps the binary leaves";
  EXPECT_EQ(b.stats.wideDepth, maxDepth);
  EXPECT_LE(maxDepth, (binaryDepth + 1) / 2) << "each wide level descends two binary levels";
  EXPECT_LE(3 * maxDepth, gpu::kBvhStackSize) << "the device stack could overflow";
}

// Walks the flattened tree checking the contract; returns the number of primitive references.
void checkTree(const bvh::Bvh& b, const bvh::BvhBuildOptions& opt, size_t inputCount,
               bool leavesMayExceed = false) {
  ASSERT_FALSE(b.nodes.empty());
  EXPECT_EQ(b.prims.size(), inputCount);
  std::vector<int> seenPrim(b.prims.size(), 0), seenNode(b.nodes.size(), 0);
  struct Item {
    uint32_t node, depth;
  };
  std::vector<Item> todo{{0, 0}};
  seenNode[0] = 1;
  uint32_t maxDepth = 0, leaves = 0;
  std::vector<uint32_t> hist;
  while (!todo.empty()) {
    Item it = todo.back();
    todo.pop_back();
    const gpu::GpuBvhNode& n = b.nodes[it.node];
    for (int c = 0; c < 2; ++c) {
      vec3 lo = c ? n.bMin : n.aMin, hi = c ? n.bMax : n.aMax;
      uint32_t index = c ? n.bIndex : n.aIndex, count = c ? n.bCount : n.aCount;
      bool empty = !(lo.x <= hi.x);
      if (empty) {
        EXPECT_GT(count, 0u) << "an empty child must not name an interior node";
        EXPECT_TRUE(lo.x > hi.x && lo.y > hi.y && lo.z > hi.z);
        continue;
      }
      uint32_t depth = it.depth + 1;
      if (count > 0) {
        ++leaves;
        maxDepth = std::max(maxDepth, depth);
        if (!leavesMayExceed) {
          EXPECT_LE(count, static_cast<uint32_t>(opt.maxLeafSize));
        }
        if (hist.size() <= count) hist.resize(count + 1, 0);
        ++hist[count];
        ASSERT_LE(static_cast<size_t>(index) + count, b.prims.size());
        for (uint32_t k = index; k < index + count; ++k) {
          ++seenPrim[k];
          vec3 l, h;
          bvh::primBounds(b.prims[k], l, h);
          EXPECT_TRUE(boxContains(lo, hi, l, h)) << "prim " << k << " outside its leaf box";
        }
      } else {
        ASSERT_LT(index, b.nodes.size());
        ASSERT_GT(index, it.node) << "children follow their parent (depth-first)";
        ASSERT_EQ(seenNode[index], 0) << "node reached twice";
        seenNode[index] = 1;
        const gpu::GpuBvhNode& k = b.nodes[index];
        if (k.aMin.x <= k.aMax.x) {
          EXPECT_TRUE(boxContains(lo, hi, k.aMin, k.aMax));
        }
        if (k.bMin.x <= k.bMax.x) {
          EXPECT_TRUE(boxContains(lo, hi, k.bMin, k.bMax));
        }
        todo.push_back({index, depth});
      }
    }
  }
  for (size_t i = 0; i < seenPrim.size(); ++i) ASSERT_EQ(seenPrim[i], 1) << "prim " << i;
  for (size_t i = 0; i < seenNode.size(); ++i) ASSERT_EQ(seenNode[i], 1) << "unreachable node " << i;
  // Every input primitive exactly once: `original` is a permutation.
  std::vector<int> orig(inputCount, 0);
  for (const auto& p : b.prims) {
    ASSERT_LT(p.original, inputCount);
    ++orig[p.original];
  }
  for (int o : orig) ASSERT_EQ(o, 1);
  EXPECT_LE(maxDepth, opt.maxDepth);
  EXPECT_LE(maxDepth, gpu::kBvhMaxDepth);
  EXPECT_EQ(b.stats.depth, maxDepth);
  EXPECT_EQ(b.stats.leafCount, leaves);
  EXPECT_EQ(b.stats.nodeCount, b.nodes.size());
  EXPECT_EQ(b.stats.wideNodeCount, b.wide.size());
  EXPECT_EQ(b.stats.nodeBytes, b.wide.size() * 112u);
  checkWideTree(b, maxDepth, leaves);
  EXPECT_EQ(b.stats.primBytes, b.prims.size() * 48u);
  hist.resize(std::max(hist.size(), b.stats.leafSizes.size()), 0);
  std::vector<uint32_t> statHist = b.stats.leafSizes;
  statHist.resize(hist.size(), 0);
  EXPECT_EQ(statHist, hist);
  if (inputCount > 0) {
    EXPECT_GE(b.stats.sahCost, 1.0);
  }
}

bvh::Ray randomRay(Rng& rng, float h) {
  bvh::Ray r;
  r.origin = rng.inBox(1.5f * h);
  vec3 target = rng.inBox(0.8f * h);
  r.dir = glm::normalize(target - r.origin);
  if (rng.uni(0.0f, 1.0f) < 0.1f) {  // axis-parallel rays with zero components
    r.dir = vec3(0.0f);
    r.dir[static_cast<int>(rng.uni(0.0f, 2.99f))] = rng.uni(0.0f, 1.0f) < 0.5f ? -1.0f : 1.0f;
  }
  return r;
}

void compareWithBruteForce(const bvh::Bvh& b, const std::vector<gpu::GpuPrim>& input, float h, int rays,
                           uint32_t seed) {
  Rng rng(seed);
  size_t hits = 0, bad = 0, shadowBad = 0, softPenumbra = 0;
  for (int i = 0; i < rays; ++i) {
    bvh::Ray r = randomRay(rng, h);
    float tMax = (i % 5 == 0) ? rng.uni(0.0f, 2.0f * h) : 3e38f;
    bvh::Hit a = bvh::closestHit(b, r, 0.0f, tMax);
    bvh::Hit c = bvh::closestHitBruteForce(b.prims, r, 0.0f, tMax);
    if (a.hit) ++hits;
    // Same function, same float ray: t identical; the primitive too unless two share that t.
    if (a.hit != c.hit || a.t != c.t ||
        (a.prim != c.prim && b.prims[a.prim].original != b.prims[c.prim].original && a.t != c.t)) {
      if (++bad <= 5)
        ADD_FAILURE() << "ray " << i << ": bvh " << a.hit << " t " << a.t << " prim " << a.prim
                      << ", brute force " << c.hit << " t " << c.t << " prim " << c.prim;
    }
    float dist = rng.uni(0.1f, 2.0f * h);
    float rL = rng.uni(0.0f, 0.3f * h);
    for (int soft = 0; soft < 2; ++soft) {
      float s1 = bvh::shadowQuery(b, r.origin, r.dir, dist, rL, soft != 0);
      float s2 = bvh::shadowQueryBruteForce(b.prims, r.origin, r.dir, dist, rL, soft != 0);
      if (soft && s1 > 0.0f && s1 < 1.0f) ++softPenumbra;
      if (s1 != s2 && ++shadowBad <= 5)
        ADD_FAILURE() << "shadow ray " << i << " soft " << soft << ": bvh " << s1 << " brute " << s2;
    }
  }
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(shadowBad, 0u);
  if (!input.empty()) {
    EXPECT_GT(hits, 0u);
  }
  (void)softPenumbra;
}

TEST(Bvh, InvariantsAndTraversalOnGeneratedScenes) {
  Rng rng(1);
  bvh::BvhBuildOptions opt;
  struct Case {
    std::vector<gpu::GpuPrim> prims;
    float h;
  };
  std::vector<Case> cases;
  cases.push_back({soup(rng, 3000, 0, 10.0f, 0.5f), 10.0f});
  cases.push_back({soup(rng, 2000, 300, 10.0f, 0.3f), 10.0f});
  cases.push_back({soup(rng, 0, 500, 5.0f, 0.2f), 5.0f});
  cases.push_back({bumpySphere(60, 80, vec3(1.0f, 2.0f, 3.0f), 4.0f), 6.0f});
  cases.push_back({soup(rng, 2000, 100, 1e5f, 1e3f), 1e5f});  // far from unit scale
  for (size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE("scene " + std::to_string(k));
    bvh::Bvh b = bvh::buildBvh(cases[k].prims, opt);
    checkTree(b, opt, cases[k].prims.size());
    compareWithBruteForce(b, cases[k].prims, cases[k].h, 1000, static_cast<uint32_t>(100 + k));
  }
}

// Spatial splits (BvhBuildOptions::spatialSplitBudget): long triangles that cross each
// other's boxes get several references, each the whole triangle; the queries still agree with
// brute force, and alpha-flagged triangles and spheres keep one reference.
TEST(Bvh, SpatialSplitsKeepEveryHitAndReferenceTheWholeTriangle) {
  Rng rng(7);
  std::vector<gpu::GpuPrim> input = soup(rng, 1500, 60, 10.0f, 0.3f);
  for (int i = 0; i < 300; ++i) {  // long slivers across the scene
    vec3 a = rng.inBox(10.0f), b = rng.inBox(10.0f);
    input.push_back(triangle(a, b, a + 0.4f * rng.dir(), static_cast<uint32_t>(input.size())));
  }
  for (int i = 0; i < 20; ++i) {  // alpha-tested slivers: never split
    vec3 a = rng.inBox(10.0f), b = rng.inBox(10.0f);
    gpu::GpuPrim p = triangle(a, b, a + 0.4f * rng.dir(), static_cast<uint32_t>(input.size()));
    p.kindMaterial |= gpu::kPrimFlagAlpha;
    input.push_back(p);
  }
  bvh::BvhBuildOptions opt;
  opt.spatialSplitBudget = 0.5f;
  bvh::Bvh b = bvh::buildBvh(input, opt);
  EXPECT_GT(b.stats.spatialSplits, 0u);
  EXPECT_GT(b.prims.size(), input.size());
  EXPECT_LE(b.prims.size(), input.size() + input.size() / 2);
  EXPECT_EQ(b.stats.references, b.prims.size());
  std::vector<int> refs(input.size(), 0);
  for (const gpu::GpuPrim& p : b.prims) {
    ASSERT_LT(p.original, input.size());
    ++refs[p.original];
    gpu::GpuPrim q = p;
    q.kindMaterial &= ~gpu::kPrimFlagLast;  // where its leaf ends
    EXPECT_EQ(std::memcmp(&q, &input[p.original], sizeof q), 0) << "a reference is the whole primitive";
  }
  for (size_t i = 0; i < input.size(); ++i) {
    EXPECT_GE(refs[i], 1) << "primitive " << i << " lost";
    bool single = bvh::isSpherePrim(input[i]) || (input[i].kindMaterial & gpu::kPrimFlagAlpha);
    if (single) {
      EXPECT_EQ(refs[i], 1) << "primitive " << i << " must not be split";
    }
  }
  compareWithBruteForce(b, input, 10.0f, 3000, 77);
  // The same hits (t) as the tree without splits, on the device's arrays too.
  bvh::Bvh plain = bvh::buildBvh(input, {});
  EXPECT_LT(b.stats.sahCost, plain.stats.sahCost);
  Rng rays(78);
  for (int i = 0; i < 2000; ++i) {
    bvh::Ray r = randomRay(rays, 10.0f);
    bvh::Hit x = bvh::closestHit(b.wide, b.prims, r, 0.0f, 3e38f), y = bvh::closestHit(plain, r, 0.0f, 3e38f);
    ASSERT_EQ(x.hit, y.hit) << "ray " << i;
    ASSERT_EQ(x.t, y.t) << "ray " << i;
  }
}

TEST(Bvh, OptionsAreHonoured) {
  Rng rng(2);
  auto prims = soup(rng, 5000, 0, 10.0f, 0.2f);
  for (int leaf : {1, 2, 8}) {
    bvh::BvhBuildOptions opt;
    opt.maxLeafSize = leaf;
    opt.bins = leaf == 8 ? 32 : 8;
    bvh::Bvh b = bvh::buildBvh(prims, opt);
    checkTree(b, opt, prims.size());
  }
  // A depth bound that forces leaves above maxLeafSize: still every primitive once.
  bvh::BvhBuildOptions tight;
  tight.maxDepth = 8;
  bvh::Bvh b = bvh::buildBvh(prims, tight);
  checkTree(b, tight, prims.size(), true);
  compareWithBruteForce(b, prims, 10.0f, 300, 7);
  // Tighter still, leaves beyond 64 primitives (a leaf's length is its primitives' business,
  // kPrimFlagLast, not the wide node's): the same hits.
  tight.maxDepth = 5;
  bvh::Bvh deep = bvh::buildBvh(prims, tight);
  EXPECT_GT(deep.stats.leafSizes.size(), 65u);
  checkTree(deep, tight, prims.size(), true);
  compareWithBruteForce(deep, prims, 10.0f, 300, 8);
}

// A distribution on which greedy SAH peels off one primitive per level (sizes growing
// geometrically): the depth bound must still hold.
TEST(Bvh, DepthBoundHoldsOnAdversarialInput) {
  std::vector<gpu::GpuPrim> prims;
  float x = 1.0f;
  for (uint32_t i = 0; i < 3000; ++i) {
    x *= 1.02f;
    prims.push_back(triangle(vec3(x, 0, 0), vec3(x * 1.01f, 1, 0), vec3(x, 0, 1), i));
  }
  for (uint32_t i = 0; i < 2000; ++i) {
    float s = std::pow(1.05f, static_cast<float>(i % 400));
    prims.push_back(
        sphere(vec3(0.0f, 0.0f, static_cast<float>(i) * 1e-3f), s, static_cast<uint32_t>(prims.size())));
  }
  bvh::BvhBuildOptions opt;
  bvh::Bvh b = bvh::buildBvh(prims, opt);
  checkTree(b, opt, prims.size());
  EXPECT_LE(b.stats.depth, opt.maxDepth);
  compareWithBruteForce(b, prims, 20.0f, 500, 9);
}

TEST(Bvh, DegenerateInputs) {
  bvh::BvhBuildOptions opt;
  // 10,000 identical triangles: all centroids equal, median splits by index.
  {
    std::vector<gpu::GpuPrim> prims;
    for (uint32_t i = 0; i < 10000; ++i)
      prims.push_back(triangle(vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0), i));
    auto t0 = std::chrono::steady_clock::now();
    bvh::Bvh b = bvh::buildBvh(prims, opt);
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(ms, 1000.0);
    checkTree(b, opt, prims.size());
    EXPECT_GT(b.stats.medianSplits, 0u);
    bvh::Hit h = bvh::closestHit(b, {vec3(0.2f, 0.2f, 1.0f), vec3(0, 0, -1)}, 0.0f, 3e38f);
    EXPECT_TRUE(h.hit);
    EXPECT_FLOAT_EQ(h.t, 1.0f);
  }
  // Concentric spheres: equal centroids, nested boxes.
  {
    std::vector<gpu::GpuPrim> prims;
    for (uint32_t i = 0; i < 100; ++i)
      prims.push_back(sphere(vec3(1, 2, 3), 1.0f + static_cast<float>(i), i));
    bvh::Bvh b = bvh::buildBvh(prims, opt);
    checkTree(b, opt, prims.size());
    bvh::Hit h = bvh::closestHit(b, {vec3(1, 2, 3), vec3(1, 0, 0)}, 0.0f, 3e38f);
    EXPECT_TRUE(h.hit);
    EXPECT_FLOAT_EQ(h.t, 1.0f);
  }
  // Zero-area triangles are dropped by primsFromScene and counted.
  {
    whitted::Scene s;
    whitted::Mesh m;
    m.positions = {vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0), vec3(2, 0, 0)};
    m.indices = {{0, 1, 2}, {0, 1, 3}, {0, 0, 0}, {1, 1, 2}, {2, 1, 0}};
    s.meshes.push_back(m);
    std::vector<gpu::GpuTriShading> shading;
    uint32_t dropped = 0;
    auto prims = bvh::primsFromScene(s, &shading, &dropped);
    EXPECT_EQ(prims.size(), 2u);
    EXPECT_EQ(dropped, 3u);
    EXPECT_TRUE(shading.empty());
    EXPECT_EQ(prims[0].id, 0xffffffffu);
    bvh::Bvh b = bvh::buildSceneBvh(s, opt);
    EXPECT_EQ(b.stats.droppedTriangles, 3u);
    checkTree(b, opt, 2);
  }
  // A single triangle and a single sphere: a root leaf (child b empty).
  {
    bvh::Bvh b = bvh::buildBvh({triangle(vec3(-1, -1, 0), vec3(1, -1, 0), vec3(0, 1, 0), 0)}, opt);
    checkTree(b, opt, 1);
    ASSERT_EQ(b.nodes.size(), 1u);
    EXPECT_EQ(b.nodes[0].aCount, 1u);
    EXPECT_GT(b.nodes[0].bMin.x, b.nodes[0].bMax.x);
    bvh::Hit h = bvh::closestHit(b, {vec3(0, 0, 5), vec3(0, 0, -1)}, 0.0f, 3e38f);
    EXPECT_TRUE(h.hit);
    EXPECT_FLOAT_EQ(h.t, 5.0f);
    EXPECT_EQ(bvh::shadowQuery(b, vec3(0, 0, 5), vec3(0, 0, -1), 10.0f, 0.0f, false), 0.0f);
    EXPECT_EQ(bvh::shadowQuery(b, vec3(0, 0, 5), vec3(0, 0, -1), 4.0f, 0.0f, false), 1.0f);
    bvh::Bvh s = bvh::buildBvh({sphere(vec3(0, 0, 0), 2.0f, 0)}, opt);
    checkTree(s, opt, 1);
    h = bvh::closestHit(s, {vec3(0, 0, 5), vec3(0, 0, -1)}, 0.0f, 3e38f);
    EXPECT_TRUE(h.hit);
    EXPECT_FLOAT_EQ(h.t, 3.0f);
  }
  // Empty scene: a valid tree (one node, both children empty) that misses everything.
  {
    bvh::Bvh b = bvh::buildBvh({}, opt);
    checkTree(b, opt, 0);
    ASSERT_EQ(b.nodes.size(), 1u);
    Rng rng(3);
    for (int i = 0; i < 100; ++i) {
      bvh::Ray r{rng.inBox(10.0f), rng.dir()};
      EXPECT_FALSE(bvh::closestHit(b, r, 0.0f, 3e38f).hit);
      EXPECT_EQ(bvh::shadowQuery(b, r.origin, r.dir, 100.0f, 1.0f, true), 1.0f);
    }
    EXPECT_EQ(b.stats.sahCost, 0.0);
  }
}

TEST(Bvh, PrimsFromSceneEncoding) {
  whitted::Scene s;
  whitted::Mesh flat;
  flat.positions = {vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0)};
  flat.indices = {{0, 1, 2}};
  flat.material = 3;
  whitted::Mesh smooth = flat;
  smooth.normals = {vec3(0, 0, 1), vec3(0, 0, 1), vec3(0, 1, 0)};
  smooth.uvs = {glm::vec2(0.1f, 0.2f), glm::vec2(0.3f, 0.4f), glm::vec2(0.5f, 0.6f)};
  smooth.material = 1;
  s.meshes = {flat, smooth};
  s.spheres.push_back({vec3(5, 6, 7), 0.5f, 2});
  std::vector<gpu::GpuTriShading> shading;
  auto prims = bvh::primsFromScene(s, &shading);
  ASSERT_EQ(prims.size(), 3u);
  EXPECT_EQ(prims[0].kindMaterial, (gpu::kPrimTriangle << 24) | 3u);
  EXPECT_EQ(prims[0].id, 0xffffffffu);
  EXPECT_EQ(prims[1].kindMaterial, (gpu::kPrimTriangle << 24) | 1u);
  ASSERT_EQ(prims[1].id, 0u);
  ASSERT_EQ(shading.size(), 1u);
  EXPECT_EQ(shading[0].n2u1, glm::vec4(0, 1, 0, 0.3f));
  EXPECT_EQ(glm::vec3(shading[0].v1u2v2), glm::vec3(0.4f, 0.5f, 0.6f));
  uint32_t extra;  // no TEXCOORD_1, tangents or colours: no GpuTriExtra record
  std::memcpy(&extra, &shading[0].v1u2v2.w, 4);
  EXPECT_EQ(extra, 0xffffffffu);
  EXPECT_EQ(prims[2].kindMaterial, (gpu::kPrimSphere << 24) | 2u);
  EXPECT_EQ(prims[2].p0, vec3(5, 6, 7));
  EXPECT_EQ(prims[2].p1.x, 0.5f);
  EXPECT_EQ(prims[2].id, 0u);
  for (uint32_t i = 0; i < 3; ++i) EXPECT_EQ(prims[i].original, i);
}

// A generated mesh of about one million triangles and a 5-million-triangle soup build in
// reasonable time (figures printed for the performance notes; ~1.4 s and ~13 s single-threaded
// on the 2-core development VM).
// The parallel build (BvhBuildOptions::threads) makes the same tree, byte for byte, whatever the
// number of threads: above kTaskRefs (16384) references a node's second child is a task, here
// on a few of them, and with spatial splits sharing out their budget among tasks.
TEST(Bvh, SameTreeForAnyThreadCount) {
  Rng rng(21);
  std::vector<gpu::GpuPrim> input = soup(rng, 36000, 8000, 50.0f, 0.8f);
  for (int i = 0; i < 1000; ++i) {  // slivers, for spatial splits
    vec3 a = rng.inBox(50.0f), b = rng.inBox(50.0f);
    input.push_back(triangle(a, b, a + 0.4f * rng.dir(), static_cast<uint32_t>(input.size())));
  }
  bvh::BvhBuildOptions opt;
  opt.spatialSplitBudget = 0.3f;
  opt.threads = 1;
  bvh::Bvh one = bvh::buildBvh(input, opt);
  EXPECT_GT(one.stats.spatialSplits, 0u);
  EXPECT_GT(one.prims.size(), input.size());
  compareWithBruteForce(one, input, 50.0f, 300, 22);
  auto bytes = [](const auto& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof v[0]);
  };
  for (int threads : {2, 5}) {
    opt.threads = threads;
    bvh::Bvh many = bvh::buildBvh(input, opt);
    EXPECT_TRUE(bytes(many.nodes) == bytes(one.nodes)) << threads << " threads: binary nodes differ";
    EXPECT_TRUE(bytes(many.wide) == bytes(one.wide)) << threads << " threads: wide nodes differ";
    EXPECT_TRUE(bytes(many.prims) == bytes(one.prims)) << threads << " threads: leaf order differs";
    EXPECT_EQ(many.stats.leafCount, one.stats.leafCount);
    EXPECT_EQ(many.stats.leafSizes, one.stats.leafSizes);
    EXPECT_EQ(many.stats.spatialSplits, one.stats.spatialSplits);
    EXPECT_EQ(many.stats.depth, one.stats.depth);
  }
  // Spheres only: no spatial splits, leaf order made in place.
  std::vector<gpu::GpuPrim> balls = soup(rng, 0, 40000, 50.0f, 0.5f);
  opt.threads = 1;
  bvh::Bvh a = bvh::buildBvh(balls, opt);
  opt.threads = 4;
  bvh::Bvh b = bvh::buildBvh(balls, opt);
  EXPECT_EQ(a.stats.spatialSplits, 0u);
  EXPECT_TRUE(bytes(a.wide) == bytes(b.wide) && bytes(a.prims) == bytes(b.prims));
  checkTree(b, opt, balls.size());
  compareWithBruteForce(b, balls, 50.0f, 300, 23);
}

// buildSceneBvh makes its primitives from the scene where the build needs them; the tree, the
// leaf order, the shading records and the objects are those of the same build over the held
// array of primsFromScene: meshes that drop triangles (one all of them), shading records with
// and without GpuTriExtra, spheres after the meshes, spatial splits, on 1 and 3 threads.
TEST(Bvh, SceneBuildMadeOnTheWayIsTheHeldArraysBuild) {
  Rng rng(31);
  whitted::Scene s;
  s.materials.resize(3);
  auto mesh = [&](size_t tris, float size, uint32_t material) {
    whitted::Mesh m;
    m.material = material;
    for (size_t t = 0; t < tris; ++t) {
      vec3 c = rng.inBox(20.0f);
      for (int k = 0; k < 3; ++k) m.positions.push_back(c + size * rng.inBox(1.0f));
      m.indices.push_back(glm::uvec3(3 * t, 3 * t + 1, 3 * t + 2));
    }
    return m;
  };
  whitted::Mesh a = mesh(6000, 2.0f, 0);
  for (size_t t = 100; t < a.indices.size(); t += 97) a.indices[t].y = a.indices[t].x;  // zero area
  whitted::Mesh none = mesh(5, 1.0f, 1);
  for (glm::uvec3& t : none.indices) t = glm::uvec3(t.x);
  whitted::Mesh smooth = mesh(4000, 3.0f, 2);
  for (size_t i = 0; i < smooth.positions.size(); ++i) {
    smooth.normals.push_back(rng.dir());
    smooth.uvs.push_back(glm::vec2(rng.uni(0, 1), rng.uni(0, 1)));
  }
  smooth.indices[7].z = 999999;  // out of range: dropped
  whitted::Mesh tangents = mesh(3000, 1.5f, 1);
  for (size_t i = 0; i < tangents.positions.size(); ++i)
    tangents.tangents.push_back(glm::vec4(rng.dir(), 1.0f));
  tangents.indices[0] = glm::uvec3(0, 0, 1);  // the first triangle dropped
  s.meshes = {a, none, smooth, tangents};
  for (int i = 0; i < 2000; ++i) s.spheres.push_back({rng.inBox(20.0f), rng.uni(0.1f, 1.0f), 1});
  std::vector<gpu::GpuTriShading> heldShading;
  std::vector<uint32_t> objectOf;
  uint32_t dropped = 0;
  const auto held = bvh::primsFromScene(s, &heldShading, &dropped, &objectOf);
  EXPECT_EQ(dropped, 6000u / 97 + 5 + 1 + 1);
  // The primitives themselves, against the scene triangle by triangle (kept: indices in range,
  // the edges' cross product not zero), then the spheres.
  std::vector<std::pair<uint32_t, glm::uvec3>> kept;
  for (uint32_t m = 0; m < s.meshes.size(); ++m)
    for (const glm::uvec3& t : s.meshes[m].indices) {
      const auto& p = s.meshes[m].positions;
      if (t.x >= p.size() || t.y >= p.size() || t.z >= p.size()) continue;
      glm::dvec3 c =
          glm::cross(glm::dvec3(p[t.y]) - glm::dvec3(p[t.x]), glm::dvec3(p[t.z]) - glm::dvec3(p[t.x]));
      if (c != glm::dvec3(0.0)) kept.push_back({m, t});
    }
  ASSERT_EQ(held.size(), kept.size() + s.spheres.size());
  for (size_t i = 0; i < kept.size(); ++i) {
    const whitted::Mesh& m = s.meshes[kept[i].first];
    const glm::uvec3 t = kept[i].second;
    const gpu::GpuPrim& p = held[i];
    ASSERT_TRUE(p.p0 == m.positions[t.x] && p.p1 == m.positions[t.y] && p.p2 == m.positions[t.z]) << i;
    ASSERT_EQ(objectOf[i], kept[i].first) << i;
    ASSERT_EQ(p.original, i);
    if (m.normals.empty() && m.tangents.empty()) {
      ASSERT_EQ(p.id, 0xffffffffu) << i;
      continue;
    }
    ASSERT_LT(p.id, heldShading.size()) << i;
    const gpu::GpuTriShading& r = heldShading[p.id];
    if (!m.normals.empty()) {
      ASSERT_EQ(vec3(r.n2u1), m.normals[t.z]) << i;
      ASSERT_EQ(r.n0u0.w, m.uvs[t.x].x) << i;
    }
    if (!m.tangents.empty()) {
      ASSERT_LT(p.id + 2, heldShading.size()) << i;
      gpu::GpuTriExtra e;
      std::memcpy(&e, &heldShading[p.id + 1], sizeof e);
      ASSERT_EQ(e.t1, m.tangents[t.y]) << i;
    }
  }
  for (size_t k = 0; k < s.spheres.size(); ++k) {
    const gpu::GpuPrim& p = held[kept.size() + k];
    ASSERT_TRUE(p.p0 == s.spheres[k].center && p.p1.x == s.spheres[k].radius && p.id == k) << k;
    ASSERT_EQ(objectOf[kept.size() + k], s.meshes.size() + k);
  }
  auto bytes = [](const auto& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof v[0]);
  };
  for (int threads : {1, 3}) {
    bvh::BvhBuildOptions opt;
    opt.spatialSplitBudget = 0.5f;
    opt.threads = threads;
    bvh::Bvh want = bvh::buildBvh(held, opt);
    bvh::Bvh got = bvh::buildSceneBvh(s, opt);
    EXPECT_GT(got.stats.spatialSplits, 0u);
    EXPECT_EQ(got.stats.droppedTriangles, dropped);
    EXPECT_TRUE(bytes(got.nodes) == bytes(want.nodes)) << threads << " threads: binary nodes differ";
    EXPECT_TRUE(bytes(got.wide) == bytes(want.wide)) << threads << " threads: wide nodes differ";
    EXPECT_TRUE(bytes(got.prims) == bytes(want.prims)) << threads << " threads: leaf order differs";
    EXPECT_TRUE(bytes(got.shading) == bytes(heldShading)) << threads << " threads: shading differs";
    ASSERT_EQ(got.objects.size(), got.prims.size());
    for (size_t i = 0; i < got.prims.size(); ++i)
      ASSERT_EQ(got.objects[i], objectOf[got.prims[i].original]) << "reference " << i;
  }
}

TEST(Bvh, MillionTriangleMeshBuildsAndTraces) {
  auto mesh = bumpySphere(700, 720, vec3(0.0f), 10.0f);  // ~1.0M triangles
  bvh::Bvh b = bvh::buildBvh(mesh, {});
  std::printf("bvh: %zu-triangle mesh: %.0f ms, %u nodes, depth %u, SAH %.1f\n", mesh.size(), b.stats.buildMs,
              b.stats.nodeCount, b.stats.depth, b.stats.sahCost);
  EXPECT_LE(b.stats.depth, gpu::kBvhMaxDepth);
  Rng rng(11);
  for (int i = 0; i < 200; ++i) {
    bvh::Ray r{rng.inBox(20.0f), vec3(0.0f)};
    r.dir = glm::normalize(rng.inBox(5.0f) - r.origin);
    bvh::Hit a = bvh::closestHit(b, r, 0.0f, 3e38f);
    EXPECT_TRUE(a.hit);
  }
}

// Its own ctest entry with the label `slow` (CMakeLists.txt: 13 s unloaded, 30 s and more while
// the 2-core machine is busy), left out of the sanitizer pass with the other slow tests:
//   ctest --test-dir build -L slow      or      build/test_cpu --gtest_filter='BvhSlow.*'
TEST(BvhSlow, FiveMillionTrianglesBuild) {
  Rng big(12);
  auto prims = soup(big, 5000000, 0, 100.0f, 0.05f);
  auto t0 = std::chrono::steady_clock::now();
  bvh::Bvh b5 = bvh::buildBvh(std::move(prims), {});
  double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("bvh: 5M-triangle soup: %.0f ms, %u nodes, depth %u, SAH %.1f\n", ms, b5.stats.nodeCount,
              b5.stats.depth, b5.stats.sahCost);
  EXPECT_EQ(b5.prims.size(), 5000000u);
  EXPECT_LE(b5.stats.depth, gpu::kBvhMaxDepth);
  EXPECT_LT(ms, 120000.0);
}

}  // namespace
