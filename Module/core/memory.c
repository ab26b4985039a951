/*
 * memory.c - buffers that grow on the per-frame path (phx_internal.h, phx_grow).
 *
 * Tried and left out: advising the large ones to the kernel as transparent huge pages
 * (madvise MADV_HUGEPAGE). On this VM, at 1e7 cells with emission, a first frame's upload
 * went from 2.5 to 1.2 s but its classification from 3.3 to 4.3 s (the kernel compacts
 * and clears 2 MB at each fault), the same frame, and 300 MB more peak RSS.
 */
#include "phx_internal.h"

#include <stdint.h>
#include <stdlib.h>

int phx_grow(void **p, size_t *cap, size_t need, size_t elem, size_t first) {
  if (need <= *cap) return 1;
  size_t c = *cap ? *cap : first;
  while (c < need) {
    if (c > SIZE_MAX / 2 / elem) return 0;
    c *= 2;
  }
  void *q = realloc(*p, c * elem);
  if (!q) return 0;
  *p = q;
  *cap = c;
  return 1;
}
