#version 460
// Shader unit test: the traversal's queries over a two-level tree (gpu_types.h,
// kFeatureInstances: a top level over instances entered with the ray in their space, and the
// world's own geometry; traverse_queries.glsl).
#extension GL_GOOGLE_include_directive : require
#define WHITTED_DEFAULT_FEATURES (kFeatureSpheres | kFeatureTriangles | kFeatureInstances)
#include "traverse_queries.glsl"
