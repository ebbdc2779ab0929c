// CPU references of shaders/lib/intersect.glsl and shaders/lib/offset.glsl. Every expression
// is written in the same order as its GLSL twin (which is marked `precise` so the device does
// not fuse or reassociate); ISO C++ mode compiles with -ffp-contract=off, so neither side
// contracts a*b+c into an FMA. Keep the two files in step.
#include "ref/geometry.h"

#include <cmath>
#include <cstring>

namespace whitted::ref {

namespace {

// Dot product in the fixed order (x + y) + z used on both sides.
float dot3(glm::vec3 a, glm::vec3 b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }

glm::vec3 cross3(glm::vec3 a, glm::vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// Finite check by ordered comparison: false for NaN and for +-inf.
bool finite3(glm::vec3 v) {
  const float big = 3.4e38f;
  return std::fabs(v.x) < big && std::fabs(v.y) < big && std::fabs(v.z) < big;
}

float flushDenormal(float x) { return std::fabs(x) < 1.17549435e-38f ? 0.0f : x; }

float guardTiny(float x) { return std::fabs(x) < kTinyDir ? kTinyDir : x; }

// Squared distance from x to the segment [a, b] (Ericson 2005, "Real-Time Collision
// Detection", 5.1.2).
float segmentDistance2(glm::vec3 x, glm::vec3 a, glm::vec3 b) {
  glm::vec3 ab = b - a;
  glm::vec3 ax = x - a;
  float l2 = dot3(ab, ab);
  float s = 0.0f;
  if (l2 > 0.0f) {
    s = dot3(ax, ab) / l2;
    s = s < 0.0f ? 0.0f : s;
    s = s > 1.0f ? 1.0f : s;
  }
  glm::vec3 v = ax - s * ab;
  return dot3(v, v);
}

// 3 tau^2 - 2 tau^3 (docs/MODEL.md), evaluated as tau^2 (3 - 2 tau).
float smoothTau(float tau) { return tau * tau * (3.0f - 2.0f * tau); }

}  // namespace

glm::vec3 permuteToRay(glm::vec3 v, uint32_t kz) {
  if (kz == 0u) return {v.y, v.z, v.x};
  if (kz == 1u) return {v.z, v.x, v.y};
  return v;
}

RayInfo makeRay(glm::vec3 origin, glm::vec3 dir) {
  RayInfo r;
  // Denormal direction components are flushed so that host and device (which may flush them
  // itself) see the same ray.
  dir = glm::vec3(flushDenormal(dir.x), flushDenormal(dir.y), flushDenormal(dir.z));
  r.origin = origin;
  r.dir = dir;
  glm::vec3 ad(std::fabs(dir.x), std::fabs(dir.y), std::fabs(dir.z));
  r.kz = (ad.x >= ad.y && ad.x >= ad.z) ? 0u : (ad.y >= ad.z ? 1u : 2u);
  glm::vec3 dp = permuteToRay(dir, r.kz);
  r.valid = finite3(origin) && finite3(dir) && dp.z != 0.0f;
  if (!r.valid) return r;
  r.shear = glm::vec3(dp.x / dp.z, dp.y / dp.z, 1.0f / dp.z);
  r.invDir = glm::vec3(1.0f / guardTiny(dir.x), 1.0f / guardTiny(dir.y), 1.0f / guardTiny(dir.z));
  for (int k = 0; k < 3; ++k) r.slabBias[k] = std::fabs(dir[k]) < kTinyDir ? kSlabBias : 0.0f;
  return r;
}

bool intersectAabb(const RayInfo& ray, glm::vec3 bmin, glm::vec3 bmax, float tMin, float tMax, float& tNear,
                   float& tFar) {
  const glm::vec3& invDir = ray.invDir;
  // The near plane of each slab is chosen by the sign of the direction (not by comparing the
  // two distances), so an inverted box gives tNear > tFar and is never entered.
  glm::vec3 nearP(invDir.x >= 0.0f ? bmin.x : bmax.x, invDir.y >= 0.0f ? bmin.y : bmax.y,
                  invDir.z >= 0.0f ? bmin.z : bmax.z);
  glm::vec3 farP(invDir.x >= 0.0f ? bmax.x : bmin.x, invDir.y >= 0.0f ? bmax.y : bmin.y,
                 invDir.z >= 0.0f ? bmax.z : bmin.z);
  // x * inv + 0 is exact, so the bias leaves the other axes (and Ize's bound) untouched.
  glm::vec3 tn3 = (nearP - ray.origin) * invDir - ray.slabBias;
  glm::vec3 tf3 = (farP - ray.origin) * invDir + ray.slabBias;
  float tn = std::fmax(std::fmax(tn3.x, tn3.y), std::fmax(tn3.z, tMin));
  float tf = std::fmin(std::fmin(tf3.x, tf3.y), tf3.z) * kSlabPad;
  tf = std::fmin(tf, tMax);
  if (tn <= tf) {
    tNear = tn;
    tFar = tf;
    return true;
  }
  tNear = 0.0f;
  tFar = 0.0f;
  return false;
}

bool intersectTriangle(const RayInfo& ray, glm::vec3 p0, glm::vec3 p1, glm::vec3 p2, float tMin, float tMax,
                       float& t, glm::vec2& uv) {
  t = 0.0f;
  uv = glm::vec2(0.0f);
  if (!ray.valid) return false;
  // Vertices relative to the origin, permuted so that z is the dominant axis of the ray,
  // then sheared so that the ray becomes the +z axis (Woop et al. 2013, section 3).
  glm::vec3 a = permuteToRay(p0 - ray.origin, ray.kz);
  glm::vec3 b = permuteToRay(p1 - ray.origin, ray.kz);
  glm::vec3 c = permuteToRay(p2 - ray.origin, ray.kz);
  float ax = a.x - ray.shear.x * a.z;
  float ay = a.y - ray.shear.y * a.z;
  float bx = b.x - ray.shear.x * b.z;
  float by = b.y - ray.shear.y * b.z;
  float cx = c.x - ray.shear.x * c.z;
  float cy = c.y - ray.shear.y * c.z;
  // Scaled barycentrics: 2D edge functions at the origin of the sheared space.
  float u = cx * by - cy * bx;
  float v = ax * cy - ay * cx;
  float w = bx * ay - by * ax;
  // Two-sided: all of one sign (zero counts as either).
  if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f)) return false;
  float det = (u + v) + w;
  if (det == 0.0f) return false;
  float az = ray.shear.z * a.z;
  float bz = ray.shear.z * b.z;
  float cz = ray.shear.z * c.z;
  float tScaled = (u * az + v * bz) + w * cz;
  float rcp = 1.0f / det;
  float tt = tScaled * rcp;
  if (!(tt > tMin && tt < tMax)) return false;  // also rejects NaN
  t = tt;
  uv = glm::vec2(v * rcp, w * rcp);
  return true;
}

