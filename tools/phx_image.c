/* phx_image.c - float image files (EXR, PFM, NPY, PNG), display mapping and comparison
 * for `phx render` and `phx compare`; the conventions are in phx_image.h. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "phx_image.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <openexr.h>
#include <png.h>

/* ------------------------------------------------------------------ basics */

int phx_image_alloc(phx_image *im, int width, int height, int bands) {
  if (!im) return PHX_E_INVALID;
  im->width = im->height = im->bands = 0;
  im->data = NULL;
  if (width < 1 || height < 1 || bands < 1 || bands > PHX_IMAGE_MAX_BANDS) return PHX_E_INVALID;
  if ((double)width * height * bands > (double)INT_MAX) return PHX_E_INVALID;
  im->data = (float *)calloc((size_t)width * height * bands, sizeof(float));
  if (!im->data) return PHX_E_NOMEM;
  im->width = width;
  im->height = height;
  im->bands = bands;
  return PHX_OK;
}

void phx_image_free(phx_image *im) {
  if (!im) return;
  free(im->data);
  im->data = NULL;
  im->width = im->height = im->bands = 0;
}

static size_t image_len(const phx_image *im) { return (size_t)im->width * im->height * im->bands; }

static int image_ok(const phx_image *im) {
  return im && im->data && im->width >= 1 && im->height >= 1 && im->bands >= 1 &&
         im->bands <= PHX_IMAGE_MAX_BANDS &&
         (double)im->width * im->height * im->bands <= (double)INT_MAX;
}

/* Writes "PATH: message" into err, as one line (line breaks from libraries become
 * spaces), and returns status. */
static int fail(char *err, size_t errlen, const char *path, int status, const char *fmt, ...) {
  if (err && errlen > 0) {
    size_t n;
    int k = snprintf(err, errlen, "%s: ", path ? path : "(null)");
    n = k < 0 ? 0 : ((size_t)k >= errlen ? errlen - 1 : (size_t)k);
    if (n < errlen - 1) {
      va_list ap;
      va_start(ap, fmt);
      vsnprintf(err + n, errlen - n, fmt, ap);
      va_end(ap);
    }
    for (n = 0; err[n]; n++)
      if (err[n] == '\n' || err[n] == '\r') err[n] = ' ';
    while (n > 0 && err[n - 1] == ' ') err[--n] = '\0';
  }
  return status;
}

enum { FMT_NONE, FMT_EXR, FMT_PFM, FMT_NPY, FMT_PNG };

/* The format named by the extension, case-insensitively; *ext points at its dot (or at
 * the end of path when there is none). */
static int format_of(const char *path, const char **ext) {
  static const struct {
    const char *name;
    int fmt;
  } known[] = {{".exr", FMT_EXR}, {".pfm", FMT_PFM}, {".npy", FMT_NPY}, {".png", FMT_PNG}};
  const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
  size_t k;
  if (!dot || (slash && dot < slash)) {
    *ext = path + strlen(path);
    return FMT_NONE;
  }
  *ext = dot;
  for (k = 0; k < sizeof known / sizeof known[0]; k++) {
    const char *a = dot, *b = known[k].name;
    while (*a && *b && (*a >= 'A' && *a <= 'Z' ? *a - 'A' + 'a' : *a) == *b) a++, b++;
    if (!*a && !*b) return known[k].fmt;
  }
  return FMT_NONE;
}

/* -------------------------------------------------------- little-endian IO */

static uint32_t float_bits(float f) {
  uint32_t u;
  memcpy(&u, &f, 4);
  return u;
}

static void put_le32(unsigned char *p, uint32_t u) {
  p[0] = (unsigned char)u;
  p[1] = (unsigned char)(u >> 8);
  p[2] = (unsigned char)(u >> 16);
  p[3] = (unsigned char)(u >> 24);
}

static float get_f32(const unsigned char *p, int big) {
  uint32_t u = big ? ((uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3])
                   : ((uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0]);
  float f;
  memcpy(&f, &u, 4);
  return f;
}

static double get_f64(const unsigned char *p, int big) {
  uint64_t u = 0;
  double d;
  int k;
  for (k = 0; k < 8; k++) u |= (uint64_t)p[big ? 7 - k : k] << (8 * k);
  memcpy(&d, &u, 8);
  return d;
}

/* Writes rows of the image (top to bottom, or bottom to top when flip) as little-endian
 * float32 after the header. On failure the partial file is removed. */
static int write_raw(const phx_image *im, const char *path, const char *header, size_t hlen,
                     int flip, char *err, size_t errlen) {
  size_t row = (size_t)im->width * im->bands, k;
  unsigned char *buf = (unsigned char *)malloc(row * 4);
  FILE *f;
  int j, ok;
  if (!buf) return fail(err, errlen, path, PHX_E_NOMEM, "out of memory");
  f = fopen(path, "wb");
  if (!f) {
    int e = errno;
    free(buf);
    return fail(err, errlen, path, PHX_E_IO, "cannot write: %s", strerror(e));
  }
  ok = fwrite(header, 1, hlen, f) == hlen;
  for (j = 0; ok && j < im->height; j++) {
    const float *src = im->data + (size_t)(flip ? im->height - 1 - j : j) * row;
    for (k = 0; k < row; k++) put_le32(buf + 4 * k, float_bits(src[k]));
    ok = fwrite(buf, 4, row, f) == row;
  }
  free(buf);
  if (fclose(f) != 0) ok = 0;
  if (!ok) {
    int e = errno;
    remove(path);
    return fail(err, errlen, path, PHX_E_IO, "write failed: %s", strerror(e));
  }
  return PHX_OK;
}

