// Interactive level of detail: a render window with a high DesiredUpdateRate (what an
// interactor sets while the camera moves) draws a coarser lattice of the smooth gen:shell
// within 0.05 RMSE of the full frame, and a still one (StillUpdateRate) draws the grid
// itself. The coarse cell data are averaged by volume: on a grid of alternating thin and
// thick slabs, the integral of the absorption image's optical depth over the image (in a
// parallel view, the integral of kappa over the volume) stays the grid's own at every
// level; averaging by count would double it.
#include "phxTestUtilities.h"

#include "vtkColorTransferFunction.h"
#include "vtkCellData.h"
#include "vtkDoubleArray.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPoints.h"
#include "vtkStructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include "phx_xml_reader.h"

namespace
{
bool Level(vtkProjectedHexahedraMapper* m, bool coarser, const char* what)
{
  const double level = phxtest::Stat(m, "level_of_detail");
  const bool ok = coarser ? level == 2 || level == 4 : level == 1;
  std::printf("%s: %s: level_of_detail %g (want %s), allocated %g s, total %g s\n",
    ok ? "ok" : "FAIL", what, level, coarser ? "2 or 4" : "1",
    phxtest::Stat(m, "allocated_render_time"), phxtest::Stat(m, "total_seconds"));
  return ok;
}

// Slabs across x, 1 and 3 wide in turn (kappa 4 and 0), in a unit square of y, z: the
// integral of kappa over the volume is 4 per thin slab.
vtkSmartPointer<vtkStructuredGrid> Slabs(int nslabs, double& integral)
{
  auto g = vtkSmartPointer<vtkStructuredGrid>::New();
  const int n = 5; // points in y and z
  g->SetDimensions(nslabs + 1, n, n);
  vtkNew<vtkPoints> pts;
  vtkNew<vtkDoubleArray> kappa;
  kappa->SetName("kappa");
  for (int k = 0; k < n; ++k)
  {
    for (int j = 0; j < n; ++j)
    {
      double x = 0;
      for (int i = 0; i <= nslabs; ++i)
      {
        pts->InsertNextPoint(x / (2.0 * nslabs), j / (n - 1.0), k / (n - 1.0));
        x += i % 2 ? 3 : 1;
      }
    }
  }
  integral = 0;
  for (int c = 0; c < nslabs * (n - 1) * (n - 1); ++c)
  {
    const int i = c % nslabs;
    kappa->InsertNextValue(i % 2 ? 0.0 : 4.0);
  }
  // Each thin slab: width 1 / (2 nslabs), kappa 4, unit cross-section.
  integral = ((nslabs + 1) / 2) * 4.0 / (2.0 * nslabs);
  g->SetPoints(pts);
  g->GetCellData()->AddArray(kappa);
  return g;
}
} // namespace

