// whitted's own JSON scene format (nlohmann json). Every object is checked against the keys it
// may have, so a typo is an error naming its JSON path; a key "comment" is allowed (and
// ignored) in every object.
//
// {
//   "camera":  {"from": [x,y,z], "at": [x,y,z], "up": [x,y,z], "fov": 40},   fov: vertical, deg
//   "image":   {"width": 640, "height": 480},
//   "background": [r,g,b],
//   "ambient": {"up": [x,y,z], "sky": [r,g,b], "ground": [r,g,b]},   sky = A around up, ground B
//   "lights":  [{"position": [x,y,z], "color": [r,g,b], "radius": 0.1}],  radius 0 = point
//   "materials": {
//     "red":   {"class": "diffuse",    "kd": [r,g,b], "texture": "wood.png"},
//     "steel": {"class": "metal",      "ks": [r,g,b], "phong": 100},
//     "glass": {"class": "dielectric", "ior": 1.5, "absorption": [r,g,b], "phong": 128},
//     "paint": {"class": "polished",   "kd": [r,g,b], "r0": 0.05, "phong": 100, "texture": ..}
//   },
//   "objects": [
//     {"type": "sphere",    "center": [x,y,z], "radius": 1, "material": "red"},
//     {"type": "triangles", "positions": [[x,y,z], ...], "indices": [0,1,2, ...],
//                           "normals": [[x,y,z], ...], "uvs": [[u,v], ...], "material": "paint"},
//     {"type": "quad",      "corner": [..], "edge1": [..], "edge2": [..], "material": ".."},
//     {"type": "box",       "min": [..], "max": [..], "material": ".."},
//     {"type": "mesh",      "file": "relative/path.glb", "material": "glass"}
//   ]
// }
// Motion: every object and light takes an optional "motion" (scene/animation.h; posed at
// --time, played by the viewer):
//   "motion": {"translate": {"times": [t0, ..], "values": [[x,y,z], ..], "interpolation": "linear"},
//              "rotate":    {"times": [..], "values": [[axis_x, axis_y, axis_z, degrees], ..]},
//              "scale":     {"times": [..], "values": [s or [sx,sy,sz], ..]},
//              "bounce":    {"height": h, "period": p | "gravity": g, "phase": 0, "up": [0,1,0]},
//              "pivot":     [x,y,z]}
//   interpolation is "step", "linear" (the default; rotations by slerp) or "cubicspline", whose
//   values are three per key: in-tangent, value, out-tangent (rotate: quaternions [x,y,z,w],
//   as glTF stores them). Times in seconds, strictly increasing; before the first key and after
//   the last the end values hold. translate is an offset from where the file puts the object;
//   rotate and scale turn and scale it about the pivot (default: the centre of its bounds; a
//   light's position). bounce adds a ballistic hop along up: height h at the top, back on its
//   rest position every period p (or p = 2 sqrt(2 h / g)), phase shifting it in seconds.
//   Spheres need uniform scale keys. The object at time t: translate(pivot + T(t) + bounce(t))
//   * R(t) * S(t) * translate(-pivot) applied to its geometry as the file places it.
// absorption is Beer's kappa per unit distance. triangles, quad, box and mesh take an optional
// "transform": {"translate": [..], "rotate": [axis_x, axis_y, axis_z, degrees],
// "scale": s or [..], "matrix": [16 numbers, column-major]}, applied as
// translate * rotate * scale * matrix. An object without "material" gets a grey diffuse
// "default" material, except a mesh, which keeps the materials of its file (.gltf, .glb or
// .nff; its lights and camera are ignored; its spheres need a uniform scale). Paths are
// relative to the scene file. Textures are decoded with stb_image; quads and boxes carry
// texture coordinates (0..1 across each face).
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include "scene/animation.h"
#include "scene/scene_internal.h"

