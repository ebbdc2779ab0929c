// Mesh helpers of the loaders (src/scene/mesh_util.cpp): MikkTSpace-convention tangent
// generation and the transform of tangents.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "scene/scene_internal.h"

namespace {

using whitted::Mesh;
using whitted::scene_detail::generateTangents;
using whitted::scene_detail::transformMesh;

// The unit square in the z = 0 plane facing +z, two triangles; uv(x, y) gives its texture
// coordinates.
template <class F>
Mesh square(F uv) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.normals.assign(4, glm::vec3(0, 0, 1));
  for (const glm::vec3& p : m.positions) m.uvs.push_back(uv(p.x, p.y));
  m.indices = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

void expectUnitPerpendicular(const glm::vec4& t, const glm::vec3& n) {
  EXPECT_NEAR(glm::length(glm::vec3(t)), 1.0f, 1e-5f);
  EXPECT_NEAR(glm::dot(glm::vec3(t), n), 0.0f, 1e-5f);
  EXPECT_TRUE(t.w == 1.0f || t.w == -1.0f) << t.w;
}

TEST(MeshTangents, GltfLayoutIsAlongPlusURightHanded) {
  // glTF's layout: u to the right, v downwards (v = 0 is the image's top row).
  Mesh m = square([](float x, float y) { return glm::vec2(x, 1.0f - y); });
  auto t = generateTangents(m, m.uvs);
  ASSERT_EQ(t.size(), 4u);
  for (const glm::vec4& v : t) {
    expectUnitPerpendicular(v, {0, 0, 1});
    EXPECT_NEAR(v.x, 1.0f, 1e-5f);
    // bitangent = w cross(n, t) = +y: the image's up, where a normal texture's green points.
    EXPECT_EQ(v.w, 1.0f);
  }
}

TEST(MeshTangents, MirroredUIsLeftHanded) {
  Mesh m = square([](float x, float y) { return glm::vec2(1.0f - x, 1.0f - y); });
  for (const glm::vec4& v : generateTangents(m, m.uvs)) {
    expectUnitPerpendicular(v, {0, 0, 1});
    EXPECT_NEAR(v.x, -1.0f, 1e-5f);
    EXPECT_EQ(v.w, -1.0f);
  }
}

TEST(MeshTangents, SkewedTriangleFollowsTheUGradient) {
  // A tilted triangle with skewed uvs: the tangent is dP/du made perpendicular to n, and
  // w = sign(dot(cross(n, t), -dP/dv)).
  Mesh m;
  m.positions = {{0.1f, -0.2f, 0.3f}, {1.2f, 0.4f, -0.1f}, {0.3f, 1.1f, 0.6f}};
  m.uvs = {{0.2f, 0.7f}, {0.9f, 0.5f}, {0.4f, 0.1f}};
  m.indices = {{0, 1, 2}};
  glm::vec3 e1 = m.positions[1] - m.positions[0], e2 = m.positions[2] - m.positions[0];
  glm::vec2 d1 = m.uvs[1] - m.uvs[0], d2 = m.uvs[2] - m.uvs[0];
  float det = d1.x * d2.y - d2.x * d1.y;
  glm::vec3 dPdu = (e1 * d2.y - e2 * d1.y) / det, dPdv = (e2 * d1.x - e1 * d2.x) / det;
  glm::vec3 n = glm::normalize(glm::cross(e1, e2));
  m.normals.assign(3, n);
  glm::vec3 expected = glm::normalize(dPdu - n * glm::dot(n, dPdu));
  float w = glm::dot(glm::cross(n, expected), -dPdv) < 0.0f ? -1.0f : 1.0f;
  for (const glm::vec4& t : generateTangents(m, m.uvs)) {
    expectUnitPerpendicular(t, n);
    EXPECT_GT(glm::dot(glm::vec3(t), expected), 0.9999f);
    EXPECT_EQ(t.w, w);
  }
  // Smooth vertex normals that are not the face normal: Gram-Schmidt against each of them.
  m.normals = {glm::normalize(n + glm::vec3(0.2f, 0, 0)), n, glm::normalize(n + glm::vec3(0, 0.3f, 0))};
  auto t = generateTangents(m, m.uvs);
  for (size_t i = 0; i < 3; ++i) expectUnitPerpendicular(t[i], m.normals[i]);
}

TEST(MeshTangents, DegenerateOrMissingUvsGivePerpendicularUnitVectors) {
  Mesh m = square([](float, float) { return glm::vec2(0.5f, 0.5f); });
  for (const glm::vec4& t : generateTangents(m, m.uvs)) expectUnitPerpendicular(t, {0, 0, 1});
  for (const glm::vec4& t : generateTangents(m, {})) expectUnitPerpendicular(t, {0, 0, 1});
  // Collinear uvs (zero area in uv space) as well, with a normal along an axis.
  m.uvs = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  m.normals.assign(4, glm::vec3(0, 1, 0));
  for (const glm::vec4& t : generateTangents(m, m.uvs)) expectUnitPerpendicular(t, {0, 1, 0});
}

TEST(MeshTangents, TransformRotatesRenormalisesAndFlipsUnderAMirror) {
  Mesh m = square([](float x, float y) { return glm::vec2(x, 1.0f - y); });
  m.tangents.assign(4, glm::vec4(1, 0, 0, 1));
  m.tangents[3].w = 0.25f;  // not +-1 in the file: becomes +1
  Mesh r = m;
  transformMesh(r, glm::rotate(glm::mat4(1.0f), glm::radians(90.0f), glm::vec3(0, 0, 1)));
  for (const glm::vec4& t : r.tangents) {
    EXPECT_NEAR(t.x, 0.0f, 1e-6f);
    EXPECT_NEAR(t.y, 1.0f, 1e-6f);
    EXPECT_EQ(t.w, 1.0f);
  }
  Mesh s = m;
  transformMesh(s, glm::scale(glm::mat4(1.0f), glm::vec3(3, 1, 1)));
  for (const glm::vec4& t : s.tangents) EXPECT_NEAR(t.x, 1.0f, 1e-6f);  // renormalised
  Mesh f = m;
  transformMesh(f, glm::scale(glm::mat4(1.0f), glm::vec3(-1, 1, 1)));
  for (const glm::vec4& t : f.tangents) {
    EXPECT_NEAR(t.x, -1.0f, 1e-6f);
    EXPECT_EQ(t.w, -1.0f);  // the mirror flips the handedness, as it flips the winding
  }
  // A mirrored mesh's transformed tangents agree with tangents generated after the transform.
  Mesh g = m;
  g.tangents.clear();
  transformMesh(g, glm::scale(glm::mat4(1.0f), glm::vec3(-1, 1, 1)));
  auto gen = generateTangents(g, g.uvs);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(glm::dot(glm::vec3(gen[i]), glm::vec3(f.tangents[i])), 1.0f, 1e-5f);
    EXPECT_EQ(gen[i].w, f.tangents[i].w);
  }
}

}  // namespace
