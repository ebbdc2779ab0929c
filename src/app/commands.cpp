#include "app/commands.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include <nlohmann/json.hpp>

#include "render/gpu_scene.h"
#include "render/renderer.h"
#include "util/cancel.h"
#include "vk/buffer.h"
#include "vk/pipeline.h"

namespace whitted::app {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

int usageError(const std::string& message) {
  std::fprintf(stderr, "whitted: %s (see whitted --help)\n", message.c_str());
  return 2;
}

// Fails when the validation layer reported anything: tests run with --validation.
int validationVerdict(const vk::Context& ctx, int rc) {
  if (ctx.validationEnabled && ctx.validationMessages.load() > 0) {
    std::fprintf(stderr, "whitted: the validation layer reported %u message(s)\n",
                 ctx.validationMessages.load());
    return rc == 0 ? 1 : rc;
  }
  return rc;
}

}  // namespace

int parseCommon(const std::vector<std::string>& args, CommonOptions& out, bool needScene,
                const ExtraFlag& extra) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const std::string* next = i + 1 < args.size() ? &args[i + 1] : nullptr;
    if (a.size() > 1 && a[0] == '-') {
      if (a == "--validation") {
        out.context.validation = true;
        continue;
      }
      if (a == "--sync-validation") {
        out.context.validation = out.context.synchronizationValidation = true;
        continue;
      }
      if (a == "--device") {
        if (!next) return usageError("--device needs a value");
        out.context.device = *next;
        ++i;
        continue;
      }
      if (extra) {
        int used = extra(a, next);
        if (used < 0) return 2;  // the callback printed the error
        if (used > 0) {
          i += static_cast<size_t>(used - 1);
          continue;
        }
      }
      bool known = false;
      if (!next) {
        Status st = applyKnob(out.settings, a, "", &known);
        return usageError(known ? a + " needs a value" : "unknown option " + a);
      }
      Status st = applyKnob(out.settings, a, *next, &known);
      if (!st) return usageError(st.error().message);
      ++i;
      continue;
    }
    if (!out.scene.empty()) return usageError("unexpected argument '" + a + "'");
    out.scene = a;
  }
  if (needScene && out.scene.empty()) return usageError("no scene file given");
  return 0;
}

int cmdSelfcheck(const std::vector<std::string>& args) {
  CommonOptions o;
  if (int rc = parseCommon(args, o, false, {})) return rc;
  auto ctx = vk::createContext(o.context);
  if (!ctx) {
    std::fprintf(stderr, "whitted: %s\n", ctx.error().message.c_str());
    return 1;
  }
  vk::Context& c = **ctx;
  vk::PipelineDesc d;
  d.shader = "selfcheck";
  d.bindings = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
  auto p = vk::createComputePipeline(c, d);
  if (!p) {
    std::fprintf(stderr, "whitted: %s\n", p.error().message.c_str());
    return 1;
  }
  const uint32_t n = 4096;
  auto buf = vk::createBuffer(c, n * 4, 0, vk::MemoryKind::DeviceLocal);
  if (!buf) {
    std::fprintf(stderr, "whitted: %s\n", buf.error().message.c_str());
    return 1;
  }
  VkDescriptorSet set = p->makeSet(c, {&*buf});
  vk::submitAndWait(c, [&](VkCommandBuffer cmd) {
    p->bind(cmd, set);
    vkCmdDispatch(cmd, n / 64, 1, 1);
    vk::computeBarrier(cmd);
  });
  auto values = vk::readback<uint32_t>(c, *buf, n);
  for (uint32_t i = 0; i < n; ++i)
    if (values[i] != i * 2 + 1) {
      std::fprintf(stderr, "whitted: selfcheck kernel returned %u at %u, expected %u\n", values[i], i,
                   i * 2 + 1);
      return 1;
    }
  std::printf("whitted selfcheck: %s (Vulkan %u.%u.%u, driver %u), one kernel ran correctly\n",
              c.deviceName().c_str(), VK_API_VERSION_MAJOR(c.properties.apiVersion),
              VK_API_VERSION_MINOR(c.properties.apiVersion), VK_API_VERSION_PATCH(c.properties.apiVersion),
              c.properties.driverVersion);
  return validationVerdict(c, 0);
}

