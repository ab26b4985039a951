/*
 * phx_image.h - float images for `phx render` and `phx compare` (C99, no VTK).
 *
 * Layout. A phx_image holds width * height * bands floats. Pixel (i, j), column i from
 * the left and row j from the TOP of the image, band b, is
 *   data[((size_t)j * width + i) * bands + b].
 * Every format below is written and read so that row 0 is the top row of what the eye
 * sees: EXR and PNG store rows top to bottom already, NumPy's (H, W, bands) array has
 * a[0] at the top (so `np.load` gives the picture as shown), and PFM, which stores rows
 * bottom to top, is flipped on the way in and out.
 *
 * Formats, chosen by the path's extension (case-insensitive):
 *  - .exr  OpenEXR through its C API (OpenEXRCore), one scanline part, uncompressed
 *          (OpenEXRCore before 3.4.8 can corrupt ZIP chunks, openexr issue #2306),
 *          32-bit float channels. Channel names: 1 band "Y"; 2, 3, 4 bands
 *          the first ones of "R", "G", "B", "A" (2 bands are "R", "G": bands here are
 *          independent spectral bands, not grey + alpha); 5 or more bands
 *          "band000", "band001", ... (zero-padded, so that the file's alphabetical
 *          channel order is the band order). Reading takes the data window of part 0
 *          (scanline, not deep, not tiled; any compression), HALF or FLOAT channels at
 *          full resolution (UINT or subsampled channels are PHX_E_FORMAT); the
 *          bands come in R, G, B, A order when every channel is one of R, G, B, A, in
 *          Y, A order when every channel is one of Y, A, and in the file's (alphabetical)
 *          channel order otherwise.
 *  - .pfm  Portable float map: 1 band ("Pf") or 3 bands ("PF"); written little-endian
 *          (scale -1); read in either byte order.
 *  - .npy  NumPy format 1.0, dtype '<f4', shape (H, W, bands), C order. Reading also
 *          takes '<f8' / '>f4' / '>f8', shape (H, W) (one band) or (H, W, B), C or
 *          Fortran order, format versions 1.0, 2.0 and 3.0.
 *  - .png  8-bit, libpng: grey (1 band), grey + alpha (2), RGB (3), RGBA (4). The values
 *          must already be display values in [0, 1] (see phx_image_to_display): each is
 *          clamped to [0, 1] and stored as round(255 v); NaN is stored as 0. The file
 *          carries an sRGB chunk. Reading a PNG gives v / 255 with the PNG's own number
 *          of bands (libpng's simplified API: 16-bit files are reduced to 8 bits, files
 *          with another gamma are converted to sRGB, palettes are expanded).
 *
 * Errors. Every function returns PHX_OK (0) or a negative phx_status (phx.h). The file
 * functions also write a one-line message "PATH: problem" into err (errlen bytes,
 * always NUL-terminated when errlen > 0; err may be NULL when errlen is 0):
 *  - PHX_E_INVALID: an unusable image, an unknown extension, or a band count the format
 *    cannot hold (PFM: 1 or 3; PNG: 1 to 4);
 *  - PHX_E_IO: the file cannot be opened, read or written;
 *  - PHX_E_FORMAT: the file is truncated, corrupt or of an unsupported kind;
 *  - PHX_E_NOMEM: an allocation failed.
 * A failed write removes the partial file.
 */
#ifndef PHX_IMAGE_H
#define PHX_IMAGE_H

#include <stddef.h>

#include "phx.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Most bands an image may have (EXR and NPY files may carry many channels). */
#define PHX_IMAGE_MAX_BANDS 256

/* See the layout above. A zero-initialised phx_image is empty (data NULL). */
typedef struct phx_image {
  int width, height, bands;
  float *data; /* width * height * bands floats, owned (phx_image_free) */
} phx_image;

/*
 * Allocate a zeroed width x height x bands image. On failure *im is left empty.
 * Preconditions: width, height >= 1; 1 <= bands <= PHX_IMAGE_MAX_BANDS; and
 * width * height * bands <= INT_MAX (so int pixel indices never overflow).
 * Returns PHX_OK, PHX_E_INVALID (sizes) or PHX_E_NOMEM.
 */
