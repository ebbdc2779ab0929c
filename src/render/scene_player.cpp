#include "render/scene_player.h"

#include <chrono>

namespace whitted {

Status ScenePlayer::poseAt(double time) {
  auto t0 = std::chrono::steady_clock::now();
  uint32_t features = compiled_.features;
  const bool released = compiled_.hostTreeReleased;  // (compileGeometry makes the tree anew)
  Status st = poseSceneFor(scene_, time, settings_);
  if (st) st = compileGeometry(compiled_, scene_, settings_);
  if (!st) return st;
  if (sticky_) compiled_.features |= features;
  st = uploadGeometry(ctx_, gpu_, compiled_);
  if (!st) return Error{scene_.source + ": " + st.error().message};
  if (released) releaseHostTree(compiled_);
  poseMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return okStatus();
}

}  // namespace whitted
