// PLY loader (Turk's polygon file format, as scanners and particle simulations write it):
// ascii, binary_little_endian and binary_big_endian, format 1.0.
//
// ---- PLY conventions of whitted ---------------------------------------------------------------
// Elements: `vertex` (x, y, z required; nx, ny, nz; red, green, blue, alpha as uchar 0-255 or
//   float 0-1; radius) and `face` (a list property vertex_indices or vertex_index; polygons are
//   fanned into triangles). Any other element, and any other property, is read past.
// Faces make one mesh of the vertices (normals where the file has them, else area-weighted;
//   colours linear, multiplying a glTF-style base colour of 1, so they show). A file without
//   faces is a point cloud: every vertex becomes a sphere of its radius, or of
//   LoadOptions::plySphereRadius (render --sphere-radius R) where the file has none (an error
//   without either). One grey diffuse material (kd 0.8); no camera (the renderer frames the
//   bounds), no light (a point light above the bounds, as glTF files without lights get).
// Types: char uchar short ushort int uint float double and their int8 .. float64 names.
// Malformed files (bad magic, unknown format or type, a property before its element, counts
// beyond what the file holds, a vertex index out of range, truncated data, bad numbers) are
// refused with a one-line error naming the line or the element.
// ---------------------------------------------------------------------------------------------
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "scene/scene_internal.h"
#include "util/memory.h"
#include "util/progress.h"

namespace whitted::scene_detail {
namespace {

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64 };

bool typeOf(const std::string& n, Type& t) {
  static const std::pair<const char*, Type> names[] = {
      {"char", Type::I8},   {"int8", Type::I8},     {"uchar", Type::U8},   {"uint8", Type::U8},
      {"short", Type::I16}, {"int16", Type::I16},   {"ushort", Type::U16}, {"uint16", Type::U16},
      {"int", Type::I32},   {"int32", Type::I32},   {"uint", Type::U32},   {"uint32", Type::U32},
      {"float", Type::F32}, {"float32", Type::F32}, {"double", Type::F64}, {"float64", Type::F64}};
  for (const auto& [name, type] : names)
    if (n == name) {
      t = type;
      return true;
    }
  return false;
}

size_t sizeOf(Type t) {
  switch (t) {
    case Type::I8:
    case Type::U8: return 1;
    case Type::I16:
    case Type::U16: return 2;
    case Type::I32:
    case Type::U32:
    case Type::F32: return 4;
    case Type::F64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::F32;
  bool list = false;
  Type countType = Type::U8;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> props;
  int find(const char* n) const {
    for (size_t i = 0; i < props.size(); ++i)
      if (props[i].name == n) return static_cast<int>(i);
    return -1;
  }
};

enum class Format { Ascii, Little, Big };

// Reads values one after the other from the body, in the file's format.
class Reader {
 public:
  Reader(const std::string& bytes, size_t at, Format f) : s_(bytes), at_(at), format_(f) {}

  double value(Type t, const std::string& what) {
    if (format_ == Format::Ascii) return asciiValue(what);
    size_t n = sizeOf(t);
    if (s_.size() - at_ < n) fail(what + ": the file ends early");
    unsigned char b[8];
    std::memcpy(b, s_.data() + at_, n);
    at_ += n;
    if (format_ == Format::Big) std::reverse(b, b + n);
    return decode(t, b);
  }
  size_t left() const { return s_.size() - at_; }
  // Binary: the value of type t at byte `offset` from the read position (no bounds check: the
  // caller checked the element's records fit), and moving the position on.
  double at(Type t, size_t offset) const {
    unsigned char b[8];
    size_t n = sizeOf(t);
    std::memcpy(b, s_.data() + at_ + offset, n);
    if (format_ == Format::Big) std::reverse(b, b + n);
    return decode(t, b);
  }
  void skip(size_t bytes) { at_ += bytes; }

 private:
  static double decode(Type t, const unsigned char* b) {
    switch (t) {
      case Type::I8: return static_cast<int8_t>(b[0]);
      case Type::U8: return b[0];
      case Type::I16: return get<int16_t>(b);
      case Type::U16: return get<uint16_t>(b);
      case Type::I32: return get<int32_t>(b);
      case Type::U32: return get<uint32_t>(b);
      case Type::F32: return get<float>(b);
      case Type::F64: return get<double>(b);
    }
    return 0.0;
  }
  template <class T>
  static double get(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return static_cast<double>(v);
  }
  double asciiValue(const std::string& what) {
    while (at_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[at_]))) ++at_;
    if (at_ >= s_.size()) fail(what + ": the file ends early");
    const char* b = s_.c_str() + at_;
    char* e = nullptr;
    double v = std::strtod(b, &e);
    if (e == b) {
      size_t n = 0;
      while (n < 12 && at_ + n < s_.size() && !std::isspace(static_cast<unsigned char>(b[n]))) ++n;
      fail(what + ": not a number ('" + std::string(b, n) + "')");
    }
    at_ += static_cast<size_t>(e - b);
    return v;
  }
  const std::string& s_;
  size_t at_;
  Format format_;
};

}  // namespace

