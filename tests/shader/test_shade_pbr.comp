#version 460
// Device side of tests/shader/test_shade_pbr.cpp: lib/pbr.glsl's mapping for each input.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/pbr.glsl"

layout(std430, binding = kBindingTestIn) readonly buffer Inputs { PbrSample inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { GpuMaterial outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  outputs[i] = pbrMaterial(inputs[i], harness.pad);
}
