#version 460
// The viewer's present kernel: one invocation per swapchain texel. Reads the HDR accumulation
// buffer (rgb = sum of samples, w = sample count) at the render resolution with a nearest
// upscale, averages, applies the exposure, clamps to [0,1], sRGB-encodes and packs 8-bit
// channels in the swapchain's byte order. The host copies the result into the swapchain image
// with vkCmdCopyBufferToImage; a copy stores bytes verbatim whatever the image format, so the
// encoding happens here for *_UNORM and *_SRGB formats alike.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

#include "shared/gpu_types.h"

layout(local_size_x = 8, local_size_y = 8) in;

// The accumulation buffer by address (GpuPresentPush.accum; binding kBindingPresentAccum is
// clipped at maxStorageBufferRange).
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer PixelBuffer { vec4 px[]; };
layout(std430, binding = kBindingPresentOut) writeonly buffer Out { uint texels[]; };
layout(push_constant) uniform Push { GpuPresentPush push; };

// IEC 61966-2-1, the same curve as linearToSrgb in src/render/image.cpp.
float encodeSrgb(float x) {
  return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

uint toByte(float linear) {
  // NaN and Inf show as black, as writePng does.
  float x = isnan(linear) || isinf(linear) ? 0.0 : clamp(linear, 0.0, 1.0);
  return uint(encodeSrgb(x) * 255.0 + 0.5);
}

void main() {
  uvec2 p = gl_GlobalInvocationID.xy;
  if (p.x >= push.dstWidth || p.y >= push.dstHeight) return;
  // Nearest: destination texel p covers source texel floor(p * src / dst). Both sizes are at
  // most 16384, so the products fit in 32 bits.
  uvec2 src = min(p * uvec2(push.srcWidth, push.srcHeight) / uvec2(push.dstWidth, push.dstHeight),
                  uvec2(push.srcWidth - 1u, push.srcHeight - 1u));
  vec4 a = PixelBuffer(push.accum).px[src.y * push.srcWidth + src.x];
  vec3 c = a.w > 0.0 ? a.rgb / a.w * push.exposure : vec3(0.0);
  uint r = toByte(c.r), g = toByte(c.g), b = toByte(c.b);
  bool bgra = (push.flags & kPresentFlagBgra) != 0u;
  uint packed = bgra ? (b | g << 8 | r << 16) : (r | g << 8 | b << 16);
  texels[p.y * push.dstWidth + p.x] = packed | 0xff000000u;
}
