#version 460
// Shader unit test: intersectTriangle (shaders/lib/intersect.glsl) against
// ref::intersectTriangle.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/intersect.glsl"

struct TriIn {
  vec4 origin;  // w: tMin
  vec4 dir;     // w: tMax
  vec4 p0;
  vec4 p1;
  vec4 p2;
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { TriIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { vec4 outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  TriIn v = inputs[i];
  RayInfo r = makeRay(v.origin.xyz, v.dir.xyz);
  float t;
  vec2 uv;
  bool hit = intersectTriangle(r, v.p0.xyz, v.p1.xyz, v.p2.xyz, v.origin.w, v.dir.w, t, uv);
  outputs[i] = vec4(hit ? 1.0 : 0.0, t, uv);
}
