// Binned SAH BVH build (Wald 2007, "On fast Construction of SAH-based Bounding Volume
// Hierarchies", section 3: centroid binning, linear-time sweep) over all three axes, flattened
// depth-first into the two-box nodes of gpu_types.h (Aila and Laine 2009 node layout; the
// leaf-order primitive array as in madmann91/bvh and tinybvh). See bvh.h for the contract.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "bvh/bvh.h"
#include "ref/geometry.h"
#include "util/memory.h"
#include "util/progress.h"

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
// the whole primitive under a part of its box. `split` says whether they may cut it
// (splittablePrim), so that no primitive is looked at to know.
struct Ref {
  glm::vec3 lo;
  uint32_t prim;
  glm::vec3 hi;
  uint32_t split;
  glm::vec3 centroid() const { return 0.5f * (lo + hi); }
};
static_assert(sizeof(Ref) == 32 && offsetof(Ref, hi) == 16, "refLanes reads lo and hi as 16 bytes each");

// A node's two children: their refs are base[lb, le) and rightRefs()[rb, re), their boxes,
// and how they were chosen. An object or median split partitions the node's range in place
// (base is the node's array, and the right side's too); a spatial split, which may send a
// reference to both sides, puts the left child's refs in `storage` and the right's in
// `rightStorage` (each as the partition wrote it: no copy of both), freed once both subtrees
// are built.
struct Split {
  size_t lb = 0, le = 0, rb = 0, re = 0;
  Ref* base = nullptr;
  Ref* rightBase = nullptr;  // nullptr: base
  std::vector<Ref> storage, rightStorage;
  Ref* rightRefs() const { return rightBase ? rightBase : base; }
  Box left, right;
  // The children's centroid bounds, where the split found them on the way (an object split's
  // partition): a child then skips the pass over its refs that would find them again.
  Box leftCentroids, rightCentroids;
  bool centroids = false;
  bool median = false;
  bool spatial = false;
  size_t leftCount() const { return le - lb; }
  size_t rightCount() const { return re - rb; }
};

// What every builder of one tree shares: the options, the primitives (primAt(i) is primitive
// i, which spatial splits clip), and the threads still free to take a subtree
// (BvhBuildOptions::threads).
struct BuildContext {
  const BvhBuildOptions& opt;
  const std::function<gpu::GpuPrim(size_t)>& primAt;
  int bins = 16;
  uint32_t leaf = 4;
  uint32_t maxDepth = 46;
  float rootArea = 0.0f;
  std::atomic<int> freeThreads{0};
  bool takeThread() {
    int f = freeThreads.load();
    while (f > 0)
      if (freeThreads.compare_exchange_weak(f, f - 1)) return true;
    return false;
  }
};

// Nodes with at least this many references give their second child to a builder of its own
// (a task), on another thread where one is free. Which nodes do depends on their size alone, so
// the tree is the same for any number of threads (BvhBuildOptions::threads).
constexpr size_t kTaskRefs = size_t(1) << 14;

constexpr int kMaxBins = 64;

// Whether spatial splits may cut a primitive: spheres and alpha-tested or blended triangles
// stay whole.
bool splittablePrim(const gpu::GpuPrim& p) {
  return !isSpherePrim(p) && (p.kindMaterial & gpu::kPrimFlagAlpha) == 0u;
}
constexpr float kInf = std::numeric_limits<float>::infinity();

// Four float lanes (GCC and Clang vector extensions: SSE on x86, NEON on Arm). A Ref's lo or hi
// with the word after it is one: its fourth lane is padding, never read.
using F4 = float __attribute__((vector_size(16)));
using I4 = int32_t __attribute__((vector_size(16)));
F4 splat(float x) { return F4{x, x, x, x}; }
F4 lanes(const glm::vec3& v) { return F4{v.x, v.y, v.z, 0.0f}; }
// A ref's lo (which 0) or hi (1) in one 16-byte load, the word after it (prim, split) masked to 0
// (a primitive index read as a float is a denormal, slow to add).
F4 refLanes(const void* ref, int which) {
  I4 bits;
  std::memcpy(&bits, static_cast<const char*>(ref) + 16 * which, sizeof bits);
  bits &= I4{-1, -1, -1, 0};
  F4 f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}
// glm::min and glm::max lane by lane (the first operand kept where the second is NaN).
F4 lanesMin(F4 a, F4 b) { return b < a ? b : a; }
F4 lanesMax(F4 a, F4 b) { return a < b ? b : a; }
glm::vec3 vec3Of(F4 f) { return {f[0], f[1], f[2]}; }

