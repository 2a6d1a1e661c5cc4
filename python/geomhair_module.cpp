// The Python module `geomhair` (its compiled part, geomhair._geomhair; python/geomhair/__init__.py
// is the public face). One translation unit: everything it binds is compiled here once.
//
// Conventions:
// - Arrays in: anything numpy converts (copied once into the library's Eigen types, which is
//   what the library takes). Arrays out: float32/int32 where the contract says so, else the
//   library's own buffers handed to numpy without a copy (Eigen's column-major matrices become
//   Fortran-ordered arrays).
// - Long work runs with the GIL released; `progress` callbacks (stage, done, total, detail) are
//   called with it held, from the calling thread, and may raise to cancel. Ctrl-C cancels too.
// - geomhair::error becomes geomhair.Error (a RuntimeError) with `.where` (file and place) and
//   `.message` (the problem); bad options become ValueError, as the CLI's exit code 2.

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <geomhair/core/error.hpp>
#include <geomhair/core/json.hpp>
#include <geomhair/core/parallel.hpp>
#include <geomhair/core/progress.hpp>
#include <geomhair/crest/crest_lines.hpp>
#include <geomhair/crest/crest_orientations.hpp>
#include <geomhair/image/gabor.hpp>
#include <geomhair/image/multiview_orientations.hpp>
#include <geomhair/image/path_orientation.hpp>
#include <geomhair/image/ridge_detector.hpp>
#include <geomhair/image/skeleton_json.hpp>
#include <geomhair/image/skeletonize.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/mesh/vertex_normals.hpp>
#include <geomhair/recon/synthetic_scan.hpp>
#include <geomhair/strands/densify_strands.hpp>
#include <geomhair/strands/hairstyle.hpp>
#include <geomhair/strands/scan_mesh.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/strand_metrics.hpp>
#include <geomhair/strands/strand_statistics.hpp>
#include <geomhair/strands/transform_strands.hpp>

#include "commands/recon_run_options.hpp"  // the CLI's reconstruct options (examples/geomhair)

namespace py = pybind11;
using namespace pybind11::literals;

namespace {

// ---------------------------------------------------------------------------------------------
// Arrays

/// A numpy array owning `v` (no copy): `shape` and `strides` in elements.
template <class T>
py::array_t<T> hand_over(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* owner = new std::vector<T>(std::move(v));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owner->data(), free_when_done);
}

/// A #rows by cols float64 numpy array owning an Eigen matrix (no copy; Fortran order).
py::array_t<double> hand_over(Eigen::MatrixXd&& m) {
  auto* owner = new Eigen::MatrixXd(std::move(m));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<Eigen::MatrixXd*>(p); });
  const auto rows = py::ssize_t(owner->rows()), cols = py::ssize_t(owner->cols());
  const auto d = py::ssize_t(sizeof(double));
  return py::array_t<double>({rows, cols}, {d, d * rows}, owner->data(), free_when_done);
}
py::array_t<double> hand_over(Eigen::VectorXd&& v) {
  auto* owner = new Eigen::VectorXd(std::move(v));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<Eigen::VectorXd*>(p); });
  return py::array_t<double>({py::ssize_t(owner->size())}, owner->data(), free_when_done);
}

/// An int32 #rows by 3 numpy array of an Eigen int matrix (one pass: Eigen is column-major).
py::array_t<std::int32_t> faces_array(const Eigen::MatrixXi& F) {
  py::array_t<std::int32_t> out({py::ssize_t(F.rows()), py::ssize_t(F.cols())});
  auto o = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < F.rows(); ++i)
    for (Eigen::Index k = 0; k < F.cols(); ++k) o(i, k) = F(i, k);
  return out;
}

py::array_t<float> float32_rows(const Eigen::MatrixXd& M) {
  py::array_t<float> out({py::ssize_t(M.rows()), py::ssize_t(M.cols())});
  auto o = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index k = 0; k < M.cols(); ++k) o(i, k) = float(M(i, k));
  return out;
}

std::string describe_shape(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s += (k ? ", " : "") + std::to_string(a.shape(k));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

/// A #rows by `cols` matrix from any array-like (cols < 0: any width); `name` is for errors.
Eigen::MatrixXd to_matrix(py::handle obj, int cols, const char* name) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) throw py::type_error(std::string(name) + " must be a numeric array");
  if (a.ndim() != 2 || (cols >= 0 && a.shape(1) != cols))
    throw py::value_error(std::string(name) + " must have shape (N, " + (cols >= 0 ? std::to_string(cols) : "K") +
                          "), got " + describe_shape(a));
  Eigen::MatrixXd M(a.shape(0), a.shape(1));
  auto v = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (py::ssize_t k = 0; k < a.shape(1); ++k) M(i, k) = v(i, k);
  return M;
}