/* Reads a whole file. The buffer gets one extra NUL byte so headers can be parsed as text. */
static int read_all(const char *path, unsigned char **out, size_t *len, char *err, size_t errlen) {
  FILE *f = fopen(path, "rb");
  unsigned char *buf = NULL;
  size_t n = 0, cap = 0;
  *out = NULL;
  *len = 0;
  if (!f) return fail(err, errlen, path, PHX_E_IO, "cannot open: %s", strerror(errno));
  for (;;) {
    size_t got;
    if (cap - n < 65536) {
      size_t ncap = cap ? cap * 2 : 65536 + 1;
      unsigned char *nb;
      if (ncap < cap) break;
      nb = (unsigned char *)realloc(buf, ncap);
      if (!nb) {
        free(buf);
        fclose(f);
        return fail(err, errlen, path, PHX_E_NOMEM, "out of memory reading the file");
      }
      buf = nb;
      cap = ncap;
    }
    got = fread(buf + n, 1, cap - n - 1, f);
    n += got;
    if (got == 0) break;
  }
  if (ferror(f)) {
    int e = errno;
    free(buf);
    fclose(f);
    return fail(err, errlen, path, PHX_E_IO, "read failed: %s", strerror(e));
  }
  fclose(f);
  buf[n] = '\0';
  *out = buf;
  *len = n;
  return PHX_OK;
}

static int alloc_for(phx_image *im, int w, int h, int b, const char *path, char *err,
                     size_t errlen) {
  int st = phx_image_alloc(im, w, h, b);
  if (st == PHX_E_NOMEM) return fail(err, errlen, path, st, "out of memory for %dx%dx%d", w, h, b);
  if (st != PHX_OK)
    return fail(err, errlen, path, PHX_E_FORMAT, "unsupported image size %dx%d with %d bands", w, h,
                b);
  return PHX_OK;
}

/* -------------------------------------------------------------------- PFM */

static int pfm_write(const phx_image *im, const char *path, char *err, size_t errlen) {
  char header[64];
  int n;
  if (im->bands != 1 && im->bands != 3)
    return fail(err, errlen, path, PHX_E_INVALID, "PFM holds 1 or 3 bands, not %d", im->bands);
  n = snprintf(header, sizeof header, "%s\n%d %d\n-1.0\n", im->bands == 3 ? "PF" : "Pf", im->width,
               im->height);
  return write_raw(im, path, header, (size_t)n, 1, err, errlen);
}

