// NFF (Eric Haines' Neutral File Format, ../shared/scenes/spd/NFF.TXT) loader.
//
// The file is read as a stream of whitespace-separated tokens, not line by line (SPD writes the
// fields of `c` and `v` entries on one line or on several). `#` starts a comment to the end of
// the line. Conventions:
//  - `v`: from/at/up/angle/hither/resolution. NFF's angle spans from the centre of the top
//    pixel row to the centre of the bottom row, i.e. (H-1) pixel pitches of an image H pixels
//    high. On an image plane at distance 1 those row centres are at +-tan(angle/2), so one
//    pitch is 2 tan(angle/2)/(H-1) and the full height H pitches: our full-height vertical
//    field of view is fovY = 2 atan(tan(angle/2) H/(H-1)) (= angle when H = 1). The
//    resolution becomes the preferred image size; hither is ignored.
//  - `b`: background colour. `l x y z [r g b]`: point lights (radius 0). NFF.TXT leaves the
//    intensity of an uncoloured light to the program; every uncoloured light gets 1/sqrt(N)
//    (N = number of lights in the file), the SPD's suggestion, so that a few lights do not
//    wash the image out; a coloured light keeps its colour.
//  - `f r g b Kd Ks Shine T ior`, colour C = (r,g,b), mapped to docs/MODEL.md's classes:
//      T > 0                      -> dielectric: ior, absorption 0
//      Ks > 0 and Ks >= Kd        -> metal: ks = Ks C (NFF's Ks weighs both the highlight and
//                                    the mirror ray, which is the metal class's structure)
//      Ks > 0                     -> polished: kd = Kd C, r0 = clamp(Ks, 0, 1)
//      otherwise                  -> diffuse: kd = Kd C
//    NFF's Shine is a Phong exponent on (r.v); our highlights use (h.n), whose lobe is about
//    four times wider for the same exponent, so N = 4 Shine (the usual Blinn-Phong
//    equivalence), clamped to [1, 100000]. Without it the SPD scenes' Shine 3 highlights,
//    unweighted in the polished and dielectric classes, wash the image out.
//    Objects before the first `f` get a white diffuse material.
//  - `s`: spheres; a negative radius (NFF: "only the inside is visible") loads as |r|, because
//    whitted's primitives are two-sided.
//  - `p`: polygons, flat (no vertex normals). Convex ones are fan-triangulated; concave ones
//    (the SPD gears' 144-vertex faces are concave despite the spec) are ear-clipped.
//    `pp`: the same with per-vertex normals.
//  - `c`: open cones/cylinders (no end caps), tessellated into 2n triangles with smooth normals.
//    n makes the silhouette error (the sagitta r (1 - cos(pi/n)) of the largest radius r seen
//    from the eye at distance d) smaller than one pixel (fovY / H radians):
//    n = ceil(pi / acos(1 - pixelAngle d / r)), at least 16 and at most 512.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>

#include "scene/scene_internal.h"
#include "util/progress.h"

namespace whitted::scene_detail {
namespace {

constexpr float kPi = 3.14159265358979f;

struct Tokenizer {
  const char* p;
  const char* end;
  int line = 1;
  int tokenLine = 1;

  std::string_view next() {
    for (;;) {
      while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n' || *p == '\f' || *p == '\v')) {
        if (*p == '\n') ++line;
        ++p;
      }
      if (p < end && *p == '#') {
        while (p < end && *p != '\n') ++p;
        continue;
      }
      break;
    }
    tokenLine = line;
    const char* start = p;
    while (p < end && !std::isspace(static_cast<unsigned char>(*p)) && *p != '#') ++p;
    return std::string_view(start, static_cast<size_t>(p - start));
  }
};

struct NffView {
  float angle = 45.0f;
  int width = 512;
  int height = 512;
  glm::vec3 from{0.0f};
};

struct NffParser {
  explicit NffParser(Tokenizer t) : tok(t) {}

  Tokenizer tok;
  Scene scene;
  OriginPlacer placer{scene};
  NffView view;
  bool haveView = false;
  int material = -1;           // current `f`, -1 = none yet
  std::vector<int> meshOf[2];  // per material: flat mesh, smooth mesh (-1 = none)
  std::vector<bool> coloredLight;
  std::string keyword;  // the entry being parsed, for messages
  int keywordLine = 0;

  [[noreturn]] void error(const std::string& what) const {
    fail("line " + std::to_string(keywordLine) + ": '" + keyword + "': " + what);
  }

  float number() { return static_cast<float>(numberD()); }

