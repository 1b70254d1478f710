#include "cli/parse.h"

#include <algorithm>
#include <iostream>
#include <string_view>

#include "cli/commands.h"

namespace interrap::cli {

namespace {

// What a kind of option wants, in words, from CLI11's type name.
std::string wanted(const std::string& type) {
  if (type == "UINT") return "a whole number from 0 to 18446744073709551615";
  if (type == "INT") return "a whole number";
  if (type == "FLOAT") return "a number";
  return "a value of the kind " + type;
}

// One line for a bad command line: what is wrong, with the flag, what it wants and what it found where
// CLI11 only says "Could not convert", and where the options are listed. No page of help: the error
// would scroll away under it.
std::string usage_error(const CLI::ParseError& e, CLI::App& app) {
  CLI::App* command = &app;
  for (CLI::App* sub : app.get_subcommands({})) {
    if (sub->parsed()) command = sub;
  }
  std::string message = e.what();
  constexpr std::string_view kConversion = "Could not convert: ";
  if (message.starts_with(kConversion)) {
    const std::size_t equals = message.find(" = ", kConversion.size());
    if (equals != std::string::npos) {
      const std::string name = message.substr(kConversion.size(), equals - kConversion.size());
      const std::string value = message.substr(equals + 3);
      const CLI::Option* option = command->get_option_no_throw(name);
      const std::string type = option != nullptr ? option->get_type_name() : std::string();
      message = name + ": expected " + (type.empty() ? std::string("another value") : wanted(type)) +
                ", got '" + value + "'";
    }
  }
  const std::string help =
      command == &app ? "interrap --help" : "interrap " + command->get_name() + " --help";
  return "interrap: error: " + message + " (" + help + " lists the options)";
}

}  // namespace

int parse_and_run(CLI::App& app, std::vector<std::string> arguments, const int& exit_code,
                  const char* overview) {
  std::reverse(arguments.begin(), arguments.end());  // CLI11 takes them last first
  try {
    app.parse(arguments);
  } catch (const CLI::CallForHelp& e) {
    for (CLI::App* command : app.get_subcommands({})) {
      if (command->parsed()) return app.exit(e);
    }
    std::cout << overview;
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return 0;
  } catch (const CLI::CallForVersion& e) {
    std::cout << e.what() << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << usage_error(e, app) << "\n";
    return kExitUsage;
  }
  return exit_code;
}

}  // namespace interrap::cli
