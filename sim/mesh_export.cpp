// Exports the sim's objects (sim/objects.tsv) from the sweethome3d-furniture
// archives to binary STL at table-top scale, reusing the dataset builder's
// catalogue, OBJ loader and normalisation (libhdp/sensor, the shared geometry), and writes the
// inventory the sim loads: name, label, stl path, size x y z (metres).
//   mesh_export OBJECTS_TSV FURNITURE_DIR OUT_DIR
#include "catalog.hpp"
#include "mesh.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace hdp_geometry; // mesh, bvh, the catalogue (libhdp/sensor)

namespace {

struct wanted {
    std::string name, label, archive, catalogue;
    double extent;
};

std::string read_wanted(const std::string &path, std::vector<wanted> &out)
{
    std::ifstream in(path);
    if (!in)
        return "cannot read " + path;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#')
            continue;
        std::istringstream s(line);
        wanted w;
        s >> w.name >> w.label >> w.archive;
        std::string rest, word;
        std::vector<std::string> words;
        while (s >> word)
            words.push_back(word);
        if (words.size() < 2)
            return path + ": bad line: " + line;
        w.extent = std::atof(words.back().c_str());
        words.pop_back();
        for (size_t i = 0; i < words.size(); i++)
            w.catalogue += (i ? " " : "") + words[i];
        if (!(w.extent > 0.01 && w.extent < 0.5))
            return path + ": bad extent: " + line;
        out.push_back(w);
    }
    return "";
}

// Merges vertices closer than cell_m (vertex clustering), dropping collapsed
// triangles: keeps mj_ray and the convex hull cheap.
void decimate(mesh &m, double cell_m)
{
    std::map<std::array<long, 3>, uint32_t> cell_of;
    std::vector<float> v;
    std::vector<uint32_t> remap(m.v.size() / 3);
    for (size_t i = 0; i < remap.size(); i++) {
        std::array<long, 3> k;
        for (int a = 0; a < 3; a++)
            k[a] = std::lround(m.v[3 * i + a] / cell_m);
        auto it = cell_of.find(k);
        if (it == cell_of.end()) {
            it = cell_of.emplace(k, uint32_t(v.size() / 3)).first;
            for (int a = 0; a < 3; a++)
                v.push_back(m.v[3 * i + a]);
        }
        remap[i] = it->second;
    }
    std::vector<uint32_t> tri;
    for (size_t t = 0; t + 2 < m.tri.size(); t += 3) {
        uint32_t a = remap[m.tri[t]], b = remap[m.tri[t + 1]], c = remap[m.tri[t + 2]];
        if (a != b && b != c && a != c)
            tri.insert(tri.end(), {a, b, c});
    }
    m.v.swap(v);
    m.tri.swap(tri);
}

std::string write_stl(const std::string &path, const mesh &m)
{
    std::FILE *f = std::fopen(path.c_str(), "wb");
    if (!f)
        return "cannot write " + path;
    char header[80] = "libhdp sim object";
    uint32_t n = uint32_t(m.tri.size() / 3);
    std::fwrite(header, 1, 80, f);
    std::fwrite(&n, 4, 1, f);
    for (uint32_t t = 0; t < n; t++) {
        float rec[12] = {0, 0, 0};
        for (int k = 0; k < 3; k++)
            for (int a = 0; a < 3; a++)
                rec[3 + 3 * k + a] = m.v[3 * m.tri[3 * t + k] + a];
        uint16_t attr = 0;
        std::fwrite(rec, 4, 12, f);
        std::fwrite(&attr, 2, 1, f);
    }
    return std::fclose(f) == 0 ? "" : "cannot write " + path;
}

std::string export_one(const wanted &w, const std::string &dir, const std::string &out_dir, std::ostream &inv)
{
    std::vector<model_entry> models;
    std::string err = read_catalog(dir + "/" + w.archive, models);
    if (!err.empty())
        return err;
    for (const model_entry &e : models) {
        if (e.name != w.catalogue)
            continue;
        std::string text;
        if (!(err = read_archive_file(e.archive, e.model, text)).empty())
            return err;
        mesh m;
        if (!(err = load_obj_text(text, m)).empty())
            return e.model + ": " + err;
        mesh_rotate(m, e.rotation);
        mesh_rotate(m, {1, 0, 0, 0, 0, -1, 0, 1, 0}); // Sweet Home 3D is y-up; the sim is z-up
        mesh_normalise(m, e.size_m, w.extent);
        decimate(m, 0.002);
        double lo[3], hi[3];
        mesh_bounds(m, lo, hi);
        std::string stl = out_dir + "/" + w.name + ".stl";
        if (!(err = write_stl(stl, m)).empty())
            return err;
        inv << w.name << '\t' << w.label << '\t' << stl;
        for (int a = 0; a < 3; a++)
            inv << '\t' << hi[a] - lo[a];
        inv << '\t' << e.creator << '\t' << e.licence << '\n';
        return "";
    }
    return w.archive + ": no model named " + w.catalogue;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc != 4) {
        std::fprintf(stderr, "usage: %s OBJECTS_TSV FURNITURE_DIR OUT_DIR\n", argv[0]);
        return 2;
    }
    std::vector<wanted> ws;
    std::string err = read_wanted(argv[1], ws);
    std::ostringstream inv;
    for (size_t i = 0; err.empty() && i < ws.size(); i++)
        err = export_one(ws[i], argv[2], argv[3], inv);
    if (!err.empty()) {
        std::fprintf(stderr, "mesh_export: %s\n", err.c_str());
        return 1;
    }
    std::ofstream out(std::string(argv[3]) + "/inventory.tsv");
    out << "# name\tlabel\tstl\tsize_x_m\tsize_y_m\tsize_z_m\tcreator\tlicence\n" << inv.str();
    return out ? 0 : 1;
}
