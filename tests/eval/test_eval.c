/* The evaluation (issue 7): folds, the simulated teacher's rules and metrics
 * on scripted learners, identical orders for every learner, reading BoW
 * files, user manifests and class folders, unknown instances, both tools
 * end to end on a small separable task, the pipe learner's protocol, the
 * gensim peer in both tools, output folders made or refused before work. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "evaldata.h"
#include "folds.h"
#include "hdp/features.h"
#include "peer.h"
#include "protocol.h"

static char tmp[256];

static void path_in_tmp(char *out, size_t bytes, const char *name)
{
    snprintf(out, bytes, "%s/%s", tmp, name);
}

/* A BoW TSV of `classes` x `instances` x `views`, class c's views drawn from
 * its own 6 of 60 words, c * 6 .. c * 6 + 5 (separable), or with overlap
 * word w one of c * 6 + 3w .. c * 6 + 3w + 2, most of them the next classes'
 * too (a task no learner gets all right); instance "" for the views of
 * instance `unknown_instance` (-1: none). */
static void write_bow_words(const char *path, uint32_t classes, uint32_t instances, uint32_t views,
                            int unknown_instance, int overlap)
{
    FILE *f = fopen(path, "w");
    uint64_t s = 7;
    fprintf(f, "# hdp-bow 1\twords 60\tdict 0\tiw 8\tvs 0.03\tsl 0.1\nview_id\tclass\tinstance\tkeypoints\twords\n");
    for (uint32_t c = 0; c < classes; c++)
        for (uint32_t i = 0; i < instances; i++)
            for (uint32_t v = 0; v < views; v++) {
                fprintf(f, "c%u_%u_%u\tclass%u\t", c, i, v, c);
                if ((int)i != unknown_instance)
                    fprintf(f, "class%u_%03u", c, i);
                fprintf(f, "\t30\t");
                for (uint32_t w = 0; w < 6; w++) {
                    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
                    const uint32_t word = overlap ? c * 6 + 3 * w + (uint32_t)(s >> 40) % 3 : c * 6 + w;
                    fprintf(f, "%s%u:%u", w ? " " : "", word, 1 + (unsigned)((s >> 33) % 9));
                }
                fprintf(f, "\n");
            }
    fclose(f);
}

static void write_bow(const char *path, uint32_t classes, uint32_t instances, uint32_t views, int unknown_instance)
{
    write_bow_words(path, classes, instances, views, unknown_instance, 0);
}

static int load_bow(const char *name, uint32_t classes, uint32_t instances, uint32_t views, int unknown,
                    ev_data *d)
{
    char path[512], err[256];
    ev_options o;
    ev_options_default(&o);
    path_in_tmp(path, sizeof path, name);
    write_bow(path, classes, instances, views, unknown);
    o.input = path;
    return ev_load(&o, d, err, sizeof err);
}

/* ---- folds ---------------------------------------------------------------- */

static void folds_by_instance_keep_each_instance_on_one_side(void)
{
    ev_data d;
    CHECK(load_bow("inst.tsv", 3, 12, 4, -1, &d) == 0);
    uint32_t *fold = calloc(d.n_views, 4), *order = calloc(d.n_views, 4), *inst_fold = calloc(d.n_instances, 4);
    for (uint64_t seed = 1; seed <= 5; seed++) {
        CHECK(ev_folds(&d, EV_BY_INSTANCE, 10, seed, fold, order) == 0);
        for (uint32_t i = 0; i < d.n_instances; i++)
            inst_fold[i] = UINT32_MAX;
        for (uint32_t v = 0; v < d.n_views; v++) {
            uint32_t *f = &inst_fold[d.view_instance[v]];
            CHECK_MSG(*f == UINT32_MAX || *f == fold[v], "instance %u in folds %u and %u", d.view_instance[v], *f,
                      fold[v]);
            *f = fold[v];
        }
        /* every class keeps training views in every fold (12 instances over 10 folds) */
        for (uint32_t f = 0; f < 10; f++)
            for (uint32_t c = 0; c < 3; c++) {
                uint32_t train = 0;
                for (uint32_t v = 0; v < d.n_views; v++)
                    train += d.view_class[v] == c && fold[v] != f;
                CHECK(train > 0);
            }
    }
    free(fold);
    free(order);
    free(inst_fold);
    ev_free(&d);
}

