#include "evaldata.h"

#include "hdp/features.h"

#include <dirent.h>
#include <stddef.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

/* ---- options ------------------------------------------------------------- */

const char ev_options_usage[] =
    "  --input PATH     a bag-of-words TSV (hdp-bow), a view manifest TSV (columns class,\n"
    "                   path and optionally instance, view_id) or a <class>/<file>.pcd folder\n"
    "  --work DIR       features cache (default build/eval/work)\n"
    "  --tools DIR      where hdp-dict and hdp-bow are (default: next to this program)\n"
    "  --out DIR        output folder (default build/eval)\n"
    "  --iw N --vs M --sl M --words V   features (default: the library's, docs/features.md; V 90)\n"
    "  --shape-bins N --extent-bins N --shape-tokens T --shape-max M   the global-shape\n"
    "                   channel (default 16, 8, 30, 0.45; --shape-bins 0 = off)\n"
    "  --methods LIST   comma-separated: local_hdp,local_lda,lda,hdp,bow,bow_category or all\n"
    "                   (lda, hdp: the shared_lda, shared_hdp of the core; either name reads)\n"
    "                   (default all), and gensim_local_hdp (the lab's peer: only when named)\n"
    "  --seed S         (default 1)    --jobs J  threads (default 2)\n"
    "  learner settings (default: each method's, hdp_config_method_default; docs/core.md):\n"
    "  --topics K --view-topics T --stored S (ring of stored views per category)\n"
    "  --replay N --replay-order newest|new_last|random --passes P (per teach)\n"
    "  --rate per_update|per_view --tau0 T --kappa K --init-mass M (random start)\n"
    "  --alpha0 A --gamma G --eta E --topic-threshold W\n"
    "  --estep-tol X --estep-max-iter N --estep-prune W\n"
    "  --score lda|hdp_bound|lda_nearest --nearest-weight W --ask-tol X --ask-max-iter N --ask-score-tol X --ask-prune W\n"
    "  --gibbs-sweeps N (the LDA baselines)\n";

void ev_options_default(ev_options *o)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    *o = (ev_options){.work = "build/eval/work", .tools = "", .out = "build/eval",
                      .feat = {p.image_width, p.voxel_size_m, p.support_length_m, 90, p.shape_bins, p.extent_bins,
                               p.shape_tokens, p.shape_max_m},
                      .methods = (1u << HDP_METHOD_COUNT) - 1u, .seed = 1, .jobs = 2};
}

/* ---- learner settings: one table, flag -> hdp_config field ---------------- */

typedef enum knob_type { KNOB_U32, KNOB_F64, KNOB_ENUM } knob_type;

typedef struct knob {
    const char *flag;
    size_t offset;           /* in hdp_config */
    knob_type type;
    const char *const *names; /* KNOB_ENUM: value i is names[i], NULL-terminated */
} knob;


#define KNOB(flag, field, type) {flag, offsetof(hdp_config, field), type, NULL}
#define KNOB_NAMED(flag, field, names) {flag, offsetof(hdp_config, field), KNOB_ENUM, names}
static const knob knobs[] = {
    KNOB("--topics", max_topics, KNOB_U32),
    KNOB("--view-topics", max_view_topics, KNOB_U32),
    KNOB("--stored", max_stored_views, KNOB_U32),
    KNOB("--replay", replay_views, KNOB_U32),
    KNOB_NAMED("--replay-order", replay_order, hdp_replay_names),
    KNOB("--passes", teach_passes, KNOB_U32),
    KNOB_NAMED("--rate", rate_step, hdp_rate_names),
    KNOB("--tau0", tau0, KNOB_F64),
    KNOB("--kappa", kappa, KNOB_F64),
    KNOB("--init-mass", init_mass, KNOB_F64),
    KNOB("--alpha0", alpha0, KNOB_F64),
    KNOB("--gamma", gamma, KNOB_F64),
    KNOB("--eta", eta, KNOB_F64),
    KNOB("--topic-threshold", ask.topic_threshold, KNOB_F64),
    KNOB("--estep-tol", estep_tolerance, KNOB_F64),
    KNOB("--estep-max-iter", estep_max_iter, KNOB_U32),
    KNOB("--estep-prune", estep_prune_weight, KNOB_F64),
    KNOB_NAMED("--score", ask.score, hdp_score_names),
    KNOB("--ask-tol", ask.tolerance, KNOB_F64),
    KNOB("--ask-max-iter", ask.max_iter, KNOB_U32),
    KNOB("--ask-score-tol", ask.score_tolerance, KNOB_F64),
    KNOB("--ask-prune", ask.prune_weight, KNOB_F64),
    KNOB("--nearest-weight", ask.nearest_weight, KNOB_F64),
    KNOB("--gibbs-sweeps", gibbs_sweeps, KNOB_U32),
};
#define N_KNOBS (sizeof knobs / sizeof knobs[0])

