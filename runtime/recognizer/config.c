#include "config.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <ini.h>

enum kind { K_U32, K_U64, K_F64, K_ENUM };

typedef struct field {
    const char *key;
    enum kind kind;
    size_t offset;
    const char *const *names; /* K_ENUM: value i is names[i], NULL-terminated */
} field;


#define CORE(name, kind) {#name, kind, offsetof(hdp_config, name), NULL}
#define CORE_ENUM(name, names) {#name, K_ENUM, offsetof(hdp_config, name), names}
/* the ask options keep their flat keys (score, ask_tolerance, ...) */
#define ASK(key, name, kind) {#key, kind, offsetof(hdp_config, ask.name), NULL}
static const field core_fields[] = {
    CORE(max_categories, K_U32), CORE(max_topics, K_U32),      CORE(max_view_topics, K_U32),
    CORE(vocab_size, K_U32),     CORE(max_view_words, K_U32),  CORE(max_stored_views, K_U32),
    CORE(alpha0, K_F64),         CORE(gamma, K_F64),           CORE(eta, K_F64),
    CORE(tau0, K_F64),           CORE(kappa, K_F64),           CORE(estep_tolerance, K_F64),
    CORE(estep_max_iter, K_U32), CORE(replay_views, K_U32),    ASK(topic_threshold, topic_threshold, K_F64),
    {"score", K_ENUM, offsetof(hdp_config, ask.score), hdp_score_names}, ASK(ask_tolerance, tolerance, K_F64),
    ASK(ask_max_iter, max_iter, K_U32),
    ASK(ask_prune_weight, prune_weight, K_F64), CORE(seed, K_U64),
    CORE(estep_prune_weight, K_F64), ASK(ask_score_tolerance, score_tolerance, K_F64),
    CORE_ENUM(replay_order, hdp_replay_names), CORE(teach_passes, K_U32),
    CORE_ENUM(rate_step, hdp_rate_names), CORE(init_mass, K_F64), ASK(nearest_weight, nearest_weight, K_F64),
};

void rec_config_default(rec_config *c)
{
    memset(c, 0, sizeof *c);
    strcpy(c->model_dir, "hdp-model");
    c->snapshot_every = 100;
    c->fleet_batch_ms = 50;
    c->dedup_entries = 4096;
    c->unknown_on = 1;
    c->unknown_threshold = REC_UNKNOWN_DEFAULT;
    c->cloud_scale = 1.0;
    c->ask_ranked = REC_RANKED_MAX;
    hdp_config_default(&c->core);
    c->core.vocab_size = 0;     /* the dictionary's (rec_config_resolve) */
    c->core.max_view_words = 0; /* vocab_size */
}

/* vocab_size 0 without a dictionary: the V of the default dictionary's
 * spin-image words (bags of words sent as such). */
#define VOCAB_WITHOUT_DICTIONARY 90u

void rec_config_resolve(hdp_config *core, uint32_t dictionary_vocab)
{
    if (core->vocab_size == 0)
        core->vocab_size = dictionary_vocab ? dictionary_vocab : VOCAB_WITHOUT_DICTIONARY;
    if (core->max_view_words == 0)
        core->max_view_words = core->vocab_size;
}

static int parse_u64(const char *v, uint64_t max, uint64_t *out)
{
    char *end;
    errno = 0;
    unsigned long long x = strtoull(v, &end, 0);
    if (errno || end == v || *end || v[0] == '-' || x > max)
        return -1;
    *out = x;
    return 0;
}

