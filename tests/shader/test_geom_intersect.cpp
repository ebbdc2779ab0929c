// Device intersection functions (shaders/lib/intersect.glsl) against their CPU references
// (src/ref/geometry.cpp) over random and hand-picked inputs, plus CPU checks of the references
// against independent double-precision computations.
//
// Tolerances. Both sides run the same float expressions in the same order with contraction
// off (`precise` on the device), so on an IEEE device (lavapipe) results are bit-identical;
// a conformant Vulkan device may use 2.5-ULP division and a less exact sqrt. We therefore
// accept t within 1e-6 relative (about 8 ULP) and barycentrics within 1e-6 absolute, and a
// hit/miss disagreement only on at most 0.01% of the inputs (rays that pass within rounding
// of an edge or graze a sphere: one ULP of division changes the decision there).
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <tuple>
#include <vector>

#include "harness.h"
#include "ref/geometry.h"

namespace {

using ShaderGeom = whitted::test::GpuTest;
using glm::vec3;
using glm::vec4;
namespace ref = whitted::ref;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kDenorm = 1e-40f;
constexpr float kBig = 3.0e38f;

struct Rng {
  std::mt19937 gen;
  explicit Rng(uint32_t seed) : gen(seed) {}
  float uni(float a, float b) { return std::uniform_real_distribution<float>(a, b)(gen); }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(gen); }
  vec3 inBox(float h) { return {uni(-h, h), uni(-h, h), uni(-h, h)}; }
  vec3 dir() {
    std::normal_distribution<float> g;
    for (;;) {
      vec3 d(g(gen), g(gen), g(gen));
      float l = glm::length(d);
      if (l > 1e-3f) return d / l;
    }
  }
};

// Hit/miss disagreements allowed: 0.01% of the inputs (at least 1 when there are >= 5000).
size_t allowedFlips(size_t n) { return n / 10000; }

bool relClose(float a, float b, float rel) { return whitted::test::near(a, b, rel, 1e-30f); }

bool allFinite(vec4 v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
}

// ---------------------------------------------------------------- slab test
struct SlabIn {
  vec4 origin;  // w tMin
  vec4 dir;     // w tMax
  vec4 bmin;
  vec4 bmax;
};

vec4 slabRef(const SlabIn& v) {
  ref::RayInfo r = ref::makeRay(vec3(v.origin), vec3(v.dir));
  float tn = 0.0f, tf = 0.0f;
  bool hit = r.valid && ref::intersectAabb(r, vec3(v.bmin), vec3(v.bmax), v.origin.w, v.dir.w, tn, tf);
  return hit ? vec4(1.0f, tn, tf, 0.0f) : vec4(0.0f);
}

// Exact (double) slab test of the float ray with IEEE semantics for zero components (a
// parallel ray is inside the slab iff its origin is in the closed interval). Returns whether
// the ray meets the box on an interval of positive length within [tMin, tMax].
bool slabExact(const SlabIn& v, double& tn, double& tf) {
  tn = v.origin.w;
  tf = v.dir.w;
  for (int k = 0; k < 3; ++k) {
    double o = v.origin[k], d = v.dir[k], lo = v.bmin[k], hi = v.bmax[k];
    if (d == 0.0) {
      if (o < lo || o > hi) return false;
      continue;
    }
    double a = (lo - o) / d, b = (hi - o) / d;
    if (a > b) std::swap(a, b);
    tn = std::max(tn, a);
    tf = std::min(tf, b);
  }
  return tn < tf;
}

