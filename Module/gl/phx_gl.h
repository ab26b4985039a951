/*
 * phx_gl.h - the GL compositor of Projected Hexahedra (C99): scan-converts the fans of
 * the core (phx_frame_build) and composites them in 32-bit float.
 *
 * It runs in any current GL 3.3 core (or later) context: OSMesa in the phx tool, GLX or
 * VTK's render window elsewhere. Entry points come from the caller's getproc (OSMesa's,
 * GLX's, VTK's), so no GL symbol is linked. All calls need the context current, on the
 * thread that made it current.
 *
 * Optical models (DESIGN.md, "Optics and compositing"), per band (RGBA):
 *  - absorption only: the optical depth tau = sum of kappa l, blended additively; needs
 *    no order;
 *  - emission + absorption: out = in T + (E / kappa)(1 - T), T = exp(-kappa l), with
 *    dual-source blending (GL_ONE, GL_SRC1_COLOR), back to front: the vertices must come
 *    in visibility order.
 * Errors: functions return PHX_OK or a negative phx_status; PHX_E_GL with a one-line
 * message in err names what is missing or what failed.
 */
#ifndef PHX_GL_H
#define PHX_GL_H

#include <stddef.h>
#include <stdint.h>

#include "phx.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef void (*phx_gl_proc)(void);
/* Returns the GL function called name ("glDrawArrays"), or NULL. */
typedef phx_gl_proc (*phx_gl_getproc_fn)(void *user, const char *name);

typedef struct phx_gl phx_gl;

/*
 * Loads the entry points and checks what the compositor needs: GL 3.3 or later, dual-source
 * blending (GL_MAX_DUAL_SOURCE_DRAW_BUFFERS >= 1), float (RGBA32F) render targets with
 * blending, texture buffers; then compiles the shaders. On failure *out is NULL and err
 * says what is missing (err may be NULL; 256 bytes hold any message).
 */
int phx_gl_create(phx_gl **out, char *err, size_t errlen, phx_gl_getproc_fn getproc,
                  void *user);

/* Frees the GL objects (the context must be current) and the compositor. NULL is fine. */
void phx_gl_destroy(phx_gl *gl);

/* Frees the compositor without a GL call, for a context that is gone (its objects went
 * with it). NULL is fine. */
void phx_gl_forget(phx_gl *gl);

/* GL_RENDERER and GL_VERSION of the context, for reports. */
const char *phx_gl_renderer(const phx_gl *gl);
const char *phx_gl_version(const phx_gl *gl);

/* PHX_GL_TF: RGB radiance from point scalars through a transfer function (phx_ref.h's
 * phx_tf model: kappa(s), E(s) = C(s) kappa(s)), back to front like EMISSION. The scalars
 * at a fragment's entry and exit come from the exact intersection with the cell's
 * triangles (linear on the hit triangle) where it takes the exact segment (the points,
 * phx_gl_set_points), and from the fans' vertices (phx_gpu_vertex.sfront, sback) with
 * fans; it needs phx_gl_set_scalars and phx_gl_set_tf. Fragments of tets (tets
 * mode, the fallback) take their scalars linearly in depth along the cell's exact
 * segment (a cell's tets come back to front, phx_order_tets); rays without one (grazing)
 * use the cell's mean scalar. Band 3 (A) of a PHX_GL_TF frame is the volume's transmittance
 * (the frame clears it to 1). */
typedef enum phx_gl_model {
  PHX_GL_ABSORPTION = 0,
  PHX_GL_EMISSION = 1,
  PHX_GL_TF = 2
} phx_gl_model;

/*
 * Cell data: 8 floats per global cell index, kappa[4] then E[4] (bands beyond the
 * image's are ignored). Kept until replaced. Fails with PHX_E_GL when ncells exceeds the
 * context's texture-buffer limit (GL_MAX_TEXTURE_BUFFER_SIZE / 2 cells).
 */
