/*
 * frame.c - a frame's triangles for the GPU stage (phx.h, "GPU frames").
 *
 * The batch classifies the blocks on worker threads and hands each drawn cell to a sink;
 * the sink packs the cell's triangles into its thread's buffer. Without an order the
 * thread buffers are concatenated; with one, each cell's range is recorded and the cells
 * are gathered in that order: into one array, or chunk by chunk into a bounded staging
 * buffer (phx_frame_next), so that a renderer streaming the frame holds one full copy of
 * it (the thread buffers) rather than three.
 */
#include "phx_internal.h"

#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#define MAX_THREADS 256
/* A triangle clipped to a rectangle has up to 7 corners: 5 triangles. */
#define MAX_PLACED_TRIANGLES 5
/* Cells whose image box holds at most this many pixel centres: pixel_triangles (2 x 2),
 * and before classification centre_cell (3 x 3). At 4 (2 x 2) for both, on
 * gen:shell?twist=30 with 2.46e6 cells at 512x512, the boundary between cells drawn by
 * their centres (coverage decided exactly) and cells drawn by their own snapped triangles
 * ran through a stack of faces seen nearly edge-on, and a pixel there lost 0.30 of its
 * 0.56 optical depth; with centre_cell at 9 the worst pixel is 4.9e-3, and the frame 1.6x
 * faster (fewer, smaller triangles). pixel_triangles stays at 4: it draws what centre_cell
 * leaves (folds, tets), and all of --no-centre-cells, as before. */
#define PIXEL_CELL_CENTRES 4
/* How far past its corners' range a fan's value at a snapped corner may go (place_triangle),
 * as a fraction of that range. */
#define EXTRAPOLATION_MARGIN (1.0 / 16)
/* A face whose projection is narrower than this many pixels across its longest side is a
 * sliver (sliver_cell), and a cell with one is drawn by its centres while its box holds
 * at most SLIVER_CELL_CENTRES. */
#define SLIVER_HEIGHT (1.0 / 32)
#define SLIVER_CELL_CENTRES PHX_SLIVER_CELL_CENTRES
#define CENTRE_CELL_CENTRES 9
/* centre_cell's per-thread scratch: per box centre its 4 values and a held flag (more
 * than the sums' pixel and length). */
#define PENDING_BYTES ((size_t)SLIVER_CELL_CENTRES * (4 * sizeof(double) + 1))

/* One thread's vertices. Padded to 128 bytes (two cache lines: a line and its
 * prefetch pair), so that threads appending to their own buffers never write a line
 * another thread reads: when two shared a line, perf put 30% of the sink's samples on
 * this struct's first loads (1e7 cells, 2 threads). */
typedef struct vbuf {
  phx_gpu_vertex *v;
  size_t n, cap;
  int64_t *flagged; /* the cells this thread drew with PHX_GPU_EXACT_BIT, as drawn */
  size_t nflagged, flagged_cap;
  float *sum;      /* phx_frame_desc.sum_kappa: this thread's sums */
  uint64_t summed; /* the centres it added there in this build */
  /* centre_cell's pending centres (PENDING_BYTES): the sums (SLIVER_CELL_CENTRES pixels,
   * then as many lengths), or each box centre's values and whether it is held. */
  void *pending;
  uint32_t slivers, sliver_fans; /* phx_stats.sliver_cells and sliver_fan_cells */
  int nomem;
  char pad[128 - 4 * sizeof(size_t) - sizeof(phx_gpu_vertex *) - sizeof(int64_t *) -
           sizeof(float *) - sizeof(uint64_t) - sizeof(void *) - 2 * sizeof(uint32_t) -
           sizeof(int)];
} vbuf;
typedef char vbuf_is_128_bytes[sizeof(vbuf) == 128 ? 1 : -1];

struct phx_frame {
  vbuf thread[MAX_THREADS];
  int64_t *flagged; /* phx_frame_flagged's merge of the threads' lists */
  size_t flagged_cap;
  int built_threads; /* the threads of the last build, whose lists those are */
  phx_gpu_vertex *out;
  size_t out_cap;
  /* With an order: where each cell's vertices are (thread, first, count). */
  uint8_t *cell_thread;
  uint64_t *cell_first;
  uint16_t *cell_count;
  size_t cells_cap;
  /* Streaming (phx_frame_next): what the last build drew, and the read position: the
   * thread (or order index) and the vertex within it. */
  int threads, ranges;
  const int64_t *order;
  size_t norder, at, within;
  phx_gpu_vertex *stage; /* ordered frames gather a chunk here */
  size_t stage_cap;
  /* Sums (phx_frame_desc.sum_kappa): the threads' images hold sum_size floats each, the
   * first sum_threads of them allocated; merged: thread 0's holds them all. */
  size_t sum_size;
  int sum_threads, sum_on, sum_merged;
  uint64_t sum_centres; /* summed since the last build that started from 0 */
};

/* Where a frame's triangles land in the image (phx_frame_desc.width, height): pixel
 * coordinates X = x sx + ox, Y = y sy + oy; the clip rectangle [-1, w + 1] x [-1, h + 1];
 * grid sub-pixel steps a pixel. on = 0: triangles as classified. */
typedef struct raster {
  int on;
  double sx, ox, sy, oy, w, h, grid;
  double isx, isy, igrid; /* 1 / sx, 1 / sy, 1 / grid: the per-vertex path multiplies */
} raster;

/* A triangle corner: its values, linear in the image, as the vertex shader interpolates
 * them: the front and thickness as stored (phx_gpu_vertex), and the scalars times the
 * 1 / depth of their end in perspective (the shader's s / depth). */
typedef struct corner {
  double x, y, a[4];
  float sf, sb; /* the scalars as given */
} corner;

typedef struct sink_ctx {
  phx_frame *f;
  int64_t base;    /* global index of the block's first cell */
  int perspective; /* store 1 / depth */
  int ranges;      /* record each cell's range */
  const float *point_scalars; /* 8 per global cell, or NULL */
  raster r;
  const float *sum_kappa; /* phx_frame_desc.sum_kappa, sum_bands a cell */
  const float *sum_stop;  /* phx_frame_desc.sum_stop, or NULL */
  int sum_bands;
  int flag_drawn; /* phx_frame_desc.flag_drawn */
  int slivers_only; /* every cell as tets: centre_cell takes only the sliver cells */
  int centre_scalars_only; /* phx_frame_desc.centre_scalars_only */
} sink_ctx;

static int reserve(void **p, size_t *cap, size_t need, size_t elem) {
  return phx_grow(p, cap, need, elem, 4096);
}

/* One GPU vertex at pixel (X, Y) with values a (corner.a). */
static void put_vertex(phx_gpu_vertex *o, const raster *r, double X, double Y, const double a[4],
                       int perspective, uint32_t id) {
  o->x = (float)((X - r->ox) * r->isx);
  o->y = (float)((Y - r->oy) * r->isy);
  o->front = (float)a[0];
  o->thick = (float)a[1];
  o->cell = id;
  o->sfront = (float)(perspective ? a[2] / a[0] : a[2]);
  o->sback = (float)(perspective ? a[3] / (a[0] - a[1]) : a[3]);
}

/* The plane of each value over triangle c in pixels (p, its corners there): value u at
 * (X, Y) is a0[u] + gx[u] (X - p[0][0]) + gy[u] (Y - p[0][1]). Returns 0 for a triangle
 * without area (or not finite). */
