// The one header that C++ and GLSL both include: every struct that crosses the host/device
// boundary and every binding number. Layout rules (std430 and std140 alike): only vec4, uvec4,
// scalars, and a vec3 directly followed by a 4-byte scalar. The host static_asserts sizes and
// offsets (src/render/gpu_layout.cpp) and tests/gpu/ checks them on the device.
#ifndef WHITTED_GPU_TYPES_H
#define WHITTED_GPU_TYPES_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace gpu {
using vec2 = glm::vec2;
using vec3 = glm::vec3;
using vec4 = glm::vec4;
using uvec2 = glm::uvec2;
using uvec4 = glm::uvec4;
using uint = uint32_t;
// A buffer device address as the two words (low, high) the GLSL side reads it from.
inline uvec2 addressWords(uint64_t a) { return {uint32_t(a & 0xffffffffu), uint32_t(a >> 32)}; }
#define GPU_CONST constexpr inline
#else
#define GPU_CONST const
#endif

// ---- Bindings of the render kernels (set 0). Scene arrays are reached through buffer device
// addresses held in GpuFrame, so no array is limited by maxStorageBufferRange.
GPU_CONST uint kBindingFrame = 0;      // GpuFrame, read-only storage (render.comp says why)
GPU_CONST uint kBindingAccum = 1;      // storage vec4[] HDR accumulation, width*height
GPU_CONST uint kBindingAov = 2;        // storage vec4[] AOVs: xyz normal, w depth, width*height
GPU_CONST uint kBindingStats = 3;      // storage uint[] ray counters (kStat*)
GPU_CONST uint kBindingPixelList = 4;  // storage uint[] pixels of frameless updates (x | y << 16)
// The scene arrays as read-only storage texel buffers (16-byte records as RGBA32UI, texels as R32UI),
// seven consecutive bindings from kBindingScene in the order below; each is also reached by
// the address in GpuFrame when the scene is too large for texel views.
GPU_CONST uint kBindingScene = 5;
GPU_CONST uint kSceneNodes = 0;      // GpuWideNode, 7 texels each
GPU_CONST uint kScenePrims = 1;      // GpuPrim, 3 texels each
GPU_CONST uint kSceneShading = 2;    // GpuTriShading, 4 texels each (and GpuTriExtra, 8)
GPU_CONST uint kSceneMaterials = 3;  // GpuMaterial, 5 texels each, then GpuPbrMaterial records
GPU_CONST uint kSceneLights = 4;     // GpuLight, 3 texels each
GPU_CONST uint kSceneTextures = 5;   // GpuTexture, 1 texel each (one per mip level)
GPU_CONST uint kSceneTexels = 6;     // packed RGBA8, 1 R32UI texel each
GPU_CONST uint kSceneObjects = 7;    // the object of each primitive (leaf order), 1 R32UI texel
GPU_CONST uint kSceneArrayCount = 8;
// The megakernel's continuations (render.comp): two banks of kContRecordVec4-vec4 records of
// samples suspended before their work reached the loop budget, and the indirect arguments of
// the dispatch that resumes them (shaders/resume_args.comp).
GPU_CONST uint kBindingContinuations = 13;  // storage vec4[2 * capacity * kContRecordVec4]
GPU_CONST uint kContHeaderVec4 = 11;
GPU_CONST uint kContRecordVec4 = 11 + 4 * 16;  // header + kMaxRayDepth stacked RayTasks

// ---- Bindings of shader unit tests (tests/shader/*.comp).
GPU_CONST uint kBindingTestIn = 0;
GPU_CONST uint kBindingTestOut = 1;

