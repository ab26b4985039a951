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

/* Where a data array lives: on the points or on the cells of its block. */
enum { PHX_POINT_DATA = 0, PHX_CELL_DATA = 1, PHX_ANY_DATA = -1 };

/*
 * One data array of one block, as the file's reader (VTK) gives it, converted to double.
 * name: the VTK array name (never NULL or empty). association: PHX_POINT_DATA or
 * PHX_CELL_DATA. components: 1 or more (Momentum: 3). values: tuples * components
 * doubles, tuple-major (the components of a tuple are adjacent), with tuples the points
 * of the block in its i-fastest order (i + ni*(j + nj*k), as phx_block's xyz), or its
 * cells in the same order over cell indices (i + (ni-1)*(j + (nj-1)*k)). NaN and Inf
 * pass through unchanged. name and values are owned by the grid.
 */
typedef struct phx_grid_array {
  const char *name;
  int association;
  int components;
  const double *values;
} phx_grid_array;

/*
 * A grid read from a file: one phx_block per 3D structured block, in file order.
 * blocks[b].xyz points to double arrays owned by the grid (i fastest, see phx_block);
 * blocks[b].id_offset is the sum of the point counts of blocks 0 .. b-1, so point ids
 * are distinct across blocks. total_points and total_cells sum over blocks; skipped_2d
 * counts the structured blocks dropped because they have fewer than 2 points along some
 * axis (no hexahedra). Zero-initialise before the first phx_grid_read.
 * arrays[b] (b < nblocks) holds narrays[b] data arrays of block b: its point arrays in
 * the reader's order, then its cell arrays. Blocks differ when the file's blocks do (a
 * name may be on some blocks only, or on points in one block and cells in another).
 * arrays and narrays are NULL when nblocks is 0; arrays[b] is NULL when narrays[b] is 0.
 */
