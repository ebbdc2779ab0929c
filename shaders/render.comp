#version 460
// The Whitted megakernel: one invocation per pixel of a tile (or of a frameless pixel list)
// walks the whole ray tree of one sample (docs/MODEL.md, "Ray tree") as a state machine that
// runs exactly one BVH query per iteration of its one loop: the closest hit of a tree ray, or
// one shadow, area-light or ambient ray of the hit being shaded. Lanes that shade and lanes
// that trace share the same traversal code in the same iteration, which is what a driver that
// runs both sides of every branch (lavapipe, ../shared/docs/LAVAPIPE.md) wants, and every
// iteration's work is bounded by one query, so the work per dispatch can be bounded too.
//
// Bounded work: every loop iteration is charged (traversal steps and primitive tests, light
// loops) against frame.loopBudget. Before an iteration could take an invocation past it, the
// sample is suspended into a continuation record, and a resume dispatch (push.resume) picks it
// up. The resume variant and a fresh variant specialised with kSaveState store the whole state
// (result so far, current ray, shading progress and the stacked rays) and go on where it
// stopped; the plain fresh variant stores one word of restart record instead, and the resume
// dispatch renders that sample again from its camera ray (its ray counts are dropped here).
// On lavapipe every store of the full record costs a loop over the lanes whether or not any
// lane suspends (a tenth of the default scene's frame), so the host compiles kSaveState only
// once a render has suspended (Renderer::freshKeyFor). Neither split changes the result: the
// same rays are traced with the same random numbers in the same order. loopBudgetExhausted()
// counts the invocations a driver's loop limit cut anyway (kStatTruncated), so a truncation is
// reported, never silent.
//
// Specialised (constant_id 0-3) to the scene's features, the shadow and ambient modes and the
// scene arrays' access path, so a scene of diffuse triangles compiles no dielectric, sphere or
// texture code.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
#extension GL_EXT_control_flow_attributes : require

#include "shared/gpu_types.h"
#define WHITTED_SCENE_TEXEL_BINDING 5  // kBindingScene
#define WHITTED_TRAVERSE_FILTER  // alpha and single-sided triangles (lib/whitted_shade.glsl)
#include "lib/traverse.glsl"  // constant_id 0: kFeatures, 3: kSceneTexel
#include "lib/scene_access.glsl"
#include "lib/offset.glsl"
#include "lib/fresnel.glsl"
#define WHITTED_SHADE_FEATURES kFeatures
#include "lib/shading.glsl"
#include "lib/pbr.glsl"
#include "lib/ambient.glsl"
#include "lib/random.glsl"
#include "lib/sampling.glsl"
#include "lib/dispatch.glsl"

layout(constant_id = 1) const uint kShadowMode = kShadowSoft;
layout(constant_id = 2) const uint kAmbientMode = kAmbientPaper;
// The resume variant (dispatches with push.resume > 0): only it compiles the code that loads
// continuation records; on lavapipe that code cost a fifth of every new sample's time when it
// was merely skipped at run time (965 against 770 ms for scenes/default.json at 1280x720).
layout(constant_id = 4) const bool kResume = false;
// Fresh variant: suspend a sample with its whole state (true) or as a restart record (false).
layout(constant_id = 5) const bool kSaveState = false;
// The AOV pass: the depth and normal of each pixel's centre ray, nothing else (dispatched
// before a tile's first sample when AOVs are asked for). In the sample kernel this code ran
// masked in every invocation whether AOVs were asked for or not: an eighth of its machine code.
layout(constant_id = 6) const bool kAovPass = false;
// Entries of the ray stack (KernelKey::stackEntries, set by renderer.cpp's withStack): at least
// the depth limit, since the stacked rays have distinct depths 1 .. maxDepth (see gStack).
layout(constant_id = 7) const uint kStackSize = kMaxRayDepth;
// The primary pass (Renderer::recordTile, --primary-pass on): a fresh variant that traces only
// the camera rays. A miss completes its sample (the background); a hit waits in a two-word
// record (kPhaseHit: the key and the hit) for the resume variant of the pass, which makes the
// camera ray again and shades it, and suspends a sample past the loop budget as a restart
// record for the normal resume variant. On lavapipe every subgroup runs the whole of the code
// on its path whatever its lanes need (../shared/docs/LAVAPIPE.md), so a subgroup of eight
// misses costs a full pass of the shading code; with the pass, only hits reach it, packed into
// subgroups by the records. Same rays, random numbers and order per sample: the image does not
// change. (It costs more than it saves where most pixels hit, so the host takes it per tile,
// for the tiles mostly background: Renderer::primaryTiles, docs/bench/optimizations.md.)
layout(constant_id = 8) const bool kPrimaryPass = false;

