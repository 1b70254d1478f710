// interrap check FILE... [--world grid|khepera] [--print]

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "domains/primitives.h"
#include "kb/input_file.h"
#include "reactor/pattern_library.h"
#include "reactor/pattern_printer.h"

namespace interrap::cli {
namespace {

struct CheckOptions {
  std::vector<std::string> files;
  std::string world = "grid";
  bool print = false;
};

int run_check(const CheckOptions& options) {
  kb::Diagnostics diagnostics;
  reactor::PatternLibrary library;
  bool unreadable = false;
  for (const auto& file : options.files) {
    const std::optional<std::string> text = kb::read_input_file(file, diagnostics);
    if (!text) {
      unreadable = true;
      continue;
    }
    library.add_text(*text, file, diagnostics);
  }
  if (!unreadable) library.check(domains::primitives_of(options.world), diagnostics);
  std::cerr << diagnostics.format();
  if (unreadable) return kExitUsage;
  if (diagnostics.has_errors()) {
    std::cerr << diagnostics.error_count() << " error" << (diagnostics.error_count() == 1 ? "" : "s")
              << " in " << options.files.size() << " file" << (options.files.size() == 1 ? "" : "s") << "\n";
    return kExitGoalNotReached;
  }
  if (options.print) {
    std::cout << reactor::format_patterns(library.patterns());
  } else {
    std::cout << library.size() << " pattern" << (library.size() == 1 ? "" : "s") << " in "
              << options.files.size() << " file" << (options.files.size() == 1 ? "" : "s") << ": no errors\n";
  }
  return kExitOk;
}

}  // namespace

void add_check_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<CheckOptions>();
  CLI::App* check = app.add_subcommand("check", "Check pattern files (*.pob) and report every error");
  check->footer(
      "Loads the files as one pattern library: patterns may activate patterns of another file.\n"
      "Errors are printed as file:line:col: error: message. Exit 0 when clean, 1 on any error,\n"
      "2 when a file cannot be read or is larger than 16 MiB.\n\n"
      "Example:\n  interrap check domains/forks/patterns/*.pob --world grid");
  check->add_option("files", options->files, "Pattern files to check")->required();
  check->add_option("--world", options->world, "The world whose primitives ex(...) may name")
      ->check(CLI::IsMember({"grid", "khepera"}))
      ->capture_default_str();
  check->add_flag("--print", options->print, "Print the checked patterns as canonical text");
  check->callback([options, &exit_code] { exit_code = run_check(*options); });
}

}  // namespace interrap::cli