static int value_planes(double a0[4], double gx[4], double gy[4], const double p[3][2],
                        const corner c[3]) {
  const double area =
      (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
  if (!(area != 0.0) || !isfinite(area)) return 0;
  for (int v = 0; v < 4; ++v) {
    const double d1 = c[1].a[v] - c[0].a[v], d2 = c[2].a[v] - c[0].a[v];
    a0[v] = c[0].a[v];
    gx[v] = (d1 * (p[2][1] - p[0][1]) - d2 * (p[1][1] - p[0][1])) / area;
    gy[v] = (d2 * (p[1][0] - p[0][0]) - d1 * (p[2][0] - p[0][0])) / area;
  }
  return 1;
}

/* Clips polygon in (n corners, positions only) to the side of the line p[axis] = bound
 * where sign (p[axis] - bound) >= 0; returns the corners left. A crossing is computed
 * from the edge's lexicographically lower end, so the two triangles sharing the edge get
 * the same point and stay watertight. */
static int clip_side(double (*out)[2], double (*in)[2], int n, int axis, double bound,
                     double sign) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const double *a = in[i], *b = in[i + 1 < n ? i + 1 : 0];
    const double da = sign * (a[axis] - bound), db = sign * (b[axis] - bound);
    if (da >= 0) {
      out[m][0] = a[0];
      out[m][1] = a[1];
      ++m;
    }
    if ((da >= 0) != (db >= 0)) {
      const int swap = a[0] > b[0] || (a[0] == b[0] && a[1] > b[1]);
      const double *u = swap ? b : a, *v = swap ? a : b;
      const double du = swap ? db : da, dv = swap ? da : db;
      out[m][axis] = bound;
      out[m][1 - axis] = u[1 - axis] + du / (du - dv) * (v[1 - axis] - u[1 - axis]);
      ++m;
    }
  }
  return m;
}

/*
 * Writes triangle c (counter-clockwise) as GPU vertices placed for the rasteriser r, and
 * returns how many (a multiple of 3, at most 3 MAX_PLACED_TRIANGLES).
 *
 * A rasteriser snaps each corner to its sub-pixel grid (1/256 pixel on llvmpipe and on
 * most GPUs) and interpolates the corners' values over the snapped triangle, so the
 * snap tilts every value's plane: by up to half a step over the triangle's size, which
 * for a sub-pixel cell's triangles is a percent of its thickness. And a triangle far
 * larger than the image (a narrow view sees a small part of a few cells) is clipped and
 * set up in fp32 from corners thousands of images away, which tilts the planes too.
 * Here both are done first, in double: the triangle is clipped to the image and a pixel
 * around it, each corner is snapped to the grid, and each value is evaluated at the
 * snapped corner on the triangle's own plane, so that the rasteriser, taking the corners
 * as they are, interpolates the true planes. Coverage is what the rasteriser would give
 * anyway, and shared edges stay shared (the same corners snap the same way).
 */
static int place_triangle(phx_gpu_vertex *out, const raster *r, const corner c[3],
                          int perspective, uint32_t id) {
  double p[8][2], q[8][2], a0[4], gx[4], gy[4];
  int m = 3;
  if (r->on)
    for (int k = 0; k < 3; ++k) {
      p[k][0] = c[k].x * r->sx + r->ox;
      p[k][1] = c[k].y * r->sy + r->oy;
    }
  if (!r->on || !value_planes(a0, gx, gy, (const double(*)[2])p, c)) {
    /* No plane to evaluate (or no raster given): the corners as they are. */
    for (int k = 0; k < 3; ++k) {
      phx_gpu_vertex *o = &out[k];
      o->x = (float)c[k].x;
      o->y = (float)c[k].y;
      o->front = (float)c[k].a[0];
      o->thick = (float)c[k].a[1];
      o->cell = id;
      o->sfront = c[k].sf;
      o->sback = c[k].sb;
    }
    return 3;
  }
  const double x0 = p[0][0], y0 = p[0][1];
  int inside = 1;
  for (int k = 0; k < 3; ++k)
    inside &= p[k][0] >= -1.0 && p[k][0] <= r->w + 1.0 && p[k][1] >= -1.0 &&
              p[k][1] <= r->h + 1.0;
  if (!inside) {
    m = clip_side(q, p, m, 0, -1.0, 1.0);
    m = clip_side(p, q, m, 0, r->w + 1.0, -1.0);
    m = clip_side(q, p, m, 1, -1.0, 1.0);
    m = clip_side(p, q, m, 1, r->h + 1.0, -1.0);
    if (m < 3) return 0;
  }
  /* A corner the snap moved out of the triangle gets its plane's value extrapolated, by
   * the plane's slope times the move (1/512 pixel at most): nothing in a triangle of some
   * width, but without bound in a sliver (a face nearly edge-on), whose slope across its
   * width is its values' range over a width that tends to 0: a view along the LOX post's
   * axis put optical depths of -45 at a few pixels (cells with such faces are now drawn
   * by their centres while their boxes are small, sliver_cell). So a fan's values are kept
   * within the range of the triangle's corners, which holds every value its plane takes
   * over the triangle, widened by EXTRAPOLATION_MARGIN of it: a triangle at least 1/32
   * pixel wide is never clamped. Not a tet's: the tets of a cell overlap in the image, and
   * their extrapolations past a shared edge cancel in the sum (clamped, the warped box of
   * phx.render's tets went from 0.0036 to 0.0148 of the reference at one pixel). */
  double lo[4], hi[4];
  for (int u = 0; u < 4; ++u) {
    lo[u] = fmin(c[0].a[u], fmin(c[1].a[u], c[2].a[u]));
    hi[u] = fmax(c[0].a[u], fmax(c[1].a[u], c[2].a[u]));
    const double margin = id & PHX_GPU_TET_BIT ? HUGE_VAL : (hi[u] - lo[u]) * EXTRAPOLATION_MARGIN;
    lo[u] -= margin;
    hi[u] += margin;
  }
  phx_gpu_vertex v[8];
  for (int k = 0; k < m; ++k) {
    const double X = nearbyint(p[k][0] * r->grid) * r->igrid;
    const double Y = nearbyint(p[k][1] * r->grid) * r->igrid;
    p[k][0] = X;
    p[k][1] = Y;
    double a[4];
    for (int u = 0; u < 4; ++u) {
      const double x = a0[u] + gx[u] * (X - x0) + gy[u] * (Y - y0);
      a[u] = x < lo[u] ? lo[u] : x > hi[u] ? hi[u] : x;
    }
    put_vertex(&v[k], r, X, Y, a, perspective, id);
  }
  int n = 0;
  for (int k = 1; k + 1 < m; ++k) {
    /* A triangle the snap flattened covers no pixel centre, and one it turned over (a
     * sliver whose corner crossed its opposite edge) covers, clockwise, centres of the
     * triangle next to it, which drawing it would count twice: both left out. A centre
     * of the sliver itself is then covered by neither, within its width (less than a
     * snap step) of the edge it crossed. */
    const double s = (p[k][0] - p[0][0]) * (p[k + 1][1] - p[0][1]) -
                     (p[k + 1][0] - p[0][0]) * (p[k][1] - p[0][1]);
    if (!(s > 0.0)) continue;
    out[n++] = v[0];
    out[n++] = v[k];
    out[n++] = v[k + 1];
  }
  return n;
}

/* Whether pixel centre c lies in counter-clockwise triangle p, decided exactly, with the
 * top-left rule for a centre on an edge (phx_owns_edge). When it does, l[k] is
 * orient(p[k + 1], p[k + 2], c) as filtered (phx_orient2d_filtered): corner k's
 * barycentric weight times twice the area. */
static int holds_centre(double l[3], const double p[3][2], const double c[2]) {
  for (int k = 0; k < 3; ++k) {
    const double *a = p[k], *b = p[k == 2 ? 0 : k + 1];
    const int o = phx_orient2d_filtered(a, b, c, &l[k == 0 ? 2 : k - 1]);
    if (o < 0 || (o == 0 && !phx_owns_edge(a, b))) return 0;
  }
  return 1;
}

/* The pixel centres (i + 0.5, j + 0.5) of the image inside the box [lo, hi] (pixels):
 * i in [at[0], at[1]], j in [at[2], at[3]]. Returns how many, or +inf for a box that is
 * not finite. */
static double box_centres(double at[4], const raster *r, const double lo[2], const double hi[2]) {
  if (!(isfinite(lo[0]) && isfinite(lo[1]) && isfinite(hi[0]) && isfinite(hi[1])))
    return HUGE_VAL;
  at[0] = -phx_floor(0.5 - lo[0]); /* ceil */
  at[1] = phx_floor(hi[0] - 0.5);
  at[2] = -phx_floor(0.5 - lo[1]);
  at[3] = phx_floor(hi[1] - 0.5);
  at[0] = at[0] > 0 ? at[0] : 0;
  at[2] = at[2] > 0 ? at[2] : 0;
  at[1] = at[1] < r->w - 1 ? at[1] : r->w - 1;
  at[3] = at[3] < r->h - 1 ? at[3] : r->h - 1;
  return (at[1] >= at[0] ? at[1] - at[0] + 1 : 0) * (at[3] >= at[2] ? at[3] - at[2] + 1 : 0);
}

