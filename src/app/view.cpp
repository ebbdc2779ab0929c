// `whitted view SCENE`: the viewer's options, their checks, and the scene and device it runs
// on. The viewer itself (window, frame loop, camera rig, present pass, frameless scheduling,
// the frameless study) is src/viewer/.
#include <strings.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "app/cli.h"
#include "app/commands.h"
#include "budget/ladder.h"
#include "budget/pilot.h"
#include "render/gpu_scene.h"
#include "render/renderer.h"
#include "util/progress.h"
#include "viewer/study.h"
#include "viewer/viewer.h"
#include "viewer/window.h"

namespace whitted::app {

namespace {

int fail(const std::string& message) {
  std::fprintf(stderr, "whitted: %s\n", message.c_str());
  return 1;
}

struct ViewArgs {
  CommonOptions common;
  viewer::ViewOptions o;
  std::string vsync = "on";
};

// --target-fps: the scene's ladder for moving frames (one sample per pixel, at the render size),
// cheapest first, each with its predicted frame time, up to the first that misses the rate.
Status predictRungs(vk::Context& c, Renderer& renderer, const Camera& camera, const std::string& scenePath,
                    const RenderSettings& s, viewer::ViewOptions& o) {
  auto pilot = budget::CostPilot::open(c, renderer, camera, scenePath);
  if (!pilot) return pilot.error();
  const double frameMs = 1000.0 / o.targetFps;
  auto est = pilot->estimate(s);
  if (!est) return est.error();
  for (const budget::Rung& r : budget::sceneLadder(s, renderer.compiled().features, *est)) {
    RenderSettings m = r.s;
    m.spp = 1;
    m.width = std::max(1, static_cast<int>(std::lround(s.width * o.scale)));
    m.height = std::max(1, static_cast<int>(std::lround(s.height * o.scale)));
    auto p = pilot->predict(m);
    if (!p) return p.error();
    m.width = s.width, m.height = s.height;  // the viewer's settings keep the window's size
    o.rungs.push_back({r.name, m, p->ms});
    if (p->ms > frameMs) break;
  }
  std::string line;
  for (const auto& r : o.rungs) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s%s %.1f ms", line.empty() ? "" : ", ", r.name.c_str(), r.predictedMs);
    line += buf;
  }
  std::fprintf(stderr, "whitted: view: target %.4g fps (%.1f ms): rungs predicted (%d pilot renders): %s\n",
               o.targetFps, frameMs, pilot->pilotsRun(), line.c_str());
  return okStatus();
}

// Runs work() on a worker thread while the window, open already, stays responsive: its events
// are handled, its title shows the step and its progress (util/progress.h), and a scripted run
// (--frames) names each step on stderr. Closing the window (or Esc) meanwhile quits at once:
// nothing has been written yet. Without a window, work() runs here. Either way the step work()
// began is ended with it.
template <class Work>
auto whileLoading(viewer::Display* display, const std::string& name, bool scripted, Work work) {
  if (!display) {
    auto result = work();
    progress::end();
    return result;
  }
  std::optional<decltype(work())> result;
  std::exception_ptr failed;
  std::atomic<bool> done{false};
  std::thread worker([&] {
    try {
      result.emplace(work());
      progress::end();
    } catch (...) {
      failed = std::current_exception();
    }
    done = true;
  });
  std::string shown;
  progress::Step named = progress::Step::None;
  while (!done) {
    if (display->waitEvents(0.1)) std::_Exit(0);
    progress::Snapshot now = progress::snapshot();
    std::string title = "whitted - " + name;
    if (now.step != progress::Step::None) title += " - " + progress::describe(now);
    if (title != shown) display->setTitle(title), shown = title;
    if (scripted && now.step != named && now.step != progress::Step::None)
      std::fprintf(stderr, "whitted: view: %s\n", progress::stepName(now.step));
    named = now.step;
  }
  worker.join();
  if (failed) std::rethrow_exception(failed);
  return std::move(*result);
}

int view(ViewArgs& args) {
  const CommonOptions& common = args.common;
  viewer::ViewOptions& o = args.o;
  o.vsync = args.vsync == "on";
  if (!o.screenshot.empty() && o.frames == 0 && !o.untilReference)
    return usageError("--screenshot needs --frames N or --until-reference (or press P in the viewer)");
  if (o.untilReference && (o.targetFps <= 0.0 || o.frameless || o.orbitDegPerS != 0.0 || o.accumulate))
    return usageError(
        "--until-reference needs --target-fps F > 0 and a still camera (no --orbit, --frameless "
        "or --accumulate)");
  if (!o.screenshot.empty() &&
      (o.screenshot.size() < 4 || strcasecmp(o.screenshot.c_str() + o.screenshot.size() - 4, ".png") != 0))
    return usageError(o.screenshot + ": expected a .png file name");

  // A playing animation is motion: a still camera's climb would never begin.
  if (o.untilReference) o.paused = true;

  // The display first: without one there is nothing to do, whatever the scene.
  bool study = !o.study.empty();
  viewer::Display display;
  if (!study) {
    Status st = display.open();
    if (!st) return fail(st.error().message);
  }

  // The window opens before the scene loads (at the size the command line asks for, or the
  // default), and stays responsive while a large scene loads, builds and uploads.
  std::string sceneName = common.scene.substr(common.scene.find_last_of('/') + 1);
  viewer::Display* loadingWindow = nullptr;
  if (!study) {
    glm::ivec2 first = resolveSize(Scene{}, common.settings);
    Status st = display.openWindow(first.x, first.y, "whitted - " + sceneName);
    if (!st) return fail(st.error().message);
    loadingWindow = &display;
  }
  const bool scripted = o.frames > 0;
  auto scene = whileLoading(loadingWindow, sceneName, scripted,
                            [&] { return loadSceneFor(common.scene, common.settings); });
  if (!scene) return fail(scene.error().message);
  auto compiled =
      whileLoading(loadingWindow, sceneName, scripted, [&] { return compileScene(*scene, common.settings); });
  if (!compiled) return fail(compiled.error().message);
  auto camera = resolveCamera(*scene, *compiled, common.settings);
  if (!camera) return fail(common.scene + ": " + camera.error().message);
  glm::ivec2 size = resolveSize(*scene, common.settings);
  RenderSettings s = common.settings;
  s.width = size.x;
  s.height = size.y;

  vk::ContextOptions co = common.context;
  if (!study) {
    auto names = display.instanceExtensions();
    if (!names) return fail(names.error().message);
    co.instanceExtensions.insert(co.instanceExtensions.end(), names->begin(), names->end());
    co.swapchain = true;
  }
  auto ctx = vk::createContext(co);
  if (!ctx) return fail(ctx.error().message);
  vk::Context& c = **ctx;
  auto gpuScene =
      whileLoading(loadingWindow, sceneName, scripted, [&] { return uploadSceneReleasing(c, *compiled); });
  if (!gpuScene) return validationVerdict(c, fail(common.scene + ": " + gpuScene.error().message));
  Renderer renderer(c, *compiled, *gpuScene);

  viewer::CameraRig rig;
  rig.camera = rig.home = *camera;
  rig.boundsMin = compiled->boundsMin;
  rig.boundsMax = compiled->boundsMax;
  if (study) {
    Status st = viewer::runStudy(c, renderer, rig, s, o, sceneName);
    if (!st) return fail(st.error().message);
    return validationVerdict(c, 0);
  }
  // (A scripted run without --orbit of a still or paused scene never moves: no rung is needed,
  // and no pilot is run. --frames N and --until-reference script it.)
  const bool interactive = o.frames == 0 && !o.untilReference;
  if (o.targetFps > 0.0 && (interactive || o.orbitDegPerS != 0.0 || (scene->animator && !o.paused))) {
    Status st = predictRungs(c, renderer, *camera, common.scene, s, o);
    if (!st)
      std::fprintf(stderr, "whitted: %s: --target-fps off: %s\n", common.scene.c_str(),
                   st.error().message.c_str());
  }
  // The rung a still camera climbs to: the reference of the scene's ladder (the knobs that
  // change nothing in this scene merged), at the window's size. No pilot: it is not predicted.
  if (o.targetFps > 0.0) o.reference = budget::sceneLadder(s, renderer.compiled().features).back().s;
  ScenePlayer player(c, *scene, *compiled, *gpuScene, s);
  auto rc = viewer::runWindow(c, display, renderer, &player, rig, s, o, sceneName);
  if (!rc) return validationVerdict(c, fail(rc.error().message));
  return validationVerdict(c, *rc);
}

}  // namespace

