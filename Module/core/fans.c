/*
 * fans.c - the triangle fans and strips of each projected-hexahedron case, with front and
 * back depth at every fan vertex (Laney et al., "Hardware Accelerated Simulated
 * Radiography", 2005, section 4; the case table and its corrections are DESIGN.md's).
 *
 * In a parallel view the thickness is linear over each region cut out by the 12 projected
 * edges when faces are planar, so exact values at the fan vertices give exact thickness
 * everywhere. Vertex values:
 *  - silhouette vertex: front = back = its own depth;
 *  - crossing of edges ab and cd: the depth of each edge at the crossing;
 *  - interior original vertex: its own depth and that of its ray face at its position.
 * All interpolation is done in w (linear in the image for parallel and perspective views
 * alike) and converted to eye depth at the end, so vertex depths are exact in both.
 */
#include "phx_internal.h"

#include <string.h>

enum { MAX_NEW = 4, MAX_INTERIOR = 4 };

typedef struct case_table {
  uint8_t nnew;                 /* new vertices 8, 9, ... */
  uint8_t cross[MAX_NEW][4];    /* vertex 8 + i is edge (0,1) x edge (2,3) */
  uint8_t ninterior;            /* interior original vertices and their ray face */
  uint8_t interior[MAX_INTERIOR];
  uint8_t ray_face[MAX_INTERIOR][4];
  uint8_t nlist;
  uint8_t strip_mask;
  uint8_t len[PHX_MAX_FAN_LISTS];
  uint8_t index[PHX_MAX_FAN_INDICES];
} case_table;

/* Indexed by phx_case - PHX_CASE_STANDARD. Labels are the table's (after the rotation). */
static const case_table tables[8] = {
    /* standard: 8 = 74x01, 9 = 76x12 */
    {2, {{7, 4, 0, 1}, {7, 6, 1, 2}}, 2, {7, 1}, {{0, 1, 2, 3}, {4, 5, 6, 7}}, 2, 0, {8, 8},
     {8, 1, 5, 4, 0, 3, 7, 1, 9, 7, 3, 2, 6, 5, 1, 7}},
    /* A: 8 = 74x12, 9 = 76x12, 10 = 74x15 */
    {3, {{7, 4, 1, 2}, {7, 6, 1, 2}, {7, 4, 1, 5}}, 2, {7, 1}, {{0, 1, 2, 3}, {3, 0, 4, 7}},
     3, 0, {9, 5, 6},
     {9, 6, 2, 3, 7, 8, 10, 5, 6, 8, 7, 3, 0, 1, 10, 8, 1, 0, 4, 5}},
    /* B: 8 = 74x01, 9 = 76x01, 10 = 76x15 */
    {3, {{7, 4, 0, 1}, {7, 6, 0, 1}, {7, 6, 1, 5}}, 2, {7, 1}, {{0, 1, 2, 3}, {2, 3, 7, 6}},
     3, 0, {9, 5, 6},
     {10, 5, 6, 2, 1, 9, 8, 4, 5, 9, 1, 2, 3, 7, 8, 9, 7, 3, 0, 4}},
    /* C: 8 = 74x12, 9 = 76x12, 10 = 12x04 */
    {3, {{7, 4, 1, 2}, {7, 6, 1, 2}, {1, 2, 0, 4}}, 2, {7, 4}, {{0, 1, 2, 3}, {1, 2, 6, 5}},
     2, 0, {9, 9},
     {9, 2, 3, 7, 8, 4, 5, 6, 2, 10, 7, 3, 0, 1, 5, 4, 8, 7}},
    /* D: 8 = 74x01, 9 = 76x01, 10 = 01x26 */
    {3, {{7, 4, 0, 1}, {7, 6, 0, 1}, {0, 1, 2, 6}}, 2, {7, 6}, {{0, 1, 2, 3}, {0, 1, 5, 4}},
     2, 0, {9, 9},
     {8, 4, 0, 3, 7, 9, 6, 5, 4, 10, 6, 9, 7, 3, 2, 1, 5, 6}},
    /* count 2: 8 = 74x01, 9 = 65x01; a fan and a strip */
    {2, {{7, 4, 0, 1}, {6, 5, 0, 1}}, 2, {6, 7}, {{0, 1, 2, 3}, {0, 1, 2, 3}}, 2, 2, {8, 8},
     {7, 8, 0, 3, 2, 6, 9, 8, 0, 4, 8, 5, 9, 1, 6, 2}},
    /* count 4 */
    {0, {{0}}, 4, {4, 5, 6, 7}, {{0, 1, 2, 3}, {0, 1, 2, 3}, {0, 1, 2, 3}, {0, 1, 2, 3}}, 2,
     0, {8, 6},
     {4, 0, 3, 7, 6, 5, 1, 0, 6, 7, 3, 2, 1, 5}},
    /* count 0 (octagon labels): 8 = 03x16, 9 = 03x25, 10 = 47x25, 11 = 47x16 */
    {4, {{0, 3, 1, 6}, {0, 3, 2, 5}, {4, 7, 2, 5}, {4, 7, 1, 6}}, 0, {0}, {{0}}, 2, 2, {9, 9},
     {8, 0, 1, 2, 9, 10, 11, 7, 0, 7, 6, 11, 5, 10, 4, 9, 3, 2}},
};

