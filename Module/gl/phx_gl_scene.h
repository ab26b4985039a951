/*
 * phx_gl_scene.h - a renderer's whole frame on the GL compositor (C99): the blocks and
 * their data uploaded once, then per frame the visibility order (when the model needs
 * one), the fans, the draw. The phx tool (OSMesa) and the VTK mapper (VTK's context)
 * both render through it, so they cull, sort and draw alike.
 *
 * Recomputes only what changed: phx_gl_scene_set_blocks uploads the data,
 * phx_gl_scene_set_tf the transfer function's table (and its culling), and
 * phx_gl_scene_render classifies and sorts for its camera, unless the previous frame's
 * order and fans still hold (the same camera: see there). Errors: PHX_OK or a negative
 * phx_status, with a one-line message in err (256 bytes hold any).
 */
#ifndef PHX_GL_SCENE_H
#define PHX_GL_SCENE_H

#include "phx_gl.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct phx_gl_scene phx_gl_scene;

/* Creates the compositor in the current context (phx_gl_create) and an empty scene. */
int phx_gl_scene_create(phx_gl_scene **out, char *err, size_t errlen, phx_gl_getproc_fn getproc,
                        void *user);

/* Frees the scene and its compositor (the context must be current). NULL is fine. */
void phx_gl_scene_destroy(phx_gl_scene *scene);

/* Frees the scene when its context is gone, without a GL call (phx_gl_forget). */
void phx_gl_scene_forget(phx_gl_scene *scene);

/* The scene's compositor (for phx_gl_read, phx_gl_composite, phx_gl_renderer). */
phx_gl *phx_gl_scene_gl(phx_gl_scene *scene);

/*
 * Sets the data: blocks validated as the reference's scene (phx_raycast_check_blocks),
 * with kappa and emission of nbands bands (absorption, emission models) or scalars
 * (transfer functions), or both. Uploads the cell data and their point scalars; the
 * cells' points go up with the first frame that takes an exact segment (exact thickness,
 * covers, ties, auto's measured triangles), so frames of fans alone never hold them. The
 * scene keeps the phx_block structs (copied) and their xyz pointers, which must stay
 * valid and unchanged until the next call (the points are built from them); the other
 * arrays are not kept.
 * Whether one block's boundary is convex (so that MPVO alone is exact) is decided here.
 * What fp32 cannot carry is refused here with PHX_E_INVALID and a one-line message (the
 * CPU reference has none of these limits): a coordinate beyond 2^110 (1.3e33), a grid
 * extent (largest side of the bounds) below 2^-100 (7.9e-31). A kappa so large that the
 * sum of optical depths along a ray could overflow (above FLT_MAX / (2 ncells) per bounds
 * diagonal) is opaque at every thickness fp32 resolves and is stored as that bound, its
 * emission scaled alike (E / kappa, what an opaque cell shows, is kept); its optical depth
 * in an absorption image is then that bound, not its exact value. A kappa still beyond
 * 2^127 is refused; an emission whose radiance |E| min(diagonal, 1 / kappa) passes the
 * same bound makes phx_gl_scene_render refuse the emission model (not the others).
 */
int phx_gl_scene_set_blocks(phx_gl_scene *scene, char *err, size_t errlen,
                            const phx_raycast_block *blocks, size_t nblocks, int nbands);

/*
 * The transfer function of PHX_GL_TF (checked by phx_tf_check): a table of table_size
 * texels (0: 4096) over its nodes' range, and the culling of cells whose corner scalars
 * map to zero opacity. Needs scalars in the blocks. NULL clears it.
 */
int phx_gl_scene_set_tf(phx_gl_scene *scene, char *err, size_t errlen, const phx_tf *tf,
                        int table_size);

/* phx_gl_scene_desc.all_points_max_bytes' default: 512 MiB, 4.2e6 cells. */
#define PHX_GL_ALL_POINTS_MAX_BYTES ((size_t)512 << 20)

