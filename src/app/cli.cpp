#include "app/cli.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "util/parse.h"

namespace whitted::app {

namespace {

constexpr size_t kNameColumn = 40;  // --help: options and their values
constexpr size_t kTextColumn = 70;  // --help: the description beside them

// Breaks `text` into lines of at most kTextColumn characters (CLI11 indents each line).
std::string wrap(const std::string& text) {
  std::istringstream in(text);
  std::string word, out;
  size_t line = 0;
  while (in >> word) {
    if (line > 0 && line + 1 + word.size() > kTextColumn) {
      out += '\n';
      line = 0;
    } else if (line > 0) {
      out += ' ';
      ++line;
    }
    out += word;
    line += word.size();
  }
  return out;
}

// The description of an option: what it does, then its range and default.
std::string describeOption(const std::string& help, const std::string& range, const std::string& def) {
  std::string d = help;
  std::string tail;
  if (!range.empty()) tail = "range " + range;
  if (!def.empty()) tail += (tail.empty() ? "" : "; ") + std::string("default ") + def;
  if (!tail.empty()) d += " [" + tail + "]";
  return wrap(d);
}

// An option with one value, handed as text to `parse`.
OptionRef addValue(CLI::App& cmd, const std::string& name, const std::string& value,
                   std::function<Status(const std::string&)> parse, const std::string& description) {
  return OptionRef(cmd.add_option_function<std::string>(
                          name,
                          [parse = std::move(parse)](const std::string& v) {
                            Status st = parse(v);
                            if (!st) throw CLI::ValidationError(st.error().message);
                          },
                          description)
                       ->type_name(value));
}

template <class T>
OptionRef addNumberAs(CLI::App& cmd, const std::string& name, T& dst, double lo, double hi,
                      const std::string& help, const std::string& defaultText) {
  auto parse = [&dst, name, lo, hi](const std::string& v) {
    return store(dst, parseNumber(name, v, lo, hi));
  };
  std::string def = defaultText.empty() ? numberText(dst) : defaultText;
  return addValue(cmd, name, "X", parse, describeOption(help, rangeText(lo, hi, false), def));
}

// The subcommand that the parse reached (the root if none).
const CLI::App* chosen(const CLI::App& app) {
  const CLI::App* a = &app;
  while (!a->get_subcommands().empty()) a = a->get_subcommands().front();
  return a;
}

// CLI11's message, or ours where ours says more: the option or command that is not known.
std::string messageOf(const CLI::App& app, const CLI::ParseError& e) {
  std::vector<std::string> left = app.remaining(true);
  for (const std::string& a : left)
    if (a.size() > 1 && a[0] == '-') return "unknown option " + a;
  if (!left.empty())
    return chosen(app) == &app ? "unknown command '" + left.front() + "'"
                               : "unexpected argument '" + left.front() + "'";
  if (chosen(app) == &app && dynamic_cast<const CLI::RequiredError*>(&e)) return "no command given";
  return e.what();
}

}  // namespace

std::string numberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

CommandLine::CommandLine(const std::string& description, const std::string& name)
    : app_(std::make_unique<CLI::App>(description, name)) {
  app_->get_formatter()->column_width(kNameColumn);
  app_->option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app_->require_subcommand(1);
}

CommandLine::~CommandLine() = default;

OptionRef& OptionRef::group(const std::string& heading) {
  option_->group(heading);
  return *this;
}

CLI::App* addCommand(CLI::App& app, const std::string& name, const std::string& description, Run& run,
                     std::function<int()> body) {
  CLI::App* cmd = app.add_subcommand(name, description);
  cmd->callback([&run, body = std::move(body)] { run = body; });
  return cmd;
}

void setFooter(CLI::App& cmd, const std::string& text) { cmd.footer(text); }

void addKnobs(CLI::App& cmd, RenderSettings& s, unsigned use, std::vector<std::string>* given) {
  for (const KnobInfo& k : knobTable()) {
    if ((k.use & use) == 0) continue;
    addValue(
        cmd, k.flag, k.value,
        [&s, &k, given](const std::string& v) {
          Status st = k.apply(s, k, v);
          if (st && given) given->insert(given->end(), {k.flag, v});
          return st;
        },
        describeOption(k.help, knobRangeText(k), k.defaultText))
        .group("Knobs (RenderSettings)");
  }
}

CLI::App* addCommandGroup(CLI::App& app, const std::string& name, const std::string& description) {
  CLI::App* cmd = app.add_subcommand(name, description);
  cmd->require_subcommand(1);
  return cmd;
}

void addContextOptions(CLI::App& cmd, vk::ContextOptions& o) {
  const char* group = "Device";
  cmd.add_option("--device", o.device,
                 wrap("Vulkan device by name or index (default: the first discrete GPU, else the first "
                      "device; also WHITTED_DEVICE)"))
      ->type_name("NAME|INDEX")
      ->group(group);
  cmd.add_flag("--validation", o.validation,
               wrap("enable the Khronos validation layer; any message fails the command (exit 1)"))
      ->group(group);
  cmd.add_flag_callback(
         "--sync-validation", [&o] { o.validation = o.synchronizationValidation = true; },
         wrap("--validation with synchronization validation"))
      ->group(group);
}

void addPositional(CLI::App& cmd, const std::string& name, std::string& dst, const std::string& help) {
  cmd.add_option(name, dst, help)->type_name("")->required();
}

void addSceneArg(CLI::App& cmd, std::string& scene) {
  cmd.add_option("SCENE", scene, "a .json, .nff, .ply, .gltf or .glb scene file")->type_name("")->required();
}

void addSceneArgs(CLI::App& cmd, std::vector<std::string>& scenes) {
  cmd.add_option("SCENE", scenes, "one or more .json, .nff, .ply, .gltf or .glb scene files")
      ->type_name("")
      ->required();
}

OptionRef addInt(CLI::App& cmd, const std::string& name, int& dst, long long lo, long long hi,
                 const std::string& help, const std::string& defaultText) {
  auto parse = [&dst, name, lo, hi](const std::string& v) {
    return store(dst, parseInteger(name, v, lo, hi));
  };
  std::string def = defaultText.empty() ? std::to_string(dst) : defaultText;
  return addValue(
      cmd, name, "N", parse,
      describeOption(help, rangeText(static_cast<double>(lo), static_cast<double>(hi), true), def));
}

OptionRef addNumber(CLI::App& cmd, const std::string& name, double& dst, double lo, double hi,
                    const std::string& help, const std::string& defaultText) {
  return addNumberAs(cmd, name, dst, lo, hi, help, defaultText);
}

OptionRef addNumber(CLI::App& cmd, const std::string& name, float& dst, double lo, double hi,
                    const std::string& help, const std::string& defaultText) {
  return addNumberAs(cmd, name, dst, lo, hi, help, defaultText);
}

OptionRef addChoice(CLI::App& cmd, const std::string& name, std::string& dst, const char* choices,
                    const std::string& help) {
  auto parse = [&dst, name, choices](const std::string& v) -> Status {
    auto r = parseChoice(name, v, choices);
    if (!r) return r.error();
    dst = v;
    return okStatus();
  };
  return addValue(cmd, name, choices, parse, describeOption(help, "", dst));
}

OptionRef addParsed(CLI::App& cmd, const std::string& name, const std::string& value,
                    std::function<Status(const std::string&)> parse, const std::string& help) {
  return addValue(cmd, name, value, std::move(parse), wrap(help));
}

OptionRef addFile(CLI::App& cmd, const std::string& name, std::string& dst, const std::string& value,
                  const std::string& help) {
  return OptionRef(cmd.add_option(name, dst, wrap(help))->type_name(value));
}

OptionRef addFlag(CLI::App& cmd, const std::string& name, bool& dst, const std::string& help) {
  return OptionRef(cmd.add_flag(name, dst, wrap(help)));
}

OptionRef addFlag(CLI::App& cmd, const std::string& name, std::function<void()> set,
                  const std::string& help) {
  return OptionRef(cmd.add_flag_callback(name, std::move(set), wrap(help)));
}

std::optional<int> parseCommandLine(CLI::App& app, std::vector<std::string> args) {
  if (args.empty()) {
    std::fputs(app.help().c_str(), stderr);
    return 2;
  }
  if (args.size() == 1 && args[0] == "help") args[0] = "--help";
  std::reverse(args.begin(), args.end());  // CLI11 takes the arguments from the back
  try {
    app.parse(args);
  } catch (const CLI::CallForHelp&) {
    bool root = chosen(app) == &app;
    std::fputs(app.help("", root ? CLI::AppFormatMode::All : CLI::AppFormatMode::Normal).c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    const CLI::App* cmd = chosen(app);
    std::string see = cmd == &app ? "whitted --help" : "whitted " + cmd->get_name() + " --help";
    std::fprintf(stderr, "whitted: %s (see %s)\n", messageOf(app, e).c_str(), see.c_str());
    return 2;
  }
  return std::nullopt;
}

}  // namespace whitted::app
