#include "render/scene_player.h"

#include <algorithm>
#include <chrono>

namespace whitted {

namespace {
double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Status ScenePlayer::poseAt(double time) {
  Status st = prepare(time);
  return st ? commit() : st;
}

Status ScenePlayer::prepare(double time) {
  auto t0 = std::chrono::steady_clock::now();
  // A second prepare before the commit: the upload covers what both changed.
  size_t pendingNodes = prepared_ ? compiled_.bvh.changedNodes : 0;
  bool pendingPrims = prepared_ && compiled_.bvh.changedPrims;
  if (!prepared_) {
    features_ = compiled_.features;
    released_ = compiled_.hostTreeReleased;  // (compileGeometry makes the tree anew)
  }
  prepared_ = true;
  Status st = poseSceneFor(scene_, time, settings_);
  if (st) st = compileGeometry(compiled_, scene_, settings_);
  if (!st) return st;
  compiled_.bvh.changedNodes = std::max(compiled_.bvh.changedNodes, pendingNodes);
  compiled_.bvh.changedPrims = compiled_.bvh.changedPrims || pendingPrims;
  if (sticky_) compiled_.features |= features_;
  prepareMs_ = msSince(t0);
  return okStatus();
}

Status ScenePlayer::commit() {
  if (!prepared_) return okStatus();
  auto t0 = std::chrono::steady_clock::now();
  prepared_ = false;
  Status st = uploadGeometry(ctx_, gpu_, compiled_);
  if (!st) return Error{scene_.source + ": " + st.error().message};
  if (released_) releaseHostTree(compiled_);
  poseMs_ = prepareMs_ + msSince(t0);
  return okStatus();
}

}  // namespace whitted