/* w of edge ab where it crosses edge cd, and the crossing's image position; all four are
 * cell vertices and both are edges, so the orientations come from the table. Returns 0
 * when the edge lies on the other's line (both orientations exactly zero). */
static int edge_at_crossing(double *w, double xy[2], double lam[2], const phx_edge_table *t,
                            const double p[8][3], int a, int b, int c, int d) {
  /* s = |oa| / (|oa| + |ob|) has an absolute error below 2 bound / (|oa| + |ob|): accept
   * the filtered values when that is under 2^-40, else evaluate exactly. */
  double oa = fabs(phx_edge_det(t, c, d, a)), ob = fabs(phx_edge_det(t, c, d, b));
  if (oa + ob <= 0x1p40 * t->bound) {
    oa = fabs(phx_orient2d_value(p[c], p[d], p[a]));
    ob = fabs(phx_orient2d_value(p[c], p[d], p[b]));
  }
  double q[3];
  if (!phx_crossing_point(q, p[a], p[b], oa, ob)) return 0;
  phx_crossing_weights(lam, oa, ob);
  *w = q[2];
  if (xy) {
    xy[0] = q[0];
    xy[1] = q[1];
  }
  return 1;
}

/* w of the quad face f (cell vertices) at the image position of v, on the face's triangle
 * (split along the diagonal from its lowest global id) that contains v. */
static int face_w_at(double *w, int tri[3], double lam[3], const uint8_t f[4],
                     const phx_edge_table *t, const double p[8][3], const int64_t *ids, int v) {
  int lo = 0;
  for (int k = 1; k < 4; ++k)
    if ((ids ? ids[f[k]] : f[k]) < (ids ? ids[f[lo]] : f[lo])) lo = k;
  /* Diagonal from corner lo to lo+2; the triangles are (lo, lo+1, lo+2), (lo, lo+3, lo+2). */
  const int a = f[lo], c = f[(lo + 2) & 3];
  const int b1 = f[(lo + 1) & 3], b3 = f[(lo + 3) & 3];
  const int b = phx_sos_sign(p[a], p[c], p[v]) == phx_sos_sign(p[a], p[c], p[b1]) ? b1 : b3;
  /* Barycentric weights: a-b and b-c are edges of the cell, c-a is the diagonal. */
  /* Same-signed weights: their ratios are accurate when their sum is large against the
   * filter's bound (as for the crossings); otherwise all three are evaluated exactly. */
  double la = phx_edge_det(t, b, c, v), lc = phx_edge_det(t, a, b, v);
  /* orient(c, a, v) = -(c - a) x (v - a), filtered like the table's entries (all three
   * points are cell vertices, so the same bound holds). */
  double lb = -((p[c][0] - p[a][0]) * (p[v][1] - p[a][1]) -
                (p[c][1] - p[a][1]) * (p[v][0] - p[a][0]));
  if (fabs(la) + fabs(lb) + fabs(lc) <= 0x1p40 * t->bound) {
    la = phx_orient2d_value(p[b], p[c], p[v]);
    lb = phx_orient2d_value(p[c], p[a], p[v]);
    lc = phx_orient2d_value(p[a], p[b], p[v]);
  }
  const double sum = la + lb + lc;
  if (sum == 0 || !isfinite(sum)) return 0;
  *w = (la * p[a][2] + lb * p[b][2] + lc * p[c][2]) / sum;
  tri[0] = a;
  tri[1] = b;
  tri[2] = c;
  lam[0] = la / sum;
  lam[1] = lb / sum;
  lam[2] = lc / sum;
  return isfinite(*w);
}

