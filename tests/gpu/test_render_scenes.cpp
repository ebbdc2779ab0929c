// Render tests over the scene files: the device's depth AOV against the CPU reference
// traversal, tiling that does not change the image, and golden images with tolerances.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "render_util.h"

namespace {

using whitted::Image;
using whitted::RenderSettings;
using whitted::Scene;
using whitted::test::primaryDir;
using whitted::test::renderScene;

const std::string kRoot = WHITTED_SOURCE_DIR;

Scene load(const std::string& rel) { return whitted::test::loadRepoScene(rel); }

class RenderDepthAov : public whitted::test::GpuTest, public ::testing::WithParamInterface<const char*> {};

// Hit or miss identical on >= 99.9 % of pixels, distance within 1e-4 relative, against the CPU
// traversal of the very arrays that went to the device.
TEST_P(RenderDepthAov, MatchesTheCpuTraversal) {
  Scene scene = load(GetParam());
  RenderSettings rs;
  rs.width = 96;
  rs.height = 72;
  rs.maxDepth = 0;
  rs.shadows = whitted::ShadowMode::Hard;
  auto r = renderScene(scene, rs, true);
  size_t total = 0, mismatched = 0, farOff = 0, hits = 0;
  for (int y = 0; y < rs.height; ++y)
    for (int x = 0; x < rs.width; ++x) {
      glm::vec3 d = glm::vec3(primaryDir(r.camera, rs.width, rs.height, x + 0.5, y + 0.5));
      whitted::bvh::Ray ray{r.camera.from, d};
      auto hit = whitted::bvh::closestHit(r.compiled.bvh, ray, 0.0f, 3.0e38f);
      float depth = r.out.depth.at(x, y)[0];
      ++total;
      bool devHit = std::isfinite(depth);
      if (devHit != hit.hit) {
        ++mismatched;
        continue;
      }
      if (!hit.hit) continue;
      ++hits;
      if (std::fabs(depth - hit.t) > 1e-4f * hit.t) ++farOff;
      float n = glm::length(
          glm::vec3(r.out.normal.at(x, y)[0], r.out.normal.at(x, y)[1], r.out.normal.at(x, y)[2]));
      EXPECT_NEAR(n, 1.0f, 1e-3f) << "normal AOV at " << x << "," << y;
    }
  EXPECT_LE(mismatched * 1000, total) << mismatched << " of " << total << " pixels disagree on hit/miss";
  EXPECT_LE(farOff * 1000, hits) << farOff << " of " << hits << " hits differ in distance by more than 1e-4";
  EXPECT_GT(hits, 0u);
}

INSTANTIATE_TEST_SUITE_P(Scenes, RenderDepthAov,
                         ::testing::Values("scenes/default.json", "scenes/glass.json",
                                           "scenes/soft_shadows.json", "scenes/cornell.json",
                                           "scenes/spd/balls_s1.nff", "scenes/spd/teapot_s2.nff",
                                           "scenes/spd/gears_s1.nff",
                                           "scenes/gltf/BoxTextured/BoxTextured.glb"));

using RenderTiles = whitted::test::GpuTest;

// The values of two images of one size that differ (all of them if the sizes differ).
size_t differingValues(const whitted::Image& a, const whitted::Image& b) {
  if (a.pixels.size() != b.pixels.size()) return std::max(a.pixels.size(), b.pixels.size());
  size_t diff = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) diff += a.pixels[i] != b.pixels[i];
  return diff;
}

// Tiles and the loop budget only bound the work of a dispatch: any tile size, and samples
// suspended and resumed every few hundred loop iterations, give the same image, bit for bit.
TEST_F(RenderTiles, TileSizeDoesNotChangeTheImage) {
  Scene scene = load("scenes/default.json");
  RenderSettings rs;
  rs.width = 100;
  rs.height = 60;
  rs.spp = 4;
  rs.tileSize = 4096;
  auto whole = renderScene(scene, rs);
  for (int tile : {8, 24, 64}) {
    rs.tileSize = tile;
    rs.loopBudget = tile == 24 ? 32768 : 300;
    auto tiled = renderScene(scene, rs);
    EXPECT_EQ(differingValues(whole.out.color, tiled.out.color), 0u)
        << "tile " << tile << ", loop budget " << rs.loopBudget;
  }
}

// Two renders of one scene with the same image and rays, bit for bit, none truncated.
void expectSameRender(const whitted::test::Rendered& a, const whitted::test::Rendered& b,
                      const std::string& what) {
  EXPECT_EQ(differingValues(a.out.color, b.out.color), 0u) << what;
  EXPECT_EQ(b.out.rays.primary, a.out.rays.primary) << what;
  EXPECT_EQ(b.out.rays.shadow, a.out.rays.shadow) << what;
  EXPECT_EQ(b.out.rays.reflection, a.out.rays.reflection) << what;
  EXPECT_EQ(b.out.rays.refraction, a.out.rays.refraction) << what;
  EXPECT_EQ(b.out.rays.truncated, 0u) << what;
}

