/*
 * tets.c - the tetrahedral fallback: a conforming 5/6-tet split of a hexahedron along
 * min-global-id face diagonals (Dompierre, Labbe, Vallet and Camarero, "How to Subdivide
 * Pyramids, Prisms and Hexahedra into Tetrahedra", 1999), and the projection of a
 * tetrahedron into 3 or 4 triangles (Shirley and Tuchman, "A Polygonal Approximation to
 * Direct Scalar Volume Rendering", 1990).
 */
#include "phx_internal.h"

#include <string.h>

/*
 * With the cell rotated so that its lowest id is label 0, the faces at 0 are all cut
 * through 0. n = how many of the faces at 6 (1265, 2376, 4567) are cut through 6; the
 * rotation about the 0-6 axis is chosen so that, for n = 1, the face cut through 6 is 1265
 * and, for n = 2, the face not cut through 6 is 4567.
 *  - n = 0: 5 tets, a central one (0257) and four corners;
 *  - n = 1: the plane 0-1-6-7 holds diagonals 1-6 and 0-7 and cuts two prisms, each split
 *    from its vertex that carries two diagonals (2 and 5), with 0-6 across the cut;
 *  - n = 2: the same cut, both prisms split from vertex 0;
 *  - n = 3: six tets around the diagonal 0-6.
 */
static const uint8_t split5[5][4] = {
    {0, 1, 2, 5}, {0, 2, 3, 7}, {0, 2, 5, 7}, {0, 4, 5, 7}, {2, 5, 6, 7}};
static const uint8_t split6[3][6][4] = {
    /* n = 1 */
    {{0, 2, 3, 7}, {0, 2, 7, 6}, {0, 1, 2, 6}, {0, 4, 5, 7}, {0, 5, 6, 7}, {0, 1, 5, 6}},
    /* n = 2 */
    {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 6, 7}, {0, 1, 5, 6}, {0, 4, 5, 7}, {0, 5, 6, 7}},
    /* n = 3 */
    {{0, 1, 2, 6}, {0, 1, 5, 6}, {0, 2, 3, 6}, {0, 3, 6, 7}, {0, 4, 5, 6}, {0, 4, 6, 7}},
};

static int64_t id_of(const int64_t *ids, int v) { return ids ? ids[v] : v; }

/* Whether quad face (a, b, c, d) is cut along the diagonal through corner a or c. */
static int cut_through(const int64_t *ids, uint8_t a, uint8_t b, uint8_t c, uint8_t d) {
  int64_t lo = id_of(ids, a);
  int at = 0;
  const uint8_t q[3] = {b, c, d};
  for (int k = 0; k < 3; ++k)
    if (id_of(ids, q[k]) < lo) {
      lo = id_of(ids, q[k]);
      at = k + 1;
    }
  return at == 0 || at == 2;
}

int phx_split_tets(uint8_t tets[][4], const double xyz[8][3], const int64_t ids[8]) {
  const uint8_t(*rot)[8] = phx_cube_rotations();
  int vmin = 0;
  for (int v = 1; v < 8; ++v)
    if (id_of(ids, v) < id_of(ids, vmin)) vmin = v;

  /* Among the three rotations that put vmin at label 0, pick the canonical one. */
  const uint8_t *R = NULL;
  int n = 0;
  for (int r = 0; r < 24; ++r) {
    if (rot[r][0] != vmin) continue;
    const uint8_t *P = rot[r];
    const int f1265 = cut_through(ids, P[6], P[5], P[1], P[2]);
    const int f2376 = cut_through(ids, P[6], P[7], P[3], P[2]);
    const int f4567 = cut_through(ids, P[6], P[7], P[4], P[5]);
    const int cnt = f1265 + f2376 + f4567;
    const int canonical = cnt == 0 || cnt == 3 || (cnt == 1 && f1265) || (cnt == 2 && !f4567);
    if (canonical) {
      R = P;
      n = cnt;
      break;
    }
  }
  if (!R) return 0; /* unreachable: some rotation about 0-6 is always canonical */

  /* Weld bitwise-coincident points: each vertex maps to the first one equal to it. */
  uint8_t weld[8];
  for (int v = 0; v < 8; ++v) {
    weld[v] = (uint8_t)v;
    for (int u = 0; u < v; ++u)
      if (memcmp(xyz[u], xyz[v], sizeof xyz[v]) == 0) {
        weld[v] = weld[u];
        break;
      }
  }

  const uint8_t(*src)[4] = n == 0 ? split5 : split6[n - 1];
  const int count = n == 0 ? 5 : 6;
  int out = 0;
  for (int t = 0; t < count; ++t) {
    uint8_t q[4];
    int repeated = 0;
    for (int k = 0; k < 4; ++k) {
      q[k] = weld[R[src[t][k]]];
      for (int j = 0; j < k; ++j) repeated |= q[j] == q[k];
    }
    if (repeated) continue;
    memcpy(tets[out++], q, 4);
  }
  return out;
}

