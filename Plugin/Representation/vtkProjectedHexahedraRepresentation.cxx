#include "vtkProjectedHexahedraRepresentation.h"

#include "vtkAlgorithmOutput.h"
#include "vtkBoundingBox.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkCompositeDataIterator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataSetAttributes.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMath.h"
#include "vtkMultiBlockDataSet.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkOutlineSource.h"
#include "vtkPVLODVolume.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPVRenderView.h"
#include "vtkPointData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProjectedHexahedraMapper.h"
#include "vtkPVVersion.h"
#include "vtkRenderer.h"
#include "vtkSMProxyManager.h"
#include "vtkStringArray.h"
#include "vtkStructuredData.h"
#include "vtkStructuredGrid.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolumeProperty.h"

#include "phx.h"
#include "phxRegions.h"


#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <vector>

vtkStandardNewMacro(vtkProjectedHexahedraRepresentation);

std::string vtkProjectedHexahedraRepresentation::GetVersionMismatch()
{
  std::ostringstream running;
  running << vtkSMProxyManager::GetVersionMajor() << "." << vtkSMProxyManager::GetVersionMinor()
          << "." << vtkSMProxyManager::GetVersionPatch();
  const char* stand_in = std::getenv("PHX_PARAVIEW_VERSION");
  const std::string now = stand_in && *stand_in ? stand_in : running.str();
  if (now == PARAVIEW_VERSION_FULL)
  {
    return std::string();
  }
  return "the ProjectedHexahedra plugin was built against ParaView " PARAVIEW_VERSION_FULL
         " but is loaded into ParaView " +
    now +
    ". Plugins must be built against the ParaView that loads them: rebuild it with that "
    "ParaView's SDK (cmake -DParaView_DIR=<its lib/cmake/paraview-X.Y>), or use the "
    "ParaView " PARAVIEW_VERSION_FULL " it was built for.";
}

namespace
{
// Checked when the plugin's library is loaded. Another minor version has other library
// names (libvtkRemotingViews-pv5.11.so), so there the loader fails first, with its own
// message; this catches the rest, another patch release.
const struct VersionCheck
{
  VersionCheck()
  {
    const std::string m = vtkProjectedHexahedraRepresentation::GetVersionMismatch();
    if (!m.empty())
    {
      vtkGenericWarningMacro(<< "Projected Hexahedra: " << m);
    }
  }
} versionCheck;
}

namespace
{
// A 3D block: at least one cell in each direction.
bool IsVolume(vtkStructuredGrid* g)
{
  int d[3];
  g->GetDimensions(d);
  return d[0] > 1 && d[1] > 1 && d[2] > 1;
}

// Why a leaf's points and arrays disagree with its dimensions ("" when they agree), by
// the core's one counting rule. Every array is checked, the ghost array among them: the
// crop below and the mapper read them by the grid's extent.
std::string CountsError(vtkStructuredGrid* g, size_t block)
{
  int d[3];
  g->GetDimensions(d);
  const int64_t dims[3] = { d[0], d[1], d[2] };
  std::vector<phx_array_extent> arrays;
  for (int onCells = 0; onCells < 2; ++onCells)
  {
    vtkFieldData* fd = onCells ? static_cast<vtkFieldData*>(g->GetCellData()) : g->GetPointData();
    for (int a = 0; a < fd->GetNumberOfArrays(); ++a)
    {
      vtkAbstractArray* array = fd->GetAbstractArray(a);
      if (array)
      {
        arrays.push_back({ array->GetName(), onCells,
          static_cast<size_t>(array->GetNumberOfTuples()), array->GetNumberOfComponents() });
      }
    }
  }
  char err[256];
  if (phx_check_block_counts(err, sizeof err, block, dims,
        static_cast<size_t>(g->GetNumberOfPoints()), arrays.data(), arrays.size()) != PHX_OK)
  {
    return err;
  }
  return std::string();
}

// A shallow copy of the grid without its duplicate (ghost) cells. A structured piece's
// ghost cells are layers at the ends of its extent, so the non-ghost cells span a
// sub-extent; the copy is cropped to it (hidden, blanked cells are kept). A grid with
// no ghost cells is copied as is.
vtkSmartPointer<vtkStructuredGrid> WithoutGhostCells(vtkStructuredGrid* in)
{
  auto out = vtkSmartPointer<vtkStructuredGrid>::New();
  out->ShallowCopy(in);
  vtkUnsignedCharArray* ghosts = vtkUnsignedCharArray::SafeDownCast(
    in->GetCellData()->GetArray(vtkDataSetAttributes::GhostArrayName()));
  if (!ghosts || !IsVolume(in))
  {
    return out;
  }
  int ext[6], lo[3] = { VTK_INT_MAX, VTK_INT_MAX, VTK_INT_MAX }, hi[3] = { -1, -1, -1 };
  in->GetExtent(ext);
  const vtkIdType n = ghosts->GetNumberOfTuples();
  for (vtkIdType c = 0; c < n; ++c)
  {
    if (ghosts->GetValue(c) & vtkDataSetAttributes::DUPLICATECELL)
    {
      continue;
    }
    int ijk[3];
    vtkStructuredData::ComputeCellStructuredCoordsForExtent(c, ext, ijk);
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::min(lo[a], ijk[a]);
      hi[a] = std::max(hi[a], ijk[a]);
    }
  }
  if (hi[0] < 0)
  {
    out->Initialize(); // every cell is a ghost: nothing of this piece is ours
    return out;
  }
  // The cells' structured coordinates are in the extent's own numbering.
  int crop[6];
  for (int a = 0; a < 3; ++a)
  {
    crop[2 * a] = lo[a];
    crop[2 * a + 1] = hi[a] + 1;
  }
  if (!std::equal(crop, crop + 6, ext))
  {
    out->Crop(crop);
  }
  return out;
}

