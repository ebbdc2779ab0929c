#include "render/settings.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace whitted {

const std::vector<KnobInfo>& knobTable() {
  static const std::vector<KnobInfo> table = {
      {"--width", "W", "image width in pixels, 1-16384 (default: the scene's, else 640)"},
      {"--height", "H", "image height in pixels, 1-16384 (default: the scene's, else 480)"},
      {"--spp", "N", "samples per pixel, 1-4096 (1: pixel centre; more: stratified jitter, box filter)"},
      {"--max-depth", "N", "ray-tree depth limit, 0-16 (default 8)"},
      {"--min-weight", "W", "prune child rays whose weight is below W, 0-1 (default 0.02)"},
      {"--shadows", "hard|soft|area",
       "shadow term: hard, single-sample soft (default), or sampled area light"},
      {"--light-samples", "N", "shadow rays per light with --shadows area, 1-4096 (default 16)"},
      {"--ambient", "constant|paper|exact|traced", "ambient term (default paper: the authors' formula)"},
      {"--ambient-samples", "N", "sky rays per hit with --ambient traced, 1-4096 (default 16)"},
      {"--metal", "paper|schlick", "metal reflectance: constant ks (paper, default) or per-channel Schlick"},
      {"--polished-direct", "rtrt|nl",
       "polished direct matte term: without n.l as in rtrt (default) or times n.l (the paper's is unknown)"},
      {"--glass-highlight", "shadowed|unshadowed",
       "dielectric highlight: shadow-tested as in the paper's equation 1 (default) or not, as in rtrt"},
      {"--tile", "N", "tile edge in pixels, 8-4096 (default 128): bounds each dispatch's length"},
      {"--loop-budget", "N",
       "work per invocation and dispatch in loop iterations, 64-2^30 (default 4096): past it a sample "
       "suspends and resumes"},
      {"--seed", "N", "seed of the stochastic estimators (default 0)"},
      {"--specialize", "on|off", "compile kernels for the scene's features only (default on)"},
      {"--bvh-bins", "N", "SAH bins per axis, 2-256 (default 16)"},
      {"--bvh-leaf", "N", "largest BVH leaf, 1-64 (default 4)"},
      {"--kernel", "mega|wavefront", "one megakernel per pixel (default) or wavefront trace/shade kernels"},
      {"--from", "x,y,z", "camera position (overrides the scene's)"},
      {"--at", "x,y,z", "camera target"},
      {"--up", "x,y,z", "camera up vector"},
      {"--fov", "DEG", "vertical field of view in degrees, (0,180)"},
      {"--scene", "N|NAME", "glTF: the scene of index N or of this name (default: the file's default scene)"},
      {"--camera", "N|NAME",
       "glTF: the perspective camera of index N (depth-first) or of this node or camera name (default 0)"},
      {"--background", "R,G,B|sky",
       "colour of rays that miss, each >= 0, or sky: the ambient's sky gradient (default: the file's)"},
      {"--light-radius", "R", "radius R >= 0 given to every light of radius 0 (default: the file's)"},
  };
  return table;
}

namespace {

Result<long> parseInt(const std::string& flag, const std::string& v, long lo, long hi) {
  errno = 0;
  char* end = nullptr;
  long x = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0) return Error{flag + ": expected an integer, got '" + v + "'"};
  if (x < lo || x > hi)
    return Error{flag + ": " + v + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) +
                 "]"};
  return x;
}

Result<float> parseFloat(const std::string& flag, const std::string& v, float lo, float hi,
                         bool openLo = false, bool openHi = false) {
  errno = 0;
  char* end = nullptr;
  float x = std::strtof(v.c_str(), &end);
  if (v.empty() || *end != '\0' || errno != 0 || !std::isfinite(x))
    return Error{flag + ": expected a number, got '" + v + "'"};
  if (x < lo || x > hi || (openLo && x == lo) || (openHi && x == hi)) {
    std::ostringstream s;
    s << flag << ": " << v << " is out of range " << (openLo ? "(" : "[") << lo << ", " << hi
      << (openHi ? ")" : "]");
    return Error{s.str()};
  }
  return x;
}

Result<glm::vec3> parseVec3(const std::string& flag, const std::string& v) {
  glm::vec3 out;
  std::stringstream ss(v);
  std::string part;
  int i = 0;
  while (std::getline(ss, part, ',')) {
    if (i >= 3) return Error{flag + ": expected x,y,z, got '" + v + "'"};
    auto f = parseFloat(flag, part, -3.0e38f, 3.0e38f);
    if (!f) return Error{flag + ": expected x,y,z, got '" + v + "'"};
    out[i++] = *f;
  }
  if (i != 3) return Error{flag + ": expected x,y,z, got '" + v + "'"};
  return out;
}

// --scene / --camera: digits are an index, anything else a name.
Status assignChoice(int& index, std::string& name, const std::string& flag, const std::string& v) {
  if (v.empty()) return Error{flag + ": expected an index or a name, got ''"};
  if (v.find_first_not_of("0123456789") == std::string::npos) {
    auto r = parseInt(flag, v, 0, 0x7fffffffL);
    if (!r) return r.error();
    index = static_cast<int>(*r);
    name.clear();
  } else {
    name = v;
  }
  return okStatus();
}

template <class T>
Status assign(T& dst, Result<T> r) {
  if (!r) return r.error();
  dst = *r;
  return okStatus();
}

// A two-valued knob: `no` sets false, `yes` true.
Status assignChoice(bool& dst, const std::string& flag, const std::string& v, const char* no,
                    const char* yes) {
  if (v == no || v == yes) {
    dst = v == yes;
    return okStatus();
  }
  return Error{flag + ": expected " + no + " or " + yes + ", got '" + v + "'"};
}