std::vector<SlabIn> slabInputs() {
  Rng rng(1234);
  std::vector<SlabIn> in;
  auto box = [&](float h, float ext) {
    vec3 c = rng.inBox(h);
    vec3 e(rng.uni(0.0f, ext), rng.uni(0.0f, ext), rng.uni(0.0f, ext));
    return std::pair<vec3, vec3>(c - e, c + e);
  };
  // Random rays and boxes, at unit scale and far from the origin.
  for (int i = 0; i < 24000; ++i) {
    float s = (i % 3 == 0) ? 1e6f : (i % 3 == 1 ? 1.0f : 1e-3f);
    auto [lo, hi] = box(10.0f * s, 5.0f * s);
    vec3 o = rng.inBox(20.0f * s);
    vec3 d = (i % 2) ? rng.dir() : glm::normalize(0.5f * (lo + hi) + rng.inBox(3.0f * s) - o);
    float tMin = (i % 5 == 0) ? rng.uni(0.0f, 10.0f * s) : 0.0f;
    float tMax = (i % 7 == 0) ? rng.uni(0.0f, 40.0f * s) : kBig;
    in.push_back({vec4(o, tMin), vec4(d, tMax), vec4(lo, 0.0f), vec4(hi, 0.0f)});
  }
  // Axis-parallel rays (zero and signed-zero components), origins on box faces and edges.
  for (int i = 0; i < 8000; ++i) {
    vec3 lo(-1.0f), hi(1.0f);
    if (i % 2) std::tie(lo, hi) = box(4.0f, 2.0f);
    vec3 o = rng.inBox(3.0f);
    int axisOnFace = rng.pick(3);
    o[axisOnFace] = (i % 4 < 2) ? lo[axisOnFace] : hi[axisOnFace];
    vec3 d(0.0f);
    int along = rng.pick(3);
    d[along] = (i % 3 == 0) ? -1.0f : 1.0f;
    if (i % 5 == 0) d[(along + 1) % 3] = -0.0f;
    if (i % 7 == 0) d[(along + 1) % 3] = (i % 2) ? kDenorm : -kDenorm;
    if (i % 11 == 0) {  // two non-zero components
      d[(along + 2) % 3] = 0.5f;
      d = glm::normalize(d);
    }
    in.push_back({vec4(o, 0.0f), vec4(d, kBig), vec4(lo, 0.0f), vec4(hi, 0.0f)});
  }
  // Inverted (empty) boxes: never entered.
  for (int i = 0; i < 1000; ++i) {
    vec3 lo(ref::kEmptyBoxMin), hi(ref::kEmptyBoxMax);
    in.push_back({vec4(rng.inBox(1e4f), (i % 2) ? -kBig : 0.0f), vec4(rng.dir(), kBig), vec4(lo, 0.0f),
                  vec4(hi, 0.0f)});
  }
  // NaN and Inf rays: a miss.
  const float bad[] = {kNaN, kInf, -kInf};
  for (int i = 0; i < 600; ++i) {
    SlabIn v{vec4(rng.inBox(1.0f), 0.0f), vec4(rng.dir(), kBig), vec4(-1, -1, -1, 0), vec4(1, 1, 1, 0)};
    if (i % 2) v.origin[rng.pick(3)] = bad[i % 3];
    else v.dir[rng.pick(3)] = bad[i % 3];
    in.push_back(v);
  }
  in.push_back({vec4(0.0f), vec4(0.0f, 0.0f, 0.0f, kBig), vec4(-1, -1, -1, 0), vec4(1, 1, 1, 0)});
  return in;
}

TEST_F(ShaderGeom, SlabTestMatchesReferenceAndIsConservative) {
  auto in = slabInputs();
  auto dev = whitted::test::runShader<SlabIn, vec4>("test_geom_slab", in);
  size_t flips = 0, bad = 0, lost = 0, nanOut = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    vec4 cpu = slabRef(in[i]);
    if (!allFinite(dev[i])) ++nanOut;
    if ((dev[i].x != 0) != (cpu.x != 0)) {
      ++flips;
      continue;
    }
    if (cpu.x != 0 && (!relClose(dev[i].y, cpu.y, 1e-6f) || !relClose(dev[i].z, cpu.z, 1e-6f))) {
      if (++bad <= 5)
        ADD_FAILURE() << "slab t mismatch at " << i << " " << whitted::test::words(in[i]) << " dev "
                      << whitted::test::words(dev[i]) << " cpu " << whitted::test::words(cpu);
    }
    // Conservative: every box the exact ray crosses on an interval of positive length is
    // entered, on both sides.
    double tn = 0.0, tf = 0.0;
    bool finiteIn = allFinite(in[i].origin) && std::isfinite(in[i].dir.x) && std::isfinite(in[i].dir.y) &&
                    std::isfinite(in[i].dir.z) && vec3(in[i].dir) != vec3(0.0f);
    // (Entries beyond t = 2^40, only reachable through a tiny direction component, are out of
    // scope: see ref::kSlabBias.)
    if (finiteIn && in[i].bmin.x <= in[i].bmax.x && slabExact(in[i], tn, tf) && tn < 1e12 &&
        (cpu.x == 0 || dev[i].x == 0)) {
      if (++lost <= 5) ADD_FAILURE() << "box lost at " << i << " " << whitted::test::words(in[i]);
    }
  }
  EXPECT_LE(flips, allowedFlips(in.size()));
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(lost, 0u);
  EXPECT_EQ(nanOut, 0u);
  // Specific cases: empty boxes and NaN/Inf rays are misses.
  for (size_t i = 32000; i < in.size(); ++i) EXPECT_EQ(dev[i].x, 0.0f) << "input " << i;
}

