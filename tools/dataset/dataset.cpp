// hdp-dataset: partial depth views of real meshes -> binary PCD files + manifest.
// See docs/dataset.md. Deterministic for a seed (and any --jobs).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "bvh.hpp"
#include "catalog.hpp"
#include "hdp/features.h"
#include "mesh.hpp"
#include "tsv.hpp"
#include "views.hpp"

using namespace hdp_geometry; // mesh, bvh, the catalogue (libhdp/sensor)

namespace fs = std::filesystem;

namespace {

struct options {
    std::string furniture_dir = "/usr/share/sweethome3d/furniture";
    std::string classes_tsv = "tools/dataset/classes.tsv";
    std::string mesh_manifest; // user meshes instead of the catalogue
    std::string out = "data/views";
    std::set<std::string> only; // restrict to these classes
    uint32_t views = 12, max_instances = 0, min_instances = 4, jobs = 2, min_points = 30;
    uint64_t seed = 1;
    double object_size_m = 0.3; // normalised: the largest extent of every object
    bool metric = false;        // --size metric: the catalogue's own dimensions
    bool z_up = false; // user meshes: z is up (default: y up, as OBJ usually is)
    view_ranges ranges;
    hdp_depth_camera cam;
};

struct instance {
    std::string cls, id;
    model_entry src;       // catalogue models
    std::string mesh_path; // user meshes
};

struct result {
    std::vector<std::string> rows; // manifest rows
    std::vector<std::string> files;
    std::string error;
};

void usage()
{
    std::fprintf(stderr,
                 "usage: hdp-dataset [--out DIR] [--views N] [--seed S] [--jobs J] [--classes-tsv F]\n"
                 "         [--furniture-dir D] [--only c1,c2] [--max-instances N] [--min-instances N]\n"
                 "         [--size normalised|metric] [--object-size M] [--distance LO:HI] [--elevation LO:HI]\n"
                 "         [--resolution WxH] [--mesh-manifest F [--up y|z]]\n"
                 "  --size normalised (default): every object scaled so its largest extent is --object-size\n"
                 "  --size metric: the catalogue's width/depth/height (user meshes: metres as they are);\n"
                 "                 objects whose bounding sphere leaves the view at the nearest distance are left out\n");
}

bool parse_pair(const char *s, char sep, double &a, double &b)
{
    char *end = nullptr;
    a = std::strtod(s, &end);
    if (!end || *end != sep)
        return false;
    b = std::strtod(end + 1, &end);
    return end && *end == '\0';
}

// --size metric: the largest bounding-sphere radius (metres) of an object that
// stays whole in the view and beyond the sensor's minimum range from every
// viewpoint; the camera looks at the object's centre, nearest at dist_lo_m.
double max_radius_m(const options &o)
{
    const double half_h = 0.5 * o.cam.hfov_rad;
    const double half_v = std::atan(std::tan(half_h) * double(o.cam.height_px) / double(o.cam.width_px));
    const double d = o.ranges.dist_lo_m;
    return std::min(d * std::sin(std::min(half_h, half_v)), d - o.cam.min_range_m);
}

// "" when an object of these dimensions (metres) fits, else why not.
std::string too_large(const options &o, const double size_m[3])
{
    const double diag = std::sqrt(size_m[0] * size_m[0] + size_m[1] * size_m[1] + size_m[2] * size_m[2]);
    if (!(size_m[0] > 0 && size_m[1] > 0 && size_m[2] > 0))
        return "no catalogue dimensions for --size metric";
    if (diag <= 2 * max_radius_m(o))
        return "";
    char why[160];
    std::snprintf(why, sizeof why, "too large for --size metric: diagonal %.2f m > %.2f m (%.0fx%.0fx%.0f cm)", diag,
                  2 * max_radius_m(o), 100 * size_m[0], 100 * size_m[1], 100 * size_m[2]);
    return why;
}

// "" or why the options are refused.
std::string parse_args(int argc, char **argv, options &o)
{
    hdp_depth_camera_default(&o.cam);
    bool object_size_given = false;
    for (int i = 1; i < argc; i++) {
        std::string a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : nullptr;
        if (!v)
            return a + " needs a value";
        double lo, hi;
        if (a == "--out") o.out = v;
        else if (a == "--views") o.views = uint32_t(std::atoi(v));
        else if (a == "--seed") o.seed = std::strtoull(v, nullptr, 10);
        else if (a == "--jobs") o.jobs = uint32_t(std::max(1, std::atoi(v)));
        else if (a == "--classes-tsv") o.classes_tsv = v;
        else if (a == "--furniture-dir") o.furniture_dir = v;
        else if (a == "--mesh-manifest") o.mesh_manifest = v;
        else if (a == "--up") o.z_up = std::string(v) == "z";
        else if (a == "--max-instances") o.max_instances = uint32_t(std::atoi(v));
        else if (a == "--min-instances") o.min_instances = uint32_t(std::atoi(v));
        else if (a == "--object-size") o.object_size_m = std::atof(v), object_size_given = true;
        else if (a == "--size" && (std::string(v) == "normalised" || std::string(v) == "metric"))
            o.metric = std::string(v) == "metric";
        else if (a == "--only") {
            std::istringstream in(v);
            for (std::string c; std::getline(in, c, ',');)
                o.only.insert(c);
        } else if (a == "--distance" && parse_pair(v, ':', lo, hi)) o.ranges.dist_lo_m = lo, o.ranges.dist_hi_m = hi;
        else if (a == "--elevation" && parse_pair(v, ':', lo, hi)) o.ranges.elev_lo_deg = lo, o.ranges.elev_hi_deg = hi;
        else if (a == "--resolution" && parse_pair(v, 'x', lo, hi)) o.cam.width_px = uint32_t(lo), o.cam.height_px = uint32_t(hi);
        else return "unknown option or bad value: " + a + " " + v;
        i++;
    }
    o.cam.seed = o.seed;
    if (o.metric && object_size_given)
        return "--object-size applies to --size normalised only (metric keeps each model's dimensions)";
    if (o.views == 0 || !(o.object_size_m > 0))
        return "--views and --object-size must be positive";
    if (!(o.ranges.dist_lo_m > 0) || o.ranges.dist_hi_m < o.ranges.dist_lo_m)
        return "--distance needs 0 < LO <= HI";
    if (hdp_depth_camera_check(&o.cam) != HDP_DEPTH_OK)
        return "bad camera (--resolution)";
    if (o.metric && max_radius_m(o) <= 0)
        return "--size metric: at the nearest --distance nothing fits the view beyond the sensor's minimum range";
    return "";
}

std::string clean(std::string s)
{
    std::replace(s.begin(), s.end(), '\t', ' ');
    std::replace(s.begin(), s.end(), '\n', ' ');
    return s;
}

// Catalogue models that the mapping keeps, in archive and catalogue order.
// With --size metric, models too large for the view go to too_big ("what\twhy" rows).
std::string collect_catalog(const options &o, std::vector<instance> &out, std::vector<std::string> &skipped,
                            std::vector<std::string> &too_big)
{
    class_map map;
    std::string err = read_class_map(o.classes_tsv, map);
    if (!err.empty())
        return err;
    std::vector<std::string> archives;
    std::error_code ec;
    for (const auto &e : fs::directory_iterator(o.furniture_dir, ec))
        if (e.path().extension() == ".sh3f")
            archives.push_back(e.path().string());
    if (archives.empty())
        return o.furniture_dir + ": no .sh3f archives (install the Debian package sweethome3d-furniture: make deps)";
    std::sort(archives.begin(), archives.end());
    for (const std::string &a : archives) {
        std::vector<model_entry> models;
        err = read_catalog(a, models);
        if (!err.empty()) {
            skipped.push_back(err);
            continue;
        }
        for (const model_entry &m : models) {
            std::string cls = m.door_or_window ? "" : map.classify(m.name);
            if (cls.empty() || !(o.only.empty() || o.only.count(cls)))
                continue;
            const std::string why = o.metric ? too_large(o, m.size_m) : "";
            if (why.empty())
                out.push_back(instance{cls, "", m, ""});
            else
                too_big.push_back(cls + ":" + clean(m.name) + "\t" + why);
        }
    }
    return "";
}

// User meshes: a TSV with columns class, instance, path (relative to it), and optional creator, licence.
std::string collect_user(const options &o, std::vector<instance> &out)
{
    tsv t;
    std::string err = read_tsv(o.mesh_manifest, t);
    if (!err.empty())
        return err;
    int c = t.column("class"), i = t.column("instance"), p = t.column("path");
    int cr = t.column("creator"), li = t.column("licence");
    if (c < 0 || i < 0 || p < 0)
        return o.mesh_manifest + ": needs columns class, instance, path";
    for (const auto &r : t.rows) {
        instance in;
        in.cls = r[size_t(c)];
        in.id = r[size_t(i)];
        in.mesh_path = fs::path(r[size_t(p)]).is_absolute() ? r[size_t(p)] : dir_of(o.mesh_manifest) + "/" + r[size_t(p)];
        in.src.model = r[size_t(p)];
        in.src.name = in.id;
        in.src.creator = cr >= 0 ? r[size_t(cr)] : "";
        in.src.licence = li >= 0 ? r[size_t(li)] : "";
        if (o.only.empty() || o.only.count(in.cls))
            out.push_back(in);
    }
    return "";
}

// The fewest good instances a kept class needs (--max-instances may cap it).
uint32_t min_kept(const options &o)
{
    if (!o.mesh_manifest.empty())
        return 1; // user classes are taken as given
    return o.max_instances ? std::min(o.min_instances, o.max_instances) : o.min_instances;
}

// Instance ids <class>_<NNN> in catalogue order; classes with fewer than
// --min-instances candidates go, then at most --max-instances per class stay.
void assign_ids(const options &o, std::vector<instance> &all, std::vector<std::string> &dropped)
{
    std::map<std::string, uint32_t> candidates, seen;
    for (const instance &in : all)
        candidates[in.cls]++;
    for (const auto &c : candidates)
        if (o.mesh_manifest.empty() && c.second < o.min_instances)
            dropped.push_back(c.first + "\tclass " + c.first + " has fewer than " + std::to_string(o.min_instances) +
                              " instances (" + std::to_string(c.second) + ")");
    std::vector<instance> kept;
    for (instance &in : all) {
        if (o.mesh_manifest.empty() && candidates[in.cls] < o.min_instances)
            continue;
        uint32_t k = seen[in.cls]++;
        if (o.max_instances && k >= o.max_instances)
            continue;
        if (in.id.empty()) {
            char buf[16];
            std::snprintf(buf, sizeof buf, "_%03u", k);
            in.id = in.cls + buf;
        }
        kept.push_back(in);
    }
    all.swap(kept);
}

// Y-up (Sweet Home 3D, OBJ) to this tool's z-up frame: (x, y, z) -> (x, -z, y).
const std::array<double, 9> y_up_to_z_up{{1, 0, 0, 0, 0, -1, 0, 1, 0}};

std::string load_instance_mesh(const options &o, const instance &in, mesh &m)
{
    std::string err;
    if (!in.mesh_path.empty()) {
        err = load_obj_file(in.mesh_path, m);
        if (err.empty() && !o.z_up)
            mesh_rotate(m, y_up_to_z_up);
        if (err.empty())
            mesh_normalise(m, std::array<double, 3>{{0, 0, 0}}.data(), o.metric ? 0.0 : o.object_size_m);
        if (err.empty() && o.metric) { // user meshes: metres as they are
            double lo[3], hi[3];
            mesh_bounds(m, lo, hi);
            const double size[3] = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
            err = too_large(o, size);
            if (!err.empty())
                err = in.mesh_path + ": " + err;
        }
        return err;
    }
    std::string text;
    err = read_archive_file(in.src.archive, in.src.model, text);
    if (err.empty())
        err = load_obj_text(text, m);
    if (!err.empty())
        return in.src.archive + ":" + in.src.model + ": " + err;
    mesh_rotate(m, in.src.rotation);
    mesh_rotate(m, y_up_to_z_up);
    mesh_normalise(m, in.src.size_m, o.metric ? 0.0 : o.object_size_m);
    return "";
}

result build_instance(const options &o, const instance &in)
{
    result r;
    mesh m;
    r.error = load_instance_mesh(o, in, m);
    if (!r.error.empty())
        return r;
    double lo[3], hi[3];
    mesh_bounds(m, lo, hi);
    bvh tree(m);
    const std::string dir = o.out + "/views/" + in.cls;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) {
        r.error = dir + ": " + ec.message();
        return r;
    }
    const uint64_t key = string_key(in.id);
    std::vector<float> xyz;
    for (uint32_t j = 0; j < o.views; j++) {
        viewpoint vp = pick_viewpoint(o.ranges, o.seed, key, j, o.views);
        render_view(o.cam, tree, hi[2] - lo[2], vp, key ^ j, xyz);
        if (xyz.size() / 3 < o.min_points)
            continue;
        char vid[16];
        std::snprintf(vid, sizeof vid, "_v%02u", j);
        const std::string view_id = in.id + vid, rel = "views/" + in.cls + "/" + view_id + ".pcd";
        hdp_cloud c{xyz.data(), nullptr, xyz.size() / 3, {0, 0, 0}};
        hdp_feat_status st = hdp_pcd_write((o.out + "/" + rel).c_str(), &c, 1);
        if (st != HDP_FEAT_OK) {
            r.error = o.out + "/" + rel + ": " + hdp_feat_status_str(st);
            return r;
        }
        r.files.push_back(o.out + "/" + rel);
        char geo[96];
        std::snprintf(geo, sizeof geo, "%.2f\t%.2f\t%.3f\t%zu", vp.azimuth_deg, vp.elevation_deg, vp.distance_m,
                      xyz.size() / 3);
        const std::string source = in.mesh_path.empty()
                                       ? fs::path(in.src.archive).filename().string() + ":" + in.src.model
                                       : in.src.model;
        r.rows.push_back(view_id + "\t" + rel + "\t" + in.id + "\t" + in.cls + "\t" + geo + "\t" + clean(source) +
                         "\t" + clean(in.src.name) + "\t" + clean(in.src.creator) + "\t" + clean(in.src.licence));
    }
    if (r.rows.empty())
        r.error = in.id + ": no view has " + std::to_string(o.min_points) + " points";
    return r;
}

