// The frameless pixel order (Hilbert curve, chunks, permutation), its per-frame segments, the
// adaptive pixel count and the progressive sample order.
#include <gtest/gtest.h>

#include <set>

// frameless.cpp is compiled into test_cpu as well as into the whitted executable (CMakeLists.txt).
#include "viewer/frameless.h"

using namespace whitted::viewer;

TEST(Frameless, HilbertCurveVisitsEverySquarePointAsANeighbourChain) {
  for (uint32_t order = 0; order <= 5; ++order) {
    uint32_t side = 1u << order;
    std::set<std::pair<uint32_t, uint32_t>> seen;
    glm::uvec2 prev{0, 0};
    for (uint64_t d = 0; d < uint64_t(side) * side; ++d) {
      glm::uvec2 p = hilbertPoint(order, d);
      ASSERT_LT(p.x, side);
      ASSERT_LT(p.y, side);
      EXPECT_TRUE(seen.insert({p.x, p.y}).second) << "order " << order << " d " << d;
      if (d > 0) {
        int dist = std::abs(int(p.x) - int(prev.x)) + std::abs(int(p.y) - int(prev.y));
        EXPECT_EQ(dist, 1) << "order " << order << " d " << d;
      }
      prev = p;
    }
    EXPECT_EQ(hilbertPoint(order, 0), glm::uvec2(0, 0));
    EXPECT_EQ(hilbertPoint(order, uint64_t(side) * side - 1), glm::uvec2(side - 1, 0));
  }
}

TEST(Frameless, OrderHoldsEveryPixelOnceForAnySize) {
  for (auto [w, h] : {std::pair{1, 1}, {7, 3}, {64, 64}, {160, 120}, {33, 200}}) {
    std::vector<uint32_t> list = framelessOrder(w, h, 64, 1);
    ASSERT_EQ(list.size(), size_t(w) * h);
    std::vector<int> count(size_t(w) * h, 0);
    for (uint32_t e : list) {
      glm::uvec2 p = unpackPixel(e);
      ASSERT_LT(p.x, uint32_t(w));
      ASSERT_LT(p.y, uint32_t(h));
      ++count[p.y * w + p.x];
    }
    for (int c : count) EXPECT_EQ(c, 1) << w << "x" << h;
  }
}

TEST(Frameless, ChunksAreSquareBlocksInAShuffledOrder) {
  // On a power-of-two square each aligned chunk of 64 curve positions is an 8x8 block.
  std::vector<uint32_t> list = framelessOrder(64, 64, 64, 7);
  bool shuffled = false;
  for (size_t c = 0; c < list.size() / 64; ++c) {
    glm::uvec2 first = unpackPixel(list[c * 64]);
    glm::uvec2 lo = first, hi = first;
    for (size_t i = 0; i < 64; ++i) {
      glm::uvec2 p = unpackPixel(list[c * 64 + i]);
      lo = glm::min(lo, p), hi = glm::max(hi, p);
    }
    EXPECT_EQ(hi - lo, glm::uvec2(7, 7)) << "chunk " << c;
    if (c > 0 && first != hilbertPoint(6, c * 64)) shuffled = true;
  }
  EXPECT_TRUE(shuffled);
  // The order is fixed by the seed, and another seed gives another order.
  EXPECT_EQ(framelessOrder(64, 64, 64, 7), list);
  EXPECT_NE(framelessOrder(64, 64, 64, 8), list);
}

TEST(Frameless, AShortRunOfTheListSpreadsOverTheImage) {
  // The first 1/16 of the list (16 chunks of 8x8) lands in 10 or more of the 64 16x16 blocks
  // of a 128x128 image: scattered, where the unshuffled curve would fill 4 adjacent blocks.
  std::vector<uint32_t> list = framelessOrder(128, 128, 64, 3);
  std::set<uint32_t> blocks;
  for (size_t i = 0; i < list.size() / 16; ++i) {
    glm::uvec2 p = unpackPixel(list[i]);
    blocks.insert((p.y / 16) * 8 + p.x / 16);
  }
  EXPECT_GE(blocks.size(), 10u);
}

