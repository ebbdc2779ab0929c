// Every third-party sample scene (SPD NFF, glTF sample models; $WHITTED_SCENES, default
// ../shared/scenes, see sample_scenes.h) loads; every malformed glTF file is either refused with
// a message naming it or loads and validates; the fuzz regressions under tests/fuzz/regressions
// never crash.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "sample_scenes.h"
#include "scene/scene.h"

namespace {

namespace fs = std::filesystem;

fs::path sharedScenes() { return whitted::test::sampleScenes(); }

std::vector<std::string> filesUnder(const fs::path& dir, std::initializer_list<const char*> exts,
                                    bool skipMalformed) {
  std::vector<std::string> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string p = e.path().string();
    if (skipMalformed && p.find("/malformed/") != std::string::npos) continue;
    std::string ext = e.path().extension().string();
    for (const char* x : exts)
      if (ext == x) out.push_back(p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string shortName(const std::string& path) {
  std::string s = fs::relative(path, sharedScenes()).string();
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
}

// The original Capsaicin Sponza requires AMD_split_roughnessMetallic (see the scenes README):
// it must be refused, naming the extension.
bool expectedToFail(const std::string& path) {
  return path.find("Sponza_original_capsaicin") != std::string::npos;
}

class SceneCorpus : public testing::TestWithParam<std::string> {};

TEST_P(SceneCorpus, Loads) {
  const std::string& path = GetParam();
  if (path.empty()) GTEST_SKIP() << whitted::test::sampleScenesAbsent(sharedScenes());
  auto t0 = std::chrono::steady_clock::now();
  whitted::Result<whitted::Scene> r = whitted::loadScene(path);
  double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (expectedToFail(path)) {
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("AMD_split_roughnessMetallic"), std::string::npos) << r.error().message;
    return;
  }
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(whitted::validateScene(*r).ok());
  EXPECT_GT(r->triangleCount() + r->spheres.size(), 0u);
  EXPECT_FALSE(r->lights.empty());
  RecordProperty("load_ms", std::to_string(static_cast<int>(ms)));
  std::printf("    %-60s %8zu triangles %7zu spheres %6.0f ms\n", fs::relative(path, sharedScenes()).c_str(),
              r->triangleCount(), r->spheres.size(), ms);
}

std::vector<std::string> corpusFiles() {
  std::vector<std::string> files = filesUnder(sharedScenes() / "spd", {".nff"}, true);
  std::vector<std::string> gltf = filesUnder(sharedScenes() / "gltf", {".gltf", ".glb"}, true);
  files.insert(files.end(), gltf.begin(), gltf.end());
  if (files.empty()) files.push_back("");  // keeps the suite instantiated; the test skips
  return files;
}

INSTANTIATE_TEST_SUITE_P(Shared, SceneCorpus, testing::ValuesIn(corpusFiles()),
                         [](const testing::TestParamInfo<std::string>& i) {
                           return i.param.empty() ? std::string("absent") : shortName(i.param);
                         });

class SceneMalformed : public testing::TestWithParam<std::string> {};

TEST_P(SceneMalformed, ErrorsOrValidates) {
  const std::string& path = GetParam();
  if (path.empty()) GTEST_SKIP() << whitted::test::sampleScenesAbsent(sharedScenes());
  whitted::Result<whitted::Scene> r = whitted::loadScene(path);
  if (r.ok()) {
    EXPECT_TRUE(whitted::validateScene(*r).ok()) << validateScene(*r).error().message;
  } else {
    const std::string& m = r.error().message;
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_LE(std::count(m.begin(), m.end(), '\n'), 2) << m;
  }
}

std::vector<std::string> malformedFiles() {
  std::vector<std::string> files =
      filesUnder(sharedScenes() / "gltf" / "malformed", {".gltf", ".glb"}, false);
  if (files.empty()) files.push_back("");
  return files;
}

INSTANTIATE_TEST_SUITE_P(Shared, SceneMalformed, testing::ValuesIn(malformedFiles()),
                         [](const testing::TestParamInfo<std::string>& i) {
                           return i.param.empty() ? std::string("absent") : shortName(i.param);
                         });

// Inputs found by the fuzzers (tests/fuzz/regressions/<target>/...): must not crash; any
// outcome but a crash is fine, an error must name the file.
TEST(SceneFuzzRegressions, NeverCrash) {
  fs::path dir = fs::path(WHITTED_SOURCE_DIR) / "tests" / "fuzz" / "regressions";
  size_t n = 0;
  for (const std::string& path : filesUnder(dir, {".json", ".nff", ".ply", ".gltf", ".glb"}, false)) {
    whitted::Result<whitted::Scene> r = whitted::loadScene(path);
    if (r.ok()) EXPECT_TRUE(whitted::validateScene(*r).ok()) << path;
    else EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
    ++n;
  }
  RecordProperty("files", std::to_string(n));
}

}  // namespace
