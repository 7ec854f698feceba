/* A category as a portable unit (issue 31): blobs exported and imported,
 * the merge rule, refusals that change nothing, a person's forget / undo /
 * rename, provenance, and snapshots of another layout or other learning
 * settings. */
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "check.h"
#include "support/synth.h"

typedef struct fixture {
    void *arena;
    hdp_model *m;
} fixture;

static hdp_config small_config(void)
{
    hdp_config c;
    hdp_config_default(&c);
    c.max_categories = 6;
    c.max_topics = 20;
    c.vocab_size = 60;
    c.max_view_words = 60;
    c.max_stored_views = 8;
    return c;
}

static int fixture_init(fixture *f, const hdp_config *cfg)
{
    const size_t bytes = hdp_arena_bytes(cfg);
    f->arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    return f->arena && hdp_init(cfg, f->arena, bytes, &f->m) == HDP_OK ? 0 : -1;
}

static void fixture_free(fixture *f)
{
    free(f->arena);
}

/* A byte buffer of a model's snapshot or a category's blob; caller frees. */
typedef struct bytes {
    unsigned char *p;
    size_t n;
} bytes;

static bytes snapshot(const hdp_model *m)
{
    bytes b = {malloc(hdp_encoded_bytes(m)), 0};
    if (b.p && hdp_encode(m, b.p, hdp_encoded_bytes(m), &b.n) != HDP_OK)
        b.n = 0;
    return b;
}

static bytes blob_of(const hdp_model *m, const char *label)
{
    bytes b = {malloc(hdp_category_export_bytes_max(hdp_model_config(m))), 0};
    if (b.p && hdp_category_export(m, label, b.p, hdp_category_export_bytes_max(hdp_model_config(m)), &b.n) != HDP_OK)
        b.n = 0;
    return b;
}

static bool same(bytes a, bytes b)
{
    return a.n == b.n && a.n > 0 && memcmp(a.p, b.p, a.n) == 0;
}

/* small_config()'s sizes with method's own defaults. */
static hdp_config small_method_config(hdp_method method)
{
    hdp_config cfg = small_config();
    hdp_config_method_default(&cfg, method);
    const hdp_config small = small_config();
    cfg.max_categories = small.max_categories;
    cfg.max_topics = small.max_topics;
    cfg.vocab_size = cfg.max_view_words = small.vocab_size;
    cfg.max_stored_views = small.max_stored_views;
    return cfg;
}

static synth_world world;
static synth_shape shapes[4];
static synth_view view; /* large: kept off the stack */

static void world_init(uint64_t seed)
{
    synth_world_free(&world);
    synth_world_init(&world, 60, 8, 0.1, 0, seed);
    for (int i = 0; i < 4; i++)
        shapes[i] = synth_random_shape(&world, 2);
}

/* `per` views of shape s taught as label. */
static hdp_status teach_n(hdp_model *m, const char *label, uint32_t s, uint32_t per)
{
    for (uint32_t r = 0; r < per; r++) {
        synth_draw_view(&world, &shapes[s], 100 + synth_uniform(&world, 150), 60, &view);
        const hdp_bow bow = synth_bow(&view);
        const hdp_status st = hdp_teach(m, label, &bow);
        if (st != HDP_OK)
            return st;
    }
    return HDP_OK;
}

/* Category a of x and b of y learned the same: stored views, topics, counts. */
static bool same_category(const hdp_model *x, uint32_t a, const hdp_model *y, uint32_t b)
{
    hdp_category_info ia, ib;
    if (hdp_category(x, a, &ia) != HDP_OK || hdp_category(y, b, &ib) != HDP_OK)
        return false;
    if (strcmp(ia.label, ib.label) || ia.views_taught != ib.views_taught || ia.views_stored != ib.views_stored ||
        ia.updates != ib.updates || ia.corrections != ib.corrections)
        return false;
    for (uint32_t j = 0; j < ia.views_stored; j++) {
        hdp_bow va, vb;
        if (hdp_category_view(x, a, j, &va) != HDP_OK || hdp_category_view(y, b, j, &vb) != HDP_OK ||
            va.n != vb.n || memcmp(va.ids, vb.ids, 4 * va.n) || memcmp(va.counts, vb.counts, sizeof(hdp_real) * va.n))
            return false;
    }
    const hdp_config *c = hdp_model_config(x);
    const size_t K = c->max_topics, V = c->vocab_size;
    hdp_real *wa = malloc(sizeof(hdp_real) * K * (V + 1)), *wb = malloc(sizeof(hdp_real) * K * (V + 1));
    bool ok = wa && wb && hdp_category_topics(x, a, wa, wa + K) == HDP_OK &&
              hdp_category_topics(y, b, wb, wb + K) == HDP_OK && memcmp(wa, wb, sizeof(hdp_real) * K * (V + 1)) == 0;
    free(wa);
    free(wb);
    return ok;
}

