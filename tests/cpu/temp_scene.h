// Loading a scene written by a test: the text goes to a file of that name in a temporary
// folder (relative references resolve beside it) and is removed after the load.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "scene/scene.h"

namespace whitted::test {

struct TempFile {
  std::string path;
  TempFile(const std::string& folder, const std::string& name, const std::string& content) {
    std::filesystem::path dir = std::filesystem::temp_directory_path() / folder;
    std::filesystem::create_directories(dir);
    path = (dir / name).string();
    std::ofstream(path, std::ios::binary) << content;
  }
  ~TempFile() { std::filesystem::remove(path); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
};

inline Result<Scene> loadSceneText(const std::string& folder, const std::string& name,
                                   const std::string& text, const LoadOptions& o = {}) {
  TempFile f(folder, name, text);
  return loadScene(f.path, o);
}

}  // namespace whitted::test