/* The small triangle drawn for pixel centre c with values a (corner.a): a quarter pixel
 * around it, so that it covers that centre and no other, whatever the snap. Returns 3. */
static int centre_triangle(phx_gpu_vertex *out, const raster *r, const double c[2],
                           const double a[4], int perspective, uint32_t id) {
  static const double around[3][2] = {{-0.25, -0.25}, {0.25, -0.25}, {0.0, 0.25}};
  for (int k = 0; k < 3; ++k)
    put_vertex(&out[k], r, c[0] + around[k][0], c[1] + around[k][1], a, perspective, id);
  return 3;
}

/*
 * The triangles of a cell's held pixel centres (held[k] for box centre k, row-major,
 * cols a row, from centre (x0, y0) in pixels; values vals[k], as corner.a): two centres
 * side by side in a row, or else one above the other, share one triangle on the plane
 * through their values (constant across the pair); a centre left alone gets its own
 * quarter-pixel triangle (centre_triangle). The pair's triangle, from its first centre
 * (0, 0) to its second (1, 0) along the pair, has corners (-0.4, -0.3), (1.4, -0.3) and
 * (0.5, 0.9): both centres at least 0.14 pixel inside it, every other centre at least 0.46
 * outside, far more than any snap (GL's coarsest, 1/16 pixel); it is snapped and its
 * values evaluated at the snapped corners on its plane (place_triangle), so each centre
 * still gets its own values; in perspective only where that plane keeps the corners'
 * ends in front of the eye. Clears held. Returns the number of vertices written (at most
 * 8 a centre).
 */
static int pair_triangles(phx_gpu_vertex *out, const raster *r, const double (*vals)[4],
                          uint8_t *held, int cols, int rows, double x0, double y0,
                          int perspective, uint32_t id) {
  static const double along[3][2] = {{-0.4, -0.3}, {1.4, -0.3}, {0.5, 0.9}};
  int n = 0;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) {
      const int k = j * cols + i;
      if (!held[k]) continue;
      held[k] = 0;
      const double c[2] = {x0 + i, y0 + j};
      const int right = i + 1 < cols && held[k + 1];
      const int below = !right && j + 1 < rows && held[k + cols];
      if (!right && !below) {
        n += centre_triangle(out + n, r, c, vals[k], perspective, id);
        continue;
      }
      const int other = right ? k + 1 : k + cols;
      corner q[3];
      int ok = 1;
      for (int v = 0; v < 3; ++v) {
        /* Along the pair: x for a row, y for a column (the row's triangle turned a
         * quarter counter-clockwise, which keeps it counter-clockwise). */
        const double t = along[v][0], u = along[v][1];
        const double X = right ? c[0] + t : c[0] - u, Y = right ? c[1] + u : c[1] + t;
        q[v].x = (X - r->ox) * r->isx;
        q[v].y = (Y - r->oy) * r->isy;
        for (int w = 0; w < 4; ++w) q[v].a[w] = vals[k][w] + (vals[other][w] - vals[k][w]) * t;
        q[v].sf = (float)(perspective ? q[v].a[2] / q[v].a[0] : q[v].a[2]);
        q[v].sb = (float)(perspective ? q[v].a[3] / (q[v].a[0] - q[v].a[1]) : q[v].a[3]);
        /* In perspective a corner stores its scalars over 1 / depth (put_vertex): the
         * plane, extrapolated past the pair, must keep both ends in front of the eye there
         * (two centres of one cell 3.5 times as deep as each other would not). */
        ok &= !perspective || (q[v].a[0] > 0 && q[v].a[0] - q[v].a[1] > 0);
      }
      if (!ok) {
        n += centre_triangle(out + n, r, c, vals[k], perspective, id);
        continue; /* the other centre later, on its own */
      }
      held[other] = 0;
      n += place_triangle(out + n, r, q, perspective, id);
    }
  return n;
}

/*
 * A cell (or tet) whose image box holds at most PIXEL_CELL_CENTRES pixel centres, drawn
 * as one small triangle per pixel centre it covers, with the values of its fan there:
 * which fan triangle holds each centre is decided exactly, in double, and the values are
 * evaluated on that triangle's plane at the centre itself. A sub-pixel cell's own
 * triangles, snapped to the rasteriser's grid, would move its silhouette by up to half a
 * step (1/512 pixel), and with it whether a centre near an edge is covered: for cells
 * about a pixel wide that gives errors of 1e-4 of the image's optical depth. The small
 * triangle (a quarter pixel around the centre) covers that centre and no other, whatever
 * the snap. A box without centres draws nothing: only pixel-centre rays are sampled.
 * Next to a cell drawn by its own triangles, which the rasteriser snaps, a centre within
 * 1/512 pixel of the shared edge may be covered by both cells or by neither: harmless
 * where the thickness falls to 0 at the edge, not along a face seen edge-on (see
 * PIXEL_CELL_CENTRES). Each small triangle carries the flags of the fan triangle holding
 * its centre (id, and bit t of flagged for triangle t: auto thickness). Returns the
 * number of vertices written, or -1 when the box holds more centres.
 */
static int pixel_triangles(phx_gpu_vertex *out, const raster *r, corner (*c)[3], int tris,
                           int perspective, uint32_t id, unsigned flagged) {
  double p[PHX_MAX_FAN_TRIANGLES][3][2], lo[2] = {HUGE_VAL, HUGE_VAL}, hi[2] = {-HUGE_VAL, -HUGE_VAL};
  double tb[PHX_MAX_FAN_TRIANGLES][4]; /* each triangle's box: x0, x1, y0, y1 */
  for (int t = 0; t < tris; ++t) {
    tb[t][0] = tb[t][2] = HUGE_VAL;
    tb[t][1] = tb[t][3] = -HUGE_VAL;
    for (int k = 0; k < 3; ++k) {
      p[t][k][0] = c[t][k].x * r->sx + r->ox;
      p[t][k][1] = c[t][k].y * r->sy + r->oy;
      for (int a = 0; a < 2; ++a) {
        const double u = p[t][k][a];
        tb[t][2 * a] = u < tb[t][2 * a] ? u : tb[t][2 * a];
        tb[t][2 * a + 1] = u > tb[t][2 * a + 1] ? u : tb[t][2 * a + 1];
      }
    }
    for (int a = 0; a < 2; ++a) {
      lo[a] = tb[t][2 * a] < lo[a] ? tb[t][2 * a] : lo[a];
      hi[a] = tb[t][2 * a + 1] > hi[a] ? tb[t][2 * a + 1] : hi[a];
    }
  }
  double at[4];
  if (box_centres(at, r, lo, hi) > PIXEL_CELL_CENTRES) return -1;
  int n = 0;
  for (double j = at[2]; j <= at[3]; ++j)
    for (double i = at[0]; i <= at[1]; ++i) {
      const double centre[2] = {i + 0.5, j + 0.5};
      for (int t = 0; t < tris; ++t) {
        double a0[4], gx[4], gy[4], a[4], l[3];
        /* Outside the triangle's closed box it is not in the triangle (exact). */
        if (centre[0] < tb[t][0] || centre[0] > tb[t][1] || centre[1] < tb[t][2] ||
            centre[1] > tb[t][3] || !holds_centre(l, (const double(*)[2])p[t], centre) ||
            !value_planes(a0, gx, gy, (const double(*)[2])p[t], c[t]))
          continue;
        for (int u = 0; u < 4; ++u)
          a[u] = a0[u] + gx[u] * (centre[0] - p[t][0][0]) + gy[u] * (centre[1] - p[t][0][1]);
        n += centre_triangle(out + n, r, centre, a, perspective,
                             id | ((flagged >> t) & 1u ? PHX_GPU_EXACT_BIT : 0u));
        break;
      }
    }
  return n;
}

/* Takes the n vertices just written at the end of thread's buffer as global cell g's:
 * records its range (ordered frames) and, when exact (some triangle has
 * PHX_GPU_EXACT_BIT), the cell, for the points it reads (phx_frame_flagged). */