double phx_fan_vertex_value(const phx_fan_vertex *v, int end, const double values[8]) {
  if (!v->has_at || end < 0 || end > 1) return NAN;
  double s = 0;
  for (int k = 0; k < 3; ++k) s += (double)v->at_w[end][k] * values[v->at_v[end][k]];
  return s;
}

int phx_emit_fans(phx_fans *out, const phx_hex_class *c, const double p[8][3],
                  const int64_t ids[8], const phx_view *view) {
  out->nvert = out->nlist = out->strip_mask = out->tet = out->window = out->exact = 0;
  out->exact_tris = 0;
  if (!phx_case_is_fans(c->kase) || !view || !phx_coords_in_range(&p[0][0], 24))
    return PHX_E_INVALID;
  phx_edge_table t;
  phx_edge_table_init(&t, p);
  return phx_emit_table(out, c, &t, p, ids, view);
}

int phx_emit_table(phx_fans *out, const phx_hex_class *c, const phx_edge_table *t,
                   const double p[8][3], const int64_t ids[8], const phx_view *view) {
  out->nvert = out->nlist = out->strip_mask = out->tet = out->window = 0;
  out->exact = (uint8_t)(t->ties != 0);
  out->exact_tris = 0;
  const case_table *T = &tables[c->kase - PHX_CASE_STANDARD];
  const uint8_t *R = c->perm;

  for (int L = 0; L < 8; ++L) phx_set_rim_vertex(&out->vert[L], view, p, R[L]);
  const double one[1] = {1.0};
  for (int i = 0; i < T->ninterior; ++i) {
    const int v = R[T->interior[i]];
    uint8_t f[4];
    for (int k = 0; k < 4; ++k) f[k] = R[T->ray_face[i][k]];
    double wf, lam[3];
    int tri[3];
    if (!face_w_at(&wf, tri, lam, f, t, p, ids, v)) return PHX_E_INVALID;
    phx_fan_vertex *o = &out->vert[T->interior[i]];
    phx_set_vertex(o, view, p[v][0], p[v][1], p[v][2], wf);
    phx_set_ends(o, view, p, p[v][2], &v, one, 1, wf, tri, lam, 3);
  }
  for (int i = 0; i < T->nnew; ++i) {
    const uint8_t *X = T->cross[i];
    const int a = R[X[0]], b = R[X[1]], cc = R[X[2]], d = R[X[3]];
    double w0, w1, xy[2], l0[2], l1[2];
    if (!edge_at_crossing(&w0, xy, l0, t, p, a, b, cc, d) ||
        !edge_at_crossing(&w1, NULL, l1, t, p, cc, d, a, b))
      return PHX_E_INVALID;
    phx_set_vertex(&out->vert[8 + i], view, xy[0], xy[1], w0, w1);
    const int e0[2] = {a, b}, e1[2] = {cc, d};
    phx_set_ends(&out->vert[8 + i], view, p, w0, e0, l0, 2, w1, e1, l1, 2);
  }
  out->nvert = (uint8_t)(8 + T->nnew);

  int n = 0, tris = 0;
  for (int l = 0; l < T->nlist; ++l) {
    out->start[l] = (uint8_t)n;
    n += T->len[l];
    tris += T->len[l] - 2;
  }
  memcpy(out->index, T->index, sizeof out->index);
  out->start[T->nlist] = (uint8_t)n;
  out->nlist = T->nlist;
  out->strip_mask = T->strip_mask;
  return tris;
}

