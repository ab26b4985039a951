/*
 * batch.c - whole-grid classification on caller-chosen POSIX threads. A block is split
 * into runs of k-slabs, one per thread; each thread streams through its slabs with two
 * projected k-planes in a ring, so every point is projected once (twice at a thread's
 * boundary plane) and the projected copy stays in cache. Per-thread counts are merged at
 * the end. No allocation happens per cell.
 */
#include "phx_internal.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

void phx_stats_add(phx_stats *sum, const phx_stats *add) {
  for (int i = 0; i < PHX_CASE_COUNT_; ++i) sum->count[i] += add->count[i];
  sum->fan_fallbacks += add->fan_fallbacks;
  sum->tets_emitted += add->tets_emitted;
  sum->triangles += add->triangles;
  sum->nonfinite_cells += add->nonfinite_cells;
  sum->behind_eye_cells += add->behind_eye_cells;
  sum->culled_empty += add->culled_empty;
  sum->culled_frustum += add->culled_frustum;
  sum->subpixel_culled += add->subpixel_culled;
  sum->eye_plane_covers += add->eye_plane_covers;
  sum->tie_cells += add->tie_cells;
  sum->tie_covers += add->tie_covers;
  sum->auto_fans_cells += add->auto_fans_cells;
  sum->auto_exact_cells += add->auto_exact_cells;
  sum->auto_exact_triangles += add->auto_exact_triangles;
  sum->auto_tets_cells += add->auto_tets_cells;
  sum->centre_cells += add->centre_cells;
  sum->summed_centres += add->summed_centres;
  sum->sliver_cells += add->sliver_cells;
  sum->sliver_fan_cells += add->sliver_fan_cells;
}

uint64_t phx_stats_total(const phx_stats *s) {
  uint64_t t = 0;
  for (int i = 0; i < PHX_CASE_COUNT_; ++i) t += s->count[i];
  return t + s->centre_cells;
}