// 8 x 8: lavapipe vectorises along local x in 8 lanes; 64 invocations suit real GPUs too.
layout(local_size_x = 8, local_size_y = 8) in;

// The frame's parameters in a read-only storage buffer rather than a uniform buffer: lavapipe
// 22.3 inlines uniform-buffer values that decide branches and loops into a copy of the shader,
// re-optimised at every pipeline bind, whenever that halves the shader (it did once the AOV code
// left this kernel: every tile then cost a NIR optimisation, 2.0-2.4 s frames instead of 0.5 s;
// docs/bench/optimizations.md). Storage-buffer values are never inlined. The kernel reads the
// block once, at its entry: lavapipe loads a storage-buffer word as one scalar only where every
// lane is known to be active, and inside a branch or a loop as a loop over the lanes, while the
// copy is in registers. A GPU caches the words alike.
layout(std140, binding = kBindingFrame) readonly buffer FrameBlock { GpuFrame frameData; };
GpuFrame frame;
// The accumulation and AOV buffers by address (GpuFrame.accum, .aov): their bindings are
// clipped to maxStorageBufferRange, a vec4 per pixel up to 8.4 Mpixels on lavapipe.
layout(buffer_reference, std430, buffer_reference_align = 16) buffer PixelBuffer { vec4 px[]; };
layout(std430, binding = kBindingStats) buffer Stats { uint stats[]; };
layout(std430, binding = kBindingPixelList) readonly buffer PixelList { uint pixelList[]; };
layout(std430, binding = kBindingContinuations) buffer Continuations { vec4 cont[]; };
layout(push_constant) uniform Push { GpuRenderPush push; };

uint gRays[kStatCount];  // per-invocation ray counts, summed per subgroup at the end

// Counter-based random numbers: pixel, sample (mixed with the seed) and a running draw counter
// key the hash, so every draw of every sample is independent and reproducible.
uvec2 gPixel;
uint gSample;
uint gDraw;
vec2 nextRandom2() {
  return random2(uvec4(gPixel, gSample ^ (frame.frameSeed * 0x9e3779b9u), gDraw++));
}

#include "lib/whitted_shade.glsl"

// The walk continues with one child in registers; only the second child of a dielectric hit
// waits on the stack. A ray is stacked at a hit of depth d < maxDepth with depth d + 1, and
// while it waits only deeper rays are stacked above it: the stacked depths rise strictly from
// 1 to at most maxDepth, so kStackSize >= maxDepth entries always suffice. A scene without
// dielectrics never touches the stack.
// The stack is indexed with constants only (pushTask, popTask): an index that differs per lane
// makes the array a memory scatter and gather on lavapipe, 16 words per ray, about 2,000
// instructions of machine code for a push and a pop whatever kStackSize; selects on registers
// cost about 140 per entry.
RayTask gStack[kStackSize];
uint gTop;

void pushTask(RayTask t) {
  [[unroll]] for (uint k = 0u; k < kStackSize; ++k)
    if (k == gTop) gStack[k] = t;
  gTop += 1u;
}

RayTask popTask() {
  gTop -= 1u;
  RayTask t = gStack[0];
  [[unroll]] for (uint k = 1u; k < kStackSize; ++k)
    if (k == gTop) t = gStack[k];
  return t;
}

// ---- The state of one sample ----------------------------------------------------------

const uint kPhaseTrace = 0u;    // next query: the closest hit of `task`
const uint kPhaseAmbient = 1u;  // next query: ambient sample `sampleIndex` of the hit
const uint kPhaseLight = 2u;    // next query: shadow ray `sampleIndex` towards light `light`
const uint kPhaseRestart = 3u;  // a restart record: the sample begins again at its camera ray
const uint kPhaseHit = 4u;      // the closest hit of `task` is `hit`; its shading has not begun