typedef struct phx_gl_scene_desc {
  int width, height; /* pixels */
  int threads;       /* classification and sort (0: 1) */
  phx_gl_model model;
  phx_gl_thickness thickness;
  int tets; /* nonzero: every cell as tets (the comparison mode) */
  /* Nonzero with PHX_GL_FANS: auto thickness (phx_frame_desc.auto_thickness), the fans
   * where phx_fans_error_bound is within tolerance (a fraction of each cell's depth
   * extent, >= 0) and the exact segment elsewhere; counted in the report's cases. */
  int auto_thickness;
  double tolerance;
  /* Emission and transfer functions: the draw order. PHX_SORT_AUTO (0) is MPVO for one
   * block with a convex boundary (exact there) and PHX_SORT_EXACT otherwise. Absorption
   * needs no order and ignores it. */
  phx_sort_mode sort;
  /* phx_gl_frame's; PHX_GL_TF_AUTO takes tolerance (> 0) as a fraction of the bounds'
   * diagonal D: the error allowed per ray of length D, tolerance / D per unit length. */
  int tf_integration, tf_samples;
  float background[4];            /* emission: the radiance behind the volume */
  const float *scene_depth;       /* phx_gl_frame's (optional) */
  /* Nonzero: classify (and sort) even when the previous frame's order and fans would
   * hold (phx_gl_scene_render's reuse), to time a frame as a camera move costs it. */
  int rebuild;
  /* Nonzero: also draw the cells whose projected box holds no pixel centre, which are
   * culled by default (phx_batch_desc.pixel; exact, as only pixel centres are sampled).
   * For tests that prove the culling changes no pixel. */
  int keep_subpixel;
  /* Nonzero: cells a few pixel centres wide are classified and drawn by their fans' values
   * at the centres, not by the exact segment there (phx_frame_desc.no_centre_cells). For
   * tests and benchmarks that compare the two. */
  int no_centre_cells;
  /* Nonzero: in an absorption frame too, cells drawn by their centres draw a triangle at
   * each centre, rather than having their optical depths summed on the CPU and added to
   * the frame as one image (phx_frame_desc.sum_kappa, cut at the opaque depths as the GPU
   * cuts fragments; not with a region, nor where the threads' images of floats would
   * exceed 256 MiB). For tests and benchmarks that compare the two. */
  int no_centre_sums;
  /* Nonzero: a fans frame with triangles flagged for the exact segment puts every cell's
   * points on the GPU, as exact thickness does, instead of only the flagged cells'
   * (compact, phx_gl_set_point_ids). For tests that compare the two layouts. */
  int all_points;
  /* Exact thickness keeps every cell's points on the GPU (128 bytes a cell, uploaded once,
   * kept until the data change) when they take at most all_points_max_bytes (0:
   * PHX_GL_ALL_POINTS_MAX_BYTES, 4.2e6 cells). On a larger grid each frame part uploads
   * only the cells it draws by their fans, compact: at scale most cells are drawn by
   * their pixel centres, on the CPU, and read no points. */
  size_t all_points_max_bytes;
  /* Optional: phx_gl_frame.region, {xmin, xmax, ymin, ymax, zmin, zmax}: only the rays'
   * parts in the box are integrated. It changes no geometry, so a frame that differs
   * from the last in its region alone redraws the last one's order and fans. */
  const double *region;
  /* Kept segments (phx_gl_frame.keep): a frame that redraws the last one's order and fans
   * keeps its fragments' segments, and the next such frame composites them without
   * drawing (phx_gl_resolve), where GL 4.3 allows. no_keep: always draw (for tests that
   * compare the two); keep_max_bytes: phx_gl_frame's (0: PHX_GL_KEEP_MAX_BYTES). */
  int no_keep;
  size_t keep_max_bytes;
  /* Nonzero (with kept segments): a frame that sorts and classifies (a camera move) in an
   * order (emission, transfer functions) keeps its segments too, so that even the first
   * edit after it composites them without drawing; the frame's draw then costs the
   * keeping (about 1.9x a plain draw on llvmpipe). For sessions that edit the transfer
   * function between camera moves. */
  int keep_on_build;
} phx_gl_scene_desc;