bool intersectSphere(glm::vec3 origin, glm::vec3 dir, glm::vec3 center, float radius, float tMin, float tMax,
                     float& t) {
  t = 0.0f;
  glm::vec3 f = origin - center;
  float a = dot3(dir, dir);
  float b = dot3(f, dir);  // half the linear coefficient
  float ba = b / a;
  glm::vec3 l = f - ba * dir;  // f minus its projection on the ray: the closest-approach vector
  float r2 = radius * radius;
  float disc = a * (r2 - dot3(l, l));  // = b^2 - a (f.f - r^2), without the cancellation
  if (!(disc >= 0.0f)) return false;
  float sq = std::sqrt(disc);
  float q = b >= 0.0f ? -(b + sq) : sq - b;  // -(b + sign(b) sqrt(disc)): no cancellation
  if (q == 0.0f) return false;
  float cc = dot3(f, f) - r2;
  float t0 = cc / q;
  float t1 = q / a;
  float tn = t0 < t1 ? t0 : t1;
  float tf = t0 < t1 ? t1 : t0;
  if (tn > tMin && tn < tMax) {
    t = tn;
    return true;
  }
  if (tf > tMin && tf < tMax) {
    t = tf;
    return true;
  }
  return false;
}

float sphereShadowTerm(glm::vec3 p, glm::vec3 dir, float dL, float rL, glm::vec3 center, float radius) {
  glm::vec3 pc = center - p;
  float r2 = radius * radius;
  if (dot3(pc, pc) < r2) {
    // Inside the occluder: dark unless the light is inside too.
    glm::vec3 lc = (p + dL * dir) - center;
    return dot3(lc, lc) < r2 ? 1.0f : 0.0f;
  }
  float t0 = dot3(pc, dir);
  if (!(t0 > 0.0f && t0 < dL)) return 1.0f;
  float b = (rL * t0) / dL;
  glm::vec3 off = t0 * dir - pc;
  float d = std::sqrt(dot3(off, off));
  if (d < radius) return 0.0f;
  if (!(d < radius + b)) return 1.0f;
  return smoothTau((d - radius) / b);
}

