#include "app/commands.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>

#include <nlohmann/json.hpp>

#include "app/budget_cli.h"
#include "app/cli.h"
#include "render/gpu_scene.h"
#include "render/passes.h"
#include "render/renderer.h"
#include "render/scene_player.h"
#include "render/selfcheck.h"
#include "render/sequence.h"
#include "util/cancel.h"
#include "util/parse.h"
#include "util/progress.h"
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
  std::string timeRange;  // --time-range START:END, with --fps
  double fps = 0.0;
  bool stats = false;
  bool progress = isatty(STDERR_FILENO) != 0;
  BudgetArgs budget;  // --budget-ms, --quality
};

// info's options: --predict takes the render knobs too.
struct InfoArgs {
  CommonOptions o;
  bool predict = false;
  std::vector<std::string> given;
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

int info(const InfoArgs& a) {
  if (std::string problem = infoKnobProblem(a.given, a.predict); !problem.empty()) return usageError(problem);
  const CommonOptions& o = a.o;
  if (a.predict) return printPrediction(o.scene, o.settings, o.context);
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
  j["stored_triangles"] = scene->uniqueTriangleCount();
  j["instances"] = scene->instances.size();
  j["levels"] = compiled->levels;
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
  j["prim_bytes"] = compiled->primitiveBytes();
  j["device_bytes"] = compiled->deviceBytes();
  j["features"] = compiled->features;
  // World coordinates of the geometry's bounds (as --from and --at take them).
  glm::dvec3 lo = glm::dvec3(compiled->boundsMin) + scene->origin,
             hi = glm::dvec3(compiled->boundsMax) + scene->origin;
  j["bounds_min"] = {lo.x, lo.y, lo.z};
  j["bounds_max"] = {hi.x, hi.y, hi.z};
  if (scene->animator) {
    j["time"] = scene->time;
    j["animations"] = scene->animator->names;
    j["animation_start"] = scene->animator->start;
    // JSON's null for a periodic motion without a last key (+infinity)
    if (std::isfinite(scene->animator->end)) j["animation_end"] = scene->animator->end;
    else j["animation_end"] = nullptr;
  }
  // A path that is not UTF-8 must not throw: its bad bytes become U+FFFD.
  std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
  return 0;
}

// --region X0,Y0,X1,Y1: four integers (checked against the image size once it is known).
Status parseRegion(const std::string& flag, const std::string& v, glm::ivec4& out) {
  glm::ivec4 r;
  size_t at = 0;
  for (int i = 0; i < 4; ++i) {
    size_t comma = i < 3 ? v.find(',', at) : v.size();
    if (comma == std::string::npos) return Error{flag + ": expected X0,Y0,X1,Y1, got '" + v + "'"};
    auto n = parseInteger(flag, v.substr(at, comma - at), 0, 16384);
    if (!n) return n.error();
    r[i] = static_cast<int>(*n);
    at = comma + 1;
  }
  if (!(r.x < r.z && r.y < r.w)) return Error{flag + ": expected X0 < X1 and Y0 < Y1, got '" + v + "'"};
  out = r;
  return okStatus();
}

// The frames a render makes: one at --time, or the sequence of --time-range and --fps.
Result<std::vector<double>> renderTimes(const RenderArgs& a) {
  if (a.timeRange.empty()) {
    if (a.fps > 0.0) return Error{"--fps needs --time-range START:END"};
    return std::vector<double>{a.o.settings.scene.time};
  }
  auto range = parseTimeRange("--time-range", a.timeRange, a.fps);
  if (!range) return range.error();
  return frameTimes(*range);
}

// Frees the scene's own geometry (the meshes' vertex and index arrays, the spheres), which a
// render that poses nothing again no longer reads: the compiled arrays hold it. 48 bytes a
// triangle of a 10^7-triangle soup, freed before the upload's peak (docs/scaling.md).
void releaseSceneGeometry(Scene& scene) {
  for (Mesh& m : scene.meshes) m = Mesh{m.name, {}, {}, {}, {}, {}, {}, {}, m.material};
  std::vector<Sphere>().swap(scene.spheres);
}

int render(const RenderArgs& args) {
  const CommonOptions& o = args.o;
  const std::string &png = args.png, &hdr = args.hdr, &depth = args.depth, &normal = args.normal,
                    &exr = args.exr;
  const bool stats = args.stats, progress = args.progress;
  if (png.empty() && hdr.empty() && depth.empty() && normal.empty() && exr.empty() && !stats)
    return usageError("render: give at least one of -o, --hdr, --depth, --normal, --exr or --stats");
  if (std::string problem = budgetUsageProblem(args.budget); !problem.empty()) return usageError(problem);
  auto times = renderTimes(args);
  if (!times) return usageError(times.error().message);
  if (times->empty()) return usageError("--time-range " + args.timeRange + ": no frame");
  const bool sequence = !args.timeRange.empty();
  for (const std::string* f : {&png, &hdr, &depth, &normal, &exr}) {
    if (f->empty()) continue;
    const char* want = f == &png ? ".png" : f == &exr ? ".exr" : ".pfm";
    if (f->size() < 4 || strcasecmp(f->c_str() + f->size() - 4, want) != 0)
      return usageError(*f + ": expected a " + want + " file name");
    bool numbered = false;
    std::string problem = framePatternProblem(*f, &numbered);
    if (!problem.empty()) return usageError(problem);
    if (times->size() > 1 && !numbered)
      return usageError(*f + ": a sequence of " + std::to_string(times->size()) +
                        " frames needs the frame number in every output name, e.g. frame_%04d" + want);
  }

  RenderSettings s = o.settings;
  s.scene.time = times->front();
  // A long load, build or upload shows its progress (from a quarter of a second on).
  auto showStep = [progress](const std::string& text) {
    if (progress) std::fprintf(stderr, "\rwhitted: %-32s", text.c_str());
    if (progress && text.empty()) std::fprintf(stderr, "\r");
  };
  auto tLoad = std::chrono::steady_clock::now();
  auto scene = progress::whileShowing([&] { return loadSceneFor(o.scene, s); }, showStep);
  if (!scene) {
    std::fprintf(stderr, "whitted: %s\n", scene.error().message.c_str());
    return 1;
  }
  double loadMs = msSince(tLoad);
  auto compiled = progress::whileShowing([&] { return compileScene(*scene, s); }, showStep);
  if (!compiled) {
    std::fprintf(stderr, "whitted: %s\n", compiled.error().message.c_str());
    return 1;
  }
  auto camera = resolveCamera(*scene, *compiled, s);
  if (!camera) {
    std::fprintf(stderr, "whitted: %s: %s\n", o.scene.c_str(), camera.error().message.c_str());
    return 1;
  }
  glm::ivec2 size = resolveSize(*scene, s);
  s.width = size.x;
  s.height = size.y;
  if (std::string problem = regionProblem(s); !problem.empty()) return usageError(problem);

  // One frame: nothing is posed or compiled again (a sequence of a still scene compiles each
  // frame's geometry anew).
  if (times->size() == 1) releaseSceneGeometry(*scene);
  auto ctx = vk::createContext(o.context);
  if (!ctx) {
    std::fprintf(stderr, "whitted: %s\n", ctx.error().message.c_str());
    return 1;
  }
  auto gpuScene = progress::whileShowing([&] { return uploadSceneReleasing(**ctx, *compiled); }, showStep);
  if (!gpuScene) {
    std::fprintf(stderr, "whitted: %s: %s\n", o.scene.c_str(), gpuScene.error().message.c_str());
    return validationVerdict(**ctx, 1);
  }
  // One renderer for the whole sequence: its pipelines are compiled once. The feature mask
  // only grows, so a frame that needs less reuses the kernels of the frames before it.
  Renderer renderer(**ctx, *compiled, *gpuScene);
  // --quality, --budget-ms: the rung's knobs (for every frame of a sequence).
  auto rung = applyRung(args.budget, **ctx, renderer, *camera, o.scene, s);
  if (!rung) {
    std::fprintf(stderr, "whitted: %s\n", rung.error().message.c_str());
    return validationVerdict(**ctx, 1);
  }
  ScenePlayer player(**ctx, *scene, *compiled, *gpuScene, s);
  const bool aov = !depth.empty() || !normal.empty() || !exr.empty();
  const size_t frames = times->size();
  for (size_t k = 0; k < frames; ++k) {
    const double t = (*times)[k];
    // Errors of a frame of a sequence name the frame and its time.
    char at[96] = "";
    if (sequence) std::snprintf(at, sizeof at, "frame %zu (time %.6g s): ", k, t);
    auto fail = [&](const std::string& message, int rc = 1) {
      if (progress) std::fprintf(stderr, "\n");
      std::fprintf(stderr, "whitted: %s%s\n", at, message.c_str());
      return validationVerdict(**ctx, rc);
    };
    if (k > 0) {
      Status st = player.poseAt(t);
      if (!st) return fail(st.error().message);
      // (A scene without a camera is framed as at its animation's start: every frame alike.)
      camera = resolveCamera(*scene, *compiled, s);
      if (!camera) return fail(o.scene + ": " + camera.error().message);
    }
    auto out = renderer.render(*camera, s, aov, [&](int done, int total) {
      if (!progress) return;
      if (sequence)
        std::fprintf(stderr, "\rwhitted: frame %zu/%zu, %3d%% of the sequence", k + 1, frames,
                     static_cast<int>((double(k) + double(done) / total) * 100.0 / double(frames)));
      else std::fprintf(stderr, "\rwhitted: rendering %3d%%", done * 100 / total);
      if (done == total && k + 1 == frames) std::fprintf(stderr, "\n");
    });
    if (!out) return fail(out.error().message, cancelRequested() ? 130 : 1);
    if (out->rays.truncated > 0)
      return fail(o.scene + ": the driver cut " + std::to_string(out->rays.truncated) +
                  " invocations short (its loop limit): the image is incomplete; rerun with a smaller "
                  "--loop-budget");
    glm::ivec2 bad = findNonFinite(out->color);
    if (bad.x >= 0)
      return fail(o.scene + ": the render has a non-finite value at pixel (" + std::to_string(bad.x) + ", " +
                  std::to_string(bad.y) + ")");
    // The EXR file holds the beauty image and both AOVs, as layers of one part.
    const std::vector<ExrLayer> exrLayers = renderExrLayers(out->color, out->depth, out->normal);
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
      const std::string path = framePath(j.path, static_cast<long long>(k));
      Status st = j.format == Format::Png   ? writePng(path, j.image)
                  : j.format == Format::Pfm ? writePfm(path, j.image)
                                            : writeExr(path, exrLayers);
      if (!st) return fail(st.error().message);
    }
    if (stats) {
      double ms = out->gpuMs > 0 ? out->gpuMs : out->wallMs;
      nlohmann::ordered_json j;
      j["scene"] = o.scene;
      if (sequence) j["frame"] = k;
      j["time"] = t;
      j["width"] = s.width;
      j["height"] = s.height;
      j["primitives"] = compiled->hostTreeReleased ? compiled->releasedPrimitives
                                                   : bvh::firstReferences(compiled->bvh).size();
      j["references"] = compiled->bvh.stats.references;
      j["levels"] = compiled->levels;
      if (k == 0) j["load_ms"] = loadMs;
      if (k > 0) j["pose_ms"] = player.lastPoseMs();  // pose, BVH build and upload of this frame
      j["bvh_build_ms"] = compiled->buildMs;
      if (compiled->bvh.twoLevel) {
        j["top_build_ms"] = compiled->bvh.stats.topBuildMs;  // or its refit's
        j["top_refits"] = compiled->bvh.stats.topRefits;
        j["world_refit_ms"] = compiled->bvh.stats.worldRefitMs;  // 0: the world's tree was kept or built
      }
      j["upload_ms"] = gpuScene->uploadMs;
      j["upload_bytes"] = gpuScene->uploadBytes;  // the scene's geometry (a pose: what it changed)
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
      addRungStats(j, *rung);
      std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
      std::fflush(stdout);
    }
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
  addFlag(*cmd, "--stats", a->stats, "print one JSON line of timings and ray counts (one per frame)")
      .group(out);
  const char* seq = "Sequence";
  addParsed(
      *cmd, "--time-range", "START:END",
      [r = &a->timeRange](const std::string& v) {
        *r = v;
        return okStatus();
      },
      "render the frames at START + k/F for every k with START + k/F < END (seconds; needs --fps); each "
      "output name takes the frame number k as a printf pattern, e.g. -o out/frame_%04d.png")
      .group(seq);
  addNumber(*cmd, "--fps", a->fps, 1e-6, 1e6, "frames per second of --time-range", "none").group(seq);
  addParsed(
      *cmd, "--region", "X0,Y0,X1,Y1",
      [r = &a->o.settings.region](const std::string& v) { return parseRegion("--region", v, *r); },
      "render only the pixels [X0, X1) x [Y0, Y1) of the image (its size, camera and per-pixel random "
      "streams unchanged): the outputs are that rectangle, and rectangles put together equal the whole "
      "render bit for bit")
      .group(out);
  addFlag(*cmd, "--progress", a->progress, "a percentage on stderr (default when stderr is a terminal)")
      .group(out);
  addFlag(
      *cmd, "--no-progress", [p = &a->progress] { *p = false; }, "no percentage")
      .group(out);
  addBudgetOptions(*cmd, a->budget);
  addContextOptions(*cmd, a->o.context);
  addKnobs(*cmd, a->o.settings, kKnobAll, &a->budget.given);
}

void addInfoCommand(CLI::App& app, Run& run) {
  auto a = std::make_shared<InfoArgs>();
  CLI::App* cmd =
      addCommand(app, "info", "scene and BVH statistics as one JSON line", run, [a] { return info(*a); });
  addSceneArg(*cmd, a->o.scene);
  addFlag(*cmd, "--predict", a->predict,
          "print the cost model's predicted render time of the knobs' settings and its parts, one line each "
          "(runs the pilots the model lacks; docs/quality.md)");
  addContextOptions(*cmd, a->o.context);
  addKnobs(*cmd, a->o.settings, kKnobAll, &a->given);
}

void addSelfcheckCommand(CLI::App& app, Run& run) {
  auto o = std::make_shared<CommonOptions>();
  CLI::App* cmd = addCommand(app, "selfcheck", "create the device, run one kernel, print the device name",
                             run, [o] { return selfcheck(*o); });
  addContextOptions(*cmd, o->context);
}

}  // namespace whitted::app