static int is_space(int c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

/* A positive decimal integer (at most 9 digits) after optional whitespace. */
static int parse_dim(const unsigned char *b, size_t len, size_t *pos, int *out) {
  size_t p = *pos;
  long v = 0;
  int digits = 0;
  while (p < len && is_space(b[p])) p++;
  while (p < len && b[p] >= '0' && b[p] <= '9' && digits < 10)
    v = v * 10 + (b[p++] - '0'), digits++;
  if (digits == 0 || digits > 9 || v < 1) return 0;
  *pos = p;
  *out = (int)v;
  return 1;
}

static int pfm_read(phx_image *im, const char *path, const unsigned char *b, size_t len, char *err,
                    size_t errlen) {
  size_t p = 2, need;
  int w, h, bands, big, i, j, k;
  char num[64];
  double scale;
  char *end;
  if (len < 3 || b[0] != 'P' || (b[1] != 'F' && b[1] != 'f') || !is_space(b[2]))
    return fail(err, errlen, path, PHX_E_FORMAT, "not a PFM file (no PF or Pf header)");
  bands = b[1] == 'F' ? 3 : 1;
  if (!parse_dim(b, len, &p, &w) || !parse_dim(b, len, &p, &h))
    return fail(err, errlen, path, PHX_E_FORMAT, "bad PFM header (width and height)");
  while (p < len && is_space(b[p])) p++;
  for (k = 0; p < len && !is_space(b[p]) && k < (int)sizeof num - 1; k++) num[k] = (char)b[p++];
  num[k] = '\0';
  scale = strtod(num, &end);
  if (k == 0 || *end || p >= len || !is_space(b[p]) || scale == 0 || scale != scale)
    return fail(err, errlen, path, PHX_E_FORMAT, "bad PFM header (scale)");
  p++; /* exactly one whitespace byte ends the header */
  big = scale > 0;
  if ((double)w * h * bands > (double)INT_MAX)
    return fail(err, errlen, path, PHX_E_FORMAT, "unsupported PFM size %dx%d", w, h);
  need = (size_t)w * h * bands * 4;
  if (len - p < need)
    return fail(err, errlen, path, PHX_E_FORMAT,
                "truncated PFM (%dx%dx%d needs %zu data bytes, has %zu)", w, h, bands, need,
                len - p);
  if ((i = alloc_for(im, w, h, bands, path, err, errlen)) != PHX_OK) return i;
  for (j = 0; j < h; j++) {
    const unsigned char *row = b + p + (size_t)(h - 1 - j) * w * bands * 4;
    float *dst = im->data + (size_t)j * w * bands;
    for (i = 0; i < w * bands; i++) dst[i] = get_f32(row + 4 * (size_t)i, big);
  }
  return PHX_OK;
}

/* -------------------------------------------------------------------- NPY */

static int npy_write(const phx_image *im, const char *path, char *err, size_t errlen) {
  char header[192];
  int n = snprintf(header + 10, sizeof header - 10,
                   "{'descr': '<f4', 'fortran_order': False, 'shape': (%d, %d, %d), }", im->height,
                   im->width, im->bands);
  /* numpy pads the header with spaces and a newline to a multiple of 64 bytes */
  int total = (10 + n + 1 + 63) / 64 * 64;
  memcpy(header, "\x93NUMPY\x01\x00", 8);
  header[8] = (char)((total - 10) & 0xff);
  header[9] = (char)((total - 10) >> 8);
  memset(header + 10 + n, ' ', (size_t)(total - 10 - n - 1));
  header[total - 1] = '\n';
  return write_raw(im, path, header, (size_t)total, 0, err, errlen);
}

/* Finds 'key': in the dictionary text and returns the position after the colon. */
static const char *dict_value(const char *dict, const char *key) {
  char pat[32];
  const char *s;
  snprintf(pat, sizeof pat, "'%s'", key);
  s = strstr(dict, pat);
  if (!s) {
    snprintf(pat, sizeof pat, "\"%s\"", key);
    s = strstr(dict, pat);
  }
  if (!s) return NULL;
  s += strlen(pat);
  while (is_space((unsigned char)*s)) s++;
  if (*s != ':') return NULL;
  s++;
  while (is_space((unsigned char)*s)) s++;
  return s;
}

static int npy_read(phx_image *im, const char *path, unsigned char *b, size_t len, char *err,
                    size_t errlen) {
  size_t hlen, start, need, esize, n;
  const char *v;
  char *dict, descr[8];
  int fortran, big, dims[3], ndim = 0, h, w, bands, i, j, k, st;
  if (len < 10 || memcmp(b, "\x93NUMPY", 6) != 0)
    return fail(err, errlen, path, PHX_E_FORMAT, "not a NumPy .npy file (bad magic)");
  if (b[6] == 1) {
    hlen = b[8] | (size_t)b[9] << 8;
    start = 10;
  } else if (b[6] == 2 || b[6] == 3) {
    if (len < 12) return fail(err, errlen, path, PHX_E_FORMAT, "truncated .npy header");
    hlen = b[8] | (size_t)b[9] << 8 | (size_t)b[10] << 16 | (size_t)b[11] << 24;
    start = 12;
  } else {
    return fail(err, errlen, path, PHX_E_FORMAT, "unsupported .npy format version %d.%d", b[6],
                b[7]);
  }
  if (hlen > len - start) return fail(err, errlen, path, PHX_E_FORMAT, "truncated .npy header");
  dict = (char *)malloc(hlen + 1);
  if (!dict) return fail(err, errlen, path, PHX_E_NOMEM, "out of memory");
  memcpy(dict, b + start, hlen);
  dict[hlen] = '\0';
  if (strlen(dict) != hlen) dict[0] = '\0'; /* an embedded NUL: reject below */

  st = PHX_E_FORMAT;
  v = dict_value(dict, "descr");
  if (!v || (*v != '\'' && *v != '"')) {
    fail(err, errlen, path, st, "bad .npy header (no descr)");
    goto done;
  }
  for (k = 0; k < 7 && v[k + 1] && v[k + 1] != *v; k++) descr[k] = v[k + 1];
  descr[k] = '\0';
  if (v[k + 1] != *v) {
    fail(err, errlen, path, st, "bad .npy header (descr)");
    goto done;
  }
  if (!strcmp(descr, "<f4") || !strcmp(descr, ">f4"))
    esize = 4;
  else if (!strcmp(descr, "<f8") || !strcmp(descr, ">f8"))
    esize = 8;
  else {
    fail(err, errlen, path, st, "unsupported .npy dtype '%s' (use '<f4' or '<f8')", descr);
    goto done;
  }
  big = descr[0] == '>';
  v = dict_value(dict, "fortran_order");
  if (v && !strncmp(v, "True", 4))
    fortran = 1;
  else if (v && !strncmp(v, "False", 5))
    fortran = 0;
  else {
    fail(err, errlen, path, st, "bad .npy header (fortran_order)");
    goto done;
  }
  v = dict_value(dict, "shape");
  if (!v || *v != '(') {
    fail(err, errlen, path, st, "bad .npy header (shape)");
    goto done;
  }
  for (v++;;) {
    long d = 0;
    int digits = 0;
    while (is_space((unsigned char)*v)) v++;
    if (*v == ')') break;
    while (*v >= '0' && *v <= '9' && digits < 10) d = d * 10 + (*v++ - '0'), digits++;
    if (digits == 0 || digits > 9 || ndim == 3) {
      fail(err, errlen, path, st, "unsupported .npy shape (need (H, W) or (H, W, bands))");
      goto done;
    }
    dims[ndim++] = (int)d;
    while (is_space((unsigned char)*v)) v++;
    if (*v == ',')
      v++;
    else if (*v != ')') {
      fail(err, errlen, path, st, "bad .npy header (shape)");
      goto done;
    }
  }
  if (ndim < 2) {
    fail(err, errlen, path, st, "unsupported .npy shape (need (H, W) or (H, W, bands))");
    goto done;
  }
  h = dims[0];
  w = dims[1];
  bands = ndim == 3 ? dims[2] : 1;
  if (h < 1 || w < 1 || bands < 1 || bands > PHX_IMAGE_MAX_BANDS ||
      (double)w * h * bands > (double)INT_MAX) {
    fail(err, errlen, path, st, "unsupported .npy shape (%d, %d, %d)", h, w, bands);
    goto done;
  }
  n = (size_t)w * h * bands;
  need = n * esize;
  start += hlen;
  if (len - start < need) {
    fail(err, errlen, path, st, "truncated .npy data (needs %zu bytes, has %zu)", need,
         len - start);
    goto done;
  }
  if ((st = alloc_for(im, w, h, bands, path, err, errlen)) != PHX_OK) goto done;
  for (j = 0; j < h; j++)
    for (i = 0; i < w; i++)
      for (k = 0; k < bands; k++) {
        size_t src = fortran ? (size_t)j + (size_t)h * ((size_t)i + (size_t)w * k)
                             : ((size_t)j * w + i) * bands + k;
        const unsigned char *p = b + start + src * esize;
        im->data[((size_t)j * w + i) * bands + k] =
            esize == 4 ? get_f32(p, big) : (float)get_f64(p, big);
      }
done:
  free(dict);
  return st;
}

/* -------------------------------------------------------------------- PNG */

static int png_write(const phx_image *im, const char *path, char *err, size_t errlen) {
  static const png_uint_32 formats[5] = {0, PNG_FORMAT_GRAY, PNG_FORMAT_GA, PNG_FORMAT_RGB,
                                         PNG_FORMAT_RGBA};
  png_image pi;
  unsigned char *buf;
  size_t k, n = image_len(im);
  FILE *f;
  int ok;
  if (im->bands > 4)
    return fail(err, errlen, path, PHX_E_INVALID, "PNG holds 1 to 4 bands, not %d", im->bands);
  buf = (unsigned char *)malloc(n);
  if (!buf) return fail(err, errlen, path, PHX_E_NOMEM, "out of memory");
  for (k = 0; k < n; k++) {
    float v = im->data[k];
    buf[k] = (unsigned char)(v > 0 ? (v < 1 ? (int)(255.0f * v + 0.5f) : 255) : 0);
  }
  memset(&pi, 0, sizeof pi);
  pi.version = PNG_IMAGE_VERSION;
  pi.width = (png_uint_32)im->width;
  pi.height = (png_uint_32)im->height;
  pi.format = formats[im->bands];
  f = fopen(path, "wb");
  if (!f) {
    int e = errno;
    free(buf);
    return fail(err, errlen, path, PHX_E_IO, "cannot write: %s", strerror(e));
  }
  ok = png_image_write_to_stdio(&pi, f, 0, buf, (png_int_32)(im->width * im->bands), NULL);
  free(buf);
  if (fclose(f) != 0) ok = 0;
  if (!ok) {
    int e = errno;
    remove(path);
    return fail(err, errlen, path, PHX_E_IO, "write failed: %s",
                pi.message[0] ? pi.message : strerror(e));
  }
  png_image_free(&pi);
  return PHX_OK;
}

static int png_read(phx_image *im, const char *path, const unsigned char *b, size_t len, char *err,
                    size_t errlen) {
  png_image pi;
  unsigned char *buf;
  int bands, st;
  size_t k, n;
  memset(&pi, 0, sizeof pi);
  pi.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&pi, b, len))
    return fail(err, errlen, path, PHX_E_FORMAT, "bad PNG: %s", pi.message);
  bands =
      ((pi.format & PNG_FORMAT_FLAG_COLOR) ? 3 : 1) + ((pi.format & PNG_FORMAT_FLAG_ALPHA) ? 1 : 0);
  pi.format = bands == 1   ? PNG_FORMAT_GRAY
              : bands == 2 ? PNG_FORMAT_GA
              : bands == 3 ? PNG_FORMAT_RGB
                           : PNG_FORMAT_RGBA;
  if ((st = alloc_for(im, (int)pi.width, (int)pi.height, bands, path, err, errlen)) != PHX_OK) {
    png_image_free(&pi);
    return st;
  }
  n = image_len(im);
  buf = (unsigned char *)malloc(n);
  if (!buf) {
    png_image_free(&pi);
    phx_image_free(im);
    return fail(err, errlen, path, PHX_E_NOMEM, "out of memory");
  }
  if (!png_image_finish_read(&pi, NULL, buf, (png_int_32)(im->width * bands), NULL)) {
    st = fail(err, errlen, path, PHX_E_FORMAT, "bad PNG: %s", pi.message);
    png_image_free(&pi);
    phx_image_free(im);
    free(buf);
    return st;
  }
  for (k = 0; k < n; k++) im->data[k] = (float)buf[k] / 255.0f;
  free(buf);
  return PHX_OK;
}