  double numberD() {
    std::string_view t = tok.next();
    if (t.empty()) error("unexpected end of file");
    if (t.front() == '+') t.remove_prefix(1);
    double v = 0.0;
    auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      error("expected a number, got '" + std::string(t.substr(0, 40)) + "' (line " +
            std::to_string(tok.tokenLine) + ")");
    if (!std::isfinite(v) || std::fabs(v) > 3.0e38) error("number out of range");
    return v;
  }

  int integer(int lo, int hi) {
    float v = number();
    if (v != std::floor(v) || v < static_cast<float>(lo) || v > static_cast<float>(hi))
      error("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }

  glm::vec3 vec3() {
    float x = number(), y = number(), z = number();
    return {x, y, z};
  }

  // A position: read in double and placed relative to Scene::origin.
  glm::vec3 point() {
    double x = numberD(), y = numberD(), z = numberD();
    return placer.place({x, y, z});
  }

  void expectLabel(std::string_view label) {
    std::string_view t = tok.next();
    if (t != label)
      error("expected '" + std::string(label) + "', got '" + std::string(t.substr(0, 40)) + "'");
  }

  void parseView() {
    Camera& c = scene.camera;
    expectLabel("from");
    c.from = point();
    expectLabel("at");
    c.at = point();
    expectLabel("up");
    c.up = vec3();
    expectLabel("angle");
    view.angle = number();
    expectLabel("hither");
    number();
    expectLabel("resolution");
    view.width = integer(1, 65536);
    view.height = integer(1, 65536);
    if (!(view.angle > 0.0f && view.angle < 180.0f)) error("angle must be in (0, 180) degrees");
    double half = std::tan(double(view.angle) * kPi / 360.0);
    if (view.height > 1) half *= double(view.height) / double(view.height - 1);
    c.fovY = static_cast<float>(2.0 * std::atan(half) * 180.0 / kPi);
    view.from = c.from;
    scene.hasCamera = true;
    scene.width = view.width;
    scene.height = view.height;
    haveView = true;
  }

  void parseLight() {
    Light l;
    l.position = point();
    // An optional colour: three more numbers before the next keyword.
    Tokenizer save = tok;
    std::string_view t = tok.next();
    tok = save;
    bool colored = !t.empty() && (std::isdigit(static_cast<unsigned char>(t[0])) || t[0] == '-' ||
                                  t[0] == '+' || t[0] == '.');
    if (colored) l.color = vec3();
    scene.lights.push_back(l);
    coloredLight.push_back(colored);
  }

  void parseFill() {
    glm::vec3 color = vec3();
    float kd = number(), ks = number(), shine = number(), t = number(), ior = number();
    Material m;
    m.name = std::string("f");
    m.name += std::to_string(scene.materials.size());
    m.phong = std::clamp(4.0f * shine, 1.0f, 100000.0f);
    color = glm::max(color, glm::vec3(0.0f));
    kd = std::max(kd, 0.0f);
    ks = std::max(ks, 0.0f);
    if (t > 0.0f) {
      if (!(ior > 0.0f)) error("index of refraction must be > 0");
      m.cls = MaterialClass::Dielectric;
      m.ior = ior;
      m.absorption = glm::vec3(0.0f);
    } else if (ks > 0.0f && ks >= kd) {
      m.cls = MaterialClass::Metal;
      m.kd = glm::vec3(0.0f);
      m.ks = ks * color;
    } else if (ks > 0.0f) {
      m.cls = MaterialClass::Polished;
      m.kd = kd * color;
      m.r0 = std::min(ks, 1.0f);
    } else {
      m.cls = MaterialClass::Diffuse;
      m.kd = kd * color;
    }
    scene.materials.push_back(m);
    material = static_cast<int>(scene.materials.size()) - 1;
  }

  uint32_t currentMaterial() {
    if (material < 0) {
      Material m;
      m.name = "default";
      m.kd = glm::vec3(1.0f);
      scene.materials.push_back(m);
      material = static_cast<int>(scene.materials.size()) - 1;
    }
    return static_cast<uint32_t>(material);
  }

  Mesh& meshFor(bool smooth) {
    uint32_t mat = currentMaterial();
    std::vector<int>& table = meshOf[smooth ? 1 : 0];
    if (table.size() <= mat) table.resize(mat + 1, -1);
    if (table[mat] < 0) {
      table[mat] = static_cast<int>(scene.meshes.size());
      Mesh m;
      m.name = scene.materials[mat].name + (smooth ? "_smooth" : "_flat");
      m.material = mat;
      scene.meshes.push_back(std::move(m));
    }
    return scene.meshes[static_cast<size_t>(table[mat])];
  }

  void parseSphere() {
    Sphere s;
    s.center = point();
    s.radius = std::fabs(number());
    if (!(s.radius > 0.0f)) error("sphere radius must not be 0");
    s.material = currentMaterial();
    if (scene.spheres.size() >= kMaxElements) error("too many spheres");
    scene.spheres.push_back(s);
  }

  void parsePolygon(bool patch) {
    int n = integer(0, 1 << 20);
    if (n < 3) error("a polygon needs at least 3 vertices");
    std::vector<glm::vec3> pos(static_cast<size_t>(n)), nrm;
    if (patch) nrm.resize(static_cast<size_t>(n));
    for (size_t i = 0; i < pos.size(); ++i) {
      pos[i] = point();
      if (patch) nrm[i] = vec3();
    }
    Mesh& mesh = meshFor(patch);
    if (mesh.positions.size() + pos.size() > kMaxElements) error("too many vertices");
    uint32_t base = static_cast<uint32_t>(mesh.positions.size());
    for (const glm::uvec3& t : triangulatePolygon(pos)) mesh.indices.push_back(t + base);
    mesh.positions.insert(mesh.positions.end(), pos.begin(), pos.end());
    mesh.normals.insert(mesh.normals.end(), nrm.begin(), nrm.end());
  }

  int coneSegments(const glm::vec3& base, const glm::vec3& apex, float radius) const {
    float pixel = scene.camera.fovY * kPi / 180.0f / static_cast<float>(view.height);
    glm::vec3 axis = apex - base;
    float len2 = glm::dot(axis, axis);
    float t = len2 > 0.0f ? std::clamp(glm::dot(view.from - base, axis) / len2, 0.0f, 1.0f) : 0.0f;
    float d = glm::length(view.from - (base + t * axis)) - radius;
    if (!(d > 0.0f) || !(radius > 0.0f)) return d > 0.0f ? 16 : 512;
    float c = 1.0f - pixel * d / radius;
    if (c <= -1.0f) return 16;
    float n = kPi / std::acos(std::clamp(c, -1.0f, 1.0f));
    if (!std::isfinite(n)) return 512;
    return std::clamp(static_cast<int>(std::ceil(n)), 16, 512);
  }

  void parseCone() {
    glm::vec3 base = point();
    float r0 = std::fabs(number());
    glm::vec3 apex = point();
    float r1 = std::fabs(number());
    glm::vec3 axis = apex - base;
    float len = glm::length(axis);
    if (!(len > 0.0f) || !std::isfinite(len)) error("base and apex coincide");
    if (!(std::max(r0, r1) > 0.0f)) error("both radii are 0");
    glm::vec3 a = axis / len;
    glm::vec3 helper = std::fabs(a.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
    glm::vec3 u = glm::normalize(glm::cross(a, helper));
    glm::vec3 v = glm::cross(a, u);
    int n = coneSegments(base, apex, std::max(r0, r1));
    Mesh& mesh = meshFor(true);
    if (mesh.positions.size() + 2 * size_t(n) > kMaxElements) error("too many vertices");
    uint32_t first = static_cast<uint32_t>(mesh.positions.size());
    for (int i = 0; i < n; ++i) {
      float phi = 2.0f * kPi * static_cast<float>(i) / static_cast<float>(n);
      glm::vec3 radial = std::cos(phi) * u + std::sin(phi) * v;
      glm::vec3 normal = glm::normalize(radial * len + a * (r0 - r1));
      mesh.positions.push_back(base + r0 * radial);
      mesh.positions.push_back(apex + r1 * radial);
      mesh.normals.push_back(normal);
      mesh.normals.push_back(normal);
    }
    for (uint32_t i = 0; i < uint32_t(n); ++i) {
      uint32_t j = (i + 1) % uint32_t(n);
      uint32_t b0 = first + 2 * i, t0 = b0 + 1, b1 = first + 2 * j, t1 = b1 + 1;
      mesh.indices.push_back({b0, b1, t1});
      mesh.indices.push_back({b0, t1, t0});
    }
  }

  static std::vector<glm::uvec3> triangulatePolygon(const std::vector<glm::vec3>& p);

  void run() {
    const char* start = tok.p;
    progress::begin(progress::Step::Load, static_cast<uint64_t>(tok.end - tok.p));
    for (uint32_t entities = 0;; ++entities) {
      if ((entities & 4095u) == 0) progress::set(static_cast<uint64_t>(tok.p - start));
      std::string_view t = tok.next();
      if (t.empty()) break;
      keyword = std::string(t.substr(0, 40));
      keywordLine = tok.tokenLine;
      if (t == "v") parseView();
      else if (t == "b") scene.background = glm::max(vec3(), glm::vec3(0.0f));
      else if (t == "l") parseLight();
      else if (t == "f") parseFill();
      else if (t == "s") parseSphere();
      else if (t == "p") parsePolygon(false);
      else if (t == "pp") parsePolygon(true);
      else if (t == "c") parseCone();
      else fail("line " + std::to_string(keywordLine) + ": unknown keyword '" + keyword + "'");
    }
    finishLights();
    for (Mesh& m : scene.meshes) fixNormals(m, false);
  }

  void finishLights() {
    if (scene.lights.empty()) return;
    float intensity = 1.0f / std::sqrt(static_cast<float>(scene.lights.size()));
    for (size_t i = 0; i < scene.lights.size(); ++i)
      if (!coloredLight[i]) scene.lights[i].color = glm::vec3(intensity);
  }
};

// Signed area of the projected polygon on the plane with normal n (for convexity and ears).
glm::vec3 newellNormal(const std::vector<glm::vec3>& p) {
  glm::vec3 n(0.0f);
  for (size_t i = 0; i < p.size(); ++i) {
    const glm::vec3& a = p[i];
    const glm::vec3& b = p[(i + 1) % p.size()];
    n += glm::vec3((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
  }
  return n;
}

bool isConvex(const std::vector<glm::vec3>& p, const glm::vec3& n) {
  for (size_t i = 0; i < p.size(); ++i) {
    const glm::vec3& a = p[i];
    const glm::vec3& b = p[(i + 1) % p.size()];
    const glm::vec3& c = p[(i + 2) % p.size()];
    if (glm::dot(glm::cross(b - a, c - b), n) < 0.0f) return false;
  }
  return true;
}

bool insideTriangle(const glm::vec2& q, const glm::vec2& a, const glm::vec2& b, const glm::vec2& c) {
  auto edge = [](const glm::vec2& s, const glm::vec2& e, const glm::vec2& x) {
    return (e.x - s.x) * (x.y - s.y) - (e.y - s.y) * (x.x - s.x);
  };
  return edge(a, b, q) >= 0.0f && edge(b, c, q) >= 0.0f && edge(c, a, q) >= 0.0f;
}

// Ear clipping of a simple polygon projected onto its plane (counter-clockwise about n).
std::vector<glm::uvec3> earClip(const std::vector<glm::vec3>& p, const glm::vec3& n) {
  glm::vec3 u = glm::normalize(std::fabs(n.x) < 0.9f * glm::length(n) ? glm::cross(n, glm::vec3(1, 0, 0))
                                                                      : glm::cross(n, glm::vec3(0, 1, 0)));
  glm::vec3 v = glm::cross(glm::normalize(n), u);
  std::vector<glm::vec2> q(p.size());
  for (size_t i = 0; i < p.size(); ++i) q[i] = {glm::dot(p[i], u), glm::dot(p[i], v)};
  std::vector<uint32_t> ring(p.size());
  for (size_t i = 0; i < ring.size(); ++i) ring[i] = static_cast<uint32_t>(i);
  std::vector<glm::uvec3> tris;
  size_t guard = 0;
  size_t i = 0;
  while (ring.size() > 3 && guard < ring.size()) {
    size_t m = ring.size();
    uint32_t ia = ring[(i + m - 1) % m], ib = ring[i % m], ic = ring[(i + 1) % m];
    const glm::vec2 &a = q[ia], &b = q[ib], &c = q[ic];
    bool convex = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x) > 0.0f;
    bool ear = convex;
    for (size_t k = 0; ear && k < m; ++k) {
      uint32_t x = ring[k];
      if (x == ia || x == ib || x == ic) continue;
      if (q[x] != a && q[x] != b && q[x] != c && insideTriangle(q[x], a, b, c)) ear = false;
    }
    if (ear) {
      tris.push_back({ia, ib, ic});
      ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(i % m));
      guard = 0;
    } else {
      ++i;
      ++guard;
    }
    i %= ring.size();
  }
  if (ring.size() == 3) {
    tris.push_back({ring[0], ring[1], ring[2]});
  } else {
    // Not simple (self-intersecting or degenerate): fan the rest.
    for (size_t k = 1; k + 1 < ring.size(); ++k) tris.push_back({ring[0], ring[k], ring[k + 1]});
  }
  return tris;
}

std::vector<glm::uvec3> NffParser::triangulatePolygon(const std::vector<glm::vec3>& p) {
  glm::vec3 n = newellNormal(p);
  std::vector<glm::uvec3> tris;
  if (p.size() > 3 && glm::length(n) > 0.0f && std::isfinite(glm::length(n)) && !isConvex(p, n))
    return earClip(p, n);
  for (uint32_t k = 1; k + 1 < p.size(); ++k) tris.push_back({0u, k, k + 1});
  return tris;
}

}  // namespace

Scene loadNffBytes(const std::string& bytes, const SourceInfo& src) {
  (void)src;
  NffParser parser{Tokenizer{bytes.data(), bytes.data() + bytes.size()}};
  parser.run();
  return std::move(parser.scene);
}

}  // namespace whitted::scene_detail
