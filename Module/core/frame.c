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

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_THREADS 256

typedef struct vbuf {
  phx_gpu_vertex *v;
  size_t n, cap;
  int nomem;
} vbuf;

struct phx_frame {
  vbuf thread[MAX_THREADS];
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
};

typedef struct sink_ctx {
  phx_frame *f;
  int64_t base;    /* global index of the block's first cell */
  int perspective; /* store 1 / depth */
  int ranges;      /* record each cell's range */
  const float *point_scalars; /* 8 per global cell, or NULL */
} sink_ctx;

static int reserve(void **p, size_t *cap, size_t need, size_t elem) {
  if (need <= *cap) return 1;
  size_t c = *cap ? *cap : 4096;
  while (c < need) c *= 2;
  void *q = realloc(*p, c * elem);
  if (!q) return 0;
  *p = q;
  *cap = c;
  return 1;
}

static void sink(void *user, int thread, int64_t cell, phx_case kase, const phx_fans *fans) {
  (void)kase;
  const sink_ctx *cx = (const sink_ctx *)user;
  vbuf *b = &cx->f->thread[thread];
  if (b->nomem) return;
  uint8_t tri[PHX_MAX_FAN_TRIANGLES][3];
  const int tris = phx_fans_triangles(tri, fans);
  if (!reserve((void **)&b->v, &b->cap, b->n + 3 * (size_t)tris, sizeof *b->v)) {
    b->nomem = 1;
    return;
  }
  const int64_t g = cx->base + cell;
  const uint32_t id = (uint32_t)g | (fans->tet ? PHX_GPU_TET_BIT : 0u) |
                      (fans->window || fans->exact ? PHX_GPU_EXACT_BIT : 0u);
  /* The scalars at each vertex's entry and exit points, where the fans know them. */
  float sf[PHX_MAX_FAN_VERTS], sb[PHX_MAX_FAN_VERTS];
  if (cx->point_scalars) {
    double s8[8];
    for (int v = 0; v < 8; ++v) s8[v] = cx->point_scalars[8 * g + v];
    for (int v = 0; v < fans->nvert; ++v) {
      sf[v] = (float)phx_fan_vertex_value(&fans->vert[v], 0, s8);
      sb[v] = (float)phx_fan_vertex_value(&fans->vert[v], 1, s8);
    }
  } else {
    for (int v = 0; v < fans->nvert; ++v) sf[v] = sb[v] = NAN;
  }
  for (int k = 0; k < 3 * tris; ++k) {
    phx_gpu_vertex *o = &b->v[b->n + (size_t)k];
    const int vi = tri[k / 3][k % 3];
    const phx_fan_vertex *q = &fans->vert[vi];
    o->x = (float)q->x;
    o->y = (float)q->y;
    /* The front, and the thickness as its own number, in double before rounding to fp32:
     * back - front of two fp32 depths would cancel for thin cells far from the eye. In
     * perspective both are in 1 / depth (linear in the image): w_front, and
     * w_front - w_back = (back - front) / (front back), which is as linear as they are. */
    o->front = (float)(cx->perspective ? 1.0 / q->front : q->front);
    o->thick = (float)(cx->perspective ? (q->back - q->front) / (q->front * q->back)
                                       : q->back - q->front);
    o->cell = id;
    o->sfront = sf[vi];
    o->sback = sb[vi];
  }
  if (cx->ranges) {
    phx_frame *f = cx->f;
    /* The tets of one fallback cell arrive one after another on one thread. */
    if (f->cell_count[g] == 0) {
      f->cell_thread[g] = (uint8_t)thread;
      f->cell_first[g] = b->n;
    }
    f->cell_count[g] = (uint16_t)(f->cell_count[g] + 3 * tris);
  }
  b->n += 3 * (size_t)tris;
}

int phx_frame_create(phx_frame **out) {
  if (!out) return PHX_E_INVALID;
  *out = (phx_frame *)calloc(1, sizeof **out);
  return *out ? PHX_OK : PHX_E_NOMEM;
}

void phx_frame_destroy(phx_frame *f) {
  if (!f) return;
  for (int t = 0; t < MAX_THREADS; ++t) free(f->thread[t].v);
  free(f->out);
  free(f->cell_thread);
  free(f->cell_first);
  free(f->cell_count);
  free(f->stage);
  free(f);
}

int64_t phx_frame_build(const phx_gpu_vertex **verts, phx_stats *stats, phx_frame *f,
                        const phx_block *blocks, size_t nblocks, const phx_view *view,
                        const phx_frame_desc *desc) {
  if (!stats || !f || !view || (!blocks && nblocks)) return PHX_E_INVALID;
  memset(stats, 0, sizeof *stats);
  if (verts) *verts = NULL;
  f->threads = f->ranges = 0;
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
  for (int t = 0; t < threads; ++t) f->thread[t].n = 0, f->thread[t].nomem = 0;
  sink_ctx cx = {f, first, !view->parallel, ranges, desc ? desc->point_scalars : NULL};
  phx_batch_desc bd;
  memset(&bd, 0, sizeof bd);
  bd.threads = threads;
  bd.emit = 1;
  bd.tets = desc ? desc->tets : 0;
  if (desc) memcpy(bd.window, desc->window, sizeof bd.window);
  bd.pixel = desc ? desc->pixel : 0;
  bd.eye_plane = desc ? desc->eye_plane : 0;
  bd.sink = sink;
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
  }
  if (ranges) {
    total = 0;
    for (size_t k = 0; k < desc->norder; ++k) total += f->cell_count[desc->order[k]];
  }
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
