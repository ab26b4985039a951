/* Private helpers shared by the core's .c files. Not installed. */
#ifndef PHX_INTERNAL_H
#define PHX_INTERNAL_H

#include "phx.h"

#include <math.h>
#include <string.h>

/* The twelve edges of VTK_HEXAHEDRON as (a, b). */
extern const uint8_t phx_hex_edges[12][2];
/* The six faces of VTK_HEXAHEDRON, each a cycle of four vertices. */
extern const uint8_t phx_hex_faces[6][4];

/* The 24 rotations of the cube, as label permutations: rotated label L is vertex rot[r][L]. */
extern const uint8_t (*phx_cube_rotations(void))[8];

/* ------------------------------------------------ exact expansion arithmetic */
/* After Shewchuk 1997 (sections 2 and 4); used by predicates.c and sort.c. The including
 * file must round every sum once (compile without contraction where products meet sums). */

/* a + b = x + y exactly, |y| <= ulp(x) / 2 (Knuth's TwoSum). */
static inline void phx_two_sum(double a, double b, double *x, double *y) {
  const double s = a + b;
  const double bv = s - a;
  const double av = s - bv;
  *x = s;
  *y = (a - av) + (b - bv);
}

/* a * b = x + y exactly (fma gives the rounding error of the product). */
static inline void phx_two_prod(double a, double b, double *x, double *y) {
  const double p = a * b;
  *x = p;
  *y = fma(a, b, -p);
}

/* Adds b to the nonoverlapping expansion e[0..n-1] (increasing magnitude, no zeros), in
 * place, dropping zero components; returns the new length (at most n + 1). Shewchuk's
 * Grow-Expansion with zero elimination. */
static inline int phx_grow_expansion(double *e, int n, double b) {
  double q = b;
  int m = 0;
  for (int i = 0; i < n; ++i) {
    double hi, lo;
    phx_two_sum(q, e[i], &hi, &lo);
    if (lo != 0) e[m++] = lo;
    q = hi;
  }
  if (q != 0) e[m++] = q;
  return m;
}

/* The sign of a zero-eliminated expansion: its largest component's (none: exactly 0). */
static inline int phx_expansion_sign(const double *e, int n) {
  return n == 0 ? 0 : e[n - 1] > 0 ? 1 : -1;
}

/* Exact sign of the full SoS orientation, given the fast xy determinant already failed to
 * decide (predicates.c). */
int phx_orient_sos_slow(const double a[3], const double b[3], const double c[3]);

/* Error bound of the filtered orientation determinant relative to |l| + |r| (below):
 * Shewchuk 1997's ccwerrboundA, (3 + 16 eps) eps = 3.33e-16, rounded up. */
#define PHX_ORIENT_BOUND 3.4e-16

/* Exact sign of orient(a, b, c) in expansion arithmetic (predicates.c). */
int phx_orient2d_exact(const double a[2], const double b[2], const double c[2]);

/*
 * The filter of every orientation test: the determinant l - r, with l = (a - c)x (b - c)y
 * and r = (a - c)y (b - c)x, in *det; its sign when that is beyond PHX_ORIENT_BOUND
 * (|l| + |r|), else 0 (undecided: the caller's exact arithmetic decides).
 */
static inline int phx_orient_filter(const double a[2], const double b[2], const double c[2],
                                    double *det) {
  const double l = (a[0] - c[0]) * (b[1] - c[1]);
  const double r = (a[1] - c[1]) * (b[0] - c[0]);
  const double d = l - r;
  const double bound = PHX_ORIENT_BOUND * (fabs(l) + fabs(r));
  *det = d;
  return d > bound ? 1 : d < -bound ? -1 : 0;
}

/* phx_orient2d, inline, with the filtered determinant in *det (within the bound of the
 * exact one), for callers that also use it as a weight. */
