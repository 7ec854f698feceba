#include "bowfile.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int tp_parse_words(const char *text, uint32_t *ids, hdp_real *counts, uint32_t cap, uint32_t *n,
                   char *err, size_t err_bytes)
{
    const char *p = text;
    *n = 0;
    for (;;) {
        while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
            p++;
        if (*p == '#')
            while (*p && *p != '\n')
                p++;
        if (*p == '\0')
            return 0;
        if (*p == '\n')
            continue;
        char *end;
        errno = 0;
        unsigned long id = strtoul(p, &end, 10);
        if (end == p || *end != ':' || errno || id > UINT32_MAX) {
            snprintf(err, err_bytes, "bad word \"%.20s\": want id:count", p);
            return -1;
        }
        p = end + 1;
        double c = strtod(p, &end);
        if (end == p || !isfinite(c)) {
            snprintf(err, err_bytes, "bad count after word %lu", id);
            return -1;
        }
        if (*n == cap) {
            snprintf(err, err_bytes, "more than %u words", cap);
            return -1;
        }
        ids[*n] = (uint32_t)id;
        counts[*n] = (hdp_real)c;
        (*n)++;
        p = end;
    }
}

static char *slurp(const char *path, char *err, size_t err_bytes)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    long len = -1;
    if (f && fseek(f, 0, SEEK_END) == 0 && (len = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0)
        buf = malloc((size_t)len + 1);
    if (buf && fread(buf, 1, (size_t)len, f) == (size_t)len)
        buf[len] = '\0';
    else {
        free(buf);
        buf = NULL;
        snprintf(err, err_bytes, "%s: %s", path, f ? "read failed" : strerror(errno));
    }
    if (f)
        fclose(f);
    return buf;
}

int tp_read_view(const char *path, uint32_t *ids, hdp_real *counts, uint32_t cap, uint32_t *n,
                 char *err, size_t err_bytes)
{
    char *text = slurp(path, err, err_bytes);
    if (!text)
        return -1;
    char inner[160];
    int rc = tp_parse_words(text, ids, counts, cap, n, inner, sizeof inner);
    if (rc != 0)
        snprintf(err, err_bytes, "%s: %s", path, inner);
    free(text);
    return rc;
}

/* ---- datasets ----------------------------------------------------------- */

/* The i-th tab-separated field of line (modified in place), or NULL. */
static char *field(char *line, int i)
{
    char *p = line;
    for (int k = 0; k < i && p; k++) {
        p = strchr(p, '\t');
        p = p ? p + 1 : NULL;
    }
    if (p) {
        char *tab = strchr(p, '\t');
        if (tab)
            *tab = '\0';
    }
    return p;
}

typedef struct row {
    char label[HDP_LABEL_MAX];
    char *instance;
    uint32_t first, n; /* words in the shared arrays */
    uint32_t category;
} row;

typedef struct reader {
    row *rows;
    uint32_t n_rows, cap_rows;
    uint32_t *ids;
    hdp_real *counts;
    uint32_t n_words, cap_words;
} reader;

static int grow(void **p, uint32_t *cap, uint32_t need, size_t elem)
{
    if (need <= *cap)
        return 0;
    uint32_t nc = *cap ? *cap * 2 : 256;
    while (nc < need)
        nc *= 2;
    void *np = realloc(*p, (size_t)nc * elem);
    if (!np)
        return -1;
    *p = np;
    *cap = nc;
    return 0;
}