/* -------------------------------------------------------------------- EXR */

/* OpenEXRCore reports through a callback; keep the first message for the error line
 * instead of letting the library print to stderr. */
typedef struct exr_msg {
  char text[256];
} exr_msg;

static void exr_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg) {
  void *ud = NULL;
  exr_msg *m;
  if (exr_get_user_data(ctxt, &ud) != EXR_ERR_SUCCESS || !ud) return;
  m = (exr_msg *)ud;
  if (!m->text[0])
    snprintf(m->text, sizeof m->text, "%s", msg ? msg : exr_get_default_error_message(code));
}

static int exr_fail(char *err, size_t errlen, const char *path, exr_result_t rv, const exr_msg *m) {
  /* A short read is a truncated file: exr_read has already opened and read it once. */
  int st = rv == EXR_ERR_OUT_OF_MEMORY                             ? PHX_E_NOMEM
           : (rv == EXR_ERR_FILE_ACCESS || rv == EXR_ERR_WRITE_IO) ? PHX_E_IO
                                                                   : PHX_E_FORMAT;
  return fail(err, errlen, path, st, "EXR: %s",
              m->text[0] ? m->text : exr_get_default_error_message(rv));
}

static void exr_channel_name(char *name, size_t size, int band, int bands) {
  static const char *rgba[4] = {"R", "G", "B", "A"};
  if (bands == 1)
    snprintf(name, size, "Y");
  else if (bands <= 4)
    snprintf(name, size, "%s", rgba[band]);
  else
    snprintf(name, size, "band%03d", band);
}

