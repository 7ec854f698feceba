/* Counting allocator: linked into a test or benchmark, it interposes malloc
 * and friends (glibc's __libc_* underneath) and counts calls while
 * heapcount_on is set. Compile users with -fno-builtin. */
#ifndef HDP_TESTS_HEAPCOUNT_H
#define HDP_TESTS_HEAPCOUNT_H

extern int heapcount_on;
extern unsigned long heapcount_calls;

#endif
