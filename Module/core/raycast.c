/*
 * raycast.c - the CPU reference ray caster of DESIGN.md "References for accuracy", in
 * double precision. Each ray walks the cells of a block through the structured neighbour
 * relation, from the exterior faces it crosses (found through a BVH of each block's
 * boundary faces), as in Garrity's "Raytracing irregular volume data" (1990) and Bunyk,
 * Kaufman and Silva's "Simple, fast, and robust ray casting of irregular grids" (1997).
 * Faces are bilinear patches (ray/patch intersection solved as the inverse bilinear map
 * in ray coordinates, cf. Ramsey, Potter and Hansen, "Ray bilinear patch intersections",
 * JGT 2004) or two min-id triangles. Which faces a ray crosses is decided only by the exact
 * orientation signs of phx_orient2d_sos in ray coordinates, shared by neighbouring faces,
 * so the walk is watertight at edges and corners (the idea of Woop, Benthin and Wald,
 * "Watertight ray/triangle intersection", JCGT 2013). Segments are integrated with the
 * closed forms of DESIGN.md "Optics and compositing" (Max, "Optical models for direct
 * volume rendering", 1995).
 */
#include "phx_internal.h"
#include "phx_ref.h"

#include <pthread.h>
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define LEAF_FACES 4
#define STACK_DEPTH 128

/* ------------------------------------------------------------------ scene */

/* An exterior face: its cell (linear index) and its side lf (0..5, see face_bits). */
typedef struct bface {
  int64_t cell;
  int lf;
} bface;

/* BVH node: a leaf holds faces[first .. first + count); an inner node's left child is the
 * next node and its right child is node `first`. */
typedef struct bnode {
  double lo[3], hi[3];
  int64_t first, count;
} bnode;

typedef struct rblock {
  phx_block b;
  const double *kappa, *emission;
  const double *scalars;
  int scalars_on_cells;
  int64_t n[3]; /* cells per axis */
  int64_t ncells;
  bface *faces;
  int64_t nfaces;
  bnode *nodes;
  int64_t nnodes;
} rblock;

struct phx_raycast_scene {
  rblock *blocks;
  size_t nblocks;
  int nbands;
  double diagonal; /* of the bounds of all points */
};

/*
 * A cell's 8 points are numbered by bits di + 2 dj + 4 dk. Side lf of a cell is the face
 * at i (lf 0), i + 1 (1), j (2), j + 1 (3), k (4), k + 1 (5); its corners a, b, c, d are
 * listed in the face's canonical order, which is the same from the cells on both sides:
 * a has the lowest indices (so the lowest global id: the triangle diagonal is always a-c)
 * and the patch is P(u, v) = (1-u)(1-v) a + u(1-v) b + uv c + (1-u) v d.
 */
static const int face_bits[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                    {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};


static int64_t point_index(const rblock *B, int64_t i, int64_t j, int64_t k) {
  return i + B->b.dims[0] * (j + B->b.dims[1] * k);
}

static void cell_ijk(int64_t ijk[3], const rblock *B, int64_t c) {
  ijk[0] = c % B->n[0];
  ijk[1] = (c / B->n[0]) % B->n[1];
  ijk[2] = c / (B->n[0] * B->n[1]);
}

static int is_boundary(const rblock *B, const int64_t ijk[3], int lf) {
  const int axis = lf >> 1;
  return (lf & 1) ? ijk[axis] == B->n[axis] - 1 : ijk[axis] == 0;
}

/* Point index of corner bit v of cell ijk. */
static int64_t corner_index(const rblock *B, const int64_t ijk[3], int v) {
  return point_index(B, ijk[0] + (v & 1), ijk[1] + ((v >> 1) & 1), ijk[2] + ((v >> 2) & 1));
}

typedef struct bitem {
  bface f;
  double lo[3], hi[3], c[3];
} bitem;

/* Hoare quickselect: after it, items[k] has the k-th smallest centroid along axis. */
static void select_nth(bitem *a, int64_t n, int64_t k, int axis) {
  int64_t lo = 0, hi = n - 1;
  while (lo < hi) {
    const double pivot = a[lo + (hi - lo) / 2].c[axis];
    int64_t i = lo, j = hi;
    while (i <= j) {
      while (a[i].c[axis] < pivot) ++i;
      while (a[j].c[axis] > pivot) --j;
      if (i <= j) {
        const bitem t = a[i];
        a[i] = a[j];
        a[j] = t;
        ++i;
        --j;
      }
    }
    if (k <= j)
      hi = j;
    else if (k >= i)
      lo = i;
    else
      break;
  }
}

/* Builds the subtree over items[0..n) at node *next; faces are written in leaf order. */
static void build_node(rblock *B, bitem *items, int64_t n, int64_t face0, int64_t *next) {
  const int64_t me = (*next)++;
  bnode *node = &B->nodes[me];
  double clo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, chi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (int a = 0; a < 3; ++a) {
    node->lo[a] = HUGE_VAL;
    node->hi[a] = -HUGE_VAL;
  }
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      if (items[i].lo[a] < node->lo[a]) node->lo[a] = items[i].lo[a];
      if (items[i].hi[a] > node->hi[a]) node->hi[a] = items[i].hi[a];
      if (items[i].c[a] < clo[a]) clo[a] = items[i].c[a];
      if (items[i].c[a] > chi[a]) chi[a] = items[i].c[a];
    }
  if (n <= LEAF_FACES) {
    node->first = face0;
    node->count = n;
    for (int64_t i = 0; i < n; ++i) B->faces[face0 + i] = items[i].f;
    return;
  }
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (chi[a] - clo[a] > chi[axis] - clo[axis]) axis = a;
  const int64_t half = n / 2;
  select_nth(items, n, half, axis);
  node->count = 0;
  build_node(B, items, half, face0, next);
  B->nodes[me].first = *next;
  build_node(B, items + half, n - half, face0 + half, next);
}

static int build_bvh(rblock *B) {
  const int64_t *n = B->n;
  B->nfaces = 2 * (n[1] * n[2] + n[0] * n[2] + n[0] * n[1]);
  bitem *items = malloc((size_t)B->nfaces * sizeof *items);
  B->faces = malloc((size_t)B->nfaces * sizeof *B->faces);
  B->nodes = malloc((size_t)(2 * B->nfaces) * sizeof *B->nodes);
  if (!items || !B->faces || !B->nodes) {
    free(items);
    return PHX_E_NOMEM;
  }
  int64_t m = 0;
  for (int lf = 0; lf < 6; ++lf) {
    const int axis = lf >> 1, a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    for (int64_t s = 0; s < n[a2]; ++s)
      for (int64_t r = 0; r < n[a1]; ++r) {
        int64_t ijk[3];
        ijk[axis] = (lf & 1) ? n[axis] - 1 : 0;
        ijk[a1] = r;
        ijk[a2] = s;
        bitem *it = &items[m++];
        it->f.cell = ijk[0] + n[0] * (ijk[1] + n[1] * ijk[2]);
        it->f.lf = lf;
        for (int a = 0; a < 3; ++a) {
          it->lo[a] = HUGE_VAL;
          it->hi[a] = -HUGE_VAL;
        }
        for (int v = 0; v < 4; ++v) {
          const double *p = B->b.xyz + 3 * corner_index(B, ijk, face_bits[lf][v]);
          for (int a = 0; a < 3; ++a) {
            if (p[a] < it->lo[a]) it->lo[a] = p[a];
            if (p[a] > it->hi[a]) it->hi[a] = p[a];
          }
        }
        /* A bilinear patch lies in its corners' hull, so in their box; the pad covers the
         * rounding of the slab test against the exact face decisions. */
        for (int a = 0; a < 3; ++a) {
          const double mag = fabs(it->lo[a]) > fabs(it->hi[a]) ? fabs(it->lo[a]) : fabs(it->hi[a]);
          const double pad = 1e-9 * (it->hi[a] - it->lo[a]) + 1e-12 * mag + 1e-300;
          it->c[a] = 0.5 * (it->lo[a] + it->hi[a]);
          it->lo[a] -= pad;
          it->hi[a] += pad;
        }
      }
  }
  int64_t next = 0;
  build_node(B, items, B->nfaces, 0, &next);
  B->nnodes = next;
  free(items);
  return PHX_OK;
}

