// Binned SAH BVH build (Wald 2007, "On fast Construction of SAH-based Bounding Volume
// Hierarchies", section 3: centroid binning, linear-time sweep) over all three axes, flattened
// depth-first into the two-box nodes of gpu_types.h (Aila and Laine 2009 node layout; the
// leaf-order primitive array as in madmann91/bvh and tinybvh). See bvh.h for the contract.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "bvh/bvh.h"
#include "ref/geometry.h"

namespace whitted::bvh {

namespace {

struct Box {
  glm::vec3 lo{std::numeric_limits<float>::infinity()};
  glm::vec3 hi{-std::numeric_limits<float>::infinity()};
  void grow(glm::vec3 l, glm::vec3 h) {
    lo = glm::min(lo, l);
    hi = glm::max(hi, h);
  }
  void grow(const Box& b) { grow(b.lo, b.hi); }
  bool empty() const { return !(lo.x <= hi.x); }
  float area() const {
    if (empty()) return 0.0f;
    glm::vec3 e = hi - lo;
    return 2.0f * (e.x * e.y + e.y * e.z + e.z * e.x);
  }
};

// One primitive reference, 32 bytes, partitioned in place (sequential access while binning).
struct Ref {
  glm::vec3 lo;
  uint32_t prim;
  glm::vec3 hi;
  float pad;
  glm::vec3 centroid() const { return 0.5f * (lo + hi); }
};

struct Split {
  uint32_t mid = 0;  // refs [begin, mid) go left
  Box left, right;
  bool median = false;
};

constexpr int kMaxBins = 64;

class Builder {
 public:
  Builder(const BvhBuildOptions& o, std::vector<Ref>& refs, BvhStats& stats)
      : opt_(o), refs_(refs), stats_(stats) {
    bins_ = std::clamp(o.bins, 2, kMaxBins);
    leaf_ = static_cast<uint32_t>(std::max(1, o.maxLeafSize));
    maxDepth_ = std::max<uint32_t>(1, o.maxDepth);
  }

  std::vector<gpu::GpuBvhNode> nodes;

  void build() {
    uint32_t n = static_cast<uint32_t>(refs_.size());
    nodes.reserve(n / std::max<uint32_t>(1, leaf_ / 2) + 2);
    nodes.emplace_back();
    if (n <= leaf_) {
      Box b = bounds(0, n);
      if (n > 0) setLeaf(0, 0, 0, n, b, 1);
      else setEmpty(0, 0);
      setEmpty(0, 1);
      return;
    }
    Split s = findSplit(0, n, 1);
    setChildren(0, 0, n, s, 1);
  }

 private:
  // Levels of median splits a set of n refs needs before its parts fit in leaves.
  uint32_t needed(uint32_t n) const {
    uint32_t levels = 0;
    uint64_t cap = leaf_;
    while (cap < n) {
      cap *= 2;
      ++levels;
    }
    return levels;
  }

  Box bounds(uint32_t begin, uint32_t end) const {
    Box b;
    for (uint32_t i = begin; i < end; ++i) b.grow(refs_[i].lo, refs_[i].hi);
    return b;
  }

  void setSlot(uint32_t node, int which, glm::vec3 lo, glm::vec3 hi, uint32_t index, uint32_t count) {
    gpu::GpuBvhNode& nd = nodes[node];
    if (which == 0) {
      nd.aMin = lo;
      nd.aMax = hi;
      nd.aIndex = index;
      nd.aCount = count;
    } else {
      nd.bMin = lo;
      nd.bMax = hi;
      nd.bIndex = index;
      nd.bCount = count;
    }
  }

  void setEmpty(uint32_t node, int which) {
    setSlot(node, which, glm::vec3(ref::kEmptyBoxMin), glm::vec3(ref::kEmptyBoxMax), 0, 1);
  }

  void setLeaf(uint32_t node, int which, uint32_t begin, uint32_t end, const Box& b, uint32_t depth) {
    uint32_t count = end - begin;
    setSlot(node, which, b.lo, b.hi, begin, count);
    ++stats_.leafCount;
    stats_.depth = std::max(stats_.depth, depth);
    if (stats_.leafSizes.size() <= count) stats_.leafSizes.resize(count + 1, 0);
    ++stats_.leafSizes[count];
  }

  // Children of `node` are the two sides of split s of [begin, end), at depth `depth`.
  void setChildren(uint32_t node, uint32_t begin, uint32_t end, const Split& s, uint32_t depth) {
    setChild(node, 0, begin, s.mid, s.left, depth);
    setChild(node, 1, s.mid, end, s.right, depth);
  }