// ---------------------------------------------------------------- triangles
struct TriIn {
  vec4 origin;  // w tMin
  vec4 dir;     // w tMax
  vec4 p0, p1, p2;
};

vec4 triRef(const TriIn& v) {
  ref::RayInfo r = ref::makeRay(vec3(v.origin), vec3(v.dir));
  float t;
  glm::vec2 uv;
  bool hit = ref::intersectTriangle(r, vec3(v.p0), vec3(v.p1), vec3(v.p2), v.origin.w, v.dir.w, t, uv);
  return vec4(hit ? 1.0f : 0.0f, t, uv);
}

std::vector<TriIn> triangleInputs() {
  Rng rng(99);
  std::vector<TriIn> in;
  auto tri = [&](float s, vec3 at) {
    return std::array<vec3, 3>{at + rng.inBox(s), at + rng.inBox(s), at + rng.inBox(s)};
  };
  auto point = [&](const std::array<vec3, 3>& p, float spread) {
    float a = rng.uni(-spread, 1.0f + spread), b = rng.uni(-spread, 1.0f + spread);
    return p[0] + a * (p[1] - p[0]) + b * (p[2] - p[0]);
  };
  // Random rays aimed at (and around) random triangles at several scales.
  for (int i = 0; i < 30000; ++i) {
    float s = std::pow(10.0f, static_cast<float>(i % 7) - 3.0f);  // 1e-3 .. 1e3
    vec3 at = (i % 4 == 0) ? rng.inBox(1e5f) : rng.inBox(2.0f * s);
    auto p = tri(s, at);
    vec3 o = at + rng.inBox(5.0f * s);
    vec3 d = glm::normalize(point(p, 0.3f) - o);
    float tMax = (i % 9 == 0) ? rng.uni(0.0f, 8.0f * s) : kBig;
    in.push_back({vec4(o, 0.0f), vec4(d, tMax), vec4(p[0], 0), vec4(p[1], 0), vec4(p[2], 0)});
  }
  // Grazing and normal incidence on a triangle in z = 0.
  for (int i = 0; i < 6000; ++i) {
    std::array<vec3, 3> p{vec3(-1, -1, 0), vec3(1, -1, 0), vec3(0, 1, 0)};
    vec3 target = point(p, 0.1f);
    vec3 d;
    if (i % 2) {
      d = vec3(0, 0, (i % 4 == 1) ? -1.0f : 1.0f);
    } else {
      float elev = std::pow(10.0f, rng.uni(-7.0f, -1.0f));  // grazing angle in radians
      float az = rng.uni(0.0f, 6.2831853f);
      d = glm::normalize(vec3(std::cos(az), std::sin(az), -elev));
    }
    vec3 o = target - rng.uni(0.1f, 10.0f) * d;
    in.push_back({vec4(o, 0.0f), vec4(d, kBig), vec4(p[0], 0), vec4(p[1], 0), vec4(p[2], 0)});
  }
  // Directions with zero, signed-zero and denormal components.
  for (int i = 0; i < 4000; ++i) {
    auto p = tri(1.0f, vec3(0.0f));
    vec3 d(0.0f);
    d[rng.pick(3)] = (i % 2) ? 1.0f : -1.0f;
    for (int k = 0; k < 3; ++k)
      if (d[k] == 0.0f) d[k] = (i % 3 == 0) ? kDenorm : ((i % 3 == 1) ? -0.0f : -kDenorm);
    vec3 target = point(p, 0.2f);
    vec3 o = target - rng.uni(1.0f, 3.0f) * d;
    in.push_back({vec4(o, 0.0f), vec4(d, kBig), vec4(p[0], 0), vec4(p[1], 0), vec4(p[2], 0)});
  }
  // Degenerate triangles and NaN/Inf rays or vertices. A triangle collapsed to a point and any
  // NaN/Inf input must miss. A segment (collinear vertices) can be "hit" near its line: the
  // ray shear rounds the vertices off the line (primsFromScene drops such triangles).
  const float bad[] = {kNaN, kInf, -kInf};
  for (int i = 0; i < 900; ++i) {
    auto p = tri(1.0f, vec3(0.0f));
    if (i % 3 == 0) p[1] = p[2] = p[0];
    if (i % 3 == 1) p[2] = p[0] + 0.5f * (p[1] - p[0]);
    vec3 o = rng.inBox(3.0f);
    TriIn v{vec4(o, 0.0f), vec4(glm::normalize(p[0] - o), kBig), vec4(p[0], 0), vec4(p[1], 0), vec4(p[2], 0)};
    if (i % 3 == 2) {
      int which = rng.pick(5);
      vec4* f[] = {&v.origin, &v.dir, &v.p0, &v.p1, &v.p2};
      (*f[which])[rng.pick(3)] = bad[i % 3 == 2 ? rng.pick(3) : 0];
    }
    in.push_back(v);
  }
  return in;
}

