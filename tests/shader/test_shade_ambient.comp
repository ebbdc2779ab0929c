#version 460
// Device side of tests/shader/test_shade_ambient.cpp: lib/ambient.glsl, every form per input.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/ambient.glsl"

struct ShadeIn {
  vec4 n;    // w: mode for ambientIllumination
  vec4 up;
  vec4 a;
  vec4 b;
  vec4 dir;  // for skyRadiance
};
struct ShadeOut {
  vec4 constant;
  vec4 paper;
  vec4 exact;
  vec4 sky;
  vec4 selected;
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { ShadeIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { ShadeOut outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  ShadeIn s = inputs[i];
  vec3 n = s.n.xyz;
  vec3 up = s.up.xyz;
  vec3 a = s.a.xyz;
  vec3 b = s.b.xyz;
  ShadeOut o;
  o.constant = vec4(ambientConstant(a, b), 0.0);
  o.paper = vec4(ambientPaper(n, up, a, b), 0.0);
  o.exact = vec4(ambientExact(n, up, a, b), 0.0);
  o.sky = vec4(skyRadiance(s.dir.xyz, up, a, b), 0.0);
  o.selected = vec4(ambientIllumination(uint(s.n.w), n, up, a, b), 0.0);
  outputs[i] = o;
}
