#include "log.h"

#include <stdarg.h>
#include <stdio.h>
#include <time.h>

static const char *process_name = "hdp";

void rt_log_init(const char *process)
{
    process_name = process;
}

void rt_log(const char *fmt, ...)
{
    struct timespec ts;
    struct tm tm;
    char when[32];
    clock_gettime(CLOCK_REALTIME, &ts);
    gmtime_r(&ts.tv_sec, &tm);
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%S", &tm);
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s.%03ldZ %s: ", when, ts.tv_nsec / 1000000, process_name);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

void rt_log_sink(void *user, const char *msg)
{
    (void)user;
    rt_log("%s", msg);
}
