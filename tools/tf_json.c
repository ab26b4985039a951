/* tf_json.c - transfer functions from ParaView colour-map preset JSON (tf_json.h). */
#include "tf_json.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

static int fail(char *err, size_t errlen, const char *path, const char *what) {
  snprintf(err, errlen, "--tf %s: %s", path, what);
  return -1;
}

/* A numeric array of a multiple of `group` values into a malloc'd copy. */
static double *numbers(int *count, const cJSON *arr, int group) {
  const int n = cJSON_GetArraySize(arr);
  if (n < group || n % group) return NULL;
  double *v = (double *)malloc((size_t)n * sizeof *v);
  if (!v) return NULL;
  int k = 0;
  for (const cJSON *e = arr->child; e; e = e->next, ++k) {
    if (!cJSON_IsNumber(e)) {
      free(v);
      return NULL;
    }
    v[k] = e->valuedouble;
  }
  *count = n / group;
  return v;
}

int cli_tf_read(cli_tf *out, const char *path, char *err, size_t errlen) {
  memset(out, 0, sizeof *out);
  FILE *f = fopen(path, "rb");
  if (!f) return fail(err, errlen, path, "cannot open the file");
  char *text = NULL;
  size_t len = 0, cap = 0;
  for (;;) {
    if (len + 4096 + 1 > cap) {
      cap = 2 * cap + 8192;
      char *t = (char *)realloc(text, cap);
      if (!t) break;
      text = t;
    }
    const size_t got = fread(text + len, 1, 4096, f);
    len += got;
    if (got < 4096) break;
  }
  fclose(f);
  if (!text || len > (64u << 20)) {
    free(text);
    return fail(err, errlen, path, "cannot read the file (or it is over 64 MiB)");
  }
  text[len] = '\0';
  cJSON *root = cJSON_Parse(text);
  if (!root) {
    const char *at = cJSON_GetErrorPtr();
    char msg[160];
    snprintf(msg, sizeof msg, "not valid JSON (at byte %ld)", at ? (long)(at - text) : -1L);
    free(text);
    return fail(err, errlen, path, msg);
  }
  free(text);
  const cJSON *obj = cJSON_IsArray(root) ? cJSON_GetArrayItem(root, 0) : root;
  int status = 0;
  if (!cJSON_IsObject(obj)) {
    status = fail(err, errlen, path, "wants a preset object or a list of them");
    goto done;
  }
  const cJSON *name = cJSON_GetObjectItemCaseSensitive(obj, "Name");
  snprintf(out->name, sizeof out->name, "%s", cJSON_IsString(name) ? name->valuestring : "");
  const cJSON *rgb = cJSON_GetObjectItemCaseSensitive(obj, "RGBPoints");
  if (!cJSON_IsArray(rgb) || !(out->color = numbers(&out->tf.ncolor, rgb, 4))) {
    status = fail(err, errlen, path, "RGBPoints must be a list of numbers x, r, g, b, ...");
    goto done;
  }
  const cJSON *pts = cJSON_GetObjectItemCaseSensitive(obj, "Points");
  if (pts) {
    int n4 = 0;
    double *raw = cJSON_IsArray(pts) ? numbers(&n4, pts, 4) : NULL;
    if (!raw) {
      status = fail(err, errlen, path,
                    "Points must be a list of numbers x, alpha, midpoint, sharpness, ...");
      goto done;
    }
    for (int k = 0; k < n4; ++k)
      if (raw[4 * k + 2] != 0.5 || raw[4 * k + 3] != 0) {
        char msg[200];
        snprintf(msg, sizeof msg,
                 "Points node %d has midpoint %g and sharpness %g (only 0.5 and 0, linear "
                 "segments, are supported)",
                 k, raw[4 * k + 2], raw[4 * k + 3]);
        free(raw);
        status = fail(err, errlen, path, msg);
        goto done;
      }
    out->opacity = (double *)malloc((size_t)n4 * 2 * sizeof(double));
    if (!out->opacity) {
      free(raw);
      status = fail(err, errlen, path, "out of memory");
      goto done;
    }
    for (int k = 0; k < n4; ++k) {
      out->opacity[2 * k] = raw[4 * k];
      out->opacity[2 * k + 1] = raw[4 * k + 1];
    }
    out->tf.nopacity = n4;
    free(raw);
  } else {
    out->opacity = (double *)malloc(4 * sizeof(double));
    if (!out->opacity) {
      status = fail(err, errlen, path, "out of memory");
      goto done;
    }
    const double lo = out->color[0], hi = out->color[4 * (out->tf.ncolor - 1)];
    out->opacity[0] = lo;
    out->opacity[1] = 0;
    out->opacity[2] = hi > lo ? hi : lo + 1;
    out->opacity[3] = 1;
    out->tf.nopacity = 2;
  }
  const cJSON *space = cJSON_GetObjectItemCaseSensitive(obj, "ColorSpace");
  if (cJSON_IsString(space) && strcmp(space->valuestring, "RGB"))
    fprintf(stderr, "phx: warning: --tf %s: ColorSpace %s is interpolated in RGB here\n", path,
            space->valuestring);
  const cJSON *unit = cJSON_GetObjectItemCaseSensitive(obj, "ScalarOpacityUnitDistance");
  out->tf.unit_distance = 1;
  if (unit) {
    if (!cJSON_IsNumber(unit) || !(unit->valuedouble > 0)) {
      status = fail(err, errlen, path, "ScalarOpacityUnitDistance must be a number > 0");
      goto done;
    }
    out->tf.unit_distance = unit->valuedouble;
    out->has_unit_distance = 1;
  }
  out->tf.color = out->color;
  out->tf.opacity = out->opacity;
  char msg[200];
  if (phx_tf_check(&out->tf, msg, sizeof msg) != PHX_OK) status = fail(err, errlen, path, msg);
done:
  cJSON_Delete(root);
  if (status) cli_tf_free(out);
  return status;
}

int cli_tf_default(cli_tf *out) {
  static const double cool_to_warm[12] = {0,   0.23137254902, 0.298039215686, 0.752941176471,
                                          0.5, 0.865,         0.865,          0.865,
                                          1,   0.705882352941, 0.0156862745098, 0.149019607843};
  static const double ramp[4] = {0, 0, 1, 1};
  memset(out, 0, sizeof *out);
  out->color = (double *)malloc(sizeof cool_to_warm);
  out->opacity = (double *)malloc(sizeof ramp);
  if (!out->color || !out->opacity) {
    cli_tf_free(out);
    return -1;
  }
  memcpy(out->color, cool_to_warm, sizeof cool_to_warm);
  memcpy(out->opacity, ramp, sizeof ramp);
  out->tf.color = out->color;
  out->tf.opacity = out->opacity;
  out->tf.ncolor = 3;
  out->tf.nopacity = 2;
  out->tf.unit_distance = 1;
  snprintf(out->name, sizeof out->name, "Cool to Warm (default)");
  return 0;
}

void cli_tf_rescale(cli_tf *t, double lo, double hi) {
  double r[2];
  phx_tf_range(r, &t->tf);
  const double a0 = r[0], a1 = r[1];
  const double scale = a1 > a0 ? (hi - lo) / (a1 - a0) : 0;
  for (int k = 0; k < t->tf.ncolor; ++k) t->color[4 * k] = lo + (t->color[4 * k] - a0) * scale;
  for (int k = 0; k < t->tf.nopacity; ++k)
    t->opacity[2 * k] = lo + (t->opacity[2 * k] - a0) * scale;
}

void cli_tf_free(cli_tf *t) {
  free(t->color);
  free(t->opacity);
  memset(t, 0, sizeof *t);
}