// ---- Ray counters.
GPU_CONST uint kStatPrimary = 0;
GPU_CONST uint kStatShadow = 1;
GPU_CONST uint kStatReflection = 2;
GPU_CONST uint kStatRefraction = 3;
GPU_CONST uint kStatOther = 4;
// Invocations (subgroups on lavapipe) whose loops the driver's iteration budget cut short
// (lib/whitted_shade.glsl, loopBudgetExhausted): their samples are incomplete. Never expected.
GPU_CONST uint kStatTruncated = 6;
// Samples suspended into continuation bank 0 and bank 1 of the megakernel (render.comp).
GPU_CONST uint kStatPending = 8;
// The workgroup stride of the next resume dispatch (resume_args.comp, as groupStrideFor).
GPU_CONST uint kStatResumeStride = 10;
GPU_CONST uint kStatCount = 16;

// ---- Tree depth and traversal stack. The binary builder keeps every leaf at depth <=
// kBvhMaxDepth (the root's children at 1); the four-wide tree collapsed from it descends at
// least two binary levels per level, so its leaves are at depth <= kBvhMaxDepth / 2 and its
// interior nodes at depth < kBvhMaxDepth / 2 (the root at 0). The device traversal
// (lib/traverse.glsl) pushes at most 3 children per visit and its stack holds the entries of
// at most one visit per depth: 3 * kBvhMaxDepth / 2 <= kBvhStackSize, so it never overflows.
GPU_CONST uint kBvhMaxDepth = 46;
GPU_CONST uint kBvhStackSize = 72;
// Whitted ray tree: pending rays on the explicit stack and media a ray can be nested inside.
GPU_CONST uint kMaxRayDepth = 16;
GPU_CONST uint kMaxMedia = 4;

// ---- Primitive kinds ((GpuPrim::kindMaterial >> 24) & kPrimKindMask) and material classes.
GPU_CONST uint kPrimTriangle = 0u;
GPU_CONST uint kPrimSphere = 1u;
GPU_CONST uint kPrimKindMask = 3u;
// Flags above the kind. Single-sided (triangles): not seen from behind (glTF doubleSided
// false); the back is the side cross(p1 - p0, p2 - p0) points away from. Alpha (triangles):
// the traversal asks the material's alpha at the hit (glTF MASK and BLEND,
// lib/whitted_shade.glsl). Last (any kind): the last primitive of its BVH leaf (GpuWideNode).
GPU_CONST uint kPrimFlagSingleSided = 1u << 26;
GPU_CONST uint kPrimFlagAlpha = 1u << 27;
GPU_CONST uint kPrimFlagLast = 1u << 28;
GPU_CONST uint kMaterialDiffuse = 0u;
GPU_CONST uint kMaterialMetal = 1u;
GPU_CONST uint kMaterialDielectric = 2u;
GPU_CONST uint kMaterialPolished = 3u;

// ---- Settings enums (RenderSettings mirrors them).
GPU_CONST uint kShadowHard = 0u;
GPU_CONST uint kShadowSoft = 1u;
GPU_CONST uint kShadowArea = 2u;
GPU_CONST uint kAmbientConstant = 0u;
GPU_CONST uint kAmbientPaper = 1u;
GPU_CONST uint kAmbientExact = 2u;
GPU_CONST uint kAmbientTraced = 3u;

