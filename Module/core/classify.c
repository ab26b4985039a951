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
static pthread_once_t tables_once = PTHREAD_ONCE_INIT;

static void build_tables(void) {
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
    edge_id[phx_hex_edges[e][0]][phx_hex_edges[e][1]] = (int8_t)(e + 1);
    edge_id[phx_hex_edges[e][1]][phx_hex_edges[e][0]] = (int8_t)(-(e + 1));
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

/* ----------------------------------------------------- memoised signs */

/* Signs of orient(edge a->b, vertex v) for the twelve edges, filled on demand. */
typedef struct signs {
  const double (*p)[3];
  int8_t s[12][8]; /* 2 = not yet computed */
} signs;

static void signs_init(signs *S, const double p[8][3]) {
  S->p = p;
  memset(S->s, 2, sizeof S->s);
}

/* orient(a, b, v) where a-b is an edge of the hexahedron. */
static int edge_sign(signs *S, int a, int b, int v) {
  const int id = edge_id[a][b];
  const int e = (id > 0 ? id : -id) - 1;
  int s = S->s[e][v];
  if (s == 2) {
    s = phx_sos_sign(S->p[phx_hex_edges[e][0]], S->p[phx_hex_edges[e][1]], S->p[v]);
    S->s[e][v] = (int8_t)s;
  }
  return id > 0 ? s : -s;
}

/* Whether edges ab and cd (edges of the cell, in cell numbering) cross properly. */
static int crosses(signs *S, int a, int b, int c, int d) {
  return edge_sign(S, a, b, c) * edge_sign(S, a, b, d) < 0 &&
         edge_sign(S, c, d, a) * edge_sign(S, c, d, b) < 0;
}

/* Crossing test in the table's labels, through the permutation R. */
static int crosses_l(signs *S, const uint8_t R[8], int a, int b, int c, int d) {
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
  pthread_once(&tables_once, build_tables);

  for (int v = 0; v < 8; ++v)
    if (!isfinite(p[v][0]) || !isfinite(p[v][1]) || !isfinite(p[v][2]))
      return set_case(out, PHX_CASE_DEGENERATE, NULL);
  for (int a = 0; a < 8; ++a)
    for (int b = a + 1; b < 8; ++b)
      if (p[a][0] == p[b][0] && p[a][1] == p[b][1] && p[a][2] == p[b][2])
        return set_case(out, PHX_CASE_DEGENERATE, NULL);

  signs S;
  signs_init(&S, p);

  /* 1. All six faces convex, with their orientation (front or back facing). A zero sign
   *    means three vertices of a face are collinear in 3D: a degenerate cell. */
  int face_sign[6];
  for (int f = 0; f < 6; ++f) {
    const uint8_t *F = phx_hex_faces[f];
    const int s0 = edge_sign(&S, F[0], F[1], F[2]);
    const int s1 = edge_sign(&S, F[1], F[2], F[3]);
    const int s2 = edge_sign(&S, F[2], F[3], F[0]);
    const int s3 = edge_sign(&S, F[3], F[0], F[1]);
    if (!s0 || !s1 || !s2 || !s3) return set_case(out, PHX_CASE_DEGENERATE, NULL);
    if (s0 != s1 || s1 != s2 || s2 != s3) return set_case(out, PHX_CASE_NONCONVEX, NULL);
    face_sign[f] = s0;
  }

  /* 2. The first face that strictly contains one of the other four vertices. */
  for (int f = 0; f < 6; ++f) {
    const uint8_t *F = phx_hex_faces[f];
    int inside[4], count = 0;
    for (int v = 0; v < 8; ++v) {
      if (v == F[0] || v == F[1] || v == F[2] || v == F[3]) continue;
      int in = 1;
      for (int k = 0; k < 4 && in; ++k) {
        const int s = edge_sign(&S, F[k], F[(k + 1) & 3], v);
        if (!s) return set_case(out, PHX_CASE_DEGENERATE, NULL);
        in = s == face_sign[f];
      }
      if (in) inside[count++] = v;
    }
    if (count == 0) continue;

    if (count == 1) {
      const uint8_t *R = rotations[rot1[f][inside[0]]];
      /* 3. Count 1: which of 01, 12, 15 the edges 7-4 and 7-6 cross. */
      const int x74_01 = crosses_l(&S, R, 7, 4, 0, 1);
      const int x76_12 = crosses_l(&S, R, 7, 6, 1, 2);
      if (x74_01 && x76_12) return set_case(out, PHX_CASE_STANDARD, R);
      if (x76_12 && crosses_l(&S, R, 7, 4, 1, 2)) {
        if (crosses_l(&S, R, 7, 4, 1, 5)) return set_case(out, PHX_CASE_A, R);
        if (crosses_l(&S, R, 1, 2, 0, 4)) return set_case(out, PHX_CASE_C, R);
        return set_case(out, PHX_CASE_UNCLASSIFIED, R);
      }
      if (x74_01 && crosses_l(&S, R, 7, 6, 0, 1)) {
        if (crosses_l(&S, R, 7, 6, 1, 5)) return set_case(out, PHX_CASE_B, R);
        if (crosses_l(&S, R, 0, 1, 2, 6)) return set_case(out, PHX_CASE_D, R);
        return set_case(out, PHX_CASE_UNCLASSIFIED, R);
      }
      return set_case(out, PHX_CASE_UNCLASSIFIED, R);
    }
    if (count == 2) {
      int r = rot2[f][inside[0]][inside[1]];
      if (r < 0) r = rot2[f][inside[1]][inside[0]];
      if (r < 0) return set_case(out, PHX_CASE_UNCLASSIFIED, NULL); /* a diagonal pair */
      const uint8_t *R = rotations[r];
      if (crosses_l(&S, R, 7, 4, 0, 1) && crosses_l(&S, R, 6, 5, 0, 1))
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