static void folds_by_view_test_every_view_once_per_permutation(void)
{
    ev_data d;
    CHECK(load_bow("view.tsv", 3, 4, 9, -1, &d) == 0);
    uint32_t *fold = calloc(d.n_views, 4), *order = calloc(d.n_views, 4), *seen = calloc(d.n_views, 4);
    uint32_t size[10] = {0};
    CHECK(ev_folds(&d, EV_BY_VIEW, 10, 3, fold, order) == 0);
    for (uint32_t v = 0; v < d.n_views; v++) {
        CHECK(fold[v] < 10);
        size[fold[v]]++;
        seen[order[v]]++;
    }
    for (uint32_t v = 0; v < d.n_views; v++)
        CHECK_MSG(seen[v] == 1, "view %u taught %u times per fold pass", v, seen[v]);
    uint32_t lo = UINT32_MAX, hi = 0;
    for (int f = 0; f < 10; f++)
        lo = size[f] < lo ? size[f] : lo, hi = size[f] > hi ? size[f] : hi;
    CHECK_MSG(hi - lo <= 1, "fold sizes %u..%u", lo, hi);
    free(fold);
    free(order);
    free(seen);
    ev_free(&d);
}

static void folds_are_a_function_of_the_seed(void)
{
    ev_data d;
    CHECK(load_bow("seed.tsv", 3, 5, 6, -1, &d) == 0);
    uint32_t n = d.n_views, *a = calloc(n, 4), *b = calloc(n, 4), *oa = calloc(n, 4), *ob = calloc(n, 4);
    CHECK(ev_folds(&d, EV_BY_INSTANCE, 10, 9, a, oa) == 0 && ev_folds(&d, EV_BY_INSTANCE, 10, 9, b, ob) == 0);
    CHECK(memcmp(a, b, n * 4) == 0 && memcmp(oa, ob, n * 4) == 0);
    CHECK(ev_folds(&d, EV_BY_INSTANCE, 10, 10, b, ob) == 0);
    CHECK(memcmp(a, b, n * 4) != 0 && memcmp(oa, ob, n * 4) != 0);
    free(a), free(b), free(oa), free(ob);
    ev_free(&d);
}

static void unknown_instances_are_their_own_and_reported(void)
{
    ev_data d;
    char about[1024];
    CHECK(load_bow("unknown.tsv", 2, 3, 4, 1, &d) == 0); /* instance 1 of each class unnamed */
    CHECK(d.n_views == 24);
    CHECK(d.unknown_instances == 8);
    CHECK_MSG(d.n_instances == 2 * 2 + 8, "%u instances", d.n_instances);
    ev_describe(&d, about, sizeof about);
    CHECK_MSG(strstr(about, "8 views have no instance") != NULL, "%s", about);
    ev_free(&d);
}

/* ---- the simulated teacher on scripted learners --------------------------- */

typedef struct script {
    const tp_dataset *data;
    int mode;                 /* 0 always right, 1 always wrong, 2 wrong twice after each new category,
                                 3 right on the first category only */
    uint32_t since_new;       /* answers since the last new category */
    uint32_t first;           /* the first category taught */
    uint32_t learned;
    uint32_t stored[64];      /* teaches and corrections per category */
    uint32_t intro[64];       /* introduction order */
    const hdp_bow *shown[64][256]; /* views shown per category, in order */
    uint32_t n_shown[64];
} script;

static uint32_t category_of(const script *s, const hdp_bow *v)
{
    for (uint32_t c = 0; c < s->data->n_categories; c++) {
        const tp_category *cat = &s->data->categories[c];
        if (v >= cat->views && v < cat->views + cat->n_views)
            return c;
    }
    return UINT32_MAX;
}

static void show(script *s, uint32_t c, const hdp_bow *v)
{
    if (s->n_shown[c] < 256)
        s->shown[c][s->n_shown[c]++] = v;
}

static int s_teach(void *user, const char *label, const hdp_bow *v)
{
    script *s = user;
    uint32_t c = category_of(s, v);
    (void)label;
    if (s->stored[c] == 0) {
        s->intro[s->learned++] = c;
        s->since_new = 0;
    }
    s->stored[c]++;
    show(s, c, v);
    return 0;
}

static int s_correct(void *user, const char *label, const hdp_bow *v)
{
    script *s = user;
    (void)label;
    s->stored[category_of(s, v)]++;
    return 0;
}

static int s_ask(void *user, const hdp_bow *v, char best[HDP_LABEL_MAX])
{
    script *s = user;
    uint32_t c = category_of(s, v);
    int right = s->mode == 0 || (s->mode == 2 && s->since_new >= 2) || (s->mode == 3 && c == s->intro[0]);
    show(s, c, v);
    s->since_new++;
    snprintf(best, HDP_LABEL_MAX, "%s", right ? s->data->categories[c].label : "nothing");
    return 0;
}

static int s_stored(void *user, double *mean)
{
    script *s = user;
    uint32_t total = 0;
    for (uint32_t c = 0; c < s->learned; c++)
        total += s->stored[s->intro[c]];
    *mean = s->learned ? (double)total / s->learned : 0;
    return 0;
}

/* C categories of n views each (the views' words are never read by the script). */
typedef struct fake {
    tp_category cats[8];
    hdp_bow views[8][200];
    tp_dataset data;
} fake;