static rec_status set_core(hdp_config *core, const char *key, const char *v, rec_why *why)
{
    for (size_t i = 0; i < sizeof core_fields / sizeof core_fields[0]; i++) {
        const field *f = &core_fields[i];
        if (strcmp(f->key, key) != 0)
            continue;
        char *p = (char *)core + f->offset, *end;
        uint64_t x;
        double d;
        switch (f->kind) {
        case K_U32:
            if (parse_u64(v, UINT32_MAX, &x) == 0) {
                *(uint32_t *)(void *)p = (uint32_t)x;
                return REC_OK;
            }
            break;
        case K_U64:
            if (parse_u64(v, UINT64_MAX, &x) == 0) {
                *(uint64_t *)(void *)p = x;
                return REC_OK;
            }
            break;
        case K_F64:
            d = strtod(v, &end);
            if (end != v && !*end && isfinite(d)) {
                *(double *)(void *)p = d;
                return REC_OK;
            }
            break;
        case K_ENUM: /* enums are int-sized; the core's names, '-' read as '_' */
            if (hdp_name_find(f->names, v) >= 0) {
                *(int *)(void *)p = hdp_name_find(f->names, v);
                return REC_OK;
            }
            break;
        }
        return rec_fail(why, REC_ERR_CONFIG, "core.%s: bad value \"%s\"", key, v);
    }
    return rec_fail(why, REC_ERR_CONFIG, "core.%s: unknown key", key);
}

static rec_status set_string(char *dst, size_t cap, const char *key, const char *v, rec_why *why)
{
    if (strlen(v) >= cap)
        return rec_fail(why, REC_ERR_CONFIG, "recognizer.%s: longer than %zu bytes", key, cap - 1);
    strcpy(dst, v);
    return REC_OK;
}

static rec_status set_count(uint32_t *dst, const char *key, const char *v, rec_why *why)
{
    uint64_t x;
    if (parse_u64(v, 1u << 24, &x) != 0 || x == 0)
        return rec_fail(why, REC_ERR_CONFIG, "recognizer.%s: want 1..16777216, got \"%s\"", key, v);
    *dst = (uint32_t)x;
    return REC_OK;
}

/* "off", or a finite number of standard deviations in REC_UNKNOWN_MIN..MAX. */
static rec_status set_unknown(rec_config *c, const char *v, rec_why *why)
{
    char *end;
    if (strcmp(v, "off") == 0) {
        c->unknown_on = 0;
        return REC_OK;
    }
    double t = strtod(v, &end);
    if (end == v || *end || !isfinite(t))
        return rec_fail(why, REC_ERR_CONFIG,
                        "recognizer.unknown_threshold: \"%s\" is not a number (standard deviations) or off", v);
    if (t < REC_UNKNOWN_MIN || t > REC_UNKNOWN_MAX)
        return rec_fail(why, REC_ERR_CONFIG,
                        "recognizer.unknown_threshold: %s is out of range %g..%g standard deviations", v,
                        REC_UNKNOWN_MIN, REC_UNKNOWN_MAX);
    c->unknown_on = 1;
    c->unknown_threshold = t;
    return REC_OK;
}

/* A finite factor in REC_CLOUD_SCALE_MIN..MAX. */
static rec_status set_flag(int *out, const char *key, const char *v, rec_why *why)
{
    if (strcmp(v, "0") != 0 && strcmp(v, "1") != 0)
        return rec_fail(why, REC_ERR_CONFIG, "recognizer.%s: want 0 or 1, got \"%s\"", key, v);
    *out = v[0] == '1';
    return REC_OK;
}

static rec_status set_cloud_scale(rec_config *c, const char *v, rec_why *why)
{
    char *end;
    double x = strtod(v, &end);
    if (end == v || *end || !(x >= REC_CLOUD_SCALE_MIN && x <= REC_CLOUD_SCALE_MAX))
        return rec_fail(why, REC_ERR_CONFIG, "recognizer.cloud_scale: want a number in %g..%g, got \"%s\"",
                        REC_CLOUD_SCALE_MIN, REC_CLOUD_SCALE_MAX, v);
    c->cloud_scale = x;
    return REC_OK;
}

