#version 460
// Shader unit test: the traversal's queries over a scene of spheres stored as GpuSphere texels
// (gpu_types.h, kFeatureCompactSpheres; traverse_queries.glsl).
#extension GL_GOOGLE_include_directive : require
#define WHITTED_DEFAULT_FEATURES (kFeatureSpheres | kFeatureCompactSpheres)
#include "traverse_queries.glsl"
