/*
 * phx.h - Projected Hexahedra core (pure C99, no VTK, no GL).
 *
 * The header is the manual. Conventions (see CONTRIBUTING.md):
 *  - caller-owned output first, then inputs, then counts and strides;
 *  - functions return a count written (>= 0) or a negative phx_status;
 *  - nothing in a per-cell path allocates;
 *  - *_desc structs are zero-initialised and 0 means the documented default.
 *
 * Coordinates. The core works in *projected* coordinates p = (x, y, w):
 *  - parallel view:    x, y = eye-space X, Y;          w = d (depth along the view axis);
 *  - perspective view: x, y = X / d, Y / d (tangents); w = 1 / d.
 * In both, straight lines and planes stay straight and flat, and every eye ray is the line
 * {x, y fixed}, so one classification serves both. Depths handed out (front, back) are
 * always the eye-space depth d, and the length of the ray between them is
 *   (back - front) * phx_ray_scale(view, x, y)
 * (1 for parallel views, sqrt(1 + x^2 + y^2) for perspective ones).
 */
#ifndef PHX_H
#define PHX_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PHX_VERSION_MAJOR 0
#define PHX_VERSION_MINOR 1

/* ------------------------------------------------------------------ status */

typedef enum phx_status {
  PHX_OK = 0,
  PHX_E_INVALID = -1, /* an argument or a desc field is out of range */
  PHX_E_NOMEM = -2,   /* an allocation (outside any per-cell path) failed */
  PHX_E_RANGE = -3,   /* a caller buffer is too small */
  PHX_E_IO = -4,      /* reading or writing a file failed */
  PHX_E_FORMAT = -5,  /* an input file or grid is malformed */
  PHX_E_THREAD = -6,  /* a worker thread could not be started */
  PHX_E_GL = -7       /* GL: a missing capability, a failed compile or allocation, an error */
} phx_status;

/* A static, human-readable string for a phx_status (or any negative return value). */
const char *phx_status_string(int status);

/* A monotonic wall clock in seconds (CLOCK_MONOTONIC), for the phase times of reports. */
double phx_seconds(void);

/* -------------------------------------------------------------- predicates */

/*
 * Exact sign of the orientation of the 2D points a, b, c: +1 when a, b, c turn
 * counter-clockwise, -1 clockwise, 0 when they are exactly collinear. A floating-point
 * filter answers almost every call; the rest are decided by exact expansion arithmetic
 * (after Shewchuk 1997). Inputs must be finite.
 */
int phx_orient2d(const double a[2], const double b[2], const double c[2]);

/*
 * The value of the orientation determinant (twice the signed area of a, b, c), with a
 * relative error below 2^-40 whatever the cancellation (exact arithmetic when needed).
 * Its sign always equals phx_orient2d's.
 */
double phx_orient2d_value(const double a[2], const double b[2], const double c[2]);

/*
 * Orientation of projected points (x, y, w) under a symbolic, infinitesimal oblique
 * view: each point is treated as (x - e*w, y - e*e*w) for an infinitesimal e > 0, which
 * is the image of the same cell seen along a direction tilted by e. The sign is that of
 *   D0 + e*D1 + e^2*D2,  D0 = orient_xy, D1 = orient_yw, D2 = orient_wx,
 * each decided exactly. It is 0 only when the three points are collinear in 3D (or two
 * coincide). Views exactly along an edge, a face or a body diagonal therefore get the
 * topology of a view an infinitesimal rotation away, consistently for every predicate.
 */
int phx_orient2d_sos(const double a[3], const double b[3], const double c[3]);

/* ------------------------------------------------------------------ camera */

/*
 * A camera as vtkCamera describes it. parallel != 0 gives a parallel projection with
 * half-height parallel_scale; otherwise a perspective one with vertical view_angle
 * (degrees, default 30). view_up defaults to (0,1,0) when zero.
 */
typedef struct phx_camera_desc {
  double position[3];
  double focal_point[3];
  double view_up[3];
  int parallel;
  double parallel_scale; /* 0: 1 */
  double view_angle;     /* 0: 30 degrees */
} phx_camera_desc;

/* The eye frame and projection derived from a camera (see phx_view_init). */
typedef struct phx_view {
  double eye[3];
  double right[3], up[3], forward[3]; /* orthonormal, right-handed: right x up = -forward */
  int parallel;
  double parallel_scale;
  double tan_half_angle;
} phx_view;

/*
 * Builds the eye frame. Returns PHX_OK, or PHX_E_INVALID when position == focal point,
 * view_up is parallel to the view direction, or a value is not finite.
 */
int phx_view_init(phx_view *view, const phx_camera_desc *desc);

/*
 * Projects world points to (x, y, w) (see the top of this header). Returns the number of
 * points whose result is unusable: in a perspective view a point at or behind the eye
 * (d <= 0) gets w = 0 and must not be classified. out and world may not alias.
 */
