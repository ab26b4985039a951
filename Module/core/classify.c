/*
 * classify.c - topological classification of a projected hexahedron, after the
 * hexahedron projection of Laney, Callahan, Max, Silva, Langer and Frank, "Hardware
 * Accelerated Simulated Radiography" (IEEE Visualization 2005, LLNL UCRL-CONF-211396),
 * with the corrections of DESIGN.md "The hexahedron cases":
 * all six faces are tested for convexity before any case is chosen, and D's third
 * crossing is 01x26.
 *
 * Every sign comes from phx_orient2d_sos, memoised per (edge, vertex) pair, so the
 * convexity, containment and crossing decisions of one cell never contradict each other.
 */
#include "phx_internal.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

const uint8_t phx_hex_edges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                      {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
const uint8_t phx_hex_faces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                     {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

/* ------------------------------------------------------- cube rotations */

static uint8_t rotations[24][8];
/* edge_id[a][b]: 1 + index of edge (a, b) when listed a->b, -(1 + index) when b->a. */
static int8_t edge_id[8][8];
/* rot1[f][v]: rotation taking face f to 0123 and vertex v to 7 (count 1). */
static int8_t rot1[6][8];
/* rot2[f][v]: rotation taking face f to 0123 and the pair {v, next} to {6, 7}, keyed by
 * the vertex that becomes 7 (count 2; both orders are tried). */
static int8_t rot2[6][8][8];
static int8_t rot4[6];
/* Face f's k-th edge (F[k] -> F[k+1]) as an edge index, and whether it runs backwards. */
static uint8_t face_edge[6][4];
static uint8_t face_rev[6][4]; /* 1 when the face runs the edge backwards */
/* Bits 8e + a and 8e + b of every edge e = (a, b). */
static uint64_t edge_ends[2];
/* Convexity bits: for face f, edge k, the bit of its next-but-one vertex. */
static uint64_t conv_fwd[6][2], conv_rev[6][2];
static pthread_once_t tables_once = PTHREAD_ONCE_INIT;

static void pick_filter(void);

static void build_tables(void) {
  pick_filter();
  /* Vertex v of the unit cube sits at bits (x, y, z) below. */
  static const int cube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                 {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  int nrot = 0;
  /* Every signed permutation matrix of determinant +1 about the cube's centre. */
  static const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1},
                                  {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  for (int p = 0; p < 6; ++p) {
    for (int s = 0; s < 8; ++s) {
      const int sign[3] = {(s & 1) ? -1 : 1, (s & 2) ? -1 : 1, (s & 4) ? -1 : 1};
      const int parity = p < 3 ? 1 : -1;
      if (parity * sign[0] * sign[1] * sign[2] != 1) continue;
      for (int v = 0; v < 8; ++v) {
        int q[3];
        for (int a = 0; a < 3; ++a) {
          /* Rotate 2*coordinate - 1 (in {-1, 1}) and map back to {0, 1}. */
          const int c = 2 * cube[v][perms[p][a]] - 1;
          q[a] = (sign[a] * c + 1) / 2;
        }
        for (int u = 0; u < 8; ++u)
          if (cube[u][0] == q[0] && cube[u][1] == q[1] && cube[u][2] == q[2])
            rotations[nrot][v] = (uint8_t)u;
      }
      ++nrot;
    }
  }
  memset(edge_id, 0, sizeof edge_id);
  for (int e = 0; e < 12; ++e) {
    for (int k = 0; k < 2; ++k)
      edge_ends[e >> 3] |= (uint64_t)1 << (8 * (e & 7) + phx_hex_edges[e][k]);
    edge_id[phx_hex_edges[e][0]][phx_hex_edges[e][1]] = (int8_t)(e + 1);
    edge_id[phx_hex_edges[e][1]][phx_hex_edges[e][0]] = (int8_t)(-(e + 1));
  }
  for (int f = 0; f < 6; ++f)
    for (int k = 0; k < 4; ++k) {
      const int id = edge_id[phx_hex_faces[f][k]][phx_hex_faces[f][(k + 1) & 3]];
      face_edge[f][k] = (uint8_t)((id > 0 ? id : -id) - 1);
      face_rev[f][k] = id < 0;
      const int e = face_edge[f][k], next = phx_hex_faces[f][(k + 2) & 3];
      uint64_t *m = id > 0 ? conv_fwd[f] : conv_rev[f];
      m[e >> 3] |= (uint64_t)1 << (8 * (e & 7) + next);
    }
  memset(rot1, -1, sizeof rot1);
  memset(rot2, -1, sizeof rot2);
  memset(rot4, -1, sizeof rot4);
  for (int f = 0; f < 6; ++f) {
    for (int r = 0; r < 24; ++r) {
      const uint8_t *R = rotations[r];
      int on_face = 1;
      for (int i = 0; i < 4; ++i) {
        int hit = 0;
        for (int j = 0; j < 4; ++j) hit |= R[i] == phx_hex_faces[f][j];
        on_face &= hit;
      }
      if (!on_face) continue;
      if (rot4[f] < 0) rot4[f] = (int8_t)r;
      rot1[f][R[7]] = (int8_t)r;
      rot2[f][R[6]][R[7]] = (int8_t)r;
    }
  }
}

const uint8_t (*phx_cube_rotations(void))[8] {
  pthread_once(&tables_once, build_tables);
  return (const uint8_t(*)[8])rotations;
}

/* ------------------------------------------------------------- edge table */

/*
 * The filter for all 12 x 8 (edge, vertex) orientations at once, with one static error
 * bound for the cell: with Wx, Wy the cell's extents in x and y, each product of the
 * determinant is at most (1 + eps)^3 Wx Wy, so Shewchuk's (3 + 16 eps) eps (|l| + |r|)
 * is below 7e-16 Wx Wy. The determinants are kept for phx_edge_det. Same arithmetic in
 * every variant (no FMA), so the bound holds in each; they differ only in vector width.
 */
static void filter_scalar(phx_edge_table *t, const double X[8], const double Y[8]) {
  const double B = t->bound;
  for (int e = 0; e < 12; ++e) {
    const int a = phx_hex_edges[e][0], b = phx_hex_edges[e][1];
    const double ax = X[a], ay = Y[a], dx = X[b] - ax, dy = Y[b] - ay;
    unsigned g = 0, l = 0;
    for (int v = 0; v < 8; ++v) {
      /* orient(a, b, v) = (b - a) x (v - a): the rounding structure of Shewchuk's. */
      const double det = dx * (Y[v] - ay) - dy * (X[v] - ax);
      t->det[e][v] = det;
      g |= (unsigned)(det > B) << v;
      l |= (unsigned)(det < -B) << v;
    }
    t->pos[e >> 3] |= (uint64_t)g << (8 * (e & 7));
    t->neg[e >> 3] |= (uint64_t)l << (8 * (e & 7));
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

__attribute__((target("avx2"))) static void filter_avx2(phx_edge_table *t, const double X[8],
                                                        const double Y[8]) {
  const __m256d x0 = _mm256_loadu_pd(X), x1 = _mm256_loadu_pd(X + 4);
  const __m256d y0 = _mm256_loadu_pd(Y), y1 = _mm256_loadu_pd(Y + 4);
  const __m256d B = _mm256_set1_pd(t->bound), nB = _mm256_set1_pd(-t->bound);
  for (int e = 0; e < 12; ++e) {
    const int a = phx_hex_edges[e][0], b = phx_hex_edges[e][1];
    const __m256d ax = _mm256_set1_pd(X[a]), ay = _mm256_set1_pd(Y[a]);
    const __m256d dx = _mm256_set1_pd(X[b] - X[a]), dy = _mm256_set1_pd(Y[b] - Y[a]);
    const __m256d d0 = _mm256_sub_pd(_mm256_mul_pd(dx, _mm256_sub_pd(y0, ay)),
                                     _mm256_mul_pd(dy, _mm256_sub_pd(x0, ax)));
    const __m256d d1 = _mm256_sub_pd(_mm256_mul_pd(dx, _mm256_sub_pd(y1, ay)),
                                     _mm256_mul_pd(dy, _mm256_sub_pd(x1, ax)));
    _mm256_storeu_pd(t->det[e], d0);
    _mm256_storeu_pd(t->det[e] + 4, d1);
    const unsigned g = (unsigned)_mm256_movemask_pd(_mm256_cmp_pd(d0, B, _CMP_GT_OQ)) |
                       (unsigned)_mm256_movemask_pd(_mm256_cmp_pd(d1, B, _CMP_GT_OQ)) << 4;
    const unsigned l = (unsigned)_mm256_movemask_pd(_mm256_cmp_pd(d0, nB, _CMP_LT_OQ)) |
                       (unsigned)_mm256_movemask_pd(_mm256_cmp_pd(d1, nB, _CMP_LT_OQ)) << 4;
    t->pos[e >> 3] |= (uint64_t)g << (8 * (e & 7));
    t->neg[e >> 3] |= (uint64_t)l << (8 * (e & 7));
  }
}

typedef void (*filter_fn)(phx_edge_table *, const double *, const double *);
static const struct {
  const char *name, *isa; /* isa: the CPU feature it needs, or NULL */
  filter_fn fn;
} filters[] = {{"scalar", NULL, filter_scalar},
               {"avx2", "avx2", filter_avx2}};
static filter_fn filter_impl = filter_scalar;

static int filter_supported(int i) {
  __builtin_cpu_init();
  return !filters[i].isa || __builtin_cpu_supports("avx2");
}

/* The widest filter the CPU runs, unless PHX_FILTER names another (for measurements). */
static void pick_filter(void) {
  const char *want = getenv("PHX_FILTER");
  for (int i = 0; i < (int)(sizeof filters / sizeof filters[0]); ++i)
    if (filter_supported(i) && (!want || !strcmp(want, filters[i].name)))
      filter_impl = filters[i].fn;
}

const char *phx_filter_select(int i) {
  pthread_once(&tables_once, build_tables);
  if (i < 0 || i >= (int)(sizeof filters / sizeof filters[0]) || !filter_supported(i))
    return NULL;
  filter_impl = filters[i].fn;
  return filters[i].name;
}
#else
static void pick_filter(void) {}
#define filter_impl filter_scalar

const char *phx_filter_select(int i) { return i == 0 ? "scalar" : NULL; }
#endif

void phx_edge_table_init(phx_edge_table *t, const double p[8][3]) {
  pthread_once(&tables_once, build_tables);
  double X[8], Y[8];
  double xlo = p[0][0], xhi = p[0][0], ylo = p[0][1], yhi = p[0][1];
  for (int v = 0; v < 8; ++v) {
    X[v] = p[v][0];
    Y[v] = p[v][1];
    xlo = X[v] < xlo ? X[v] : xlo; /* not fmin: that is a libm call without -ffast-math */
    xhi = X[v] > xhi ? X[v] : xhi;
    ylo = Y[v] < ylo ? Y[v] : ylo;
    yhi = Y[v] > yhi ? Y[v] : yhi;
  }
  t->bound = 7e-16 * (xhi - xlo) * (yhi - ylo);
  t->pos[0] = t->pos[1] = t->neg[0] = t->neg[1] = 0;
  filter_impl(t, X, Y);
  /* The filter leaves near-ties undecided (and an edge's own endpoints, which are never
   * asked for): the exact symbolic predicate decides the rest. */
  uint64_t open[2];
  t->ties = 0;
  for (int w = 0; w < 2; ++w) {
    t->pos[w] &= ~edge_ends[w];
    t->neg[w] &= ~edge_ends[w];
    open[w] = ~(t->pos[w] | t->neg[w] | edge_ends[w]) & (w ? UINT64_C(0xffffffff) : ~UINT64_C(0));
  }
  for (int w = 0; w < 2; ++w)
    for (uint64_t o = open[w]; o; o &= o - 1) {
      const int bit = __builtin_ctzll(o), e = 8 * w + bit / 8, v = bit % 8;
      const int s = phx_orient_sos_slow(p[phx_hex_edges[e][0]], p[phx_hex_edges[e][1]], p[v]);
      t->ties |= phx_orient2d(p[phx_hex_edges[e][0]], p[phx_hex_edges[e][1]], p[v]) == 0;
      t->pos[w] |= (uint64_t)(s > 0) << bit;
      t->neg[w] |= (uint64_t)(s < 0) << bit;
    }
}

int phx_cell_edge_end_on(const double p[8][3], const double box[4]) {
  /* An edge whose line passes through a perspective eye projects to a point: its two
   * ends within 1e-9 of the projected box's diagonal of each other (rounding puts them
   * apart by about 1e-16 of it). A single face seen edge-on is not such a tie: the
   * classification's perturbation handles it, and the fans stay right. */
  const double xlo = box[0], xhi = box[1], ylo = box[2], yhi = box[3];
  const double near2 = 1e-18 * ((xhi - xlo) * (xhi - xlo) + (yhi - ylo) * (yhi - ylo));
  for (int e = 0; e < 12; ++e) {
    const double *a = p[phx_hex_edges[e][0]], *b = p[phx_hex_edges[e][1]];
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    if (dx * dx + dy * dy <= near2) return 1;
  }
  return 0;
}

double phx_edge_det(const phx_edge_table *t, int a, int b, int v) {
  const int id = edge_id[a][b];
  const double det = t->det[(id > 0 ? id : -id) - 1][v];
  return id > 0 ? det : -det;
}

/* orient(a, b, v) where a-b is an edge of the hexahedron and v is not on it. */
static inline int edge_sign(const phx_edge_table *S, int a, int b, int v) {
  const int id = edge_id[a][b];
  const int e = (id > 0 ? id : -id) - 1;
  const int s =
      (int)((phx_sign_byte(S->pos, e) >> v) & 1) - (int)((phx_sign_byte(S->neg, e) >> v) & 1);
  return id > 0 ? s : -s;
}

/* Whether edges ab and cd (edges of the cell, in cell numbering) cross properly. */
static inline int crosses(const phx_edge_table *S, int a, int b, int c, int d) {
  return edge_sign(S, a, b, c) * edge_sign(S, a, b, d) < 0 &&
         edge_sign(S, c, d, a) * edge_sign(S, c, d, b) < 0;
}

/* Crossing test in the table's labels, through the permutation R. */
static inline int crosses_l(const phx_edge_table *S, const uint8_t R[8], int a, int b, int c, int d) {
  return crosses(S, R[a], R[b], R[c], R[d]);
}

/* ------------------------------------------------------------ count 0 */

/*
 * The convex-octagon case: order the eight projected vertices counter-clockwise (gift
 * wrapping with the same symbolic predicate) and relabel them so that the four interior
 * edges are 0-3, 1-6, 2-5 and 4-7 (DESIGN.md). Returns 0 when the outline is not such an
 * octagon.
 */
static int octagon_order(uint8_t perm[8], const double p[8][3]) {
  uint8_t hull[8];
  int cur = 0, n = 0;
  do {
    if (n == 8) return 0;
    hull[n++] = (uint8_t)cur;
    int next = cur == 0 ? 1 : 0;
    for (int k = 0; k < 8; ++k) {
      if (k == cur || k == next) continue;
      if (phx_sos_sign(p[cur], p[next], p[k]) < 0) next = k;
    }
    cur = next;
  } while (cur != 0);
  if (n != 8) return 0;
  /* Position of each cell vertex on the hull. */
  int pos[8];
  for (int i = 0; i < 8; ++i) pos[hull[i]] = i;
  /* Each interior edge joins positions i and i +- 3. The edge at hull position 0 decides
   * the reflection. */
  int reflect = -1;
  for (int e = 0; e < 12; ++e) {
    const int i = pos[phx_hex_edges[e][0]], j = pos[phx_hex_edges[e][1]];
    const int d = (j - i + 8) % 8;
    if (d == 1 || d == 7) continue;
    if (d != 3 && d != 5) return 0;
    if (i == 0 || j == 0) {
      const int other = i == 0 ? j : i;
      reflect = other == 5;
    }
  }
  if (reflect < 0) return 0;
  for (int i = 0; i < 8; ++i) perm[i] = hull[reflect ? (8 - i) % 8 : i];
  /* With that labelling the interior edges must be exactly 0-3, 1-6, 2-5, 4-7. */
  static const uint8_t want[4][2] = {{0, 3}, {1, 6}, {2, 5}, {4, 7}};
  int label[8];
  for (int i = 0; i < 8; ++i) label[perm[i]] = i;
  int found = 0;
  for (int e = 0; e < 12; ++e) {
    const int i = label[phx_hex_edges[e][0]], j = label[phx_hex_edges[e][1]];
    const int d = (j - i + 8) % 8;
    if (d == 1 || d == 7) continue;
    for (int w = 0; w < 4; ++w)
      if ((i == want[w][0] && j == want[w][1]) || (i == want[w][1] && j == want[w][0]))
        ++found;
  }
  return found == 4;
}

/* -------------------------------------------------------- classification */

static int set_case(phx_hex_class *out, phx_case kase, const uint8_t *perm) {
  out->kase = kase;
  for (int i = 0; i < 8; ++i) out->perm[i] = perm ? perm[i] : (uint8_t)i;
  return (int)kase;
}

int phx_classify_hex(phx_hex_class *out, const double p[8][3]) {
  /* Non-finite or out-of-range coordinates (see phx_coords_in_range). */
  if (!phx_coords_in_range(&p[0][0], 24)) return set_case(out, PHX_CASE_DEGENERATE, NULL);
  phx_edge_table t;
  phx_edge_table_init(&t, p);
  return phx_classify_table(out, &t, p);
}

int phx_classify_table(phx_hex_class *out, const phx_edge_table *S, const double p[8][3]) {
  /* A zero sign means an edge and a third vertex are collinear in 3D, which is what two
   * coincident vertices also give (each vertex has an edge not through the other): a
   * degenerate cell. */
  if ((S->pos[0] | S->neg[0] | edge_ends[0]) != ~UINT64_C(0) ||
      (S->pos[1] | S->neg[1] | edge_ends[1]) != UINT64_C(0xffffffff))
    return set_case(out, PHX_CASE_DEGENERATE, NULL);

  /* 1. All six faces convex, with their orientation (front or back facing): each edge of
   *    the face has the face's next-but-one vertex on the same side, which is a fixed set
   *    of four bits of the sign masks per face (conv_fwd for edges the face runs as
   *    listed, conv_rev for the others). */
  int face_sign[6];
  for (int f = 0; f < 6; ++f) {
    const uint64_t *F = conv_fwd[f], *R = conv_rev[f];
    const int l = ((S->pos[0] & F[0]) == F[0]) & ((S->pos[1] & F[1]) == F[1]) &
                  ((S->neg[0] & R[0]) == R[0]) & ((S->neg[1] & R[1]) == R[1]);
    const int r = ((S->neg[0] & F[0]) == F[0]) & ((S->neg[1] & F[1]) == F[1]) &
                  ((S->pos[0] & R[0]) == R[0]) & ((S->pos[1] & R[1]) == R[1]);
    if (!l && !r) return set_case(out, PHX_CASE_NONCONVEX, NULL);
    face_sign[f] = l ? 1 : -1;
  }

  /* 2. The first face that strictly contains one of the other four vertices: v is inside
   *    when it is on the face's side of all four of its edges. */
  for (int f = 0; f < 6; ++f) {
    unsigned in = 0xffu;
    for (int k = 0; k < 4; ++k) {
      /* Left of the k-th directed edge: pos when the face runs it as listed. */
      const int want_pos = face_rev[f][k] == (face_sign[f] < 0);
      in &= phx_sign_byte(want_pos ? S->pos : S->neg, face_edge[f][k]);
    }
    const unsigned face_mask = (1u << phx_hex_faces[f][0]) | (1u << phx_hex_faces[f][1]) |
                               (1u << phx_hex_faces[f][2]) | (1u << phx_hex_faces[f][3]);
    in &= ~face_mask & 0xffu;
    if (!in) continue;
    int inside[4], count = 0;
    for (int v = 0; v < 8; ++v)
      if ((in >> v) & 1) inside[count++] = v;

    if (count == 1) {
      const uint8_t *R = rotations[rot1[f][inside[0]]];
      /* 3. Count 1: which of 01, 12, 15 the edges 7-4 and 7-6 cross. */
      const int x74_01 = crosses_l(S, R, 7, 4, 0, 1);
      const int x76_12 = crosses_l(S, R, 7, 6, 1, 2);
      if (x74_01 && x76_12) return set_case(out, PHX_CASE_STANDARD, R);
      if (x76_12 && crosses_l(S, R, 7, 4, 1, 2)) {
        if (crosses_l(S, R, 7, 4, 1, 5)) return set_case(out, PHX_CASE_A, R);
        if (crosses_l(S, R, 1, 2, 0, 4)) return set_case(out, PHX_CASE_C, R);
        return set_case(out, PHX_CASE_UNCLASSIFIED, R);
      }
      if (x74_01 && crosses_l(S, R, 7, 6, 0, 1)) {
        if (crosses_l(S, R, 7, 6, 1, 5)) return set_case(out, PHX_CASE_B, R);
        if (crosses_l(S, R, 0, 1, 2, 6)) return set_case(out, PHX_CASE_D, R);
        return set_case(out, PHX_CASE_UNCLASSIFIED, R);
      }
      return set_case(out, PHX_CASE_UNCLASSIFIED, R);
    }
    if (count == 2) {
      int r = rot2[f][inside[0]][inside[1]];
      if (r < 0) r = rot2[f][inside[1]][inside[0]];
      if (r < 0) return set_case(out, PHX_CASE_UNCLASSIFIED, NULL); /* a diagonal pair */
      const uint8_t *R = rotations[r];
      if (crosses_l(S, R, 7, 4, 0, 1) && crosses_l(S, R, 6, 5, 0, 1))
        return set_case(out, PHX_CASE_COUNT2, R);
      return set_case(out, PHX_CASE_UNCLASSIFIED, R);
    }
    if (count == 4) return set_case(out, PHX_CASE_COUNT4, rotations[rot4[f]]);
    return set_case(out, PHX_CASE_UNCLASSIFIED, NULL); /* count 3 */
  }

  /* Count 0: a convex octagon. */
  uint8_t perm[8];
  if (octagon_order(perm, p)) return set_case(out, PHX_CASE_COUNT0, perm);
  return set_case(out, PHX_CASE_UNCLASSIFIED, NULL);
}

const char *phx_case_name(phx_case kase) {
  static const char *names[PHX_CASE_COUNT_] = {
      "degenerate", "nonconvex", "standard", "alt_a",  "alt_b",       "alt_c",
      "alt_d",      "count2",    "count4",   "count0", "unclassified"};
  return (unsigned)kase < PHX_CASE_COUNT_ ? names[kase] : "invalid";
}

int phx_case_is_fans(phx_case kase) {
  return kase >= PHX_CASE_STANDARD && kase <= PHX_CASE_COUNT0;
}