Eigen::VectorXd to_vector(py::handle obj, const char* name) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1) throw py::value_error(std::string(name) + " must be a 1-D numeric array");
  Eigen::VectorXd v(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v[i] = a.at(i);
  return v;
}

Eigen::MatrixXi to_faces(py::handle obj, const char* name) {
  const auto a = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + " must be an integer array of shape (F, 3)");
  Eigen::MatrixXi F(a.shape(0), 3);
  auto v = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (int k = 0; k < 3; ++k) {
      if (v(i, k) < 0 || v(i, k) > INT32_MAX) throw py::value_error(std::string(name) + ": face index out of range");
      F(i, k) = int(v(i, k));
    }
  return F;
}

bool is_path(py::handle obj) { return py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__"); }
std::string path_of(py::handle obj) { return py::str(py::module_::import("os").attr("fspath")(obj)); }

// ---------------------------------------------------------------------------------------------
// Progress, errors, JSON

/// A library progress callback that calls `py_callback(stage, done, total, detail)` (when not
/// None) with the GIL held and turns Ctrl-C into KeyboardInterrupt.
geomhair::progress_callback progress_from(py::object py_callback) {
  // Copies of the function may be destroyed without the GIL; the last one (the caller's) is
  // destroyed with it held, and only that one releases the Python object.
  auto cb = std::make_shared<py::object>(std::move(py_callback));
  return [cb](const geomhair::progress_event& e) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (cb->is_none() || !*cb) return;
    (*cb)(std::string(e.stage), e.done, e.total, std::string(e.detail));
  };
}

py::object to_python(const geomhair::json& j) { return py::module_::import("json").attr("loads")(j.dump(-1)); }

// ---------------------------------------------------------------------------------------------
// Strands

geomhair::strand_set strand_arrays(py::handle points, py::handle counts) {
  geomhair::strand_set s;
  s.points = to_matrix(points, 3, "points");
  const auto c = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(counts);
  if (!c || c.ndim() != 1) throw py::value_error("counts must be a 1-D integer array");
  s.counts.resize(std::size_t(c.shape(0)));
  for (py::ssize_t i = 0; i < c.shape(0); ++i) {
    const std::int64_t n = c.at(i);
    if (n < 0 || n > INT32_MAX)
      throw py::value_error("counts[" + std::to_string(i) + "] = " + std::to_string(n) + " is out of range");
    s.counts[std::size_t(i)] = int(n);
  }
  return s;
}

/// Strands from a path (read with the library's readers) or a (points, counts) pair.
geomhair::strand_set strands_from(py::handle obj, const char* name) {
  if (is_path(obj)) {
    const std::string path = path_of(obj);
    py::gil_scoped_release nogil;
    return geomhair::read_strands(path);
  }
  if (py::isinstance<py::dict>(obj)) {
    py::dict d = py::reinterpret_borrow<py::dict>(obj);
    geomhair::strand_set s = strand_arrays(d["points"], d["counts"]);
    s.validate(name);
    return s;
  }
  if (!py::isinstance<py::sequence>(obj) || py::len(obj) != 2)
    throw py::type_error(std::string(name) + " must be a path or a (points, counts) pair");
  py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
  geomhair::strand_set s = strand_arrays(seq[0], seq[1]);
  s.validate(name);
  return s;
}

py::tuple points_counts(const geomhair::strand_set& s) {
  std::vector<std::int32_t> counts(s.counts.begin(), s.counts.end());
  const auto n = py::ssize_t(counts.size());
  return py::make_tuple(float32_rows(s.points), hand_over(std::move(counts), {n}));
}

py::tuple read_strands(py::object path, int points_per_strand) {
  const std::string p = path_of(path);
  geomhair::strand_read_options o;
  o.points_per_strand = points_per_strand;
  geomhair::strand_set s;
  {
    py::gil_scoped_release nogil;
    s = geomhair::read_strands(p, o);
  }
  return points_counts(s);
}