TEST_F(ShaderGeom, WatertightTriangleMatchesReference) {
  auto in = triangleInputs();
  auto dev = whitted::test::runShader<TriIn, vec4>("test_geom_triangle", in);
  size_t flips = 0, bad = 0, hits = 0, nanOut = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    vec4 cpu = triRef(in[i]);
    if (!allFinite(dev[i])) ++nanOut;
    if ((dev[i].x != 0) != (cpu.x != 0)) {
      ++flips;
      continue;
    }
    if (cpu.x == 0) continue;
    ++hits;
    if (!relClose(dev[i].y, cpu.y, 1e-6f) || std::fabs(dev[i].z - cpu.z) > 1e-6f ||
        std::fabs(dev[i].w - cpu.w) > 1e-6f) {
      if (++bad <= 5)
        ADD_FAILURE() << "triangle mismatch at " << i << " " << whitted::test::words(in[i]) << " dev "
                      << whitted::test::words(dev[i]) << " cpu " << whitted::test::words(cpu);
    }
  }
  EXPECT_LE(flips, allowedFlips(in.size()));
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(nanOut, 0u);
  EXPECT_GT(hits, in.size() / 6);  // the inputs exercise hits, not only misses
  // Point-degenerate triangles, NaN and Inf: always a miss.
  for (size_t i = in.size() - 900; i < in.size(); ++i) {
    if ((i - (in.size() - 900)) % 3 != 1) {
      EXPECT_EQ(dev[i].x, 0.0f) << "input " << i;
    }
  }
}

// The reference itself against a double-precision ray/plane/barycentric computation (Moller
// and Trumbore 1997): the same decision away from the edges (1e-4 in barycentrics) and t to
// 2e-6 / |cos| relative, the conditioning of a ray/plane distance at incidence cosine cos
// with float inputs (a few ULP of the coordinates, amplified by 1 / |cos|).
TEST(ShaderGeomCpu, TriangleReferenceAgreesWithDouble) {
  auto in = triangleInputs();
  in.resize(in.size() - 900);  // degenerate and non-finite ones have no double answer
  size_t checked = 0, bad = 0;
  for (const TriIn& v : in) {
    glm::dvec3 o(vec3(v.origin)), d(vec3(v.dir)), a(vec3(v.p0)), b(vec3(v.p1)), c(vec3(v.p2));
    if (!std::isfinite(o.x + o.y + o.z + d.x + d.y + d.z + a.x + a.y + a.z + b.x + b.y + b.z + c.x + c.y +
                       c.z))
      continue;
    glm::dvec3 e1 = b - a, e2 = c - a, pv = glm::cross(d, e2);
    double det = glm::dot(e1, pv);
    if (std::fabs(det) < 1e-12 * glm::length(e1) * glm::length(e2)) continue;
    glm::dvec3 tv = o - a;
    double u = glm::dot(tv, pv) / det;
    glm::dvec3 qv = glm::cross(tv, e1);
    double w = glm::dot(d, qv) / det, t = glm::dot(e2, qv) / det;
    double cosI = std::fabs(glm::dot(glm::normalize(glm::cross(e1, e2)), glm::normalize(d)));
    if (cosI < 1e-3) continue;
    double margin = 1e-4;
    bool inside = u > margin && w > margin && u + w < 1 - margin && t > 1e-4 * glm::length(tv) &&
                  t < v.dir.w * (1 - 1e-6);
    bool outside = u < -margin || w < -margin || u + w > 1 + margin || t < 0;
    vec4 r = triRef(v);
    ++checked;
    if ((inside && (r.x == 0 || std::fabs(r.y - t) > (2e-6 / cosI) * t)) || (outside && r.x != 0)) {
      if (++bad <= 5)
        ADD_FAILURE() << "double disagrees: " << whitted::test::words(v) << " t " << t << " u " << u << " w "
                      << w << " ref " << whitted::test::words(r);
    }
  }
  EXPECT_EQ(bad, 0u);
  EXPECT_GT(checked, in.size() / 2);
}

