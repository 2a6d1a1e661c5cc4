#pragma once
/// \file mesh.hpp
/// The mesh area: the half-edge mesh concept, the built-in mesh, adapters, IO and utilities.

#include "mesh/halfedge_mesh_concept.hpp"
