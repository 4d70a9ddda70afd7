// The `ulna` programs' entry (the CLI and its benchmarks, `ulna bench`): parse, run the
// command's callback, say what went wrong the way every ulna command does, the exit code.
#include "cli_main.hpp"

#include <algorithm>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include "io/terminal_text.hpp"

namespace ulna::cli {
int& exit_code() {
  static int code = 0;
  return code;
}

namespace {

/// Levenshtein distance (command names: a few letters).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// The named, listed subcommands of `app` (not its option groups).
std::vector<const CLI::App*> commands_of(const CLI::App& app) {
  return app.get_subcommands([](const CLI::App* s) { return !s->get_name().empty() && !s->get_group().empty(); });
}

void list_commands(const CLI::App& app, const std::string& path) {
  std::cerr << "The commands of '" << path << "':\n";
  for (const CLI::App* s : commands_of(app)) {
    std::string first = s->get_description().substr(0, s->get_description().find('\n'));
    std::cerr << "  " << s->get_name() << std::string(s->get_name().size() < 12 ? 12 - s->get_name().size() : 1, ' ') << first
              << "\n";
  }
  std::cerr << "'" << path << " COMMAND --help' for a command's options.\n";
}

/// After a failed parse: where a command was expected and the word given is none (or none was
/// given), says so, with the nearest command and the list. False when the failure is another.
bool explain_command(const CLI::App& app, int argc, char** argv, const std::string& program) {
  const CLI::App* level = &app;
  std::string path = program;
  for (int i = 1;; ++i) {
    const std::vector<const CLI::App*> commands = commands_of(*level);
    if (commands.empty()) return false;
    if (i >= argc) {
      std::cerr << "ulna: '" << path << "' needs a command.\n";
      list_commands(*level, path);
      return true;
    }
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') return false;  // an option: CLI11's own message
    const auto named = std::find_if(commands.begin(), commands.end(), [&](const CLI::App* s) { return s->check_name(word); });
    if (named == commands.end()) {
      const CLI::App* nearest = nullptr;
      std::size_t best = std::max<std::size_t>(2, word.size() / 3) + 1;  // at most 2 edits, a third of a long word
      for (const CLI::App* s : commands) {
        const std::size_t d = edit_distance(word, s->get_name());
        if (d < best) {
          best = d;
          nearest = s;
        }
      }
      std::cerr << "ulna: unknown command '" << word << "'" << (path == "ulna" ? "" : " for '" + path + "'");
      if (nearest) std::cerr << " - did you mean '" << nearest->get_name() << "'?";
      std::cerr << "\n";
      list_commands(*level, path);
      return true;
    }
    level = *named;
    path += " " + word;
  }
}

}  // namespace

int parse_and_run(CLI::App& app, int argc, char** argv, const std::string& program) {
  // Exit codes: 0 ok, 1 a failure (bad input, a run that could not be done), 2 a usage
  // error (unknown command or option, a bad option value); a run a stop signal ended: 128 +
  // the signal (docs/teleoperation.md, "How a run ends").
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() != 0 && explain_command(app, argc, argv, program)) return 2;
    return app.exit(e) == 0 ? 0 : 2;  // --help and --version are not errors
  } catch (const std::exception& e) {
    // messages quote what files hold (names, values): shown escaped, never acted on by the terminal
    std::cerr << "ulna: error: " << io::terminal_safe(e.what(), 1u << 16) << "\n";
    return 1;
  }
  return exit_code();
}

}  // namespace ulna::cli