// Calls f(grid) for every structured leaf of the (possibly composite, possibly null) data
// object.
template <typename F>
void ForEachGrid(vtkDataObject* d, F f)
{
  if (auto g = vtkStructuredGrid::SafeDownCast(d))
  {
    f(g);
  }
  else if (auto cd = vtkCompositeDataSet::SafeDownCast(d))
  {
    vtkSmartPointer<vtkCompositeDataIterator> it;
    it.TakeReference(cd->NewIterator());
    for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem())
    {
      if (auto leaf = vtkStructuredGrid::SafeDownCast(it->GetCurrentDataObject()))
      {
        f(leaf);
      }
    }
  }
}

// A signature of the volume property's transfer function: its colour and opacity nodes,
// colour space and opacity unit distance, hashed (FNV-1a over their bits) into a double's
// 52-bit mantissa. Ranks compare it: equal functions give equal signatures.
double TransferSignature(vtkVolumeProperty* p)
{
  std::vector<double> v;
  if (vtkColorTransferFunction* c = p ? p->GetRGBTransferFunction(0) : nullptr)
  {
    v.push_back(c->GetColorSpace());
    for (int i = 0; i < c->GetSize(); ++i)
    {
      double node[6];
      c->GetNodeValue(i, node);
      v.insert(v.end(), node, node + 6);
    }
  }
  if (vtkPiecewiseFunction* o = p ? p->GetScalarOpacity(0) : nullptr)
  {
    for (int i = 0; i < o->GetSize(); ++i)
    {
      double node[4];
      o->GetNodeValue(i, node);
      v.insert(v.end(), node, node + 4);
    }
  }
  v.push_back(p ? p->GetScalarOpacityUnitDistance(0) : 0);
  uint64_t h = 14695981039346656037ull;
  for (double x : v)
  {
    unsigned char bytes[sizeof x];
    std::memcpy(bytes, &x, sizeof x);
    for (unsigned char b : bytes)
    {
      h = (h ^ b) * 1099511628211ull;
    }
  }
  return static_cast<double>(h >> 12);
}

// A statistic's value as text: enough digits that every double reads back as itself, and
// a count as an integer.
std::string StatisticText(double value)
{
  std::ostringstream v;
  v.precision(std::numeric_limits<double>::max_digits10);
  v << value;
  return v.str();
}

const char* ModelName(int model)
{
  switch (model)
  {
    case vtkProjectedHexahedraMapper::ABSORPTION_ONLY:
      return "Absorption only";
    case vtkProjectedHexahedraMapper::EMISSION_ABSORPTION:
      return "Emission + absorption";
    default:
      return "Transfer function";
  }
}
} // namespace

vtkProjectedHexahedraRepresentation::vtkProjectedHexahedraRepresentation()
  : Mapper(vtkSmartPointer<vtkProjectedHexahedraMapper>::Take(vtkProjectedHexahedraMapper::New()))
  , OutlineMapper(vtkSmartPointer<vtkPolyDataMapper>::New())
  , Statistics(vtkSmartPointer<vtkStringArray>::New())
  , CaseCounts(vtkSmartPointer<vtkDoubleArray>::New())
  , PhaseSeconds(vtkSmartPointer<vtkDoubleArray>::New())
  , OpticalModel(vtkProjectedHexahedraMapper::TRANSFER_FUNCTION)
  , OrderCheckTime(0)
  , Warnings(vtkSmartPointer<vtkStringArray>::New())
  , CaseNames(vtkSmartPointer<vtkStringArray>::New())
{
  for (int k = 0; k < vtkProjectedHexahedraMapper::GetNumberOfCases(); ++k)
  {
    this->CaseNames->InsertNextValue(vtkProjectedHexahedraMapper::GetCaseName(k));
  }
  this->Mapper->SetOpticalModel(this->OpticalModel);
  // Where this rank has no data (the client of a remote session), the outline stands in.
  this->Actor->SetLODMapper(this->OutlineMapper);
}

