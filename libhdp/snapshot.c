/* Snapshots: the whole learned state as little-endian bytes; and category
 * blobs, one category of it (hdp_category_export, at the end).
 *
 *   "HDPS" | u32 version | u64 total bytes | config | [v5: u64 dictionary] |
 *   u32 categories |
 *   per category: label[32] u32 views_taught corrections updates ring_count
 *     ring_next | [Local-LDA: u64 rng] | [v5: provenance: origin[48] u64
 *     created_ms changed_ms u32 views_imported imports n_merged u64
 *     merged[n_merged]] | ring_count stored views: u32 n, u32 ids[n], real
 *     counts[n], [LDA: u16 topic per token] | [Local-HDP: stick_ss[K]
 *     lambda_sum[K] lambda[K][V]] [category BoW: word_total[V + 1]] |
 *   [shared LDA: u64 rng] [shared HDP: u32 views_seen updates, its topics] |
 *   u32 CRC-32 of all before it
 *
 * Reals are IEEE 754 of the build's hdp_real (the config block records its
 * width). The config block holds the writer's layout and learning, not its
 * ask options (versions 1 to 3 held those too; they are skipped). Version
 * 2's block lacks the teach schedule, which then must be version 2's own;
 * version 1 is version 2 but for the shared HDP. A model decodes a snapshot
 * of its V, K, dictionary, method and real type wherever it fits (its
 * categories, rings and views within the model's); the other settings may
 * differ (hdp_model_taught). Decoding validates everything in a first pass
 * that writes nothing, then applies the same bytes in a second pass that
 * cannot fail. */
#include "internal.h"

#include <string.h>

static const unsigned char magic[4] = {'H', 'D', 'P', 'S'};
#define HEADER_BYTES 16u
#define CRC_BYTES 4u

/* ---- writer: measures when p is NULL ---- */
typedef struct writer {
    unsigned char *p;
    size_t len;
} writer;

static void put_bytes(writer *w, const void *src, size_t n)
{
    if (w->p)
        memcpy(w->p + w->len, src, n);
    w->len += n;
}

/* n little-endian bytes of x */
static void put_le(writer *w, uint64_t x, int n)
{
    unsigned char b[8];
    for (int i = 0; i < n; i++)
        b[i] = (unsigned char)(x >> (8 * i));
    put_bytes(w, b, (size_t)n);
}

static void put_u64(writer *w, uint64_t x) { put_le(w, x, 8); }
static void put_u32(writer *w, uint32_t x) { put_le(w, x, 4); }
static void put_u16(writer *w, uint16_t x) { put_le(w, x, 2); }

static void put_f64(writer *w, double x)
{
    uint64_t bits;
    memcpy(&bits, &x, 8);
    put_u64(w, bits);
}

static void put_reals(writer *w, const hdp_real *x, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        if (sizeof(hdp_real) == 8) {
            put_f64(w, (double)x[i]);
        } else {
            uint32_t bits;
            memcpy(&bits, &x[i], 4);
            put_u32(w, bits);
        }
    }
}

/* ---- reader: a short read sets bad and returns zeros ---- */
typedef struct reader {
    const unsigned char *p;
    size_t len, pos;
    bool bad;
} reader;

static const unsigned char *get_bytes(reader *r, size_t n)
{
    if (r->bad || r->len - r->pos < n) {
        r->bad = true;
        return NULL;
    }
    const unsigned char *at = r->p + r->pos;
    r->pos += n;
    return at;
}

/* n little-endian bytes; 0 on a short read */
static uint64_t get_le(reader *r, int n)
{
    const unsigned char *b = get_bytes(r, (size_t)n);
    uint64_t x = 0;
    for (int i = 0; b && i < n; i++)
        x |= (uint64_t)b[i] << (8 * i);
    return x;
}

static uint64_t get_u64(reader *r) { return get_le(r, 8); }
static uint32_t get_u32(reader *r) { return (uint32_t)get_le(r, 4); }
static uint16_t get_u16(reader *r) { return (uint16_t)get_le(r, 2); }

static double get_f64(reader *r)
{
    const uint64_t bits = get_u64(r);
    double x;
    memcpy(&x, &bits, 8);
    return x;
}

static hdp_real get_real(reader *r)
{
    if (sizeof(hdp_real) == 8)
        return (hdp_real)get_f64(r);
    const uint32_t bits = get_u32(r);
    float x;
    memcpy(&x, &bits, 4);
    return (hdp_real)x;
}

/* ---- config block ---- */
/* What version 2 did where version 3 has a field: its teach schedule. */
static const hdp_config v2_schedule = {
    .replay_order = HDP_REPLAY_NEWEST, .teach_passes = 1, .rate_step = HDP_RATE_PER_UPDATE, .init_mass = 100.0};

/* Versions 1 to 3 wrote the ask options inside the block; version 4 writes
 * only what a model must match (the layout and the learning). */
