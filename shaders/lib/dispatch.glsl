// The workgroup row a dispatch of image-ordered work renders: workgroup row y takes row
// (y * stride) mod rows, a permutation when the host's stride is coprime to the rows
// (groupStrideFor, src/render/passes.h). lavapipe gives each of its threads a contiguous share
// of a dispatch's workgroups, so unpermuted rows put the top of the image on one core and the
// bottom on the other. A stride of 0 (a push block that does not set it) reads as 1.
#ifndef WHITTED_LIB_DISPATCH_GLSL
#define WHITTED_LIB_DISPATCH_GLSL

uint permutedGroupRow(uint stride) { return (gl_WorkGroupID.y * max(stride, 1u)) % gl_NumWorkGroups.y; }

#endif
