// Robustness at the extremes of scale and position (issue 7, docs/robustness.md): the default
// scene scaled by 1e-4 .. 1e4 and moved 1e3 .. 1e6 from the origin, compared with itself at
// scale 1 at the origin; a closed room lit from outside (no light may leak in); spheres of
// radius 1e-5 and 1e5.
//
// Every test prints one line per case, "ROBUST<TAB>case<TAB>PASS|FAIL|INFO<TAB>measured<TAB>
// what makes it hold", which tools/robustness_report.sh turns into the table of
// docs/robustness.md. Images are small (64x48) to keep the suite fast on lavapipe.
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "robust_util.h"

namespace {

using whitted::AmbientMode;
using whitted::Camera;
using whitted::compareImages;
using whitted::findNonFinite;
using whitted::Image;
using whitted::Light;
using whitted::Material;
using whitted::MaterialClass;
using whitted::RenderSettings;
using whitted::Scene;
using whitted::ShadowMode;
using whitted::Sphere;
using whitted::test::renderScene;

using RobustScale = whitted::test::GpuTest;
using RobustPosition = whitted::test::GpuTest;
using RobustSphere = whitted::test::GpuTest;

const std::string kRoot = WHITTED_SOURCE_DIR;

using whitted::test::fmt;
using whitted::test::nonFiniteIn;
using whitted::test::report;

Scene defaultScene() {
  auto s = whitted::loadScene(kRoot + "/scenes/default.json");
  if (!s) throw std::runtime_error(s.error().message);
  Scene scene = std::move(s.value());
  scene.width = 64;
  scene.height = 48;
  return scene;
}

// p' = s p + t for every point; light radii and sphere radii scale by s, extinction by 1/s
// (Beer's law exp(-kappa x) is then invariant). Computed in double, rounded once to float.
Scene transformed(Scene scene, double s, glm::dvec3 t) {
  auto map = [&](glm::vec3 p) { return glm::vec3(glm::dvec3(p) * s + t); };
  for (whitted::Mesh& m : scene.meshes)
    for (glm::vec3& p : m.positions) p = map(p);
  for (Sphere& sp : scene.spheres) sp.center = map(sp.center), sp.radius = float(sp.radius * s);
  for (Light& l : scene.lights) l.position = map(l.position), l.radius = float(l.radius * s);
  for (Material& m : scene.materials) m.absorption = glm::vec3(glm::dvec3(m.absorption) / s);
  scene.camera.from = map(scene.camera.from);
  scene.camera.at = map(scene.camera.at);
  return scene;
}

// Pixels whose largest channel differs by more than 0.1: acne and leaks show as many of them,
// a silhouette that moves by a pixel as a few.
int badPixels(const Image& a, const Image& b) {
  int n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      float m = 0.0f;
      for (int c = 0; c < 3; ++c) m = std::fmax(m, std::fabs(a.at(x, y)[c] - b.at(x, y)[c]));
      n += m > 0.1f;
    }
  return n;
}

// ---- 1. Scale: the default scene (spheres, meshes, glass, soft shadows, all four classes)
// uniformly scaled gives the same image.
TEST_F(RobustScale, DefaultSceneIsScaleInvariant) {
  Scene base = defaultScene();
  RenderSettings rs;
  auto ref = renderScene(base, rs, true);
  ASSERT_EQ(nonFiniteIn(ref.out), "");
  for (double s : {1e-4, 1e-2, 1e2, 1e4}) {
    auto r = renderScene(transformed(base, s, glm::dvec3(0.0)), rs, true);
    std::string nf = nonFiniteIn(r.out);
    auto e = compareImages(r.out.color, ref.out.color);
    int bad = badPixels(r.out.color, ref.out.color);
    bool ok = nf.empty() && e.psnr >= 40.0 && bad <= 4;
    EXPECT_TRUE(ok) << "scale " << s << ": PSNR " << e.psnr << " dB, " << bad << " pixels off by > 0.1 "
                    << nf;
    report(fmt("scale x%g (default scene)", s), ok ? "PASS" : "FAIL",
           fmt("PSNR %.1f dB, max |diff| %.3g, %d px > 0.1", e.psnr, e.maxAbs, bad) +
               (nf.empty() ? "" : ", " + nf),
           "offset policy scaled by sceneScale; floor offset scale*2^-20");
  }
}

