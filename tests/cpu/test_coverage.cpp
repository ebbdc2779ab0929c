// render/coverage.h: which tiles the scene's upper BVH boxes can be seen in, against where
// rays through the tiles' pixels hit the boxes.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "bvh/bvh.h"
#include "render/coverage.h"

namespace {

using glm::vec3;
namespace bvh = whitted::bvh;

gpu::GpuPrim sphere(vec3 c, float r, uint32_t id) {
  gpu::GpuPrim p{};
  p.p0 = c;
  p.p1 = vec3(r, 0.0f, 0.0f);
  p.kindMaterial = gpu::kPrimSphere << 24;
  p.id = p.original = id;
  return p;
}

// A camera at the origin looking down -z, 90 degrees across, width x height pixels.
whitted::ScreenCamera camera(int width, int height) {
  float aspect = float(width) / float(height);
  return {vec3(0.0f), vec3(aspect, 0.0f, 0.0f), vec3(0.0f, 1.0f, 0.0f), vec3(0.0f, 0.0f, -1.0f), width,
          height};
}

// A tile is covered (> 0) where a ray through one of its pixels can hit a sphere's box, and
// only there, give or take the blocks of 8 pixels on the boxes' edges.
TEST(TileCoverage, TilesThatNoBoxProjectsOntoAreEmpty) {
  // Two small spheres: upper left and lower right of the view, 10 units ahead.
  std::vector<gpu::GpuPrim> prims = {sphere({-5.0f, 5.0f, -10.0f}, 0.5f, 0),
                                     sphere({5.0f, -5.0f, -10.0f}, 0.5f, 1)};
  bvh::Bvh tree = bvh::buildBvh(prims);
  whitted::ScreenCamera cam = camera(256, 256);
  std::vector<float> cov = whitted::tileCoverage(tree.wide, tree.prims, cam, 32);
  ASSERT_EQ(cov.size(), 64u);
  // Pixel of a point: ndc = (x / (-z), y / (-z)) on a 90-degree view; y down in pixels.
  auto pixel = [&](vec3 p) { return glm::vec2((p.x / -p.z + 1.0f) * 128.0f, (-p.y / -p.z + 1.0f) * 128.0f); };
  glm::vec2 a = pixel({-5.0f, 5.0f, -10.0f}), b = pixel({5.0f, -5.0f, -10.0f});
  int ta = int(a.y / 32) * 8 + int(a.x / 32), tb = int(b.y / 32) * 8 + int(b.x / 32);
  EXPECT_GT(cov[size_t(ta)], 0.0f);
  EXPECT_GT(cov[size_t(tb)], 0.0f);
  int empty = 0;
  for (size_t i = 0; i < cov.size(); ++i) {
    EXPECT_GE(cov[i], 0.0f);
    EXPECT_LE(cov[i], 1.0f);
    empty += cov[i] == 0.0f;
  }
  EXPECT_GE(empty, 50) << "the two spheres' boxes reach at most a few tiles each";
  // The centre of the image sees neither sphere (a box of both would cover it: the tree's
  // root is opened).
  EXPECT_EQ(cov[size_t(3 * 8 + 3)], 0.0f);
}

// Conservative where it cannot project: a camera inside a box sees it everywhere.
TEST(TileCoverage, ACameraInsideABoxCoversEveryTile) {
  std::vector<gpu::GpuPrim> prims = {sphere({0.0f, 0.0f, 0.0f}, 5.0f, 0)};
  bvh::Bvh tree = bvh::buildBvh(prims);
  std::vector<float> cov = whitted::tileCoverage(tree.wide, tree.prims, camera(100, 60), 16);
  ASSERT_EQ(cov.size(), size_t(7 * 4));
  for (float c : cov) EXPECT_EQ(c, 1.0f);
}

// Every tile whose pixels' rays hit a box of the tree is covered: rays through every pixel
// centre of a field of random spheres, against the boxes' coverage of their tile.
TEST(TileCoverage, EveryTileWithAHitIsCovered) {
  std::vector<gpu::GpuPrim> prims;
  uint32_t seed = 12345u;
  auto next = [&] {
    seed = seed * 1664525u + 1013904223u;
    return float(seed >> 8) / float(1u << 24);
  };
  for (uint32_t i = 0; i < 40; ++i)
    prims.push_back(sphere({next() * 16.0f - 8.0f, next() * 10.0f - 5.0f, -6.0f - next() * 10.0f}, 0.2f, i));
  bvh::Bvh tree = bvh::buildBvh(prims);
  whitted::ScreenCamera cam = camera(160, 96);
  const int tile = 16;
  std::vector<float> cov = whitted::tileCoverage(tree.wide, tree.prims, cam, tile);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      glm::vec2 ndc(2.0f * (x + 0.5f) / cam.width - 1.0f, 2.0f * (y + 0.5f) / cam.height - 1.0f);
      vec3 d = glm::normalize(cam.w + ndc.x * cam.u - ndc.y * cam.v);
      bvh::Ray ray{vec3(0.0f), d};
      if (bvh::closestHit(tree, ray, 0.0f, 3.0e38f).hit) {
        ASSERT_GT(cov[size_t((y / tile) * 10 + x / tile)], 0.0f) << "pixel " << x << "," << y;
      }
    }
}

}  // namespace
