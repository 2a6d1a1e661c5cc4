#pragma once
/// \file mesh.hpp
/// The mesh area: the half-edge mesh concept, the built-in mesh, IO and utilities.
/// (The OpenMesh and CGAL adapters in mesh/adapters/ are not included here: include them
/// yourself when you use those libraries.)

#include "mesh/aabb_tree.hpp"
#include "mesh/boundary_loops.hpp"
#include "mesh/bounding_box.hpp"
#include "mesh/connected_components.hpp"
#include "mesh/face_areas.hpp"
#include "mesh/halfedge_mesh.hpp"
#include "mesh/halfedge_mesh_concept.hpp"
#include "mesh/mesh_arrays.hpp"
#include "mesh/mhclo.hpp"
#include "mesh/obj.hpp"
#include "mesh/off.hpp"
#include "mesh/one_ring.hpp"
#include "mesh/oriented_points_ply.hpp"
#include "mesh/ply.hpp"
#include "mesh/ply_mesh.hpp"
#include "mesh/polygons.hpp"
#include "mesh/primitives.hpp"
#include "mesh/read_mesh.hpp"
#include "mesh/repair_triangle_soup.hpp"
#include "mesh/sample_surface.hpp"
#include "mesh/vertex_normals.hpp"
