/*
 * sort.c - visibility order of a structured block: Williams' Meshed Polyhedra Visibility
 * Ordering (P. L. Williams, "Visibility ordering meshed polyhedra", ACM TOG 11(2), 1992,
 * sections 3 and 4: the behind relation across shared faces, topologically sorted), with
 * the FIFO and layer token of DESIGN.md "Visibility order". The face sign is decided
 * exactly on eye coordinates, after Shewchuk 1997 (a filter, then expansion arithmetic).
 *
 * Passes, each over up-front arrays only:
 *  1. every point to eye coordinates, once (threads over points);
 *  2. every interior face's edge, once, into 2 bits of its lower cell (threads over rows);
 *  3. every cell's in-degree and the masks of its neighbours in front and behind (threads
 *     over rows);
 *  4. Kahn's FIFO sort on the calling thread, through a graph interface (in-degrees and
 *     "cells in front of / behind" callbacks), so that a multiblock graph can reuse it.
 *
 * Cycles are broken where they cost least: measured on warped grids seen along an axis,
 * they start at faces that fold (their triangles face opposite ways, so no order suits all
 * their rays), and forcing the farthest waiting cell (the simple rule) mostly forced cells
 * downstream of a cycle: 3.5 times the misordered rays on a warped box (134 against 38
 * of 22132), 1.15 times on a perturbed lattice (780 against 677; test_sort convex).
 *
 * The edge of a face. With A, B, C, D its points in eye coordinates (eye at the origin),
 * A-C the diagonal through the lowest id, N = (C - A) x (D - B) the summed normal of the
 * triangles ABC and ACD:
 *   perspective: det(A, B, C) + det(A, C, D) = A . ((B - D) x C),
 *   parallel:    N . (0, 0, 1) (eye coordinates: forward is the third axis),
 * and the sign of N . (higher cell's centroid - lower cell's), in plain floating point,
 * tells which cell N points into, whatever the grid's handedness. The first two are exact
 * signs (filter bound 16 ulp of the sum of the terms' magnitudes, else the 16 or 48 exact
 * products summed as a zero-eliminating expansion). Both cells read the one answer.
 *
 * Compile without floating-point contraction where it matters: two_sum needs each sum
 * rounded once (no products, so contraction cannot touch it), two_prod uses fma on
 * purpose, and the filter's bound also covers fused evaluation.
 */
#include "phx_internal.h"
#include "phx_sort.h"

#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_THREADS 256
/* Below this many items a thread, more threads cost more than they save. */
#define MIN_ITEMS_PER_THREAD 4096
/* Eye coordinates in [2^-250, 2^250] (or 0) keep every product of three exact. */
#define EYE_MAX 0x1p250
#define EYE_MIN 0x1p-250
/* Filter bound relative to the sum of the terms' magnitudes: 16 u (u = 2^-53), against
 * at most 6 roundings (perspective) or 3 (parallel) on any term. */
#define FILTER_BOUND 0x1p-49

