/* scene.c - a renderer's frame on the compositor (phx_gl_scene.h). */
#include "phx_gl_scene.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct phx_gl_scene {
  phx_gl *gl;
  phx_frame *frame;
  phx_block *blocks; /* copies; their xyz belong to the caller */
  size_t nblocks, ncells;
  int nbands, has_kappa, has_scalars, convex;
  uint8_t *empty;    /* per cell: neither absorbs nor emits in any band */
  uint8_t *tf_skip;  /* per cell: zero opacity under the transfer function */
  float *scalar_lo, *scalar_hi; /* per cell: its corner scalars' range */
  float *scalars;               /* per cell: its 8 point scalars (the fans' vertex scalars) */
  float *kappa;                 /* per cell: nbands extinctions as the GPU has them, or NULL */
  int has_tf;
  int points_all; /* the GPU holds every cell's points (load_points) */
  /* The transfer function's table as the GPU has it (tf_n texels of r, g, b, kappa over
   * [tf_lo, tf_hi]), and auto integration's cell counts for one tolerance (tf_auto). */
  float *tf_table;
  int tf_n;
  double tf_lo, tf_hi;
  struct {
    int valid;
    double tolerance;
    uint64_t whole, cut;
  } tf_auto;
  double lo[3], hi[3];    /* the points' bounds */
  double diagonal;        /* their diagonal (gpu_extent): auto's tolerances are fractions of it */
  uint64_t kappa_clamped; /* cells with a kappa stored at the fp32 bound */
  int64_t *order;
  /* The sort's scratch, kept from frame to frame (phx_sort_desc.scratch): allocated per
   * frame, its first touch cost the kernel a page fault every 4 KB of it each frame. */
  void *sort_scratch;
  size_t sort_scratch_bytes;
  char emission_error[256]; /* why the emission model cannot draw these data, or "" */
  /* The last frame's fans, sort and counts, kept for a redraw whose camera, image size and
   * geometry settings are the same (phx_gl_scene_render): only the transfer function may
   * have changed since. kept_skip is the culling they were built with (tf_skip or empty). */
  struct {
    int valid;
    phx_view view;
    int width, height, tets, sorted;
    phx_gl_model model;
    phx_gl_thickness thickness;
    phx_sort_mode sort_asked, sort;
    phx_stats cases;
    phx_sort_stats sort_stats;
    int auto_thickness, keep_subpixel, no_centre_cells;
    int sums;    /* the centres' optical depths were to be summed (else drawn) */
    int summed;  /* some centres' optical depths were summed (phx_frame_sums) */
    float *stop; /* then the opaque depths they were cut at (or NULL: none) */
    double tolerance;
    int64_t nverts; /* in frame (phx_frame_rewind), until the next phx_frame_build */
    uint8_t *skip;
    uint64_t tag; /* phx_gl_frame.keep of its redraws: unique per kept build */
  } kept;
  uint64_t kept_builds;
};

#define SET_ERR(...) (err && errlen ? (void)snprintf(err, errlen, __VA_ARGS__) : (void)0)

int phx_gl_scene_create(phx_gl_scene **out, char *err, size_t errlen, phx_gl_getproc_fn getproc,
                        void *user) {
  if (!out) return PHX_E_INVALID;
  *out = NULL;
  phx_gl_scene *s = (phx_gl_scene *)calloc(1, sizeof *s);
  if (!s || phx_frame_create(&s->frame) != PHX_OK) {
    free(s);
    SET_ERR("out of memory");
    return PHX_E_NOMEM;
  }
  const int st = phx_gl_create(&s->gl, err, errlen, getproc, user);
  if (st != PHX_OK) {
    phx_frame_destroy(s->frame);
    free(s);
    return st;
  }
  *out = s;
  return PHX_OK;
}

static void free_data(phx_gl_scene *s) {
  free(s->tf_table);
  s->tf_table = NULL;
  s->tf_auto.valid = 0;
  free(s->blocks);
  free(s->empty);
  free(s->tf_skip);
  free(s->scalar_lo);
  free(s->scalar_hi);
  free(s->scalars);
  free(s->kappa);
  free(s->order);
  free(s->sort_scratch);
  s->sort_scratch = NULL;
  s->sort_scratch_bytes = 0;
  free(s->kept.skip);
  free(s->kept.stop);
  memset(&s->kept, 0, sizeof s->kept);
  s->blocks = NULL;
  s->empty = s->tf_skip = NULL;
  s->scalar_lo = s->scalar_hi = s->scalars = s->kappa = NULL;
  s->order = NULL;
  s->nblocks = s->ncells = 0;
  s->has_kappa = s->has_scalars = s->has_tf = s->convex = 0;
  s->kappa_clamped = 0;
  s->emission_error[0] = 0;
}

void phx_gl_scene_destroy(phx_gl_scene *s) {
  if (!s) return;
  free_data(s);
  phx_gl_destroy(s->gl);
  phx_frame_destroy(s->frame);
  free(s);
}

void phx_gl_scene_forget(phx_gl_scene *s) {
  if (!s) return;
  free_data(s);
  phx_gl_forget(s->gl);
  phx_frame_destroy(s->frame);
  free(s);
}

phx_gl *phx_gl_scene_gl(phx_gl_scene *s) { return s ? s->gl : NULL; }

static size_t block_cells(const phx_block *b) {
  return (size_t)((b->dims[0] - 1) * (b->dims[1] - 1) * (b->dims[2] - 1));
}

/* Cells per batch of the cell data's upload (1 MB). */
#define CELLS_BATCH ((size_t)1 << 15)

/*
 * What the GPU stage's fp32 arithmetic holds (phx_gl_scene.h). Its lengths (coordinates,
 * eye depths of a few extents, thicknesses down to fp32's 2^-24 of them) and their
 * reciprocals (1 / depth in perspective, the NDC scale 1 / half-height) must stay normal
 * fp32 numbers (2^-126 .. 2^128). Coordinates up to 2^110 leave 2^16 for a camera farther
 * out (and keep 1 / depth normal); an extent of at least 2^-100 keeps its thicknesses at
 * fp32's resolution (2^-24 of it) normal.
 */
