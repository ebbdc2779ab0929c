// The switches of docs/MODEL.md where the paper and the rtrt code differ: whether the
// dielectric's highlight is shadow-tested (--glass-highlight, the paper's equation 1 by
// default) and whether the polished class's direct matte term carries n.l (--polished-direct).
#include "render_util.h"

namespace {

using whitted::Light;
using whitted::Material;
using whitted::MaterialClass;
using whitted::RenderSettings;
using whitted::Scene;
using whitted::Sphere;

using ModelSwitches = whitted::test::GpuTest;

double sum(const whitted::Image& im) {
  double s = 0.0;
  for (float v : im.pixels) s += v;
  return s;
}

// A glass ball under a light that a diffuse disc (a flat box) hides from it: the highlight is
// in shadow. Shadow-tested, it disappears; rtrt's unshadowed highlight stays.
Scene shadowedGlass() {
  Scene s;
  s.source = "shadowed glass";
  Material glass;
  glass.cls = MaterialClass::Dielectric;
  glass.ior = 1.5f;
  glass.phong = 64.0f;
  Material grey;
  grey.kd = glm::vec3(0.5f);
  s.materials = {glass, grey};
  s.spheres.push_back(Sphere{{0.0f, 0.0f, 0.0f}, 1.0f, 0});
  whitted::test::addBox(s, {-1.5f, 2.0f, -1.5f}, {1.5f, 2.1f, 1.5f}, 1);
  s.lights.push_back(Light{{0.0f, 6.0f, 1.0f}, {1.0f, 1.0f, 1.0f}, 0.0f});
  whitted::test::darkSurroundings(s);
  whitted::test::setView(s, {0.0f, 1.2f, 5.0f}, {0.0f, 0.3f, 0.0f}, 30.0f, 32, 24);
  return s;
}

TEST_F(ModelSwitches, GlassHighlightIsShadowTestedByDefault) {
  RenderSettings rs;
  rs.shadows = whitted::ShadowMode::Hard;
  rs.maxDepth = 0;  // the highlight alone
  auto shadowed = whitted::test::renderScene(shadowedGlass(), rs);
  rs.glassHighlightShadowed = false;
  auto rtrt = whitted::test::renderScene(shadowedGlass(), rs);
  EXPECT_GT(sum(rtrt.out.color), sum(shadowed.out.color) + 0.5);
  EXPECT_LT(sum(shadowed.out.color), 1e-3);  // every glass pixel is in the disc's shadow
  // Shadow-tested highlights cost shadow rays at the glass hits.
  EXPECT_GT(shadowed.out.rays.shadow, rtrt.out.rays.shadow);
}

// A polished floor lit at a grazing angle: with n.l the matte term nearly vanishes.
Scene grazingPolished() {
  Scene s;
  s.source = "grazing polished";
  Material paint;
  paint.cls = MaterialClass::Polished;
  paint.kd = glm::vec3(0.7f, 0.2f, 0.1f);
  paint.r0 = 0.05f;
  paint.phong = 100.0f;
  s.materials = {paint};
  whitted::test::addQuad(s, {-5, 0, -5}, {-5, 0, 5}, {5, 0, 5}, {5, 0, -5}, 0);
  s.lights.push_back(Light{{-50.0f, 2.0f, 0.0f}, {1.0f, 1.0f, 1.0f}, 0.0f});
  whitted::test::darkSurroundings(s);
  whitted::test::setView(s, {0.0f, 4.0f, 4.0f}, {0.0f, 0.0f, 0.0f}, 40.0f, 24, 18);
  return s;
}

TEST_F(ModelSwitches, PolishedDirectTermWithNdotL) {
  RenderSettings rs;
  rs.maxDepth = 0;
  auto rtrt = whitted::test::renderScene(grazingPolished(), rs);
  rs.polishedNl = true;
  auto nl = whitted::test::renderScene(grazingPolished(), rs);
  double a = sum(rtrt.out.color), b = sum(nl.out.color);
  EXPECT_GT(a, 0.0);
  // n.l is about 2/50 here: the matte term drops by that factor; the highlight is far away.
  EXPECT_LT(b, 0.1 * a);
  EXPECT_GT(b, 0.0);
}

}  // namespace