namespace whitted::scene_detail {
namespace {

using json = nlohmann::json;

std::string child(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string element(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }

void checkKeys(const json& obj, const std::string& path, std::initializer_list<const char*> allowed) {
  if (!obj.is_object()) fail((path.empty() ? std::string("the file") : path) + ": expected an object");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (it.key() == "comment") continue;
    bool ok = false;
    for (const char* a : allowed) ok = ok || it.key() == a;
    if (!ok) fail(child(path, it.key()) + ": unknown key '" + it.key() + "'");
  }
}

const json* find(const json& obj, const char* key) {
  auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

const json& require(const json& obj, const char* key, const std::string& path) {
  const json* v = find(obj, key);
  if (!v) fail(child(path, key) + ": missing");
  return *v;
}

double numberD(const json& v, const std::string& path) {
  if (!v.is_number()) fail(path + ": expected a number");
  double d = v.get<double>();
  if (!std::isfinite(d) || std::fabs(d) > 3.0e38) fail(path + ": number out of range");
  return d;
}

float number(const json& v, const std::string& path) { return static_cast<float>(numberD(v, path)); }

std::string string(const json& v, const std::string& path) {
  if (!v.is_string()) fail(path + ": expected a string");
  return v.get<std::string>();
}

glm::dvec3 dvec3(const json& v, const std::string& path) {
  if (!v.is_array() || v.size() != 3) fail(path + ": expected an array of 3 numbers");
  return {numberD(v[0], element(path, 0)), numberD(v[1], element(path, 1)), numberD(v[2], element(path, 2))};
}

glm::vec3 vec3(const json& v, const std::string& path) { return glm::vec3(dvec3(v, path)); }

glm::vec3 color(const json& v, const std::string& path) {
  glm::vec3 c = vec3(v, path);
  if (c.x < 0.0f || c.y < 0.0f || c.z < 0.0f) fail(path + ": colour components must be >= 0");
  return c;
}

float positive(const json& v, const std::string& path) {
  float x = number(v, path);
  if (!(x > 0.0f)) fail(path + ": must be > 0");
  return x;
}

int imageSize(const json& v, const std::string& path) {
  float x = number(v, path);
  if (x != std::floor(x) || x < 1.0f || x > 16384.0f) fail(path + ": expected an integer in [1, 16384]");
  return static_cast<int>(x);
}

// An object's transform, composed in double (a far translation keeps its precision).
glm::dmat4 transform(const json& t, const std::string& path) {
  checkKeys(t, path, {"translate", "rotate", "scale", "matrix"});
  glm::dmat4 m(1.0);
  if (const json* v = find(t, "translate")) m = glm::translate(m, dvec3(*v, child(path, "translate")));
  if (const json* v = find(t, "rotate")) {
    std::string p = child(path, "rotate");
    if (!v->is_array() || v->size() != 4) fail(p + ": expected [axis_x, axis_y, axis_z, degrees]");
    glm::dvec3 axis(numberD((*v)[0], element(p, 0)), numberD((*v)[1], element(p, 1)),
                    numberD((*v)[2], element(p, 2)));
    if (!(glm::length(axis) > 0.0)) fail(p + ": zero rotation axis");
    m = glm::rotate(m, glm::radians(numberD((*v)[3], element(p, 3))), glm::normalize(axis));
  }
  if (const json* v = find(t, "scale")) {
    std::string p = child(path, "scale");
    glm::dvec3 s = v->is_number() ? glm::dvec3(numberD(*v, p)) : dvec3(*v, p);
    m = glm::scale(m, s);
  }
  if (const json* v = find(t, "matrix")) {
    std::string p = child(path, "matrix");
    if (!v->is_array() || v->size() != 16) fail(p + ": expected 16 numbers (column-major)");
    double a[16];
    for (size_t i = 0; i < 16; ++i) a[i] = numberD((*v)[i], element(p, i));
    m *= glm::make_mat4(a);
  }
  return m;
}

std::vector<glm::dvec3> dvec3List(const json& v, const std::string& path) {
  if (!v.is_array()) fail(path + ": expected an array of [x, y, z]");
  std::vector<glm::dvec3> out;
  out.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i) out.push_back(dvec3(v[i], element(path, i)));
  return out;
}

std::vector<glm::vec3> vec3List(const json& v, const std::string& path) {
  std::vector<glm::vec3> out;
  for (const glm::dvec3& d : dvec3List(v, path)) out.push_back(glm::vec3(d));
  return out;
}

// The motion of one object or light (the file's "motion").
struct Motion {
  std::optional<KeyframeTrack> translate, rotate, scale;
  bool bounce = false;
  float height = 0.0f, period = 1.0f, phase = 0.0f;
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  std::optional<glm::vec3> pivot;