int cmdInfo(const std::vector<std::string>& args) {
  CommonOptions o;
  if (int rc = parseCommon(args, o, true, {})) return rc;
  auto t0 = std::chrono::steady_clock::now();
  auto scene = loadSceneFor(o.scene, o.settings);
  if (!scene) {
    std::fprintf(stderr, "whitted: %s\n", scene.error().message.c_str());
    return 1;
  }
  double loadMs = msSince(t0);
  auto compiled = compileScene(*scene, o.settings);
  if (!compiled) {
    std::fprintf(stderr, "whitted: %s\n", compiled.error().message.c_str());
    return 1;
  }
  const bvh::BvhStats& st = compiled->bvh.stats;
  nlohmann::ordered_json j;
  j["scene"] = o.scene;
  j["triangles"] = scene->triangleCount();
  j["spheres"] = scene->spheres.size();
  j["materials"] = scene->materials.size();
  j["lights"] = scene->lights.size();
  j["load_ms"] = loadMs;
  j["build_ms"] = compiled->buildMs;
  j["nodes"] = compiled->bvh.nodes.size();
  j["depth"] = st.depth;
  j["sah_cost"] = st.sahCost;
  j["node_bytes"] = compiled->bvh.nodes.size() * sizeof(gpu::GpuBvhNode);
  j["prim_bytes"] = compiled->bvh.prims.size() * sizeof(gpu::GpuPrim);
  j["device_bytes"] = compiled->deviceBytes();
  j["features"] = compiled->features;
  // A path that is not UTF-8 must not throw: its bad bytes become U+FFFD.
  std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
  return 0;
}

