/*
 * test_core.c - property tests of the C core: predicates, classification, fans, tets.
 * One plain executable; checks stay on in every build type. Usage:
 *   test_core [section] [--cells N]
 * with section one of predicates, random, cases, extremes, views, tets, badinput, batch
 * or auto (default: all). --cells sets the random cells per mode (default 1000000);
 * --data the directory of the real grids (shared/data), for auto's real cells.
 */
#include "check.h"
#include "phx_internal.h" /* phx_filter_select, to test every sign-filter variant */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>


static const double unit_cube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                       {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

/* A parallel or perspective view looking along dir at the point at. */
static phx_view view_along(const double dir[3], const double at[3], int parallel, double dist) {
  phx_camera_desc d;
  memset(&d, 0, sizeof d);
  const double n = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  for (int i = 0; i < 3; ++i) {
    d.focal_point[i] = at[i];
    d.position[i] = at[i] - dist * dir[i] / n;
  }
  /* An up vector well away from the view direction. */
  const double ay = fabs(dir[1] / n);
  d.view_up[ay > 0.9 ? 2 : 1] = 1;
  d.parallel = parallel;
  phx_view v;
  const int s = phx_view_init(&v, &d);
  CHECK(s == PHX_OK, "view init");
  return v;
}

/* Returns the number of points at or behind the eye (perspective only). */
static size_t project(double p[8][3], const double xyz[8][3], const phx_view *v) {
  return phx_view_project(&p[0][0], v, &xyz[0][0], 8, 3);
}

/* ------------------------------------------------------------ predicates */

__extension__ typedef __int128 i128;

/* Exact orientation of integer points (coordinates below 2^40) in 128-bit integers. */
static int orient_i128(const int64_t a[2], const int64_t b[2], const int64_t c[2]) {
  const i128 det = (i128)(b[0] - a[0]) * (c[1] - a[1]) - (i128)(b[1] - a[1]) * (c[0] - a[0]);
  return det > 0 ? 1 : det < 0 ? -1 : 0;
}

static void test_predicates(void) {
  phx_rng rng;
  phx_rng_seed(&rng, 11);
  /* Near-collinear points on a 2^-40 lattice around (0.5, 0.5), scaled by powers of two
   * from 2^-100 to 2^100: the filter cannot decide these, the exact stage must. */
  int mismatches = 0, zeros = 0, value_bad = 0;
  for (int t = 0; t < 200000; ++t) {
    int64_t k[3][2];
    const int64_t base = (int64_t)1 << 39;
    const int64_t dx = (int64_t)(phx_rng_next(&rng) % 2000) - 1000;
    const int64_t dy = (int64_t)(phx_rng_next(&rng) % 2000) - 1000;
    for (int i = 0; i < 3; ++i) {
      const int64_t s = (int64_t)(phx_rng_next(&rng) % 7) - 3;
      const int64_t jitter = (int64_t)(phx_rng_next(&rng) % 3) - 1;
      k[i][0] = base + s * dx + (t & 1 ? jitter : 0);
      k[i][1] = base + s * dy;
    }
    const int scale_exp = (int)(phx_rng_next(&rng) % 201) - 100;
    double a[2], b[2], c[2];
    for (int i = 0; i < 2; ++i) {
      a[i] = ldexp((double)k[0][i], scale_exp - 40);
      b[i] = ldexp((double)k[1][i], scale_exp - 40);
      c[i] = ldexp((double)k[2][i], scale_exp - 40);
    }
    const int want = orient_i128(k[0], k[1], k[2]);
    const int got = phx_orient2d(a, b, c);
    mismatches += want != got;
    zeros += want == 0;
    /* Antisymmetry and cyclic symmetry. */
    mismatches += phx_orient2d(b, a, c) != -got;
    mismatches += phx_orient2d(b, c, a) != got;
    /* The value has the exact sign and a small relative error. */
    const i128 det = (i128)(k[1][0] - k[0][0]) * (k[2][1] - k[0][1]) -
                     (i128)(k[1][1] - k[0][1]) * (k[2][0] - k[0][0]);
    const double exact = ldexp((double)det, 2 * (scale_exp - 40));
    const double val = phx_orient2d_value(a, b, c);
    if ((val > 0) != (want > 0) || (val < 0) != (want < 0)) ++value_bad;
    if (exact != 0 && fabs(val - exact) > 0x1p-40 * fabs(exact)) ++value_bad;
  }
  CHECK(mismatches == 0, "%d orientation mismatches against 128-bit integers", mismatches);
  CHECK(value_bad == 0, "%d orient2d_value errors", value_bad);
  CHECK(zeros > 1000, "the adversarial set has exact collinear triples (%d)", zeros);

  /* SoS: never zero for points that are not collinear in 3D, antisymmetric, and equal to
   * the plain orientation whenever that is nonzero. */
  int sos_bad = 0;
  for (int t = 0; t < 100000; ++t) {
    double p[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) p[i][j] = (double)(phx_rng_next(&rng) % 3);
    const int s = phx_orient2d_sos(p[0], p[1], p[2]);
    const int plain = phx_orient2d(p[0], p[1], p[2]);
    if (plain && s != plain) ++sos_bad;
    if (s != -phx_orient2d_sos(p[1], p[0], p[2])) ++sos_bad;
    if (s != phx_orient2d_sos(p[1], p[2], p[0])) ++sos_bad;
    const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double v[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double cx = u[1] * v[2] - u[2] * v[1], cy = u[2] * v[0] - u[0] * v[2],
                 cz = u[0] * v[1] - u[1] * v[0];
    const int collinear3d = cx == 0 && cy == 0 && cz == 0;
    if ((s == 0) != collinear3d) ++sos_bad;
  }
  CHECK(sos_bad == 0, "%d symbolic-perturbation errors", sos_bad);
}

/* ------------------------------------------------------- random cells */

static long cells_per_mode = 1000000;

static void test_random(void) {
  static const char *names[3] = {"cube", "planar", "perturbed"};
  for (int mode = 0; mode < 3; ++mode) {
    for (int parallel = 1; parallel >= 0; --parallel) {
      /* The paper's experiment is parallel only; planar and perturbed cells are also seen in
       * perspective, from close by so that the view rays fan out. */
      if (!parallel && mode == PHX_RANDOM_CUBE) continue;
      phx_rng rng;
      phx_rng_seed(&rng, 1000 + (uint64_t)mode * 2 + (uint64_t)parallel);
      const double dir[3] = {0, 0, -1}, at[3] = {0.5, 0.5, 0.5};
      const phx_view view = view_along(dir, at, parallel, 3.0);
      long count[PHX_CASE_COUNT_] = {0}, bad_tile = 0, bad_cross = 0, bad_finite = 0,
           undrawn = 0, behind = 0, no_ends = 0;
      double thick = 0, l1 = 0, vol = 0, area = 0, ends = 0;
      const long n = parallel ? cells_per_mode : cells_per_mode / 4;
      for (long i = 0; i < n; ++i) {
        double xyz[8][3], p[8][3];
        phx_random_hex(xyz, &rng, (phx_random_mode)mode);
        if (project(p, (const double(*)[3])xyz, &view)) {
          ++behind; /* the batch path counts these as degenerate; not a classification */
          continue;
        }
        int64_t ids[8];
        for (int v = 0; v < 8; ++v) ids[v] = (int64_t)(phx_rng_next(&rng) % 1000000);
        check_result r;
        check_cell(&r, (const double(*)[3])p, ids, &view, mode == PHX_RANDOM_PLANAR, 2, &rng);
        count[r.kase]++;
        if (!phx_case_is_fans(r.kase)) continue;
        undrawn += !r.drawn;
        bad_tile += !r.tiling_ok;
        bad_cross += !r.crossings_match;
        bad_finite += !r.finite;
        thick = fmax(thick, r.thick_err);
        l1 = fmax(l1, r.thick_l1);
        vol = fmax(vol, r.volume_rel_err);
        area = fmax(area, r.area_rel_err);
        if (r.drawn) {
          no_ends += r.ends_err < 0;
          ends = fmax(ends, r.ends_err);
        }
      }
      printf("random %-9s %-11s %ld cells:", names[mode], parallel ? "parallel" : "perspective", n);
      for (int k = 0; k < PHX_CASE_COUNT_; ++k) printf(" %s=%ld", phx_case_name((phx_case)k), count[k]);
      printf(" (behind the eye %ld)", behind);
      printf("\n  max area err %.2e, thickness err %.2e (mean %.2e), volume err %.2e, fan "
             "vertex ends err %.2e\n", area, thick, l1, vol, ends);
      /* The ends' weights are floats: errors of a few float ulps of the cell's scales. */
      CHECK(no_ends == 0 && ends <= 1e-5, "%s: fan vertex ends off their rays by %.3e (%ld "
            "without ends)", names[mode], ends, no_ends);
      CHECK(count[PHX_CASE_UNCLASSIFIED] == 0, "%s: %ld unclassified", names[mode],
            count[PHX_CASE_UNCLASSIFIED]);
      CHECK(undrawn == 0, "%s: %ld accepted cells could not be placed", names[mode], undrawn);
      CHECK(bad_tile == 0, "%s: %ld cells do not tile their silhouette", names[mode], bad_tile);
      CHECK(bad_cross == 0, "%s: %ld cells whose new vertices are not the edge crossings",
            names[mode], bad_cross);
      CHECK(bad_finite == 0, "%s: %ld cells with non-finite or inverted depths", names[mode],
            bad_finite);
      if (mode == PHX_RANDOM_PLANAR) {
        CHECK(thick <= 1e-9, "planar: thickness error %.3e > 1e-9 of the cell size", thick);
        if (parallel) CHECK(vol <= 1e-12, "planar: volume identity error %.3e", vol);
        CHECK(count[PHX_CASE_NONCONVEX] == 0 && count[PHX_CASE_DEGENERATE] == 0,
              "planar convex cells are never rejected");
      }
      for (int k = PHX_CASE_STANDARD; k <= PHX_CASE_COUNT0; ++k)
        CHECK(n < 100000 || count[k] > 0 || mode == PHX_RANDOM_CUBE,
              "%s: case %s never reached", names[mode], phx_case_name((phx_case)k));
    }
  }
}

/* -------------------------------------------------------- named cases */

typedef struct named_cell {
  const char *why;
  phx_case want;
  double xyz[8][3];
} named_cell;

/* Each is seen in parallel projection looking down -z (x, y in the image). */
static const named_cell named[] = {
    {"standard: a cube seen from a generic corner direction; 7 and 1 both interior, the"
     " common case of real grids",
     PHX_CASE_STANDARD,
     {{0.5, 0.2, -0.4}, {1.1, 0.5, 0.3}, {0.9, 1.3, 0.6}, {-0.1, 1.2, 0.1},
      {0.5, -0.2, 0.5}, {1, 0.1, 0.7}, {0.5, 0.6, 1.1}, {-0.3, 0.5, 0.9}}},
    {"alt A: 7-4 crosses both 12 and 15, so vertex 1's ray face is 3047, not the"
     " opposite face the paper names",
     PHX_CASE_A,
     {{0.5, 0, 1.1}, {1.1, -0.4, 0.2}, {0.1, 0, -0.3}, {0, 0.2, 0.4},
      {0.9, 1.2, 1}, {1, 0.8, 0.3}, {0.8, 0.8, -0.3}, {-0.2, 1.3, 0.6}}},
    {"alt B: the mirror of A: 7-6 crosses 01 and 15, vertex 1's ray face is 2376",
     PHX_CASE_B,
     {{0.8, 1.3, 1}, {1.4, 0.8, 0.3}, {1, 0, 0.6}, {0.5, 0.2, 1.3},
      {-0.1, 0.9, 0}, {0.6, 0.7, -0.4}, {0.5, 0.1, 0.3}, {-0.4, 0.4, 0.5}}},
    {"alt C: both 7-4 and 7-6 cross 12 and the third crossing is 12x04; vertex 4 becomes"
     " interior",
     PHX_CASE_C,
     {{0.4, 0.8, 1.3}, {0.6, 0.1, 1.2}, {-0.2, 0, 0.7}, {-0.1, 1.1, 0.3},
      {1.4, 0.7, 0.6}, {1.2, 0, 0.5}, {0.3, -0.1, -0.3}, {0.9, 1, -0.5}}},
    {"alt D: both cross 01 and the third crossing is 01x26 (the paper prints 26x15, which"
     " cannot occur)",
     PHX_CASE_D,
     {{-0.1, 0.2, -0.2}, {-0.2, 1, 0.4}, {0.1, 0.5, 1.4}, {0.5, -0.4, 0.4},
      {1.1, 0.7, -0.2}, {0.7, 1.5, 0.5}, {0.7, 0.5, 1.3}, {1.3, 0.2, 0.9}}},
    {"count 2: a top face slid half off its base; 6 and 7 project inside 0123 and the fan"
     " must pair with a strip",
     PHX_CASE_COUNT2,
     {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
      {0.2, -0.5, 1}, {0.8, -0.5, 1}, {0.8, 0.5, 1}, {0.2, 0.5, 1}}},
    {"count 4: a frustum seen from above; the whole top face is inside the base, no"
     " crossings at all",
     PHX_CASE_COUNT4,
     {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
      {0.3, 0.3, 1}, {0.7, 0.3, 1}, {0.7, 0.7, 1}, {0.3, 0.7, 1}}},
    {"count 0: a roof whose gable ends lean out; front faces 0154, 4567, 2376 form a strip"
     " and the outline is an octagon (the paper's printed strip overlaps itself here)",
     PHX_CASE_COUNT0,
     {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
      {-0.2, 0.4, 1}, {1.2, 0.4, 1}, {1.2, 0.6, 1}, {-0.2, 0.6, 1}}},
    {"nonconvex: the top face twisted by 45 degrees makes side faces bow-ties",
     PHX_CASE_NONCONVEX,
     {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0},
      {0.7071, 0.7071, 1}, {-0.7071, 0.7071, 1}, {-0.7071, -0.7071, 1}, {0.7071, -0.7071, 1}}},
    {"degenerate: a wedge, two corners coincide (as in the blunt fin's collapsed line)",
     PHX_CASE_DEGENERATE,
     {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
      {0, 0, 0}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}},
};

static void test_cases(void) {
  const double dir[3] = {0, 0, -1}, at[3] = {0.5, 0.5, 0.5};
  const phx_view view = view_along(dir, at, 1, 10);
  phx_rng rng;
  phx_rng_seed(&rng, 5);
  for (size_t i = 0; i < sizeof named / sizeof named[0]; ++i) {
    double p[8][3];
    project(p, named[i].xyz, &view);
    check_result r;
    check_cell(&r, (const double(*)[3])p, NULL, &view, 0, 20000, &rng);
    CHECK(r.kase == named[i].want, "%s: got %s", named[i].why, phx_case_name(r.kase));
    if (phx_case_is_fans(named[i].want)) {
      CHECK(r.drawn && r.tiling_ok && r.finite && r.crossings_match,
            "%s: drawn %d tiling %d finite %d crossings %d", named[i].why, r.drawn,
            r.tiling_ok, r.finite, r.crossings_match);
    }
  }
  /* The planar named cells also get exact thickness. */
  for (int i = 5; i <= 7; ++i) {
    double p[8][3];
    project(p, named[i].xyz, &view);
    check_result r;
    check_cell(&r, (const double(*)[3])p, NULL, &view, 1, 20000, &rng);
    CHECK(r.thick_err < 1e-12 && r.volume_rel_err < 1e-12, "%s: thickness %.3e volume %.3e",
          named[i].why, r.thick_err, r.volume_rel_err);
  }
  /* For every case: the header's bounds hold, and the packed fp32 triangles (what a GPU
   * gets) are the fans to float precision: the same orientation and integrated thickness
   * (and, for the planar cells 5-7, the cell's volume). */
  for (size_t i = 0; i < 8; ++i) {
    double p[8][3];
    project(p, named[i].xyz, &view);
    phx_hex_class c;
    phx_classify_hex(&c, (const double(*)[3])p);
    phx_fans f;
    const int tris = phx_emit_fans(&f, &c, (const double(*)[3])p, NULL, &view);
    CHECK(tris > 0 && tris <= PHX_MAX_FAN_TRIANGLES && f.nvert <= PHX_MAX_FAN_VERTS &&
              f.start[f.nlist] <= PHX_MAX_FAN_INDICES,
          "bounds for %s", phx_case_name(c.kase));
    uint8_t tri[PHX_MAX_FAN_TRIANGLES][3];
    const int ntri = phx_fans_triangles(tri, &f);
    CHECK(ntri <= tris, "triangle expansion");
    float packed[PHX_MAX_PACKED_FLOATS];
    const int n = phx_fans_pack(packed, &f);
    CHECK(n > 0 && n == ntri, "%s: packed triangle count", named[i].why);
    double packed_integral = 0;
    for (int k = 0; k < n; ++k) {
      const float *a = packed + 12 * k, *b = a + 4, *q = a + 8;
      const double ar = 0.5 * (((double)b[0] - a[0]) * ((double)q[1] - a[1]) -
                               ((double)b[1] - a[1]) * ((double)q[0] - a[0]));
      CHECK(ar >= 0, "%s: packed triangle %d is clockwise", named[i].why, k);
      packed_integral +=
          ar * (((double)a[3] - a[2]) + ((double)b[3] - b[2]) + ((double)q[3] - q[2])) / 3;
    }
    const double exact_integral = check_fans_integral(&f);
    CHECK(fabs(packed_integral - exact_integral) <= 1e-5 * exact_integral,
          "%s: packed %.9g vs double %.9g", named[i].why, packed_integral, exact_integral);
    if (i >= 5)
      CHECK(fabs(exact_integral - check_volume((const double(*)[3])p)) <= 1e-12,
            "%s: fans integrate to %.15g, volume %.15g", named[i].why, exact_integral,
            check_volume((const double(*)[3])p));
  }
}

/* ------------------------------------------------------------- extremes */

/* Classify + check with a given scale; the output must be valid fans or a counted
 * fallback, never NaN, never an overlap. */
static void check_valid(const double xyz[8][3], const phx_view *view, int planar,
                        const char *what, phx_rng *rng) {
  double p[8][3];
  project(p, xyz, view);
  check_result r;
  check_cell(&r, (const double(*)[3])p, NULL, view, planar, 200, rng);
  if (!phx_case_is_fans(r.kase) || !r.drawn) {
    /* Counted fallback: the tets must exist unless the cell is non-finite. */
    uint8_t tets[PHX_MAX_TETS][4];
    const int nt = phx_split_tets(tets, xyz, NULL);
    CHECK(nt >= 1 || r.kase == PHX_CASE_DEGENERATE, "%s: fallback without tets", what);
    return;
  }
  CHECK(r.tiling_ok && r.finite, "%s (%s): tiling %d finite %d area %.3e", what,
        phx_case_name(r.kase), r.tiling_ok, r.finite, r.area_rel_err);
  if (planar)
    CHECK(r.thick_err < 1e-9 && r.volume_rel_err < 1e-9, "%s: thickness %.3e volume %.3e",
          what, r.thick_err, r.volume_rel_err);
}

static void test_extremes(void) {
  phx_rng rng;
  phx_rng_seed(&rng, 21);
  static const double scales[] = {1e-30, 1e-15, 1, 1e15, 1e30};
  for (int s = 0; s < 5; ++s) {
    for (int t = 0; t < 2000; ++t) {
      double xyz[8][3];
      const int mode = t & 1 ? PHX_RANDOM_PLANAR : PHX_RANDOM_PERTURBED;
      phx_random_hex(xyz, &rng, (phx_random_mode)mode);
      for (int v = 0; v < 8; ++v)
        for (int k = 0; k < 3; ++k) xyz[v][k] *= scales[s];
      const double dir[3] = {0.3, -0.2, -1}, at[3] = {0, 0, 0};
      const phx_view view = view_along(dir, at, 1, 10 * scales[s]);
      char what[64];
      snprintf(what, sizeof what, "scale %g", scales[s]);
      check_valid((const double(*)[3])xyz, &view, mode == PHX_RANDOM_PLANAR, what, &rng);
    }
  }
  /* Cells 1e-7 thin along each axis, in generic and axis views. */
  for (int axis = 0; axis < 3; ++axis) {
    for (int t = 0; t < 2000; ++t) {
      double xyz[8][3];
      phx_random_hex(xyz, &rng, PHX_RANDOM_PLANAR);
      for (int v = 0; v < 8; ++v) xyz[v][axis] *= 1e-7;
      double dir[3] = {0.2, 0.1, -1};
      if (t & 1) dir[0] = dir[1] = 0;
      const double at[3] = {0, 0, 0};
      const phx_view view = view_along(dir, at, 1, 10);
      check_valid((const double(*)[3])xyz, &view, 1, "1e-7 thin", &rng);
    }
  }
  const double down[3] = {0, 0, -1}, at[3] = {0.5, 0.5, 0.5};
  const phx_view view = view_along(down, at, 1, 10);
  /* A vertex exactly on another edge's projection: vertex 6 over edge 1-2. */
  {
    double xyz[8][3];
    memcpy(xyz, unit_cube, sizeof xyz);
    xyz[6][0] = 1;
    xyz[6][1] = 0.5;
    check_valid((const double(*)[3])xyz, &view, 0, "vertex on an edge's projection", &rng);
  }
  /* Edges seen exactly end-on: a box viewed along its edges (all four i+4 edges). */
  {
    double xyz[8][3];
    memcpy(xyz, unit_cube, sizeof xyz);
    check_valid((const double(*)[3])xyz, &view, 1, "edges end-on", &rng);
  }
  /* View directions along a face: the face 0154 (y = 0) contains the view direction. */
  for (int t = 0; t < 200; ++t) {
    const double a = 6.283185307179586 * t / 200;
    const double dir[3] = {cos(a), 0, sin(a)};
    const phx_view v2 = view_along(dir, at, 1, 10);
    check_valid(unit_cube, &v2, 1, "view along a face", &rng);
  }
  /* A whole random planar cell seen along one of its own faces. */
  for (int t = 0; t < 2000; ++t) {
    double xyz[8][3];
    phx_random_hex(xyz, &rng, PHX_RANDOM_PLANAR);
    const int f = t % 6;
    static const int fv[6][3] = {{0, 1, 2}, {4, 5, 6}, {0, 1, 5}, {1, 2, 6}, {2, 3, 7}, {3, 0, 4}};
    const double *A = xyz[fv[f][0]], *B = xyz[fv[f][1]];
    const double dir[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]}; /* along a face edge */
    const phx_view v2 = view_along(dir, A, 1, 10);
    check_valid((const double(*)[3])xyz, &v2, 1, "planar cell along its own edge", &rng);
  }
}

