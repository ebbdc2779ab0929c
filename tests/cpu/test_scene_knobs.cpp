// The scene knobs of the command line (--scene, --camera, --background, --light-radius):
// parsing and ranges (applyKnob) and their effect on the loaded scene (loadSceneFor).
#include <gtest/gtest.h>

#include <filesystem>

#include "render/settings.h"
#include "sample_scenes.h"

namespace {

namespace fs = std::filesystem;

whitted::Status knob(whitted::RenderSettings& s, const std::string& flag, const std::string& v) {
  bool known = false;
  whitted::Status st = whitted::applyKnob(s, flag, v, &known);
  EXPECT_TRUE(known) << flag;
  return st;
}

TEST(SceneKnobs, ParseIndicesNamesColoursAndRadii) {
  whitted::RenderSettings s;
  ASSERT_TRUE(knob(s, "--scene", "2").ok());
  EXPECT_EQ(s.scene.gltfScene, 2);
  EXPECT_TRUE(s.scene.gltfSceneName.empty());
  ASSERT_TRUE(knob(s, "--scene", "Night 2").ok());  // not all digits: a name
  EXPECT_EQ(s.scene.gltfSceneName, "Night 2");
  EXPECT_EQ(s.scene.gltfScene, -1);
  ASSERT_TRUE(knob(s, "--camera", "0").ok());
  EXPECT_TRUE(s.scene.cameraChosen);
  EXPECT_EQ(s.scene.gltfCamera, 0);
  ASSERT_TRUE(knob(s, "--camera", "Tele").ok());
  EXPECT_EQ(s.scene.gltfCameraName, "Tele");
  ASSERT_TRUE(knob(s, "--background", "0.1,0.2,0.3").ok());
  EXPECT_EQ(*s.scene.background, glm::vec3(0.1f, 0.2f, 0.3f));
  EXPECT_FALSE(s.scene.backgroundSky);
  ASSERT_TRUE(knob(s, "--background", "sky").ok());
  EXPECT_TRUE(s.scene.backgroundSky);
  EXPECT_FALSE(s.scene.background);
  ASSERT_TRUE(knob(s, "--light-radius", "0.25").ok());
  EXPECT_FLOAT_EQ(*s.scene.lightRadius, 0.25f);
  ASSERT_TRUE(knob(s, "--light-radius", "0").ok());
  EXPECT_EQ(whitted::describe(s.scene), "scene 'Night 2', camera 'Tele', background sky, light-radius 0");
  EXPECT_EQ(whitted::describe(whitted::SceneOverride{}), "");

  for (auto [flag, value] :
       std::initializer_list<std::pair<const char*, const char*>>{{"--scene", ""},
                                                                  {"--scene", "99999999999"},
                                                                  {"--camera", ""},
                                                                  {"--background", "1,2"},
                                                                  {"--background", "-1,0,0"},
                                                                  {"--background", "nan,0,0"},
                                                                  {"--background", "grey"},
                                                                  {"--light-radius", "-0.5"},
                                                                  {"--light-radius", "inf"},
                                                                  {"--light-radius", "nan"},
                                                                  {"--light-radius", "x"}}) {
    whitted::RenderSettings t;
    whitted::Status st = knob(t, flag, value);
    ASSERT_FALSE(st.ok()) << flag << " " << value;
    EXPECT_EQ(st.error().message.rfind(flag, 0), 0u) << st.error().message;  // names the flag
  }
}

TEST(SceneKnobs, LoadSceneForAppliesThem) {
  const std::string json = std::string(WHITTED_SOURCE_DIR) + "/scenes/default.json";
  const std::string glb = std::string(WHITTED_SOURCE_DIR) + "/scenes/gltf/Box/Box.glb";
  whitted::RenderSettings s;
  auto plain = whitted::loadSceneFor(json, s);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  ASSERT_TRUE(knob(s, "--background", "0.5,0.25,0").ok());
  ASSERT_TRUE(knob(s, "--light-radius", "0.125").ok());
  auto r = whitted::loadSceneFor(json, s);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->background, glm::vec3(0.5f, 0.25f, 0.0f));
  EXPECT_FALSE(r->backgroundSky);
  ASSERT_EQ(r->lights.size(), plain->lights.size());
  for (size_t i = 0; i < r->lights.size(); ++i)  // only the radius-0 lights change
    EXPECT_FLOAT_EQ(r->lights[i].radius, plain->lights[i].radius == 0.0f ? 0.125f : plain->lights[i].radius);

  // glTF: the sky by default, a colour when asked.
  whitted::RenderSettings g;
  auto box = whitted::loadSceneFor(glb, g);
  ASSERT_TRUE(box.ok()) << box.error().message;
  EXPECT_TRUE(box->backgroundSky);
  ASSERT_TRUE(knob(g, "--background", "1,1,1").ok());
  auto white = whitted::loadSceneFor(glb, g);
  ASSERT_TRUE(white.ok()) << white.error().message;
  EXPECT_FALSE(white->backgroundSky);
  EXPECT_EQ(white->background, glm::vec3(1.0f));
  whitted::RenderSettings sky;
  ASSERT_TRUE(knob(sky, "--background", "sky").ok());
  auto jsky = whitted::loadSceneFor(json, sky);
  ASSERT_TRUE(jsky.ok()) << jsky.error().message;
  EXPECT_TRUE(jsky->backgroundSky);

  // Choosing within a file that is not glTF, or a camera the file lacks: errors naming it.
  whitted::RenderSettings c;
  ASSERT_TRUE(knob(c, "--camera", "1").ok());
  auto notGltf = whitted::loadSceneFor(json, c);
  ASSERT_FALSE(notGltf.ok());
  EXPECT_NE(notGltf.error().message.find("default.json: --camera"), std::string::npos)
      << notGltf.error().message;
  whitted::RenderSettings c0;
  ASSERT_TRUE(knob(c0, "--camera", "0").ok());
  auto noCamera = whitted::loadSceneFor(glb, c0);
  ASSERT_FALSE(noCamera.ok());
  EXPECT_NE(noCamera.error().message.find("Box.glb"), std::string::npos) << noCamera.error().message;
  whitted::RenderSettings sc;
  ASSERT_TRUE(knob(sc, "--scene", "nope").ok());
  auto noScene = whitted::loadSceneFor(glb, sc);
  ASSERT_FALSE(noScene.ok());
  EXPECT_NE(noScene.error().message.find("'nope'"), std::string::npos) << noScene.error().message;

  // Cameras.gltf: one perspective camera (index 0) and one orthographic (skipped).
  fs::path cameras = whitted::test::sampleScenes() / "gltf/Cameras/glTF/Cameras.gltf";
  if (!fs::exists(cameras)) GTEST_SKIP() << whitted::test::sampleScenesAbsent(cameras);
  auto first = whitted::loadSceneFor(cameras.string(), c0);
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_TRUE(first->hasCamera);
  auto none = whitted::loadSceneFor(cameras.string(), c);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("camera 1 does not exist"), std::string::npos) << none.error().message;
}

}  // namespace
