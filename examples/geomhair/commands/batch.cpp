// geomhair batch: reconstruct a collection of scans (a folder or a CSV manifest), each in a
// child process (`geomhair reconstruct`, then `geomhair eval` when a ground truth is listed) so
// that a crash or an abort in one scan is contained and its peak memory is measured; `--jobs J`
// runs J of them at once. Deterministic shards (`--shard I/N`) let GNU parallel or a Slurm job
// array cover a set exactly once. Idempotent: a scan whose outputs are complete for the same input
// hash and settings is skipped; resumable: an interrupted scan continues from its checkpoint.
// geomhair batch-summary: rebuilds the summary from the scans' own records (batch_records.hpp).

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#if !defined(_WIN32)
#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#endif

#include <geomhair/core/error.hpp>
#include <geomhair/core/file_io.hpp>
#include <geomhair/core/json.hpp>
#include <geomhair/core/version.hpp>

#include "batch_records.hpp"
#include "cli.hpp"
#include "recon_options.hpp"

namespace {
namespace batch_impl {

namespace fs = std::filesystem;

struct scan_entry {
  std::string name;
  std::string scan, scalp, ground_truth;  // absolute paths ("" when not given)
  double scale = 1;
  bool has_scale = false;            // the manifest gives the scale
  std::vector<std::string> options;  // per-scan reconstruct options (tokens)
  std::string where;                 // "manifest:line" or the scan's path
};

// ---- inputs --------------------------------------------------------------------------------

std::string trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

// One CSV line's fields (RFC 4180 quotes: "a,b" and "" for a quote).
std::vector<std::string> csv_fields(const std::string& line, const std::string& where) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') field += '"', ++i;
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"' && trim(field).empty()) {
      quoted = was_quoted = true;
      field.clear();
    } else if (c == ',') {
      out.push_back(was_quoted ? field : trim(field));
      field.clear();
      was_quoted = false;
    } else {
      field += c;
    }
  }
  if (quoted) throw geomhair::error("unterminated quote", where);
  out.push_back(was_quoted ? field : trim(field));
  return out;
}

std::vector<std::string> split_words(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string w;
  while (in >> w) out.push_back(w);
  return out;
}

