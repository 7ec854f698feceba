/* The loop thread's time off the CPU as the kernel counts it: the thread's
 * run delay (the second field of /proc/thread-self/schedstat, ns: time
 * runnable but not running, the guest scheduler) and each CPU's steal time
 * (the eighth value of its cpuN line of /proc/stat, USER_HZ ticks: time the
 * host ran something else on that vCPU). The files stay open and are read
 * with pread into a fixed buffer: nothing allocates or prints after
 * ctl_offcpu_open. Internal to runtime/controller. */
#ifndef HDP_CONTROLLER_OFFCPU_H
#define HDP_CONTROLLER_OFFCPU_H

#include <stddef.h>
#include <stdint.h>

#define CTL_OFFCPU_MAX_CPUS 64
#define CTL_OFFCPU_STAT_BYTES 8192 /* /proc/stat's cpu lines come first: 64 of them fit */

typedef struct ctl_offcpu {
    int schedstat_fd;  /* /proc/thread-self/schedstat of the thread that opened it; -1 when unreadable */
    int stat_fd;       /* /proc/stat; -1 when unreadable */
    int64_t tick_ns;   /* one USER_HZ tick (sysconf(_SC_CLK_TCK)), the steal's resolution */
    char buf[CTL_OFFCPU_STAT_BYTES];
} ctl_offcpu;

/* Opens both files; call it from the thread to be watched (thread-self is
 * resolved at open). A file that cannot be read leaves its fd at -1. */
void ctl_offcpu_open(ctl_offcpu *o);
void ctl_offcpu_close(ctl_offcpu *o);
/* The watched thread's run delay so far, ns; -1 when unreadable. */
int64_t ctl_offcpu_run_delay_ns(ctl_offcpu *o);
/* Each CPU's steal so far, ns (index: CPU number; -1 for a CPU whose line is
 * missing), for CPUs 0 .. max-1. Returns the count of entries written (one
 * past the highest CPU seen), or -1 when unreadable. */
int ctl_offcpu_steal_ns(ctl_offcpu *o, int64_t *steal_ns, int max);
/* "schedstat+stat", "schedstat", "stat" or "none": what o can read. */
const char *ctl_offcpu_source(const ctl_offcpu *o);

/* Parsers of the files' text (len bytes, need not be terminated). */
int64_t ctl_offcpu_parse_schedstat(const char *text, size_t len);
int ctl_offcpu_parse_stat(const char *text, size_t len, int64_t tick_ns, int64_t *steal_ns, int max);

#endif