// ---------------------------------------------------------------- spheres
struct SphereIn {
  vec4 origin;  // w tMin
  vec4 dir;     // w tMax
  vec4 center;  // w radius
};
struct SphereOut {
  vec4 hitT;
  vec4 point;
};

SphereOut sphereRef(const SphereIn& v) {
  float t;
  bool hit =
      ref::intersectSphere(vec3(v.origin), vec3(v.dir), vec3(v.center), v.center.w, v.origin.w, v.dir.w, t);
  SphereOut o;
  o.hitT = vec4(hit ? 1.0f : 0.0f, t, 0.0f, 0.0f);
  o.point =
      vec4(hit ? ref::sphereHitPoint(vec3(v.origin), vec3(v.dir), t, vec3(v.center), v.center.w) : vec3(0.0f),
           0.0f);
  return o;
}

// Double-precision nearest root in (tMin, tMax) of the float ray and sphere (the same robust
// form, in double, which is exact enough for every case here). closest: distance of the
// ray's line from the centre over the radius (1 = tangent).
bool sphereDouble(const SphereIn& v, double& t, double& closest) {
  glm::dvec3 o(vec3(v.origin)), d(vec3(v.dir)), c(vec3(v.center));
  double r = v.center.w;
  glm::dvec3 f = o - c;
  double a = glm::dot(d, d), b = glm::dot(f, d);
  glm::dvec3 l = f - (b / a) * d;
  closest = glm::length(l) / r;
  double disc = a * (r * r - glm::dot(l, l));
  if (disc < 0) return false;
  double q = -(b + std::copysign(std::sqrt(disc), b));
  double t0 = (glm::dot(f, f) - r * r) / q, t1 = q / a;
  if (t0 > t1) std::swap(t0, t1);
  if (t0 > v.origin.w && t0 < v.dir.w) {
    t = t0;
    return true;
  }
  if (t1 > v.origin.w && t1 < v.dir.w) {
    t = t1;
    return true;
  }
  return false;
}

std::vector<SphereIn> sphereInputs(size_t& farBegin) {
  Rng rng(7);
  std::vector<SphereIn> in;
  // Random spheres at unit scale, rays aimed near them; some origins inside.
  for (int i = 0; i < 16000; ++i) {
    vec3 c = rng.inBox(3.0f);
    float r = rng.uni(0.05f, 2.0f);
    vec3 o = (i % 6 == 0) ? c + 0.5f * r * rng.dir() : rng.inBox(8.0f);
    vec3 d = (i % 2) ? rng.dir() : glm::normalize(c + rng.inBox(1.3f * r) - o);
    if (i % 13 == 0) d *= rng.uni(0.1f, 10.0f);  // non-unit directions
    float tMax = (i % 10 == 0) ? rng.uni(0.0f, 10.0f) : kBig;
    in.push_back({vec4(o, 0.0f), vec4(d, tMax), vec4(c, r)});
  }
  farBegin = in.size();
  // Far from the world origin: tiny spheres seen from nearby, unit spheres from the origin.
  for (int i = 0; i < 12000; ++i) {
    vec3 c = 1e6f * rng.dir();
    float r;
    vec3 o;
    if (i % 2) {
      r = 1e-4f;
      o = c + rng.uni(0.01f, 10.0f) * 1e-2f * rng.dir();
    } else {
      r = rng.uni(1.0f, 100.0f);
      o = (i % 4 == 0) ? vec3(0.0f) : rng.inBox(10.0f);
    }
    vec3 d = glm::normalize(c + rng.inBox(0.8f * r) - o);
    in.push_back({vec4(o, 0.0f), vec4(d, kBig), vec4(c, r)});
  }
  // NaN / Inf: misses.
  const float bad[] = {kNaN, kInf, -kInf};
  for (int i = 0; i < 600; ++i) {
    SphereIn v{vec4(rng.inBox(4.0f), 0.0f), vec4(rng.dir(), kBig), vec4(rng.inBox(1.0f), 1.0f)};
    vec4* f[] = {&v.origin, &v.dir, &v.center};
    (*f[i % 3])[i % 4 == 3 && i % 3 == 2 ? 3 : rng.pick(3)] = bad[rng.pick(3)];
    in.push_back(v);
  }
  return in;
}

