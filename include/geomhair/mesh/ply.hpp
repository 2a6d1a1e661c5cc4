#pragma once
/// \file ply.hpp
/// A generic PLY layer: any elements, scalar and list properties of every PLY type, ascii and
/// binary (little and big endian), read and written. Mesh, point cloud, strand and crest-line
/// files of geomhair all go through it.
///
/// A file is a `ply_data`: a list of `ply_element`s (name, count, properties); each
/// `ply_property` keeps its values packed in host byte order in the type the file declares, and
/// converts on access (`values<T>()`, `ply_element::columns`). Reading keeps every property;
/// callers pick what they know and ignore the rest.
///
/// \code
///   geomhair::ply_data ply = geomhair::read_ply("head.ply");
///   const geomhair::ply_element& vertex = ply.require("vertex");
///   Eigen::MatrixXd V = vertex.columns({"x", "y", "z"});
///
///   geomhair::ply_data out;
///   out.add_element("vertex", V.rows()).add_columns({"x", "y", "z"}, geomhair::ply_type::float32, V);
///   geomhair::write_ply("points.ply", out);
/// \endcode
///
/// Defensive reading: every count is checked against the bytes left before anything is
/// allocated for it, so reading takes time and memory proportional to the file's size, and every
/// error names the file and the byte offset (binary) or line (ascii, header). Binary elements
/// whose records all have the same layout (all-scalar elements, and faces whose lists all have
/// the same length) are read column by column with bulk copies.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <initializer_list>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "../core/limits.hpp"
#include "detail/huge_pages.hpp"

namespace geomhair {

/// The scalar types of PLY.
enum class ply_type : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

/// Bytes of one value of type t.
inline std::size_t ply_type_size(ply_type t) {
  switch (t) {
    case ply_type::int8:
    case ply_type::uint8:
      return 1;
    case ply_type::int16:
    case ply_type::uint16:
      return 2;
    case ply_type::int32:
    case ply_type::uint32:
    case ply_type::float32:
      return 4;
    case ply_type::float64:
      return 8;
  }
  return 0;
}

/// The classic name ("uchar", "int", "float", ...), which every PLY reader understands.
inline const char* ply_type_name(ply_type t) {
  switch (t) {
    case ply_type::int8:
      return "char";
    case ply_type::uint8:
      return "uchar";
    case ply_type::int16:
      return "short";
    case ply_type::uint16:
      return "ushort";
    case ply_type::int32:
      return "int";
    case ply_type::uint32:
      return "uint";
    case ply_type::float32:
      return "float";
    case ply_type::float64:
      return "double";
  }
  return "?";
}

inline bool ply_type_is_integer(ply_type t) { return t != ply_type::float32 && t != ply_type::float64; }

/// Parses a type name, classic ("uchar") or sized ("uint8"); false when unknown.
inline bool parse_ply_type(std::string_view name, ply_type& t) {
  static const std::pair<const char*, ply_type> names[] = {
      {"char", ply_type::int8},      {"int8", ply_type::int8},       {"uchar", ply_type::uint8},
      {"uint8", ply_type::uint8},    {"short", ply_type::int16},     {"int16", ply_type::int16},
      {"ushort", ply_type::uint16},  {"uint16", ply_type::uint16},   {"int", ply_type::int32},
      {"int32", ply_type::int32},    {"uint", ply_type::uint32},     {"uint32", ply_type::uint32},
      {"float", ply_type::float32},  {"float32", ply_type::float32}, {"double", ply_type::float64},
      {"float64", ply_type::float64}};
  for (const auto& [n, type] : names)
    if (name == n) {
      t = type;
      return true;
    }
  return false;
}

/// The PLY type that stores C++ type T exactly.
template <class T>
constexpr ply_type ply_type_of() {
  if constexpr (std::is_same_v<T, std::int8_t>) return ply_type::int8;
  else if constexpr (std::is_same_v<T, std::uint8_t>) return ply_type::uint8;
  else if constexpr (std::is_same_v<T, std::int16_t>) return ply_type::int16;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return ply_type::uint16;
  else if constexpr (std::is_same_v<T, std::int32_t>) return ply_type::int32;
  else if constexpr (std::is_same_v<T, std::uint32_t>) return ply_type::uint32;
  else if constexpr (std::is_same_v<T, float>) return ply_type::float32;
  else {
    static_assert(std::is_same_v<T, double>, "PLY stores 8/16/32-bit integers, float and double");
    return ply_type::float64;
  }
}

/// The encodings of a PLY body.
enum class ply_format { ascii, binary_little_endian, binary_big_endian };

namespace detail {
// Calls f(T{}) with the C++ type of t.
template <class F>
decltype(auto) ply_dispatch(ply_type t, F&& f) {
  switch (t) {
    case ply_type::int8:
      return f(std::int8_t{});
    case ply_type::uint8:
      return f(std::uint8_t{});
    case ply_type::int16:
      return f(std::int16_t{});
    case ply_type::uint16:
      return f(std::uint16_t{});
    case ply_type::int32:
      return f(std::int32_t{});
    case ply_type::uint32:
      return f(std::uint32_t{});
    case ply_type::float32:
      return f(float{});
    case ply_type::float64:
      break;
  }
  return f(double{});
}

inline void byteswap_values(unsigned char* data, std::size_t count, std::size_t size) {
  if (size < 2) return;
  for (std::size_t i = 0; i < count; ++i, data += size) std::reverse(data, data + size);
}

template <class T>
T load_value(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

// Converts a double to T when it is representable (integers: integral and in range).
template <class T>
bool double_fits(double x) {
  if constexpr (std::is_floating_point_v<T>) {
    return true;
  } else {
    return x == std::floor(x) && x >= double(std::numeric_limits<T>::min()) &&
           x <= double(std::numeric_limits<T>::max());
  }
}
}  // namespace detail

/// One property of an element: a scalar per item, or a list per item.
struct ply_property {
  std::string name;
  ply_type type = ply_type::float32;  ///< type of the values (of the list entries for lists)
  bool is_list = false;
  ply_type count_type = ply_type::uint8;  ///< lists only: type of the per-item length
  std::vector<unsigned char> data;        ///< all values, packed, host byte order
  std::vector<std::uint64_t> offsets;     ///< lists only: #items + 1 value offsets

