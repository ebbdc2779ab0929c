#version 460
// The wavefront renderer's kernels (docs/wavefront.md): one module, five pipelines chosen by
// specialization constant 3 (kWaveStage*), so that the trace pipeline holds only traversal and
// the shade pipeline only shading. A pass traces one sample of a range of a tile's pixels:
//   generate  camera rays into queue half 0 (and the AOVs of the pixel-centre rays);
//   per depth level, with indirect dispatches sized by the queue counter on the device:
//     trace   the closest hit of every ray of the current half;
//     shade   Beer's law, local shading with its shadow and ambient rays traced inline, the
//             weighted radiance added to the pixel, children appended to the other half;
//     advance one invocation: the next level's dispatch size, the consumed half emptied;
//   resolve   the pass's radiance into the accumulation buffer (rgb sum, w sample count).
// The semantics are those of render.comp's ray tree; only the order of the tree's walk (breadth
// first here) and the random-number keys of rays below the camera ray differ.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require
#extension GL_KHR_shader_subgroup_arithmetic : require

#include "shared/gpu_types.h"
#define WHITTED_SCENE_TEXEL_BINDING 8  // bindings 8..14: the scene arrays (kScene*)
#define WHITTED_SCENE_TEXEL_CONSTANT_ID 4
#define WHITTED_TRAVERSE_FILTER  // alpha and single-sided triangles (lib/whitted_shade.glsl)
#include "lib/traverse.glsl"  // constant_id 0: kFeatures, 4: kSceneTexel
#include "lib/scene_access.glsl"
#include "lib/offset.glsl"
#include "lib/fresnel.glsl"
#define WHITTED_SHADE_FEATURES kFeatures
#include "lib/shading.glsl"
#include "lib/pbr.glsl"
#include "lib/ambient.glsl"
#include "lib/random.glsl"
#include "lib/sampling.glsl"

layout(constant_id = 1) const uint kShadowMode = kShadowSoft;
layout(constant_id = 2) const uint kAmbientMode = kAmbientPaper;
layout(constant_id = 3) const uint kStage = kWaveStageTrace;

layout(local_size_x = 64) in;

// A read-only storage buffer, not a uniform buffer, copied once at the entry: render.comp says why.
layout(std140, binding = kBindingFrame) readonly buffer FrameBlock { GpuFrame frameData; };
GpuFrame frame;
// The accumulation and AOV buffers by address, as in render.comp (GpuFrame.accum, .aov).
layout(buffer_reference, std430, buffer_reference_align = 16) buffer PixelBuffer { vec4 px[]; };
layout(std430, binding = kBindingStats) buffer Stats { uint stats[]; };
layout(std430, binding = kBindingWaveControl) buffer Control { uint control[]; };
layout(std430, binding = kBindingWaveQueue) buffer Queue { GpuWaveRay queue[]; };
layout(std430, binding = kBindingWaveHits) buffer Hits { GpuWaveHit hits[]; };
layout(std430, binding = kBindingWaveRadiance) buffer Radiance { uint radiance[]; };
layout(push_constant) uniform Push { GpuWavePush push; };

// Ray counts of this invocation, summed per subgroup into the pass's counters at the end.
uint gRays[kStatCount];
void flushRayCounts() {
  for (uint k = 0u; k < kStatCount; ++k) {
    uint total = subgroupAdd(gRays[k]);
    if (subgroupElect() && total > 0u) atomicAdd(stats[push.statSlot * kStatCount + k], total);
  }
}

uvec2 pixelOf(uint tileLocal) {
  return uvec2(push.tileX + tileLocal % push.tileWidth, push.tileY + tileLocal / push.tileWidth);
}

uint sampleKey() { return push.sampleIndex ^ (frame.frameSeed * 0x9e3779b9u); }

// Random numbers: the camera ray (path 1) draws from render.comp's key (pixel, sample, draw
// counter); a deeper ray shifts its path into the key's x word above the pixel column (< 2^14),
// so every ray of the tree has a stream of its own, independent of the order of the walk.
uvec2 gPixel;
uint gPath;
uint gDraw;
vec2 nextRandom2() {
  return random2(uvec4(gPixel.x + ((gPath - 1u) << 14u), gPixel.y, sampleKey(), gDraw++));
}

