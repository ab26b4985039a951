/*
 * test_gl.c - the GL compositor on OSMesa against the CPU reference ray caster.
 *
 * Sections (each a CTest test gl.<name>):
 *  - planar: grids with planar faces (slabs, an unwarped box, a sheared lattice), parallel
 *    and perspective: hex and tets match the reference to rasterisation precision, and
 *    the hex fragments are the reference's cell segments (each pixel covered once per
 *    cell its ray crosses);
 *  - warped: gen:warpedbox (non-planar interior faces): tets match the reference's
 *    triangle faces; the hex projection error is measured and bounded;
 *  - clip: opaque geometry (a depth per pixel) clips every mode, against the analytic
 *    clipped chord and the reference with the same depths;
 *  - chunks: drawing in many small chunks gives bitwise the same image;
 *  - subpixel: culling cells whose projected box holds no pixel centre changes no pixel
 *    and no fragment count (every mode, both compositing orders), on grids of mostly
 *    sub-pixel cells, and an unwarped box matches its analytic chord;
 *  - sums: absorption frames whose cells drawn by their centres have their optical depths
 *    summed on the CPU (phx_frame_desc.sum_kappa) against the same frames drawing a
 *    triangle at each centre: 1 and 3 bands, parallel (a camera plane through the grid)
 *    and perspective, with and without opaque depths, in passes, and redrawn;
 *  - points: the cells' points are built only for frames that take an exact segment, in a
 *    2D texture whose limit is its side squared (a lowered limit, checked against the
 *    reference and the analytic chord);
 *  - host: a host's framebuffer (VTK's): its depth read back as eye depths, single- and
 *    multisampled, 24-bit and float, and the frame composited over its colour, against
 *    closed forms; the host's framebuffer bindings survive;
 *  - keep: kept segments (phx_gl_resolve) against draws of the same edits;
 *  - badinput: a context without an entry point, bad frames.
 * Every render checks for GL errors after each pass (phx_gl_render fails on any).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "phx.h"
#include "phx_gl.h"
#include "phx_gl_osmesa.h"
#include "phx_gl_scene.h"

#include <GL/glcorearb.h>

static phx_osmesa *ctx;
static phx_gl *gl;
/* Opaque geometry for compare(): an eye depth per pixel (row 0 at the top), or NULL. */
static const double *clip;

static phx_view make_view(const double pos[3], const double at[3], int parallel, double scale) {
  phx_camera_desc d;
  memset(&d, 0, sizeof d);
  for (int a = 0; a < 3; ++a) {
    d.position[a] = pos[a];
    d.focal_point[a] = at[a];
  }
  d.view_up[1] = 1;
  d.parallel = parallel;
  if (parallel)
    d.parallel_scale = scale;
  else
    d.view_angle = scale;
  phx_view v;
  CHECK(phx_view_init(&v, &d) == PHX_OK, "view");
  return v;
}

typedef struct result {
  double rmse, max_abs, mean_ref;
  int outliers; /* pixels off by more than 3e-3 (1 + mean) */
  uint64_t fragments, segments, triangles;
  uint64_t covers; /* cells drawn as covers (their boxes' fragments come on top) */
} result;

enum { HEX = 0, TETS = 1, EXACT = 2 };
static const char *mode_name[3] = {"hex", "tets", "exact"};

/* Renders g's optical depth (band 0) with the GPU (mode HEX, TETS or EXACT) and the
 * reference with triangle faces, and compares. */
static result compare(const phx_gen_grid *g, const phx_view *v, int W, int H, int mode,
                      size_t chunk, float *keep) {
  result r;
  memset(&r, 0, sizeof r);
  const size_t npx = (size_t)W * H;
  /* Reference. */
  phx_raycast_block rb;
  memset(&rb, 0, sizeof rb);
  rb.block = g->block;
  rb.kappa = g->kappa;
  phx_raycast_scene *sc = NULL;
  char err[256];
  CHECK(phx_raycast_scene_create(&sc, err, sizeof err, &rb, 1, g->nbands) == PHX_OK, "%s", err);
  double *ref = malloc(npx * g->nbands * sizeof *ref);
  phx_raycast_desc rd;
  memset(&rd, 0, sizeof rd);
  rd.width = W;
  rd.height = H;
  rd.face_model = PHX_FACE_TRIANGLES;
  rd.threads = 2;
  rd.clip_depth = clip;
  phx_raycast_stats rs;
  CHECK(sc && phx_raycast_image(ref, npx * g->nbands, &rs, sc, v, &rd) == (int)(npx * g->nbands),
        "reference");
  phx_raycast_scene_destroy(sc);
  r.segments = rs.segments;
  /* GPU. */
  float *cells = calloc((size_t)g->ncells * 8, sizeof *cells);
  for (int64_t c = 0; c < g->ncells; ++c)
    for (int b = 0; b < g->nbands; ++b) cells[8 * c + b] = (float)g->kappa[c * g->nbands + b];
  CHECK(phx_gl_set_cells(gl, err, sizeof err, cells, (size_t)g->ncells) == PHX_OK, "cells: %s",
        err);
  phx_frame *fr = NULL;
  CHECK(phx_frame_create(&fr) == PHX_OK, "frame");
  /* Every mode: cells flagged for the exact segment (covers, ties) read their points. */
  {
    float *pts = malloc((size_t)g->ncells * 32 * sizeof *pts);
    const int64_t *n = g->block.dims;
    int64_t c = 0;
    for (int64_t k = 0; k < n[2] - 1; ++k)
      for (int64_t j = 0; j < n[1] - 1; ++j)
        for (int64_t i = 0; i < n[0] - 1; ++i, ++c) {
          double xyz[8][3];
          int64_t ids[8];
          phx_block_cell(xyz, ids, &g->block, i, j, k);
          phx_gl_cell_points(pts + 32 * c, (const double(*)[3])xyz, ids);
        }
    CHECK(phx_gl_set_points(gl, err, sizeof err, pts, (size_t)g->ncells) == PHX_OK, "points: %s",
          err);
    free(pts);
  }
  phx_frame_desc fd;
  memset(&fd, 0, sizeof fd);
  fd.threads = 2;
  fd.tets = mode == TETS;
  /* Placed for the rasteriser, as phx_gl_scene_render does: the image over vtkCamera's
   * framing of the view, at the context's sub-pixel precision. */
  const double half = v->parallel ? v->parallel_scale : v->tan_half_angle;
  fd.window[0] = -half * W / H;
  fd.window[1] = half * W / H;
  fd.window[2] = -half;
  fd.window[3] = half;
  fd.width = W;
  fd.height = H;
  fd.subpixel_bits = phx_gl_subpixel_bits(gl);
  const phx_gpu_vertex *vv = NULL;
  phx_stats st;
  const int64_t nv = phx_frame_build(&vv, &st, fr, &g->block, 1, v, &fd);
  CHECK(nv > 0, "frame build %lld", (long long)nv);
  phx_gl_frame gf;
  memset(&gf, 0, sizeof gf);
  gf.width = W;
  gf.height = H;
  gf.view = v;
  gf.chunk_vertices = chunk;
  gf.thickness = mode == EXACT ? PHX_GL_EXACT : PHX_GL_FANS;
  float *depth = NULL;
  if (clip) {
    depth = malloc(npx * sizeof *depth);
    for (size_t p = 0; p < npx; ++p) depth[p] = (float)clip[p];
    gf.scene_depth = depth;
  }
  phx_gl_stats gs;
  float *img = malloc(npx * 4 * sizeof *img);
  CHECK(phx_gl_render(gl, &gs, err, sizeof err, &gf, vv, nv > 0 ? (size_t)nv : 0) == PHX_OK,
        "render: %s", err);
  CHECK(phx_gl_read(gl, img, npx * 4, &gs) == PHX_OK, "read");
  r.fragments = gs.fragments;
  r.triangles = gs.triangles;
  r.covers = st.eye_plane_covers + st.tie_covers;
  double se = 0, sum = 0;
  for (size_t p = 0; p < npx; ++p) {
    const double d = fabs(img[4 * p] - ref[p * g->nbands]);
    se += d * d;
    sum += ref[p * g->nbands];
    if (d > r.max_abs) r.max_abs = d;
  }
  r.rmse = sqrt(se / npx);
  r.mean_ref = sum / npx;
  for (size_t p = 0; p < npx; ++p)
    r.outliers += fabs(img[4 * p] - ref[p * g->nbands]) > 3e-3 * (1 + r.mean_ref);
  if (keep) memcpy(keep, img, npx * 4 * sizeof *img);
  phx_frame_destroy(fr);
  free(depth);
  free(img);
  free(cells);
  free(ref);
  return r;
}

static phx_gen_grid gen(const char *spec) {
  phx_gen_grid g;
  char err[200];
  CHECK(phx_gen_parse(&g, err, sizeof err, spec) == PHX_OK, "%s: %s", spec, err);
  return g;
}

typedef struct cam {
  double pos[3], at[3];
  int parallel;
  double scale;
  const char *what;
} cam;

static const cam cams[] = {
    {{0.9, 0.2, 4}, {0.5, 0.5, 0.5}, 1, 0.9, "parallel, oblique"},
    {{3.2, 2.1, 2.6}, {0.5, 0.5, 0.5}, 0, 30, "perspective, oblique"},
    {{0.5, 0.5, 1.9}, {0.5, 0.5, 0.5}, 0, 60, "perspective, close"},
};