/* ----------------------------------------------------- degenerate views */

/* Thickness error bound near a degenerate view at angle theta: a vertex position is known
 * to eps of the cell size and the thickness across a sliver of width theta changes by the
 * cell size, so the pointwise error is at most ~eps / theta (the problem's conditioning);
 * the area-averaged error stays at rounding level. */
static double view_bound(double theta) { return 1e-9 + (theta > 0 ? 16 * 2.2e-16 / theta : 0); }

static void sweep_family(const char *name, const double dir[3], const double tilt_axis[3],
                         const double (*cells)[8][3], int ncells, phx_rng *rng, long *fans,
                         long *fallback, double *worst_ratio, double *worst_l1) {
  const double at[3] = {0.5, 0.5, 0.5};
  for (int e = -1; e <= 12; ++e) {
    const double theta = e < 0 ? 0 : pow(10.0, -e);
    double d[3];
    /* Rotate dir towards tilt_axis by theta (tilt_axis is orthogonal to dir). */
    const double n = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    for (int i = 0; i < 3; ++i) d[i] = cos(theta) * dir[i] / n + sin(theta) * tilt_axis[i];
    for (int par = 1; par >= 0; --par) {
      const phx_view view = view_along(d, at, par, 5);
      for (int c = 0; c < ncells; ++c) {
        double p[8][3];
        project(p, cells[c], &view);
        check_result r;
        check_cell(&r, (const double(*)[3])p, NULL, &view, 1, 64, rng);
        if (!phx_case_is_fans(r.kase) || !r.drawn) {
          ++*fallback;
          continue;
        }
        ++*fans;
        CHECK(r.tiling_ok && r.finite, "%s at %.0e rad: tiling %d finite %d", name, theta,
              r.tiling_ok, r.finite);
        const double ratio = r.thick_err / view_bound(theta);
        CHECK(ratio <= 1, "%s at %.0e rad (%s): thickness error %.3e > bound %.3e", name, theta,
              par ? "parallel" : "perspective", r.thick_err, view_bound(theta));
        CHECK(r.thick_l1 <= 1e-12, "%s at %.0e rad: mean thickness error %.3e", name, theta,
              r.thick_l1);
        if (par) CHECK(r.volume_rel_err <= 1e-12, "%s: volume %.3e", name, r.volume_rel_err);
        *worst_ratio = fmax(*worst_ratio, ratio);
        *worst_l1 = fmax(*worst_l1, r.thick_l1);
      }
    }
  }
}

static void test_views(void) {
  phx_rng rng;
  phx_rng_seed(&rng, 31);
  /* The cells: the unit cube, and the 27 cells of a 3x3x3 axis-aligned grid with unequal
   * spacings (so that no cell is a cube and the grid's diagonal is no cell's diagonal). */
  static const double xs[4] = {0, 0.2, 0.7, 1.0}, ys[4] = {0, 0.45, 0.6, 1.0},
                      zs[4] = {0, 0.3, 0.35, 1.0};
  double cells[28][8][3];
  memcpy(cells[0], unit_cube, sizeof cells[0]);
  int nc = 1;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i, ++nc)
        for (int v = 0; v < 8; ++v) {
          cells[nc][v][0] = xs[i + (int)unit_cube[v][0]];
          cells[nc][v][1] = ys[j + (int)unit_cube[v][1]];
          cells[nc][v][2] = zs[k + (int)unit_cube[v][2]];
        }
  const double s2 = sqrt(0.5), s6 = sqrt(1.0 / 6.0);
  struct {
    const char *name;
    double dir[3], tilt[3];
  } fam[] = {
      {"along z", {0, 0, -1}, {s2, s2 * 0.5, 0}},
      {"along x", {-1, 0, 0}, {0, 0.6, 0.8}},
      {"along y", {0, -1, 0}, {0.8, 0, 0.6}},
      {"in a diagonal plane", {-1, -1, 0}, {0, 0, 1}},
      {"in a diagonal plane (xz)", {-1, 0, -1}, {s2, 0, -s2}},
      {"along a body diagonal", {-1, -1, -1}, {s6, s6, -2 * s6}},
      {"along a body diagonal (2)", {1, -1, -1}, {s2, s2, 0}},
  };
  for (size_t f = 0; f < sizeof fam / sizeof fam[0]; ++f) {
    /* Normalise the tilt axis orthogonal to dir. */
    double t[3], n = 0, dd = 0, dn = 0;
    for (int i = 0; i < 3; ++i) dd += fam[f].dir[i] * fam[f].dir[i];
    for (int i = 0; i < 3; ++i) dn += fam[f].dir[i] * fam[f].tilt[i];
    for (int i = 0; i < 3; ++i) t[i] = fam[f].tilt[i] - dn / dd * fam[f].dir[i];
    for (int i = 0; i < 3; ++i) n += t[i] * t[i];
    for (int i = 0; i < 3; ++i) t[i] /= sqrt(n);
    long fans = 0, fallback = 0;
    double worst = 0, l1 = 0;
    sweep_family(fam[f].name, fam[f].dir, t, (const double(*)[8][3])cells, nc, &rng, &fans,
                 &fallback, &worst, &l1);
    printf("views %-26s: %ld fans, %ld to tets, worst error / bound %.2e, mean error %.2e\n",
           fam[f].name, fans, fallback, worst, l1);
    CHECK(fallback == 0, "%s: box cells sent to tets", fam[f].name);
  }
}