// ---- Feature bits: which code the scene needs (specialization constant 0).
GPU_CONST uint kFeatureTriangles = 1u << 0;
GPU_CONST uint kFeatureSpheres = 1u << 1;
GPU_CONST uint kFeatureDiffuse = 1u << 2;
GPU_CONST uint kFeatureMetal = 1u << 3;
GPU_CONST uint kFeatureDielectric = 1u << 4;
GPU_CONST uint kFeaturePolished = 1u << 5;
GPU_CONST uint kFeatureTextures = 1u << 6;
GPU_CONST uint kFeatureSmoothNormals = 1u << 7;  // vertex normals that bend the shading
GPU_CONST uint kFeatureSphereLights = 1u << 8;   // a light with a radius: soft and area shadows
GPU_CONST uint kFeaturePbr = 1u << 9;            // glTF materials: class and coefficients per hit
GPU_CONST uint kFeatureAlpha = 1u << 10;         // alpha-tested or blended triangles (kPrimFlagAlpha)
GPU_CONST uint kFeatureSingleSided = 1u << 11;   // single-sided triangles (kPrimFlagSingleSided)
GPU_CONST uint kFeatureSpotLights = 1u << 12;    // a spot light's cone falloff
GPU_CONST uint kFeatureBlend = 1u << 13;         // partly transparent surfaces: a straight-through child
// glTF texture maps, one bit per slot in kPbrSlot* order (kFeatureMapBase << slot): a slot no
// material of the scene fills compiles no texture sample.
GPU_CONST uint kFeatureMapBase = 1u << 14;
GPU_CONST uint kFeatureMapMetalRough = 1u << 15;
GPU_CONST uint kFeatureMapNormal = 1u << 16;  // with the tangents it needs
GPU_CONST uint kFeatureMapOcclusion = 1u << 17;
GPU_CONST uint kFeatureMapEmissive = 1u << 18;
GPU_CONST uint kFeatureMapTransmission = 1u << 19;
GPU_CONST uint kFeatureTexCoord1 = 1u << 20;     // a map read through TEXCOORD_1 (kPbrSlotUv1)
GPU_CONST uint kFeatureTexTransform = 1u << 21;  // a map with KHR_texture_transform (kPbrSlotTransform)
GPU_CONST uint kFeatureVertexColors = 1u << 22;  // COLOR_0 on a glTF mesh (kTriExtraColors)
GPU_CONST uint kFeatureAll = 0x7fffffu;
// Not a feature a kernel may leave out but the shape of the tree: a two-level tree (a top level
// over instances, GpuInstance), which the traversal enters instance by instance. A kernel
// compiled without it reads a one-level tree; the host sets it from the tree it uploads, with
// --specialize or without (kernelFeatures, render/gpu_scene.h).
GPU_CONST uint kFeatureInstances = 1u << 23;
// Not a feature either but the layout of the primitive array: a scene of spheres alone (no
// triangle anywhere) stores each as one GpuSphere texel, 16 bytes where a GpuPrim takes 48, and
// its materials by runs (GpuMaterialRun in the shading array, which such a scene does not
// otherwise use). A sphere is never split, so its leaf-order index is also its object
// (docs/MODEL.md, "Media") and the object array is left empty. Set by the host with
// --specialize or without, like kFeatureInstances; 35 M spheres then fit a 2 GiB device heap
// (docs/scaling.md).
GPU_CONST uint kFeatureCompactSpheres = 1u << 24;

// The binary builder's flattened node (src/bvh: the tree the SAH is measured on, collapsed
// into GpuWideNode for the device), 64 bytes, two child boxes per node. Contract:
// node 0 is the root. Child c (a or b) is a leaf when its count > 0: primitives
// [index, index + count) of the leaf-ordered primitive array; otherwise it is the interior node
// `index`. An empty child has count > 0 and an inverted box (min > max) so it is never entered.
struct GpuBvhNode {
  vec3 aMin;
  uint aIndex;
  vec3 aMax;
  uint aCount;
  vec3 bMin;
  uint bIndex;
  vec3 bMax;
  uint bCount;
};

// The node the device traverses: four children, 112 bytes (7 texels), boxes stored by plane
// (component k of each vector belongs to child k) so that one node's four slab tests are
// vector operations. child[k]: an interior child's node index (bit 31 clear), or a leaf
// kWideLeaf | first over the primitives of the leaf-ordered array from `first` to the first one
// flagged kPrimFlagLast. The leaf's count is its primitives' business, so that a tree
// addresses 2^31 primitives (the count in the child word left 25 bits for the first:
// 33,554,432). A two-level tree (kFeatureInstances) takes bit 30 of a leaf for its instances,
// kWideLeaf | kWideInstance | record, and so addresses 2^30 primitives. An unused child is a
// leaf at 0 with an inverted box (lo > hi), which no ray enters. Node 0 is the root; nodes
// are numbered depth-first, below 2^30.
GPU_CONST uint kWideLeaf = 0x80000000u;
GPU_CONST uint kWideFirstMask = 0x7fffffffu;  // primitives below 2^31 (2,147,483,648)
GPU_CONST uint kWideInstance = 0x40000000u;
GPU_CONST uint kWideNodeMask = 0x3fffffffu;  // nodes, two-level primitives and records below 2^30
struct GpuWideNode {
  vec4 loX;
  vec4 loY;
  vec4 loZ;
  vec4 hiX;
  vec4 hiY;
  vec4 hiZ;
  uvec4 child;
};

