// glTF 2.0 loader (.gltf with external or data-URI buffers, .glb) on top of tinygltf.
//
// ---- glTF conventions of whitted (copied into the README) ----------------------------------
// Geometry: the default scene (or LoadOptions::gltfScene, or the scene named
// LoadOptions::gltfSceneName; a file without scenes uses every parentless node) is flattened
// into world space through the node hierarchy (matrix or TRS; under a negative determinant the
// winding is flipped and normals are transformed by the inverse transpose).
// EXT_mesh_gpu_instancing is expanded. Every triangle primitive (mode 4, strips 5 and fans 6
// converted; indexed or not) becomes one Mesh; points and lines are skipped. Sparse and
// normalized-integer accessors (KHR_mesh_quantization) are decoded. Missing or zero normals
// are replaced by area-weighted vertex normals (after morphing and skinning).
// Animation (glTF 2.0 "Animations", scene/animation.h): the file is posed at LoadOptions::time.
//   Every animation plays (LoadOptions::animation / animationName: one of them), each channel
//   sampled at the same time, held before its first and after its last key. Channels target a
//   node's translation, rotation, scale or morph weights; a channel without a target node, or
//   with another path (KHR_animation_pointer), is ignored. Animating a node that has a matrix
//   is an error (the specification forbids it), as are samplers whose input and output counts
//   differ, times that do not increase, non-finite keys and out-of-range indices.
//   Morph targets: POSITION, NORMAL and TANGENT targets, weighted by the node's animated
//   weights, else node.weights, else mesh.weights (else 0), added before skinning.
//   Skins: JOINTS_n / WEIGHTS_n for every n the primitive has (4 joints a set, any number of
//   joints in the skin), inverse bind matrices (identity when the skin has none); a skinned
//   vertex is the weighted sum of jointWorld * inverseBind applied to it, and the skinned
//   node's own transform is not applied (as the specification says). Skinned normals by the
//   inverse transpose of the blended matrix, tangents by the matrix. A vertex whose weights
//   sum to zero takes the node's transform. EXT_mesh_gpu_instancing on a skinned node is not
//   applied to it.
//   Cameras and lights under animated nodes move with them.
// Vertex attributes: TEXCOORD_0 -> Mesh::uvs, TEXCOORD_1 -> Mesh::uvs1 (other sets are not
//   read); COLOR_0 (float or normalized unsigned byte/short; VEC3 gets alpha 1) -> Mesh::colors,
//   linear, clamped to [0,1]; TANGENT -> Mesh::tangents: xyz by the node's world matrix
//   (not the inverse transpose: tangents lie in the surface), renormalised, w made +-1 by its
//   sign and flipped under a negative determinant (as the winding). A primitive without
//   TANGENT whose material has a normal texture gets MikkTSpace-convention tangents
//   (generateTangents, mesh_util.cpp) from the coordinate set that texture reads, computed in
//   world space: tangent along +u, bitangent = w cross(n, t) along -v (the image's up).
//
// Materials: every glTF material becomes Material::pbr = true with Material::gltf holding the
// file's values (docs/MODEL.md, "glTF", derives the shading from them per hit):
//   pbrMetallicRoughness baseColorFactor (RGBA), metallicFactor, roughnessFactor (clamped to
//   [0,1]); emissiveFactor x KHR_materials_emissive_strength emissiveStrength; alphaMode,
//   alphaCutoff; doubleSided; normalTexture.scale; occlusionTexture.strength;
//   KHR_materials_transmission transmissionFactor; KHR_materials_ior ior (default 1.5);
//   KHR_materials_volume: thinWalled = false only with thicknessFactor > 0, attenuation kappa =
//   -ln(clamp(attenuationColor, 1e-6, 1)) / attenuationDistance per channel (0 when the distance
//   is absent or infinite); KHR_materials_specular specularFactor, specularColorFactor;
//   KHR_materials_clearcoat clearcoatFactor, clearcoatRoughnessFactor. The textures of
//   specular and clearcoat, and any other extension, are ignored.
//   Texture slots (base colour, metallic-roughness, normal, occlusion, emissive, transmission)
//   become TextureRefs: texCoord 0 or 1 (another set is an error naming the material), and
//   KHR_texture_transform (offset, rotation, scale as the matrix T * R * S of the extension;
//   its texCoord overrides the slot's). One Texture per (image, sampler state, encoding) used:
//   base colour and emissive sRGB, the others linear; wrapS / wrapT per axis from the sampler
//   (REPEAT, MIRRORED_REPEAT, CLAMP_TO_EDGE; default REPEAT), nearest = magFilter NEAREST,
//   mipmaps unless minFilter is NEAREST or LINEAR (also with no sampler).
//   A primitive without a material gets a grey "default" one: kd 0.8, pbr with base colour
//   0.8, metallic 0, roughness 1.
// The one class of docs/MODEL.md (Material::cls and its coefficients, for the tools that want
// one class per material), in this order of precedence (r = roughnessFactor, C =
// baseColorFactor.rgb, M = metallicFactor, times the mean of the metallic-roughness texture's
// blue channel when there is one):
//   transmissionFactor > 0    -> dielectric, ior and absorption = the ior and kappa above
//   M >= 0.5                  -> metal, ks = C
//   clearcoatFactor > 0       -> polished, kd = C, r0 = material extras "r0" (default 0.04)
//   otherwise                 -> diffuse, kd = C
//   Diffuse and polished materials keep the base colour texture in Material::texture when it
//   reads TEXCOORD_0 (its transform is not applied there).
//   Phong exponent (all classes): N = clamp(2 / max(r^4, 1e-4) - 2, 1, 10000), the
//   Blinn-Phong exponent matching a Beckmann lobe of alpha = r^2 (N = 2/alpha^2 - 2).
// Lights (KHR_lights_punctual; whitted's lights do not fall off with distance):
//   point and spot: position from the node, colour = color x intensity / d^2, the irradiance
//        (candela / distance^2) the light gives at the centre of the scene's bounding box,
//        d = max(distance to that centre, half the bounding radius) -- so a file in any unit
//        gets a sensible brightness.
//   spot, in addition: Light::spot, direction = the node's world -Z (normalised), innerCone /
//        outerCone = innerConeAngle (default 0) / outerConeAngle (default pi/4), clamped to
//        0 <= inner < outer <= pi/2.
//   directional: a point light 100 bounding radii from the centre, opposite the light's
//        direction (the node's -Z), colour = color x intensity (lux is already irradiance).
//   Light radius from the light's extras {"radius": r} (default 0, a point light).
//   No light in the file: one point light of colour 1 at c + (0, 1.5 e, 0) + e t, c the
//   bounds centre, e the bounding radius (half the diagonal), t the horizontal unit vector
//   from c towards the camera (+Z without a camera).
// Ambient: scene (or root) extras {"ambient": {"up": [..], "sky": [..], "ground": [..]}};
//   otherwise whitted's defaults (sky 0.2, ground 0.1, up +Y).
// Background: Scene::backgroundSky = true (glTF states none): misses see the ambient's sky.
// Camera: the LoadOptions::gltfCamera-th node with a perspective camera, in depth-first
//   order of the scene, or the first whose node or camera is named LoadOptions::gltfCameraName
//   (an unknown name or index is an error listing the scene's perspective cameras): eye at the
//   node's world origin, looking down its -Z, up its +Y, fovY = yfov in degrees; aspectRatio,
//   znear, zfar are ignored. No camera: hasCamera = false (the renderer frames the bounds).
//   Orthographic cameras are skipped. An unknown scene name is an error listing the scenes.
// Required extensions: only those above (KHR_lights_punctual, KHR_materials_transmission,
//   _ior, _volume, _specular, _emissive_strength, _clearcoat, KHR_texture_transform) plus
//   KHR_mesh_quantization and EXT_mesh_gpu_instancing are accepted; any other entry of
//   extensionsRequired (Draco, meshopt, basisu, ...) refuses the file, naming it.
// ---------------------------------------------------------------------------------------------
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <tiny_gltf.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "scene/animation.h"
#include "scene/scene_internal.h"

namespace whitted::scene_detail {
namespace {

constexpr double kPi = 3.14159265358979323846;

const char* const kSupportedRequired[] = {"KHR_lights_punctual",     "KHR_materials_transmission",
                                          "KHR_materials_ior",       "KHR_materials_volume",
                                          "KHR_materials_specular",  "KHR_materials_emissive_strength",
                                          "KHR_materials_clearcoat", "KHR_texture_transform",
                                          "KHR_mesh_quantization",   "EXT_mesh_gpu_instancing"};

// ---- tinygltf glue --------------------------------------------------------------------------

// Keeps the encoded bytes; only the images a material uses are decoded (decodeTexture).
bool keepImageBytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                    const unsigned char* bytes, int size, void*) {
  image->image.assign(bytes, bytes + std::max(size, 0));
  image->as_is = true;
  return true;
}

std::string firstLines(const std::string& text) {
  std::string s = text;
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  size_t nl = s.find('\n');
  if (nl != std::string::npos) s = s.substr(0, nl);
  if (s.size() > 240) s = s.substr(0, 240) + "...";
  return s;
}

void checkGlbJsonDepth(const std::string& bytes) {
  if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0) return;  // tinygltf reports it
  uint32_t len = 0;
  std::memcpy(&len, bytes.data() + 12, 4);
  size_t n = std::min<size_t>(len, bytes.size() - 20);
  checkJsonDepth(bytes.data() + 20, n);
}