// The bin of a ref's centroid on each axis: ((lo + hi) / 2 - centroid lo) * scale, clamped to
// [0, bins - 1], and 0 for NaN (a float beyond int's range or NaN must not reach the
// conversion: a fuzzed glTF file's instances brought NaN here, and the index went out of the
// bins).
struct CentroidBins {
  F4 lo, scale, top;
  I4 of(F4 refLo, F4 refHi) const {
    F4 x = ((refLo + refHi) * 0.5f - lo) * scale;
    x = x > 0.0f ? x : splat(0.0f);
    x = x >= top ? top : x;
    return __builtin_convertvector(x, I4);
  }
};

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

// Builds a tree, or a subtree of a task, depth-first into its own arrays. `spare`: the
// references that spatial splits may still add in it.
class Builder {
 public:
  Builder(BuildContext& ctx, Ref* refs, size_t spare)
      : ctx_(ctx),
        opt_(ctx.opt),
        primAt_(ctx.primAt),
        refs_(refs),
        bins_(ctx.bins),
        leaf_(ctx.leaf),
        maxDepth_(ctx.maxDepth),
        spare_(spare),
        rootArea_(ctx.rootArea) {}

  // The builder's output is its own nodes and leaf order (the primitives of its leaves' refs)
  // with its tasks' outputs spliced in where they were appended (emit() writes it out once).
  // Indices in them count the whole output: the nodes and leaf entries of the tasks before.
  std::vector<gpu::GpuBvhNode> nodes;
  std::vector<uint32_t> order;
  struct Splice {
    size_t node = 0, order = 0;  // before own node `node` and own leaf entry `order`
    std::unique_ptr<Builder> task;
  };
  std::vector<Splice> splices;
  BvhStats stats;  // leafCount, depth, leafSizes, medianSplits, spatialSplits
  size_t outputNodes() const { return nodes.size() + nodeShift_; }
  size_t outputOrder() const { return order.size() + orderShift_; }

  // Writes the output to the ends of `out` and `outOrder`; a task's placeholder node 0 is left
  // out (its one slot is in the parent). Each task is freed once written, so that the output
  // and what is left to write of it hold the tree about once (twice, for a moment, had been
  // 40 bytes a sphere more at a large cloud's peak).
  void emit(std::vector<gpu::GpuBvhNode>& out, std::vector<uint32_t>& outOrder, bool task) {
    size_t freed = 0;
    emit(out, outOrder, task, freed);
  }
  // (freed: the bytes of the tasks freed since the allocator last gave pages back: glibc keeps
  // those of blocks below its mmap threshold, and the output grows meanwhile.)
  void emit(std::vector<gpu::GpuBvhNode>& out, std::vector<uint32_t>& outOrder, bool task, size_t& freed) {
    uint32_t nodeBase = static_cast<uint32_t>(out.size()) - (task ? 1u : 0u);
    uint32_t orderBase = static_cast<uint32_t>(outOrder.size());
    size_t nextNode = task ? 1 : 0, nextOrder = 0;
    auto own = [&](size_t nodeEnd, size_t orderEnd) {
      for (; nextNode < nodeEnd; ++nextNode) {
        gpu::GpuBvhNode n = nodes[nextNode];
        n.aIndex += n.aCount ? orderBase : nodeBase;
        n.bIndex += n.bCount ? orderBase : nodeBase;
        out.push_back(n);
      }
      outOrder.insert(outOrder.end(), order.begin() + static_cast<std::ptrdiff_t>(nextOrder),
                      order.begin() + static_cast<std::ptrdiff_t>(orderEnd));
      nextOrder = orderEnd;
    };
    for (Splice& sp : splices) {
      own(sp.node, sp.order);
      sp.task->emit(out, outOrder, true, freed);
      freed += sp.task->nodes.capacity() * sizeof(gpu::GpuBvhNode) + sp.task->order.capacity() * 4;
      sp.task.reset();
      if (freed >= kTrimBytes) returnFreedMemory(), freed = 0;
    }
    own(nodes.size(), order.size());
  }

  static constexpr size_t kTrimBytes = size_t(128) << 20;

  // The whole tree over refs_[0, n).
  void build(size_t n, const Box& box, const Box& centroids) {
    reserveHuge(nodes, n / std::max<uint32_t>(1, leaf_ / 2) + 2);
    reserveHuge(order, n);
    nodes.emplace_back();
    if (n <= leaf_) {
      Box b = bounds(0, n);
      if (n > 0) setLeaf(0, 0, 0, n, b, 1);
      else setEmpty(0, 0);
      setEmpty(0, 1);
      return;
    }
    Split s = findSplit(0, n, 1, box, &centroids);
    setChildren(0, s, 1);
    reportPlaced();
  }