Status assignInt(int& dst, const std::string& flag, const std::string& v, long lo, long hi) {
  auto r = parseInt(flag, v, lo, hi);
  if (!r) return r.error();
  dst = static_cast<int>(*r);
  return okStatus();
}

}  // namespace

Status applyKnob(RenderSettings& s, const std::string& flag, const std::string& v, bool* known) {
  *known = true;
  if (flag == "--width") return assignInt(s.width, flag, v, 1, 16384);
  if (flag == "--height") return assignInt(s.height, flag, v, 1, 16384);
  if (flag == "--spp") return assignInt(s.spp, flag, v, 1, 4096);
  if (flag == "--max-depth") return assignInt(s.maxDepth, flag, v, 0, 16);
  if (flag == "--min-weight") return assign(s.minWeight, parseFloat(flag, v, 0.0f, 1.0f));
  if (flag == "--light-samples") return assignInt(s.lightSamples, flag, v, 1, 4096);
  if (flag == "--ambient-samples") return assignInt(s.ambientSamples, flag, v, 1, 4096);
  if (flag == "--tile") return assignInt(s.tileSize, flag, v, 8, 4096);
  if (flag == "--loop-budget") return assignInt(s.loopBudget, flag, v, 64, 1 << 30);
  if (flag == "--bvh-bins") return assignInt(s.bvhBins, flag, v, 2, 256);
  if (flag == "--bvh-leaf") return assignInt(s.bvhLeafSize, flag, v, 1, 64);
  if (flag == "--seed") {
    auto r = parseInt(flag, v, 0, 0xffffffffL);
    if (!r) return r.error();
    s.seed = static_cast<uint32_t>(*r);
    return okStatus();
  }
  if (flag == "--shadows") {
    if (v == "hard") s.shadows = ShadowMode::Hard;
    else if (v == "soft") s.shadows = ShadowMode::Soft;
    else if (v == "area") s.shadows = ShadowMode::Area;
    else return Error{flag + ": expected hard, soft or area, got '" + v + "'"};
    return okStatus();
  }
  if (flag == "--ambient") {
    if (v == "constant") s.ambient = AmbientMode::Constant;
    else if (v == "paper") s.ambient = AmbientMode::Paper;
    else if (v == "exact") s.ambient = AmbientMode::Exact;
    else if (v == "traced") s.ambient = AmbientMode::Traced;
    else return Error{flag + ": expected constant, paper, exact or traced, got '" + v + "'"};
    return okStatus();
  }
  if (flag == "--polished-direct") return assignChoice(s.polishedNl, flag, v, "rtrt", "nl");
  if (flag == "--glass-highlight")
    return assignChoice(s.glassHighlightShadowed, flag, v, "unshadowed", "shadowed");
  if (flag == "--metal") return assignChoice(s.metalSchlick, flag, v, "paper", "schlick");
  if (flag == "--kernel") return assignChoice(s.wavefront, flag, v, "mega", "wavefront");
  if (flag == "--specialize") {
    if (v == "on") s.specialize = true;
    else if (v == "off") s.specialize = false;
    else return Error{flag + ": expected on or off, got '" + v + "'"};
    return okStatus();
  }
  if (flag == "--from" || flag == "--at" || flag == "--up") {
    auto r = parseVec3(flag, v);
    if (!r) return r.error();
    (flag == "--from" ? s.camera.from : flag == "--at" ? s.camera.at : s.camera.up) = *r;
    return okStatus();
  }
  if (flag == "--fov") {
    auto r = parseFloat(flag, v, 0.0f, 180.0f, true, true);
    if (!r) return r.error();
    s.camera.fovY = *r;
    return okStatus();
  }
  if (flag == "--scene") {
    s.scene.gltfScene = -1;
    return assignChoice(s.scene.gltfScene, s.scene.gltfSceneName, flag, v);
  }
  if (flag == "--camera") {
    s.scene.gltfCamera = 0;
    s.scene.cameraChosen = true;
    return assignChoice(s.scene.gltfCamera, s.scene.gltfCameraName, flag, v);
  }
  if (flag == "--background") {
    if (v == "sky") {
      s.scene.backgroundSky = true;
      s.scene.background.reset();
      return okStatus();
    }
    auto r = parseVec3(flag, v);
    if (!r || r->x < 0.0f || r->y < 0.0f || r->z < 0.0f)
      return Error{flag + ": expected R,G,B (each >= 0) or sky, got '" + v + "'"};
    s.scene.background = *r;
    s.scene.backgroundSky = false;
    return okStatus();
  }
  if (flag == "--light-radius") {
    auto r = parseFloat(flag, v, 0.0f, 3.0e38f);
    if (!r) return r.error();
    s.scene.lightRadius = *r;
    return okStatus();
  }
  *known = false;
  return Error{"unknown option " + flag};
}

Result<Scene> loadSceneFor(const std::string& path, const RenderSettings& s) {
  const SceneOverride& o = s.scene;
  LoadOptions lo;
  lo.gltfScene = o.gltfScene;
  lo.gltfSceneName = o.gltfSceneName;
  lo.gltfCamera = o.gltfCamera;
  lo.gltfCameraName = o.gltfCameraName;
  if (o.gltfScene >= 0 || !o.gltfSceneName.empty() || o.cameraChosen) {
    size_t dot = path.find_last_of('.');
    std::string ext = dot == std::string::npos ? "" : path.substr(dot);
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".gltf" && ext != ".glb")
      return Error{path + ": " + (o.cameraChosen ? "--camera" : "--scene") +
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
  if (o.lightRadius)
    for (Light& l : scene.lights)
      if (l.radius == 0.0f) l.radius = *o.lightRadius;
  Status st = validateScene(scene);
  if (!st) return st.error();
  return scene;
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
  return d.str();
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