static void fake_make(fake *f, uint32_t C, uint32_t n)
{
    memset(f, 0, sizeof *f);
    for (uint32_t c = 0; c < C; c++) {
        snprintf(f->cats[c].label, HDP_LABEL_MAX, "cat%u", c);
        f->cats[c].n_views = n;
        f->cats[c].views = f->views[c];
    }
    f->data = (tp_dataset){C, f->cats};
}

static script *run_script(const fake *f, int mode, uint64_t seed, tp_result *r)
{
    script *s = calloc(1, sizeof *s);
    s->data = &f->data;
    s->mode = mode;
    tp_learner L = {s, s_teach, s_correct, s_ask, s_stored};
    if (tp_run(&f->data, seed, &L, NULL, NULL, r) != 0) {
        free(s);
        return NULL;
    }
    return s;
}

static fake F;

/* A scripted run over C categories of n views; 0 when the protocol ran. */
static int scripted(uint32_t C, uint32_t n, int mode, uint64_t seed, tp_result *r)
{
    fake_make(&F, C, n);
    script *s = run_script(&F, mode, seed, r);
    int ran = s != NULL;
    free(s);
    return ran ? 0 : -1;
}

static void teacher_always_right_learns_all_in_n_questions_each(void)
{
    tp_result r;
    CHECK(scripted(6, 40, 0, 1, &r) == 0);
    CHECK_MSG(r.stop == TP_STOP_LACK_OF_DATA, "%s", tp_stop_str(r.stop));
    CHECK(r.learned == 6);
    CHECK_MSG(r.iterations == 1 + 2 + 3 + 4 + 5 + 6, "%u iterations, want 21 (n per n-th category)", r.iterations);
    CHECK(r.teaches == 18 && r.gca == 1.0 && r.apa == 1.0 && r.aic == 3.0);
}

static void teacher_always_wrong_stops_at_the_breakpoint(void)
{
    tp_result r;
    CHECK(scripted(3, 150, 1, 1, &r) == 0);
    CHECK_MSG(r.stop == TP_STOP_BREAKPOINT, "%s", tp_stop_str(r.stop));
    CHECK(r.learned == 1);
    CHECK_MSG(r.iterations == 3 + 100, "%u iterations, want a full window of 3 then 100", r.iterations);
    CHECK(r.gca == 0.0 && r.aic == 3.0 + 103.0);
}

/* Wrong twice after each new category, then right: the sliding window of 3n
 * drops the wrong answers (n = 1: after 5 questions, n = 2: 7); a window of
 * every answer since the category would need 7 for n = 1, and a threshold of
 * 2/3 or less would pass at 6 for n >= 2. */
static void teacher_window_and_threshold_pinned(void)
{
    tp_result r;
    CHECK(scripted(4, 60, 2, 2, &r) == 0);
    CHECK(r.stop == TP_STOP_LACK_OF_DATA && r.learned == 4);
    CHECK_MSG(r.iterations == 5 + 7 + 7 + 7, "%u iterations, want 26", r.iterations);
    CHECK(r.correct == 26 - 8);
}

/* Right on the first category only: 1 question, then alternating right and
 * wrong until the breakpoint (window 6 + 100). By hand: 107 questions, 54
 * right; GCA 54/107; APA (54/54 + 0/53) / 2; AIC (3 + (3 + 53)) / 2. */
static void teacher_metrics_equal_hand_computed_values(void)
{
    tp_result r;
    CHECK(scripted(2, 150, 3, 4, &r) == 0);
    CHECK_MSG(r.stop == TP_STOP_BREAKPOINT && r.learned == 2, "%s, %u", tp_stop_str(r.stop), r.learned);
    CHECK_MSG(r.iterations == 107 && r.correct == 54, "%u iterations, %u right", r.iterations, r.correct);
    CHECK(fabs(r.gca - 54.0 / 107.0) < 1e-12);
    CHECK(fabs(r.apa - 0.5) < 1e-12);
    CHECK(fabs(r.aic - 29.5) < 1e-12);
}

static int is_prefix(const hdp_bow *const *a, uint32_t na, const hdp_bow *const *b, uint32_t nb)
{
    uint32_t n = na < nb ? na : nb;
    return memcmp(a, b, n * sizeof *a) == 0;
}

/* Two learners that behave differently see the categories in the same order
 * and each category's views in the same order (one a prefix of the other). */
static void teacher_orders_identical_for_every_learner(void)
{
    fake_make(&F, 6, 60);
    tp_result r1, r2, r3;
    script *a = run_script(&F, 0, 11, &r1), *b = run_script(&F, 2, 11, &r2), *c = run_script(&F, 0, 12, &r3);
    CHECK(a && b && c);
    CHECK(r1.iterations != r2.iterations);
    CHECK(memcmp(a->intro, b->intro, sizeof a->intro) == 0);
    for (uint32_t k = 0; k < 6; k++)
        CHECK_MSG(is_prefix(a->shown[k], a->n_shown[k], b->shown[k], b->n_shown[k]), "category %u", k);
    int differs = memcmp(a->intro, c->intro, sizeof a->intro) != 0;
    for (uint32_t k = 0; k < 6; k++)
        differs |= !is_prefix(a->shown[k], a->n_shown[k], c->shown[k], c->n_shown[k]);
    CHECK(differs);
    free(a), free(b), free(c);
}