static void put_config(writer *w, const hdp_config *c, uint32_t version)
{
    const bool with_ask = version < 4;
    put_u32(w, (uint32_t)sizeof(hdp_real));
    put_u32(w, c->max_categories);
    put_u32(w, c->max_topics);
    put_u32(w, c->max_view_topics);
    put_u32(w, c->vocab_size);
    put_u32(w, c->max_view_words);
    put_u32(w, c->max_stored_views);
    put_f64(w, c->alpha0);
    put_f64(w, c->gamma);
    put_f64(w, c->eta);
    put_f64(w, c->tau0);
    put_f64(w, c->kappa);
    put_f64(w, c->estep_tolerance);
    put_u32(w, c->estep_max_iter);
    put_f64(w, c->estep_prune_weight);
    put_u32(w, c->replay_views);
    if (with_ask) {
        put_f64(w, c->ask.topic_threshold);
        put_u32(w, (uint32_t)c->ask.score);
        put_f64(w, c->ask.tolerance);
        put_u32(w, c->ask.max_iter);
        put_f64(w, c->ask.score_tolerance);
        put_f64(w, c->ask.prune_weight);
    }
    put_u64(w, c->seed);
    put_u32(w, (uint32_t)c->method);
    put_u32(w, c->gibbs_sweeps);
    put_u32(w, c->max_view_tokens);
    if (version < 3)
        return;
    put_u32(w, (uint32_t)c->replay_order);
    put_u32(w, c->teach_passes);
    put_u32(w, (uint32_t)c->rate_step);
    if (with_ask)
        put_f64(w, c->ask.nearest_weight);
    put_f64(w, c->init_mass);
}


/* The config block, as put_config writes it; *real_bytes is sizeof(hdp_real)
 * of the build that wrote it. c->ask is the defaults, whatever the block of
 * an older version says: ask options are not a snapshot's. */
static void get_config(reader *r, hdp_config *c, uint32_t *real_bytes, uint32_t version)
{
    const bool with_ask = version < 4;
    hdp_config_default(c);
    *real_bytes = get_u32(r);
    c->max_categories = get_u32(r);
    c->max_topics = get_u32(r);
    c->max_view_topics = get_u32(r);
    c->vocab_size = get_u32(r);
    c->max_view_words = get_u32(r);
    c->max_stored_views = get_u32(r);
    c->alpha0 = get_f64(r);
    c->gamma = get_f64(r);
    c->eta = get_f64(r);
    c->tau0 = get_f64(r);
    c->kappa = get_f64(r);
    c->estep_tolerance = get_f64(r);
    c->estep_max_iter = get_u32(r);
    c->estep_prune_weight = get_f64(r);
    c->replay_views = get_u32(r);
    if (with_ask) /* topic_threshold, score, tolerance, max_iter, score_tolerance, prune_weight */
        get_bytes(r, 8 + 4 + 8 + 4 + 8 + 8);
    c->seed = get_u64(r);
    c->method = (hdp_method)get_u32(r);
    c->gibbs_sweeps = get_u32(r);
    c->max_view_tokens = get_u32(r);
    if (version < 3) {
        c->replay_order = v2_schedule.replay_order;
        c->teach_passes = v2_schedule.teach_passes;
        c->rate_step = v2_schedule.rate_step;
        c->init_mass = v2_schedule.init_mass;
        return;
    }
    c->replay_order = (hdp_replay)get_u32(r);
    c->teach_passes = get_u32(r);
    c->rate_step = (hdp_rate)get_u32(r);
    if (with_ask) /* nearest_weight */
        get_bytes(r, 8);
    c->init_mass = get_f64(r);
}

/* Methods whose layout a version changed: a snapshot of it from before that
 * version is refused. Version 2 dropped the shared HDP's stored proportions
 * (and changed how it learns); version 3 added the category BoW. */
static bool readable(const hdp_config *snap, uint32_t version)
{
    if (version < 2 && snap->method == HDP_METHOD_SHARED_HDP)
        return false;
    return version >= 3 || snap->method < HDP_METHOD_BOW_CATEGORY;
}

/* What was encoded: the writer's configuration and real type, the format
 * its categories follow, and the dictionary its words are of. */
typedef struct source {
    hdp_config cfg;
    uint32_t version;    /* of the snapshot format its category records follow */
    uint32_t real_bytes;
    uint64_t dictionary;
} source;

/* The encoded config block (at r) and dictionary id into src. */
static hdp_status source_read(reader *r, uint32_t version, source *src)
{
    src->version = version;
    get_config(r, &src->cfg, &src->real_bytes, version);
    src->dictionary = version >= 5 ? get_u64(r) : 0;
    if (r->bad || hdp_config_check(&src->cfg) != HDP_OK)
        return HDP_ERR_SNAP_CORRUPT;
    return readable(&src->cfg, version) ? HDP_OK : HDP_ERR_SNAP_VERSION;
}

/* HDP_OK when the model m can hold what src describes: its V, K,
 * dictionary, method and real type; the other fields may differ (where it
 * fits is checked per category). */
static hdp_status source_fits(const hdp_model *m, const source *src)
{
    if (src->real_bytes != sizeof(hdp_real) || src->cfg.method != m->cfg.method)
        return HDP_ERR_SNAP_CONFIG;
    if (src->cfg.vocab_size != m->cfg.vocab_size)
        return HDP_ERR_SNAP_VOCAB;
    if (src->cfg.max_topics != m->cfg.max_topics)
        return HDP_ERR_SNAP_TOPICS;
    if (src->dictionary != 0 && m->dictionary != 0 && src->dictionary != m->dictionary)
        return HDP_ERR_SNAP_DICTIONARY;
    return HDP_OK;
}

/* ---- categories ---- */
static bool lda_method(const hdp_config *cfg)
{
    return cfg->method == HDP_METHOD_LOCAL_LDA || cfg->method == HDP_METHOD_SHARED_LDA;
}

static void put_topics(writer *w, const hdp_config *cfg, const hdpi_category *c)
{
    const size_t K = cfg->max_topics, V = cfg->vocab_size;
    put_reals(w, c->stick_ss, K);
    put_reals(w, c->lambda_sum, K);
    put_reals(w, c->lambda, K * V);
}

