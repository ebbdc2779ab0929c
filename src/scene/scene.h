// The CPU scene: what every loader (glTF, NFF, JSON) produces and what the BVH builder and the
// renderer consume. Geometry is in world space (loaders apply node transforms); colours are
// linear RGB. See docs/MODEL.md for the meaning of every material coefficient.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "util/result.h"

namespace whitted {

// The four material classes of docs/MODEL.md ("Material classes").
enum class MaterialClass : uint32_t { Diffuse = 0, Metal = 1, Dielectric = 2, Polished = 3 };

// A texture reference of a glTF material: which texture, which coordinate set, and the
// KHR_texture_transform applied to the coordinates before the lookup.
struct TextureRef {
  int texture = -1;  // index into Scene::textures, -1 = none
  int texCoord = 0;  // 0: Mesh::uvs (TEXCOORD_0), 1: Mesh::uvs1 (TEXCOORD_1)
  // uv' = (transform * vec3(uv, 1)).xy; identity unless KHR_texture_transform says otherwise
  // (offset, rotation, scale composed as T * R * S, the extension's order).
  glm::mat3 transform{1.0f};
};

enum class AlphaMode : uint32_t { Opaque = 0, Mask = 1, Blend = 2 };

// glTF 2.0 metallic-roughness material and the extensions whitted reads, kept as the file
// states it: the class of docs/MODEL.md and its coefficients are derived per hit from these
// values and the texels (docs/MODEL.md, "glTF"). Factors multiply their textures.
struct PbrMaterial {
  glm::vec4 baseColor{1.0f};  // linear RGBA (baseColorFactor)
  float metallic = 1.0f;
  float roughness = 1.0f;
  float transmission = 0.0f;      // KHR_materials_transmission
  float ior = 1.5f;               // KHR_materials_ior
  bool thinWalled = true;         // no KHR_materials_volume (or thicknessFactor 0): a thin shell
  glm::vec3 attenuation{0.0f};    // Beer kappa per unit distance from KHR_materials_volume
  float specular = 1.0f;          // KHR_materials_specular specularFactor (scales F0)
  glm::vec3 specularColor{1.0f};  // KHR_materials_specular specularColorFactor
  float clearcoat = 0.0f;         // KHR_materials_clearcoat
  float clearcoatRoughness = 0.0f;
  glm::vec3 emissive{0.0f};  // emissiveFactor x KHR_materials_emissive_strength
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;
  bool doubleSided = false;
  float normalScale = 1.0f;
  float occlusionStrength = 1.0f;
  TextureRef baseColorTexture;          // sRGB RGBA
  TextureRef metallicRoughnessTexture;  // linear: G roughness, B metallic
  TextureRef normalTexture;             // linear tangent-space normal
  TextureRef occlusionTexture;          // linear: R occlusion
  TextureRef emissiveTexture;           // sRGB RGB
  TextureRef transmissionTexture;       // linear: R transmission
};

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
  // glTF materials: the class and the coefficients above are derived per hit from `gltf`
  // (docs/MODEL.md, "glTF"); the fields above then hold the values without textures, for the
  // tools that need one class per material.
  bool pbr = false;
  PbrMaterial gltf;
};

// Texture coordinate wrap modes (glTF sampler wrapS / wrapT).
enum class Wrap : uint32_t { Repeat = 0, MirroredRepeat = 1, ClampToEdge = 2 };

// An 8-bit RGBA texture as stored in the file; row 0 is the top row (texture coordinate
// v = 0, the glTF convention). Colour textures (base colour, emission) are sRGB-encoded,
// data textures (metallic-roughness, normal, occlusion, transmission) linear: a loader makes
// one Texture per (image, sampler, encoding) it uses.
struct Texture {
  std::string name;
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4 bytes
  Wrap wrapS = Wrap::Repeat;  // along u (x)
  Wrap wrapT = Wrap::Repeat;  // along v (y)
  bool nearest = false;       // magnification filter NEAREST (else bilinear)
  bool mipmaps = true;        // minification through a mip chain chosen by the ray footprint
  bool srgb = true;           // RGB channels sRGB-encoded (alpha is always linear)
};

// A triangle mesh in world space with one material. normals, uvs, uvs1, tangents and colors
// are either empty or have one entry per position. tangents: xyz the unit tangent along +u,
// w = +1 or -1 the handedness, bitangent = w cross(normal, tangent) (the MikkTSpace and glTF
// convention). colors: linear RGBA (COLOR_0), multiplying the base colour. Triangles are
// counter-clockwise seen from the front; every triangle is two-sided except those of a glTF
// material that is not doubleSided (and not transmissive), which are not seen from behind.
struct Mesh {
  std::string name;
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec2> uvs;
  std::vector<glm::vec2> uvs1;
  std::vector<glm::vec4> tangents;
  std::vector<glm::vec4> colors;
  std::vector<glm::uvec3> indices;
  uint32_t material = 0;
};

// A mesh of Scene::instanceMeshes (in its own space) placed in the scene by an affine map with
// a positive determinant (the loaders flatten mirrored ones: a mirror would flip the faces).
struct MeshInstance {
  uint32_t mesh = 0;
  glm::mat4 toWorld{1.0f};  // relative to Scene::origin, as every position
};

