/*
 * batch.c - whole-grid classification: project every point once, then classify (and
 * optionally emit) each cell on caller-chosen POSIX threads, with per-thread counts merged
 * at the end. No allocation happens per cell.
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
}

uint64_t phx_stats_total(const phx_stats *s) {
  uint64_t t = 0;
  for (int i = 0; i < PHX_CASE_COUNT_; ++i) t += s->count[i];
  return t;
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

typedef struct job {
  const phx_block *block;   /* a structured block, or */
  const double *cells;      /* independent cells, 8 points each (ids: cell_ids or local) */
  const int64_t *cell_ids;
  const phx_view *view;
  const double *proj;      /* projected points, 3 per point */
  const uint8_t *invalid;  /* per point: 1 non-finite, 2 behind the eye */
  int64_t cell_begin, cell_end;
  int64_t project_begin, project_end; /* nonempty: this run projects points instead */
  int emit;
  phx_stats stats;
} job;

/* Classifies one gathered cell and, when asked, builds what a renderer would draw. The
 * world points are only needed (and gathered, by the callback) for the tet fallback. */
typedef void (*gather_fn)(double xyz[8][3], const void *ctx);

static void process_cell(phx_stats *st, const double p[8][3], gather_fn gather,
                         const void *ctx, const int64_t ids[8], uint8_t bad,
                         const phx_view *view, int emit) {
  phx_hex_class c;
  if (bad) {
    st->count[PHX_CASE_DEGENERATE]++;
    if (bad & 1) st->nonfinite_cells++;
    if (bad & 2) st->behind_eye_cells++;
    return;
  }
  phx_classify_hex(&c, p);
  st->count[c.kase]++;
  if (phx_case_is_fans(c.kase)) {
    if (!emit) return;
    phx_fans fans;
    const int tris = phx_emit_fans(&fans, &c, p, ids, view);
    if (tris >= 0) {
      st->triangles += (uint64_t)tris;
      return;
    }
    st->fan_fallbacks++;
  }
  double xyz[8][3];
  gather(xyz, ctx);
  uint8_t tets[PHX_MAX_TETS][4];
  const int nt = phx_split_tets(tets, (const double(*)[3])xyz, ids);
  st->tets_emitted += (uint64_t)nt;
  if (!emit) return;
  for (int t = 0; t < nt; ++t) {
    double q[4][3];
    for (int k = 0; k < 4; ++k) memcpy(q[k], p[tets[t][k]], sizeof q[k]);
    phx_fans f;
    st->triangles += (uint64_t)phx_project_tet(&f, q, view);
  }
}

static void gather_cell(double xyz[8][3], const void *ctx) {
  memcpy(xyz, ctx, 24 * sizeof(double));
}

/* Block cells gather their world points through their 8 point indices. */
typedef struct block_ctx {
  const double *xyz;
  const int64_t *index;
} block_ctx;

static void gather_block(double xyz[8][3], const void *ctx) {
  const block_ctx *c = (const block_ctx *)ctx;
  for (int v = 0; v < 8; ++v) memcpy(xyz[v], c->xyz + 3 * c->index[v], sizeof xyz[v]);
}

/* Projects points [begin, end) and flags the unusable ones. */
static void project_points(double *proj, uint8_t *invalid, const double *xyz, int64_t begin,
                           int64_t end, const phx_view *view) {
  for (int64_t i = begin; i < end; ++i) {
    const double *q = xyz + 3 * i;
    invalid[i] = !(isfinite(q[0]) && isfinite(q[1]) && isfinite(q[2]));
    if (invalid[i]) {
      proj[3 * i] = proj[3 * i + 1] = proj[3 * i + 2] = 0;
    } else if (phx_view_project(proj + 3 * i, view, q, 1, 3)) {
      invalid[i] = 2;
    }
  }
}

