/*
 * phx_ref.h - the accuracy references of the core (DESIGN.md "References for accuracy"):
 * built-in grids (gen.c) and the CPU reference ray caster in double precision
 * (raycast.c). Same conventions as phx.h, into which these declarations will be merged.
 *
 * Cell data layout, used by every function here: cell (i, j, k) of a block with
 * dims[0..2] points has the linear index c = i + ci * (j + cj * k), ci = dims[0] - 1,
 * cj = dims[1] - 1, and per-band arrays hold nbands values per cell, band fastest:
 * kappa[c * nbands + band].
 */
#ifndef PHX_REF_H
#define PHX_REF_H

#include "phx.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Up to 4 bands (RGBA). */
#define PHX_MAX_BANDS 4

/* ------------------------------------------------------------ built-in grids */

/*
 * A generated grid: one structured block with its own arrays (freed by phx_gen_free).
 * Cell arrays kappa (extinction) and emission, ncells * nbands each; point array density,
 * npoints. Band b of a generator's documented value v is v * (1 + b / 2).
 */
typedef struct phx_gen_grid {
  phx_block block;  /* block.xyz == xyz, id_offset 0 */
  double *xyz;      /* 3 * npoints, block point order */
  double *kappa;    /* ncells * nbands */
  double *emission; /* ncells * nbands */
  double *density;  /* npoints: exp(-4 |p - centre|^2 / r^2) over the bounds' sphere */
  int nbands;
  int64_t ncells, npoints;
  char name[16]; /* "shell", "warpedbox", "slabs" or "random" */
} phx_gen_grid;

/*
 * Builds a grid from a spec "gen:NAME[?KEY=VALUE&KEY=VALUE...]". Every generator takes
 * bands=1..4 (default 1) and linear=0|1 (default 0): with 1, density is the linear field
 * 0.2 + 0.6 u + 0.3 v - 0.2 w of the point's position (u, v, w) scaled to the bounds'
 * unit cube, which trilinear cells reproduce exactly. NAME and its keys (defaults in brackets):
 *  - shell: half a cylindrical shell, angle 0..pi, radii rin..rout, height, twisted about
 *    its axis (z) by twist degrees from bottom to top, so its faces are not planar (the
 *    paper's figures 14 and 15). ni cells along the angle, nj radial, nk along z.
 *    twist [30] (-720..720), ni [24], nj [8], nk [4], rin [0.5], rout [1], height [1].
 *    kappa = 1 + 0.5 sin(3 theta) (j + 1/2) / nj, emission = 0.5 + (k + 1/2) / nk, at the
 *    cell's untwisted centre angle theta.
 *  - warpedbox: the unit cube as n^3 cells. Interior points are displaced by
 *    (amp / pi) sin(pi x) sin(pi y + 0.5) sin(pi z + 1.1) (and its cyclic permutations for
 *    y and z); the factor sin(pi x) is exactly 0 on x = 0 and x = 1, so boundary points move
 *    only within their faces, edges stay on edges and corners are fixed. Every cell has a
 *    positive Jacobian for |amp| < 1/3. amp [0.2] (-0.3..0.3), n [8], kappa [1],
 *    emission [1] (both constant).
 *  - slabs: the unit cube as n x n x 2nz cells; z in [0, 0.5] holds material 0 and
 *    z in [0.5, 1] material 1, so the emission-absorption answer depends on the order.
 *    n [4], nz [2], kappa0 [2], emission0 [0.5], kappa1 [0.5], emission1 [2].
 *  - random: the unit cube as n^3 cells of a lattice whose every point gets Gaussian noise
 *    of sigma cell sizes per coordinate (phx_rng with the given seed); kappa is uniform in
 *    [0.5, 1.5) and emission uniform in [0, 2) per cell. n [8], seed [1], sigma [0.1]
 *    (0..1).
 * Cell counts are 1..4096 per axis, at most 2^26 points in all. Returns PHX_OK;
 * PHX_E_INVALID with a one-line message in err for an unknown generator or key, a key
 * given twice, or a value that is not a number, not an integer where one is needed, or
 * out of range; PHX_E_NOMEM. On failure *out is zeroed (phx_gen_free is still safe).
 * err may be NULL; errlen is its size in bytes (160 is enough for every message).
 */
