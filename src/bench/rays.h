// The ray lists of `whitted bench`, generated once on the host: primary rays from the camera
// exactly as render.comp makes them (pixel centres), then from the primary hits of the CPU
// reference traversal (bvh::closestHit): a hard shadow ray to the first light (where the light
// is on the hit's side), a mirror reflection ray, a refraction ray at dielectric hits, and one
// cosine-distributed diffuse ray. Every secondary origin goes through the offset policy
// (ref::offsetRayOrigin). The device (bench/gpu_trace.h) and Embree (bench/embree_bench.h)
// trace the very same lists.
#pragma once

#include <cstdint>
#include <vector>

#include "bench/bench_types.h"
#include "render/gpu_scene.h"
#include "shared/gpu_types.h"

namespace whitted::bench {

// Ray list positions of the image's pixels: row-major, or Morton order inside 8x8 tiles (so
// that eight consecutive rays, one lavapipe subgroup, cover a 4x2 pixel block).
std::vector<uint32_t> pixelOrder(int width, int height, bool tiled);

struct RaySets {
  std::vector<BenchRay> primary, shadow, secondary, diffuse;
  uint64_t primaryHits = 0, refraction = 0;
  std::vector<uint8_t> primaryRefHit;  // CPU reference hit/miss of every primary ray
  struct Work {
    uint64_t nodeVisits = 0, primTests = 0, instanceEntries = 0;
  } primaryRefWork;  // what the CPU reference's primary rays did, summed (bvh::Hit)
  double refMs = 0;
};

// The four lists for a width x height image of `frame`'s camera, primary rays in pixelOrder.
RaySets makeRays(const CompiledScene& compiled, const gpu::GpuFrame& frame, int width, int height,
                 bool tiled);

}  // namespace whitted::bench