/* The value of knob k from text; 0, or -1 when it is not one. hdp_config_check
 * judges the range when the configuration is made. */
static int knob_parse(const knob *k, const char *text, double *value)
{
    char *end;
    if (k->type == KNOB_ENUM) {
        const int i = hdp_name_find(k->names, text);
        return i < 0 ? -1 : (*value = i, 0);
    }
    *value = strtod(text, &end);
    if (end == text || *end || !isfinite(*value) || *value < 0)
        return -1;
    return k->type == KNOB_U32 && (*value != floor(*value) || *value > UINT32_MAX) ? -1 : 0;
}

static void knob_apply(const knob *k, double value, hdp_config *cfg)
{
    unsigned char *field = (unsigned char *)cfg + k->offset;
    if (k->type == KNOB_F64) {
        memcpy(field, &value, sizeof value);
    } else { /* uint32_t fields and enums (int-sized) */
        const uint32_t u = (uint32_t)value;
        memcpy(field, &u, sizeof u);
    }
}

/* 1 when a is a learner setting (stored in o), -1 on a bad value, 0 otherwise. */
static int set_knob(ev_options *o, const char *a, const char *v)
{
    for (uint32_t k = 0; k < N_KNOBS; k++) {
        if (strcmp(a, knobs[k].flag))
            continue;
        double value;
        if (knob_parse(&knobs[k], v, &value) || o->n_knobs == sizeof o->knobs / sizeof o->knobs[0])
            return -1;
        o->knobs[o->n_knobs++] = (struct ev_knob_value){k, value};
        return 1;
    }
    return 0;
}

void ev_knobs_describe(const ev_options *o, char *buf, size_t bytes)
{
    size_t len = 0;
    buf[0] = '\0';
    for (uint32_t i = 0; i < o->n_knobs && len < bytes; i++) {
        const knob *k = &knobs[o->knobs[i].knob];
        const double v = o->knobs[i].value;
        if (k->type == KNOB_ENUM)
            len += (size_t)snprintf(buf + len, bytes - len, "%s%s %s", len ? " " : "", k->flag, k->names[(int)v]);
        else
            len += (size_t)snprintf(buf + len, bytes - len, "%s%s %.10g", len ? " " : "", k->flag, v);
    }
}

static int parse_methods(const char *list, uint32_t *mask)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", list);
    *mask = 0;
    for (char *save = NULL, *k = strtok_r(buf, ",", &save); k; k = strtok_r(NULL, ",", &save)) {
        hdp_method m;
        if (strcmp(k, "all") == 0)
            *mask |= (1u << HDP_METHOD_COUNT) - 1u; /* keeps a peer named before it */
        else if (ev_method_parse(k, &m) == 0)
            *mask |= 1u << m;
        else
            return -1;
    }
    return *mask ? 0 : -1;
}

static int parse_u32(const char *s, uint32_t *v)
{
    char *end;
    unsigned long x = strtoul(s, &end, 10);
    if (end == s || *end || x > UINT32_MAX)
        return -1;
    *v = (uint32_t)x;
    return 0;
}

static int parse_pos(const char *s, double *v)
{
    char *end;
    *v = strtod(s, &end);
    return end != s && !*end && *v > 0 ? 0 : -1;
}