static void add_cell(const sink_ctx *cx, int thread, int64_t g, size_t n, int exact) {
  vbuf *b = &cx->f->thread[thread];
  if (n && exact) {
    if (!reserve((void **)&b->flagged, &b->flagged_cap, b->nflagged + 1, sizeof *b->flagged)) {
      b->nomem = 1;
      return;
    }
    b->flagged[b->nflagged++] = g;
  }
  if (cx->ranges) {
    phx_frame *f = cx->f;
    /* The tets of one fallback cell arrive one after another on one thread. */
    if (f->cell_count[g] == 0) {
      f->cell_thread[g] = (uint8_t)thread;
      f->cell_first[g] = b->n;
    }
    f->cell_count[g] = (uint16_t)(f->cell_count[g] + n);
  }
  b->n += n;
}

static void sink(void *user, int thread, int64_t cell, phx_case kase, const phx_fans *fans) {
  (void)kase;
  const sink_ctx *cx = (const sink_ctx *)user;
  vbuf *b = &cx->f->thread[thread];
  if (b->nomem) return;
  uint8_t tri[PHX_MAX_FAN_TRIANGLES][3];
  const int tris = phx_fans_triangles(tri, fans);
  if (tris == 0) return; /* nothing to draw (and b->v may not exist yet) */
  /* A triangle clipped to the image becomes up to MAX_PLACED_TRIANGLES. */
  if (!reserve((void **)&b->v, &b->cap, b->n + 3 * MAX_PLACED_TRIANGLES * (size_t)tris,
               sizeof *b->v)) {
    b->nomem = 1;
    return;
  }
  const int64_t g = cx->base + cell;
  const uint32_t id = (uint32_t)g | (fans->tet ? PHX_GPU_TET_BIT : 0u) |
                      (fans->window || fans->exact ? PHX_GPU_EXACT_BIT : 0u);
  /* Auto thickness flags single triangles (phx_fans.exact_tris). */
  const unsigned flagged = fans->exact_tris;
  /* The scalars at each vertex's entry and exit points, where the fans know them. */
  float sf[PHX_MAX_FAN_VERTS], sb[PHX_MAX_FAN_VERTS];
  if (cx->point_scalars && !cx->centre_scalars_only) {
    double s8[8];
    for (int v = 0; v < 8; ++v) s8[v] = cx->point_scalars[8 * g + v];
    for (int v = 0; v < fans->nvert; ++v) {
      sf[v] = (float)phx_fan_vertex_value(&fans->vert[v], 0, s8);
      sb[v] = (float)phx_fan_vertex_value(&fans->vert[v], 1, s8);
    }
  } else {
    for (int v = 0; v < fans->nvert; ++v) sf[v] = sb[v] = NAN;
  }
  /* Each fan vertex's corner once (the triangles share them): the front, and the
   * thickness as its own number, in double before rounding to fp32: back - front of two
   * fp32 depths would cancel for thin cells far from the eye. In perspective both are in
   * 1 / depth (linear in the image): w_front, and w_front - w_back = (back - front) /
   * (front back), which is as linear as they are. */
  corner vc[PHX_MAX_FAN_VERTS];
  for (int v = 0; v < fans->nvert; ++v) {
    const phx_fan_vertex *q = &fans->vert[v];
    corner *o = &vc[v];
    o->x = q->x;
    o->y = q->y;
    if (cx->perspective) {
      const double wf = 1.0 / q->front, wb = 1.0 / q->back;
      o->a[0] = wf;
      o->a[1] = (q->back - q->front) * (wf * wb);
      o->a[2] = sf[v] * wf;
      o->a[3] = sb[v] * wb;
    } else {
      o->a[0] = q->front;
      o->a[1] = q->back - q->front;
      o->a[2] = sf[v];
      o->a[3] = sb[v];
    }
    o->sf = sf[v];
    o->sb = sb[v];
  }
  corner c[PHX_MAX_FAN_TRIANGLES][3];
  for (int t = 0; t < tris; ++t)
    for (int k = 0; k < 3; ++k) c[t][k] = vc[tri[t][k]];
  phx_gpu_vertex *o = b->v + b->n;
  const int small = cx->r.on && !fans->window && tris > 0
                        ? pixel_triangles(o, &cx->r, c, tris, cx->perspective, id, flagged)
                        : -1;
  size_t n = small >= 0 ? (size_t)small : 0;
  for (int t = 0; small < 0 && t < tris; ++t)
    n += (size_t)place_triangle(o + n, &cx->r, c[t], cx->perspective,
                                id | ((flagged >> t) & 1u ? PHX_GPU_EXACT_BIT : 0u));
  add_cell(cx, thread, g, n,
           (id & PHX_GPU_EXACT_BIT) || flagged || cx->flag_drawn == 2 ||
               (cx->flag_drawn == 1 && !fans->tet));
}

/* The length along its ray of the segment at pixel centre c from eye depth front, thick
 * deep, as the shader measures it (fan.frag.glsl): the thickness in eye depth, times the
 * ray's length per unit depth in perspective; cut to [0, stop] in eye depth (a parallel
 * view's camera plane, the opaque depth at pixel at). */
static double centre_length(const sink_ctx *cx, const double c[2], double front, double thick,
                            size_t at) {
  const raster *r = &cx->r;
  double scale = 1;
  if (cx->perspective) {
    const double x = (c[0] - r->ox) * r->isx, y = (c[1] - r->oy) * r->isy;
    scale = sqrt(1 + x * x + y * y);
  }
  const double back = front + thick, stop = cx->sum_stop ? cx->sum_stop[at] : HUGE_VAL;
  if (front >= 0 && back <= stop) return thick * scale;
  return fmax(fmin(back, stop) - fmax(front, 0.0), 0.0) * scale;
}

/* Adds cell g's kappa times each length l[k] at pixel at[k] (row 0 at the top) to
 * thread's sums. */
static void add_sums(const sink_ctx *cx, int thread, int64_t g, const size_t *at,
                     const double *l, int n) {
  vbuf *b = &cx->f->thread[thread];
  const int bands = cx->sum_bands;
  const float *kappa = cx->sum_kappa + (size_t)g * (size_t)bands;
  for (int k = 0; k < n; ++k) {
    float *o = b->sum + at[k] * (size_t)bands;
    for (int q = 0; q < bands; ++q) o[q] = (float)(o[q] + (double)kappa[q] * l[k]);
  }
  b->summed += (uint64_t)n;
}

/* Whether the difference of the products ab and cd is 0 to within 2^-20 of them. */
static int cancels(double ab, double cd) { return fabs(ab - cd) <= 0x1p-20 * (fabs(ab) + fabs(cd)); }

/*
 * Whether one of the cell's ntri triangles (its 12 triangle faces, or its tets' faces; q:
 * its corners in pixels, pt: projected, with w) projects to a sliver: narrower than
 * SLIVER_HEIGHT pixels across its longest side, a face seen nearly edge-on. Its fans
 * would carry values that run across the cell's whole range within that width, so the
 * rasteriser's snap of a corner (up to 1/512 pixel) would move them by a large part of
 * that range at the centres near it: drawn by its centres instead, decided exactly. Not a
 * face collapsed in space (its corners on a line, as on a grid's singular axis), which is
 * a line in every view: one whose triangle is flat in x-w and y-w too.
 */
static int sliver_cell(const double q[8][2], const double pt[8][3], const uint8_t (*tri)[3],
                       int ntri) {
  for (int t = 0; t < ntri; ++t) {
    const double *a = q[tri[t][0]], *b = q[tri[t][1]], *c = q[tri[t][2]];
    const double area2 = fabs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]));
    double longest = 0;
    for (int k = 0; k < 3; ++k) {
      const double *u = q[tri[t][k]], *v = q[tri[t][(k + 1) % 3]];
      longest = fmax(longest, hypot(v[0] - u[0], v[1] - u[1]));
    }
    if (!(longest > SLIVER_HEIGHT && area2 < SLIVER_HEIGHT * longest)) continue;
    /* Flat in x-w and y-w too: collinear in space (w in the projected points' own units;
     * a projection keeps lines). */
    const double *A = pt[tri[t][0]], *B = pt[tri[t][1]], *C = pt[tri[t][2]];
    const double dw1 = B[2] - A[2], dw2 = C[2] - A[2];
    if (cancels((B[0] - A[0]) * dw2, dw1 * (C[0] - A[0])) &&
        cancels((B[1] - A[1]) * dw2, dw1 * (C[1] - A[1])))
      continue;
    return 1;
  }
  return 0;
}