// A scan's folder name: the file name without its extension, other characters than letters,
// digits, '.', '-' and '_' replaced by '_'.
std::string folder_name(const std::string& raw) {
  std::string n = raw;
  for (char& c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_')) c = '_';
  if (n.empty() || n == "." || n == "..") n = "scan";
  return n;
}

std::string absolute_from(const fs::path& base, const std::string& p) {
  if (p.empty()) return {};
  const fs::path path(p);
  return (path.is_absolute() ? path : base / path).lexically_normal().string();
}

// Per-scan options are reconstruct's optimisation options, checked as reconstruct checks them.
void check_scan_options(const std::vector<std::string>& tokens, const std::string& where) {
  for (const auto& t : tokens)
    for (const char* refused :
         {"-o", "--output", "--resume", "--help", "--scalp", "--scale", "--threads", "--quiet", "--stop-after"})
      if (t == refused || t.rfind(std::string(refused) + "=", 0) == 0)
        throw geomhair::error(std::string("options: ") + refused + " cannot be set per scan", where);
  geomhair_cli::arguments a("reconstruct", tokens);
  recon_cli::declare_options(a);
  try {
    a.parse(0, 0);
    recon_cli::check_options(a);
  } catch (const geomhair_cli::usage_error& e) {
    throw geomhair::error(std::string("options: ") + e.what(), where);
  } catch (const geomhair::error& e) {
    throw geomhair::error("options: " + std::string(e.what()), where);
  }
}

// A manifest: CSV, one scan a line; columns scan, scalp, scale, options, ground_truth in that
// order, or named by a header line (`scan` required; also `name`). '#' lines and blank lines
// are skipped; relative paths are from the manifest's folder.
std::vector<scan_entry> read_manifest(const std::string& path) {
  {
    const std::string ext = geomhair_cli::lower_extension(path);
    const auto& meshes = geomhair_cli::mesh_extensions();
    if (std::find(meshes.begin(), meshes.end(), ext) != meshes.end())
      throw geomhair::error(
          "a scan, not a folder of scans or a CSV manifest (put it in a folder, or list it in a manifest)", path);
  }
  const std::string text = geomhair::read_file(path);
  if (text.find('\0') != std::string::npos) throw geomhair::error("a binary file, not a CSV manifest", path);
  const fs::path base = fs::absolute(fs::path(path)).parent_path();
  std::vector<std::string> columns{"scan", "scalp", "scale", "options", "ground_truth"};
  bool header_seen = false;
  std::vector<scan_entry> out;
  std::map<std::string, std::size_t> lines_of_name;
  std::istringstream in(text);
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string where = geomhair::error::at_line(path, number);
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::vector<std::string> f = csv_fields(line, where);
    if (!header_seen) {
      header_seen = true;
      if (std::find(f.begin(), f.end(), "scan") != f.end()) {
        for (const auto& c : f)
          if (c != "scan" && c != "name" && c != "scalp" && c != "scale" && c != "options" && c != "ground_truth")
            throw geomhair::error("unknown column '" + c + "' (known: name, scan, scalp, scale, options, ground_truth)",
                                  where);
        columns = f;
        continue;
      }
    }
    if (f.size() > columns.size())
      throw geomhair::error(
          std::to_string(f.size()) + " fields, at most " + std::to_string(columns.size()) + " expected", where);
    scan_entry e;
    e.where = where;
    std::string name;
    for (std::size_t k = 0; k < f.size(); ++k) {
      const std::string& c = columns[k];
      const std::string& v = f[k];
      if (c == "scan") e.scan = absolute_from(base, v);
      else if (c == "scalp") e.scalp = absolute_from(base, v);
      else if (c == "ground_truth") e.ground_truth = absolute_from(base, v);
      else if (c == "name") name = v;
      else if (c == "options") e.options = split_words(v);
      else if (c == "scale" && !v.empty()) {
        if (!geomhair::text_cursor::parse_number(v, e.scale) || !std::isfinite(e.scale) || e.scale <= 0)
          throw geomhair::error("scale must be a positive number, got '" + v + "'", where);
        e.has_scale = true;
      }
    }
    if (e.scan.empty()) throw geomhair::error("no scan on this line", where);
    e.name = folder_name(name.empty() ? fs::path(e.scan).stem().string() : name);
    auto [it, fresh] = lines_of_name.emplace(e.name, number);
    if (!fresh)
      throw geomhair::error("scan name '" + e.name + "' is already on line " + std::to_string(it->second) +
                                " (give a name column to tell them apart)",
                            where);
    check_scan_options(e.options, where);
    out.push_back(std::move(e));
  }
  if (out.empty()) throw geomhair::error("no scans listed", path);
  return out;
}

// A folder: every mesh file in it (.ply .obj .off), by name; a strand file with the same stem
// and the extension .hair beside it is its ground truth.
std::vector<scan_entry> read_folder(const std::string& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code e2;
    if (!it->is_regular_file(e2)) continue;
    const std::string ext = geomhair_cli::lower_extension(it->path().string());
    const auto& known = geomhair_cli::mesh_extensions();
    if (std::find(known.begin(), known.end(), ext) != known.end()) files.push_back(it->path());
  }
  if (ec) throw geomhair::error("cannot list the folder: " + ec.message(), folder);
  std::sort(files.begin(), files.end());
  std::vector<scan_entry> out;
  std::map<std::string, std::string> path_of_name;
  for (const auto& p : files) {
    scan_entry e;
    e.scan = fs::absolute(p).lexically_normal().string();
    e.where = e.scan;
    e.name = folder_name(p.stem().string());
    fs::path gt = p;
    gt.replace_extension(".hair");
    std::error_code e2;
    if (fs::is_regular_file(gt, e2)) e.ground_truth = fs::absolute(gt).lexically_normal().string();
    auto [it, fresh] = path_of_name.emplace(e.name, e.scan);
    if (!fresh)
      throw geomhair::error("two scans would share the folder '" + e.name + "': " + it->second + " and " + e.scan,
                            folder);
    out.push_back(std::move(e));
  }
  if (out.empty()) throw geomhair::error("no scans (.ply .obj .off) in this folder", folder);
  return out;
}

