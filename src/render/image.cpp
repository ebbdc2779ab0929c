#include "render/image.h"

#include <fcntl.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStdIO.h>
#include <stb_image.h>
#include <stb_image_write.h>

#include "util/cancel.h"
#include "util/fault.h"

namespace whitted {

float linearToSrgb(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

float srgbToLinear(float x) { return x <= 0.04045f ? x / 12.92f : std::pow((x + 0.055f) / 1.055f, 2.4f); }

Status writeFileAtomic(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::string tmp = path + ".tmp" + std::to_string(getpid());
  registerTempFile(tmp);
  int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    unregisterTempFile(tmp);
    return Error{path + ": cannot write: " + std::strerror(errno)};
  }
  size_t done = 0;
  // Test hook (util/fault.h): the disk fills up after half of the file.
  const size_t room = fault::writeNoSpace() ? bytes.size() / 2 : bytes.size();
  while (done < bytes.size()) {
    ssize_t n = -1;
    if (done < room) n = write(fd, bytes.data() + done, room - done);
    else errno = ENOSPC;
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      int e = n < 0 ? errno : ENOSPC;
      close(fd);
      unlink(tmp.c_str());
      unregisterTempFile(tmp);
      return Error{path + ": cannot write: " + std::strerror(e)};
    }
    done += static_cast<size_t>(n);
  }
  if (fsync(fd) != 0 || close(fd) != 0) {
    int e = errno;
    unlink(tmp.c_str());
    unregisterTempFile(tmp);
    return Error{path + ": cannot write: " + std::strerror(e)};
  }
  if (cancelRequested()) {
    unlink(tmp.c_str());
    unregisterTempFile(tmp);
    return Error{path + ": interrupted, nothing written"};
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    int e = errno;
    unlink(tmp.c_str());
    unregisterTempFile(tmp);
    return Error{path + ": cannot rename the temporary file: " + std::strerror(e)};
  }
  unregisterTempFile(tmp);
  return okStatus();
}

Status writePng(const std::string& path, const Image& image) {
  std::vector<uint8_t> rgb(size_t(image.width) * image.height * 3);
  for (size_t i = 0; i < size_t(image.width) * image.height; ++i)
    for (int c = 0; c < 3; ++c) {
      float v = image.pixels[i * image.channels + (image.channels == 1 ? 0 : c)];
      if (!std::isfinite(v)) v = 0.0f;
      rgb[i * 3 + c] = static_cast<uint8_t>(std::lround(linearToSrgb(v) * 255.0f));
    }
  std::vector<uint8_t> bytes;
  auto sink = [](void* ctx, void* data, int size) {
    auto* out = static_cast<std::vector<uint8_t>*>(ctx);
    out->insert(out->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
  };
  if (!stbi_write_png_to_func(sink, &bytes, image.width, image.height, 3, rgb.data(), image.width * 3))
    return Error{path + ": PNG encoding failed"};
  return writeFileAtomic(path, bytes);
}

Status writePfm(const std::string& path, const Image& image) {
  std::string header = std::string(image.channels == 1 ? "Pf" : "PF") + "\n" + std::to_string(image.width) +
                       " " + std::to_string(image.height) + "\n-1.0\n";
  std::vector<uint8_t> bytes(header.begin(), header.end());
  size_t row = size_t(image.width) * image.channels * 4;
  size_t base = bytes.size();
  bytes.resize(base + row * image.height);
  for (int y = 0; y < image.height; ++y)  // PFM: bottom row first
    std::memcpy(&bytes[base + row * size_t(image.height - 1 - y)], image.at(0, y), row);
  return writeFileAtomic(path, bytes);
}

std::vector<ExrLayer> renderExrLayers(const Image& color, const Image& depth, const Image& normal) {
  return {{&color, {"R", "G", "B"}}, {&depth, {"depth.Z"}}, {&normal, {"normal.X", "normal.Y", "normal.Z"}}};
}

Status writeExr(const std::string& path, const std::vector<ExrLayer>& layers) {
  if (layers.empty() || !layers[0].image) return Error{path + ": nothing to write"};
  const int w = layers[0].image->width, h = layers[0].image->height;
  for (const ExrLayer& l : layers)
    if (!l.image || l.image->width != w || l.image->height != h || w <= 0 || h <= 0 ||
        l.channels.size() != size_t(l.image->channels))
      return Error{path + ": EXR layers of different sizes or channel counts"};
  std::string encoded;
  try {
    Imf::Header header(w, h);
    header.compression() = Imf::ZIP_COMPRESSION;
    Imf::FrameBuffer frame;
    for (const ExrLayer& l : layers) {
      // Slices point straight into the interleaved pixels: OpenEXR only reads them.
      char* base = reinterpret_cast<char*>(const_cast<float*>(l.image->pixels.data()));
      const size_t xStride = sizeof(float) * size_t(l.image->channels);
      for (size_t c = 0; c < l.channels.size(); ++c) {
        header.channels().insert(l.channels[c], Imf::Channel(Imf::FLOAT));
        frame.insert(l.channels[c],
                     Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xStride, xStride * size_t(w)));
      }
    }
    Imf::StdOSStream stream;
    {
      // The line-offset table is written when the file object is destroyed.
      Imf::OutputFile file(stream, header);
      file.setFrameBuffer(frame);
      file.writePixels(h);
    }
    encoded = stream.str();
  } catch (const std::exception& e) {
    return Error{path + ": EXR encoding failed: " + e.what()};
  }
  return writeFileAtomic(path, std::vector<uint8_t>(encoded.begin(), encoded.end()));
}