#include "lib/whitted_shade.glsl"

RayTask taskOf(GpuWaveRay r) {
  return unpackTask(vec4(r.origin, uintBitsToFloat(r.packed)), vec4(r.dir, r.cone), vec4(r.weight, r.tStart), r.media);
}

GpuWaveRay waveRayOf(RayTask t, uint pixel, uint path) {
  vec4 a, b, c;
  uvec4 d;
  packTask(t, a, b, c, d);
  GpuWaveRay r;
  r.origin = a.xyz;
  r.pixel = pixel;
  r.dir = b.xyz;
  r.packed = floatBitsToUint(a.w);
  r.weight = c.xyz;
  r.path = path;
  r.media = d;
  r.cone = b.w;
  r.tStart = c.w;
  r.pad0 = 0u;
  r.pad1 = 0u;
  return r;
}

// ---- Stage: generate -------------------------------------------------------------------

void generateMain() {
  uint i = gl_GlobalInvocationID.x;
  if (i == 0u) {
    // The level-0 queue is the pass, in order; the other half starts empty.
    control[kWaveControlCount0] = push.passCount;
    control[kWaveControlCount0 + 1u] = 0u;
    control[kWaveControlArgs] = (push.passCount + kWaveLocalSize - 1u) / kWaveLocalSize;
    control[kWaveControlArgs + 1u] = 1u;
    control[kWaveControlArgs + 2u] = 1u;
  }
  if (i >= push.passCount) return;
  uint local = push.passBegin + i;
  uvec2 pixel = pixelOf(local);
  for (uint c = 0u; c < kWaveRadianceWords; ++c) radiance[local * kWaveRadianceWords + c] = 0u;
  gPixel = pixel;
  gPath = 1u;
  gDraw = 0u;
  vec2 offset = frame.spp == 1u ? vec2(0.5) : stratifiedOffset(push.sampleIndex, frame.spp, nextRandom2());
  queue[i] = waveRayOf(cameraTask(cameraRay(vec2(pixel) + offset)), local, 1u);

  if ((frame.flags & kFrameFlagWriteAov) != 0u && push.sampleIndex == 0u) {
    bindScene();
    PixelBuffer(frame.aov).px[regionIndex(pixel)] = pixelCentreAov(pixel);
  }
}

// ---- Stage: trace ----------------------------------------------------------------------

void traceMain() {
  for (uint k = 0u; k < kStatCount; ++k) gRays[k] = 0u;
  uint i = gl_GlobalInvocationID.x;
  if (i < control[kWaveControlCount0 + push.parity]) {
    bindScene();
    GpuWaveRay r = queue[push.parity * push.capacity + i];
    gRays[(r.packed >> 8u) & 0xffu] += 1u;
    HitInfo hit;
    traceClosest(gNodes, gPrims, r.origin, r.dir, 0.0, 3.0e38, hit);  // a miss leaves prim ~0
    hits[i] = GpuWaveHit(hit.t, hit.prim, hit.u, hit.v, hit.inst, 0u, 0u, 0u);
    if (loopBudgetExhausted()) gRays[kStatTruncated] += 1u;
  }
  flushRayCounts();
}

// ---- Stage: shade ----------------------------------------------------------------------

