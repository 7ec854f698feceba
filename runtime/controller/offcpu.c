/* Run delay and steal time from /proc with pread: no heap, no stdio. */
#define _GNU_SOURCE
#include "offcpu.h"

#include <fcntl.h>
#include <unistd.h>

void ctl_offcpu_open(ctl_offcpu *o)
{
    o->schedstat_fd = open("/proc/thread-self/schedstat", O_RDONLY | O_CLOEXEC);
    o->stat_fd = open("/proc/stat", O_RDONLY | O_CLOEXEC);
    long hz = sysconf(_SC_CLK_TCK);
    o->tick_ns = hz > 0 ? 1000000000LL / hz : 0;
    if (o->tick_ns <= 0 && o->stat_fd >= 0) { /* ticks of unknown length: steal unusable */
        close(o->stat_fd);
        o->stat_fd = -1;
    }
    if (o->schedstat_fd >= 0 && ctl_offcpu_run_delay_ns(o) < 0) {
        close(o->schedstat_fd);
        o->schedstat_fd = -1;
    }
    if (o->stat_fd >= 0 && ctl_offcpu_steal_ns(o, NULL, 0) < 0) {
        close(o->stat_fd);
        o->stat_fd = -1;
    }
}

void ctl_offcpu_close(ctl_offcpu *o)
{
    if (o->schedstat_fd >= 0)
        close(o->schedstat_fd);
    if (o->stat_fd >= 0)
        close(o->stat_fd);
    o->schedstat_fd = o->stat_fd = -1;
}

/* Reads the decimal at *i (after spaces); -1 when there is none. */
static int64_t number(const char *t, size_t len, size_t *i)
{
    while (*i < len && t[*i] == ' ')
        (*i)++;
    if (*i >= len || t[*i] < '0' || t[*i] > '9')
        return -1;
    int64_t v = 0;
    while (*i < len && t[*i] >= '0' && t[*i] <= '9')
        v = v * 10 + (t[(*i)++] - '0');
    return v;
}

int64_t ctl_offcpu_parse_schedstat(const char *text, size_t len)
{
    size_t i = 0;
    if (number(text, len, &i) < 0) /* time on the CPU */
        return -1;
    int64_t delay = number(text, len, &i);
    return i < len && (text[i] == ' ' || text[i] == '\n') ? delay : -1; /* a complete field */
}

/* The steal of the cpuN line at t (N into *cpu), ns; -1 when it is not one
 * or is cut short. */
static int64_t cpu_line(const char *t, size_t len, int64_t tick_ns, int *cpu)
{
    if (len < 4 || t[0] != 'c' || t[1] != 'p' || t[2] != 'u' || t[3] < '0' || t[3] > '9')
        return -1;
    size_t i = 3;
    int64_t n = number(t, len, &i), v = -1;
    for (int k = 0; k < 8 && n >= 0; k++) /* user nice system idle iowait irq softirq steal */
        v = number(t, len, &i);
    if (n < 0 || v < 0 || i >= len || (t[i] != ' ' && t[i] != '\n'))
        return -1;
    *cpu = (int)n;
    return v * tick_ns;
}

int ctl_offcpu_parse_stat(const char *text, size_t len, int64_t tick_ns, int64_t *steal_ns, int max)
{
    int n = 0, any = 0;
    for (size_t at = 0; at < len;) {
        size_t end = at;
        while (end < len && text[end] != '\n')
            end++;
        int cpu = -1;
        int64_t s = cpu_line(text + at, end - at + (end < len), tick_ns, &cpu);
        if (s >= 0) {
            any = 1;
            for (; n <= cpu && n < max; n++)
                steal_ns[n] = -1;
            if (cpu < max)
                steal_ns[cpu] = s;
        }
        at = end + 1;
    }
    return any ? n : -1;
}

int64_t ctl_offcpu_run_delay_ns(ctl_offcpu *o)
{
    if (o->schedstat_fd < 0)
        return -1;
    ssize_t r = pread(o->schedstat_fd, o->buf, 64, 0);
    return r > 0 ? ctl_offcpu_parse_schedstat(o->buf, (size_t)r) : -1;
}

int ctl_offcpu_steal_ns(ctl_offcpu *o, int64_t *steal_ns, int max)
{
    if (o->stat_fd < 0)
        return -1;
    ssize_t r = pread(o->stat_fd, o->buf, sizeof o->buf, 0);
    return r > 0 ? ctl_offcpu_parse_stat(o->buf, (size_t)r, o->tick_ns, steal_ns, max) : -1;
}

const char *ctl_offcpu_source(const ctl_offcpu *o)
{
    if (o->schedstat_fd >= 0)
        return o->stat_fd >= 0 ? "schedstat+stat" : "schedstat";
    return o->stat_fd >= 0 ? "stat" : "none";
}