py::dict strand_set_dict(geomhair::strand_set&& s) {
  py::dict d;
  std::vector<std::int32_t> counts(s.counts.begin(), s.counts.end());
  const auto n = py::ssize_t(counts.size());
  d["counts"] = hand_over(std::move(counts), {n});
  d["points"] = hand_over(std::move(s.points));
  d["thickness"] = s.thickness.size() ? py::object(hand_over(std::move(s.thickness))) : py::none();
  d["transparency"] = s.transparency.size() ? py::object(hand_over(std::move(s.transparency))) : py::none();
  d["colors"] = s.colors.size() ? py::object(hand_over(std::move(s.colors))) : py::none();
  d["root_uv"] = s.root_uv.size() ? py::object(hand_over(std::move(s.root_uv))) : py::none();
  d["up_axis"] = s.up_axis ? std::string(1, s.up_axis) : std::string();
  d["meters_per_unit"] = s.meters_per_unit;
  return d;
}

py::dict read_strand_set(py::object path, int points_per_strand) {
  const std::string p = path_of(path);
  geomhair::strand_read_options o;
  o.points_per_strand = points_per_strand;
  geomhair::strand_set s;
  {
    py::gil_scoped_release nogil;
    s = geomhair::read_strands(p, o);
  }
  return strand_set_dict(std::move(s));
}

void write_strands(py::object path, py::object points, py::object counts, py::object thickness, py::object transparency,
                   py::object colors, py::object root_uv, const std::string& up_axis, double meters_per_unit,
                   bool ply_binary, bool ply_point_cloud) {
  const std::string p = path_of(path);
  geomhair::strand_set s = strand_arrays(points, counts);
  if (!thickness.is_none()) s.thickness = to_vector(thickness, "thickness");
  if (!transparency.is_none()) s.transparency = to_vector(transparency, "transparency");
  if (!colors.is_none()) s.colors = to_matrix(colors, 3, "colors");
  if (!root_uv.is_none()) s.root_uv = to_matrix(root_uv, 2, "root_uv");
  if (!up_axis.empty() && up_axis != "y" && up_axis != "z") throw py::value_error("up_axis must be '', 'y' or 'z'");
  s.up_axis = up_axis.empty() ? 0 : up_axis[0];
  s.meters_per_unit = meters_per_unit;
  s.validate("strands to write to " + p);
  geomhair::strand_write_options o;
  o.ply_binary = ply_binary;
  o.ply_point_cloud = ply_point_cloud;
  py::gil_scoped_release nogil;
  geomhair::write_strands(p, s, o);
}

py::object strand_info(py::object path) {
  const std::string p = path_of(path);
  geomhair::json out = geomhair::json::object();
  {
    py::gil_scoped_release nogil;
    const geomhair::strand_set set = geomhair::read_strands(p);
    out["file"] = p;
    out["format"] = geomhair::strand_format_name(geomhair::strand_format_from_path(p));
    const geomhair::json summary = geomhair::summarize_strands(set).to_json();
    for (const auto& [key, value] : summary.as_object()) out[key] = value;
  }
  return to_python(out);
}

py::object evaluate(py::object pred, py::object gt, double mm_per_unit, bool bidirectional, py::object thresholds,
                    bool strand_consistency, std::size_t consistency_strands, py::object progress) {
  const geomhair::strand_set p = strands_from(pred, "pred");
  const geomhair::strand_set g = strands_from(gt, "gt");
  geomhair::strand_metrics_options o;
  if (!(mm_per_unit > 0)) throw py::value_error("mm_per_unit must be positive");
  o.mm_per_unit = mm_per_unit;
  o.bidirectional = bidirectional;
  o.strand_consistency = strand_consistency;
  o.consistency_strands = consistency_strands;
  if (!thresholds.is_none()) {
    o.thresholds.clear();
    for (py::handle t : thresholds) {
      const auto pair = t.cast<std::pair<double, double>>();
      if (!(pair.first > 0) || !(pair.second > 0))
        throw py::value_error("thresholds must be positive (mm, degrees) pairs");
      o.thresholds.push_back({pair.first, pair.second});
    }
    if (o.thresholds.empty()) throw py::value_error("thresholds must not be empty");
  }
  const auto cb = progress_from(std::move(progress));
  geomhair::strand_metrics m;
  {
    py::gil_scoped_release nogil;
    m = geomhair::evaluate_strands(p, g, o, cb);
  }
  return to_python(m.to_json());
}

// ---------------------------------------------------------------------------------------------
// Meshes

