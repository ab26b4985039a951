/*
 * phx.c - the Projected Hexahedra command-line tool: `phx VERB [options]`, one table of
 * options per verb (cli_opt) that drives both its parser and its --help.
 *
 *   phx render INPUT -o OUT     a grid to a float or display image
 *   phx stats INPUT | --random N   the paper's case counts (JSON)
 *   phx sort INPUT              the cells' visibility order (JSON)
 *   phx export gen:NAME -o OUT.vts   a built-in grid as a VTK file
 *   phx compare A B             RMSE and max error of two float images (JSON)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>
#include <unistd.h>

#include <math.h>

#include <cjson/cJSON.h>

#include "cli.h"
#include "phx.h"
#include "phx_image.h"
#include "gpu.h"
#include "phx_gl.h"
#include "phx_io.h"
#include "tf_json.h"

static const char input_note[] =
    "INPUT: .vts, legacy .vtk, .cgns (also .gz), PLOT3D xyz (with --q), .p3d, or a built-in\n"
    "grid gen:shell, gen:warpedbox, gen:slabs, gen:random (options: gen:NAME?KEY=VALUE&...).\n";

/* A verb's parse loop ends with status >= 0 when it must stop: CLI_HELP (help printed,
 * exit 0), CLI_FAIL or a bad value (error printed, exit 2). */
static int stop_status(int key) { return key == CLI_HELP ? PHX_EXIT_OK : PHX_EXIT_USAGE; }

/* ------------------------------------------------------------------ stats */

enum { ST_RANDOM = CLI_LONG, ST_SEED, ST_MODE, ST_Q, ST_THREADS, ST_NO_EMIT };

/* The most random cells one run classifies: 10^9 take minutes on a few cores. */
#define STATS_MAX_RANDOM 1000000000LL

static const cli_opt stats_opts_table[] = {
    {"random", ST_RANDOM, "N", NULL,
     "classify N random hexahedra (1..10^9) instead of a grid, in a parallel view along -z "
     "onto the unit cube (the paper's experiment)"},
    {"seed", ST_SEED, "S", "1", "--random: the generator's seed"},
    {"mode", ST_MODE, "cube|planar|perturbed", "cube",
     "--random: vertices uniform in the unit cube (the paper's), cells with planar faces, "
     "or perturbed unit cubes"},
    {"q", ST_Q, "QFILE", NULL, "a PLOT3D solution file for a PLOT3D INPUT"},
    {"threads", ST_THREADS, "N", "all CPUs", "worker threads, 1..1024"},
    {"no-emit", ST_NO_EMIT, NULL, NULL, "classify only, do not build the fans"},
    {"max-memory", CLI_MAX_MEMORY, "BYTES", "half the RAM", CLI_MAX_MEMORY_HELP},
    {NULL, 0, NULL, NULL, NULL}};

static const cli_verb stats_verb = {
    "stats", "INPUT | --random N [options]", "the paper's case counts of a grid's cells (JSON)",
    "Classify every cell of a grid (or N random cells) into the paper's cases and print the "
    "counts, the fallbacks and the time as JSON.",
    stats_opts_table, 1, input_note};

static void put_stats(cJSON *o, const phx_stats *st, double seconds) {
  const uint64_t total = phx_stats_total(st);
  cli_json_num(o, "total", (double)total);
  for (int k = 0; k < PHX_CASE_COUNT_; ++k)
    cli_json_num(o, phx_case_name((phx_case)k), (double)st->count[k]);
  cli_json_num(o, "tets_emitted", (double)st->tets_emitted);
  cli_json_num(o, "fan_fallbacks", (double)st->fan_fallbacks);
  cli_json_num(o, "nonfinite", (double)st->nonfinite_cells);
  cli_json_num(o, "behind_eye", (double)st->behind_eye_cells);
  cli_json_num(o, "triangles", (double)st->triangles);
  cli_json_num(o, "seconds", seconds);
  cli_json_num(o, "cells_per_second", seconds > 0 ? (double)total / seconds : 0.0);
}

typedef struct stats_opts {
  const char *input, *q;
  int mode;
  long long random, seed;
  int threads, emit;
  cli_camera cam;
} stats_opts;

static const char *const random_modes[] = {"cube", "planar", "perturbed", NULL};

static int stats_random(const stats_opts *o) {
  const phx_random_mode modes[] = {PHX_RANDOM_CUBE, PHX_RANDOM_PLANAR, PHX_RANDOM_PERTURBED};
  const phx_random_mode mode = modes[o->mode];
  /* The paper's experiment: parallel projection along -z onto the unit cube's region. */
  cli_camera cam = o->cam;
  if (!cam.has_scale && !cam.has_angle) {
    cam.has_scale = 1;
    cam.parallel_scale = 1;
  }
  const double bounds[6] = {0, 1, 0, 1, 0, 1};
  phx_camera_desc desc;
  phx_view view;
  if (cli_view(&view, &desc, &cam, bounds)) return PHX_EXIT_USAGE;

  enum { CHUNK = 1 << 16 };
  double *cells = (double *)malloc(sizeof(double) * 24 * CHUNK);
  if (!cells) return cli_error("out of memory");
  phx_rng rng;
  phx_rng_seed(&rng, (uint64_t)o->seed);
  phx_stats st;
  memset(&st, 0, sizeof st);
  double seconds = 0;
  const phx_batch_desc bd = {.threads = o->threads, .emit = o->emit};
  for (long long done = 0; done < o->random;) {
    const long long n = o->random - done < CHUNK ? o->random - done : CHUNK;
    for (long long c = 0; c < n; ++c)
      if (phx_random_hex((double(*)[3])(cells + 24 * c), &rng, mode) != PHX_OK) {
        free(cells);
        return cli_error("random cell generation failed");
      }
    const double t0 = phx_seconds(); /* only classification (and emission) is timed */
    const int s = phx_classify_cells(&st, cells, NULL, (size_t)n, &view, &bd);
    seconds += phx_seconds() - t0;
    if (s != PHX_OK) {
      free(cells);
      return cli_error("classification failed: %s", phx_status_string(s));
    }
    done += n;
  }
  free(cells);
  cJSON *root = cli_json_object();
  cli_json_str(root, "input", "random");
  cli_json_str(root, "mode", random_modes[o->mode]);
  cli_json_num(root, "seed", (double)o->seed);
  cli_json_put(root, "camera", cli_json_camera(&desc));
  cli_json_num(root, "threads", o->threads);
  cli_json_bool(root, "emit", o->emit);
  put_stats(root, &st, seconds);
  return cli_json_print(root);
}

static int stats_file(const stats_opts *o) {
  cli_input in;
  const int open_status = cli_input_open(&in, o->input, o->q);
  if (open_status) return open_status;
  phx_camera_desc desc;
  phx_view view;
  if (cli_view(&view, &desc, &o->cam, in.bounds)) {
    cli_input_close(&in);
    return PHX_EXIT_USAGE;
  }
  phx_stats st;
  memset(&st, 0, sizeof st);
  const phx_batch_desc bd = {.threads = o->threads, .emit = o->emit};
  const double t0 = phx_seconds();
  for (size_t b = 0; b < in.nblocks; ++b) {
    const int s = phx_classify_block(&st, &in.blocks[b], &view, &bd);
    if (s != PHX_OK) {
      cli_input_close(&in);
      return cli_error("%s: block %zu: %s", o->input, b, phx_status_string(s));
    }
  }
  const double seconds = phx_seconds() - t0;
  cJSON *root = cli_json_object();
  cli_json_str(root, "input", o->input);
  cli_json_num(root, "blocks", (double)in.nblocks);
  cli_json_put(root, "camera", cli_json_camera(&desc));
  cli_json_num(root, "threads", o->threads);
  cli_json_bool(root, "emit", o->emit);
  put_stats(root, &st, seconds);
  cli_input_close(&in);
  return cli_json_print(root);
}

