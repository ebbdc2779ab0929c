// The command line on CLI11: the helpers every subcommand registers its options with, so that
// values are parsed by one set of functions (util/parse.h), the knobs come from the knob table
// (render/settings.h) and --help states each option's values, range and default.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.h"

namespace whitted::app {

// The root of the command line; each add*Command adds its subcommand. Also the fuzzer's.
void configureApp(CLI::App& app);
// A subcommand; when the command line chooses it, `run` becomes `body`.
CLI::App* addCommand(CLI::App& app, const std::string& name, const std::string& description, Run& run,
                     std::function<int()> body);

// The knobs of knobTable() whose KnobUse bits meet `use`, into `s`.
void addKnobs(CLI::App& cmd, RenderSettings& s, unsigned use);
// The common options: --device, --validation, --sync-validation.
void addContextOptions(CLI::App& cmd, vk::ContextOptions& o);
// The positional SCENE (required).
void addSceneArg(CLI::App& cmd, std::string& scene);
void addSceneArgs(CLI::App& cmd, std::vector<std::string>& scenes);

// Options whose value util/parse.h parses; --help shows the range and, as the default, the value
// `dst` holds when the option is added, unless `defaultText` is given.
CLI::Option* addInt(CLI::App& cmd, const std::string& name, int& dst, long long lo, long long hi,
                    const std::string& help, const std::string& defaultText = "");
CLI::Option* addNumber(CLI::App& cmd, const std::string& name, double& dst, double lo, double hi,
                       const std::string& help, const std::string& defaultText = "");
CLI::Option* addNumber(CLI::App& cmd, const std::string& name, float& dst, double lo, double hi,
                       const std::string& help, const std::string& defaultText = "");
// One of `choices` ("on|off"), stored as the word.
CLI::Option* addChoice(CLI::App& cmd, const std::string& name, std::string& dst, const char* choices,
                       const std::string& help);
// An option whose value `parse` checks (an error naming the flag makes it a usage error).
CLI::Option* addParsed(CLI::App& cmd, const std::string& name, const std::string& value,
                       std::function<Status(const std::string&)> parse, const std::string& help);
// A file name option (no default).
CLI::Option* addFile(CLI::App& cmd, const std::string& name, std::string& dst, const std::string& value,
                     const std::string& help);

// A number as --help shows it: 0.02, 33, 3e+38.
std::string numberText(double v);

// Parses `args` (without the program name). nullopt: run the chosen command; else the exit code:
// 0 after --help (printed to stdout), 2 after a usage error (one line naming the flag, stderr).
std::optional<int> parseCommandLine(CLI::App& app, std::vector<std::string> args);

}  // namespace whitted::app
