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

// What a mesh's triangles share: their flags, and which attributes their shading records have.
struct MeshAttributes {
  bool hasN, hasUv, hasUv1, hasT, hasC, extra;
  uint32_t kind;  // GpuPrim::kindMaterial: kPrimTriangle << 24 | material | flags
  MeshAttributes(const Scene& scene, const Mesh& m) {
    hasN = !m.normals.empty() && m.normals.size() == m.positions.size();
    hasUv = !m.uvs.empty() && m.uvs.size() == m.positions.size();
    hasUv1 = !m.uvs1.empty() && m.uvs1.size() == m.positions.size();
    hasT = !m.tangents.empty() && m.tangents.size() == m.positions.size();
    hasC = !m.colors.empty() && m.colors.size() == m.positions.size();
    extra = hasUv1 || hasT || hasC;
    kind = kindMaterial(gpu::kPrimTriangle, m.material) | triangleFlags(scene, m.material);
  }
  bool shaded() const { return hasN || hasUv || extra; }
  // Shading records a triangle takes: its GpuTriShading, and the two GpuTriExtra halves.
  uint32_t records() const { return shaded() ? (extra ? 3u : 1u) : 0u; }
};

// Whether a triangle of the mesh becomes a primitive: its indices in range, its vertices
// finite, its area (the edges' cross product, in double) not exactly zero. *n gets the cross
// product.
bool keptTriangle(const Mesh& m, const glm::uvec3& tri, glm::dvec3* n = nullptr) {
  if (tri.x >= m.positions.size() || tri.y >= m.positions.size() || tri.z >= m.positions.size()) return false;
  glm::vec3 p0 = m.positions[tri.x], p1 = m.positions[tri.y], p2 = m.positions[tri.z];
  glm::dvec3 c = glm::cross(glm::dvec3(p1) - glm::dvec3(p0), glm::dvec3(p2) - glm::dvec3(p0));
  if (n) *n = c;
  return finite(p0) && finite(p1) && finite(p2) && !(c.x == 0.0 && c.y == 0.0 && c.z == 0.0);
}

gpu::GpuPrim trianglePrim(const Mesh& m, const glm::uvec3& tri, uint32_t kindMaterial, uint32_t id,
                          uint32_t original) {
  gpu::GpuPrim p{};
  p.p0 = m.positions[tri.x];
  p.p1 = m.positions[tri.y];
  p.p2 = m.positions[tri.z];
  p.kindMaterial = kindMaterial;
  p.id = id;
  p.original = original;
  return p;
}

// Appends the shading records of a kept triangle (a.records() of them) whose edges' cross
// product is n.
void appendShading(const Mesh& m, const MeshAttributes& a, const glm::uvec3& tri, const glm::dvec3& n,
                   std::vector<gpu::GpuTriShading>& shading) {
  glm::vec3 ng = glm::vec3(glm::normalize(n));
  glm::vec3 n0 = a.hasN ? m.normals[tri.x] : ng, n1 = a.hasN ? m.normals[tri.y] : ng,
            n2 = a.hasN ? m.normals[tri.z] : ng;
  glm::vec2 t0 = a.hasUv ? m.uvs[tri.x] : glm::vec2(0.0f), t1 = a.hasUv ? m.uvs[tri.y] : glm::vec2(0.0f),
            t2 = a.hasUv ? m.uvs[tri.z] : glm::vec2(0.0f);
  gpu::GpuTriShading s;
  s.n0u0 = glm::vec4(n0, t0.x);
  s.n1v0 = glm::vec4(n1, t0.y);
  s.n2u1 = glm::vec4(n2, t1.x);
  uint32_t extraIndex = a.extra ? static_cast<uint32_t>(shading.size()) + 1 : 0xffffffffu;
  s.v1u2v2 = glm::vec4(t1.y, t2.x, t2.y, 0.0f);
  std::memcpy(&s.v1u2v2.w, &extraIndex, 4);
  shading.push_back(s);
  if (!a.extra) return;
  // GpuTriExtra: two more records of the array.
  gpu::GpuTriExtra e{};
  uint32_t bits = 0;
  if (a.hasT) {
    e.t0 = m.tangents[tri.x];
    e.t1 = m.tangents[tri.y];
    e.t2 = m.tangents[tri.z];
    bits |= gpu::kTriExtraTangents;
  }
  if (a.hasUv1) {
    e.uv1a = glm::vec4(m.uvs1[tri.x], m.uvs1[tri.y]);
    e.uv1b = glm::vec4(m.uvs1[tri.z], 0.0f, 0.0f);
    bits |= gpu::kTriExtraUv1;
  }
  if (a.hasC) {
    glm::vec4 c0 = m.colors[tri.x], c1 = m.colors[tri.y], c2 = m.colors[tri.z];
    e.c01 = glm::uvec4(packHalves({c0.x, c0.y}), packHalves({c0.z, c0.w}), packHalves({c1.x, c1.y}),
                       packHalves({c1.z, c1.w}));
    e.c2 = glm::uvec4(packHalves({c2.x, c2.y}), packHalves({c2.z, c2.w}), 0u, 0u);
    bits |= gpu::kTriExtraColors;
  }
  std::memcpy(&e.uv1b.z, &bits, 4);
  gpu::GpuTriShading halves[2];
  std::memcpy(halves, &e, sizeof e);
  shading.push_back(halves[0]);
  shading.push_back(halves[1]);
}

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

