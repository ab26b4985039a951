/* test_image.c - phx_image (tools/phx_image.c): EXR, PFM, NPY and PNG round trips, row
 * order checked against each format's own convention (raw bytes, libpng, OpenEXRCore and,
 * when available, NumPy), error lines on bad paths and bad files, display mapping, and
 * compare() on hand-computed cases. Files go to a fresh directory under /tmp. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "phx_image.h"

#include <dirent.h>
#include <math.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openexr.h>
#include <png.h>

static int checks, failures;

#define CHECK(cond)                                                                                \
  do {                                                                                             \
    checks++;                                                                                      \
    if (!(cond)) {                                                                                 \
      failures++;                                                                                  \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);                     \
    }                                                                                              \
  } while (0)

#define CHECK_MSG(cond, ...)                                                                       \
  do {                                                                                             \
    checks++;                                                                                      \
    if (!(cond)) {                                                                                 \
      failures++;                                                                                  \
      fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond);                     \
      fprintf(stderr, __VA_ARGS__);                                                                \
      fputc('\n', stderr);                                                                         \
    }                                                                                              \
  } while (0)

#define NEAR(a, b, tol) (fabs((double)(a) - (double)(b)) <= (tol))

static char tmpdir[64];

static const char *tmp_path(const char *name) {
  static char buf[8][256];
  static int next;
  char *p = buf[next++ & 7];
  snprintf(p, 256, "%s/%s", tmpdir, name);
  return p;
}

static float *px(const phx_image *im, int i, int j, int b) {
  return im->data + ((size_t)j * im->width + i) * im->bands + b;
}

/* A value per sample: distinct, signed, with awkward floats among them. Sample (1, 0)
 * (second column of the top row) is the marker 1000 + b. */
static float sample_value(int i, int j, int b, int w) {
  int k = (j * w + i) * 7 + b;
  if (i == 1 && j == 0) return 1000.0f + (float)b;
  switch (k % 9) {
  case 0:
    return (float)k * 0.125f;
  case 1:
    return -(float)k / 3.0f;
  case 2:
    return 1e-40f * (float)(k + 1); /* subnormal */
  case 3:
    return -0.0f;
  case 4:
    return 3.0e38f;
  case 5:
    return (float)k * 1e-7f;
  default:
    return sinf((float)k) * 100.0f;
  }
}

static void fill(phx_image *im) {
  int i, j, b;
  for (j = 0; j < im->height; j++)
    for (i = 0; i < im->width; i++)
      for (b = 0; b < im->bands; b++) *px(im, i, j, b) = sample_value(i, j, b, im->width);
}

static int same_bits(const phx_image *a, const phx_image *b) {
  return a->width == b->width && a->height == b->height && a->bands == b->bands && a->data &&
         b->data && memcmp(a->data, b->data, (size_t)a->width * a->height * a->bands * 4) == 0;
}

/* err is one line "PATH: problem". */
static int is_error_line(const char *err, const char *path) {
  size_t n = strlen(path);
  return strncmp(err, path, n) == 0 && err[n] == ':' && err[n + 1] == ' ' && err[n + 2] &&
         !strchr(err, '\n');
}

static unsigned char *slurp(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  unsigned char *buf;
  long n;
  *len = 0;
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  n = ftell(f);
  fseek(f, 0, SEEK_SET);
  buf = (unsigned char *)malloc((size_t)n + 1);
  if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
    free(buf);
    buf = NULL;
  }
  fclose(f);
  if (buf) *len = (size_t)n;
  return buf;
}

static int spill(const char *path, const void *data, size_t len) {
  FILE *f = fopen(path, "wb");
  int ok;
  if (!f) return 0;
  ok = fwrite(data, 1, len, f) == len;
  return fclose(f) == 0 && ok;
}

static float le_f32(const unsigned char *p) {
  uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
  float f;
  memcpy(&f, &u, 4);
  return f;
}

/* ------------------------------------------------------------ round trips */

/* Writes im to a temporary file named prefix_WxHxB.ext, reads it back and checks that the
 * two are bitwise equal; frees im. */
static void check_round_trip(phx_image *a, const char *prefix, const char *ext) {
  char name[64], err[512];
  phx_image b;
  snprintf(name, sizeof name, "%s_%dx%dx%d%s", prefix, a->width, a->height, a->bands, ext);
  const char *path = tmp_path(name);
  int rc = phx_image_write(a, path, err, sizeof err);
  CHECK_MSG(rc == PHX_OK, "write %s: %s", path, err);
  rc = phx_image_read(&b, path, err, sizeof err);
  CHECK_MSG(rc == PHX_OK, "read %s: %s", path, err);
  CHECK_MSG(rc != PHX_OK || same_bits(a, &b), "%s: round trip not bitwise equal", path);
  phx_image_free(a);
  phx_image_free(&b);
}

static void round_trip(const char *ext, int w, int h, int bands) {
  phx_image a;
  CHECK(phx_image_alloc(&a, w, h, bands) == PHX_OK);
  fill(&a);
  check_round_trip(&a, "rt", ext);
}

/* Random bits (NaNs included): incompressible, so compressed chunks would be larger than
 * raw ones, the case where an EXR writer must store the chunk raw. */
static void round_trip_random(const char *ext, int w, int h, int bands, unsigned seed) {
  phx_image a;
  CHECK(phx_image_alloc(&a, w, h, bands) == PHX_OK);
  for (size_t k = 0; k < (size_t)w * h * bands; k++) {
    uint32_t u;
    seed = seed * 1664525u + 1013904223u;
    u = seed ^ (seed >> 16) * 0x45d9f3bu;
    memcpy(&a.data[k], &u, 4);
  }
  check_round_trip(&a, "rnd", ext);
}

/* --------------------------------------------------------------- PFM */

