/**
 * @class   vtkProjectedHexahedraMapper
 * @brief   Volume rendering of curvilinear (structured) grids by projecting each hexahedron
 *
 * vtkProjectedHexahedraMapper renders a vtkStructuredGrid, or a vtkMultiBlockDataSet /
 * vtkPartitionedDataSet(Collection) of them sorted as one scene, by projecting every
 * hexahedron whole as a few triangle fans and compositing in 32-bit float on the GPU,
 * in an exact visibility order where the optical model needs one. No tetrahedralization
 * and no resampling: the cells drawn are the grid's own.
 *
 * Optical models:
 * - TransferFunction (the default): point or cell scalars, selected the VTK way
 *   (SetScalarMode, SelectScalarArray), through the vtkVolumeProperty's colour and
 *   scalar-opacity functions and its ScalarOpacityUnitDistance. A multi-component array
 *   is reduced to its magnitude or one component (SetVectorMode), as ParaView does:
 *   independent components are not supported.
 * - EmissionAbsorption: per-cell extinction and emission arrays (SetExtinctionArrayName,
 *   SetEmissionArrayName) of 1 to 4 components, one band each.
 * - AbsorptionOnly: the extinction array only; the result is the optical depth per band,
 *   which needs no visibility order at all (radiography). On screen it is drawn as
 *   absorbing white matter (1 - exp(-tau)) over the scene.
 *
 * The last frame's float result is GetFloatImage(); GetLastRenderStatistics() tells what
 * the frame did (the paper's case counts, the sort, the time per phase).
 *
 * The concrete class is vtkOpenGLProjectedHexahedraMapper, which New() returns through
 * the object factory. The volume's matrix, the camera (parallel or perspective) and the
 * opaque geometry drawn before the volume (through the depth buffer) are honoured.
 * Translucent geometry is composited before the volume, as with VTK's other volume
 * mappers, so it does not interleave with it.
 *
 * @sa vtkUnstructuredGridVolumeMapper vtkProjectedTetrahedraMapper vtkEXRImageWriter
 */
#ifndef vtkProjectedHexahedraMapper_h
#define vtkProjectedHexahedraMapper_h

#include "vtkAbstractVolumeMapper.h"
#include "vtkRenderingProjectedHexahedraModule.h" // For export macro

class vtkFieldData;
class vtkImageData;
class vtkRenderWindow;

