// phx_consumer.cxx - the installed VTK module used from an outside project: New() gives
// the OpenGL override through the module's object factory, and an absorption-only frame
// of a box of hexahedra with constant extinction matches the analytic optical depth.
//
// The box spans [-1, 1]^3 in N^3 cells, kappa = 0.7 per unit length, seen along -z in a
// parallel view. Every ray through the box's square runs the chord L = 2, so there the
// optical depth is kappa * L = 1.4 (transmittance exp(-1.4) = 0.2466), and 0 outside.
// Tolerance: 1e-4 relative, for fp32 sums over the N cells of a ray (measured 1.7e-8).
// Exit 0 pass, 1 fail, 125 skip (the context cannot run the mapper).
#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkProjectedHexahedraMapper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkStructuredGrid.h"
#include "vtkVolume.h"

#include <cmath>
#include <cstdio>

namespace
{
const int N = 4;          // cells per side
const double Kappa = 0.7; // extinction, per unit length
const double Chord = 2.0; // the box's depth along the view
const int Size = 64;      // window, pixels
const double Scale = 2.0; // parallel scale: the window spans [-2, 2]^2, the box half of it
}

int main()
{
  vtkNew<vtkProjectedHexahedraMapper> mapper;
  if (!mapper->IsA("vtkOpenGLProjectedHexahedraMapper"))
  {
    std::printf("FAIL: vtkProjectedHexahedraMapper::New() gave %s, not the OpenGL override\n",
      mapper->GetClassName());
    return 1;
  }
  std::printf("ok: New() gives %s\n", mapper->GetClassName());

  vtkNew<vtkStructuredGrid> grid;
  grid->SetDimensions(N + 1, N + 1, N + 1);
  vtkNew<vtkPoints> points;
  for (int k = 0; k <= N; ++k)
  {
    for (int j = 0; j <= N; ++j)
    {
      for (int i = 0; i <= N; ++i)
      {
        points->InsertNextPoint(-1 + 2.0 * i / N, -1 + 2.0 * j / N, -1 + 2.0 * k / N);
      }
    }
  }
  grid->SetPoints(points);
  vtkNew<vtkDoubleArray> kappa;
  kappa->SetName("kappa");
  kappa->SetNumberOfTuples(grid->GetNumberOfCells());
  kappa->FillValue(Kappa);
  grid->GetCellData()->AddArray(kappa);

  mapper->SetInputData(grid);
  mapper->SetOpticalModelToAbsorptionOnly();
  mapper->SetExtinctionArrayName("kappa");
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  vtkNew<vtkRenderer> ren;
  ren->AddVolume(volume);
  vtkNew<vtkRenderWindow> win;
  win->SetSize(Size, Size);
  win->SetOffScreenRendering(1); // no window on screen (still an X connection for GLX)
  win->AddRenderer(ren);
  vtkCamera* cam = ren->GetActiveCamera();
  cam->ParallelProjectionOn();
  cam->SetParallelScale(Scale);
  cam->SetPosition(0, 0, 5);
  cam->SetFocalPoint(0, 0, 0);
  cam->SetViewUp(0, 1, 0);
  ren->ResetCameraClippingRange();
  if (!mapper->IsRenderSupported(win))
  {
    std::printf("skip (125): %s\n", mapper->GetUnsupportedReason());
    return 125;
  }
  win->Render();

  vtkFloatArray* tau =
    vtkFloatArray::SafeDownCast(mapper->GetFloatImage()->GetPointData()->GetArray("OpticalDepth"));
  if (!tau || tau->GetNumberOfTuples() != static_cast<vtkIdType>(Size) * Size)
  {
    std::printf("FAIL: no %dx%d OpticalDepth image after the frame\n", Size, Size);
    return 1;
  }
  // Pixel centres at least 1.5 pixels inside or outside the box's square: those away from
  // its rim, where a pixel is partly covered.
  const double pixel = 2 * Scale / Size;
  const double expect = Kappa * Chord;
  double worst_in = 0, worst_out = 0;
  int inside = 0;
  for (int j = 0; j < Size; ++j)
  {
    for (int i = 0; i < Size; ++i)
    {
      const double x = -Scale + (i + 0.5) * pixel, y = -Scale + (j + 0.5) * pixel;
      const double edge = std::fmax(std::fabs(x), std::fabs(y));
      const double v = tau->GetValue(static_cast<vtkIdType>(j) * Size + i);
      if (edge < 1 - 1.5 * pixel)
      {
        worst_in = std::fmax(worst_in, std::fabs(v - expect) / expect);
        ++inside;
      }
      else if (edge > 1 + 1.5 * pixel)
      {
        worst_out = std::fmax(worst_out, std::fabs(v));
      }
    }
  }
  const double centre = tau->GetValue(static_cast<vtkIdType>(Size / 2) * Size + Size / 2);
  std::printf("centre optical depth %.7f (kappa L = %.7f), transmittance %.6f (exp(-kappa L) = "
              "%.6f); %d pixels inside: worst relative error %.2e; worst outside %.2e\n",
    centre, expect, std::exp(-centre), std::exp(-expect), inside, worst_in, worst_out);
  if (inside < 100 || worst_in > 1e-4 || worst_out > 1e-6)
  {
    std::printf("FAIL: optical depth off the analytic kappa * L (tolerance 1e-4 relative inside, "
                "1e-6 outside)\n");
    return 1;
  }
  std::printf("ok: absorption matches kappa * L\n");
  return 0;
}