vtkProjectedHexahedraRepresentation::~vtkProjectedHexahedraRepresentation() = default;

int vtkProjectedHexahedraRepresentation::FillInputPortInformation(int, vtkInformation* info)
{
  // Any dataset or composite: the Representation list offers this representation for
  // structured grids only, but a pipeline can change what it produces under a display
  // (a composite that gains an unstructured block); what cannot be drawn is reported,
  // not refused by the pipeline.
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkDataSet");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkCompositeDataSet");
  info->Set(vtkAlgorithm::INPUT_IS_OPTIONAL(), 1);
  return 1;
}

int vtkProjectedHexahedraRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  this->SkippedBlocks = 0;
  this->BadBlocks = 0;
  this->BadCounts.clear();
  this->Cache = nullptr;
  size_t structured = 0; // the structured leaves, numbered as the mapper numbers blocks
  // A structured leaf whose counts disagree with its dimensions is left out, counted,
  // and its reason kept for the warning; the first reason is the one shown.
  auto consistent = [&](vtkStructuredGrid* g) {
    const std::string why = CountsError(g, structured++);
    if (!why.empty())
    {
      this->BadBlocks += 1;
      this->BadCounts = this->BadCounts.empty() ? why : this->BadCounts;
    }
    return why.empty();
  };
  if (inputVector[0]->GetNumberOfInformationObjects() == 1)
  {
    vtkDataObject* input = vtkDataObject::GetData(inputVector[0], 0);
    if (auto grid = vtkStructuredGrid::SafeDownCast(input))
    {
      this->Cache = consistent(grid) ? WithoutGhostCells(grid) : nullptr;
    }
    else if (auto cd = vtkCompositeDataSet::SafeDownCast(input))
    {
      // The same tree, its structured leaves copied without ghosts, the others dropped.
      vtkSmartPointer<vtkCompositeDataSet> cache;
      cache.TakeReference(cd->NewInstance());
      cache->CopyStructure(cd);
      vtkSmartPointer<vtkCompositeDataIterator> it;
      it.TakeReference(cd->NewIterator());
      for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem())
      {
        vtkDataObject* leaf = it->GetCurrentDataObject();
        if (auto g = vtkStructuredGrid::SafeDownCast(leaf))
        {
          if (consistent(g))
          {
            cache->SetDataSet(it, WithoutGhostCells(g));
          }
        }
        else
        {
          this->SkippedBlocks += leaf ? 1 : 0;
        }
      }
      this->Cache = cache;
    }
    else if (input)
    {
      this->SkippedBlocks = 1;
    }
    this->GatherOnFirstRank();
    this->DistributeRegions();
    this->Actor->SetEnableLOD(0);
  }
  else
  {
    // No input here: a process without the data (the client or a render server).
    this->Mapper->RemoveAllInputs();
    this->Actor->SetEnableLOD(1);
  }
  this->Tally();
  if (vtkMath::AreBoundsInitialized(this->DataBounds))
  {
    this->OutlineSource->SetBounds(this->DataBounds);
  }
  this->OutlineSource->Update();
  return this->Superclass::RequestData(request, inputVector, outputVector);
}

void vtkProjectedHexahedraRepresentation::Tally()
{
  vtkBoundingBox box;
  this->DataSize = 0;
  this->StructuredBlocks = 0;
  ForEachGrid(this->Cache, [&](vtkStructuredGrid* g) {
    if (IsVolume(g))
    {
      ++this->StructuredBlocks;
      box.AddBounds(g->GetBounds());
    }
    this->DataSize += g->GetActualMemorySize();
  });
  if (box.IsValid())
  {
    box.GetBounds(this->DataBounds);
  }
  else
  {
    vtkMath::UninitializeBounds(this->DataBounds);
  }
}

void vtkProjectedHexahedraRepresentation::GatherOnFirstRank()
{
  vtkMultiProcessController* c = vtkMultiProcessController::GetGlobalController();
  if (this->ParallelRendering != ONE_RANK || !c || c->GetNumberOfProcesses() < 2)
  {
    return;
  }
  // Every rank sends its piece (an empty multiblock when it has none); the first rank
  // keeps them all as the blocks of one multiblock, which the mapper sorts as one scene.
  vtkSmartPointer<vtkDataObject> mine = this->Cache;
  if (!mine)
  {
    mine = vtkSmartPointer<vtkMultiBlockDataSet>::New();
  }
  std::vector<vtkSmartPointer<vtkDataObject>> all;
  c->Gather(mine, all, 0);
  auto gathered = vtkSmartPointer<vtkMultiBlockDataSet>::New();
  if (c->GetLocalProcessId() == 0)
  {
    gathered->SetNumberOfBlocks(static_cast<unsigned int>(all.size()));
    for (size_t i = 0; i < all.size(); ++i)
    {
      gathered->SetBlock(static_cast<unsigned int>(i), all[i]);
    }
  }
  this->Cache = gathered;
}

