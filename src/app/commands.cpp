#include "app/commands.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "render/gpu_scene.h"
#include "render/passes.h"
#include "render/renderer.h"
#include "render/selfcheck.h"
#include "util/cancel.h"
#include "vk/buffer.h"
#include "vk/pipeline.h"

namespace whitted::app {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

struct RenderArgs {
  CommonOptions o;
  std::string png, hdr, depth, normal, exr;
  bool stats = false;
  bool progress = isatty(STDERR_FILENO) != 0;
};

int selfcheck(const CommonOptions& o) {
  auto ctx = vk::createContext(o.context);
  if (!ctx) {
    std::fprintf(stderr, "whitted: %s\n", ctx.error().message.c_str());
    return 1;
  }
  vk::Context& c = **ctx;
  if (Status ran = runSelfcheck(c); !ran) {
    std::fprintf(stderr, "whitted: %s\n", ran.error().message.c_str());
    return 1;
  }
  std::printf("whitted selfcheck: %s (Vulkan %u.%u.%u, driver %u), one kernel ran correctly\n",
              c.deviceName().c_str(), VK_API_VERSION_MAJOR(c.properties.apiVersion),
              VK_API_VERSION_MINOR(c.properties.apiVersion), VK_API_VERSION_PATCH(c.properties.apiVersion),
              c.properties.driverVersion);
  return validationVerdict(c, 0);
}

int info(const CommonOptions& o) {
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
  j["nodes"] = compiled->bvh.wide.size();
  j["references"] = compiled->bvh.prims.size();
  j["spatial_splits"] = st.spatialSplits;
  j["depth"] = st.depth;
  j["wide_depth"] = st.wideDepth;
  j["sah_cost"] = st.sahCost;
  j["node_bytes"] = st.nodeBytes;
  j["prim_bytes"] = compiled->bvh.prims.size() * sizeof(gpu::GpuPrim);
  j["device_bytes"] = compiled->deviceBytes();
  j["features"] = compiled->features;
  // A path that is not UTF-8 must not throw: its bad bytes become U+FFFD.
  std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
  return 0;
}

int render(const RenderArgs& args) {
  const CommonOptions& o = args.o;
  const std::string &png = args.png, &hdr = args.hdr, &depth = args.depth, &normal = args.normal,
                    &exr = args.exr;
  const bool stats = args.stats, progress = args.progress;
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
    j["primitives"] = bvh::firstReferences(compiled->bvh).size();
    j["references"] = compiled->bvh.prims.size();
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

}  // namespace

int validationVerdict(const vk::Context& ctx, int rc) {
  if (ctx.validationEnabled && ctx.validationMessages.load() > 0) {
    std::fprintf(stderr, "whitted: the validation layer reported %u message(s)\n",
                 ctx.validationMessages.load());
    return rc == 0 ? 1 : rc;
  }
  return rc;
}

int usageError(const std::string& message) {
  std::fprintf(stderr, "whitted: %s (see whitted --help)\n", message.c_str());
  return 2;
}

void addRenderCommand(CLI::App& app, Run& run) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = addCommand(app, "render", "render offscreen to files", run, [a] { return render(*a); });
  addSceneArg(*cmd, a->o.scene);
  const char* out = "Output (give at least one, or --stats)";
  addFile(*cmd, "-o,--output", a->png, "FILE.png", "8-bit sRGB PNG (clamped)").group(out);
  addFile(*cmd, "--hdr", a->hdr, "FILE.pfm", "linear RGB 32-bit float PFM").group(out);
  addFile(*cmd, "--depth", a->depth, "FILE.pfm",
          "one-channel PFM: distance from the eye to the first hit along the primary ray through the "
          "pixel centre, +inf on a miss")
      .group(out);
  addFile(*cmd, "--normal", a->normal, "FILE.pfm",
          "three-channel PFM: world-space shading normal at the first hit (0 on a miss)")
      .group(out);
  addFile(*cmd, "--exr", a->exr, "FILE.exr",
          "one OpenEXR file with the beauty image (R, G, B), depth.Z and normal.X/Y/Z")
      .group(out);
  addFlag(*cmd, "--stats", a->stats, "print one JSON line of timings and ray counts").group(out);
  addFlag(*cmd, "--progress", a->progress, "a percentage on stderr (default when stderr is a terminal)")
      .group(out);
  addFlag(
      *cmd, "--no-progress", [p = &a->progress] { *p = false; }, "no percentage")
      .group(out);
  addContextOptions(*cmd, a->o.context);
  addKnobs(*cmd, a->o.settings, kKnobAll);
}

void addInfoCommand(CLI::App& app, Run& run) {
  auto o = std::make_shared<CommonOptions>();
  CLI::App* cmd =
      addCommand(app, "info", "scene and BVH statistics as one JSON line", run, [o] { return info(*o); });
  addSceneArg(*cmd, o->scene);
  addKnobs(*cmd, o->settings, kKnobScene | kKnobBvh);
}

void addSelfcheckCommand(CLI::App& app, Run& run) {
  auto o = std::make_shared<CommonOptions>();
  CLI::App* cmd = addCommand(app, "selfcheck", "create the device, run one kernel, print the device name",
                             run, [o] { return selfcheck(*o); });
  addContextOptions(*cmd, o->context);
}

}  // namespace whitted::app
