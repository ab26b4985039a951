/*
 * test_sort.c - the visibility order (sort.c) against an independent reference: the CPU
 * reference ray caster, whose rays list the cells they cross sorted by distance (with the
 * same min-id triangle faces), and an independent long-double reading of every face.
 * One plain executable; checks stay on in every build type. Usage:
 *   test_sort [section] [--quick]
 * with section one of convex, curved, centroid, tangled, layers, exact, threads, badinput,
 * speed (default: all). --quick uses fewer rays and a smaller speed grid (sanitizers).
 * Prints the numbers a README quotes: cells, edges, layers, cycles, violations, cells/s.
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

static void ray_check(ray_result *out, const phx_raycast_scene *sc, const phx_block *b,
                      const int64_t *pos, const phx_view *v, int W, int H) {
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
        if (prev >= 0 && seg[s].cell != seg[prev].cell) {
          ++out->pairs;
          if (pos[seg[s].cell] > pos[seg[prev].cell]) {
            bad = 1;
            ++out->bad;
            int64_t lower;
            int axis;
            if (seg[s].t0 != seg[prev].t1) {
              ++out->bad_gap;
            } else if (shared_face(&lower, &axis, b, seg[s].cell, seg[prev].cell)) {
              face_ref r;
              face_reference(&r, b, v, lower, axis);
              const int64_t higher = seg[s].cell == lower ? seg[prev].cell : seg[s].cell;
              if (ref_folded(&r))
                ++out->bad_folded;
              else if (ref_against(&r, pos, lower, higher))
                ++out->bad_given_up;
              else
                ++out->bad_other;
            } else {
              ++out->bad_other;
            }
          }
        }
        prev = s;
      }
      if (prev >= 0) ++out->rays_hit;
      out->rays_bad += bad;
    }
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
  const int64_t bad_dims[][3] = {
      {1, 4, 4}, {4, 0, 4}, {4, 4, -3}, {4, 4, (int64_t)1 << 40}, {1 << 20, 1 << 20, 1 << 20}};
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

/* -------------------------------------------------------------------- speed */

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
  phx_gen_free(&g);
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
      {"threads", test_threads}, {"badinput", test_badinput}, {"speed", test_speed}};
  return check_run(sections, (int)(sizeof sections / sizeof sections[0]), only);
}