static inline int phx_orient2d_filtered(const double a[2], const double b[2], const double c[2],
                                        double *det) {
  const int s = phx_orient_filter(a, b, c, det);
  return s ? s : phx_orient2d_exact(a, b, c);
}

/*
 * Fast path of phx_orient2d_sos on projected points: the filtered xy determinant decides
 * almost every call, and only ties or near-ties go to exact arithmetic.
 */
static inline int phx_sos_sign(const double a[3], const double b[3], const double c[3]) {
  double det;
  const int s = phx_orient_filter(a, b, c, &det);
  return s ? s : phx_orient_sos_slow(a, b, c);
}

/*
 * The 12 x 8 orientations orient(edge e, v) of one projected cell, computed once and
 * shared by classification and fan emission (classify.c). det holds the filtered values,
 * each within bound of the exact one; bit 8e + v of pos[e / 8] / neg[e / 8] holds the
 * exact symbolic sign (phx_orient2d_sos) for every v off edge e.
 */
/* A perspective cell whose farthest point is more than this many times as deep as its
 * nearest is measured per fragment (batch.c, phx_fans.exact). */
#define PHX_NEAR_RATIO 8.0

typedef struct phx_edge_table {
  double det[12][8];
  double bound;
  uint64_t pos[2], neg[2];
  int ties; /* some orient(edge, v) is exactly 0, decided symbolically (phx_fans.exact) */
} phx_edge_table;

static inline unsigned phx_sign_byte(const uint64_t m[2], int e) {
  return (unsigned)(m[e >> 3] >> (8 * (e & 7))) & 0xffu;
}

/* Fills the table; p must pass phx_coords_in_range. */
void phx_edge_table_init(phx_edge_table *t, const double p[8][3]);

/* Whether a pixel centre exactly on the edge a -> b of a counter-clockwise triangle is the
 * triangle's, by the top-left rule: the edge runs downwards, or leftwards along a row. Of
 * two triangles on the two sides of an edge (which run it in opposite directions) exactly
 * one gets it, as a rasteriser decides. */
static inline int phx_owns_edge(const double a[2], const double b[2]) {
  return b[1] < a[1] || (b[1] == a[1] && b[0] < a[0]);
}

/* Grows *p (*cap elements of elem bytes) to hold need, doubling from first (memory.c).
 * Returns 0 when out of memory (or past SIZE_MAX bytes), with *p and *cap as they were. */
int phx_grow(void **p, size_t *cap, size_t need, size_t elem, size_t first);

/* floor(x), without a libm call (x86-64's baseline has no rounding instruction) where x is
 * small enough to truncate exactly; on the per-cell path. */
static inline double phx_floor(double x) {
  if (!(fabs(x) < 0x1p52)) return floor(x);
  const double t = (double)(int64_t)x; /* toward 0 */
  return t > x ? t - 1 : t;
}

/* The box of n projected points (x, y, w) in the image: x0, x1, y0, y1. Ternaries, not
 * fmin: without -ffast-math that is a libm call, on the per-cell path. */
static inline void phx_xy_box(double box[4], const double (*p)[3], int n) {
  box[0] = box[1] = p[0][0];
  box[2] = box[3] = p[0][1];
  for (int v = 1; v < n; ++v) {
    box[0] = p[v][0] < box[0] ? p[v][0] : box[0];
    box[1] = p[v][0] > box[1] ? p[v][0] : box[1];
    box[2] = p[v][1] < box[2] ? p[v][1] : box[2];
    box[3] = p[v][1] > box[3] ? p[v][1] : box[3];
  }
}

/* Nonzero when an edge of the projected cell p (x, y, w), whose box is box
 * (phx_xy_box), is seen end-on: its ends within 1e-9 of the box's diagonal of each other
 * (an edge on a line through a perspective eye). The fans' coverage is ill-conditioned
 * there (batch.c draws a cover). */
int phx_cell_edge_end_on(const double p[8][3], const double box[4]);