static void test_pfm_layout(void) {
  phx_image a;
  char err[512];
  size_t len;
  unsigned char *f;
  const char *path = tmp_path("layout.pfm"), *hdr = "PF\n5 3\n-1.0\n";
  int b;
  phx_image_alloc(&a, 5, 3, 3);
  fill(&a);
  CHECK(phx_image_write(&a, path, err, sizeof err) == PHX_OK);
  f = slurp(path, &len);
  CHECK(f && len == strlen(hdr) + 5 * 3 * 3 * 4);
  if (f && len == strlen(hdr) + 5 * 3 * 3 * 4) {
    const unsigned char *data = f + strlen(hdr);
    CHECK(memcmp(f, hdr, strlen(hdr)) == 0);
    /* PFM's first stored row is the bottom one: the top-row marker is in the last row. */
    for (b = 0; b < 3; b++) CHECK(le_f32(data + ((2 * 5 + 1) * 3 + b) * 4) == 1000.0f + b);
    CHECK(le_f32(data + 0) == *px(&a, 0, 2, 0));
  }
  free(f);
  phx_image_free(&a);

  /* one band is "Pf" */
  phx_image_alloc(&a, 2, 2, 1);
  path = tmp_path("grey.pfm");
  CHECK(phx_image_write(&a, path, err, sizeof err) == PHX_OK);
  f = slurp(path, &len);
  CHECK(f && len >= 3 && memcmp(f, "Pf\n2 2\n-1.0\n", 12) == 0);
  free(f);
  phx_image_free(&a);

  /* a big-endian file (positive scale), hand-written: 2x1, bottom row first (one row). */
  {
    static const unsigned char be[] = {'P',  'f',  '\n', '2', ' ', '1',  '\n', '1', '.', '0',
                                       '\n', 0x3f, 0x80, 0,   0,   0x40, 0x00, 0,   0};
    phx_image r;
    path = tmp_path("be.pfm");
    spill(path, be, sizeof be);
    CHECK(phx_image_read(&r, path, err, sizeof err) == PHX_OK);
    CHECK(r.width == 2 && r.height == 1 && r.bands == 1 && r.data && r.data[0] == 1.0f &&
          r.data[1] == 2.0f);
    phx_image_free(&r);
  }
  /* a two-row little-endian file: stored row 0 is the image's bottom row */
  {
    static const unsigned char le[] = {'P', 'f', ' ', '1',  ' ',  '2', ' ', '-', '1',
                                       ' ', 0,   0,   0x80, 0x3f, 0,   0,   0,   0x40};
    phx_image r;
    path = tmp_path("le2.pfm");
    spill(path, le, sizeof le);
    CHECK(phx_image_read(&r, path, err, sizeof err) == PHX_OK);
    CHECK(r.width == 1 && r.height == 2 && r.data && r.data[0] == 2.0f && r.data[1] == 1.0f);
    phx_image_free(&r);
  }
}

/* --------------------------------------------------------------- NPY */

static int have_numpy(void) {
  return access("/usr/bin/python3", X_OK) == 0 &&
         system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") == 0;
}

static void test_npy_layout(void) {
  phx_image a, r;
  char err[512], cmd[1024];
  size_t len;
  unsigned char *f;
  const char *path = tmp_path("layout.npy");
  static const char *dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (3, 5, 2), }";
  phx_image_alloc(&a, 5, 3, 2);
  fill(&a);
  CHECK(phx_image_write(&a, path, err, sizeof err) == PHX_OK);
  f = slurp(path, &len);
  CHECK(f && len > 10);
  if (f && len > 10) {
    size_t hlen = f[8] | (size_t)f[9] << 8;
    CHECK(memcmp(f, "\x93NUMPY\x01\x00", 8) == 0);
    CHECK((10 + hlen) % 64 == 0 && f[10 + hlen - 1] == '\n');
    CHECK(memcmp(f + 10, dict, strlen(dict)) == 0);
    CHECK(len == 10 + hlen + 5 * 3 * 2 * 4);
    if (len == 10 + hlen + 5 * 3 * 2 * 4) {
      const unsigned char *data = f + 10 + hlen;
      /* C order, row 0 first: element [0, 1, b] is the 2nd pixel of the file */
      CHECK(le_f32(data + (1 * 2 + 0) * 4) == 1000.0f);
      CHECK(le_f32(data + (1 * 2 + 1) * 4) == 1001.0f);
      CHECK(le_f32(data + ((2 * 5 + 4) * 2 + 1) * 4) == *px(&a, 4, 2, 1));
    }
  }
  free(f);

  if (!have_numpy()) {
    printf("SKIP npy.numpy: /usr/bin/python3 with numpy is not available; the byte-level "
           "layout checks above still ran\n");
    phx_image_free(&a);
    return;
  }
  /* NumPy reads what we wrote, as the eye sees it ... */
  snprintf(
      cmd, sizeof cmd,
      "/usr/bin/python3 -c \"import numpy as np, sys; a = np.load(sys.argv[1]); "
      "ok = a.shape == (3, 5, 2) and a.dtype == np.dtype('<f4') and a[0, 1, 0] == 1000 "
      "and a[0, 1, 1] == 1001 and a[2, 4, 1] == np.float32(%.9g); sys.exit(0 if ok else 1)\" %s",
      (double)*px(&a, 4, 2, 1), path);
  CHECK_MSG(system(cmd) == 0, "numpy disagrees on %s", path);
  phx_image_free(&a);

  /* ... and we read what NumPy writes: 2D f8, Fortran order f4, big-endian f4. */
  snprintf(
      cmd, sizeof cmd,
      "/usr/bin/python3 -c \"import numpy as np, sys; d = sys.argv[1]; "
      "np.save(d + '/np2d.npy', np.arange(15, dtype='<f8').reshape(3, 5)); "
      "np.save(d + '/npfort.npy', np.asfortranarray(np.arange(30, dtype='<f4').reshape(3, 5, 2))); "
      "np.save(d + '/npbig.npy', np.arange(30, dtype='>f4').reshape(3, 5, 2))\" %s",
      tmpdir);
  CHECK(system(cmd) == 0);
  {
    static const char *names[3] = {"np2d.npy", "npfort.npy", "npbig.npy"};
    int n, i, j, k;
    for (n = 0; n < 3; n++) {
      const char *p = tmp_path(names[n]);
      int rc = phx_image_read(&r, p, err, sizeof err), bad = 0;
      CHECK_MSG(rc == PHX_OK, "%s", err);
      if (rc != PHX_OK) continue;
      CHECK(r.width == 5 && r.height == 3 && r.bands == (n == 0 ? 1 : 2));
      for (j = 0; j < r.height; j++)
        for (i = 0; i < r.width; i++)
          for (k = 0; k < r.bands; k++)
            if (*px(&r, i, j, k) != (float)((j * 5 + i) * r.bands + k)) bad++;
      CHECK_MSG(bad == 0, "%s: %d values differ", p, bad);
      phx_image_free(&r);
    }
  }
}

