// Media by object and rays that start inside (docs/MODEL.md, "Media"): a ball embedded in a
// block of the same glass is no surface at all; a camera inside a glass sphere sees the room
// through it, attenuated by Beer's law from its first segment on, and total internal
// reflection where its rays leave at grazing angles. Before media were tracked by object, the
// ball rendered as a bubble of air and the camera saw the room as if from outside the glass.
#include <cmath>

#include "render/wavefront.h"
#include "render_util.h"

namespace {

using whitted::Camera;
using whitted::Light;
using whitted::Material;
using whitted::MaterialClass;
using whitted::RenderSettings;
using whitted::Scene;
using whitted::Sphere;

using Media = whitted::test::GpuTest;

float maxAbsDiff(const whitted::Image& a, const whitted::Image& b) {
  float m = 0.0f;
  for (size_t i = 0; i < a.pixels.size(); ++i) m = std::fmax(m, std::fabs(a.pixels[i] - b.pixels[i]));
  return m;
}

Scene blockScene(bool withBall) {
  Scene s;
  s.source = withBall ? "block with ball" : "block";
  Material glass;
  glass.cls = MaterialClass::Dielectric;
  glass.ior = 1.5f;
  glass.absorption = glm::vec3(0.2f, 0.4f, 0.8f);
  glass.phong = 128.0f;
  Material floor;
  floor.kd = glm::vec3(0.7f, 0.6f, 0.5f);
  s.materials = {glass, floor};
  whitted::test::addBox(s, {-1.0f, 0.0f, -1.0f}, {1.0f, 2.0f, 1.0f}, 0);
  whitted::test::addQuad(s, {-6, 0, -6}, {-6, 0, 6}, {6, 0, 6}, {6, 0, -6}, 1);
  // The ball is its own object in the same material, wholly inside the block.
  if (withBall) s.spheres.push_back(Sphere{{0.1f, 1.0f, 0.0f}, 0.6f, 0});
  s.lights.push_back(Light{{2.0f, 5.0f, 4.0f}, {1.0f, 1.0f, 1.0f}, 0.0f});
  s.background = {0.4f, 0.5f, 0.6f};
  whitted::test::setView(s, {0.5f, 1.6f, 5.0f}, {0.0f, 1.0f, 0.0f}, 35.0f, 40, 30);
  return s;
}

TEST_F(Media, BallInBlockOfTheSameGlassIsInvisible) {
  RenderSettings rs;
  rs.maxDepth = 10;
  auto block = whitted::test::renderScene(blockScene(false), rs);
  auto both = whitted::test::renderScene(blockScene(true), rs);
  // The rays do cross the ball's surface (each crossing continues the ray straight on as a
  // refraction of weight 1), yet the image is the block's and no reflection is spawned there.
  EXPECT_LE(maxAbsDiff(block.out.color, both.out.color), 2e-5f);
  EXPECT_EQ(block.out.rays.reflection, both.out.rays.reflection);
  EXPECT_GT(both.out.rays.refraction, block.out.rays.refraction);
}

// A camera at the centre of a sphere of clear-or-absorbing glass (radius 1, ior 1.5), no
// lights, a white background, depth 1: every camera ray runs 1 inside (Beer), leaves at normal
// incidence with kt = 1 - ((1.5-1)/(1.5+1))^2 = 0.96, and its reflected child (depth 1) adds
// nothing. Pixel = 0.96 exp(-kappa). Seen from outside, the first exit would be taken for an
// entry and the ray would end inside: black.
Scene insideSphere(glm::vec3 eye, glm::vec3 kappa) {
  Scene s;
  s.source = "inside a sphere";
  Material glass;
  glass.cls = MaterialClass::Dielectric;
  glass.ior = 1.5f;
  glass.absorption = kappa;
  s.materials = {glass};
  s.spheres.push_back(Sphere{{0.0f, 0.0f, 0.0f}, 1.0f, 0});
  s.background = {1.0f, 1.0f, 1.0f};
  s.ambient.sky = s.ambient.ground = glm::vec3(0.0f);
  s.camera = Camera{eye, eye + glm::vec3(0.0f, 0.0f, -1.0f), {0, 1, 0}, 10.0f};
  s.hasCamera = true;
  s.width = 8;
  s.height = 8;
  return s;
}

TEST_F(Media, CameraInsideGlassSeesThroughItWithBeersLaw) {
  RenderSettings rs;
  rs.maxDepth = 1;
  auto r = whitted::test::renderScene(insideSphere({0, 0, 0}, glm::vec3(0.5f)), rs);
  const float* c = r.out.color.at(4, 4);
  // The pixel is 0.17 degrees off the axis: cos = 1 - 5e-6, so kt differs from 0.96 by 1e-6.
  EXPECT_NEAR(c[0], 0.96 * std::exp(-0.5), 2e-4);
  EXPECT_NEAR(c[2], 0.96 * std::exp(-0.5), 2e-4);
}

// Off centre, the view ray leaves where sin(theta) = 0.9 > 1/1.5: total internal reflection
// sends everything back inside, so with depth 1 and no lights the pixel is black; a camera
// taken to be outside would refract into the "glass" and see the white background.
TEST_F(Media, CameraInsideGlassSeesTotalInternalReflectionAtGrazingExits) {
  RenderSettings rs;
  rs.maxDepth = 1;
  Scene s = insideSphere({0.9f, 0.0f, 0.0f}, glm::vec3(0.0f));
  s.camera.fovY = 1.0f;
  auto r = whitted::test::renderScene(s, rs);
  EXPECT_LT(r.out.color.at(4, 4)[0], 1e-6f);
  EXPECT_EQ(r.out.rays.refraction, 0u);
  EXPECT_GT(r.out.rays.reflection, 0u);
  // The wavefront starts its camera rays inside too.
  auto compiled = whitted::compileScene(s, rs);
  ASSERT_TRUE(compiled);
  auto gpuScene = whitted::uploadScene(whitted::test::gpu(), *compiled);
  ASSERT_TRUE(gpuScene);
  whitted::Renderer renderer(whitted::test::gpu(), *compiled, *gpuScene);
  rs.width = s.width;
  rs.height = s.height;
  rs.wavefront = true;
  auto wave = whitted::renderWavefront(whitted::test::gpu(), renderer, r.camera, rs, false);
  ASSERT_TRUE(wave);
  EXPECT_LT(wave->color.at(4, 4)[0], 1e-6f);
}

// Which objects a point is inside: nested spheres outermost first, a closed box by parity.
TEST_F(Media, MediaAtFindsNestedSpheresAndClosedMeshes) {
  Scene s = blockScene(true);
  RenderSettings rs;
  auto c = whitted::compileScene(s, rs);
  ASSERT_TRUE(c);
  auto inBall = whitted::mediaAt(*c, {0.1f, 1.0f, 0.0f});
  ASSERT_EQ(inBall.size(), 2u);                                     // the block, then the ball
  EXPECT_EQ(c->bvh.objects[inBall[0]], 0u);                         // mesh 0: the box
  EXPECT_EQ(c->bvh.objects[inBall[1]], uint32_t(s.meshes.size()));  // sphere 0
  EXPECT_EQ(whitted::mediaAt(*c, {0.9f, 0.2f, 0.9f}).size(), 1u);   // in the block only
  EXPECT_TRUE(whitted::mediaAt(*c, {0.0f, 3.0f, 0.0f}).empty());    // above it
  EXPECT_TRUE(whitted::mediaAt(*c, {1.5f, 1.0f, 0.0f}).empty());    // beside it
}

}  // namespace