void progress(size_t done, size_t total)
{
    if (!isatty(STDERR_FILENO))
        return;
    const int width = 40;
    int filled = total ? int(double(width) * double(done) / double(total)) : width;
    std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu instances", filled, "########################################",
                 width - filled, "", done, total);
    if (done == total)
        std::fputc('\n', stderr);
    std::fflush(stderr);
}

std::vector<result> build_all(const options &o, const std::vector<instance> &all)
{
    std::vector<result> res(all.size());
    std::atomic<size_t> next{0}, done{0};
    std::mutex mu;
    auto work = [&] {
        for (size_t i; (i = next++) < all.size();) {
            res[i] = build_instance(o, all[i]);
            std::lock_guard<std::mutex> lock(mu);
            progress(++done, all.size());
        }
    };
    std::vector<std::thread> pool;
    for (uint32_t j = 0; j < o.jobs; j++)
        pool.emplace_back(work);
    for (std::thread &t : pool)
        t.join();
    return res;
}

// Writes the manifest of the classes with enough good instances; removes the rest's files.
size_t write_outputs(const options &o, const std::vector<instance> &all, std::vector<result> &res,
                     const std::vector<std::string> &skipped, const std::vector<std::string> &dropped)
{
    std::map<std::string, uint32_t> good;
    for (size_t i = 0; i < all.size(); i++)
        if (res[i].error.empty())
            good[all[i].cls]++;
    const uint32_t min_inst = min_kept(o);
    std::ofstream man(o.out + "/manifest.tsv"), skip(o.out + "/skipped.tsv");
    man << "view_id\tpath\tinstance\tclass\tazimuth_deg\televation_deg\tdistance_m\tpoints\tsource\tname\tcreator\tlicence\n";
    skip << "what\twhy\n";
    for (const std::string &s : skipped)
        skip << "archive\t" << clean(s) << "\n";
    for (const std::string &s : dropped)
        skip << s << "\n";
    size_t views = 0;
    for (size_t i = 0; i < all.size(); i++) {
        if (!res[i].error.empty()) {
            std::fprintf(stderr, "hdp-dataset: skipped %s (%s): %s\n", all[i].id.c_str(), all[i].src.name.c_str(),
                         res[i].error.c_str());
            skip << all[i].id << "\t" << clean(res[i].error) << "\n";
        } else if (good[all[i].cls] < min_inst) {
            std::error_code ec;
            for (const std::string &f : res[i].files)
                fs::remove(f, ec);
            skip << all[i].id << "\tclass " << all[i].cls << " has fewer than " << min_inst << " instances\n";
        } else {
            for (const std::string &row : res[i].rows)
                man << row << "\n";
            views += res[i].rows.size();
        }
    }
    return man.good() ? views : 0;
}

