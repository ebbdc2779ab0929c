// Scene -> GpuPrim conversion (see bvh.h for the encoding) and the one-call scene build.
#include <chrono>
#include <cmath>
#include <cstring>

#include <glm/gtc/packing.hpp>

#include "bvh/bvh.h"
#include "util/memory.h"

namespace whitted::bvh {

namespace {

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

uint32_t kindMaterial(uint32_t kind, uint32_t material) { return kind << 24 | (material & 0xffffffu); }

// The triangle flags a material asks for (gpu_types.h, kPrimFlag*): glTF faces that are not
// double-sided are culled from behind (but never a transmissive one: its inside is seen
// through it), and MASK and BLEND faces are alpha-tested by the traversal.
uint32_t triangleFlags(const Scene& scene, uint32_t material) {
  if (material >= scene.materials.size() || !scene.materials[material].pbr) return 0;
  const PbrMaterial& g = scene.materials[material].gltf;
  uint32_t f = 0;
  if (!g.doubleSided && g.transmission <= 0.0f) f |= gpu::kPrimFlagSingleSided;
  if (g.alphaMode != AlphaMode::Opaque) f |= gpu::kPrimFlagAlpha;
  return f;
}

uint32_t packHalves(glm::vec2 v) { return glm::packHalf2x16(v); }

}  // namespace

uint32_t appendMeshPrims(const Scene& scene, const Mesh& mesh, uint32_t object,
                         std::vector<gpu::GpuPrim>& prims, std::vector<gpu::GpuTriShading>* shading,
                         std::vector<uint32_t>* objects) {
  uint32_t dropped = 0;
  const Mesh& m = mesh;
  bool hasN = !m.normals.empty() && m.normals.size() == m.positions.size();
  bool hasUv = !m.uvs.empty() && m.uvs.size() == m.positions.size();
  bool hasUv1 = !m.uvs1.empty() && m.uvs1.size() == m.positions.size();
  bool hasT = !m.tangents.empty() && m.tangents.size() == m.positions.size();
  bool hasC = !m.colors.empty() && m.colors.size() == m.positions.size();
  bool extra = hasUv1 || hasT || hasC;
  uint32_t flags = triangleFlags(scene, m.material);
  for (const glm::uvec3& tri : m.indices) {
    if (tri.x >= m.positions.size() || tri.y >= m.positions.size() || tri.z >= m.positions.size()) {
      ++dropped;
      continue;
    }
    glm::vec3 p0 = m.positions[tri.x], p1 = m.positions[tri.y], p2 = m.positions[tri.z];
    glm::dvec3 n = glm::cross(glm::dvec3(p1) - glm::dvec3(p0), glm::dvec3(p2) - glm::dvec3(p0));
    if (!finite(p0) || !finite(p1) || !finite(p2) || (n.x == 0.0 && n.y == 0.0 && n.z == 0.0)) {
      ++dropped;
      continue;
    }
    gpu::GpuPrim p{};
    p.p0 = p0;
    p.p1 = p1;
    p.p2 = p2;
    p.kindMaterial = kindMaterial(gpu::kPrimTriangle, m.material) | flags;
    p.id = 0xffffffffu;
    p.original = static_cast<uint32_t>(prims.size());
    if ((hasN || hasUv || extra) && shading) {
      glm::vec3 ng = glm::vec3(glm::normalize(n));
      glm::vec3 n0 = hasN ? m.normals[tri.x] : ng, n1 = hasN ? m.normals[tri.y] : ng,
                n2 = hasN ? m.normals[tri.z] : ng;
      glm::vec2 t0 = hasUv ? m.uvs[tri.x] : glm::vec2(0.0f), t1 = hasUv ? m.uvs[tri.y] : glm::vec2(0.0f),
                t2 = hasUv ? m.uvs[tri.z] : glm::vec2(0.0f);
      gpu::GpuTriShading s;
      s.n0u0 = glm::vec4(n0, t0.x);
      s.n1v0 = glm::vec4(n1, t0.y);
      s.n2u1 = glm::vec4(n2, t1.x);
      uint32_t extraIndex = 0xffffffffu;
      s.v1u2v2 = glm::vec4(t1.y, t2.x, t2.y, 0.0f);
      p.id = static_cast<uint32_t>(shading->size());
      if (extra) extraIndex = p.id + 1;
      std::memcpy(&s.v1u2v2.w, &extraIndex, 4);
      shading->push_back(s);
      if (extra) {
        // GpuTriExtra: two more records of the array.
        gpu::GpuTriExtra e{};
        uint32_t bits = 0;
        if (hasT) {
          e.t0 = m.tangents[tri.x];
          e.t1 = m.tangents[tri.y];
          e.t2 = m.tangents[tri.z];
          bits |= gpu::kTriExtraTangents;
        }
        if (hasUv1) {
          e.uv1a = glm::vec4(m.uvs1[tri.x], m.uvs1[tri.y]);
          e.uv1b = glm::vec4(m.uvs1[tri.z], 0.0f, 0.0f);
          bits |= gpu::kTriExtraUv1;
        }
        std::memcpy(&e.uv1b.z, &bits, 4);
        if (hasC) {
          glm::vec4 c0 = m.colors[tri.x], c1 = m.colors[tri.y], c2 = m.colors[tri.z];
          e.c01 = glm::uvec4(packHalves({c0.x, c0.y}), packHalves({c0.z, c0.w}), packHalves({c1.x, c1.y}),
                             packHalves({c1.z, c1.w}));
          e.c2 = glm::uvec4(packHalves({c2.x, c2.y}), packHalves({c2.z, c2.w}), 0u, 0u);
          bits |= gpu::kTriExtraColors;
          std::memcpy(&e.uv1b.z, &bits, 4);
        }
        gpu::GpuTriShading halves[2];
        std::memcpy(halves, &e, sizeof e);
        shading->push_back(halves[0]);
        shading->push_back(halves[1]);
      }
    }
    if (objects) objects->push_back(object);
    prims.push_back(p);
  }
  return dropped;
}

namespace {

// Sphere i of the scene as the primitive at `original` (its index among the scene's primitives).
gpu::GpuPrim spherePrim(const Scene& scene, size_t i, size_t original) {
  const Sphere& s = scene.spheres[i];
  gpu::GpuPrim p{};
  p.p0 = s.center;
  p.p1 = glm::vec3(s.radius, 0.0f, 0.0f);
  p.kindMaterial = kindMaterial(gpu::kPrimSphere, s.material);
  p.id = static_cast<uint32_t>(i);
  p.original = static_cast<uint32_t>(original);
  return p;
}

}  // namespace

std::vector<gpu::GpuPrim> primsFromScene(const Scene& scene, std::vector<gpu::GpuTriShading>* shading,
                                         uint32_t* dropped, std::vector<uint32_t>* objects) {
  std::vector<gpu::GpuPrim> prims;
  reserveHuge(prims, scene.triangleCount() + scene.spheres.size());
  uint32_t droppedCount = 0;
  for (size_t mi = 0; mi < scene.meshes.size(); ++mi)
    droppedCount +=
        appendMeshPrims(scene, scene.meshes[mi], static_cast<uint32_t>(mi), prims, shading, objects);
  // The spheres, on every core (each record its own: the same array for any number of threads).
  const size_t base = prims.size(), objectBase = objects ? objects->size() : 0, count = scene.spheres.size();
  prims.resize(base + count);
  if (objects) objects->resize(objectBase + count);
  parallelChunks(count, 0, size_t(1) << 16, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      prims[base + i] = spherePrim(scene, i, base + i);
      if (objects) (*objects)[objectBase + i] = static_cast<uint32_t>(scene.meshes.size() + i);
    }
  });
  if (dropped) *dropped = droppedCount;
  return prims;
}