static void test_planar(void) {
  const char *specs[] = {"gen:slabs?n=4&nz=3", "gen:warpedbox?n=6&amp=0&kappa=2"};
  for (int s = 0; s < 2; ++s) {
    phx_gen_grid g = gen(specs[s]);
    for (size_t c = 0; c < sizeof cams / sizeof cams[0]; ++c) {
      const phx_view v = make_view(cams[c].pos, cams[c].at, cams[c].parallel, cams[c].scale);
      for (int t = 0; t < 3; ++t) {
        const result r = compare(&g, &v, 96, 80, t, 0, NULL);
        printf("  %s, %s, %s: rmse %.3g, max %.3g (mean %.3g), %d outliers, fragments %llu, "
               "segments %llu, triangles %llu\n",
               specs[s], cams[c].what, mode_name[t], r.rmse, r.max_abs, r.mean_ref, r.outliers,
               (unsigned long long)r.fragments, (unsigned long long)r.segments,
               (unsigned long long)r.triangles);
        /* Rasterisers snap vertices to 1/256 pixel (llvmpipe, like GPUs), which moves a
         * depth by up to its slope times that: a relative 2e-3 bound at these sizes. */
        /* Exact thickness too: its intersection is watertight, so a camera on a lattice
         * plane (the close one), whose faces there are edge-on to every ray, pairs every
         * hit. */
        CHECK(r.rmse <= 2e-4 * (1 + r.mean_ref) && r.max_abs <= 3e-3 * (1 + r.mean_ref),
              "%s %s %s: rmse %g, max %g, %d outliers vs the reference", specs[s], cams[c].what,
              mode_name[t], r.rmse, r.max_abs, r.outliers);
        /* The fans tile each cell's silhouette once: one fragment per reference segment.
         * Covers (cells with a face in a plane through the eye, the close camera on a
         * lattice plane) draw their projected boxes on top, measured per fragment. */
        if (t != TETS && r.covers == 0) {
          const double rel = fabs((double)r.fragments - (double)r.segments) / (double)r.segments;
          CHECK(rel <= 5e-3, "%s %s: %llu fragments, %llu reference segments", specs[s],
                cams[c].what, (unsigned long long)r.fragments, (unsigned long long)r.segments);
        } else if (t != TETS) {
          CHECK(r.fragments >= r.segments, "%s %s: %llu fragments, fewer than the %llu reference "
                "segments", specs[s], cams[c].what, (unsigned long long)r.fragments,
                (unsigned long long)r.segments);
        }
      }
    }
    phx_gen_free(&g);
  }
}

static void test_warped(void) {
  const double amps[] = {0.05, 0.1, 0.25};
  for (int a = 0; a < 3; ++a) {
    char spec[64];
    snprintf(spec, sizeof spec, "gen:warpedbox?n=6&amp=%g", amps[a]);
    phx_gen_grid g = gen(spec);
    for (size_t c = 0; c < 2; ++c) {
      const phx_view v = make_view(cams[c].pos, cams[c].at, cams[c].parallel, cams[c].scale);
      const result h = compare(&g, &v, 96, 80, HEX, 0, NULL);
      const result t = compare(&g, &v, 96, 80, TETS, 0, NULL);
      const result e = compare(&g, &v, 96, 80, EXACT, 0, NULL);
      printf("  %s, %s: hex rmse %.3g max %.3g (%llu fragments); exact rmse %.3g max %.3g; tets "
             "rmse %.3g max %.3g (%llu fragments); mean %.3g\n",
             spec, cams[c].what, h.rmse, h.max_abs, (unsigned long long)h.fragments, e.rmse,
             e.max_abs, t.rmse, t.max_abs, (unsigned long long)t.fragments, h.mean_ref);
      /* Exact thickness intersects the reference's own triangles. */
      CHECK(e.rmse <= 2e-4 * (1 + e.mean_ref) && e.outliers <= 2,
            "%s %s exact: rmse %g, max %g, %d outliers", spec, cams[c].what, e.rmse, e.max_abs,
            e.outliers);
      /* Tets have exactly the reference's triangle faces. A sliver tet's thickness rises
       * from 0 within a fraction of a pixel, so the rasteriser's vertex snapping (1/256
       * pixel) can move a pixel's value by more: allow 2 such pixels of 7680. */
      CHECK(t.rmse <= 1e-3 * (1 + t.mean_ref) && t.outliers <= 2,
            "%s %s tets: rmse %g, max %g, %d outliers", spec, cams[c].what, t.rmse, t.max_abs,
            t.outliers);
      /* Hex interpolates depth linearly over fan triangles that cross non-planar faces:
       * an error that grows with the warp, bounded here at 12% of the optical depth. */
      CHECK(h.rmse <= 0.02 * h.mean_ref && h.max_abs <= 0.12 * (1 + h.mean_ref),
            "%s %s hex: rmse %g, max %g", spec, cams[c].what, h.rmse, h.max_abs);
    }
    phx_gen_free(&g);
  }
}

/* Opaque geometry: a depth ramp across the image, from in front of the volume to behind
 * it. The parallel camera down -z sees the unit cube between depths 3 and 4, so the
 * optical depth is kappa clamp(depth - 3, 0, 1): checked analytically, then every mode
 * against the reference with the same depths, in parallel and perspective views. */
static void test_clip(void) {
  const int W = 96, H = 80;
  double *d = malloc((size_t)W * H * sizeof *d);
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) d[j * W + i] = j < 8 ? INFINITY : 2.8 + 1.4 * i / (W - 1.0);
  clip = d;
  phx_gen_grid g = gen("gen:warpedbox?n=6&amp=0.2&kappa=2");
  const double top[3] = {0.5, 0.5, 4}, at[3] = {0.5, 0.5, 0.5};
  const phx_view v = make_view(top, at, 1, 0.8);
  float *img = malloc((size_t)W * H * 4 * sizeof *img);
  for (int m = 0; m < 3; ++m) {
    const result r = compare(&g, &v, W, H, m, 0, img);
    double worst = 0;
    for (int j = 8; j < H; ++j)
      for (int i = 0; i < W; ++i) {
        /* Pixel centres inside the cube's footprint (|x - 0.5|, |y - 0.5| < 0.5). */
        const double x = 0.8 * (2 * i + 1 - W) / H, y = 0.8 * (H - 2 * j - 1) / H;
        if (fabs(x) >= 0.49 || fabs(y) >= 0.49) continue;
        const double want = 2 * fmin(fmax(d[j * W + i] - 3, 0), 1);
        worst = fmax(worst, fabs(img[4 * (j * W + i)] - want));
      }
    printf("  clip, parallel, %s: worst error vs the analytic clipped chord %.3g; vs the clipped "
           "reference rmse %.3g, max %.3g\n",
           mode_name[m], worst, r.rmse, r.max_abs);
    /* Hex keeps its projection error on the warped interior (see warped); the clip adds
     * none of its own, so only its rmse is bounded here. */
    CHECK(m == HEX || worst <= 2e-3, "clip %s: analytic error %g", mode_name[m], worst);
    CHECK(r.rmse <= (m == HEX ? 0.02 : 1e-3), "clip %s: rmse %g", mode_name[m], r.rmse);
  }
  const double side[3] = {3.2, 2.1, 2.6};
  const phx_view pv = make_view(side, at, 0, 30);
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) d[j * W + i] = 3.0 + 1.5 * i / (W - 1.0);
  for (int m = 1; m < 3; ++m) {
    const result r = compare(&g, &pv, W, H, m, 0, NULL);
    printf("  clip, perspective, %s: vs the clipped reference rmse %.3g, max %.3g, %d outliers\n",
           mode_name[m], r.rmse, r.max_abs, r.outliers);
    CHECK(r.rmse <= 1e-3 && r.outliers <= 2, "clip perspective %s: rmse %g", mode_name[m], r.rmse);
  }
  clip = NULL;
  free(img);
  free(d);
  phx_gen_free(&g);
}

static void test_chunks(void) {
  phx_gen_grid g = gen("gen:random?n=10&sigma=0.1");
  const phx_view v = make_view(cams[0].pos, cams[0].at, 1, 0.9);
  float *a = malloc(64 * 64 * 4 * sizeof *a), *b = malloc(64 * 64 * 4 * sizeof *b);
  const result ra = compare(&g, &v, 64, 64, 0, 0, a);
  const result rb = compare(&g, &v, 64, 64, 0, 3 * 37, b);
  CHECK(!memcmp(a, b, 64 * 64 * 4 * sizeof *a), "chunked draws differ from one draw");
  printf("  random n=10: %llu triangles in chunks of 111 vertices: identical; rmse vs "
         "reference %.3g\n",
         (unsigned long long)rb.triangles, ra.rmse);
  free(a);
  free(b);
  phx_gen_free(&g);
}

/* One scene frame (band 0 and the report) with or without the sub-pixel culling. */
static void scene_frame(float *img, phx_gl_scene_report *rep, phx_gl_scene *scene,
                        const phx_view *v, phx_gl_scene_desc sd, int keep) {
  char err[256];
  sd.keep_subpixel = keep;
  CHECK(phx_gl_scene_render(scene, rep, err, sizeof err, v, &sd) == PHX_OK, "%s", err);
  CHECK(phx_gl_read(phx_gl_scene_gl(scene), img, (size_t)sd.width * sd.height * 4, NULL) ==
            PHX_OK,
        "read");
}

