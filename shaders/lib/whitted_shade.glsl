// The one shading library of every Whitted kernel (render.comp, wavefront_kernels.comp): hit
// attributes, the material at a hit, the shadow and ambient queries of a hit, local shading
// and the children of the ray tree (docs/MODEL.md, "Equation 1", "Material classes", "Media",
// "Ray tree").
//
// The including kernel first defines WHITTED_TRAVERSE_FILTER and includes lib/traverse.glsl
// (kFeatures), lib/scene_access.glsl, lib/offset.glsl, lib/fresnel.glsl, lib/shading.glsl,
// lib/pbr.glsl, lib/ambient.glsl, lib/sampling.glsl and lib/random.glsl; it declares `frame`
// (GpuFrame: its copy of the frame block), the specialization constants kShadowMode and
// kAmbientMode, the ray counters `uint gRays[kStatCount]`, and defines `vec2 nextRandom2()`
// (each kernel keys its random numbers its own way).
#ifndef WHITTED_LIB_WHITTED_SHADE_GLSL
#define WHITTED_LIB_WHITTED_SHADE_GLSL

float infinity() { return uintBitsToFloat(0x7f800000u); }

bool hasFeature(uint bit) { return (kFeatures & bit) != 0u; }
// Whether some material of the scene fills glTF texture slot `slot` (kPbrSlot*, a constant).
bool hasMap(uint slot) { return hasFeature(kFeatureMapBase << slot); }

// The scene arrays by address (the texel views, when bound, are read by the load functions).
NodeBuffer gNodes;
PrimBuffer gPrims;
MaterialBuffer gMaterials;
LightBuffer gLights;
ShadingBuffer gShading;
TextureBuffer gTextures;
TexelBuffer gTexels;
ObjectBuffer gObjects;

void bindScene() {
  gNodes = NodeBuffer(frame.nodes);
  gPrims = PrimBuffer(frame.prims);
  gMaterials = MaterialBuffer(frame.materials);
  gLights = LightBuffer(frame.lights);
  gShading = ShadingBuffer(frame.shading);
  gTextures = TextureBuffer(frame.textures);
  gTexels = TexelBuffer(frame.texels);
  gObjects = ObjectBuffer(frame.objects);
}

// Whether a pixel of the image lies in the target's rectangle, and its accumulation index
// there (GpuFrame::region*).
bool inRegion(uvec2 pixel) {
  return pixel.x >= frame.regionX && pixel.y >= frame.regionY && pixel.x - frame.regionX < frame.regionWidth &&
         pixel.y - frame.regionY < frame.regionHeight;
}
uint regionIndex(uvec2 pixel) { return (pixel.y - frame.regionY) * frame.regionWidth + (pixel.x - frame.regionX); }

vec3 cameraRay(vec2 pixelPos) {
  // docs/cli.md, "Camera convention".
  vec2 ndc = 2.0 * pixelPos / vec2(frame.width, frame.height) - 1.0;
  return normalize(frame.camW + ndc.x * frame.camU - ndc.y * frame.camV);
}

// What a ray sees where it misses everything: the background colour, or for glTF files the
// ambient's sky-to-ground gradient (ambientPaper of the direction, docs/MODEL.md, "Ambient").
vec3 missRadiance(vec3 dir) {
  if ((frame.flags & kFrameFlagSkyBackground) != 0u)
    return ambientPaper(dir, frame.ambientUp, frame.ambientSky, frame.ambientGround);
  return frame.background;
}

// ---- Hit attributes --------------------------------------------------------------------

struct SurfaceHit {
  vec3 position;
  vec3 ng;        // geometric normal, facing the incoming ray
  vec3 ns;        // shading normal, facing the incoming ray
  bool front;     // the ray arrived on the side the geometric normal points to
  vec2 uv;
  uint material;
  uint prim;      // the primitive hit (leaf order)
  uint inst;      // the instance record it lies in (kNoInstance: world space)
  float t;        // distance from the ray's origin
  // glTF attributes (kFeaturePbr): the interpolated vertex normal as stored (not oriented),
  // the tangent (w handedness; 0 = none), TEXCOORD_1, COLOR_0, and for each coordinate set
  // log2 sqrt(uv area / surface area), the texture-space density the mip level needs.
  vec3 nv;
  vec4 tangent;
  vec2 uv1;
  vec4 color;
  vec2 uvDensity;
};

// The shading normal n on the geometric normal's side; where it is tipped away from the
// viewer, the geometric normal.
vec3 orientShading(vec3 n, vec3 ng, vec3 d) {
  if (dot(n, ng) < 0.0) n = -n;
  return dot(n, -d) > 0.0 ? n : ng;
}

// log2 sqrt of the uv area over the surface area of a triangle (the ray-cone level of detail of
// T. Akenine-Möller et al., "Texture Level of Detail Strategies for Real-Time Ray Tracing",
// Ray Tracing Gems ch. 20, 2019); -20 for a degenerate triangle.
float uvDensity(vec2 a, vec2 b, vec2 c, float worldArea2) {
  vec2 e1 = b - a, e2 = c - a;
  float uvArea2 = abs(e1.x * e2.y - e1.y * e2.x);
  return uvArea2 > 0.0 && worldArea2 > 0.0 ? 0.5 * log2(uvArea2 / worldArea2) : -20.0;
}

