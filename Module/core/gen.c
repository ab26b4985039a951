/*
 * gen.c - the built-in grids of DESIGN.md "References for accuracy": the paper's twisted
 * half cylindrical shell (figures 14 and 15), a box warped inside but planar on its
 * boundary (constant kappa gives kappa times the chord), two-material slabs (the answer
 * depends on the order) and a randomly perturbed lattice. Specs and their keys are
 * documented in phx_ref.h (phx_gen_parse).
 */
#include "phx_internal.h"
#include "phx_ref.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846
#define MAX_PARAMS 10
#define MAX_CELLS_AXIS 4096
#define MAX_POINTS ((int64_t)1 << 26)

typedef struct param {
  const char *name;
  int is_int;
  double lo, hi, def;
} param;

typedef struct generator {
  const char *name;
  param params[MAX_PARAMS]; /* terminated by a NULL name */
  int (*build)(phx_gen_grid *g, const double *v, char *err, size_t errlen);
} generator;


/* Allocates the arrays of an ni x nj x nk-cell grid. */
static int alloc_grid(phx_gen_grid *g, int64_t ni, int64_t nj, int64_t nk, int nbands, char *err,
                      size_t errlen) {
  const int64_t np = (ni + 1) * (nj + 1) * (nk + 1);
  if (np > MAX_POINTS) {
    phx_set_error(err, errlen, "gen:%s: %lld points is more than the limit of %lld", g->name,
            (long long)np, (long long)MAX_POINTS);
    return PHX_E_INVALID;
  }
  g->npoints = np;
  g->ncells = ni * nj * nk;
  g->nbands = nbands;
  g->xyz = malloc((size_t)np * 3 * sizeof(double));
  g->density = malloc((size_t)np * sizeof(double));
  g->kappa = malloc((size_t)g->ncells * (size_t)nbands * sizeof(double));
  g->emission = malloc((size_t)g->ncells * (size_t)nbands * sizeof(double));
  if (!g->xyz || !g->density || !g->kappa || !g->emission) {
    phx_set_error(err, errlen, "gen:%s: out of memory", g->name);
    return PHX_E_NOMEM;
  }
  g->block.xyz = g->xyz;
  g->block.dims[0] = ni + 1;
  g->block.dims[1] = nj + 1;
  g->block.dims[2] = nk + 1;
  g->block.id_offset = 0;
  return PHX_OK;
}

/* Writes band 0's value v of cell c into every band (band b gets v (1 + b / 2)). */
static void set_cell(double *a, int nbands, int64_t c, double v) {
  for (int b = 0; b < nbands; ++b) a[c * nbands + b] = v * (1.0 + 0.5 * b);
}

/* density = exp(-4 |p - centre|^2 / r^2) over the bounding sphere of the points, or with
 * linear, 0.2 + 0.6 u + 0.3 v - 0.2 w of the point's position (u, v, w) in the bounds
 * scaled to [0, 1]^3 (a field every trilinear cell reproduces exactly). */
static void fill_density(phx_gen_grid *g, int linear) {
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (int64_t p = 0; p < g->npoints; ++p)
    for (int a = 0; a < 3; ++a) {
      const double x = g->xyz[3 * p + a];
      if (x < lo[a]) lo[a] = x;
      if (x > hi[a]) hi[a] = x;
    }
  double c[3], r2 = 0;
  for (int a = 0; a < 3; ++a) {
    c[a] = 0.5 * (lo[a] + hi[a]);
    r2 += 0.25 * (hi[a] - lo[a]) * (hi[a] - lo[a]);
  }
  if (!(r2 > 0)) r2 = 1;
  if (linear) {
    for (int64_t p = 0; p < g->npoints; ++p) {
      double u[3];
      for (int a = 0; a < 3; ++a)
        u[a] = hi[a] > lo[a] ? (g->xyz[3 * p + a] - lo[a]) / (hi[a] - lo[a]) : 0.0;
      g->density[p] = 0.2 + 0.6 * u[0] + 0.3 * u[1] - 0.2 * u[2];
    }
    return;
  }
  for (int64_t p = 0; p < g->npoints; ++p) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += (g->xyz[3 * p + a] - c[a]) * (g->xyz[3 * p + a] - c[a]);
    g->density[p] = exp(-4.0 * d2 / r2);
  }
}

/* --------------------------------------------------------------- generators */

