// Seeds for fuzz_dict: dictionaries built by hdp_dict_build from a few
// synthetic descriptors and written by hdp_dict_save (version 2), and the same
// as a version-1 file (no shape fields), with and without the reseal bit (see
// fuzz_dict.cpp).
#include <cstdio>
#include <vector>

#include "fuzz_file.h"
#include "hdp/features.h"

// b (mode byte first) under both modes.
static void write_modes(const char *dir, uint32_t width, uint32_t words, const char *tag, std::vector<uint8_t> &b)
{
    char name[160];
    for (int mode = 0; mode < 2; mode++) {
        b[0] = uint8_t(mode);
        std::snprintf(name, sizeof name, "dict-iw%u-v%u%s-mode%d", width, words, tag, mode);
        seed_write(dir, name, b.data(), b.size());
    }
}

static void seed(const char *dir, uint32_t width, uint32_t words)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    p.image_width = width;
    const uint32_t dim = hdp_feat_descriptor_len(&p), n = 4 * words;
    std::vector<float> desc(size_t(n) * dim);
    for (size_t i = 0; i < desc.size(); i++)
        desc[i] = float((i * 2654435761u) % 1000) / 1000.0f;
    hdp_dict *d = nullptr;
    char path[600];
    std::snprintf(path, sizeof path, "%s/dict-iw%u-v%u.raw", dir, width, words);
    if (hdp_dict_build(desc.data(), n, dim, &p, words, 1, 20, &d) != HDP_FEAT_OK ||
        hdp_dict_save(d, path) != HDP_FEAT_OK)
        std::exit(1);
    hdp_dict_free(d);
    FILE *f = std::fopen(path, "rb");
    std::vector<uint8_t> b(1);
    for (int c; f && (c = std::fgetc(f)) != EOF;)
        b.push_back(uint8_t(c));
    if (f)
        std::fclose(f);
    std::remove(path);
    write_modes(dir, width, words, "", b);
    // version 1: the 56-byte header (mode byte first), version 1, no shape fields, resealed
    std::vector<uint8_t> v1(b.begin(), b.begin() + 1 + 56);
    v1[1 + 8] = 1;
    v1.insert(v1.end(), b.begin() + 1 + 80, b.end() - 8);
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 1; i < v1.size(); i++)
        h = (h ^ v1[i]) * 1099511628211ull;
    for (int i = 0; i < 8; i++)
        v1.push_back(uint8_t(h >> (8 * i)));
    write_modes(dir, width, words, "-v1", v1);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        std::fprintf(stderr, "usage: gen_dict DIR\n");
        return 2;
    }
    seed(argv[1], 2, 3);
    seed(argv[1], 3, 5);
    return 0;
}