TEST_F(ShaderGeom, SphereMatchesReferenceAndDouble) {
  size_t farBegin = 0;
  auto in = sphereInputs(farBegin);
  auto dev = whitted::test::runShader<SphereIn, SphereOut>("test_geom_sphere", in);
  size_t flips = 0, bad = 0, badDouble = 0, farHits = 0, nanOut = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    SphereOut cpu = sphereRef(in[i]);
    if (!allFinite(dev[i].hitT) || !allFinite(dev[i].point)) ++nanOut;
    if ((dev[i].hitT.x != 0) != (cpu.hitT.x != 0)) {
      ++flips;
      continue;
    }
    if (cpu.hitT.x != 0 && !relClose(dev[i].hitT.y, cpu.hitT.y, 1e-6f)) {
      if (++bad <= 5)
        ADD_FAILURE() << "sphere mismatch at " << i << " " << whitted::test::words(in[i]) << " dev "
                      << whitted::test::words(dev[i]) << " cpu " << whitted::test::words(cpu);
    }
    // Against double precision: the same decision unless the ray grazes (closest approach
    // within 1e-3 of the radius), and t to 1e-5 relative.
    double td = 0.0, closest = 0.0;
    if (!std::isfinite(in[i].origin.x + in[i].origin.y + in[i].origin.z + in[i].dir.x + in[i].dir.y +
                       in[i].dir.z + in[i].center.x + in[i].center.y + in[i].center.z + in[i].center.w))
      continue;
    bool hd = sphereDouble(in[i], td, closest);
    if (std::fabs(closest - 1.0) < 1e-3) continue;
    bool ok = hd == (cpu.hitT.x != 0) && (!hd || std::fabs(cpu.hitT.y - td) <= 1e-5 * td);
    if (hd && i >= farBegin) ++farHits;
    if (!ok && ++badDouble <= 5)
      ADD_FAILURE() << "double disagrees at " << i << " " << whitted::test::words(in[i]) << " cpu "
                    << whitted::test::words(cpu) << " double t " << td;
  }
  EXPECT_LE(flips, allowedFlips(in.size()));
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(badDouble, 0u);
  EXPECT_EQ(nanOut, 0u);
  EXPECT_GT(farHits, 4000u);
  for (size_t i = in.size() - 600; i < in.size(); ++i) EXPECT_EQ(dev[i].hitT.x, 0.0f) << i;
}

// ---------------------------------------------------------------- soft-shadow terms
struct ShadowIn {
  vec4 origin;  // w dL
  vec4 dir;     // w rL
  vec4 p0;      // w kind (1 sphere)
  vec4 p1;      // w sphere radius
  vec4 p2;
};

float shadowRef(const ShadowIn& v) {
  if (v.p0.w == 1.0f)
    return ref::sphereShadowTerm(vec3(v.origin), vec3(v.dir), v.origin.w, v.dir.w, vec3(v.p0), v.p1.w);
  ref::RayInfo r = ref::makeRay(vec3(v.origin), vec3(v.dir));
  return ref::triangleShadowTerm(r, v.origin.w, v.dir.w, vec3(v.p0), vec3(v.p1), vec3(v.p2));
}