void vtkProjectedHexahedraRepresentation::DistributeRegions()
{
  vtkMultiProcessController* c = vtkMultiProcessController::GetGlobalController();
  this->HasRegion = false;
  if (this->ParallelRendering == DISTRIBUTED && c && c->GetNumberOfProcesses() > 1 &&
    this->OpticalModel != vtkProjectedHexahedraMapper::ABSORPTION_ONLY)
  {
    phxregions::Result r;
    if (phxregions::Redistribute(this->Cache, c, r))
    {
      this->HasRegion = true;
      this->Cache = r.Cells;
      std::copy(r.Region, r.Region + 6, this->Region);
      this->RegionCells[0] = r.Share;
      this->RegionCells[1] = r.Held;
      this->RegionCells[2] = r.Blocks;
      this->RegionSeconds = r.Seconds;
      this->Mapper->SetCroppingRegionPlanes(r.Crop);
    }
  }
  this->Mapper->SetCropping(this->HasRegion ? 1 : 0);
}

int vtkProjectedHexahedraRepresentation::ProcessViewRequest(
  vtkInformationRequestKey* request_type, vtkInformation* inInfo, vtkInformation* outInfo)
{
  if (!this->Superclass::ProcessViewRequest(request_type, inInfo, outInfo))
  {
    return 0;
  }
  if (request_type == vtkPVView::REQUEST_UPDATE())
  {
    vtkPVView::SetPiece(inInfo, this, this->Cache, this->DataSize, 0);
    vtkPVView::SetPiece(inInfo, this, this->OutlineSource->GetOutputDataObject(0), 0, 1);
    // Translucent: the ranks' images are blended in the order of the boxes they report,
    // which the view takes from each rank as it is (the data are not moved by the view).
    // With regions the box is the region; ParaView 5.11 reads it from the geometry
    // bounds, not from the ordered-compositing bounds (vtkPVRenderViewDataDeliveryManager::
    // RedistributeDataForOrderedCompositing), so both are set to it.
    const double* box = this->HasRegion ? this->Region : this->DataBounds;
    outInfo->Set(vtkPVRenderView::NEED_ORDERED_COMPOSITING(), 1);
    vtkPVRenderView::SetGeometryBounds(inInfo, this, box);
    vtkPVRenderView::SetRequiresDistributedRendering(inInfo, this, true);
    vtkPVRenderView::SetOrderedCompositingConfiguration(
      inInfo, this, vtkPVRenderView::USE_BOUNDS_FOR_REDISTRIBUTION, box);
    this->CheckRanks();
  }
  else if (request_type == vtkPVView::REQUEST_UPDATE_LOD())
  {
    vtkPVRenderView::SetRequiresDistributedRenderingLOD(inInfo, this, true);
  }
  else if (request_type == vtkPVView::REQUEST_RENDER())
  {
    this->Mapper->SetInputConnection(vtkPVRenderView::GetPieceProducer(inInfo, this, 0));
    this->OutlineMapper->SetInputConnection(vtkPVRenderView::GetPieceProducer(inInfo, this, 1));
    this->UpdateMapperParameters();
    // The view's LOD settings: an interactive render of data above its LOD threshold
    // (USE_LOD) draws the level that fits the volume's allocated time (the view's
    // interactive DesiredUpdateRate is 5); every other render draws the grid itself.
    this->Mapper->SetAutoAdjustLevelOfDetail(inInfo->Has(vtkPVRenderView::USE_LOD()) ? 1 : 0);
    this->Mapper->SetLevelOfDetail(1);
  }
  return 1;
}

bool vtkProjectedHexahedraRepresentation::AddToView(vtkView* view)
{
  vtkPVRenderView* rview = vtkPVRenderView::SafeDownCast(view);
  if (!rview)
  {
    return false;
  }
  rview->GetRenderer()->AddActor(this->Actor);
  return this->Superclass::AddToView(view);
}

bool vtkProjectedHexahedraRepresentation::RemoveFromView(vtkView* view)
{
  vtkPVRenderView* rview = vtkPVRenderView::SafeDownCast(view);
  if (!rview)
  {
    return false;
  }
  rview->GetRenderer()->RemoveActor(this->Actor);
  return this->Superclass::RemoveFromView(view);
}

