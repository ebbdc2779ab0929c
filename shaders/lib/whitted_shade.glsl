// The one shading library of every Whitted kernel (render.comp, wavefront_kernels.comp): hit
// attributes, the material at a hit, the shadow and ambient queries of a hit, local shading
// and the children of the ray tree (docs/MODEL.md, "Equation 1", "Material classes", "Media",
// "Ray tree").
//
// The including kernel first includes lib/traverse.glsl (kFeatures), lib/scene_access.glsl,
// lib/offset.glsl, lib/fresnel.glsl, lib/shading.glsl, lib/ambient.glsl, lib/sampling.glsl and
// lib/random.glsl; it declares the uniform `frame` (GpuFrame), the specialization constants
// kShadowMode and kAmbientMode, the ray counters `uint gRays[kStatCount]`, and defines
// `vec2 nextRandom2()` (each kernel keys its random numbers its own way).
#ifndef WHITTED_LIB_WHITTED_SHADE_GLSL
#define WHITTED_LIB_WHITTED_SHADE_GLSL

float infinity() { return uintBitsToFloat(0x7f800000u); }

bool hasFeature(uint bit) { return (kFeatures & bit) != 0u; }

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

vec3 cameraRay(vec2 pixelPos) {
  // README, "Camera convention".
  vec2 ndc = 2.0 * pixelPos / vec2(frame.width, frame.height) - 1.0;
  return normalize(frame.camW + ndc.x * frame.camU - ndc.y * frame.camV);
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
};

SurfaceHit surfaceAt(vec3 o, vec3 d, HitInfo hit) {
  SurfaceHit s;
  s.prim = hit.prim;
  GpuPrim p = loadPrim(gPrims, hit.prim);
  s.material = p.kindMaterial & 0xffffffu;
  s.uv = vec2(0.0);
  vec3 ng;
  vec3 ns;
  if (hasFeature(kFeatureSpheres) && (!hasFeature(kFeatureTriangles) || (p.kindMaterial >> 24) == kPrimSphere)) {
    s.position = sphereHitPoint(o, d, hit.t, p.p0, p.p1.x);
    ng = (s.position - p.p0) / p.p1.x;
    ns = ng;
    if (hasFeature(kFeatureTextures)) {
      // Longitude and latitude: u around +y from +x, v from the south pole (0) to the north (1).
      float kPi = 3.14159265358979;
      s.uv = vec2(atan(-ng.z, ng.x) / (2.0 * kPi) + 0.5, acos(clamp(-ng.y, -1.0, 1.0)) / kPi);
    }
  } else {
    // Barycentric interpolation is more accurate than o + t d far from the ray origin.
    float w = 1.0 - hit.u - hit.v;
    s.position = triangleHitPoint(p.p0, p.p1, p.p2, vec2(hit.u, hit.v));
    ng = normalize(cross(p.p1 - p.p0, p.p2 - p.p0));
    ns = ng;
    if ((hasFeature(kFeatureSmoothNormals) || hasFeature(kFeatureTextures)) && p.id != 0xffffffffu) {
      GpuTriShading a = loadShading(gShading, p.id);
      if (hasFeature(kFeatureSmoothNormals)) {
        vec3 n = w * a.n0u0.xyz + hit.u * a.n1v0.xyz + hit.v * a.n2u1.xyz;
        float len = length(n);
        if (len > 0.0 && !isnan(len) && !isinf(len)) ns = n / len;
      }
      if (hasFeature(kFeatureTextures))
        s.uv = w * vec2(a.n0u0.w, a.n1v0.w) + hit.u * vec2(a.n2u1.w, a.v1u2v2.x) + hit.v * a.v1u2v2.yz;
    }
  }
  s.front = dot(ng, d) < 0.0;
  s.ng = s.front ? ng : -ng;
  // The shading normal on the geometric normal's side; where interpolation tips it away from
  // the viewer, fall back to the geometric normal.
  if (dot(ns, s.ng) < 0.0) ns = -ns;
  s.ns = dot(ns, -d) > 0.0 ? ns : s.ng;
  return s;
}

