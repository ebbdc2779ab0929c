// JSON scene loader: the committed scenes/*.json and small files written here.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sample_scenes.h"
#include "scene/scene.h"

namespace {

namespace fs = std::filesystem;
using whitted::MaterialClass;

fs::path scenes() { return fs::path(WHITTED_SOURCE_DIR) / "scenes"; }
fs::path tempDir() {
  fs::path d = fs::temp_directory_path() / "whitted_scene_json_test";
  fs::create_directories(d);
  return d;
}

std::string write(const std::string& name, const std::string& text) {
  std::string path = (tempDir() / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

whitted::Result<whitted::Scene> loadJson(const std::string& name, const std::string& text) {
  std::string path = write(name, text);
  auto r = whitted::loadScene(path);
  fs::remove(path);
  return r;
}

void expectError(const std::string& name, const std::string& text, const std::string& needle) {
  auto r = loadJson(name, text);
  ASSERT_FALSE(r.ok()) << name << " loaded";
  EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(needle), std::string::npos) << r.error().message;
}

const std::string kMats =
    R"("materials":{"red":{"class":"diffuse","kd":[0.8,0.1,0.1]},"steel":{"class":"metal","ks":[0.9,0.9,0.9],"phong":200},)"
    R"("glass":{"class":"dielectric","ior":1.5,"absorption":[0,0.3,0.6]},"paint":{"class":"polished","kd":[0.2,0.3,0.8],"r0":0.05}})";

std::string scene(const std::string& objects, const std::string& more = "") {
  return "{" + kMats + R"(,"objects":[)" + objects + "]" + more + "}";
}

TEST(SceneJson, AllObjectTypes) {
  auto r = loadJson(
      "all.json",
      scene(
          R"({"type":"sphere","center":[0,1,0],"radius":1,"material":"glass"},)"
          R"({"type":"triangles","positions":[[0,0,0],[1,0,0],[0,1,0]],"indices":[0,1,2],"material":"paint",)"
          R"("transform":{"translate":[10,0,0],"scale":2}},)"
          R"({"type":"quad","corner":[0,0,0],"edge1":[1,0,0],"edge2":[0,0,-1]},)"
          R"({"type":"box","min":[0,0,0],"max":[1,2,3],"material":"steel"})",
          R"(,"camera":{"from":[0,2,8],"at":[0,1,0],"up":[0,1,0],"fov":40},)"
          R"("image":{"width":320,"height":240},"background":[0.1,0.2,0.3],)"
          R"("ambient":{"up":[0,1,0],"sky":[0.25,0.3,0.4],"ground":[0.1,0.08,0.06]},)"
          R"("lights":[{"position":[0,10,0],"color":[1,1,1],"radius":0.3},{"position":[5,5,5]}])"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->spheres.size(), 1u);
  EXPECT_EQ(r->materials[r->spheres[0].material].cls, MaterialClass::Dielectric);
  EXPECT_FLOAT_EQ(r->materials[r->spheres[0].material].absorption.z, 0.6f);
  ASSERT_EQ(r->meshes.size(), 3u);
  EXPECT_EQ(r->meshes[0].positions[1], glm::vec3(12, 0, 0));  // translate * scale
  EXPECT_EQ(r->materials[r->meshes[1].material].name, "default");
  EXPECT_EQ(r->meshes[1].uvs.size(), 4u);
  EXPECT_EQ(r->meshes[2].indices.size(), 12u);
  EXPECT_EQ(r->materials[r->meshes[2].material].cls, MaterialClass::Metal);
  EXPECT_TRUE(r->hasCamera);
  EXPECT_FLOAT_EQ(r->camera.fovY, 40.0f);
  EXPECT_EQ(r->width, 320);
  EXPECT_FLOAT_EQ(r->lights[0].radius, 0.3f);
  EXPECT_EQ(r->lights[1].color, glm::vec3(1.0f));
  EXPECT_FLOAT_EQ(r->ambient.ground.y, 0.08f);
}

TEST(SceneJson, BoxFacesPointOutwards) {
  auto r = loadJson("box.json", scene(R"({"type":"box","min":[-1,-1,-1],"max":[1,1,1]})"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const whitted::Mesh& m = r->meshes[0];
  for (const glm::uvec3& t : m.indices) {
    glm::vec3 a = m.positions[t.x], b = m.positions[t.y], c = m.positions[t.z];
    EXPECT_GT(glm::dot(glm::cross(b - a, c - a), (a + b + c) / 3.0f), 0.0f);
  }
}

TEST(SceneJson, MeshFilesKeepOrOverrideMaterials) {
  fs::path box = scenes() / "gltf" / "Box" / "Box.glb";
  fs::path balls = scenes() / "spd" / "balls_s1.nff";
  std::string text = scene(R"({"type":"mesh","file":")" + box.string() +
                           R"(","transform":{"rotate":[0,1,0,90],"translate":[0,5,0]}},)"
                           R"({"type":"mesh","file":")" +
                           box.string() +
                           R"(","material":"red"},)"
                           R"({"type":"mesh","file":")" +
                           balls.string() + R"(","transform":{"scale":2}})");
  auto r = loadJson("mesh.json", text);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->triangleCount(), 12u + 12u + 2u);
  EXPECT_EQ(r->spheres.size(), 10u);
  EXPECT_FLOAT_EQ(r->spheres[0].radius, 1.0f);  // 0.5 scaled by 2
  EXPECT_EQ(r->materials[r->meshes[1].material].name, "red");
  EXPECT_NE(r->materials[r->meshes[0].material].name, "red");
  for (const glm::vec3& p : r->meshes[0].positions) EXPECT_NEAR(p.y, 5.0f, 0.5f + 1e-5f);
  // Relative paths resolve against the scene file's directory.
  fs::copy_file(box, tempDir() / "rel_box.glb", fs::copy_options::overwrite_existing);
  auto rel = loadJson("rel.json", scene(R"({"type":"mesh","file":"rel_box.glb"})"));
  EXPECT_TRUE(rel.ok()) << rel.error().message;
  fs::remove(tempDir() / "rel_box.glb");
  // Non-uniform scale on spheres is refused.
  expectError("nonuniform.json",
              scene(R"({"type":"mesh","file":")" + balls.string() + R"(","transform":{"scale":[1,2,1]}})"),
              "uniform scale");
}

