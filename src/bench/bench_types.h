// Types shared by `whitted bench` (src/app/bench.cpp), its ray lists and device runs
// (src/bench/rays.h, gpu_trace.h) and its optional Embree glue (src/bench/embree_bench.cpp).
// A ray of the benchmark's ray lists, laid out as BenchRay of
// shaders/bench_trace.comp (32 bytes, std430).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace whitted::bench {

struct BenchRay {
  glm::vec3 origin{0.0f};
  float tMin = 0.0f;
  glm::vec3 dir{0.0f, 0.0f, 1.0f};
  float tMax = 3.0e38f;
};
static_assert(sizeof(BenchRay) == 32, "BenchRay must match the shader's std430 layout");

}  // namespace whitted::bench
