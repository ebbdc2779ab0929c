// RenderSettings: every quality knob of whitted in one place, with its default, its range and
// one line on what it trades. The same settings drive `render`, `view`, `bench` and `tradeoff`.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene.h"
#include "util/result.h"

namespace whitted {

enum class ShadowMode : uint32_t { Hard = 0, Soft = 1, Area = 2 };
enum class AmbientMode : uint32_t { Constant = 0, Paper = 1, Exact = 2, Traced = 3 };
// The megakernel's primary pass (render.comp, kPrimaryPass) per tile: never, always, or where
// the scene's upper BVH boxes cover little of the tile (render/coverage.h).
enum class PrimaryPass : uint32_t { Off = 0, On = 1, Auto = 2 };
// Instances (glTF nodes drawing one mesh, EXT_mesh_gpu_instancing): a two-level tree, flattened
// world-space copies in one tree, or whichever the scene's figures favour (compileGeometry).
// All: two levels with every drawing an instance, even of a mesh drawn once in a still scene
// (which On and Auto copy into the world's tree): what entering instances costs.
enum class InstanceMode : uint32_t { Off = 0, On = 1, Auto = 2, All = 3 };

// --from and --at are world coordinates in double, as the loaders read a file's: they are
// rounded to float only relative to the scene's origin (resolveCamera).
struct CameraOverride {
  std::optional<glm::dvec3> from, at;
  std::optional<glm::vec3> up;
  std::optional<float> fovY;
  bool operator==(const CameraOverride&) const = default;
};

// Scene knobs: which glTF scene and camera to load, the background of rays that miss and a
// radius for point lights; applied when the scene is loaded (loadSceneFor).
struct SceneOverride {
  int gltfScene = -1;                   // --scene N (-1: the file's default scene)
  std::string gltfSceneName;            // --scene NAME
  int gltfCamera = 0;                   // --camera N (perspective camera nodes, depth-first)
  std::string gltfCameraName;           // --camera NAME (node or camera name)
  bool cameraChosen = false;            // --camera given (a file without cameras is then an error)
  std::optional<glm::vec3> background;  // --background R,G,B
  bool backgroundSky = false;           // --background sky
  std::optional<float> lightRadius;     // --light-radius R (lights of radius 0)
  double time = 0.0;                    // --time SECONDS: the pose of the scene's animations
  int animation = -1;                   // --animation N (-1: every animation plays)
  float sphereRadius = 0.0f;            // --sphere-radius R: PLY point clouds without radii
  std::string animationName;            // --animation NAME
  bool operator==(const SceneOverride&) const = default;
};

struct RenderSettings {
  int width = 0;            // 0: the scene file's size, else 640
  int height = 0;           // 0: the scene file's size, else 480
  int spp = 1;              // samples per pixel: 1 = pixel centre, more = stratified jitter
  int maxDepth = 8;         // ray-tree depth: camera ray 0, each bounce +1
  float minWeight = 0.02f;  // prune a child ray whose weight falls below this
  ShadowMode shadows = ShadowMode::Soft;
  int lightSamples = 16;  // shadow rays per light for --shadows area
  AmbientMode ambient = AmbientMode::Paper;
  int ambientSamples = 16;             // sky rays per hit for --ambient traced
  bool metalSchlick = false;           // metal: per-channel Schlick (rtrt) instead of constant ks
  bool polishedNl = false;             // polished: the direct matte term times n.l (else rtrt's, without)
  bool glassHighlightShadowed = true;  // dielectric highlight shadow-tested (paper) or not (rtrt)
  int tileSize = 128;                  // tile edge in pixels: bounds the length of one dispatch
  // Work one megakernel invocation does in one dispatch before its sample is suspended and
  // resumed by the next dispatch, in the kernel's own count of loop iterations (traversal
  // steps and primitive tests of the largest lane, light loops). lavapipe ends every loop of an
  // invocation after 65535 iterations of all its loops, which its count of inner loops makes
  // about 4x what the kernel counts: on scenes/deep_glass.json a budget of 16384 was still cut
  // (24 invocations) and 8192 never. 4096 leaves a factor 4 to spare; smaller values only cost
  // resume dispatches (2048 rendered that scene as fast as 8192).
  int loopBudget = 4096;
  uint32_t seed = 0;       // seed of the stochastic estimators
  bool specialize = true;  // compile only what the scene uses (false: everything)
  // Camera rays first (render.comp, kPrimaryPass): misses finish there, hits are shaded by the
  // resume dispatches. Same image; the megakernel's tiles only (not the viewer's pixel lists).
  // It pays where a tile is mostly background (a masked pass of the shading per subgroup
  // saved) and costs where most of it hits (records, a second dispatch): Auto takes it for the
  // tiles that the scene's upper BVH boxes cover little of (Renderer::primaryTiles,
  // docs/bench/optimizations.md).
  PrimaryPass primaryPass = PrimaryPass::Auto;
  int bvhBins = 16;     // binned SAH: bins per axis
  int bvhThreads = 0;   // threads of the build (0: one per core)
  int bvhLeafSize = 4;  // binned SAH: largest leaf
  // Spatial splits: reference budget (bvh::BvhBuildOptions::spatialSplitBudget); -1: the
  // scene's, 1 for a still scene and 0 for an animated one (rebuilt every frame: on a skinned
  // 10,000-triangle mesh the build takes 50 ms with splits, 6 ms without).
  float bvhSplits = -1.0f;
  bool wavefront = false;  // wavefront kernels (trace/shade queues) instead of the megakernel
  // A pose may refit the moved world's tree (bvh::BvhBuildOptions::refitWorld); not a flag:
  // ScenePlayer clears it where each pose must equal a fresh render bit for bit (farm units).
  bool refitWorld = true;
  InstanceMode instances = InstanceMode::Auto;  // --instances: two levels, or one tree of copies
  // render --region X0,Y0,X1,Y1: only that rectangle [X0, X1) x [Y0, Y1) of the width x height
  // image, with the whole image's camera and per-pixel random streams (tiles of a farm compose
  // into the whole render bit for bit). X1 == 0: the whole image.
  glm::ivec4 region{0};
  CameraOverride camera;
  SceneOverride scene;
  bool operator==(const RenderSettings&) const = default;
};

// The knob table (settings.cpp knobTable()) is the one place that states each knob's flag,
// values, range, default and help text: the command line registers its options from it
// (src/app/cli.cpp), --help and the README's knob list are printed from it, and applyKnob parses
// with it.

// Where a knob takes effect, so that each command accepts the knobs that apply to it.
enum KnobUse : unsigned { kKnobScene = 1, kKnobBvh = 2, kKnobRender = 4, kKnobAll = 7 };

// The interval of a numeric knob; `text` describes values that an interval does not.
struct KnobRange {
  enum class Kind { Other, Integer, Number };
  Kind kind = Kind::Other;
  double lo = 0.0, hi = 0.0;
  bool openLo = false, openHi = false;
  const char* text = nullptr;
};

struct KnobInfo;
using KnobApply = Status (*)(RenderSettings& s, const KnobInfo& k, const std::string& value);

// One knob of the command line: "--flag VALUE".
struct KnobInfo {
  const char* flag;
  const char* value;  // what the value looks like; "a|b|c": exactly one of these words
  KnobRange range;
  const char* defaultText;  // as --help shows it; "the ..." describes a default that is no value
  const char* help;         // what it trades
  unsigned use;             // KnobUse bits
  KnobApply apply;          // parses the value into the settings, or an error naming the flag
};
const std::vector<KnobInfo>& knobTable();
// The accepted values for --help: "1-4096", "(0, 180)", the range's text, or "" when `value`
// lists the choices.
std::string knobRangeText(const KnobInfo& k);

// Applies "--flag value" to settings. Returns an error naming the flag for an unknown flag, a
// malformed value or a value out of range; `known` says whether the flag is a knob at all.
Status applyKnob(RenderSettings& s, const std::string& flag, const std::string& value, bool* known);

// Loads `path` (loadScene) with the scene knobs of `s`: --scene and --camera choose (glTF files
// only, else an error), --background and --light-radius then change the loaded scene (any
// format). Errors name the file, as loadScene's.
Result<Scene> loadSceneFor(const std::string& path, const RenderSettings& s);
// Poses a scene loaded by loadSceneFor at `time` (its animator; a scene without one only
// records the time), with the scene knobs of `s` applied again. Errors name the file.
Status poseSceneFor(Scene& scene, double time, const RenderSettings& s);
// The scene knobs that differ from the defaults, e.g. "scene 1, background sky"; "" for none.
std::string describe(const SceneOverride& o);

// The rectangle (x0, y0, x1, y1) a render of `s` makes: s.region, or the whole s.width x
// s.height image.
inline glm::ivec4 imageRegion(const RenderSettings& s) {
  return s.region.z > 0 ? s.region : glm::ivec4(0, 0, s.width, s.height);
}
// "" when s.region fits the image (x0 < x1 <= width, y0 < y1 <= height), else what is wrong.
std::string regionProblem(const RenderSettings& s);

// The accurate end of every knob: the reference renders of the speed/accuracy sweep.
RenderSettings referenceSettings(RenderSettings base);

const char* toString(ShadowMode m);
const char* toString(AmbientMode m);
// A short description of the settings, e.g. for titles and logs.
std::string describe(const RenderSettings& s);

}  // namespace whitted