/* The option a that takes value v; 1, 0 unknown, -1 bad value. */
static int set_option(ev_options *o, const char *a, const char *v)
{
    if (!strcmp(a, "--input")) o->input = v;
    else if (!strcmp(a, "--work")) o->work = v;
    else if (!strcmp(a, "--tools")) o->tools = v;
    else if (!strcmp(a, "--out")) o->out = v;
    else if (!strcmp(a, "--iw")) return parse_u32(v, &o->feat.image_width) ? -1 : 1;
    else if (!strcmp(a, "--vs")) return parse_pos(v, &o->feat.voxel_size_m) ? -1 : 1;
    else if (!strcmp(a, "--sl")) return parse_pos(v, &o->feat.support_length_m) ? -1 : 1;
    else if (!strcmp(a, "--words")) return parse_u32(v, &o->feat.words) ? -1 : 1;
    else if (!strcmp(a, "--shape-bins")) return parse_u32(v, &o->feat.shape_bins) ? -1 : 1;
    else if (!strcmp(a, "--extent-bins")) return parse_u32(v, &o->feat.extent_bins) ? -1 : 1;
    else if (!strcmp(a, "--shape-tokens")) return parse_pos(v, &o->feat.shape_tokens) ? -1 : 1;
    else if (!strcmp(a, "--shape-max")) return parse_pos(v, &o->feat.shape_max_m) ? -1 : 1;
    else if (!strcmp(a, "--methods")) return parse_methods(v, &o->methods) ? -1 : 1;
    else if (!strcmp(a, "--seed")) return o->seed = strtoull(v, NULL, 10), 1;
    else if (!strcmp(a, "--jobs")) return parse_u32(v, &o->jobs) || !o->jobs ? -1 : 1;
    else
        return set_knob(o, a, v);
    return 1;
}

int ev_parse_option(ev_options *o, int argc, char **argv, int *i, char *err, size_t err_bytes)
{
    if (*i + 1 >= argc)
        return 0;
    int rc = set_option(o, argv[*i], argv[*i + 1]);
    if (rc < 0)
        snprintf(err, err_bytes, "bad value for %s: %s", argv[*i], argv[*i + 1]);
    if (rc > 0)
        (*i)++;
    return rc;
}

/* ---- methods and configuration ------------------------------------------ */

/* The keys of the tools' output (the JSON of bench/out, tables): the paper's
 * method names, a contract kept as it is; on the command line the core's
 * names (hdp_method_names: shared_lda, shared_hdp, ...) read too. */
static const char *const method_keys[EV_METHOD_COUNT] = {
    [HDP_METHOD_LOCAL_HDP] = "local_hdp", [HDP_METHOD_LOCAL_LDA] = "local_lda",
    [HDP_METHOD_SHARED_LDA] = "lda", [HDP_METHOD_SHARED_HDP] = "hdp", [HDP_METHOD_BOW] = "bow",
    [HDP_METHOD_BOW_CATEGORY] = "bow_category", [EV_METHOD_PEER] = "gensim_local_hdp"};

const char *ev_method_key(hdp_method m)
{
    return (unsigned)m < EV_METHOD_COUNT ? method_keys[m] : "unknown";
}

int ev_method_parse(const char *key, hdp_method *m)
{
    const int core = hdp_name_find(hdp_method_names, key);
    if (core >= 0)
        return *m = (hdp_method)core, 0;
    for (int k = 0; k < EV_METHOD_COUNT; k++)
        if (strcmp(key, method_keys[k]) == 0) {
            *m = (hdp_method)k;
            return 0;
        }
    return -1;
}

void ev_config(const ev_options *o, const ev_data *d, hdp_method m, hdp_config *cfg)
{
    hdp_config_method_default(cfg, m);
    cfg->max_categories = d->set.data.n_categories;
    cfg->vocab_size = d->vocab;
    cfg->max_view_words = d->max_view_words;
    cfg->max_view_tokens = d->max_view_tokens;
    cfg->seed = o->seed;
    for (uint32_t i = 0; i < o->n_knobs; i++)
        knob_apply(&knobs[o->knobs[i].knob], o->knobs[i].value, cfg);
}

