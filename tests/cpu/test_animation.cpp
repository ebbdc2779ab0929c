// Animation: the keyframe samplers against values worked by hand, skins and morph targets of
// scenes/anim/skin_morph.gltf against their closed forms, posing a loaded scene again, and the
// bad input of the animation paths (each a one-line error naming the problem).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "render/settings.h"
#include "scene/animation.h"
#include "temp_scene.h"

namespace {

namespace fs = std::filesystem;
using whitted::Interpolation;
using whitted::KeyframeTrack;

fs::path animScenes() { return fs::path(WHITTED_SOURCE_DIR) / "scenes" / "anim"; }

std::vector<float> at(const KeyframeTrack& k, double t) {
  std::vector<float> v(size_t(k.comps));
  whitted::sampleTrack(k, t, v.data());
  return v;
}

TEST(Keyframes, StepHoldsEachKeyUntilTheNext) {
  KeyframeTrack k{{0.0f, 1.0f, 3.0f}, {1, 2, 3}, 1, Interpolation::Step};
  ASSERT_EQ(whitted::trackProblem(k), "");
  EXPECT_EQ(at(k, -5)[0], 1.0f);
  EXPECT_EQ(at(k, 0.0)[0], 1.0f);
  EXPECT_EQ(at(k, 0.999)[0], 1.0f);
  EXPECT_EQ(at(k, 1.0)[0], 2.0f);
  EXPECT_EQ(at(k, 2.9)[0], 2.0f);
  EXPECT_EQ(at(k, 3.0)[0], 3.0f);
  EXPECT_EQ(at(k, 100.0)[0], 3.0f);
}

TEST(Keyframes, LinearInterpolatesComponentwise) {
  KeyframeTrack k{{0.0f, 2.0f}, {0, 10, -4, 2, 20, 4}, 3, Interpolation::Linear};
  std::vector<float> v = at(k, 0.5);
  EXPECT_FLOAT_EQ(v[0], 0.5f);
  EXPECT_FLOAT_EQ(v[1], 12.5f);
  EXPECT_FLOAT_EQ(v[2], -2.0f);
}

TEST(Keyframes, RotationsTakeTheShorterArcAndStayUnit) {
  // 0 and 160 degrees about z, the second key stored negated (the same rotation).
  auto q = [](double deg, double sign) {
    double h = glm::radians(deg) / 2;
    return std::vector<float>{0.0f, 0.0f, float(sign * std::sin(h)), float(sign * std::cos(h))};
  };
  KeyframeTrack k{{0.0f, 1.0f}, {}, 4, Interpolation::Linear, true};
  for (float x : q(0, 1)) k.values.push_back(x);
  for (float x : q(160, -1)) k.values.push_back(x);
  std::vector<float> v = at(k, 0.25);  // 40 degrees along the shorter arc
  std::vector<float> want = q(40, 1);
  double dot = 0;
  for (int c = 0; c < 4; ++c) dot += double(v[size_t(c)]) * want[size_t(c)];
  EXPECT_NEAR(std::fabs(dot), 1.0, 1e-6);
  double len =
      std::sqrt(double(v[0]) * v[0] + double(v[1]) * v[1] + double(v[2]) * v[2] + double(v[3]) * v[3]);
  EXPECT_NEAR(len, 1.0, 1e-6);
}

TEST(Keyframes, CubicSplineIsTheHermiteCurveThroughTheValues) {
  // Keys at 0 and 2: values 1 and 3, out-tangent of the first 4, in-tangent of the second -2.
  KeyframeTrack k{{0.0f, 2.0f}, {9, 1, 4, -2, 3, 9}, 1, Interpolation::CubicSpline};
  ASSERT_EQ(whitted::trackProblem(k), "");
  double s = 0.25, dt = 2.0;
  double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
  double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
  double want = h00 * 1 + h10 * dt * 4 + h01 * 3 + h11 * dt * -2;
  EXPECT_NEAR(at(k, 0.5)[0], want, 1e-6);
  EXPECT_FLOAT_EQ(at(k, 0.0)[0], 1.0f);  // the value, not the in-tangent
  EXPECT_FLOAT_EQ(at(k, 2.0)[0], 3.0f);
}

TEST(Keyframes, MalformedTracksAreNamed) {
  KeyframeTrack k{{0.0f, 1.0f, 1.0f}, {0, 1, 2}, 1};
  EXPECT_NE(whitted::trackProblem(k).find("do not increase"), std::string::npos);
  k.times = {0.0f, std::numeric_limits<float>::quiet_NaN()};
  EXPECT_NE(whitted::trackProblem(k).find("not finite"), std::string::npos);
  k.times = {0.0f, 1.0f};
  EXPECT_NE(whitted::trackProblem(k).find("2 input keys but 3"), std::string::npos);
  k.values = {0.0f, std::numeric_limits<float>::infinity()};
  EXPECT_NE(whitted::trackProblem(k).find("value 1 is not finite"), std::string::npos);
  k.times.clear();
  EXPECT_EQ(whitted::trackProblem(k), "no keyframes");
}

// skin_morph.gltf (tools/make_anim_scenes.py): a bar skinned to two joints under a root at
// (-2, 0.6, 0), joint 1 two units along joint 0's x; at t = 1 joint 0 turns 20 degrees about
// z and joint 1 60 degrees. The skinned node's own translation (5, 5, 5) must not apply.
TEST(Skins, VerticesFollowTheirJointsAndIgnoreTheSkinnedNode) {
  auto s = whitted::loadScene((animScenes() / "skin_morph.gltf").string(), {.time = 1.0});
  ASSERT_TRUE(s) << s.error().message;
  const whitted::Mesh* bar = nullptr;
  for (const whitted::Mesh& m : s->meshes)
    if (m.name.rfind("bar", 0) == 0) bar = &m;
  ASSERT_NE(bar, nullptr);
  auto rotZ = [](double deg) { return glm::rotate(glm::dmat4(1.0), glm::radians(deg), glm::dvec3(0, 0, 1)); };
  glm::dmat4 j0 = glm::translate(glm::dmat4(1.0), glm::dvec3(-2, 0.6, 0)) * rotZ(20);
  glm::dmat4 j1 = j0 * glm::translate(glm::dmat4(1.0), glm::dvec3(2, 0, 0)) * rotZ(60);
  glm::dmat4 ibm0 = glm::translate(glm::dmat4(1.0), glm::dvec3(2, -0.6, 0));
  glm::dmat4 ibm1 = glm::translate(glm::dmat4(1.0), glm::dvec3(0, -0.6, 0));
  // Ring 0 (x = 0) is all joint 0, ring 8 (x = 4) all joint 1, ring 4 (x = 2) half and half.
  const glm::dvec3 rest[3] = {{0, -0.25, -0.25}, {4, -0.25, -0.25}, {2, -0.25, -0.25}};
  const size_t vertex[3] = {0, 32, 16};
  for (int i = 0; i < 3; ++i) {
    glm::dvec4 p(rest[i], 1.0);
    glm::dvec4 a = j0 * ibm0 * p, b = j1 * ibm1 * p;
    glm::dvec3 want = i == 0 ? glm::dvec3(a) : i == 1 ? glm::dvec3(b) : glm::dvec3(0.5 * a + 0.5 * b);
    glm::vec3 got = bar->positions[vertex[i]];
    EXPECT_NEAR(got.x, want.x, 1e-5) << "vertex " << vertex[i];
    EXPECT_NEAR(got.y, want.y, 1e-5) << "vertex " << vertex[i];
    EXPECT_NEAR(got.z, want.z, 1e-5) << "vertex " << vertex[i];
  }
}

// The morph quad: weights (0.2, 0) in the file, animated (0, 0) -> (1, 0.5) -> (0.3, 1); its
// centre vertex rests at y = 0.3 and the targets lift it 0.5 and 1.2.
TEST(Morphs, TargetsAddTheirWeightedOffsets) {
  auto centreY = [](const whitted::LoadOptions& o) {
    auto s = whitted::loadScene((animScenes() / "skin_morph.gltf").string(), o);
    EXPECT_TRUE(s) << s.error().message;
    for (const whitted::Mesh& m : s->meshes)
      if (m.name.rfind("morph_quad", 0) == 0) return m.positions[4].y;
    return -1.0f;
  };
  EXPECT_NEAR(centreY({.time = 1.0}), 0.3 + 1.0 * 0.5 + 0.5 * 1.2, 1e-6);
  EXPECT_NEAR(centreY({.time = 1.5}), 0.3 + 0.65 * 0.5 + 0.75 * 1.2, 1e-6);
  // Only the bending animation plays: the mesh's own weights (0.2, 0) hold.
  EXPECT_NEAR(centreY({.time = 1.0, .animationName = "bend"}), 0.3 + 0.2 * 0.5, 1e-6);
}

TEST(Animator, PosingALoadedSceneEqualsLoadingItAtThatTime) {
  const std::string path = (animScenes() / "trs.gltf").string();
  auto a = whitted::loadScene(path, {});
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(a->animator);
  EXPECT_EQ(a->animator->start, 0.0);
  EXPECT_EQ(a->animator->end, 2.0);
  EXPECT_EQ(a->animator->names.size(), 2u);
  for (double t : {0.4, 1.3, 2.7}) {
    ASSERT_TRUE(a->animator->pose(*a, t));
    auto b = whitted::loadScene(path, {.time = t});
    ASSERT_TRUE(b) << b.error().message;
    ASSERT_EQ(a->meshes.size(), b->meshes.size());
    for (size_t i = 0; i < a->meshes.size(); ++i) EXPECT_EQ(a->meshes[i].positions, b->meshes[i].positions);
    EXPECT_EQ(a->camera.from, b->camera.from);
    EXPECT_EQ(a->camera.at, b->camera.at);
    EXPECT_EQ(a->lights[0].position, b->lights[0].position);
    EXPECT_EQ(a->time, t);
  }
}

TEST(Animator, CameraUnderAnAnimatedNodeMoves) {
  const std::string path = (animScenes() / "trs.gltf").string();
  auto a = whitted::loadScene(path, {.time = 0.0});
  auto b = whitted::loadScene(path, {.time = 1.0});
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(a->camera.from.x, 0.0f, 1e-6);
  EXPECT_NEAR(b->camera.from.x, 1.5f, 1e-6);
  EXPECT_NEAR(b->camera.from.y, 3.0f, 1e-6);
}

TEST(Animator, StaticScenesHaveNone) {
  auto s = whitted::loadScene((fs::path(WHITTED_SOURCE_DIR) / "scenes" / "default.json").string(), {});
  ASSERT_TRUE(s);
  EXPECT_FALSE(s->animator);
  whitted::RenderSettings rs;
  EXPECT_TRUE(whitted::poseSceneFor(*s, 3.0, rs));
  EXPECT_EQ(s->time, 3.0);
}

// ---- Bad input: trs.gltf / skin_morph.gltf edited, each edit a one-line error.

nlohmann::json sceneJson(const char* name) {
  std::ifstream in(animScenes() / name);
  return nlohmann::json::parse(in);
}

// Adds a buffer (an external .bin beside the temporary file) of floats and an accessor of
// them; returns the accessor's index.
int addFloats(nlohmann::json& doc, const std::vector<float>& v, const char* type, std::string& binBytes) {
  binBytes.assign(reinterpret_cast<const char*>(v.data()), v.size() * 4);
  doc["buffers"].push_back({{"byteLength", binBytes.size()}, {"uri", "extra.bin"}});
  doc["bufferViews"].push_back({{"buffer", doc["buffers"].size() - 1}, {"byteLength", binBytes.size()}});
  size_t comps = std::string(type) == "VEC3" ? 3 : 1;
  doc["accessors"].push_back({{"bufferView", doc["bufferViews"].size() - 1},
                              {"componentType", 5126},
                              {"count", v.size() / comps},
                              {"type", type}});
  return static_cast<int>(doc["accessors"].size()) - 1;
}

std::string loadError(const nlohmann::json& doc, const std::string& bin = "",
                      const whitted::LoadOptions& o = {}) {
  std::unique_ptr<whitted::test::TempFile> extra;
  if (!bin.empty()) extra = std::make_unique<whitted::test::TempFile>("whitted_anim", "extra.bin", bin);
  auto r = whitted::test::loadSceneText("whitted_anim", "bad.gltf", doc.dump(), o);
  if (r) return "";
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("bad.gltf"), std::string::npos) << r.error().message;
  return r.error().message;
}