#define GPU_LENGTH_MAX 0x1p110
#define GPU_EXTENT_MIN 0x1p-100
/* Optical depth and radiance. A ray crosses each cell at most once over at most its
 * bounds' diagonal, so if every cell's optical depth and radiance stay below
 * FLT_MAX / (2 ncells), no sum along a ray overflows fp32. kappa above that per diagonal is
 * stored as that (opaque: over any thickness fp32 resolves, 2^-24 of the diagonal, its
 * optical depth still exceeds 2^14 for up to 2^31 cells, and exp(-2^14) is 0 in fp32 and
 * double alike), its emission scaled alike to keep E / kappa, the radiance an opaque cell
 * shows; such a cell's optical depth, in the absorption image, is then that bound rather
 * than its exact value (which fp32 may not hold). A radiance |E| min(diagonal, 1 / kappa)
 * beyond the bound is refused, and so is a kappa beyond 2^127 (half of FLT_MAX) that the bound would keep
 * (tiny grids). */
#define GPU_KAPPA_MAX 0x1p127

/* Checks the points against GPU_LENGTH_MAX and gives the bounds' largest side and
 * diagonal. */
static int gpu_extent(double *extent, double *diagonal, double lo[3], double hi[3], char *err,
                      size_t errlen, const phx_raycast_block *rb, size_t nblocks) {
  for (int a = 0; a < 3; ++a) {
    lo[a] = INFINITY;
    hi[a] = -INFINITY;
  }
  for (size_t b = 0; b < nblocks; ++b) {
    const phx_block *k = &rb[b].block;
    const int64_t np = k->dims[0] * k->dims[1] * k->dims[2];
    for (int64_t p = 0; p < np; ++p)
      for (int a = 0; a < 3; ++a) {
        const double x = k->xyz[3 * p + a];
        if (fabs(x) > GPU_LENGTH_MAX) {
          SET_ERR("block %zu point (%lld, %lld, %lld): coordinate %d is %g, beyond the GPU's "
                  "fp32 range (|x| <= 2^110 = 1.3e33; the CPU reference takes up to 1e100)",
                  b, (long long)(p % k->dims[0]), (long long)((p / k->dims[0]) % k->dims[1]),
                  (long long)(p / (k->dims[0] * k->dims[1])), a, x);
          return PHX_E_INVALID;
        }
        lo[a] = fmin(lo[a], x);
        hi[a] = fmax(hi[a], x);
      }
  }
  const double side[3] = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
  *extent = fmax(side[0], fmax(side[1], side[2]));
  *diagonal = sqrt(side[0] * side[0] + side[1] * side[1] + side[2] * side[2]);
  /* A grid of zero extent draws nothing, rightly; one smaller than the limit would draw
   * thicknesses fp32 cannot represent. */
  if (*extent > 0 && *extent < GPU_EXTENT_MIN) {
    SET_ERR("the grid's extent %g is below what the GPU's fp32 arithmetic resolves "
            "(2^-100 = 7.9e-31; the CPU reference has no such limit)",
            *extent);
    return PHX_E_INVALID;
  }
  return PHX_OK;
}