void phx_raycast_scene_destroy(phx_raycast_scene *sc) {
  if (!sc) return;
  for (size_t b = 0; b < sc->nblocks; ++b) {
    free(sc->blocks[b].faces);
    free(sc->blocks[b].nodes);
  }
  free(sc->blocks);
  free(sc);
}

/* Checks block bi's points and cell data; returns PHX_OK or writes the first bad item. */
static int validate_block(const phx_raycast_block *rb, size_t bi, int nbands, char *err,
                          size_t errlen) {
  const phx_block *b = &rb->block;
  for (int a = 0; a < 3; ++a)
    if (b->dims[a] < 2 || b->dims[a] > ((int64_t)1 << 24)) {
      phx_set_error(err, errlen,
              "block %zu has dims %lldx%lldx%lld: needs 2 to 2^24 points along each axis", bi,
              (long long)b->dims[0], (long long)b->dims[1], (long long)b->dims[2]);
      return PHX_E_INVALID;
    }
  if ((double)b->dims[0] * (double)b->dims[1] * (double)b->dims[2] > 0x1p40) {
    phx_set_error(err, errlen, "block %zu has more than 2^40 points", bi);
    return PHX_E_INVALID;
  }
  if (!b->xyz || (!rb->kappa && !rb->scalars)) {
    phx_set_error(err, errlen, "block %zu: %s is NULL", bi,
                  b->xyz ? "kappa (and there are no scalars)" : "xyz");
    return PHX_E_INVALID;
  }
  const int64_t np = b->dims[0] * b->dims[1] * b->dims[2];
  for (int64_t p = 0; p < np; ++p)
    for (int a = 0; a < 3; ++a) {
      const double x = b->xyz[3 * p + a];
      if (!(fabs(x) <= 1e100)) {
        phx_set_error(err, errlen,
                "block %zu point (%lld, %lld, %lld): coordinate %d is %g (must be finite, "
                "|x| <= 1e100)",
                bi, (long long)(p % b->dims[0]), (long long)((p / b->dims[0]) % b->dims[1]),
                (long long)(p / (b->dims[0] * b->dims[1])), a, x);
        return PHX_E_INVALID;
      }
    }
  const int64_t ci = b->dims[0] - 1, cj = b->dims[1] - 1;
  const int64_t nc = ci * cj * (b->dims[2] - 1);
  if (rb->scalars) {
    const int64_t ns = rb->scalars_on_cells ? nc : np;
    for (int64_t p = 0; p < ns; ++p)
      if (!isfinite(rb->scalars[p])) {
        const int64_t ni = rb->scalars_on_cells ? ci : b->dims[0];
        const int64_t nj = rb->scalars_on_cells ? cj : b->dims[1];
        phx_set_error(err, errlen, "block %zu %s (%lld, %lld, %lld): scalar is %g (must be finite)",
                      bi, rb->scalars_on_cells ? "cell" : "point", (long long)(p % ni),
                      (long long)((p / ni) % nj), (long long)(p / (ni * nj)), rb->scalars[p]);
        return PHX_E_INVALID;
      }
  }
  for (int64_t c = 0; c < nc && rb->kappa; ++c)
    for (int band = 0; band < nbands; ++band) {
      const double kap = rb->kappa[c * nbands + band];
      const double e = rb->emission ? rb->emission[c * nbands + band] : 0.0;
      const int bad_k = !(kap >= 0) || !isfinite(kap), bad_e = !isfinite(e);
      if (bad_k || bad_e) {
        phx_set_error(err, errlen, "block %zu cell (%lld, %lld, %lld): %s[band %d] is %g (%s)", bi,
                (long long)(c % ci), (long long)((c / ci) % cj), (long long)(c / (ci * cj)),
                bad_k ? "kappa" : "emission", band, bad_k ? kap : e,
                bad_k ? "must be finite and >= 0" : "must be finite");
        return PHX_E_INVALID;
      }
    }
  return PHX_OK;
}

int phx_raycast_check_blocks(char *err, size_t errlen, const phx_raycast_block *blocks,
                             size_t nblocks, int nbands) {
  if (err && errlen) err[0] = 0;
  if (!blocks || nblocks == 0 || nblocks > INT32_MAX) {
    phx_set_error(err, errlen, "raycast: need 1 or more blocks, got %zu", blocks ? nblocks : 0);
    return PHX_E_INVALID;
  }
  if (nbands < 1 || nbands > PHX_MAX_BANDS) {
    phx_set_error(err, errlen, "raycast: nbands %d is not in 1..%d", nbands, PHX_MAX_BANDS);
    return PHX_E_INVALID;
  }
  for (size_t b = 0; b < nblocks; ++b) {
    const int s = validate_block(&blocks[b], b, nbands, err, errlen);
    if (s != PHX_OK) return s;
  }
  return PHX_OK;
}

int phx_raycast_scene_create(phx_raycast_scene **out, char *err, size_t errlen,
                             const phx_raycast_block *blocks, size_t nblocks, int nbands) {
  if (err && errlen) err[0] = 0;
  if (!out) {
    phx_set_error(err, errlen, "raycast: no output scene");
    return PHX_E_INVALID;
  }
  *out = NULL;
  if (!blocks || nblocks == 0 || nblocks > INT32_MAX) {
    phx_set_error(err, errlen, "raycast: need 1 or more blocks, got %zu", blocks ? nblocks : 0);
    return PHX_E_INVALID;
  }
  const int valid = phx_raycast_check_blocks(err, errlen, blocks, nblocks, nbands);
  if (valid != PHX_OK) return valid;
  phx_raycast_scene *sc = calloc(1, sizeof *sc);
  if (!sc || !(sc->blocks = calloc(nblocks, sizeof *sc->blocks))) {
    free(sc);
    phx_set_error(err, errlen, "raycast: out of memory");
    return PHX_E_NOMEM;
  }
  sc->nblocks = nblocks;
  sc->nbands = nbands;
  for (size_t b = 0; b < nblocks; ++b) {
    rblock *B = &sc->blocks[b];
    B->b = blocks[b].block;
    B->kappa = blocks[b].kappa;
    B->emission = blocks[b].emission;
    B->scalars = blocks[b].scalars;
    B->scalars_on_cells = blocks[b].scalars_on_cells;
    for (int a = 0; a < 3; ++a) B->n[a] = B->b.dims[a] - 1;
    B->ncells = B->n[0] * B->n[1] * B->n[2];
    if (build_bvh(B) != PHX_OK) {
      phx_raycast_scene_destroy(sc);
      phx_set_error(err, errlen, "raycast: out of memory");
      return PHX_E_NOMEM;
    }
  }
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t b = 0; b < nblocks; ++b) {
    const phx_block *B = &blocks[b].block;
    const int64_t np = B->dims[0] * B->dims[1] * B->dims[2];
    for (int64_t p = 0; p < np; ++p)
      for (int a = 0; a < 3; ++a) {
        lo[a] = fmin(lo[a], B->xyz[3 * p + a]);
        hi[a] = fmax(hi[a], B->xyz[3 * p + a]);
      }
  }
  sc->diagonal = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                      (hi[2] - lo[2]) * (hi[2] - lo[2]));
  *out = sc;
  return PHX_OK;
}

