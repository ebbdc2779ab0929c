// glTF loader, issue 14 ("glTF scenes that look the way their authors made them"): the PBR
// material as the file states it (Material::gltf), texture slots, samplers and encodings,
// TEXCOORD_1 / COLOR_0 / TANGENT, generated tangents, spot lights, scenes and cameras by
// name, the sky background; and validateScene on the new fields. Files are written here as
// JSON with data-URI buffers and images.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <stb_image_write.h>

#include "sample_scenes.h"
#include "scene/scene.h"
#include "temp_scene.h"

namespace {

namespace fs = std::filesystem;
using whitted::AlphaMode;
using whitted::MaterialClass;
using whitted::Wrap;

constexpr float kPi = 3.14159265358979f;

std::string base64(const std::string& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  uint32_t acc = 0;
  int bits = 0;
  for (unsigned char c : bytes) {
    acc = (acc << 8) | c;
    bits += 8;
    while (bits >= 6) {
      bits -= 6;
      out += t[(acc >> bits) & 63];
    }
  }
  if (bits > 0) out += t[(acc << (6 - bits)) & 63];
  while (out.size() % 4) out += '=';
  return out;
}

// A PNG of w x h RGBA pixels, all `rgba`.
std::string png(int w, int h, glm::u8vec4 rgba) {
  std::vector<uint8_t> px;
  for (int i = 0; i < w * h; ++i) px.insert(px.end(), {rgba.x, rgba.y, rgba.z, rgba.w});
  std::string out;
  stbi_write_png_to_func(
      [](void* ctx, void* data, int size) {
        static_cast<std::string*>(ctx)->append(static_cast<char*>(data), size);
      },
      &out, w, h, 4, px.data(), w * 4);
  return out;
}

std::string pngUri(int w, int h, glm::u8vec4 rgba) {
  return "data:image/png;base64," + base64(png(w, h, rgba));
}

// Builds a glTF file: vertex data goes into one data-URI buffer, one bufferView per accessor.
struct Gltf {
  std::string buf;
  std::vector<std::string> views, accessors;

  int accessor(const void* data, size_t bytes, size_t count, int componentType, const char* type,
               bool normalized = false) {
    while (buf.size() % 4) buf += '\0';
    views.push_back(R"({"buffer":0,"byteOffset":)" + std::to_string(buf.size()) + R"(,"byteLength":)" +
                    std::to_string(bytes) + "}");
    buf.append(static_cast<const char*>(data), bytes);
    accessors.push_back(R"({"bufferView":)" + std::to_string(views.size() - 1) + R"(,"componentType":)" +
                        std::to_string(componentType) + R"(,"type":")" + type + R"(","count":)" +
                        std::to_string(count) + (normalized ? R"(,"normalized":true)" : "") + "}");
    return static_cast<int>(accessors.size()) - 1;
  }
  int floats(const std::vector<float>& v, const char* type, int comps) {
    return accessor(v.data(), v.size() * 4, v.size() / size_t(comps), 5126, type);
  }
  template <class T>
  int ints(const std::vector<T>& v, int componentType, const char* type, int comps, bool normalized) {
    return accessor(v.data(), v.size() * sizeof(T), v.size() / size_t(comps), componentType, type,
                    normalized);
  }

