/* Core benchmark: C categories taught with `per` views each, then held-out
 * views asked, on one core. Prints and writes latency figures as JSON, and
 * writes the views so that the gensim peer (bench/peer_gensim.py) runs on the
 * same data. Budgets are checked by bench/report_core.py. HDP_BENCH_* variables
 * override configuration fields for the ablations in docs/core.md.
 *
 *   core_bench VOCAB VIEWS_OUT JSON_OUT [SEED] */
#define _GNU_SOURCE
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "support/heapcount.h"
#include "support/synth.h"
#include "hdp/hdp.h"
#include "hdp/openset.h"

/* Categories look like objects seen from several sides: 1 to 3 "shapes"
 * each, a shape mixing 1 or 2 topics of a shared pool, a view showing one
 * shape. */
enum { CATEGORIES = 51, TAUGHT = 7, HELD_OUT = 5, POOL_TOPICS = 40, MAX_SHAPES = 3 };
enum { TEACH_PASSES = 5, ASK_PASSES = 5 };
/* The shipped ask names the best category (hdp_answer capacity 1: pruned);
 * the runtime's recognizer ranks 16 (its result's MAX_RANKED). */
enum { ASK_TOP = 1, RUNTIME_RANKED = 16 };

/* CPU time of this thread: on the shared machine the wall clock also counts
 * the neighbours' time slices. The peer is timed the same way. */
static double now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec / 1e3;
}

