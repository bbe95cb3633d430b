/* See alloc_count.h. Built without IDIM_NO_ALLOC_COUNT only: a sanitizer brings its own
 * malloc, and the interposition then stays out. */
#include "alloc_count.h"

#ifndef IDIM_NO_ALLOC_COUNT
#include <errno.h>
#include <stddef.h>

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
extern void __libc_free(void *);

static __thread int counting;
static __thread size_t allocations;
static __thread size_t frees;

int alloc_count_available(void) { return 1; }
void alloc_count_enable(int on) { counting = on; }
size_t alloc_count_allocations(void) { return allocations; }
size_t alloc_count_frees(void) { return frees; }

static void counted(void) {
    if (counting) allocations++;
}

void *malloc(size_t n) { counted(); return __libc_malloc(n); }
void *calloc(size_t k, size_t n) { counted(); return __libc_calloc(k, n); }
void *realloc(void *p, size_t n) { counted(); return __libc_realloc(p, n); }
void *memalign(size_t a, size_t n) { counted(); return __libc_memalign(a, n); }
void *aligned_alloc(size_t a, size_t n) { counted(); return __libc_memalign(a, n); }
int posix_memalign(void **out, size_t a, size_t n) {
    counted();
    void *p = __libc_memalign(a, n);
    if (!p) return ENOMEM;
    *out = p;
    return 0;
}
void free(void *p) {
    if (counting && p) frees++;
    __libc_free(p);
}
#else
int alloc_count_available(void) { return 0; }
void alloc_count_enable(int on) { (void)on; }
size_t alloc_count_allocations(void) { return 0; }
size_t alloc_count_frees(void) { return 0; }
#endif