static int cmd_stats(int argc, char **argv) {
  stats_opts o;
  memset(&o, 0, sizeof o);
  o.seed = 1;
  o.random = -1;
  o.threads = cli_cpu_count();
  o.emit = 1;
  cli_parser p;
  if (cli_parser_init(&p, &stats_verb, &o.cam, argc, argv)) return PHX_EXIT_FAIL;
  const char *val;
  int status = -1;
  for (int key; status < 0 && (key = cli_next(&p, &val)) != CLI_END;) {
    switch (key) {
    case CLI_FAIL:
    case CLI_HELP: status = stop_status(key); break;
    case ST_RANDOM:
      if ((o.random = cli_parse_count("--random", val, 1, STATS_MAX_RANDOM)) < 0)
        status = PHX_EXIT_USAGE;
      break;
    case ST_SEED:
      if ((o.seed = cli_parse_count("--seed", val, 0, 1LL << 62)) < 0) status = PHX_EXIT_USAGE;
      break;
    case ST_MODE:
      if ((o.mode = cli_choice("mode", val, random_modes)) < 0) status = PHX_EXIT_USAGE;
      break;
    case ST_Q: o.q = val; break;
    case ST_THREADS:
      if ((o.threads = cli_parse_threads(val)) < 0) status = PHX_EXIT_USAGE;
      break;
    case ST_NO_EMIT: o.emit = 0; break;
    case CLI_POSITIONAL: status = cli_take_input(&p, &o.input, val); break;
    }
  }
  cli_parser_free(&p);
  if (status >= 0) return status;
  if (o.random >= 0 && o.input) return cli_error("stats: give INPUT or --random, not both");
  if (o.random >= 0) return stats_random(&o);
  if (!o.input) return cli_error("stats: give INPUT or --random N (see phx stats --help)");
  return stats_file(&o);
}

/* ----------------------------------------------------------------- render */

enum {
  R_MODEL = CLI_LONG, R_METHOD, R_FACE, R_QUANTITY, R_EXT, R_EMI, R_Q, R_SCALARS, R_TF,
  R_TF_RANGE, R_SORT, R_TF_INTEGRATION, R_SIZE, R_THREADS, R_SOURCE, R_TF_SAMPLES, R_REPEAT,
  R_TF_TOLERANCE, R_BACKGROUND, R_QUIET, R_TOLERANCE, R_REGION, R_NO_CENTRE,
  R_NO_SUMS
};

static const char *const models[] = {"tf", "xray", "emission", NULL};
static const char *const methods[] = {"hex", "exact", "tets", "reference", "auto", NULL};
static const char *const face_models[] = {"bilinear", "triangles", NULL};
static const char *const quantities[] = {"intensity", "optical-depth", NULL};
static const char *const sort_modes[] = {"auto", "none", "centroid", "mpvo", "exact", NULL};
static const char *const integrations[] = {"preintegrated", "average", "pieces", "auto", NULL};

static const cli_opt render_opts_table[] = {
    {"output", 'o', "OUT", NULL,
     "the image to write: .exr, .pfm or .npy (32-bit floats) or .png (8-bit display "
     "colours); required"},
    {"model", R_MODEL, "tf|xray|emission", "tf",
     "the optical model: tf colours a scalar through a transfer function (RGB); xray is "
     "absorption only (radiography); emission is emission + absorption of cell arrays, "
     "per band. Without --model and --scalars: tf over the first point array, else the "
     "first cell array, else xray with kappa = 1; a note on stderr says which"},
    {"method", R_METHOD, "hex|exact|auto|tets|reference", "hex",
     "hex: projected hexahedra, the fans' thickness, on the GPU compositor (OSMesa, no X "
     "server); exact: the fans for coverage and the exact thickness per fragment; auto: "
     "per fan triangle, the fans where their error bound is within --tolerance, else exact; "
     "tets: every cell as tetrahedra; reference: the CPU ray caster in double precision, "
     "the accuracy reference (slow)"},
    {"tolerance", R_TOLERANCE, "T", "1e-4",
     "--method auto: the largest thickness error a fan triangle may keep, as a fraction of "
     "the grid's bounds diagonal D (a cell's optical depth then misses by at most T kappa D "
     "on any ray); --tf-integration auto: the estimated integration error allowed per ray "
     "of length D (T l / D for a segment of length l), > 0; 0..1"},
    {"size", R_SIZE, "WxH", "512x512", "the image size, 1..16384 each"},
    {"scalars", R_SCALARS, "NAME[:K]", "the first point array, else the first cell array",
     "tf: the point or cell array to colour (component K; several components give their "
     "magnitude); built-in grids have density (points), kappa and emission (cells)"},
    {"tf", R_TF, "FILE", "Cool to Warm, opacity 0 to 1 over the data range",
     "tf: a ParaView colour-map preset (JSON: RGBPoints, Points, ScalarOpacityUnitDistance)"},
    {"tf-range", R_TF_RANGE, "data|LO,HI", "data for the built-in preset, the file's own nodes with --tf",
     "tf: rescale the preset's nodes onto the scalars' range or onto [LO, HI]"},
    {"tf-tolerance", R_TF_TOLERANCE, "X", "1e-5",
     "tf, --method reference: the error per ray of the adaptive integration, 1e-12..1"},
    {"tf-integration", R_TF_INTEGRATION, "preintegrated|average|pieces|auto", "preintegrated",
     "tf on the GPU: partial pre-integration, the average scalar of each segment, "
     "--tf-samples midpoint pieces per segment, or auto: per segment, pre-integrated whole "
     "where its estimated error is within --tolerance, else cut into the fewest "
     "pre-integrated pieces (at most --tf-samples) that bring it there"},
    {"tf-samples", R_TF_SAMPLES, "N", "8",
     "tf on the GPU: pieces per segment (auto: at most), 1..64"},
    {"extinction-array", R_EXT, "NAME", "kappa if the grid has it, else kappa = 1",
     "xray and emission: the cell array of extinction kappa (1 to 4 components, one per "
     "band)"},
    {"emission-array", R_EMI, "NAME", "emission",
     "emission: the cell array of emission (as many components as the extinction); a grid "
     "without one is an error that lists its cell arrays"},
    {"quantity", R_QUANTITY, "intensity|optical-depth", "intensity",
     "xray: I0 exp(-tau), or the optical depth tau itself (a .png always shows intensity)"},
    {"source-intensity", R_SOURCE, "I0", "1", "xray: the source's intensity"},
    {"background", R_BACKGROUND, "V|R,G,B[,A]", "0",
     "emission and tf: the radiance behind the volume (one value, or one per band)"},
    {"region", R_REGION, "X0,X1,Y0,Y1,Z0,Z1", NULL,
     "GPU methods: integrate each ray only where it lies in this box (one MPI rank's "
     "region): the images of boxes that tile the grid, blended front to back in the boxes' "
     "visibility order, are the whole grid's image (absorption: their sum); give "
     "--background 0 to each"},
    {"sort", R_SORT, "auto|none|centroid|mpvo|exact", "auto",
     "emission and tf on the GPU: the cells' order; exact is MPVO with an A-buffer of the "
     "exterior faces, auto is MPVO for one convex block, else exact (xray needs none; the "
     "reference orders each ray exactly)"},
    {"face-model", R_FACE, "bilinear|triangles", "bilinear",
     "--method reference: cell faces as bilinear patches (exact for trilinear cells) or as "
     "two triangles along the lowest-id diagonal (the GPU methods' model)"},
    {"repeat", R_REPEAT, "N", "1",
     "GPU methods: render N frames (1..256) and report the medians of the warm ones (all "
     "but the first)"},
    {"q", R_Q, "QFILE", NULL, "a PLOT3D solution file for a PLOT3D INPUT"},
    {"threads", R_THREADS, "N", "all CPUs", "worker threads, 1..1024"},
    {"no-centre-cells", R_NO_CENTRE, NULL, NULL,
     "GPU methods: draw cells a few pixel centres wide by their case's fans (as larger "
     "cells), not by the exact segment at each centre they cover (the default), to "
     "compare the two"},
    {"no-centre-sums", R_NO_SUMS, NULL, NULL,
     "--model xray, GPU methods: draw a triangle at each pixel centre of the cells drawn "
     "by their centres, rather than summing their optical depths on the CPU into one "
     "image for the GPU (the default), to compare the two"},
    {"quiet", R_QUIET, NULL, NULL,
     "no notes or progress on stderr (progress shows once a render takes a second)"},
    {"max-memory", CLI_MAX_MEMORY, "BYTES", "half the RAM", CLI_MAX_MEMORY_HELP},
    {NULL, 0, NULL, NULL, NULL}};

