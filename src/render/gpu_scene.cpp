#include "render/gpu_scene.h"

#include "ref/geometry.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace whitted {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

gpu::GpuMaterial toGpu(const Material& m) {
  gpu::GpuMaterial g{};
  g.kd = m.kd;
  g.cls = static_cast<uint32_t>(m.cls);
  g.ks = m.ks;
  g.phong = m.phong;
  g.absorption = m.absorption;
  g.ior = m.ior;
  g.r0 = m.r0;
  g.textureIndex = m.texture;
  g.flags = 0;
  return g;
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
    uint32_t kind = p.kindMaterial >> 24, mat = p.kindMaterial & 0xffffffu;
    f |= kind == gpu::kPrimSphere ? gpu::kFeatureSpheres : gpu::kFeatureTriangles;
    if (kind == gpu::kPrimTriangle && p.id < shading.size() && !(f & gpu::kFeatureSmoothNormals) &&
        bendsNormals(p, shading[p.id]))
      f |= gpu::kFeatureSmoothNormals;
    if (mat < used.size()) used[mat] = true;
  }
  // Soft-shadow code only for lights with a radius (a point light's shadow is hard).
  for (const Light& l : scene.lights)
    if (l.radius > 0.0f) f |= gpu::kFeatureSphereLights;
  for (size_t i = 0; i < used.size(); ++i) {
    if (!used[i]) continue;
    const Material& m = scene.materials[i];
    constexpr uint32_t bits[] = {gpu::kFeatureDiffuse, gpu::kFeatureMetal, gpu::kFeatureDielectric,
                                 gpu::kFeaturePolished};
    f |= bits[static_cast<uint32_t>(m.cls)];
    if (m.texture >= 0 && (m.cls == MaterialClass::Diffuse || m.cls == MaterialClass::Polished))
      f |= gpu::kFeatureTextures;
  }
  return f;
}

size_t CompiledScene::deviceBytes() const {
  return bvh.nodes.size() * sizeof(gpu::GpuBvhNode) + bvh.prims.size() * (sizeof(gpu::GpuPrim) + 4) +
         bvh.shading.size() * sizeof(gpu::GpuTriShading) + materials.size() * sizeof(gpu::GpuMaterial) +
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
  return out;
}

}  // namespace

Result<CompiledScene> compileScene(const Scene& world, const RenderSettings& settings) {
  auto t0 = std::chrono::steady_clock::now();
  CompiledScene c;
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
    const Scene& scene = *scenePtr;
    bvh::BvhBuildOptions o;
    o.bins = settings.bvhBins;
    o.maxLeafSize = settings.bvhLeafSize;
    c.bvh = bvh::buildSceneBvh(scene, o);
    c.features = sceneFeatures(scene, c.bvh.prims, c.bvh.shading);
  } catch (const std::bad_alloc&) {
    return Error{world.source + ": out of memory while building the BVH"};
  }
  const Scene& scene = *scenePtr;

  for (const Material& m : scene.materials) {
    gpu::GpuMaterial g = toGpu(m);
    if (settings.metalSchlick) g.flags |= gpu::kMaterialFlagMetalSchlick;
    if (settings.polishedNl) g.flags |= gpu::kMaterialFlagPolishedNl;
    if (!settings.glassHighlightShadowed) g.flags |= gpu::kMaterialFlagHighlightUnshadowed;
    c.materials.push_back(g);
  }
  if (c.materials.empty()) c.materials.push_back(toGpu(Material{}));
  for (const Light& l : scene.lights) c.lights.push_back({l.position, l.radius, l.color, 0.0f});
  for (const Texture& t : scene.textures) {
    gpu::GpuTexture g{static_cast<uint32_t>(c.texels.size()), static_cast<uint32_t>(t.width),
                      static_cast<uint32_t>(t.height), t.repeat ? 1u : 0u};
    c.textures.push_back(g);
    size_t n = size_t(t.width) * t.height;
    size_t base = c.texels.size();
    c.texels.resize(base + n);
    std::memcpy(&c.texels[base], t.rgba.data(), n * 4);
  }
  // Dielectric objects and their primitives.
  for (size_t i = 0; i < c.bvh.prims.size(); ++i) {
    const gpu::GpuPrim& p = c.bvh.prims[i];
    uint32_t mat = p.kindMaterial & 0xffffffu;
    if (mat >= scene.materials.size() || scene.materials[mat].cls != MaterialClass::Dielectric) continue;
    uint32_t object = c.bvh.objects[i];
    auto it = std::find_if(c.media.begin(), c.media.end(),
                           [&](const CompiledScene::Medium& m) { return m.object == object; });
    if (it == c.media.end()) {
      c.media.push_back({object, (p.kindMaterial >> 24) == gpu::kPrimSphere, p.p0, p.p1.x, {}});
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
  c.ambient = scene.ambient;
  c.background = scene.background;
  c.buildMs = msSince(t0);
  return c;
}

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
    if (out.size() < gpu::kMaxMedia) out.push_back(m->prims.front());
  return out;
}