/*
 * The 12 triangles of a cell (centre_cell), one split for each choice of the six faces'
 * diagonals: bit f of the index set when face f's diagonal runs from its corner 1 to its
 * corner 3 (cell_face order), clear when from 0 to 2. Each face splits along the
 * diagonal through its corner of lowest global id (the triangle faces of the exact
 * segment, the tets and the reference), so which split a cell takes depends on its ids
 * alone. Built once (cell_splits_init).
 */
typedef struct cell_split {
  uint8_t tri[12][3];  /* each counter-clockwise seen from outside a cell of positive volume */
  int8_t tedge[12][3]; /* per corner k: 1 + the edge from it to corner k + 1, negated when
                        * the triangle runs along it backwards */
  uint8_t ends[18][2]; /* the cell's 12 edges (from the lower corner), then each face's
                        * diagonal */
  /* Per triangle, the edges it runs along forwards, backwards, either. */
  uint32_t fwd[12], rev[12], mask[12];
} cell_split;

/* The faces, each counter-clockwise seen from outside a cell of positive volume (the
 * corner order of phx_block_cell): triangles of one cell all face the same way. */
static const uint8_t cell_face[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                        {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
static cell_split cell_splits[64];
static pthread_once_t cell_splits_once = PTHREAD_ONCE_INIT;

static void cell_splits_init(void) {
  static const uint8_t cell_edge[12][2] = {{0, 1}, {1, 2}, {2, 3}, {0, 3}, {4, 5}, {5, 6},
                                           {6, 7}, {4, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (int s = 0; s < 64; ++s) {
    cell_split *S = &cell_splits[s];
    memcpy(S->ends, cell_edge, sizeof cell_edge);
    int8_t edge_of[8][8] = {{0}}; /* 1 + the edge a-b, negated when it runs from b to a */
    for (int e = 0; e < 12; ++e) {
      edge_of[cell_edge[e][0]][cell_edge[e][1]] = (int8_t)(1 + e);
      edge_of[cell_edge[e][1]][cell_edge[e][0]] = (int8_t)-(1 + e);
    }
    for (int f = 0; f < 6; ++f) {
      const int m = s >> f & 1;
      const uint8_t *F = cell_face[f];
      const uint8_t c0 = F[m], c1 = F[m + 1], c2 = F[m + 2], c3 = F[(m + 3) & 3];
      S->ends[12 + f][0] = c0;
      S->ends[12 + f][1] = c2;
      edge_of[c0][c2] = (int8_t)(13 + f);
      edge_of[c2][c0] = (int8_t)-(13 + f);
      const uint8_t t2[2][3] = {{c0, c1, c2}, {c0, c2, c3}};
      for (int h = 0; h < 2; ++h) {
        const int t = 2 * f + h;
        S->fwd[t] = S->rev[t] = 0;
        for (int k = 0; k < 3; ++k) {
          const int x = edge_of[t2[h][k]][t2[h][(k + 1) % 3]];
          S->tri[t][k] = t2[h][k];
          S->tedge[t][k] = (int8_t)x;
          if (x > 0) S->fwd[t] |= 1u << (x - 1);
          else S->rev[t] |= 1u << (-x - 1);
        }
        S->mask[t] = S->fwd[t] | S->rev[t];
      }
    }
  }
}

/*
 * A cell whose image box holds at most CENTRE_CELL_CENTRES pixel centres (SLIVER_CELL_CENTRES
 * for a cell with a face seen nearly edge-on, sliver_cell), offered before
 * classification (phx_batch_desc.cell_sink), drawn by the exact segment at each centre:
 * its 12 triangles (cell_split) are taken in the image, in double; which of them hold
 * the centre is decided exactly (with the top-left rule, phx_owns_edge, on the same pixel
 * positions of the same points as the fans of a neighbour, so a centre on a shared edge
 * goes to exactly one of two cells), and the depth and the scalars at the centre's ray's
 * entry and exit are those two triangles' planes there (1 / depth, and scalar / depth,
 * are linear in the image). The segment is the one exact thickness measures per
 * fragment, here without the case table and the fans, and without their interpolation
 * error; it is drawn as pixel_triangles draws a centre. Left to classification (returns
 * 0): a box of more centres, or a centre that is not held by exactly one triangle facing
 * each way (a fold of the projection: a bow-tie face, a tangled cell), or held by a
 * triangle too thin (area below 2^-20 of its box's side squared) for its plane to be
 * evaluated well at the centre. With every cell as tets (phx_frame_desc.tets), only the
 * sliver cells, whatever their box (up to SLIVER_CELL_CENTRES), taking every face of
 * their tets (phx_split_tets), inner ones too: those would be snapped as the fans' are.
 * The tets share the cell's 12 triangle faces, so the segment is their segments' sum
 * (and cell data are constant along it); a transfer function's scalar is linear along it
 * from entry to exit, where the tets would take it in pieces.
 *
 * The orientation of each of the 18 edges (a, b) against a centre c is affine in c:
 * orient(a, b, c) = K + cx U + cy V, with K = ax by - ay bx, U = ay - by, V = bx - ax.
 * So each edge's K, U and V are computed once per cell, in coordinates from the box's
 * first centre (its centres are then small integers, exact), and each centre costs two
 * products and two sums an edge. The sign is taken where the value is beyond `bound`,
 * a bound on the error of that evaluation, else exactly (phx_orient2d_exact, on the
 * points and the centre as given); a sign taken either way is the exact one, so it is
 * the one any other cell, fan or predicate takes for the same three points.
 *
 * The bound: with s the largest local coordinate of a corner and (X, Y) the largest
 * local centre, the shift to local coordinates perturbs each coordinate by at most
 * u = 2^-53 of itself, which moves the orientation by at most 2u M, where
 * M = |ax by| + |ay bx| + X (|ay| + |by|) + Y (|ax| + |bx|) <= 2 s^2 + 2 (X + Y) s;
 * and each of the evaluation's terms is rounded at most 4 times, at most
 * 4u / (1 - 4u) M (Higham, "Accuracy and Stability of Numerical Algorithms", 3.1). The
 * bound takes 16u M, twice their sum, which also covers M's own rounding; plus
 * DBL_MIN for products rounded below the normal range.
 */
static int centre_cell(void *user, int thread, int64_t cell, const double pt[8][3],
                       const int64_t ids[8]) {
  const sink_ctx *cx = (const sink_ctx *)user;
  const raster *r = &cx->r;
  if (!r->on) return 0;
  double q[8][2], lo[2] = {HUGE_VAL, HUGE_VAL}, hi[2] = {-HUGE_VAL, -HUGE_VAL};
  for (int v = 0; v < 8; ++v) {
    q[v][0] = pt[v][0] * r->sx + r->ox;
    q[v][1] = pt[v][1] * r->sy + r->oy;
    for (int a = 0; a < 2; ++a) {
      lo[a] = q[v][a] < lo[a] ? q[v][a] : lo[a];
      hi[a] = q[v][a] > hi[a] ? q[v][a] : hi[a];
    }
  }
  double at[4];
  const double centres = box_centres(at, r, lo, hi);
  if (centres == 0) return 1; /* no pixel-centre ray meets it: nothing to draw */
  int split = 0;
  for (int f = 0; f < 6; ++f) {
    int m = 0;
    for (int k = 1; k < 4; ++k)
      if (ids[cell_face[f][k]] < ids[cell_face[f][m]]) m = k;
    split |= (m & 1) << f;
  }
  const cell_split *S = &cell_splits[split];
  /* A box of more than CENTRE_CELL_CENTRES centres only for a cell with a face seen
   * nearly edge-on (sliver_cell), and at most SLIVER_CELL_CENTRES: a larger one is drawn
   * by its fans, counted (phx_stats.sliver_fan_cells). */
  vbuf *b = &cx->f->thread[thread];
  const int sliver = centres > CENTRE_CELL_CENTRES || cx->slivers_only;
  if (sliver) {
    /* As tets, their inner faces too. */
    uint8_t tt[4 * PHX_MAX_TETS][3], tets[PHX_MAX_TETS][4];
    const int nt = cx->slivers_only ? phx_split_tets(tets, pt, ids) : 0;
    for (int t = 0; t < nt; ++t)
      for (int f = 0; f < 4; ++f)
        for (int k = 0; k < 3; ++k) tt[4 * t + f][k] = tets[t][(f + k) & 3];
    const int ok = cx->slivers_only
                       ? sliver_cell((const double(*)[2])q, pt, (const uint8_t(*)[3])tt, 4 * nt)
                       : sliver_cell((const double(*)[2])q, pt, S->tri, 12);
    if (!ok) return 0;
    if (centres > SLIVER_CELL_CENTRES) {
      ++b->sliver_fans;
      return 0;
    }
  }
  const int64_t g = cx->base + cell;
  double s8[8];
  for (int v = 0; v < 8; ++v) s8[v] = cx->point_scalars ? cx->point_scalars[8 * g + v] : NAN;
  /* The edges' orientations as affine functions of the centre, local coordinates. */
  const double x0 = at[0] + 0.5, y0 = at[2] + 0.5, X = at[1] - at[0], Y = at[3] - at[2];
  double lq[8][2], s = 0;
  for (int v = 0; v < 8; ++v) {
    lq[v][0] = q[v][0] - x0;
    lq[v][1] = q[v][1] - y0;
    const double m = fabs(lq[v][0]) > fabs(lq[v][1]) ? fabs(lq[v][0]) : fabs(lq[v][1]);
    s = m > s ? m : s;
  }
  const double bound = 0x1p-49 * (2 * s * s + 2 * (X + Y) * s) + DBL_MIN;
  double K[18], U[18], V[18];
  for (int e = 0; e < 18; ++e) {
    const double *p = lq[S->ends[e][0]], *o = lq[S->ends[e][1]];
    K[e] = p[0] * o[1] - p[1] * o[0];
    U[e] = p[1] - o[1];
    V[e] = o[0] - p[0];
  }
  /* What the cell draws, kept until every centre is known to be its own: triangles, or
   * (with sums) each centre's pixel and length. */
  /* Written past the end of the thread's vertices (at most 8 a centre, pair_triangles),
   * and kept only when the cell is drawn; the sums wait in the thread's pending arrays. */
  if (b->nomem) return 1;
  if (!reserve((void **)&b->v, &b->cap, b->n + 8 * (size_t)centres, sizeof *b->v) ||
      (!b->pending && !(b->pending = malloc(PENDING_BYTES)))) {
    b->nomem = 1;
    return 1;
  }
  phx_gpu_vertex *out = b->v + b->n;
  size_t *sum_at = (size_t *)b->pending;
  double *sum_l = (double *)(sum_at + SLIVER_CELL_CENTRES);
  /* Without sums: box centre k (row-major from the first) holds values vals[k] when
   * held[k]; drawn once every centre is known (pair_triangles). */
  double(*vals)[4] = (double(*)[4])b->pending;
  uint8_t *held = (uint8_t *)(vals + SLIVER_CELL_CENTRES);
  const int cols = (int)X + 1;
  if (!cx->sum_kappa) memset(held, 0, (size_t)centres);
  int n = 0, sums = 0, nan_scalars = 0;
  for (double j = 0; j <= Y; ++j) {
    double rowj[18];
    const double *row = K; /* the edges' values along row j: K + j V */
    if (j > 0) {
      for (int e = 0; e < 18; ++e) rowj[e] = K[e] + j * V[e];
      row = rowj;
    }
    for (double i = 0; i <= X; ++i) {
      const double c[2] = {x0 + i, y0 + j};
      /* The edges' values at the centre, E = K + i U + j V, and their signs: bit e of
       * pos / neg. Reversing an edge negates its value exactly. */
      double Ei[18];
      const double *E = row;
      if (i > 0) {
        for (int e = 0; e < 18; ++e) Ei[e] = row[e] + i * U[e];
        E = Ei;
      }
      uint32_t pos = 0, neg = 0;
#ifdef __SSE2__
      const __m128d up = _mm_set1_pd(bound), down = _mm_set1_pd(-bound);
      for (int e = 0; e < 18; e += 2) {
        const __m128d d = _mm_loadu_pd(E + e);
        pos |= (uint32_t)_mm_movemask_pd(_mm_cmpgt_pd(d, up)) << e;
        neg |= (uint32_t)_mm_movemask_pd(_mm_cmplt_pd(d, down)) << e;
      }
#else
      for (int e = 0; e < 18; ++e) {
        pos |= (uint32_t)(E[e] > bound) << e;
        neg |= (uint32_t)(E[e] < -bound) << e;
      }
#endif
      for (uint32_t u = ~(pos | neg) & 0x3ffffu; u; u &= u - 1) {
        const int e = __builtin_ctz(u);
        const int o = phx_orient2d_exact(q[S->ends[e][0]], q[S->ends[e][1]], c);
        pos |= (uint32_t)(o > 0) << e;
        neg |= (uint32_t)(o < 0) << e;
      }
      /* The triangles holding the centre: held when the three orientations agree (their
       * sign is the way the triangle faces: they add up to twice its area), a centre on
       * an edge going to the triangle that owns the edge by the top-left rule
       * (phx_owns_edge). Bit t of front / back: triangle t holds it facing forwards /
       * backwards. */
      const uint32_t zero = ~(pos | neg) & 0x3ffffu;
      uint32_t front = 0, back = 0;
      if (!zero) {
        /* On no edge: each edge positive or negative, so a triangle holds the centre
         * when its edges' signs are all its forward edges' (or all its backward ones'). */
#ifdef __SSE2__
        const __m128i P = _mm_set1_epi32((int)pos);
        for (int t = 0; t < 12; t += 4) {
          const __m128i m = _mm_and_si128(P, _mm_loadu_si128((const __m128i *)(S->mask + t)));
          const __m128i f = _mm_loadu_si128((const __m128i *)(S->fwd + t));
          const __m128i r = _mm_loadu_si128((const __m128i *)(S->rev + t));
          front |= (uint32_t)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(m, f))) << t;
          back |= (uint32_t)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(m, r))) << t;
        }
#else
        for (int t = 0; t < 12; ++t) {
          front |= (uint32_t)((pos & S->mask[t]) == S->fwd[t]) << t;
          back |= (uint32_t)((pos & S->mask[t]) == S->rev[t]) << t;
        }
#endif
      } else {
        for (int t = 0; t < 12; ++t) {
          int sg[3], p = 0, m = 0;
          for (int k = 0; k < 3; ++k) {
            const int x = S->tedge[t][k], e = x > 0 ? x - 1 : -x - 1;
            const int se = (int)(pos >> e & 1u) - (int)(neg >> e & 1u);
            sg[k] = x > 0 ? se : -se;
            p |= sg[k] > 0;
            m |= sg[k] < 0;
          }
          if (p == m) continue; /* mixed, or all 0 (no area) */
          const int facing = p ? 1 : -1;
          int owned = 1;
          for (int k = 0; k < 3 && owned; ++k)
            if (sg[k] == 0) {
              /* The edge as the triangle runs counter-clockwise: a to b. */
              owned = phx_owns_edge(q[S->tri[t][facing > 0 ? k : (k + 1) % 3]],
                                    q[S->tri[t][facing > 0 ? (k + 1) % 3 : k]]);
            }
          if (owned) *(facing > 0 ? &front : &back) |= 1u << t;
        }
      }
      if (!(front | back)) continue;
      /* Exactly one facing each way, or a fold (or an edge of the silhouette through the
       * centre on one side only: no segment). */
      if (!front || !back || (front & (front - 1)) || (back & (back - 1))) return 0;
      /* Front- and back-facing holder: depth value (w or d; with sums the eye depth), scalar. */
      double hit[2][2];
      for (int h = 0; h < 2; ++h) {
        const int t = __builtin_ctz(h ? back : front);
        /* Corner k's weight: the value of the edge opposite it (from corner k + 1). */
        const uint8_t *T = S->tri[t];
        double l[3], area = 0;
        for (int k = 0; k < 3; ++k) {
          const int x = S->tedge[t][(k + 1) % 3];
          l[k] = x > 0 ? E[x - 1] : -E[-x - 1];
          area += l[k];
        }
        /* The triangle's longer side of its box: its edges' largest |U| or |V| (the
         * corners' differences in y and x). */
        double side = 0;
        for (int k = 0; k < 3; ++k) {
          const int x = S->tedge[t][k], e = x > 0 ? x - 1 : -x - 1;
          const double u = fabs(U[e]), v = fabs(V[e]), m = u > v ? u : v;
          side = m > side ? m : side;
        }
        if (!(fabs(area) > 0x1p-20 * side * side)) return 0;
        double z = 0, sz = 0;
        for (int k = 0; k < 3; ++k) z += l[k] * pt[T[k]][2];
        if (cx->sum_kappa) {
          /* The eye depth: the interpolated 1 / depth's reciprocal in perspective. */
          hit[h][0] = cx->perspective ? area / z : z / area;
          continue;
        }
        for (int k = 0; k < 3; ++k)
          sz += l[k] * s8[T[k]] * (cx->perspective ? pt[T[k]][2] : 1.0);
        const double inv = 1 / area;
        hit[h][0] = z * inv;
        hit[h][1] = sz * inv;
      }
      if (cx->sum_kappa) {
        /* The segment's eye depths (a NaN one gives a NaN thickness: no length). */
        const double d0 = hit[0][0], d1 = hit[1][0];
        const double front = d0 < d1 ? d0 : d1, thick = (d0 < d1 ? d1 : d0) - front;
        if (!(thick > 0) || !isfinite(front) || !isfinite(thick)) continue; /* no length */
        sum_at[sums] = (size_t)(r->h - c[1] - 0.5) * (size_t)r->w + (size_t)(c[0] - 0.5);
        sum_l[sums] = centre_length(cx, c, front, thick, sum_at[sums]);
        ++sums;
        continue;
      }
      const int near = (hit[1][0] < hit[0][0]) != cx->perspective;
      const double *F = hit[near], *B = hit[!near];
      const double a[4] = {F[0], cx->perspective ? F[0] - B[0] : B[0] - F[0], F[1], B[1]};
      if (!(a[1] > 0) || !isfinite(a[0]) || !isfinite(a[1])) continue; /* no length */
      const int k = (int)j * cols + (int)i;
      memcpy(vals[k], a, sizeof a);
      held[k] = 1;
      nan_scalars |= isnan(a[2] + a[3]);
    }
  }
  /* Bit 31: its thickness holds in every mode (exact thickness measures no more). */
  if (!cx->sum_kappa)
    n = pair_triangles(out, r, vals, held, cols, (int)Y + 1, x0, y0, cx->perspective,
                       (uint32_t)g | PHX_GPU_TET_BIT);
  if (sums) add_sums(cx, thread, g, sum_at, sum_l, sums);
  /* With a transfer function a centre triangle's fragments read the cell's scalars, and
   * in exact thickness its points, unless it carries the scalars at its ends (not NaN
   * ones: NaN data, whose fragments take the exact segment as the fans'). */
  if (n)
    add_cell(cx, thread, g, (size_t)n,
             cx->flag_drawn == 2 && (!cx->point_scalars || nan_scalars));
  b->slivers += (uint32_t)sliver;
  return 1;
}