/// A mesh from a path, a (V, F) or (V, F, UV) tuple or a dict with V, F (and UV).
geomhair::mesh_arrays mesh_from(py::handle obj, const char* name) {
  if (is_path(obj)) {
    const std::string path = path_of(obj);
    py::gil_scoped_release nogil;
    return geomhair::read_mesh(path);
  }
  geomhair::mesh_arrays m;
  py::object V, F, UV = py::none();
  if (py::isinstance<py::dict>(obj)) {
    py::dict d = py::reinterpret_borrow<py::dict>(obj);
    V = d["V"];
    F = d["F"];
    if (d.contains("UV")) UV = d["UV"];
  } else if (py::isinstance<py::sequence>(obj) && (py::len(obj) == 2 || py::len(obj) == 3)) {
    py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
    V = seq[0];
    F = seq[1];
    if (py::len(obj) == 3) UV = seq[2];
  } else {
    throw py::type_error(std::string(name) + " must be a mesh path, a (V, F[, UV]) tuple or a dict with V and F");
  }
  m.V = to_matrix(V, 3, "V");
  m.F = to_faces(F, "F");
  if (!UV.is_none()) {
    m.UV = to_matrix(UV, 2, "UV");
    if (m.UV.rows() != m.V.rows()) throw py::value_error(std::string(name) + ": UV must have one row per vertex");
  }
  for (Eigen::Index i = 0; i < m.F.size(); ++i)
    if (m.F.data()[i] >= m.V.rows())
      throw py::value_error(std::string(name) + ": face index " + std::to_string(m.F.data()[i]) +
                            " >= " + std::to_string(m.V.rows()) + " vertices");
  return m;
}

py::dict mesh_dict(geomhair::mesh_arrays&& m) {
  py::dict d;
  const bool uv = m.has_uv(), normals = m.has_normals();  // before V is handed over
  d["F"] = faces_array(m.F);
  d["V"] = hand_over(std::move(m.V));
  d["UV"] = uv ? py::object(hand_over(std::move(m.UV))) : py::none();
  d["N"] = normals ? py::object(hand_over(std::move(m.N))) : py::none();
  return d;
}

py::dict read_mesh(py::object path) {
  const std::string p = path_of(path);
  geomhair::mesh_arrays m;
  {
    py::gil_scoped_release nogil;
    m = geomhair::read_mesh(p);
  }
  return mesh_dict(std::move(m));
}

void write_mesh(py::object path, py::object V, py::object F, py::object UV, py::object N) {
  const std::string p = path_of(path);
  py::tuple t = UV.is_none() ? py::make_tuple(V, F) : py::make_tuple(V, F, UV);
  geomhair::mesh_arrays m = mesh_from(t, "mesh");
  if (!N.is_none()) {
    m.N = to_matrix(N, 3, "N");
    if (m.N.rows() != m.V.rows()) throw py::value_error("N must have one row per vertex");
  }
  py::gil_scoped_release nogil;
  geomhair::write_mesh(p, m);
}

py::dict oriented_points_dict(geomhair::oriented_points&& o) {
  py::dict d;
  std::vector<std::int64_t> ids(o.line_ids.begin(), o.line_ids.end());
  const auto n = py::ssize_t(ids.size());
  d["positions"] = hand_over(std::move(o.positions));
  d["directions"] = hand_over(std::move(o.directions));
  d["weights"] = hand_over(std::move(o.weights));
  d["line_ids"] = hand_over(std::move(ids), {n});
  return d;
}

// ---------------------------------------------------------------------------------------------
// Crest lines, 2D orientations, skeletons

