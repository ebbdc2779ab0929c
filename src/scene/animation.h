// Keyframe animation: the samplers of glTF 2.0 ("Animations": STEP, LINEAR with slerp for
// rotations, CUBICSPLINE), shared by the glTF loader and the motion of whitted's JSON format,
// and the animator a loaded scene keeps so that it can be posed at any time without loading
// its file again (materials and textures stay as loaded; geometry, lights and the camera are
// posed).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "scene/scene.h"
#include "util/result.h"

namespace whitted {

enum class Interpolation { Step, Linear, CubicSpline };

// One animated quantity: `comps` floats per key (CUBICSPLINE: three groups of `comps` per
// key, the in-tangent, the value and the out-tangent, as glTF stores them).
struct KeyframeTrack {
  std::vector<float> times;   // seconds, finite and strictly increasing
  std::vector<float> values;  // comps (CUBICSPLINE: 3 * comps) floats per key
  int comps = 3;
  Interpolation interpolation = Interpolation::Linear;
  bool rotation = false;  // unit quaternions (x, y, z, w): slerp for LINEAR, renormalised
};

// "" when the track is well formed, else what is wrong: no keys, times not finite or not
// strictly increasing, a value count that does not match the keys, a non-finite value.
std::string trackProblem(const KeyframeTrack& track);

// The track's value at time t (seconds) into out[0..comps): held at the first key's value
// before it and at the last key's after it. The track must be well formed (trackProblem).
void sampleTrack(const KeyframeTrack& track, double t, float* out);

// Parses "step", "linear", "cubicspline" (any case) or glTF's "STEP", "LINEAR", "CUBICSPLINE".
bool parseInterpolation(const std::string& name, Interpolation& out);

// How a loaded scene poses itself. Scene::animator holds one when the file animates anything.
class SceneAnimator {
 public:
  virtual ~SceneAnimator() = default;
  // Replaces the scene's meshes, spheres, lights, camera and origin by their pose at `time`
  // (seconds); materials and textures are kept. The scene must be the one this animator was
  // loaded with (or a pose of it). Errors name the file.
  virtual Status pose(Scene& scene, double time) const = 0;
  // The keyframes' span: a viewer loops over [start, end]; end is +infinity when the motion
  // is periodic with no last key (a JSON bounce).
  double start = 0.0;
  double end = 0.0;
  std::vector<std::string> names;  // the animations that play, for messages and --stats
};

}  // namespace whitted
