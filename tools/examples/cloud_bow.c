/* libhdp's perception pipeline from a C program: PCD views -> spin images ->
 * a dictionary built over them -> a bag of words per view -> one category
 * per directory name, taught with the first view of each and asked with the
 * others. Builds against an installed libhdp with pkg-config:
 *   cc -std=c11 -c cloud_bow.c $(pkg-config --cflags hdp-features)
 *   cc cloud_bow.o -o cloud_bow $(pkg-config --static --libs hdp-features)
 * Usage: cloud_bow WORDS DIR/LABEL/VIEW.pcd...  (views of one label adjacent) */
#define _POSIX_C_SOURCE 200809L
#include <hdp/features.h>
#include <hdp/hdp.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_VIEWS = 256, MAX_CATEGORIES = 32 };

static hdp_cloud clouds[MAX_VIEWS];
static char labels[MAX_VIEWS][HDP_LABEL_MAX];

/* Spin images of every cloud, stacked [n][dim]; NULL on error. */
static float *all_descriptors(int n, const hdp_feat_params *p, size_t *rows)
{
    const size_t dim = hdp_feat_descriptor_len(p);
    float *all = NULL;
    *rows = 0;
    for (int i = 0; i < n; i++) {
        hdp_feat_view *v = NULL;
        hdp_feat_status st = hdp_feat_describe(clouds[i].xyz, clouds[i].n, clouds[i].viewpoint, p, &v);
        const size_t k = v ? hdp_feat_view_keypoints(v) : 0;
        float *grown = st == HDP_FEAT_OK ? realloc(all, (*rows + k) * dim * sizeof *all + 1) : NULL;
        if (grown) {
            memcpy(grown + *rows * dim, hdp_feat_view_descriptors(v), k * dim * sizeof *all);
            all = grown;
            *rows += k;
        }
        hdp_feat_view_free(v);
        if (!grown) {
            fprintf(stderr, "view %d: %s\n", i, hdp_feat_status_str(st));
            free(all);
            return NULL;
        }
    }
    return all;
}

static int read_views(int n, char **paths)
{
    for (int i = 0; i < n; i++) {
        const hdp_feat_status st = hdp_pcd_read(paths[i], &clouds[i]);
        if (st != HDP_FEAT_OK) {
            fprintf(stderr, "%s: %s (%s)\n", paths[i], hdp_feat_status_name(st), hdp_feat_status_str(st));
            return -1;
        }
        char *copy = strdup(paths[i]);
        snprintf(labels[i], HDP_LABEL_MAX, "%s", copy ? basename(dirname(copy)) : "?");
        free(copy);
    }
    return 0;
}

int main(int argc, char **argv)
{
    const int n = argc - 2;
    const uint32_t words = argc > 2 ? (uint32_t)strtoul(argv[1], NULL, 10) : 0;
    if (n < 2 || n > MAX_VIEWS || words < 2) {
        fprintf(stderr, "usage: cloud_bow WORDS DIR/LABEL/VIEW.pcd...\n");
        return 2;
    }
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    size_t rows = 0;
    float *desc = read_views(n, argv + 2) == 0 ? all_descriptors(n, &p, &rows) : NULL;
    hdp_dict *dict = NULL;
    hdp_feat_status fst = desc ? hdp_dict_build(desc, rows, hdp_feat_descriptor_len(&p), &p, words, 1, 100, &dict)
                               : HDP_FEAT_ERR_NULL;
    free(desc);
    if (fst != HDP_FEAT_OK) {
        fprintf(stderr, "dictionary: %s\n", hdp_feat_status_str(fst));
        return 1;
    }
    const uint32_t vocab = hdp_dict_vocab(dict); /* the words and the shape words */
    printf("dictionary: %u words (vocabulary %u) over %zu spin images\n", words, vocab, rows);

    hdp_config cfg;
    hdp_config_default(&cfg);
    cfg.max_categories = MAX_CATEGORIES;
    cfg.vocab_size = cfg.max_view_words = vocab;
    const size_t bytes = hdp_arena_bytes(&cfg);
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    hdp_model *m = NULL;
    if (!arena || hdp_init(&cfg, arena, bytes, &m) != HDP_OK)
        return 1;
    uint32_t *ids = malloc(vocab * sizeof *ids), ranked[MAX_CATEGORIES];
    hdp_real *counts = malloc(vocab * sizeof *counts), scores[MAX_CATEGORIES];
    int asked = 0, right = 0;
    for (int i = 0; ids && counts && i < n; i++) {
        uint32_t nw = 0, keypoints = 0;
        fst = hdp_feat_cloud_bow(dict, clouds[i].xyz, clouds[i].n, clouds[i].viewpoint, ids, counts, vocab, &nw,
                                 &keypoints);
        if (fst != HDP_FEAT_OK)
            continue;
        const hdp_bow bow = {ids, counts, nw};
        uint32_t known;
        if (i == 0 || strcmp(labels[i], labels[i - 1]) != 0 || hdp_find(m, labels[i], &known) != HDP_OK) {
            const hdp_status st = hdp_teach(m, labels[i], &bow);
            printf("%-32s %4u key-points %3u words: taught as %s (%s)\n", argv[i + 2], keypoints, nw, labels[i],
                   hdp_status_str(st));
            continue;
        }
        hdp_answer ans = {ranked, scores, MAX_CATEGORIES, 0, 0};
        hdp_category_info info;
        if (hdp_ask(m, &bow, &ans) == HDP_OK && hdp_category(m, ans.best, &info) == HDP_OK) {
            printf("%-32s %4u key-points %3u words: named %s\n", argv[i + 2], keypoints, nw, info.label);
            asked++;
            right += strcmp(info.label, labels[i]) == 0;
        }
    }
    printf("%d of %d asked views named right\n", right, asked);
    for (int i = 0; i < n; i++)
        hdp_cloud_free(&clouds[i]);
    hdp_dict_free(dict);
    free(ids);
    free(counts);
    free(arena);
    return asked > 0 ? 0 : 1;
}
