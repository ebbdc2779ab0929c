// Frameless rendering (Parker et al., "Interactive Ray Tracing", I3D 1999, after Bishop et al.
// 1994): each displayed frame updates only a quasi-random subset of the pixels. The pixel
// order is a Hilbert curve over the power-of-two square enclosing the image, cut into chunks
// of consecutive curve positions, with the chunks shuffled; a frame renders the next N entries
// of that list, wrapping around. Within a chunk the pixels are spatially coherent (one chunk
// of 4^k positions aligned to 4^k is a 2^k square), across chunks the order is scattered, so
// any run of N entries spreads over the whole image.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace whitted::viewer {

// Point d of the Hilbert curve filling a (1 << order)-square, d in [0, 4^order). Consecutive
// d are 4-neighbours; d = 0 is (0, 0), the last point is (side - 1, 0).
glm::uvec2 hilbertPoint(uint32_t order, uint64_t d);

// The viewer's schedule: pixels per chunk of the order, and the fewest pixels a frame updates.
constexpr uint32_t kFramelessChunk = 64;
constexpr uint32_t kFramelessMinPixels = 1024;

// Packed pixel entry of RenderTarget::pixelList (gpu_types.h kBindingPixelList).
inline uint32_t packPixel(uint32_t x, uint32_t y) { return x | y << 16; }
inline glm::uvec2 unpackPixel(uint32_t p) { return {p & 0xffffu, p >> 16}; }

// Every pixel of a width x height image exactly once: the Hilbert order of the enclosing
// power-of-two square, cut into chunks of `chunk` curve positions (pixels outside the image
// dropped, empty chunks removed), the chunks in a pseudo-random order fixed by `seed`.
// width and height must be in [1, 65535].
std::vector<uint32_t> framelessOrder(int width, int height, uint32_t chunk, uint32_t seed);

// One recordPixelList call: entries [offset, offset + count) of the list.
struct ListSegment {
  uint32_t offset = 0;
  uint32_t count = 0;
  uint32_t sampleBase = 0;  // the pass over the list these entries belong to
  bool fresh = false;       // first visit since the last restart: replace the pixel's value
};

// Splits `count` consecutive entries starting at the running position `position` (counted
// from the start of the run, over a list of `size` entries that wraps around) into segments
// that neither wrap nor straddle `freshEnd`: entries before it are the first visits after a
// camera or knob change (the caller sets freshEnd = position + size at the change), so they
// replace stale pixels instead of blending into them. count is clamped to size.
std::vector<ListSegment> framelessSegments(uint64_t position, uint32_t count, uint32_t size,
                                           uint64_t freshEnd);

// The number of pixels the next frame should update so that frames take about `targetMs`:
// scaled by targetMs / measuredMs with the step bounded to [1/2, 2], rounded up to a whole
// row of 64 invocations, at least `minimum`, at most `size`.
uint32_t adaptPixelCount(uint32_t current, double measuredMs, double targetMs, uint32_t minimum,
                         uint32_t size);

// Progressive accumulation while the camera is still: the c-th sample of a pixel, as the sample
// index render.comp takes with frame.spp = kProgressiveStrata (64 x 64 strata, row-major:
// index y * 64 + x, wrapping modulo kProgressiveStrata). The strata are visited in the order
// of the first two dimensions of the Sobol sequence (Sobol 1967), digitally shifted by 1/2 so
// that c = 0 lies next to the pixel centre: the first 4^k samples hit every stratum of a
// 2^k x 2^k grid exactly once (a (0,2)-sequence), so any prefix is well spread.
constexpr uint32_t kProgressiveStrata = 4096;
uint32_t progressiveSampleIndex(uint32_t c);

}  // namespace whitted::viewer