// ---- 2. Distance from the origin: the scene and its camera moved by |t| along a skew axis.
// compileScene rebases a scene that is far from the origin for its size on its bounds centre
// (device coordinates relative to it, the camera moved alike in Renderer::frameFor), so the
// image holds 40 dB out to 1e5. This scene is built in code in float world coordinates, so at
// 1e6 they are rounded to 1/16 before whitted sees them; files go through the loaders, which
// keep far scenes precise (FarSceneFileKeepsItsPrecision below).
TEST_F(RobustPosition, DefaultSceneFarFromTheOrigin) {
  Scene base = defaultScene();
  RenderSettings rs;
  auto ref = renderScene(base, rs, true);
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1.0, 0.6, -0.8));
  for (double d : {1e3, 1e5, 1e6}) {
    Scene moved = transformed(base, 1.0, d * axis);
    auto r = renderScene(moved, rs, true);
    std::string nf = nonFiniteIn(r.out);
    auto e = compareImages(r.out.color, ref.out.color);
    EXPECT_EQ(nf, "") << "offset " << d;
    EXPECT_GT(glm::length(r.compiled.origin), 0.5 * d) << "the far scene was not rebased";
    bool required = d <= 1e5 ? e.psnr >= 40.0 : true;
    EXPECT_TRUE(required) << "offset " << d << ": PSNR " << e.psnr;
    report(
        fmt("translated by %g", d), !nf.empty() || !required ? "FAIL" : (e.psnr >= 40.0 ? "PASS" : "INFO"),
        fmt("PSNR %.1f dB, %d px > 0.1", e.psnr, badPixels(r.out.color, ref.out.color)),
        d <= 1e3
            ? "256-ULP integer offset (Waechter & Binder)"
            : "rebased on the bounds centre (compileScene); at 1e6 the in-code scene's own float rounding");
  }
}

// ---- 2b. Far from the origin, from a file: scenes/default.json with every world position moved
// by |t| along a skew axis (objects with a transform through its translation), loaded by the
// JSON loader. The loaders compute world coordinates in double and keep them relative to
// Scene::origin, so nothing is rounded at the far position; before, the file's coordinates
// became floats first (28-34 dB at 1e6).
nlohmann::json movedJson(nlohmann::json j, const glm::dvec3& t) {
  auto shift = [&](nlohmann::json& v) {
    for (int k = 0; k < 3; ++k) v[k] = v[k].get<double>() + t[k];
  };
  shift(j["camera"]["from"]);
  shift(j["camera"]["at"]);
  for (auto& l : j["lights"]) shift(l["position"]);
  for (auto& o : j["objects"]) {
    if (o.contains("transform")) {
      o["transform"]["translate"] = {t.x, t.y, t.z};  // T * R * S: moves the whole object
      continue;
    }
    for (const char* key : {"center", "corner", "min", "max"})
      if (o.contains(key)) shift(o[key]);
    if (o.contains("positions"))
      for (auto& p : o["positions"]) shift(p);
  }
  return j;
}

TEST_F(RobustPosition, FarSceneFileKeepsItsPrecision) {
  std::ifstream f(std::string(WHITTED_SOURCE_DIR) + "/scenes/default.json");
  nlohmann::json base = nlohmann::json::parse(f);
  RenderSettings rs;
  rs.width = 64;
  rs.height = 48;
  auto load = [](const nlohmann::json& j) {
    auto s = whitted::loadSceneFromMemory(j.dump(), ".json", "moved.json");
    if (!s) throw std::runtime_error(s.error().message);
    return std::move(s.value());
  };
  auto ref = renderScene(load(base), rs);
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1.0, 0.6, -0.8));
  for (double d : {1e3, 1e6, 1e7}) {
    Scene moved = load(movedJson(base, d * axis));
    if (d >= 1e6) {
      EXPECT_GT(glm::length(moved.origin), 0.5 * d) << "the loader did not keep the far origin";
    }
    auto r = renderScene(moved, rs);
    auto e = compareImages(r.out.color, ref.out.color);
    std::string nf = nonFiniteIn(r.out);
    EXPECT_EQ(nf, "") << "offset " << d;
    EXPECT_GE(e.psnr, 60.0) << "offset " << d;
    report(fmt("scene file translated by %g", d), nf.empty() && e.psnr >= 60.0 ? "PASS" : "FAIL",
           fmt("PSNR %.1f dB, %d px > 0.1", e.psnr, badPixels(r.out.color, ref.out.color)),
           "loaders compute world coordinates in double, relative to Scene::origin");
  }
}

