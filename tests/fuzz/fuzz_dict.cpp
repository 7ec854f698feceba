// libFuzzer target: the dictionary file reader (hdp_dict_load,
// include/hdp/features.h). Input: one mode byte (bit 0: reseal the file's
// trailing FNV-1a checksum, so mutations reach the parser behind it), then
// the file's bytes. An accepted dictionary must answer a nearest-word query.
#include <cstdlib>
#include <cstring>
#include <vector>

#include "fuzz_file.h"
#include "hdp/features.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

// The 64-bit FNV-1a of every byte before the last 8 (libhdp/features/dictfile.cpp).
static void reseal(std::vector<uint8_t> &b)
{
    if (b.size() < 8)
        return;
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i + 8 < b.size(); i++)
        h = (h ^ b[i]) * 1099511628211ull;
    for (int i = 0; i < 8; i++)
        b[b.size() - 8 + size_t(i)] = uint8_t(h >> (8 * i));
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    std::vector<uint8_t> b(data + 1, data + size);
    if (data[0] & 1)
        reseal(b);
    if (fuzz_write("words.dict", b.data(), b.size()) != 0)
        abort();
    char path[512];
    snprintf(path, sizeof path, "%s/words.dict", fuzz_dir());
    hdp_dict *d = nullptr;
    hdp_feat_status st = hdp_dict_load(path, &d);
    if (st >= HDP_FEAT_STATUS_COUNT || (st == HDP_FEAT_OK) != (d != nullptr))
        abort();
    if (d) {
        std::vector<float> q(hdp_dict_dim(d), 0.01f);
        uint32_t word = 0;
        if (hdp_dict_nearest(d, q.data(), 1, &word) != HDP_FEAT_OK || word >= hdp_dict_words(d) ||
            hdp_dict_vocab(d) < hdp_dict_words(d))
            abort();
    }
    hdp_dict_free(d);
    return 0;
}
