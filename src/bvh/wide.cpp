// The four-wide tree the device traverses, collapsed from the binary SAH tree (the collapse of
// Wald et al. 2008, "Getting Rid of Packets", and of Embree's BVH4 builders: a wide node takes
// its binary node's grandchildren, then opens its largest interior child while it has room).
// Every wide level therefore descends at least two binary levels on every path, which bounds
// the wide depth by half the binary one (gpu_types.h, kBvhStackSize).
#include <algorithm>
#include <stdexcept>
#include <string>

#include "bvh/bvh.h"
#include "ref/geometry.h"
#include "util/memory.h"

namespace whitted::bvh {

namespace {

struct Slot {
  glm::vec3 lo, hi;
  uint32_t index = 0, count = 0;  // the binary child: count 0 = interior node `index`
  bool interior() const { return count == 0; }
  bool empty() const { return !(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z); }
  float area() const {
    glm::vec3 e = hi - lo;
    return e.x * e.y + e.y * e.z + e.z * e.x;
  }
};

Slot childOf(const gpu::GpuBvhNode& n, int side) {
  return side == 0 ? Slot{n.aMin, n.aMax, n.aIndex, n.aCount} : Slot{n.bMin, n.bMax, n.bIndex, n.bCount};
}

class Collapser {
 public:
  explicit Collapser(const std::vector<gpu::GpuBvhNode>& binary) : binary_(binary) {}

  std::vector<gpu::GpuWideNode> wide;
  uint32_t depth = 0;

  // The wide nodes emit(b) makes: its own and its interior children's.
  size_t count(uint32_t b) const {
    Slot kids[4];
    int m = children(b, kids);
    size_t total = 1;
    for (int k = 0; k < m; ++k)
      if (kids[k].interior()) total += count(kids[k].index);
    return total;
  }

  // Emits the wide node that stands for binary node `b` (its children at wide depth `level`).
  uint32_t emit(uint32_t b, uint32_t level) {
    Slot kids[4];
    int m = children(b, kids);
    uint32_t w = static_cast<uint32_t>(wide.size());
    wide.emplace_back();
    for (int k = 0; k < 4; ++k) {
      glm::vec3 lo(ref::kEmptyBoxMin), hi(ref::kEmptyBoxMax);
      uint32_t child = gpu::kWideLeaf;
      if (k < m) {
        lo = kids[k].lo;
        hi = kids[k].hi;
        if (kids[k].interior()) {
          child = emit(kids[k].index, level + 1);
        } else {
          if (uint64_t(kids[k].index) + kids[k].count - 1 > gpu::kWideFirstMask)
            throw std::length_error("BVH leaf beyond the wide node's range (" +
                                    std::to_string(kids[k].count) + " primitives at " +
                                    std::to_string(kids[k].index) + ")");
          child = gpu::kWideLeaf | kids[k].index;
          depth = std::max(depth, level);
        }
      }
      gpu::GpuWideNode& n = wide[w];
      n.loX[k] = lo.x, n.loY[k] = lo.y, n.loZ[k] = lo.z;
      n.hiX[k] = hi.x, n.hiY[k] = hi.y, n.hiZ[k] = hi.z;
      n.child[k] = child;
    }
    return w;
  }

 private:
  // The children of the wide node of binary node `b`, in depth-first order: its grandchildren,
  // then its largest interior child opened while there is room. Returns how many (at most 4).
  int children(uint32_t b, Slot (&kids)[4]) const {
    int m = 0;
    for (int side = 0; side < 2; ++side) {
      Slot c = childOf(binary_[b], side);
      if (c.empty()) continue;
      if (!c.interior()) {
        kids[m++] = c;
        continue;
      }
      for (int g = 0; g < 2; ++g) {
        Slot gc = childOf(binary_[c.index], g);
        if (!gc.empty()) kids[m++] = gc;
      }
    }
    // Open the largest interior child while there is room (in place, so the order of the
    // subtrees stays depth-first). Only the root has empty binary children.
    while (m < 4) {
      int best = -1;
      for (int k = 0; k < m; ++k)
        if (kids[k].interior() && (best < 0 || kids[k].area() > kids[best].area())) best = k;
      if (best < 0) break;
      Slot open = kids[best];
      Slot first = childOf(binary_[open.index], 0), second = childOf(binary_[open.index], 1);
      for (int k = m; k > best + 1; --k) kids[k] = kids[k - 1];
      kids[best] = first;
      kids[best + 1] = second;
      ++m;
    }
    return m;
  }

  const std::vector<gpu::GpuBvhNode>& binary_;
};

}  // namespace

std::vector<gpu::GpuWideNode> collapseWide(const std::vector<gpu::GpuBvhNode>& binary, uint32_t* depth) {
  Collapser c(binary);
  if (!binary.empty()) {
    // Exactly the nodes it will hold: a guess short of them grew the array by copying it
    // (a 10M-sphere tree's 350 MB of nodes had reached 957 MB while it moved).
    reserveHuge(c.wide, c.count(0));
    c.emit(0, 1);
    if (c.wide.size() > size_t(gpu::kWideNodeMask) + 1)
      throw std::length_error(std::to_string(c.wide.size()) +
                              " BVH nodes, more than the wide node addresses");
  }
  if (depth) *depth = c.depth;
  return std::move(c.wide);
}

}  // namespace whitted::bvh
