#include "render/gpu_scene.h"

#include "ref/geometry.h"
#include "scene/animation.h"
#include "util/fault.h"
#include "util/memory.h"
#include "util/progress.h"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace whitted {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// A classic material (or the stored half of a glTF one: the fields a medium needs, ior and
// absorption, and kMaterialFlagPbr; lib/pbr.glsl derives the rest per hit). `textureBase`
// maps Scene::textures to their first GpuTexture record.
gpu::GpuMaterial toGpu(const Material& m, const std::vector<uint32_t>& textureBase) {
  gpu::GpuMaterial g{};
  g.kd = m.cls == MaterialClass::Metal || m.cls == MaterialClass::Dielectric ? glm::vec3(0.0f) : m.kd;
  g.cls = static_cast<uint32_t>(m.cls);
  g.ks = m.ks;
  g.phong = m.phong;
  g.absorption = m.absorption;
  g.ior = m.ior;
  g.r0 = m.r0;
  g.textureIndex =
      m.texture >= 0 && size_t(m.texture) < textureBase.size() ? int(textureBase[size_t(m.texture)]) : -1;
  g.flags = 0;
  g.highlight = 1.0f;
  g.mirror = 1.0f;
  g.pbr = 0xffffffffu;
  if (m.pbr) {
    g.flags = gpu::kMaterialFlagPbr;
    g.ior = m.gltf.ior;
    g.absorption = m.gltf.thinWalled ? glm::vec3(0.0f) : m.gltf.attenuation;
    g.textureIndex = -1;
  }
  return g;
}

bool hasTexture(const TextureRef& r) { return r.texture >= 0; }
bool hasTransform(const TextureRef& r) { return r.transform != glm::mat3(1.0f); }

// The texture slots of a glTF material in GpuPbrMaterial's order (kPbrSlot*).
std::array<const TextureRef*, 6> textureSlots(const PbrMaterial& m) {
  return {&m.baseColorTexture, &m.metallicRoughnessTexture, &m.normalTexture,
          &m.occlusionTexture, &m.emissiveTexture,          &m.transmissionTexture};
}

// The slot word of a texture reference (gpu_types.h, GpuPbrMaterial).
uint32_t slotWord(const TextureRef& r, const std::vector<uint32_t>& textureBase, glm::vec4* transform) {
  if (r.texture < 0 || size_t(r.texture) >= textureBase.size()) return gpu::kPbrSlotNone;
  uint32_t w = textureBase[size_t(r.texture)];
  if (r.texCoord == 1) w |= gpu::kPbrSlotUv1;
  if (hasTransform(r)) {
    w |= gpu::kPbrSlotTransform;
    // glm is column-major: transform[c][r]; u' = row 0 . (u, v, 1), v' = row 1 . (u, v, 1).
    transform[0] = glm::vec4(r.transform[0][0], r.transform[1][0], r.transform[2][0], 0.0f);
    transform[1] = glm::vec4(r.transform[0][1], r.transform[1][1], r.transform[2][1], 0.0f);
  }
  return w;
}

gpu::GpuPbrMaterial pbrToGpu(const PbrMaterial& m, const std::vector<uint32_t>& textureBase) {
  gpu::GpuPbrMaterial g{};
  g.baseColor = m.baseColor;
  g.emissive = m.emissive;
  g.alphaCutoff = m.alphaCutoff;
  g.metallic = m.metallic;
  g.roughness = m.roughness;
  g.transmission = m.transmission;
  g.ior = m.ior;
  g.attenuation = m.attenuation;
  g.flags = static_cast<uint32_t>(m.alphaMode) | (m.thinWalled ? gpu::kPbrFlagThin : 0u);
  g.specular = m.specular;
  g.occlusionStrength = m.occlusionStrength;
  g.normalScale = m.normalScale;
  g.clearcoat = m.clearcoat;
  g.specularColor = m.specularColor;
  g.clearcoatRoughness = m.clearcoatRoughness;
  auto slots = textureSlots(m);
  uint32_t words[8];
  std::fill(std::begin(words), std::end(words), gpu::kPbrSlotNone);
  for (uint32_t k = 0; k < 6; ++k) words[k] = slotWord(*slots[k], textureBase, &g.transforms[2 * k]);
  g.slots0 = glm::uvec4(words[0], words[1], words[2], words[3]);
  g.slots1 = glm::uvec4(words[4], words[5], words[6], words[7]);
  return g;
}

// The kFeature* classes a glTF material can take at some hit (lib/pbr.glsl's rules over the
// range its textures allow: a texture can only lower its factor).
uint32_t pbrClassFeatures(const PbrMaterial& m) {
  float metalHi = m.metallic, metalLo = hasTexture(m.metallicRoughnessTexture) ? 0.0f : m.metallic;
  float roughHi = m.roughness, roughLo = hasTexture(m.metallicRoughnessTexture) ? 0.0f : m.roughness;
  float transHi = m.transmission, transLo = hasTexture(m.transmissionTexture) ? 0.0f : m.transmission;
  uint32_t f = 0;
  if (metalHi >= 0.5f) f |= gpu::kFeatureMetal;
  if (metalLo < 0.5f) {
    if (transHi >= 0.5f) f |= gpu::kFeatureDielectric;
    if (transLo < 0.5f) {
      if (roughLo < 0.6f || m.clearcoat > 0.0f) f |= gpu::kFeaturePolished;
      if (roughHi >= 0.6f && !(m.clearcoat > 0.0f)) f |= gpu::kFeatureDiffuse;
    }
  }
  return f;
}

// Whether a material makes media (a dielectric with an inside): classic dielectrics and glTF
// materials that can transmit and are not thin-walled.
bool makesMedium(const Material& m) {
  if (m.pbr) return (pbrClassFeatures(m.gltf) & gpu::kFeatureDielectric) && !m.gltf.thinWalled;
  return m.cls == MaterialClass::Dielectric;
}

// sRGB transfer (IEC 61966-2-1), for averaging colour texels in linear light.
float srgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }
float linearToSrgb(float c) {
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

// The linear value of each 8-bit sRGB code. The mip filter averages colour texels with it, and
// the device's texel array starts with it (gpu::kSrgbTableTexels): a kernel reads the decode
// of a colour channel there instead of evaluating pow for it.
const std::array<float, 256>& srgbDecodeTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[static_cast<size_t>(i)] = srgbToLinear(float(i) / 255.0f);
    return t;
  }();
  return table;
}

