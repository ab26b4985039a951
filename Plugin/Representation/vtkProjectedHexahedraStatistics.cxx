#include "vtkProjectedHexahedraStatistics.h"

#include "vtkDoubleArray.h"
#include "vtkObjectFactory.h"
#include "vtkCompositeRepresentation.h"
#include "vtkProjectedHexahedraRepresentation.h"
#include "vtkStringArray.h"

vtkStandardNewMacro(vtkProjectedHexahedraStatistics);

vtkProjectedHexahedraStatistics::vtkProjectedHexahedraStatistics()
  : NoStatistics(vtkSmartPointer<vtkStringArray>::New())
  , NoValues(vtkSmartPointer<vtkDoubleArray>::New())
{
}

vtkProjectedHexahedraStatistics::~vtkProjectedHexahedraStatistics() = default;

void vtkProjectedHexahedraStatistics::SetRepresentation(vtkObject* representation)
{
  if (this->Representation != representation)
  {
    this->Representation = representation;
    this->Modified();
  }
}

vtkProjectedHexahedraRepresentation* vtkProjectedHexahedraStatistics::Active()
{
  vtkObject* r = this->Representation;
  if (auto composite = vtkCompositeRepresentation::SafeDownCast(r))
  {
    r = composite->GetActiveRepresentation();
  }
  return vtkProjectedHexahedraRepresentation::SafeDownCast(r);
}

vtkStringArray* vtkProjectedHexahedraStatistics::GetLastRenderStatistics()
{
  vtkProjectedHexahedraRepresentation* r = this->Active();
  return r ? r->GetLastRenderStatistics() : this->NoStatistics.GetPointer();
}

vtkDoubleArray* vtkProjectedHexahedraStatistics::GetLastRenderCaseCounts()
{
  vtkProjectedHexahedraRepresentation* r = this->Active();
  return r ? r->GetLastRenderCaseCounts() : this->NoValues.GetPointer();
}

vtkDoubleArray* vtkProjectedHexahedraStatistics::GetLastRenderPhaseSeconds()
{
  vtkProjectedHexahedraRepresentation* r = this->Active();
  return r ? r->GetLastRenderPhaseSeconds() : this->NoValues.GetPointer();
}

vtkStringArray* vtkProjectedHexahedraStatistics::GetCaseNames()
{
  vtkProjectedHexahedraRepresentation* r = this->Active();
  return r ? r->GetCaseNames() : this->NoStatistics.GetPointer();
}

vtkStringArray* vtkProjectedHexahedraStatistics::GetWarnings()
{
  vtkProjectedHexahedraRepresentation* r = this->Active();
  return r ? r->GetWarnings() : this->NoStatistics.GetPointer();
}

const char* vtkProjectedHexahedraStatistics::GetUnusableReason()
{
  vtkProjectedHexahedraRepresentation* r = this->Active();
  return r ? r->GetUnusableReason() : "";
}

void vtkProjectedHexahedraStatistics::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Representation: " << this->Representation.GetPointer() << "\n";
}