// ---- hashes and settings -------------------------------------------------------------------

std::uint64_t fnv1a(const char* data, std::size_t n, std::uint64_t h) {
  for (std::size_t i = 0; i < n; ++i) h = (h ^ std::uint8_t(data[i])) * 1099511628211ULL;
  return h;
}
constexpr std::uint64_t fnv_basis = 1469598103934665603ULL;

std::string hex(std::uint64_t h) {
  char b[24];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

// FNV-1a of a file's bytes, read in chunks (scans can be large).
std::string hash_file(const std::string& path) {
  (void)geomhair::check_readable_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw geomhair::error("cannot open the file", path);
  std::vector<char> buffer(1 << 20);
  std::uint64_t h = fnv_basis;
  while (in) {
    in.read(buffer.data(), std::streamsize(buffer.size()));
    h = fnv1a(buffer.data(), std::size_t(in.gcount()), h);
  }
  if (in.bad()) throw geomhair::error("cannot read the file", path);
  return hex(h);
}

std::string format_number(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::string host_name() {
  char b[256] = {0};
  if (::gethostname(b, sizeof b - 1) != 0) return "unknown";
  return b;
}

// ---- one scan ------------------------------------------------------------------------------

struct scan_plan {
  scan_entry entry;
  std::string folder;                // OUTDIR/<name>, absolute
  std::vector<std::string> options;  // batch-wide then per-scan reconstruct options (tokens)
  std::string settings;              // canonical settings text (the idempotency key with the input hash)
  std::string settings_hash, input_hash, gt_hash;
  bool previews = true;
  // What this run does: reconstruct (and then evaluate), evaluate only, or nothing.
  bool reconstruct = false, evaluate = false;
  std::vector<std::vector<std::string>> steps;
  std::size_t step = 0;
  geomhair::json previous;  // the record found at the start
  batch_records::scan_lock lock;
  std::chrono::steady_clock::time_point started;
  double peak_kb = 0;
  long log_offset = 0;  // where this attempt's lines start in batch.log
  std::string error;
  std::string status;
};

bool outputs_complete(const scan_plan& p) {
  std::error_code ec;
  std::vector<std::string> files{"strands.hair", "strands.usda", "strands.ply", "report.json"};
  if (p.previews) files.push_back("previews/front.png");
  for (const auto& f : files)
    if (!fs::is_regular_file(fs::path(p.folder) / f, ec) || fs::file_size(fs::path(p.folder) / f, ec) == 0)
      return false;
  return true;
}

// The canonical settings: options by name (a per-scan value overriding the batch-wide one),
// the scale and the geomhair version (the scalp's bytes are in the input hash; the thread count
// and --stop-after are not settings of the result).
std::string canonical_settings(const std::vector<std::string>& tokens, const geomhair_cli::arguments& probe,
                               double scale) {
  std::map<std::string, std::string> merged;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    std::string name = tokens[i], value = "1";
    const std::size_t eq = name.find('=');
    if (name.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else if (probe.takes_value(name) && i + 1 < tokens.size()) {
      value = tokens[++i];
    }
    merged[name] = value;
  }
  std::string s = std::string("geomhair ") + geomhair::version_string + "; scale " + format_number(scale);
  // How often checkpoints are written does not change the outputs.
  for (const auto& [k, v] : merged)
    if (k != "--checkpoint-every") s += "; " + k + " " + v;
  return s;
}

void write_status(scan_plan& p, const std::string& status, const geomhair::json& extra = geomhair::json::object()) {
  geomhair::json s = geomhair::json::object();
  s["scan"] = p.entry.name;
  s["status"] = status;
  s["input"] = p.entry.scan;
  s["scalp"] = p.entry.scalp;
  s["ground_truth"] = p.entry.ground_truth;
  s["input_hash"] = p.input_hash;
  s["settings_hash"] = p.settings_hash;
  s["settings"] = p.settings;
  s["ground_truth_hash"] = p.gt_hash;
  for (const auto& kv : extra.as_object()) s[kv.first] = kv.second;
  s["host"] = host_name();
  s["pid"] = long(::getpid());
  s["updated"] = utc_now();
  geomhair::write_file_atomically(p.folder + "/" + batch_records::status_file(), s.dump(2) + "\n");
}

// The last line of this attempt's log that says what went wrong.
std::string last_error_line(const scan_plan& p) {
  std::string text;
  try {
    text = geomhair::read_file(p.folder + "/" + batch_records::log_file());
  } catch (const geomhair::error&) {
    return {};
  }
  if (p.log_offset > 0 && std::size_t(p.log_offset) <= text.size()) text = text.substr(std::size_t(p.log_offset));
  std::istringstream in(text);
  std::string line, any, error;
  while (std::getline(in, line)) {
    line = trim(line);
    if (line.empty() || line.rfind("== ", 0) == 0) continue;
    any = line;
    if (line.find("error") != std::string::npos) error = line;
  }
  return error.empty() ? any : error;
}

#if !defined(_WIN32)
// Starts `argv` in `folder` with stdout and stderr appended to its batch.log; the child dies with
// this process (PR_SET_PDEATHSIG), so a killed batch leaves no reconstruction running.
pid_t spawn(const std::string& exe, const std::vector<std::string>& argv, const std::string& folder) {
  std::vector<char*> cargv;
  for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const std::string log = folder + "/" + batch_records::log_file();
  const pid_t parent = ::getpid();
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid < 0) throw geomhair::error(std::string("cannot start a process: ") + std::strerror(errno), "batch");
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    if (::chdir(folder.c_str()) != 0) ::_exit(127);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
    const int null = ::open("/dev/null", O_RDONLY);
    if (null >= 0) {
      ::dup2(null, 0);
      ::close(null);
    }
    ::execv(exe.c_str(), cargv.data());
    const char msg[] = "geomhair batch: error: cannot run the geomhair executable\n";
    if (::write(2, msg, sizeof msg - 1) < 0) {}
    ::_exit(127);
  }
  return pid;
}
#endif

