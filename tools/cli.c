/* cli.c - option parsing shared by the phx verbs (see cli.h). */
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int cli_error(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fputs("phx: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
  return PHX_EXIT_USAGE;
}

static int cmp_double(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

double cli_median(double *v, int n) {
  if (n <= 0) return 0;
  qsort(v, (size_t)n, sizeof *v, cmp_double);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int cli_parse_numbers(double *out, int n, const char *s) {
  const char *p = s;
  for (int k = 0; k < n; ++k) {
    char *end;
    errno = 0;
    out[k] = strtod(p, &end);
    if (end == p || errno == ERANGE || !isfinite(out[k])) return 0;
    p = end;
    if (k < n - 1) {
      if (*p != ',') return 0;
      ++p;
    }
  }
  return *p == '\0';
}

static int parse_vec3(double out[3], const char *s) { return cli_parse_numbers(out, 3, s); }

static int parse_positive(double *out, const char *s) {
  char *end;
  errno = 0;
  *out = strtod(s, &end);
  return end != s && *end == '\0' && errno != ERANGE && isfinite(*out) && *out > 0;
}

int cli_camera_option(cli_camera *cam, int *i, int argc, char **argv) {
  const char *opt = argv[*i];
  double *vec = NULL;
  int *flag = NULL;
  if (!strcmp(opt, "--position")) vec = cam->position, flag = &cam->has_position;
  else if (!strcmp(opt, "--focal-point")) vec = cam->focal, flag = &cam->has_focal;
  else if (!strcmp(opt, "--view-up")) vec = cam->up, flag = &cam->has_up;
  else if (strcmp(opt, "--parallel-scale") && strcmp(opt, "--view-angle")) return 0;
  if (*i + 1 >= argc) {
    cli_error("%s needs a value", opt);
    return -1;
  }
  const char *val = argv[++*i];
  if (vec) {
    if (!parse_vec3(vec, val)) {
      cli_error("%s wants x,y,z (three finite numbers), got '%s'", opt, val);
      return -1;
    }
    *flag = 1;
    return 1;
  }
  if (!strcmp(opt, "--parallel-scale")) {
    if (!parse_positive(&cam->parallel_scale, val)) {
      cli_error("--parallel-scale wants a positive number, got '%s'", val);
      return -1;
    }
    cam->has_scale = 1;
    cam->has_angle = 0;
  } else {
    if (!parse_positive(&cam->view_angle, val) || cam->view_angle >= 180) {
      cli_error("--view-angle wants degrees in (0, 180), got '%s'", val);
      return -1;
    }
    cam->has_angle = 1;
    cam->has_scale = 0;
  }
  return 1;
}

void cli_camera_resolve(phx_camera_desc *out, const cli_camera *cam, const double bounds[6]) {
  phx_camera_reset(out, bounds, cam->has_scale);
  if (cam->has_focal) memcpy(out->focal_point, cam->focal, sizeof cam->focal);
  if (cam->has_position) memcpy(out->position, cam->position, sizeof cam->position);
  else if (cam->has_focal) {
    /* Keep ResetCamera's distance and direction from the new focal point. */
    const double c[3] = {0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]),
                         0.5 * (bounds[4] + bounds[5])};
    out->position[0] = cam->focal[0];
    out->position[1] = cam->focal[1];
    out->position[2] = cam->focal[2] + (out->position[2] - c[2]);
  }
  if (cam->has_up) memcpy(out->view_up, cam->up, sizeof cam->up);
  if (cam->has_scale) {
    out->parallel = 1;
    out->parallel_scale = cam->parallel_scale;
  }
  if (cam->has_angle) {
    out->parallel = 0;
    out->view_angle = cam->view_angle;
  }
}

int cli_view(phx_view *view, phx_camera_desc *out, const cli_camera *cam,
             const double bounds[6]) {
  cli_camera_resolve(out, cam, bounds);
  if (phx_view_init(view, out) == PHX_OK) return 0;
  return cli_error("invalid camera (position equals focal point, or view-up along the view "
                   "direction)");
}

long long cli_parse_count(const char *option, const char *value, long long min) {
  char *end;
  errno = 0;
  const long long v = strtoll(value ? value : "", &end, 10);
  if (!value || end == value || *end != '\0' || errno == ERANGE || v < min) {
    cli_error("%s wants an integer >= %lld, got '%s'", option, min, value ? value : "");
    return -1;
  }
  return v;
}

int cli_cpu_count(void) {
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? (int)n : 1;
}

int cli_input_open(cli_input *in, const char *path, const char *q) {
  memset(in, 0, sizeof *in);
  char err[1024];
  if (!strncmp(path, "gen:", 4)) {
    if (q) return cli_error("%s: --q is only for PLOT3D files", path);
    if (phx_gen_parse(&in->gen, err, sizeof err, path) != PHX_OK)
      return cli_error("%s", err);
    in->is_gen = 1;
    in->blocks = &in->gen.block;
    in->nblocks = 1;
    double *b = in->bounds;
    for (int a = 0; a < 3; ++a) b[2 * a] = INFINITY, b[2 * a + 1] = -INFINITY;
    for (int64_t p = 0; p < in->gen.npoints; ++p)
      for (int a = 0; a < 3; ++a) {
        const double x = in->gen.xyz[3 * p + a];
        if (x < b[2 * a]) b[2 * a] = x;
        if (x > b[2 * a + 1]) b[2 * a + 1] = x;
      }
    return 0;
  }
  if (phx_grid_read(&in->grid, path, q, err, sizeof err) != PHX_OK) {
    fprintf(stderr, "phx: %s\n", err);
    return PHX_EXIT_USAGE;
  }
  in->blocks = in->grid.blocks;
  in->nblocks = in->grid.nblocks;
  if (phx_grid_bounds(&in->grid, in->bounds) != PHX_OK) {
    cli_input_close(in);
    return cli_error("%s: no finite points", path);
  }
  return 0;
}

void cli_input_close(cli_input *in) {
  if (in->is_gen) phx_gen_free(&in->gen);
  else phx_grid_free(&in->grid);
  memset(in, 0, sizeof *in);
}

void cli_json_string(FILE *out, const char *s) {
  fputc('"', out);
  for (const unsigned char *p = (const unsigned char *)s; *p; ++p) {
    if (*p == '"' || *p == '\\') fprintf(out, "\\%c", *p);
    else if (*p < 0x20) fprintf(out, "\\u%04x", *p);
    else fputc(*p, out);
  }
  fputc('"', out);
}

void cli_json_camera(FILE *out, const phx_camera_desc *c) {
  fprintf(out,
          "{\"position\": [%.17g, %.17g, %.17g], \"focal_point\": [%.17g, %.17g, %.17g], "
          "\"view_up\": [%.17g, %.17g, %.17g], \"parallel\": %s, ",
          c->position[0], c->position[1], c->position[2], c->focal_point[0], c->focal_point[1],
          c->focal_point[2], c->view_up[0], c->view_up[1], c->view_up[2],
          c->parallel ? "true" : "false");
  if (c->parallel) fprintf(out, "\"parallel_scale\": %.17g}", c->parallel_scale);
  else fprintf(out, "\"view_angle\": %.17g}", c->view_angle);
}
