/* The C side of the bindings' bit-identity test: runs a script of libhdp
 * calls and prints each result, so that tests/bindings/test_localhdp.py can
 * make the same calls through Python and compare every score and the final
 * snapshot bit for bit.
 *   c_calls core SCRIPT SNAPSHOT_OUT   lines: "config key=value ...",
 *       "teach|correct LABEL n id:count ...", "ask n id:count ..." (counts
 *       and scores as C99 hex floats); prints "status NAME" per teach and
 *       correct, "ask NAME best i:score ..." per ask
 *   c_calls cloudbow DICT PCD...       prints "bow id:count ..." per cloud
 *   c_calls dictbuild OUT WORDS SEED PCD...
 *       describes the clouds, builds a dictionary of their spin images with
 *       the default parameters and saves it; prints "checksum HEX" */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hdp/features.h"
#include "hdp/hdp.h"

enum { MAX_WORDS = 4096, MAX_CATEGORIES = 64, LINE_MAX_BYTES = 1 << 16 };

static int config_field(hdp_config *c, const char *key, const char *value)
{
    const unsigned long long u = strtoull(value, NULL, 0);
    const double d = strtod(value, NULL);
    if (!strcmp(key, "method")) hdp_config_method_default(c, (hdp_method)u); /* first on the line */
    else if (!strcmp(key, "max_categories")) c->max_categories = (uint32_t)u;
    else if (!strcmp(key, "max_topics")) c->max_topics = (uint32_t)u;
    else if (!strcmp(key, "max_view_topics")) c->max_view_topics = (uint32_t)u;
    else if (!strcmp(key, "vocab_size")) c->vocab_size = (uint32_t)u;
    else if (!strcmp(key, "max_view_words")) c->max_view_words = (uint32_t)u;
    else if (!strcmp(key, "max_stored_views")) c->max_stored_views = (uint32_t)u;
    else if (!strcmp(key, "seed")) c->seed = u;
    else if (!strcmp(key, "eta")) c->eta = d;
    else return -1;
    return 0;
}

/* "n id:count ..." from *cursor into ids/counts. */
static int parse_bow(char **cursor, uint32_t *ids, hdp_real *counts, hdp_bow *bow)
{
    const char *n_text = strtok_r(NULL, " \n", cursor);
    const unsigned long n = n_text ? strtoul(n_text, NULL, 10) : MAX_WORDS + 1ul;
    if (n > MAX_WORDS)
        return -1;
    for (unsigned long i = 0; i < n; i++) {
        const char *tok = strtok_r(NULL, " \n", cursor);
        char *colon = tok ? strchr(tok, ':') : NULL;
        if (!colon)
            return -1;
        ids[i] = (uint32_t)strtoul(tok, NULL, 10);
        counts[i] = (hdp_real)strtod(colon + 1, NULL);
    }
    *bow = (hdp_bow){ids, counts, (uint32_t)n};
    return 0;
}

static hdp_model *make_model(char **cursor, void **arena)
{
    hdp_config cfg;
    hdp_config_default(&cfg);
    for (char *kv; (kv = strtok_r(NULL, " \n", cursor));) {
        char *eq = strchr(kv, '=');
        if (!eq)
            return NULL;
        *eq = '\0';
        if (config_field(&cfg, kv, eq + 1) != 0)
            return NULL;
    }
    hdp_model *m = NULL;
    const size_t bytes = hdp_arena_bytes(&cfg);
    *arena = bytes ? aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN)
                   : NULL;
    return *arena && hdp_init(&cfg, *arena, bytes, &m) == HDP_OK ? m : NULL;
}

static void print_ask(hdp_model *m, const hdp_bow *bow)
{
    uint32_t ranked[MAX_CATEGORIES];
    hdp_real scores[MAX_CATEGORIES];
    hdp_answer ans = {ranked, scores, MAX_CATEGORIES, 0, 0};
    const hdp_status st = hdp_ask(m, bow, &ans);
    printf("ask %s", hdp_status_name(st));
    for (uint32_t i = 0; st == HDP_OK && i < ans.n; i++)
        printf(" %" PRIu32 ":%a", ranked[i], (double)scores[i]);
    printf("\n");
}

static int write_snapshot(const hdp_model *m, const char *path)
{
    size_t n = hdp_encoded_bytes(m);
    void *buf = malloc(n);
    FILE *f = fopen(path, "wb");
    int ok = buf && f && hdp_encode(m, buf, n, &n) == HDP_OK && fwrite(buf, 1, n, f) == n;
    ok = (f && fclose(f) == 0) && ok;
    free(buf);
    return ok ? 0 : -1;
}