static const cli_verb render_verb = {
    "render", "INPUT -o OUT [options]", "render a grid to an image (.exr .pfm .npy .png)",
    "Render a structured grid (or a multiblock of them) to an image and print what was "
    "done as JSON (method, phases, case counts, sort). Without options: a transfer "
    "function over the grid's first point array, drawn as projected hexahedra on the GPU "
    "compositor.",
    render_opts_table, 1, input_note};

/* Progress on stderr once work has taken a second: a bar on a terminal, a line per 10%
 * otherwise; nothing with --quiet. */
typedef struct progress_out {
  double start;
  int tty, last;
} progress_out;

static void show_progress(void *user, int done, int total) {
  progress_out *p = (progress_out *)user;
  if (phx_seconds() - p->start < 1.0 && p->last < 0) return; /* quick renders print nothing */
  const int pct = (int)(100.0 * done / total);
  if (p->tty) {
    if (pct == p->last && done < total) return;
    char bar[41];
    for (int k = 0; k < 40; ++k) bar[k] = k < pct * 40 / 100 ? '#' : ' ';
    bar[40] = '\0';
    fprintf(stderr, "\rphx: render [%s] %3d%%%s", bar, pct, done == total ? "\n" : "");
  } else {
    if (pct / 10 == p->last / 10 && done < total) return;
    fprintf(stderr, "phx: render %d%% (%d of %d rows)\n", pct, done, total);
  }
  p->last = pct;
  fflush(stderr);
}

/* A reference frame the ray caster knows to be approximate says so at run time (DESIGN.md
 * "Precision on the GPU"), in one line on stderr beside the JSON's counts; not with
 * --quiet. Walks break only on tangled cells; Newton fails only there too. */
static void warn_reference(const phx_raycast_stats *st, int quiet) {
  if (quiet || (st->broken_rays == 0 && st->tf_newton_failures == 0)) return;
  char walks[200] = "", newton[200] = "";
  if (st->broken_rays)
    snprintf(walks, sizeof walks,
             "%llu of %llu rays miss part of their path (%llu cell walks stopped at tangled "
             "cells)",
             (unsigned long long)st->broken_rays, (unsigned long long)st->rays,
             (unsigned long long)(st->broken_walks + st->long_walks));
  if (st->tf_newton_failures)
    snprintf(newton, sizeof newton,
             "%llu of %llu scalar samples are clamped to their cell (no parametric coordinates "
             "found: tangled cells)",
             (unsigned long long)st->tf_newton_failures, (unsigned long long)st->tf_samples);
  fprintf(stderr, "phx: warning: the reference is approximate: %s%s%s\n", walks,
          walks[0] && newton[0] ? "; " : "", newton);
}

typedef struct render_opts {
  const char *input, *q, *out, *ext_array, *emi_array, *scalars, *tf_file, *tf_range;
  int model, method, face, quantity, sort, tf_integration; /* indices, -1: not given */
  int width, height, threads, quiet, repeat, tf_samples, has_source;
  double source, tf_tolerance, tolerance; /* tolerance: --method auto's, -1: not given */
  double background[PHX_MAX_BANDS];
  int nbackground;
  double region[6];
  int has_region;
  int no_centre_cells, no_centre_sums;
  cli_camera cam;
} render_opts;

enum { MODEL_TF, MODEL_XRAY, MODEL_EMISSION };
enum { METHOD_HEX, METHOD_EXACT, METHOD_TETS, METHOD_REFERENCE, METHOD_AUTO };

static int parse_size(int *w, int *h, const char *s) {
  char *end;
  const long a = strtol(s, &end, 10);
  if (end == s || *end != 'x') return 0;
  const char *t = end + 1;
  const long b = strtol(t, &end, 10);
  if (end == t || *end || a < 1 || b < 1 || a > 16384 || b > 16384) return 0;
  *w = (int)a;
  *h = (int)b;
  return 1;
}

/* The cell array a name selects in block b, with its component count (bands). Built-in
 * grids have kappa and emission; grid files have whatever cell arrays they carry. */
static int pick_array(const double **out, int *bands, const cli_input *in, size_t b,
                      const char *name, const char *option) {
  if (in->is_gen) {
    *bands = in->gen.nbands;
    if (!strcmp(name, "kappa")) *out = in->gen.kappa;
    else if (!strcmp(name, "emission")) *out = in->gen.emission;
    else
      return cli_error("%s: no cell array '%s' (the grid's cell arrays: kappa, emission; name "
                       "one with %s NAME)",
                       option, name, option);
    return 0;
  }
  const phx_grid_array *arr = phx_grid_find_array(&in->grid, b, name, PHX_CELL_DATA);
  if (!arr) {
    char names[512] = "";
    phx_grid_array_names(&in->grid, names, sizeof names, PHX_CELL_DATA);
    const int point = phx_grid_find_array(&in->grid, b, name, PHX_POINT_DATA) != NULL;
    return cli_error("%s: no cell array '%s'%s (the grid's cell arrays: %s; name one with %s "
                     "NAME)",
                     option, name, point ? " (it is a point array: --model tf colours it)" : "",
                     names[0] ? names : "none", option);
  }
  if (arr->components < 1 || arr->components > PHX_MAX_BANDS)
    return cli_error("%s: '%s' has %d components (1 to %d give 1 to %d bands)", option, name,
                     arr->components, PHX_MAX_BANDS, PHX_MAX_BANDS);
  *out = arr->values;
  *bands = arr->components;
  return 0;
}

/* Checks OUT's format before any work: .exr, .npy and .png hold 1-4 bands, .pfm 1 or 3. */
static int check_output(const char *out, int bands) {
  const char *dot = strrchr(out, '.');
  const char *ext = dot ? dot + 1 : "";
  if (!strcasecmp(ext, "exr") || !strcasecmp(ext, "npy") || !strcasecmp(ext, "png")) return 0;
  if (!strcasecmp(ext, "pfm")) {
    if (bands == 1 || bands == 3) return 0;
    return cli_error("%s: .pfm holds 1 or 3 bands, this image has %d (use .exr or .npy)", out,
                     bands);
  }
  return cli_error("%s: cannot write .%s (use .exr, .pfm, .npy or .png)", out, ext);
}

/* The scalar a name selects in block b, as one double per point or cell in scal (owned
 * by the caller): NAME is a point or cell array, NAME:K its component K, and a NAME of
 * several components gives their magnitude (ParaView's default). */
