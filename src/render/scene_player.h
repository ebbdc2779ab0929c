// ScenePlayer: a scene that moves (scene/animation.h) kept in step on the host and the device.
// Posing it at a time poses the CPU scene, compiles again what moves (compileGeometry: BVH,
// lights, media) and uploads those arrays (uploadGeometry), keeping the materials, textures
// and the renderer's pipelines: the feature mask only grows, so a pose that needs less reuses
// the kernels compiled before it. `render --time-range` and the viewer's playback use it.
#pragma once

#include "render/gpu_scene.h"
#include "render/settings.h"
#include "scene/animation.h"
#include "vk/context.h"

namespace whitted {

class ScenePlayer {
 public:
  // stickyFeatures false: each pose compiles its own feature mask and builds its own tree (the
  // kernels and BVH of a fresh render of that pose, bit for bit: the farm's units), at the
  // price of new pipelines when the mask changes and of a build where a refit would do.
  ScenePlayer(vk::Context& ctx, Scene& scene, CompiledScene& compiled, GpuScene& gpu, const RenderSettings& s,
              bool stickyFeatures = true)
      : ctx_(ctx), scene_(scene), compiled_(compiled), gpu_(gpu), settings_(s), sticky_(stickyFeatures) {
    settings_.refitWorld = sticky_;  // (a fresh render's tree for each pose: rebuilt, never refitted)
  }

  bool animated() const { return scene_.animator != nullptr; }
  // The span of the keyframes (end is +infinity for periodic motion); 0, 0 without animation.
  double start() const { return animated() ? scene_.animator->start : 0.0; }
  double end() const { return animated() ? scene_.animator->end : 0.0; }
  double time() const { return scene_.time; }

  // Poses the scene at `time`. The device must no longer use the scene's geometry buffers,
  // and a renderer's targets must make their descriptor sets anew (Renderer::releaseTarget).
  // Errors name the file. poseAt is prepare then commit.
  Status poseAt(double time);
  // The host's half of a pose: the scene posed, its BVH built or refitted, its lights and media
  // compiled. The device may still be rendering from the geometry buffers meanwhile (it reads
  // their device copies, not the host's arrays), so the viewer runs it while the frame before
  // renders; until commit, the host's compiled scene is ahead of the device's.
  Status prepare(double time);
  // The device's half: uploads what the prepared pose changed (the same conditions as poseAt).
  Status commit();
  bool prepared() const { return prepared_; }
  double lastPoseMs() const { return poseMs_; }        // pose, BVH build and upload of the last pose
  double lastPrepareMs() const { return prepareMs_; }  // its host half

  const Scene& scene() const { return scene_; }

 private:
  vk::Context& ctx_;
  Scene& scene_;
  CompiledScene& compiled_;
  GpuScene& gpu_;
  RenderSettings settings_;
  bool sticky_;
  bool prepared_ = false;
  bool released_ = false;  // the host tree had been released before the prepared pose
  uint32_t features_ = 0;  // the feature mask before it
  double poseMs_ = 0.0;
  double prepareMs_ = 0.0;
};

}  // namespace whitted
