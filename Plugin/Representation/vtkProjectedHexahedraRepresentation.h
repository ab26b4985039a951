/**
 * @class   vtkProjectedHexahedraRepresentation
 * @brief   ParaView's "Projected Hexahedra" representation of structured grids
 *
 * The representation behind "Projected Hexahedra" in the Representation list of
 * structured grids and of composite datasets of them (multiblock PLOT3D, CGNS). It feeds
 * vtkProjectedHexahedraMapper, which projects every hexahedron of the grid whole and
 * composites in 32-bit float, in an exact visibility order: nothing is tetrahedralized
 * or resampled (ParaView's own structured-grid volume representation tetrahedralizes).
 *
 * In the style of vtkImageVolumeRepresentation, it caches the input piece (structured
 * blocks only, their ghost cells cropped), hands it to the view with SetPiece, declares
 * NEED_ORDERED_COMPOSITING and its bounds, and asks the view to order ranks by those
 * bounds (USE_BOUNDS_FOR_REDISTRIBUTION): structured pieces are not moved.
 *
 * In parallel, ParaView composites the ranks' images in the order of their pieces'
 * bounding boxes. Absorption-only images are products of transmittances and do not
 * depend on that order. Emission and transfer-function images do; when the bounding
 * boxes of two ranks' pieces overlap (usual for curvilinear pieces), no box order is
 * right for every pixel, and the representation says so once in a warning.
 * SetParallelRendering(ONE_RANK) sends every piece to the first rank instead, which
 * draws them all in an exact order.
 *
 * Input it cannot draw (no structured 3D blocks, no array to colour by, or a missing
 * extinction or emission array) gives one warning per new reason, and nothing is drawn.
 * The blocks of a composite that are not structured grids are left out, with a warning
 * that counts them.
 *
 * The colour map and opacity map are the view's LookupTable and ScalarOpacityFunction,
 * shared with the built-in Volume representation, so the colour map editor drives them.
 */
#ifndef vtkProjectedHexahedraRepresentation_h
#define vtkProjectedHexahedraRepresentation_h

#include "vtkRemotingProjectedHexahedraModule.h" // For export macro
#include "vtkSmartPointer.h"                     // For ivars
#include "vtkVolumeRepresentation.h"

#include <string> // For ivars

class vtkDoubleArray;
class vtkPolyDataMapper;
class vtkProjectedHexahedraMapper;
class vtkStringArray;