Scene loadPlyBytes(const std::string& bytes, const SourceInfo& src, const LoadOptions& options) {
  (void)src;
  // ---- Header.
  size_t end = bytes.find("end_header");
  if (bytes.compare(0, 3, "ply") != 0 || end == std::string::npos)
    fail("not a PLY file (no 'ply' ... 'end_header')");
  size_t body = bytes.find('\n', end);
  if (body == std::string::npos) fail("the header's end_header line does not end");
  ++body;
  std::istringstream header(bytes.substr(0, end));
  std::string line;
  Format format = Format::Ascii;
  bool formatSeen = false;
  std::vector<Element> elements;
  int lineNo = 0;
  while (std::getline(header, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream in(line);
    std::string key;
    in >> key;
    const std::string at = "header line " + std::to_string(lineNo);
    if (key.empty() || key == "ply" || key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      std::string f, version;
      in >> f >> version;
      if (f == "ascii") format = Format::Ascii;
      else if (f == "binary_little_endian") format = Format::Little;
      else if (f == "binary_big_endian") format = Format::Big;
      else fail(at + ": unknown format '" + f + "'");
      if (version != "1.0") fail(at + ": format version '" + version + "', expected 1.0");
      formatSeen = true;
    } else if (key == "element") {
      Element e;
      long long n = -1;
      in >> e.name >> n;
      if (e.name.empty() || n < 0 || in.fail()) fail(at + ": expected 'element NAME COUNT'");
      if ((e.name == "vertex" || e.name == "face") &&
          std::any_of(elements.begin(), elements.end(), [&](const Element& o) { return o.name == e.name; }))
        fail(at + ": a second '" + e.name + "' element");
      if (static_cast<unsigned long long>(n) > kMaxElements)
        fail(at + ": " + std::to_string(n) + " " + e.name + " elements, more than whitted reads (" +
             std::to_string(kMaxElements) + ")");
      e.count = static_cast<size_t>(n);
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) fail(at + ": a property before any element");
      Property p;
      std::string t;
      in >> t;
      if (t == "list") {
        std::string ct, it;
        in >> ct >> it >> p.name;
        if (!typeOf(ct, p.countType) || !typeOf(it, p.type))
          fail(at + ": unknown list type in '" + line + "'");
        if (p.countType == Type::F32 || p.countType == Type::F64)
          fail(at + ": a list count must be an integer type");
        p.list = true;
      } else {
        in >> p.name;
        if (!typeOf(t, p.type)) fail(at + ": unknown property type '" + t + "'");
      }
      if (p.name.empty()) fail(at + ": a property without a name");
      elements.back().props.push_back(p);
    } else {
      fail(at + ": unknown header keyword '" + key + "'");
    }
  }
  if (!formatSeen) fail("the header has no format line");

  // ---- Body.
  Scene scene;
  OriginPlacer placer{scene};
  Reader r(bytes, body, format);
  Mesh mesh;
  mesh.name = "ply";
  std::vector<double> radii;
  std::vector<glm::dvec3> points;
  bool hasNormals = false, hasColors = false, hasRadius = false, hasFaces = false;
  // A point cloud (no faces) becomes spheres; each vertex's sphere, or false for a bad radius.
  const bool cloud = std::none_of(elements.begin(), elements.end(),
                                  [](const Element& e) { return e.name == "face" && e.count > 0; });
  if (cloud &&
      !std::any_of(elements.begin(), elements.end(),
                   [](const Element& e) { return e.name == "vertex" && e.find("radius") >= 0; }) &&
      !(options.plySphereRadius > 0.0f) &&
      std::any_of(elements.begin(), elements.end(),
                  [](const Element& e) { return e.name == "vertex" && e.count > 0; }))
    fail("a point cloud (no faces) whose vertices have no radius: give --sphere-radius R");
  auto sphereAt = [&](const glm::dvec3& p, double radius, Sphere& out) {
    out.center = placer.place(p);
    out.radius = static_cast<float>(radius);
    out.material = 0;
    return out.radius > 0.0f && std::isfinite(out.radius);
  };
  auto badRadius = [](size_t i, double radius) {
    fail("vertex " + std::to_string(i) + ": radius " + std::to_string(radius) + " must be > 0");
  };
  uint64_t records = 0;
  for (const Element& e : elements) records += e.count;
  progress::begin(progress::Step::Load, records);
  for (const Element& e : elements) {
    const std::string what = "element '" + e.name + "'";
    // A binary element of fixed-size properties must fit in what is left of the file.
    bool fixed = std::none_of(e.props.begin(), e.props.end(), [](const Property& p) { return p.list; });
    if (format != Format::Ascii && fixed) {
      size_t rec = 0;
      for (const Property& p : e.props) rec += sizeOf(p.type);
      if (rec > 0 && e.count > r.left() / rec)
        fail(what + ": " + std::to_string(e.count) + " records of " + std::to_string(rec) +
             " bytes, more than the file holds");
    }
    if (e.name == "vertex") {
      int ix = e.find("x"), iy = e.find("y"), iz = e.find("z");
      if (ix < 0 || iy < 0 || iz < 0) fail(what + ": needs x, y and z");
      int inx = e.find("nx"), iny = e.find("ny"), inz = e.find("nz");
      int ir = e.find("red"), ig = e.find("green"), ib = e.find("blue"), ia = e.find("alpha");
      int irad = e.find("radius");
      hasNormals = inx >= 0 && iny >= 0 && inz >= 0;
      hasColors = ir >= 0 && ig >= 0 && ib >= 0;
      hasRadius = irad >= 0;
      std::vector<double> v(e.props.size());
      // Binary records of fixed size: each property read in place at its offset (a 32 MB
      // point cloud of 2 M vertices loads in 480 ms instead of 800, with readFile in one read).
      std::vector<size_t> offset(e.props.size(), 0);
      size_t rec = 0;
      for (size_t k = 0; k < e.props.size(); ++k) offset[k] = rec, rec += sizeOf(e.props[k].type);
      const bool inPlace = format != Format::Ascii && fixed;
      if (inPlace && cloud && e.count > 0) {
        // A binary point cloud: its spheres decoded in place on every core, straight into the
        // scene (no array of points between: a 35M-sphere file's load held 32 bytes a sphere
        // more, and passed over them twice). The origin is placed by the first vertex.
        auto value = [&](size_t i, int k) {
          return r.at(e.props[size_t(k)].type, i * rec + offset[size_t(k)]);
        };
        auto radiusOf = [&](size_t i) {
          return irad >= 0 ? value(i, irad) : double(options.plySphereRadius);
        };
        placer.place({value(0, ix), value(0, iy), value(0, iz)});
        reserveHuge(scene.spheres, e.count);
        scene.spheres.resize(e.count);
        std::atomic<size_t> bad{e.count};
        parallelChunks(e.count, 0, size_t(1) << 16, [&](size_t b, size_t stop) {
          for (size_t i = b; i < stop; ++i)
            if (!sphereAt({value(i, ix), value(i, iy), value(i, iz)}, radiusOf(i), scene.spheres[i])) {
              size_t seen = bad.load();
              while (i < seen && !bad.compare_exchange_weak(seen, i)) {
              }
            }
          progress::advance(stop - b);
        });
        if (bad.load() < e.count) badRadius(bad.load(), radiusOf(bad.load()));
        r.skip(e.count * rec);
        continue;
      }
      // Huge pages for the large arrays: their first touches were a third of a 10M-sphere load.
      // A mesh's vertices are placed as they are read (the first fixes the origin, as it would
      // after the loop): no array of doubles between, 24 bytes a vertex at the load's peak.
      reserveHuge(points, cloud ? e.count : 0);
      reserveHuge(mesh.positions, cloud ? 0 : e.count);
      if (hasNormals) reserveHuge(mesh.normals, e.count);
      if (hasColors) reserveHuge(mesh.colors, e.count);
      if (hasRadius) reserveHuge(radii, e.count);
      for (size_t i = 0; i < e.count; ++i) {
        if ((i & 65535u) == 65535u) progress::advance(65536);
        if (inPlace) {
          for (size_t k = 0; k < e.props.size(); ++k) v[k] = r.at(e.props[k].type, offset[k]);
          r.skip(rec);
        }
        for (size_t k = 0; k < e.props.size() && !inPlace; ++k) {
          const Property& p = e.props[k];
          if (p.list) {  // read past a list on a vertex
            double n = r.value(p.countType, what);
            if (n < 0 || n > 1e6) fail(what + ": a list of " + std::to_string(n) + " items");
            for (long long j = 0; j < static_cast<long long>(n); ++j) r.value(p.type, what);
            continue;
          }
          v[k] = r.value(p.type, what + " " + std::to_string(i));
        }
        const glm::dvec3 p{v[size_t(ix)], v[size_t(iy)], v[size_t(iz)]};
        if (cloud) points.push_back(p);
        else mesh.positions.push_back(placer.place(p));
        if (hasNormals)
          mesh.normals.push_back(
              glm::vec3(float(v[size_t(inx)]), float(v[size_t(iny)]), float(v[size_t(inz)])));
        if (hasColors) {
          bool bytes8 = e.props[size_t(ir)].type == Type::U8;
          auto c = [&](int idx) {
            double x = idx < 0 ? (bytes8 ? 255.0 : 1.0) : v[size_t(idx)];
            return static_cast<float>(std::clamp(bytes8 ? x / 255.0 : x, 0.0, 1.0));
          };
          mesh.colors.push_back({c(ir), c(ig), c(ib), c(ia)});
        }
        if (hasRadius) radii.push_back(v[size_t(irad)]);
      }
    } else if (e.name == "face") {
      int il = e.find("vertex_indices");
      if (il < 0) il = e.find("vertex_index");
      if (il < 0 || !e.props[size_t(il)].list) fail(what + ": needs a list property vertex_indices");
      hasFaces = e.count > 0;
      reserveHuge(mesh.indices, e.count);  // (a triangle a face, the most common)
      const size_t vertices = mesh.positions.size();
      std::vector<uint32_t> poly;
      for (size_t i = 0; i < e.count; ++i) {
        if ((i & 65535u) == 65535u) progress::advance(65536);
        for (size_t k = 0; k < e.props.size(); ++k) {
          const Property& p = e.props[k];
          const std::string fw = what + " " + std::to_string(i);
          if (!p.list) {
            r.value(p.type, fw);
            continue;
          }
          double n = r.value(p.countType, fw);
          if (n < 0 || n > 1e6 || n != std::floor(n))
            fail(fw + ": a polygon of " + std::to_string(n) + " vertices");
          poly.clear();
          for (long long j = 0; j < static_cast<long long>(n); ++j) {
            double idx = r.value(p.type, fw);
            if (static_cast<int>(k) != il) continue;
            if (!(idx >= 0) || idx >= double(vertices) || idx != std::floor(idx))
              fail(fw + ": vertex index " + std::to_string(idx) + " out of range (" +
                   std::to_string(vertices) + " vertices)");
            poly.push_back(static_cast<uint32_t>(idx));
          }
          if (static_cast<int>(k) != il) continue;
          for (size_t j = 1; j + 1 < poly.size(); ++j) {
            if (mesh.indices.size() >= kMaxElements) fail(what + ": too many triangles");
            mesh.indices.push_back({poly[0], poly[j], poly[j + 1]});
          }
        }
      }
    } else {
      for (size_t i = 0; i < e.count; ++i)
        for (const Property& p : e.props) {
          if (!p.list) {
            r.value(p.type, what);
            continue;
          }
          double n = r.value(p.countType, what);
          if (n < 0 || n > 1e6) fail(what + ": a list of " + std::to_string(n) + " items");
          for (long long j = 0; j < static_cast<long long>(n); ++j) r.value(p.type, what);
        }
    }
  }
  if (points.empty() && mesh.positions.empty() && scene.spheres.empty()) fail("no vertices");

  Material m;
  m.name = "ply";
  m.kd = glm::vec3(0.8f);
  if (hasFaces && hasColors) {  // vertex colours multiply a glTF-style base colour (docs/MODEL.md, "glTF")
    m.pbr = true;
    m.gltf.baseColor = glm::vec4(1.0f);
    m.gltf.metallic = 0.0f;
    m.gltf.roughness = 1.0f;
    m.gltf.doubleSided = true;
    m.phong = 1.0f;
  }
  scene.materials.push_back(m);
  if (hasFaces) {
    if (!hasColors) mesh.colors.clear();
    // Normals where the file has none, averaged over the triangles that share each vertex; but a
    // soup, where no vertex is shared, gets none: each would be its own face's normal, which
    // the renderer takes without storing it (a 64-byte shading record a triangle, on the host
    // and on the device: 10^7 random triangles, docs/scaling.md).
    bool shared = false;
    if (mesh.normals.empty()) {
      std::vector<uint8_t> used(mesh.positions.size(), 0);
      for (const glm::uvec3& t : mesh.indices)
        for (int k = 0; k < 3 && !shared; ++k) shared = used[t[k]]++ != 0;
    }
    fixNormals(mesh, shared);
    scene.meshes.push_back(std::move(mesh));
  } else {
    // (A binary cloud's spheres are made as it is read, above; an ASCII one's here.)
    if (scene.spheres.empty()) {
      reserveHuge(scene.spheres, points.size());
      for (size_t i = 0; i < points.size(); ++i) {
        double radius = hasRadius ? radii[i] : double(options.plySphereRadius);
        scene.spheres.emplace_back();
        if (!sphereAt(points[i], radius, scene.spheres.back())) badRadius(i, radius);
      }
    }
  }
  // A light above the bounds, towards +z (the side the renderer's framing looks from).
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const Mesh& me : scene.meshes)
    for (const glm::vec3& p : me.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  for (const Sphere& s : scene.spheres)
    lo = glm::min(lo, s.center - s.radius), hi = glm::max(hi, s.center + s.radius);
  glm::vec3 c = 0.5f * (lo + hi);
  float e = std::max(0.5f * glm::length(hi - lo), 1e-6f);
  Light l;
  l.position = c + glm::vec3(0.0f, 1.5f * e, e);
  scene.lights.push_back(l);
  return scene;
}

}  // namespace whitted::scene_detail