TEST(SceneJson, TexturedMaterial) {
  fs::path png = whitted::test::sampleScenes() / "gltf" / "BoxTextured" / "glTF" / "CesiumLogoFlat.png";
  if (!fs::exists(png)) GTEST_SKIP() << whitted::test::sampleScenesAbsent(png);
  auto r = loadJson(
      "tex.json",
      R"({"materials":{"logo":{"class":"diffuse","texture":")" + png.string() +
          R"("}},"objects":[{"type":"quad","corner":[0,0,0],"edge1":[1,0,0],"edge2":[0,1,0],"material":"logo"}]})");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->textures.size(), 1u);
  EXPECT_EQ(r->textures[0].width, 256);
  EXPECT_EQ(r->materials[0].texture, 0);
}

TEST(SceneJson, BadInputsAreErrorsNamingFileAndPath) {
  expectError("typo.json", scene(R"({"type":"sphere","centre":[0,0,0],"radius":1})"), "objects[0].centre");
  expectError("topkey.json", R"({"objetcs":[]})", "unknown key 'objetcs'");
  expectError("class.json", R"({"materials":{"x":{"class":"plastic"}},"objects":[]})", "materials.x.class");
  expectError(
      "undef.json",
      scene(
          R"({"type":"sphere","center":[0,0,0],"radius":1},{"type":"sphere","center":[0,0,0],"radius":1,"material":"gold"})"),
      "objects[1].material: undefined material 'gold'");
  expectError("numstr.json", scene(R"({"type":"sphere","center":[0,0,0],"radius":1,"material":3})"),
              "objects[0].material: expected a string");
  expectError("negrad.json", scene(R"({"type":"sphere","center":[0,0,0],"radius":-1})"), "objects[0].radius");
  expectError("index.json",
              scene(R"({"type":"triangles","positions":[[0,0,0],[1,0,0],[0,1,0]],"indices":[0,1,3]})"),
              "objects[0].indices[2]");
  expectError("nan.json", scene(R"({"type":"sphere","center":[0,NaN,0],"radius":1})"), "invalid JSON");
  expectError("big.json", scene(R"({"type":"sphere","center":[0,1e39,0],"radius":1})"),
              "objects[0].center[1]");
  expectError("trunc.json", scene(R"({"type":"sphere","center":[0,0,0],"radius":1})").substr(0, 60),
              "invalid JSON");
  expectError(
      "camera.json",
      scene(R"({"type":"sphere","center":[0,0,0],"radius":1})", R"(,"camera":{"from":[0,0,5],"at":[0,0,5]})"),
      "coincide");
  expectError("camup.json",
              scene(R"({"type":"sphere","center":[0,0,0],"radius":1})",
                    R"(,"camera":{"from":[0,0,5],"at":[0,0,0],"up":[0,0,2]})"),
              "parallel");
  expectError("fov.json",
              scene(R"({"type":"sphere","center":[0,0,0],"radius":1})",
                    R"(,"camera":{"from":[0,0,5],"at":[0,0,0],"fov":180})"),
              "field of view");
  expectError("nomesh.json", scene(R"({"type":"mesh","file":"no_such_mesh.glb"})"), "no_such_mesh.glb");
  expectError("notex.json",
              R"({"materials":{"t":{"class":"diffuse","texture":"no_such_tex.png"}},"objects":[]})",
              "no_such_tex.png");
  expectError("classkey.json", R"({"materials":{"m":{"class":"metal","kd":[1,1,1]}},"objects":[]})",
              "materials.m.kd");
  expectError("deep.json", std::string(50000, '[') + std::string(50000, ']'), "nested");
  expectError("type.json", scene(R"({"type":"cylinder"})"), "objects[0].type");
}

