// Where an image can see the scene: the screen rectangles of the BVH's upper boxes, counted
// per tile, so that the renderer picks per tile between the megakernel's inline path and its
// primary pass (render.comp, kPrimaryPass). On lavapipe every subgroup runs the whole shading
// code whatever its lanes need (../shared/docs/LAVAPIPE.md): a tile of background costs the
// inline kernel a masked pass of the shading per subgroup, and the primary pass only its camera
// rays; where most subgroups hit, the primary pass's records and second dispatch cost more.
#pragma once

#include <vector>

#include "shared/gpu_types.h"

namespace whitted {

// The pinhole camera of a frame as render.comp's cameraRay makes its rays: a pixel position p
// sees along camW + ndc.x camU - ndc.y camV, ndc = 2 p / (width, height) - 1 (device space).
struct ScreenCamera {
  glm::vec3 origin, u, v, w;
  int width = 0, height = 0;
  // The rectangle the tiles cover (render --region; regionWidth 0: the whole image). Tiles
  // start at its corner.
  int regionX = 0, regionY = 0, regionWidth = 0, regionHeight = 0;
};

// For each tile of `tile` x `tile` pixels of the camera's region (row-major from its corner,
// the last row and column clipped), the
// fraction of its 8 x 8-pixel blocks (one workgroup each) that the screen rectangle of some box
// of the four-wide BVH `nodes` over the leaf-ordered `prims` touches, the boxes taken level by
// level from the top (interior nodes open into their children, leaves into their primitives)
// while a level holds at most `maxBoxes`. Conservative: a box reaching behind the camera plane covers
// everything, and a block that no rectangle touches sees no primitive (its camera rays all miss).
// Empty `prims` (a two-level tree's top level, whose leaves are instances): leaves stay boxes.
std::vector<float> tileCoverage(const std::vector<gpu::GpuWideNode>& nodes,
                                const std::vector<gpu::GpuPrim>& prims, const ScreenCamera& camera, int tile,
                                int maxBoxes = 64);

// The two halves of tileCoverage: the boxes it projects, which depend on the tree alone (a
// compiled scene keeps them, and needs no tree on the host to plan a frame), and their
// projection for a camera.
struct CoverageBox {
  glm::vec3 lo, hi;
};
std::vector<CoverageBox> coverageBoxes(const std::vector<gpu::GpuWideNode>& nodes,
                                       const std::vector<gpu::GpuPrim>& prims, int maxBoxes = 64);
std::vector<float> tileCoverage(const std::vector<CoverageBox>& boxes, const ScreenCamera& camera, int tile);

}  // namespace whitted