/* A stored view, then what the method keeps per stored view. */
static void put_stored_view(writer *w, const hdp_model *m, const hdpi_category *c, uint32_t slot)
{
    const hdp_config *cfg = &m->cfg;
    const hdp_bow v = hdpi_ring_view(m, c, slot);
    put_u32(w, v.n);
    for (uint32_t n = 0; n < v.n; n++)
        put_u32(w, v.ids[n]);
    put_reals(w, v.counts, v.n);
    if (lda_method(cfg))
        for (uint32_t i = 0, tokens = hdpi_view_tokens(&v); i < tokens; i++)
            put_u16(w, c->z[(size_t)slot * cfg->max_view_tokens + i]);
}

#define PROVENANCE_BYTES_MAX (HDP_ORIGIN_MAX + 8 + 8 + 4 + 4 + 4 + 8 * HDP_MERGED_MAX)

static void put_provenance(writer *w, const hdp_provenance *p)
{
    put_bytes(w, p->origin, HDP_ORIGIN_MAX);
    put_u64(w, p->created_ms);
    put_u64(w, p->changed_ms);
    put_u32(w, p->views_imported);
    put_u32(w, p->imports);
    put_u32(w, p->n_merged);
    for (uint32_t i = 0; i < p->n_merged; i++)
        put_u64(w, p->merged[i]);
}

/* A snapshot's category keeps its ring slots as they are; a blob's
 * (linear) lists the stored views oldest first, as a ring that has not
 * wrapped. */
static void put_category(writer *w, const hdp_model *m, const hdpi_category *c, bool linear)
{
    const uint32_t S = m->cfg.max_stored_views;
    put_bytes(w, c->label, HDP_LABEL_MAX);
    put_u32(w, c->views_taught);
    put_u32(w, c->corrections);
    put_u32(w, c->updates);
    put_u32(w, c->ring_count);
    put_u32(w, linear ? c->ring_count % S : c->ring_next);
    if (m->cfg.method == HDP_METHOD_LOCAL_LDA)
        put_u64(w, c->rng);
    put_provenance(w, &c->prov);
    for (uint32_t i = 0; i < c->ring_count; i++)
        put_stored_view(w, m, c, linear ? hdpi_ring_slot(m, c, i) : i);
    if (m->cfg.method == HDP_METHOD_LOCAL_HDP)
        put_topics(w, &m->cfg, c);
    if (m->cfg.method == HDP_METHOD_BOW_CATEGORY)
        put_reals(w, c->word_total, m->cfg.vocab_size + 1u);
}

/* The shared model of the shared-topic baselines, after the categories. */
static void put_shared(writer *w, const hdp_model *m)
{
    if (m->cfg.method == HDP_METHOD_SHARED_LDA)
        put_u64(w, m->shared->rng);
    if (m->cfg.method == HDP_METHOD_SHARED_HDP) {
        put_u32(w, m->views_seen);
        put_u32(w, m->shared->updates);
        put_topics(w, &m->cfg, m->shared);
    }
}

/* Magic, version and a total size patched by finish(). */
static void put_header(writer *w, const unsigned char *kind, uint32_t version)
{
    put_bytes(w, kind, 4);
    put_u32(w, version);
    put_u64(w, 0);
}

static size_t finish(writer *w, unsigned char *out)
{
    const size_t total = w->len + CRC_BYTES;
    if (out) {
        writer patch = {out + 8, 0};
        put_u64(&patch, total);
        put_u32(w, hdpi_crc32(out, w->len));
    }
    return total;
}

static size_t walk_encode(const hdp_model *m, unsigned char *out)
{
    writer w = {out, 0};
    put_header(&w, magic, HDP_SNAPSHOT_VERSION);
    put_config(&w, &m->cfg, HDP_SNAPSHOT_VERSION);
    put_u64(&w, m->dictionary);
    put_u32(&w, m->n_categories);
    for (uint32_t i = 0; i < m->n_categories; i++)
        put_category(&w, m, &m->cat[i], false);
    put_shared(&w, m);
    return finish(&w, out);
}

/* The largest category record of a configuration: a full ring of views of
 * max_view_words words and max_view_tokens tokens, every merged id. */
static size_t category_bytes_max(const hdp_config *cfg)
{
    const size_t K = cfg->max_topics, V = cfg->vocab_size, W = cfg->max_view_words, R = sizeof(hdp_real);
    const size_t lda = lda_method(cfg) ? 2 * (size_t)cfg->max_view_tokens : 0;
    const size_t view = 4 + W * (4 + R) + lda;
    size_t category = HDP_LABEL_MAX + 5 * 4 + PROVENANCE_BYTES_MAX + cfg->max_stored_views * view;
    category += cfg->method == HDP_METHOD_LOCAL_LDA ? 8 : 0;
    category += cfg->method == HDP_METHOD_LOCAL_HDP ? (2 * K + K * V) * R : 0;
    category += cfg->method == HDP_METHOD_BOW_CATEGORY ? (V + 1) * R : 0;
    return category;
}

/* Header, config block and dictionary id. */
static size_t preamble_bytes(const hdp_config *cfg)
{
    writer header = {NULL, 0};
    put_header(&header, magic, 0);
    put_config(&header, cfg, HDP_SNAPSHOT_VERSION);
    put_u64(&header, 0);
    return header.len;
}