int phx_gl_set_cells(phx_gl *gl, char *err, size_t errlen, const float *data, size_t ncells);
/* The same in parts, so that the host never holds the whole array: phx_gl_alloc_cells
 * sizes it, phx_gl_put_cells fills cells first .. first + n - 1, in order from cell 0;
 * frames draw the cells filled so far. */
int phx_gl_alloc_cells(phx_gl *gl, char *err, size_t errlen, size_t ncells);
int phx_gl_put_cells(phx_gl *gl, char *err, size_t errlen, const float *data, size_t first,
                     size_t n);

/*
 * Cell geometry for exact segments: 8 texels (32 floats) per global cell, its points in
 * VTK_HEXAHEDRON order in a cell-local frame. Texel 0 holds point 0 (the origin) rounded
 * to float, and the w of texels 1, 2, 3 the rest of its x, y, z (origin = hi + lo, about
 * 48 bits); texels 1..7 hold points 1..7 minus point 0, subtracted in double and rotated
 * into the cell's own axes, whose rotation (a unit quaternion x, y, z, w, the identity
 * for a cell along the world's axes) is the w of texels 4..7: a thin cell's thin
 * direction is one of its axes, so fp32 keeps it at any angle. The w of texel 0 holds
 * the rank (0..7) of each point's global id, 3 bits a point (bits 3v..3v+2 for point v),
 * which decides each face's diagonal. phx_gl_cell_points fills one cell.
 * Read only where a fragment takes the exact segment: exact thickness, and triangles
 * flagged PHX_GPU_EXACT_BIT (covers, ties, auto's measured triangles) in any mode; a
 * frame with neither needs none (the scene builds them on the first frame that does).
 * Held in a 2D texture (GL_MAX_TEXTURE_SIZE^2 / 8 cells; compositor.c says why not a
 * texture buffer), 128 bytes a cell.
 * phx_gl_set_points uploads all at once; phx_gl_alloc_points sizes the texture for
 * ncells (0 frees it) and phx_gl_put_points fills cells first .. first + n - 1, in order
 * from cell 0, so a caller can stream them from a small buffer. Fails with PHX_E_GL when
 * ncells exceeds the texture's limit or GL's memory.
 */
int phx_gl_set_points(phx_gl *gl, char *err, size_t errlen, const float *points,
                      size_t ncells);
int phx_gl_alloc_points(phx_gl *gl, char *err, size_t errlen, size_t ncells);
int phx_gl_put_points(phx_gl *gl, char *err, size_t errlen, const float *points, size_t first,
                      size_t n);
/* Cells whose points are on the GPU (filled by phx_gl_put_points). */
size_t phx_gl_points_cells(const phx_gl *gl);
/* Compact points: ids[0..n-1], ascending global cell ids, are the cells whose points
 * phx_gl_put_points filled, in that order (slot k holds cell ids[k]); a fragment that
 * measures the exact segment finds its cell's slot by binary search. Only those cells'
 * triangles may then be flagged PHX_GPU_EXACT_BIT or, in exact thickness, drawn without
 * PHX_GPU_TET_BIT (n may be 0: then no triangle reads points). ids NULL (the default, and
 * after phx_gl_alloc_points): not compact, slot c holds cell c. Fails with PHX_E_GL beyond
 * GL_MAX_TEXTURE_BUFFER_SIZE ids. */
int phx_gl_set_point_ids(phx_gl *gl, char *err, size_t errlen, const uint32_t *ids, size_t n);
/* For tests: lays the points texture out as if GL_MAX_TEXTURE_SIZE were size (8 or more,
 * below the context's; anything else restores the context's), for the next
 * phx_gl_alloc_points. */
void phx_gl_set_texture_limit(phx_gl *gl, int size);

/* Point scalars for PHX_GL_TF: 8 floats per global cell, its points' scalars in
 * VTK_HEXAHEDRON order. */
int phx_gl_set_scalars(phx_gl *gl, char *err, size_t errlen, const float *scalars,
                       size_t ncells);