/* ---- blobs ---- */
static void export_import_round_trip(void)
{
    const hdp_config cfg = small_config();
    fixture a, b;
    CHECK(fixture_init(&a, &cfg) == 0 && fixture_init(&b, &cfg) == 0);
    world_init(3);
    CHECK(hdp_set_origin(a.m, "robot-a") == HDP_OK && hdp_set_clock(a.m, 1000) == HDP_OK);
    CHECK(teach_n(a.m, "mug", 0, 5) == HDP_OK && teach_n(a.m, "bowl", 1, 11) == HDP_OK);
    CHECK(hdp_set_clock(a.m, 2000) == HDP_OK);
    size_t need = 0;
    CHECK(hdp_category_export(a.m, "bowl", NULL, 0, &need) == HDP_OK && need > 0);
    bytes blob = blob_of(a.m, "bowl");
    CHECK(blob.n == need && need <= hdp_category_export_bytes_max(&cfg));
    CHECK(hdp_category_export(a.m, "bowl", blob.p, need - 1, &need) == HDP_ERR_BUFFER_SMALL);
    CHECK(hdp_category_export(a.m, "cup", blob.p, need, &need) == HDP_ERR_UNKNOWN_LABEL);
    hdp_import_report info, rep;
    CHECK(hdp_category_blob_info(blob.p, blob.n, &info) == HDP_OK);
    CHECK(strcmp(info.label, "bowl") == 0 && info.views_taught == 11 && info.views_stored == 8);
    CHECK(strcmp(info.exporter, "robot-a") == 0 && info.exported_ms == 2000);
    CHECK(strcmp(info.provenance.origin, "robot-a") == 0 && info.provenance.created_ms == 1000);
    CHECK(hdp_set_clock(b.m, 5000) == HDP_OK);
    CHECK(hdp_category_import(b.m, blob.p, blob.n, &rep) == HDP_OK);
    CHECK(rep.action == HDP_IMPORT_ADDED && rep.index == 0 && rep.views_added == 8 && rep.blob_id == info.blob_id);
    CHECK(rep.taught_differs == 0);
    /* the wrapped ring (11 views into 8 slots) arrives oldest first, the model as taught */
    CHECK(same_category(a.m, 1, b.m, 0));
    hdp_provenance p;
    CHECK(hdp_category_provenance(b.m, 0, &p) == HDP_OK);
    CHECK(strcmp(p.origin, "robot-a") == 0 && p.created_ms == 1000 && p.changed_ms == 5000);
    CHECK(p.imports == 1 && p.views_imported == 11 && p.n_merged == 1 && p.merged[0] == rep.blob_id);
    /* and it scores views as it did on a */
    for (int t = 0; t < 5; t++) {
        synth_draw_view(&world, &shapes[t % 2], 180, 60, &view);
        const hdp_bow bow = synth_bow(&view);
        uint32_t ra[2], rb[1];
        hdp_real sa[2], sb[1];
        hdp_answer aa = {ra, sa, 2, 0, 0}, ab = {rb, sb, 1, 0, 0};
        CHECK(hdp_ask(a.m, &bow, &aa) == HDP_OK && hdp_ask(b.m, &bow, &ab) == HDP_OK);
        CHECK(sb[0] == sa[ra[0] == 1 ? 0 : 1]);
    }
    free(blob.p);
    fixture_free(&a);
    fixture_free(&b);
}

/* Every per-category method: its categories, exported and imported into an
 * empty model in the same order, answer as they did. */