struct Sample {
  vec3 result;     // radiance of the sample so far
  vec3 color;      // local shading of the current hit so far (weighted at the end)
  vec3 weight;     // the current ray's weight at its hit (Beer's law applied)
  vec3 ambientSum; // traced ambient: sky radiance summed over the samples so far
  HitInfo hit;     // the current ray's closest hit
  uint phase;
  uint light;      // kPhaseLight: the light being sampled
  uint sampleIndex;
  float visible;   // kPhaseLight: visibility summed over the light's samples so far
  uint hitDraw;    // gDraw when the hit's shading began: its samples draw hitDraw + slot
  RayTask task;    // the ray being traced or shaded
};

// The per-hit values derived from the state (recomputed, never stored).
SurfaceHit gSurface;
HitMaterial gHit;
GpuMaterial gMaterial;  // gHit.m
vec3 gKd;               // gHit.m.kd

Interface gInterface;  // of a dielectric hit: the media on both sides

void deriveHit(Sample st) {
  gSurface = surfaceAt(st.task.origin, st.task.dir, st.hit);
  gHit = hitMaterial(gSurface, st.task.dir, st.task.cone);
  gMaterial = gHit.m;
  gKd = gHit.m.kd;
  gInterface = interfaceAt(st.task, gSurface, gMaterial);
}

// ---- Continuation records (gpu_types.h, kBindingContinuations) --------------------------

uint recordBase(uint bank, uint slot) { return (bank * frame.contCapacity + slot) * kContRecordVec4; }
// The primary pass's hit records (two vec4: the key and the hit) lie packed at the head of
// their bank rather than one to a whole record's stride: a tile's hits then write a few pages
// instead of one or two words in every 1.2 KB (each a page touched, or a TLB miss).
// With a two-level tree a third vec4 holds the hit's instance.
const uint kHitRecordVec4 = kInstances ? 3u : 2u;
uint hitRecordBase(uint bank, uint slot) {
  return bank * frame.contCapacity * kContRecordVec4 + slot * kHitRecordVec4;
}

void storeTask(uint at, RayTask t) {
  vec4 a, b, c;
  uvec4 d;
  packTask(t, a, b, c, d);
  cont[at] = a;
  cont[at + 1u] = b;
  cont[at + 2u] = c;
  cont[at + 3u] = uintBitsToFloat(d);
}

RayTask loadTask(uint at) {
  return unpackTask(cont[at], cont[at + 1u], cont[at + 2u], floatBitsToUint(cont[at + 3u]));
}

// Whether a hit can have two children, one of which waits on the stack: a dielectric's
// reflection and refraction, or a partly transparent surface's reflection and the ray through.
bool twoChildren() { return hasFeature(kFeatureDielectric) || hasFeature(kFeatureBlend); }

// The record of a suspended sample. Word 0 is the whole of a restart record: the target index
// (pixel or list entry) it adds to, the phase, the sample index and the pixel (16 bits per
// axis); the state and the stack follow.
uvec4 recordKey(uint target, uint phase) { return uvec4(target, phase, gSample, gPixel.x | (gPixel.y << 16u)); }

void storeSample(uint base, uint target, Sample st) {
  cont[base] = uintBitsToFloat(recordKey(target, st.phase));
  cont[base + 1u] = vec4(st.result, uintBitsToFloat(gTop));
  // A pending visibility query takes its random numbers again from its slot (hitDraw), so
  // the split changes no random number.
  cont[base + 2u] = vec4(st.color, uintBitsToFloat(gDraw));
  cont[base + 3u] = vec4(st.weight, uintBitsToFloat(st.hitDraw));
  cont[base + 4u] = vec4(st.hit.t, uintBitsToFloat(st.hit.prim), st.hit.u, st.hit.v);
  cont[base + 5u] = vec4(st.visible, uintBitsToFloat(st.light), uintBitsToFloat(st.sampleIndex),
                         uintBitsToFloat(st.hit.inst));
  cont[base + 6u] = vec4(st.ambientSum, 0.0);
  storeTask(base + 7u, st.task);  // vec4 7..10; the stack follows at kContHeaderVec4
}

// ---- One iteration's work --------------------------------------------------------------