size_t phx_view_project(double *out, const phx_view *view, const double *world, size_t count,
                        size_t world_stride);

/* Eye-space depth d of a projected w. */
double phx_view_depth(const phx_view *view, double w);

/* Ray length per unit of eye depth at projected position (x, y). */
double phx_ray_scale(const phx_view *view, double x, double y);

/*
 * The camera vtkRenderer::ResetCamera would choose for the bounds {xmin,xmax,ymin,ymax,
 * zmin,zmax}: looking down -z at the bounds' centre, view_angle 30, distance so that the
 * bounding sphere fits. parallel selects a parallel projection with the sphere's radius
 * as parallel_scale.
 */
void phx_camera_reset(phx_camera_desc *desc, const double bounds[6], int parallel);

/* ------------------------------------------------------------- hexahedron */

/*
 * Vertex numbering is VTK_HEXAHEDRON's: faces 0123, 4567, 0154, 1265, 2376, 3047.
 * Cases, in the order of the paper's results table. The JSON keys of `phx stats` are
 * phx_case_name().
 */
typedef enum phx_case {
  PHX_CASE_DEGENERATE = 0, /* coincident or non-finite vertices, or behind the eye */
  PHX_CASE_NONCONVEX,      /* a projected face is non-convex or self-intersecting */
  PHX_CASE_STANDARD,       /* count 1, 74x01 and 76x12 */
  PHX_CASE_A,
  PHX_CASE_B,
  PHX_CASE_C,
  PHX_CASE_D,
  PHX_CASE_COUNT2,
  PHX_CASE_COUNT4,
  PHX_CASE_COUNT0,
  PHX_CASE_UNCLASSIFIED, /* matched no case of the table: drawn as tets, counted */
  PHX_CASE_COUNT_
} phx_case;

/* "degenerate", "nonconvex", "standard", "alt_a", ..., "count0", "unclassified". */
const char *phx_case_name(phx_case kase);

/* Nonzero when the case is drawn whole as fans (STANDARD..COUNT0). */
int phx_case_is_fans(phx_case kase);

/*
 * Classification result. perm maps the case table's labels to the cell's own vertex
 * numbers: label L of the table is cell vertex perm[L]. For count 1, 2 and 4 it is one of
 * the 24 rotations of the cube; for count 0 it is the octagon order of DESIGN.md.
 */
typedef struct phx_hex_class {
  phx_case kase;
  uint8_t perm[8];
} phx_hex_class;

/*
 * Classifies one projected hexahedron. p holds 8 projected points (x, y, w) (points
 * behind a perspective eye must be screened out by the caller, see phx_view_project).
 * A cell with a NaN, an Inf, or a coordinate outside the exact predicates' range (nonzero
 * magnitudes in [2^-400, 2^400], about 1e-120 to 1e120) is DEGENERATE.
 * Every sign decision goes through
 * phx_orient2d_sos, so the result is total: each cell gets exactly one case.
 * Returns the case (>= 0).
 */
int phx_classify_hex(phx_hex_class *out, const double p[8][3]);

/* ------------------------------------------------------------------- fans */

/* A fan vertex: image position and the eye depths where its ray enters and leaves. */
typedef struct phx_fan_vertex {
  double x, y;
  double front, back;
  /* Where the entry ([0], front) and exit ([1], back) points lie on the cell, set by
   * phx_emit_fans and phx_project_tet (has_at 1; window covers leave it 0): each point is
   * sum_k at_w[e][k] * point[at_v[e][k]] over up to 3 of the cell's vertices (unused
   * weights 0; a tet's index its own 4 vertices, which phx_classify_block's fallback maps
   * to the cell's), perspective-correct in 3D. A value given per cell vertex (a point scalar)
   * takes its value there the same way (phx_fan_vertex_value). */
  uint8_t at_v[2][3];
  float at_w[2][3];
  uint8_t has_at;
} phx_fan_vertex;

/* The value at a fan vertex's entry (end 0) or exit (end 1) point of a field given at the
 * cell's 8 vertices (VTK_HEXAHEDRON order); NaN when the vertex has no has_at. */
double phx_fan_vertex_value(const phx_fan_vertex *v, int end, const double values[8]);

/*
 * Exact bounds over every case (the tables in fans.c are checked against them):
 *  - 12 vertices: 8 originals + 4 crossings (count 0);
 *  - 3 lists, 20 indices, 14 triangles (case A and B: fans of 9, 5 and 6 indices).
 */
#define PHX_MAX_FAN_VERTS 12
#define PHX_MAX_FAN_LISTS 3
#define PHX_MAX_FAN_INDICES 20
#define PHX_MAX_FAN_TRIANGLES 14

/*
 * The fans and strips of one cell. List i uses index[start[i] .. start[i+1]-1]; it is a
 * triangle fan (first index is the centre) unless bit i of strip_mask is set, when it is
 * a plain triangle strip. Indices refer to vert[].
 */
