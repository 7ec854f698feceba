/* Counting allocator: linked into a test or benchmark, it counts malloc-family
 * calls (every thread's) while heapcount_on is set. In a normal build it
 * interposes malloc and friends (glibc's __libc_* underneath; compile users
 * with -fno-builtin); under AddressSanitizer, which must own the allocator,
 * it counts through the sanitizer's malloc and free hooks instead. */
#ifndef HDP_TESTS_HEAPCOUNT_H
#define HDP_TESTS_HEAPCOUNT_H

#include <stdatomic.h>

extern atomic_int heapcount_on;
extern atomic_ulong heapcount_calls;

#endif
