// glTF loader: real sample models ($WHITTED_SCENES, default ../shared/scenes, skipped when
// absent; sample_scenes.h) and small files
// written here with embedded (data URI) buffers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "sample_scenes.h"
#include "scene/scene.h"
#include "temp_scene.h"

namespace {

namespace fs = std::filesystem;
using whitted::MaterialClass;

fs::path shared() { return whitted::test::sampleScenes() / "gltf"; }
fs::path repoScenes() { return fs::path(WHITTED_SOURCE_DIR) / "scenes"; }

#define SKIP_WITHOUT(path) \
  if (!fs::exists(path)) GTEST_SKIP() << whitted::test::sampleScenesAbsent(path)

std::string base64(const std::string& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += t[(v >> (6 * k)) & 63];
  }
  if (i + 1 == bytes.size()) {
    uint32_t v = uint8_t(bytes[i]) << 16;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

template <class T>
void append(std::string& buf, const std::vector<T>& v) {
  buf.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// A one-mesh glTF: positions (float VEC3) and optional uint16 indices in one data-URI buffer.
// `node` is the JSON of node 0 minus "mesh"; `extra` adds top-level members; `prim` extra
// primitive members.
std::string gltfWith(const std::vector<float>& pos, const std::vector<uint16_t>& idx,
                     const std::string& node = "", const std::string& extra = "",
                     const std::string& prim = "") {
  std::string buf;
  append(buf, pos);
  size_t posBytes = buf.size();
  append(buf, idx);
  while (buf.size() % 4) buf += '\0';
  std::string s = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)";
  s += R"("nodes":[{"mesh":0)" + std::string(node.empty() ? "" : ",") + node + "}],";
  s += R"("buffers":[{"byteLength":)" + std::to_string(buf.size()) +
       R"(,"uri":"data:application/octet-stream;base64,)" + base64(buf) + "\"}],";
  s += R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":)" + std::to_string(posBytes) + "}";
  if (!idx.empty())
    s += R"(,{"buffer":0,"byteOffset":)" + std::to_string(posBytes) + R"(,"byteLength":)" +
         std::to_string(idx.size() * 2) + "}";
  s += "],";
  s += R"("accessors":[{"bufferView":0,"componentType":5126,"type":"VEC3","count":)" +
       std::to_string(pos.size() / 3) + "}";
  if (!idx.empty())
    s += R"(,{"bufferView":1,"componentType":5123,"type":"SCALAR","count":)" + std::to_string(idx.size()) +
         "}";
  s += "],";
  s += R"("meshes":[{"primitives":[{"attributes":{"POSITION":0})";
  if (!idx.empty()) s += R"(,"indices":1)";
  s += prim + "}]}]";
  s += extra + "}";
  return s;
}

const std::vector<float> kTri = {0, 0, 0, 1, 0, 0, 0, 1, 0};

whitted::Result<whitted::Scene> loadText(const std::string& name, const std::string& text,
                                         const whitted::LoadOptions& o = {}) {
  return whitted::test::loadSceneText("whitted_scene_gltf_test", name, text, o);
}

void expectError(const std::string& name, const std::string& text, const std::string& needle) {
  auto r = loadText(name, text);
  ASSERT_FALSE(r.ok()) << name << " loaded";
  EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(needle), std::string::npos) << r.error().message;
}