// The material of primitive i, loaded as p: its kindMaterial's, or a compact sphere's from
// its run (gpu_types.h, GpuMaterialRun), the last run starting at or before i, found by
// bisection (at most 32 steps; none for a scene of one material).
uint primMaterial(uint i, GpuPrim p) {
  if (!kCompactSpheres) return p.kindMaterial & 0xffffffu;
  uint lo = 1u, hi = loadShadingWord(gShading, 0u).x;
  while (lo < hi) {
    uint mid = (lo + hi + 1u) >> 1;
    if (loadShadingWord(gShading, mid).x <= i) lo = mid;
    else hi = mid - 1u;
  }
  return loadShadingWord(gShading, lo).y;
}

SurfaceHit surfaceAt(vec3 o, vec3 d, HitInfo hit) {
  SurfaceHit s;
  s.prim = hit.prim;
  s.inst = kInstances ? hit.inst : kNoInstance;
  s.t = hit.t;
  GpuPrim p = loadPrim(gPrims, hit.prim);
  // A hit in an instance (triangles only: the loaders instance meshes) is shaded in world
  // space: its vertices through the object-to-world map, its normals through the inverse
  // transpose and its tangents through the map (mapNormal, mapVector).
  bool instanced = kInstances && s.inst != kNoInstance;
  GpuInstance inst;
  if (instanced) {
    inst = loadInstance(gNodes, s.inst);
    p.p0 = mapPoint(inst.toWorld0, inst.toWorld1, inst.toWorld2, p.p0);
    p.p1 = mapPoint(inst.toWorld0, inst.toWorld1, inst.toWorld2, p.p1);
    p.p2 = mapPoint(inst.toWorld0, inst.toWorld1, inst.toWorld2, p.p2);
  }
  s.material = primMaterial(hit.prim, p);
  s.uv = vec2(0.0);
  s.tangent = vec4(0.0);
  s.uv1 = vec2(0.0);
  s.color = vec4(1.0);
  s.uvDensity = vec2(-20.0);
  vec3 ng;
  vec3 ns;
  if (hasFeature(kFeatureSpheres) && (!hasFeature(kFeatureTriangles) || ((p.kindMaterial >> 24) & kPrimKindMask) == kPrimSphere)) {
    s.position = sphereHitPoint(o, d, hit.t, p.p0, p.p1.x);
    ng = (s.position - p.p0) / p.p1.x;
    ns = ng;
    if (hasFeature(kFeatureTextures)) {
      // Longitude and latitude: u around +y from +x, v from the south pole (0) to the north (1).
      float kPi = 3.14159265358979;
      s.uv = vec2(atan(-ng.z, ng.x) / (2.0 * kPi) + 0.5, acos(clamp(-ng.y, -1.0, 1.0)) / kPi);
      // At the equator du = ds / (2 pi r), dv = ds / (pi r).
      s.uvDensity = vec2(-0.5 * log2(2.0 * kPi * kPi * p.p1.x * p.p1.x));
    }
  } else {
    // Barycentric interpolation is more accurate than o + t d far from the ray origin.
    float w = 1.0 - hit.u - hit.v;
    s.position = triangleHitPoint(p.p0, p.p1, p.p2, vec2(hit.u, hit.v));
    ng = normalize(cross(p.p1 - p.p0, p.p2 - p.p0));
    ns = ng;
    if ((hasFeature(kFeatureSmoothNormals) || hasFeature(kFeatureTextures) || hasFeature(kFeaturePbr)) &&
        p.id != 0xffffffffu) {
      GpuTriShading a = loadShading(gShading, p.id);
      if (hasFeature(kFeatureSmoothNormals)) {
        vec3 n = w * a.n0u0.xyz + hit.u * a.n1v0.xyz + hit.v * a.n2u1.xyz;
        if (instanced) n = mapNormal(inst, n);
        float len = length(n);
        if (len > 0.0 && !isnan(len) && !isinf(len)) ns = n / len;
      }
      vec2 uv0 = vec2(a.n0u0.w, a.n1v0.w), uv1 = vec2(a.n2u1.w, a.v1u2v2.x), uv2 = a.v1u2v2.yz;
      if (hasFeature(kFeatureTextures)) s.uv = w * uv0 + hit.u * uv1 + hit.v * uv2;
      if (hasFeature(kFeaturePbr)) {
        float area2 = length(cross(p.p1 - p.p0, p.p2 - p.p0));
        s.uvDensity = vec2(uvDensity(uv0, uv1, uv2, area2));
        uint extra = floatBitsToUint(a.v1u2v2.w);
        if (extra != 0xffffffffu &&
            (hasMap(kPbrSlotNormal) || hasFeature(kFeatureTexCoord1) || hasFeature(kFeatureVertexColors))) {
          uint k = extra * 4u;
          uvec4 e4 = loadShadingWord(gShading, k + 4u);
          uint flags = e4.z;
          if (hasMap(kPbrSlotNormal) && (flags & kTriExtraTangents) != 0u) {
            vec4 t0 = uintBitsToFloat(loadShadingWord(gShading, k));
            vec4 t1 = uintBitsToFloat(loadShadingWord(gShading, k + 1u));
            vec4 t2 = uintBitsToFloat(loadShadingWord(gShading, k + 2u));
            s.tangent = vec4(w * t0.xyz + hit.u * t1.xyz + hit.v * t2.xyz, t0.w < 0.0 ? -1.0 : 1.0);
            if (instanced) s.tangent.xyz = mapVector(inst.toWorld0, inst.toWorld1, inst.toWorld2, s.tangent.xyz);
          }
          if (hasFeature(kFeatureTexCoord1) && (flags & kTriExtraUv1) != 0u) {
            vec4 e3 = uintBitsToFloat(loadShadingWord(gShading, k + 3u));
            vec2 b2 = uintBitsToFloat(e4.xy);
            s.uv1 = w * e3.xy + hit.u * e3.zw + hit.v * b2;
            s.uvDensity.y = uvDensity(e3.xy, e3.zw, b2, area2);
          }
          if (hasFeature(kFeatureVertexColors) && (flags & kTriExtraColors) != 0u) {
            uvec4 c01 = loadShadingWord(gShading, k + 5u), c2 = loadShadingWord(gShading, k + 6u);
            vec4 a0 = vec4(unpackHalf2x16(c01.x), unpackHalf2x16(c01.y));
            vec4 a1 = vec4(unpackHalf2x16(c01.z), unpackHalf2x16(c01.w));
            vec4 a2 = vec4(unpackHalf2x16(c2.x), unpackHalf2x16(c2.y));
            s.color = max(w * a0 + hit.u * a1 + hit.v * a2, vec4(0.0));
          }
        }
      }
    }
  }
  s.nv = ns;
  s.front = dot(ng, d) < 0.0;
  s.ng = s.front ? ng : -ng;
  s.ns = orientShading(ns, s.ng, d);
  return s;
}