/* --------------------------------------------------------------- PNG */

typedef struct png_result {
  int ok, width, height, color_type, bit_depth, srgb;
  unsigned char *pixels; /* rows top to bottom */
} png_result;

static void png_read_error(png_structp p, png_const_charp msg) {
  (void)msg;
  longjmp(png_jmpbuf(p), 1);
}

/* Decoded independently of phx_image, with libpng's low-level API. */
static png_result read_png_raw(const char *path) {
  png_result res;
  FILE *volatile f = fopen(path, "rb");
  png_structp p = NULL;
  png_infop info = NULL;
  memset(&res, 0, sizeof res);
  if (!f) return res;
  p = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, png_read_error, NULL);
  info = p ? png_create_info_struct(p) : NULL;
  if (!info || setjmp(png_jmpbuf(p))) {
    png_destroy_read_struct(&p, &info, NULL);
    fclose(f);
    free(res.pixels);
    res.pixels = NULL;
    res.ok = 0;
    return res;
  }
  png_init_io(p, f);
  png_read_info(p, info);
  res.width = (int)png_get_image_width(p, info);
  res.height = (int)png_get_image_height(p, info);
  res.color_type = png_get_color_type(p, info);
  res.bit_depth = png_get_bit_depth(p, info);
  res.srgb = png_get_valid(p, info, PNG_INFO_sRGB) != 0;
  {
    size_t rowbytes = png_get_rowbytes(p, info);
    int j;
    png_bytep *rows = (png_bytep *)malloc(sizeof(png_bytep) * (size_t)res.height);
    res.pixels = (unsigned char *)malloc(rowbytes * (size_t)res.height);
    for (j = 0; j < res.height; j++) rows[j] = res.pixels + rowbytes * (size_t)j;
    png_read_image(p, rows);
    free(rows);
  }
  png_read_end(p, NULL);
  png_destroy_read_struct(&p, &info, NULL);
  fclose(f);
  res.ok = 1;
  return res;
}

static int expected_byte(float v) {
  double c = v != v ? 0 : v < 0 ? 0 : v > 1 ? 1 : v;
  return (int)floor(c * 255.0 + 0.5);
}

static void test_png(void) {
  static const int color_type[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                                    PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGBA};
  int bands;
  for (bands = 1; bands <= 4; bands++) {
    phx_image a, r;
    char name[32], err[512];
    const char *path;
    png_result res;
    int i, j, b, bad = 0, w = 23, h = 13;
    snprintf(name, sizeof name, "img%d.png", bands);
    path = tmp_path(name);
    phx_image_alloc(&a, w, h, bands);
    for (j = 0; j < h; j++)
      for (i = 0; i < w; i++)
        for (b = 0; b < bands; b++) {
          int k = (j * w + i) * bands + b;
          float v = ((float)(k % 256) + 0.25f) / 255.0f;
          if (k % 37 == 5) v = -0.5f;
          if (k % 41 == 7) v = 3.0f;
          if (k % 43 == 9) v = NAN;
          *px(&a, i, j, b) = v;
        }
    for (b = 0; b < bands; b++) *px(&a, 1, 0, b) = 1.0f; /* top-row marker */
    CHECK_MSG(phx_image_write(&a, path, err, sizeof err) == PHX_OK, "%s", err);
    res = read_png_raw(path);
    CHECK_MSG(res.ok, "libpng cannot read %s", path);
    if (res.ok) {
      CHECK(res.width == w && res.height == h && res.bit_depth == 8 &&
            res.color_type == color_type[bands] && res.srgb);
      for (j = 0; j < h; j++)
        for (i = 0; i < w; i++)
          for (b = 0; b < bands; b++)
            if (res.pixels[((size_t)j * w + i) * bands + b] != expected_byte(*px(&a, i, j, b)))
              bad++;
      CHECK_MSG(bad == 0, "%s: %d bytes differ from round(255 clamp(v))", path, bad);
      for (b = 0; b < bands; b++) CHECK(res.pixels[1 * bands + b] == 255); /* PNG row 0 = top */
    }
    free(res.pixels);
    /* phx_image_read gives byte / 255 */
    CHECK_MSG(phx_image_read(&r, path, err, sizeof err) == PHX_OK, "%s", err);
    if (r.data) {
      CHECK(r.width == w && r.height == h && r.bands == bands);
      for (bad = 0, j = 0; j < h; j++)
        for (i = 0; i < w; i++)
          for (b = 0; b < bands; b++)
            if (*px(&r, i, j, b) != (float)expected_byte(*px(&a, i, j, b)) / 255.0f) bad++;
      CHECK_MSG(bad == 0, "%s: %d values read back differ", path, bad);
    }
    phx_image_free(&r);
    phx_image_free(&a);
  }
}

/* --------------------------------------------------------------- EXR */

/* Writes an EXR with OpenEXRCore directly (not through phx_image), from planar values
 * vals[(c * h + y) * w + x], y = 0 the top line (data window min.y). */