/* ---- manifests and folders (real PCD files through hdp-dict and hdp-bow) -- */

/* A partial view of a box (class 0) or a sphere (class 1), ~1 cm spacing, 0.3 m. */
static void write_shape(const char *path, int shape, int k, int binary, int colour)
{
    size_t cap = 4000, n = 0;
    hdp_cloud c = {calloc(cap * 3, sizeof(float)), colour ? calloc(cap * 3, 1) : NULL, 0, {0, 0, 0}};
    for (int i = 0; i < 30; i++)
        for (int j = 0; j < 30; j++)
            for (int face = 0; face < 3 && n < cap; face++) {
                float u = 0.01f * (float)i, v = 0.01f * (float)j, *p = &c.xyz[3 * n];
                if (shape == 0) {
                    float q[3][3] = {{u, v, 0}, {u, 0, v}, {0, u, v}};
                    memcpy(p, q[face], sizeof q[face]);
                } else if (face == 0) {
                    float th = 3.14159f * (float)i / 30, ph = 3.14159f * (float)j / 30;
                    p[0] = 0.15f * sinf(th) * cosf(ph), p[1] = 0.15f * sinf(th) * sinf(ph), p[2] = 0.15f * cosf(th);
                } else
                    continue;
                p[2] += 1.0f + 0.001f * (float)k;
                if (colour)
                    c.rgb[3 * n] = (uint8_t)(40 * face);
                n++;
            }
    c.n = n;
    hdp_pcd_write(path, &c, binary);
    free(c.xyz);
    free(c.rgb);
}

static int features_options(ev_options *o, const char *input, const char *work)
{
    ev_options_default(o);
    o->input = input;
    o->work = work;
    o->tools = TOOLS_DIR;
    o->feat.words = 6;
    o->jobs = 1;
    return 0;
}

static uint32_t methods_of(const char *list)
{
    ev_options o;
    char flag[] = "--methods", value[64], err[128];
    char *argv[] = {flag, value};
    int i = 0;
    snprintf(value, sizeof value, "%s", list);
    ev_options_default(&o);
    return ev_parse_option(&o, 2, argv, &i, err, sizeof err) == 1 ? o.methods : 0;
}

static void methods_list_all_keeps_a_named_peer(void)
{
    const uint32_t core = (1u << HDP_METHOD_COUNT) - 1u, peer = 1u << EV_METHOD_PEER;
    CHECK(methods_of("all") == core);
    CHECK(methods_of("gensim_local_hdp,all") == (core | peer));
    CHECK(methods_of("all,gensim_local_hdp") == (core | peer));
    CHECK(methods_of("bow,local_hdp") == ((1u << HDP_METHOD_BOW) | (1u << HDP_METHOD_LOCAL_HDP)));
    CHECK(methods_of("bow,nonesuch") == 0);
}

static void reads_a_user_manifest_ascii_binary_colour(void)
{
    char dir[512], man[512], work[512], p[600], err[512];
    path_in_tmp(dir, sizeof dir, "clouds");
    path_in_tmp(man, sizeof man, "clouds/mine.tsv");
    path_in_tmp(work, sizeof work, "work1");
    mkdir(dir, 0777);
    FILE *f = fopen(man, "w");
    fprintf(f, "# my own recordings\nclass\tinstance\tpath\n");
    for (int k = 0; k < 6; k++) {
        snprintf(p, sizeof p, "%s/v%d.pcd", dir, k);
        write_shape(p, k % 2, k, k % 3 == 0, k % 2 == 0);
        fprintf(f, "%s\t%s\tv%d.pcd\n", k % 2 ? "ball" : "box", k < 4 ? (k % 2 ? "ball_a" : "box_a") : "", k);
    }
    fclose(f);
    ev_options o;
    ev_data d;
    features_options(&o, man, work);
    int rc = ev_load(&o, &d, err, sizeof err);
    CHECK_MSG(rc == 0, "%s", err);
    CHECK(d.set.data.n_categories == 2 && d.n_views == 6);
    CHECK_MSG(d.unknown_instances == 2 && d.n_instances == 4, "%u unknown, %u instances", d.unknown_instances,
              d.n_instances);
    const ev_features *sh = &o.feat; /* 6 spin-image words, then the shape channel's */
    CHECK_MSG(d.vocab == 6 + sh->shape_bins + 3 * sh->extent_bins, "vocab %u", d.vocab);
    for (uint32_t v = 0; v < d.n_views; v++)
        CHECK(d.set.views[v].n > 0);
    ev_free(&d);
}