// The AOVs of the ray through the centre of `pixel`, whatever the spp: xyz the surface's own
// shading normal (not turned towards the eye), w the distance to the first hit; 0 and +inf on
// a miss.
vec4 pixelCentreAov(uvec2 pixel) {
  vec3 d = cameraRay(vec2(pixel) + 0.5);
  HitInfo hit;
  if (!traceClosest(gNodes, gPrims, frame.camOrigin, d, 0.0, 3.0e38, hit)) return vec4(0.0, 0.0, 0.0, infinity());
  SurfaceHit s = surfaceAt(frame.camOrigin, d, hit);
  return vec4(s.front ? s.ns : -s.ns, hit.t);
}

// ---- The material at a hit ----------------------------------------------------------------

// The material of a hit with everything a texture or the ray decides: the class and its
// coefficients (kd textured), and the glTF terms around them.
struct HitMaterial {
  GpuMaterial m;
  vec3 emission;    // radiance the surface emits (glTF emissive), added unlit and unshadowed
  float occlusion;  // multiplies the ambient term (glTF occlusion texture)
  float opacity;    // BLEND alpha: the surface's terms weigh alpha, a straight-through child 1 - alpha
  vec3 tint;        // multiplies the refracted child (glTF: the base colour tints transmission)
};

// The uv of texture slot `slot` (a GpuPbrMaterial slot word) of the PBR record at texel `rec`,
// with its coordinate set and transform, and the log2 footprint in uv units of the ray cone
// of width `width` there.
vec2 slotUv(uint rec, uint k, uint slot, SurfaceHit s, float width, float cosine, out float lodUv) {
  bool second = hasFeature(kFeatureTexCoord1) && (slot & kPbrSlotUv1) != 0u;
  vec2 uv = second ? s.uv1 : s.uv;
  lodUv = log2(max(width, 1e-30) / max(cosine, 0.05)) + (second ? s.uvDensity.y : s.uvDensity.x);
  if (hasFeature(kFeatureTexTransform) && (slot & kPbrSlotTransform) != 0u) {
    vec4 a = uintBitsToFloat(loadMaterialWord(gMaterials, rec + 8u + 2u * k));
    vec4 b = uintBitsToFloat(loadMaterialWord(gMaterials, rec + 9u + 2u * k));
    uv = vec2(dot(a.xy, uv) + a.z, dot(b.xy, uv) + b.z);
    lodUv += 0.5 * log2(max(abs(a.x * b.y - a.y * b.x), 1e-30));
  }
  return uv;
}

// `colour`: base colour and emissive (sRGB textures), the other slots are linear.
vec4 sampleSlot(uint rec, uint k, uint slot, SurfaceHit s, float width, float cosine, bool colour) {
  float lodUv;
  vec2 uv = slotUv(rec, k, slot, s, width, cosine, lodUv);
  return sampleTextureLod(gTextures, gTexels, int(slot & 0xffffffu), uv, lodUv, colour);
}

