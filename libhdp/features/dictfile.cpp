// The dictionary file: little-endian, checksummed, written atomically.
//   0  char[8]  magic "HDPDICT\0"
//   8  u32      version (2; 1 is still read)
//  12  u32      words V
//  16  u32      dim (descriptor length)
//  20  u32      image width IW
//  24  f64 x4   voxel size, support length, support angle cosine, normal radius (m)
//  56  u32 x2   shape bins, extent bins (version 2 only; version 1: channel off)
//  64  f64 x2   shape tokens, shape range (m) (version 2 only)
//  80  f32      centres [V][dim] (at 56 in version 1)
//  ..  u64      FNV-1a 64 of every byte before it
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "internal.hpp"

namespace {

const char magic[8] = {'H', 'D', 'P', 'D', 'I', 'C', 'T', '\0'};
constexpr uint32_t version = 2;
constexpr size_t v1_header_bytes = 56, header_bytes = 80;

size_t header_of(uint64_t file_version) { return file_version == 1 ? v1_header_bytes : header_bytes; }
constexpr size_t max_file_bytes = size_t(1) << 31;

void put_u(std::vector<unsigned char> &b, uint64_t v, int bytes)
{
    for (int i = 0; i < bytes; i++)
        b.push_back(static_cast<unsigned char>(v >> (8 * i)));
}

uint64_t get_u(const unsigned char *p, int bytes)
{
    uint64_t v = 0;
    for (int i = bytes - 1; i >= 0; i--)
        v = (v << 8) | p[i];
    return v;
}

void put_f64(std::vector<unsigned char> &b, double x)
{
    uint64_t u;
    std::memcpy(&u, &x, 8);
    put_u(b, u, 8);
}

double get_f64(const unsigned char *p)
{
    uint64_t u = get_u(p, 8);
    double x;
    std::memcpy(&x, &u, 8);
    return x;
}

std::vector<unsigned char> serialise(const hdp_dict &d)
{
    std::vector<unsigned char> b(magic, magic + 8);
    put_u(b, version, 4);
    put_u(b, d.words, 4);
    put_u(b, d.dim, 4);
    put_u(b, d.params.image_width, 4);
    put_f64(b, d.params.voxel_size_m);
    put_f64(b, d.params.support_length_m);
    put_f64(b, d.params.support_angle_cos);
    put_f64(b, d.params.normal_radius_m);
    put_u(b, d.params.shape_bins, 4);
    put_u(b, d.params.extent_bins, 4);
    put_f64(b, d.params.shape_tokens);
    put_f64(b, d.params.shape_max_m);
    for (float c : d.centres) {
        uint32_t u;
        std::memcpy(&u, &c, 4);
        put_u(b, u, 4);
    }
    return b;
}

hdp_feat_status read_file(const char *path, std::vector<unsigned char> &bytes)
{
    std::unique_ptr<FILE, int (*)(FILE *)> f(std::fopen(path, "rb"), std::fclose);
    if (!f)
        return HDP_FEAT_ERR_IO_OPEN;
    unsigned char buf[65536];
    size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, f.get())) > 0) {
        bytes.insert(bytes.end(), buf, buf + got);
        if (bytes.size() > max_file_bytes)
            return HDP_FEAT_ERR_DICT_CORRUPT;
    }
    return std::ferror(f.get()) ? HDP_FEAT_ERR_IO_READ : HDP_FEAT_OK;
}

// Parses checked bytes (magic, version, size and checksum already verified).
hdp_feat_status parse(const std::vector<unsigned char> &b, hdp_dict &d)
{
    d.words = uint32_t(get_u(&b[12], 4));
    d.dim = uint32_t(get_u(&b[16], 4));
    d.params.image_width = uint32_t(get_u(&b[20], 4));
    d.params.voxel_size_m = get_f64(&b[24]);
    d.params.support_length_m = get_f64(&b[32]);
    d.params.support_angle_cos = get_f64(&b[40]);
    d.params.normal_radius_m = get_f64(&b[48]);
    const size_t header = header_of(get_u(&b[8], 4));
    if (header == v1_header_bytes) { // before the shape channel: off
        hdp_feat_params defaults;
        hdp_feat_params_default(&defaults);
        d.params.shape_bins = d.params.extent_bins = 0;
        d.params.shape_tokens = defaults.shape_tokens;
        d.params.shape_max_m = defaults.shape_max_m;
    } else {
        d.params.shape_bins = uint32_t(get_u(&b[56], 4));
        d.params.extent_bins = uint32_t(get_u(&b[60], 4));
        d.params.shape_tokens = get_f64(&b[64]);
        d.params.shape_max_m = get_f64(&b[72]);
    }
    if (hdp_feat_params_check(&d.params) != HDP_FEAT_OK || d.dim != hdp_feat_descriptor_len(&d.params) ||
        d.words < 2)
        return HDP_FEAT_ERR_DICT_CORRUPT;
    d.centres.resize(size_t(d.words) * d.dim);
    for (size_t i = 0; i < d.centres.size(); i++) {
        uint32_t u = uint32_t(get_u(&b[header + 4 * i], 4));
        std::memcpy(&d.centres[i], &u, 4);
        if (!std::isfinite(d.centres[i]))
            return HDP_FEAT_ERR_DICT_CORRUPT;
    }
    return HDP_FEAT_OK;
}

