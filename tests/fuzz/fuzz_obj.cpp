// libFuzzer target: the OBJ reader of the dataset tools (load_obj_text,
// libhdp/sensor/mesh.hpp, tinyobjloader plus its checks). Input: OBJ text.
// Checks: an accepted mesh has finite vertices and in-range triangles.
#include <cmath>
#include <cstdlib>
#include <string>

#include "mesh.hpp"

using namespace hdp_geometry; // mesh, bvh, the catalogue (libhdp/sensor)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > (1u << 16))
        return 0;
    mesh m;
    std::string err = load_obj_text(std::string(reinterpret_cast<const char *>(data), size), m);
    if (!err.empty())
        return 0;
    if (m.v.size() % 3 != 0 || m.tri.empty() || m.tri.size() % 3 != 0)
        abort();
    for (float x : m.v)
        if (!std::isfinite(x))
            abort();
    for (uint32_t t : m.tri)
        if (t >= m.v.size() / 3)
            abort();
    return 0;
}
