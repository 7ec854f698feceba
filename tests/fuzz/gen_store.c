/* Seeds for fuzz_journal and fuzz_rec_snapshot: a real model directory
 * written by the recognizer's store (rec_store_open, _append, _snapshot),
 * whose snapshot and journal files become the seeds, each with its mode byte
 * (see the targets). Usage: gen_store JOURNAL_DIR SNAPSHOT_DIR */
#include <dirent.h>
#include <stdio.h>
#include <string.h>

#include "fuzz_file.h"
#include "fuzz_rec.h"
#include "store.h"

static void teach(rec_store *s, fuzz_rec_model *r, rec_state *st, uint32_t k)
{
    static const char *labels[] = {"mug", "cup", "bowl"};
    rec_change c;
    memset(&c, 0, sizeof c);
    hdp_bow v;
    fuzz_view(k, 3 + k, c.ids, c.counts, &v);
    c.n = v.n;
    c.seq = st->seq + 1;
    c.client_id = 1;
    c.request_id = 100 + k;
    c.op = k == 4 ? REC_OP_CORRECT : REC_OP_TEACH;
    snprintf(c.label, sizeof c.label, "%s", labels[k % 3]);
    rec_why why;
    if (rec_change_apply(r->m, &r->dedup, &c) != HDP_OK || rec_store_append(s, &c, &why) != REC_OK)
        exit(1);
    st->seq = c.seq;
}

/* Copies dir/name to out/name with mode byte `mode` in front, and to
 * out/name-reseal with the reseal bit (bit 0) set too. */
static void copy_seed(const char *dir, const char *name, const char *out, uint8_t mode)
{
    char path[600];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    static uint8_t buf[1u << 22];
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(buf + 1, 1, sizeof buf - 1, f) : 0;
    if (f)
        fclose(f);
    buf[0] = mode;
    seed_write(out, name, buf, n + 1);
    snprintf(path, sizeof path, "%s-reseal", name);
    buf[0] = (uint8_t)(mode | 1u);
    seed_write(out, path, buf, n + 1);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: gen_store JOURNAL_DIR SNAPSHOT_DIR\n");
        return 2;
    }
    char dir[300];
    snprintf(dir, sizeof dir, "%s/store", fuzz_dir());
    static fuzz_rec_model r;
    fuzz_rec_reset(&r);
    rec_state st = {r.m, &r.dedup, 0};
    static rec_store s;
    rec_why why;
    if (rec_store_open(&s, dir, &st, NULL, NULL, &why) != REC_OK)
        return 1;
    for (uint32_t k = 0; k < 3; k++)
        teach(&s, &r, &st, k);
    if (rec_store_snapshot(&s, &st, &why) != REC_OK)
        return 1;
    for (uint32_t k = 3; k < 5; k++)
        teach(&s, &r, &st, k);
    rec_store_close(&s);
    DIR *d = opendir(dir);
    for (struct dirent *e; d && (e = readdir(d));) {
        unsigned long long seq = 0;
        if (sscanf(e->d_name, "journal-%llx.hdpj", &seq) == 1)
            copy_seed(dir, e->d_name, argv[1], (uint8_t)((seq + 1) << 1));
        else if (strstr(e->d_name, ".hdps"))
            copy_seed(dir, e->d_name, argv[2], 0);
    }
    if (d)
        closedir(d);
    return 0;
}