static void every_portable_method_round_trips(void)
{
    const hdp_method methods[] = {HDP_METHOD_LOCAL_HDP, HDP_METHOD_LOCAL_LDA, HDP_METHOD_BOW, HDP_METHOD_BOW_CATEGORY};
    for (size_t k = 0; k < sizeof methods / sizeof methods[0]; k++) {
        const hdp_config cfg = small_method_config(methods[k]);
        fixture a, b;
        CHECK(fixture_init(&a, &cfg) == 0 && fixture_init(&b, &cfg) == 0);
        world_init(19);
        CHECK(teach_n(a.m, "mug", 0, 3) == HDP_OK && teach_n(a.m, "bowl", 1, 9) == HDP_OK);
        const char *labels[] = {"mug", "bowl"};
        for (int i = 0; i < 2; i++) {
            bytes blob = blob_of(a.m, labels[i]);
            hdp_import_report rep;
            CHECK_MSG(hdp_category_import(b.m, blob.p, blob.n, &rep) == HDP_OK && rep.action == HDP_IMPORT_ADDED,
                      "%s: import %s", hdp_method_names[methods[k]], labels[i]);
            free(blob.p);
        }
        for (int t = 0; t < 4; t++) {
            synth_draw_view(&world, &shapes[t % 2], 180, 60, &view);
            const hdp_bow bow = synth_bow(&view);
            uint32_t ra[2], rb[2];
            hdp_real sa[2], sb[2];
            hdp_answer aa = {ra, sa, 2, 0, 0}, ab = {rb, sb, 2, 0, 0};
            CHECK(hdp_ask(a.m, &bow, &aa) == HDP_OK && hdp_ask(b.m, &bow, &ab) == HDP_OK);
            CHECK_MSG(ra[0] == rb[0] && ra[1] == rb[1] && sa[0] == sb[0] && sa[1] == sb[1], "%s: answers differ",
                      hdp_method_names[methods[k]]);
        }
        fixture_free(&a);
        fixture_free(&b);
    }
}

/* A category learns the same whichever slot it holds, so the robot that
 * taught it and the robots that import it hold what one robot taught every
 * category would (fleet_accuracy against single_accuracy): bowl taught alone,
 * and the same views of bowl taught after a mug, are the same category and
 * score a view the same. */
static void a_category_learns_the_same_in_any_slot(void)
{
    const hdp_method methods[] = {HDP_METHOD_LOCAL_HDP, HDP_METHOD_LOCAL_LDA};
    for (size_t k = 0; k < sizeof methods / sizeof methods[0]; k++) {
        const hdp_config cfg = small_method_config(methods[k]);
        fixture a, b;
        CHECK(fixture_init(&a, &cfg) == 0 && fixture_init(&b, &cfg) == 0);
        world_init(7);
        CHECK(teach_n(b.m, "mug", 0, 4) == HDP_OK);
        world_init(5); /* the same shapes and views again */
        CHECK(teach_n(a.m, "bowl", 1, 6) == HDP_OK);
        world_init(5);
        CHECK(teach_n(b.m, "bowl", 1, 6) == HDP_OK);
        CHECK_MSG(same_category(a.m, 0, b.m, 1), "%s: bowl in slot 0 and slot 1 differ", hdp_method_names[methods[k]]);
        for (int t = 0; t < 4; t++) {
            synth_draw_view(&world, &shapes[1], 180, 60, &view);
            const hdp_bow bow = synth_bow(&view);
            uint32_t ra[1], rb[2];
            hdp_real sa[1], sb[2];
            hdp_answer aa = {ra, sa, 1, 0, 0}, ab = {rb, sb, 2, 0, 0};
            CHECK(hdp_ask(a.m, &bow, &aa) == HDP_OK && hdp_ask(b.m, &bow, &ab) == HDP_OK);
            CHECK_MSG(sa[0] == sb[rb[0] == 1 ? 0 : 1], "%s: bowl's scores differ", hdp_method_names[methods[k]]);
        }
        fixture_free(&a);
        fixture_free(&b);
    }
}

static void write_u32_le(unsigned char *p, uint32_t x)
{
    for (int i = 0; i < 4; i++)
        p[i] = (unsigned char)(x >> (8 * i));
}

/* A refused import changes nothing: the snapshot's bytes are the same. */
static hdp_status import_changes_nothing(hdp_model *m, const unsigned char *p, size_t n, bool *unchanged)
{
    bytes before = snapshot(m);
    const hdp_status st = hdp_category_import(m, p, n, NULL);
    bytes after = snapshot(m);
    *unchanged = same(before, after);
    free(before.p);
    free(after.p);
    return st;
}