// ---- 1/4. No light leaks into a closed room lit only from outside: the camera inside a closed
// box (12 triangles, zero-thickness walls) with the lights just outside the ceiling and a
// corner, no ambient and a black background. Every pixel must be exactly 0 at every scale,
// with hard and soft shadows.
TEST_F(RobustScale, ClosedRoomDoesNotLeakLight) {
  for (double s : {1e-4, 1.0, 1e4}) {
    for (ShadowMode mode : {ShadowMode::Hard, ShadowMode::Soft}) {
      Scene sc;
      sc.source = "room";
      Material m;
      m.kd = glm::vec3(0.8f);
      sc.materials.push_back(m);
      Material pol;
      pol.cls = MaterialClass::Polished;
      pol.kd = glm::vec3(0.7f);
      sc.materials.push_back(pol);
      whitted::test::addBox(sc, {-1, -1, -1}, {1, 1, 1}, 0);
      sc.spheres.push_back(Sphere{{0.3f, -0.6f, -0.2f}, 0.4f, 1});
      sc.lights.push_back(Light{{0.1f, 1.001f, 0.05f}, {1, 1, 1}, 0.0005f});      // just above the ceiling
      sc.lights.push_back(Light{{1.0005f, 1.0005f, -1.0005f}, {1, 1, 1}, 0.0f});  // at a corner, outside
      sc.lights.push_back(Light{{0.0f, 3.0f, 0.0f}, {1, 1, 1}, 1.5f});            // a large light above
      sc.ambient.sky = sc.ambient.ground = glm::vec3(0.0f);
      sc.background = glm::vec3(0.0f);
      sc.camera = Camera{{0.0f, 0.5f, 0.9f}, {0.0f, -0.2f, -1.0f}, {0, 1, 0}, 100.0f};
      sc.hasCamera = true;
      sc.width = 48;
      sc.height = 36;
      RenderSettings rs;
      rs.shadows = mode;
      rs.ambient = AmbientMode::Constant;
      auto r = renderScene(transformed(sc, s, glm::dvec3(0.0)), rs, true);
      std::string nf = nonFiniteIn(r.out);
      int lit = 0;
      double worst = 0.0;
      for (float v : r.out.color.pixels) lit += v != 0.0f, worst = std::fmax(worst, v);
      bool ok = nf.empty() && lit == 0;
      EXPECT_TRUE(ok) << "scale " << s << " shadows " << int(mode) << ": " << lit << " lit values, max "
                      << worst << " " << nf;
      report(fmt("closed room lit from outside, scale x%g, ", s) +
                 (mode == ShadowMode::Hard ? "hard" : "soft") + " shadows",
             ok ? "PASS" : "FAIL",
             fmt("%d lit pixel values (max %.3g)", lit, worst) + (nf.empty() ? "" : ", " + nf),
             std::string(mode == ShadowMode::Hard ? "hard" : "soft") +
                 " shadow rays from the offset origin; watertight triangle test");
    }
  }
}