/* Moves b's triangles flagged PHX_GPU_EXACT_BIT after the others (order-independent
 * frames only: it does not keep the order). */
static void partition_flagged(vbuf *b) {
  size_t lo = 0, hi = b->n;
  for (;;) {
    while (lo < hi && !(b->v[lo].cell & PHX_GPU_EXACT_BIT)) lo += 3;
    while (lo < hi && (b->v[hi - 3].cell & PHX_GPU_EXACT_BIT)) hi -= 3;
    if (lo >= hi) return;
    phx_gpu_vertex t[3];
    memcpy(t, b->v + lo, sizeof t);
    memcpy(b->v + lo, b->v + hi - 3, sizeof t);
    memcpy(b->v + hi - 3, t, sizeof t);
    lo += 3;
    hi -= 3;
  }
}

int phx_frame_create(phx_frame **out) {
  if (!out) return PHX_E_INVALID;
  *out = (phx_frame *)calloc(1, sizeof **out);
  return *out ? PHX_OK : PHX_E_NOMEM;
}

void phx_frame_destroy(phx_frame *f) {
  if (!f) return;
  for (int t = 0; t < MAX_THREADS; ++t) {
    free(f->thread[t].v);
    free(f->thread[t].flagged);
    free(f->thread[t].sum);
    free(f->thread[t].pending);
  }
  free(f->flagged);
  free(f->out);
  free(f->cell_thread);
  free(f->cell_first);
  free(f->cell_count);
  free(f->stage);
  free(f);
}