/* The transfer function for PHX_GL_TF as a table of n >= 2 texels (r, g, b, kappa),
 * texel k at scalar lo + k (hi - lo) / (n - 1), linearly interpolated between texels and
 * clamped beyond (phx_tf_table fills one). */
int phx_gl_set_tf(phx_gl *gl, char *err, size_t errlen, const float *table, int n, double lo,
                  double hi);

/*
 * Reads the depth of the framebuffer bound for reading (a host's: VTK's render
 * framebuffer, a window's) over its pixels (x, y) .. (x + width, y + height), and turns it
 * into phx_gl_frame.scene_depth: eye depths, row 0 at the top, +inf at the far plane
 * (nothing drawn) and everywhere when the framebuffer has no depth. A multisampled or any
 * other depth buffer is first copied by a blit into a single-sample renderbuffer of the
 * same format (16, 24 or 32 bits, fixed or float, with or without stencil), which a depth
 * blit requires. znear, zfar: the projection's clipping range (vtkCamera's); parallel:
 * an orthographic projection. Framebuffer bindings are restored.
 */
int phx_gl_read_depth(phx_gl *gl, char *err, size_t errlen, float *depth, int x, int y,
                      int width, int height, double znear, double zfar, int parallel);

/*
 * Composites the last rendered frame over the framebuffer bound for drawing, its
 * lower-left pixel at window pixel (x, y): per RGB channel dst = C + dst T, and the alpha
 * dst = (1 - t) + dst t with t the mean of T (premultiplied "over"), where
 *  - PHX_GL_TF: C is the radiance and T the transmittance (the frame's A);
 *  - PHX_GL_EMISSION: C is the radiance (rendered over a background of 0) and
 *    T = exp(-tau), tau the optical depth image of the same view (width x height x 4
 *    floats, row 0 at the top: an absorption frame read back with phx_gl_read);
 *  - PHX_GL_ABSORPTION: T = exp(-tau) of the frame itself and C = 1 - T, absorbing matter
 *    drawn white on the host's image (tau ignored; may be NULL).
 * bands: the frame's bands (1 to 4; only RGB are shown). One band (absorption, emission)
 * is shown gray: its C and T in every channel.
 * Two passes (multiply, then add), so any host draw-buffer set works. Leaves the viewport,
 * blending (off), depth mask (off), depth and scissor tests (off) and program changed:
 * the host restores its state (VTK: vtkOpenGLState).
 */
int phx_gl_composite(phx_gl *gl, char *err, size_t errlen, int x, int y, int bands,
                     const float *tau);

/* Fills the 32 floats of one cell for phx_gl_set_points from its points and ids. */
void phx_gl_cell_points(float out[32], const double xyz[8][3], const int64_t ids[8]);

/* The context's GL_SUBPIXEL_BITS: the grid its rasteriser snaps triangle corners to
 * (phx_frame_desc.subpixel_bits). */
int phx_gl_subpixel_bits(const phx_gl *gl);

/* Thickness modes: the paper's fans, or the exact intersection per fragment. */
typedef enum phx_gl_thickness { PHX_GL_FANS = 0, PHX_GL_EXACT = 1 } phx_gl_thickness;

