/* The teacher of the power-cut test (tests/field/power_cuts.py), run inside the
 * test guest against a recognizer there:
 *
 *   power_teacher URL CLIENT FROM TO
 *
 * teaches requests FROM..TO of client CLIENT, one at a time, each retried
 * (same client and request id) until the recognizer answers. Request r has
 * the label "L<r mod 8>" and a bag of words made from r alone, so a later
 * run can send exactly the same request again. After each answer it prints
 * "ack R SEQ DUP" (SEQ: the change's journal sequence; DUP 1 when the
 * recognizer had it already) or "refused R REASON". A line is printed only
 * after the recognizer's answer: an acknowledged teach is one whose line was
 * seen. Exit status 0, or 3 when the recognizer stopped answering. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>

#include "client.h"

#define WORDS 6u
#define VOCAB 90u
#define LABELS 8

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: power_teacher URL CLIENT FROM TO\n");
        return 2;
    }
    tc_client c;
    if (tc_open(&c, argv[1], strtoll(argv[2], NULL, 0), NULL, NULL) != 0) {
        fprintf(stderr, "power_teacher: %s\n", c.why);
        return 3;
    }
    c.timeout_ms = 2000;
    c.tries = 1000000; /* a recognizer restarting or busy with a snapshot: keep trying */
    int64_t from = strtoll(argv[3], NULL, 0), to = strtoll(argv[4], NULL, 0);
    for (int64_t r = from; r <= to; r++) {
        uint32_t ids[WORDS];
        hdp_real counts[WORDS];
        for (uint32_t k = 0; k < WORDS; k++) {
            ids[k] = (uint32_t)((uint64_t)r * 7u + k * 15u) % VOCAB; /* distinct: 15 k < 90 */
            counts[k] = (hdp_real)(1 + (r + k) % 4);
        }
        hdp_bow view = {ids, counts, WORDS};
        char label[16];
        snprintf(label, sizeof label, "L%d", (int)(r % LABELS));
        hdpmsg_result_t res;
        if (tc_call_bow(&c, 1, label, &view, r, &res) != 0) {
            fprintf(stderr, "power_teacher: no answer to request %" PRId64 "\n", r);
            tc_close(&c);
            return 3;
        }
        if (res.status == HDPMSG_RESULT_T_STATUS_OK)
            printf("ack %" PRId64 " %" PRId64 " %d\n", r, res.journal_seq, res.duplicate ? 1 : 0);
        else
            printf("refused %" PRId64 " %s\n", r, (const char *)res.reason);
        fflush(stdout);
    }
    tc_close(&c);
    return 0;
}
