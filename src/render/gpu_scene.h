// GpuScene: a compiled scene on the device. Built once per scene: BVH build (binned SAH),
// flatten, primitives in leaf order, material table, light list, textures, and the feature mask
// that the kernels are specialised to ("model only what the scene requires").
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bvh/bvh.h"
#include "render/coverage.h"
#include "render/settings.h"
#include "scene/scene.h"
#include "shared/gpu_types.h"
#include "util/result.h"
#include "vk/buffer.h"
#include "vk/context.h"

namespace whitted {

// What the scene needs, as kFeature* bits of gpu_types.h.
uint32_t sceneFeatures(const Scene& scene, const std::vector<gpu::GpuPrim>& prims,
                       const std::vector<gpu::GpuTriShading>& shading);

// The CPU half of a compiled scene: the flattened arrays exactly as they go to the device.
struct CompiledScene {
  bvh::Bvh bvh;
  std::vector<gpu::GpuMaterial> materials;
  // glTF materials, after `materials` in the material array (GpuMaterial::pbr is the texel).
  std::vector<gpu::GpuPbrMaterial> pbrMaterials;
  std::vector<gpu::GpuLight> lights;
  std::vector<gpu::GpuTexture> textures;
  std::vector<uint32_t> texels;
  uint32_t features = 0;
  // The material runs of a kFeatureCompactSpheres scene (gpu_types.h, GpuMaterialRun: the
  // count record first), the array the device reads in place of the shading records.
  std::vector<gpu::GpuMaterialRun> runs;
  // The tree's upper boxes, from which the renderer plans each frame's primary pass
  // (render/coverage.h): kept apart from the tree, which releaseHostTree may free.
  std::vector<CoverageBox> coverage;
  bool hostTreeReleased = false;
  size_t releasedPrimitives = 0;  // the tree's primitives, each counted once, once released
  Ambient ambient;
  glm::vec3 background{0.0f};
  bool backgroundSky = false;                  // misses see the ambient's gradient (Scene::backgroundSky)
  glm::vec3 boundsMin{0.0f}, boundsMax{0.0f};  // world space
  // World-space position of the device's coordinate origin: geometry and lights on the device
  // are relative to it (non-zero only for scenes far from the origin for their size).
  glm::dvec3 origin{0.0};
  // The dielectric objects, for the media a ray starts in (cameraMedia).
  struct Medium {
    uint32_t object = 0;
    bool sphere = false;
    glm::vec3 center{0.0f};       // sphere centre (device coordinates)
    float radius = 0.0f;          // sphere radius; for a mesh half its bounds diagonal
    std::vector<uint32_t> prims;  // its primitives (leaf order; an instance's in its own space)
    // An instanced mesh's: its record (gpu_types.h, kMediaInstance) and world-to-object map.
    uint32_t record = gpu::kNoInstance;
    glm::mat4 toObject{1.0f};
  };
  std::vector<Medium> media;
  double buildMs = 0;
  // How the tree was made, for --stats: "one level", "two levels: N instances, M trees", or
  // the instances flattened and why.
  std::string levels = "one level";
  // Bottom-level trees kept across poses of an animated scene with instances.
  bvh::BottomLevelCache bottom;
  // The device's bytes for the primitives: their records (GpuPrim or GpuSphere) and objects,
  // or a compact scene's runs; and for the whole scene.
  size_t primitiveBytes() const;
  size_t deviceBytes() const;
};

// Frees the host's copy of the tree and its primitives once they are uploaded, where nothing
// on the host reads them any more: a one-level scene whose media are spheres alone (the media
// list holds their centres and radii; a mesh's inside is found by crossing its triangles), its
// frames planned from `coverage`. At a 10^7-sphere cloud's peak, 83 bytes a sphere
// (docs/scaling.md). The counts stay in bvh.stats. Commands that trace rays on the host (bench,
// the reference tests) keep the tree by not calling it; a pose compiles it anew.
bool hostTreeReleasable(const CompiledScene& compiled);
void releaseHostTree(CompiledScene& compiled);

// The kernels' feature mask for a compiled scene: its features, or every optional one
// (specialize false); kFeatureInstances and kFeatureCompactSpheres follow the arrays either way.
uint32_t kernelFeatures(const CompiledScene& compiled, bool specialize);
// The material runs of primitives in leaf order (gpu_types.h, GpuMaterialRun): the count
// record, then a run wherever the material changes.
std::vector<gpu::GpuMaterialRun> materialRuns(const std::vector<gpu::GpuPrim>& prims);

Result<CompiledScene> compileScene(const Scene& scene, const RenderSettings& settings);
// Compiles again what moves with the scene's pose (scene/animation.h): the bounds and origin,
// the BVH, the feature mask, the lights and the media; the materials and textures of `c` are
// kept. `scene` must have the materials `c` was compiled with. buildMs is this step's time.
Status compileGeometry(CompiledScene& c, const Scene& scene, const RenderSettings& settings);

// The dielectric objects a point (device coordinates) is inside, outermost first, as a media
// entry of each (a primitive, or kMediaInstance | an instance record; at most gpu::kMaxMedia): spheres by
// distance, meshes by the parity of their crossings along a ray (closed meshes; docs/MODEL.md, "Media").
std::vector<uint32_t> mediaAt(const CompiledScene& compiled, glm::vec3 point);

// The scene arrays on the device. Each has a texel view (storage texel buffer, bindings
// kBindingSceneNodes.. of gpu_types.h) and a device address. Kernels read the views: on
// lavapipe a per-lane texel load is about 9x cheaper than a storage-buffer load
// (../shared/docs/LAVAPIPE.md). `texelAccess` is false when some array exceeds
// maxTexelBufferElements or the formats lack texel-buffer support; kernels are then
// specialised to read every array through its address.
struct GpuScene {
  vk::Buffer nodes, prims, shading, materials, lights, textures, texels, objects;
  bool texelAccess = true;
  double uploadMs = 0;
  size_t uploadBytes = 0;  // written by the last upload (a pose's refit: its top level alone)
};

// Uploads the arrays; a scene larger than the device's memory is an error naming the sizes.
Result<GpuScene> uploadScene(vk::Context& ctx, const CompiledScene& compiled);
// uploadScene, then releaseHostTree, each of the tree's host arrays freed as soon as its device
// copy is made: the render and view commands, which trace no ray on the host.
Result<GpuScene> uploadSceneReleasing(vk::Context& ctx, CompiledScene& compiled);
// Uploads again the arrays compileGeometry makes (nodes, primitives, shading, lights, objects)
// into new buffers, keeping the materials and textures; the device must not be using the old
// ones. A renderer of this GpuScene makes its descriptor sets anew for each render().
Status uploadGeometry(vk::Context& ctx, GpuScene& gpu, const CompiledScene& compiled);

// The camera the render uses: the scene's, else one framing the scene's bounds (an animated
// scene's at the start of its animation, whatever the time it is posed at), with the
// settings' overrides applied. Fails for a degenerate camera.
Result<Camera> resolveCamera(const Scene& scene, const CompiledScene& compiled, const RenderSettings& s);

}  // namespace whitted