/* ------------------------------------------------------------------ tets */

static double tet_vol(const double xyz[8][3], const uint8_t t[4]) {
  return check_tet_volume(xyz[t[0]], xyz[t[1]], xyz[t[2]], xyz[t[3]]);
}

/* The triangles of the tets that lie on hex face f (all three corners on it), sorted. */
static int face_triangles(int out[][3], const uint8_t (*tets)[4], int nt, const int64_t ids[8],
                          int f) {
  static const int faces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                  {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  int n = 0;
  for (int t = 0; t < nt; ++t)
    for (int drop = 0; drop < 4; ++drop) {
      int tri[3], m = 0, on = 1;
      for (int k = 0; k < 4; ++k) {
        if (k == drop) continue;
        const int v = tets[t][k];
        on &= v == faces[f][0] || v == faces[f][1] || v == faces[f][2] || v == faces[f][3];
        tri[m++] = (int)ids[v];
      }
      if (!on) continue;
      /* sort the global ids */
      for (int a = 0; a < 3; ++a)
        for (int b = a + 1; b < 3; ++b)
          if (tri[b] < tri[a]) {
            const int x = tri[a];
            tri[a] = tri[b];
            tri[b] = x;
          }
      memcpy(out[n++], tri, sizeof tri);
    }
  return n;
}

/* Volume enclosed by the hex's faces, each split along its min-id diagonal. */
static double divergence_volume(const double xyz[8][3], const int64_t ids[8]) {
  /* Outward cycles for a right-handed cell (VTK lists 0123 inward). */
  static const int out_faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                      {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  double v = 0;
  for (int f = 0; f < 6; ++f) {
    const int *F = out_faces[f];
    int lo = 0;
    for (int k = 1; k < 4; ++k)
      if (ids[F[k]] < ids[F[lo]]) lo = k;
    const double *a = xyz[F[lo]], *b = xyz[F[(lo + 1) & 3]], *c = xyz[F[(lo + 2) & 3]],
                 *d = xyz[F[(lo + 3) & 3]];
    const double o[3] = {0, 0, 0};
    v += check_tet_volume(o, a, b, c) + check_tet_volume(o, a, c, d);
  }
  return v;
}

static int tri_cmp(const void *a, const void *b) {
  const int *x = (const int *)a, *y = (const int *)b;
  for (int i = 0; i < 3; ++i)
    if (x[i] != y[i]) return x[i] < y[i] ? -1 : 1;
  return 0;
}

static void test_tets(void) {
  phx_rng rng;
  phx_rng_seed(&rng, 41);
  /* A 3x3x3-point grid (8 cells) with random global ids: every cell's tets fill it, and the
   * two cells at each interior face split it identically. */
  long patterns[7] = {0};
  int vol_bad = 0, conform_bad = 0, face_bad = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    double pts[27][3];
    int64_t gid[27];
    for (int i = 0; i < 27; ++i) {
      pts[i][0] = i % 3 + 0.15 * (phx_rng_uniform(&rng) - 0.5);
      pts[i][1] = (i / 3) % 3 + 0.15 * (phx_rng_uniform(&rng) - 0.5);
      pts[i][2] = i / 9 + 0.15 * (phx_rng_uniform(&rng) - 0.5);
      gid[i] = i;
    }
    for (int i = 26; i > 0; --i) { /* random id permutation */
      const int j = (int)(phx_rng_next(&rng) % (uint64_t)(i + 1));
      const int64_t x = gid[i];
      gid[i] = gid[j];
      gid[j] = x;
    }
    const phx_block blk = {&pts[0][0], {3, 3, 3}, 0};
    int tris[8][6][12][3], ntris[8][6];
    for (int c = 0; c < 8; ++c) {
      double xyz[8][3];
      int64_t lid[8], ids[8];
      phx_block_cell(xyz, lid, &blk, c & 1, (c >> 1) & 1, c >> 2);
      for (int v = 0; v < 8; ++v) ids[v] = gid[lid[v]];
      uint8_t tets[PHX_MAX_TETS][4];
      const int nt = phx_split_tets(tets, (const double(*)[3])xyz, ids);
      patterns[nt]++;
      double sum = 0;
      for (int t = 0; t < nt; ++t) sum += fabs(tet_vol((const double(*)[3])xyz, tets[t]));
      for (int f = 0; f < 6; ++f) {
        const int nf = face_triangles(tris[c][f], (const uint8_t(*)[4])tets, nt, ids, f);
        ntris[c][f] = nf;
        if (nf != 2) ++face_bad;
      }
      /* The cells are not planar: compare with the volume that the min-id face
       * triangulation encloses, by the divergence theorem. Equality means the tets fill
       * the cell without overlap. */
      const double want = divergence_volume((const double(*)[3])xyz, ids);
      if (fabs(sum - want) > 1e-12 * want) ++vol_bad;
    }
    /* Shared faces: cell c's +i face against c+1's -i face, and so on. */
    for (int c = 0; c < 8; ++c) {
      static const int plus[3] = {3, 4, 1}, minus[3] = {5, 2, 0}, step[3] = {1, 2, 4};
      for (int a = 0; a < 3; ++a) {
        if ((c & step[a]) != 0) continue;
        const int d = c + step[a];
        int A[12][3], B[12][3];
        memcpy(A, tris[c][plus[a]], sizeof A);
        memcpy(B, tris[d][minus[a]], sizeof B);
        const int na = ntris[c][plus[a]], nb = ntris[d][minus[a]];
        qsort(A, (size_t)na, sizeof A[0], tri_cmp);
        qsort(B, (size_t)nb, sizeof B[0], tri_cmp);
        if (na != nb || memcmp(A, B, (size_t)na * sizeof A[0]) != 0) ++conform_bad;
      }
    }
  }
  CHECK(face_bad == 0, "%d hex faces not covered by exactly two tet triangles", face_bad);
  CHECK(conform_bad == 0, "%d shared faces split differently by neighbours", conform_bad);
  CHECK(vol_bad == 0, "%d cells whose tets overlap or do not fill them", vol_bad);
  CHECK(patterns[5] > 0 && patterns[6] > 0, "both 5- and 6-tet splits occur");

  /* Planar convex cells: the tets' volumes sum to the cell's volume exactly; each n
   * pattern (5 tets for n = 0, 6 for n = 1, 2, 3) is reached by choosing ids. */
  for (int trial = 0; trial < 20000; ++trial) {
    double xyz[8][3];
    phx_random_hex(xyz, &rng, PHX_RANDOM_PLANAR);
    int64_t ids[8];
    for (int v = 0; v < 8; ++v) ids[v] = (int64_t)(phx_rng_next(&rng) % 100);
    uint8_t tets[PHX_MAX_TETS][4];
    const int nt = phx_split_tets(tets, (const double(*)[3])xyz, ids);
    double sum = 0;
    for (int t = 0; t < nt; ++t) sum += fabs(tet_vol((const double(*)[3])xyz, tets[t]));
    const double want = check_volume((const double(*)[3])xyz);
    CHECK(fabs(sum - want) <= 1e-12 * want, "planar cell: tets %.17g vs cell %.17g", sum, want);
  }
  /* The n = 1 and n = 2 patterns explicitly: ids chosen so that 0 is the minimum and the
   * faces at 6 are cut through 6 exactly as listed. */
  {
    /* n = 1: only face 1265 is cut through 6 (id of 1 small); n = 2: also 2376. */
    const int64_t n1[8] = {0, 1, 10, 11, 12, 13, 14, 15};
    const int64_t n2[8] = {0, 1, 10, 2, 12, 13, 14, 15};
    const int64_t n3[8] = {0, 1, 10, 2, 3, 13, 14, 15};
    const int64_t n0[8] = {0, 20, 1, 21, 22, 2, 23, 3};
    const int64_t *sets[4] = {n0, n1, n2, n3};
    for (int s = 0; s < 4; ++s) {
      uint8_t tets[PHX_MAX_TETS][4];
      const int nt = phx_split_tets(tets, unit_cube, sets[s]);
      double sum = 0;
      for (int t = 0; t < nt; ++t) sum += fabs(tet_vol(unit_cube, tets[t]));
      CHECK(nt == (s == 0 ? 5 : 6) && fabs(sum - 1) < 1e-15, "pattern n=%d: %d tets, volume %g",
            s, nt, sum);
      int bad = 0;
      for (int f = 0; f < 6; ++f) {
        int tr[24][3];
        bad += face_triangles(tr, (const uint8_t(*)[4])tets, nt, sets[s], f) != 2;
      }
      CHECK(bad == 0, "pattern n=%d: faces not split in two", s);
    }
  }
  /* Degenerate cells: a wedge (edge 0-4 collapsed) and a pyramid (top face collapsed to a
   * point) become 3 and 2 tets with no repeated vertex, filling the shape. */
  {
    double wedge[8][3];
    memcpy(wedge, unit_cube, sizeof wedge);
    memcpy(wedge[4], wedge[0], sizeof wedge[0]);
    memcpy(wedge[7], wedge[3], sizeof wedge[0]);
    uint8_t tets[PHX_MAX_TETS][4];
    int nt = phx_split_tets(tets, (const double(*)[3])wedge, NULL);
    double sum = 0;
    for (int t = 0; t < nt; ++t) sum += fabs(tet_vol((const double(*)[3])wedge, tets[t]));
    CHECK(fabs(sum - 0.5) < 1e-15 && nt <= 4, "wedge: %d tets, volume %g", nt, sum);
    double pyr[8][3];
    memcpy(pyr, unit_cube, sizeof pyr);
    for (int v = 5; v < 8; ++v) memcpy(pyr[v], pyr[4], sizeof pyr[4]);
    nt = phx_split_tets(tets, (const double(*)[3])pyr, NULL);
    sum = 0;
    int repeats = 0;
    for (int t = 0; t < nt; ++t) {
      sum += fabs(tet_vol((const double(*)[3])pyr, tets[t]));
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) repeats += tets[t][a] == tets[t][b];
    }
    CHECK(fabs(sum - 1.0 / 3) < 1e-15 && repeats == 0, "pyramid: %d tets, volume %g", nt, sum);
  }
  /* Projected tets: tiling and exact thickness (a tet is always planar). */
  int proj_bad = 0;
  double worst = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const int par = trial & 1;
    const double dir[3] = {0.1, 0.2, -1}, at[3] = {0.5, 0.5, 0.5};
    const phx_view view = view_along(dir, at, par, 4);
    double q[4][3], xyz[4][3];
    for (int v = 0; v < 4; ++v)
      for (int k = 0; k < 3; ++k) xyz[v][k] = phx_rng_uniform(&rng);
    phx_view_project(&q[0][0], &view, &xyz[0][0], 4, 3);
    phx_fans f;
    const int tris = phx_project_tet(&f, (const double(*)[3])q, &view);
    if (tris != 3 && tris != 4) {
      ++proj_bad;
      continue;
    }
    double err;
    if (!check_tiling(&err, &f, (const double(*)[3])q, 4, 4, &rng)) ++proj_bad;
    /* Thickness at the centre vertex against the tet as a degenerate hex: duplicate into 8
     * points so that check_chord's planes are the tet's faces. */
    const int ncent = 1;
    for (int c = 0; c < ncent; ++c) {
      const phx_fan_vertex *V = &f.vert[0];
      /* Half-space intersection of the 4 tet planes at the centre vertex, in w. */
      double tin = -INFINITY, tout = INFINITY;
      static const int tf[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
      const int opp[4] = {0, 1, 2, 3};
      for (int face = 0; face < 4; ++face) {
        const double *A = q[tf[face][0]], *B = q[tf[face][1]], *C = q[tf[face][2]];
        const double u[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]};
        const double w[3] = {C[0] - A[0], C[1] - A[1], C[2] - A[2]};
        double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                       u[0] * w[1] - u[1] * w[0]};
        const double *O = q[opp[face]];
        const double s = n[0] * (O[0] - A[0]) + n[1] * (O[1] - A[1]) + n[2] * (O[2] - A[2]);
        if (s > 0)
          for (int i = 0; i < 3; ++i) n[i] = -n[i];
        const double rhs = n[0] * (A[0] - V->x) + n[1] * (A[1] - V->y) + n[2] * A[2];
        if (n[2] > 0) tout = fmin(tout, rhs / n[2]);
        if (n[2] < 0) tin = fmax(tin, rhs / n[2]);
      }
      const double wf = par ? V->front : 1 / V->back, wb = par ? V->back : 1 / V->front;
      const double e = fmax(fabs(wf - tin), fabs(wb - tout));
      worst = fmax(worst, e);
    }
  }
  /* Every tet of phx_split_tets, projected: over a planar cell's tets the integrated
   * thickness equals the cell's volume, in every view, welded cells included. */
  double split_worst = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    double xyz[8][3];
    phx_random_hex(xyz, &rng, PHX_RANDOM_PLANAR);
    if (trial % 4 == 0) memcpy(xyz[4], xyz[0], sizeof xyz[0]); /* a wedge-like weld */
    int64_t ids[8];
    for (int v = 0; v < 8; ++v) ids[v] = (int64_t)(phx_rng_next(&rng) % 100);
    const double dir[3] = {phx_rng_normal(&rng), phx_rng_normal(&rng), phx_rng_normal(&rng)};
    const double at[3] = {0, 0, 0};
    const phx_view view = view_along(dir, at, 1, 10);
    double p[8][3];
    project(p, (const double(*)[3])xyz, &view);
    uint8_t tets[PHX_MAX_TETS][4];
    const int nt = phx_split_tets(tets, (const double(*)[3])xyz, ids);
    double integral = 0, vol = 0;
    for (int t = 0; t < nt; ++t) {
      double q[4][3];
      for (int k = 0; k < 4; ++k) memcpy(q[k], p[tets[t][k]], sizeof q[k]);
      vol += fabs(check_tet_volume(q[0], q[1], q[2], q[3]));
      phx_fans f;
      if (phx_project_tet(&f, (const double(*)[3])q, &view) > 0) integral += check_fans_integral(&f);
    }
    if (vol > 0) split_worst = fmax(split_worst, fabs(integral - vol) / vol);
  }
  CHECK(split_worst < 1e-12, "split tets: integrated thickness vs volume %.3e", split_worst);
  CHECK(proj_bad == 0, "%d projected tets fail to tile", proj_bad);
  CHECK(worst < 1e-9, "projected tet thickness error %.3e", worst);
  printf("tets: 5-tet cells %ld, 6-tet cells %ld; projected tet thickness error %.2e; split "
         "tets' integrated thickness vs volume %.2e\n",
         patterns[5], patterns[6], worst, split_worst);
}