static void bad_blobs_are_refused_with_a_reason(void)
{
    const hdp_config cfg = small_config();
    hdp_config other_v = cfg, other_k = cfg, small_ring = cfg, narrow = cfg, lda = cfg, full = cfg, shared = cfg;
    other_v.vocab_size = other_v.max_view_words = 50;
    other_k.max_topics = 25;
    small_ring.max_stored_views = 4;
    narrow.max_view_words = 10;
    lda.method = HDP_METHOD_LOCAL_LDA;
    full.max_categories = 1;
    shared.method = HDP_METHOD_SHARED_HDP;
    fixture src, dst, fd, fv, fk, fr, fn, fl, ff, fs;
    CHECK(fixture_init(&src, &cfg) == 0 && fixture_init(&dst, &cfg) == 0 && fixture_init(&fd, &cfg) == 0 &&
          fixture_init(&fv, &other_v) == 0 &&
          fixture_init(&fk, &other_k) == 0 && fixture_init(&fr, &small_ring) == 0 && fixture_init(&fn, &narrow) == 0 &&
          fixture_init(&fl, &lda) == 0 && fixture_init(&ff, &full) == 0 && fixture_init(&fs, &shared) == 0);
    world_init(5);
    CHECK(hdp_set_dictionary(src.m, 77) == HDP_OK && hdp_set_dictionary(fd.m, 78) == HDP_OK);
    CHECK(teach_n(src.m, "mug", 0, 6) == HDP_OK && teach_n(dst.m, "bowl", 1, 2) == HDP_OK);
    CHECK(teach_n(ff.m, "bowl", 1, 1) == HDP_OK && teach_n(fs.m, "bowl", 1, 1) == HDP_OK);
    bytes blob = blob_of(src.m, "mug");
    unsigned char *bad = malloc(blob.n);
    CHECK(blob.n > 0 && bad);
    const unsigned char *label = NULL;
    for (size_t i = 0; i + 4 < blob.n && !label; i++)
        label = memcmp(blob.p + i, "mug\0", 4) == 0 ? blob.p + i : NULL;
    CHECK(label);
    const size_t ring_count_at = (size_t)(label - blob.p) + HDP_LABEL_MAX + 12;
    struct {
        const char *what;
        hdp_model *m;
        size_t len;
        int mutation;
        hdp_status want;
    } cases[] = {
        {"truncated", dst.m, blob.n - 9, 0, HDP_ERR_SNAP_TRUNCATED},
        {"shorter than a header", dst.m, 7, 0, HDP_ERR_SNAP_TRUNCATED},
        {"bad magic", dst.m, blob.n, 1, HDP_ERR_SNAP_MAGIC},
        {"another version", dst.m, blob.n, 2, HDP_ERR_SNAP_VERSION},
        {"flipped byte", dst.m, blob.n, 3, HDP_ERR_SNAP_CHECKSUM},
        {"inconsistent, valid checksum", dst.m, blob.n, 4, HDP_ERR_SNAP_CORRUPT},
        {"a snapshot, not a blob", dst.m, blob.n, 5, HDP_ERR_SNAP_MAGIC},
        {"another V", fv.m, blob.n, 0, HDP_ERR_SNAP_VOCAB},
        {"another K", fk.m, blob.n, 0, HDP_ERR_SNAP_TOPICS},
        {"another method", fl.m, blob.n, 0, HDP_ERR_SNAP_CONFIG},
        {"more stored views than the ring", fr.m, blob.n, 0, HDP_ERR_SNAP_FIT},
        {"wider views than the model's", fn.m, blob.n, 0, HDP_ERR_SNAP_FIT},
        {"a full table", ff.m, blob.n, 0, HDP_ERR_TABLE_FULL},
        {"a shared-topic model", fs.m, blob.n, 0, HDP_ERR_NOT_PORTABLE},
        {"another dictionary", fd.m, blob.n, 0, HDP_ERR_SNAP_DICTIONARY},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        memcpy(bad, blob.p, blob.n);
        if (cases[k].mutation == 1)
            bad[0] = 'X';
        if (cases[k].mutation == 2)
            bad[4] = 99;
        if (cases[k].mutation == 3)
            bad[blob.n / 2] ^= 0x10;
        if (cases[k].mutation == 4) {
            write_u32_le(bad + ring_count_at, 0);
            write_u32_le(bad + blob.n - 4, hdpi_crc32(bad, blob.n - 4));
        }
        if (cases[k].mutation == 5)
            memcpy(bad, "HDPS", 4);
        bool unchanged = false;
        const hdp_status got = import_changes_nothing(cases[k].m, bad, cases[k].len, &unchanged);
        CHECK_MSG(got == cases[k].want && unchanged, "%s: \"%s\", want \"%s\"%s", cases[k].what, hdp_status_str(got),
                  hdp_status_str(cases[k].want), unchanged ? "" : ", and the model changed");
    }
    /* a model of dictionary 0 takes a blob of any; a model of another with
     * categories keeps its own */
    CHECK(hdp_set_dictionary(src.m, 1) == HDP_ERR_SNAP_DICTIONARY && hdp_dictionary(src.m) == 77);
    CHECK(hdp_dictionary(dst.m) == 0 && hdp_category_import(dst.m, blob.p, blob.n, NULL) == HDP_OK);
    CHECK(hdp_category_export(fs.m, "bowl", NULL, 0, &blob.n) == HDP_ERR_NOT_PORTABLE);
    free(bad);
    free(blob.p);
    fixture *all[] = {&src, &dst, &fd, &fv, &fk, &fr, &fn, &fl, &ff, &fs};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        fixture_free(all[i]);
}