class VTKREMOTINGPROJECTEDHEXAHEDRA_EXPORT vtkProjectedHexahedraRepresentation
  : public vtkVolumeRepresentation
{
public:
  static vtkProjectedHexahedraRepresentation* New();
  vtkTypeMacro(vtkProjectedHexahedraRepresentation, vtkVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  int ProcessViewRequest(vtkInformationRequestKey* request_type, vtkInformation* inInfo,
    vtkInformation* outInfo) override;

  ///@{
  /**
   * Forwarded to vtkProjectedHexahedraMapper (see its documentation for the values).
   */
  void SetOpticalModel(int model);
  void SetThicknessMode(int mode);
  void SetTolerance(double tolerance);
  void SetCellMode(int mode);
  void SetSortMode(int mode);
  void SetTransferFunctionIntegration(int mode);
  void SetTransferFunctionSamples(int samples);
  void SetNumberOfThreads(int threads);
  void SetKeepSegments(int keep);
  ///@}

  enum ParallelRenderingModes
  {
    DISTRIBUTED = 0, // one region per rank, a halo exchanged, each rank cropped to its region
    ONE_RANK = 1,    // the pieces sent to the first rank, drawn there in an exact order
    PIECES = 2       // every rank draws its piece; ParaView orders the ranks by their bounds
  };

  /**
   * How the pieces of several ranks are drawn (default DISTRIBUTED).
   * - DISTRIBUTED: the exact order of a serial render, distributed. The grid's bounds are
   *   cut into one convex box per rank (a kd-tree balanced by cells, phx_kd_regions);
   *   each rank receives the cells that meet its box (its share and a halo, as
   *   structured sub-extents), draws only the part of each ray inside its box (the
   *   mapper's cropping) and reports the box to the view, whose ordered compositing
   *   (IceT) blends the ranks' images in the boxes' visibility order. Absorption only
   *   needs no order: its pieces are drawn as they are.
   * - ONE_RANK: every piece sent to the first rank, which draws them all.
   * - PIECES: every rank draws its own piece, blended in the order of the pieces'
   *   bounding boxes: exact only for absorption or pieces whose boxes do not overlap (the
   *   representation warns when they do).
   */
  void SetParallelRendering(int mode);
  int GetParallelRendering() { return this->ParallelRendering; }

  ///@{
  /**
   * The cell arrays of the emission-absorption and absorption-only models, in the
   * signature of ParaView's array-selection properties (only the name is used).
   */
  void SelectExtinctionArray(int, int, int, int, const char* name);
  void SelectEmissionArray(int, int, int, int, const char* name);
  ///@}

  ///@{
  /**
   * The last render on this rank, for the information properties: every statistic of
   * vtkProjectedHexahedraMapper::GetLastRenderStatistics() as (name, value) string
   * pairs; the paper's case counts (degenerate, nonconvex, standard, alt_a ... alt_d,
   * count2, count4, count0, unclassified); the seconds of each phase (gather, upload,
   * sort, classify, draw, read, composite, total). Empty before the first render.
   */
  vtkStringArray* GetLastRenderStatistics();
  vtkDoubleArray* GetLastRenderCaseCounts();
  vtkDoubleArray* GetLastRenderPhaseSeconds();
  ///@}

  /**
   * The names of the cases of GetLastRenderCaseCounts(), in its order (those of their
   * statistics in GetLastRenderStatistics()).
   */
  vtkStringArray* GetCaseNames();

  /**
   * Why nothing is drawn, or empty when the input is drawable.
   */
  const char* GetUnusableReason() { return this->Unusable.c_str(); }

  /**
   * What the representation warns about now: why nothing is drawn or the blocks left
   * out (as the last warning said), and on the first rank whether the ranks' pieces
   * overlap for an order-dependent model. Empty when there is nothing to say.
   */
  vtkStringArray* GetWarnings();

#ifndef __VTK_WRAP__
  /**
   * Empty when the running ParaView is the one the plugin was built against, else what
   * to do about it (warned once when the plugin is loaded). The environment variable
   * PHX_PARAVIEW_VERSION stands in for the running version, to test the message.
   */
  static std::string GetVersionMismatch();

  /**
   * The mapper (C++ only: the server manager does not know its class).
   */
  vtkProjectedHexahedraMapper* GetMapper();
#endif

protected:
  vtkProjectedHexahedraRepresentation();
  ~vtkProjectedHexahedraRepresentation() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  bool AddToView(vtkView* view) override;
  bool RemoveFromView(vtkView* view) override;

  // The mapper's array selection from the representation's, and whether there is
  // anything to draw (warns once per new reason when not).
  void UpdateMapperParameters();
  std::string CheckDrawable(const char* colorArray, int association);
  // The cache's 3D structured blocks, bounds and size (DataSize, DataBounds).
  void Tally();
  void SetArrayName(std::string& field, const char* name);
  // Warns, once per data change, when the model depends on the order of the ranks and
  // their pieces' bounding boxes overlap; and, on every update, when the ranks were given
  // different transfer functions. Collective over the global controller.
  void CheckRanks();
  // ONE_RANK with several ranks: the pieces sent to the first rank, which keeps them all
  // (the others keep nothing). Collective over the global controller.
  void GatherOnFirstRank();
  // DISTRIBUTED with several ranks and an order-dependent model: the regions and the halo
  // exchange (phxRegions.h), and the mapper cropped to this rank's region. Collective.
  void DistributeRegions();
  // With several ranks compositing an emission + absorption image: why ParaView's 8-bit
  // blend of the ranks (IceT) cannot be exact for these cells ("" when none). Local.
  std::string CompositingLimit();
  std::string LimitKey, Limit; // CompositingLimit's data and arrays, and its answer

  vtkSmartPointer<vtkDataObject> Cache;
  vtkSmartPointer<vtkProjectedHexahedraMapper> Mapper;
  vtkSmartPointer<vtkPolyDataMapper> OutlineMapper;
  vtkSmartPointer<vtkStringArray> Statistics;
  vtkSmartPointer<vtkDoubleArray> CaseCounts;
  vtkSmartPointer<vtkDoubleArray> PhaseSeconds;
  std::string ExtinctionArray;
  std::string EmissionArray;
  int OpticalModel;
  std::string Unusable;        // why nothing is drawn ("" when drawable)
  std::string LastWarning;     // the last warning given (not repeated)
  std::string OrderWarning;    // CheckRanks' overlap, until the next check ("" none)
  vtkMTimeType OrderCheckTime; // the data time CheckRanks last saw
  std::string TransferWarning; // CheckRanks' transfer functions that differ ("" none)
  int ParallelRendering = DISTRIBUTED;
  bool HasRegion = false;     // DistributeRegions drew this rank's region
  double Region[6];           // this rank's box, reported to the view as its bounds
  long long RegionCells[3];   // its share, the cells held (share and halo), the blocks
  double RegionSeconds = 0;   // the last exchange's time on this rank
  int StructuredBlocks = 0;    // this rank's 3D structured blocks
  int SkippedBlocks = 0;       // this rank's leaves that are not structured grids
  int BadBlocks = 0;           // its structured leaves whose counts disagree with their dims
  std::string BadCounts;       // why, for the first of them
  vtkSmartPointer<vtkStringArray> Warnings;
  vtkSmartPointer<vtkStringArray> CaseNames;

private:
  vtkProjectedHexahedraRepresentation(const vtkProjectedHexahedraRepresentation&) = delete;
  void operator=(const vtkProjectedHexahedraRepresentation&) = delete;
};

#endif