std::string viewerKeysHelp() {
  std::string out;
  for (const auto& [keys, action] : viewer::keyBindings()) {
    std::string line = "  " + keys;
    line.resize(std::max<size_t>(line.size() + 1, 16), ' ');
    out += line + action + "\n";
  }
  return out;
}

void addViewCommand(CLI::App& app, Run& run) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd = addCommand(app, "view", "the interactive viewer (GLFW window, Vulkan swapchain)", run,
                             [a] { return view(*a); });
  addSceneArg(*cmd, a->common.scene);
  viewer::ViewOptions& o = a->o;
  const char* group = "Viewer";
  addChoice(*cmd, "--vsync", a->vsync, "on|off", "FIFO (on) or MAILBOX/IMMEDIATE when available (off)")
      .group(group);
  addInt(*cmd, "--frames", o.frames, 1, 1000000000,
         "exit after N frames and print the average frame time; every frame is then a complete render "
         "of the given settings (as `render` makes it) unless --accumulate or --until-reference",
         "until the window closes")
      .group(group);
  addFile(*cmd, "--screenshot", o.screenshot, "FILE.png",
          "with --frames: save the last presented frame (read back from the swapchain); with "
          "--until-reference: the reference's image")
      .group(group);
  addFlag(*cmd, "--accumulate", o.accumulate, "with --frames: accumulate jittered samples as interactively")
      .group(group);
  addNumber(*cmd, "--scale", o.scale, 0.25, 1.0, "render at this fraction of the window, nearest upscale")
      .group(group);
  addFlag(*cmd, "--frameless", o.frameless, "start in frameless mode").group(group);
  addFlag(*cmd, "--paused", o.paused, "an animated scene starts paused (Space plays; it plays from --time)")
      .group(group);
  addNumber(*cmd, "--blend", o.blend, 0.0, 1.0, "frameless: 0 accumulates, else the exponential decay weight")
      .group(group);
  addNumber(*cmd, "--target-ms", o.targetMs, 1.0, 10000.0,
            "frameless: the frame time that the pixels per frame adapt to")
      .group(group);
  addFile(*cmd, "--frameless-study", o.study, "OUT.csv",
          "offscreen, needs no display: image error after a camera move, frameless against full frames, "
          "per frame for --study-ms")
      .group(group);
  addNumber(*cmd, "--study-ms", o.studyMs, 1.0, 600000.0, "frameless study: its length in milliseconds")
      .group(group);
  addInt(*cmd, "--study-ref-spp", o.studyRefSpp, 1, 4096,
         "frameless study: samples per pixel of the reference")
      .group(group);
  addNumber(*cmd, "--target-fps", o.targetFps, 0.0, 1000.0,
            "while the camera moves, render the highest rung of the quality ladder that the cost model "
            "predicts to hold this frame rate (adapted to the measured frame time); when it stops, "
            "accumulate the reference rung, in frames that hold the rate, up to its samples per pixel; a "
            "knob key turns it off (the given knobs, accumulating); 0: off (docs/quality.md)")
      .group(group);
  addFlag(*cmd, "--until-reference", o.untilReference,
          "exit once the still camera has reached the reference rung's image, printing the seconds it "
          "took (an animated scene starts paused); needs --target-fps")
      .group(group);
  addNumber(*cmd, "--orbit", o.orbitDegPerS, -3600.0, 3600.0,
            "a scripted motion: orbit about the camera's target at this many degrees per second (with "
            "--frames N: prints the frame rate and the rungs used)")
      .group(group);
  addContextOptions(*cmd, a->common.context);
  addKnobs(*cmd, a->common.settings, kKnobAll);
  setFooter(*cmd, "viewer keys:\n" + viewerKeysHelp());
}

}  // namespace whitted::app