Bvh buildSceneBvh(const Scene& scene, const BvhBuildOptions& options) {
  auto start = std::chrono::steady_clock::now();
  std::vector<gpu::GpuTriShading> shading;
  uint32_t dropped = 0;
  Bvh bvh;
  if (scene.triangleCount() == 0) {
    // Spheres alone: made from the scene where the build needs them, not held (buildBvhMaking).
    bvh = buildBvhMaking(
        scene.spheres.size(), [&scene](size_t i) { return spherePrim(scene, i, i); }, options);
    const uint32_t meshes = static_cast<uint32_t>(scene.meshes.size());
    bvh.objects.resize(bvh.prims.size());
    parallelChunks(bvh.prims.size(), 0, size_t(1) << 16, [&](size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) bvh.objects[i] = meshes + bvh.prims[i].original;
    });
  } else {
    std::vector<uint32_t> objectOf;  // by original index
    auto prims = primsFromScene(scene, &shading, &dropped, &objectOf);
    bvh = buildBvh(std::move(prims), options);
    bvh.shading = std::move(shading);
    bvh.objects.resize(bvh.prims.size());
    for (size_t i = 0; i < bvh.prims.size(); ++i) bvh.objects[i] = objectOf[bvh.prims[i].original];
  }
  bvh.stats.droppedTriangles = dropped;
  bvh.stats.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return bvh;
}

}  // namespace whitted::bvh
