#version 460
// Shader unit test: intersectAabb (shaders/lib/intersect.glsl) against ref::intersectAabb.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/intersect.glsl"

struct SlabIn {
  vec4 origin;  // w: tMin
  vec4 dir;     // w: tMax
  vec4 bmin;
  vec4 bmax;
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { SlabIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { vec4 outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  SlabIn v = inputs[i];
  RayInfo r = makeRay(v.origin.xyz, v.dir.xyz);
  float tn = 0.0, tf = 0.0;
  bool hit = r.valid && intersectAabb(r, v.bmin.xyz, v.bmax.xyz, v.origin.w,
                                      v.dir.w, tn, tf);
  outputs[i] = hit ? vec4(1.0, tn, tf, 0.0) : vec4(0.0);
}
