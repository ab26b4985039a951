/*
 * test_ref.c - the accuracy references against closed forms: the CPU reference ray
 * caster (raycast.c) on the built-in grids (gen.c). One plain executable; checks stay on
 * in every build type. Usage:
 *   test_ref [section] [--quick]
 * with section one of chord, slabs, faces, multiblock, degenerate, eye, tf, badinput
 * (default: all). --quick uses smaller grids and images (for the sanitizer builds).
 */
#include "check.h"
#include "phx_ref.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static int quick = 0;

/* ---------------------------------------------------------------- helpers */

typedef struct cam {
  double at[3], dir[3];
  int parallel;
  double scale; /* parallel scale, or view angle in degrees */
  double dist;
  const char *what;
} cam;

static phx_view make_view(const cam *c) {
  phx_camera_desc d;
  memset(&d, 0, sizeof d);
  const double n = sqrt(c->dir[0] * c->dir[0] + c->dir[1] * c->dir[1] + c->dir[2] * c->dir[2]);
  for (int a = 0; a < 3; ++a) {
    d.focal_point[a] = c->at[a];
    d.position[a] = c->at[a] - c->dist * c->dir[a] / n;
  }
  d.view_up[fabs(c->dir[1] / n) > 0.9 ? 2 : 1] = 1;
  d.parallel = c->parallel;
  if (c->parallel)
    d.parallel_scale = c->scale;
  else
    d.view_angle = c->scale;
  phx_view v;
  memset(&v, 0, sizeof v);
  CHECK(phx_view_init(&v, &d) == PHX_OK, "view init (%s)", c->what);
  return v;
}

/* The test's own reading of the camera convention (vtkCamera): pixel centres, column i
 * from the left, row j from the top, half-height parallel scale, vertical view angle. */
static void own_ray(double o[3], double d[3], const phx_view *v, int W, int H, int i, int j) {
  const double aspect = (double)W / H;
  const double x = ((i + 0.5) / W * 2 - 1) * aspect, y = 1 - (j + 0.5) / H * 2;
  double n = 0;
  for (int a = 0; a < 3; ++a) {
    if (v->parallel) {
      o[a] = v->eye[a] + v->parallel_scale * (x * v->right[a] + y * v->up[a]);
      d[a] = v->forward[a];
    } else {
      o[a] = v->eye[a];
      d[a] = v->forward[a] + v->tan_half_angle * (x * v->right[a] + y * v->up[a]);
    }
    n += d[a] * d[a];
  }
  for (int a = 0; a < 3; ++a) d[a] /= sqrt(n);
}

/*
 * Closed-form chord of the half-line o + t d (t >= 0, |d| = 1) through the box [lo, hi]
 * by slab intersection: writes the entry and exit distances and returns the length (0
 * for a miss). *ambiguous is set when the ray lies in one of the box's face planes (its
 * chord is then 0 or the closed box's chord, both right).
 */
static double chord_box(double *tn, double *tf, int *ambiguous, const double o[3],
                        const double d[3], const double lo[3], const double hi[3]) {
  double a = 0, b = HUGE_VAL;
  *ambiguous = 0;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0) {
      if (o[k] == lo[k] || o[k] == hi[k]) *ambiguous = 1;
      if (o[k] < lo[k] || o[k] > hi[k]) return *tn = *tf = 0;
      continue;
    }
    double t1 = (lo[k] - o[k]) / d[k], t2 = (hi[k] - o[k]) / d[k];
    if (t1 > t2) {
      const double x = t1;
      t1 = t2;
      t2 = x;
    }
    if (t1 > a) a = t1;
    if (t2 < b) b = t2;
  }
  if (b <= a) return *tn = *tf = 0;
  *tn = a;
  *tf = b;
  return b - a;
}

static const double unit_lo[3] = {0, 0, 0}, unit_hi[3] = {1, 1, 1};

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

static phx_gen_grid gen(const char *spec) {
  phx_gen_grid g;
  char err[200];
  const int s = phx_gen_parse(&g, err, sizeof err, spec);
  CHECK(s == PHX_OK, "%s: %s", spec, err);
  return g;
}

/* Renders W x H; returns a malloc'd image (NULL on failure). */
static double *render(const phx_raycast_scene *sc, int nbands, const phx_view *v, int W, int H,
                      phx_face_model model, phx_raycast_quantity q, int threads,
                      phx_raycast_stats *st) {
  const size_t n = (size_t)W * H * nbands;
  double *img = malloc(n * sizeof *img);
  phx_raycast_desc d;
  memset(&d, 0, sizeof d);
  d.width = W;
  d.height = H;
  d.face_model = model;
  d.quantity = q;
  d.threads = threads;
  phx_raycast_stats local;
  const int r = phx_raycast_image(img, n, st ? st : &local, sc, v, &d);
  CHECK(r == (int)n, "render returned %d", r);
  if (r != (int)n) {
    free(img);
    return NULL;
  }
  return img;
}

static const char *model_name(phx_face_model m) {
  return m == PHX_FACE_BILINEAR ? "bilinear" : "triangles";
}

/* ------------------------------------------------------------------ chord */

/* Every corner of every cell sees its three edges right-handed. */
static int jacobians_positive(const phx_gen_grid *g) {
  static const int nb[8][3] = {{1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7},
                               {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}};
  const int64_t *dm = g->block.dims;
  for (int64_t k = 0; k + 1 < dm[2]; ++k)
    for (int64_t j = 0; j + 1 < dm[1]; ++j)
      for (int64_t i = 0; i + 1 < dm[0]; ++i) {
        double p[8][3];
        phx_block_cell(p, NULL, &g->block, i, j, k);
        for (int v = 0; v < 8; ++v) {
          double e[3][3];
          for (int m = 0; m < 3; ++m)
            for (int a = 0; a < 3; ++a) e[m][a] = p[nb[v][m]][a] - p[v][a];
          const double det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                             e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                             e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
          if (!(det > 0)) return 0;
        }
      }
  return 1;
}

/* Checks optical depth = kappa x chord for every pixel of one camera; returns the worst
 * relative error (chords >= 1e-3) and absolute length error (shorter chords). */
static void chord_camera(double *worst_rel, double *worst_abs, const phx_gen_grid *g,
                         const phx_raycast_scene *sc, const cam *c, int W, int H,
                         phx_face_model model) {
  const phx_view v = make_view(c);
  phx_raycast_stats st;
  double *img = render(sc, g->nbands, &v, W, H, model, PHX_QUANTITY_OPTICAL_DEPTH, 2, &st);
  if (!img) return;
  CHECK(st.broken_walks == 0 && st.long_walks == 0 && st.rays == (uint64_t)W * H,
        "%s %s: %llu broken and %llu long walks on a valid grid", c->what, model_name(model),
        (unsigned long long)st.broken_walks, (unsigned long long)st.long_walks);
  int bad = 0;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      double o[3], d[3], lo[3], ld[3], tn, tf;
      int amb;
      own_ray(o, d, &v, W, H, i, j);
      phx_raycast_pixel_ray(lo, ld, &v, W, H, i, j);
      for (int a = 0; a < 3; ++a)
        if (fabs(lo[a] - o[a]) > 1e-14 || fabs(ld[a] - d[a]) > 1e-14) ++bad;
      const double chord = chord_box(&tn, &tf, &amb, o, d, unit_lo, unit_hi);
      for (int b = 0; b < g->nbands; ++b) {
        const double kap = g->kappa[b], tau = img[((size_t)j * W + i) * g->nbands + b];
        if (amb) {
          /* In a face plane: the closed box's chord or nothing. */
          const double in[3] = {-1e-300, -1e-300, -1e-300}, ih[3] = {1, 1, 1};
          double a2, b2;
          int amb2;
          double lo2[3], hi2[3];
          for (int a = 0; a < 3; ++a) {
            lo2[a] = in[a];
            hi2[a] = ih[a] * (1 + 1e-15);
          }
          const double closed = chord_box(&a2, &b2, &amb2, o, d, lo2, hi2);
          CHECK(fabs(tau) <= 1e-12 || fabs(tau - kap * closed) <= 1e-9 * kap * (closed + 1e-3),
                "%s %s pixel (%d,%d) in a face plane: tau %.17g, chord 0 or %.17g", c->what,
                model_name(model), i, j, tau, closed);
          continue;
        }
        const double err = fabs(tau - kap * chord) / kap;
        if (chord >= 1e-3) {
          if (err / chord > *worst_rel) *worst_rel = err / chord;
          CHECK(err <= 1e-9 * chord, "%s %s pixel (%d,%d) band %d: tau %.17g, kappa*chord %.17g",
                c->what, model_name(model), i, j, b, tau, kap * chord);
        } else {
          if (err > *worst_abs) *worst_abs = err;
          CHECK(err <= 1e-12, "%s %s pixel (%d,%d) band %d: tau %.17g, kappa*chord %.17g", c->what,
                model_name(model), i, j, b, tau, kap * chord);
        }
      }
    }
  CHECK(bad == 0, "%s: phx_raycast_pixel_ray differs from the vtkCamera convention (%d)", c->what,
        bad);
  free(img);
}