#define EXPECT_ERROR(doc, bin, text)                                    \
  do {                                                                  \
    std::string e = loadError(doc, bin);                                \
    EXPECT_NE(e.find(text), std::string::npos) << "got: '" << e << "'"; \
  } while (0)

TEST(AnimationInput, SamplerCountsMustAgree) {
  nlohmann::json d = sceneJson("trs.gltf");
  d["animations"][0]["samplers"][0]["input"] =
      d["animations"][0]["samplers"][1]["input"];  // 4 keys, 3 values
  EXPECT_ERROR(d, "", "the sampler has 4 input keys but 3 output values");
}

TEST(AnimationInput, TimesMustIncreaseAndKeysBeFinite) {
  std::string bin;
  nlohmann::json d = sceneJson("trs.gltf");
  d["animations"][0]["samplers"][0]["input"] = addFloats(d, {0.0f, 2.0f, 1.0f}, "SCALAR", bin);
  EXPECT_ERROR(d, bin, "keyframe times do not increase");
  d = sceneJson("trs.gltf");
  d["animations"][0]["samplers"][0]["input"] =
      addFloats(d, {0.0f, std::numeric_limits<float>::quiet_NaN(), 2.0f}, "SCALAR", bin);
  EXPECT_ERROR(d, bin, "keyframe time 1 is not finite");
  d = sceneJson("trs.gltf");
  float nan = std::numeric_limits<float>::quiet_NaN();
  d["animations"][0]["samplers"][0]["output"] = addFloats(d, {0, 0, 0, 1, nan, 1, 0, 0, 0}, "VEC3", bin);
  EXPECT_ERROR(d, bin, "keyframe value 1 is not finite");
}