/* ---------------------------------------------------------- filter variants */

/* Every sign-filter variant the CPU runs (scalar, AVX2) gives bitwise the same
 * classification and fans, on random cells and on tie-heavy lattice cells. */
static void test_filters(void) {
  enum { N = 60000 };
  static phx_hex_class ref_c[N];
  static phx_fans ref_f[N];
  int ran = 0;
  for (int variant = 0; variant < 2; ++variant) {
    const char *name = phx_filter_select(variant);
    if (!name) {
      printf("filters: %d not supported by this CPU, skipped\n", variant);
      continue;
    }
    ++ran;
    phx_rng rng;
    phx_rng_seed(&rng, 77);
    long differ = 0;
    for (int i = 0; i < N; ++i) {
      double xyz[8][3], p[8][3];
      if (i % 3 == 2) { /* lattice points: exact ties everywhere */
        for (int v = 0; v < 8; ++v)
          for (int k = 0; k < 3; ++k) xyz[v][k] = (double)(phx_rng_next(&rng) % 3);
      } else {
        phx_random_hex(xyz, &rng, i % 3 ? PHX_RANDOM_PLANAR : PHX_RANDOM_PERTURBED);
      }
      const double dir[3] = {0, i % 2 ? 0.0 : 0.3, -1}, at[3] = {0.5, 0.5, 0.5};
      const phx_view view = view_along(dir, at, i % 4 != 0, 6);
      if (project(p, (const double(*)[3])xyz, &view)) continue;
      phx_hex_class c;
      phx_fans f;
      memset(&f, 0, sizeof f);
      phx_classify_hex(&c, (const double(*)[3])p);
      if (phx_case_is_fans(c.kase)) phx_emit_fans(&f, &c, (const double(*)[3])p, NULL, &view);
      if (variant == 0) {
        ref_c[i] = c;
        ref_f[i] = f;
      } else if (memcmp(&c, &ref_c[i], sizeof c) || memcmp(&f, &ref_f[i], sizeof f)) {
        ++differ;
      }
    }
    CHECK(differ == 0, "filter %s: %ld cells differ from the scalar filter", name, differ);
    printf("filters: %s agrees with scalar on %d cells\n", name, N);
  }
  CHECK(ran >= 1, "at least the scalar filter runs");
  phx_filter_select(1); /* back to the widest (a no-op without AVX2) */
}

/* ------------------------------------------------------------- bad input */

/* The counting rule at the adapters' boundary (phx_check_block_counts): every count checked
 * against the dims, both counts in the message, and products that overflow refused rather
 * than wrapped. The expected counts are written out by hand. */
static int err_has(const char *err, const char *a, const char *b) {
  return strstr(err, a) != NULL && (!b || strstr(err, b) != NULL);
}

static void test_counts(void) {
  char err[200];
  size_t np = 0, nc = 0;
  const int64_t d555[3] = {5, 5, 5};
  CHECK(phx_block_counts(&np, &nc, d555) == PHX_OK && np == 125 && nc == 64, "5x5x5: %zu, %zu",
        np, nc);
  const int64_t flat[3] = {5, 1, 5};
  CHECK(phx_block_counts(&np, &nc, flat) == PHX_OK && np == 25 && nc == 0, "a flat block");

  /* Good counts pass. */
  const phx_array_extent good[] = {{"kappa", 1, 64, 3}, {"density", 0, 125, 1}};
  CHECK(phx_check_block_counts(err, sizeof err, 0, d555, 125, good, 2) == PHX_OK && !err[0],
        "good counts: %s", err);

  /* 64 points for dimensions 5x5x5. */
  CHECK(phx_check_block_counts(err, sizeof err, 0, d555, 64, NULL, 0) == PHX_E_FORMAT &&
            err_has(err, "64 points", "5x5x5 points need 125"),
        "points: %s", err);
  /* A cell array with 3 values for the 64 cells of 5x5x5 points. */
  const phx_array_extent k3[] = {{"kappa", 1, 3, 1}};
  CHECK(phx_check_block_counts(err, sizeof err, 2, d555, 125, k3, 1) == PHX_E_FORMAT &&
            !strcmp(err, "block 2: the cell array 'kappa' has 3 tuples; the grid's 4x4x4 cells "
                         "need 64"),
        "cells: %s", err);
  /* Point scalars with 5 values for 216 points; the good array before it passes. */
  const int64_t d666[3] = {6, 6, 6};
  const phx_array_extent s5[] = {{"kappa", 1, 125, 1}, {"s", 0, 5, 1}};
  CHECK(phx_check_block_counts(err, sizeof err, 0, d666, 216, s5, 2) == PHX_E_FORMAT &&
            err_has(err, "point array 's' has 5 tuples", "6x6x6 points need 216"),
        "point scalars: %s", err);
  /* Too many tuples is as wrong as too few; no components is wrong too. */
  const phx_array_extent big[] = {{NULL, 1, 65, 1}};
  CHECK(phx_check_block_counts(err, sizeof err, 0, d555, 125, big, 1) == PHX_E_FORMAT &&
            err_has(err, "'(unnamed)' has 65 tuples", "need 64"),
        "too many: %s", err);
  const phx_array_extent none[] = {{"e", 1, 64, 0}};
  CHECK(phx_check_block_counts(err, sizeof err, 0, d555, 125, none, 1) == PHX_E_FORMAT &&
            err_has(err, "0 components", NULL),
        "no components: %s", err);

  /* 65536 x 65536 x 2 points: 2^33 fits a 64-bit count, and the 4 points a 2 KB file can
   * hold do not match it. */
  const int64_t wide[3] = {65536, 65536, 2};
  if (sizeof(size_t) >= 8) {
    CHECK(phx_block_counts(&np, &nc, wide) == PHX_OK && np == ((size_t)1 << 33) &&
              nc == (size_t)65535 * 65535,
          "65536x65536x2 counts");
    CHECK(phx_check_block_counts(err, sizeof err, 0, wide, 4, NULL, 0) == PHX_E_FORMAT &&
              err_has(err, "has 4 points", "need 8589934592"),
          "65536x65536x2: %s", err);
  }
  /* Extents 0..2e9 on each axis: (2e9 + 1)^3 ~ 8e27 overflows 64 bits, refused rather than
   * wrapped to a small count that a small array could match. */
  const int64_t huge[3] = {2000000001, 2000000001, 2000000001};
  CHECK(phx_block_counts(&np, &nc, huge) == PHX_E_FORMAT, "2e9^3 overflows");
  CHECK(phx_check_block_counts(err, sizeof err, 0, huge, 0, NULL, 0) == PHX_E_FORMAT &&
            err_has(err, "2000000001x2000000001x2000000001", "overflow"),
        "2e9^3: %s", err);
  /* A product that wraps to exactly 0 mod 2^64 (2^31 * 2^31 * 2^2): still refused. */
  const int64_t wrap[3] = {(int64_t)1 << 31, (int64_t)1 << 31, 4};
  CHECK(phx_block_counts(&np, &nc, wrap) == PHX_E_FORMAT, "2^64 wraps to 0");
  /* Points that fit, but whose double copy (24 bytes a point) does not. */
  const int64_t bytes[3] = {(int64_t)1 << 31, (int64_t)1 << 31, 2};
  if (sizeof(size_t) == 8)
    CHECK(phx_check_block_counts(err, sizeof err, 0, bytes, (size_t)1 << 63, NULL, 0) ==
                  PHX_E_FORMAT &&
              err_has(err, "memory", NULL),
          "2^63 points: %s", err);
  /* Dims beyond VTK's int extents, and negative ones. */
  const int64_t over[3] = {((int64_t)1 << 31) + 1, 2, 2}, neg[3] = {-1, 2, 2};
  CHECK(phx_check_block_counts(err, sizeof err, 0, over, 0, NULL, 0) == PHX_E_INVALID &&
            err_has(err, "out of range", NULL),
        "2^31 + 1: %s", err);
  CHECK(phx_block_counts(NULL, NULL, neg) == PHX_E_INVALID, "negative dims");
  CHECK(phx_check_block_counts(NULL, 0, 0, d555, 125, NULL, 1) == PHX_E_INVALID,
        "arrays NULL with narrays 1");
}

static void test_badinput(void) {
  const double down[3] = {0, 0, -1}, at[3] = {0.5, 0.5, 0.5};
  const phx_view view = view_along(down, at, 1, 10);
  double xyz[8][3], p[8][3];
  memcpy(xyz, unit_cube, sizeof xyz);
  xyz[3][1] = NAN;
  project(p, (const double(*)[3])xyz, &view);
  phx_hex_class c;
  CHECK(phx_classify_hex(&c, (const double(*)[3])p) == PHX_CASE_DEGENERATE, "NaN vertex");
  xyz[3][1] = INFINITY;
  project(p, (const double(*)[3])xyz, &view);
  CHECK(phx_classify_hex(&c, (const double(*)[3])p) == PHX_CASE_DEGENERATE, "Inf vertex");
  phx_fans f;
  CHECK(phx_emit_fans(&f, &c, (const double(*)[3])p, NULL, &view) == PHX_E_INVALID,
        "no fans for a degenerate cell");

  /* A block with a NaN point: the 8 cells around it are degenerate, counted, the rest
   * classified; NaN never reaches an output. */
  double pts[4 * 4 * 4][3];
  for (int i = 0; i < 64; ++i) {
    pts[i][0] = i % 4;
    pts[i][1] = (i / 4) % 4 + 0.01 * (i % 4);
    pts[i][2] = i / 16 + 0.02 * ((i / 4) % 4);
  }
  pts[21][0] = NAN; /* interior point (1,1,1) */
  const phx_block blk = {&pts[0][0], {4, 4, 4}, 0};
  const double d2[3] = {0.3, 0.2, -1}, at2[3] = {1.5, 1.5, 1.5};
  const phx_view v2 = view_along(d2, at2, 1, 10);
  phx_stats st;
  memset(&st, 0, sizeof st);
  const phx_batch_desc desc = {.threads = 2, .emit = 1};
  CHECK(phx_classify_block(&st, &blk, &v2, &desc) == PHX_OK, "block with NaN");
  CHECK(phx_stats_total(&st) == 27 && st.count[PHX_CASE_DEGENERATE] == 8 &&
            st.nonfinite_cells == 8,
        "NaN cells counted: total %llu degenerate %llu", (unsigned long long)phx_stats_total(&st),
        (unsigned long long)st.count[PHX_CASE_DEGENERATE]);

  /* Bad dims, empty and 1-thick blocks. */
  const phx_block bad = {&pts[0][0], {0, 4, 4}, 0};
  memset(&st, 0, sizeof st);
  CHECK(phx_classify_block(&st, &bad, &v2, &desc) == PHX_E_INVALID, "zero dims rejected");
  const phx_block thin = {&pts[0][0], {4, 4, 1}, 0};
  CHECK(phx_classify_block(&st, &thin, &v2, &desc) == PHX_OK && phx_stats_total(&st) == 0,
        "1-thick block has no cells");

  /* Perspective: points behind the eye make their cells degenerate, counted. */
  const double d3[3] = {0, 0, -1}, at3[3] = {1.5, 1.5, 1.5};
  phx_view v3 = view_along(d3, at3, 0, 1.0); /* eye at z = 2.5, inside the grid */
  memset(&st, 0, sizeof st);
  CHECK(phx_classify_block(&st, &blk, &v3, &desc) == PHX_OK, "camera inside the grid");
  CHECK(st.behind_eye_cells > 0 && phx_stats_total(&st) == 27, "behind-eye cells counted");

  /* Invalid cameras. */
  phx_camera_desc cd;
  memset(&cd, 0, sizeof cd);
  phx_view v4;
  CHECK(phx_view_init(&v4, &cd) == PHX_E_INVALID, "position == focal point");
  cd.position[2] = 1;
  cd.view_up[2] = 1;
  CHECK(phx_view_init(&v4, &cd) == PHX_E_INVALID, "view up along the view direction");
  cd.view_up[2] = 0;
  cd.position[0] = NAN;
  CHECK(phx_view_init(&v4, &cd) == PHX_E_INVALID, "NaN camera");
  CHECK(strcmp(phx_status_string(PHX_E_NOMEM), "out of memory") == 0, "status strings");
}

/* ----------------------------------------------------------------- batch */