static double now_seconds(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ----------------------------------------------------------- eye coordinates */

/* (p - eye) . (right, up, forward), rounded once per point so that every face sharing the
 * point sees bitwise the same value; flushed to 0 below EYE_MIN, NaN when out of range. */
static void to_eye(double o[3], const phx_view *v, const double p[3]) {
  const double r0 = p[0] - v->eye[0], r1 = p[1] - v->eye[1], r2 = p[2] - v->eye[2];
  double e[3];
  e[0] = r0 * v->right[0] + r1 * v->right[1] + r2 * v->right[2];
  e[1] = r0 * v->up[0] + r1 * v->up[1] + r2 * v->up[2];
  e[2] = r0 * v->forward[0] + r1 * v->forward[1] + r2 * v->forward[2];
  for (int a = 0; a < 3; ++a) {
    if (!(fabs(e[a]) <= EYE_MAX)) {
      o[0] = o[1] = o[2] = NAN;
      return;
    }
    if (fabs(e[a]) < EYE_MIN) e[a] = 0;
  }
  memcpy(o, e, sizeof e);
}

/* ------------------------------------------------------------ exact signs */

static void two_sum(double a, double b, double *x, double *y) {
  const double s = a + b;
  const double bv = s - a;
  const double av = s - bv;
  *x = s;
  *y = (a - av) + (b - bv);
}

static void two_prod(double a, double b, double *x, double *y) {
  const double p = a * b;
  *x = p;
  *y = fma(a, b, -p);
}

/* Adds b to the expansion e[0..n-1] (nonoverlapping, increasing magnitude, no zeros), in
 * place, dropping zero components (Shewchuk's Grow-Expansion with zero elimination). */
static int grow(double *e, int n, double b) {
  double q = b;
  int m = 0;
  for (int i = 0; i < n; ++i) {
    double hi, lo;
    two_sum(q, e[i], &hi, &lo);
    if (lo != 0) e[m++] = lo;
    q = hi;
  }
  if (q != 0) e[m++] = q;
  return m;
}

/* The largest component decides; no component means exactly 0. */
static int expansion_sign(const double *e, int n) { return n == 0 ? 0 : e[n - 1] > 0 ? 1 : -1; }

/* Adds s * a * b * c exactly (four doubles; exact for factors in the eye range). */
static int grow_triple(double *e, int n, double a, double b, double c) {
  double p, q, r[4];
  two_prod(a, b, &p, &q);
  two_prod(p, c, &r[0], &r[1]);
  two_prod(q, c, &r[2], &r[3]);
  for (int k = 0; k < 4; ++k) n = grow(e, n, r[k]);
  return n;
}

/* Exact sign of (C - A)_x (D - B)_y - (C - A)_y (D - B)_x, as 8 products of inputs. */
static int parallel_exact(const double *A, const double *B, const double *C, const double *D) {
  const double f[8][2] = {{C[0], D[1]},  {-C[0], B[1]}, {-A[0], D[1]}, {A[0], B[1]},
                          {-C[1], D[0]}, {C[1], B[0]},  {A[1], D[0]},  {-A[1], B[0]}};
  double e[17];
  int n = 0;
  for (int i = 0; i < 8; ++i) {
    double hi, lo;
    two_prod(f[i][0], f[i][1], &hi, &lo);
    n = grow(e, n, lo);
    n = grow(e, n, hi);
  }
  return expansion_sign(e, n);
}

/* Exact sign of det(A, B, C) - det(A, D, C), as 12 products of three inputs. */
static int perspective_exact(const double *A, const double *B, const double *C, const double *D) {
  static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  static const double sgn[6] = {1, -1, -1, 1, 1, -1};
  double e[49];
  int n = 0;
  for (int t = 0; t < 6; ++t) {
    const int i = perm[t][0], j = perm[t][1], k = perm[t][2];
    n = grow_triple(e, n, sgn[t] * A[i], B[j], C[k]);
    n = grow_triple(e, n, -sgn[t] * A[i], D[j], C[k]);
  }
  return expansion_sign(e, n);
}

/*
 * The face side in eye coordinates (the world sign negated: the eye frame is left-handed).
 * *exact counts calls the filter could not decide. *folded is set when the two triangles'
 * own values have opposite signs (in floating point: only a hint for breaking cycles):
 * the face then projects as a bow-tie, and rays through it disagree on which cell is in
 * front. Points must be finite (in eye range).
 */
static int side_parallel(const double *A, const double *B, const double *C, const double *D,
                         int *folded, int64_t *exact) {
  const double g0 = C[0] - A[0], g1 = C[1] - A[1];
  const double t1 = (B[0] - A[0]) * g1 - (B[1] - A[1]) * g0;
  const double t2 = g0 * (D[1] - A[1]) - g1 * (D[0] - A[0]);
  *folded = (t1 < 0 && t2 > 0) || (t1 > 0 && t2 < 0);
  const double l = g0 * (D[1] - B[1]), r = g1 * (D[0] - B[0]);
  const double v = l - r;
  const double t = (fabs(C[0]) + fabs(A[0])) * (fabs(D[1]) + fabs(B[1])) +
                   (fabs(C[1]) + fabs(A[1])) * (fabs(D[0]) + fabs(B[0]));
  if (v > FILTER_BOUND * t) return 1;
  if (v < -FILTER_BOUND * t) return -1;
  ++*exact;
  return parallel_exact(A, B, C, D);
}

static int side_perspective(const double *A, const double *B, const double *C, const double *D,
                            int *folded, int64_t *exact) {
  const double t1 = A[0] * (B[1] * C[2] - B[2] * C[1]) + A[1] * (B[2] * C[0] - B[0] * C[2]) +
                    A[2] * (B[0] * C[1] - B[1] * C[0]);
  const double t2 = A[0] * (C[1] * D[2] - C[2] * D[1]) + A[1] * (C[2] * D[0] - C[0] * D[2]) +
                    A[2] * (C[0] * D[1] - C[1] * D[0]);
  *folded = (t1 < 0 && t2 > 0) || (t1 > 0 && t2 < 0);
  const double u0 = B[0] - D[0], u1 = B[1] - D[1], u2 = B[2] - D[2];
  const double v = A[0] * (u1 * C[2] - u2 * C[1]) + A[1] * (u2 * C[0] - u0 * C[2]) +
                   A[2] * (u0 * C[1] - u1 * C[0]);
  const double m0 = fabs(B[0]) + fabs(D[0]), m1 = fabs(B[1]) + fabs(D[1]),
               m2 = fabs(B[2]) + fabs(D[2]);
  const double c0 = fabs(C[0]), c1 = fabs(C[1]), c2 = fabs(C[2]);
  const double t = fabs(A[0]) * (m1 * c2 + m2 * c1) + fabs(A[1]) * (m2 * c0 + m0 * c2) +
                   fabs(A[2]) * (m0 * c1 + m1 * c0);
  if (v > FILTER_BOUND * t) return 1;
  if (v < -FILTER_BOUND * t) return -1;
  ++*exact;
  return perspective_exact(A, B, C, D);
}

static int all_finite(const double *const P[4]) {
  for (int v = 0; v < 4; ++v)
    for (int a = 0; a < 3; ++a)
      if (!isfinite(P[v][a])) return 0;
  return 1;
}

int phx_sort_face_side(const double q[4][3], const phx_view *view) {
  if (!q || !view) return 0;
  double E[4][3];
  for (int v = 0; v < 4; ++v) to_eye(E[v], view, q[v]);
  const double *const P[4] = {E[0], E[1], E[2], E[3]};
  if (!all_finite(P)) return 0;
  int64_t exact = 0;
  int folded;
  const int s = view->parallel ? side_parallel(E[0], E[1], E[2], E[3], &folded, &exact)
                               : side_perspective(E[0], E[1], E[2], E[3], &folded, &exact);
  return -s;
}

/* -------------------------------------------------------------- threads */

typedef void (*range_fn)(void *ctx, int thread, int64_t begin, int64_t end);

typedef struct worker {
  range_fn fn;
  void *ctx;
  int thread;
  int64_t begin, end;
} worker;

static void *run_worker(void *arg) {
  worker *w = (worker *)arg;
  w->fn(w->ctx, w->thread, w->begin, w->end);
  return NULL;
}

/* Runs fn over [0, n) in contiguous shares, share 0 on the calling thread; a share whose
 * thread cannot start runs on the calling thread after the others. weight: cells or points
 * an item stands for. Returns the number of shares. */
static int parallel_for(range_fn fn, void *ctx, int threads, int64_t n, int64_t weight) {
  const int64_t useful = n * weight / MIN_ITEMS_PER_THREAD + 1;
  if (threads > useful) threads = (int)useful;
  if (threads < 1) threads = 1;
  worker w[MAX_THREADS];
  pthread_t tid[MAX_THREADS];
  int started[MAX_THREADS];
  for (int t = 0; t < threads; ++t) {
    w[t].fn = fn;
    w[t].ctx = ctx;
    w[t].thread = t;
    w[t].begin = n * t / threads;
    w[t].end = n * (t + 1) / threads;
  }
  for (int t = 1; t < threads; ++t)
    started[t] = pthread_create(&tid[t], NULL, run_worker, &w[t]) == 0;
  run_worker(&w[0]);
  for (int t = 1; t < threads; ++t) {
    if (started[t])
      pthread_join(tid[t], NULL);
    else
      run_worker(&w[t]);
  }
  return threads;
}

/* ---------------------------------------------------------- the block passes */

typedef struct face_counts {
  int64_t edge_on, skipped, exact, folded, edges;
} face_counts;

/* Face codes: 2 bits a face. */
#define CODE_LOWER 1u  /* the lower cell is in front: the higher one is drawn first */
#define CODE_HIGHER 2u /* the higher cell is in front */

typedef struct block_ctx {
  const phx_block *block;
  const phx_view *view;
  int64_t n[3];  /* cells per axis */
  int64_t ps[3]; /* point strides */
  int64_t cs[3]; /* cell strides */
  int64_t ncells, npoints;
  double *eye;     /* 3 per point */
  uint8_t *face;   /* per cell: bits 2a..2a+1, the code of its +a face */
  uint16_t *mask;  /* per cell: bit 2a: the +a neighbour is in front, 2a+1: the -a one;
                    * bits 6 + 2a, 7 + 2a: the same neighbours are behind */
  uint32_t *indeg; /* per cell: neighbours behind it */
  face_counts counts[MAX_THREADS];
} block_ctx;

static void project_range(void *vctx, int thread, int64_t begin, int64_t end) {
  block_ctx *x = (block_ctx *)vctx;
  (void)thread;
  for (int64_t p = begin; p < end; ++p) to_eye(x->eye + 3 * p, x->view, x->block->xyz + 3 * p);
}

/* The 4 points of the face whose lowest point is q: A-C is the diagonal through the
 * lowest point index, which is the lowest global id. */
static void face_points(const double *P[4], const block_ctx *x, int64_t q, int64_t sb, int64_t sc) {
  const double *E = x->eye;
  P[0] = E + 3 * q;
  P[1] = E + 3 * (q + sb);
  P[2] = E + 3 * (q + sb + sc);
  P[3] = E + 3 * (q + sc);
}

/*
 * The code of the face whose lowest point is q (the +a face of the cell below it; b and
 * c are the next axes cyclically, sa, sb, sc their point strides).
 */
static unsigned face_code(const block_ctx *x, int64_t q, int64_t sa, int64_t sb, int64_t sc,
                          face_counts *k) {
  const double *P[4];
  face_points(P, x, q, sb, sc);
  const double *A = P[0], *B = P[1], *C = P[2], *D = P[3];
  const double g0 = C[0] - A[0], g1 = C[1] - A[1], g2 = C[2] - A[2];
  const double h0 = D[0] - B[0], h1 = D[1] - B[1], h2 = D[2] - B[2];
  const double N[3] = {g1 * h2 - g2 * h1, g2 * h0 - g0 * h2, g0 * h1 - g1 * h0};
  /* 4 x (higher centroid - lower centroid): which cell N points into. */
  double dir[3] = {0, 0, 0};
  for (int v = 0; v < 4; ++v) {
    const double *hi = P[v] + 3 * sa, *lo = P[v] - 3 * sa;
    for (int a = 0; a < 3; ++a) dir[a] += hi[a] - lo[a];
  }
  const double hand = N[0] * dir[0] + N[1] * dir[1] + N[2] * dir[2];
  if (!(hand > 0) && !(hand < 0)) { /* zero area, a degenerate pair, or a NaN point */
    ++k->skipped;
    return 0;
  }
  int folded;
  const int s = x->view->parallel ? side_parallel(A, B, C, D, &folded, &k->exact)
                                  : side_perspective(A, B, C, D, &folded, &k->exact);
  if (s == 0) {
    ++k->edge_on;
    return 0;
  }
  ++k->edges;
  k->folded += folded;
  /* s > 0: in eye coordinates the eye lies on the side N points away from. With hand > 0
   * that is the lower cell's side: the lower cell is in front. */
  return (s > 0) == (hand > 0) ? CODE_LOWER : CODE_HIGHER;
}

/*
 * What misordering a face's two cells costs: twice its net projected area (the triangles'
 * signed areas summed), in eye units (parallel) or tangent units (perspective), which is
 * the share of rays that would see the pair in the wrong order. For a folded face it is
 * the difference of its triangles' areas. Only used to choose which edge of a cycle to
 * give up; plain floating point.
 */
static double face_weight_raw(const block_ctx *x, int64_t q, int64_t sb, int64_t sc) {
  const double *P[4];
  face_points(P, x, q, sb, sc);
  const double *A = P[0], *B = P[1], *C = P[2], *D = P[3];
  if (x->view->parallel) return fabs((C[0] - A[0]) * (D[1] - B[1]) - (C[1] - A[1]) * (D[0] - B[0]));
  const double t1 = A[0] * (B[1] * C[2] - B[2] * C[1]) + A[1] * (B[2] * C[0] - B[0] * C[2]) +
                    A[2] * (B[0] * C[1] - B[1] * C[0]);
  const double t2 = A[0] * (C[1] * D[2] - C[2] * D[1]) + A[1] * (C[2] * D[0] - C[0] * D[2]) +
                    A[2] * (C[0] * D[1] - C[1] * D[0]);
  if (A[2] > 0 && B[2] > 0 && C[2] > 0 && D[2] > 0)
    return fabs(t1 / (A[2] * B[2] * C[2]) + t2 / (A[2] * C[2] * D[2]));
  /* Behind the eye no ray sees it: any scale-free measure will do. */
  double m = 0;
  for (int v = 0; v < 4; ++v)
    for (int a = 0; a < 3; ++a) m = fmax(m, fabs(P[v][a]));
  return m > 0 ? fabs(t1 + t2) / (m * m * m) : 0;
}

/* Finite and at most 1e300, so that sums of a cell's few weights stay finite (a NaN would
 * make every heap entry look stale). */
static double face_weight(const block_ctx *x, int64_t q, int64_t sb, int64_t sc) {
  const double w = face_weight_raw(x, q, sb, sc);
  return w >= 0 && w <= 1e300 ? w : w > 1e300 ? 1e300 : 0;
}

static void face_range(void *vctx, int thread, int64_t begin, int64_t end) {
  block_ctx *x = (block_ctx *)vctx;
  face_counts k = {0, 0, 0, 0, 0};
  const int64_t ni = x->n[0], nj = x->n[1], nk = x->n[2];
  const int64_t *ps = x->ps;
  for (int64_t r = begin; r < end; ++r) {
    const int64_t j = r % nj, kk = r / nj;
    const int64_t p0 = ps[1] * j + ps[2] * kk;
    uint8_t *face = x->face + ni * r;
    for (int64_t i = 0; i < ni; ++i) {
      const int64_t p = p0 + i;
      unsigned code = 0;
      if (i + 1 < ni) code |= face_code(x, p + ps[0], ps[0], ps[1], ps[2], &k);
      if (j + 1 < nj) code |= face_code(x, p + ps[1], ps[1], ps[2], ps[0], &k) << 2;
      if (kk + 1 < nk) code |= face_code(x, p + ps[2], ps[2], ps[0], ps[1], &k) << 4;
      face[i] = (uint8_t)code;
    }
  }
  x->counts[thread] = k;
}

static void degree_range(void *vctx, int thread, int64_t begin, int64_t end) {
  block_ctx *x = (block_ctx *)vctx;
  const int64_t ni = x->n[0], nj = x->n[1];
  const int64_t *cs = x->cs;
  int64_t edges = 0;
  for (int64_t r = begin; r < end; ++r) {
    const int64_t idx1 = r % nj, idx2 = r / nj;
    for (int64_t i = 0; i < ni; ++i) {
      const int64_t c = i + ni * r, idx[3] = {i, idx1, idx2};
      const unsigned own = x->face[c];
      unsigned mask = 0, deg = 0;
      for (int a = 0; a < 3; ++a) {
        const unsigned up = (own >> (2 * a)) & 3u; /* +a face, this cell the lower */
        if (up == CODE_LOWER)
          ++deg, mask |= 1u << (6 + 2 * a);
        else if (up == CODE_HIGHER)
          mask |= 1u << (2 * a);
        if (idx[a] > 0) {
          const unsigned down = (x->face[c - cs[a]] >> (2 * a)) & 3u; /* this cell higher */
          if (down == CODE_HIGHER)
            ++deg, mask |= 2u << (6 + 2 * a);
          else if (down == CODE_LOWER)
            mask |= 2u << (2 * a);
        }
      }
      x->mask[c] = (uint16_t)mask;
      x->indeg[c] = deg;
      edges += deg;
    }
  }
  x->counts[thread].edges = edges;
}

/* Farthest-first measure of a cell: eye depth of its centroid (parallel) or its squared
 * distance to the eye (perspective), both times 8 or 64; a non-finite one sorts nearest. */
static double cell_key(const block_ctx *x, int64_t c) {
  const int64_t i = c % x->n[0], j = (c / x->n[0]) % x->n[1], k = c / (x->n[0] * x->n[1]);
  const int64_t p = i * x->ps[0] + j * x->ps[1] + k * x->ps[2];
  double s[3] = {0, 0, 0};
  for (int v = 0; v < 8; ++v) {
    const double *e =
        x->eye + 3 * (p + (v & 1) * x->ps[0] + ((v >> 1) & 1) * x->ps[1] + (v >> 2) * x->ps[2]);
    for (int a = 0; a < 3; ++a) s[a] += e[a];
  }
  const double key = x->view->parallel ? s[2] : s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  return isfinite(key) ? key : -HUGE_VAL;
}

/* ------------------------------------------------------------ cell priorities */

/* A cell with its priority: pending area first (smallest), then centroid (farthest), then
 * index (lowest), a total order, so every sort and heap here is deterministic. */
typedef struct cell_prio {
  double pend, depth;
  int64_t cell;
} cell_prio;

static int before(const cell_prio *a, const cell_prio *b) {
  if (a->pend != b->pend) return a->pend < b->pend;
  if (a->depth != b->depth) return a->depth > b->depth;
  return a->cell < b->cell;
}

static int cmp_prio(const void *pa, const void *pb) {
  const cell_prio *a = (const cell_prio *)pa, *b = (const cell_prio *)pb;
  return before(a, b) ? -1 : before(b, a) ? 1 : 0;
}

static void heap_push(cell_prio *h, int64_t *n, cell_prio k) {
  int64_t i = (*n)++;
  while (i > 0 && before(&k, &h[(i - 1) / 2])) {
    h[i] = h[(i - 1) / 2];
    i = (i - 1) / 2;
  }
  h[i] = k;
}

static cell_prio heap_pop(cell_prio *h, int64_t *n) {
  const cell_prio top = h[0], last = h[--*n];
  int64_t i = 0;
  for (;;) {
    int64_t c = 2 * i + 1;
    if (c >= *n) break;
    if (c + 1 < *n && before(&h[c + 1], &h[c])) ++c;
    if (!before(&h[c], &last)) break;
    h[i] = h[c];
    i = c;
  }
  if (*n > 0) h[i] = last;
  return top;
}

/* ------------------------------------------------------------ the FIFO sort */

/* The most cells any graph reports in front of or behind one cell (6 for a block). */
#define GRAPH_MAX_DEGREE 64

/*
 * A visibility graph for kahn(). indeg[c] counts the cells behind c (it is used up).
 * fronts() and behinds() write the cells in front of / behind c (at most
 * GRAPH_MAX_DEGREE) and return the count, and when w is not NULL the weight of each edge
 * (what misordering it costs, >= 0); depth() is the farthest-first measure. pend has room
 * for ncells entries and heap for 2 ncells. A multiblock graph numbers cells block after
 * block and adds the edges of matched block faces in these callbacks and indeg.
 */
typedef struct graph {
  int64_t ncells;
  uint32_t *indeg;
  int (*fronts)(int64_t out[GRAPH_MAX_DEGREE], double *w, const struct graph *g, int64_t cell);
  int (*behinds)(int64_t out[GRAPH_MAX_DEGREE], double *w, const struct graph *g, int64_t cell);
  double (*depth)(const struct graph *g, int64_t cell);
  const void *user;
  double *pend;
  cell_prio *heap;
  int farthest; /* break cycles at the farthest cell, ignoring the weights */
} graph;

#define QUEUED 0x80000000u

/* Refills the heap with every waiting cell at its current pending weight. */
static void heap_rebuild(const graph *g, int64_t *nheap) {
  *nheap = 0;
  for (int64_t c = 0; c < g->ncells; ++c)
    if (!(g->indeg[c] & QUEUED)) {
      const cell_prio k = {g->pend[c], g->depth(g, c), c};
      heap_push(g->heap, nheap, k);
    }
}

/*
 * Kahn's sort with the output as the FIFO: order[head..tail) is the queue, and the tail
 * at the moment a layer starts being popped is its token.
 * Cycles. When the queue runs dry with cells left, one waiting cell is forced out: the one
 * whose pending edges (from cells behind it not yet emitted) weigh least in all, ties to
 * the farthest centroid, then the lowest index (g->farthest: the farthest, ignoring the
 * weights). Nothing of this runs before the first cycle. Then the pending weights of the
 * waiting cells are summed once, and from there on every edge resolved lowers its front
 * cell's weight and pushes a fresh heap entry; an entry whose weight is no longer the
 * cell's is stale and skipped. A full heap (2 ncells) is rebuilt from the waiting cells,
 * after at least ncells pushes, so the whole is O(E log n) after the first cycle and O(n)
 * without one. Returns PHX_OK or PHX_E_RANGE (layer_end too small; everything else
 * complete).
 */
static int kahn(int64_t *order, int64_t *layer_end, size_t max_layers, int64_t *layers_out,
                int64_t *cycles_out, const graph *g) {
  const int64_t n = g->ncells;
  uint32_t *deg = g->indeg;
  int64_t head = 0, tail = 0, layers = 0, cycles = 0, nheap = 0, scan = 0;
  int weighing = 0; /* set at the first cycle */
  for (int64_t c = 0; c < n; ++c)
    if (deg[c] == 0) {
      deg[c] = QUEUED;
      order[tail++] = c;
    }
  int64_t buf[GRAPH_MAX_DEGREE];
  double w[GRAPH_MAX_DEGREE];
  while (head < n) {
    if (head == tail) {
      if (!weighing) {
        weighing = 1;
        for (int64_t c = 0; c < n; ++c) {
          g->pend[c] = 0;
          if ((deg[c] & QUEUED) || g->farthest) continue;
          const int m = g->behinds(buf, w, g, c);
          for (int f = 0; f < m; ++f)
            if (!(deg[buf[f]] & QUEUED)) g->pend[c] += w[f];
        }
        heap_rebuild(g, &nheap);
      }
      int64_t c = -1;
      while (nheap > 0 && c < 0) {
        const cell_prio k = heap_pop(g->heap, &nheap);
        if (!(deg[k.cell] & QUEUED) && k.pend == g->pend[k.cell]) c = k.cell;
      }
      /* Every waiting cell has a current entry, so this never runs; it only guarantees
       * that the order is complete whatever the weights (a monotone cursor: O(n)). */
      while (c < 0 && scan < n) {
        if (!(deg[scan] & QUEUED)) c = scan;
        ++scan;
      }
      if (c < 0) break; /* unreachable: head < n means a cell is waiting */
      deg[c] = QUEUED;
      order[tail++] = c;
      ++cycles;
    }
    const int64_t stop = tail;
    const int weigh = weighing && !g->farthest;
    while (head < stop) {
      const int64_t c = order[head++];
      const int m = g->fronts(buf, weigh ? w : NULL, g, c);
      for (int f = 0; f < m; ++f) {
        const int64_t nb = buf[f];
        uint32_t d = deg[nb];
        if (d & QUEUED) continue; /* a cell forced out of a cycle */
        if (--d == 0) {
          d = QUEUED;
          order[tail++] = nb;
        } else if (weigh) {
          g->pend[nb] -= w[f];
          if (nheap == 2 * n) heap_rebuild(g, &nheap);
          const cell_prio k = {g->pend[nb], g->depth(g, nb), nb};
          heap_push(g->heap, &nheap, k);
        }
        deg[nb] = d;
      }
    }
    if (layer_end && (size_t)layers < max_layers) layer_end[layers] = stop;
    ++layers;
  }
  *layers_out = layers;
  *cycles_out = cycles;
  return (layer_end && (size_t)layers > max_layers) ? PHX_E_RANGE : PHX_OK;
}

/* The neighbours of c across its faces whose bit is set in mask bits [shift, shift + 6),
 * with the faces' weights when w is not NULL. */
static int block_neighbours(int64_t out[GRAPH_MAX_DEGREE], double *w, const block_ctx *x, int64_t c,
                            int shift) {
  const unsigned m = (unsigned)x->mask[c] >> shift;
  int n = 0;
  if (!(m & 63u)) return 0;
  const int64_t i = c % x->n[0], j = (c / x->n[0]) % x->n[1], k = c / (x->n[0] * x->n[1]);
  const int64_t p = i * x->ps[0] + j * x->ps[1] + k * x->ps[2];
  for (int a = 0; a < 3; ++a) {
    const int64_t sb = x->ps[(a + 1) % 3], sc = x->ps[(a + 2) % 3];
    if (m & (1u << (2 * a))) { /* the +a face: its lowest point is p + ps[a] */
      if (w) w[n] = face_weight(x, p + x->ps[a], sb, sc);
      out[n++] = c + x->cs[a];
    }
    if (m & (2u << (2 * a))) { /* the -a face: its lowest point is p */
      if (w) w[n] = face_weight(x, p, sb, sc);
      out[n++] = c - x->cs[a];
    }
  }
  return n;
}

static int block_fronts(int64_t out[GRAPH_MAX_DEGREE], double *w, const graph *g, int64_t c) {
  const block_ctx *x = (const block_ctx *)g->user;
  const unsigned m = x->mask[c] & 63u;
  if (!w) { /* the hot path: no division, no geometry */
    int n = 0;
    for (int a = 0; a < 3; ++a) {
      if (m & (1u << (2 * a))) out[n++] = c + x->cs[a];
      if (m & (2u << (2 * a))) out[n++] = c - x->cs[a];
    }
    return n;
  }
  return block_neighbours(out, w, x, c, 0);
}

static int block_behinds(int64_t out[GRAPH_MAX_DEGREE], double *w, const graph *g, int64_t c) {
  return block_neighbours(out, w, (const block_ctx *)g->user, c, 6);
}

static double block_depth(const graph *g, int64_t c) {
  return cell_key((const block_ctx *)g->user, c);
}

/* CENTROID mode: every cell's measure, farthest first once sorted. */
typedef struct key_ctx {
  const block_ctx *x;
  cell_prio *keys;
} key_ctx;

static void key_range(void *vctx, int thread, int64_t begin, int64_t end) {
  key_ctx *kc = (key_ctx *)vctx;
  (void)thread;
  for (int64_t c = begin; c < end; ++c) {
    kc->keys[c].pend = 0;
    kc->keys[c].depth = cell_key(kc->x, c);
    kc->keys[c].cell = c;
  }
}

/* --------------------------------------------------------------- the entry */

static size_t align64(size_t n) { return (n + 63) & ~(size_t)63; }

/* Cells and points of a block, or 0 when its dims are unusable. */
static int64_t block_size(int64_t *npoints, const phx_block *b) {
  if (!b) return 0;
  for (int a = 0; a < 3; ++a)
    if (b->dims[a] < 2 || b->dims[a] > INT32_MAX) return 0;
  const int64_t c01 = (b->dims[0] - 1) * (b->dims[1] - 1);
  if (c01 > INT_MAX / (b->dims[2] - 1)) return 0;
  *npoints = b->dims[0] * b->dims[1] * b->dims[2];
  return c01 * (b->dims[2] - 1);
}

static phx_sort_mode mode_of(const phx_sort_desc *desc) {
  const phx_sort_mode m = desc ? desc->mode : PHX_SORT_AUTO;
  return m == PHX_SORT_AUTO ? PHX_SORT_MPVO : m;
}

size_t phx_sort_scratch_bytes(const phx_block *block, const phx_sort_desc *desc) {
  int64_t np = 0;
  const int64_t nc = block_size(&np, block);
  const phx_sort_mode mode = mode_of(desc);
  if (nc <= 0 || mode == PHX_SORT_NONE || (int)mode < 0 || mode > PHX_SORT_MPVO) return 0;
  const size_t cells = (size_t)nc;
  size_t bytes = align64((size_t)np * 3 * sizeof(double));
  if (mode == PHX_SORT_CENTROID) return bytes + align64(cells * sizeof(cell_prio));
  return bytes + align64(2 * cells * sizeof(cell_prio)) + align64(cells * sizeof(double)) +
         align64(cells * sizeof(uint32_t)) + align64(cells * sizeof(uint16_t)) + align64(cells);
}

static int view_ok(const phx_view *v) {
  const double *f[4] = {v->eye, v->right, v->up, v->forward};
  for (int i = 0; i < 4; ++i)
    for (int a = 0; a < 3; ++a)
      if (!isfinite(f[i][a])) return 0;
  return 1;
}

/* Carves n bytes (rounded up to 64) off the scratch. */
static void *carve(char **at, size_t n) {
  void *p = *at;
  *at += align64(n);
  return p;
}

int phx_sort_block(int64_t *order, size_t order_count, int64_t *layer_end, size_t max_layers,
                   phx_sort_stats *stats, const phx_block *block, const phx_view *view,
                   const phx_sort_desc *desc) {
  const double t0 = now_seconds();
  if (!order || !block || !block->xyz || !view || !view_ok(view)) return PHX_E_INVALID;
  const phx_sort_mode mode = mode_of(desc);
  if ((int)mode < 0 || mode > PHX_SORT_MPVO || (desc && desc->threads < 0)) return PHX_E_INVALID;
  const phx_sort_cycles breaking = desc ? desc->cycles : PHX_SORT_CYCLES_AREA;
  if ((int)breaking < 0 || breaking > PHX_SORT_CYCLES_FARTHEST) return PHX_E_INVALID;
  int64_t np = 0;
  const int64_t nc = block_size(&np, block);
  if (nc <= 0) return PHX_E_INVALID;
  if (order_count < (size_t)nc) return PHX_E_RANGE;
  int threads = desc && desc->threads > 0 ? desc->threads : 1;
  if (threads > MAX_THREADS) threads = MAX_THREADS;

  phx_sort_stats st;
  memset(&st, 0, sizeof st);
  st.cells = nc;
  int status = PHX_OK;
  if (mode == PHX_SORT_NONE) {
    for (int64_t c = 0; c < nc; ++c) order[c] = c;
  } else {
    const size_t need = phx_sort_scratch_bytes(block, desc);
    const int own = !(desc && desc->scratch && desc->scratch_bytes >= need);
    char *mem = own ? (char *)malloc(need) : (char *)desc->scratch;
    block_ctx *x = (block_ctx *)calloc(1, sizeof *x);
    if (!mem || !x) {
      if (own) free(mem);
      free(x);
      return PHX_E_NOMEM;
    }
    x->block = block;
    x->view = view;
    x->ncells = nc;
    x->npoints = np;
    for (int a = 0; a < 3; ++a) x->n[a] = block->dims[a] - 1;
    x->ps[0] = 1;
    x->ps[1] = block->dims[0];
    x->ps[2] = block->dims[0] * block->dims[1];
    x->cs[0] = 1;
    x->cs[1] = x->n[0];
    x->cs[2] = x->n[0] * x->n[1];
    char *at = mem;
    const size_t cells = (size_t)nc;
    x->eye = (double *)carve(&at, (size_t)np * 3 * sizeof(double));
    parallel_for(project_range, x, threads, np, 1);
    const int64_t rows = x->n[1] * x->n[2];
    if (mode == PHX_SORT_CENTROID) {
      key_ctx kc = {x, (cell_prio *)carve(&at, cells * sizeof(cell_prio))};
      parallel_for(key_range, &kc, threads, nc, 1);
      qsort(kc.keys, cells, sizeof *kc.keys, cmp_prio);
      for (int64_t c = 0; c < nc; ++c) order[c] = kc.keys[c].cell;
    } else {
      graph g;
      g.heap = (cell_prio *)carve(&at, 2 * cells * sizeof(cell_prio));
      g.pend = (double *)carve(&at, cells * sizeof(double));
      x->indeg = (uint32_t *)carve(&at, cells * sizeof(uint32_t));
      x->mask = (uint16_t *)carve(&at, cells * sizeof(uint16_t));
      x->face = (uint8_t *)carve(&at, cells);
      const int used = parallel_for(face_range, x, threads, rows, x->n[0]);
      for (int t = 0; t < used; ++t) {
        st.edge_on_faces += x->counts[t].edge_on;
        st.skipped_faces += x->counts[t].skipped;
        st.exact_faces += x->counts[t].exact;
        st.folded_faces += x->counts[t].folded;
      }
      const int used2 = parallel_for(degree_range, x, threads, rows, x->n[0]);
      for (int t = 0; t < used2; ++t) st.edges += x->counts[t].edges;
      st.faces = x->n[1] * x->n[2] * (x->n[0] - 1) + x->n[2] * x->n[0] * (x->n[1] - 1) +
                 x->n[0] * x->n[1] * (x->n[2] - 1);
      g.ncells = nc;
      g.indeg = x->indeg;
      g.fronts = block_fronts;
      g.behinds = block_behinds;
      g.depth = block_depth;
      g.user = x;
      g.farthest = breaking == PHX_SORT_CYCLES_FARTHEST;
      status = kahn(order, layer_end, max_layers, &st.layers, &st.cycles_broken, &g);
    }
    if (own) free(mem);
    free(x);
  }
  st.seconds = now_seconds() - t0;
  if (stats) *stats = st;
  return status == PHX_OK ? (int)nc : status;
}