tinygltf::Model parseModel(const std::string& bytes, bool binary, const SourceInfo& src) {
  if (bytes.size() >= UINT_MAX) fail("file too large");
  if (binary) checkGlbJsonDepth(bytes);
  else checkJsonDepth(bytes.data(), bytes.size());
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keepImageBytes, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  auto len = static_cast<unsigned int>(bytes.size());
  bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn,
                                                 reinterpret_cast<const unsigned char*>(bytes.data()), len,
                                                 src.baseDir)
                   : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), len, src.baseDir);
  if (!ok) fail("invalid glTF: " + firstLines(err.empty() ? std::string("parse failed") : err));
  return model;
}

void checkRequiredExtensions(const tinygltf::Model& model) {
  for (const std::string& ext : model.extensionsRequired) {
    bool known = std::any_of(std::begin(kSupportedRequired), std::end(kSupportedRequired),
                             [&](const char* s) { return ext == s; });
    if (!known) fail("requires unsupported glTF extension '" + ext + "'");
  }
}

// ---- tinygltf::Value helpers ----------------------------------------------------------------

const tinygltf::Value* member(const tinygltf::Value& obj, const std::string& key) {
  if (!obj.IsObject() || !obj.Has(key)) return nullptr;
  return &obj.Get(key);
}

const tinygltf::Value* extension(const tinygltf::ExtensionMap& map, const std::string& name) {
  auto it = map.find(name);
  return it == map.end() ? nullptr : &it->second;
}

double numberOr(const tinygltf::Value* obj, const std::string& key, double fallback) {
  const tinygltf::Value* v = obj ? member(*obj, key) : nullptr;
  return v && v->IsNumber() ? v->GetNumberAsDouble() : fallback;
}

glm::vec3 vec3Of(const tinygltf::Value& v, const std::string& what) {
  if (!v.IsArray() || v.ArrayLen() != 3) fail(what + " must be an array of 3 numbers");
  glm::vec3 r;
  for (int i = 0; i < 3; ++i) {
    if (!v.Get(i).IsNumber()) fail(what + " must be an array of 3 numbers");
    r[i] = static_cast<float>(v.Get(i).GetNumberAsDouble());
  }
  return r;
}

// ---- accessors ------------------------------------------------------------------------------

int componentSize(int componentType) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

float decodeComponent(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(float(v) / 127.0f, -1.0f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? float(*p) / 255.0f : float(*p);
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(float(v) / 32767.0f, -1.0f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? float(v) / 65535.0f : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? float(double(v) / 4294967295.0) : float(v);
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

uint32_t decodeIndex(const unsigned char* p, int type) {
  if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) return *p;
  if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
    uint16_t v;
    std::memcpy(&v, p, 2);
    return v;
  }
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// `count` elements of `elemSize` bytes at `offset` in bufferView `view`, `stride` apart
// (0 = the view's stride or tightly packed). Returns the first byte; throws when out of bounds.
const unsigned char* viewData(const tinygltf::Model& m, int view, size_t offset, size_t count,
                              size_t elemSize, size_t& stride, const std::string& what) {
  if (view < 0 || static_cast<size_t>(view) >= m.bufferViews.size())
    fail(what + ": bufferView " + std::to_string(view) + " does not exist");
  const tinygltf::BufferView& bv = m.bufferViews[static_cast<size_t>(view)];
  if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= m.buffers.size())
    fail(what + ": buffer " + std::to_string(bv.buffer) + " does not exist");
  const std::vector<unsigned char>& data = m.buffers[static_cast<size_t>(bv.buffer)].data;
  if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset)
    fail(what + ": bufferView " + std::to_string(view) + " exceeds its buffer");
  if (stride == 0) stride = bv.byteStride ? bv.byteStride : elemSize;
  if (stride < elemSize) fail(what + ": byteStride smaller than an element");
  if (count > 0) {
    if (offset > bv.byteLength || bv.byteLength - offset < elemSize ||
        (count - 1) > (bv.byteLength - offset - elemSize) / stride)
      fail(what + ": accessor exceeds its bufferView");
  }
  return data.data() + bv.byteOffset + offset;
}

const tinygltf::Accessor& accessorAt(const tinygltf::Model& m, int index, const std::string& what) {
  if (index < 0 || static_cast<size_t>(index) >= m.accessors.size())
    fail(what + ": accessor " + std::to_string(index) + " does not exist");
  return m.accessors[static_cast<size_t>(index)];
}

void applySparse(const tinygltf::Model& m, const tinygltf::Accessor& a, int comps, std::vector<float>& out,
                 const std::string& what) {
  const auto& sp = a.sparse;
  if (sp.count < 0 || static_cast<size_t>(sp.count) > a.count) fail(what + ": sparse count out of range");
  if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0) fail(what + ": negative sparse byteOffset");
  int isize = componentSize(sp.indices.componentType);
  if (isize == 0 || sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
      sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ||
      sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT)
    fail(what + ": invalid sparse index type");
  size_t n = static_cast<size_t>(sp.count);
  size_t csize = static_cast<size_t>(componentSize(a.componentType));
  size_t istride = static_cast<size_t>(isize), vstride = csize * static_cast<size_t>(comps);
  const unsigned char* idx = viewData(m, sp.indices.bufferView, size_t(sp.indices.byteOffset), n, istride,
                                      istride, what + " sparse indices");
  const unsigned char* val = viewData(m, sp.values.bufferView, size_t(sp.values.byteOffset), n, vstride,
                                      vstride, what + " sparse values");
  for (size_t i = 0; i < n; ++i) {
    uint32_t target = decodeIndex(idx + i * istride, sp.indices.componentType);
    if (target >= a.count) fail(what + ": sparse index out of range");
    for (int c = 0; c < comps; ++c)
      out[size_t(target) * size_t(comps) + size_t(c)] =
          decodeComponent(val + i * vstride + size_t(c) * csize, a.componentType, a.normalized);
  }
}

// The accessor's elements as floats (count x components), sparse substitution applied.
std::vector<float> readFloats(const tinygltf::Model& m, int index, int type, const std::string& what) {
  const tinygltf::Accessor& a = accessorAt(m, index, what);
  if (a.type != type) fail(what + ": unexpected accessor type");
  int csize = componentSize(a.componentType);
  if (csize == 0) fail(what + ": unsupported component type " + std::to_string(a.componentType));
  int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  size_t elem = size_t(csize) * size_t(comps);
  if (a.count > kMaxElements) fail(what + ": too many elements");
  std::vector<float> out(a.count * size_t(comps), 0.0f);
  if (a.bufferView >= 0) {
    size_t stride = 0;
    const unsigned char* p = viewData(m, a.bufferView, a.byteOffset, a.count, elem, stride, what);
    for (size_t i = 0; i < a.count; ++i)
      for (int c = 0; c < comps; ++c)
        out[i * size_t(comps) + size_t(c)] =
            decodeComponent(p + i * stride + size_t(c) * size_t(csize), a.componentType, a.normalized);
  }
  if (a.sparse.isSparse) applySparse(m, a, comps, out, what);
  return out;
}

