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
 * Compile without floating-point contraction where it matters: phx_two_sum needs each sum
 * rounded once (no products, so contraction cannot touch it), phx_two_prod uses fma on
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

/* ----------------------------------------------------------- eye coordinates */

/* (p - eye) . (right, up, forward), rounded once per point so that every face sharing the
 * point sees bitwise the same value; flushed to 0 below EYE_MIN, NaN when out of range. */
static void to_eye(double o[3], const phx_view *v, const double p[3]) {
  double e[3];
  phx_eye_of(e, v, p);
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

/* Adds s * a * b * c exactly (four doubles; exact for factors in the eye range). */
static int grow_triple(double *e, int n, double a, double b, double c) {
  double p, q, r[4];
  phx_two_prod(a, b, &p, &q);
  phx_two_prod(p, c, &r[0], &r[1]);
  phx_two_prod(q, c, &r[2], &r[3]);
  for (int k = 0; k < 4; ++k) n = phx_grow_expansion(e, n, r[k]);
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
    phx_two_prod(f[i][0], f[i][1], &hi, &lo);
    n = phx_grow_expansion(e, n, lo);
    n = phx_grow_expansion(e, n, hi);
  }
  return phx_expansion_sign(e, n);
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
  return phx_expansion_sign(e, n);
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
  int64_t edge_on, skipped, exact, folded, edges, propagated;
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
  double *eye;         /* 3 per point */
  uint8_t *face;       /* per cell: bits 2a..2a+1, the code of its +a face */
  uint16_t *mask;      /* per cell: bit 2a: the +a neighbour is in front, 2a+1: the -a one;
                        * bits 6 + 2a, 7 + 2a: the same neighbours are behind */
  uint32_t *indeg;     /* per cell: neighbours behind it */
  face_counts *counts; /* MAX_THREADS, one per share of a pass (shared by the blocks) */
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

/* At most this many planes are walked, on each side of a face, looking for a
 * non-degenerate neighbour (propagated_hand). */
#define PROPAGATE_MAX 16

/*
 * Williams 1992's propagation, for a face of nonzero area N whose two cells gave no hand
 * (the plain sum was 0): which way N points, from the cells alone. Side by side, the
 * nearest plane of points (along the face's axis, sa its point stride; up to PROPAGATE_MAX
 * away, within the block: below planes 0 .. ka - 1, above ka + 1 .. na) that is off the
 * face's plane, as seen along N, tells which way the grid goes there: a degenerate cell
 * (zero thickness, its centroid on the plane) takes the direction of its non-degenerate
 * neighbour. Returns +1 when N points into the higher side, -1 into the lower one, 0 when
 * neither side tells or the two disagree (tangled cells). Plain floating point.
 */
static int propagated_hand(const double *const P[4], const double N[3], int64_t sa, int64_t ka,
                           int64_t na) {
  int sg[2] = {0, 0};
  for (int up = 0; up < 2; ++up) {
    const int64_t room = up ? na - ka : ka;
    for (int64_t m = 1; m <= room && m <= PROPAGATE_MAX; ++m) {
      const int64_t off = (up ? m : -m) * 3 * sa; /* eye doubles to the plane m away */
      double d = 0;
      for (int v = 0; v < 4; ++v)
        for (int a = 0; a < 3; ++a) d += N[a] * (P[v][off + a] - P[v][a]);
      if (d != d) break; /* a point not finite */
      if (d != 0) {
        sg[up] = (d > 0) == (up == 1) ? 1 : -1;
        break;
      }
    }
  }
  if (sg[0] && sg[1]) return sg[0] == sg[1] ? sg[0] : 0;
  return sg[0] + sg[1];
}

/*
 * The code of the face whose lowest point is q (the +a face of the cell below it; b and
 * c are the next axes cyclically, sa, sb, sc their point strides; ka the face's plane
 * index along a, na the cells along a).
 */
static unsigned face_code(const block_ctx *x, int64_t q, int64_t sa, int64_t sb, int64_t sc,
                          int64_t ka, int64_t na, face_counts *k) {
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
  double hand = N[0] * dir[0] + N[1] * dir[1] + N[2] * dir[2];
  if (!(hand > 0) && !(hand < 0)) { /* zero area, a degenerate pair, or a NaN point */
    const int finite = isfinite(N[0]) && isfinite(N[1]) && isfinite(N[2]) && all_finite(P);
    const int h = finite && (N[0] != 0 || N[1] != 0 || N[2] != 0)
                      ? propagated_hand(P, N, sa, ka, na)
                      : 0;
    if (h == 0) {
      ++k->skipped;
      return 0;
    }
    hand = h;
    ++k->propagated;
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
static double quad_weight_raw(const double *const P[4], int parallel) {
  const double *A = P[0], *B = P[1], *C = P[2], *D = P[3];
  if (parallel) return fabs((C[0] - A[0]) * (D[1] - B[1]) - (C[1] - A[1]) * (D[0] - B[0]));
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
 * make every heap entry look stale). P: the face's eye points, P[0]-P[2] its diagonal. */
static double quad_weight(const double *const P[4], int parallel) {
  const double w = quad_weight_raw(P, parallel);
  return w >= 0 && w <= 1e300 ? w : w > 1e300 ? 1e300 : 0;
}

static double face_weight(const block_ctx *x, int64_t q, int64_t sb, int64_t sc) {
  const double *P[4];
  face_points(P, x, q, sb, sc);
  return quad_weight(P, x->view->parallel);
}

static void face_range(void *vctx, int thread, int64_t begin, int64_t end) {
  block_ctx *x = (block_ctx *)vctx;
  face_counts k = {0, 0, 0, 0, 0, 0};
  const int64_t ni = x->n[0], nj = x->n[1], nk = x->n[2];
  const int64_t *ps = x->ps;
  for (int64_t r = begin; r < end; ++r) {
    const int64_t j = r % nj, kk = r / nj;
    const int64_t p0 = ps[1] * j + ps[2] * kk;
    uint8_t *face = x->face + ni * r;
    for (int64_t i = 0; i < ni; ++i) {
      const int64_t p = p0 + i;
      unsigned code = 0;
      if (i + 1 < ni) code |= face_code(x, p + ps[0], ps[0], ps[1], ps[2], i + 1, ni, &k);
      if (j + 1 < nj) code |= face_code(x, p + ps[1], ps[1], ps[2], ps[0], j + 1, nj, &k) << 2;
      if (kk + 1 < nk)
        code |= face_code(x, p + ps[2], ps[2], ps[0], ps[1], kk + 1, nk, &k) << 4;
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
  /* Room for the neighbours (and weights) of one cell when a graph can report more than
   * GRAPH_MAX_DEGREE (the A-buffer's edges); NULL: kahn's own GRAPH_MAX_DEGREE. */
  int64_t *buf;
  double *wbuf;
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
  int64_t own_buf[GRAPH_MAX_DEGREE];
  double own_w[GRAPH_MAX_DEGREE];
  int64_t *const buf = g->buf ? g->buf : own_buf;
  double *const w = g->wbuf ? g->wbuf : own_w;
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

static int block_fronts_of(int64_t out[GRAPH_MAX_DEGREE], double *w, const block_ctx *x,
                           int64_t c) {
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

static int block_fronts(int64_t out[GRAPH_MAX_DEGREE], double *w, const graph *g, int64_t c) {
  return block_fronts_of(out, w, (const block_ctx *)g->user, c);
}

static int block_behinds(int64_t out[GRAPH_MAX_DEGREE], double *w, const graph *g, int64_t c) {
  return block_neighbours(out, w, (const block_ctx *)g->user, c, 6);
}

static double block_depth(const graph *g, int64_t c) {
  return cell_key((const block_ctx *)g->user, c);
}

/* ------------------------------------------------------------ multiblock */

/*
 * Block-boundary faces. A boundary face is named by id = 6 * (global cell) + side, side
 * 2a for the cell's -a face and 2a + 1 for its +a face; its corners are taken in the
 * block's own order q, q + sb, q + sb + sc, q + sc (q its lowest local index, so q-q+sb+sc
 * is the diagonal through its lowest global id, as everywhere in the core). Faces are
 * matched by their corners' world coordinates: a hash of the 4 corners' bits that does not
 * depend on their order (so any cyclic order and either orientation hash alike), then an
 * exact comparison of the two corner cycles up to rotation and reflection.
 */
#define MASK_LINKED (1u << 12) /* mask bit: the cell has edges across matched faces */

typedef struct bface {
  uint64_t hash;
  int64_t id; /* negative (~id) once matched, SLOT_EMPTY for a free slot */
} bface;

/* One end of an edge across a matched face: other is in front of cell (front = 1) or
 * behind it; face is the id of the matched face in the lower-numbered block, which gives
 * the edge's points, or (EXACT) minus the number of A-buffer pixels that saw an edge of
 * the A-buffer. Sorted by (cell, other). */
typedef struct link {
  int64_t cell, other, face;
  int64_t front;
} link;

typedef struct multi_ctx {
  const phx_view *view;
  size_t nblocks;
  const block_ctx *bx;
  const int64_t *first; /* nblocks + 1: each block's first global cell */
  const link *links;
  int64_t nlinks;
  double pixel_weight; /* EXACT: the weight of one A-buffer pixel's sighting of an edge */
} multi_ctx;

/* The block holding global cell c: the last b with first[b] <= c. */
static size_t block_of(const int64_t *first, size_t nblocks, int64_t c) {
  size_t lo = 0, len = nblocks; /* first[lo] <= c < first[lo + len] */
  /* Without branches on the data: the FIFO order hops between blocks. */
  while (len > 1) {
    const size_t half = len / 2;
    lo = first[lo + half] <= c ? lo + half : lo;
    len -= half;
  }
  return lo;
}

/* The local point indices of a boundary face of local cell c (side as above), in the
 * block's order, [0]-[2] being the diagonal. */
static void face_corners(int64_t pt[4], const block_ctx *x, int64_t c, int side) {
  const int a = side >> 1;
  const int64_t i = c % x->n[0], j = (c / x->n[0]) % x->n[1], k = c / (x->n[0] * x->n[1]);
  const int64_t q = i * x->ps[0] + j * x->ps[1] + k * x->ps[2] + ((side & 1) ? x->ps[a] : 0);
  const int64_t sb = x->ps[(a + 1) % 3], sc = x->ps[(a + 2) % 3];
  pt[0] = q;
  pt[1] = q + sb;
  pt[2] = q + sb + sc;
  pt[3] = q + sc;
}

/* A hash of one finite point's coordinates (-0 as +0: they compare equal). */
static uint64_t point_hash(const double *p) {
  uint64_t h = 0x243f6a8885a308d3ull;
  for (int a = 0; a < 3; ++a) {
    const double d = p[a] + 0.0;
    uint64_t bits;
    memcpy(&bits, &d, sizeof bits);
    h = (h ^ bits) * 0x9e3779b97f4a7c15ull;
    h ^= h >> 32;
  }
  return h;
}

/* The hash of a face's corner set: the sum of its corners' hashes, so that any cyclic
 * order and either orientation hash alike; 0 (and *ok = 0) when a corner is not finite. */
static uint64_t face_hash(int *ok, const double *const W[4]) {
  uint64_t h = 0;
  for (int v = 0; v < 4; ++v) {
    if (!isfinite(W[v][0]) || !isfinite(W[v][1]) || !isfinite(W[v][2])) {
      *ok = 0;
      return 0;
    }
    h += point_hash(W[v]);
  }
  h ^= h >> 33; /* a final mix, so that the low bits index the table well */
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  *ok = 1;
  return h;
}

static int same_point(const double *a, const double *b) {
  return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* Whether two faces' corner cycles are equal up to rotation and reflection. */
static int same_quad(const double *const A[4], const double *const B[4]) {
  for (int r = 0; r < 4; ++r)
    for (int d = -1; d <= 1; d += 2) {
      int v = 0;
      while (v < 4 && same_point(A[v], B[(r + d * v + 8) % 4])) ++v;
      if (v == 4) return 1;
    }
  return 0;
}

static int cmp_link(const void *pa, const void *pb) {
  const link *a = (const link *)pa, *b = (const link *)pb;
  if (a->cell != b->cell) return a->cell < b->cell ? -1 : 1;
  return (a->other > b->other) - (a->other < b->other);
}

/* World and eye points of boundary face id. */
static void face_of_id(const double *W[4], const double *E[4], const block_ctx *bx,
                       const int64_t *first, size_t nblocks, int64_t id, size_t *block,
                       int64_t *local) {
  const int64_t g = id / 6;
  const size_t b = block_of(first, nblocks, g);
  const block_ctx *x = &bx[b];
  int64_t pt[4];
  face_corners(pt, x, g - first[b], (int)(id % 6));
  for (int v = 0; v < 4; ++v) {
    if (W) W[v] = x->block->xyz + 3 * pt[v];
    if (E) E[v] = x->eye + 3 * pt[v];
  }
  if (block) *block = b;
  if (local) *local = g - first[b];
}

/* The sum of the eye points of a cell's face opposite its boundary face pt (side as
 * above): 4 times the centroid of that face, which, less the same of the cell across,
 * points from one cell to the other like their centroids do. */
static void far_sum(double s[3], const block_ctx *x, const int64_t pt[4], int side) {
  const int a = side >> 1;
  const int64_t off = (side & 1) ? -x->ps[a] : x->ps[a];
  s[0] = s[1] = s[2] = 0;
  for (int v = 0; v < 4; ++v) {
    const double *e = x->eye + 3 * (pt[v] + off);
    for (int t = 0; t < 3; ++t) s[t] += e[t];
  }
}

/*
 * The edge across a matched pair (face fa of the lower-numbered block, fb): decided on fa's
 * eye points with fa's diagonal, exactly like an interior face (face_code), the hand by
 * ca and cb, sums of points of the two cells (far_sum). Returns 1 when fa's cell is in
 * front, 2 when fb's is, 0 for no edge (counted in k).
 */
static unsigned matched_code(const double *const P[4], const double ca[3], const double cb[3],
                             int parallel, face_counts *k) {
  const double *A = P[0], *B = P[1], *C = P[2], *D = P[3];
  const double g0 = C[0] - A[0], g1 = C[1] - A[1], g2 = C[2] - A[2];
  const double h0 = D[0] - B[0], h1 = D[1] - B[1], h2 = D[2] - B[2];
  const double N[3] = {g1 * h2 - g2 * h1, g2 * h0 - g0 * h2, g0 * h1 - g1 * h0};
  const double hand = N[0] * (cb[0] - ca[0]) + N[1] * (cb[1] - ca[1]) + N[2] * (cb[2] - ca[2]);
  if (!(hand > 0) && !(hand < 0)) {
    ++k->skipped;
    return 0;
  }
  int folded;
  const int s = parallel ? side_parallel(A, B, C, D, &folded, &k->exact)
                         : side_perspective(A, B, C, D, &folded, &k->exact);
  if (s == 0) {
    ++k->edge_on;
    return 0;
  }
  ++k->edges;
  k->folded += folded;
  return (s > 0) == (hand > 0) ? CODE_LOWER : CODE_HIGHER;
}

/* Slots of the matching hash table for nbound boundary faces: a power of two, at least
 * twice as many (0 when that overflows). */
static size_t table_slots(int64_t nbound) {
  size_t n = 16;
  while (n < 2 * (size_t)nbound) {
    if (n > SIZE_MAX / 4 / sizeof(bface)) return 0;
    n *= 2;
  }
  return n;
}

#define SLOT_EMPTY INT64_MIN

/*
 * Matches the boundary faces of every block and adds an edge for each matched pair: indeg
 * and MASK_LINKED of its cells, two links (room for 2 a pair). The faces are taken block
 * by block, side by side, cell by cell; each one either pairs with the first unmatched face
 * of another block already in the table (open addressing on the corner hash, linear
 * probing over nslots, a power of two) that has the same corners, or goes into the table.
 * Returns the number of links; *matched and the counts k are set.
 */
static int64_t match_faces(int64_t *matched, face_counts *k, link *links, bface *table,
                           size_t nslots, block_ctx *bx, const int64_t *first, size_t nblocks,
                           int parallel) {
  for (size_t t = 0; t < nslots; ++t) table[t].id = SLOT_EMPTY;
  int64_t nl = 0, m = 0;
  for (size_t b = 0; b < nblocks; ++b) {
    block_ctx *x = &bx[b];
    for (int side = 0; side < 6; ++side) {
      const int a = side >> 1, u = (a + 1) % 3, w = (a + 2) % 3;
      const int64_t at = (side & 1) ? x->n[a] - 1 : 0;
      for (int64_t iw = 0; iw < x->n[w]; ++iw)
        for (int64_t iu = 0; iu < x->n[u]; ++iu) {
          int64_t idx[3];
          idx[a] = at;
          idx[u] = iu;
          idx[w] = iw;
          const int64_t c = idx[0] + x->n[0] * (idx[1] + x->n[1] * idx[2]);
          /* face_corners without its divisions */
          const int64_t q = idx[0] * x->ps[0] + idx[1] * x->ps[1] + idx[2] * x->ps[2] +
                            ((side & 1) ? x->ps[a] : 0);
          const int64_t sb = x->ps[u], sc = x->ps[w];
          const double *const xyz = x->block->xyz;
          const double *W[4] = {xyz + 3 * q, xyz + 3 * (q + sb), xyz + 3 * (q + sb + sc),
                                xyz + 3 * (q + sc)};
          int ok;
          const uint64_t h = face_hash(&ok, W);
          if (!ok) continue; /* a corner not finite: exterior */
          size_t slot = (size_t)h & (nslots - 1);
          int paired = 0;
          for (; table[slot].id != SLOT_EMPTY; slot = (slot + 1) & (nslots - 1)) {
            const int64_t id = table[slot].id;
            if (table[slot].hash != h || id < 0) continue;
            const size_t ba = block_of(first, nblocks, id / 6);
            if (ba == b) continue;
            const int64_t la = id / 6 - first[ba];
            int64_t pa[4];
            face_corners(pa, &bx[ba], la, (int)(id % 6));
            const double *WA[4], *EA[4];
            for (int v = 0; v < 4; ++v) {
              WA[v] = bx[ba].block->xyz + 3 * pa[v];
              EA[v] = bx[ba].eye + 3 * pa[v];
            }
            if (!same_quad(WA, W)) continue;
            /* A pair; ba < b, the table holding earlier blocks' faces. */
            ++m;
            const int64_t pb[4] = {q, q + sb, q + sb + sc, q + sc};
            double ca[3], cb[3];
            far_sum(ca, &bx[ba], pa, (int)(id % 6));
            far_sum(cb, x, pb, side);
            const unsigned code = matched_code(EA, ca, cb, parallel, k);
            if (code) {
              const int64_t ga = first[ba] + la, gb = first[b] + c;
              const int lower_front = code == CODE_LOWER;
              block_ctx *xf = lower_front ? &bx[ba] : x, *xk = lower_front ? x : &bx[ba];
              const int64_t lf = lower_front ? la : c, lk = lower_front ? c : la;
              const int64_t front = lower_front ? ga : gb, back = lower_front ? gb : ga;
              ++xf->indeg[lf];
              xf->mask[lf] = (uint16_t)(xf->mask[lf] | MASK_LINKED);
              xk->mask[lk] = (uint16_t)(xk->mask[lk] | MASK_LINKED);
              const link l1 = {back, front, id, 1}, l2 = {front, back, id, 0};
              links[nl++] = l1;
              links[nl++] = l2;
            }
            table[slot].id = ~id;
            paired = 1;
            break;
          }
          if (!paired) {
            table[slot].hash = h;
            table[slot].id = 6 * (first[b] + c) + side;
          }
        }
    }
  }
  qsort(links, (size_t)nl, sizeof *links, cmp_link);
  *matched = m;
  return nl;
}

/*
 * Nearly matching block faces (counted only; they stay exterior). The faces left unmatched
 * in the table, each keyed by its centroid quantised to cells of side 2 tol (tol = 1e-9 of
 * the scene's bounding-box diagonal), sorted by (key, id); each one, in that order, pairs
 * with the lowest-id face still unpaired, of another block, in the 27 cells around its
 * key, whose corner cycle equals its own up to rotation and reflection with every
 * coordinate within tol. O(F log F) for the F unmatched faces.
 */
#define NEAR_REL 1e-9

typedef struct near_face {
  int64_t key[3];
  int64_t id; /* ~id once paired */
} near_face;

static int cmp_near(const void *pa, const void *pb) {
  const near_face *a = (const near_face *)pa, *b = (const near_face *)pb;
  for (int t = 0; t < 3; ++t)
    if (a->key[t] != b->key[t]) return a->key[t] < b->key[t] ? -1 : 1;
  const int64_t ia = a->id < 0 ? ~a->id : a->id, ib = b->id < 0 ? ~b->id : b->id;
  return (ia > ib) - (ia < ib);
}

static int near_quad(const double *const A[4], const double *const B[4], double tol) {
  for (int r = 0; r < 4; ++r)
    for (int d = -1; d <= 1; d += 2) {
      int v = 0;
      for (; v < 4; ++v) {
        const double *p = A[v], *q = B[(r + d * v + 8) % 4];
        if (!(fabs(p[0] - q[0]) <= tol && fabs(p[1] - q[1]) <= tol && fabs(p[2] - q[2]) <= tol))
          break;
      }
      if (v == 4) return 1;
    }
  return 0;
}

/* The first entry of nf[0..n) whose key is not below key (with any id). */
static size_t near_lower(const near_face *nf, size_t n, const int64_t key[3]) {
  size_t lo = 0, hi = n;
  while (lo < hi) {
    const size_t mid = lo + (hi - lo) / 2;
    int less = 0;
    for (int t = 0; t < 3; ++t)
      if (nf[mid].key[t] != key[t]) {
        less = nf[mid].key[t] < key[t];
        break;
      }
    if (less)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

static int64_t near_faces(near_face *nf, const bface *table, size_t nslots, const block_ctx *bx,
                          const int64_t *first, size_t nblocks) {
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (size_t b = 0; b < nblocks; ++b)
    for (int64_t p = 0; p < bx[b].npoints; ++p) {
      const double *w = bx[b].block->xyz + 3 * p;
      if (!isfinite(w[0]) || !isfinite(w[1]) || !isfinite(w[2])) continue;
      for (int a = 0; a < 3; ++a) {
        lo[a] = fmin(lo[a], w[a]);
        hi[a] = fmax(hi[a], w[a]);
      }
    }
  const double e0 = hi[0] - lo[0], e1 = hi[1] - lo[1], e2 = hi[2] - lo[2];
  const double tol = NEAR_REL * sqrt(e0 * e0 + e1 * e1 + e2 * e2);
  if (!(tol > 0) || !isfinite(tol)) return 0;
  const double cell = 2 * tol;
  size_t n = 0;
  for (size_t t = 0; t < nslots; ++t) {
    if (table[t].id < 0) continue; /* free or matched */
    const double *W[4];
    face_of_id(W, NULL, bx, first, nblocks, table[t].id, NULL, NULL);
    near_face f;
    for (int a = 0; a < 3; ++a) {
      const double c = ((W[0][a] - lo[a]) + (W[1][a] - lo[a]) + (W[2][a] - lo[a]) +
                        (W[3][a] - lo[a])) / 4;
      f.key[a] = (int64_t)floor(c / cell);
    }
    f.id = table[t].id;
    nf[n++] = f;
  }
  qsort(nf, n, sizeof *nf, cmp_near);
  int64_t pairs = 0;
  for (size_t i = 0; i < n; ++i) {
    if (nf[i].id < 0) continue;
    const double *WA[4];
    size_t ba;
    face_of_id(WA, NULL, bx, first, nblocks, nf[i].id, &ba, NULL);
    size_t best = n;
    for (int o = 0; o < 27; ++o) {
      const int64_t key[3] = {nf[i].key[0] + o % 3 - 1, nf[i].key[1] + (o / 3) % 3 - 1,
                              nf[i].key[2] + o / 9 - 1};
      for (size_t j = near_lower(nf, n, key);
           j < n && nf[j].key[0] == key[0] && nf[j].key[1] == key[1] && nf[j].key[2] == key[2];
           ++j) {
        if (j == i || nf[j].id < 0 || (best < n && nf[j].id >= nf[best].id)) continue;
        const double *WB[4];
        size_t bb;
        face_of_id(WB, NULL, bx, first, nblocks, nf[j].id, &bb, NULL);
        if (bb != ba && near_quad(WA, WB, tol)) best = j;
      }
    }
    if (best < n) {
      nf[i].id = ~nf[i].id;
      nf[best].id = ~nf[best].id;
      ++pairs;
    }
  }
  return pairs;
}

/* Appends the cells across c's matched faces that are in front of it (want 1) or behind
 * it (want 0), with the faces' weights when w is not NULL. */
static int linked(int64_t *out, double *w, const multi_ctx *mc, int64_t c, int want) {
  int64_t lo = 0, len = mc->nlinks; /* the first link of cell c, branch-free */
  while (len > 1) {
    const int64_t half = len / 2;
    lo = mc->links[lo + half - 1].cell < c ? lo + half : lo;
    len -= half;
  }
  if (len == 1 && mc->links[lo].cell < c) ++lo;
  int n = 0;
  for (int64_t l = lo; l < mc->nlinks && mc->links[l].cell == c; ++l) {
    if (mc->links[l].front != want) continue;
    if (w && mc->links[l].face < 0) {
      w[n] = fmin((double)-mc->links[l].face * mc->pixel_weight, 1e300);
    } else if (w) {
      const double *E[4];
      face_of_id(NULL, E, mc->bx, mc->first, mc->nblocks, mc->links[l].face, NULL, NULL);
      w[n] = quad_weight(E, mc->view->parallel);
    }
    out[n++] = mc->links[l].other;
  }
  return n;
}

static int multi_neighbours(int64_t out[GRAPH_MAX_DEGREE], double *w, const graph *g, int64_t c,
                            int fronts) {
  const multi_ctx *mc = (const multi_ctx *)g->user;
  const size_t b = block_of(mc->first, mc->nblocks, c);
  const block_ctx *x = &mc->bx[b];
  const int64_t local = c - mc->first[b];
  int n = fronts ? block_fronts_of(out, w, x, local) : block_neighbours(out, w, x, local, 6);
  for (int f = 0; f < n; ++f) out[f] += mc->first[b];
  if (x->mask[local] & MASK_LINKED) n += linked(out + n, w ? w + n : NULL, mc, c, fronts);
  return n;
}

static int multi_fronts(int64_t out[GRAPH_MAX_DEGREE], double *w, const graph *g, int64_t c) {
  return multi_neighbours(out, w, g, c, 1);
}

static int multi_behinds(int64_t out[GRAPH_MAX_DEGREE], double *w, const graph *g, int64_t c) {
  return multi_neighbours(out, w, g, c, 0);
}

static double multi_depth(const graph *g, int64_t c) {
  const multi_ctx *mc = (const multi_ctx *)g->user;
  const size_t b = block_of(mc->first, mc->nblocks, c);
  return cell_key(&mc->bx[b], c - mc->first[b]);
}

/* CENTROID mode: every cell's measure, farthest first once sorted. keys and cell numbers
 * start at the block's first global cell. */
typedef struct key_ctx {
  const block_ctx *x;
  cell_prio *keys;
  int64_t base;
} key_ctx;

static void key_range(void *vctx, int thread, int64_t begin, int64_t end) {
  key_ctx *kc = (key_ctx *)vctx;
  (void)thread;
  for (int64_t c = begin; c < end; ++c) {
    kc->keys[c].pend = 0;
    kc->keys[c].depth = cell_key(kc->x, c);
    kc->keys[c].cell = kc->base + c;
  }
}

/* ------------------------------------------------------------ A-buffer (EXACT) */

/*
 * Cook, Max, Silva, Williams 2004: the exterior faces scan-converted into per-pixel lists
 * of (depth, cell, entering / exiting); a ray that exits the mesh and enters it again
 * crosses empty space, and the cell it enters (farther) must be drawn before the one it
 * left. Pixels are phx_raycast_pixel_ray's: pixel (i, j) of a W x H image samples the eye
 * coordinates x = s (2 i + 1 - W) / H, y = s (H - 2 j - 1) / H, s the parallel scale, or
 * the directions x / z, y / z of those values, s the tangent of the half view angle. So
 * the screen of a parallel view is eye (x, y) and that of a perspective one (x / z, y / z).
 */
#define ABUF_DEFAULT 256
#define ABUF_MAX_SIDE 8192
#define ABUF_MAX_PIXELS ((int64_t)1 << 24)
#define ABUF_TIE 1e-9 /* relative depth within which an entry and an exit coincide */

/* The A-buffer size of a desc (0 means the default); 0 when it is out of range. */
static int abuffer_size(int *w, int *h, const phx_sort_desc *desc) {
  int W = desc ? desc->abuffer_width : 0, H = desc ? desc->abuffer_height : 0;
  if (W < 0 || H < 0 || W > ABUF_MAX_SIDE || H > ABUF_MAX_SIDE) return 0;
  if (W == 0) W = ABUF_DEFAULT;
  if (H == 0) H = ABUF_DEFAULT;
  if ((int64_t)W * H > ABUF_MAX_PIXELS) return 0;
  if (w) *w = W;
  if (h) *h = H;
  return 1;
}

typedef struct abuf_entry {
  double depth;  /* eye depth along forward */
  int64_t cell;  /* global */
  int32_t pixel; /* j * width + i */
  int32_t exit;  /* 1: the ray leaves the mesh here, 0: it enters */
} abuf_entry;

typedef struct abuf_edge {
  int64_t behind, front; /* behind < 0: a free slot */
  int64_t pixels;        /* pixels that saw it */
} abuf_edge;

typedef struct abuf {
  int width, height, parallel;
  double scale; /* parallel_scale or tan_half_angle */
  abuf_entry *e;
  size_t n, cap;
  abuf_edge *set; /* open addressing, linear probing, at most half full */
  size_t nset, slots;
  int nomem;
} abuf;

static void abuf_push(abuf *ab, double depth, int64_t cell, int32_t pixel, int exit) {
  if (ab->n == ab->cap) {
    if (ab->nomem) return;
    if (!phx_grow((void **)&ab->e, &ab->cap, ab->n + 1, sizeof *ab->e, 4096)) {
      ab->nomem = 1;
      return;
    }
  }
  abuf_entry *x = &ab->e[ab->n++];
  x->depth = depth;
  x->cell = cell;
  x->pixel = pixel;
  x->exit = exit;
}

/* Twice the signed area of a, b, c in plain floating point (interpolation only). */
static double area2(const double *a, const double *b, const double *c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/*
 * Scan-converts one screen triangle S (depths Z) of a face of cell: hand > 0 when the
 * triangle's own orientation (its normal by the right-hand rule, in eye coordinates) points
 * into the cell. Counter-clockwise on the screen means the normal points along the ray,
 * so the ray enters the mesh exactly when both agree. Coverage by exact signs.
 */
static void abuf_triangle(abuf *ab, const double S[3][2], const double Z[3], int hand,
                          int64_t cell) {
  const int o = phx_orient2d(S[0], S[1], S[2]);
  if (o == 0) return; /* edge-on: no ray crosses it */
  const int exit = (hand > 0) != (o > 0);
  const double *P[3] = {S[0], o > 0 ? S[1] : S[2], o > 0 ? S[2] : S[1]};
  const double z[3] = {Z[0], o > 0 ? Z[1] : Z[2], o > 0 ? Z[2] : Z[1]};
  double lo[2], hi[2];
  for (int a = 0; a < 2; ++a) {
    lo[a] = fmin(P[0][a], fmin(P[1][a], P[2][a]));
    hi[a] = fmax(P[0][a], fmax(P[1][a], P[2][a]));
  }
  const double W = ab->width, H = ab->height, s = ab->scale;
  /* Pixel i's centre is at s (2 i + 1 - W) / H; a margin of one pixel for the rounding. */
  const double fi0 = (lo[0] / s * H + W - 1) / 2 - 1, fi1 = (hi[0] / s * H + W - 1) / 2 + 1;
  const double fj0 = (H - 1 - hi[1] / s * H) / 2 - 1, fj1 = (H - 1 - lo[1] / s * H) / 2 + 1;
  if (!(fi1 >= 0) || !(fi0 <= W - 1) || !(fj1 >= 0) || !(fj0 <= H - 1)) return;
  const int i0 = fi0 > 0 ? (int)fi0 : 0, i1 = fi1 < W - 1 ? (int)fi1 : ab->width - 1;
  const int j0 = fj0 > 0 ? (int)fj0 : 0, j1 = fj1 < H - 1 ? (int)fj1 : ab->height - 1;
  const int own[3] = {phx_owns_edge(P[0], P[1]), phx_owns_edge(P[1], P[2]),
                      phx_owns_edge(P[2], P[0])};
  for (int j = j0; j <= j1; ++j) {
    const double cy = s * ((H - 2.0 * j - 1.0) / H);
    for (int i = i0; i <= i1; ++i) {
      const double c[2] = {s * ((2.0 * i + 1.0 - W) / H), cy};
      int in = 1;
      for (int k = 0; k < 3 && in; ++k) {
        const int sg = phx_orient2d(P[k], P[(k + 1) % 3], c);
        in = sg > 0 || (sg == 0 && own[k]);
      }
      if (!in) continue;
      double w[3], sum = 0;
      for (int k = 0; k < 3; ++k) {
        w[k] = fmax(area2(P[(k + 1) % 3], P[(k + 2) % 3], c), 0.0);
        sum += w[k];
      }
      if (!(sum > 0)) w[0] = w[1] = w[2] = sum = 1;
      double depth;
      if (ab->parallel) {
        depth = (w[0] * z[0] + w[1] * z[1] + w[2] * z[2]) / sum;
      } else { /* 1 / depth is linear on the screen */
        depth = sum / (w[0] / z[0] + w[1] / z[1] + w[2] / z[2]);
      }
      abuf_push(ab, depth, cell, (int32_t)(j * ab->width + i), exit);
    }
  }
}

/* One triangle of an exterior face, in eye coordinates: projected, and in a perspective
 * view first clipped to depths of at least 2^-30 of its largest coordinate. */
static void abuf_eye_triangle(abuf *ab, const double *A, const double *B, const double *C, int hand,
                              int64_t cell) {
  const double *T[3] = {A, B, C};
  double S[3][2], Z[3];
  if (ab->parallel) {
    for (int k = 0; k < 3; ++k) {
      S[k][0] = T[k][0];
      S[k][1] = T[k][1];
      Z[k] = T[k][2];
    }
    abuf_triangle(ab, (const double(*)[2])S, Z, hand, cell);
    return;
  }
  double m = 0;
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) m = fmax(m, fabs(T[k][a]));
  if (!(m > 0)) return;
  const double near = 0x1p-30 * m;
  double Q[4][3];
  int nq = 0;
  for (int k = 0; k < 3; ++k) {
    const double *p = T[k], *q = T[(k + 1) % 3];
    const int pin = p[2] >= near, qin = q[2] >= near;
    if (pin) memcpy(Q[nq++], p, 3 * sizeof(double));
    if (pin != qin) { /* the edge crosses the near plane */
      const double t = (near - p[2]) / (q[2] - p[2]);
      for (int a = 0; a < 2; ++a) Q[nq][a] = p[a] + t * (q[a] - p[a]);
      Q[nq++][2] = near;
    }
  }
  for (int f = 1; f + 1 < nq; ++f) {
    const int v[3] = {0, f, f + 1};
    for (int k = 0; k < 3; ++k) {
      S[k][0] = Q[v[k]][0] / Q[v[k]][2];
      S[k][1] = Q[v[k]][1] / Q[v[k]][2];
      Z[k] = Q[v[k]][2];
    }
    abuf_triangle(ab, (const double(*)[2])S, Z, hand, cell);
  }
}

/* Boundary face id (as in the multiblock section) into the A-buffer: its two min-id
 * triangles, oriented by the side its cell is on (as face_code tells it). */
static void abuf_face(abuf *ab, const block_ctx *bx, const int64_t *first, size_t nblocks,
                      int64_t id) {
  const double *E[4];
  size_t b;
  int64_t local;
  face_of_id(NULL, E, bx, first, nblocks, id, &b, &local);
  const int side = (int)(id % 6);
  int64_t pt[4];
  face_corners(pt, &bx[b], local, side);
  double far[3];
  far_sum(far, &bx[b], pt, side);
  const double g0 = E[2][0] - E[0][0], g1 = E[2][1] - E[0][1], g2 = E[2][2] - E[0][2];
  const double h0 = E[3][0] - E[1][0], h1 = E[3][1] - E[1][1], h2 = E[3][2] - E[1][2];
  const double N[3] = {g1 * h2 - g2 * h1, g2 * h0 - g0 * h2, g0 * h1 - g1 * h0};
  double hand = 0;
  for (int a = 0; a < 3; ++a) hand += N[a] * (far[a] - (E[0][a] + E[1][a] + E[2][a] + E[3][a]));
  if (!(hand > 0) && !(hand < 0)) return; /* zero area, flat cell or a point not finite */
  for (int v = 0; v < 4; ++v)
    if (!isfinite(E[v][0]) || !isfinite(E[v][1]) || !isfinite(E[v][2])) return;
  const int h = hand > 0 ? 1 : -1;
  abuf_eye_triangle(ab, E[0], E[1], E[2], h, id / 6);
  abuf_eye_triangle(ab, E[0], E[2], E[3], h, id / 6);
}

static uint64_t pair_hash(int64_t a, int64_t b) {
  uint64_t h = (uint64_t)a * 0x9e3779b97f4a7c15ull;
  h ^= ((uint64_t)b + 0x632be59bd9b4e019ull) * 0xff51afd7ed558ccdull;
  h ^= h >> 29;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 32;
  return h;
}

static void abuf_edge_add(abuf *ab, int64_t behind, int64_t front) {
  if (ab->nomem) return;
  if (2 * (ab->nset + 1) > ab->slots) { /* grow to twice the slots, reinserting */
    const size_t slots = ab->slots ? 2 * ab->slots : 1024;
    abuf_edge *set =
        slots < SIZE_MAX / sizeof *set ? (abuf_edge *)malloc(slots * sizeof *set) : NULL;
    if (!set) {
      ab->nomem = 1;
      return;
    }
    for (size_t t = 0; t < slots; ++t) set[t].behind = -1;
    for (size_t t = 0; t < ab->slots; ++t) {
      if (ab->set[t].behind < 0) continue;
      size_t u = (size_t)pair_hash(ab->set[t].behind, ab->set[t].front) & (slots - 1);
      while (set[u].behind >= 0) u = (u + 1) & (slots - 1);
      set[u] = ab->set[t];
    }
    free(ab->set);
    ab->set = set;
    ab->slots = slots;
  }
  size_t u = (size_t)pair_hash(behind, front) & (ab->slots - 1);
  for (; ab->set[u].behind >= 0; u = (u + 1) & (ab->slots - 1))
    if (ab->set[u].behind == behind && ab->set[u].front == front) {
      ++ab->set[u].pixels;
      return;
    }
  ab->set[u].behind = behind;
  ab->set[u].front = front;
  ab->set[u].pixels = 1;
  ++ab->nset;
}

/* Nearest first; at equal depths exits first (two meshes touching there: the one left is
 * in front), then by cell: a total order up to identical entries. */
static int entry_before(const abuf_entry *a, const abuf_entry *b) {
  if (a->depth != b->depth) return a->depth < b->depth;
  if (a->exit != b->exit) return a->exit > b->exit;
  return a->cell < b->cell;
}

static int cmp_entry(const void *pa, const void *pb) {
  const abuf_entry *a = (const abuf_entry *)pa, *b = (const abuf_entry *)pb;
  return entry_before(a, b) ? -1 : entry_before(b, a) ? 1 : 0;
}

/* Sorts every pixel's entries (a counting sort by pixel, then by depth) and adds an edge
 * for each exit followed by an entry of another cell. */
static int abuf_collect(abuf *ab) {
  const size_t npix = (size_t)ab->width * (size_t)ab->height;
  size_t *end = (size_t *)calloc(npix + 1, sizeof *end);
  abuf_entry *sorted = (abuf_entry *)malloc((ab->n ? ab->n : 1) * sizeof *sorted);
  if (!end || !sorted) {
    free(end);
    free(sorted);
    return PHX_E_NOMEM;
  }
  for (size_t k = 0; k < ab->n; ++k) ++end[ab->e[k].pixel + 1];
  for (size_t p = 0; p < npix; ++p) end[p + 1] += end[p];
  for (size_t k = 0; k < ab->n; ++k) sorted[end[ab->e[k].pixel]++] = ab->e[k];
  /* end[p] is now the end of pixel p's run, which starts at end[p - 1] (0 for p = 0). */
  for (size_t p = 0; p < npix; ++p) {
    const size_t b = p ? end[p - 1] : 0, e = end[p];
    abuf_entry *run = sorted + b;
    const size_t m = e - b;
    if (m < 2) continue;
    if (m <= 32) { /* insertion sort: most lists are short */
      for (size_t k = 1; k < m; ++k) {
        const abuf_entry x = run[k];
        size_t t = k;
        for (; t > 0 && entry_before(&x, &run[t - 1]); --t) run[t] = run[t - 1];
        run[t] = x;
      }
    } else {
      qsort(run, m, sizeof *run, cmp_entry);
    }
    for (size_t k = 0; k + 1 < m; ++k) {
      if (run[k].exit && !run[k + 1].exit && run[k].cell != run[k + 1].cell)
        abuf_edge_add(ab, run[k + 1].cell, run[k].cell);
      /* An entry just before an exit of another cell, within rounding (1e-9 of the depth):
       * two exterior faces that nearly coincide (nearly matching block faces, overlapping
       * by a rounding error). The ray was in the exit's cell first: it is in front. */
      else if (!run[k].exit && run[k + 1].exit && run[k].cell != run[k + 1].cell &&
               run[k + 1].depth - run[k].depth <= ABUF_TIE * fabs(run[k + 1].depth))
        abuf_edge_add(ab, run[k].cell, run[k + 1].cell);
    }
  }
  free(end);
  free(sorted);
  return ab->nomem ? PHX_E_NOMEM : PHX_OK;
}

/*
 * EXACT: the A-buffer of the exterior faces (every boundary face of a single block; the
 * faces left unmatched in the matching table, table[t].id >= 0, of several), and its edges
 * added to the multiblock graph mc / g: indeg and MASK_LINKED of their cells, and the
 * links, merged with mc's matched ones into *links_out (allocated), with room for the
 * largest neighbour count in *buf_out (allocated; g->buf and g->wbuf point into it).
 */
static int exact_edges(phx_sort_stats *st, link **links_out, void **buf_out, multi_ctx *mc,
                       graph *g, uint16_t *mask, const bface *table, size_t nslots, int W, int H) {
  const phx_view *view = mc->view;
  abuf ab;
  memset(&ab, 0, sizeof ab);
  ab.width = W;
  ab.height = H;
  ab.parallel = view->parallel;
  ab.scale = view->parallel ? view->parallel_scale : view->tan_half_angle;
  if (mc->nblocks == 1) {
    const block_ctx *x = &mc->bx[0];
    for (int side = 0; side < 6; ++side) {
      const int a = side >> 1, u = (a + 1) % 3, w = (a + 2) % 3;
      const int64_t at = (side & 1) ? x->n[a] - 1 : 0;
      for (int64_t iw = 0; iw < x->n[w]; ++iw)
        for (int64_t iu = 0; iu < x->n[u]; ++iu) {
          int64_t idx[3];
          idx[a] = at;
          idx[u] = iu;
          idx[w] = iw;
          const int64_t c = idx[0] + x->n[0] * (idx[1] + x->n[1] * idx[2]);
          abuf_face(&ab, mc->bx, mc->first, 1, 6 * c + side);
        }
    }
  } else {
    for (size_t t = 0; t < nslots; ++t)
      if (table[t].id >= 0) abuf_face(&ab, mc->bx, mc->first, mc->nblocks, table[t].id);
  }
  int status = ab.nomem ? PHX_E_NOMEM : abuf_collect(&ab);
  st->abuffer_entries = (int64_t)ab.n;
  st->abuffer_edges = (int64_t)ab.nset;
  free(ab.e);
  link *all = NULL;
  const size_t nl = (size_t)mc->nlinks, total = nl + 2 * ab.nset;
  if (status == PHX_OK) {
    all = (link *)malloc((total ? total : 1) * sizeof *all);
    if (!all) status = PHX_E_NOMEM;
  }
  if (status != PHX_OK) {
    free(ab.set);
    return status;
  }
  if (nl) memcpy(all, mc->links, nl * sizeof *all);
  size_t n = nl;
  for (size_t t = 0; t < ab.slots; ++t) {
    const abuf_edge *e = &ab.set[t];
    if (e->behind < 0) continue;
    const link l1 = {e->behind, e->front, -e->pixels, 1}, l2 = {e->front, e->behind, -e->pixels, 0};
    all[n++] = l1;
    all[n++] = l2;
    ++g->indeg[e->front];
    mask[e->front] = (uint16_t)(mask[e->front] | MASK_LINKED);
    mask[e->behind] = (uint16_t)(mask[e->behind] | MASK_LINKED);
  }
  free(ab.set);
  qsort(all, n, sizeof *all, cmp_link);
  /* The most neighbours one cell reports: 6 in its block, plus its links. */
  size_t run = 0, most = 0;
  for (size_t k = 0; k < n; ++k) {
    run = (k > 0 && all[k].cell == all[k - 1].cell) ? run + 1 : 1;
    if (run > most) most = run;
  }
  const size_t deg = 6 + most;
  void *buf = malloc(deg * (sizeof(int64_t) + sizeof(double)));
  if (!buf) {
    free(all);
    return PHX_E_NOMEM;
  }
  g->buf = (int64_t *)buf;
  g->wbuf = (double *)((int64_t *)buf + deg);
  const double side = 2 * ab.scale / H; /* a pixel's side in eye or tangent units */
  mc->pixel_weight = 2 * side * side;
  mc->links = all;
  mc->nlinks = (int64_t)n;
  *links_out = all;
  *buf_out = buf;
  return PHX_OK;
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

/* Boundary faces of a block with usable dims. */
static int64_t boundary_faces(const phx_block *b) {
  const int64_t n0 = b->dims[0] - 1, n1 = b->dims[1] - 1, n2 = b->dims[2] - 1;
  return 2 * (n1 * n2 + n2 * n0 + n0 * n1);
}

/* Totals of a block list: cells (0 when a block is unusable or there are more than INT_MAX
 * cells in all), points and boundary faces. */
static int64_t blocks_size(int64_t *npoints, int64_t *nbound, const phx_block *blocks,
                           size_t nblocks) {
  int64_t nc = 0, np = 0, nb = 0;
  if (!blocks || nblocks == 0) return 0;
  for (size_t b = 0; b < nblocks; ++b) {
    int64_t p = 0;
    const int64_t c = block_size(&p, &blocks[b]);
    if (c <= 0 || c > INT_MAX - nc) return 0;
    nc += c;
    np += p;
    nb += boundary_faces(&blocks[b]);
  }
  *npoints = np;
  *nbound = nb;
  return nc;
}

static phx_sort_mode mode_of(const phx_sort_desc *desc) {
  const phx_sort_mode m = desc ? desc->mode : PHX_SORT_AUTO;
  return m == PHX_SORT_AUTO ? PHX_SORT_MPVO : m;
}

/* Blocks with 1 point along an axis have no cells: phx_sort_blocks leaves them out, which
 * changes no global cell index. Returns the number kept in kept[] (allocated when some are
 * left out, else NULL with *all = 1), or -1 for a block with dims below 1 or no memory. */
static long nonempty_blocks(phx_block **kept, int *all, const phx_block *blocks, size_t nblocks) {
  *kept = NULL;
  *all = 1;
  size_t n = 0;
  for (size_t b = 0; b < nblocks; ++b) {
    const int64_t *d = blocks[b].dims;
    if (d[0] < 1 || d[1] < 1 || d[2] < 1) return -1;
    if (d[0] >= 2 && d[1] >= 2 && d[2] >= 2) ++n;
    else *all = 0;
  }
  if (*all) return (long)n;
  if (n && !(*kept = (phx_block *)malloc(n * sizeof **kept))) return -1;
  n = 0;
  for (size_t b = 0; b < nblocks; ++b) {
    const int64_t *d = blocks[b].dims;
    if (d[0] >= 2 && d[1] >= 2 && d[2] >= 2) (*kept)[n++] = blocks[b];
  }
  return (long)n;
}

static size_t sort_scratch_bytes(const phx_block *blocks, size_t nblocks,
                                 const phx_sort_desc *desc);

size_t phx_sort_blocks_scratch_bytes(const phx_block *blocks, size_t nblocks,
                                     const phx_sort_desc *desc) {
  if (!blocks || nblocks == 0) return 0;
  phx_block *kept;
  int all;
  const long n = nonempty_blocks(&kept, &all, blocks, nblocks);
  if (n < 0) return 0;
  const size_t bytes = all ? sort_scratch_bytes(blocks, nblocks, desc)
                           : n ? sort_scratch_bytes(kept, (size_t)n, desc) : 0;
  free(kept);
  return bytes;
}

static size_t sort_scratch_bytes(const phx_block *blocks, size_t nblocks,
                                 const phx_sort_desc *desc) {
  int64_t np = 0, nb = 0;
  const int64_t nc = blocks_size(&np, &nb, blocks, nblocks);
  const phx_sort_mode mode = mode_of(desc);
  if (nc <= 0 || mode == PHX_SORT_NONE || (int)mode < 0 || mode > PHX_SORT_EXACT) return 0;
  if (!abuffer_size(NULL, NULL, desc)) return 0;
  if (nblocks > SIZE_MAX / 2 / sizeof(block_ctx)) return 0;
  const size_t cells = (size_t)nc;
  size_t bytes = align64(nblocks * sizeof(block_ctx)) + align64((nblocks + 1) * sizeof(int64_t)) +
                 align64(MAX_THREADS * sizeof(face_counts)) +
                 align64((size_t)np * 3 * sizeof(double));
  if (mode == PHX_SORT_CENTROID) return bytes + align64(cells * sizeof(cell_prio));
  bytes += align64(2 * cells * sizeof(cell_prio)) + align64(cells * sizeof(double)) +
           align64(cells * sizeof(uint32_t)) + align64(cells * sizeof(uint16_t)) + align64(cells);
  if (nblocks > 1) { /* matching: a hash table, and 2 links a matched pair at most */
    const size_t slots = table_slots(nb);
    if (slots == 0) return 0;
    bytes += align64(slots * sizeof(bface)) + align64((size_t)nb * sizeof(link)) +
             align64((size_t)nb * sizeof(near_face));
  }
  return bytes;
}

size_t phx_sort_scratch_bytes(const phx_block *block, const phx_sort_desc *desc) {
  return block ? phx_sort_blocks_scratch_bytes(block, 1, desc) : 0;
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

static void add_counts(phx_sort_stats *st, const face_counts *k) {
  st->edge_on_faces += k->edge_on;
  st->skipped_faces += k->skipped;
  st->exact_faces += k->exact;
  st->folded_faces += k->folded;
  st->propagated_faces += k->propagated;
}

static int sort_blocks(int64_t *order, size_t order_count, int64_t *layer_end, size_t max_layers,
                       phx_sort_stats *stats, const phx_block *blocks, size_t nblocks,
                       const phx_view *view, const phx_sort_desc *desc) {
  const double t0 = phx_seconds();
  if (!order || !blocks || nblocks == 0 || !view || !view_ok(view)) return PHX_E_INVALID;
  for (size_t b = 0; b < nblocks; ++b)
    if (!blocks[b].xyz) return PHX_E_INVALID;
  const phx_sort_mode mode = mode_of(desc);
  if ((int)mode < 0 || mode > PHX_SORT_EXACT || (desc && desc->threads < 0)) return PHX_E_INVALID;
  int abw = 0, abh = 0;
  if (!abuffer_size(&abw, &abh, desc)) return PHX_E_INVALID;
  if (mode == PHX_SORT_EXACT) {
    const double s = view->parallel ? view->parallel_scale : view->tan_half_angle;
    if (!(s > 0) || !isfinite(s)) return PHX_E_INVALID;
  }
  const phx_sort_cycles breaking = desc ? desc->cycles : PHX_SORT_CYCLES_AREA;
  if ((int)breaking < 0 || breaking > PHX_SORT_CYCLES_FARTHEST) return PHX_E_INVALID;
  int64_t np = 0, nbound = 0;
  const int64_t nc = blocks_size(&np, &nbound, blocks, nblocks);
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
    const size_t need = phx_sort_blocks_scratch_bytes(blocks, nblocks, desc);
    if (need == 0) return PHX_E_INVALID; /* only for absurd nblocks */
    const int own = !(desc && desc->scratch && desc->scratch_bytes >= need);
    char *mem = own ? (char *)malloc(need) : (char *)desc->scratch;
    if (!mem) return PHX_E_NOMEM;
    char *at = mem;
    const size_t cells = (size_t)nc;
    block_ctx *bx = (block_ctx *)carve(&at, nblocks * sizeof(block_ctx));
    int64_t *first = (int64_t *)carve(&at, (nblocks + 1) * sizeof(int64_t));
    face_counts *counts = (face_counts *)carve(&at, MAX_THREADS * sizeof(face_counts));
    double *eye = (double *)carve(&at, (size_t)np * 3 * sizeof(double));
    cell_prio *keys = NULL, *heap = NULL;
    double *pend = NULL;
    uint32_t *indeg = NULL;
    uint16_t *mask = NULL;
    uint8_t *face = NULL;
    if (mode == PHX_SORT_CENTROID) {
      keys = (cell_prio *)carve(&at, cells * sizeof(cell_prio));
    } else {
      heap = (cell_prio *)carve(&at, 2 * cells * sizeof(cell_prio));
      pend = (double *)carve(&at, cells * sizeof(double));
      indeg = (uint32_t *)carve(&at, cells * sizeof(uint32_t));
      mask = (uint16_t *)carve(&at, cells * sizeof(uint16_t));
      face = (uint8_t *)carve(&at, cells);
    }
    /* The blocks, each one's arrays a slice of the global ones, in global cell order. */
    int64_t cbase = 0, pbase = 0;
    for (size_t b = 0; b < nblocks; ++b) {
      block_ctx *x = &bx[b];
      const phx_block *block = &blocks[b];
      memset(x, 0, sizeof *x);
      int64_t bnp = 0;
      const int64_t bnc = block_size(&bnp, block);
      x->block = block;
      x->view = view;
      x->ncells = bnc;
      x->npoints = bnp;
      for (int a = 0; a < 3; ++a) x->n[a] = block->dims[a] - 1;
      x->ps[0] = 1;
      x->ps[1] = block->dims[0];
      x->ps[2] = block->dims[0] * block->dims[1];
      x->cs[0] = 1;
      x->cs[1] = x->n[0];
      x->cs[2] = x->n[0] * x->n[1];
      x->counts = counts;
      x->eye = eye + 3 * pbase;
      if (mode != PHX_SORT_CENTROID) {
        x->indeg = indeg + cbase;
        x->mask = mask + cbase;
        x->face = face + cbase;
      }
      first[b] = cbase;
      cbase += bnc;
      pbase += bnp;
    }
    first[nblocks] = cbase;
    for (size_t b = 0; b < nblocks; ++b) {
      block_ctx *x = &bx[b];
      parallel_for(project_range, x, threads, x->npoints, 1);
      const int64_t rows = x->n[1] * x->n[2];
      if (mode == PHX_SORT_CENTROID) {
        key_ctx kc = {x, keys + first[b], first[b]};
        parallel_for(key_range, &kc, threads, x->ncells, 1);
        continue;
      }
      const int used = parallel_for(face_range, x, threads, rows, x->n[0]);
      for (int t = 0; t < used; ++t) add_counts(&st, &counts[t]);
      const int used2 = parallel_for(degree_range, x, threads, rows, x->n[0]);
      for (int t = 0; t < used2; ++t) st.edges += counts[t].edges;
      st.faces += x->n[1] * x->n[2] * (x->n[0] - 1) + x->n[2] * x->n[0] * (x->n[1] - 1) +
                  x->n[0] * x->n[1] * (x->n[2] - 1);
    }
    if (mode == PHX_SORT_CENTROID) {
      qsort(keys, cells, sizeof *keys, cmp_prio);
      for (int64_t c = 0; c < nc; ++c) order[c] = keys[c].cell;
    } else {
      graph g;
      multi_ctx mc;
      g.heap = heap;
      g.pend = pend;
      g.ncells = nc;
      g.indeg = indeg;
      g.farthest = breaking == PHX_SORT_CYCLES_FARTHEST;
      g.buf = NULL;
      g.wbuf = NULL;
      link *exact_links = NULL;
      void *exact_buf = NULL;
      if (nblocks == 1 && mode != PHX_SORT_EXACT) { /* the block's own graph, nothing to match */
        g.fronts = block_fronts;
        g.behinds = block_behinds;
        g.depth = block_depth;
        g.user = &bx[0];
        st.exterior_faces = nbound;
      } else {
        mc.view = view;
        mc.nblocks = nblocks;
        mc.bx = bx;
        mc.first = first;
        mc.links = NULL;
        mc.nlinks = 0;
        mc.pixel_weight = 0;
        bface *table = NULL;
        size_t nslots = 0;
        if (nblocks > 1) {
          nslots = table_slots(nbound);
          table = (bface *)carve(&at, nslots * sizeof(bface));
          link *links = (link *)carve(&at, (size_t)nbound * sizeof(link));
          face_counts k = {0, 0, 0, 0, 0, 0};
          mc.links = links;
          mc.nlinks = match_faces(&st.matched_block_faces, &k, links, table, nslots, bx, first,
                                  nblocks, view->parallel);
          add_counts(&st, &k);
          st.edges += k.edges;
          st.faces += st.matched_block_faces;
          st.exterior_faces = nbound - 2 * st.matched_block_faces;
          near_face *nf = (near_face *)carve(&at, (size_t)nbound * sizeof(near_face));
          st.near_block_faces = near_faces(nf, table, nslots, bx, first, nblocks);
        } else {
          st.exterior_faces = nbound;
        }
        g.fronts = multi_fronts;
        g.behinds = multi_behinds;
        g.depth = multi_depth;
        g.user = &mc;
        if (mode == PHX_SORT_EXACT)
          status =
              exact_edges(&st, &exact_links, &exact_buf, &mc, &g, mask, table, nslots, abw, abh);
      }
      if (status == PHX_OK)
        status = kahn(order, layer_end, max_layers, &st.layers, &st.cycles_broken, &g);
      free(exact_links);
      free(exact_buf);
    }
    if (own) free(mem);
  }
  st.seconds = phx_seconds() - t0;
  if (stats) *stats = st;
  return status == PHX_OK ? (int)nc : status;
}

int phx_sort_blocks(int64_t *order, size_t order_count, int64_t *layer_end, size_t max_layers,
                    phx_sort_stats *stats, const phx_block *blocks, size_t nblocks,
                    const phx_view *view, const phx_sort_desc *desc) {
  if (!order || !blocks || nblocks == 0 || !view) return PHX_E_INVALID;
  phx_block *kept;
  int all;
  const long n = nonempty_blocks(&kept, &all, blocks, nblocks);
  if (n < 0) return kept ? PHX_E_NOMEM : PHX_E_INVALID;
  if (all)
    return sort_blocks(order, order_count, layer_end, max_layers, stats, blocks, nblocks, view,
                       desc);
  int s = 0;
  if (n > 0) {
    s = sort_blocks(order, order_count, layer_end, max_layers, stats, kept, (size_t)n, view,
                    desc);
  } else if (stats) {
    memset(stats, 0, sizeof *stats); /* only empty blocks: nothing to order */
  }
  free(kept);
  return s;
}

int phx_sort_block(int64_t *order, size_t order_count, int64_t *layer_end, size_t max_layers,
                   phx_sort_stats *stats, const phx_block *block, const phx_view *view,
                   const phx_sort_desc *desc) {
  if (!block) return PHX_E_INVALID;
  return phx_sort_blocks(order, order_count, layer_end, max_layers, stats, block, 1, view, desc);
}

static const char *const sort_mode_names[] = {"auto", "none", "centroid", "mpvo", "exact"};

const char *phx_sort_mode_name(phx_sort_mode mode) {
  return (unsigned)mode <= PHX_SORT_EXACT ? sort_mode_names[mode] : "unknown";
}

int phx_sort_mode_parse(phx_sort_mode *mode, const char *name) {
  for (int m = 0; name && m <= (int)PHX_SORT_EXACT; ++m)
    if (!strcmp(name, sort_mode_names[m])) {
      *mode = (phx_sort_mode)m;
      return PHX_OK;
    }
  return PHX_E_INVALID;
}