// The primitives of primsFromScene by index, made where they are needed instead of held (48
// bytes a triangle less through a build): each of Scene::meshes' first primitive and the
// triangles it keeps where it dropped some, and the shading records, made once.
class ScenePrimitives {
 public:
  ScenePrimitives(const Scene& scene, std::vector<gpu::GpuTriShading>* shading) : scene_(scene) {
    meshes_.reserve(scene.meshes.size());
    for (const Mesh& m : scene.meshes) {
      MeshAttributes a(scene, m);
      Run run{triangles_,
              a.kind,
              shading ? a.records() : 0u,
              shading ? static_cast<uint32_t>(shading->size()) : 0u,
              {}};
      size_t kept = 0;
      for (size_t t = 0; t < m.indices.size(); ++t) {
        glm::dvec3 n;
        if (!keptTriangle(m, m.indices[t], &n)) {
          // The triangles before the first dropped one were kept in order.
          if (run.kept.empty())
            for (size_t k = 0; k < t; ++k) run.kept.push_back(static_cast<uint32_t>(k));
          run.dropped = true;
          ++dropped;
          continue;
        }
        if (run.dropped) run.kept.push_back(static_cast<uint32_t>(t));
        if (run.records) appendShading(m, a, m.indices[t], n, *shading);
        ++kept;
      }
      triangles_ += kept;
      meshes_.push_back(std::move(run));
    }
  }
  size_t size() const { return triangles_ + scene_.spheres.size(); }
  uint32_t dropped = 0;

  gpu::GpuPrim operator()(size_t i) const {
    if (i >= triangles_) return spherePrim(scene_, i - triangles_, i);
    size_t m = meshOf(i);
    const Run& r = meshes_[m];
    size_t k = i - r.first;
    size_t t = r.dropped ? r.kept[k] : k;
    uint32_t id = r.records ? r.shadingBase + static_cast<uint32_t>(k) * r.records : 0xffffffffu;
    return trianglePrim(scene_.meshes[m], scene_.meshes[m].indices[t], r.kindMaterial, id,
                        static_cast<uint32_t>(i));
  }
  // The object of primitive i: its mesh, or (meshes + k) for sphere k.
  uint32_t object(size_t i) const {
    return static_cast<uint32_t>(i >= triangles_ ? scene_.meshes.size() + (i - triangles_) : meshOf(i));
  }

 private:
  struct Run {
    size_t first = 0;  // its first triangle's primitive index
    uint32_t kindMaterial = 0;
    uint32_t records = 0;  // shading records a triangle (0: none)
    uint32_t shadingBase = 0;
    std::vector<uint32_t> kept;  // where some were dropped: the triangles kept
    bool dropped = false;
  };
  size_t meshOf(size_t i) const {
    // The last mesh that begins at or before i: meshes that keep no triangle begin where the
    // next one does, so this is the one that holds it.
    size_t lo = 0, hi = meshes_.size();
    while (hi - lo > 1) {
      size_t mid = (lo + hi) / 2;
      (meshes_[mid].first <= i ? lo : hi) = mid;
    }
    return lo;
  }
  const Scene& scene_;
  std::vector<Run> meshes_;
  size_t triangles_ = 0;
};

}  // namespace

uint32_t appendMeshPrims(const Scene& scene, const Mesh& mesh, uint32_t object,
                         std::vector<gpu::GpuPrim>& prims, std::vector<gpu::GpuTriShading>* shading,
                         std::vector<uint32_t>* objects) {
  uint32_t dropped = 0;
  MeshAttributes a(scene, mesh);
  for (const glm::uvec3& tri : mesh.indices) {
    glm::dvec3 n;
    if (!keptTriangle(mesh, tri, &n)) {
      ++dropped;
      continue;
    }
    uint32_t id = 0xffffffffu;
    if (a.shaded() && shading) {
      id = static_cast<uint32_t>(shading->size());
      appendShading(mesh, a, tri, n, *shading);
    }
    if (objects) objects->push_back(object);
    prims.push_back(trianglePrim(mesh, tri, a.kind, id, static_cast<uint32_t>(prims.size())));
  }
  return dropped;
}

std::vector<gpu::GpuPrim> primsFromScene(const Scene& scene, std::vector<gpu::GpuTriShading>* shading,
                                         uint32_t* dropped, std::vector<uint32_t>* objects) {
  const ScenePrimitives made(scene, shading);
  std::vector<gpu::GpuPrim> prims;
  reserveHuge(prims, made.size());
  prims.resize(made.size());
  if (objects) objects->resize(made.size());
  // On every core (each record its own: the same array for any number of threads).
  parallelChunks(made.size(), 0, size_t(1) << 16, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      prims[i] = made(i);
      if (objects) (*objects)[i] = made.object(i);
    }
  });
  if (dropped) *dropped = made.dropped;
  return prims;
}

Bvh buildSceneBvh(const Scene& scene, const BvhBuildOptions& options) {
  auto start = std::chrono::steady_clock::now();
  std::vector<gpu::GpuTriShading> shading;
  // The primitives are made from the scene where the build needs them, not held
  // (buildBvhMaking): 48 bytes a primitive less through the build.
  const ScenePrimitives made(scene, &shading);
  Bvh bvh = buildBvhMaking(
      made.size(), [&made](size_t i) { return made(i); }, options);
  bvh.shading = std::move(shading);
  bvh.objects.resize(bvh.prims.size());
  parallelChunks(bvh.prims.size(), 0, size_t(1) << 16, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) bvh.objects[i] = made.object(bvh.prims[i].original);
  });
  bvh.stats.droppedTriangles = made.dropped;
  bvh.stats.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return bvh;
}

}  // namespace whitted::bvh
