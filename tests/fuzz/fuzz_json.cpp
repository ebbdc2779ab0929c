// libFuzzer target: the JSON scene loader on arbitrary bytes (never crashes, never throws).
#include <cstddef>
#include <cstdint>
#include <string>

#include "scene/animation.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  // A name without a directory: relative mesh/texture references resolve in the current one.
  whitted::LoadOptions options;
  options.time = 0.7;  // objects with motion are posed; then posed again at another time
  whitted::Result<whitted::Scene> r = whitted::loadSceneFromMemory(bytes, ".json", "fuzz.json", options);
  if (r.ok() && !whitted::validateScene(*r).ok()) __builtin_trap();
  if (r.ok() && r->animator && r->animator->pose(*r, 1.9).ok()) (void)whitted::validateScene(*r);
  return 0;
}