/* A sink that integrates thickness over everything a batch draws, per thread. */
typedef struct integral_sink {
  double sum[4];
  long fans[4], cells_seen[4];
  int64_t last_cell[4];
} integral_sink;

static void integrate(void *user, int thread, int64_t cell, phx_case kase, const phx_fans *f) {
  integral_sink *s = (integral_sink *)user;
  (void)kase;
  s->sum[thread] += check_fans_integral(f);
  s->fans[thread]++;
  if (cell != s->last_cell[thread]) s->cells_seen[thread]++;
  s->last_cell[thread] = cell;
}

static void test_batch_output(void) {
  /* An affinely sheared 12x10x8 grid: every cell is a parallelepiped with planar faces,
   * so the thickness integrated over all the fans the batch hands out equals the grid's
   * volume, det(A) x cells, in a parallel view. Each cell reaches the sink. */
  enum { NI = 13, NJ = 11, NK = 9 };
  static double pts[NI * NJ * NK][3];
  const double A[3][3] = {{1.0, 0.3, -0.2}, {0.1, 0.8, 0.25}, {-0.15, 0.2, 1.1}};
  for (int k = 0; k < NK; ++k)
    for (int j = 0; j < NJ; ++j)
      for (int i = 0; i < NI; ++i)
        for (int a = 0; a < 3; ++a)
          pts[i + NI * (j + NJ * k)][a] = A[a][0] * i + A[a][1] * j + A[a][2] * k;
  const double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                     A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                     A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
  const double want = det * (NI - 1) * (NJ - 1) * (NK - 1);
  const phx_block blk = {&pts[0][0], {NI, NJ, NK}, 0};
  static const double dirs[3][3] = {{0.3, -0.4, -1}, {0, 0, -1}, {1, 1, 1}};
  for (int d = 0; d < 3; ++d)
    for (int threads = 1; threads <= 3; threads += 2) {
      const double at[3] = {6, 5, 4};
      const phx_view view = view_along(dirs[d], at, 1, 100);
      integral_sink s;
      memset(&s, 0, sizeof s);
      for (int t = 0; t < 4; ++t) s.last_cell[t] = -1;
      phx_stats st;
      memset(&st, 0, sizeof st);
      const phx_batch_desc desc = {
          .threads = threads, .emit = 1, .sink = integrate, .sink_user = &s};
      CHECK(phx_classify_block(&st, &blk, &view, &desc) == PHX_OK, "batch with a sink");
      const double got = s.sum[0] + s.sum[1] + s.sum[2] + s.sum[3];
      const long cells = s.cells_seen[0] + s.cells_seen[1] + s.cells_seen[2] + s.cells_seen[3];
      CHECK(fabs(got - want) <= 1e-10 * want, "integrated thickness %.15g, volume %.15g", got,
            want);
      CHECK(cells == (NI - 1) * (NJ - 1) * (NK - 1), "%ld cells reached the sink", cells);
    }
}

static void test_batch(void) {
  test_batch_output();
  /* A perturbed 30x20x10 grid: the batch counts equal the per-cell loop, for 1 and 3
   * threads, with and without emission. */
  enum { NI = 30, NJ = 20, NK = 10 };
  static double pts[NI * NJ * NK][3];
  phx_rng rng;
  phx_rng_seed(&rng, 51);
  for (int k = 0; k < NK; ++k)
    for (int j = 0; j < NJ; ++j)
      for (int i = 0; i < NI; ++i) {
        double *q = pts[i + NI * (j + NJ * k)];
        q[0] = i + 0.3 * phx_rng_normal(&rng);
        q[1] = j + 0.3 * phx_rng_normal(&rng);
        q[2] = k + 0.3 * phx_rng_normal(&rng);
      }
  const phx_block blk = {&pts[0][0], {NI, NJ, NK}, 100};
  const double dir[3] = {0.3, -0.4, -1}, at[3] = {15, 10, 5};
  const phx_view view = view_along(dir, at, 1, 100);
  phx_stats ref;
  memset(&ref, 0, sizeof ref);
  for (int k = 0; k < NK - 1; ++k)
    for (int j = 0; j < NJ - 1; ++j)
      for (int i = 0; i < NI - 1; ++i) {
        double xyz[8][3], p[8][3];
        int64_t ids[8];
        phx_block_cell(xyz, ids, &blk, i, j, k);
        CHECK(ids[0] == 100 + i + NI * (j + NJ * k), "global ids");
        project(p, (const double(*)[3])xyz, &view);
        phx_hex_class c;
        phx_classify_hex(&c, (const double(*)[3])p);
        ref.count[c.kase]++;
      }
  for (int threads = 1; threads <= 3; threads += 2)
    for (int emit = 0; emit <= 1; ++emit) {
      phx_stats st;
      memset(&st, 0, sizeof st);
      const phx_batch_desc desc = {.threads = threads, .emit = emit};
      CHECK(phx_classify_block(&st, &blk, &view, &desc) == PHX_OK, "batch");
      CHECK(memcmp(st.count, ref.count, sizeof st.count) == 0, "batch counts (threads %d)",
            threads);
      if (emit) CHECK(st.triangles > 0, "emission counts triangles");
    }
}

/* ------------------------------------------------------------ auto thickness */

static const char *data_dir = NULL; /* --data: shared/data, for the real cells */

/* The fans' depth thickness at (x, y) inside fan triangle tri, with weights l: linear in
 * w over the triangle, as the GPU interpolates it (w = depth in parallel, 1 / depth in
 * perspective; phx_fan_vertex holds depths). */
static double fans_thickness(const phx_fans *f, const uint8_t tri[3], const double l[3],
                             int parallel) {
  double wf = 0, wb = 0;
  for (int k = 0; k < 3; ++k) {
    const phx_fan_vertex *v = &f->vert[tri[k]];
    wf += l[k] * (parallel ? v->front : 1 / v->front);
    wb += l[k] * (parallel ? v->back : 1 / v->back);
  }
  return parallel ? wb - wf : 1 / wb - 1 / wf;
}

typedef struct auto_tally {
  long cells, rays, infinite, violations;
  double worst_ratio; /* max measured / bound over cells with a finite, nonzero bound */
  double max_rel;     /* the largest bound over its cell's depth extent */
} auto_tally;

/*
 * One cell against the reference ray caster: the fans' thickness (above) against the
 * segment of the ray through scene's cell `cell` with triangle faces (the exact model), at
 * `samples` points inside each fan triangle, must stay within phx_fans_error_bound. The
 * reference is independent of the fans and of the bound.
 */
static void auto_check_cell(auto_tally *t, const phx_raycast_scene *scene, int64_t cell,
                            const double xyz[8][3], const int64_t ids[8], const phx_view *view,
                            int samples, phx_rng *rng) {
  double p[8][3];
  if (project(p, xyz, view)) return;
  phx_hex_class c;
  phx_classify_hex(&c, (const double(*)[3])p);
  if (!phx_case_is_fans(c.kase)) return;
  phx_fans f;
  if (phx_emit_fans(&f, &c, (const double(*)[3])p, ids, view) < 0) return;
  double tb[PHX_MAX_FAN_TRIANGLES];
  const double bound = phx_fans_error_bound(tb, &f, (const double(*)[3])p, ids, view->parallel);
  double dlo = INFINITY, dhi = -INFINITY;
  for (int v = 0; v < 8; ++v) {
    const double d = phx_view_depth(view, p[v][2]);
    dlo = fmin(dlo, d);
    dhi = fmax(dhi, d);
  }
  const double ext = dhi - dlo;
  t->cells++;
  t->max_rel = fmax(t->max_rel, bound / ext);
  if (isinf(bound)) {
    t->infinite++;
    return;
  }
  uint8_t tri[PHX_MAX_FAN_TRIANGLES][3];
  const int nt = phx_fans_triangles(tri, &f);
  double worst = 0;
  for (int k = 0; k < nt; ++k)
    for (int s = 0; s < samples; ++s) {
      /* Strictly inside the triangle, where one fan triangle alone covers the ray. */
      double l[3] = {0.02 + phx_rng_uniform(rng), 0.02 + phx_rng_uniform(rng),
                     0.02 + phx_rng_uniform(rng)};
      const double sum = l[0] + l[1] + l[2];
      double x = 0, y = 0;
      for (int q = 0; q < 3; ++q) {
        l[q] /= sum;
        x += l[q] * f.vert[tri[k][q]].x;
        y += l[q] * f.vert[tri[k][q]].y;
      }
      double o[3], dir[3];
      for (int a = 0; a < 3; ++a) {
        o[a] = view->eye[a] + (view->parallel ? x * view->right[a] + y * view->up[a] : 0);
        dir[a] = view->forward[a] + (view->parallel ? 0 : x * view->right[a] + y * view->up[a]);
      }
      static phx_raycast_segment seg[4096];
      const int n = phx_raycast_ray(seg, 4096, scene, o, dir, PHX_FACE_TRIANGLES);
      CHECK(n >= 0, "reference ray");
      double len = -1;
      for (int q = 0; q < n; ++q)
        if (seg[q].cell == cell) len = seg[q].t1 - seg[q].t0;
      if (len < 0) continue; /* a ray the reference puts in a neighbour (grazing) */
      /* Distance along the unit ray to eye depth. */
      const double exact = view->parallel ? len : len / sqrt(1 + x * x + y * y);
      const double err = fabs(fans_thickness(&f, tri[k], l, view->parallel) - exact);
      t->rays++;
      /* Rounding: the fans' vertices carry up to ~1e-9 of the cell's size (DESIGN.md:
       * 1.2e-9 on planar cells), which a triangle with a zero bound shows. */
      /* Each triangle's own bound, and the cell's (their maximum). */
      if (err > tb[k] * (1 + 1e-9) + 2e-9 * ext || tb[k] > bound) {
        if (t->violations++ < 5)
          printf("  bound violated: cell %lld triangle %d err %.3e > bound %.3e (cell %.3e, "
                 "depth extent %.3e)\n", (long long)cell, k, err, tb[k], bound, ext);
      }
      /* (Planar cells' bounds are rounding, ~1e-12: their ratio says nothing.) */
      if (tb[k] > 1e-9 * ext) worst = fmax(worst, err / tb[k]);
    }
  t->worst_ratio = fmax(t->worst_ratio, worst);
}

/* A one-cell block of the cell's 8 points (VTK order to i fastest), kappa 1. */
static void auto_random(auto_tally *t, phx_random_mode mode, int parallel, long n,
                        uint64_t seed) {
  static const int block_of[8] = {0, 1, 3, 2, 4, 5, 7, 6}; /* VTK vertex -> point index */
  phx_rng rng;
  phx_rng_seed(&rng, seed);
  for (long i = 0; i < n; ++i) {
    double xyz[8][3], pts[8][3];
    phx_random_hex(xyz, &rng, mode);
    int64_t ids[8];
    for (int v = 0; v < 8; ++v) {
      memcpy(pts[block_of[v]], xyz[v], sizeof pts[0]);
      ids[v] = block_of[v];
    }
    /* A fresh view direction per cell (off the axes: no projection ties), from close by
     * in perspective so that the rays fan out. */
    const double dir[3] = {phx_rng_normal(&rng), phx_rng_normal(&rng), phx_rng_normal(&rng)};
    const double at[3] = {0.5, 0.5, 0.5};
    const phx_view view = view_along(dir, at, parallel, parallel ? 10 : 2.5);
    const double one = 1;
    const phx_raycast_block rb = {{&pts[0][0], {2, 2, 2}, 0}, &one, NULL, NULL, 0};
    phx_raycast_scene *scene = NULL;
    if (phx_raycast_scene_create(&scene, NULL, 0, &rb, 1, 1) != PHX_OK) continue;
    auto_check_cell(t, scene, 0, (const double(*)[3])xyz, ids, &view, 3, &rng);
    phx_raycast_scene_destroy(scene);
  }
}

