/* gpu.c - phx render's GPU methods on OSMesa (gpu.h). */
#include "gpu.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "phx_gl.h"
#include "phx_gl_osmesa.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The draw order of emission + absorption, back to front, as global cell indices: all
 * blocks in one graph (phx_sort_blocks: faces shared by blocks matched by their points). */
static int visibility_order(int64_t *order, size_t ncells, cli_gpu_report *rep,
                            const phx_block *blocks, size_t nblocks, const phx_view *view,
                            const char *sort, int threads, int width, int height,
                            int convex) {
  phx_sort_desc sd;
  memset(&sd, 0, sizeof sd);
  sd.threads = threads;
  /* The A-buffer at the image's own pixel centres, shrunk (keeping the aspect) to the
   * sort's limit of 2^24 pixels. */
  double shrink = 1;
  while ((double)width / shrink * ((double)height / shrink) > (double)(1 << 24) ||
         width / shrink > 8192 || height / shrink > 8192)
    shrink *= 2;
  sd.abuffer_width = (int)(width / shrink) > 0 ? (int)(width / shrink) : 1;
  sd.abuffer_height = (int)(height / shrink) > 0 ? (int)(height / shrink) : 1;
  const int autom = !sort || !strcmp(sort, "auto");
  if (autom && convex) {
    /* auto, one block with a convex boundary: MPVO alone is exact. */
    sd.mode = PHX_SORT_MPVO;
    rep->sort = "mpvo";
  } else if (autom || !strcmp(sort, "exact")) {
    /* The exact order: MPVO and the exterior faces' A-buffer (non-convex grids, gaps,
     * seams, several blocks). */
    sd.mode = PHX_SORT_EXACT;
    rep->sort = "exact";
  } else if (!strcmp(sort, "mpvo")) {
    sd.mode = PHX_SORT_MPVO;
    rep->sort = "mpvo";
  } else if (!strcmp(sort, "centroid")) {
    sd.mode = PHX_SORT_CENTROID;
    rep->sort = "centroid";
  } else if (!strcmp(sort, "none")) {
    sd.mode = PHX_SORT_NONE;
    rep->sort = "none";
  } else {
    return cli_error("--sort wants auto, none, centroid, mpvo or exact, got '%s'", sort);
  }
  const int s = phx_sort_blocks(order, ncells, NULL, 0, &rep->sort_stats, blocks, nblocks, view,
                                &sd);
  if (s < 0) return cli_error("the visibility sort failed: %s", phx_status_string(s));
  rep->sort_seconds = rep->sort_stats.seconds;
  return 0;
}

