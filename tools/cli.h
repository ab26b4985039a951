/* cli.h - what every phx verb shares: camera options, errors, small JSON helpers. */
#ifndef PHX_CLI_H
#define PHX_CLI_H

#include <stdio.h>

#include "phx.h"
#include "phx_io.h"

/* Exit statuses: 0 success, 1 internal failure, 2 bad usage or bad input. */
enum { PHX_EXIT_OK = 0, PHX_EXIT_FAIL = 1, PHX_EXIT_USAGE = 2 };

/* Camera options as vtkCamera spells them; unset ones come from ResetCamera. */
typedef struct cli_camera {
  int has_position, has_focal, has_up, has_scale, has_angle;
  double position[3], focal[3], up[3];
  double parallel_scale, view_angle;
} cli_camera;

/* Prints "phx: message" on one line to stderr. Returns PHX_EXIT_USAGE. */
int cli_error(const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/*
 * If argv[*i] is a camera option, consumes it and its value (advancing *i) and returns 1;
 * returns 0 when it is not one, -1 (after printing the error) for a malformed value.
 */
int cli_camera_option(cli_camera *cam, int *i, int argc, char **argv);

/*
 * The camera for the given bounds: vtkRenderer::ResetCamera's (looking down -z,
 * perspective, 30 degrees), with every option the user gave applied on top.
 * --parallel-scale selects a parallel projection, --view-angle a perspective one.
 */
void cli_camera_resolve(phx_camera_desc *out, const cli_camera *cam, const double bounds[6]);

/* cli_camera_resolve, then the view: returns 0, or prints why the camera is invalid and
 * returns PHX_EXIT_USAGE. */
int cli_view(phx_view *view, phx_camera_desc *out, const cli_camera *cam, const double bounds[6]);

/* Parses a positive integer option value; returns -1 after printing an error. */
/* The median of n values (sorted in place); 0 for n = 0. */
double cli_median(double *v, int n);

/* "a,b,..." with exactly n finite numbers and nothing else: 1, else 0. */
int cli_parse_numbers(double *out, int n, const char *s);

long long cli_parse_count(const char *option, const char *value, long long min);

/* The usable CPU count (at least 1). */
int cli_cpu_count(void);

/*
 * A verb's INPUT: a grid file (read through VTK, see phx_io.h) or a built-in grid
 * ("gen:NAME?KEY=VALUE...", see phx_gen_parse), with the bounds of its finite points.
 * Built-in grids also carry their cell arrays kappa and emission.
 */
typedef struct cli_input {
  int is_gen;
  phx_grid grid;
  phx_gen_grid gen;
  const phx_block *blocks;
  size_t nblocks;
  double bounds[6];
} cli_input;

/* Opens INPUT (q: optional PLOT3D solution file). Returns 0, or prints a one-line error
 * naming the input and returns PHX_EXIT_USAGE. */
int cli_input_open(cli_input *in, const char *path, const char *q);
void cli_input_close(cli_input *in);

/* Writes the camera as a JSON object. */
void cli_json_camera(FILE *out, const phx_camera_desc *cam);

/* Writes s as a JSON string literal. */
void cli_json_string(FILE *out, const char *s);

#endif