int phx_gl_scene_set_blocks(phx_gl_scene *s, char *err, size_t errlen,
                            const phx_raycast_block *rb, size_t nblocks, int nbands) {
  if (!s || (!rb && nblocks)) return PHX_E_INVALID;
  free_data(s);
  int st = phx_raycast_check_blocks(err, errlen, rb, nblocks, nbands);
  if (st != PHX_OK) return st;
  double extent = 0, diagonal = 0;
  double lo[3], hi[3];
  st = gpu_extent(&extent, &diagonal, lo, hi, err, errlen, rb, nblocks);
  if (st != PHX_OK) return st;
  size_t ncells = 0;
  int kappa = nblocks > 0, scalars = nblocks > 0;
  for (size_t b = 0; b < nblocks; ++b) {
    ncells += block_cells(&rb[b].block);
    kappa &= rb[b].kappa != NULL;
    scalars &= rb[b].scalars != NULL;
  }
  const size_t n = ncells ? ncells : 1;
  const double per_cell = FLT_MAX / (2.0 * (double)n); /* the bound above */
  const double kappa_opaque = diagonal > 0 ? per_cell / diagonal : GPU_KAPPA_MAX;
  /* The cell data go up in batches (phx_gl_put_cells): the host holds one, not the
   * grid's 32 bytes a cell next to GL's copy. */
  float *cells = (float *)calloc(CELLS_BATCH * 8, sizeof(float));
  float *sc = scalars ? (float *)malloc(n * 8 * sizeof(float)) : NULL;
  s->blocks = (phx_block *)malloc((nblocks ? nblocks : 1) * sizeof *s->blocks);
  s->empty = (uint8_t *)malloc(n);
  s->tf_skip = (uint8_t *)calloc(n, 1);
  s->kept.skip = (uint8_t *)malloc(n);
  /* The extinctions again on the host (4 bytes a cell and band), for the centres whose
   * optical depths the CPU sums (phx_frame_desc.sum_kappa). */
  if (kappa) s->kappa = (float *)malloc(n * (size_t)nbands * sizeof(float));
  if (scalars) {
    s->scalar_lo = (float *)malloc(n * sizeof(float));
    s->scalar_hi = (float *)malloc(n * sizeof(float));
  }
  if (!cells || (scalars && (!sc || !s->scalar_lo || !s->scalar_hi)) || !s->blocks ||
      !s->empty || !s->tf_skip || !s->kept.skip || (kappa && !s->kappa)) {
    free(cells);
    free(sc);
    free_data(s);
    SET_ERR("out of memory for %zu cells", ncells);
    return PHX_E_NOMEM;
  }
  /* One pass over the cells: kappa[4], E[4]; the 8 point scalars (a cell scalar fills
   * all 8) and their range. The points wait for the first frame that needs them
   * (ensure_points). */
  st = phx_gl_alloc_cells(s->gl, err, errlen, ncells);
  if (st != PHX_OK) {
    free(cells);
    free(sc);
    free_data(s);
    return st;
  }
  size_t g = 0, m = 0; /* m: cells in the batch, the last m before g */
  for (size_t b = 0; b < nblocks; ++b) {
    const phx_raycast_block *r = &rb[b];
    s->blocks[b] = r->block;
    const int64_t *d = r->block.dims;
    for (int64_t k = 0; k < d[2] - 1; ++k)
      for (int64_t j = 0; j < d[1] - 1; ++j)
        for (int64_t i = 0; i < d[0] - 1; ++i, ++g) {
          const int64_t c = i + (d[0] - 1) * (j + (d[1] - 1) * k);
          int empty = 1;
          for (int q = 0; q < nbands && kappa; ++q) {
            /* To fp32 within the bounds above GPU_KAPPA_MAX (clamped, or refused). */
            double kap = r->kappa[c * nbands + q];
            double e = r->emission ? r->emission[c * nbands + q] : 0.0;
            if (kap > kappa_opaque) {
              e *= kappa_opaque / kap;
              kap = kappa_opaque;
              s->kappa_clamped += q == 0;
            }
            const double radiance = fabs(e) * (kap > 0 ? fmin(diagonal, 1 / kap) : diagonal);
            if (kap > GPU_KAPPA_MAX) {
              free(cells);
              free(sc);
              free_data(s);
              SET_ERR("block %zu cell (%lld, %lld, %lld): kappa[band %d] %g is beyond the GPU's "
                      "fp32 range on a grid of extent %g (kappa below 2^127; the CPU "
                      "reference has no such limit)",
                      b, (long long)i, (long long)j, (long long)k, q, r->kappa[c * nbands + q],
                      extent);
              return PHX_E_INVALID;
            }
            /* Only the emission model draws E: it refuses the frame (phx_gl_scene_render). */
            if (!(radiance <= per_cell) && !s->emission_error[0])
              snprintf(s->emission_error, sizeof s->emission_error,
                       "block %zu cell (%lld, %lld, %lld): emission[band %d] %g is beyond the "
                       "GPU's fp32 range (|E| min(diagonal, 1 / kappa) below %.2g; the CPU "
                       "reference has no such limit)",
                       b, (long long)i, (long long)j, (long long)k, q,
                       r->emission[c * nbands + q], per_cell);
            cells[8 * m + q] = (float)kap;
            cells[8 * m + 4 + q] = (float)e;
            s->kappa[g * (size_t)nbands + (size_t)q] = (float)kap;
            empty &= cells[8 * m + q] == 0 && cells[8 * m + 4 + q] == 0;
          }
          s->empty[g] = (uint8_t)(kappa && empty);
          if (++m == CELLS_BATCH) {
            st = phx_gl_put_cells(s->gl, err, errlen, cells, g + 1 - m, m);
            m = 0;
            memset(cells, 0, CELLS_BATCH * 8 * sizeof(float));
            if (st != PHX_OK) {
              free(cells);
              free(sc);
              free_data(s);
              return st;
            }
          }
          if (!scalars) continue;
          int64_t ids[8];
          phx_block_cell(NULL, ids, &r->block, i, j, k);
          float lo = INFINITY, hi = -INFINITY;
          for (int v = 0; v < 8; ++v) {
            const float sv = (float)(r->scalars_on_cells ? r->scalars[c]
                                                         : r->scalars[ids[v] - r->block.id_offset]);
            sc[8 * g + v] = sv;
            lo = fminf(lo, sv);
            hi = fmaxf(hi, sv);
          }
          s->scalar_lo[g] = lo;
          s->scalar_hi[g] = hi;
        }
  }
  st = m ? phx_gl_put_cells(s->gl, err, errlen, cells, ncells - m, m) : PHX_OK;
  /* The last grid's points are the wrong ones: freed now, built again when needed. */
  if (st == PHX_OK) st = phx_gl_alloc_points(s->gl, err, errlen, 0);
  s->points_all = 0;
  if (st == PHX_OK && scalars) st = phx_gl_set_scalars(s->gl, err, errlen, sc, ncells);
  free(cells);
  s->scalars = sc; /* kept: the fans take their vertices' scalars from it */
  if (st != PHX_OK) {
    free_data(s);
    return st;
  }
  s->nblocks = nblocks;
  s->ncells = ncells;
  memcpy(s->lo, lo, sizeof s->lo);
  s->diagonal = diagonal;
  memcpy(s->hi, hi, sizeof s->hi);
  s->nbands = nbands;
  s->has_kappa = kappa;
  s->has_scalars = scalars;
  /* Data, not view, decide whether MPVO alone is exact (sort AUTO). */
  s->convex = nblocks == 1 && phx_boundary_convex(&s->blocks[0]);
  return PHX_OK;
}

int phx_gl_scene_set_tf(phx_gl_scene *s, char *err, size_t errlen, const phx_tf *tf,
                        int table_size) {
  if (!s) return PHX_E_INVALID;
  s->has_tf = 0;
  if (!tf) return PHX_OK;
  int st = phx_tf_check(tf, err, errlen);
  if (st != PHX_OK) return st;
  if (!s->has_scalars) {
    SET_ERR("a transfer function needs scalars on every block");
    return PHX_E_INVALID;
  }
  const int n = table_size > 0 ? table_size : 4096;
  if (n < 2) return PHX_E_INVALID;
  float *table = (float *)malloc((size_t)n * 4 * sizeof(float));
  if (!table) {
    SET_ERR("out of memory for the transfer-function table");
    return PHX_E_NOMEM;
  }
  double r[2];
  phx_tf_range(r, tf);
  if (!(r[1] > r[0])) r[1] = r[0] + 1;
  phx_tf_table(table, n, tf, r[0], r[1]);
  st = phx_gl_set_tf(s->gl, err, errlen, table, n, r[0], r[1]);
  if (st != PHX_OK) {
    free(table);
    return st;
  }
  free(s->tf_table);
  s->tf_table = table;
  s->tf_n = n;
  s->tf_lo = r[0];
  s->tf_hi = r[1];
  s->tf_auto.valid = 0;
  /* Trilinear scalars stay within the corners' range: a cell whose range maps to zero
   * opacity is culled. */
  for (size_t c = 0; c < s->ncells; ++c)
    s->tf_skip[c] = phx_tf_max_opacity(tf, s->scalar_lo[c], s->scalar_hi[c]) == 0;
  s->has_tf = 1;
  /* The kept fans stay right for the new function when every cell it draws was drawn:
   * those culled now but drawn then have zero opacity over their whole scalar range, so
   * they add nothing. A cell culled then but visible now needs new fans. */
  if (s->kept.valid && s->kept.model == PHX_GL_TF)
    for (size_t c = 0; c < s->ncells; ++c)
      if (s->kept.skip[c] && !s->tf_skip[c]) {
        s->kept.valid = 0;
        break;
      }
  return PHX_OK;
}