  void setChild(uint32_t node, int which, uint32_t begin, uint32_t end, const Box& box, uint32_t depth) {
    uint32_t n = end - begin;
    if (n <= 1 || depth >= maxDepth_) {
      setLeaf(node, which, begin, end, box, depth);
      return;
    }
    Split s = findSplit(begin, end, depth + 1);
    if (n <= leaf_ && !s.median) {
      float area = box.area();
      float leafCost = opt_.intersectionCost * static_cast<float>(n);
      float splitCost = opt_.traversalCost;
      if (area > 0.0f)
        splitCost += opt_.intersectionCost *
                     (s.left.area() * static_cast<float>(s.mid - begin) +
                      s.right.area() * static_cast<float>(end - s.mid)) /
                     area;
      if (leafCost <= splitCost) {
        setLeaf(node, which, begin, end, box, depth);
        return;
      }
    } else if (n <= leaf_) {
      // Coincident centroids: splitting by index gains nothing.
      setLeaf(node, which, begin, end, box, depth);
      return;
    }
    uint32_t child = static_cast<uint32_t>(nodes.size());
    nodes.emplace_back();
    setSlot(node, which, box.lo, box.hi, child, 0);
    setChildren(child, begin, end, s, depth + 1);
  }

  // The best split of [begin, end) whose parts become children at depth childDepth.
  Split findSplit(uint32_t begin, uint32_t end, uint32_t childDepth) {
    uint32_t n = end - begin;
    Box cb;
    for (uint32_t i = begin; i < end; ++i) {
      glm::vec3 c = refs_[i].centroid();
      cb.grow(c, c);
    }
    glm::vec3 ext = cb.hi - cb.lo;
    // Trivial members: only the bins in use are initialised (this runs once per node).
    struct Bin {
      glm::vec3 lo, hi;
      uint32_t count;
      Box box() const { return count ? Box{lo, hi} : Box(); }
    };
    Bin bins[3][kMaxBins];
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < bins_; ++k) {
        bins[a][k].lo = glm::vec3(std::numeric_limits<float>::infinity());
        bins[a][k].hi = -bins[a][k].lo;
        bins[a][k].count = 0;
      }
    glm::vec3 scale(0.0f);
    for (int a = 0; a < 3; ++a)
      scale[a] = ext[a] > 0.0f ? static_cast<float>(bins_) * (1.0f - 1e-6f) / ext[a] : 0.0f;
    bool any = ext.x > 0.0f || ext.y > 0.0f || ext.z > 0.0f;
    float bestCost = std::numeric_limits<float>::infinity();
    int bestAxis = -1, bestBin = 0;
    if (any) {
      for (uint32_t i = begin; i < end; ++i) {
        const Ref& r = refs_[i];
        glm::vec3 c = r.centroid();
        for (int a = 0; a < 3; ++a) {
          if (scale[a] == 0.0f) continue;
          int k = std::min(bins_ - 1, static_cast<int>((c[a] - cb.lo[a]) * scale[a]));
          Bin& b = bins[a][k];
          b.lo = glm::min(b.lo, r.lo);
          b.hi = glm::max(b.hi, r.hi);
          ++b.count;
        }
      }
      for (int a = 0; a < 3; ++a) {
        if (scale[a] == 0.0f) continue;
        float rightArea[kMaxBins];
        uint32_t rightCount[kMaxBins];
        Box acc;
        uint32_t cnt = 0;
        for (int k = bins_ - 1; k > 0; --k) {
          acc.grow(bins[a][k].box());
          cnt += bins[a][k].count;
          rightArea[k] = acc.area();
          rightCount[k] = cnt;
        }
        acc = Box();
        cnt = 0;
        for (int k = 0; k < bins_ - 1; ++k) {
          acc.grow(bins[a][k].box());
          cnt += bins[a][k].count;
          if (cnt == 0 || rightCount[k + 1] == 0) continue;
          float cost =
              acc.area() * static_cast<float>(cnt) + rightArea[k + 1] * static_cast<float>(rightCount[k + 1]);
          if (cost < bestCost) {
            bestCost = cost;
            bestAxis = a;
            bestBin = k;
          }
        }
      }
    }
    Split s;
    if (bestAxis >= 0) {
      float lo = cb.lo[bestAxis], sc = scale[bestAxis];
      int nb = bins_;
      Ref* mid = std::partition(refs_.data() + begin, refs_.data() + end, [&](const Ref& r) {
        float c = 0.5f * (r.lo[bestAxis] + r.hi[bestAxis]);
        return std::min(nb - 1, static_cast<int>((c - lo) * sc)) <= bestBin;
      });
      s.mid = static_cast<uint32_t>(mid - refs_.data());
      for (int k = 0; k < bins_; ++k) (k <= bestBin ? s.left : s.right).grow(bins[bestAxis][k].box());
      uint32_t big = std::max(s.mid - begin, end - s.mid);
      if (childDepth + needed(big) <= maxDepth_) return s;
    }
    // Median split: by position along the widest centroid axis, or by index when all the
    // centroids coincide. Halving keeps the depth bound (needed(ceil(n/2)) = needed(n) - 1).
    ++stats_.medianSplits;
    s = Split();
    s.median = true;
    s.mid = begin + n / 2;
    if (any) {
      int axis = (ext.x >= ext.y && ext.x >= ext.z) ? 0 : (ext.y >= ext.z ? 1 : 2);
      std::nth_element(
          refs_.begin() + begin, refs_.begin() + s.mid, refs_.begin() + end,
          [axis](const Ref& x, const Ref& y) { return x.lo[axis] + x.hi[axis] < y.lo[axis] + y.hi[axis]; });
    }
    s.left = bounds(begin, s.mid);
    s.right = bounds(s.mid, end);
    return s;
  }