std::string self_executable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw geomhair::error("cannot find the geomhair executable (/proc/self/exe): " + ec.message(), "batch");
  return p.string();
}

void append_log_header(scan_plan& p, const std::string& what) {
  const std::string log = p.folder + "/" + batch_records::log_file();
  std::error_code ec;
  p.log_offset = fs::exists(log, ec) ? long(fs::file_size(log, ec)) : 0;
  if (FILE* f = std::fopen(log.c_str(), "ab")) {
    std::fprintf(f, "== %s %s on %s (pid %ld)\n", utc_now().c_str(), what.c_str(), host_name().c_str(),
                 long(::getpid()));
    std::fclose(f);
  }
}

// Reads the F1 of every threshold from eval.json ("f1_3mm_30deg": ...).
geomhair::json f1_of(const std::string& eval_path) {
  const geomhair::json e = geomhair::json::parse_file(eval_path);
  geomhair::json f1 = geomhair::json::object();
  for (const auto& t : e.at("thresholds").as_array())
    f1[batch_records::f1_key(t.at("mm").as_number(), t.at("deg").as_number())] = t.at("f1").as_number();
  return f1;
}

// ---- the command ---------------------------------------------------------------------------

int run_batch(geomhair_cli::arguments& args) {
  args.value_option("--output", "OUTDIR",
                    "output folder: OUTDIR/<scan>/ per scan, summary.csv, summary.json, contact_sheet.png", "-o");
  args.value_option("--shard", "I/N", "only the scans whose index in the list is I modulo N (0 <= I < N; default 0/1)");
  args.value_option("--jobs", "J", "scans reconstructed at once, each in its own process (default 1)");
  args.value_option("--scalp", "MESH", "scalp mesh of every scan without one in the manifest");
  args.value_option("--scale", "S", "scale of every scan without one in the manifest (see reconstruct --scale)");
  const std::size_t own_options = args.declared_options().size();
  recon_cli::declare_options(args);
  if (!args.parse(1, 1)) return 0;
  const std::string inputs = args.positional(0);
  args.require("--output");
  int shard = 0, shards = 1;
  if (args.has("--shard")) {
    const std::string v = args.get("--shard");
    const std::size_t slash = v.find('/');
    try {
      std::size_t used_i = 0, used_n = 0;
      if (slash == std::string::npos) throw 0;
      shard = std::stoi(v.substr(0, slash), &used_i);
      shards = std::stoi(v.substr(slash + 1), &used_n);
      if (used_i != slash || used_n != v.size() - slash - 1) throw 0;
    } catch (...) {
      throw geomhair_cli::usage_error("option --shard needs I/N (e.g. 0/4), got '" + v + "'");
    }
    if (shards < 1 || shard < 0 || shard >= shards)
      throw geomhair_cli::usage_error("option --shard I/N needs 0 <= I < N, got '" + v + "'");
  }
  const int jobs = int(args.integer("--jobs", 1, 1, 1024));
  const double default_scale = args.number("--scale", 1.0, 1e-12, 1e12);
  // Threads per child: --threads, else the cores shared by the jobs.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const int threads =
      args.has("--threads") ? int(args.integer("--threads", 1, 1, 4096)) : std::max(1, int(cores) / jobs);
  // The batch-wide reconstruct options, checked as reconstruct checks them, passed on as given.
  (void)recon_cli::check_options(args);
  std::vector<std::string> batch_options;
  bool stop_after = false;
  {
    const auto& names = args.declared_options();
    for (std::size_t i = own_options; i < names.size(); ++i) {
      const std::string& n = names[i];
      if (!args.has(n) || n == "--resume") continue;
      if (n == "--stop-after") {
        stop_after = true;
        continue;
      }
      batch_options.push_back(n);
      if (args.takes_value(n)) batch_options.push_back(args.get(n));
    }
  }
  const std::string outdir_arg = args.output_folder("--output");
  // A probe that knows which reconstruct options take values (for the canonical settings).
  geomhair_cli::arguments probe("reconstruct", {});
  recon_cli::declare_options(probe);

  std::error_code ec;
  const std::vector<scan_entry> all = fs::is_directory(inputs, ec) ? read_folder(inputs) : read_manifest(inputs);
  const std::string default_scalp =
      args.has("--scalp") ? fs::absolute(args.get("--scalp")).lexically_normal().string() : std::string();
  fs::create_directories(outdir_arg, ec);
  if (ec) throw geomhair::error("cannot create the folder: " + ec.message(), outdir_arg);
  const std::string outdir = fs::absolute(outdir_arg).lexically_normal().string();

  // The plan: every scan, in list order (the same bytes from every shard).
  {
    geomhair::json plan = geomhair::json::object();
    geomhair::json names = geomhair::json::array();
    for (const auto& e : all) names.push_back(e.name);
    plan["scans"] = names;
    geomhair::write_file_atomically(outdir + "/batch.json", plan.dump(2) + "\n");
  }
  const std::string exe = self_executable();
  const bool quiet = args.quiet();

  std::vector<scan_plan> plans;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (int(i % std::size_t(shards)) == shard) {
      scan_plan p;
      p.entry = all[i];
      if (p.entry.scalp.empty()) p.entry.scalp = default_scalp;
      if (!p.entry.has_scale) p.entry.scale = default_scale;
      p.folder = outdir + "/" + p.entry.name;
      p.options = batch_options;
      p.options.insert(p.options.end(), p.entry.options.begin(), p.entry.options.end());
      p.previews = std::find(p.options.begin(), p.options.end(), "--no-previews") == p.options.end();
      p.settings = canonical_settings(p.options, probe, p.entry.scale);
      p.settings_hash = hex(fnv1a(p.settings.data(), p.settings.size(), fnv_basis));
      plans.push_back(std::move(p));
    }
  if (!quiet)
    std::printf("batch: %zu of %zu scans in shard %d/%d, %d at once, %d threads each\n", plans.size(), all.size(),
                shard, shards, jobs, threads);

  std::size_t finished = 0, failed = 0, skipped = 0, busy = 0, interrupted = 0;
  auto announce = [&](const scan_plan& p, const std::string& what) {
    if (quiet) return;
    std::printf("[%zu/%zu] %s: %s\n", finished, plans.size(), p.entry.name.c_str(), what.c_str());
    std::fflush(stdout);
  };

  // Decides what a scan needs; false when it needs nothing (or another process has it).
  auto prepare = [&](scan_plan& p) -> bool {
    fs::create_directories(p.folder, ec);
    if (!p.lock.try_lock(p.folder)) {
      ++finished;
      ++busy;
      announce(p, "another batch process is working on it: left alone");
      return false;
    }
    p.previous = batch_records::read_status(p.folder);
    try {
      p.input_hash = hash_file(p.entry.scan);
      if (!p.entry.scalp.empty()) p.input_hash += "+" + hash_file(p.entry.scalp);
      if (!p.entry.ground_truth.empty()) p.gt_hash = hash_file(p.entry.ground_truth);
    } catch (const geomhair::error& e) {
      p.error = e.what();
      write_status(p, "failed", geomhair::json::object({{"error", p.error}, {"stage", "input"}}));
      ++finished;
      ++failed;
      announce(p, "failed: " + p.error);
      return false;
    }
    const bool same = !p.previous.is_null() && batch_records::text_of(p.previous, "input_hash") == p.input_hash &&
                      batch_records::text_of(p.previous, "settings_hash") == p.settings_hash;
    const geomhair::json* rec = same ? p.previous.find("reconstructed") : nullptr;
    const bool reconstructed = rec && rec->is_bool() && rec->as_bool() && outputs_complete(p);
    std::error_code e2;
    const bool evaluated =
        p.entry.ground_truth.empty() ||
        (batch_records::text_of(p.previous, "ground_truth_hash") == p.gt_hash &&
         fs::is_regular_file(p.folder + "/eval.json", e2) && p.previous.find("f1") && p.previous.at("f1").is_object());
    if (reconstructed && evaluated && batch_records::text_of(p.previous, "status") == "done") {
      ++finished;
      ++skipped;
      announce(p, "done before (same input and settings): skipped");
      return false;
    }
    p.reconstruct = !reconstructed;
    p.evaluate = !p.entry.ground_truth.empty();
    if (p.reconstruct && !same) {
      // Another input or other settings: the old checkpoint would be refused, the old report is stale.
      for (const char* f : {"checkpoint.safetensors", "report.json", "eval.json"}) fs::remove(p.folder + "/" + f, e2);
    }
    if (p.reconstruct) {
      std::vector<std::string> r{exe, "reconstruct", p.entry.scan, "-o",
                                 ".", "--quiet",     "--threads",  std::to_string(threads)};
      if (!p.entry.scalp.empty()) r.insert(r.end(), {"--scalp", p.entry.scalp});
      if (p.entry.scale != 1) r.insert(r.end(), {"--scale", format_number(p.entry.scale)});
      r.insert(r.end(), p.options.begin(), p.options.end());
      r.push_back("--resume");
      if (stop_after) r.insert(r.end(), {"--stop-after", args.get("--stop-after")});
      p.steps.push_back(r);
    }
    if (p.evaluate) {
      std::string gt = p.entry.ground_truth;
      if (p.entry.scale != 1) {
        // The strands come out scaled: so must the truth.
        p.steps.push_back(
            {exe, "convert", gt, "ground_truth_scaled.hair", "--scale", format_number(p.entry.scale), "--quiet"});
        gt = "ground_truth_scaled.hair";
      }
      p.steps.push_back(
          {exe, "eval", "strands.hair", gt, "--json", "eval.json", "--quiet", "--threads", std::to_string(threads)});
    }
    return true;
  };

  // Writes a scan's final record after its last step (or its first failing one).
  auto conclude = [&](scan_plan& p, bool ok, const std::string& failure) {
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - p.started).count();
    double peak_mb = std::round(p.peak_kb / 1024.0 * 10) / 10;
    if (!p.reconstruct) {
      // Only re-evaluated: the reconstruction's time and memory still count.
      seconds += batch_records::number_of(p.previous, "seconds", 0);
      peak_mb = std::max(peak_mb, batch_records::number_of(p.previous, "peak_memory_mb", 0));
    }
    geomhair::json extra = geomhair::json::object();
    extra["seconds"] = seconds;
    extra["peak_memory_mb"] = peak_mb;
    extra["threads"] = threads;
    extra["finished"] = utc_now();
    extra["attempts"] = batch_records::number_of(p.previous, "attempts", 0) + 1;
    geomhair::json report;
    std::error_code e2;
    const std::string report_path = p.folder + "/report.json";
    const bool have_report = fs::is_regular_file(report_path, e2);
    if (have_report) {
      try {
        report = geomhair::json::parse_file(report_path);
        extra["strands"] = report.at("counts").at("output_strands").as_number();
        extra["warnings"] = report.at("warnings");
        extra["resumed_from_iteration"] = report.at("resumed_from_iteration");
      } catch (const geomhair::error&) {
        report = geomhair::json();
      }
    }
    const bool reconstructed = !report.is_null() && outputs_complete(p);
    extra["reconstructed"] = reconstructed;
    std::string status;
    if (ok && !reconstructed) {
      // reconstruct exited cleanly without outputs: stopped as asked (--stop-after).
      status = "interrupted";
      extra["error"] = "stopped before the end (the checkpoint is kept: run again to resume)";
      ++interrupted;
    } else if (ok) {
      status = "done";
      if (p.evaluate) {
        try {
          extra["f1"] = f1_of(p.folder + "/eval.json");
        } catch (const geomhair::error& e) {
          status = "failed";
          extra["error"] = std::string("eval: ") + e.what();
        }
      }
    } else {
      status = "failed";
      extra["error"] = failure;
      extra["stage"] = p.step < p.steps.size() ? p.steps[p.step][1] : std::string();
    }
    if (status == "failed") ++failed;
    ++finished;
    write_status(p, status, extra);
    char line[256];
    if (status == "done")
      std::snprintf(line, sizeof line, "done, %.0f strands, %.1f s, %.0f MB peak%s",
                    batch_records::number_of(extra, "strands", 0), seconds, peak_mb,
                    p.reconstruct ? "" : " (evaluated only)");
    announce(p, status == "done" ? std::string(line) : status + ": " + batch_records::text_of(extra, "error"));
    p.lock.release();
  };