int cli_render_gpu(double *image, cli_gpu_report *rep, const phx_raycast_block *rb,
                   size_t nblocks, int nbands, const phx_view *view, const cli_gpu_desc *d) {
  const double t_start = now();
  memset(rep, 0, sizeof *rep);
  char err[512];
  if (phx_raycast_check_blocks(err, sizeof err, rb, nblocks, nbands) != PHX_OK)
    return cli_error("%s", err);
  const int tfm = d->tf != NULL;
  /* Cell data: kappa[4], E[4] per global cell. */
  size_t ncells = 0;
  phx_block blocks[64];
  if (nblocks > 64) return cli_error("at most 64 blocks");
  for (size_t b = 0; b < nblocks; ++b) {
    blocks[b] = rb[b].block;
    const int64_t *n = rb[b].block.dims;
    ncells += (size_t)((n[0] - 1) * (n[1] - 1) * (n[2] - 1));
  }
  float *cells = (float *)calloc(ncells ? ncells * 8 : 1, sizeof(float));
  if (!cells) return cli_error("out of memory for %zu cells", ncells);
  /* Cells that neither absorb nor emit in any band are culled before classification. */
  uint8_t *skip = (uint8_t *)malloc(ncells ? ncells : 1);
  if (!skip) {
    free(cells);
    return cli_error("out of memory for %zu cells", ncells);
  }
  size_t g = 0;
  for (size_t b = 0; b < nblocks; ++b) {
    const int64_t *n = rb[b].block.dims;
    const int64_t nc = (n[0] - 1) * (n[1] - 1) * (n[2] - 1);
    for (int64_t c = 0; c < nc; ++c, ++g) {
      int empty = 1;
      for (int k = 0; k < nbands && !tfm; ++k) {
        cells[8 * g + k] = (float)rb[b].kappa[c * nbands + k];
        cells[8 * g + 4 + k] = rb[b].emission ? (float)rb[b].emission[c * nbands + k] : 0.0f;
        empty &= cells[8 * g + k] == 0 && cells[8 * g + 4 + k] == 0;
      }
      skip[g] = (uint8_t)(empty && !tfm);
    }
  }
  /* The GL context and the data (uploaded once, as a renderer does). */
  phx_frame *frame = NULL;
  if (phx_frame_create(&frame) != PHX_OK) {
    free(cells);
    free(skip);
    return cli_error("out of memory");
  }
  phx_osmesa *m = NULL;
  if (phx_osmesa_open(&m, err, sizeof err) != PHX_OK) {
    free(cells);
    free(skip);
    phx_frame_destroy(frame);
    fprintf(stderr, "phx: %s\n", err);
    return PHX_EXIT_FAIL;
  }
  phx_gl *gl = NULL;
  int status = 0;
  float *rgba = NULL;
  double *times = NULL;
  int64_t *order = NULL;
  if (phx_gl_create(&gl, err, sizeof err, phx_osmesa_getproc, NULL) != PHX_OK ||
      phx_gl_set_cells(gl, err, sizeof err, cells, ncells) != PHX_OK) {
    status = cli_error("GL: %s", err);
    goto done;
  }
  if (d->exact || tfm) {
    /* One pass over the cells: their points (exact thickness, and the scalars' ends for
     * transfer functions) and, for transfer functions, their 8 point scalars (a cell
     * scalar fills all 8) and the zero-opacity culling. */
    float *pts = (float *)malloc((ncells ? ncells : 1) * 32 * sizeof(float));
    float *sc = tfm ? (float *)malloc((ncells ? ncells : 1) * 8 * sizeof(float)) : NULL;
    if (!pts || (tfm && !sc)) {
      free(pts);
      free(sc);
      status = cli_error("out of memory for the points of %zu cells", ncells);
      goto done;
    }
    size_t c = 0;
    for (size_t b = 0; b < nblocks; ++b) {
      const int64_t *n = blocks[b].dims;
      for (int64_t k = 0; k < n[2] - 1; ++k)
        for (int64_t j = 0; j < n[1] - 1; ++j)
          for (int64_t i = 0; i < n[0] - 1; ++i, ++c) {
            double xyz[8][3];
            int64_t ids[8];
            phx_block_cell(xyz, ids, &blocks[b], i, j, k);
            phx_gl_cell_points(pts + 32 * c, (const double(*)[3])xyz, ids);
            if (!tfm) continue;
            double lo = INFINITY, hi = -INFINITY;
            for (int v = 0; v < 8; ++v) {
              const double sv = rb[b].scalars_on_cells
                                    ? rb[b].scalars[i + (n[0] - 1) * (j + (n[1] - 1) * k)]
                                    : rb[b].scalars[ids[v] - blocks[b].id_offset];
              sc[8 * c + v] = (float)sv;
              lo = fmin(lo, sv);
              hi = fmax(hi, sv);
            }
            /* Trilinear scalars stay within the corners' range: a cell whose range maps
             * to zero opacity is culled. */
            skip[c] = phx_tf_max_opacity(d->tf, lo, hi) == 0;
          }
    }
    int ps = phx_gl_set_points(gl, err, sizeof err, pts, ncells);
    if (ps == PHX_OK && tfm) ps = phx_gl_set_scalars(gl, err, sizeof err, sc, ncells);
    free(pts);
    free(sc);
    if (ps != PHX_OK) {
      status = cli_error("GL: %s", err);
      goto done;
    }
  }
  if (tfm) {
    /* The transfer function as a table over its nodes' range. */
    float *table = (float *)malloc(4096 * 4 * sizeof(float));
    if (!table) {
      status = cli_error("out of memory for the transfer-function table");
      goto done;
    }
    double r[2];
    phx_tf_range(r, d->tf);
    if (!(r[1] > r[0])) r[1] = r[0] + 1;
    phx_tf_table(table, 4096, d->tf, r[0], r[1]);
    const int ts = phx_gl_set_tf(gl, err, sizeof err, table, 4096, r[0], r[1]);
    free(table);
    if (ts != PHX_OK) {
      status = cli_error("GL: %s", err);
      goto done;
    }
  }
  snprintf(rep->renderer, sizeof rep->renderer, "%s", phx_gl_renderer(gl));
  snprintf(rep->version, sizeof rep->version, "%s", phx_gl_version(gl));
  phx_gl_frame gf;
  memset(&gf, 0, sizeof gf);
  gf.width = d->width;
  gf.height = d->height;
  gf.model = tfm ? PHX_GL_TF : d->emission ? PHX_GL_EMISSION : PHX_GL_ABSORPTION;
  gf.tf_samples = d->tf_samples > 0 ? d->tf_samples : 8;
  gf.tf_integration = d->tf_integration;
  gf.view = view;
  gf.thickness = d->exact ? PHX_GL_EXACT : PHX_GL_FANS;
  for (int k = 0; k < nbands; ++k) gf.background[k] = (float)d->background[k];
  const size_t npx = (size_t)d->width * (size_t)d->height;
  rgba = (float *)malloc(npx * 4 * sizeof(float));
  const int repeat = d->repeat > 0 ? d->repeat : 1;
  times = (double *)malloc((size_t)repeat * 5 * sizeof(double));
  if (d->emission && !(order = (int64_t *)malloc((ncells ? ncells : 1) * sizeof *order))) {
    status = cli_error("out of memory for the order of %zu cells", ncells);
    goto done;
  }
  if (!rgba || !times) {
    status = cli_error("out of memory for a %dx%d image", d->width, d->height);
    goto done;
  }
  /* Data, not view, decide whether MPVO alone is exact (--sort auto). */
  const int convex = order && nblocks == 1 && phx_boundary_convex(&blocks[0]);
  /* Each frame: order (emission), classify and emit, draw, read back. */
  for (int r = 0; r < repeat; ++r) {
    if (order) {
      if (visibility_order(order, ncells, rep, blocks, nblocks, view, d->sort, d->threads,
                           d->width, d->height, convex)) {
        status = PHX_EXIT_USAGE;
        goto done;
      }
    }
    times[5 * r + 4] = rep->sort_seconds;
    phx_frame_desc fd;
    memset(&fd, 0, sizeof fd);
    fd.threads = d->threads;
    fd.tets = d->tets;
    fd.order = order;
    fd.norder = order ? ncells : 0;
    fd.skip = skip;
    fd.eye_plane = d->exact; /* exact thickness measures cells around the eye itself */
    /* The visible rectangle in projected coordinates (vtkCamera's framing). */
    const double half = view->parallel ? view->parallel_scale : view->tan_half_angle;
    const double aspect = (double)d->width / d->height;
    fd.window[0] = -half * aspect;
    fd.window[1] = half * aspect;
    fd.window[2] = -half;
    fd.window[3] = half;
    const phx_gpu_vertex *verts = NULL;
    const double t0 = now();
    const int64_t nv = phx_frame_build(&verts, &rep->cases, frame, blocks, nblocks, view, &fd);
    times[5 * r] = now() - t0;
    if (nv < 0) {
      status = cli_error("building the frame failed: %s", phx_status_string((int)nv));
      goto done;
    }
    phx_gl_stats gs;
    if (phx_gl_render(gl, &gs, err, sizeof err, &gf, verts, (size_t)nv) != PHX_OK) {
      status = cli_error("GL: %s", err);
      goto done;
    }
    if (phx_gl_read(gl, rgba, npx * 4, &gs) != PHX_OK) {
      status = cli_error("GL: cannot read the image back");
      goto done;
    }
    times[5 * r + 1] = gs.upload_seconds;
    times[5 * r + 2] = gs.draw_seconds;
    times[5 * r + 3] = gs.read_seconds;
    rep->triangles = gs.triangles;
    rep->fragments = gs.fragments;
    rep->draws = gs.draws;
  }
  for (size_t p = 0; p < npx; ++p)
    for (int k = 0; k < nbands; ++k) image[p * (size_t)nbands + (size_t)k] = rgba[4 * p + (size_t)k];
  /* The medians of the warm frames (all but the first, when there are several). */
  {
    double *phase[5] = {&rep->classify_seconds, &rep->upload_seconds, &rep->draw_seconds,
                        &rep->read_seconds, &rep->sort_seconds};
    const int first = repeat > 1 ? 1 : 0;
    for (int q = 0; q < 5; ++q) {
      double col[256];
      int n = 0;
      for (int r = first; r < repeat && n < 256; ++r) col[n++] = times[5 * r + q];
      *phase[q] = cli_median(col, n);
    }
  }
  rep->frames = repeat;
  rep->cells_data = ncells;
done:
  free(order);
  free(skip);
  free(times);
  free(rgba);
  phx_gl_destroy(gl);
  phx_osmesa_close(m);
  phx_frame_destroy(frame);
  free(cells);
  rep->total_seconds = now() - t_start;
  return status;
}