  // `body`: the other top-level members, without a leading comma.
  std::string json(const std::string& body) const {
    std::string views_, acc;
    for (size_t i = 0; i < views.size(); ++i) views_ += (i ? "," : "") + views[i];
    for (size_t i = 0; i < accessors.size(); ++i) acc += (i ? "," : "") + accessors[i];
    std::string s = R"({"asset":{"version":"2.0"},)";
    if (!buf.empty())
      s += R"("buffers":[{"byteLength":)" + std::to_string(buf.size()) +
           R"(,"uri":"data:application/octet-stream;base64,)" + base64(buf) + R"("}],"bufferViews":[)" +
           views_ + R"(],"accessors":[)" + acc + "],";
    return s + body + "}";
  }
};

whitted::Result<whitted::Scene> loadText(const std::string& name, const std::string& text,
                                         const whitted::LoadOptions& o = {}) {
  return whitted::test::loadSceneText("whitted_scene_gltf_pbr_test", name, text, o);
}

#define ASSERT_LOADED(r) ASSERT_TRUE((r).ok()) << (r).error().message

std::string errorOf(const std::string& name, const std::string& text, const whitted::LoadOptions& o = {}) {
  auto r = loadText(name, text, o);
  if (r.ok()) return "(loaded)";
  EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
  return r.error().message;
}

// The unit square in z = 0 facing +z with glTF-layout uvs (u = x, v = 1 - y), two triangles.
const std::vector<float> kSquare = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
const std::vector<float> kSquareUv = {0, 1, 1, 1, 1, 0, 0, 0};
const std::vector<uint16_t> kSquareIdx = {0, 1, 2, 0, 2, 3};

// One mesh of one primitive per material (material i on mesh i, node i), every mesh the square.
// `attrs` adds attribute members to every primitive, e.g. ,"TEXCOORD_0":1.
std::string squares(Gltf& g, const std::string& materials, int count, const std::string& rest = "",
                    const std::string& attrs = "") {
  int pos = g.floats(kSquare, "VEC3", 3);
  int uv = g.floats(kSquareUv, "VEC2", 2);
  int idx = g.ints(kSquareIdx, 5123, "SCALAR", 1, false);
  std::string nodes, meshes, sceneNodes;
  for (int i = 0; i < count; ++i) {
    std::string c = i ? "," : "";
    nodes += c + R"({"mesh":)" + std::to_string(i) + "}";
    sceneNodes += c + std::to_string(i);
    meshes += c + R"({"primitives":[{"attributes":{"POSITION":)" + std::to_string(pos) + R"(,"TEXCOORD_0":)" +
              std::to_string(uv) + attrs + R"(},"indices":)" + std::to_string(idx) + R"(,"material":)" +
              std::to_string(i) + "}]}";
  }
  return g.json(R"("scene":0,"scenes":[{"nodes":[)" + sceneNodes + R"(]}],"nodes":[)" + nodes +
                R"(],"meshes":[)" + meshes + R"(],"materials":[)" + materials + "]" + rest);
}

TEST(SceneGltfPbr, MaterialFieldsAndExtensions) {
  Gltf g;
  std::string mats =
      R"({"name":"full","pbrMetallicRoughness":{"baseColorFactor":[0.5,0.25,1,0.75],"metallicFactor":0.3,)"
      R"("roughnessFactor":0.6},"emissiveFactor":[1,0.5,0],"alphaMode":"MASK","alphaCutoff":0.3,"doubleSided":true,)"
      R"("extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":4},)"
      R"("KHR_materials_transmission":{"transmissionFactor":0.8},"KHR_materials_ior":{"ior":1.33},)"
      R"("KHR_materials_volume":{"thicknessFactor":0.5,"attenuationColor":[0.5,1,0.25],"attenuationDistance":2},)"
      R"("KHR_materials_specular":{"specularFactor":0.7,"specularColorFactor":[1,0.5,0.2]},)"
      R"("KHR_materials_clearcoat":{"clearcoatFactor":0.9,"clearcoatRoughnessFactor":0.1}}},)"
      R"({"name":"defaults"},)"
      R"({"alphaMode":"BLEND","extensions":{"KHR_materials_volume":{"attenuationDistance":1}}},)"
      R"({"pbrMetallicRoughness":{"metallicFactor":0},"extensions":{"KHR_materials_volume":{"thicknessFactor":0},)"
      R"("KHR_materials_clearcoat":{"clearcoatFactor":0.5}}})";
  std::string ext =
      R"(,"extensionsUsed":["KHR_materials_specular","KHR_materials_emissive_strength","KHR_texture_transform",)"
      R"("KHR_materials_clearcoat"],"extensionsRequired":["KHR_materials_specular","KHR_materials_emissive_strength",)"
      R"("KHR_texture_transform","KHR_materials_clearcoat"])";
  auto r = loadText("pbr.gltf", squares(g, mats, 4, ext));
  ASSERT_LOADED(r);
  ASSERT_EQ(r->materials.size(), 4u);
  for (const whitted::Material& m : r->materials) EXPECT_TRUE(m.pbr);
  const whitted::PbrMaterial& f = r->materials[0].gltf;
  EXPECT_EQ(f.baseColor, glm::vec4(0.5f, 0.25f, 1.0f, 0.75f));
  EXPECT_FLOAT_EQ(f.metallic, 0.3f);
  EXPECT_FLOAT_EQ(f.roughness, 0.6f);
  EXPECT_EQ(f.emissive, glm::vec3(4.0f, 2.0f, 0.0f));  // emissiveFactor x emissiveStrength
  EXPECT_EQ(f.alphaMode, AlphaMode::Mask);
  EXPECT_FLOAT_EQ(f.alphaCutoff, 0.3f);
  EXPECT_TRUE(f.doubleSided);
  EXPECT_FLOAT_EQ(f.transmission, 0.8f);
  EXPECT_FLOAT_EQ(f.ior, 1.33f);
  EXPECT_FALSE(f.thinWalled);  // a volume with thicknessFactor > 0
  EXPECT_NEAR(f.attenuation.x, -std::log(0.5f) / 2.0f, 1e-6f);
  EXPECT_NEAR(f.attenuation.y, 0.0f, 1e-7f);
  EXPECT_NEAR(f.attenuation.z, -std::log(0.25f) / 2.0f, 1e-6f);
  EXPECT_FLOAT_EQ(f.specular, 0.7f);
  EXPECT_EQ(f.specularColor, glm::vec3(1.0f, 0.5f, 0.2f));
  EXPECT_FLOAT_EQ(f.clearcoat, 0.9f);
  EXPECT_FLOAT_EQ(f.clearcoatRoughness, 0.1f);
  EXPECT_EQ(f.baseColorTexture.texture, -1);
  // The class of the tools: transmission first (the same ior and kappa).
  EXPECT_EQ(r->materials[0].cls, MaterialClass::Dielectric);
  EXPECT_FLOAT_EQ(r->materials[0].ior, 1.33f);
  EXPECT_EQ(r->materials[0].absorption, f.attenuation);

  const whitted::PbrMaterial& d = r->materials[1].gltf;  // the glTF defaults
  EXPECT_EQ(d.baseColor, glm::vec4(1.0f));
  EXPECT_EQ(d.metallic, 1.0f);
  EXPECT_EQ(d.roughness, 1.0f);
  EXPECT_EQ(d.emissive, glm::vec3(0.0f));
  EXPECT_EQ(d.alphaMode, AlphaMode::Opaque);
  EXPECT_EQ(d.alphaCutoff, 0.5f);
  EXPECT_FALSE(d.doubleSided);
  EXPECT_EQ(d.transmission, 0.0f);
  EXPECT_EQ(d.ior, 1.5f);
  EXPECT_TRUE(d.thinWalled);
  EXPECT_EQ(d.attenuation, glm::vec3(0.0f));
  EXPECT_EQ(d.specular, 1.0f);
  EXPECT_EQ(d.specularColor, glm::vec3(1.0f));
  EXPECT_EQ(d.clearcoat, 0.0f);
  EXPECT_EQ(d.normalScale, 1.0f);
  EXPECT_EQ(d.occlusionStrength, 1.0f);
  EXPECT_EQ(r->materials[1].cls, MaterialClass::Metal);  // metallicFactor 1, no texture

  const whitted::PbrMaterial& b = r->materials[2].gltf;
  EXPECT_EQ(b.alphaMode, AlphaMode::Blend);
  EXPECT_TRUE(b.thinWalled);                     // a volume without thicknessFactor
  EXPECT_EQ(b.attenuation, glm::vec3(0.0f));     // attenuationColor 1: no absorption
  EXPECT_TRUE(r->materials[3].gltf.thinWalled);  // thicknessFactor 0
  EXPECT_EQ(r->materials[3].cls, MaterialClass::Polished);
  EXPECT_FLOAT_EQ(r->materials[3].gltf.clearcoat, 0.5f);
}

TEST(SceneGltfPbr, DefaultMaterialAndRefusedExtensions) {
  Gltf g;
  int pos = g.floats(kSquare, "VEC3", 3);
  std::string body =
      R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":)" +
      std::to_string(pos) + "}}]}]";
  auto r = loadText("nomat.gltf", g.json(body));
  ASSERT_LOADED(r);
  const whitted::Material& m = r->materials[r->meshes[0].material];
  EXPECT_TRUE(m.pbr);
  EXPECT_EQ(m.cls, MaterialClass::Diffuse);
  EXPECT_EQ(m.gltf.metallic, 0.0f);
  EXPECT_EQ(glm::vec3(m.gltf.baseColor), m.kd);
  std::string sheen = errorOf(
      "sheen.gltf",
      g.json(body +
             R"(,"extensionsUsed":["KHR_materials_sheen"],"extensionsRequired":["KHR_materials_sheen"])"));
  EXPECT_NE(sheen.find("KHR_materials_sheen"), std::string::npos) << sheen;
}

// Six materials, each with one texture slot on texture 0 (one image, one sampler).
TEST(SceneGltfPbr, TextureSlotsAndEncodings) {
  Gltf g;
  std::string mats =
      R"({"pbrMetallicRoughness":{"metallicFactor":0,"baseColorTexture":{"index":0},)"
      R"("metallicRoughnessTexture":{"index":0}},"normalTexture":{"index":0,"scale":0.5},)"
      R"("occlusionTexture":{"index":0,"strength":0.25},"emissiveTexture":{"index":0},)"
      R"("extensions":{"KHR_materials_transmission":{"transmissionFactor":0,"transmissionTexture":{"index":0}}}})";
  std::string rest = R"(,"textures":[{"source":0,"sampler":0}],"samplers":[{}],"images":[{"uri":")" +
                     pngUri(2, 2, {200, 100, 50, 255}) + R"("}])";
  auto r = loadText("slots.gltf", squares(g, mats, 1, rest));
  ASSERT_LOADED(r);
  const whitted::PbrMaterial& p = r->materials[0].gltf;
  ASSERT_EQ(r->textures.size(), 2u);  // one per encoding the slots need
  int srgb = p.baseColorTexture.texture, linear = p.normalTexture.texture;
  ASSERT_GE(srgb, 0);
  ASSERT_GE(linear, 0);
  EXPECT_NE(srgb, linear);
  EXPECT_TRUE(r->textures[srgb].srgb);
  EXPECT_FALSE(r->textures[linear].srgb);
  EXPECT_EQ(p.emissiveTexture.texture, srgb);
  EXPECT_EQ(p.metallicRoughnessTexture.texture, linear);
  EXPECT_EQ(p.occlusionTexture.texture, linear);
  EXPECT_EQ(p.transmissionTexture.texture, linear);
  EXPECT_EQ(r->textures[srgb].rgba, r->textures[linear].rgba);  // the same pixels
  EXPECT_EQ(r->textures[srgb].width, 2);
  EXPECT_EQ(r->textures[srgb].rgba[0], 200);
  EXPECT_FLOAT_EQ(p.normalScale, 0.5f);
  EXPECT_FLOAT_EQ(p.occlusionStrength, 0.25f);
  EXPECT_EQ(r->materials[0].texture, srgb);  // the one-class view keeps the base colour texture
  for (const whitted::TextureRef* ref : {&p.baseColorTexture, &p.normalTexture, &p.transmissionTexture}) {
    EXPECT_EQ(ref->texCoord, 0);
    EXPECT_EQ(ref->transform, glm::mat3(1.0f));
  }
}