// The parameters of the run, for the docs and for reproducing it.
void write_params(const options &o)
{
    const hdp_depth_camera &c = o.cam;
    const double deg = 180.0 / M_PI;
    std::ofstream f(o.out + "/params.tsv");
    f << "parameter\tvalue\tmeaning\n"
      << "seed\t" << o.seed << "\tseeds viewpoints and sensor noise\n"
      << "views\t" << o.views << "\tviews rendered per instance\n"
      << "size\t" << (o.metric ? "metric" : "normalised")
      << (o.metric ? "\tthe catalogue's width/depth/height in cm (user meshes: metres as they are)\n"
                   : "\tevery object scaled uniformly to object_size_m\n");
    if (o.metric)
        f << "max_diagonal_m\t" << 2 * max_radius_m(o)
          << "\tlarger objects are left out: their bounding sphere would leave the view or come nearer than the "
             "minimum range at the nearest distance\n";
    else
        f << "object_size_m\t" << o.object_size_m << "\tlargest extent of every object after scale normalisation\n";
    f
      << "distance_m\t" << o.ranges.dist_lo_m << ".." << o.ranges.dist_hi_m << "\tcamera to object centre\n"
      << "elevation_deg\t" << o.ranges.elev_lo_deg << ".." << o.ranges.elev_hi_deg << "\tcamera above the table plane\n"
      << "resolution_px\t" << c.width_px << "x" << c.height_px << "\tdepth image size\n"
      << "hfov_deg\t" << c.hfov_rad * deg << "\thorizontal field of view\n"
      << "range_m\t" << c.min_range_m << ".." << c.max_range_m << "\tdepths with a return\n"
      << "noise_a_m\t" << c.noise_a_m << "\tdepth noise sigma = a + b z^2\n"
      << "noise_b_per_m\t" << c.noise_b_per_m << "\t\n"
      << "quant_per_m\t" << c.quant_per_m << "\tinverse-depth step (depth step = q z^2)\n"
      << "graze_deg\t" << c.graze_start_rad * deg << ".." << c.graze_max_rad * deg
      << "\tincidence where returns start to drop out .. never return\n"
      << "min_points\t" << o.min_points << "\tviews with fewer points are not kept\n"
      << "min_instances\t" << o.min_instances << "\tclasses with fewer instances are dropped\n";
}

} // namespace

int main(int argc, char **argv)
{
    options o;
    std::string err = parse_args(argc, argv, o);
    if (!err.empty()) {
        std::fprintf(stderr, "hdp-dataset: %s\n", err.c_str());
        usage();
        return 2;
    }
    std::vector<instance> all;
    std::vector<std::string> skipped, dropped;
    err = o.mesh_manifest.empty() ? collect_catalog(o, all, skipped, dropped) : collect_user(o, all);
    if (!err.empty()) {
        std::fprintf(stderr, "hdp-dataset: %s\n", err.c_str());
        return 1;
    }
    for (const std::string &s : skipped)
        std::fprintf(stderr, "hdp-dataset: skipped %s\n", s.c_str());
    assign_ids(o, all, dropped);
    std::error_code ec;
    fs::create_directories(o.out, ec);
    write_params(o);
    std::vector<result> res = build_all(o, all);
    size_t views = write_outputs(o, all, res, skipped, dropped);
    std::printf("hdp-dataset: %zu views of %zu candidate instances in %s/manifest.tsv\n", views, all.size(),
                o.out.c_str());
    return views > 0 ? 0 : 1;
}