static int pick_scalars(double **scal, int *on_cells, const cli_input *in, size_t b,
                        const char *spec) {
  char name[256];
  snprintf(name, sizeof name, "%s", spec);
  char *colon = strrchr(name, ':');
  long comp = -1;
  if (colon) {
    char *end;
    comp = strtol(colon + 1, &end, 10);
    if (end == colon + 1 || *end || comp < 0) return cli_error("--scalars: bad component in '%s'", spec);
    *colon = '\0';
  }
  const double *values = NULL;
  int ncomp = 1;
  int64_t count = 0;
  const phx_block *B = &in->blocks[b];
  const int64_t np = B->dims[0] * B->dims[1] * B->dims[2];
  const int64_t nc = (B->dims[0] - 1) * (B->dims[1] - 1) * (B->dims[2] - 1);
  if (in->is_gen) {
    if (!strcmp(name, "density")) values = in->gen.density, *on_cells = 0, count = np;
    else if (!strcmp(name, "kappa")) values = in->gen.kappa, *on_cells = 1, count = nc;
    else if (!strcmp(name, "emission")) values = in->gen.emission, *on_cells = 1, count = nc;
    else return cli_error("--scalars: no array '%s' (the grid has: density (points), kappa, "
                          "emission (cells))", name);
    if (*on_cells) ncomp = in->gen.nbands;
  } else {
    const phx_grid_array *arr = phx_grid_find_array(&in->grid, b, name, PHX_POINT_DATA);
    if (!arr) arr = phx_grid_find_array(&in->grid, b, name, PHX_CELL_DATA);
    if (!arr) {
      char names[512] = "";
      phx_grid_array_names(&in->grid, names, sizeof names, PHX_ANY_DATA);
      return cli_error("--scalars: block %zu has no array '%s' (the grid's arrays: %s)", b, name,
                       names[0] ? names : "none");
    }
    values = arr->values;
    ncomp = arr->components;
    *on_cells = arr->association == PHX_CELL_DATA;
    count = *on_cells ? nc : np;
  }
  if (comp >= ncomp) return cli_error("--scalars: '%s' has %d components", name, ncomp);
  *scal = (double *)malloc((size_t)(count > 0 ? count : 1) * sizeof(double));
  if (!*scal) return cli_error("out of memory");
  for (int64_t t = 0; t < count; ++t) {
    const double *v = values + t * ncomp;
    if (comp >= 0 || ncomp == 1) {
      (*scal)[t] = v[comp >= 0 ? comp : 0];
    } else {
      double m = 0;
      for (int c = 0; c < ncomp; ++c) m += v[c] * v[c];
      (*scal)[t] = sqrt(m);
    }
  }
  return 0;
}

/* The default --scalars: density on built-in grids, else the first point array of block
 * 0, else its first cell array. */
static const char *default_scalars(const cli_input *in) {
  if (in->is_gen) return "density";
  if (in->grid.nblocks == 0) return NULL;
  for (int pass = 0; pass < 2; ++pass)
    for (size_t a = 0; a < in->grid.narrays[0]; ++a)
      if (in->grid.arrays[0][a].association == (pass ? PHX_CELL_DATA : PHX_POINT_DATA))
        return in->grid.arrays[0][a].name;
  return NULL;
}

/* The transfer function of --tf / --tf-range for scalars of range [lo, hi], with the
 * default unit distance, ParaView's approximate cell length: the bounds' diagonal over the
 * cube root of the cell count. */
static int make_tf(cli_tf *tf, const render_opts *o, const cli_input *in, double lo, double hi) {
  char err[512];
  if (o->tf_file) {
    if (cli_tf_read(tf, o->tf_file, err, sizeof err)) return cli_error("%s", err);
  } else if (cli_tf_default(tf)) {
    return cli_error("out of memory");
  }
  const char *range = o->tf_range ? o->tf_range : o->tf_file ? NULL : "data";
  if (range) {
    double a = lo, b = hi;
    if (strcmp(range, "data")) {
      double v[2];
      if (!cli_parse_numbers(v, 2, range) || !(v[1] > v[0])) {
        cli_tf_free(tf);
        return cli_error("--tf-range wants data or LO,HI with LO < HI, got '%s'", range);
      }
      a = v[0];
      b = v[1];
    }
    if (!(b > a)) b = a + 1; /* constant data */
    cli_tf_rescale(tf, a, b);
  }
  if (!tf->has_unit_distance) {
    double d2 = 0, cells = 0;
    for (int a = 0; a < 3; ++a)
      d2 += (in->bounds[2 * a + 1] - in->bounds[2 * a]) * (in->bounds[2 * a + 1] - in->bounds[2 * a]);
    for (size_t b = 0; b < in->nblocks; ++b) {
      const phx_block *B = &in->blocks[b];
      cells += (double)(B->dims[0] - 1) * (double)(B->dims[1] - 1) * (double)(B->dims[2] - 1);
    }
    tf->tf.unit_distance = sqrt(d2) / cbrt(cells > 1 ? cells : 1);
    if (!(tf->tf.unit_distance > 0)) tf->tf.unit_distance = 1;
  }
  return 0;
}


/* The grid file's cell array `name` in block 0, if any (built-in grids have kappa and
 * emission). */
static int has_cell_array(const cli_input *in, const char *name) {
  if (in->is_gen) return !strcmp(name, "kappa") || !strcmp(name, "emission");
  return phx_grid_find_array(&in->grid, 0, name, PHX_CELL_DATA) != NULL;
}

/* "--model emission" without an emission array: say what the grid has and how to pick. */
static int no_emission_error(const cli_input *in, const char *input) {
  char cells[512] = "", points[512] = "";
  phx_grid_array_names(&in->grid, cells, sizeof cells, PHX_CELL_DATA);
  phx_grid_array_names(&in->grid, points, sizeof points, PHX_POINT_DATA);
  return cli_error("%s: --model emission needs an emission cell array and the grid has none "
                   "named 'emission' (its cell arrays: %s; point arrays: %s): name one with "
                   "--emission-array NAME, or colour a point array with --model tf",
                   input, cells[0] ? cells : "none", points[0] ? points : "none");
}

