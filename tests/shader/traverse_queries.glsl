// The body of the shader unit tests test_traverse.comp and test_traverse_compact.comp:
// traceClosest and traceShadow (shaders/lib/traverse.glsl) over a BVH built on the host
// (harness.extra[0] nodes, extra[1] leaf-ordered prims), against the CPU reference traversal
// of src/bvh/traverse.cpp.
#include "harness.glsl"
#include "shared/gpu_types.h"
#include "lib/traverse.glsl"

struct TraverseIn {
  vec4 origin;  // w: tMax of the closest-hit query
  vec4 dir;     // w: distance to the light of the shadow queries
  vec4 light;   // x: light radius
};
struct TraverseOut {
  vec4 hit;     // x found, y t, z u, w v
  uvec4 prim;   // x prim (leaf order)
  vec4 shadow;  // x hard, y soft
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { TraverseIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { TraverseOut outputs[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  TraverseIn v = inputs[i];
  NodeBuffer nodes = NodeBuffer(harness.extra[0]);
  PrimBuffer prims = PrimBuffer(harness.extra[1]);
  HitInfo h;
  bool found = traceClosest(nodes, prims, v.origin.xyz, v.dir.xyz, 0.0, v.origin.w, h);
  TraverseOut o;
  o.hit = vec4(found ? 1.0 : 0.0, h.t, h.u, h.v);
  o.prim = uvec4(h.prim, 0u, 0u, 0u);
  o.shadow = vec4(traceShadow(nodes, prims, v.origin.xyz, v.dir.xyz, v.dir.w, v.light.x, false),
                  traceShadow(nodes, prims, v.origin.xyz, v.dir.xyz, v.dir.w, v.light.x, true),
                  0.0, 0.0);
  outputs[i] = o;
}