static void test_subpixel(void) {
  /* A warped box of 216,000 cells of about 0.3 pixel (oblique views, so their boxes
   * straddle centres in every way), and an unwarped 48^3 lattice seen along z, whose
   * optical depth is kappa (2) inside the unit square: cells of 1/4 pixel, every face
   * edge-on (ties, measured per fragment). Images with width != height check the
   * pixel mapping along both axes. */
  const char *specs[] = {"gen:warpedbox?n=60&amp=0.15&kappa=2", "gen:warpedbox?n=48&amp=0&kappa=2"};
  const double top[3] = {0.5, 0.5, 4}, at[3] = {0.5, 0.5, 0.5};
  for (int s = 0; s < 2; ++s) {
    phx_gen_grid g = gen(specs[s]);
    phx_gl_scene *scene = NULL;
    char err[256];
    CHECK(phx_gl_scene_create(&scene, err, sizeof err, phx_osmesa_getproc, NULL) == PHX_OK, "%s",
          err);
    phx_raycast_block rb;
    memset(&rb, 0, sizeof rb);
    rb.block = g.block;
    rb.kappa = g.kappa;
    rb.emission = g.emission;
    CHECK(phx_gl_scene_set_blocks(scene, err, sizeof err, &rb, 1, 1) == PHX_OK, "%s", err);
    const int W = s ? 30 : 40, H = s ? 24 : 32;
    float *a = malloc((size_t)W * H * 4 * sizeof *a), *b = malloc((size_t)W * H * 4 * sizeof *b);
    const int nviews = s ? 1 : 2;
    for (int c = 0; c < nviews; ++c) {
      const phx_view v = s ? make_view(top, at, 1, 1.0)
                           : make_view(cams[c].pos, cams[c].at, cams[c].parallel, cams[c].scale);
      for (int mode = 0; mode < 3; ++mode)
        for (int model = 0; model < (s ? 2 : 1); ++model) {
          phx_gl_scene_desc sd;
          memset(&sd, 0, sizeof sd);
          sd.width = W;
          sd.height = H;
          sd.threads = 2;
          sd.model = model ? PHX_GL_EMISSION : PHX_GL_ABSORPTION;
          sd.thickness = mode == EXACT ? PHX_GL_EXACT : PHX_GL_FANS;
          sd.tets = mode == TETS;
          phx_gl_scene_report ra, rb2;
          scene_frame(a, &ra, scene, &v, sd, 1);
          scene_frame(b, &rb2, scene, &v, sd, 0);
          const uint64_t culled = rb2.cases.subpixel_culled;
          printf("  %s, %s, %s, %s: %llu of %llu cells culled between pixel centres; "
                 "triangles %llu -> %llu, fragments %llu -> %llu\n",
                 specs[s], s ? "parallel, along z" : cams[c].what, mode_name[mode],
                 model ? "emission" : "absorption", (unsigned long long)culled,
                 (unsigned long long)g.ncells, (unsigned long long)ra.gl.triangles,
                 (unsigned long long)rb2.gl.triangles, (unsigned long long)ra.gl.fragments,
                 (unsigned long long)rb2.gl.fragments);
          CHECK(ra.cases.subpixel_culled == 0, "keep_subpixel culled %llu cells",
                (unsigned long long)ra.cases.subpixel_culled);
          CHECK(culled > (uint64_t)g.ncells / 3, "only %llu of %llu cells culled",
                (unsigned long long)culled, (unsigned long long)g.ncells);
          CHECK(phx_stats_total(&rb2.cases) + culled == phx_stats_total(&ra.cases),
                "culled cells are the ones not classified");
          /* Without the culling, a cell whose box holds no centre is classified and then
           * drawn as nothing (phx_frame_desc.width: cells drawn by the centres they
           * cover): the culling saves its classification, and never adds a triangle. */
          CHECK(rb2.gl.triangles <= ra.gl.triangles, "culling drew more triangles");
          /* The culled cells drew no fragment, and nothing else changed, to the bit. */
          CHECK(rb2.gl.fragments == ra.gl.fragments, "fragments %llu with culling, %llu without",
                (unsigned long long)rb2.gl.fragments, (unsigned long long)ra.gl.fragments);
          CHECK(!memcmp(a, b, (size_t)W * H * 4 * sizeof *a),
                "%s %s %s: culling changed the image", specs[s], mode_name[mode],
                model ? "emission" : "absorption");
          /* Order-independent frames come in passes of about 2^17 cells; their sum is
           * the one-pass frame's up to the order of fp32 additions. */
          if (!s && mode == HEX) {
            CHECK(rb2.passes == 2, "%llu passes for %llu cells", (unsigned long long)rb2.passes,
                  (unsigned long long)g.ncells);
            float *one = malloc((size_t)W * H * 4 * sizeof *one);
            compare(&g, &v, W, H, HEX, 0, one);
            double worst = 0, top = 0;
            for (size_t p = 0; p < (size_t)W * H; ++p) {
              worst = fmax(worst, fabs(one[4 * p] - a[4 * p]));
              top = fmax(top, fabs(one[4 * p]));
            }
            printf("    2 passes against one: max difference %.3g of %.3g\n", worst, top);
            CHECK(worst <= 1e-5 * top, "passes differ from one frame by %g of %g", worst, top);
            free(one);
          }
          if (!s || model) continue;
          /* Analytic: kappa times the unit chord at centres inside the square. */
          double worst = 0;
          for (int j = 0; j < H; ++j)
            for (int i = 0; i < W; ++i) {
              const double x = (2 * i + 1 - W) / (double)H, y = (H - 2 * j - 1) / (double)H;
              const double ax = fabs(x), ay = fabs(y);
              if ((ax > 0.49 && ax < 0.51) || (ay > 0.49 && ay < 0.51)) continue;
              const double want = ax < 0.5 && ay < 0.5 ? 2 : 0;
              worst = fmax(worst, fabs(b[4 * (j * W + i)] - want));
            }
          printf("    analytic: worst error %.3g\n", worst);
          CHECK(worst <= 2e-3 * 2, "%s: analytic error %g", mode_name[mode], worst);
        }
    }
    free(a);
    free(b);
    phx_gl_scene_destroy(scene);
    phx_gen_free(&g);
  }
}


/* The largest difference of band 0 .. bands - 1 between two read-back images, and the
 * largest value of the first. */
static double band_difference(const float *a, const float *b, size_t pixels, int bands,
                              double *top) {
  double worst = 0;
  *top = 0;
  for (size_t p = 0; p < pixels; ++p)
    for (int q = 0; q < 4; ++q) {
      const double d = fabs((double)a[4 * p + q] - b[4 * p + q]);
      /* Bands past the data's are 0 in both, to the bit (no alpha added). */
      if (q >= bands) CHECK(a[4 * p + q] == b[4 * p + q], "band %d differs: %g, %g", q,
                            a[4 * p + q], b[4 * p + q]);
      worst = fmax(worst, d);
      *top = fmax(*top, fabs(a[4 * p + q]));
    }
  return worst;
}

/* Opaque depths across the grid for test_sums: a ramp in x from near to near + span, none
 * in the top 4 rows. */
static void ramp_depth(float *depth, int W, int H, double near, double span) {
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i)
      depth[j * W + i] = j < 4 ? INFINITY : (float)(near + span * i / (W - 1.0));
}

/* An absorption frame of W x H on 2 threads, clipped at depth (or not: NULL). */
static phx_gl_scene_desc absorption_desc(int W, int H, const float *depth) {
  phx_gl_scene_desc sd;
  memset(&sd, 0, sizeof sd);
  sd.width = W;
  sd.height = H;
  sd.threads = 2;
  sd.model = PHX_GL_ABSORPTION;
  sd.scene_depth = depth;
  return sd;
}

/* Sums against triangles: each summed centre is one triangle fewer, and the images agree to
 * the order of fp32 additions. A 216,000-cell warped box (two passes) of cells about a
 * third of a pixel, and a 64,000-cell random lattice drawn in one pass, whose folded cells
 * go back to classification after some of their centres were taken (those must not be
 * summed: that once added 8e-3 of 1.4), and which is kept and redrawn: the redraw adds
 * the same sums, and other opaque depths build it again. */
