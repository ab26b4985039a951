/* gpu.c - phx render's GPU methods on OSMesa (gpu.h). */
#include "gpu.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "phx_gl_scene.h"
#include "phx_gl_osmesa.h"

int cli_render_gpu(double *image, cli_gpu_report *rep, const phx_raycast_block *rb,
                   size_t nblocks, int nbands, const phx_view *view, const cli_gpu_desc *d) {
  const double t_start = phx_seconds();
  memset(rep, 0, sizeof *rep);
  char err[512];
  const int tfm = d->tf != NULL;
  phx_gl_scene_desc sd;
  memset(&sd, 0, sizeof sd);
  if (d->sort && phx_sort_mode_parse(&sd.sort, d->sort) != PHX_OK)
    return cli_error("--sort wants auto, none, centroid, mpvo or exact, got '%s'", d->sort);
  if (phx_raycast_check_blocks(err, sizeof err, rb, nblocks, nbands) != PHX_OK)
    return cli_error("%s", err);
  phx_osmesa *m = NULL;
  if (phx_osmesa_open(&m, err, sizeof err) != PHX_OK) {
    fprintf(stderr, "phx: %s\n", err);
    return PHX_EXIT_FAIL;
  }
  /* The data are uploaded once, as a renderer does; each frame sorts, classifies, draws. */
  int status = 0;
  float *rgba = NULL;
  double *times = NULL;
  phx_gl_scene *scene = NULL;
  if (phx_gl_scene_create(&scene, err, sizeof err, phx_osmesa_getproc, NULL) != PHX_OK) {
    status = cli_error("GL: %s", err);
    goto done;
  }
  if (phx_gl_scene_set_blocks(scene, err, sizeof err, rb, nblocks, nbands) != PHX_OK ||
      phx_gl_scene_set_tf(scene, err, sizeof err, d->tf, 4096) != PHX_OK) {
    status = cli_error("%s", err);
    goto done;
  }
  phx_gl *gl = phx_gl_scene_gl(scene);
  snprintf(rep->renderer, sizeof rep->renderer, "%s", phx_gl_renderer(gl));
  snprintf(rep->version, sizeof rep->version, "%s", phx_gl_version(gl));
  sd.width = d->width;
  sd.height = d->height;
  sd.threads = d->threads;
  sd.model = tfm ? PHX_GL_TF : d->emission ? PHX_GL_EMISSION : PHX_GL_ABSORPTION;
  sd.thickness = d->exact ? PHX_GL_EXACT : PHX_GL_FANS;
  sd.tets = d->tets;
  sd.auto_thickness = d->auto_thickness;
  sd.tolerance = d->tolerance;
  sd.tf_samples = d->tf_samples > 0 ? d->tf_samples : 8;
  sd.tf_integration = d->tf_integration;
  sd.region = d->region;
  sd.no_centre_cells = d->no_centre_cells;
  sd.no_centre_sums = d->no_centre_sums;
  for (int k = 0; k < nbands; ++k) sd.background[k] = (float)d->background[k];
  /* --repeat times whole frames, as a camera move costs them: the same camera would
   * otherwise redraw the first frame's order and fans. */
  sd.rebuild = 1;
  const size_t npx = (size_t)d->width * (size_t)d->height;
  rgba = (float *)malloc(npx * 4 * sizeof(float));
  const int repeat = d->repeat > 0 ? d->repeat : 1;
  times = (double *)malloc((size_t)repeat * 6 * sizeof(double));
  if (!rgba || !times) {
    status = cli_error("out of memory for a %dx%d image", d->width, d->height);
    goto done;
  }
  for (int r = 0; r < repeat; ++r) {
    phx_gl_scene_report sr;
    const double t_frame = phx_seconds();
    if (phx_gl_scene_render(scene, &sr, err, sizeof err, view, &sd) != PHX_OK) {
      status = cli_error("%s", err);
      goto done;
    }
    if (phx_gl_read(gl, rgba, npx * 4, &sr.gl) != PHX_OK) {
      status = cli_error("GL: cannot read the image back");
      goto done;
    }
    times[6 * r] = sr.classify_seconds;
    times[6 * r + 1] = sr.gl.upload_seconds;
    times[6 * r + 2] = sr.gl.draw_seconds;
    times[6 * r + 3] = sr.gl.read_seconds;
    times[6 * r + 4] = sr.sort_seconds;
    times[6 * r + 5] = phx_seconds() - t_frame;
    rep->cases = sr.cases;
    rep->passes = sr.passes;
    rep->points_cells = sr.points_cells;
    rep->tf_auto = sd.model == PHX_GL_TF && sd.tf_integration == PHX_GL_TF_AUTO;
    rep->tf_whole_cells = sr.tf_whole_cells;
    rep->tf_cut_cells = sr.tf_cut_cells;
    rep->sort = sr.sorted ? phx_sort_mode_name(sr.sort) : NULL;
    rep->sort_stats = sr.sort_stats;
    rep->triangles = sr.gl.triangles;
    rep->fragments = sr.gl.fragments;
    rep->draws = sr.gl.draws;
    rep->cells_data = sr.cells;
    phx_gl_scene_warning(rep->warning, sizeof rep->warning, &sr, sd.model);
  }
  for (size_t p = 0; p < npx; ++p)
    for (int k = 0; k < nbands; ++k) image[p * (size_t)nbands + (size_t)k] = rgba[4 * p + (size_t)k];
  /* The medians of the warm frames (all but the first, when there are several). */
  {
    double *phase[6] = {&rep->classify_seconds, &rep->upload_seconds, &rep->draw_seconds,
                        &rep->read_seconds, &rep->sort_seconds, &rep->frame_seconds};
    const int first = repeat > 1 ? 1 : 0;
    for (int q = 0; q < 6; ++q) {
      double col[256];
      int n = 0;
      for (int r = first; r < repeat && n < 256; ++r) col[n++] = times[6 * r + q];
      *phase[q] = cli_median(col, n);
    }
  }
  rep->frames = repeat;
done:
  free(times);
  free(rgba);
  phx_gl_scene_destroy(scene);
  phx_osmesa_close(m);
  rep->total_seconds = phx_seconds() - t_start;
  return status;
}

