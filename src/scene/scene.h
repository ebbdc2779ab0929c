// The CPU scene: what every loader (glTF, NFF, JSON) produces and what the BVH builder and the
// renderer consume. Geometry is in world space (loaders apply node transforms); colours are
// linear RGB. See docs/MODEL.md for the meaning of every material coefficient.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "util/result.h"

namespace whitted {

// The four material classes of docs/MODEL.md ("Material classes").
enum class MaterialClass : uint32_t { Diffuse = 0, Metal = 1, Dielectric = 2, Polished = 3 };

struct Material {
  std::string name;
  MaterialClass cls = MaterialClass::Diffuse;
  glm::vec3 kd{0.8f};          // diffuse reflectance (diffuse, polished)
  glm::vec3 ks{0.0f};          // specular reflectance (metal: kh = ks)
  float phong = 100.0f;        // Phong exponent N of the highlight (metal, dielectric, polished)
  float ior = 1.5f;            // index of refraction of a dielectric (outside medium is 1)
  glm::vec3 absorption{0.0f};  // Beer's law extinction kappa per unit distance (dielectric)
  float r0 = 0.05f;            // normal-incidence reflectance of the polish (polished)
  int texture = -1;            // index into Scene::textures multiplying kd, or -1
};

// An 8-bit RGBA texture, sRGB-encoded colour as stored in the file; row 0 is the top row
// (texture coordinate v = 0, the glTF convention).
struct Texture {
  std::string name;
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4 bytes
  bool repeat = true;         // wrap mode: repeat (true) or clamp to edge (false)
};

// A triangle mesh in world space with one material. normals and uvs are either empty or have
// one entry per position. Triangles are counter-clockwise seen from the front, but whitted
// treats every triangle as two-sided.
struct Mesh {
  std::string name;
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec2> uvs;
  std::vector<glm::uvec3> indices;
  uint32_t material = 0;
};

struct Sphere {
  glm::vec3 center{0.0f};
  float radius = 1.0f;
  uint32_t material = 0;
};

// A spherical light (docs/MODEL.md, "Soft shadows"); radius 0 is a true point light.
struct Light {
  glm::vec3 position{0.0f};
  glm::vec3 color{1.0f};
  float radius = 0.0f;
};

// The two-hemisphere ambient of docs/MODEL.md ("Ambient"): sky = A around `up`, ground = B.
struct Ambient {
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  glm::vec3 sky{0.2f};
  glm::vec3 ground{0.1f};
};

// Pinhole camera. fovY: vertical field of view in degrees across the full image height.
struct Camera {
  glm::vec3 from{0.0f, 0.0f, 5.0f};
  glm::vec3 at{0.0f};
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  float fovY = 45.0f;
};

struct Scene {
  std::string source;  // the file it came from, for messages
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Mesh> meshes;
  std::vector<Sphere> spheres;
  std::vector<Light> lights;
  Ambient ambient;
  glm::vec3 background{0.0f};
  Camera camera;
  bool hasCamera = false;  // false: the renderer frames the scene's bounds
  int width = 0;           // preferred image size from the file, 0 = unspecified
  int height = 0;

  size_t triangleCount() const {
    size_t n = 0;
    for (const Mesh& m : meshes) n += m.indices.size();
    return n;
  }
};

struct LoadOptions {
  int gltfScene = -1;          // glTF: which scene, -1 = the file's default scene (or 0)
  int gltfCamera = 0;          // glTF: which camera, when the file has any
  bool gltfAllMeshes = false;  // glTF: every mesh once, untransformed, ignoring the nodes (tools, tests)
};

// Loads a scene chosen by extension (.gltf, .glb, .nff, .json). On failure the error message
// is one to three lines naming the file and what is wrong.
Result<Scene> loadScene(const std::string& path, const LoadOptions& options = {});

// Loads a scene from the bytes of a file; `extension` (".gltf", ".glb", ".nff", ".json",
// case-insensitive) picks the loader, `nameForMessages` names it in errors, and relative
// references (glTF buffers and images, JSON mesh and texture files) are resolved against the
// directory part of `nameForMessages`. Never throws (as loadScene).
Result<Scene> loadSceneFromMemory(const std::string& bytes, const std::string& extension,
                                  const std::string& nameForMessages, const LoadOptions& options = {});

// Checks invariants every loader must guarantee (finite coordinates, indices in range, material
// indices in range, positive radii, non-degenerate camera). Loaders call it; tests too.
Status validateScene(const Scene& scene);

}  // namespace whitted