TEST(AnimationInput, IndicesOutOfRange) {
  nlohmann::json d = sceneJson("trs.gltf");
  d["animations"][0]["channels"][0]["target"]["node"] = 99;
  EXPECT_ERROR(d, "", "target node 99 does not exist");
  d = sceneJson("trs.gltf");
  d["animations"][0]["channels"][0]["sampler"] = 7;
  EXPECT_ERROR(d, "", "sampler 7 does not exist");
  d = sceneJson("trs.gltf");
  d["animations"][0]["samplers"][0]["output"] = 999;
  EXPECT_ERROR(d, "", "accessor 999 does not exist");
  d = sceneJson("trs.gltf");
  d["animations"][0]["samplers"][0]["interpolation"] = "QUADRATIC";
  EXPECT_ERROR(d, "", "unknown interpolation 'QUADRATIC'");
}

TEST(AnimationInput, AnimatedMatrixNodesAreRefused) {
  nlohmann::json d = sceneJson("trs.gltf");
  d["nodes"][1].erase("translation");
  d["nodes"][1]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_ERROR(d, "", "has a matrix and cannot be animated");
}

TEST(AnimationInput, SkinsNeedTheirMatricesAndJoints) {
  nlohmann::json d = sceneJson("skin_morph.gltf");
  int ibm = d["skins"][0]["inverseBindMatrices"];
  d["accessors"][size_t(ibm)]["count"] = 1;
  EXPECT_ERROR(d, "", "1 inverse bind matrices for 2 joints");
  d = sceneJson("skin_morph.gltf");
  d["skins"][0]["joints"] = {3};
  d["accessors"][size_t(ibm)]["count"] = 1;
  EXPECT_ERROR(d, "", "names joint 1, skin 0 has 1");
  d = sceneJson("skin_morph.gltf");
  d["skins"][0]["joints"] = {3, 40};
  EXPECT_ERROR(d, "", "joint node 40 does not exist");
  d = sceneJson("skin_morph.gltf");
  d["nodes"][1]["skin"] = 5;
  EXPECT_ERROR(d, "", "skin 5 does not exist");
  d = sceneJson("skin_morph.gltf");
  d["meshes"][1]["primitives"][0]["attributes"].erase("WEIGHTS_0");
  EXPECT_ERROR(d, "", "JOINTS_0 without WEIGHTS_0");
}