static const int64_t corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                     {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

static int64_t point_index(const phx_block *b, int64_t i, int64_t j, int64_t k) {
  return i + b->dims[0] * (j + b->dims[1] * k);
}

void phx_block_cell(double xyz[8][3], int64_t ids[8], const phx_block *b, int64_t i, int64_t j,
                    int64_t k) {
  for (int v = 0; v < 8; ++v) {
    const int64_t id = point_index(b, i + corner[v][0], j + corner[v][1], k + corner[v][2]);
    if (xyz) memcpy(xyz[v], b->xyz + 3 * id, sizeof xyz[v]);
    if (ids) ids[v] = b->id_offset + id;
  }
}

/* ------------------------------------------------------------ one cell */

/* The world points are only needed, and gathered through the callback, for tets. */
typedef void (*gather_fn)(double xyz[8][3], const void *ctx);

/* Classifies one projected cell and, when asked, builds what a renderer would draw. */
typedef struct emit_to {
  int on;             /* build the fans */
  int tets;           /* every cell as tets */
  int eye_plane;      /* hand cells across a perspective eye's plane over as window covers */
  int auto_on;        /* auto thickness: flag fans beyond tolerance (phx_batch_desc) */
  int auto_tets;      /* ... or draw those cells as tets */
  double tolerance;
  double window[4];   /* the view window (projected), for those covers */
  phx_fans_sink sink; /* and hand them over, when set */
  int (*cell_sink)(void *, int, int64_t, const double (*)[3], const int64_t *);
  void *user;
  int thread;
} emit_to;

/* Hands the sink a cover: the rectangle r (projected x0, x1, y0, y1, widened by 1% a
 * side) as one fan of zero thickness (front = back = 1) flagged window, whose fragments
 * measure their own ray against the cell (PHX_GPU_EXACT_BIT). */
static void emit_cover(phx_stats *st, const emit_to *emit, int64_t cell, const double r[4]) {
  const double mx = 0.01 * (r[1] - r[0]), my = 0.01 * (r[3] - r[2]);
  phx_fans f;
  memset(&f, 0, sizeof f);
  const double xs[4] = {r[0] - mx, r[1] + mx, r[1] + mx, r[0] - mx};
  const double ys[4] = {r[2] - my, r[2] - my, r[3] + my, r[3] + my};
  for (int k = 0; k < 4; ++k) {
    f.vert[k].x = xs[k];
    f.vert[k].y = ys[k];
    f.vert[k].front = f.vert[k].back = 1.0;
    f.index[k] = (uint8_t)k;
  }
  f.nvert = 4;
  f.nlist = 1;
  f.start[0] = 0;
  f.start[1] = 4;
  f.window = 1;
  st->triangles += 2;
  emit->sink(emit->user, emit->thread, cell, PHX_CASE_DEGENERATE, &f);
}

/* The box (x0, x1, y0, y1, projected) of the window that a perspective cell across the
 * eye's plane can cover: the projection of its points' hull in front of the eye. Each
 * side is the extreme of x / d (y / d) over its points in front (d > 0), or unbounded where
 * the hull meets the eye's plane on that side: a segment from a point in front to one
 * behind crossing d = 0 at x > 0 reaches x / d -> +inf, at x < 0 -> -inf; a crossing
 * within a relative 1e-6 of x = 0 is taken as both, so a rounded sign never narrows the
 * box. The hull holds the cell (its faces are triangles or bilinear patches of its
 * points), so no ray outside the box meets it (core.eyeplane). Returns 0 when the box
 * misses the window (no pixel's ray meets the cell). */
static int eye_plane_box(double box[4], const double xyz[8][3], const phx_view *v,
                         const double w[4]) {
  double e[8][3]; /* eye coordinates: right, up, depth */
  for (int k = 0; k < 8; ++k) phx_eye_of(e[k], v, xyz[k]);
  double lo[2] = {HUGE_VAL, HUGE_VAL}, hi[2] = {-HUGE_VAL, -HUGE_VAL};
  for (int k = 0; k < 8; ++k)
    if (e[k][2] > 0)
      for (int a = 0; a < 2; ++a) {
        const double u = e[k][a] / e[k][2];
        lo[a] = u < lo[a] ? u : lo[a];
        hi[a] = u > hi[a] ? u : hi[a];
      }
  /* The hull's section by the eye's plane is the hull of the crossings of every segment
   * from a point in front to one behind (not only the cell's edges: its faces' diagonals,
   * and any chord of the hull, cross there too). */
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) {
      const double *A = e[i], *B = e[j];
      if (!(A[2] > 0) || B[2] > 0) continue;
      const double t = A[2] / (A[2] - B[2]); /* where d = 0 along A -> B */
      for (int a = 0; a < 2; ++a) {
        const double c = A[a] + t * (B[a] - A[a]);
        const double tol = 1e-6 * (fabs(A[a]) + fabs(B[a]) + fabs(A[2]) + fabs(B[2]));
        if (c > -tol) hi[a] = HUGE_VAL;
        if (c < tol) lo[a] = -HUGE_VAL;
      }
    }
  box[0] = lo[0] > w[0] ? lo[0] : w[0];
  box[1] = hi[0] < w[1] ? hi[0] : w[1];
  box[2] = lo[1] > w[2] ? lo[1] : w[2];
  box[3] = hi[1] < w[3] ? hi[1] : w[3];
  return box[0] <= box[1] && box[2] <= box[3];
}