static void test_sums(void) {
  const char *specs[] = {"gen:warpedbox?n=60&amp=0.15&kappa=2", "gen:random?n=40&sigma=0.45"};
  const int W = 40, H = 32;
  const size_t pixels = (size_t)W * H;
  float *a = malloc(pixels * 4 * sizeof *a), *b = malloc(pixels * 4 * sizeof *b);
  float *c = malloc(pixels * 4 * sizeof *c);
  float *depth = malloc(pixels * sizeof *depth);
  for (int s = 0; s < 2; ++s) {
    phx_gen_grid g = gen(specs[s]);
    /* Three bands: kappa, kappa / 2 and a band varying from cell to cell. */
    double *k3 = malloc((size_t)g.ncells * 3 * sizeof *k3);
    for (int64_t i = 0; i < g.ncells; ++i) {
      k3[3 * i] = g.kappa[i];
      k3[3 * i + 1] = 0.5 * g.kappa[i];
      k3[3 * i + 2] = 1 + (double)(i % 7) / 7;
    }
    for (int bands = 1; bands <= 3; bands += 2) {
      phx_gl_scene *scene = NULL;
      char err[256];
      CHECK(phx_gl_scene_create(&scene, err, sizeof err, phx_osmesa_getproc, NULL) == PHX_OK,
            "%s", err);
      phx_raycast_block rb;
      memset(&rb, 0, sizeof rb);
      rb.block = g.block;
      rb.kappa = bands == 1 ? g.kappa : k3;
      CHECK(phx_gl_scene_set_blocks(scene, err, sizeof err, &rb, 1, bands) == PHX_OK, "%s", err);
      const double inside[3] = {0.5, 0.45, 0.55}, ahead[3] = {0.8, 0.6, 0.1};
      const phx_view views[3] = {make_view(cams[0].pos, cams[0].at, 1, 0.9),
                                 make_view(cams[1].pos, cams[1].at, 0, 30),
                                 make_view(inside, ahead, 1, 0.4)};
      const char *what[3] = {cams[0].what, cams[1].what, "parallel, camera plane in the grid"};
      for (int v = 0; v < 3; ++v)
        for (int clipped = 0; clipped < 2; ++clipped) {
          ramp_depth(depth, W, H, v == 2 ? 0.0 : v == 1 ? 3.4 : 3.0, v == 1 ? 1.6 : 1.2);
          phx_gl_scene_desc sd = absorption_desc(W, H, clipped ? depth : NULL);
          sd.rebuild = 1;
          phx_gl_scene_report ra, rt;
          scene_frame(a, &ra, scene, &views[v], sd, 0);
          sd.no_centre_sums = 1;
          scene_frame(b, &rt, scene, &views[v], sd, 0);
          double top;
          const double worst = band_difference(a, b, pixels, bands, &top);
          printf("  %s, %d band%s, %s%s: %llu centres summed in %llu passes; "
                 "triangles %llu -> %llu; max difference %.3g of %.3g\n",
                 specs[s], bands, bands > 1 ? "s" : "", what[v], clipped ? ", opaque depths" : "",
                 (unsigned long long)ra.cases.summed_centres, (unsigned long long)ra.passes,
                 (unsigned long long)rt.gl.triangles, (unsigned long long)ra.gl.triangles,
                 worst, top);
          CHECK(rt.cases.summed_centres == 0, "no_centre_sums summed %llu",
                (unsigned long long)rt.cases.summed_centres);
          CHECK(ra.cases.summed_centres > (uint64_t)pixels / 2, "only %llu centres summed",
                (unsigned long long)ra.cases.summed_centres);
          /* Each summed centre is one fragment the GPU no longer draws (drawn, it is a
           * centre triangle's, or one of a pair's two). */
          CHECK(ra.gl.fragments + ra.cases.summed_centres == rt.gl.fragments &&
                    ra.gl.triangles < rt.gl.triangles,
                "%llu fragments + %llu summed, against %llu fragments (triangles %llu, %llu)",
                (unsigned long long)ra.gl.fragments, (unsigned long long)ra.cases.summed_centres,
                (unsigned long long)rt.gl.fragments, (unsigned long long)ra.gl.triangles,
                (unsigned long long)rt.gl.triangles);
          CHECK(ra.passes == (s ? 1u : 2u), "%llu passes", (unsigned long long)ra.passes);
          CHECK(top > 0.5 && worst <= 2e-6 * top, "sums differ from triangles by %g of %g",
                worst, top);
        }
      if (s == 1) {
        /* Kept and redrawn: the same camera and depths redraw the kept frame and add the
         * kept sums; other depths build again. */
        const phx_view *v = &views[1];
        ramp_depth(depth, W, H, 3.4, 1.6);
        phx_gl_scene_desc sd = absorption_desc(W, H, depth);
        sd.no_keep = 1;
        phx_gl_scene_report r1, r2, r3;
        scene_frame(a, &r1, scene, v, sd, 0);
        scene_frame(c, &r2, scene, v, sd, 0);
        double top1;
        band_difference(a, a, pixels, bands, &top1);
        CHECK(!r1.reused && r2.reused && r2.cases.summed_centres > 0 && top1 > 0.5 &&
                  !memcmp(a, c, pixels * 4 * sizeof *a),
              "sums: the redraw (reused %d) differs from the frame", r2.reused);
        for (size_t p = 0; p < pixels; ++p) depth[p] = (float)(depth[p] + 0.3);
        scene_frame(c, &r3, scene, v, sd, 0);
        sd.no_centre_sums = 1;
        scene_frame(b, &r2, scene, v, sd, 0);
        double top;
        const double worst = band_difference(c, b, pixels, bands, &top);
        printf("  kept frame: redrawn with its sums to the bit; other depths built again "
               "(reused %d), max difference %.3g of %.3g\n", r3.reused, worst, top);
        CHECK(!r3.reused && top > 0.5 && worst <= 2e-6 * top,
              "sums: other depths reused %d, difference %g of %g", r3.reused, worst, top);
        /* Kept segments: the redraw keeps the drawn fragments, the next frame resolves
         * them; both add the kept sums. */
        sd.no_centre_sums = 0;
        sd.no_keep = 0;
        sd.rebuild = 1; /* not the frame without sums just built */
        scene_frame(a, &r1, scene, v, sd, 0);
        sd.rebuild = 0;
        scene_frame(b, &r2, scene, v, sd, 0);
        scene_frame(c, &r3, scene, v, sd, 0);
        const double kept = band_difference(a, b, pixels, bands, &top);
        const double resolved = band_difference(a, c, pixels, bands, &top);
        printf("  kept segments: kept %d, resolved %d; differences %.3g and %.3g of %.3g\n",
               (int)r2.gl.keep, r3.resolved, kept, resolved, top);
        CHECK(r1.cases.summed_centres > 0 && r2.gl.keep == PHX_GL_KEEP_KEPT && r3.resolved &&
                  top > 0.5 && kept == 0 &&
                  resolved <= 1e-6 * top,
              "sums: kept %d, resolved %d, differences %g and %g", (int)r2.gl.keep, r3.resolved,
              kept, resolved);
      }
      phx_gl_scene_destroy(scene);
    }
    free(k3);
    phx_gen_free(&g);
  }
  free(a);
  free(b);
  free(c);
  free(depth);
}

/* The cells' points: built only for a frame that takes an exact segment, and laid out in
 * a 2D texture whose limit is its side squared, not its side. On a scene whose texture
 * limit is lowered to 256 texels (a texture buffer of that size would hold 32 cells), a
 * 4096-cell warped box draws: a fans frame holds no points, an exact one holds all and
 * matches the reference (and, to the bit, the same frame in the context's own layout);
 * a fans frame with ties (an unwarped lattice seen along z) builds them on its way, only
 * the flagged cells' (compact), and matches the analytic chord and, to the bit, the frame
 * with every cell's points; so does a camera inside a warped box, whose cells across the
 * eye's plane are covers of the part of the window they reach. 2048 cells fit a limit of 128 and 4096 do not: a clear
 * error. */
static phx_gl_scene *points_scene(const phx_gen_grid *g, int limit, int expect) {
  phx_gl_scene *scene = NULL;
  char err[256];
  CHECK(phx_gl_scene_create(&scene, err, sizeof err, phx_osmesa_getproc, NULL) == PHX_OK, "%s",
        err);
  phx_gl_set_texture_limit(phx_gl_scene_gl(scene), limit);
  phx_raycast_block rb;
  memset(&rb, 0, sizeof rb);
  rb.block = g->block;
  rb.kappa = g->kappa;
  const int st = phx_gl_scene_set_blocks(scene, err, sizeof err, &rb, 1, 1);
  CHECK(st == expect, "set_blocks %d (%s), expected %d", st, err, expect);
  return scene;
}

/* The worst error of band 0 of a W x H image of the tie lattice seen along z against its
 * analytic optical depth (kappa 2 inside the square |x|, |y| < 0.5 of the view, 0 outside),
 * leaving out the pixels within 0.01 of the square's edges. */
static double square_error(const float *img, int W, int H) {
  double worst = 0;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      const double x = (2 * i + 1 - W) / (double)H, y = (H - 2 * j - 1) / (double)H;
      const double ax = fabs(x), ay = fabs(y);
      if ((ax > 0.49 && ax < 0.51) || (ay > 0.49 && ay < 0.51)) continue;
      worst = fmax(worst, fabs(img[4 * (j * W + i)] - (ax < 0.5 && ay < 0.5 ? 2 : 0)));
    }
  return worst;
}

/* A grid whose points exceed all_points_max_bytes: exact thickness uploads only the cells
 * whose fragments read them (phx_frame_desc.flag_drawn), compact, and draws the image of
 * every cell's points to the bit: in absorption with the centres' triangles drawn and with
 * them summed (only the cells drawn by their fans read points), in emission, and with a
 * transfer function (whose centre triangles carry their scalars from the CPU), each also in
 * the kept frame's redraw. At 96 x 72 some cells are drawn by their centres and some by their
 * fans; at 48 x 36 all by their centres, and then absorption reads no points at all. */
