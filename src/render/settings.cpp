#include "render/settings.h"

#include <cctype>
#include <sstream>

#include "scene/animation.h"
#include "util/parse.h"

namespace whitted {

namespace {

using S = RenderSettings;
using K = KnobInfo;
using V = std::string;

KnobRange ints(double lo, double hi) { return {KnobRange::Kind::Integer, lo, hi}; }
KnobRange numbers(double lo, double hi, bool openLo = false, bool openHi = false,
                  const char* text = nullptr) {
  return {KnobRange::Kind::Number, lo, hi, openLo, openHi, text};
}
KnobRange described(const char* text) { return {KnobRange::Kind::Other, 0.0, 0.0, false, false, text}; }

// An integer knob (int, or the seed's uint32_t).
template <class T>
Status setInt(T& dst, const K& k, const V& v) {
  return store(
      dst, parseInteger(k.flag, v, static_cast<long long>(k.range.lo), static_cast<long long>(k.range.hi)));
}

Status setNumber(float& dst, const K& k, const V& v) {
  return store(dst, parseNumber(k.flag, v, k.range.lo, k.range.hi, k.range.openLo, k.range.openHi));
}

// A knob whose choices (k.value) are the values of the enum in order.
template <class E>
Status setChoice(E& dst, const K& k, const V& v) {
  return store(dst, parseChoice(k.flag, v, k.value));
}

// A two-valued knob: the choice of index `yes` sets true.
Status setSwitch(bool& dst, const K& k, const V& v, int yes) {
  auto r = parseChoice(k.flag, v, k.value);
  if (!r) return r.error();
  dst = *r == yes;
  return okStatus();
}

// x,y,z in double: a camera position far from the origin keeps its digits until the scene's
// origin is subtracted (resolveCamera).
Result<glm::dvec3> parseDVec3(const std::string& flag, const std::string& v) {
  glm::dvec3 out;
  std::stringstream ss(v);
  std::string part;
  int i = 0;
  while (std::getline(ss, part, ',')) {
    auto f = i < 3 ? parseNumber(flag, part, -3.0e38, 3.0e38) : Result<double>(Error{});
    if (!f) return Error{flag + ": expected x,y,z, got '" + v + "'"};
    out[i++] = *f;
  }
  if (i != 3) return Error{flag + ": expected x,y,z, got '" + v + "'"};
  return out;
}

Result<glm::vec3> parseVec3(const std::string& flag, const std::string& v) {
  auto d = parseDVec3(flag, v);
  if (!d) return d.error();
  return glm::vec3(*d);
}

Status setVec3(std::optional<glm::vec3>& dst, const K& k, const V& v) {
  auto r = parseVec3(k.flag, v);
  if (!r) return r.error();
  dst = *r;
  return okStatus();
}

// --scene / --camera: digits are an index, anything else a name.
Status setIndexOrName(int& index, std::string& name, const K& k, const V& v) {
  if (v.empty()) return Error{std::string(k.flag) + ": expected an index or a name, got ''"};
  if (v.find_first_not_of("0123456789") == std::string::npos) {
    name.clear();
    return store(index, parseInteger(k.flag, v, 0, 0x7fffffffLL));
  }
  name = v;
  return okStatus();
}

Status setScene(S& s, const K& k, const V& v) {
  s.scene.gltfScene = -1;
  return setIndexOrName(s.scene.gltfScene, s.scene.gltfSceneName, k, v);
}

Status setCamera(S& s, const K& k, const V& v) {
  s.scene.gltfCamera = 0;
  s.scene.cameraChosen = true;
  return setIndexOrName(s.scene.gltfCamera, s.scene.gltfCameraName, k, v);
}

Status setBackground(S& s, const K& k, const V& v) {
  if (v == "sky") {
    s.scene.backgroundSky = true;
    s.scene.background.reset();
    return okStatus();
  }
  auto r = parseVec3(k.flag, v);
  if (!r || r->x < 0.0f || r->y < 0.0f || r->z < 0.0f)
    return Error{std::string(k.flag) + ": expected R,G,B (each >= 0) or sky, got '" + v + "'"};
  s.scene.background = *r;
  s.scene.backgroundSky = false;
  return okStatus();
}

Status setLightRadius(S& s, const K& k, const V& v) {
  float r = 0.0f;
  Status st = setNumber(r, k, v);
  if (st) s.scene.lightRadius = r;
  return st;
}

Status setAnimation(S& s, const K& k, const V& v) {
  s.scene.animation = -1;
  return setIndexOrName(s.scene.animation, s.scene.animationName, k, v);
}

Status setTime(S& s, const K& k, const V& v) {
  return store(s.scene.time, parseNumber(k.flag, v, k.range.lo, k.range.hi));
}

Status setFov(S& s, const K& k, const V& v) {
  float f = 0.0f;
  Status st = setNumber(f, k, v);
  if (st) s.camera.fovY = f;
  return st;
}

}  // namespace

const std::vector<KnobInfo>& knobTable() {
  static const std::vector<KnobInfo> table = {
      {"--width", "W", ints(1, 16384), "the scene's, else 640", "image width in pixels", kKnobRender,
       [](S& s, const K& k, const V& v) { return setInt(s.width, k, v); }},
      {"--height", "H", ints(1, 16384), "the scene's, else 480", "image height in pixels", kKnobRender,
       [](S& s, const K& k, const V& v) { return setInt(s.height, k, v); }},
      {"--spp", "N", ints(1, 4096), "1",
       "samples per pixel: 1 traces one ray through each pixel centre; more: stratified jitter, box filter",
       kKnobRender, [](S& s, const K& k, const V& v) { return setInt(s.spp, k, v); }},
      {"--max-depth", "N", ints(0, 16), "8",
       "ray-tree depth limit (camera ray 0, each reflection or refraction +1)", kKnobRender,
       [](S& s, const K& k, const V& v) { return setInt(s.maxDepth, k, v); }},
      {"--min-weight", "W", numbers(0.0, 1.0), "0.02",
       "prune a child ray whose weight (largest RGB component of its path's product of factors) is below W",
       kKnobRender, [](S& s, const K& k, const V& v) { return setNumber(s.minWeight, k, v); }},
      {"--shadows",
       "hard|soft|area",
       {},
       "soft",
       "shadow term: hard (s in {0,1}), the paper's single-sample soft shadow, or stochastic sampling of the "
       "spherical light (area: the reference)",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return setChoice(s.shadows, k, v); }},
      {"--light-samples", "N", ints(1, 4096), "16", "shadow rays per light for --shadows area", kKnobRender,
       [](S& s, const K& k, const V& v) { return setInt(s.lightSamples, k, v); }},
      {"--ambient",
       "constant|paper|exact|traced",
       {},
       "paper",
       "ambient term: (A+B)/2, the authors' formula, the exact two-hemisphere irradiance, or cosine-weighted "
       "rays with occlusion (traced: the reference)",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return setChoice(s.ambient, k, v); }},
      {"--ambient-samples", "N", ints(1, 4096), "16", "sky rays per hit for --ambient traced", kKnobRender,
       [](S& s, const K& k, const V& v) { return setInt(s.ambientSamples, k, v); }},
      {"--metal",
       "paper|schlick",
       {},
       "paper",
       "metal reflectance: constant ks (paper) or per-channel Schlick (rtrt)",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return setSwitch(s.metalSchlick, k, v, 1); }},
      {"--polished-direct",
       "rtrt|nl",
       {},
       "rtrt",
       "the polished class's direct matte term without n.l (rtrt) or times n.l (whether the paper's had it "
       "is "
       "not known)",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return setSwitch(s.polishedNl, k, v, 1); }},
      {"--glass-highlight",
       "shadowed|unshadowed",
       {},
       "shadowed",
       "the dielectric's Phong highlight shadow-tested, as the paper's equation 1 has it, or not, as rtrt "
       "(cheaper: no shadow rays at glass hits, and highlights seen inside the glass stay)",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return setSwitch(s.glassHighlightShadowed, k, v, 0); }},
      {"--tile", "N", ints(8, 4096), "128",
       "tile edge in pixels: each dispatch covers one tile (watchdog safety)", kKnobRender,
       [](S& s, const K& k, const V& v) { return setInt(s.tileSize, k, v); }},
      {"--loop-budget", "N", ints(64, 1 << 30), "4096",
       "work of one invocation per dispatch, in loop iterations as the kernel counts them, before its sample "
       "is suspended and resumed by the next dispatch; smaller only costs dispatches "
       "(docs/work-per-invocation.md)",
       kKnobRender, [](S& s, const K& k, const V& v) { return setInt(s.loopBudget, k, v); }},
      {"--seed", "N", ints(0, 4294967295.0), "0", "seed of the stochastic estimators", kKnobRender,
       [](S& s, const K& k, const V& v) { return setInt(s.seed, k, v); }},
      {"--specialize",
       "on|off",
       {},
       "on",
       "kernels compiled for the scene's features only (same image)",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return setSwitch(s.specialize, k, v, 0); }},
      {"--primary-pass",
       "off|on|auto",
       {},
       "auto",
       "the megakernel traces a tile's camera rays in a pass of their own and resumes only the hits (same "
       "image; faster where a tile is mostly background, slower where most of it hits); auto: for the tiles "
       "that the scene's upper BVH boxes cover less than a quarter of",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return setChoice(s.primaryPass, k, v); }},
      {"--kernel",
       "mega|wavefront",
       {},
       "mega",
       "the bounded-state-machine megakernel, or the wavefront's generate/trace/shade/advance/resolve "
       "kernels "
       "over ray queues (same model and rays; the viewer always uses the megakernel)",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return setSwitch(s.wavefront, k, v, 1); }},
      {"--instances",
       "off|on|auto|all",
       {},
       "auto",
       "a mesh that glTF nodes or EXT_mesh_gpu_instancing draw several times: stored once under a "
       "two-level BVH (on), or copied into one tree (off: less traversal work, memory per copy); auto: two "
       "levels where the copies would hold more than twice the primitives, or the scene is animated; a "
       "still scene's mesh drawn once joins the world's tree (all: it stays an instance too)",
       kKnobBvh,
       [](S& s, const K& k, const V& v) { return setChoice(s.instances, k, v); }},
      {"--bvh-bins", "N", ints(2, 256), "16", "binned-SAH bins per axis: build time against tree quality",
       kKnobBvh, [](S& s, const K& k, const V& v) { return setInt(s.bvhBins, k, v); }},
      {"--bvh-leaf", "N", ints(1, 64), "4", "largest BVH leaf", kKnobBvh,
       [](S& s, const K& k, const V& v) { return setInt(s.bvhLeafSize, k, v); }},
      {"--bvh-splits", "F", numbers(0.0, 4.0), "the scene's: 1 still, 0 animated",
       "spatial splits: the primitive references they may add, as a fraction of the primitives (0: "
       "none); build time and memory against tree quality",
       kKnobBvh, [](S& s, const K& k, const V& v) { return setNumber(s.bvhSplits, k, v); }},
      {"--bvh-threads", "N", ints(0, 1024), "0",
       "threads of the BVH build, 0 one per core (the tree is the same for any number)", kKnobBvh,
       [](S& s, const K& k, const V& v) { return setInt(s.bvhThreads, k, v); }},
      {"--from",
       "x,y,z",
       {},
       "the scene's",
       "camera position",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return store(s.camera.from, parseDVec3(k.flag, v)); }},
      {"--at",
       "x,y,z",
       {},
       "the scene's",
       "camera target",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return store(s.camera.at, parseDVec3(k.flag, v)); }},
      {"--up",
       "x,y,z",
       {},
       "the scene's",
       "camera up vector",
       kKnobRender,
       [](S& s, const K& k, const V& v) { return setVec3(s.camera.up, k, v); }},
      {"--fov", "DEG", numbers(0.0, 180.0, true, true), "the scene's",
       "vertical field of view in degrees, across the full image height", kKnobRender, setFov},
      {"--scene", "N|NAME", described("index >= 0, or a name"), "the file's default scene",
       "glTF: which scene (digits are an index)", kKnobScene, setScene},
      {"--camera", "N|NAME", described("index >= 0, or a node's or camera's name"), "the first, 0",
       "glTF: which perspective camera (depth-first index; digits are an index)", kKnobScene, setCamera},
      {"--background", "R,G,B|sky", described("each >= 0"), "the file's",
       "colour of rays that miss, or sky: the ambient's sky gradient (any format; glTF files default to sky)",
       kKnobScene, setBackground},
      {"--light-radius", "R", numbers(0.0, 3.0e38, false, false, "R >= 0, finite"), "the file's",
       "radius of every light whose radius is 0 (any format): soft shadows from point lights", kKnobScene,
       setLightRadius},
      {"--time", "SECONDS", numbers(-1.0e9, 1.0e9), "0",
       "pose the scene at this time: glTF animations, skins and morph targets, JSON motion (held before the "
       "first and after the last key)",
       kKnobScene, setTime},
      {"--sphere-radius", "R", numbers(0.0, 3.0e38, true, false, "R > 0, finite"), "the file's radii",
       "PLY point clouds: the sphere radius of vertices without a radius property", kKnobScene,
       [](S& s, const K& k, const V& v) { return setNumber(s.scene.sphereRadius, k, v); }},
      {"--animation", "N|NAME", described("index >= 0, or a name"), "the file's animations, all together",
       "glTF: the one animation that plays (digits are an index)", kKnobScene, setAnimation},
  };
  return table;
}