// ---- Two-level trees (kFeatureInstances): the node array holds the top level first (node 0
// its root), then one GpuInstance record per instance, then the bottom-level tree of every
// instanced mesh and the world's own geometry's (spheres, meshes not instanced), each
// relocated to its place in the arrays (node indices, leaf primitive ranges). A leaf
// kWideLeaf | kWideInstance | r of a top-level node is the one instance whose record is node r
// (in the leaf slot as kWideInstance | r); the traversal enters it by moving the ray into the instance's space and pushing kInstanceExit,
// on the same stack. The world's tree needs no move: its root is an interior child of the top
// level, and the ray goes down into it as into any node. The top level's leaves are at depth
// <= kTopMaxDepth and a bottom level's at <= kBottomMaxDepth (binary levels), so that the
// stack holds 3 (kTopMaxDepth + kBottomMaxDepth) / 2 + 3 <= kBvhStackSize entries (the three
// an instance's entry pushes: a node, a leaf's remainder, kInstanceExit).
GPU_CONST uint kTopMaxDepth = 22u;
GPU_CONST uint kBottomMaxDepth = 24u;
GPU_CONST uint kInstanceExit = 0xfffffffeu;  // stack entry: back to the top level
GPU_CONST uint kNoInstance = 0xffffffffu;    // a hit outside every instance (world space)
// A media entry (RayTask::media) is a primitive of the world tree, or kMediaInstance | the
// record of an instance (the object and the material of its mesh).
GPU_CONST uint kMediaInstance = 0x80000000u;
// An instance, one GpuWideNode slot (7 texels) of the node array: the rows of its
// world-to-object map (p_object[k] = dot(toObject[k].xyz, p) + toObject[k].w) and of its
// object-to-world map, then info: x the root node of its bottom-level tree, y its object
// (docs/MODEL.md, "Media"), z the material of its mesh, w unused.
struct GpuInstance {
  vec4 toObject0;
  vec4 toObject1;
  vec4 toObject2;
  vec4 toWorld0;
  vec4 toWorld1;
  vec4 toWorld2;
  uvec4 info;
};

// One primitive, 48 bytes, in BVH leaf order.
//   triangle: p0, p1, p2 the vertices.
//   sphere:   p0 the centre, p1.x the radius, p2 unused.
// kindMaterial: kind << 24 | material index. id: index into GpuTriShading for triangles with
// per-vertex attributes (0xffffffff = flat), the scene's sphere index for spheres. pad: the
// primitive's original index (for the CPU reference and picking).
struct GpuPrim {
  vec3 p0;
  uint kindMaterial;
  vec3 p1;
  uint id;
  vec3 p2;
  uint original;
};

// A sphere of a kFeatureCompactSpheres scene, one texel in leaf order: the centre, and the
// radius with its sign bit set on the last sphere of a leaf (kPrimFlagLast's place; a radius
// is positive).
struct GpuSphere {
  vec3 center;
  float radius;
};
// The materials of a kFeatureCompactSpheres scene by runs of consecutive spheres (leaf order):
// texel 0 of the shading array holds the number of runs in x, then texel 1 + r holds run r,
// ascending in `first`: spheres first .. (the next run's first - 1) have material `material`.
// One run when every sphere shares a material, as a point cloud's do.
struct GpuMaterialRun {
  uint first;
  uint material;
  uint unused0;
  uint unused1;
};