size_t hdp_encoded_bytes_max(const hdp_config *cfg)
{
    if (hdp_config_check(cfg) != HDP_OK)
        return 0;
    const size_t K = cfg->max_topics, V = cfg->vocab_size, R = sizeof(hdp_real);
    size_t shared = cfg->method == HDP_METHOD_SHARED_LDA ? 8 : 0;
    shared += cfg->method == HDP_METHOD_SHARED_HDP ? 8 + (2 * K + K * V) * R : 0;
    return preamble_bytes(cfg) + 4 + cfg->max_categories * category_bytes_max(cfg) + shared + CRC_BYTES;
}

size_t hdp_encoded_bytes(const hdp_model *m)
{
    return m ? walk_encode(m, NULL) : 0;
}

hdp_status hdp_encode(const hdp_model *m, void *buf, size_t capacity, size_t *written)
{
    if (!m || !buf)
        return HDP_ERR_NULL;
    const size_t need = walk_encode(m, NULL);
    if (capacity < need)
        return HDP_ERR_BUFFER_SMALL;
    walk_encode(m, buf);
    if (written)
        *written = need;
    return HDP_OK;
}

/* ---- decoding ---- */
static bool reals_ok(reader *r, hdp_real *dst, size_t n, double lower_excl, bool apply)
{
    bool ok = true;
    for (size_t i = 0; i < n; i++) {
        const hdp_real x = get_real(r);
        ok &= isfinite(x) && x > lower_excl;
        if (apply)
            dst[i] = x;
    }
    return ok && !r->bad;
}

/* The counters of a category of the writer's layout (cfg). */
static bool counters_ok(const hdp_config *cfg, const hdpi_category *c)
{
    const uint32_t S = cfg->max_stored_views;
    const bool steps_ok = cfg->method != HDP_METHOD_LOCAL_HDP || c->updates >= c->views_taught;
    return c->corrections <= c->views_taught && c->views_taught >= 1 && steps_ok && c->ring_count >= 1 &&
           c->ring_count <= S && c->ring_count <= c->views_taught && c->ring_next < S &&
           (c->ring_count == S || c->ring_next == c->ring_count);
}

static bool topics_ok(reader *r, const hdp_config *cfg, hdpi_category *dst)
{
    const size_t K = cfg->max_topics, V = cfg->vocab_size;
    const bool apply = dst != NULL;
    /* lower bounds: sticks >= 0, lambda + eta > 0 (and so its row sums) */
    return reals_ok(r, dst ? dst->stick_ss : NULL, K, -1e-300, apply) &&
           reals_ok(r, dst ? dst->lambda_sum : NULL, K, -(double)V * cfg->eta, apply) &&
           reals_ok(r, dst ? dst->lambda : NULL, K * V, -cfg->eta, apply);
}

/* Distinct ids below V, checked against the scratch stamps. */
static bool ids_ok(hdp_model *m, reader ids, uint32_t n)
{
    const uint32_t epoch = hdpi_next_epoch(m);
    for (uint32_t i = 0; i < n; i++) {
        const uint32_t id = get_u32(&ids);
        if (id >= m->cfg.vocab_size || m->s.seen[id] == epoch)
            return false;
        m->s.seen[id] = epoch;
    }
    return true;
}

/* The Gibbs topics of a stored view's tokens, each below K: CORRUPT beyond
 * the writer's max_view_tokens, FIT beyond the model's. */
static hdp_status z_ok(hdp_model *m, const source *src, reader *r, reader counts, uint32_t n, uint16_t *dst)
{
    uint64_t tokens = 0;
    for (uint32_t i = 0; i < n; i++)
        tokens += hdpi_count_tokens(get_real(&counts));
    if (tokens > src->cfg.max_view_tokens)
        return HDP_ERR_SNAP_CORRUPT;
    if (tokens > m->cfg.max_view_tokens)
        return HDP_ERR_SNAP_FIT;
    for (uint32_t i = 0; i < tokens; i++) {
        const uint16_t z = get_u16(r);
        if (z >= m->cfg.max_topics)
            return HDP_ERR_SNAP_CORRUPT;
        if (dst)
            dst[i] = z;
    }
    return r->bad ? HDP_ERR_SNAP_CORRUPT : HDP_OK;
}

/* One stored view (and what its method keeps of it) into slot of dst, or
 * only validated when dst is NULL. */
static hdp_status stored_view_ok(hdp_model *m, const source *src, reader *r, hdpi_category *dst, uint32_t slot)
{
    const hdp_config *cfg = &m->cfg;
    const uint32_t W = cfg->max_view_words;
    const uint32_t n = get_u32(r);
    if (r->bad || n < 1 || n > src->cfg.max_view_words)
        return HDP_ERR_SNAP_CORRUPT;
    if (n > W)
        return HDP_ERR_SNAP_FIT;
    const reader ids = {r->p, r->len, r->pos, false};
    if (!get_bytes(r, (size_t)n * 4))
        return HDP_ERR_SNAP_CORRUPT;
    const reader counts = {r->p, r->len, r->pos, false};
    if (!reals_ok(r, dst ? &dst->ring_counts[(size_t)slot * W] : NULL, n, 0.0, dst != NULL))
        return HDP_ERR_SNAP_CORRUPT;
    if (dst) {
        reader at = ids;
        dst->ring_n[slot] = n;
        for (uint32_t i = 0; i < n; i++)
            dst->ring_ids[(size_t)slot * W + i] = get_u32(&at);
    } else if (!ids_ok(m, ids, n)) {
        return HDP_ERR_SNAP_CORRUPT;
    }
    if (!lda_method(cfg))
        return HDP_OK;
    return z_ok(m, src, r, counts, n, dst ? &dst->z[(size_t)slot * cfg->max_view_tokens] : NULL);
}