static void reads_a_class_folder(void)
{
    char root[512], p[700], err[512], work[512];
    path_in_tmp(root, sizeof root, "folder");
    path_in_tmp(work, sizeof work, "work2");
    mkdir(root, 0777);
    const char *cls[2] = {"box", "ball"};
    for (int c = 0; c < 2; c++) {
        snprintf(p, sizeof p, "%s/%s", root, cls[c]);
        mkdir(p, 0777);
        for (int k = 0; k < 3; k++) {
            snprintf(p, sizeof p, "%s/%s/view%d.pcd", root, cls[c], k);
            write_shape(p, c, k, k == 1, k == 2);
        }
    }
    snprintf(p, sizeof p, "%s/box/notes.txt", root);
    fclose(fopen(p, "w"));
    ev_options o;
    ev_data d;
    features_options(&o, root, work);
    int rc = ev_load(&o, &d, err, sizeof err);
    CHECK_MSG(rc == 0, "%s", err);
    CHECK_MSG(d.set.data.n_categories == 2 && d.n_views == 6, "%u classes, %u views", d.set.data.n_categories,
              d.n_views);
    CHECK(strcmp(d.set.data.categories[0].label, "ball") == 0);
    CHECK(d.unknown_instances == 6 && d.n_instances == 6);
    ev_free(&d);
}

/* ---- the tools end to end -------------------------------------------------- */

/* The first bytes of a file as a string; 0, or -1 when it cannot be read. */
static int read_text(const char *path, char *buf, size_t bytes)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    size_t n = fread(buf, 1, bytes - 1, f);
    fclose(f);
    buf[n] = '\0';
    return 0;
}

static int run(const char *cmd)
{
    char full[4096];
    snprintf(full, sizeof full, "%s >%s/tool.log 2>&1", cmd, tmp);
    return system(full);
}

static void offline_tool_separable_task_is_learned(void)
{
    char bow[512], json[512], cmd[1600], buf[4096] = "";
    path_in_tmp(bow, sizeof bow, "sep.tsv");
    path_in_tmp(json, sizeof json, "offline.json");
    write_bow(bow, 3, 10, 4, -1);
    snprintf(cmd, sizeof cmd, "%s/hdp-eval-offline --input %s --methods local_hdp,bow --permutations 2 --json %s",
             TOOLS_DIR, bow, json);
    CHECK(run(cmd) == 0);
    CHECK(read_text(json, buf, sizeof buf) == 0);
    double view = 0, inst = 0;
    const char *p = strstr(buf, "\"local_hdp\"");
    CHECK_MSG(p && sscanf(strstr(p, "view_folds\": ") + 13, "%lf", &view) == 1 &&
                  sscanf(strstr(p, "instance_folds\": ") + 17, "%lf", &inst) == 1,
              "%s", buf);
    CHECK_MSG(view > 0.95 && inst > 0.95, "accuracy %.3f / %.3f on a separable task", view, inst);
}

static void open_ended_tool_learns_every_category_and_writes_traces(void)
{
    char bow[512], json[512], cmd[1600], buf[4096] = "", trace[512];
    path_in_tmp(bow, sizeof bow, "sep5.tsv");
    path_in_tmp(json, sizeof json, "open.json");
    path_in_tmp(trace, sizeof trace, "open_ended_trace.tsv");
    write_bow(bow, 5, 4, 5, -1);
    snprintf(cmd, sizeof cmd, "%s/hdp-eval-open-ended --input %s --methods local_hdp --experiments 3 --out %s --json %s",
             TOOLS_DIR, bow, tmp, json);
    CHECK(run(cmd) == 0);
    CHECK(read_text(json, buf, sizeof buf) == 0);
    double lc = 0;
    const char *p = strstr(buf, "\"LC\": ");
    CHECK_MSG(p && sscanf(p + 6, "%lf", &lc) == 1 && lc == 5.0, "%s", buf);
    FILE *f = fopen(trace, "r");
    CHECK(f != NULL);
    uint32_t lines = 0;
    while (fgets(buf, sizeof buf, f))
        lines++;
    fclose(f);
    CHECK_MSG(lines >= 1 + 3 * (1 + 2 + 3 + 4 + 5), "%u trace lines", lines); /* at least n questions per category */
}


/* ---- the pipe learner and the gensim peer ----------------------------------- */

/* A peer server written as a shell script in tmp; its path in path. */
static void write_server(char *path, size_t bytes, const char *name, const char *body)
{
    path_in_tmp(path, bytes, name);
    FILE *f = fopen(path, "w");
    fprintf(f, "%s\n", body);
    fclose(f);
}

/* Starts /bin/sh on a script; 0 when started. */
static int start_sh(ev_peer *p, const char *server)
{
    char *argv[] = {"/bin/sh", (char *)server, NULL};
    return ev_peer_start(p, argv);
}