// The next mip level of an RGBA8 level: the mean of each 2x2 block (the last row or column of
// an odd size folds into its neighbour's block), colour channels in linear light for sRGB.
std::vector<uint8_t> halve(const std::vector<uint8_t>& src, int w, int h, bool srgb, int& nw, int& nh) {
  nw = std::max(1, w / 2);
  nh = std::max(1, h / 2);
  const std::array<float, 256>& decode = srgbDecodeTable();
  std::vector<uint8_t> dst(size_t(nw) * nh * 4);
  for (int y = 0; y < nh; ++y)
    for (int x = 0; x < nw; ++x) {
      int x0 = std::min(2 * x, w - 1), x1 = std::min(2 * x + 1, w - 1);
      int y0 = std::min(2 * y, h - 1), y1 = std::min(2 * y + 1, h - 1);
      for (int c = 0; c < 4; ++c) {
        float sum = 0.0f;
        for (int yy : {y0, y1})
          for (int xx : {x0, x1}) {
            uint8_t v = src[(size_t(yy) * w + xx) * 4 + c];
            sum += srgb && c < 3 ? decode[v] : float(v) / 255.0f;
          }
        float mean = 0.25f * sum;
        if (srgb && c < 3) mean = linearToSrgb(mean);
        dst[(size_t(y) * nw + x) * 4 + c] =
            static_cast<uint8_t>(std::clamp(mean * 255.0f + 0.5f, 0.0f, 255.0f));
      }
    }
  return dst;
}

}  // namespace

namespace {
// Whether a triangle's vertex normals bend its shading away from its face: flat normals (a
// box's or a quad's) need no interpolation code.
bool bendsNormals(const gpu::GpuPrim& p, const gpu::GpuTriShading& a) {
  glm::vec3 face = glm::cross(p.p1 - p.p0, p.p2 - p.p0);
  float len = glm::length(face);
  if (!(len > 0.0f) || !std::isfinite(len)) return true;
  face /= len;
  for (glm::vec3 n : {glm::vec3(a.n0u0), glm::vec3(a.n1v0), glm::vec3(a.n2u1)}) {
    float nl = glm::length(n);
    // Either side: the kernel orients the shading normal to the geometric one.
    if (!(nl > 0.0f) || std::fabs(glm::dot(n / nl, face)) < 1.0f - 1e-6f) return true;
  }
  return false;
}
}  // namespace

uint32_t sceneFeatures(const Scene& scene, const std::vector<gpu::GpuPrim>& prims,
                       const std::vector<gpu::GpuTriShading>& shading) {
  uint32_t f = 0;
  std::vector<bool> used(scene.materials.size(), false);
  for (const gpu::GpuPrim& p : prims) {
    // (The kind byte with a triangle's flags is neither kind: flagged triangles are not asked
    // about their normals here.)
    uint32_t kind = (p.kindMaterial & ~gpu::kPrimFlagLast) >> 24, mat = p.kindMaterial & 0xffffffu;
    f |= kind == gpu::kPrimSphere ? gpu::kFeatureSpheres : gpu::kFeatureTriangles;
    if (kind == gpu::kPrimTriangle && p.id < shading.size() && !(f & gpu::kFeatureSmoothNormals) &&
        bendsNormals(p, shading[p.id]))
      f |= gpu::kFeatureSmoothNormals;
    if (mat < used.size()) used[mat] = true;
  }
  // Vertex colours multiply glTF base colours only (Material::pbr).
  for (const auto* meshes : {&scene.meshes, &scene.instanceMeshes})
    for (const Mesh& m : *meshes)
      if (!m.colors.empty() && m.material < scene.materials.size() && scene.materials[m.material].pbr &&
          used[m.material])
        f |= gpu::kFeatureVertexColors;
  // Soft-shadow code only for lights with a radius (a point light's shadow is hard).
  for (const Light& l : scene.lights) {
    if (l.radius > 0.0f) f |= gpu::kFeatureSphereLights;
    if (l.spot) f |= gpu::kFeatureSpotLights;
  }
  for (const gpu::GpuPrim& p : prims) {
    if (p.kindMaterial & gpu::kPrimFlagAlpha) f |= gpu::kFeatureAlpha;
    if (p.kindMaterial & gpu::kPrimFlagSingleSided) f |= gpu::kFeatureSingleSided;
  }
  for (size_t i = 0; i < used.size(); ++i) {
    if (!used[i]) continue;
    const Material& m = scene.materials[i];
    if (m.pbr) {
      const PbrMaterial& g = m.gltf;
      f |= gpu::kFeaturePbr | pbrClassFeatures(g);
      auto slots = textureSlots(g);
      for (uint32_t k = 0; k < slots.size(); ++k) {
        const TextureRef& r = *slots[k];
        if (!hasTexture(r)) continue;
        f |= gpu::kFeatureTextures | (gpu::kFeatureMapBase << k);
        if (r.texCoord == 1) f |= gpu::kFeatureTexCoord1;
        if (hasTransform(r)) f |= gpu::kFeatureTexTransform;
      }
      if (g.alphaMode == AlphaMode::Blend) f |= gpu::kFeatureBlend;
      continue;
    }
    constexpr uint32_t bits[] = {gpu::kFeatureDiffuse, gpu::kFeatureMetal, gpu::kFeatureDielectric,
                                 gpu::kFeaturePolished};
    f |= bits[static_cast<uint32_t>(m.cls)];
    if (m.texture >= 0 && (m.cls == MaterialClass::Diffuse || m.cls == MaterialClass::Polished))
      f |= gpu::kFeatureTextures;
  }
  return f;
}

uint32_t kernelFeatures(const CompiledScene& c, bool specialize) {
  return (specialize ? c.features : gpu::kFeatureAll) |
         (c.features & (gpu::kFeatureInstances | gpu::kFeatureCompactSpheres));
}

