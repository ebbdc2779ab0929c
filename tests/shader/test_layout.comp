#version 460
// Device-side check of the layout contract of shared/gpu_types.h: every field of every shared
// struct is read by name and written out in declaration order as plain words.
#extension GL_GOOGLE_include_directive : require
#include "harness.glsl"
#include "shared/gpu_types.h"

struct LayoutIn {
  GpuWideNode node;
  GpuPrim prim;
  GpuMaterial material;
  GpuLight light;
  GpuTexture texture;
  GpuTriShading shading;
};
layout(std430, binding = kBindingTestIn) readonly buffer Inputs { LayoutIn inputs[]; };
layout(std430, binding = kBindingTestOut) writeonly buffer Outputs { uint outputs[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer FrameRef { GpuFrame frame; };

uint o;
void put(float f) { outputs[o++] = floatBitsToUint(f); }
void put(uint u) { outputs[o++] = u; }
void put(int i) { outputs[o++] = uint(i); }
void put(vec3 v) { put(v.x); put(v.y); put(v.z); }
void put(uvec2 v) { put(v.x); put(v.y); }
void put(uvec4 v) { put(v.x); put(v.y); put(v.z); put(v.w); }
void put(vec4 v) { put(v.xyz); put(v.w); }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= harness.count) return;
  o = i * 164u;
  LayoutIn v = inputs[i];
  put(v.node.loX); put(v.node.loY); put(v.node.loZ); put(v.node.hiX); put(v.node.hiY);
  put(v.node.hiZ); put(v.node.child);
  put(v.prim.p0); put(v.prim.kindMaterial); put(v.prim.p1); put(v.prim.id);
  put(v.prim.p2); put(v.prim.original);
  put(v.material.kd); put(v.material.cls); put(v.material.ks); put(v.material.phong);
  put(v.material.absorption); put(v.material.ior); put(v.material.r0);
  put(v.material.textureIndex); put(v.material.flags); put(v.material.pad);
  put(v.material.highlight); put(v.material.mirror); put(v.material.pbr); put(v.material.pad1);
  put(v.light.position); put(v.light.radius); put(v.light.color); put(v.light.cosOuter);
  put(v.light.direction); put(v.light.cosInner);
  put(v.texture.offset); put(v.texture.width); put(v.texture.height); put(v.texture.flags);
  put(v.shading.n0u0); put(v.shading.n1v0); put(v.shading.n2u1); put(v.shading.v1u2v2);
  // The 72 words of GpuFrame (read through a buffer reference, as std430 equals std140 here).
  GpuFrame f = FrameRef(harness.extra[0]).frame;
  put(f.camOrigin); put(f.width); put(f.camU); put(f.height); put(f.camV); put(f.spp);
  put(f.camW); put(f.frameSeed); put(f.ambientUp); put(f.maxDepth); put(f.ambientSky);
  put(f.minWeight); put(f.ambientGround); put(f.lightCount); put(f.background);
  put(f.lightSamples); put(f.ambientSamples); put(f.sampleBase); put(f.tileX); put(f.tileY);
  put(f.tileWidth); put(f.tileHeight); put(f.sceneScale); put(f.flags);
  put(f.nodes); put(f.prims); put(f.shading); put(f.materials); put(f.lights); put(f.textures);
  put(f.texels); put(f.loopBudget); put(f.contCapacity); put(f.objects);
  put(f.cameraMediaCount); put(f.coneSpread); put(f.cameraMedia); put(f.accum); put(f.aov);
  put(f.regionX); put(f.regionY); put(f.regionWidth); put(f.regionHeight);
}