std::string vtkProjectedHexahedraRepresentation::CheckDrawable(
  const char* name, int association)
{
  vtkDataObject* data = this->Cache;
  if (this->StructuredBlocks == 0 && this->BadBlocks > 0)
  {
    return this->BadCounts;
  }
  if (this->StructuredBlocks == 0 && this->SkippedBlocks > 0)
  {
    return "the input has no structured grid blocks: Projected Hexahedra draws "
           "vtkStructuredGrid and composite datasets of them. Use another representation "
           "(Volume, for unstructured grids).";
  }
  if (this->StructuredBlocks == 0)
  {
    return std::string(); // an empty piece on this rank: nothing to draw, nothing wrong
  }
  // Whether an array of that name is on every 3D block, in the given attributes.
  auto onBlocks = [data](const std::string& name, int association) {
    bool all = true;
    ForEachGrid(data, [&](vtkStructuredGrid* g) {
      if (IsVolume(g))
      {
        vtkDataSetAttributes* a = association == vtkDataObject::FIELD_ASSOCIATION_CELLS
          ? static_cast<vtkDataSetAttributes*>(g->GetCellData())
          : static_cast<vtkDataSetAttributes*>(g->GetPointData());
        all = all && a->GetAbstractArray(name.c_str()) != nullptr;
      }
    });
    return all;
  };
  if (this->OpticalModel == vtkProjectedHexahedraMapper::TRANSFER_FUNCTION)
  {
    if (!name || !*name)
    {
      return "no array to colour by: choose a point or cell array in Coloring (the transfer "
             "function model maps its scalars), or set Optical Model to an absorption model.";
    }
    if (!onBlocks(name, association))
    {
      return std::string("the colouring array '") + name + "' is not on every structured block.";
    }
    return std::string();
  }
  if (this->ExtinctionArray.empty())
  {
    return std::string("the ") + ModelName(this->OpticalModel) +
      " model needs an extinction array: choose a cell array in Extinction Array.";
  }
  if (!onBlocks(this->ExtinctionArray, vtkDataObject::FIELD_ASSOCIATION_CELLS))
  {
    return "the extinction array '" + this->ExtinctionArray +
      "' is not a cell array of every structured block.";
  }
  if (this->OpticalModel == vtkProjectedHexahedraMapper::EMISSION_ABSORPTION)
  {
    if (this->EmissionArray.empty())
    {
      return "the Emission + absorption model needs an emission array: choose a cell array "
             "in Emission Array.";
    }
    if (!onBlocks(this->EmissionArray, vtkDataObject::FIELD_ASSOCIATION_CELLS))
    {
      return "the emission array '" + this->EmissionArray +
        "' is not a cell array of every structured block.";
    }
  }
  return std::string();
}

void vtkProjectedHexahedraRepresentation::UpdateMapperParameters()
{
  vtkInformation* info = this->GetInputArrayInformation(0);
  const char* name = info && info->Has(vtkDataObject::FIELD_NAME())
    ? info->Get(vtkDataObject::FIELD_NAME())
    : nullptr;
  const int association = info && info->Has(vtkDataObject::FIELD_ASSOCIATION())
    ? info->Get(vtkDataObject::FIELD_ASSOCIATION())
    : vtkDataObject::FIELD_ASSOCIATION_POINTS;
  this->Mapper->SelectScalarArray(name);
  this->Mapper->SetScalarMode(association == vtkDataObject::FIELD_ASSOCIATION_CELLS
      ? VTK_SCALAR_MODE_USE_CELL_FIELD_DATA
      : VTK_SCALAR_MODE_USE_POINT_FIELD_DATA);
  // A vector array is reduced as the colour map says (Magnitude or one component).
  if (vtkColorTransferFunction* ctf = this->Property->GetRGBTransferFunction(0))
  {
    const bool component = ctf->GetVectorMode() == vtkScalarsToColors::COMPONENT;
    this->Mapper->SetVectorMode(component ? vtkProjectedHexahedraMapper::COMPONENT
                                          : vtkProjectedHexahedraMapper::MAGNITUDE);
    this->Mapper->SetVectorComponent(component ? ctf->GetVectorComponent() : 0);
  }
  this->Mapper->SetExtinctionArrayName(
    this->ExtinctionArray.empty() ? nullptr : this->ExtinctionArray.c_str());
  this->Mapper->SetEmissionArrayName(
    this->EmissionArray.empty() ? nullptr : this->EmissionArray.c_str());
  this->Actor->SetMapper(this->Mapper);

  this->Unusable = this->CheckDrawable(name, association);
  // What is warned about: why nothing is drawn, or the blocks left out of a drawing.
  std::string warning;
  if (!this->Unusable.empty())
  {
    warning = "nothing is drawn: " + this->Unusable;
  }
  else if (this->SkippedBlocks > 0)
  {
    warning = std::to_string(this->SkippedBlocks) + " of " +
      std::to_string(this->SkippedBlocks + this->StructuredBlocks) +
      " blocks are not structured grids and are not drawn.";
  }
  if (this->Unusable.empty() && this->BadBlocks > 0)
  {
    warning += std::string(warning.empty() ? "" : " ") + std::to_string(this->BadBlocks) +
      " structured block(s) are not drawn, their counts disagree with their dimensions: " +
      this->BadCounts;
  }
  if (this->Unusable.empty())
  {
    const std::string limit = this->CompositingLimit();
    warning += std::string(warning.empty() || limit.empty() ? "" : " ") + limit;
  }
  if (!warning.empty() && warning != this->LastWarning)
  {
    vtkWarningMacro(<< "Projected Hexahedra: " << warning);
  }
  this->LastWarning = warning;
  this->Actor->SetVisibility(this->GetVisibility() && this->Unusable.empty());
  if (this->StructuredBlocks == 0 || !this->Unusable.empty())
  {
    // Nothing to draw on this rank: VTK does not call the mapper of an invisible volume,
    // nor of one of empty bounds, which would keep showing the statistics and float
    // image of an earlier frame.
    this->Mapper->GetLastRenderStatistics()->Initialize();
    this->Mapper->GetFloatImage()->Initialize();
  }
}

