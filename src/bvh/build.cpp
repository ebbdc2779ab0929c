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

// One primitive reference, 32 bytes. With spatial splits a primitive may have several, each
// the whole primitive under a part of its box.
struct Ref {
  glm::vec3 lo;
  uint32_t prim;
  glm::vec3 hi;
  float pad;
  glm::vec3 centroid() const { return 0.5f * (lo + hi); }
};

// A node's two children: their refs are Builder::refs_[lb, le) and [rb, re), their boxes, and
// how they were chosen. An object or median split partitions the node's range in place
// (re == rb's end of the node); a spatial split appends both children's refs at the end of the
// array, and the builder drops them again once both subtrees are built.
struct Split {
  size_t lb = 0, le = 0, rb = 0, re = 0;
  Box left, right;
  bool median = false;
  bool spatial = false;
  size_t leftCount() const { return le - lb; }
  size_t rightCount() const { return re - rb; }
};

constexpr int kMaxBins = 64;

// The bin of a centroid's scaled position x in [0, bins): clamped, and 0 for NaN (a float
// beyond int's range or NaN must not reach the conversion: a fuzzed glTF file's instances
// brought NaN here, and the index went out of the bins).
int binIndex(float x, int bins) {
  if (!(x > 0.0f)) return 0;
  return x >= static_cast<float>(bins - 1) ? bins - 1 : static_cast<int>(x);
}

// ---- Spatial splits (Stich, Friedrich and Dietrich 2009, "Spatial Splits in Bounding Volume
// Hierarchies"): where the two children of the best object split overlap, a plane may instead
// cut the node's space, and a triangle that straddles it goes to both children, each under the
// box of its part on that side. Every part is the whole triangle (the same GpuPrim), so a ray
// gets the same hit from either; only the boxes are tighter.

// A convex polygon: a triangle clipped by at most eight planes has at most 11 vertices.
struct Polygon {
  glm::dvec3 v[12];
  int n = 0;
  bool empty() const { return n == 0; }
};

// The part of `poly` with x[axis] <= pos (keepBelow) or >= pos (Sutherland-Hodgman, in double).
Polygon clipPolygon(const Polygon& poly, int axis, double pos, bool keepBelow) {
  Polygon out;
  for (int i = 0; i < poly.n; ++i) {
    const glm::dvec3 &a = poly.v[i], &b = poly.v[(i + 1) % poly.n];
    double da = keepBelow ? pos - a[axis] : a[axis] - pos, db = keepBelow ? pos - b[axis] : b[axis] - pos;
    if (da >= 0.0 && out.n < 12) out.v[out.n++] = a;
    if (((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0)) && out.n < 12) {
      glm::dvec3 x = a + (b - a) * (da / (da - db));
      x[axis] = pos;
      out.v[out.n++] = x;
    }
  }
  return out;
}

// The triangle of reference r clipped to r's box.
Polygon refPolygon(const gpu::GpuPrim& p, const Ref& r) {
  Polygon poly;
  poly.v[0] = glm::dvec3(p.p0);
  poly.v[1] = glm::dvec3(p.p1);
  poly.v[2] = glm::dvec3(p.p2);
  poly.n = 3;
  // An unsplit reference's box is the triangle's own: nothing to clip.
  glm::vec3 lo, hi;
  primBounds(p, lo, hi);
  if (r.lo == lo && r.hi == hi) return poly;
  for (int a = 0; a < 3 && !poly.empty(); ++a) {
    poly = clipPolygon(poly, a, r.lo[a], false);
    poly = clipPolygon(poly, a, r.hi[a], true);
  }
  return poly;
}

// Box b cut to lo <= x[axis] <= hi.
Box slab(Box b, int axis, float lo, float hi) {
  b.lo[axis] = std::max(b.lo[axis], lo);
  b.hi[axis] = std::min(b.hi[axis], hi);
  return b;
}

// A float box that contains `poly` (rounded outwards, then one float further for the error of
// the clipping arithmetic), within `limit` (which contains it already: the reference's box, or
// its slab on one side of a plane). False when empty.
bool polygonBox(const Polygon& poly, const Box& limit, Box& out) {
  if (poly.empty()) return false;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  for (int i = 0; i < poly.n; ++i) lo = glm::min(lo, poly.v[i]), hi = glm::max(hi, poly.v[i]);
  for (int a = 0; a < 3; ++a) {
    float l = std::nextafter(static_cast<float>(lo[a]), -kInf),
          h = std::nextafter(static_cast<float>(hi[a]), kInf);
    if (static_cast<double>(l) > lo[a]) l = std::nextafter(l, -kInf);
    if (static_cast<double>(h) < hi[a]) h = std::nextafter(h, kInf);
    out.lo[a] = std::max(l, limit.lo[a]);
    out.hi[a] = std::min(h, limit.hi[a]);
  }
  return out.lo.x <= out.hi.x && out.lo.y <= out.hi.y && out.lo.z <= out.hi.z;
}

