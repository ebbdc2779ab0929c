// PLY loader: ascii and binary (both byte orders), meshes with normals and colours, point clouds
// with a radius property or --sphere-radius, and malformed files as one-line errors.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "scene/scene.h"

namespace {

std::string header(const char* format, const std::string& elements) {
  return std::string("ply\nformat ") + format + " 1.0\ncomment test\n" + elements + "end_header\n";
}

template <class T>
void put(std::string& s, T v, bool big) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof v);
  if (big) std::reverse(b, b + sizeof v);
  s.append(b, sizeof v);
}

whitted::Result<whitted::Scene> load(const std::string& bytes, float radius = 0.0f) {
  whitted::LoadOptions o;
  o.plySphereRadius = radius;
  return whitted::loadSceneFromMemory(bytes, ".ply", "test.ply", o);
}

TEST(ScenePly, AsciiPolygonsAreFannedWithNormalsAndColours) {
  std::string s = header("ascii",
                         "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
                         "property float nx\nproperty float ny\nproperty float nz\n"
                         "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                         "element face 2\nproperty list uchar int vertex_indices\n") +
                  "0 0 0 0 0 1 255 0 0\n1 0 0 0 0 1 0 255 0\n1 1 0 0 0 1 0 0 255\n0 1 0 0 0 1 255 255 255\n"
                  "2 2 0 0 0 1 51 51 51\n4 0 1 2 3\n3 1 4 2\n";
  auto r = load(s);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->meshes.size(), 1u);
  const whitted::Mesh& m = r->meshes[0];
  ASSERT_EQ(m.indices.size(), 3u);  // the quad fanned into two, the triangle
  EXPECT_EQ(m.indices[1], glm::uvec3(0, 2, 3));
  ASSERT_EQ(m.colors.size(), 5u);
  EXPECT_FLOAT_EQ(m.colors[1].y, 1.0f);
  EXPECT_NEAR(m.colors[4].x, 0.2f, 1e-6);
  EXPECT_EQ(m.normals[0], glm::vec3(0, 0, 1));
  EXPECT_TRUE(r->materials[0].pbr);  // colours multiply a base colour of 1
  EXPECT_EQ(r->lights.size(), 1u);
}

// Normals where the file has none: averaged where triangles share vertices, none for a soup
// (each vertex its own triangle's, which the renderer takes from the face).
TEST(ScenePly, NormalsAreMadeOnlyWhereTrianglesShareVertices) {
  const std::string faces = "element face 2\nproperty list uchar int vertex_indices\n";
  auto shared = load(
      header("ascii", "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n" + faces) +
      "0 0 0\n1 0 0\n1 1 0\n0 1 1\n3 0 1 2\n3 0 2 3\n");
  ASSERT_TRUE(shared) << shared.error().message;
  ASSERT_EQ(shared->meshes.size(), 1u);
  EXPECT_EQ(shared->meshes[0].normals.size(), 4u);
  auto soup = load(
      header("ascii", "element vertex 6\nproperty float x\nproperty float y\nproperty float z\n" + faces) +
      "0 0 0\n1 0 0\n1 1 0\n0 0 1\n1 0 1\n1 1 1\n3 0 1 2\n3 3 4 5\n");
  ASSERT_TRUE(soup) << soup.error().message;
  ASSERT_EQ(soup->meshes.size(), 1u);
  EXPECT_TRUE(soup->meshes[0].normals.empty());
  EXPECT_EQ(soup->meshes[0].indices.size(), 2u);
}

TEST(ScenePly, BinaryPointCloudsInBothByteOrdersAreSpheres) {
  for (bool big : {false, true}) {
    std::string s = header(big ? "binary_big_endian" : "binary_little_endian",
                           "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
                           "property float radius\nproperty uchar flag\n");
    for (int i = 0; i < 3; ++i) {
      put<double>(s, 1.5 * i, big);
      put<double>(s, -2.0, big);
      put<double>(s, 0.25, big);
      put<float>(s, 0.5f + float(i), big);
      put<uint8_t>(s, 7, big);
    }
    auto r = load(s);
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->spheres.size(), 3u);
    EXPECT_EQ(r->spheres[2].center, glm::vec3(3.0f, -2.0f, 0.25f));
    EXPECT_FLOAT_EQ(r->spheres[2].radius, 2.5f);
    EXPECT_TRUE(r->meshes.empty());
  }
}

TEST(ScenePly, PointsWithoutRadiusTakeTheOption) {
  std::string s =
      header("ascii", "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n") +
      "0 0 0\n1 2 3\n";
  auto none = load(s);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("give --sphere-radius R"), std::string::npos) << none.error().message;
  auto r = load(s, 0.25f);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FLOAT_EQ(r->spheres[1].radius, 0.25f);
}

TEST(ScenePly, MalformedFilesAreNamedOnOneLine) {
  const std::string xyz = "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n";
  auto expect = [](const std::string& bytes, const std::string& want) {
    auto r = load(bytes, 1.0f);
    ASSERT_FALSE(r) << want;
    EXPECT_NE(r.error().message.find(want), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("test.ply"), std::string::npos);
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << r.error().message;
  };
  expect("plx\nend_header\n", "not a PLY file");
  expect(header("binary_middle_endian", xyz), "unknown format 'binary_middle_endian'");
  expect(header("ascii", "property float x\n"), "a property before any element");
  expect(header("ascii", "element vertex 1\nproperty quad x\n"), "unknown property type 'quad'");
  expect(header("ascii", "element vertex 1\nproperty float x\nproperty float y\n") + "1 2\n",
         "needs x, y and z");
  expect(header("ascii", xyz) + "0 0 0\n1 1\n", "the file ends early");
  expect(header("ascii", xyz) + "0 0 0\n1 x 1\n", "not a number");
  expect(header("binary_little_endian",
                "element vertex 1000000\nproperty float x\nproperty float y\nproperty float z\n"),
         "more than the file holds");
  expect(header("ascii", "element vertex 99999999999\nproperty float x\n"), "more than whitted reads");
  expect(header("ascii", xyz + "element face 1\nproperty list uchar int vertex_indices\n") +
             "0 0 0\n1 0 0\n3 0 1 2\n",
         "vertex index 2");
  expect(header("ascii", xyz + "element face 1\nproperty list float int vertex_indices\n") +
             "0 0 0\n1 0 0\n3 0 1 1\n",
         "a list count must be an integer type");
  expect(
      header(
          "ascii",
          "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty float radius\n") +
          "0 0 0 -1\n",
      "must be > 0");
  expect(header("ascii", xyz) + "0 0 0\nnan 0 0\n", "test.ply");  // validateScene: non-finite centre
  // A binary cloud is decoded on every core: the first bad radius is the one named.
  std::string big = header("binary_little_endian",
                           "element vertex 200000\nproperty float x\nproperty float y\n"
                           "property float z\nproperty float radius\n");
  for (int i = 0; i < 200000; ++i) {
    for (int k = 0; k < 3; ++k) put<float>(big, float(i % 97) * 0.5f, false);
    put<float>(big, i == 70001 || i == 150000 ? -1.0f : 0.1f, false);
  }
  expect(big, "vertex 70001: radius -1");
}

}  // namespace
