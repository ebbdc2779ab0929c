// libFuzzer target: the PLY loader on arbitrary bytes (never crashes, never throws).
#include <cstddef>
#include <cstdint>
#include <string>

#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  whitted::Result<whitted::Scene> r = whitted::loadSceneFromMemory(bytes, ".ply", "fuzz.ply");
  if (r.ok() && !whitted::validateScene(*r).ok()) __builtin_trap();
  return 0;
}