TEST(AnimationInput, MorphWeightsMatchTheTargets) {
  nlohmann::json d = sceneJson("skin_morph.gltf");
  d["meshes"][2]["weights"] = {0.5};
  // (with the morph animation playing, its weights would stand in for the mesh's)
  std::string e = loadError(d, "", {.animationName = "bend"});
  EXPECT_NE(e.find("1 morph weights for 2 targets"), std::string::npos) << e;
}

TEST(AnimationInput, UnknownAnimationsAreListed) {
  nlohmann::json d = sceneJson("trs.gltf");
  auto r = whitted::test::loadSceneText("whitted_anim", "bad.gltf", d.dump(), {.animationName = "walk"});
  ASSERT_FALSE(r);
  EXPECT_NE(
      r.error().message.find("no animation is named 'walk' (the file's animations: 0 'objects', 1 'camera')"),
      std::string::npos)
      << r.error().message;
  r = whitted::test::loadSceneText("whitted_anim", "bad.gltf", d.dump(), {.animation = 2});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("animation 2 does not exist"), std::string::npos) << r.error().message;
}

}  // namespace

// ---- JSON motion.

namespace {

std::string withObjects(const std::string& objects, const std::string& lights = "[]") {
  return R"({"lights": )" + lights + R"(, "materials": {"m": {"class": "diffuse"}}, "objects": [)" + objects +
         "]}";
}

whitted::Result<whitted::Scene> load(const std::string& text, double t) {
  return whitted::test::loadSceneText("whitted_anim", "motion.json", text, {.time = t});
}

TEST(JsonMotion, BounceIsBallisticAndPeriodic) {
  const std::string text = withObjects(
      R"({"type": "sphere", "center": [1, 0.5, 0], "radius": 0.5, "material": "m",
          "motion": {"bounce": {"height": 2, "period": 1, "phase": 0.25}}})");
  for (double t : {0.0, 0.25, 0.5, 1.75, -0.6}) {
    auto s = load(text, t);
    ASSERT_TRUE(s) << s.error().message;
    double x = std::fmod(t + 0.25, 1.0);
    if (x < 0) x += 1.0;
    EXPECT_NEAR(s->spheres[0].center.y, 0.5 + 4 * 2 * x * (1 - x), 1e-5) << "t = " << t;
    EXPECT_FLOAT_EQ(s->spheres[0].center.x, 1.0f);
  }
  auto s = load(text, 0.0);
  ASSERT_TRUE(s->animator);
  EXPECT_TRUE(std::isinf(s->animator->end));
  // Gravity instead of the period: p = 2 sqrt(2 h / g), the top reached at p / 2.
  auto g = load(withObjects(R"({"type": "sphere", "center": [0, 1, 0], "radius": 1, "material": "m",
                                "motion": {"bounce": {"height": 4.905, "gravity": 9.81}}})"),
                1.0);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_NEAR(g->spheres[0].center.y, 1.0 + 4.905, 1e-4);
}