// Per-vertex shading attributes of a triangle: normals n0..n2 and texture coordinates.
struct GpuTriShading {
  vec4 n0u0;    // xyz normal at p0, w u at p0
  vec4 n1v0;    // xyz normal at p1, w v at p0
  vec4 n2u1;    // xyz normal at p2, w u at p1
  vec4 v1u2v2;  // x v at p1, y u at p2, z v at p2, w the bits of the GpuTriExtra record index
                // (0xffffffff = none)
};
// More per-vertex attributes of a glTF triangle, two GpuTriShading records of the same array
// (8 texels): tangents (xyz unit tangent, w handedness: bitangent = w cross(n, t)),
// TEXCOORD_1, and COLOR_0 as four halves per vertex.
struct GpuTriExtra {
  vec4 t0;
  vec4 t1;
  vec4 t2;
  vec4 uv1a;  // (u, v) at p0, (u, v) at p1
  vec4 uv1b;  // (u, v) at p2, z the bits of kTriExtra* flags, w unused
  uvec4 c01;  // packHalf2x16 (r, g), (b, a) of COLOR_0 at p0 and at p1
  uvec4 c2;   // the same at p2 in x, y; z, w unused
  vec4 unused;
};
GPU_CONST uint kTriExtraTangents = 1u;
GPU_CONST uint kTriExtraUv1 = 2u;
GPU_CONST uint kTriExtraColors = 4u;

// A material (docs/MODEL.md, "Material classes"), 80 bytes. A glTF material
// (kMaterialFlagPbr) is a GpuPbrMaterial record at texel `pbr` of the material array, from
// which the class and the other fields are derived per hit (lib/pbr.glsl).
struct GpuMaterial {
  vec3 kd;  // diffuse reflectance (diffuse, polished; glTF: the rough remainder of the others)
  uint cls;
  vec3 ks;
  float phong;
  vec3 absorption;  // Beer's law kappa per unit distance
  float ior;
  float r0;
  int textureIndex;  // base record in the GpuTexture table, -1 = none
  uint flags;        // kMaterialFlag*
  float pad;
  float highlight;  // scale of every highlight: 1 (the paper); glTF: normalised, F0 (N + 2) / 8
  float mirror;     // scale of the reflected and refracted weights: 1; glTF: fades with roughness
  uint pbr;         // first texel of the GpuPbrMaterial record (kMaterialFlagPbr)
  uint pad1;
};
GPU_CONST uint kMaterialFlagMetalSchlick = 1u;
// The polished class's direct matte term also carries n.l (--polished-direct nl).
GPU_CONST uint kMaterialFlagPolishedNl = 2u;
// The dielectric's highlight is not shadow-tested, as in rtrt (--glass-highlight unshadowed);
// the paper's equation 1 puts the shadow term on every highlight (the default).
GPU_CONST uint kMaterialFlagHighlightUnshadowed = 4u;
// A glTF metallic-roughness material, resolved per hit (lib/pbr.glsl).
GPU_CONST uint kMaterialFlagPbr = 8u;
// A thin-walled dielectric (glTF transmission without a volume): the refracted ray goes on
// undeviated and enters no medium.
GPU_CONST uint kMaterialFlagThin = 16u;