TEST(SceneGltf, TriangleWithTrsTransform) {
  auto r = loadText("trs.gltf", gltfWith(kTri, {}, R"("translation":[1,2,3],"scale":[2,2,2])"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->meshes.size(), 1u);
  const whitted::Mesh& m = r->meshes[0];
  ASSERT_EQ(m.indices.size(), 1u);
  EXPECT_EQ(m.positions[1], glm::vec3(3, 2, 3));
  ASSERT_EQ(m.normals.size(), 3u);  // generated
  EXPECT_NEAR(m.normals[0].z, 1.0f, 1e-6f);
  EXPECT_EQ(r->materials[m.material].cls, MaterialClass::Diffuse);  // the default grey
  EXPECT_FALSE(r->hasCamera);
  ASSERT_EQ(r->lights.size(), 1u);  // the default light
}

TEST(SceneGltf, NegativeScaleFlipsWinding) {
  auto r = loadText("neg.gltf", gltfWith(kTri, {}, R"("scale":[-1,1,1])"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const whitted::Mesh& m = r->meshes[0];
  glm::vec3 a = m.positions[m.indices[0].x], b = m.positions[m.indices[0].y], c = m.positions[m.indices[0].z];
  EXPECT_GT(glm::cross(b - a, c - a).z, 0.0f);  // still counter-clockwise seen from +z
  EXPECT_NEAR(m.normals[0].z, 1.0f, 1e-6f);
}

TEST(SceneGltf, MatrixAndNormalsUseInverseTranspose) {
  // Non-uniform scale: a normal (1,1,0)/sqrt2 of the plane x + y = 1 stays perpendicular.
  std::vector<float> pos = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  auto r = loadText("mat.gltf", gltfWith(pos, {}, R"("matrix":[2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1])"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const whitted::Mesh& m = r->meshes[0];
  glm::vec3 e1 = m.positions[1] - m.positions[0], e2 = m.positions[2] - m.positions[0];
  EXPECT_NEAR(glm::dot(m.normals[0], e1), 0.0f, 1e-5f);
  EXPECT_NEAR(glm::dot(m.normals[0], e2), 0.0f, 1e-5f);
  EXPECT_EQ(m.positions[0], glm::vec3(2, 0, 0));
}

TEST(SceneGltf, StripsAndFans) {
  std::vector<float> quad = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  auto strip = loadText("strip.gltf", gltfWith(quad, {}, "", "", R"(,"mode":5)"));
  ASSERT_TRUE(strip.ok()) << strip.error().message;
  EXPECT_EQ(strip->triangleCount(), 2u);
  // Both strip triangles face the same way.
  for (const glm::uvec3& t : strip->meshes[0].indices) {
    const auto& p = strip->meshes[0].positions;
    EXPECT_GT(glm::cross(p[t.y] - p[t.x], p[t.z] - p[t.x]).z, 0.0f);
  }
  auto fan = loadText("fan.gltf", gltfWith({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {}, "", "", R"(,"mode":6)"));
  ASSERT_TRUE(fan.ok()) << fan.error().message;
  EXPECT_EQ(fan->triangleCount(), 2u);
  auto lines = loadText("lines.gltf", gltfWith(quad, {}, "", "", R"(,"mode":1)"));
  EXPECT_FALSE(lines.ok());  // no triangles left: "contains no geometry"
}

TEST(SceneGltf, BadInputsAreErrorsNamingTheFile) {
  expectError("oob.gltf", gltfWith(kTri, {0, 1, 7}), "out of range");
  expectError("nan.gltf", gltfWith({0, 0, 0, NAN, 0, 0, 0, 1, 0}, {}), "non-finite");
  expectError("inf.gltf", gltfWith({0, 0, 0, INFINITY, 0, 0, 0, 1, 0}, {}), "non-finite");
  expectError(
      "draco.gltf",
      gltfWith(
          kTri, {}, "",
          R"(,"extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"])"),
      "KHR_draco_mesh_compression");
  expectError("cycle.gltf", gltfWith(kTri, {}, R"("children":[0])"), "node 0");
  expectError("truncated.gltf", gltfWith(kTri, {}).substr(0, 100), "invalid glTF");
  expectError("missing_bin.gltf",
              R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"nothere.bin"}]})",
              "nothere.bin");
  expectError("camera.gltf",
              gltfWith(kTri, {}, R"("camera":0)",
                       R"(,"cameras":[{"type":"perspective","perspective":{"yfov":3.5,"znear":0.1}}])"),
              "field of view");
  std::string img =
      R"(,"materials":[{"pbrMetallicRoughness":{"metallicFactor":0,"baseColorTexture":{"index":0}}}],)"
      R"("textures":[{"source":0}],"images":[{"uri":"no_such_image.png"}])";
  expectError("missing_image.gltf", gltfWith(kTri, {}, "", img, R"(,"material":0)"), "no_such_image.png");
  expectError("bad_material.gltf", gltfWith(kTri, {}, "", "", R"(,"material":4)"), "material 4");
}

TEST(SceneGltf, HostileCountsFailCleanly) {
  std::string s = gltfWith(kTri, {});
  size_t at = s.find(R"("count":3)");
  ASSERT_NE(at, std::string::npos);
  s.replace(at, 9, R"("count":4000000000)");
  auto r = loadText("huge.gltf", s);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("huge.gltf"), std::string::npos);
  std::string deep =
      R"({"asset":{"version":"2.0"},"extras":)" + std::string(100000, '[') + std::string(100000, ']') + "}";
  auto d = loadText("deep.gltf", deep);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("deep.gltf"), std::string::npos);
}