py::dict crest_lines(py::object V, py::object F, double min_strength, double min_length, double min_cyclideness,
                     int smoothing, py::object neighbours, bool fixed_scale, py::object progress) {
  const geomhair::mesh_arrays m = mesh_from(py::make_tuple(V, F), "mesh");
  geomhair::crest_params params;
  params.filter.min_strength = min_strength;
  params.filter.min_length = min_length;
  params.filter.min_cyclideness = min_cyclideness;
  if (smoothing < 0) throw py::value_error("smoothing must be >= 0");
  params.smoothing_iterations = smoothing;
  if (!neighbours.is_none()) {
    const int k = neighbours.cast<int>();
    if (k < 10 || k > 10000) throw py::value_error("neighbours must be in [10, 10000]");
    params.curvature.min_points = std::size_t(k);
    params.curvature.max_rings = 64;
  }
  params.auto_scale = !fixed_scale;
  const auto cb = progress_from(std::move(progress));
  geomhair::crest_lines_result r;
  geomhair::oriented_points guides;
  std::size_t vertices = 0;
  {
    py::gil_scoped_release nogil;
    const geomhair::HalfedgeMesh mesh(m.V, m.F, {}, cb);
    vertices = mesh.num_vertices();
    r = geomhair::crest_lines(mesh, params, cb);
    guides = geomhair::crest_orientations(r.lines);
  }
  std::size_t total = 0;
  for (const auto& l : r.lines) total += l.points.size();
  Eigen::MatrixXd P(Eigen::Index(total), 3);
  std::vector<std::int32_t> counts, types;
  std::vector<double> strength, length, cyclideness, curvature;
  std::vector<std::uint8_t> closed;
  Eigen::Index row = 0;
  for (const auto& l : r.lines) {
    for (const auto& p : l.points) P.row(row++) = p.transpose();
    curvature.insert(curvature.end(), l.curvature.begin(), l.curvature.end());
    counts.push_back(std::int32_t(l.points.size()));
    types.push_back(l.type == geomhair::crest_type::ridge ? 0 : 1);
    strength.push_back(l.strength);
    length.push_back(l.length);
    cyclideness.push_back(l.mean_cyclideness);
    closed.push_back(l.closed ? 1 : 0);
  }
  const auto L = py::ssize_t(counts.size()), T = py::ssize_t(curvature.size());
  py::dict d;
  d["points"] = hand_over(std::move(P));
  d["counts"] = hand_over(std::move(counts), {L});
  d["type"] = hand_over(std::move(types), {L});
  d["strength"] = hand_over(std::move(strength), {L});
  d["length"] = hand_over(std::move(length), {L});
  d["mean_cyclideness"] = hand_over(std::move(cyclideness), {L});
  d["closed"] = hand_over(std::move(closed), {L}).attr("astype")("bool");
  d["curvature"] = hand_over(std::move(curvature), {T});
  d["orientations"] = oriented_points_dict(std::move(guides));
  d["traced"] = r.traced;
  d["vertices"] = vertices;
  d["noise"] = r.noise;
  d["rings"] = r.rings;
  return d;
}

/// A single-channel float image (H by W) from a 2-D array or the first channel of an H by W by C one.
geomhair::float_image to_float_image(py::handle obj, const char* name) {
  const auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || (a.ndim() != 2 && a.ndim() != 3))
    throw py::value_error(std::string(name) + " must be an (H, W) or (H, W, C) array");
  const int H = int(a.shape(0)), W = int(a.shape(1));
  const py::ssize_t C = a.ndim() == 3 ? a.shape(2) : 1;
  if (H < 1 || W < 1) throw py::value_error(std::string(name) + " is empty");
  geomhair::float_image img(W, H, 1);
  const float* src = a.data();
  for (std::size_t i = 0; i < img.data.size(); ++i) img.data[i] = src[i * std::size_t(C)];
  return img;
}

py::array_t<float> image_array(geomhair::float_image&& img) {
  const py::ssize_t H = img.height, W = img.width;
  return hand_over(std::move(img.data), {H, W});
}

py::dict orientations_2d(py::object image, const std::string& detector) {
  const geomhair::float_image img = to_float_image(image, "image");
  if (detector != "ridge" && detector != "gabor")
    throw py::value_error("detector must be 'ridge' or 'gabor', got '" + detector + "'");
  geomhair::edge_response r;
  {
    py::gil_scoped_release nogil;
    r = detector == "gabor" ? geomhair::detect_gabor(img) : geomhair::detect_ridges(img);
  }
  py::dict d;
  d["strength"] = image_array(std::move(r.strength));
  d["orientation"] = r.orientation.empty() ? py::object(py::none()) : py::object(image_array(std::move(r.orientation)));
  d["confidence"] = r.confidence.empty() ? py::object(py::none()) : py::object(image_array(std::move(r.confidence)));
  return d;
}

