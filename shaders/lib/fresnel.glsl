// Fresnel weights, refraction, absorption and mirror reflection of the dielectric and metal
// classes (docs/MODEL.md, "Material classes" and "Dielectric").
// Sources: C. Schlick, "An Inexpensive BRDF Model for Physically-based Rendering", Computer
// Graphics Forum 13(3), 1994 (the (1-c)^5 approximation); T. Whitted, "An Improved Illumination
// Model for Shaded Display", CACM 23(6), 1980 (mirror and refracted rays); the Utah rtrt code,
// DielectricMaterial.cc (min-cosine rule, Beer's law as a per-unit transmittance) and
// MetalMaterial.cc (per-channel Schlick), as reconstructed in docs/MODEL.md.
// Convention: d the incoming unit direction, n the unit normal on the side d comes from
// (dot(d, n) <= 0), ni the index of refraction d travels in, nt the one beyond the surface.
#ifndef WHITTED_LIB_FRESNEL_GLSL
#define WHITTED_LIB_FRESNEL_GLSL

#include "lib/shade_math.glsl"

// Mirror direction r = d - 2 (d.n) n (docs/MODEL.md notation).
vec3 mirrorReflect(vec3 d, vec3 n) { return d - 2.0 * dot(d, n) * n; }

// Normal-incidence reflectance k0 = ((nt - ni) / (nt + ni))^2 (Schlick 1994, eq. 24).
float schlickR0(float ni, float nt) {
  float r = (nt - ni) / (nt + ni);
  return r * r;
}

// Schlick's ks(c) = k0 + (1 - k0)(1 - c)^5, c clamped to [0, 1]. Also the polished class's
// reflection weight R0 + (1 - R0)(1 - cos)^5 (docs/MODEL.md, "Polished").
float schlick(float k0, float c) { return k0 + (1.0 - k0) * pow5(1.0 - clampCosine(c)); }

// Metal, per channel (rtrt MetalMaterial.cc): ks + (1 - ks)(1 - cos)^5, cos between the normal
// and the mirror ray (equal to n.v). NaN cosine: no reflection.
vec3 schlickMetal(vec3 ks, float cosTheta) {
  if (isnan(cosTheta)) return vec3(0.0);
  return ks + (1.0 - ks) * pow5(1.0 - clampCosine(cosTheta));
}

struct Fresnel {
  float ks;  // weight of the mirror ray
  float kt;  // weight of the refracted ray, 1 - ks (docs/MODEL.md "Conservation")
  vec3 t;    // refracted direction, unit when d and n are; vec3(0) on TIR or bad input
  bool tir;  // total internal reflection: ks = 1, kt = 0
};

// Reflection and transmission at a dielectric interface (docs/MODEL.md, "Dielectric"):
//   cos θi = -d.n,  k = 1 - (ni/nt)^2 (1 - cos²θi);  k < 0: TIR;
//   cos θt = sqrt(k),  t = (ni/nt)(d + n cos θi) - n cos θt,
//   ks = Schlick(k0, min(cos θi, cos θt))  -- rtrt's rule, right entering and leaving.
// Matched indices (ni == nt) are no interface: ks = 0, t = d exactly (Schlick alone would still
// give (1 - c)^5 at grazing angles). Non-finite d or n, or an index that is not a finite
// positive number: both weights 0, so the caller spawns nothing.
Fresnel fresnelDielectric(vec3 d, vec3 n, float ni, float nt) {
  Fresnel f = Fresnel(0.0, 0.0, vec3(0.0), false);
  if (!isFinite(d) || !isFinite(n) || !(ni > 0.0) || !(nt > 0.0) || isinf(ni) || isinf(nt))
    return f;
  if (ni == nt) {
    f.kt = 1.0;
    f.t = d;
    return f;
  }
  float cosI = clampCosine(-dot(d, n));
  float eta = ni / nt;
  float k = 1.0 - eta * eta * (1.0 - cosI * cosI);
  if (k < 0.0) {
    f.ks = 1.0;
    f.tir = true;
    return f;
  }
  float cosT = sqrt(k);
  f.t = eta * (d + n * cosI) - n * cosT;
  f.ks = schlick(schlickR0(ni, nt), min(cosI, cosT));
  f.kt = 1.0 - f.ks;
  return f;
}

// Beer's law I(x) = I(0) exp(-κ x) per channel (docs/MODEL.md; rtrt stores a = exp(-κ)).
// Defined everywhere, never NaN, Inf or negative: κ <= 0 (clear channel) gives 1 even for
// x = inf; x <= 0 gives 1; exp underflows to 0 for κ x up to inf; NaN x or NaN κ gives 0 (a
// broken segment carries no light).
vec3 beerAttenuation(vec3 kappa, float x) {
  if (isnan(x)) return vec3(0.0);
  float dist = max(x, 0.0);
  vec3 a = exp(-kappa * dist);
  a = mix(a, vec3(1.0), bvec3(dist == 0.0));
  a = mix(a, vec3(1.0), lessThanEqual(kappa, vec3(0.0)));
  a = mix(a, vec3(0.0), isnan(kappa));
  return a;
}

#endif
