/* kd.c - regions for distributed rendering: a kd-tree that cuts a box into convex boxes
 * holding equal shares of a set of points (phx_kd_regions). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "phx.h"

/* Lexicographic order of (x, y, z): a total order, so that every rank that sorts the same
 * points gets the same planes whatever qsort does with ties. */
static int lexicographic(const void *pa, const void *pb) {
  const double *a = (const double *)pa, *b = (const double *)pb;
  for (int k = 0; k < 3; ++k) {
    if (a[k] < b[k]) return -1;
    if (a[k] > b[k]) return 1;
  }
  return 0;
}

/* Rotates each point's coordinates left by r (r = axis: the axis first; 3 - axis back). */
static void rotate(double *pts, size_t n, int r) {
  if (r % 3 == 0) return;
  for (size_t i = 0; i < n; ++i) {
    double *p = pts + 3 * i, q[3];
    for (int k = 0; k < 3; ++k) q[k] = p[(k + r) % 3];
    memcpy(p, q, sizeof q);
  }
}

/* Sorts the points along axis (ties by the next axes, cyclically). */
static void sort_along(double *pts, size_t n, int axis) {
  rotate(pts, n, axis);
  qsort(pts, n, 3 * sizeof(double), lexicographic);
  rotate(pts, n, 3 - axis);
}

static void split(double *boxes, double *pts, size_t n, int parts, const double box[6]) {
  if (parts == 1) {
    memcpy(boxes, box, 6 * sizeof(double));
    return;
  }
  /* Cut the longest side, so the regions stay compact (their boundaries small: the halo). */
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (box[2 * a + 1] - box[2 * a] > box[2 * axis + 1] - box[2 * axis]) axis = a;
  const int low = parts / 2;
  /* The low side holds low / parts of the points: the plane lies halfway between the last
   * point below and the first above (the box's fraction where there are none). */
  const size_t at = (size_t)((double)n * low / parts);
  const double lo = box[2 * axis], hi = box[2 * axis + 1];
  double plane = lo + (hi - lo) * low / parts;
  if (n > 0) {
    sort_along(pts, n, axis);
    if (at == 0) plane = pts[axis];
    else if (at >= n) plane = pts[3 * (n - 1) + axis];
    else plane = 0.5 * (pts[3 * (at - 1) + axis] + pts[3 * at + axis]);
  }
  /* A plane on the box's side would leave an empty, flat region. */
  if (!(plane > lo && plane < hi)) plane = lo + (hi - lo) * low / parts;
  double sub[6];
  memcpy(sub, box, sizeof sub);
  sub[2 * axis + 1] = plane;
  split(boxes, pts, at, low, sub);
  memcpy(sub, box, sizeof sub);
  sub[2 * axis] = plane;
  split(boxes + 6 * low, pts + 3 * at, n - at, parts - low, sub);
}

int phx_kd_regions(double *boxes, double *points, size_t npoints, int parts, const double box[6]) {
  if (!boxes || (npoints && !points) || parts < 1 || parts > (1 << 20) || !box) return PHX_E_INVALID;
  for (int a = 0; a < 3; ++a)
    if (!(box[2 * a] < box[2 * a + 1]) || !isfinite(box[2 * a]) || !isfinite(box[2 * a + 1]))
      return PHX_E_INVALID;
  for (size_t k = 0; k < 3 * npoints; ++k)
    if (!isfinite(points[k])) return PHX_E_INVALID;
  split(boxes, points, npoints, parts, box);
  return PHX_OK;
}