/* Cells whose points go up per phx_gl_put_points: a 4 MB buffer, not the grid's 128 bytes
 * a cell on the host. */
#define POINTS_BATCH ((size_t)1 << 15)

/* Puts the points of the cells listed (ascending global ids, each once) on the GPU, in
 * that order, as the compact set (phx_gl_set_point_ids); or, cells NULL, of every cell at
 * its own id (kept until the data change: points_all). In batches of POINTS_BATCH cells,
 * so the host holds a batch, not the set. */
static int load_points(phx_gl_scene *s, char *err, size_t errlen, const int64_t *cells,
                       size_t listed) {
  if (!cells && s->points_all) return PHX_OK;
  s->points_all = 0;
  const size_t total = cells ? listed : s->ncells;
  int st = phx_gl_alloc_points(s->gl, err, errlen, total);
  if (st != PHX_OK) return st;
  float *pts = (float *)malloc(POINTS_BATCH * 32 * sizeof(float));
  uint32_t *ids = cells ? (uint32_t *)malloc((listed ? listed : 1) * sizeof *ids) : NULL;
  if (!pts || (cells && !ids)) {
    free(pts);
    free(ids);
    SET_ERR("out of memory for the cell points");
    return PHX_E_NOMEM;
  }
  size_t b = 0, n = 0, first = 0;
  int64_t base = 0; /* the global id of block b's first cell */
  for (size_t q = 0; q < total && st == PHX_OK; ++q) {
    const int64_t g = cells ? cells[q] : (int64_t)q;
    const int64_t *d = s->blocks[b].dims;
    int64_t in_block = (d[0] - 1) * (d[1] - 1) * (d[2] - 1);
    while (g >= base + in_block) {
      base += in_block;
      d = s->blocks[++b].dims;
      in_block = (d[0] - 1) * (d[1] - 1) * (d[2] - 1);
    }
    const int64_t c = g - base, ni = d[0] - 1, nj = d[1] - 1;
    double xyz[8][3];
    int64_t pid[8];
    phx_block_cell(xyz, pid, &s->blocks[b], c % ni, c / ni % nj, c / (ni * nj));
    phx_gl_cell_points(pts + 32 * n, (const double(*)[3])xyz, pid);
    if (ids) ids[q] = (uint32_t)g;
    if (++n == POINTS_BATCH || q + 1 == total) {
      st = phx_gl_put_points(s->gl, err, errlen, pts, first, n);
      first += n;
      n = 0;
    }
  }
  if (st == PHX_OK) st = phx_gl_set_point_ids(s->gl, err, errlen, ids, cells ? listed : 0);
  free(pts);
  free(ids);
  if (st == PHX_OK && !cells) s->points_all = 1;
  return st;
}

/* Whether a frame of d puts every cell's points on the GPU, at their own ids, kept until
 * the data change: asked for (desc.all_points), already there, or exact thickness on a grid
 * whose points take at most all_points_max_bytes (128 bytes a cell). Else each frame part
 * uploads only the cells it flagged, compact. */
static int wants_all_points(const phx_gl_scene *s, const phx_gl_scene_desc *d) {
  const size_t max = d->all_points_max_bytes ? d->all_points_max_bytes
                                             : PHX_GL_ALL_POINTS_MAX_BYTES;
  return d->all_points || s->points_all ||
         (d->thickness == PHX_GL_EXACT && s->ncells <= max / 128);
}

/* The points a frame part's flagged fragments read: every cell's (wants_all_points), built
 * on the first such frame and kept until the data change; else only the cells the part
 * flagged (phx_frame_flagged: exact thickness flags every cell it draws by its fans, not
 * those drawn by their centres), compact. A frame of fans alone (hex, tets, no ties or
 * covers) needs none, and then neither the host nor GL holds them. */
static int ensure_points(phx_gl_scene *s, char *err, size_t errlen,
                         const phx_gl_scene_desc *d) {
  if (wants_all_points(s, d)) return load_points(s, err, errlen, NULL, 0);
  const int64_t *cells = NULL;
  const int64_t n = phx_frame_flagged(s->frame, &cells);
  if (n < 0) {
    SET_ERR("out of memory for the flagged cells");
    return (int)n;
  }
  return load_points(s, err, errlen, cells, (size_t)n);
}

/* Cells per pass of an order-independent frame: about 130 MB of fans at 12 triangles a
 * cell, few enough passes (each a GL frame part) not to matter against the cells' cost. */
#define PASS_CELLS ((int64_t)1 << 17)

static const phx_gpu_vertex *frame_next(void *user, size_t max, size_t *n) {
  return phx_frame_next((phx_frame *)user, max, n);
}

/* The table's (r, g, b, kappa) at scalar x, interpolated between texel centres and
 * clamped at the ends, as the shader's tf() reads it. */
static void tf_at(float out[4], const phx_gl_scene *s, double x) {
  double u = (x - s->tf_lo) / (s->tf_hi - s->tf_lo) * (s->tf_n - 1);
  u = u > 0 ? (u < s->tf_n - 1 ? u : s->tf_n - 1) : 0;
  int k = (int)u;
  k = k < s->tf_n - 1 ? k : s->tf_n - 2;
  const double w = u - k;
  for (int c = 0; c < 4; ++c)
    out[c] = (float)((1 - w) * s->tf_table[4 * k + c] + w * s->tf_table[4 * (k + 1) + c]);
}

