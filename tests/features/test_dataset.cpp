// The dataset builder: OBJ parsing on real and broken files, a box view through
// the BVH on the true surface, and a small built dataset against its manifest.
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../check.h"
#include "../../tools/dataset/tsv.hpp"
#include "hdp/features.h"
#include "real_views.hpp"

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
        const double deg = M_PI / 180, az = vp.azimuth_deg * deg, el = vp.elevation_deg * deg;
        double eye[3] = {vp.distance_m * std::cos(el) * std::cos(az), vp.distance_m * std::cos(el) * std::sin(az),
                         sz / 2 + vp.distance_m * std::sin(el)};
        double f[3] = {-eye[0], -eye[1], sz / 2 - eye[2]}, fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
        for (double &c : f)
            c /= fl;
        double x[3] = {f[1], -f[0], 0}, xl = std::hypot(x[0], x[1]);
        x[0] /= xl, x[1] /= xl;
        double y[3] = {f[1] * x[2] - f[2] * x[1], f[2] * x[0] - f[0] * x[2], f[0] * x[1] - f[1] * x[0]};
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
    RUN(user_meshes_broken_ones_reported_build_goes_on);
    CHECK_EXIT();
}