/* The combustor's grid (PLOT3D XYZ, C binary, big-endian float32, one block), or NULL. */
static double *read_combustor(int64_t dims[3], const char *dir) {
  char path[1024];
  snprintf(path, sizeof path, "%s/combustor/combxyz.bin", dir);
  FILE *fp = fopen(path, "rb");
  if (!fp) return NULL;
  unsigned char b[4];
  for (int a = 0; a < 3; ++a) {
    if (fread(b, 1, 4, fp) != 4) return fclose(fp), NULL;
    dims[a] = (int64_t)((uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | b[3]);
  }
  const size_t n = (size_t)(dims[0] * dims[1] * dims[2]);
  double *xyz = (double *)malloc(3 * n * sizeof(double));
  for (int a = 0; a < 3 && xyz; ++a)
    for (size_t i = 0; i < n; ++i) {
      if (fread(b, 1, 4, fp) != 4) return fclose(fp), free(xyz), NULL;
      const uint32_t u = (uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | b[3];
      float f;
      memcpy(&f, &u, 4);
      xyz[3 * i + (size_t)a] = f;
    }
  fclose(fp);
  return xyz;
}

static void auto_report(const char *what, const auto_tally *t) {
  printf("auto bound %-28s %ld cells, %ld rays, %ld infinite bounds, %ld violations, "
         "worst measured/bound %.3f\n",
         what, t->cells, t->rays, t->infinite, t->violations, t->worst_ratio);
  CHECK(t->violations == 0, "%s: the fans' error exceeded the bound on %ld rays", what,
        t->violations);
}

/* Counts the flagged fans handed to the sink, per thread. */
static void count_flagged(void *user, int thread, int64_t cell, phx_case kase,
                          const phx_fans *f) {
  (void)cell;
  long *n = (long *)user;
  /* Projected tets carry no auto flags (phx_project_tet clears them). */
  CHECK(!f->tet || !f->exact_tris, "a projected tet with exact_tris %#x", f->exact_tris);
  if (phx_case_is_fans(kase) && !f->tet) n[2 * thread + (f->exact || f->exact_tris)]++;
}

/* Auto's tets (phx_batch_desc.auto_tets): of the cells whose case has fans, those drawn
 * as tets, marked, and the fans of the others, counted; per thread, as count_flagged. */
typedef struct tets_seen {
  uint8_t tets[2048];
  long fans[8], flagged[8];
} tets_seen;

static void count_tets(void *user, int thread, int64_t cell, phx_case kase, const phx_fans *f) {
  tets_seen *t = (tets_seen *)user;
  if (!phx_case_is_fans(kase)) return; /* drawn as tets in every mode */
  if (f->tet) t->tets[cell] = 1;
  else {
    t->fans[thread]++;
    t->flagged[thread] += f->exact || f->exact_tris;
  }
}

/* The batch's auto thickness: which cells it flags, its counts, its bad tolerances. */
static void auto_batch(void) {
  enum { NI = 16, NJ = 12, NK = 8 };
  static double pts[NI * NJ * NK][3];
  phx_rng rng;
  phx_rng_seed(&rng, 7400);
  for (int k = 0; k < NK; ++k)
    for (int j = 0; j < NJ; ++j)
      for (int i = 0; i < NI; ++i) {
        double *q = pts[i + NI * (j + NJ * k)];
        q[0] = i + 0.1 * phx_rng_normal(&rng);
        q[1] = j + 0.1 * phx_rng_normal(&rng);
        q[2] = k + 0.1 * phx_rng_normal(&rng);
      }
  const phx_block blk = {&pts[0][0], {NI, NJ, NK}, 0};
  const double dir[3] = {0.3, -0.4, -1}, at[3] = {8, 6, 4};
  const phx_view view = view_along(dir, at, 1, 100);
  /* The tolerance's median over the drawn cells splits them about in half. */
  static double bounds[(NI - 1) * (NJ - 1) * (NK - 1)];
  long nb = 0;
  for (int k = 0; k + 1 < NK; ++k)
    for (int j = 0; j + 1 < NJ; ++j)
      for (int i = 0; i + 1 < NI; ++i) {
        double xyz[8][3], p[8][3];
        int64_t ids[8];
        phx_block_cell(xyz, ids, &blk, i, j, k);
        project(p, (const double(*)[3])xyz, &view);
        phx_hex_class c;
        phx_classify_hex(&c, (const double(*)[3])p);
        phx_fans f;
        if (phx_case_is_fans(c.kase) && phx_emit_fans(&f, &c, (const double(*)[3])p, ids, &view) >= 0)
          bounds[nb++] = phx_fans_error_bound(NULL, &f, (const double(*)[3])p, ids, 1);
      }
  double median = 0;
  for (long a = 0; a < nb; ++a) { /* the nb/2-th smallest, by counting */
    long below = 0;
    for (long b = 0; b < nb; ++b) below += bounds[b] < bounds[a];
    if (below == nb / 2) median = bounds[a];
  }
  const double tols[3] = {0, median, INFINITY};
  for (int q = 0; q < 3; ++q)
    for (int threads = 1; threads <= 3; threads += 2) {
      long flagged[8] = {0};
      phx_stats st;
      memset(&st, 0, sizeof st);
      const phx_batch_desc desc = {.threads = threads, .emit = 1, .sink = count_flagged,
                                   .sink_user = flagged, .auto_thickness = 1,
                                   .tolerance = tols[q]};
      CHECK(phx_classify_block(&st, &blk, &view, &desc) == PHX_OK, "auto batch");
      long over = 0, exact = 0, fans = 0;
      for (long a = 0; a < nb; ++a) over += bounds[a] > tols[q];
      for (int t = 0; t < 4; ++t) fans += flagged[2 * t], exact += flagged[2 * t + 1];
      CHECK((long)st.auto_exact_cells == over && exact == over,
            "tolerance %g: %llu cells counted exact, %ld flagged, %ld over the bound", tols[q],
            (unsigned long long)st.auto_exact_cells, exact, over);
      CHECK((long)(st.auto_fans_cells + st.auto_exact_cells) == nb && fans + exact == nb,
            "tolerance %g: every drawn cell counted once", tols[q]);
      if (q == 1) CHECK(over > nb / 4 && over < 3 * nb / 4, "the median splits (%ld of %ld)", over, nb);
      /* auto_tets: the same cells, drawn as their tets instead of flagged. */
      static tets_seen seen;
      memset(&seen, 0, sizeof seen);
      phx_batch_desc td = desc;
      td.auto_tets = 1;
      td.sink = count_tets;
      td.sink_user = &seen;
      memset(&st, 0, sizeof st);
      CHECK(phx_classify_block(&st, &blk, &view, &td) == PHX_OK, "auto tets batch");
      long tets = 0, tfans = 0, tflagged = 0;
      for (int c = 0; c < (int)sizeof seen.tets; ++c) tets += seen.tets[c];
      for (int t = 0; t < 4; ++t) tfans += seen.fans[t], tflagged += seen.flagged[t];
      CHECK((long)st.auto_tets_cells == over && tets == over && st.auto_exact_cells == 0 &&
                tflagged == 0 && (long)st.auto_fans_cells == nb - over && tfans == nb - over,
            "auto tets, tolerance %g: %llu cells counted as tets, %ld drawn so, %ld over the "
            "bound; %ld fans, %ld flagged", tols[q], (unsigned long long)st.auto_tets_cells, tets,
            over, tfans, tflagged);
    }
  phx_stats st;
  memset(&st, 0, sizeof st);
  const double bad[2] = {-1e-3, NAN};
  for (int q = 0; q < 2; ++q) {
    const phx_batch_desc desc = {.emit = 1, .auto_thickness = 1, .tolerance = bad[q]};
    CHECK(phx_classify_block(&st, &blk, &view, &desc) == PHX_E_INVALID,
          "tolerance %g is refused", bad[q]);
  }
}

static void test_auto(void) {
  auto_batch();
  const long n = cells_per_mode / 200 > 200 ? cells_per_mode / 200 : 200;
  for (int parallel = 1; parallel >= 0; --parallel) {
    auto_tally t;
    memset(&t, 0, sizeof t);
    auto_random(&t, PHX_RANDOM_PERTURBED, parallel, n, 7100 + (uint64_t)parallel);
    auto_report(parallel ? "perturbed parallel" : "perturbed perspective", &t);
    CHECK(t.cells > n / 5 && t.rays > 10 * t.cells, "perturbed cells checked (%ld)", t.cells);
    /* Not vacuous: on some cell the error reaches a good share of the bound. */
    CHECK(t.worst_ratio > 0.1, "the bound is loose everywhere (worst ratio %.3f)",
          t.worst_ratio);
    memset(&t, 0, sizeof t);
    auto_random(&t, PHX_RANDOM_PLANAR, parallel, n / 4, 7200 + (uint64_t)parallel);
    auto_report(parallel ? "planar parallel" : "planar perspective", &t);
    printf("  largest bound of a planar cell over its depth extent %.2e\n", t.max_rel);
    CHECK(t.max_rel < 1e-9, "planar cells' bound %.2e (want ~0)", t.max_rel);
  }
  /* Real cells: the combustor, seen from two oblique directions, parallel and perspective,
   * every 5th cell, against the reference on the whole grid. */
  if (!data_dir) {
    printf("auto: no --data directory; the combustor's cells were not checked\n");
    return;
  }
  int64_t dims[3];
  double *xyz = read_combustor(dims, data_dir);
  CHECK(xyz != NULL, "cannot read %s/combustor/combxyz.bin", data_dir);
  if (!xyz) return;
  const size_t ncells = (size_t)((dims[0] - 1) * (dims[1] - 1) * (dims[2] - 1));
  double *kappa = (double *)malloc(ncells * sizeof(double));
  for (size_t c = 0; c < ncells; ++c) kappa[c] = 1;
  const phx_raycast_block rb = {{xyz, {dims[0], dims[1], dims[2]}, 0}, kappa, NULL, NULL, 0};
  phx_raycast_scene *scene = NULL;
  CHECK(phx_raycast_scene_create(&scene, NULL, 0, &rb, 1, 1) == PHX_OK, "combustor scene");
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < (size_t)(dims[0] * dims[1] * dims[2]); ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = fmin(lo[a], xyz[3 * i + (size_t)a]);
      hi[a] = fmax(hi[a], xyz[3 * i + (size_t)a]);
    }
  const double at[3] = {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
  const double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                           (hi[2] - lo[2]) * (hi[2] - lo[2]));
  static const double dirs[2][3] = {{0.31, -0.47, -1}, {1, 0.62, 0.23}};
  phx_rng rng;
  phx_rng_seed(&rng, 7300);
  for (int parallel = 1; parallel >= 0; --parallel)
    for (int d = 0; d < 2; ++d) {
      const phx_view view = view_along(dirs[d], at, parallel, 1.5 * diag);
      auto_tally t;
      memset(&t, 0, sizeof t);
      for (int64_t k = 0; k + 1 < dims[2]; ++k)
        for (int64_t j = 0; j + 1 < dims[1]; ++j)
          for (int64_t i = 0; i + 1 < dims[0]; ++i) {
            const int64_t cell = i + (dims[0] - 1) * (j + (dims[1] - 1) * k);
            if (cell % 5) continue;
            double cxyz[8][3];
            int64_t ids[8];
            phx_block_cell(cxyz, ids, &rb.block, i, j, k);
            auto_check_cell(&t, scene, cell, (const double(*)[3])cxyz, ids, &view, 2, &rng);
          }
      char what[64];
      snprintf(what, sizeof what, "combustor %s view %d", parallel ? "parallel" : "persp.", d);
      auto_report(what, &t);
      CHECK(t.rays > 10 * t.cells / 2, "combustor rays checked");
    }
  phx_raycast_scene_destroy(scene);
  free(kappa);
  free(xyz);
}

/* ------------------------------------------------------------------ frame */

/* One cell of side 0.2 whose projected box starts at (x0, y0) pixels of a 1-unit pixel
 * grid (centres at k + 1/2): 1 when the batch culls it between pixel centres. */
static int culled_between_centres(double x0, double y0) {
  double pts[8][3];
  for (int v = 0; v < 8; ++v) {
    pts[v][0] = 0.2 * (v & 1);
    pts[v][1] = 0.2 * ((v >> 1) & 1);
    pts[v][2] = 0.2 * ((v >> 2) & 1);
  }
  /* i fastest: points (i, j, k) of a 2x2x2 block. */
  const phx_block blk = {&pts[0][0], {2, 2, 2}, 0};
  const double dir[3] = {0, 0, -1}, at[3] = {0.1, 0.1, 0.1};
  const phx_view view = view_along(dir, at, 1, 10);
  double p[8][3], box[4];
  CHECK(phx_view_project(&p[0][0], &view, &pts[0][0], 8, 3) == 0, "project");
  box[0] = box[1] = p[0][0], box[2] = box[3] = p[0][1];
  for (int v = 1; v < 8; ++v) {
    box[0] = fmin(box[0], p[v][0]), box[1] = fmax(box[1], p[v][0]);
    box[2] = fmin(box[2], p[v][1]), box[3] = fmax(box[3], p[v][1]);
  }
  CHECK(fabs(box[1] - box[0] - 0.2) < 1e-12 && fabs(box[3] - box[2] - 0.2) < 1e-12, "box");
  phx_batch_desc d;
  memset(&d, 0, sizeof d);
  d.threads = 1;
  d.pixel = 1;
  d.window[0] = box[0] - x0;
  d.window[1] = d.window[0] + 100;
  d.window[2] = box[2] - y0;
  d.window[3] = d.window[2] + 100;
  phx_stats st;
  memset(&st, 0, sizeof st);
  CHECK(phx_classify_block(&st, &blk, &view, &d) == PHX_OK, "classify");
  CHECK(st.subpixel_culled + phx_stats_total(&st) == 1, "one cell, culled or classified");
  return st.subpixel_culled == 1;
}

static void test_frame(void) {
  /* Sub-pixel culling keeps a box that holds a centre or comes within the margin of one
   * (1/16 pixel, GL's coarsest vertex snapping, plus 1% of the box), in x and in y. */
  const struct { double x0, y0; int culled; const char *why; } cases[] = {
      {0.60, 5.4, 1, "[0.60, 0.80] lies between centres 0.5 and 1.5"},
      {0.57, 5.4, 1, "0.57 is 0.07 past a centre, beyond the margin"},
      {0.55, 5.4, 0, "0.55 is within 1/16 pixel of centre 0.5"},
      {0.51, 5.4, 0, "just past a centre"},
      {0.30, 5.4, 0, "[0.30, 0.50] ends on a centre"},
      {0.45, 5.4, 0, "holds a centre"},
      {1.25, 5.4, 0, "[1.25, 1.45] within the margin of 1.5"},
      {5.4, 0.60, 1, "in y: between centres"},
      {5.4, 0.55, 0, "in y: within the margin"},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c)
    CHECK(culled_between_centres(cases[c].x0, cases[c].y0) == cases[c].culled,
          "box at (%g, %g): %s, so %s", cases[c].x0, cases[c].y0, cases[c].why,
          cases[c].culled ? "culled" : "kept");

  /* Streaming a frame (phx_frame_next) gives the gathered frame's vertices, in its order,
   * whatever the chunk size: with no order (thread buffers in turn) and with a
   * permutation (cells straddling chunks). */
  phx_gen_grid g;
  char err[200];
  CHECK(phx_gen_parse(&g, err, sizeof err, "gen:random?n=9&sigma=0.2") == PHX_OK, "%s", err);
  int64_t *order = malloc((size_t)g.ncells * sizeof *order);
  for (int64_t c = 0; c < g.ncells; ++c) order[c] = (c * 37) % g.ncells; /* 37 prime to 729 */
  const double dir[3] = {0.3, -0.4, -1}, at[3] = {0.5, 0.5, 0.5};
  const phx_view view = view_along(dir, at, 0, 4);
  phx_frame *f = NULL;
  CHECK(phx_frame_create(&f) == PHX_OK, "frame");
  for (int ordered = 0; ordered < 2; ++ordered) {
    phx_frame_desc fd;
    memset(&fd, 0, sizeof fd);
    fd.threads = 2;
    fd.order = ordered ? order : NULL;
    fd.norder = ordered ? (size_t)g.ncells : 0;
    const phx_gpu_vertex *v = NULL;
    phx_stats st;
    const int64_t nv = phx_frame_build(&v, &st, f, &g.block, 1, &view, &fd);
    CHECK(nv > 0, "gathered: %lld", (long long)nv);
    phx_gpu_vertex *want = malloc((size_t)nv * sizeof *want), *got = malloc((size_t)nv * sizeof *got);
    memcpy(want, v, (size_t)nv * sizeof *want);
    const size_t maxes[] = {3, 4, 21, 3000, (size_t)nv + 3};
    for (size_t m = 0; m < sizeof maxes / sizeof maxes[0]; ++m) {
      CHECK(phx_frame_build(NULL, &st, f, &g.block, 1, &view, &fd) == nv, "streamed count");
      size_t have = 0, n = 0;
      const phx_gpu_vertex *p;
      while ((p = phx_frame_next(f, maxes[m], &n)) != NULL) {
        CHECK(n > 0 && n % 3 == 0 && n <= maxes[m] && have + n <= (size_t)nv, "chunk of %zu", n);
        memcpy(got + have, p, n * sizeof *got);
        have += n;
      }
      CHECK(n == 0 && have == (size_t)nv && !memcmp(got, want, (size_t)nv * sizeof *got),
            "%s, chunks of %zu: %zu of %lld vertices, as gathered", ordered ? "ordered" : "no order",
            maxes[m], have, (long long)nv);
      CHECK(phx_frame_next(f, maxes[m], &n) == NULL && n == 0, "stays at the end");
    }
    free(want);
    free(got);
  }
  phx_frame_destroy(f);
  free(order);
  phx_gen_free(&g);
}

/* What a frame's triangles give each pixel centre they cover, as the shader interpolates
 * them (front and thickness linearly in the image; the scalars, in perspective, times
 * 1 / depth): one sample per centre and cell. */
typedef struct centre_sample {
  int64_t pixel;
  uint32_t cell;
  double v[4]; /* front, thickness, scalar in, scalar out */
} centre_sample;

static int cmp_sample(const void *a, const void *b) {
  const centre_sample *x = (const centre_sample *)a, *y = (const centre_sample *)b;
  if (x->pixel != y->pixel) return x->pixel < y->pixel ? -1 : 1;
  return x->cell < y->cell ? -1 : x->cell > y->cell;
}

/* The samples of nv vertices drawn into a W x H image over window w, sorted by pixel and
 * cell; NULL when one triangle has a centre on an edge (both frames here keep centres
 * well inside their triangles). *n: how many. */
static centre_sample *frame_samples(size_t *n, const phx_gpu_vertex *t, int64_t nv, int W,
                                    int H, const double w[4], int perspective) {
  size_t cap = 1024, m = 0;
  centre_sample *out = malloc(cap * sizeof *out);
  const double sx = W / (w[1] - w[0]), sy = H / (w[3] - w[2]);
  for (int64_t k = 0; k + 2 < nv; k += 3) {
    double X[3], Y[3];
    for (int c = 0; c < 3; ++c) {
      X[c] = (t[k + c].x - w[0]) * sx;
      Y[c] = (t[k + c].y - w[2]) * sy;
    }
    const double area = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
    if (!(area > 0)) continue;
    const int i0 = (int)floor(fmin(X[0], fmin(X[1], X[2]))), i1 = (int)ceil(fmax(X[0], fmax(X[1], X[2])));
    const int j0 = (int)floor(fmin(Y[0], fmin(Y[1], Y[2]))), j1 = (int)ceil(fmax(Y[0], fmax(Y[1], Y[2])));
    for (int j = j0 < 0 ? 0 : j0; j <= j1 && j < H; ++j)
      for (int i = i0 < 0 ? 0 : i0; i <= i1 && i < W; ++i) {
        const double cx = i + 0.5, cy = j + 0.5;
        double b[3];
        for (int c = 0; c < 3; ++c) {
          const int p = (c + 1) % 3, q = (c + 2) % 3;
          b[c] = ((X[p] - cx) * (Y[q] - cy) - (X[q] - cx) * (Y[p] - cy)) / area;
        }
        if (b[0] < 0 || b[1] < 0 || b[2] < 0) continue;
        if (b[0] == 0 || b[1] == 0 || b[2] == 0) {
          free(out);
          return NULL;
        }
        if (m == cap) out = realloc(out, (cap *= 2) * sizeof *out);
        centre_sample *o = &out[m++];
        o->pixel = (int64_t)j * W + i;
        o->cell = t[k].cell & ~PHX_GPU_TET_BIT;
        double f = 0, th = 0, s0 = 0, s1 = 0;
        for (int c = 0; c < 3; ++c) {
          const phx_gpu_vertex *v = &t[k + c];
          const double wf = perspective ? v->front : 1, wb = perspective ? v->front - v->thick : 1;
          f += b[c] * v->front;
          th += b[c] * v->thick;
          s0 += b[c] * v->sfront * wf;
          s1 += b[c] * v->sback * wb;
        }
        o->v[0] = f;
        o->v[1] = th;
        o->v[2] = perspective ? s0 / f : s0;
        o->v[3] = perspective ? s1 / (f - th) : s1;
      }
  }
  qsort(out, m, sizeof *out, cmp_sample);
  *n = m;
  return out;
}

/* Cells drawn by their centres (phx_frame_desc.no_centre_cells unset) against the same
 * cells classified and drawn by their fans' values at the centres: on planar-faced cells
 * (an affine lattice) the fans' thickness is exact (design.md's case table), so the two
 * independent computations must give the same pixel centres, each once a cell, with the
 * same values, to fp32 (the centre cells' values on their triangles' planes: a triangle a
 * centre, or one for two neighbouring centres); and scalars linear in space the same
 * scalars. */
static void test_centres(void) {
  enum { N = 13 }; /* points a side: 12^3 cells */
  double *xyz = malloc(3 * sizeof *xyz * N * N * N);
  const double A[3][3] = {{0.9, 0.21, -0.13}, {-0.17, 1.1, 0.19}, {0.11, -0.23, 0.95}};
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        const double u[3] = {(double)i / (N - 1), (double)j / (N - 1), (double)k / (N - 1)};
        for (int a = 0; a < 3; ++a)
          xyz[3 * (i + N * (j + N * k)) + a] = A[a][0] * u[0] + A[a][1] * u[1] + A[a][2] * u[2];
      }
  phx_block b;
  memset(&b, 0, sizeof b);
  b.xyz = xyz;
  b.dims[0] = b.dims[1] = b.dims[2] = N;
  const int64_t ncells = (int64_t)(N - 1) * (N - 1) * (N - 1);
  float *scal = malloc(8 * sizeof *scal * (size_t)ncells);
  for (int64_t c = 0; c < ncells; ++c) {
    double q[8][3];
    int64_t ids[8];
    phx_block_cell(q, ids, &b, c % (N - 1), (c / (N - 1)) % (N - 1), c / ((N - 1) * (N - 1)));
    for (int v = 0; v < 8; ++v) scal[8 * c + v] = (float)(1 + q[v][0] + 2 * q[v][1] - q[v][2]);
  }
  phx_frame *f[2] = {NULL, NULL};
  CHECK(phx_frame_create(&f[0]) == PHX_OK && phx_frame_create(&f[1]) == PHX_OK, "frames");
  const double dir[3] = {0.31, -0.42, -1}, at[3] = {0.45, 0.5, 0.4};
  for (int parallel = 0; parallel < 2; ++parallel) {
    const phx_view view = view_along(dir, at, parallel, 4);
    const double half = parallel ? view.parallel_scale : view.tan_half_angle;
    centre_sample *smp[2] = {NULL, NULL};
    size_t ns[2] = {0, 0};
    int64_t nv[2];
    phx_stats st[2];
    for (int m = 0; m < 2; ++m) {
      phx_frame_desc fd;
      memset(&fd, 0, sizeof fd);
      fd.threads = 2;
      fd.window[0] = fd.window[2] = -half;
      fd.window[1] = fd.window[3] = half;
      fd.width = fd.height = parallel ? 20 : 24; /* cells about a pixel wide */
      fd.point_scalars = scal;
      fd.no_centre_cells = m;
      const phx_gpu_vertex *v = NULL;
      memset(&st[m], 0, sizeof st[m]);
      nv[m] = phx_frame_build(&v, &st[m], f[m], &b, 1, &view, &fd);
      CHECK(nv[m] > 0 && nv[m] % 3 == 0, "%lld vertices", (long long)nv[m]);
      if (nv[m] <= 0) continue;
      smp[m] = frame_samples(&ns[m], v, nv[m], fd.width, fd.height, fd.window, !parallel);
      CHECK(smp[m] != NULL, "no centre on a triangle's edge");
    }
    printf("  %s: %llu (and %llu) of %lld cells by their centres; %lld and %lld vertices\n",
           parallel ? "parallel" : "perspective", (unsigned long long)st[0].centre_cells,
           (unsigned long long)st[1].centre_cells, (long long)ncells, (long long)nv[0],
           (long long)nv[1]);
    CHECK(st[0].centre_cells > (uint64_t)ncells / 2 && st[1].centre_cells == 0 &&
              phx_stats_total(&st[0]) == phx_stats_total(&st[1]) &&
              phx_stats_total(&st[0]) == (uint64_t)ncells,
          "%s: %llu centre cells, every cell counted once", parallel ? "parallel" : "perspective",
          (unsigned long long)st[0].centre_cells);
    int same = smp[0] && smp[1] && ns[0] == ns[1] && ns[0] > 0;
    double worst[4] = {0, 0, 0, 0};
    for (size_t k = 0; same && k < ns[0]; ++k) {
      const centre_sample *x = &smp[0][k], *y = &smp[1][k];
      same &= x->pixel == y->pixel && x->cell == y->cell;
      for (int u = 0; u < 4; ++u)
        worst[u] = fmax(worst[u], fabs(x->v[u] - y->v[u]) / fmax(fabs(y->v[u]), 1e-3));
    }
    /* No centre twice for one cell. */
    for (size_t k = 1; same && k < ns[0]; ++k)
      same &= smp[0][k].pixel != smp[0][k - 1].pixel || smp[0][k].cell != smp[0][k - 1].cell;
    printf("  %s: %zu and %zu centre samples; largest relative differences front %.3g, "
           "thickness %.3g, scalars %.3g %.3g\n",
           parallel ? "parallel" : "perspective", ns[0], ns[1], worst[0], worst[1], worst[2],
           worst[3]);
    CHECK(same, "%s: the same centres, each once a cell", parallel ? "parallel" : "perspective");
    CHECK(worst[0] <= 1e-5 && worst[1] <= 1e-4 && worst[2] <= 1e-5 && worst[3] <= 1e-5,
          "%s: values as the fans' (front %g, thickness %g, scalars %g %g)",
          parallel ? "parallel" : "perspective", worst[0], worst[1], worst[2], worst[3]);
    free(smp[0]);
    free(smp[1]);
  }
  phx_frame_destroy(f[0]);
  phx_frame_destroy(f[1]);
  free(scal);
  free(xyz);
}

