// Host-side checks of the layout contract of shaders/shared/gpu_types.h: std430/std140 offsets
// and sizes as GLSL computes them. tests/shader/test_layout.cpp checks the same on the device.
#include <cstddef>

#include "shared/gpu_types.h"

namespace gpu {
static_assert(sizeof(GpuBvhNode) == 64);
static_assert(offsetof(GpuBvhNode, aIndex) == 12 && offsetof(GpuBvhNode, aMax) == 16);
static_assert(offsetof(GpuBvhNode, bMin) == 32 && offsetof(GpuBvhNode, bCount) == 60);
static_assert(sizeof(GpuWideNode) == 112 && offsetof(GpuWideNode, child) == 96);
static_assert(sizeof(GpuPrim) == 48);
static_assert(sizeof(GpuSphere) == 16 && sizeof(GpuMaterialRun) == 16);
static_assert(offsetof(GpuPrim, p1) == 16 && offsetof(GpuPrim, p2) == 32);
static_assert(offsetof(GpuPrim, original) == 44);
static_assert(sizeof(GpuTriShading) == 64);
static_assert(sizeof(GpuTriExtra) == 2 * sizeof(GpuTriShading));
static_assert(sizeof(GpuMaterial) == 80 && offsetof(GpuMaterial, highlight) == 64);
static_assert(sizeof(GpuPbrMaterial) == 16 * kPbrMaterialTexels);
static_assert(offsetof(GpuPbrMaterial, slots0) == 96 && offsetof(GpuPbrMaterial, transforms) == 128);
static_assert(offsetof(GpuMaterial, ks) == 16 && offsetof(GpuMaterial, absorption) == 32);
static_assert(offsetof(GpuMaterial, r0) == 48 && offsetof(GpuMaterial, flags) == 56);
static_assert(sizeof(GpuTexture) == 16);
static_assert(sizeof(GpuLight) == 48 && offsetof(GpuLight, color) == 16 &&
              offsetof(GpuLight, direction) == 32);
static_assert(offsetof(GpuFrame, camU) == 16 && offsetof(GpuFrame, camW) == 48);
static_assert(offsetof(GpuFrame, ambientUp) == 64 && offsetof(GpuFrame, background) == 112);
static_assert(offsetof(GpuFrame, ambientSamples) == 128 && offsetof(GpuFrame, flags) == 156);
static_assert(offsetof(GpuFrame, nodes) == 160 && offsetof(GpuFrame, texels) == 208);
static_assert(offsetof(GpuFrame, objects) == 224 && offsetof(GpuFrame, cameraMedia) == 240);
static_assert(offsetof(GpuFrame, accum) == 256 && offsetof(GpuFrame, aov) == 264);
static_assert(offsetof(GpuFrame, regionX) == 272 && offsetof(GpuFrame, regionHeight) == 284);
static_assert(sizeof(GpuFrame) == 288);
}  // namespace gpu
