#version 460
// `whitted bench`: traces a host-generated ray list with the production traversal of
// lib/traverse.glsl and writes one result per ray. Closest-hit mode (kBenchMode 0) writes
// (t, prim bits), t = tMax and prim = 0xffffffff on a miss; shadow mode (kBenchMode 1) writes
// (visibility 0 or 1, 0) of a hard shadow ray over (0, tMax).
//
// Rays are laid out as rows of push.rowWidth: invocation (x, y) of the dispatch traces ray
// y * rowWidth + x, so a 2D workgroup shape covers a 2D block of an image-ordered list; the
// workgroup rows are permuted as in the renderer (push.groupStride).
// Specialization: 0 kFeatures (lib/traverse.glsl), 1 kBenchMode, 2-3 the workgroup shape.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

#include "shared/gpu_types.h"
// The renderer's traversal exactly: nodes and primitives as storage texel buffers 2 and 3
// when they fit a texel view (constant 4), by address otherwise.
#define WHITTED_SCENE_TEXEL_BINDING 2
#define WHITTED_SCENE_TEXEL_CONSTANT_ID 4
#include "lib/traverse.glsl"
#include "lib/dispatch.glsl"

layout(constant_id = 1) const uint kBenchMode = 0u;
layout(local_size_x_id = 2, local_size_y_id = 3) in;

struct BenchRay {
  vec3 origin;
  float tMin;
  vec3 dir;
  float tMax;
};
// Bindings 0-1: the ray list and the results; 2-3 the node and primitive arrays.
layout(std430, binding = 0) readonly buffer BenchRays { BenchRay rays[]; };
layout(std430, binding = 1) writeonly buffer BenchHits { vec2 hits[]; };

layout(push_constant) uniform BenchPush {
  uvec2 nodes;
  uvec2 prims;
  uint count;
  uint rowWidth;
  uint groupStride;  // workgroup row y traces row (y * groupStride) mod rows (GpuRenderPush)
  uint pad1;
} push;

void main() {
  uint row = permutedGroupRow(push.groupStride);
  uvec2 id = uvec2(gl_GlobalInvocationID.x, row * gl_WorkGroupSize.y + gl_LocalInvocationID.y);
  uint index = id.y * push.rowWidth + id.x;
  if (id.x >= push.rowWidth || index >= push.count) return;
  BenchRay r = rays[index];
  NodeBuffer nodes = NodeBuffer(push.nodes);
  PrimBuffer prims = PrimBuffer(push.prims);
  vec2 result;
  if (kBenchMode == 0u) {
    HitInfo hit;
    traceClosest(nodes, prims, r.origin, r.dir, r.tMin, r.tMax, hit);
    result = vec2(hit.t, uintBitsToFloat(hit.prim));
  } else {
    result = vec2(traceShadow(nodes, prims, r.origin, r.dir, r.tMax, 0.0, false), 0.0);
  }
  hits[index] = result;
}