// Finds the next query of the hit being shaded, adding the terms that need no ray on the
// way; returns false when the hit's shading is complete. Lights whose terms are all zero
// (n.l <= 0) or not shadow-tested (the dielectric's highlight) take no ray.
bool nextShadingQuery(inout Sample st, out Query q, inout uint work) {
  q.trace = false;
  if (st.phase == kPhaseAmbient) {
    if (st.sampleIndex < frame.ambientSamples) {
      vec3 sky;
      gDraw = st.hitDraw + st.sampleIndex;
      q = ambientQuery(gSurface, sky);
      return true;
    }
    st.color += shadeAmbient(gMaterial.cls, gKd, gSurface.ns, -st.task.dir,
                             gHit.occlusion * st.ambientSum / float(frame.ambientSamples));
    st.phase = kPhaseLight;
    st.light = 0u;
    st.sampleIndex = 0u;
    st.visible = 0.0;
  }
  // kPhaseLight: continue with light st.light, sample st.sampleIndex.
  bool found = false;
  bool more = true;
  do {
    work += 1u;
    if (st.light >= frame.lightCount) {
      more = false;
    } else {
      GpuLight light = loadLight(gLights, st.light);
      vec3 l;
      float dist;
      bool lit = lightDirection(gSurface, light, l, dist);
      uint n = shadowSamples(light);
      if (lit && st.sampleIndex < n && lightShadowTested(gMaterial)) {
        gDraw = st.hitDraw + lightSlot(st.light, st.sampleIndex);
        q = shadowQuery(gSurface, l, dist, light);
        found = true;
        more = false;
      } else {
        if (lit && st.sampleIndex >= n) {
          // All samples of this light are in: its terms with s = the visible fraction.
          float s = st.visible / float(n);
          if (s > 0.0)
            st.color += shadeDirect(gMaterial.cls, gMaterial, gKd, gSurface.ns, -st.task.dir, l, lightColor(light, l), s);
        } else if (lit) {
          st.color += shadeDirect(gMaterial.cls, gMaterial, gKd, gSurface.ns, -st.task.dir, l, lightColor(light, l), 1.0);
        }
        st.light += 1u;
        st.sampleIndex = 0u;
        st.visible = 0.0;
      }
    }
  } while (more);
  return found;
}

// The hit's shading is complete (or the ray missed: spawn false): weight its colour into the
// result and continue with a child or a stacked ray. Returns false when the sample's tree is
// complete.
bool finishHit(inout Sample st, bool spawn) {
  // (On a miss st.color is 0: the stale opacity of an earlier hit multiplies nothing.)
  st.result += st.weight * (st.color * gHit.opacity);
  if (spawn) gDraw = st.hitDraw + hitSampleSlots();  // past every slot of the hit
  bool haveNext = false;
  RayTask next = st.task;
  if (spawn && st.task.depth < frame.maxDepth) {
    RayTask refl, refr;
    bool haveRefl, haveRefr;
    childRays(st.task, gSurface, gHit, gInterface, st.weight, refl, haveRefl, refr, haveRefr);
    if (haveRefl) {
      next = refl;
      haveNext = true;
    }
    if (twoChildren() && haveRefr) {
      // The reflected ray waits; follow the refracted (or straight-through) one.
      if (haveNext && gTop < kStackSize) pushTask(next);
      next = refr;
      haveNext = true;
    }
  }
  if (!haveNext && twoChildren() && gTop > 0u) {
    next = popTask();
    haveNext = true;
  }
  st.task = next;
  st.phase = kPhaseTrace;
  return haveNext;
}

// The closest hit of a tree ray (prim ~0 and t = 3e38 on a miss); `work` grows by the
// traversal's loop iterations.
HitInfo closestHitOf(RayTask task, inout uint work) {
  HitInfo hit;
  hit.t = 3.0e38;
  hit.prim = 0xffffffffu;
  hit.u = 0.0;
  hit.v = 0.0;
  hit.inst = kNoInstance;
  traverseBvh(gNodes, gPrims, makeRay(task.origin, task.dir), 0.0, 3.0e38, kTraceClosest, 0.0, hit, work);
  return hit;
}

// The state of a new hit of st.task (found: st.hit holds it), before its shading.
void beginHit(inout Sample st, bool found) {
  st.weight = segmentWeight(st.task, found, st.hit.t);
  st.color = vec3(0.0);
  st.light = 0u;
  st.sampleIndex = 0u;
  st.visible = 0.0;
  st.ambientSum = vec3(0.0);
  st.phase = kPhaseLight;
  st.hitDraw = gDraw;
}

