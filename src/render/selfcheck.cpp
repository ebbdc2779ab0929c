#include "render/selfcheck.h"

#include <string>

#include "render/passes.h"
#include "vk/buffer.h"
#include "vk/pipeline.h"

namespace whitted {

Status runSelfcheck(vk::Context& ctx) {
  vk::PipelineDesc d;
  d.shader = "selfcheck";
  d.bindings = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
  auto p = vk::createComputePipeline(ctx, d);
  if (!p) return p.error();
  const uint32_t n = 4096;
  auto buf = vk::createBuffer(ctx, n * 4, 0, vk::MemoryKind::DeviceLocal);
  if (!buf) return buf.error();
  VkDescriptorSet set = p->makeSet(ctx, {&*buf});
  vk::submitAndWait(ctx, [&](VkCommandBuffer cmd) {
    recordDispatch(cmd, *p, set, nullptr, 0, {n / 64, 1, 1});
    vk::computeBarrier(cmd);
  });
  auto values = vk::readback<uint32_t>(ctx, *buf, n);
  for (uint32_t i = 0; i < n; ++i)
    if (values[i] != i * 2 + 1)
      return Error{"selfcheck kernel returned " + std::to_string(values[i]) + " at " + std::to_string(i) +
                   ", expected " + std::to_string(i * 2 + 1)};
  return okStatus();
}

}  // namespace whitted