static void process_cell(phx_stats *st, const double p[8][3], gather_fn gather,
                         const void *ctx, const int64_t ids[8], uint8_t bad,
                         const phx_view *view, const emit_to *emit, int64_t cell) {
  phx_hex_class c;
  if (bad) {
    st->count[PHX_CASE_DEGENERATE]++;
    if (bad & 1) st->nonfinite_cells++;
    if (bad & 2) st->behind_eye_cells++;
    /* A finite cell with points on both sides of a perspective eye's plane (bit 4: some
     * point in front) cannot be projected; with eye_plane set it is handed over as two
     * triangles covering the part of the window it can reach (eye_plane_box), of zero
     * thickness, for a renderer that measures each fragment's ray itself (exact
     * thickness). */
    if ((bad & 7) == 6 && emit->on && emit->eye_plane && emit->sink) {
      double xyz[8][3], box[4];
      gather(xyz, ctx);
      if (eye_plane_box(box, (const double(*)[3])xyz, view, emit->window)) {
        st->eye_plane_covers++;
        emit_cover(st, emit, cell, box);
      }
    }
    return;
  }
  /* A cell its renderer draws without the case table (phx_batch_desc.cell_sink). */
  if (emit->cell_sink && emit->cell_sink(emit->user, emit->thread, cell, p, ids)) {
    st->centre_cells++;
    return;
  }
  /* One orientation table serves both classification and emission. */
  phx_edge_table table;
  phx_edge_table_init(&table, p);
  phx_classify_table(&c, &table, p);
  st->count[c.kase]++;
  /* Cells whose fans are measured per fragment (phx_fans.exact), in every mode: a tie in
   * the projection, or a perspective cell stretched along the view (its far points more
   * than PHX_NEAR_RATIO times as deep as its near ones: near the eye's plane, where the
   * projection magnifies). There the fans' interpolated depths lose accuracy (measured:
   * 2e-2 of the optical depth for an eye 0.04 cell widths from a face, looking
   * obliquely), while the exact segment does not; such cells are few, next to the eye. */
  int measure = emit->on && table.ties;
  if (emit->on && !view->parallel) {
    double wlo = p[0][2], whi = p[0][2];
    for (int v = 1; v < 8; ++v) {
      wlo = p[v][2] < wlo ? p[v][2] : wlo;
      whi = p[v][2] > whi ? p[v][2] : whi;
    }
    measure |= whi > PHX_NEAR_RATIO * wlo; /* w = 1 / depth */
    /* An edge seen end-on in perspective (on a line through the eye: its two faces
     * edge-on, its ends rounded apart by the division): even the fans' coverage is
     * unreliable there, so the cell's projected box is drawn as a cover and each
     * fragment's own ray decides whether and how far it crosses the cell. */
    double box[4];
    phx_xy_box(box, p, 8);
    if (emit->sink && phx_cell_edge_end_on(p, box)) {
      st->tie_covers++;
      emit_cover(st, emit, cell, box);
      return;
    }
  }
  if (phx_case_is_fans(c.kase) && (!emit->tets || measure)) {
    if (!emit->on) return;
    phx_fans fans;
    const int tris = phx_emit_table(&fans, &c, &table, p, ids, view);
    if (tris >= 0) {
      fans.exact = (uint8_t)measure;
      /* Auto thickness: the fan triangles whose error bound allows it stay fans, the
       * others are measured per fragment. */
      if (emit->auto_on && !measure) {
        double tb[PHX_MAX_FAN_TRIANGLES] = {0};
        if (phx_fans_error_bound(tb, &fans, p, ids, view->parallel) > emit->tolerance) {
          /* Or the whole cell as its tets, whose faces are its triangle faces. */
          if (emit->auto_tets) {
            st->auto_tets_cells++;
            goto as_tets;
          }
          for (int t = 0; t < PHX_MAX_FAN_TRIANGLES; ++t)
            if (tb[t] > emit->tolerance) {
              fans.exact_tris |= (uint16_t)(1u << t);
              st->auto_exact_triangles++;
            }
          st->auto_exact_cells++;
        } else {
          st->auto_fans_cells++;
        }
      }
      st->triangles += (uint64_t)tris;
      st->tie_cells += (uint64_t)measure;
      if (emit->sink) emit->sink(emit->user, emit->thread, cell, c.kase, &fans);
      return;
    }
    st->fan_fallbacks++;
  }
as_tets:;
  double xyz[8][3];
  gather(xyz, ctx);
  uint8_t tets[PHX_MAX_TETS][4];
  const int nt = phx_split_tets(tets, (const double(*)[3])xyz, ids);
  st->tets_emitted += (uint64_t)nt;
  if (!emit->on) return;
  /* Back to front inside the cell, for data that vary inside it. */
  phx_order_tets(tets, nt, p, view->parallel);
  phx_fans f[PHX_MAX_TETS];
  int tris[PHX_MAX_TETS], ties = 0;
  for (int t = 0; t < nt; ++t) {
    double q[4][3];
    for (int k = 0; k < 4; ++k) memcpy(q[k], p[tets[t][k]], sizeof q[k]);
    tris[t] = phx_project_tet(&f[t], (const double(*)[3])q, view);
    ties |= f[t].exact;
    /* The fans' ends index the tet's vertices: make them the cell's. */
    for (int v = 0; v < f[t].nvert; ++v)
      for (int e = 0; e < 2; ++e)
        for (int k = 0; k < 3; ++k) f[t].vert[v].at_v[e][k] = tets[t][f[t].vert[v].at_v[e][k]];
  }
  /* A tie in a tet's projection (phx_fans.exact): the tets' own depths are unreliable
   * there, and a tet has no exact segment of its own on the GPU, so the whole cell is
   * drawn as its fans, flagged, for the renderer to measure each fragment against the
   * cell (the same triangle faces as its tets on planar cells). */
  if (ties && phx_case_is_fans(c.kase)) {
    phx_fans fans;
    const int n = phx_emit_table(&fans, &c, &table, p, ids, view);
    if (n >= 0) {
      fans.exact = 1;
      st->triangles += (uint64_t)n;
      st->tie_cells++;
      if (emit->sink) emit->sink(emit->user, emit->thread, cell, c.kase, &fans);
      return;
    }
  }
  /* Otherwise (a cell whose own fans fail) the tets are drawn with their fans' depths:
   * a tet has no exact segment of its own, and the cell's would count once per tet. */
  for (int t = 0; t < nt; ++t) {
    f[t].exact = 0;
    st->triangles += (uint64_t)tris[t];
    if (tris[t] > 0 && emit->sink) emit->sink(emit->user, emit->thread, cell, c.kase, &f[t]);
  }
}