static void chord_grid(const char *spec, int W);
static void lattice_edges(void);

static void test_chord(void) {
  const int W = quick ? 21 : 63;
  const char *specs[] = {quick ? "gen:warpedbox?n=5&kappa=2.5&bands=2"
                               : "gen:warpedbox?n=10&kappa=2.5&bands=2",
                         "gen:warpedbox?n=6&amp=-0.3&kappa=2.5&bands=2",
                         "gen:warpedbox?n=3&amp=0.3&kappa=2.5&bands=2"};
  phx_gen_grid g8 = gen("gen:warpedbox?n=8");
  CHECK(g8.xyz && jacobians_positive(&g8), "warpedbox n=8 default amp: non-positive Jacobian");
  phx_gen_free(&g8);
  for (int sp = 0; sp < 3; ++sp) chord_grid(specs[sp], W);
  lattice_edges();
}

static void chord_grid(const char *spec, int W) {
  phx_gen_grid g = gen(spec);
  if (!g.xyz) return;
  const int64_t n = g.block.dims[0] - 1;
  CHECK(jacobians_positive(&g), "%s has a cell with a non-positive Jacobian", spec);
  /* Boundary points stay exactly on the cube's faces. */
  int off = 0;
  for (int64_t p = 0; p < g.npoints; ++p) {
    const int64_t ijk[3] = {p % (n + 1), (p / (n + 1)) % (n + 1), p / ((n + 1) * (n + 1))};
    for (int a = 0; a < 3; ++a)
      if ((ijk[a] == 0 && g.xyz[3 * p + a] != 0) || (ijk[a] == n && g.xyz[3 * p + a] != 1)) ++off;
  }
  CHECK(off == 0, "%d boundary coordinates off the cube", off);
  phx_raycast_scene *sc = scene_of(&g);
  if (!sc) return;
  /* Odd image sizes put the centre ray exactly along forward, through `at`. */
  const cam cams[] = {
      {{0.5, 0.5, 0.5}, {0.3, -0.2, -1}, 1, 1.0, 3, "oblique parallel"},
      {{0.5, 0.5, 0.5}, {0.3, -0.2, -1}, 0, 40, 3, "oblique perspective"},
      {{0, 0, 0}, {1, 1, 1}, 1, 0.9, 3, "parallel through corner 0 and corner 6"},
      {{0, 0, 0}, {1, 1, 1}, 0, 50, 4, "perspective through corner 0 and corner 6"},
      {{0.5, 0, 0}, {0, 1, 1}, 1, 0.9, 3, "parallel through two opposite edges"},
      {{0.5, 0, 0}, {0, 1, 1}, 0, 50, 4, "perspective through two opposite edges"},
      {{1, 0, 0}, {1, 1, 1}, 1, 0.7, 3, "parallel grazing corner 1"},
      {{1, 0, 0}, {1, 2, 0.5}, 0, 60, 3, "perspective grazing corner 1"},
      {{0.5, 0.5, 0.5}, {0, 0, -1}, 1, 0.8, 3, "parallel along -z"},
      {{0.9, 0.7, 0.2}, {0.4, 0.25, -0.35}, 0, 60, 0.5, "perspective eye inside the cube"},
  };
  double worst_rel = 0, worst_abs = 0;
  for (int m = 0; m < 2; ++m)
    for (size_t c = 0; c < sizeof cams / sizeof cams[0]; ++c)
      chord_camera(&worst_rel, &worst_abs, &g, sc, &cams[c], W, W, (phx_face_model)m);
  /* The centre rays through corners and edges: chord sqrt(3), sqrt(2), 0. */
  for (int m = 0; m < 2; ++m) {
    const double want[] = {sqrt(3.0), sqrt(3.0), sqrt(2.0), sqrt(2.0), 0, 0};
    for (int c = 2; c < 8; ++c) {
      const phx_view v = make_view(&cams[c]);
      double *img = render(sc, 2, &v, W, W, (phx_face_model)m, PHX_QUANTITY_OPTICAL_DEPTH, 1, NULL);
      if (!img) continue;
      const double tau = img[((size_t)(W / 2) * W + W / 2) * 2];
      CHECK(fabs(tau - 2.5 * want[c - 2]) <= 1e-9 * 2.5 * (want[c - 2] + 1e-3),
            "%s %s centre ray: tau %.17g, want %.17g", cams[c].what, model_name((phx_face_model)m),
            tau, 2.5 * want[c - 2]);
      free(img);
    }
  }
  printf("  %s: optical depth vs kappa x chord, %d cameras x 2 face models, %dx%d: worst "
         "relative error %.3g (chords >= 1e-3), worst length error %.3g (shorter)\n",
         spec, (int)(sizeof cams / sizeof cams[0]), W, W, worst_rel, worst_abs);
  /* Threads change nothing, bit for bit. */
  {
    const phx_view v = make_view(&cams[1]);
    double *a = render(sc, 2, &v, 33, 17, PHX_FACE_BILINEAR, PHX_QUANTITY_RADIANCE, 1, NULL);
    double *b = render(sc, 2, &v, 33, 17, PHX_FACE_BILINEAR, PHX_QUANTITY_RADIANCE, 3, NULL);
    CHECK(a && b && memcmp(a, b, 33 * 17 * 2 * sizeof *a) == 0, "1 and 3 threads differ");
    free(a);
    free(b);
  }
  phx_raycast_scene_destroy(sc);
  phx_gen_free(&g);
}

static void lattice_edges(void) {
  phx_raycast_scene *sc;
  /* The undisplaced lattice seen along -z with pixel centres at multiples of 1/16: rays
   * run exactly along interior edges (ties of the exact predicates) and in the faces. */
  phx_gen_grid l = gen("gen:warpedbox?amp=0&n=8");
  sc = l.xyz ? scene_of(&l) : NULL;
  if (sc) {
    const cam c = {{0.5, 0.5, 0.5}, {0, 0, -1}, 1, 17.0 / 32.0, 3, "lattice along -z"};
    const cam c2 = {{0.5, 0.5, 0.5}, {1, 1, 0}, 1, 17.0 / 32.0, 3, "lattice along (1,1,0)"};
    double wr = 0, wa = 0;
    for (int m = 0; m < 2; ++m) {
      chord_camera(&wr, &wa, &l, sc, &c, 17, 17, (phx_face_model)m);
      chord_camera(&wr, &wa, &l, sc, &c2, 17, 17, (phx_face_model)m);
    }
    printf("  lattice with rays along edges: worst relative error %.3g, length error %.3g\n", wr,
           wa);
    phx_raycast_scene_destroy(sc);
  }
  phx_gen_free(&l);
}

/* ------------------------------------------------------------------ slabs */

/* Closed form of the two slabs in order along the ray, for one band. */
static double slabs_closed(const double o[3], const double d[3], const double k[2],
                           const double e[2]) {
  double tn, tf;
  int amb;
  if (chord_box(&tn, &tf, &amb, o, d, unit_lo, unit_hi) <= 0) return 0;
  double tm = d[2] != 0 ? (0.5 - o[2]) / d[2] : tf;
  if (tm < tn) tm = tn;
  if (tm > tf) tm = tf;
  const double parts[2][2] = {{tn, tm}, {tm, tf}};
  double L = 0, T = 1; /* front to back */
  for (int p = 0; p < 2; ++p) {
    const double l = parts[p][1] - parts[p][0];
    if (!(l > 0)) continue;
    const double zmid = o[2] + 0.5 * (parts[p][0] + parts[p][1]) * d[2];
    const int s = zmid > 0.5;
    const double S = k[s] > 0 ? e[s] / k[s] * (1 - exp(-k[s] * l)) : e[s] * l;
    L += T * S;
    T *= exp(-k[s] * l);
  }
  return L;
}

static void slabs_compare(double *worst, const phx_gen_grid *g, const phx_raycast_scene *sc,
                          const cam *c, int W, phx_face_model model, double *centre) {
  const int nb = g->nbands;
  const int64_t last = g->ncells - 1;
  const phx_view v = make_view(c);
  double *img = render(sc, nb, &v, W, W, model, PHX_QUANTITY_RADIANCE, 2, NULL);
  if (!img) return;
  for (int j = 0; j < W; ++j)
    for (int i = 0; i < W; ++i) {
      double o[3], d[3];
      own_ray(o, d, &v, W, W, i, j);
      for (int b = 0; b < nb; ++b) {
        const double k[2] = {g->kappa[b], g->kappa[last * nb + b]};
        const double e[2] = {g->emission[b], g->emission[last * nb + b]};
        const double want = slabs_closed(o, d, k, e);
        const double got = img[((size_t)j * W + i) * nb + b];
        const double err = fabs(got - want) / (fabs(want) > 1 ? fabs(want) : 1);
        if (err > *worst) *worst = err;
        CHECK(err <= 1e-12, "%s %s pixel (%d,%d) band %d: radiance %.17g, closed form %.17g",
              c->what, model_name(model), i, j, b, got, want);
      }
    }
  if (centre) *centre = img[((size_t)(W / 2) * W + W / 2) * nb];
  free(img);
}

