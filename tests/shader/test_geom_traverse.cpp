// Device BVH traversal (shaders/lib/traverse.glsl) against the CPU reference traversal
// (src/bvh/traverse.cpp) over the same uploaded arrays.
//
// Needs the test_shaders target to link whitted_bvh; CMakeLists.txt must add
//   target_link_libraries(test_shaders PRIVATE whitted_bvh)
//   target_compile_definitions(test_shaders PRIVATE WHITTED_SHADER_TESTS_HAVE_BVH)
// Until then this file compiles to nothing, so the build never breaks.
//
// Tolerances: the loops are the same statement for statement, and the intersection functions
// agree bit for bit on IEEE devices, so the closest hit must name the same primitive with t
// within 1e-5 relative on >= 99.9% of the rays (0.1% for rays through shared edges, where one
// ULP of division may pick the other triangle at the same t), and shadow terms within 1e-4.
#ifdef WHITTED_SHADER_TESTS_HAVE_BVH
#include <cmath>
#include <random>
#include <vector>

#include "bvh/bvh.h"
#include "harness.h"

namespace {

using ShaderTraverse = whitted::test::GpuTest;
using glm::vec3;
using glm::vec4;
namespace bvh = whitted::bvh;

struct TraverseIn {
  vec4 origin;
  vec4 dir;
  vec4 light;
};
struct TraverseOut {
  vec4 hit;
  glm::uvec4 prim;
  vec4 shadow;
};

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

gpu::GpuPrim prim(uint32_t kind, vec3 a, vec3 b, vec3 c, uint32_t original) {
  gpu::GpuPrim p{};
  p.p0 = a;
  p.p1 = b;
  p.p2 = c;
  p.kindMaterial = kind << 24;
  p.id = original;
  p.original = original;
  return p;
}

// Random triangles and spheres plus a closed procedural mesh (a tessellated torus) whose
// shared edges and vertices the rays cross.
std::vector<gpu::GpuPrim> makeScene(Rng& rng) {
  std::vector<gpu::GpuPrim> out;
  auto n = [&] { return static_cast<uint32_t>(out.size()); };
  for (int i = 0; i < 3000; ++i) {
    vec3 c = rng.inBox(10.0f);
    out.push_back(
        prim(gpu::kPrimTriangle, c + 0.6f * rng.dir(), c + 0.6f * rng.dir(), c + 0.6f * rng.dir(), n()));
  }
  for (int i = 0; i < 300; ++i)
    out.push_back(prim(gpu::kPrimSphere, rng.inBox(10.0f), vec3(rng.uni(0.1f, 1.0f), 0, 0), vec3(0.0f), n()));
  const int rings = 60, segs = 40;
  auto torus = [](int i, int j) {
    float u = 6.2831853f * static_cast<float>(i % rings) / rings;
    float v = 6.2831853f * static_cast<float>(j % segs) / segs;
    return vec3((4.0f + 1.5f * std::cos(v)) * std::cos(u), 1.5f * std::sin(v),
                (4.0f + 1.5f * std::cos(v)) * std::sin(u));
  };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segs; ++j) {
      out.push_back(prim(gpu::kPrimTriangle, torus(i, j), torus(i + 1, j), torus(i + 1, j + 1), n()));
      out.push_back(prim(gpu::kPrimTriangle, torus(i, j), torus(i + 1, j + 1), torus(i, j + 1), n()));
    }
  return out;
}