static int exr_write(const phx_image *im, const char *path, char *err, size_t errlen) {
  exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
  exr_context_t ctxt = NULL;
  exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
  exr_msg msg;
  exr_result_t rv;
  int part = 0, b, y, lines = 1, started = 0, st = PHX_OK;
  size_t line_bytes = (size_t)im->width * im->bands * sizeof(float);
  char name[16];

  msg.text[0] = '\0';
  init.error_handler_fn = exr_on_error;
  init.user_data = &msg;
  rv = exr_start_write(&ctxt, path, EXR_WRITE_FILE_DIRECTLY, &init);
  if (rv != EXR_ERR_SUCCESS) {
    if (rv == EXR_ERR_FILE_ACCESS) {
      int e = errno;
      return fail(err, errlen, path, PHX_E_IO, "cannot write: %s",
                  msg.text[0] ? msg.text : strerror(e));
    }
    return exr_fail(err, errlen, path, rv, &msg);
  }
#define EXR_TRY(call)                                                                              \
  do {                                                                                             \
    rv = (call);                                                                                   \
    if (rv != EXR_ERR_SUCCESS) goto exr_error;                                                     \
  } while (0)
  EXR_TRY(exr_add_part(ctxt, "rgba", EXR_STORAGE_SCANLINE, &part));
  /* Uncompressed: OpenEXRCore before 3.4.8 corrupts a ZIP chunk whose deflated size
   * equals its raw size (openexr issue #2306), and Debian ships 3.1. */
  EXR_TRY(
      exr_initialize_required_attr_simple(ctxt, part, im->width, im->height, EXR_COMPRESSION_NONE));
  for (b = 0; b < im->bands; b++) {
    exr_channel_name(name, sizeof name, b, im->bands);
    EXR_TRY(exr_add_channel(ctxt, part, name, EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LINEAR, 1, 1));
  }
  EXR_TRY(exr_write_header(ctxt));
  EXR_TRY(exr_get_scanlines_per_chunk(ctxt, part, &lines));
  for (y = 0; y < im->height; y += lines) {
    exr_chunk_info_t cinfo;
    int c;
    EXR_TRY(exr_write_scanline_chunk_info(ctxt, part, y, &cinfo));
    if (!started) {
      EXR_TRY(exr_encoding_initialize(ctxt, part, &cinfo, &enc));
      started = 1;
    } else {
      EXR_TRY(exr_encoding_update(ctxt, part, &cinfo, &enc));
    }
    /* The encoder lists channels alphabetically: match them to bands by name. */
    for (c = 0; c < enc.channel_count; c++) {
      int band = -1;
      for (b = 0; b < im->bands && band < 0; b++) {
        exr_channel_name(name, sizeof name, b, im->bands);
        if (!strcmp(name, enc.channels[c].channel_name)) band = b;
      }
      if (band < 0) {
        rv = EXR_ERR_UNKNOWN;
        snprintf(msg.text, sizeof msg.text, "unexpected channel %s", enc.channels[c].channel_name);
        goto exr_error;
      }
      enc.channels[c].encode_from_ptr =
          (const uint8_t *)(im->data + ((size_t)(cinfo.start_y) * im->width) * im->bands + band);
      enc.channels[c].user_pixel_stride = (int32_t)(im->bands * sizeof(float));
      enc.channels[c].user_line_stride = (int32_t)line_bytes;
      enc.channels[c].user_bytes_per_element = 4;
      enc.channels[c].user_data_type = EXR_PIXEL_FLOAT;
    }
    EXR_TRY(exr_encoding_choose_default_routines(ctxt, part, &enc));
    EXR_TRY(exr_encoding_run(ctxt, part, &enc));
  }
  if (started) exr_encoding_destroy(ctxt, &enc);
  rv = exr_finish(&ctxt);
  if (rv != EXR_ERR_SUCCESS) {
    remove(path);
    return exr_fail(err, errlen, path, rv, &msg);
  }
  return PHX_OK;
exr_error:
  st = exr_fail(err, errlen, path, rv, &msg);
  if (started) exr_encoding_destroy(ctxt, &enc);
  exr_finish(&ctxt); /* removes the file: EXR_WRITE_FILE_DIRECTLY deletes it on error */
  remove(path);
  return st;
}

