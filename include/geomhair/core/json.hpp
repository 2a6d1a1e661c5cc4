#pragma once
/// \file json.hpp
/// A small JSON value with a writer and a strict parser, for reports, summaries and settings.
///
/// Objects keep their keys in insertion order, so written files are deterministic and read
/// in the order a program produced them. Numbers are doubles; integers up to 2^53 round-trip
/// exactly and are written without a fraction. Non-finite numbers are written as null.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "error.hpp"
#include "file_io.hpp"

namespace geomhair {

class json {
 public:
  enum class kind { null, boolean, number, string, array, object };
  using array_type = std::vector<json>;
  using object_type = std::vector<std::pair<std::string, json>>;

  json() = default;
  json(std::nullptr_t) {}
  json(bool b) : kind_(kind::boolean), boolean_(b) {}
  json(double x) : kind_(kind::number), number_(x) {}
  json(float x) : json(double(x)) {}
  json(int x) : json(double(x)) {}
  json(long x) : json(double(x)) {}
  json(long long x) : json(double(x)) {}
  json(unsigned x) : json(double(x)) {}
  json(unsigned long x) : json(double(x)) {}
  json(unsigned long long x) : json(double(x)) {}
  json(const char* s) : kind_(kind::string), string_(s) {}
  json(std::string s) : kind_(kind::string), string_(std::move(s)) {}
  json(std::string_view s) : kind_(kind::string), string_(s) {}

  static json array(array_type items = {}) {
    json j;
    j.kind_ = kind::array;
    j.array_ = std::move(items);
    return j;
  }
  static json object(object_type members = {}) {
    json j;
    j.kind_ = kind::object;
    j.object_ = std::move(members);
    return j;
  }

  kind type() const { return kind_; }
  bool is_null() const { return kind_ == kind::null; }
  bool is_bool() const { return kind_ == kind::boolean; }
  bool is_number() const { return kind_ == kind::number; }
  bool is_string() const { return kind_ == kind::string; }
  bool is_array() const { return kind_ == kind::array; }
  bool is_object() const { return kind_ == kind::object; }

  bool as_bool() const {
    expect(kind::boolean, "a boolean");
    return boolean_;
  }
  double as_number() const {
    expect(kind::number, "a number");
    return number_;
  }
  const std::string& as_string() const {
    expect(kind::string, "a string");
    return string_;
  }
  const array_type& as_array() const {
    expect(kind::array, "an array");
    return array_;
  }
  array_type& as_array() {
    expect(kind::array, "an array");
    return array_;
  }
  const object_type& as_object() const {
    expect(kind::object, "an object");
    return object_;
  }

  /// Appends to an array (a null value becomes an empty array first).
  json& push_back(json value) {
    if (kind_ == kind::null) *this = array();
    expect(kind::array, "an array");
    array_.push_back(std::move(value));
    return array_.back();
  }
  std::size_t size() const {
    if (kind_ == kind::array) return array_.size();
    if (kind_ == kind::object) return object_.size();
    return 0;
  }
  const json& operator[](std::size_t i) const {
    expect(kind::array, "an array");
    if (i >= array_.size()) throw error("JSON array index " + std::to_string(i) + " out of range");
    return array_[i];
  }

  /// Member access; inserts a null member when missing (a null value becomes an object first).
  json& operator[](std::string_view key) {
    if (kind_ == kind::null) *this = object();
    expect(kind::object, "an object");
    for (auto& member : object_)
      if (member.first == key) return member.second;
    object_.emplace_back(std::string(key), json());
    return object_.back().second;
  }
  /// The member, or throws naming the key.
  const json& at(std::string_view key) const {
    const json* found = find(key);
    if (!found) throw error("JSON object has no member '" + std::string(key) + "'");
    return *found;
  }
  /// The member or nullptr.
  const json* find(std::string_view key) const {
    if (kind_ != kind::object) return nullptr;
    for (const auto& member : object_)
      if (member.first == key) return &member.second;
    return nullptr;
  }
  bool contains(std::string_view key) const { return find(key) != nullptr; }

  /// Text of the value; `indent` < 0 writes one line.
  std::string dump(int indent = 2) const {
    std::string out;
    write(out, indent, 0);
    if (indent >= 0) out += '\n';
    return out;
  }