TEST(SceneGltfPbr, SamplerWrapModesPerAxisAndFilters) {
  Gltf g;
  std::string mats;
  for (int i = 0; i < 5; ++i)
    mats += std::string(i ? "," : "") +
            R"({"pbrMetallicRoughness":{"metallicFactor":0,"baseColorTexture":{"index":)" +
            std::to_string(i) + "}}}";
  std::string rest =
      R"(,"textures":[{"source":0,"sampler":0},{"source":0,"sampler":1},{"source":0},{"source":0,"sampler":2},)"
      R"({"source":0,"sampler":3}],)"
      R"("samplers":[{"wrapS":33648,"wrapT":33071,"magFilter":9728,"minFilter":9729},{},)"
      R"({"wrapS":33071,"wrapT":10497,"minFilter":9987},{"wrapS":10497,"wrapT":33648,"minFilter":9728}],)"
      R"("images":[{"uri":")" +
      pngUri(1, 1, {10, 20, 30, 40}) + R"("}])";
  auto r = loadText("samplers.gltf", squares(g, mats, 5, rest));
  ASSERT_LOADED(r);
  auto tex = [&](int m) -> const whitted::Texture& {
    return r->textures[r->materials[m].gltf.baseColorTexture.texture];
  };
  EXPECT_EQ(tex(0).wrapS, Wrap::MirroredRepeat);
  EXPECT_EQ(tex(0).wrapT, Wrap::ClampToEdge);
  EXPECT_TRUE(tex(0).nearest);
  EXPECT_FALSE(tex(0).mipmaps);  // minFilter LINEAR: no mip chain
  for (int m : {1, 2}) {         // an empty sampler, and none
    EXPECT_EQ(tex(m).wrapS, Wrap::Repeat);
    EXPECT_EQ(tex(m).wrapT, Wrap::Repeat);
    EXPECT_FALSE(tex(m).nearest);
    EXPECT_TRUE(tex(m).mipmaps);
  }
  // Same image and sampler state: one texture.
  EXPECT_EQ(r->materials[1].gltf.baseColorTexture.texture, r->materials[2].gltf.baseColorTexture.texture);
  EXPECT_EQ(tex(3).wrapS, Wrap::ClampToEdge);
  EXPECT_EQ(tex(3).wrapT, Wrap::Repeat);
  EXPECT_TRUE(tex(3).mipmaps);  // LINEAR_MIPMAP_LINEAR
  EXPECT_EQ(tex(4).wrapS, Wrap::Repeat);
  EXPECT_EQ(tex(4).wrapT, Wrap::MirroredRepeat);
  EXPECT_FALSE(tex(4).mipmaps);  // NEAREST
  EXPECT_EQ(r->textures.size(), 4u);
  for (const whitted::Texture& t : r->textures) {
    EXPECT_TRUE(t.srgb);
    EXPECT_EQ(t.rgba, std::vector<uint8_t>({10, 20, 30, 40}));
  }
}