#if defined(_WIN32)
  throw geomhair::error("batch needs a POSIX system", "batch");
#else
  std::map<pid_t, std::size_t> running;
  std::size_t next = 0;
  auto start_step = [&](std::size_t i) {
    scan_plan& p = plans[i];
    append_log_header(p, p.steps[p.step][1]);
    const pid_t pid = spawn(exe, p.steps[p.step], p.folder);
    running[pid] = i;
  };
  while (next < plans.size() || !running.empty()) {
    while (int(running.size()) < jobs && next < plans.size()) {
      scan_plan& p = plans[next];
      const std::size_t i = next++;
      if (!prepare(p)) continue;
      p.started = std::chrono::steady_clock::now();
      write_status(p, "running",
                   geomhair::json::object({{"reconstructed", !p.reconstruct},
                                           {"attempts", batch_records::number_of(p.previous, "attempts", 0)}}));
      start_step(i);
    }
    if (running.empty()) continue;
    int wstatus = 0;
    rusage usage{};
    const pid_t pid = ::wait4(-1, &wstatus, 0, &usage);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw geomhair::error(std::string("waiting for the scans' processes: ") + std::strerror(errno), "batch");
    }
    auto it = running.find(pid);
    if (it == running.end()) continue;
    const std::size_t i = it->second;
    running.erase(it);
    scan_plan& p = plans[i];
    p.peak_kb = std::max(p.peak_kb, double(usage.ru_maxrss));
    if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0) {
      // A stopped reconstruction (no report) ends the scan's steps here.
      std::error_code e2;
      const bool stopped = p.steps[p.step][1] == "reconstruct" && !fs::is_regular_file(p.folder + "/report.json", e2);
      if (!stopped && ++p.step < p.steps.size()) {
        start_step(i);
        continue;
      }
      conclude(p, true, {});
    } else {
      std::string why;
      if (WIFSIGNALED(wstatus)) {
        const int sig = WTERMSIG(wstatus);
        why = std::string(p.steps[p.step][1]) + " was killed by signal " + std::to_string(sig) + " (" + strsignal(sig) +
              ")";
        const std::string last = last_error_line(p);
        if (!last.empty()) why += "; last output: " + last;
      } else {
        why = last_error_line(p);
        if (why.empty()) why = p.steps[p.step][1] + " exited with status " + std::to_string(WEXITSTATUS(wstatus));
      }
      conclude(p, false, why);
    }
  }