std::string vtkProjectedHexahedraRepresentation::CompositingLimit()
{
  vtkMultiProcessController* c = vtkMultiProcessController::GetGlobalController();
  if (!c || c->GetNumberOfProcesses() < 2 || this->ParallelRendering == ONE_RANK ||
    this->OpticalModel != vtkProjectedHexahedraMapper::EMISSION_ABSORPTION || !this->Cache)
  {
    return std::string();
  }
  // Per data and arrays: the cells are read once, not every frame.
  std::ostringstream key;
  key << this->Cache->GetMTime() << '/' << this->ExtinctionArray << '/' << this->EmissionArray;
  if (key.str() == this->LimitKey)
  {
    return this->Limit;
  }
  this->LimitKey = key.str();
  // IceT blends the ranks' 8-bit images with one opacity a pixel, 1 - (mean transmittance),
  // and without saturating (ICET_BLEND_UBYTE: a sum above 255 wraps around). A segment's
  // radiance is E / kappa (1 - T) per band, so the blend is exact where every band has
  // the same kappa and E <= kappa: then no image is brighter than it is opaque.
  long long bright = 0, banded = 0, cells = 0;
  ForEachGrid(this->Cache, [&](vtkStructuredGrid* g) {
    vtkDataArray* k = g->GetCellData()->GetArray(this->ExtinctionArray.c_str());
    vtkDataArray* e = g->GetCellData()->GetArray(this->EmissionArray.c_str());
    if (!IsVolume(g) || !k || !e)
    {
      return;
    }
    const int nk = k->GetNumberOfComponents(), ne = e->GetNumberOfComponents();
    for (vtkIdType i = 0; i < k->GetNumberOfTuples() && i < e->GetNumberOfTuples(); ++i)
    {
      bool b = false, d = false;
      for (int band = 0; band < ne; ++band)
      {
        const double kb = k->GetComponent(i, nk == 1 ? 0 : std::min(band, nk - 1));
        b = b || e->GetComponent(i, band) > kb;
        d = d || kb != k->GetComponent(i, 0);
      }
      bright += b;
      banded += d;
      ++cells;
    }
  });
  std::ostringstream m;
  if (bright || banded)
  {
    m << "on this rank " << (bright ? bright : banded) << " of " << cells << " cells have "
      << (bright ? "an emission above their extinction" : "extinctions that differ between bands")
      << ": ParaView blends the ranks' 8-bit images (IceT) with one opacity a pixel and without "
         "saturating, so where the image is brighter than it is opaque the blend wraps around, "
         "and bands of different transmittance share one opacity. The "
      << "image may be wrong where ranks' parts overlap on screen; for an exact image set "
         "Parallel Rendering to \"On one rank (exact order)\".";
  }
  this->Limit = m.str();
  return this->Limit;
}

