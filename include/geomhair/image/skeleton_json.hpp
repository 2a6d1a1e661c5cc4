#pragma once
/// \file skeleton_json.hpp
/// A skeleton graph and its paths as JSON (the `geomhair skeleton` output):
/// \code
/// { "width": W, "height": H, "skeleton_pixels": n, "components": c,
///   "angle_convention": "...",
///   "nodes":    [ {"id", "kind": "tip"|"junction"|"isolated", "x", "y", "component", "pixels": [[x, y], ...]} ],
///   "branches": [ {"id", "source", "target", "type": "tip-tip"|"tip-junction"|"junction-junction"|"cycle",
///                  "type_code": 0..3 (skan's numbering), "length", "component", "pixels": [[x, y], ...]} ],
///   "paths":    [ {"id", "length", "closed", "component", "pixels": [[x, y], ...], "angles": [...]} ] }
/// \endcode
/// Pixels are [column, row]; node x, y are centroids in the same units; an isolated cycle's
/// branch has source and target -1; path angles are radians (see path_orientation.hpp).
/// `geomhair skeleton` writes the graph of the skeleton itself and the paths of
/// extract_orientation_paths (after its clean-up), and adds "path_settings" and "seconds".

#include <string>
#include <vector>

#include "../core/json.hpp"
#include "skeleton_graph.hpp"

namespace geomhair {

inline const char* branch_type_name(branch_type t) {
  switch (t) {
    case branch_type::tip_tip: return "tip-tip";
    case branch_type::tip_junction: return "tip-junction";
    case branch_type::junction_junction: return "junction-junction";
    case branch_type::cycle: return "cycle";
  }
  return "unknown";
}

inline const char* node_kind_name(node_kind k) {
  switch (k) {
    case node_kind::tip: return "tip";
    case node_kind::junction: return "junction";
    case node_kind::isolated: return "isolated";
  }
  return "unknown";
}

namespace detail {
inline json pixel_list(const std::vector<std::uint32_t>& pixels, int width) {
  json list = json::array();
  for (std::uint32_t p : pixels)
    list.push_back(json::array({json(p % std::uint32_t(width)), json(p / std::uint32_t(width))}));
  return list;
}
}  // namespace detail

/// The graph `g`, and optionally `paths` with their per-pixel `angles` (may be empty), as JSON.
inline json skeleton_to_json(const skeleton_graph& g, const std::vector<skeleton_path>& paths = {},
                             const std::vector<std::vector<float>>& angles = {}) {
  json out = json::object();
  out["width"] = g.width;
  out["height"] = g.height;
  out["skeleton_pixels"] = g.pixels.size();
  out["components"] = g.component_count;
  out["angle_convention"] = "radians in [0, pi): line direction atan2(dy, dx), x to the right, y down";
  json nodes = json::array();
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    const auto& n = g.nodes[i];
    json j = json::object();
    j["id"] = i;
    j["kind"] = node_kind_name(n.kind);
    j["x"] = n.x;
    j["y"] = n.y;
    j["component"] = n.component;
    j["pixels"] = detail::pixel_list(n.pixels, g.width);
    nodes.push_back(std::move(j));
  }
  out["nodes"] = std::move(nodes);
  json branches = json::array();
  for (std::size_t i = 0; i < g.branches.size(); ++i) {
    const auto& b = g.branches[i];
    json j = json::object();
    j["id"] = i;
    j["source"] = b.source;
    j["target"] = b.target;
    j["type"] = branch_type_name(b.type);
    j["type_code"] = int(b.type);
    j["length"] = b.length;
    j["component"] = b.component;
    j["pixels"] = detail::pixel_list(b.pixels, g.width);
    branches.push_back(std::move(j));
  }
  out["branches"] = std::move(branches);
  json list = json::array();
  for (std::size_t i = 0; i < paths.size(); ++i) {
    json j = json::object();
    j["id"] = i;
    j["length"] = paths[i].length;
    j["closed"] = paths[i].closed;
    j["component"] = paths[i].component;
    j["pixels"] = detail::pixel_list(paths[i].pixels, g.width);
    if (i < angles.size()) {
      json a = json::array();
      for (float v : angles[i]) a.push_back(json(double(v)));
      j["angles"] = std::move(a);
    }
    list.push_back(std::move(j));
  }
  out["paths"] = std::move(list);
  return out;
}

}  // namespace geomhair