std::vector<gpu::GpuMaterialRun> materialRuns(const std::vector<gpu::GpuPrim>& prims) {
  std::vector<gpu::GpuMaterialRun> runs(1);
  for (size_t i = 0; i < prims.size(); ++i) {
    uint32_t material = prims[i].kindMaterial & 0xffffffu;
    if (runs.size() == 1 || runs.back().material != material)
      runs.push_back({static_cast<uint32_t>(i), material, 0u, 0u});
  }
  runs[0].first = static_cast<uint32_t>(runs.size() - 1);
  return runs;
}

bool hostTreeReleasable(const CompiledScene& c) {
  return !c.bvh.twoLevel &&
         std::all_of(c.media.begin(), c.media.end(), [](const auto& m) { return m.sphere; });
}

void releaseHostTree(CompiledScene& c) {
  if (!hostTreeReleasable(c)) return;
  c.releasedPrimitives = c.bvh.prims.empty() ? c.releasedPrimitives : bvh::firstReferences(c.bvh).size();
  std::vector<gpu::GpuPrim>().swap(c.bvh.prims);
  std::vector<gpu::GpuWideNode>().swap(c.bvh.wide);
  std::vector<gpu::GpuTriShading>().swap(c.bvh.shading);
  std::vector<uint32_t>().swap(c.bvh.objects);
  c.hostTreeReleased = true;
}

size_t CompiledScene::primitiveBytes() const {
  // (The counts of the arrays, also where releaseHostTree has freed them.)
  size_t n = std::max<size_t>(bvh.prims.size(), bvh.stats.references);
  if (features & gpu::kFeatureCompactSpheres)
    return n * sizeof(gpu::GpuSphere) + runs.size() * sizeof(gpu::GpuMaterialRun);
  return n * (sizeof(gpu::GpuPrim) + 4);
}

size_t CompiledScene::deviceBytes() const {
  return std::max<size_t>(bvh.wide.size(), bvh.stats.wideNodeCount) * sizeof(gpu::GpuWideNode) +
         primitiveBytes() + bvh.shading.size() * sizeof(gpu::GpuTriShading) +
         materials.size() * sizeof(gpu::GpuMaterial) + pbrMaterials.size() * sizeof(gpu::GpuPbrMaterial) +
         lights.size() * sizeof(gpu::GpuLight) + textures.size() * sizeof(gpu::GpuTexture) +
         texels.size() * 4;
}

