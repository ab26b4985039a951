/**
 * phxRegions.h - the distributed, exact order of the representation: one convex region
 * per MPI rank, the regions tiling the scene, and every rank holding the cells that meet
 * its region (its share and a halo), so that each rank draws exactly its region's part of
 * every ray (vtkProjectedHexahedraMapper's cropping) and ParaView's ordered compositing,
 * given the regions as the ranks' boxes, blends the ranks' images in a visibility order.
 * Internal to the representation.
 */
#ifndef phxRegions_h
#define phxRegions_h

#include "vtkSmartPointer.h"

class vtkDataObject;
class vtkMultiBlockDataSet;
class vtkMultiProcessController;

namespace phxregions
{
struct Result
{
  vtkSmartPointer<vtkMultiBlockDataSet> Cells; // this rank's structured blocks
  double Region[6];                            // its box, within the grid's bounds
  double Crop[6];      // Region with the sides on the grid's bounds open (+-inf)
  long long Share = 0; // cells whose centre lies in Region ([lo, hi) on shared sides)
  long long Held = 0;  // cells held: Share and the halo
  long long Blocks = 0;
  double Seconds = 0; // the tree and the exchange on this rank (after the ranks meet)
};

/**
 * Collective over controller (every rank must call it): the regions of a kd-tree over a
 * sample of all ranks' cell centres (phx_kd_regions, balanced by cells), and the
 * exchange. Each rank's structured 3D blocks in pieces are cut into tiles of 8^3 cells;
 * in each tile, the range of cells whose points' box meets a region is sent to its rank
 * as a sub-extent (neighbours along i merged), keeping the structure (point and cell
 * data with them). Returns false,
 * with no exchange, where no rank has a cell or the cells' bounds are flat.
 */
bool Redistribute(vtkDataObject* pieces, vtkMultiProcessController* controller, Result& out);
}

#endif
