/*
 * tf.c - transfer functions: a scalar to an extinction and an emission (phx_ref.h).
 *
 * The model is VTK's: a colour function C(s) and an opacity function alpha(s), both
 * piecewise linear in s and clamped beyond their end nodes, and an opacity that belongs
 * to a slab of thickness u (vtkVolumeProperty's ScalarOpacityUnitDistance). Then
 *   kappa(s) = -log(1 - alpha(s)) / u,   E(s) = C(s) kappa(s),
 * so a slab of constant s and length l composites as in + (C - in)(1 - (1 - alpha)^(l/u)),
 * the continuous limit of VTK's front-to-back sample compositing.
 */
#include "phx_internal.h"

#include <math.h>

/* alpha is capped here: kappa <= -log(1e-6) / u = 13.8 / u. */
#define PHX_TF_ALPHA_MAX (1.0 - 1e-6)

int phx_tf_check(const phx_tf *tf, char *err, size_t errlen) {
  if (err && errlen) err[0] = 0;
  if (!tf) {
    phx_set_error(err, errlen, "transfer function: none given");
    return PHX_E_INVALID;
  }
  if (!(tf->unit_distance > 0) || !isfinite(tf->unit_distance)) {
    phx_set_error(err, errlen, "transfer function: unit distance %g must be finite and > 0",
                  tf->unit_distance);
    return PHX_E_INVALID;
  }
  const struct {
    const char *name;
    const double *v;
    int n, stride;
  } fn[2] = {{"colour", tf->color, tf->ncolor, 4}, {"opacity", tf->opacity, tf->nopacity, 2}};
  for (int f = 0; f < 2; ++f) {
    if (fn[f].n < 1 || fn[f].n > PHX_TF_MAX_NODES || !fn[f].v) {
      phx_set_error(err, errlen, "transfer function: %s needs 1 to %d nodes, got %d",
                    fn[f].name, PHX_TF_MAX_NODES, fn[f].v ? fn[f].n : 0);
      return PHX_E_INVALID;
    }
    for (int k = 0; k < fn[f].n; ++k) {
      const double *node = fn[f].v + k * fn[f].stride;
      if (!isfinite(node[0]) || (k > 0 && !(node[0] > node[-fn[f].stride]))) {
        phx_set_error(err, errlen,
                      "transfer function: %s node %d is at %g (positions must be finite and "
                      "increasing)",
                      fn[f].name, k, node[0]);
        return PHX_E_INVALID;
      }
      for (int c = 1; c < fn[f].stride; ++c)
        if (!(node[c] >= 0 && node[c] <= 1)) {
          phx_set_error(err, errlen,
                        "transfer function: %s node %d has value %g (must be in [0, 1])",
                        fn[f].name, k, node[c]);
          return PHX_E_INVALID;
        }
    }
  }
  return PHX_OK;
}

/* Piecewise-linear interpolation of column c of n nodes (position in column 0), clamped. */
static double lerp_nodes(const double *v, int n, int stride, int c, double s) {
  if (!(s > v[0])) return v[c]; /* NaN, too: callers validate scalars first */
  if (s >= v[(n - 1) * stride]) return v[(n - 1) * stride + c];
  int lo = 0, hi = n - 1; /* v[lo] <= s < v[hi] */
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    if (v[mid * stride] <= s) lo = mid;
    else hi = mid;
  }
  const double *a = v + lo * stride, *b = v + hi * stride;
  const double f = (s - a[0]) / (b[0] - a[0]);
  return a[c] + f * (b[c] - a[c]);
}

double phx_tf_eval(double rgb[3], const phx_tf *tf, double s) {
  for (int c = 0; c < 3; ++c) rgb[c] = lerp_nodes(tf->color, tf->ncolor, 4, c + 1, s);
  double a = lerp_nodes(tf->opacity, tf->nopacity, 2, 1, s);
  if (a > PHX_TF_ALPHA_MAX) a = PHX_TF_ALPHA_MAX;
  return -log1p(-a) / tf->unit_distance;
}

void phx_tf_table(float *out, int n, const phx_tf *tf, double lo, double hi) {
  for (int k = 0; k < n; ++k) {
    double rgb[3];
    const double kappa = phx_tf_eval(rgb, tf, lo + (hi - lo) * k / (n - 1));
    for (int c = 0; c < 3; ++c) out[4 * k + c] = (float)rgb[c];
    out[4 * k + 3] = (float)kappa;
  }
}

double phx_tf_psi(double tf_, double tb) {
  /* K(u) = tf u + (tb - tf) u^2 / 2 grows on [0, 1] (K' runs from tf to tb >= 0): the
   * integrand is below e^-40 beyond the u where K reaches 40. */
  const double a = tf_, b = 0.5 * (tb - tf_);
  double hi = 1.0;
  if (a + b > 40) {
    double lo = 0;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (a * mid + b * mid * mid > 40) hi = mid;
      else lo = mid;
    }
  }
  const int m = 512;
  const double h = hi / m;
  double sum = 0;
  for (int k = 0; k <= m; ++k) {
    const double u = k * h;
    const double w = k == 0 || k == m ? 1.0 : (k & 1) ? 4.0 : 2.0;
    sum += w * exp(-(a * u + b * u * u));
  }
  return sum * h / 3;
}

void phx_tf_psi_table(float *out, int n) {
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double gf = (double)i / (n - 1), gb = (double)j / (n - 1);
      const double tf_ = gf < 1 ? gf / (1 - gf) : 1e6, tb = gb < 1 ? gb / (1 - gb) : 1e6;
      out[(size_t)j * (size_t)n + (size_t)i] = (float)phx_tf_psi(tf_ < 1e6 ? tf_ : 1e6,
                                                                tb < 1e6 ? tb : 1e6);
    }
}

double phx_tf_max_opacity(const phx_tf *tf, double lo, double hi) {
  /* Piecewise linear: the maximum is at an end of the range or at a node inside it. */
  double m = fmax(lerp_nodes(tf->opacity, tf->nopacity, 2, 1, lo),
                  lerp_nodes(tf->opacity, tf->nopacity, 2, 1, hi));
  for (int k = 0; k < tf->nopacity; ++k)
    if (tf->opacity[2 * k] > lo && tf->opacity[2 * k] < hi) m = fmax(m, tf->opacity[2 * k + 1]);
  return m;
}

void phx_tf_range(double range[2], const phx_tf *tf) {
  range[0] = fmin(tf->color[0], tf->opacity[0]);
  range[1] = fmax(tf->color[4 * (tf->ncolor - 1)], tf->opacity[2 * (tf->nopacity - 1)]);
}
