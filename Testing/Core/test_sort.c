/*
 * test_sort.c - the visibility order (sort.c) against an independent reference: the CPU
 * reference ray caster, whose rays list the cells they cross sorted by distance (with the
 * same min-id triangle faces), and an independent long-double reading of every face.
 * One plain executable; checks stay on in every build type. Usage:
 *   test_sort [section] [--quick]
 * with section one of convex, curved, centroid, tangled, layers, exact, threads, badinput,
 * multiblock, abuffer, boundary, speed, degenerate (default: all). --quick uses fewer rays and a smaller speed grid
 * (sanitizers). Prints the numbers a README quotes: cells, edges, layers, cycles, violations,
 * cells/s.
 */
#include "check.h"
#include "phx_ref.h"
#include "phx_sort.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int quick = 0;

/* ---------------------------------------------------------------- helpers */

static phx_gen_grid gen(const char *spec) {
  phx_gen_grid g;
  char err[200];
  const int s = phx_gen_parse(&g, err, sizeof err, spec);
  CHECK(s == PHX_OK, "%s: %s", spec, err);
  return g;
}

static phx_raycast_scene *scene_of(const phx_gen_grid *g) {
  phx_raycast_block rb;
  memset(&rb, 0, sizeof rb);
  rb.block = g->block;
  rb.kappa = g->kappa;
  rb.emission = g->emission;
  phx_raycast_scene *sc = NULL;
  char err[200];
  const int s = phx_raycast_scene_create(&sc, err, sizeof err, &rb, 1, g->nbands);
  CHECK(s == PHX_OK, "scene: %s", err);
  return sc;
}

/* A camera looking along dir at `at` from distance dist; scale: parallel scale or view
 * angle (degrees). */
static phx_view make_view(const double at[3], const double dir[3], double dist, int parallel,
                          double scale) {
  phx_camera_desc d;
  memset(&d, 0, sizeof d);
  const double n = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  for (int a = 0; a < 3; ++a) {
    d.focal_point[a] = at[a];
    d.position[a] = at[a] - dist * dir[a] / n;
  }
  d.view_up[fabs(dir[1] / n) > 0.9 ? 2 : 1] = 1;
  d.parallel = parallel;
  if (parallel)
    d.parallel_scale = scale;
  else
    d.view_angle = scale;
  phx_view v;
  memset(&v, 0, sizeof v);
  CHECK(phx_view_init(&v, &d) == PHX_OK, "view init");
  return v;
}

static const double centre[3] = {0.5, 0.5, 0.5};

/* Axis-aligned views (faces exactly edge-on on axis-aligned grids), a body diagonal and
 * some oblique ones. */
static const double dirs[][3] = {{0, 0, -1},       {0, 0, 1},         {1, 0, 0}, {-1, 0, 0},
                                 {0, 1, 0},        {0, -1, 0},        {1, 1, 1}, {-1, 2, -0.5},
                                 {0.3, -0.8, 0.6}, {-0.9, -0.2, 0.35}};
#define NDIRS ((int)(sizeof dirs / sizeof dirs[0]))

static int64_t cells_of(const phx_block *b) {
  return (b->dims[0] - 1) * (b->dims[1] - 1) * (b->dims[2] - 1);
}

/* Sorts and checks that order is a permutation; returns a malloc'd order (the caller
 * frees), layer ends in *layer_end when asked (malloc'd, ncells entries). */
static int64_t *sort_block(phx_sort_stats *st, int64_t **layer_end, const phx_block *b,
                           const phx_view *v, phx_sort_mode mode, int threads) {
  const int64_t n = cells_of(b);
  int64_t *order = malloc((size_t)n * sizeof *order);
  int64_t *ends = layer_end ? malloc((size_t)n * sizeof *ends) : NULL;
  phx_sort_desc d;
  memset(&d, 0, sizeof d);
  d.mode = mode;
  d.threads = threads;
  const int r = phx_sort_block(order, (size_t)n, ends, ends ? (size_t)n : 0, st, b, v, &d);
  CHECK(r == n, "sort returned %d (%s), want %lld", r, phx_status_string(r), (long long)n);
  CHECK(st->cells == n, "stats cells %lld", (long long)st->cells);
  char *seen = calloc((size_t)n, 1);
  int64_t bad = 0;
  for (int64_t k = 0; k < n && r == n; ++k) {
    if (order[k] < 0 || order[k] >= n || seen[order[k]])
      ++bad;
    else
      seen[order[k]] = 1;
  }
  CHECK(bad == 0, "%lld entries of the order are out of range or repeated", (long long)bad);
  free(seen);
  if (mode == PHX_SORT_MPVO || mode == PHX_SORT_AUTO) {
    CHECK(st->edges + st->edge_on_faces + st->skipped_faces == st->faces,
          "edges %lld + edge-on %lld + skipped %lld != faces %lld", (long long)st->edges,
          (long long)st->edge_on_faces, (long long)st->skipped_faces, (long long)st->faces);
  }
  if (layer_end) *layer_end = ends;
  return order;
}

static int64_t *positions(const int64_t *order, int64_t n) {
  int64_t *pos = malloc((size_t)n * sizeof *pos);
  for (int64_t k = 0; k < n; ++k) pos[order[k]] = k;
  return pos;
}

/*
 * The independent reading of one interior face, the +a face of cell c (its lower cell), in
 * long double from world coordinates: the two min-id triangles (0, 1, 2) and (0, 2, 3),
 * each one's eye side t (perspective: det(p0 - eye, p1 - eye, p2 - eye); parallel: its
 * normal . forward), their sum, a scale for "clearly nonzero", and which cell the summed
 * normal points into (hand > 0: the higher one, by the cells' centroids).
 */
typedef struct face_ref {
  long double t1, t2, side, mag, hand;
} face_ref;

static void face_reference(face_ref *r, const phx_block *b, const phx_view *v, int64_t c, int a) {
  const int64_t d0 = b->dims[0], d1 = b->dims[1], n0 = d0 - 1, n1 = d1 - 1;
  const int64_t i = c % n0, j = (c / n0) % n1, k = c / (n0 * n1);
  const int64_t ps[3] = {1, d0, d0 * d1};
  const int b1 = (a + 1) % 3, b2 = (a + 2) % 3;
  const int64_t q = i + d0 * (j + d1 * k) + ps[a];
  const int64_t id[4] = {q, q + ps[b1], q + ps[b1] + ps[b2], q + ps[b2]};
  long double P[4][3], dir[3] = {0, 0, 0};
  for (int t = 0; t < 4; ++t)
    for (int x = 0; x < 3; ++x) {
      P[t][x] = (long double)b->xyz[3 * id[t] + x] - (v->parallel ? 0 : v->eye[x]);
      dir[x] += (long double)b->xyz[3 * (id[t] + ps[a]) + x] -
                (long double)b->xyz[3 * (id[t] - ps[a]) + x];
    }
  const int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
  long double N[3] = {0, 0, 0}, t[2], mag = 0;
  for (int h = 0; h < 2; ++h) {
    const long double *A = P[tri[h][0]], *B = P[tri[h][1]], *C = P[tri[h][2]];
    const long double u[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]};
    const long double w[3] = {C[0] - A[0], C[1] - A[1], C[2] - A[2]};
    const long double m[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                              u[0] * w[1] - u[1] * w[0]};
    for (int x = 0; x < 3; ++x) N[x] += m[x];
    const long double mm = sqrtl(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    if (v->parallel) {
      t[h] = m[0] * v->forward[0] + m[1] * v->forward[1] + m[2] * v->forward[2];
      mag += mm;
    } else {
      t[h] = A[0] * m[0] + A[1] * m[1] + A[2] * m[2];
      mag += mm * sqrtl(A[0] * A[0] + A[1] * A[1] + A[2] * A[2]);
    }
  }
  r->t1 = t[0];
  r->t2 = t[1];
  r->side = t[0] + t[1];
  r->mag = mag;
  r->hand = N[0] * dir[0] + N[1] * dir[1] + N[2] * dir[2];
}

/* Whether a face is not seen clearly from one side: its triangles face opposite ways (it
 * projects as a bow-tie) or one of them is (nearly) edge-on. No order of its two cells is
 * right for every ray through it. */
static int ref_folded(const face_ref *r) {
  const long double eps = 1e-12L * r->mag;
  return (r->t1 < 0) != (r->t2 < 0) || fabsl(r->t1) <= eps || fabsl(r->t2) <= eps;
}

/* The shared face of two cells (returns 0 when they share none): its lower cell and axis. */
static int shared_face(int64_t *lower, int *axis, const phx_block *b, int64_t c1, int64_t c2) {
  const int64_t n0 = b->dims[0] - 1, n1 = b->dims[1] - 1;
  const int64_t lo = c1 < c2 ? c1 : c2, hi = c1 < c2 ? c2 : c1, d = hi - lo;
  *lower = lo;
  if (d == 1 && hi % n0 != 0)
    *axis = 0;
  else if (d == n0 && (hi / n0) % n1 != 0)
    *axis = 1;
  else if (d == n0 * n1)
    *axis = 2;
  else
    return 0;
  return 1;
}

/* Whether the reference reads a face clearly (not nearly edge-on) and the order has its two
 * cells the wrong way round: an edge the sort gave up to break a cycle (or got wrong). */
static int ref_against(const face_ref *r, const int64_t *pos, int64_t lower, int64_t higher) {
  if (!(fabsl(r->side) > 1e-9L * r->mag) || r->hand == 0) return 0;
  /* side > 0: N points away from the eye; hand > 0: N points into the higher cell. Both:
   * the higher cell is behind and must come first. */
  const int higher_behind = (r->side > 0) == (r->hand > 0);
  return higher_behind ? pos[higher] > pos[lower] : pos[lower] > pos[higher];
}

/*
 * Violations of one order against W x H pixel rays: a cell farther along a ray must come
 * first. Only positive-length segments count, in consecutive pairs. A violating pair is
 *  - across a gap: the farther starts after the nearer ends (a bumpy boundary that the
 *    ray leaves and re-enters, the exterior-face A-buffer's business);
 *  - across a folded face (ref_folded): no order of the two is right for all its rays;
 *  - across an edge given up to break a cycle (ref_against);
 *  - else unexplained: a wrong order the sort had no excuse for.
 */
typedef struct ray_result {
  int64_t rays, rays_hit, rays_bad, pairs, bad, bad_gap, bad_folded, bad_given_up, bad_other;
} ray_result;

/*
 * Over a scene of several blocks (cell (b, c) is global first[b] + c; one block: first =
 * {0}): pairs of cells of different blocks count across gaps when the ray leaves one and
 * enters the other, else as unexplained; pairs within a block are classified as above.
 */
static void ray_check_multi(ray_result *out, const phx_raycast_scene *sc, const phx_block *blocks,
                            const int64_t *first, const int64_t *pos, const phx_view *v, int W,
                            int H) {
  enum { CAP = 4096 };
  static phx_raycast_segment seg[CAP];
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      double o[3], d[3];
      phx_raycast_pixel_ray(o, d, v, W, H, i, j);
      const int n = phx_raycast_ray(seg, CAP, sc, o, d, PHX_FACE_TRIANGLES);
      ++out->rays;
      CHECK(n >= 0, "ray (%d, %d): %s", i, j, phx_status_string(n));
      int prev = -1, bad = 0;
      for (int s = 0; s < n; ++s) {
        if (!(seg[s].t1 > seg[s].t0)) continue;
        const int64_t c = first[seg[s].block] + seg[s].cell;
        if (prev >= 0) {
          const int64_t cp = first[seg[prev].block] + seg[prev].cell;
          if (c != cp) {
            ++out->pairs;
            if (pos[c] > pos[cp]) {
              bad = 1;
              ++out->bad;
              int64_t lower;
              int axis;
              const phx_block *b = &blocks[seg[s].block];
              if (seg[s].t0 != seg[prev].t1) {
                ++out->bad_gap;
              } else if (seg[s].block == seg[prev].block &&
                         shared_face(&lower, &axis, b, seg[s].cell, seg[prev].cell)) {
                face_ref r;
                face_reference(&r, b, v, lower, axis);
                const int64_t higher = seg[s].cell == lower ? seg[prev].cell : seg[s].cell;
                const int64_t f = first[seg[s].block];
                /* ref_against reads positions of block-local cells */
                const int64_t *bpos = pos + f;
                if (ref_folded(&r))
                  ++out->bad_folded;
                else if (ref_against(&r, bpos, lower, higher))
                  ++out->bad_given_up;
                else
                  ++out->bad_other;
              } else {
                ++out->bad_other;
              }
            }
          }
        }
        prev = s;
      }
      if (prev >= 0) ++out->rays_hit;
      out->rays_bad += bad;
    }
}

/* ray_check_multi over a single block. */
static void ray_check(ray_result *out, const phx_raycast_scene *sc, const phx_block *b,
                      const int64_t *pos, const phx_view *v, int W, int H) {
  const int64_t first[1] = {0};
  ray_check_multi(out, sc, b, first, pos, v, W, H);
}

static void ray_add(ray_result *sum, const ray_result *r) {
  sum->rays += r->rays;
  sum->rays_hit += r->rays_hit;
  sum->rays_bad += r->rays_bad;
  sum->pairs += r->pairs;
  sum->bad += r->bad;
  sum->bad_gap += r->bad_gap;
  sum->bad_folded += r->bad_folded;
  sum->bad_given_up += r->bad_given_up;
  sum->bad_other += r->bad_other;
}

/*
 * Every interior face against the order: returns the number of faces the reference reads
 * clearly whose two cells are the wrong way round (ref_against), *folded of them on folded
 * faces; *nfolded counts the folded (or nearly edge-on) faces.
 */
static int64_t edge_check(int64_t *folded, int64_t *nfolded, const phx_block *b, const phx_view *v,
                          const int64_t *pos) {
  const int64_t n[3] = {b->dims[0] - 1, b->dims[1] - 1, b->dims[2] - 1};
  const int64_t cs[3] = {1, n[0], n[0] * n[1]};
  int64_t wrong = 0;
  *folded = *nfolded = 0;
  for (int64_t k = 0; k < n[2]; ++k)
    for (int64_t j = 0; j < n[1]; ++j)
      for (int64_t i = 0; i < n[0]; ++i) {
        const int64_t idx[3] = {i, j, k}, c = i + n[0] * (j + n[1] * k);
        for (int a = 0; a < 3; ++a) {
          if (idx[a] + 1 >= n[a]) continue;
          face_ref r;
          face_reference(&r, b, v, c, a);
          const int fold = ref_folded(&r);
          *nfolded += fold;
          if (ref_against(&r, pos, c, c + cs[a])) {
            ++wrong;
            *folded += fold;
          }
        }
      }
  return wrong;
}

