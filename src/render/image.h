// Images in linear float RGB (row 0 = top), their files (PNG 8-bit sRGB, PFM linear float,
// OpenEXR multi-channel float) and error metrics. Every file is written atomically: a temporary
// file in the same directory, flushed, then renamed over the target, so no partial output is
// ever left.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "util/result.h"

namespace whitted {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 3;           // 1 or 3
  std::vector<float> pixels;  // row-major, row 0 = top, `channels` floats per pixel

  Image() = default;
  Image(int w, int h, int c) : width(w), height(h), channels(c), pixels(size_t(w) * h * c, 0.0f) {}
  float* at(int x, int y) { return &pixels[(size_t(y) * width + x) * channels]; }
  const float* at(int x, int y) const { return &pixels[(size_t(y) * width + x) * channels]; }
};

// sRGB transfer function of a linear value in [0,1].
float linearToSrgb(float x);
float srgbToLinear(float x);

Status writePng(const std::string& path, const Image& image);  // clamped, sRGB-encoded
Status writePfm(const std::string& path,
                const Image& image);  // "PF" or "Pf", little endian, bottom row first
// One layer of an EXR file: an image and one channel name per image channel, e.g. {"R", "G",
// "B"} or {"depth.Z"} ("layer.channel" names group channels into layers).
struct ExrLayer {
  const Image* image = nullptr;
  std::vector<std::string> channels;
};
// A single-part scanline EXR (32-bit float channels, ZIP compression) holding every layer;
// all images must have the same size.
Status writeExr(const std::string& path, const std::vector<ExrLayer>& layers);
// A render's layers as every EXR whitted writes holds them (render --exr, the farm's frames):
// the beauty image as R, G, B, the depth as depth.Z and the normal as normal.X/Y/Z.
std::vector<ExrLayer> renderExrLayers(const Image& color, const Image& depth, const Image& normal);
Result<Image> readPfm(const std::string& path);
Result<Image> readPng(const std::string& path);  // decoded to linear

// Writes bytes to `path` atomically (temporary file + rename). The temporary file is removed
// on failure and on SIGINT/SIGTERM (see util/cancel.h).
Status writeFileAtomic(const std::string& path, const std::vector<uint8_t>& bytes);

// Error metrics between two images of equal size and channels.
struct ImageError {
  double rmse = 0;  // linear values
  double psnr = 0;  // dB, peak 1 (inf when identical)
  double maxAbs = 0;
  size_t nonFinite = 0;  // NaN or Inf pixels in either image
};
ImageError compareImages(const Image& a, const Image& b);
// Mean SSIM on the luminance of the tone-mapped (clamped sRGB) images, 8x8 windows.
double ssim(const Image& a, const Image& b);
// The first non-finite pixel, or (-1,-1).
glm::ivec2 findNonFinite(const Image& image);

}  // namespace whitted
