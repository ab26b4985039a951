/*
 * bench_ref.c - times the CPU reference ray caster on a built-in grid, for both face models
 * and both quantities, in an oblique parallel and perspective view:
 *   bench_ref [SPEC] [SIZE] [THREADS]    (defaults: gen:random?n=35 256 2)
 * gen:random?n=35 has 42,875 cells, about the combustor's 43,008.
 */
#include "phx.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv) {
  const char *spec = argc > 1 ? argv[1] : "gen:random?n=35";
  const int size = argc > 2 ? atoi(argv[2]) : 256, threads = argc > 3 ? atoi(argv[3]) : 2;
  if (size < 1 || threads < 1) {
    fprintf(stderr, "usage: bench_ref [SPEC] [SIZE] [THREADS]\n");
    return 2;
  }
  phx_gen_grid g;
  char err[200];
  if (phx_gen_parse(&g, err, sizeof err, spec) != PHX_OK) {
    fprintf(stderr, "bench_ref: %s\n", err);
    return 2;
  }
  const phx_raycast_block rb = {g.block, g.kappa, g.emission, NULL, 0};
  phx_raycast_scene *scene = NULL;
  if (phx_raycast_scene_create(&scene, err, sizeof err, &rb, 1, g.nbands) != PHX_OK) {
    fprintf(stderr, "bench_ref: %s\n", err);
    phx_gen_free(&g);
    return 2;
  }
  double b[6] = {1e300, -1e300, 1e300, -1e300, 1e300, -1e300};
  for (int64_t p = 0; p < g.npoints; ++p)
    for (int a = 0; a < 3; ++a) {
      const double x = g.xyz[3 * p + a];
      if (x < b[2 * a]) b[2 * a] = x;
      if (x > b[2 * a + 1]) b[2 * a + 1] = x;
    }
  const size_t count = (size_t)size * (size_t)size * (size_t)g.nbands;
  double *image = (double *)malloc(count * sizeof(double));
  int status = image ? 0 : 1;
  for (int persp = 0; persp < 2 && !status; ++persp) {
    phx_camera_desc cd;
    memset(&cd, 0, sizeof cd);
    phx_camera_reset(&cd, b, !persp);
    /* ResetCamera's distance, from an oblique direction. */
    const double dist = cd.position[2] - cd.focal_point[2], dir[3] = {0.36, 0.48, 0.8};
    for (int a = 0; a < 3; ++a) cd.position[a] = cd.focal_point[a] + dist * dir[a];
    phx_view view;
    if (phx_view_init(&view, &cd) != PHX_OK) status = 1;
    for (int m = 0; m < 2 && !status; ++m)
      for (int q = 0; q < 2 && !status; ++q) {
        const phx_raycast_desc d = {.width = size,
                                    .height = size,
                                    .face_model = (phx_face_model)m,
                                    .quantity = (phx_raycast_quantity)q,
                                    .threads = threads};
        phx_raycast_stats st;
        if (phx_raycast_image(image, count, &st, scene, &view, &d) < 0) {
          status = 1;
          break;
        }
        printf("%s %dx%d %-11s %-9s %-13s threads %d: %.3f s, %llu segments, %llu broken "
               "walks\n",
               spec, size, size, persp ? "perspective" : "parallel", m ? "triangles" : "bilinear",
               q ? "radiance" : "optical-depth", threads, st.seconds,
               (unsigned long long)st.segments, (unsigned long long)st.broken_walks);
      }
  }
  free(image);
  phx_raycast_scene_destroy(scene);
  phx_gen_free(&g);
  return status;
}