  // translate(pivot + T + bounce) * R * S * translate(-pivot) at time t.
  glm::mat4 at(double t, const glm::vec3& p) const {
    glm::vec3 offset(0.0f);
    float v[4];
    if (translate) sampleTrack(*translate, t, v), offset = glm::vec3(v[0], v[1], v[2]);
    if (bounce) {
      double tau = std::fmod(t + phase, double(period));
      if (tau < 0.0) tau += period;
      double x = tau / period;
      offset += up * static_cast<float>(4.0 * height * x * (1.0 - x));
    }
    glm::mat4 m = glm::translate(glm::mat4(1.0f), p + offset);
    if (rotate) {
      sampleTrack(*rotate, t, v);
      m *= glm::mat4_cast(glm::quat(v[3], v[0], v[1], v[2]));
    }
    if (scale) sampleTrack(*scale, t, v), m = glm::scale(m, glm::vec3(v[0], v[1], v[2]));
    return glm::translate(m, -p);
  }
  // Every scale key (and tangent) the same in x, y and z.
  bool uniformScale() const {
    if (!scale) return true;
    for (size_t i = 0; i + 2 < scale->values.size(); i += 3)
      if (scale->values[i] != scale->values[i + 1] || scale->values[i] != scale->values[i + 2]) return false;
    return true;
  }
};

// What a moving object made: its meshes and spheres (ranges of the scene's arrays) or its light,
// as the file places them, and its motion.
struct MovingObject {
  size_t meshBegin = 0, meshEnd = 0, sphereBegin = 0, sphereEnd = 0;
  int light = -1;
  std::vector<Mesh> meshes;
  std::vector<Sphere> spheres;
  Light restLight;
  glm::vec3 pivot{0.0f};
  Motion motion;
};

// Poses a JSON scene: each moving object's rest geometry by its motion's matrix at the time.
class JsonAnimator final : public SceneAnimator {
 public:
  JsonAnimator(std::vector<MovingObject> objects, std::string source)
      : objects_(std::move(objects)), source_(std::move(source)) {}

  Status pose(Scene& scene, double time) const override {
    try {
      for (const MovingObject& o : objects_) {
        glm::mat4 m = o.motion.at(time, o.pivot);
        for (size_t i = o.meshBegin; i < o.meshEnd; ++i) {
          Mesh mesh = o.meshes[i - o.meshBegin];
          transformMesh(mesh, m);
          scene.meshes.at(i) = std::move(mesh);
        }
        float s = glm::length(glm::vec3(m[0]));
        for (size_t i = o.sphereBegin; i < o.sphereEnd; ++i) {
          Sphere sp = o.spheres[i - o.sphereBegin];
          sp.center = glm::vec3(m * glm::vec4(sp.center, 1.0f));
          sp.radius *= s;
          scene.spheres.at(i) = sp;
        }
        if (o.light >= 0) {
          Light l = scene.lights.at(size_t(o.light));
          l.position = glm::vec3(m * glm::vec4(o.restLight.position, 1.0f));
          scene.lights[size_t(o.light)] = l;
        }
      }
      scene.time = time;
      return okStatus();
    } catch (const std::exception& e) {
      return Error{source_ + ": posing the scene at time " + std::to_string(time) + ": " + e.what()};
    }
  }

 private:
  std::vector<MovingObject> objects_;
  std::string source_;
};

struct JsonLoader {
  SourceInfo src;
  LoadOptions options;
  Scene scene;
  // World positions are read in double and placed relative to Scene::origin; the points of an
  // object with a transform are its own coordinates, placed by translate(-origin) * transform
  // (composed in double).
  OriginPlacer placer{scene};

  // A point of object `obj`: placed when it is a world position, kept when the object's
  // transform places it.
  glm::vec3 point(const json& obj, const json& v, const std::string& path) {
    if (find(obj, "transform")) return vec3(v, path);
    return placer.place(dvec3(v, path));
  }
  std::map<std::string, uint32_t> materialByName;
  std::map<std::string, int> textureByFile;
  int defaultMaterial = -1;
  std::vector<MovingObject> moving;
  double motionStart = 0.0, motionEnd = 0.0;
  bool anyKeys = false, periodic = false;