TEST(SceneGltfPbr, TexCoordSetsAndTextureTransform) {
  Gltf g;
  std::string tt = R"("KHR_texture_transform":{"offset":[0.5,0.25],"rotation":1.5707963268,"scale":[2,3]})";
  std::string mats =
      R"({"pbrMetallicRoughness":{"metallicFactor":0,"baseColorTexture":{"index":0,"texCoord":1,"extensions":{)" +
      tt +
      R"(}}},"normalTexture":{"index":0,"texCoord":0,"extensions":{"KHR_texture_transform":{"texCoord":1}}},)"
      R"("extensions":{"KHR_materials_transmission":{"transmissionFactor":0.5,"transmissionTexture":{"index":0,)"
      R"("extensions":{"KHR_texture_transform":{"offset":[1,2]}}}}}})";
  std::string rest =
      R"(,"textures":[{"source":0}],"images":[{"uri":")" + pngUri(1, 1, {1, 2, 3, 4}) + R"("}])";
  int uv1 = g.floats({0, 0, 1, 0, 1, 1, 0, 1}, "VEC2", 2);
  auto r = loadText("transform.gltf", squares(g, mats, 1, rest, R"(,"TEXCOORD_1":)" + std::to_string(uv1)));
  ASSERT_LOADED(r);
  const whitted::PbrMaterial& p = r->materials[0].gltf;
  EXPECT_EQ(p.baseColorTexture.texCoord, 1);
  EXPECT_EQ(r->materials[0].texture, -1);  // the one-class view reads TEXCOORD_0 only
  // T * R * S: scale (2, 3), then a quarter turn counter-clockwise, then the offset.
  glm::vec3 a = p.baseColorTexture.transform * glm::vec3(1, 0, 1);
  glm::vec3 b = p.baseColorTexture.transform * glm::vec3(0, 1, 1);
  EXPECT_NEAR(a.x, 0.5f, 1e-6f);  // (1,0) -> (2,0) -> (0,2) -> (0.5, 2.25)
  EXPECT_NEAR(a.y, 2.25f, 1e-6f);
  EXPECT_NEAR(b.x, -2.5f, 1e-6f);  // (0,1) -> (0,3) -> (-3,0) -> (-2.5, 0.25)
  EXPECT_NEAR(b.y, 0.25f, 1e-6f);
  EXPECT_NEAR(a.z, 1.0f, 1e-6f);
  EXPECT_EQ(p.normalTexture.texCoord, 1);  // the extension's texCoord overrides the slot's
  EXPECT_EQ(p.normalTexture.transform, glm::mat3(1.0f));
  EXPECT_EQ(p.transmissionTexture.texCoord, 0);
  glm::vec3 o = p.transmissionTexture.transform * glm::vec3(0.25f, 0.5f, 1.0f);
  EXPECT_EQ(o, glm::vec3(1.25f, 2.5f, 1.0f));
  ASSERT_EQ(r->meshes[0].uvs1.size(), 4u);
  EXPECT_EQ(r->meshes[0].uvs1[2], glm::vec2(1, 1));

  Gltf g2;
  std::string bad = R"({"name":"far","pbrMetallicRoughness":{"baseColorTexture":{"index":0,"texCoord":2}}})";
  std::string e = errorOf("texcoord2.gltf", squares(g2, bad, 1, rest));
  EXPECT_NE(e.find("material 0 'far'"), std::string::npos) << e;
  EXPECT_NE(e.find("TEXCOORD_2"), std::string::npos) << e;
}

TEST(SceneGltfPbr, MetalClassFromTheMetallicTexture) {
  // metallic = factor x mean blue of the metallic-roughness texture (B = metallic).
  Gltf g;
  std::string mats;
  const std::pair<double, int> cases[] = {{1.0, 0}, {1.0, 1}, {0.4, 1}, {0.8, 2}};
  for (int i = 0; i < 4; ++i)
    mats += std::string(i ? "," : "") + R"({"pbrMetallicRoughness":{"metallicFactor":)" +
            std::to_string(cases[i].first) + R"(,"metallicRoughnessTexture":{"index":)" +
            std::to_string(cases[i].second) + "}}}";
  std::string rest = R"(,"textures":[{"source":0},{"source":1},{"source":2}],"images":[{"uri":")" +
                     pngUri(2, 2, {0, 255, 0, 255}) + R"("},{"uri":")" + pngUri(2, 2, {0, 128, 255, 255}) +
                     R"("},{"uri":")" + pngUri(2, 2, {0, 128, 128, 255}) + R"("}])";
  auto r = loadText("mr.gltf", squares(g, mats, 4, rest));
  ASSERT_LOADED(r);
  EXPECT_EQ(r->materials[0].cls, MaterialClass::Diffuse);  // factor 1 but blue 0: not a metal
  EXPECT_EQ(r->materials[1].cls, MaterialClass::Metal);    // 1 x 1
  EXPECT_EQ(r->materials[2].cls, MaterialClass::Diffuse);  // 0.4 x 1
  EXPECT_EQ(r->materials[3].cls, MaterialClass::Diffuse);  // 0.8 x 0.5
  EXPECT_FLOAT_EQ(r->materials[0].gltf.metallic, 1.0f);    // the factor itself is kept
  EXPECT_FALSE(r->textures[r->materials[0].gltf.metallicRoughnessTexture.texture].srgb);
}