/* Labels are unique: compared with the earlier ones' offsets in the buffer. */
static bool label_ok(hdp_model *m, const reader *r, size_t at, uint32_t index)
{
    const unsigned char *label = r->p + at;
    if (label[0] == '\0' || memchr(label, '\0', HDP_LABEL_MAX) == NULL)
        return false;
    for (uint32_t i = 0; i < index; i++)
        if (memcmp(r->p + m->s.label_at[i], label, HDP_LABEL_MAX) == 0)
            return false;
    m->s.label_at[index] = at;
    return true;
}

static bool provenance_ok(reader *r, hdp_provenance *p)
{
    const unsigned char *origin = get_bytes(r, HDP_ORIGIN_MAX);
    if (origin)
        memcpy(p->origin, origin, HDP_ORIGIN_MAX);
    p->created_ms = get_u64(r);
    p->changed_ms = get_u64(r);
    p->views_imported = get_u32(r);
    p->imports = get_u32(r);
    p->n_merged = get_u32(r);
    if (r->bad || p->n_merged > HDP_MERGED_MAX || !memchr(p->origin, '\0', HDP_ORIGIN_MAX))
        return false;
    for (uint32_t i = 0; i < p->n_merged; i++)
        p->merged[i] = get_u64(r);
    return !r->bad;
}

/* A category record's label (its offset in the buffer), counters and
 * provenance into hdr, checked against the writer's layout and, unless m is
 * NULL, against the model's ring. */
static hdp_status category_header(const hdp_model *m, const source *src, reader *r, hdpi_category *hdr, size_t *label_at)
{
    *hdr = (hdpi_category){0};
    *label_at = r->pos;
    const unsigned char *label = get_bytes(r, HDP_LABEL_MAX);
    if (label)
        memcpy(hdr->label, label, HDP_LABEL_MAX);
    hdr->views_taught = get_u32(r);
    hdr->corrections = get_u32(r);
    hdr->updates = get_u32(r);
    hdr->ring_count = get_u32(r);
    hdr->ring_next = get_u32(r);
    if (src->cfg.method == HDP_METHOD_LOCAL_LDA)
        hdr->rng = get_u64(r);
    if (src->version >= 5 && !provenance_ok(r, &hdr->prov))
        return HDP_ERR_SNAP_CORRUPT;
    if (r->bad || !counters_ok(&src->cfg, hdr))
        return HDP_ERR_SNAP_CORRUPT;
    return m && hdr->ring_count > m->cfg.max_stored_views ? HDP_ERR_SNAP_FIT : HDP_OK;
}

/* Where stored view i of the record goes in the model's ring: its own slot
 * when the rings are alike, else oldest first from slot 0. */
static uint32_t ring_place(const hdp_model *m, const source *src, const hdpi_category *hdr, uint32_t i)
{
    const uint32_t S = src->cfg.max_stored_views;
    if (S == m->cfg.max_stored_views)
        return i;
    const uint32_t oldest = hdr->ring_count < S ? 0 : hdr->ring_next;
    return (i + S - oldest) % S;
}

/* Reads a category record into dst (or only validates it, dst NULL); index
 * is its place in a snapshot, for the duplicate label check (UINT32_MAX: a
 * blob's, none). */
static hdp_status category_ok(hdp_model *m, const source *src, reader *r, hdpi_category *dst, uint32_t index)
{
    const hdp_config *cfg = &m->cfg;
    hdpi_category hdr;
    size_t label_at = 0;
    hdp_status st = category_header(m, src, r, &hdr, &label_at);
    if (st != HDP_OK)
        return st;
    if (!dst && !label_ok(m, r, label_at, index == UINT32_MAX ? 0 : index))
        return HDP_ERR_SNAP_CORRUPT;
    if (dst) {
        memcpy(dst->label, hdr.label, HDP_LABEL_MAX);
        dst->views_taught = hdr.views_taught;
        dst->corrections = hdr.corrections;
        dst->updates = hdr.updates;
        dst->ring_count = hdr.ring_count;
        dst->ring_next = src->cfg.max_stored_views == cfg->max_stored_views ? hdr.ring_next
                                                                            : hdr.ring_count % cfg->max_stored_views;
        dst->rng = hdr.rng;
        dst->prov = hdr.prov;
    }
    for (uint32_t i = 0; st == HDP_OK && i < hdr.ring_count; i++)
        st = stored_view_ok(m, src, r, dst, ring_place(m, src, &hdr, i));
    if (st == HDP_OK && cfg->method == HDP_METHOD_LOCAL_HDP && !topics_ok(r, cfg, dst))
        st = HDP_ERR_SNAP_CORRUPT;
    /* counts >= 0 */
    if (st == HDP_OK && cfg->method == HDP_METHOD_BOW_CATEGORY &&
        !reals_ok(r, dst ? dst->word_total : NULL, cfg->vocab_size + 1u, -1e-300, dst != NULL))
        st = HDP_ERR_SNAP_CORRUPT;
    return st;
}

static bool shared_ok(hdp_model *m, reader *r, bool apply)
{
    if (m->cfg.method == HDP_METHOD_SHARED_LDA) {
        const uint64_t rng = get_u64(r);
        if (apply)
            m->shared->rng = rng;
    }
    if (m->cfg.method == HDP_METHOD_SHARED_HDP) {
        const uint32_t seen = get_u32(r), updates = get_u32(r);
        if (r->bad || updates < seen)
            return false;
        if (apply) {
            m->views_seen = seen;
            m->shared->updates = updates;
        }
        return topics_ok(r, &m->cfg, apply ? m->shared : NULL);
    }
    return !r->bad;
}

