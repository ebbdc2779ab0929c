// glTF materials on the device (docs/MODEL.md, "glTF"; lib/pbr.glsl, lib/whitted_shade.glsl):
// small scenes built in code with Material::pbr, one feature each, checked against values
// worked by hand. The loader's side (what a file turns into) is tests/cpu/test_scene_gltf_pbr.cpp.
#include <algorithm>
#include <cmath>

#include "render_util.h"

namespace {

using glm::vec3;
using glm::vec4;
using whitted::AlphaMode;
using whitted::Light;
using whitted::Material;
using whitted::Mesh;
using whitted::RenderSettings;
using whitted::Scene;
using whitted::Texture;
using whitted::Wrap;

using GltfMaterials = whitted::test::GpuTest;

Material pbr(vec4 base, float metallic, float roughness) {
  Material m;
  m.pbr = true;
  m.gltf.baseColor = base;
  m.gltf.metallic = metallic;
  m.gltf.roughness = roughness;
  return m;
}

// A square in the plane z = z0 facing +z (counter-clockwise seen from +z), with glTF texture
// coordinates: u from 0 at x = -h to uMax at x = +h, v = 0 at the top edge.
void addSquare(Scene& s, float h, float z0, uint32_t material, float uMax = 1.0f) {
  Mesh m;
  m.positions = {{-h, -h, z0}, {h, -h, z0}, {h, h, z0}, {-h, h, z0}};
  m.uvs = {{0.0f, 1.0f}, {uMax, 1.0f}, {uMax, 0.0f}, {0.0f, 0.0f}};
  m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  m.indices = {{0, 1, 2}, {0, 2, 3}};
  m.material = material;
  s.meshes.push_back(m);
}

// A square seen head-on, filling the image: camera at z = 3, fov 40, the square half-size 2.
Scene squareScene(const Material& m, int size = 32) {
  Scene s;
  s.source = "gltf material test";
  s.materials = {m};
  addSquare(s, 2.0f, 0.0f, 0);
  whitted::test::darkSurroundings(s);
  whitted::test::setView(s, {0.0f, 0.0f, 3.0f}, {0.0f, 0.0f, 0.0f}, 40.0f, size, size);
  return s;
}

Texture texture(int w, int h, std::vector<uint8_t> rgba, bool srgb = true) {
  Texture t;
  t.width = w;
  t.height = h;
  t.rgba = std::move(rgba);
  t.srgb = srgb;
  t.nearest = true;
  t.mipmaps = false;
  return t;
}

vec3 pixel(const whitted::test::Rendered& r, int x, int y) {
  const float* p = r.out.color.at(x, y);
  return vec3(p[0], p[1], p[2]);
}

TEST_F(GltfMaterials, RoughMetalIsNotAMirror) {
  // The camera sees the square reflect what is behind the camera: the red background.
  Scene smooth = squareScene(pbr(vec4(1.0f), 1.0f, 0.0f));
  smooth.background = vec3(1.0f, 0.0f, 0.0f);
  Scene rough = smooth;
  rough.materials[0].gltf.roughness = 1.0f;  // glTF's default
  RenderSettings rs;
  auto a = whitted::test::renderScene(smooth, rs);
  auto b = whitted::test::renderScene(rough, rs);
  EXPECT_GT(pixel(a, 16, 16).x, 0.95f);  // a mirror of Schlick weight 1 at normal incidence
  EXPECT_LT(pixel(a, 16, 16).y, 1e-4f);
  EXPECT_LT(pixel(b, 16, 16).x, 1e-4f);  // no mirror ray; no light, no ambient: black
  EXPECT_EQ(b.out.rays.reflection, 0u);
}

TEST_F(GltfMaterials, MetallicRoughnessTextureVariesTheClassAcrossOneSurface) {
  // Left texel metal (B 255, G 0: smooth), right texel rough plastic (B 0, G 255).
  Material m = pbr(vec4(1.0f), 1.0f, 1.0f);
  m.gltf.metallicRoughnessTexture.texture = 0;
  Scene s = squareScene(m);
  s.textures = {texture(2, 1, {0, 0, 255, 255, 0, 255, 0, 255}, false)};
  s.background = vec3(1.0f, 0.0f, 0.0f);
  s.ambient.sky = s.ambient.ground = vec3(0.5f);
  auto r = whitted::test::renderScene(s, RenderSettings{});
  vec3 left = pixel(r, 6, 16), right = pixel(r, 26, 16);
  EXPECT_GT(left.x, 0.95f);  // the mirror shows the red background
  EXPECT_LT(left.y, 1e-4f);
  EXPECT_NEAR(right.x, 0.5f, 1e-3f);  // diffuse kd 1 under ambient 0.5
  EXPECT_NEAR(right.y, 0.5f, 1e-3f);
}

TEST_F(GltfMaterials, EmissiveSurfacesGlowUnlit) {
  Material m = pbr(vec4(0.0f, 0.0f, 0.0f, 1.0f), 0.0f, 1.0f);
  m.gltf.emissive = vec3(0.2f, 0.5f, 1.0f);
  auto r = whitted::test::renderScene(squareScene(m), RenderSettings{});
  vec3 c = pixel(r, 16, 16);
  EXPECT_NEAR(c.x, 0.2f, 1e-5f);
  EXPECT_NEAR(c.y, 0.5f, 1e-5f);
  EXPECT_NEAR(c.z, 1.0f, 1e-5f);
}

TEST_F(GltfMaterials, MaskCutsOutForCameraAndShadowRays) {
  // The square's left half is cut out (alpha 0 < cutoff 0.5).
  Material m = pbr(vec4(0.0f, 0.0f, 0.0f, 1.0f), 0.0f, 1.0f);
  m.gltf.emissive = vec3(0.0f, 1.0f, 0.0f);
  m.gltf.alphaMode = AlphaMode::Mask;
  m.gltf.baseColorTexture.texture = 0;
  Scene s = squareScene(m);
  s.textures = {texture(2, 1, {255, 255, 255, 0, 255, 255, 255, 255})};
  s.background = vec3(1.0f, 0.0f, 0.0f);
  auto r = whitted::test::renderScene(s, RenderSettings{});
  EXPECT_EQ(pixel(r, 6, 16), vec3(1.0f, 0.0f, 0.0f));  // through the cut-out
  EXPECT_NEAR(pixel(r, 26, 16).y, 1.0f, 1e-5f);        // the opaque half glows
  EXPECT_LT(pixel(r, 26, 16).x, 1e-6f);

  // Shadows: the same square held flat at y = 0 over a floor at y = -1, a light above. The
  // camera, below the square, sees the floor lit under the cut-out and shadowed under the rest.
  Scene f;
  f.source = "mask shadow";
  f.materials = {m, pbr(vec4(1.0f), 0.0f, 1.0f)};
  f.textures = s.textures;
  Mesh q;
  q.positions = {{-2, 0, 2}, {2, 0, 2}, {2, 0, -2}, {-2, 0, -2}};
  q.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  q.indices = {{0, 1, 2}, {0, 2, 3}};
  q.material = 0;
  f.meshes.push_back(q);
  Mesh floor = q;
  for (auto& p : floor.positions) p = vec3(p.x * 3.0f, -1.0f, p.z * 3.0f);
  floor.material = 1;
  f.meshes.push_back(floor);
  f.lights.push_back(Light{{0.0f, 5.0f, 0.0f}, vec3(1.0f), 0.0f});
  whitted::test::darkSurroundings(f);
  whitted::test::setView(f, {0.0f, -0.5f, 3.0f}, {0.0f, -1.0f, 0.0f}, 40.0f, 32, 32);
  RenderSettings hard;
  hard.shadows = whitted::ShadowMode::Hard;
  for (auto mode : {whitted::ShadowMode::Hard, whitted::ShadowMode::Soft}) {
    hard.shadows = mode;
    auto fr = whitted::test::renderScene(f, hard);
    EXPECT_GT(pixel(fr, 8, 24).x, 0.1f) << "the floor under the cut-out is lit";
    EXPECT_LT(pixel(fr, 24, 24).x, 1e-6f) << "the floor under the opaque half is in shadow";
  }
}

// The traversal decides alpha crossings outside its step loop and goes on where it left off
// (lib/traverse.glsl): rays through several cut-outs, and shadow rays through several blended
// layers, each crossing decided in its own round.
TEST_F(GltfMaterials, RaysGoOnThroughSeveralCutOutsAndBlends) {
  Material cut = pbr(vec4(0.0f, 0.0f, 0.0f, 1.0f), 0.0f, 1.0f);
  cut.gltf.emissive = vec3(0.0f, 1.0f, 0.0f);
  cut.gltf.alphaMode = AlphaMode::Mask;
  cut.gltf.baseColorTexture.texture = 0;
  Material back = pbr(vec4(0.0f, 0.0f, 0.0f, 1.0f), 0.0f, 1.0f);
  back.gltf.emissive = vec3(0.0f, 0.0f, 1.0f);
  Scene s;
  s.source = "cut-out layers";
  s.materials = {cut, back};
  s.textures = {texture(2, 1, {255, 255, 255, 0, 255, 255, 255, 255})};
  for (int k = 0; k < 4; ++k) addSquare(s, 2.0f, -0.25f * float(k), 0);
  addSquare(s, 4.0f, -2.0f, 1);  // behind them all, opaque
  whitted::test::darkSurroundings(s);
  s.background = vec3(1.0f, 0.0f, 0.0f);
  whitted::test::setView(s, {0.0f, 0.0f, 3.0f}, {0.0f, 0.0f, 0.0f}, 40.0f, 32, 32);

  // Shadows: two blended layers of alpha 0.5 over a lit floor let a quarter of the light through.
  Material half = pbr(vec4(0.0f, 0.0f, 0.0f, 0.5f), 0.0f, 1.0f);
  half.gltf.alphaMode = AlphaMode::Blend;
  Scene f;
  f.source = "blended layers";
  f.materials = {half, pbr(vec4(1.0f), 0.0f, 1.0f)};
  for (float y : {0.0f, 0.5f}) {
    Mesh q;
    q.positions = {{-2, y, 2}, {2, y, 2}, {2, y, -2}, {-2, y, -2}};
    q.indices = {{0, 1, 2}, {0, 2, 3}};
    q.material = 0;
    f.meshes.push_back(q);
  }
  Mesh floor;
  floor.positions = {{-6, -1, 6}, {6, -1, 6}, {6, -1, -6}, {-6, -1, -6}};
  floor.indices = {{0, 1, 2}, {0, 2, 3}};
  floor.material = 1;
  f.meshes.push_back(floor);
  f.lights.push_back(Light{{0.0f, 5.0f, 0.0f}, vec3(1.0f), 0.0f});
  whitted::test::darkSurroundings(f);
  whitted::test::setView(f, {0.0f, -0.5f, 3.0f}, {0.0f, -1.0f, 0.0f}, 40.0f, 32, 32);
  Scene open = f;  // the floor with nothing over it
  open.meshes.erase(open.meshes.begin(), open.meshes.begin() + 2);

  for (bool wavefront : {false, true}) {
    RenderSettings rs;
    rs.wavefront = wavefront;
    auto r = whitted::test::renderScene(s, rs);
    vec3 left = pixel(r, 6, 16);
    EXPECT_LT(std::max(left.x, left.y), 1e-6f) << "through four cut-outs; wavefront " << wavefront;
    EXPECT_NEAR(left.z, 1.0f, 1e-5f) << "the opaque square behind them; wavefront " << wavefront;
    EXPECT_NEAR(pixel(r, 26, 16).y, 1.0f, 1e-5f) << "the first layer's opaque half; wavefront " << wavefront;
    EXPECT_LT(pixel(r, 26, 16).z, 1e-6f);

    rs.shadows = whitted::ShadowMode::Hard;
    auto layered = whitted::test::renderScene(f, rs);
    auto bare = whitted::test::renderScene(open, rs);
    // The camera looks at the floor from below the layers: the floor point under the middle.
    float lit = pixel(bare, 16, 24).x, shaded = pixel(layered, 16, 24).x;
    EXPECT_GT(lit, 0.05f);
    EXPECT_NEAR(shaded, 0.25f * lit, 1e-4f) << "two layers of alpha 0.5; wavefront " << wavefront;
  }
}

TEST_F(GltfMaterials, BlendIsPartlyTransparent) {
  Material m = pbr(vec4(0.0f, 0.0f, 0.0f, 0.25f), 0.0f, 1.0f);
  m.gltf.emissive = vec3(1.0f);
  m.gltf.alphaMode = AlphaMode::Blend;
  Scene s = squareScene(m);
  s.background = vec3(1.0f, 0.0f, 0.0f);
  auto r = whitted::test::renderScene(s, RenderSettings{});
  vec3 c = pixel(r, 16, 16);  // 0.25 (1, 1, 1) + 0.75 (1, 0, 0)
  EXPECT_NEAR(c.x, 1.0f, 1e-5f);
  EXPECT_NEAR(c.y, 0.25f, 1e-5f);
  EXPECT_NEAR(c.z, 0.25f, 1e-5f);
  EXPECT_GT(r.out.rays.refraction, 0u);  // the ray through it
}

TEST_F(GltfMaterials, SingleSidedFacesAreNotSeenFromBehind) {
  Material m = pbr(vec4(0.0f, 0.0f, 0.0f, 1.0f), 0.0f, 1.0f);
  m.gltf.emissive = vec3(0.0f, 1.0f, 0.0f);
  Scene s = squareScene(m);
  s.background = vec3(1.0f, 0.0f, 0.0f);
  s.camera.from = vec3(0.0f, 0.0f, -3.0f);  // behind the square
  auto back = whitted::test::renderScene(s, RenderSettings{});
  EXPECT_EQ(pixel(back, 16, 16), vec3(1.0f, 0.0f, 0.0f));
  s.materials[0].gltf.doubleSided = true;
  auto both = whitted::test::renderScene(s, RenderSettings{});
  EXPECT_NEAR(pixel(both, 16, 16).y, 1.0f, 1e-5f);
}

TEST_F(GltfMaterials, SpotLightsLightOnlyTheirCone) {
  Scene s;
  s.source = "spot";
  s.materials = {pbr(vec4(1.0f), 0.0f, 1.0f)};
  Mesh floor;
  floor.positions = {{-4, 0, 4}, {4, 0, 4}, {4, 0, -4}, {-4, 0, -4}};
  floor.indices = {{0, 1, 2}, {0, 2, 3}};
  s.meshes.push_back(floor);
  Light spot{{0.0f, 2.0f, 0.0f}, vec3(1.0f), 0.0f};
  spot.spot = true;
  spot.direction = vec3(0.0f, -1.0f, 0.0f);
  spot.innerCone = 0.2f;
  spot.outerCone = 0.4f;
  s.lights.push_back(spot);
  whitted::test::darkSurroundings(s);
  whitted::test::setView(s, {0.0f, 6.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 60.0f, 33, 33);
  s.camera.up = vec3(0.0f, 0.0f, -1.0f);  // image x along world +x
  auto r = whitted::test::renderScene(s, RenderSettings{});
  // Straight below: inside the inner cone, n.l = 1. Two units out: 45 degrees, outside.
  EXPECT_NEAR(pixel(r, 16, 16).x, 1.0f, 1e-3f);
  float twoOut = 16.0f + 2.0f / (6.0f * std::tan(glm::radians(30.0f))) * 16.5f;
  EXPECT_LT(pixel(r, int(twoOut), 16).x, 1e-6f);
  s.lights[0].spot = false;
  auto point = whitted::test::renderScene(s, RenderSettings{});
  EXPECT_GT(pixel(point, int(twoOut), 16).x, 0.3f);
}

TEST_F(GltfMaterials, MissesSeeTheSkyGradient) {
  Scene s = squareScene(pbr(vec4(1.0f), 0.0f, 1.0f));
  s.meshes[0].positions = {{10, 10, 50}, {11, 10, 50}, {11, 11, 50}, {10, 11, 50}};  // behind the camera
  s.ambient.sky = vec3(0.8f, 0.6f, 0.4f);
  s.ambient.ground = vec3(0.2f, 0.1f, 0.0f);
  s.backgroundSky = true;
  auto r = whitted::test::renderScene(s, RenderSettings{});
  // A horizontal ray (the image's middle row): half sky, half ground.
  vec3 mid = 0.5f * (pixel(r, 16, 15) + pixel(r, 16, 16));
  EXPECT_NEAR(mid.x, 0.5f, 5e-3f);
  EXPECT_NEAR(mid.y, 0.35f, 5e-3f);
  EXPECT_GT(pixel(r, 16, 0).x, pixel(r, 16, 31).x);  // brighter above than below
}

TEST_F(GltfMaterials, NormalMapsBendTheShadingNormal) {
  // A tangent-space normal tilted 30 degrees towards +u (= +x), a light 60 degrees from the
  // square's normal towards +x: n.l goes from cos 60 to cos 30.
  Material m = pbr(vec4(1.0f), 0.0f, 1.0f);
  Scene flat = squareScene(m);
  flat.meshes[0].tangents.assign(4, vec4(1.0f, 0.0f, 0.0f, 1.0f));
  flat.lights.push_back(
      Light{{1000.0f * std::sin(glm::radians(60.0f)), 0.0f, 1000.0f * 0.5f}, vec3(1.0f), 0.0f});
  Scene bent = flat;
  bent.materials[0].gltf.normalTexture.texture = 0;
  // (sin 30, 0, cos 30) encoded as n * 0.5 + 0.5 in 8 bits.
  bent.textures = {texture(1, 1, {191, 128, 238, 255}, false)};
  auto a = whitted::test::renderScene(flat, RenderSettings{});
  auto b = whitted::test::renderScene(bent, RenderSettings{});
  EXPECT_NEAR(pixel(a, 16, 16).x, 0.5f, 2e-3f);
  EXPECT_NEAR(pixel(b, 16, 16).x, std::cos(glm::radians(30.0f)), 6e-3f);
}

TEST_F(GltfMaterials, OcclusionScalesOnlyTheAmbient) {
  Material m = pbr(vec4(1.0f), 0.0f, 1.0f);
  m.gltf.occlusionTexture.texture = 0;
  m.gltf.occlusionStrength = 1.0f;
  Scene s = squareScene(m);
  s.textures = {texture(1, 1, {64, 0, 0, 255}, false)};
  s.ambient.sky = s.ambient.ground = vec3(0.5f);
  auto r = whitted::test::renderScene(s, RenderSettings{});
  EXPECT_NEAR(pixel(r, 16, 16).x, 0.5f * 64.0f / 255.0f, 1e-4f);
  s.materials[0].gltf.occlusionStrength = 0.5f;  // 1 + 0.5 (occlusion - 1)
  auto half = whitted::test::renderScene(s, RenderSettings{});
  EXPECT_NEAR(pixel(half, 16, 16).x, 0.5f * (1.0f + 0.5f * (64.0f / 255.0f - 1.0f)), 1e-4f);
}

TEST_F(GltfMaterials, WrapModesApplyPerAxis) {
  // Texels red, green; u runs 0..2 across the square: four bands.
  Material m = pbr(vec4(1.0f), 0.0f, 1.0f);
  m.gltf.baseColorTexture.texture = 0;
  Scene s;
  s.source = "wrap";
  s.materials = {m};
  addSquare(s, 2.0f, 0.0f, 0, 2.0f);
  s.ambient.sky = s.ambient.ground = vec3(1.0f);
  s.background = vec3(0.0f);
  // A narrow view from far away: the square just fills the image, nearly orthographic.
  whitted::test::setView(s, {0.0f, 0.0f, 40.0f}, {0.0f, 0.0f, 0.0f}, 5.72f, 64, 64);
  struct Case {
    Wrap wrap;
    const char* bands;  // the colour of each band, R or G
  } cases[] = {{Wrap::Repeat, "RGRG"}, {Wrap::MirroredRepeat, "RGGR"}, {Wrap::ClampToEdge, "RGGG"}};
  for (const Case& c : cases) {
    Texture t = texture(2, 1, {255, 0, 0, 255, 0, 255, 0, 255});
    t.wrapS = c.wrap;
    t.wrapT = Wrap::ClampToEdge;  // t is in range: the other axis's mode must not matter
    s.textures = {t};
    auto r = whitted::test::renderScene(s, RenderSettings{});
    // The square spans about x in [0, 64) at this distance; band k is centred at 8 + 16 k.
    for (int k = 0; k < 4; ++k) {
      vec3 p = pixel(r, 8 + 16 * k, 32);
      bool red = p.x > 0.9f && p.y<0.1f, green = p.y> 0.9f && p.x < 0.1f;
      EXPECT_TRUE(c.bands[k] == 'R' ? red : green)
          << "wrap mode " << int(c.wrap) << " band " << k << ": " << p.x << " " << p.y;
    }
  }
}

// A slot reads TEXCOORD_1 when it says so, and KHR_texture_transform moves its coordinates;
// the kernels compiled for the scene's features (kFeatureTexCoord1, kFeatureTexTransform) and
// the kernel that compiles everything agree.
TEST_F(GltfMaterials, SecondTexCoordsAndTransformsPickTheTexels) {
  // Texels red, green across u; the square's TEXCOORD_0 runs u 0..1 left to right,
  // TEXCOORD_1 right to left.
  auto bands = [](const Material& m, bool specialize) {
    Scene s;
    s.source = "texcoord";
    s.materials = {m};
    addSquare(s, 2.0f, 0.0f, 0);
    s.meshes[0].uvs1 = {{1.0f, 1.0f}, {0.0f, 1.0f}, {0.0f, 0.0f}, {1.0f, 0.0f}};
    s.textures = {texture(2, 1, {255, 0, 0, 255, 0, 255, 0, 255})};
    s.ambient.sky = s.ambient.ground = vec3(1.0f);
    s.background = vec3(0.0f);
    whitted::test::setView(s, {0.0f, 0.0f, 40.0f}, {0.0f, 0.0f, 0.0f}, 5.72f, 64, 64);
    RenderSettings rs;
    rs.specialize = specialize;
    auto r = whitted::test::renderScene(s, rs);
    std::string out;
    for (int x : {16, 48}) {
      vec3 p = pixel(r, x, 32);
      out += p.x > 0.9f && p.y < 0.1f ? 'R' : (p.y > 0.9f && p.x < 0.1f ? 'G' : '?');
    }
    return out;
  };
  Material m = pbr(vec4(1.0f), 0.0f, 1.0f);
  m.gltf.baseColorTexture.texture = 0;
  Material second = m;
  second.gltf.baseColorTexture.texCoord = 1;
  Material shifted = m;  // u' = u + 0.5 (repeat): the texels trade places
  shifted.gltf.baseColorTexture.transform[2] = glm::vec3(0.5f, 0.0f, 1.0f);
  for (bool specialize : {true, false}) {
    EXPECT_EQ(bands(m, specialize), "RG") << "specialised " << specialize;
    EXPECT_EQ(bands(second, specialize), "GR") << "TEXCOORD_1; specialised " << specialize;
    EXPECT_EQ(bands(shifted, specialize), "GR") << "transformed; specialised " << specialize;
  }
}

TEST_F(GltfMaterials, DistantTexturesAreFilteredByTheRayCone) {
  // A 256 x 256 one-texel checkerboard on a square that covers about 16 x 16 pixels: level 0
  // aliases (pixels near black or white), the mip level of the ray's footprint is grey.
  std::vector<uint8_t> checks;
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) {
      uint8_t v = (x + y) % 2 ? 255 : 0;
      checks.insert(checks.end(), {v, v, v, 255});
    }
  Material m = pbr(vec4(1.0f), 0.0f, 1.0f);
  m.gltf.baseColorTexture.texture = 0;
  Scene s = squareScene(m, 64);
  s.camera.from = vec3(0.0f, 0.0f, 21.0f);  // 16.8 pixels across: no texel grid aligns
  s.ambient.sky = s.ambient.ground = vec3(1.0f);
  Texture t = texture(256, 256, checks);
  t.nearest = false;
  auto spread = [&](bool mipmaps) {
    t.mipmaps = mipmaps;
    s.textures = {t};
    auto r = whitted::test::renderScene(s, RenderSettings{});
    float lo = 1e9f, hi = -1e9f;
    for (int y = 26; y < 38; ++y)
      for (int x = 26; x < 38; ++x) lo = std::min(lo, pixel(r, x, y).x), hi = std::max(hi, pixel(r, x, y).x);
    return std::pair(lo, hi);
  };
  auto [lo0, hi0] = spread(false);
  auto [lo, hi] = spread(true);
  EXPECT_GT(hi0 - lo0, 0.5f) << "level 0 alone aliases";
  EXPECT_GT(lo, 0.4f);  // the mean of black and white in linear light is 0.5
  EXPECT_LT(hi, 0.6f);
}

TEST_F(GltfMaterials, VertexColoursMultiplyTheBaseColour) {
  Material m = pbr(vec4(1.0f, 1.0f, 1.0f, 1.0f), 0.0f, 1.0f);
  Scene s = squareScene(m);
  s.meshes[0].colors.assign(4, vec4(1.0f, 0.5f, 0.25f, 1.0f));
  s.ambient.sky = s.ambient.ground = vec3(1.0f);
  auto r = whitted::test::renderScene(s, RenderSettings{});
  vec3 c = pixel(r, 16, 16);
  EXPECT_NEAR(c.x, 1.0f, 2e-3f);
  EXPECT_NEAR(c.y, 0.5f, 2e-3f);
  EXPECT_NEAR(c.z, 0.25f, 2e-3f);
}

TEST_F(GltfMaterials, ThinWalledTransmissionGoesStraightThroughTinted) {
  // A thin-walled transmissive square in front of a green background: seen through it, the
  // background tinted by the base colour times (1 - Fresnel at normal incidence, 0.04).
  Material m = pbr(vec4(1.0f, 0.5f, 1.0f, 1.0f), 0.0f, 0.0f);
  m.gltf.transmission = 1.0f;
  m.gltf.thinWalled = true;
  Scene s = squareScene(m);
  s.background = vec3(0.0f, 1.0f, 0.0f);
  auto r = whitted::test::renderScene(s, RenderSettings{});
  vec3 c = pixel(r, 16, 16);
  EXPECT_NEAR(c.y, 0.5f * 0.96f + 0.04f * 1.0f, 2e-3f);  // transmitted, plus the reflected background
  EXPECT_LT(c.x, 1e-4f);
}

}  // namespace
