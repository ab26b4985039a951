/* Private helpers shared by the core's .c files. Not installed. */
#ifndef PHX_INTERNAL_H
#define PHX_INTERNAL_H

#include "phx.h"

#include <math.h>

/* The twelve edges of VTK_HEXAHEDRON as (a, b). */
extern const uint8_t phx_hex_edges[12][2];
/* The six faces of VTK_HEXAHEDRON, each a cycle of four vertices. */
extern const uint8_t phx_hex_faces[6][4];

/* The 24 rotations of the cube, as label permutations: rotated label L is vertex rot[r][L]. */
extern const uint8_t (*phx_cube_rotations(void))[8];

/* Exact sign of the full SoS orientation, given the fast xy determinant already failed to
 * decide (predicates.c). */
int phx_orient_sos_slow(const double a[3], const double b[3], const double c[3]);

/*
 * Fast path of phx_orient2d_sos on projected points: the filtered xy determinant decides
 * almost every call, and only ties or near-ties go to exact arithmetic. The error bound is
 * (3 + 16 eps) eps (|l| + |r|) (Shewchuk 1997, ccwerrboundA), rounded up to 3.4e-16.
 */
static inline int phx_sos_sign(const double a[3], const double b[3], const double c[3]) {
  const double l = (a[0] - c[0]) * (b[1] - c[1]);
  const double r = (a[1] - c[1]) * (b[0] - c[0]);
  const double det = l - r;
  const double bound = 3.4e-16 * (fabs(l) + fabs(r));
  if (det > bound) return 1;
  if (det < -bound) return -1;
  return phx_orient_sos_slow(a, b, c);
}

/* Depth of a projected w for a view (parallel: w; perspective: 1 / w). */
static inline double phx_depth_of(const phx_view *view, double w) {
  return view->parallel ? w : 1.0 / w;
}

#endif