/* The total size and format version of a snapshot or blob (its magic
 * `kind`, versions 1..newest), its checksum verified. */
static hdp_status check_header(const unsigned char *p, size_t bytes, const unsigned char *kind, uint32_t newest,
                               size_t *total, uint32_t *version)
{
    if (bytes < HEADER_BYTES)
        return HDP_ERR_SNAP_TRUNCATED;
    if (memcmp(p, kind, 4) != 0)
        return HDP_ERR_SNAP_MAGIC;
    reader r = {p, bytes, 4, false};
    *version = get_u32(&r);
    if (*version < 1 || *version > newest)
        return HDP_ERR_SNAP_VERSION;
    const uint64_t stated = get_u64(&r);
    if (stated > bytes)
        return HDP_ERR_SNAP_TRUNCATED;
    if (stated < bytes || stated < HEADER_BYTES + CRC_BYTES)
        return HDP_ERR_SNAP_CORRUPT;
    reader crc = {p, bytes, bytes - CRC_BYTES, false};
    if (get_u32(&crc) != hdpi_crc32(p, bytes - CRC_BYTES))
        return HDP_ERR_SNAP_CHECKSUM;
    *total = (size_t)stated;
    return HDP_OK;
}

static hdp_status walk_decode(hdp_model *m, const unsigned char *p, size_t total, uint32_t version, bool apply)
{
    reader r = {p, total - CRC_BYTES, HEADER_BYTES, false};
    source src;
    hdp_status st = source_read(&r, version, &src);
    if (st == HDP_OK)
        st = source_fits(m, &src);
    if (st != HDP_OK)
        return st;
    const uint32_t n = get_u32(&r);
    if (r.bad || n > src.cfg.max_categories)
        return HDP_ERR_SNAP_CORRUPT;
    if (n > m->cfg.max_categories)
        return HDP_ERR_SNAP_FIT;
    for (uint32_t i = 0; st == HDP_OK && i < n; i++)
        st = category_ok(m, &src, &r, apply ? &m->cat[i] : NULL, i);
    if (st != HDP_OK)
        return st;
    if (!shared_ok(m, &r, apply) || r.pos != r.len)
        return HDP_ERR_SNAP_CORRUPT;
    if (apply) {
        m->n_categories = n;
        m->taught = src.cfg;
        m->undo_valid = false;
        m->dictionary = m->dictionary ? m->dictionary : src.dictionary;
        if (hdpi_ops(m)->rebuild)
            hdpi_ops(m)->rebuild(m);
    }
    return HDP_OK;
}

hdp_status hdp_snapshot_config(const void *buf, size_t bytes, hdp_config *cfg)
{
    if (!buf || !cfg)
        return HDP_ERR_NULL;
    size_t total = 0;
    uint32_t version = 0;
    const hdp_status st = check_header(buf, bytes, magic, HDP_SNAPSHOT_VERSION, &total, &version);
    if (st != HDP_OK)
        return st;
    reader r = {buf, total - CRC_BYTES, HEADER_BYTES, false};
    hdp_config snap;
    uint32_t real_bytes = 0;
    get_config(&r, &snap, &real_bytes, version);
    if (r.bad || hdp_config_check(&snap) != HDP_OK)
        return HDP_ERR_SNAP_CORRUPT;
    if (!readable(&snap, version))
        return HDP_ERR_SNAP_VERSION;
    if (real_bytes != sizeof(hdp_real))
        return HDP_ERR_SNAP_CONFIG;
    *cfg = snap;
    return HDP_OK;
}

hdp_status hdp_decode(hdp_model *m, const void *buf, size_t bytes)
{
    if (!m || !buf)
        return HDP_ERR_NULL;
    size_t total = 0;
    uint32_t version = 0;
    hdp_status st = check_header(buf, bytes, magic, HDP_SNAPSHOT_VERSION, &total, &version);
    if (st == HDP_OK)
        st = walk_decode(m, buf, total, version, false);
    if (st == HDP_OK)
        st = walk_decode(m, buf, total, version, true);
    return st;
}

/* ---- category blobs ----
 *   "HDPC" | u32 version | u64 total bytes | config block | u64 dictionary |
 *   exporter origin[HDP_ORIGIN_MAX] | u64 exported_ms | one category record
 *   as a snapshot of version BLOB_RECORD writes it, its stored views oldest
 *   first | u32 CRC-32 of all before it */
static const unsigned char blob_magic[4] = {'H', 'D', 'P', 'C'};
#define BLOB_RECORD 5u

static size_t walk_blob(const hdp_model *m, const hdpi_category *c, unsigned char *out)
{
    writer w = {out, 0};
    put_header(&w, blob_magic, HDP_BLOB_VERSION);
    put_config(&w, &m->cfg, BLOB_RECORD);
    put_u64(&w, m->dictionary);
    put_bytes(&w, m->origin, HDP_ORIGIN_MAX);
    put_u64(&w, m->clock_ms);
    put_category(&w, m, c, true);
    return finish(&w, out);
}

size_t hdp_category_export_bytes_max(const hdp_config *cfg)
{
    if (hdp_config_check(cfg) != HDP_OK)
        return 0;
    return preamble_bytes(cfg) + HDP_ORIGIN_MAX + 8 + category_bytes_max(cfg) + CRC_BYTES;
}