// The glTF material of a hit (docs/MODEL.md, "glTF"): the record's factors times the texels,
// the normal map bending s.ns, then the class and coefficients of lib/pbr.glsl. `width` is
// the ray cone's width at the hit, for the texture levels.
HitMaterial pbrHitMaterial(GpuMaterial stored, inout SurfaceHit s, vec3 d, float width) {
  uint rec = stored.pbr;
  vec4 baseColor = uintBitsToFloat(loadMaterialWord(gMaterials, rec));
  vec4 emissive = uintBitsToFloat(loadMaterialWord(gMaterials, rec + 1u));
  vec4 mrti = uintBitsToFloat(loadMaterialWord(gMaterials, rec + 2u));
  uvec4 att = loadMaterialWord(gMaterials, rec + 3u);
  vec4 spec = uintBitsToFloat(loadMaterialWord(gMaterials, rec + 4u));
  vec4 specColor = uintBitsToFloat(loadMaterialWord(gMaterials, rec + 5u));
  uvec4 slots0 = loadMaterialWord(gMaterials, rec + 6u), slots1 = loadMaterialWord(gMaterials, rec + 7u);
  float cosine = abs(dot(s.ng, d));
  vec4 base = baseColor * s.color;
  if (hasMap(kPbrSlotBase) && slots0.x != kPbrSlotNone) base *= sampleSlot(rec, kPbrSlotBase, slots0.x, s, width, cosine, true);
  float metallic = mrti.x, roughness = mrti.y, transmission = mrti.z;
  if (hasMap(kPbrSlotMetalRough) && slots0.y != kPbrSlotNone) {
    vec4 mr = sampleSlot(rec, kPbrSlotMetalRough, slots0.y, s, width, cosine, false);
    roughness *= mr.g;
    metallic *= mr.b;
  }
  if (hasMap(kPbrSlotTransmission) && slots1.y != kPbrSlotNone) transmission *= sampleSlot(rec, kPbrSlotTransmission, slots1.y, s, width, cosine, false).r;
  if (hasMap(kPbrSlotNormal) && slots0.z != kPbrSlotNone && s.tangent.w != 0.0) {
    // Tangent-space normal map: n' = normalize(t x + b y + n z), b = w cross(n, t), with x, y
    // scaled by normalTexture.scale; the frame as stored, then oriented like any shading normal.
    vec3 tn = sampleSlot(rec, kPbrSlotNormal, slots0.z, s, width, cosine, false).xyz * 2.0 - 1.0;
    tn.xy *= spec.z;
    vec3 n = normalize(s.nv);
    vec3 t = s.tangent.xyz - dot(s.tangent.xyz, n) * n;
    float tl = length(t);
    if (tl > 1e-8 && !isnan(tl)) {
      t /= tl;
      vec3 b = s.tangent.w * cross(n, t);
      vec3 bent = tn.x * t + tn.y * b + tn.z * n;
      float bl = length(bent);
      if (bl > 1e-8 && !isnan(bl) && !isinf(bl)) s.ns = orientShading(bent / bl, s.ng, d);
    }
  }
  HitMaterial h;
  h.occlusion = 1.0;
  if (hasMap(kPbrSlotOcclusion) && slots0.w != kPbrSlotNone)
    h.occlusion = 1.0 + spec.y * (sampleSlot(rec, kPbrSlotOcclusion, slots0.w, s, width, cosine, false).r - 1.0);
  h.emission = emissive.rgb;
  if (hasMap(kPbrSlotEmissive) && slots1.x != kPbrSlotNone && h.emission != vec3(0.0))
    h.emission *= sampleSlot(rec, kPbrSlotEmissive, slots1.x, s, width, cosine, true).rgb;
  uint alphaMode = att.w & 3u;
  h.opacity = hasFeature(kFeatureBlend) && alphaMode == 2u ? clamp(base.a, 0.0, 1.0) : 1.0;
  PbrSample p;
  p.base = base.rgb;
  p.metallic = metallic;
  p.roughness = roughness;
  p.transmission = transmission;
  p.ior = mrti.w;
  p.specular = spec.x;
  p.specularColor = specColor.rgb;
  p.clearcoat = spec.w;
  p.clearcoatRoughness = specColor.w;
  p.attenuation = uintBitsToFloat(att.xyz);
  p.flags = att.w;
  h.m = pbrMaterial(p, stored.flags);
  h.tint = h.m.cls == kMaterialDielectric ? h.m.ks : vec3(1.0);
  if (h.m.cls == kMaterialDielectric) h.opacity = 1.0;  // transmission supersedes blending
  return h;
}

// The material at a hit. `task` is the ray that found it (its cone sets the texture levels).
HitMaterial hitMaterial(inout SurfaceHit s, vec3 d, float cone) {
  GpuMaterial m = loadMaterial(gMaterials, s.material);
  if (hasFeature(kFeaturePbr) && (m.flags & kMaterialFlagPbr) != 0u)
    return pbrHitMaterial(m, s, d, cone + frame.coneSpread * s.t);
  HitMaterial h;
  if (hasFeature(kFeatureTextures) && m.textureIndex >= 0)
    m.kd *= sampleTexture(gTextures, gTexels, m.textureIndex, s.uv);
  h.m = m;
  h.emission = vec3(0.0);
  h.occlusion = 1.0;
  h.opacity = 1.0;
  h.tint = vec3(1.0);
  return h;
}

