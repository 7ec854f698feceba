// PCD files: our writer and reader against each other and against PCL's, and
// malformed files giving a status.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "check.h"
#include "hdp/features.h"

namespace {

const std::string dir = HDP_BUILD_DIR "/test-pcd";

std::string path(const char *name) { return dir + "/" + name; }

void write_text(const std::string &p, const std::string &s)
{
    FILE *f = std::fopen(p.c_str(), "wb");
    std::fwrite(s.data(), 1, s.size(), f);
    std::fclose(f);
}

hdp_cloud sample(size_t n, bool colour)
{
    hdp_cloud c{};
    c.n = n;
    c.xyz = static_cast<float *>(std::malloc(3 * n * sizeof(float)));
    c.rgb = colour ? static_cast<uint8_t *>(std::malloc(3 * n)) : nullptr;
    for (size_t i = 0; i < 3 * n; i++) {
        c.xyz[i] = float(std::sin(double(i) * 0.7)) * 1.3f + 1e-7f * float(i);
        if (colour)
            c.rgb[i] = uint8_t(i * 37);
    }
    c.viewpoint[1] = 0.5f;
    return c;
}

bool same(const hdp_cloud &a, const hdp_cloud &b)
{
    if (a.n != b.n || !!a.rgb != !!b.rgb || std::memcmp(a.xyz, b.xyz, 3 * a.n * sizeof(float)) != 0)
        return false;
    return !a.rgb || std::memcmp(a.rgb, b.rgb, 3 * a.n) == 0;
}

void roundtrip_ascii_binary_with_and_without_colour(void)
{
    for (int colour = 0; colour < 2; colour++)
        for (int binary = 0; binary < 2; binary++) {
            hdp_cloud c = sample(257, colour), r{};
            std::string p = path("rt.pcd");
            CHECK(hdp_pcd_write(p.c_str(), &c, binary) == HDP_FEAT_OK);
            CHECK(hdp_pcd_read(p.c_str(), &r) == HDP_FEAT_OK);
            CHECK_MSG(same(c, r), "colour %d binary %d: read back differs", colour, binary);
            CHECK(r.viewpoint[1] == 0.5f);
            hdp_cloud_free(&c);
            hdp_cloud_free(&r);
            CHECK(!r.xyz && r.n == 0);
        }
}

void reads_pcl_written_files(void)
{
    pcl::PointCloud<pcl::PointXYZRGB> pc;
    for (int i = 0; i < 100; i++) {
        pcl::PointXYZRGB p(uint8_t(i), uint8_t(2 * i), uint8_t(255 - i));
        p.x = 0.01f * float(i);
        p.y = -0.02f * float(i);
        p.z = 1.0f + 0.001f * float(i);
        pc.push_back(p);
    }
    pcl::PointXYZRGB nan_point;
    nan_point.x = nan_point.y = nan_point.z = std::numeric_limits<float>::quiet_NaN();
    pc.push_back(nan_point);
    pc.is_dense = false;
    for (int binary = 0; binary < 2; binary++) {
        std::string p = path("pcl.pcd");
        CHECK((binary ? pcl::io::savePCDFileBinary(p, pc) : pcl::io::savePCDFileASCII(p, pc)) == 0);
        hdp_cloud r{};
        CHECK(hdp_pcd_read(p.c_str(), &r) == HDP_FEAT_OK);
        CHECK_MSG(r.n == 100 && r.rgb, "binary %d: %zu points (NaN point dropped)", binary, r.n);
        for (size_t i = 0; i < 100; i++) {
            CHECK(std::fabs(r.xyz[3 * i] - pc[i].x) < 1e-6f && std::fabs(r.xyz[3 * i + 2] - pc[i].z) < 1e-6f);
            CHECK(r.rgb[3 * i] == pc[i].r && r.rgb[3 * i + 1] == pc[i].g && r.rgb[3 * i + 2] == pc[i].b);
        }
        hdp_cloud_free(&r);
    }
    // and PCL reads ours
    hdp_cloud c = sample(50, true);
    std::string p = path("ours.pcd");
    CHECK(hdp_pcd_write(p.c_str(), &c, 1) == HDP_FEAT_OK);
    pcl::PointCloud<pcl::PointXYZRGB> back;
    CHECK(pcl::io::loadPCDFile(p, back) == 0 && back.size() == 50);
    CHECK(back[7].x == c.xyz[21] && back[7].r == c.rgb[21] && back[7].b == c.rgb[23]);
    hdp_cloud_free(&c);
}

const char *header_xyz = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n";

hdp_feat_status read_status(const std::string &text)
{
    std::string p = path("bad.pcd");
    write_text(p, text);
    hdp_cloud c{};
    hdp_feat_status st = hdp_pcd_read(p.c_str(), &c);
    if (st != HDP_FEAT_OK && (c.xyz || c.n))
        return HDP_FEAT_STATUS_COUNT; // a failed read must leave nothing behind
    hdp_cloud_free(&c);
    return st;
}

void malformed_files_give_a_status(void)
{
    std::string h = header_xyz;
    CHECK(read_status(h + "DATA ascii\n1 2 3\n4 5 6\n") == HDP_FEAT_OK);
    CHECK(read_status(h + "DATA ascii\n1 2 3\n4 5\n") == HDP_FEAT_ERR_PCD_DATA);
    CHECK(read_status(h + "DATA ascii\n1 2 3\n4 five 6\n") == HDP_FEAT_ERR_PCD_DATA);
    CHECK(read_status(h + "DATA binary\n" + std::string(20, '\0')) == HDP_FEAT_ERR_PCD_DATA);
    CHECK(read_status(h + "DATA binary_compressed\n" + std::string(40, '\0')) == HDP_FEAT_ERR_PCD_UNSUPPORTED);
    CHECK(read_status(h + "DATA sideways\n") == HDP_FEAT_ERR_PCD_HEADER);
    CHECK(read_status(h) == HDP_FEAT_ERR_PCD_HEADER); // no DATA line
    CHECK(read_status("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nPOINTS 1\nDATA ascii\n1 2\n") ==
          HDP_FEAT_ERR_PCD_HEADER);
    CHECK(read_status("VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n") ==
          HDP_FEAT_ERR_PCD_HEADER);
    CHECK(read_status("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n") ==
          HDP_FEAT_ERR_PCD_UNSUPPORTED);
    CHECK(read_status("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS -5\nDATA ascii\n") ==
          HDP_FEAT_ERR_PCD_HEADER);
    CHECK(read_status("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 99999999\nDATA binary\n1234") ==
          HDP_FEAT_ERR_PCD_DATA);
    CHECK(read_status("") == HDP_FEAT_ERR_PCD_HEADER);
    std::string junk;
    for (int i = 0; i < 4096; i++)
        junk += char((i * 7919) & 0xff);
    hdp_feat_status st = read_status(junk);
    CHECK(st == HDP_FEAT_ERR_PCD_HEADER || st == HDP_FEAT_ERR_PCD_DATA || st == HDP_FEAT_ERR_PCD_UNSUPPORTED);
    hdp_cloud c{};
    CHECK(hdp_pcd_read((dir + "/missing.pcd").c_str(), &c) == HDP_FEAT_ERR_IO_OPEN);
    CHECK(hdp_pcd_read(nullptr, &c) == HDP_FEAT_ERR_NULL);
    hdp_cloud s = sample(3, false);
    CHECK(hdp_pcd_write((dir + "/no/such/dir.pcd").c_str(), &s, 1) == HDP_FEAT_ERR_IO_OPEN);
    hdp_cloud_free(&s);
}

void damaged_files_never_crash(void)
{
    hdp_cloud c = sample(64, true);
    const std::string good = path("good.pcd");
    CHECK(hdp_pcd_write(good.c_str(), &c, 1) == HDP_FEAT_OK);
    hdp_cloud_free(&c);
    std::string bytes;
    {
        std::ifstream f(good, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    }
    const size_t header = bytes.find("DATA binary\n") + 12;
    uint64_t r = 99;
    size_t ok = 0;
    for (int k = 0; k < 400; k++) {
        r = r * 6364136223846793005ull + 1442695040888963407ull;
        std::string x = bytes;
        size_t at = size_t(r >> 33) % (k % 4 ? header : x.size()); // mostly the header
        if (k % 3 == 0)
            x.resize(at);
        else
            x[at] = char(x[at] ^ char(1 + (r >> 20) % 255));
        hdp_feat_status st = read_status(x);
        CHECK_MSG(st < HDP_FEAT_STATUS_COUNT, "damage %d: a failed read left a cloud behind", k);
        ok += st == HDP_FEAT_OK;
    }
    CHECK(ok < 400); // the damage was noticed at least sometimes
}

void other_fields_and_types_are_handled(void)
{
    // extra fields before and after, a double z, COUNT > 1, and no POINTS (WIDTH x HEIGHT)
    std::string t = "# comment\nVERSION 0.7\nFIELDS intensity x y z normal rgb\nSIZE 2 4 4 8 4 4\nTYPE U F F F F F\n"
                    "COUNT 1 1 1 1 3 1\nWIDTH 1\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nDATA ascii\n"
                    "7 0.5 0.25 2.0 0 0 1 0\n8 -1 -2 -3 1 0 0 0\n";
    std::string p = path("fields.pcd");
    write_text(p, t);
    hdp_cloud c{};
    CHECK(hdp_pcd_read(p.c_str(), &c) == HDP_FEAT_OK);
    CHECK(c.n == 2 && c.xyz[0] == 0.5f && c.xyz[1] == 0.25f && c.xyz[2] == 2.0f && c.xyz[5] == -3.0f);
    hdp_cloud_free(&c);
    // the same as binary: intensity u16, x y f32, z f64, normal 3 x f32, rgb u32
    std::string b = "VERSION 0.7\nFIELDS intensity x y z normal rgb\nSIZE 2 4 4 8 4 4\nTYPE U F F F F U\n"
                    "COUNT 1 1 1 1 3 1\nWIDTH 1\nPOINTS 1\nDATA binary\n";
    unsigned char pt[2 + 4 + 4 + 8 + 12 + 4] = {};
    float x = 0.5f, y = 0.25f, n3[3] = {0, 0, 1};
    double z = 2.0;
    uint32_t rgb = 0x0a141e;
    std::memcpy(pt + 2, &x, 4);
    std::memcpy(pt + 6, &y, 4);
    std::memcpy(pt + 10, &z, 8);
    std::memcpy(pt + 18, n3, 12);
    std::memcpy(pt + 30, &rgb, 4);
    write_text(p, b + std::string(reinterpret_cast<char *>(pt), sizeof pt));
    CHECK(hdp_pcd_read(p.c_str(), &c) == HDP_FEAT_OK);
    CHECK(c.n == 1 && c.xyz[0] == 0.5f && c.xyz[1] == 0.25f && c.xyz[2] == 2.0f);
    CHECK(c.rgb && c.rgb[0] == 10 && c.rgb[1] == 20 && c.rgb[2] == 30);
    hdp_cloud_free(&c);
}

} // namespace

int main(void)
{
    std::string mk = "mkdir -p " + dir;
    if (std::system(mk.c_str()) != 0)
        return 1;
    RUN(roundtrip_ascii_binary_with_and_without_colour);
    RUN(reads_pcl_written_files);
    RUN(malformed_files_give_a_status);
    RUN(damaged_files_never_crash);
    RUN(other_fields_and_types_are_handled);
    CHECK_EXIT();
}
