#pragma once
// The records of `geomhair batch` and what `geomhair batch-summary` rebuilds from them:
//   OUTDIR/batch.json                 the plan: every scan's name, in shard order (same bytes from every shard)
//   OUTDIR/<name>/batch_status.json   one scan's status (written atomically; the only record a scan needs)
//   OUTDIR/<name>/batch.lock          flock'ed while a batch process works on the scan
//   OUTDIR/<name>/batch.log           the children's stdout and stderr, one header line per attempt
//   OUTDIR/summary.csv, summary.json  one row per scan
//   OUTDIR/contact_sheet.png          the front preview of every scan, its name and a status bar
// Light (no reconstruction code): the summary is rebuilt without the pipeline.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#if !defined(_WIN32)
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#endif

#include <geomhair/core/error.hpp>
#include <geomhair/core/file_io.hpp>
#include <geomhair/core/json.hpp>
#include <geomhair/render/image.hpp>
#include <geomhair/render/png.hpp>

namespace batch_records {

inline const char* status_file() { return "batch_status.json"; }
inline const char* lock_file() { return "batch.lock"; }
inline const char* log_file() { return "batch.log"; }

/// The thresholds' F1 keys, e.g. "f1_3mm_30deg" for (3 mm, 30 degrees).
inline std::string f1_key(double mm, double degrees) {
  char b[64];
  std::snprintf(b, sizeof b, "f1_%gmm_%gdeg", mm, degrees);
  return b;
}
/// The F1 columns of summary.csv: the four thresholds of strand_metrics.
inline std::vector<std::string> f1_columns() { return {f1_key(2, 20), f1_key(3, 30), f1_key(4, 40), f1_key(4, 90)}; }

/// An exclusive, non-blocking lock on OUTDIR/<name>/batch.lock, held while a batch process works
/// on the scan (released when the process ends, however it ends).
class scan_lock {
 public:
  scan_lock() = default;
  scan_lock(const scan_lock&) = delete;
  scan_lock& operator=(const scan_lock&) = delete;
  scan_lock(scan_lock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  scan_lock& operator=(scan_lock&& o) noexcept {
    std::swap(fd_, o.fd_);
    return *this;
  }
  ~scan_lock() { release(); }
  /// True when the lock was taken (false: another process holds it, or the folder is not writable).
  bool try_lock(const std::string& folder) {
    release();
#if !defined(_WIN32)
    fd_ = ::open((folder + "/" + lock_file()).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) return false;
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      fd_ = -1;
      return false;
    }
    return true;
#else
    (void)folder;
    return true;
#endif
  }
  void release() {
#if !defined(_WIN32)
    if (fd_ >= 0) ::close(fd_);
#endif
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

/// The status of the scan in `folder` (null when it has none or it cannot be read).
inline geomhair::json read_status(const std::string& folder) {
  const std::string path = folder + "/" + status_file();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return {};
  try {
    geomhair::json j = geomhair::json::parse_file(path);
    if (j.is_object()) return j;
  } catch (const geomhair::error&) {}
  return {};
}

inline std::string text_of(const geomhair::json& j, const char* key) {
  const geomhair::json* v = j.is_object() ? j.find(key) : nullptr;
  return v && v->is_string() ? v->as_string() : std::string();
}
inline double number_of(const geomhair::json& j, const char* key, double fallback = NAN) {
  const geomhair::json* v = j.is_object() ? j.find(key) : nullptr;
  return v && v->is_number() ? v->as_number() : fallback;
}

/// One summary row: the status record, or "pending" when the scan has none yet; a "running"
/// record whose lock nobody holds any more (its process was killed) reads "interrupted".
inline geomhair::json summary_row(const std::string& outdir, const std::string& name) {
  const std::string folder = outdir + "/" + name;
  geomhair::json s = read_status(folder);
  geomhair::json row = geomhair::json::object();
  row["scan"] = name;
  if (s.is_null()) {
    row["status"] = "pending";
    row["warnings"] = geomhair::json::array();
    row["f1"] = geomhair::json();
    row["error"] = "";
    return row;
  }
  std::string status = text_of(s, "status");
  if (status == "running") {
    scan_lock probe;
    if (probe.try_lock(folder)) status = "interrupted";
  }
  row["status"] = status;
  for (const char* key : {"strands", "seconds", "peak_memory_mb"})
    if (const geomhair::json* v = s.find(key)) row[key] = *v;
  row["warnings"] = s.find("warnings") ? s.at("warnings") : geomhair::json::array();
  row["f1"] = s.find("f1") ? s.at("f1") : geomhair::json();
  row["error"] = text_of(s, "error");
  for (const char* key : {"input", "host", "threads", "resumed_from_iteration", "finished"})
    if (const geomhair::json* v = s.find(key)) row[key] = *v;
  return row;
}

/// The scans of OUTDIR: the plan's names (batch.json) first, then any other folder with a
/// status record, by name.
inline std::vector<std::string> scan_names(const std::string& outdir) {
  namespace fs = std::filesystem;
  std::vector<std::string> names;
  std::error_code ec;
  if (fs::is_regular_file(outdir + "/batch.json", ec)) {
    const geomhair::json plan = geomhair::json::parse_file(outdir + "/batch.json");
    if (!plan.is_object() || !plan.find("scans") || !plan.at("scans").is_array())
      throw geomhair::error("not a batch plan (no \"scans\" list)", outdir + "/batch.json");
    for (const auto& n : plan.at("scans").as_array()) {
      if (!n.is_string()) throw geomhair::error("a scan name that is not a string", outdir + "/batch.json");
      names.push_back(n.as_string());
    }
  }
  std::vector<std::string> others;
  fs::directory_iterator it(outdir, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    std::error_code e2;
    if (!it->is_directory(e2)) continue;
    const std::string name = it->path().filename().string();
    if (!fs::is_regular_file(it->path() / status_file(), e2)) continue;
    if (std::find(names.begin(), names.end(), name) == names.end()) others.push_back(name);
  }
  std::sort(others.begin(), others.end());
  names.insert(names.end(), others.begin(), others.end());
  return names;
}

inline std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

inline std::string csv_number(const geomhair::json& row, const char* key, const char* format) {
  const double x = number_of(row, key);
  if (!std::isfinite(x)) return {};
  char b[64];
  std::snprintf(b, sizeof b, format, x);
  return b;
}

// ---- contact sheet ----------------------------------------------------------------------

// A 5x7 bitmap font (rows top to bottom, bit 4 = leftmost column) for names: digits,
// letters (lower case drawn as upper case), '-', '_', '.'; anything else is drawn as '?'.
inline const std::uint8_t* glyph(char c) {
  static const std::uint8_t digits[10][7] = {
      {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},
      {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},
      {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},
      {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},
      {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}};
  static const std::uint8_t letters[26][7] = {
      {0x0E, 0x11, 0x11, 0x11, 0x1F, 0x11, 0x11}, {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E},
      {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}, {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C},
      {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}, {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10},
      {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}, {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},
      {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}, {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},
      {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}, {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F},
      {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}, {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11},
      {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10},
      {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}, {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11},
      {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}, {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},
      {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04},
      {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}, {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11},
      {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}};
  static const std::uint8_t dash[7] = {0, 0, 0, 0x1F, 0, 0, 0}, underscore[7] = {0, 0, 0, 0, 0, 0, 0x1F},
                            dot[7] = {0, 0, 0, 0, 0, 0x0C, 0x0C},
                            unknown[7] = {0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04};
  if (c >= '0' && c <= '9') return digits[c - '0'];
  if (c >= 'a' && c <= 'z') return letters[c - 'a'];
  if (c >= 'A' && c <= 'Z') return letters[c - 'A'];
  if (c == '-') return dash;
  if (c == '_') return underscore;
  if (c == '.') return dot;
  return unknown;
}

struct rgb {
  std::uint8_t r, g, b;
};

inline void fill_rect(geomhair::byte_image& img, int x0, int y0, int w, int h, rgb c) {
  for (int y = std::max(0, y0); y < std::min(img.height, y0 + h); ++y)
    for (int x = std::max(0, x0); x < std::min(img.width, x0 + w); ++x) {
      img(x, y, 0) = c.r;
      img(x, y, 1) = c.g;
      img(x, y, 2) = c.b;
    }
}

/// Draws `text` at (x, y) (top left), at most `max_width` pixels wide (6 per character).
inline void draw_text(geomhair::byte_image& img, int x, int y, const std::string& text, int max_width, rgb c) {
  const std::size_t fit = std::size_t(std::max(0, max_width / 6));
  std::string shown = text.size() <= fit ? text : text.substr(0, fit > 2 ? fit - 2 : 0) + "..";
  for (std::size_t i = 0; i < shown.size(); ++i) {
    const std::uint8_t* g = glyph(shown[i]);
    for (int row = 0; row < 7; ++row)
      for (int col = 0; col < 5; ++col)
        if (g[row] & (0x10 >> col)) fill_rect(img, x + int(i) * 6 + col, y + row, 1, 1, c);
  }
}

/// The colour of a status bar: green done, red failed, amber interrupted or running, grey pending.
inline rgb status_colour(const std::string& status) {
  if (status == "done") return {40, 170, 70};
  if (status == "failed") return {210, 40, 40};
  if (status == "interrupted" || status == "running") return {230, 160, 20};
  return {110, 110, 110};
}

constexpr int tile_side = 160, tile_gap = 6, label_height = 12, bar_height = 5;

/// `src` (any channels; alpha composited over `background`) box-filtered into a side x side
/// square at (x0, y0) of `dst`, keeping its aspect ratio.
inline void draw_scaled(geomhair::byte_image& dst, const geomhair::byte_image& src, int x0, int y0, int side,
                        rgb background) {
  if (src.empty()) return;
  const double s = double(std::max(src.width, src.height)) / side;
  const int w = std::max(1, int(src.width / s)), h = std::max(1, int(src.height / s));
  const int ox = x0 + (side - w) / 2, oy = y0 + (side - h) / 2;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int sx0 = int(x * s), sx1 = std::max(sx0 + 1, std::min(src.width, int((x + 1) * s)));
      const int sy0 = int(y * s), sy1 = std::max(sy0 + 1, std::min(src.height, int((y + 1) * s)));
      double acc[3] = {0, 0, 0};
      int n = 0;
      for (int v = sy0; v < sy1 && v < src.height; ++v)
        for (int u = sx0; u < sx1 && u < src.width; ++u, ++n) {
          const int ch = src.channels;
          const double a = (ch == 2 || ch == 4) ? src(u, v, ch - 1) / 255.0 : 1.0;
          const std::uint8_t bg[3] = {background.r, background.g, background.b};
          for (int k = 0; k < 3; ++k) {
            const double value = ch >= 3 ? src(u, v, k) : src(u, v, 0);
            acc[k] += a * value + (1 - a) * bg[k];
          }
        }
      if (n == 0) continue;
      for (int k = 0; k < 3; ++k) dst(ox + x, oy + y, k) = std::uint8_t(std::lround(acc[k] / n));
    }
}

/// The contact sheet of `rows` (summary rows): one tile per scan, in order, with the scan's
/// front preview (OUTDIR/<name>/previews/front.png when the scan is done), its name and a bar
/// in its status colour.
inline geomhair::byte_image contact_sheet(const std::string& outdir, const geomhair::json& rows) {
  const int n = int(rows.size());
  const int columns = std::max(1, std::min(n, int(std::ceil(std::sqrt(double(std::max(1, n)) * 1.5)))));
  const int lines = std::max(1, (n + columns - 1) / columns);
  const int cell_w = tile_side, cell_h = tile_side + bar_height + label_height;
  geomhair::byte_image img(tile_gap + columns * (cell_w + tile_gap), tile_gap + lines * (cell_h + tile_gap), 3, 24);
  const rgb tile_bg{48, 48, 48};
  for (int i = 0; i < n; ++i) {
    const geomhair::json& row = rows[std::size_t(i)];
    const std::string name = text_of(row, "scan"), status = text_of(row, "status");
    const int x = tile_gap + (i % columns) * (cell_w + tile_gap), y = tile_gap + (i / columns) * (cell_h + tile_gap);
    fill_rect(img, x, y, cell_w, tile_side, tile_bg);
    const std::string preview = outdir + "/" + name + "/previews/front.png";
    std::error_code ec;
    if (status == "done" && std::filesystem::is_regular_file(preview, ec)) {
      try {
        draw_scaled(img, geomhair::read_image(preview), x, y, tile_side, tile_bg);
      } catch (const geomhair::error&) {
        // An unreadable preview leaves the tile empty: the sheet is a summary, not a check.
      }
    }
    fill_rect(img, x, y + tile_side, cell_w, bar_height, status_colour(status));
    draw_text(img, x + 2, y + tile_side + bar_height + 3, name, cell_w - 4, {230, 230, 230});
  }
  return img;
}

/// Writes summary.csv, summary.json and contact_sheet.png of OUTDIR from its records; returns
/// the summary (its "scans" rows and "totals").
inline geomhair::json write_summary(const std::string& outdir) {
  geomhair::json rows = geomhair::json::array();
  for (const auto& name : scan_names(outdir)) rows.push_back(summary_row(outdir, name));
  const std::vector<std::string> f1s = f1_columns();
  std::string csv = "scan,status,strands,seconds,peak_memory_mb,warnings";
  for (const auto& k : f1s) csv += "," + k;
  csv += ",error\n";
  double seconds = 0, peak = 0, strands = 0;
  geomhair::json counts = geomhair::json::object();
  for (const char* s : {"done", "failed", "interrupted", "running", "pending"}) counts[s] = 0;
  for (const auto& row : rows.as_array()) {
    std::string warnings;
    for (const auto& w : row.at("warnings").as_array())
      if (w.is_string()) warnings += (warnings.empty() ? "" : " | ") + w.as_string();
    csv += csv_field(text_of(row, "scan")) + "," + text_of(row, "status") + "," + csv_number(row, "strands", "%.0f") +
           "," + csv_number(row, "seconds", "%.2f") + "," + csv_number(row, "peak_memory_mb", "%.1f") + "," +
           csv_field(warnings);
    const geomhair::json* f1 = row.find("f1");
    for (const auto& k : f1s) csv += "," + (f1 && f1->is_object() ? csv_number(*f1, k.c_str(), "%.4f") : std::string());
    csv += "," + csv_field(text_of(row, "error")) + "\n";
    const std::string status = text_of(row, "status");
    counts[status] = number_of(counts, status.c_str(), 0) + 1;
    if (std::isfinite(number_of(row, "seconds"))) seconds += number_of(row, "seconds");
    if (std::isfinite(number_of(row, "strands"))) strands += number_of(row, "strands");
    if (std::isfinite(number_of(row, "peak_memory_mb"))) peak = std::max(peak, number_of(row, "peak_memory_mb"));
  }
  geomhair::json totals = geomhair::json::object();
  totals["scans"] = rows.size();
  totals["status"] = counts;
  totals["strands"] = strands;
  totals["seconds"] = seconds;
  totals["peak_memory_mb_max"] = peak;
  // A Slurm memory request for one scan at a time: the largest peak + 25%, rounded up to 100 MB.
  totals["suggested_mem_mb"] = peak > 0 ? std::ceil(peak * 1.25 / 100) * 100 : 0.0;
  geomhair::json summary = geomhair::json::object();
  summary["scans"] = rows;
  summary["totals"] = totals;
  geomhair::write_file_atomically(outdir + "/summary.csv", csv);
  geomhair::write_file_atomically(outdir + "/summary.json", summary.dump(2) + "\n");
  geomhair::write_png(outdir + "/contact_sheet.png", contact_sheet(outdir, rows));
  return summary;
}

}  // namespace batch_records