/* 1..REC_RANKED_MAX. */
static rec_status set_ranked(rec_config *c, const char *v, rec_why *why)
{
    uint64_t x;
    if (parse_u64(v, REC_RANKED_MAX, &x) != 0 || x == 0)
        return rec_fail(why, REC_ERR_CONFIG, "recognizer.ask_ranked: want 1..%u ranked labels, got \"%s\"",
                        REC_RANKED_MAX, v);
    c->ask_ranked = (uint32_t)x;
    return REC_OK;
}

static rec_status set_fleet(rec_config *c, const char *key, const char *value, rec_why *why)
{
    if (strcmp(key, "name") == 0) {
        if (strpbrk(value, "+#/"))
            return rec_fail(why, REC_ERR_CONFIG, "fleet.name: an MQTT topic level, without + # /");
        return set_string(c->fleet_name, sizeof c->fleet_name, key, value, why);
    }
    if (strcmp(key, "robot") == 0)
        return set_string(c->fleet_robot, sizeof c->fleet_robot, key, value, why);
    if (strcmp(key, "batch_ms") == 0)
        return set_count(&c->fleet_batch_ms, key, value, why);
    if (strcmp(key, "lcm_url") == 0)
        return set_string(c->fleet_lcm_url, sizeof c->fleet_lcm_url, key, value, why);
    return rec_fail(why, REC_ERR_CONFIG, "fleet.%s: unknown key", key);
}

rec_status rec_config_set(rec_config *c, const char *section, const char *key, const char *value,
                          rec_why *why)
{
    if (strcmp(section, "core") == 0)
        return set_core(&c->core, key, value, why);
    if (strcmp(section, "fleet") == 0)
        return set_fleet(c, key, value, why);
    if (strcmp(section, "recognizer") != 0)
        return rec_fail(why, REC_ERR_CONFIG, "unknown section [%s]", section);
    if (strcmp(key, "lcm_url") == 0)
        return set_string(c->lcm_url, sizeof c->lcm_url, key, value, why);
    if (strcmp(key, "model_dir") == 0)
        return set_string(c->model_dir, sizeof c->model_dir, key, value, why);
    if (strcmp(key, "dictionary") == 0)
        return set_string(c->dictionary, sizeof c->dictionary, key, value, why);
    if (strcmp(key, "snapshot_every") == 0)
        return set_count(&c->snapshot_every, key, value, why);
    if (strcmp(key, "dedup_entries") == 0)
        return set_count(&c->dedup_entries, key, value, why);
    if (strcmp(key, "cloud_scale") == 0)
        return set_cloud_scale(c, value, why);
    if (strcmp(key, "key") == 0)
        return set_string(c->key, sizeof c->key, key, value, why);
    if (strcmp(key, "keyring") == 0)
        return set_string(c->keyring, sizeof c->keyring, key, value, why);
    if (strcmp(key, "open_asks") == 0)
        return set_flag(&c->open_asks, key, value, why);
    if (strcmp(key, "unknown_threshold") == 0)
        return set_unknown(c, value, why);
    if (strcmp(key, "ask_ranked") == 0)
        return set_ranked(c, value, why);
    return rec_fail(why, REC_ERR_CONFIG, "recognizer.%s: unknown key", key);
}

typedef struct load_ctx {
    rec_config *c;
    const char *only;
    rec_why *why;
    rec_status st;
} load_ctx;

static int on_ini(void *user, const char *section, const char *key, const char *value)
{
    load_ctx *l = user;
    if (l->st != REC_OK || (l->only && strcmp(section, l->only) != 0))
        return 1;
    l->st = rec_config_set(l->c, section, key, value, l->why);
    return l->st == REC_OK;
}

rec_status rec_config_load(rec_config *c, const char *path, const char *only_section,
                           rec_why *why)
{
    rec_why inner = {""};
    load_ctx l = {c, only_section, &inner, REC_OK};
    int line = ini_parse(path, on_ini, &l);
    if (line == -1)
        return rec_fail(why, REC_ERR_CONFIG, "config %s: cannot open: %s", path, strerror(errno));
    if (l.st != REC_OK)
        return rec_fail(why, l.st, "config %s line %d: %s", path, line, inner.text);
    if (line != 0)
        return rec_fail(why, REC_ERR_CONFIG, "config %s line %d: syntax error", path, line);
    return REC_OK;
}

