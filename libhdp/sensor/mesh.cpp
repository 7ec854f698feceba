// OBJ loading through tinyobjloader, with the checks it does not make.
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>

#include "mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace hdp_geometry {

namespace {

// tinyobjloader reads "nan", junk and missing coordinates as 0 without a
// word, so vertex lines are checked here first. (Faces of fewer than three
// vertices, which real files have, are degenerate and simply add nothing.)
std::string check_lines(const std::string &text)
{
    std::string lines = text;
    std::replace(lines.begin(), lines.end(), '\r', '\n'); // a CR ends a line for tinyobjloader too
    std::istringstream in(lines);
    std::string line;
    for (size_t no = 1; std::getline(in, line); no++) {
        line.erase(0, line.find_first_not_of(" \t")); // tinyobjloader skips leading blanks too
        if (line.compare(0, 3, "vw ") == 0 || line.compare(0, 3, "vw\t") == 0) // its joint ids overflow int
            return "line " + std::to_string(no) + ": vertex weights (vw) are not read";
        if (line.size() < 2 || line[0] != 'v' || (line[1] != ' ' && line[1] != '\t'))
            continue;
        std::istringstream toks(line.substr(2));
        std::vector<std::string> t;
        for (std::string s; toks >> s;)
            t.push_back(s);
        if (t.size() < 3)
            return "line " + std::to_string(no) + ": vertex with fewer than 3 coordinates";
        for (size_t k = 0; k < 3; k++) {
            char *end = nullptr;
            double x = std::strtod(t[k].c_str(), &end);
            if (!end || *end != '\0' || !std::isfinite(float(x))) // the mesh keeps floats
                return "line " + std::to_string(no) + ": bad vertex coordinate '" + t[k] + "'";
        }
    }
    return "";
}

std::string collect(const tinyobj::ObjReader &r, mesh &m)
{
    const tinyobj::attrib_t &a = r.GetAttrib();
    // check_lines reads numbers as strtod does; tinyobjloader has its own
    // parser ("0e444" is 0 to strtod, 0 * 10^444 = NaN to it): what it read
    // is what the mesh keeps, so that is checked too.
    for (size_t i = 0; i < a.vertices.size(); i++)
        if (!std::isfinite(a.vertices[i]))
            return "vertex " + std::to_string(i / 3 + 1) + ": a coordinate is not finite as read";
    m.v.assign(a.vertices.begin(), a.vertices.end());
    const size_t nv = m.v.size() / 3;
    m.tri.clear();
    for (const tinyobj::shape_t &s : r.GetShapes()) {
        size_t at = 0;
        for (unsigned char fv : s.mesh.num_face_vertices) {
            for (size_t k = 0; k < fv; k++) {
                int idx = s.mesh.indices[at + k].vertex_index;
                if (idx < 0 || size_t(idx) >= nv)
                    return "face index " + std::to_string(idx + 1) + " outside the " + std::to_string(nv) +
                           " vertices";
            }
            for (size_t k = 1; k + 1 < fv; k++) // a fan, for faces left untriangulated
                for (size_t c : {size_t(0), k, k + 1})
                    m.tri.push_back(uint32_t(s.mesh.indices[at + c].vertex_index));
            at += fv;
        }
    }
    if (m.tri.empty())
        return "no triangles";
    return "";
}

} // namespace

std::string load_obj_text(const std::string &text, mesh &m)
{
    std::string err = check_lines(text);
    if (!err.empty())
        return err;
    tinyobj::ObjReaderConfig cfg;
    cfg.triangulate = true;
    cfg.vertex_color = false;
    tinyobj::ObjReader r; // a fresh reader: a reused one keeps old shapes
    if (!r.ParseFromString(text, "", cfg)) {
        std::string e = r.Error();
        e.erase(std::remove(e.begin(), e.end(), '\n'), e.end());
        return "OBJ parse error: " + e;
    }
    return collect(r, m);
}

std::string load_obj_file(const std::string &path, mesh &m)
{
    std::ifstream f(path, std::ios::binary);
    if (!f)
        return path + ": cannot open";
    std::ostringstream ss;
    ss << f.rdbuf();
    std::string err = load_obj_text(ss.str(), m);
    return err.empty() ? err : path + ": " + err;
}

void mesh_rotate(mesh &m, const std::array<double, 9> &R)
{
    for (size_t i = 0; i < m.v.size(); i += 3) {
        double p[3] = {m.v[i], m.v[i + 1], m.v[i + 2]};
        for (int r = 0; r < 3; r++)
            m.v[i + size_t(r)] = float(R[size_t(3 * r)] * p[0] + R[size_t(3 * r + 1)] * p[1] + R[size_t(3 * r + 2)] * p[2]);
    }
}

void mesh_bounds(const mesh &m, double lo[3], double hi[3])
{
    for (int a = 0; a < 3; a++)
        lo[a] = HUGE_VAL, hi[a] = -HUGE_VAL;
    for (uint32_t i : m.tri) // vertices no face uses do not count
        for (int a = 0; a < 3; a++) {
            lo[a] = std::min(lo[a], double(m.v[3 * size_t(i) + size_t(a)]));
            hi[a] = std::max(hi[a], double(m.v[3 * size_t(i) + size_t(a)]));
        }
}

void mesh_normalise(mesh &m, const double size[3], double max_extent_m)
{
    double lo[3], hi[3], s[3], largest = 0.0;
    mesh_bounds(m, lo, hi);
    for (int a = 0; a < 3; a++) {
        double ext = hi[a] - lo[a];
        s[a] = (size[a] > 0.0 && ext > 0.0) ? size[a] / ext : 1.0;
        largest = std::max(largest, ext * s[a]);
    }
    double u = largest > 0.0 && max_extent_m > 0.0 ? max_extent_m / largest : 1.0;
    const double base[3] = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), lo[2]};
    for (size_t i = 0; i < m.v.size(); i++) {
        size_t a = i % 3;
        m.v[i] = float((double(m.v[i]) - base[a]) * s[a] * u);
    }
}

} // namespace hdp_geometry