// A glTF material as the file states it (docs/MODEL.md, "glTF"), 20 texels of the material
// array. Texture slots: 0xffffffff none, else bits 0-23 the base GpuTexture record, bit 24 the
// coordinate set (TEXCOORD_1), bit 25 a KHR_texture_transform in `transforms`.
struct GpuPbrMaterial {
  vec4 baseColor;  // linear RGBA
  vec3 emissive;   // x emissive strength
  float alphaCutoff;
  float metallic;
  float roughness;
  float transmission;
  float ior;
  vec3 attenuation;  // Beer kappa (KHR_materials_volume)
  uint flags;        // bits 0-1 alpha mode (0 opaque, 1 mask, 2 blend), kPbrFlag*
  float specular;    // KHR_materials_specular: F0 scale
  float occlusionStrength;
  float normalScale;
  float clearcoat;
  vec3 specularColor;
  float clearcoatRoughness;
  uvec4 slots0;  // base colour, metallic-roughness, normal, occlusion
  uvec4 slots1;  // emissive, transmission, unused, unused
  // uv' = (a.x u + a.y v + a.z, b.x u + b.y v + b.z), slot k's transform in transforms[2k, 2k+1]
  vec4 transforms[12];
};
GPU_CONST uint kPbrFlagThin = 4u;
GPU_CONST uint kPbrSlotNone = 0xffffffffu;
GPU_CONST uint kPbrSlotUv1 = 1u << 24;
GPU_CONST uint kPbrSlotTransform = 1u << 25;
GPU_CONST uint kPbrSlotBase = 0u;
GPU_CONST uint kPbrSlotMetalRough = 1u;
GPU_CONST uint kPbrSlotNormal = 2u;
GPU_CONST uint kPbrSlotOcclusion = 3u;
GPU_CONST uint kPbrSlotEmissive = 4u;
GPU_CONST uint kPbrSlotTransmission = 5u;
GPU_CONST uint kPbrMaterialTexels = 20u;

// One mip level of a texture in the shared texel buffer: RGBA8 texels, row 0 at v = 0. A
// texture is consecutive records, level 0 first, each with the same flags.
struct GpuTexture {
  uint offset;  // first texel
  uint width;
  uint height;
  uint flags;  // bits 0-1 wrap s, 2-3 wrap t (0 repeat, 1 mirrored repeat, 2 clamp), kTextureFlag*,
               // bits 8-12 the number of mip levels
};
GPU_CONST uint kTextureFlagNearest = 16u;
GPU_CONST uint kTextureFlagSrgb = 32u;
// The texel array of a scene with textures starts with a table: word i (i < 256) holds the float
// bits of the linear value of the 8-bit sRGB code i (IEC 61966-2-1). The textures follow it.
GPU_CONST uint kSrgbTableTexels = 256u;

// A light; a spot light's colour is scaled by the cone falloff of docs/MODEL.md ("Lights"):
// t = clamp((dot(direction, -l) - cosOuter) / (cosInner - cosOuter), 0, 1), scale t^2.
struct GpuLight {
  vec3 position;
  float radius;
  vec3 color;
  float cosOuter;  // -2: no cone (a point light)
  vec3 direction;  // unit direction the spot shines along
  float cosInner;
};

// Per-frame constants (read-only storage). Camera: a primary ray for pixel (x, y), with (0,0) the
// top-left and sample offset (sx, sy) in [0,1)^2, has direction
// normalize(camW + (2 (x + sx) / width - 1) camU - (2 (y + sy) / height - 1) camV);
// camU and camV carry tan(fov/2) and the aspect ratio.
struct GpuFrame {
  vec3 camOrigin;
  uint width;
  vec3 camU;
  uint height;
  vec3 camV;
  uint spp;
  vec3 camW;
  uint frameSeed;

  vec3 ambientUp;
  uint maxDepth;
  vec3 ambientSky;
  float minWeight;
  vec3 ambientGround;
  uint lightCount;
  vec3 background;
  uint lightSamples;

  uint ambientSamples;
  uint sampleBase;  // index of the first sample of this pass (progressive accumulation)
  uint tileX;       // tile origin in pixels
  uint tileY;
  uint tileWidth;
  uint tileHeight;
  float sceneScale;  // bounding-box diagonal, for the ray offset policy
  uint flags;        // kFrameFlag*