/* The merge rule: the category taught anew from its initial topics with
 * its own stored views and the blob's new ones, interleaved oldest first,
 * exactly as teaching them into a new category would. */
static void merge_rebuilds_from_both_rings_interleaved(void)
{
    const hdp_config cfg = small_config();
    fixture a, b, want;
    CHECK(fixture_init(&a, &cfg) == 0 && fixture_init(&b, &cfg) == 0 && fixture_init(&want, &cfg) == 0);
    world_init(7);
    CHECK(teach_n(a.m, "mug", 0, 3) == HDP_OK && teach_n(a.m, "bowl", 1, 2) == HDP_OK);
    CHECK(teach_n(b.m, "mug", 2, 4) == HDP_OK); /* another instance of mug */
    bytes sa = snapshot(a.m);
    for (uint32_t j = 0; j < 4; j++) { /* a's 1, b's 1, a's 2, b's 2, a's 3, b's 3, b's 4 */
        hdp_bow v;
        if (j < 3)
            CHECK(hdp_category_view(a.m, 0, j, &v) == HDP_OK && hdp_teach(want.m, "mug", &v) == HDP_OK);
        CHECK(hdp_category_view(b.m, 0, j, &v) == HDP_OK && hdp_teach(want.m, "mug", &v) == HDP_OK);
    }
    bytes blob = blob_of(b.m, "mug");
    hdp_import_report rep;
    CHECK(hdp_category_import(a.m, blob.p, blob.n, &rep) == HDP_OK);
    CHECK(rep.action == HDP_IMPORT_MERGED && rep.index == 0 && rep.views_added == 4);
    CHECK_MSG(same_category(a.m, 0, want.m, 0), "the merged category is not both rings taught interleaved");
    fixture before_merge; /* bowl is as it was */
    CHECK(fixture_init(&before_merge, &cfg) == 0 && hdp_decode(before_merge.m, sa.p, sa.n) == HDP_OK);
    CHECK(same_category(a.m, 1, before_merge.m, 1));
    fixture_free(&before_merge);
    hdp_provenance p;
    CHECK(hdp_category_provenance(a.m, 0, &p) == HDP_OK && p.views_imported == 4 && p.imports == 1);
    /* a's own category comes back (an echo): every view is stored, nothing changes */
    bytes echo = blob_of(a.m, "mug"), before = snapshot(a.m);
    CHECK(hdp_category_import(a.m, echo.p, echo.n, &rep) == HDP_OK && rep.action == HDP_IMPORT_UNCHANGED);
    bytes after = snapshot(a.m);
    CHECK(same(before, after));
    free(after.p);
    free(before.p);
    free(echo.p);
    free(blob.p);
    free(sa.p);
    fixture_free(&a);
    fixture_free(&b);
    fixture_free(&want);
}

/* A category taught beyond its ring, without replays, merged: its |c|
 * counts every view and its snapshot still decodes. */
static void a_merge_beyond_the_ring_keeps_a_decodable_snapshot(void)
{
    hdp_config cfg = small_config();
    cfg.replay_views = 0;
    fixture a, b, c;
    CHECK(fixture_init(&a, &cfg) == 0 && fixture_init(&b, &cfg) == 0 && fixture_init(&c, &cfg) == 0);
    world_init(23);
    CHECK(teach_n(a.m, "mug", 0, 20) == HDP_OK && teach_n(b.m, "mug", 2, 3) == HDP_OK);
    bytes blob = blob_of(b.m, "mug");
    CHECK(hdp_category_import(a.m, blob.p, blob.n, NULL) == HDP_OK);
    hdp_category_info info;
    CHECK(hdp_category(a.m, 0, &info) == HDP_OK && info.views_taught == 23 && info.updates >= 23);
    bytes s = snapshot(a.m);
    CHECK(hdp_decode(c.m, s.p, s.n) == HDP_OK && same_category(a.m, 0, c.m, 0));
    free(s.p);
    free(blob.p);
    fixture_free(&a);
    fixture_free(&b);
    fixture_free(&c);
}