// The shading of a hit begins (deriveHit done): its emission, and the analytic ambient or the
// traced ambient's first phase.
void beginShading(inout Sample st) {
  st.color = gHit.emission;
  // A dielectric between equal indices is no surface: no highlight either.
  if (hasFeature(kFeatureDielectric) && gMaterial.cls == kMaterialDielectric && invisibleInterface(gInterface))
    st.light = frame.lightCount;
  if (hasAmbientTerm(gMaterial.cls)) {
    if (kAmbientMode == kAmbientTraced) {
      st.phase = kPhaseAmbient;
    } else {
      st.color += shadeAmbient(gMaterial.cls, gKd, gSurface.ns, -st.task.dir, gHit.occlusion * ambientAnalytic(gSurface));
    }
  }
}

// The closest hit of st.task is in st.hit (prim ~0 on a miss): start shading it.
// Returns false for a miss (its background is added; the hit has no shading and no children).
bool startHit(inout Sample st) {
  bool found = st.hit.prim != 0xffffffffu;
  beginHit(st, found);
  if (!found) {
    st.result += st.weight * missRadiance(st.task.dir);
    return false;
  }
  deriveHit(st);
  beginShading(st);
  return true;
}

// Whether every light takes at most one ray per hit and nothing else is sampled: the shading
// loop is then the plain loop over lights.
bool oneRayPerLight() { return !areaLights() && kAmbientMode != kAmbientTraced; }

// ---- The walk --------------------------------------------------------------------------

// Runs the sample until its tree is complete (returns true) or its next query could take the
// invocation past the loop budget (returns false: the caller suspends it). Two loops: the tree
// (one closest hit per iteration, with the closest-hit traversal compiled on its own) and,
// inside it, the hit's visibility queries (shadow, area-light and ambient rays: the shadow
// traversal on its own), with the shading code once, in the inner loop.
bool runSample(inout Sample st) {
  bool alive = true;
  bool suspended = false;
  uint used = 0u;     // loop iterations charged so far
  uint largest = 0u;  // the largest charge of one query seen
  uint work = 0u;
  // A resumed sample in a shading phase recomputes its hit and goes on with its next query;
  // one the primary pass suspended at its hit (kPhaseHit) begins that hit's shading.
  bool resumedShading = st.phase != kPhaseTrace;
  bool primaryHit = kResume && kPrimaryPass && st.phase == kPhaseHit;
  if (primaryHit) {
    gRays[kStatPrimary] += 1u;  // the primary pass counted only its misses
    beginHit(st, true);
  }
  if (resumedShading) deriveHit(st);
  if (primaryHit) beginShading(st);
  do {
    // Lavapipe charges a loop iteration to every lane of the subgroup while any lane runs it:
    // the subgroup's charge is the largest lane's.
    used = subgroupMax(used);
    largest = subgroupMax(largest);
    bool shading = true;
    if (!resumedShading) {
      if (used + 2u * largest + 16u > frame.loopBudget) {
        suspended = true;
      } else {
        work = 0u;
        HitInfo hit = closestHitOf(st.task, work);
        // Constant indices only: a per-lane index into a local array is a scatter on lavapipe.
        gRays[kStatPrimary] += st.task.kind == kStatPrimary ? 1u : 0u;
        gRays[kStatReflection] += st.task.kind == kStatReflection ? 1u : 0u;
        gRays[kStatRefraction] += st.task.kind == kStatRefraction ? 1u : 0u;
        st.hit = hit;
        shading = startHit(st);
        uint charge = subgroupMax(work) + 1u;
        used += charge;
        largest = max(largest, charge);
      }
    }
    resumedShading = false;
    if (suspended) break;
    // The hit's visibility queries.
    bool first = true;
    bool more = shading;
    Query q;
    q.trace = false;
    if (oneRayPerLight()) {
      // Hard or soft shadows and an analytic ambient: one iteration per light, as many as the
      // general loop (the else) minus the pass that only finds the first query.
      uint cls = gMaterial.cls;
      if (more && st.light < frame.lightCount) do {
        if (used + 2u * largest + 16u > frame.loopBudget) {
          suspended = true;
          break;
        }
        GpuLight light = loadLight(gLights, st.light);
        vec3 l;
        float dist;
        bool lit = lightDirection(gSurface, light, l, dist);
        float sh = 1.0;
        work = 0u;
        if (lit && lightShadowTested(gMaterial)) {
          q = shadowQuery(gSurface, l, dist, light);
          sh = traceQuery(q, work);
          gRays[kStatShadow] += 1u;
        }
        if (lit && sh > 0.0)
          st.color += shadeDirect(cls, gMaterial, gKd, gSurface.ns, -st.task.dir, l, lightColor(light, l), sh);
        st.light += 1u;
        uint charge = subgroupMax(work) + 1u;
        used += charge;
        largest = max(largest, charge);
      } while (st.light < frame.lightCount);
    } else {
      // Area lights or the traced ambient. (Inside the else: on lavapipe a loop whose condition
      // is false on entry still runs its body once, masked; here that was a tenth of the frame.)
      if (more) do {
        if (!first) {
          if (used + 2u * largest + 16u > frame.loopBudget) {
            suspended = true;
            break;
          }
          work = 0u;
          float answer = traceQuery(q, work);
          if (st.phase == kPhaseAmbient) {
            if (q.trace) gRays[kStatOther] += 1u;
            if (q.trace && answer > 0.0)
              st.ambientSum += skyRadiance(q.dir, frame.ambientUp, frame.ambientSky, frame.ambientGround);
          } else {
            if (q.trace) gRays[kStatShadow] += 1u;
            st.visible += answer;
          }
          st.sampleIndex += 1u;
        }
        first = false;
        more = nextShadingQuery(st, q, work);
        uint charge = subgroupMax(work) + 1u;
        used += charge;
        largest = max(largest, charge);
      } while (more);
    }
    if (!suspended) alive = finishHit(st, shading);
  } while (alive && !suspended);
  return !suspended;
}