/* v: twist, ni, nj, nk, rin, rout, height, bands */
static int build_shell(phx_gen_grid *g, const double *v, char *err, size_t errlen) {
  const double twist = v[0] * PI / 180.0, rin = v[4], rout = v[5], height = v[6];
  const int64_t ni = (int64_t)v[1], nj = (int64_t)v[2], nk = (int64_t)v[3];
  if (!(rout > rin)) {
    phx_set_error(err, errlen, "gen:shell: rout=%g must be greater than rin=%g", rout, rin);
    return PHX_E_INVALID;
  }
  const int s = alloc_grid(g, ni, nj, nk, (int)v[7], err, errlen);
  if (s != PHX_OK) return s;
  /* The angle runs from pi down to 0 along i, so that (i, j, k) = (angle, radius, z) is
   * right-handed and cells have a positive Jacobian. */
  for (int64_t k = 0; k <= nk; ++k)
    for (int64_t j = 0; j <= nj; ++j)
      for (int64_t i = 0; i <= ni; ++i) {
        const double fk = (double)k / (double)nk;
        const double theta = PI * (1.0 - (double)i / (double)ni) + twist * fk;
        const double r = rin + (rout - rin) * (double)j / (double)nj;
        double *p = g->xyz + 3 * (i + (ni + 1) * (j + (nj + 1) * k));
        p[0] = r * cos(theta);
        p[1] = r * sin(theta);
        p[2] = height * fk;
      }
  for (int64_t k = 0; k < nk; ++k)
    for (int64_t j = 0; j < nj; ++j)
      for (int64_t i = 0; i < ni; ++i) {
        const int64_t c = i + ni * (j + nj * k);
        const double theta = PI * (1.0 - ((double)i + 0.5) / (double)ni);
        set_cell(g->kappa, g->nbands, c,
                 1.0 + 0.5 * sin(3.0 * theta) * ((double)j + 0.5) / (double)nj);
        set_cell(g->emission, g->nbands, c, 0.5 + ((double)k + 0.5) / (double)nk);
      }
  return PHX_OK;
}

/* A warp factor that is exactly 0 on the two faces of its axis. */
static double edge_sin(int64_t i, int64_t n) {
  return (i == 0 || i == n) ? 0.0 : sin(PI * (double)i / (double)n);
}

/* v: amp, n, kappa, emission, bands */
static int build_warpedbox(phx_gen_grid *g, const double *v, char *err, size_t errlen) {
  const double amp = v[0] / PI;
  const int64_t n = (int64_t)v[1];
  const int s = alloc_grid(g, n, n, n, (int)v[4], err, errlen);
  if (s != PHX_OK) return s;
  for (int64_t k = 0; k <= n; ++k)
    for (int64_t j = 0; j <= n; ++j)
      for (int64_t i = 0; i <= n; ++i) {
        const double x = (double)i / (double)n, y = (double)j / (double)n,
                     z = (double)k / (double)n;
        double *p = g->xyz + 3 * (i + (n + 1) * (j + (n + 1) * k));
        /* Each displacement vanishes exactly on its own axis' two faces; its gradient is
         * bounded by |amp| per entry, so J = I + A stays positive for |amp| < 1/3. */
        p[0] = x + amp * edge_sin(i, n) * sin(PI * y + 0.5) * sin(PI * z + 1.1);
        p[1] = y + amp * edge_sin(j, n) * sin(PI * z + 0.5) * sin(PI * x + 1.1);
        p[2] = z + amp * edge_sin(k, n) * sin(PI * x + 0.5) * sin(PI * y + 1.1);
      }
  for (int64_t c = 0; c < g->ncells; ++c) {
    set_cell(g->kappa, g->nbands, c, v[2]);
    set_cell(g->emission, g->nbands, c, v[3]);
  }
  return PHX_OK;
}

/* v: n, nz, kappa0, emission0, kappa1, emission1, bands */
static int build_slabs(phx_gen_grid *g, const double *v, char *err, size_t errlen) {
  const int64_t n = (int64_t)v[0], nz = (int64_t)v[1];
  const int s = alloc_grid(g, n, n, 2 * nz, (int)v[6], err, errlen);
  if (s != PHX_OK) return s;
  for (int64_t k = 0; k <= 2 * nz; ++k)
    for (int64_t j = 0; j <= n; ++j)
      for (int64_t i = 0; i <= n; ++i) {
        double *p = g->xyz + 3 * (i + (n + 1) * (j + (n + 1) * k));
        p[0] = (double)i / (double)n;
        p[1] = (double)j / (double)n;
        p[2] = (double)k / (double)(2 * nz); /* k = nz gives exactly 0.5 */
      }
  for (int64_t k = 0; k < 2 * nz; ++k)
    for (int64_t c = n * n * k; c < n * n * (k + 1); ++c) {
      set_cell(g->kappa, g->nbands, c, k < nz ? v[2] : v[4]);
      set_cell(g->emission, g->nbands, c, k < nz ? v[3] : v[5]);
    }
  return PHX_OK;
}