  /// Number of stored values (items for scalars, all list entries for lists).
  std::size_t value_count() const { return data.size() / ply_type_size(type); }
  /// Value i (of the flat value array) converted to T.
  template <class T>
  T value(std::size_t i) const {
    return detail::ply_dispatch(type, [&](auto tag) {
      using S = decltype(tag);
      return static_cast<T>(detail::load_value<S>(data.data() + i * sizeof(S)));
    });
  }
  /// All values converted to T (the flat array of list entries for lists).
  template <class T>
  std::vector<T> values() const {
    std::vector<T> out(value_count());
    detail::ply_dispatch(type, [&](auto tag) {
      using S = decltype(tag);
      if constexpr (std::is_same_v<S, T>) {
        if (!out.empty()) std::memcpy(out.data(), data.data(), data.size());
      } else {
        const unsigned char* p = data.data();
        for (std::size_t i = 0; i < out.size(); ++i, p += sizeof(S)) out[i] = static_cast<T>(detail::load_value<S>(p));
      }
      return 0;
    });
    return out;
  }
  /// Lists only: length of item i's list.
  std::size_t list_size(std::size_t item) const { return std::size_t(offsets[item + 1] - offsets[item]); }
};

/// An element: `count` items with the same properties.
struct ply_element {
  std::string name;
  std::size_t count = 0;
  std::vector<ply_property> properties;

  const ply_property* find(std::string_view property) const {
    for (const auto& p : properties)
      if (p.name == property) return &p;
    return nullptr;
  }
  ply_property* find(std::string_view property) {
    for (auto& p : properties)
      if (p.name == property) return &p;
    return nullptr;
  }
  bool has(std::string_view property) const { return find(property) != nullptr; }
  /// The property, or an error naming the element and the property.
  const ply_property& require(std::string_view property) const {
    const ply_property* p = find(property);
    if (!p) throw error("element '" + name + "' has no property '" + std::string(property) + "'", "PLY data");
    return *p;
  }

  /// Scalar properties as #count by names.size() columns, converted to double.
  Eigen::MatrixXd columns(std::initializer_list<std::string_view> names) const {
    return columns(std::vector<std::string_view>(names));
  }
  Eigen::MatrixXd columns(const std::vector<std::string_view>& names) const {
    Eigen::MatrixXd M;
    detail::resize_huge(M, Eigen::Index(count), Eigen::Index(names.size()));
    for (std::size_t c = 0; c < names.size(); ++c) {
      const ply_property& p = require(names[c]);
      if (p.is_list)
        throw error("property '" + p.name + "' of element '" + name + "' is a list, not a scalar", "PLY data");
      detail::ply_dispatch(p.type, [&](auto tag) {
        using S = decltype(tag);
        const unsigned char* src = p.data.data();
        for (std::size_t i = 0; i < count; ++i, src += sizeof(S))
          M(Eigen::Index(i), Eigen::Index(c)) = double(detail::load_value<S>(src));
        return 0;
      });
    }
    return M;
  }