/* ------------------------------------------------------------------ convex */

/* Sorts with a cycle policy (mode MPVO). */
static int64_t *sort_cycles(phx_sort_stats *st, const phx_block *b, const phx_view *v,
                            phx_sort_cycles cycles) {
  const int64_t n = cells_of(b);
  int64_t *order = malloc((size_t)n * sizeof *order);
  phx_sort_desc d;
  memset(&d, 0, sizeof d);
  d.cycles = cycles;
  const int r = phx_sort_block(order, (size_t)n, NULL, 0, st, b, v, &d);
  CHECK(r == n, "sort returned %d", r);
  return order;
}

/*
 * One grid from every direction, parallel and perspective. MPVO is exact for planar
 * convex cells in a convex grid; with curved faces, a face seen nearly edge-on can fold
 * (its triangles face opposite ways) and then no order is right for all its rays. So:
 * no violation except across folded faces (by the reference), none at all in a view
 * without folded faces, and every face the reference reads clearly is respected unless
 * it is folded. gaps_ok: pairs across a gap of a bumpy boundary are counted, not asserted.
 */
static void convex_grid(const char *spec, int gaps_ok) {
  phx_gen_grid g = gen(spec);
  phx_raycast_scene *sc = scene_of(&g);
  const int W = quick ? 20 : 48;
  ray_result sum, far_sum;
  memset(&sum, 0, sizeof sum);
  memset(&far_sum, 0, sizeof far_sum);
  int64_t edges = 0, layers = 0, cycles = 0, far_cycles = 0, edge_on = 0, given_up = 0;
  int64_t folded_views = 0, folded_faces = 0;
  for (int p = 0; p < 2; ++p)
    for (int dd = 0; dd < NDIRS; ++dd) {
      const phx_view v = make_view(centre, dirs[dd], 3.0, p, p ? 0.9 : 30.0);
      const char *kind = p ? "parallel" : "perspective";
      phx_sort_stats st;
      int64_t *order = sort_block(&st, NULL, &g.block, &v, PHX_SORT_MPVO, 1);
      int64_t *pos = positions(order, g.ncells);
      ray_result r;
      memset(&r, 0, sizeof r);
      ray_check(&r, sc, &g.block, pos, &v, W, W);
      ray_add(&sum, &r);
      int64_t wrong_folded = 0, nfolded = 0;
      const int64_t wrong = edge_check(&wrong_folded, &nfolded, &g.block, &v, pos);
      CHECK(r.bad_other == 0 && (gaps_ok || r.bad_gap == 0),
            "%s, %s view %d: %lld of %lld rays out of order: %lld pairs, %lld across gaps, "
            "%lld across folded faces, %lld across given-up edges, %lld unexplained",
            spec, kind, dd, (long long)r.rays_bad, (long long)r.rays_hit, (long long)r.bad,
            (long long)r.bad_gap, (long long)r.bad_folded, (long long)r.bad_given_up,
            (long long)r.bad_other);
      CHECK(nfolded > 0 || (r.rays_bad == 0 && st.cycles_broken == 0),
            "%s, %s view %d, no folded face: %lld rays out of order, %lld cycles", spec, kind, dd,
            (long long)r.rays_bad, (long long)st.cycles_broken);
      /* Edges are only ever given up to break cycles, at most 6 a forced cell. */
      CHECK(wrong <= 6 * st.cycles_broken,
            "%s, %s view %d: %lld faces against the "
            "reference (%lld folded), %lld cycles",
            spec, kind, dd, (long long)wrong, (long long)wrong_folded, (long long)st.cycles_broken);
      CHECK(st.skipped_faces == 0, "%s: %lld skipped faces", spec, (long long)st.skipped_faces);
      /* The same with the farthest-centroid cycle breaking, for comparison. */
      phx_sort_stats fst;
      int64_t *forder = sort_cycles(&fst, &g.block, &v, PHX_SORT_CYCLES_FARTHEST);
      int64_t *fpos = positions(forder, g.ncells);
      memset(&r, 0, sizeof r);
      ray_check(&r, sc, &g.block, fpos, &v, W, W);
      ray_add(&far_sum, &r);
      far_cycles += fst.cycles_broken;
      free(fpos);
      free(forder);
      edges += st.edges;
      layers += st.layers;
      cycles += st.cycles_broken;
      edge_on += st.edge_on_faces;
      given_up += wrong;
      folded_views += st.folded_faces > 0;
      folded_faces += st.folded_faces;
      free(pos);
      free(order);
    }
  printf("  %-28s %lld cells, %d views x %lld rays: per view %.0f edges, %.0f edge-on, "
         "%.1f folded, %.1f layers (%lld views with folded faces)\n"
         "  %-28s out of order: %lld of %lld hit rays, %lld pairs: %lld across folded "
         "faces, %lld across given-up edges, %lld across gaps; %lld cycles broken, %lld "
         "edges given up\n"
         "  %-28s with farthest-centroid cycle breaking: %lld rays, %lld pairs, %lld cycles\n",
         spec, (long long)g.ncells, 2 * NDIRS, (long long)(W * W), (double)edges / (2 * NDIRS),
         (double)edge_on / (2 * NDIRS), (double)folded_faces / (2 * NDIRS),
         (double)layers / (2 * NDIRS), (long long)folded_views, "", (long long)sum.rays_bad,
         (long long)sum.rays_hit, (long long)sum.bad, (long long)sum.bad_folded,
         (long long)sum.bad_given_up, (long long)sum.bad_gap, (long long)cycles,
         (long long)given_up, "", (long long)far_sum.rays_bad, (long long)far_sum.bad,
         (long long)far_cycles);
  phx_raycast_scene_destroy(sc);
  phx_gen_free(&g);
}

/* A perspective eye inside the grid. Cells behind the eye are on no ray; every cell the
 * rays see must be in order, except across folded faces. */
static void inside_camera(const char *spec) {
  phx_gen_grid g = gen(spec);
  phx_raycast_scene *sc = scene_of(&g);
  const double at[3] = {0.47, 0.52, 0.44};
  const double look[][3] = {{0.3, -0.2, 1}, {-1, 0.1, 0.2}, {0, 1, 0}, {0.5, 0.5, -0.7}};
  const int W = quick ? 20 : 48;
  ray_result sum;
  memset(&sum, 0, sizeof sum);
  int64_t cycles = 0;
  for (int l = 0; l < 4; ++l) {
    /* dist 1e-3: the eye sits at `at` (up to 1e-3) inside the grid. */
    const phx_view v = make_view(at, look[l], 1e-3, 0, 60.0);
    phx_sort_stats st;
    int64_t *order = sort_block(&st, NULL, &g.block, &v, PHX_SORT_MPVO, 1);
    int64_t *pos = positions(order, g.ncells);
    ray_result r;
    memset(&r, 0, sizeof r);
    ray_check(&r, sc, &g.block, pos, &v, W, W);
    ray_add(&sum, &r);
    cycles += st.cycles_broken;
    free(pos);
    free(order);
  }
  CHECK(sum.bad_other == 0 && sum.bad_gap == 0,
        "%s, eye inside: %lld of %lld rays out of order, %lld pairs, %lld unexplained", spec,
        (long long)sum.rays_bad, (long long)sum.rays_hit, (long long)sum.bad,
        (long long)sum.bad_other);
  printf("  %-28s eye inside, 4 views: %lld of %lld hit rays out of order (%lld pairs: %lld "
         "across folded faces, %lld across given-up edges), %lld cycles\n",
         spec, (long long)sum.rays_bad, (long long)sum.rays_hit, (long long)sum.bad,
         (long long)sum.bad_folded, (long long)sum.bad_given_up, (long long)cycles);
  phx_raycast_scene_destroy(sc);
  phx_gen_free(&g);
}

static void test_convex(void) {
  convex_grid("gen:warpedbox?n=8&amp=0.25", 0);
  convex_grid("gen:slabs", 0);
  convex_grid("gen:slabs?n=6&nz=3", 0);
  /* The perturbed lattice's boundary is bumpy: rays may leave and re-enter it, and such
   * pairs need the exterior-face A-buffer, not MPVO (counted, not asserted). */
  convex_grid("gen:random?sigma=0.05", 1);
  inside_camera("gen:warpedbox?n=8&amp=0.25");
}

/* ------------------------------------------------------------- curved, centroid */

/* Violations of one mode (and cycle policy) on one grid over every view. */
static ray_result mode_violations(int64_t *cycles, const phx_gen_grid *g,
                                  const phx_raycast_scene *sc, const double at[3], double dist,
                                  double pscale, phx_sort_mode mode, phx_sort_cycles policy) {
  const int W = quick ? 20 : 48;
  ray_result sum;
  memset(&sum, 0, sizeof sum);
  *cycles = 0;
  for (int p = 0; p < 2; ++p)
    for (int dd = 0; dd < NDIRS; ++dd) {
      const phx_view v = make_view(at, dirs[dd], dist, p, p ? pscale : 30.0);
      phx_sort_stats st;
      int64_t *order = mode == PHX_SORT_MPVO ? sort_cycles(&st, &g->block, &v, policy)
                                             : sort_block(&st, NULL, &g->block, &v, mode, 1);
      int64_t *pos = positions(order, g->ncells);
      ray_result r;
      memset(&r, 0, sizeof r);
      ray_check(&r, sc, &g->block, pos, &v, W, W);
      ray_add(&sum, &r);
      *cycles += st.cycles_broken;
      free(pos);
      free(order);
    }
  return sum;
}

/* The paper's twisted shell: curved faces and a non-convex (concave inside) grid, so MPVO
 * is not exact: pairs across gaps (rays leaving and re-entering) are what the exterior-
 * face A-buffer will fix. Reported; asserted: every cell once, no unexplained pair across
 * a shared face. */
static void test_curved(void) {
  const char *specs[] = {"gen:shell?twist=60", "gen:shell?twist=60&ni=48&nj=8&nk=8"};
  for (int s = 0; s < 2; ++s) {
    phx_gen_grid g = gen(specs[s]);
    phx_raycast_scene *sc = scene_of(&g);
    const double at[3] = {0, 0.5, 0.5};
    int64_t cycles, fcycles;
    const ray_result r =
        mode_violations(&cycles, &g, sc, at, 6.0, 1.3, PHX_SORT_MPVO, PHX_SORT_CYCLES_AREA);
    const ray_result f =
        mode_violations(&fcycles, &g, sc, at, 6.0, 1.3, PHX_SORT_MPVO, PHX_SORT_CYCLES_FARTHEST);
    printf("  %-38s %lld cells, %d views: MPVO %lld of %lld hit rays out of order, %lld "
           "pairs (%lld across gaps, %lld across folded faces, %lld across given-up edges, "
           "%lld unexplained), %lld cycles broken; farthest-centroid breaking: %lld rays, "
           "%lld cycles\n",
           specs[s], (long long)g.ncells, 2 * NDIRS, (long long)r.rays_bad, (long long)r.rays_hit,
           (long long)r.bad, (long long)r.bad_gap, (long long)r.bad_folded,
           (long long)r.bad_given_up, (long long)r.bad_other, (long long)cycles,
           (long long)f.rays_bad, (long long)fcycles);
    CHECK(r.rays_hit > 0, "%s: no ray hit the grid", specs[s]);
    CHECK(r.bad_other == 0, "%s: %lld unexplained pairs", specs[s], (long long)r.bad_other);
    phx_raycast_scene_destroy(sc);
    phx_gen_free(&g);
  }
}

/* The warped box stretched 8 times along x: long cells, whose centroids misorder. */
static phx_gen_grid stretched(void) {
  phx_gen_grid g = gen("gen:warpedbox?n=8&amp=0.2");
  for (int64_t p = 0; p < g.npoints; ++p) g.xyz[3 * p] *= 8.0;
  return g;
}

static void test_centroid(void) {
  for (int s = 0; s < 2; ++s) {
    phx_gen_grid g = s ? stretched() : gen("gen:shell?twist=60");
    const char *name = s ? "warpedbox n=8 stretched 8x in x" : "gen:shell?twist=60";
    phx_raycast_scene *sc = scene_of(&g);
    const double at_shell[3] = {0, 0.5, 0.5}, at_box[3] = {4, 0.5, 0.5};
    const double *at = s ? at_box : at_shell;
    const double dist = s ? 16.0 : 6.0, pscale = s ? 4.5 : 1.3;
    int64_t cm, cc;
    const ray_result m =
        mode_violations(&cm, &g, sc, at, dist, pscale, PHX_SORT_MPVO, PHX_SORT_CYCLES_AREA);
    const ray_result c =
        mode_violations(&cc, &g, sc, at, dist, pscale, PHX_SORT_CENTROID, PHX_SORT_CYCLES_AREA);
    printf("  %-38s rays out of order: MPVO %lld, centroid %lld, of %lld hit rays (pairs "
           "%lld vs %lld, of %lld)\n",
           name, (long long)m.rays_bad, (long long)c.rays_bad, (long long)m.rays_hit,
           (long long)m.bad, (long long)c.bad, (long long)m.pairs);
    CHECK(m.rays_bad < c.rays_bad, "%s: MPVO %lld rays out of order, centroid %lld", name,
          (long long)m.rays_bad, (long long)c.rays_bad);
    if (s)
      CHECK(m.bad_other == 0 && m.bad_gap == 0,
            "stretched box: MPVO %lld pairs out of order, %lld unexplained", (long long)m.bad,
            (long long)m.bad_other);
    phx_raycast_scene_destroy(sc);
    phx_gen_free(&g);
  }
}

/* ------------------------------------------------------------------ tangled */

static int64_t layer_check(const phx_block *b, const int64_t *ends, const phx_sort_stats *st,
                           const int64_t *order, const phx_view *v, int allow_edge_on);