void cli_gpu_report_json(FILE *out, const cli_gpu_report *r) {
  fprintf(out, ", \"renderer\": ");
  cli_json_string(out, r->renderer);
  fprintf(out, ", \"gl_version\": ");
  cli_json_string(out, r->version);
  fprintf(out,
          ", \"frames\": %d, \"classify_seconds\": %.6f, \"upload_seconds\": %.6f, \"draw_seconds\": %.6f, "
          "\"read_seconds\": %.6f, \"triangles\": %llu, \"fragments\": %llu, \"draws\": %llu, "
          "\"cases\": {",
          r->frames, r->classify_seconds, r->upload_seconds, r->draw_seconds, r->read_seconds,
          (unsigned long long)r->triangles, (unsigned long long)r->fragments,
          (unsigned long long)r->draws);
  for (int k = 0; k < PHX_CASE_COUNT_; ++k)
    fprintf(out, "%s\"%s\": %llu", k ? ", " : "", phx_case_name((phx_case)k),
            (unsigned long long)r->cases.count[k]);
  if (r->sort)
    fprintf(out,
            "}, \"sort\": {\"mode\": \"%s\", \"seconds\": %.6f, \"edges\": %lld, "
            "\"edge_on_faces\": %lld, \"folded_faces\": %lld, \"matched_block_faces\": %lld, "
            "\"exterior_faces\": %lld, \"abuffer_edges\": %lld, \"layers\": %lld, "
            "\"cycles_broken\": %lld",
            r->sort, r->sort_seconds, (long long)r->sort_stats.edges,
            (long long)r->sort_stats.edge_on_faces, (long long)r->sort_stats.folded_faces,
            (long long)r->sort_stats.matched_block_faces,
            (long long)r->sort_stats.exterior_faces, (long long)r->sort_stats.abuffer_edges,
            (long long)r->sort_stats.layers,
            (long long)r->sort_stats.cycles_broken);
  fprintf(out,
          "}, \"culled_empty\": %llu, \"culled_frustum\": %llu, \"behind_eye\": %llu, "
          "\"eye_plane_covers\": %llu, \"fan_fallbacks\": %llu, \"tets_emitted\": %llu, "
          "\"seconds\": %.6f",
          (unsigned long long)r->cases.culled_empty, (unsigned long long)r->cases.culled_frustum,
          (unsigned long long)r->cases.behind_eye_cells,
          (unsigned long long)r->cases.eye_plane_covers,
          (unsigned long long)r->cases.fan_fallbacks, (unsigned long long)r->cases.tets_emitted,
          r->total_seconds);
}
