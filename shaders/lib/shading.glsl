// Local shading of the four material classes: the direct and ambient terms of docs/MODEL.md
// equation 1, computing only each class's non-zero terms, and the weight of the mirror ray.
// Sources: S. Parker et al., "Interactive Ray Tracing", I3D 1999, section 3.1 (equation 1,
// classes); the rtrt Material.cc / MetalMaterial.cc / DielectricMaterial.cc /
// CoupledMaterial.cc as reconstructed in docs/MODEL.md; the coupled model of P. Shirley, H. Hu,
// B. Smits, E. Lafortune, "A Practitioners' Assessment of Light Reflection Models", Pacific
// Graphics 1997. Phong highlight with the Blinn half vector, h = normalize(l + v).
//
// Conventions: n the unit shading normal facing the viewer, v the unit vector to the eye, l the
// unit vector to the light; le the light's colour (with any distance falloff already applied),
// s the shadow term in [0, 1], la the ambient illumination (lib/ambient.glsl). kd is passed
// apart from the material so the caller can texture it. cls is usually m.cls. Every function
// returns a finite, non-negative colour for finite, non-negative inputs and 0 (no contribution)
// when a result would not be finite.
//
// The renderer, per hit:
//   L  = shadeAmbient(cls, kd, n, v, la)
//      + sum over lights of shadeDirect(cls, m, kd, n, v, l, le, s)   (s = 1 for dielectrics)
//   metal, polished: mirror ray weighted by reflectionWeight(cls, m, n, v)
//   dielectric:      fresnelDielectric(d, n, ni, nt).ks / .kt on the mirror / refracted ray
#ifndef WHITTED_LIB_SHADING_GLSL
#define WHITTED_LIB_SHADING_GLSL

#include "lib/fresnel.glsl"
#include "shared/gpu_types.h"

// The material classes a kernel compiles (kFeature* bits): a kernel defines it as its
// specialization constant of scene features, so that a class the scene lacks costs nothing
// (on lavapipe every branch that is compiled runs).
#ifndef WHITTED_SHADE_FEATURES
#define WHITTED_SHADE_FEATURES kFeatureAll
#endif
bool shadeClass(uint cls, uint c, uint feature) { return (WHITTED_SHADE_FEATURES & feature) != 0u && cls == c; }
// The rough remainder of a glTF metal or dielectric (lib/pbr.glsl): kd lit as a diffuse
// surface. Classic metals and dielectrics have kd = 0 and scenes without glTF materials do not
// compile it.
bool shadeRemainder(uint cls) {
  return (WHITTED_SHADE_FEATURES & kFeaturePbr) != 0u && (cls == kMaterialMetal || cls == kMaterialDielectric);
}

// Phong highlight (h.n)^N, evaluated only where n.l > 0 (docs/MODEL.md, "Dielectric": every
// highlight). 0 where the half vector is undefined (l = -v) or faces away from n, and for an
// exponent that is negative, infinite or NaN.
float phongHighlight(vec3 n, vec3 v, vec3 l, float exponent) {
  if (!(dot(n, l) > 0.0) || !(exponent >= 0.0) || isinf(exponent)) return 0.0;
  vec3 hv = l + v;
  float len2 = dot(hv, hv);
  if (!(len2 > 1e-12)) return 0.0;
  float hn = dot(hv, n) / sqrt(len2);
  if (!(hn > 0.0)) return 0.0;
  return pow(min(hn, 1.0), exponent);
}

// The angular factor of the coupled matte lobe, 1 - (1 - cos)^5 (Shirley et al. 1997).
float coupledMatte(float cosTheta) { return 1.0 - pow5(1.0 - clampCosine(cosTheta)); }