hdp_status hdp_category_export(const hdp_model *m, const char *label, uint8_t *buf, size_t cap, size_t *len)
{
    if (!m || (!buf && (cap > 0 || !len)))
        return HDP_ERR_NULL;
    const hdp_status st = hdpi_check_label(label);
    if (st != HDP_OK)
        return st;
    if (!hdpi_portable(&m->cfg))
        return HDP_ERR_NOT_PORTABLE;
    const uint32_t i = hdpi_find_label(m, label);
    if (i == UINT32_MAX)
        return HDP_ERR_UNKNOWN_LABEL;
    const size_t need = walk_blob(m, &m->cat[i], NULL);
    if (len)
        *len = need;
    if (!buf)
        return HDP_OK;
    if (cap < need)
        return HDP_ERR_BUFFER_SMALL;
    walk_blob(m, &m->cat[i], buf);
    return HDP_OK;
}

static uint64_t fnv1a64(const unsigned char *p, size_t n)
{
    uint64_t h = 0xcbf29ce484222325ull;
    for (size_t i = 0; i < n; i++)
        h = (h ^ p[i]) * 0x100000001b3ull;
    return h;
}

/* A blob whose header, checksum and preamble hold: its source, where its
 * category record starts and ends, and its report (action ADDED). */
typedef struct blob {
    source src;
    size_t record_at, end;
    hdp_import_report rep;
} blob;

static hdp_status blob_open(const unsigned char *p, size_t len, blob *b)
{
    size_t total = 0;
    uint32_t version = 0;
    hdp_status st = check_header(p, len, blob_magic, HDP_BLOB_VERSION, &total, &version);
    if (st != HDP_OK)
        return st;
    reader r = {p, total - CRC_BYTES, HEADER_BYTES, false};
    *b = (blob){.end = total - CRC_BYTES};
    st = source_read(&r, BLOB_RECORD, &b->src);
    if (st != HDP_OK)
        return st;
    const unsigned char *exporter = get_bytes(&r, HDP_ORIGIN_MAX);
    if (!exporter || !memchr(exporter, '\0', HDP_ORIGIN_MAX))
        return HDP_ERR_SNAP_CORRUPT;
    memcpy(b->rep.exporter, exporter, HDP_ORIGIN_MAX);
    b->rep.exported_ms = get_u64(&r);
    b->record_at = r.pos;
    hdpi_category hdr;
    size_t label_at = 0;
    st = category_header(NULL, &b->src, &r, &hdr, &label_at);
    if (st != HDP_OK || hdr.label[0] == '\0' || !memchr(hdr.label, '\0', HDP_LABEL_MAX))
        return HDP_ERR_SNAP_CORRUPT;
    memcpy(b->rep.label, hdr.label, HDP_LABEL_MAX);
    b->rep.blob_id = fnv1a64(p, total);
    b->rep.views_taught = hdr.views_taught;
    b->rep.corrections = hdr.corrections;
    b->rep.views_stored = hdr.ring_count;
    b->rep.provenance = hdr.prov;
    return HDP_OK;
}

hdp_status hdp_category_blob_info(const uint8_t *buf, size_t len, hdp_import_report *report)
{
    if (!buf || !report)
        return HDP_ERR_NULL;
    blob b;
    const hdp_status st = blob_open(buf, len, &b);
    if (st == HDP_OK)
        *report = b.rep;
    return st;
}

/* The next stored view of a record (validated) into the import scratch. */
static hdp_bow next_view(hdp_model *m, const source *src, reader *r)
{
    hdp_bow v = {m->s.import_ids, m->s.import_counts, get_u32(r)};
    for (uint32_t i = 0; i < v.n; i++)
        m->s.import_ids[i] = get_u32(r);
    for (uint32_t i = 0; i < v.n; i++)
        m->s.import_counts[i] = get_real(r);
    if (lda_method(&src->cfg)) /* its Gibbs topics: a merge samples its own */
        get_bytes(r, 2 * (size_t)hdpi_view_tokens(&v));
    return v;
}

/* c stores a view of the same words and counts. */
static bool stored_in(const hdp_model *m, const hdpi_category *c, const hdp_bow *v)
{
    for (uint32_t slot = 0; slot < c->ring_count; slot++) {
        const hdp_bow s = hdpi_ring_view(m, c, slot);
        if (s.n == v->n && memcmp(s.ids, v->ids, sizeof(uint32_t) * v->n) == 0 &&
            memcmp(s.counts, v->counts, sizeof(hdp_real) * v->n) == 0)
            return true;
    }
    return false;
}

/* The record's stored views that c does not store. */
static uint32_t new_views(hdp_model *m, const blob *b, const unsigned char *p, const hdpi_category *c)
{
    reader r = {p, b->end, b->record_at, false};
    hdpi_category hdr;
    size_t label_at = 0;
    category_header(NULL, &b->src, &r, &hdr, &label_at);
    uint32_t n = 0;
    for (uint32_t i = 0; i < hdr.ring_count; i++) {
        const hdp_bow v = next_view(m, &b->src, &r);
        n += !stored_in(m, c, &v);
    }
    return n;
}

/* One view into c as a teach does: |c| the views taught so far and this one. */
static hdp_status teach_one(hdp_model *m, hdpi_category *c, const hdp_bow *v)
{
    hdp_status st = hdpi_check_view(m, v);
    if (st == HDP_OK)
        st = hdpi_ops(m)->teach(m, c, v, c->views_taught + 1.0);
    c->views_taught += st == HDP_OK;
    return st;
}

/* The merge rule (docs/core.md "Fleet", chosen by measurement): category
 * index taught anew from its initial topics with its own stored views (the
 * category as it was, in keep) and the record's new ones, interleaved oldest
 * first (own 1, theirs 1, own 2, ...). Its label, corrections and
 * provenance stay; |c| is its own plus the views added (*added). */