void vtkProjectedHexahedraRepresentation::CheckRanks()
{
  vtkMultiProcessController* c = vtkMultiProcessController::GetGlobalController();
  const int n = c ? c->GetNumberOfProcesses() : 1;
  if (n < 2)
  {
    return;
  }
  // Every rank takes part, whatever the model, so that the collective call matches: its
  // bounds and the signature of its transfer function.
  double mine[7];
  std::copy(this->DataBounds, this->DataBounds + 6, mine);
  mine[6] = TransferSignature(this->Property);
  std::vector<double> all(static_cast<size_t>(7) * n);
  c->AllGather(mine, all.data(), 7);
  const std::string given = this->TransferWarning; // said already, not repeated
  this->TransferWarning.clear();
  if (this->OpticalModel == vtkProjectedHexahedraMapper::TRANSFER_FUNCTION &&
    c->GetLocalProcessId() == 0)
  {
    for (int r = 1; r < n; ++r)
    {
      if (all[7 * r + 6] != all[6])
      {
        std::ostringstream m;
        m << "ranks 0 and " << r
          << " were given different transfer functions (colours, opacities or the opacity "
             "unit distance), so the image "
          << (this->ParallelRendering == ONE_RANK ? "uses rank 0's for the whole grid"
                                                  : "mixes them, each rank's for its part")
          << ". In pvbatch --symmetric each rank's ColorBy and RescaleTransferFunctionToDataRange"
             " take the range of that rank's piece only: give every rank the same range, "
             "such as RescaleTransferFunction(lo, hi) on the colour and opacity functions.";
        this->TransferWarning = m.str();
        if (this->TransferWarning != given)
        {
          vtkWarningMacro(<< "Projected Hexahedra: " << this->TransferWarning);
        }
        break;
      }
    }
  }
  const vtkMTimeType stamp = std::max(this->GetPipelineDataTime(), this->GetMTime());
  if (stamp == this->OrderCheckTime)
  {
    return;
  }
  this->OrderCheckTime = stamp;
  this->OrderWarning.clear();
  if (this->OpticalModel == vtkProjectedHexahedraMapper::ABSORPTION_ONLY || this->HasRegion ||
    c->GetLocalProcessId() != 0)
  {
    return; // order-independent, or regions in an exact order; and one warning for all ranks
  }
  // Overlap with a positive volume (boxes that only touch along a face are ordered
  // exactly by the view).
  for (int i = 0; i < n; ++i)
  {
    const double* a = &all[7 * i];
    for (int j = i + 1; j < n && vtkMath::AreBoundsInitialized(a); ++j)
    {
      const double* b = &all[7 * j];
      bool overlap = vtkMath::AreBoundsInitialized(b);
      for (int k = 0; k < 3 && overlap; ++k)
      {
        const double lo = std::max(a[2 * k], b[2 * k]), hi = std::min(a[2 * k + 1], b[2 * k + 1]);
        const double span = std::max(a[2 * k + 1] - a[2 * k], b[2 * k + 1] - b[2 * k]);
        overlap = hi - lo > 1e-9 * span;
      }
      if (overlap)
      {
        std::ostringstream m;
        m << "the pieces of ranks " << i << " and " << j
          << " have overlapping bounding boxes. ParaView composites the ranks' images in the "
             "order of those boxes, which is not a visibility order where the pieces overlap "
             "on screen: the "
          << ModelName(this->OpticalModel)
          << " image may be wrong there. Absorption only is exact in parallel; for an exact "
             "image set Parallel Rendering to \"Distributed (exact order)\".";
        this->OrderWarning = m.str();
        vtkWarningMacro(<< "Projected Hexahedra: " << this->OrderWarning);
        return;
      }
    }
  }
}

void vtkProjectedHexahedraRepresentation::SetOpticalModel(int model)
{
  if (model != this->OpticalModel)
  {
    // Absorption only draws the pieces as they are, the other models the regions: a
    // change between them redistributes.
    const bool absorb = model == vtkProjectedHexahedraMapper::ABSORPTION_ONLY;
    const bool was = this->OpticalModel == vtkProjectedHexahedraMapper::ABSORPTION_ONLY;
    this->OpticalModel = model;
    this->Mapper->SetOpticalModel(model);
    if (absorb != was)
    {
      this->MarkModified();
    }
    this->Modified();
  }
}

void vtkProjectedHexahedraRepresentation::SetParallelRendering(int mode)
{
  if (mode != this->ParallelRendering)
  {
    this->ParallelRendering = mode;
    this->MarkModified();
  }
}

void vtkProjectedHexahedraRepresentation::SetThicknessMode(int mode)
{
  this->Mapper->SetThicknessMode(mode);
}

void vtkProjectedHexahedraRepresentation::SetTolerance(double tolerance)
{
  this->Mapper->SetTolerance(tolerance);
}

void vtkProjectedHexahedraRepresentation::SetKeepSegments(int keep)
{
  this->Mapper->SetKeepSegments(keep != 0);
}

void vtkProjectedHexahedraRepresentation::SetCellMode(int mode)
{
  this->Mapper->SetCellMode(mode);
}

void vtkProjectedHexahedraRepresentation::SetSortMode(int mode)
{
  this->Mapper->SetSortMode(mode);
}

void vtkProjectedHexahedraRepresentation::SetTransferFunctionIntegration(int mode)
{
  this->Mapper->SetTransferFunctionIntegration(mode);
}

void vtkProjectedHexahedraRepresentation::SetTransferFunctionSamples(int samples)
{
  this->Mapper->SetTransferFunctionSamples(samples);
}

void vtkProjectedHexahedraRepresentation::SetNumberOfThreads(int threads)
{
  this->Mapper->SetNumberOfThreads(threads);
}