static void compact_exact(const phx_gen_grid *g, const phx_view *v, phx_gl_scene_desc sd) {
  char err[256];
  phx_raycast_block rb;
  memset(&rb, 0, sizeof rb);
  rb.block = g->block;
  rb.kappa = g->kappa;
  rb.emission = g->emission;
  rb.scalars = g->density;
  const double color[8] = {0, 0.2, 0.9, 0.1, 1, 0.9, 0.8, 0.1}, opacity[6] = {0, 0.6, 0.5,
                                                                                0.1, 1, 0.9};
  phx_tf tf;
  memset(&tf, 0, sizeof tf);
  tf.color = color;
  tf.ncolor = 2;
  tf.opacity = opacity;
  tf.nopacity = 3;
  tf.unit_distance = 0.3;
  const char *name[5] = {"absorption", "absorption, summed", "emission", "tf",
                         "absorption, summed"};
  for (int run = 0; run < 5; ++run) {
    const int Wc = run < 4 ? 96 : 48, Hc = run < 4 ? 72 : 36;
    const size_t nc = (size_t)Wc * Hc;
    float *ca = malloc(nc * 4 * sizeof *ca), *cb = malloc(nc * 4 * sizeof *cb);
    phx_gl_scene *scene[2];
    for (int k = 0; k < 2; ++k) {
      CHECK(phx_gl_scene_create(&scene[k], err, sizeof err, phx_osmesa_getproc, NULL) ==
                PHX_OK, "%s", err);
      CHECK(phx_gl_scene_set_blocks(scene[k], err, sizeof err, &rb, 1, 1) == PHX_OK, "%s", err);
      if (run == 3)
        CHECK(phx_gl_scene_set_tf(scene[k], err, sizeof err, &tf, 256) == PHX_OK, "%s", err);
    }
    phx_gl_scene_desc cd = sd;
    cd.width = Wc;
    cd.height = Hc;
    cd.thickness = PHX_GL_EXACT;
    cd.model = run == 2 ? PHX_GL_EMISSION : run == 3 ? PHX_GL_TF : PHX_GL_ABSORPTION;
    cd.no_centre_sums = run == 0;
    phx_gl_scene_report r;
    scene_frame(cb, &r, scene[1], v, cd, 0);
    CHECK(r.points_cells == (uint64_t)g->ncells, "%s: every cell's points (%llu)", name[run],
          (unsigned long long)r.points_cells);
    cd.all_points_max_bytes = 1;
    scene_frame(ca, &r, scene[0], v, cd, 0);
    const uint64_t fans = (uint64_t)g->ncells - r.cases.centre_cells - r.cases.subpixel_culled;
    /* The centre triangles carry their scalars (a transfer function's too): they read no
     * points. */
    const uint64_t reads = run == 4 ? 0 : fans;
    printf("  exact frame %dx%d, %s, compact points: %llu cells' (%llu drawn by their "
           "centres, %llu by their fans)\n", Wc, Hc, name[run],
           (unsigned long long)r.points_cells, (unsigned long long)r.cases.centre_cells,
           (unsigned long long)fans);
    CHECK(r.cases.centre_cells > 0 && (run == 4) == (fans == 0) && r.points_cells == reads &&
              !memcmp(ca, cb, nc * 4 * sizeof *ca),
          "%s: compact exact points of %llu cells (%llu read them): the image of every cell's",
          name[run], (unsigned long long)r.points_cells, (unsigned long long)reads);
    CHECK((run == 1 || run == 4) == (r.cases.summed_centres > 0), "%s: %llu centres summed",
          name[run], (unsigned long long)r.cases.summed_centres);
    scene_frame(ca, &r, scene[0], v, cd, 0);
    CHECK(r.reused && r.points_cells == reads && !memcmp(ca, cb, nc * 4 * sizeof *ca),
          "%s: the kept exact frame with compact points (%llu): reused %d, the same image",
          name[run], (unsigned long long)r.points_cells, r.reused);
    for (int k = 0; k < 2; ++k) phx_gl_scene_destroy(scene[k]);
    free(ca);
    free(cb);
  }
}

static void test_points(void) {
  phx_gen_grid g = gen("gen:warpedbox?n=16&amp=0.15&kappa=2");
  const int W = 64, H = 48;
  const size_t npx = (size_t)W * H;
  float *a = malloc(npx * 4 * sizeof *a), *b = malloc(npx * 4 * sizeof *b);
  float *want = malloc(npx * 4 * sizeof *want);
  const phx_view v = make_view(cams[1].pos, cams[1].at, cams[1].parallel, cams[1].scale);
  phx_gl_scene_desc sd;
  memset(&sd, 0, sizeof sd);
  sd.width = W;
  sd.height = H;
  sd.threads = 2;
  /* Triangles at every centre, as the compositor's own frame (compare) draws them, so that
   * the two can agree to the bit (sums add in another order: gl.sums). */
  sd.no_centre_sums = 1;
  phx_gl_scene *low = points_scene(&g, 256, PHX_OK), *own = points_scene(&g, 0, PHX_OK);
  phx_gl_scene_report r;
  scene_frame(a, &r, low, &v, sd, 0);
  printf("  fans frame: exact segments %d, points on the GPU for %llu of %llu cells\n",
         r.exact_segments, (unsigned long long)r.points_cells, (unsigned long long)g.ncells);
  CHECK(!r.exact_segments && r.points_cells == 0, "a fans frame without ties holds %llu "
        "cells' points", (unsigned long long)r.points_cells);
  sd.thickness = PHX_GL_EXACT;
  scene_frame(a, &r, low, &v, sd, 0);
  CHECK(r.points_cells == (uint64_t)g.ncells, "exact frame: points of %llu cells",
        (unsigned long long)r.points_cells);
  scene_frame(b, &r, own, &v, sd, 0);
  CHECK(!memcmp(a, b, npx * 4 * sizeof *a), "the points' layout changed the exact image");
  /* The reference, with the triangle faces the exact segment intersects. */
  const result e = compare(&g, &v, W, H, EXACT, 0, want);
  printf("  exact frame, 32 cells a row of 256 texels: identical to the context's layout; "
         "reference rmse %.3g, max %.3g (mean %.3g)\n", e.rmse, e.max_abs, e.mean_ref);
  CHECK(e.rmse <= 2e-4 * (1 + e.mean_ref) && e.outliers <= 2, "exact vs reference: rmse %g",
        e.rmse);
  CHECK(!memcmp(a, want, npx * 4 * sizeof *a), "the scene's exact frame differs from the "
        "compositor's");
  compact_exact(&g, &v, sd);
  phx_gl_scene_destroy(low);
  phx_gl_scene_destroy(own);
  /* Too many cells for the lowered limit: refused by the first frame that needs them. */
  phx_gl_scene *tight = points_scene(&g, 128, PHX_OK);
  char err[256] = "";
  sd.thickness = PHX_GL_FANS;
  CHECK(phx_gl_scene_render(tight, &r, err, sizeof err, &v, &sd) == PHX_OK, "fans: %s", err);
  sd.thickness = PHX_GL_EXACT;
  CHECK(phx_gl_scene_render(tight, &r, err, sizeof err, &v, &sd) == PHX_E_GL &&
            strstr(err, "GL_MAX_TEXTURE_SIZE 128: 2048 cells"),
        "4096 cells at a limit of 128: '%s'", err);
  printf("  limit 128: '%s'\n", err);
  phx_gl_scene_destroy(tight);
  phx_gen_free(&g);
  /* Ties: an unwarped 20^3 lattice along z (8000 cells, of the 8192 that fit), its faces
   * edge-on; fans mode measures those cells per fragment, which builds the points
   * mid-frame. kappa 2 inside the square. */
  g = gen("gen:warpedbox?n=20&amp=0&kappa=2");
  const double top[3] = {0.5, 0.5, 4}, at[3] = {0.5, 0.5, 0.5};
  const phx_view z = make_view(top, at, 1, 1.0);
  phx_gl_scene *ties = points_scene(&g, 256, PHX_OK);
  sd.thickness = PHX_GL_FANS;
  sd.no_centre_cells = 1; /* classified, so that the ties are flagged */
  scene_frame(a, &r, ties, &z, sd, 0);
  const double worst = square_error(a, W, H);
  printf("  ties along z: %llu tie cells, points of %llu cells; analytic worst error %.3g\n",
         (unsigned long long)(r.cases.tie_cells + r.cases.tie_covers),
         (unsigned long long)r.points_cells, worst);
  /* Compact points: only the flagged cells' (each tie cell once), and the image to the bit
   * that of every cell's points at their own ids (all_points). */
  const uint64_t flagged = r.cases.tie_cells + r.cases.tie_covers + r.cases.eye_plane_covers;
  CHECK(r.exact_segments && r.points_cells > 0 && r.points_cells <= flagged,
        "ties: points of %llu cells, the flagged (%llu at most)",
        (unsigned long long)r.points_cells, (unsigned long long)flagged);
  CHECK(worst <= 2e-3 * 2, "ties: analytic error %g", worst);
  sd.all_points = 1;
  scene_frame(b, &r, ties, &z, sd, 0);
  sd.all_points = 0;
  CHECK(r.points_cells == (uint64_t)g.ncells && !memcmp(a, b, npx * 4 * sizeof *a),
        "ties: every cell's points (%llu) give the compact points' image",
        (unsigned long long)r.points_cells);
  phx_gl_scene_destroy(ties);
  /* Drawn by their centres (the default for cells this small), the same tie cells take
   * the exact segment on the CPU: no cell is classified or flagged, no points go to the
   * GPU, and the image is the analytic one (kappa 2 inside the square). */
  ties = points_scene(&g, 256, PHX_OK);
  sd.no_centre_cells = 0;
  scene_frame(b, &r, ties, &z, sd, 0);
  const double centred = square_error(b, W, H);
  printf("  ties along z, by their centres: %llu of %llu cells, points of %llu; analytic worst "
         "error %.3g\n", (unsigned long long)r.cases.centre_cells, (unsigned long long)g.ncells,
         (unsigned long long)r.points_cells, centred);
  CHECK(r.cases.centre_cells + r.cases.subpixel_culled == (uint64_t)g.ncells &&
            r.cases.tie_cells == 0 && r.points_cells == 0 && !r.exact_segments,
        "ties by their centres: %llu centre cells, %llu tie cells, points of %llu",
        (unsigned long long)r.cases.centre_cells, (unsigned long long)r.cases.tie_cells,
        (unsigned long long)r.points_cells);
  CHECK(centred <= 1e-6, "ties by their centres: analytic error %g", centred);
  phx_gl_scene_destroy(ties);
  phx_gen_free(&g);
  /* The camera inside a warped box: the cells across the eye's plane are covers of the
   * part of the window they can reach (eye_plane_box), fewer than the cells across it,
   * with compact points; the image is that of every cell's points. */
  g = gen("gen:warpedbox?n=16&amp=0.15&kappa=2");
  const double in[3] = {0.52, 0.47, 0.5}, ahead[3] = {0.1, 0.6, 0.9};
  const phx_view iv = make_view(in, ahead, 0, 60);
  phx_gl_scene *inside = points_scene(&g, 0, PHX_OK);
  scene_frame(a, &r, inside, &iv, sd, 0);
  const uint64_t compact = r.points_cells, covers = r.cases.eye_plane_covers;
  sd.all_points = 1;
  scene_frame(b, &r, inside, &iv, sd, 0);
  sd.all_points = 0;
  printf("  camera inside: %llu cells across the eye's plane, %llu covers, compact points of "
         "%llu cells\n", (unsigned long long)r.cases.behind_eye_cells,
         (unsigned long long)covers, (unsigned long long)compact);
  CHECK(covers > 0 && covers < r.cases.behind_eye_cells && compact < (uint64_t)g.ncells &&
            !memcmp(a, b, npx * 4 * sizeof *a),
        "camera inside: %llu covers of %llu cells behind or across, compact points of %llu: "
        "the image of every cell's points", (unsigned long long)covers,
        (unsigned long long)r.cases.behind_eye_cells, (unsigned long long)compact);
  phx_gl_scene_destroy(inside);
  phx_gen_free(&g);
  free(a);
  free(b);
  free(want);
}

