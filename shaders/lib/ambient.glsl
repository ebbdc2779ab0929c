// Ambient illumination la from the two-hemisphere sky of Parker et al., "Interactive Ray
// Tracing", I3D 1999, section 3.1.1 (docs/MODEL.md, "Ambient"): intensity A (sky) over the
// hemisphere around the unit axis up, B (ground) over the other; θ between n and up.
#ifndef WHITTED_LIB_AMBIENT_GLSL
#define WHITTED_LIB_AMBIENT_GLSL

#include "lib/shade_math.glsl"
#include "shared/gpu_types.h"

// The classic Whitted constant term. We take the sky's mean over all directions, (A + B)/2:
// the value both hemisphere forms give at θ = π/2, so the constant model is the others with
// the normal's orientation ignored.
vec3 ambientConstant(vec3 a, vec3 b) { return 0.5 * (a + b); }

// The authors' code (docs/MODEL.md): cos θ > 0: (1 - sinθ/2) A + (sinθ/2) B, else
// (sinθ/2) A + (1 - sinθ/2) B. Equals A, (A+B)/2, B at θ = 0, π/2, π.
vec3 ambientPaper(vec3 n, vec3 up, vec3 a, vec3 b) {
  float c = dot(n, up);
  if (isnan(c)) return vec3(0.0);
  c = clamp(c, -1.0, 1.0);
  float halfSin = 0.5 * sqrt(max(1.0 - c * c, 0.0));
  vec3 la = c > 0.0 ? (1.0 - halfSin) * a + halfSin * b : halfSin * a + (1.0 - halfSin) * b;
  return finiteOrZero(la);
}

// Exact irradiance of a Lambertian surface under two uniform hemispheres, divided by π:
// ((1 + cosθ)/2) A + ((1 - cosθ)/2) B (the cosine-weighted fraction of each hemisphere).
vec3 ambientExact(vec3 n, vec3 up, vec3 a, vec3 b) {
  float c = dot(n, up);
  if (isnan(c)) return vec3(0.0);
  c = clamp(c, -1.0, 1.0);
  return finiteOrZero((0.5 + 0.5 * c) * a + (0.5 - 0.5 * c) * b);
}

// Radiance of the sky seen along a unit direction, for traced ambient: A strictly above the
// horizon of up, B on and below it (and for a NaN direction, which cannot be above).
vec3 skyRadiance(vec3 dir, vec3 up, vec3 a, vec3 b) { return dot(dir, up) > 0.0 ? a : b; }

// la for a setting kAmbient*. kAmbientTraced is estimated by the caller (cosine-weighted rays
// into skyRadiance, lib/sampling.glsl); its unoccluded expectation is ambientExact, returned
// here for it.
vec3 ambientIllumination(uint mode, vec3 n, vec3 up, vec3 a, vec3 b) {
  if (mode == kAmbientConstant) return ambientConstant(a, b);
  if (mode == kAmbientPaper) return ambientPaper(n, up, a, b);
  return ambientExact(n, up, a, b);
}

#endif
