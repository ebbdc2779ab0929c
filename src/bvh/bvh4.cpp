// Collapsing the binary tree into the device's four-wide tree (GpuBvh4Node contract in
// shared/gpu_types.h): every four-wide node is a binary node with its interior children
// replaced by their own two children, so each level of the four-wide tree is two levels of
// the binary one and the traversal stack bound of gpu_types.h (kBvh4StackSize) holds.
// Leaves, primitive order and boxes are those of the binary tree.
#include "bvh/bvh.h"

namespace whitted::bvh {

namespace {

gpu::GpuBvh4Child childA(const gpu::GpuBvhNode& n) { return {n.aMin, n.aIndex, n.aMax, n.aCount}; }
gpu::GpuBvh4Child childB(const gpu::GpuBvhNode& n) { return {n.bMin, n.bIndex, n.bMax, n.bCount}; }

uint32_t collapse(const std::vector<gpu::GpuBvhNode>& nodes, uint32_t binary,
                  std::vector<gpu::GpuBvh4Node>& out) {
  const gpu::GpuBvhNode& n = nodes[binary];
  gpu::GpuBvh4Child grand[4];
  int count = 0;
  for (const gpu::GpuBvh4Child& c : {childA(n), childB(n)}) {
    if (c.count == 0) {
      grand[count++] = childA(nodes[c.index]);
      grand[count++] = childB(nodes[c.index]);
    } else {
      grand[count++] = c;
    }
  }
  uint32_t self = static_cast<uint32_t>(out.size());
  out.emplace_back();
  for (int c = 0; c < 4; ++c) {
    gpu::GpuBvh4Child child{glm::vec3(1e18f), 0u, glm::vec3(-1e18f), 1u};  // unused: never entered
    if (c < count) {
      child = grand[c];
      if (child.count == 0) child.index = collapse(nodes, child.index, out);
    }
    out[self].c[c] = child;  // (out may have grown: index again)
  }
  return self;
}

}  // namespace

std::vector<gpu::GpuBvh4Node> collapseToBvh4(const std::vector<gpu::GpuBvhNode>& nodes) {
  std::vector<gpu::GpuBvh4Node> out;
  if (nodes.empty()) return out;
  out.reserve(nodes.size() / 2 + 1);
  collapse(nodes, 0, out);
  return out;
}

}  // namespace whitted::bvh
