// loadScene: picks the loader by extension and turns every failure into a one-line Error;
// validateScene: the invariants every loader guarantees.
#include <cmath>
#include <fstream>
#include <new>
#include <sstream>
#include <utility>

#include "scene/scene.h"

#include "scene/scene_internal.h"
#include "util/memory.h"

namespace whitted {
namespace scene_detail {

void fail(const std::string& what) { throw SceneError(what); }

bool isFinite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) fail("cannot open file");
  // One read into a string of the file's size (a stream copy went through a second buffer).
  std::streamoff size = in.tellg();
  if (size < 0) fail("read error");
  // Huge pages before its first touch: a 560 MB point cloud's 4 KiB faults were a tenth of
  // its load.
  std::string bytes;
  bytes.reserve(static_cast<size_t>(size));
  adviseHugePages(bytes.data(), bytes.capacity());
  bytes.resize(static_cast<size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(bytes.data(), size)) fail("read error");
  return bytes;
}

std::string directoryOf(const std::string& path) {
  size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

std::string joinPath(const std::string& dir, const std::string& relative) {
  if (relative.empty() || relative[0] == '/' || dir.empty()) return relative;
  return dir.back() == '/' ? dir + relative : dir + "/" + relative;
}

std::string lowerExtension(const std::string& path) {
  size_t dot = path.find_last_of('.');
  size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void checkJsonDepth(const char* text, size_t size) {
  int depth = 0;
  bool inString = false;
  for (size_t i = 0; i < size; ++i) {
    char c = text[i];
    if (inString) {
      if (c == '\\') ++i;
      else if (c == '"') inString = false;
    } else if (c == '"') {
      inString = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        fail("JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

}  // namespace scene_detail

namespace {

// Positions within +-1e30 of the scene's origin: the builder's box sums and centroids and the
// traversal's products then stay finite (near the float maximum they overflow to inf and NaN).
constexpr float kMaxCoordinate = 1e30f;
bool inRange(const glm::vec3& v) {
  return std::fabs(v.x) <= kMaxCoordinate && std::fabs(v.y) <= kMaxCoordinate &&
         std::fabs(v.z) <= kMaxCoordinate;
}

using namespace scene_detail;

std::string describeMesh(size_t i, const Mesh& m) {
  std::string s = "mesh " + std::to_string(i);
  if (!m.name.empty()) s += " '" + m.name + "'";
  return s;
}

void checkColor(const glm::vec3& c, const std::string& what) {
  if (!isFinite(c)) fail(what + " is not finite");
  if (c.x < 0.0f || c.y < 0.0f || c.z < 0.0f) fail(what + " is negative");
}

void checkMaterial(const Material& m, size_t i, size_t textureCount) {
  std::string what = "material " + std::to_string(i) + (m.name.empty() ? "" : " '" + m.name + "'");
  if (static_cast<uint32_t>(m.cls) > 3) fail(what + ": invalid class");
  checkColor(m.kd, what + " kd");
  checkColor(m.ks, what + " ks");
  checkColor(m.absorption, what + " absorption");
  if (!std::isfinite(m.phong) || m.phong < 0.0f) fail(what + ": invalid phong exponent");
  if (!std::isfinite(m.ior) || m.ior <= 0.0f) fail(what + ": invalid ior");
  if (!std::isfinite(m.r0) || m.r0 < 0.0f || m.r0 > 1.0f) fail(what + ": r0 outside [0,1]");
  if (m.texture < -1 || (m.texture >= 0 && static_cast<size_t>(m.texture) >= textureCount))
    fail(what + ": texture index " + std::to_string(m.texture) + " out of range");
  if (!m.pbr) return;
  const PbrMaterial& g = m.gltf;
  auto unit = [&](float v, const char* name) {
    if (!std::isfinite(v) || v < 0.0f || v > 1.0f) fail(what + ": " + name + " outside [0,1]");
  };
  for (int c = 0; c < 4; ++c) unit(g.baseColor[c], "base colour");
  unit(g.metallic, "metallic");
  unit(g.roughness, "roughness");
  unit(g.transmission, "transmission");
  unit(g.specular, "specular");
  unit(g.clearcoat, "clearcoat");
  unit(g.clearcoatRoughness, "clearcoat roughness");
  unit(g.occlusionStrength, "occlusion strength");
  checkColor(g.attenuation, what + " attenuation");
  checkColor(g.specularColor, what + " specular colour");
  checkColor(g.emissive, what + " emission");
  if (!std::isfinite(g.ior) || g.ior <= 0.0f) fail(what + ": invalid ior");
  if (static_cast<uint32_t>(g.alphaMode) > 2) fail(what + ": invalid alpha mode");
  if (!std::isfinite(g.alphaCutoff) || g.alphaCutoff < 0.0f) fail(what + ": invalid alpha cutoff");
  if (!std::isfinite(g.normalScale)) fail(what + ": non-finite normal scale");
  const std::pair<const TextureRef*, const char*> refs[] = {
      {&g.baseColorTexture, "base colour"}, {&g.metallicRoughnessTexture, "metallic-roughness"},
      {&g.normalTexture, "normal"},         {&g.occlusionTexture, "occlusion"},
      {&g.emissiveTexture, "emissive"},     {&g.transmissionTexture, "transmission"}};
  for (const auto& [ref, name] : refs) {
    if (ref->texture < -1 || (ref->texture >= 0 && static_cast<size_t>(ref->texture) >= textureCount))
      fail(what + ": " + name + " texture index " + std::to_string(ref->texture) + " out of range");
    if (ref->texCoord != 0 && ref->texCoord != 1)
      fail(what + ": " + name + " texture reads coordinate set " + std::to_string(ref->texCoord));
    for (int c = 0; c < 3; ++c)
      if (!isFinite(ref->transform[c])) fail(what + ": " + name + " texture transform is not finite");
  }
}

void checkTexture(const Texture& t, size_t i) {
  if (t.width <= 0 || t.height <= 0 ||
      t.rgba.size() != static_cast<size_t>(t.width) * static_cast<size_t>(t.height) * 4)
    fail("texture " + std::to_string(i) + " has inconsistent size");
  for (Wrap w : {t.wrapS, t.wrapT})
    if (static_cast<uint32_t>(w) > 2) fail("texture " + std::to_string(i) + " has an invalid wrap mode");
}

void checkMesh(const Mesh& m, size_t i, size_t materialCount) {
  std::string what = describeMesh(i, m);
  if (m.material >= materialCount)
    fail(what + ": material index " + std::to_string(m.material) + " out of range");
  if (!m.normals.empty() && m.normals.size() != m.positions.size())
    fail(what + ": normal count differs from position count");
  if (!m.uvs.empty() && m.uvs.size() != m.positions.size())
    fail(what + ": texture coordinate count differs from position count");
  for (const glm::vec3& p : m.positions) {
    if (!isFinite(p)) fail(what + ": non-finite vertex position");
    if (!inRange(p)) fail(what + ": a vertex beyond 1e30 from the origin");
  }
  for (const glm::vec3& n : m.normals)
    if (!isFinite(n)) fail(what + ": non-finite normal");
  if (!m.uvs1.empty() && m.uvs1.size() != m.positions.size())
    fail(what + ": second texture coordinate count differs from position count");
  if (!m.tangents.empty() && m.tangents.size() != m.positions.size())
    fail(what + ": tangent count differs from position count");
  if (!m.colors.empty() && m.colors.size() != m.positions.size())
    fail(what + ": colour count differs from position count");
  for (const auto* uvs : {&m.uvs, &m.uvs1})
    for (const glm::vec2& t : *uvs)
      if (!std::isfinite(t.x) || !std::isfinite(t.y)) fail(what + ": non-finite texture coordinate");
  for (const glm::vec4& t : m.tangents) {
    if (!isFinite(glm::vec3(t))) fail(what + ": non-finite tangent");
    if (t.w != 1.0f && t.w != -1.0f) fail(what + ": tangent handedness w is not +1 or -1");
  }
  for (const glm::vec4& c : m.colors)
    if (!isFinite(glm::vec3(c)) || !std::isfinite(c.w)) fail(what + ": non-finite vertex colour");
  size_t n = m.positions.size();
  for (const glm::uvec3& t : m.indices)
    if (t.x >= n || t.y >= n || t.z >= n)
      fail(what + ": vertex index " + std::to_string(std::max(t.x, std::max(t.y, t.z))) + " out of range (" +
           std::to_string(n) + " vertices)");
}

void checkCamera(const Camera& c) {
  if (!isFinite(c.from) || !isFinite(c.at) || !isFinite(c.up)) fail("camera: non-finite vector");
  if (!std::isfinite(c.fovY) || c.fovY <= 0.0f || c.fovY >= 180.0f)
    fail("camera: field of view " + std::to_string(c.fovY) + " outside (0, 180) degrees");
  glm::dvec3 dir = glm::dvec3(c.at) - glm::dvec3(c.from);
  double dl = glm::length(dir), ul = glm::length(glm::dvec3(c.up));
  if (!(dl > 0.0)) fail("camera: 'from' and 'at' coincide");
  if (!(ul > 0.0)) fail("camera: 'up' is zero");
  if (glm::length(glm::cross(dir / dl, glm::dvec3(c.up) / ul)) < 1e-6)
    fail("camera: 'up' is parallel to the view direction");
}

void validateOrThrow(const Scene& s) {
  for (size_t i = 0; i < s.textures.size(); ++i) checkTexture(s.textures[i], i);
  for (size_t i = 0; i < s.materials.size(); ++i) checkMaterial(s.materials[i], i, s.textures.size());
  for (size_t i = 0; i < s.meshes.size(); ++i) checkMesh(s.meshes[i], i, s.materials.size());
  for (size_t i = 0; i < s.instanceMeshes.size(); ++i) checkMesh(s.instanceMeshes[i], i, s.materials.size());
  for (size_t i = 0; i < s.instances.size(); ++i) {
    const MeshInstance& in = s.instances[i];
    std::string what = "instance " + std::to_string(i);
    if (in.mesh >= s.instanceMeshes.size()) fail(what + ": mesh index out of range");
    for (int c = 0; c < 4; ++c)
      if (!isFinite(glm::vec3(in.toWorld[c])) || !std::isfinite(in.toWorld[c].w))
        fail(what + ": non-finite transform");
    if (!(glm::determinant(glm::dmat3(glm::mat3(in.toWorld))) > 0.0))
      fail(what + ": the transform is singular or mirrors");
  }
  // Each mesh's box once, then each instance's corners through its map: a finite map may still
  // carry a finite mesh past the float range.
  std::vector<std::pair<glm::vec3, glm::vec3>> boxes;
  for (const Mesh& m : s.instanceMeshes) {
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const glm::vec3& p : m.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
    boxes.push_back({lo, hi});
  }
  for (size_t i = 0; i < s.instances.size(); ++i) {
    auto [lo, hi] = boxes[s.instances[i].mesh];
    if (!(lo.x <= hi.x)) continue;
    for (int c = 0; c < 8; ++c) {
      glm::vec3 corner(c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z);
      if (!inRange(glm::vec3(s.instances[i].toWorld * glm::vec4(corner, 1.0f))))
        fail("instance " + std::to_string(i) + ": its mesh is placed beyond 1e30 from the origin");
    }
  }
  for (size_t i = 0; i < s.spheres.size(); ++i) {
    const Sphere& sp = s.spheres[i];
    // The message is made only for a sphere that fails (validation runs over every one of
    // millions; "sphere i" built each time was a tenth of a 10M-sphere load).
    auto what = [i] { return "sphere " + std::to_string(i); };
    if (!isFinite(sp.center)) fail(what() + ": non-finite centre");
    if (!inRange(sp.center) || !(sp.radius <= kMaxCoordinate)) fail(what() + ": beyond 1e30 from the origin");
    if (!std::isfinite(sp.radius) || sp.radius <= 0.0f) fail(what() + ": radius must be > 0");
    if (sp.material >= s.materials.size()) fail(what() + ": material index out of range");
  }
  for (size_t i = 0; i < s.lights.size(); ++i) {
    const Light& l = s.lights[i];
    std::string what = "light " + std::to_string(i);
    if (!isFinite(l.position)) fail(what + ": non-finite position");
    if (!inRange(l.position)) fail(what + ": beyond 1e30 from the origin");
    checkColor(l.color, what + " colour");
    if (!std::isfinite(l.radius) || l.radius < 0.0f) fail(what + ": radius must be >= 0");
    if (l.spot) {
      float dl = glm::length(l.direction);
      if (!isFinite(l.direction) || !(std::fabs(dl - 1.0f) < 1e-3f))
        fail(what + ": spot direction is not a unit vector");
      if (!std::isfinite(l.innerCone) || !std::isfinite(l.outerCone) || l.innerCone < 0.0f ||
          !(l.innerCone < l.outerCone) || l.outerCone > 1.5707964f)
        fail(what + ": spot cone angles must satisfy 0 <= inner < outer <= pi/2");
    }
  }
  checkColor(s.ambient.sky, "ambient sky");
  checkColor(s.ambient.ground, "ambient ground");
  if (!isFinite(s.ambient.up) || glm::length(s.ambient.up) == 0.0f)
    fail("ambient 'up' must be a finite non-zero vector");
  checkColor(s.background, "background");
  if (s.hasCamera) checkCamera(s.camera);
  if (s.width < 0 || s.height < 0) fail("negative image size");
}

Scene dispatch(const std::string& bytes, const std::string& ext, const std::string& name,
               const LoadOptions& options) {
  SourceInfo src{name, directoryOf(name)};
  Scene scene;
  if (ext == ".gltf") scene = loadGltfBytes(bytes, false, src, options);
  else if (ext == ".glb") scene = loadGltfBytes(bytes, true, src, options);
  else if (ext == ".nff") scene = loadNffBytes(bytes, src);
  else if (ext == ".json") scene = loadJsonBytes(bytes, src, options);
  else if (ext == ".ply") scene = loadPlyBytes(bytes, src, options);
  else fail("unsupported scene file extension '" + ext + "' (expected .gltf, .glb, .nff, .ply or .json)");
  scene.source = name;
  validateOrThrow(scene);
  if (scene.meshes.empty() && scene.spheres.empty() && scene.instances.empty())
    fail("the scene contains no geometry");
  return scene;
}

// Runs a loader and converts every exception into Error{"<name>: <what>"}.
template <class F>
Result<Scene> guarded(const std::string& name, F&& f) {
  try {
    return f();
  } catch (const SceneError& e) {
    return Error{name + ": " + e.what()};
  } catch (const std::bad_alloc&) {
    return Error{name + ": out of memory"};
  } catch (const std::length_error&) {
    return Error{name + ": out of memory"};
  } catch (const std::exception& e) {
    return Error{name + ": " + e.what()};
  } catch (...) {
    return Error{name + ": unknown error"};
  }
}

}  // namespace

namespace scene_detail {

Scene loadSceneFileOrThrow(const std::string& path, const LoadOptions& options) {
  Result<Scene> r = loadScene(path, options);
  if (!r) throw SceneError(r.error().message);
  return std::move(r).value();
}

}  // namespace scene_detail

Result<Scene> loadScene(const std::string& path, const LoadOptions& options) {
  return guarded(path, [&] {
    std::string ext = lowerExtension(path);
    if (ext != ".gltf" && ext != ".glb" && ext != ".nff" && ext != ".ply" && ext != ".json")
      fail("unsupported scene file extension '" + ext + "' (expected .gltf, .glb, .nff, .ply or .json)");
    return dispatch(readFile(path), ext, path, options);
  });
}

Result<Scene> loadSceneFromMemory(const std::string& bytes, const std::string& extension,
                                  const std::string& nameForMessages, const LoadOptions& options) {
  return guarded(nameForMessages, [&] {
    std::string ext = extension;
    if (!ext.empty() && ext[0] != '.') ext = "." + ext;
    return dispatch(bytes, lowerExtension("x" + ext), nameForMessages, options);
  });
}

void meshBounds(const Mesh& mesh, const glm::mat4& toWorld, glm::vec3& lo, glm::vec3& hi) {
  lo = glm::vec3(INFINITY);
  hi = glm::vec3(-INFINITY);
  for (const glm::vec3& p : mesh.positions) {
    glm::vec3 w(toWorld * glm::vec4(p, 1.0f));
    lo = glm::min(lo, w);
    hi = glm::max(hi, w);
  }
}

std::vector<size_t> copiedTriangles(const Scene& scene) {
  std::vector<size_t> drawn(scene.instanceMeshes.size(), 0);
  for (const MeshInstance& in : scene.instances) drawn.at(in.mesh) += 1;
  for (size_t m = 0; m < drawn.size(); ++m)
    drawn[m] = drawn[m] > 1 ? (drawn[m] - 1) * scene.instanceMeshes[m].indices.size() : 0;
  return drawn;
}

size_t flattenInstances(Scene& scene, size_t keepCopiesAbove) {
  std::vector<size_t> copies = copiedTriangles(scene);
  // Whether mesh m stays instanced; the kept meshes' new indices, in their order.
  std::vector<char> keep(copies.size(), 0);
  std::vector<uint32_t> index(copies.size(), 0);
  std::vector<Mesh> kept;
  for (size_t m = 0; m < copies.size(); ++m)
    keep[m] = keepCopiesAbove != SIZE_MAX && copies[m] > keepCopiesAbove;
  for (size_t m = 0; m < copies.size(); ++m)
    if (keep[m]) {
      index[m] = static_cast<uint32_t>(kept.size());
      kept.push_back(std::move(scene.instanceMeshes[m]));
    }
  std::vector<size_t> left(copies.size(), 0);  // drawings still to copy: the last one moves the mesh
  for (const MeshInstance& in : scene.instances) left[in.mesh] += 1;
  std::vector<MeshInstance> instances;
  size_t flattened = 0;
  for (const MeshInstance& in : scene.instances) {
    if (keep[in.mesh]) {
      instances.push_back({index[in.mesh], in.toWorld});
      continue;
    }
    Mesh m;
    if (--left[in.mesh] == 0) m = std::move(scene.instanceMeshes[in.mesh]);
    else m = scene.instanceMeshes[in.mesh];
    scene_detail::transformMesh(m, in.toWorld);
    scene.meshes.push_back(std::move(m));
    ++flattened;
  }
  scene.instances = std::move(instances);
  scene.instanceMeshes = std::move(kept);
  return flattened;
}

Status validateScene(const Scene& scene) {
  try {
    validateOrThrow(scene);
    return okStatus();
  } catch (const SceneError& e) {
    return Error{(scene.source.empty() ? std::string("scene") : scene.source) + ": " + e.what()};
  }
}

}  // namespace whitted