static void *run_cells(void *arg) {
  job *J = (job *)arg;
  for (int64_t cell = J->cell_begin; cell < J->cell_end; ++cell) {
    const double(*xyz)[3] = (const double(*)[3])(J->cells + 24 * cell);
    double p[8][3];
    uint8_t bad = 0;
    for (int v = 0; v < 8; ++v) {
      if (!(isfinite(xyz[v][0]) && isfinite(xyz[v][1]) && isfinite(xyz[v][2]))) bad |= 1;
      else if (phx_view_project(p[v], J->view, xyz[v], 1, 3)) bad |= 2;
    }
    static const int64_t local[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    const int64_t *ids = J->cell_ids ? J->cell_ids + 8 * cell : local;
    process_cell(&J->stats, (const double(*)[3])p, gather_cell, xyz, ids, bad, J->view,
                 J->emit);
  }
  return NULL;
}

static void *run_job(void *arg) {
  job *J = (job *)arg;
  if (J->cells) return run_cells(arg);
  const phx_block *b = J->block;
  if (J->project_end > J->project_begin) {
    /* Phase 1: this job's share of the points. */
    project_points((double *)J->proj, (uint8_t *)J->invalid, b->xyz, J->project_begin,
                   J->project_end, J->view);
    return NULL;
  }
  const int64_t ni = b->dims[0] - 1, nj = b->dims[1] - 1;
  const int64_t di = 1, dj = b->dims[0], dk = b->dims[0] * b->dims[1];
  const int64_t offs[8] = {0, di, di + dj, dj, dk, di + dk, di + dj + dk, dj + dk};
  for (int64_t cell = J->cell_begin; cell < J->cell_end; ++cell) {
    const int64_t i = cell % ni, j = (cell / ni) % nj, k = cell / (ni * nj);
    const int64_t base = point_index(b, i, j, k);
    double p[8][3];
    int64_t ids[8], index[8];
    uint8_t bad = 0;
    for (int v = 0; v < 8; ++v) {
      const int64_t id = base + offs[v];
      memcpy(p[v], J->proj + 3 * id, sizeof p[v]);
      index[v] = id;
      ids[v] = b->id_offset + id;
      bad |= J->invalid[id];
    }
    const block_ctx ctx = {b->xyz, index};
    process_cell(&J->stats, (const double(*)[3])p, gather_block, &ctx, ids, bad, J->view,
                 J->emit);
  }
  return NULL;
}

/* Splits cells [0, ncells) evenly over the jobs, runs them (job 0 on the calling thread)
 * and merges their counts into stats. */
static int run_jobs(phx_stats *stats, job *jobs, int threads, pthread_t *tid, int64_t ncells,
                    const phx_view *view, const phx_batch_desc *desc) {
  int status = PHX_OK, started = 0;
  for (int t = 0; t < threads; ++t) {
    jobs[t].view = view;
    jobs[t].cell_begin = ncells * t / threads;
    jobs[t].cell_end = ncells * (t + 1) / threads;
    jobs[t].emit = desc ? desc->emit : 0;
  }
  for (int t = 1; t < threads; ++t) {
    if (pthread_create(&tid[t], NULL, run_job, &jobs[t]) != 0) {
      status = PHX_E_THREAD;
      break;
    }
    ++started;
  }
  run_job(&jobs[0]);
  for (int t = 1; t <= started; ++t) pthread_join(tid[t], NULL);
  if (status == PHX_OK)
    for (int t = 0; t < threads; ++t) phx_stats_add(stats, &jobs[t].stats);
  return status;
}

static int thread_count(const phx_batch_desc *desc) {
  const int threads = desc && desc->threads > 0 ? desc->threads : 1;
  return threads > 256 ? 256 : threads;
}

int phx_classify_cells(phx_stats *stats, const double *xyz, const int64_t *ids, size_t count,
                       const phx_view *view, const phx_batch_desc *desc) {
  if (!stats || !view || (!xyz && count)) return PHX_E_INVALID;
  const int threads = thread_count(desc);
  job *jobs = (job *)calloc((size_t)threads, sizeof(job));
  pthread_t *tid = (pthread_t *)calloc((size_t)threads, sizeof(pthread_t));
  int status = PHX_E_NOMEM;
  if (jobs && tid) {
    for (int t = 0; t < threads; ++t) {
      jobs[t].cells = xyz;
      jobs[t].cell_ids = ids;
    }
    status = run_jobs(stats, jobs, threads, tid, (int64_t)count, view, desc);
  }
  free(jobs);
  free(tid);
  return status;
}

int phx_classify_block(phx_stats *stats, const phx_block *block, const phx_view *view,
                       const phx_batch_desc *desc) {
  if (!stats || !block || !view || !block->xyz) return PHX_E_INVALID;
  for (int a = 0; a < 3; ++a)
    if (block->dims[a] < 1) return PHX_E_INVALID;
  const int64_t npts = block->dims[0] * block->dims[1] * block->dims[2];
  const int64_t ncells =
      (block->dims[0] - 1) * (block->dims[1] - 1) * (block->dims[2] - 1);
  if (ncells <= 0) return PHX_OK; /* 2D or 1-thick: no hexahedra */
  const int threads = thread_count(desc);

  double *proj = (double *)malloc((size_t)npts * 3 * sizeof(double));
  uint8_t *invalid = (uint8_t *)malloc((size_t)npts);
  job *jobs = (job *)calloc((size_t)threads, sizeof(job));
  pthread_t *tid = (pthread_t *)calloc((size_t)threads, sizeof(pthread_t));
  int status = PHX_OK;
  if (!proj || !invalid || !jobs || !tid) {
    status = PHX_E_NOMEM;
    goto done;
  }
  for (int t = 0; t < threads; ++t) {
    jobs[t].block = block;
    jobs[t].proj = proj;
    jobs[t].invalid = invalid;
    jobs[t].project_begin = npts * t / threads;
    jobs[t].project_end = npts * (t + 1) / threads;
  }
  /* Phase 1 projects each point once; phase 2 classifies the cells. */
  phx_stats none;
  memset(&none, 0, sizeof none);
  status = run_jobs(&none, jobs, threads, tid, 0, view, desc);
  for (int t = 0; t < threads; ++t) jobs[t].project_begin = jobs[t].project_end = 0;
  if (status == PHX_OK) status = run_jobs(stats, jobs, threads, tid, ncells, view, desc);
done:
  free(proj);
  free(invalid);
  free(jobs);
  free(tid);
  return status;
}