hdp_status ev_model_init(ev_model *em, const hdp_config *cfg)
{
    memset(em, 0, sizeof *em);
    em->bytes = hdp_arena_bytes(cfg);
    if (em->bytes == 0)
        return hdp_config_check(cfg) != HDP_OK ? hdp_config_check(cfg) : HDP_ERR_CFG_METHOD;
    size_t rounded = (em->bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN;
    em->arena = aligned_alloc(HDP_ARENA_ALIGN, rounded);
    if (!em->arena)
        return HDP_ERR_ARENA_SMALL;
    hdp_status st = hdp_init(cfg, em->arena, em->bytes, &em->m);
    if (st != HDP_OK)
        ev_model_free(em);
    return st;
}

void ev_model_free(ev_model *em)
{
    free(em->arena);
    memset(em, 0, sizeof *em);
}

/* ---- the views ---------------------------------------------------------- */

static int unknown_instance(const char *s)
{
    return s[0] == '\0' || strcmp(s, "?") == 0;
}

int ev_index(ev_data *d)
{
    const tp_dataset *ds = &d->set.data;
    d->n_views = 0;
    for (uint32_t c = 0; c < ds->n_categories; c++)
        d->n_views += ds->categories[c].n_views;
    d->view_class = calloc(d->n_views + 1, sizeof *d->view_class);
    d->view_instance = calloc(d->n_views + 1, sizeof *d->view_instance);
    if (!d->view_class || !d->view_instance)
        return -1;
    d->n_instances = d->unknown_instances = d->max_view_words = d->max_view_tokens = 0;
    uint32_t v = 0, max_id = 0;
    for (uint32_t c = 0; c < ds->n_categories; c++) {
        const tp_category *cat = &ds->categories[c];
        for (uint32_t k = 0; k < cat->n_views; k++, v++) {
            const char *inst = d->set.instances[v];
            uint32_t j = v; /* an unknown instance is its own; a known one joins its first view */
            if (unknown_instance(inst))
                d->unknown_instances++;
            else
                for (j = 0; j < v && (d->view_class[j] != c || strcmp(d->set.instances[j], inst) != 0); j++)
                    ;
            d->view_class[v] = c;
            d->view_instance[v] = j == v ? d->n_instances++ : d->view_instance[j];
            if (cat->views[k].n > d->max_view_words)
                d->max_view_words = cat->views[k].n;
            double tokens = 0;
            for (uint32_t w = 0; w < cat->views[k].n; w++) {
                if (cat->views[k].ids[w] > max_id)
                    max_id = cat->views[k].ids[w];
                tokens += fmax(1.0, floor((double)cat->views[k].counts[w] + 0.5)); /* the core's rounding */
            }
            if (tokens > d->max_view_tokens)
                d->max_view_tokens = tokens < 65535 ? (uint32_t)tokens : 65535;
        }
    }
    if (d->vocab <= max_id)
        d->vocab = max_id + 1;
    if (d->max_view_words == 0)
        d->max_view_words = 1;
    if (d->max_view_tokens == 0)
        d->max_view_tokens = 1;
    return 0;
}

void ev_describe(const ev_data *d, char *buf, size_t bytes)
{
    int n = snprintf(buf, bytes, "%u classes, %u views, %u instances, V = %u (%s)", d->set.data.n_categories,
                     d->n_views, d->n_instances, d->vocab, d->bow_path);
    if (d->unknown_instances && n > 0 && (size_t)n < bytes)
        snprintf(buf + n, bytes - (size_t)n,
                 "; %u views have no instance and are treated as their own instances "
                 "(instance folds then split views of one object)",
                 d->unknown_instances);
}

void ev_free(ev_data *d)
{
    tp_free_dataset(&d->set);
    free(d->view_class);
    free(d->view_instance);
    memset(d, 0, sizeof *d);
}

/* "words N" of the BoW header, or 0. */
static uint32_t header_words(const char *path)
{
    FILE *f = fopen(path, "r");
    char line[512] = "";
    unsigned v = 0;
    if (f && fgets(line, sizeof line, f)) {
        const char *w = strstr(line, "\twords ");
        if (w)
            sscanf(w, "\twords %u", &v);
    }
    if (f)
        fclose(f);
    return v;
}

int ev_is_bow(const char *path)
{
    FILE *f = fopen(path, "r");
    char line[16] = "";
    int yes = f && fgets(line, sizeof line, f) && strncmp(line, "# hdp-bow", 9) == 0;
    if (f)
        fclose(f);
    return yes;
}

static int read_bow(const char *path, ev_data *d, char *err, size_t err_bytes)
{
    snprintf(d->bow_path, sizeof d->bow_path, "%s", path);
    if (tp_read_dataset(path, &d->set, err, err_bytes) != 0)
        return -1;
    d->vocab = header_words(path);
    if (d->set.data.n_categories < 2) {
        snprintf(err, err_bytes, "%s: fewer than 2 classes", path);
        return -1;
    }
    if (ev_index(d) != 0) {
        snprintf(err, err_bytes, "out of memory");
        return -1;
    }
    return 0;
}

/* ---- manifests and folders -> a normalised manifest ---------------------- */

typedef struct text {
    char *s;
    size_t n, cap;
} text;

static int append(text *t, const char *s)
{
    size_t k = strlen(s);
    if (t->n + k + 1 > t->cap) {
        size_t cap = t->cap ? t->cap * 2 : 4096;
        while (cap < t->n + k + 1)
            cap *= 2;
        char *p = realloc(t->s, cap);
        if (!p)
            return -1;
        t->s = p;
        t->cap = cap;
    }
    memcpy(t->s + t->n, s, k + 1);
    t->n += k;
    return 0;
}

/* One row of the normalised manifest (view_id, path, instance, class). */
static int add_view(text *t, const char *id, const char *path, const char *instance, const char *cls)
{
    return append(t, id) || append(t, "\t") || append(t, path) || append(t, "\t") || append(t, instance) ||
           append(t, "\t") || append(t, cls) || append(t, "\n");
}

static int is_pcd(const struct dirent *e)
{
    size_t n = strlen(e->d_name);
    return n > 4 && strcmp(e->d_name + n - 4, ".pcd") == 0;
}

static int is_subdir(const struct dirent *e)
{
    return e->d_name[0] != '.';
}

/* <root>/<class>/<file>.pcd: every view's instance is unknown. */
static int scan_folder(const char *root, text *t, char *err, size_t err_bytes)
{
    struct dirent **cls;
    char abs_root[PATH_MAX];
    if (!realpath(root, abs_root))
        snprintf(abs_root, sizeof abs_root, "%s", root);
    root = abs_root;
    int nc = scandir(root, &cls, is_subdir, alphasort), rc = 0;
    if (nc < 0) {
        snprintf(err, err_bytes, "%s: %s", root, strerror(errno));
        return -1;
    }
    for (int c = 0; c < nc; c++) {
        char dir[PATH_MAX + 300], path[PATH_MAX + 600], id[600];
        struct dirent **files;
        snprintf(dir, sizeof dir, "%s/%s", root, cls[c]->d_name);
        int nf = scandir(dir, &files, is_pcd, alphasort);
        for (int f = 0; f < nf; f++) {
            snprintf(path, sizeof path, "%s/%s", dir, files[f]->d_name);
            snprintf(id, sizeof id, "%s/%.*s", cls[c]->d_name, (int)strlen(files[f]->d_name) - 4, files[f]->d_name);
            rc |= add_view(t, id, path, "", cls[c]->d_name);
            free(files[f]);
        }
        if (nf > 0)
            free(files);
        free(cls[c]);
    }
    free(cls);
    return rc;
}

/* The tab-separated fields of line, in place. */
static int split(char *line, char **cells, int cap)
{
    int n = 0;
    for (char *p = line; n < cap; p++) {
        cells[n++] = p;
        p += strcspn(p, "\t");
        if (*p == '\0')
            break;
        *p = '\0';
    }
    return n;
}

static int column(char **cells, int n, const char *name)
{
    for (int i = 0; i < n; i++)
        if (strcmp(cells[i], name) == 0)
            return i;
    return -1;
}

typedef struct columns {
    int cls, path, instance, id, n;
} columns;

static int manifest_row(const char *dir, const columns *k, char *line, uint32_t row, text *t)
{
    char *cells[64], path[PATH_MAX + 1024], id[32];
    int n = split(line, cells, 64);
    if (n != k->n)
        return -1;
    const char *rel = cells[k->path];
    snprintf(path, sizeof path, "%s%s%s", rel[0] == '/' ? "" : dir, rel[0] == '/' ? "" : "/", rel);
    snprintf(id, sizeof id, "view_%06u", row);
    return add_view(t, k->id >= 0 ? cells[k->id] : id, path, k->instance >= 0 ? cells[k->instance] : "",
                    cells[k->cls]);
}

/* A user's manifest: columns class and path, optionally instance and view_id. */
static int read_manifest(const char *path, text *t, char *err, size_t err_bytes)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, err_bytes, "%s: %s", path, strerror(errno));
        return -1;
    }
    char dir[PATH_MAX], *line = NULL, *cells[64];
    if (!realpath(path, dir)) /* absolute: the normalised manifest lives elsewhere */
        snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash)
        *slash = '\0';
    else
        strcpy(dir, ".");
    size_t cap = 0;
    ssize_t len;
    columns k = {-1, -1, -1, -1, 0};
    uint32_t row = 0;
    int rc = 0;
    while (rc == 0 && (len = getline(&line, &cap, f)) >= 0) {
        while (len && (line[len - 1] == '\n' || line[len - 1] == '\r'))
            line[--len] = '\0';
        if (line[0] == '#' || line[0] == '\0')
            continue;
        if (k.n == 0) {
            k.n = split(line, cells, 64);
            k = (columns){column(cells, k.n, "class"), column(cells, k.n, "path"), column(cells, k.n, "instance"),
                          column(cells, k.n, "view_id"), k.n};
            if (k.cls < 0 || k.path < 0) {
                snprintf(err, err_bytes, "%s: needs columns class and path", path);
                rc = -1;
            }
        } else if (manifest_row(dir, &k, line, ++row, t) != 0) {
            snprintf(err, err_bytes, "%s: row %u: not %d tab-separated fields", path, row, k.n);
            rc = -1;
        }
    }
    free(line);
    fclose(f);
    return rc;
}