static void the_same_blob_twice_changes_nothing_the_second_time(void)
{
    hdp_config cfg = small_config();
    cfg.max_stored_views = 3; /* b's views are evicted by later teaches: the id decides */
    fixture a, b;
    CHECK(fixture_init(&a, &cfg) == 0 && fixture_init(&b, &cfg) == 0);
    world_init(9);
    CHECK(teach_n(a.m, "mug", 0, 2) == HDP_OK && teach_n(b.m, "mug", 2, 2) == HDP_OK);
    bytes blob = blob_of(b.m, "mug");
    hdp_import_report rep;
    CHECK(hdp_category_import(a.m, blob.p, blob.n, &rep) == HDP_OK && rep.action == HDP_IMPORT_MERGED);
    CHECK(teach_n(a.m, "mug", 0, 3) == HDP_OK);
    bytes before = snapshot(a.m);
    CHECK(hdp_category_import(a.m, blob.p, blob.n, &rep) == HDP_OK && rep.action == HDP_IMPORT_UNCHANGED);
    bytes after = snapshot(a.m);
    CHECK(same(before, after));
    /* a new label, imported twice */
    fixture c;
    CHECK(fixture_init(&c, &cfg) == 0);
    CHECK(hdp_category_import(c.m, blob.p, blob.n, &rep) == HDP_OK && rep.action == HDP_IMPORT_ADDED);
    bytes c1 = snapshot(c.m);
    CHECK(hdp_category_import(c.m, blob.p, blob.n, &rep) == HDP_OK && rep.action == HDP_IMPORT_UNCHANGED);
    bytes c2 = snapshot(c.m);
    CHECK(same(c1, c2) && hdp_num_categories(c.m) == 1);
    free(c1.p);
    free(c2.p);
    free(after.p);
    free(before.p);
    free(blob.p);
    fixture_free(&a);
    fixture_free(&b);
    fixture_free(&c);
}

/* ---- a person's operations ---- */
static bool model_is(const hdp_model *m, bytes want)
{
    bytes now = snapshot(m);
    const bool ok = same(now, want);
    free(now.p);
    return ok;
}

static void forget_undo_rename_and_their_refusals(void)
{
    const hdp_config cfg = small_config();
    fixture a;
    CHECK(fixture_init(&a, &cfg) == 0);
    world_init(11);
    CHECK(teach_n(a.m, "mug", 0, 3) == HDP_OK && teach_n(a.m, "bowl", 1, 3) == HDP_OK);
    bytes two = snapshot(a.m);
    /* bad input changes nothing */
    CHECK(hdp_category_forget(a.m, "cup") == HDP_ERR_UNKNOWN_LABEL);
    CHECK(hdp_category_forget(a.m, "") == HDP_ERR_LABEL_EMPTY);
    CHECK(hdp_category_undo(a.m, "cup") == HDP_ERR_UNKNOWN_LABEL);
    CHECK(hdp_category_undo(a.m, "mug") == HDP_ERR_NO_UNDO); /* the last teach was bowl's */
    CHECK(hdp_category_rename(a.m, "cup", "jar") == HDP_ERR_UNKNOWN_LABEL);
    CHECK(hdp_category_rename(a.m, "mug", "bowl") == HDP_ERR_LABEL_TAKEN);
    CHECK(hdp_category_rename(a.m, "mug", "") == HDP_ERR_LABEL_EMPTY);
    CHECK(hdp_category_rename(a.m, "mug", "a label of thirty-two bytes, or more") == HDP_ERR_LABEL_TOO_LONG);
    CHECK(model_is(a.m, two));
    /* undo a teach: the category as before it, once */
    CHECK(teach_n(a.m, "mug", 2, 1) == HDP_OK);
    CHECK(hdp_category_undo(a.m, "mug") == HDP_OK && model_is(a.m, two));
    CHECK(hdp_category_undo(a.m, "mug") == HDP_ERR_NO_UNDO);
    /* undo a correct, after a rename */
    synth_draw_view(&world, &shapes[1], 200, 60, &view);
    const hdp_bow bow = synth_bow(&view);
    CHECK(hdp_correct(a.m, "bowl", &bow) == HDP_OK);
    CHECK(hdp_category_rename(a.m, "bowl", "dish") == HDP_OK);
    uint32_t index = 9;
    CHECK(hdp_find(a.m, "bowl", &index) == HDP_ERR_UNKNOWN_LABEL && hdp_find(a.m, "dish", &index) == HDP_OK);
    CHECK(index == 1);
    CHECK(hdp_category_undo(a.m, "dish") == HDP_OK && hdp_category_rename(a.m, "dish", "bowl") == HDP_OK);
    CHECK(model_is(a.m, two));
    /* undo of the teach that created a category removes it */
    CHECK(teach_n(a.m, "cup", 3, 1) == HDP_OK && hdp_num_categories(a.m) == 3);
    CHECK(hdp_category_undo(a.m, "cup") == HDP_OK && model_is(a.m, two));
    /* forget: the later categories move down; a forgotten label can be taught anew */
    CHECK(hdp_category_forget(a.m, "mug") == HDP_OK && hdp_num_categories(a.m) == 1);
    CHECK(hdp_find(a.m, "bowl", &index) == HDP_OK && index == 0);
    CHECK(hdp_find(a.m, "mug", &index) == HDP_ERR_UNKNOWN_LABEL);
    CHECK(teach_n(a.m, "mug", 0, 1) == HDP_OK && hdp_num_categories(a.m) == 2);
    /* a merge into the undo record's category spends it */
    fixture b;
    CHECK(fixture_init(&b, &cfg) == 0 && teach_n(b.m, "mug", 2, 2) == HDP_OK);
    bytes blob = blob_of(b.m, "mug");
    CHECK(hdp_category_import(a.m, blob.p, blob.n, NULL) == HDP_OK);
    CHECK(hdp_category_undo(a.m, "mug") == HDP_ERR_NO_UNDO);
    free(blob.p);
    free(two.p);
    fixture_free(&a);
    fixture_free(&b);
}