static int write_exr_direct(const char *path, int w, int h, int ox, int oy, int nch,
                            const char *const *names, exr_pixel_type_t type, exr_compression_t comp,
                            const float *vals) {
  exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
  exr_context_t ctxt;
  exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
  exr_attr_box2i_t dw;
  int part, c, y, lines, started = 0, ok = 1;
  if (exr_start_write(&ctxt, path, EXR_WRITE_FILE_DIRECTLY, &init) != EXR_ERR_SUCCESS) return 0;
  ok = exr_add_part(ctxt, "x", EXR_STORAGE_SCANLINE, &part) == EXR_ERR_SUCCESS;
  ok = ok && exr_initialize_required_attr_simple(ctxt, part, w, h, comp) == EXR_ERR_SUCCESS;
  dw.min.x = ox;
  dw.min.y = oy;
  dw.max.x = ox + w - 1;
  dw.max.y = oy + h - 1;
  ok = ok && exr_set_data_window(ctxt, part, &dw) == EXR_ERR_SUCCESS;
  for (c = 0; ok && c < nch; c++)
    ok = exr_add_channel(ctxt, part, names[c], type, EXR_PERCEPTUALLY_LINEAR, 1, 1) ==
         EXR_ERR_SUCCESS;
  ok = ok && exr_write_header(ctxt) == EXR_ERR_SUCCESS;
  ok = ok && exr_get_scanlines_per_chunk(ctxt, part, &lines) == EXR_ERR_SUCCESS;
  for (y = oy; ok && y < oy + h; y += lines) {
    exr_chunk_info_t ci;
    ok = exr_write_scanline_chunk_info(ctxt, part, y, &ci) == EXR_ERR_SUCCESS;
    if (ok && !started)
      ok = exr_encoding_initialize(ctxt, part, &ci, &enc) == EXR_ERR_SUCCESS, started = 1;
    else if (ok)
      ok = exr_encoding_update(ctxt, part, &ci, &enc) == EXR_ERR_SUCCESS;
    for (c = 0; ok && c < enc.channel_count; c++) {
      int k, src = -1;
      for (k = 0; k < nch; k++)
        if (!strcmp(names[k], enc.channels[c].channel_name)) src = k;
      enc.channels[c].encode_from_ptr =
          (const uint8_t *)(vals + ((size_t)src * h + (size_t)(ci.start_y - oy)) * w);
      enc.channels[c].user_pixel_stride = 4;
      enc.channels[c].user_line_stride = 4 * w;
      enc.channels[c].user_bytes_per_element = 4;
      enc.channels[c].user_data_type = EXR_PIXEL_FLOAT;
    }
    ok = ok && exr_encoding_choose_default_routines(ctxt, part, &enc) == EXR_ERR_SUCCESS;
    ok = ok && exr_encoding_run(ctxt, part, &enc) == EXR_ERR_SUCCESS;
  }
  if (started) exr_encoding_destroy(ctxt, &enc);
  return exr_finish(&ctxt) == EXR_ERR_SUCCESS && ok;
}

/* The channel names of part 0, in file order, joined by commas. */
static void exr_channel_list(const char *path, char *out, size_t n) {
  exr_context_t ctxt;
  const exr_attr_chlist_t *chl;
  int c;
  out[0] = '\0';
  if (exr_start_read(&ctxt, path, NULL) != EXR_ERR_SUCCESS) return;
  if (exr_get_channels(ctxt, 0, &chl) == EXR_ERR_SUCCESS)
    for (c = 0; c < chl->num_channels; c++) {
      size_t l = strlen(out);
      snprintf(out + l, n - l, "%s%s:%s", c ? "," : "", chl->entries[c].name.str,
               chl->entries[c].pixel_type == EXR_PIXEL_FLOAT ? "f" : "h");
    }
  exr_finish(&ctxt);
}

/* A file written directly, read back: expect the band of each channel given by
 * band_of[] (index into names) and the top line at row 0. */
static void exr_direct_case(const char *name, int nch, const char *const *names, const int *band_of,
                            exr_pixel_type_t type, exr_compression_t comp) {
  const int w = 4, h = 19, ox = -3, oy = 20; /* 19 lines: more than one ZIP chunk of 16 */
  float vals[4 * 19 * 4];
  phx_image r;
  char err[512];
  const char *path = tmp_path(name);
  int c, x, y, bad = 0;
  for (c = 0; c < nch; c++)
    for (y = 0; y < h; y++)
      for (x = 0; x < w; x++) /* multiples of 1/4 below 2048: exact in half */
        vals[(c * h + y) * w + x] = (float)(c * 100 + y * 4 + x) * 0.25f - 8.0f;
  for (c = 0; c < nch; c++) vals[(c * h + 0) * w + 1] = 500.0f + (float)c; /* top line marker */
  CHECK_MSG(write_exr_direct(path, w, h, ox, oy, nch, names, type, comp, vals), "%s", path);
  CHECK_MSG(phx_image_read(&r, path, err, sizeof err) == PHX_OK, "%s", err);
  if (!r.data) return;
  CHECK(r.width == w && r.height == h && r.bands == nch);
  for (c = 0; c < nch; c++) {
    int src = band_of[c];
    CHECK_MSG(*px(&r, 1, 0, c) == 500.0f + (float)src, "%s band %d: marker %g", path, c,
              (double)*px(&r, 1, 0, c));
    for (y = 0; y < h; y++)
      for (x = 0; x < w; x++)
        if (*px(&r, x, y, c) != vals[(src * h + y) * w + x]) bad++;
  }
  CHECK_MSG(bad == 0, "%s: %d values differ", path, bad);
  phx_image_free(&r);
}