  // One "translate" / "rotate" / "scale" track of a motion.
  KeyframeTrack track(const json& t, const std::string& path, const char* kind) {
    checkKeys(t, path, {"times", "values", "interpolation"});
    KeyframeTrack k;
    if (const json* v = find(t, "interpolation")) {
      std::string name = string(*v, child(path, "interpolation"));
      if (!parseInterpolation(name, k.interpolation))
        fail(child(path, "interpolation") + ": unknown interpolation '" + name +
             "' (expected step, linear or cubicspline)");
    }
    const json& times = require(t, "times", path);
    if (!times.is_array()) fail(child(path, "times") + ": expected an array of seconds");
    for (size_t i = 0; i < times.size(); ++i)
      k.times.push_back(number(times[i], element(child(path, "times"), i)));
    const json& values = require(t, "values", path);
    const std::string vp = child(path, "values");
    if (!values.is_array()) fail(vp + ": expected an array");
    const bool cubic = k.interpolation == Interpolation::CubicSpline;
    const std::string what(kind);
    k.comps = what == "rotate" ? 4 : 3;
    k.rotation = what == "rotate";
    for (size_t i = 0; i < values.size(); ++i) {
      const json& e = values[i];
      const std::string ep = element(vp, i);
      if (what == "scale" && e.is_number()) {
        float x = number(e, ep);
        k.values.insert(k.values.end(), {x, x, x});
      } else if (what == "rotate" && !cubic) {
        if (!e.is_array() || e.size() != 4) fail(ep + ": expected [axis_x, axis_y, axis_z, degrees]");
        glm::vec3 axis = vec3(json::array({e[0], e[1], e[2]}), ep);
        if (!(glm::length(axis) > 0.0f)) fail(ep + ": zero rotation axis");
        glm::quat q = glm::angleAxis(glm::radians(number(e[3], element(ep, 3))), glm::normalize(axis));
        k.values.insert(k.values.end(), {q.x, q.y, q.z, q.w});
      } else if (what == "rotate") {
        if (!e.is_array() || e.size() != 4) fail(ep + ": expected a quaternion [x, y, z, w]");
        for (size_t c = 0; c < 4; ++c) k.values.push_back(number(e[c], element(ep, c)));
      } else {
        glm::vec3 v = vec3(e, ep);
        k.values.insert(k.values.end(), {v.x, v.y, v.z});
      }
    }
    std::string problem = trackProblem(k);
    if (!problem.empty()) fail(path + ": " + problem);
    motionStart = anyKeys ? std::min(motionStart, double(k.times.front())) : k.times.front();
    motionEnd = anyKeys ? std::max(motionEnd, double(k.times.back())) : k.times.back();
    anyKeys = true;
    return k;
  }

  Motion motion(const json& m, const std::string& path) {
    checkKeys(m, path, {"translate", "rotate", "scale", "bounce", "pivot"});
    Motion out;
    if (const json* v = find(m, "translate"))
      out.translate = track(*v, child(path, "translate"), "translate");
    if (const json* v = find(m, "rotate")) out.rotate = track(*v, child(path, "rotate"), "rotate");
    if (const json* v = find(m, "scale")) out.scale = track(*v, child(path, "scale"), "scale");
    if (const json* v = find(m, "pivot")) out.pivot = placer.place(dvec3(*v, child(path, "pivot")));
    if (const json* b = find(m, "bounce")) {
      const std::string bp = child(path, "bounce");
      checkKeys(*b, bp, {"height", "period", "gravity", "phase", "up"});
      out.bounce = true;
      out.height = positive(require(*b, "height", bp), child(bp, "height"));
      const json* period = find(*b, "period");
      const json* gravity = find(*b, "gravity");
      if ((period != nullptr) == (gravity != nullptr)) fail(bp + ": give one of period and gravity");
      out.period = period ? positive(*period, child(bp, "period"))
                          : 2.0f * std::sqrt(2.0f * out.height / positive(*gravity, child(bp, "gravity")));
      if (!(out.period > 0.0f) || !std::isfinite(out.period)) fail(bp + ": the period is out of range");
      if (const json* v = find(*b, "phase")) out.phase = number(*v, child(bp, "phase"));
      if (const json* v = find(*b, "up")) {
        glm::vec3 up = vec3(*v, child(bp, "up"));
        if (!(glm::length(up) > 0.0f)) fail(child(bp, "up") + ": zero direction");
        out.up = glm::normalize(up);
      }
      periodic = true;
    }
    return out;
  }

