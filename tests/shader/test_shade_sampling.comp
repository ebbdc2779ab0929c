#version 460
// Device side of tests/shader/test_shade_sampling.cpp: lib/sampling.glsl, every function per
// input.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/sampling.glsl"

struct ShadeIn {
  vec4 u;       // xy uniforms, z sin² of the cone, w light radius
  vec4 n;       // normal or cone axis; w: spp (as float bits of a uint)
  vec4 p;       // shading point; w: sample index (uint bits)
  vec4 c;       // light centre
};
struct ShadeOut {
  vec4 basisT;
  vec4 basisB;
  vec4 disk;     // concentricDisk, stratifiedOffset
  vec4 hemi;     // sampleCosineHemisphere
  vec4 cone;     // sampleCone
  vec4 light;    // sampleSphereLight
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { ShadeIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { ShadeOut outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  ShadeIn s = inputs[i];
  mat3 basis = basisFromNormal(s.n.xyz);
  ShadeOut o;
  o.basisT = vec4(basis[0], 0.0);
  o.basisB = vec4(basis[1], 0.0);
  o.disk = vec4(concentricDisk(s.u.xy),
                stratifiedOffset(floatBitsToUint(s.p.w), floatBitsToUint(s.n.w), s.u.xy));
  o.hemi = vec4(sampleCosineHemisphere(s.n.xyz, s.u.xy), 0.0);
  o.cone = vec4(sampleCone(s.n.xyz, s.u.z, s.u.xy), 0.0);
  o.light = sampleSphereLight(s.p.xyz, s.c.xyz, s.u.w, s.u.xy);
  outputs[i] = o;
}
