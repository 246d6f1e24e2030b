// meshmatch — the peak of heap bytes in use of a process, for bench/speed_bench.mjs: preloaded
// (LD_PRELOAD=libmeshmatch_heap_peak.so), it counts every malloc/calloc/realloc/free/
// posix_memalign/aligned_alloc by malloc_usable_size and writes "peak_heap_bytes N" to the file
// named by MESHMATCH_HEAP_PEAK_FILE at exit. (Resident-set peaks include allocator caches and
// thread stacks; this is what the program itself held at most.)
#define _GNU_SOURCE
#include <dlfcn.h>
#include <malloc.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static atomic_llong in_use, peak;
static void* (*real_malloc)(size_t);
static void* (*real_calloc)(size_t, size_t);
static void* (*real_realloc)(void*, size_t);
static void (*real_free)(void*);
static int (*real_posix_memalign)(void**, size_t, size_t);
static void* (*real_aligned_alloc)(size_t, size_t);

// dlsym itself may calloc before real_calloc is known: a small static arena serves that.
static char boot[4096];
static size_t boot_used;

static void resolve(void) {
  if (real_malloc) return;
  real_calloc = dlsym(RTLD_NEXT, "calloc");
  real_realloc = dlsym(RTLD_NEXT, "realloc");
  real_free = dlsym(RTLD_NEXT, "free");
  real_posix_memalign = dlsym(RTLD_NEXT, "posix_memalign");
  real_aligned_alloc = dlsym(RTLD_NEXT, "aligned_alloc");
  real_malloc = dlsym(RTLD_NEXT, "malloc");
}

static void grow(void* p) {
  if (!p) return;
  const long long now = atomic_fetch_add(&in_use, (long long)malloc_usable_size(p)) + (long long)malloc_usable_size(p);
  long long old = atomic_load(&peak);
  while (now > old && !atomic_compare_exchange_weak(&peak, &old, now)) {
  }
}
static void shrink(void* p) {
  if (p) atomic_fetch_sub(&in_use, (long long)malloc_usable_size(p));
}
static int is_boot(void* p) { return (char*)p >= boot && (char*)p < boot + sizeof boot; }

void* malloc(size_t n) {
  resolve();
  void* p = real_malloc(n);
  grow(p);
  return p;
}
void* calloc(size_t a, size_t b) {
  if (!real_calloc) {  // during dlsym
    size_t n = (a * b + 15) & ~(size_t)15;
    if (boot_used + n > sizeof boot) return NULL;
    void* p = boot + boot_used;
    boot_used += n;
    return p;
  }
  void* p = real_calloc(a, b);
  grow(p);
  return p;
}
void* realloc(void* q, size_t n) {
  resolve();
  if (is_boot(q)) {
    void* p = malloc(n);
    if (p) memcpy(p, q, n);
    return p;
  }
  shrink(q);
  void* p = real_realloc(q, n);
  grow(p ? p : (n ? NULL : NULL));
  if (!p && n) grow(q);  // failed: q is still held
  return p;
}
void free(void* p) {
  if (!p || is_boot(p)) return;
  resolve();
  shrink(p);
  real_free(p);
}
int posix_memalign(void** out, size_t align, size_t n) {
  resolve();
  const int r = real_posix_memalign(out, align, n);
  if (r == 0) grow(*out);
  return r;
}
void* aligned_alloc(size_t align, size_t n) {
  resolve();
  void* p = real_aligned_alloc(align, n);
  grow(p);
  return p;
}

__attribute__((destructor)) static void report(void) {
  const char* f = getenv("MESHMATCH_HEAP_PEAK_FILE");
  if (!f) return;
  FILE* o = fopen(f, "w");
  if (!o) return;
  fprintf(o, "peak_heap_bytes %lld\n", (long long)atomic_load(&peak));
  fclose(o);
}