  /// Parses JSON text; `source` names it in errors.
  static json parse(std::string_view text, const std::string& source = "JSON text") {
    parser p{text, source, 0};
    p.space();
    json value = p.value(0);
    p.space();
    if (p.pos != text.size()) p.fail("unexpected text after the value");
    return value;
  }
  static json parse_file(const std::string& path) { return parse(read_file(path), path); }
  void save(const std::string& path, int indent = 2) const { write_file_atomically(path, dump(indent)); }

  /// Appends `s` as a JSON string literal (quoted and escaped).
  static void append_string(std::string& out, std::string_view s) { write_string(out, s); }
  /// Appends `x` as dump() writes a number: integers without a fraction, others in the shortest
  /// text that reads back exactly, non-finite values as null.
  static void append_value(std::string& out, double x) {
    if (!std::isfinite(x)) out += "null";
    else if (x == std::floor(x) && std::fabs(x) < 9007199254740992.0) append_number(out, static_cast<long long>(x));
    else append_number(out, x);
  }

 private:
  void expect(kind k, const char* what) const {
    if (kind_ != k) throw error(std::string("JSON value is not ") + what);
  }

  static void write_string(std::string& out, std::string_view s) {
    out += '"';
    for (const char ch : s) {
      const auto c = static_cast<unsigned char>(ch);
      switch (c) {
        case '"':
          out += "\\\"";
          break;
        case '\\':
          out += "\\\\";
          break;
        case '\n':
          out += "\\n";
          break;
        case '\r':
          out += "\\r";
          break;
        case '\t':
          out += "\\t";
          break;
        case '\b':
          out += "\\b";
          break;
        case '\f':
          out += "\\f";
          break;
        default:
          if (c < 0x20) {
            char buffer[8];
            std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
            out += buffer;
          } else {
            out += ch;
          }
      }
    }
    out += '"';
  }

  void write(std::string& out, int indent, int depth) const {
    const auto newline = [&](int d) {
      if (indent < 0) return;
      out += '\n';
      out.append(static_cast<std::size_t>(indent * d), ' ');
    };
    switch (kind_) {
      case kind::null:
        out += "null";
        break;
      case kind::boolean:
        out += boolean_ ? "true" : "false";
        break;
      case kind::number:
        append_value(out, number_);
        break;
      case kind::string:
        write_string(out, string_);
        break;
      case kind::array: {
        if (array_.empty()) {
          out += "[]";
          break;
        }
        // Arrays of plain numbers stay on one line: loss curves and matrices remain readable.
        bool flat = true;
        for (const auto& item : array_) flat = flat && (item.is_number() || item.is_null() || item.is_bool());
        out += '[';
        for (std::size_t i = 0; i < array_.size(); ++i) {
          if (i) out += flat || indent < 0 ? (indent < 0 ? "," : ", ") : ",";
          if (!flat) newline(depth + 1);
          array_[i].write(out, indent, depth + 1);
        }
        if (!flat) newline(depth);
        out += ']';
        break;
      }
      case kind::object: {
        if (object_.empty()) {
          out += "{}";
          break;
        }
        out += '{';
        for (std::size_t i = 0; i < object_.size(); ++i) {
          if (i) out += ',';
          newline(depth + 1);
          write_string(out, object_[i].first);
          out += indent < 0 ? ":" : ": ";
          object_[i].second.write(out, indent, depth + 1);
        }
        newline(depth);
        out += '}';
        break;
      }
    }
  }

  struct parser {
    std::string_view text;
    const std::string& source;
    std::size_t pos;