  // Records the object that made meshes [m0, end) and spheres [s0, end) as moving, when it
  // has a "motion".
  void recordMotion(const json& o, const std::string& p, size_t m0, size_t s0) {
    const json* mv = find(o, "motion");
    if (!mv) return;
    MovingObject mo;
    mo.motion = motion(*mv, child(p, "motion"));
    mo.meshBegin = m0, mo.meshEnd = scene.meshes.size();
    mo.sphereBegin = s0, mo.sphereEnd = scene.spheres.size();
    mo.meshes.assign(scene.meshes.begin() + long(m0), scene.meshes.end());
    mo.spheres.assign(scene.spheres.begin() + long(s0), scene.spheres.end());
    if (mo.sphereEnd > mo.sphereBegin && !mo.motion.uniformScale())
      fail(child(p, "motion.scale") + ": spheres need a uniform scale");
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const Mesh& m : mo.meshes)
      for (const glm::vec3& q : m.positions) lo = glm::min(lo, q), hi = glm::max(hi, q);
    for (const Sphere& sp : mo.spheres)
      lo = glm::min(lo, sp.center - sp.radius), hi = glm::max(hi, sp.center + sp.radius);
    mo.pivot = mo.motion.pivot ? *mo.motion.pivot : lo.x <= hi.x ? 0.5f * (lo + hi) : glm::vec3(0.0f);
    moving.push_back(std::move(mo));
  }

  int texture(const json& v, const std::string& path) {
    std::string file = string(v, path);
    auto it = textureByFile.find(file);
    if (it != textureByFile.end()) return it->second;
    std::string full = joinPath(src.baseDir, file);
    std::string bytes;
    try {
      bytes = readFile(full);
    } catch (const SceneError&) {
      fail(path + ": cannot open texture file '" + full + "'");
    }
    Texture t = decodeTexture(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(),
                              path + ": texture '" + file + "'");
    t.name = file;
    scene.textures.push_back(std::move(t));
    int index = static_cast<int>(scene.textures.size()) - 1;
    textureByFile[file] = index;
    return index;
  }

  Material material(const json& m, const std::string& path) {
    if (!m.is_object()) fail(path + ": expected an object");
    std::string cls = string(require(m, "class", path), child(path, "class"));
    Material out;
    auto get = [&](const char* key) { return find(m, key); };
    if (cls == "diffuse") {
      checkKeys(m, path, {"class", "kd", "texture"});
      out.cls = MaterialClass::Diffuse;
    } else if (cls == "metal") {
      checkKeys(m, path, {"class", "ks", "phong"});
      out.cls = MaterialClass::Metal;
      out.kd = glm::vec3(0.0f);
      out.ks = glm::vec3(0.9f);
    } else if (cls == "dielectric") {
      checkKeys(m, path, {"class", "ior", "absorption", "phong"});
      out.cls = MaterialClass::Dielectric;
      out.kd = glm::vec3(0.0f);
      out.phong = 128.0f;
    } else if (cls == "polished") {
      checkKeys(m, path, {"class", "kd", "r0", "phong", "texture"});
      out.cls = MaterialClass::Polished;
    } else {
      fail(child(path, "class") + ": unknown material class '" + cls +
           "' (expected diffuse, metal, dielectric or polished)");
    }
    if (const json* v = get("kd")) out.kd = color(*v, child(path, "kd"));
    if (const json* v = get("ks")) out.ks = color(*v, child(path, "ks"));
    if (const json* v = get("phong")) out.phong = positive(*v, child(path, "phong"));
    if (const json* v = get("ior")) out.ior = positive(*v, child(path, "ior"));
    if (const json* v = get("absorption")) out.absorption = color(*v, child(path, "absorption"));
    if (const json* v = get("r0")) {
      out.r0 = number(*v, child(path, "r0"));
      if (out.r0 < 0.0f || out.r0 > 1.0f) fail(child(path, "r0") + ": must be in [0, 1]");
    }
    if (const json* v = get("texture")) out.texture = texture(*v, child(path, "texture"));
    return out;
  }

  uint32_t materialRef(const json& obj, const std::string& path) {
    const json* v = find(obj, "material");
    if (!v) {
      if (defaultMaterial < 0) {
        Material m;
        m.name = "default";
        m.kd = glm::vec3(0.8f);
        scene.materials.push_back(m);
        defaultMaterial = static_cast<int>(scene.materials.size()) - 1;
      }
      return static_cast<uint32_t>(defaultMaterial);
    }
    std::string p = child(path, "material");
    std::string name = string(*v, p);
    auto it = materialByName.find(name);
    if (it == materialByName.end()) fail(p + ": undefined material '" + name + "'");
    return it->second;
  }

  void camera(const json& c) {
    checkKeys(c, "camera", {"from", "at", "up", "fov"});
    scene.camera.from = placer.place(dvec3(require(c, "from", "camera"), "camera.from"));
    scene.camera.at = placer.place(dvec3(require(c, "at", "camera"), "camera.at"));
    if (const json* v = find(c, "up")) scene.camera.up = vec3(*v, "camera.up");
    if (const json* v = find(c, "fov")) scene.camera.fovY = number(*v, "camera.fov");
    scene.hasCamera = true;
  }

