// The Embree side of `whitted bench`: the same primitives in an Embree 3 scene (triangles as
// RTC_GEOMETRY_TYPE_TRIANGLE, spheres as RTC_GEOMETRY_TYPE_SPHERE_POINT), and the same ray
// lists traced on all CPU cores (std::thread over chunks of rays) as single rays
// (rtcIntersect1 / rtcOccluded1) or as 8-wide packets (rtcIntersect8 / rtcOccluded8).
// Compiled only when CMake finds Embree (WHITTED_HAVE_EMBREE); this header needs no Embree
// header, so the bench compiles either way.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bench/bench_types.h"
#include "shared/gpu_types.h"

namespace whitted::bench {

class EmbreeTracer {
 public:
  // Builds the scene over `prims` (GpuPrim triangles and spheres). Null with *error set when
  // Embree fails.
  static std::unique_ptr<EmbreeTracer> create(const std::vector<gpu::GpuPrim>& prims, int threads,
                                              std::string* error);
  virtual ~EmbreeTracer() = default;

  // Traces every ray; hit[i] = 1 when ray i hits something in [tMin, tMax] (closest) or is
  // occluded (shadow); *t (closest rays, optional) gets each ray's hit distance, tMax on a
  // miss. Returns the wall time in milliseconds.
  virtual double trace(const std::vector<BenchRay>& rays, bool shadow, bool packets,
                       std::vector<uint8_t>& hit, std::vector<float>* t = nullptr) = 0;

  double buildMs = 0;
  int threads = 1;
  std::string version;
};

}  // namespace whitted::bench