py::dict orient2d(py::object V, py::object F, int views, int size, const std::string& detector, const std::string& up,
                  py::object progress) {
  const geomhair::mesh_arrays m = mesh_from(py::make_tuple(V, F), "mesh");
  if (m.F.rows() == 0) throw py::value_error("the mesh has no faces");
  if (views < 1 || views > 10000) throw py::value_error("views must be in [1, 10000]");
  if (size < 16 || size > 8192) throw py::value_error("size must be in [16, 8192]");
  if (detector != "ridge" && detector != "gabor") throw py::value_error("detector must be 'ridge' or 'gabor'");
  geomhair::multiview_params params;
  params.rig.views = views;
  params.rig.width = params.rig.height = size;
  if (up == "x") {
    params.rig.up = Eigen::Vector3d::UnitX();
    params.rig.front = Eigen::Vector3d::UnitZ();
  } else if (up == "z") {
    params.rig.up = Eigen::Vector3d::UnitZ();
    params.rig.front = -Eigen::Vector3d::UnitY();
  } else if (up != "y") {
    throw py::value_error("up must be 'x', 'y' or 'z'");
  }
  const auto cb = progress_from(std::move(progress));
  geomhair::oriented_points points;
  {
    py::gil_scoped_release nogil;
    const Eigen::MatrixXd N = geomhair::vertex_normals(m.V, m.F);
    const geomhair::edge_detector det = detector == "gabor" ? geomhair::gabor_detector() : geomhair::ridge_detector();
    points = geomhair::multiview_orientations(m.V, m.F, N, det, params, cb);
  }
  return oriented_points_dict(std::move(points));
}

py::dict skeleton(py::object image) {
  const geomhair::float_image img = to_float_image(image, "image");
  geomhair::byte_image binary(img.width, img.height, 1, 0);
  for (std::size_t i = 0; i < binary.data.size(); ++i) binary.data[i] = img.data[i] != 0.0f;
  geomhair::byte_image skel;
  geomhair::json j;
  geomhair::orientation_paths paths;
  {
    py::gil_scoped_release nogil;
    skel = geomhair::skeletonize(binary);
    const geomhair::skeleton_graph graph = geomhair::build_skeleton_graph(skel);
    paths = geomhair::extract_orientation_paths(skel, geomhair::orientation_path_params{});
    j = geomhair::skeleton_to_json(graph, paths.paths, paths.angles);
  }
  py::dict d = to_python(j);
  const py::ssize_t H = skel.height, W = skel.width;
  d["skeleton"] = hand_over(std::move(skel.data), {H, W});
  d["angle"] = image_array(std::move(paths.angle));
  return d;
}

// ---------------------------------------------------------------------------------------------
// Synthetic hair and scans

geomhair::hairstyle_options hair_options(const std::string& style, std::uint64_t seed, int strands,
                                         const std::string& length) {
  geomhair::hairstyle_options o;
  o.style = geomhair::hairstyle_from_name(style);
  o.length = geomhair::hair_length_from_name(length);
  o.seed = seed;
  if (strands < 1 || strands > 10000000) throw py::value_error("strands must be in [1, 10000000]");
  o.strands = strands;
  return o;
}

py::tuple synth(const std::string& style, std::uint64_t seed, int strands, const std::string& length,
                const std::string& up, py::object progress) {
  const geomhair::hairstyle_options o = hair_options(style, seed, strands, length);
  if (up != "y" && up != "z") throw py::value_error("up must be 'y' or 'z'");
  const auto cb = progress_from(std::move(progress));
  geomhair::strand_set s;
  {
    py::gil_scoped_release nogil;
    const geomhair::head_proxy head;
    const geomhair::ellipsoid_scalp scalp(head);
    s = geomhair::generate_hairstyle(head, scalp, o, cb);
    if (up == "z") geomhair::convert_up_axis(s, 'y', 'z');
  }
  return points_counts(s);
}

py::dict head_proxy_mesh(double spacing) {
  if (!(spacing > 0)) throw py::value_error("spacing must be positive");
  geomhair::mesh_arrays m;
  const geomhair::head_proxy head;
  head.mesh(m.V, m.F, spacing);
  return mesh_dict(std::move(m));
}

py::dict synthetic_scan(const std::string& style, std::uint64_t seed, int strands, const std::string& length,
                        double voxel, py::object progress) {
  geomhair::synthetic_scan_params p;
  p.hair = hair_options(style, seed, strands, length);
  if (!(voxel >= 0)) throw py::value_error("voxel must be >= 0");
  p.scan.voxel = voxel;
  const auto cb = progress_from(std::move(progress));
  geomhair::synthetic_scan s;
  {
    py::gil_scoped_release nogil;
    s = geomhair::make_synthetic_scan(p, cb);
  }
  py::dict d;
  d["ground_truth"] = points_counts(s.ground_truth);
  d["scan"] = mesh_dict(std::move(s.scan));
  d["head"] = mesh_dict(std::move(s.head_mesh));
  d["scalp"] = mesh_dict(std::move(s.scalp_mesh));
  return d;
}