typedef struct phx_fans {
  phx_fan_vertex vert[PHX_MAX_FAN_VERTS];
  uint8_t index[PHX_MAX_FAN_INDICES];
  uint8_t start[PHX_MAX_FAN_LISTS + 1];
  uint8_t nvert, nlist, strip_mask;
  uint8_t tet;    /* 1 when these are the fans of one projected tet (phx_project_tet) */
  uint8_t window; /* 1 for a window cover of a cell across the eye plane (phx_batch_desc) */
  /* 1 when the projection has an exact tie that only the symbolic perturbation decided
   * (vertices projecting onto one another or onto an edge: an eye on a line through two
   * of the cell's points, such as the centre of a lattice cell). The fans still tile the
   * silhouette exactly once, but their depths at the tied points are not the cell's, so
   * a renderer takes their coverage and measures the thickness per fragment. */
  uint8_t exact;
  /* Auto thickness (phx_batch_desc.auto_thickness): bit t set when triangle t of
   * phx_fans_triangles is measured per fragment, its error bound being over the
   * tolerance. exact overrides it (every triangle). */
  uint16_t exact_tris;
} phx_fans;

/*
 * Emits the fans of a classified cell (phx_case_is_fans(c->kase) must hold).
 *  - Crossing points are decided by the classification's signs and placed with
 *    phx_orient2d_value, so they stay consistent with it.
 *  - The depth of an interior vertex's ray face is taken on the face's triangle (split
 *    along the diagonal from its lowest global id) that contains the vertex.
 * ids: 8 global point ids, or NULL for 0..7. view: converts w to depth.
 * Returns the number of triangles the lists describe, or PHX_E_INVALID when the case is
 * not drawable (then out->nlist = 0). A crossing that cannot be placed (its two edges
 * are collinear in projection) also gives PHX_E_INVALID: the caller falls back to tets.
 */
int phx_emit_fans(phx_fans *out, const phx_hex_class *c, const double p[8][3],
                  const int64_t ids[8], const phx_view *view);

/*
 * Expands the lists into triangles (3 indices each into fans->vert), counter-clockwise,
 * dropping those of exactly zero area. tri must hold PHX_MAX_FAN_TRIANGLES triangles.
 * Returns the number written.
 */
int phx_fans_triangles(uint8_t tri[][3], const phx_fans *fans);

/*
 * Packs the fans as GPU-ready triangles: for each triangle of phx_fans_triangles, three
 * vertices of 4 floats (x, y, front, back), 12 floats a triangle, counter-clockwise.
 * out must hold PHX_MAX_PACKED_FLOATS floats. Returns the number of triangles written.
 */
#define PHX_MAX_PACKED_FLOATS (PHX_MAX_FAN_TRIANGLES * 12)
int phx_fans_pack(float *out, const phx_fans *fans);

/*
 * A bound, in eye depth (world units), on how far the fans' thickness can be from the
 * exact one on any ray through the cell: the exact one is the ray's segment through the
 * cell's 12 triangles, each face split along its lowest-id diagonal (what the exact
 * thickness mode and the reference with triangle faces measure). Zero for planar faces.
 * Over each fan triangle, the ray's entry face and exit face each add the miss of the
 * triangle's linear interpolation of that face's two-triangle surface: 0 unless the
 * face's projected diagonal crosses the fan triangle, else at most the smaller of the
 * largest offsets on either side of it, at the triangle's corners, of the face's second
 * triangle's plane from its first (its non-planarity). A non-planar face seen exactly
 * edge-on gives infinity. fans: the cell's (phx_emit_fans); p: its 8 projected points
 * (x, y, w) as phx_classify_hex takes them; ids: global point ids or NULL for 0..7;
 * parallel: the view's. Cheap: a few dozen 2x2 determinants per face. The derivation is
 * in fans.c and docs/accuracy.md.
 * tri_bound, when not NULL, receives each triangle's own bound (phx_fans_triangles'
 * order; PHX_MAX_FAN_TRIANGLES entries). Returns the largest (the cell's).
 */
double phx_fans_error_bound(double *tri_bound, const phx_fans *fans, const double p[8][3],
                            const int64_t ids[8], int parallel);

/* ------------------------------------------------------------- tetrahedra */

#define PHX_MAX_TETS 6

/*
 * Splits a hexahedron into tetrahedra consistently with its neighbours: every quad face
 * is cut along the diagonal through its lowest global id (Dompierre et al. 1999), giving
 * 5 or 6 tets. Coincident vertices (bitwise equal world coordinates, xyz) are welded
 * first and tets that repeat a vertex are dropped, so degenerate cells become prisms,
 * pyramids or tets without zero-volume pieces where avoidable.
 * tets must hold PHX_MAX_TETS entries of 4 cell-local vertex numbers.
 * xyz: the 8 points (any coordinates: world or projected); ids: global ids or NULL.
 * Returns the number of tets written (0..6).
 */
