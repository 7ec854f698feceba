// Seeds for fuzz_obj: OBJ texts of a tetrahedron and a cube (quads, negative
// indices, normals, texture coordinates, groups, a material reference) that
// load_obj_text accepts; the generator checks each before writing it.
#include <cstdio>
#include <string>

#include "fuzz_file.h"
#include "mesh.hpp"

using namespace hdp_geometry; // mesh, bvh, the catalogue (libhdp/sensor)

static const char *const texts[][2] = {
    {"tetra", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"},
    {"cube-quads", "# cube\no cube\nv -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\n"
                   "v 1 1 1\nv -1 1 1\nvn 0 0 1\nvt 0 0\nvt 1 0\nvt 1 1\ng side\nusemtl wood\n"
                   "f 1/1/1 2/2/1 3/3/1 4/1/1\nf 5//1 6//1 7//1 8//1\nf 1 2 6 5\nf 4 3 7 8\n"},
    {"negative", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 1 1 1\nf -4 -3 -1\n"},
};

int main(int argc, char **argv)
{
    if (argc != 2) {
        std::fprintf(stderr, "usage: gen_obj DIR\n");
        return 2;
    }
    for (const auto &t : texts) {
        mesh m;
        std::string err = load_obj_text(t[1], m);
        if (!err.empty()) {
            std::fprintf(stderr, "gen_obj: %s: %s\n", t[0], err.c_str());
            return 1;
        }
        seed_write(argv[1], t[0], t[1], std::string(t[1]).size());
    }
    return 0;
}