static void test_tangled(void) {
  const char *specs[] = {"gen:random?sigma=0.6", "gen:random?sigma=0.6&n=16&seed=7",
                         "gen:random?sigma=1&seed=3"};
  for (int s = 0; s < 3; ++s) {
    phx_gen_grid g = gen(specs[s]);
    phx_raycast_scene *sc = scene_of(&g);
    int64_t cycles_total = 0, layers = 0, skipped = 0;
    ray_result sum;
    memset(&sum, 0, sizeof sum);
    for (int p = 0; p < 2; ++p)
      for (int dd = 0; dd < NDIRS; dd += 3) {
        const phx_view v = make_view(centre, dirs[dd], 3.0, p, p ? 0.9 : 30.0);
        phx_sort_stats st;
        int64_t *ends = NULL;
        int64_t *order = sort_block(&st, &ends, &g.block, &v, PHX_SORT_MPVO, 2);
        CHECK(st.layers >= 1 && ends[st.layers - 1] == g.ncells, "%s: last layer end %lld",
              specs[s], (long long)(st.layers ? ends[st.layers - 1] : -1));
        /* Forced cells stand alone in their layer: still no face-neighbours in one. */
        if (st.edge_on_faces + st.skipped_faces == 0)
          layer_check(&g.block, ends, &st, order, &v, 0);
        int64_t *pos = positions(order, g.ncells);
        ray_result r;
        memset(&r, 0, sizeof r);
        ray_check(&r, sc, &g.block, pos, &v, quick ? 12 : 24, quick ? 12 : 24);
        ray_add(&sum, &r);
        cycles_total += st.cycles_broken;
        layers += st.layers;
        skipped += st.skipped_faces;
        free(pos);
        free(order);
        free(ends);
      }
    printf("  %-34s %lld cells, 8 views: %lld cycles broken, %lld layers, %lld skipped "
           "faces, %lld of %lld rays out of order\n",
           specs[s], (long long)g.ncells, (long long)cycles_total, (long long)layers,
           (long long)skipped, (long long)sum.rays_bad, (long long)sum.rays_hit);
    if (s == 0)
      CHECK(cycles_total > 0, "sigma 0.6 should have cycles (%lld)", (long long)cycles_total);
    phx_raycast_scene_destroy(sc);
    phx_gen_free(&g);
  }
}

/* ------------------------------------------------------------------- layers */

/* Checks the layer ends and that no two cells of a layer share a face, except (with
 * allow_edge_on) faces seen edge-on in a parallel view; returns how many such pairs. */
static int64_t layer_check(const phx_block *b, const int64_t *ends, const phx_sort_stats *st,
                           const int64_t *order, const phx_view *v, int allow_edge_on) {
  const int64_t n = cells_of(b);
  int64_t *layer = malloc((size_t)n * sizeof *layer);
  int ok = 1;
  for (int64_t L = 0, k = 0; L < st->layers; ++L) {
    if (ends[L] <= k || ends[L] > n) ok = 0;
    for (; k < ends[L] && k < n; ++k) layer[order[k]] = L;
  }
  CHECK(ok && st->layers > 0 && ends[st->layers - 1] == n, "layer ends not increasing to %lld",
        (long long)n);
  const int64_t d0 = b->dims[0], d1 = b->dims[1],
                nc[3] = {b->dims[0] - 1, b->dims[1] - 1, b->dims[2] - 1};
  const int64_t ps[3] = {1, d0, d0 * d1}, cs[3] = {1, nc[0], nc[0] * nc[1]};
  int64_t same = 0, same_edge_on = 0;
  for (int64_t k = 0; k < nc[2]; ++k)
    for (int64_t j = 0; j < nc[1]; ++j)
      for (int64_t i = 0; i < nc[0]; ++i) {
        const int64_t idx[3] = {i, j, k}, c = i + nc[0] * (j + nc[1] * k);
        for (int a = 0; a < 3; ++a) {
          if (idx[a] + 1 >= nc[a] || layer[c] != layer[c + cs[a]]) continue;
          /* Allowed only when the face projects to a line (parallel views): all four
           * projected points collinear, by the exact predicate on phx_view_project. */
          const int b1 = (a + 1) % 3, b2 = (a + 2) % 3;
          const int64_t q = i + d0 * (j + d1 * k) + ps[a];
          const int64_t id[4] = {q, q + ps[b1], q + ps[b1] + ps[b2], q + ps[b2]};
          double p[4][3];
          for (int t = 0; t < 4; ++t) phx_view_project(p[t], v, b->xyz + 3 * id[t], 1, 3);
          const int flat = v->parallel && phx_orient2d(p[0], p[1], p[2]) == 0 &&
                           phx_orient2d(p[0], p[2], p[3]) == 0 &&
                           phx_orient2d(p[0], p[1], p[3]) == 0;
          if (flat && allow_edge_on)
            ++same_edge_on;
          else
            ++same;
        }
      }
  CHECK(same == 0, "%lld face-neighbours share a layer", (long long)same);
  free(layer);
  return same_edge_on;
}

static void test_layers(void) {
  phx_gen_grid g = gen("gen:warpedbox?n=8&amp=0.25");
  const double oblique[3] = {-1, 2, -0.5};
  for (int p = 0; p < 2; ++p) {
    const phx_view v = make_view(centre, oblique, 3.0, p, p ? 0.9 : 30.0);
    phx_sort_stats st;
    int64_t *ends = NULL;
    int64_t *order = sort_block(&st, &ends, &g.block, &v, PHX_SORT_MPVO, 1);
    layer_check(&g.block, ends, &st, order, &v, 0);
    CHECK(st.layers > 1, "oblique warpedbox: %lld layers", (long long)st.layers);
    CHECK(st.edge_on_faces == 0, "oblique: %lld edge-on", (long long)st.edge_on_faces);
    printf("  warpedbox n=8, oblique %-11s %lld cells, %lld edges, %lld layers (%.1f cells a "
           "layer)\n",
           p ? "parallel:" : "perspective:", (long long)st.cells, (long long)st.edges,
           (long long)st.layers, (double)st.cells / (double)st.layers);
    /* Too small a layer buffer: PHX_E_RANGE, with the order still complete and equal. */
    int64_t *order2 = malloc((size_t)g.ncells * sizeof *order2), ends2[3];
    phx_sort_stats st2;
    const int r = phx_sort_block(order2, (size_t)g.ncells, ends2, 3, &st2, &g.block, &v, NULL);
    CHECK(r == PHX_E_RANGE, "3 layer ends: %d", r);
    CHECK(memcmp(order, order2, (size_t)g.ncells * sizeof *order) == 0 &&
              memcmp(ends, ends2, sizeof ends2) == 0 && st2.layers == st.layers,
          "order after PHX_E_RANGE differs");
    free(order2);
    free(order);
    free(ends);
  }
  phx_gen_free(&g);
  /* Axis-aligned slabs seen along an axis: the faces along the view are edge-on, and the
   * cells across them may share a layer (they do not overlap). */
  phx_gen_grid s = gen("gen:slabs");
  const double along[3] = {0, 0, -1};
  const phx_view v = make_view(centre, along, 3.0, 1, 0.9);
  phx_sort_stats st;
  int64_t *ends = NULL;
  int64_t *order = sort_block(&st, &ends, &s.block, &v, PHX_SORT_MPVO, 1);
  const int64_t across = layer_check(&s.block, ends, &st, order, &v, 1);
  CHECK(st.layers == 4, "slabs along z: %lld layers, want 4 (one a k-plane)", (long long)st.layers);
  printf("  slabs along z (parallel):         %lld layers, %lld face-neighbour pairs in one "
         "layer across edge-on faces\n",
         (long long)st.layers, (long long)across);
  free(order);
  free(ends);
  phx_gen_free(&s);
}

/* -------------------------------------------------------------------- exact */

#ifdef __SIZEOF_INT128__
typedef __int128 wide;

/* Exact references on integer coordinates (|x| < 2^38, so 12 triple products fit). */
static int sign_wide(wide v) { return (v > 0) - (v < 0); }

static wide det_wide(const int64_t a[3], const int64_t b[3], const int64_t c[3]) {
  return (wide)a[0] * ((wide)b[1] * c[2] - (wide)b[2] * c[1]) -
         (wide)a[1] * ((wide)b[0] * c[2] - (wide)b[2] * c[0]) +
         (wide)a[2] * ((wide)b[0] * c[1] - (wide)b[1] * c[0]);
}

static int64_t rnd_int(phx_rng *rng, int64_t range) {
  return (int64_t)(phx_rng_next(rng) % (uint64_t)(2 * range + 1)) - range;
}
#endif

/* The face predicate near degeneracy: faces (nearly) through the eye at 2^-36 spacing,
 * against exact integer arithmetic, at scales 2^-200..2^200. */
static void predicate_check(void) {
#ifdef __SIZEOF_INT128__
  /* Eye at the origin looking along +z: eye coordinates are (-x, y, z), exactly. */
  phx_camera_desc cd;
  memset(&cd, 0, sizeof cd);
  cd.focal_point[2] = 1;
  phx_view persp, par;
  CHECK(phx_view_init(&persp, &cd) == PHX_OK, "view");
  cd.parallel = 1;
  CHECK(phx_view_init(&par, &cd) == PHX_OK, "view");
  phx_rng rng;
  phx_rng_seed(&rng, 11);
  const int64_t R = (int64_t)1 << 36;
  const double unit = 0x1p-36;
  const double scales[5] = {1, 0x1p-200, 0x1p200, 0x1p-190, 0x1p150};
  int64_t wrong = 0, zeros = 0, total = 0;
  for (int t = 0; t < (quick ? 20000 : 200000); ++t) {
    const int parallel = t & 1;
    int64_t q[4][3];
    for (int v = 0; v < 3; ++v)
      for (int a = 0; a < 3; ++a) q[v][a] = rnd_int(&rng, R);
    /* q3 so that the value is exactly 0 (perspective: q1 - q3 in span(q0, q2); parallel:
     * q3 - q1 parallel to q2 - q0 in xy), then nudged by a few units, or not at all. */
    const int64_t al = rnd_int(&rng, 1), be = rnd_int(&rng, 1);
    for (int a = 0; a < 3; ++a)
      q[3][a] =
          parallel ? q[1][a] + al * (q[2][a] - q[0][a]) : q[1][a] - al * q[0][a] - be * q[2][a];
    if (parallel) q[3][2] = rnd_int(&rng, R);
    if (t % 3) q[3][(t / 3) % 3] += rnd_int(&rng, 2);
    int want;
    if (parallel) {
      const wide v = (wide)(q[2][0] - q[0][0]) * (q[3][1] - q[1][1]) -
                     (wide)(q[2][1] - q[0][1]) * (q[3][0] - q[1][0]);
      want = sign_wide(v);
    } else {
      want = sign_wide(det_wide(q[0], q[1], q[2]) + det_wide(q[0], q[2], q[3]));
    }
    zeros += want == 0;
    for (int s = 0; s < 5; ++s) {
      double w[4][3];
      for (int v = 0; v < 4; ++v)
        for (int a = 0; a < 3; ++a) w[v][a] = (double)q[v][a] * unit * scales[s];
      const int got = phx_sort_face_side((const double(*)[3])w, parallel ? &par : &persp);
      ++total;
      if (got != want) {
        ++wrong;
        if (wrong < 5)
          fprintf(stderr, "  face %d scale %d (%s): got %d, want %d\n", t, s,
                  parallel ? "parallel" : "perspective", got, want);
      }
    }
  }
  CHECK(wrong == 0, "%lld of %lld near-degenerate faces got the wrong sign", (long long)wrong,
        (long long)total);
  printf("  face predicate: %lld near-degenerate faces at 2^-36 spacing (%lld exactly "
         "edge-on), each at 5 scales 2^-200..2^200: %lld of %lld signs wrong\n",
         (long long)(total / 5), (long long)zeros, (long long)wrong, (long long)total);
  /* Beyond the range: 0, never a guess. */
  const double huge[4][3] = {{0x1p260, 0, 1}, {0x1p260, 1, 1}, {0x1p260, 1, 2}, {0x1p260, 0, 2}};
  CHECK(phx_sort_face_side(huge, &persp) == 0, "2^260: not 0");
  const double nanq[4][3] = {{NAN, 0, 1}, {1, 1, 1}, {1, 1, 2}, {1, 0, 2}};
  CHECK(phx_sort_face_side(nanq, &persp) == 0, "NaN: not 0");
#else
  printf("  face predicate: SKIPPED (no __int128 for the exact reference)\n");
#endif
}

/* Slabs seen along z: the exact count of edge-on faces, the same at 1e-30 and 1e30. */
static void slabs_edge_on(void) {
  int64_t *ref[2] = {NULL, NULL};
  const double scales[3] = {1, 1e-30, 1e30};
  for (int s = 0; s < 3; ++s) {
    phx_gen_grid g = gen("gen:slabs"); /* 4 x 4 x 4 cells, 3 planes of 16 faces an axis */
    for (int64_t p = 0; p < 3 * g.npoints; ++p) g.xyz[p] *= scales[s];
    const double at[3] = {0.5 * scales[s], 0.5 * scales[s], 0.5 * scales[s]};
    const double along[3] = {0, 0, -1};
    for (int p = 0; p < 2; ++p) {
      const phx_view v = make_view(at, along, 3.0 * scales[s], p, p ? 0.9 * scales[s] : 30.0);
      phx_sort_stats st;
      int64_t *order = sort_block(&st, NULL, &g.block, &v, PHX_SORT_MPVO, 1);
      /* Parallel: every x- and y-face is along the view (96). Perspective from x = y = 0.5:
       * only the faces in the planes x = 0.5 and y = 0.5 contain the eye (32). */
      const int64_t want = p ? 96 : 32;
      CHECK(st.edge_on_faces == want && st.edges == 144 - want,
            "slabs x %g, %s: %lld edge-on, %lld edges; want %lld", scales[s],
            p ? "parallel" : "perspective", (long long)st.edge_on_faces, (long long)st.edges,
            (long long)want);
      CHECK(st.exact_faces >= st.edge_on_faces, "exact %lld", (long long)st.exact_faces);
      if (s == 0)
        ref[p] = order;
      else {
        CHECK(memcmp(order, ref[p], (size_t)g.ncells * sizeof *order) == 0,
              "slabs x %g (%s): order differs from the unit grid's", scales[s],
              p ? "parallel" : "perspective");
        free(order);
      }
    }
    phx_gen_free(&g);
  }
  free(ref[0]);
  free(ref[1]);
  printf("  slabs along z: 96 (parallel) and 32 (perspective) edge-on faces, the same order "
         "at 1e-30 and 1e30\n");
}

