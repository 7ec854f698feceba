/* A small test harness: each test is a function; CHECK stops it on the first
 * failed condition. Output lines are read by tests/run:
 *   PASS <name>        FAIL <name>: <file>:<line>: <condition or message>  */
#ifndef HDP_TESTS_CHECK_H
#define HDP_TESTS_CHECK_H

#include <stdio.h>

static int check_failed_; /* set by CHECK in the running test */
static int check_failures_;

#define CHECK_MSG(cond, ...)                                                 \
    do {                                                                     \
        if (!(cond)) {                                                       \
            printf("FAIL %s: %s:%d: ", check_name_, __FILE__, __LINE__);     \
            printf(__VA_ARGS__);                                             \
            printf("\n");                                                    \
            check_failed_ = 1;                                               \
            return;                                                          \
        }                                                                    \
    } while (0)
#define CHECK(cond) CHECK_MSG(cond, "%s", #cond)

static const char *check_name_;

static void check_run(const char *name, void (*fn)(void))
{
    check_name_ = name;
    check_failed_ = 0;
    fflush(stdout);
    fn();
    if (check_failed_)
        check_failures_++;
    else
        printf("PASS %s\n", name);
    fflush(stdout);
}

#define RUN(fn) check_run(#fn, fn)
#define CHECK_EXIT() return check_failures_ ? 1 : 0

#endif
