// The scene arrays of GpuFrame reached through buffer device addresses, and what a kernel reads
// from them at a hit: material, lights, texture samples and interpolated vertex attributes.
#ifndef WHITTED_LIB_SCENE_ACCESS_GLSL
#define WHITTED_LIB_SCENE_ACCESS_GLSL

#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

#include "shared/gpu_types.h"

layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer MaterialBuffer { GpuMaterial materials[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer LightBuffer { GpuLight lights[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer ShadingBuffer { GpuTriShading tris[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer TextureBuffer { GpuTexture textures[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer TexelBuffer { uint texels[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer ObjectBuffer { uint objects[]; };

#ifdef WHITTED_SCENE_TEXEL_BINDING
#include "lib/scene_texels.glsl"
#endif

// Loads of the scene's records: through the texel views when the kernel binds them and the
// scene fits them (kSceneTexel), else through the buffer references.
GpuMaterial loadMaterial(MaterialBuffer materials, uint i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) {
    int b = int(i) * 4;
    uvec4 t0 = texelFetch(texSceneMaterials, b), t1 = texelFetch(texSceneMaterials, b + 1);
    uvec4 t2 = texelFetch(texSceneMaterials, b + 2), t3 = texelFetch(texSceneMaterials, b + 3);
    GpuMaterial m;
    m.kd = uintBitsToFloat(t0.xyz);
    m.cls = t0.w;
    m.ks = uintBitsToFloat(t1.xyz);
    m.phong = uintBitsToFloat(t1.w);
    m.absorption = uintBitsToFloat(t2.xyz);
    m.ior = uintBitsToFloat(t2.w);
    m.r0 = uintBitsToFloat(t3.x);
    m.textureIndex = int(t3.y);
    m.flags = t3.z;
    m.pad = uintBitsToFloat(t3.w);
    return m;
  }
#endif
  return materials.materials[i];
}

GpuLight loadLight(LightBuffer lights, uint i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) {
    uvec4 t0 = texelFetch(texSceneLights, int(i) * 2), t1 = texelFetch(texSceneLights, int(i) * 2 + 1);
    GpuLight l;
    l.position = uintBitsToFloat(t0.xyz);
    l.radius = uintBitsToFloat(t0.w);
    l.color = uintBitsToFloat(t1.xyz);
    l.pad = uintBitsToFloat(t1.w);
    return l;
  }
#endif
  return lights.lights[i];
}

GpuTriShading loadShading(ShadingBuffer shading, uint i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) {
    int b = int(i) * 4;
    GpuTriShading a;
    a.n0u0 = uintBitsToFloat(texelFetch(texSceneShading, b));
    a.n1v0 = uintBitsToFloat(texelFetch(texSceneShading, b + 1));
    a.n2u1 = uintBitsToFloat(texelFetch(texSceneShading, b + 2));
    a.v1u2v2 = uintBitsToFloat(texelFetch(texSceneShading, b + 3));
    return a;
  }
#endif
  return shading.tris[i];
}

GpuTexture loadTexture(TextureBuffer textures, int i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) {
    uvec4 t = texelFetch(texSceneTextures, i);
    GpuTexture g;
    g.offset = t.x;
    g.width = t.y;
    g.height = t.z;
    g.repeat = t.w;
    return g;
  }
#endif
  return textures.textures[i];
}

uint loadTexel(TexelBuffer texels, uint i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) return texelFetch(texSceneTexels, int(i)).x;
#endif
  return texels.texels[i];
}

// The object primitive i belongs to (gpu_types.h, kSceneObjects).
uint loadObject(ObjectBuffer objects, uint i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) return texelFetch(texSceneObjects, int(i)).x;
#endif
  return objects.objects[i];
}

// sRGB decoding of an 8-bit channel value in [0,1] (IEC 61966-2-1).
float srgbDecode(float c) {
  return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

vec3 fetchTexel(TexelBuffer texels, GpuTexture t, int x, int y) {
  uint packed = loadTexel(texels, t.offset + uint(y) * t.width + uint(x));
  vec3 c = unpackUnorm4x8(packed).rgb;
  return vec3(srgbDecode(c.r), srgbDecode(c.g), srgbDecode(c.b));
}

int wrapTexel(int i, int size, bool repeat) {
  if (repeat) {
    int m = i % size;
    return m < 0 ? m + size : m;
  }
  return clamp(i, 0, size - 1);
}

// Bilinear filtering of a base-colour texture at uv (v = 0 the first row), in linear RGB.
// Non-finite uv reads texel (0,0) so a broken attribute never produces NaN.
vec3 sampleTexture(TextureBuffer textures, TexelBuffer texels, int index, vec2 uv) {
  GpuTexture t = loadTexture(textures, index);
  if (t.width == 0u || t.height == 0u) return vec3(1.0);
  if (any(isnan(uv)) || any(isinf(uv))) uv = vec2(0.0);
  bool repeat = t.repeat != 0u;
  // Keep the coordinate small before the float-to-int conversion: repeat is periodic.
  if (repeat) uv = fract(uv);
  vec2 p = uv * vec2(t.width, t.height) - 0.5;
  vec2 f = fract(p);
  ivec2 i0 = ivec2(floor(p));
  int w = int(t.width), h = int(t.height);
  int x0 = wrapTexel(i0.x, w, repeat), x1 = wrapTexel(i0.x + 1, w, repeat);
  int y0 = wrapTexel(i0.y, h, repeat), y1 = wrapTexel(i0.y + 1, h, repeat);
  vec3 a = mix(fetchTexel(texels, t, x0, y0), fetchTexel(texels, t, x1, y0), f.x);
  vec3 b = mix(fetchTexel(texels, t, x0, y1), fetchTexel(texels, t, x1, y1), f.x);
  return mix(a, b, f.y);
}

#endif