hdp_feat_status check_frame(const std::vector<unsigned char> &b)
{
    if (b.size() < 12) // a prefix of the magic is a truncated dictionary; anything else is not one
        return (b.empty() || std::memcmp(b.data(), magic, std::min<size_t>(b.size(), 8))) ? HDP_FEAT_ERR_DICT_MAGIC
                                                                                       : HDP_FEAT_ERR_DICT_TRUNCATED;
    if (std::memcmp(b.data(), magic, 8) != 0)
        return HDP_FEAT_ERR_DICT_MAGIC;
    const uint64_t file_version = get_u(&b[8], 4);
    if (file_version != 1 && file_version != version)
        return HDP_FEAT_ERR_DICT_VERSION;
    const size_t header = header_of(file_version);
    if (b.size() < header + 8)
        return HDP_FEAT_ERR_DICT_TRUNCATED;
    if (get_u(&b[12], 4) > 100000 || get_u(&b[16], 4) > 4096)
        return HDP_FEAT_ERR_DICT_CORRUPT;
    uint64_t stated = header + 8 + 4 * get_u(&b[12], 4) * get_u(&b[16], 4);
    if (b.size() < stated)
        return HDP_FEAT_ERR_DICT_TRUNCATED;
    if (b.size() > stated)
        return HDP_FEAT_ERR_DICT_CORRUPT;
    uint64_t sum = hdp_feat::fnv1a(hdp_feat::fnv_init, b.data(), b.size() - 8);
    if (sum != get_u(&b[b.size() - 8], 8))
        return HDP_FEAT_ERR_DICT_CHECKSUM;
    return HDP_FEAT_OK;
}

} // namespace

namespace hdp_feat {

uint64_t fnv1a(uint64_t h, const unsigned char *p, size_t n)
{
    for (size_t i = 0; i < n; i++)
        h = (h ^ p[i]) * 0x100000001b3ull;
    return h;
}

void dict_finish(hdp_dict &d)
{
    index_build(d.centres.data(), d.words, d.dim, d.index);
    std::vector<unsigned char> b = serialise(d);
    d.checksum = fnv1a(fnv_init, b.data(), b.size());
}

} // namespace hdp_feat

extern "C" hdp_feat_status hdp_dict_save(const hdp_dict *d, const char *path)
{
    if (!d || !path)
        return HDP_FEAT_ERR_NULL;
    return hdp_feat::guard([&] {
        std::vector<unsigned char> b = serialise(*d);
        put_u(b, hdp_feat::fnv1a(hdp_feat::fnv_init, b.data(), b.size()), 8);
        std::string tmp = std::string(path) + ".tmp";
        FILE *f = std::fopen(tmp.c_str(), "wb");
        if (!f)
            return HDP_FEAT_ERR_IO_OPEN;
        bool ok = std::fwrite(b.data(), 1, b.size(), f) == b.size();
        ok = (std::fclose(f) == 0) && ok;
        if (!ok || std::rename(tmp.c_str(), path) != 0) {
            std::remove(tmp.c_str());
            return HDP_FEAT_ERR_IO_WRITE;
        }
        return HDP_FEAT_OK;
    });
}

extern "C" hdp_feat_status hdp_dict_load(const char *path, hdp_dict **out)
{
    if (!path || !out)
        return HDP_FEAT_ERR_NULL;
    return hdp_feat::guard([&] {
        std::vector<unsigned char> b;
        hdp_feat_status st = read_file(path, b);
        if (st == HDP_FEAT_OK)
            st = check_frame(b);
        std::unique_ptr<hdp_dict> d(new hdp_dict);
        if (st == HDP_FEAT_OK)
            st = parse(b, *d);
        if (st != HDP_FEAT_OK)
            return st;
        hdp_feat::dict_finish(*d);
        *out = d.release();
        return HDP_FEAT_OK;
    });
}