int phx_split_tets(uint8_t tets[][4], const double xyz[8][3], const int64_t ids[8]);

/*
 * Shirley-Tuchman projection of one tetrahedron given as 4 projected points: one vertex
 * inside the others' triangle gives a fan of 3 triangles; two crossing edges give a fan of
 * 4 around the crossing point. The fan is written into out (1 list, <= 5 vertices).
 * Returns the number of triangles (3 or 4), or 0 for a tet collinear in 3D or with a
 * coordinate outside the range of phx_classify_hex (nothing to draw).
 */
int phx_project_tet(phx_fans *out, const double p[4][3], const phx_view *view);

/*
 * Orders the tets of one cell (phx_split_tets' output, cell-local vertex numbers) back to
 * front, in place: two tets that share a face are ordered by the side of the face's plane
 * the other's fourth vertex lies on, in projected coordinates p (x, y, w; w is depth for a
 * parallel view, 1 / depth for a perspective one). Faces seen edge-on give no constraint;
 * a cycle (possible only in non-convex cells) keeps the remaining tets in split order.
 * Needed when data vary inside a cell (transfer functions); cell-constant data composite
 * the same in any order.
 */
void phx_order_tets(uint8_t tets[][4], int nt, const double p[8][3], int parallel);

/* ------------------------------------------------------------------ batch */

/* Per-case counts, in phx_case order, plus what the tet fallback produced. */
/* A cell with a face seen nearly edge-on is drawn by its pixel centres, decided exactly,
 * while its image box holds at most this many (phx_frame_desc.no_centre_cells). */
#define PHX_SLIVER_CELL_CENTRES 16384

typedef struct phx_stats {
  uint64_t count[PHX_CASE_COUNT_];
  uint64_t fan_fallbacks;   /* cells classified but not placeable, sent to tets */
  uint64_t tets_emitted;    /* tets of all cells sent to the fallback */
  uint64_t triangles;       /* triangles of every fan and projected tet */
  uint64_t nonfinite_cells; /* cells with a NaN/Inf coordinate (also in DEGENERATE) */
  uint64_t behind_eye_cells;/* perspective cells touching d <= 0 (also in DEGENERATE) */
  /* Cells removed before classification (not in count[]): marked in the batch's skip
   * mask (e.g. no extinction and no emission), and wholly outside the view window. */
  uint64_t culled_empty, culled_frustum;
  /* Cells removed before classification (not in count[]) because their projected box
   * holds no pixel centre (phx_batch_desc.pixel): only pixel-centre rays are sampled, so
   * they contribute nothing to the image. */
  uint64_t subpixel_culled;
  /* Cells across a perspective eye's plane handed over as window covers (eye_plane). */
  uint64_t eye_plane_covers;
  /* Cells whose fans give coverage only, a renderer measuring each fragment's ray itself
   * (phx_fans.exact): an exact tie in the projection, or a perspective cell stretched
   * along the view near the eye's plane. */
  uint64_t tie_cells;
  /* Cells with an edge seen end-on in perspective (on a line through the eye), drawn as
   * covers of their projected boxes, measured per fragment. */
  uint64_t tie_covers;
  /* Auto thickness (phx_batch_desc.auto_thickness): cells drawn as fans that it kept as
   * fans (their phx_fans_error_bound within the tolerance) and that have triangles
   * flagged to be measured per fragment (phx_fans.exact_tris), and those triangles.
   * Cells flagged for a tie count in tie_cells only; cells drawn as tets in neither.
   * auto_tets_cells: with phx_batch_desc.auto_tets, the cells beyond the tolerance drawn
   * as their tets instead (their tets count in tets_emitted). */
  uint64_t auto_fans_cells, auto_exact_cells, auto_exact_triangles, auto_tets_cells;
  /* Cells drawn by phx_batch_desc.cell_sink before classification (not in count[]): in
   * phx_frame_build, cells a few pixel centres wide, drawn by the exact segment at each
   * centre (phx_frame_desc). summed_centres: the pixel centres of such cells whose
   * segments phx_frame_build added into its sums (phx_frame_desc.sum_kappa) rather than
   * drawing a triangle for each. */
  uint64_t centre_cells, summed_centres;
  /* Cells with a face seen nearly edge-on (phx_frame_desc.no_centre_cells): sliver_cells
   * of them drawn by their centres for it (boxes of 10 to PHX_SLIVER_CELL_CENTRES
   * centres), sliver_fan_cells drawn by their fans because their image boxes hold more,
   * whose snapped fans may misplace values near that face (by up to the cell's thickness,
   * within 1/512 pixel of it). */
  uint64_t sliver_cells, sliver_fan_cells;
} phx_stats;

void phx_stats_add(phx_stats *sum, const phx_stats *add);

/* Total cells counted: the sum of count[], and centre_cells (drawn without a case). */
uint64_t phx_stats_total(const phx_stats *s);