void cli_gpu_report_json(cJSON *o, const cli_gpu_report *r) {
  cli_json_str(o, "renderer", r->renderer);
  cli_json_str(o, "gl_version", r->version);
  cli_json_num(o, "frames", r->frames);
  cli_json_num(o, "frame_seconds", r->frame_seconds);
  cli_json_num(o, "classify_seconds", r->classify_seconds);
  cli_json_num(o, "upload_seconds", r->upload_seconds);
  cli_json_num(o, "draw_seconds", r->draw_seconds);
  cli_json_num(o, "read_seconds", r->read_seconds);
  cli_json_num(o, "triangles", (double)r->triangles);
  cli_json_num(o, "fragments", (double)r->fragments);
  cli_json_num(o, "draws", (double)r->draws);
  /* The run-time warning (phx_gl_scene_warning), also under --quiet: "" when none. */
  cli_json_str(o, "warning", r->warning);
  cJSON *cases = cli_json_object();
  for (int k = 0; k < PHX_CASE_COUNT_; ++k)
    cli_json_num(cases, phx_case_name((phx_case)k), (double)r->cases.count[k]);
  cli_json_put(o, "cases", cases);
  cJSON *sort = cli_json_object();
  if (r->sort) {
    const phx_sort_stats *s = &r->sort_stats;
    cli_json_str(sort, "mode", r->sort);
    cli_json_num(sort, "seconds", r->sort_seconds);
    cli_json_num(sort, "edges", (double)s->edges);
    cli_json_num(sort, "edge_on_faces", (double)s->edge_on_faces);
    cli_json_num(sort, "folded_faces", (double)s->folded_faces);
    cli_json_num(sort, "matched_block_faces", (double)s->matched_block_faces);
    cli_json_num(sort, "exterior_faces", (double)s->exterior_faces);
    cli_json_num(sort, "abuffer_edges", (double)s->abuffer_edges);
    cli_json_num(sort, "layers", (double)s->layers);
    cli_json_num(sort, "cycles_broken", (double)s->cycles_broken);
  } else {
    cli_json_str(sort, "mode", "none (order-independent)");
  }
  cli_json_put(o, "sort", sort);
  cli_json_num(o, "culled_empty", (double)r->cases.culled_empty);
  cli_json_num(o, "culled_frustum", (double)r->cases.culled_frustum);
  cli_json_num(o, "subpixel_culled", (double)r->cases.subpixel_culled);
  cli_json_num(o, "centre_cells", (double)r->cases.centre_cells);
  cli_json_num(o, "summed_centres", (double)r->cases.summed_centres);
  cli_json_num(o, "sliver_cells", (double)r->cases.sliver_cells);
  cli_json_num(o, "sliver_fan_cells", (double)r->cases.sliver_fan_cells);
  cli_json_num(o, "passes", (double)r->passes);
  /* Cells whose points (128 bytes each) the GPU holds: 0 unless a frame took an exact
   * segment. */
  cli_json_num(o, "points_cells", (double)r->points_cells);
  if (r->tf_auto) {
    cli_json_num(o, "tf_whole_cells", (double)r->tf_whole_cells);
    cli_json_num(o, "tf_cut_cells", (double)r->tf_cut_cells);
  }
  cli_json_num(o, "behind_eye", (double)r->cases.behind_eye_cells);
  cli_json_num(o, "eye_plane_covers", (double)r->cases.eye_plane_covers);
  cli_json_num(o, "tie_cells", (double)r->cases.tie_cells);
  cli_json_num(o, "tie_covers", (double)r->cases.tie_covers);
  cli_json_num(o, "auto_fans_cells", (double)r->cases.auto_fans_cells);
  cli_json_num(o, "auto_exact_cells", (double)r->cases.auto_exact_cells);
  cli_json_num(o, "auto_tets_cells", (double)r->cases.auto_tets_cells);
  cli_json_num(o, "auto_exact_triangles", (double)r->cases.auto_exact_triangles);
  cli_json_num(o, "fan_fallbacks", (double)r->cases.fan_fallbacks);
  cli_json_num(o, "tets_emitted", (double)r->cases.tets_emitted);
  cli_json_num(o, "seconds", r->total_seconds);
}