TEST(SceneGltf, MaterialMappingAndLights) {
  std::string mats =
      R"(,"materials":[)"
      R"({"extensions":{"KHR_materials_transmission":{"transmissionFactor":1},"KHR_materials_ior":{"ior":1.33},)"
      R"("KHR_materials_volume":{"attenuationColor":[0.5,1,0.25],"attenuationDistance":2}},"pbrMetallicRoughness":{"roughnessFactor":0}},)"
      R"({"pbrMetallicRoughness":{"baseColorFactor":[0.9,0.5,0.1,1],"metallicFactor":1,"roughnessFactor":0.5}},)"
      R"({"extensions":{"KHR_materials_clearcoat":{"clearcoatFactor":1}},"pbrMetallicRoughness":{"metallicFactor":0}},)"
      R"({"pbrMetallicRoughness":{"baseColorFactor":[0.2,0.4,0.6,1],"metallicFactor":0}}],)"
      R"("extensions":{"KHR_lights_punctual":{"lights":[{"type":"point","color":[1,0.5,0.5],"intensity":100,"extras":{"radius":0.25}},{"type":"directional","intensity":2}]}},)"
      R"("extras":{"ambient":{"up":[0,0,1],"sky":[0.3,0.3,0.4],"ground":[0.1,0.1,0.1]}})";
  std::string s = gltfWith(kTri, {}, "", mats, R"(,"material":1)");
  // Two extra nodes carrying the lights (node 0 is the mesh).
  const std::string needle = R"("nodes":[{"mesh":0}])";
  size_t at = s.find(needle);
  ASSERT_NE(at, std::string::npos);
  s.replace(
      at, needle.size(),
      R"("nodes":[{"mesh":0,"children":[1,2]},{"translation":[0,10,0],"extensions":{"KHR_lights_punctual":{"light":0}}},{"extensions":{"KHR_lights_punctual":{"light":1}}}])");
  auto r = loadText("mats.gltf", s);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_GE(r->materials.size(), 4u);
  const whitted::Material& glass = r->materials[0];
  EXPECT_EQ(glass.cls, MaterialClass::Dielectric);
  EXPECT_FLOAT_EQ(glass.ior, 1.33f);
  EXPECT_NEAR(glass.absorption.x, -std::log(0.5f) / 2.0f, 1e-5f);
  EXPECT_NEAR(glass.absorption.y, 0.0f, 1e-6f);
  EXPECT_FLOAT_EQ(glass.phong, 10000.0f);
  const whitted::Material& metal = r->materials[1];
  EXPECT_EQ(metal.cls, MaterialClass::Metal);
  EXPECT_NEAR(metal.ks.x, 0.9f, 1e-6f);
  EXPECT_NEAR(metal.phong, 2.0f / 0.0625f - 2.0f, 1e-3f);  // r = 0.5: 2/r^4 - 2 = 30
  EXPECT_EQ(r->materials[2].cls, MaterialClass::Polished);
  EXPECT_FLOAT_EQ(r->materials[2].r0, 0.04f);
  EXPECT_EQ(r->materials[3].cls, MaterialClass::Diffuse);
  EXPECT_NEAR(r->materials[3].kd.z, 0.6f, 1e-6f);
  ASSERT_EQ(r->lights.size(), 2u);
  EXPECT_EQ(r->lights[0].position, glm::vec3(0, 10, 0));
  EXPECT_FLOAT_EQ(r->lights[0].radius, 0.25f);
  EXPECT_GT(r->lights[1].position.z, 10.0f);  // directional down -Z: far along +Z
  EXPECT_FLOAT_EQ(r->lights[1].color.x, 2.0f);
  EXPECT_EQ(r->ambient.up, glm::vec3(0, 0, 1));
  EXPECT_FLOAT_EQ(r->ambient.sky.z, 0.4f);
}

TEST(SceneGltf, SampleTriangleAndBox) {
  SKIP_WITHOUT(shared());
  auto t = whitted::loadScene((shared() / "Triangle/glTF/Triangle.gltf").string());
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->triangleCount(), 1u);
  auto te = whitted::loadScene((shared() / "Triangle/glTF-Embedded/Triangle.gltf").string());
  ASSERT_TRUE(te.ok()) << te.error().message;
  EXPECT_EQ(te->meshes[0].positions, t->meshes[0].positions);
  auto ni =
      whitted::loadScene((shared() / "TriangleWithoutIndices/glTF/TriangleWithoutIndices.gltf").string());
  ASSERT_TRUE(ni.ok()) << ni.error().message;
  EXPECT_EQ(ni->triangleCount(), 1u);
  auto box = whitted::loadScene((shared() / "Box/glTF-Binary/Box.glb").string());
  ASSERT_TRUE(box.ok()) << box.error().message;
  EXPECT_EQ(box->triangleCount(), 12u);
  // Box.glb's node matrix maps (x, y, z) to (x, z, -y): the box stays +-0.5 on every axis.
  for (const glm::vec3& p : box->meshes[0].positions) EXPECT_NEAR(std::fabs(p.y), 0.5f, 1e-6f);
}