int phx_image_alloc(phx_image *im, int width, int height, int bands);

/* Free the data and empty *im. Safe on an empty image and on NULL. */
void phx_image_free(phx_image *im);

/*
 * Write im to path, in the format named by the extension (see above). An unknown
 * extension gives PHX_E_INVALID and "PATH: cannot write .xyz (use .exr, .pfm, .npy or
 * .png)". Preconditions: im holds data (phx_image_alloc's limits); err holds errlen bytes.
 */
int phx_image_write(const phx_image *im, const char *path, char *err, size_t errlen);

/*
 * Read path (.exr, .pfm, .npy or .png, by extension) into *im, which need not be
 * initialised and is overwritten (not freed) on entry. On success *im owns new data in
 * the layout above; on failure *im is empty. A file larger than phx_image_alloc's limits
 * is PHX_E_FORMAT. err holds errlen bytes.
 */
int phx_image_read(phx_image *im, const char *path, char *err, size_t errlen);

/* --------------------------------------------------------------- display */

#define PHX_DISPLAY_INTENSITY 0 /* clamp to [0, 1] */
#define PHX_DISPLAY_RADIANCE 1  /* Reinhard tone map x / (1 + x), per band */

/*
 * How phx_image_to_display maps values; zero-initialise, 0 means the default.
 *  - mode: PHX_DISPLAY_INTENSITY (0, default) or PHX_DISPLAY_RADIANCE.
 *  - exposure: every value is multiplied by it before the mapping; 0 means 1.
 *  - alpha: nonzero makes the last band of a 2- or 4-band image an alpha band, which is
 *    only clamped to [0, 1] (no exposure, tone map or sRGB encoding). Default 0: every
 *    band is a colour band.
 *  - linear: nonzero skips the sRGB encoding. Default 0: encode (IEC 61966-2-1).
 */
typedef struct phx_display_desc {
  int mode;
  double exposure;
  int alpha;
  int linear;
} phx_display_desc;

/*
 * Map scene values to display values in [0, 1], ready for a .png: scale by the exposure,
 * map (clamp, or x / (1 + x) with negatives as 0 and +inf as 1), then sRGB-encode. NaN
 * maps to 0. out may be in (in place). desc may be NULL (all defaults).
 * Preconditions: out already allocated with in's width, height and bands
 * (PHX_E_INVALID otherwise).
 */
int phx_image_to_display(phx_image *out, const phx_image *in, const phx_display_desc *desc);

/* --------------------------------------------------------------- compare */

/* Relative differences use max(|a|, |b|, PHX_IMAGE_REL_FLOOR) as the denominator, so
 * values below 1e-6 in magnitude are compared on an absolute scale of 1e-6. */
#define PHX_IMAGE_REL_FLOOR 1e-6

/*
 * Figures over the counted samples (every band of every counted pixel):
 *  - rmse = sqrt(mean (a - b)^2); max_abs = max |a - b|;
 *  - max_rel = max |a - b| / max(|a|, |b|, PHX_IMAGE_REL_FLOOR);
 *  - mean_a, mean_b: the means of a and b;
 *  - (max_i, max_j, max_band): the first sample (row-major, top row first) of largest
 *    |a - b|, or -1, -1, -1 when no counted sample differs;
 *  - count: the number of pixels counted.
 * Two equal values (infinities included) differ by 0; a NaN against anything but a NaN,
 * or opposite infinities, differ by +inf. The means take every counted value, so a NaN or
 * an infinity shows in them. No pixel counted gives zeros everywhere.
 */
typedef struct phx_image_diff {
  double rmse, max_abs, max_rel, mean_a, mean_b;
  int max_i, max_j, max_band;
  long long count;
} phx_image_diff;

/*
 * Compare a with b. mask_nonzero != 0 counts only pixels where some band of a or of b is
 * nonzero; 0 counts every pixel. Returns PHX_OK, or PHX_E_INVALID when the sizes or band
 * counts differ or an image is empty (*out is then zeroed, with max_* = -1).
 */
int phx_image_compare(phx_image_diff *out, const phx_image *a, const phx_image *b,
                      int mask_nonzero);

#ifdef __cplusplus
}
#endif

#endif /* PHX_IMAGE_H */