std::string knobRangeText(const KnobInfo& k) {
  if (k.range.text) return k.range.text;
  if (k.range.kind == KnobRange::Kind::Other) return "";
  return rangeText(k.range.lo, k.range.hi, k.range.kind == KnobRange::Kind::Integer, k.range.openLo,
                   k.range.openHi);
}

Status applyKnob(RenderSettings& s, const std::string& flag, const std::string& v, bool* known) {
  for (const KnobInfo& k : knobTable()) {
    if (flag != k.flag) continue;
    *known = true;
    return k.apply(s, k, v);
  }
  *known = false;
  return Error{"unknown option " + flag};
}

namespace {

void applyLightRadius(Scene& scene, const SceneOverride& o) {
  if (o.lightRadius)
    for (Light& l : scene.lights)
      if (l.radius == 0.0f) l.radius = *o.lightRadius;
}

}  // namespace

Result<Scene> loadSceneFor(const std::string& path, const RenderSettings& s) {
  const SceneOverride& o = s.scene;
  LoadOptions lo;
  lo.gltfScene = o.gltfScene;
  lo.gltfSceneName = o.gltfSceneName;
  lo.gltfCamera = o.gltfCamera;
  lo.gltfCameraName = o.gltfCameraName;
  lo.time = o.time;
  lo.animation = o.animation;
  lo.animationName = o.animationName;
  lo.plySphereRadius = o.sphereRadius;
  lo.instances = s.instances != InstanceMode::Off;
  const bool animationChosen = o.animation >= 0 || !o.animationName.empty();
  if (o.gltfScene >= 0 || !o.gltfSceneName.empty() || o.cameraChosen || animationChosen) {
    size_t dot = path.find_last_of('.');
    std::string ext = dot == std::string::npos ? "" : path.substr(dot);
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".gltf" && ext != ".glb")
      return Error{path + ": " +
                   (o.cameraChosen    ? "--camera"
                    : animationChosen ? "--animation"
                                      : "--scene") +
                   " chooses within a glTF file (.gltf, .glb) only"};
  }
  auto r = loadScene(path, lo);
  if (!r) return r.error();
  Scene scene = std::move(r).value();
  if (o.cameraChosen && !scene.hasCamera)  // the loader refuses other indices and names itself
    return Error{path + ": --camera: the scene has no perspective camera"};
  if (o.backgroundSky) {
    scene.backgroundSky = true;
  } else if (o.background) {
    scene.background = *o.background;
    scene.backgroundSky = false;
  }
  applyLightRadius(scene, o);
  Status st = validateScene(scene);
  if (!st) return st.error();
  return scene;
}