int phx_fans_triangles(uint8_t tri[][3], const phx_fans *fans) {
  int n = 0;
  for (int l = 0; l < fans->nlist; ++l) {
    const uint8_t *idx = fans->index + fans->start[l];
    const int len = fans->start[l + 1] - fans->start[l];
    const int strip = (fans->strip_mask >> l) & 1;
    for (int k = 0; k + 2 < len; ++k) {
      uint8_t t[3];
      if (strip) {
        t[0] = idx[k];
        t[1] = idx[k + 1];
        t[2] = idx[k + 2];
      } else {
        t[0] = idx[0];
        t[1] = idx[k + 1];
        t[2] = idx[k + 2];
      }
      const double a[2] = {fans->vert[t[0]].x, fans->vert[t[0]].y};
      const double b[2] = {fans->vert[t[1]].x, fans->vert[t[1]].y};
      const double c[2] = {fans->vert[t[2]].x, fans->vert[t[2]].y};
      const int s = phx_orient2d(a, b, c);
      if (s == 0) continue;
      if (n == PHX_MAX_FAN_TRIANGLES) return n; /* cannot happen: bounded by the tables */
      tri[n][0] = t[0];
      tri[n][1] = s > 0 ? t[1] : t[2];
      tri[n][2] = s > 0 ? t[2] : t[1];
      ++n;
    }
  }
  return n;
}

int phx_fans_pack(float *out, const phx_fans *fans) {
  uint8_t tri[PHX_MAX_FAN_TRIANGLES][3];
  const int n = phx_fans_triangles(tri, fans);
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const phx_fan_vertex *v = &fans->vert[tri[t][k]];
      float *o = out + 12 * t + 4 * k;
      o[0] = (float)v->x;
      o[1] = (float)v->y;
      o[2] = (float)v->front;
      o[3] = (float)v->back;
    }
  return n;
}

/* ---------------------------------------------- the fans' thickness error bound */

/*
 * Why this bounds the error (docs/accuracy.md, "Auto thickness"). A fan triangle T lies in
 * one region cut out by the 12 projected edges, so its rays enter through one face F and
 * leave through one face B, whose projected quads contain T. Each face is two triangles
 * a b c, a c d along its min-id diagonal a c, so its w over its quad is the plane of a b c
 * plus r = g on d's side of the line a c and 0 on b's, where g, the plane of a c d minus
 * that of a b c, is linear and 0 on a c. The fans are exact at their vertices (DESIGN.md)
 * and linear over T, so they miss F's w by interp(r) - r, with r = max(0, g) or min(0, g).
 * Since g is linear, interp(g+) - g+ = interp(g-) - g-, so the miss is at most
 * min(max g+, max g-) over T's three vertices: 0 unless the diagonal's line crosses T.
 * The same for B; the bound is the largest sum over the triangles.
 */
typedef struct face_g {
  double ax, ay, cx, cy, k; /* g(x, y) = k cross(c - a, (x, y) - a) */
  double qx[4], qy[4];      /* the projected quad, counter-clockwise */
} face_g;

