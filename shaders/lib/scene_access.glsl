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
// Any scene array as 16-byte words, for the records read word by word (GpuPbrMaterial,
// GpuTriExtra).
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer WordBuffer { uvec4 words[]; };

#ifdef WHITTED_SCENE_TEXEL_BINDING
#include "lib/scene_texels.glsl"
#endif

// Loads of the scene's records: through the texel views when the kernel binds them and the
// scene fits them (kSceneTexel), else through the buffer references.
GpuMaterial loadMaterial(MaterialBuffer materials, uint i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) {
    int b = int(i) * 5;
    uvec4 t0 = sceneFetch(texSceneMaterials, b), t1 = sceneFetch(texSceneMaterials, b + 1);
    uvec4 t2 = sceneFetch(texSceneMaterials, b + 2), t3 = sceneFetch(texSceneMaterials, b + 3);
    uvec4 t4 = sceneFetch(texSceneMaterials, b + 4);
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
    m.highlight = uintBitsToFloat(t4.x);
    m.mirror = uintBitsToFloat(t4.y);
    m.pbr = t4.z;
    m.pad1 = t4.w;
    return m;
  }
#endif
  return materials.materials[i];
}

GpuLight loadLight(LightBuffer lights, uint i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) {
    int b = int(i) * 3;
    uvec4 t0 = sceneFetch(texSceneLights, b), t1 = sceneFetch(texSceneLights, b + 1);
    uvec4 t2 = sceneFetch(texSceneLights, b + 2);
    GpuLight l;
    l.position = uintBitsToFloat(t0.xyz);
    l.radius = uintBitsToFloat(t0.w);
    l.color = uintBitsToFloat(t1.xyz);
    l.cosOuter = uintBitsToFloat(t1.w);
    l.direction = uintBitsToFloat(t2.xyz);
    l.cosInner = uintBitsToFloat(t2.w);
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
    a.n0u0 = uintBitsToFloat(sceneFetch(texSceneShading, b));
    a.n1v0 = uintBitsToFloat(sceneFetch(texSceneShading, b + 1));
    a.n2u1 = uintBitsToFloat(sceneFetch(texSceneShading, b + 2));
    a.v1u2v2 = uintBitsToFloat(sceneFetch(texSceneShading, b + 3));
    return a;
  }
#endif
  return shading.tris[i];
}

// Word `k` (16 bytes) of the material array and of the shading array.
uvec4 loadMaterialWord(MaterialBuffer materials, uint k) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) return sceneFetch(texSceneMaterials, int(k));
#endif
  return WordBuffer(uvec2(materials)).words[k];
}
uvec4 loadShadingWord(ShadingBuffer shading, uint k) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) return sceneFetch(texSceneShading, int(k));
#endif
  return WordBuffer(uvec2(shading)).words[k];
}

GpuTexture loadTexture(TextureBuffer textures, int i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) {
    uvec4 t = sceneFetch(texSceneTextures, i);
    GpuTexture g;
    g.offset = t.x;
    g.width = t.y;
    g.height = t.z;
    g.flags = t.w;
    return g;
  }
#endif
  return textures.textures[i];
}

uint loadTexel(TexelBuffer texels, uint i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) return sceneFetch(texSceneTexels, int(i)).x;
#endif
  return texels.texels[i];
}

// The object primitive i belongs to (gpu_types.h, kSceneObjects).
uint loadObject(ObjectBuffer objects, uint i) {
#ifdef WHITTED_SCENE_TEXEL_BINDING
  if (kSceneTexel) return sceneFetch(texSceneObjects, int(i)).x;
#endif
  return objects.objects[i];
}

// The linear value of the 8-bit sRGB code `code` (IEC 61966-2-1): the table at the start of the
// texel array (kSrgbTableTexels), one texel load, where pow cost about three times as much.
float srgbDecode(TexelBuffer texels, uint code) { return uintBitsToFloat(loadTexel(texels, code)); }

// One texel as linear RGBA: alpha linear, and the colour channels sRGB-decoded where the caller
// samples a colour (`colour`, a compile-time constant at every call site) from an sRGB texture.
// Only colour slots hold sRGB textures (glTF: base colour and emissive; the classic diffuse
// texture), so the decode is compiled only where it can apply: lavapipe runs all the code on the
// path whatever the flag says (../shared/docs/LAVAPIPE.md).
vec4 fetchTexel(TexelBuffer texels, GpuTexture t, int x, int y, bool colour) {
  uint packed = loadTexel(texels, t.offset + uint(y) * t.width + uint(x));
  vec4 c = unpackUnorm4x8(packed);
  if (colour && (t.flags & kTextureFlagSrgb) != 0u)
    c.rgb = vec3(srgbDecode(texels, packed & 0xffu), srgbDecode(texels, (packed >> 8u) & 0xffu),
                 srgbDecode(texels, (packed >> 16u) & 0xffu));
  return c;
}

