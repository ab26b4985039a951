/**
 * @class   vtkProjectedHexahedraStatistics
 * @brief   the last render's statistics of a "Projected Hexahedra" display, where it renders
 *
 * The information properties of a representation are read on the client, where a
 * client-server session has no data and does not draw the volume. This object lives on
 * the (render) server only: given the display (the composite representation whose active
 * representation is "Projected Hexahedra", or vtkProjectedHexahedraRepresentation itself),
 * its information properties are those of the server's first rank.
 * From Python: projected_hexahedra_paraview.statistics(display), a dict (the plugin's
 * Python module reads this proxy).
 */
#ifndef vtkProjectedHexahedraStatistics_h
#define vtkProjectedHexahedraStatistics_h

#include "vtkObject.h"
#include "vtkRemotingProjectedHexahedraModule.h" // For export macro
#include "vtkSmartPointer.h"                     // For ivars
#include "vtkWeakPointer.h"                      // For ivars

class vtkDoubleArray;
class vtkProjectedHexahedraRepresentation;
class vtkStringArray;

class VTKREMOTINGPROJECTEDHEXAHEDRA_EXPORT vtkProjectedHexahedraStatistics : public vtkObject
{
public:
  static vtkProjectedHexahedraStatistics* New();
  vtkTypeMacro(vtkProjectedHexahedraStatistics, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * The display: a vtkCompositeRepresentation (ParaView's composite representations) or a vtkProjectedHexahedraRepresentation.
   */
  void SetRepresentation(vtkObject* representation);

  ///@{
  /**
   * As vtkProjectedHexahedraRepresentation's; empty without a "Projected Hexahedra"
   * representation or before its first render.
   */
  vtkStringArray* GetLastRenderStatistics();
  vtkDoubleArray* GetLastRenderCaseCounts();
  vtkDoubleArray* GetLastRenderPhaseSeconds();
  vtkStringArray* GetCaseNames();
  const char* GetUnusableReason();
  vtkStringArray* GetWarnings();
  ///@}

protected:
  vtkProjectedHexahedraStatistics();
  ~vtkProjectedHexahedraStatistics() override;

private:
  vtkProjectedHexahedraRepresentation* Active();
  vtkWeakPointer<vtkObject> Representation;
  vtkSmartPointer<vtkStringArray> NoStatistics;
  vtkSmartPointer<vtkDoubleArray> NoValues;

  vtkProjectedHexahedraStatistics(const vtkProjectedHexahedraStatistics&) = delete;
  void operator=(const vtkProjectedHexahedraStatistics&) = delete;
};

#endif
