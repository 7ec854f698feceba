#include "status.h"

#include <stdarg.h>
#include <stdio.h>

const char *rec_status_str(rec_status st)
{
    static const char *const names[REC_STATUS_COUNT] = {
        [REC_OK] = "ok",
        [REC_ERR_IO] = "file operation failed",
        [REC_ERR_CORRUPT] = "corrupt data",
        [REC_ERR_CONFIG] = "bad configuration",
        [REC_ERR_NO_MEMORY] = "out of memory",
        [REC_ERR_CORE] = "libhdp refused",
        [REC_ERR_LCM] = "LCM failed",
        [REC_ERR_FEATURES] = "feature pipeline failed",
    };
    return (unsigned)st < REC_STATUS_COUNT ? names[st] : "unknown status";
}

rec_status rec_fail(rec_why *why, rec_status st, const char *fmt, ...)
{
    if (why) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(why->text, sizeof why->text, fmt, ap);
        va_end(ap);
    }
    return st;
}

void rec_say(rec_log_fn log, void *user, const char *fmt, ...)
{
    char msg[384];
    va_list ap;
    if (!log)
        return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    log(user, msg);
}
