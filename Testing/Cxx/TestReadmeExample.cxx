// The README's C++ example, verbatim between the markers (checked by readme.examples).
#include "vtkNew.h"
#include "vtkProjectedHexahedraMapper.h"
#include "vtkImageData.h"
#include "vtkPointData.h"
#include "vtkDataArray.h"
#include <cstdio>
#include <cstdlib>
#include <string>
// README-BEGIN
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkMultiBlockPLOT3DReader.h>
#include <vtkPiecewiseFunction.h>
#include <vtkProjectedHexahedraMapper.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

// Renders the combustor's Density through a transfer function; returns its float image.
vtkImageData* RenderCombustor(vtkRenderWindow* window, const std::string& dir)
{
  vtkNew<vtkMultiBlockPLOT3DReader> reader;
  reader->SetXYZFileName((dir + "/combxyz.bin").c_str());
  reader->SetQFileName((dir + "/combq.bin").c_str());
  reader->SetAutoDetectFormat(1);

  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.2, 0.23, 0.30, 0.75);
  color->AddRGBPoint(0.71, 0.71, 0.02, 0.15);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.2, 0.0);
  opacity->AddPoint(0.71, 0.8);
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(0.5);

  vtkNew<vtkProjectedHexahedraMapper> mapper; // vtkOpenGLProjectedHexahedraMapper
  mapper->SetInputConnection(reader->GetOutputPort());
  mapper->SetScalarModeToUsePointFieldData();
  mapper->SelectScalarArray("Density");
  mapper->SetThicknessModeToFragmentExact(); // or the paper's fans (the default), or
  // SetThicknessModeToAuto() and SetTolerance(1e-4): exact only where the fans' error bound
  // exceeds 1e-4 of the grid's diagonal

  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);
  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(volume);
  window->AddRenderer(renderer);
  renderer->ResetCamera();
  renderer->GetActiveCamera()->Azimuth(40);
  window->Render();
  mapper->GetFloatImage()->Register(nullptr); // fp32 radiance, outlives the mapper
  return mapper->GetFloatImage();
}
// README-END

int TestReadmeExample(int, char*[])
{
  vtkNew<vtkRenderWindow> window;
  window->SetSize(160, 120);
  const char* data = std::getenv("PHX_DATA_DIR");
  vtkImageData* image = RenderCombustor(window, std::string(data ? data : ".") + "/combustor");
  int dims[3];
  image->GetDimensions(dims);
  double range[2] = { 0, 0 };
  if (image->GetPointData()->GetArray("Radiance"))
  {
    image->GetPointData()->GetArray("Radiance")->GetRange(range, 0);
  }
  image->Delete();
  std::printf("float image %dx%d, red in [%g, %g]\n", dims[0], dims[1], range[0], range[1]);
  return dims[0] == 160 && dims[1] == 120 && range[1] > 0.05 ? EXIT_SUCCESS : EXIT_FAILURE;
}