// The diffuse reflectance at a hit: kd times the texture where the material has one.
vec3 surfaceKd(GpuMaterial m, SurfaceHit s) {
  vec3 kd = m.kd;
  if (hasFeature(kFeatureTextures) && m.textureIndex >= 0)
    kd *= sampleTexture(gTextures, gTexels, m.textureIndex, s.uv);
  return kd;
}

// Whether the class has an ambient term (docs/MODEL.md, "Material classes").
bool hasAmbientTerm(uint cls) {
  return (hasFeature(kFeatureDiffuse) && cls == kMaterialDiffuse) ||
         (hasFeature(kFeaturePolished) && cls == kMaterialPolished);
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
  uint mode;     // kTraceShadowHard or kTraceShadowSoft
  bool trace;    // false: the answer is known without a ray (a sample from inside the light)
};

// The direction to light `light` from a hit, when every term of that light can be non-zero:
// n.l > 0 (docs/MODEL.md: every term needs it). Returns false when the light adds nothing.
bool lightDirection(SurfaceHit s, GpuLight light, out vec3 l, out float dist) {
  vec3 L = light.position - s.position;
  dist = length(L);
  l = dist > 0.0 ? L / dist : vec3(0.0, 0.0, 1.0);
  return dist > 0.0 && dot(s.ns, l) > 0.0;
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

// Shadow query towards a light (docs/MODEL.md, "Soft shadows"): area mode draws one direction
// of the cone the spherical light subtends (the reference); soft mode enlarges occluders by
// the light's radius; hard mode tests the segment.
Query shadowQuery(SurfaceHit s, vec3 l, float dist, GpuLight light) {
  Query q;
  q.origin = offsetRayOrigin(s.position, s.ng, l, frame.sceneScale);
  q.dir = l;
  q.dist = dist;
  q.radius = 0.0;
  q.mode = kTraceShadowHard;
  q.trace = true;
  if (areaLights() && light.radius > 0.0) {
    vec4 sampleDir = sampleSphereLight(q.origin, light.position, light.radius, nextRandom2());
    q.dir = sampleDir.xyz;
    q.dist = sampleDir.w;
    q.trace = sampleDir.w > 0.0;  // inside the light: nothing can occlude it
  } else if (softLights() && light.radius > 0.0) {
    q.radius = light.radius;
    q.mode = kTraceShadowSoft;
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
  q.mode = kTraceShadowHard;
  q.trace = dot(q.dir, s.ng) > 0.0;  // below the true surface: occluded by it
  sky = q.trace ? skyRadiance(q.dir, frame.ambientUp, frame.ambientSky, frame.ambientGround) : vec3(0.0);
  return q;
}

float traceQuery(Query q, inout uint steps) {
  HitInfo unused;
  unused.t = 0.0;
  unused.prim = 0u;
  unused.u = 0.0;
  unused.v = 0.0;
  if (!q.trace) return 1.0;
  // A constant mode where it can only be hard, so that no soft-shadow code is compiled.
  uint mode = softLights() ? q.mode : kTraceShadowHard;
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
};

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
  return t;
}

// The material of the medium a media entry (a primitive of the object) stands for.
uint mediumMaterial(uint prim) { return loadPrim(gPrims, prim).kindMaterial & 0xffffffu; }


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
  // One pass over the list: whether the hit's object is in it, the innermost medium, and the
  // innermost medium of another object (the one around it when leaving).
  uint object = loadObject(gObjects, s.prim);
  bool inside = false;
  float innermost = 1.0, around = 1.0;
  for (uint i = 0u; i < t.mediaCount; ++i) {
    float ior = loadMaterial(gMaterials, mediumMaterial(t.media[i])).ior;
    bool same = loadObject(gObjects, t.media[i]) == object;
    inside = inside || same;
    innermost = ior;
    if (!same) around = ior;
  }
  f.entering = !inside;  // not s.front: a closed mesh may be wound inward (two-sided triangles)
  f.ni = f.entering ? innermost : m.ior;
  f.nt = f.entering ? m.ior : around;
  return f;
}

