/* Counting the allocations of one thread: malloc and its family interposed (glibc's
 * __libc_* underneath), counted while the calling thread has switched counting on. */
#ifndef IDIM_EXAMPLE_ALLOC_COUNT_H
#define IDIM_EXAMPLE_ALLOC_COUNT_H
#include <stddef.h>
#ifdef __cplusplus
extern "C" {
#endif
/* Whether counting works in this build (not under a sanitizer, which interposes malloc). */
int alloc_count_available(void);
/* Count this thread's allocations (and frees) from now on (1) or stop (0). */
void alloc_count_enable(int on);
/* This thread's allocations and frees counted so far. */
size_t alloc_count_allocations(void);
size_t alloc_count_frees(void);
#ifdef __cplusplus
}
#endif
#endif
