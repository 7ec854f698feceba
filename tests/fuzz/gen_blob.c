/* Seeds for fuzz_blob: category blobs (hdp_category_export) of models of
 * every per-category method, after a few teaches and a correction, written
 * as <mode byte><bytes>, with and without the reseal bit (fuzz_blob.c). */
#include <stdio.h>
#include <stdlib.h>

#include "fuzz_file.h"
#include "fuzz_model.h"

static void seeds_of(const char *dir, hdp_method method)
{
    static const char *labels[] = {"mug", "cup", "bowl"};
    hdp_config c;
    fuzz_core_config(&c, method);
    size_t bytes = hdp_arena_bytes(&c);
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    hdp_model *m;
    if (!arena || hdp_init(&c, arena, bytes, &m) != HDP_OK || hdp_set_origin(m, "seed-robot") != HDP_OK ||
        hdp_set_clock(m, 1766534400000u) != HDP_OK)
        exit(1);
    uint32_t ids[FUZZ_VOCAB];
    hdp_real counts[FUZZ_VOCAB];
    hdp_bow v;
    for (uint32_t k = 0; k < 7; k++) { /* mug's ring of 3 wraps */
        fuzz_view(k + 20, 6 + k % 4, ids, counts, &v);
        if (hdp_teach(m, labels[k % 3 == 2 ? 0 : k % 3], &v) != HDP_OK)
            exit(1);
    }
    fuzz_view(9, 4, ids, counts, &v);
    if (hdp_correct(m, "cup", &v) != HDP_OK)
        exit(1);
    static uint8_t buf[1 << 20];
    for (int l = 0; l < 2; l++) {
        size_t n = 0;
        if (hdp_category_export(m, labels[l], buf + 1, sizeof buf - 1, &n) != HDP_OK)
            exit(1);
        for (int sealed = 0; sealed < 2; sealed++) {
            char name[64];
            buf[0] = (uint8_t)((unsigned)method | (sealed ? 0x80u : 0u));
            snprintf(name, sizeof name, "method%d-%s%s", (int)method, labels[l], sealed ? "-reseal" : "");
            seed_write(dir, name, buf, n + 1);
        }
    }
    free(arena);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gen_blob DIR\n");
        return 2;
    }
    const hdp_method portable[] = {HDP_METHOD_LOCAL_HDP, HDP_METHOD_LOCAL_LDA, HDP_METHOD_BOW,
                                   HDP_METHOD_BOW_CATEGORY};
    for (size_t i = 0; i < sizeof portable / sizeof portable[0]; i++)
        seeds_of(argv[1], portable[i]);
    return 0;
}