std::vector<uint32_t> readIndices(const tinygltf::Model& m, int index) {
  const std::string what = "indices";
  const tinygltf::Accessor& a = accessorAt(m, index, what);
  int t = a.componentType;
  if (a.type != TINYGLTF_TYPE_SCALAR ||
      (t != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && t != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
       t != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
    fail("index accessor " + std::to_string(index) + " is not an unsigned integer scalar");
  std::vector<float> asFloat;  // sparse index accessors are rare: decode through floats
  if (a.sparse.isSparse) {
    std::vector<float> f = readFloats(m, index, TINYGLTF_TYPE_SCALAR, what);
    std::vector<uint32_t> out(f.size());
    for (size_t i = 0; i < f.size(); ++i) out[i] = static_cast<uint32_t>(f[i]);
    return out;
  }
  if (a.count > kMaxElements) fail("too many indices");
  std::vector<uint32_t> out(a.count, 0u);
  if (a.bufferView < 0) return out;
  size_t stride = 0;
  size_t csize = static_cast<size_t>(componentSize(t));
  const unsigned char* p = viewData(m, a.bufferView, a.byteOffset, a.count, csize, stride, what);
  for (size_t i = 0; i < a.count; ++i) out[i] = decodeIndex(p + i * stride, t);
  return out;
}

// ---- the loader -----------------------------------------------------------------------------

struct CameraNode {
  int camera;
  int node;
  glm::mat4 world;
};

struct LightNode {
  int light;
  glm::mat4 world;
};

// What a texture slot of a material refers to before the loader turns it into a TextureRef.
struct SlotInfo {
  int index = -1;  // glTF texture, -1 = none
  int texCoord = 0;
  const tinygltf::Value* transform = nullptr;  // the KHR_texture_transform object, if any
};

template <class Info>
SlotInfo slotOf(const Info& info) {
  return {info.index, info.texCoord, extension(info.extensions, "KHR_texture_transform")};
}

// A textureInfo inside an extension object (e.g. KHR_materials_transmission), not parsed by
// tinygltf: {"index": i, "texCoord": n, "extensions": {"KHR_texture_transform": {..}}}.
SlotInfo slotOf(const tinygltf::Value* ext, const std::string& key, const std::string& what) {
  SlotInfo s;
  const tinygltf::Value* info = ext ? member(*ext, key) : nullptr;
  if (!info) return s;
  if (!info->IsObject()) fail(what + ": " + key + " must be an object");
  const tinygltf::Value* index = member(*info, "index");
  if (!index || !index->IsNumber()) fail(what + ": " + key + " has no texture index");
  s.index = index->GetNumberAsInt();
  s.texCoord = static_cast<int>(numberOr(info, "texCoord", 0.0));
  if (const tinygltf::Value* exts = member(*info, "extensions"))
    s.transform = member(*exts, "KHR_texture_transform");
  return s;
}

glm::vec2 vec2Or(const tinygltf::Value* obj, const std::string& key, glm::vec2 fallback,
                 const std::string& what) {
  const tinygltf::Value* v = obj ? member(*obj, key) : nullptr;
  if (!v) return fallback;
  if (!v->IsArray() || v->ArrayLen() != 2 || !v->Get(0).IsNumber() || !v->Get(1).IsNumber())
    fail(what + ": " + key + " must be an array of 2 numbers");
  return {static_cast<float>(v->Get(0).GetNumberAsDouble()),
          static_cast<float>(v->Get(1).GetNumberAsDouble())};
}

Wrap wrapOf(int mode, const std::string& what) {
  switch (mode) {
    case TINYGLTF_TEXTURE_WRAP_REPEAT: return Wrap::Repeat;
    case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return Wrap::MirroredRepeat;
    case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return Wrap::ClampToEdge;
    default: fail(what + ": invalid wrap mode " + std::to_string(mode));
  }
}

float clamp01(double v, double fallback) {
  if (!std::isfinite(v)) v = fallback;
  return static_cast<float>(std::clamp(v, 0.0, 1.0));
}

std::string quoted(const std::string& name) { return name.empty() ? std::string() : " '" + name + "'"; }

// "a, b, c" for at most 8 items, then ", ... (N in all)".
std::string listOf(const std::vector<std::string>& items) {
  std::string s;
  for (size_t i = 0; i < items.size() && i < 8; ++i) s += (i ? ", " : "") + items[i];
  if (items.size() > 8) s += ", ... (" + std::to_string(items.size()) + " in all)";
  return s.empty() ? std::string("none") : s;
}

struct GltfLoader {
  const tinygltf::Model& model;
  const LoadOptions& options;
  Scene scene;
  OriginPlacer placer{scene};  // node transforms are composed in double, then placed
  int defaultMaterial = -1;
  // (image, wrapS, wrapT, nearest, mipmaps, srgb) -> Scene::textures index
  std::map<std::tuple<int, Wrap, Wrap, bool, bool, bool>, int> textureOf;
  std::map<int, int> decodedImage;  // image -> the first Scene::textures index holding its pixels
  std::vector<CameraNode> cameras;
  std::vector<LightNode> lights;
  // Posing a loaded scene again (GltfAnimator): the materials are given, no texture is decoded.
  bool posing = false;

  GltfLoader(const tinygltf::Model& m, const LoadOptions& o) : model(m), options(o) {}

  // ---- Animation: each node's pose at options.time, where a channel targets it.
  struct NodePose {
    bool hasT = false, hasR = false, hasS = false, hasW = false;
    glm::dvec3 translation{0.0};
    glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
    glm::dvec3 scale{1.0};
    std::vector<float> weights;
  };
  std::vector<NodePose> poses;
  std::vector<std::string> playing;  // the animations that play
  double animStart = 0.0, animEnd = 0.0;
  std::vector<glm::dmat4> worlds;  // every node's world transform (skins), made on first use

  std::string animationName(size_t i) const {
    return "animation " + std::to_string(i) + quoted(model.animations[i].name);
  }

  // The animations that play: all, or the one LoadOptions names.
  std::vector<size_t> chosenAnimations() const {
    std::vector<size_t> all;
    for (size_t i = 0; i < model.animations.size(); ++i) all.push_back(i);
    std::vector<std::string> names;
    for (size_t i : all) names.push_back(std::to_string(i) + quoted(model.animations[i].name));
    if (!options.animationName.empty()) {
      for (size_t i : all)
        if (model.animations[i].name == options.animationName) return {i};
      fail("no animation is named '" + options.animationName + "' (the file's animations: " + listOf(names) +
           ")");
    }
    if (options.animation < 0) return all;
    if (static_cast<size_t>(options.animation) >= all.size())
      fail("animation " + std::to_string(options.animation) +
           " does not exist (the file's animations: " + listOf(names) + ")");
    return {static_cast<size_t>(options.animation)};
  }

  size_t morphTargets(int node) const {
    int mesh = model.nodes[static_cast<size_t>(node)].mesh;
    if (mesh < 0 || static_cast<size_t>(mesh) >= model.meshes.size()) return 0;
    const tinygltf::Mesh& m = model.meshes[static_cast<size_t>(mesh)];
    return m.primitives.empty() ? 0 : m.primitives[0].targets.size();
  }

  // Every channel of every animation is read and checked; those that play are sampled at
  // options.time into `poses`.
  void animate() {
    poses.assign(model.nodes.size(), NodePose{});
    std::vector<size_t> chosen = chosenAnimations();
    std::vector<char> plays(model.animations.size(), 0);
    for (size_t i : chosen) plays[i] = 1;
    bool any = false;
    for (size_t ai = 0; ai < model.animations.size(); ++ai) {
      const tinygltf::Animation& anim = model.animations[ai];
      const std::string aw = animationName(ai);
      if (plays[ai]) playing.push_back(aw);
      for (size_t ci = 0; ci < anim.channels.size(); ++ci) {
        const tinygltf::AnimationChannel& ch = anim.channels[ci];
        const std::string what = aw + " channel " + std::to_string(ci);
        const std::string& path = ch.target_path;
        bool known = path == "translation" || path == "rotation" || path == "scale" || path == "weights";
        if (ch.target_node < 0 || !known) continue;  // no target, or KHR_animation_pointer
        if (static_cast<size_t>(ch.target_node) >= model.nodes.size())
          fail(what + ": target node " + std::to_string(ch.target_node) + " does not exist");
        const tinygltf::Node& node = model.nodes[static_cast<size_t>(ch.target_node)];
        if (path != "weights" && !node.matrix.empty())
          fail(what + ": node " + std::to_string(ch.target_node) + " has a matrix and cannot be animated");
        if (ch.sampler < 0 || static_cast<size_t>(ch.sampler) >= anim.samplers.size())
          fail(what + ": sampler " + std::to_string(ch.sampler) + " does not exist");
        const tinygltf::AnimationSampler& smp = anim.samplers[static_cast<size_t>(ch.sampler)];
        KeyframeTrack k;
        const std::string interp = smp.interpolation.empty() ? "LINEAR" : smp.interpolation;
        if (interp == "STEP") k.interpolation = Interpolation::Step;
        else if (interp == "LINEAR") k.interpolation = Interpolation::Linear;
        else if (interp == "CUBICSPLINE") k.interpolation = Interpolation::CubicSpline;
        else fail(what + ": unknown interpolation '" + interp + "'");
        k.times = readFloats(model, smp.input, TINYGLTF_TYPE_SCALAR, what + " input");
        int type = TINYGLTF_TYPE_VEC3;
        k.comps = 3;
        if (path == "rotation") type = TINYGLTF_TYPE_VEC4, k.comps = 4, k.rotation = true;
        if (path == "weights") {
          type = TINYGLTF_TYPE_SCALAR;
          size_t targets = morphTargets(ch.target_node);
          if (targets == 0)
            fail(what + ": animates the weights of node " + std::to_string(ch.target_node) +
                 ", whose mesh has no morph targets");
          k.comps = static_cast<int>(targets);
        }
        k.values = readFloats(model, smp.output, type, what + " output");
        std::string problem = trackProblem(k);
        if (!problem.empty()) fail(what + ": " + problem);
        if (!plays[ai]) continue;
        double t0 = k.times.front(), t1 = k.times.back();
        animStart = any ? std::min(animStart, t0) : t0;
        animEnd = any ? std::max(animEnd, t1) : t1;
        any = true;
        std::vector<float> v(size_t(k.comps));
        sampleTrack(k, options.time, v.data());
        NodePose& p = poses[static_cast<size_t>(ch.target_node)];
        if (path == "translation") p.hasT = true, p.translation = glm::dvec3(v[0], v[1], v[2]);
        else if (path == "rotation") p.hasR = true, p.rotation = glm::dquat(v[3], v[0], v[1], v[2]);
        else if (path == "scale") p.hasS = true, p.scale = glm::dvec3(v[0], v[1], v[2]);
        else p.hasW = true, p.weights = v;
      }
    }
  }

  // The world transform of node `index` (in double), through its parents.
  const glm::dmat4& worldOf(int index) {
    const size_t n = model.nodes.size();
    if (worlds.empty()) {
      std::vector<int> parent(n, -1);
      for (size_t i = 0; i < n; ++i)
        for (int c : model.nodes[i].children)
          if (c >= 0 && static_cast<size_t>(c) < n) parent[static_cast<size_t>(c)] = static_cast<int>(i);
      worlds.assign(n, glm::dmat4(1.0));
      std::vector<char> done(n, 0);
      std::vector<int> chain;
      for (size_t i = 0; i < n; ++i) {
        chain.clear();
        for (int j = static_cast<int>(i); j >= 0 && !done[static_cast<size_t>(j)];
             j = parent[static_cast<size_t>(j)]) {
          if (chain.size() >= n) fail("node " + std::to_string(i) + ": a cycle in the node hierarchy");
          chain.push_back(j);
        }
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
          size_t j = static_cast<size_t>(*it);
          int p = parent[j];
          worlds[j] = (p >= 0 ? worlds[static_cast<size_t>(p)] : glm::dmat4(1.0)) * localMatrix(*it);
          done[j] = 1;
        }
      }
    }
    return worlds[static_cast<size_t>(index)];
  }

  // The Scene texture of glTF texture `index` as a slot of `srgb` encoding reads it: one per
  // (image, sampler state, encoding); -1 when the texture has no image whitted can read.
  int texture(int index, bool srgb, const std::string& what) {
    if (index < 0 || static_cast<size_t>(index) >= model.textures.size())
      fail(what + ": texture " + std::to_string(index) + " does not exist");
    const tinygltf::Texture& t = model.textures[static_cast<size_t>(index)];
    if (t.source < 0) return -1;
    if (static_cast<size_t>(t.source) >= model.images.size())
      fail(what + ": image " + std::to_string(t.source) + " does not exist");
    Wrap wrapS = Wrap::Repeat, wrapT = Wrap::Repeat;
    bool nearest = false, mipmaps = true;
    if (t.sampler >= 0) {
      if (static_cast<size_t>(t.sampler) >= model.samplers.size())
        fail(what + ": sampler " + std::to_string(t.sampler) + " does not exist");
      const tinygltf::Sampler& s = model.samplers[static_cast<size_t>(t.sampler)];
      std::string sw = "sampler " + std::to_string(t.sampler);
      wrapS = wrapOf(s.wrapS, sw + " wrapS");
      wrapT = wrapOf(s.wrapT, sw + " wrapT");
      nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
      mipmaps =
          s.minFilter != TINYGLTF_TEXTURE_FILTER_NEAREST && s.minFilter != TINYGLTF_TEXTURE_FILTER_LINEAR;
    }
    auto key = std::make_tuple(t.source, wrapS, wrapT, nearest, mipmaps, srgb);
    auto it = textureOf.find(key);
    if (it != textureOf.end()) return it->second;
    Texture tex;
    if (auto d = decodedImage.find(t.source); d != decodedImage.end()) {
      const Texture& from = scene.textures[static_cast<size_t>(d->second)];
      tex.name = from.name;
      tex.width = from.width;
      tex.height = from.height;
      tex.rgba = from.rgba;
    } else {
      const tinygltf::Image& img = model.images[static_cast<size_t>(t.source)];
      std::string name = img.uri.empty() ? "image " + std::to_string(t.source) : "image '" + img.uri + "'";
      if (img.image.empty()) {
        if (!img.uri.empty()) fail("missing image file '" + img.uri + "'");
        fail(name + " has no data");
      }
      tex = decodeTexture(img.image.data(), img.image.size(), name);
      tex.name = img.name.empty() ? img.uri : img.name;
    }
    tex.wrapS = wrapS;
    tex.wrapT = wrapT;
    tex.nearest = nearest;
    tex.mipmaps = mipmaps;
    tex.srgb = srgb;
    scene.textures.push_back(std::move(tex));
    int result = static_cast<int>(scene.textures.size()) - 1;
    textureOf[key] = result;
    decodedImage.emplace(t.source, result);
    return result;
  }

  // A material's texture slot: the texture, its coordinate set and KHR_texture_transform
  // (offset, rotation, scale as T * R * S; its texCoord overrides the slot's).
  TextureRef textureRef(const SlotInfo& slot, bool srgb, const std::string& what, const char* name) {
    TextureRef ref;
    if (slot.index < 0) return ref;
    std::string w = what + " " + name;
    ref.texCoord = slot.texCoord;
    if (const tinygltf::Value* x = slot.transform) {
      if (!x->IsObject()) fail(w + ": KHR_texture_transform must be an object");
      glm::vec2 offset = vec2Or(x, "offset", glm::vec2(0.0f), w + " KHR_texture_transform");
      glm::vec2 scale = vec2Or(x, "scale", glm::vec2(1.0f), w + " KHR_texture_transform");
      float rotation = static_cast<float>(numberOr(x, "rotation", 0.0));
      if (const tinygltf::Value* tc = member(*x, "texCoord"); tc && tc->IsNumber())
        ref.texCoord = tc->GetNumberAsInt();
      float c = std::cos(rotation), s = std::sin(rotation);
      glm::mat3 T(1, 0, 0, 0, 1, 0, offset.x, offset.y, 1);  // column-major, as in GLSL
      glm::mat3 R(c, s, 0, -s, c, 0, 0, 0, 1);
      glm::mat3 S(scale.x, 0, 0, 0, scale.y, 0, 0, 0, 1);
      ref.transform = T * R * S;
      for (int i = 0; i < 3; ++i)
        if (!isFinite(ref.transform[i])) fail(w + ": KHR_texture_transform is not finite");
    }
    if (ref.texCoord != 0 && ref.texCoord != 1)
      fail(w + " uses TEXCOORD_" + std::to_string(ref.texCoord) +
           " (whitted reads TEXCOORD_0 and TEXCOORD_1)");
    ref.texture = texture(slot.index, srgb, w);
    return ref;
  }

  static float phongFromRoughness(double r) {
    double r4 = std::pow(std::clamp(r, 0.0, 1.0), 4.0);
    return static_cast<float>(std::clamp(2.0 / std::max(r4, 1e-4) - 2.0, 1.0, 10000.0));
  }

  // The mean of one channel of a texture, in [0, 1].
  double meanChannel(int texture, int channel) const {
    const Texture& t = scene.textures[static_cast<size_t>(texture)];
    double sum = 0.0;
    for (size_t i = static_cast<size_t>(channel); i < t.rgba.size(); i += 4) sum += t.rgba[i];
    size_t n = t.rgba.size() / 4;
    return n ? sum / (255.0 * double(n)) : 0.0;
  }

  PbrMaterial pbrOf(const tinygltf::Material& gm, const std::string& what) {
    const auto& pbr = gm.pbrMetallicRoughness;
    PbrMaterial g;
    for (size_t i = 0; i < 4 && i < pbr.baseColorFactor.size(); ++i)
      g.baseColor[static_cast<int>(i)] = clamp01(pbr.baseColorFactor[i], 1.0);
    g.metallic = clamp01(pbr.metallicFactor, 1.0);
    g.roughness = clamp01(pbr.roughnessFactor, 1.0);
    double strength =
        numberOr(extension(gm.extensions, "KHR_materials_emissive_strength"), "emissiveStrength", 1.0);
    if (!std::isfinite(strength) || strength < 0.0) fail(what + ": invalid emissiveStrength");
    for (size_t i = 0; i < 3 && i < gm.emissiveFactor.size(); ++i)
      g.emissive[static_cast<int>(i)] = clamp01(gm.emissiveFactor[i], 0.0) * static_cast<float>(strength);
    if (gm.alphaMode == "OPAQUE" || gm.alphaMode.empty()) g.alphaMode = AlphaMode::Opaque;
    else if (gm.alphaMode == "MASK") g.alphaMode = AlphaMode::Mask;
    else if (gm.alphaMode == "BLEND") g.alphaMode = AlphaMode::Blend;
    else fail(what + ": unknown alphaMode '" + gm.alphaMode + "'");
    g.alphaCutoff = std::isfinite(gm.alphaCutoff) && gm.alphaCutoff >= 0.0 ? float(gm.alphaCutoff) : 0.5f;
    g.doubleSided = gm.doubleSided;
    g.normalScale = std::isfinite(gm.normalTexture.scale) ? float(gm.normalTexture.scale) : 1.0f;
    g.occlusionStrength = clamp01(gm.occlusionTexture.strength, 1.0);

    const tinygltf::Value* transmission = extension(gm.extensions, "KHR_materials_transmission");
    g.transmission = clamp01(numberOr(transmission, "transmissionFactor", 0.0), 0.0);
    double ior = numberOr(extension(gm.extensions, "KHR_materials_ior"), "ior", 1.5);
    g.ior = std::isfinite(ior) && ior > 0.0 ? static_cast<float>(ior) : 1.5f;
    const tinygltf::Value* volume = extension(gm.extensions, "KHR_materials_volume");
    double thickness = numberOr(volume, "thicknessFactor", 0.0);
    g.thinWalled = !(volume && std::isfinite(thickness) && thickness > 0.0);
    g.attenuation = absorption(volume, what);
    const tinygltf::Value* specular = extension(gm.extensions, "KHR_materials_specular");
    g.specular = clamp01(numberOr(specular, "specularFactor", 1.0), 1.0);
    if (const tinygltf::Value* c = specular ? member(*specular, "specularColorFactor") : nullptr) {
      g.specularColor = vec3Of(*c, what + " specularColorFactor");
      if (!isFinite(g.specularColor)) fail(what + ": specularColorFactor is not finite");
      g.specularColor = glm::max(g.specularColor, glm::vec3(0.0f));
    }
    const tinygltf::Value* clearcoat = extension(gm.extensions, "KHR_materials_clearcoat");
    g.clearcoat = clamp01(numberOr(clearcoat, "clearcoatFactor", 0.0), 0.0);
    g.clearcoatRoughness = clamp01(numberOr(clearcoat, "clearcoatRoughnessFactor", 0.0), 0.0);

    g.baseColorTexture = textureRef(slotOf(pbr.baseColorTexture), true, what, "baseColorTexture");
    g.metallicRoughnessTexture =
        textureRef(slotOf(pbr.metallicRoughnessTexture), false, what, "metallicRoughnessTexture");
    g.normalTexture = textureRef(slotOf(gm.normalTexture), false, what, "normalTexture");
    g.occlusionTexture = textureRef(slotOf(gm.occlusionTexture), false, what, "occlusionTexture");
    g.emissiveTexture = textureRef(slotOf(gm.emissiveTexture), true, what, "emissiveTexture");
    g.transmissionTexture =
        textureRef(slotOf(transmission, "transmissionTexture", what), false, what, "transmissionTexture");
    return g;
  }

  Material material(const tinygltf::Material& gm, size_t index) {
    const std::string what = "material " + std::to_string(index) + quoted(gm.name);
    Material m;
    m.name = gm.name;
    m.pbr = true;
    m.gltf = pbrOf(gm, what);
    const PbrMaterial& g = m.gltf;
    // The one class of tools that want one (docs/MODEL.md's four), first match wins.
    glm::vec3 base = glm::vec3(g.baseColor);
    float metallic = g.metallic;
    if (g.metallicRoughnessTexture.texture >= 0)
      metallic *= static_cast<float>(meanChannel(g.metallicRoughnessTexture.texture, 2));
    m.phong = phongFromRoughness(g.roughness);
    int baseTexture = g.baseColorTexture.texCoord == 0 ? g.baseColorTexture.texture : -1;
    if (g.transmission > 0.0f) {
      m.cls = MaterialClass::Dielectric;
      m.ior = g.ior;
      m.absorption = g.attenuation;
      m.kd = glm::vec3(0.0f);
    } else if (metallic >= 0.5f) {
      m.cls = MaterialClass::Metal;
      m.ks = base;
      m.kd = glm::vec3(0.0f);
    } else if (g.clearcoat > 0.0f) {
      m.cls = MaterialClass::Polished;
      m.kd = base;
      m.r0 = static_cast<float>(std::clamp(numberOr(&gm.extras, "r0", 0.04), 0.0, 1.0));
      m.texture = baseTexture;
    } else {
      m.cls = MaterialClass::Diffuse;
      m.kd = base;
      m.texture = baseTexture;
    }
    return m;
  }

  static glm::vec3 absorption(const tinygltf::Value* volume, const std::string& what) {
    if (!volume) return glm::vec3(0.0f);
    double dist = numberOr(volume, "attenuationDistance", INFINITY);
    if (!std::isfinite(dist) || dist <= 0.0) return glm::vec3(0.0f);
    glm::vec3 color(1.0f);
    if (const tinygltf::Value* c = member(*volume, "attenuationColor"))
      color = vec3Of(*c, what + " attenuationColor");
    glm::vec3 k;
    for (int i = 0; i < 3; ++i)
      k[i] = static_cast<float>(-std::log(std::clamp(double(color[i]), 1e-6, 1.0)) / dist);
    return k;
  }

  uint32_t materialIndex(int index) {
    if (index < 0) {
      if (defaultMaterial < 0) {
        Material m;
        m.name = "default";
        m.kd = glm::vec3(0.8f);
        m.pbr = true;  // the same grey diffuse as a glTF material
        m.gltf.baseColor = glm::vec4(0.8f, 0.8f, 0.8f, 1.0f);
        m.gltf.metallic = 0.0f;
        m.phong = phongFromRoughness(m.gltf.roughness);
        scene.materials.push_back(m);
        defaultMaterial = static_cast<int>(scene.materials.size()) - 1;
      }
      return static_cast<uint32_t>(defaultMaterial);
    }
    if (static_cast<size_t>(index) >= model.materials.size())
      fail("material " + std::to_string(index) + " does not exist");
    return static_cast<uint32_t>(index);
  }

  static std::vector<glm::uvec3> assemble(const std::vector<uint32_t>& v, int mode) {
    std::vector<glm::uvec3> tris;
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      tris.reserve(v.size() / 3);
      for (size_t i = 0; i + 2 < v.size(); i += 3) tris.push_back({v[i], v[i + 1], v[i + 2]});
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (size_t i = 0; i + 2 < v.size(); ++i)
        tris.push_back(i % 2 == 0 ? glm::uvec3(v[i], v[i + 1], v[i + 2])
                                  : glm::uvec3(v[i + 1], v[i], v[i + 2]));
    } else {  // fan
      for (size_t i = 1; i + 1 < v.size(); ++i) tris.push_back({v[i], v[i + 1], v[0]});
    }
    return tris;
  }

  // The first n vectors of the floats f into out (an accessor of no elements: none, and no
  // memcpy from or to the null pointer of an empty vector).
  template <typename V>
  static void copyVectors(std::vector<V>& out, const std::vector<float>& f, size_t n) {
    out.resize(n);
    if (n > 0) std::memcpy(out.data(), f.data(), n * sizeof(V));
  }

  // One triangle primitive of mesh `meshIndex`, drawn by node `nodeIndex` (-1: no node).
  // Converts a primitive into a mesh placed by `world`, appended to *out (Scene::meshes by
  // default); nothing for primitives without triangles.
  void primitive(const tinygltf::Primitive& p, const std::string& what, const glm::mat4& world, int nodeIndex,
                 int meshIndex, std::vector<Mesh>* out = nullptr) {
    int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
    if (mode >= TINYGLTF_MODE_POINTS && mode <= TINYGLTF_MODE_LINE_STRIP) return;
    if (mode > TINYGLTF_MODE_TRIANGLE_FAN) fail(what + ": invalid primitive mode " + std::to_string(mode));
    auto pos = p.attributes.find("POSITION");
    if (pos == p.attributes.end()) return;  // the spec says: skip it
    Mesh mesh;
    mesh.name = what;
    std::vector<float> f = readFloats(model, pos->second, TINYGLTF_TYPE_VEC3, what + " POSITION");
    size_t n = f.size() / 3;
    copyVectors(mesh.positions, f, n);
    if (auto it = p.attributes.find("NORMAL"); it != p.attributes.end()) {
      f = readFloats(model, it->second, TINYGLTF_TYPE_VEC3, what + " NORMAL");
      if (f.size() / 3 != n) fail(what + ": NORMAL and POSITION counts differ");
      copyVectors(mesh.normals, f, n);
    }
    for (int set = 0; set < 2; ++set) {
      std::string name = "TEXCOORD_" + std::to_string(set);
      auto it = p.attributes.find(name);
      if (it == p.attributes.end()) continue;
      f = readFloats(model, it->second, TINYGLTF_TYPE_VEC2, what + " " + name);
      if (f.size() / 2 != n) fail(what + ": " + name + " and POSITION counts differ");
      std::vector<glm::vec2>& uvs = set == 0 ? mesh.uvs : mesh.uvs1;
      copyVectors(uvs, f, n);
    }
    if (auto it = p.attributes.find("COLOR_0"); it != p.attributes.end())
      mesh.colors = colors(it->second, n, what);
    if (auto it = p.attributes.find("TANGENT"); it != p.attributes.end()) {
      f = readFloats(model, it->second, TINYGLTF_TYPE_VEC4, what + " TANGENT");
      if (f.size() / 4 != n) fail(what + ": TANGENT and POSITION counts differ");
      copyVectors(mesh.tangents, f, n);
    }
    std::vector<uint32_t> idx;
    if (p.indices >= 0) {
      idx = readIndices(model, p.indices);
    } else {
      idx.resize(n);
      for (size_t i = 0; i < n; ++i) idx[i] = static_cast<uint32_t>(i);
    }
    for (uint32_t i : idx)
      if (i >= n)
        fail(what + ": vertex index " + std::to_string(i) + " out of range (" + std::to_string(n) +
             " vertices)");
    mesh.indices = assemble(idx, mode);
    mesh.material = materialIndex(p.material);
    morph(p, mesh, nodeIndex, meshIndex, what);
    if (nodeIndex >= 0 && model.nodes[static_cast<size_t>(nodeIndex)].skin >= 0) {
      skin(p, mesh, nodeIndex, what, world);  // into placed world space
      transformMesh(mesh, glm::mat4(1.0f));   // normals and tangents renormalised
    } else {
      transformMesh(mesh, world);  // tangents: xyz by the world matrix, w flipped by a mirror
    }
    fixNormals(mesh, true);
    // A normal texture needs tangents: without TANGENT, MikkTSpace-convention ones from the
    // coordinate set the normal texture reads (world space: the gradients transform alike).
    const TextureRef& normalTex = scene.materials[mesh.material].gltf.normalTexture;
    if (mesh.tangents.empty() && normalTex.texture >= 0)
      mesh.tangents = generateTangents(mesh, normalTex.texCoord == 1 ? mesh.uvs1 : mesh.uvs);
    std::vector<Mesh>& dst = out ? *out : scene.meshes;
    if (dst.size() >= kMaxElements) fail("too many meshes");
    dst.push_back(std::move(mesh));
  }

  // LoadOptions::instances: primitive `p` of mesh `meshIndex` once in its own space in
  // Scene::instanceMeshes (the index; -1 when it has no triangles), made on first use.
  std::map<std::pair<int, size_t>, int> instanced;
  int instanceMesh(int meshIndex, size_t p, const std::string& what) {
    auto key = std::make_pair(meshIndex, p);
    auto it = instanced.find(key);
    if (it != instanced.end()) return it->second;
    size_t before = scene.instanceMeshes.size();
    primitive(model.meshes[static_cast<size_t>(meshIndex)].primitives[p], what, glm::mat4(1.0f), -1,
              meshIndex, &scene.instanceMeshes);
    int k = scene.instanceMeshes.size() > before ? static_cast<int>(before) : -1;
    instanced.emplace(key, k);
    return k;
  }

  // COLOR_0: float or normalized unsigned byte/short, VEC3 (alpha 1) or VEC4; linear RGBA.
  std::vector<glm::vec4> colors(int accessor, size_t n, const std::string& what) {
    const std::string w = what + " COLOR_0";
    const tinygltf::Accessor& a = accessorAt(model, accessor, w);
    int t = a.componentType;
    if (t != TINYGLTF_COMPONENT_TYPE_FLOAT &&
        !(a.normalized &&
          (t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)))
      fail(w + ": must be float or normalized unsigned byte/short");
    if (a.type != TINYGLTF_TYPE_VEC3 && a.type != TINYGLTF_TYPE_VEC4) fail(w + ": must be VEC3 or VEC4");
    int comps = a.type == TINYGLTF_TYPE_VEC3 ? 3 : 4;
    std::vector<float> f = readFloats(model, accessor, a.type, w);
    if (f.size() / size_t(comps) != n) fail(what + ": COLOR_0 and POSITION counts differ");
    std::vector<glm::vec4> out(n, glm::vec4(1.0f));
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < comps; ++c) {
        float v = f[i * size_t(comps) + size_t(c)];
        out[i][c] = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : v;  // non-finite: validateScene
      }
    return out;
  }

  // EXT_mesh_gpu_instancing: one transform per instance, or none.
  std::vector<glm::dmat4> instances(const tinygltf::Node& node, const std::string& what) {
    const tinygltf::Value* ext = extension(node.extensions, "EXT_mesh_gpu_instancing");
    const tinygltf::Value* attrs = ext ? member(*ext, "attributes") : nullptr;
    if (!attrs || !attrs->IsObject()) return {glm::dmat4(1.0)};
    std::vector<float> t, r, s;
    auto read = [&](const char* name, int type, std::vector<float>& out) {
      const tinygltf::Value* v = member(*attrs, name);
      if (v && v->IsNumber()) out = readFloats(model, v->GetNumberAsInt(), type, what + " " + name);
    };
    read("TRANSLATION", TINYGLTF_TYPE_VEC3, t);
    read("ROTATION", TINYGLTF_TYPE_VEC4, r);
    read("SCALE", TINYGLTF_TYPE_VEC3, s);
    size_t n = std::max({t.size() / 3, r.size() / 4, s.size() / 3});
    if ((!t.empty() && t.size() / 3 != n) || (!r.empty() && r.size() / 4 != n) ||
        (!s.empty() && s.size() / 3 != n))
      fail(what + ": instancing attributes have different counts");
    std::vector<glm::dmat4> out(n, glm::dmat4(1.0));
    for (size_t i = 0; i < n; ++i) {
      glm::dmat4 T(1.0), R(1.0), S(1.0);
      if (!t.empty()) T = glm::translate(glm::dmat4(1.0), glm::dvec3(t[3 * i], t[3 * i + 1], t[3 * i + 2]));
      if (!r.empty())
        R = glm::mat4_cast(normalized(r[4 * i + 3], r[4 * i], r[4 * i + 1], r[4 * i + 2], what));
      if (!s.empty()) S = glm::scale(glm::dmat4(1.0), glm::dvec3(s[3 * i], s[3 * i + 1], s[3 * i + 2]));
      out[i] = T * R * S;
    }
    return out;
  }

  static glm::dquat normalized(double w, double x, double y, double z, const std::string& what) {
    double l = std::sqrt(w * w + x * x + y * y + z * z);
    if (!(l > 0.0) || !std::isfinite(l)) fail(what + ": invalid rotation quaternion");
    return glm::dquat(w / l, x / l, y / l, z / l);
  }

  // The node's local transform in double (the file's numbers are doubles), with the
  // animated translation, rotation and scale in place of the file's where channels set them.
  glm::dmat4 localMatrix(int index) const {
    const tinygltf::Node& n = model.nodes[static_cast<size_t>(index)];
    const std::string what = "node " + std::to_string(index);
    static const NodePose kRest;
    const NodePose& p = static_cast<size_t>(index) < poses.size() ? poses[static_cast<size_t>(index)] : kRest;
    if (!n.matrix.empty()) {
      if (n.matrix.size() != 16) fail(what + ": matrix must have 16 numbers");
      return glm::make_mat4(n.matrix.data());
    }
    glm::dmat4 m(1.0);
    if (p.hasT) {
      m = glm::translate(m, p.translation);
    } else if (!n.translation.empty()) {
      if (n.translation.size() != 3) fail(what + ": translation must have 3 numbers");
      m = glm::translate(m, glm::make_vec3(n.translation.data()));
    }
    if (p.hasR) {
      m *= glm::mat4_cast(normalized(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z, what));
    } else if (!n.rotation.empty()) {
      if (n.rotation.size() != 4) fail(what + ": rotation must have 4 numbers");
      m *= glm::mat4_cast(normalized(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2], what));
    }
    if (p.hasS) {
      m = glm::scale(m, p.scale);
    } else if (!n.scale.empty()) {
      if (n.scale.size() != 3) fail(what + ": scale must have 3 numbers");
      m = glm::scale(m, glm::make_vec3(n.scale.data()));
    }
    return m;
  }

  // The morph weights of a primitive of mesh `meshIndex` drawn by node `nodeIndex` (-1: none):
  // animated, else node.weights, else mesh.weights, else none.
  std::vector<float> morphWeights(int nodeIndex, int meshIndex, size_t targets,
                                  const std::string& what) const {
    std::vector<float> w;
    const std::vector<double>* given = nullptr;
    if (nodeIndex >= 0 && static_cast<size_t>(nodeIndex) < poses.size() && poses[size_t(nodeIndex)].hasW) {
      w = poses[static_cast<size_t>(nodeIndex)].weights;
    } else if (nodeIndex >= 0 && !model.nodes[static_cast<size_t>(nodeIndex)].weights.empty()) {
      given = &model.nodes[static_cast<size_t>(nodeIndex)].weights;
    } else if (!model.meshes[static_cast<size_t>(meshIndex)].weights.empty()) {
      given = &model.meshes[static_cast<size_t>(meshIndex)].weights;
    }
    if (given) w.assign(given->begin(), given->end());
    if (!w.empty() && w.size() != targets)
      fail(what + ": " + std::to_string(w.size()) + " morph weights for " + std::to_string(targets) +
           " targets");
    for (float x : w)
      if (!std::isfinite(x)) fail(what + ": a morph weight is not finite");
    return w;
  }

  // Adds the weighted morph targets (POSITION, NORMAL, TANGENT) to the mesh's attributes.
  void morph(const tinygltf::Primitive& p, Mesh& mesh, int nodeIndex, int meshIndex,
             const std::string& what) {
    if (p.targets.empty()) return;
    std::vector<float> w = morphWeights(nodeIndex, meshIndex, p.targets.size(), what);
    const size_t n = mesh.positions.size();
    for (size_t t = 0; t < w.size(); ++t) {
      if (w[t] == 0.0f) continue;
      const std::string tw = what + " morph target " + std::to_string(t);
      auto add = [&](const char* attr, auto& dst) {
        auto it = p.targets[t].find(attr);
        if (it == p.targets[t].end() || dst.empty()) return;
        std::vector<float> d = readFloats(model, it->second, TINYGLTF_TYPE_VEC3, tw + " " + attr);
        if (d.size() / 3 != n) fail(tw + ": " + attr + " and POSITION counts differ");
        for (size_t v = 0; v < n; ++v)
          for (int c = 0; c < 3; ++c) dst[v][c] += w[t] * d[3 * v + size_t(c)];
      };
      add("POSITION", mesh.positions);
      add("NORMAL", mesh.normals);
      add("TANGENT", mesh.tangents);
    }
  }

  // Skins the mesh (its own space) into placed world space: each vertex by the weighted sum
  // of jointWorld * inverseBind over its JOINTS_n / WEIGHTS_n sets; `world` where the
  // weights sum to zero.
  void skin(const tinygltf::Primitive& p, Mesh& mesh, int nodeIndex, const std::string& what,
            const glm::mat4& world) {
    const tinygltf::Node& node = model.nodes[static_cast<size_t>(nodeIndex)];
    const std::string sw = "skin " + std::to_string(node.skin);
    if (static_cast<size_t>(node.skin) >= model.skins.size())
      fail("node " + std::to_string(nodeIndex) + ": " + sw + " does not exist");
    const tinygltf::Skin& sk = model.skins[static_cast<size_t>(node.skin)];
    if (sk.joints.empty()) fail(sw + ": no joints");
    std::vector<float> ibm;
    if (sk.inverseBindMatrices >= 0) {
      ibm = readFloats(model, sk.inverseBindMatrices, TINYGLTF_TYPE_MAT4, sw + " inverseBindMatrices");
      if (ibm.size() / 16 < sk.joints.size())
        fail(sw + ": " + std::to_string(ibm.size() / 16) + " inverse bind matrices for " +
             std::to_string(sk.joints.size()) + " joints");
      for (float x : ibm)
        if (!std::isfinite(x)) fail(sw + ": an inverse bind matrix is not finite");
    }
    std::vector<glm::mat4> joint(sk.joints.size());
    for (size_t j = 0; j < sk.joints.size(); ++j) {
      int jn = sk.joints[j];
      if (jn < 0 || static_cast<size_t>(jn) >= model.nodes.size())
        fail(sw + ": joint node " + std::to_string(jn) + " does not exist");
      glm::dmat4 inv = ibm.empty() ? glm::dmat4(1.0) : glm::dmat4(glm::make_mat4(&ibm[16 * j]));
      joint[j] = placer.relative(worldOf(jn) * inv);
    }
    const size_t n = mesh.positions.size();
    std::vector<glm::mat4> blend(n, glm::mat4(0.0f));
    std::vector<float> sum(n, 0.0f);
    int sets = 0;
    for (;; ++sets) {
      std::string js = "JOINTS_" + std::to_string(sets), ws = "WEIGHTS_" + std::to_string(sets);
      auto ji = p.attributes.find(js), wi = p.attributes.find(ws);
      if (ji == p.attributes.end() && wi == p.attributes.end()) break;
      if (ji == p.attributes.end() || wi == p.attributes.end())
        fail(what + ": " + (ji == p.attributes.end() ? ws + " without " + js : js + " without " + ws));
      int jt = accessorAt(model, ji->second, what + " " + js).componentType;
      if (jt != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && jt != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)
        fail(what + ": " + js + " must be unsigned byte or unsigned short");
      std::vector<float> J = readFloats(model, ji->second, TINYGLTF_TYPE_VEC4, what + " " + js);
      std::vector<float> W = readFloats(model, wi->second, TINYGLTF_TYPE_VEC4, what + " " + ws);
      if (J.size() / 4 != n || W.size() / 4 != n)
        fail(what + ": " + js + ", " + ws + " and POSITION counts differ");
      for (size_t v = 0; v < n; ++v)
        for (size_t c = 0; c < 4; ++c) {
          float wt = W[4 * v + c];
          if (!std::isfinite(wt) || wt < 0.0f)
            fail(what + ": " + ws + " has a negative or non-finite weight");
          if (wt == 0.0f) continue;
          size_t j = static_cast<size_t>(J[4 * v + c]);
          if (j >= joint.size())
            fail(what + ": " + js + " names joint " + std::to_string(j) + ", " + sw + " has " +
                 std::to_string(joint.size()));
          blend[v] += wt * joint[j];
          sum[v] += wt;
        }
    }
    if (sets == 0)
      fail(what + ": node " + std::to_string(nodeIndex) + " has a skin but no JOINTS_0 / WEIGHTS_0");
    for (size_t v = 0; v < n; ++v) {
      const glm::mat4& m = sum[v] > 0.0f ? blend[v] : world;
      mesh.positions[v] = glm::vec3(m * glm::vec4(mesh.positions[v], 1.0f));
      glm::mat3 l(m);
      if (!mesh.normals.empty()) mesh.normals[v] = glm::transpose(glm::inverse(l)) * mesh.normals[v];
      if (!mesh.tangents.empty()) {
        glm::vec3 t = l * glm::vec3(mesh.tangents[v]);
        mesh.tangents[v] = glm::vec4(t, mesh.tangents[v].w);
      }
    }
  }

  void visit(int index, const glm::dmat4& worldD) {
    // The world transform relative to Scene::origin: precise at any distance from the origin.
    glm::mat4 world = placer.relative(worldD);
    const tinygltf::Node& node = model.nodes[static_cast<size_t>(index)];
    std::string what = "node " + std::to_string(index);
    if (node.camera >= 0) {
      if (static_cast<size_t>(node.camera) >= model.cameras.size())
        fail(what + ": camera " + std::to_string(node.camera) + " does not exist");
      if (model.cameras[static_cast<size_t>(node.camera)].type == "perspective")
        cameras.push_back({node.camera, index, world});
    }
    if (const tinygltf::Value* l = extension(node.extensions, "KHR_lights_punctual")) {
      const tinygltf::Value* li = member(*l, "light");
      if (li && li->IsNumber()) {
        int i = li->GetNumberAsInt();
        if (i < 0 || static_cast<size_t>(i) >= model.lights.size())
          fail(what + ": light " + std::to_string(i) + " does not exist");
        lights.push_back({i, world});
      }
    }
    if (node.mesh < 0) return;
    if (static_cast<size_t>(node.mesh) >= model.meshes.size())
      fail(what + ": mesh " + std::to_string(node.mesh) + " does not exist");
    const tinygltf::Mesh& mesh = model.meshes[static_cast<size_t>(node.mesh)];
    std::string name = mesh.name.empty() ? "mesh " + std::to_string(node.mesh) : mesh.name;
    for (const glm::dmat4& inst : instances(node, what))
      for (size_t p = 0; p < mesh.primitives.size(); ++p) {
        std::string pw = name + " primitive " + std::to_string(p);
        glm::dmat4 m = worldD * inst;
        // Kept as an instance where the mesh does not deform (no skin, no morph targets) and
        // the map does not mirror (that would turn its faces inside out).
        if (options.instances && node.skin < 0 && mesh.primitives[p].targets.empty() &&
            glm::determinant(glm::dmat3(m)) > 0.0) {
          int k = instanceMesh(node.mesh, p, pw);
          if (k >= 0) scene.instances.push_back({static_cast<uint32_t>(k), placer.relative(m)});
          continue;
        }
        primitive(mesh.primitives[p], pw, placer.relative(m), index, node.mesh);
      }
  }

  std::vector<int> roots(const tinygltf::Scene*& chosen) {
    chosen = nullptr;
    int s = options.gltfScene >= 0 ? options.gltfScene : model.defaultScene;
    if (!options.gltfSceneName.empty()) {
      s = -1;
      std::vector<std::string> names;
      for (size_t i = 0; i < model.scenes.size(); ++i) {
        if (s < 0 && model.scenes[i].name == options.gltfSceneName) s = static_cast<int>(i);
        names.push_back(std::to_string(i) + quoted(model.scenes[i].name));
      }
      if (s < 0)
        fail("no scene is named '" + options.gltfSceneName + "' (the file's scenes: " + listOf(names) + ")");
    }
    if (s < 0 && !model.scenes.empty()) s = 0;
    if (s >= 0) {
      if (static_cast<size_t>(s) >= model.scenes.size())
        fail("scene " + std::to_string(s) + " does not exist (the file has " +
             std::to_string(model.scenes.size()) + ")");
      chosen = &model.scenes[static_cast<size_t>(s)];
      return chosen->nodes;
    }
    std::vector<char> isChild(model.nodes.size(), 0);
    for (const tinygltf::Node& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && static_cast<size_t>(c) < isChild.size()) isChild[static_cast<size_t>(c)] = 1;
    std::vector<int> r;
    for (size_t i = 0; i < isChild.size(); ++i)
      if (!isChild[i]) r.push_back(static_cast<int>(i));
    return r;
  }

  void checkHierarchy() {
    std::vector<int> parents(model.nodes.size(), 0);
    for (size_t i = 0; i < model.nodes.size(); ++i)
      for (int c : model.nodes[i].children) {
        if (c < 0 || static_cast<size_t>(c) >= model.nodes.size())
          fail("node " + std::to_string(i) + ": child " + std::to_string(c) + " does not exist");
        if (++parents[static_cast<size_t>(c)] > 1)
          fail("node " + std::to_string(c) + " has more than one parent");
      }
  }

  // Depth-first, iterative (no recursion on hostile depth); a node reached twice is an error.
  void traverse(const std::vector<int>& rootNodes) {
    checkHierarchy();
    std::vector<char> seen(model.nodes.size(), 0);
    std::vector<std::pair<int, glm::dmat4>> stack;
    for (auto it = rootNodes.rbegin(); it != rootNodes.rend(); ++it) stack.push_back({*it, glm::dmat4(1.0)});
    while (!stack.empty()) {
      auto [index, parent] = stack.back();
      stack.pop_back();
      if (index < 0 || static_cast<size_t>(index) >= model.nodes.size())
        fail("scene node " + std::to_string(index) + " does not exist");
      if (seen[static_cast<size_t>(index)]++)
        fail("node " + std::to_string(index) + " is reached twice (a cycle in the node hierarchy)");
      const tinygltf::Node& node = model.nodes[static_cast<size_t>(index)];
      glm::dmat4 world = parent * localMatrix(index);
      visit(index, world);
      for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.push_back({*c, world});
    }
  }

  void bounds(glm::vec3& centre, float& radius) const {
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const Mesh& m : scene.meshes)
      for (const glm::vec3& p : m.positions) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
      }
    for (const MeshInstance& in : scene.instances) {
      glm::vec3 mlo, mhi;
      meshBounds(scene.instanceMeshes[in.mesh], in.toWorld, mlo, mhi);
      lo = glm::min(lo, mlo);
      hi = glm::max(hi, mhi);
    }
    if (!(lo.x <= hi.x) || !isFinite(lo) || !isFinite(hi)) lo = hi = glm::vec3(0.0f);
    centre = 0.5f * (lo + hi);
    radius = 0.5f * glm::length(hi - lo);
    if (!(radius > 0.0f) || !std::isfinite(radius)) radius = 1.0f;
  }

  void convertLights(const glm::vec3& centre, float radius) {
    for (const LightNode& ln : lights) {
      const tinygltf::Light& gl = model.lights[static_cast<size_t>(ln.light)];
      glm::vec3 color(1.0f);
      if (gl.color.size() == 3) color = glm::vec3(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
      float intensity = static_cast<float>(gl.intensity);
      Light l;
      l.radius = static_cast<float>(numberOr(&gl.extras, "radius", 0.0));
      glm::vec3 pos = glm::vec3(ln.world * glm::vec4(0, 0, 0, 1));
      glm::vec3 dir = glm::vec3(ln.world * glm::vec4(0, 0, -1, 0));  // the node's -Z
      float dl = glm::length(dir);
      dir = dl > 0.0f && std::isfinite(dl) ? dir / dl : glm::vec3(0, 0, -1);
      if (gl.type == "directional") {
        l.position = centre - dir * (100.0f * radius);
        l.color = color * intensity;
      } else {
        float d = std::max(glm::length(pos - centre), 0.5f * radius);
        l.position = pos;
        l.color = color * intensity / (d * d);
      }
      if (gl.type == "spot") {
        // Half-angles, clamped to 0 <= inner < outer <= pi/2.
        double outer = std::isfinite(gl.spot.outerConeAngle) ? gl.spot.outerConeAngle : kPi / 4.0;
        double inner = std::isfinite(gl.spot.innerConeAngle) ? gl.spot.innerConeAngle : 0.0;
        outer = std::clamp(outer, 1e-4, kPi / 2.0);
        inner = std::clamp(inner, 0.0, outer);
        if (!(inner < outer)) inner = 0.999 * outer;
        l.spot = true;
        l.direction = dir;
        l.innerCone = static_cast<float>(inner);
        l.outerCone = static_cast<float>(outer);
      }
      scene.lights.push_back(l);
    }
    if (!scene.lights.empty()) return;
    glm::vec3 toward(0.0f, 0.0f, 1.0f);
    if (scene.hasCamera) {
      glm::vec3 t = scene.camera.from - centre;
      t.y = 0.0f;
      if (glm::length(t) > 0.0f && isFinite(t)) toward = glm::normalize(t);
    }
    Light l;
    l.position = centre + glm::vec3(0.0f, 1.5f * radius, 0.0f) + radius * toward;
    l.color = glm::vec3(1.0f);
    scene.lights.push_back(l);
  }

  std::string describeCamera(size_t i) const {
    const CameraNode& cn = cameras[i];
    std::string s = std::to_string(i) + ": node " + std::to_string(cn.node) +
                    quoted(model.nodes[static_cast<size_t>(cn.node)].name);
    const std::string& camName = model.cameras[static_cast<size_t>(cn.camera)].name;
    return camName.empty() ? s : s + " camera" + quoted(camName);
  }

  // LoadOptions::gltfCameraName (a node's or a camera's name) or gltfCamera (an index); -1: none.
  int cameraChoice() const {
    std::vector<std::string> all;
    for (size_t i = 0; i < cameras.size(); ++i) all.push_back(describeCamera(i));
    const std::string& name = options.gltfCameraName;
    if (!name.empty()) {
      for (size_t i = 0; i < cameras.size(); ++i)
        if (model.nodes[static_cast<size_t>(cameras[i].node)].name == name ||
            model.cameras[static_cast<size_t>(cameras[i].camera)].name == name)
          return static_cast<int>(i);
      fail("no perspective camera is named '" + name + "' (the scene's perspective cameras: " + listOf(all) +
           ")");
    }
    if (cameras.empty()) {
      if (options.gltfCamera > 0)
        fail("camera " + std::to_string(options.gltfCamera) +
             " requested but the file has no perspective camera");
      return -1;
    }
    if (options.gltfCamera < 0 || static_cast<size_t>(options.gltfCamera) >= cameras.size())
      fail("camera " + std::to_string(options.gltfCamera) +
           " does not exist (the scene's perspective cameras: " + listOf(all) + ")");
    return options.gltfCamera;
  }

  void chooseCamera(float radius) {
    int chosen = cameraChoice();
    if (chosen < 0) return;
    const CameraNode& cn = cameras[static_cast<size_t>(chosen)];
    const tinygltf::Camera& gc = model.cameras[static_cast<size_t>(cn.camera)];
    Camera& c = scene.camera;
    c.from = glm::vec3(cn.world * glm::vec4(0, 0, 0, 1));
    glm::vec3 fwd = glm::normalize(glm::vec3(cn.world * glm::vec4(0, 0, -1, 0)));
    c.up = glm::normalize(glm::vec3(cn.world * glm::vec4(0, 1, 0, 0)));
    c.at = c.from + fwd * std::max(radius, 1e-3f);
    c.fovY = static_cast<float>(gc.perspective.yfov * 180.0 / kPi);
    scene.hasCamera = true;
  }

  void ambient(const tinygltf::Scene* s) {
    const tinygltf::Value* a = s ? member(s->extras, "ambient") : nullptr;
    if (!a) a = member(model.extras, "ambient");
    if (!a) return;
    if (!a->IsObject()) fail("extras.ambient must be an object");
    if (const tinygltf::Value* v = member(*a, "up")) scene.ambient.up = vec3Of(*v, "extras.ambient.up");
    if (const tinygltf::Value* v = member(*a, "sky")) scene.ambient.sky = vec3Of(*v, "extras.ambient.sky");
    if (const tinygltf::Value* v = member(*a, "ground"))
      scene.ambient.ground = vec3Of(*v, "extras.ambient.ground");
  }

  void run() {
    checkRequiredExtensions(model);
    scene.backgroundSky = true;  // glTF states no background: misses see the ambient sky
    if (!posing)
      for (size_t i = 0; i < model.materials.size(); ++i)
        scene.materials.push_back(material(model.materials[i], i));
    animate();
    const tinygltf::Scene* chosen = nullptr;
    if (options.gltfAllMeshes) {
      for (size_t i = 0; i < model.meshes.size(); ++i)
        for (size_t p = 0; p < model.meshes[i].primitives.size(); ++p)
          primitive(model.meshes[i].primitives[p],
                    "mesh " + std::to_string(i) + " primitive " + std::to_string(p), glm::mat4(1.0f), -1,
                    static_cast<int>(i));
    } else {
      traverse(roots(chosen));
    }
    glm::vec3 centre;
    float radius;
    bounds(centre, radius);
    chooseCamera(radius);
    convertLights(centre, radius);
    ambient(chosen);
  }
};

}  // namespace