/* Sets up the sums of a build (phx_frame_desc.sum_kappa): each thread's image, from 0
 * unless the build accumulates on the last one's. */
static int sums_begin(phx_frame *f, sink_ctx *cx, const phx_frame_desc *desc, int threads) {
  for (int t = 0; t < threads; ++t) f->thread[t].summed = 0;
  if (!desc || !desc->sum_kappa) {
    f->sum_on = 0;
    return PHX_OK;
  }
  if (desc->order || !cx->r.on || desc->sum_bands < 1 || desc->sum_bands > 4)
    return PHX_E_INVALID;
  const size_t size = (size_t)desc->width * (size_t)desc->height * (size_t)desc->sum_bands;
  if (desc->sum_accumulate && (!f->sum_on || size != f->sum_size)) return PHX_E_INVALID;
  if (size != f->sum_size) {
    for (int t = 0; t < f->sum_threads; ++t) {
      free(f->thread[t].sum);
      f->thread[t].sum = NULL;
    }
    f->sum_threads = 0;
    f->sum_size = size;
  }
  for (; f->sum_threads < threads; ++f->sum_threads) {
    float *p = (float *)calloc(size, sizeof(float));
    if (!p) return PHX_E_NOMEM;
    f->thread[f->sum_threads].sum = p;
  }
  if (!desc->sum_accumulate || f->sum_merged)
    for (int t = desc->sum_accumulate ? 1 : 0; t < f->sum_threads; ++t)
      memset(f->thread[t].sum, 0, size * sizeof(float));
  f->sum_on = 1;
  f->sum_merged = 0;
  if (!desc->sum_accumulate) f->sum_centres = 0;
  cx->sum_kappa = desc->sum_kappa;
  cx->sum_stop = desc->sum_stop;
  cx->sum_bands = desc->sum_bands;
  return PHX_OK;
}

const float *phx_frame_sums(phx_frame *f, uint64_t *centres) {
  if (centres) *centres = 0;
  if (!f || !f->sum_on) return NULL;
  if (!f->sum_merged) {
    float *to = f->thread[0].sum;
    for (int t = 1; t < f->sum_threads; ++t) {
      const float *from = f->thread[t].sum;
      for (size_t k = 0; k < f->sum_size; ++k) to[k] += from[k];
    }
    f->sum_merged = 1;
  }
  if (centres) *centres = f->sum_centres;
  return f->thread[0].sum;
}

