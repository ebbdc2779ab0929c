// Embedded SPIR-V modules, compiled from shaders/*.comp and tests/shader/*.comp at build time.
#pragma once
#include <cstddef>
#include <cstdint>

namespace whitted::vk {
struct SpirvModule {
  const uint32_t* words;
  size_t wordCount;
};
// The module compiled from NAME.comp, or nullptr.
const SpirvModule* findSpirv(const char* name);
}  // namespace whitted::vk