int phx_gen_parse(phx_gen_grid *out, char *err, size_t errlen, const char *spec);

/* Frees a grid's arrays and zeroes it. NULL and zeroed grids are fine. */
void phx_gen_free(phx_gen_grid *grid);

/* ---------------------------------------------------------- transfer functions */

#define PHX_TF_MAX_NODES 4096

/*
 * A transfer function, in VTK's terms: a colour function (vtkColorTransferFunction, RGB)
 * and an opacity function (vtkPiecewiseFunction), both piecewise linear between their
 * nodes and clamped to the end nodes' values beyond them, and the opacity unit distance u
 * (vtkVolumeProperty::ScalarOpacityUnitDistance): alpha(s) is the opacity of a slab of
 * thickness u. The optical model it defines, per unit length:
 *   kappa(s) = -log(1 - alpha(s)) / u  (alpha capped at 1 - 1e-6, so kappa <= 13.8 / u),
 *   E(s)     = C(s) kappa(s)  per RGB band,
 * so a slab of constant s and length l gives out = in T + C (1 - T), T = (1 - alpha)^(l/u):
 * the continuous limit of VTK's compositing of samples of colour C and opacity alpha.
 */
typedef struct phx_tf {
  const double *color;   /* ncolor nodes (x, r, g, b), x increasing, r, g, b in [0, 1] */
  const double *opacity; /* nopacity nodes (x, alpha), x increasing, alpha in [0, 1] */
  int ncolor, nopacity;  /* 1..PHX_TF_MAX_NODES each */
  double unit_distance;  /* u > 0, in the grid's length unit */
} phx_tf;

/* PHX_OK, or PHX_E_INVALID with a one-line message in err naming the first bad item. */
int phx_tf_check(phx_tf const *tf, char *err, size_t errlen);

/* The extinction kappa(s), and C(s) in rgb, of a checked transfer function. */
double phx_tf_eval(double rgb[3], const phx_tf *tf, double s);

/* The range of the nodes, from the first colour or opacity node to the last of either. */
void phx_tf_range(double range[2], const phx_tf *tf);

/* The largest opacity alpha(s) over s in [lo, hi] (lo <= hi): 0 means a cell whose
 * scalars stay in that range is invisible (and can be culled). */
double phx_tf_max_opacity(const phx_tf *tf, double lo, double hi);

/* Samples a checked transfer function at n >= 2 scalars lo + k (hi - lo) / (n - 1) into
 * out[4 k ..]: r, g, b, kappa (the GPU's table). */
void phx_tf_table(float *out, int n, const phx_tf *tf, double lo, double hi);

/*
 * Partial pre-integration (Moreland and Angel 2004): a segment whose extinction runs
 * linearly from kappa_f to kappa_b and whose colour runs linearly from C_f to C_b over
 * length l has transmittance zeta = exp(-(tau_f + tau_b) / 2) and radiance
 *   I = C_b (psi - zeta) + C_f (1 - psi),  tau = kappa l,
 *   psi(tau_f, tau_b) = int_0^1 exp(-(tau_f u + (tau_b - tau_f) u^2 / 2)) du,
 * whatever the transfer function (integrate C kappa exp(-K) by parts). phx_tf_psi fills
 * out[j * n + i] with psi at gamma_f = i / (n - 1), gamma_b = j / (n - 1), where
 * gamma = tau / (1 + tau) maps [0, inf) onto [0, 1) (gamma = 1 stands for tau = 1e6);
 * n >= 2. Each value is a composite Simpson rule of 512 intervals over the part of [0, 1]
 * where the integrand exceeds e^-40.
 */
void phx_tf_psi_table(float *out, int n);

/* psi(tau_f, tau_b) itself, as the table computes it. */
double phx_tf_psi(double tau_f, double tau_b);

/* ------------------------------------------------------- reference ray caster */

/*
 * Face models. BILINEAR: each quad face is the bilinear patch of its 4 points, the true
 * boundary of a trilinear cell. TRIANGLES: each quad face is two triangles split along
 * the diagonal through its lowest global point id, the model the GPU modes share.
 */
typedef enum phx_face_model { PHX_FACE_BILINEAR = 0, PHX_FACE_TRIANGLES = 1 } phx_face_model;