/* The position of a channel name in the R, G, B, A or Y, A order, or -1. */
static int exr_known_rank(const char *name, const char *const *order, int n) {
  int k;
  for (k = 0; k < n; k++)
    if (!strcmp(name, order[k])) return k;
  return -1;
}

static int exr_read(phx_image *im, const char *path, char *err, size_t errlen) {
  static const char *const rgba[4] = {"R", "G", "B", "A"}, *const ya[2] = {"Y", "A"};
  exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
  exr_context_t ctxt = NULL;
  exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
  const exr_attr_chlist_t *chl = NULL;
  exr_attr_box2i_t dw;
  exr_storage_t storage;
  exr_msg msg;
  exr_result_t rv;
  int w, h, nch, c, y, lines = 1, started = 0, st, band_of[PHX_IMAGE_MAX_BANDS];
  int chan_band[PHX_IMAGE_MAX_BANDS];
  float *plane = NULL;
  int in_rgba = 1, in_ya = 1;
  double wd, hd;

  {
    /* Open and read once ourselves, so that a missing file or a directory is PHX_E_IO and
     * a short read inside OpenEXRCore can only mean a truncated file. */
    FILE *f = fopen(path, "rb");
    unsigned char byte;
    int e;
    if (!f) return fail(err, errlen, path, PHX_E_IO, "cannot open: %s", strerror(errno));
    if (fread(&byte, 1, 1, f) != 1 && ferror(f)) {
      e = errno;
      fclose(f);
      return fail(err, errlen, path, PHX_E_IO, "read failed: %s", strerror(e));
    }
    fclose(f);
  }
  msg.text[0] = '\0';
  init.error_handler_fn = exr_on_error;
  init.user_data = &msg;
  rv = exr_start_read(&ctxt, path, &init);
  if (rv != EXR_ERR_SUCCESS) {
    if (rv == EXR_ERR_FILE_ACCESS) {
      int e = errno;
      return fail(err, errlen, path, PHX_E_IO, "cannot open: %s",
                  msg.text[0] ? msg.text : strerror(e));
    }
    return exr_fail(err, errlen, path, rv, &msg);
  }
  EXR_TRY(exr_get_storage(ctxt, 0, &storage));
  if (storage != EXR_STORAGE_SCANLINE) {
    st = fail(err, errlen, path, PHX_E_FORMAT, "EXR: only scanline images are supported (%s)",
              storage == EXR_STORAGE_TILED ? "this one is tiled" : "this one is deep");
    exr_finish(&ctxt);
    return st;
  }
  EXR_TRY(exr_get_data_window(ctxt, 0, &dw));
  EXR_TRY(exr_get_channels(ctxt, 0, &chl));
  EXR_TRY(exr_get_scanlines_per_chunk(ctxt, 0, &lines));
  wd = (double)dw.max.x - dw.min.x + 1;
  hd = (double)dw.max.y - dw.min.y + 1;
  nch = chl ? chl->num_channels : 0;
  if (wd < 1 || hd < 1 || nch < 1 || nch > PHX_IMAGE_MAX_BANDS || wd * hd * nch > INT_MAX ||
      lines < 1) {
    st =
        fail(err, errlen, path, PHX_E_FORMAT,
             "EXR: unsupported data window or channel count (%.0fx%.0f, %d channels)", wd, hd, nch);
    exr_finish(&ctxt);
    return st;
  }
  w = (int)wd;
  h = (int)hd;
  for (c = 0; c < nch; c++) {
    const exr_attr_chlist_entry_t *e = &chl->entries[c];
    if (e->x_sampling != 1 || e->y_sampling != 1 ||
        (e->pixel_type != EXR_PIXEL_HALF && e->pixel_type != EXR_PIXEL_FLOAT)) {
      st = fail(err, errlen, path, PHX_E_FORMAT,
                "EXR: channel %s is %s (need full-resolution HALF or FLOAT)", e->name.str,
                e->pixel_type == EXR_PIXEL_UINT ? "UINT" : "subsampled");
      exr_finish(&ctxt);
      return st;
    }
    if (exr_known_rank(e->name.str, rgba, 4) < 0) in_rgba = 0;
    if (exr_known_rank(e->name.str, ya, 2) < 0) in_ya = 0;
  }
  /* Band of each channel: its rank among the channels present in the known order, else
   * its position in the file. */
  for (c = 0; c < nch; c++) {
    const char *const *order = in_rgba ? rgba : in_ya ? ya : NULL;
    int n = in_rgba ? 4 : 2, r, k;
    if (!order) {
      band_of[c] = c;
      continue;
    }
    r = exr_known_rank(chl->entries[c].name.str, order, n);
    band_of[c] = 0;
    for (k = 0; k < nch; k++)
      if (exr_known_rank(chl->entries[k].name.str, order, n) < r) band_of[c]++;
  }
  if ((st = alloc_for(im, w, h, nch, path, err, errlen)) != PHX_OK) {
    exr_finish(&ctxt);
    return st;
  }
  /* Each chunk is decoded into one plane per channel, then interleaved here: OpenEXRCore
   * 3.1's specialised interleaving unpackers (HALF to FLOAT, 4 channels) ignore a band
   * order other than the file's. */
  plane = (float *)malloc((size_t)w * lines * nch * sizeof(float));
  if (!plane) {
    exr_finish(&ctxt);
    phx_image_free(im);
    return fail(err, errlen, path, PHX_E_NOMEM, "out of memory");
  }
  for (y = dw.min.y; y <= dw.max.y;) {
    exr_chunk_info_t cinfo;
    int64_t next;
    EXR_TRY(exr_read_scanline_chunk_info(ctxt, 0, y, &cinfo));
    if (!started) {
      EXR_TRY(exr_decoding_initialize(ctxt, 0, &cinfo, &dec));
      started = 1;
    } else {
      EXR_TRY(exr_decoding_update(ctxt, 0, &cinfo, &dec));
    }
    if (cinfo.start_y < dw.min.y || (int64_t)cinfo.start_y + cinfo.height - 1 > dw.max.y ||
        cinfo.height < 1 || cinfo.height > lines || cinfo.width != w || dec.channel_count != nch) {
      rv = EXR_ERR_CORRUPT_CHUNK;
      snprintf(msg.text, sizeof msg.text, "chunk for line %d is out of the data window", y);
      goto exr_error;
    }
    for (c = 0; c < dec.channel_count; c++) {
      int band = -1, k;
      for (k = 0; k < nch && band < 0; k++)
        if (!strcmp(dec.channels[c].channel_name, chl->entries[k].name.str)) band = band_of[k];
      if (band < 0) {
        rv = EXR_ERR_CORRUPT_CHUNK;
        snprintf(msg.text, sizeof msg.text, "unexpected channel %s", dec.channels[c].channel_name);
        goto exr_error;
      }
      chan_band[c] = band;
      dec.channels[c].decode_to_ptr = (uint8_t *)(plane + (size_t)c * w * lines);
      dec.channels[c].user_pixel_stride = (int32_t)sizeof(float);
      dec.channels[c].user_line_stride = (int32_t)((size_t)w * sizeof(float));
      dec.channels[c].user_bytes_per_element = 4;
      dec.channels[c].user_data_type = EXR_PIXEL_FLOAT;
    }
    EXR_TRY(exr_decoding_choose_default_routines(ctxt, 0, &dec));
    EXR_TRY(exr_decoding_run(ctxt, 0, &dec));
    for (c = 0; c < nch; c++) {
      const float *src = plane + (size_t)c * w * lines;
      float *dst = im->data + (size_t)(cinfo.start_y - dw.min.y) * w * nch + chan_band[c];
      size_t k, n = (size_t)w * cinfo.height;
      for (k = 0; k < n; k++) dst[k * nch] = src[k];
    }
    next = (int64_t)cinfo.start_y + cinfo.height;
    if (next <= y) {
      rv = EXR_ERR_CORRUPT_CHUNK;
      snprintf(msg.text, sizeof msg.text, "chunk for line %d does not advance", y);
      goto exr_error;
    }
    if (next > dw.max.y) break;
    y = (int)next;
  }
  if (started) exr_decoding_destroy(ctxt, &dec);
  exr_finish(&ctxt);
  free(plane);
  return PHX_OK;
exr_error:
  st = exr_fail(err, errlen, path, rv, &msg);
  if (started) exr_decoding_destroy(ctxt, &dec);
  exr_finish(&ctxt);
  free(plane);
  phx_image_free(im);
  return st;
}
#undef EXR_TRY