// Local shading of a hit with its shadow and ambient rays traced inline (the megakernel
// interleaves the same queries with its walk instead), for the hit's sample slots [begin, end)
// (lib/whitted_shade.glsl, ambientSlots): the shade stage runs once per chunk of slots, so that
// no invocation traces more than a chunk's queries whatever the sample counts. Every term is
// linear in its samples' sum, so each chunk adds its share; the terms that take no sample
// (emission, the analytic ambient, lights that are not shadow-tested) come with the chunk that
// begins at slot 0.
vec3 localShading(SurfaceHit s, HitMaterial hm, vec3 d, uint begin, uint end, inout uint steps) {
  GpuMaterial m = hm.m;
  vec3 kd = m.kd;
  vec3 v = -d;
  bool first = begin == 0u;
  uint hitDraw = gDraw;
  vec3 color = first ? hm.emission : vec3(0.0);
  uint cls = m.cls;
  if (hasAmbientTerm(cls)) {
    if (kAmbientMode == kAmbientTraced) {
      vec3 sum = vec3(0.0);
      // Bottom-tested loops here and below: lavapipe runs the body of a loop once more, masked,
      // after its last lane leaves at the top (../shared/docs/LAVAPIPE.md).
      uint kEnd = min(end, frame.ambientSamples);
      uint k = begin;
      if (k < kEnd) do {
        vec3 sky;
        gDraw = hitDraw + k;
        Query q = ambientQuery(s, sky);
        if (q.trace) {
          gRays[kStatOther] += 1u;
          if (traceQuery(q, steps) > 0.0) sum += sky;
        }
        k += 1u;
      } while (k < kEnd);
      color += shadeAmbient(cls, kd, s.ns, v, hm.occlusion * (sum / float(frame.ambientSamples)));
    } else if (first) {
      color += shadeAmbient(cls, kd, s.ns, v, hm.occlusion * ambientAnalytic(s));
    }
  }
  uint i = 0u;
  if (i < frame.lightCount) do {
    // This light's slots in the chunk: [lo, hi) of its samples.
    GpuLight light = loadLight(gLights, i);
    uint slot0 = lightSlot(i, 0u);
    uint n = shadowSamples(light);
    uint lo = clamp(begin, slot0, slot0 + n) - slot0;
    uint hi = clamp(end, slot0, slot0 + n) - slot0;
    bool tested = lightShadowTested(m);
    vec3 l;
    float dist;
    bool lit = (tested ? lo < hi : first) && lightDirection(s, light, l, dist);
    float sh = 1.0;
    if (lit && tested) {
      float visible = 0.0;
      uint k = lo;
      do {
        gDraw = hitDraw + slot0 + k;
        Query q = shadowQuery(s, l, dist, light);
        if (q.trace) gRays[kStatShadow] += 1u;
        visible += traceQuery(q, steps);
        k += 1u;
      } while (k < hi);
      sh = visible / float(n);
    }
    if (lit && sh > 0.0) color += shadeDirect(cls, m, kd, s.ns, v, l, lightColor(light, l), sh);
    i += 1u;
  } while (i < frame.lightCount);
  return color * hm.opacity;
}

// Adds a contribution to a pixel's radiance (kWaveRadianceWords): each channel in signed 64-bit
// fixed point of 2^-32 units, by two core 32-bit integer atomics (the low word's carry goes to
// the high word with it). Float additions in the order the invocations happen to run (a
// compare-and-swap loop, before) gave images that differed in the last bits from run to run;
// integer sums are the same in any order. A value the format cannot hold (NaN, infinite,
// |x| >= 2^31) sets the pixel's flag, and the resolve drops the sample as render.comp drops a
// non-finite one. The truncation to 2^-32 (2.3e-10) is far below a float's resolution at 1.
const float kFixedOne = 4294967296.0;  // 2^32
void addRadiance(uint pixel, vec3 x) {
  uint base = pixel * kWaveRadianceWords;
  for (uint c = 0u; c < 3u; ++c) {
    float a = abs(x[c]);
    if (!(a < 2147483648.0)) {  // also true for NaN
      atomicOr(radiance[base + kWaveRadianceFlag], 1u);
      continue;
    }
    float whole = floor(a);
    uint hi = uint(whole), lo = uint((a - whole) * kFixedOne);
    if (x[c] < 0.0) {  // two's complement of the 64-bit magnitude
      hi = ~hi + (lo == 0u ? 1u : 0u);
      lo = ~lo + 1u;
    }
    uint old = atomicAdd(radiance[base + 2u * c], lo);
    uint carry = old + lo < old ? 1u : 0u;
    if (hi + carry != 0u) atomicAdd(radiance[base + 2u * c + 1u], hi + carry);
  }
}

// The channel C of a pixel's radiance sum (addRadiance).
float radianceSum(uint base, uint c) {
  return float(int(radiance[base + 2u * c + 1u])) + float(radiance[base + 2u * c]) / kFixedOne;
}

void emit(GpuWaveRay child) {
  uint slot = atomicAdd(control[kWaveControlCount0 + (push.parity ^ 1u)], 1u);
  if (slot < push.capacity) {
    queue[(push.parity ^ 1u) * push.capacity + slot] = child;
  } else {
    gRays[kWaveStatDropped] += 1u;
  }
}