TEST(JsonMotion, KeyframesMoveTurnAndScaleAboutThePivot) {
  const std::string text = withObjects(
      R"({"type": "box", "min": [-1, -1, -1], "max": [1, 1, 1], "material": "m",
          "motion": {"translate": {"times": [0, 2], "values": [[0, 0, 0], [4, 0, 0]]},
                     "rotate": {"times": [0, 2], "values": [[0, 0, 1, 0], [0, 0, 1, 180]]},
                     "scale": {"times": [0, 1], "values": [1, 3], "interpolation": "step"}}})",
      R"([{"position": [0, 5, 0], "motion": {"translate": {"times": [0, 1], "values": [[0, 0, 0], [0, 0, 2]]}}}])");
  auto s = load(text, 1.0);  // translate 2, rotate 90 degrees about z, scale 3 (step)
  ASSERT_TRUE(s) << s.error().message;
  glm::vec3 lo(1e9f), hi(-1e9f);
  for (const glm::vec3& p : s->meshes[0].positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  EXPECT_NEAR(lo.x, 2 - 3, 1e-5);
  EXPECT_NEAR(hi.x, 2 + 3, 1e-5);
  EXPECT_NEAR(hi.z, 3, 1e-5);
  EXPECT_NEAR(s->lights[0].position.z, 2.0f, 1e-6);
  EXPECT_EQ(s->animator->end, 2.0);
}