/* Orientation value and its symbolic sign (the value decides unless it is exactly 0). */
static int orient_both(double *val, const double a[3], const double b[3], const double c[3]) {
  *val = phx_orient2d_value(a, b, c);
  return *val > 0 ? 1 : *val < 0 ? -1 : phx_orient_sos_slow(a, b, c);
}

int phx_project_tet(phx_fans *out, const double p[4][3], const phx_view *view) {
  out->nvert = out->nlist = out->strip_mask = out->window = out->exact = 0;
  out->exact_tris = 0;
  out->tet = 1;
  if (!phx_coords_in_range(&p[0][0], 12)) return 0;
  /*
   * o[k] is the orientation of the triangle without vertex k, in increasing vertex order,
   * with alternating signs: t = (o(1,2,3), -o(0,2,3), o(0,1,3), -o(0,1,2)). They sum to
   * zero, so they split 3-1 (the odd vertex projects inside the other three) or 2-2 (the
   * edge joining the equal pair crosses the edge joining the other pair).
   */
  static const int tri[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  double o[4];
  int t[4];
  /* A tie, or a near tie (three points within 1e-9 of the projected box's area of a
   * line: a face in a plane through a perspective eye, rounded into a sliver), leaves the
   * fans' depths unreliable: phx_fans.exact. */
  double box[4];
  phx_xy_box(box, p, 4);
  const double near = 1e-9 * (box[1] - box[0]) * (box[3] - box[2]);
  for (int k = 0; k < 4; ++k) {
    t[k] = orient_both(&o[k], p[tri[k][0]], p[tri[k][1]], p[tri[k][2]]);
    if (k & 1) {
      t[k] = -t[k];
      o[k] = -o[k];
    }
    if (!t[k]) return 0; /* three vertices collinear in 3D: nothing to draw */
    out->exact |= fabs(o[k]) <= near;
  }
  const int plus = (t[0] > 0) + (t[1] > 0) + (t[2] > 0) + (t[3] > 0);
  if (plus == 1 || plus == 3) {
    /* Class 1: vertex i inside; its barycentric weights are the other o's. */
    const int odd_sign = plus == 1 ? 1 : -1;
    int i = 0;
    while (t[i] != odd_sign) ++i;
    double num = 0, den = 0;
    for (int k = 0; k < 4; ++k) {
      if (k == i) continue;
      num += o[k] * p[k][2];
      den += o[k];
    }
    const double wf = den != 0 ? num / den : p[i][2];
    phx_set_vertex(&out->vert[0], view, p[i][0], p[i][1], p[i][2], wf);
    /* Where the vertex's ray leaves (or enters) the opposite face: the o's are its
     * image-space weights. The ends index the tet's vertices (the caller maps them). */
    int face[3], nf = 0;
    double lam[3];
    for (int k = 0; k < 4; ++k)
      if (k != i) {
        face[nf] = k;
        lam[nf++] = den != 0 ? o[k] / den : 1.0 / 3.0;
      }
    const double one[1] = {1.0};
    phx_set_ends(&out->vert[0], view, p, p[i][2], &i, one, 1, wf, face, lam, 3);
    int n = 1;
    for (int k = 0; k < 4; ++k)
      if (k != i) {
        phx_set_rim_vertex(&out->vert[n], view, p, k);
        ++n;
      }
    static const uint8_t fan1[5] = {0, 1, 2, 3, 1};
    phx_set_single_fan(out, 4, fan1, 5);
    return 3;
  }
  /* Class 2: a-b (the equal pair) crosses c-d. */
  int a = 0, b = 1;
  while (t[b] != t[a]) ++b;
  int c = -1, d = -1;
  for (int k = 0; k < 4; ++k)
    if (k != a && k != b) {
      if (c < 0) c = k;
      else d = k;
    }
  /* orient(c, d, a) is the o of the triangle without b, up to sign; likewise the others.
   * Only ratios are used, and each pair has opposite signs, so no cancellation occurs. */
  const double oa = fabs(o[b]), ob = fabs(o[a]), oc = fabs(o[d]), od = fabs(o[c]);
  double q0[3], q1[3];
  if (!phx_crossing_point(q0, p[a], p[b], oa, ob) || !phx_crossing_point(q1, p[c], p[d], oc, od))
    return 0; /* unreachable: both pairs have nonzero orientations */
  phx_set_vertex(&out->vert[0], view, q0[0], q0[1], q0[2], q1[2]);
  double l0[2], l1[2];
  phx_crossing_weights(l0, oa, ob);
  phx_crossing_weights(l1, oc, od);
  const int e0[2] = {a, b}, e1[2] = {c, d};
  phx_set_ends(&out->vert[0], view, p, q0[2], e0, l0, 2, q1[2], e1, l1, 2);
  const int rim[4] = {a, c, b, d};
  for (int j = 0; j < 4; ++j) phx_set_rim_vertex(&out->vert[1 + j], view, p, rim[j]);
  static const uint8_t fan2[6] = {0, 1, 2, 3, 4, 1};
  phx_set_single_fan(out, 5, fan2, 6);
  return 4;
}

void phx_order_tets(uint8_t tets[][4], int nt, const double p[8][3], int parallel) {
  if (nt < 2 || nt > PHX_MAX_TETS) return;
  /* before[a] bit b: tet a must be drawn before tet b. */
  uint8_t before[PHX_MAX_TETS] = {0};
  for (int a = 0; a < nt; ++a)
    for (int b = a + 1; b < nt; ++b) {
      int shared[4], ns = 0, ea = -1, eb = -1;
      for (int i = 0; i < 4; ++i) {
        int in_b = 0;
        for (int j = 0; j < 4; ++j) in_b |= tets[a][i] == tets[b][j];
        if (in_b) shared[ns++] = tets[a][i];
        else ea = tets[a][i];
      }
      if (ns != 3) continue;
      for (int j = 0; j < 4; ++j)
        if (tets[b][j] != shared[0] && tets[b][j] != shared[1] && tets[b][j] != shared[2])
          eb = tets[b][j];
      const double *P0 = p[shared[0]], *P1 = p[shared[1]], *P2 = p[shared[2]];
      double u[3], v[3], n[3], e[3];
      for (int k = 0; k < 3; ++k) {
        u[k] = P1[k] - P0[k];
        v[k] = P2[k] - P0[k];
        e[k] = p[ea][k] - P0[k];
      }
      n[0] = u[1] * v[2] - u[2] * v[1];
      n[1] = u[2] * v[0] - u[0] * v[2];
      n[2] = u[0] * v[1] - u[1] * v[0];
      if (n[2] == 0 || eb < 0) continue; /* edge-on in the image */
      /* w of a's fourth vertex above the face's plane: parallel views have w = depth, so
       * above means farther; perspective ones have w = 1 / depth, so above means nearer. */
      const double above = (n[0] * e[0] + n[1] * e[1] + n[2] * e[2]) / n[2];
      if (above == 0) continue;
      const int a_behind = parallel ? above > 0 : above < 0;
      if (a_behind) before[a] |= (uint8_t)(1u << b);
      else before[b] |= (uint8_t)(1u << a);
    }
  uint8_t out[PHX_MAX_TETS][4];
  int done = 0, n_out = 0;
  while (n_out < nt) {
    int pick = -1;
    for (int t = 0; t < nt && pick < 0; ++t) {
      if (done & (1 << t)) continue;
      int waiting = 0;
      for (int o = 0; o < nt; ++o)
        if (!(done & (1 << o)) && (before[o] >> t & 1)) waiting = 1;
      if (!waiting) pick = t;
    }
    if (pick < 0) /* a cycle: the rest in split order */
      for (int t = 0; t < nt && pick < 0; ++t)
        if (!(done & (1 << t))) pick = t;
    memcpy(out[n_out++], tets[pick], 4);
    done |= 1 << pick;
  }
  memcpy(tets, out, (size_t)nt * 4);
}