static int by_value(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double percentile(double *x, size_t n, double p)
{
    qsort(x, n, sizeof *x, by_value);
    size_t i = (size_t)(p / 100.0 * (double)(n - 1) + 0.5);
    return x[i < n ? i : n - 1];
}

static void write_view(FILE *f, const char *split, uint32_t cat, const synth_view *v)
{
    fprintf(f, "%s\tc%u\t", split, cat);
    for (uint32_t i = 0; i < v->n; i++)
        fprintf(f, "%s%u:%g", i ? " " : "", v->ids[i], (double)v->counts[i]);
    fputc('\n', f);
}

static synth_view views[CATEGORIES][TAUGHT + HELD_OUT];
static synth_view extra; /* a further view, while the rings are filled */
static synth_shape shapes[CATEGORIES][MAX_SHAPES];
static uint32_t n_shapes[CATEGORIES];
static double runs[CATEGORIES * TAUGHT][TEACH_PASSES > ASK_PASSES ? TEACH_PASSES : ASK_PASSES];

/* The least of ASK_PASSES timings of one ask of the view for the top `top`
 * categories, in us; -1 when it fails. */
static double time_ask(hdp_model *m, const hdp_bow *bow, hdp_answer *ans)
{
    for (uint32_t pass = 0; pass < ASK_PASSES; pass++) {
        heapcount_on = 1;
        const double t0 = now_us();
        const hdp_status st = hdp_ask(m, bow, ans);
        runs[0][pass] = now_us() - t0;
        heapcount_on = 0;
        if (st != HDP_OK)
            return -1;
    }
    return percentile(runs[0], ASK_PASSES, 0);
}

/* The asks of every held-out view: the shipped one (the best category,
 * ASK_TOP; its latency into ask_us), the exhaustive one (every category's
 * score; into exhaustive_us) and the runtime's 16 ranked (into top16_us). */
typedef struct asks {
    double *ask_us, *exhaustive_us, *top16_us;
    size_t n, right, agree; /* views asked; shipped answers naming the view's category; the same best */
} asks;

static int time_asks(hdp_model *m, asks *a)
{
    uint32_t ranked[CATEGORIES], ranked_all[CATEGORIES];
    hdp_real scores[CATEGORIES], scores_all[CATEGORIES];
    a->n = a->right = a->agree = 0;
    for (uint32_t i = TAUGHT; i < TAUGHT + HELD_OUT; i++)
        for (uint32_t c = 0; c < CATEGORIES; c++) {
            const hdp_bow bow = synth_bow(&views[c][i]);
            hdp_answer ans = {ranked, scores, ASK_TOP, 0, 0}, all = {ranked_all, scores_all, CATEGORIES, 0, 0};
            hdp_answer top16 = {ranked_all, scores_all, RUNTIME_RANKED, 0, 0};
            a->top16_us[a->n] = time_ask(m, &bow, &top16);
            a->exhaustive_us[a->n] = time_ask(m, &bow, &all);
            a->ask_us[a->n] = time_ask(m, &bow, &ans);
            if (a->ask_us[a->n] < 0 || a->exhaustive_us[a->n] < 0 || a->top16_us[a->n] < 0)
                return 5;
            a->n++;
            a->agree += ans.best == all.best;
            hdp_category_info info;
            hdp_category(m, ans.best, &info);
            char want[8];
            snprintf(want, sizeof want, "c%u", c);
            a->right += strcmp(info.label, want) == 0;
        }
    return 0;
}

/* The open-set reading of every held-out view (include/hdp/openset.h): a
 * pruned ask for the top two (the confidence's margin), then hdp_open_set,
 * whose one pass over the best category's stored views is its whole cost.
 * Each timed ASK_PASSES times, the least kept: open_us the hdp_open_set
 * call, both_us the ask and it. */
static int time_open_set(hdp_model *m, double *open_us, double *both_us)
{
    uint32_t ranked[2];
    hdp_real scores[2];
    size_t n = 0;
    for (uint32_t i = TAUGHT; i < TAUGHT + HELD_OUT; i++)
        for (uint32_t c = 0; c < CATEGORIES; c++, n++) {
            const hdp_bow bow = synth_bow(&views[c][i]);
            hdp_answer ans = {ranked, scores, 2, 0, 0};
            for (uint32_t pass = 0; pass < ASK_PASSES; pass++) {
                hdp_open_answer o;
                heapcount_on = 1;
                const double t0 = now_us();
                hdp_status st = hdp_ask(m, &bow, &ans);
                const double t1 = now_us();
                if (st == HDP_OK)
                    st = hdp_open_set(m, &ans, &o);
                const double t2 = now_us();
                heapcount_on = 0;
                if (st != HDP_OK)
                    return 5;
                runs[0][pass] = t2 - t1;
                runs[1][pass] = t2 - t0;
            }
            open_us[n] = percentile(runs[0], ASK_PASSES, 0);
            both_us[n] = percentile(runs[1], ASK_PASSES, 0);
        }
    return 0;
}

/* Teaches every category further views of its shapes until its ring of
 * stored views is full: the ask's nearest-view term is then at its cost. */
static int fill_rings(hdp_model *m, synth_world *w, uint32_t stored, uint32_t max_view_words)
{
    for (uint32_t r = TAUGHT; r < stored; r++)
        for (uint32_t c = 0; c < CATEGORIES; c++) {
            char label[8];
            snprintf(label, sizeof label, "c%u", c);
            synth_draw_view(w, &shapes[c][r % n_shapes[c]], 150 + synth_uniform(w, 251), max_view_words, &extra);
            const hdp_bow bow = synth_bow(&extra);
            heapcount_on = 1;
            const hdp_status st = hdp_teach(m, label, &bow);
            heapcount_on = 0;
            if (st != HDP_OK)
                return 5;
        }
    return 0;
}

static void env_real(const char *name, double *field)
{
    const char *v = getenv(name);
    if (v)
        *field = atof(v);
}

static void env_u32(const char *name, uint32_t *field)
{
    const char *v = getenv(name);
    if (v)
        *field = (uint32_t)atoi(v);
}

/* An enum by the core's name (hdp_score_names, ...), or by number as before. */
static void env_enum(const char *name, const char *const *names, int *field)
{
    const char *v = getenv(name);
    const int found = v ? hdp_name_find(names, v) : -1;
    if (v)
        *field = found >= 0 ? found : atoi(v);
}

/* The HDP_BENCH_* variables of bench/ablate_core.sh. */
static void override_config(hdp_config *cfg)
{
    env_real("HDP_BENCH_ASK_TOLERANCE", &cfg->ask.tolerance);
    env_real("HDP_BENCH_ASK_PRUNE", &cfg->ask.prune_weight);
    env_real("HDP_BENCH_ASK_SCORE_TOL", &cfg->ask.score_tolerance);
    env_real("HDP_BENCH_ESTEP_PRUNE", &cfg->estep_prune_weight);
    env_real("HDP_BENCH_TAU0", &cfg->tau0);
    env_real("HDP_BENCH_KAPPA", &cfg->kappa);
    env_real("HDP_BENCH_ALPHA0", &cfg->alpha0);
    env_real("HDP_BENCH_GAMMA", &cfg->gamma);
    env_real("HDP_BENCH_ETA", &cfg->eta);
    env_real("HDP_BENCH_INIT_MASS", &cfg->init_mass);
    env_real("HDP_BENCH_NEAREST_WEIGHT", &cfg->ask.nearest_weight);
    env_real("HDP_BENCH_TOPIC_THRESHOLD", &cfg->ask.topic_threshold);
    env_u32("HDP_BENCH_REPLAY", &cfg->replay_views);
    env_u32("HDP_BENCH_STORED", &cfg->max_stored_views);
    env_u32("HDP_BENCH_PASSES", &cfg->teach_passes);
    env_u32("HDP_BENCH_TOPICS", &cfg->max_topics);
    env_u32("HDP_BENCH_VIEW_TOPICS", &cfg->max_view_topics);
    int e = (int)cfg->ask.score;
    env_enum("HDP_BENCH_SCORE", hdp_score_names, &e);
    cfg->ask.score = (hdp_score)e;
    e = (int)cfg->replay_order;
    env_enum("HDP_BENCH_REPLAY_ORDER", hdp_replay_names, &e);
    cfg->replay_order = (hdp_replay)e;
    e = (int)cfg->rate_step;
    env_enum("HDP_BENCH_RATE", hdp_rate_names, &e);
    cfg->rate_step = (hdp_rate)e;
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: %s VOCAB VIEWS_OUT JSON_OUT [SEED]\n", argv[0]);
        return 2;
    }
    const uint32_t vocab = (uint32_t)atoi(argv[1]);
    const uint64_t seed = argc > 4 ? strtoull(argv[4], NULL, 10) : 51;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(0, &one);
    sched_setaffinity(0, sizeof one, &one);

    hdp_config cfg;
    hdp_config_default(&cfg);
    override_config(&cfg);
    cfg.max_categories = CATEGORIES;
    cfg.vocab_size = vocab;
    cfg.max_view_words = vocab < 400 ? vocab : 400;
    const size_t bytes = hdp_arena_bytes(&cfg);
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    hdp_model *m;
    if (!arena || hdp_init(&cfg, arena, bytes, &m) != HDP_OK)
        return 3;

    synth_world w;
    if (synth_world_init(&w, vocab, POOL_TOPICS, 0.1, 0, seed))
        return 3;
    FILE *vf = fopen(argv[2], "w");
    if (!vf)
        return 4;
    for (uint32_t c = 0; c < CATEGORIES; c++) {
        n_shapes[c] = 1 + c % MAX_SHAPES;
        for (uint32_t s = 0; s < n_shapes[c]; s++)
            shapes[c][s] = synth_random_shape(&w, 1 + synth_uniform(&w, 2));
        for (uint32_t i = 0; i < TAUGHT + HELD_OUT; i++) {
            const synth_shape *shape = &shapes[c][i % n_shapes[c]];
            synth_draw_view(&w, shape, 150 + synth_uniform(&w, 251), cfg.max_view_words, &views[c][i]);
            write_view(vf, i < TAUGHT ? "teach" : "test", c, &views[c][i]);
        }
    }
    fclose(vf);

    /* The machine is shared and noisy, and noise only adds: every teach is
     * timed in TEACH_PASSES identical runs from a fresh model, every ask
     * ASK_PASSES times, and the least of each one's timings is its latency. */
    static double teach_us[CATEGORIES * TAUGHT], times[8][CATEGORIES * HELD_OUT];
    asks part = {times[0], times[1], times[2], 0, 0, 0}, full = {times[3], times[4], times[5], 0, 0, 0};
    size_t nt = 0;
    heapcount_calls = 0;
    for (uint32_t pass = 0; pass < TEACH_PASSES; pass++) {
        if (hdp_init(&cfg, arena, bytes, &m) != HDP_OK)
            return 3;
        nt = 0;
        for (uint32_t r = 0; r < TAUGHT; r++)
            for (uint32_t c = 0; c < CATEGORIES; c++) {
                char label[8];
                snprintf(label, sizeof label, "c%u", c);
                const hdp_bow bow = synth_bow(&views[c][r]);
                heapcount_on = 1;
                const double t0 = now_us();
                const hdp_status st = hdp_teach(m, label, &bow);
                runs[nt++][pass] = now_us() - t0;
                heapcount_on = 0;
                if (st != HDP_OK) {
                    fprintf(stderr, "teach: %s\n", hdp_status_str(st));
                    return 5;
                }
            }
    }
    for (size_t i = 0; i < nt; i++)
        teach_us[i] = percentile(runs[i], TEACH_PASSES, 0);
    if (time_asks(m, &part) != 0)
        return 5;
    uint32_t topics_min = 1000, topics_max = 0;
    double topics_mean = 0;
    for (uint32_t c = 0; c < CATEGORIES; c++) {
        hdp_category_info info;
        hdp_category(m, c, &info);
        topics_min = info.topics_used < topics_min ? info.topics_used : topics_min;
        topics_max = info.topics_used > topics_max ? info.topics_used : topics_max;
        topics_mean += info.topics_used / (double)CATEGORIES;
    }
    const double teach_p50 = percentile(teach_us, nt, 50), teach_p99 = percentile(teach_us, nt, 99);
    if (fill_rings(m, &w, cfg.max_stored_views, cfg.max_view_words) != 0 || time_asks(m, &full) != 0 ||
        time_open_set(m, times[6], times[7]) != 0)
        return 5;
    const size_t na = part.n;
    const double ask_p50 = percentile(part.ask_us, na, 50), ask_p99 = percentile(part.ask_us, na, 99);
    const double exh_p50 = percentile(part.exhaustive_us, na, 50), exh_p99 = percentile(part.exhaustive_us, na, 99);
    const double ask_full_p50 = percentile(full.ask_us, na, 50), ask_full_p99 = percentile(full.ask_us, na, 99);
    const double exh_full_p50 = percentile(full.exhaustive_us, na, 50);
    FILE *jf = fopen(argv[3], "w");
    if (!jf)
        return 4;
    fprintf(jf,
            "{\"vocab\": %u, \"categories\": %d, \"views_taught\": %d, \"views_asked\": %zu,\n"
            " \"teach_p50_us\": %.1f, \"teach_p99_us\": %.1f, \"ask_p50_us\": %.1f, \"ask_p99_us\": %.1f,\n"
            " \"arena_bytes\": %zu, \"heap_calls_inference\": %lu, \"accuracy\": %.4f,\n"
            " \"topics_used_min\": %u, \"topics_used_mean\": %.2f, \"topics_used_max\": %u,\n"
            " \"stored_views\": %u, \"ask_full_p50_us\": %.1f, \"ask_full_p99_us\": %.1f, \"accuracy_full\": %.4f,\n"
            " \"ask_exhaustive_p50_us\": %.1f, \"ask_exhaustive_p99_us\": %.1f, \"ask_speedup\": %.2f,\n"
            " \"ask_full_exhaustive_p50_us\": %.1f, \"ask_full_speedup\": %.2f, \"ask_agree_exhaustive_bench\": %.4f,\n"
            " \"ask_top16_p50_us\": %.1f, \"ask_top16_p99_us\": %.1f, \"ask_full_top16_p99_us\": %.1f,\n"
            " \"open_set_full_p50_us\": %.1f, \"open_set_full_p99_us\": %.1f, \"ask_top2_open_set_full_p99_us\": %.1f}\n",
            vocab, CATEGORIES, CATEGORIES * TAUGHT, na, teach_p50, teach_p99, ask_p50, ask_p99, bytes,
            heapcount_calls, (double)part.right / (double)na, topics_min, topics_mean, topics_max, cfg.max_stored_views,
            ask_full_p50, ask_full_p99, (double)full.right / (double)na, exh_p50, exh_p99, exh_p50 / ask_p50,
            exh_full_p50, exh_full_p50 / ask_full_p50, (double)(part.agree + full.agree) / (double)(2 * na),
            percentile(part.top16_us, na, 50), percentile(part.top16_us, na, 99), percentile(full.top16_us, na, 99),
            percentile(times[6], na, 50), percentile(times[6], na, 99), percentile(times[7], na, 99));
    fclose(jf);
    synth_world_free(&w);
    free(arena);
    return 0;
}