// ---- 4. Spheres of radius 1e-5 and 1e5.
// A glass and a diffuse sphere of radius 1e-5 with their camera, light and floor, against the
// same at radius 1 (near the origin, where the floor offset carries the scale).
TEST_F(RobustSphere, TinySpheresRenderAsUnitSpheres) {
  Scene sc;
  sc.source = "tiny";
  Material diffuse;
  diffuse.kd = {0.7f, 0.4f, 0.2f};
  Material glass;
  glass.cls = MaterialClass::Dielectric;
  glass.absorption = {0.2f, 0.1f, 0.0f};
  sc.materials = {diffuse, glass};
  sc.spheres.push_back(Sphere{{-1.1f, 0.0f, 0.0f}, 1.0f, 0});
  sc.spheres.push_back(Sphere{{1.1f, 0.0f, 0.0f}, 1.0f, 1});
  whitted::test::addQuad(sc, {-5, -1, -5}, {-5, -1, 5}, {5, -1, 5}, {5, -1, -5}, 0);
  sc.lights.push_back(Light{{2, 5, 3}, {1, 1, 1}, 0.5f});
  sc.background = {0.3f, 0.4f, 0.5f};
  sc.camera = Camera{{0, 1, 6}, {0, 0, 0}, {0, 1, 0}, 45.0f};
  sc.hasCamera = true;
  sc.width = 64;
  sc.height = 48;
  RenderSettings rs;
  auto ref = renderScene(sc, rs, true);
  for (double s : {1e-5}) {
    auto r = renderScene(transformed(sc, s, glm::dvec3(0.0)), rs, true);
    std::string nf = nonFiniteIn(r.out);
    auto e = compareImages(r.out.color, ref.out.color);
    bool ok = nf.empty() && e.psnr >= 40.0;
    EXPECT_TRUE(ok) << "PSNR " << e.psnr << " " << nf;
    report("spheres of radius 1e-5 (glass + diffuse, soft shadow)", ok ? "PASS" : "FAIL",
           fmt("PSNR %.1f dB vs radius 1", e.psnr) + (nf.empty() ? "" : ", " + nf),
           "Haines et al. 2019 sphere test; offset floor scale*2^-20");
  }
  // The same tiny scene away from the origin (at 1 unit): the 256-ULP offset of a coordinate
  // near 1 (3e-5) exceeds the spheres' diameter, so refraction cannot work there. Reported.
  auto far = renderScene(transformed(sc, 1e-5, glm::dvec3(1.0, 1.0, 1.0)), rs, true);
  std::string nf = nonFiniteIn(far.out);
  EXPECT_EQ(nf, "");
  auto e = compareImages(far.out.color, ref.out.color);
  report("spheres of radius 1e-5 moved 1.7 units from the origin", nf.empty() ? "INFO" : "FAIL",
         fmt("PSNR %.1f dB vs radius 1 (%d px > 0.1)", e.psnr, badPixels(far.out.color, ref.out.color)),
         "limit of the ULP offset: 256 ULP(1) = 3e-5 > diameter 2e-5");
}

// A sphere of radius 1e5 as the ground under a unit sphere, against a flat floor: the same
// image, the contact shadow included (the hit point on the big sphere has an error of ULPs of
// 1e5, the offset floor must cover it, and no more than that).
TEST_F(RobustSphere, HugeSphereGroundMatchesAPlane) {
  auto make = [](bool sphereGround) {
    Scene sc;
    sc.source = "huge";
    Material ground;
    ground.kd = {0.6f, 0.6f, 0.6f};
    Material ball;
    ball.kd = {0.8f, 0.2f, 0.2f};
    sc.materials = {ground, ball};
    if (sphereGround) sc.spheres.push_back(Sphere{{0.0f, -1e5f, 0.0f}, 1e5f, 0});
    else whitted::test::addQuad(sc, {-400, 0, -400}, {-400, 0, 400}, {400, 0, 400}, {400, 0, -400}, 0);
    sc.spheres.push_back(Sphere{{0.0f, 1.0f, 0.0f}, 1.0f, 1});
    sc.lights.push_back(Light{{3, 8, 2}, {1, 1, 1}, 0.0f});
    sc.ambient.sky = sc.ambient.ground = glm::vec3(0.1f);
    sc.background = {0.3f, 0.4f, 0.5f};
    sc.camera = Camera{{0, 2.5f, 7}, {0, 0.6f, 0}, {0, 1, 0}, 45.0f};
    sc.hasCamera = true;
    sc.width = 64;
    sc.height = 48;
    return sc;
  };
  RenderSettings rs;
  rs.shadows = ShadowMode::Hard;
  rs.ambient = AmbientMode::Constant;
  auto plane = renderScene(make(false), rs, true);
  auto huge = renderScene(make(true), rs, true);
  std::string nf = nonFiniteIn(huge.out);
  auto e = compareImages(huge.out.color, plane.out.color);
  int bad = badPixels(huge.out.color, plane.out.color);
  // Guard: 22.7 dB with the old floor (scale/65536 = 5.3 units), 29.0 dB with scale*2^-20
  // (0.33 units); the rest is the contact shadow within 0.33 units of the ground (a limit of a
  // scene-wide floor; a per-primitive floor would need ~8 ULP(1e5) = 0.06). Reported as INFO.
  bool ok = nf.empty() && e.psnr >= 27.0;
  EXPECT_TRUE(ok) << "PSNR " << e.psnr << ", " << bad << " px " << nf;
  report("sphere of radius 1e5 as ground (contact shadow)", !ok ? "FAIL" : (e.psnr >= 40.0 ? "PASS" : "INFO"),
         fmt("PSNR %.1f dB vs plane, %d px > 0.1 (22.7 dB before the floor fix)", e.psnr, bad) +
             (nf.empty() ? "" : ", " + nf),
         "offset floor scale*2^-20 (was scale/65536: 5.3 units lifted shadow rays over the ball)");
}

}  // namespace