// The SAH sweep over `bins` bins (Wald 2007): bins [0, k] on the left, (k, bins) on the right,
// cost = area(left) * left count + area(right) * right count. boxOf(k) is bin k's box,
// enter(k) the refs counted on the left from bin k on, leave(k) those counted on the right up
// to bin k (both the bin's count for an object split; a spatial split counts a straddling
// reference where it enters and where it leaves). Returns the k of the cheapest split below
// bestCost (which it lowers), or -1.
template <class BoxOf, class Enter, class Leave>
int sweepBins(int bins, BoxOf boxOf, Enter enter, Leave leave, float& bestCost) {
  float rightArea[kMaxBins];
  uint32_t rightCount[kMaxBins];
  Box acc;
  uint32_t cnt = 0;
  for (int k = bins - 1; k > 0; --k) {
    acc.grow(boxOf(k));
    cnt += leave(k);
    rightArea[k] = acc.area();
    rightCount[k] = cnt;
  }
  acc = Box();
  cnt = 0;
  int best = -1;
  for (int k = 0; k < bins - 1; ++k) {
    acc.grow(boxOf(k));
    cnt += enter(k);
    if (cnt == 0 || rightCount[k + 1] == 0) continue;
    float cost =
        acc.area() * static_cast<float>(cnt) + rightArea[k + 1] * static_cast<float>(rightCount[k + 1]);
    if (cost < bestCost) {
      bestCost = cost;
      best = k;
    }
  }
  return best;
}

class Builder {
 public:
  Builder(const BvhBuildOptions& o, const std::vector<gpu::GpuPrim>& prims, std::vector<Ref> refs,
          BvhStats& stats)
      : opt_(o), prims_(prims), refs_(std::move(refs)), stats_(stats) {
    bins_ = std::clamp(o.bins, 2, kMaxBins);
    leaf_ = static_cast<uint32_t>(std::max(1, o.maxLeafSize));
    maxDepth_ = std::max<uint32_t>(1, o.maxDepth);
    size_t cap = size_t(gpu::kWideFirstMask) + 1;
    double budget = std::max(0.0, static_cast<double>(o.spatialSplitBudget));
    refLimit_ = std::min(cap, static_cast<size_t>(static_cast<double>(refs_.size()) * (1.0 + budget)));
    refLimit_ = std::max(refLimit_, refs_.size());
    Box root = bounds(0, refs_.size());
    rootArea_ = root.area();
  }

  std::vector<gpu::GpuBvhNode> nodes;
  std::vector<Ref> order;  // the refs in leaf order

