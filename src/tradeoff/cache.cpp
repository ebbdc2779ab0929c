// The trade-off study's reference cache (cache.h).
#include "tradeoff/cache.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "tradeoff/sweep.h"
#include "util/cache_dir.h"
#include "vk/spirv.h"

namespace whitted::tradeoff {

namespace {

namespace fs = std::filesystem;

// FNV-1a, 64 bit.
struct Hasher {
  uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <class T>
  void value(const T& v) {
    bytes(&v, sizeof v);
  }
  void str(const std::string& s) {
    value(s.size());
    bytes(s.data(), s.size());
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

}  // namespace

Result<std::string> readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Error{path + ": cannot read"};
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

std::string referenceKey(const std::string& sceneBytes, const Camera& cam, const RenderSettings& s) {
  Hasher k;
  k.str("whitted-tradeoff-reference-v2");
  k.str(sceneBytes);
  for (const glm::vec3& v : {cam.from, cam.at, cam.up}) k.value(v.x), k.value(v.y), k.value(v.z);
  k.value(cam.fovY);
  k.value(s.width), k.value(s.height), k.value(s.spp), k.value(s.maxDepth), k.value(s.minWeight);
  k.value(static_cast<uint32_t>(s.shadows)), k.value(s.lightSamples);
  k.value(static_cast<uint32_t>(s.ambient)), k.value(s.ambientSamples);
  k.value(s.metalSchlick), k.value(s.polishedNl), k.value(s.glassHighlightShadowed), k.value(s.seed);
  // The scene knobs change the scene itself (the file's bytes alone do not say it).
  if (std::string d = describe(s.scene); !d.empty()) k.str(d);
  // The kernel itself: a changed shader must not be compared with an image of the old one.
  if (const vk::SpirvModule* m = vk::findSpirv("render")) k.bytes(m->words, m->wordCount * 4);
  return k.hex();
}

std::string defaultCacheDir() { return cacheDir("tradeoff"); }

Result<CachedImage> cachedRender(Renderer& r, const std::string& cacheDir, const std::string& sceneBytes,
                                 const Camera& cam, const RenderSettings& s, const std::string& what) {
  CachedImage c;
  c.path = cacheDir + "/" + referenceKey(sceneBytes, cam, s) + ".pfm";
  if (fs::exists(c.path)) {
    auto img = readPfm(c.path);
    if (img && img->width == s.width && img->height == s.height && img->channels == 3) {
      c.image = std::move(img.value());
      c.fromCache = true;
      std::fprintf(stderr, "whitted: tradeoff: %s from the cache (%s)\n", what.c_str(), c.path.c_str());
      return c;
    }
  }
  std::fprintf(stderr, "whitted: tradeoff: rendering %s (%s, seed %u) ...\n", what.c_str(),
               describe(s).c_str(), s.seed);
  auto o = r.render(cam, s, false);
  if (!o) return o.error();
  if (o->rays.primary != expectedPrimary(s))
    return Error{what + ": " + std::to_string(o->rays.primary) + " camera rays of " +
                 std::to_string(expectedPrimary(s)) + " were traced: samples were lost on the device"};
  c.image = std::move(o->color);
  c.renderMs = o->gpuMs > 0 ? o->gpuMs : o->wallMs;
  glm::ivec2 bad = findNonFinite(c.image);
  if (bad.x >= 0)
    return Error{what + ": non-finite value at pixel (" + std::to_string(bad.x) + ", " +
                 std::to_string(bad.y) + ")"};
  std::error_code ec;
  fs::create_directories(cacheDir, ec);
  Status st = writePfm(c.path, c.image);
  if (!st)
    std::fprintf(stderr, "whitted: tradeoff: cannot cache %s: %s\n", what.c_str(),
                 st.error().message.c_str());
  std::fprintf(stderr, "whitted: tradeoff: %s took %.0f ms\n", what.c_str(), c.renderMs);
  return c;
}

}  // namespace whitted::tradeoff
