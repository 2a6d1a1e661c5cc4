// The adapter headers compile as C++17 (the library's minimum), with the build's warning flags:
// the umbrella check does not see them because nothing in geomhair includes them. Also a smoke
// run: the OpenMesh and CGAL copies of an icosphere have the one-rings of HalfedgeMesh.

#include <geomhair/mesh/adapters/cgal_surface_mesh.hpp>
#include <geomhair/mesh/adapters/openmesh.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/one_ring.hpp>
#include <geomhair/mesh/primitives.hpp>

#include <cstdio>
#include <vector>

static_assert(__cplusplus < 202002L, "this check must compile as C++17");
static_assert(geomhair::is_halfedge_mesh_v<geomhair::openmesh_triangle_mesh>, "OpenMesh adapter");
static_assert(geomhair::is_halfedge_mesh_v<geomhair::cgal_surface_mesh>, "CGAL adapter");

template <class Mesh>
static std::vector<std::vector<std::size_t>> rings(const Mesh& m) {
  std::vector<std::vector<std::size_t>> out(geomhair::halfedge_mesh_traits<Mesh>::num_vertices(m));
  for (std::size_t v = 0; v < out.size(); ++v) geomhair::one_ring(m, v, out[v]);
  return out;
}

int main() {
  const auto ico = geomhair::icosphere(2);
  const geomhair::HalfedgeMesh ours(ico.V, ico.F);
  const auto expected = rings(ours);
  const bool same = rings(geomhair::openmesh_from_arrays(ours.V(), ours.F())) == expected &&
                    rings(geomhair::surface_mesh_from_arrays(ours.V(), ours.F())) == expected;
  std::printf("adapters as C++17: one-rings %s\n", same ? "identical" : "DIFFER");
  return same ? 0 : 1;
}