static void test_exact(void) {
  predicate_check();
  slabs_edge_on();
}

/* ------------------------------------------------------------------ threads */

static void test_threads(void) {
  const char *specs[] = {"gen:warpedbox?n=24&amp=0.25", "gen:random?sigma=0.6&n=24"};
  const double oblique[3] = {0.3, -0.8, 0.6};
  for (int s = 0; s < 2; ++s) {
    phx_gen_grid g = gen(specs[s]);
    for (int p = 0; p < 2; ++p) {
      const phx_view v = make_view(centre, oblique, 3.0, p, p ? 0.9 : 30.0);
      phx_sort_stats st1;
      int64_t *e1 = NULL;
      int64_t *o1 = sort_block(&st1, &e1, &g.block, &v, PHX_SORT_MPVO, 1);
      const int tc[3] = {2, 3, 7};
      for (int t = 0; t < 3; ++t) {
        phx_sort_stats st;
        int64_t *e = NULL;
        int64_t *o = sort_block(&st, &e, &g.block, &v, PHX_SORT_MPVO, tc[t]);
        CHECK(memcmp(o, o1, (size_t)g.ncells * sizeof *o) == 0 && st.layers == st1.layers &&
                  memcmp(e, e1, (size_t)st.layers * sizeof *e) == 0 && st.edges == st1.edges &&
                  st.cycles_broken == st1.cycles_broken && st.exact_faces == st1.exact_faces,
              "%s: %d threads differ from 1", specs[s], tc[t]);
        free(o);
        free(e);
      }
      /* Caller scratch: the same result without allocating. */
      phx_sort_desc d;
      memset(&d, 0, sizeof d);
      d.scratch_bytes = phx_sort_scratch_bytes(&g.block, &d);
      d.scratch = malloc(d.scratch_bytes);
      int64_t *o = malloc((size_t)g.ncells * sizeof *o);
      phx_sort_stats st;
      CHECK(phx_sort_block(o, (size_t)g.ncells, NULL, 0, &st, &g.block, &v, &d) == g.ncells &&
                memcmp(o, o1, (size_t)g.ncells * sizeof *o) == 0,
            "%s: caller scratch differs", specs[s]);
      free(d.scratch);
      free(o);
      free(o1);
      free(e1);
    }
    phx_gen_free(&g);
  }
}

/* ----------------------------------------------------------------- badinput */