/* Centres on edges, decided exactly: a lattice of 8^3 parallelepipeds seen along -z in
 * parallel, its points on pixel centres (the projection of (i, j, k) is (i + j / 2, j)
 * minus 4, pixel centres at the integers), so that most centres lie on a cell's projected
 * edges or corners, where the filter cannot decide and the exact stage must, and the
 * top-left rule must give each to one column. The cells are drawn by their centres and
 * summed (phx_frame_desc.sum_kappa, kappa = 1): every ray through the lattice's interior
 * crosses 8 cells of depth 1 (the k edges run along the view), so its sum is 8, exactly;
 * one on the silhouette's boundary 0 or 8; one outside 0. With the z of each point
 * sheared by i / 4 (front and back faces oblique to the view), the same. */
static void test_centres_on_edges(void) {
  enum { N = 9, W = 15 }; /* points a side; the image, W x W */
  static double xyz[3 * N * N * N];
  static float kappa[(N - 1) * (N - 1) * (N - 1)];
  for (size_t c = 0; c < sizeof kappa / sizeof kappa[0]; ++c) kappa[c] = 1;
  for (int shear = 0; shear < 2; ++shear) {
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i) {
          double *p = xyz + 3 * (i + N * (j + N * k));
          p[0] = i + 0.5 * j;
          p[1] = j;
          p[2] = k + (shear ? 0.25 * i : 0);
        }
    phx_block b;
    memset(&b, 0, sizeof b);
    b.xyz = xyz;
    b.dims[0] = b.dims[1] = b.dims[2] = N;
    /* Looking down -z at (4 + 2, 4, 4): projected x = world x - 6, y = world y - 4. */
    const double dir[3] = {0, 0, -1}, at[3] = {6, 4, 4};
    const phx_view view = view_along(dir, at, 1, 20);
    phx_frame_desc fd;
    memset(&fd, 0, sizeof fd);
    fd.threads = 2;
    fd.window[0] = fd.window[2] = -W / 2.0; /* pixel centre c at projected c - 7 */
    fd.window[1] = fd.window[3] = W / 2.0;
    fd.width = fd.height = W;
    fd.sum_kappa = kappa;
    fd.sum_bands = 1;
    phx_frame *f = NULL;
    CHECK(phx_frame_create(&f) == PHX_OK, "frame");
    phx_stats st;
    const int64_t nv = phx_frame_build(NULL, &st, f, &b, 1, &view, &fd);
    uint64_t summed = 0;
    const float *sum = phx_frame_sums(f, &summed);
    CHECK(nv == 0 && st.centre_cells == (uint64_t)(N - 1) * (N - 1) * (N - 1) && sum,
          "shear %d: every cell drawn by its centres (%llu), no triangles (%lld)", shear,
          (unsigned long long)st.centre_cells, (long long)nv);
    int bad = 0, inside = 0;
    for (int r = 0; r < W && sum; ++r)
      for (int c = 0; c < W; ++c) {
        /* Row 0 at the top: pixel centre (c + 1/2, W - r - 1/2), projected (c - 7, 7 - r),
         * world (c - 1, 11 - r): in the lattice for 0 <= y <= 8, y / 2 <= x <= 8 + y / 2. */
        const double x = c - 1, y = 11 - r, v = sum[r * W + c];
        const int in = y > 0 && y < 8 && x > y / 2 && x < 8 + y / 2;
        const int edge = !in && y >= 0 && y <= 8 && x >= y / 2 && x <= 8 + y / 2;
        inside += in;
        if (in ? v != 8 : edge ? v != 0 && v != 8 : v != 0) {
          if (bad++ < 5)
            printf("  shear %d: centre (%g, %g) %s sums %.9g\n", shear, x, y,
                   in ? "inside" : edge ? "on the boundary" : "outside", v);
        }
      }
    /* Interior centres: 8 a row at odd y (1 to 7), 7 at even y (2 to 6). */
    CHECK(sum && !bad && inside == 4 * 8 + 3 * 7,
          "shear %d: %d centres off their exact sum (%d inside)", shear, bad, inside);
    phx_frame_destroy(f);
  }
}

