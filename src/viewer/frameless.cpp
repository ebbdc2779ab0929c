// Frameless scheduling: pixel order, per-frame segments, pixel count, sample order (frameless.h).
#include "viewer/frameless.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace whitted::viewer {

namespace {

// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
// OOPSLA 2014): a fixed, portable stream, so the order is the same on every platform.
uint64_t splitMix(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace

glm::uvec2 hilbertPoint(uint32_t order, uint64_t d) {
  // Builds the point from the lowest base-4 digit up: at level s the digit picks one of the
  // four quadrants, and the part built so far is reflected/transposed into that quadrant's
  // orientation (Hilbert 1891; the iterative form of Butz 1971).
  uint32_t x = 0, y = 0;
  for (uint32_t level = 0; level < order; ++level) {
    uint32_t s = 1u << level;
    uint32_t rx = static_cast<uint32_t>((d >> 1) & 1u);
    uint32_t ry = static_cast<uint32_t>((d ^ rx) & 1u);
    if (ry == 0) {
      if (rx == 1) {
        x = s - 1 - x;
        y = s - 1 - y;
      }
      std::swap(x, y);
    }
    x += s * rx;
    y += s * ry;
    d >>= 2;
  }
  return {x, y};
}

std::vector<uint32_t> framelessOrder(int width, int height, uint32_t chunk, uint32_t seed) {
  if (width <= 0 || height <= 0) return {};
  chunk = std::max(chunk, 1u);
  uint32_t order = 0;
  while ((1u << order) < static_cast<uint32_t>(std::max(width, height))) ++order;
  uint64_t total = uint64_t(1) << (2 * order);

  // The curve, clipped to the image, remembering where each chunk of curve positions starts.
  std::vector<uint32_t> curve;
  curve.reserve(size_t(width) * height);
  std::vector<std::pair<uint32_t, uint32_t>> chunks;  // (first, count) into `curve`
  for (uint64_t start = 0; start < total; start += chunk) {
    uint32_t first = static_cast<uint32_t>(curve.size());
    uint64_t end = std::min<uint64_t>(total, start + chunk);
    for (uint64_t d = start; d < end; ++d) {
      glm::uvec2 p = hilbertPoint(order, d);
      if (p.x < static_cast<uint32_t>(width) && p.y < static_cast<uint32_t>(height))
        curve.push_back(packPixel(p.x, p.y));
    }
    uint32_t count = static_cast<uint32_t>(curve.size()) - first;
    if (count) chunks.emplace_back(first, count);
  }

  // Fisher-Yates over the chunks (Knuth, TAOCP vol. 2, Algorithm P).
  uint64_t state = 0x5eed0000ull ^ (uint64_t(seed) << 32);
  for (size_t i = chunks.size(); i > 1; --i) {
    size_t j = static_cast<size_t>(splitMix(state) % i);
    std::swap(chunks[i - 1], chunks[j]);
  }

  std::vector<uint32_t> out;
  out.reserve(curve.size());
  for (const auto& [first, count] : chunks)
    out.insert(out.end(), curve.begin() + first, curve.begin() + first + count);
  return out;
}

std::vector<ListSegment> framelessSegments(uint64_t position, uint32_t count, uint32_t size,
                                           uint64_t freshEnd) {
  std::vector<ListSegment> out;
  if (size == 0) return out;
  count = std::min(count, size);
  uint64_t end = position + count;
  while (position < end) {
    uint32_t offset = static_cast<uint32_t>(position % size);
    uint64_t stop = std::min<uint64_t>(end, position + (size - offset));  // the list's end
    bool fresh = position < freshEnd;
    if (fresh) stop = std::min(stop, freshEnd);
    ListSegment seg;
    seg.offset = offset;
    seg.count = static_cast<uint32_t>(stop - position);
    seg.sampleBase = static_cast<uint32_t>(position / size);
    seg.fresh = fresh;
    out.push_back(seg);
    position = stop;
  }
  return out;
}

uint32_t adaptPixelCount(uint32_t current, double measuredMs, double targetMs, uint32_t minimum,
                         uint32_t size) {
  double scale = measuredMs > 0.0 && std::isfinite(measuredMs) ? targetMs / measuredMs : 2.0;
  scale = std::clamp(scale, 0.5, 2.0);
  double next = std::ceil(double(std::max(current, 1u)) * scale / 64.0) * 64.0;
  next = std::clamp(next, double(std::min(minimum, size)), double(size));
  return static_cast<uint32_t>(next);
}

uint32_t progressiveSampleIndex(uint32_t c) {
  uint32_t j = c % kProgressiveStrata;
  // Dimension 1: the van der Corput radical inverse in base 2 (bit reversal).
  uint32_t d0 = 0;
  for (uint32_t b = 0; b < 32; ++b) d0 |= ((j >> b) & 1u) << (31 - b);
  // Dimension 2: direction numbers v_k = v_{k-1} ^ (v_{k-1} >> 1), v_0 = 1 << 31.
  uint32_t d1 = 0;
  for (uint32_t v = 1u << 31, k = j; k; k >>= 1, v ^= v >> 1)
    if (k & 1u) d1 ^= v;
  uint32_t x = (d0 ^ 0x80000000u) >> 26;
  uint32_t y = (d1 ^ 0x80000000u) >> 26;
  return (c - j) + y * 64 + x;
}

}  // namespace whitted::viewer