/*
 * A structured block: dims[0..2] points along i, j, k, points stored i fastest with
 * xyz[3 * (i + dims[0] * (j + dims[1] * k))]. id_offset is added to a point's local index
 * to form its global id (so blocks of a multiblock get distinct ids).
 */
typedef struct phx_block {
  const double *xyz;
  int64_t dims[3];
  int64_t id_offset;
} phx_block;

/* ----------------------------------------------------------- input counts */

/*
 * Every entry point that takes a block (phx_classify_block, phx_frame_build, the sort,
 * phx_raycast_check_blocks and the ray caster, phx_gl_scene_set_blocks) trusts its dims:
 * xyz must hold 3 * npoints doubles and each cell or point array its full count, as
 * phx_block_counts gives them. They never see the arrays' real lengths, so the caller that
 * does (an adapter turning VTK arrays or a file into core arrays) checks them once with
 * phx_check_block_counts before it reads or copies anything.
 */

/*
 * The counting rule: dims[0..2] points along i, j, k give npoints = d0 d1 d2 points and
 * ncells = (d0 - 1)(d1 - 1)(d2 - 1) cells (0 when some axis has fewer than 2 points).
 * Products are formed in uint64 with overflow checks. Either output may be NULL.
 * Returns PHX_OK; PHX_E_INVALID when a dim is outside 0 .. 2^31 (VTK's int extents);
 * PHX_E_FORMAT when a product does not fit size_t. dims must hold 3 values.
 */
int phx_block_counts(size_t *npoints, size_t *ncells, const int64_t dims[3]);

/* What one data array handed to a block holds: tuples of components values, one tuple
 * per point (on_cells 0) or per cell (on_cells 1). name is for the message (may be NULL). */
typedef struct phx_array_extent {
  const char *name;
  int on_cells;
  size_t tuples;
  int components;
} phx_array_extent;

/*
 * Checks a block's counts against its dims (phx_block_counts): npoints is how many points
 * the caller's points array holds, and arrays[0 .. narrays-1] describe the data arrays it
 * will hand over. Each must hold exactly its association's count, with 1 or more
 * components, and every count times its components times 8 bytes (a double copy) must fit
 * size_t. block is only the number the message gives (0-based, as every message of phx).
 * Returns PHX_OK; PHX_E_INVALID for dims out of range (or NULL dims, or arrays NULL with
 * narrays > 0); PHX_E_FORMAT for a product that overflows or a count that differs, with one
 * line in err that names both counts, e.g.
 *   "block 0: the cell array 'kappa' has 3 tuples; the grid's 4x4x4 cells need 64".
 * err holds errlen bytes (160 is enough for names up to 40 bytes; longer ones are cut) and
 * may be NULL when errlen is 0.
 */
int phx_check_block_counts(char *err, size_t errlen, size_t block, const int64_t dims[3],
                           size_t npoints, const phx_array_extent *arrays, size_t narrays);

/*
 * Regions for distributed rendering: cuts box {xmin, xmax, ymin, ymax, zmin, zmax} into
 * parts convex boxes (a kd-tree) that tile it, each holding an equal share of the points
 * (3 doubles each, e.g. a sample of cell centres; reordered). Each cut halves the parts
 * (the lower half of them on the low side) across the box's longest side, halfway
 * between the last point below the share and the first above, or at the share's
 * fraction of the side where there are no points. The result depends only on the points
 * as a set and the box, so ranks that gather the same sample agree. boxes receives
 * 6 * parts doubles, in the tree's order: leaf r for rank r. PHX_E_INVALID for parts
 * outside 1 .. 2^20, a box side that is not finite and positive, or a point not finite.
 */
int phx_kd_regions(double *boxes, double *points, size_t npoints, int parts, const double box[6]);

/*
 * Receives what a batch draws, from the worker threads: the fans of a cell drawn whole,
 * or one fan per projected tet of a cell sent to the fallback. cell is the cell's index
 * in its block (i fastest) or in the cell array; thread is 0 .. threads-1, so a sink can
 * keep per-thread buffers without locks. fans is only valid during the call.
 */
typedef void (*phx_fans_sink)(void *user, int thread, int64_t cell, phx_case kase,
                              const phx_fans *fans);

/*
 * Options for phx_classify_block and phx_classify_cells. threads: 0 means 1. emit: when
 * nonzero the fans (and fallback tets) are built as well, which is what a renderer pays
 * for, and handed to sink when it is set; the counts are the same either way.
 */
