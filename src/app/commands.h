// The subcommands of the command line. Each add*Command registers its subcommand and options
// with CLI11 (app/cli.h); the body it leaves in `run` returns the process exit code:
// 0 success, 1 failure at run time (bad scene, device, output), 2 usage error.
#pragma once

#include <functional>
#include <string>

#include "render/settings.h"
#include "vk/context.h"

namespace CLI {
class App;
}

namespace whitted::app {

using Run = std::function<int()>;

void addRenderCommand(CLI::App& app, Run& run);
void addViewCommand(CLI::App& app, Run& run);
void addInfoCommand(CLI::App& app, Run& run);
void addSelfcheckCommand(CLI::App& app, Run& run);
void addBenchCommand(CLI::App& app, Run& run);
void addTradeoffCommand(CLI::App& app, Run& run);
void addFarmCommand(CLI::App& app, Run& run);  // app/farm.cpp

// The viewer's key bindings, as --help and the README show them.
std::string viewerKeysHelp();

// Options every command shares, with the knobs.
struct CommonOptions {
  std::string scene;
  vk::ContextOptions context;
  RenderSettings settings;
};

// `rc`, or 1 in place of 0 when the validation layer reported anything (saying so on stderr):
// tests run with --validation.
int validationVerdict(const vk::Context& ctx, int rc);

// Prints "whitted: MESSAGE (see whitted --help)" for a usage error found after parsing; returns 2.
int usageError(const std::string& message);

}  // namespace whitted::app