  void build() {
    uint32_t n = static_cast<uint32_t>(refs_.size());
    refCount_ = n;
    nodes.reserve(n / std::max<uint32_t>(1, leaf_ / 2) + 2);
    order.reserve(refLimit_);
    // Room for the spatial splits' copies along a path (a tree without them needs none: the
    // reserve would copy every reference once more, and touch three times their pages).
    if (refLimit_ > refs_.size()) refs_.reserve(refs_.size() * 3);
    nodes.emplace_back();
    if (n <= leaf_) {
      Box b = bounds(0, n);
      if (n > 0) setLeaf(0, 0, 0, n, b, 1);
      else setEmpty(0, 0);
      setEmpty(0, 1);
      return;
    }
    size_t top = refs_.size();
    Split s = findSplit(0, n, 1);
    setChildren(0, s, 1);
    refs_.resize(top);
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

  Box bounds(size_t begin, size_t end) const {
    Box b;
    for (size_t i = begin; i < end; ++i) b.grow(refs_[i].lo, refs_[i].hi);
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

  // A leaf of refs_[begin, end), copied to `order` (leaves are made depth-first, so `order` is
  // the leaf order).
  void setLeaf(uint32_t node, int which, size_t begin, size_t end, const Box& b, uint32_t depth) {
    uint32_t count = static_cast<uint32_t>(end - begin);
    setSlot(node, which, b.lo, b.hi, static_cast<uint32_t>(order.size()), count);
    order.insert(order.end(), refs_.begin() + static_cast<std::ptrdiff_t>(begin),
                 refs_.begin() + static_cast<std::ptrdiff_t>(end));
    ++stats_.leafCount;
    stats_.depth = std::max(stats_.depth, depth);
    if (stats_.leafSizes.size() <= count) stats_.leafSizes.resize(count + 1, 0);
    ++stats_.leafSizes[count];
  }

  // Children of `node` are the two sides of split s, at depth `depth`.
  void setChildren(uint32_t node, const Split& s, uint32_t depth) {
    setChild(node, 0, s.lb, s.le, s.left, depth);
    setChild(node, 1, s.rb, s.re, s.right, depth);
  }

  void setChild(uint32_t node, int which, size_t begin, size_t end, const Box& box, uint32_t depth) {
    uint32_t n = static_cast<uint32_t>(end - begin);
    if (n <= 1 || depth >= maxDepth_) {
      setLeaf(node, which, begin, end, box, depth);
      return;
    }
    size_t top = refs_.size();  // a spatial split's refs are appended above it
    Split s = findSplit(begin, end, depth + 1);
    bool leaf = false;
    if (n <= leaf_ && !s.median) {
      float area = box.area();
      float leafCost = opt_.intersectionCost * static_cast<float>(n);
      float splitCost = opt_.traversalCost;
      if (area > 0.0f)
        splitCost += opt_.intersectionCost *
                     (s.left.area() * static_cast<float>(s.leftCount()) +
                      s.right.area() * static_cast<float>(s.rightCount())) /
                     area;
      leaf = leafCost <= splitCost;
    } else if (n <= leaf_) {
      leaf = true;  // coincident centroids: splitting by index gains nothing
    }
    if (leaf) {
      refs_.resize(top);
      setLeaf(node, which, begin, end, box, depth);
      return;
    }
    if (s.spatial) {
      refCount_ += s.leftCount() + s.rightCount() - n;
      stats_.spatialSplits += 1;
    }
    uint32_t child = static_cast<uint32_t>(nodes.size());
    nodes.emplace_back();
    setSlot(node, which, box.lo, box.hi, child, 0);
    setChildren(child, s, depth + 1);
    refs_.resize(top);
  }

  // A triangle's reference may be split: spheres and alpha-tested or blended triangles never
  // are (a blended triangle's transmittance is multiplied into a shadow ray once per test).
  bool splittable(const Ref& r) const {
    const gpu::GpuPrim& p = prims_[r.prim];
    return (p.kindMaterial >> 24) != gpu::kPrimSphere && (p.kindMaterial & gpu::kPrimFlagAlpha) == 0u;
  }

  // The best spatial split of refs_[begin, end) over the node box nb: its SAH cost (area times
  // count, as the object split's) and plane; +inf when none.
  struct SpatialChoice {
    float cost = std::numeric_limits<float>::infinity();
    int axis = -1;
    float pos = 0.0f;
  };
  SpatialChoice findSpatial(size_t begin, size_t end, const Box& nb) const {
    SpatialChoice best;
    for (int a = 0; a < 3; ++a) {
      float lo = nb.lo[a], ext = nb.hi[a] - nb.lo[a];
      if (!(ext > 0.0f)) continue;
      // Planes pos[0 .. bins]: bin k is [pos[k], pos[k + 1]).
      float pos[kMaxBins + 1];
      for (int k = 0; k <= bins_; ++k) pos[k] = lo + ext * static_cast<float>(k) / static_cast<float>(bins_);
      pos[bins_] = nb.hi[a];
      auto binOf = [&](float x) {
        int k = std::clamp(static_cast<int>((x - lo) / ext * static_cast<float>(bins_)), 0, bins_ - 1);
        while (k > 0 && x < pos[k]) --k;
        while (k < bins_ - 1 && x >= pos[k + 1]) ++k;
        return k;
      };
      Box box[kMaxBins];
      uint32_t enter[kMaxBins] = {}, leave[kMaxBins] = {};
      for (size_t i = begin; i < end; ++i) {
        const Ref& r = refs_[i];
        int k0, k1;
        if (!splittable(r)) {
          k0 = k1 = binOf(r.centroid()[a]);
        } else {
          k0 = binOf(r.lo[a]);
          k1 = binOf(r.hi[a]);
        }
        ++enter[k0];
        ++leave[k1];
        if (k0 == k1) {
          box[k0].grow(r.lo, r.hi);
          continue;
        }
        Box rb{r.lo, r.hi};
        // The parts bin by bin, each cut from what lies above the previous plane.
        Polygon rest = refPolygon(prims_[r.prim], r);
        for (int k = k0; k <= k1 && !rest.empty(); ++k) {
          Polygon part = k < k1 ? clipPolygon(rest, a, pos[k + 1], true) : rest;
          if (k < k1) rest = clipPolygon(rest, a, pos[k + 1], false);
          Box pb;
          if (polygonBox(part, slab(rb, a, pos[k], pos[k + 1]), pb)) box[k].grow(pb);
        }
      }
      int k = sweepBins(
          bins_, [&](int b) { return box[b]; }, [&](int b) { return enter[b]; },
          [&](int b) { return leave[b]; }, best.cost);
      if (k >= 0) {
        best.axis = a;
        best.pos = pos[k + 1];
      }
    }
    return best;
  }

  // Distributes refs_[begin, end) at the plane x[axis] = pos into `left` and `right`: a
  // splittable ref that crosses it goes to both sides under the boxes of its two parts; the
  // others by their centroid.
  void spatialPartition(size_t begin, size_t end, int axis, float pos, std::vector<Ref>& left,
                        std::vector<Ref>& right) const {
    for (size_t i = begin; i < end; ++i) {
      const Ref& r = refs_[i];
      bool toLeft, toRight;
      if (!splittable(r)) {
        toLeft = r.centroid()[axis] < pos;
        toRight = !toLeft;
      } else {
        toLeft = r.lo[axis] < pos;
        toRight = r.hi[axis] >= pos;
      }
      if (toLeft && toRight) {
        Box rb{r.lo, r.hi}, lb, hb;
        Polygon poly = refPolygon(prims_[r.prim], r);
        constexpr float kInf = std::numeric_limits<float>::infinity();
        bool hasL = polygonBox(clipPolygon(poly, axis, pos, true), slab(rb, axis, -kInf, pos), lb);
        bool hasR = polygonBox(clipPolygon(poly, axis, pos, false), slab(rb, axis, pos, kInf), hb);
        if (!hasL && !hasR) hasL = true, lb = rb;  // never lose a reference
        if (hasL) left.push_back(Ref{lb.lo, r.prim, lb.hi, 0.0f});
        if (hasR) right.push_back(Ref{hb.lo, r.prim, hb.hi, 0.0f});
      } else if (toLeft) {
        left.push_back(r);
      } else {
        right.push_back(r);
      }
    }
  }

  // The best split of refs_[begin, end) whose parts become children at depth childDepth.
  Split findSplit(size_t begin, size_t end, uint32_t childDepth) {
    uint32_t n = static_cast<uint32_t>(end - begin);
    if (n == 2 && leaf_ == 1) {
      // Two references and leaves of one: the split is theirs, in order (half of the nodes of
      // a tree of one-primitive leaves, such as a two-level tree's top level).
      Split s;
      s.lb = begin;
      s.le = s.rb = begin + 1;
      s.re = end;
      s.left.grow(refs_[begin].lo, refs_[begin].hi);
      s.right.grow(refs_[begin + 1].lo, refs_[begin + 1].hi);
      return s;
    }
    Box cb, nb;
    for (size_t i = begin; i < end; ++i) {
      glm::vec3 c = refs_[i].centroid();
      cb.grow(c, c);
      nb.grow(refs_[i].lo, refs_[i].hi);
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
      for (size_t i = begin; i < end; ++i) {
        const Ref& r = refs_[i];
        glm::vec3 c = r.centroid();
        for (int a = 0; a < 3; ++a) {
          if (scale[a] == 0.0f) continue;
          int k = binIndex((c[a] - cb.lo[a]) * scale[a], bins_);
          Bin& b = bins[a][k];
          b.lo = glm::min(b.lo, r.lo);
          b.hi = glm::max(b.hi, r.hi);
          ++b.count;
        }
      }
      for (int a = 0; a < 3; ++a) {
        if (scale[a] == 0.0f) continue;
        auto count = [&](int b) { return bins[a][b].count; };
        int k = sweepBins(
            bins_, [&](int b) { return bins[a][b].box(); }, count, count, bestCost);
        if (k >= 0) {
          bestAxis = a;
          bestBin = k;
        }
      }
    }
    Split s;
    if (bestAxis >= 0) {
      for (int k = 0; k < bins_; ++k) (k <= bestBin ? s.left : s.right).grow(bins[bestAxis][k].box());
      // A spatial split is tried where the object split's children overlap by more than a
      // fraction of the root's area (Stich et al.'s alpha), and while the reference budget lasts.
      Box overlap{glm::max(s.left.lo, s.right.lo), glm::min(s.left.hi, s.right.hi)};
      bool overlapping =
          overlap.lo.x <= overlap.hi.x && overlap.lo.y <= overlap.hi.y && overlap.lo.z <= overlap.hi.z;
      if (overlapping && overlap.area() > kSpatialAlpha * rootArea_ && refCount_ + n <= refLimit_) {
        SpatialChoice sp = findSpatial(begin, end, nb);
        if (sp.axis >= 0 && sp.cost < bestCost) {
          std::vector<Ref> left, right;
          spatialPartition(begin, end, sp.axis, sp.pos, left, right);
          uint32_t big = static_cast<uint32_t>(std::max(left.size(), right.size()));
          if (!left.empty() && !right.empty() && big < n && childDepth + needed(big) <= maxDepth_) {
            Split t;
            t.spatial = true;
            t.lb = refs_.size();
            refs_.insert(refs_.end(), left.begin(), left.end());
            t.le = t.rb = refs_.size();
            refs_.insert(refs_.end(), right.begin(), right.end());
            t.re = refs_.size();
            for (const Ref& r : left) t.left.grow(r.lo, r.hi);
            for (const Ref& r : right) t.right.grow(r.lo, r.hi);
            return t;
          }
        }
      }
      float lo = cb.lo[bestAxis], sc = scale[bestAxis];
      int nb2 = bins_;
      Ref* mid = std::partition(refs_.data() + begin, refs_.data() + end, [&](const Ref& r) {
        float c = 0.5f * (r.lo[bestAxis] + r.hi[bestAxis]);
        return binIndex((c - lo) * sc, nb2) <= bestBin;
      });
      s.lb = begin;
      s.le = s.rb = static_cast<size_t>(mid - refs_.data());
      s.re = end;
      uint32_t big = static_cast<uint32_t>(std::max(s.leftCount(), s.rightCount()));
      if (childDepth + needed(big) <= maxDepth_) return s;
    }
    // Median split: by position along the widest centroid axis, or by index when all the
    // centroids coincide. Halving keeps the depth bound (needed(ceil(n/2)) = needed(n) - 1).
    ++stats_.medianSplits;
    s = Split();
    s.median = true;
    size_t mid = begin + n / 2;
    if (any) {
      int axis = (ext.x >= ext.y && ext.x >= ext.z) ? 0 : (ext.y >= ext.z ? 1 : 2);
      std::nth_element(
          refs_.begin() + static_cast<std::ptrdiff_t>(begin),
          refs_.begin() + static_cast<std::ptrdiff_t>(mid), refs_.begin() + static_cast<std::ptrdiff_t>(end),
          [axis](const Ref& x, const Ref& y) { return x.lo[axis] + x.hi[axis] < y.lo[axis] + y.hi[axis]; });
    }
    s.lb = begin;
    s.le = s.rb = mid;
    s.re = end;
    s.left = bounds(begin, mid);
    s.right = bounds(mid, end);
    return s;
  }

  static constexpr float kSpatialAlpha = 1e-3f;

  const BvhBuildOptions& opt_;
  const std::vector<gpu::GpuPrim>& prims_;
  std::vector<Ref> refs_;
  BvhStats& stats_;
  int bins_ = 16;
  uint32_t leaf_ = 4;
  uint32_t maxDepth_ = 46;
  size_t refLimit_ = 0, refCount_ = 0;
  float rootArea_ = 0.0f;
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
  Builder b(options, prims, std::move(refs), bvh.stats);
  b.build();
  bvh.nodes = std::move(b.nodes);
  bvh.prims.resize(b.order.size());
  for (size_t i = 0; i < b.order.size(); ++i) bvh.prims[i] = prims[b.order[i].prim];
  bvh.stats.references = static_cast<uint32_t>(b.order.size());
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

std::vector<uint32_t> firstReferences(const Bvh& bvh) {
  std::vector<uint32_t> out;
  std::vector<bool> seen;
  for (uint32_t i = 0; i < bvh.prims.size(); ++i) {
    uint32_t o = bvh.prims[i].original;
    if (o >= seen.size()) seen.resize(size_t(o) + 1, false);
    if (seen[o]) continue;
    seen[o] = true;
    out.push_back(i);
  }
  return out;
}

std::vector<gpu::GpuPrim> uniquePrimitives(const Bvh& bvh) {
  std::vector<gpu::GpuPrim> out;
  for (uint32_t i : firstReferences(bvh)) out.push_back(bvh.prims[i]);
  std::sort(out.begin(), out.end(),
            [](const gpu::GpuPrim& a, const gpu::GpuPrim& b) { return a.original < b.original; });
  return out;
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