typedef struct phx_batch_desc {
  int threads;
  int emit;
  /* Nonzero: every cell is drawn as tets (the comparison mode), whatever its case; the
   * case counts still classify it. */
  int tets;
  /* Culling before classification (structured blocks): skip, when set, has one byte per
   * cell of the block (cell index order); a nonzero byte removes the cell. window, when
   * window[1] > window[0], is the visible rectangle in projected coordinates
   * {xmin, xmax, ymin, ymax}: a cell whose 8 points all lie beyond one of its sides is
   * removed. Both are counted in phx_stats (culled_empty, culled_frustum). */
  const uint8_t *skip;
  double window[4];
  /* With a window, nonzero: the side of a (square) pixel in projected units, the pixel
   * centres lying at (window[0] + (i + 1/2) pixel, window[2] + (j + 1/2) pixel), as
   * vtkCamera frames an image. A cell whose projected box, widened by a margin for the
   * rasteriser's snapping, holds no pixel centre is removed: it covers no sample, so this
   * changes no pixel (counted in subpixel_culled). 0: no such culling. */
  double pixel;
  /* Nonzero (with emit and a window): a finite cell with points on both sides of a
   * perspective eye's plane, which cannot be projected (it stays counted as DEGENERATE and
   * behind_eye), is handed to the sink as a one-fan quad of zero thickness (front = back
   * = 1, fans->window = 1) covering the part of the window that the hull of its points in
   * front of the eye can reach (widened by 1% a side; none when that misses the window),
   * for renderers that compute each fragment's segment themselves (exact thickness): a
   * camera inside the grid. */
  int eye_plane;
  phx_fans_sink sink;
  void *sink_user;
  /* Optional, with emit and sink (and with tets too): offered every cell that passes the
   * culling and can be projected (no point flagged), before it is classified, with its
   * projected points (phx_view_project) and global point ids. It returns 1 when it drew
   * the cell itself (counted in phx_stats.centre_cells; the cell is not classified), 0 to
   * leave it to classification and sink. Called on the worker threads, with sink_user. */
  int (*cell_sink)(void *user, int thread, int64_t cell, const double p[8][3],
                   const int64_t ids[8]);
  /* Nonzero (with emit): auto thickness. The fan triangles of a cell drawn whole whose
   * phx_fans_error_bound is above tolerance (eye depth, world units, >= 0; +inf keeps
   * every cell as fans) are flagged in phx_fans.exact_tris, to be measured per fragment;
   * counted in phx_stats.auto_*. A tolerance below 0 or NaN is PHX_E_INVALID.
   * auto_tets: such a cell is drawn as its tets (phx_split_tets) instead, whose faces are
   * the cell's min-id triangle faces, so their summed thickness is the triangle-faced
   * cell's: for optics constant in the cell (cell data) that is the exact segment's
   * thickness, from fans of planar tets, which cost a GPU a few times the cell's own
   * fans where a per-fragment intersection costs tens of times. */
  int auto_thickness, auto_tets;
  double tolerance;
  /* Optional caller-owned scratch for phx_classify_block, reused from call to call (a
   * renderer classifies every frame): when scratch_bytes >= phx_block_scratch_bytes(),
   * nothing is allocated. */
  void *scratch;
  size_t scratch_bytes;
} phx_batch_desc;

/* Bytes of scratch phx_classify_block needs for a block with these options (two projected
 * k-planes per thread). */
size_t phx_block_scratch_bytes(const phx_block *block, const phx_batch_desc *desc);

/*
 * Projects and classifies every cell of a block, with the given number of threads, and
 * adds the counts to stats. Threads take runs of k-slabs and stream through them with two
 * projected k-planes each, so every point is projected about once. That scratch comes from
 * desc->scratch when it is big enough, else it is allocated once per call. Returns PHX_OK,
 * PHX_E_INVALID for bad dims, PHX_E_NOMEM or PHX_E_THREAD.
 */
int phx_classify_block(phx_stats *stats, const phx_block *block, const phx_view *view,
                       const phx_batch_desc *desc);

/*
 * The same for independent cells: xyz holds count cells of 8 world points (VTK hex order,
 * 24 doubles a cell), ids count x 8 global ids or NULL (then each cell uses 0..7). Each
 * cell is projected on its own thread. Returns PHX_OK, PHX_E_INVALID, PHX_E_NOMEM or
 * PHX_E_THREAD.
 */
int phx_classify_cells(phx_stats *stats, const double *xyz, const int64_t *ids, size_t count,
                       const phx_view *view, const phx_batch_desc *desc);

/* Gathers cell (i, j, k)'s 8 points (VTK hex order) and global ids from a block. */
void phx_block_cell(double xyz[8][3], int64_t ids[8], const phx_block *block, int64_t i,
                    int64_t j, int64_t k);

/* ------------------------------------------------------------ GPU frames */

