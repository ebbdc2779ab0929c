// The workgroup row a dispatch of image-ordered work renders: workgroup row y takes row
// (y * stride) mod rows, a permutation when the host's stride is coprime to the rows
// (groupStrideFor, src/render/passes.h). lavapipe gives each of its threads a contiguous share
// of a dispatch's workgroups, so unpermuted rows put the top of the image on one core and the
// bottom on the other. A stride of 0 (a push block that does not set it) reads as 1.
#ifndef WHITTED_LIB_DISPATCH_GLSL
#define WHITTED_LIB_DISPATCH_GLSL

uint permutedGroupRow(uint stride) { return (gl_WorkGroupID.y * max(stride, 1u)) % gl_NumWorkGroups.y; }

// The workgroup (column, row): the row permuted as above, or in a dispatch of one row the column
// (y = 0), so that each thread's share spans the row (groupStrideFor(columns, rows)).
uvec2 permutedGroup(uint stride) {
  if (gl_NumWorkGroups.y == 1u) return uvec2((gl_WorkGroupID.x * max(stride, 1u)) % gl_NumWorkGroups.x, 0u);
  return uvec2(gl_WorkGroupID.x, permutedGroupRow(stride));
}

#endif