/* --set section.key=value */
static rec_status set_dotted(rec_config *c, const char *arg, rec_why *why)
{
    char buf[768];
    char *dot, *eq;
    if (strlen(arg) >= sizeof buf)
        return rec_fail(why, REC_ERR_CONFIG, "--set %s: too long", arg);
    strcpy(buf, arg);
    dot = strchr(buf, '.');
    eq = strchr(buf, '=');
    if (!dot || !eq || eq < dot)
        return rec_fail(why, REC_ERR_CONFIG, "--set wants SECTION.KEY=VALUE, got \"%s\"", arg);
    *dot = *eq = '\0';
    return rec_config_set(c, buf, dot + 1, eq + 1, why);
}

static rec_status one_flag(rec_config *c, const char *flag, const char *v, int files, rec_why *why)
{
    int is_file = strcmp(flag, "--config") == 0 || strcmp(flag, "--core-config") == 0;
    if (is_file != files)
        return REC_OK;
    if (strcmp(flag, "--config") == 0)
        return rec_config_load(c, v, NULL, why);
    if (strcmp(flag, "--core-config") == 0)
        return rec_config_load(c, v, "core", why);
    if (strcmp(flag, "--lcm-url") == 0)
        return rec_config_set(c, "recognizer", "lcm_url", v, why);
    if (strcmp(flag, "--model-dir") == 0)
        return rec_config_set(c, "recognizer", "model_dir", v, why);
    if (strcmp(flag, "--dictionary") == 0)
        return rec_config_set(c, "recognizer", "dictionary", v, why);
    if (strcmp(flag, "--key") == 0)
        return rec_config_set(c, "recognizer", "key", v, why);
    if (strcmp(flag, "--keyring") == 0)
        return rec_config_set(c, "recognizer", "keyring", v, why);
    if (strcmp(flag, "--set") == 0)
        return set_dotted(c, v, why);
    return rec_fail(why, REC_ERR_CONFIG, "unknown flag %s", flag);
}

rec_status rec_config_args(rec_config *c, int argc, char **argv, int first, rec_why *why)
{
    for (int files = 1; files >= 0; files--) {
        for (int i = first; i < argc; i += 2) {
            if (i + 1 >= argc)
                return rec_fail(why, REC_ERR_CONFIG, "flag %s wants a value", argv[i]);
            rec_status st = one_flag(c, argv[i], argv[i + 1], files, why);
            if (st != REC_OK)
                return st;
        }
    }
    return rec_config_check(c, why);
}

rec_status rec_config_check(const rec_config *c, rec_why *why)
{
    hdp_config core = c->core;
    rec_config_resolve(&core, 65536); /* any valid size: the dictionary's is checked at start */
    hdp_status hs = hdp_config_check(&core);
    if (hs != HDP_OK)
        return rec_fail(why, REC_ERR_CONFIG, "core configuration: %s", hdp_status_str(hs));
    if (c->unknown_on && !(c->unknown_threshold >= REC_UNKNOWN_MIN && c->unknown_threshold <= REC_UNKNOWN_MAX))
        return rec_fail(why, REC_ERR_CONFIG, "recognizer.unknown_threshold: %g is out of range %g..%g",
                        c->unknown_threshold, REC_UNKNOWN_MIN, REC_UNKNOWN_MAX);
    if (!c->model_dir[0])
        return rec_fail(why, REC_ERR_CONFIG, "recognizer.model_dir is empty");
    if (c->ask_ranked < 1 || c->ask_ranked > REC_RANKED_MAX)
        return rec_fail(why, REC_ERR_CONFIG, "recognizer.ask_ranked: %u is out of range 1..%u", c->ask_ranked,
                        REC_RANKED_MAX);
    return REC_OK;
}
