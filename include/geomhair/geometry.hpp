#pragma once
/// \file geometry.hpp
/// The geometry area: local polynomial (Monge jet) fitting, principal curvatures, principal
/// directions and their derivatives (extremality coefficients) at the vertices of any mesh
/// that models the half-edge mesh concept.

#include "geometry/canonical_mesh.hpp"
#include "geometry/monge_jet.hpp"
#include "geometry/vertex_curvatures.hpp"
