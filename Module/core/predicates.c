/*
 * predicates.c - robust 2D orientation: a floating-point filter with an exact fallback in
 * expansion arithmetic (Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast
 * Robust Geometric Predicates", 1997, sections 2 and 4), and a symbolic perturbation for
 * ties (Edelsbrunner and Muecke, "Simulation of Simplicity", 1990, applied here as an
 * infinitesimal oblique view).
 *
 * Compile without floating-point contraction: phx_two_sum relies on every operation being
 * rounded exactly once (CMake sets -ffp-contract=off for this file).
 */
#include "phx_internal.h"

#include <math.h>

/*
 * The orientation determinant of a, b, c as an exact expansion of up to 12 components:
 * (bx - ax)(cy - ay) - (by - ay)(cx - ax), expanded into six products so that no
 * subtraction of inputs is rounded.
 */
static int orient_expansion(double e[12], const double a[2], const double b[2],
                            const double c[2]) {
  const double f[6][2] = {{b[0], c[1]},  {-b[0], a[1]}, {-a[0], c[1]},
                          {-b[1], c[0]}, {b[1], a[0]},  {a[1], c[0]}};
  int n = 0;
  for (int i = 0; i < 6; ++i) {
    double hi, lo;
    phx_two_prod(f[i][0], f[i][1], &hi, &lo);
    n = phx_grow_expansion(e, n, lo);
    n = phx_grow_expansion(e, n, hi);
  }
  return n;
}

/* Sum from the smallest component up: within a few ulps of the exact value. */
static double expansion_value(const double *e, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += e[i];
  return s;
}

int phx_orient2d_exact(const double a[2], const double b[2], const double c[2]) {
  double e[12];
  const int n = orient_expansion(e, a, b, c);
  return phx_expansion_sign(e, n);
}

int phx_orient2d(const double a[2], const double b[2], const double c[2]) {
  double det;
  return phx_orient2d_filtered(a, b, c, &det);
}

double phx_orient2d_value(const double a[2], const double b[2], const double c[2]) {
  const double l = (a[0] - c[0]) * (b[1] - c[1]);
  const double r = (a[1] - c[1]) * (b[0] - c[0]);
  const double det = l - r;
  /* The filtered value is within PHX_ORIENT_BOUND (|l| + |r|); accept it when that is below
   * 2^-40 of |det|, else evaluate exactly. */
  if (fabs(det) > 0x1p40 * PHX_ORIENT_BOUND * (fabs(l) + fabs(r))) return det;
  double e[12];
  const int n = orient_expansion(e, a, b, c);
  return expansion_value(e, n);
}

int phx_orient_sos_slow(const double a[3], const double b[3], const double c[3]) {
  /* D0: the plain xy orientation. */
  int s = phx_orient2d_exact(a, b, c);
  if (s) return s;
  /* D1: orientation of the (y, w) shadows; D2: of the (w, x) shadows. */
  const double ay[2] = {a[1], a[2]}, by[2] = {b[1], b[2]}, cy[2] = {c[1], c[2]};
  s = phx_orient2d(ay, by, cy);
  if (s) return s;
  const double aw[2] = {a[2], a[0]}, bw[2] = {b[2], b[0]}, cw[2] = {c[2], c[0]};
  return phx_orient2d(aw, bw, cw);
}

int phx_orient2d_sos(const double a[3], const double b[3], const double c[3]) {
  return phx_sos_sign(a, b, c);
}
