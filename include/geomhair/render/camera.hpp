#pragma once
/// \file camera.hpp
/// Pinhole cameras (OpenCV conventions).
///
/// Camera coordinates: x to the right of the image, y down the image, z forward along the
/// view direction. A world point X has camera coordinates Xc = R (X - C), with R = `rotation`
/// (rows: the camera's right, down and forward axes in world coordinates) and C = `center`.
/// It projects to the image point u = fx Xc.x / Xc.z + cx, v = fy Xc.y / Xc.z + cy, in pixels,
/// where pixel (x, y) covers [x, x + 1) by [y, y + 1) (its centre is (x + 0.5, y + 0.5)).
/// "Depth" everywhere in geomhair's render and image areas is Xc.z (distance along the view
/// axis, not along the ray).

#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../core/math.hpp"

namespace geomhair {

/// A pinhole camera: pose (rotation, center) and intrinsics (fx, fy, cx, cy) for an image of
/// width by height pixels.
struct camera {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< world to camera; rows = right, down, forward
  Eigen::Vector3d center = Eigen::Vector3d::Zero();        ///< camera position in world coordinates
  double fx = 1, fy = 1;                                   ///< focal lengths in pixels
  double cx = 0, cy = 0;                                   ///< principal point in pixels
  int width = 0, height = 0;                               ///< image size in pixels

  /// The view direction (camera +z) in world coordinates.
  Eigen::Vector3d forward() const { return rotation.row(2).transpose(); }
  /// The image's right (camera +x) in world coordinates.
  Eigen::Vector3d right() const { return rotation.row(0).transpose(); }
  /// The image's down (camera +y) in world coordinates.
  Eigen::Vector3d down() const { return rotation.row(1).transpose(); }

  /// Camera coordinates of world point X.
  Eigen::Vector3d to_camera(const Eigen::Vector3d& X) const { return rotation * (X - center); }
  /// World coordinates of camera-space point Xc.
  Eigen::Vector3d to_world(const Eigen::Vector3d& Xc) const { return rotation.transpose() * Xc + center; }

  /// (u, v, depth) of world point X; u, v are meaningful only for depth > 0.
  Eigen::Vector3d project(const Eigen::Vector3d& X) const {
    const Eigen::Vector3d c = to_camera(X);
    return Eigen::Vector3d(fx * c.x() / c.z() + cx, fy * c.y() / c.z() + cy, c.z());
  }
  /// The world point at image point (u, v) and depth `depth`.
  Eigen::Vector3d unproject(double u, double v, double depth) const {
    return to_world(Eigen::Vector3d((u - cx) / fx * depth, (v - cy) / fy * depth, depth));
  }
  /// Unit world-space direction of the ray from the centre through image point (u, v).
  Eigen::Vector3d ray(double u, double v) const {
    return (rotation.transpose() * Eigen::Vector3d((u - cx) / fx, (v - cy) / fy, 1.0)).normalized();
  }

  /// The 3 by 3 intrinsic matrix K = [fx 0 cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d intrinsic_matrix() const {
    Eigen::Matrix3d K;
    K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return K;
  }
  /// The 4 by 4 world-to-camera matrix [R  -R C; 0 0 0 1] (OpenCV extrinsics).
  Eigen::Matrix4d extrinsic_matrix() const {
    Eigen::Matrix4d E = Eigen::Matrix4d::Identity();
    E.topLeftCorner<3, 3>() = rotation;
    E.topRightCorner<3, 1>() = -rotation * center;
    return E;
  }
};

/// A camera at `eye` looking at `target`, with `up` (world) pointing up the image as far as
/// possible, a vertical field of view of `vertical_fov_degrees`, square pixels and the principal
/// point at the image centre. Throws when eye == target, up is parallel to the view direction,
/// or the size or field of view is invalid.
inline camera look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                      double vertical_fov_degrees, int width, int height) {
  if (width <= 0 || height <= 0) throw error("the camera's image size must be positive");
  if (!(vertical_fov_degrees > 0 && vertical_fov_degrees < 179))
    throw error("the camera's field of view must be in (0, 179) degrees");
  const Eigen::Vector3d view = target - eye;
  if (!(view.norm() > 0) || !view.allFinite())
    throw error("cannot place a camera: the data has no finite extent (coordinates too large?)");
  const Eigen::Vector3d forward = view.normalized();
  const Eigen::Vector3d side = forward.cross(up);
  if (!(side.norm() > 1e-12 * up.norm()) || !(up.norm() > 0))
    throw error("cannot place a camera: the up axis is parallel to the view direction");
  const Eigen::Vector3d right = side.normalized();
  const Eigen::Vector3d down = forward.cross(right);
  camera cam;
  cam.rotation.row(0) = right.transpose();
  cam.rotation.row(1) = down.transpose();
  cam.rotation.row(2) = forward.transpose();
  cam.center = eye;
  cam.fy = 0.5 * height / std::tan(0.5 * vertical_fov_degrees * pi / 180.0);
  cam.fx = cam.fy;
  cam.cx = 0.5 * width;
  cam.cy = 0.5 * height;
  cam.width = width;
  cam.height = height;
  return cam;
}

/// The camera as JSON: {"width", "height", "fx", "fy", "cx", "cy", "center": [3],
/// "rotation": [9, row-major world-to-camera]}.
inline json camera_to_json(const camera& cam) {
  json j = json::object();
  j["width"] = cam.width;
  j["height"] = cam.height;
  j["fx"] = cam.fx;
  j["fy"] = cam.fy;
  j["cx"] = cam.cx;
  j["cy"] = cam.cy;
  json c = json::array();
  for (int i = 0; i < 3; ++i) c.push_back(cam.center[i]);
  j["center"] = c;
  json r = json::array();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r.push_back(cam.rotation(i, k));
  j["rotation"] = r;
  return j;
}

/// Reads a camera written by camera_to_json; throws on missing or malformed members.
inline camera camera_from_json(const json& j) {
  camera cam;
  const auto number = [&](const char* key) {
    const double v = j.at(key).as_number();
    if (!std::isfinite(v)) throw error(std::string("camera member ") + key + " is not finite", "camera_from_json");
    return v;
  };
  const double w = number("width"), h = number("height");
  if (!(w >= 1 && h >= 1 && w <= 65536 && h <= 65536 && w == std::floor(w) && h == std::floor(h)))
    throw error("bad camera image size", "camera_from_json");
  cam.width = int(w);
  cam.height = int(h);
  cam.fx = number("fx");
  cam.fy = number("fy");
  cam.cx = number("cx");
  cam.cy = number("cy");
  if (!(cam.fx > 0 && cam.fy > 0)) throw error("focal lengths must be positive", "camera_from_json");
  const json& c = j.at("center");
  const json& r = j.at("rotation");
  if (c.size() != 3 || r.size() != 9) throw error("center needs 3 and rotation 9 numbers", "camera_from_json");
  for (int i = 0; i < 3; ++i) cam.center[i] = c[std::size_t(i)].as_number();
  for (int i = 0; i < 9; ++i) cam.rotation(i / 3, i % 3) = r[std::size_t(i)].as_number();
  if (!cam.center.allFinite() || !cam.rotation.allFinite() ||
      !(cam.rotation * cam.rotation.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6))
    throw error("rotation is not orthonormal", "camera_from_json");
  return cam;
}

}  // namespace geomhair