py::dict scan_mesh(py::object strands, py::object head, int densify, double voxel, double strand_radius, double iso,
                   double noise, int holes, std::uint64_t seed, py::object progress) {
  geomhair::strand_set s = strands_from(strands, "strands");
  geomhair::mesh_arrays head_mesh;
  if (!head.is_none()) head_mesh = mesh_from(head, "head");
  if (densify < 0 || densify > 100000) throw py::value_error("densify must be in [0, 100000]");
  if (!(voxel >= 0) || !(strand_radius >= 0) || !(noise >= 0) || !(iso > 0) || holes < 0)
    throw py::value_error("voxel, strand_radius, noise and holes must be >= 0 and iso > 0");
  geomhair::scan_mesh_options o;
  o.voxel = voxel;
  o.strand_radius = strand_radius;
  o.iso_fraction = iso;
  o.noise = noise;
  o.holes = holes;
  o.seed = seed;
  const auto cb = progress_from(std::move(progress));
  geomhair::mesh_arrays out;
  geomhair::scan_mesh_report report;
  {
    py::gil_scoped_release nogil;
    if (densify > 0) {
      geomhair::densify_options d;
      d.per_guide = densify;
      d.seed = seed;
      s = geomhair::densify_strands(s, d);
    }
    geomhair::scan_head sh;
    if (!head.is_none()) sh = geomhair::mesh_scan_head(head_mesh.V, head_mesh.F);
    report = geomhair::make_scan_mesh(s, head.is_none() ? nullptr : &sh, o, out.V, out.F, cb);
  }
  py::dict d = mesh_dict(std::move(out));
  d["strands"] = points_counts(s);
  d["voxel"] = report.voxel;
  d["strand_radius"] = report.strand_radius;
  return d;
}

// ---------------------------------------------------------------------------------------------
// Reconstruction: the CLI's options (recon_run_options.hpp) and the library's run.

std::string reconstruct_help() {
  geomhair_cli::arguments args("reconstruct", {});
  recon_cli::declare_reconstruct_options(args);
  args.set_usage("",
                 "the options of geomhair.reconstruct(scan, output, scalp=None, scale=1.0, progress=None, **options):\n"
                 "option --name-with-dashes is the keyword name_with_dashes; flags take True");
  return args.help_text();
}

py::dict reconstruct(py::object scan, py::object scalp, const std::string& output, double scale,
                     const std::vector<std::string>& tokens, py::object progress) {
  if (output.empty()) throw py::value_error("output (the run's folder) is required");
  if (!(scale > 0)) throw py::value_error("scale must be positive");
  geomhair_cli::arguments args("reconstruct", tokens);
  recon_cli::declare_reconstruct_options(args);
  for (const auto& t : tokens)
    if (t == "--help" || t == "--quiet") throw py::value_error("option " + t + " is not for geomhair.reconstruct");
  args.parse(0, 0);
  geomhair::reconstruct_run_options o = recon_cli::pipeline_run_options(args);
  o.output_dir = output;
  geomhair::mesh_arrays scan_mesh = mesh_from(scan, "scan");
  geomhair::mesh_arrays scalp_mesh;
  if (!scalp.is_none()) scalp_mesh = mesh_from(scalp, "scalp");
  if (scale != 1) {
    scan_mesh.V *= scale;
    scalp_mesh.V *= scale;
  }
  o.settings["scan"] = is_path(scan) ? path_of(scan) : std::string("(arrays)");
  o.settings["scalp_mesh"] = scalp.is_none()  ? std::string()
                             : is_path(scalp) ? path_of(scalp)
                                              : std::string("(arrays)");
  o.settings["scale"] = scale;
  o.settings["from"] = "python";
  const auto cb = progress_from(std::move(progress));
  geomhair::reconstruct_run_result r;
  {
    py::gil_scoped_release nogil;
    r = geomhair::run_reconstruction(scan_mesh, scalp.is_none() ? nullptr : &scalp_mesh, o, cb);
  }
  py::dict d;
  d["stopped"] = r.stopped;
  const py::tuple pc = points_counts(r.strands);
  d["points"] = pc[0];
  d["counts"] = pc[1];
  d["report"] = r.stopped ? py::object(py::none()) : to_python(r.report);
  return d;
}

}  // namespace