  // A task's subtree: refs_[0, n) under `box` at `depth`, made slot 0 of a placeholder node 0
  // (append() moves it into the parent's arrays).
  void buildSubtree(size_t n, const Box& box, const Box* centroids, uint32_t depth) {
    reserveHuge(nodes, n / std::max<uint32_t>(1, leaf_ / 2) + 2);
    reserveHuge(order, n);
    nodes.emplace_back();
    setChild(0, 0, 0, n, box, centroids, depth);
    reportPlaced();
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

  Box centroidBounds(size_t begin, size_t end) const {
    F4 lo = splat(kInf), hi = splat(-kInf);
    for (size_t i = begin; i < end; ++i) {
      F4 c = (refLanes(&refs_[i], 0) + refLanes(&refs_[i], 1)) * 0.5f;
      lo = lanesMin(lo, c);
      hi = lanesMax(hi, c);
    }
    return {vec3Of(lo), vec3Of(hi)};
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
    setSlot(node, which, b.lo, b.hi, static_cast<uint32_t>(outputOrder()), count);
    for (size_t i = begin; i < end; ++i) order.push_back(refs_[i].prim);
    placed_ += count;
    if (placed_ >= kProgressRefs) progress::advance(placed_), placed_ = 0;
    ++stats.leafCount;
    stats.depth = std::max(stats.depth, depth);
    if (stats.leafSizes.size() <= count) stats.leafSizes.resize(count + 1, 0);
    ++stats.leafSizes[count];
  }

  // Children of `node` are the two sides of split s, at depth `depth`.
  // A large node's second child is a task (kTaskRefs) with its share of the spatial splits'
  // references, built on a free thread while this one builds the first, or after it; its
  // arrays are then appended, so the layout is the depth-first one of a single builder.
  void setChildren(uint32_t node, Split& s, uint32_t depth) {
    Ref* saved = refs_;
    refs_ = s.base;
    size_t total = s.leftCount() + s.rightCount();
    if (total < kTaskRefs) {
      setChild(node, 0, s.lb, s.le, s.left, s.centroids ? &s.leftCentroids : nullptr, depth);
      refs_ = s.rightRefs();
      setChild(node, 1, s.rb, s.re, s.right, s.centroids ? &s.rightCentroids : nullptr, depth);
      refs_ = saved;
      return;
    }
    size_t share = static_cast<size_t>(uint64_t(spare_) * s.rightCount() / total);
    spare_ -= share;
    auto right = std::make_unique<Builder>(ctx_, s.rightRefs() + s.rb, share);
    std::exception_ptr failed;
    auto work = [&] {
      try {
        right->buildSubtree(s.rightCount(), s.right, s.centroids ? &s.rightCentroids : nullptr, depth);
      } catch (...) {
        failed = std::current_exception();
      }
    };
    std::thread thread;
    if (ctx_.takeThread()) {
      try {
        thread = std::thread(work);
      } catch (const std::system_error&) {
        ++ctx_.freeThreads;
      }
    }
    auto join = [&] {
      if (!thread.joinable()) return;
      thread.join();
      ++ctx_.freeThreads;
    };
    try {
      setChild(node, 0, s.lb, s.le, s.left, s.centroids ? &s.leftCentroids : nullptr, depth);
    } catch (...) {
      join();
      throw;
    }
    if (thread.joinable()) join();
    else work();
    if (failed) std::rethrow_exception(failed);
    append(std::move(right), node, 1);
    refs_ = saved;
  }

  // Puts a task's subtree in slot `which` of `node`, and its output after this builder's so
  // far, where a single builder would have made it.
  void append(std::unique_ptr<Builder> task, uint32_t node, int which) {
    // The task's output index k (its placeholder is 0) is this output's k + base.
    uint32_t nodeBase = static_cast<uint32_t>(outputNodes()) - 1,
             orderBase = static_cast<uint32_t>(outputOrder());
    const gpu::GpuBvhNode& root = task->nodes[0];
    setSlot(node, which, root.aMin, root.aMax, root.aIndex + (root.aCount ? orderBase : nodeBase),
            root.aCount);
    nodeShift_ += task->outputNodes() - 1;
    orderShift_ += task->outputOrder();
    const BvhStats& t = task->stats;
    stats.leafCount += t.leafCount;
    stats.depth = std::max(stats.depth, t.depth);
    if (stats.leafSizes.size() < t.leafSizes.size()) stats.leafSizes.resize(t.leafSizes.size(), 0);
    for (size_t k = 0; k < t.leafSizes.size(); ++k) stats.leafSizes[k] += t.leafSizes[k];
    stats.medianSplits += t.medianSplits;
    stats.spatialSplits += t.spatialSplits;
    splices.push_back({nodes.size(), order.size(), std::move(task)});
  }

  // Child `which` of `node`: refs_[begin, end) under `box`, their centroids under *centroids
  // where known (else findSplit finds them).
  void setChild(uint32_t node, int which, size_t begin, size_t end, const Box& box, const Box* centroids,
                uint32_t depth) {
    uint32_t n = static_cast<uint32_t>(end - begin);
    if (n <= 1 || depth >= maxDepth_) {
      setLeaf(node, which, begin, end, box, depth);
      return;
    }
    Split s = findSplit(begin, end, depth + 1, box, centroids);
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
      setLeaf(node, which, begin, end, box, depth);
      return;
    }
    if (s.spatial) {
      spare_ -= s.leftCount() + s.rightCount() - n;
      stats.spatialSplits += 1;
    }
    uint32_t child = static_cast<uint32_t>(nodes.size());
    nodes.emplace_back();
    setSlot(node, which, box.lo, box.hi, static_cast<uint32_t>(child + nodeShift_), 0);
    setChildren(child, s, depth + 1);
  }