int64_t phx_frame_build(const phx_gpu_vertex **verts, phx_stats *stats, phx_frame *f,
                        const phx_block *blocks, size_t nblocks, const phx_view *view,
                        const phx_frame_desc *desc) {
  if (!stats || !f || !view || (!blocks && nblocks)) return PHX_E_INVALID;
  memset(stats, 0, sizeof *stats);
  if (verts) *verts = NULL;
  f->threads = f->ranges = f->built_threads = 0;
  f->order = NULL;
  f->norder = f->at = f->within = 0;
  const int threads = desc && desc->threads > 0 ? (desc->threads < MAX_THREADS ? desc->threads
                                                                                 : MAX_THREADS)
                                                : 1;
  const int64_t first = desc ? desc->first_cell : 0;
  if (first < 0 || (first && desc->order)) return PHX_E_INVALID;
  int64_t ncells = first;
  for (size_t b = 0; b < nblocks; ++b) {
    const phx_block *B = &blocks[b];
    if (B->dims[0] < 2 || B->dims[1] < 2 || B->dims[2] < 2) return PHX_E_INVALID;
    ncells += (B->dims[0] - 1) * (B->dims[1] - 1) * (B->dims[2] - 1);
    if (ncells >= (int64_t)PHX_GPU_MAX_CELLS) return PHX_E_INVALID;
  }
  const int ranges = desc && desc->order;
  if (ranges) {
    for (size_t k = 0; k < desc->norder; ++k)
      if (desc->order[k] < 0 || desc->order[k] >= ncells) return PHX_E_INVALID;
    size_t c1 = f->cells_cap, c2 = f->cells_cap, c3 = f->cells_cap;
    if (!reserve((void **)&f->cell_thread, &c1, (size_t)ncells, sizeof *f->cell_thread) ||
        !reserve((void **)&f->cell_first, &c2, (size_t)ncells, sizeof *f->cell_first) ||
        !reserve((void **)&f->cell_count, &c3, (size_t)ncells, sizeof *f->cell_count))
      return PHX_E_NOMEM;
    f->cells_cap = c1 < c2 ? (c1 < c3 ? c1 : c3) : (c2 < c3 ? c2 : c3);
    memset(f->cell_count, 0, (size_t)ncells * sizeof *f->cell_count);
  }
  for (int t = 0; t < threads; ++t)
    f->thread[t].n = f->thread[t].nflagged = 0, f->thread[t].nomem = 0,
    f->thread[t].slivers = f->thread[t].sliver_fans = 0;
  sink_ctx cx = {f, first, !view->parallel, ranges, desc ? desc->point_scalars : NULL, {0},
                 NULL, NULL, 0, desc ? desc->flag_drawn : 0, desc ? desc->tets : 0,
                 desc ? desc->centre_scalars_only : 0};
  if (desc && desc->width > 0 && desc->height > 0 && desc->window[1] > desc->window[0] &&
      desc->window[3] > desc->window[2]) {
    /* Pixel X = (x - window[0]) / (window[1] - window[0]) width, row 0 at the bottom as
     * in GL's window coordinates (only positions relative to pixel centres matter). */
    raster *r = &cx.r;
    const int bits = desc->subpixel_bits > 0 ? (desc->subpixel_bits < 16 ? desc->subpixel_bits
                                                                          : 16)
                                             : 8;
    r->on = 1;
    r->w = desc->width;
    r->h = desc->height;
    r->sx = desc->width / (desc->window[1] - desc->window[0]);
    r->ox = -desc->window[0] * r->sx;
    r->sy = desc->height / (desc->window[3] - desc->window[2]);
    r->oy = -desc->window[2] * r->sy;
    r->grid = (double)(1 << bits);
    r->igrid = 1.0 / r->grid; /* a power of two: exact */
    r->isx = 1.0 / r->sx;
    r->isy = 1.0 / r->sy;
  }
  pthread_once(&cell_splits_once, cell_splits_init);
  const int st = sums_begin(f, &cx, desc, threads);
  if (st != PHX_OK) return st;
  phx_batch_desc bd;
  memset(&bd, 0, sizeof bd);
  bd.threads = threads;
  bd.emit = 1;
  bd.tets = desc ? desc->tets : 0;
  if (desc) memcpy(bd.window, desc->window, sizeof bd.window);
  bd.pixel = desc ? desc->pixel : 0;
  bd.eye_plane = desc ? desc->eye_plane : 0;
  bd.auto_thickness = desc ? desc->auto_thickness : 0;
  bd.auto_tets = desc ? desc->auto_tets : 0;
  bd.tolerance = desc ? desc->tolerance : 0;
  bd.sink = sink;
  bd.cell_sink = cx.r.on && !(desc && desc->no_centre_cells) ? centre_cell : NULL;
  bd.sink_user = &cx;
  for (size_t b = 0; b < nblocks; ++b) {
    bd.skip = desc && desc->skip ? desc->skip + cx.base : NULL;
    const int s = phx_classify_block(stats, &blocks[b], view, &bd);
    if (s != PHX_OK) return s;
    cx.base += (blocks[b].dims[0] - 1) * (blocks[b].dims[1] - 1) * (blocks[b].dims[2] - 1);
  }
  size_t total = 0;
  for (int t = 0; t < threads; ++t) {
    if (f->thread[t].nomem) return PHX_E_NOMEM;
    total += f->thread[t].n;
    stats->summed_centres += f->thread[t].summed;
    stats->sliver_cells += f->thread[t].slivers;
    stats->sliver_fan_cells += f->thread[t].sliver_fans;
  }
  f->sum_centres += stats->summed_centres;
  /* Auto thickness in no order: each thread's triangles measured per fragment go after
   * its others, so the compositor switches programs twice a thread rather than at every
   * flagged triangle (in order, they must stay where the order puts them). */
  if (desc && desc->auto_thickness && !ranges)
    for (int t = 0; t < threads; ++t) partition_flagged(&f->thread[t]);
  if (ranges) {
    total = 0;
    for (size_t k = 0; k < desc->norder; ++k) total += f->cell_count[desc->order[k]];
  }
  f->built_threads = threads;
  if (!verts) {
    /* Streamed: read in order by phx_frame_next. */
    f->threads = threads;
    f->ranges = ranges;
    f->order = ranges ? desc->order : NULL;
    f->norder = ranges ? desc->norder : 0;
    return (int64_t)total;
  }
  if (total > (size_t)INT64_MAX / 2 ||
      !reserve((void **)&f->out, &f->out_cap, total ? total : 1, sizeof *f->out))
    return PHX_E_NOMEM;
  size_t n = 0;
  if (ranges) {
    for (size_t k = 0; k < desc->norder; ++k) {
      const int64_t g = desc->order[k];
      const size_t c = f->cell_count[g];
      if (!c) continue;
      memcpy(f->out + n, f->thread[f->cell_thread[g]].v + f->cell_first[g], c * sizeof *f->out);
      n += c;
    }
  } else {
    for (int t = 0; t < threads; ++t) {
      if (f->thread[t].n) memcpy(f->out + n, f->thread[t].v, f->thread[t].n * sizeof *f->out);
      n += f->thread[t].n;
    }
  }
  *verts = f->out;
  return (int64_t)n;
}

void phx_frame_rewind(phx_frame *f) {
  if (f) f->at = f->within = 0;
}

const phx_gpu_vertex *phx_frame_next(phx_frame *f, size_t max, size_t *n) {
  *n = 0;
  max -= max % 3;
  if (!f || !max) return NULL;
  if (!f->ranges) {
    /* Thread buffers in turn, straight from where they are. */
    while (f->at < (size_t)f->threads && f->within >= f->thread[f->at].n) ++f->at, f->within = 0;
    if (f->at >= (size_t)f->threads) return NULL;
    const vbuf *b = &f->thread[f->at];
    const size_t take = b->n - f->within < max ? b->n - f->within : max;
    const phx_gpu_vertex *p = b->v + f->within;
    f->within += take;
    *n = take;
    return p;
  }
  /* Cells in order, gathered into the stage; a cell may straddle two chunks (its
   * triangles stay whole: counts and max are multiples of 3). */
  if (!reserve((void **)&f->stage, &f->stage_cap, max, sizeof *f->stage)) return NULL;
  size_t filled = 0;
  while (filled < max && f->at < f->norder) {
    const int64_t g = f->order[f->at];
    const size_t c = f->cell_count[g] - f->within;
    const size_t take = c < max - filled ? c : max - filled;
    if (take)
      memcpy(f->stage + filled, f->thread[f->cell_thread[g]].v + f->cell_first[g] + f->within,
             take * sizeof *f->stage);
    filled += take;
    f->within += take;
    if (f->within == f->cell_count[g]) ++f->at, f->within = 0;
  }
  *n = filled;
  return filled ? f->stage : NULL;
}

static int cmp_id(const void *a, const void *b) {
  const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

int64_t phx_frame_flagged(phx_frame *f, const int64_t **cells) {
  if (!f || !cells) return PHX_E_INVALID;
  *cells = NULL;
  size_t n = 0;
  for (int t = 0; t < f->built_threads; ++t) n += f->thread[t].nflagged;
  if (!reserve((void **)&f->flagged, &f->flagged_cap, n ? n : 1, sizeof *f->flagged))
    return PHX_E_NOMEM;
  size_t at = 0;
  for (int t = 0; t < f->built_threads; ++t) {
    if (!f->thread[t].nflagged) continue; /* (its list may not exist) */
    memcpy(f->flagged + at, f->thread[t].flagged, f->thread[t].nflagged * sizeof *f->flagged);
    at += f->thread[t].nflagged;
  }
  qsort(f->flagged, n, sizeof *f->flagged, cmp_id);
  size_t u = 0; /* the tets of one cell, each flagged: once */
  for (size_t k = 0; k < n; ++k)
    if (u == 0 || f->flagged[k] != f->flagged[u - 1]) f->flagged[u++] = f->flagged[k];
  *cells = f->flagged;
  return (int64_t)u;
}