/* ---- features ------------------------------------------------------------ */

static uint64_t fnv1a(const char *s, size_t n)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    for (size_t i = 0; i < n; i++)
        h = (h ^ (uint8_t)s[i]) * 0x100000001b3ULL;
    return h;
}

static int write_file(const char *path, const char *s)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    int ok = fputs(s, f) >= 0;
    return (fclose(f) == 0 && ok) ? 0 : -1;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static int make_dirs(const char *path)
{
    char buf[PATH_MAX];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            mkdir(buf, 0777);
            *p = '/';
        }
    return mkdir(buf, 0777) == 0 || errno == EEXIST ? 0 : -1;
}

static int run_tool(char *const argv[], char *err, size_t err_bytes)
{
    printf("+");
    for (int i = 0; argv[i]; i++)
        printf(" %s", argv[i]);
    printf("\n");
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        execv(argv[0], argv);
        _exit(127);
    }
    int status = 0;
    if (pid < 0 || waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        snprintf(err, err_bytes, "%s failed (status %d)", argv[0], status);
        return -1;
    }
    return 0;
}

static void tools_dir(const ev_options *o, char *dir, size_t bytes)
{
    if (o->tools[0]) {
        snprintf(dir, bytes, "%s", o->tools);
        return;
    }
    ssize_t n = readlink("/proc/self/exe", dir, bytes - 1);
    dir[n > 0 ? n : 0] = '\0';
    char *slash = strrchr(dir, '/');
    if (slash)
        *slash = '\0';
    else
        snprintf(dir, bytes, ".");
}