class VTKRENDERINGPROJECTEDHEXAHEDRA_EXPORT vtkProjectedHexahedraMapper
  : public vtkAbstractVolumeMapper
{
public:
  /**
   * The OpenGL implementation (vtkOpenGLProjectedHexahedraMapper) through the object
   * factory; this module's factory registers itself on the first call.
   */
  static vtkProjectedHexahedraMapper* New();
  vtkTypeMacro(vtkProjectedHexahedraMapper, vtkAbstractVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * The input: a vtkStructuredGrid, or a composite dataset (vtkMultiBlockDataSet,
   * vtkPartitionedDataSet, vtkPartitionedDataSetCollection) of them.
   */
  void SetInputData(vtkDataObject* input) { this->SetInputDataObject(0, input); }

  enum OpticalModels
  {
    ABSORPTION_ONLY = 0,
    EMISSION_ABSORPTION = 1,
    TRANSFER_FUNCTION = 2
  };
  ///@{
  /**
   * The optical model. Default TRANSFER_FUNCTION.
   */
  vtkSetClampMacro(OpticalModel, int, ABSORPTION_ONLY, TRANSFER_FUNCTION);
  vtkGetMacro(OpticalModel, int);
  void SetOpticalModelToAbsorptionOnly() { this->SetOpticalModel(ABSORPTION_ONLY); }
  void SetOpticalModelToEmissionAbsorption() { this->SetOpticalModel(EMISSION_ABSORPTION); }
  void SetOpticalModelToTransferFunction() { this->SetOpticalModel(TRANSFER_FUNCTION); }
  ///@}

  enum ThicknessModes
  {
    FANS = 0,
    FRAGMENT_EXACT = 1,
    AUTO = 2
  };
  ///@{
  /**
   * How a fragment's path length through its cell is found: FANS interpolates it over the
   * projected fans (the paper; exact for planar faces), FRAGMENT_EXACT intersects each
   * fragment's own ray with the cell's triangles, AUTO chooses per cell and per frame:
   * the fans where a bound on their error (from the faces' non-planarity and the view) is
   * within Tolerance, exact thickness elsewhere (the exact segment for the fan triangles
   * over it with a transfer function, the cell's tets with cell data). Default FANS.
   */
  vtkSetClampMacro(ThicknessMode, int, FANS, AUTO);
  vtkGetMacro(ThicknessMode, int);
  void SetThicknessModeToFans() { this->SetThicknessMode(FANS); }
  void SetThicknessModeToFragmentExact() { this->SetThicknessMode(FRAGMENT_EXACT); }
  void SetThicknessModeToAuto() { this->SetThicknessMode(AUTO); }
  ///@}

  ///@{
  /**
   * AUTO thickness: the largest thickness error a fan triangle may have, as a fraction of
   * the input's bounds diagonal D (so a cell's optical-depth error is at most Tolerance x
   * kappa x D on any ray); cells beyond it are measured per fragment with a transfer
   * function, and drawn as their tets (the cell's own triangle faces, exact thickness) with
   * cell data. The statistics count the cells of each model (auto_fans_cells,
   * auto_exact_cells, auto_exact_triangles, auto_tets_cells). AUTO_INTEGRATION of a transfer function: the
   * estimated integration error allowed per ray of length D (it must then be > 0).
   * Clamped to [0, 1]; default 1e-4.
   */
  vtkSetClampMacro(Tolerance, double, 0.0, 1.0);
  vtkGetMacro(Tolerance, double);
  ///@}

  ///@{
  /**
   * Kept segments: a frame keeps its fragments' segments on the GPU, so that the
   * transfer-function edits after it (the camera still) composite them without drawing
   * (statistics resolved_segments, kept_segments). Needs GL 4.3 (otherwise every edit
   * draws); at most 512 MiB.
   * - KEEP_SEGMENTS_OFF (0, KeepSegmentsOff): every edit draws.
   * - KEEP_SEGMENTS_ON_EDIT (1, KeepSegmentsOn, the default): the first edit after a
   *   camera move draws and keeps (about 2x its draw on llvmpipe), the edits after it
   *   composite.
   * - KEEP_SEGMENTS_ON_MOVE (2): every full-detail frame that sorts and classifies (a
   *   camera move) keeps too, in an order (emission, transfer functions), so that even the
   *   first edit after it composites; each such frame then costs the keeping. For
   *   sessions that alternate camera moves and colour-map edits. Interactive frames
   *   drawn at a coarser level of detail do not keep.
   */
  enum KeepSegmentsModes
  {
    KEEP_SEGMENTS_OFF = 0,
    KEEP_SEGMENTS_ON_EDIT = 1,
    KEEP_SEGMENTS_ON_MOVE = 2
  };
  vtkSetClampMacro(KeepSegments, int, KEEP_SEGMENTS_OFF, KEEP_SEGMENTS_ON_MOVE);
  vtkGetMacro(KeepSegments, int);
  vtkBooleanMacro(KeepSegments, int);
  void SetKeepSegmentsToOff() { this->SetKeepSegments(KEEP_SEGMENTS_OFF); }
  void SetKeepSegmentsToOnEdit() { this->SetKeepSegments(KEEP_SEGMENTS_ON_EDIT); }
  void SetKeepSegmentsToOnMove() { this->SetKeepSegments(KEEP_SEGMENTS_ON_MOVE); }
  ///@}

  enum CellModes
  {
    HEXAHEDRA = 0,
    TETRAHEDRA = 1
  };
  ///@{
  /**
   * HEXAHEDRA projects each cell whole; TETRAHEDRA splits every cell into tetrahedra
   * (for comparison; degenerate cells fall back to tetrahedra in either mode). Default
   * HEXAHEDRA.
   */
  vtkSetClampMacro(CellMode, int, HEXAHEDRA, TETRAHEDRA);
  vtkGetMacro(CellMode, int);
  void SetCellModeToHexahedra() { this->SetCellMode(HEXAHEDRA); }
  void SetCellModeToTetrahedra() { this->SetCellMode(TETRAHEDRA); }
  ///@}

  enum SortModes
  {
    SORT_AUTO = 0,
    SORT_NONE = 1,
    SORT_CENTROID = 2,
    SORT_MPVO = 3,
    SORT_IMAGE_SPACE_EXACT = 4
  };
  ///@{
  /**
   * The visibility order of the emitting models (absorption only needs none). AUTO: MPVO
   * for one block with a convex boundary (exact there), otherwise IMAGE_SPACE_EXACT (MPVO
   * plus an A-buffer of the exterior faces, exact across gaps, concavities and blocks).
   * CENTROID sorts cell centroids like vtkProjectedTetrahedraMapper (approximate). NONE
   * draws in cell order. Default AUTO.
   */
  vtkSetClampMacro(SortMode, int, SORT_AUTO, SORT_IMAGE_SPACE_EXACT);
  vtkGetMacro(SortMode, int);
  void SetSortModeToAuto() { this->SetSortMode(SORT_AUTO); }
  void SetSortModeToNone() { this->SetSortMode(SORT_NONE); }
  void SetSortModeToCentroid() { this->SetSortMode(SORT_CENTROID); }
  void SetSortModeToMPVO() { this->SetSortMode(SORT_MPVO); }
  void SetSortModeToImageSpaceExact() { this->SetSortMode(SORT_IMAGE_SPACE_EXACT); }
  ///@}

  ///@{
  /**
   * Cell arrays of the absorption and emission models: extinction kappa (per unit length,
   * >= 0) and emission E, 1 to 4 components (bands) each, the same number in both.
   * Emission defaults to 0 in absorption-only mode and is required otherwise. Default
   * nullptr (none).
   */
  vtkSetStringMacro(ExtinctionArrayName);
  vtkGetStringMacro(ExtinctionArrayName);
  vtkSetStringMacro(EmissionArrayName);
  vtkGetStringMacro(EmissionArrayName);
  ///@}

  enum VectorModes
  {
    MAGNITUDE = 0,
    COMPONENT = 1
  };
  ///@{
  /**
   * How multi-component scalars become one (transfer-function model): their MAGNITUDE
   * (the default) or the COMPONENT VectorComponent (default 0).
   */
  vtkSetClampMacro(VectorMode, int, MAGNITUDE, COMPONENT);
  vtkGetMacro(VectorMode, int);
  vtkSetClampMacro(VectorComponent, int, 0, VTK_INT_MAX);
  vtkGetMacro(VectorComponent, int);
  ///@}

  enum TransferFunctionIntegrations
  {
    PREINTEGRATED = 0,
    AVERAGE = 1,
    PIECES = 2,
    AUTO_INTEGRATION = 3
  };
  ///@{
  /**
   * How the transfer function is integrated over a fragment's segment: PREINTEGRATED
   * (partial pre-integration, the default), AVERAGE (the function at the mean scalar),
   * PIECES (TransferFunctionSamples midpoint pieces, default 8, 1..64), or
   * AUTO_INTEGRATION: per segment, pre-integrated whole where its estimated error (the
   * deviation of the transfer function's extinction and colour from their chords at the
   * segment's middle scalar) is within Tolerance per ray of length D (the bounds
   * diagonal), else cut into the fewest pre-integrated pieces, at most
   * TransferFunctionSamples, that bring it there. The statistics count the cells whose
   * scalar range it keeps whole (tf_whole_cells) and may cut (tf_cut_cells).
   */
  vtkSetClampMacro(TransferFunctionIntegration, int, PREINTEGRATED, AUTO_INTEGRATION);
  void SetTransferFunctionIntegrationToAuto()
  {
    this->SetTransferFunctionIntegration(AUTO_INTEGRATION);
  }
  vtkGetMacro(TransferFunctionIntegration, int);
  vtkSetClampMacro(TransferFunctionSamples, int, 1, 64);
  vtkGetMacro(TransferFunctionSamples, int);
  ///@}

  ///@{
  /**
   * Texels of the transfer function's table over its nodes' range. Default 4096.
   */
  vtkSetClampMacro(TransferFunctionTableSize, int, 2, 65536);
  vtkGetMacro(TransferFunctionTableSize, int);
  ///@}

  ///@{
  /**
   * Threads of the classification and the sort; 0 (the default) uses every CPU.
   */
  vtkSetClampMacro(NumberOfThreads, int, 0, 256);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /**
   * Interactive level of detail, VTK's way (as vtkGPUVolumeRayCastMapper's
   * AutoAdjustSampleDistances): when on, each frame draws the finest lattice whose
   * estimated time fits the volume's allocated render time (vtkProp::
   * GetAllocatedRenderTime, which the renderer derives from the render window's
   * DesiredUpdateRate: high while an interactor moves the camera, StillUpdateRate
   * 0.0001, so 1e4 s and full detail, for still frames). Level 1 is the grid itself,
   * level 2 and 4 keep every 2nd or 4th grid line of each block (and its last line):
   * point data at the kept points (floating-point arrays the least-squares fit of the
   * fine points by the coarse lattice's trilinear field, clamped to the array's range),
   * cell data averaged over the fine cells weighted by their volume. The estimate of a level is its last frame's time, or the last full
   * frame's scaled by the cells (1/8 per level). The coarse grids are built once per input
   * modification. Default on.
   */
  vtkSetMacro(AutoAdjustLevelOfDetail, vtkTypeBool);
  vtkGetMacro(AutoAdjustLevelOfDetail, vtkTypeBool);
  vtkBooleanMacro(AutoAdjustLevelOfDetail, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Cropping to a box, as vtkVolumeMapper's sub-volume cropping: when on, each ray is
   * integrated only where it lies in CroppingRegionPlanes {xmin, xmax, ymin, ymax, zmin,
   * zmax} (world coordinates; a side may be -inf or +inf, open), in every optical model
   * and thickness mode: a fragment's segment is clamped to the box's entry and exit on
   * its ray. Boxes that tile a scene, drawn one per MPI rank and blended in their
   * visibility order (ParaView's ordered compositing), give the whole scene's image: a
   * face two boxes share is crossed at the same depth in both. Default off.
   */
  vtkSetMacro(Cropping, vtkTypeBool);
  vtkGetMacro(Cropping, vtkTypeBool);
  vtkBooleanMacro(Cropping, vtkTypeBool);
  vtkSetVector6Macro(CroppingRegionPlanes, double);
  vtkGetVector6Macro(CroppingRegionPlanes, double);
  ///@}

  ///@{
  /**
   * The level drawn when AutoAdjustLevelOfDetail is off: 1 (the grid), 2 or 4 (every 2nd or
   * 4th grid line); any other value is an error and leaves it. Default 1.
   */
  void SetLevelOfDetail(int level);
  vtkGetMacro(LevelOfDetail, int);
  ///@}

  /**
   * The last frame's fp32 result, of the viewport's size, rows in VTK order (row 0 at the
   * bottom), one component per band: "Radiance" (the volume alone over black) and, for
   * the transfer-function model, "Transmittance"; for emission + absorption also
   * "OpticalDepth"; for absorption only "OpticalDepth". Empty before the first frame.
   */
  vtkImageData* GetFloatImage();

  /**
   * What the last frame did, one single-tuple array each: the case counts of the paper's
   * results table (degenerate, nonconvex, standard, a, b, c, d, count2, ...), the culled
   * cells, triangles, fragments, the sort (sort_mode as a string array, layers,
   * cycles_broken, edges, abuffer_edges), the seconds of each phase (gather, upload,
   * sort, classify, draw, read, composite, total), reused_geometry (1 when the frame
   * redrew the last frame's order and fans: same camera, image and geometry settings, only
   * the transfer function or the property changed; 0 when it sorted and classified),
   * resolved_segments (1 when such a frame was composited, without drawing, from the
   * segments the redraw before it kept: GL 4.3, within 512 MiB; kept_segments their
   * count),
   * level_of_detail (1, 2 or 4, see AutoAdjustLevelOfDetail) and allocated_render_time
   * (the volume's, in seconds).
   */
  vtkFieldData* GetLastRenderStatistics();

  ///@{
  /**
   * The cases of the classification, in the order of the paper's results table: their
   * number and the names of their arrays in GetLastRenderStatistics().
   */
  static int GetNumberOfCases();
  static const char* GetCaseName(int k);
  ///@}

  /**
   * Whether this render window's context has what the mapper needs (GL 3.3 core, dual-
   * source blending, float targets, texture buffers). Makes the context current, and
   * renders the window first when it never was, to create its context. The
   * reason when it does not is GetUnsupportedReason().
   */
  virtual bool IsRenderSupported(vtkRenderWindow* window);
  vtkGetStringMacro(UnsupportedReason);

  double* GetBounds() VTK_SIZEHINT(6) override;
  void GetBounds(double bounds[6]) override { this->Superclass::GetBounds(bounds); }

protected:
  vtkProjectedHexahedraMapper();
  ~vtkProjectedHexahedraMapper() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  vtkSetStringMacro(UnsupportedReason);

  int OpticalModel = TRANSFER_FUNCTION;
  int ThicknessMode = FANS;
  double Tolerance = 1e-4;
  int KeepSegments = KEEP_SEGMENTS_ON_EDIT;
  vtkTypeBool Cropping = 0;
  double CroppingRegionPlanes[6] = { 0, 1, 0, 1, 0, 1 };
  int CellMode = HEXAHEDRA;
  int SortMode = SORT_AUTO;
  char* ExtinctionArrayName = nullptr;
  char* EmissionArrayName = nullptr;
  int VectorMode = MAGNITUDE;
  int VectorComponent = 0;
  int TransferFunctionIntegration = PREINTEGRATED;
  int TransferFunctionSamples = 8;
  int TransferFunctionTableSize = 4096;
  int NumberOfThreads = 0;
  vtkTypeBool AutoAdjustLevelOfDetail = 1;
  int LevelOfDetail = 1;
  char* UnsupportedReason = nullptr;

  vtkImageData* FloatImage;
  vtkFieldData* LastRenderStatistics;

private:
  vtkProjectedHexahedraMapper(const vtkProjectedHexahedraMapper&) = delete;
  void operator=(const vtkProjectedHexahedraMapper&) = delete;
};

#endif
