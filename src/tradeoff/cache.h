// The trade-off study's reference cache: images rendered with the knobs at their accurate end
// take minutes, so they are kept as HDR PFM files named by a hash of what made them (the scene
// file's bytes, the camera, the settings and the render kernel's SPIR-V). A cached image of
// the wrong size is rendered again.
#pragma once

#include <string>

#include "render/image.h"
#include "render/renderer.h"
#include "render/settings.h"
#include "util/result.h"

namespace whitted::tradeoff {

// The bytes of a file (the scene's, for the key).
Result<std::string> readBytes(const std::string& path);

// The cache key (16 hex digits, FNV-1a 64; not cryptographic: a collision only serves a stale
// image).
std::string referenceKey(const std::string& sceneBytes, const Camera& cam, const RenderSettings& s);

// $WHITTED_CACHE/tradeoff, else $XDG_CACHE_HOME/whitted/tradeoff, else
// ~/.cache/whitted/tradeoff, else .whitted-cache/tradeoff.
std::string defaultCacheDir();

struct CachedImage {
  Image image;
  bool fromCache = false;
  double renderMs = -1;  // when rendered now
  std::string path;
};

// The image of `s`, from the cache when there, else rendered and stored; `what` names it in
// the progress lines and errors. A render that lost samples or has a non-finite pixel fails.
Result<CachedImage> cachedRender(Renderer& r, const std::string& cacheDir, const std::string& sceneBytes,
                                 const Camera& cam, const RenderSettings& s, const std::string& what);

}  // namespace whitted::tradeoff
