// The folder of the third-party sample scenes (SPD NFF databases, glTF sample models) that the
// loader tests read: $WHITTED_SCENES, absolute or relative to the repository root, by default
// ../shared/scenes beside the repository. Tests skip (GTEST_SKIP) when it is absent.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace whitted::test {

inline std::filesystem::path sampleScenes() {
  const char* env = std::getenv("WHITTED_SCENES");
  std::filesystem::path dir = env && *env ? env : "../shared/scenes";
  if (dir.is_relative()) dir = std::filesystem::path(WHITTED_SOURCE_DIR) / dir;
  return dir.lexically_normal();
}

// The message of a test skipped because `path` (a sample scene or its folder) is absent.
inline std::string sampleScenesAbsent(const std::filesystem::path& path) {
  return path.string() + " is absent (sample scenes: set WHITTED_SCENES to their folder)";
}

}  // namespace whitted::test
