#include "heapcount.h"

#include <stddef.h>

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
extern void __libc_free(void *);

void *malloc(size_t n);
void *calloc(size_t n, size_t size);
void *realloc(void *p, size_t n);
void free(void *p);
void *aligned_alloc(size_t align, size_t n);
int posix_memalign(void **out, size_t align, size_t n);

int heapcount_on;
unsigned long heapcount_calls;

void *malloc(size_t n)
{
    heapcount_calls += (unsigned long)heapcount_on;
    return __libc_malloc(n);
}

void *calloc(size_t n, size_t size)
{
    heapcount_calls += (unsigned long)heapcount_on;
    return __libc_calloc(n, size);
}

void *realloc(void *p, size_t n)
{
    heapcount_calls += (unsigned long)heapcount_on;
    return __libc_realloc(p, n);
}

void free(void *p)
{
    heapcount_calls += (unsigned long)(heapcount_on && p);
    __libc_free(p);
}

void *aligned_alloc(size_t align, size_t n)
{
    heapcount_calls += (unsigned long)heapcount_on;
    return __libc_memalign(align, n);
}

int posix_memalign(void **out, size_t align, size_t n)
{
    heapcount_calls += (unsigned long)heapcount_on;
    *out = __libc_memalign(align, n);
    return *out ? 0 : 12; /* ENOMEM */
}