static int render_with(const render_opts *o, cli_input *in, double **unit, double **scal) {
  /* The model: as given, else tf over the default scalars, else xray (kappa = 1). */
  const int tf_options = o->scalars || o->tf_file || o->tf_range || o->tf_tolerance > 0 ||
                         o->tf_integration >= 0 || o->tf_samples > 0;
  const char *scalars_name = o->scalars ? o->scalars : default_scalars(in);
  int model = o->model;
  if (model < 0) model = scalars_name || tf_options ? MODEL_TF : MODEL_XRAY;
  const int absorb = model == MODEL_XRAY, tfm = model == MODEL_TF;
  const int reference = o->method == METHOD_REFERENCE;
  phx_raycast_block rb[64];
  memset(rb, 0, sizeof rb);
  if (in->nblocks > sizeof rb / sizeof rb[0])
    return cli_error("%s: %zu blocks (at most 64 for now)", o->input, in->nblocks);
  int nbands = 1;
  double srange[2] = {INFINITY, -INFINITY};
  int scalars_on_cells = 0;
  for (size_t b = 0; b < in->nblocks && tfm; ++b) {
    rb[b].block = in->blocks[b];
    if (!scalars_name)
      return cli_error("%s: --model tf needs a point or cell array, and the grid has none",
                       o->input);
    if (pick_scalars(&scal[b], &rb[b].scalars_on_cells, in, b, scalars_name))
      return PHX_EXIT_USAGE;
    scalars_on_cells = rb[b].scalars_on_cells;
    rb[b].scalars = scal[b];
    const phx_block *B = &in->blocks[b];
    const int64_t n = rb[b].scalars_on_cells
                          ? (B->dims[0] - 1) * (B->dims[1] - 1) * (B->dims[2] - 1)
                          : B->dims[0] * B->dims[1] * B->dims[2];
    for (int64_t t = 0; t < n; ++t) {
      if (!isfinite(scal[b][t])) continue; /* the scene names it */
      srange[0] = fmin(srange[0], scal[b][t]);
      srange[1] = fmax(srange[1], scal[b][t]);
    }
    nbands = 3;
  }
  /* Cell data per block: kappa (or a unit absorber) and, for emission, the emission. */
  const char *ext = o->ext_array ? o->ext_array : has_cell_array(in, "kappa") ? "kappa" : NULL;
  const char *emi = NULL;
  if (model == MODEL_EMISSION) {
    emi = o->emi_array ? o->emi_array : "emission";
    if (!o->emi_array && !has_cell_array(in, "emission")) return no_emission_error(in, o->input);
  }
  for (size_t b = 0; b < in->nblocks && !tfm; ++b) {
    rb[b].block = in->blocks[b];
    rb[b].emission = NULL;
    int kb = 1, eb = 1;
    if (ext) {
      if (pick_array(&rb[b].kappa, &kb, in, b, ext, "--extinction-array")) return PHX_EXIT_USAGE;
    } else {
      /* No extinction array: a unit absorber (kappa = 1). */
      const phx_block *B = &in->blocks[b];
      const int64_t n = (B->dims[0] - 1) * (B->dims[1] - 1) * (B->dims[2] - 1);
      unit[b] = (double *)malloc((size_t)(n > 0 ? n : 1) * sizeof(double));
      if (!unit[b]) return cli_error("out of memory");
      for (int64_t c = 0; c < n; ++c) unit[b][c] = 1.0;
      rb[b].kappa = unit[b];
    }
    if (emi && pick_array(&rb[b].emission, &eb, in, b, emi, "--emission-array"))
      return PHX_EXIT_USAGE;
    if (emi && eb != kb)
      return cli_error("--emission-array '%s' has %d components, --extinction-array '%s' %d",
                       emi, eb, ext ? ext : "(kappa = 1)", kb);
    if (b > 0 && kb != nbands)
      return cli_error("%s: block %zu has %d bands, block 0 has %d", o->input, b, kb, nbands);
    nbands = kb;
  }
  if (check_output(o->out, nbands)) return PHX_EXIT_USAGE;
  if (o->nbackground > 1 && o->nbackground != nbands)
    return cli_error("--background: %d values for an image of %d bands (give 1 or %d)",
                     o->nbackground, nbands, nbands);
  cli_tf tf;
  memset(&tf, 0, sizeof tf);
  if (tfm && make_tf(&tf, o, in, srange[0], srange[1])) return PHX_EXIT_USAGE;
  phx_camera_desc cam;
  phx_view view;
  char err[512];
  if (cli_view(&view, &cam, &o->cam, in->bounds)) {
    cli_tf_free(&tf);
    return PHX_EXIT_USAGE;
  }
  if (o->model < 0 && !o->quiet) {
    /* What the defaults chose, so that a surprising picture explains itself. */
    if (tfm)
      fprintf(stderr,
              "phx: note: --model tf of the %s array '%s' (range %g to %g) through '%s', "
              "--method %s (defaults; see phx render --help)\n",
              scalars_on_cells ? "cell" : "point", scalars_name, srange[0], srange[1], tf.name,
              methods[o->method]);
    else
      fprintf(stderr,
              "phx: note: the grid has no point or cell arrays: --model xray with %s, "
              "--method %s (defaults; see phx render --help)\n",
              ext ? ext : "kappa = 1", methods[o->method]);
  }
  const size_t count = (size_t)o->width * (size_t)o->height * (size_t)nbands;
  double *pixels = (double *)malloc(count * sizeof(double));
  phx_image im;
  memset(&im, 0, sizeof im);
  if (!pixels || phx_image_alloc(&im, o->width, o->height, nbands) != PHX_OK) {
    free(pixels);
    cli_tf_free(&tf);
    return cli_error("out of memory for a %dx%d image", o->width, o->height);
  }
  phx_raycast_stats st;
  memset(&st, 0, sizeof st);
  cli_gpu_report gr;
  memset(&gr, 0, sizeof gr);
  int rs = 0;
  if (reference) {
    phx_raycast_scene *scene = NULL;
    if (phx_raycast_scene_create(&scene, err, sizeof err, rb, in->nblocks, nbands) != PHX_OK) {
      free(pixels);
      phx_image_free(&im);
      cli_tf_free(&tf);
      return cli_error("%s: %s", o->input, err);
    }
    progress_out prog = {phx_seconds(), isatty(2), -1};
    phx_raycast_desc rd = {
        .width = o->width,
        .height = o->height,
        .face_model = o->face == 1 ? PHX_FACE_TRIANGLES : PHX_FACE_BILINEAR,
        .quantity = absorb ? PHX_QUANTITY_OPTICAL_DEPTH : PHX_QUANTITY_RADIANCE,
        .threads = o->threads,
        .progress = o->quiet ? NULL : show_progress,
        .progress_user = &prog,
        .tf = tfm ? &tf.tf : NULL,
        .tf_tolerance = o->tf_tolerance};
    for (int b = 0; b < nbands && o->nbackground; ++b)
      rd.background[b] = o->background[o->nbackground > 1 ? b : 0];
    rs = phx_raycast_image(pixels, count, &st, scene, &view, &rd);
    phx_raycast_scene_destroy(scene);
    if (rs >= 0) warn_reference(&st, o->quiet);
    if (rs < 0) {
      free(pixels);
      phx_image_free(&im);
      cli_tf_free(&tf);
      return cli_error("render failed: %s", phx_status_string(rs));
    }
  } else {
    cli_gpu_desc gd;
    memset(&gd, 0, sizeof gd);
    gd.width = o->width;
    gd.height = o->height;
    gd.threads = o->threads;
    gd.tets = o->method == METHOD_TETS;
    gd.exact = o->method == METHOD_EXACT;
    gd.auto_thickness = o->method == METHOD_AUTO;
    gd.tolerance = o->tolerance;
    gd.no_centre_cells = o->no_centre_cells;
    gd.no_centre_sums = o->no_centre_sums;
    gd.repeat = o->repeat;
    gd.sort = o->sort >= 0 ? sort_modes[o->sort] : NULL;
    gd.tf = tfm ? &tf.tf : NULL;
    gd.tf_samples = o->tf_samples;
    gd.tf_integration = o->tf_integration == 1   ? PHX_GL_TF_AVERAGE
                        : o->tf_integration == 2 ? PHX_GL_TF_PIECES
                        : o->tf_integration == 3 ? PHX_GL_TF_AUTO
                                                 : PHX_GL_TF_PREINTEGRATED;
    gd.emission = !absorb;
    gd.region = o->has_region ? o->region : NULL;
    for (int b = 0; b < nbands && o->nbackground; ++b)
      gd.background[b] = o->background[o->nbackground > 1 ? b : 0];
    rs = cli_render_gpu(pixels, &gr, rb, in->nblocks, nbands, &view, &gd);
    if (!rs && gr.warning[0] && !o->quiet) fprintf(stderr, "phx: warning: %s\n", gr.warning);
    if (rs) {
      free(pixels);
      phx_image_free(&im);
      cli_tf_free(&tf);
      if (rs == PHX_EXIT_FAIL)
        fprintf(stderr, "phx: (--method reference renders on the CPU without GL)\n");
      return rs;
    }
  }
  /* PNG is a display image: intensity for xray, tone-mapped radiance otherwise. */
  const size_t len = strlen(o->out);
  const int png = len >= 4 && !strcasecmp(o->out + len - 4, ".png");
  const int intensity = absorb && (png || o->quantity != 1);
  for (size_t k = 0; k < count; ++k)
    im.data[k] = (float)(intensity ? o->source * exp(-pixels[k]) : pixels[k]);
  free(pixels);
  int ws;
  if (png) {
    /* tf colours are display colours, as in VTK: clamped, not tone-mapped or encoded. */
    const phx_display_desc dd = {.mode = absorb || tfm ? PHX_DISPLAY_INTENSITY
                                                       : PHX_DISPLAY_RADIANCE,
                                 .linear = tfm};
    ws = phx_image_to_display(&im, &im, &dd); /* in place */
    if (ws == PHX_OK) ws = phx_image_write(&im, o->out, err, sizeof err);
    else snprintf(err, sizeof err, "%s: cannot map the image for display", o->out);
  } else {
    ws = phx_image_write(&im, o->out, err, sizeof err);
  }
  phx_image_free(&im);
  if (ws != PHX_OK) {
    cli_tf_free(&tf);
    fprintf(stderr, "phx: %s\n", err);
    return PHX_EXIT_USAGE;
  }
  cJSON *root = cli_json_object();
  cli_json_str(root, "output", o->out);
  cli_json_num(root, "width", o->width);
  cli_json_num(root, "height", o->height);
  cli_json_num(root, "bands", nbands);
  cli_json_str(root, "model", models[model]);
  cli_json_str(root, "quantity", absorb ? (intensity ? "intensity" : "optical-depth") : "radiance");
  cli_json_str(root, "method", methods[o->method]);
  if (o->method == METHOD_AUTO || o->tf_integration == 3)
    cli_json_num(root, "tolerance", o->tolerance);
  cli_json_put(root, "camera", cli_json_camera(&cam));
  if (tfm) {
    double trange[2];
    phx_tf_range(trange, &tf.tf);
    cli_json_str(root, "scalars", scalars_name);
    cli_json_str(root, "scalars_association", scalars_on_cells ? "cells" : "points");
    cli_json_put(root, "scalar_range", cJSON_CreateDoubleArray(srange, 2));
    cli_json_str(root, "tf", tf.name);
    cli_json_put(root, "tf_range", cJSON_CreateDoubleArray(trange, 2));
    cli_json_num(root, "unit_distance", tf.tf.unit_distance);
  } else {
    cli_json_str(root, "extinction_array", ext ? ext : "(kappa = 1)");
    if (emi) cli_json_str(root, "emission_array", emi);
  }
  cli_tf_free(&tf);
  if (!reference) {
    cli_gpu_report_json(root, &gr);
    return cli_json_print(root);
  }
  cli_json_str(root, "face_model", face_models[o->face]);
  cJSON *sort = cli_json_object();
  cli_json_str(sort, "mode", "exact per ray");
  cli_json_put(root, "sort", sort);
  if (tfm) {
    cli_json_num(root, "tf_tolerance", o->tf_tolerance > 0 ? o->tf_tolerance : 1e-5);
    cli_json_num(root, "tf_samples", (double)st.tf_samples);
    cli_json_num(root, "newton_failures", (double)st.tf_newton_failures);
  }
  cli_json_num(root, "segments", (double)st.segments);
  cli_json_num(root, "broken_walks", (double)st.broken_walks);
  cli_json_num(root, "long_walks", (double)st.long_walks);
  cli_json_num(root, "broken_rays", (double)st.broken_rays);
  cli_json_num(root, "frame_seconds", st.seconds);
  cli_json_num(root, "seconds", st.seconds);
  return cli_json_print(root);
}