/*
 * The filtered orient(a, b, v) for an edge a-b of the cell: within t->bound of the exact
 * value. Callers that form ratios of several of them (crossing parameters, barycentric
 * weights) need only their sum to be large against the bound, and recompute exactly
 * (phx_orient2d_value) when it is not.
 */
double phx_edge_det(const phx_edge_table *t, int a, int b, int v);

/*
 * Selects the sign filter variant i (0 scalar, 1 AVX2) for all later calls, and
 * returns its name, or NULL when the CPU cannot run it (nothing changes then). For tests
 * and measurements; not thread-safe against running classifications. By default the
 * widest supported variant runs (environment PHX_FILTER=scalar|avx2 overrides). An AVX-512
 * variant measured no faster than AVX2 here (10.1 vs 10.2 M cells/s), so there is none.
 */
const char *phx_filter_select(int i);

/* phx_classify_hex and phx_emit_fans on a filled table. */
int phx_classify_table(phx_hex_class *out, const phx_edge_table *t, const double p[8][3]);
int phx_emit_table(phx_fans *out, const phx_hex_class *c, const phx_edge_table *t,
                   const double p[8][3], const int64_t ids[8], const phx_view *view);

/*
 * Whether n coordinates are in the range where the exact predicates are exact: each is 0
 * or has magnitude in [2^-400, 2^400] (about 3.9e-121 to 2.6e120), so that no product of
 * coordinate differences overflows or underflows. NaN and Inf fail.
 */
static inline int phx_coords_in_range(const double *v, int n) {
  /* On the bit patterns: |x| as an integer is monotonic in |x|, NaN and Inf lie above
   * 2^400 and subnormals below 2^-400, so one unsigned range test per value decides. */
  const uint64_t lo = UINT64_C(0x26f0000000000000), span = UINT64_C(0x58f0000000000000) - lo;
  uint64_t bad = 0;
  for (int i = 0; i < n; ++i) {
    uint64_t u;
    memcpy(&u, &v[i], sizeof u);
    u &= UINT64_C(0x7fffffffffffffff);
    bad |= (uint64_t)((u - lo) > span) & (uint64_t)(u != 0);
  }
  return !bad;
}

