// libFuzzer target: the command-line parser (app::parseCommandLine on a CLI11 app with a
// `render`-like subcommand: the knobs, the common options and a few output flags; and
// whitted::applyKnob on every adjacent pair of arguments). The input is the argument list, one
// argument per line. Never crashes; whatever it accepts is within the ranges that --help documents.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "app/cli.h"
#include "render/settings.h"

namespace {

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// The documented ranges of every knob (src/render/settings.cpp knobTable()).
bool inRange(const whitted::RenderSettings& s) {
  const whitted::CameraOverride& c = s.camera;
  return s.width >= 0 && s.width <= 16384 && s.height >= 0 && s.height <= 16384 && s.spp >= 1 &&
         s.spp <= 4096 && s.maxDepth >= 0 && s.maxDepth <= 16 && s.minWeight >= 0.0f && s.minWeight <= 1.0f &&
         s.lightSamples >= 1 && s.lightSamples <= 4096 && s.ambientSamples >= 1 && s.ambientSamples <= 4096 &&
         s.tileSize >= 8 && s.tileSize <= 4096 && s.bvhBins >= 2 && s.bvhBins <= 256 && s.bvhLeafSize >= 1 &&
         s.bvhLeafSize <= 64 && (!c.fovY || (*c.fovY > 0.0f && *c.fovY < 180.0f)) &&
         (!c.from || finite(*c.from)) && (!c.at || finite(*c.at)) && (!c.up || finite(*c.up)) &&
         (!s.scene.lightRadius || (std::isfinite(*s.scene.lightRadius) && *s.scene.lightRadius >= 0.0f)) &&
         (!s.scene.background || (finite(*s.scene.background) && s.scene.background->x >= 0.0f &&
                                  s.scene.background->y >= 0.0f && s.scene.background->z >= 0.0f)) &&
         s.scene.gltfScene >= -1 && s.scene.gltfCamera >= 0;
}

std::vector<std::string> splitLines(const uint8_t* data, size_t size) {
  std::vector<std::string> out(1);
  for (size_t i = 0; i < size; ++i) {
    if (data[i] == '\n') {
      out.emplace_back();
      continue;
    }
    out.back() += static_cast<char>(data[i]);
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 4096) return 0;  // a command line, not a file
  std::vector<std::string> args = splitLines(data, size);

  namespace app = whitted::app;
  app::CommonOptions o;
  std::string png, hdr;
  bool stats = false;
  app::CommandLine commandLine("fuzz", "whitted");
  CLI::App& cli = commandLine.root();
  app::Run run;
  CLI::App* cmd = app::addCommand(cli, "render", "render-like", run, [] { return 0; });
  if (size % 2 == 0) app::addSceneArg(*cmd, o.scene);
  app::addFile(*cmd, "-o", png, "FILE.png", "output");
  app::addFile(*cmd, "--hdr", hdr, "FILE.pfm", "output");
  app::addFlag(*cmd, "--stats", stats, "stats");
  app::addContextOptions(*cmd, o.context);
  app::addKnobs(*cmd, o.settings, whitted::kKnobAll);
  std::vector<std::string> line = args;  // the corpus holds the arguments after the command
  line.insert(line.begin(), "render");
  std::optional<int> rc = app::parseCommandLine(cli, line);
  if (rc && *rc != 0 && *rc != 2) __builtin_trap();
  if (!rc && (!run || !inRange(o.settings))) __builtin_trap();
  if (!rc) run();

  for (size_t i = 0; i + 1 < args.size(); ++i) {
    whitted::RenderSettings s;
    bool known = false;
    whitted::Status st = whitted::applyKnob(s, args[i], args[i + 1], &known);
    if (st.ok() && (!known || !inRange(s))) __builtin_trap();
    if (!st.ok() && st.error().message.empty()) __builtin_trap();
    (void)whitted::describe(s);
  }
  return 0;
}
