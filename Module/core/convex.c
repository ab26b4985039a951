/*
 * convex.c - is a block's boundary convex? (phx_sort.h, phx_boundary_convex)
 *
 * The boundary quads are split into their min-id triangles, oriented outwards (away from
 * their cell's centroid), and every edge must be shared by exactly two of them with a
 * convex (or flat) dihedral: the far vertex of each triangle on the inner side of the
 * other's plane. A closed surface that is locally convex at every edge and does not cross
 * itself bounds a convex body (Tietze); a structured block's boundary is such a surface
 * unless its cells are tangled, which this test does not look for.
 */
#include "phx_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct tri {
  int64_t id[3];
  double n[3]; /* outward normal (not normalised) */
} tri;

typedef struct edge_slot {
  int64_t a, b; /* point ids, a < b; a = -1: empty */
  int64_t t[2]; /* triangles */
  int count;
} edge_slot;

static const double *point(const phx_block *B, int64_t id) {
  return B->xyz + 3 * (id - B->id_offset);
}

static size_t slot_of(const edge_slot *tab, size_t cap, int64_t a, int64_t b) {
  uint64_t h = (uint64_t)a * 0x9E3779B97F4A7C15ull ^ ((uint64_t)b + 0x632BE59BD9B4E019ull) * 0xBF58476D1CE4E5B9ull;
  size_t s = (size_t)(h ^ (h >> 29)) & (cap - 1);
  while (tab[s].a >= 0 && (tab[s].a != a || tab[s].b != b)) s = (s + 1) & (cap - 1);
  return s;
}

int phx_boundary_convex(const phx_block *B) {
  if (!B || !B->xyz) return 0;
  for (int a = 0; a < 3; ++a)
    if (B->dims[a] < 2) return 0;
  const int64_t n[3] = {B->dims[0] - 1, B->dims[1] - 1, B->dims[2] - 1};
  const int64_t nfaces = 2 * (n[0] * n[1] + n[1] * n[2] + n[0] * n[2]);
  tri *tris = malloc((size_t)(2 * nfaces) * sizeof *tris);
  size_t cap = 16;
  while (cap < (size_t)(6 * nfaces)) cap *= 2;
  edge_slot *tab = malloc(cap * sizeof *tab);
  if (!tris || !tab) {
    free(tris);
    free(tab);
    return 0;
  }
  for (size_t s = 0; s < cap; ++s) tab[s].a = -1;
  int64_t nt = 0;
  int convex = 1;
  /* The six sides: axis a at index 0 or n[a]; (u, v) the other two axes. */
  for (int side = 0; side < 6 && convex; ++side) {
    const int a = side / 2, u = (a + 1) % 3, v = (a + 2) % 3;
    const int64_t at = side & 1 ? n[a] : 0;
    for (int64_t jv = 0; jv < n[v] && convex; ++jv)
      for (int64_t ju = 0; ju < n[u] && convex; ++ju) {
        int64_t q[4];
        for (int c = 0; c < 4; ++c) {
          int64_t ijk[3];
          ijk[a] = at;
          ijk[u] = ju + (c == 1 || c == 2);
          ijk[v] = jv + (c >= 2);
          q[c] = B->id_offset + ijk[0] + B->dims[0] * (ijk[1] + B->dims[1] * ijk[2]);
        }
        /* The cell behind the face: its centroid decides the outward side. */
        double cen[3] = {0, 0, 0};
        for (int c = 0; c < 8; ++c) {
          int64_t ijk[3];
          ijk[a] = (side & 1 ? n[a] - 1 : 0) + ((c >> 2) & 1);
          ijk[u] = ju + (c & 1);
          ijk[v] = jv + ((c >> 1) & 1);
          const double *p = B->xyz + 3 * (ijk[0] + B->dims[0] * (ijk[1] + B->dims[1] * ijk[2]));
          for (int k = 0; k < 3; ++k) cen[k] += p[k] / 8;
        }
        int lo = 0;
        for (int c = 1; c < 4; ++c)
          if (q[c] < q[lo]) lo = c;
        const int64_t t2[2][3] = {{q[lo], q[(lo + 1) & 3], q[(lo + 2) & 3]},
                                  {q[lo], q[(lo + 2) & 3], q[(lo + 3) & 3]}};
        for (int k = 0; k < 2 && convex; ++k) {
          tri *t = &tris[nt];
          memcpy(t->id, t2[k], sizeof t->id);
          const double *p0 = point(B, t->id[0]), *p1 = point(B, t->id[1]), *p2 = point(B, t->id[2]);
          double e1[3], e2[3], d[3];
          for (int c = 0; c < 3; ++c) {
            e1[c] = p1[c] - p0[c];
            e2[c] = p2[c] - p0[c];
            d[c] = cen[c] - p0[c];
          }
          t->n[0] = e1[1] * e2[2] - e1[2] * e2[1];
          t->n[1] = e1[2] * e2[0] - e1[0] * e2[2];
          t->n[2] = e1[0] * e2[1] - e1[1] * e2[0];
          const double side_of_cell = t->n[0] * d[0] + t->n[1] * d[1] + t->n[2] * d[2];
          if (!(fabs(side_of_cell) > 0) || !isfinite(side_of_cell)) {
            convex = 0; /* a degenerate face or cell: not a clean closed surface */
            break;
          }
          if (side_of_cell > 0)
            for (int c = 0; c < 3; ++c) t->n[c] = -t->n[c];
          for (int e = 0; e < 3; ++e) {
            int64_t x = t->id[e], y = t->id[(e + 1) % 3];
            if (x > y) {
              const int64_t z = x;
              x = y;
              y = z;
            }
            edge_slot *es = &tab[slot_of(tab, cap, x, y)];
            if (es->a < 0) {
              es->a = x;
              es->b = y;
              es->count = 0;
            }
            if (es->count < 2) es->t[es->count] = nt;
            if (++es->count > 2) convex = 0; /* non-manifold: a seam or a collapse */
          }
          ++nt;
        }
      }
  }
  /* Every edge twice, and convex there. */
  for (size_t s = 0; s < cap && convex; ++s) {
    if (tab[s].a < 0) continue;
    if (tab[s].count != 2) {
      convex = 0;
      break;
    }
    for (int k = 0; k < 2 && convex; ++k) {
      const tri *A = &tris[tab[s].t[k]], *Bt = &tris[tab[s].t[!k]];
      int64_t far = -1;
      for (int c = 0; c < 3; ++c)
        if (Bt->id[c] != tab[s].a && Bt->id[c] != tab[s].b) far = Bt->id[c];
      const double *p0 = point(B, A->id[0]), *pf = point(B, far);
      double d[3], dn = 0, nn = 0, above = 0;
      for (int c = 0; c < 3; ++c) {
        d[c] = pf[c] - p0[c];
        above += A->n[c] * d[c];
        dn += d[c] * d[c];
        nn += A->n[c] * A->n[c];
      }
      /* Beyond the plane by more than rounding (a relative 1e-10): a concave edge. */
      if (above > 1e-10 * sqrt(dn * nn)) convex = 0;
    }
  }
  free(tris);
  free(tab);
  return convex;
}
