// PCD files (PCL's format, VERSION 0.7), read and written here so that a
// malformed file gives a status: PCL's reader prints to the console.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>

#include "internal.hpp"

namespace {

struct pcd_field {
    std::string name;
    int size = 4;
    char type = 'F';
    int count = 1;
    size_t offset = 0; // bytes from the start of a binary point
    size_t token = 0;  // index of the first value in an ascii point
};

struct pcd_header {
    std::vector<pcd_field> fields;
    size_t points = 0;
    std::string data;
    float viewpoint[3] = {0.f, 0.f, 0.f};
    size_t point_bytes = 0, point_tokens = 0;
    int x = -1, y = -1, z = -1, rgb = -1; // field indices
};

constexpr size_t max_file_bytes = size_t(1) << 31;

hdp_feat_status read_all(const char *path, std::string &s)
{
    std::unique_ptr<FILE, int (*)(FILE *)> f(std::fopen(path, "rb"), std::fclose);
    if (!f)
        return HDP_FEAT_ERR_IO_OPEN;
    char buf[65536];
    size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, f.get())) > 0) {
        s.append(buf, got);
        if (s.size() > max_file_bytes)
            return HDP_FEAT_ERR_PCD_UNSUPPORTED;
    }
    return std::ferror(f.get()) ? HDP_FEAT_ERR_IO_READ : HDP_FEAT_OK;
}

bool parse_count(const std::string &tok, long lo, long hi, long &v)
{
    char *end = nullptr;
    errno = 0;
    v = std::strtol(tok.c_str(), &end, 10);
    return errno == 0 && end && *end == '\0' && !tok.empty() && v >= lo && v <= hi;
}

// One header line "KEY v1 v2 ..." into h; false when malformed.
bool header_line(const std::string &key, std::istringstream &in, pcd_header &h, long &width, long &height,
                 bool &have_points)
{
    std::vector<std::string> v;
    for (std::string t; in >> t;)
        v.push_back(t);
    long n;
    if (key == "VERSION")
        return true;
    if (key == "FIELDS" || key == "COLUMNS") {
        h.fields.resize(v.size());
        for (size_t i = 0; i < v.size(); i++)
            h.fields[i].name = v[i];
        return !v.empty();
    }
    if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
        if (v.size() != h.fields.size())
            return false;
        for (size_t i = 0; i < v.size(); i++) {
            if (key == "TYPE") {
                if (v[i].size() != 1)
                    return false;
                h.fields[i].type = v[i][0];
            } else if (!parse_count(v[i], 1, 1 << 20, n)) {
                return false;
            } else {
                (key == "SIZE" ? h.fields[i].size : h.fields[i].count) = int(n);
            }
        }
        return true;
    }
    if (key == "WIDTH" || key == "HEIGHT")
        return v.size() == 1 && parse_count(v[0], 0, 1L << 31, key == "WIDTH" ? width : height);
    if (key == "POINTS") {
        have_points = true;
        if (v.size() != 1 || !parse_count(v[0], 0, 1L << 31, n))
            return false;
        h.points = size_t(n);
        return true;
    }
    if (key == "VIEWPOINT") {
        if (v.size() != 7)
            return false;
        for (int a = 0; a < 3; a++)
            h.viewpoint[a] = std::strtof(v[size_t(a)].c_str(), nullptr);
        return true;
    }
    if (key == "DATA") {
        if (v.size() != 1)
            return false;
        h.data = v[0];
        return true;
    }
    return false;
}

hdp_feat_status layout(pcd_header &h)
{
    for (size_t i = 0; i < h.fields.size(); i++) {
        pcd_field &f = h.fields[i];
        f.offset = h.point_bytes;
        f.token = h.point_tokens;
        h.point_bytes += size_t(f.size) * size_t(f.count);
        h.point_tokens += size_t(f.count);
        int *slot = f.name == "x" ? &h.x : f.name == "y" ? &h.y : f.name == "z" ? &h.z
                  : (f.name == "rgb" || f.name == "rgba") ? &h.rgb : nullptr;
        if (slot)
            *slot = int(i);
        bool known = (f.type == 'F' && (f.size == 4 || f.size == 8)) ||
                     ((f.type == 'U' || f.type == 'I') && (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8));
        if (!known)
            return HDP_FEAT_ERR_PCD_UNSUPPORTED;
    }
    if (h.x < 0 || h.y < 0 || h.z < 0 || h.data.empty())
        return HDP_FEAT_ERR_PCD_HEADER;
    if (h.data == "binary_compressed")
        return HDP_FEAT_ERR_PCD_UNSUPPORTED;
    if (h.data != "ascii" && h.data != "binary")
        return HDP_FEAT_ERR_PCD_HEADER;
    if (h.rgb >= 0 && h.fields[size_t(h.rgb)].size != 4)
        h.rgb = -1; // not a packed colour: skipped like any other field
    return HDP_FEAT_OK;
}