/* What an image holds per band. */
typedef enum phx_raycast_quantity {
  PHX_QUANTITY_OPTICAL_DEPTH = 0, /* tau = sum of kappa l (absorption only) */
  PHX_QUANTITY_RADIANCE = 1       /* emission + absorption, reaching the eye over 0 */
} phx_raycast_quantity;

/* A block and its data (cell layout at the top of this header). */
typedef struct phx_raycast_block {
  phx_block block;
  const double *kappa;    /* ncells * nbands extinctions, finite and >= 0; may be NULL
                           * when scalars are given (transfer-function scenes) */
  const double *emission; /* ncells * nbands, finite; NULL means 0 everywhere */
  /* Optional, for transfer-function renders: one finite scalar per point (npoints, block
   * point order), or per cell (ncells) when scalars_on_cells is nonzero. Inside a cell,
   * point scalars are interpolated trilinearly in the cell's parametric coordinates. */
  const double *scalars;
  int scalars_on_cells;
} phx_raycast_block;

/* The blocks and a BVH over each block's boundary faces (opaque). */
typedef struct phx_raycast_scene phx_raycast_scene;

/*
 * Validates the blocks and builds the scene. The scene keeps pointers to the blocks'
 * arrays (not copies): they must outlive it, unchanged. Returns PHX_OK, or
 * PHX_E_INVALID with a one-line message in err naming the first bad item: a block with
 * fewer than 2 points along an axis, a NULL array, a point that is not finite or beyond
 * 1e100 in magnitude, a kappa that is not finite or is negative, an emission that is not
 * finite (cells in index order, block by block), nbands outside 1..PHX_MAX_BANDS;
 * PHX_E_NOMEM. err may be NULL; errlen its size (200 bytes is enough).
 */
int phx_raycast_scene_create(phx_raycast_scene **out, char *err, size_t errlen,
                             const phx_raycast_block *blocks, size_t nblocks, int nbands);

/* The validation of phx_raycast_scene_create alone (the GPU methods check their input
 * with it): PHX_OK, or PHX_E_INVALID with the same message. */
int phx_raycast_check_blocks(char *err, size_t errlen,
                             const phx_raycast_block *blocks, size_t nblocks, int nbands);

void phx_raycast_scene_destroy(phx_raycast_scene *scene);

/* One cell's stretch of a ray: distances t0 <= t1 from the ray's origin. */
typedef struct phx_raycast_segment {
  double t0, t1;
  int64_t cell;  /* linear cell index in its block */
  int32_t block; /* index into the scene's blocks */
  int32_t pad_;
} phx_raycast_segment;

/*
 * Every cell the half-line origin + t dir (t >= 0; dir is normalised here, so t is a
 * distance) crosses, with entry and exit distances, sorted by t0; segments that start
 * behind the origin are clipped to t0 = 0 (a camera inside the grid works). Segments of
 * zero length appear where the ray only touches a cell. Which faces a ray crosses is
 * decided by exact orientation signs in ray coordinates (phx_orient2d_sos, and a symbolic
 * sideways shift of the ray where the tilt cannot decide), so a ray through an edge or a
 * corner is counted in exactly one of the cells there, and an origin exactly on a
 * vertex, an edge or a face (an eye inside the grid) starts in one cell.
 * Returns the number of segments written, PHX_E_RANGE when there are more than
 * max_segs (nothing useful is written), PHX_E_INVALID for a zero or non-finite dir or
 * origin, or PHX_E_NOMEM. segs must hold max_segs entries.
 */
int phx_raycast_ray(phx_raycast_segment *segs, size_t max_segs, const phx_raycast_scene *scene,
                    const double origin[3], const double dir[3], phx_face_model model);

/*
 * The ray of pixel (i, j) of a width x height image: column i from the left, row j from
 * the top, sampled at the pixel's centre, as vtkCamera frames it. With
 *   sx = (2i + 1 - width) / height,  sy = (height - 2j - 1) / height:
 *  - parallel: origin = eye + parallel_scale (sx right + sy up), dir = forward
 *    (parallel_scale is half the view height);
 *  - perspective: origin = eye, dir = normalise(forward + tan_half_angle (sx right +
 *    sy up)) (the view angle is vertical).
 * The centre pixel of an odd-sized image looks exactly along forward.
 */