#endif

  const geomhair::json summary = batch_records::write_summary(outdir);
  if (!quiet) {
    std::printf(
        "shard %d/%d: %zu done now, %zu done before, %zu failed, %zu interrupted, %zu left to another process\n", shard,
        shards, finished - skipped - failed - interrupted - busy, skipped, failed, interrupted, busy);
    std::printf("summary:  %s/summary.csv, summary.json (all scans: %.0f done, %.0f failed, %.0f pending)\n",
                outdir.c_str(), summary.at("totals").at("status").at("done").as_number(),
                summary.at("totals").at("status").at("failed").as_number(),
                summary.at("totals").at("status").at("pending").as_number());
    std::printf("pictures: %s/contact_sheet.png\n", outdir.c_str());
  }
  if (failed > 0) {
    std::fprintf(stderr, "geomhair batch: error: %zu of %zu scans failed (their errors are in %s/summary.csv)\n",
                 failed, plans.size(), outdir.c_str());
    return 1;
  }
  return 0;
}

int run_batch_summary(geomhair_cli::arguments& args) {
  if (!args.parse(1, 1)) return 0;
  const std::string outdir = args.positional(0);
  std::error_code ec;
  if (!fs::is_directory(outdir, ec)) throw geomhair::error("not a folder", outdir);
  const geomhair::json summary = batch_records::write_summary(outdir);
  const geomhair::json& t = summary.at("totals");
  if (!args.quiet()) {
    std::printf(
        "%.0f scans: %.0f done, %.0f failed, %.0f interrupted, %.0f running, %.0f pending; %.0f strands, %.1f s, peak "
        "%.0f MB\n",
        t.at("scans").as_number(), t.at("status").at("done").as_number(), t.at("status").at("failed").as_number(),
        t.at("status").at("interrupted").as_number(), t.at("status").at("running").as_number(),
        t.at("status").at("pending").as_number(), t.at("strands").as_number(), t.at("seconds").as_number(),
        t.at("peak_memory_mb_max").as_number());
    if (t.at("suggested_mem_mb").as_number() > 0)
      std::printf("memory:   sbatch --mem=%.0fM per task running one scan at a time (largest peak + 25%%)\n",
                  t.at("suggested_mem_mb").as_number());
    std::printf("summary:  %s/summary.csv, summary.json\npictures: %s/contact_sheet.png\n", outdir.c_str(),
                outdir.c_str());
  }
  return 0;
}

}  // namespace batch_impl