int TestLevelOfDetail(int, char*[])
{
  // A smooth grid: the shell's 48 x 16 x 8 cells and a linear density (reproduced
  // exactly by trilinear cells, so the levels differ only by their lattice).
  const std::string vts = phxtest::ExportGrid("gen:shell?ni=48&nj=16&nk=8&linear=1", "shell_lod.vts");
  if (vts.empty())
  {
    return EXIT_FAILURE;
  }
  vtkSmartPointer<vtkXMLStructuredGridReader> reader = phx_xml_structured_grid_reader();
  reader->SetFileName(vts.c_str());
  reader->Update();
  double range[2];
  vtkStructuredGrid::SafeDownCast(reader->GetOutput())->GetPointData()->GetArray("density")->GetRange(range);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(range[0], 0.2, 0.3, 0.9);
  color->AddRGBPoint(range[1], 0.9, 0.6, 0.1);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(range[0], 0.2);
  opacity->AddPoint(range[1], 0.9);
  vtkNew<vtkVolumeProperty> prop;
  prop->SetColor(color);
  prop->SetScalarOpacity(opacity);
  prop->SetScalarOpacityUnitDistance(0.3);
  vtkNew<vtkProjectedHexahedraMapper> mapper;
  mapper->SetInputConnection(reader->GetOutputPort());
  mapper->SetScalarModeToUsePointFieldData();
  mapper->SelectScalarArray("density");
  phxtest::ErrorObserver errors(mapper);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(prop);
  vtkNew<vtkRenderer> ren;
  ren->AddVolume(volume);
  vtkNew<vtkRenderWindow> win;
  win->SetSize(240, 180);
  win->AddRenderer(ren);
  phxtest::ShellCamera(ren);
  if (phxtest::Unsupported(mapper, win))
  {
    return phxtest::SKIP;
  }
  bool ok = mapper->GetAutoAdjustLevelOfDetail() != 0;
  // Still: the window's default DesiredUpdateRate is VTK's still rate.
  win->SetDesiredUpdateRate(0.0001);
  win->Render();
  ok = Level(mapper, false, "still frame") && ok;
  vtkNew<vtkImageData> full;
  full->DeepCopy(mapper->GetFloatImage());
  // Interactive: 1000 frames a second cannot fit a full frame.
  win->SetDesiredUpdateRate(1000);
  for (int k = 0; k < 3; ++k)
  {
    win->Render(); // the estimate settles on the level's own time
  }
  ok = Level(mapper, true, "interactive frame") && ok;
  double maxAbs = 0;
  const double rmse = phxtest::ImageRmse(mapper->GetFloatImage(), full, "Radiance", maxAbs);
  std::printf("%s: interactive vs still radiance: rmse %.4f (limit 0.05), max %.3f\n",
    rmse <= 0.05 ? "ok" : "FAIL", rmse, maxAbs);
  ok = ok && rmse <= 0.05;
  // Each forced level also within 0.05 (the error table of the docs, at this size).
  mapper->AutoAdjustLevelOfDetailOff();
  for (int level : { 2, 4 })
  {
    mapper->SetLevelOfDetail(level);
    win->Render();
    const double r = phxtest::ImageRmse(mapper->GetFloatImage(), full, "Radiance", maxAbs);
    const bool lok = phxtest::Stat(mapper, "level_of_detail") == level && r <= 0.05;
    std::printf("%s: level %d vs full: rmse %.4f (limit 0.05)\n", lok ? "ok" : "FAIL", level, r);
    ok = ok && lok;
  }
  mapper->SetLevelOfDetail(3); // refused: an error, and the level stays
  ok = ok && errors.Errors == 1 && mapper->GetLevelOfDetail() == 4;
  errors.Errors = 0;
  mapper->SetLevelOfDetail(1);
  mapper->AutoAdjustLevelOfDetailOn();
  win->SetDesiredUpdateRate(0.0001);
  win->Render();
  ok = Level(mapper, false, "still frame after interaction") && ok;
  const double again = phxtest::ImageRmse(mapper->GetFloatImage(), full, "Radiance", maxAbs);
  std::printf("%s: still frame after interaction vs the first: max %.3g\n",
    maxAbs == 0 ? "ok" : "FAIL", maxAbs);
  ok = ok && again == 0;

  // Averaging by volume: the integral of the optical depth over the image.
  double integral = 0;
  vtkSmartPointer<vtkStructuredGrid> slabs = Slabs(16, integral);
  vtkNew<vtkProjectedHexahedraMapper> xray;
  xray->SetInputData(slabs);
  xray->SetOpticalModelToAbsorptionOnly();
  xray->SetExtinctionArrayName("kappa");
  xray->AutoAdjustLevelOfDetailOff();
  phxtest::ErrorObserver xerrors(xray);
  vtkNew<vtkVolume> xvol;
  xvol->SetMapper(xray);
  vtkNew<vtkRenderer> xren;
  xren->AddVolume(xvol);
  vtkNew<vtkRenderWindow> xwin;
  const int size = 256;
  xwin->SetSize(size, size);
  xwin->AddRenderer(xren);
  vtkCamera* cam = xren->GetActiveCamera();
  cam->ParallelProjectionOn();
  cam->SetFocalPoint(0.5, 0.5, 0.5);
  cam->SetPosition(0.5, 0.5, 5); // along z, parallel to the slabs' planes
  cam->SetViewUp(0, 1, 0);
  cam->SetParallelScale(0.6);
  xren->ResetCameraClippingRange();
  for (int level : { 1, 2, 4 })
  {
    xray->SetLevelOfDetail(level);
    xwin->Render();
    vtkDataArray* tau = xray->GetFloatImage()->GetPointData()->GetArray("OpticalDepth");
    double sum = 0;
    for (vtkIdType p = 0; tau && p < tau->GetNumberOfTuples(); ++p)
    {
      sum += tau->GetComponent(p, 0);
    }
    const double pixel = 2 * 0.6 / size; // the side of a pixel in world units
    const double measured = sum * pixel * pixel;
    const double err = std::fabs(measured / integral - 1);
    // The pixels sample each thin slab (6.8 pixels wide) at its edges: measured 1.6% at
    // level 1. Averaging by count would give 2.
    const bool lok = err <= 0.03 && phxtest::Stat(xray, "level_of_detail") == level;
    std::printf("%s: slabs, level %d: integral of optical depth %.5f, of kappa %.5f (error "
                "%.2g, limit 0.03)\n",
      lok ? "ok" : "FAIL", level, measured, integral, err);
    ok = ok && lok;
  }
  if (errors.Errors || xerrors.Errors)
  {
    std::printf("FAIL: the mapper reported: %s%s\n", errors.Last.c_str(), xerrors.Last.c_str());
    ok = false;
  }
  return ok ? EXIT_SUCCESS : EXIT_FAILURE;
}
