// Direction and sub-pixel sampling for the stochastic references: cosine-weighted hemisphere
// (traced ambient), uniform cone towards a spherical light (area-light shadows), jittered
// pixel strata. Inputs u are uniforms in [0,1)^2 (lib/random.glsl).
#ifndef WHITTED_LIB_SAMPLING_GLSL
#define WHITTED_LIB_SAMPLING_GLSL

#include "lib/shade_math.glsl"

// Orthonormal basis with n as third column, mat3(t, b, n), right-handed (cross(t, b) = n):
// world = basisFromNormal(n) * local. Branchless except for the sign; continuous away from
// n.z = 0. Source: T. Duff, J. Burgess, P. Christensen, C. Hery, A. Kensler, M. Liani,
// R. Villemin, "Building an Orthonormal Basis, Revisited", JCGT 6(1), 2017, listing 3.
mat3 basisFromNormal(vec3 n) {
  float sgn = n.z >= 0.0 ? 1.0 : -1.0;
  float a = -1.0 / (sgn + n.z);
  float b = n.x * n.y * a;
  vec3 t = vec3(1.0 + sgn * n.x * n.x * a, sgn * b, -sgn * n.x);
  vec3 bt = vec3(b, sgn + n.y * n.y * a, -n.y);
  return mat3(t, bt, n);
}

// Concentric map of the unit square onto the unit disk, area preserving and with low
// distortion. Source: P. Shirley, K. Chiu, "A Low Distortion Map Between Disk and Square",
// Journal of Graphics Tools 2(3), 1997 (the two-wedge form). NaN in, NaN out: the sample
// functions below, not this building block, guard against bad input.
vec2 concentricDisk(vec2 u) {
  vec2 p = 2.0 * u - 1.0;
  if (p.x == 0.0 && p.y == 0.0) return vec2(0.0);
  float r;
  float phi;
  if (abs(p.x) > abs(p.y)) {
    r = p.x;
    phi = (0.25 * kShadePi) * (p.y / p.x);
  } else {
    r = p.y;
    phi = 0.5 * kShadePi - (0.25 * kShadePi) * (p.x / p.y);
  }
  return r * vec2(cos(phi), sin(phi));
}

// Cosine-weighted direction about +z (pdf cosθ/π) by Malley's method: a uniform disk point
// lifted to the hemisphere.
vec3 cosineHemisphereLocal(vec2 u) {
  vec2 d = concentricDisk(u);
  return vec3(d, sqrt(max(1.0 - dot(d, d), 0.0)));
}

// Cosine-weighted unit direction about the unit normal n; 0 for a non-finite n or u.
vec3 sampleCosineHemisphere(vec3 n, vec2 u) {
  return finiteOrZero(basisFromNormal(n) * cosineHemisphereLocal(u));
}

// Uniform direction (pdf 1/(2π(1 - cosθmax))) in the cone about the unit axis with
// sin²θmax = sin2Max, clamped to [0, 1] (at most the hemisphere). Parametrised by sin² rather
// than cosθmax = sqrt(1 - sin²) because 1 - cosθmax of a small or distant light is below the
// float spacing near 1; here it is sin² / (1 + cosθmax), with no cancellation.
vec3 sampleCone(vec3 axis, float sin2Max, vec2 u) {
  float s2 = clamp(sin2Max, 0.0, 1.0);
  float oneMinusCosMax = s2 / (1.0 + sqrt(1.0 - s2));
  float oneMinusCos = u.x * oneMinusCosMax;
  float cosT = 1.0 - oneMinusCos;
  float sinT = sqrt(max(oneMinusCos * (2.0 - oneMinusCos), 0.0));
  float phi = 2.0 * kShadePi * u.y;
  vec3 local = vec3(cos(phi) * sinT, sin(phi) * sinT, cosT);
  return finiteOrZero(basisFromNormal(axis) * local);
}

// A direction from p towards a spherical light (centre c, radius r), uniform over the cone the
// sphere subtends (sin²θmax = (r / |c - p|)², docs/MODEL.md "Soft shadows"), in xyz; in w the
// distance along it to the sphere's near surface (the shadow ray's length), or to the point
// of closest approach for a direction that grazes past it by rounding. p inside the light:
// the hemisphere towards c, w = 0. Non-finite input: vec4(0).
vec4 sampleSphereLight(vec3 p, vec3 c, float r, vec2 u) {
  vec3 oc = c - p;
  float dist2 = dot(oc, oc);
  if (!isFinite(oc) || !isFinite(r) || !(dist2 > 0.0)) return vec4(0.0);
  float dist = sqrt(dist2);
  vec3 axis = oc / dist;
  vec3 dir = sampleCone(axis, r * r / dist2, u);
  float tca = dot(oc, dir);
  vec3 off = oc - tca * dir;
  float thc = sqrt(max(r * r - dot(off, off), 0.0));
  float t = max(tca - thc, 0.0);
  return isFinite(t) ? vec4(dir, t) : vec4(0.0);
}

// Sub-pixel offset in [0,1)^2 of sample sampleIndex of spp: an nx by ny grid of strata with
// nx = floor(sqrt(spp)), ny = floor(spp / nx), each jittered by `jitter` in [0,1)^2; the
// spp - nx ny samples left over are plain uniform (still unbiased: every stratum has equal
// area). sampleIndex wraps modulo spp, for progressive accumulation; spp is clamped to
// [1, 2^24] (where float(spp) is exact and no square overflows). A NaN jitter component is
// taken as 0.5 (the stratum's centre).
vec2 stratifiedOffset(uint sampleIndex, uint spp, vec2 jitter) {
  jitter = mix(jitter, vec2(0.5), isnan(jitter));
  uint n = clamp(spp, 1u, 16777216u);
  uint nx = uint(sqrt(float(n)));
  while (nx * nx > n) nx--;
  while ((nx + 1u) * (nx + 1u) <= n) nx++;
  uint ny = n / nx;
  uint i = sampleIndex % n;
  vec2 o = jitter;
  if (i < nx * ny) o = (vec2(float(i % nx), float(i / nx)) + jitter) / vec2(float(nx), float(ny));
  return min(o, vec2(kShadeOneMinusEpsilon));
}

#endif
