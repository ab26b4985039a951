/*
 * counts.c - the counting rule of a structured block (phx.h, "Input counts"): how many
 * points, cells and array tuples its dimensions need, checked against what the caller's
 * arrays hold before anything reads them. The adapters (VTK mapper, ParaView
 * representation, file loader) know their arrays' lengths; the core's entry points take
 * only dims and a pointer, so this check at the boundary is what keeps them in bounds.
 */
#include "phx_internal.h"

#include <stdint.h>

/* Largest point count per axis: VTK's extents are int, so 2^31 - 1 plus one. */
#define MAX_DIM ((int64_t)1 << 31)

/* a * b into *out; 0 when the product overflows 64 bits. */
static int mul_u64(uint64_t *out, uint64_t a, uint64_t b) {
  if (a != 0 && b > UINT64_MAX / a) return 0;
  *out = a * b;
  return 1;
}

/* The product of three counts, 0 (failure) when it overflows 64 bits or size_t. */
static int product3(uint64_t *out, const uint64_t n[3]) {
  uint64_t p;
  if (!mul_u64(&p, n[0], n[1]) || !mul_u64(&p, p, n[2])) return 0;
  if (p > (uint64_t)SIZE_MAX) return 0;
  *out = p;
  return 1;
}

int phx_block_counts(size_t *npoints, size_t *ncells, const int64_t dims[3]) {
  if (!dims) return PHX_E_INVALID;
  uint64_t pd[3], cd[3], np, nc;
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 0 || dims[a] > MAX_DIM) return PHX_E_INVALID;
    pd[a] = (uint64_t)dims[a];
    cd[a] = dims[a] > 0 ? (uint64_t)dims[a] - 1 : 0;
  }
  if (!product3(&np, pd) || !product3(&nc, cd)) return PHX_E_FORMAT;
  if (npoints) *npoints = (size_t)np;
  if (ncells) *ncells = (size_t)nc;
  return PHX_OK;
}

int phx_check_block_counts(char *err, size_t errlen, size_t block, const int64_t dims[3],
                           size_t npoints, const phx_array_extent *arrays, size_t narrays) {
  if (err && errlen) err[0] = 0;
  if (!dims || (narrays && !arrays)) {
    phx_set_error(err, errlen, "block %zu: no dimensions or no array list", block);
    return PHX_E_INVALID;
  }
  const long long di = (long long)dims[0], dj = (long long)dims[1], dk = (long long)dims[2];
  size_t np = 0, nc = 0;
  const int st = phx_block_counts(&np, &nc, dims);
  if (st == PHX_E_INVALID) {
    phx_set_error(err, errlen,
                  "block %zu: dimensions %lldx%lldx%lld are out of range (0 to 2^31 points "
                  "along each axis)",
                  block, di, dj, dk);
    return PHX_E_INVALID;
  }
  if (st != PHX_OK) {
    phx_set_error(err, errlen,
                  "block %zu: the grid's %lldx%lldx%lld points overflow a %zu-bit count",
                  block, di, dj, dk, sizeof(size_t) * 8);
    return PHX_E_FORMAT;
  }
  if (npoints != np) {
    phx_set_error(err, errlen, "block %zu: the points array has %zu points; the grid's "
                  "%lldx%lldx%lld points need %zu",
                  block, npoints, di, dj, dk, np);
    return PHX_E_FORMAT;
  }
  /* The adapters copy points and arrays into doubles: the bytes must fit size_t too. */
  if (np > SIZE_MAX / (3 * sizeof(double))) {
    phx_set_error(err, errlen, "block %zu: %zu points do not fit this machine's memory",
                  block, np);
    return PHX_E_FORMAT;
  }
  for (size_t a = 0; a < narrays; ++a) {
    const phx_array_extent *x = &arrays[a];
    const char *name = x->name && *x->name ? x->name : "(unnamed)";
    const char *where = x->on_cells ? "cell" : "point";
    const size_t need = x->on_cells ? nc : np;
    const long long ei = x->on_cells ? (di > 0 ? di - 1 : 0) : di;
    const long long ej = x->on_cells ? (dj > 0 ? dj - 1 : 0) : dj;
    const long long ek = x->on_cells ? (dk > 0 ? dk - 1 : 0) : dk;
    if (x->components < 1) {
      phx_set_error(err, errlen, "block %zu: the %s array '%s' has %d components (needs 1 or more)",
                    block, where, name, x->components);
      return PHX_E_FORMAT;
    }
    if (x->tuples != need) {
      phx_set_error(err, errlen,
                    "block %zu: the %s array '%s' has %zu tuples; the grid's %lldx%lldx%lld "
                    "%ss need %zu",
                    block, where, name, x->tuples, ei, ej, ek, where, need);
      return PHX_E_FORMAT;
    }
    if (need > SIZE_MAX / sizeof(double) / (size_t)x->components) {
      phx_set_error(err, errlen,
                    "block %zu: the %s array '%s' (%zu tuples of %d components) does not fit "
                    "this machine's memory",
                    block, where, name, need, x->components);
      return PHX_E_FORMAT;
    }
  }
  return PHX_OK;
}