// Equal indices on both sides: no interface at all (no reflection, no bend, no highlight).
bool invisibleInterface(Interface f) { return f.ni == f.nt; }

// The ray's weight at the end of its segment: Beer's law over the segment in the medium the
// ray is actually inside (docs/MODEL.md, "Media").
vec3 segmentWeight(RayTask t, bool found, float tHit) {
  vec3 w = t.weight;
  if (hasFeature(kFeatureDielectric) && t.mediaCount > 0u)
    w *= beerAttenuation(loadMaterial(gMaterials, mediumMaterial(t.media[t.mediaCount - 1u])).absorption,
                         found ? tHit : infinity());
  return w;
}

// The reflected and refracted children of a hit (docs/MODEL.md, "Ray tree"; `face` =
// interfaceAt(task, s, m) for a dielectric), each with a
// flag saying whether it is spawned: weight at or above minWeight, not zero, and below the
// maximum depth (checked by the caller).
void childRays(RayTask task, SurfaceHit s, GpuMaterial m, Interface face, vec3 weight, out RayTask refl,
               out bool haveRefl, out RayTask refr, out bool haveRefr) {
  RayTask child = task;
  child.depth = task.depth + 1u;
  refl = child;
  refr = child;
  haveRefl = false;
  haveRefr = false;
  if ((hasFeature(kFeatureMetal) && m.cls == kMaterialMetal) ||
      (hasFeature(kFeaturePolished) && m.cls == kMaterialPolished)) {
    refl.weight = weight * reflectionWeight(m.cls, m, s.ns, -task.dir);
    haveRefl = maxComponent(refl.weight) >= frame.minWeight && maxComponent(refl.weight) > 0.0;
  } else if (hasFeature(kFeatureDielectric) && m.cls == kMaterialDielectric) {
    bool entering = face.entering;
    Fresnel f = fresnelDielectric(task.dir, s.ns, face.ni, face.nt);
    if (invisibleInterface(face)) {
      f.ks = 0.0;
      f.kt = 1.0;
      f.tir = false;
      f.t = task.dir;
    }
    refl.weight = weight * f.ks;
    haveRefl = maxComponent(refl.weight) >= frame.minWeight && maxComponent(refl.weight) > 0.0;
    refr.weight = weight * f.kt;
    haveRefr = !f.tir && f.kt > 0.0 && maxComponent(refr.weight) >= frame.minWeight && maxComponent(refr.weight) > 0.0;
    refr.dir = f.t;
    if (dot(refr.dir, s.ng) >= 0.0) refr.dir = task.dir;  // shading normal tipped it back: go straight
    refr.origin = offsetRayOrigin(s.position, s.ng, refr.dir, frame.sceneScale);
    refr.kind = kStatRefraction;
    if (entering) {
      if (refr.mediaCount < kMaxMedia) refr.media[refr.mediaCount++] = s.prim;
    } else {
      // Remove this object (normally the innermost) from the ray's list.
      uint object = loadObject(gObjects, s.prim);
      uint j = 0u;
      for (uint i = 0u; i < task.mediaCount; ++i)
        if (loadObject(gObjects, task.media[i]) != object) refr.media[j++] = task.media[i];
      refr.mediaCount = j;
    }
  }
  refl.dir = mirrorReflect(task.dir, s.ns);
  if (dot(refl.dir, s.ng) <= 0.0) refl.dir = mirrorReflect(task.dir, s.ng);
  refl.origin = offsetRayOrigin(s.position, s.ng, refl.dir, frame.sceneScale);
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