/*
 * One vertex of the GPU stage (28 bytes, the layout Module/gl reads): the projected x, y,
 * the front of the ray segment and its thickness, and the cell's global index (the cells
 * of block b are numbered after those of blocks 0 .. b-1) in bits 0..29, with bit 31
 * (PHX_GPU_TET_BIT) set when the triangle's own thickness holds in every thickness mode:
 * it belongs to a projected tet of the cell (tets mode, or a cell sent to the fallback)
 * rather than to the whole cell's fans, or it is a cell's pixel-centre triangle carrying
 * the exact segment there (phx_frame_desc.no_centre_cells); and bit 30
 * (PHX_GPU_EXACT_BIT) where the fragment must intersect its own ray with the cell, in
 * every thickness mode: a window cover (a cell across a perspective eye's plane, which
 * cannot be projected, phx_frame_desc.eye_plane) or fans whose depths a projection tie
 * made unreliable (phx_fans.exact).
 *
 * For a parallel view, front is the eye depth and thick = back - front; for a perspective
 * view, front is 1 / depth and thick = 1 / front depth - 1 / back depth, because 1 /
 * depth (unlike depth) is linear over a planar face in the image. Linear interpolation
 * across a triangle is exact on planar cells in both projections, and thick is formed in
 * double (not as the difference of two fp32 depths, which cancels for thin cells or
 * distant ones).
 */
#define PHX_GPU_TET_BIT 0x80000000u
#define PHX_GPU_EXACT_BIT 0x40000000u
/* Global cell indices fit below the flag bits: cell & PHX_GPU_CELL_MASK is the index. */
#define PHX_GPU_MAX_CELLS 0x40000000
#define PHX_GPU_CELL_MASK 0x3fffffffu

typedef struct phx_gpu_vertex {
  float x, y, front, thick;
  uint32_t cell;
  /* The point scalars at the entry and exit points (phx_frame_desc.point_scalars through
   * phx_fan_vertex_value), or NaN: none given, or a window cover. */
  float sfront, sback;
} phx_gpu_vertex;

/* The triangles of a frame, with buffers reused from frame to frame (opaque). */
typedef struct phx_frame phx_frame;

int phx_frame_create(phx_frame **out);
void phx_frame_destroy(phx_frame *frame);

typedef struct phx_frame_desc {
  int threads; /* 0: 1 */
  int tets;    /* nonzero: every cell as tets (phx_batch_desc.tets) */
  /* Culling (phx_batch_desc): skip has one byte per global cell; window as there. */
  const uint8_t *skip;
  double window[4];
  double pixel; /* phx_batch_desc.pixel: cells between pixel centres are culled (0: none) */
  /* The global index of the first block's first cell (0 unless the blocks are a part of
   * the grid, e.g. a run of k-slabs built as a block of its own): the vertices' cell
   * indices and skip count from it. Must be 0 with an order. */
  int64_t first_cell;
  /* Optional draw order: norder global cell indices, back to front. Cells not listed
   * are not drawn. NULL: every cell, in no particular order (order-independent models). */
  const int64_t *order;
  size_t norder;
  int eye_plane; /* phx_batch_desc.eye_plane: window covers for cells across the eye */
  /* Optional: 8 floats per global cell, its vertices' scalars (VTK_HEXAHEDRON order), for
   * phx_gpu_vertex.sfront and sback. centre_scalars_only: only the cells drawn by their
   * centres carry them (at the exact segment's ends, in double), the fans and tets NaN
   * (exact thickness, whose fragments take the rest from the cell's exact segment). */
  const float *point_scalars;
  int centre_scalars_only;
  /* Optional: the image the triangles are rasterised into, width x height pixels over
   * window (which must then be set), and the rasteriser's sub-pixel precision
   * (GL_SUBPIXEL_BITS, 0: 8). With them every triangle is placed where the rasteriser can
   * take it as given: clipped in double to the image (plus a pixel), so the GPU never
   * clips or sets up a triangle far larger than the image, and its corners snapped to the
   * rasteriser's sub-pixel grid, with its values evaluated there on its own plane, so the
   * snap moves no value off the plane. 0: the triangles as classified. */
  int width, height, subpixel_bits;
  /* With width and height, unless no_centre_cells is set: a cell whose image box holds
   * at most 9 pixel centres (PHX_SLIVER_CELL_CENTRES when one of its
   * faces projects to a sliver, narrower than 1/32 pixel: a face seen nearly edge-on,
   * whose snapped fans would misplace the cell's whole thickness) is drawn before
   * classification, by the exact
   * segment of its triangle faces at each centre it covers (one quarter-pixel triangle
   * each, or one for two neighbouring centres, its values evaluated on the CPU in double),
   * rather than by its case's fans:
   * counted in phx_stats.centre_cells, not in its cases. A centre where the projection
   * folds (a bow-tie face, a tangled cell) leaves the cell to classification. With tets,
   * only the cells with such a sliver face (counted in phx_stats.sliver_cells too). */
  int no_centre_cells;
  /* Optional, without an order (absorption, whose sums along a ray need none): each
   * global cell's extinction, sum_bands floats (1 to 4) as the renderer multiplies them.
   * The cells drawn by their centres then add, at each centre they cover, kappa times the
   * segment's length along the centre's ray (in double) into the frame's sums
   * (phx_frame_sums), instead of drawing a triangle there: the GPU then gets one image for
   * them rather than 84 bytes a centre. A segment across a parallel view's camera plane
   * is cut there, as the GPU cuts it, and so is one past sum_stop (optional: width x
   * height eye depths, row 0 at the top, where each pixel's ray stops: the opaque
   * geometry's). sum_accumulate: add to the last build's sums (the passes of one frame)
   * rather than start them from 0. */
  const float *sum_kappa, *sum_stop;
  int sum_bands, sum_accumulate;
  /* Auto thickness: phx_batch_desc.auto_thickness, auto_tets and tolerance. */
  int auto_thickness, auto_tets;
  double tolerance;
  /* For exact thickness, whose fragments read their cells' points: 1, every cell drawn by
   * its fans is recorded for phx_frame_flagged, not only those with a triangle flagged
   * PHX_GPU_EXACT_BIT (tets and cells drawn by their centres read none: their thickness
   * holds); 2, every cell drawn, tets and centres too (a transfer function's fragments
   * read their scalars there), but for centres that carry their scalars (point_scalars).
   * 0: only the flagged triangles' cells. */
  int flag_drawn;
} phx_frame_desc;