  uvec2 nodes;  // buffer device addresses (low, high)
  uvec2 prims;
  uvec2 shading;
  uvec2 materials;
  uvec2 lights;
  uvec2 textures;
  uvec2 texels;
  uint loopBudget;        // loop iterations a megakernel invocation runs before it suspends
  uint contCapacity;      // continuation records per bank
  uvec2 objects;          // address of the per-primitive object array
  uint cameraMediaCount;  // dielectric objects the camera is inside (at most kMaxMedia)
  float coneSpread;       // the angle of one pixel: ray cones for texture levels (docs/MODEL.md)
  uvec4 cameraMedia;      // a primitive of each, outermost first (docs/MODEL.md, "Media")
  // The target's accumulation and AOV buffers by device address: at 8.4 Mpixels (5120x2880
  // and up) a vec4 per pixel passes maxStorageBufferRange (128 MiB on lavapipe), where a
  // binding is clipped and the pixels past it would be lost without a word.
  uvec2 accum;
  uvec2 aov;
  // The rectangle of the image that the target holds (render --region; the whole image
  // otherwise): pixel coordinates, the camera and the random streams are the whole image's
  // (width x height), and pixel (x, y) accumulates at (y - regionY) * regionWidth + x - regionX.
  uint regionX;
  uint regionY;
  uint regionWidth;
  uint regionHeight;
};
// Push constants of the render kernel: the tile and the samples this dispatch adds.
// In pixel-list mode (kFrameFlagPixelList, the viewer's frameless rendering) invocation i of a
// one-dimensional dispatch renders pixel list[listOffset + i] (x | y << 16) of binding
// kBindingPixelList instead of a tile pixel.
// A dispatch adds one sample per pixel, or (resume > 0) continues the samples suspended in
// continuation bank resume - 1, suspending again into the other bank.
struct GpuRenderPush {
  uint tileX;  // tile origin in pixels
  uint tileY;
  uint sampleBase;  // the sample index this dispatch adds
  uint resume;      // 0: new samples; 1 + b: resume the records of bank b
  uint listOffset;  // pixel-list mode: first entry of the list
  uint listCount;   // pixel-list mode: entries this dispatch renders
  float blend;      // pixel-list mode: 0 accumulate, else new = mix(old, sample, blend)
  // New samples: workgroup row y of the dispatch renders row (y * groupStride) mod rows, a
  // permutation (groupStride coprime to the rows, near rows / golden ratio). lavapipe hands
  // thread t of T the t-th contiguous 1/T of a dispatch's workgroups, so without it one thread
  // would get the top of a tile and another the bottom, and the faster one would wait.
  uint groupStride;
};

GPU_CONST uint kFrameFlagWriteAov = 1u;       // the wavefront's generate stage writes the AOVs
GPU_CONST uint kFrameFlagPixelList = 2u;      // render the pixels of binding kBindingPixelList
GPU_CONST uint kFrameFlagSkyBackground = 4u;  // a miss sees skyRadiance, not frame.background

// ---- The viewer's present kernel (shaders/present.comp): the HDR accumulation buffer of the
// render resolution, nearest-upscaled to the swapchain size, tone-mapped (average, exposure,
// clamp, sRGB encode) and packed as 8-bit texels ready for vkCmdCopyBufferToImage.
GPU_CONST uint kBindingPresentAccum = 0;  // storage vec4[] accumulation, srcWidth*srcHeight
GPU_CONST uint kBindingPresentOut = 1;    // storage uint[] packed texels, dstWidth*dstHeight
GPU_CONST uint kPresentFlagBgra = 1u;     // byte order B,G,R,A (else R,G,B,A)
struct GpuPresentPush {
  uint srcWidth;
  uint srcHeight;
  uint dstWidth;
  uint dstHeight;
  float exposure;  // multiplies the linear average before the clamp
  uint flags;      // kPresentFlag*
  // The accumulation buffer by device address: its binding is clipped at maxStorageBufferRange
  // (a vec4 per pixel up to 8.4 Mpixels on lavapipe), as in render.comp.
  uvec2 accum;
};