/* Auto integration's counts (fan.frag.glsl, u_tf_integration 3) over the cells the
 * transfer function does not cull, each cell's scalar range taken whole: `cut` are those
 * whose kappa or C deviate from their chords at the range's middle by more than the
 * allowed error per unit length (for C, scaled by the largest kappa, the most
 * min(1, kappa l) / l can be), so that the shader's rule would cut some segment over that
 * range; `whole` the others. A segment's own scalars span part of its cell's range, so
 * this counts the cells the rule may cut, not fragments. Cached per transfer function and
 * tolerance. */
static void tf_auto_counts(phx_gl_scene *s, double tolerance) {
  if (s->tf_auto.valid && s->tf_auto.tolerance == tolerance) return;
  uint64_t whole = 0, cut = 0;
  for (size_t c = 0; c < s->ncells; ++c) {
    if (s->tf_skip[c]) continue;
    float lo[4], hi[4], mid[4];
    tf_at(lo, s, s->scalar_lo[c]);
    tf_at(hi, s, s->scalar_hi[c]);
    tf_at(mid, s, 0.5 * (s->scalar_lo[c] + s->scalar_hi[c]));
    double dc = 0, kmax = fmax(fmax(lo[3], hi[3]), mid[3]);
    for (int k = 0; k < 3; ++k) dc = fmax(dc, fabs(mid[k] - 0.5 * (lo[k] + hi[k])));
    const double dk = fabs(mid[3] - 0.5 * (lo[3] + hi[3]));
    if (dk > tolerance || dc * kmax > tolerance) ++cut;
    else ++whole;
  }
  s->tf_auto.valid = 1;
  s->tf_auto.tolerance = tolerance;
  s->tf_auto.whole = whole;
  s->tf_auto.cut = cut;
}

/* Auto integration's tolerance, a fraction of D per ray, as the error allowed per unit
 * length: the segments of a ray share it as their lengths (as the reference's
 * --tf-tolerance). */
static double per_length(const phx_gl_scene *s, double tolerance) {
  return tolerance / (s->diagonal > 0 ? s->diagonal : 1.0);
}

/* Fills gf for drawing desc's frame of s from view. */
static void frame_gl(phx_gl_frame *gf, const phx_gl_scene *s, const phx_gl_scene_desc *d,
                     const phx_view *view) {
  memset(gf, 0, sizeof *gf);
  gf->width = d->width;
  gf->height = d->height;
  gf->model = d->model;
  gf->view = view;
  gf->thickness = d->thickness;
  gf->scene_depth = d->scene_depth;
  gf->tf_integration = d->tf_integration;
  gf->tf_samples = d->tf_samples;
  gf->tf_tolerance = per_length(s, d->tolerance);
  gf->region = d->region;
  memcpy(gf->background, d->background, sizeof gf->background);
}

/* Whether any fragment of the frame takes the exact segment: exact thickness, or cells
 * flagged for it (covers, ties, auto's measured triangles). */
static int exact_segments(const phx_gl_scene_desc *d, const phx_stats *c) {
  return d->thickness == PHX_GL_EXACT || c->tie_cells || c->tie_covers || c->eye_plane_covers ||
         c->auto_exact_triangles;
}

/* Whether two views are the same camera, field by field (phx_view has padding). */
static int same_view(const phx_view *a, const phx_view *b) {
  for (int k = 0; k < 3; ++k)
    if (a->eye[k] != b->eye[k] || a->right[k] != b->right[k] || a->up[k] != b->up[k] ||
        a->forward[k] != b->forward[k])
      return 0;
  return a->parallel == b->parallel && a->parallel_scale == b->parallel_scale &&
         a->tan_half_angle == b->tan_half_angle;
}

/* The sums take an image of floats per classification thread: beyond SUMS_MAX_BYTES in
 * all (a 4096 x 4096 image of one band on 4 threads), the centres are drawn as triangles,
 * as without sums. */
#define SUMS_MAX_BYTES ((size_t)256 << 20)
static int sums_fit(size_t pixels, int bands, int threads) {
  const size_t t = threads > 0 ? (size_t)threads : 1;
  return pixels <= SUMS_MAX_BYTES / (sizeof(float) * (size_t)bands * t);
}

/* Whether the opaque depths a (kept) and b (asked) are the same, NULL meaning none. */
static int same_stop(const float *a, const float *b, size_t pixels) {
  return a && b ? !memcmp(a, b, pixels * sizeof(float)) : !a && !b;
}

/* Adds the optical depths the frame's build summed on the CPU (phx_frame_sums), if any, to
 * the frame drawn: the kept one's again on a redraw. */
static int add_sums(phx_gl_scene *s, phx_gl_scene_report *rep, char *err, size_t errlen) {
  uint64_t n = 0;
  const float *sums = phx_frame_sums(s->frame, &n);
  return sums && n ? phx_gl_add_image(s->gl, &rep->gl, err, errlen, sums, s->nbands) : PHX_OK;
}