TEST(SceneGltf, SampleSparseModesScenesInstancing) {
  SKIP_WITHOUT(shared());
  auto sp = whitted::loadScene((shared() / "SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf").string());
  ASSERT_TRUE(sp.ok()) << sp.error().message;
  float maxY = 0.0f;
  for (const glm::vec3& p : sp->meshes[0].positions) maxY = std::max(maxY, p.y);
  EXPECT_FLOAT_EQ(maxY, 4.0f);  // the sparse substitution lifts three vertices to y = 4
  auto modes = whitted::loadScene((shared() / "MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf").string());
  ASSERT_TRUE(modes.ok()) << modes.error().message;
  EXPECT_EQ(modes->triangleCount(), 16u);
  auto multi = whitted::loadScene((shared() / "MultipleScenes/glTF/MultipleScenes.gltf").string());
  ASSERT_TRUE(multi.ok()) << multi.error().message;
  EXPECT_EQ(multi->triangleCount(), 2u);  // default scene 1: the square
  whitted::LoadOptions o;
  o.gltfScene = 0;
  auto multi0 = whitted::loadScene((shared() / "MultipleScenes/glTF/MultipleScenes.gltf").string(), o);
  ASSERT_TRUE(multi0.ok()) << multi0.error().message;
  EXPECT_EQ(multi0->triangleCount(), 1u);  // scene 0: the triangle
  o.gltfScene = 7;
  EXPECT_FALSE(whitted::loadScene((shared() / "MultipleScenes/glTF/MultipleScenes.gltf").string(), o).ok());
  auto inst = whitted::loadScene((shared() / "SimpleInstancing/glTF-Binary/SimpleInstancing.glb").string());
  ASSERT_TRUE(inst.ok()) << inst.error().message;
  EXPECT_EQ(inst->triangleCount(), 1500u);
}

TEST(SceneGltf, SampleCameraTextureTransmission) {
  SKIP_WITHOUT(shared());
  auto cam = whitted::loadScene((shared() / "Cameras/glTF/Cameras.gltf").string());
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  ASSERT_TRUE(cam->hasCamera);
  EXPECT_NEAR(cam->camera.fovY, 0.7f * 180.0f / 3.14159265f, 1e-3f);
  EXPECT_NEAR(cam->camera.from.z, 3.0f, 1e-5f);
  auto tex = whitted::loadScene((shared() / "BoxTextured/glTF/BoxTextured.gltf").string());
  ASSERT_TRUE(tex.ok()) << tex.error().message;
  ASSERT_EQ(tex->textures.size(), 1u);
  EXPECT_EQ(tex->textures[0].width, 256);
  EXPECT_EQ(tex->textures[0].height, 256);
  EXPECT_EQ(tex->materials[tex->meshes[0].material].texture, 0);
  EXPECT_EQ(tex->meshes[0].uvs.size(), tex->meshes[0].positions.size());
  auto ior = whitted::loadScene(
      (shared() / "TransmissionRoughnessTest/glTF-Binary/TransmissionRoughnessTest.glb").string());
  ASSERT_TRUE(ior.ok()) << ior.error().message;
  int dielectrics = 0;
  for (const whitted::Material& m : ior->materials) dielectrics += m.cls == MaterialClass::Dielectric;
  EXPECT_EQ(dielectrics, 5);
  auto neg = whitted::loadScene((shared() / "NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb").string());
  ASSERT_TRUE(neg.ok()) << neg.error().message;
  EXPECT_EQ(neg->triangleCount(), 7724u);
}

TEST(SceneGltf, CommittedCopiesLoad) {
  for (const char* f : {"gltf/Box/Box.glb", "gltf/BoxTextured/BoxTextured.glb", "gltf/Triangle/Triangle.gltf",
                        "gltf/TriangleWithoutIndices/TriangleWithoutIndices.gltf",
                        "gltf/SimpleSparseAccessor/SimpleSparseAccessor.gltf",
                        "gltf/MeshPrimitiveModes/MeshPrimitiveModes.gltf"}) {
    auto r = whitted::loadScene((repoScenes() / f).string());
    EXPECT_TRUE(r.ok()) << r.error().message;
  }
}

TEST(SceneGltf, AllMeshesOptionIgnoresNodes) {
  whitted::LoadOptions o;
  o.gltfAllMeshes = true;
  auto r = loadText("all.gltf", gltfWith(kTri, {}, R"("translation":[5,5,5])"), o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->meshes[0].positions[1], glm::vec3(1, 0, 0));
}

}  // namespace
