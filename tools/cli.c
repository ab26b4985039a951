/* cli.c - option parsing, help, inputs and JSON shared by the phx verbs (see cli.h). */
/* getopt_long and its "-" (in-order) mode are GNU extensions of <getopt.h>. */
#define _GNU_SOURCE
#include "cli.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <getopt.h>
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

int cli_take_input(const cli_parser *p, const char **input, const char *value) {
  if (*input)
    return cli_error("%s: more than one INPUT ('%s' and '%s')", p->verb->name, *input, value);
  *input = value;
  return -1;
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

/* ------------------------------------------------------------------ options */

/* --max-memory's value for the process; 0: phx_grid_memory_budget's default. */
static uint64_t max_memory;

static int parse_memory(const char *value) {
  char *end;
  errno = 0;
  const unsigned long long v = strtoull(value ? value : "", &end, 10);
  int shift = 0;
  if (end != value && (*end == 'K' || *end == 'k')) shift = 10, ++end;
  else if (end != value && (*end == 'M' || *end == 'm')) shift = 20, ++end;
  else if (end != value && (*end == 'G' || *end == 'g')) shift = 30, ++end;
  if (!value || end == value || *end != '\0' || errno == ERANGE || v == 0 ||
      value[0] == '-' || v > (UINT64_MAX >> shift)) {
    cli_error("--max-memory wants a positive number of bytes, with K, M or G, got '%s'",
              value ? value : "");
    return -1;
  }
  max_memory = (uint64_t)v << shift;
  return 0;
}

int cli_gen_fits_memory(const phx_gen_grid *g) {
  /* xyz and density per point, kappa and emission per cell and band: what was allocated,
   * within phx_gen_parse's own cap of 2^26 points. */
  const double need = (double)g->npoints * 4 * 8 + (double)g->ncells * g->nbands * 2 * 8;
  char err[256];
  if (phx_grid_memory_check(err, sizeof err, need, max_memory, "the grid") == PHX_OK) return 0;
  return cli_error("gen:%s: %s", g->name, err);
}

enum { CAM_POSITION = CLI_LONG + 900, CAM_FOCAL, CAM_UP, CAM_SCALE, CAM_ANGLE, KEY_HELP = 'h' };

const cli_opt cli_camera_opts[] = {
    {"position", CAM_POSITION, "x,y,z", "ResetCamera's", "the eye (vtkCamera's Position)"},
    {"focal-point", CAM_FOCAL, "x,y,z", "the bounds' centre",
     "the point looked at; without --position the eye keeps ResetCamera's offset from it"},
    {"view-up", CAM_UP, "x,y,z", "0,1,0", "the image's up direction"},
    {"parallel-scale", CAM_SCALE, "S", NULL,
     "a parallel projection, S world units from the image's centre to its top edge "
     "(default: a perspective view)"},
    {"view-angle", CAM_ANGLE, "DEG", "30", "a perspective projection with this vertical angle"},
    {NULL, 0, NULL, NULL, NULL}};

static const cli_opt help_opt = {"help", KEY_HELP, NULL, NULL, "print this help and exit"};

static int camera_apply(cli_camera *cam, int key, const char *opt, const char *val) {
  double *vec = key == CAM_POSITION ? cam->position
                : key == CAM_FOCAL  ? cam->focal
                : key == CAM_UP     ? cam->up
                                    : NULL;
  if (vec) {
    if (!parse_vec3(vec, val))
      return cli_error("--%s wants x,y,z (three finite numbers), got '%s'", opt, val);
    if (key == CAM_POSITION) cam->has_position = 1;
    else if (key == CAM_FOCAL) cam->has_focal = 1;
    else cam->has_up = 1;
  } else if (key == CAM_SCALE) {
    if (!parse_positive(&cam->parallel_scale, val))
      return cli_error("--parallel-scale wants a positive number, got '%s'", val);
    cam->has_scale = 1;
    cam->has_angle = 0;
  } else {
    if (!parse_positive(&cam->view_angle, val) || cam->view_angle >= 180)
      return cli_error("--view-angle wants degrees in (0, 180), got '%s'", val);
    cam->has_angle = 1;
    cam->has_scale = 0;
  }
  return 0;
}

static size_t table_len(const cli_opt *t) {
  size_t n = 0;
  while (t && t[n].name) ++n;
  return n;
}

/* The option of a key: in the verb's table, the camera table, or help. */
static const cli_opt *find_key(const cli_parser *p, int key) {
  for (const cli_opt *o = p->verb->opts; o && o->name; ++o)
    if (o->key == key) return o;
  if (p->cam)
    for (const cli_opt *o = cli_camera_opts; o->name; ++o)
      if (o->key == key) return o;
  return key == KEY_HELP ? &help_opt : NULL;
}

static void add_long(struct option *lo, size_t *k, char *shortopts, size_t *s, size_t cap,
                     const cli_opt *o) {
  lo[*k].name = o->name;
  lo[*k].has_arg = o->arg ? required_argument : no_argument;
  lo[*k].flag = NULL;
  lo[*k].val = o->key;
  ++*k;
  if (o->key < CLI_LONG && *s + 3 < cap) {
    shortopts[(*s)++] = (char)o->key;
    if (o->arg) shortopts[(*s)++] = ':';
  }
}

int cli_parser_init(cli_parser *p, const cli_verb *verb, cli_camera *cam, int argc, char **argv) {
  memset(p, 0, sizeof *p);
  p->verb = verb;
  p->cam = cam;
  p->argc = argc;
  p->argv = argv;
  const size_t n = table_len(verb->opts) + (cam ? table_len(cli_camera_opts) : 0) + 2;
  struct option *lo = (struct option *)calloc(n, sizeof *lo);
  if (!lo) {
    cli_error("out of memory");
    return PHX_EXIT_FAIL;
  }
  /* "-": positional arguments come back in order (key 1) wherever they stand, whatever
   * POSIXLY_CORRECT says; ":": a missing value is ':', not '?', so that error can say so. */
  size_t k = 0, s = 0;
  const size_t cap = sizeof p->shortopts;
  p->shortopts[s++] = '-';
  p->shortopts[s++] = ':';
  for (const cli_opt *o = verb->opts; o && o->name; ++o) add_long(lo, &k, p->shortopts, &s, cap, o);
  for (const cli_opt *o = cli_camera_opts; cam && o->name; ++o)
    add_long(lo, &k, p->shortopts, &s, cap, o);
  add_long(lo, &k, p->shortopts, &s, cap, &help_opt);
  p->shortopts[s] = '\0';
  p->longopts = lo;
  optind = 1; /* a fresh scan; argv[0] is the verb */
  opterr = 0; /* our own one-line messages */
  return 0;
}

/* How the user spelled the option getopt_long refused (argv[optind - 1]): "--name"
 * without its "=value", or "-c". */
static void spelled(char *out, size_t len, const cli_parser *p) {
  const char *a = optind >= 1 && optind - 1 < p->argc ? p->argv[optind - 1] : "?";
  if (optopt && optopt < CLI_LONG && !(a[0] == '-' && a[1] == '-')) {
    snprintf(out, len, "-%c", optopt);
    return;
  }
  const char *eq = strchr(a, '=');
  snprintf(out, len, "%.*s", eq ? (int)(eq - a) : (int)strlen(a), a);
}

int cli_next(cli_parser *p, const char **value) {
  for (;;) {
    *value = NULL;
    optopt = 0;
    const int c = getopt_long(p->argc, p->argv, p->shortopts,
                              (const struct option *)p->longopts, NULL);
    if (c == -1) return CLI_END;
    const char *verb = p->verb->name;
    if (c == 1) {
      *value = optarg;
      return CLI_POSITIONAL;
    }
    if (c == '?' || c == ':') {
      char opt[128];
      spelled(opt, sizeof opt, p);
      const cli_opt *known = optopt ? find_key(p, optopt) : NULL;
      if (c == ':' && known)
        cli_error("%s: --%s needs a value %s (see phx %s --help)", verb, known->name,
                  known->arg, verb);
      else if (known && !known->arg)
        cli_error("%s: --%s takes no value (see phx %s --help)", verb, known->name, verb);
      else
        cli_error("%s: unknown option %s (see phx %s --help)", verb, opt, verb);
      return CLI_FAIL;
    }
    if (c == KEY_HELP) {
      cli_verb_help(stdout, p->verb);
      return CLI_HELP;
    }
    if (c == CLI_MAX_MEMORY) {
      if (parse_memory(optarg)) return CLI_FAIL;
      continue;
    }
    if (c >= CAM_POSITION && c <= CAM_ANGLE && p->cam) {
      if (camera_apply(p->cam, c, find_key(p, c)->name, optarg)) return CLI_FAIL;
      continue;
    }
    *value = optarg;
    return c;
  }
}

void cli_parser_free(cli_parser *p) {
  free(p->longopts);
  p->longopts = NULL;
}

/* Writes text from column col on, wrapped before column 89, going on at column indent.
 * Returns the column it ends at. */
static int wrap(FILE *out, const char *text, int col, int indent) {
  const char *w = text;
  for (;;) {
    while (*w == ' ') ++w;
    const char *e = w;
    while (*e && *e != ' ') ++e;
    const int len = (int)(e - w);
    if (!len) return col;
    if (col > indent && col + 1 + len > 88) {
      fprintf(out, "\n%*s", indent, "");
      col = indent;
    } else if (col > indent) {
      fputc(' ', out);
      ++col;
    }
    fprintf(out, "%.*s", len, w);
    col += len;
    w = e;
  }
}

static void print_opt(FILE *out, const cli_opt *o) {
  enum { COL = 30 };
  char head[96];
  if (o->key < CLI_LONG)
    snprintf(head, sizeof head, "  -%c, --%s%s%s", o->key, o->name, o->arg ? " " : "",
             o->arg ? o->arg : "");
  else
    snprintf(head, sizeof head, "      --%s%s%s", o->name, o->arg ? " " : "",
             o->arg ? o->arg : "");
  const int col = fprintf(out, "%s", head);
  if (col >= COL - 1) fprintf(out, "\n%*s", COL, "");
  else fprintf(out, "%*s", COL - col, "");
  int end = wrap(out, o->help, COL, COL);
  if (o->def) {
    char d[256];
    snprintf(d, sizeof d, "(default: %s)", o->def);
    end = wrap(out, d, end, COL);
  }
  fputc('\n', out);
}

void cli_verb_help(FILE *out, const cli_verb *v) {
  fprintf(out, "usage: phx %s %s\n", v->name, v->synopsis);
  wrap(out, v->about, 0, 0);
  fputs("\n\noptions:\n", out);
  for (const cli_opt *o = v->opts; o && o->name; ++o) print_opt(out, o);
  print_opt(out, &help_opt);
  if (v->camera) {
    fputs("camera options (vtkCamera's; unset ones come from ResetCamera on the grid's bounds,\n"
          "looking down -z):\n",
          out);
    for (const cli_opt *o = cli_camera_opts; o->name; ++o) print_opt(out, o);
  }
  if (v->notes) fprintf(out, "\n%s", v->notes);
}

int cli_choice(const char *option, const char *value, const char *const *choices) {
  int n = 0;
  for (; choices[n]; ++n)
    if (!strcmp(value, choices[n])) return n;
  char list[256] = "";
  size_t len = 0;
  for (int k = 0; k < n && len < sizeof list; ++k)
    len += (size_t)snprintf(list + len, sizeof list - len, "%s%s",
                            k == 0 ? "" : k == n - 1 ? " or " : ", ", choices[k]);
  cli_error("--%s wants %s, got '%s'", option, list, value);
  return -1;
}

int cli_parse_threads(const char *value) {
  return (int)cli_parse_count("--threads", value, 1, CLI_MAX_THREADS);
}

/* ------------------------------------------------------------------- camera */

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
  /* The options are parsed finite and the bounds are of finite points, so a ResetCamera
   * that is not finite means the grid's extent overflowed its bounding sphere (a diagonal
   * beyond about 1e154): that, not the camera options, is what to fix. */
  phx_camera_desc reset;
  phx_camera_reset(&reset, bounds, 0);
  int finite = isfinite(reset.parallel_scale);
  for (int a = 0; a < 3; ++a) finite = finite && isfinite(reset.position[a]);
  if (!finite)
    return cli_error("the grid's extent (x %g..%g, y %g..%g, z %g..%g) is too large for the "
                     "camera: its bounding sphere's radius overflows a double (rescale the "
                     "grid)",
                     bounds[0], bounds[1], bounds[2], bounds[3], bounds[4], bounds[5]);
  return cli_error("invalid camera (position equals focal point, or view-up along the view "
                   "direction)");
}

