#include "util/cache_dir.h"

#include <cstdlib>

namespace whitted {

std::string cacheDir(const std::string& room) {
  if (const char* d = std::getenv("WHITTED_CACHE"); d && *d) return std::string(d) + "/" + room;
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return std::string(d) + "/whitted/" + room;
  if (const char* d = std::getenv("HOME"); d && *d) return std::string(d) + "/.cache/whitted/" + room;
  return ".whitted-cache/" + room;
}

}  // namespace whitted