  void lights(const json& l) {
    if (!l.is_array()) fail("lights: expected an array");
    for (size_t i = 0; i < l.size(); ++i) {
      std::string p = element("lights", i);
      checkKeys(l[i], p, {"position", "color", "radius", "motion"});
      Light light;
      light.position = placer.place(dvec3(require(l[i], "position", p), child(p, "position")));
      if (const json* v = find(l[i], "color")) light.color = color(*v, child(p, "color"));
      if (const json* v = find(l[i], "radius")) {
        light.radius = number(*v, child(p, "radius"));
        if (light.radius < 0.0f) fail(child(p, "radius") + ": must be >= 0");
      }
      scene.lights.push_back(light);
      if (const json* mv = find(l[i], "motion")) {
        MovingObject mo;
        mo.motion = motion(*mv, child(p, "motion"));
        mo.light = static_cast<int>(scene.lights.size()) - 1;
        mo.restLight = light;
        mo.pivot = mo.motion.pivot ? *mo.motion.pivot : light.position;
        moving.push_back(std::move(mo));
      }
    }
  }

  void ambient(const json& a) {
    checkKeys(a, "ambient", {"up", "sky", "ground"});
    if (const json* v = find(a, "up")) scene.ambient.up = vec3(*v, "ambient.up");
    if (const json* v = find(a, "sky")) scene.ambient.sky = color(*v, "ambient.sky");
    if (const json* v = find(a, "ground")) scene.ambient.ground = color(*v, "ambient.ground");
  }

  void addMesh(Mesh mesh, const json& obj, const std::string& path) {
    if (const json* t = find(obj, "transform"))
      transformMesh(mesh, placer.relative(transform(*t, child(path, "transform"))));
    mesh.material = materialRef(obj, path);
    fixNormals(mesh, false);
    scene.meshes.push_back(std::move(mesh));
  }

  void sphere(const json& o, const std::string& p) {
    checkKeys(o, p, {"type", "center", "radius", "material", "motion"});
    Sphere s;
    s.center = placer.place(dvec3(require(o, "center", p), child(p, "center")));
    s.radius = positive(require(o, "radius", p), child(p, "radius"));
    s.material = materialRef(o, p);
    scene.spheres.push_back(s);
  }

  void triangles(const json& o, const std::string& p) {
    checkKeys(o, p, {"type", "positions", "indices", "normals", "uvs", "material", "transform", "motion"});
    Mesh mesh;
    mesh.name = p;
    const json& positions = require(o, "positions", p);
    std::string pp = child(p, "positions");
    if (!positions.is_array()) fail(pp + ": expected an array of [x, y, z]");
    for (size_t i = 0; i < positions.size(); ++i)
      mesh.positions.push_back(point(o, positions[i], element(pp, i)));
    const json& idx = require(o, "indices", p);
    std::string ip = child(p, "indices");
    if (!idx.is_array() || idx.size() % 3 != 0) fail(ip + ": expected an array of 3n vertex indices");
    for (size_t i = 0; i < idx.size(); i += 3) {
      glm::uvec3 t;
      for (int k = 0; k < 3; ++k) {
        const json& v = idx[i + size_t(k)];
        std::string ep = element(ip, i + size_t(k));
        if (!v.is_number_integer()) fail(ep + ": expected an integer");
        long long x = v.get<long long>();
        if (x < 0 || static_cast<unsigned long long>(x) >= mesh.positions.size())
          fail(ep + ": vertex index " + std::to_string(x) + " out of range (" +
               std::to_string(mesh.positions.size()) + " positions)");
        t[k] = static_cast<uint32_t>(x);
      }
      mesh.indices.push_back(t);
    }
    if (const json* v = find(o, "normals")) {
      mesh.normals = vec3List(*v, child(p, "normals"));
      if (mesh.normals.size() != mesh.positions.size())
        fail(child(p, "normals") + ": count differs from positions");
    }
    if (const json* v = find(o, "uvs")) {
      std::string up = child(p, "uvs");
      if (!v->is_array() || v->size() != mesh.positions.size())
        fail(up + ": expected one [u, v] per position");
      for (size_t i = 0; i < v->size(); ++i) {
        const json& e = (*v)[i];
        if (!e.is_array() || e.size() != 2) fail(element(up, i) + ": expected [u, v]");
        mesh.uvs.push_back({number(e[0], element(up, i)), number(e[1], element(up, i))});
      }
    }
    addMesh(std::move(mesh), o, p);
  }