long long cli_parse_count(const char *option, const char *value, long long min, long long max) {
  char *end;
  errno = 0;
  const long long v = strtoll(value ? value : "", &end, 10);
  if (!value || end == value || *end != '\0' || errno == ERANGE || v < min || v > max) {
    cli_error("%s wants an integer in %lld..%lld, got '%s'", option, min, max,
              value ? value : "");
    return -1;
  }
  return v;
}

int cli_cpu_count(void) {
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? (int)n : 1;
}

/* The one check of a loaded grid's points, for every verb: all coordinates finite. The
 * readers pass NaN and Inf through (phx_io.h) and the core's entry points differ in what
 * they make of them (the ray caster refuses them, classification counts such cells as
 * degenerate), so the loader refuses them here, before any verb sees the grid. */
static int check_points(const char *path, const phx_block *blocks, size_t nblocks) {
  for (size_t b = 0; b < nblocks; ++b) {
    const phx_block *B = &blocks[b];
    const int64_t np = B->dims[0] * B->dims[1] * B->dims[2];
    for (int64_t p = 0; p < np; ++p)
      for (int a = 0; a < 3; ++a)
        if (!isfinite(B->xyz[3 * p + a]))
          return cli_error("%s: block %zu point (%lld, %lld, %lld): coordinate %d is %g (must "
                           "be finite)",
                           path, b, (long long)(p % B->dims[0]),
                           (long long)((p / B->dims[0]) % B->dims[1]),
                           (long long)(p / (B->dims[0] * B->dims[1])), a, B->xyz[3 * p + a]);
  }
  return 0;
}