static hdp_status rebuild_merged(hdp_model *m, const blob *b, const unsigned char *p, uint32_t index,
                                 const hdpi_category *keep, uint32_t *added)
{
    hdpi_category *c = &m->cat[index];
    hdpi_category_init(m, index, keep->label);
    reader r = {p, b->end, b->record_at, false};
    hdpi_category hdr;
    size_t label_at = 0;
    category_header(NULL, &b->src, &r, &hdr, &label_at);
    uint32_t own = 0, theirs = 0;
    hdp_status st = HDP_OK;
    *added = 0;
    while (st == HDP_OK && (own < keep->ring_count || theirs < hdr.ring_count)) {
        if (own < keep->ring_count) {
            const hdp_bow v = hdpi_ring_view(m, keep, hdpi_ring_slot(m, keep, own++));
            st = teach_one(m, c, &v);
        }
        while (st == HDP_OK && theirs < hdr.ring_count) {
            theirs++;
            const hdp_bow v = next_view(m, &b->src, &r);
            if (stored_in(m, keep, &v))
                continue;
            st = teach_one(m, c, &v);
            ++*added;
            break;
        }
    }
    memcpy(c->label, keep->label, HDP_LABEL_MAX);
    c->views_taught = keep->views_taught + *added;
    /* t_c: the rebuild's M-steps, and at least one per view it counts (the
     * invariant a snapshot's decode checks), when it had views beyond its ring */
    c->updates = c->updates > c->views_taught ? c->updates : c->views_taught;
    c->corrections = keep->corrections;
    c->prov = keep->prov;
    return st;
}

/* What an import that changed c records in its provenance. */
static void note_import(hdp_model *m, hdpi_category *c, const blob *b, uint32_t added)
{
    c->prov.views_imported += added;
    c->prov.imports++;
    c->prov.changed_ms = m->clock_ms;
    hdpi_note_merged(c, b->rep.blob_id);
    if (m->undo_valid && strncmp(m->undo_label, c->label, HDP_LABEL_MAX) == 0)
        m->undo_valid = false;
}

/* A new label: the blob's category into the free slot. */
static hdp_status import_new(hdp_model *m, blob *b, const unsigned char *p)
{
    if (m->n_categories == m->cfg.max_categories)
        return HDP_ERR_TABLE_FULL;
    const uint32_t index = m->n_categories;
    hdpi_category *c = &m->cat[index];
    hdpi_category_init(m, index, b->rep.label); /* then the blob's state over it */
    reader r = {p, b->end, b->record_at, false};
    category_ok(m, &b->src, &r, c, UINT32_MAX); /* validated: cannot fail */
    if (c->prov.origin[0] == '\0')
        memcpy(c->prov.origin, b->rep.exporter, HDP_ORIGIN_MAX);
    c->prov.views_imported = 0;
    note_import(m, c, b, c->views_taught);
    m->n_categories++;
    if (hdpi_ops(m)->rebuild)
        hdpi_ops(m)->rebuild(m);
    b->rep.action = HDP_IMPORT_ADDED;
    b->rep.index = index;
    b->rep.views_added = c->ring_count;
    return HDP_OK;
}

/* A label both have, and the blob has views it lacks: rebuilt with them;
 * all or nothing (the other spare keeps the category until it is done). */
static hdp_status import_merge(hdp_model *m, blob *b, const unsigned char *p, uint32_t index)
{
    hdpi_category *c = &m->cat[index];
    b->rep.index = index;
    b->rep.action = HDP_IMPORT_UNCHANGED;
    for (uint32_t i = 0; i < c->prov.n_merged; i++)
        if (c->prov.merged[i] == b->rep.blob_id)
            return HDP_OK;
    if (new_views(m, b, p, c) == 0)
        return HDP_OK;
    hdpi_category *keep = &m->spare[1u - m->undo_slot];
    hdpi_slot_copy(&m->cfg, keep, c);
    uint32_t added = 0;
    const hdp_status st = rebuild_merged(m, b, p, index, keep, &added);
    if (st != HDP_OK) {
        hdpi_slot_copy(&m->cfg, c, keep);
        return st;
    }
    note_import(m, c, b, added);
    b->rep.action = HDP_IMPORT_MERGED;
    b->rep.views_added = added;
    return HDP_OK;
}

hdp_status hdp_category_import(hdp_model *m, const uint8_t *buf, size_t len, hdp_import_report *report)
{
    if (!m || !buf)
        return HDP_ERR_NULL;
    if (!hdpi_portable(&m->cfg))
        return HDP_ERR_NOT_PORTABLE;
    blob b;
    hdp_status st = blob_open(buf, len, &b);
    if (st == HDP_OK)
        st = source_fits(m, &b.src);
    if (st != HDP_OK)
        return st;
    reader r = {buf, b.end, b.record_at, false};
    st = category_ok(m, &b.src, &r, NULL, UINT32_MAX);
    if (st == HDP_OK && r.pos != r.len)
        st = HDP_ERR_SNAP_CORRUPT;
    if (st != HDP_OK)
        return st;
    b.rep.taught_differs = hdpi_settings_differ(&b.src.cfg, &m->cfg);
    const uint32_t index = hdpi_find_label(m, b.rep.label);
    st = index == UINT32_MAX ? import_new(m, &b, buf) : import_merge(m, &b, buf, index);
    if (st == HDP_OK && report)
        *report = b.rep;
    return st;
}
