// Test helper: partial views of real Sweet Home 3D models, rendered in-process
// with the dataset builder's code (tools/dataset).
#ifndef HDP_TESTS_REAL_VIEWS_HPP
#define HDP_TESTS_REAL_VIEWS_HPP

#include <string>
#include <vector>

#include "bvh.hpp"
#include "catalog.hpp"
#include "mesh.hpp"
#include "views.hpp"

inline const char *const furniture_dir = "/usr/share/sweethome3d/furniture";

// Archives of the Debian package; empty when it is not installed.
inline std::vector<std::string> furniture_archives()
{
    std::vector<std::string> out;
    for (const char *a : {"BlendSwap-CC-0.sh3f", "BlendSwap-CC-BY.sh3f", "KatorLegaz.sh3f", "Reallusion.sh3f", "Scopia.sh3f"}) {
        std::string p = std::string(furniture_dir) + "/" + a;
        if (FILE *f = std::fopen(p.c_str(), "rb")) {
            std::fclose(f);
            out.push_back(p);
        }
    }
    return out;
}

// The first catalogue model whose name is exactly name, loaded and normalised as the builder does.
inline std::string load_real_model(const std::string &name, hdp_geometry::mesh &m, std::string *source = nullptr)
{
    for (const std::string &a : furniture_archives()) {
        std::vector<hdp_geometry::model_entry> models;
        if (!hdp_geometry::read_catalog(a, models).empty())
            continue;
        for (const hdp_geometry::model_entry &e : models) {
            if (e.name != name)
                continue;
            std::string text, err = hdp_geometry::read_archive_file(a, e.model, text);
            if (err.empty())
                err = hdp_geometry::load_obj_text(text, m);
            if (!err.empty())
                return err;
            hdp_geometry::mesh_rotate(m, e.rotation);
            hdp_geometry::mesh_rotate(m, {{1, 0, 0, 0, 0, -1, 0, 1, 0}});
            hdp_geometry::mesh_normalise(m, e.size_m, 0.3);
            if (source)
                *source = a + ":" + e.model;
            return "";
        }
    }
    return "no model named " + name;
}

// n views of a real model (points in the camera frame, metres).
inline std::vector<std::vector<float>> real_views(const std::string &name, unsigned n, uint64_t seed)
{
    std::vector<std::vector<float>> out;
    hdp_geometry::mesh m;
    if (!load_real_model(name, m).empty())
        return out;
    double lo[3], hi[3];
    hdp_geometry::mesh_bounds(m, lo, hi);
    hdp_geometry::bvh tree(m);
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    cam.seed = seed;
    view_ranges r;
    for (unsigned j = 0; j < n; j++) {
        std::vector<float> xyz;
        render_view(cam, tree, hi[2] - lo[2], pick_viewpoint(r, seed, 7, j, n), j, xyz);
        out.push_back(xyz);
    }
    return out;
}

#endif