Result<Image> readPfm(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Error{path + ": cannot open"};
  std::string magic;
  int w = 0, h = 0;
  float scale = 0;
  f >> magic >> w >> h >> scale;
  f.get();
  if ((magic != "PF" && magic != "Pf") || w <= 0 || h <= 0 || w > 65536 || h > 65536 || scale >= 0)
    return Error{path + ": not a little-endian PFM file"};
  Image img(w, h, magic == "PF" ? 3 : 1);
  size_t row = size_t(w) * img.channels * 4;
  for (int y = h - 1; y >= 0; --y)
    if (!f.read(reinterpret_cast<char*>(img.at(0, y)), static_cast<std::streamsize>(row)))
      return Error{path + ": truncated PFM file"};
  return img;
}

Result<Image> readPng(const std::string& path) {
  int w, h, n;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 3);
  if (!data) return Error{path + ": " + (stbi_failure_reason() ? stbi_failure_reason() : "cannot read")};
  Image img(w, h, 3);
  for (size_t i = 0; i < size_t(w) * h * 3; ++i) img.pixels[i] = srgbToLinear(data[i] / 255.0f);
  stbi_image_free(data);
  return img;
}

ImageError compareImages(const Image& a, const Image& b) {
  ImageError e;
  if (a.width != b.width || a.height != b.height || a.channels != b.channels) {
    e.rmse = e.maxAbs = INFINITY;
    return e;
  }
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    float x = a.pixels[i], y = b.pixels[i];
    if (!std::isfinite(x) || !std::isfinite(y)) {
      ++e.nonFinite;
      continue;
    }
    double d = double(x) - double(y);
    sum += d * d;
    e.maxAbs = std::max(e.maxAbs, std::fabs(d));
    ++n;
  }
  e.rmse = n ? std::sqrt(sum / double(n)) : 0.0;
  e.psnr = e.rmse > 0 ? 20.0 * std::log10(1.0 / e.rmse) : INFINITY;
  return e;
}

double ssim(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height || a.channels != b.channels) return 0.0;
  auto luma = [](const Image& im, int x, int y) {
    const float* p = im.at(x, y);
    if (im.channels == 1) return double(linearToSrgb(p[0]));
    return 0.2126 * linearToSrgb(p[0]) + 0.7152 * linearToSrgb(p[1]) + 0.0722 * linearToSrgb(p[2]);
  };
  // Wang et al. 2004, constants for a dynamic range of 1.
  const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  double total = 0;
  int windows = 0;
  for (int y0 = 0; y0 + 8 <= a.height; y0 += 4)
    for (int x0 = 0; x0 + 8 <= a.width; x0 += 4) {
      double ma = 0, mb = 0, va = 0, vb = 0, cov = 0;
      for (int y = y0; y < y0 + 8; ++y)
        for (int x = x0; x < x0 + 8; ++x) {
          double p = luma(a, x, y), q = luma(b, x, y);
          ma += p, mb += q, va += p * p, vb += q * q, cov += p * q;
        }
      ma /= 64, mb /= 64;
      va = va / 64 - ma * ma, vb = vb / 64 - mb * mb, cov = cov / 64 - ma * mb;
      total += ((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
      ++windows;
    }
  return windows ? total / windows : 1.0;
}

glm::ivec2 findNonFinite(const Image& image) {
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < image.channels; ++c)
        if (!std::isfinite(image.at(x, y)[c])) return {x, y};
  return {-1, -1};
}

}  // namespace whitted