TEST(JsonMotion, BadMotionIsNamed) {
  auto expectError = [](const std::string& motion, const std::string& want) {
    auto s = load(
        withObjects(R"({"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "m", "motion": )" +
                    motion + "}"),
        0.0);
    ASSERT_FALSE(s) << motion;
    EXPECT_NE(s.error().message.find(want), std::string::npos) << s.error().message;
    EXPECT_EQ(s.error().message.find('\n'), std::string::npos);
  };
  expectError(R"({"translate": {"times": [0, 0], "values": [[0,0,0], [1,0,0]]}})",
              "objects[0].motion.translate: keyframe times do not increase");
  expectError(R"({"translate": {"times": [0, 1], "values": [[0,0,0]]}})", "2 input keys but 1 output values");
  expectError(R"({"scale": {"times": [0, 1], "values": [1, [1, 2, 1]]}})", "spheres need a uniform scale");
  expectError(R"({"bounce": {"height": 1}})", "give one of period and gravity");
  expectError(R"({"bounce": {"height": -1, "period": 1}})", "height: must be > 0");
  expectError(R"({"spin": 1})", "objects[0].motion.spin: unknown key 'spin'");
  expectError(R"({"rotate": {"times": [0], "values": [[0, 0, 0, 90]]}})", "zero rotation axis");
  expectError(R"({"translate": {"times": [0], "values": [[0,0,0]], "interpolation": "bezier"}})",
              "unknown interpolation 'bezier'");
}

TEST(JsonMotion, TheBouncingBallsSceneMoves) {
  const std::string path = (fs::path(WHITTED_SOURCE_DIR) / "scenes" / "bouncing_balls.json").string();
  auto a = whitted::loadScene(path, {.time = 0.0});
  auto b = whitted::loadScene(path, {.time = 0.4});
  ASSERT_TRUE(a && b);
  ASSERT_TRUE(a->animator);
  ASSERT_EQ(a->spheres.size(), b->spheres.size());
  for (size_t i = 0; i < a->spheres.size(); ++i)
    EXPECT_NE(a->spheres[i].center, b->spheres[i].center) << "sphere " << i;
}

}  // namespace