/* -------------------------------------------------------------- ray frame */

/* The ray as an orthonormal frame: origin o, unit direction d, and u, v across it. */
typedef struct ray {
  double o[3], d[3], u[3], v[3];
  double inv[3]; /* 1 / d per axis, 0 where |d| is below 1e-300 */
} ray;

static int ray_init(ray *r, const double o[3], const double dir[3]) {
  double n = 0;
  for (int a = 0; a < 3; ++a) {
    if (!isfinite(o[a]) || !isfinite(dir[a])) return 0;
    n += dir[a] * dir[a];
  }
  n = sqrt(n);
  if (!(n > 0) || !isfinite(n)) return 0;
  int small = 0;
  for (int a = 0; a < 3; ++a) {
    r->o[a] = o[a];
    r->d[a] = dir[a] / n;
  }
  for (int a = 1; a < 3; ++a)
    if (fabs(r->d[a]) < fabs(r->d[small])) small = a;
  double e[3] = {0, 0, 0};
  e[small] = 1;
  /* u = normalise(d x e), v = d x u: (u, v, d) is right-handed. */
  double u[3] = {r->d[1] * e[2] - r->d[2] * e[1], r->d[2] * e[0] - r->d[0] * e[2],
                 r->d[0] * e[1] - r->d[1] * e[0]};
  const double un = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (int a = 0; a < 3; ++a) r->u[a] = u[a] / un;
  r->v[0] = r->d[1] * r->u[2] - r->d[2] * r->u[1];
  r->v[1] = r->d[2] * r->u[0] - r->d[0] * r->u[2];
  r->v[2] = r->d[0] * r->u[1] - r->d[1] * r->u[0];
  for (int a = 0; a < 3; ++a) r->inv[a] = fabs(r->d[a]) < 1e-300 ? 0.0 : 1.0 / r->d[a];
  return 1;
}

/* Ray coordinates (across, across, along) of a world point. Every use of a point goes
 * through here, so a point shared by faces has bitwise the same coordinates in all. */
static void xform(double q[3], const ray *r, const double p[3]) {
  const double x = p[0] - r->o[0], y = p[1] - r->o[1], z = p[2] - r->o[2];
  q[0] = x * r->u[0] + y * r->u[1] + z * r->u[2];
  q[1] = x * r->v[0] + y * r->v[1] + z * r->v[2];
  q[2] = x * r->d[0] + y * r->d[1] + z * r->d[2];
}

/* ------------------------------------------------------------ face hits */

/*
 * Which side of the directed edge p -> q the ray passes (the ray is the origin of ray
 * coordinates, tilted symbolically by phx_orient2d_sos). The sign is antisymmetric in
 * (p, q), so the two faces sharing an edge always see the ray on opposite sides.
 *
 * The tilt turns the ray about its origin, so it cannot decide an edge whose line passes
 * through the origin: a ray along an edge, or from an eye on an edge or a vertex (where
 * the point at the eye is exactly 0 in ray coordinates). There the ray is also shifted
 * sideways, symbolically, to (d, d^2, 0) with d infinitesimal beside the tilt's e
 * (d << e^k for every k): the line (d + e w, d^2 + e^2 w, w). The sign of the orientation
 * is then, exactly (the tilt's terms vanish identically),
 *   -d (qy - py) + d e^2 (qw - pw) + d^2 (qx - px) + ...,
 * decided by the first difference that is not zero. One line for every edge, so the
 * signs around a vertex at the eye agree with each other (any fixed rule per edge, such
 * as the point ids, does not, and broke the walks there). Only coincident points (an
 * edge of a degenerate cell) fall to the point ids.
 */
static int edge_sign(const double p[3], const double q[3], int64_t idp, int64_t idq) {
  static const double origin[3] = {0, 0, 0};
  const int s = phx_sos_sign(p, q, origin);
  if (s) return s;
  if (q[1] != p[1]) return q[1] > p[1] ? -1 : 1;
  if (q[2] != p[2]) return q[2] > p[2] ? 1 : -1;
  if (q[0] != p[0]) return q[0] > p[0] ? 1 : -1;
  return idp < idq ? 1 : -1;
}

static double cross2(const double a[3], const double b[3]) { return a[0] * b[1] - a[1] * b[0]; }

static double clamp(double x, double lo, double hi) { return x < lo ? lo : x > hi ? hi : x; }

/*
 * Depth along the ray where it meets the plane of triangle abc (barycentric weights from
 * the 2D cross products), kept within the triangle's depth range. A triangle seen exactly
 * edge-on (zero projected area, decided exactly) is crossed only when its plane holds the
 * ray's line; edge_sign's perturbed line then meets that plane at the ray's origin, in
 * the limit, so the depth is 0 (an eye in a face's plane, e.g. on a face, an edge or a
 * vertex, with the ray along the face).
 */
static double tri_depth(const double a[3], const double b[3], const double c[3]) {
  const double wa = cross2(b, c), wb = cross2(c, a), wc = cross2(a, b);
  const double area = phx_orient2d_value(a, b, c);
  double s = wa + wb + wc; /* the weights' own sum normalises them best */
  if (s == 0) s = area;    /* rounded away: the exact value's */
  double t = area != 0 ? (wa * a[2] + wb * b[2] + wc * c[2]) / s : 0;
  double lo = a[2], hi = a[2];
  if (b[2] < lo) lo = b[2];
  if (b[2] > hi) hi = b[2];
  if (c[2] < lo) lo = c[2];
  if (c[2] > hi) hi = c[2];
  return clamp(t, lo, hi);
}