static void peer_protocol_refuses_bad_replies_with_a_reason(void)
{
    char bogus[512], refuses[512], dies[512], empty[512], good[512];
    static const uint32_t ids[2] = {1, 4};
    static const hdp_real counts[2] = {2, 0.5f};
    const hdp_bow view = {ids, counts, 2};
    char best[HDP_LABEL_MAX];
    ev_peer p;
    write_server(bogus, sizeof bogus, "bogus.sh", "while read l; do echo 'okay then'; done");
    write_server(refuses, sizeof refuses, "refuses.sh", "while read l; do printf 'error\\tno views of that\\n'; done");
    write_server(dies, sizeof dies, "dies.sh", "read l; exit 3");
    write_server(empty, sizeof empty, "empty.sh", "read l; echo ok; read l; printf 'best\\t\\n'");
    /* echoes each request's first field and the view field back as the label */
    write_server(good, sizeof good, "good.sh",
                 "while IFS='\t' read -r op a b; do case $op in reset|teach|correct) echo ok;; "
                 "ask) printf 'best\\t%s\\n' \"$a\";; stored) printf 'stored\\t2.5\\n';; esac; done");
    CHECK(start_sh(&p, bogus) == 0);
    CHECK(ev_peer_reset(&p, 1, 10) == -1);
    CHECK_MSG(strstr(p.err, "malformed reply to reset") && strstr(p.err, "okay then"), "%s", p.err);
    ev_peer_stop(&p);
    CHECK(start_sh(&p, refuses) == 0);
    CHECK(ev_peer_teach(&p, "mug", &view) == -1);
    CHECK_MSG(strstr(p.err, "refused teach: no views of that"), "%s", p.err);
    ev_peer_stop(&p);
    CHECK(start_sh(&p, dies) == 0);
    CHECK(ev_peer_reset(&p, 1, 10) == -1);
    CHECK_MSG(strstr(p.err, "exited with status 3"), "%s", p.err);
    CHECK(ev_peer_reset(&p, 1, 10) == -1); /* and stays refused, without a signal */
    ev_peer_stop(&p);
    CHECK(start_sh(&p, empty) == 0);
    CHECK(ev_peer_reset(&p, 1, 10) == 0);
    CHECK(ev_peer_ask(&p, &view, best) == -1);
    CHECK_MSG(strstr(p.err, "malformed reply to ask"), "%s", p.err);
    ev_peer_stop(&p);
    CHECK(start_sh(&p, good) == 0);
    double mean = 0;
    CHECK(ev_peer_reset(&p, 1, 10) == 0 && ev_peer_teach(&p, "mug", &view) == 0);
    CHECK(ev_peer_ask(&p, &view, best) == 0);
    CHECK_MSG(strcmp(best, "1:2 4:0.5") == 0, "the view as sent: '%s'", best);
    CHECK(ev_peer_stored(&p, &mean) == 0 && mean == 2.5);
    CHECK(ev_peer_teach(&p, "two\twords", &view) == -1 && strstr(p.err, "cannot be sent"));
    ev_peer_stop(&p);
    /* a tool refuses a peer that does not speak the protocol, before any work */
    char bow[512], cmd[2048], log[4096] = "";
    path_in_tmp(bow, sizeof bow, "bogus-peer.tsv");
    write_bow(bow, 3, 3, 2, -1);
    snprintf(cmd, sizeof cmd, "%s/hdp-eval-offline --input %s --methods local_hdp,gensim_local_hdp --folds 2 "
             "--permutations 1 --peer-python /bin/sh --peer-server %s", TOOLS_DIR, bow, bogus);
    CHECK(run(cmd) != 0);
    path_in_tmp(cmd, sizeof cmd, "tool.log");
    CHECK(read_text(cmd, log, sizeof log) == 0);
    CHECK_MSG(strstr(log, "malformed reply to reset") && !strstr(log, "| local_hdp |"), "%s", log);
}

/* The number after "key": in the JSON object of method in buf; -1 if absent. */
static double json_number(const char *buf, const char *method, const char *key)
{
    char k[128];
    double v = -1;
    snprintf(k, sizeof k, "\"%s\"", method);
    const char *p = strstr(buf, k);
    snprintf(k, sizeof k, "\"%s\": ", key);
    p = p ? strstr(p, k) : NULL;
    if (!p || sscanf(p + strlen(k), "%lf", &v) != 1)
        return -1;
    return v;
}

