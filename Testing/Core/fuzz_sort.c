/*
 * fuzz_sort.c - libFuzzer entry for the visibility order (phx_sort_blocks, every mode)
 * and the GPU frame (phx_frame_build, with and without an order), which take untrusted
 * grids. Byte 0: mode bits (1: perspective view; 2: lattice coordinates, else raw doubles;
 * 4: two blocks sharing a face; 8: tets mode for the frame; 16: two sort threads, else one:
 * threads cost a start per call, so most inputs run without them). Bytes 1-3: dims - 2 (0..3,
 * so 2..5 points per axis). The rest fills the coordinates: signed bytes / 4 on a lattice
 * (exact ties, coincident points, folded and edge-on faces) or raw doubles (NaN, Inf,
 * 1e300). Properties, any violation aborts: each call returns the cell count or a clean
 * error; an order holds every cell exactly once; the frame's vertices are a multiple of 3,
 * name only existing cells and, with an order, keep the cells in that order.
 */
#include "check.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define REQUIRE(c)                                                                          \
  do {                                                                                      \
    if (!(c)) abort();                                                                      \
  } while (0)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 4) return 0;
  const uint8_t mode = data[0];
  int64_t dims[3];
  for (int a = 0; a < 3; ++a) dims[a] = 2 + (data[1 + a] & 3);
  const int64_t np = dims[0] * dims[1] * dims[2];
  const int two = (mode & 4) != 0;
  /* Block 1 (with two) is block 0 shifted by its extent along i, sharing the i = max face. */
  double *xyz = calloc((size_t)np * 3 * 2, sizeof *xyz);
  if (!xyz) return 0;
  size_t at = 4;
  for (int64_t p = 0; p < np; ++p) {
    const int64_t i = p % dims[0], j = (p / dims[0]) % dims[1], k = p / (dims[0] * dims[1]);
    const double base[3] = {(double)i, (double)j, (double)k};
    for (int a = 0; a < 3; ++a) {
      double v = base[a];
      if (mode & 2) {
        if (at < size) v += (double)(int8_t)data[at++] / 4.0;
      } else if (at + 8 <= size) {
        memcpy(&v, data + at, 8);
        at += 8;
      }
      xyz[3 * p + a] = v;
    }
  }
  for (int64_t p = 0; p < np && two; ++p) {
    const int64_t i = p % dims[0];
    const int64_t src = (dims[0] - 1) + dims[0] * (p / dims[0]); /* the shared i-plane */
    for (int a = 0; a < 3; ++a)
      xyz[3 * (np + p) + a] = i == 0 ? xyz[3 * src + a] : xyz[3 * p + a] + (a == 0 ? dims[0] - 1 : 0);
  }
  phx_block blocks[2];
  for (int b = 0; b < 2; ++b) {
    blocks[b].xyz = xyz + 3 * np * b;
    memcpy(blocks[b].dims, dims, sizeof dims);
    blocks[b].id_offset = np * b;
  }
  const size_t nb = two ? 2 : 1;
  const int64_t cells1 = (dims[0] - 1) * (dims[1] - 1) * (dims[2] - 1), ncells = cells1 * (int64_t)nb;
  phx_camera_desc cd;
  memset(&cd, 0, sizeof cd);
  const double pos[3] = {-2.5, 1.7, -3.1}, at3[3] = {1.5, 1.2, 1.1};
  memcpy(cd.position, pos, sizeof pos);
  memcpy(cd.focal_point, at3, sizeof at3);
  cd.view_up[1] = 1;
  cd.parallel = !(mode & 1);
  if (cd.parallel) cd.parallel_scale = 4;
  else cd.view_angle = 50;
  phx_view view;
  REQUIRE(phx_view_init(&view, &cd) == PHX_OK);
  int64_t *order = malloc((size_t)ncells * sizeof *order);
  int64_t *layers = malloc((size_t)ncells * sizeof *layers);
  uint8_t *seen = malloc((size_t)ncells);
  REQUIRE(order && layers && seen);
  const phx_sort_mode modes[4] = {PHX_SORT_NONE, PHX_SORT_CENTROID, PHX_SORT_MPVO,
                                  PHX_SORT_EXACT};
  for (int m = 0; m < 4; ++m) {
    phx_sort_desc sd;
    memset(&sd, 0, sizeof sd);
    sd.mode = modes[m];
    sd.threads = 1 + ((mode >> 4) & 1);
    /* A small A-buffer: its raster dominates a run, and 12x8 pixels still give
     * exterior faces that share, miss and straddle pixel centres. */
    sd.abuffer_width = 12;
    sd.abuffer_height = 8;
    phx_sort_stats st;
    const int n = phx_sort_blocks(order, (size_t)ncells, layers, (size_t)ncells, &st, blocks, nb,
                                  &view, &sd);
    REQUIRE(n == ncells || n == PHX_E_INVALID);
    if (n != ncells) continue;
    memset(seen, 0, (size_t)ncells);
    for (int64_t c = 0; c < ncells; ++c) {
      REQUIRE(order[c] >= 0 && order[c] < ncells && !seen[order[c]]);
      seen[order[c]] = 1;
    }
    if (m < 2) continue;
    /* The frame in that order: vertices name existing cells, cells keep the order. */
    phx_frame *fr = NULL;
    REQUIRE(phx_frame_create(&fr) == PHX_OK);
    phx_frame_desc fd;
    memset(&fd, 0, sizeof fd);
    fd.threads = 1;
    fd.tets = (mode & 8) != 0;
    fd.order = order;
    fd.norder = (size_t)ncells;
    fd.eye_plane = 1;
    fd.window[0] = -4;
    fd.window[1] = 4;
    fd.window[2] = -4;
    fd.window[3] = 4;
    const phx_gpu_vertex *v = NULL;
    phx_stats fs;
    const int64_t nv = phx_frame_build(&v, &fs, fr, blocks, nb, &view, &fd);
    REQUIRE(nv >= 0 && nv % 3 == 0);
    int64_t *rank = malloc((size_t)ncells * sizeof *rank);
    REQUIRE(rank);
    for (int64_t c = 0; c < ncells; ++c) rank[order[c]] = c;
    int64_t last = -1;
    for (int64_t k = 0; k < nv; ++k) {
      const int64_t c = (int64_t)(v[k].cell & PHX_GPU_CELL_MASK);
      REQUIRE(c < ncells && rank[c] >= last);
      last = rank[c];
    }
    free(rank);
    phx_frame_destroy(fr);
  }
  free(order);
  free(layers);
  free(seen);
  free(xyz);
  return 0;
}