// Traces random rays (closest hits and hard and soft shadows) through tree `b` with shader
// `shader` reading the primitive array at `primsAddress`, and checks every answer against the
// CPU reference traversal over b.prims.
void expectDeviceMatchesCpu(const bvh::Bvh& b, const char* shader, uint64_t primsAddress, Rng& rng) {
  auto nodes = whitted::test::uploadForTest(b.wide);
  whitted::test::HarnessPush push;
  push.extra[0] = nodes.address;
  push.extra[1] = primsAddress;
  std::vector<TraverseIn> in;
  for (int i = 0; i < 16000; ++i) {
    vec3 o = rng.inBox(14.0f);
    vec3 d = (i % 2) ? rng.dir() : glm::normalize(rng.inBox(6.0f) - o);
    if (i % 16 == 0) {  // axis-parallel
      d = vec3(0.0f);
      d[i % 3] = (i % 32) ? 1.0f : -1.0f;
    }
    float tMax = (i % 7 == 0) ? rng.uni(0.0f, 10.0f) : 3e38f;
    in.push_back({vec4(o, tMax), vec4(d, rng.uni(0.5f, 25.0f)), vec4(rng.uni(0.0f, 1.5f), 0, 0, 0)});
  }
  auto dev = whitted::test::runShader<TraverseIn, TraverseOut>(shader, in, push);
  size_t mismatch = 0, hits = 0, shadowBad = 0, penumbra = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    bvh::Ray r{vec3(in[i].origin), vec3(in[i].dir)};
    bvh::Hit c = bvh::closestHit(b, r, 0.0f, in[i].origin.w);
    bool dh = dev[i].hit.x != 0.0f;
    if (c.hit) ++hits;
    bool same = dh == c.hit &&
                (!c.hit || (dev[i].prim.x == c.prim && whitted::test::near(dev[i].hit.y, c.t, 1e-5f, 0.0f)));
    if (!same && ++mismatch <= 5)
      ADD_FAILURE() << "ray " << i << ": device " << dh << " t " << dev[i].hit.y << " prim " << dev[i].prim.x
                    << ", cpu " << c.hit << " t " << c.t << " prim " << c.prim;
    float hard = bvh::shadowQuery(b, r.origin, r.dir, in[i].dir.w, in[i].light.x, false);
    float soft = bvh::shadowQuery(b, r.origin, r.dir, in[i].dir.w, in[i].light.x, true);
    if (soft > 0.0f && soft < 1.0f) ++penumbra;
    if (std::fabs(dev[i].shadow.x - hard) > 1e-4f || std::fabs(dev[i].shadow.y - soft) > 1e-4f) {
      if (++shadowBad <= 5)
        ADD_FAILURE() << "shadow " << i << ": device " << dev[i].shadow.x << " " << dev[i].shadow.y
                      << ", cpu " << hard << " " << soft;
    }
  }
  EXPECT_LE(mismatch, in.size() / 1000);
  EXPECT_LE(shadowBad, in.size() / 1000);
  EXPECT_GT(hits, in.size() / 3);
  EXPECT_GT(penumbra, in.size() / 50);
}

TEST_F(ShaderTraverse, DeviceTraversalMatchesCpuReference) {
  Rng rng(31337);
  bvh::Bvh b = bvh::buildBvh(makeScene(rng), {});
  auto prims = whitted::test::uploadForTest(b.prims);
  expectDeviceMatchesCpu(b, "test_traverse", prims.address, rng);
}

// Spheres alone as GpuSphere texels (gpu_types.h, kFeatureCompactSpheres): the leaves end where
// the radius is negative, with leaves of several spheres (--bvh-leaf 8 and dense clusters).
TEST_F(ShaderTraverse, CompactSpheresMatchCpuReference) {
  Rng rng(4242);
  std::vector<gpu::GpuPrim> spheres;
  for (uint32_t i = 0; i < 4000; ++i) {
    vec3 c = i < 1000 ? rng.inBox(1.0f) : rng.inBox(10.0f);  // a dense cluster among the rest
    spheres.push_back(prim(gpu::kPrimSphere, c, vec3(rng.uni(0.05f, 0.8f), 0, 0), vec3(0.0f), i));
  }
  bvh::BvhBuildOptions o;
  o.maxLeafSize = 8;
  bvh::Bvh b = bvh::buildBvh(spheres, o);
  std::vector<gpu::GpuSphere> packed;
  size_t multi = 0;
  for (const gpu::GpuPrim& p : b.prims) packed.push_back(bvh::compactSphere(p));
  for (size_t i = 1; i < packed.size(); ++i) multi += packed[i - 1].radius > 0.0f ? 1 : 0;
  EXPECT_GT(multi, 0u) << "no leaf holds two spheres";
  auto prims = whitted::test::uploadForTest(packed);
  expectDeviceMatchesCpu(b, "test_traverse_compact", prims.address, rng);
}