TEST(Frameless, SegmentsWrapAndSplitAtTheEndOfTheFreshPass) {
  // Plain: inside the list.
  auto s = framelessSegments(10, 20, 100, 0);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].offset, 10u);
  EXPECT_EQ(s[0].count, 20u);
  EXPECT_EQ(s[0].sampleBase, 0u);
  EXPECT_FALSE(s[0].fresh);
  // Wrapping: the second part is the next pass.
  s = framelessSegments(290, 20, 100, 0);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].offset, 90u);
  EXPECT_EQ(s[0].count, 10u);
  EXPECT_EQ(s[0].sampleBase, 2u);
  EXPECT_EQ(s[1].offset, 0u);
  EXPECT_EQ(s[1].count, 10u);
  EXPECT_EQ(s[1].sampleBase, 3u);
  // A change at position 150: entries up to 250 replace, the rest blend.
  s = framelessSegments(240, 30, 100, 250);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_TRUE(s[0].fresh);
  EXPECT_EQ(s[0].offset, 40u);
  EXPECT_EQ(s[0].count, 10u);
  EXPECT_FALSE(s[1].fresh);
  EXPECT_EQ(s[1].offset, 50u);
  EXPECT_EQ(s[1].count, 20u);
  // More than the list: one full pass.
  uint32_t total = 0;
  for (const ListSegment& seg : framelessSegments(5, 1000, 100, 0)) total += seg.count;
  EXPECT_EQ(total, 100u);
  EXPECT_TRUE(framelessSegments(0, 10, 0, 0).empty());
}

TEST(Frameless, PixelCountFollowsTheTargetFrameTime) {
  EXPECT_EQ(adaptPixelCount(4096, 33.0, 33.0, 1024, 1 << 20), 4096u);
  EXPECT_EQ(adaptPixelCount(4096, 66.0, 33.0, 1024, 1 << 20), 2048u);
  EXPECT_EQ(adaptPixelCount(4096, 10.0, 33.0, 1024, 1 << 20), 8192u);    // step at most 2x
  EXPECT_EQ(adaptPixelCount(4096, 1000.0, 33.0, 1024, 1 << 20), 2048u);  // step at least 1/2
  EXPECT_EQ(adaptPixelCount(1024, 1000.0, 33.0, 1024, 1 << 20), 1024u);  // the minimum
  EXPECT_EQ(adaptPixelCount(60000, 1.0, 33.0, 1024, 76800), 76800u);     // the whole list
  EXPECT_EQ(adaptPixelCount(100, 33.0, 33.0, 64, 1 << 20) % 64, 0u);     // whole rows of 64
}

TEST(Frameless, ProgressiveSamplesVisitEveryStratumOnceAndStartAtTheCentre) {
  std::set<uint32_t> strata;
  for (uint32_t c = 0; c < kProgressiveStrata; ++c) {
    uint32_t i = progressiveSampleIndex(c);
    ASSERT_LT(i, kProgressiveStrata);
    strata.insert(i);
  }
  EXPECT_EQ(strata.size(), size_t(kProgressiveStrata));
  EXPECT_EQ(progressiveSampleIndex(0), 32u * 64u + 32u);  // stratum (32, 32): the pixel centre
  // Any 4^k prefix covers a 2^k grid: the first 16 samples, one in each 16x16-strata block.
  std::set<uint32_t> blocks;
  for (uint32_t c = 0; c < 16; ++c) {
    uint32_t i = progressiveSampleIndex(c);
    blocks.insert(((i / 64) / 16) * 4 + (i % 64) / 16);
  }
  EXPECT_EQ(blocks.size(), 16u);
  // Later cycles use new sample indices (new random numbers) over the same strata.
  EXPECT_EQ(progressiveSampleIndex(kProgressiveStrata + 5), kProgressiveStrata + progressiveSampleIndex(5));
}
