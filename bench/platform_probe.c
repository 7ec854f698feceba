/* The machine's own scheduling floor, measured beside the control loop:
 *   platform_probe SECONDS
 * runs the controller's timing pattern (SCHED_FIFO 80 when allowed, memory
 * locked, absolute 2 ms sleeps) with no work in the loop, then a busy loop
 * that reads the clock, and prints one JSON object:
 *   platform_jitter_p99_us  wake-up lateness p99 of the empty 500 Hz loop
 *   platform_missed_cycles  its wake-ups more than one period late
 *   platform_gap_max_us     longest time the busy loop saw the clock jump
 *                           (the CPU taken away from a running thread)
 *   platform_gaps_over_1ms  how many such jumps were longer than 1 ms
 * A loop with work in it cannot do better than the empty one on the same
 * machine, so these bound what loop_jitter_p99_us can show here. */
#define _GNU_SOURCE
#include <sched.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <time.h>

#define PERIOD_NS 2000000LL /* 500 Hz, as the controller */
#define BINS 100000         /* lateness histogram, 1 us bins */

static int64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static uint32_t hist[BINS];

static long p99_us(long cycles)
{
    long acc = 0;
    for (long i = 0; i < BINS; i++)
        if ((acc += hist[i]) >= 0.99 * (double)cycles)
            return i + 1;
    return BINS;
}

int main(int argc, char **argv)
{
    const double seconds = argc > 1 ? atof(argv[1]) : 10.0;
    if (!(seconds > 0.0)) {
        fprintf(stderr, "usage: platform_probe SECONDS\n");
        return 2;
    }
    const struct sched_param sp = {.sched_priority = 80};
    const int fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
    mlockall(MCL_CURRENT | MCL_FUTURE);
    const long cycles = (long)(seconds * 1e9 / PERIOD_NS);
    long missed = 0;
    int64_t next = mono_ns();
    for (long i = 0; i < cycles; i++) {
        next += PERIOD_NS;
        const struct timespec ts = {next / 1000000000LL, next % 1000000000LL};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
        const int64_t late = mono_ns() - next;
        missed += late > PERIOD_NS;
        const int64_t us = late < 0 ? 0 : late / 1000;
        hist[us < BINS ? us : BINS - 1]++;
    }
    long gaps = 0;
    int64_t gap_max = 0, prev = mono_ns();
    for (const int64_t end = prev + (int64_t)(seconds * 1e9 / 2); prev < end;) {
        const int64_t now = mono_ns(), gap = now - prev;
        gaps += gap > 1000000;
        gap_max = gap > gap_max ? gap : gap_max;
        prev = now;
    }
    printf("{\"platform_jitter_p99_us\": %ld, \"platform_missed_cycles\": %ld, \"platform_cycles\": %ld, "
           "\"platform_gap_max_us\": %lld, \"platform_gaps_over_1ms\": %ld, \"platform_sched_fifo\": %d}\n",
           p99_us(cycles), missed, cycles, (long long)(gap_max / 1000), gaps, fifo);
    return 0;
}
