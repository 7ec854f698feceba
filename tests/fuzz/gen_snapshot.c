/* Seeds for fuzz_snapshot: snapshots of models of every method, empty and
 * after a few teaches and a correction, written as <mode byte><bytes>, with
 * and without the reseal bit (see fuzz_snapshot.c). */
#include <stdio.h>
#include <stdlib.h>

#include "fuzz_file.h"
#include "fuzz_model.h"

static void write_seed(const char *dir, hdp_method method, uint32_t teaches, const hdp_model *m)
{
    size_t n = hdp_encoded_bytes(m), written = 0;
    uint8_t *buf = malloc(n + 1);
    if (!buf || hdp_encode(m, buf + 1, n, &written) != HDP_OK)
        exit(1);
    char name[64];
    for (int sealed = 0; sealed < 2; sealed++) {
        buf[0] = (uint8_t)((unsigned)method | (sealed ? 0x80u : 0u));
        snprintf(name, sizeof name, "method%d-teach%u%s", (int)method, teaches, sealed ? "-reseal" : "");
        seed_write(dir, name, buf, written + 1);
    }
    free(buf);
}

static void seeds_of(const char *dir, hdp_method method)
{
    static const char *labels[] = {"mug", "cup", "bowl"};
    hdp_config c;
    fuzz_core_config(&c, method);
    size_t bytes = hdp_arena_bytes(&c);
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    hdp_model *m;
    if (!arena || hdp_init(&c, arena, bytes, &m) != HDP_OK)
        exit(1);
    write_seed(dir, method, 0, m);
    uint32_t ids[FUZZ_VOCAB];
    hdp_real counts[FUZZ_VOCAB];
    hdp_bow v;
    for (uint32_t k = 0; k < 4; k++) {
        fuzz_view(k, 6 + k, ids, counts, &v);
        if (hdp_teach(m, labels[k % 3], &v) != HDP_OK)
            exit(1);
    }
    fuzz_view(9, 4, ids, counts, &v);
    if (hdp_correct(m, "cup", &v) != HDP_OK)
        exit(1);
    write_seed(dir, method, 4, m);
    free(arena);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gen_snapshot DIR\n");
        return 2;
    }
    for (int method = 0; method < HDP_METHOD_COUNT; method++)
        seeds_of(argv[1], (hdp_method)method);
    return 0;
}
