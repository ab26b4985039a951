/*
 * fuzz_classify.c - libFuzzer entry for phx_classify_hex + phx_emit_fans (and the tet
 * fallback), which take untrusted numbers. The first byte picks the encoding:
 *  - even: 24 raw doubles (NaN, Inf, subnormals, 1e300 and all);
 *  - odd: 24 signed bytes / 8 on a small lattice, which makes exact ties (edge-on faces,
 *    vertices on edges, coincident corners) common.
 * Bit 1 of the first byte selects a perspective view. Any violated property aborts.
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
  if (size < 1) return 0;
  const uint8_t mode = data[0];
  double xyz[8][3];
  memset(xyz, 0, sizeof xyz);
  if (mode & 1) {
    for (size_t i = 0; i < 24 && i + 1 < size; ++i)
      (&xyz[0][0])[i] = (double)(int8_t)data[i + 1] / 8.0;
  } else {
    const size_t n = size - 1 < sizeof xyz ? size - 1 : sizeof xyz;
    memcpy(xyz, data + 1, n);
  }
  phx_camera_desc cd;
  memset(&cd, 0, sizeof cd);
  cd.position[2] = 40;
  cd.parallel = !(mode & 2);
  phx_view view;
  REQUIRE(phx_view_init(&view, &cd) == PHX_OK);
  double p[8][3];
  const size_t behind = phx_view_project(&p[0][0], &view, &xyz[0][0], 8, 3);

  phx_hex_class c;
  const int kase = phx_classify_hex(&c, (const double(*)[3])p);
  REQUIRE(kase >= 0 && kase < PHX_CASE_COUNT_ && kase == (int)c.kase);
  int finite_in = 1;
  for (int i = 0; i < 24; ++i) finite_in &= isfinite((&xyz[0][0])[i]);
  /* Unusable points (behind the eye, or non-finite in perspective) are zeroed and counted
   * by phx_view_project; callers screen those cells out. */
  if (behind) return 0;
  if (!finite_in) REQUIRE(c.kase == PHX_CASE_DEGENERATE);

  if (phx_case_is_fans(c.kase)) {
    phx_fans f;
    const int tris = phx_emit_fans(&f, &c, (const double(*)[3])p, NULL, &view);
    if (tris >= 0) {
      REQUIRE(tris <= PHX_MAX_FAN_TRIANGLES && f.nvert <= PHX_MAX_FAN_VERTS &&
              f.start[f.nlist] <= PHX_MAX_FAN_INDICES);
      for (int v = 0; v < f.nvert; ++v) {
        REQUIRE(isfinite(f.vert[v].x) && isfinite(f.vert[v].y));
        REQUIRE(!(f.vert[v].front > f.vert[v].back)); /* NaN-free and ordered */
      }
      /* Tiling, where double-precision areas of the checker itself are meaningful. */
      double lo = INFINITY, hi = 0;
      for (int i = 0; i < 24; ++i) {
        const double a = fabs((&p[0][0])[i]);
        if (a > hi) hi = a;
        if (a > 0 && a < lo) lo = a;
      }
      if (hi < 1e60 && lo > 1e-60) {
        phx_rng rng;
        phx_rng_seed(&rng, 1);
        double err;
        REQUIRE(check_tiling(&err, &f, (const double(*)[3])p, 8, 64, &rng));
      }
    }
  }
  uint8_t tets[PHX_MAX_TETS][4];
  const int nt = phx_split_tets(tets, (const double(*)[3])xyz, NULL);
  REQUIRE(nt >= 0 && nt <= PHX_MAX_TETS);
  for (int t = 0; t < nt; ++t) {
    double q[4][3];
    for (int k = 0; k < 4; ++k) {
      REQUIRE(tets[t][k] < 8);
      memcpy(q[k], p[tets[t][k]], sizeof q[k]);
    }
    phx_fans f;
    const int tt = phx_project_tet(&f, (const double(*)[3])q, &view);
    REQUIRE(tt == 0 || tt == 3 || tt == 4);
    for (int v = 0; v < f.nvert; ++v)
      REQUIRE(isfinite(f.vert[v].x) && isfinite(f.vert[v].y) &&
              !(f.vert[v].front > f.vert[v].back));
  }
  return 0;
}
