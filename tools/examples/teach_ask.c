/* libhdp in a firmware-style program: a static arena, teach / ask / correct,
 * a snapshot restored into a second model, and a refused view. Builds
 * against an installed libhdp with nothing but pkg-config:
 *   cc -std=c11 teach_ask.c $(pkg-config --static --cflags --libs hdp)
 * The views are synthetic (three categories over disjoint word ranges), so
 * the program checks its own results: exit status 0 when every fresh view is
 * named right and the restored model answers as the original. */
#include <hdp/hdp.h>
#include <stdio.h>
#include <string.h>

enum { CATEGORIES = 3, VOCAB = 24, WORDS_PER_CATEGORY = VOCAB / CATEGORIES };

static _Alignas(HDP_ARENA_ALIGN) unsigned char arena[2][1u << 20];
static unsigned char snapshot[1u << 20];
static const char *const labels[CATEGORIES] = {"mug", "bowl", "plate"};

/* A view of category c: its 8 words with counts varying by `seed`. */
static hdp_bow make_view(int c, unsigned seed, uint32_t *ids, hdp_real *counts)
{
    for (int i = 0; i < WORDS_PER_CATEGORY; i++) {
        ids[i] = (uint32_t)(c * WORDS_PER_CATEGORY + i);
        counts[i] = (hdp_real)(1 + (seed * 7u + (unsigned)i * 3u) % 9u);
    }
    return (hdp_bow){ids, counts, WORDS_PER_CATEGORY};
}

static hdp_model *init_model(const hdp_config *cfg, unsigned char *mem)
{
    hdp_model *m = NULL;
    const size_t bytes = hdp_arena_bytes(cfg);
    const hdp_status st = bytes <= sizeof arena[0] ? hdp_init(cfg, mem, bytes, &m) : HDP_ERR_ARENA_SMALL;
    if (st != HDP_OK)
        fprintf(stderr, "init: %s (%s)\n", hdp_status_name(st), hdp_status_str(st));
    return m;
}

/* The best label for a view, or NULL. */
static const char *best_label(hdp_model *m, const hdp_bow *view)
{
    uint32_t ranked[CATEGORIES];
    hdp_real scores[CATEGORIES];
    hdp_answer ans = {ranked, scores, CATEGORIES, 0, 0};
    hdp_category_info info;
    if (hdp_ask(m, view, &ans) != HDP_OK || hdp_category(m, ans.best, &info) != HDP_OK)
        return NULL;
    return info.label;
}

int main(void)
{
    hdp_config cfg;
    hdp_config_default(&cfg);
    cfg.max_categories = CATEGORIES;
    cfg.max_topics = 20;
    cfg.vocab_size = VOCAB;
    cfg.max_view_words = VOCAB;
    hdp_model *m = init_model(&cfg, arena[0]);
    if (!m)
        return 1;
    printf("arena: %zu bytes, all the memory the model will use\n", hdp_arena_bytes(&cfg));

    uint32_t ids[VOCAB];
    hdp_real counts[VOCAB];
    for (unsigned view = 0; view < 3; view++)
        for (int c = 0; c < CATEGORIES; c++) {
            const hdp_bow v = make_view(c, view, ids, counts);
            const hdp_status st = hdp_teach(m, labels[c], &v);
            if (st != HDP_OK) {
                fprintf(stderr, "teach: %s\n", hdp_status_str(st));
                return 1;
            }
        }
    int right = 0;
    for (int c = 0; c < CATEGORIES; c++) {
        const hdp_bow v = make_view(c, 100u + (unsigned)c, ids, counts);
        const char *label = best_label(m, &v);
        printf("a fresh %s view is named %s\n", labels[c], label ? label : "(error)");
        right += label && strcmp(label, labels[c]) == 0;
    }
    const hdp_bow fix = make_view(1, 200, ids, counts);
    hdp_status st = hdp_correct(m, "bowl", &fix); /* corrective feedback to a known label */

    size_t n = 0;
    if (st == HDP_OK)
        st = hdp_encode(m, snapshot, sizeof snapshot, &n);
    hdp_model *restored = st == HDP_OK ? init_model(&cfg, arena[1]) : NULL;
    if (restored)
        st = hdp_decode(restored, snapshot, n);
    const hdp_bow probe = make_view(2, 300, ids, counts);
    const char *a = best_label(m, &probe), *b = restored ? best_label(restored, &probe) : NULL;
    const int same = st == HDP_OK && a && b && strcmp(a, b) == 0;
    printf("snapshot: %zu bytes; the restored model %s\n", n, same ? "answers alike" : "differs");

    uint32_t bad_id = VOCAB + 5;
    hdp_real one = 1;
    const hdp_bow bad = {&bad_id, &one, 1};
    st = hdp_teach(m, "mug", &bad);
    printf("a view with word %u: %s (%s); the model is unchanged\n", bad_id, hdp_status_name(st), hdp_status_str(st));
    return right == CATEGORIES && same && st == HDP_ERR_WORD_ID ? 0 : 1;
}