    [[noreturn]] void fail(const std::string& message) const {
      std::size_t line = 1;
      for (std::size_t i = 0; i < pos && i < text.size(); ++i) line += text[i] == '\n';
      throw error(message, error::at_line(source, line));
    }
    void space() {
      while (pos < text.size() && (text[pos] == ' ' || text[pos] == '\t' || text[pos] == '\n' || text[pos] == '\r'))
        ++pos;
    }
    bool literal(std::string_view word) {
      if (text.substr(pos, word.size()) == word) {
        pos += word.size();
        return true;
      }
      return false;
    }
    json value(int depth) {
      if (std::uint64_t(depth) > limits::max_nesting_depth())
        fail("JSON nesting is deeper than the limit of " + std::to_string(limits::max_nesting_depth()) +
             " levels (set GEOMHAIR_MAX_NESTING_DEPTH to raise it)");
      if (pos >= text.size()) fail("unexpected end of JSON");
      const char c = text[pos];
      if (c == '{') return object_value(depth);
      if (c == '[') return array_value(depth);
      if (c == '"') return json(string_value());
      if (literal("true")) return json(true);
      if (literal("false")) return json(false);
      if (literal("null")) return json();
      return json(number_value());
    }
    json object_value(int depth) {
      json result = json::object();
      ++pos;
      space();
      if (pos < text.size() && text[pos] == '}') {
        ++pos;
        return result;
      }
      for (;;) {
        space();
        if (pos >= text.size() || text[pos] != '"') fail("expected a string key");
        std::string key = string_value();
        space();
        if (pos >= text.size() || text[pos] != ':') fail("expected ':'");
        ++pos;
        space();
        result.object_.emplace_back(std::move(key), value(depth + 1));
        space();
        if (pos < text.size() && text[pos] == ',') {
          ++pos;
          continue;
        }
        if (pos < text.size() && text[pos] == '}') {
          ++pos;
          return result;
        }
        fail("expected ',' or '}'");
      }
    }
    json array_value(int depth) {
      json result = json::array();
      ++pos;
      space();
      if (pos < text.size() && text[pos] == ']') {
        ++pos;
        return result;
      }
      for (;;) {
        space();
        result.array_.push_back(value(depth + 1));
        space();
        if (pos < text.size() && text[pos] == ',') {
          ++pos;
          continue;
        }
        if (pos < text.size() && text[pos] == ']') {
          ++pos;
          return result;
        }
        fail("expected ',' or ']'");
      }
    }
    static void append_utf8(std::string& out, std::uint32_t cp) {
      if (cp < 0x80) {
        out += char(cp);
      } else if (cp < 0x800) {
        out += char(0xC0 | (cp >> 6));
        out += char(0x80 | (cp & 0x3F));
      } else if (cp < 0x10000) {
        out += char(0xE0 | (cp >> 12));
        out += char(0x80 | ((cp >> 6) & 0x3F));
        out += char(0x80 | (cp & 0x3F));
      } else {
        out += char(0xF0 | (cp >> 18));
        out += char(0x80 | ((cp >> 12) & 0x3F));
        out += char(0x80 | ((cp >> 6) & 0x3F));
        out += char(0x80 | (cp & 0x3F));
      }
    }
    std::uint32_t hex4() {
      if (pos + 4 > text.size()) fail("truncated \\u escape");
      std::uint32_t v = 0;
      for (int i = 0; i < 4; ++i) {
        const char h = text[pos++];
        v <<= 4;
        if (h >= '0' && h <= '9') v |= std::uint32_t(h - '0');
        else if (h >= 'a' && h <= 'f') v |= std::uint32_t(h - 'a' + 10);
        else if (h >= 'A' && h <= 'F') v |= std::uint32_t(h - 'A' + 10);
        else fail("bad \\u escape");
      }
      return v;
    }
    std::string string_value() {
      std::string out;
      ++pos;
      for (;;) {
        if (pos >= text.size()) fail("unterminated string");
        const char c = text[pos++];
        if (c == '"') return out;
        if (static_cast<unsigned char>(c) < 0x20) fail("control character in string");
        if (c != '\\') {
          out += c;
          continue;
        }
        if (pos >= text.size()) fail("unterminated escape");
        const char e = text[pos++];
        switch (e) {
          case '"':
            out += '"';
            break;
          case '\\':
            out += '\\';
            break;
          case '/':
            out += '/';
            break;
          case 'b':
            out += '\b';
            break;
          case 'f':
            out += '\f';
            break;
          case 'n':
            out += '\n';
            break;
          case 'r':
            out += '\r';
            break;
          case 't':
            out += '\t';
            break;
          case 'u': {
            std::uint32_t cp = hex4();
            if (cp >= 0xD800 && cp < 0xDC00 && pos + 1 < text.size() && text[pos] == '\\' && text[pos + 1] == 'u') {
              pos += 2;
              const std::uint32_t low = hex4();
              if (low < 0xDC00 || low >= 0xE000) fail("bad surrogate pair");
              cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
            }
            append_utf8(out, cp);
            break;
          }
          default:
            fail("bad escape in string");
        }
      }
    }
    double number_value() {
      const std::size_t start = pos;
      if (pos < text.size() && text[pos] == '-') ++pos;
      while (pos < text.size() && ((text[pos] >= '0' && text[pos] <= '9') || text[pos] == '.' || text[pos] == 'e' ||
                                   text[pos] == 'E' || text[pos] == '+' || text[pos] == '-'))
        ++pos;
      double value = 0;
      if (start == pos || !text_cursor::parse_number(text.substr(start, pos - start), value)) {
        pos = start;
        fail("invalid JSON value");
      }
      return value;
    }
  };

