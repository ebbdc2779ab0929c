#version 460
// Bookkeeping of the megakernel's suspended samples (render.comp), one invocation:
//   mode 0: the indirect arguments of the dispatch that resumes bank push.bank (one workgroup
//           of 64 invocations per record), and the other bank emptied for its suspensions;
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

void main() {
  uint count = min(stats[kStatPending + push.bank], push.capacity);
  if (push.mode == 0u) {
    args[0] = (count + 63u) / 64u;
    args[1] = 1u;
    args[2] = 1u;
    stats[kStatPending + (push.bank ^ 1u)] = 0u;
  } else {
    stats[kStatTruncated] += count;
    stats[kStatPending] = 0u;
    stats[kStatPending + 1u] = 0u;
  }
}