static void test_exr_layout(void) {
  static const char *const abgr[4] = {"A", "B", "G", "R"}, *const y1[1] = {"Y"},
                           *const ay[2] = {"A", "Y"}, *const other[2] = {"depth", "Z"},
                           *const gr[2] = {"G", "R"};
  static const int abgr_band[4] = {3, 2, 1, 0}, y1_band[1] = {0}, ay_band[2] = {1, 0},
                   other_band[2] = {1, 0}, gr_band[2] = {1, 0};
  static const char *expect[5] = {"", "Y:f", "G:f,R:f", "B:f,G:f,R:f", "A:f,B:f,G:f,R:f"};
  char list[256], err[512];
  phx_image a;
  int bands;
  /* names our writer gives, as OpenEXRCore lists them (alphabetically) */
  for (bands = 1; bands <= 4; bands++) {
    char name[32];
    snprintf(name, sizeof name, "names%d.exr", bands);
    phx_image_alloc(&a, 3, 2, bands);
    CHECK(phx_image_write(&a, tmp_path(name), err, sizeof err) == PHX_OK);
    exr_channel_list(tmp_path(name), list, sizeof list);
    CHECK_MSG(!strcmp(list, expect[bands]), "%d bands: channels %s", bands, list);
    phx_image_free(&a);
  }
  phx_image_alloc(&a, 3, 2, 12);
  CHECK(phx_image_write(&a, tmp_path("names12.exr"), err, sizeof err) == PHX_OK);
  exr_channel_list(tmp_path("names12.exr"), list, sizeof list);
  CHECK_MSG(!strncmp(list, "band000:f,band001:f,band002:f,", 30) && strstr(list, ",band011:f") &&
                !strstr(list, "band012"),
            "channels %s", list);
  phx_image_free(&a);

  /* files from OpenEXRCore itself: data window not at the origin, half and float,
   * channel order rules, top line = row 0 */
  exr_direct_case("abgr.exr", 4, abgr, abgr_band, EXR_PIXEL_FLOAT, EXR_COMPRESSION_NONE);
  exr_direct_case("abgr_half.exr", 4, abgr, abgr_band, EXR_PIXEL_HALF, EXR_COMPRESSION_ZIP);
  exr_direct_case("y.exr", 1, y1, y1_band, EXR_PIXEL_HALF, EXR_COMPRESSION_NONE);
  exr_direct_case("ay.exr", 2, ay, ay_band, EXR_PIXEL_FLOAT, EXR_COMPRESSION_ZIP);
  exr_direct_case("gr.exr", 2, gr, gr_band, EXR_PIXEL_FLOAT, EXR_COMPRESSION_RLE);
  /* not all R, G, B, A or Y, A: file order, which is "Z" before "depth" */
  /* (not ZIPS: OpenEXRCore 3.1's encoder corrupts a chunk whose deflated size equals its
   * raw size, openexr issue #2306, which these 32-byte lines hit) */
  exr_direct_case("other.exr", 2, other, other_band, EXR_PIXEL_FLOAT, EXR_COMPRESSION_NONE);
}

/* ------------------------------------------------------------- errors */

static void check_fails(const char *path, int expect_status, const char *what) {
  phx_image r;
  char err[512];
  int rc;
  memset(err, 'x', sizeof err);
  r.data = (float *)&rc; /* garbage in: must come back empty */
  rc = phx_image_read(&r, path, err, sizeof err);
  CHECK_MSG(rc < 0, "%s: read succeeded (%s)", path, what);
  if (expect_status)
    CHECK_MSG(rc == expect_status, "%s: status %d, want %d (%s)", path, rc, expect_status, what);
  CHECK_MSG(is_error_line(err, path), "%s: bad error line '%s' (%s)", path, err, what);
  CHECK(r.data == NULL && r.width == 0);
  if (rc == PHX_OK) phx_image_free(&r);
}

/* Every prefix of a good file must fail to read, with one line, without a crash; the
 * last tail_ok bytes may be missing (a PNG without its IEND chunk still decodes). */
static void truncations(const char *good, const char *name, size_t step, size_t tail_ok) {
  size_t len, n;
  unsigned char *f = slurp(good, &len);
  const char *path = tmp_path(name);
  int failed = 0, tried = 0;
  CHECK(f != NULL);
  for (n = 0; f && n < len; n += (n < 64 ? 1 : step)) {
    phx_image r;
    char err[512];
    int rc;
    spill(path, f, n);
    rc = phx_image_read(&r, path, err, sizeof err);
    tried++;
    if ((rc < 0 && is_error_line(err, path) && r.data == NULL) ||
        (rc == PHX_OK && n + tail_ok >= len && r.data != NULL))
      failed++;
    else
      fprintf(stderr, "%s: prefix of %zu of %zu bytes: rc %d, '%s'\n", good, n, len, rc, err);
    phx_image_free(&r);
  }
  CHECK_MSG(failed == tried, "%s: %d of %d truncations did not fail cleanly", good, tried - failed,
            tried);
  free(f);
}