/* 0: planar (g = 0), 1: g set, -1: non-planar and seen exactly edge-on (no bound). */
static int face_setup(face_g *F, const double p[8][3], const int64_t ids[8], int f) {
  const uint8_t *q = phx_hex_faces[f];
  /* Rotate the cycle so that the diagonal is a - c. */
  int lo = 0;
  for (int k = 1; k < 4; ++k)
    if ((ids ? ids[q[k]] : q[k]) < (ids ? ids[q[lo]] : q[lo])) lo = k;
  const int r = lo & 1;
  const double *a = p[q[r]], *b = p[q[r + 1]], *c = p[q[r + 2]], *d = p[q[(r + 3) & 3]];
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double t[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  const double det = u[0] * (v[1] * t[2] - v[2] * t[1]) - u[1] * (v[0] * t[2] - v[2] * t[0]) +
                     u[2] * (v[0] * t[1] - v[1] * t[0]);
  if (det == 0) return 0; /* planar (to rounding): no error, even edge-on */
  const double abc = u[0] * v[1] - u[1] * v[0], acd = v[0] * t[1] - v[1] * t[0];
  if (abc == 0 || acd == 0) return -1;
  /* g(d) = det / abc, the w of d off the plane of a b c, and g is linear in
   * cross(c - a, P - a), which is acd at d. */
  F->ax = a[0], F->ay = a[1], F->cx = c[0], F->cy = c[1];
  F->k = det / (abc * acd);
  const int ccw = abc > 0;
  for (int k = 0; k < 4; ++k) {
    const double *P = p[q[ccw ? k : 3 - k]];
    F->qx[k] = P[0], F->qy[k] = P[1];
  }
  return 1;
}

static double face_g_at(const face_g *F, double x, double y) {
  return F->k * ((F->cx - F->ax) * (y - F->ay) - (F->cy - F->ay) * (x - F->ax));
}

/* Whether the quad contains (x, y), with a slack of 1e-9 of the sizes involved, so that a
 * point on an edge counts for both faces there (an over-count only loosens the bound). */
static int face_contains(const face_g *F, double x, double y) {
  for (int k = 0; k < 4; ++k) {
    const double ex = F->qx[(k + 1) & 3] - F->qx[k], ey = F->qy[(k + 1) & 3] - F->qy[k];
    const double px = x - F->qx[k], py = y - F->qy[k];
    if (ex * py - ey * px < -1e-9 * (ex * ex + ey * ey + px * px + py * py)) return 0;
  }
  return 1;
}

double phx_fans_error_bound(double *tri_bound, const phx_fans *fans, const double p[8][3],
                            const int64_t ids[8], int parallel) {
  uint8_t tri[PHX_MAX_FAN_TRIANGLES][3];
  const int nt = phx_fans_triangles(tri, fans);
  face_g F[6];
  int nf = 0;
  for (int f = 0; f < 6; ++f) {
    const int s = face_setup(&F[nf], p, ids, f);
    if (s < 0) {
      for (int t = 0; t < nt && tri_bound; ++t) tri_bound[t] = INFINITY;
      return INFINITY;
    }
    nf += s;
  }
  /* Perspective: w = 1 / depth, and every w the fans interpolate lies in the cell's
   * range [wlo, whi], so an error e in w is at most e / wlo^2 in depth. */
  double wlo = p[0][2];
  for (int v = 1; v < 8; ++v) wlo = p[v][2] < wlo ? p[v][2] : wlo;
  const double to_depth = parallel ? 1 : 1 / (wlo * wlo);
  double worst = 0;
  for (int t = 0; t < nt; ++t) {
    double sum = 0;
    for (int f = 0; f < nf; ++f) {
      double gp = 0, gm = 0;
      for (int k = 0; k < 3; ++k) {
        const double g = face_g_at(&F[f], fans->vert[tri[t][k]].x, fans->vert[tri[t][k]].y);
        gp = g > gp ? g : gp;
        gm = -g > gm ? -g : gm;
      }
      const double e = gp < gm ? gp : gm;
      if (!(e > 0)) continue; /* the diagonal's line misses the triangle */
      const double cx = (fans->vert[tri[t][0]].x + fans->vert[tri[t][1]].x + fans->vert[tri[t][2]].x) / 3;
      const double cy = (fans->vert[tri[t][0]].y + fans->vert[tri[t][1]].y + fans->vert[tri[t][2]].y) / 3;
      if (face_contains(&F[f], cx, cy)) sum += e;
    }
    sum *= to_depth;
    if (tri_bound) tri_bound[t] = sum;
    worst = sum > worst ? sum : worst;
  }
  return worst;
}