// A two-level tree (gpu_types.h, kFeatureInstances): 40 instances of two meshes under rotations
// and non-uniform scales, with the world's own triangles and spheres, entered and left by the
// device's traversal as by the CPU twin (the hits named by the same primitive and t).
TEST_F(ShaderTraverse, TwoLevelTreeMatchesCpuReference) {
  Rng rng(2718);
  whitted::Scene scene;
  scene.materials.resize(1);
  for (int m = 0; m < 2; ++m) {
    whitted::Mesh mesh;
    for (int i = 0; i < 60 * (m + 1); ++i) {
      vec3 c = rng.inBox(1.0f);
      uint32_t b = static_cast<uint32_t>(mesh.positions.size());
      for (int k = 0; k < 3; ++k) mesh.positions.push_back(c + 0.3f * rng.dir());
      mesh.indices.push_back({b, b + 1, b + 2});
    }
    scene.instanceMeshes.push_back(mesh);
  }
  for (int i = 0; i < 40; ++i) {
    glm::mat4 m(1.0f);
    vec3 axis = rng.dir(), t = rng.inBox(9.0f);
    float a = rng.uni(0.0f, 6.28f), c = std::cos(a), s = std::sin(a);
    // Rodrigues' rotation, then a non-uniform scale, then the translation.
    glm::mat3 k(0.0f, axis.z, -axis.y, -axis.z, 0.0f, axis.x, axis.y, -axis.x, 0.0f);
    glm::mat3 r = glm::mat3(1.0f) + s * k + (1.0f - c) * k * k;
    glm::mat3 rs = r * glm::mat3(glm::vec3(rng.uni(0.4f, 2.0f), 0, 0), glm::vec3(0, rng.uni(0.4f, 2.0f), 0),
                                 glm::vec3(0, 0, rng.uni(0.4f, 2.0f)));
    m = glm::mat4(rs);
    m[3] = vec4(t, 1.0f);
    scene.instances.push_back({static_cast<uint32_t>(i % 2), m});
  }
  whitted::Mesh floor;
  floor.positions = {{-12, -9, -12}, {12, -9, -12}, {12, -9, 12}, {-12, -9, 12}};
  floor.indices = {{0, 2, 1}, {0, 3, 2}};
  scene.meshes.push_back(floor);
  for (int i = 0; i < 30; ++i) scene.spheres.push_back({rng.inBox(9.0f), rng.uni(0.1f, 0.8f), 0});
  bvh::Bvh b = bvh::buildTwoLevelBvh(scene, {}, nullptr);
  ASSERT_TRUE(b.twoLevel);
  ASSERT_EQ(b.instances, 40u);
  auto prims = whitted::test::uploadForTest(b.prims);
  expectDeviceMatchesCpu(b, "test_traverse_two_level", prims.address, rng);
}

// An empty tree and a root leaf traverse without reading past the arrays.
TEST_F(ShaderTraverse, EmptyTreeAndRootLeaf) {
  for (size_t count : {size_t(0), size_t(1), size_t(3)}) {
    std::vector<gpu::GpuPrim> p;
    for (size_t k = 0; k < count; ++k)
      p.push_back(prim(gpu::kPrimTriangle, vec3(-1, -1, -float(k)), vec3(1, -1, -float(k)),
                       vec3(0, 1, -float(k)), static_cast<uint32_t>(k)));
    bvh::Bvh b = bvh::buildBvh(p, {});
    auto nodes = whitted::test::uploadForTest(b.wide);
    auto prims = whitted::test::uploadForTest(b.prims.empty() ? std::vector<gpu::GpuPrim>(1) : b.prims);
    whitted::test::HarnessPush push;
    push.extra[0] = nodes.address;
    push.extra[1] = prims.address;
    std::vector<TraverseIn> in(64, {vec4(0, 0, 5, 3e38f), vec4(0, 0, -1, 100), vec4(0.5f, 0, 0, 0)});
    auto dev = whitted::test::runShader<TraverseIn, TraverseOut>("test_traverse", in, push);
    for (const auto& o : dev) {
      EXPECT_EQ(o.hit.x != 0.0f, count > 0);
      if (count > 0) {
        EXPECT_FLOAT_EQ(o.hit.y, 5.0f);
      }
      EXPECT_EQ(o.shadow.x, count > 0 ? 0.0f : 1.0f);
    }
  }
}

}  // namespace
#endif  // WHITTED_SHADER_TESTS_HAVE_BVH