typedef struct phx_gl_frame {
  int width, height;    /* pixels, 1 .. GL_MAX_RENDERBUFFER_SIZE */
  phx_gl_model model;   /* 0: absorption */
  const phx_view *view; /* the camera the vertices were built for (required) */
  float background[4];  /* emission: the radiance behind the volume; 0 default */
  size_t chunk_vertices; /* vertices per chunk (a multiple of 3); 0: PHX_GL_CHUNK_VERTICES */
  /* Nonzero: draw over the last frame (same size, model and camera) instead of clearing
   * the target first, so an order-independent frame can be drawn in parts (absorption:
   * its optical depths add). scene_depth is then the one the last frame uploaded. */
  int accumulate;
  phx_gl_thickness thickness; /* 0: fans; exact needs phx_gl_set_points */
  /* Opaque geometry (optional): width * height eye depths (along the view direction), row
   * 0 at the top, +inf (or anything beyond the volume) where there is none. Each
   * fragment's segment is clipped there, in every thickness mode. */
  const float *scene_depth;
  /* PHX_GL_TF: how a fragment's segment is integrated, its scalar linear from the front
   * to the back end. PREINTEGRATED (0, the default): partial pre-integration (phx_ref.h,
   * phx_tf_psi_table; a 256 x 256 table built at phx_gl_create), kappa and C linear
   * between the ends' values; AVERAGE: the transfer function at the mean scalar; PIECES:
   * tf_samples midpoint pieces composited front to back (0: 8; at most 64); AUTO: per
   * fragment, pre-integration where the transfer function's kappa and C stay near their
   * chords over the segment's scalars, else the segment cut into m equal pieces, each
   * pre-integrated, m the fewest (at most tf_samples) whose estimated error is within
   * tf_tolerance per unit length of the segment: the deviation of kappa and C from their
   * chords at the segment's middle scalar, d_kappa l + d_C min(1, kappa_max l), falls as
   * 1 / m^2 (for a smooth function and for a kink alike). */
  enum {
    PHX_GL_TF_PREINTEGRATED = 0,
    PHX_GL_TF_AVERAGE = 1,
    PHX_GL_TF_PIECES = 2,
    PHX_GL_TF_AUTO = 3
  } tf_integration;
  int tf_samples;
  double tf_tolerance; /* AUTO: the error allowed per unit length (> 0) */
  /* Optional: a region {xmin, xmax, ymin, ymax, zmin, zmax} (world coordinates,
   * xmin < xmax ...; a side may be -inf or +inf: open). Each ray is integrated only where it lies in the box, in every
   * model and thickness mode (a fan's front and back, an exact segment's ends, clamped to
   * the box's entry and exit on the ray). Boxes that tile a scene, each drawn on its own
   * (one per MPI rank), give images whose front-to-back blend in the boxes' visibility
   * order is the whole scene's: a face two boxes share is crossed at the same depth in
   * both. A face is placed to fp32's precision of its distance from the eye. */
  const double *region;
  /* Kept segments (optional, GL 4.3): nonzero, a tag naming the frame's geometry and
   * camera: the draw also keeps each fragment's segment (cell, end scalars, length, order)
   * in GL, so that phx_gl_resolve can composite a later frame of the same tag without
   * drawing (an edit of the transfer function, the cell data or the background). The
   * record holds at most keep_max_bytes of GL memory (0: PHX_GL_KEEP_MAX_BYTES): 24 bytes
   * a fragment, 8 a pixel. phx_gl_stats.keep says whether it was kept. Ignored when
   * accumulating. */
  uint64_t keep;
  size_t keep_max_bytes;
} phx_gl_frame;

/* The default bound on a record's GL memory: 512 MiB, 22 M fragments at 512 x 512. */
#define PHX_GL_KEEP_MAX_BYTES ((size_t)512 << 20)

/* phx_gl_stats.keep: what became of a frame's kept segments. */
typedef enum phx_gl_keep {
  PHX_GL_KEEP_NONE = 0,        /* not asked (phx_gl_frame.keep 0) */
  PHX_GL_KEEP_KEPT = 1,        /* drawn and kept */
  PHX_GL_KEEP_UNSUPPORTED = 2, /* the context is below GL 4.3 or lacks its entry points */
  PHX_GL_KEEP_TOO_LARGE = 3,   /* the record would exceed keep_max_bytes (or GL's memory) */
  PHX_GL_KEEP_TOO_DEEP = 4,    /* a pixel drew more than 4096 fragments */
  PHX_GL_KEEP_GREW = 5,        /* more fragments than the frame before, which sized the
                                * record: the next frame of the tag is kept at this size */
  PHX_GL_KEEP_RESOLVED = 6     /* phx_gl_resolve composited the kept segments */
} phx_gl_keep;