static void test_slabs(void) {
  const int W = quick ? 15 : 31;
  const char *specs[] = {"gen:slabs?n=3&nz=2&bands=2", "gen:slabs?kappa1=0&emission0=1.5"};
  for (int sp = 0; sp < 2; ++sp) {
    phx_gen_grid g = gen(specs[sp]);
    if (!g.xyz) continue;
    phx_raycast_scene *sc = scene_of(&g);
    if (!sc) {
      phx_gen_free(&g);
      continue;
    }
    const cam cams[] = {
        {{0.5, 0.5, 0.5}, {0.3, 0.2, -1}, 1, 0.9, 3, "from above, parallel"},
        {{0.5, 0.5, 0.5}, {0.3, 0.2, 1}, 1, 0.9, 3, "from below, parallel"},
        {{0.5, 0.5, 0.5}, {0.3, 0.2, -1}, 0, 40, 3, "from above, perspective"},
        {{0.5, 0.5, 0.5}, {0.3, 0.2, 1}, 0, 40, 3, "from below, perspective"},
        {{0.5, 0.5, 0.5}, {1, 0.2, 0.35}, 1, 0.9, 3, "from the side, rising"},
    };
    double worst = 0;
    for (int m = 0; m < 2; ++m) {
      double above = 0, below = 0;
      for (size_t c = 0; c < sizeof cams / sizeof cams[0]; ++c)
        slabs_compare(&worst, &g, sc, &cams[c], W, (phx_face_model)m,
                      c == 0   ? &above
                      : c == 1 ? &below
                               : NULL);
      CHECK(fabs(above - below) > 1e-2, "%s: the two sides agree (%g, %g): order ignored?",
            specs[sp], above, below);
      if (m == 0)
        printf("  %s: centre radiance from above %.15g, from below %.15g\n", specs[sp], above,
               below);
    }
    printf("  %s: worst relative error vs the closed form %.3g (5 cameras x 2 models)\n", specs[sp],
           worst);
    phx_raycast_scene_destroy(sc);
    phx_gen_free(&g);
  }
}

/* ------------------------------------------------------- transfer functions */

/* The tf tests' linear point field s(p) = 0.2 + 0.6 x + 0.3 y - 0.2 z: 0 to 1.1 on the
 * unit cube. A trilinear cell reproduces a linear field exactly, however it is warped, so
 * s along a ray is known in closed form. */
static const double tf_coef[4] = {0.2, 0.6, 0.3, -0.2};
#define TF_SMAX 1.1
#define TF_AMAX 0.9
#define TF_UNIT 0.25

static double tf_field(const double p[3]) {
  return tf_coef[0] + tf_coef[1] * p[0] + tf_coef[2] * p[1] + tf_coef[3] * p[2];
}

/* The test's own reading of the opacity ramp alpha = a s (a = TF_AMAX / TF_SMAX) as an
 * extinction, kappa = -log(1 - a s) / u, and its antiderivative in s. */
static double tf_kappa(double s) { return -log1p(-(TF_AMAX / TF_SMAX) * s) / TF_UNIT; }
static double tf_kappa_int(double s) {
  const double a = TF_AMAX / TF_SMAX, q = 1 - a * s;
  return -q * (1 - log(q)) / a / TF_UNIT;
}

/* Optical depth from the entry to distance t along a chord where s runs linearly s0 -> s1
 * over length L. */
static double tf_tau(double s0, double s1, double L, double t) {
  const double st = s0 + (s1 - s0) * t / L;
  if (fabs(s1 - s0) < 1e-9) return tf_kappa(0.5 * (s0 + st)) * t;
  return L / (s1 - s0) * (tf_kappa_int(st) - tf_kappa_int(s0));
}

/* Checks a tf render of the linear field on gen:warpedbox against the closed form
 * (constant colour) or a composite Simpson quadrature of the test's own (colour ramp). */
static void tf_compare(double *worst, uint64_t *samples, const phx_gen_grid *g,
                       const phx_raycast_scene *sc, const phx_tf *tf, int ramp, const cam *c,
                       int W, double tol) {
  const phx_view v = make_view(c);
  const double bg[3] = {0.05, 0.1, 0.15};
  const size_t n = (size_t)W * W * 3;
  double *img = malloc(n * sizeof *img);
  phx_raycast_desc d;
  memset(&d, 0, sizeof d);
  d.width = d.height = W;
  d.quantity = PHX_QUANTITY_RADIANCE;
  d.threads = 2;
  d.tf = tf;
  d.tf_tolerance = tol;
  for (int b = 0; b < 3; ++b) d.background[b] = bg[b];
  phx_raycast_stats st;
  const int r = phx_raycast_image(img, n, &st, sc, &v, &d);
  CHECK(r == (int)n, "tf render returned %d", r);
  CHECK(st.tf_newton_failures == 0, "%s: %llu Newton failures on a valid grid", c->what,
        (unsigned long long)st.tf_newton_failures);
  *samples += st.tf_samples;
  (void)g;
  for (int j = 0; j < W && r == (int)n; ++j)
    for (int i = 0; i < W; ++i) {
      double o[3], dir[3], tn, tf_, p0[3], p1[3];
      int amb;
      own_ray(o, dir, &v, W, W, i, j);
      const double L = chord_box(&tn, &tf_, &amb, o, dir, unit_lo, unit_hi);
      if (amb) continue;
      for (int a = 0; a < 3; ++a) {
        p0[a] = o[a] + tn * dir[a];
        p1[a] = o[a] + tf_ * dir[a];
      }
      const double s0 = tf_field(p0), s1 = tf_field(p1);
      double want[3];
      const double T = L > 0 ? exp(-tf_tau(s0, s1, L, L)) : 1;
      if (!ramp) {
        for (int b = 0; b < 3; ++b) want[b] = tf->color[1 + b] * (1 - T) + bg[b] * T;
      } else {
        /* I = int_0^L C(s) kappa(s) exp(-tau(t)) dt, Simpson with 2000 intervals. */
        const int m = 2000;
        for (int b = 0; b < 3; ++b) want[b] = bg[b] * T;
        for (int k = 0; k <= m && L > 0; ++k) {
          const double t = L * k / m, sv = s0 + (s1 - s0) * k / m;
          const double wgt = (k == 0 || k == m ? 1.0 : (k & 1) ? 4.0 : 2.0) * L / m / 3;
          const double f = sv / TF_SMAX; /* the colour ramp: node 0 at 0, node 1 at 1.1 */
          const double e = tf_kappa(sv) * exp(-tf_tau(s0, s1, L, t));
          for (int b = 0; b < 3; ++b)
            want[b] += wgt * e * (tf->color[1 + b] + f * (tf->color[5 + b] - tf->color[1 + b]));
        }
      }
      for (int b = 0; b < 3; ++b) {
        const double err = fabs(img[((size_t)j * W + i) * 3 + b] - want[b]);
        if (err > *worst) *worst = err;
        CHECK(err <= tol, "%s pixel (%d,%d) band %d: %.12g, want %.12g (tolerance %g)", c->what,
              i, j, b, img[((size_t)j * W + i) * 3 + b], want[b], tol);
      }
    }
  free(img);
}