static void provenance_records_origin_and_clock(void)
{
    const hdp_config cfg = small_config();
    fixture a;
    CHECK(fixture_init(&a, &cfg) == 0);
    world_init(13);
    char long_origin[HDP_ORIGIN_MAX + 1];
    memset(long_origin, 'x', HDP_ORIGIN_MAX);
    long_origin[HDP_ORIGIN_MAX] = '\0';
    CHECK(hdp_set_origin(a.m, long_origin) == HDP_ERR_LABEL_TOO_LONG);
    CHECK(hdp_set_origin(a.m, "cell-1/ur5e") == HDP_OK && hdp_set_clock(a.m, 100) == HDP_OK);
    CHECK(teach_n(a.m, "mug", 0, 2) == HDP_OK);
    CHECK(hdp_set_origin(a.m, "someone-else") == HDP_OK && hdp_set_clock(a.m, 250) == HDP_OK);
    CHECK(teach_n(a.m, "mug", 0, 1) == HDP_OK);
    hdp_provenance p;
    CHECK(hdp_category_provenance(a.m, 0, &p) == HDP_OK);
    CHECK(strcmp(p.origin, "cell-1/ur5e") == 0 && p.created_ms == 100 && p.changed_ms == 250);
    CHECK(p.imports == 0 && p.views_imported == 0 && p.n_merged == 0);
    CHECK(hdp_category_provenance(a.m, 1, &p) == HDP_ERR_CATEGORY_INDEX);
    /* a snapshot keeps it */
    fixture b;
    bytes s = snapshot(a.m);
    CHECK(fixture_init(&b, &cfg) == 0 && hdp_decode(b.m, s.p, s.n) == HDP_OK);
    CHECK(hdp_category_provenance(b.m, 0, &p) == HDP_OK && strcmp(p.origin, "cell-1/ur5e") == 0 && p.changed_ms == 250);
    free(s.p);
    fixture_free(&a);
    fixture_free(&b);
}

/* ---- upgrades ---- */
static void snapshots_load_into_a_bigger_ring_and_table(void)
{
    const hdp_config cfg = small_config();
    hdp_config big = cfg, tight = cfg;
    big.max_stored_views = 20;
    big.max_categories = 12;
    big.max_view_words = 60;
    tight.max_stored_views = 4;
    fixture a, b, t, again;
    CHECK(fixture_init(&a, &cfg) == 0 && fixture_init(&b, &big) == 0 && fixture_init(&t, &tight) == 0);
    world_init(15);
    CHECK(teach_n(a.m, "mug", 0, 11) == HDP_OK && teach_n(a.m, "bowl", 1, 3) == HDP_OK); /* mug's ring wrapped */
    bytes s = snapshot(a.m);
    CHECK(hdp_decode(b.m, s.p, s.n) == HDP_OK && hdp_num_categories(b.m) == 2);
    CHECK(same_category(a.m, 0, b.m, 0) && same_category(a.m, 1, b.m, 1));
    uint32_t differs = 0;
    hdp_config taught;
    CHECK(hdp_model_taught(b.m, &taught, &differs) == HDP_OK && taught.max_stored_views == 8);
    CHECK(differs == ((1u << 0) | (1u << 3))); /* max_categories, max_stored_views */
    CHECK(strcmp(hdp_setting_names[0], "max_categories") == 0 && strcmp(hdp_setting_names[3], "max_stored_views") == 0);
    /* so does a blob, into a model of the bigger layout */
    fixture fresh;
    bytes blob = blob_of(a.m, "mug");
    CHECK(fixture_init(&fresh, &big) == 0 && hdp_category_import(fresh.m, blob.p, blob.n, NULL) == HDP_OK);
    CHECK(same_category(a.m, 0, fresh.m, 0));
    free(blob.p);
    fixture_free(&fresh);
    /* it goes on learning in the bigger ring: 9 views of mug stored after one more */
    CHECK(teach_n(b.m, "mug", 0, 1) == HDP_OK);
    hdp_category_info info;
    CHECK(hdp_category(b.m, 0, &info) == HDP_OK && info.views_stored == 9 && info.views_taught == 12);
    /* a smaller ring takes what fits, refuses what does not, unchanged */
    bytes t0 = snapshot(t.m);
    CHECK(hdp_decode(t.m, s.p, s.n) == HDP_ERR_SNAP_FIT && model_is(t.m, t0));
    CHECK(hdp_category_forget(a.m, "mug") == HDP_OK);
    bytes s2 = snapshot(a.m);
    CHECK(hdp_decode(t.m, s2.p, s2.n) == HDP_OK && same_category(a.m, 0, t.m, 0));
    /* and back: a snapshot of the bigger model loads into the first layout */
    bytes sb = snapshot(b.m);
    CHECK(fixture_init(&again, &cfg) == 0);
    CHECK(hdp_decode(again.m, sb.p, sb.n) == HDP_ERR_SNAP_FIT); /* mug's 9 views > 8 */
    free(sb.p);
    free(s2.p);
    free(t0.p);
    free(s.p);
    fixture_free(&a);
    fixture_free(&b);
    fixture_free(&t);
    fixture_free(&again);
}