static void gensim_peer_learns_a_separable_task_in_both_tools(void)
{
    char bow[512], json[512], cmd[2048], buf[8192] = "";
    path_in_tmp(bow, sizeof bow, "peer.tsv");
    path_in_tmp(json, sizeof json, "peer-offline.json");
    write_bow(bow, 3, 3, 2, -1);
    snprintf(cmd, sizeof cmd, "%s/hdp-eval-offline --input %s --methods local_hdp,gensim_local_hdp --folds 3 "
             "--permutations 2 --peer-permutations 1 --peer-folds 1 --json %s", TOOLS_DIR, bow, json);
    CHECK_MSG(run(cmd) == 0, "%s (see %s/tool.log)", cmd, tmp);
    CHECK(read_text(json, buf, sizeof buf) == 0);
    double view = json_number(buf, "gensim_local_hdp", "accuracy_view_folds"),
           inst = json_number(buf, "gensim_local_hdp", "accuracy_instance_folds");
    CHECK_MSG(view > 0.95 && inst > 0.95, "peer accuracy %.3f / %.3f on a separable task: %s", view, inst, buf);
    CHECK_MSG(json_number(buf, "gensim_local_hdp", "permutations") == 1 &&
                  json_number(buf, "gensim_local_hdp", "folds_tested") == 1 &&
                  json_number(buf, "local_hdp", "permutations") == 2 && json_number(buf, "local_hdp", "folds_tested") == 3,
              "%s", buf);
    path_in_tmp(json, sizeof json, "peer-open.json");
    snprintf(cmd, sizeof cmd, "%s/hdp-eval-open-ended --input %s --methods local_hdp,gensim_local_hdp --experiments 2 "
             "--peer-experiments 1 --out %s/peer-open --json %s", TOOLS_DIR, bow, tmp, json);
    CHECK_MSG(run(cmd) == 0, "%s (see %s/tool.log)", cmd, tmp);
    CHECK(read_text(json, buf, sizeof buf) == 0);
    CHECK_MSG(json_number(buf, "gensim_local_hdp", "LC") == 3 && json_number(buf, "gensim_local_hdp", "AIC") >= 3,
              "%s", buf);
    snprintf(json, sizeof json, "%s/peer-open/open_ended_experiments.tsv", tmp);
    CHECK(read_text(json, buf, sizeof buf) == 0);
    uint32_t peer_rows = 0;
    for (const char *p = strstr(buf, "\ngensim_local_hdp\t"); p; p = strstr(p + 1, "\ngensim_local_hdp\t"))
        peer_rows++;
    CHECK_MSG(peer_rows == 1 && strstr(buf, "\nlocal_hdp\t2\t"), "%s", buf);
}

/* ---- output paths ------------------------------------------------------------ */

static int exists_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* With the peer on the first permutation only, every method's accuracy on
 * that permutation alone (on_peer_folds) is what a run of one permutation
 * gives: the like-with-like figure beside the peer's. A stand-in peer
 * (always "class0") keeps the test fast; the figure is the others'. */
static void offline_reports_every_method_on_the_peers_folds(void)
{
    char bow[512], server[512], json[512], cmd[2048], all[8192] = "", one[8192] = "";
    path_in_tmp(bow, sizeof bow, "mixed.tsv");
    write_bow_words(bow, 4, 3, 4, -1, 1);
    write_server(server, sizeof server, "class0.sh",
                 "while IFS='\t' read -r op a b; do case $op in reset|teach|correct) echo ok;; "
                 "ask) printf 'best\\tclass0\\n';; stored) printf 'stored\\t1\\n';; esac; done");
    path_in_tmp(json, sizeof json, "three-perms.json");
    snprintf(cmd, sizeof cmd, "%s/hdp-eval-offline --input %s --methods bow,gensim_local_hdp --folds 3 --permutations 3 "
             "--peer-permutations 1 --peer-python /bin/sh --peer-server %s --json %s", TOOLS_DIR, bow, server, json);
    CHECK_MSG(run(cmd) == 0, "%s (see %s/tool.log)", cmd, tmp);
    CHECK(read_text(json, all, sizeof all) == 0);
    path_in_tmp(json, sizeof json, "one-perm.json");
    snprintf(cmd, sizeof cmd, "%s/hdp-eval-offline --input %s --methods bow --folds 3 --permutations 1 --json %s",
             TOOLS_DIR, bow, json);
    CHECK_MSG(run(cmd) == 0, "%s (see %s/tool.log)", cmd, tmp);
    CHECK(read_text(json, one, sizeof one) == 0);
    const char *bow_all = strstr(all, "\"bow\"");
    for (int s = 0; s < 2; s++) {
        const char *key = s ? "accuracy_instance_folds" : "accuracy_view_folds";
        double on_peer = bow_all ? json_number(bow_all, "on_peer_folds", key) : -1;
        CHECK_MSG(on_peer > 0.2 && on_peer < 1 && on_peer == json_number(one, "bow", key) &&
                      on_peer != json_number(all, "bow", key),
                  "%s: on the peer's folds %.6f, one permutation %.6f, three %.6f", key, on_peer,
                  json_number(one, "bow", key), json_number(all, "bow", key));
    }
}

/* The tools read a method by its output key (lda), the core's name
 * (shared_lda) or that name's older spelling (shared-lda); the key it writes
 * stays the output's. */