float triangleShadowTerm(const RayInfo& ray, float dL, float rL, glm::vec3 p0, glm::vec3 p1, glm::vec3 p2) {
  float t;
  glm::vec2 uv;
  if (intersectTriangle(ray, p0, p1, p2, 0.0f, dL, t, uv)) return 0.0f;
  if (!ray.valid || !(rL > 0.0f)) return 1.0f;
  glm::vec3 n = cross3(p1 - p0, p2 - p0);
  float nn = dot3(n, n);
  float denom = dot3(n, ray.dir);
  if (!(denom * denom > 1e-12f * nn)) return 1.0f;  // |cos| <= 1e-6, or degenerate
  float tp = dot3(n, p0 - ray.origin) / denom;
  if (!(tp > 0.0f && tp < dL)) return 1.0f;
  glm::vec3 x = ray.origin + tp * ray.dir;
  float d2 = std::fmin(std::fmin(segmentDistance2(x, p0, p1), segmentDistance2(x, p1, p2)),
                       segmentDistance2(x, p2, p0));
  float b = (rL * tp) / dL;
  float dist = std::sqrt(d2);
  if (!(dist < b)) return 1.0f;
  return smoothTau(dist / b);
}

glm::vec3 triangleHitPoint(glm::vec3 p0, glm::vec3 p1, glm::vec3 p2, glm::vec2 uv) {
  float w = (1.0f - uv.x) - uv.y;
  return glm::vec3((w * p0.x + uv.x * p1.x) + uv.y * p2.x, (w * p0.y + uv.x * p1.y) + uv.y * p2.y,
                   (w * p0.z + uv.x * p1.z) + uv.y * p2.z);
}

glm::vec3 sphereHitPoint(glm::vec3 origin, glm::vec3 dir, float t, glm::vec3 center, float radius) {
  glm::vec3 x = origin + t * dir;
  glm::vec3 v = x - center;
  float len = std::sqrt(dot3(v, v));
  if (!(len > 0.0f)) return x;
  return center + v * (radius / len);
}

glm::vec3 offsetRayOrigin(glm::vec3 p, glm::vec3 geometricNormal, glm::vec3 dir, float scale) {
  float len = std::sqrt(dot3(geometricNormal, geometricNormal));
  if (!(len > 0.0f)) return p;
  glm::vec3 n = geometricNormal * (1.0f / len);
  if (dot3(n, dir) < 0.0f) n = -n;
  float floorOffset = kOffsetFloatScale * scale;
  float nearZero = kOffsetOrigin * scale;
  glm::vec3 out;
  for (int i = 0; i < 3; ++i) {
    int32_t oi = static_cast<int32_t>(kOffsetIntScale * n[i]);
    int32_t bits;
    std::memcpy(&bits, &p[i], 4);
    bits = p[i] < 0.0f ? bits - oi : bits + oi;
    float pi;
    std::memcpy(&pi, &bits, 4);
    float pf = p[i] + floorOffset * n[i];
    out[i] = std::fabs(p[i]) < nearZero ? pf : pi;
  }
  return out;
}

}  // namespace whitted::ref
