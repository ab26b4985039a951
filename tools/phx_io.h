/*
 * phx_io.h - structured-grid files into phx_block arrays, through VTK's readers.
 *
 * The library phx_vtkio is C++ inside (VTK IO modules only, never rendering) with this
 * plain C99 interface. It turns files into core arrays and holds no geometry.
 */
#ifndef PHX_IO_H
#define PHX_IO_H

#include <stddef.h>
#include <stdint.h>

#include "phx.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * A grid read from a file: one phx_block per 3D structured block, in file order.
 * blocks[b].xyz points to double arrays owned by the grid (i fastest, see phx_block);
 * blocks[b].id_offset is the sum of the point counts of blocks 0 .. b-1, so point ids
 * are distinct across blocks. total_points and total_cells sum over blocks; skipped_2d
 * counts the structured blocks dropped because they have fewer than 2 points along some
 * axis (no hexahedra). Zero-initialise before the first phx_grid_read.
 */
typedef struct phx_grid {
  size_t nblocks;
  phx_block *blocks;
  int64_t total_points, total_cells;
  size_t skipped_2d;
  void *internal_; /* owned storage */
} phx_grid;

/*
 * Reads path into grid. The format follows the file name (case-insensitive):
 *  - .vts: VTK XML structured grid;
 *  - .vtk: legacy VTK, which must hold a STRUCTURED_GRID;
 *  - .cgns: CGNS (ADF or HDF5), all bases, families and structured zones;
 *  - .p3d: PLOT3D JSON meta file (vtkPlot3DMetaReader);
 *  - .gz: gunzipped to a temporary file first, then read by the name without .gz;
 *  - anything else: a PLOT3D xyz file. Binary layouts are auto-detected; a file that
 *    looks like text is read as formatted (ASCII) PLOT3D, multi-grid or single-grid,
 *    whichever layout its leading integers and value count fit.
 * q_path: an optional PLOT3D solution (Q) file for a PLOT3D xyz path, or NULL. It is
 * checked by reading it (its values are not kept); when it is at fault, the message
 * names q_path. Any other format with a q_path gives PHX_E_INVALID.
 * Points are converted to double; NaN and Inf pass through unchanged.
 * Returns PHX_OK, or a negative phx_status: PHX_E_IO (missing or unreadable file),
 * PHX_E_FORMAT (empty, truncated, malformed or unsupported content, no 3D structured
 * block), PHX_E_NOMEM, PHX_E_INVALID (NULL grid or path, misplaced q_path). On failure
 * grid is left zeroed and err gets one line "PATH: problem" (VTK's own messages are
 * captured and never printed).
 * Preconditions: grid is zeroed or was freed with phx_grid_free (its contents are
 * overwritten, not freed). err holds errlen bytes and is always NUL-terminated when
 * errlen > 0; err may be NULL when errlen is 0. Not thread-safe: for the duration of the
 * call VTK's global output window and stderr log level are swapped, and file descriptor 2
 * goes to a temporary file (the CGNS and HDF5 libraries print there themselves), so other
 * threads' stderr output is lost meanwhile.
 */
int phx_grid_read(phx_grid *grid, const char *path, const char *q_path, char *err, size_t errlen);

/* Frees what phx_grid_read allocated and zeroes grid. Safe on a zeroed grid and NULL. */
void phx_grid_free(phx_grid *grid);

/*
 * Axis-aligned bounds {xmin,xmax,ymin,ymax,zmin,zmax} over every point whose three
 * coordinates are finite. Returns PHX_OK, or PHX_E_INVALID when grid is NULL or has no
 * such point. bounds must hold 6 doubles.
 */
int phx_grid_bounds(const phx_grid *grid, double bounds[6]);

#ifdef __cplusplus
}
#endif

#endif /* PHX_IO_H */