/* Roots (u, v) of P(u, v) = 0 for the projected patch; returns how many (0..2). */
static int patch_roots(double uv[2][2], const double *q[4]) {
  const double *a = q[0], *b = q[1], *c = q[2], *d = q[3];
  const double e[2] = {b[0] - a[0], b[1] - a[1]}, f[2] = {d[0] - a[0], d[1] - a[1]};
  const double g[2] = {a[0] - b[0] + c[0] - d[0], a[1] - b[1] + c[1] - d[1]};
  const double h[2] = {-a[0], -a[1]};
  double scale = 0;
  for (int k = 0; k < 2; ++k) scale += fabs(a[k]) + fabs(e[k]) + fabs(f[k]) + fabs(g[k]);
  /* u (e + v g) = h - v f; the two sides are parallel: k2 v^2 + k1 v + k0 = 0. */
  const double k2 = g[0] * f[1] - g[1] * f[0];
  const double k1 = (e[0] * f[1] - e[1] * f[0]) + (h[0] * g[1] - h[1] * g[0]);
  const double k0 = h[0] * e[1] - h[1] * e[0];
  double vs[2];
  int nv = 0;
  if (k2 == 0) {
    if (k1 != 0) vs[nv++] = -k0 / k1;
  } else {
    double disc = k1 * k1 - 4 * k2 * k0;
    if (disc < 0) disc = 0; /* a tangent or a rounding: keep the double root */
    const double sq = sqrt(disc);
    const double qq = -0.5 * (k1 + (k1 >= 0 ? sq : -sq));
    if (qq != 0) {
      vs[nv++] = qq / k2;
      vs[nv++] = k0 / qq;
    } else {
      vs[nv++] = 0; /* k1 = 0 and k0 k2 = 0 */
    }
  }
  int n = 0;
  for (int r = 0; r < nv; ++r) {
    double v = vs[r];
    if (!isfinite(v)) continue;
    const double dx = e[0] + v * g[0], dy = e[1] + v * g[1];
    double u;
    if (fabs(dx) >= fabs(dy)) {
      if (dx == 0) continue;
      u = (h[0] - v * f[0]) / dx;
    } else {
      u = (h[1] - v * f[1]) / dy;
    }
    /* Roots far outside the unit square cannot be crossings (and are where the closed form
     * is least accurate, e.g. the far root of a near-parallelogram). */
    if (!(fabs(u) <= 1e3 && fabs(v) <= 1e3)) continue;
    /* Two Newton steps on the 2D system restore the digits the closed form loses. */
    for (int it = 0; it < 2; ++it) {
      const double px = a[0] + u * e[0] + v * f[0] + u * v * g[0];
      const double py = a[1] + u * e[1] + v * f[1] + u * v * g[1];
      const double j00 = e[0] + v * g[0], j01 = f[0] + u * g[0];
      const double j10 = e[1] + v * g[1], j11 = f[1] + u * g[1];
      const double det = j00 * j11 - j01 * j10;
      if (det == 0 || !isfinite(det)) break;
      const double du = (-px * j11 + py * j01) / det, dv = (-py * j00 + px * j10) / det;
      if (!isfinite(du) || !isfinite(dv)) break;
      u += du;
      v += dv;
    }
    /* Keep only true roots: the residual of an accurate one is at rounding level. */
    const double rx = a[0] + u * e[0] + v * f[0] + u * v * g[0];
    const double ry = a[1] + u * e[1] + v * f[1] + u * v * g[1];
    if (!(fabs(rx) + fabs(ry) <= 1e-9 * scale)) continue;
    uv[n][0] = u;
    uv[n][1] = v;
    ++n;
  }
  return n;
}

static double patch_depth(const double *q[4], double u, double v) {
  return (1 - u) * (1 - v) * q[0][2] + u * (1 - v) * q[1][2] + u * v * q[2][2] +
         (1 - u) * v * q[3][2];
}

static double outside(const double uv[2]) {
  const double du = uv[0] < 0 ? -uv[0] : uv[0] > 1 ? uv[0] - 1 : 0;
  const double dv = uv[1] < 0 ? -uv[1] : uv[1] > 1 ? uv[1] - 1 : 0;
  return du + dv;
}

/*
 * Crossings of the ray's line with one face (corners q in canonical order, point ids id):
 * writes their depths t[] and sub-indices sub[] (which crossing of this face: the
 * triangle for TRIANGLES, the order along the ray for BILINEAR) and returns how many.
 * For BILINEAR the parity comes from the triangles' exact signs (a line crosses a patch
 * an odd number of times exactly when it crosses an odd number of its two triangles),
 * so neighbouring patches agree; the quadratic only places the crossing, or decides
 * between 0 and 2 crossings.
 */
static int face_hits(double t[2], int sub[2], const double *q[4], const int64_t id[4],
                     phx_face_model model) {
  /* The ray misses the hull of the corners, which holds both models' surfaces. */
  int xpos = 0, xneg = 0, ypos = 0, yneg = 0;
  for (int v = 0; v < 4; ++v) {
    xpos += q[v][0] > 0;
    xneg += q[v][0] < 0;
    ypos += q[v][1] > 0;
    yneg += q[v][1] < 0;
  }
  if (xpos == 4 || xneg == 4 || ypos == 4 || yneg == 4) return 0;
  const int s_ab = edge_sign(q[0], q[1], id[0], id[1]);
  const int s_bc = edge_sign(q[1], q[2], id[1], id[2]);
  const int s_cd = edge_sign(q[2], q[3], id[2], id[3]);
  const int s_da = edge_sign(q[3], q[0], id[3], id[0]);
  const int s_ac = edge_sign(q[0], q[2], id[0], id[2]);
  const int in0 = s_ab == s_bc && s_bc == -s_ac; /* triangle a b c */
  const int in1 = s_ac == s_cd && s_cd == s_da;  /* triangle a c d */
  int n = 0;
  if (model == PHX_FACE_TRIANGLES) {
    if (in0) {
      t[n] = tri_depth(q[0], q[1], q[2]);
      sub[n++] = 0;
    }
    if (in1) {
      t[n] = tri_depth(q[0], q[2], q[3]);
      sub[n++] = 1;
    }
    return n;
  }
  double uv[2][2];
  const int nr = patch_roots(uv, q);
  double lo = q[0][2], hi = q[0][2];
  for (int v = 1; v < 4; ++v) {
    if (q[v][2] < lo) lo = q[v][2];
    if (q[v][2] > hi) hi = q[v][2];
  }
  if (in0 != in1) {
    int best = -1;
    for (int r = 0; r < nr; ++r)
      if (best < 0 || outside(uv[r]) < outside(uv[best])) best = r;
    if (best < 0) {
      t[0] = in0 ? tri_depth(q[0], q[1], q[2]) : tri_depth(q[0], q[2], q[3]);
    } else {
      t[0] = clamp(patch_depth(q, clamp(uv[best][0], 0, 1), clamp(uv[best][1], 0, 1)), lo, hi);
    }
    sub[0] = 0;
    return 1;
  }
  if (nr == 2 && outside(uv[0]) == 0 && outside(uv[1]) == 0 &&
      (uv[0][0] != uv[1][0] || uv[0][1] != uv[1][1])) {
    double t0 = clamp(patch_depth(q, uv[0][0], uv[0][1]), lo, hi);
    double t1 = clamp(patch_depth(q, uv[1][0], uv[1][1]), lo, hi);
    if (t1 < t0) {
      const double x = t0;
      t0 = t1;
      t1 = x;
    }
    t[0] = t0;
    t[1] = t1;
    sub[0] = 0;
    sub[1] = 1;
    return 2;
  }
  return 0;
}

/* ------------------------------------------------------------------ walk */

typedef struct bhit {
  double t;
  int64_t cell;
  int32_t block;
  int16_t lf, sub;
  int used;
} bhit;

typedef struct scratch {
  bhit *bh;
  size_t nbh, capbh;
  phx_raycast_segment *seg;
  size_t nseg, capseg;
  /* Face crossings already walked through on this ray (a generation-stamped hash set):
   * on valid cells a line crosses each one once, so a repeat means tangled cells and
   * would otherwise start a cycle. */
  uint64_t *key;
  uint32_t *stamp;
  size_t cap, used;
  uint32_t gen;
  int nomem;
  uint64_t broken, long_walks, boundary_hits;
  uint64_t tf_samples, tf_newton_failures;
} scratch;

