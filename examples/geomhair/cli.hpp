#pragma once
// The driver's command framework: self-registering subcommands and a strict argument parser.
//
// A command lives in commands/<name>.cpp and registers itself:
//
//   static int run_mesh_info(geomhair_cli::arguments& args) {
//     args.value_option("--json", "OUT", "write the summary as JSON");
//     args.parse(1, 1);                     // exactly one positional
//     const std::string mesh = args.positional(0);
//     ...
//     return 0;
//   }
//   static geomhair_cli::registrar reg{{"mesh-info", "MESH [--json OUT]", "vertices, faces, ...", run_mesh_info}};
//
// Exit codes: 0 success; 1 a geomhair::error or any other failure (one line on stderr);
// 2 bad arguments (usage_error). Every command accepts --threads T, --quiet and --help.

#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <geomhair/core/error.hpp>
#include <geomhair/core/file_io.hpp>
#include <geomhair/core/parallel.hpp>
#include <geomhair/core/progress_bar.hpp>

namespace geomhair_cli {

/// Bad command-line arguments: exit code 2.
struct usage_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class arguments;

struct command {
  std::string name;
  std::string usage;    // after "geomhair <name> "
  std::string summary;  // one line
  std::function<int(arguments&)> run;
};

inline std::map<std::string, command>& command_table() {
  static std::map<std::string, command> table;
  return table;
}

/// Registers a command at static-initialisation time.
struct registrar {
  explicit registrar(command c) { command_table()[c.name] = std::move(c); }
};

/// Declare-then-parse arguments of one command.
class arguments {
 public:
  arguments(std::string command_name, std::vector<std::string> tokens)
      : command_(std::move(command_name)), tokens_(std::move(tokens)) {
    flag_option("--quiet", "no progress output");
    value_option("--threads", "T", "threads for parallel work (default: all cores)");
    flag_option("--help", "show this help");
  }

  /// An option with a value, e.g. value_option("--json", "OUT", "..."); `alias` like "-o".
  void value_option(const std::string& name, const std::string& metavar, const std::string& help,
                    const std::string& alias = {}) {
    add(name, alias, true, metavar, help);
  }
  /// A flag without a value.
  void flag_option(const std::string& name, const std::string& help, const std::string& alias = {}) {
    add(name, alias, false, {}, help);
  }

  /// Parses the tokens; needs between min and max positionals (max < 0: unbounded).
  /// Applies --threads. Returns false when --help was given (help already printed).
  bool parse(int min_positionals, int max_positionals) {
    for (std::size_t i = 0; i < tokens_.size(); ++i) {
      const std::string& t = tokens_[i];
      if (t.size() > 1 && t[0] == '-' && !looks_like_number(t)) {
        std::string name = t;
        std::optional<std::string> inline_value;
        const auto eq = t.find('=');
        if (t.rfind("--", 0) == 0 && eq != std::string::npos) {
          name = t.substr(0, eq);
          inline_value = t.substr(eq + 1);
        }
        auto it = aliases_.find(name);
        if (it != aliases_.end()) name = it->second;
        auto spec = specs_.find(name);
        if (spec == specs_.end()) throw usage_error("unknown option " + name);
        if (spec->second.takes_value) {
          if (inline_value) {
            values_[name] = *inline_value;
          } else {
            if (i + 1 >= tokens_.size()) throw usage_error("option " + name + " needs a value (" + spec->second.metavar + ")");
            values_[name] = tokens_[++i];
          }
        } else {
          if (inline_value) throw usage_error("option " + name + " takes no value");
          values_[name] = "1";
        }
      } else {
        positionals_.push_back(t);
      }
    }
    if (has("--help")) {
      std::printf("%s", help_text().c_str());
      return false;
    }
    if (int(positionals_.size()) < min_positionals)
      throw usage_error("missing argument" + std::string(min_positionals - int(positionals_.size()) > 1 ? "s" : "") +
                        "; usage: geomhair " + command_ + " " + usage_);
    if (max_positionals >= 0 && int(positionals_.size()) > max_positionals)
      throw usage_error("unexpected argument '" + positionals_[std::size_t(max_positionals)] + "'");
    if (has("--threads")) geomhair::set_thread_count(int(integer("--threads", 0, 1, 4096)));
    return true;
  }