  static void addQuad(Mesh& mesh, const glm::vec3& c, const glm::vec3& e1, const glm::vec3& e2) {
    uint32_t b = static_cast<uint32_t>(mesh.positions.size());
    glm::vec3 n = glm::normalize(glm::cross(e1, e2));
    mesh.positions.insert(mesh.positions.end(), {c, c + e1, c + e1 + e2, c + e2});
    mesh.normals.insert(mesh.normals.end(), {n, n, n, n});
    mesh.uvs.insert(mesh.uvs.end(), {{0, 0}, {1, 0}, {1, 1}, {0, 1}});
    mesh.indices.push_back({b, b + 1, b + 2});
    mesh.indices.push_back({b, b + 2, b + 3});
  }

  void quad(const json& o, const std::string& p) {
    checkKeys(o, p, {"type", "corner", "edge1", "edge2", "material", "transform", "motion"});
    glm::vec3 c = point(o, require(o, "corner", p), child(p, "corner"));
    glm::vec3 e1 = vec3(require(o, "edge1", p), child(p, "edge1"));
    glm::vec3 e2 = vec3(require(o, "edge2", p), child(p, "edge2"));
    if (!(glm::length(glm::cross(e1, e2)) > 0.0f)) fail(p + ": edge1 and edge2 are parallel or zero");
    Mesh mesh;
    mesh.name = p;
    addQuad(mesh, c, e1, e2);
    addMesh(std::move(mesh), o, p);
  }

  void box(const json& o, const std::string& p) {
    checkKeys(o, p, {"type", "min", "max", "material", "transform", "motion"});
    glm::dvec3 loD = dvec3(require(o, "min", p), child(p, "min"));
    glm::dvec3 hiD = dvec3(require(o, "max", p), child(p, "max"));
    if (!(loD.x < hiD.x && loD.y < hiD.y && loD.z < hiD.z))
      fail(p + ": min must be smaller than max in x, y and z");
    glm::vec3 lo = point(o, require(o, "min", p), child(p, "min"));
    glm::vec3 hi = point(o, require(o, "max", p), child(p, "max"));
    glm::vec3 d = hi - lo, ex(d.x, 0, 0), ey(0, d.y, 0), ez(0, 0, d.z);
    Mesh mesh;
    mesh.name = p;
    addQuad(mesh, lo, ey, ex);       // -z
    addQuad(mesh, lo + ez, ex, ey);  // +z
    addQuad(mesh, lo, ez, ey);       // -x
    addQuad(mesh, lo + ex, ey, ez);  // +x
    addQuad(mesh, lo, ex, ez);       // -y
    addQuad(mesh, lo + ey, ez, ex);  // +y
    addMesh(std::move(mesh), o, p);
  }

  void meshFile(const json& o, const std::string& p) {
    checkKeys(o, p, {"type", "file", "material", "transform", "motion"});
    std::string fp = child(p, "file");
    std::string file = string(require(o, "file", p), fp);
    std::string ext = lowerExtension(file);
    if (ext != ".gltf" && ext != ".glb" && ext != ".nff")
      fail(fp + ": mesh files must be .gltf, .glb or .nff, not '" + file + "'");
    glm::dmat4 md(1.0);
    if (const json* t = find(o, "transform")) md = transform(*t, child(p, "transform"));
    Scene sub;
    try {
      sub = loadSceneFileOrThrow(joinPath(src.baseDir, file), LoadOptions{});
    } catch (const SceneError& e) {
      fail(fp + ": " + e.what());
    }
    // The sub-scene's coordinates are relative to its own origin.
    glm::mat4 m = placer.relative(md * glm::translate(glm::dmat4(1.0), sub.origin));
    bool override = find(o, "material") != nullptr;
    uint32_t mat = override ? materialRef(o, p) : 0;
    uint32_t matOffset = static_cast<uint32_t>(scene.materials.size());
    int texOffset = static_cast<int>(scene.textures.size());
    if (!override) {
      for (Material& sm : sub.materials) {
        if (sm.texture >= 0) sm.texture += texOffset;
        PbrMaterial& g = sm.gltf;
        for (TextureRef* ref : {&g.baseColorTexture, &g.metallicRoughnessTexture, &g.normalTexture,
                                &g.occlusionTexture, &g.emissiveTexture, &g.transmissionTexture})
          if (ref->texture >= 0) ref->texture += texOffset;
        scene.materials.push_back(std::move(sm));
      }
      for (Texture& t : sub.textures) scene.textures.push_back(std::move(t));
    }
    for (Mesh& sm : sub.meshes) {
      transformMesh(sm, m);
      sm.material = override ? mat : sm.material + matOffset;
      scene.meshes.push_back(std::move(sm));
    }
    if (sub.spheres.empty()) return;
    glm::mat3 l(m);
    float sx = glm::length(l[0]), sy = glm::length(l[1]), sz = glm::length(l[2]);
    float tol = 1e-4f * std::max({sx, sy, sz});
    if (std::fabs(sx - sy) > tol || std::fabs(sx - sz) > tol || std::fabs(glm::dot(l[0], l[1])) > tol * sx ||
        std::fabs(glm::dot(l[0], l[2])) > tol * sx || std::fabs(glm::dot(l[1], l[2])) > tol * sx)
      fail(child(p, "transform") + ": the spheres of '" + file + "' need a uniform scale");
    for (Sphere s : sub.spheres) {
      s.center = glm::vec3(m * glm::vec4(s.center, 1.0f));
      s.radius *= sx;
      s.material = override ? mat : s.material + matOffset;
      scene.spheres.push_back(s);
    }
  }