/* v: n, seed, sigma, bands */
static int build_random(phx_gen_grid *g, const double *v, char *err, size_t errlen) {
  const int64_t n = (int64_t)v[0];
  const double sigma = v[2];
  const int s = alloc_grid(g, n, n, n, (int)v[3], err, errlen);
  if (s != PHX_OK) return s;
  phx_rng rng;
  phx_rng_seed(&rng, (uint64_t)v[1]);
  for (int64_t k = 0; k <= n; ++k)
    for (int64_t j = 0; j <= n; ++j)
      for (int64_t i = 0; i <= n; ++i) {
        double *p = g->xyz + 3 * (i + (n + 1) * (j + (n + 1) * k));
        const int64_t ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          const double noise = sigma > 0 ? sigma * phx_rng_normal(&rng) : 0.0;
          p[a] = ((double)ijk[a] + noise) / (double)n;
        }
      }
  for (int64_t c = 0; c < g->ncells; ++c) {
    set_cell(g->kappa, g->nbands, c, 0.5 + phx_rng_uniform(&rng));
    set_cell(g->emission, g->nbands, c, 2.0 * phx_rng_uniform(&rng));
  }
  return PHX_OK;
}

#define CELLS_ 1, 1, MAX_CELLS_AXIS
#define BANDS_                                                                                     \
  {"bands", 1, 1, PHX_MAX_BANDS, 1}, { "linear", 1, 0, 1, 0 }

static const generator generators[] = {
    {"shell",
     {{"twist", 0, -720, 720, 30},
      {"ni", CELLS_, 24},
      {"nj", CELLS_, 8},
      {"nk", CELLS_, 4},
      {"rin", 0, 1e-6, 1e6, 0.5},
      {"rout", 0, 1e-6, 1e6, 1.0},
      {"height", 0, 1e-6, 1e6, 1.0},
      BANDS_},
     build_shell},
    {"warpedbox",
     {{"amp", 0, -0.3, 0.3, 0.2},
      {"n", CELLS_, 8},
      {"kappa", 0, 0, 1e6, 1.0},
      {"emission", 0, -1e6, 1e6, 1.0},
      BANDS_,
      {NULL, 0, 0, 0, 0}},
     build_warpedbox},
    {"slabs",
     {{"n", CELLS_, 4},
      {"nz", 1, 1, MAX_CELLS_AXIS / 2, 2},
      {"kappa0", 0, 0, 1e6, 2.0},
      {"emission0", 0, -1e6, 1e6, 0.5},
      {"kappa1", 0, 0, 1e6, 0.5},
      {"emission1", 0, -1e6, 1e6, 2.0},
      BANDS_,
      {NULL, 0, 0, 0, 0}},
     build_slabs},
    {"random",
     {{"n", CELLS_, 8},
      {"seed", 1, 0, 9007199254740992.0, 1},
      {"sigma", 0, 0, 1, 0.1},
      BANDS_,
      {NULL, 0, 0, 0, 0}},
     build_random},
};

#define NGEN (sizeof generators / sizeof generators[0])

static int nparams(const generator *g) {
  int n = 0;
  while (n < MAX_PARAMS && g->params[n].name) ++n;
  return n;
}

/* "twist, ni, nj" into buf. */
static void list_keys(char *buf, size_t len, const generator *g) {
  size_t used = 0;
  buf[0] = 0;
  for (int p = 0; p < nparams(g) && used < len; ++p) {
    const int w = snprintf(buf + used, len - used, "%s%s", p ? ", " : "", g->params[p].name);
    if (w < 0) break;
    used += (size_t)w;
  }
}