/* Formats a one-line message into err (errlen bytes; nothing when err is NULL or errlen 0). */
void phx_set_error(char *err, size_t errlen, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* A world point in the eye's frame: (p - eye) . (right, up, forward), its depth last. The
 * one formula of the projection (phx_view_project), the classification and the sort, so
 * that they all round a point alike. */
static inline void phx_eye_of(double e[3], const phx_view *v, const double p[3]) {
  const double r0 = p[0] - v->eye[0], r1 = p[1] - v->eye[1], r2 = p[2] - v->eye[2];
  e[0] = r0 * v->right[0] + r1 * v->right[1] + r2 * v->right[2];
  e[1] = r0 * v->up[0] + r1 * v->up[1] + r2 * v->up[2];
  e[2] = r0 * v->forward[0] + r1 * v->forward[1] + r2 * v->forward[2];
}

/* Depth of a projected w for a view (parallel: w; perspective: 1 / w). */
static inline double phx_depth_of(const phx_view *view, double w) {
  return view->parallel ? w : 1.0 / w;
}

/*
 * The point (x, y, w) of segment ab where it crosses another line, given |orient| of a and
 * of b against that line (they had opposite signs). Interpolates from the nearer endpoint,
 * so that a crossing next to a short edge's end stays accurate when the other endpoint is
 * far away. Returns 0 when both are zero (the segment lies on the line).
 */
static inline int phx_crossing_point(double out[3], const double a[3], const double b[3],
                                     double oa, double ob) {
  const double den = oa + ob;
  if (!(den > 0)) return 0;
  const int from_a = oa <= ob;
  const double *n = from_a ? a : b, *f = from_a ? b : a;
  double s = (from_a ? oa : ob) / den;
  s = s > 1 ? 1 : s;
  for (int k = 0; k < 3; ++k) out[k] = n[k] + s * (f[k] - n[k]);
  return 1;
}

/* The image-space weights of a and b in phx_crossing_point's point (summing to 1). */
static inline void phx_crossing_weights(double lam[2], double oa, double ob) {
  const int from_a = oa <= ob;
  double s = (from_a ? oa : ob) / (oa + ob);
  s = s > 1 ? 1 : s;
  lam[0] = from_a ? 1 - s : s;
  lam[1] = from_a ? s : 1 - s;
}

/* A fan vertex at (x, y) whose ray meets the cell at w0 and w1 (either order). */
static inline void phx_set_vertex(phx_fan_vertex *out, const phx_view *view, double x,
                                  double y, double w0, double w1) {
  double d0 = w0, d1 = w1;
  if (!view->parallel) {
    /* Both reciprocals from one division (the hot spot of emission), within 2 ulps; w is
     * in [2^-400, 2^400] (phx_coords_in_range), so the product cannot overflow. */
    const double inv = 1.0 / (w0 * w1);
    d0 = w1 * inv;
    d1 = w0 * inv;
  }
  out->x = x;
  out->y = y;
  out->has_at = 0;
  out->front = d0 < d1 ? d0 : d1;
  out->back = d0 < d1 ? d1 : d0;
}


/* One end of a fan vertex (0 entry, 1 exit) as n cell vertices with image-space weights
 * lam: in 3D the weights are lam (parallel) or lam w / sum of lam w (perspective, where
 * w = 1 / depth is what is linear in the image). */
static inline void phx_set_at(phx_fan_vertex *out, int end, const phx_view *view,
                              const double (*p)[3], const int *vs, const double *lam, int n) {
  double t[3] = {0, 0, 0}, sum = 0;
  for (int k = 0; k < n; ++k) {
    t[k] = view->parallel ? lam[k] : lam[k] * p[vs[k]][2];
    sum += t[k];
  }
  for (int k = 0; k < 3; ++k) {
    out->at_v[end][k] = (uint8_t)(k < n ? vs[k] : vs[0]);
    out->at_w[end][k] = k < n && sum != 0 ? (float)(t[k] / sum) : 0.0f;
  }
}

/* The ends of a vertex set by phx_set_vertex (p: the points vs index) from w0 (n0 vertices) and w1 (n1): the entry
 * is w0's end when its depth is the smaller, as phx_set_vertex decides. */
static inline void phx_set_ends(phx_fan_vertex *out, const phx_view *view,
                                const double (*p)[3], double w0, const int *v0,
                                const double *l0, int n0, double w1, const int *v1,
                                const double *l1, int n1) {
  const int first = view->parallel ? w0 < w1 : w0 > w1;
  phx_set_at(out, first ? 0 : 1, view, p, v0, l0, n0);
  phx_set_at(out, first ? 1 : 0, view, p, v1, l1, n1);
  out->has_at = 1;
}

/* A silhouette vertex at the cell vertex v of p: the ray touches the cell at one depth,
 * and both its ends are v itself. */
static inline void phx_set_rim_vertex(phx_fan_vertex *out, const phx_view *view,
                                      const double (*p)[3], int v) {
  static const double one[1] = {1.0};
  out->x = p[v][0];
  out->y = p[v][1];
  out->front = out->back = phx_depth_of(view, p[v][2]);
  phx_set_ends(out, view, p, 0, &v, one, 1, 0, &v, one, 1);
}

/* Makes out a single fan over its first nvert vertices with the given index list. */
static inline void phx_set_single_fan(phx_fans *out, int nvert, const uint8_t *index, int len) {
  memcpy(out->index, index, (size_t)len);
  out->nvert = (uint8_t)nvert;
  out->nlist = 1;
  out->strip_mask = 0;
  out->start[0] = 0;
  out->start[1] = (uint8_t)len;
}

#endif
