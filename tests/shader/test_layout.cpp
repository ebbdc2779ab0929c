// The layout of every shared struct agrees between host and device: each field is filled with
// a distinct word on the host, read by name on the device, and must come back in place.
#include <cstring>

#include "harness.h"
#include "shared/gpu_types.h"

namespace {

struct LayoutIn {
  gpu::GpuWideNode node;
  gpu::GpuPrim prim;
  gpu::GpuMaterial material;
  gpu::GpuLight light;
  gpu::GpuTexture texture;
  gpu::GpuTriShading shading;
};
constexpr size_t kInWords = sizeof(LayoutIn) / 4;
constexpr size_t kFrameWords = sizeof(gpu::GpuFrame) / 4;
constexpr size_t kOutWords = 164;
static_assert(kInWords + kFrameWords == kOutWords);

struct LayoutOut {
  uint32_t w[kOutWords];
};

using SharedLayout = whitted::test::GpuTest;

TEST_F(SharedLayout, EveryFieldRoundTripsThroughTheDevice) {
  std::vector<LayoutIn> in(4);
  auto* words = reinterpret_cast<uint32_t*>(in.data());
  for (size_t i = 0; i < in.size() * kInWords; ++i) words[i] = 0x1000u + static_cast<uint32_t>(i);
  gpu::GpuFrame frame;
  auto* fw = reinterpret_cast<uint32_t*>(&frame);
  for (size_t i = 0; i < kFrameWords; ++i) fw[i] = 0x9000u + static_cast<uint32_t>(i);
  auto frameBuf = whitted::test::uploadForTest(std::vector<gpu::GpuFrame>{frame});
  whitted::test::HarnessPush push;
  push.extra[0] = frameBuf.address;
  auto out = whitted::test::runShader<LayoutIn, LayoutOut>("test_layout", in, push);
  for (size_t k = 0; k < in.size(); ++k) {
    for (size_t i = 0; i < kInWords; ++i)
      ASSERT_EQ(out[k].w[i], words[k * kInWords + i]) << "struct word " << i << " of input " << k;
    for (size_t i = 0; i < kFrameWords; ++i)
      ASSERT_EQ(out[k].w[kInWords + i], fw[i]) << "GpuFrame word " << i;
  }
}

}  // namespace
