/* The recognizer: a libhdp model behind request messages, made durable by a
 * store (store.h). Transport-free: it takes the raw bytes of a message and
 * fills the one result to send; rec_lcm.h binds it to LCM channels.
 *
 * Bounded decoding: request types are fixed-size (no strings, no
 * variable-length arrays), so a message must be exactly the type's encoded
 * size; its LCM fingerprint is checked first, and the generated decoder,
 * which then never allocates, fills a buffer held by the server. */
#ifndef REC_SERVER_H
#define REC_SERVER_H

#include <stddef.h>
#include <stdint.h>

#include "change.h"
#include "config.h"
#include "hdpmsg_model_status_t.h"
#include "hdpmsg_request_bow_t.h"
#include "hdpmsg_request_cloud_t.h"
#include "hdpmsg_result_t.h"
#include "status.h"
#include "store.h"

struct hdp_dict;

/* Who sent a request, as the transport verified it (robot/auth.h). */
typedef struct rec_sender {
    uint32_t principal; /* 0: unsigned (open asks) or an in-process caller */
    uint64_t counter;   /* its authenticated counter, journaled with a change */
    int may_teach;      /* the access list lets it teach and correct */
    const char *name;   /* for refusals */
} rec_sender;

/* Counts of what other recognizers of the fleet sent (fleet.h). */
typedef struct rec_fleet_counts {
    uint64_t taken;   /* states that changed this robot (imports, tombstones) */
    uint64_t stale;   /* at or below the version held: nothing changed */
    uint64_t refused; /* malformed, another fleet, or refused by the core (see the log) */
    uint64_t merged;  /* of taken: merged into a label this robot made last */
} rec_fleet_counts;

struct _hdpmsg_fleet_entry_t;

typedef struct rec_server {
    rec_config cfg;
    void *arena;
    hdp_model *model;
    rec_dedup dedup;
    rec_dedup_entry *dedup_storage;
    rec_state state;
    rec_store store;
    struct hdp_dict *dict;   /* NULL: clouds are refused */
    int store_broken;        /* a journal write failed and the reload did too: changes refused */
    uint32_t since_snapshot; /* changes since the last snapshot */
    int64_t requests;        /* answered since start */
    int64_t rejected;        /* of which not OK */
    int64_t forbidden;       /* of which teaches or corrects from a sender that may not */
    char last_refusal[200];  /* "client C request R: reason" of the last not OK */
    size_t bow_fixed_bytes;  /* encoded size of a request_bow_t less its view's arrays */
    size_t cloud_bytes;      /* encoded size of the fixed-size request types */
    size_t status_req_bytes;
    rec_log_fn log;
    void *log_user;
    /* scratch, sized at open so that serving never allocates (clouds aside) */
    rec_change change;
    uint32_t *ranked;        /* [max_categories] */
    hdp_real *scores;        /* [max_categories] */
    hdpmsg_request_bow_t bow_msg; /* its view's arrays point at bow_ids, bow_counts */
    int32_t bow_ids[REC_MAX_WORDS];
    double bow_counts[REC_MAX_WORDS];
    hdpmsg_request_cloud_t cloud_msg;
    hdpmsg_category_status_t *cat_status; /* [max_categories] */
    uint8_t *model_buf;      /* status: the encoded model, for its CRC */
    size_t model_cap;
    /* the fleet (fleet.h); fleet NULL when the configuration names none */
    rec_fleet *fleet;
    uint32_t fleet_self;     /* this recognizer's principal id */
    uint8_t *blob_buf;       /* one category blob (hdp_category_export_bytes_max) */
    size_t blob_cap;
    uint32_t share_cursor;   /* rec_fleet_next's place in the table */
    rec_fleet_counts fleet_counts;
    struct _hdpmsg_fleet_entry_t *list_entries; /* [list_cap]: a list's answer */
    uint32_t list_cap;
    size_t fleet_req_bytes;  /* encoded size of hdpmsg_fleet_request_t */
} rec_server;

/* Sets up the model, loads the dictionary (when configured) and restores the
 * model directory. log receives start-up events (journal cuts, fall-backs). */
rec_status rec_server_open(rec_server *s, const rec_config *cfg, rec_log_fn log, void *log_user,
                           rec_why *why);
void rec_server_close(rec_server *s);

/* One message from HDP_REQUEST_BOW / HDP_REQUEST_CLOUD, sent by from; *out
 * is the result to publish (always exactly one). A teach or correct from a
 * sender that may not teach is refused and changes nothing. recv_ns is the
 * receipt time on CLOCK_MONOTONIC (rec_now_ns), from which elapsed_us is
 * measured. */
void rec_server_handle_bow(rec_server *s, const void *data, size_t bytes, const rec_sender *from,
                           int64_t recv_ns, hdpmsg_result_t *out);
void rec_server_handle_cloud(rec_server *s, const void *data, size_t bytes,
                             const rec_sender *from, int64_t recv_ns, hdpmsg_result_t *out);

/* One message from HDP_STATUS_REQUEST; 0 and *out filled (its categories
 * point into the server), or -1 when the message is not a status request. */
int rec_server_status(rec_server *s, const void *data, size_t bytes, hdpmsg_model_status_t *out);

/* After a failed journal write: rebuilds the model from the disk (a change
 * the journal lacks is gone); on failure changes are refused from then on. */
void rec_server_reload(rec_server *s);

/* Writes a snapshot now (SIGTERM). */
rec_status rec_server_snapshot(rec_server *s, rec_why *why);

int64_t rec_now_ns(void);    /* CLOCK_MONOTONIC, nanoseconds */
int64_t rec_utime_now(void); /* CLOCK_REALTIME, microseconds since the Unix epoch */

#endif