static void test_tf(void) {
  const int W = quick ? 13 : 31;
  phx_gen_grid g = gen("gen:warpedbox?n=6&amp=0.25");
  if (!g.xyz) return;
  double *field = malloc((size_t)g.npoints * sizeof *field);
  for (int64_t p = 0; p < g.npoints; ++p) field[p] = tf_field(g.xyz + 3 * p);
  phx_raycast_block rb = {g.block, NULL, NULL, field, 0};
  phx_raycast_scene *sc = NULL;
  char err[200];
  CHECK(phx_raycast_scene_create(&sc, err, sizeof err, &rb, 1, 3) == PHX_OK, "tf scene: %s", err);
  const double opacity[4] = {0, 0, TF_SMAX, TF_AMAX};
  const double flat[4] = {0, 0.2, 0.5, 0.9};
  const double ramp[8] = {0, 1, 0.25, 0, TF_SMAX, 0, 0.5, 1};
  const phx_tf tfs[2] = {{flat, opacity, 1, 2, TF_UNIT}, {ramp, opacity, 2, 2, TF_UNIT}};
  const cam cams[] = {
      {{0.5, 0.5, 0.5}, {0.3, 0.2, -1}, 1, 0.9, 3, "tf parallel"},
      {{0.5, 0.5, 0.5}, {-0.7, 0.4, 0.3}, 0, 40, 3, "tf perspective"},
      {{0.5, 0.5, 0.5}, {1, 0, 0}, 1, 0.7, 3, "tf along x, through edges"},
  };
  for (int f = 0; f < 2 && sc; ++f)
    for (int t = 0; t < 2; ++t) {
      const double tol = t ? 1e-7 : 1e-3;
      double worst = 0;
      uint64_t samples = 0;
      for (size_t c = 0; c < sizeof cams / sizeof cams[0]; ++c)
        tf_compare(&worst, &samples, &g, sc, &tfs[f], f, &cams[c], W, tol);
      printf("  warpedbox, linear field, %s colour, tolerance %g: worst error %.3g, %.1f "
             "samples per ray\n",
             f ? "ramp" : "constant", tol, worst, (double)samples / (3.0 * W * W));
    }
  phx_raycast_scene_destroy(sc);

  /* Cell scalars are constant per cell: two slabs of scalar 0 and 1 in closed form. */
  phx_gen_grid sl = gen("gen:slabs?n=3&nz=2");
  if (sl.xyz) {
    double *cs = malloc((size_t)sl.ncells * sizeof *cs);
    const int64_t per_layer = (sl.block.dims[0] - 1) * (sl.block.dims[1] - 1);
    for (int64_t c = 0; c < sl.ncells; ++c) cs[c] = c / per_layer >= (sl.block.dims[2] - 1) / 2;
    phx_raycast_block sb = {sl.block, NULL, NULL, cs, 1};
    phx_raycast_scene *ss = NULL;
    CHECK(phx_raycast_scene_create(&ss, err, sizeof err, &sb, 1, 3) == PHX_OK, "slabs: %s", err);
    const double op2[4] = {0, 0.6, 1, 0.2};
    const double col2[8] = {0, 1, 0.5, 0, 1, 0, 0.3, 1};
    const phx_tf tf2 = {col2, op2, 2, 2, 0.3};
    const double kap[2] = {-log(1 - 0.6) / 0.3, -log(1 - 0.2) / 0.3};
    double worst = 0;
    for (int side = 0; side < 2 && ss; ++side) {
      const cam c = {{0.5, 0.5, 0.5}, {0.3, 0.2, side ? 1 : -1}, 0, 40, 3, "tf slabs"};
      const phx_view v = make_view(&c);
      double img[15 * 15 * 3];
      phx_raycast_desc d;
      memset(&d, 0, sizeof d);
      d.width = d.height = 15;
      d.quantity = PHX_QUANTITY_RADIANCE;
      d.tf = &tf2;
      d.background[0] = d.background[1] = d.background[2] = 0.3;
      CHECK(phx_raycast_image(img, 15 * 15 * 3, NULL, ss, &v, &d) == 15 * 15 * 3, "tf slabs");
      for (int j = 0; j < 15; ++j)
        for (int i = 0; i < 15; ++i) {
          double o[3], dir[3];
          own_ray(o, dir, &v, 15, 15, i, j);
          const double T = 1 - slabs_closed(o, dir, kap, kap); /* emission = kappa: 1 - T */
          for (int b = 0; b < 3; ++b) {
            const double e[2] = {col2[1 + b] * kap[0], col2[5 + b] * kap[1]};
            const double want = slabs_closed(o, dir, kap, e) + 0.3 * T;
            const double er = fabs(img[(j * 15 + i) * 3 + b] - want);
            if (er > worst) worst = er;
            CHECK(er <= 1e-12, "tf slabs side %d pixel (%d,%d) band %d: %.17g, want %.17g", side,
                  i, j, b, img[(j * 15 + i) * 3 + b], want);
          }
        }
    }
    printf("  slabs, cell scalars, both sides over a background: worst error %.3g\n", worst);
    phx_raycast_scene_destroy(ss);
    free(cs);
    phx_gen_free(&sl);
  }

  /* Partial pre-integration's psi against its closed forms: equal ends give
   * (1 - e^-tau) / tau, a zero front end sqrt(pi / (2 tau)) erf(sqrt(tau / 2)). */
  double psi_worst = 0;
  for (int k = 0; k <= 40; ++k) {
    const double tau = pow(10, -3 + 0.15 * k); /* 1e-3 .. 1e3 */
    const double eq = -expm1(-tau) / tau, zf = sqrt(3.14159265358979323846 / (2 * tau)) * erf(sqrt(tau / 2));
    psi_worst = fmax(psi_worst, fabs(phx_tf_psi(tau, tau) - eq) / eq);
    psi_worst = fmax(psi_worst, fabs(phx_tf_psi(0, tau) - zf) / zf);
  }
  printf("  partial pre-integration psi vs closed forms, tau 1e-3..1e3: worst relative %.3g\n",
         psi_worst);
  CHECK(psi_worst <= 1e-6, "psi: relative error %g (the table is fp32)", psi_worst);
  /* Bad input: a NaN scalar names its point; bad functions name their node; a tf render
   * needs scalars and 3 bands. */
  field[3 + g.block.dims[0] * 2] = NAN;
  phx_raycast_scene *bad = NULL;
  CHECK(phx_raycast_scene_create(&bad, err, sizeof err, &rb, 1, 3) == PHX_E_INVALID &&
            strstr(err, "point (3, 2, 0)") && strstr(err, "nan"),
        "NaN scalar: '%s'", err);
  const double dec[4] = {1, 0, 0.5, 0.3};
  const phx_tf badtf = {flat, dec, 1, 2, 1};
  CHECK(phx_tf_check(&badtf, err, sizeof err) == PHX_E_INVALID && strstr(err, "opacity node 1"),
        "decreasing nodes: '%s'", err);
  const phx_tf badu = {flat, opacity, 1, 2, 0};
  CHECK(phx_tf_check(&badu, err, sizeof err) == PHX_E_INVALID && strstr(err, "unit distance"),
        "unit distance 0: '%s'", err);
  phx_raycast_block nos = {g.block, g.kappa, NULL, NULL, 0};
  phx_raycast_scene *sk = NULL;
  CHECK(phx_raycast_scene_create(&sk, err, sizeof err, &nos, 1, 1) == PHX_OK, "%s", err);
  double px[3];
  phx_raycast_desc d;
  memset(&d, 0, sizeof d);
  d.width = d.height = 1;
  d.quantity = PHX_QUANTITY_RADIANCE;
  d.tf = &tfs[0];
  const phx_view v = make_view(&cams[0]);
  CHECK(phx_raycast_image(px, 3, NULL, sk, &v, &d) == PHX_E_INVALID,
        "a tf render of a scene without scalars (and 1 band) must be refused");
  phx_raycast_scene_destroy(sk);
  free(field);
  phx_gen_free(&g);
}

/* ------------------------------------------------------------------ faces */

/* max |a - b| / max |a|, and the rms of a - b over max |a|. */
static double image_diff(double *rms, const double *a, const double *b, size_t n) {
  double mx = 0, md = 0, s2 = 0;
  for (size_t i = 0; i < n; ++i) {
    if (fabs(a[i]) > mx) mx = fabs(a[i]);
    const double d = fabs(a[i] - b[i]);
    if (d > md) md = d;
    s2 += d * d;
  }
  if (!(mx > 0)) mx = 1;
  if (rms) *rms = sqrt(s2 / (double)(n ? n : 1)) / mx;
  return md / mx;
}

static double models_diff(double *rms, const phx_gen_grid *g, const phx_raycast_scene *sc,
                          const cam *c, int W, phx_raycast_quantity q) {
  const phx_view v = make_view(c);
  double *a = render(sc, g->nbands, &v, W, W, PHX_FACE_BILINEAR, q, 2, NULL);
  double *b = render(sc, g->nbands, &v, W, W, PHX_FACE_TRIANGLES, q, 2, NULL);
  double r = -1;
  if (a && b) r = image_diff(rms, a, b, (size_t)W * W * g->nbands);
  free(a);
  free(b);
  return r;
}