static void test_errors(void) {
  phx_image a, bad;
  char err[512], want[512];
  const char *path;
  int rc;
  phx_image_alloc(&a, 4, 3, 3);
  fill(&a);

  path = tmp_path("out.xyz");
  rc = phx_image_write(&a, path, err, sizeof err);
  snprintf(want, sizeof want, "%s: cannot write .xyz (use .exr, .pfm, .npy or .png)", path);
  CHECK(rc == PHX_E_INVALID);
  CHECK_MSG(!strcmp(err, want), "'%s'", err);
  path = tmp_path("noext");
  CHECK(phx_image_write(&a, path, err, sizeof err) == PHX_E_INVALID && is_error_line(err, path));
  path = tmp_path("dir.d/noext");
  CHECK(phx_image_write(&a, path, err, sizeof err) == PHX_E_INVALID && is_error_line(err, path));
  path = tmp_path("out.npy.bak");
  CHECK(phx_image_write(&a, path, err, sizeof err) == PHX_E_INVALID && strstr(err, ".bak ("));
  check_fails(tmp_path("in.xyz"), PHX_E_INVALID, "unknown extension");
  /* extensions are case-insensitive */
  CHECK(phx_image_write(&a, tmp_path("UPPER.EXR"), err, sizeof err) == PHX_OK);
  CHECK(phx_image_write(&a, tmp_path("Upper.Npy"), err, sizeof err) == PHX_OK);
  {
    phx_image r;
    CHECK(phx_image_read(&r, tmp_path("UPPER.EXR"), err, sizeof err) == PHX_OK &&
          same_bits(&a, &r));
    phx_image_free(&r);
  }

  /* band counts a format cannot hold */
  {
    phx_image two, five;
    phx_image_alloc(&two, 2, 2, 2);
    phx_image_alloc(&five, 2, 2, 5);
    path = tmp_path("two.pfm");
    CHECK(phx_image_write(&two, path, err, sizeof err) == PHX_E_INVALID &&
          is_error_line(err, path));
    CHECK(access(path, F_OK) != 0);
    path = tmp_path("five.png");
    CHECK(phx_image_write(&five, path, err, sizeof err) == PHX_E_INVALID &&
          is_error_line(err, path));
    round_trip(".exr", 2, 2, 5);
    round_trip(".npy", 2, 2, 5);
    phx_image_free(&two);
    phx_image_free(&five);
  }
  /* an empty image */
  memset(&bad, 0, sizeof bad);
  path = tmp_path("empty.npy");
  CHECK(phx_image_write(&bad, path, err, sizeof err) == PHX_E_INVALID && is_error_line(err, path));
  CHECK(phx_image_alloc(&bad, 0, 3, 1) == PHX_E_INVALID && bad.data == NULL);
  CHECK(phx_image_alloc(&bad, 3, 3, PHX_IMAGE_MAX_BANDS + 1) == PHX_E_INVALID);
  CHECK(phx_image_alloc(&bad, 65536, 65536, 1) == PHX_E_INVALID);

  /* unwritable paths: a missing directory, and a directory in the way (kept intact) */
  {
    static const char *exts[4] = {".exr", ".pfm", ".npy", ".png"};
    int k;
    char name[64];
    mkdir(tmp_path("adir.exr"), 0700);
    mkdir(tmp_path("adir.pfm"), 0700);
    mkdir(tmp_path("adir.npy"), 0700);
    mkdir(tmp_path("adir.png"), 0700);
    for (k = 0; k < 4; k++) {
      snprintf(name, sizeof name, "missing/out%s", exts[k]);
      path = tmp_path(name);
      rc = phx_image_write(&a, path, err, sizeof err);
      CHECK_MSG(rc == PHX_E_IO && is_error_line(err, path), "%s: rc %d '%s'", path, rc, err);
      snprintf(name, sizeof name, "adir%s", exts[k]);
      path = tmp_path(name);
      rc = phx_image_write(&a, path, err, sizeof err);
      CHECK_MSG(rc == PHX_E_IO && is_error_line(err, path), "%s: rc %d '%s'", path, rc, err);
      {
        struct stat st;
        CHECK_MSG(stat(path, &st) == 0 && S_ISDIR(st.st_mode), "%s was removed", path);
      }
      check_fails(path, PHX_E_IO, "a directory");
      snprintf(name, sizeof name, "nosuchfile%s", exts[k]);
      check_fails(tmp_path(name), PHX_E_IO, "missing file");
    }
    printf("sample error line: %s\n", err);
  }

  /* truncated files, every prefix */
  CHECK(phx_image_write(&a, tmp_path("good.pfm"), err, sizeof err) == PHX_OK);
  CHECK(phx_image_write(&a, tmp_path("good.npy"), err, sizeof err) == PHX_OK);
  CHECK(phx_image_write(&a, tmp_path("good.exr"), err, sizeof err) == PHX_OK);
  CHECK(phx_image_write(&a, tmp_path("good.png"), err, sizeof err) == PHX_OK);
  truncations(tmp_path("good.pfm"), "cut.pfm", 1, 0);
  truncations(tmp_path("good.npy"), "cut.npy", 1, 0);
  truncations(tmp_path("good.exr"), "cut.exr", 1, 0);
  truncations(tmp_path("good.png"), "cut.png", 1, 12);
  {
    phx_image big;
    phx_image_alloc(&big, 37, 41, 4);
    fill(&big);
    CHECK(phx_image_write(&big, tmp_path("big.exr"), err, sizeof err) == PHX_OK);
    truncations(tmp_path("big.exr"), "cutbig.exr", 97, 0);
    phx_image_free(&big);
  }

  /* corrupt headers */
  {
    static const struct {
      const char *name, *text;
      size_t len;
      const char *needle;
    } cases[] = {
#define C_(name, text, needle) {name, text, sizeof(text) - 1, needle}
        C_("magic.pfm", "P6\n4 3\n255\n", "not a PFM"),
        C_("scale.pfm", "PF\n1 1\nabc\n0000000000000000", "scale"),
        C_("zero.pfm", "PF\n0 1\n-1\n", "width"),
        C_("huge.pfm", "PF\n999999999 999999999\n-1\n", "size"),
        C_("huge2.pfm", "Pf\n40000 40000\n-1\nxxxx", "truncated"),
        C_("magic.npy", "\x93NUMPX\x01\x00\x10\x00{}              \n", "magic"),
        C_("version.npy", "\x93NUMPY\x09\x00\x10\x00{}              \n", "version"),
        C_("dtype.npy",
           "\x93NUMPY\x01\x00\x3c\x00"
           "{'descr': '<i4', 'fortran_order': False, 'shape': (1, 1), }\n",
           "dtype"),
        C_("shape4.npy",
           "\x93NUMPY\x01\x00\x42\x00"
           "{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1, 1, 1), }\n",
           "shape"),
        C_("shape1.npy",
           "\x93NUMPY\x01\x00\x3a\x00"
           "{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }\n",
           "shape"),
        C_("order.npy",
           "\x93NUMPY\x01\x00\x3c\x00"
           "{'descr': '<f4', 'fortran_order': maybe, 'shape': (1, 1), }\n",
           "fortran_order"),
        C_("hlen.npy", "\x93NUMPY\x01\x00\xff\x7f{'descr': '<f4'}", "header"),
        C_("short.npy",
           "\x93NUMPY\x01\x00\x40\x00"
           "{'descr': '<f4', 'fortran_order': False, 'shape': (100, 100), }\nxxxx",
           "truncated"),
        C_("garbage.exr", "this is not an OpenEXR file, not at all, not even close...........", ""),
        C_("magic.exr", "\x76\x2f\x31\x01\x02\x00\x00\x00garbage after a good magic number", ""),
        C_("empty.exr", "", ""),
        C_("empty.npy", "", ""),
        C_("empty.pfm", "", ""),
        C_("empty.png", "", ""),
        C_("garbage.png", "\x89PNG\r\n\x1a\nnot really", ""),
    };
#undef C_
    size_t k;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
      phx_image r;
      path = tmp_path(cases[k].name);
      spill(path, cases[k].text, cases[k].len);
      rc = phx_image_read(&r, path, err, sizeof err);
      CHECK_MSG(rc == PHX_E_FORMAT && is_error_line(err, path) &&
                    strstr(err + strlen(path), cases[k].needle),
                "%s: rc %d '%s'", path, rc, err);
      CHECK(r.data == NULL);
      if (getenv("VERBOSE")) printf("  %s\n", err);
      phx_image_free(&r);
    }
    printf("sample error line: %s\n", err);
  }
  /* compressed files from OpenEXRCore (test_exr_layout): every prefix fails too */
  truncations(tmp_path("abgr_half.exr"), "cut_zip.exr", 1, 0);
  truncations(tmp_path("gr.exr"), "cut_rle.exr", 1, 0);
  /* a flipped byte anywhere in an EXR must not crash (it may decode garbage) */
  for (rc = 0; rc < 3; rc++) {
    static const char *flips[3] = {"big.exr", "abgr_half.exr", "gr.exr"};
    size_t len, k;
    unsigned char *f = slurp(tmp_path(flips[rc]), &len);
    for (k = 0; f && k < len; k += (rc == 0 ? 13 : 1)) {
      phx_image r;
      f[k] ^= 0x5a;
      spill(tmp_path("flip.exr"), f, len);
      f[k] ^= 0x5a;
      if (phx_image_read(&r, tmp_path("flip.exr"), err, sizeof err) < 0)
        CHECK_MSG(is_error_line(err, tmp_path("flip.exr")) && r.data == NULL, "'%s'", err);
      phx_image_free(&r);
    }
    free(f);
  }
  phx_image_free(&a);
}

