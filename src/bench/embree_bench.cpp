#include "bench/embree_bench.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "bvh/bvh.h"

namespace whitted::bench {

namespace {

constexpr size_t kChunk = 2048;  // rays per work item (a multiple of the packet width)

class EmbreeTracerImpl final : public EmbreeTracer {
 public:
  ~EmbreeTracerImpl() override {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
  }

  bool build(const std::vector<gpu::GpuPrim>& prims, std::string* error) {
    std::string config = "threads=" + std::to_string(threads);
    device_ = rtcNewDevice(config.c_str());
    if (!device_) {
      *error = "rtcNewDevice failed";
      return false;
    }
    version = std::to_string(rtcGetDeviceProperty(device_, RTC_DEVICE_PROPERTY_VERSION));
    auto t0 = std::chrono::steady_clock::now();
    scene_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    size_t triangles = 0, spheres = 0;
    for (const gpu::GpuPrim& p : prims) (bvh::isSpherePrim(p) ? spheres : triangles)++;
    if (triangles) {
      RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                            3 * sizeof(float), triangles * 3));
      auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
          g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), triangles));
      size_t k = 0;
      for (const gpu::GpuPrim& p : prims) {
        if (bvh::isSpherePrim(p)) continue;
        const glm::vec3 corners[3] = {p.p0, p.p1, p.p2};
        for (int c = 0; c < 3; ++c) {
          v[(k * 3 + c) * 3 + 0] = corners[c].x;
          v[(k * 3 + c) * 3 + 1] = corners[c].y;
          v[(k * 3 + c) * 3 + 2] = corners[c].z;
          idx[k * 3 + c] = static_cast<uint32_t>(k * 3 + c);
        }
        ++k;
      }
      rtcCommitGeometry(g);
      rtcAttachGeometry(scene_, g);
      rtcReleaseGeometry(g);
    }
    if (spheres) {
      RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_SPHERE_POINT);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                            4 * sizeof(float), spheres));
      size_t k = 0;
      for (const gpu::GpuPrim& p : prims) {
        if (!bvh::isSpherePrim(p)) continue;
        v[k * 4 + 0] = p.p0.x;
        v[k * 4 + 1] = p.p0.y;
        v[k * 4 + 2] = p.p0.z;
        v[k * 4 + 3] = p.p1.x;
        ++k;
      }
      rtcCommitGeometry(g);
      rtcAttachGeometry(scene_, g);
      rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene_);
    buildMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE) {
      *error = "Embree reported an error while building the scene";
      return false;
    }
    return true;
  }

  double trace(const std::vector<BenchRay>& rays, bool shadow, bool packets, std::vector<uint8_t>& hit,
               std::vector<float>* t) override {
    hit.assign(rays.size(), 0);
    float* tOut = nullptr;
    if (t && !shadow) t->assign(rays.size(), 0.0f), tOut = t->data();
    std::atomic<size_t> next{0};
    auto worker = [&]() {
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      for (;;) {
        size_t begin = next.fetch_add(kChunk);
        if (begin >= rays.size()) break;
        size_t end = std::min(rays.size(), begin + kChunk);
        if (packets) tracePackets(rays, begin, end, shadow, context, hit, tOut);
        else traceSingle(rays, begin, end, shadow, context, hit, tOut);
      }
    };
    auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> pool;
    for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
    worker();
    for (std::thread& th : pool) th.join();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }

 private:
  static void setRay(RTCRay& r, const BenchRay& b) {
    r.org_x = b.origin.x;
    r.org_y = b.origin.y;
    r.org_z = b.origin.z;
    r.tnear = b.tMin;
    r.dir_x = b.dir.x;
    r.dir_y = b.dir.y;
    r.dir_z = b.dir.z;
    r.time = 0.0f;
    r.tfar = b.tMax;
    r.mask = 0xffffffffu;
    r.id = 0;
    r.flags = 0;
  }

  // (tOut: each closest ray's tfar, its hit distance or tMax, where not null.)
  void traceSingle(const std::vector<BenchRay>& rays, size_t begin, size_t end, bool shadow,
                   RTCIntersectContext& context, std::vector<uint8_t>& hit, float* tOut) const {
    for (size_t i = begin; i < end; ++i) {
      if (shadow) {
        RTCRay r;
        setRay(r, rays[i]);
        rtcOccluded1(scene_, &context, &r);
        hit[i] = r.tfar == -std::numeric_limits<float>::infinity() ? 1 : 0;
      } else {
        RTCRayHit rh;
        setRay(rh.ray, rays[i]);
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene_, &context, &rh);
        hit[i] = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID ? 1 : 0;
        if (tOut) tOut[i] = rh.ray.tfar;
      }
    }
  }

  template <class R>
  static void setPacketRay(R& r, int lane, const BenchRay& b) {
    r.org_x[lane] = b.origin.x;
    r.org_y[lane] = b.origin.y;
    r.org_z[lane] = b.origin.z;
    r.tnear[lane] = b.tMin;
    r.dir_x[lane] = b.dir.x;
    r.dir_y[lane] = b.dir.y;
    r.dir_z[lane] = b.dir.z;
    r.time[lane] = 0.0f;
    r.tfar[lane] = b.tMax;
    r.mask[lane] = 0xffffffffu;
    r.id[lane] = 0;
    r.flags[lane] = 0;
  }

  void tracePackets(const std::vector<BenchRay>& rays, size_t begin, size_t end, bool shadow,
                    RTCIntersectContext& context, std::vector<uint8_t>& hit, float* tOut) const {
    for (size_t base = begin; base < end; base += 8) {
      alignas(32) int valid[8];
      size_t n = std::min<size_t>(8, end - base);
      if (shadow) {
        alignas(32) RTCRay8 r;
        for (int l = 0; l < 8; ++l) {
          valid[l] = size_t(l) < n ? -1 : 0;
          setPacketRay(r, l, rays[base + std::min<size_t>(size_t(l), n - 1)]);
        }
        rtcOccluded8(valid, scene_, &context, &r);
        for (size_t l = 0; l < n; ++l)
          hit[base + l] = r.tfar[l] == -std::numeric_limits<float>::infinity() ? 1 : 0;
      } else {
        alignas(32) RTCRayHit8 rh;
        for (int l = 0; l < 8; ++l) {
          valid[l] = size_t(l) < n ? -1 : 0;
          setPacketRay(rh.ray, l, rays[base + std::min<size_t>(size_t(l), n - 1)]);
          rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect8(valid, scene_, &context, &rh);
        for (size_t l = 0; l < n; ++l) {
          hit[base + l] = rh.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID ? 1 : 0;
          if (tOut) tOut[base + l] = rh.ray.tfar[l];
        }
      }
    }
  }

  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

}  // namespace

std::unique_ptr<EmbreeTracer> EmbreeTracer::create(const std::vector<gpu::GpuPrim>& prims, int threads,
                                                   std::string* error) {
  auto t = std::make_unique<EmbreeTracerImpl>();
  t->threads = std::max(1, threads);
  if (!t->build(prims, error)) return nullptr;
  return t;
}

}  // namespace whitted::bench
