// geomhair: the reference command-line driver. Subcommands live in commands/*.cpp.

#include <cstdio>
#include <exception>
#include <filesystem>
#include <new>
#include <string>
#include <vector>

#include <geomhair/core/version.hpp>

#include "cli.hpp"

namespace {

void print_overview() {
  std::printf(
      "geomhair %s: hair strands from colorless 3D geometry\n\nusage: geomhair <command> [arguments]\n\ncommands:\n",
      geomhair::version_string);
  for (const auto& [name, c] : geomhair_cli::command_table()) {
    std::string left = "  " + name;
    if (left.size() < 18) left.append(18 - left.size(), ' ');
    // The first line of the summary (the rest is for `geomhair <command> --help`).
    std::printf("%s%s\n", left.c_str(), c.summary.substr(0, c.summary.find('\n')).c_str());
  }
  std::printf("\n`geomhair <command> --help` describes a command's arguments.\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> tokens(argv + 1, argv + argc);
  if (tokens.empty() || tokens[0] == "--help" || tokens[0] == "-h" || tokens[0] == "help") {
    if (tokens.size() >= 2 && tokens[0] == "help") {
      tokens = {tokens[1], "--help"};
    } else {
      print_overview();
      return tokens.empty() ? 2 : 0;
    }
  }
  if (tokens[0] == "--version") {
    std::printf("geomhair %s\n", geomhair::version_string);
    return 0;
  }
  const std::string name = tokens[0];
  auto it = geomhair_cli::command_table().find(name);
  if (it == geomhair_cli::command_table().end()) {
    std::fprintf(stderr, "geomhair: unknown command '%s' (run `geomhair --help` for the list)\n", name.c_str());
    return 2;
  }
  geomhair_cli::arguments args(name, std::vector<std::string>(tokens.begin() + 1, tokens.end()));
  args.set_usage(it->second.usage, it->second.summary);
  try {
    return it->second.run(args);
  } catch (const geomhair_cli::usage_error& e) {
    std::fprintf(stderr, "geomhair %s: %s\n", name.c_str(), e.what());
    return 2;
  } catch (const geomhair::error& e) {
    // A message located in a library function rather than a file names the command's input
    // files instead (the positionals that are files).
    if (geomhair_cli::internal_location(e.where())) {
      std::string files;
      for (const auto& p : args.positionals()) {
        std::error_code ec;
        if (std::filesystem::is_regular_file(p, ec)) files += (files.empty() ? "" : ", ") + p;
      }
      if (!files.empty()) {
        std::fprintf(stderr, "geomhair %s: error: %s: %s\n", name.c_str(), files.c_str(), e.message().c_str());
        return 1;
      }
      std::fprintf(stderr, "geomhair %s: error: %s\n", name.c_str(), e.message().c_str());
      return 1;
    }
    std::fprintf(stderr, "geomhair %s: error: %s\n", name.c_str(), e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "geomhair %s: error: out of memory\n", name.c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "geomhair %s: error: %s\n", name.c_str(), e.what());
    return 1;
  }
}