  void objects(const json& list) {
    if (!list.is_array()) fail("objects: expected an array");
    for (size_t i = 0; i < list.size(); ++i) {
      std::string p = element("objects", i);
      const json& o = list[i];
      if (!o.is_object()) fail(p + ": expected an object");
      std::string type = string(require(o, "type", p), child(p, "type"));
      const size_t m0 = scene.meshes.size(), s0 = scene.spheres.size();
      if (type == "sphere") sphere(o, p);
      else if (type == "triangles") triangles(o, p);
      else if (type == "quad") quad(o, p);
      else if (type == "box") box(o, p);
      else if (type == "mesh") meshFile(o, p);
      else
        fail(child(p, "type") + ": unknown object type '" + type +
             "' (expected sphere, triangles, quad, box or mesh)");
      recordMotion(o, p, m0, s0);
    }
  }

  void run(const json& root) {
    checkKeys(root, "", {"camera", "image", "background", "ambient", "lights", "materials", "objects"});
    if (const json* v = find(root, "camera")) camera(*v);
    if (const json* v = find(root, "image")) {
      checkKeys(*v, "image", {"width", "height"});
      scene.width = imageSize(require(*v, "width", "image"), "image.width");
      scene.height = imageSize(require(*v, "height", "image"), "image.height");
    }
    if (const json* v = find(root, "background")) scene.background = color(*v, "background");
    if (const json* v = find(root, "ambient")) ambient(*v);
    if (const json* v = find(root, "lights")) lights(*v);
    if (const json* v = find(root, "materials")) {
      if (!v->is_object()) fail("materials: expected an object");
      for (auto it = v->begin(); it != v->end(); ++it) {
        Material m = material(it.value(), child("materials", it.key()));
        m.name = it.key();
        materialByName[it.key()] = static_cast<uint32_t>(scene.materials.size());
        scene.materials.push_back(m);
      }
    }
    if (const json* v = find(root, "objects")) objects(*v);
  }
};

}  // namespace

Scene loadJsonBytes(const std::string& bytes, const SourceInfo& src, const LoadOptions& options) {
  checkJsonDepth(bytes.data(), bytes.size());
  json root;
  try {
    root = json::parse(bytes);
  } catch (const json::exception& e) {
    fail(std::string("invalid JSON: ") + e.what());
  }
  JsonLoader loader;
  loader.src = src;
  loader.options = options;
  loader.run(root);
  Scene scene = std::move(loader.scene);
  scene.time = options.time;
  if (!loader.moving.empty()) {
    auto animator = std::make_shared<JsonAnimator>(std::move(loader.moving), src.name);
    animator->start = loader.anyKeys ? loader.motionStart : 0.0;
    animator->end = loader.periodic ? std::numeric_limits<double>::infinity() : loader.motionEnd;
    animator->names = {"motion"};
    Status st = animator->pose(scene, options.time);
    if (!st) fail(st.error().message);
    scene.animator = std::move(animator);
  }
  return scene;
}

}  // namespace whitted::scene_detail