/* An option given that the chosen model or method would ignore: say so rather than ignore
 * it. dflt: what the default chose, when the user did not choose. */
static int misplaced(const char *option, const char *needs, const char *dflt) {
  if (dflt)
    return cli_error("%s is for %s; the default is %s, so add %s (see phx render --help)",
                     option, needs, dflt, needs);
  return cli_error("%s is for %s (see phx render --help)", option, needs);
}

static int cmd_render(int argc, char **argv) {
  render_opts o;
  memset(&o, 0, sizeof o);
  o.model = o.sort = o.tf_integration = o.quantity = o.face = -1;
  o.method = METHOD_HEX;
  o.width = o.height = 512;
  o.threads = cli_cpu_count();
  o.source = 1;
  o.tolerance = -1;
  int method_given = 0;
  cli_parser p;
  if (cli_parser_init(&p, &render_verb, &o.cam, argc, argv)) return PHX_EXIT_FAIL;
  const char *val;
  int status = -1;
  char *end;
  long long r;
  for (int key; status < 0 && (key = cli_next(&p, &val)) != CLI_END;) {
    switch (key) {
    case CLI_FAIL:
    case CLI_HELP: status = stop_status(key); break;
    case 'o': o.out = val; break;
    case R_Q: o.q = val; break;
    case R_EXT: o.ext_array = val; break;
    case R_EMI: o.emi_array = val; break;
    case R_SCALARS: o.scalars = val; break;
    case R_TF: o.tf_file = val; break;
    case R_TF_RANGE: o.tf_range = val; break;
    case R_MODEL:
      if ((o.model = cli_choice("model", val, models)) < 0) status = PHX_EXIT_USAGE;
      break;
    case R_METHOD:
      if ((o.method = cli_choice("method", val, methods)) < 0) status = PHX_EXIT_USAGE;
      method_given = 1;
      break;
    case R_FACE:
      if ((o.face = cli_choice("face-model", val, face_models)) < 0) status = PHX_EXIT_USAGE;
      break;
    case R_QUANTITY:
      if ((o.quantity = cli_choice("quantity", val, quantities)) < 0) status = PHX_EXIT_USAGE;
      break;
    case R_SORT:
      if ((o.sort = cli_choice("sort", val, sort_modes)) < 0) status = PHX_EXIT_USAGE;
      break;
    case R_TF_INTEGRATION:
      if ((o.tf_integration = cli_choice("tf-integration", val, integrations)) < 0)
        status = PHX_EXIT_USAGE;
      break;
    case R_SIZE:
      if (!parse_size(&o.width, &o.height, val))
        status = cli_error("--size wants WxH (1..16384 each), got '%s'", val);
      break;
    case R_THREADS:
      if ((o.threads = cli_parse_threads(val)) < 0) status = PHX_EXIT_USAGE;
      break;
    case R_SOURCE:
      o.source = strtod(val, &end);
      o.has_source = 1;
      if (end == val || *end || !(o.source > 0) || !isfinite(o.source))
        status = cli_error("--source-intensity wants a positive number, got '%s'", val);
      break;
    case R_TF_SAMPLES:
      if ((r = cli_parse_count("--tf-samples", val, 1, 64)) < 0) status = PHX_EXIT_USAGE;
      o.tf_samples = (int)r;
      break;
    case R_REPEAT:
      if ((r = cli_parse_count("--repeat", val, 1, 256)) < 0) status = PHX_EXIT_USAGE;
      o.repeat = (int)r;
      break;
    case R_TF_TOLERANCE:
      o.tf_tolerance = strtod(val, &end);
      if (end == val || *end || !(o.tf_tolerance >= 1e-12 && o.tf_tolerance <= 1))
        status = cli_error("--tf-tolerance wants a number in [1e-12, 1], got '%s'", val);
      break;
    case R_TOLERANCE:
      o.tolerance = strtod(val, &end);
      if (end == val || *end || !(o.tolerance >= 0 && o.tolerance <= 1))
        status = cli_error("--tolerance wants a number in [0, 1], got '%s'", val);
      break;
    case R_BACKGROUND: {
      int n = 1;
      for (const char *c = val; *c; ++c) n += *c == ',';
      if (n > PHX_MAX_BANDS || !cli_parse_numbers(o.background, n, val))
        status = cli_error("--background wants 1 to %d numbers, got '%s'", PHX_MAX_BANDS, val);
      o.nbackground = n;
      break;
    }
    case R_REGION:
      if (!cli_parse_numbers(o.region, 6, val) || !(o.region[0] < o.region[1]) ||
          !(o.region[2] < o.region[3]) || !(o.region[4] < o.region[5]))
        status = cli_error("--region wants 6 finite numbers X0,X1,Y0,Y1,Z0,Z1 with X0 < X1, "
                           "Y0 < Y1 and Z0 < Z1, got '%s'", val);
      o.has_region = 1;
      break;
    case R_QUIET: o.quiet = 1; break;
    case R_NO_CENTRE: o.no_centre_cells = 1; break;
    case R_NO_SUMS: o.no_centre_sums = 1; break;
    case CLI_POSITIONAL: status = cli_take_input(&p, &o.input, val); break;
    }
  }
  cli_parser_free(&p);
  if (status >= 0) return status;
  if (!o.input) return cli_error("render: give INPUT (see phx render --help)");
  if (!o.out) return cli_error("render: give -o OUT (.exr, .pfm, .npy or .png)");
  /* Options the model or method would ignore are errors; where the model is defaulted
   * (tf), the message says to name the model. */
  const int dm = o.model < 0, model = dm ? MODEL_TF : o.model;
  const int reference = o.method == METHOD_REFERENCE;
  if (model != MODEL_TF && (o.scalars || o.tf_file || o.tf_range || o.tf_tolerance > 0 ||
                            o.tf_integration >= 0 || o.tf_samples))
    return misplaced("--scalars, --tf, --tf-range, --tf-tolerance, --tf-integration and "
                     "--tf-samples",
                     "--model tf", NULL);
  if (model != MODEL_XRAY && (o.quantity >= 0 || o.has_source))
    return misplaced(o.quantity >= 0 ? "--quantity" : "--source-intensity", "--model xray",
                     dm ? "--model tf" : NULL);
  if (model == MODEL_TF && o.ext_array)
    return misplaced("--extinction-array", "--model xray or --model emission",
                     dm ? "--model tf" : NULL);
  if (model != MODEL_EMISSION && o.emi_array)
    return misplaced("--emission-array", "--model emission", dm ? "--model tf" : NULL);
  if (model == MODEL_XRAY && o.nbackground)
    return cli_error("--background is for --model emission and tf (xray's background is "
                     "--source-intensity)");
  if (o.method != METHOD_AUTO && o.tf_integration != 3 && o.tolerance >= 0)
    return misplaced("--tolerance", "--method auto or --tf-integration auto",
                     method_given ? NULL : "--method hex");
  if (!reference && (o.face >= 0 || o.tf_tolerance > 0))
    return misplaced(o.face >= 0 ? "--face-model" : "--tf-tolerance", "--method reference",
                     method_given ? NULL : "--method hex");
  if (reference && (o.repeat || o.sort >= 0 || o.tf_integration >= 0 || o.tf_samples ||
                    o.has_region))
    return misplaced(o.repeat         ? "--repeat"
                     : o.has_region   ? "--region"
                     : o.sort >= 0    ? "--sort"
                                    : "--tf-integration and --tf-samples",
                     "the GPU methods (--method hex, exact, auto or tets)", NULL);
  if (o.face < 0) o.face = 0;
  if (o.quantity < 0) o.quantity = 0;
  if (o.tolerance < 0) o.tolerance = 1e-4; /* --tolerance's default, as its help says */
  if (o.tf_integration == 3 && !(o.tolerance > 0))
    return cli_error("--tf-integration auto needs --tolerance > 0 (the error it may leave)");
  cli_input in;
  const int open_status = cli_input_open(&in, o.input, o.q);
  if (open_status) return open_status;
  double *unit[64] = {NULL}, *scal[64] = {NULL};
  status = render_with(&o, &in, unit, scal);
  for (int b = 0; b < 64; ++b) {
    free(unit[b]);
    free(scal[b]);
  }
  cli_input_close(&in);
  return status;
}