// Texel index i on an axis of `size` texels under wrap mode 0 repeat, 1 mirrored repeat,
// 2 clamp to edge (the glTF sampler's modes). The callers' indices lie in [-1, 2 size]
// (wrapCoordinate keeps coordinates in [0, 1], [0, 2] or [-1, 2]), so one period added or taken
// away is the remainder: no integer division, which lavapipe compiles into one scalar divide
// per lane (672 of them in a glTF kernel). Beyond that range (never) the nearest edge.
int wrapTexel(int i, int size, uint mode) {
  int period = mode == 1u ? 2 * size : size;
  int m = i < 0 ? i + period : (i >= period ? i - period : i);
  m = clamp(m, 0, period - 1);
  if (mode == 1u) m = m < size ? m : period - 1 - m;
  if (mode == 2u) m = clamp(i, 0, size - 1);
  return m;
}

// Keeps a coordinate small before the float-to-int conversion: repeat is periodic in 1,
// mirrored repeat in 2, clamp needs nothing beyond [-1, 2].
float wrapCoordinate(float x, uint mode) {
  if (mode == 0u) return fract(x);
  if (mode == 1u) return x - 2.0 * floor(0.5 * x);
  return clamp(x, -1.0, 2.0);
}

// A footprint that selects level 0 of any texture (sampleTextureLod).
const float kTextureLevelZero = -1.0e30;

// The texture `index` (base record) at uv (v = 0 the first row), linear RGBA, from the mip
// level nearest to the footprint: `lodUv` is log2 of the footprint in uv units (the texture's
// size turns it into level-0 texels; kTextureLevelZero for level 0), bilinear unless the
// sampler says nearest. Non-finite uv reads texel (0,0) so a broken attribute never produces NaN.
// `colour`: the slot is a colour, sRGB-decoded where its texture is sRGB (fetchTexel).
vec4 sampleTextureLod(TextureBuffer textures, TexelBuffer texels, int index, vec2 uv, float lodUv, bool colour) {
  GpuTexture t0 = loadTexture(textures, index);
  uint levels = max((t0.flags >> 8u) & 31u, 1u);
  float lod = lodUv + 0.5 * log2(float(max(t0.width * t0.height, 1u)));
  int level = isnan(lod) ? 0 : int(clamp(floor(lod + 0.5), 0.0, float(levels - 1u)));
  GpuTexture t = level == 0 ? t0 : loadTexture(textures, index + level);
  if (t.width == 0u || t.height == 0u) return vec4(1.0);
  if (any(isnan(uv)) || any(isinf(uv))) uv = vec2(0.0);
  uint ws = t.flags & 3u, wt = (t.flags >> 2u) & 3u;
  uv = vec2(wrapCoordinate(uv.x, ws), wrapCoordinate(uv.y, wt));
  int w = int(t.width), h = int(t.height);
  // Nearest is the bilinear filter with weights (1, 0): the texel under uv, exactly (mix(a, b, 0)
  // is a for finite b). One path for both: lavapipe would run a separate nearest path too.
  bool nearest = (t.flags & kTextureFlagNearest) != 0u;
  vec2 p = uv * vec2(t.width, t.height) - (nearest ? 0.0 : 0.5);
  vec2 f = nearest ? vec2(0.0) : fract(p);
  ivec2 i0 = ivec2(floor(p));
  int x0 = wrapTexel(i0.x, w, ws), x1 = wrapTexel(i0.x + 1, w, ws);
  int y0 = wrapTexel(i0.y, h, wt), y1 = wrapTexel(i0.y + 1, h, wt);
  vec4 a = mix(fetchTexel(texels, t, x0, y0, colour), fetchTexel(texels, t, x1, y0, colour), f.x);
  vec4 b = mix(fetchTexel(texels, t, x0, y1, colour), fetchTexel(texels, t, x1, y1, colour), f.x);
  return mix(a, b, f.y);
}

// Level 0, RGB: the base-colour texture of a classic material.
vec3 sampleTexture(TextureBuffer textures, TexelBuffer texels, int index, vec2 uv) {
  return sampleTextureLod(textures, texels, index, uv, kTextureLevelZero, true).rgb;
}

#endif