namespace {

// World-space bounds of the scene's geometry (0,0 for an empty scene).
void sceneBounds(const Scene& scene, glm::vec3& lo, glm::vec3& hi) {
  lo = glm::vec3(INFINITY);
  hi = glm::vec3(-INFINITY);
  for (const Mesh& m : scene.meshes)
    for (const glm::vec3& p : m.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  for (const Sphere& s : scene.spheres) {
    lo = glm::min(lo, s.center - glm::vec3(s.radius));
    hi = glm::max(hi, s.center + glm::vec3(s.radius));
  }
  for (const MeshInstance& in : scene.instances) {
    glm::vec3 a, b;
    meshBounds(scene.instanceMeshes[in.mesh], in.toWorld, a, b);
    lo = glm::min(lo, a);
    hi = glm::max(hi, b);
  }
  if (lo.x > hi.x) lo = hi = glm::vec3(0.0f);
}

// The scene moved by -origin (geometry and lights), computed in double.
Scene rebased(const Scene& scene, glm::dvec3 origin) {
  Scene out = scene;
  auto move = [&](glm::vec3& p) { p = glm::vec3(glm::dvec3(p) - origin); };
  for (Mesh& m : out.meshes)
    for (glm::vec3& p : m.positions) move(p);
  for (Sphere& s : out.spheres) move(s.center);
  for (Light& l : out.lights) move(l.position);
  for (MeshInstance& in : out.instances) {
    glm::vec3 t(in.toWorld[3]);
    move(t);
    in.toWorld[3] = glm::vec4(t, 1.0f);
  }
  return out;
}

// A still scene's instanced mesh whose copies would add at most this many triangles to the
// world's tree (copiedTriangles: a mesh drawn once adds none) is copied there under
// --instances on and auto: its instances would save at most about 6 MB of device memory
// (48-byte primitives and their nodes) and cost every ray that enters one (docs/instances.md:
// Sponza's 34 meshes drawn 2-10 times, whose copies add 1,104-17,406 triangles each, took
// their instances' frame to 1.3-1.6 times the flattened one).
constexpr size_t kKeepInstanceCopies = size_t(1) << 16;

// Whether some instanced mesh would be copied into the world's tree (kKeepInstanceCopies).
bool copiesSomeMesh(const Scene& scene) {
  std::vector<size_t> copies = copiedTriangles(scene);
  return std::any_of(copies.begin(), copies.end(), [](size_t n) { return n <= kKeepInstanceCopies; });
}

// A still scene whose copies hold at most this many triangles is flattened by --instances
// auto: one tree renders it faster (Sponza: the two-level frame took 2.5 times the flattened
// one, docs/instances.md), and its copies build in about 2 s and take about 300 MB here.
constexpr size_t kFlattenTriangles = size_t(1) << 20;

// Whether compileGeometry keeps a scene's instances under a two-level tree (--instances auto):
// where the scene is animated (its trees are refitted as it moves, not rebuilt), or the
// copies would hold more than kFlattenTriangles and more than twice the triangles the instanced
// meshes hold once (the memory a copy costs). Else one tree of copies: a ray then enters no
// instance (docs/instances.md).
bool keepsInstances(const Scene& scene, InstanceMode mode, std::string& why) {
  // On and All: two levels even without instances (the world's geometry a subtree of the top
  // level: what the two-level path costs a still scene, docs/instances.md).
  if (mode == InstanceMode::On || mode == InstanceMode::All) {
    why = mode == InstanceMode::On ? "--instances on" : "--instances all";
    return true;
  }
  if (mode == InstanceMode::Off) {
    why = scene.instances.empty() ? "" : "--instances off";
    return false;
  }
  // An animated scene keeps its trees from pose to pose: the instanced meshes' as they are,
  // the top level and the world's (a skin, morph targets, moving objects) refitted.
  if (scene.animator) {
    why = "auto: animated";
    return true;
  }
  if (scene.instances.empty()) return false;
  size_t drawn = scene.triangleCount(), stored = scene.uniqueTriangleCount();
  if (drawn > 2 * stored && drawn > kFlattenTriangles) {
    why = "auto: the copies would hold " + std::to_string(drawn) + " triangles, the meshes " +
          std::to_string(stored);
    return true;
  }
  why = drawn > 2 * stored ? "auto: a still scene of " + std::to_string(drawn) + " triangles, at most " +
                                 std::to_string(kFlattenTriangles) + " copied"
                           : "auto: copies hold " + std::to_string(drawn) + " triangles, at most twice the " +
                                 std::to_string(stored) + " stored";
  return false;
}

// The materials and textures of a compiled scene (they do not move with the scene's pose).
void compileMaterials(CompiledScene& c, const Scene& scene, const RenderSettings& settings);
// Lights, the dielectric objects and the environment of a compiled scene's BVH.
void compileLightsAndMedia(CompiledScene& c, const Scene& scene);

}  // namespace

Result<CompiledScene> compileScene(const Scene& world, const RenderSettings& settings) {
  CompiledScene c;
  Status st = compileGeometry(c, world, settings);
  if (!st) return st.error();
  auto t0 = std::chrono::steady_clock::now();
  compileMaterials(c, world, settings);
  c.buildMs += msSince(t0);
  return c;
}

Status compileGeometry(CompiledScene& c, const Scene& world, const RenderSettings& settings) {
  auto t0 = std::chrono::steady_clock::now();
  progress::begin(progress::Step::Build, 0);  // (its size once the primitives are made)
  c.origin = glm::dvec3(0.0);
  sceneBounds(world, c.boundsMin, c.boundsMax);
  // A scene far from the origin for its size is rebased on its bounds centre, so that the
  // device's float coordinates keep their precision where the geometry is (robustness: at
  // 1e5 from the origin this takes the image from 19 dB to 40 dB against the scene at the
  // origin, docs/robustness.md). Cameras are moved by the same origin in Renderer::frameFor.
  glm::dvec3 centre = 0.5 * (glm::dvec3(c.boundsMin) + glm::dvec3(c.boundsMax));
  double extent = glm::length(glm::dvec3(c.boundsMax) - glm::dvec3(c.boundsMin));
  Scene moved;
  const Scene* scenePtr = &world;
  try {
    if (glm::length(centre) > 4.0 * std::max(extent, 1e-30)) {
      c.origin = centre;
      moved = rebased(world, centre);
      scenePtr = &moved;
    }
    std::string why;
    bool twoLevel = keepsInstances(*scenePtr, settings.instances, why);
    Scene flat;
    if (!twoLevel && !scenePtr->instances.empty()) {
      flat = *scenePtr;
      flattenInstances(flat);
      scenePtr = &flat;
    } else if (twoLevel && settings.instances != InstanceMode::All && !scenePtr->animator &&
               copiesSomeMesh(*scenePtr)) {
      // A still scene's mesh drawn once, or whose copies are small, never moves and saves
      // little as an instance: it joins the world's tree, where its rays enter no instance and
      // its triangles share the world's SAH splits (kKeepInstanceCopies).
      flat = *scenePtr;
      size_t n = flattenInstances(flat, kKeepInstanceCopies);
      why += ", " + std::to_string(n) + " of " + std::to_string(scenePtr->instances.size()) +
             " instances copied into the world's tree";
      scenePtr = &flat;
    }
    const Scene& scene = *scenePtr;
    size_t primitives = scene.uniqueTriangleCount() + scene.spheres.size();
    if (primitives > size_t(gpu::kWideFirstMask) + 1)
      return Error{world.source + ": " + std::to_string(primitives) +
                   " primitives, more than the BVH addresses (" + std::to_string(gpu::kWideFirstMask + 1) +
                   ")"};
    bvh::BvhBuildOptions o;
    o.spatialSplitBudget = settings.bvhSplits >= 0.0f ? settings.bvhSplits : scene.animator ? 0.0f : 1.0f;
    // What the build and the upload will hold at their peak, at least: per primitive its
    // GpuPrim, the builder's refs and leaf order (each reference once more for spatial splits),
    // the binary and four-wide nodes, and the device's copy (lavapipe's is host memory too). A scene past the
    // memory the system has is refused here, before the build runs into the kernel's out-of-memory killer
    // rather than std::bad_alloc.
    uint64_t faked = 0;
    bool fakedMemory = fault::hostMemoryAvailable(faked);
    size_t avail = fakedMemory ? static_cast<size_t>(faked) : availableHostBytes();
    if (avail > 0 || fakedMemory) {
      double refs = 1.0 + (twoLevel ? 0.0 : o.spatialSplitBudget);
      double perPrimitive = 48.0 + refs * (32.0 + 4.0 + 32.0) + 40.0 + 92.0;
      // Spheres alone are leaner (buildBvhMaking, the compact layout, the tree freed as it is
      // uploaded): about 120 B a sphere beyond the loaded scene at 10^7 and 3.5x10^7.
      if (scene.uniqueTriangleCount() == 0 && !twoLevel) perPrimitive = 128.0;
      double need = perPrimitive * static_cast<double>(primitives);
      if (need > static_cast<double>(avail))
        return Error{world.source + ": " + std::to_string(primitives) + " primitives need about " +
                     std::to_string(static_cast<long long>(std::ceil(need / double(1 << 20)))) +
                     " MiB of host memory to build and upload, and " + std::to_string(avail >> 20) +
                     " MiB are available"};
    }
    o.bins = settings.bvhBins;
    o.refitWorld = settings.refitWorld;
    o.threads = settings.bvhThreads;
    o.maxLeafSize = settings.bvhLeafSize;
    if (twoLevel) {
      try {
        bvh::updateTwoLevelBvh(scene, o, c.bottom, c.bvh);
      } catch (const std::length_error& e) {
        return Error{world.source + ": " + e.what()};
      }
      c.levels = "two levels: " + std::to_string(c.bvh.instances) + " instances, " +
                 std::to_string(c.bvh.stats.bottomTrees) + " bottom trees (" + why + ")";
    } else {
      c.bottom = {};
      // The binary tree serves the build alone (the SAH and the four-wide tree are made from
      // it): a one-level scene keeps only what the device and the coverage plans read.
      o.keepBinaryNodes = false;
      c.bvh = bvh::buildSceneBvh(scene, o);
      c.levels = why.empty() ? "one level"
                             : "one level, " + std::to_string(world.instances.size()) +
                                   " instances flattened (" + why + ")";
    }
    // A top level without instances (the world's tree its only child) is read by the
    // one-level kernels: one more node visit per query, and none of the instance code.
    c.features = sceneFeatures(scene, c.bvh.prims, c.bvh.shading) |
                 (twoLevel && c.bvh.instances > 0 ? gpu::kFeatureInstances : 0u);
    // Spheres alone go to the device as GpuSphere texels with their materials by runs
    // (kFeatureCompactSpheres): 16 bytes a sphere where a GpuPrim and its object take 52.
    // WHITTED_SPHERE_LAYOUT=full keeps the GpuPrim records (for comparisons and their tests).
    const char* layout = std::getenv("WHITTED_SPHERE_LAYOUT");
    c.runs.clear();
    if ((c.features & (gpu::kFeatureSpheres | gpu::kFeatureTriangles)) == gpu::kFeatureSpheres &&
        !(layout && std::string(layout) == "full")) {
      c.features |= gpu::kFeatureCompactSpheres;
      c.runs = materialRuns(c.bvh.prims);
    }
    compileLightsAndMedia(c, scene);
    // (Instances' leaves stay boxes: their primitives are in their meshes' space; a two-level
    // tree without instances is the world's tree alone, laid out as one level. Not a ?: of two
    // vectors, which copies the one it picks.)
    static const std::vector<gpu::GpuPrim> kNoPrims;
    c.coverage = coverageBoxes(c.bvh.wide, c.bvh.instances > 0 ? kNoPrims : c.bvh.prims);
    c.hostTreeReleased = false;
    // A compact scene's objects are its spheres' leaf-order indices (gpu_types.h).
    if (c.features & gpu::kFeatureCompactSpheres) std::vector<uint32_t>().swap(c.bvh.objects);
  } catch (const std::bad_alloc&) {
    return Error{world.source + ": out of memory while building the BVH"};
  }
  c.buildMs = msSince(t0);
  return okStatus();
}

namespace {

void compileMaterials(CompiledScene& c, const Scene& scene, const RenderSettings& settings) {
  c.texels.clear();
  c.textures.clear();
  c.materials.clear();
  c.pbrMaterials.clear();

  // Textures: each a run of GpuTexture records, one per mip level. The texel array is sized
  // once: grown level by level it was copied again at every reallocation (DamagedHelmet's
  // scene compile took 1.2 s, most of it in memmove and page faults).
  size_t texelCount = 0, levelCount = 0;
  for (const Texture& t : scene.textures) {
    for (int w = t.width, h = t.height;; w = std::max(1, w / 2), h = std::max(1, h / 2)) {
      texelCount += size_t(w) * h;
      ++levelCount;
      if (!t.mipmaps || (w == 1 && h == 1)) break;
    }
  }
  if (!scene.textures.empty()) texelCount += gpu::kSrgbTableTexels;
  c.texels.reserve(texelCount);
  c.textures.reserve(levelCount);
  if (!scene.textures.empty())
    for (float v : srgbDecodeTable()) c.texels.push_back(std::bit_cast<uint32_t>(v));
  std::vector<uint32_t> textureBase;
  for (const Texture& t : scene.textures) {
    textureBase.push_back(static_cast<uint32_t>(c.textures.size()));
    uint32_t wrap = static_cast<uint32_t>(t.wrapS) | static_cast<uint32_t>(t.wrapT) << 2;
    uint32_t flags =
        wrap | (t.nearest ? gpu::kTextureFlagNearest : 0u) | (t.srgb ? gpu::kTextureFlagSrgb : 0u);
    std::vector<uint8_t> level = t.rgba;
    int w = t.width, h = t.height;
    std::vector<gpu::GpuTexture> levels;
    for (;;) {
      size_t n = size_t(w) * h;
      size_t base = c.texels.size();
      levels.push_back(
          {static_cast<uint32_t>(base), static_cast<uint32_t>(w), static_cast<uint32_t>(h), flags});
      c.texels.resize(base + n);
      std::memcpy(&c.texels[base], level.data(), n * 4);
      if (!t.mipmaps || (w == 1 && h == 1) || levels.size() == 31) break;
      int nw, nh;
      level = halve(level, w, h, t.srgb, nw, nh);
      w = nw;
      h = nh;
    }
    for (gpu::GpuTexture& g : levels) g.flags |= static_cast<uint32_t>(levels.size()) << 8;
    c.textures.insert(c.textures.end(), levels.begin(), levels.end());
  }
  uint32_t pbrTexel = static_cast<uint32_t>(std::max<size_t>(scene.materials.size(), 1) * 5);
  for (const Material& m : scene.materials) {
    gpu::GpuMaterial g = toGpu(m, textureBase);
    if (settings.metalSchlick) g.flags |= gpu::kMaterialFlagMetalSchlick;
    if (settings.polishedNl) g.flags |= gpu::kMaterialFlagPolishedNl;
    if (!settings.glassHighlightShadowed) g.flags |= gpu::kMaterialFlagHighlightUnshadowed;
    if (m.pbr) {
      g.pbr = pbrTexel + static_cast<uint32_t>(c.pbrMaterials.size()) * gpu::kPbrMaterialTexels;
      c.pbrMaterials.push_back(pbrToGpu(m.gltf, textureBase));
    }
    c.materials.push_back(g);
  }
  if (c.materials.empty()) c.materials.push_back(toGpu(Material{}, textureBase));
}

// The primitives of the bottom tree at node `root` (leaf order, each once).
std::vector<uint32_t> treePrims(const bvh::Bvh& b, uint32_t root) {
  std::vector<uint32_t> out, stack{root};
  while (!stack.empty()) {
    const gpu::GpuWideNode& n = b.wide.at(stack.back());
    stack.pop_back();
    for (int k = 0; k < 4; ++k) {
      if (!(n.loX[k] <= n.hiX[k])) continue;  // empty
      uint32_t ch = n.child[k];
      if (!(ch & gpu::kWideLeaf)) {
        stack.push_back(ch);
        continue;
      }
      glm::uvec2 span = bvh::wideLeafSpan(ch, b.prims);
      for (uint32_t i = span.x; i < span.y; ++i) out.push_back(i);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end(),
                        [&](uint32_t a, uint32_t x) { return b.prims[a].original == b.prims[x].original; }),
            out.end());
  return out;
}

// The dielectric instances of a two-level tree: one medium each, its primitives those of its
// mesh's tree (in the mesh's space), its centre and radius from its world box.
void instanceMedia(CompiledScene& c, const Scene& scene) {
  for (uint32_t j = 0; j < c.bvh.instances; ++j) {
    gpu::GpuInstance r;
    std::memcpy(&r, &c.bvh.wide.at(c.bvh.instanceBase + j), sizeof r);
    if (r.info.z >= scene.materials.size() || !makesMedium(scene.materials[r.info.z])) continue;
    CompiledScene::Medium m;
    m.object = r.info.y;
    m.record = c.bvh.instanceBase + j;
    m.toObject = glm::transpose(glm::mat4(r.toObject0, r.toObject1, r.toObject2, glm::vec4(0, 0, 0, 1)));
    glm::mat4 toWorld = glm::transpose(glm::mat4(r.toWorld0, r.toWorld1, r.toWorld2, glm::vec4(0, 0, 0, 1)));
    m.prims = treePrims(c.bvh, r.info.x);
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (uint32_t i : m.prims)
      for (glm::vec3 v : {c.bvh.prims[i].p0, c.bvh.prims[i].p1, c.bvh.prims[i].p2}) {
        glm::vec3 w(toWorld * glm::vec4(v, 1.0f));
        lo = glm::min(lo, w), hi = glm::max(hi, w);
      }
    m.center = 0.5f * (lo + hi);
    m.radius = 0.5f * glm::length(hi - lo);
    if (!m.prims.empty()) c.media.push_back(std::move(m));
  }
}

void compileLightsAndMedia(CompiledScene& c, const Scene& scene) {
  c.lights.clear();
  c.media.clear();
  for (const Light& l : scene.lights) {
    gpu::GpuLight g{l.position, l.radius, l.color, -2.0f, glm::vec3(0.0f, 0.0f, -1.0f), 1.0f};
    if (l.spot) {
      float len = glm::length(l.direction);
      g.direction = len > 0.0f ? l.direction / len : glm::vec3(0.0f, 0.0f, -1.0f);
      g.cosOuter = std::cos(l.outerCone);
      g.cosInner = std::cos(l.innerCone);
    }
    c.lights.push_back(g);
  }
  // Dielectric objects and their primitives, each once: a triangle that spatial splits
  // reference from several leaves must be counted once by mediaAt's crossing parity.
  // (Only where some material makes one: the pass holds two words a primitive.)
  const bool anyMedium = std::any_of(scene.materials.begin(), scene.materials.end(), makesMedium);
  for (uint32_t i : anyMedium ? bvh::firstReferences(c.bvh) : std::vector<uint32_t>{}) {
    const gpu::GpuPrim& p = c.bvh.prims[i];
    uint32_t mat = p.kindMaterial & 0xffffffu;
    if (mat >= scene.materials.size() || !makesMedium(scene.materials[mat])) continue;
    uint32_t object = c.bvh.objects[i];
    if (object == 0xffffffffu) continue;  // an instanced mesh's (its instances follow)
    auto it = std::find_if(c.media.begin(), c.media.end(),
                           [&](const CompiledScene::Medium& m) { return m.object == object; });
    if (it == c.media.end()) {
      c.media.push_back({object, bvh::isSpherePrim(p), p.p0, p.p1.x, {}});
      it = c.media.end() - 1;
    }
    it->prims.push_back(static_cast<uint32_t>(i));
  }
  for (CompiledScene::Medium& m : c.media) {
    if (m.sphere) continue;
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (uint32_t i : m.prims)
      for (glm::vec3 v : {c.bvh.prims[i].p0, c.bvh.prims[i].p1, c.bvh.prims[i].p2})
        lo = glm::min(lo, v), hi = glm::max(hi, v);
    m.center = 0.5f * (lo + hi);
    m.radius = 0.5f * glm::length(hi - lo);
  }
  instanceMedia(c, scene);
  c.ambient = scene.ambient;
  c.background = scene.background;
  c.backgroundSky = scene.backgroundSky;
}

}  // namespace

std::vector<uint32_t> mediaAt(const CompiledScene& c, glm::vec3 point) {
  std::vector<const CompiledScene::Medium*> inside;
  // A direction unlikely to run along any modelled edge or face.
  const glm::vec3 dir = glm::normalize(glm::vec3(0.5773503f, 0.6172134f, 0.5345225f));
  for (const CompiledScene::Medium& m : c.media) {
    if (glm::length(point - m.center) > m.radius * (m.sphere ? 1.0f : 1.0001f)) continue;
    if (m.sphere) {
      inside.push_back(&m);
      continue;
    }
    ref::RayInfo ray = ref::makeRay(point, dir);
    if (m.record != gpu::kNoInstance)  // the crossings of an instance's mesh, in its space
      ray = ref::makeRay(glm::vec3(m.toObject * glm::vec4(point, 1.0f)),
                         glm::normalize(glm::vec3(m.toObject * glm::vec4(dir, 0.0f))));
    uint32_t crossings = 0;
    for (uint32_t i : m.prims) {
      const gpu::GpuPrim& p = c.bvh.prims[i];
      float t;
      glm::vec2 uv;
      if (ref::intersectTriangle(ray, p.p0, p.p1, p.p2, 0.0f, 3.0e38f, t, uv)) ++crossings;
    }
    if (crossings % 2 == 1) inside.push_back(&m);
  }
  // Outermost first: the larger object contains the smaller.
  std::sort(inside.begin(), inside.end(), [](auto* a, auto* b) { return a->radius > b->radius; });
  std::vector<uint32_t> out;
  for (const auto* m : inside)
    if (out.size() < gpu::kMaxMedia)
      out.push_back(m->record != gpu::kNoInstance ? gpu::kMediaInstance | m->record : m->prims.front());
  return out;
}

namespace {

// One array of the scene on the device, and the format of its texel view: 16-byte records as
// RGBA32UI, texels as R32UI.
struct SceneArray {
  vk::Buffer* dst;
  const void* data;
  size_t bytes;
  VkFormat format;
  vk::FillBytes fill = {};  // makes the bytes instead of `data` (vk::uploadFilled)
  // The bytes from the start that differ from the array's last upload into `dst`, which holds
  // the rest already (a pose's refit: Bvh::changedNodes); SIZE_MAX: all of them.
  size_t changed = SIZE_MAX;
};
constexpr VkFormat kRecord = VK_FORMAT_R32G32B32A32_UINT, kWord = VK_FORMAT_R32_UINT;

// Creates each array's buffer and texel view (replacing what `dst` held) and uploads it; the
// scene keeps texelAccess only while every view covers its whole array.
template <size_t N>
Status uploadArrays(vk::Context& ctx, GpuScene& g, const SceneArray (&items)[N]) {
  for (const SceneArray& it : items) {
    // A pose's arrays (uploadGeometry) go into the buffer they replace when it is mapped and
    // large enough: its view and address stay valid, and kernels read only within the counts.
    auto upload = [&](vk::Buffer& b) {
      if (it.fill) vk::uploadFilled(ctx, b, it.bytes, it.fill);
      else vk::uploadBytes(ctx, b, it.data, it.bytes);
    };
    if (*it.dst && it.dst->size >= it.bytes && it.changed < it.bytes && !it.fill) {
      if (it.changed > 0) vk::uploadBytes(ctx, *it.dst, it.data, it.changed);
      g.uploadBytes += it.changed;
      continue;
    }
    g.uploadBytes += it.bytes;
    if (*it.dst && it.dst->mapped && it.dst->size >= it.bytes) {
      upload(*it.dst);
      continue;
    }
    auto b = vk::createBuffer(ctx, it.bytes, VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT,
                              vk::MemoryKind::DeviceLocal);
    if (!b) return b.error();
    upload(*b);
    progress::advance(it.bytes);
    bool whole = vk::createTexelView(ctx, *b, it.format, it.format == kRecord ? 16 : 4);
    g.texelAccess = g.texelAccess && whole;
    *it.dst = std::move(b.value());
  }
  return okStatus();
}

Status uploadGeometryFreeing(vk::Context& ctx, GpuScene& g, const CompiledScene& c, CompiledScene* release);

// uploadScene, and with `release` (c itself) releaseHostTree's arrays freed as they are
// uploaded.
Result<GpuScene> uploadSceneFreeing(vk::Context& ctx, const CompiledScene& c, CompiledScene* release) {
  auto t0 = std::chrono::steady_clock::now();
  // Refuse up front what cannot fit: the largest device-local heap bounds the scene.
  VkDeviceSize heap = 0;
  for (uint32_t i = 0; i < ctx.memory.memoryHeapCount; ++i)
    if (ctx.memory.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      heap = std::max(heap, ctx.memory.memoryHeaps[i].size);
  size_t need = c.deviceBytes();
  if (heap && need > heap * 9 / 10)
    return Error{"the scene needs " + std::to_string(need >> 20) + " MiB of device memory, " +
                 ctx.deviceName() + " has " + std::to_string(heap >> 20) + " MiB"};
  GpuScene g;
  progress::begin(progress::Step::Upload, need);
  // WHITTED_SCENE_ACCESS=address forces the address path (for measurements and its tests).
  const char* access = std::getenv("WHITTED_SCENE_ACCESS");
  g.texelAccess = vk::supportsSceneTexelFormat(ctx, kRecord) && vk::supportsSceneTexelFormat(ctx, kWord) &&
                  !(access && std::string(access) == "address");
  // The material array: the GpuMaterial records, then the GpuPbrMaterial records.
  std::vector<uint8_t> materialBytes(c.materials.size() * sizeof(gpu::GpuMaterial) +
                                     c.pbrMaterials.size() * sizeof(gpu::GpuPbrMaterial));
  std::memcpy(materialBytes.data(), c.materials.data(), c.materials.size() * sizeof(gpu::GpuMaterial));
  if (!c.pbrMaterials.empty())
    std::memcpy(materialBytes.data() + c.materials.size() * sizeof(gpu::GpuMaterial), c.pbrMaterials.data(),
                c.pbrMaterials.size() * sizeof(gpu::GpuPbrMaterial));
  const SceneArray items[] = {
      {&g.materials, materialBytes.data(), materialBytes.size(), kRecord},
      {&g.textures, c.textures.data(), c.textures.size() * sizeof(gpu::GpuTexture), kRecord},
      {&g.texels, c.texels.data(), c.texels.size() * 4, kWord},
  };
  Status st = uploadArrays(ctx, g, items);
  if (!st) return st.error();
  st = uploadGeometryFreeing(ctx, g, c, release);
  if (!st) return st.error();
  g.uploadMs = msSince(t0);
  return g;
}

// uploadGeometry; with `release` (c itself, hostTreeReleasable), each of the tree's host arrays freed
// once its device copy is made, so that the peak holds one of them twice, not both (the
// nodes' 35 bytes a sphere before the primitives' 16 are made).
Status uploadGeometryFreeing(vk::Context& ctx, GpuScene& g, const CompiledScene& c, CompiledScene* release) {
  auto t0 = std::chrono::steady_clock::now();
  g.uploadBytes = 0;
  if (c.features & gpu::kFeatureCompactSpheres) {
    // The spheres packed as they are written, on every core (no host copy of the packed array).
    const std::vector<gpu::GpuPrim>& prims = c.bvh.prims;
    vk::FillBytes pack = [&prims](void* out, size_t begin, size_t end) {
      auto* dst = static_cast<gpu::GpuSphere*>(out);
      const size_t first = begin / sizeof(gpu::GpuSphere);
      parallelChunks(end / sizeof(gpu::GpuSphere) - first, 0, size_t(1) << 16, [&](size_t b, size_t e) {
        for (size_t i = b; i < e; ++i) dst[i] = bvh::compactSphere(prims[first + i]);
      });
    };
    const SceneArray tree[] = {
        {&g.nodes, c.bvh.wide.data(), c.bvh.wide.size() * sizeof(gpu::GpuWideNode), kRecord},
    };
    Status st = uploadArrays(ctx, g, tree);
    if (st && release) std::vector<gpu::GpuWideNode>().swap(release->bvh.wide);
    const SceneArray items[] = {
        {&g.prims, nullptr, prims.size() * sizeof(gpu::GpuSphere), kRecord, pack},
        {&g.shading, c.runs.data(), c.runs.size() * sizeof(gpu::GpuMaterialRun), kRecord},
        {&g.lights, c.lights.data(), c.lights.size() * sizeof(gpu::GpuLight), kRecord},
        {&g.objects, nullptr, 0, kWord},
    };
    if (st) st = uploadArrays(ctx, g, items);
    if (st && release) releaseHostTree(*release);
    g.uploadMs = msSince(t0);
    return st;
  }
  // A pose that refitted the top level over a still world uploads the top level and the
  // records alone (Bvh::changedNodes; the buffers hold the rest from the last pose).
  const size_t nodesChanged =
      c.bvh.changedNodes == SIZE_MAX ? SIZE_MAX : c.bvh.changedNodes * sizeof(gpu::GpuWideNode);
  const size_t primsChanged = c.bvh.changedPrims ? SIZE_MAX : 0;
  const SceneArray items[] = {
      {&g.nodes, c.bvh.wide.data(), c.bvh.wide.size() * sizeof(gpu::GpuWideNode), kRecord, {}, nodesChanged},
      {&g.prims, c.bvh.prims.data(), c.bvh.prims.size() * sizeof(gpu::GpuPrim), kRecord, {}, primsChanged},
      {&g.shading,
       c.bvh.shading.data(),
       c.bvh.shading.size() * sizeof(gpu::GpuTriShading),
       kRecord,
       {},
       primsChanged},
      {&g.lights, c.lights.data(), c.lights.size() * sizeof(gpu::GpuLight), kRecord},
      {&g.objects, c.bvh.objects.data(), c.bvh.objects.size() * 4, kWord, {}, primsChanged},
  };
  Status st = okStatus();
  if (!release) {
    st = uploadArrays(ctx, g, items);
  } else {
    // One array after another, each host copy freed once its device copy is made.
    auto freeAfter = [&](const SceneArray& it, auto& host) {
      const SceneArray one[] = {it};
      if (st) st = uploadArrays(ctx, g, one);
      if (st) std::decay_t<decltype(host)>().swap(host);
    };
    freeAfter(items[0], release->bvh.wide);
    release->releasedPrimitives = bvh::firstReferences(c.bvh).size();  // (before they go)
    freeAfter(items[1], release->bvh.prims);
    freeAfter(items[2], release->bvh.shading);
    const SceneArray lights[] = {items[3]};
    if (st) st = uploadArrays(ctx, g, lights);
    freeAfter(items[4], release->bvh.objects);
    if (st) releaseHostTree(*release);
  }
  g.uploadMs = msSince(t0);
  return st;
}

}  // namespace

Result<GpuScene> uploadScene(vk::Context& ctx, const CompiledScene& c) {
  return uploadSceneFreeing(ctx, c, nullptr);
}

Result<GpuScene> uploadSceneReleasing(vk::Context& ctx, CompiledScene& c) {
  return uploadSceneFreeing(ctx, c, hostTreeReleasable(c) ? &c : nullptr);
}

Status uploadGeometry(vk::Context& ctx, GpuScene& g, const CompiledScene& c) {
  return uploadGeometryFreeing(ctx, g, c, nullptr);
}

namespace {

// The bounds a scene without a camera is framed by: its own, or an animated scene's at the
// start of its animation (in the scene's coordinates), so that every frame of it is framed
// alike: render --time t, each frame of a sequence, each unit of the farm.
void framingBounds(const Scene& scene, const CompiledScene& c, glm::vec3& lo, glm::vec3& hi) {
  lo = c.boundsMin;
  hi = c.boundsMax;
  if (!scene.animator || scene.time == scene.animator->start) return;
  Scene g;  // the geometry only (no textures): what a pose needs
  g.source = scene.source;
  g.materials = scene.materials;
  g.meshes = scene.meshes;
  g.instanceMeshes = scene.instanceMeshes;
  g.instances = scene.instances;
  g.spheres = scene.spheres;
  g.lights = scene.lights;
  g.origin = scene.origin;
  if (!scene.animator->pose(g, scene.animator->start)) return;
  sceneBounds(g, lo, hi);
  glm::vec3 shift(g.origin - scene.origin);
  lo += shift;
  hi += shift;
}

}  // namespace

Result<Camera> resolveCamera(const Scene& scene, const CompiledScene& c, const RenderSettings& s) {
  Camera cam = scene.camera;
  if (!scene.hasCamera) {
    // Frame the bounds: look at the centre from the +z side, slightly above, so that the
    // bounding sphere fits the vertical field of view.
    glm::vec3 lo, hi;
    framingBounds(scene, c, lo, hi);
    glm::vec3 centre = 0.5f * (lo + hi);
    float radius = std::max(0.5f * glm::length(hi - lo), 1e-3f);
    cam.fovY = 45.0f;
    float dist = radius / std::sin(glm::radians(cam.fovY) * 0.5f);
    cam.at = centre;
    cam.from = centre + dist * glm::normalize(glm::vec3(0.0f, 0.35f, 1.0f));
    cam.up = {0.0f, 1.0f, 0.0f};
  }
  // Positions on the command line are world coordinates; the scene's are relative to its origin.
  if (s.camera.from) cam.from = glm::vec3(*s.camera.from - scene.origin);
  if (s.camera.at) cam.at = glm::vec3(*s.camera.at - scene.origin);
  if (s.camera.up) cam.up = *s.camera.up;
  if (s.camera.fovY) cam.fovY = *s.camera.fovY;
  glm::vec3 w = cam.at - cam.from;
  float wl = glm::length(w);
  if (!(wl > 0.0f) || !std::isfinite(wl)) return Error{"degenerate camera: from and at coincide"};
  glm::vec3 side = glm::cross(w / wl, cam.up);
  if (!(glm::length(side) > 1e-6f * std::max(1.0f, glm::length(cam.up))))
    return Error{"degenerate camera: up is parallel to the view direction"};
  if (!(cam.fovY > 0.0f && cam.fovY < 180.0f))
    return Error{"degenerate camera: fov must be in (0, 180) degrees"};
  return cam;
}

}  // namespace whitted