/* ------------------------------------------------------------------- sort */

enum { SO_MODE = CLI_LONG, SO_Q, SO_THREADS, SO_ABUFFER };

static const cli_opt sort_opts_table[] = {
    {"mode", SO_MODE, "auto|none|centroid|mpvo|exact", "auto",
     "the order: none, cell centroids by depth, MPVO on the cell adjacency graph, or exact "
     "(MPVO with an A-buffer of the exterior faces); auto is MPVO for one block with a "
     "convex boundary, else exact"},
    {"abuffer", SO_ABUFFER, "WxH", "256x256",
     "exact: the A-buffer's size, 1..8192 each, at most 2^24 pixels"},
    {"q", SO_Q, "QFILE", NULL, "a PLOT3D solution file for a PLOT3D INPUT"},
    {"threads", SO_THREADS, "N", "all CPUs", "worker threads, 1..1024"},
    {"max-memory", CLI_MAX_MEMORY, "BYTES", "half the RAM", CLI_MAX_MEMORY_HELP},
    {NULL, 0, NULL, NULL, NULL}};

static const cli_verb sort_verb = {
    "sort", "INPUT [options]", "the cells' visibility order for a view (JSON counts)",
    "Compute the visibility order of the cells for the view and print the graph's counts "
    "(edges, exterior faces, layers, cycles broken) as JSON.",
    sort_opts_table, 1, input_note};

static int cmd_sort(int argc, char **argv) {
  const char *input = NULL, *q = NULL;
  int mode = 0, threads = cli_cpu_count(), abw = 0, abh = 0;
  cli_camera cam;
  memset(&cam, 0, sizeof cam);
  cli_parser p;
  if (cli_parser_init(&p, &sort_verb, &cam, argc, argv)) return PHX_EXIT_FAIL;
  const char *val;
  int status = -1;
  for (int key; status < 0 && (key = cli_next(&p, &val)) != CLI_END;) {
    switch (key) {
    case CLI_FAIL:
    case CLI_HELP: status = stop_status(key); break;
    case SO_MODE:
      if ((mode = cli_choice("mode", val, sort_modes)) < 0) status = PHX_EXIT_USAGE;
      break;
    case SO_Q: q = val; break;
    case SO_THREADS:
      if ((threads = cli_parse_threads(val)) < 0) status = PHX_EXIT_USAGE;
      break;
    case SO_ABUFFER:
      if (!parse_size(&abw, &abh, val) || abw > 8192 || abh > 8192 ||
          (double)abw * abh > (double)(1 << 24))
        status = cli_error("--abuffer wants WxH (1..8192 each, at most 2^24 pixels), got '%s'",
                           val);
      break;
    case CLI_POSITIONAL: status = cli_take_input(&p, &input, val); break;
    }
  }
  cli_parser_free(&p);
  if (status >= 0) return status;
  if (!input) return cli_error("sort: give INPUT (see phx sort --help)");
  phx_sort_desc sd;
  memset(&sd, 0, sizeof sd);
  sd.threads = threads;
  const int automode = mode == 0;
  const phx_sort_mode by_index[] = {PHX_SORT_EXACT, PHX_SORT_NONE, PHX_SORT_CENTROID,
                                    PHX_SORT_MPVO, PHX_SORT_EXACT};
  sd.mode = by_index[mode];
  sd.abuffer_width = abw;
  sd.abuffer_height = abh;
  cli_input in;
  const int open_status = cli_input_open(&in, input, q);
  if (open_status) return open_status;
  phx_camera_desc cd;
  phx_view view;
  if (cli_view(&view, &cd, &cam, in.bounds)) {
    cli_input_close(&in);
    return PHX_EXIT_USAGE;
  }
  int64_t nc = 0;
  for (size_t b = 0; b < in.nblocks; ++b) {
    const int64_t *n = in.blocks[b].dims;
    nc += (n[0] - 1) * (n[1] - 1) * (n[2] - 1);
  }
  /* auto: MPVO alone for one block with a convex boundary, else the exact order. */
  const int convex = in.nblocks == 1 && phx_boundary_convex(&in.blocks[0]);
  if (automode && convex) sd.mode = PHX_SORT_MPVO;
  int64_t *order = (int64_t *)malloc((size_t)(nc > 0 ? nc : 1) * sizeof *order);
  int64_t *layers = (int64_t *)malloc((size_t)(nc > 0 ? nc : 1) * sizeof *layers);
  phx_sort_stats st;
  const int r = order && layers ? phx_sort_blocks(order, (size_t)nc, layers, (size_t)nc, &st,
                                                  in.blocks, in.nblocks, &view, &sd)
                                : PHX_E_NOMEM;
  free(order);
  free(layers);
  if (r < 0) {
    status = cli_error("%s: %s", input, phx_status_string(r));
  } else {
    cJSON *root = cli_json_object();
    cli_json_str(root, "input", input);
    cli_json_str(root, "mode", phx_sort_mode_name(sd.mode));
    cli_json_bool(root, "boundary_convex", convex);
    cli_json_num(root, "blocks", (double)in.nblocks);
    cli_json_put(root, "camera", cli_json_camera(&cd));
    cli_json_num(root, "cells", (double)st.cells);
    cli_json_num(root, "edges", (double)st.edges);
    cli_json_num(root, "edge_on_faces", (double)st.edge_on_faces);
    cli_json_num(root, "folded_faces", (double)st.folded_faces);
    cli_json_num(root, "exterior_faces", (double)st.exterior_faces);
    cli_json_num(root, "matched_block_faces", (double)st.matched_block_faces);
    cli_json_num(root, "near_block_faces", (double)st.near_block_faces);
    cli_json_num(root, "propagated_faces", (double)st.propagated_faces);
    cli_json_num(root, "abuffer_edges", (double)st.abuffer_edges);
    cli_json_num(root, "abuffer_entries", (double)st.abuffer_entries);
    cli_json_num(root, "layers", (double)st.layers);
    cli_json_num(root, "cycles_broken", (double)st.cycles_broken);
    cli_json_num(root, "seconds", st.seconds);
    status = cli_json_print(root);
  }
  cli_input_close(&in);
  return status;
}