static void test_faces(void) {
  const int W = quick ? 32 : 64;
  const cam views[] = {
      {{0.5, 0.5, 0.5}, {0.3, -0.45, -1}, 1, 1.0, 3, "oblique parallel"},
      {{0.5, 0.5, 0.5}, {-0.6, 0.3, 0.8}, 0, 45, 3, "oblique perspective"},
  };
  /* Planar faces: an affine image of the lattice, and the unwarped box. */
  phx_gen_grid g = gen(quick ? "gen:random?n=4&sigma=0&bands=2" : "gen:random?n=6&sigma=0&bands=2");
  if (g.xyz) {
    static const double M[3][3] = {{1, 0.3, 0.1}, {0.2, 1.1, -0.2}, {0.1, 0.1, 0.9}};
    for (int64_t p = 0; p < g.npoints; ++p) {
      double *x = g.xyz + 3 * p, y[3];
      for (int a = 0; a < 3; ++a) y[a] = M[a][0] * x[0] + M[a][1] * x[1] + M[a][2] * x[2] + 0.05;
      memcpy(x, y, sizeof y);
    }
    phx_raycast_scene *sc = scene_of(&g);
    for (int c = 0; sc && c < 2; ++c)
      for (int q = 0; q < 2; ++q) {
        const double d = models_diff(NULL, &g, sc, &views[c], W, (phx_raycast_quantity)q);
        printf("  affine lattice, %s, %s: bilinear vs triangles max relative difference %.3g\n",
               views[c].what, q ? "radiance" : "optical depth", d);
        CHECK(d >= 0 && d <= 1e-12, "planar faces: models differ by %g", d);
      }
    phx_raycast_scene_destroy(sc);
  }
  phx_gen_free(&g);
  g = gen("gen:warpedbox?amp=0&n=4");
  if (g.xyz) {
    phx_raycast_scene *sc = scene_of(&g);
    for (int c = 0; sc && c < 2; ++c) {
      const double d = models_diff(NULL, &g, sc, &views[c], W, PHX_QUANTITY_RADIANCE);
      CHECK(d >= 0 && d <= 1e-12, "unwarped box: models differ by %g", d);
    }
    phx_raycast_scene_destroy(sc);
  }
  phx_gen_free(&g);

  /* A perturbed lattice: curved faces everywhere, every walk still completes. */
  g = gen(quick ? "gen:random?n=8&seed=2" : "gen:random?n=16&seed=2");
  if (g.xyz) {
    phx_raycast_scene *sc = scene_of(&g);
    for (int c = 0; sc && c < 2; ++c) {
      const phx_view v = make_view(&views[c]);
      phx_raycast_stats st[2];
      double *a = render(sc, 1, &v, W, W, PHX_FACE_BILINEAR, PHX_QUANTITY_RADIANCE, 2, &st[0]);
      double *b = render(sc, 1, &v, W, W, PHX_FACE_TRIANGLES, PHX_QUANTITY_RADIANCE, 2, &st[1]);
      double rms = 0;
      const double d = a && b ? image_diff(&rms, a, b, (size_t)W * W) : -1;
      printf("  %s, %s: bilinear vs triangles radiance max %.3g, rms %.3g (of the max)\n", g.name,
             views[c].what, d, rms);
      for (int m = 0; m < 2; ++m)
        CHECK(st[m].broken_walks == 0 && st[m].long_walks == 0, "random grid: %llu broken walks",
              (unsigned long long)st[m].broken_walks);
      free(a);
      free(b);
    }
    phx_raycast_scene_destroy(sc);
  }
  phx_gen_free(&g);

  /* The twisted shell: planar at twist 0, then the face-model error grows. */
  const int S = quick ? 48 : 128;
  const double twists[] = {0, 15, 30, 60};
  printf("  gen:shell (ni=24 nj=8 nk=4) %dx%d, parallel view of the whole shell, "
         "|bilinear - triangles| / max:\n",
         S, S);
  printf("    twist  optical-depth max   rms        radiance max   rms\n");
  for (int t = 0; t < 4; ++t) {
    char spec[96];
    snprintf(spec, sizeof spec, "gen:shell?twist=%g&ni=24&nj=8&nk=4", twists[t]);
    g = gen(spec);
    if (!g.xyz) continue;
    phx_raycast_scene *sc = scene_of(&g);
    if (sc) {
      const cam c = {{0, 0.5, 0.5}, {0.35, -0.8, -0.55}, 1, 1.05, 4, "shell"};
      double rt = 0, rr = 0;
      const double dt = models_diff(&rt, &g, sc, &c, S, PHX_QUANTITY_OPTICAL_DEPTH);
      const double dr = models_diff(&rr, &g, sc, &c, S, PHX_QUANTITY_RADIANCE);
      printf("    %5g  %-18.3g  %-9.3g  %-13.3g  %.3g\n", twists[t], dt, rt, dr, rr);
      if (twists[t] == 0)
        CHECK(dt >= 0 && dt <= 1e-12 && dr <= 1e-12, "untwisted shell: models differ %g %g", dt,
              dr);
      else
        CHECK(dt > 1e-6 && dr > 1e-6, "twist %g: the face models agree (%g)", twists[t], dt);
      phx_raycast_scene_destroy(sc);
    }
    phx_gen_free(&g);
  }
}

/* ------------------------------------------------------------- multiblock */

/* Splits a generated grid at point plane k = ks into two blocks sharing that plane. */
static int split_k(phx_raycast_block rb[2], double *xyz[2], double *kap[2], double *em[2],
                   const phx_gen_grid *g, int64_t ks) {
  const int64_t nx = g->block.dims[0], ny = g->block.dims[1], nz = g->block.dims[2];
  const int64_t plane = nx * ny, cplane = (nx - 1) * (ny - 1);
  const int nb = g->nbands;
  const int64_t k0[2] = {0, ks}, k1[2] = {ks, nz - 1};
  for (int b = 0; b < 2; ++b) {
    const int64_t np = plane * (k1[b] - k0[b] + 1), nc = cplane * (k1[b] - k0[b]);
    xyz[b] = malloc((size_t)np * 3 * sizeof(double));
    kap[b] = malloc((size_t)nc * nb * sizeof(double));
    em[b] = malloc((size_t)nc * nb * sizeof(double));
    if (!xyz[b] || !kap[b] || !em[b]) return 0;
    memcpy(xyz[b], g->xyz + 3 * plane * k0[b], (size_t)np * 3 * sizeof(double));
    memcpy(kap[b], g->kappa + cplane * k0[b] * nb, (size_t)nc * nb * sizeof(double));
    memcpy(em[b], g->emission + cplane * k0[b] * nb, (size_t)nc * nb * sizeof(double));
    rb[b].block.xyz = xyz[b];
    rb[b].block.dims[0] = nx;
    rb[b].block.dims[1] = ny;
    rb[b].block.dims[2] = k1[b] - k0[b] + 1;
    rb[b].block.id_offset = b ? plane * (ks + 1) : 0;
    rb[b].kappa = kap[b];
    rb[b].emission = em[b];
  }
  return 1;
}

static void test_multiblock(void) {
  const int W = quick ? 21 : 41;
  const char *specs[] = {"gen:warpedbox?n=6&bands=2", "gen:slabs?n=3&nz=3",
                         "gen:random?n=6&seed=5"};
  const cam cams[] = {
      {{0.5, 0.5, 0.5}, {0.3, 0.2, -1}, 1, 0.9, 3, "from above"},
      {{0.5, 0.5, 0.5}, {-0.3, 0.25, 1}, 0, 45, 3, "from below"},
      {{0.5, 0.5, 0.5}, {1, 0.2, 0.1}, 1, 0.9, 3, "from the side"},
  };
  for (int sp = 0; sp < 3; ++sp) {
    phx_gen_grid g = gen(specs[sp]);
    if (!g.xyz) continue;
    phx_raycast_block rb[2];
    memset(rb, 0, sizeof rb);
    double *xyz[2] = {0, 0}, *kap[2] = {0, 0}, *em[2] = {0, 0};
    const int64_t ks = (g.block.dims[2] - 1) / 2;
    phx_raycast_scene *one = scene_of(&g), *two = NULL;
    char err[200];
    if (split_k(rb, xyz, kap, em, &g, ks))
      CHECK(phx_raycast_scene_create(&two, err, sizeof err, rb, 2, g.nbands) == PHX_OK, "%s", err);
    double worst = 0;
    for (int c = 0; one && two && c < 3; ++c) {
      const phx_view v = make_view(&cams[c]);
      for (int m = 0; m < 2; ++m)
        for (int q = 0; q < 2; ++q) {
          double *a =
              render(one, g.nbands, &v, W, W, (phx_face_model)m, (phx_raycast_quantity)q, 2, NULL);
          double *b =
              render(two, g.nbands, &v, W, W, (phx_face_model)m, (phx_raycast_quantity)q, 2, NULL);
          if (a && b) {
            const double d = image_diff(NULL, a, b, (size_t)W * W * g.nbands);
            if (d > worst) worst = d;
            CHECK(d <= 1e-12, "%s %s %s: one block vs two differ by %g", specs[sp], cams[c].what,
                  q ? "radiance" : "depth", d);
          }
          free(a);
          free(b);
        }
    }
    printf("  %s split at k=%lld into 2 blocks: worst relative difference %.3g\n", specs[sp],
           (long long)ks, worst);
    phx_raycast_scene_destroy(one);
    phx_raycast_scene_destroy(two);
    for (int b = 0; b < 2; ++b) {
      free(xyz[b]);
      free(kap[b]);
      free(em[b]);
    }
    phx_gen_free(&g);
  }
}

/* ------------------------------------------------------------- degenerate */

/*
 * A lattice whose i = 0 face is collapsed onto the line x = 0, y = 0.5: the cells at
 * i = 0 have coincident vertices (wedges). The solid is the convex hull of that line and
 * the box [1/n, 1] x [0, 1]^2, so its chord is a closed-form half-space clip.
 */