// Parses the header; *body is the offset of the first data byte.
hdp_feat_status parse_header(const std::string &s, pcd_header &h, size_t &body)
{
    long width = -1, height = 1;
    bool have_points = false;
    size_t pos = 0;
    while (h.data.empty()) {
        size_t eol = s.find('\n', pos);
        if (eol == std::string::npos)
            return HDP_FEAT_ERR_PCD_HEADER;
        std::string line = s.substr(pos, eol - pos);
        pos = eol + 1;
        std::istringstream in(line);
        std::string key;
        if (!(in >> key) || key[0] == '#')
            continue;
        if (!header_line(key, in, h, width, height, have_points))
            return HDP_FEAT_ERR_PCD_HEADER;
    }
    if (!have_points) {
        if (width < 0)
            return HDP_FEAT_ERR_PCD_HEADER;
        h.points = size_t(width) * size_t(height);
    }
    body = pos;
    return layout(h);
}

double binary_value(const unsigned char *p, char type, int size)
{
    if (type == 'F') {
        if (size == 4) {
            float f;
            std::memcpy(&f, p, 4);
            return f;
        }
        double d;
        std::memcpy(&d, p, 8);
        return d;
    }
    uint64_t u = 0;
    std::memcpy(&u, p, size_t(size)); // PCD binary is in the writer's (little-endian) order
    if (type == 'U')
        return double(u);
    int shift = 64 - 8 * size;
    return double(int64_t(u << shift) >> shift);
}

void put_rgb(uint32_t packed, uint8_t *rgb)
{
    rgb[0] = uint8_t(packed >> 16);
    rgb[1] = uint8_t(packed >> 8);
    rgb[2] = uint8_t(packed);
}

hdp_feat_status read_binary(const std::string &s, size_t body, const pcd_header &h, std::vector<float> &xyz,
                            std::vector<uint8_t> &rgb)
{
    if ((s.size() - body) / h.point_bytes < h.points)
        return HDP_FEAT_ERR_PCD_DATA;
    const int axes[3] = {h.x, h.y, h.z};
    for (size_t i = 0; i < h.points; i++) {
        const unsigned char *pt = reinterpret_cast<const unsigned char *>(s.data()) + body + i * h.point_bytes;
        for (int a = 0; a < 3; a++) {
            const pcd_field &f = h.fields[size_t(axes[a])];
            xyz[3 * i + size_t(a)] = float(binary_value(pt + f.offset, f.type, f.size));
        }
        if (h.rgb >= 0) {
            uint32_t packed;
            std::memcpy(&packed, pt + h.fields[size_t(h.rgb)].offset, 4);
            put_rgb(packed, &rgb[3 * i]);
        }
    }
    return HDP_FEAT_OK;
}

// Next whitespace-separated number of an ascii body; false at the end or on junk.
bool next_number(const char *&p, const char *end, const pcd_field &f, double &v, uint32_t &bits)
{
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r'))
        p++;
    if (p >= end)
        return false;
    char *stop = nullptr;
    if (f.type == 'F') {
        v = std::strtod(p, &stop);
        float fv = float(v);
        std::memcpy(&bits, &fv, 4);
    } else {
        unsigned long long u = std::strtoull(p, &stop, 10);
        v = f.type == 'U' ? double(u) : std::strtod(p, &stop);
        bits = uint32_t(u);
    }
    if (stop == p || stop > end || (stop < end && *stop != ' ' && *stop != '\t' && *stop != '\n' && *stop != '\r'))
        return false;
    p = stop;
    return true;
}

hdp_feat_status read_ascii(const std::string &s, size_t body, const pcd_header &h, std::vector<float> &xyz,
                           std::vector<uint8_t> &rgb)
{
    std::vector<const pcd_field *> of_token;
    for (const pcd_field &f : h.fields)
        for (int c = 0; c < f.count; c++)
            of_token.push_back(&f);
    const char *p = s.data() + body, *end = s.data() + s.size();
    for (size_t i = 0; i < h.points; i++) {
        for (size_t t = 0; t < of_token.size(); t++) {
            double v;
            uint32_t bits;
            if (!next_number(p, end, *of_token[t], v, bits))
                return HDP_FEAT_ERR_PCD_DATA;
            const pcd_field *f = of_token[t];
            if (t != f->token)
                continue; // only the first value of a field is used
            int idx = int(f - h.fields.data());
            if (idx == h.x || idx == h.y || idx == h.z)
                xyz[3 * i + size_t(idx == h.x ? 0 : idx == h.y ? 1 : 2)] = float(v);
            else if (idx == h.rgb)
                put_rgb(bits, &rgb[3 * i]);
        }
    }
    return HDP_FEAT_OK;
}

// Drops the points with a NaN or infinite coordinate (PCL's "no return").
void drop_invalid(std::vector<float> &xyz, std::vector<uint8_t> &rgb)
{
    size_t n = xyz.size() / 3, k = 0;
    for (size_t i = 0; i < n; i++) {
        if (!std::isfinite(xyz[3 * i]) || !std::isfinite(xyz[3 * i + 1]) || !std::isfinite(xyz[3 * i + 2]))
            continue;
        std::memmove(&xyz[3 * k], &xyz[3 * i], 3 * sizeof(float));
        if (!rgb.empty())
            std::memmove(&rgb[3 * k], &rgb[3 * i], 3);
        k++;
    }
    xyz.resize(3 * k);
    if (!rgb.empty())
        rgb.resize(3 * k);
}