/* ----------------------------------------------------------------- export */

static const cli_opt export_opts_table[] = {
    {"output", 'o', "OUT.vts", NULL, "the VTK XML structured grid file to write; required"},
    {"max-memory", CLI_MAX_MEMORY, "BYTES", "half the RAM", CLI_MAX_MEMORY_HELP},
    {NULL, 0, NULL, NULL, NULL}};

static const cli_verb export_verb = {
    "export", "gen:NAME[?KEY=VALUE&...] -o OUT.vts", "write a built-in grid as a .vts file",
    "Write a built-in grid as a VTK XML structured grid, with the point array density and "
    "the cell arrays kappa and emission (what phx render uses for built-in grids).",
    export_opts_table, 0,
    "grids: gen:shell, gen:warpedbox, gen:slabs, gen:random (their keys: see the docs).\n"};

static int cmd_export(int argc, char **argv) {
  const char *spec = NULL, *out = NULL;
  cli_parser p;
  if (cli_parser_init(&p, &export_verb, NULL, argc, argv)) return PHX_EXIT_FAIL;
  const char *val;
  int status = -1;
  for (int key; status < 0 && (key = cli_next(&p, &val)) != CLI_END;) {
    switch (key) {
    case CLI_FAIL:
    case CLI_HELP: status = stop_status(key); break;
    case 'o': out = val; break;
    case CLI_POSITIONAL:
      if (spec) status = cli_error("export: give one built-in grid ('%s' and '%s')", spec, val);
      spec = val;
      break;
    }
  }
  cli_parser_free(&p);
  if (status >= 0) return status;
  if (!spec || strncmp(spec, "gen:", 4))
    return cli_error("export: give a built-in grid gen:NAME[?...] (see phx export --help)");
  if (!out) return cli_error("export: give the output file with -o OUT.vts");
  const size_t n = strlen(out);
  if (n < 4 || strcmp(out + n - 4, ".vts"))
    return cli_error("export: %s: the output must be a .vts file", out);
  phx_gen_grid g;
  char err[512];
  if (phx_gen_parse(&g, err, sizeof err, spec) != PHX_OK) {
    phx_gen_free(&g);
    return cli_error("%s", err);
  }
  if (cli_gen_fits_memory(&g)) {
    phx_gen_free(&g);
    return PHX_EXIT_USAGE;
  }
  const int s = phx_gen_write_vts(&g, out, err, sizeof err);
  phx_gen_free(&g);
  if (s != PHX_OK) return cli_error("%s", err);
  return PHX_EXIT_OK;
}

/* ---------------------------------------------------------------- compare */

enum { CO_MASK = CLI_LONG };

static const cli_opt compare_opts_table[] = {
    {"mask-nonzero", CO_MASK, NULL, NULL,
     "count only the pixels where some band of A or B is nonzero (the default counts every "
     "pixel)"},
    {NULL, 0, NULL, NULL, NULL}};

static const cli_verb compare_verb = {
    "compare", "A B [options]", "RMSE and max error of two float images (JSON)",
    "Compare two float images (.exr, .pfm, .npy or .png) and print the RMSE, the max "
    "absolute and relative errors, the means and the worst pixel as JSON; exit 1 when their "
    "sizes or bands differ.",
    compare_opts_table, 0, NULL};

static int cmd_compare(int argc, char **argv) {
  const char *a = NULL, *b = NULL;
  int mask = 0;
  cli_parser p;
  if (cli_parser_init(&p, &compare_verb, NULL, argc, argv)) return PHX_EXIT_FAIL;
  const char *val;
  int status = -1;
  for (int key; status < 0 && (key = cli_next(&p, &val)) != CLI_END;) {
    switch (key) {
    case CLI_FAIL:
    case CLI_HELP: status = stop_status(key); break;
    case CO_MASK: mask = 1; break;
    case CLI_POSITIONAL:
      if (!a) a = val;
      else if (!b) b = val;
      else status = cli_error("compare: give exactly two images (a third: '%s')", val);
      break;
    }
  }
  cli_parser_free(&p);
  if (status >= 0) return status;
  if (!a || !b) return cli_error("compare: give two images A B (see phx compare --help)");
  phx_image ia, ib;
  memset(&ia, 0, sizeof ia);
  memset(&ib, 0, sizeof ib);
  char err[512];
  if (phx_image_read(&ia, a, err, sizeof err) != PHX_OK ||
      phx_image_read(&ib, b, err, sizeof err) != PHX_OK) {
    phx_image_free(&ia);
    phx_image_free(&ib);
    fprintf(stderr, "phx: %s\n", err);
    return PHX_EXIT_USAGE;
  }
  phx_image_diff d;
  const int s = phx_image_compare(&d, &ia, &ib, mask);
  if (s != PHX_OK) {
    fprintf(stderr, "phx: compare: %s is %dx%dx%d, %s is %dx%dx%d\n", a, ia.width, ia.height,
            ia.bands, b, ib.width, ib.height, ib.bands);
    phx_image_free(&ia);
    phx_image_free(&ib);
    return PHX_EXIT_FAIL;
  }
  phx_image_free(&ia);
  phx_image_free(&ib);
  cJSON *root = cli_json_object();
  cli_json_num(root, "rmse", d.rmse);
  cli_json_num(root, "max_abs", d.max_abs);
  cli_json_num(root, "max_rel", d.max_rel);
  cli_json_num(root, "mean_a", d.mean_a);
  cli_json_num(root, "mean_b", d.mean_b);
  const int px[3] = {d.max_i, d.max_j, d.max_band};
  cli_json_put(root, "max_pixel", cJSON_CreateIntArray(px, 3));
  cli_json_num(root, "pixels", (double)d.count);
  return cli_json_print(root);
}

/* ------------------------------------------------------------------- main */

typedef struct verb_entry {
  const cli_verb *verb;
  int (*run)(int argc, char **argv);
} verb_entry;

static const verb_entry verbs[] = {
    {&render_verb, cmd_render}, {&stats_verb, cmd_stats},     {&sort_verb, cmd_sort},
    {&export_verb, cmd_export}, {&compare_verb, cmd_compare},
};
enum { NVERBS = sizeof verbs / sizeof verbs[0] };

static void usage(FILE *out) {
  fputs("usage: phx VERB [options]   (phx VERB --help: the verb's options and defaults)\n"
        "verbs:\n",
        out);
  for (int k = 0; k < NVERBS; ++k) {
    const cli_verb *v = verbs[k].verb;
    fprintf(out, "  %-8s %s\n", v->name, v->summary);
  }
  fputs("other: phx --help, phx --version, phx help VERB\n", out);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    usage(stderr);
    return PHX_EXIT_USAGE;
  }
  const char *name = argv[1];
  if (!strcmp(name, "--help") || !strcmp(name, "-h") || (!strcmp(name, "help") && argc == 2)) {
    usage(stdout);
    return PHX_EXIT_OK;
  }
  if (!strcmp(name, "--version")) {
    printf("phx %d.%d\n", PHX_VERSION_MAJOR, PHX_VERSION_MINOR);
    return PHX_EXIT_OK;
  }
  const int help = !strcmp(name, "help");
  if (help) name = argv[2];
  for (int k = 0; k < NVERBS; ++k)
    if (!strcmp(name, verbs[k].verb->name)) {
      if (help) {
        cli_verb_help(stdout, verbs[k].verb);
        return PHX_EXIT_OK;
      }
      return verbs[k].run(argc - 1, argv + 1);
    }
  return cli_error("unknown verb '%s' (see phx --help)", name);
}
