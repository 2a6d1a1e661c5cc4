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

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#if !defined(_WIN32)
#include <unistd.h>
#endif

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

/// Extensions of the formats each kind of output is written in (lower case, without the dot).
inline const std::vector<std::string>& strand_extensions() {
  static const std::vector<std::string> e{"hair", "ply", "data", "bin", "obj", "npy", "usda", "usd"};
  return e;
}
inline const std::vector<std::string>& mesh_extensions() {
  static const std::vector<std::string> e{"ply", "obj", "off"};
  return e;
}

inline std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

/// Refuses (usage_error, exit 2) an output path before any work is done, so a bad path never
/// leaves a partial set of outputs behind: `label` (the option) names it; the path must not be
/// empty or a directory, its folder must exist and be writable, and its extension must be one
/// of `extensions` (empty: any). Stale temporaries of it from a killed run are removed.
inline void check_output_file(const std::string& label, const std::string& path,
                              const std::vector<std::string>& extensions = {}) {
  namespace fs = std::filesystem;
  if (path.empty()) throw usage_error(label + ": empty output path");
  if (!extensions.empty()) {
    const std::string ext = lower_extension(path);
    bool known = false;
    std::string list;
    for (const auto& e : extensions) {
      known = known || e == ext;
      list += (list.empty() ? "." : " .") + e;
    }
    if (!known)
      throw usage_error(label + " " + path + ": " +
                        (ext.empty() ? "no file extension" : "cannot write '." + ext + "' files") + " (expected " +
                        list + ")");
  }
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw usage_error(label + " " + path + ": is a directory, not a file");
  const fs::path parent = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec))
    throw usage_error(label + " " + path + ": the folder " + parent.string() + " does not exist");
#if !defined(_WIN32)
  if (::access(parent.c_str(), W_OK) != 0)
    throw usage_error(label + " " + path + ": the folder " + parent.string() + " is not writable");
  if (fs::exists(path, ec) && ::access(path.c_str(), W_OK) != 0)
    throw usage_error(label + " " + path + ": the file exists and is not writable");
#endif
  geomhair::remove_stale_temporaries(path);
}

/// Refuses an output folder before any work: it must be a writable folder, or not exist yet
/// with its nearest existing ancestor a writable folder (the command creates it then).
inline void check_output_folder(const std::string& label, const std::string& path) {
  namespace fs = std::filesystem;
  if (path.empty()) throw usage_error(label + ": empty output folder");
  std::error_code ec;
  fs::path folder = fs::absolute(fs::path(path), ec).lexically_normal();
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec))
    throw usage_error(label + " " + path + ": exists and is not a folder");
  while (!fs::exists(folder, ec) && folder.has_parent_path() && folder.parent_path() != folder)
    folder = folder.parent_path();
  if (!fs::is_directory(folder, ec))
    throw usage_error(label + " " + path + ": " + folder.string() + " is not a folder");
#if !defined(_WIN32)
  if (::access(folder.c_str(), W_OK) != 0)
    throw usage_error(label + " " + path + ": the folder " + folder.string() + " is not writable");
#endif
  // Leftovers of a run killed while writing its outputs here (and in previews/).
  geomhair::remove_stale_temporaries_in(path);
  geomhair::remove_stale_temporaries_in((fs::path(path) / "previews").string());
}

/// True when an error's location is a library function's name ("look_at", "nn::unet") rather
/// than a file, a line or an option: such messages get the user's file attached.
inline bool internal_location(const std::string& where) {
  if (where.empty()) return true;
  for (char c : where)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':')) return false;
  return true;
}

/// Runs `f`, naming `path` in any `geomhair::error` it throws that does not name a file already
/// (e.g. a degenerate mesh found while sampling it).
template <class F>
auto about_file(const std::string& path, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const geomhair::error& e) {
    if (!internal_location(e.where())) throw;
    throw geomhair::error(e.message(), path);
  }
}

/// Runs `f` and turns a `geomhair::error` it throws into a usage_error (exit 2) naming `option`:
/// for library parsers of option values (style names, axes, ...).
template <class F>
auto option_value(const std::string& option, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const geomhair::error& e) {
    throw usage_error("option " + option + ": " + e.message());
  }
}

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
            if (i + 1 >= tokens_.size())
              throw usage_error("option " + name + " needs a value (" + spec->second.metavar + ")");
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
      throw usage_error("option " + name + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                        "], got " + v);
    return value;
  }
  /// One of the allowed words.
  std::string choice(const std::string& name, const std::vector<std::string>& allowed,
                     const std::string& fallback) const {
    if (!has(name)) return fallback;
    const std::string v = get(name);
    for (const auto& a : allowed)
      if (a == v) return v;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : "|") + a;
    throw usage_error("option " + name + " must be one of " + list + ", got '" + v + "'");
  }

  /// The output file of `option` ("" when not given), checked by check_output_file before any
  /// work; two outputs naming the same file are refused too.
  std::string output_file(const std::string& option, const std::vector<std::string>& extensions = {}) {
    if (!has(option)) return {};
    const std::string path = get(option);
    check_output_file(option, path, extensions);
    note_output(option, path);
    return path;
  }
  /// The positional output `i`, checked like output_file.
  std::string output_positional(std::size_t i, const std::string& label,
                                const std::vector<std::string>& extensions = {}) {
    const std::string path = positional(i);
    check_output_file(label, path, extensions);
    note_output(label, path);
    return path;
  }
  /// The output folder of `option` ("" when not given), checked by check_output_folder.
  std::string output_folder(const std::string& option) {
    if (!has(option)) return {};
    const std::string path = get(option);
    check_output_folder(option, path);
    return path;
  }

  const std::vector<std::string>& positionals() const { return positionals_; }
  const std::string& positional(std::size_t i) const {
    if (i >= positionals_.size()) throw usage_error("missing argument; usage: geomhair " + command_ + " " + usage_);
    return positionals_[i];
  }

  /// The declared options' names, in declaration order (for commands that pass options on).
  const std::vector<std::string>& declared_options() const { return order_; }
  /// True when the declared option `name` takes a value.
  bool takes_value(const std::string& name) const {
    auto it = specs_.find(name);
    return it != specs_.end() && it->second.takes_value;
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
  std::map<std::string, std::string> outputs_;  // canonical path -> option

  void note_output(const std::string& label, const std::string& path) {
    std::error_code ec;
    std::filesystem::path canonical =
        std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec).lexically_normal(), ec);
    const std::string key = ec ? path : canonical.string();
    auto it = outputs_.find(key);
    if (it != outputs_.end() && it->second != label)
      throw usage_error(label + " and " + it->second + " name the same file " + path);
    outputs_[key] = label;
  }
};

}  // namespace geomhair_cli