void phx_raycast_pixel_ray(double origin[3], double dir[3], const phx_view *view, int width,
                           int height, int i, int j);

/* Progress of a long call: rows done out of rows in all, called once per finished row,
 * from the worker threads but never two at a time. */
typedef void (*phx_progress_fn)(void *user, int done, int total);

/* Options of phx_raycast_image. */
typedef struct phx_raycast_desc {
  int width, height;             /* pixels, both >= 1 (required) */
  phx_face_model face_model;     /* 0: bilinear */
  phx_raycast_quantity quantity; /* 0: optical depth */
  int threads;                   /* 0: 1; rows are dealt to threads round-robin */
  phx_progress_fn progress;      /* optional */
  void *progress_user;
  /* Transfer-function renders (optional): with tf set, every block needs scalars, the
   * scene 3 bands (RGB) and quantity RADIANCE; kappa and emission are then unused. Point
   * scalars vary along a ray inside a cell, and each cell segment is integrated by
   * adaptive bisection (midpoint pieces, halved until a piece and its two halves agree to
   * tf_tolerance * h / D on the transmittance and on each band of the radiance, where h
   * is the piece's length and D the diagonal of the scene's bounds; so the estimated
   * error of a whole ray is below tf_tolerance). tf_tolerance 0 means 1e-5; pieces are
   * never halved more than 24 times. Cell scalars are constant per cell: exact. */
  const phx_tf *tf;
  double tf_tolerance;
  /* Radiance behind the volume per band, seen through it (RADIANCE only); 0 default. */
  double background[PHX_MAX_BANDS];
  /* Opaque geometry (optional): width * height eye depths (along the view direction),
   * row 0 at the top; each pixel's ray stops there: its segments are clipped, nothing
   * else changes (+inf, or any depth beyond the volume, clips nothing). */
  const double *clip_depth;
} phx_raycast_desc;

typedef struct phx_raycast_stats {
  uint64_t rays;
  uint64_t segments;      /* cell segments integrated (t >= 0, zero-length ones too) */
  uint64_t boundary_hits; /* ray crossings of exterior faces (whole lines) */
  /* Walks stopped early, which happens only on tangled (self-intersecting or inverted)
   * cells: a cell with no exit, or a face crossing reached a second time (on valid cells
   * a line crosses each face point once, so a repeat would start a cycle). The rest of the
   * ray is still walked from its next exterior crossing. */
  uint64_t broken_walks;
  uint64_t long_walks; /* walks stopped after 2 ncells + 16 steps (a guard; none seen) */
  uint64_t broken_rays; /* rays with one or more broken or long walks: their pixels are
                         * approximate (cells of the ray are missing) */
  uint64_t tf_samples; /* transfer-function renders: scalar samples taken */
  /* samples whose parametric coordinates did not converge in 20 Newton steps (tangled
   * cells); they use the last iterate, clamped to the cell's parameter box */
  uint64_t tf_newton_failures;
  double seconds;      /* wall clock of the whole call */
} phx_raycast_stats;

/*
 * Renders the scene: image[(j * width + i) * nbands + band] for pixel (i, j) of
 * phx_raycast_pixel_ray, so row 0 is the top of the image. Optical depth sums kappa l;
 * radiance composites each segment back to front with T = exp(-kappa l),
 * out = in T + (E / kappa)(1 - T), 1 - T from expm1 and E l as kappa l -> 0, over
 * desc->background (or with desc->tf, the transfer function's kappa and E of the scalars,
 * integrated as described there). stats may be NULL. Returns the number of values written
 * (width * height * nbands); PHX_E_INVALID for a bad desc (or, with a tf, a block without
 * scalars, nbands other than 3 or a tf that fails phx_tf_check; without one, a block
 * without kappa); PHX_E_RANGE when image_count
 * is smaller than that; PHX_E_NOMEM. A thread that cannot start has its rows done by the
 * calling thread. image must hold width * height * nbands doubles.
 */
int phx_raycast_image(double *image, size_t image_count, phx_raycast_stats *stats,
                      const phx_raycast_scene *scene, const phx_view *view,
                      const phx_raycast_desc *desc);

#ifdef __cplusplus
}
#endif

#endif /* PHX_REF_H */