// The primary pass (kPrimaryPass): the camera ray's closest hit. Returns true for a miss, its
// background added to st.result as startHit adds it; a hit is left in st (kPhaseHit) for the
// caller to suspend.
bool tracePrimary(inout Sample st) {
  uint work = 0u;
  HitInfo hit = closestHitOf(st.task, work);
  st.hit = hit;
  if (hit.prim != 0xffffffffu) {
    st.phase = kPhaseHit;
    return false;
  }
  gRays[kStatPrimary] += 1u;  // (a hit's camera ray is counted where it is shaded)
  st.weight = segmentWeight(st.task, false, hit.t);
  st.result += st.weight * missRadiance(st.task.dir);
  return true;
}

// ---- Entry -----------------------------------------------------------------------------

void addToTarget(uint target, bool listMode, vec3 radiance) {
  radiance = finiteOrZero(radiance);
  // One load and one store whichever way (each a loop over the lanes on lavapipe).
  PixelBuffer accum = PixelBuffer(frame.accum);
  vec4 old = accum.px[target];
  vec4 sum = old + vec4(radiance, 1.0);
  if (listMode && push.blend > 0.0) {
    // Frameless rendering with exponential decay: the pixel keeps a running blend whose
    // weight w says how many samples it stands for, so the host divides as usual.
    vec3 mean = old.w > 0.0 ? old.rgb / old.w : radiance;
    sum = vec4(mix(mean, radiance, push.blend), 1.0);
  }
  accum.px[target] = sum;
}

// A new sample of gPixel (gSample set): the camera ray through its jittered position.
Sample newSample() {
  gDraw = 0u;
  vec2 offset = frame.spp == 1u ? vec2(0.5) : stratifiedOffset(gSample, frame.spp, nextRandom2());
  Sample st;
  st.result = vec3(0.0);
  st.color = vec3(0.0);
  st.weight = vec3(1.0);
  st.ambientSum = vec3(0.0);
  st.phase = kPhaseTrace;
  st.light = 0u;
  st.sampleIndex = 0u;
  st.visible = 0.0;
  st.hitDraw = 0u;
  st.hit.t = 0.0;
  st.hit.prim = 0xffffffffu;
  st.hit.u = 0.0;
  st.hit.v = 0.0;
  st.hit.inst = kNoInstance;
  st.task = cameraTask(cameraRay(vec2(gPixel) + offset));
  return st;
}

