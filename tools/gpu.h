/*
 * gpu.h - phx render --method hex|tets: the core's fans through the GL compositor in a
 * headless OSMesa GL 3.3+ core context (no X server).
 */
#ifndef PHX_CLI_GPU_H
#define PHX_CLI_GPU_H

#include <stdio.h>

#include "phx.h"
#include "phx_gl_scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cli_gpu_desc {
  int width, height, threads;
  int tets;     /* --method tets: every cell as tets */
  int exact;    /* --method exact: fans for coverage, exact thickness per fragment */
  int auto_thickness; /* --method auto: per cell, fans within tolerance, else exact */
  double tolerance;   /* --tolerance (phx_frame_desc.tolerance) */
  int emission; /* emission + absorption (else absorption only: optical depth) */
  double background[PHX_MAX_BANDS];
  const char *sort;     /* emission: auto, none, centroid, mpvo (NULL: auto) */
  int repeat; /* frames to render (0: 1); times are the medians of all but the first */
  const phx_tf *tf; /* --model tf (exact only): the blocks' scalars through it, RGB */
  int tf_samples;   /* pieces per fragment segment (0: 8) */
  int tf_integration; /* phx_gl_frame.tf_integration (AUTO takes tolerance) */
  const double *region; /* --region: phx_gl_frame.region (NULL: none) */
  int no_centre_cells;  /* --no-centre-cells: phx_gl_scene_desc.no_centre_cells */
  int no_centre_sums;   /* --no-centre-sums: phx_gl_scene_desc.no_centre_sums */
} cli_gpu_desc;

/* What a GPU render did, for the JSON report. */
typedef struct cli_gpu_report {
  phx_stats cases;
  double classify_seconds, upload_seconds, draw_seconds, read_seconds, total_seconds;
  double frame_seconds; /* one frame, sort to read-back: the median of the warm frames */
  uint64_t triangles, fragments, draws, cells_data;
  uint64_t passes; /* phx_gl_scene_report.passes of the last frame */
  uint64_t points_cells; /* phx_gl_scene_report.points_cells after the last frame */
  int tf_auto;           /* --tf-integration auto: the counts below are given */
  uint64_t tf_whole_cells, tf_cut_cells; /* phx_gl_scene_report's */
  int frames;
  /* The visibility order (emission): mode used, its time and graph. */
  const char *sort;
  double sort_seconds;
  phx_sort_stats sort_stats;
  char renderer[128], version[128];
  char warning[PHX_GL_WARNING_BYTES]; /* phx_gl_scene_warning of the last frame, or "" */
} cli_gpu_report;

/*
 * Renders the blocks (validated like the reference's scene) into image (width x height x
 * nbands doubles, row 0 at the top): optical depth per band, or radiance for emission.
 * Returns 0, or prints a one-line error and returns PHX_EXIT_USAGE (bad data) or
 * PHX_EXIT_FAIL (no usable GL).
 */
int cli_render_gpu(double *image, cli_gpu_report *report, const phx_raycast_block *blocks,
                   size_t nblocks, int nbands, const phx_view *view, const cli_gpu_desc *desc);

/* Adds the report's fields to the JSON object obj (a cJSON object): renderer, phases,
 * counts, cases, and "sort" (the order used, or none). */
struct cJSON;
void cli_gpu_report_json(struct cJSON *obj, const cli_gpu_report *r);

#ifdef __cplusplus
}
#endif

#endif