/* ------------------------------------------------------------ entry points */

int phx_image_write(const phx_image *im, const char *path, char *err, size_t errlen) {
  const char *ext;
  int fmt;
  if (err && errlen > 0) err[0] = '\0';
  if (!path || !*path) return fail(err, errlen, "(no path)", PHX_E_INVALID, "empty output path");
  if (!image_ok(im))
    return fail(err, errlen, path, PHX_E_INVALID, "invalid image (%dx%d with %d bands)",
                im ? im->width : 0, im ? im->height : 0, im ? im->bands : 0);
  fmt = format_of(path, &ext);
  switch (fmt) {
  case FMT_EXR:
    return exr_write(im, path, err, errlen);
  case FMT_PFM:
    return pfm_write(im, path, err, errlen);
  case FMT_NPY:
    return npy_write(im, path, err, errlen);
  case FMT_PNG:
    return png_write(im, path, err, errlen);
  default:
    if (!*ext)
      return fail(err, errlen, path, PHX_E_INVALID,
                  "cannot write a file without an extension (use .exr, .pfm, .npy or .png)");
    return fail(err, errlen, path, PHX_E_INVALID, "cannot write %s (use .exr, .pfm, .npy or .png)",
                ext);
  }
}

int phx_image_read(phx_image *im, const char *path, char *err, size_t errlen) {
  const char *ext;
  unsigned char *buf;
  size_t len;
  int fmt, st;
  if (err && errlen > 0) err[0] = '\0';
  if (!im) return fail(err, errlen, path ? path : "(no path)", PHX_E_INVALID, "no image");
  im->width = im->height = im->bands = 0;
  im->data = NULL;
  if (!path || !*path) return fail(err, errlen, "(no path)", PHX_E_INVALID, "empty input path");
  fmt = format_of(path, &ext);
  if (fmt == FMT_NONE) {
    if (!*ext)
      return fail(err, errlen, path, PHX_E_INVALID,
                  "cannot read a file without an extension (use .exr, .pfm, .npy or .png)");
    return fail(err, errlen, path, PHX_E_INVALID, "cannot read %s (use .exr, .pfm, .npy or .png)",
                ext);
  }
  if (fmt == FMT_EXR) return exr_read(im, path, err, errlen);
  if ((st = read_all(path, &buf, &len, err, errlen)) != PHX_OK) return st;
  if (len == 0)
    st = fail(err, errlen, path, PHX_E_FORMAT, "empty file");
  else if (fmt == FMT_PFM)
    st = pfm_read(im, path, buf, len, err, errlen);
  else if (fmt == FMT_NPY)
    st = npy_read(im, path, buf, len, err, errlen);
  else
    st = png_read(im, path, buf, len, err, errlen);
  free(buf);
  if (st != PHX_OK) phx_image_free(im);
  return st;
}

