/*
 * view.c - the camera: vtkCamera's position / focal point / view-up model, and the
 * projection into the core's (x, y, w) coordinates (phx.h). ResetCamera follows
 * vtkRenderer::ResetCamera: fit the bounding sphere for a 30-degree view angle.
 */
#include "phx_internal.h"

static double dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(double out[3], const double a[3], const double b[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

static int normalize3(double v[3]) {
  const double n = sqrt(dot3(v, v));
  if (!(n > 0) || !isfinite(n)) return 0;
  v[0] /= n;
  v[1] /= n;
  v[2] /= n;
  return 1;
}

int phx_view_init(phx_view *view, const phx_camera_desc *d) {
  if (!view || !d) return PHX_E_INVALID;
  for (int i = 0; i < 3; ++i)
    if (!isfinite(d->position[i]) || !isfinite(d->focal_point[i]) || !isfinite(d->view_up[i]))
      return PHX_E_INVALID;
  double f[3] = {d->focal_point[0] - d->position[0], d->focal_point[1] - d->position[1],
                 d->focal_point[2] - d->position[2]};
  if (!normalize3(f)) return PHX_E_INVALID;
  double up[3] = {d->view_up[0], d->view_up[1], d->view_up[2]};
  if (up[0] == 0 && up[1] == 0 && up[2] == 0) up[1] = 1;
  double r[3];
  cross3(r, f, up);
  if (!normalize3(r)) return PHX_E_INVALID;
  double u[3];
  cross3(u, r, f);
  if (!normalize3(u)) return PHX_E_INVALID;
  for (int i = 0; i < 3; ++i) {
    view->eye[i] = d->position[i];
    view->right[i] = r[i];
    view->up[i] = u[i];
    view->forward[i] = f[i];
  }
  view->parallel = d->parallel != 0;
  view->parallel_scale = d->parallel_scale > 0 ? d->parallel_scale : 1.0;
  const double angle = d->view_angle > 0 ? d->view_angle : 30.0;
  if (!(angle < 180.0) || !isfinite(view->parallel_scale)) return PHX_E_INVALID;
  view->tan_half_angle = tan(angle * 0.5 * 3.14159265358979323846 / 180.0);
  return PHX_OK;
}

size_t phx_view_project(double *out, const phx_view *v, const double *world, size_t count,
                        size_t stride) {
  size_t bad = 0;
  if (stride == 0) stride = 3;
  for (size_t i = 0; i < count; ++i) {
    const double *p = world + i * stride;
    double e[3];
    phx_eye_of(e, v, p);
    const double x = e[0], y = e[1], d = e[2];
    double *o = out + 3 * i;
    if (v->parallel) {
      o[0] = x;
      o[1] = y;
      o[2] = d;
    } else if (d > 0) {
      o[0] = x / d;
      o[1] = y / d;
      o[2] = 1.0 / d;
    } else {
      o[0] = o[1] = o[2] = 0;
      ++bad;
    }
  }
  return bad;
}

double phx_view_depth(const phx_view *view, double w) { return phx_depth_of(view, w); }

double phx_ray_scale(const phx_view *view, double x, double y) {
  return view->parallel ? 1.0 : sqrt(1.0 + x * x + y * y);
}

void phx_camera_reset(phx_camera_desc *desc, const double b[6], int parallel) {
  const double c[3] = {0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5])};
  const double w[3] = {b[1] - b[0], b[3] - b[2], b[5] - b[4]};
  double radius = 0.5 * sqrt(dot3(w, w));
  if (!(radius > 0)) radius = 0.5;
  const double angle = 30.0;
  const double dist = radius / sin(angle * 0.5 * 3.14159265358979323846 / 180.0);
  for (int i = 0; i < 3; ++i) {
    desc->focal_point[i] = c[i];
    desc->position[i] = c[i];
    desc->view_up[i] = i == 1 ? 1.0 : 0.0;
  }
  desc->position[2] = c[2] + dist;
  desc->parallel = parallel != 0;
  desc->parallel_scale = radius;
  desc->view_angle = angle;
}