std::vector<ShadowIn> shadowInputs() {
  Rng rng(4242);
  std::vector<ShadowIn> in;
  for (int i = 0; i < 20000; ++i) {
    vec3 p = rng.inBox(2.0f);
    vec3 light = vec3(0.0f, 10.0f, 0.0f) + rng.inBox(3.0f);
    float dL = glm::length(light - p);
    vec3 d = (light - p) / dL;
    float rL = (i % 10 == 0) ? 0.0f : rng.uni(0.01f, 2.0f);
    ShadowIn v{vec4(p, dL), vec4(d, rL), vec4(0.0f), vec4(0.0f), vec4(0.0f)};
    // An occluder near the segment.
    vec3 at = p + rng.uni(-0.2f, 1.2f) * dL * d + rng.inBox(0.6f);
    if (i % 2) {
      float R = rng.uni(0.05f, 0.5f);
      if (i % 17 == 1) at = p + rng.uni(0.0f, 0.9f) * R * rng.dir();  // p inside the occluder
      v.p0 = vec4(at, 1.0f);
      v.p1 = vec4(0.0f, 0.0f, 0.0f, R);
    } else {
      float s = rng.uni(0.1f, 1.0f);
      v.p0 = vec4(at + rng.inBox(s), 0.0f);
      v.p1 = vec4(at + rng.inBox(s), 0.0f);
      v.p2 = vec4(at + rng.inBox(s), 0.0f);
      if (i % 50 == 0) {  // a triangle containing the ray direction: parallel case
        v.p0 = vec4(p + 0.5f * d, 0.0f);
        v.p1 = vec4(p + 0.8f * d, 0.0f);
        v.p2 = vec4(p + 0.6f * d + glm::normalize(glm::cross(d, vec3(1, 0, 0))), 0.0f);
      }
    }
    in.push_back(v);
  }
  // NaN/Inf rays: defined (1, no occlusion), never NaN.
  for (int i = 0; i < 200; ++i) {
    ShadowIn v = in[static_cast<size_t>(i)];
    v.origin[rng.pick(3)] = (i % 2) ? kNaN : kInf;
    in.push_back(v);
  }
  return in;
}

TEST_F(ShaderGeom, SoftShadowTermsMatchReference) {
  auto in = shadowInputs();
  auto dev = whitted::test::runShader<ShadowIn, vec4>("test_geom_shadow", in);
  size_t bad = 0, penumbra = 0, dark = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    float cpu = shadowRef(in[i]);
    EXPECT_TRUE(cpu >= 0.0f && cpu <= 1.0f) << i;
    if (cpu > 0.0f && cpu < 1.0f) ++penumbra;
    if (cpu == 0.0f) ++dark;
    if (!(std::fabs(dev[i].x - cpu) <= 1e-5f)) ++bad;
  }
  // s is continuous in every input except at the hit/miss decision of the watertight test and
  // the parallel cutoff; 1e-5 absolute with the flip allowance.
  EXPECT_LE(bad, allowedFlips(in.size()));
  EXPECT_GT(penumbra, 1000u);
  EXPECT_GT(dark, 1000u);
  for (size_t i = in.size() - 200; i < in.size(); ++i) EXPECT_EQ(dev[i].x, 1.0f) << i;
}

// The sphere term against an independent double-precision transcription of docs/MODEL.md.
TEST(ShaderGeomCpu, SphereShadowTermIsTheModelFormula) {
  auto in = shadowInputs();
  size_t checked = 0;
  for (const ShadowIn& v : in) {
    if (v.p0.w != 1.0f || !std::isfinite(v.origin.x + v.origin.y + v.origin.z)) continue;
    glm::dvec3 p(vec3(v.origin)), d(vec3(v.dir)), c(vec3(v.p0));
    double dL = v.origin.w, rL = v.dir.w, R = v.p1.w, s;
    glm::dvec3 cp = c - p;
    double t0 = glm::dot(cp, d);
    if (glm::length(cp) < R) {
      s = glm::length(p + dL * d - c) < R ? 1.0 : 0.0;
    } else if (t0 <= 0 || t0 >= dL) {
      s = 1.0;
    } else {
      double b = rL * t0 / dL, dd = glm::length(t0 * d - cp);
      if (dd < R) s = 0.0;
      else if (dd > R + b) s = 1.0;
      else {
        double tau = (dd - R) / b;
        s = 3 * tau * tau - 2 * tau * tau * tau;
      }
    }
    ++checked;
    EXPECT_NEAR(shadowRef(v), s, 1e-4) << whitted::test::words(v);
  }
  EXPECT_GT(checked, 9000u);
}

}  // namespace
