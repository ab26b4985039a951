/*
 * phx.c - the Projected Hexahedra command-line tool.
 *
 *   phx stats INPUT [--q QFILE] [camera options] [--threads N] [--no-emit]
 *   phx stats --random N [--seed S] [--mode cube|planar|perturbed] [...]
 *
 * Camera options, shared by every verb, are vtkCamera's:
 *   --position x,y,z --focal-point x,y,z --view-up x,y,z
 *   --parallel-scale S (parallel projection) | --view-angle DEG (perspective)
 * Unset ones come from vtkRenderer::ResetCamera on the grid's bounds (looking down -z).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "phx.h"
#include "phx_io.h"

static const char usage[] =
    "usage: phx <verb> [options]\n"
    "verbs:\n"
    "  stats INPUT [--q QFILE]      classify every cell of a grid file and print JSON counts\n"
    "  stats --random N [--seed S] [--mode cube|planar|perturbed]\n"
    "                               classify N random hexahedra (parallel view along -z)\n"
    "options:\n"
    "  --position x,y,z --focal-point x,y,z --view-up x,y,z\n"
    "  --parallel-scale S | --view-angle DEG   (default: ResetCamera, perspective 30 deg)\n"
    "  --threads N                  worker threads (default: all CPUs)\n"
    "  --no-emit                    classify only, do not build the fans\n"
    "INPUT: .vts, legacy .vtk, .cgns (also .gz), PLOT3D xyz (with --q), .p3d\n";

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void print_stats(const phx_stats *st, double seconds) {
  const uint64_t total = phx_stats_total(st);
  printf("  \"total\": %llu,\n", (unsigned long long)total);
  for (int k = 0; k < PHX_CASE_COUNT_; ++k)
    printf("  \"%s\": %llu,\n", phx_case_name((phx_case)k), (unsigned long long)st->count[k]);
  printf("  \"tets_emitted\": %llu,\n", (unsigned long long)st->tets_emitted);
  printf("  \"fan_fallbacks\": %llu,\n", (unsigned long long)st->fan_fallbacks);
  printf("  \"nonfinite\": %llu,\n", (unsigned long long)st->nonfinite_cells);
  printf("  \"behind_eye\": %llu,\n", (unsigned long long)st->behind_eye_cells);
  printf("  \"triangles\": %llu,\n", (unsigned long long)st->triangles);
  printf("  \"seconds\": %.6f,\n", seconds);
  printf("  \"cells_per_second\": %.0f\n", seconds > 0 ? (double)total / seconds : 0.0);
}

typedef struct stats_opts {
  const char *input, *q, *mode_name;
  long long random, seed;
  int threads, emit;
  cli_camera cam;
} stats_opts;

static int stats_random(const stats_opts *o) {
  phx_random_mode mode = PHX_RANDOM_CUBE;
  if (!strcmp(o->mode_name, "planar")) mode = PHX_RANDOM_PLANAR;
  else if (!strcmp(o->mode_name, "perturbed")) mode = PHX_RANDOM_PERTURBED;
  else if (strcmp(o->mode_name, "cube"))
    return cli_error("--mode wants cube, planar or perturbed, got '%s'", o->mode_name);
  /* The paper's experiment: parallel projection along -z onto the unit cube's region. */
  cli_camera cam = o->cam;
  if (!cam.has_scale && !cam.has_angle) {
    cam.has_scale = 1;
    cam.parallel_scale = 1;
  }
  const double bounds[6] = {0, 1, 0, 1, 0, 1};
  phx_camera_desc desc;
  cli_camera_resolve(&desc, &cam, bounds);
  phx_view view;
  if (phx_view_init(&view, &desc) != PHX_OK) return cli_error("invalid camera");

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
    const double t0 = now(); /* only classification (and emission) is timed */
    const int s = phx_classify_cells(&st, cells, NULL, (size_t)n, &view, &bd);
    seconds += now() - t0;
    if (s != PHX_OK) {
      free(cells);
      return cli_error("classification failed: %s", phx_status_string(s));
    }
    done += n;
  }
  free(cells);
  printf("{\n  \"input\": \"random\",\n  \"mode\": \"%s\",\n  \"seed\": %lld,\n", o->mode_name,
         o->seed);
  printf("  \"camera\": ");
  cli_json_camera(stdout, &desc);
  printf(",\n  \"threads\": %d,\n  \"emit\": %s,\n", o->threads, o->emit ? "true" : "false");
  print_stats(&st, seconds);
  printf("}\n");
  return PHX_EXIT_OK;
}