// The primary pass (--primary-pass on: camera rays first, hits resumed from records, restarted
// when they outrun the loop budget) renders the same image with the same rays, bit for bit.
TEST_F(RenderTiles, PrimaryPassMakesTheSameImageAndRays) {
  for (const char* path : {"scenes/glass.json", "scenes/gltf/BoxTextured/BoxTextured.glb"}) {
    Scene scene = load(path);
    RenderSettings rs;
    rs.width = 64;
    rs.height = 48;
    rs.spp = 2;
    rs.tileSize = 32;
    rs.primaryPass = whitted::PrimaryPass::Off;
    auto inline_ = renderScene(scene, rs);
    rs.primaryPass = whitted::PrimaryPass::On;
    for (int budget : {4096, 300}) {
      rs.loopBudget = budget;
      expectSameRender(inline_, renderScene(scene, rs),
                       std::string(path) + ", loop budget " + std::to_string(budget));
    }
  }
}

// PrimaryPass::Auto takes the primary pass for the tiles that the scene's boxes cover little
// of: a box in the middle of the image gets tiles of both kinds, and the image and the rays
// are the inline path's, bit for bit.
TEST_F(RenderTiles, AutoPrimaryPassMakesTheSameImageAndRays) {
  Scene scene = load("scenes/gltf/BoxTextured/BoxTextured.glb");
  RenderSettings rs;
  rs.width = 96;
  rs.height = 64;
  rs.spp = 2;
  rs.tileSize = 16;
  rs.primaryPass = whitted::PrimaryPass::Off;
  auto inline_ = renderScene(scene, rs);
  rs.primaryPass = whitted::PrimaryPass::Auto;
  auto mixed = renderScene(scene, rs);
  expectSameRender(inline_, mixed, "auto");
  // The plan of that render: tiles of both kinds.
  auto gpuScene = whitted::uploadScene(whitted::test::gpu(), mixed.compiled);
  ASSERT_TRUE(gpuScene);
  whitted::Renderer renderer(whitted::test::gpu(), mixed.compiled, *gpuScene);
  std::vector<uint8_t> plan =
      renderer.primaryTiles(renderer.frameFor(mixed.camera, rs, rs.width, rs.height), rs);
  ASSERT_EQ(plan.size(), size_t(6 * 4));
  size_t primaryTiles = size_t(std::count(plan.begin(), plan.end(), uint8_t(1)));
  EXPECT_GT(primaryTiles, 0u);
  EXPECT_LT(primaryTiles, plan.size());
}

// An image whose accumulation buffer (a vec4 per pixel) passes the device's storage-buffer
// range, where the binding is clipped: every row is rendered and read back, the last ones
// included, with the depth AOV (the kernels write both by device address).
TEST_F(RenderTiles, ImagesBeyondTheStorageBufferRangeKeepEveryPixel) {
  const uint64_t range = whitted::test::gpu().properties.limits.maxStorageBufferRange;
  const int width = 4096;
  const int height = static_cast<int>(range / 16 / width) + 16;  // 16 rows past the range
  if (uint64_t(width) * height > (uint64_t(1) << 25))
    GTEST_SKIP() << "storage-buffer range too large to pass here";
  Scene s;
  s.source = "large-image";
  whitted::Material m;
  m.cls = whitted::MaterialClass::Diffuse;
  m.kd = glm::vec3(0.5f);
  s.materials.push_back(m);
  s.spheres.push_back(whitted::Sphere{{0, 0, 0}, 0.2f, 0});  // in the middle rows only
  s.lights.push_back(whitted::Light{{0, 4, 4}, glm::vec3(1.0f), 0.0f});
  s.background = {0.25f, 0.5f, 0.75f};
  whitted::test::setView(s, {0, 0, 4}, {0, 0, 0}, 40.0f, width, height);
  RenderSettings rs;
  rs.maxDepth = 0;
  auto r = renderScene(s, rs, true);
  ASSERT_EQ(r.out.color.height, height);
  for (int y : {0, height / 4, height - 17, height - 1})
    for (int x = 0; x < width; x += 7) {
      ASSERT_EQ(r.out.color.at(x, y)[2], 0.75f) << "pixel " << x << "," << y;
      ASSERT_TRUE(std::isinf(r.out.depth.at(x, y)[0])) << "depth of pixel " << x << "," << y;
    }
  EXPECT_TRUE(std::isfinite(r.out.depth.at(width / 2, height / 2)[0]));  // the sphere
}