/* The raw GL a host would call, through the same getproc. */
#define HOST_FUNCS(X)                                                                      \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                                             \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                                             \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                                       \
  X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers)                                           \
  X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)                                           \
  X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)                                     \
  X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample)               \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)                             \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)                               \
  X(PFNGLCLEARDEPTHPROC, ClearDepth)                                                       \
  X(PFNGLCLEARCOLORPROC, ClearColor)                                                       \
  X(PFNGLCLEARPROC, Clear)                                                                 \
  X(PFNGLSCISSORPROC, Scissor)                                                             \
  X(PFNGLENABLEPROC, Enable)                                                               \
  X(PFNGLDISABLEPROC, Disable)                                                             \
  X(PFNGLREADPIXELSPROC, ReadPixels)                                                       \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                                                     \
  X(PFNGLGETERRORPROC, GetError)
static struct {
#define X(type, name) type name;
  HOST_FUNCS(X)
#undef X
} host;

static void host_load(void) {
#define X(type, name)                                                                      \
  {                                                                                        \
    phx_gl_proc p = phx_osmesa_getproc(NULL, "gl" #name);                                  \
    CHECK(p != NULL, "gl" #name);                                                          \
    memcpy(&host.name, &p, sizeof p);                                                      \
  }
  HOST_FUNCS(X)
#undef X
}

/* A host framebuffer W x H: RGBA32F colour and a depth format, samples 0 or more. */
static GLuint host_fbo(GLuint rb[2], int W, int H, GLenum depth, int samples) {
  GLuint fbo;
  host.GenFramebuffers(1, &fbo);
  host.BindFramebuffer(GL_FRAMEBUFFER, fbo);
  host.GenRenderbuffers(2, rb);
  host.BindRenderbuffer(GL_RENDERBUFFER, rb[0]);
  host.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA32F, W, H);
  host.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[0]);
  host.BindRenderbuffer(GL_RENDERBUFFER, rb[1]);
  host.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, depth, W, H);
  const int stencil = depth == GL_DEPTH24_STENCIL8 || depth == GL_DEPTH32F_STENCIL8;
  host.FramebufferRenderbuffer(GL_FRAMEBUFFER, stencil ? GL_DEPTH_STENCIL_ATTACHMENT : GL_DEPTH_ATTACHMENT,
                               GL_RENDERBUFFER, rb[1]);
  CHECK(host.CheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE, "host fbo");
  return fbo;
}

static void test_host(void) {
  host_load();
  const int W = 40, H = 30;
  char err[256];
  /* Depth: the left half at window depth 0.25, the right half at the far plane. */
  const GLenum formats[3] = {GL_DEPTH24_STENCIL8, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT24};
  float *depth = malloc((size_t)W * H * sizeof *depth);
  for (int f = 0; f < 3; ++f)
    for (int samples = 0; samples <= 4; samples += 4) {
      GLuint rb[2];
      const GLuint fbo = host_fbo(rb, W, H, formats[f], samples);
      host.Enable(GL_SCISSOR_TEST);
      host.Scissor(0, 0, W / 2, H);
      host.ClearDepth(0.25);
      host.Clear(GL_DEPTH_BUFFER_BIT);
      host.Scissor(W / 2, 0, W - W / 2, H);
      host.ClearDepth(1.0);
      host.Clear(GL_DEPTH_BUFFER_BIT);
      host.Disable(GL_SCISSOR_TEST);
      for (int parallel = 0; parallel <= 1; ++parallel) {
        CHECK(phx_gl_read_depth(gl, err, sizeof err, depth, 2, 3, W - 4, H - 5, 1.0, 11.0,
                                parallel) == PHX_OK, "read_depth: %s", err);
        /* The inverse projections: perspective 2nf / (f + n - (2z - 1)(f - n)), parallel
         * n + z (f - n). */
        const double want = parallel ? 1.0 + 0.25 * 10.0 : 22.0 / (12.0 + 0.5 * 10.0);
        double worst = 0;
        int far = 1;
        for (int j = 0; j < H - 5; ++j)
          for (int i = 0; i < W - 4; ++i) {
            const float d = depth[j * (W - 4) + i];
            if (i + 2 < W / 2) worst = fmax(worst, fabs(d - want) / want);
            else far &= isinf(d) && d > 0;
          }
        GLint bound = 0;
        host.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &bound);
        printf("  host depth, format 0x%04x, %d samples, %s: relative error %.3g, far plane "
               "%s, bindings %s\n", (unsigned)formats[f], samples,
               parallel ? "parallel" : "perspective", worst, far ? "+inf" : "WRONG",
               bound == (GLint)fbo ? "kept" : "LOST");
        CHECK(worst <= 1e-5 && far && bound == (GLint)fbo, "read_depth");
      }
      host.BindFramebuffer(GL_FRAMEBUFFER, 0);
      host.DeleteFramebuffers(1, &fbo);
      host.DeleteRenderbuffers(2, rb);
    }
  free(depth);

  /* Composite: a frame of the slabs over a host colour, each model, at an offset. */
  phx_gen_grid g = gen("gen:slabs?n=3&nz=1");
  const double pos[3] = {0.5, 0.5, 3}, at[3] = {0.5, 0.5, 0.5};
  const phx_view v = make_view(pos, at, 1, 0.7);
  phx_gl_scene *scene = NULL;
  CHECK(phx_gl_scene_create(&scene, err, sizeof err, phx_osmesa_getproc, NULL) == PHX_OK, "%s", err);
  phx_raycast_block rb;
  memset(&rb, 0, sizeof rb);
  rb.block = g.block;
  rb.kappa = g.kappa;
  rb.emission = g.emission;
  CHECK(phx_gl_scene_set_blocks(scene, err, sizeof err, &rb, 1, 1) == PHX_OK, "%s", err);
  const int w = 24, h = 20, X0 = 5, Y0 = 3, HW = 36, HH = 28;
  float *tau = malloc((size_t)w * h * 4 * sizeof *tau), *rad = malloc((size_t)w * h * 4 * sizeof *rad);
  float *out = malloc((size_t)HW * HH * 4 * sizeof *out);
  phx_gl_scene_desc sd;
  memset(&sd, 0, sizeof sd);
  sd.width = w;
  sd.height = h;
  sd.model = PHX_GL_ABSORPTION;
  CHECK(phx_gl_scene_render(scene, NULL, err, sizeof err, &v, &sd) == PHX_OK, "%s", err);
  CHECK(phx_gl_read(phx_gl_scene_gl(scene), tau, (size_t)w * h * 4, NULL) == PHX_OK, "read");
  sd.model = PHX_GL_EMISSION;
  CHECK(phx_gl_scene_render(scene, NULL, err, sizeof err, &v, &sd) == PHX_OK, "%s", err);
  CHECK(phx_gl_read(phx_gl_scene_gl(scene), rad, (size_t)w * h * 4, NULL) == PHX_OK, "read");
  const float dst[4] = {0.5f, 0.25f, 1.0f, 0.75f};
  for (int model = 0; model < 2; ++model) {
    if (model == 0) {
      sd.model = PHX_GL_ABSORPTION;
      CHECK(phx_gl_scene_render(scene, NULL, err, sizeof err, &v, &sd) == PHX_OK, "%s", err);
    }
    GLuint hrb[2];
    const GLuint fbo = host_fbo(hrb, HW, HH, GL_DEPTH24_STENCIL8, 0);
    host.ClearColor(dst[0], dst[1], dst[2], dst[3]);
    host.Clear(GL_COLOR_BUFFER_BIT);
    CHECK(phx_gl_composite(phx_gl_scene_gl(scene), err, sizeof err, X0, Y0, 1, model ? tau : NULL) == PHX_OK,
          "composite: %s", err);
    host.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    host.ReadPixels(0, 0, HW, HH, GL_RGBA, GL_FLOAT, out);
    CHECK(host.GetError() == GL_NO_ERROR, "host read");
    double worst = 0;
    int covered = 0;
    for (int j = 0; j < HH; ++j)
      for (int i = 0; i < HW; ++i) {
        /* The frame's pixel (row 0 at the top) under host pixel (i, j) (row 0 at the bottom). */
        const int fi = i - X0, fj = h - 1 - (j - Y0);
        const int in = fi >= 0 && fi < w && fj >= 0 && fj < h;
        const float *o = out + 4 * (j * HW + i);
        const double T = in ? exp(-tau[4 * (fj * w + fi)]) : 1.0;
        const double C = !in ? 0.0 : model ? rad[4 * (fj * w + fi)] : 1.0 - T;
        covered += in && T < 1;
        /* One band is shown gray: T and C in every RGB channel, and the alpha. */
        for (int k = 0; k < 3; ++k) worst = fmax(worst, fabs(o[k] - (C + dst[k] * T)));
        if (getenv("PHX_DEBUG") && in && i == X0 + w / 2 && j == Y0 + h / 2)
          printf("    pixel (%d, %d): got %g %g %g %g, T %g C %g\n", i, j, o[0], o[1], o[2], o[3], T, C);
        worst = fmax(worst, fabs(o[3] - ((1 - T) + dst[3] * T)));
      }
    printf("  composite, %s: %d pixels covered, worst error %.3g vs C + dst T\n",
           model ? "emission" : "absorption", covered, worst);
    CHECK(covered > 50 && worst <= 1e-5, "composite");
    host.BindFramebuffer(GL_FRAMEBUFFER, 0);
    host.DeleteFramebuffers(1, &fbo);
    host.DeleteRenderbuffers(2, hrb);
    if (model == 0) {
      sd.model = PHX_GL_EMISSION;
      CHECK(phx_gl_scene_render(scene, NULL, err, sizeof err, &v, &sd) == PHX_OK, "%s", err);
    }
  }
  CHECK(phx_gl_composite(phx_gl_scene_gl(scene), err, sizeof err, 0, 0, 1, NULL) == PHX_E_INVALID,
        "emission without tau");

  /* Reuse: the previous frame's view, size and settings redraw its fans from the vertex
   * buffer, to the image of a frame built afresh (tau, the first absorption frame, bit for
   * bit); another model, a moved eye or new data build again. */
  {
    phx_gl_scene_report rr;
    float *again = malloc((size_t)w * h * 4 * sizeof *again);
    sd.model = PHX_GL_ABSORPTION;
    CHECK(phx_gl_scene_render(scene, &rr, err, sizeof err, &v, &sd) == PHX_OK && !rr.reused,
          "reuse: after the emission frame, absorption builds (reused %d)", rr.reused);
    const uint64_t triangles = rr.gl.triangles, classified = rr.cases.count[PHX_CASE_STANDARD];
    CHECK(phx_gl_scene_render(scene, &rr, err, sizeof err, &v, &sd) == PHX_OK && rr.reused &&
              rr.classify_seconds == 0 && rr.gl.triangles == triangles &&
              rr.cases.count[PHX_CASE_STANDARD] == classified,
          "reuse: the same frame again is redrawn (reused %d)", rr.reused);
    CHECK(phx_gl_read(phx_gl_scene_gl(scene), again, (size_t)w * h * 4, NULL) == PHX_OK, "read");
    CHECK(memcmp(again, tau, (size_t)w * h * 4 * sizeof *tau) == 0,
          "reuse: the redrawn image is the built one, bit for bit");
    phx_view moved = v;
    moved.eye[0] = nextafter(moved.eye[0], 1.0);
    CHECK(phx_gl_scene_render(scene, &rr, err, sizeof err, &moved, &sd) == PHX_OK && !rr.reused,
          "reuse: an eye moved by one ulp builds again");
    CHECK(phx_gl_scene_set_blocks(scene, err, sizeof err, &rb, 1, 1) == PHX_OK, "%s", err);
    CHECK(phx_gl_scene_render(scene, &rr, err, sizeof err, &moved, &sd) == PHX_OK && !rr.reused,
          "reuse: new data build again");
    printf("  reuse: redraw of %llu triangles equals the built frame\n",
           (unsigned long long)triangles);
    free(again);
  }
  phx_gl_scene_destroy(scene);
  free(tau);
  free(rad);
  free(out);
  phx_gen_free(&g);
}

