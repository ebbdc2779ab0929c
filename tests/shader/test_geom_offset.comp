#version 460
// Shader unit test: offsetRayOrigin (shaders/lib/offset.glsl) against ref::offsetRayOrigin,
// and the self-intersection check: hit a primitive, offset the hit point for a reflected and
// a transmitted ray, and trace the same primitive again.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/intersect.glsl"
#include "lib/offset.glsl"

struct OffsetIn {
  vec4 origin;  // w: scene scale
  vec4 dir;
  vec4 p0;      // w: 0 triangle, 1 sphere (p0 centre, p1.w radius)
  vec4 p1;
  vec4 p2;
};
struct OffsetOut {
  vec4 hit;         // x primary hit, y t, z reflected re-hit, w transmitted re-hit t (0: none)
  vec4 point;       // hit point
  vec4 reflected;   // offset origin for the reflected ray
  vec4 transmitted; // offset origin for the transmitted ray
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { OffsetIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { OffsetOut outputs[]; };

bool traceSame(OffsetIn v, vec3 o, vec3 d, out float t) {
  if (v.p0.w == 1.0) return intersectSphere(o, d, v.p0.xyz, v.p1.w, kOffsetTMin, 3.0e38, t);
  vec2 uv;
  return intersectTriangle(makeRay(o, d), v.p0.xyz, v.p1.xyz, v.p2.xyz, kOffsetTMin, 3.0e38, t, uv);
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  OffsetIn v = inputs[i];
  OffsetOut o;
  o.hit = vec4(0.0);
  o.point = vec4(0.0);
  o.reflected = vec4(0.0);
  o.transmitted = vec4(0.0);
  vec3 d = v.dir.xyz;
  float t;
  vec3 p, ng;
  bool hit;
  if (v.p0.w == 1.0) {
    hit = intersectSphere(v.origin.xyz, d, v.p0.xyz, v.p1.w, 0.0, 3.0e38, t);
    p = sphereHitPoint(v.origin.xyz, d, t, v.p0.xyz, v.p1.w);
    ng = p - v.p0.xyz;
  } else {
    vec2 uv;
    hit = intersectTriangle(makeRay(v.origin.xyz, d), v.p0.xyz, v.p1.xyz, v.p2.xyz, 0.0, 3.0e38,
                            t, uv);
    p = triangleHitPoint(v.p0.xyz, v.p1.xyz, v.p2.xyz, uv);
    ng = cross3(v.p1.xyz - v.p0.xyz, v.p2.xyz - v.p0.xyz);
  }
  if (hit) {
    vec3 n = normalize(ng);
    vec3 r = d - 2.0 * dot(d, n) * n;
    vec3 oR = offsetRayOrigin(p, ng, r, v.origin.w);
    vec3 oT = offsetRayOrigin(p, ng, d, v.origin.w);
    float tR, tT;
    bool hR = traceSame(v, oR, r, tR);
    bool hT = traceSame(v, oT, d, tT);
    o.hit = vec4(1.0, t, hR ? 1.0 : 0.0, hT ? tT : 0.0);
    o.point = vec4(p, 0.0);
    o.reflected = vec4(oR, 0.0);
    o.transmitted = vec4(oT, 0.0);
  }
  outputs[i] = o;
}
