// whitted: the command line. `render` (offscreen, PNG/PFM/EXR/AOVs), `view` (the real-time viewer),
// `bench` (throughput), `tradeoff` (speed against accuracy), `info` (scene and BVH statistics),
// `selfcheck` (device and one kernel). The options are CLI11's (app/cli.h).
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "util/cancel.h"
#include "vk/vk_check.h"

int main(int argc, char** argv) {
  namespace app = whitted::app;
  app::CommandLine commandLine("whitted: an interactive Whitted-style ray tracer in Vulkan compute shaders",
                               "whitted");
  CLI::App& cli = commandLine.root();
  app::Run run;
  app::addRenderCommand(cli, run);
  app::addViewCommand(cli, run);
  app::addInfoCommand(cli, run);
  app::addSelfcheckCommand(cli, run);
  app::addBenchCommand(cli, run);
  app::addTradeoffCommand(cli, run);
  app::addFarmCommand(cli, run);
  app::setFooter(cli,
                 "SCENE is a .json, .nff, .gltf or .glb file.\n\nviewer keys:\n" + app::viewerKeysHelp());
  try {
    if (auto rc = app::parseCommandLine(cli, std::vector<std::string>(argv + 1, argv + argc))) return *rc;
    whitted::installCancelHandlers();
    return run();
  } catch (const whitted::vk::VulkanError& e) {
    std::fprintf(stderr, "whitted: Vulkan error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "whitted: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "whitted: %s\n", e.what());
    return 1;
  }
}
