// libFuzzer target: the glTF loader on arbitrary bytes, as .glb when they start with the GLB
// magic, else as .gltf; every mesh is also loaded without the node hierarchy, so accessor
// decoding is reached even when the input has no valid scene. The scene is loaded posed at a
// time, and an animated one is posed again at another (the animation paths: samplers, morph
// targets, skins). With the node hierarchy it is loaded again keeping its instances, whose
// two-level BVH is built (the instancing paths: EXT_mesh_gpu_instancing, the top level).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "bvh/bvh.h"
#include "scene/animation.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  bool glb = bytes.compare(0, 4, "glTF") == 0;
  const char* ext = glb ? ".glb" : ".gltf";
  const char* name = glb ? "fuzz.glb" : "fuzz.gltf";
  for (bool all : {false, true}) {
    whitted::LoadOptions options;
    options.gltfAllMeshes = all;
    options.time = 0.7;
    whitted::Result<whitted::Scene> r = whitted::loadSceneFromMemory(bytes, ext, name, options);
    if (r.ok() && !whitted::validateScene(*r).ok()) __builtin_trap();
    // (a pose may leave the finite range, e.g. a huge scale key: poseSceneFor validates it)
    if (r.ok() && r->animator && r->animator->pose(*r, 1.9).ok()) (void)whitted::validateScene(*r);
  }
  whitted::LoadOptions options;
  options.instances = true;
  whitted::Result<whitted::Scene> r = whitted::loadSceneFromMemory(bytes, ext, name, options);
  if (r.ok() && !whitted::validateScene(*r).ok()) __builtin_trap();
  // Small enough to build (the loader's counts are bounded; a hostile count is refused above).
  if (r.ok() && r->uniqueTriangleCount() < 100000 && r->instances.size() < 100000) {
    try {
      whitted::bvh::Bvh tree = whitted::bvh::buildTwoLevelBvh(*r);
      if (tree.instances > r->instances.size()) __builtin_trap();
    } catch (const std::length_error&) {
    }
  }
  return 0;
}
