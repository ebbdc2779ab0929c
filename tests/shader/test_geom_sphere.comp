#version 460
// Shader unit test: intersectSphere and sphereHitPoint (shaders/lib/intersect.glsl) against
// ref::intersectSphere and ref::sphereHitPoint.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/intersect.glsl"

struct SphereIn {
  vec4 origin;  // w: tMin
  vec4 dir;     // w: tMax
  vec4 center;  // w: radius
};
struct SphereOut {
  vec4 hitT;    // x hit, y t
  vec4 point;   // sphereHitPoint at t
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { SphereIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { SphereOut outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  SphereIn v = inputs[i];
  float t;
  bool hit = intersectSphere(v.origin.xyz, v.dir.xyz, v.center.xyz, v.center.w, v.origin.w,
                             v.dir.w, t);
  SphereOut o;
  o.hitT = vec4(hit ? 1.0 : 0.0, t, 0.0, 0.0);
  o.point = vec4(hit ? sphereHitPoint(v.origin.xyz, v.dir.xyz, t, v.center.xyz, v.center.w)
                     : vec3(0.0), 0.0);
  outputs[i] = o;
}