static void crossings_reset(scratch *s) {
  s->used = 0;
  if (++s->gen == 0) { /* wrapped: clear the stamps */
    if (s->stamp) memset(s->stamp, 0, s->cap * sizeof *s->stamp);
    s->gen = 1;
  }
}

static size_t slot_of(uint64_t key, size_t cap) {
  key ^= key >> 33;
  key *= UINT64_C(0xff51afd7ed558ccd);
  key ^= key >> 33;
  return (size_t)key & (cap - 1);
}

/* Inserts a crossing; returns 0 when it was already there (or on no memory). */
static int crossings_insert(scratch *s, uint64_t key) {
  if (2 * (s->used + 1) > s->cap) {
    const size_t old = s->cap, cap = old ? 2 * old : 256;
    uint64_t *k = malloc(cap * sizeof *k);
    uint32_t *st = calloc(cap, sizeof *st);
    if (!k || !st) {
      free(k);
      free(st);
      s->nomem = 1;
      return 0;
    }
    for (size_t i = 0; i < old; ++i)
      if (s->stamp[i] == s->gen) {
        size_t j = slot_of(s->key[i], cap);
        while (st[j] == s->gen) j = (j + 1) & (cap - 1);
        k[j] = s->key[i];
        st[j] = s->gen;
      }
    free(s->key);
    free(s->stamp);
    s->key = k;
    s->stamp = st;
    s->cap = cap;
  }
  size_t j = slot_of(key, s->cap);
  while (s->stamp[j] == s->gen) {
    if (s->key[j] == key) return 0;
    j = (j + 1) & (s->cap - 1);
  }
  s->key[j] = key;
  s->stamp[j] = s->gen;
  s->used++;
  return 1;
}

/* The crossing (face, sub) named the same from both of the face's cells. */
static uint64_t crossing_key(const rblock *B, int32_t block, const int64_t ijk[3], int lf,
                             int sub) {
  int64_t c[3] = {ijk[0], ijk[1], ijk[2]};
  if (!(lf & 1) && c[lf >> 1] > 0) { /* name an inner face by its lower cell's + side */
    c[lf >> 1] -= 1;
    lf += 1;
  }
  const uint64_t cell = (uint64_t)(c[0] + B->n[0] * (c[1] + B->n[1] * c[2]));
  return ((((uint64_t)block << 40) ^ cell) * 6 + (uint64_t)lf) * 2 + (uint64_t)sub;
}

static int grow(void **p, size_t *cap, size_t need, size_t elem) {
  return phx_grow(p, cap, need, elem, 64);
}

static void push_seg(scratch *s, double t0, double t1, int32_t block, int64_t cell) {
  if (!grow((void **)&s->seg, &s->capseg, s->nseg + 1, sizeof *s->seg)) {
    s->nomem = 1;
    return;
  }
  phx_raycast_segment *g = &s->seg[s->nseg++];
  g->t0 = t0;
  g->t1 = t1;
  g->cell = cell;
  g->block = block;
  g->pad_ = 0;
}

/* Gathers face lf of a cell from its 8 ray-space points. */
static void face_of(const double *q4[4], int64_t id4[4], const double q[8][3], const int64_t id[8],
                    int lf) {
  for (int v = 0; v < 4; ++v) {
    q4[v] = q[face_bits[lf][v]];
    id4[v] = id[face_bits[lf][v]];
  }
}

static void mark_exit(scratch *s, int32_t block, int64_t cell, int lf, int sub) {
  for (size_t h = 0; h < s->nbh; ++h) {
    bhit *b = &s->bh[h];
    if (!b->used && b->block == block && b->cell == cell && b->lf == lf && b->sub == sub) {
      b->used = 1;
      return;
    }
  }
}

/*
 * Walks block bi from the crossing (lf_in, sub_in) at depth t_in into cell `cell` until
 * the ray leaves the block, appending one segment per cell. In each cell the exit is the
 * cell's other crossing when there are two (the convex case: no depth comparison at all),
 * else the nearest one not behind the entry. Depths never decrease along a walk.
 */
static void walk(scratch *s, const rblock *B, int32_t bi, const ray *r, int64_t cell, int lf_in,
                 int sub_in, double t_in, phx_face_model model) {
  int64_t ijk[3];
  cell_ijk(ijk, B, cell);
  if (!crossings_insert(s, crossing_key(B, bi, ijk, lf_in, sub_in))) return;
  const int64_t limit = 2 * B->ncells + 16;
  for (int64_t step = 0;; ++step) {
    if (step >= limit) {
      s->long_walks++;
      return;
    }
    double q[8][3];
    int64_t id[8];
    for (int v = 0; v < 8; ++v) {
      id[v] = corner_index(B, ijk, v);
      xform(q[v], r, B->b.xyz + 3 * id[v]);
    }
    double ht[12];
    int hlf[12], hsub[12], nh = 0, entry = -1;
    for (int lf = 0; lf < 6; ++lf) {
      const double *q4[4];
      int64_t id4[4];
      double t[2];
      int sub[2];
      face_of(q4, id4, q, id, lf);
      const int n = face_hits(t, sub, q4, id4, model);
      for (int h = 0; h < n; ++h) {
        if (lf == lf_in && sub[h] == sub_in) entry = nh;
        ht[nh] = t[h];
        hlf[nh] = lf;
        hsub[nh++] = sub[h];
      }
    }
    int exit = -1;
    if (entry >= 0 && nh == 2) {
      exit = 1 - entry;
    } else if (entry >= 0) {
      for (int h = 0; h < nh; ++h)
        if (h != entry && ht[h] >= t_in && (exit < 0 || ht[h] < ht[exit])) exit = h;
      for (int h = 0; exit < 0 && h < nh; ++h)
        if (h != entry) exit = h;
    }
    if (exit < 0) {
      s->broken++;
      return;
    }
    const double t_out = ht[exit] > t_in ? ht[exit] : t_in;
    push_seg(s, t_in, t_out, bi, cell);
    const int lf = hlf[exit];
    if (is_boundary(B, ijk, lf)) {
      mark_exit(s, bi, cell, lf, hsub[exit]);
      return;
    }
    if (!crossings_insert(s, crossing_key(B, bi, ijk, lf, hsub[exit]))) {
      s->broken++; /* tangled cells: this crossing was walked through before */
      return;
    }
    ijk[lf >> 1] += (lf & 1) ? 1 : -1;
    cell = ijk[0] + B->n[0] * (ijk[1] + B->n[1] * ijk[2]);
    lf_in = lf ^ 1;
    sub_in = hsub[exit];
    t_in = t_out;
  }
}

static int slab_hit(const bnode *nd, const ray *r) {
  double tmin = -HUGE_VAL, tmax = HUGE_VAL;
  for (int a = 0; a < 3; ++a) {
    if (r->inv[a] == 0) {
      if (r->o[a] < nd->lo[a] || r->o[a] > nd->hi[a]) return 0;
      continue;
    }
    double t1 = (nd->lo[a] - r->o[a]) * r->inv[a], t2 = (nd->hi[a] - r->o[a]) * r->inv[a];
    if (t1 > t2) {
      const double x = t1;
      t1 = t2;
      t2 = x;
    }
    if (t1 > tmin) tmin = t1;
    if (t2 < tmax) tmax = t2;
    if (tmin > tmax) return 0;
  }
  return 1;
}