/* Dictionary and bags of words of the normalised manifest, unless cached. */
static int features(const ev_options *o, const char *manifest, uint64_t hash, char *bow, size_t bow_bytes,
                    char *err, size_t err_bytes)
{
    char dir[PATH_MAX], dict_bin[PATH_MAX + 16], bow_bin[PATH_MAX + 16], dict[PATH_MAX + 192], a[8][32];
    const ev_features *f = &o->feat;
    tools_dir(o, dir, sizeof dir);
    snprintf(dict_bin, sizeof dict_bin, "%s/hdp-dict", dir);
    snprintf(bow_bin, sizeof bow_bin, "%s/hdp-bow", dir);
    snprintf(a[0], sizeof a[0], "%u", f->image_width);
    snprintf(a[1], sizeof a[1], "%g", f->voxel_size_m);
    snprintf(a[2], sizeof a[2], "%g", f->support_length_m);
    snprintf(a[3], sizeof a[3], "%u", f->words);
    snprintf(a[4], sizeof a[4], "%u", f->shape_bins);
    snprintf(a[5], sizeof a[5], "%u", f->extent_bins);
    snprintf(a[6], sizeof a[6], "%g", f->shape_tokens);
    snprintf(a[7], sizeof a[7], "%g", f->shape_max_m);
    snprintf(dict, sizeof dict, "%s/%016llx-V%s-iw%s-vs%s-sl%s-shape%s-%s-%s-%s.dict", o->work,
             (unsigned long long)hash, a[3], a[0], a[1], a[2], a[4], a[5], a[6], a[7]);
    snprintf(bow, bow_bytes, "%.*s.bow.tsv", (int)(strlen(dict) - 5), dict);
    if (exists(bow)) {
        printf("features: cached %s\n", bow);
        return 0;
    }
    char jobs[16];
    snprintf(jobs, sizeof jobs, "%u", o->jobs);
    char *dargv[] = {dict_bin, "--manifest", (char *)manifest, "--out", dict, "--words", a[3], "--iw", a[0],
                     "--vs", a[1], "--sl", a[2], "--shape-bins", a[4], "--extent-bins", a[5],
                     "--shape-tokens", a[6], "--shape-max", a[7], "--jobs", jobs, NULL};
    char *bargv[] = {bow_bin, "--manifest", (char *)manifest, "--dict", dict, "--out", bow, "--jobs", jobs, NULL};
    if ((!exists(dict) && run_tool(dargv, err, err_bytes) != 0) || run_tool(bargv, err, err_bytes) != 0) {
        remove(bow);
        return -1;
    }
    return 0;
}