Result<GpuScene> uploadScene(vk::Context& ctx, const CompiledScene& c) {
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
  struct Item {
    vk::Buffer* dst;
    const void* data;
    size_t bytes;
    VkFormat format;  // of the texel view: 16-byte records as RGBA32UI, texels as R32UI
  };
  constexpr VkFormat kRecord = VK_FORMAT_R32G32B32A32_UINT, kWord = VK_FORMAT_R32_UINT;
  const Item items[] = {
      {&g.nodes, c.bvh.nodes.data(), c.bvh.nodes.size() * sizeof(gpu::GpuBvhNode), kRecord},
      {&g.prims, c.bvh.prims.data(), c.bvh.prims.size() * sizeof(gpu::GpuPrim), kRecord},
      {&g.shading, c.bvh.shading.data(), c.bvh.shading.size() * sizeof(gpu::GpuTriShading), kRecord},
      {&g.materials, c.materials.data(), c.materials.size() * sizeof(gpu::GpuMaterial), kRecord},
      {&g.lights, c.lights.data(), c.lights.size() * sizeof(gpu::GpuLight), kRecord},
      {&g.textures, c.textures.data(), c.textures.size() * sizeof(gpu::GpuTexture), kRecord},
      {&g.texels, c.texels.data(), c.texels.size() * 4, kWord},
      {&g.objects, c.bvh.objects.data(), c.bvh.objects.size() * 4, kWord},
  };
  // WHITTED_SCENE_ACCESS=address forces the address path (for measurements and its tests).
  const char* access = std::getenv("WHITTED_SCENE_ACCESS");
  g.texelAccess = vk::supportsUniformTexelFormat(ctx, kRecord) &&
                  vk::supportsUniformTexelFormat(ctx, kWord) && !(access && std::string(access) == "address");
  for (const Item& it : items) {
    auto b = vk::createBuffer(ctx, it.bytes, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT,
                              vk::MemoryKind::DeviceLocal);
    if (!b) return b.error();
    vk::uploadBytes(ctx, *b, it.data, it.bytes);
    bool whole = vk::createTexelView(ctx, *b, it.format, it.format == kRecord ? 16 : 4);
    g.texelAccess = g.texelAccess && whole;
    *it.dst = std::move(b.value());
  }
  g.uploadMs = msSince(t0);
  return g;
}

Result<Camera> resolveCamera(const Scene& scene, const CompiledScene& c, const RenderSettings& s) {
  Camera cam = scene.camera;
  if (!scene.hasCamera) {
    // Frame the bounds: look at the centre from the +z side, slightly above, so that the
    // bounding sphere fits the vertical field of view.
    glm::vec3 centre = 0.5f * (c.boundsMin + c.boundsMax);
    float radius = std::max(0.5f * glm::length(c.boundsMax - c.boundsMin), 1e-3f);
    cam.fovY = 45.0f;
    float dist = radius / std::sin(glm::radians(cam.fovY) * 0.5f);
    cam.at = centre;
    cam.from = centre + dist * glm::normalize(glm::vec3(0.0f, 0.35f, 1.0f));
    cam.up = {0.0f, 1.0f, 0.0f};
  }
  if (s.camera.from) cam.from = *s.camera.from;
  if (s.camera.at) cam.at = *s.camera.at;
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