struct Sphere {
  glm::vec3 center{0.0f};
  float radius = 1.0f;
  uint32_t material = 0;
};

// A spherical light (docs/MODEL.md, "Soft shadows"); radius 0 is a true point light. A spot
// light (KHR_lights_punctual) scales its colour by the cone falloff of docs/MODEL.md
// ("Lights"): 1 inside innerCone, 0 outside outerCone (half-angles in radians around
// `direction`, the unit direction the light shines along).
struct Light {
  glm::vec3 position{0.0f};
  glm::vec3 color{1.0f};
  float radius = 0.0f;
  bool spot = false;
  glm::vec3 direction{0.0f, 0.0f, -1.0f};
  float innerCone = 0.0f;
  float outerCone = 0.785398163f;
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

class SceneAnimator;  // scene/animation.h

struct Scene {
  std::string source;  // the file it came from, for messages
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Mesh> meshes;
  std::vector<Sphere> spheres;
  // Meshes drawn through instances (LoadOptions::instances): each stored once in its own space,
  // drawn by every MeshInstance that names it. Empty unless the loader was asked to keep them;
  // flattenInstances turns them into world-space meshes.
  std::vector<Mesh> instanceMeshes;
  std::vector<MeshInstance> instances;
  std::vector<Light> lights;
  Ambient ambient;
  glm::vec3 background{0.0f};
  // Rays that miss see the ambient's sky-to-ground gradient (ambientPaper of the direction,
  // docs/MODEL.md, "Ambient") instead of `background`: the default of glTF files, which state no background.
  bool backgroundSky = false;
  Camera camera;
  bool hasCamera = false;  // false: the renderer frames the scene's bounds
  // World position of the scene's coordinate origin: every position above (geometry, lights,
  // camera) is relative to it. Loaders compute world coordinates in double and set it for a
  // scene 1e3 or more from the world origin, so that its float coordinates stay precise;
  // 0 otherwise. Camera positions given on the command line are world coordinates.
  glm::dvec3 origin{0.0};
  int width = 0;  // preferred image size from the file, 0 = unspecified
  int height = 0;
  // Set when the file animates anything (glTF animations, JSON motion): poses the scene at
  // any time (scene/animation.h). `time` is the time the geometry above is posed at.
  std::shared_ptr<const SceneAnimator> animator;
  double time = 0.0;

  // Triangles drawn, each instance's counted (what flattening would make).
  size_t triangleCount() const {
    size_t n = 0;
    for (const Mesh& m : meshes) n += m.indices.size();
    for (const MeshInstance& i : instances)
      if (i.mesh < instanceMeshes.size()) n += instanceMeshes[i.mesh].indices.size();
    return n;
  }
  // Triangles stored: each instanced mesh once.
  size_t uniqueTriangleCount() const {
    size_t n = 0;
    for (const Mesh& m : meshes) n += m.indices.size();
    for (const Mesh& m : instanceMeshes) n += m.indices.size();
    return n;
  }
};

struct LoadOptions {
  int gltfScene = -1;            // glTF: which scene, -1 = the file's default scene (or 0)
  int gltfCamera = 0;            // glTF: which camera, when the file has any
  std::string gltfSceneName;     // glTF: the scene of this name (overrides gltfScene when set)
  std::string gltfCameraName;    // glTF: the camera (node or camera name; overrides gltfCamera)
  bool gltfAllMeshes = false;    // glTF: every mesh once, untransformed, ignoring the nodes (tools, tests)
  double time = 0.0;             // the time (seconds) the animations are posed at
  int animation = -1;            // glTF: the one animation that plays (-1: all of them together)
  std::string animationName;     // glTF: the animation of this name (overrides `animation` when set)
  float plySphereRadius = 0.0f;  // PLY point clouds: the radius of vertices without one (0: none)
  // glTF: a mesh that several nodes (or EXT_mesh_gpu_instancing) draw, neither skinned nor
  // morphed, is kept once in Scene::instanceMeshes with a MeshInstance per drawing; false:
  // every drawing is a world-space copy in Scene::meshes.
  bool instances = false;
};

// The box of a mesh placed by `toWorld`: its vertices through the map, as those of its
// flattened copy (an empty mesh: lo = +inf, hi = -inf).
void meshBounds(const Mesh& mesh, const glm::mat4& toWorld, glm::vec3& lo, glm::vec3& hi);

// The triangles that flattening each instanced mesh's instances would add: (drawings - 1) x its
// triangles (0 for a mesh drawn once or never).
std::vector<size_t> copiedTriangles(const Scene& scene);
// Turns every instance of a mesh whose copies would add at most `keepCopiesAbove` triangles
// (copiedTriangles) into a world-space copy of its mesh in Scene::meshes (after the meshes
// already there, in instance order), and drops those meshes from instanceMeshes (the others
// keep their order). By default every instance: instanceMeshes and instances end empty.
// Returns the number of instances flattened.
size_t flattenInstances(Scene& scene, size_t keepCopiesAbove = SIZE_MAX);

// Loads a scene chosen by extension (.gltf, .glb, .nff, .ply, .json). On failure the error message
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