int ev_load(const ev_options *o, ev_data *d, char *err, size_t err_bytes)
{
    memset(d, 0, sizeof *d);
    struct stat st;
    if (!o->input || stat(o->input, &st) != 0) {
        snprintf(err, err_bytes, "%s: %s", o->input ? o->input : "--input", o->input ? strerror(errno) : "missing");
        return -1;
    }
    if (!S_ISDIR(st.st_mode) && ev_is_bow(o->input))
        return read_bow(o->input, d, err, err_bytes);
    text t = {0};
    int rc = append(&t, "view_id\tpath\tinstance\tclass\n");
    if (rc == 0)
        rc = S_ISDIR(st.st_mode) ? scan_folder(o->input, &t, err, err_bytes)
                                 : read_manifest(o->input, &t, err, err_bytes);
    char manifest[PATH_MAX + 64], bow[PATH_MAX + 256];
    uint64_t hash = t.s ? fnv1a(t.s, t.n) : 0;
    snprintf(manifest, sizeof manifest, "%s/%016llx.manifest.tsv", o->work, (unsigned long long)hash);
    if (rc == 0 && (make_dirs(o->work) != 0 || write_file(manifest, t.s) != 0)) {
        snprintf(err, err_bytes, "%s: cannot write", manifest);
        rc = -1;
    }
    free(t.s);
    if (rc == 0)
        rc = features(o, manifest, hash, bow, sizeof bow, err, err_bytes);
    return rc == 0 ? read_bow(bow, d, err, err_bytes) : -1;
}

/* ---- threads and clocks --------------------------------------------------- */

typedef struct pool {
    void (*task)(void *, uint32_t);
    void *user;
    uint32_t n, next;
    pthread_mutex_t lock;
} pool;

static void *worker(void *arg)
{
    pool *p = arg;
    for (;;) {
        pthread_mutex_lock(&p->lock);
        uint32_t k = p->next < p->n ? p->next++ : UINT32_MAX;
        pthread_mutex_unlock(&p->lock);
        if (k == UINT32_MAX)
            return NULL;
        p->task(p->user, k);
    }
}

void ev_parallel(uint32_t n, uint32_t jobs, void (*task)(void *user, uint32_t k), void *user)
{
    pool p = {task, user, n, 0, PTHREAD_MUTEX_INITIALIZER};
    pthread_t th[64];
    uint32_t started = 0;
    jobs = jobs > 64 ? 64 : jobs;
    for (; started + 1 < jobs && pthread_create(&th[started], NULL, worker, &p) == 0; started++)
        ;
    worker(&p);
    for (uint32_t i = 0; i < started; i++)
        pthread_join(th[i], NULL);
}

double ev_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int ev_progress_on(void)
{
    return isatty(STDERR_FILENO);
}
