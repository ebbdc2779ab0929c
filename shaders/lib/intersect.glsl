// Ray/primitive intersection: slab test, watertight triangle, robust sphere, and the
// single-sample soft-shadow occluder terms. The CPU references are src/ref/geometry.{h,cpp}:
// the same algorithms in the same operation order (see the comments there for sources and
// numerics). Arithmetic whose rounding matters is `precise`, so the compiler neither fuses
// a*b+c into an FMA nor reassociates; the results then agree with the host to a few ULP.
//
// Conventions: every function returns a defined miss for NaN/inf inputs (ordered comparisons
// written so that NaN fails them; outputs 0). Triangles are two-sided; barycentrics (u, v)
// weight p1 and p2. Directions should be of unit length (within a few orders of magnitude).
#ifndef WHITTED_INTERSECT_GLSL
#define WHITTED_INTERSECT_GLSL

// See ref::kTinyDir and ref::kSlabBias (zero and tiny direction components without IEEE
// inf/NaN), ref::kSlabPad (Ize 2013 with Vulkan's 2.5-ULP division), ref::kEmptyBox*.
const float kTinyDir = 5.42101086242752217e-20;  // 2^-64
const float kSlabBias = 1099511627776.0;         // 2^40
const float kSlabPad = 1.00000095367431640625;   // 1 + 2^-20 > 1 + 2 gamma(7)
const float kEmptyBoxMin = 1e18;
const float kEmptyBoxMax = -1e18;

struct RayInfo {
  vec3 origin;
  vec3 dir;
  vec3 invDir;  // 1 / dir with |dir| < kTinyDir replaced by +kTinyDir
  vec3 slabBias; // kSlabBias on the replaced axes, else 0
  vec3 shear;   // Woop et al. 2013: Sx, Sy, Sz
  uint kz;      // axis of the largest |dir| component
  bool valid;   // finite origin and direction, direction not zero
};

float dot3(vec3 a, vec3 b) {
  precise float r = (a.x * b.x + a.y * b.y) + a.z * b.z;
  return r;
}

vec3 cross3(vec3 a, vec3 b) {
  precise vec3 r = vec3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
  return r;
}

bool finite3(vec3 v) { return all(lessThan(abs(v), vec3(3.4e38))); }

// Woop et al.'s permutation (v[kx], v[ky], v[kz]), kx = kz+1, ky = kz+2 (mod 3).
vec3 permuteToRay(vec3 v, uint kz) { return kz == 0u ? v.yzx : (kz == 1u ? v.zxy : v); }

RayInfo makeRay(vec3 origin, vec3 dir) {
  RayInfo r;
  dir = mix(dir, vec3(0.0), lessThan(abs(dir), vec3(1.17549435e-38)));  // flush denormals
  r.origin = origin;
  r.dir = dir;
  vec3 ad = abs(dir);
  r.kz = (ad.x >= ad.y && ad.x >= ad.z) ? 0u : (ad.y >= ad.z ? 1u : 2u);
  vec3 dp = permuteToRay(dir, r.kz);
  r.valid = finite3(origin) && finite3(dir) && dp.z != 0.0;
  r.shear = vec3(0.0);
  r.invDir = vec3(0.0);
  r.slabBias = vec3(0.0);
  if (!r.valid) return r;
  precise vec3 sh = vec3(dp.x / dp.z, dp.y / dp.z, 1.0 / dp.z);
  r.shear = sh;
  bvec3 tiny = lessThan(abs(dir), vec3(kTinyDir));
  vec3 g = mix(dir, vec3(kTinyDir), tiny);
  precise vec3 inv = vec3(1.0) / g;
  r.invDir = inv;
  r.slabBias = mix(vec3(0.0), vec3(kSlabBias), tiny);
  return r;
}