static int add_row(reader *r, char *line, char *err, size_t err_bytes)
{
    char copy[HDP_LABEL_MAX];
    char *cls = field(line, 1);
    if (!cls || strlen(cls) >= HDP_LABEL_MAX) {
        snprintf(err, err_bytes, "row %u: missing or too long class", r->n_rows + 1);
        return -1;
    }
    strcpy(copy, cls);
    char *instance = cls + strlen(cls) + 1;
    char *words = field(instance, 2);
    instance[strcspn(instance, "\t")] = '\0';
    uint32_t words_cap = r->cap_words, words_need = r->n_words + 4096;
    if (!words || grow((void **)&r->rows, &r->cap_rows, r->n_rows + 1, sizeof *r->rows) ||
        grow((void **)&r->ids, &words_cap, words_need, sizeof *r->ids) ||
        grow((void **)&r->counts, &r->cap_words, words_need, sizeof *r->counts)) {
        snprintf(err, err_bytes, "row %u: %s", r->n_rows + 1, words ? "out of memory" : "no words");
        return -1;
    }
    row *w = &r->rows[r->n_rows];
    strcpy(w->label, copy);
    if (!(w->instance = strdup(instance))) {
        snprintf(err, err_bytes, "row %u: out of memory", r->n_rows + 1);
        return -1;
    }
    w->first = r->n_words;
    r->n_rows++;
    if (tp_parse_words(words, r->ids + w->first, r->counts + w->first, 4096, &w->n, err,
                       err_bytes) != 0)
        return -1;
    r->n_words += w->n;
    return 0;
}

static int read_rows(const char *path, reader *r, char *err, size_t err_bytes)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, err_bytes, "%s: %s", path, strerror(errno));
        return -1;
    }
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    int rc = 0, header = 0;
    while (rc == 0 && (len = getline(&line, &cap, f)) >= 0) {
        if (len && line[len - 1] == '\n')
            line[len - 1] = '\0';
        if (line[0] == '#' || line[0] == '\0')
            continue;
        if (!header++)
            continue; /* the column names */
        rc = add_row(r, line, err, err_bytes);
    }
    free(line);
    fclose(f);
    return rc;
}

/* Groups rows by label into out. */
static int group(reader *r, tp_owned_dataset *out)
{
    uint32_t C = 0;
    out->categories = calloc(r->n_rows ? r->n_rows : 1, sizeof *out->categories);
    out->views = calloc(r->n_rows ? r->n_rows : 1, sizeof *out->views);
    out->instances = calloc(r->n_rows ? r->n_rows : 1, sizeof *out->instances);
    if (!out->categories || !out->views || !out->instances)
        return -1;
    for (uint32_t i = 0; i < r->n_rows; i++) {
        uint32_t c = 0;
        while (c < C && strcmp(out->categories[c].label, r->rows[i].label) != 0)
            c++;
        if (c == C)
            strcpy(out->categories[C++].label, r->rows[i].label);
        r->rows[i].category = c;
        out->categories[c].n_views++;
    }
    uint32_t at = 0;
    for (uint32_t c = 0; c < C; c++) {
        out->categories[c].views = out->views + at;
        uint32_t k = 0;
        for (uint32_t i = 0; i < r->n_rows; i++)
            if (r->rows[i].category == c) {
                out->instances[at + k] = r->rows[i].instance;
                r->rows[i].instance = NULL;
                out->views[at + k++] =
                    (hdp_bow){r->ids + r->rows[i].first, r->counts + r->rows[i].first, r->rows[i].n};
            }
        at += k;
    }
    out->data = (tp_dataset){C, out->categories};
    return 0;
}

int tp_read_dataset(const char *path, tp_owned_dataset *out, char *err, size_t err_bytes)
{
    reader r;
    memset(&r, 0, sizeof r);
    memset(out, 0, sizeof *out);
    int rc = read_rows(path, &r, err, err_bytes);
    if (rc == 0 && (rc = group(&r, out)) != 0)
        snprintf(err, err_bytes, "%s: out of memory", path);
    out->ids = r.ids;
    out->counts = r.counts;
    for (uint32_t i = 0; i < r.n_rows; i++)
        free(r.rows[i].instance);
    free(r.rows);
    if (rc != 0)
        tp_free_dataset(out);
    return rc;
}

void tp_free_dataset(tp_owned_dataset *d)
{
    uint32_t n = 0;
    for (uint32_t c = 0; d->categories && c < d->data.n_categories; c++)
        n += d->categories[c].n_views;
    for (uint32_t i = 0; d->instances && i < n; i++)
        free(d->instances[i]);
    free(d->instances);
    free(d->categories);
    free(d->views);
    free(d->ids);
    free(d->counts);
    memset(d, 0, sizeof *d);
}