geomhair_cli::registrar reg_batch{
    {"batch",
     "INPUTS -o OUTDIR [--shard I/N] [--jobs J] [--threads T] [--scalp MESH] [--scale S] [reconstruct options]",
     "reconstruct many scans, one child process per scan, in deterministic shards (GNU parallel, Slurm)\n"
     "INPUTS: a folder (its .ply .obj .off files; <stem>.hair beside a scan is its ground truth: F1 in the summary) or "
     "a\n"
     "CSV manifest (columns scan, scalp, scale, options, ground_truth in that order, or named by a header line).\n"
     "Each scan goes to OUTDIR/<scan>/ (reconstruct's outputs); OUTDIR/summary.csv, summary.json and "
     "contact_sheet.png\n"
     "list every scan. A scan done before with the same input and settings is skipped, an interrupted one resumes "
     "from\n"
     "its checkpoint, a failing one does not stop the others (exit 1 at the end). --shard I/N takes every N-th scan\n"
     "from the I-th (0-based): N processes cover the list exactly once (docs/cluster.md). --threads is per scan\n"
     "(default: the cores shared by the --jobs).",
     batch_impl::run_batch}};

geomhair_cli::registrar reg_batch_summary{
    {"batch-summary", "OUTDIR",
     "rebuild OUTDIR/summary.csv, summary.json and contact_sheet.png from the scans' records (after shards finish)",
     batch_impl::run_batch_summary}};

}  // namespace
