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
  // stickyFeatures false: each pose compiles its own feature mask (the kernels of a fresh
  // render of that pose, bit for bit: the farm's units), at the price of new pipelines when it
  // changes.
  ScenePlayer(vk::Context& ctx, Scene& scene, CompiledScene& compiled, GpuScene& gpu, const RenderSettings& s,
              bool stickyFeatures = true)
      : ctx_(ctx), scene_(scene), compiled_(compiled), gpu_(gpu), settings_(s), sticky_(stickyFeatures) {}

  bool animated() const { return scene_.animator != nullptr; }
  // The span of the keyframes (end is +infinity for periodic motion); 0, 0 without animation.
  double start() const { return animated() ? scene_.animator->start : 0.0; }
  double end() const { return animated() ? scene_.animator->end : 0.0; }
  double time() const { return scene_.time; }

  // Poses the scene at `time`. The device must no longer use the scene's geometry buffers,
  // and a renderer's targets must make their descriptor sets anew (Renderer::releaseTarget).
  // Errors name the file.
  Status poseAt(double time);
  double lastPoseMs() const { return poseMs_; }  // pose, BVH build and upload of the last poseAt

  const Scene& scene() const { return scene_; }

 private:
  vk::Context& ctx_;
  Scene& scene_;
  CompiledScene& compiled_;
  GpuScene& gpu_;
  RenderSettings settings_;
  bool sticky_;
  double poseMs_ = 0.0;
};

}  // namespace whitted
