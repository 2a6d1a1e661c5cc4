#pragma once
// The shipped weights built into the driver (models/*.safetensors, see models/README.md and
// cmake/geomhair_embed_models.cmake): looked up by file stem, e.g. "strand_codec".

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace geomhair_cli {

struct embedded_model_entry {
  const char* name;
  const unsigned char* begin;
  const unsigned char* end;
};
extern const embedded_model_entry embedded_model_table[];
extern const std::size_t embedded_model_count;

/// The bytes of the built-in model `name`, or nothing when this build has none of that name.
inline std::optional<std::string_view> embedded_model(std::string_view name) {
  for (std::size_t i = 0; i < embedded_model_count; ++i) {
    const embedded_model_entry& e = embedded_model_table[i];
    if (name == e.name) return std::string_view(reinterpret_cast<const char*>(e.begin), std::size_t(e.end - e.begin));
  }
  return std::nullopt;
}

/// The names of the built-in models, sorted.
inline std::vector<std::string> embedded_model_names() {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < embedded_model_count; ++i) names.emplace_back(embedded_model_table[i].name);
  return names;
}

}  // namespace geomhair_cli