/* Appends every crossing of the ray's whole line with block bi's exterior faces. */
static void boundary_hits(scratch *s, const rblock *B, int32_t bi, const ray *r,
                          phx_face_model model) {
  int64_t stack[STACK_DEPTH];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const int64_t ni = stack[--top];
    const bnode *nd = &B->nodes[ni];
    if (!slab_hit(nd, r)) continue;
    if (nd->count == 0) {
      if (top + 2 > STACK_DEPTH) continue; /* cannot happen: the tree is balanced */
      stack[top++] = nd->first;
      stack[top++] = ni + 1;
      continue;
    }
    for (int64_t f = nd->first; f < nd->first + nd->count; ++f) {
      const bface *bf = &B->faces[f];
      int64_t ijk[3];
      cell_ijk(ijk, B, bf->cell);
      double q[4][3];
      const double *q4[4];
      int64_t id4[4];
      for (int v = 0; v < 4; ++v) {
        id4[v] = corner_index(B, ijk, face_bits[bf->lf][v]);
        xform(q[v], r, B->b.xyz + 3 * id4[v]);
        q4[v] = q[v];
      }
      double t[2];
      int sub[2];
      const int n = face_hits(t, sub, q4, id4, model);
      for (int h = 0; h < n; ++h) {
        if (!grow((void **)&s->bh, &s->capbh, s->nbh + 1, sizeof *s->bh)) {
          s->nomem = 1;
          return;
        }
        bhit *b = &s->bh[s->nbh++];
        b->t = t[h];
        b->cell = bf->cell;
        b->block = bi;
        b->lf = (int16_t)bf->lf;
        b->sub = (int16_t)sub[h];
        b->used = 0;
      }
    }
  }
}

static int cmp_bhit(const void *pa, const void *pb) {
  const bhit *a = pa, *b = pb;
  if (a->t != b->t) return a->t < b->t ? -1 : 1;
  if (a->block != b->block) return a->block < b->block ? -1 : 1;
  if (a->cell != b->cell) return a->cell < b->cell ? -1 : 1;
  if (a->lf != b->lf) return a->lf < b->lf ? -1 : 1;
  return a->sub < b->sub ? -1 : a->sub > b->sub;
}

static int cmp_seg(const void *pa, const void *pb) {
  const phx_raycast_segment *a = pa, *b = pb;
  if (a->t0 != b->t0) return a->t0 < b->t0 ? -1 : 1;
  if (a->t1 != b->t1) return a->t1 < b->t1 ? -1 : 1;
  if (a->block != b->block) return a->block < b->block ? -1 : 1;
  return a->cell < b->cell ? -1 : a->cell > b->cell;
}

/*
 * All segments of the ray, clipped to t >= 0. Exterior crossings are taken in depth
 * order: the first one not yet reached by a walk is where the line enters the grid again
 * (whatever the handedness of the cells), and the walk from it marks where it leaves.
 */
static void trace(scratch *s, const phx_raycast_scene *sc, const ray *r, phx_face_model model,
                  int sorted) {
  s->nbh = s->nseg = 0;
  crossings_reset(s);
  for (size_t b = 0; b < sc->nblocks && !s->nomem; ++b)
    boundary_hits(s, &sc->blocks[b], (int32_t)b, r, model);
  if (s->nomem) return;
  s->boundary_hits += s->nbh;
  if (s->nbh > 1) qsort(s->bh, s->nbh, sizeof *s->bh, cmp_bhit);
  for (size_t h = 0; h < s->nbh && !s->nomem; ++h) {
    bhit *b = &s->bh[h];
    if (b->used) continue;
    b->used = 1;
    walk(s, &sc->blocks[b->block], b->block, r, b->cell, b->lf, b->sub, b->t, model);
  }
  size_t m = 0;
  for (size_t g = 0; g < s->nseg; ++g) {
    phx_raycast_segment sg = s->seg[g];
    if (sg.t1 < 0) continue;
    if (sg.t0 < 0) sg.t0 = 0;
    s->seg[m++] = sg;
  }
  s->nseg = m;
  if (sorted && s->nseg > 1) qsort(s->seg, s->nseg, sizeof *s->seg, cmp_seg);
}

/* (1 - exp(-x)) / x, accurate for every x >= 0 (1 - x/2 below 1e-12). */
static double phi(double x) { return x > 1e-12 ? -expm1(-x) / x : 1.0 - 0.5 * x; }

/* ------------------------------------------------ transfer-function segments */

/* A cell's 8 points (corner bits di + 2 dj + 4 dk) and point scalars. */
typedef struct tf_cell {
  double x[8][3], s[8];
  double scale; /* the largest coordinate magnitude: what a residual can resolve */
} tf_cell;

/* Trilinear shape functions at r and their derivatives along each parameter. */
static void shape(double N[8], double dN[3][8], const double r[3]) {
  for (int v = 0; v < 8; ++v) {
    const double f[3] = {(v & 1) ? r[0] : 1 - r[0], (v & 2) ? r[1] : 1 - r[1],
                         (v & 4) ? r[2] : 1 - r[2]};
    const double g[3] = {(v & 1) ? 1 : -1, (v & 2) ? 1 : -1, (v & 4) ? 1 : -1};
    N[v] = f[0] * f[1] * f[2];
    dN[0][v] = g[0] * f[1] * f[2];
    dN[1][v] = f[0] * g[1] * f[2];
    dN[2][v] = f[0] * f[1] * g[2];
  }
}

/* The point scalar at p: Newton's method on x(r) = p from r (updated in place), then the
 * trilinear interpolation at r. Returns 0 when Newton did not converge (r is then the
 * last iterate clamped to the parameter box). */
static int tf_scalar(double *value, double r[3], const tf_cell *c, const double p[3]) {
  double N[8], dN[3][8];
  int ok = 0;
  for (int it = 0; it < 20 && !ok; ++it) {
    shape(N, dN, r);
    double f[3] = {-p[0], -p[1], -p[2]}, J[3][3] = {{0}};
    for (int v = 0; v < 8; ++v)
      for (int a = 0; a < 3; ++a) {
        f[a] += N[v] * c->x[v][a];
        for (int q = 0; q < 3; ++q) J[a][q] += dN[q][v] * c->x[v][a];
      }
    /* At the resolution of the coordinates: x(r) = p as well as doubles can say. */
    if (fmax(fabs(f[0]), fmax(fabs(f[1]), fabs(f[2]))) <= 16 * DBL_EPSILON * c->scale) {
      ok = 1;
      break;
    }
    /* Solve J d = f by Cramer's rule. */
    const double det = J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
                       J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
                       J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
    if (!(fabs(det) > 0) || !isfinite(det)) break;
    double d[3];
    for (int q = 0; q < 3; ++q) {
      double M[3][3];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) M[a][b] = b == q ? f[a] : J[a][b];
      d[q] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
              M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
              M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / det;
    }
    double step = 0;
    for (int q = 0; q < 3; ++q) {
      r[q] = clamp(r[q] - d[q], -0.5, 1.5);
      step = fmax(step, fabs(d[q]));
    }
    ok = step < 1e-12;
  }
  if (!ok)
    for (int q = 0; q < 3; ++q) r[q] = clamp(r[q], 0, 1);
  shape(N, dN, r);
  double v = 0;
  for (int k = 0; k < 8; ++k) v += N[k] * c->s[k];
  *value = v;
  return ok;
}

/* One sample of the transfer function along the segment: extinction, colour, and the
 * parametric coordinates found (the start of the next Newton solve nearby). */