// The transmittance of an alpha-tested or blended triangle (kPrimFlagAlpha) where a ray
// crosses it at barycentrics (u, v): 1 where a MASK cut-out removes it (alpha < cutoff) or a
// BLEND surface is fully transparent, 1 - alpha on a BLEND surface for shadow rays (closest:
// any alpha > 0 is hit, its shading weighs alpha), 0 where it is opaque. Level 0 of the
// textures: the traversal knows no ray cone.
float surfaceTransmittance(uint primIndex, GpuPrim p, vec2 bary, bool shadow) {
  GpuMaterial m = loadMaterial(gMaterials, p.kindMaterial & 0xffffffu);
  if ((m.flags & kMaterialFlagPbr) == 0u) return 0.0;
  uint rec = m.pbr;
  float alpha = uintBitsToFloat(loadMaterialWord(gMaterials, rec).w);
  uvec4 att = loadMaterialWord(gMaterials, rec + 3u);
  float cutoff = uintBitsToFloat(loadMaterialWord(gMaterials, rec + 1u).w);
  uint slot = loadMaterialWord(gMaterials, rec + 6u).x;
  HitInfo hit;
  hit.t = 1.0;
  hit.prim = primIndex;
  hit.u = bary.x;
  hit.v = bary.y;
  hit.inst = kNoInstance;  // uv and colour only: object space will do
  SurfaceHit s = surfaceAt(vec3(0.0), vec3(0.0, 0.0, 1.0), hit);
  alpha *= s.color.a;  // COLOR_0's alpha
  if (hasMap(kPbrSlotBase) && slot != kPbrSlotNone) {
    float unused;
    vec2 uv = slotUv(rec, kPbrSlotBase, slot, s, 0.0, 1.0, unused);
    alpha *= sampleTextureLod(gTextures, gTexels, int(slot & 0xffffffu), uv, kTextureLevelZero, false).a;  // alpha: linear
  }
  uint mode = att.w & 3u;
  if (mode == 1u) return alpha >= cutoff ? 0.0 : 1.0;
  if (mode == 2u) return alpha <= 0.0 ? 1.0 : (shadow ? 1.0 - clamp(alpha, 0.0, 1.0) : 0.0);
  return 0.0;
}

// Whether the class has an ambient term (docs/MODEL.md, "Material classes"; a glTF metal or
// dielectric has its rough remainder).
bool hasAmbientTerm(uint cls) {
  return (hasFeature(kFeatureDiffuse) && cls == kMaterialDiffuse) ||
         (hasFeature(kFeaturePolished) && cls == kMaterialPolished) ||
         (hasFeature(kFeaturePbr) && (cls == kMaterialMetal || cls == kMaterialDielectric));
}

// The ambient illumination of the analytic modes (docs/MODEL.md, "Ambient").
vec3 ambientAnalytic(SurfaceHit s) {
  vec3 up = frame.ambientUp, A = frame.ambientSky, B = frame.ambientGround;
  if (kAmbientMode == kAmbientConstant) return ambientConstant(A, B);
  if (kAmbientMode == kAmbientExact) return ambientExact(s.ns, up, A, B);
  return ambientPaper(s.ns, up, A, B);
}

// ---- Shadow and ambient queries of a hit -----------------------------------------------

// One visibility query: the hard or soft shadow ray towards light, one area-light sample,
// or one ambient sky ray.
struct Query {
  vec3 origin;
  vec3 dir;
  float dist;    // tMax of the query
  float radius;  // light radius of a soft-shadow query, else 0
  bool trace;    // false: the answer is known without a ray (a sample from inside the light)
};

// The direction to light `light` from a hit, when every term of that light can be non-zero:
// n.l > 0 (docs/MODEL.md: every term needs it). Returns false when the light adds nothing.
// A spot light's cone: t = clamp((cos - cosOuter) / (cosInner - cosOuter), 0, 1), scale t^2
// (docs/MODEL.md, "Lights"; the falloff KHR_lights_punctual suggests); 1 for a point light.
float spotScale(GpuLight light, vec3 l) {
  if (!hasFeature(kFeatureSpotLights) || light.cosOuter < -1.5) return 1.0;
  float c = dot(light.direction, -l);
  float t = clamp((c - light.cosOuter) / max(light.cosInner - light.cosOuter, 1e-4), 0.0, 1.0);
  return t * t;
}

// The light's colour towards l (the spot cone applied).
vec3 lightColor(GpuLight light, vec3 l) { return light.color * spotScale(light, l); }

bool lightDirection(SurfaceHit s, GpuLight light, out vec3 l, out float dist) {
  vec3 L = light.position - s.position;
  dist = length(L);
  l = dist > 0.0 ? L / dist : vec3(0.0, 0.0, 1.0);
  return dist > 0.0 && dot(s.ns, l) > 0.0 && spotScale(light, l) > 0.0;
}