  kind kind_ = kind::null;
  bool boolean_ = false;
  double number_ = 0;
  std::string string_;
  array_type array_;
  object_type object_;
};

/// Writes JSON text straight into a string, in exactly the layout of `json::dump(indent)`, without
/// building a tree: for large outputs (a skeleton's pixel lists) where the tree costs more than the
/// work. Calls must nest properly (`key` only inside objects, each followed by one value).
/// \code
///   std::string text;
///   json_writer w(text, 2);
///   w.begin_object();
///   w.key("width"); w.value(640);
///   w.key("pixels"); w.begin_array(); w.flat_array({3, 4}); w.end_array();
///   w.end_object();                      // text == json{...}.dump(2)
/// \endcode
class json_writer {
 public:
  json_writer(std::string& out, int indent = 2) : out_(out), indent_(indent) {}
  ~json_writer() {
    if (stack_.empty() && indent_ >= 0 && started_) out_ += '\n';
  }
  json_writer(const json_writer&) = delete;
  json_writer& operator=(const json_writer&) = delete;

  void begin_object() { open('{'); }
  void end_object() { close('}'); }
  void begin_array() { open('['); }
  void end_array() { close(']'); }
  void key(std::string_view k) {
    item();
    json::append_string(out_, k);
    out_ += indent_ < 0 ? ":" : ": ";
    after_key_ = true;
  }
  template <class T, std::enable_if_t<std::is_arithmetic_v<T>, int> = 0>
  void value(T x) {
    item();
    if constexpr (std::is_same_v<T, bool>) out_ += x ? "true" : "false";
    else if constexpr (std::is_integral_v<T>) append_number(out_, static_cast<long long>(x));
    else json::append_value(out_, double(x));
  }
  void value(std::string_view s) {
    item();
    json::append_string(out_, s);
  }
  void value(const char* s) { value(std::string_view(s)); }
  /// A JSON value built as a tree (small parts of a large document).
  void value(const json& j) {
    item();
    std::string text = j.dump(indent_);
    if (indent_ >= 0) {
      text.pop_back();  // dump's final newline
      // re-indent the nested lines to this depth
      std::string shifted;
      shifted.reserve(text.size());
      for (char c : text) {
        shifted += c;
        if (c == '\n') shifted.append(std::size_t(indent_) * stack_.size(), ' ');
      }
      text.swap(shifted);
    }
    out_ += text;
  }
  /// An array of numbers, on one line as dump() writes them.
  template <class Range>
  void flat_array(const Range& numbers) {
    item();
    out_ += '[';
    bool first = true;
    for (const auto& x : numbers) {
      if (!first) out_ += indent_ < 0 ? "," : ", ";
      first = false;
      json::append_value(out_, double(x));
    }
    out_ += ']';
  }
  void flat_array(std::initializer_list<double> numbers) { flat_array<std::initializer_list<double>>(numbers); }

 private:
  void newline(std::size_t depth) {
    if (indent_ < 0) return;
    out_ += '\n';
    out_.append(std::size_t(indent_) * depth, ' ');
  }
  void item() {
    started_ = true;
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (stack_.empty()) return;
    if (stack_.back()++) out_ += ',';
    newline(stack_.size());
  }
  void open(char c) {
    item();
    out_ += c;
    stack_.push_back(0);
  }
  void close(char c) {
    if (stack_.empty()) throw error("json_writer: close without open");
    const bool had_items = stack_.back() > 0;
    stack_.pop_back();
    if (had_items) newline(stack_.size());
    out_ += c;
  }

  std::string& out_;
  int indent_;
  std::vector<std::size_t> stack_;
  bool after_key_ = false, started_ = false;
};

}  // namespace geomhair