/* The largest difference between two images of n floats, relative to the larger's
 * largest magnitude (0 when both are 0). */
static double image_difference(const float *a, const float *b, size_t n) {
  double worst = 0, top = 0;
  for (size_t k = 0; k < n; ++k) {
    worst = fmax(worst, fabs((double)a[k] - b[k]));
    top = fmax(top, fmax(fabs((double)a[k]), fabs((double)b[k])));
  }
  return top > 0 ? worst / top : worst;
}

/* A getproc without glMemoryBarrier (GL 4.2): a context that cannot keep segments. */
static phx_gl_proc no_memory_barrier(void *user, const char *name) {
  if (!strcmp(name, "glMemoryBarrier")) return NULL;
  return phx_osmesa_getproc(user, name);
}

/*
 * Kept segments: a redraw of the kept fans (the camera still) keeps its fragments'
 * segments, and the next redraw composites them without drawing (phx_gl_resolve). Its
 * image must be the one a draw gives with the same transfer function (no_keep), in every
 * model the edit applies to, both thickness modes, parallel and perspective, with opaque
 * depths, each integration; a moved camera, other opaque depths, a record over its
 * budget or a context without GL 4.3's entry points draw again.
 */
static void test_keep(void) {
  char err[256];
  phx_gen_grid g = gen("gen:random?n=6&sigma=0.15");
  /* scene[0] keeps and resolves; scene[1] draws every frame (no_keep), for comparison. */
  phx_gl_scene *scene[2] = {NULL, NULL};
  phx_raycast_block rb;
  memset(&rb, 0, sizeof rb);
  rb.block = g.block;
  rb.kappa = g.kappa;
  rb.emission = g.emission;
  rb.scalars = g.density;
  for (int k = 0; k < 2; ++k) {
    CHECK(phx_gl_scene_create(&scene[k], err, sizeof err, phx_osmesa_getproc, NULL) == PHX_OK,
          "%s", err);
    CHECK(phx_gl_scene_set_blocks(scene[k], err, sizeof err, &rb, 1, 1) == PHX_OK, "%s", err);
  }
  /* Three transfer functions over the density's [0, 1] with the same culling (alpha > 0
   * wherever the scalars are), differing in colour and opacity. */
  const double color[3][8] = {{0, 1, 0, 0, 1, 0, 0, 1},
                              {0, 0.2, 0.9, 0.1, 1, 0.9, 0.8, 0.1},
                              {0, 0, 1, 1, 1, 1, 0.5, 0}};
  const double opacity[3][6] = {{0, 0.2, 0.5, 0.9, 1, 0.4},
                                {0, 0.6, 0.5, 0.1, 1, 0.9},
                                {0, 0.9, 0.5, 0.9, 1, 0.9}};
  phx_tf tf[3];
  for (int k = 0; k < 3; ++k) {
    tf[k].color = color[k];
    tf[k].ncolor = 2;
    tf[k].opacity = opacity[k];
    tf[k].nopacity = 3;
    tf[k].unit_distance = 0.3;
  }
  const int w = 48, h = 40;
  const size_t n = (size_t)w * h * 4;
  float *img[2] = {malloc(n * sizeof(float)), malloc(n * sizeof(float))};
  float *depth = malloc((size_t)w * h * sizeof *depth);
  const double pos[3] = {2.1, 1.7, 2.6}, at[3] = {0.5, 0.5, 0.5};
  const char *what[3] = {"absorption", "emission", "tf"};
  int resolved_frames = 0;
  double worst = 0;
  for (int parallel = 0; parallel <= 1; ++parallel)
    for (int thickness = 0; thickness <= 1; ++thickness)
      for (int clipped = 0; clipped <= 1; ++clipped)
        for (int model = 0; model < 3; ++model)
          /* keep_on_build, for the ordered models in half the settings: the build keeps,
           * and every edit after it resolves. */
          for (int on_build = 0; on_build <= (model != PHX_GL_ABSORPTION && parallel == thickness);
               ++on_build) {
          const phx_view v = make_view(pos, at, parallel, parallel ? 0.9 : 35);
          phx_gl_scene_desc sd;
          memset(&sd, 0, sizeof sd);
          sd.width = w;
          sd.height = h;
          sd.model = (phx_gl_model)model;
          sd.thickness = (phx_gl_thickness)thickness;
          sd.tf_integration = model == PHX_GL_TF ? PHX_GL_TF_AUTO : 0;
          sd.tolerance = 1e-3;
          sd.keep_on_build = on_build;
          /* Opaque geometry across the grid: a depth rising across the image. */
          for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i) depth[j * w + i] = (float)(2.4 + 1.2 * i / w);
          sd.scene_depth = clipped ? depth : NULL;
          /* Built, then edited three times with the camera still: the first edit draws and
           * keeps, the next two resolve; each image against scene[1]'s draw of it. */
          uint64_t summed = 0; /* centres the kept frame summed (absorption) */
          for (int edit = 0; edit <= 3; ++edit) {
            if (model == PHX_GL_TF)
              for (int k = 0; k < 2; ++k)
                CHECK(phx_gl_scene_set_tf(scene[k], err, sizeof err, &tf[edit % 3], 1024) ==
                          PHX_OK,
                      "%s", err);
            /* Each integration in turn: the resolve compiles its own program for each. */
            if (model == PHX_GL_TF) sd.tf_integration = (edit + 2 * parallel + thickness) % 4;
            sd.background[0] = model == PHX_GL_EMISSION ? 0.1f * edit : 0.0f;
            sd.background[2] = model == PHX_GL_ABSORPTION ? 0.0f : 0.05f * edit;
            phx_gl_scene_report rep[2];
            for (int k = 0; k < 2; ++k) {
              sd.no_keep = k;
              CHECK(phx_gl_scene_render(scene[k], &rep[k], err, sizeof err, &v, &sd) == PHX_OK,
                    "%s", err);
              CHECK(phx_gl_read(phx_gl_scene_gl(scene[k]), img[k], n, NULL) == PHX_OK, "read");
            }
            summed = rep[0].cases.summed_centres;
            const double diff = image_difference(img[0], img[1], n);
            const phx_gl_keep want = edit == 0   ? (on_build ? PHX_GL_KEEP_KEPT : PHX_GL_KEEP_NONE)
                                     : edit == 1 && !on_build ? PHX_GL_KEEP_KEPT
                                                              : PHX_GL_KEEP_RESOLVED;
            if (edit > 0)
              printf("  %s, %s, %s%s%s, edit %d: %s (%llu segments, longest list %llu), "
                     "difference %.3g\n",
                     what[model], parallel ? "parallel" : "perspective",
                     thickness ? "exact" : "fans", clipped ? ", clipped" : "",
                     on_build ? ", kept on build" : "", edit,
                     rep[0].resolved ? "resolved" : "drawn and kept",
                     (unsigned long long)rep[0].gl.kept_segments,
                     (unsigned long long)rep[0].gl.longest_list, diff);
            CHECK(rep[0].gl.keep == want && rep[0].resolved == (want == PHX_GL_KEEP_RESOLVED) &&
                      rep[0].reused == (edit > 0) && rep[1].gl.keep == PHX_GL_KEEP_NONE,
                  "keep: edit %d kept %d (want %d), resolved %d, reused %d", edit,
                  (int)rep[0].gl.keep, (int)want, rep[0].resolved, rep[0].reused);
            /* A kept draw is the draw; a resolve composites the same segments in the same
             * order in the shader, where the blending unit did it (a rounding apart). */
            CHECK(want == PHX_GL_KEEP_RESOLVED ? diff <= 1e-6 : diff == 0,
                  "keep: edit %d differs from the draw by %.3g", edit, diff);
            if (want == PHX_GL_KEEP_RESOLVED) {
              ++resolved_frames;
              worst = fmax(worst, diff);
              CHECK(rep[0].gl.kept_segments == rep[1].gl.fragments,
                    "keep: %llu segments for %llu fragments",
                    (unsigned long long)rep[0].gl.kept_segments,
                    (unsigned long long)rep[1].gl.fragments);
            }
          }
          /* What voids a record: other opaque depths, a moved eye. */
          phx_gl_scene_report rep;
          sd.no_keep = 0;
          /* (A frame that summed centres, cut at the old depths, is built again.) */
          if (clipped) {
            depth[0] += 0.01f;
            CHECK(phx_gl_scene_render(scene[0], &rep, err, sizeof err, &v, &sd) == PHX_OK &&
                      !rep.resolved &&
                      (summed ? !rep.reused : rep.reused && rep.gl.keep == PHX_GL_KEEP_KEPT),
                  "keep: other opaque depths draw again (reused %d, resolved %d, keep %d, %llu "
                  "centres summed)", rep.reused, rep.resolved, (int)rep.gl.keep,
                  (unsigned long long)summed);
          }
          phx_view moved = v;
          moved.eye[1] = nextafter(moved.eye[1], 9.0);
          CHECK(phx_gl_scene_render(scene[0], &rep, err, sizeof err, &moved, &sd) == PHX_OK &&
                    !rep.reused && !rep.resolved,
                "keep: a moved eye builds again");
        }
  /* A record over its budget is not kept, and the frame is drawn. */
  {
    const phx_view v = make_view(pos, at, 0, 35);
    phx_gl_scene_desc sd;
    memset(&sd, 0, sizeof sd);
    sd.width = w;
    sd.height = h;
    sd.keep_max_bytes = 4096;
    phx_gl_scene_report rep;
    for (int k = 0; k < 3; ++k)
      CHECK(phx_gl_scene_render(scene[0], &rep, err, sizeof err, &v, &sd) == PHX_OK, "%s", err);
    CHECK(rep.reused && !rep.resolved && rep.gl.keep == PHX_GL_KEEP_TOO_LARGE,
          "keep: a record over its budget (keep %d)", (int)rep.gl.keep);
  }
  /* A context without GL 4.3's entry points draws every redraw and says why. */
  {
    phx_gl_scene *old = NULL;
    CHECK(phx_gl_scene_create(&old, err, sizeof err, no_memory_barrier, NULL) == PHX_OK, "%s",
          err);
    CHECK(phx_gl_scene_set_blocks(old, err, sizeof err, &rb, 1, 1) == PHX_OK, "%s", err);
    const phx_view v = make_view(pos, at, 0, 35);
    phx_gl_scene_desc sd;
    memset(&sd, 0, sizeof sd);
    sd.width = w;
    sd.height = h;
    phx_gl_scene_report rep;
    int drawn = 0;
    for (int k = 0; k < 3; ++k) {
      CHECK(phx_gl_scene_render(old, &rep, err, sizeof err, &v, &sd) == PHX_OK, "%s", err);
      drawn += k > 0 && rep.reused && !rep.resolved && rep.gl.keep == PHX_GL_KEEP_UNSUPPORTED;
    }
    CHECK(drawn == 2, "keep: without glMemoryBarrier the redraws draw (%d of 2)", drawn);
    phx_gl_scene_destroy(old);
  }
  printf("  %d frames resolved, worst difference %.3g\n", resolved_frames, worst);
  /* 24 settings with 2 resolved edits each, and 8 kept on build with 3. */
  CHECK(resolved_frames == 24 * 2 + 8 * 3, "keep: %d frames resolved", resolved_frames);
  free(img[0]);
  free(img[1]);
  free(depth);
  for (int k = 0; k < 2; ++k) phx_gl_scene_destroy(scene[k]);
  phx_gen_free(&g);
}