// Whether a light's terms are shadow-tested: always in the paper's equation 1; rtrt does not
// shadow-test the dielectric's highlight (kMaterialFlagHighlightUnshadowed).
bool lightShadowTested(GpuMaterial m) {
  return !(hasFeature(kFeatureDielectric) && m.cls == kMaterialDielectric &&
           (m.flags & kMaterialFlagHighlightUnshadowed) != 0u);
}

// Whether the kernel compiles area-light sampling and soft-shadow traversal: only for their
// shadow mode in a scene with a light of non-zero radius (a point light's shadow is hard).
bool areaLights() { return kShadowMode == kShadowArea && hasFeature(kFeatureSphereLights); }
bool softLights() { return kShadowMode == kShadowSoft && hasFeature(kFeatureSphereLights); }

// Samples per light of the shadow mode: lightSamples for area shadows of a light with a
// radius, else one ray.
uint shadowSamples(GpuLight light) {
  return areaLights() && light.radius > 0.0 ? frame.lightSamples : 1u;
}

// A hit's visibility samples in one fixed order, the same in every kernel: traced-ambient
// sample k is slot k, light i's sample k slot A + i S + k (A = ambientSlots(), S =
// lightSlotStride()). A sample's random numbers are keyed by its slot (the hit's first draw plus
// the slot), never by how many were drawn before it, so splitting a hit's samples across
// invocations or dispatches (the megakernel's suspensions, the wavefront's sample chunks)
// changes no number. The host computes the same count (wavefront.cpp, hitSampleSlots).
uint ambientSlots() { return kAmbientMode == kAmbientTraced ? frame.ambientSamples : 0u; }
uint lightSlotStride() { return areaLights() ? frame.lightSamples : 1u; }
uint lightSlot(uint light, uint k) { return ambientSlots() + light * lightSlotStride() + k; }
uint hitSampleSlots() { return ambientSlots() + frame.lightCount * lightSlotStride(); }

// Shadow query towards a light (docs/MODEL.md, "Soft shadows"): area mode draws one direction
// of the cone the spherical light subtends (the reference); soft mode enlarges occluders by
// the light's radius; hard mode tests the segment.
Query shadowQuery(SurfaceHit s, vec3 l, float dist, GpuLight light) {
  Query q;
  q.origin = offsetRayOrigin(s.position, s.ng, l, frame.sceneScale);
  q.dir = l;
  q.dist = dist;
  q.radius = 0.0;
  q.trace = true;
  if (areaLights() && light.radius > 0.0) {
    vec4 sampleDir = sampleSphereLight(q.origin, light.position, light.radius, nextRandom2());
    q.dir = sampleDir.xyz;
    q.dist = sampleDir.w;
    q.trace = sampleDir.w > 0.0;  // inside the light: nothing can occlude it
  } else if (softLights() && light.radius > 0.0) {
    q.radius = light.radius;
  }
  return q;
}

// One cosine-weighted sky ray of the traced ambient (the reference): its mean radiance over
// the samples is the irradiance divided by pi. `sky` is the radiance it sees if unoccluded.
Query ambientQuery(SurfaceHit s, out vec3 sky) {
  Query q;
  q.origin = offsetRayOrigin(s.position, s.ng, s.ng, frame.sceneScale);
  q.dir = sampleCosineHemisphere(s.ns, nextRandom2());
  q.dist = 3.0e38;
  q.radius = 0.0;
  q.trace = dot(q.dir, s.ng) > 0.0;  // below the true surface: occluded by it
  sky = q.trace ? skyRadiance(q.dir, frame.ambientUp, frame.ambientSky, frame.ambientGround) : vec3(0.0);
  return q;
}

float traceQuery(Query q, inout uint steps) {
  if (!q.trace) return 1.0;
  // One constant mode per kernel, so that one traversal is compiled: the soft test where any
  // light has a radius, the hard test otherwise. In a soft kernel the queries of point lights
  // and the ambient rays take the soft test with radius 0, which is the hard test: a triangle
  // darkens where the ray crosses it, a sphere where the ray passes within its radius
  // (docs/MODEL.md, "Soft shadows", b = 0). Compiling both tests and choosing per query made
  // every iteration run both on lavapipe (../shared/docs/LAVAPIPE.md).
  uint mode = softLights() ? kTraceShadowSoft : kTraceShadowHard;
  HitInfo unused;
  unused.t = 0.0;
  unused.prim = 0u;
  unused.u = 0.0;
  unused.v = 0.0;
  unused.inst = kNoInstance;
  return traverseBvh(gNodes, gPrims, makeRay(q.origin, q.dir), 0.0, q.dist, mode, softLights() ? q.radius : 0.0,
                     unused, steps);
}

// ---- The ray tree ----------------------------------------------------------------------

struct RayTask {
  vec3 origin;
  uint depth;
  vec3 dir;
  uint mediaCount;  // dielectrics the ray is inside, innermost last
  vec3 weight;
  uint kind;        // kStat* of the ray
  uvec4 media;      // a primitive of each (leaf order): its object and material stand for it
  float cone;       // the ray cone's width at the origin (texture levels, docs/MODEL.md)
  float tStart;     // the true surface point the ray leaves lies at t = -tStart: the offset
                    // origin is tStart ahead of it (Beer's law measures from the surface)
};