  // A triangle's reference may be split: spheres and alpha-tested or blended triangles never
  // are (a blended triangle's transmittance is multiplied into a shadow ray once per test).
  static bool splittable(const Ref& r) { return r.split != 0u; }

  // The best spatial split of refs_[begin, end) over the node box nb: its SAH cost (area times
  // count, as the object split's) and plane; +inf when none.
  struct SpatialChoice {
    float cost = std::numeric_limits<float>::infinity();
    int axis = -1;
    float pos = 0.0f;
  };
  SpatialChoice findSpatial(size_t begin, size_t end, const Box& nb) const {
    // Each axis's planes and bins. The refs are passed over once for the three axes, so that a
    // straddling ref's triangle is made (primAt) and clipped to its box once, not once an axis
    // (a made triangle's fetch was a fifth of a soup's build); each axis's bins grow in the
    // refs' order as before, so the choice is the same.
    struct Axis {
      float lo = 0.0f, ext = 0.0f;
      float pos[kMaxBins + 1];  // planes pos[0 .. bins]: bin k is [pos[k], pos[k + 1])
      Box box[kMaxBins];
      uint32_t enter[kMaxBins] = {}, leave[kMaxBins] = {};
    } axes[3];
    bool used[3] = {false, false, false};
    for (int a = 0; a < 3; ++a) {
      Axis& x = axes[a];
      x.lo = nb.lo[a], x.ext = nb.hi[a] - nb.lo[a];
      if (!(x.ext > 0.0f)) continue;
      used[a] = true;
      for (int k = 0; k <= bins_; ++k)
        x.pos[k] = x.lo + x.ext * static_cast<float>(k) / static_cast<float>(bins_);
      x.pos[bins_] = nb.hi[a];
    }
    auto binOf = [&](const Axis& x, float v) {
      int k = std::clamp(static_cast<int>((v - x.lo) / x.ext * static_cast<float>(bins_)), 0, bins_ - 1);
      while (k > 0 && v < x.pos[k]) --k;
      while (k < bins_ - 1 && v >= x.pos[k + 1]) ++k;
      return k;
    };
    for (size_t i = begin; i < end; ++i) {
      const Ref& r = refs_[i];
      Polygon poly;
      bool clipped = false;
      for (int a = 0; a < 3; ++a) {
        if (!used[a]) continue;
        Axis& x = axes[a];
        int k0, k1;
        if (!splittable(r)) {
          k0 = k1 = binOf(x, r.centroid()[a]);
        } else {
          k0 = binOf(x, r.lo[a]);
          k1 = binOf(x, r.hi[a]);
        }
        ++x.enter[k0];
        ++x.leave[k1];
        if (k0 == k1) {
          x.box[k0].grow(r.lo, r.hi);
          continue;
        }
        if (!clipped) poly = refPolygon(primAt_(r.prim), r), clipped = true;
        Box rb{r.lo, r.hi};
        // The parts bin by bin, each cut from what lies above the previous plane.
        Polygon rest = poly;
        for (int k = k0; k <= k1 && !rest.empty(); ++k) {
          Polygon part = k < k1 ? clipPolygon(rest, a, x.pos[k + 1], true) : rest;
          if (k < k1) rest = clipPolygon(rest, a, x.pos[k + 1], false);
          Box pb;
          if (polygonBox(part, slab(rb, a, x.pos[k], x.pos[k + 1]), pb)) x.box[k].grow(pb);
        }
      }
    }
    SpatialChoice best;
    for (int a = 0; a < 3; ++a) {
      if (!used[a]) continue;
      const Axis& x = axes[a];
      int k = sweepBins(
          bins_, [&](int b) { return x.box[b]; }, [&](int b) { return x.enter[b]; },
          [&](int b) { return x.leave[b]; }, best.cost);
      if (k >= 0) {
        best.axis = a;
        best.pos = x.pos[k + 1];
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
        Polygon poly = refPolygon(primAt_(r.prim), r);
        bool hasL = polygonBox(clipPolygon(poly, axis, pos, true), slab(rb, axis, -kInf, pos), lb);
        bool hasR = polygonBox(clipPolygon(poly, axis, pos, false), slab(rb, axis, pos, kInf), hb);
        if (!hasL && !hasR) hasL = true, lb = rb;  // never lose a reference
        if (hasL) left.push_back(Ref{lb.lo, r.prim, lb.hi, r.split});
        if (hasR) right.push_back(Ref{hb.lo, r.prim, hb.hi, r.split});
      } else if (toLeft) {
        left.push_back(r);
      } else {
        right.push_back(r);
      }
    }
  }