/* A getproc without glTexBuffer. */
static phx_gl_proc no_texbuffer(void *user, const char *name) {
  if (!strcmp(name, "glTexBuffer")) return NULL;
  return phx_osmesa_getproc(user, name);
}

static void test_badinput(void) {
  phx_gl *bad = NULL;
  char err[256];
  CHECK(phx_gl_create(&bad, err, sizeof err, no_texbuffer, NULL) == PHX_E_GL && !bad &&
            strstr(err, "glTexBuffer"),
        "a missing entry point: '%s'", err);
  CHECK(phx_gl_create(&bad, err, sizeof err, NULL, NULL) == PHX_E_INVALID, "no getproc");
  phx_gl_frame f;
  memset(&f, 0, sizeof f);
  f.width = 0;
  f.height = 10;
  const phx_view v = make_view(cams[0].pos, cams[0].at, 1, 1);
  f.view = &v;
  CHECK(phx_gl_render(gl, NULL, err, sizeof err, &f, NULL, 0) == PHX_E_INVALID, "width 0");
  f.width = 1 << 20;
  CHECK(phx_gl_render(gl, NULL, err, sizeof err, &f, NULL, 0) == PHX_E_INVALID &&
            strstr(err, "pixels a side"),
        "a huge image: '%s'", err);
  f.width = 10;
  phx_gpu_vertex one[2];
  memset(one, 0, sizeof one);
  CHECK(phx_gl_render(gl, NULL, err, sizeof err, &f, one, 2) == PHX_E_INVALID,
        "a vertex count that is not a multiple of 3");
  CHECK(phx_gl_render(gl, NULL, err, sizeof err, &f, NULL, 0) == PHX_OK, "an empty frame: %s",
        err);
  /* Every run-time warning at once fits PHX_GL_WARNING_BYTES, each named whole. */
  phx_gl_scene_report rep;
  memset(&rep, 0, sizeof rep);
  rep.exact_segments = 1;
  rep.ray_pixels = 0.3;
  rep.cases.sliver_fan_cells = 123456789012ull;
  rep.kappa_clamped = 123456789012ull;
  char w[PHX_GL_WARNING_BYTES];
  CHECK(phx_gl_scene_warning(w, sizeof w, &rep, PHX_GL_ABSORPTION) && strstr(w, "narrow") &&
            strstr(w, "edge-on") && strstr(w, "not the exact value") && strlen(w) + 1 < sizeof w,
        "three warnings in %zu bytes: '%s'", sizeof w, w);
  char small[40];
  CHECK(phx_gl_scene_warning(small, sizeof small, &rep, PHX_GL_ABSORPTION) &&
            strlen(small) == sizeof small - 1,
        "cut at the buffer's end: '%s'", small);
}

int main(int argc, char **argv) {
  char err[256];
  if (phx_osmesa_open(&ctx, err, sizeof err) != PHX_OK) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  if (phx_gl_create(&gl, err, sizeof err, phx_osmesa_getproc, NULL) != PHX_OK) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  printf("GL: %s, %s\n", phx_gl_renderer(gl), phx_gl_version(gl));
  const check_section sections[] = {{"planar", test_planar},
                                    {"warped", test_warped},
                                    {"clip", test_clip},
                                    {"chunks", test_chunks},
                                    {"subpixel", test_subpixel},
                                    {"sums", test_sums},
                                    {"points", test_points},
                                    {"host", test_host},
                                    {"keep", test_keep},
                                    {"badinput", test_badinput}};
  const int rc = check_run(sections, (int)(sizeof sections / sizeof sections[0]),
                           argc > 1 ? argv[1] : NULL);
  phx_gl_destroy(gl);
  phx_osmesa_close(ctx);
  return rc;
}
