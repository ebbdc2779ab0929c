// Shared by the scene loaders only (not part of the public scene API). Loaders throw
// SceneError (or let std::bad_alloc escape); loadScene/loadSceneFromMemory turn both into an
// Error "<file>: <what>".
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace whitted::scene_detail {

// A load failure; the message does not name the file (the caller prefixes it).
struct SceneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void fail(const std::string& what);

// Where a loader may resolve relative paths and how it names its file in messages.
struct SourceInfo {
  std::string name;     // the file name for messages
  std::string baseDir;  // directory of relative references ("" = current directory)
};

// Hostile-size guards: no loader allocates more elements than these from a count in a file.
inline constexpr size_t kMaxElements = size_t(1) << 26;       // vertices, indices, spheres, ...
inline constexpr size_t kMaxTexturePixels = size_t(1) << 26;  // 8192 x 8192
inline constexpr int kMaxJsonDepth = 200;                     // nesting of [ and { in JSON text

// The loaders. `bytes` is the whole file.
Scene loadGltfBytes(const std::string& bytes, bool binary, const SourceInfo& src, const LoadOptions& options);
Scene loadNffBytes(const std::string& bytes, const SourceInfo& src);
Scene loadJsonBytes(const std::string& bytes, const SourceInfo& src, const LoadOptions& options);
Scene loadPlyBytes(const std::string& bytes, const SourceInfo& src, const LoadOptions& options);

// Loads any supported file from disk (used by JSON "mesh" objects); throws SceneError whose
// message already names `path`.
Scene loadSceneFileOrThrow(const std::string& path, const LoadOptions& options);

// Reads a whole file; throws SceneError "cannot open ..." naming `path`.
std::string readFile(const std::string& path);
std::string directoryOf(const std::string& path);
std::string joinPath(const std::string& dir, const std::string& relative);
std::string lowerExtension(const std::string& path);  // ".glb", "" when none

// Rejects text whose [ / { nesting exceeds kMaxJsonDepth (parsers recurse on nesting).
void checkJsonDepth(const char* text, size_t size);

// Decodes a PNG/JPEG/... image to RGBA8 (stb_image); throws SceneError naming `what`.
Texture decodeTexture(const unsigned char* bytes, size_t size, const std::string& what);

// Mesh helpers.
// Area-weighted vertex normals from the triangles (zero for unused vertices).
std::vector<glm::vec3> areaWeightedNormals(const Mesh& mesh);
// Normalizes normals; a zero or non-finite normal is replaced by the area-weighted one.
// Creates area-weighted normals when the mesh has none and `create` is set.
void fixNormals(Mesh& mesh, bool create);
// Applies an affine transform: positions by M, normals by the inverse transpose, tangents'
// xyz by M (renormalised); flips the winding and the tangents' handedness w when det(M) < 0
// so that front faces stay counter-clockwise. Tangent w becomes exactly +1 or -1.
void transformMesh(Mesh& mesh, const glm::mat4& m);

// Places world coordinates, computed in double, into a scene's float coordinates relative to
// Scene::origin (docs/robustness.md, "Far from the origin"). The first point placed fixes the
// origin: itself when it is 1e3 or more from the world origin, else the world origin (a scene
// near the origin keeps its coordinates bit for bit). Far scenes thus never round their
// coordinates to float at their world position.
class OriginPlacer {
 public:
  explicit OriginPlacer(Scene& scene) : scene_(scene) {}
  glm::vec3 place(const glm::dvec3& world) {
    fix(world);
    return glm::vec3(world - scene_.origin);
  }
  // translate(-origin) * m for an affine m, as float.
  glm::mat4 relative(const glm::dmat4& m) {
    fix(glm::dvec3(m[3]));
    glm::dmat4 r = m;
    r[3] = glm::dvec4(glm::dvec3(m[3]) - scene_.origin, 1.0);
    return glm::mat4(r);
  }

 private:
  void fix(const glm::dvec3& p) {
    if (fixed_) return;
    fixed_ = true;
    scene_.origin = glm::length(p) >= 1e3 ? p : glm::dvec3(0.0);
  }
  Scene& scene_;
  bool fixed_ = false;
};
// Per-vertex tangents in the MikkTSpace convention of glTF, from the texture coordinates `uvs`
// (one per position; the set the normal texture reads): per triangle, the position gradients
// along +u and along -v (the image's "up": glTF's v grows downwards, and a normal texture's
// green channel points up), each normalised and accumulated per vertex weighted by the
// triangle's angle at that vertex; then Gram-Schmidt against the vertex normal and
// w = sign(dot(cross(n, t), up)), so that bitangent = w cross(n, t). A vertex with no usable
// gradient (degenerate or missing uvs) gets some unit vector perpendicular to n and w = +1.
// Uses mesh.normals (one per position; area-weighted normals otherwise).
std::vector<glm::vec4> generateTangents(const Mesh& mesh, const std::vector<glm::vec2>& uvs);
// Some unit vector perpendicular to the unit vector n.
glm::vec3 anyPerpendicular(const glm::vec3& n);
bool isFinite(const glm::vec3& v);

}  // namespace whitted::scene_detail