typedef struct tf_sample {
  double kappa, rgb[3], r[3];
} tf_sample;

/* The piece of a segment of one cell: radiance I reaching its front end and its
 * transmittance T. */
typedef struct tf_piece {
  double I[3], T;
} tf_piece;

typedef struct tf_ctx {
  const tf_cell *cell;
  const phx_tf *tf;
  const ray *r;
  double per_length; /* tolerance per unit length */
  scratch *s;
} tf_ctx;

static void tf_at(tf_sample *out, const tf_ctx *cx, double t, const double r0[3]) {
  double p[3], value;
  for (int a = 0; a < 3; ++a) {
    p[a] = cx->r->o[a] + t * cx->r->d[a];
    out->r[a] = r0[a];
  }
  ++cx->s->tf_samples;
  if (!tf_scalar(&value, out->r, cx->cell, p)) ++cx->s->tf_newton_failures;
  out->kappa = phx_tf_eval(out->rgb, cx->tf, value);
}

/* A piece of length h with the constant values of one sample. */
static tf_piece tf_flat(const tf_sample *m, double h) {
  tf_piece q;
  const double x = m->kappa * h;
  q.T = exp(-x);
  const double one_minus_t = x * phi(x);
  for (int b = 0; b < 3; ++b) q.I[b] = m->rgb[b] * one_minus_t;
  return q;
}

/* front then back */
static tf_piece tf_join(const tf_piece *f, const tf_piece *b) {
  tf_piece q;
  for (int c = 0; c < 3; ++c) q.I[c] = f->I[c] + f->T * b->I[c];
  q.T = f->T * b->T;
  return q;
}

/* The piece [a, b] whose midpoint sample is mid, halved until it and its halves agree. */
static tf_piece tf_refine(const tf_ctx *cx, double a, double b, const tf_sample *mid,
                          const tf_piece *coarse, int depth) {
  const double h = b - a, m = 0.5 * (a + b);
  tf_sample ql, qr;
  tf_at(&ql, cx, a + 0.25 * h, mid->r);
  tf_at(&qr, cx, a + 0.75 * h, mid->r);
  const tf_piece fl = tf_flat(&ql, 0.5 * h), fr = tf_flat(&qr, 0.5 * h);
  const tf_piece fine = tf_join(&fl, &fr);
  double diff = fabs(fine.T - coarse->T);
  for (int c = 0; c < 3; ++c) diff = fmax(diff, fabs(fine.I[c] - coarse->I[c]));
  if (diff <= cx->per_length * h || depth >= 24) return fine;
  const tf_piece left = tf_refine(cx, a, m, &ql, &fl, depth + 1);
  const tf_piece right = tf_refine(cx, m, b, &qr, &fr, depth + 1);
  return tf_join(&left, &right);
}

/* A transfer-function segment of a cell with point scalars. */
static tf_piece tf_segment(scratch *s, const rblock *B, const phx_raycast_segment *sg,
                           const ray *r, const phx_tf *tf, double per_length) {
  tf_cell cell;
  int64_t ijk[3];
  cell_ijk(ijk, B, sg->cell);
  cell.scale = 0;
  for (int v = 0; v < 8; ++v) {
    const int64_t p = corner_index(B, ijk, v);
    for (int a = 0; a < 3; ++a) {
      cell.x[v][a] = B->b.xyz[3 * p + a];
      cell.scale = fmax(cell.scale, fabs(cell.x[v][a]));
    }
    cell.s[v] = B->scalars[p];
  }
  const tf_ctx cx = {&cell, tf, r, per_length, s};
  const double centre[3] = {0.5, 0.5, 0.5};
  tf_sample mid;
  tf_at(&mid, &cx, 0.5 * (sg->t0 + sg->t1), centre);
  const tf_piece coarse = tf_flat(&mid, sg->t1 - sg->t0);
  return tf_refine(&cx, sg->t0, sg->t1, &mid, &coarse, 0);
}

/* ------------------------------------------------------------- integration */

/* Clips the ray's segments at distance tmax (opaque geometry). */
static void clip_segments(scratch *s, double tmax) {
  size_t m = 0;
  for (size_t g = 0; g < s->nseg; ++g) {
    phx_raycast_segment sg = s->seg[g];
    if (sg.t0 >= tmax) continue;
    if (sg.t1 > tmax) sg.t1 = tmax;
    s->seg[m++] = sg;
  }
  s->nseg = m;
}

static void integrate(double *out, scratch *s, const phx_raycast_scene *sc, const ray *r,
                      const phx_raycast_desc *desc) {
  const int nb = sc->nbands;
  for (int b = 0; b < nb; ++b) out[b] = 0;
  if (desc->quantity == PHX_QUANTITY_OPTICAL_DEPTH) {
    for (size_t g = 0; g < s->nseg; ++g) {
      const phx_raycast_segment *sg = &s->seg[g];
      const double *kap = sc->blocks[sg->block].kappa + sg->cell * nb;
      const double l = sg->t1 - sg->t0;
      for (int b = 0; b < nb; ++b) out[b] += kap[b] * l;
    }
    return;
  }
  /* Back to front over the background: out = in T + (E / kappa)(1 - T). */
  for (int b = 0; b < nb; ++b) out[b] = desc->background[b];
  const double tol = desc->tf_tolerance > 0 ? desc->tf_tolerance : 1e-5;
  const double per_length = sc->diagonal > 0 ? tol / sc->diagonal : tol;
  for (size_t g = s->nseg; g-- > 0;) {
    const phx_raycast_segment *sg = &s->seg[g];
    const rblock *B = &sc->blocks[sg->block];
    const double l = sg->t1 - sg->t0;
    if (desc->tf) {
      if (!(l > 0)) continue;
      tf_piece q;
      if (B->scalars_on_cells) {
        tf_sample m;
        m.kappa = phx_tf_eval(m.rgb, desc->tf, B->scalars[sg->cell]);
        q = tf_flat(&m, l);
      } else {
        q = tf_segment(s, B, sg, r, desc->tf, per_length);
      }
      for (int b = 0; b < 3; ++b) out[b] = out[b] * q.T + q.I[b];
      continue;
    }
    const double *kap = B->kappa + sg->cell * nb;
    const double *em = B->emission ? B->emission + sg->cell * nb : NULL;
    for (int b = 0; b < nb; ++b) {
      const double x = kap[b] * l;
      const double e = em ? em[b] : 0.0;
      out[b] = out[b] * exp(-x) + e * l * phi(x);
    }
  }
}

/* ----------------------------------------------------------------- public */

int phx_raycast_ray(phx_raycast_segment *segs, size_t max_segs, const phx_raycast_scene *sc,
                    const double origin[3], const double dir[3], phx_face_model model) {
  if (!sc || !origin || !dir || (max_segs && !segs)) return PHX_E_INVALID;
  if (model != PHX_FACE_BILINEAR && model != PHX_FACE_TRIANGLES) return PHX_E_INVALID;
  ray r;
  if (!ray_init(&r, origin, dir)) return PHX_E_INVALID;
  scratch s;
  memset(&s, 0, sizeof s);
  trace(&s, sc, &r, model, 1);
  int ret;
  if (s.nomem)
    ret = PHX_E_NOMEM;
  else if (s.nseg > max_segs || s.nseg > INT32_MAX)
    ret = PHX_E_RANGE;
  else {
    if (s.nseg) memcpy(segs, s.seg, s.nseg * sizeof *segs);
    ret = (int)s.nseg;
  }
  free(s.bh);
  free(s.seg);
  free(s.key);
  free(s.stamp);
  return ret;
}