static void methods_read_by_key_core_name_or_old_spelling(void)
{
    const char *const names[] = {"lda", "shared_lda", "shared-lda"};
    for (int i = 0; i < 3; i++) {
        hdp_method m = HDP_METHOD_COUNT;
        CHECK_MSG(ev_method_parse(names[i], &m) == 0 && m == HDP_METHOD_SHARED_LDA, "%s", names[i]);
    }
    hdp_method m;
    CHECK(ev_method_parse("local_hdp", &m) == 0 && m == HDP_METHOD_LOCAL_HDP && ev_method_parse("local hdp", &m) < 0);
    CHECK(strcmp(ev_method_key(HDP_METHOD_SHARED_HDP), "hdp") == 0);
}

static void output_folders_are_made_or_refused_before_work(void)
{
    char bow[512], cmd[2048], path[1024], log[8192] = "", file[512];
    path_in_tmp(bow, sizeof bow, "out.tsv");
    write_bow(bow, 3, 2, 3, -1);
    path_in_tmp(file, sizeof file, "a-file");
    FILE *f = fopen(file, "w");
    fclose(f);
    snprintf(cmd, sizeof cmd, "%s/hdp-eval-open-ended --input %s --methods bow --experiments 1 --out %s/new/deeper "
             "--json %s/new-json/o.json", TOOLS_DIR, bow, tmp, tmp);
    CHECK(run(cmd) == 0);
    snprintf(path, sizeof path, "%s/new/deeper/open_ended_experiments.tsv", tmp);
    CHECK_MSG(exists_file(path), "%s not written", path);
    snprintf(path, sizeof path, "%s/new-json/o.json", tmp);
    CHECK_MSG(exists_file(path), "%s not written", path);
    snprintf(cmd, sizeof cmd, "%s/hdp-eval-offline --input %s --methods bow --folds 2 --permutations 1 "
             "--json %s/new-off/o.json", TOOLS_DIR, bow, tmp);
    CHECK(run(cmd) == 0);
    snprintf(path, sizeof path, "%s/new-off/o.json", tmp);
    CHECK_MSG(exists_file(path), "%s not written", path);
    /* under a regular file: refused, even as root, and nothing is run */
    const char *refused[] = {"hdp-eval-open-ended --experiments 1 --out %s/sub", "hdp-eval-open-ended --experiments 1 "
                             "--json %s/o.json", "hdp-eval-offline --folds 2 --permutations 1 --json %s/o.json",
                             "hdp-eval-offline --folds 2 --permutations 1 --input %s/m.tsv --work %s/w"};
    for (int k = 0; k < 4; k++) {
        char opts[1024];
        snprintf(opts, sizeof opts, refused[k], file, file);
        snprintf(cmd, sizeof cmd, "%s/%s --input %s --methods bow", TOOLS_DIR, opts, bow);
        if (k == 3) /* a manifest (so --work is used) that does not exist */
            snprintf(cmd, sizeof cmd, "%s/%s --methods bow", TOOLS_DIR, opts);
        CHECK(run(cmd) != 0);
        path_in_tmp(path, sizeof path, "tool.log");
        CHECK(read_text(path, log, sizeof log) == 0);
        CHECK_MSG(strstr(log, file) && strstr(log, "Not a directory") && !strstr(log, "| bow |"), "%s: %s", cmd, log);
    }
}

int main(void)
{
    snprintf(tmp, sizeof tmp, "/tmp/hdp-eval-test-XXXXXX");
    if (!mkdtemp(tmp))
        return 1;
    RUN(folds_by_instance_keep_each_instance_on_one_side);
    RUN(folds_by_view_test_every_view_once_per_permutation);
    RUN(folds_are_a_function_of_the_seed);
    RUN(unknown_instances_are_their_own_and_reported);
    RUN(teacher_always_right_learns_all_in_n_questions_each);
    RUN(teacher_always_wrong_stops_at_the_breakpoint);
    RUN(teacher_window_and_threshold_pinned);
    RUN(teacher_metrics_equal_hand_computed_values);
    RUN(teacher_orders_identical_for_every_learner);
    RUN(methods_list_all_keeps_a_named_peer);
    RUN(reads_a_user_manifest_ascii_binary_colour);
    RUN(reads_a_class_folder);
    RUN(offline_tool_separable_task_is_learned);
    RUN(open_ended_tool_learns_every_category_and_writes_traces);
    RUN(peer_protocol_refuses_bad_replies_with_a_reason);
    RUN(gensim_peer_learns_a_separable_task_in_both_tools);
    RUN(offline_reports_every_method_on_the_peers_folds);
    RUN(output_folders_are_made_or_refused_before_work);
    RUN(methods_read_by_key_core_name_or_old_spelling);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf %s", tmp);
    if (system(cmd) != 0)
        printf("note: could not remove %s\n", tmp);
    CHECK_EXIT();
}
