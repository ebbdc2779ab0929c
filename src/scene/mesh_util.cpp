// Mesh helpers shared by the loaders (normals, tangents, transforms) and the image decoder.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include <stb_image.h>

#include "scene/scene_internal.h"

namespace whitted::scene_detail {

std::vector<glm::vec3> areaWeightedNormals(const Mesh& mesh) {
  std::vector<glm::vec3> n(mesh.positions.size(), glm::vec3(0.0f));
  for (const glm::uvec3& t : mesh.indices) {
    const glm::vec3& a = mesh.positions[t.x];
    const glm::vec3& b = mesh.positions[t.y];
    const glm::vec3& c = mesh.positions[t.z];
    glm::vec3 f = glm::cross(b - a, c - a);  // length = twice the area
    if (!isFinite(f)) continue;
    n[t.x] += f;
    n[t.y] += f;
    n[t.z] += f;
  }
  return n;
}

namespace {

bool normalizeInPlace(glm::vec3& v) {
  float l = glm::length(v);
  if (!(l > 1e-20f) || !std::isfinite(l)) return false;
  v /= l;
  return true;
}

}  // namespace

void fixNormals(Mesh& mesh, bool create) {
  if (mesh.normals.empty()) {
    if (!create) return;
    mesh.normals = areaWeightedNormals(mesh);
  }
  std::vector<glm::vec3> fallback;  // computed on the first bad normal
  for (size_t i = 0; i < mesh.normals.size(); ++i) {
    if (normalizeInPlace(mesh.normals[i])) continue;
    if (fallback.empty()) fallback = areaWeightedNormals(mesh);
    glm::vec3 f = fallback[i];
    mesh.normals[i] = normalizeInPlace(f) ? f : glm::vec3(0.0f, 0.0f, 1.0f);
  }
}

glm::vec3 anyPerpendicular(const glm::vec3& n) {
  glm::vec3 a = std::fabs(n.x) <= std::fabs(n.y) && std::fabs(n.x) <= std::fabs(n.z) ? glm::vec3(1, 0, 0)
                : std::fabs(n.y) <= std::fabs(n.z)                                   ? glm::vec3(0, 1, 0)
                                                                                     : glm::vec3(0, 0, 1);
  glm::vec3 t = glm::cross(n, a);
  return normalizeInPlace(t) ? t : glm::vec3(1, 0, 0);
}

std::vector<glm::vec4> generateTangents(const Mesh& mesh, const std::vector<glm::vec2>& uvs) {
  const size_t n = mesh.positions.size();
  std::vector<glm::vec3> normals = mesh.normals;
  if (normals.size() != n) normals = areaWeightedNormals(mesh);
  for (glm::vec3& v : normals)
    if (!normalizeInPlace(v)) v = glm::vec3(0, 0, 1);
  std::vector<glm::vec3> du(n, glm::vec3(0.0f)), up(n, glm::vec3(0.0f));
  if (uvs.size() == n) {
    for (const glm::uvec3& t : mesh.indices) {
      const uint32_t v[3] = {t.x, t.y, t.z};
      glm::vec3 e1 = mesh.positions[v[1]] - mesh.positions[v[0]];
      glm::vec3 e2 = mesh.positions[v[2]] - mesh.positions[v[0]];
      glm::vec2 d1 = uvs[v[1]] - uvs[v[0]], d2 = uvs[v[2]] - uvs[v[0]];
      float det = d1.x * d2.y - d2.x * d1.y;
      if (!(std::fabs(det) > 1e-20f) || !std::isfinite(det)) continue;  // degenerate uvs
      // Position gradients: dP/du, and the image's "up" -dP/dv (v grows downwards in glTF).
      glm::vec3 dPdu = (e1 * d2.y - e2 * d1.y) / det;
      glm::vec3 dPdv = (e2 * d1.x - e1 * d2.x) / det;
      glm::vec3 imageUp = -dPdv;
      if (!normalizeInPlace(dPdu) || !normalizeInPlace(imageUp)) continue;
      for (int k = 0; k < 3; ++k) {  // weighted by the triangle's angle at the corner
        glm::vec3 a = mesh.positions[v[(k + 1) % 3]] - mesh.positions[v[k]];
        glm::vec3 b = mesh.positions[v[(k + 2) % 3]] - mesh.positions[v[k]];
        if (!normalizeInPlace(a) || !normalizeInPlace(b)) continue;
        float angle = std::acos(std::clamp(glm::dot(a, b), -1.0f, 1.0f));
        du[v[k]] += angle * dPdu;
        up[v[k]] += angle * imageUp;
      }
    }
  }
  std::vector<glm::vec4> out(n);
  for (size_t i = 0; i < n; ++i) {
    const glm::vec3& nn = normals[i];
    glm::vec3 t = du[i] - nn * glm::dot(nn, du[i]);  // Gram-Schmidt against the normal
    if (!normalizeInPlace(t)) {
      out[i] = glm::vec4(anyPerpendicular(nn), 1.0f);
      continue;
    }
    out[i] = glm::vec4(t, glm::dot(glm::cross(nn, t), up[i]) < 0.0f ? -1.0f : 1.0f);
  }
  return out;
}

void transformMesh(Mesh& mesh, const glm::mat4& m) {
  for (glm::vec3& p : mesh.positions) p = glm::vec3(m * glm::vec4(p, 1.0f));
  glm::mat3 linear(m);
  float det = glm::determinant(linear);
  if (!mesh.normals.empty()) {
    // Inverse transpose; for a singular matrix use the cofactor matrix (same directions).
    glm::mat3 nm = det != 0.0f ? glm::transpose(glm::inverse(linear)) : glm::mat3(1.0f);
    if (det == 0.0f) {
      nm = glm::mat3(glm::cross(linear[1], linear[2]), glm::cross(linear[2], linear[0]),
                     glm::cross(linear[0], linear[1]));
    }
    for (glm::vec3& n : mesh.normals) n = nm * n;
  }
  if (det < 0.0f)
    for (glm::uvec3& t : mesh.indices) std::swap(t.y, t.z);
  fixNormals(mesh, false);
  // Tangents lie in the surface: xyz by M itself, renormalised; a mirroring transform flips
  // the handedness w, as it flips the winding. A tangent that does not survive (zero,
  // non-finite) becomes some unit vector perpendicular to the normal.
  for (size_t i = 0; i < mesh.tangents.size(); ++i) {
    glm::vec4& t = mesh.tangents[i];
    glm::vec3 xyz = linear * glm::vec3(t);
    float w = (t.w < 0.0f) != (det < 0.0f) ? -1.0f : 1.0f;
    if (!normalizeInPlace(xyz))
      xyz = anyPerpendicular(i < mesh.normals.size() ? mesh.normals[i] : glm::vec3(0, 0, 1));
    t = glm::vec4(xyz, w);
  }
}

Texture decodeTexture(const unsigned char* bytes, size_t size, const std::string& what) {
  if (size == 0 || size > size_t(1) << 31) fail(what + ": empty or oversized image data");
  int w = 0, h = 0, comp = 0;
  int len = static_cast<int>(size);
  if (!stbi_info_from_memory(bytes, len, &w, &h, &comp))
    fail(what + ": cannot decode image (" + std::string(stbi_failure_reason()) + ")");
  if (w <= 0 || h <= 0 || static_cast<size_t>(w) * static_cast<size_t>(h) > kMaxTexturePixels)
    fail(what + ": image too large (" + std::to_string(w) + "x" + std::to_string(h) + ")");
  unsigned char* pixels = stbi_load_from_memory(bytes, len, &w, &h, &comp, 4);
  if (!pixels) fail(what + ": cannot decode image (" + std::string(stbi_failure_reason()) + ")");
  Texture t;
  t.name = what;
  t.width = w;
  t.height = h;
  try {
    t.rgba.assign(pixels, pixels + static_cast<size_t>(w) * static_cast<size_t>(h) * 4);
  } catch (...) {
    stbi_image_free(pixels);
    throw;
  }
  stbi_image_free(pixels);
  return t;
}

}  // namespace whitted::scene_detail
