#version 460
// Shader unit test: sphereShadowTerm and triangleShadowTerm (shaders/lib/intersect.glsl)
// against their references in src/ref/geometry.cpp.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/intersect.glsl"

struct ShadowIn {
  vec4 origin;  // w: distance to the light
  vec4 dir;     // w: light radius
  vec4 p0;      // w: 0 triangle, 1 sphere (p0 centre)
  vec4 p1;      // w: sphere radius
  vec4 p2;
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { ShadowIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { vec4 outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  ShadowIn v = inputs[i];
  float s;
  if (v.p0.w == 1.0) {
    s = sphereShadowTerm(v.origin.xyz, v.dir.xyz, v.origin.w, v.dir.w, v.p0.xyz, v.p1.w);
  } else {
    RayInfo r = makeRay(v.origin.xyz, v.dir.xyz);
    s = triangleShadowTerm(r, v.origin.w, v.dir.w, v.p0.xyz, v.p1.xyz, v.p2.xyz);
  }
  outputs[i] = vec4(s, 0.0, 0.0, 0.0);
}
