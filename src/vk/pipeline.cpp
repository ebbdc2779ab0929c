#include "vk/pipeline.h"

#include <algorithm>

#include "vk/spirv.h"
#include "vk/vk_check.h"

namespace whitted::vk {

uint32_t spirvLocalSizeX(const uint32_t* words, size_t count) {
  constexpr uint32_t kOpExecutionMode = 16, kLocalSize = 17;
  for (size_t i = 5; i < count;) {
    uint32_t wc = words[i] >> 16, op = words[i] & 0xffff;
    if (wc == 0) break;
    if (op == kOpExecutionMode && wc >= 4 && words[i + 2] == kLocalSize) return words[i + 3];
    i += wc;
  }
  return 0;
}

Result<ComputePipeline> createComputePipeline(Context& ctx, const PipelineDesc& desc) {
  const SpirvModule* spirv = findSpirv(desc.shader.c_str());
  if (!spirv) return Error{"no embedded shader named '" + desc.shader + "'"};
  ComputePipeline p;
  p.desc = desc;
  p.localSizeX = spirvLocalSizeX(spirv->words, spirv->wordCount);

  std::vector<VkDescriptorSetLayoutBinding> bindings;
  for (uint32_t i = 0; i < desc.bindings.size(); ++i)
    bindings.push_back({i, desc.bindings[i], 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
  VkDescriptorSetLayoutCreateInfo dl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  dl.bindingCount = static_cast<uint32_t>(bindings.size());
  dl.pBindings = bindings.data();
  VkDescriptorSetLayout setLayout;
  VK_CHECK(vkCreateDescriptorSetLayout(ctx.device, &dl, nullptr, &setLayout));
  p.setLayout = DescriptorSetLayout(ctx.device, setLayout);

  VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, desc.pushConstantBytes};
  VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pl.setLayoutCount = 1;
  pl.pSetLayouts = &setLayout;
  pl.pushConstantRangeCount = desc.pushConstantBytes ? 1 : 0;
  pl.pPushConstantRanges = &range;
  VkPipelineLayout layout;
  VK_CHECK(vkCreatePipelineLayout(ctx.device, &pl, nullptr, &layout));
  p.layout = PipelineLayout(ctx.device, layout);

  VkShaderModuleCreateInfo smi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  smi.codeSize = spirv->wordCount * 4;
  smi.pCode = spirv->words;
  VkShaderModule module;
  VK_CHECK(vkCreateShaderModule(ctx.device, &smi, nullptr, &module));
  ShaderModule moduleOwner(ctx.device, module);

  std::vector<VkSpecializationMapEntry> entries;
  for (uint32_t i = 0; i < desc.specialization.size(); ++i) entries.push_back({i, i * 4, 4});
  VkSpecializationInfo spec{static_cast<uint32_t>(entries.size()), entries.data(),
                            desc.specialization.size() * 4, desc.specialization.data()};
  VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  ci.stage.module = module;
  ci.stage.pName = "main";
  ci.stage.pSpecializationInfo = entries.empty() ? nullptr : &spec;
  ci.layout = layout;
  VkPipeline pipeline;
  VkResult r = vkCreateComputePipelines(ctx.device, ctx.pipelineCache, 1, &ci, nullptr, &pipeline);
  if (r != VK_SUCCESS)
    return Error{"cannot create the compute pipeline '" + desc.shader + "': " + resultName(r)};
  p.pipeline = Pipeline_(ctx.device, pipeline);

  std::vector<VkDescriptorPoolSize> sizes;
  for (VkDescriptorType t : desc.bindings) {
    auto it =
        std::find_if(sizes.begin(), sizes.end(), [t](const VkDescriptorPoolSize& e) { return e.type == t; });
    if (it == sizes.end()) sizes.push_back({t, desc.maxSets});
    else it->descriptorCount += desc.maxSets;
  }
  if (!sizes.empty()) {
    VkDescriptorPoolCreateInfo dp{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    dp.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
    dp.maxSets = desc.maxSets;
    dp.poolSizeCount = static_cast<uint32_t>(sizes.size());
    dp.pPoolSizes = sizes.data();
    VkDescriptorPool pool;
    VK_CHECK(vkCreateDescriptorPool(ctx.device, &dp, nullptr, &pool));
    p.pool = DescriptorPool(ctx.device, pool);
  }
  return p;
}

VkDescriptorSet ComputePipeline::makeSet(Context& ctx, const std::vector<const Buffer*>& buffers) {
  VkDescriptorSetLayout l = setLayout;
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pool;
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &l;
  VkDescriptorSet set;
  VK_CHECK(vkAllocateDescriptorSets(ctx.device, &ai, &set));
  std::vector<VkDescriptorBufferInfo> infos(buffers.size());
  std::vector<VkWriteDescriptorSet> writes(buffers.size());
  std::vector<VkBufferView> views(buffers.size());
  for (uint32_t i = 0; i < buffers.size(); ++i) {
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set;
    writes[i].dstBinding = i;
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = desc.bindings[i];
    if (desc.bindings[i] == VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER) {
      views[i] = buffers[i]->view;  // createTexelView made it (clipped for huge arrays)
      writes[i].pTexelBufferView = &views[i];
      continue;
    }
    // A binding addresses at most max*BufferRange bytes; larger buffers are bound clipped
    // (kernels reach the rest through the buffer's device address).
    VkDeviceSize limit = desc.bindings[i] == VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER
                             ? ctx.properties.limits.maxUniformBufferRange
                             : ctx.properties.limits.maxStorageBufferRange;
    infos[i] = {buffers[i]->buffer, 0, buffers[i]->size > limit ? limit : VK_WHOLE_SIZE};
    writes[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(ctx.device, static_cast<uint32_t>(writes.size()), writes.data(), 0, nullptr);
  return set;
}

void ComputePipeline::bind(VkCommandBuffer cmd, VkDescriptorSet set) const {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout, 0, 1, &set, 0, nullptr);
}

void ComputePipeline::push(VkCommandBuffer cmd, const void* data, uint32_t bytes) const {
  vkCmdPushConstants(cmd, layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, bytes, data);
}

Result<Timestamps> Timestamps::create(Context& ctx, uint32_t count) {
  Timestamps t;
  if (ctx.properties.limits.timestampPeriod <= 0.0f) return t;  // unsupported: valid() false
  VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
  qi.queryCount = count;
  VkQueryPool pool;
  VkResult r = vkCreateQueryPool(ctx.device, &qi, nullptr, &pool);
  if (r != VK_SUCCESS) return Error{std::string("vkCreateQueryPool failed: ") + resultName(r)};
  t.pool_ = QueryPool(ctx.device, pool);
  t.count_ = count;
  return t;
}

void Timestamps::reset(VkCommandBuffer cmd) const {
  if (pool_) vkCmdResetQueryPool(cmd, pool_, 0, count_);
}

void Timestamps::write(VkCommandBuffer cmd, uint32_t index) const {
  if (pool_) vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, pool_, index);
}

double Timestamps::elapsedNs(Context& ctx, uint32_t a, uint32_t b) const {
  if (!pool_) return -1.0;
  uint64_t v[2] = {0, 0};
  uint64_t va = 0, vb = 0;
  if (vkGetQueryPoolResults(ctx.device, pool_, a, 1, sizeof(uint64_t), &va, sizeof(uint64_t),
                            VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) != VK_SUCCESS ||
      vkGetQueryPoolResults(ctx.device, pool_, b, 1, sizeof(uint64_t), &vb, sizeof(uint64_t),
                            VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) != VK_SUCCESS)
    return -1.0;
  (void)v;
  return static_cast<double>(vb - va) * ctx.properties.limits.timestampPeriod;
}

}  // namespace whitted::vk