typedef struct phx_gl_stats {
  uint64_t vertices, triangles;
  uint64_t draws;        /* draw calls (chunks of at most PHX_GL_CHUNK_VERTICES) */
  uint64_t fragments;    /* GL_SAMPLES_PASSED over the draws */
  double upload_seconds; /* wall clock of the vertex uploads */
  double draw_seconds;   /* wall clock of the draws to glFinish, less the uploads */
  double gpu_seconds;    /* GL_TIME_ELAPSED over the draws and uploads (0 where the
                          * driver does not measure it, as llvmpipe) */
  double read_seconds;   /* wall clock of the read back */
  phx_gl_keep keep;      /* kept segments (phx_gl_frame.keep) */
  uint64_t kept_segments; /* the record's fragments */
  uint64_t longest_list;  /* the most fragments a pixel of the record drew */
} phx_gl_stats;

/* Vertices per streamed chunk: 11 MB of phx_gpu_vertex, what GL holds of a frame. */
#define PHX_GL_CHUNK_VERTICES (3u << 17)
/* Vertex buffers the chunks cycle through (each allocated once, refilled in turn). */
#define PHX_GL_RING 3

/*
 * Draws one frame: clears an RGBA32F target of the frame's size (to 0, or to the
 * background for emission), draws the triangles (3 vertices each, phx_gpu_vertex) in the
 * order given, chunk after chunk, and checks for GL errors after each pass. stats may be
 * NULL. The host's framebuffer bindings are restored; other state it sets (viewport,
 * blending, program, textures) is the host's to restore. The cell data must cover every cell index the vertices use.
 */
int phx_gl_render(phx_gl *gl, phx_gl_stats *stats, char *err, size_t errlen,
                  const phx_gl_frame *frame, const phx_gpu_vertex *verts, size_t nverts);

/*
 * A frame's vertices, chunk by chunk, in drawing order: up to max of them (a multiple of
 * 3), *n set to how many (whole triangles). The pointer must hold until the next call.
 * phx_frame_next is one.
 */
typedef const phx_gpu_vertex *(*phx_gl_vertex_source)(void *user, size_t max, size_t *n);

/*
 * phx_gl_render with the nverts vertices read from next, chunk_vertices at a time, each
 * chunk copied into GL and drawn before the next is asked for: GL holds a chunk of the
 * frame, not all of it. A source that ends early fails the frame (PHX_E_NOMEM).
 */
int phx_gl_render_stream(phx_gl *gl, phx_gl_stats *stats, char *err, size_t errlen,
                         const phx_gl_frame *frame, phx_gl_vertex_source next, void *user,
                         size_t nverts);

/*
 * Composites the frame from the segments kept under frame->keep, without drawing: each
 * pixel's fragments in their drawing order, shaded with the frame's model, transfer
 * function (table, integration, samples, tolerance), cell data and background, as
 * phx_gl_render would have composited them. Returns 1 when it did; 0 when no record
 * matches (another tag, size or model, other opaque depths or region, or none kept: draw
 * the frame, with keep set); PHX_E_* on an error. The camera and the geometry are the
 * caller's to keep the same under one tag.
 */
int phx_gl_resolve(phx_gl *gl, phx_gl_stats *stats, char *err, size_t errlen,
                   const phx_gl_frame *frame);

/*
 * Reads the last frame back as floats: image[(j * width + i) * 4 + band] for pixel (i, j),
 * row 0 at the top (the reference ray caster's layout, with 4 bands). count must be at
 * least width * height * 4.
 */
int phx_gl_read(phx_gl *gl, float *image, size_t count, phx_gl_stats *stats);

/*
 * Adds image (the target's width x height pixels of bands floats, 1 to 4, row 0 at the
 * top) to the last frame's target, which must be an absorption frame's: optical depths
 * summed elsewhere (phx_frame_sums), in one full-screen pass blended GL_ONE, GL_ONE, as
 * the frame's own fragments were. Its upload and draw times go to stats (added).
 */
int phx_gl_add_image(phx_gl *gl, phx_gl_stats *stats, char *err, size_t errlen,
                     const float *image, int bands);

#ifdef __cplusplus
}
#endif

#endif /* PHX_GL_H */
