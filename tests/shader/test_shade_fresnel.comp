#version 460
// Device side of tests/shader/test_shade_fresnel.cpp: lib/fresnel.glsl, one function per mode
// (harness.pad).
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/fresnel.glsl"

struct ShadeIn {
  vec4 a;
  vec4 b;
};
struct ShadeOut {
  vec4 a;
  vec4 b;
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { ShadeIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { ShadeOut outputs[]; };

const uint kModeDielectric = 0u;  // a = (d, ni), b = (n, nt) -> a = (t, ks), b = (kt, tir)
const uint kModeBeer = 1u;        // a = (kappa, x)           -> a.xyz
const uint kModeSchlick = 2u;     // a = (ks, cos), b = (k0, ni, nt) -> a = (metal, schlick), b.x = r0
const uint kModeMirror = 3u;      // a = d, b = n             -> a.xyz

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  ShadeIn v = inputs[i];
  ShadeOut o = ShadeOut(vec4(0.0), vec4(0.0));
  if (harness.pad == kModeDielectric) {
    Fresnel f = fresnelDielectric(v.a.xyz, v.b.xyz, v.a.w, v.b.w);
    o.a = vec4(f.t, f.ks);
    o.b = vec4(f.kt, f.tir ? 1.0 : 0.0, 0.0, 0.0);
  } else if (harness.pad == kModeBeer) {
    o.a = vec4(beerAttenuation(v.a.xyz, v.a.w), 0.0);
  } else if (harness.pad == kModeSchlick) {
    o.a = vec4(schlickMetal(v.a.xyz, v.a.w), schlick(v.b.x, v.a.w));
    o.b = vec4(schlickR0(v.b.y, v.b.z), 0.0, 0.0, 0.0);
  } else if (harness.pad == kModeMirror) {
    o.a = vec4(mirrorReflect(v.a.xyz, v.b.xyz), 0.0);
  }
  outputs[i] = o;
}
