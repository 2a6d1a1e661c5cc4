#pragma once
/// \file render.hpp
/// The render area: images and PNG IO, pinhole cameras and view rigs, a watertight triangle
/// rasterizer (depth, face id, barycentric and normal buffers), head-light shading and a line
/// rasterizer with depth test.

#include "render/camera.hpp"
#include "render/image.hpp"
#include "render/lines.hpp"
#include "render/png.hpp"
#include "render/rasterize.hpp"
#include "render/shading.hpp"
#include "render/view_rig.hpp"