// The terms of one light (docs/MODEL.md table, "Polished"):
//   diffuse     s kd le (n.l)
//   metal       s ks le H (h.n)^N
//   dielectric  s le H (h.n)^N        rtrt does not shadow-test it (kMaterialFlagHighlightUnshadowed): s = 1
//   polished    s kd le (1-(1-cosθ)^5)(1-(1-cosθ')^5) + s le H (h.n)^N
// with θ between n and v, θ' between n and l; N = m.phong, H = m.highlight (1 but for glTF
// materials). The polished matte term carries no (21/20)(1-R0) factor and, as in rtrt, no n.l
// unless kMaterialFlagPolishedNl (docs/MODEL.md). A glTF metal or dielectric adds its rough
// remainder s kd le (n.l).
// The highlight is evaluated once for the three classes that have one: a driver that runs every
// branch (lavapipe) would otherwise pay its pow and half vector once per class the scene has.
vec3 shadeDirect(uint cls, GpuMaterial m, vec3 kd, vec3 n, vec3 v, vec3 l, vec3 le, float s) {
  vec3 c = vec3(0.0);
  bool metal = shadeClass(cls, kMaterialMetal, kFeatureMetal);
  bool dielectric = shadeClass(cls, kMaterialDielectric, kFeatureDielectric);
  bool polished = shadeClass(cls, kMaterialPolished, kFeaturePolished);
  float highlight = 0.0;
  if (metal || dielectric || polished) highlight = m.highlight * phongHighlight(n, v, l, m.phong);
  if (shadeClass(cls, kMaterialDiffuse, kFeatureDiffuse)) {
    c = s * kd * le * clampCosine(dot(n, l));
  } else if (metal) {
    c = s * m.ks * le * highlight;
  } else if (dielectric) {
    c = s * le * highlight;
  } else if (polished) {
    float matte = coupledMatte(dot(n, v)) * coupledMatte(dot(n, l));
    if ((m.flags & kMaterialFlagPolishedNl) != 0u) matte *= clampCosine(dot(n, l));
    c = s * le * (kd * matte + highlight);
  }
  if (shadeRemainder(cls)) c += s * kd * le * clampCosine(dot(n, l));
  return finiteOrZero(c);
}

// The ambient term: kd la (diffuse), kd (1 - (1-cosθ)^5) la (polished: the coupled lobe
// integrated against directionally uniform light, docs/MODEL.md), 0 for metal and dielectric
// but for a glTF one's rough remainder (kd la).
vec3 shadeAmbient(uint cls, vec3 kd, vec3 n, vec3 v, vec3 la) {
  vec3 c = vec3(0.0);
  if (shadeClass(cls, kMaterialDiffuse, kFeatureDiffuse) || shadeRemainder(cls)) {
    c = kd * la;
  } else if (shadeClass(cls, kMaterialPolished, kFeaturePolished)) {
    c = kd * coupledMatte(dot(n, v)) * la;
  }
  return finiteOrZero(c);
}

// Weight ks of the mirror ray r = mirrorReflect(-v, n), times m.mirror (1 but for glTF):
//   metal     m.ks (the paper), or per-channel Schlick of m.ks when kMaterialFlagMetalSchlick
//             is set (rtrt);
//   polished  R0 + (1 - R0)(1 - cosθ)^5 with R0 = m.r0;
//   diffuse 0; dielectric 0 (its weights come from fresnelDielectric, which needs the media).
vec3 reflectionWeight(uint cls, GpuMaterial m, vec3 n, vec3 v) {
  vec3 w = vec3(0.0);
  if (shadeClass(cls, kMaterialMetal, kFeatureMetal)) {
    w = (m.flags & kMaterialFlagMetalSchlick) != 0u ? schlickMetal(m.ks, dot(n, v)) : m.ks;
  } else if (shadeClass(cls, kMaterialPolished, kFeaturePolished)) {
    w = vec3(schlick(m.r0, dot(n, v)));
  }
  return finiteOrZero(w * m.mirror);
}

// The weight of a ray: the largest component of the product of the factors along its path
// (ks, kt, Schlick terms, Beer attenuation); rtrt prunes below 0.02 (docs/MODEL.md, "Ray tree").
float maxComponent(vec3 c) { return max(c.x, max(c.y, c.z)); }

#endif