hdp_feat_status to_cloud(const std::vector<float> &xyz, const std::vector<uint8_t> &rgb, hdp_cloud &c)
{
    size_t n = xyz.size() / 3;
    c.xyz = static_cast<float *>(std::malloc(std::max<size_t>(1, xyz.size()) * sizeof(float)));
    c.rgb = rgb.empty() ? nullptr : static_cast<uint8_t *>(std::malloc(rgb.size()));
    if (!c.xyz || (!rgb.empty() && !c.rgb)) {
        hdp_cloud_free(&c);
        return HDP_FEAT_ERR_NO_MEMORY;
    }
    if (!xyz.empty()) // no points: data() may be null, which memcpy must not get
        std::memcpy(c.xyz, xyz.data(), xyz.size() * sizeof(float));
    if (c.rgb)
        std::memcpy(c.rgb, rgb.data(), rgb.size());
    c.n = n;
    return HDP_FEAT_OK;
}

hdp_feat_status read_pcd(const char *path, hdp_cloud &out)
{
    std::string s;
    hdp_feat_status st = read_all(path, s);
    pcd_header h;
    size_t body = 0;
    if (st == HDP_FEAT_OK)
        st = parse_header(s, h, body);
    if (st != HDP_FEAT_OK)
        return st;
    if (h.data == "binary" && h.points > (s.size() - body) / std::max<size_t>(1, h.point_bytes))
        return HDP_FEAT_ERR_PCD_DATA;
    if (h.data == "ascii" && h.points > s.size() - body)
        return HDP_FEAT_ERR_PCD_DATA; // each point needs at least one byte
    std::vector<float> xyz(3 * h.points);
    std::vector<uint8_t> rgb(h.rgb >= 0 ? 3 * h.points : 0);
    st = h.data == "binary" ? read_binary(s, body, h, xyz, rgb) : read_ascii(s, body, h, xyz, rgb);
    if (st != HDP_FEAT_OK)
        return st;
    drop_invalid(xyz, rgb);
    st = to_cloud(xyz, rgb, out);
    std::memcpy(out.viewpoint, h.viewpoint, sizeof h.viewpoint);
    return st;
}

uint32_t pack_rgb(const uint8_t *rgb) { return uint32_t(rgb[0]) << 16 | uint32_t(rgb[1]) << 8 | rgb[2]; }

bool write_points(FILE *f, const hdp_cloud &c, bool binary)
{
    for (size_t i = 0; i < c.n; i++) {
        const float *p = c.xyz + 3 * i;
        if (binary) {
            if (std::fwrite(p, sizeof(float), 3, f) != 3)
                return false;
            uint32_t packed = c.rgb ? pack_rgb(c.rgb + 3 * i) : 0;
            if (c.rgb && std::fwrite(&packed, 4, 1, f) != 1)
                return false;
        } else if (c.rgb) {
            if (std::fprintf(f, "%.9g %.9g %.9g %u\n", p[0], p[1], p[2], pack_rgb(c.rgb + 3 * i)) < 0)
                return false;
        } else if (std::fprintf(f, "%.9g %.9g %.9g\n", p[0], p[1], p[2]) < 0) {
            return false;
        }
    }
    return true;
}

} // namespace

extern "C" hdp_feat_status hdp_pcd_read(const char *path, hdp_cloud *out)
{
    if (!path || !out)
        return HDP_FEAT_ERR_NULL;
    *out = hdp_cloud{};
    return hdp_feat::guard([&] { return read_pcd(path, *out); });
}

extern "C" hdp_feat_status hdp_pcd_write(const char *path, const hdp_cloud *c, int binary)
{
    if (!path || !c || (!c->xyz && c->n))
        return HDP_FEAT_ERR_NULL;
    FILE *f = std::fopen(path, "wb");
    if (!f)
        return HDP_FEAT_ERR_IO_OPEN;
    const char *extra = c->rgb ? " rgb" : "", *size = c->rgb ? " 4" : "", *type = c->rgb ? " U" : "",
               *count = c->rgb ? " 1" : "";
    bool ok = std::fprintf(f,
                           "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z%s\n"
                           "SIZE 4 4 4%s\nTYPE F F F%s\nCOUNT 1 1 1%s\nWIDTH %zu\nHEIGHT 1\n"
                           "VIEWPOINT %.9g %.9g %.9g 1 0 0 0\nPOINTS %zu\nDATA %s\n",
                           extra, size, type, count, c->n, double(c->viewpoint[0]), double(c->viewpoint[1]),
                           double(c->viewpoint[2]), c->n, binary ? "binary" : "ascii") > 0;
    ok = ok && write_points(f, *c, binary != 0);
    ok = (std::fclose(f) == 0) && ok;
    return ok ? HDP_FEAT_OK : HDP_FEAT_ERR_IO_WRITE;
}

extern "C" void hdp_cloud_free(hdp_cloud *c)
{
    if (!c)
        return;
    std::free(c->xyz);
    std::free(c->rgb);
    *c = hdp_cloud{};
}
