/*
 * bench_sort.c - visibility-order throughput, every mode side by side in one run:
 *   bench_sort [REPEAT]    (default 5: the best of 5 runs per line)
 * On gen:random grids (sigma 0.05) of 10^5 (n = 46: 97,336 cells) and 10^6 (n = 100)
 * cells, in an oblique perspective view, for 1 and 2 threads: NONE, CENTROID, MPVO and
 * EXACT (MPVO plus the exterior-face A-buffer at 512 x 512; the difference is the
 * A-buffer's cost) (phx_sort_block), with caller scratch (as a renderer sorting every frame
 * would).
 * Prints cells per second. Timing only: nothing is asserted.
 */
#include "phx.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv) {
  const int repeat = argc > 1 ? atoi(argv[1]) : 5;
  if (repeat < 1) {
    fprintf(stderr, "usage: bench_sort [REPEAT]\n");
    return 2;
  }
  const char *specs[2] = {"gen:random?n=46&sigma=0.05", "gen:random?n=100&sigma=0.05"};
  const phx_sort_mode modes[4] = {PHX_SORT_NONE, PHX_SORT_CENTROID, PHX_SORT_MPVO,
                                  PHX_SORT_EXACT};
  const char *names[4] = {"none", "centroid", "mpvo", "exact"};
  for (int s = 0; s < 2; ++s) {
    phx_gen_grid g;
    char err[200];
    if (phx_gen_parse(&g, err, sizeof err, specs[s]) != PHX_OK) {
      fprintf(stderr, "bench_sort: %s\n", err);
      return 2;
    }
    phx_camera_desc cd;
    memset(&cd, 0, sizeof cd);
    const double pos[3] = {2.6, 1.9, 3.1}, at[3] = {0.5, 0.5, 0.5};
    memcpy(cd.position, pos, sizeof pos);
    memcpy(cd.focal_point, at, sizeof at);
    cd.view_up[1] = 1;
    cd.view_angle = 30;
    phx_view v;
    phx_view_init(&v, &cd);
    int64_t *order = malloc((size_t)g.ncells * sizeof *order);
    for (int t = 1; t <= 2; ++t)
      for (int m = 0; m < 4; ++m) {
        phx_sort_desc sd;
        memset(&sd, 0, sizeof sd);
        sd.mode = modes[m];
        sd.threads = t;
        sd.abuffer_width = sd.abuffer_height = 512;
        sd.scratch_bytes = phx_sort_scratch_bytes(&g.block, &sd);
        sd.scratch = malloc(sd.scratch_bytes ? sd.scratch_bytes : 1);
        double best = 1e300;
        phx_sort_stats st;
        memset(&st, 0, sizeof st);
        for (int r = 0; r < repeat; ++r) {
          const int n = phx_sort_block(order, (size_t)g.ncells, NULL, 0, &st, &g.block, &v, &sd);
          if (n != (int)g.ncells) {
            fprintf(stderr, "bench_sort: %s failed (%d)\n", names[m], n);
            return 1;
          }
          if (st.seconds < best) best = st.seconds;
        }
        printf("%-30s %9lld cells  %d thread%s  %-8s %8.3f ms  %7.1f M cells/s  (cycles "
               "broken %lld)\n",
               specs[s], (long long)g.ncells, t, t > 1 ? "s" : " ", names[m], 1e3 * best,
               1e-6 * (double)g.ncells / best, (long long)st.cycles_broken);
        free(sd.scratch);
      }
    free(order);
    phx_gen_free(&g);
  }
  return 0;
}