static double chord_wedge(const double o[3], const double d[3], double s) {
  /* Half-spaces n.x <= c: the box, then y - x / (2 s) <= 0.5 and -y - x / (2 s) <= -0.5. */
  const double hs[8][4] = {{-1, 0, 0, 0},         {1, 0, 0, 1},           {0, -1, 0, 0},
                           {0, 1, 0, 1},          {0, 0, -1, 0},          {0, 0, 1, 1},
                           {-0.5 / s, 1, 0, 0.5}, {-0.5 / s, -1, 0, -0.5}};
  double a = 0, b = HUGE_VAL;
  for (int h = 0; h < 8; ++h) {
    const double nd = hs[h][0] * d[0] + hs[h][1] * d[1] + hs[h][2] * d[2];
    const double no = hs[h][0] * o[0] + hs[h][1] * o[1] + hs[h][2] * o[2];
    if (nd == 0) {
      if (no > hs[h][3]) return 0;
      continue;
    }
    const double t = (hs[h][3] - no) / nd;
    if (nd > 0) {
      if (t < b) b = t;
    } else if (t > a) {
      a = t;
    }
  }
  return b > a ? b - a : 0;
}

static void broken_rays(void);

static void test_degenerate(void) {
  const int n = 4, W = quick ? 21 : 41;
  phx_gen_grid g = gen("gen:warpedbox?amp=0&n=4&kappa=1.5");
  if (!g.xyz) return;
  for (int64_t p = 0; p < g.npoints; p += n + 1) { /* i = 0 points */
    g.xyz[3 * p + 1] = 0.5;
  }
  const double s = 1.0 / n;
  /* The i = 0 cells are wedges: every one has coincident vertices. */
  double c[8][3];
  phx_block_cell(c, NULL, &g.block, 0, 1, 1);
  CHECK(memcmp(c[0], c[3], sizeof c[0]) == 0, "cell (0,1,1) is not degenerate");
  phx_raycast_scene *sc = scene_of(&g);
  if (!sc) return;
  const cam cams[] = {
      {{0.3, 0.5, 0.5}, {1, 0.15, -0.2}, 1, 0.8, 3, "into the wedge's edge"},
      {{0.3, 0.5, 0.5}, {0.7, -0.4, 0.3}, 0, 50, 3, "perspective across the wedge"},
      {{0.1, 0.5, 0.5}, {0.05, 1, 0.02}, 1, 0.6, 3, "through the wedge's slanted faces"},
  };
  double worst = 0;
  uint64_t broken = 0;
  for (int m = 0; m < 2; ++m)
    for (int k = 0; k < 3; ++k) {
      const phx_view v = make_view(&cams[k]);
      phx_raycast_stats st;
      double *img = render(sc, 1, &v, W, W, (phx_face_model)m, PHX_QUANTITY_OPTICAL_DEPTH, 2, &st);
      if (!img) continue;
      broken += st.broken_walks + st.long_walks;
      for (int j = 0; j < W; ++j)
        for (int i = 0; i < W; ++i) {
          double o[3], d[3];
          own_ray(o, d, &v, W, W, i, j);
          const double want = 1.5 * chord_wedge(o, d, s), got = img[(size_t)j * W + i];
          const double err = fabs(got - want) / (want > 1 ? want : 1);
          if (err > worst) worst = err;
          CHECK(err <= 1e-9, "%s %s pixel (%d,%d): tau %.17g, closed form %.17g", cams[k].what,
                model_name((phx_face_model)m), i, j, got, want);
        }
      free(img);
    }
  CHECK(broken == 0, "%llu walks broken on the wedge grid", (unsigned long long)broken);
  printf("  collapsed i=0 face (wedge cells): worst error vs the closed-form chord %.3g\n", worst);
  phx_raycast_scene_destroy(sc);
  phx_gen_free(&g);
  broken_rays();
}

/*
 * Tangled cells (points moved by up to a cell) break walks: broken_rays counts the rays
 * with one or more, each pixel once. Each pixel's ray is cast again alone, as the centre
 * ray of a 1 x 1 parallel view whose eye is that pixel's origin (bitwise the same ray).
 */
static void broken_rays(void) {
  const int W = quick ? 15 : 33;
  phx_gen_grid g = gen("gen:random?n=6&sigma=0.9&seed=2");
  phx_raycast_scene *sc = g.xyz ? scene_of(&g) : NULL;
  if (!sc) return;
  const cam c = {{0.5, 0.5, 0.5}, {0.3, -0.2, -1}, 1, 0.8, 3, "tangled grid"};
  const phx_view v = make_view(&c);
  phx_raycast_stats st;
  double *img = render(sc, 1, &v, W, W, PHX_FACE_BILINEAR, PHX_QUANTITY_OPTICAL_DEPTH, 3, &st);
  uint64_t alone = 0, inconsistent = 0;
  for (int j = 0; j < W; ++j)
    for (int i = 0; i < W; ++i) {
      phx_view one = v;
      double d[3];
      phx_raycast_pixel_ray(one.eye, d, &v, W, W, i, j);
      phx_raycast_stats s1;
      double px;
      phx_raycast_desc dd;
      memset(&dd, 0, sizeof dd);
      dd.width = dd.height = 1;
      CHECK(phx_raycast_image(&px, 1, &s1, sc, &one, &dd) == 1, "1x1 render");
      alone += s1.broken_rays;
      inconsistent += s1.broken_rays != (s1.broken_walks + s1.long_walks > 0);
      if (img) CHECK(px == img[(size_t)j * W + i], "pixel (%d,%d) alone differs", i, j);
    }
  CHECK(st.broken_walks > 0, "sigma 0.9 should break walks (none broke)");
  CHECK(st.broken_rays == alone && inconsistent == 0 &&
            st.broken_rays <= st.broken_walks + st.long_walks,
        "broken_rays %llu, but %llu rays broke alone (%llu inconsistent), %llu walks broke",
        (unsigned long long)st.broken_rays, (unsigned long long)alone,
        (unsigned long long)inconsistent, (unsigned long long)st.broken_walks);
  printf("  tangled grid (sigma 0.9): %llu of %llu rays broken, %llu broken walks\n",
         (unsigned long long)st.broken_rays, (unsigned long long)st.rays,
         (unsigned long long)st.broken_walks);
  free(img);
  phx_raycast_scene_destroy(sc);
  phx_gen_free(&g);
}

/* ---------------------------------------------------------------- eye */

/*
 * Eyes exactly on the grid: on a vertex (of the block boundary, or interior and shared by
 * 8 cells), on an edge, on a face, or inside a cell, where every ray starts on the cells'
 * edges and corners. The grids are lattices x = A p + b of the unit cube's n^3 cells
 * (p in [0, 1]^3; A = I, or a rotation times a shear), so the solid is the parallelepiped
 * and the chord from the eye has a closed form in p.
 */
typedef struct affine {
  double A[3][3], inv[3][3], b[3];
} affine;

static void affine_apply(double x[3], const affine *m, const double p[3]) {
  for (int a = 0; a < 3; ++a)
    x[a] = m->A[a][0] * p[0] + m->A[a][1] * p[1] + m->A[a][2] * p[2] + m->b[a];
}

/* inv = A^-1 by cofactors. */
static void affine_invert(affine *m) {
  double(*A)[3] = m->A;
  const double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                     A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                     A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
      m->inv[r][c] = (A[r1][c1] * A[r2][c2] - A[r1][c2] * A[r2][c1]) / det;
    }
}

/*
 * The chord of the half-line o + t d (t >= 0, |d| = 1) through the parallelepiped: the
 * slab test on [0, 1]^3 in p, where the ray is inv (o - b) + t inv d with the same t.
 * *closed is the chord of the closed solid when the ray runs within a face plane (to
 * 1e-12 of the lattice): the answer is then 0 or that, both right; else -1.
 */
static double chord_affine(double *closed, const affine *m, const double o[3], const double d[3]) {
  double po[3], pd[3];
  for (int a = 0; a < 3; ++a) {
    po[a] = pd[a] = 0;
    for (int c = 0; c < 3; ++c) {
      po[a] += m->inv[a][c] * (o[c] - m->b[c]);
      pd[a] += m->inv[a][c] * d[c];
    }
  }
  double lo = 0, hi = HUGE_VAL;
  int in_face = 0;
  for (int a = 0; a < 3; ++a) {
    if (fabs(pd[a]) <= 1e-12) {
      if (fabs(po[a]) <= 1e-12 || fabs(po[a] - 1) <= 1e-12) in_face = 1;
      if (po[a] < -1e-12 || po[a] > 1 + 1e-12) return *closed = -1, 0;
      continue;
    }
    double t1 = -po[a] / pd[a], t2 = (1 - po[a]) / pd[a];
    if (t1 > t2) {
      const double x = t1;
      t1 = t2;
      t2 = x;
    }
    if (t1 > lo) lo = t1;
    if (t2 < hi) hi = t2;
  }
  const double len = hi > lo ? hi - lo : 0;
  *closed = in_face ? len : -1;
  return in_face ? 0 : len;
}

/* The lattice of n^3 cells under m, kappa 1.5; the caller frees it with phx_gen_free. */
static phx_gen_grid eye_lattice(const affine *m, int n) {
  char spec[64];
  snprintf(spec, sizeof spec, "gen:warpedbox?amp=0&n=%d&kappa=1.5", n);
  phx_gen_grid g = gen(spec);
  for (int64_t p = 0; g.xyz && p < g.npoints; ++p) {
    const int64_t ijk[3] = {p % (n + 1), (p / (n + 1)) % (n + 1), p / ((n + 1) * (n + 1))};
    const double u[3] = {(double)ijk[0] / n, (double)ijk[1] / n, (double)ijk[2] / n};
    affine_apply(g.xyz + 3 * p, m, u);
  }
  return g;
}