TEST(SceneGltfPbr, VertexColorsAndSecondUvSet) {
  Gltf g;
  int pos = g.floats(kSquare, "VEC3", 3);
  int idx = g.ints(kSquareIdx, 5123, "SCALAR", 1, false);
  int c8 = g.ints(std::vector<uint8_t>{255, 128, 0, 64, 0, 0, 0, 0, 255, 255, 255, 255, 51, 102, 153, 204},
                  5121, "VEC4", 4, true);
  int cf = g.floats({0.1f, 0.2f, 0.3f, 1, 1, 1, 0, 0, 0, 0.5f, 0.5f, 0.5f}, "VEC3", 3);
  int c16 = g.ints(std::vector<uint16_t>{65535, 0, 32768, 0, 0, 0, 0, 0, 0, 0, 0, 0}, 5123, "VEC3", 3, true);
  int uv1 = g.floats({0.5f, 0.5f, 1, 0, 1, 1, 0, 1}, "VEC2", 2);
  int raw8 =
      g.ints(std::vector<uint8_t>{1, 2, 3, 4, 1, 2, 3, 4, 1, 2, 3, 4, 1, 2, 3, 4}, 5121, "VEC4", 4, false);
  auto prim = [&](int color, const std::string& more) {
    return R"({"attributes":{"POSITION":)" + std::to_string(pos) + R"(,"COLOR_0":)" + std::to_string(color) +
           more + R"(},"indices":)" + std::to_string(idx) + "}";
  };
  std::string body = R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[)" +
                     prim(c8, R"(,"TEXCOORD_1":)" + std::to_string(uv1)) + "," + prim(cf, "") + "," +
                     prim(c16, "") + "]}]";
  auto r = loadText("colors.gltf", g.json(body));
  ASSERT_LOADED(r);
  ASSERT_EQ(r->meshes.size(), 3u);
  const auto& a = r->meshes[0].colors;
  ASSERT_EQ(a.size(), 4u);
  EXPECT_NEAR(a[0].x, 1.0f, 1e-6f);
  EXPECT_NEAR(a[0].y, 128.0f / 255.0f, 1e-6f);
  EXPECT_NEAR(a[0].w, 64.0f / 255.0f, 1e-6f);
  EXPECT_NEAR(a[3].z, 0.6f, 1e-6f);
  ASSERT_EQ(r->meshes[0].uvs1.size(), 4u);
  EXPECT_EQ(r->meshes[0].uvs1[0], glm::vec2(0.5f, 0.5f));
  EXPECT_TRUE(r->meshes[0].uvs.empty());
  const auto& b = r->meshes[1].colors;  // float VEC3: alpha 1
  ASSERT_EQ(b.size(), 4u);
  EXPECT_EQ(b[0], glm::vec4(0.1f, 0.2f, 0.3f, 1.0f));
  EXPECT_EQ(b[3].w, 1.0f);
  EXPECT_TRUE(r->meshes[1].uvs1.empty());
  const auto& c = r->meshes[2].colors;  // normalized unsigned short VEC3
  EXPECT_NEAR(c[0].x, 1.0f, 1e-6f);
  EXPECT_NEAR(c[0].z, 32768.0f / 65535.0f, 1e-6f);
  EXPECT_EQ(c[0].w, 1.0f);
  std::string bad =
      R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[)" + prim(raw8, "") + "]}]";
  std::string e = errorOf("rawcolor.gltf", g.json(bad));
  EXPECT_NE(e.find("COLOR_0"), std::string::npos) << e;
}

// A square with TANGENT (1,0,0,w) under a node transform.
std::string tangentSquare(const std::string& node, float w, bool normalTexture) {
  Gltf g;
  int pos = g.floats(kSquare, "VEC3", 3);
  int uv = g.floats(kSquareUv, "VEC2", 2);
  int idx = g.ints(kSquareIdx, 5123, "SCALAR", 1, false);
  int tan = g.floats({1, 0, 0, w, 1, 0, 0, w, 1, 0, 0, w, 1, 0, 0, w}, "VEC4", 4);
  std::string mat = normalTexture ? R"(,"material":0)" : "";
  std::string tex = normalTexture
                        ? R"(,"materials":[{"normalTexture":{"index":0}}],"textures":[{"source":0}],)"
                          R"("images":[{"uri":")" +
                              pngUri(1, 1, {128, 128, 255, 255}) + R"("}])"
                        : "";
  return g.json(R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0)" + node +
                R"(}],"meshes":[{"primitives":[{"attributes":{"POSITION":)" + std::to_string(pos) +
                R"(,"TEXCOORD_0":)" + std::to_string(uv) + R"(,"TANGENT":)" + std::to_string(tan) +
                R"(},"indices":)" + std::to_string(idx) + mat + "}]}]" + tex);
}

TEST(SceneGltfPbr, TangentsFollowTheNodeTransform) {
  // A quarter turn about z: (1,0,0) -> (0,1,0).
  auto rot =
      loadText("tan_rot.gltf", tangentSquare(R"(,"rotation":[0,0,0.70710678,0.70710678])", 1.0f, true));
  ASSERT_LOADED(rot);
  for (const glm::vec4& t : rot->meshes[0].tangents) {
    EXPECT_NEAR(t.x, 0.0f, 1e-6f);
    EXPECT_NEAR(t.y, 1.0f, 1e-6f);
    EXPECT_EQ(t.w, 1.0f);
  }
  // A non-uniform scale: renormalised.
  auto sc = loadText("tan_scale.gltf", tangentSquare(R"(,"scale":[4,1,1])", -1.0f, false));
  ASSERT_LOADED(sc);
  ASSERT_EQ(sc->meshes[0].tangents.size(), 4u);  // kept without a normal texture too
  for (const glm::vec4& t : sc->meshes[0].tangents) {
    EXPECT_NEAR(t.x, 1.0f, 1e-6f);
    EXPECT_EQ(t.w, -1.0f);
  }
  // A mirror flips w, as it flips the winding.
  auto mir = loadText("tan_mirror.gltf", tangentSquare(R"(,"scale":[-1,1,1])", 1.0f, true));
  ASSERT_LOADED(mir);
  for (const glm::vec4& t : mir->meshes[0].tangents) {
    EXPECT_NEAR(t.x, -1.0f, 1e-6f);
    EXPECT_EQ(t.w, -1.0f);
  }
  // w that is not +-1 in the file is made +-1 by its sign.
  auto half = loadText("tan_half.gltf", tangentSquare("", 0.5f, false));
  ASSERT_LOADED(half);
  EXPECT_EQ(half->meshes[0].tangents[0].w, 1.0f);
}