int cli_input_open(cli_input *in, const char *path, const char *q) {
  memset(in, 0, sizeof *in);
  char err[1024];
  if (!strncmp(path, "gen:", 4)) {
    if (q) return cli_error("%s: --q is only for PLOT3D files", path);
    if (phx_gen_parse(&in->gen, err, sizeof err, path) != PHX_OK)
      return cli_error("%s", err);
    in->is_gen = 1;
    if (cli_gen_fits_memory(&in->gen)) {
      cli_input_close(in);
      return PHX_EXIT_USAGE;
    }
    in->blocks = &in->gen.block;
    in->nblocks = 1;
  } else {
    if (phx_grid_read_limited(&in->grid, path, q, max_memory, err, sizeof err) != PHX_OK) {
      fprintf(stderr, "phx: %s\n", err);
      return PHX_EXIT_USAGE;
    }
    in->blocks = in->grid.blocks;
    in->nblocks = in->grid.nblocks;
  }
  if (check_points(path, in->blocks, in->nblocks)) {
    cli_input_close(in);
    return PHX_EXIT_USAGE;
  }
  if (in->is_gen) {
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

/* --------------------------------------------------------------------- JSON */

cJSON *cli_json_object(void) {
  cJSON *o = cJSON_CreateObject();
  if (!o) {
    fputs("phx: out of memory\n", stderr);
    abort();
  }
  return o;
}

void cli_json_put(cJSON *obj, const char *key, cJSON *item) {
  if (!item || cJSON_GetObjectItemCaseSensitive(obj, key)) {
    fprintf(stderr, "phx: internal error: JSON key '%s' %s\n", key,
            item ? "given twice" : "out of memory");
    abort();
  }
  cJSON_AddItemToObject(obj, key, item);
}

void cli_json_num(cJSON *obj, const char *key, double v) {
  cli_json_put(obj, key, cJSON_CreateNumber(v));
}

void cli_json_str(cJSON *obj, const char *key, const char *s) {
  cli_json_put(obj, key, cJSON_CreateString(s ? s : ""));
}

void cli_json_bool(cJSON *obj, const char *key, int v) {
  cli_json_put(obj, key, cJSON_CreateBool(v));
}

cJSON *cli_json_camera(const phx_camera_desc *c) {
  cJSON *o = cli_json_object();
  cli_json_put(o, "position", cJSON_CreateDoubleArray(c->position, 3));
  cli_json_put(o, "focal_point", cJSON_CreateDoubleArray(c->focal_point, 3));
  cli_json_put(o, "view_up", cJSON_CreateDoubleArray(c->view_up, 3));
  cli_json_bool(o, "parallel", c->parallel);
  if (c->parallel) cli_json_num(o, "parallel_scale", c->parallel_scale);
  else cli_json_num(o, "view_angle", c->view_angle);
  return o;
}

int cli_json_print(cJSON *root) {
  char *text = cJSON_Print(root);
  cJSON_Delete(root);
  if (!text) {
    fputs("phx: out of memory for the JSON output\n", stderr);
    return PHX_EXIT_FAIL;
  }
  const int ok = fputs(text, stdout) >= 0 && fputc('\n', stdout) != EOF && fflush(stdout) == 0;
  cJSON_free(text);
  if (!ok) {
    fprintf(stderr, "phx: cannot write the JSON to stdout: %s\n", strerror(errno));
    return PHX_EXIT_FAIL;
  }
  return 0;
}
