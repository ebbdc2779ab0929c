#version 460
// Bookkeeping of the megakernel's suspended samples (render.comp), one invocation:
//   mode 0: the indirect arguments of the dispatch that resumes bank push.bank (one workgroup
//           of 64 invocations per record) and its workgroup stride, and the other bank emptied
//           for its suspensions;
//   mode 1: before a new sample: records still live in bank push.bank were never resumed, so
//           they are counted as truncated (never silent), and both banks are emptied.
#extension GL_GOOGLE_include_directive : require
#include "shared/gpu_types.h"

layout(local_size_x = 1) in;

layout(std430, binding = 0) buffer Stats { uint stats[]; };
layout(std430, binding = 1) writeonly buffer Args { uint args[]; };
layout(push_constant) uniform Push {
  uint mode;
  uint bank;
  uint capacity;  // records per bank
  uint pad;
} push;

// groupStrideFor (src/render/passes.cpp): near groups / golden ratio, coprime to groups.
uint gcd(uint a, uint b) {
  while (b != 0u) {
    uint t = a % b;
    a = b;
    b = t;
  }
  return a;
}
uint groupStride(uint groups) {
  if (groups <= 2u) return 1u;
  uint s = uint(round(float(groups) * 0.6180339887498949));
  while (gcd(s, groups) != 1u) s += 1u;
  return s % groups;
}

void main() {
  uint count = min(stats[kStatPending + push.bank], push.capacity);
  if (push.mode == 0u) {
    args[0] = (count + 63u) / 64u;
    // The resume dispatch permutes its workgroups as the fresh ones do (lib/dispatch.glsl).
    stats[kStatResumeStride] = groupStride(args[0]);
    args[1] = 1u;
    args[2] = 1u;
    stats[kStatPending + (push.bank ^ 1u)] = 0u;
  } else {
    stats[kStatTruncated] += count;
    stats[kStatPending] = 0u;
    stats[kStatPending + 1u] = 0u;
  }
}