// Squares without TANGENT: `uv0`/`uv1` their coordinate sets, material 0 with or without a
// normal texture reading set `set`.
std::string untangentSquare(const std::vector<float>& uv0, const std::vector<float>& uv1, int set,
                            bool normalTexture, const std::string& node = "") {
  Gltf g;
  int pos = g.floats(kSquare, "VEC3", 3);
  int a = g.floats(uv0, "VEC2", 2);
  int b = g.floats(uv1, "VEC2", 2);
  int idx = g.ints(kSquareIdx, 5123, "SCALAR", 1, false);
  std::string mat = normalTexture ? R"({"normalTexture":{"index":0,"texCoord":)" + std::to_string(set) + "}}"
                                  : R"({"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}})";
  return g.json(R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0)" + node +
                R"(}],"meshes":[{"primitives":[{"attributes":{"POSITION":)" + std::to_string(pos) +
                R"(,"TEXCOORD_0":)" + std::to_string(a) + R"(,"TEXCOORD_1":)" + std::to_string(b) +
                R"(},"indices":)" + std::to_string(idx) + R"(,"material":0}]}],"materials":[)" + mat +
                R"(],"textures":[{"source":0}],"images":[{"uri":")" + pngUri(1, 1, {128, 128, 255, 255}) +
                R"("}])");
}

TEST(SceneGltfPbr, TangentsGeneratedForNormalTextures) {
  const std::vector<float> mirrored = {1, 1, 0, 1, 0, 0, 1, 0};  // u = 1 - x
  auto r = loadText("gen.gltf", untangentSquare(kSquareUv, mirrored, 0, true));
  ASSERT_LOADED(r);
  const whitted::Mesh& m = r->meshes[0];
  ASSERT_EQ(m.tangents.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    const glm::vec4& t = m.tangents[i];
    EXPECT_NEAR(glm::dot(glm::vec3(t), m.normals[i]), 0.0f, 1e-6f);  // orthogonal to n
    EXPECT_NEAR(t.x, 1.0f, 1e-6f);                                   // along +u
    EXPECT_EQ(t.w, 1.0f);  // right-handed: w cross(n, t) = +y, the image's up (-v)
  }
  // The normal texture's own set: TEXCOORD_1, mirrored in u.
  auto s1 = loadText("gen1.gltf", untangentSquare(kSquareUv, mirrored, 1, true));
  ASSERT_LOADED(s1);
  for (const glm::vec4& t : s1->meshes[0].tangents) {
    EXPECT_NEAR(t.x, -1.0f, 1e-6f);
    EXPECT_EQ(t.w, -1.0f);
  }
  // Generated in world space: a mirroring node gives what the transformed TANGENT gives.
  auto mir =
      loadText("genmirror.gltf", untangentSquare(kSquareUv, mirrored, 0, true, R"(,"scale":[-1,1,1])"));
  ASSERT_LOADED(mir);
  for (const glm::vec4& t : mir->meshes[0].tangents) {
    EXPECT_NEAR(t.x, -1.0f, 1e-6f);
    EXPECT_EQ(t.w, -1.0f);
  }
  // No normal texture: no tangents.
  auto none = loadText("gennone.gltf", untangentSquare(kSquareUv, mirrored, 0, false));
  ASSERT_LOADED(none);
  EXPECT_TRUE(none->meshes[0].tangents.empty());
}

TEST(SceneGltfPbr, SpotLights) {
  Gltf g;
  int pos = g.floats(kSquare, "VEC3", 3);
  std::string body =
      R"("scenes":[{"nodes":[0,1,2,3,4]}],"nodes":[{"mesh":0},)"
      R"({"translation":[0,5,0],"rotation":[-0.70710678,0,0,0.70710678],"extensions":{"KHR_lights_punctual":{"light":0}}},)"
      R"({"extensions":{"KHR_lights_punctual":{"light":1}}},{"extensions":{"KHR_lights_punctual":{"light":2}}},)"
      R"({"extensions":{"KHR_lights_punctual":{"light":3}}}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":)" +
      std::to_string(pos) +
      R"(}}]}],"extensions":{"KHR_lights_punctual":{"lights":[)"
      R"({"type":"spot","intensity":2,"spot":{"innerConeAngle":0.2,"outerConeAngle":0.6}},)"
      R"({"type":"spot","spot":{}},{"type":"spot","spot":{"innerConeAngle":2.5,"outerConeAngle":3.0}},{"type":"point"}]}})";
  auto r = loadText("spots.gltf", g.json(body));
  ASSERT_LOADED(r);
  ASSERT_EQ(r->lights.size(), 4u);
  const whitted::Light& a = r->lights[0];
  EXPECT_TRUE(a.spot);
  EXPECT_NEAR(a.direction.x, 0.0f, 1e-6f);  // the node's -Z turned to -Y
  EXPECT_NEAR(a.direction.y, -1.0f, 1e-6f);
  EXPECT_NEAR(a.direction.z, 0.0f, 1e-6f);
  EXPECT_FLOAT_EQ(a.innerCone, 0.2f);
  EXPECT_FLOAT_EQ(a.outerCone, 0.6f);
  EXPECT_NEAR(a.position.y, 5.0f, 1e-6f);
  float d = std::max(glm::length(a.position - glm::vec3(0.5f, 0.5f, 0.0f)),
                     0.5f * glm::length(glm::vec3(1, 1, 0)) * 0.5f);
  EXPECT_NEAR(a.color.x, 2.0f / (d * d), 1e-5f);  // the point light's conversion
  const whitted::Light& b = r->lights[1];         // the defaults
  EXPECT_TRUE(b.spot);
  EXPECT_EQ(b.innerCone, 0.0f);
  EXPECT_NEAR(b.outerCone, kPi / 4.0f, 1e-6f);
  EXPECT_NEAR(b.direction.z, -1.0f, 1e-6f);
  const whitted::Light& c = r->lights[2];  // clamped: 0 <= inner < outer <= pi/2
  EXPECT_NEAR(c.outerCone, kPi / 2.0f, 1e-6f);
  EXPECT_LT(c.innerCone, c.outerCone);
  EXPECT_GE(c.innerCone, 0.0f);
  EXPECT_FALSE(r->lights[3].spot);
  EXPECT_TRUE(whitted::validateScene(*r).ok());
}