// The AOV pass over a tile (pixelCentreAov of each of its pixels).
void aovPass() {
  uvec2 pixel = uvec2(push.tileX, push.tileY) + gl_GlobalInvocationID.xy;
  bool onImage = gl_GlobalInvocationID.x < frame.tileWidth && gl_GlobalInvocationID.y < frame.tileHeight &&
                 inRegion(pixel);
  if (onImage) PixelBuffer(frame.aov).px[regionIndex(pixel)] = pixelCentreAov(pixel);
}

void main() {
  frame = frameData;  // first, where every lane is active
  for (uint i = 0u; i < kStatCount; ++i) gRays[i] = 0u;
  bindScene();
  if (kAovPass) {
    aovPass();
    return;
  }
  bool listMode = (frame.flags & kFrameFlagPixelList) != 0u;
  bool onImage;
  uint target = 0u;  // accumulation index of the pixel
  Sample st;
  gTop = 0u;
  uint slot = gl_WorkGroupID.x * 64u + gl_LocalInvocationIndex +
              gl_WorkGroupID.y * gl_NumWorkGroups.x * 64u;
  if (kResume) {
    // Workgroup x takes the records of group (x * stride) mod groups (resume_args.comp), so
    // lavapipe's threads do not split the records into a first and a second half.
    uint stride = max(stats[kStatResumeStride], 1u);
    slot = ((gl_WorkGroupID.x * stride) % max(gl_NumWorkGroups.x, 1u)) * 64u + gl_LocalInvocationIndex;
    // Resume the records of bank resume - 1 (a one-dimensional dispatch over its count).
    uint bank = push.resume - 1u;
    onImage = slot < min(stats[kStatPending + bank], frame.contCapacity);
    // (The primary pass's variant reads the packed hit records: hitRecordBase.)
    uint base = kPrimaryPass ? hitRecordBase(bank, onImage ? slot : 0u) : recordBase(bank, onImage ? slot : 0u);
    uvec4 key = onImage ? floatBitsToUint(cont[base]) : uvec4(0u);
    target = key.x;
    gSample = key.z;
    gPixel = uvec2(key.w & 0xffffu, key.w >> 16u);
    if (kPrimaryPass) {
      // The primary pass's records: a hit (the camera ray and its random numbers are the
      // sample's first, made again) or a restart record.
      st = newSample();
      if (key.y == kPhaseHit) {
        vec4 h = cont[base + 1u];
        st.hit.t = h.x;
        st.hit.prim = floatBitsToUint(h.y);
        st.hit.u = h.z;
        st.hit.v = h.w;
        if (kInstances) st.hit.inst = floatBitsToUint(cont[base + 2u].x);
        st.phase = kPhaseHit;
      }
    } else if (key.y == kPhaseRestart) {
      st = newSample();
    } else if (onImage) {
      vec4 h1 = cont[base + 1u], h2 = cont[base + 2u], h3 = cont[base + 3u];
      vec4 h4 = cont[base + 4u], h5 = cont[base + 5u], h6 = cont[base + 6u];
      st.phase = key.y;
      st.result = h1.xyz;
      gTop = floatBitsToUint(h1.w);
      st.color = h2.xyz;
      gDraw = floatBitsToUint(h2.w);
      st.weight = h3.xyz;
      st.hitDraw = floatBitsToUint(h3.w);
      st.hit.t = h4.x;
      st.hit.prim = floatBitsToUint(h4.y);
      st.hit.u = h4.z;
      st.hit.v = h4.w;
      st.visible = h5.x;
      st.light = floatBitsToUint(h5.y);
      st.sampleIndex = floatBitsToUint(h5.z);
      st.hit.inst = floatBitsToUint(h5.w);
      st.ambientSum = h6.xyz;
      st.task = loadTask(base + 7u);
      if (twoChildren()) {
        [[unroll]] for (uint k = 0u; k < kStackSize; ++k)
          if (k < gTop) gStack[k] = loadTask(base + kContHeaderVec4 + 4u * k);
      }
    }
  } else {
    const uvec2 group = permutedGroup(push.groupStride);  // lib/dispatch.glsl
    uint row = group.y;
    uvec2 inTile = group * gl_WorkGroupSize.xy + gl_LocalInvocationID.xy;
    uvec2 pixel = uvec2(push.tileX, push.tileY) + inTile;
    onImage = inTile.x < frame.tileWidth && inTile.y < frame.tileHeight;
    if (listMode) {
      // Each workgroup renders 64 consecutive list entries: one coherent chunk of the
      // Hilbert order (the list is dispatched as 8 groups along x).
      uint i = (row * gl_NumWorkGroups.x + group.x) * 64u + gl_LocalInvocationIndex;
      onImage = i < push.listCount;
      uint packed = onImage ? pixelList[push.listOffset + i] : 0u;
      pixel = uvec2(packed & 0xffffu, packed >> 16u);
    }
    onImage = onImage && inRegion(pixel);
    target = regionIndex(pixel);
    gPixel = pixel;
    gSample = push.sampleBase;
    st = newSample();
  }

  bool complete = true;
  if (onImage) complete = kPrimaryPass && !kResume ? tracePrimary(st) : runSample(st);
  if (onImage && complete) addToTarget(target, listMode, st.result);
  // What a suspended sample leaves: its whole state (the resume variant; a fresh variant with
  // kSaveState), its camera ray's hit (the primary pass), or a restart record (a fresh variant
  // without kSaveState; the resume variant of the primary pass's records).
  bool primaryRecord = kPrimaryPass && !kResume;
  bool restart = kPrimaryPass ? kResume : !kResume && !kSaveState;
  // Suspend into the other bank (a fresh dispatch writes bank 0). The subgroup's suspended
  // lanes take consecutive records with one atomic: atomics on one counter from every lane
  // contend between lavapipe's threads.
  uint bank = kResume && push.resume == 1u ? 1u : 0u;
  bool suspend = onImage && !complete;
  uvec4 ballot = subgroupBallot(suspend);
  uint first = 0u;
  uint suspending = subgroupBallotBitCount(ballot);
  // (An atomic under a false condition is not executed: lavapipe runs it lane by lane, masked.)
  if (subgroupElect() && suspending > 0u) first = atomicAdd(stats[kStatPending + bank], suspending);
  first = subgroupBroadcastFirst(first);
  if (suspend) {
    uint index = first + subgroupBallotExclusiveBitCount(ballot);
    if (index < frame.contCapacity) {
      uint base = primaryRecord ? hitRecordBase(bank, index) : recordBase(bank, index);
      if (primaryRecord) {
        cont[base] = uintBitsToFloat(recordKey(target, kPhaseHit));
        cont[base + 1u] = vec4(st.hit.t, uintBitsToFloat(st.hit.prim), st.hit.u, st.hit.v);
        if (kInstances) cont[base + 2u] = vec4(uintBitsToFloat(st.hit.inst), 0.0, 0.0, 0.0);
      } else if (restart) {
        cont[base] = uintBitsToFloat(recordKey(target, kPhaseRestart));
      } else {
        storeSample(base, target, st);
        if (twoChildren()) {
          [[unroll]] for (uint k = 0u; k < kStackSize; ++k)
            if (k < gTop) storeTask(base + kContHeaderVec4 + 4u * k, gStack[k]);
        }
      }
    } else {
      gRays[kStatTruncated] += 1u;  // no record left: the sample is lost, and counted
    }
    // A restarted sample counts its rays when it runs again.
    if (restart)
      for (uint i = 0u; i <= kStatOther; ++i) gRays[i] = 0u;
  }
  if (onImage && loopBudgetExhausted()) gRays[kStatTruncated] += 1u;
  // The counters summed over the subgroup four at a time, then lane k adds counter k: one
  // atomic instruction for the eight, where an elected lane adding each ran eight (on lavapipe
  // every atomic and subgroup operation is a loop over the lanes).
  uvec4 sumLow = subgroupAdd(uvec4(gRays[0], gRays[1], gRays[2], gRays[3]));
  uvec4 sumHigh = subgroupAdd(uvec4(gRays[4], gRays[5], gRays[6], gRays[7]));
  for (uint k = gl_SubgroupInvocationID; k < kStatPending; k += gl_SubgroupSize) {
    uint total = k < 4u ? sumLow[k] : sumHigh[k - 4u];
    if (total > 0u) atomicAdd(stats[k], total);
  }
}