// A RayTask in four vec4 (continuation records): depth, kind and media count share a word.
void packTask(RayTask t, out vec4 a, out vec4 b, out vec4 c, out uvec4 d) {
  a = vec4(t.origin, uintBitsToFloat(t.depth | (t.kind << 8u) | (t.mediaCount << 16u)));
  b = vec4(t.dir, t.cone);
  c = vec4(t.weight, t.tStart);
  d = t.media;
}
RayTask unpackTask(vec4 a, vec4 b, vec4 c, uvec4 d) {
  RayTask t;
  uint packed = floatBitsToUint(a.w);
  t.origin = a.xyz;
  t.depth = packed & 0xffu;
  t.kind = (packed >> 8u) & 0xffu;
  t.mediaCount = packed >> 16u;
  t.dir = b.xyz;
  t.cone = b.w;
  t.weight = c.xyz;
  t.tStart = c.w;
  t.media = d;
  return t;
}

RayTask cameraTask(vec3 dir) {
  RayTask t;
  t.origin = frame.camOrigin;
  t.depth = 0u;
  t.dir = dir;
  // A camera inside glass starts with it entered (the host finds which, Renderer::frameFor).
  t.mediaCount = hasFeature(kFeatureDielectric) ? min(frame.cameraMediaCount, kMaxMedia) : 0u;
  t.weight = vec3(1.0);
  t.kind = kStatPrimary;
  t.media = frame.cameraMedia;
  t.cone = 0.0;
  t.tStart = 0.0;
  return t;
}

// A media entry (gpu_types.h, kMediaInstance): a primitive of a world object, or an instance.
uint mediaEntry(SurfaceHit s) { return kInstances && s.inst != kNoInstance ? kMediaInstance | s.inst : s.prim; }
bool instanceEntry(uint e) { return kInstances && (e & kMediaInstance) != 0u; }
// The material of the medium a media entry stands for.
uint mediumMaterial(uint e) {
  if (instanceEntry(e)) return loadInstance(gNodes, e & ~kMediaInstance).info.z;
  return primMaterial(e, loadPrim(gPrims, e));
}
// The object of a media entry.
uint entryObject(uint e) {
  if (instanceEntry(e)) return loadInstance(gNodes, e & ~kMediaInstance).info.y;
  if (kCompactSpheres) return e;  // each sphere its own object (gpu_types.h)
  return loadObject(gObjects, e);
}


// The interface a ray meets at a dielectric hit (docs/MODEL.md, "Media"): entering the hit's
// object from the innermost medium, or leaving it into the medium around it. Objects, not
// materials: a ball inside a block of the same glass is entered and left like any other.
struct Interface {
  bool entering;
  float ni;  // index on the ray's side
  float nt;  // index on the far side
};

Interface interfaceAt(RayTask t, SurfaceHit s, GpuMaterial m) {
  Interface f;
  f.entering = true;
  f.ni = 1.0;
  f.nt = 1.0;
  if (!(hasFeature(kFeatureDielectric) && m.cls == kMaterialDielectric)) return f;
  if (hasFeature(kFeaturePbr) && (m.flags & kMaterialFlagThin) != 0u) {
    // A thin shell: always entered from the ray's medium, never left into another.
    if (t.mediaCount > 0u) f.ni = loadMaterial(gMaterials, mediumMaterial(t.media[t.mediaCount - 1u])).ior;
    f.nt = m.ior;
    return f;
  }
  // One pass over the list: whether the hit's object is in it, the innermost medium, and the
  // innermost medium of another object (the one around it when leaving).
  uint object = entryObject(mediaEntry(s));
  bool inside = false;
  float innermost = 1.0, around = 1.0;
  // (Tested at the bottom: lavapipe runs a loop's body once more, masked, after its last lane
  // leaves at the top; ../shared/docs/LAVAPIPE.md.)
  uint i = 0u;
  if (i < t.mediaCount) do {
    float ior = loadMaterial(gMaterials, mediumMaterial(t.media[i])).ior;
    bool same = entryObject(t.media[i]) == object;
    inside = inside || same;
    innermost = ior;
    if (!same) around = ior;
    i += 1u;
  } while (i < t.mediaCount);
  f.entering = !inside;  // not s.front: a closed mesh may be wound inward (two-sided triangles)
  f.ni = f.entering ? innermost : m.ior;
  f.nt = f.entering ? m.ior : around;
  return f;
}

// Equal indices on both sides: no interface at all (no reflection, no bend, no highlight).
bool invisibleInterface(Interface f) { return f.ni == f.nt; }

// The ray's weight at the end of its segment: Beer's law over the segment in the medium the
// ray is actually inside (docs/MODEL.md, "Media"), from the true surface point it left.
vec3 segmentWeight(RayTask t, bool found, float tHit) {
  vec3 w = t.weight;
  if (hasFeature(kFeatureDielectric) && t.mediaCount > 0u)
    w *= beerAttenuation(loadMaterial(gMaterials, mediumMaterial(t.media[t.mediaCount - 1u])).absorption,
                         found ? max(tHit + t.tStart, 0.0) : infinity());
  return w;
}