static int stats_file(const stats_opts *o) {
  phx_grid grid;
  memset(&grid, 0, sizeof grid);
  char err[1024];
  const int rs = phx_grid_read(&grid, o->input, o->q, err, sizeof err);
  if (rs != PHX_OK) {
    fprintf(stderr, "phx: %s\n", err);
    return PHX_EXIT_USAGE;
  }
  double bounds[6];
  if (phx_grid_bounds(&grid, bounds) != PHX_OK) {
    phx_grid_free(&grid);
    return cli_error("%s: no finite points", o->input);
  }
  phx_camera_desc desc;
  cli_camera_resolve(&desc, &o->cam, bounds);
  phx_view view;
  if (phx_view_init(&view, &desc) != PHX_OK) {
    phx_grid_free(&grid);
    return cli_error("invalid camera (position equals focal point, or view-up along the "
                     "view direction)");
  }
  phx_stats st;
  memset(&st, 0, sizeof st);
  const phx_batch_desc bd = {.threads = o->threads, .emit = o->emit};
  const double t0 = now();
  for (size_t b = 0; b < grid.nblocks; ++b) {
    const int s = phx_classify_block(&st, &grid.blocks[b], &view, &bd);
    if (s != PHX_OK) {
      phx_grid_free(&grid);
      return cli_error("%s: block %zu: %s", o->input, b, phx_status_string(s));
    }
  }
  const double seconds = now() - t0;
  printf("{\n  \"input\": ");
  cli_json_string(stdout, o->input);
  printf(",\n  \"blocks\": %zu,\n  \"camera\": ", grid.nblocks);
  cli_json_camera(stdout, &desc);
  printf(",\n  \"threads\": %d,\n  \"emit\": %s,\n", o->threads, o->emit ? "true" : "false");
  print_stats(&st, seconds);
  printf("}\n");
  phx_grid_free(&grid);
  return PHX_EXIT_OK;
}

static int cmd_stats(int argc, char **argv) {
  stats_opts o;
  memset(&o, 0, sizeof o);
  o.mode_name = "cube";
  o.seed = 1;
  o.random = -1;
  o.threads = cli_cpu_count();
  o.emit = 1;
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    const int c = cli_camera_option(&o.cam, &i, argc, argv);
    if (c < 0) return PHX_EXIT_USAGE;
    if (c > 0) continue;
    const char *val = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(a, "--random")) {
      if ((o.random = cli_parse_count(a, val, 0)) < 0) return PHX_EXIT_USAGE;
      ++i;
    } else if (!strcmp(a, "--seed")) {
      if ((o.seed = cli_parse_count(a, val, 0)) < 0) return PHX_EXIT_USAGE;
      ++i;
    } else if (!strcmp(a, "--threads")) {
      const long long t = cli_parse_count(a, val, 1);
      if (t < 0) return PHX_EXIT_USAGE;
      if (t > 256) return cli_error("--threads: at most 256");
      o.threads = (int)t;
      ++i;
    } else if (!strcmp(a, "--mode")) {
      if (!val) return cli_error("--mode needs a value");
      o.mode_name = val;
      ++i;
    } else if (!strcmp(a, "--q")) {
      if (!val) return cli_error("--q needs a file");
      o.q = val;
      ++i;
    } else if (!strcmp(a, "--no-emit")) {
      o.emit = 0;
    } else if (a[0] == '-' && a[1] == '-') {
      return cli_error("stats: unknown option %s (see phx --help)", a);
    } else if (!o.input) {
      o.input = a;
    } else {
      return cli_error("stats: more than one INPUT ('%s' and '%s')", o.input, a);
    }
  }
  if (o.random >= 0 && o.input) return cli_error("stats: give INPUT or --random, not both");
  if (o.random >= 0) return stats_random(&o);
  if (!o.input) return cli_error("stats: give INPUT or --random N (see phx --help)");
  return stats_file(&o);
}

int main(int argc, char **argv) {
  if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") ||
      !strcmp(argv[1], "help")) {
    fputs(usage, argc < 2 ? stderr : stdout);
    return argc < 2 ? PHX_EXIT_USAGE : PHX_EXIT_OK;
  }
  if (!strcmp(argv[1], "--version")) {
    printf("phx %d.%d\n", PHX_VERSION_MAJOR, PHX_VERSION_MINOR);
    return PHX_EXIT_OK;
  }
  if (!strcmp(argv[1], "stats")) return cmd_stats(argc - 2, argv + 2);
  return cli_error("unknown verb '%s' (see phx --help)", argv[1]);
}