Status poseSceneFor(Scene& scene, double time, const RenderSettings& s) {
  if (!scene.animator) {
    scene.time = time;
    return okStatus();
  }
  Status st = scene.animator->pose(scene, time);
  if (!st) return st;
  applyLightRadius(scene, s.scene);
  return validateScene(scene);
}

std::string describe(const SceneOverride& o) {
  std::ostringstream d;
  auto sep = [&]() -> std::ostringstream& {
    if (d.tellp() > 0) d << ", ";
    return d;
  };
  if (!o.gltfSceneName.empty()) sep() << "scene '" << o.gltfSceneName << "'";
  else if (o.gltfScene >= 0) sep() << "scene " << o.gltfScene;
  if (!o.gltfCameraName.empty()) sep() << "camera '" << o.gltfCameraName << "'";
  else if (o.cameraChosen) sep() << "camera " << o.gltfCamera;
  if (o.backgroundSky) sep() << "background sky";
  else if (o.background)
    sep() << "background " << o.background->x << "," << o.background->y << "," << o.background->z;
  if (o.lightRadius) sep() << "light-radius " << *o.lightRadius;
  if (!o.animationName.empty()) sep() << "animation '" << o.animationName << "'";
  else if (o.animation >= 0) sep() << "animation " << o.animation;
  if (o.time != 0.0) sep() << "time " << o.time;
  return d.str();
}

