/* An LD_PRELOAD library that counts a process's heap allocations (malloc, calloc, realloc: glibc's, through
 * __libc_malloc and its twins, so that no dlsym is needed) and prints the count to stderr at exit:
 *   allocations: N
 * tests/fmu/test_real_time.py runs a C host with it over a short and a long run: the same count means the FMUs'
 * steps allocate nothing. Build: cc -shared -fPIC -o count_allocations.so count_allocations.c */
#include <stddef.h>
#include <stdio.h>
#include <unistd.h>

extern void *__libc_malloc(size_t size);
extern void *__libc_calloc(size_t n, size_t size);
extern void *__libc_realloc(void *memory, size_t size);

static unsigned long allocations; /* the one mutable global: this is a test tool, one per process */

void *malloc(size_t size) { ++allocations; return __libc_malloc(size); }
void *calloc(size_t n, size_t size) { ++allocations; return __libc_calloc(n, size); }
void *realloc(void *memory, size_t size) { ++allocations; return __libc_realloc(memory, size); }

__attribute__((destructor)) static void report(void)
{
    char line[64];
    int length = snprintf(line, sizeof line, "allocations: %lu\n", allocations);
    if (length > 0 && write(2, line, (size_t)length) < 0) return;
}
