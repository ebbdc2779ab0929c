// Common part of every shader unit test (tests/gpu/harness.h): local size and the push
// constants that carry the input count and up to four extra buffer addresses.
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

layout(local_size_x = 64) in;
layout(push_constant) uniform HarnessParams {
  uint count;
  uint pad;
  uvec2 extra[4];  // buffer device addresses (low, high words)
} harness;
