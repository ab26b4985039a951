/*
 * tf_json.h - transfer functions for phx render --model tf: read from a JSON file in
 * ParaView's colour-map preset format, or the built-in default.
 *
 * The file is one preset object, or a list of them as ParaView's preset export writes
 * (the first is used):
 *   {"Name": "...", "ColorSpace": "RGB",
 *    "RGBPoints": [x, r, g, b, x, r, g, b, ...],
 *    "Points": [x, alpha, midpoint, sharpness, ...],
 *    "ScalarOpacityUnitDistance": u}
 * RGBPoints is required (r, g, b in [0, 1], x increasing). Points is the opacity
 * function; midpoint and sharpness must be 0.5 and 0 (linear segments, ParaView's
 * default), and without Points the opacity ramps linearly from 0 to 1 over the RGBPoints
 * range. ScalarOpacityUnitDistance is optional (phx then uses ParaView's default, the
 * approximate cell length). Colours are interpolated in RGB: a ColorSpace other than
 * "RGB" gets a warning on stderr. Other keys (Name, NanColor, ...) are ignored.
 */
#ifndef PHX_TF_JSON_H
#define PHX_TF_JSON_H

#include <stddef.h>

#include "phx.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cli_tf {
  phx_tf tf;               /* points into color and opacity */
  double *color, *opacity; /* owned */
  int has_unit_distance;   /* the file gave ScalarOpacityUnitDistance */
  char name[96];
} cli_tf;

/* Reads path. Returns 0, or -1 with a one-line message in err (naming the file). */
int cli_tf_read(cli_tf *out, const char *path, char *err, size_t errlen);

/* The default: ParaView's "Cool to Warm" nodes over [0, 1] (in RGB) and an opacity ramp
 * from 0 to 1. Returns 0, or -1 when out of memory. */
int cli_tf_default(cli_tf *out);

/* Maps the nodes' overall range [first x, last x] linearly onto [lo, hi] (hi > lo). */
void cli_tf_rescale(cli_tf *t, double lo, double hi);

void cli_tf_free(cli_tf *t);

#ifdef __cplusplus
}
#endif

#endif /* PHX_TF_JSON_H */