// Slab test against [bmin, bmax] within [tMin, tMax]; near planes chosen by the sign of the
// direction, so inverted (empty) boxes are never entered. Ize 2013 conservative tFar; zero and
// tiny direction components per ref::kTinyDir. The ray must be valid.
bool intersectAabb(RayInfo ray, vec3 bmin, vec3 bmax, float tMin, float tMax, out float tNear,
                   out float tFar) {
  bvec3 pos = greaterThanEqual(ray.invDir, vec3(0.0));
  vec3 nearP = mix(bmax, bmin, pos);
  vec3 farP = mix(bmin, bmax, pos);
  precise vec3 tn3 = (nearP - ray.origin) * ray.invDir - ray.slabBias;
  precise vec3 tf3 = (farP - ray.origin) * ray.invDir + ray.slabBias;
  float tn = max(max(tn3.x, tn3.y), max(tn3.z, tMin));
  precise float tf = min(min(tf3.x, tf3.y), tf3.z) * kSlabPad;
  tf = min(tf, tMax);
  bool hit = tn <= tf;
  tNear = hit ? tn : 0.0;
  tFar = hit ? tf : 0.0;
  return hit;
}

// Woop, Benthin, Wald 2013, "Watertight Ray/Triangle Intersection", two-sided, without the
// double-precision fallback (none in GLSL; the CPU reference omits it too). Watertightness
// holds without it: a shared edge's function is the same antisymmetric float expression of the
// same transformed vertices in both triangles (exact negation), so no ray passes between them.
bool intersectTriangle(RayInfo ray, vec3 p0, vec3 p1, vec3 p2, float tMin, float tMax,
                       out float t, out vec2 uv) {
  t = 0.0;
  uv = vec2(0.0);
  if (!ray.valid) return false;
  precise vec3 a = permuteToRay(p0 - ray.origin, ray.kz);
  precise vec3 b = permuteToRay(p1 - ray.origin, ray.kz);
  precise vec3 c = permuteToRay(p2 - ray.origin, ray.kz);
  precise float ax = a.x - ray.shear.x * a.z;
  precise float ay = a.y - ray.shear.y * a.z;
  precise float bx = b.x - ray.shear.x * b.z;
  precise float by = b.y - ray.shear.y * b.z;
  precise float cx = c.x - ray.shear.x * c.z;
  precise float cy = c.y - ray.shear.y * c.z;
  precise float u = cx * by - cy * bx;
  precise float v = ax * cy - ay * cx;
  precise float w = bx * ay - by * ax;
  if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) return false;
  precise float det = (u + v) + w;
  if (det == 0.0) return false;
  precise float az = ray.shear.z * a.z;
  precise float bz = ray.shear.z * b.z;
  precise float cz = ray.shear.z * c.z;
  precise float tScaled = (u * az + v * bz) + w * cz;
  precise float rcp = 1.0 / det;
  precise float tt = tScaled * rcp;
  if (!(tt > tMin && tt < tMax)) return false;
  t = tt;
  precise vec2 bary = vec2(v * rcp, w * rcp);
  uv = bary;
  return true;
}