/* Projects n points as phx_view_project does, and flags the unusable ones (1: non-finite
 * or, once projected, outside the exact predicates' range; 2: at or behind a perspective
 * eye), so that each point is checked once rather than once per cell. */
static void project_points(double *proj, uint8_t *invalid, const double *xyz, int64_t n,
                           const phx_view *v) {
  for (int64_t i = 0; i < n; ++i) {
    const double *q = xyz + 3 * i;
    double *o = proj + 3 * i;
    double e[3];
    phx_eye_of(e, v, q);
    const double x = e[0], y = e[1], d = e[2];
    uint8_t bad = !(isfinite(q[0]) && isfinite(q[1]) && isfinite(q[2]));
    if (v->parallel) {
      o[0] = x;
      o[1] = y;
      o[2] = d;
    } else {
      bad |= (uint8_t)(!(d > 0) && !bad) << 1;
      o[0] = x / d;
      o[1] = y / d;
      o[2] = 1.0 / d;
    }
    if (!bad && !phx_coords_in_range(o, 3)) bad = 1;
    if (bad) o[0] = o[1] = o[2] = 0;
    invalid[i] = bad;
  }
}

/* ----------------------------------------------------------------- jobs */

typedef struct job {
  const phx_view *view;
  emit_to emit;
  phx_stats stats;
  /* A structured block and this job's k-slabs [k_begin, k_end), with room for two
   * projected planes (3 doubles and a flag per point each), or ... */
  const phx_block *block;
  int64_t k_begin, k_end;
  double *plane[2];
  uint8_t *plane_bad[2];
  /* ... independent cells [cell_begin, cell_end), 8 points each (ids: cell_ids or 0..7). */
  const double *cells;
  const int64_t *cell_ids;
  int64_t cell_begin, cell_end;
  /* Culling (structured blocks). */
  const uint8_t *skip;
  double window[4];
  double pixel;
  double ipixel, extent[2]; /* 1 / pixel; the window's width and height in pixels */
} job;

/* 1 when the cell's projected box (phx_xy_box) lies beyond one side of the window, that
 * is, all its points do. */
static int outside_window(const double box[4], const double w[4]) {
  return box[1] < w[0] || box[0] > w[1] || box[3] < w[2] || box[2] > w[3];
}

/* 1 when no pixel centre lies in [lo, hi] (projected, along one axis), widened by a margin,
 * with centres at origin + (i + 1/2) pixel (ipixel: 1 / pixel; extent: the window's
 * width in pixels). */