int cmdRender(const std::vector<std::string>& args) {
  CommonOptions o;
  std::string png, hdr, depth, normal, exr;
  bool stats = false, progress = isatty(STDERR_FILENO) != 0;
  int rc = parseCommon(args, o, true, [&](const std::string& flag, const std::string* value) -> int {
    std::string* target = flag == "-o" || flag == "--output" ? &png
                          : flag == "--hdr"                  ? &hdr
                          : flag == "--depth"                ? &depth
                          : flag == "--normal"               ? &normal
                          : flag == "--exr"                  ? &exr
                                                             : nullptr;
    if (target) {
      if (!value) {
        usageError(flag + " needs a file name");
        return -1;
      }
      *target = *value;
      return 2;
    }
    if (flag == "--stats") return stats = true, 1;
    if (flag == "--progress") return progress = true, 1;
    if (flag == "--no-progress") return progress = false, 1;
    return 0;
  });
  if (rc) return rc;
  if (png.empty() && hdr.empty() && depth.empty() && normal.empty() && exr.empty() && !stats)
    return usageError("render: give at least one of -o, --hdr, --depth, --normal, --exr or --stats");
  for (const std::string* f : {&png, &hdr, &depth, &normal, &exr}) {
    if (f->empty()) continue;
    const char* want = f == &png ? ".png" : f == &exr ? ".exr" : ".pfm";
    if (f->size() < 4 || strcasecmp(f->c_str() + f->size() - 4, want) != 0)
      return usageError(*f + ": expected a " + want + " file name");
  }

  auto tLoad = std::chrono::steady_clock::now();
  auto scene = loadSceneFor(o.scene, o.settings);
  if (!scene) {
    std::fprintf(stderr, "whitted: %s\n", scene.error().message.c_str());
    return 1;
  }
  double loadMs = msSince(tLoad);
  auto compiled = compileScene(*scene, o.settings);
  if (!compiled) {
    std::fprintf(stderr, "whitted: %s\n", compiled.error().message.c_str());
    return 1;
  }
  auto camera = resolveCamera(*scene, *compiled, o.settings);
  if (!camera) {
    std::fprintf(stderr, "whitted: %s: %s\n", o.scene.c_str(), camera.error().message.c_str());
    return 1;
  }
  glm::ivec2 size = resolveSize(*scene, o.settings);
  RenderSettings s = o.settings;
  s.width = size.x;
  s.height = size.y;

  auto ctx = vk::createContext(o.context);
  if (!ctx) {
    std::fprintf(stderr, "whitted: %s\n", ctx.error().message.c_str());
    return 1;
  }
  auto gpuScene = uploadScene(**ctx, *compiled);
  if (!gpuScene) {
    std::fprintf(stderr, "whitted: %s: %s\n", o.scene.c_str(), gpuScene.error().message.c_str());
    return validationVerdict(**ctx, 1);
  }
  Renderer renderer(**ctx, *compiled, *gpuScene);
  bool aov = !depth.empty() || !normal.empty() || !exr.empty();
  auto out = renderer.render(*camera, s, aov, [&](int done, int total) {
    if (progress) std::fprintf(stderr, "\rwhitted: rendering %3d%%", done * 100 / total);
    if (progress && done == total) std::fprintf(stderr, "\n");
  });
  if (!out) {
    if (progress) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "whitted: %s\n", out.error().message.c_str());
    return validationVerdict(**ctx, cancelRequested() ? 130 : 1);
  }
  if (out->rays.truncated > 0) {
    std::fprintf(
        stderr,
        "whitted: %s: the driver cut %llu invocations short (its loop limit): the image is incomplete; "
        "rerun with a smaller --loop-budget\n",
        o.scene.c_str(), static_cast<unsigned long long>(out->rays.truncated));
    return validationVerdict(**ctx, 1);
  }
  glm::ivec2 bad = findNonFinite(out->color);
  if (bad.x >= 0) {
    std::fprintf(stderr, "whitted: %s: the render has a non-finite value at pixel (%d, %d)\n",
                 o.scene.c_str(), bad.x, bad.y);
    return validationVerdict(**ctx, 1);
  }
  // The EXR file holds the beauty image and both AOVs, as layers of one part.
  const std::vector<ExrLayer> exrLayers = {{&out->color, {"R", "G", "B"}},
                                           {&out->depth, {"depth.Z"}},
                                           {&out->normal, {"normal.X", "normal.Y", "normal.Z"}}};
  enum class Format { Png, Pfm, Exr };
  struct Job {
    const std::string& path;
    const Image& image;
    Format format;
  };
  const Job jobs[] = {{png, out->color, Format::Png},
                      {hdr, out->color, Format::Pfm},
                      {depth, out->depth, Format::Pfm},
                      {normal, out->normal, Format::Pfm},
                      {exr, out->color, Format::Exr}};
  for (const Job& j : jobs) {
    if (j.path.empty()) continue;
    Status st = j.format == Format::Png   ? writePng(j.path, j.image)
                : j.format == Format::Pfm ? writePfm(j.path, j.image)
                                          : writeExr(j.path, exrLayers);
    if (!st) {
      std::fprintf(stderr, "whitted: %s\n", st.error().message.c_str());
      return validationVerdict(**ctx, 1);
    }
  }
  if (stats) {
    double ms = out->gpuMs > 0 ? out->gpuMs : out->wallMs;
    nlohmann::ordered_json j;
    j["scene"] = o.scene;
    j["width"] = s.width;
    j["height"] = s.height;
    j["primitives"] = compiled->bvh.prims.size();
    j["load_ms"] = loadMs;
    j["bvh_build_ms"] = compiled->buildMs;
    j["upload_ms"] = gpuScene->uploadMs;
    j["render_ms"] = out->gpuMs;
    j["render_wall_ms"] = out->wallMs;
    // Rays actually traced (a shadow or sky ray that needs no traversal is not counted).
    j["rays"] = {{"primary", out->rays.primary},
                 {"shadow", out->rays.shadow},
                 {"reflection", out->rays.reflection},
                 {"refraction", out->rays.refraction},
                 {"other", out->rays.other}};
    j["mrays_per_s"] = double(out->rays.total()) / (ms * 1e3);
    j["warmup_ms"] = out->warmupMs;
    j["resume_submissions"] = out->resumeSubmissions;
    j["truncated_invocations"] = out->rays.truncated;
    j["device"] = (*ctx)->deviceName();
    std::printf("%s\n", j.dump().c_str());
  }
  return validationVerdict(**ctx, 0);
}

}  // namespace whitted::app