  // The best split of refs_[begin, end) whose parts become children at depth childDepth.
  // The split of refs_[begin, end), whose boxes' union is `box`, and whose centroids' bounds are
  // *centroids where known (nullptr: a pass over the refs finds them).
  Split findSplit(size_t begin, size_t end, uint32_t childDepth, const Box& box, const Box* centroids) {
    uint32_t n = static_cast<uint32_t>(end - begin);
    if (n == 2 && leaf_ == 1) {
      // Two references and leaves of one: the split is theirs, in order (half of the nodes of
      // a tree of one-primitive leaves, such as a two-level tree's top level).
      Split s;
      s.base = refs_;
      s.lb = begin;
      s.le = s.rb = begin + 1;
      s.re = end;
      s.left.grow(refs_[begin].lo, refs_[begin].hi);
      s.right.grow(refs_[begin + 1].lo, refs_[begin + 1].hi);
      return s;
    }
    // The centroids' bounds, four lanes at a time (the fourth is padding), unless known.
    Box cb = centroids ? *centroids : centroidBounds(begin, end);
    const Box& nb = box;
    glm::vec3 ext = cb.hi - cb.lo;
    // Fewer bins for a small node: its fixed cost (the bins' set-up and sweeps) is most of a
    // large tree's build, and a node of n refs has at most n - 1 distinct splits.
    const int binCount = std::min(bins_, std::max(2, static_cast<int>(n) + 1));
    // Trivial members: only the bins in use are initialised (this runs once per node).
    struct Bin {
      F4 lo, hi;
      uint32_t count;
      Box box() const { return count ? Box{vec3Of(lo), vec3Of(hi)} : Box(); }
    };
    // Two sets of bins, even refs in one and odd in the other, merged after: consecutive refs
    // of a partitioned range often fall in the same bin, and one set made each update wait for
    // the store of the one before (the merge is exact, so the tree is the same).
    Bin bins[3][kMaxBins], odd[3][kMaxBins];
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < binCount; ++k) {
        bins[a][k].lo = odd[a][k].lo = splat(kInf);
        bins[a][k].hi = odd[a][k].hi = splat(-kInf);
        bins[a][k].count = odd[a][k].count = 0;
      }
    glm::vec3 scale(0.0f);
    for (int a = 0; a < 3; ++a)
      scale[a] = ext[a] > 0.0f ? static_cast<float>(binCount) * (1.0f - 1e-6f) / ext[a] : 0.0f;
    bool any = ext.x > 0.0f || ext.y > 0.0f || ext.z > 0.0f;
    float bestCost = std::numeric_limits<float>::infinity();
    int bestAxis = -1, bestBin = 0;
    const CentroidBins binning{lanes(cb.lo), lanes(scale), splat(static_cast<float>(binCount - 1))};
    if (any) {
      bool use[3] = {scale.x != 0.0f, scale.y != 0.0f, scale.z != 0.0f};
      auto add = [&](Bin(&set)[3][kMaxBins], const Ref& r) {
        F4 lo = refLanes(&r, 0), hi = refLanes(&r, 1);
        I4 k = binning.of(lo, hi);
        for (int a = 0; a < 3; ++a) {
          if (!use[a]) continue;
          Bin& b = set[a][k[a]];
          b.lo = lanesMin(b.lo, lo);
          b.hi = lanesMax(b.hi, hi);
          ++b.count;
        }
      };
      size_t i = begin;
      for (; i + 1 < end; i += 2) {
        add(bins, refs_[i]);
        add(odd, refs_[i + 1]);
      }
      if (i < end) add(bins, refs_[i]);
      for (int a = 0; a < 3; ++a)
        for (int k = 0; k < binCount; ++k) {
          bins[a][k].lo = lanesMin(bins[a][k].lo, odd[a][k].lo);
          bins[a][k].hi = lanesMax(bins[a][k].hi, odd[a][k].hi);
          bins[a][k].count += odd[a][k].count;
        }
      for (int a = 0; a < 3; ++a) {
        if (scale[a] == 0.0f) continue;
        auto count = [&](int b) { return bins[a][b].count; };
        int k = sweepBins(
            binCount, [&](int b) { return bins[a][b].box(); }, count, count, bestCost);
        if (k >= 0) {
          bestAxis = a;
          bestBin = k;
        }
      }
    }
    Split s;
    if (bestAxis >= 0) {
      for (int k = 0; k < binCount; ++k) (k <= bestBin ? s.left : s.right).grow(bins[bestAxis][k].box());
      // A spatial split is tried where the object split's children overlap by more than a
      // fraction of the root's area (Stich et al.'s alpha), and while the reference budget lasts.
      Box overlap{glm::max(s.left.lo, s.right.lo), glm::min(s.left.hi, s.right.hi)};
      bool overlapping =
          overlap.lo.x <= overlap.hi.x && overlap.lo.y <= overlap.hi.y && overlap.lo.z <= overlap.hi.z;
      if (overlapping && overlap.area() > kSpatialAlpha * rootArea_ && n <= spare_) {
        SpatialChoice sp = findSpatial(begin, end, nb);
        if (sp.axis >= 0 && sp.cost < bestCost) {
          // Each side gets at most every ref: reserved so, neither grows by copying itself.
          Split t;
          t.storage.reserve(n);
          t.rightStorage.reserve(n);
          spatialPartition(begin, end, sp.axis, sp.pos, t.storage, t.rightStorage);
          const std::vector<Ref>&left = t.storage, &right = t.rightStorage;
          uint32_t big = static_cast<uint32_t>(std::max(left.size(), right.size()));
          if (!left.empty() && !right.empty() && big < n && childDepth + needed(big) <= maxDepth_) {
            t.spatial = true;
            t.le = left.size();
            t.re = right.size();
            t.base = t.storage.data();
            t.rightBase = t.rightStorage.data();
            for (const Ref& r : left) t.left.grow(r.lo, r.hi);
            for (const Ref& r : right) t.right.grow(r.lo, r.hi);
            // The node's own refs are read no more (its range is its alone; the children read
            // the copies): their pages go back while the subtree is built.
            releaseDeadPages(refs_ + begin, n * sizeof(Ref));
            return t;
          }
        }
      }
      // The same bins as above, computed the same way: each ref goes to the side whose box
      // was grown by it. The sides' centroid bounds are grown on the way (std::partition
      // applies the predicate once to each ref).
      F4 cl[2] = {splat(kInf), splat(kInf)}, ch[2] = {splat(-kInf), splat(-kInf)};
      Ref* mid = std::partition(refs_ + begin, refs_ + end, [&](const Ref& r) {
        F4 lo = refLanes(&r, 0), hi = refLanes(&r, 1), c = (lo + hi) * 0.5f;
        bool left = binning.of(lo, hi)[bestAxis] <= bestBin;
        cl[left] = lanesMin(cl[left], c);
        ch[left] = lanesMax(ch[left], c);
        return left;
      });
      s.leftCentroids = {vec3Of(cl[1]), vec3Of(ch[1])};
      s.rightCentroids = {vec3Of(cl[0]), vec3Of(ch[0])};
      s.centroids = true;
      s.base = refs_;
      s.lb = begin;
      s.le = s.rb = static_cast<size_t>(mid - refs_);
      s.re = end;
      uint32_t big = static_cast<uint32_t>(std::max(s.leftCount(), s.rightCount()));
      if (childDepth + needed(big) <= maxDepth_) return s;
    }
    // Median split: by position along the widest centroid axis, or by index when all the
    // centroids coincide. Halving keeps the depth bound (needed(ceil(n/2)) = needed(n) - 1).
    ++stats.medianSplits;
    s = Split();
    s.base = refs_;
    s.median = true;
    size_t mid = begin + n / 2;
    if (any) {
      int axis = (ext.x >= ext.y && ext.x >= ext.z) ? 0 : (ext.y >= ext.z ? 1 : 2);
      std::nth_element(refs_ + begin, refs_ + mid, refs_ + end, [axis](const Ref& x, const Ref& y) {
        return x.lo[axis] + x.hi[axis] < y.lo[axis] + y.hi[axis];
      });
    }
    s.lb = begin;
    s.le = s.rb = mid;
    s.re = end;
    s.left = bounds(begin, mid);
    s.right = bounds(mid, end);
    return s;
  }

  static constexpr float kSpatialAlpha = 1e-3f;

  BuildContext& ctx_;
  const BvhBuildOptions& opt_;
  const std::function<gpu::GpuPrim(size_t)>& primAt_;
  Ref* refs_;  // the array the ranges of the node being built index
  int bins_;
  uint32_t leaf_;
  uint32_t maxDepth_;
  size_t spare_;
  float rootArea_;
  size_t nodeShift_ = 0, orderShift_ = 0;  // the tasks' nodes and leaf entries in the output
  // References placed in leaves since the last report (util/progress.h), reported per
  // kProgressRefs and when the builder's tree is done.
  static constexpr uint64_t kProgressRefs = 65536;
  uint64_t placed_ = 0;
  void reportPlaced() {
    if (placed_) progress::advance(placed_);
    placed_ = 0;
  }
};

}  // namespace