namespace {

// Poses a loaded glTF scene again: the same loader over the kept model, at another time, with
// the scene's materials (no texture decoded again).
class GltfAnimator final : public SceneAnimator {
 public:
  GltfAnimator(std::shared_ptr<const tinygltf::Model> model, LoadOptions options, std::string source,
               int defaultMaterial)
      : model_(std::move(model)),
        options_(std::move(options)),
        source_(std::move(source)),
        defaultMaterial_(defaultMaterial) {}

  Status pose(Scene& scene, double time) const override {
    try {
      LoadOptions o = options_;
      o.time = time;
      GltfLoader loader(*model_, o);
      loader.posing = true;
      loader.scene.materials = scene.materials;
      loader.defaultMaterial = defaultMaterial_;
      loader.run();
      scene.meshes = std::move(loader.scene.meshes);
      scene.instanceMeshes = std::move(loader.scene.instanceMeshes);
      scene.instances = std::move(loader.scene.instances);
      scene.lights = std::move(loader.scene.lights);
      scene.camera = loader.scene.camera;
      scene.hasCamera = loader.scene.hasCamera;
      scene.origin = loader.scene.origin;
      scene.time = time;
      return okStatus();
    } catch (const SceneError& e) {
      return Error{source_ + ": at time " + std::to_string(time) + ": " + e.what()};
    } catch (const std::bad_alloc&) {
      return Error{source_ + ": out of memory while posing the scene at time " + std::to_string(time)};
    }
  }

 private:
  std::shared_ptr<const tinygltf::Model> model_;
  LoadOptions options_;
  std::string source_;
  int defaultMaterial_;
};

}  // namespace

Scene loadGltfBytes(const std::string& bytes, bool binary, const SourceInfo& src,
                    const LoadOptions& options) {
  auto model = std::make_shared<tinygltf::Model>(parseModel(bytes, binary, src));
  GltfLoader loader(*model, options);
  loader.run();
  Scene scene = std::move(loader.scene);
  scene.time = options.time;
  if (!model->animations.empty() && !options.gltfAllMeshes && !loader.playing.empty()) {
    for (tinygltf::Image& image : model->images) std::vector<unsigned char>().swap(image.image);  // not posed
    auto animator = std::make_shared<GltfAnimator>(model, options, src.name, loader.defaultMaterial);
    animator->start = loader.animStart;
    animator->end = loader.animEnd;
    animator->names = loader.playing;
    scene.animator = std::move(animator);
  }
  return scene;
}

}  // namespace whitted::scene_detail
