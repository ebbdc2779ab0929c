// Where whitted keeps what it measured or rendered once and reuses: one folder per room.
#pragma once

#include <string>

namespace whitted {

// $WHITTED_CACHE/ROOM, else $XDG_CACHE_HOME/whitted/ROOM, else ~/.cache/whitted/ROOM, else
// .whitted-cache/ROOM.
std::string cacheDir(const std::string& room);

}  // namespace whitted