  /// Adds a scalar property from `count` values of T, stored as PLY type `type`.
  /// \throw error when a value does not fit the type (a fraction or out of range for integers)
  template <class T>
  ply_property& add_scalar(std::string property, ply_type type, const T* values) {
    ply_property p;
    p.name = std::move(property);
    p.type = type;
    p.data.resize(count * ply_type_size(type));
    detail::ply_dispatch(type, [&](auto tag) {
      using S = decltype(tag);
      for (std::size_t i = 0; i < count; ++i) {
        if constexpr (!std::is_same_v<S, T>)
          if (!detail::double_fits<S>(double(values[i])))
            throw error("value " + std::to_string(double(values[i])) + " of property '" + p.name +
                            "' does not fit PLY type " + ply_type_name(type),
                        "PLY data");
        const S s = static_cast<S>(values[i]);
        std::memcpy(p.data.data() + i * sizeof(S), &s, sizeof(S));
      }
      return 0;
    });
    properties.push_back(std::move(p));
    return properties.back();
  }
  template <class T>
  ply_property& add_scalar(std::string property, const std::vector<T>& values) {
    check_size(values.size(), property);
    return add_scalar(std::move(property), ply_type_of<T>(), values.data());
  }
  template <class T>
  ply_property& add_scalar(std::string property, ply_type type, const std::vector<T>& values) {
    check_size(values.size(), property);
    return add_scalar(std::move(property), type, values.data());
  }
  /// Adds one scalar property per column of M (#count by names.size()).
  void add_columns(std::initializer_list<std::string_view> names, ply_type type, const Eigen::MatrixXd& M) {
    if (M.cols() != Eigen::Index(names.size()))
      throw error("matrix has " + std::to_string(M.cols()) + " columns for " + std::to_string(names.size()) +
                      " properties of element '" + name + "'",
                  "PLY data");
    check_size(std::size_t(M.rows()), std::string(*names.begin()));
    std::vector<double> column(count);
    Eigen::Index c = 0;
    for (std::string_view n : names) {
      for (std::size_t i = 0; i < count; ++i) column[i] = M(Eigen::Index(i), c);
      add_scalar(std::string(n), type, column.data());
      ++c;
    }
  }
  /// Adds a list property: item i's list is values[offsets[i] .. offsets[i+1]).
  template <class T>
  ply_property& add_list(std::string property, ply_type count_type, ply_type value_type,
                         const std::vector<std::uint64_t>& offsets, const std::vector<T>& values) {
    if (offsets.size() != count + 1 || offsets.front() != 0 || offsets.back() != values.size())
      throw error("list offsets of property '" + property + "' do not match element '" + name + "'", "PLY data");
    if (!ply_type_is_integer(count_type)) throw error("a list length type must be an integer type", "PLY data");
    const double max_count =
        detail::ply_dispatch(count_type, [](auto tag) { return double(std::numeric_limits<decltype(tag)>::max()); });
    for (std::size_t i = 0; i < count; ++i)
      if (offsets[i + 1] < offsets[i] || double(offsets[i + 1] - offsets[i]) > max_count)
        throw error("list " + std::to_string(i) + " of property '" + property + "' is too long for its length type",
                    "PLY data");
    // Stored as a scalar first to reuse the checked conversion, then turned into a list.
    const std::size_t items = count;
    count = values.size();
    try {
      add_scalar(std::move(property), value_type, values.data());
    } catch (...) {
      count = items;
      throw;
    }
    count = items;
    ply_property& p = properties.back();
    p.is_list = true;
    p.count_type = count_type;
    p.offsets = offsets;
    return p;
  }
  /// Adds a list property with one row of I (#count by k) per item.
  ply_property& add_list(std::string property, ply_type count_type, ply_type value_type, const Eigen::MatrixXi& I) {
    check_size(std::size_t(I.rows()), property);
    std::vector<std::uint64_t> offsets(count + 1);
    std::vector<int> values(count * std::size_t(I.cols()));
    for (std::size_t i = 0; i < count; ++i) {
      offsets[i] = i * std::size_t(I.cols());
      for (Eigen::Index k = 0; k < I.cols(); ++k)
        values[i * std::size_t(I.cols()) + std::size_t(k)] = I(Eigen::Index(i), k);
    }
    offsets[count] = values.size();
    return add_list(std::move(property), count_type, value_type, offsets, values);
  }

 private:
  void check_size(std::size_t n, const std::string& property) const {
    if (n != count)
      throw error(std::to_string(n) + " values for property '" + property + "' of element '" + name + "' with " +
                      std::to_string(count) + " items",
                  "PLY data");
  }
};

/// A whole PLY file.
struct ply_data {
  ply_format format = ply_format::binary_little_endian;  ///< as read; write_ply takes its own
  std::vector<std::string> comments;
  std::vector<std::string> obj_info;
  std::vector<ply_element> elements;