void primBounds(const gpu::GpuPrim& p, glm::vec3& lo, glm::vec3& hi) {
  if (isSpherePrim(p)) {
    glm::vec3 r(std::fabs(p.p1.x));
    lo = p.p0 - r;
    hi = p.p0 + r;
  } else {
    lo = glm::min(p.p0, glm::min(p.p1, p.p2));
    hi = glm::max(p.p0, glm::max(p.p1, p.p2));
  }
}

namespace {

// buildBvh over n primitives, primitive i being primAt(i) (a GpuPrim by value) and `prims` the
// array they are read from, which the gather frees; or, with `prims` empty, made by primAt
// where the build needs them: for the refs, the spatial splits' clipping and the gather.
template <class PrimAt>
Bvh buildFrom(size_t n, PrimAt primAt, std::vector<gpu::GpuPrim>& prims, const BvhBuildOptions& options) {
  auto start = std::chrono::steady_clock::now();
  Bvh bvh;
  // Progress: the leaves' references, then the leaf order and the four-wide nodes (half as much
  // each: they take about a third of a large build).
  progress::begin(progress::Step::Build, 2 * uint64_t(n));
  int threads = options.threads > 0 ? options.threads : hardwareThreads();
  std::vector<Ref> refs;
  reserveHuge(refs, n);
  refs.resize(n);
  // The refs, the root's box and its centroids' bounds, chunk by chunk (unions are exact in any
  // order).
  constexpr size_t kChunk = size_t(1) << 16;
  std::vector<Box> chunkBoxes((n + kChunk - 1) / kChunk), chunkCentroids(chunkBoxes.size());
  std::vector<uint8_t> chunkSplittable(chunkBoxes.size(), 0);
  parallelChunks(chunkBoxes.size(), threads, 4, [&](size_t c0, size_t c1) {
    for (size_t c = c0; c < c1; ++c)
      for (size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
        const gpu::GpuPrim p = primAt(i);
        primBounds(p, refs[i].lo, refs[i].hi);
        refs[i].prim = static_cast<uint32_t>(i);
        refs[i].split = splittablePrim(p) ? 1u : 0u;
        chunkBoxes[c].grow(refs[i].lo, refs[i].hi);
        glm::vec3 centroid = (refs[i].lo + refs[i].hi) * 0.5f;
        chunkCentroids[c].grow(centroid, centroid);
        chunkSplittable[c] |= static_cast<uint8_t>(refs[i].split);
      }
  });
  Box root, rootCentroids;
  bool splittable = false;
  for (size_t c = 0; c < chunkBoxes.size(); ++c)
    root.grow(chunkBoxes[c]), rootCentroids.grow(chunkCentroids[c]), splittable |= chunkSplittable[c] != 0;
  const std::function<gpu::GpuPrim(size_t)> at = primAt;
  BuildContext ctx{options, at};
  ctx.bins = std::clamp(options.bins, 2, kMaxBins);
  ctx.leaf = static_cast<uint32_t>(std::max(1, options.maxLeafSize));
  ctx.maxDepth = std::max<uint32_t>(1, options.maxDepth);
  ctx.rootArea = root.area();
  ctx.freeThreads = threads - 1;
  // The references spatial splits may add: none where no primitive can be split (spheres,
  // alpha-tested triangles), and none past what the nodes address.
  size_t spare = 0;
  if (splittable) {
    double budget = std::max(0.0, static_cast<double>(options.spatialSplitBudget));
    size_t cap = size_t(gpu::kWideFirstMask) + 1;
    size_t limit = std::min(cap, static_cast<size_t>(static_cast<double>(n) * (1.0 + budget)));
    spare = limit > n ? limit - n : 0;
  }
  std::vector<uint32_t> order;
  {
    Builder b(ctx, refs.data(), spare);
    b.build(n, root, rootCentroids);
    std::vector<Ref>().swap(refs);
    reserveHuge(bvh.nodes, b.outputNodes());
    reserveHuge(order, b.outputOrder());
    b.emit(bvh.nodes, order, false);
    bvh.stats = std::move(b.stats);  // the tree's statistics, its tasks' added in
  }
  returnFreedMemory();  // the builder's tasks, freed as they were written out
  // The four-wide tree, the SAH cost and where the leaves end come from the binary nodes alone,
  // before the gather, so that a caller that keeps no binary tree (keepBinaryNodes) has it
  // freed before the primitives are gathered: 36 bytes a sphere less at a large cloud's peak.
  bvh.stats.nodeCount = static_cast<uint32_t>(bvh.nodes.size());
  bvh.wide = collapseWide(bvh.nodes, &bvh.stats.wideDepth);
  bvh.stats.wideNodeCount = static_cast<uint32_t>(bvh.wide.size());
  bvh.stats.sahCost = sahCost(bvh, options);
  std::vector<uint8_t> ends(order.size(), 0);  // each leaf's last primitive says so (gpu_types.h)
  for (const gpu::GpuBvhNode& nd : bvh.nodes) {
    if (nd.aCount > 0 && nd.aMin.x <= nd.aMax.x) ends[nd.aIndex + nd.aCount - 1] = 1;
    if (nd.bCount > 0 && nd.bMin.x <= nd.bMax.x) ends[nd.bIndex + nd.bCount - 1] = 1;
  }
  if (!options.keepBinaryNodes) std::vector<gpu::GpuBvhNode>().swap(bvh.nodes);
  progress::advance(n / 2);
  // The primitives in leaf order, gathered into a new array on every core (sequential writes;
  // permuting them in place, one cycle after another, took 1.5 s of a 10M-sphere build). The
  // refs are freed by now: the new array adds less than they took.
  {
    std::vector<gpu::GpuPrim> leafOrder;
    reserveHuge(leafOrder, order.size());
    leafOrder.resize(order.size());
    parallelChunks(order.size(), threads, size_t(1) << 16, [&](size_t b0, size_t b1) {
      for (size_t i = b0; i < b1; ++i) {
        leafOrder[i] = primAt(order[i]);
        leafOrder[i].kindMaterial =
            (leafOrder[i].kindMaterial & ~gpu::kPrimFlagLast) | (ends[i] ? gpu::kPrimFlagLast : 0u);
      }
    });
    std::vector<gpu::GpuPrim>().swap(prims);
    bvh.prims = std::move(leafOrder);
  }
  std::vector<uint32_t>().swap(order);
  bvh.stats.references = static_cast<uint32_t>(bvh.prims.size());
  progress::advance(n - n / 2);
  bvh.stats.nodeBytes = bvh.wide.size() * sizeof(gpu::GpuWideNode);
  bvh.stats.primBytes = bvh.prims.size() * sizeof(gpu::GpuPrim);
  bvh.stats.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return bvh;
}

}  // namespace

Bvh buildBvh(std::vector<gpu::GpuPrim> prims, const BvhBuildOptions& options) {
  const size_t n = prims.size();
  return buildFrom(
      n, [&prims](size_t i) { return prims[i]; }, prims, options);
}

Bvh buildBvhMaking(size_t n, const std::function<gpu::GpuPrim(size_t)>& primAt,
                   const BvhBuildOptions& options) {
  std::vector<gpu::GpuPrim> none;
  return buildFrom(n, primAt, none, options);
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
  for (uint32_t i : firstReferences(bvh)) {
    out.push_back(bvh.prims[i]);
    out.back().kindMaterial &= ~gpu::kPrimFlagLast;  // the scene's primitive, not the leaf's end
  }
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