PYBIND11_MODULE(_geomhair, m) {
  m.doc() = "geomhair's compiled core (use the geomhair package)";

  // geomhair::error -> geomhair.Error(RuntimeError) with .where and .message; usage errors -> ValueError.
  static py::exception<geomhair::error> error_type(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const geomhair::error& e) {
      py::object exc = py::reinterpret_borrow<py::object>(error_type.ptr())(e.what());
      exc.attr("where") = e.where();
      exc.attr("message") = e.message();
      PyErr_SetObject(error_type.ptr(), exc.ptr());
    } catch (const geomhair_cli::usage_error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  m.def(
      "set_threads",
      [](int n) {
        if (n < 0 || n > 4096) throw py::value_error("threads must be in [0, 4096] (0: all cores)");
        geomhair::set_thread_count(n);
      },
      "n"_a, "Threads of parallel work (0: all cores).");
  m.def("threads", &geomhair::thread_count, "Threads parallel work uses.");

  m.def("read_strands", &read_strands, "path"_a, "points_per_strand"_a = 100);
  m.def("read_strand_set", &read_strand_set, "path"_a, "points_per_strand"_a = 100);
  m.def("write_strands", &write_strands, "path"_a, "points"_a, "counts"_a, py::kw_only(), "thickness"_a = py::none(),
        "transparency"_a = py::none(), "colors"_a = py::none(), "root_uv"_a = py::none(), "up_axis"_a = "",
        "meters_per_unit"_a = 0.0, "ply_binary"_a = true, "ply_point_cloud"_a = false);
  m.def("strand_info", &strand_info, "path"_a);
  m.def(
      "strand_format",
      [](py::object path) {
        return std::string(geomhair::strand_format_name(geomhair::strand_format_from_path(path_of(path))));
      },
      "path"_a, "The strand format a file name's extension names (Error for an unknown one).");
  m.def("evaluate", &evaluate, "pred"_a, "gt"_a, "mm_per_unit"_a = 1.0, py::kw_only(), "bidirectional"_a = false,
        "thresholds"_a = py::none(), "strand_consistency"_a = true, "consistency_strands"_a = 1000,
        "progress"_a = py::none());
  m.def("read_mesh", &read_mesh, "path"_a);
  m.def("write_mesh", &write_mesh, "path"_a, "V"_a, "F"_a, "UV"_a = py::none(), "N"_a = py::none());
  m.def("crest_lines", &crest_lines, "V"_a, "F"_a, py::kw_only(), "min_strength"_a = 1.0, "min_length"_a = 0.01,
        "min_cyclideness"_a = 2.0, "smoothing"_a = 0, "neighbours"_a = py::none(), "fixed_scale"_a = false,
        "progress"_a = py::none());
  m.def("orientations_2d", &orientations_2d, "image"_a, "detector"_a = "ridge");
  m.def("orient2d", &orient2d, "V"_a, "F"_a, py::kw_only(), "views"_a = 54, "size"_a = 512, "detector"_a = "ridge",
        "up"_a = "y", "progress"_a = py::none());
  m.def("skeleton", &skeleton, "image"_a);
  m.def("synth", &synth, "style"_a, "seed"_a, py::kw_only(), "strands"_a = 10000, "length"_a = "medium", "up"_a = "y",
        "progress"_a = py::none());
  m.def("head_proxy_mesh", &head_proxy_mesh, "spacing"_a = 0.003);
  m.def("synthetic_scan", &synthetic_scan, "style"_a = "wavy", "seed"_a = 7, py::kw_only(), "strands"_a = 10000,
        "length"_a = "medium", "voxel"_a = 0.003, "progress"_a = py::none());
  m.def("scan_mesh", &scan_mesh, "strands"_a, py::kw_only(), "head"_a = py::none(), "densify"_a = 0, "voxel"_a = 0.0,
        "strand_radius"_a = 0.0, "iso"_a = 0.3, "noise"_a = 0.0, "holes"_a = 0, "seed"_a = 0,
        "progress"_a = py::none());
  m.def("reconstruct_help", &reconstruct_help);
  m.def("reconstruct", &reconstruct, "scan"_a, "scalp"_a, "output"_a, "scale"_a, "tokens"_a, "progress"_a);
}