/*
 * Classifies every cell of the blocks and collects their triangles (3 vertices each,
 * counter-clockwise) as GPU vertices, a cell's triangles together and, with an order,
 * cells in that order. *verts points into the frame until its next build. verts NULL:
 * nothing is gathered, and the vertices are read in that order with phx_frame_next (the
 * order must then stay valid until they are read). stats
 * receives the counts (it is zeroed first). Returns the number of vertices (>= 0), or
 * PHX_E_INVALID (bad blocks, PHX_GPU_MAX_CELLS cells or more, an order index out of range),
 * PHX_E_NOMEM or PHX_E_THREAD. Buffers grow geometrically and are kept, so a frame that
 * is no bigger than an earlier one allocates nothing.
 */
int64_t phx_frame_build(const phx_gpu_vertex **verts, phx_stats *stats, phx_frame *frame,
                        const phx_block *blocks, size_t nblocks, const phx_view *view,
                        const phx_frame_desc *desc);

/*
 * The next vertices of a frame built with verts NULL, in its order: up to max (rounded down
 * to whole triangles) of them, *n set to how many. Unordered frames are read where the
 * classification left them; ordered ones are gathered into a staging buffer of max vertices
 * that the frame keeps. The pointer holds until the next call. Returns NULL with *n = 0 at
 * the end (or when the stage cannot be allocated: PHX_E_NOMEM is not told apart, so a
 * caller compares what it read with the count phx_frame_build returned).
 */
const phx_gpu_vertex *phx_frame_next(phx_frame *frame, size_t max, size_t *n);

/* Reads a frame built with verts NULL again from its start (phx_frame_next): a redraw of
 * the same triangles. */
void phx_frame_rewind(phx_frame *frame);

/* The sums of the builds since the last one without sum_accumulate
 * (phx_frame_desc.sum_kappa): width x height pixels of sum_bands floats, row 0 at the top
 * (phx_gl_read's order); what the GPU adds to its own image of the frame. NULL when that
 * build had no sums (or *centres 0: none were added); *centres the centres summed. Holds
 * until the next build. */
const float *phx_frame_sums(phx_frame *frame, uint64_t *centres);

/* The cells of the last build some of whose triangles carry PHX_GPU_EXACT_BIT (and so
 * read the cell's points on the GPU), as global cell ids, ascending and each once:
 * *cells points into the frame until its next build. Returns their count, or
 * PHX_E_NOMEM / PHX_E_INVALID. */
int64_t phx_frame_flagged(phx_frame *frame, const int64_t **cells);

/* ----------------------------------------------------- random test cells */

typedef enum phx_random_mode {
  PHX_RANDOM_CUBE = 0,  /* the paper's experiment: 8 vertices uniform in the unit cube */
  PHX_RANDOM_PLANAR,    /* random convex hexahedra with planar faces */
  PHX_RANDOM_PERTURBED  /* a unit cube, Gaussian noise sigma 0.15, random rotation */
} phx_random_mode;

/* A small, fast, reproducible generator (splitmix64 seeding a xoshiro256**). */
typedef struct phx_rng {
  uint64_t s[4];
} phx_rng;

void phx_rng_seed(phx_rng *rng, uint64_t seed);
uint64_t phx_rng_next(phx_rng *rng);
double phx_rng_uniform(phx_rng *rng); /* [0, 1) */
double phx_rng_normal(phx_rng *rng);  /* standard normal */

/*
 * Writes one random hexahedron (VTK order) of the given mode into xyz. For PLANAR the
 * faces are planar up to rounding of the vertex coordinates. Returns PHX_OK.
 */
int phx_random_hex(double xyz[8][3], phx_rng *rng, phx_random_mode mode);

#ifdef __cplusplus
}
#endif

/* The accuracy references: built-in grids and the CPU reference ray caster. */
#include "phx_ref.h"
/* Visibility order (MPVO). */
#include "phx_sort.h"

#endif /* PHX_H */