static int no_centre_between(double lo, double hi, double origin, double ipixel, double extent) {
  const double u0 = (lo - origin) * ipixel - 0.5, u1 = (hi - origin) * ipixel - 0.5;
  /* The margin, in pixels, covers everything that can move a drawn edge across a centre
   * that the box leaves out:
   *  - vertex snapping: GL asks for at least 4 sub-pixel bits (GL_SUBPIXEL_BITS >= 4),
   *    GPUs and llvmpipe use 8; a vertex moves by less than 1/16 pixel on any of them;
   *  - fp32: the vertices are rounded to float and mapped to the viewport in float,
   *    relative errors of a few 2^-24 of the coordinate and of the viewport (2^-20 here,
   *    which also covers the product by 1 / pixel, within 2^-52 of the quotient);
   *  - covers (edge end-on cells) are drawn over the box widened by 1% a side;
   * and the closed interval keeps a centre on the box's edge, whatever the fill rule.
   * The margin only ever keeps more cells than needed: dropping a cell whose triangles
   * would reach no sample changes no pixel. */
  const double size = u1 - u0, far = (u0 < 0 ? -u0 : u0) + (u1 < 0 ? -u1 : u1) + extent;
  const double m = 1.0 / 16 + 0.011 * size + far * 0x1p-20;
  /* No integer in [u0 - m, u1 + m]: the largest up to u1 + m is below u0 - m. */
  return phx_floor(u1 + m) < u0 - m;
}

/* 1 when the box holds no pixel centre (job.pixel) in x or in y. */
static int between_centres(const double box[4], const job *J) {
  return no_centre_between(box[0], box[1], J->window[0], J->ipixel, J->extent[0]) ||
         no_centre_between(box[2], box[3], J->window[2], J->ipixel, J->extent[1]);
}

static void gather_cell(double xyz[8][3], const void *ctx) {
  memcpy(xyz, ctx, 24 * sizeof(double));
}

typedef struct block_ctx {
  const double *xyz;
  const int64_t *index;
} block_ctx;

static void gather_block(double xyz[8][3], const void *ctx) {
  const block_ctx *c = (const block_ctx *)ctx;
  for (int v = 0; v < 8; ++v) memcpy(xyz[v], c->xyz + 3 * c->index[v], sizeof xyz[v]);
}