int phx_gl_scene_render(phx_gl_scene *s, phx_gl_scene_report *rep, char *err, size_t errlen,
                        const phx_view *view, const phx_gl_scene_desc *d) {
  phx_gl_scene_report local;
  if (!rep) rep = &local;
  memset(rep, 0, sizeof *rep);
  if (!s || !view || !d || d->width < 1 || d->height < 1 ||
      (unsigned)d->sort > PHX_SORT_EXACT) {
    SET_ERR("phx_gl_scene_render: bad arguments");
    return PHX_E_INVALID;
  }
  if (!s->blocks) {
    SET_ERR("no data: set the blocks first");
    return PHX_E_INVALID;
  }
  const int tfm = d->model == PHX_GL_TF;
  if (tfm && !s->has_tf) {
    SET_ERR("the transfer-function model needs scalars and a transfer function");
    return PHX_E_INVALID;
  }
  if (!tfm && !s->has_kappa) {
    SET_ERR("the %s model needs an extinction (kappa) array on every block",
            d->model == PHX_GL_EMISSION ? "emission + absorption" : "absorption");
    return PHX_E_INVALID;
  }
  if (d->model == PHX_GL_EMISSION && s->emission_error[0]) {
    SET_ERR("%s", s->emission_error);
    return PHX_E_INVALID;
  }
  rep->cells = s->ncells;
  rep->kappa_clamped = s->kappa_clamped;
  if (tfm && d->tf_integration == PHX_GL_TF_AUTO) {
    if (!(d->tolerance > 0)) {
      SET_ERR("auto transfer-function integration needs a tolerance > 0");
      return PHX_E_INVALID;
    }
    tf_auto_counts(s, per_length(s, d->tolerance));
    rep->tf_whole_cells = s->tf_auto.whole;
    rep->tf_cut_cells = s->tf_auto.cut;
  }
  /* The grid's projected size: its bounding box's corners, if all are in front. */
  {
    double corner[8][3], pr[8][3];
    for (int c = 0; c < 8; ++c)
      for (int a = 0; a < 3; ++a) corner[c][a] = (c >> a) & 1 ? s->hi[a] : s->lo[a];
    rep->extent_pixels = INFINITY;
    if (phx_view_project(&pr[0][0], view, &corner[0][0], 8, 3) == 0) {
      double xl = pr[0][0], xh = pr[0][0], yl = pr[0][1], yh = pr[0][1];
      for (int c = 1; c < 8; ++c) {
        xl = fmin(xl, pr[c][0]);
        xh = fmax(xh, pr[c][0]);
        yl = fmin(yl, pr[c][1]);
        yh = fmax(yh, pr[c][1]);
      }
      const double half = view->parallel ? view->parallel_scale : view->tan_half_angle;
      rep->extent_pixels = fmax(xh - xl, yh - yl) * d->height / (2 * half);
    }
    /* An exact segment's ray is formed in fp32 from the cell's offset from the eye, at
     * most the distance D to the grid's farthest corner, held to 2^-24 D: a pixel is
     * 2 D tan(angle / 2) / height wide there in perspective (the ratio does not depend on
     * D), 2 scale / height in parallel views. */
    double far = 0;
    for (int c = 0; c < 8; ++c) {
      double dd = 0;
      for (int a = 0; a < 3; ++a) dd += (corner[c][a] - view->eye[a]) * (corner[c][a] - view->eye[a]);
      far = fmax(far, sqrt(dd));
    }
    rep->ray_pixels = ldexp(1.0, -24) * d->height / 2 *
                      (view->parallel ? far / view->parallel_scale : 1 / view->tan_half_angle);
  }
  /* The same camera, image and geometry settings as the kept frame: its order and fans
   * hold (only the transfer function's table or culling may differ, set_tf checked
   * them). Any change of the camera, however small, sorts and classifies again. */
  const uint8_t *skip = tfm ? s->tf_skip : s->empty;
  /* Absorption needs no order: the optical depths of the cells drawn by their centres are
   * summed on the CPU (cut at the opaque depths) and added as one image; not in a region,
   * which the GPU clips each fragment to. */
  const size_t pixels = (size_t)d->width * (size_t)d->height;
  const int sums = d->model == PHX_GL_ABSORPTION && s->kappa && !d->region &&
                   !d->no_centre_sums && !d->no_centre_cells && !d->tets &&
                   sums_fit(pixels, s->nbands, d->threads);
  if (s->kept.valid && !d->rebuild && s->kept.model == d->model && s->kept.width == d->width &&
      s->kept.height == d->height && s->kept.tets == (d->tets != 0) &&
      s->kept.thickness == d->thickness && s->kept.sort_asked == d->sort &&
      s->kept.auto_thickness == (d->auto_thickness && d->thickness == PHX_GL_FANS) &&
      s->kept.tolerance == d->tolerance && s->kept.keep_subpixel == (d->keep_subpixel != 0) &&
      s->kept.no_centre_cells == (d->no_centre_cells != 0) &&
      s->kept.sums == sums &&
      (!s->kept.summed || same_stop(s->kept.stop, d->scene_depth, pixels)) &&
      same_view(&s->kept.view, view)) {
    rep->reused = 1;
    rep->cases = s->kept.cases;
    rep->sorted = s->kept.sorted;
    rep->sort = s->kept.sort;
    rep->sort_stats = s->kept.sort_stats;
    rep->sort_stats.seconds = 0;
    rep->passes = 1;
    rep->exact_segments = exact_segments(d, &rep->cases);
    /* The kept build loaded the points its flagged cells read (every cell's, or its
     * compact set) and nothing has replaced them since: only a request for every cell's
     * may need more (a no-op once they are there). */
    if (rep->exact_segments && wants_all_points(s, d)) {
      const int st = load_points(s, err, errlen, NULL, 0);
      if (st != PHX_OK) return st;
    }
    rep->points_cells = phx_gl_points_cells(s->gl);
    phx_gl_frame gf;
    frame_gl(&gf, s, d, view);
    /* The segments this build's last redraw kept, composited again; or a redraw that
     * keeps them. */
    gf.keep = d->no_keep ? 0 : s->kept.tag;
    gf.keep_max_bytes = d->keep_max_bytes;
    if (gf.keep) {
      const int r = phx_gl_resolve(s->gl, &rep->gl, err, errlen, &gf);
      if (r < 0) return r;
      if (r == 1) {
        rep->resolved = 1;
        return add_sums(s, rep, err, errlen);
      }
    }
    phx_frame_rewind(s->frame);
    const int st = phx_gl_render_stream(s->gl, &rep->gl, err, errlen, &gf, frame_next, s->frame,
                                        (size_t)s->kept.nverts);
    return st != PHX_OK ? st : add_sums(s, rep, err, errlen);
  }
  s->kept.valid = 0;
  /* Emission and transfer functions composite back to front. */
  const int64_t *order = NULL;
  if (d->model != PHX_GL_ABSORPTION) {
    phx_sort_desc sd;
    memset(&sd, 0, sizeof sd);
    sd.threads = d->threads;
    /* The A-buffer at the image's own pixel centres, shrunk (keeping the aspect) to the
     * sort's limit of 2^24 pixels. */
    double shrink = 1;
    while ((double)d->width / shrink * ((double)d->height / shrink) > (double)(1 << 24) ||
           d->width / shrink > 8192 || d->height / shrink > 8192)
      shrink *= 2;
    sd.abuffer_width = (int)(d->width / shrink) > 0 ? (int)(d->width / shrink) : 1;
    sd.abuffer_height = (int)(d->height / shrink) > 0 ? (int)(d->height / shrink) : 1;
    sd.mode = d->sort != PHX_SORT_AUTO ? d->sort : s->convex ? PHX_SORT_MPVO : PHX_SORT_EXACT;
    /* The order (8 bytes a cell) exists once a frame needs one: absorption never does. */
    if (!s->order) s->order = (int64_t *)malloc((s->ncells ? s->ncells : 1) * sizeof *s->order);
    if (!s->order) {
      SET_ERR("out of memory for the visibility order of %zu cells", s->ncells);
      return PHX_E_NOMEM;
    }
    const size_t need = phx_sort_blocks_scratch_bytes(s->blocks, s->nblocks, &sd);
    if (need > s->sort_scratch_bytes) {
      free(s->sort_scratch);
      s->sort_scratch = malloc(need);
      s->sort_scratch_bytes = s->sort_scratch ? need : 0;
    }
    sd.scratch = s->sort_scratch; /* without it (out of memory) the sort allocates its own */
    sd.scratch_bytes = s->sort_scratch_bytes;
    const int st = phx_sort_blocks(s->order, s->ncells, NULL, 0, &rep->sort_stats, s->blocks,
                                   s->nblocks, view, &sd);
    if (st < 0) {
      SET_ERR("the visibility sort failed: %s", phx_status_string(st));
      return st;
    }
    rep->sorted = 1;
    rep->sort = sd.mode;
    rep->sort_seconds = rep->sort_stats.seconds;
    order = s->order;
  }
  phx_frame_desc fd;
  memset(&fd, 0, sizeof fd);
  fd.threads = d->threads;
  fd.tets = d->tets;
  fd.order = order;
  fd.norder = order ? s->ncells : 0;
  fd.skip = skip;
  /* Cells across a perspective eye's plane: window covers, whose fragments measure their
   * own ray from the eye on (every thickness mode), rather than dropped. */
  fd.eye_plane = 1;
  /* Auto: the tolerance is relative to the grid's scale, its bounds' diagonal. */
  fd.auto_thickness = d->auto_thickness && d->thickness == PHX_GL_FANS;
  fd.tolerance = d->tolerance * s->diagonal;
  /* A transfer function: with fans thickness the fans carry their vertices' scalars. */
  fd.point_scalars = tfm ? s->scalars : NULL;
  /* Exact thickness: the fans' fragments take the scalars at their segment's ends from
   * the cell's exact segment; the centre triangles carry theirs, computed on the CPU on
   * the same triangle faces, in double, and read neither the points nor the scalars. */
  fd.centre_scalars_only = d->thickness == PHX_GL_EXACT;
  /* Auto: cells beyond the tolerance as their tets where the optics are constant in the
   * cell (the cell data of absorption and emission); a transfer function's point scalars
   * keep the exact segment there, whose scalar model (linear along the ray between its
   * ends) is the fans', where the tets' is linear in each tet. */
  fd.auto_tets = fd.auto_thickness && !tfm;
  /* The visible rectangle in projected coordinates (vtkCamera's framing). */
  const double half = view->parallel ? view->parallel_scale : view->tan_half_angle;
  const double aspect = (double)d->width / d->height;
  fd.window[0] = -half * aspect;
  fd.window[1] = half * aspect;
  fd.window[2] = -half;
  fd.window[3] = half;
  /* Square pixels: the window's height over the image's (u_ndc in compositor.c). */
  fd.pixel = d->keep_subpixel ? 0 : 2 * half / d->height;
  /* Triangles clipped to the image and snapped to the rasteriser's grid, their values
   * on their own planes (phx_frame_desc.width). */
  fd.width = d->width;
  fd.height = d->height;
  fd.subpixel_bits = phx_gl_subpixel_bits(s->gl);
  fd.no_centre_cells = d->no_centre_cells;
  fd.flag_drawn = d->thickness != PHX_GL_EXACT || wants_all_points(s, d) ? 0
                  : d->model == PHX_GL_TF                                 ? 2
                                                                          : 1;
  fd.sum_kappa = sums ? s->kappa : NULL;
  fd.sum_stop = d->scene_depth;
  fd.sum_bands = s->nbands;
  phx_gl_frame gf;
  frame_gl(&gf, s, d, view);
  /* keep_on_build: an ordered frame (one pass, kept below under the next tag) keeps its
   * segments as it is drawn, so that the first edit with the camera still composites
   * them rather than drawing. */
  if (order && d->keep_on_build && !d->no_keep) {
    gf.keep = s->kept_builds + 1;
    gf.keep_max_bytes = d->keep_max_bytes;
  }
  /* Not gathered: streamed to GL in chunks from the classification's own buffers. An
   * ordered frame is classified whole (its order spans the grid). An order-independent
   * one is classified and drawn in passes of about PASS_CELLS cells (runs of k-slabs,
   * built as blocks of their own), so the classification's buffers hold a pass, not the
   * frame: memory that does not grow with the grid. */
  size_t nparts = order ? s->nblocks : 0;
  phx_block part;
  const phx_block *parts = s->blocks;
  int64_t base = 0;
  size_t b = 0;
  int64_t k0 = 0;
  const int threads = d->threads > 0 ? d->threads : 1;
  int64_t last_nv = 0;
  for (int pass = 0;; ++pass) {
    if (!order) {
      /* The next run of k-slabs: about PASS_CELLS cells, a multiple of the threads'
       * count of slabs so each thread gets as many. */
      while (b < s->nblocks && k0 >= s->blocks[b].dims[2] - 1) {
        base += (s->blocks[b].dims[0] - 1) * (s->blocks[b].dims[1] - 1) *
                (s->blocks[b].dims[2] - 1);
        ++b;
        k0 = 0;
      }
      if (b == s->nblocks && pass > 0) break;
      if (b < s->nblocks) {
        const phx_block *B = &s->blocks[b];
        const int64_t slab = (B->dims[0] - 1) * (B->dims[1] - 1), plane = B->dims[0] * B->dims[1];
        int64_t n = (PASS_CELLS + slab - 1) / slab;
        n = (n + threads - 1) / threads * threads;
        if (n > B->dims[2] - 1 - k0) n = B->dims[2] - 1 - k0;
        part = *B;
        part.xyz = B->xyz + 3 * plane * k0;
        part.dims[2] = n + 1;
        part.id_offset = B->id_offset + plane * k0;
        fd.first_cell = base + slab * k0;
        k0 += n;
        parts = &part;
        nparts = 1;
      } else {
        nparts = 0; /* no blocks: one empty pass clears the target */
      }
    }
    phx_stats cases;
    const double t0 = phx_seconds();
    fd.sum_accumulate = sums && pass > 0;
    const int64_t nv = phx_frame_build(NULL, &cases, s->frame, parts, nparts, view, &fd);
    rep->classify_seconds += phx_seconds() - t0;
    if (nv < 0) {
      SET_ERR("building the frame failed: %s", phx_status_string((int)nv));
      return (int)nv;
    }
    phx_stats_add(&rep->cases, &cases);
    ++rep->passes;
    /* This pass's triangles that take the exact segment read the points. */
    if (exact_segments(d, &cases)) {
      const int st = ensure_points(s, err, errlen, d);
      if (st != PHX_OK) return st;
    }
    phx_gl_stats gs;
    gf.accumulate = pass > 0;
    const int st = phx_gl_render_stream(s->gl, &gs, err, errlen, &gf, frame_next, s->frame,
                                        (size_t)nv);
    if (st != PHX_OK) return st;
    rep->gl.vertices += gs.vertices;
    rep->gl.triangles += gs.triangles;
    rep->gl.draws += gs.draws;
    rep->gl.fragments += gs.fragments;
    rep->gl.upload_seconds += gs.upload_seconds;
    rep->gl.draw_seconds += gs.draw_seconds;
    rep->gl.gpu_seconds += gs.gpu_seconds;
    rep->gl.keep = gs.keep;
    rep->gl.kept_segments = gs.kept_segments;
    rep->gl.longest_list = gs.longest_list;
    last_nv = nv;
    if (order) break;
  }
  if (sums) {
    const int st = add_sums(s, rep, err, errlen);
    if (st != PHX_OK) return st;
  }
  rep->exact_segments = exact_segments(d, &rep->cases);
  rep->points_cells = phx_gl_points_cells(s->gl);
  if (rep->passes == 1) {
    /* A frame drawn in one pass is still whole in the frame's buffers: kept for a redraw
     * with a new transfer function. */
    s->kept.tag = ++s->kept_builds; /* the scene's own compositor: unique there */
    s->kept.view = *view;
    s->kept.width = d->width;
    s->kept.height = d->height;
    s->kept.tets = d->tets != 0;
    s->kept.thickness = d->thickness;
    s->kept.auto_thickness = fd.auto_thickness;
    s->kept.tolerance = d->tolerance;
    s->kept.keep_subpixel = d->keep_subpixel != 0;
    s->kept.no_centre_cells = d->no_centre_cells != 0;
    s->kept.sums = sums;
    s->kept.summed = sums && rep->cases.summed_centres > 0;
    /* The sums were cut at these depths: a redraw at others (or in a region) builds
     * again; a frame that summed nothing redraws as any other. */
    free(s->kept.stop);
    s->kept.stop = NULL;
    if (s->kept.summed && d->scene_depth) {
      s->kept.stop = (float *)malloc(pixels * sizeof(float));
      if (!s->kept.stop) {
        s->kept.valid = 0;
        return PHX_OK;
      }
      memcpy(s->kept.stop, d->scene_depth, pixels * sizeof(float));
    }
    s->kept.model = d->model;
    s->kept.sort_asked = d->sort;
    s->kept.sorted = rep->sorted;
    s->kept.sort = rep->sort;
    s->kept.sort_stats = rep->sort_stats;
    s->kept.cases = rep->cases;
    s->kept.nverts = last_nv;
    memcpy(s->kept.skip, skip, s->ncells);
    s->kept.valid = 1;
  }
  return PHX_OK;
}

