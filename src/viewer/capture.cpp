// Images the viewer takes from the device and the screenshot name (capture.h).
#include "viewer/capture.h"

#include <ctime>
#include <vector>

#include "vk/buffer.h"

namespace whitted::viewer {

Image averageOf(vk::Context& ctx, const RenderTarget& t) {
  size_t n = size_t(t.width) * t.height;
  std::vector<glm::vec4> sum = vk::readback<glm::vec4>(ctx, t.accum, n);
  Image img(t.width, t.height, 3);
  for (size_t i = 0; i < n; ++i) {
    float inv = sum[i].w > 0.0f ? 1.0f / sum[i].w : 0.0f;
    for (int c = 0; c < 3; ++c) img.pixels[i * 3 + c] = sum[i][c] * inv;
  }
  return img;
}

Image fromTexels(const uint32_t* texels, int width, int height, bool bgra) {
  Image img(width, height, 3);
  for (size_t i = 0; i < size_t(width) * height; ++i) {
    uint32_t t = texels[i];
    uint32_t c0 = t & 0xffu, c1 = (t >> 8) & 0xffu, c2 = (t >> 16) & 0xffu;
    uint32_t rgb[3] = {bgra ? c2 : c0, c1, bgra ? c0 : c2};
    for (int c = 0; c < 3; ++c) img.pixels[i * 3 + c] = srgbToLinear(float(rgb[c]) / 255.0f);
  }
  return img;
}

std::string screenshotName() {
  std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char buf[64];
  std::strftime(buf, sizeof(buf), "whitted-%Y%m%d-%H%M%S.png", &local);
  return buf;
}

}  // namespace whitted::viewer
