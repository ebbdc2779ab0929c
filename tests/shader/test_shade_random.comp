#version 460
// Device side of tests/shader/test_shade_random.cpp: lib/random.glsl, bit for bit.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/random.glsl"

struct ShadeIn {
  uvec4 key;   // x, y, sample index, dimension (w, before rngStream with seed)
  uvec4 seed;  // x: seed
};
struct ShadeOut {
  uvec4 hash;     // pcg4d(key)
  vec4 uniform4;  // random4 of the key with rngStream(seed, key.w)
  vec4 small;     // random2, random1, unitFloat(key.x)
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { ShadeIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { ShadeOut outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  ShadeIn s = inputs[i];
  uvec4 key = uvec4(s.key.xyz, rngStream(s.seed.x, s.key.w));
  ShadeOut o;
  o.hash = pcg4d(s.key);
  o.uniform4 = random4(key);
  o.small = vec4(random2(key), random1(key), unitFloat(s.key.x));
  outputs[i] = o;
}
