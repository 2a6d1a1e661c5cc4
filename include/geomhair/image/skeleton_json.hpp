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
/// extract_orientation_paths (after its clean-up), and adds "path_settings"; with `--compact`
/// every "pixels" list is flat, [x0, y0, x1, y1, ...], and "pixel_layout" says so.

#include <string>
#include <vector>

#include "../core/json.hpp"
#include "skeleton_graph.hpp"

namespace geomhair {

inline const char* branch_type_name(branch_type t) {
  switch (t) {
    case branch_type::tip_tip:
      return "tip-tip";
    case branch_type::tip_junction:
      return "tip-junction";
    case branch_type::junction_junction:
      return "junction-junction";
    case branch_type::cycle:
      return "cycle";
  }
  return "unknown";
}

inline const char* node_kind_name(node_kind k) {
  switch (k) {
    case node_kind::tip:
      return "tip";
    case node_kind::junction:
      return "junction";
    case node_kind::isolated:
      return "isolated";
  }
  return "unknown";
}

namespace detail {
inline void write_pixel_list(json_writer& w, const std::vector<std::uint32_t>& pixels, int width, bool compact) {
  const auto W = std::uint32_t(width);
  if (compact) {
    // [x0, y0, x1, y1, ...] on one line
    std::vector<std::uint32_t> flat;
    flat.reserve(2 * pixels.size());
    for (std::uint32_t p : pixels) {
      flat.push_back(p % W);
      flat.push_back(p / W);
    }
    w.flat_array(flat);
    return;
  }
  w.begin_array();
  for (std::uint32_t p : pixels) w.flat_array({double(p % W), double(p / W)});
  w.end_array();
}
}  // namespace detail

/// Options of write_skeleton_json.
struct skeleton_json_options {
  int indent = 2;        ///< as json::dump: < 0 writes one line
  bool compact = false;  ///< pixel lists as flat [x0, y0, x1, y1, ...] instead of [[x, y], ...]
};

/// Appends the JSON text of the graph `g`, and optionally `paths` with their per-pixel `angles` (may
/// be empty), to `out`, streamed without building a JSON tree (a dense 2048² skeleton has millions of
/// pixels). `extra` (an object, may be null) is appended as further top-level members. With the
/// default options the text is exactly `skeleton_to_json(...).dump(2)`.
inline void write_skeleton_json(std::string& out, const skeleton_graph& g, const std::vector<skeleton_path>& paths = {},
                                const std::vector<std::vector<float>>& angles = {}, const json* extra = nullptr,
                                const skeleton_json_options& options = {}) {
  {  // one allocation for the whole text: about 16 bytes a pixel (indented), 20 an angle
    std::size_t pixels = 0, numbers = 0;
    for (const auto& n : g.nodes) pixels += n.pixels.size();
    for (const auto& b : g.branches) pixels += b.pixels.size();
    for (const auto& p : paths) pixels += p.pixels.size();
    for (const auto& a : angles) numbers += a.size();
    const std::size_t per_pixel = options.compact ? 10 : options.indent < 0 ? 12 : 16 + 2 * std::size_t(options.indent);
    out.reserve(out.size() + per_pixel * pixels + 20 * numbers +
                200 * (g.nodes.size() + g.branches.size() + paths.size()) + 4096);
  }
  json_writer w(out, options.indent);
  w.begin_object();
  w.key("width");
  w.value(g.width);
  w.key("height");
  w.value(g.height);
  w.key("skeleton_pixels");
  w.value(g.pixels.size());
  w.key("components");
  w.value(g.component_count);
  w.key("angle_convention");
  w.value("radians in [0, pi): line direction atan2(dy, dx), x to the right, y down");
  if (options.compact) {
    w.key("pixel_layout");
    w.value("flat: [x0, y0, x1, y1, ...]");
  }
  w.key("nodes");
  w.begin_array();
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    const auto& n = g.nodes[i];
    w.begin_object();
    w.key("id");
    w.value(i);
    w.key("kind");
    w.value(node_kind_name(n.kind));
    w.key("x");
    w.value(n.x);
    w.key("y");
    w.value(n.y);
    w.key("component");
    w.value(n.component);
    w.key("pixels");
    detail::write_pixel_list(w, n.pixels, g.width, options.compact);
    w.end_object();
  }
  w.end_array();
  w.key("branches");
  w.begin_array();
  for (std::size_t i = 0; i < g.branches.size(); ++i) {
    const auto& b = g.branches[i];
    w.begin_object();
    w.key("id");
    w.value(i);
    w.key("source");
    w.value(b.source);
    w.key("target");
    w.value(b.target);
    w.key("type");
    w.value(branch_type_name(b.type));
    w.key("type_code");
    w.value(int(b.type));
    w.key("length");
    w.value(b.length);
    w.key("component");
    w.value(b.component);
    w.key("pixels");
    detail::write_pixel_list(w, b.pixels, g.width, options.compact);
    w.end_object();
  }
  w.end_array();
  w.key("paths");
  w.begin_array();
  for (std::size_t i = 0; i < paths.size(); ++i) {
    w.begin_object();
    w.key("id");
    w.value(i);
    w.key("length");
    w.value(paths[i].length);
    w.key("closed");
    w.value(paths[i].closed);
    w.key("component");
    w.value(paths[i].component);
    w.key("pixels");
    detail::write_pixel_list(w, paths[i].pixels, g.width, options.compact);
    if (i < angles.size()) {
      w.key("angles");
      w.flat_array(angles[i]);
    }
    w.end_object();
  }
  w.end_array();
  if (extra)
    for (const auto& kv : extra->as_object()) {
      w.key(kv.first);
      w.value(kv.second);
    }
  w.end_object();
}

/// The graph `g`, and optionally `paths` with their per-pixel `angles` (may be empty), as a JSON tree
/// (the text of write_skeleton_json, parsed).
inline json skeleton_to_json(const skeleton_graph& g, const std::vector<skeleton_path>& paths = {},
                             const std::vector<std::vector<float>>& angles = {}) {
  std::string text;
  write_skeleton_json(text, g, paths, angles, nullptr, {-1, false});
  return json::parse(text, "skeleton_to_json");
}

}  // namespace geomhair
