#version 460
// Shader unit test: watertightness of intersectTriangle. Every ray is tested against every
// triangle of a small mesh (harness.extra[0]: 3 vec4 per triangle, harness.pad triangles);
// the output counts the hits, so a ray through an interior edge or vertex must report >= 1.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/intersect.glsl"

struct RayIn {
  vec4 origin;
  vec4 dir;
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { RayIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { uvec4 outputs[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer MeshRef { vec4 v[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  RayInfo r = makeRay(inputs[i].origin.xyz, inputs[i].dir.xyz);
  MeshRef mesh = MeshRef(harness.extra[0]);
  uint hits = 0u;
  uint first = 0xffffffffu;
  for (uint k = 0u; k < harness.pad; ++k) {
    float t;
    vec2 uv;
    if (intersectTriangle(r, mesh.v[3u * k].xyz, mesh.v[3u * k + 1u].xyz, mesh.v[3u * k + 2u].xyz,
                          0.0, 3.0e38, t, uv)) {
      ++hits;
      if (first == 0xffffffffu) first = k;
    }
  }
  outputs[i] = uvec4(hits, first, 0u, 0u);
}