/* phx_kd_regions: the boxes tile the box (their volumes add up to it and no two overlap
 * with a positive volume), each holds its share of distinct points (within 1) under
 * [lo, hi) sides, and the same points in another order give the same boxes. */
static void test_regions(void) {
  phx_rng rng;
  phx_rng_seed(&rng, 23);
  const double box[6] = {-3.0, 5.0, 0.0, 1.0, 10.0, 10.5};
  enum { N = 5000 };
  static double pts[3 * N], copy[3 * N], shuffled[3 * N];
  for (int parts = 1; parts <= 7; ++parts) {
    for (int k = 0; k < N; ++k)
      for (int a = 0; a < 3; ++a) {
        const double u = phx_rng_uniform(&rng);
        pts[3 * k + a] = box[2 * a] + u * u * (box[2 * a + 1] - box[2 * a]); /* skewed */
      }
    memcpy(copy, pts, sizeof pts);
    for (int k = 0; k < N; ++k) memcpy(shuffled + 3 * k, pts + 3 * ((k * 7919) % N), 3 * sizeof(double));
    double boxes[6 * 7], again[6 * 7];
    CHECK(phx_kd_regions(boxes, pts, N, parts, box) == PHX_OK, "%d parts", parts);
    CHECK(phx_kd_regions(again, shuffled, N, parts, box) == PHX_OK, "%d parts, shuffled", parts);
    CHECK(memcmp(boxes, again, sizeof(double) * 6 * parts) == 0,
          "%d parts: the same points in another order give the same boxes", parts);
    double volume = 0;
    for (int r = 0; r < parts; ++r) {
      const double *b = boxes + 6 * r;
      volume += (b[1] - b[0]) * (b[3] - b[2]) * (b[5] - b[4]);
      for (int a = 0; a < 3; ++a)
        CHECK(b[2 * a] >= box[2 * a] && b[2 * a + 1] <= box[2 * a + 1] && b[2 * a] < b[2 * a + 1],
              "%d parts: box %d inside the box on axis %d", parts, r, a);
      for (int q = 0; q < r; ++q) {
        const double *c = boxes + 6 * q;
        int apart = 0;
        for (int a = 0; a < 3; ++a) apart |= b[2 * a + 1] <= c[2 * a] || c[2 * a + 1] <= b[2 * a];
        CHECK(apart, "%d parts: boxes %d and %d do not overlap", parts, q, r);
      }
      int held = 0;
      for (int k = 0; k < N; ++k) {
        const double *p = copy + 3 * k;
        int in = 1;
        for (int a = 0; a < 3; ++a)
          in &= p[a] >= b[2 * a] && (p[a] < b[2 * a + 1] || b[2 * a + 1] == box[2 * a + 1]);
        held += in;
      }
      CHECK(abs(held - N / parts) <= parts, "%d parts: box %d holds %d points, its share %d",
            parts, r, held, N / parts);
    }
    const double whole = (box[1] - box[0]) * (box[3] - box[2]) * (box[5] - box[4]);
    CHECK(fabs(volume - whole) <= 1e-12 * whole, "%d parts: the boxes fill the box (%.17g of %.17g)",
          parts, volume, whole);
  }
  /* No points: the box cut by its sides' fractions. Bad arguments. */
  double boxes[6 * 4];
  CHECK(phx_kd_regions(boxes, NULL, 0, 4, box) == PHX_OK && boxes[1] == -1.0 && boxes[7] == 1.0,
        "no points: the longest side halved, twice (%g, %g)", boxes[1], boxes[7]);
  const double flat[6] = {0, 1, 0, 0, 0, 1}, nan_box[6] = {0, 1, 0, NAN, 0, 1};
  CHECK(phx_kd_regions(boxes, NULL, 0, 4, flat) == PHX_E_INVALID, "a flat box");
  CHECK(phx_kd_regions(boxes, NULL, 0, 4, nan_box) == PHX_E_INVALID, "a NaN side");
  CHECK(phx_kd_regions(boxes, NULL, 0, 0, box) == PHX_E_INVALID, "0 parts");
  double bad[3] = {0, INFINITY, 0};
  CHECK(phx_kd_regions(boxes, bad, 1, 2, box) == PHX_E_INVALID, "a point at infinity");
}

/* The covers of cells across a perspective eye's plane (phx_batch_desc.eye_plane): on
 * random cells straddling the plane at random offsets, every ray from the eye through the
 * window that meets one of the cell's face triangles (either diagonal of each face: both
 * face models) passes through the cover's rectangle, and a cell with no cover meets no
 * such ray. Rays are tested against the triangles in double with a small inflation, so a
 * grazing ray counts as a hit (the stricter test). The covers also stay short of the whole
 * window for cells beside the eye, which is what makes a camera inside a large grid cheap.
 * (Taking only the cell's 12 edges' crossings, not every front-to-behind chord's, missed
 * rays through the faces' diagonals: 31 of 30862 here.) */
typedef struct cover_sink {
  int covers;
  double rect[4];
} cover_sink;

static void take_cover(void *user, int thread, int64_t cell, phx_case kase, const phx_fans *f) {
  (void)thread;
  (void)cell;
  (void)kase;
  cover_sink *c = (cover_sink *)user;
  if (!f->window) return;
  ++c->covers;
  c->rect[0] = c->rect[2] = HUGE_VAL;
  c->rect[1] = c->rect[3] = -HUGE_VAL;
  for (int v = 0; v < f->nvert; ++v) {
    c->rect[0] = fmin(c->rect[0], f->vert[v].x);
    c->rect[1] = fmax(c->rect[1], f->vert[v].x);
    c->rect[2] = fmin(c->rect[2], f->vert[v].y);
    c->rect[3] = fmax(c->rect[3], f->vert[v].y);
  }
}

/* Whether the ray o + t d, t > 0, meets triangle abc (barycentrics inflated by 1e-9). */
static int ray_meets(const double o[3], const double d[3], const double *a, const double *b,
                     const double *c) {
  double e1[3], e2[3], p[3], q[3], t[3];
  for (int k = 0; k < 3; ++k) e1[k] = b[k] - a[k], e2[k] = c[k] - a[k], t[k] = o[k] - a[k];
  p[0] = d[1] * e2[2] - d[2] * e2[1];
  p[1] = d[2] * e2[0] - d[0] * e2[2];
  p[2] = d[0] * e2[1] - d[1] * e2[0];
  const double det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
  if (det == 0) return 0;
  const double u = (t[0] * p[0] + t[1] * p[1] + t[2] * p[2]) / det;
  q[0] = t[1] * e1[2] - t[2] * e1[1];
  q[1] = t[2] * e1[0] - t[0] * e1[2];
  q[2] = t[0] * e1[1] - t[1] * e1[0];
  const double v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det;
  const double s = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det;
  const double tol = 1e-9;
  return u >= -tol && v >= -tol && u + v <= 1 + tol && s > 0;
}

static void test_eyeplane(void) {
  static const int faces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                  {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  static const double corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                      {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  phx_camera_desc cam;
  memset(&cam, 0, sizeof cam);
  cam.focal_point[2] = 1;
  cam.view_up[1] = 1;
  cam.view_angle = 60;
  phx_view view;
  CHECK(phx_view_init(&view, &cam) == PHX_OK, "the camera");
  const double h = view.tan_half_angle;
  phx_rng rng;
  phx_rng_seed(&rng, 41);
  int cells = 0, covered = 0, whole = 0, hits = 0, outside = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    double xyz[8][3], lo = HUGE_VAL, hi = -HUGE_VAL;
    const double size = 0.2 + phx_rng_uniform(&rng);
    const double at[3] = {6 * phx_rng_uniform(&rng) - 3, 6 * phx_rng_uniform(&rng) - 3,
                          -size * phx_rng_uniform(&rng)};
    for (int v = 0; v < 8; ++v)
      for (int a = 0; a < 3; ++a) {
        xyz[v][a] = at[a] + size * (corner[v][a] + 0.15 * phx_rng_normal(&rng));
        if (a == 2) lo = fmin(lo, xyz[v][a]), hi = fmax(hi, xyz[v][a]);
      }
    if (!(lo < 0 && hi > 0)) continue; /* across the eye's plane only */
    ++cells;
    phx_batch_desc bd;
    memset(&bd, 0, sizeof bd);
    bd.emit = 1;
    bd.eye_plane = 1;
    bd.window[0] = bd.window[2] = -h;
    bd.window[1] = bd.window[3] = h;
    cover_sink cs = {0, {0, 0, 0, 0}};
    bd.sink = take_cover;
    bd.sink_user = &cs;
    phx_stats st;
    memset(&st, 0, sizeof st);
    /* A one-cell block (the covers are a block's: its points' flags say which are in
     * front), points i fastest. */
    double pts[8][3];
    for (int v = 0; v < 8; ++v)
      memcpy(pts[(int)corner[v][0] + 2 * (int)corner[v][1] + 4 * (int)corner[v][2]], xyz[v],
             sizeof pts[0]);
    const phx_block blk = {&pts[0][0], {2, 2, 2}, 0};
    CHECK(phx_classify_block(&st, &blk, &view, &bd) == PHX_OK, "classify");
    covered += cs.covers > 0;
    whole += cs.covers > 0 && cs.rect[0] <= -h && cs.rect[1] >= h && cs.rect[2] <= -h &&
             cs.rect[3] >= h;
    for (int r = 0; r < 400; ++r) {
      const double x = h * (2 * phx_rng_uniform(&rng) - 1), y = h * (2 * phx_rng_uniform(&rng) - 1);
      /* The ray through projected (x, y): x right + y up + forward. */
      double o[3] = {0, 0, 0}, d[3];
      for (int a = 0; a < 3; ++a) d[a] = x * view.right[a] + y * view.up[a] + view.forward[a];
      int meets = 0;
      for (int f = 0; f < 6 && !meets; ++f)
        for (int diag = 0; diag < 2 && !meets; ++diag) {
          const int *q = faces[f];
          meets = diag ? ray_meets(o, d, xyz[q[0]], xyz[q[1]], xyz[q[2]]) ||
                             ray_meets(o, d, xyz[q[0]], xyz[q[2]], xyz[q[3]])
                       : ray_meets(o, d, xyz[q[1]], xyz[q[2]], xyz[q[3]]) ||
                             ray_meets(o, d, xyz[q[1]], xyz[q[3]], xyz[q[0]]);
        }
      if (!meets) continue;
      ++hits;
      const int out = !(cs.covers > 0 && x >= cs.rect[0] && x <= cs.rect[1] &&
                        y >= cs.rect[2] && y <= cs.rect[3]);
      outside += out;
    }
  }
  printf("  %d cells across the eye's plane: %d covers (%d of the whole window), %d rays "
         "meeting a cell, %d outside its cover\n", cells, covered, whole, hits, outside);
  CHECK(cells > 1000 && hits > 1000, "enough cells (%d) and hits (%d)", cells, hits);
  CHECK(outside == 0, "%d rays meet a cell outside its cover", outside);
  CHECK(4 * whole < cells, "cells beside the eye cover less than the window (%d of %d whole)",
        whole, cells);
}

int main(int argc, char **argv) {
  const char *only = NULL;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--cells") == 0 && i + 1 < argc) cells_per_mode = atol(argv[++i]);
    else if (strcmp(argv[i], "--data") == 0 && i + 1 < argc) data_dir = argv[++i];
    else only = argv[i];
  }
  const check_section sections[] = {
      {"predicates", test_predicates}, {"random", test_random},   {"cases", test_cases},
      {"extremes", test_extremes},     {"views", test_views},     {"tets", test_tets},
      {"badinput", test_badinput},     {"batch", test_batch},     {"filters", test_filters},
      {"counts", test_counts},         {"auto", test_auto},
      {"frame", test_frame},           {"centres", test_centres},
      {"centre_ties", test_centres_on_edges},
      {"regions", test_regions},
      {"eyeplane", test_eyeplane}};
  return check_run(sections, (int)(sizeof sections / sizeof sections[0]), only);
}
