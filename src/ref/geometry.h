// CPU references of shaders/lib/intersect.glsl and shaders/lib/offset.glsl: the same
// algorithms, step by step and in the same operation order, so that host and device agree to
// a few ULP (the device may use 2.5-ULP division and approximate sqrt; lavapipe is IEEE).
// The BVH builder and the CPU reference traversal (src/bvh/) are built on these functions.
//
// Conventions shared with the GLSL side:
//  - Every function returns a defined miss (false, outputs 0) for NaN or infinite inputs: all
//    acceptance tests are ordered comparisons written so that NaN fails them.
//  - Triangles are two-sided. Barycentrics (u, v) weight p1 and p2: p = (1-u-v) p0 + u p1 + v p2.
//  - Ray directions should be of unit length (within a few orders of magnitude); see kTinyDir
//    for how zero and tiny components are handled by the slab test.
#pragma once

#include <cstdint>

#include <glm/glm.hpp>

namespace whitted::ref {

// Zero and tiny direction components in the slab test. Devices may flush denormals, need not
// produce inf for 1/0, and need not respect NaN in min/max (Vulkan spec, "Precision and
// Operation of SPIR-V Instructions"), so the IEEE trick of pbrt/Ize (1/0 = inf, NaN from 0*inf
// discarded by the comparison order) is not portable. Instead a component with |d| < kTinyDir
// (zero, denormal, or tiny) is replaced by +kTinyDir, and the slab of that axis is widened in
// t by kSlabBias on both sides. With |inv| = 2^64, an origin inside the closed slab (faces
// included) then gives tNear <= -2^40 and tFar >= 2^40: the axis does not constrain the ray
// (as with IEEE semantics for an exactly parallel ray), where without the bias an origin
// exactly on a face would lose the box. Costs: an origin outside such a slab by less than
// 2^40/2^64 = 2^-24 absolute enters the box (harmless: conservative), and a ray whose tiny
// component would carry it into the slab only beyond t = 2^40 (1.1e12) misses it.
// All products stay finite: |1/d| <= 2^64 and coordinate differences < 2^63; the empty box
// uses +-1e18 so that (1e18 - o) * 2^64 < 3.4e38 too.
inline constexpr float kTinyDir = 5.42101086242752217e-20f;  // 2^-64
inline constexpr float kSlabBias = 1099511627776.0f;         // 2^40
// Ize 2013, "Robust BVH Ray Traversal" (JCGT 2(2)): multiplying tFar by 1 + 2 gamma(3) makes
// the slab test conservative under correctly rounded arithmetic (subtraction, reciprocal,
// product: 3 roundings). Vulkan allows 2.5 ULP for division, which makes it 7 roundings of
// eps = 2^-24 per value: 1 + 2 gamma(7) < 1 + 8 * 2^-23, the float constant used here.
inline constexpr float kSlabPad = 1.00000095367431640625f;  // 1 + 2^-20
// Coordinates of the inverted (empty) box of an unused node child.
inline constexpr float kEmptyBoxMin = 1e18f;
inline constexpr float kEmptyBoxMax = -1e18f;

// Per-ray precomputation shared by the slab and the watertight triangle tests.
struct RayInfo {
  glm::vec3 origin{0.0f};
  glm::vec3 dir{0.0f};
  glm::vec3 invDir{0.0f};    // 1 / dir, |dir| < kTinyDir replaced by +kTinyDir (slab test)
  glm::vec3 slabBias{0.0f};  // kSlabBias on the axes where dir was replaced, else 0
  glm::vec3 shear{0.0f};     // Woop et al. 2013: Sx, Sy, Sz
  uint32_t kz = 2;           // axis of the largest |dir| component; kx = kz+1, ky = kz+2 (mod 3)
  bool valid = false;        // finite origin and direction, direction not zero
};

RayInfo makeRay(glm::vec3 origin, glm::vec3 dir);

// The permutation of Woop et al.: (v[kx], v[ky], v[kz]).
glm::vec3 permuteToRay(glm::vec3 v, uint32_t kz);

// Slab test of the ray against [bmin, bmax] restricted to [tMin, tMax]; an inverted box
// (min > max on an axis) is never entered. On a hit, tNear <= tFar are the (conservatively
// widened) entry and exit distances clipped to [tMin, tMax]; on a miss both are 0. The ray
// must be valid (the traversal checks once per ray).
bool intersectAabb(const RayInfo& ray, glm::vec3 bmin, glm::vec3 bmax, float tMin, float tMax, float& tNear,
                   float& tFar);

// Woop, Benthin, Wald 2013, "Watertight Ray/Triangle Intersection" (JCGT 2(1)), two-sided,
// without the double-precision fallback for edge functions that are exactly zero (so the CPU
// and the device compute identical expressions). Watertightness does not need the fallback:
// the edge function of an edge shared by two triangles is computed from the same transformed
// vertices by the same antisymmetric expression (fl(a b) - fl(c d) negates exactly when the
// endpoints swap), so a ray is on the inside of at least one of the two. An edge value of 0
// is accepted by both sides (a double hit, never a hole). Hit when t in (tMin, tMax).
bool intersectTriangle(const RayInfo& ray, glm::vec3 p0, glm::vec3 p1, glm::vec3 p2, float tMin, float tMax,
                       float& t, glm::vec2& uv);

// Haines, Günther, Akenine-Möller 2019, "Precision Improvements for Ray/Sphere Intersection"
// (Ray Tracing Gems ch. 7): f = o - c first, the discriminant from r^2 - |f - (f.d/d.d) d|^2,
// and the two roots c/q and q/a with q free of cancellation. Returns the nearest root in
// (tMin, tMax) (the far one when the origin is inside). dir need not be unit length.
bool intersectSphere(glm::vec3 origin, glm::vec3 dir, glm::vec3 center, float radius, float tMin, float tMax,
                     float& t);

// Single-sample soft shadow terms, docs/MODEL.md "Soft shadows" (Parker et al.
// 1998/1999). p: shadow ray origin, dir: unit direction to the light, dL: distance to the
// light, rL: light radius. Returns s in [0, 1] (0 fully occluded, 1 unoccluded).
float sphereShadowTerm(glm::vec3 p, glm::vec3 dir, float dL, float rL, glm::vec3 center, float radius);
// Triangle occluder: s = 0 when the watertight test hits in (0, dL). Otherwise, where the ray
// crosses the triangle's plane at t in (0, dL), dist = distance from that point to the
// triangle (to its nearest edge: rounded corners), b = rL t / dL, tau = dist / b,
// s = 3 tau^2 - 2 tau^3 when dist < b, else 1. A ray within 1e-6 (cosine) of parallel to the
// plane has no penumbra contribution (s = 1): its crossing point is far away or undefined,
// which also means grazing near-misses get no penumbra (a limitation of the plane-crossing
// model). `ray` must be makeRay(p, dir).
float triangleShadowTerm(const RayInfo& ray, float dL, float rL, glm::vec3 p0, glm::vec3 p1, glm::vec3 p2);

// Hit points, for the offset policy: barycentric interpolation for triangles (more accurate
// than o + t d), reprojection onto the surface for spheres (pbrt-v4, "Sphere::Intersect").
glm::vec3 triangleHitPoint(glm::vec3 p0, glm::vec3 p1, glm::vec3 p2, glm::vec2 uv);
glm::vec3 sphereHitPoint(glm::vec3 origin, glm::vec3 dir, float t, glm::vec3 center, float radius);

// ---- The ray-origin offset policy for every secondary ray (reflection, refraction, shadow).
// Wächter and Binder 2019, "A Fast and Robust Method for Avoiding Self-Intersection" (Ray
// Tracing Gems ch. 6): move the hit point along the geometric normal, flipped to the side of the
// outgoing direction, by kOffsetIntScale ULPs of each coordinate (an offset that grows with the
// coordinate's magnitude, so it works far from the origin), and by an absolute
// kOffsetFloatScale * scale for coordinates within kOffsetOrigin * scale of zero, where ULPs
// vanish but the hit point's error (driven by the size of the geometry) does not. The paper's
// constants are for scenes of unit size; `scale` (the scene's bounding-box diagonal, GpuFrame::
// sceneScale) carries them to any scene size. After offsetting, trace with tMin = kOffsetTMin.
inline constexpr float kOffsetOrigin = 1.0f / 32.0f;
inline constexpr float kOffsetFloatScale = 1.0f / 1048576.0f;  // 2^-20: 256 ULPs at the switch
inline constexpr float kOffsetIntScale = 256.0f;
inline constexpr float kOffsetTMin = 0.0f;
glm::vec3 offsetRayOrigin(glm::vec3 p, glm::vec3 geometricNormal, glm::vec3 dir, float scale);

}  // namespace whitted::ref
