/* Status codes of the recognizer library (the core's are hdp_status). A
 * function that fails also fills a caller's reason buffer with the detail a
 * log line needs (file, byte offset, errno text). */
#ifndef REC_STATUS_H
#define REC_STATUS_H

#include <stddef.h>

typedef enum rec_status {
    REC_OK = 0,
    REC_ERR_IO,        /* a file operation failed */
    REC_ERR_CORRUPT,   /* a snapshot or journal failed its checks */
    REC_ERR_CONFIG,    /* a configuration value is missing or out of range */
    REC_ERR_NO_MEMORY, /* an allocation at start-up failed */
    REC_ERR_CORE,      /* libhdp refused (the reason names its hdp_status) */
    REC_ERR_LCM,       /* LCM could not be set up */
    REC_ERR_FEATURES,  /* the feature pipeline or its dictionary failed */
    REC_STATUS_COUNT
} rec_status;

const char *rec_status_str(rec_status st);

/* Where a function writes why it failed. */
typedef struct rec_why {
    char text[256];
} rec_why;

/* printf into why (when non-NULL) and return st: `return rec_fail(why, REC_ERR_IO, "...", ...)`. */
rec_status rec_fail(rec_why *why, rec_status st, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Where library code reports events for a process's log (start-up cuts,
 * fall-backs, disk errors); it never prints itself. */
typedef void (*rec_log_fn)(void *user, const char *msg);

/* Formats a message and hands it to log (nothing when log is NULL). */
void rec_say(rec_log_fn log, void *user, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

#endif