// The kernels compiled for a scene's features (kFeature*: classes, primitives, glTF texture
// maps, TEXCOORD_1, texture transforms, vertex colours, alpha) make the image of the kernel that
// compiles everything: specialisation only leaves out code no hit of the scene runs. (To float
// rounding: LLVM may contract a multiply and an add differently in the two kernels.)
TEST_F(RenderTiles, SpecialisedKernelsMakeTheSameImage) {
  for (const char* path :
       {"scenes/gltf/TextureCoordinateTest/TextureCoordinateTest.glb",
        "scenes/gltf/TextureSettingsTest/TextureSettingsTest.glb", "scenes/gltf/BoxTextured/BoxTextured.glb",
        "scenes/gltf/MeshPrimitiveModes/MeshPrimitiveModes.gltf", "scenes/default.json"}) {
    Scene scene = load(path);
    RenderSettings rs;
    rs.width = 64;
    rs.height = 48;
    auto specialised = renderScene(scene, rs);
    rs.specialize = false;
    auto general = renderScene(scene, rs);
    ASSERT_EQ(specialised.out.color.pixels.size(), general.out.color.pixels.size());
    float worst = 0.0f;
    for (size_t i = 0; i < general.out.color.pixels.size(); ++i) {
      float d = std::fabs(specialised.out.color.pixels[i] - general.out.color.pixels[i]);
      if (!(d <= worst)) worst = std::isnan(d) ? INFINITY : d;
    }
    EXPECT_LE(worst, 1e-5f) << path;
  }
}

// ---- Golden images: tests/golden/NAME.pfm rendered on Debian's lavapipe, tolerances in
// tests/golden/tolerances.txt ("name rmse max_abs" per line). On failure the actual image and a
// diff image are written next to the build's test output.
struct Golden {
  std::string name, scene, args;
};

std::vector<Golden> goldens() {
  std::vector<Golden> out;
  std::ifstream f(kRoot + "/tests/golden/goldens.txt");
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    Golden g;
    s >> g.name >> g.scene;
    std::getline(s, g.args);
    out.push_back(g);
  }
  return out;
}

bool tolerance(const std::string& name, double& rmse, double& maxAbs) {
  std::ifstream f(kRoot + "/tests/golden/tolerances.txt");
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::string n;
    double a = 0, b = 0;
    if (s >> n >> a >> b && n == name) {
      rmse = a, maxAbs = b;
      return true;
    }
  }
  return false;
}

RenderSettings settingsFrom(const std::string& args) {
  RenderSettings rs;
  std::istringstream s(args);
  std::string flag, value;
  while (s >> flag >> value) {
    bool known;
    auto st = whitted::applyKnob(rs, flag, value, &known);
    if (!st) throw std::runtime_error(st.error().message);
  }
  return rs;
}

using RenderGolden = whitted::test::GpuTest;

TEST_F(RenderGolden, ImagesMatchTheirGoldens) {
  auto list = goldens();
  ASSERT_FALSE(list.empty());
  const char* update = std::getenv("WHITTED_UPDATE_GOLDENS");
  for (const Golden& g : list) {
    SCOPED_TRACE(g.name);
    auto r = renderScene(load(g.scene), settingsFrom(g.args));
    std::string path = kRoot + "/tests/golden/" + g.name + ".pfm";
    if (update && *update) {
      ASSERT_TRUE(whitted::writePfm(path, r.out.color).ok());
      continue;
    }
    auto golden = whitted::readPfm(path);
    ASSERT_TRUE(golden.ok()) << golden.error().message;
    double rmse = 0, maxAbs = 0;
    ASSERT_TRUE(tolerance(g.name, rmse, maxAbs)) << "no tolerance for " << g.name;
    auto e = whitted::compareImages(r.out.color, *golden);
    EXPECT_EQ(e.nonFinite, 0u);
    bool ok = e.rmse <= rmse && e.maxAbs <= maxAbs;
    EXPECT_TRUE(ok) << g.name << ": rmse " << e.rmse << " (tolerance " << rmse << "), max " << e.maxAbs
                    << " (tolerance " << maxAbs << ")";
    if (!ok) {
      Image diff = r.out.color;
      for (size_t i = 0; i < diff.pixels.size(); ++i)
        diff.pixels[i] = std::fabs(diff.pixels[i] - golden->pixels[i]) * 10;
      (void)whitted::writePng(g.name + ".actual.png", r.out.color);
      (void)whitted::writePng(g.name + ".diff.png", diff);
      std::printf("wrote %s.actual.png and %s.diff.png in the test's working directory\n", g.name.c_str(),
                  g.name.c_str());
    }
  }
}

}  // namespace