/* ---------------------------------------------------------------- display */

static double srgb_encode(double c) {
  return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

int phx_image_to_display(phx_image *out, const phx_image *in, const phx_display_desc *desc) {
  phx_display_desc d;
  double exposure;
  size_t k, n;
  int alpha_band;
  if (!image_ok(in) || !image_ok(out) || out->width != in->width || out->height != in->height ||
      out->bands != in->bands)
    return PHX_E_INVALID;
  memset(&d, 0, sizeof d);
  if (desc) d = *desc;
  if (d.mode != PHX_DISPLAY_INTENSITY && d.mode != PHX_DISPLAY_RADIANCE) return PHX_E_INVALID;
  exposure = d.exposure == 0 ? 1.0 : d.exposure;
  if (!(exposure > 0) || isinf(exposure)) return PHX_E_INVALID;
  alpha_band = d.alpha && (in->bands == 2 || in->bands == 4) ? in->bands - 1 : -1;
  n = image_len(in);
  for (k = 0; k < n; k++) {
    double x = in->data[k], v;
    if (x != x) {
      v = 0;
    } else if ((int)(k % (size_t)in->bands) == alpha_band) {
      v = x < 0 ? 0 : x > 1 ? 1 : x;
    } else {
      x *= exposure;
      if (d.mode == PHX_DISPLAY_RADIANCE)
        v = x <= 0 ? 0 : isinf(x) ? 1 : x / (1 + x);
      else
        v = x < 0 ? 0 : x > 1 ? 1 : x;
      if (!d.linear) v = srgb_encode(v);
    }
    out->data[k] = (float)v;
  }
  return PHX_OK;
}

/* ---------------------------------------------------------------- compare */

int phx_image_compare(phx_image_diff *out, const phx_image *a, const phx_image *b,
                      int mask_nonzero) {
  double sum_sq = 0, sum_a = 0, sum_b = 0;
  long long pixels = 0;
  int i, j, k, nb;
  if (!out) return PHX_E_INVALID;
  memset(out, 0, sizeof *out);
  out->max_i = out->max_j = out->max_band = -1;
  if (!image_ok(a) || !image_ok(b) || a->width != b->width || a->height != b->height ||
      a->bands != b->bands)
    return PHX_E_INVALID;
  nb = a->bands;
  for (j = 0; j < a->height; j++)
    for (i = 0; i < a->width; i++) {
      const float *pa = a->data + ((size_t)j * a->width + i) * nb;
      const float *pb = b->data + ((size_t)j * a->width + i) * nb;
      if (mask_nonzero) {
        int any = 0;
        for (k = 0; k < nb && !any; k++) any = pa[k] != 0 || pb[k] != 0;
        if (!any) continue;
      }
      pixels++;
      for (k = 0; k < nb; k++) {
        double x = pa[k], y = pb[k], d, den;
        if (x == y || (x != x && y != y))
          d = 0;
        else {
          d = fabs(x - y);
          if (d != d) d = INFINITY; /* a NaN against a number, or inf - inf */
        }
        sum_sq += d * d;
        sum_a += x;
        sum_b += y;
        if (d > out->max_abs) {
          out->max_abs = d;
          out->max_i = i;
          out->max_j = j;
          out->max_band = k;
        }
        den = fabs(x) > fabs(y) ? fabs(x) : fabs(y);
        if (!(den > PHX_IMAGE_REL_FLOOR)) den = PHX_IMAGE_REL_FLOOR; /* NaN too */
        if (d > 0 && (isinf(den) ? INFINITY : d / den) > out->max_rel)
          out->max_rel = isinf(den) ? INFINITY : d / den;
      }
    }
  out->count = pixels;
  if (pixels > 0) {
    double n = (double)pixels * nb;
    out->rmse = sqrt(sum_sq / n);
    out->mean_a = sum_a / n;
    out->mean_b = sum_b / n;
  }
  return PHX_OK;
}