/* An eye at lattice position p (in cells, so integers are vertices) and its name. */
typedef struct eye_spot {
  double p[3];
  const char *what;
} eye_spot;

/* One camera: perspective (angle in degrees) or parallel (half-height scale). */
typedef struct eye_cam {
  double dir[3];
  int parallel;
  double scale;
} eye_cam;

/*
 * Renders one eye and camera with both face models and compares every pixel with
 * kappa x chord. Returns the error relative to the image's largest optical depth (the
 * worse face model) and adds the walks the reference reported broken or long.
 */
static double eye_compare(uint64_t *broken, const phx_raycast_scene *sc, const affine *m,
                          const double eye[3], const eye_cam *ec, int W, const char *what) {
  phx_camera_desc d;
  memset(&d, 0, sizeof d);
  for (int a = 0; a < 3; ++a) {
    d.position[a] = eye[a]; /* bitwise the grid's point, not a rounded sum */
    d.focal_point[a] = eye[a] + ec->dir[a];
  }
  d.view_up[fabs(ec->dir[1]) > 0.9 * sqrt(ec->dir[0] * ec->dir[0] + ec->dir[1] * ec->dir[1] +
                                          ec->dir[2] * ec->dir[2])
                ? 2
                : 1] = 1;
  d.parallel = ec->parallel;
  if (ec->parallel)
    d.parallel_scale = ec->scale;
  else
    d.view_angle = ec->scale;
  phx_view v;
  CHECK(phx_view_init(&v, &d) == PHX_OK, "view init (%s)", what);
  double worst = 0;
  for (int model = 0; model < 2; ++model) {
    phx_raycast_stats st;
    double *img =
        render(sc, 1, &v, W, W, (phx_face_model)model, PHX_QUANTITY_OPTICAL_DEPTH, 2, &st);
    if (!img) continue;
    *broken += st.broken_walks + st.long_walks;
    CHECK(st.broken_walks == 0 && st.long_walks == 0, "%s %s: %llu broken and %llu long walks",
          what, model_name((phx_face_model)model), (unsigned long long)st.broken_walks,
          (unsigned long long)st.long_walks);
    double mx = 0, err = 0;
    int wi = -1, wj = -1;
    double wgot = 0, wwant = 0;
    for (int j = 0; j < W; ++j)
      for (int i = 0; i < W; ++i) {
        double o[3], dd[3], closed;
        own_ray(o, dd, &v, W, W, i, j);
        const double want = 1.5 * chord_affine(&closed, m, o, dd), got = img[(size_t)j * W + i];
        if (want > mx) mx = want;
        double e = fabs(got - want);
        if (closed >= 0) e = fmin(fabs(got), fabs(got - 1.5 * closed));
        if (e > err) {
          err = e;
          wi = i;
          wj = j;
          wgot = got;
          wwant = want;
        }
      }
    const double rel = err / (mx > 0 ? mx : 1);
    CHECK(rel <= 1e-4,
          "%s %s: error %.3g of the largest optical depth %.4g, at pixel (%d,%d): "
          "tau %.17g, kappa x chord %.17g",
          what, model_name((phx_face_model)model), rel, mx, wi, wj, wgot, wwant);
    if (rel > worst) worst = rel;
    free(img);
  }
  return worst;
}

static void test_eye(void) {
  const int n = 4, W = quick ? 33 : 65; /* odd: the centre ray runs along the view direction */
  const double ca = cos(0.5), sa = sin(0.5), cb = cos(0.3), sb = sin(0.3); /* z, x angles */
  /* The unit cube, and a rotation (about z, then x) of a sheared, stretched lattice away
   * from the origin, so no coordinate of it is a round number. */
  const double R[3][3] = {
      {ca, -sa * cb, sa * sb}, {sa, ca * cb, -ca * sb}, {0, sb, cb}};
  const double S[3][3] = {{1.3, 0.4, -0.2}, {0, 0.9, 0.3}, {0, 0, 1.1}};
  affine grids[2];
  memset(grids, 0, sizeof grids);
  for (int a = 0; a < 3; ++a) grids[0].A[a][a] = 1;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) grids[1].A[a][c] += R[a][k] * S[k][c];
  grids[1].b[0] = 10.3;
  grids[1].b[1] = -4.7;
  grids[1].b[2] = 2.9;
  const char *grid_names[2] = {"unit lattice", "sheared lattice"};
  const eye_spot spots[] = {
      {{2, 2, 2}, "interior vertex (8 cells)"},
      {{0, 0, 0}, "block corner"},
      {{2, 0, 0}, "vertex on a block edge"},
      {{0, 2, 1}, "vertex on a block face"},
      {{1.5, 2, 2}, "interior edge midpoint"},
      {{0, 1.5, 2}, "edge midpoint on a block face"},
      {{1.5, 1.5, 2}, "interior face centre"},
      {{1.5, 1.5, 0}, "face centre on the block boundary"},
      {{1.37, 2.21, 1.64}, "inside a cell"},
  };
  /* Wide perspective views, along the lattice axes and diagonals and obliquely; a parallel
   * view along an axis whose pixel origins, 1/64 apart, fall on lattice vertices (every
   * 16th), edge midpoints and face centres of the unit lattice, and an oblique one whose
   * camera plane holds the eye. */
  const eye_cam cams[] = {{{0.3, -0.2, -1}, 0, 100}, {{0, 0, -1}, 0, 90},
                          {{1, 1, 1}, 0, 90},        {{-1, 0.5, 0.7}, 0, 120},
                          {{1, 0, 0}, 0, 60},        {{0, 0, -1}, 1, W / 128.0},
                          {{0.3, -0.2, -1}, 1, 0.7}};
  const int ncams = (int)(sizeof cams / sizeof cams[0]);
  for (size_t s = 0; s < sizeof spots / sizeof spots[0]; ++s) {
    double worst = 0;
    uint64_t broken = 0;
    for (int gi = 0; gi < 2; ++gi) {
      affine_invert(&grids[gi]);
      phx_gen_grid g = eye_lattice(&grids[gi], n);
      phx_raycast_scene *sc = g.xyz ? scene_of(&g) : NULL;
      double eye[3];
      const double u[3] = {spots[s].p[0] / n, spots[s].p[1] / n, spots[s].p[2] / n};
      affine_apply(eye, &grids[gi], u);
      for (int c = 0; sc && c < ncams; ++c) {
        char what[160];
        snprintf(what, sizeof what, "%s, eye at %s, camera %d", grid_names[gi], spots[s].what, c);
        const double e = eye_compare(&broken, sc, &grids[gi], eye, &cams[c], W, what);
        if (e > worst) worst = e;
      }
      phx_raycast_scene_destroy(sc);
      phx_gen_free(&g);
    }
    printf("  eye at %-34s: worst error %.3g of the largest optical depth, %llu broken walks "
           "(2 lattices x %d cameras x 2 face models, %dx%d)\n",
           spots[s].what, worst, (unsigned long long)broken, ncams, W, W);
  }
  /* Two blocks sharing the plane z = 1/2, with the eye on that face. */
  {
    phx_gen_grid g = eye_lattice(&grids[0], n);
    phx_raycast_block rb[2];
    memset(rb, 0, sizeof rb);
    double *xyz[2] = {0, 0}, *kap[2] = {0, 0}, *em[2] = {0, 0};
    phx_raycast_scene *two = NULL;
    char err[200];
    if (g.xyz && split_k(rb, xyz, kap, em, &g, n / 2))
      CHECK(phx_raycast_scene_create(&two, err, sizeof err, rb, 2, 1) == PHX_OK, "%s", err);
    const eye_spot shared[] = {{{2, 2, 2}, "shared-face vertex"},
                               {{0, 2, 2}, "shared-face vertex on the boundary"},
                               {{1.5, 2, 2}, "shared-face edge midpoint"},
                               {{1.5, 1.5, 2}, "shared-face centre"}};
    for (size_t s = 0; two && s < sizeof shared / sizeof shared[0]; ++s) {
      double worst = 0;
      uint64_t broken = 0;
      const double eye[3] = {shared[s].p[0] / n, shared[s].p[1] / n, shared[s].p[2] / n};
      for (int c = 0; c < ncams; ++c) {
        char what[160];
        snprintf(what, sizeof what, "two blocks, eye at %s, camera %d", shared[s].what, c);
        const double e = eye_compare(&broken, two, &grids[0], eye, &cams[c], W, what);
        if (e > worst) worst = e;
      }
      printf("  two blocks, eye at %-34s: worst error %.3g, %llu broken walks\n", shared[s].what,
             worst, (unsigned long long)broken);
    }
    phx_raycast_scene_destroy(two);
    for (int b = 0; b < 2; ++b) {
      free(xyz[b]);
      free(kap[b]);
      free(em[b]);
    }
    phx_gen_free(&g);
  }
}

