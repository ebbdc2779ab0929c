// The scene arrays as read-only storage texel buffers (RGBA32UI records, R32UI words): bindings
// WHITTED_SCENE_TEXEL_BINDING + kScene* (shared/gpu_types.h), read with sceneFetch, and the
// specialization constant that selects them over the buffer references (lib/traverse.glsl
// explains the choice). Included by traverse.glsl and scene_access.glsl when the kernel defines
// WHITTED_SCENE_TEXEL_BINDING.
//
// Storage rather than uniform texel buffers: lavapipe 22.3 compiles each texelFetch of a
// uniform texel buffer into a call of a fetch function, imageLoad inline; the same data and the
// same images, with the traversal kernels 6-13 % faster on most bench scenes and every full
// frame of the bench faster (docs/bench/optimizations.md). Both kinds are read-only views of the
// same buffers on a GPU.
#ifndef WHITTED_LIB_SCENE_TEXELS_GLSL
#define WHITTED_LIB_SCENE_TEXELS_GLSL

layout(binding = WHITTED_SCENE_TEXEL_BINDING + 0, rgba32ui) readonly uniform uimageBuffer texSceneNodes;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 1, rgba32ui) readonly uniform uimageBuffer texScenePrims;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 2, rgba32ui) readonly uniform uimageBuffer texSceneShading;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 3, rgba32ui) readonly uniform uimageBuffer texSceneMaterials;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 4, rgba32ui) readonly uniform uimageBuffer texSceneLights;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 5, rgba32ui) readonly uniform uimageBuffer texSceneTextures;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 6, r32ui) readonly uniform uimageBuffer texSceneTexels;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 7, r32ui) readonly uniform uimageBuffer texSceneObjects;
#define sceneFetch(view, i) imageLoad(view, i)
#ifndef WHITTED_SCENE_TEXEL_CONSTANT_ID
#define WHITTED_SCENE_TEXEL_CONSTANT_ID 3
#endif
layout(constant_id = WHITTED_SCENE_TEXEL_CONSTANT_ID) const bool kSceneTexel = true;

#endif