TEST(SceneJson, CommittedScenesLoad) {
  for (const char* f : {"default.json", "glass.json", "soft_shadows.json", "cornell.json"}) {
    auto r = whitted::loadScene((scenes() / f).string());
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_TRUE(r->hasCamera) << f;
    EXPECT_FALSE(r->lights.empty()) << f;
    EXPECT_LT(r->triangleCount() + r->spheres.size(), 100u) << f;
  }
  auto d = whitted::loadScene((scenes() / "default.json").string());
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->width, 640);
  EXPECT_EQ(d->height, 480);
  bool classes[4] = {};
  for (const whitted::Sphere& s : d->spheres) classes[static_cast<int>(d->materials[s.material].cls)] = true;
  for (const whitted::Mesh& m : d->meshes) classes[static_cast<int>(d->materials[m.material].cls)] = true;
  for (bool c : classes) EXPECT_TRUE(c);
}

TEST(SceneLoad, ExtensionChoosesLoader) {
  auto r = whitted::loadScene("/nonexistent/scene.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("scene.obj"), std::string::npos);
  EXPECT_NE(r.error().message.find(".obj"), std::string::npos);
  auto missing = whitted::loadScene("/nonexistent/scene.JSON");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("cannot open"), std::string::npos);  // upper case accepted
  auto mem = whitted::loadSceneFromMemory(R"({"objects":[{"type":"sphere","center":[0,0,0],"radius":1}]})",
                                          ".json", "mem.json");
  EXPECT_TRUE(mem.ok()) << mem.error().message;
  auto bad = whitted::loadSceneFromMemory("s 0 0 0", "nff", "mem.nff");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message.rfind("mem.nff: ", 0), 0u);
}

TEST(SceneLoad, ValidateCatchesBrokenScenes) {
  whitted::Scene s;
  s.source = "x";
  s.materials.push_back({});
  s.spheres.push_back({glm::vec3(0), 1.0f, 0});
  EXPECT_TRUE(whitted::validateScene(s).ok());
  s.spheres[0].material = 3;
  EXPECT_FALSE(whitted::validateScene(s).ok());
  s.spheres[0].material = 0;
  whitted::Mesh m;
  m.positions = {glm::vec3(0), glm::vec3(1, 0, 0), glm::vec3(0, 1, 0)};
  m.indices = {glm::uvec3(0, 1, 3)};
  s.meshes.push_back(m);
  auto e = whitted::validateScene(s);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().message.rfind("x: ", 0), 0u);
  s.meshes[0].indices[0].z = 2;
  s.meshes[0].positions[2].x = NAN;
  EXPECT_FALSE(whitted::validateScene(s).ok());
  s.meshes[0].positions[2].x = 0;
  s.hasCamera = true;
  s.camera.fovY = 0.0f;
  EXPECT_FALSE(whitted::validateScene(s).ok());
}

}  // namespace