static void snapshots_taught_under_other_settings_load_and_say_so(void)
{
    hdp_config old = small_config(), now = small_config(), other_k = small_config();
    old.tau0 = 1.0;
    old.kappa = 0.6;
    old.max_view_topics = 8;
    other_k.max_topics = 24;
    fixture a, b, k;
    CHECK(fixture_init(&a, &old) == 0 && fixture_init(&b, &now) == 0 && fixture_init(&k, &other_k) == 0);
    world_init(17);
    CHECK(teach_n(a.m, "mug", 0, 3) == HDP_OK);
    bytes s = snapshot(a.m);
    CHECK(hdp_decode(b.m, s.p, s.n) == HDP_OK && same_category(a.m, 0, b.m, 0));
    hdp_config taught;
    uint32_t differs = 0;
    CHECK(hdp_model_taught(b.m, &taught, &differs) == HDP_OK);
    CHECK(taught.tau0 == 1.0 && taught.kappa == 0.6 && taught.max_view_topics == 8);
    uint32_t want = 0;
    for (uint32_t i = 0; hdp_setting_names[i]; i++)
        if (!strcmp(hdp_setting_names[i], "tau0") || !strcmp(hdp_setting_names[i], "kappa") ||
            !strcmp(hdp_setting_names[i], "max_view_topics"))
            want |= 1u << i;
    CHECK_MSG(differs == want, "differs %#x, want %#x", differs, want);
    CHECK(hdp_model_config(b.m)->tau0 == now.tau0); /* it learns on under its own */
    /* a model never decoded over was taught with its own */
    CHECK(hdp_model_taught(a.m, &taught, &differs) == HDP_OK && differs == 0);
    bytes k0 = snapshot(k.m);
    CHECK(hdp_decode(k.m, s.p, s.n) == HDP_ERR_SNAP_TOPICS && model_is(k.m, k0));
    /* a blob too says which settings differ */
    bytes blob = blob_of(a.m, "mug");
    fixture c;
    hdp_import_report rep;
    CHECK(fixture_init(&c, &now) == 0 && hdp_category_import(c.m, blob.p, blob.n, &rep) == HDP_OK);
    CHECK(rep.taught_differs == want);
    free(blob.p);
    free(k0.p);
    free(s.p);
    fixture_free(&a);
    fixture_free(&b);
    fixture_free(&c);
    fixture_free(&k);
}

int main(void)
{
    RUN(export_import_round_trip);
    RUN(every_portable_method_round_trips);
    RUN(a_category_learns_the_same_in_any_slot);
    RUN(bad_blobs_are_refused_with_a_reason);
    RUN(merge_rebuilds_from_both_rings_interleaved);
    RUN(a_merge_beyond_the_ring_keeps_a_decodable_snapshot);
    RUN(the_same_blob_twice_changes_nothing_the_second_time);
    RUN(forget_undo_rename_and_their_refusals);
    RUN(provenance_records_origin_and_clock);
    RUN(snapshots_load_into_a_bigger_ring_and_table);
    RUN(snapshots_taught_under_other_settings_load_and_say_so);
    synth_world_free(&world);
    CHECK_EXIT();
}