// Two scenes and two camera nodes in each.
std::string scenesAndCameras() {
  Gltf g;
  int tri = g.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
  int quad = g.floats(kSquare, "VEC3", 3);
  return g.json(R"("scene":0,"scenes":[{"name":"first","nodes":[0,2,3]},{"name":"second","nodes":[1,2,3]}],)"
                R"("nodes":[{"mesh":0},{"mesh":1},{"name":"CamNodeA","camera":0,"translation":[0,0,5]},)"
                R"({"name":"CamNodeB","camera":1,"translation":[1,2,9]}],)"
                R"("cameras":[{"name":"Wide","type":"perspective","perspective":{"yfov":1.0,"znear":0.1}},)"
                R"({"name":"Tele","type":"perspective","perspective":{"yfov":0.3,"znear":0.1}}],)"
                R"("meshes":[{"primitives":[{"attributes":{"POSITION":)" +
                std::to_string(tri) + R"(}}]},{"primitives":[{"attributes":{"POSITION":)" +
                std::to_string(quad) + R"(},"mode":6}]}])");
}

TEST(SceneGltfPbr, SceneAndCameraByName) {
  const std::string text = scenesAndCameras();
  whitted::LoadOptions o;
  auto first = loadText("named.gltf", text, o);
  ASSERT_LOADED(first);
  EXPECT_EQ(first->triangleCount(), 1u);
  EXPECT_NEAR(first->camera.from.z, 5.0f, 1e-6f);  // camera 0 by default
  o.gltfSceneName = "second";
  auto second = loadText("named.gltf", text, o);
  ASSERT_LOADED(second);
  EXPECT_EQ(second->triangleCount(), 2u);
  o.gltfScene = 0;  // the name wins over the index
  auto stillSecond = loadText("named.gltf", text, o);
  ASSERT_LOADED(stillSecond);
  EXPECT_EQ(stillSecond->triangleCount(), 2u);

  whitted::LoadOptions c;
  c.gltfCameraName = "CamNodeB";  // a node's name
  auto b = loadText("named.gltf", text, c);
  ASSERT_LOADED(b);
  EXPECT_EQ(b->camera.from, glm::vec3(1, 2, 9));
  EXPECT_NEAR(b->camera.fovY, 0.3f * 180.0f / kPi, 1e-4f);
  c.gltfCameraName = "Wide";  // a camera's name
  c.gltfCamera = 1;           // the name wins over the index
  auto a = loadText("named.gltf", text, c);
  ASSERT_LOADED(a);
  EXPECT_EQ(a->camera.from, glm::vec3(0, 0, 5));
  whitted::LoadOptions i;
  i.gltfCamera = 1;
  auto byIndex = loadText("named.gltf", text, i);
  ASSERT_LOADED(byIndex);
  EXPECT_EQ(byIndex->camera.from, glm::vec3(1, 2, 9));

  whitted::LoadOptions badScene;
  badScene.gltfSceneName = "third";
  std::string e = errorOf("named.gltf", text, badScene);
  EXPECT_NE(e.find("'third'"), std::string::npos) << e;
  EXPECT_NE(e.find("'first'"), std::string::npos) << e;  // what exists
  EXPECT_NE(e.find("'second'"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  whitted::LoadOptions badCamera;
  badCamera.gltfCameraName = "Zoom";
  e = errorOf("named.gltf", text, badCamera);
  EXPECT_NE(e.find("'Zoom'"), std::string::npos) << e;
  EXPECT_NE(e.find("CamNodeA"), std::string::npos) << e;
  EXPECT_NE(e.find("Tele"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  whitted::LoadOptions badIndex;
  badIndex.gltfCamera = 2;
  e = errorOf("named.gltf", text, badIndex);
  EXPECT_NE(e.find("camera 2 does not exist"), std::string::npos) << e;
  EXPECT_NE(e.find("CamNodeB"), std::string::npos) << e;
}

TEST(SceneGltfPbr, BackgroundIsTheSky) {
  auto r = loadText("named.gltf", scenesAndCameras());
  ASSERT_LOADED(r);
  EXPECT_TRUE(r->backgroundSky);
  auto j = whitted::loadSceneFromMemory(R"({"objects":[{"type":"sphere","center":[0,0,0],"radius":1}]})",
                                        ".json", "sky.json");
  ASSERT_LOADED(j);
  EXPECT_FALSE(j->backgroundSky);
  fs::path shared = whitted::test::sampleScenes() / "gltf";
  if (!fs::exists(shared)) GTEST_SKIP() << whitted::test::sampleScenesAbsent(shared);
  for (const char* f : {"Box/glTF-Binary/Box.glb", "Duck/glTF-Binary/Duck.glb"}) {
    auto s = whitted::loadScene((shared / f).string());
    ASSERT_LOADED(s);
    EXPECT_TRUE(s->backgroundSky) << f;
  }
}

TEST(SceneGltfPbr, JsonMeshKeepsItsGltfTextures) {
  // A JSON scene with its own texture, embedding a glTF mesh with two textures: the embedded
  // material's texture references follow the textures into the JSON scene.
  fs::path dir = fs::temp_directory_path() / "whitted_scene_gltf_pbr_test";
  fs::create_directories(dir);
  Gltf g;
  std::string mats = R"({"pbrMetallicRoughness":{"metallicFactor":0,"baseColorTexture":{"index":0}},)"
                     R"("normalTexture":{"index":0}})";
  std::string rest =
      R"(,"textures":[{"source":0}],"images":[{"uri":")" + pngUri(3, 1, {9, 8, 7, 6}) + R"("}])";
  whitted::test::TempFile mesh("whitted_scene_gltf_pbr_test", "embedded.gltf", squares(g, mats, 1, rest));
  whitted::test::TempFile tex("whitted_scene_gltf_pbr_test", "json_tex.png", png(1, 2, {1, 1, 1, 1}));
  whitted::test::TempFile scene(
      "whitted_scene_gltf_pbr_test", "embed.json",
      R"({"materials":{"t":{"class":"diffuse","texture":"json_tex.png"}},"objects":[)"
      R"({"type":"sphere","center":[0,0,5],"radius":1,"material":"t"},)"
      R"({"type":"mesh","file":"embedded.gltf"}]})");
  auto r = whitted::loadScene(scene.path);
  ASSERT_LOADED(r);
  ASSERT_EQ(r->textures.size(), 3u);
  const whitted::Material& m = r->materials[r->meshes[0].material];
  ASSERT_TRUE(m.pbr);
  const whitted::Texture& base = r->textures[m.gltf.baseColorTexture.texture];
  const whitted::Texture& normal = r->textures[m.gltf.normalTexture.texture];
  EXPECT_EQ(base.width, 3);
  EXPECT_TRUE(base.srgb);
  EXPECT_EQ(normal.width, 3);
  EXPECT_FALSE(normal.srgb);
  EXPECT_EQ(m.texture, m.gltf.baseColorTexture.texture);
  ASSERT_EQ(r->meshes[0].tangents.size(), 4u);  // generated for the normal texture
  EXPECT_FALSE(r->backgroundSky);               // the JSON scene's, not the mesh file's
}

// validateScene on the fields of issue 14.
TEST(SceneGltfPbr, ValidateNewFields) {
  whitted::Scene s;
  s.materials.push_back(whitted::Material{});
  s.materials[0].pbr = true;
  whitted::Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.indices = {{0, 1, 2}};
  s.meshes.push_back(m);
  s.lights.push_back(whitted::Light{});
  ASSERT_TRUE(whitted::validateScene(s).ok()) << whitted::validateScene(s).error().message;
  auto expectInvalid = [&](const char* what, auto change, const char* needle) {
    whitted::Scene t = s;
    change(t);
    whitted::Status st = whitted::validateScene(t);
    ASSERT_FALSE(st.ok()) << what;
    EXPECT_NE(st.error().message.find(needle), std::string::npos) << what << ": " << st.error().message;
  };
  expectInvalid(
      "uvs1 count",
      [](whitted::Scene& t) {
        t.meshes[0].uvs1 = {{0, 0}};
      },
      "second texture coordinate");
  expectInvalid(
      "uvs1 nan", [](whitted::Scene& t) { t.meshes[0].uvs1.assign(3, glm::vec2(NAN, 0)); }, "non-finite");
  expectInvalid(
      "tangent count",
      [](whitted::Scene& t) {
        t.meshes[0].tangents = {{1, 0, 0, 1}};
      },
      "tangent count");
  expectInvalid(
      "tangent w", [](whitted::Scene& t) { t.meshes[0].tangents.assign(3, glm::vec4(1, 0, 0, 0.5f)); },
      "handedness");
  expectInvalid(
      "tangent inf", [](whitted::Scene& t) { t.meshes[0].tangents.assign(3, glm::vec4(INFINITY, 0, 0, 1)); },
      "non-finite tangent");
  expectInvalid(
      "color count",
      [](whitted::Scene& t) {
        t.meshes[0].colors = {{1, 1, 1, 1}};
      },
      "colour count");
  expectInvalid(
      "color nan", [](whitted::Scene& t) { t.meshes[0].colors.assign(3, glm::vec4(1, 1, 1, NAN)); },
      "vertex colour");
  expectInvalid(
      "texture ref", [](whitted::Scene& t) { t.materials[0].gltf.normalTexture.texture = 0; },
      "normal texture index 0 out of range");
  expectInvalid(
      "texcoord", [](whitted::Scene& t) { t.materials[0].gltf.emissiveTexture.texCoord = 2; },
      "coordinate set 2");
  expectInvalid(
      "metallic", [](whitted::Scene& t) { t.materials[0].gltf.metallic = 1.5f; }, "metallic");
  expectInvalid(
      "cone order",
      [](whitted::Scene& t) {
        t.lights[0].spot = true;
        t.lights[0].innerCone = 0.5f;
        t.lights[0].outerCone = 0.5f;
      },
      "cone");
  expectInvalid(
      "cone range",
      [](whitted::Scene& t) {
        t.lights[0].spot = true;
        t.lights[0].outerCone = 2.0f;
      },
      "cone");
  expectInvalid(
      "direction",
      [](whitted::Scene& t) {
        t.lights[0].spot = true;
        t.lights[0].direction = glm::vec3(0, 0, 2);
      },
      "direction");
  whitted::Scene ok = s;
  ok.meshes[0].uvs1.assign(3, glm::vec2(0.5f));
  ok.meshes[0].tangents.assign(3, glm::vec4(1, 0, 0, -1));
  ok.meshes[0].colors.assign(3, glm::vec4(0.5f));
  ok.lights[0].spot = true;
  EXPECT_TRUE(whitted::validateScene(ok).ok()) << whitted::validateScene(ok).error().message;
}

}  // namespace
