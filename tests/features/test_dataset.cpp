// The dataset builder: OBJ parsing on real and broken files, a box view through
// the BVH on the true surface, and a small built dataset against its manifest.
#include <sys/stat.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "check.h"
#include "tsv.hpp"
#include "hdp/features.h"
#include "real_views.hpp"

using namespace hdp_geometry; // mesh, bvh, the catalogue (libhdp/sensor)

namespace {

const std::string dir = HDP_BUILD_DIR "/test-dataset";
const std::string tool = HDP_BUILD_DIR "/hdp-dataset";

void write_text(const std::string &p, const std::string &s)
{
    std::ofstream(p, std::ios::binary) << s;
}

std::string read_text(const std::string &p)
{
    std::ifstream f(p, std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

void obj_parses_real_package_files(void)
{
    const char *names[] = {"Oak chair", "Wine bottle", "Coffee cup", "Armchair", "Bookcase"};
    for (const char *n : names) {
        mesh m;
        std::string src, err = load_real_model(n, m, &src);
        CHECK_MSG(err.empty(), "%s: %s", n, err.c_str());
        CHECK(m.tri.size() >= 3 * 12 && m.v.size() >= 9);
        double lo[3], hi[3];
        mesh_bounds(m, lo, hi);
        double ext = std::max(hi[0] - lo[0], std::max(hi[1] - lo[1], hi[2] - lo[2]));
        CHECK_MSG(std::fabs(ext - 0.3) < 1e-4 && std::fabs(lo[2]) < 1e-5, "%s: extent %g, bottom %g", n, ext, lo[2]);
        CHECK_MSG(std::fabs(hi[0] + lo[0]) < 1e-4 && std::fabs(hi[1] + lo[1]) < 1e-4, "%s: not centred", n);
    }
}

void obj_handles_polygons_negative_indices_no_normals(void)
{
    mesh m;
    // a quad with negative (relative) indices and a pentagon, no normals or materials
    std::string t = "mtllib missing.mtl\nusemtl nothing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n"
                    "v 0 0 1\nv 1 0 1\nv 1.5 0.5 1\nv 1 1 1\nv 0 1 1\nf 5/1 6/1 7/1 8/1 9/1\n";
    CHECK_MSG(load_obj_text(t, m).empty(), "%s", load_obj_text(t, m).c_str());
    CHECK_MSG(m.tri.size() == 3 * (2 + 3), "%zu triangles", m.tri.size() / 3);
    for (uint32_t i : m.tri)
        CHECK(i < 9);
    // degenerate two-vertex faces (found in real files) add nothing and are no error
    CHECK(load_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nf 1 2 3\n", m).empty() && m.tri.size() == 3);
}

void obj_broken_input_gives_error_naming_file(void)
{
    struct bad {
        const char *name, *text, *why;
    } cases[] = {
        {"bad-index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "outside"},
        {"nan-vertex.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "bad vertex"},
        {"empty.obj", "# nothing here\n", "no triangles"},
        {"zero-index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "parse"},
    };
    for (const bad &b : cases) {
        std::string p = dir + "/" + b.name;
        write_text(p, b.text);
        mesh m;
        std::string err = load_obj_file(p, m);
        CHECK_MSG(err.find(p) != std::string::npos && err.find(b.why) != std::string::npos, "%s: '%s'", b.name,
                  err.c_str());
    }
    mesh m;
    std::string err = load_obj_file(dir + "/missing.obj", m);
    CHECK(err.find("missing.obj") != std::string::npos && err.find("cannot open") != std::string::npos);
    // a real file cut inside a vertex line
    std::vector<std::string> archives = furniture_archives();
    CHECK(!archives.empty());
    std::string text;
    CHECK(read_archive_file(archives[0], "blendswap-cc-0/caffe_final/caffe_final.obj", text).empty());
    size_t v = text.find("\nv ", text.size() / 3);
    CHECK(v != std::string::npos);
    size_t cut = text.find(' ', text.find(' ', v + 3) + 1); // after "v x y"
    std::string p = dir + "/truncated.obj";
    write_text(p, text.substr(0, cut));
    err = load_obj_file(p, m);
    CHECK_MSG(err.find(p) != std::string::npos && err.find("fewer than 3") != std::string::npos, "'%s'", err.c_str());
}

// The camera of a viewpoint looking at (0, 0, target_z), as render_view places it:
// eye and the camera's x (right), y (down), f (forward) axes in the world.
struct camera_pose {
    double eye[3], x[3], y[3], f[3];
};

camera_pose pose_of(const viewpoint &vp, double target_z)
{
    camera_pose p;
    const double deg = M_PI / 180, az = vp.azimuth_deg * deg, el = vp.elevation_deg * deg;
    p.eye[0] = vp.distance_m * std::cos(el) * std::cos(az);
    p.eye[1] = vp.distance_m * std::cos(el) * std::sin(az);
    p.eye[2] = target_z + vp.distance_m * std::sin(el);
    double *f = p.f, *x = p.x, *y = p.y;
    f[0] = -p.eye[0], f[1] = -p.eye[1], f[2] = target_z - p.eye[2];
    const double fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (int a = 0; a < 3; a++)
        f[a] /= fl;
    const double xl = std::hypot(f[0], f[1]);
    x[0] = f[1] / xl, x[1] = -f[0] / xl, x[2] = 0;
    y[0] = f[1] * x[2] - f[2] * x[1], y[1] = f[2] * x[0] - f[0] * x[2], y[2] = f[0] * x[1] - f[1] * x[0];
    return p;
}

// A box of known size: the rendered points lie on its surface within the noise bounds.
void box_view_lies_on_true_surface(void)
{
    const double sx = 0.2, sy = 0.1, sz = 0.3;
    std::ostringstream obj;
    for (int i = 0; i < 8; i++)
        obj << "v " << ((i & 1) ? sx / 2 : -sx / 2) << " " << ((i & 2) ? sy / 2 : -sy / 2) << " " << ((i & 4) ? sz : 0)
            << "\n";
    obj << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
    mesh m;
    CHECK(load_obj_text(obj.str(), m).empty() && m.tri.size() == 36);
    bvh tree(m);
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    view_ranges r;
    for (uint32_t j = 0; j < 4; j++) {
        viewpoint vp = pick_viewpoint(r, 3, 1, j, 4);
        std::vector<float> xyz;
        render_view(cam, tree, sz, vp, j, xyz);
        CHECK(xyz.size() / 3 > 300);
        // back to the world: the camera looks at (0, 0, sz/2) from vp
        const camera_pose p = pose_of(vp, sz / 2);
        const double *eye = p.eye, *x = p.x, *y = p.y, *f = p.f;
        for (size_t i = 0; i < xyz.size(); i += 3) {
            // the pixel's ray in the world, and its analytic entry into the box (slabs)
            const double len = std::sqrt(double(xyz[i]) * xyz[i] + double(xyz[i + 1]) * xyz[i + 1] +
                                         double(xyz[i + 2]) * xyz[i + 2]);
            double d[3], t0 = 0, t1 = HUGE_VAL;
            const double lo[3] = {-sx / 2, -sy / 2, 0}, hi[3] = {sx / 2, sy / 2, sz};
            for (int a = 0; a < 3; a++) {
                d[a] = (x[a] * xyz[i] + y[a] * xyz[i + 1] + f[a] * xyz[i + 2]) / len;
                double ta = (lo[a] - eye[a]) / d[a], tb = (hi[a] - eye[a]) / d[a];
                t0 = std::max(t0, std::min(ta, tb));
                t1 = std::min(t1, std::max(ta, tb));
            }
            CHECK_MSG(t0 <= t1, "view %u: a return whose ray misses the box", j);
            const double z_true = t0 * double(xyz[i + 2]) / len, z = xyz[i + 2];
            const double bound = 5 * (cam.noise_a_m + cam.noise_b_per_m * z_true * z_true) + cam.quant_per_m * z_true * z_true;
            CHECK_MSG(std::fabs(z - z_true) <= bound + 1e-6, "view %u: depth %g, true %g (bound %g)", j, z, z_true, bound);
        }
    }
}

int run_tool(const std::string &args)
{
    std::string cmd = tool + " " + args + " >" + dir + "/tool.out 2>" + dir + "/tool.err";
    return std::system(cmd.c_str());
}

void small_dataset_consistent_with_manifest(void)
{
    const std::string out = dir + "/small";
    int rc = run_tool("--out " + out + " --views 3 --seed 4 --jobs 2 --only cup,bottle,glass,vase --max-instances 4");
    CHECK_MSG(rc == 0, "hdp-dataset exited %d: %s", rc, read_text(dir + "/tool.err").c_str());
    tsv t;
    CHECK(read_tsv(out + "/manifest.tsv", t).empty());
    for (const char *col : {"view_id", "path", "instance", "class", "azimuth_deg", "elevation_deg", "distance_m",
                            "points", "source", "name", "creator", "licence"})
        CHECK_MSG(t.column(col) >= 0, "no column %s", col);
    std::map<std::string, std::set<std::string>> instances;
    std::set<std::string> ids;
    for (const auto &r : t.rows) {
        CHECK(ids.insert(r[0]).second); // view ids are unique
        instances[r[3]].insert(r[2]);
        hdp_cloud c{};
        CHECK_MSG(hdp_pcd_read((out + "/" + r[1]).c_str(), &c) == HDP_FEAT_OK, "%s unreadable", r[1].c_str());
        CHECK_MSG(c.n == std::stoul(r[7]), "%s: %zu points, manifest says %s", r[1].c_str(), c.n, r[7].c_str());
        CHECK(r[2].rfind(r[3] + "_", 0) == 0 && r[0].rfind(r[2] + "_v", 0) == 0);
        CHECK(!r[11].empty() && r[8].find(".sh3f:") != std::string::npos);
        double el = std::stod(r[5]), d = std::stod(r[6]);
        CHECK(el >= 15 && el <= 50 && d >= 0.8 && d <= 1.2);
        hdp_cloud_free(&c);
    }
    CHECK_MSG(instances.size() == 4, "%zu classes", instances.size());
    for (auto &c : instances)
        CHECK_MSG(c.second.size() == 4, "%s: %zu instances", c.first.c_str(), c.second.size());
    CHECK(t.rows.size() <= 4 * 4 * 3 && t.rows.size() >= 4 * 4 * 3 - 4);
    // deterministic for the seed, whatever the number of jobs
    rc = run_tool("--out " + dir + "/again --views 3 --seed 4 --jobs 1 --only cup,bottle,glass,vase --max-instances 4");
    CHECK(rc == 0);
    CHECK(read_text(out + "/manifest.tsv") == read_text(dir + "/again/manifest.tsv"));
    for (const auto &r : t.rows)
        CHECK_MSG(read_text(out + "/" + r[1]) == read_text(dir + "/again/" + r[1]), "%s differs", r[1].c_str());
    rc = run_tool("--out " + dir + "/other --views 3 --seed 5 --jobs 2 --only cup,bottle,glass,vase --max-instances 4");
    CHECK(rc == 0 && read_text(out + "/manifest.tsv") != read_text(dir + "/other/manifest.tsv"));
}

// The catalogue entry a manifest row's source (<archive file>:<model>) names.
bool catalogue_entry(const std::string &source, const std::string &name, model_entry &out)
{
    for (const std::string &a : furniture_archives()) {
        std::vector<model_entry> models;
        if (!read_catalog(a, models).empty())
            continue;
        for (const model_entry &e : models)
            if (e.name == name && source == a.substr(a.rfind('/') + 1) + ":" + e.model) {
                out = e;
                return true;
            }
    }
    return false;
}

// Per instance of a built dataset: the world-frame bounds of all its views'
// points, the object's centre at target_z(instance) (its height / 2).
void instance_bounds(const std::string &out, const tsv &t, std::map<std::string, double> &height_m,
                     std::map<std::string, std::array<double, 6>> &b)
{
    for (const auto &r : t.rows) {
        viewpoint vp{std::stod(r[4]), std::stod(r[5]), std::stod(r[6])};
        const camera_pose p = pose_of(vp, height_m[r[2]] / 2);
        hdp_cloud c{};
        CHECK_MSG(hdp_pcd_read((out + "/" + r[1]).c_str(), &c) == HDP_FEAT_OK, "%s unreadable", r[1].c_str());
        auto it = b.emplace(r[2], std::array<double, 6>{{HUGE_VAL, HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL}});
        std::array<double, 6> &bb = it.first->second;
        for (size_t i = 0; i < c.n; i++) {
            const float *q = c.xyz + 3 * i;
            for (int a = 0; a < 3; a++) {
                const double w = p.eye[a] + p.x[a] * q[0] + p.y[a] * q[1] + p.f[a] * q[2];
                bb[size_t(a)] = std::min(bb[size_t(a)], w);
                bb[size_t(a) + 3] = std::max(bb[size_t(a) + 3], w);
            }
        }
        hdp_cloud_free(&c);
    }
}

// --size metric keeps the catalogue's width/depth/height (seen from 12 sides,
// an instance's points span them within the sensor noise) and leaves out
// what does not fit the view; --size normalised makes the largest extent 0.3 m.
void metric_size_keeps_catalogue_dimensions(void)
{
    const std::string sel = " --views 12 --seed 2 --jobs 2 --only cup,bottle,bed --max-instances 2 --min-instances 1";
    // the depth noise bound at the farthest distance (1.2 m), as in the box test
    hdp_depth_camera cam;
    hdp_depth_camera_default(&cam);
    const double noise = 5 * (cam.noise_a_m + cam.noise_b_per_m * 1.44) + cam.quant_per_m * 1.44;
    for (const bool metric : {true, false}) {
        const std::string out = dir + (metric ? "/metric" : "/normalised");
        int rc = run_tool("--out " + out + (metric ? " --size metric" : "") + sel);
        CHECK_MSG(rc == 0, "hdp-dataset exited %d: %s", rc, read_text(dir + "/tool.err").c_str());
        tsv t;
        CHECK(read_tsv(out + "/manifest.tsv", t).empty());
        std::map<std::string, model_entry> entry;
        std::map<std::string, double> height;
        for (const auto &r : t.rows) {
            CHECK_MSG(catalogue_entry(r[8], r[9], entry[r[2]]), "%s: no catalogue entry", r[8].c_str());
            const double *s = entry[r[2]].size_m;
            height[r[2]] = metric ? s[2] : 0.3 * s[2] / std::max(s[0], std::max(s[1], s[2]));
        }
        std::map<std::string, std::array<double, 6>> b;
        instance_bounds(out, t, height, b);
        // 2 cups, 2 bottles, and 2 beds only when normalised (a metric bed is too large)
        CHECK_MSG(b.size() == (metric ? 4u : 6u), "%s: %zu instances", out.c_str(), b.size());
        for (const auto &kv : b) {
            const double *s = entry[kv.first].size_m, largest = std::max(s[0], std::max(s[1], s[2]));
            for (int a = 0; a < 3; a++) {
                const double want = metric ? s[a] : 0.3 * s[a] / largest, got = kv.second[size_t(a) + 3] - kv.second[size_t(a)];
                CHECK_MSG(got <= want + 2 * noise && got >= 0.9 * want - noise, "%s %s axis %d: extent %.3f m, catalogue %.3f m",
                          metric ? "metric" : "normalised", kv.first.c_str(), a, got, want);
            }
        }
        const std::string params = read_text(out + "/params.tsv"), skipped = read_text(out + "/skipped.tsv");
        CHECK(params.find(metric ? "size\tmetric" : "size\tnormalised") != std::string::npos);
        CHECK(metric == (params.find("max_diagonal_m\t0.6\t") != std::string::npos));
        CHECK_MSG(metric == (skipped.find("bed:") != std::string::npos && skipped.find("too large") != std::string::npos),
                  "%s skipped.tsv: %s", out.c_str(), skipped.c_str());
    }
    // the two size options do not mix, and a bad size is refused with a reason
    CHECK(run_tool("--out " + dir + "/refused --size metric --object-size 0.3") != 0);
    CHECK(read_text(dir + "/tool.err").find("--object-size applies to --size normalised") != std::string::npos);
    CHECK(run_tool("--out " + dir + "/refused --size large") != 0);
    CHECK(read_text(dir + "/tool.err").find("--size large") != std::string::npos);
}

void user_meshes_broken_ones_reported_build_goes_on(void)
{
    const std::string m = dir + "/meshes";
    std::string cmd = "mkdir -p " + m;
    CHECK(std::system(cmd.c_str()) == 0);
    std::string text;
    CHECK(read_archive_file(furniture_archives()[0], "blendswap-cc-0/caffe_final/caffe_final.obj", text).empty());
    write_text(m + "/cup.obj", text);
    write_text(m + "/broken.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    write_text(m + "/manifest.tsv", "class\tinstance\tpath\tcreator\tlicence\n"
                                    "mug\tmug_a\tcup.obj\tReduno\tCC0\n"
                                    "mug\tmug_b\tbroken.obj\tnobody\tCC0\n"
                                    "mug\tmug_c\tnot-there.obj\tnobody\tCC0\n");
    int rc = run_tool("--mesh-manifest " + m + "/manifest.tsv --out " + dir + "/user --views 2");
    CHECK_MSG(rc == 0, "exit %d", rc);
    std::string err = read_text(dir + "/tool.err");
    CHECK_MSG(err.find("broken.obj") != std::string::npos && err.find("not-there.obj") != std::string::npos,
              "report: %s", err.c_str());
    tsv t;
    CHECK(read_tsv(dir + "/user/manifest.tsv", t).empty());
    CHECK(t.rows.size() == 2);
    for (const auto &r : t.rows)
        CHECK(r[2] == "mug_a" && r[3] == "mug" && r[10] == "Reduno");
    CHECK(read_text(dir + "/user/skipped.tsv").find("mug_b") != std::string::npos);
}

} // namespace

int main(void)
{
    if (furniture_archives().empty()) {
        std::printf("SKIP dataset: sweethome3d-furniture is not installed (make deps)\n");
        return 0;
    }
    std::string cmd = "rm -rf " + dir + " && mkdir -p " + dir;
    if (std::system(cmd.c_str()) != 0)
        return 1;
    RUN(obj_parses_real_package_files);
    RUN(obj_handles_polygons_negative_indices_no_normals);
    RUN(obj_broken_input_gives_error_naming_file);
    RUN(box_view_lies_on_true_surface);
    RUN(small_dataset_consistent_with_manifest);
    RUN(metric_size_keeps_catalogue_dimensions);
    RUN(user_meshes_broken_ones_reported_build_goes_on);
    CHECK_EXIT();
}