/* --------------------------------------------------------------- badinput */

static void test_badinput(void) {
  const char *bad[] = {"shell",
                       "gen:",
                       "gen:nothing",
                       "gen:shell?",
                       "gen:shell?twist",
                       "gen:shell?twist=",
                       "gen:shell?twist=abc",
                       "gen:shell?twist=30&",
                       "gen:shell?twist=30&twist=40",
                       "gen:shell?foo=1",
                       "gen:shell?rin=2&rout=1",
                       "gen:shell?ni=2.5",
                       "gen:warpedbox?n=0",
                       "gen:warpedbox?amp=nan",
                       "gen:warpedbox?amp=0.5",
                       "gen:warpedbox?bands=5",
                       "gen:random?n=-3",
                       "gen:random?sigma=inf",
                       "gen:slabs?n=4096&nz=2048",
                       "gen:shellx"};
  for (size_t b = 0; b < sizeof bad / sizeof bad[0]; ++b) {
    phx_gen_grid g;
    char err[200] = "";
    const int s = phx_gen_parse(&g, err, sizeof err, bad[b]);
    CHECK(s == PHX_E_INVALID, "%s gave %d", bad[b], s);
    CHECK(err[0] && !strchr(err, '\n'), "%s: no one-line message ('%s')", bad[b], err);
    CHECK(g.xyz == NULL, "%s left arrays", bad[b]);
    if (b < 4 || b == 9 || b == 13) printf("  %-30s -> %s\n", bad[b], err);
    phx_gen_free(&g);
  }
  const char *good[] = {
      "gen:shell", "gen:shell?twist=30&ni=24&nj=8&nk=4", "gen:warpedbox?amp=0.2&n=8",
      "gen:slabs", "gen:random?n=10&seed=3&sigma=0.1",   "gen:warpedbox?bands=4&n=2"};
  for (size_t b = 0; b < sizeof good / sizeof good[0]; ++b) {
    phx_gen_grid g = gen(good[b]);
    CHECK(g.xyz && g.kappa && g.emission && g.density && g.nbands >= 1, "%s", good[b]);
    for (int64_t p = 0; g.density && p < g.npoints; ++p)
      CHECK(isfinite(g.density[p]) && g.density[p] > 0, "%s density", good[b]);
    phx_gen_free(&g);
  }
  {
    phx_gen_grid a = gen("gen:random?n=10&seed=3&sigma=0.1"),
                 b = gen("gen:random?n=10&seed=3&sigma=0.1"),
                 c = gen("gen:random?n=10&seed=4&sigma=0.1");
    CHECK(a.xyz && b.xyz && c.xyz && memcmp(a.xyz, b.xyz, 3 * a.npoints * sizeof(double)) == 0 &&
              memcmp(a.xyz, c.xyz, 3 * a.npoints * sizeof(double)) != 0,
          "random grids: a fixed seed reproduces, another seed differs");
    phx_gen_free(&a);
    phx_gen_free(&b);
    phx_gen_free(&c);
  }

  /* NaN in kappa: the error names the first bad cell, in index order. */
  phx_gen_grid g = gen("gen:warpedbox?n=4&bands=2");
  if (!g.xyz) return;
  phx_raycast_block rb = {g.block, g.kappa, g.emission, NULL, 0};
  phx_raycast_scene *sc = NULL;
  char err[200];
  const int64_t first = 2 + 4 * (1 + 4 * 0), later = 3 + 4 * (3 + 4 * 2);
  g.kappa[later * 2 + 0] = NAN;
  g.kappa[first * 2 + 1] = NAN;
  int s = phx_raycast_scene_create(&sc, err, sizeof err, &rb, 1, 2);
  CHECK(s == PHX_E_INVALID && sc == NULL, "NaN kappa accepted (%d)", s);
  CHECK(strstr(err, "cell (2, 1, 0)") && strstr(err, "kappa") && strstr(err, "band 1"),
        "NaN kappa message: %s", err);
  printf("  NaN kappa -> %s\n", err);
  g.kappa[first * 2 + 1] = 1;
  g.kappa[later * 2 + 0] = 1;
  g.emission[later * 2 + 1] = INFINITY;
  s = phx_raycast_scene_create(&sc, err, sizeof err, &rb, 1, 2);
  CHECK(s == PHX_E_INVALID && strstr(err, "cell (3, 3, 2)") && strstr(err, "emission"),
        "Inf emission: %d %s", s, err);
  g.emission[later * 2 + 1] = 1;
  g.kappa[5] = -1;
  s = phx_raycast_scene_create(&sc, err, sizeof err, &rb, 1, 2);
  CHECK(s == PHX_E_INVALID && strstr(err, "kappa"), "negative kappa: %d %s", s, err);
  g.kappa[5] = 1;
  g.xyz[3 * 7 + 2] = NAN;
  s = phx_raycast_scene_create(&sc, err, sizeof err, &rb, 1, 2);
  CHECK(s == PHX_E_INVALID && strstr(err, "point (2, 1, 0)"), "NaN point: %d %s", s, err);
  g.xyz[3 * 7 + 2] = 0;
  s = phx_raycast_scene_create(&sc, err, sizeof err, &rb, 1, 5);
  CHECK(s == PHX_E_INVALID && err[0], "5 bands: %d", s);
  s = phx_raycast_scene_create(&sc, err, sizeof err, &rb, 0, 2);
  CHECK(s == PHX_E_INVALID && err[0], "0 blocks: %d", s);
  phx_raycast_block flat = rb;
  flat.block.dims[2] = 1;
  s = phx_raycast_scene_create(&sc, err, sizeof err, &flat, 1, 2);
  CHECK(s == PHX_E_INVALID && strstr(err, "dims"), "1-thick block: %d %s", s, err);
  s = phx_raycast_scene_create(&sc, err, sizeof err, &rb, 1, 2);
  CHECK(s == PHX_OK && sc, "restored grid: %d %s", s, err);
  if (sc) {
    const cam c = {{0.5, 0.5, 0.5}, {0.3, 0.2, -1}, 1, 0.9, 3, "bad desc"};
    const phx_view v = make_view(&c);
    double img[4 * 4 * 2];
    phx_raycast_desc d;
    memset(&d, 0, sizeof d);
    d.width = 4;
    d.height = 4;
    CHECK(phx_raycast_image(img, 4 * 4 * 2, NULL, sc, &v, &d) == 32, "4x4 image");
    CHECK(phx_raycast_image(img, 31, NULL, sc, &v, &d) == PHX_E_RANGE, "small image buffer");
    d.width = 0;
    CHECK(phx_raycast_image(img, 32, NULL, sc, &v, &d) == PHX_E_INVALID, "width 0");
    d.width = 4;
    d.face_model = (phx_face_model)7;
    CHECK(phx_raycast_image(img, 32, NULL, sc, &v, &d) == PHX_E_INVALID, "face model 7");
    phx_raycast_segment seg[2];
    const double o[3] = {0.37, 0.41, -1}, dz[3] = {0.01, 0.02, 1}, zero[3] = {0, 0, 0};
    CHECK(phx_raycast_ray(seg, 2, sc, o, dz, PHX_FACE_BILINEAR) == PHX_E_RANGE,
          "4 or more segments into 2");
    CHECK(phx_raycast_ray(seg, 2, sc, o, zero, PHX_FACE_BILINEAR) == PHX_E_INVALID,
          "zero direction");
    phx_raycast_segment seg32[32];
    const int n = phx_raycast_ray(seg32, 32, sc, o, dz, PHX_FACE_TRIANGLES);
    CHECK(n >= 4, "a ray along z crosses at least 4 cells (%d)", n);
    double len = 0, dn = sqrt(dz[0] * dz[0] + dz[1] * dz[1] + dz[2] * dz[2]), du[3], tn, tf;
    int amb;
    for (int k = 0; k < 3; ++k) du[k] = dz[k] / dn;
    for (int k = 0; k < n; ++k) {
      len += seg32[k].t1 - seg32[k].t0;
      CHECK(k == 0 || seg32[k].t0 == seg32[k - 1].t1, "segment %d does not continue %d", k, k - 1);
    }
    const double chord = chord_box(&tn, &tf, &amb, o, du, unit_lo, unit_hi);
    CHECK(n > 0 && fabs(len - chord) <= 1e-12 && fabs(seg32[0].t0 - tn) <= 1e-12,
          "ray segments: length %.17g, chord %.17g", len, chord);
    phx_raycast_scene_destroy(sc);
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
  const check_section sections[] = {{"chord", test_chord},
                                    {"slabs", test_slabs},
                                    {"faces", test_faces},
                                    {"multiblock", test_multiblock},
                                    {"degenerate", test_degenerate},
                                    {"eye", test_eye},
                                    {"tf", test_tf},
                                    {"badinput", test_badinput}};
  return check_run(sections, (int)(sizeof sections / sizeof sections[0]), only);
}