  bool has(const std::string& name) const { return values_.count(name) != 0; }
  std::string get(const std::string& name, const std::string& fallback = {}) const {
    auto it = values_.find(name);
    return it == values_.end() ? fallback : it->second;
  }
  /// A required option's value.
  std::string require(const std::string& name) const {
    if (!has(name)) throw usage_error("option " + name + " is required");
    return get(name);
  }
  double number(const std::string& name, double fallback, double lo = -1e300, double hi = 1e300) const {
    if (!has(name)) return fallback;
    double value = 0;
    if (!geomhair::text_cursor::parse_number(get(name), value) || !(value == value))
      throw usage_error("option " + name + " needs a number, got '" + get(name) + "'");
    if (value < lo || value > hi)
      throw usage_error("option " + name + " must be in [" + fmt(lo) + ", " + fmt(hi) + "], got " + get(name));
    return value;
  }
  long long integer(const std::string& name, long long fallback, long long lo = -(1LL << 62),
                    long long hi = (1LL << 62)) const {
    if (!has(name)) return fallback;
    const std::string v = get(name);
    std::size_t used = 0;
    long long value = 0;
    try {
      value = std::stoll(v, &used);
    } catch (...) {
      used = 0;
    }
    if (used == 0 || used != v.size()) throw usage_error("option " + name + " needs an integer, got '" + v + "'");
    if (value < lo || value > hi)
      throw usage_error("option " + name + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v);
    return value;
  }
  /// One of the allowed words.
  std::string choice(const std::string& name, const std::vector<std::string>& allowed, const std::string& fallback) const {
    if (!has(name)) return fallback;
    const std::string v = get(name);
    for (const auto& a : allowed)
      if (a == v) return v;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : "|") + a;
    throw usage_error("option " + name + " must be one of " + list + ", got '" + v + "'");
  }

  const std::vector<std::string>& positionals() const { return positionals_; }
  const std::string& positional(std::size_t i) const {
    if (i >= positionals_.size()) throw usage_error("missing argument; usage: geomhair " + command_ + " " + usage_);
    return positionals_[i];
  }

  bool quiet() const { return has("--quiet"); }
  /// A progress display on stderr (silent with --quiet).
  geomhair::progress_bar& progress() {
    if (!bar_) bar_.emplace(stderr, quiet());
    return *bar_;
  }

  void set_usage(std::string usage, std::string summary) {
    usage_ = std::move(usage);
    summary_ = std::move(summary);
  }
  const std::string& name() const { return command_; }

  std::string help_text() const {
    std::string text = "usage: geomhair " + command_ + " " + usage_ + "\n";
    if (!summary_.empty()) text += "\n" + summary_ + "\n";
    text += "\noptions:\n";
    for (const auto& name : order_) {
      const spec& s = specs_.at(name);
      std::string left = "  " + (s.alias.empty() ? std::string() : s.alias + ", ") + name +
                         (s.takes_value ? " " + s.metavar : std::string());
      if (left.size() < 28) left.append(28 - left.size(), ' ');
      else left += "  ";
      text += left + s.help + "\n";
    }
    return text;
  }

 private:
  struct spec {
    std::string alias;
    bool takes_value = false;
    std::string metavar;
    std::string help;
  };
  void add(const std::string& name, const std::string& alias, bool takes_value, const std::string& metavar,
           const std::string& help) {
    if (!specs_.count(name)) order_.push_back(name);
    specs_[name] = spec{alias, takes_value, metavar, help};
    if (!alias.empty()) aliases_[alias] = name;
  }
  static bool looks_like_number(const std::string& t) {
    double v;
    return geomhair::text_cursor::parse_number(t, v);
  }
  static std::string fmt(double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", x);
    return b;
  }

  std::string command_;
  std::vector<std::string> tokens_;
  std::string usage_;
  std::string summary_;
  std::map<std::string, spec> specs_;
  std::map<std::string, std::string> aliases_;
  std::vector<std::string> order_;
  std::map<std::string, std::string> values_;
  std::vector<std::string> positionals_;
  std::optional<geomhair::progress_bar> bar_;
};

}  // namespace geomhair_cli
