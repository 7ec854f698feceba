// Triangle meshes for the dataset renderer: OBJ loading and normalisation.
#ifndef HDP_TOOLS_MESH_HPP
#define HDP_TOOLS_MESH_HPP

#include <array>
#include <cstdint>
#include <string>
#include <vector>

// The shared geometry of the dataset builder and the sim.
namespace hdp_geometry {

struct mesh {
    std::vector<float> v;      // [nv][3] vertices
    std::vector<uint32_t> tri; // [nt][3] vertex indices
};

// Parses OBJ text (faces of any size fan-triangulated by tinyobjloader,
// negative indices, missing normals and materials are fine). Returns "" and
// fills m, or an error message: a malformed vertex line (non-numeric, NaN,
// infinite, fewer than 3 coordinates), a face index outside the vertices,
// or a mesh without triangles.
std::string load_obj_text(const std::string &text, mesh &m);

// Reads a file and parses it; the error names the file.
std::string load_obj_file(const std::string &path, mesh &m);

// p' = R p for every vertex (R [9] row-major).
void mesh_rotate(mesh &m, const std::array<double, 9> &R);

// Axis-aligned bounds: lo[3], hi[3].
void mesh_bounds(const mesh &m, double lo[3], double hi[3]);

// Scales each axis so the bounds measure size[3] (a zero entry keeps that
// axis' extent), then uniformly so the largest extent is max_extent_m (0:
// no uniform scale, the sizes stay metric), and moves the bounds' bottom
// centre to the origin (the object stands on z = 0).
void mesh_normalise(mesh &m, const double size[3], double max_extent_m);

} // namespace hdp_geometry

#endif
