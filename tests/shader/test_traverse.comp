#version 460
// Shader unit test: the traversal's queries over GpuPrim records (traverse_queries.glsl).
#extension GL_GOOGLE_include_directive : require
#include "traverse_queries.glsl"