/* Parses one value; returns 0 and writes a message on failure. */
static int parse_value(double *out, const char *text, size_t len, const param *p, const char *gname,
                       char *err, size_t errlen) {
  char buf[64];
  if (len == 0 || len >= sizeof buf) {
    phx_set_error(err, errlen, "gen:%s: %s needs a value", gname, p->name);
    return 0;
  }
  memcpy(buf, text, len);
  buf[len] = 0;
  char *end = NULL;
  errno = 0;
  const double x = strtod(buf, &end);
  if (end == buf || *end != 0 || !isfinite(x) || errno == ERANGE) {
    phx_set_error(err, errlen, "gen:%s: %s=%s is not a finite number", gname, p->name, buf);
    return 0;
  }
  if (p->is_int && x != floor(x)) {
    phx_set_error(err, errlen, "gen:%s: %s=%s is not an integer", gname, p->name, buf);
    return 0;
  }
  if (x < p->lo || x > p->hi) {
    phx_set_error(err, errlen, "gen:%s: %s=%s is out of range [%.17g, %.17g]", gname, p->name, buf, p->lo,
            p->hi);
    return 0;
  }
  *out = x;
  return 1;
}

int phx_gen_parse(phx_gen_grid *out, char *err, size_t errlen, const char *spec) {
  if (err && errlen) err[0] = 0;
  if (!out) {
    phx_set_error(err, errlen, "gen: no output grid");
    return PHX_E_INVALID;
  }
  memset(out, 0, sizeof *out);
  if (!spec || strncmp(spec, "gen:", 4) != 0) {
    phx_set_error(err, errlen, "'%s' is not a generator spec (gen:NAME[?KEY=VALUE&...])",
            spec ? spec : "(null)");
    return PHX_E_INVALID;
  }
  const char *name = spec + 4;
  const size_t nlen = strcspn(name, "?");
  const generator *g = NULL;
  for (size_t i = 0; i < NGEN; ++i)
    if (strlen(generators[i].name) == nlen && strncmp(generators[i].name, name, nlen) == 0)
      g = &generators[i];
  if (!g) {
    phx_set_error(err, errlen, "unknown generator 'gen:%.*s' (known: shell, warpedbox, slabs, random)",
            (int)(nlen < 40 ? nlen : 40), name);
    return PHX_E_INVALID;
  }
  const int np = nparams(g);
  double val[MAX_PARAMS];
  int seen[MAX_PARAMS] = {0};
  for (int p = 0; p < np; ++p) val[p] = g->params[p].def;
  if (name[nlen] == '?') {
    const char *q = name + nlen + 1;
    for (;;) {
      const size_t len = strcspn(q, "&");
      const size_t klen = strcspn(q, "=&");
      if (klen == 0 || klen >= len) {
        char keys[120];
        list_keys(keys, sizeof keys, g);
        phx_set_error(err, errlen, "gen:%s: expected KEY=VALUE at '%.*s' (keys: %s)", g->name,
                (int)(len < 40 ? len : 40), q, keys);
        return PHX_E_INVALID;
      }
      int found = -1;
      for (int p = 0; p < np; ++p)
        if (strlen(g->params[p].name) == klen && strncmp(g->params[p].name, q, klen) == 0)
          found = p;
      if (found < 0) {
        char keys[120];
        list_keys(keys, sizeof keys, g);
        phx_set_error(err, errlen, "gen:%s: unknown key '%.*s' (keys: %s)", g->name,
                (int)(klen < 40 ? klen : 40), q, keys);
        return PHX_E_INVALID;
      }
      if (seen[found]) {
        phx_set_error(err, errlen, "gen:%s: %s is given twice", g->name, g->params[found].name);
        return PHX_E_INVALID;
      }
      seen[found] = 1;
      if (!parse_value(&val[found], q + klen + 1, len - klen - 1, &g->params[found], g->name, err,
                       errlen))
        return PHX_E_INVALID;
      if (q[len] == 0) break;
      q += len + 1;
    }
  }
  snprintf(out->name, sizeof out->name, "%s", g->name);
  const int s = g->build(out, val, err, errlen);
  if (s != PHX_OK) {
    phx_gen_free(out);
    return s;
  }
  int linear = 0;
  for (int p = 0; p < np; ++p)
    if (!strcmp(g->params[p].name, "linear")) linear = val[p] != 0;
  fill_density(out, linear);
  return PHX_OK;
}

void phx_gen_free(phx_gen_grid *grid) {
  if (!grid) return;
  free(grid->xyz);
  free(grid->kappa);
  free(grid->emission);
  free(grid->density);
  memset(grid, 0, sizeof *grid);
}