int phx_gl_scene_warning(char *buf, size_t len, const phx_gl_scene_report *r,
                         phx_gl_model model) {
  if (!buf || !len) return 0;
  buf[0] = 0;
  if (!r) return 0;
  size_t n = 0;
  /* A grid smaller than a pixel needs no warning: its cells cover a pixel centre or two,
   * and such cells are drawn by the centres they hold, decided exactly on the CPU
   * (phx_frame_desc.width), not by their snapped triangles. A narrow view does, for exact
   * segments: their rays are placed to ray_pixels, and a cell's silhouette then moves by
   * as much (at 1e-3 degrees over 96 pixels, a third of a pixel: 6e-3 of the image's
   * optical depth at a silhouette corner). */
  if (r->exact_segments && r->ray_pixels > 1.0 / 256)
    n += (size_t)snprintf(buf + n, len - n,
                          "the view is so narrow that exact thickness places its fp32 rays "
                          "only to %.2g pixels, which moves cells' silhouettes by as much "
                          "(the fans' thickness is formed in double and has no such limit)",
                          r->ray_pixels);
  if (r->cases.sliver_fan_cells && n < len)
    n += (size_t)snprintf(buf + n, len - n,
                          "%s%llu cells with a face seen nearly edge-on are too large on "
                          "screen (over %d pixel centres) to be drawn by their centres: "
                          "near those faces their snapped triangles (fans or tets) may be "
                          "off by up to the cell's thickness at single pixels",
                          n ? "; " : "", (unsigned long long)r->cases.sliver_fan_cells,
                          PHX_SLIVER_CELL_CENTRES);
  if (r->kappa_clamped && model == PHX_GL_ABSORPTION && n < len)
    snprintf(buf + n, len - n,
             "%s%llu cells' extinction exceeds what fp32 sums hold and is stored at the bound "
             "(opaque): their optical depth is that bound, not the exact value",
             n ? "; " : "", (unsigned long long)r->kappa_clamped);
  return buf[0] != 0;
}