  const BvhBuildOptions& opt_;
  std::vector<Ref>& refs_;
  BvhStats& stats_;
  int bins_ = 16;
  uint32_t leaf_ = 4;
  uint32_t maxDepth_ = 46;
};

}  // namespace

void primBounds(const gpu::GpuPrim& p, glm::vec3& lo, glm::vec3& hi) {
  if ((p.kindMaterial >> 24) == gpu::kPrimSphere) {
    glm::vec3 r(std::fabs(p.p1.x));
    lo = p.p0 - r;
    hi = p.p0 + r;
  } else {
    lo = glm::min(p.p0, glm::min(p.p1, p.p2));
    hi = glm::max(p.p0, glm::max(p.p1, p.p2));
  }
}

Bvh buildBvh(std::vector<gpu::GpuPrim> prims, const BvhBuildOptions& options) {
  auto start = std::chrono::steady_clock::now();
  Bvh bvh;
  std::vector<Ref> refs(prims.size());
  for (size_t i = 0; i < prims.size(); ++i) {
    primBounds(prims[i], refs[i].lo, refs[i].hi);
    refs[i].prim = static_cast<uint32_t>(i);
    refs[i].pad = 0.0f;
  }
  Builder b(options, refs, bvh.stats);
  b.build();
  bvh.nodes = std::move(b.nodes);
  bvh.prims.resize(prims.size());
  for (size_t i = 0; i < refs.size(); ++i) bvh.prims[i] = prims[refs[i].prim];
  bvh.stats.nodeCount = static_cast<uint32_t>(bvh.nodes.size());
  bvh.wide = collapseWide(bvh.nodes, &bvh.stats.wideDepth);
  bvh.stats.wideNodeCount = static_cast<uint32_t>(bvh.wide.size());
  bvh.stats.nodeBytes = bvh.wide.size() * sizeof(gpu::GpuWideNode);
  bvh.stats.primBytes = bvh.prims.size() * sizeof(gpu::GpuPrim);
  bvh.stats.sahCost = sahCost(bvh, options);
  bvh.stats.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return bvh;
}

double sahCost(const Bvh& bvh, const BvhBuildOptions& options) {
  if (bvh.nodes.empty()) return 0.0;
  auto area = [](glm::vec3 lo, glm::vec3 hi) {
    if (!(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z)) return 0.0;
    glm::dvec3 e = glm::dvec3(hi) - glm::dvec3(lo);
    return 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
  };
  const gpu::GpuBvhNode& r = bvh.nodes[0];
  double rootArea = 0.0;
  {
    glm::vec3 lo(std::numeric_limits<float>::infinity()), hi(-lo);
    bool any = false;
    if (r.aMin.x <= r.aMax.x) lo = glm::min(lo, r.aMin), hi = glm::max(hi, r.aMax), any = true;
    if (r.bMin.x <= r.bMax.x) lo = glm::min(lo, r.bMin), hi = glm::max(hi, r.bMax), any = true;
    if (!any) return 0.0;
    rootArea = area(lo, hi);
  }
  double cost = options.traversalCost;
  for (const gpu::GpuBvhNode& n : bvh.nodes) {
    for (int c = 0; c < 2; ++c) {
      glm::vec3 lo = c ? n.bMin : n.aMin, hi = c ? n.bMax : n.aMax;
      uint32_t count = c ? n.bCount : n.aCount;
      double rel = rootArea > 0.0 ? area(lo, hi) / rootArea : 1.0;
      if (!(lo.x <= hi.x)) continue;  // empty
      if (count == 0) cost += rel * options.traversalCost;
      else cost += rel * count * options.intersectionCost;
    }
  }
  return cost;
}

}  // namespace whitted::bvh