// ---- The wavefront renderer (shaders/wavefront_kernels.comp, src/render/wavefront.cpp):
// separate generate, trace, shade, advance and resolve kernels over ray queues. Bindings 0-3
// are those of the megakernel (binding 3 holds kStatCount counters per pass); 4-7 its own.
GPU_CONST uint kBindingWaveControl = 4;   // storage uint[8]: queue counts, indirect args
GPU_CONST uint kBindingWaveQueue = 5;     // storage GpuWaveRay[2 * capacity], two halves
GPU_CONST uint kBindingWaveHits = 6;      // storage GpuWaveHit[capacity]
GPU_CONST uint kBindingWaveRadiance = 7;  // storage uint[kWaveRadianceWords * tile pixels]
// A pixel's words of the radiance buffer: per channel a signed 64-bit fixed-point sum (2^-32
// units; low word, then high word), then a flag set by a contribution it cannot hold (NaN,
// infinite, or 2^31 and beyond), then one unused word. Integer sums do not depend on the order
// of the additions, so the wavefront's image is the same in every run (docs/wavefront.md).
GPU_CONST uint kWaveRadianceWords = 8u;
GPU_CONST uint kWaveRadianceFlag = 6u;
GPU_CONST uint kWaveLocalSize = 64u;
// Kernels of the one wavefront module (specialization constant 3).
GPU_CONST uint kWaveStageGenerate = 0u;  // camera rays of a pass into queue half 0, AOVs
GPU_CONST uint kWaveStageTrace = 1u;     // closest hit of every queued ray
GPU_CONST uint kWaveStageShade = 2u;     // local shading, shadow rays, children into the other half
GPU_CONST uint kWaveStageAdvance = 3u;   // one invocation: indirect arguments of the next level
GPU_CONST uint kWaveStageResolve = 4u;   // the pass's radiance into the accumulation buffer
// Control words (binding kBindingWaveControl).
GPU_CONST uint kWaveControlCount0 = 0u;  // rays in queue half 0 (half 1: + 1)
GPU_CONST uint kWaveControlArgs = 4u;    // VkDispatchIndirectCommand x, y, z
// Counter of a pass (after the kStat* ray kinds): child rays dropped for a full queue.
GPU_CONST uint kWaveStatDropped = 5u;

// A queued ray, 80 bytes. pixel: tile-local linear pixel index (y * tileWidth + x).
// packed: depth | kind << 8 | mediaCount << 16. path: the ray's place in its tree (camera ray
// 1, children 2 path (reflection) and 2 path + 1 (refraction)), keys its random numbers.
struct GpuWaveRay {
  vec3 origin;
  uint pixel;
  vec3 dir;
  uint packed;
  vec3 weight;
  uint path;
  uvec4 media;   // a primitive of each dielectric object the ray is inside, innermost last
  float cone;    // ray cone width at the origin
  float tStart;  // where the true surface point lies along the ray (RayTask::tStart)
  uint pad0;
  uint pad1;
};

// A closest hit of queue entry i; prim 0xffffffff is a miss. inst: the instance record of
// the hit (kNoInstance: world space).
struct GpuWaveHit {
  float t;
  uint prim;
  float u;
  float v;
  uint inst;
  uint pad0;
  uint pad1;
  uint pad2;
};

struct GpuWavePush {
  uint tileX;  // tile origin in pixels
  uint tileY;
  uint tileWidth;    // pixels of this tile along x (clipped to the image)
  uint passBegin;    // first tile-local pixel index of the pass
  uint passCount;    // pixels of the pass
  uint sampleIndex;  // the one sample the pass traces per pixel
  uint parity;       // queue half the level reads (trace, shade) or just filled (advance)
  uint statSlot;     // the pass's counters: binding 3 words [statSlot * kStatCount, + kStatCount)
  uint capacity;     // entries per queue half
  uint commit;       // resolve even if rays were dropped (else a pass with drops is not resolved)
  uint slotBegin;    // shade: the chunk of each hit's sample slots [slotBegin, slotEnd) it traces
  uint slotEnd;      //   (lib/whitted_shade.glsl ambientSlots; slotBegin 0 also adds the rest)
};

#ifdef __cplusplus
}  // namespace gpu
#endif
#undef GPU_CONST
#endif
