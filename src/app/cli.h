// The command line on CLI11: the helpers every subcommand registers its options with, so that
// values are parsed by one set of functions (util/parse.h), the knobs come from the knob table
// (render/settings.h) and --help states each option's values, range and default.
//
// Only app/cli.cpp includes CLI11 (<CLI/CLI.hpp>, a heavy header-only library): the command
// files see CLI::App and CLI::Option as declared types and use them through these functions.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/commands.h"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace whitted::app {

// The root of the command line (CLI11's App, configured as whitted's: the --help columns, the
// last of a repeated option wins, exactly one subcommand). Also the fuzzer's.
class CommandLine {
 public:
  CommandLine(const std::string& description, const std::string& name);
  ~CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  CLI::App& root() { return *app_; }

 private:
  std::unique_ptr<CLI::App> app_;
};

// An option just added; group() puts it under a heading of --help.
class OptionRef {
 public:
  explicit OptionRef(CLI::Option* option) : option_(option) {}
  OptionRef& group(const std::string& heading);

 private:
  CLI::Option* option_;
};

// A subcommand; when the command line chooses it, `run` becomes `body`.
CLI::App* addCommand(CLI::App& app, const std::string& name, const std::string& description, Run& run,
                     std::function<int()> body);
// Text --help prints after the options of `cmd`.
void setFooter(CLI::App& cmd, const std::string& text);

// The knobs of knobTable() whose KnobUse bits meet `use`, into `s`; `given` (optional)
// receives each knob applied, as its flag and value.
void addKnobs(CLI::App& cmd, RenderSettings& s, unsigned use, std::vector<std::string>* given = nullptr);
// A command of commands (`whitted farm submit ...`): exactly one of them must follow.
CLI::App* addCommandGroup(CLI::App& app, const std::string& name, const std::string& description);
// The common options: --device, --validation, --sync-validation.
void addContextOptions(CLI::App& cmd, vk::ContextOptions& o);
// A required positional argument `name` (e.g. DIR).
void addPositional(CLI::App& cmd, const std::string& name, std::string& dst, const std::string& help);
// The positional SCENE (required).
void addSceneArg(CLI::App& cmd, std::string& scene);
void addSceneArgs(CLI::App& cmd, std::vector<std::string>& scenes);

// Options whose value util/parse.h parses; --help shows the range and, as the default, the value
// `dst` holds when the option is added, unless `defaultText` is given.
OptionRef addInt(CLI::App& cmd, const std::string& name, int& dst, long long lo, long long hi,
                 const std::string& help, const std::string& defaultText = "");
OptionRef addNumber(CLI::App& cmd, const std::string& name, double& dst, double lo, double hi,
                    const std::string& help, const std::string& defaultText = "");
OptionRef addNumber(CLI::App& cmd, const std::string& name, float& dst, double lo, double hi,
                    const std::string& help, const std::string& defaultText = "");
// One of `choices` ("on|off"), stored as the word.
OptionRef addChoice(CLI::App& cmd, const std::string& name, std::string& dst, const char* choices,
                    const std::string& help);
// An option whose value `parse` checks (an error naming the flag makes it a usage error).
OptionRef addParsed(CLI::App& cmd, const std::string& name, const std::string& value,
                    std::function<Status(const std::string&)> parse, const std::string& help);
// A file name option (no default).
OptionRef addFile(CLI::App& cmd, const std::string& name, std::string& dst, const std::string& value,
                  const std::string& help);
// A flag without a value: sets `dst`, or calls `set`.
OptionRef addFlag(CLI::App& cmd, const std::string& name, bool& dst, const std::string& help);
OptionRef addFlag(CLI::App& cmd, const std::string& name, std::function<void()> set, const std::string& help);

// A number as --help shows it: 0.02, 33, 3e+38.
std::string numberText(double v);

// Parses `args` (without the program name). nullopt: run the chosen command; else the exit code:
// 0 after --help (printed to stdout), 2 after a usage error (one line naming the flag, stderr).
std::optional<int> parseCommandLine(CLI::App& app, std::vector<std::string> args);

}  // namespace whitted::app
