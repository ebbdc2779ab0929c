// The scene arrays as uniform texel buffers: bindings WHITTED_SCENE_TEXEL_BINDING + kScene*
// (shared/gpu_types.h) and the specialization constant that selects them over the buffer
// references (lib/traverse.glsl explains the choice). Included by traverse.glsl and
// scene_access.glsl when the kernel defines WHITTED_SCENE_TEXEL_BINDING.
#ifndef WHITTED_LIB_SCENE_TEXELS_GLSL
#define WHITTED_LIB_SCENE_TEXELS_GLSL

layout(binding = WHITTED_SCENE_TEXEL_BINDING + 0) uniform usamplerBuffer texSceneNodes;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 1) uniform usamplerBuffer texScenePrims;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 2) uniform usamplerBuffer texSceneShading;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 3) uniform usamplerBuffer texSceneMaterials;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 4) uniform usamplerBuffer texSceneLights;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 5) uniform usamplerBuffer texSceneTextures;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 6) uniform usamplerBuffer texSceneTexels;
layout(binding = WHITTED_SCENE_TEXEL_BINDING + 7) uniform usamplerBuffer texSceneObjects;
#ifndef WHITTED_SCENE_TEXEL_CONSTANT_ID
#define WHITTED_SCENE_TEXEL_CONSTANT_ID 3
#endif
layout(constant_id = WHITTED_SCENE_TEXEL_CONSTANT_ID) const bool kSceneTexel = true;

#endif
