#include "render/coverage.h"

#include <algorithm>
#include <cmath>

#include "bvh/bvh.h"

namespace whitted {

namespace {

using Box = CoverageBox;

// Child k of a node: its box.
Box childBox(const gpu::GpuWideNode& n, int k) {
  return {{n.loX[k], n.loY[k], n.loZ[k]}, {n.hiX[k], n.hiY[k], n.hiZ[k]}};
}

Box primBox(const gpu::GpuPrim& p) {
  if (bvh::isSpherePrim(p)) return {p.p0 - glm::vec3(p.p1.x), p.p0 + glm::vec3(p.p1.x)};
  return {glm::min(p.p0, glm::min(p.p1, p.p2)), glm::max(p.p0, glm::max(p.p1, p.p2))};
}

// A box of the tree's upper levels: an interior node, a leaf, or one primitive (final).
struct Item {
  Box box;
  uint32_t child;  // GpuWideNode::child encoding; kNone for a primitive
};
constexpr uint32_t kNone = 0xffffffffu;

}  // namespace

std::vector<CoverageBox> coverageBoxes(const std::vector<gpu::GpuWideNode>& nodes,
                                       const std::vector<gpu::GpuPrim>& prims, int maxBoxes) {
  std::vector<Item> level;
  if (nodes.empty()) return {};
  level.push_back({{glm::vec3(0.0f), glm::vec3(0.0f)}, 0u});  // the root (its box is never used)
  bool root = true;
  for (;;) {
    std::vector<Item> next;
    bool opened = false;
    for (const Item& it : level) {
      if (it.child == kNone) {
        next.push_back(it);
      } else if ((it.child & gpu::kWideLeaf) != 0u) {
        glm::uvec2 span = bvh::wideLeafSpan(it.child, prims);
        for (uint32_t i = span.x; i < span.y; ++i) next.push_back({primBox(prims[i]), kNone});
        if (prims.empty()) next.push_back({it.box, kNone});  // leaves stay boxes
        opened = true;
      } else if (it.child < nodes.size()) {
        const gpu::GpuWideNode& n = nodes[it.child];
        for (int k = 0; k < 4; ++k) {
          Box b = childBox(n, k);
          if (b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z) next.push_back({b, n.child[k]});
        }
        opened = true;
      }
    }
    if (!opened || (!root && next.size() > size_t(maxBoxes))) break;
    level = std::move(next);
    root = false;
  }
  std::vector<Box> boxes;
  for (const Item& it : level) boxes.push_back(it.box);
  return boxes;
}

std::vector<float> tileCoverage(const std::vector<gpu::GpuWideNode>& nodes,
                                const std::vector<gpu::GpuPrim>& prims, const ScreenCamera& cam, int tile,
                                int maxBoxes) {
  return tileCoverage(coverageBoxes(nodes, prims, maxBoxes), cam, tile);
}

std::vector<float> tileCoverage(const std::vector<CoverageBox>& boxes, const ScreenCamera& cam, int tile) {
  const int width = cam.width, height = cam.height;
  const int rx = cam.regionWidth > 0 ? cam.regionX : 0, ry = cam.regionWidth > 0 ? cam.regionY : 0;
  const int rw = cam.regionWidth > 0 ? cam.regionWidth : width,
            rh = cam.regionWidth > 0 ? cam.regionHeight : height;
  const int tilesX = (rw + tile - 1) / tile, tilesY = (rh + tile - 1) / tile;
  const float uu = glm::dot(cam.u, cam.u), vv = glm::dot(cam.v, cam.v);
  struct Rect {
    float x0, y0, x1, y1;  // pixels, inclusive
  };
  std::vector<Rect> rects;
  for (const Box& b : boxes) {
    // The box's corners on the screen; a corner at or behind the camera plane makes the box
    // cover the whole image.
    Rect r{3.0e38f, 3.0e38f, -3.0e38f, -3.0e38f};
    bool behind = false;
    for (int c = 0; c < 8 && !behind; ++c) {
      glm::vec3 p((c & 1) ? b.hi.x : b.lo.x, (c & 2) ? b.hi.y : b.lo.y, (c & 4) ? b.hi.z : b.lo.z);
      glm::vec3 q = p - cam.origin;
      float z = glm::dot(q, cam.w);
      behind = !(z > 1e-6f * glm::length(q));
      float nx = glm::dot(q, cam.u) / (uu * z), ny = -glm::dot(q, cam.v) / (vv * z);
      float px = (nx + 1.0f) * 0.5f * float(width), py = (ny + 1.0f) * 0.5f * float(height);
      r = {std::min(r.x0, px), std::min(r.y0, py), std::max(r.x1, px), std::max(r.y1, py)};
    }
    // One pixel of margin: sample jitter and the rounding of the projection.
    if (behind || !std::isfinite(r.x0 + r.x1 + r.y0 + r.y1)) r = {-3.0e38f, -3.0e38f, 3.0e38f, 3.0e38f};
    rects.push_back({r.x0 - 1.0f, r.y0 - 1.0f, r.x1 + 1.0f, r.y1 + 1.0f});
  }
  std::vector<float> coverage(size_t(tilesX) * tilesY, 0.0f);
  for (int ty = 0; ty < tilesY; ++ty)
    for (int tx = 0; tx < tilesX; ++tx) {
      // The tile's 8 x 8 blocks of pixels (its workgroups), clipped to the region.
      int n = 0, touched = 0;
      int x0 = rx + tx * tile, y0 = ry + ty * tile;
      int xEnd = std::min(x0 + tile, rx + rw), yEnd = std::min(y0 + tile, ry + rh);
      for (int y = y0; y < yEnd; y += 8)
        for (int x = x0; x < xEnd; x += 8) {
          float bx1 = float(std::min(x + 8, xEnd)), by1 = float(std::min(y + 8, yEnd));
          ++n;
          for (const Rect& r : rects)
            if (r.x1 >= float(x) && r.x0 <= bx1 && r.y1 >= float(y) && r.y0 <= by1) {
              ++touched;
              break;
            }
        }
      coverage[size_t(ty) * tilesX + tx] = n > 0 ? float(touched) / float(n) : 0.0f;
    }
  return coverage;
}

}  // namespace whitted