// Haines, Günther, Akenine-Möller 2019, "Precision Improvements for Ray/Sphere Intersection"
// (Ray Tracing Gems ch. 7). Nearest root in (tMin, tMax); dir need not be unit length.
bool intersectSphere(vec3 origin, vec3 dir, vec3 center, float radius, float tMin, float tMax,
                     out float t) {
  t = 0.0;
  precise vec3 f = origin - center;
  precise float a = dot3(dir, dir);
  precise float b = dot3(f, dir);
  precise float ba = b / a;
  precise vec3 l = f - ba * dir;
  precise float r2 = radius * radius;
  precise float disc = a * (r2 - dot3(l, l));
  if (!(disc >= 0.0)) return false;
  precise float sq = sqrt(disc);
  precise float q = b >= 0.0 ? -(b + sq) : sq - b;
  if (q == 0.0) return false;
  precise float cc = dot3(f, f) - r2;
  precise float t0 = cc / q;
  precise float t1 = q / a;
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

float smoothTau(float tau) {
  precise float s = tau * tau * (3.0 - 2.0 * tau);
  return s;
}

// docs/MODEL.md, "Soft shadows": sphere occluder. dir unit, dL light distance,
// rL light radius; a point inside the occluder is dark unless the light is inside too.
float sphereShadowTerm(vec3 p, vec3 dir, float dL, float rL, vec3 center, float radius) {
  precise vec3 pc = center - p;
  precise float r2 = radius * radius;
  if (dot3(pc, pc) < r2) {
    precise vec3 lc = (p + dL * dir) - center;
    return dot3(lc, lc) < r2 ? 1.0 : 0.0;
  }
  float t0 = dot3(pc, dir);
  if (!(t0 > 0.0 && t0 < dL)) return 1.0;
  precise float b = (rL * t0) / dL;
  precise vec3 off = t0 * dir - pc;
  precise float d = sqrt(dot3(off, off));
  if (d < radius) return 0.0;
  if (!(d < radius + b)) return 1.0;
  precise float tau = (d - radius) / b;
  return smoothTau(tau);
}

float segmentDistance2(vec3 x, vec3 a, vec3 b) {
  precise vec3 ab = b - a;
  precise vec3 ax = x - a;
  float l2 = dot3(ab, ab);
  precise float s = 0.0;
  if (l2 > 0.0) {
    s = dot3(ax, ab) / l2;
    s = s < 0.0 ? 0.0 : s;
    s = s > 1.0 ? 1.0 : s;
  }
  precise vec3 v = ax - s * ab;
  return dot3(v, v);
}

// Triangle occluder: the triangle with its edges pushed out by b = rL t / dL at the plane
// crossing t (rounded corners). A ray within 1e-6 (cosine) of parallel to the plane gets no
// penumbra contribution (s = 1) unless it hits. `ray` = makeRay(p, dir), dir unit.
float triangleShadowTerm(RayInfo ray, float dL, float rL, vec3 p0, vec3 p1, vec3 p2) {
  float t;
  vec2 uv;
  if (intersectTriangle(ray, p0, p1, p2, 0.0, dL, t, uv)) return 0.0;
  if (!ray.valid || !(rL > 0.0)) return 1.0;
  vec3 n = cross3(p1 - p0, p2 - p0);
  float nn = dot3(n, n);
  float denom = dot3(n, ray.dir);
  precise float dd = denom * denom;
  precise float lim = 1e-12 * nn;
  if (!(dd > lim)) return 1.0;
  precise float tp = dot3(n, p0 - ray.origin) / denom;
  if (!(tp > 0.0 && tp < dL)) return 1.0;
  precise vec3 x = ray.origin + tp * ray.dir;
  float d2 = min(min(segmentDistance2(x, p0, p1), segmentDistance2(x, p1, p2)),
                 segmentDistance2(x, p2, p0));
  precise float b = (rL * tp) / dL;
  precise float dist = sqrt(d2);
  if (!(dist < b)) return 1.0;
  precise float tau = dist / b;
  return smoothTau(tau);
}

// Hit points for the offset policy (see ref::triangleHitPoint, ref::sphereHitPoint).
vec3 triangleHitPoint(vec3 p0, vec3 p1, vec3 p2, vec2 uv) {
  precise float w = (1.0 - uv.x) - uv.y;
  precise vec3 p = vec3((w * p0.x + uv.x * p1.x) + uv.y * p2.x,
                        (w * p0.y + uv.x * p1.y) + uv.y * p2.y,
                        (w * p0.z + uv.x * p1.z) + uv.y * p2.z);
  return p;
}

vec3 sphereHitPoint(vec3 origin, vec3 dir, float t, vec3 center, float radius) {
  precise vec3 x = origin + t * dir;
  precise vec3 v = x - center;
  precise float len = sqrt(dot3(v, v));
  if (!(len > 0.0)) return x;
  precise vec3 p = center + v * (radius / len);
  return p;
}

#endif