/* ------------------------------------------------------------- display */

static double srgb(double c) {
  return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1 / 2.4) - 0.055;
}

static void test_display(void) {
  phx_image in, out;
  phx_display_desc d;
  float vals[8] = {0.5f, 2.0f, -1.0f, NAN, 0.002f, 0.0f, 1.0f, INFINITY};
  int k;
  phx_image_alloc(&in, 8, 1, 1);
  phx_image_alloc(&out, 8, 1, 1);
  memcpy(in.data, vals, sizeof vals);
  CHECK(phx_image_to_display(&out, &in, NULL) == PHX_OK);
  CHECK(NEAR(out.data[0], 0.7353569830524495, 1e-6)); /* sRGB(0.5), by hand */
  CHECK(out.data[1] == 1.0f && out.data[2] == 0.0f && out.data[3] == 0.0f);
  CHECK(NEAR(out.data[4], 12.92 * 0.002, 1e-7) && out.data[5] == 0 && out.data[6] == 1 &&
        out.data[7] == 1);
  memset(&d, 0, sizeof d);
  d.mode = PHX_DISPLAY_RADIANCE;
  CHECK(phx_image_to_display(&out, &in, &d) == PHX_OK);
  CHECK(NEAR(out.data[0], srgb(0.5 / 1.5), 1e-6) && NEAR(out.data[1], srgb(2.0 / 3.0), 1e-6));
  CHECK(out.data[2] == 0 && out.data[3] == 0 && out.data[5] == 0 && out.data[7] == 1.0f);
  CHECK(NEAR(out.data[6], 0.7353569830524495, 1e-6));
  d.linear = 1;
  d.exposure = 2;
  CHECK(phx_image_to_display(&out, &in, &d) == PHX_OK);
  CHECK(NEAR(out.data[0], 0.5, 1e-7) && NEAR(out.data[6], 2.0 / 3.0, 1e-7));
  d.exposure = -1;
  CHECK(phx_image_to_display(&out, &in, &d) == PHX_E_INVALID);
  d.exposure = 0;
  d.mode = 7;
  CHECK(phx_image_to_display(&out, &in, &d) == PHX_E_INVALID);
  /* in place */
  CHECK(phx_image_to_display(&in, &in, NULL) == PHX_OK &&
        NEAR(in.data[0], 0.7353569830524495, 1e-6));
  phx_image_free(&in);
  phx_image_free(&out);

  /* alpha: the last of 4 bands is only clamped */
  phx_image_alloc(&in, 1, 1, 4);
  phx_image_alloc(&out, 1, 1, 4);
  for (k = 0; k < 4; k++) in.data[k] = 0.5f;
  memset(&d, 0, sizeof d);
  d.alpha = 1;
  d.mode = PHX_DISPLAY_RADIANCE;
  CHECK(phx_image_to_display(&out, &in, &d) == PHX_OK);
  CHECK(NEAR(out.data[0], srgb(1.0 / 3.0), 1e-6) && out.data[3] == 0.5f);
  phx_image_free(&out);
  phx_image_alloc(&out, 1, 1, 3);
  CHECK(phx_image_to_display(&out, &in, &d) == PHX_E_INVALID);
  phx_image_free(&out);
  phx_image_free(&in);
}

/* ------------------------------------------------------------- compare */