void phx_raycast_pixel_ray(double origin[3], double dir[3], const phx_view *v, int width,
                           int height, int i, int j) {
  const double sx = (2.0 * i + 1.0 - width) / height, sy = (height - 2.0 * j - 1.0) / height;
  if (v->parallel) {
    const double s = v->parallel_scale;
    for (int a = 0; a < 3; ++a) {
      origin[a] = v->eye[a] + s * (sx * v->right[a] + sy * v->up[a]);
      dir[a] = v->forward[a];
    }
    return;
  }
  const double s = v->tan_half_angle;
  double n = 0;
  for (int a = 0; a < 3; ++a) {
    origin[a] = v->eye[a];
    dir[a] = v->forward[a] + s * (sx * v->right[a] + sy * v->up[a]);
    n += dir[a] * dir[a];
  }
  n = sqrt(n);
  for (int a = 0; a < 3; ++a) dir[a] /= n;
}

/* Rows finished across all threads, for the progress callback. */
typedef struct progress {
  pthread_mutex_t lock;
  int done;
} progress;

typedef struct job {
  progress *prog;
  const phx_raycast_scene *sc;
  const phx_view *view;
  const phx_raycast_desc *desc;
  double *image;
  int index, nthreads;
  scratch s;
  uint64_t rays, segments, broken_rays;
} job;

static void *run_job(void *arg) {
  job *jb = arg;
  const int W = jb->desc->width, H = jb->desc->height, nb = jb->sc->nbands;
  const int radiance = jb->desc->quantity == PHX_QUANTITY_RADIANCE;
  for (int j = jb->index; j < H && !jb->s.nomem; j += jb->nthreads)
    for (int i = 0; i < W && !jb->s.nomem; ++i) {
      double o[3], d[3];
      phx_raycast_pixel_ray(o, d, jb->view, W, H, i, j);
      double *px = jb->image + ((size_t)j * (size_t)W + (size_t)i) * (size_t)nb;
      ray r;
      ++jb->rays;
      if (!ray_init(&r, o, d)) {
        for (int b = 0; b < nb; ++b) px[b] = radiance ? jb->desc->background[b] : 0;
        continue;
      }
      const uint64_t stopped = jb->s.broken + jb->s.long_walks;
      trace(&jb->s, jb->sc, &r, jb->desc->face_model, radiance);
      jb->broken_rays += jb->s.broken + jb->s.long_walks != stopped;
      if (jb->desc->clip_depth) {
        const double dz = jb->desc->clip_depth[(size_t)j * (size_t)W + (size_t)i];
        const double cosv = r.d[0] * jb->view->forward[0] + r.d[1] * jb->view->forward[1] +
                            r.d[2] * jb->view->forward[2];
        if (dz < INFINITY && cosv > 0) clip_segments(&jb->s, dz / cosv);
      }
      jb->segments += jb->s.nseg;
      integrate(px, &jb->s, jb->sc, &r, jb->desc);
      if (i + 1 == W && jb->desc->progress) {
        pthread_mutex_lock(&jb->prog->lock);
        jb->desc->progress(jb->desc->progress_user, ++jb->prog->done, H);
        pthread_mutex_unlock(&jb->prog->lock);
      }
    }
  return NULL;
}

int phx_raycast_image(double *image, size_t image_count, phx_raycast_stats *stats,
                      const phx_raycast_scene *sc, const phx_view *view,
                      const phx_raycast_desc *desc) {
  const double t0 = phx_seconds();
  if (stats) memset(stats, 0, sizeof *stats);
  if (!sc || !view || !desc || !image) return PHX_E_INVALID;
  if (desc->width < 1 || desc->height < 1 || desc->threads < 0 || desc->threads > 1024 ||
      (desc->face_model != PHX_FACE_BILINEAR && desc->face_model != PHX_FACE_TRIANGLES) ||
      (desc->quantity != PHX_QUANTITY_OPTICAL_DEPTH && desc->quantity != PHX_QUANTITY_RADIANCE))
    return PHX_E_INVALID;
  for (int b = 0; b < PHX_MAX_BANDS; ++b)
    if (!isfinite(desc->background[b])) return PHX_E_INVALID;
  if (desc->tf) {
    if (phx_tf_check(desc->tf, NULL, 0) != PHX_OK || sc->nbands != 3 ||
        desc->quantity != PHX_QUANTITY_RADIANCE || !(desc->tf_tolerance >= 0))
      return PHX_E_INVALID;
    for (size_t b = 0; b < sc->nblocks; ++b)
      if (!sc->blocks[b].scalars) return PHX_E_INVALID;
  } else {
    for (size_t b = 0; b < sc->nblocks; ++b)
      if (!sc->blocks[b].kappa) return PHX_E_INVALID;
  }
  const double need = (double)desc->width * (double)desc->height * (double)sc->nbands;
  if (need > (double)INT32_MAX) return PHX_E_INVALID;
  if ((double)image_count < need) return PHX_E_RANGE;
  const int nt = desc->threads ? (desc->threads < desc->height ? desc->threads : desc->height) : 1;
  job *jobs = calloc((size_t)nt, sizeof *jobs);
  pthread_t *tid = calloc((size_t)nt, sizeof *tid);
  int *started = calloc((size_t)nt, sizeof *started);
  if (!jobs || !tid || !started) {
    free(jobs);
    free(tid);
    free(started);
    return PHX_E_NOMEM;
  }
  progress prog;
  prog.done = 0;
  pthread_mutex_init(&prog.lock, NULL);
  for (int t = 0; t < nt; ++t) {
    jobs[t].prog = &prog;
    jobs[t].sc = sc;
    jobs[t].view = view;
    jobs[t].desc = desc;
    jobs[t].image = image;
    jobs[t].index = t;
    jobs[t].nthreads = nt;
  }
  for (int t = 1; t < nt; ++t) started[t] = pthread_create(&tid[t], NULL, run_job, &jobs[t]) == 0;
  run_job(&jobs[0]);
  for (int t = 1; t < nt; ++t) {
    if (started[t])
      pthread_join(tid[t], NULL);
    else
      run_job(&jobs[t]); /* its rows, on this thread */
  }
  int nomem = 0;
  phx_raycast_stats st;
  memset(&st, 0, sizeof st);
  for (int t = 0; t < nt; ++t) {
    nomem |= jobs[t].s.nomem;
    st.rays += jobs[t].rays;
    st.segments += jobs[t].segments;
    st.boundary_hits += jobs[t].s.boundary_hits;
    st.broken_walks += jobs[t].s.broken;
    st.long_walks += jobs[t].s.long_walks;
    st.broken_rays += jobs[t].broken_rays;
    st.tf_samples += jobs[t].s.tf_samples;
    st.tf_newton_failures += jobs[t].s.tf_newton_failures;
    free(jobs[t].s.bh);
    free(jobs[t].s.seg);
    free(jobs[t].s.key);
    free(jobs[t].s.stamp);
  }
  free(jobs);
  free(tid);
  free(started);
  pthread_mutex_destroy(&prog.lock);
  st.seconds = phx_seconds() - t0;
  if (stats) *stats = st;
  return nomem ? PHX_E_NOMEM : (int)need;
}