std::string regionProblem(const RenderSettings& s) {
  if (s.region.z == 0) return "";
  const glm::ivec4 r = s.region;
  if (!(r.x >= 0 && r.y >= 0 && r.x < r.z && r.y < r.w && r.z <= s.width && r.w <= s.height))
    return "--region " + std::to_string(r.x) + "," + std::to_string(r.y) + "," + std::to_string(r.z) + "," +
           std::to_string(r.w) +
           ": must satisfy 0 <= X0 < X1 <= width and 0 <= Y0 < Y1 <= height (the image is " +
           std::to_string(s.width) + "x" + std::to_string(s.height) + ")";
  return "";
}

RenderSettings referenceSettings(RenderSettings s) {
  s.spp = 64;
  s.shadows = ShadowMode::Area;
  s.lightSamples = 256;
  s.ambient = AmbientMode::Traced;
  s.ambientSamples = 256;
  s.maxDepth = 16;
  s.minWeight = 0.0f;
  return s;
}

const char* toString(ShadowMode m) {
  switch (m) {
    case ShadowMode::Hard: return "hard";
    case ShadowMode::Soft: return "soft";
    case ShadowMode::Area: return "area";
  }
  return "?";
}

const char* toString(AmbientMode m) {
  switch (m) {
    case AmbientMode::Constant: return "constant";
    case AmbientMode::Paper: return "paper";
    case AmbientMode::Exact: return "exact";
    case AmbientMode::Traced: return "traced";
  }
  return "?";
}

std::string describe(const RenderSettings& s) {
  std::ostringstream o;
  o << "spp " << s.spp << ", depth " << s.maxDepth << ", min-weight " << s.minWeight << ", shadows "
    << toString(s.shadows);
  if (s.shadows == ShadowMode::Area) o << "x" << s.lightSamples;
  o << ", ambient " << toString(s.ambient);
  if (s.ambient == AmbientMode::Traced) o << "x" << s.ambientSamples;
  return o.str();
}

}  // namespace whitted
