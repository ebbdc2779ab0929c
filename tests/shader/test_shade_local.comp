#version 460
// Device side of tests/shader/test_shade_local.cpp: lib/shading.glsl, every function of it for
// each input.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/shading.glsl"

struct ShadeIn {
  GpuMaterial m;
  vec4 kdS;  // kd, shadow term
  vec4 n;
  vec4 v;
  vec4 l;
  vec4 le;
  vec4 la;
};
struct ShadeOut {
  vec4 direct;   // shadeDirect, phongHighlight
  vec4 ambient;  // shadeAmbient, coupledMatte(n.v)
  vec4 reflect;  // reflectionWeight, maxComponent(direct)
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { ShadeIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { ShadeOut outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  ShadeIn s = inputs[i];
  vec3 n = s.n.xyz;
  vec3 v = s.v.xyz;
  vec3 l = s.l.xyz;
  vec3 d = shadeDirect(s.m.cls, s.m, s.kdS.xyz, n, v, l, s.le.xyz, s.kdS.w);
  ShadeOut o;
  o.direct = vec4(d, phongHighlight(n, v, l, s.m.phong));
  o.ambient = vec4(shadeAmbient(s.m.cls, s.kdS.xyz, n, v, s.la.xyz), coupledMatte(dot(n, v)));
  o.reflect = vec4(reflectionWeight(s.m.cls, s.m, n, v), maxComponent(d));
  outputs[i] = o;
}