static void test_compare(void) {
  phx_image a, b, c;
  phx_image_diff d;
  /* one band, 2x2: a single difference of 2 at the bottom right */
  phx_image_alloc(&a, 2, 2, 1);
  phx_image_alloc(&b, 2, 2, 1);
  a.data[0] = 1, a.data[1] = 2, a.data[2] = 3, a.data[3] = 4;
  b.data[0] = 1, b.data[1] = 2, b.data[2] = 3, b.data[3] = 6;
  CHECK(phx_image_compare(&d, &a, &b, 0) == PHX_OK);
  CHECK(NEAR(d.rmse, 1.0, 1e-15) && d.max_abs == 2 && NEAR(d.max_rel, 1.0 / 3.0, 1e-15));
  CHECK(d.mean_a == 2.5 && d.mean_b == 3.0 && d.count == 4);
  CHECK(d.max_i == 1 && d.max_j == 1 && d.max_band == 0);
  /* identical */
  CHECK(phx_image_compare(&d, &a, &a, 0) == PHX_OK);
  CHECK(d.rmse == 0 && d.max_abs == 0 && d.max_rel == 0 && d.max_i == -1 && d.max_j == -1 &&
        d.max_band == -1 && d.count == 4 && d.mean_a == 2.5);
  /* ties: the first sample in row-major order */
  b.data[0] = 3, b.data[3] = 2;
  CHECK(phx_image_compare(&d, &a, &b, 0) == PHX_OK && d.max_i == 0 && d.max_j == 0 &&
        d.max_abs == 2 && NEAR(d.rmse, sqrt(8.0 / 4.0), 1e-15));
  /* the relative floor */
  memset(a.data, 0, 16);
  memset(b.data, 0, 16);
  b.data[2] = 1e-9f;
  CHECK(phx_image_compare(&d, &a, &b, 0) == PHX_OK);
  CHECK(NEAR(d.max_rel, (double)1e-9f / PHX_IMAGE_REL_FLOOR, 1e-12) && d.max_i == 0 &&
        d.max_j == 1);
  /* NaN against a number: infinite; NaN against NaN: equal */
  a.data[0] = NAN;
  CHECK(phx_image_compare(&d, &a, &b, 0) == PHX_OK && isinf(d.max_abs) && isinf(d.rmse));
  b.data[0] = NAN;
  b.data[2] = 0;
  CHECK(phx_image_compare(&d, &a, &b, 0) == PHX_OK && d.max_abs == 0 && d.rmse == 0);
  phx_image_free(&a);
  phx_image_free(&b);

  /* two bands, 3x1: mask_nonzero drops the all-zero first pixel */
  phx_image_alloc(&a, 3, 1, 2);
  phx_image_alloc(&b, 3, 1, 2);
  a.data[2] = 1, a.data[3] = 2;
  b.data[2] = 1, b.data[3] = 3, b.data[5] = 0.5f;
  CHECK(phx_image_compare(&d, &a, &b, 0) == PHX_OK);
  CHECK(NEAR(d.rmse, sqrt(1.25 / 6), 1e-15) && d.max_abs == 1 && d.max_rel == 1.0);
  CHECK(d.mean_a == 0.5 && d.mean_b == 0.75 && d.count == 3);
  CHECK(d.max_i == 1 && d.max_j == 0 && d.max_band == 1);
  CHECK(phx_image_compare(&d, &a, &b, 1) == PHX_OK);
  CHECK(NEAR(d.rmse, sqrt(1.25 / 4), 1e-15) && d.max_abs == 1 && d.max_rel == 1.0);
  CHECK(d.mean_a == 0.75 && d.mean_b == 1.125 && d.count == 2);
  /* nothing nonzero: nothing counted */
  phx_image_alloc(&c, 3, 1, 2);
  CHECK(phx_image_compare(&d, &c, &c, 1) == PHX_OK && d.count == 0 && d.rmse == 0 &&
        d.mean_a == 0 && d.max_i == -1);
  phx_image_free(&c);

  /* size and band mismatches */
  phx_image_alloc(&c, 3, 2, 2);
  CHECK(phx_image_compare(&d, &a, &c, 0) == PHX_E_INVALID && d.count == 0 && d.max_i == -1);
  phx_image_free(&c);
  phx_image_alloc(&c, 1, 3, 2);
  CHECK(phx_image_compare(&d, &a, &c, 0) == PHX_E_INVALID);
  phx_image_free(&c);
  phx_image_alloc(&c, 3, 1, 1);
  CHECK(phx_image_compare(&d, &a, &c, 0) == PHX_E_INVALID);
  phx_image_free(&c);
  CHECK(phx_image_compare(&d, &a, NULL, 0) == PHX_E_INVALID);
  phx_image_free(&a);
  phx_image_free(&b);
}

/* ------------------------------------------------------------- main */

static void remove_tree(const char *dir) {
  DIR *d = opendir(dir);
  struct dirent *e;
  char p[512];
  struct stat st;
  if (!d) return;
  while ((e = readdir(d)) != NULL) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
    if (lstat(p, &st) == 0 && S_ISDIR(st.st_mode))
      remove_tree(p);
    else
      unlink(p);
  }
  closedir(d);
  rmdir(dir);
}

int main(void) {
  static const char *exts[3] = {".exr", ".pfm", ".npy"};
  int e, bands;
  snprintf(tmpdir, sizeof tmpdir, "/tmp/phx_test_image_XXXXXX");
  if (!mkdtemp(tmpdir)) {
    perror("mkdtemp");
    return 2;
  }
  for (e = 0; e < 3; e++)
    for (bands = 1; bands <= 4; bands++) {
      if (e == 1 && bands != 1 && bands != 3) continue; /* PFM: 1 or 3 */
      round_trip(exts[e], 5, 3, bands);
      round_trip(exts[e], 1, 1, bands);
      round_trip(exts[e], 37, 41, bands); /* several EXR chunks, the last one partial */
      round_trip_random(exts[e], 1, 1, bands, 1u);
      round_trip_random(exts[e], 4, 19, bands, 2u);
      round_trip_random(exts[e], 37, 41, bands, 3u);
    }
  test_pfm_layout();
  test_npy_layout();
  test_exr_layout();
  test_png();
  test_errors();
  test_display();
  test_compare();
  if (!getenv("KEEP"))
    remove_tree(tmpdir);
  else
    printf("kept %s\n", tmpdir);
  printf("test_image: %d checks, %d failed\n", checks, failures);
  return failures ? 1 : 0;
}