static void test_badinput(void) {
  phx_gen_grid g = gen("gen:warpedbox?n=3");
  const double dir[3] = {0.2, 0.3, -1};
  phx_view v = make_view(centre, dir, 3.0, 0, 30.0);
  int64_t order[27], ends[27];
  phx_sort_stats st;
  phx_sort_desc d;
  memset(&d, 0, sizeof d);
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, &v, NULL) == 27, "NULL desc");
  CHECK(phx_sort_block(order, 27, NULL, 0, NULL, &g.block, &v, &d) == 27, "NULL stats, ends");
  CHECK(phx_sort_block(NULL, 27, ends, 27, &st, &g.block, &v, &d) == PHX_E_INVALID, "NULL order");
  CHECK(phx_sort_block(order, 27, ends, 27, &st, NULL, &v, &d) == PHX_E_INVALID, "NULL block");
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, NULL, &d) == PHX_E_INVALID, "NULL view");
  CHECK(phx_sort_block(order, 26, ends, 27, &st, &g.block, &v, &d) == PHX_E_RANGE, "26 < 27");
  CHECK(phx_sort_block(order, 27, ends, 0, &st, &g.block, &v, &d) == PHX_E_RANGE, "0 layers");
  phx_block b = g.block;
  b.xyz = NULL;
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &b, &v, &d) == PHX_E_INVALID, "NULL xyz");
  /* A 1-thick block has no cells: nothing to order, and no error. */
  b = g.block;
  b.dims[0] = 1;
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &b, &v, &d) == 0 && st.cells == 0,
        "a 1-thick block orders 0 cells");
  const int64_t bad_dims[][3] = {
      {0, 4, 4}, {4, 0, 4}, {4, 4, -3}, {4, 4, (int64_t)1 << 40}, {1 << 20, 1 << 20, 1 << 20}};
  for (int k = 0; k < 5; ++k) {
    b = g.block;
    memcpy(b.dims, bad_dims[k], sizeof b.dims);
    CHECK(phx_sort_block(order, 27, ends, 27, &st, &b, &v, &d) == PHX_E_INVALID,
          "dims %lld %lld %lld", (long long)b.dims[0], (long long)b.dims[1], (long long)b.dims[2]);
    CHECK(phx_sort_scratch_bytes(&b, &d) == 0, "scratch bytes for bad dims");
  }
  d.mode = (phx_sort_mode)9;
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, &v, &d) == PHX_E_INVALID, "mode 9");
  d.mode = (phx_sort_mode)-1;
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, &v, &d) == PHX_E_INVALID, "mode -1");
  d.mode = PHX_SORT_MPVO;
  d.threads = -2;
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, &v, &d) == PHX_E_INVALID, "threads -2");
  d.threads = 100000; /* capped */
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, &v, &d) == 27, "threads 100000");
  d.threads = 0;
  phx_view nv = v;
  nv.forward[1] = NAN;
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, &nv, &d) == PHX_E_INVALID, "NaN view");
  /* Too-small scratch: allocates instead. */
  char tiny[8];
  d.scratch = tiny;
  d.scratch_bytes = sizeof tiny;
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, &v, &d) == 27, "tiny scratch");
  d.scratch = NULL;
  d.scratch_bytes = 0;
  /* NONE and CENTROID. */
  d.mode = PHX_SORT_NONE;
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, &v, &d) == 27 && order[5] == 5 &&
            st.layers == 0,
        "NONE");
  d.mode = PHX_SORT_CENTROID;
  CHECK(phx_sort_block(order, 27, ends, 27, &st, &g.block, &v, &d) == 27 && st.layers == 0,
        "CENTROID");
  d.mode = PHX_SORT_AUTO;
  /* NaN, Inf and huge points: terminates, every cell once, the faces counted. */
  const double poison[3] = {NAN, INFINITY, 1e300};
  for (int k = 0; k < 3; ++k) {
    g.xyz[3 * 21 + k % 3] = poison[k];
    for (int m = 0; m < 3; ++m) {
      d.mode = (phx_sort_mode)(m + 1);
      const int64_t *o = sort_block(&st, NULL, &g.block, &v, d.mode, 1);
      if (m == 2)
        CHECK(st.skipped_faces > 0, "poisoned point %d: %lld skipped", k,
              (long long)st.skipped_faces);
      free((void *)o);
    }
  }
  /* A block of one cell, and a flat (collapsed) one. */
  const double one[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                            {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
  phx_block ob = {&one[0][0], {2, 2, 2}, 0};
  CHECK(phx_sort_block(order, 1, ends, 1, &st, &ob, &v, NULL) == 1 && order[0] == 0 &&
            st.layers == 1 && ends[0] == 1,
        "one cell");
  double flat[27 * 3];
  for (int p = 0; p < 27; ++p) {
    flat[3 * p] = p % 3;
    flat[3 * p + 1] = (p / 3) % 3;
    flat[3 * p + 2] = 0; /* every point on z = 0 */
  }
  phx_block fb = {flat, {3, 3, 3}, 0};
  const int64_t *fo = sort_block(&st, NULL, &fb, &v, PHX_SORT_MPVO, 1);
  free((void *)fo);
  printf("  flat 2x2x2 block: %lld edges, %lld edge-on, %lld skipped faces, %lld cycles\n",
         (long long)st.edges, (long long)st.edge_on_faces, (long long)st.skipped_faces,
         (long long)st.cycles_broken);
  phx_gen_free(&g);
}

/* --------------------------------------------------------------- multiblock */

#define MAX_SPLIT 8

/* A generated grid cut into blocks (phx_sort_blocks' input) with copies of its points, so
 * that the points of an interface are bitwise the same in both blocks. */
typedef struct split_grid {
  int nblocks;
  phx_block blocks[MAX_SPLIT];
  phx_raycast_block rb[MAX_SPLIT];
  double *xyz[MAX_SPLIT], *kappa[MAX_SPLIT], *emission[MAX_SPLIT];
  int64_t first[MAX_SPLIT + 1];
  int64_t *to_whole;       /* global cell of the blocks -> cell of the whole grid */
  int64_t interface_faces; /* faces of the whole grid on a cut */
  int64_t ncells;
} split_grid;

/*
 * Cuts g into parts[0] x parts[1] x parts[2] blocks (i fastest), part q of an axis of n
 * cells holding cells n q / p .. n (q + 1) / p - 1. With flip, block 1 has its j axis
 * reversed (an index space oriented differently from its neighbours'). Blocks get distinct
 * id_offsets (their points numbered one after the other).
 */
static void split_make(split_grid *s, const phx_gen_grid *g, const int parts[3], int flip) {
  memset(s, 0, sizeof *s);
  const int64_t d[3] = {g->block.dims[0], g->block.dims[1], g->block.dims[2]};
  const int64_t n[3] = {d[0] - 1, d[1] - 1, d[2] - 1};
  s->nblocks = parts[0] * parts[1] * parts[2];
  CHECK(s->nblocks >= 1 && s->nblocks <= MAX_SPLIT, "%d blocks", s->nblocks);
  s->interface_faces =
      (parts[0] - 1) * n[1] * n[2] + (parts[1] - 1) * n[2] * n[0] + (parts[2] - 1) * n[0] * n[1];
  s->ncells = g->ncells;
  s->to_whole = malloc((size_t)g->ncells * sizeof *s->to_whole);
  int64_t cbase = 0, pbase = 0;
  for (int b = 0; b < s->nblocks; ++b) {
    const int q[3] = {b % parts[0], (b / parts[0]) % parts[1], b / (parts[0] * parts[1])};
    int64_t lo[3], m[3]; /* first cell and cells per axis */
    for (int a = 0; a < 3; ++a) {
      lo[a] = n[a] * q[a] / parts[a];
      m[a] = n[a] * (q[a] + 1) / parts[a] - lo[a];
    }
    const int fl = flip && b == 1;
    const int64_t np = (m[0] + 1) * (m[1] + 1) * (m[2] + 1), nc = m[0] * m[1] * m[2];
    s->xyz[b] = malloc((size_t)np * 3 * sizeof(double));
    s->kappa[b] = malloc((size_t)(nc * g->nbands) * sizeof(double));
    s->emission[b] = malloc((size_t)(nc * g->nbands) * sizeof(double));
    for (int64_t k = 0; k <= m[2]; ++k)
      for (int64_t j = 0; j <= m[1]; ++j)
        for (int64_t i = 0; i <= m[0]; ++i) {
          const int64_t jw = fl ? lo[1] + m[1] - j : lo[1] + j;
          const int64_t pw = (lo[0] + i) + d[0] * (jw + d[1] * (lo[2] + k));
          const int64_t pl = i + (m[0] + 1) * (j + (m[1] + 1) * k);
          memcpy(s->xyz[b] + 3 * pl, g->xyz + 3 * pw, 3 * sizeof(double));
        }
    for (int64_t k = 0; k < m[2]; ++k)
      for (int64_t j = 0; j < m[1]; ++j)
        for (int64_t i = 0; i < m[0]; ++i) {
          const int64_t jw = fl ? lo[1] + m[1] - 1 - j : lo[1] + j;
          const int64_t cw = (lo[0] + i) + n[0] * (jw + n[1] * (lo[2] + k));
          const int64_t cl = i + m[0] * (j + m[1] * k);
          s->to_whole[cbase + cl] = cw;
          for (int t = 0; t < g->nbands; ++t) {
            s->kappa[b][cl * g->nbands + t] = g->kappa[cw * g->nbands + t];
            s->emission[b][cl * g->nbands + t] = g->emission[cw * g->nbands + t];
          }
        }
    phx_block *bl = &s->blocks[b];
    bl->xyz = s->xyz[b];
    for (int a = 0; a < 3; ++a) bl->dims[a] = m[a] + 1;
    bl->id_offset = pbase;
    memset(&s->rb[b], 0, sizeof s->rb[b]);
    s->rb[b].block = *bl;
    s->rb[b].kappa = s->kappa[b];
    s->rb[b].emission = s->emission[b];
    s->first[b] = cbase;
    cbase += nc;
    pbase += np;
  }
  s->first[s->nblocks] = cbase;
  CHECK(cbase == g->ncells, "split: %lld cells of %lld", (long long)cbase, (long long)g->ncells);
}

static void split_free(split_grid *s) {
  for (int b = 0; b < s->nblocks; ++b) {
    free(s->xyz[b]);
    free(s->kappa[b]);
    free(s->emission[b]);
  }
  free(s->to_whole);
  memset(s, 0, sizeof *s);
}

/* phx_sort_blocks over a split grid, checked to be a permutation of the global cells. */
static int64_t *sort_split(phx_sort_stats *st, int64_t **layer_end, const split_grid *s,
                           const phx_view *v, phx_sort_mode mode, int threads) {
  const int64_t n = s->ncells;
  int64_t *order = malloc((size_t)n * sizeof *order);
  int64_t *ends = layer_end ? malloc((size_t)n * sizeof *ends) : NULL;
  phx_sort_desc d;
  memset(&d, 0, sizeof d);
  d.mode = mode;
  d.threads = threads;
  const int r = phx_sort_blocks(order, (size_t)n, ends, ends ? (size_t)n : 0, st, s->blocks,
                                (size_t)s->nblocks, v, &d);
  CHECK(r == n, "sort_blocks returned %d (%s), want %lld", r, phx_status_string(r), (long long)n);
  CHECK(st->cells == n, "stats cells %lld", (long long)st->cells);
  char *seen = calloc((size_t)n, 1);
  int64_t bad = 0;
  for (int64_t k = 0; k < n && r == n; ++k) {
    if (order[k] < 0 || order[k] >= n || seen[order[k]])
      ++bad;
    else
      seen[order[k]] = 1;
  }
  CHECK(bad == 0, "%lld entries of the multiblock order are out of range or repeated",
        (long long)bad);
  free(seen);
  if (mode == PHX_SORT_MPVO || mode == PHX_SORT_AUTO)
    CHECK(st->edges + st->edge_on_faces + st->skipped_faces == st->faces,
          "multiblock: edges %lld + edge-on %lld + skipped %lld != faces %lld",
          (long long)st->edges, (long long)st->edge_on_faces, (long long)st->skipped_faces,
          (long long)st->faces);
  if (layer_end) *layer_end = ends;
  return order;
}

/* The positions, in a global order of the split grid, of the whole grid's cells. */
static int64_t *whole_positions(const int64_t *order, const split_grid *s) {
  int64_t *pos = malloc((size_t)s->ncells * sizeof *pos);
  for (int64_t k = 0; k < s->ncells; ++k) pos[s->to_whole[order[k]]] = k;
  return pos;
}

/* Rays out of order through the split grid's own (multiblock) reference scene: cell
 * (block b, c) is global first[b] + c. */
static void ray_check_blocks(ray_result *out, const phx_raycast_scene *sc, const split_grid *s,
                             const int64_t *pos, const phx_view *v, int W, int H) {
  ray_check_multi(out, sc, s->blocks, s->first, pos, v, W, H);
}

/* The naive multiblock order: each block sorted alone, the blocks concatenated in index
 * order (global indices). */
static int64_t *naive_order(const split_grid *s, const phx_view *v) {
  int64_t *order = malloc((size_t)s->ncells * sizeof *order);
  for (int b = 0; b < s->nblocks; ++b) {
    const int64_t nb = s->first[b + 1] - s->first[b];
    phx_sort_stats st;
    const int r =
        phx_sort_block(order + s->first[b], (size_t)nb, NULL, 0, &st, &s->blocks[b], v, NULL);
    CHECK(r == nb, "block %d: %d", b, r);
    for (int64_t k = 0; k < nb; ++k) order[s->first[b] + k] += s->first[b];
  }
  return order;
}

/*
 * One grid cut into blocks, from every direction, parallel and perspective: the matched
 * faces are exactly the faces on the cuts; the multiblock order, read against the whole
 * grid's reference rays, is as good as the single-block sort of the whole grid (no pair
 * unexplained, and rays out of order within a few of the whole grid's); a naive
 * concatenation of per-block orders is worse. gaps_ok as in convex_grid.
 */
static void multiblock_grid(const char *spec, const int parts[3], int flip, int gaps_ok) {
  phx_gen_grid g = gen(spec);
  split_grid s;
  split_make(&s, &g, parts, flip);
  phx_raycast_scene *whole = scene_of(&g), *msc = NULL;
  char err[200];
  CHECK(phx_raycast_scene_create(&msc, err, sizeof err, s.rb, (size_t)s.nblocks, g.nbands) ==
            PHX_OK,
        "multiblock scene: %s", err);
  const int W = quick ? 20 : 48;
  ray_result single, multi, naive, mscene, nscene;
  memset(&single, 0, sizeof single);
  memset(&multi, 0, sizeof multi);
  memset(&naive, 0, sizeof naive);
  memset(&mscene, 0, sizeof mscene);
  memset(&nscene, 0, sizeof nscene);
  int64_t cyc_single = 0, cyc_multi = 0, same_edges = 1, layers = 0;
  phx_sort_stats st;
  memset(&st, 0, sizeof st);
  for (int p = 0; p < 2; ++p)
    for (int dd = 0; dd < NDIRS; ++dd) {
      const int shell = strstr(spec, "shell") != NULL;
      const double at_shell[3] = {0, 0.5, 0.5};
      const phx_view v = make_view(shell ? at_shell : centre, dirs[dd], shell ? 6.0 : 3.0, p,
                                   p ? (shell ? 1.3 : 0.9) : 30.0);
      phx_sort_stats ws;
      int64_t *worder = sort_block(&ws, NULL, &g.block, &v, PHX_SORT_MPVO, 1);
      int64_t *wpos = positions(worder, g.ncells);
      ray_result r;
      memset(&r, 0, sizeof r);
      ray_check(&r, whole, &g.block, wpos, &v, W, W);
      ray_add(&single, &r);
      cyc_single += ws.cycles_broken;

      int64_t *ends = NULL;
      int64_t *order = sort_split(&st, &ends, &s, &v, PHX_SORT_MPVO, 2);
      CHECK(st.matched_block_faces == s.interface_faces, "%s: %lld matched block faces, want %lld",
            spec, (long long)st.matched_block_faces, (long long)s.interface_faces);
      CHECK(st.exterior_faces == ws.exterior_faces && st.faces == ws.faces,
            "%s: %lld exterior faces, %lld faces; the whole grid %lld, %lld", spec,
            (long long)st.exterior_faces, (long long)st.faces, (long long)ws.exterior_faces,
            (long long)ws.faces);
      CHECK(st.layers >= 1 && ends[st.layers - 1] == g.ncells, "%s: last layer end", spec);
      /* Same points, same diagonals, same predicate: the same edges (flip changes the
       * diagonals of block 1's faces). */
      if (st.edges != ws.edges || st.edge_on_faces != ws.edge_on_faces) same_edges = 0;
      int64_t *mpos = whole_positions(order, &s);
      memset(&r, 0, sizeof r);
      ray_check(&r, whole, &g.block, mpos, &v, W, W);
      ray_add(&multi, &r);
      cyc_multi += st.cycles_broken;
      layers += st.layers;
      int64_t *gpos = positions(order, s.ncells);
      memset(&r, 0, sizeof r);
      ray_check_blocks(&r, msc, &s, gpos, &v, W, W);
      ray_add(&mscene, &r);

      int64_t *norder = naive_order(&s, &v);
      int64_t *npos = whole_positions(norder, &s);
      memset(&r, 0, sizeof r);
      ray_check(&r, whole, &g.block, npos, &v, W, W);
      ray_add(&naive, &r);
      int64_t *ngpos = positions(norder, s.ncells);
      memset(&r, 0, sizeof r);
      ray_check_blocks(&r, msc, &s, ngpos, &v, W, W);
      ray_add(&nscene, &r);
      free(ngpos);
      free(npos);
      free(norder);
      free(gpos);
      free(mpos);
      free(order);
      free(ends);
      free(wpos);
      free(worder);
    }
  const char *name = spec + 4;
  printf("  %-24s %dx%dx%d blocks%s: %lld cells, %lld matched block faces (want %lld), %lld "
         "exterior; %.1f layers a view\n"
         "  %-24s rays out of order of %lld hit (%d views): naive concatenation %lld (%lld "
         "pairs), matched %lld (%lld pairs: %lld folded, %lld given up, %lld gaps, %lld "
         "unexplained; %lld cycles), whole grid %lld (%lld pairs; %lld cycles)\n"
         "  %-24s through the multiblock reference scene: naive %lld, matched %lld rays (%lld "
         "pairs, %lld across gaps)\n",
         name, parts[0], parts[1], parts[2], flip ? ", block 1 j-reversed" : "",
         (long long)g.ncells, (long long)st.matched_block_faces, (long long)s.interface_faces,
         (long long)st.exterior_faces, (double)layers / (2 * NDIRS), "", (long long)single.rays_hit,
         2 * NDIRS, (long long)naive.rays_bad, (long long)naive.bad, (long long)multi.rays_bad,
         (long long)multi.bad, (long long)multi.bad_folded, (long long)multi.bad_given_up,
         (long long)multi.bad_gap, (long long)multi.bad_other, (long long)cyc_multi,
         (long long)single.rays_bad, (long long)single.bad, (long long)cyc_single, "",
         (long long)nscene.rays_bad, (long long)mscene.rays_bad, (long long)mscene.bad,
         (long long)mscene.bad_gap);
  CHECK(multi.rays_hit == single.rays_hit, "%s: hit rays differ", spec);
  CHECK(multi.bad_other == 0 && (gaps_ok || multi.bad_gap == 0),
        "%s: matched order has %lld unexplained pairs, %lld across gaps", spec,
        (long long)multi.bad_other, (long long)multi.bad_gap);
  if (!flip) CHECK(same_edges, "%s: the split grid's edges differ from the whole grid's", spec);
  /* As good as the whole grid's order: the same rays, up to cycle breaking ties (a
   * different numbering can break a cycle elsewhere). */
  CHECK(multi.rays_bad <= single.rays_bad + single.rays_bad / 4 + 4,
        "%s: matched %lld rays out of order, whole grid %lld", spec, (long long)multi.rays_bad,
        (long long)single.rays_bad);
  CHECK(naive.rays_bad > multi.rays_bad + 20, "%s: naive %lld rays out of order, matched %lld",
        spec, (long long)naive.rays_bad, (long long)multi.rays_bad);
  phx_raycast_scene_destroy(msc);
  phx_raycast_scene_destroy(whole);
  split_free(&s);
  phx_gen_free(&g);
}

/* One block through phx_sort_blocks is phx_sort_block; the multiblock order does not
 * depend on the thread count or on caller scratch; CENTROID and NONE are global. */
static void multiblock_same(void) {
  phx_gen_grid g = gen("gen:warpedbox?n=12&amp=0.25");
  const int parts[3] = {2, 2, 2};
  split_grid s;
  split_make(&s, &g, parts, 1);
  const double oblique[3] = {0.3, -0.8, 0.6};
  for (int p = 0; p < 2; ++p) {
    const phx_view v = make_view(centre, oblique, 3.0, p, p ? 0.9 : 30.0);
    for (int m = 1; m <= 3; ++m) {
      phx_sort_stats a, b;
      int64_t *ea = NULL, *eb = NULL;
      int64_t *oa = sort_block(&a, &ea, &g.block, &v, (phx_sort_mode)m, 1);
      int64_t *ob = malloc((size_t)g.ncells * sizeof *ob);
      eb = malloc((size_t)g.ncells * sizeof *eb);
      phx_sort_desc d;
      memset(&d, 0, sizeof d);
      d.mode = (phx_sort_mode)m;
      CHECK(phx_sort_blocks(ob, (size_t)g.ncells, eb, (size_t)g.ncells, &b, &g.block, 1, &v, &d) ==
                g.ncells,
            "one block");
      CHECK(memcmp(oa, ob, (size_t)g.ncells * sizeof *oa) == 0 && a.layers == b.layers &&
                memcmp(ea, eb, (size_t)a.layers * sizeof *ea) == 0 && a.edges == b.edges &&
                b.matched_block_faces == 0,
            "mode %d: phx_sort_blocks of one block differs from phx_sort_block", m);
      if (m == PHX_SORT_MPVO)
        CHECK(b.exterior_faces == 6 * 12 * 12, "one block: %lld exterior faces",
              (long long)b.exterior_faces);
      free(oa);
      free(ob);
      free(ea);
      free(eb);
      /* Threads and scratch, on 8 blocks (one j-reversed). */
      phx_sort_stats s1;
      int64_t *e1 = NULL;
      int64_t *o1 = sort_split(&s1, &e1, &s, &v, (phx_sort_mode)m, 1);
      if (m == PHX_SORT_NONE)
        for (int64_t k = 0; k < g.ncells; ++k) CHECK(o1[k] == k, "NONE at %lld", (long long)k);
      if (m != PHX_SORT_MPVO)
        CHECK(s1.layers == 0 && s1.matched_block_faces == 0, "mode %d: layers, matches", m);
      const int tc[2] = {3, 7};
      for (int t = 0; t < 2; ++t) {
        phx_sort_stats st;
        int64_t *e = NULL;
        int64_t *o = sort_split(&st, &e, &s, &v, (phx_sort_mode)m, tc[t]);
        CHECK(memcmp(o, o1, (size_t)g.ncells * sizeof *o) == 0 && st.layers == s1.layers &&
                  memcmp(e, e1, (size_t)st.layers * sizeof *e) == 0 && st.edges == s1.edges &&
                  st.matched_block_faces == s1.matched_block_faces,
              "multiblock mode %d: %d threads differ from 1", m, tc[t]);
        free(o);
        free(e);
      }
      d.scratch_bytes = phx_sort_blocks_scratch_bytes(s.blocks, (size_t)s.nblocks, &d);
      CHECK(m == PHX_SORT_NONE || d.scratch_bytes > 0, "scratch bytes");
      d.scratch = malloc(d.scratch_bytes ? d.scratch_bytes : 1);
      int64_t *o = malloc((size_t)g.ncells * sizeof *o);
      phx_sort_stats st;
      CHECK(phx_sort_blocks(o, (size_t)g.ncells, NULL, 0, &st, s.blocks, (size_t)s.nblocks, &v,
                            &d) == g.ncells &&
                memcmp(o, o1, (size_t)g.ncells * sizeof *o) == 0,
            "multiblock mode %d: caller scratch differs", m);
      free(d.scratch);
      free(o);
      free(o1);
      free(e1);
    }
  }
  printf("  warpedbox n=12 in 2x2x2 blocks: phx_sort_blocks of the whole block equals "
         "phx_sort_block (3 modes); 1, 3, 7 threads and caller scratch give the same order\n");
  split_free(&s);
  phx_gen_free(&g);
}

/* Faces that nearly coincide do not match; a face equal to one in the same block (a
 * collapsed, periodic grid) does not match either. */
static void multiblock_near(void) {
  phx_gen_grid g = gen("gen:warpedbox?n=6&amp=0.25");
  const int parts[3] = {2, 1, 1};
  split_grid s;
  split_make(&s, &g, parts, 0);
  const double dir[3] = {0.3, -0.8, 0.6};
  const phx_view v = make_view(centre, dir, 3.0, 0, 30.0);
  phx_sort_stats st;
  free(sort_split(&st, NULL, &s, &v, PHX_SORT_MPVO, 1));
  CHECK(st.matched_block_faces == 36, "6x6 interface: %lld", (long long)st.matched_block_faces);
  /* One interface point of block 1 moved by one ulp: the 4 faces around it stay exterior. */
  const int64_t d0 = s.blocks[1].dims[0], d1 = s.blocks[1].dims[1];
  const int64_t p = 0 + d0 * (3 + d1 * 3); /* i = 0 (the interface), j = k = 3 */
  s.xyz[1][3 * p + 1] = nextafter(s.xyz[1][3 * p + 1], 2.0);
  free(sort_split(&st, NULL, &s, &v, PHX_SORT_MPVO, 1));
  /* Each block: 3 x 6 x 6 cells, 2 (36 + 18 + 18) = 144 boundary faces. */
  CHECK(st.matched_block_faces == 32 && st.exterior_faces == 2 * 144 - 2 * 32,
        "one ulp off: %lld matched, %lld exterior", (long long)st.matched_block_faces,
        (long long)st.exterior_faces);
  /* -0 and +0 are the same coordinate. */
  s.xyz[1][3 * p + 1] = nextafter(s.xyz[1][3 * p + 1], -2.0);
  int64_t zeroed = 0;
  for (int b = 0; b < 2; ++b)
    for (int64_t q = 0; q < s.blocks[b].dims[0] * d1 * s.blocks[b].dims[2]; ++q)
      for (int a = 0; a < 3; ++a)
        if (s.xyz[b][3 * q + a] == 0) {
          s.xyz[b][3 * q + a] = b ? -0.0 : 0.0;
          zeroed += b;
        }
  free(sort_split(&st, NULL, &s, &v, PHX_SORT_MPVO, 1));
  CHECK(zeroed > 0 && st.matched_block_faces == 36, "-0: %lld matched",
        (long long)st.matched_block_faces);
  /* A NaN on the interface: its faces match nothing, the sort still completes. */
  s.xyz[0][3 * (3 + 4 * (2 + 7 * 2))] = NAN; /* block 0's i = 3 (the interface), j = k = 2 */
  free(sort_split(&st, NULL, &s, &v, PHX_SORT_MPVO, 1));
  CHECK(st.matched_block_faces == 32, "NaN: %lld matched", (long long)st.matched_block_faces);
  printf("  warpedbox n=6 in 2 blocks: 36 faces matched; one point one ulp off: 32; -0 for "
         "+0: 36; a NaN point: 32\n");
  split_free(&s);
  phx_gen_free(&g);
}

static void multiblock_badinput(void) {
  phx_gen_grid g = gen("gen:warpedbox?n=3");
  const int parts[3] = {1, 1, 3};
  split_grid s;
  split_make(&s, &g, parts, 0);
  const double dir[3] = {0.2, 0.3, -1};
  const phx_view v = make_view(centre, dir, 3.0, 0, 30.0);
  int64_t order[27], ends[27];
  phx_sort_stats st;
  CHECK(phx_sort_blocks(order, 27, ends, 27, &st, s.blocks, 3, &v, NULL) == 27 &&
            st.matched_block_faces == 18,
        "3 blocks: %lld matched", (long long)st.matched_block_faces);
  CHECK(phx_sort_blocks(order, 27, ends, 27, &st, NULL, 3, &v, NULL) == PHX_E_INVALID, "NULL");
  CHECK(phx_sort_blocks(order, 27, ends, 27, &st, s.blocks, 0, &v, NULL) == PHX_E_INVALID, "0");
  CHECK(phx_sort_blocks(NULL, 27, ends, 27, &st, s.blocks, 3, &v, NULL) == PHX_E_INVALID, "order");
  CHECK(phx_sort_blocks(order, 27, ends, 27, &st, s.blocks, 3, NULL, NULL) == PHX_E_INVALID,
        "view");
  CHECK(phx_sort_blocks(order, 26, ends, 27, &st, s.blocks, 3, &v, NULL) == PHX_E_RANGE, "26");
  CHECK(phx_sort_blocks(order, 27, ends, 2, &st, s.blocks, 3, &v, NULL) == PHX_E_RANGE, "2 layers");
  phx_block bb[3] = {s.blocks[0], s.blocks[1], s.blocks[2]};
  bb[2].xyz = NULL;
  CHECK(phx_sort_blocks(order, 27, ends, 27, &st, bb, 3, &v, NULL) == PHX_E_INVALID, "NULL xyz");
  bb[2] = s.blocks[2];
  /* An empty (1-thick) block among others: left out, the others keep their numbers. */
  bb[1].dims[1] = 1;
  {
    const int n1 = phx_sort_blocks(order, 27, ends, 27, &st, bb, 3, &v, NULL);
    const int64_t c0 = (s.blocks[0].dims[0] - 1) * (s.blocks[0].dims[1] - 1) * (s.blocks[0].dims[2] - 1);
    const int64_t c2 = (s.blocks[2].dims[0] - 1) * (s.blocks[2].dims[1] - 1) * (s.blocks[2].dims[2] - 1);
    int ok = n1 == (int)(c0 + c2);
    for (int k = 0; ok && k < n1; ++k) ok = order[k] >= 0 && order[k] < c0 + c2;
    CHECK(ok, "an empty block among others: %d cells", n1);
    CHECK(phx_sort_blocks_scratch_bytes(bb, 3, NULL) > 0, "scratch bytes, an empty block");
  }
  bb[1].dims[1] = 0;
  CHECK(phx_sort_blocks(order, 27, ends, 27, &st, bb, 3, &v, NULL) == PHX_E_INVALID, "dims 0");
  /* Each block fine alone, too many cells together (never read). */
  phx_block big[2] = {{s.xyz[0], {1100, 1100, 1000}, 0}, {s.xyz[0], {1100, 1100, 1000}, 0}};
  CHECK(phx_sort_blocks(order, 27, ends, 27, &st, big, 2, &v, NULL) == PHX_E_INVALID,
        "over INT_MAX cells");
  CHECK(phx_sort_blocks_scratch_bytes(big, 2, NULL) == 0, "scratch bytes, too many cells");
  phx_sort_desc d;
  memset(&d, 0, sizeof d);
  d.mode = (phx_sort_mode)7;
  CHECK(phx_sort_blocks(order, 27, ends, 27, &st, s.blocks, 3, &v, &d) == PHX_E_INVALID, "mode");
  split_free(&s);
  phx_gen_free(&g);
}

static void test_multiblock(void) {
  const int i2[3] = {2, 1, 1}, j2k2[3] = {1, 2, 2}, k3[3] = {1, 1, 3}, i3[3] = {3, 1, 1},
            ij[3] = {2, 2, 1}, ijk[3] = {2, 2, 2};
  multiblock_grid("gen:warpedbox?n=8&amp=0.25", i2, 0, 0);
  multiblock_grid("gen:warpedbox?n=8&amp=0.25", j2k2, 0, 0);
  multiblock_grid("gen:warpedbox?n=8&amp=0.25", k3, 0, 0);
  multiblock_grid("gen:warpedbox?n=8&amp=0.25", i2, 1, 0);
  multiblock_grid("gen:warpedbox?n=8&amp=0.25", ijk, 1, 0);
  multiblock_grid("gen:shell?twist=60", i3, 0, 1);
  multiblock_grid("gen:shell?twist=60", ij, 0, 1);
  multiblock_grid("gen:random?sigma=0.05", ij, 0, 1);
  multiblock_same();
  multiblock_near();
  multiblock_badinput();
}

/* ------------------------------------------------------------------ abuffer */

/* phx_sort_blocks in a mode with an A-buffer of W x H pixels (EXACT), checked to be a
 * permutation of the global cells. */
static int64_t *sort_ab(phx_sort_stats *st, const phx_block *blocks, int nblocks, const phx_view *v,
                        phx_sort_mode mode, int W, int H, int threads) {
  int64_t n = 0;
  for (int b = 0; b < nblocks; ++b) n += cells_of(&blocks[b]);
  int64_t *order = malloc((size_t)n * sizeof *order);
  int64_t *ends = malloc((size_t)n * sizeof *ends);
  phx_sort_desc d;
  memset(&d, 0, sizeof d);
  d.mode = mode;
  d.threads = threads;
  d.abuffer_width = W;
  d.abuffer_height = H;
  const int r =
      phx_sort_blocks(order, (size_t)n, ends, (size_t)n, st, blocks, (size_t)nblocks, v, &d);
  CHECK(r == n, "sort returned %d (%s), want %lld", r, phx_status_string(r), (long long)n);
  char *seen = calloc((size_t)n, 1);
  int64_t bad = 0;
  for (int64_t k = 0; k < n && r == n; ++k) {
    if (order[k] < 0 || order[k] >= n || seen[order[k]])
      ++bad;
    else
      seen[order[k]] = 1;
  }
  CHECK(bad == 0, "%lld entries of the order are out of range or repeated", (long long)bad);
  CHECK(st->edges + st->edge_on_faces + st->skipped_faces == st->faces,
        "edges %lld + edge-on %lld + skipped %lld != faces %lld", (long long)st->edges,
        (long long)st->edge_on_faces, (long long)st->skipped_faces, (long long)st->faces);
  CHECK(st->layers >= 1 && ends[st->layers - 1] == n, "last layer end");
  CHECK(mode == PHX_SORT_EXACT || (st->abuffer_edges == 0 && st->abuffer_entries == 0),
        "mode %d: A-buffer stats %lld, %lld", (int)mode, (long long)st->abuffer_edges,
        (long long)st->abuffer_entries);
  free(seen);
  free(ends);
  return order;
}


/* MPVO against EXACT on some blocks over a list of views: rays out of order (A-buffer at
 * the rays' own resolution), A-buffer edges and entries, time. Returns per-mode sums. */
typedef struct ab_result {
  ray_result r[2]; /* MPVO, EXACT */
  int64_t edges, entries, cycles[2], views, gap_views;
  double seconds[2];
} ab_result;

static void ab_compare(ab_result *out, const phx_block *blocks, int nblocks,
                       const phx_raycast_scene *sc, const phx_view *v, int W) {
  int64_t first[MAX_SPLIT + 1];
  first[0] = 0;
  for (int b = 0; b < nblocks; ++b) first[b + 1] = first[b] + cells_of(&blocks[b]);
  ray_result r[2];
  for (int m = 0; m < 2; ++m) {
    phx_sort_stats st;
    int64_t *order = sort_ab(&st, blocks, nblocks, v, m ? PHX_SORT_EXACT : PHX_SORT_MPVO, W, W, 1);
    int64_t *pos = positions(order, first[nblocks]);
    memset(&r[m], 0, sizeof r[m]);
    ray_check_multi(&r[m], sc, blocks, first, pos, v, W, W);
    ray_add(&out->r[m], &r[m]);
    out->cycles[m] += st.cycles_broken;
    out->seconds[m] += st.seconds;
    if (m) {
      out->edges += st.abuffer_edges;
      out->entries += st.abuffer_entries;
    }
    free(pos);
    free(order);
  }
  ++out->views;
  out->gap_views += r[0].bad_gap > 0;
  /* Per view: EXACT leaves no pair across a gap and none unexplained (only pairs across
   * folded faces and across edges given up to break their cycles), and where MPVO had gap
   * pairs, fewer pairs out of order (a ray can stay out of order for a folded face). */
  CHECK(r[1].bad_gap == 0 && r[1].bad_other == 0,
        "EXACT: %lld rays out of order, %lld pairs across gaps, %lld unexplained (MPVO %lld "
        "rays, %lld gaps)",
        (long long)r[1].rays_bad, (long long)r[1].bad_gap, (long long)r[1].bad_other,
        (long long)r[0].rays_bad, (long long)r[0].bad_gap);
  CHECK(r[0].bad_gap == 0 || r[1].bad < r[0].bad,
        "EXACT %lld pairs out of order, MPVO %lld (%lld across gaps)", (long long)r[1].bad,
        (long long)r[0].bad, (long long)r[0].bad_gap);
}

static void ab_print(const char *name, const ab_result *a, int W) {
  printf("  %-34s %lld views x %d^2 rays: rays out of order MPVO %lld, EXACT %lld of %lld hit "
         "(pairs %lld vs %lld; MPVO across gaps %lld in %lld views; EXACT across folded faces "
         "%lld, given-up edges %lld); A-buffer %.1f edges, %.0f entries a view; cycles %lld vs "
         "%lld; %.2f vs %.2f ms a view\n",
         name, (long long)a->views, W, (long long)a->r[0].rays_bad, (long long)a->r[1].rays_bad,
         (long long)a->r[0].rays_hit, (long long)a->r[0].bad, (long long)a->r[1].bad,
         (long long)a->r[0].bad_gap, (long long)a->gap_views, (long long)a->r[1].bad_folded,
         (long long)a->r[1].bad_given_up, (double)a->edges / (double)a->views,
         (double)a->entries / (double)a->views, (long long)a->cycles[0], (long long)a->cycles[1],
         1e3 * a->seconds[0] / (double)a->views, 1e3 * a->seconds[1] / (double)a->views);
}

/* The twisted half shell: its inner (concave) surface makes rays leave and re-enter it. */
static void abuffer_shell(const char *spec) {
  phx_gen_grid g = gen(spec);
  phx_raycast_scene *sc = scene_of(&g);
  const int W = quick ? 20 : 48;
  const double at[3] = {0, 0.5, 0.5};
  ab_result a;
  memset(&a, 0, sizeof a);
  ray_result fine;
  memset(&fine, 0, sizeof fine);
  int64_t fine_edges = 0;
  double fine_seconds = 0;
  for (int p = 0; p < 2; ++p)
    for (int dd = 0; dd < NDIRS; ++dd) {
      const phx_view v = make_view(at, dirs[dd], 6.0, p, p ? 1.3 : 30.0);
      ab_compare(&a, &g.block, 1, sc, &v, W);
      /* The default 256 x 256 A-buffer, whose pixel centres are not the rays': reported. */
      phx_sort_stats st;
      int64_t *order = sort_ab(&st, &g.block, 1, &v, PHX_SORT_EXACT, 0, 0, 1);
      int64_t *pos = positions(order, g.ncells);
      ray_result r;
      memset(&r, 0, sizeof r);
      ray_check(&r, sc, &g.block, pos, &v, W, W);
      ray_add(&fine, &r);
      fine_edges += st.abuffer_edges;
      fine_seconds += st.seconds;
      free(pos);
      free(order);
    }
  ab_print(spec, &a, W);
  printf("  %-34s EXACT with the default 256^2 A-buffer: %lld rays out of order (%lld pairs, "
         "%lld across gaps, %lld unexplained); %.1f edges, %.2f ms a view\n",
         "", (long long)fine.rays_bad, (long long)fine.bad, (long long)fine.bad_gap,
         (long long)fine.bad_other, (double)fine_edges / (double)a.views,
         1e3 * fine_seconds / (double)a.views);
  CHECK(fine.bad_other == 0 && fine.bad_gap <= a.r[0].bad_gap,
        "%s, 256^2 A-buffer: %lld unexplained pairs, %lld across gaps (MPVO %lld)", spec,
        (long long)fine.bad_other, (long long)fine.bad_gap, (long long)a.r[0].bad_gap);
  CHECK(a.gap_views > 0 && a.r[1].rays_bad < a.r[0].rays_bad,
        "%s: MPVO gaps in %lld views, rays out of order MPVO %lld, EXACT %lld", spec,
        (long long)a.gap_views, (long long)a.r[0].rays_bad, (long long)a.r[1].rays_bad);
  phx_raycast_scene_destroy(sc);
  phx_gen_free(&g);
}

/* Two warped boxes that do not touch (the second moved by shift), seen so that one is
 * behind the other: MPVO leaves the blocks unordered relative to each other. */
static void abuffer_two_boxes(const double shift[3]) {
  phx_gen_grid g[2] = {gen("gen:warpedbox?n=6&amp=0.25"), gen("gen:warpedbox?n=5&amp=-0.2")};
  for (int64_t p = 0; p < g[1].npoints; ++p)
    for (int a = 0; a < 3; ++a) g[1].xyz[3 * p + a] += shift[a];
  phx_block blocks[2] = {g[0].block, g[1].block};
  blocks[1].id_offset = g[0].npoints;
  phx_raycast_block rb[2];
  memset(rb, 0, sizeof rb);
  for (int b = 0; b < 2; ++b) {
    rb[b].block = blocks[b];
    rb[b].kappa = g[b].kappa;
    rb[b].emission = g[b].emission;
  }
  phx_raycast_scene *sc = NULL;
  char err[200];
  CHECK(phx_raycast_scene_create(&sc, err, sizeof err, rb, 2, 1) == PHX_OK, "scene: %s", err);
  const double mid[3] = {0.5 + shift[0] / 2, 0.5 + shift[1] / 2, 0.5 + shift[2] / 2};
  const double along[][3] = {{shift[0], shift[1], shift[2]},
                             {-shift[0], -shift[1], -shift[2]},
                             {shift[0] + 0.3, shift[1] - 0.4, shift[2] + 0.2},
                             {-shift[0] + 0.2, -shift[1] + 0.1, -shift[2] - 0.5}};
  const int W = quick ? 20 : 48;
  ab_result a;
  memset(&a, 0, sizeof a);
  for (int p = 0; p < 2; ++p)
    for (int l = 0; l < 4; ++l) {
      const phx_view v = make_view(mid, along[l], 8.0, p, p ? 2.0 : 30.0);
      ab_compare(&a, blocks, 2, sc, &v, W);
    }
  char name[64];
  snprintf(name, sizeof name, "2 warped boxes, gap (%g,%g,%g)", shift[0], shift[1], shift[2]);
  ab_print(name, &a, W);
  CHECK(a.gap_views > 0 && a.r[1].rays_bad < a.r[0].rays_bad && a.edges > 0,
        "two boxes: MPVO gaps in %lld views, rays out of order MPVO %lld, EXACT %lld",
        (long long)a.gap_views, (long long)a.r[0].rays_bad, (long long)a.r[1].rays_bad);
  phx_raycast_scene_destroy(sc);
  phx_gen_free(&g[0]);
  phx_gen_free(&g[1]);
}

/* A convex grid: no ray leaves and re-enters, so no A-buffer edge and MPVO's very order,
 * from outside and from an eye inside the grid (perspective triangles clipped at the eye). */
static void abuffer_convex(void) {
  phx_gen_grid g = gen("gen:warpedbox?n=8&amp=0.25");
  const double at_in[3] = {0.47, 0.52, 0.44};
  const double look[3] = {0.3, -0.2, 1};
  int64_t views = 0, entries = 0;
  for (int p = 0; p < 3; ++p)
    for (int dd = 0; dd < NDIRS; dd += (p == 2 ? 5 : 1)) {
      const phx_view v = p == 2 ? make_view(at_in, dd ? look : dirs[dd], 1e-3, 0, 60.0)
                                : make_view(centre, dirs[dd], 3.0, p, p ? 0.9 : 30.0);
      phx_sort_stats sm, se;
      int64_t *om = sort_ab(&sm, &g.block, 1, &v, PHX_SORT_MPVO, 0, 0, 1);
      int64_t *oe = sort_ab(&se, &g.block, 1, &v, PHX_SORT_EXACT, 64, 48, 1);
      CHECK(se.abuffer_edges == 0 && se.abuffer_entries > 0,
            "convex, view %d/%d: %lld edges, %lld entries", p, dd, (long long)se.abuffer_edges,
            (long long)se.abuffer_entries);
      CHECK(memcmp(om, oe, (size_t)g.ncells * sizeof *om) == 0 && sm.layers == se.layers &&
                sm.cycles_broken == se.cycles_broken,
            "convex, view %d/%d: EXACT without A-buffer edges differs from MPVO", p, dd);
      ++views;
      entries += se.abuffer_entries;
      free(om);
      free(oe);
    }
  printf("  warpedbox n=8 (convex), %lld views (2 with the eye inside): no A-buffer edge, "
         "MPVO's order; %.0f entries a view at 64x48\n",
         (long long)views, (double)entries / (double)views);
  phx_gen_free(&g);
}

/* EXACT's order does not depend on the thread count or on caller scratch; the default
 * resolution; bad A-buffer sizes and framing. */
static void abuffer_misc(void) {
  phx_gen_grid g = gen("gen:shell?twist=180&ni=16&nj=4&nk=4");
  const double at[3] = {0, 0.5, 0.5}, dir[3] = {-0.9, -0.2, 0.35};
  const phx_view v = make_view(at, dir, 6.0, 1, 1.3);
  phx_sort_stats s1, s3;
  int64_t *o1 = sort_ab(&s1, &g.block, 1, &v, PHX_SORT_EXACT, 0, 0, 1);
  int64_t *o3 = sort_ab(&s3, &g.block, 1, &v, PHX_SORT_EXACT, 0, 0, 3);
  CHECK(memcmp(o1, o3, (size_t)g.ncells * sizeof *o1) == 0 && s1.abuffer_edges == s3.abuffer_edges,
        "EXACT: 3 threads differ from 1");
  CHECK(s1.abuffer_edges > 0, "shell twist 180 at 256x256: no A-buffer edge");
  phx_sort_desc d;
  memset(&d, 0, sizeof d);
  d.mode = PHX_SORT_EXACT;
  d.scratch_bytes = phx_sort_scratch_bytes(&g.block, &d);
  CHECK(d.scratch_bytes > 0, "EXACT scratch bytes");
  d.scratch = malloc(d.scratch_bytes);
  int64_t *o = malloc((size_t)g.ncells * sizeof *o);
  phx_sort_stats st;
  CHECK(phx_sort_block(o, (size_t)g.ncells, NULL, 0, &st, &g.block, &v, &d) == g.ncells &&
            memcmp(o, o1, (size_t)g.ncells * sizeof *o) == 0 &&
            st.abuffer_edges == s1.abuffer_edges,
        "EXACT: caller scratch differs");
  free(d.scratch);
  d.scratch = NULL;
  d.scratch_bytes = 0;
  /* 256 x 256 is the default. */
  d.abuffer_width = d.abuffer_height = 256;
  CHECK(phx_sort_block(o, (size_t)g.ncells, NULL, 0, &st, &g.block, &v, &d) == g.ncells &&
            memcmp(o, o1, (size_t)g.ncells * sizeof *o) == 0 &&
            st.abuffer_entries == s1.abuffer_entries,
        "EXACT: 256 x 256 is not the default");
  /* Bad sizes, in every mode. */
  const int bad[][2] = {{-1, 10}, {10, -1}, {8193, 10}, {10, 8193}, {8192, 4096}, {INT32_MIN, 0}};
  for (int k = 0; k < 6; ++k)
    for (int m = 0; m <= (int)PHX_SORT_EXACT; ++m) {
      d.mode = (phx_sort_mode)m;
      d.abuffer_width = bad[k][0];
      d.abuffer_height = bad[k][1];
      CHECK(phx_sort_block(o, (size_t)g.ncells, NULL, 0, &st, &g.block, &v, &d) == PHX_E_INVALID,
            "mode %d, A-buffer %d x %d accepted", m, bad[k][0], bad[k][1]);
      CHECK(m == PHX_SORT_NONE || phx_sort_scratch_bytes(&g.block, &d) == 0,
            "mode %d, A-buffer %d x %d: scratch bytes", m, bad[k][0], bad[k][1]);
    }
  /* The largest sizes accepted: 8192 x 2048 (2^24 pixels) and 1 x 1. */
  d.mode = PHX_SORT_EXACT;
  d.abuffer_width = 8192;
  d.abuffer_height = 2048;
  CHECK(phx_sort_block(o, (size_t)g.ncells, NULL, 0, &st, &g.block, &v, &d) == g.ncells,
        "8192 x 2048 refused");
  d.abuffer_width = d.abuffer_height = 1;
  CHECK(phx_sort_block(o, (size_t)g.ncells, NULL, 0, &st, &g.block, &v, &d) == g.ncells,
        "1 x 1 refused");
  d.abuffer_width = d.abuffer_height = 0;
  /* EXACT needs the view's framing. */
  phx_view bv = v;
  const double frames[3] = {0, -1, NAN};
  for (int k = 0; k < 3; ++k)
    for (int p = 0; p < 2; ++p) {
      bv = v;
      bv.parallel = p;
      if (p)
        bv.parallel_scale = frames[k];
      else
        bv.tan_half_angle = frames[k];
      d.mode = PHX_SORT_EXACT;
      CHECK(phx_sort_block(o, (size_t)g.ncells, NULL, 0, &st, &g.block, &bv, &d) == PHX_E_INVALID,
            "EXACT, %s view with scale %g accepted", p ? "parallel" : "perspective", frames[k]);
      d.mode = PHX_SORT_MPVO; /* MPVO does not frame */
      CHECK(phx_sort_block(o, (size_t)g.ncells, NULL, 0, &st, &g.block, &bv, &d) == g.ncells,
            "MPVO, %s view with scale %g refused", p ? "parallel" : "perspective", frames[k]);
    }
  d.mode = (phx_sort_mode)(PHX_SORT_EXACT + 1);
  CHECK(phx_sort_block(o, (size_t)g.ncells, NULL, 0, &st, &g.block, &v, &d) == PHX_E_INVALID,
        "mode EXACT + 1 accepted");
  /* Poisoned points: terminates, every cell once. */
  g.xyz[3 * 30] = NAN;
  g.xyz[3 * 31 + 1] = INFINITY;
  free(sort_ab(&st, &g.block, 1, &v, PHX_SORT_EXACT, 32, 32, 1));
  printf("  EXACT: 1 and 3 threads, caller scratch and 256x256 give the default's order (%lld "
         "A-buffer edges on the twisted shell); bad sizes and framing refused\n",
         (long long)s1.abuffer_edges);
  free(o);
  free(o1);
  free(o3);
  phx_gen_free(&g);
}

/* A grid cut into blocks: the faces on the cuts match, the exterior faces are the whole
 * grid's, so the A-buffer is the same (same entries, same edges in global numbering). */
static void abuffer_split(void) {
  phx_gen_grid g = gen("gen:shell?twist=270&ni=24&nj=4&nk=6");
  const int parts[3] = {3, 2, 1};
  split_grid s;
  split_make(&s, &g, parts, 0);
  const double at[3] = {0, 0.5, 0.5};
  int64_t edges = 0, entries = 0;
  for (int p = 0; p < 2; ++p)
    for (int dd = 0; dd < NDIRS; dd += 2) {
      const phx_view v = make_view(at, dirs[dd], 6.0, p, p ? 1.3 : 30.0);
      phx_sort_stats sw, sb;
      free(sort_ab(&sw, &g.block, 1, &v, PHX_SORT_EXACT, 40, 30, 1));
      free(sort_ab(&sb, s.blocks, s.nblocks, &v, PHX_SORT_EXACT, 40, 30, 2));
      CHECK(sb.matched_block_faces == s.interface_faces && sb.exterior_faces == sw.exterior_faces &&
                sb.abuffer_entries == sw.abuffer_entries && sb.abuffer_edges == sw.abuffer_edges,
            "split shell, view %d/%d: %lld matched, %lld exterior, A-buffer %lld entries, %lld "
            "edges; whole grid %lld exterior, %lld entries, %lld edges",
            p, dd, (long long)sb.matched_block_faces, (long long)sb.exterior_faces,
            (long long)sb.abuffer_entries, (long long)sb.abuffer_edges,
            (long long)sw.exterior_faces, (long long)sw.abuffer_entries,
            (long long)sw.abuffer_edges);
      edges += sb.abuffer_edges;
      entries += sb.abuffer_entries;
    }
  printf("  shell twist=270 in 3x2x1 blocks: the A-buffer of the unmatched faces is the whole "
         "grid's in 10 views (%lld edges, %lld entries in all)\n",
         (long long)edges, (long long)entries);
  split_free(&s);
  phx_gen_free(&g);
}

static void test_abuffer(void) {
  abuffer_shell("gen:shell?twist=180");
  abuffer_shell("gen:shell?twist=360&ni=32&nj=4&nk=8");
  const double gap_x[3] = {1.4, 0, 0}, gap_diag[3] = {0.3, 1.25, 0.9};
  abuffer_two_boxes(gap_x);
  abuffer_two_boxes(gap_diag);
  abuffer_convex();
  abuffer_split();
  abuffer_misc();
}

/* -------------------------------------------------------------------- speed */

/* phx_boundary_convex against the A-buffer: a grid it calls convex gets no A-buffer edge
 * from any camera outside it (the A-buffer is computed independently, from the exterior
 * faces' rasterisation), and known non-convex grids are called so. */
static void test_boundary(void) {
  const struct {
    const char *spec;
    int want; /* 1 convex, 0 not, -1 either (reported) */
  } cases[] = {
      {"gen:warpedbox?n=8&amp=0.25", 1}, {"gen:slabs?n=4&nz=3", 1},
      {"gen:random?n=6&sigma=0", 1},      {"gen:shell?twist=0", 0},
      {"gen:shell?twist=60", 0},          {"gen:random?n=6&sigma=0.1", -1},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    phx_gen_grid g;
    char err[200];
    if (phx_gen_parse(&g, err, sizeof err, cases[c].spec) != PHX_OK) {
      CHECK(0, "%s: %s", cases[c].spec, err);
      continue;
    }
    const int convex = phx_boundary_convex(&g.block);
    if (cases[c].want >= 0)
      CHECK(convex == cases[c].want, "%s: phx_boundary_convex %d, want %d", cases[c].spec,
            convex, cases[c].want);
    int64_t *order = malloc((size_t)g.ncells * sizeof *order);
    long edges = 0;
    for (int view = 0; view < 12; ++view) {
      const double az = 0.9 * view, el = 0.35 * ((view % 5) - 2);
      phx_camera_desc cd;
      memset(&cd, 0, sizeof cd);
      const double ctr[3] = {0.5, 0.5, 0.5};
      for (int a = 0; a < 3; ++a) cd.focal_point[a] = ctr[a];
      cd.position[0] = 0.5 + 4 * cos(el) * cos(az);
      cd.position[1] = 0.5 + 4 * sin(el);
      cd.position[2] = 0.5 + 4 * cos(el) * sin(az);
      cd.view_up[1] = 1;
      cd.parallel = view & 1;
      if (cd.parallel) cd.parallel_scale = 1.5;
      else cd.view_angle = 40;
      phx_view v;
      CHECK(phx_view_init(&v, &cd) == PHX_OK, "view");
      phx_sort_desc sd;
      memset(&sd, 0, sizeof sd);
      sd.mode = PHX_SORT_EXACT;
      sd.abuffer_width = sd.abuffer_height = 128;
      phx_sort_stats st;
      CHECK(phx_sort_block(order, (size_t)g.ncells, NULL, 0, &st, &g.block, &v, &sd) ==
                (int)g.ncells,
            "%s: exact sort", cases[c].spec);
      edges += (long)st.abuffer_edges;
    }
    printf("  %-28s boundary convex %d, A-buffer edges over 12 outside views %ld\n",
           cases[c].spec, convex, edges);
    if (convex) CHECK(edges == 0, "%s: called convex, but the A-buffer found %ld edges",
                      cases[c].spec, edges);
    free(order);
    phx_gen_free(&g);
  }
  CHECK(phx_boundary_convex(NULL) == 0, "NULL block");
}

static void test_speed(void) {
  const char *spec = quick ? "gen:warpedbox?n=32&amp=0.25" : "gen:warpedbox?n=64&amp=0.25";
  phx_gen_grid g = gen(spec);
  const double oblique[3] = {0.3, -0.8, 0.6}, axis[3] = {0, 0, -1};
  struct {
    const double *dir;
    const char *name;
    phx_sort_mode mode;
    int threads;
  } runs[] = {{oblique, "oblique, MPVO, 1 thread", PHX_SORT_MPVO, 1},
              {oblique, "oblique, MPVO, 2 threads", PHX_SORT_MPVO, 2},
              {axis, "along z, MPVO, 1 thread", PHX_SORT_MPVO, 1},
              {oblique, "oblique, centroid, 1 thread", PHX_SORT_CENTROID, 1}};
  for (int r = 0; r < 4; ++r)
    for (int p = 0; p < 2; ++p) {
      const phx_view v = make_view(centre, runs[r].dir, 3.0, p, p ? 0.9 : 30.0);
      phx_sort_stats st;
      double best = HUGE_VAL;
      for (int rep = 0; rep < 3; ++rep) {
        int64_t *o = sort_block(&st, NULL, &g.block, &v, runs[r].mode, runs[r].threads);
        free(o);
        if (st.seconds < best) best = st.seconds;
      }
      printf("  %s %-28s %-11s %8.3f ms, %6.1f M cells/s; %lld edges, %lld layers, %lld "
             "exact faces, %lld cycles\n",
             spec, runs[r].name, p ? "parallel" : "perspective", 1e3 * best,
             1e-6 * (double)g.ncells / best, (long long)st.edges, (long long)st.layers,
             (long long)st.exact_faces, (long long)st.cycles_broken);
    }
  /* The same grid in 8 blocks (MPVO, 1 thread): the cost of matching the boundary faces. */
  const int parts[3] = {2, 2, 2};
  split_grid s;
  split_make(&s, &g, parts, 0);
  for (int p = 0; p < 2; ++p) {
    const phx_view v = make_view(centre, oblique, 3.0, p, p ? 0.9 : 30.0);
    phx_sort_stats st;
    double best = HUGE_VAL;
    for (int rep = 0; rep < 3; ++rep) {
      free(sort_split(&st, NULL, &s, &v, PHX_SORT_MPVO, 1));
      if (st.seconds < best) best = st.seconds;
    }
    printf("  %s in 2x2x2 blocks, oblique, MPVO, 1 thread %-11s %8.3f ms, %6.1f M cells/s; "
           "%lld matched block faces, %lld edges, %lld layers\n",
           spec, p ? "parallel" : "perspective", 1e3 * best, 1e-6 * (double)g.ncells / best,
           (long long)st.matched_block_faces, (long long)st.edges, (long long)st.layers);
  }
  split_free(&s);
  phx_gen_free(&g);
}

/* ------------------------------------------------------------------ degenerate */

/* Rays out of order of the cells of one split grid's scene, for an order of it. */
static ray_result split_rays(const split_grid *s, const int64_t *order, const phx_view *v, int W) {
  phx_raycast_scene *sc = NULL;
  char err[200];
  CHECK(phx_raycast_scene_create(&sc, err, sizeof err, s->rb, s->nblocks, 1) == PHX_OK,
        "scene: %s", err);
  int64_t *pos = positions(order, s->ncells);
  ray_result r;
  memset(&r, 0, sizeof r);
  ray_check_blocks(&r, sc, s, pos, v, W, W);
  free(pos);
  phx_raycast_scene_destroy(sc);
  return r;
}

/*
 * Two blocks whose interface nearly matches: block 1's interface points moved by one ulp
 * (then by 1e-12 of the diagonal). No face matches bitwise, every interface face is a near
 * pair (counted, still exterior), and EXACT, ordering them through the A-buffer, leaves no
 * more rays out of order than with the bitwise-matched interface.
 */
static void near_faces(void) {
  phx_gen_grid g = gen("gen:warpedbox?n=6&amp=0.25");
  const int parts[3] = {2, 1, 1};
  const int W = quick ? 16 : 32;
  const double vdirs[][3] = {{1, 0.2, 0.1}, {-1, 0.3, -0.2}, {0.3, -0.8, 0.6}, {-0.9, -0.2, 0.35}};
  int64_t bad[3][2]; /* bitwise, ulp, 1e-12; MPVO, EXACT */
  memset(bad, 0, sizeof bad);
  for (int c = 0; c < 3; ++c) {
    split_grid s;
    split_make(&s, &g, parts, 0);
    const int64_t d0 = s.blocks[1].dims[0], d1 = s.blocks[1].dims[1], d2 = s.blocks[1].dims[2];
    for (int64_t k = 0; k < d2; ++k)
      for (int64_t j = 0; j < d1; ++j) {
        double *x = s.xyz[1] + 3 * (d0 * (j + d1 * k)); /* i = 0: the interface */
        for (int a = 0; a < 3; ++a) {
          if (c == 1) x[a] = nextafter(x[a], 2.0);
          if (c == 2) x[a] += (a == 1 ? -1.7e-12 : 1.7e-12);
        }
      }
    for (int p = 0; p < 2; ++p)
      for (int l = 0; l < 4; ++l) {
        const phx_view v = make_view(centre, vdirs[l], 3.0, p, p ? 0.9 : 40.0);
        for (int m = 0; m < 2; ++m) {
          phx_sort_stats st;
          int64_t *order;
          if (m) {
            order = sort_ab(&st, s.blocks, s.nblocks, &v, PHX_SORT_EXACT, W, W, 1);
          } else {
            order = sort_split(&st, NULL, &s, &v, PHX_SORT_MPVO, 1);
          }
          CHECK(st.matched_block_faces == (c ? 0 : 36) && st.near_block_faces == (c ? 36 : 0),
                "case %d: %lld matched, %lld near", c, (long long)st.matched_block_faces,
                (long long)st.near_block_faces);
          CHECK(st.exterior_faces == 2 * 144 - 2 * st.matched_block_faces, "exterior %lld",
                (long long)st.exterior_faces);
          const ray_result r = split_rays(&s, order, &v, W);
          bad[c][m] += r.rays_bad;
          free(order);
        }
      }
    split_free(&s);
  }
  printf("  warpedbox n=6 in 2 blocks, 8 views x %d^2 rays: rays out of order MPVO / EXACT: "
         "bitwise interface %lld / %lld, one ulp off %lld / %lld, 1e-12 off %lld / %lld "
         "(36 near faces each)\n",
         W, (long long)bad[0][0], (long long)bad[0][1], (long long)bad[1][0],
         (long long)bad[1][1], (long long)bad[2][0], (long long)bad[2][1]);
  CHECK(bad[1][1] <= bad[0][1] && bad[2][1] <= bad[0][1], "EXACT on near faces: %lld, %lld > %lld",
        (long long)bad[1][1], (long long)bad[2][1], (long long)bad[0][1]);
  phx_gen_free(&g);
}

/*
 * A warped box with its k-plane kd repeated `extra` times: one (or more) layer of flat
 * (zero-volume) cells. The order of the other cells, mapped back to the grid without the
 * flat layer, is checked against that grid's rays: no more rays out of order than the
 * grid's own order.
 */
static void flat_layer(int extra, phx_sort_mode mode, int64_t *bad_flat, int64_t *bad_orig,
                       int64_t *propagated, int64_t *skipped) {
  phx_gen_grid g = gen("gen:warpedbox?n=6&amp=0.25");
  phx_raycast_scene *sc = scene_of(&g);
  const int64_t d0 = g.block.dims[0], d1 = g.block.dims[1], d2 = g.block.dims[2];
  const int64_t kd = 3, e2 = d2 + extra;
  double *xyz = malloc((size_t)(d0 * d1 * e2) * 3 * sizeof *xyz);
  for (int64_t k = 0; k < e2; ++k) {
    const int64_t ks = k <= kd ? k : k - extra < kd ? kd : k - extra;
    memcpy(xyz + 3 * d0 * d1 * k, g.xyz + 3 * d0 * d1 * ks, (size_t)(3 * d0 * d1) * sizeof *xyz);
  }
  phx_block fb = g.block;
  fb.xyz = xyz;
  fb.dims[2] = e2;
  const int64_t nf = cells_of(&fb), n0 = d0 - 1, n1 = d1 - 1;
  const int W = quick ? 16 : 32;
  for (int p = 0; p < 2; ++p)
    for (int l = 0; l < NDIRS; ++l) {
      const phx_view v = make_view(centre, dirs[l], 3.0, p, p ? 0.9 : 40.0);
      phx_sort_stats st;
      int64_t *of = mode == PHX_SORT_EXACT ? sort_ab(&st, &fb, 1, &v, mode, W, W, 1)
                                           : sort_block(&st, NULL, &fb, &v, mode, 1);
      *propagated += st.propagated_faces;
      *skipped += st.skipped_faces;
      int64_t *pos = malloc((size_t)g.ncells * sizeof *pos);
      for (int64_t t = 0; t < nf; ++t) {
        const int64_t c = of[t], k = c / (n0 * n1);
        if (k >= kd && k < kd + extra) continue; /* a flat cell */
        pos[c - (k > kd ? extra * n0 * n1 : 0)] = t;
      }
      ray_result rf, ro;
      memset(&rf, 0, sizeof rf);
      memset(&ro, 0, sizeof ro);
      ray_check(&rf, sc, &g.block, pos, &v, W, W);
      phx_sort_stats so;
      int64_t *oo = mode == PHX_SORT_EXACT ? sort_ab(&so, &g.block, 1, &v, mode, W, W, 1)
                                           : sort_block(&so, NULL, &g.block, &v, mode, 1);
      int64_t *po = positions(oo, g.ncells);
      ray_check(&ro, sc, &g.block, po, &v, W, W);
      *bad_flat += rf.rays_bad;
      *bad_orig += ro.rays_bad;
      free(po);
      free(oo);
      free(pos);
      free(of);
    }
  free(xyz);
  phx_raycast_scene_destroy(sc);
  phx_gen_free(&g);
}

static void test_degenerate(void) {
  near_faces();
  for (int extra = 1; extra <= 2; ++extra)
    for (int m = 0; m < 2; ++m) {
      const phx_sort_mode mode = m ? PHX_SORT_EXACT : PHX_SORT_MPVO;
      int64_t bf = 0, bo = 0, pr = 0, sk = 0;
      flat_layer(extra, mode, &bf, &bo, &pr, &sk);
      printf("  warpedbox n=6, %d flat layer(s), %s, 20 views: rays out of order %lld (the "
             "grid without them: %lld); faces propagated %lld, skipped %lld\n",
             extra, m ? "EXACT" : "MPVO", (long long)bf, (long long)bo, (long long)pr,
             (long long)sk);
      CHECK(bf <= bo, "%d flat layer(s), mode %d: %lld rays out of order > %lld", extra, m,
            (long long)bf, (long long)bo);
      /* One flat layer: its faces coincide with their neighbours', each face has a
       * non-degenerate cell and needs nothing; two: the faces between them do. */
      CHECK(extra == 1 ? pr == 0 : pr == 20 * 36, "%d flat layer(s): %lld propagated", extra,
            (long long)pr);
    }
}

int main(int argc, char **argv) {
  const char *only = NULL;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--quick") == 0)
      quick = 1;
    else
      only = argv[i];
  }
  const check_section sections[] = {
      {"convex", test_convex},   {"curved", test_curved},     {"centroid", test_centroid},
      {"tangled", test_tangled}, {"layers", test_layers},     {"exact", test_exact},
      {"threads", test_threads}, {"badinput", test_badinput}, {"multiblock", test_multiblock},
      {"abuffer", test_abuffer}, {"boundary", test_boundary}, {"speed", test_speed},
      {"degenerate", test_degenerate}};
  return check_run(sections, (int)(sizeof sections / sizeof sections[0]), only);
}