static int run_core(const char *script, const char *snapshot)
{
    FILE *in = fopen(script, "r");
    char *line = malloc(LINE_MAX_BYTES);
    static uint32_t ids[MAX_WORDS];
    static hdp_real counts[MAX_WORDS];
    hdp_model *m = NULL;
    void *arena = NULL;
    int rc = in && line ? 0 : 1;
    while (rc == 0 && fgets(line, LINE_MAX_BYTES, in)) {
        char *cursor;
        const char *op = strtok_r(line, " \n", &cursor);
        hdp_bow bow;
        if (op && !strcmp(op, "config")) {
            rc = (m = make_model(&cursor, &arena)) ? 0 : 1;
        } else if (op && m && (!strcmp(op, "teach") || !strcmp(op, "correct"))) {
            const char *label = strtok_r(NULL, " \n", &cursor);
            rc = label && parse_bow(&cursor, ids, counts, &bow) == 0 ? 0 : 1;
            if (rc == 0)
                printf("status %s\n", hdp_status_name(!strcmp(op, "teach") ? hdp_teach(m, label, &bow)
                                                                             : hdp_correct(m, label, &bow)));
        } else if (op && m && !strcmp(op, "ask")) {
            rc = parse_bow(&cursor, ids, counts, &bow) == 0 ? 0 : 1;
            if (rc == 0)
                print_ask(m, &bow);
        } else if (op) {
            rc = 1;
        }
    }
    if (rc == 0)
        rc = m && write_snapshot(m, snapshot) == 0 ? 0 : 1;
    if (rc != 0)
        fprintf(stderr, "c_calls: bad script %s\n", script);
    if (in)
        fclose(in);
    free(line);
    free(arena);
    return rc;
}

static int run_cloudbow(const char *dict_path, char **pcds, int n)
{
    hdp_dict *d = NULL;
    hdp_feat_status st = hdp_dict_load(dict_path, &d);
    const uint32_t cap = d ? hdp_dict_vocab(d) : 0;
    uint32_t *ids = malloc(cap * sizeof *ids + 1);
    hdp_real *counts = malloc(cap * sizeof *counts + 1);
    for (int i = 0; st == HDP_FEAT_OK && i < n; i++) {
        hdp_cloud c = {0};
        uint32_t words = 0;
        st = hdp_pcd_read(pcds[i], &c);
        if (st == HDP_FEAT_OK)
            st = hdp_feat_cloud_bow(d, c.xyz, c.n, c.viewpoint, ids, counts, cap, &words, NULL);
        printf("bow");
        for (uint32_t w = 0; st == HDP_FEAT_OK && w < words; w++)
            printf(" %" PRIu32 ":%a", ids[w], (double)counts[w]);
        printf("\n");
        hdp_cloud_free(&c);
    }
    if (st != HDP_FEAT_OK)
        fprintf(stderr, "c_calls: %s\n", hdp_feat_status_name(st));
    free(ids);
    free(counts);
    hdp_dict_free(d);
    return st == HDP_FEAT_OK ? 0 : 1;
}

/* Appends the spin images of one PCD file to *all (n_all rows of dim). */
static hdp_feat_status append_descriptors(const char *path, const hdp_feat_params *p, float **all, size_t *n_all)
{
    hdp_cloud c = {0};
    hdp_feat_view *v = NULL;
    hdp_feat_status st = hdp_pcd_read(path, &c);
    if (st == HDP_FEAT_OK)
        st = hdp_feat_describe(c.xyz, c.n, c.viewpoint, p, &v);
    const size_t dim = hdp_feat_descriptor_len(p), k = v ? hdp_feat_view_keypoints(v) : 0;
    float *grown = st == HDP_FEAT_OK ? realloc(*all, (*n_all + k) * dim * sizeof **all + 1) : NULL;
    if (st == HDP_FEAT_OK && !grown)
        st = HDP_FEAT_ERR_NO_MEMORY;
    if (grown) {
        memcpy(grown + *n_all * dim, hdp_feat_view_descriptors(v), k * dim * sizeof *grown);
        *all = grown;
        *n_all += k;
    }
    hdp_feat_view_free(v);
    hdp_cloud_free(&c);
    return st;
}

static int run_dictbuild(const char *out, uint32_t words, uint64_t seed, char **pcds, int n)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    float *all = NULL;
    size_t n_all = 0;
    hdp_feat_status st = HDP_FEAT_OK;
    for (int i = 0; st == HDP_FEAT_OK && i < n; i++)
        st = append_descriptors(pcds[i], &p, &all, &n_all);
    hdp_dict *d = NULL;
    if (st == HDP_FEAT_OK)
        st = hdp_dict_build(all, n_all, hdp_feat_descriptor_len(&p), &p, words, seed, 100, &d);
    if (st == HDP_FEAT_OK)
        st = hdp_dict_save(d, out);
    if (st == HDP_FEAT_OK)
        printf("checksum %016" PRIx64 "\n", hdp_dict_checksum(d));
    else
        fprintf(stderr, "c_calls: %s\n", hdp_feat_status_name(st));
    hdp_dict_free(d);
    free(all);
    return st == HDP_FEAT_OK ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc == 4 && !strcmp(argv[1], "core"))
        return run_core(argv[2], argv[3]);
    if (argc >= 4 && !strcmp(argv[1], "cloudbow"))
        return run_cloudbow(argv[2], argv + 3, argc - 3);
    if (argc >= 6 && !strcmp(argv[1], "dictbuild"))
        return run_dictbuild(argv[2], (uint32_t)strtoul(argv[3], NULL, 10), strtoull(argv[4], NULL, 10), argv + 5,
                             argc - 5);
    fprintf(stderr, "usage: c_calls core SCRIPT SNAPSHOT | cloudbow DICT PCD... | dictbuild OUT WORDS SEED PCD...\n");
    return 2;
}
