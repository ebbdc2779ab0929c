// whitted: the command line. `render` (offscreen, PNG/PFM/EXR/AOVs), `view` (the real-time viewer),
// `bench` (throughput), `info` (scene and BVH statistics), `selfcheck` (device and one kernel).
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "app/commands.h"
#include "util/cancel.h"
#include "vk/vk_check.h"

namespace {

void printUsage(FILE* out) {
  std::fprintf(out,
               "usage: whitted COMMAND [options]\n"
               "\n"
               "commands:\n"
               "  render SCENE [-o out.png] [--hdr out.pfm] [--depth d.pfm] [--normal n.pfm]\n"
               "         [--exr out.exr] [--stats] [--progress] [knobs]\n"
               "                                          render offscreen to files\n"
               "  view SCENE [knobs] [--vsync on|off] [--frames N] [--screenshot out.png]\n"
               "                                          the interactive viewer\n"
               "  info SCENE [--bvh-bins N] [--bvh-leaf N] scene and BVH statistics as JSON\n"
               "  selfcheck                               create the device, run one kernel\n"
               "  bench SCENE... [--runs N] [--json FILE|-] [--frame-runs N] [--no-embree]\n"
               "         [--workgroup WxH] [--order linear|tile] [--kernel prod|exp] [knobs]\n"
               "                                          traversal Mrays/s vs Embree, frame time\n"
               "  tradeoff SCENE... [--out DIR] [--runs N] [--cache DIR] [--ref-spp N]\n"
               "         [--ref-light-samples N] [--ref-ambient-samples N] [--bvh] [knobs]\n"
               "                                          speed/accuracy of every knob vs a reference\n"
               "\n"
               "SCENE is a .json, .nff, .gltf or .glb file.\n"
               "\n"
               "common options:\n"
               "  --device NAME|INDEX   Vulkan device (default: first GPU, else lavapipe;\n"
               "                        also WHITTED_DEVICE)\n"
               "  --validation          enable the Khronos validation layer (fails on messages)\n"
               "\n"
               "knobs (RenderSettings):\n");
  for (const whitted::KnobInfo& k : whitted::knobTable())
    std::fprintf(out, "  %-16s %-28s %s\n", k.flag, k.value, k.help);
  whitted::app::printViewerKeys(out);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    printUsage(stderr);
    return 2;
  }
  const std::string command = args[0];
  args.erase(args.begin());
  if (command == "--help" || command == "-h" || command == "help") {
    printUsage(stdout);
    return 0;
  }
  whitted::installCancelHandlers();
  try {
    if (command == "render") return whitted::app::cmdRender(args);
    if (command == "view") return whitted::app::cmdView(args);
    if (command == "info") return whitted::app::cmdInfo(args);
    if (command == "selfcheck") return whitted::app::cmdSelfcheck(args);
    if (command == "bench") return whitted::app::cmdBench(args);
    if (command == "tradeoff") return whitted::app::cmdTradeoff(args);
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
  std::fprintf(stderr, "whitted: unknown command '%s' (see whitted --help)\n", command.c_str());
  return 2;
}
