#include "heapcount.h"

#include <stddef.h>

atomic_int heapcount_on;
atomic_ulong heapcount_calls;

static void count(int call)
{
    if (call && atomic_load_explicit(&heapcount_on, memory_order_relaxed))
        atomic_fetch_add_explicit(&heapcount_calls, 1, memory_order_relaxed);
}

#if defined(__SANITIZE_ADDRESS__) /* gcc */
#define HEAPCOUNT_HOOKS 1
#elif defined(__has_feature) /* clang */
#if __has_feature(address_sanitizer)
#define HEAPCOUNT_HOOKS 1
#endif
#endif

#ifdef HEAPCOUNT_HOOKS
/* The sanitizer runtime's interface (sanitizer/allocator_interface.h, which
 * clang ships and gcc does not). */
int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void *, size_t),
                                              void (*free_hook)(const volatile void *));

static void on_malloc(const volatile void *p, size_t n)
{
    (void)n;
    count(p != NULL);
}

static void on_free(const volatile void *p)
{
    count(p != NULL);
}

__attribute__((constructor)) static void install_hooks(void)
{
    __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}
#else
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

void *malloc(size_t n)
{
    count(1);
    return __libc_malloc(n);
}

void *calloc(size_t n, size_t size)
{
    count(1);
    return __libc_calloc(n, size);
}

void *realloc(void *p, size_t n)
{
    count(1);
    return __libc_realloc(p, n);
}

void free(void *p)
{
    count(p != NULL);
    __libc_free(p);
}

void *aligned_alloc(size_t align, size_t n)
{
    count(1);
    return __libc_memalign(align, n);
}

int posix_memalign(void **out, size_t align, size_t n)
{
    count(1);
    *out = __libc_memalign(align, n);
    return *out ? 0 : 12; /* ENOMEM */
}
#endif