typedef struct phx_grid {
  size_t nblocks;
  phx_block *blocks;
  int64_t total_points, total_cells;
  size_t skipped_2d;
  phx_grid_array **arrays; /* arrays[b]: narrays[b] entries, owned by the grid */
  size_t *narrays;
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
 * q_path: an optional PLOT3D solution (Q) file for a PLOT3D xyz path, or NULL. Its
 * values become point arrays (below); when it is at fault, the message names q_path.
 * Any other format with a q_path gives PHX_E_INVALID.
 * Points are converted to double; NaN and Inf pass through unchanged.
 * Data arrays (see phx_grid): every named numeric point and cell data array of each
 * structured block is kept, converted to double: PLOT3D Q files give point arrays
 * (Density, Momentum, StagnationEnergy, ...; the IBlank of an xyz file with iblank is a
 * point array too), function files Function0, ...; CGNS vertex solutions point arrays
 * and cell-centred ones cell arrays; .vts and .vtk files whatever point and cell data
 * they hold. Skipped without an error: string and other non-numeric arrays, unnamed
 * arrays, VTK's blanking bookkeeping (vtkGhostType) and arrays whose tuple count is not
 * the block's point or cell count. Field data is not kept. A file without data arrays
 * reads with narrays[b] == 0 for every block. The arrays take 8 bytes per value, on top
 * of VTK's copy while the file is read.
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
 * threads' stderr output is lost meanwhile. The memory budget is the default of
 * phx_grid_memory_budget (see phx_grid_read_limited).
 */
int phx_grid_read(phx_grid *grid, const char *path, const char *q_path, char *err, size_t errlen);

/*
 * phx_grid_read with a memory budget of max_bytes (0: phx_grid_memory_budget's default).
 * Before a reader allocates, the header of a .vts, legacy .vtk or binary PLOT3D xyz file
 * is read and what it claims (extents, dimensions, grid counts, components) is compared
 * with what the file can hold: its size for raw data, 1032 times its size for
 * zlib-compressed .vts data (deflate's ceiling); .gz files are checked once unpacked, by
 * the unpacked size. A file that cannot hold its claim gives PHX_E_FORMAT with both
 * sizes in err. The read's memory (VTK's copy plus the grid's doubles: points * 3 * 8 and
 * 8 bytes per array value) is estimated from the header and, for every format, checked
 * again before the copy into the grid; over max_bytes gives PHX_E_NOMEM with "needs X for
 * the grid; the memory budget is Y (--max-memory)" (the option phx takes the budget from).
 * Otherwise as phx_grid_read.
 */
int phx_grid_read_limited(phx_grid *grid, const char *path, const char *q_path,
                          uint64_t max_bytes, char *err, size_t errlen);

/* The budget phx_grid_read_limited applies: max_bytes, or when it is 0 half the physical
 * memory (sysconf's pages times page size; 4 GiB when unknown). Half, because the grid is
 * not the only thing in memory (the renderer's buffers and the system's own need the
 * rest), and a budget of all memory would let a read swap for minutes before failing. */
uint64_t phx_grid_memory_budget(uint64_t max_bytes);

/* Whether need bytes for what (e.g. "the grid") fit the budget phx_grid_memory_budget
 * gives for max_bytes: PHX_OK, or PHX_E_NOMEM with the budget messages' one sentence in
 * err ("needs 63 KB for the grid; the memory budget is 10 KB (--max-memory)"); err holds
 * errlen bytes. Every allocation proportional to a grid checks it first. */
int phx_grid_memory_check(char *err, size_t errlen, double need, uint64_t max_bytes,
                          const char *what);

/* Frees what phx_grid_read allocated, arrays included, and zeroes grid. Safe on a zeroed
 * grid and NULL. Every pointer into the grid (blocks, xyz, arrays, names, values) is
 * invalid afterwards. */
void phx_grid_free(phx_grid *grid);

/*
 * The first array of block `block` named `name` (exact, case-sensitive) whose association
 * is `association` (PHX_POINT_DATA or PHX_CELL_DATA), or of either association when it
 * is PHX_ANY_DATA (point arrays come first). Returns NULL when grid or name is NULL,
 * block >= grid->nblocks, or there is no such array. The result is owned by the grid.
 */
const phx_grid_array *phx_grid_find_array(const phx_grid *grid, size_t block, const char *name,
                                          int association);

/*
 * Writes the distinct names of the arrays of `association` (PHX_POINT_DATA,
 * PHX_CELL_DATA or PHX_ANY_DATA) over all blocks, in order of first appearance (block 0
 * first), joined by ", ", into out, e.g. "Density, Momentum, StagnationEnergy": the list
 * for a message like "no array 'X' (the grid has: Density, Momentum)". An empty string
 * when there are none. out holds outlen bytes and is always NUL-terminated when
 * outlen > 0 (a list that does not fit is cut short); out may be NULL when outlen is 0.
 * Returns the number of distinct names (all of them, also when the list was cut), or
 * PHX_E_INVALID when grid is NULL or out is NULL with outlen > 0.
 */
int phx_grid_array_names(const phx_grid *grid, char *out, size_t outlen, int association);

/*
 * Axis-aligned bounds {xmin,xmax,ymin,ymax,zmin,zmax} over every point whose three
 * coordinates are finite. Returns PHX_OK, or PHX_E_INVALID when grid is NULL or has no
 * such point. bounds must hold 6 doubles.
 */
int phx_grid_bounds(const phx_grid *grid, double bounds[6]);

/*
 * Writes a built-in grid (phx_gen_parse) as a VTK XML structured grid (.vts): point array
 * density, cell arrays kappa and emission (nbands components), under the names phx render
 * uses for built-in grids, so that VTK and ParaView users render the same scene. Returns
 * PHX_OK, or PHX_E_INVALID with a one-line message when the file cannot be written.
 */
int phx_gen_write_vts(const phx_gen_grid *grid, const char *path, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif /* PHX_IO_H */