void vtkProjectedHexahedraRepresentation::SetArrayName(std::string& field, const char* name)
{
  const std::string s = name ? name : "";
  if (s != field)
  {
    field = s;
    this->Modified();
  }
}

void vtkProjectedHexahedraRepresentation::SelectExtinctionArray(
  int, int, int, int, const char* name)
{
  this->SetArrayName(this->ExtinctionArray, name);
}

void vtkProjectedHexahedraRepresentation::SelectEmissionArray(int, int, int, int, const char* name)
{
  this->SetArrayName(this->EmissionArray, name);
}

vtkProjectedHexahedraMapper* vtkProjectedHexahedraRepresentation::GetMapper()
{
  return this->Mapper;
}

vtkStringArray* vtkProjectedHexahedraRepresentation::GetLastRenderStatistics()
{
  vtkFieldData* fd = this->Mapper->GetLastRenderStatistics();
  this->Statistics->Initialize();
  for (int i = 0; i < fd->GetNumberOfArrays(); ++i)
  {
    vtkAbstractArray* a = fd->GetAbstractArray(i);
    this->Statistics->InsertNextValue(a->GetName());
    auto d = vtkDataArray::SafeDownCast(a);
    this->Statistics->InsertNextValue(
      d ? StatisticText(d->GetTuple1(0)) : a->GetVariantValue(0).ToString());
  }
  if (this->HasRegion && fd->GetNumberOfArrays() > 0)
  {
    // DISTRIBUTED's regions: this rank's share of the cells, the cells it holds (the share
    // and the halo) in how many blocks, and the exchange's time.
    const std::pair<const char*, double> region[] = { { "region_cells", double(this->RegionCells[0]) },
      { "held_cells", double(this->RegionCells[1]) }, { "held_blocks", double(this->RegionCells[2]) },
      { "redistribute_seconds", this->RegionSeconds } };
    for (const auto& kv : region)
    {
      this->Statistics->InsertNextValue(kv.first);
      this->Statistics->InsertNextValue(StatisticText(kv.second));
    }
  }
  return this->Statistics;
}

vtkStringArray* vtkProjectedHexahedraRepresentation::GetCaseNames()
{
  return this->CaseNames;
}

vtkStringArray* vtkProjectedHexahedraRepresentation::GetWarnings()
{
  this->Warnings->Initialize();
  for (const std::string* w : { &this->LastWarning, &this->OrderWarning, &this->TransferWarning })
  {
    if (!w->empty())
    {
      this->Warnings->InsertNextValue(*w);
    }
  }
  return this->Warnings;
}

vtkDoubleArray* vtkProjectedHexahedraRepresentation::GetLastRenderCaseCounts()
{
  // The mapper's case arrays, in the order of its cases; empty before the first render.
  vtkFieldData* fd = this->Mapper->GetLastRenderStatistics();
  this->CaseCounts->Initialize();
  for (int k = 0; k < vtkProjectedHexahedraMapper::GetNumberOfCases(); ++k)
  {
    vtkDataArray* a = fd->GetArray(vtkProjectedHexahedraMapper::GetCaseName(k));
    if (!a)
    {
      this->CaseCounts->Initialize();
      break;
    }
    this->CaseCounts->InsertNextValue(a->GetTuple1(0));
  }
  return this->CaseCounts;
}

vtkDoubleArray* vtkProjectedHexahedraRepresentation::GetLastRenderPhaseSeconds()
{
  // The mapper's "<phase>_seconds" arrays, in its order (gather ... total).
  vtkFieldData* fd = this->Mapper->GetLastRenderStatistics();
  this->PhaseSeconds->Initialize();
  const std::string suffix = "_seconds";
  for (int i = 0; i < fd->GetNumberOfArrays(); ++i)
  {
    vtkDataArray* a = fd->GetArray(i);
    const std::string name = a && a->GetName() ? a->GetName() : "";
    if (name.size() > suffix.size() &&
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
    {
      this->PhaseSeconds->InsertNextValue(a->GetTuple1(0));
    }
  }
  return this->PhaseSeconds;
}

void vtkProjectedHexahedraRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "OpticalModel: " << ModelName(this->OpticalModel) << "\n";
  os << indent << "ExtinctionArray: " << this->ExtinctionArray << "\n";
  os << indent << "EmissionArray: " << this->EmissionArray << "\n";
  os << indent << "StructuredBlocks: " << this->StructuredBlocks << "\n";
  os << indent << "SkippedBlocks: " << this->SkippedBlocks << "\n";
  os << indent << "Unusable: " << (this->Unusable.empty() ? "(no)" : this->Unusable) << "\n";
  os << indent << "Mapper:\n";
  this->Mapper->PrintSelf(os, indent.GetNextIndent());
}