  const ply_element* find(std::string_view element) const {
    for (const auto& e : elements)
      if (e.name == element) return &e;
    return nullptr;
  }
  ply_element* find(std::string_view element) {
    for (auto& e : elements)
      if (e.name == element) return &e;
    return nullptr;
  }
  bool has(std::string_view element) const { return find(element) != nullptr; }
  const ply_element& require(std::string_view element) const {
    const ply_element* e = find(element);
    if (!e) throw error("PLY data has no element '" + std::string(element) + "'", "PLY data");
    return *e;
  }
  /// Appends an element of `count` items (properties are added to it next).
  ply_element& add_element(std::string name, std::size_t count) {
    ply_element e;
    e.name = std::move(name);
    e.count = count;
    elements.push_back(std::move(e));
    return elements.back();
  }
};

/// What reading checks beyond the PLY syntax.
struct ply_read_options {
  /// Float values of these (element, property) pairs must be finite; a NaN or an infinity is
  /// an error at its byte offset or line. Empty element name: any element.
  std::vector<std::pair<std::string, std::string>> finite;
  /// Integer values of (element, property) must be valid indices of items of a third element:
  /// in [0, count). E.g. {"face", "vertex_indices", "vertex"}.
  struct index_check {
    std::string element, property, referenced_element;
  };
  std::vector<index_check> indices;
  /// Largest count of any element, checked right after the header (before the body is read);
  /// 0: no limit beyond the file's size. `limit_variable` names the environment variable that
  /// raises it in the error (see core/limits.hpp).
  std::uint64_t max_element_count = 0;
  const char* limit_variable = "GEOMHAIR_MAX_MESH_ELEMENTS";
};

namespace detail {

struct ply_property_plan {
  bool finite = false;
  long long max_index = -1;  // >= 0: values must be in [0, max_index)
};

inline bool header_words(std::string_view line, std::vector<std::string_view>& words) {
  words.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return !words.empty();
}

inline std::uint64_t parse_count(std::string_view word, const byte_reader& reader, const std::string& path) {
  std::uint64_t value = 0;
  const auto result = std::from_chars(word.data(), word.data() + word.size(), value);
  if (result.ec != std::errc() || result.ptr != word.data() + word.size())
    throw error("element count '" + std::string(word.substr(0, 40)) + "' is not a non-negative integer",
                error::at_line(path, reader.line()));
  return value;
}

// Reads the header; leaves `reader` at the first byte of the body.
inline ply_data parse_ply_header(byte_reader& reader, const std::string& path) {
  ply_data ply;
  const std::string_view data = reader.data();
  if (data.size() < 3 || data.substr(0, 3) != "ply")
    throw error(data.empty() ? "not a PLY file (the file is empty)" : "not a PLY file (it does not start with 'ply')",
                error::at_offset(path, 0));
  const std::string_view magic = reader.read_line();
  if (magic != "ply") throw error("not a PLY file (the first line is not 'ply')", error::at_line(path, 1));
  bool have_format = false;
  std::vector<std::string_view> words;
  while (true) {
    if (reader.at_end()) throw error("the header has no 'end_header' line", error::at_line(path, reader.line()));
    const std::string_view line = reader.read_line();
    const std::string where = error::at_line(path, reader.line());
    if (line.size() > 4096) throw error("header line is too long (binary garbage?)", where);
    if (!header_words(line, words)) continue;
    const std::string_view key = words[0];
    if (key == "end_header") break;
    if (key == "comment" || key == "obj_info") {
      std::string_view rest = line.substr(std::min(line.size(), key.size() + 1));
      (key == "comment" ? ply.comments : ply.obj_info).emplace_back(rest);
    } else if (key == "format") {
      if (words.size() < 2) throw error("'format' needs a value", where);
      if (words[1] == "ascii") ply.format = ply_format::ascii;
      else if (words[1] == "binary_little_endian") ply.format = ply_format::binary_little_endian;
      else if (words[1] == "binary_big_endian") ply.format = ply_format::binary_big_endian;
      else throw error("unknown PLY format '" + std::string(words[1].substr(0, 40)) + "'", where);
      have_format = true;
    } else if (key == "element") {
      if (words.size() != 3) throw error("'element' needs a name and a count", where);
      ply_element e;
      e.name = std::string(words[1]);
      const std::uint64_t count = parse_count(words[2], reader, path);
      if (count > std::uint64_t(std::numeric_limits<std::int64_t>::max()))
        throw error("element count " + std::string(words[2]) + " is too large", where);
      e.count = std::size_t(count);
      ply.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (ply.elements.empty()) throw error("'property' before any 'element'", where);
      ply_property p;
      if (words.size() >= 2 && words[1] == "list") {
        if (words.size() != 5) throw error("'property list' needs a length type, a value type and a name", where);
        if (!parse_ply_type(words[2], p.count_type) || !parse_ply_type(words[3], p.type))
          throw error("unknown type in '" + std::string(line.substr(0, 80)) + "'", where);
        if (!ply_type_is_integer(p.count_type)) throw error("a list length type must be an integer type", where);
        p.is_list = true;
        p.name = std::string(words[4]);
      } else {
        if (words.size() != 3) throw error("'property' needs a type and a name", where);
        if (!parse_ply_type(words[1], p.type))
          throw error("unknown property type '" + std::string(words[1].substr(0, 40)) + "'", where);
        p.name = std::string(words[2]);
      }
      ply.elements.back().properties.push_back(std::move(p));
    } else {
      throw error("unexpected header line '" + std::string(line.substr(0, 60)) + "'", where);
    }
  }
  if (!have_format) throw error("the header has no 'format' line", error::at_line(path, reader.line()));
  return ply;
}

inline std::vector<std::vector<ply_property_plan>> plan_ply(const ply_data& ply, const ply_read_options& options) {
  std::vector<std::vector<ply_property_plan>> plans(ply.elements.size());
  for (std::size_t e = 0; e < ply.elements.size(); ++e) {
    const ply_element& el = ply.elements[e];
    plans[e].resize(el.properties.size());
    for (std::size_t p = 0; p < el.properties.size(); ++p) {
      const ply_property& prop = el.properties[p];
      for (const auto& [en, pn] : options.finite)
        if ((en.empty() || en == el.name) && pn == prop.name && !ply_type_is_integer(prop.type))
          plans[e][p].finite = true;
      for (const auto& check : options.indices)
        if (check.element == el.name && check.property == prop.name)
          if (const ply_element* target = ply.find(check.referenced_element))
            plans[e][p].max_index = static_cast<long long>(target->count);
    }
  }
  return plans;
}

template <class S>
void check_ply_value(S value, const ply_property_plan& plan, const ply_element& el, const ply_property& prop,
                     std::size_t item, const std::function<std::string()>& where) {
  if constexpr (std::is_floating_point_v<S>) {
    if (plan.finite && !std::isfinite(value))
      throw error("property '" + prop.name + "' of " + el.name + " " + std::to_string(item) + " is not finite",
                  where());
  }
  if (plan.max_index >= 0) {
    const double v = double(value);
    if (!(v >= 0 && v < double(plan.max_index)) || v != std::floor(v)) {
      std::string shown = "not finite";
      if (std::isfinite(v)) {
        shown.clear();
        append_number(shown, v);
      }
      throw error("property '" + prop.name + "' of " + el.name + " " + std::to_string(item) + " is " + shown +
                      ", not an index of the " + std::to_string(plan.max_index) + " items it refers to",
                  where());
    }
  }
}

template <class S>
void check_ply_values(const unsigned char* values, std::size_t n, const ply_property_plan& plan, const ply_element& el,
                      const ply_property& prop, const std::function<std::size_t(std::size_t)>& item_of,
                      const std::function<std::string(std::size_t)>& where_of) {
  if (!plan.finite && plan.max_index < 0) return;
  for (std::size_t i = 0; i < n; ++i) {
    const S v = load_value<S>(values + i * sizeof(S));
    bool bad = false;
    if constexpr (std::is_floating_point_v<S>) bad = plan.finite && !std::isfinite(v);
    if (plan.max_index >= 0) {
      if constexpr (std::is_floating_point_v<S>)
        bad = bad || !(v >= 0 && double(v) < double(plan.max_index) && v == std::floor(v));
      else if constexpr (std::is_signed_v<S>) bad = bad || v < 0 || static_cast<long long>(v) >= plan.max_index;
      else bad = bad || static_cast<long long>(v) >= plan.max_index;
    }
    if (bad) check_ply_value(v, plan, el, prop, item_of(i), [&] { return where_of(i); });
  }
}

// Reads the record of one item of `el` at the reader's offset without a fixed layout.
inline void read_ply_binary_record(byte_reader& reader, bool big_endian, ply_element& el,
                                   const std::vector<ply_property_plan>& plans, std::size_t item) {
  for (std::size_t p = 0; p < el.properties.size(); ++p) {
    ply_property& prop = el.properties[p];
    const std::size_t vsize = ply_type_size(prop.type);
    std::size_t n = 1;
    if (prop.is_list) {
      const std::size_t count_offset = reader.offset();
      const double c =
          ply_dispatch(prop.count_type, [&](auto tag) { return double(reader.read<decltype(tag)>(big_endian)); });
      if (c < 0) {
        reader.seek(count_offset);
        reader.fail("negative list length in property '" + prop.name + "' of " + el.name + " " + std::to_string(item));
      }
      n = std::size_t(c);
      if (n > reader.remaining() / vsize)
        reader.fail("a list of " + std::to_string(n) + " entries in property '" + prop.name + "' of " + el.name + " " +
                    std::to_string(item) + " needs " + std::to_string(n * vsize) + " bytes, but only " +
                    std::to_string(reader.remaining()) + " remain (truncated file or wrong length)");
    }
    reader.require(n * vsize, "a property value");
    const std::size_t at = prop.data.size();
    const std::size_t value_offset = reader.offset();
    prop.data.resize(at + n * vsize);
    const std::string_view bytes = reader.read_bytes(n * vsize);
    if (n) std::memcpy(prop.data.data() + at, bytes.data(), n * vsize);
    if (big_endian == host_is_little_endian()) byteswap_values(prop.data.data() + at, n, vsize);
    if (prop.is_list) prop.offsets.push_back(prop.offsets.back() + n);
    ply_dispatch(prop.type, [&](auto tag) {
      using S = decltype(tag);
      check_ply_values<S>(
          prop.data.data() + at, n, plans[p], el, prop, [&](std::size_t) { return item; },
          [&](std::size_t i) { return error::at_offset(reader.path(), value_offset + i * vsize); });
      return 0;
    });
  }
}

inline void read_ply_binary_element(byte_reader& reader, bool big_endian, ply_element& el,
                                    const std::vector<ply_property_plan>& plans) {
  if (el.properties.empty() || el.count == 0) return;
  // The smallest record: scalars plus list lengths; no file can hold more items than this allows.
  std::size_t min_record = 0;
  for (const auto& p : el.properties) min_record += ply_type_size(p.is_list ? p.count_type : p.type);
  if (el.count > reader.remaining() / min_record)
    reader.fail("element '" + el.name + "' declares " + std::to_string(el.count) + " items of at least " +
                std::to_string(min_record) + " bytes, but only " + std::to_string(reader.remaining()) +
                " bytes remain (truncated file or wrong count)");
  const std::size_t start = reader.offset();

  // Uniform layout: the list lengths of the first record repeated by every record.
  std::vector<std::size_t> lengths(el.properties.size(), 1), field_offset(el.properties.size());
  std::size_t stride = 0;
  bool uniform = true;
  {
    std::size_t at = start;
    for (std::size_t p = 0; p < el.properties.size() && uniform; ++p) {
      const ply_property& prop = el.properties[p];
      if (prop.is_list) {
        const std::size_t cs = ply_type_size(prop.count_type);
        if (at + cs > reader.size()) {
          uniform = false;
          break;
        }
        byte_reader peek(reader.data(), reader.path());
        peek.seek(at);
        const double c =
            ply_dispatch(prop.count_type, [&](auto tag) { return double(peek.read<decltype(tag)>(big_endian)); });
        if (c < 0) uniform = false;
        lengths[p] = c < 0 ? 0 : std::size_t(c);
        at += cs;
        if (lengths[p] > (reader.size() - at) / ply_type_size(prop.type)) uniform = false;
      }
      field_offset[p] = at;
      at += lengths[p] * ply_type_size(prop.type);
      stride = at - start;
    }
    if (uniform && (stride == 0 || el.count > reader.remaining() / stride)) uniform = false;
    for (std::size_t p = 0; p < el.properties.size() && uniform; ++p) {
      const ply_property& prop = el.properties[p];
      if (!prop.is_list) continue;
      const std::size_t cs = ply_type_size(prop.count_type);
      const unsigned char* base = reinterpret_cast<const unsigned char*>(reader.data().data()) + field_offset[p] - cs;
      unsigned char first[8];
      std::memcpy(first, base, cs);
      for (std::size_t i = 1; i < el.count && uniform; ++i)
        if (std::memcmp(base + i * stride, first, cs) != 0) uniform = false;
    }
  }
  if (!uniform) {
    for (auto& prop : el.properties)
      if (prop.is_list) prop.offsets.assign(1, 0);
    for (std::size_t i = 0; i < el.count; ++i) read_ply_binary_record(reader, big_endian, el, plans, i);
    return;
  }
  const unsigned char* body = reinterpret_cast<const unsigned char*>(reader.data().data());
  for (std::size_t p = 0; p < el.properties.size(); ++p) {
    ply_property& prop = el.properties[p];
    const std::size_t vsize = ply_type_size(prop.type), n = lengths[p], bytes = n * vsize;
    resize_huge(prop.data, el.count * bytes);
    const unsigned char* src = body + field_offset[p];
    unsigned char* dst = prop.data.data();
    if (bytes == 0) {
      // lists that are all empty: nothing to copy
    } else if (bytes == 4) {  // the common float / int case, unrolled by the compiler
      for (std::size_t i = 0; i < el.count; ++i) std::memcpy(dst + 4 * i, src + i * stride, 4);
    } else if (bytes == 12) {
      for (std::size_t i = 0; i < el.count; ++i) std::memcpy(dst + 12 * i, src + i * stride, 12);
    } else if (stride == bytes) {
      std::memcpy(dst, src, el.count * bytes);
    } else {
      for (std::size_t i = 0; i < el.count; ++i) std::memcpy(dst + bytes * i, src + i * stride, bytes);
    }
    if (big_endian == host_is_little_endian()) byteswap_values(dst, el.count * n, vsize);
    if (prop.is_list) {
      resize_huge(prop.offsets, el.count + 1);
      for (std::size_t i = 0; i <= el.count; ++i) prop.offsets[i] = i * n;
    }
    ply_dispatch(prop.type, [&](auto tag) {
      using S = decltype(tag);
      check_ply_values<S>(
          dst, el.count * n, plans[p], el, prop, [&](std::size_t i) { return n ? i / n : i; },
          [&](std::size_t i) {
            const std::size_t item = n ? i / n : i, entry = n ? i % n : 0;
            return error::at_offset(reader.path(), field_offset[p] + item * stride + entry * vsize);
          });
      return 0;
    });
  }
  reader.seek(start + el.count * stride);
}

template <class S>
S parse_ply_ascii_value(text_cursor& text, const ply_element& el, const ply_property& prop, std::size_t item) {
  const std::string_view token = text.token("a property value");
  double value = 0;
  if constexpr (std::is_floating_point_v<S>) {
    if (!text_cursor::parse_number(token, value))
      text.fail("property '" + prop.name + "' of " + el.name + " " + std::to_string(item) + " is not a number: '" +
                std::string(token.substr(0, 40)) + "'");
    return static_cast<S>(value);
  } else {
    long long integer = 0;
    const auto result = std::from_chars(token.data(), token.data() + token.size(), integer);
    if (result.ec == std::errc() && result.ptr == token.data() + token.size()) {
      value = double(integer);
    } else if (!text_cursor::parse_number(token, value) || value != std::floor(value)) {
      text.fail("property '" + prop.name + "' of " + el.name + " " + std::to_string(item) + " is not an integer: '" +
                std::string(token.substr(0, 40)) + "'");
    }
    if (!double_fits<S>(value))
      text.fail("property '" + prop.name + "' of " + el.name + " " + std::to_string(item) + " value " +
                std::string(token.substr(0, 40)) + " does not fit type " + ply_type_name(ply_type_of<S>()));
    return static_cast<S>(value);
  }
}

inline void read_ply_ascii_element(text_cursor& text, std::size_t remaining_bytes, ply_element& el,
                                   const std::vector<ply_property_plan>& plans) {
  if (el.properties.empty() || el.count == 0) return;
  // Every value takes at least one character and one separator.
  if (el.count > (remaining_bytes + 1) / (2 * el.properties.size()))
    text.fail("element '" + el.name + "' declares " + std::to_string(el.count) +
              " items, more than the rest of the file can hold");
  for (auto& prop : el.properties) {
    if (prop.is_list) prop.offsets.assign(1, 0);
    else prop.data.reserve(el.count * ply_type_size(prop.type));
  }
  for (std::size_t item = 0; item < el.count; ++item) {
    for (std::size_t p = 0; p < el.properties.size(); ++p) {
      ply_property& prop = el.properties[p];
      std::size_t n = 1;
      if (prop.is_list) {
        const double c = ply_dispatch(prop.count_type, [&](auto tag) {
          return double(parse_ply_ascii_value<decltype(tag)>(text, el, prop, item));
        });
        if (c < 0)
          text.fail("negative list length in property '" + prop.name + "' of " + el.name + " " + std::to_string(item));
        n = std::size_t(c);
        if (n > remaining_bytes / 2)
          text.fail("list length " + std::to_string(n) + " is larger than the file can hold");
      }
      ply_dispatch(prop.type, [&](auto tag) {
        using S = decltype(tag);
        for (std::size_t k = 0; k < n; ++k) {
          const S v = parse_ply_ascii_value<S>(text, el, prop, item);
          check_ply_value(v, plans[p], el, prop, item, [&] { return error::at_line(text.path(), text.line()); });
          const std::size_t at = prop.data.size();
          prop.data.resize(at + sizeof(S));
          std::memcpy(prop.data.data() + at, &v, sizeof(S));
        }
        return 0;
      });
      if (prop.is_list) prop.offsets.push_back(prop.offsets.back() + n);
    }
  }
}

}  // namespace detail

/// Parses PLY bytes; `path` names the source in errors.
/// \throw error naming `path` and the byte offset or line of the first problem
inline ply_data parse_ply(std::string_view bytes, const std::string& path, const ply_read_options& options = {}) {
  byte_reader reader(bytes, path);
  ply_data ply = detail::parse_ply_header(reader, path);
  // The limit applies to counts the file could hold (at least a byte per item); larger counts get
  // the reader's own "truncated file or wrong count" error, which says where.
  if (options.max_element_count > 0)
    for (const auto& e : ply.elements)
      if (e.count <= reader.remaining())
        limits::check(e.count, options.max_element_count, ("count of element '" + e.name + "'").c_str(),
                      options.limit_variable, error::at_line(path, reader.line()));
  const auto plans = detail::plan_ply(ply, options);
  if (ply.format == ply_format::ascii) {
    text_cursor text(bytes.substr(reader.offset()), path, reader.line() + 1);
    for (std::size_t e = 0; e < ply.elements.size(); ++e)
      detail::read_ply_ascii_element(text, bytes.size() - reader.offset() - text.offset(), ply.elements[e], plans[e]);
  } else {
    const bool big = ply.format == ply_format::binary_big_endian;
    for (std::size_t e = 0; e < ply.elements.size(); ++e)
      detail::read_ply_binary_element(reader, big, ply.elements[e], plans[e]);
  }
  return ply;
}

/// Reads a PLY file (ascii or binary, any elements and properties).
inline ply_data read_ply(const std::string& path, const ply_read_options& options = {}) {
  const std::vector<char> bytes = detail::read_file_buffer(path);
  return parse_ply(std::string_view(bytes.data(), bytes.size()), path, options);
}

/// The bytes of a PLY file holding `ply` in `format`.
/// \throw error when a property does not match its element's count
inline std::string ply_bytes(const ply_data& ply, ply_format format = ply_format::binary_little_endian) {
  std::string out = "ply\nformat ";
  out += format == ply_format::ascii                  ? "ascii"
         : format == ply_format::binary_little_endian ? "binary_little_endian"
                                                      : "binary_big_endian";
  out += " 1.0\n";
  for (const auto& c : ply.comments) out += "comment " + c + "\n";
  for (const auto& c : ply.obj_info) out += "obj_info " + c + "\n";
  std::size_t body = 0;
  for (const auto& e : ply.elements) {
    out += "element " + e.name + " " + std::to_string(e.count) + "\n";
    for (const auto& p : e.properties) {
      const bool ok = p.is_list ? p.offsets.size() == e.count + 1 && p.offsets.back() == p.value_count()
                                : p.value_count() == e.count;
      if (!ok)
        throw error("property '" + p.name + "' does not have one value per item of element '" + e.name + "'",
                    "PLY data");
      out += "property ";
      if (p.is_list) out += std::string("list ") + ply_type_name(p.count_type) + " ";
      out += std::string(ply_type_name(p.type)) + " " + p.name + "\n";
      body += p.data.size() + (p.is_list ? e.count * ply_type_size(p.count_type) : 0);
    }
  }
  out += "end_header\n";
  const bool swap = format == ply_format::binary_big_endian ? host_is_little_endian() : !host_is_little_endian();
  if (format != ply_format::ascii) {
    const std::size_t header = out.size();
    out.resize(header + body);
    unsigned char* dst = reinterpret_cast<unsigned char*>(&out[header]);
    for (const auto& e : ply.elements) {
      // Scalar-only elements of one property are a single copy; the rest go record by record.
      if (e.properties.size() == 1 && !e.properties[0].is_list) {
        const auto& p = e.properties[0];
        if (!p.data.empty()) std::memcpy(dst, p.data.data(), p.data.size());
        if (swap) detail::byteswap_values(dst, p.value_count(), ply_type_size(p.type));
        dst += p.data.size();
        continue;
      }
      for (std::size_t i = 0; i < e.count; ++i)
        for (const auto& p : e.properties) {
          const std::size_t vs = ply_type_size(p.type);
          std::size_t first = i, n = 1;
          if (p.is_list) {
            first = std::size_t(p.offsets[i]);
            n = std::size_t(p.offsets[i + 1] - p.offsets[i]);
            const std::size_t cs = ply_type_size(p.count_type);
            detail::ply_dispatch(p.count_type, [&](auto tag) {
              const auto c = static_cast<decltype(tag)>(n);
              std::memcpy(dst, &c, cs);
              return 0;
            });
            if (swap) detail::byteswap_values(dst, 1, cs);
            dst += cs;
          }
          if (n) std::memcpy(dst, p.data.data() + first * vs, n * vs);
          if (swap) detail::byteswap_values(dst, n, vs);
          dst += n * vs;
        }
    }
    return out;
  }
  for (const auto& e : ply.elements) {
    for (std::size_t i = 0; i < e.count; ++i) {
      bool first_value = true;
      for (const auto& p : e.properties) {
        auto put = [&](std::size_t value_index) {
          if (!first_value) out += ' ';
          first_value = false;
          detail::ply_dispatch(p.type, [&](auto tag) {
            using S = decltype(tag);
            const S v = detail::load_value<S>(p.data.data() + value_index * sizeof(S));
            if constexpr (std::is_floating_point_v<S>) {
              if (std::isfinite(v)) append_number(out, v);
              else out += std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
            } else {
              append_number(out, static_cast<long long>(v));
            }
            return 0;
          });
        };
        if (p.is_list) {
          if (!first_value) out += ' ';
          first_value = false;
          append_number(out, static_cast<long long>(p.offsets[i + 1] - p.offsets[i]));
          for (std::uint64_t k = p.offsets[i]; k < p.offsets[i + 1]; ++k) put(std::size_t(k));
        } else {
          put(i);
        }
      }
      out += '\n';
    }
  }
  return out;
}

/// Writes `ply` to `path` atomically (binary little endian unless told otherwise).
inline void write_ply(const std::string& path, const ply_data& ply,
                      ply_format format = ply_format::binary_little_endian) {
  write_file_atomically(path, ply_bytes(ply, format));
}

}  // namespace geomhair