typedef struct phx_gl_scene_report {
  phx_stats cases;
  int sorted;             /* nonzero when the frame was drawn in a visibility order */
  phx_sort_mode sort;     /* the order's mode (AUTO resolved) */
  phx_sort_stats sort_stats;
  double sort_seconds;
  double classify_seconds; /* phx_frame_build: culling, classification, fans */
  /* Parts the frame was classified and drawn in: 1 for ordered frames, else one per run
   * of about 2^17 cells (k-slabs). */
  uint64_t passes;
  phx_gl_stats gl;         /* the draw (read_seconds is phx_gl_read's) */
  uint64_t cells;          /* cells in the data */
  /* What the frame approximated, for phx_gl_scene_warning: the grid's projected size in
   * pixels (its bounding box's larger side; +inf when the box surrounds the eye), the
   * cells whose extinction was stored at the fp32 bound (opaque, see scene.c), how far
   * in pixels fp32 may put an exact segment's ray from the pixel centre's (ray_pixels),
   * and whether any fragment took the exact segment (exact thickness, or flagged cells). */
  double extent_pixels;
  uint64_t kappa_clamped;
  double ray_pixels;
  int exact_segments;
  /* Cells whose points are on the GPU (128 bytes each): every cell's once an exact-
   * thickness frame ran since the data were set; after a fans frame with flagged
   * triangles, only the flagged cells' of its last part (compact); else 0. */
  uint64_t points_cells;
  /* Nonzero when the frame redrew the previous frame's order and fans (reuse, see
   * phx_gl_scene_render): cases and sort_stats are then that frame's, and the sort and
   * classification took no time. */
  int reused;
  /* Nonzero when the frame was composited from the segments an earlier reused frame kept
   * (phx_gl_resolve), without drawing; gl.keep says what became of them otherwise. */
  int resolved;
  /* tf_integration PHX_GL_TF_AUTO: the cells the transfer function draws whose scalar
   * range, taken whole, auto integration keeps as one pre-integrated segment at any
   * length, and those it may cut into pieces (scene.c, tf_auto_counts). */
  uint64_t tf_whole_cells, tf_cut_cells;
} phx_gl_scene_report;

/*
 * One sentence on what the frame of report approximated, beyond the thickness model the
 * caller chose, for a run-time warning (the CLI's stderr, the mapper's vtkWarningMacro):
 * exact segments in a view so narrow that fp32 places their rays more than 1/256 pixel
 * off (ray_pixels: a view of a few thousandths of a degree), cells with a face seen
 * nearly edge-on too large on screen to be drawn by their centres
 * (cases.sliver_fan_cells), or extinctions stored at the fp32 bound in an absorption
 * image (its optical depth there is that bound, not the exact value); several joined by
 * "; ", cut at len. Writes "" and returns 0 when there is none.
 */
int phx_gl_scene_warning(char *buf, size_t len, const phx_gl_scene_report *report,
                         phx_gl_model model);
/* A buffer for phx_gl_scene_warning that holds every warning at once. */
#define PHX_GL_WARNING_BYTES 1024

/*
 * Renders one frame of the data for view into the compositor's target (read it with
 * phx_gl_read). report may be NULL. Reuse: when the view (every field equal), the image
 * size, the model, the thickness mode, tets and the sort mode are the previous successful
 * frame's, and the data were not set since, the frame redraws that frame's visibility
 * order and fans (still in the vertex buffer when they fit PHX_GL_RESIDENT_BYTES) with the
 * current transfer function: no sort, no classification, no upload. A new transfer
 * function keeps them unless it makes visible a cell the kept fans culled (zero opacity
 * then); cells it culls are still drawn, at zero opacity, which adds nothing beyond
 * the table's interpolation between texels at the ends of their scalar range (the
 * culling's own approximation: the image may differ from a fresh frame's by that). The
 * scene depth, integration and background are the frame's own in either case. Fails with
 * PHX_E_INVALID when no data was set, when
 * the model needs what the data lack (kappa for absorption, scalars and a transfer
 * function for PHX_GL_TF), or for a bad description.
 */
int phx_gl_scene_render(phx_gl_scene *scene, phx_gl_scene_report *report, char *err,
                        size_t errlen, const phx_view *view, const phx_gl_scene_desc *desc);

#ifdef __cplusplus
}
#endif

#endif /* PHX_GL_SCENE_H */