static void run_cells(job *J) {
  static const int64_t local[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  for (int64_t cell = J->cell_begin; cell < J->cell_end; ++cell) {
    const double(*xyz)[3] = (const double(*)[3])(J->cells + 24 * cell);
    double p[8][3];
    uint8_t bad[8], any = 0;
    project_points(&p[0][0], bad, &xyz[0][0], 8, J->view);
    for (int v = 0; v < 8; ++v) any |= bad[v];
    const int64_t *ids = J->cell_ids ? J->cell_ids + 8 * cell : local;
    process_cell(&J->stats, (const double(*)[3])p, gather_cell, xyz, ids, any, J->view,
                 &J->emit, cell);
  }
}

static void run_block(job *J) {
  const phx_block *b = J->block;
  const int64_t ni = b->dims[0], nj = b->dims[1], plane_pts = ni * nj;
  /* Vertex v of cell (i, j) sits at offset i + ni * j + dij[v] of plane kz[v] (0 or 1). */
  const int64_t dij[8] = {0, 1, 1 + ni, ni, 0, 1, 1 + ni, ni};
  static const int kz[8] = {0, 0, 0, 0, 1, 1, 1, 1};
  int cur = 0; /* plane[cur] holds k, plane[!cur] holds k + 1 */
  project_points(J->plane[cur], J->plane_bad[cur], b->xyz + 3 * plane_pts * J->k_begin,
                 plane_pts, J->view);
  for (int64_t k = J->k_begin; k < J->k_end; ++k) {
    project_points(J->plane[!cur], J->plane_bad[!cur], b->xyz + 3 * plane_pts * (k + 1),
                   plane_pts, J->view);
    const double *P[2] = {J->plane[cur], J->plane[!cur]};
    const uint8_t *B[2] = {J->plane_bad[cur], J->plane_bad[!cur]};
    for (int64_t j = 0; j + 1 < nj; ++j)
      for (int64_t i = 0; i + 1 < ni; ++i) {
        const int64_t at = i + ni * j, base = at + plane_pts * k;
        const int64_t cell = i + (ni - 1) * (j + (nj - 1) * k);
        if (J->skip && J->skip[cell]) {
          J->stats.culled_empty++;
          continue;
        }
        double p[8][3];
        int64_t ids[8], index[8];
        uint8_t bad = 0;
        for (int v = 0; v < 8; ++v) {
          const int64_t o = at + dij[v];
          memcpy(p[v], P[kz[v]] + 3 * o, sizeof p[v]);
          bad |= B[kz[v]][o];
          if (!(B[kz[v]][o] & 2)) bad |= 4; /* remembered only with bit 2 below */
          index[v] = base + dij[v] + plane_pts * kz[v];
          ids[v] = b->id_offset + index[v];
        }
        if (!(bad & 2)) bad &= (uint8_t)~4u;
        if (!bad && J->window[1] > J->window[0]) {
          double box[4];
          phx_xy_box(box, (const double(*)[3])p, 8);
          if (outside_window(box, J->window)) {
            J->stats.culled_frustum++;
            continue;
          }
          /* The cell's projection lies in the hull of its projected points (a
           * perspective map keeps convex hulls for points in front of the eye), so its
           * box bounds every fragment its fans, tets or cover can make. */
          if (J->pixel > 0 && between_centres(box, J)) {
            J->stats.subpixel_culled++;
            continue;
          }
        }
        const block_ctx ctx = {b->xyz, index};
        process_cell(&J->stats, (const double(*)[3])p, gather_block, &ctx, ids, bad, J->view,
                     &J->emit, cell);
      }
    cur = !cur;
  }
}

static void *run_job(void *arg) {
  job *J = (job *)arg;
  if (J->block) run_block(J);
  else run_cells(J);
  return NULL;
}

/* Runs the jobs (job 0 on the calling thread) and merges their counts into stats. */
static int run_jobs(phx_stats *stats, job *jobs, int threads, const phx_view *view,
                    const phx_batch_desc *desc) {
  pthread_t tid[256];
  int status = PHX_OK, started = 0;
  for (int t = 0; t < threads; ++t) {
    jobs[t].view = view;
    jobs[t].emit.on = desc ? desc->emit : 0;
    jobs[t].emit.sink = desc ? desc->sink : NULL;
    jobs[t].emit.cell_sink = desc && desc->emit && desc->sink ? desc->cell_sink : NULL;
    jobs[t].emit.user = desc ? desc->sink_user : NULL;
    jobs[t].emit.thread = t;
    jobs[t].emit.tets = desc ? desc->tets : 0;
    jobs[t].emit.eye_plane = desc ? desc->eye_plane : 0;
    jobs[t].emit.auto_on = desc ? desc->auto_thickness : 0;
    jobs[t].emit.auto_tets = desc ? desc->auto_tets : 0;
    jobs[t].emit.tolerance = desc ? desc->tolerance : 0;
    if (desc) memcpy(jobs[t].emit.window, desc->window, sizeof jobs[t].emit.window);
    jobs[t].skip = desc ? desc->skip : NULL;
    if (desc) memcpy(jobs[t].window, desc->window, sizeof jobs[t].window);
    jobs[t].pixel = desc ? desc->pixel : 0;
    if (jobs[t].pixel > 0) {
      jobs[t].ipixel = 1 / jobs[t].pixel;
      jobs[t].extent[0] = (jobs[t].window[1] - jobs[t].window[0]) / jobs[t].pixel;
      jobs[t].extent[1] = (jobs[t].window[3] - jobs[t].window[2]) / jobs[t].pixel;
    }
  }
  for (int t = 1; t < threads; ++t) {
    if (pthread_create(&tid[t], NULL, run_job, &jobs[t]) != 0) {
      status = PHX_E_THREAD;
      break;
    }
    ++started;
  }
  if (status == PHX_OK) run_job(&jobs[0]);
  for (int t = 1; t <= started; ++t) pthread_join(tid[t], NULL);
  if (status == PHX_OK)
    for (int t = 0; t < threads; ++t) phx_stats_add(stats, &jobs[t].stats);
  return status;
}

/* Auto thickness needs a tolerance >= 0 (NaN is not). */
static int auto_ok(const phx_batch_desc *desc) {
  return !desc || !desc->auto_thickness || desc->tolerance >= 0;
}

static int thread_count(const phx_batch_desc *desc) {
  const int threads = desc && desc->threads > 0 ? desc->threads : 1;
  return threads > 256 ? 256 : threads;
}

int phx_classify_cells(phx_stats *stats, const double *xyz, const int64_t *ids, size_t count,
                       const phx_view *view, const phx_batch_desc *desc) {
  if (!stats || !view || (!xyz && count) || !auto_ok(desc)) return PHX_E_INVALID;
  const int threads = thread_count(desc);
  job *jobs = (job *)calloc((size_t)threads, sizeof(job));
  if (!jobs) return PHX_E_NOMEM;
  for (int t = 0; t < threads; ++t) {
    jobs[t].cells = xyz;
    jobs[t].cell_ids = ids;
    jobs[t].cell_begin = (int64_t)count * t / threads;
    jobs[t].cell_end = (int64_t)count * (t + 1) / threads;
  }
  const int status = run_jobs(stats, jobs, threads, view, desc);
  free(jobs);
  return status;
}

/* Threads actually used for a block: no more than it has k-slabs. */
static int block_threads(const phx_block *b, const phx_batch_desc *desc) {
  const int64_t slabs = b->dims[2] - 1;
  const int t = thread_count(desc);
  return slabs < t ? (int)(slabs > 0 ? slabs : 1) : t;
}

/* One projected plane: 3 doubles and a flag per point, rounded up to keep the next plane's
 * doubles aligned. */
static size_t plane_bytes(const phx_block *b) {
  const size_t n = (size_t)b->dims[0] * (size_t)b->dims[1] * (3 * sizeof(double) + 1);
  return (n + 63) & ~(size_t)63;
}

size_t phx_block_scratch_bytes(const phx_block *b, const phx_batch_desc *desc) {
  if (!b || b->dims[0] < 1 || b->dims[1] < 1 || b->dims[2] < 1) return 0;
  return 2 * plane_bytes(b) * (size_t)block_threads(b, desc);
}

int phx_classify_block(phx_stats *stats, const phx_block *block, const phx_view *view,
                       const phx_batch_desc *desc) {
  if (!stats || !block || !view || !block->xyz || !auto_ok(desc)) return PHX_E_INVALID;
  for (int a = 0; a < 3; ++a)
    if (block->dims[a] < 1) return PHX_E_INVALID;
  if (block->dims[0] < 2 || block->dims[1] < 2 || block->dims[2] < 2)
    return PHX_OK; /* 2D or 1-thick: no hexahedra */
  const int threads = block_threads(block, desc);
  const size_t need = phx_block_scratch_bytes(block, desc);
  const int own = !(desc && desc->scratch && desc->scratch_bytes >= need);
  char *scratch = own ? (char *)malloc(need) : (char *)desc->scratch;
  job *jobs = (job *)calloc((size_t)threads, sizeof(job));
  int status = PHX_E_NOMEM;
  if (scratch && jobs) {
    const int64_t slabs = block->dims[2] - 1;
    const size_t pts = (size_t)block->dims[0] * (size_t)block->dims[1];
    for (int t = 0; t < threads; ++t) {
      job *J = &jobs[t];
      J->block = block;
      J->k_begin = slabs * t / threads;
      J->k_end = slabs * (t + 1) / threads;
      char *mine = scratch + 2 * plane_bytes(block) * (size_t)t;
      for (int h = 0; h < 2; ++h) {
        J->plane[h] = (double *)(mine + h * plane_bytes(block));
        J->plane_bad[h] = (uint8_t *)(J->plane[h] + 3 * pts);
      }
    }
    status = run_jobs(stats, jobs, threads, view, desc);
  }
  if (own) free(scratch);
  free(jobs);
  return status;
}