// Whether a child of this weight is spawned: at or above minWeight and not zero.
bool spawnWeight(vec3 w) { return maxComponent(w) >= frame.minWeight && maxComponent(w) > 0.0; }

// The reflected and refracted children of a hit (docs/MODEL.md, "Ray tree"; `face` =
// interfaceAt(task, s, m) for a dielectric), each with a flag saying whether it is spawned
// (spawnWeight; the maximum depth is checked by the caller). On a partly transparent (BLEND)
// surface the reflection weighs its opacity and `refr` is the straight-through child.
void childRays(RayTask task, SurfaceHit s, HitMaterial hm, Interface face, vec3 weight, out RayTask refl,
               out bool haveRefl, out RayTask refr, out bool haveRefr) {
  GpuMaterial m = hm.m;
  RayTask child = task;
  child.depth = task.depth + 1u;
  child.cone = task.cone + frame.coneSpread * s.t;
  refl = child;
  refr = child;
  haveRefl = false;
  haveRefr = false;
  if ((hasFeature(kFeatureMetal) && m.cls == kMaterialMetal) ||
      (hasFeature(kFeaturePolished) && m.cls == kMaterialPolished)) {
    refl.weight = weight * hm.opacity * reflectionWeight(m.cls, m, s.ns, -task.dir);
    haveRefl = spawnWeight(refl.weight);
  } else if (hasFeature(kFeatureDielectric) && m.cls == kMaterialDielectric) {
    bool entering = face.entering;
    Fresnel f = fresnelDielectric(task.dir, s.ns, face.ni, face.nt);
    if (invisibleInterface(face)) {
      f.ks = 0.0;
      f.kt = 1.0;
      f.tir = false;
      f.t = task.dir;
    }
    bool thin = hasFeature(kFeaturePbr) && (m.flags & kMaterialFlagThin) != 0u;
    if (thin) {
      f.tir = false;  // a thin shell's two faces undo each other's bend
      f.t = task.dir;
    }
    refl.weight = weight * f.ks * m.mirror;
    haveRefl = spawnWeight(refl.weight);
    refr.weight = weight * f.kt * m.mirror * hm.tint;
    haveRefr = !f.tir && f.kt > 0.0 && spawnWeight(refr.weight);
    refr.dir = f.t;
    if (dot(refr.dir, s.ng) >= 0.0) refr.dir = task.dir;  // shading normal tipped it back: go straight
    refr.origin = offsetRayOrigin(s.position, s.ng, refr.dir, frame.sceneScale);
    refr.tStart = dot(refr.origin - s.position, refr.dir);
    refr.kind = kStatRefraction;
    if (thin) {
      // No medium entered or left.
    } else if (entering) {
      if (refr.mediaCount < kMaxMedia) refr.media[refr.mediaCount++] = mediaEntry(s);
    } else {
      // Remove this object (normally the innermost) from the ray's list.
      uint object = entryObject(mediaEntry(s));
      uint j = 0u, i = 0u;
      if (i < task.mediaCount) do {  // bottom-tested, as in interfaceAt
        if (entryObject(task.media[i]) != object) refr.media[j++] = task.media[i];
        i += 1u;
      } while (i < task.mediaCount);
      refr.mediaCount = j;
    }
  }
  if (hasFeature(kFeatureBlend) && hm.opacity < 1.0 && !(hasFeature(kFeatureDielectric) && m.cls == kMaterialDielectric)) {
    // The part of the ray the surface lets through goes on as if it were not there.
    refr.weight = weight * (1.0 - hm.opacity);
    haveRefr = spawnWeight(refr.weight);
    refr.origin = offsetRayOrigin(s.position, s.ng, task.dir, frame.sceneScale);
    refr.tStart = dot(refr.origin - s.position, task.dir);
    refr.kind = kStatRefraction;
  }
  refl.dir = mirrorReflect(task.dir, s.ns);
  if (dot(refl.dir, s.ng) <= 0.0) refl.dir = mirrorReflect(task.dir, s.ng);
  refl.origin = offsetRayOrigin(s.position, s.ng, refl.dir, frame.sceneScale);
  refl.tStart = dot(refl.origin - s.position, refl.dir);
  refl.kind = kStatReflection;
}

// ---- The driver's loop budget (../shared/docs/LAVAPIPE.md) ------------------------------

// A probe loop of two iterations whose count the compiler cannot know. A driver that ends
// every loop of an invocation once a shared iteration budget is spent (lavapipe: 65535) ends
// this one after its first iteration: the probe then says the invocation's loops were cut.
bool loopBudgetExhausted() {
  uint n = 0u;
  uint bound = 2u + (frame.flags >> 31u);  // bit 31 is never set: 2, unknown at compile time
  for (uint i = 0u; i < bound; ++i) n += 1u;
  return n < 2u;
}

#endif