void shadeMain() {
  for (uint k = 0u; k < kStatCount; ++k) gRays[k] = 0u;
  uint i = gl_GlobalInvocationID.x;
  bool queued = i < control[kWaveControlCount0 + push.parity];
  if (queued) {
    bindScene();
    GpuWaveRay r = queue[push.parity * push.capacity + i];
    GpuWaveHit h = hits[i];
    RayTask task = taskOf(r);
    bool found = h.prim != 0xffffffffu;
    vec3 weight = segmentWeight(task, found, h.t);
    vec3 result;
    if (!found) {
      result = push.slotBegin == 0u ? weight * missRadiance(r.dir) : vec3(0.0);
    } else {
      gPixel = pixelOf(r.pixel);
      gPath = r.path;
      gDraw = frame.spp == 1u ? 0u : 1u;  // the camera ray's draw 0 went to the pixel offset
      HitInfo hit;
      hit.t = h.t;
      hit.prim = h.prim;
      hit.u = h.u;
      hit.v = h.v;
      hit.inst = h.inst;
      SurfaceHit s = surfaceAt(r.origin, r.dir, hit);
      HitMaterial hm = hitMaterial(s, r.dir, task.cone);
      GpuMaterial m = hm.m;
      uint steps = 0u;
      Interface face = interfaceAt(task, s, m);
      bool invisible = hasFeature(kFeatureDielectric) && m.cls == kMaterialDielectric && invisibleInterface(face);
      result = invisible ? vec3(0.0) : weight * localShading(s, hm, r.dir, push.slotBegin, push.slotEnd, steps);
      if (push.slotBegin == 0u && task.depth < frame.maxDepth) {
        RayTask refl, refr;
        bool haveRefl, haveRefr;
        childRays(task, s, hm, face, weight, refl, haveRefl, refr, haveRefr);
        if (haveRefl) emit(waveRayOf(refl, r.pixel, r.path * 2u));
        if (haveRefr) emit(waveRayOf(refr, r.pixel, r.path * 2u + 1u));
      }
    }
    // Zero adds nothing; NaN and infinity do (the resolve drops a non-finite sample whole).
    if (result != vec3(0.0)) addRadiance(r.pixel, result);
  }
  if (queued && loopBudgetExhausted()) gRays[kStatTruncated] += 1u;
  flushRayCounts();
}

// ---- Stage: advance --------------------------------------------------------------------

void advanceMain() {
  if (gl_GlobalInvocationID.x != 0u) return;
  uint filled = push.parity;  // the half the shade stage just appended to
  uint count = min(control[kWaveControlCount0 + filled], push.capacity);
  control[kWaveControlCount0 + filled] = count;
  control[kWaveControlCount0 + (filled ^ 1u)] = 0u;
  control[kWaveControlArgs] = (count + kWaveLocalSize - 1u) / kWaveLocalSize;
  control[kWaveControlArgs + 1u] = 1u;
  control[kWaveControlArgs + 2u] = 1u;
}

// ---- Stage: resolve --------------------------------------------------------------------

void resolveMain() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= push.passCount) return;
  // A pass that lost rays is not kept (the host retries it in smaller passes) unless told to.
  if (stats[push.statSlot * kStatCount + kWaveStatDropped] != 0u && push.commit == 0u) return;
  uint local = push.passBegin + i;
  uvec2 pixel = pixelOf(local);
  uint base = local * kWaveRadianceWords;
  vec3 sum = radiance[base + kWaveRadianceFlag] != 0u
                 ? vec3(0.0)
                 : vec3(radianceSum(base, 0u), radianceSum(base, 1u), radianceSum(base, 2u));
  PixelBuffer(frame.accum).px[regionIndex(pixel)] += vec4(sum, 1.0);
}

void main() {
  frame = frameData;
  if (kStage == kWaveStageGenerate) generateMain();
  else if (kStage == kWaveStageTrace) traceMain();
  else if (kStage == kWaveStageShade) shadeMain();
  else if (kStage == kWaveStageAdvance) advanceMain();
  else resolveMain();
}
