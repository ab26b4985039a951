// Bad input gives one VTK error from the mapper and draws nothing, never a crash: the
// wrong input type, a missing scalar array, an empty grid, a property without transfer
// functions, a missing extinction array, a NaN coordinate, and arrays shorter than the
// grid's dimensions say (points, a cell array, point scalars), whose error names both
// counts. cxx.TestBadInput.valgrind runs it under valgrind, which shows that those
// short arrays are never read past their end.
#include "phxTestUtilities.h"

#include "vtkColorTransferFunction.h"
#include "vtkExecutive.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkCellData.h"
#include "vtkPoints.h"
#include "vtkUnsignedCharArray.h"
#include "vtkStructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

namespace
{
vtkSmartPointer<vtkStructuredGrid> Box(int n)
{
  auto g = vtkSmartPointer<vtkStructuredGrid>::New();
  g->SetDimensions(n, n, n);
  vtkNew<vtkPoints> p;
  vtkNew<vtkFloatArray> s;
  s->SetName("s");
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
      {
        p->InsertNextPoint(i, j, k);
        s->InsertNextValue(static_cast<float>(i + j + k));
      }
  g->SetPoints(p);
  g->GetPointData()->SetScalars(s);
  return g;
}

// A float array of n values v.
vtkSmartPointer<vtkFloatArray> Values(const char* name, vtkIdType n, float v)
{
  auto a = vtkSmartPointer<vtkFloatArray>::New();
  a->SetName(name);
  a->SetNumberOfTuples(n);
  a->FillValue(v);
  return a;
}

// The window's pixels that differ from the black background (the front buffer, as shown).
int DrawnPixels(vtkRenderWindow* win)
{
  const int* size = win->GetSize();
  vtkNew<vtkUnsignedCharArray> px;
  win->GetPixelData(0, 0, size[0] - 1, size[1] - 1, 1, px);
  int drawn = 0;
  for (vtkIdType t = 0; t < px->GetNumberOfTuples(); ++t)
  {
    drawn += px->GetValue(3 * t) || px->GetValue(3 * t + 1) || px->GetValue(3 * t + 2);
  }
  return drawn;
}
}

int TestBadInput(int, char*[])
{
  vtkNew<vtkProjectedHexahedraMapper> mapper;
  phxtest::ErrorObserver errors(mapper);
  // VTK 9.2's pipeline also reports a wrong input type itself (its executive's error).
  phxtest::ErrorObserver pipeline(mapper->GetExecutive());
  vtkNew<vtkVolumeProperty> prop;
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, 0, 0, 1);
  color->AddRGBPoint(9, 1, 0, 0);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0, 0);
  opacity->AddPoint(9, 1);
  prop->SetColor(color);
  prop->SetScalarOpacity(opacity);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(prop);
  vtkNew<vtkRenderer> ren;
  ren->AddVolume(volume);
  vtkNew<vtkRenderWindow> win;
  // Small: the test also runs under valgrind (llvmpipe is slow there).
  const int W = 32;
  win->SetSize(W, W);
  win->AddRenderer(ren);
  mapper->SetInputData(Box(4));
  ren->ResetCamera();
  if (phxtest::Unsupported(mapper, win))
  {
    return phxtest::SKIP;
  }
  win->Render();
  int dims[3];
  mapper->GetFloatImage()->GetDimensions(dims);
  const int drawnGood = DrawnPixels(win);
  bool ok = errors.Errors == 0 && dims[0] == W && drawnGood > 0;
  std::printf("%s: a good grid renders (%d errors, %dx%d, %d pixels drawn)\n", ok ? "ok" : "FAIL",
    errors.Errors, dims[0], dims[1], drawnGood);

  // One error holding needle (and needle2), no float image, nothing on screen.
  auto expect = [&](const char* what, const char* needle, const char* needle2 = nullptr) {
    errors.Errors = 0;
    errors.Last.clear();
    win->Render();
    mapper->GetFloatImage()->GetDimensions(dims);
    const int drawn = DrawnPixels(win);
    const bool good = errors.Errors == 1 && errors.Last.find(needle) != std::string::npos &&
      (!needle2 || errors.Last.find(needle2) != std::string::npos) && dims[0] == 0 && drawn == 0;
    // The message without VTK's "ERROR: In file, line" header (which would fail the test).
    const size_t nl = errors.Last.find('\n');
    std::printf("%s: %s: %d error(s), image %dx%d, %d pixels drawn: %s", good ? "ok" : "FAIL",
      what, errors.Errors, dims[0], dims[1], drawn,
      nl == std::string::npos ? "" : errors.Last.c_str() + nl + 1);
    ok = ok && good;
  };
  vtkNew<vtkImageData> image;
  image->SetDimensions(4, 4, 4);
  mapper->SetInputData(image);
  expect("an image as input", "vtkStructuredGrid");
  std::printf("(the pipeline reported %d error(s) of its own)\n", pipeline.Errors);

  mapper->SetInputData(Box(4));
  mapper->SetScalarModeToUsePointFieldData();
  mapper->SelectScalarArray("nope");
  expect("a missing scalar array", "nope");
  mapper->SetScalarModeToDefault();

  vtkNew<vtkStructuredGrid> empty;
  mapper->SetInputData(empty);
  expect("an empty grid", "no 3D structured block");

  mapper->SetInputData(Box(4));
  vtkNew<vtkVolumeProperty> bare;
  vtkNew<vtkColorTransferFunction> none;
  bare->SetColor(none);
  volume->SetProperty(bare);
  expect("a property without transfer functions", "transfer function");
  volume->SetProperty(prop);

  mapper->SetOpticalModelToAbsorptionOnly();
  expect("absorption without an extinction array", "extinction");
  mapper->SetExtinctionArrayName("kappa");
  expect("a missing extinction array", "kappa");
  mapper->SetOpticalModelToTransferFunction();

  vtkSmartPointer<vtkStructuredGrid> nan = Box(3);
  nan->GetPoints()->SetPoint(5, NAN, 0, 0);
  mapper->SetInputData(nan);
  expect("a NaN coordinate", "bad input");

  // Arrays shorter than the dimensions say. 64 points for dimensions 5x5x5 (the points and
  // the point scalars of a 4x4x4 box).
  vtkSmartPointer<vtkStructuredGrid> shortPoints = Box(4);
  shortPoints->SetDimensions(5, 5, 5);
  mapper->SetInputData(shortPoints);
  expect("64 points for 5x5x5", "has 64 points", "5x5x5 points need 125");

  // Point scalars with 5 values for 216 points.
  vtkSmartPointer<vtkStructuredGrid> shortScalars = Box(6);
  shortScalars->GetPointData()->SetScalars(Values("s", 5, 1));
  mapper->SetInputData(shortScalars);
  expect("5 point scalars for 216 points", "'s' has 5 tuples", "6x6x6 points need 216");

  // A cell array with 3 values for 125 cells, as extinction, then as emission.
  vtkSmartPointer<vtkStructuredGrid> shortCells = Box(6);
  shortCells->GetCellData()->AddArray(Values("kappa", 3, 1));
  mapper->SetInputData(shortCells);
  mapper->SetOpticalModelToAbsorptionOnly();
  expect("3 extinctions for 125 cells", "'kappa' has 3 tuples", "5x5x5 cells need 125");
  vtkSmartPointer<vtkStructuredGrid> shortEmission = Box(6);
  shortEmission->GetCellData()->AddArray(Values("kappa", 125, 1));
  shortEmission->GetCellData()->AddArray(Values("E", 3, 1));
  mapper->SetInputData(shortEmission);
  mapper->SetOpticalModelToEmissionAbsorption();
  mapper->SetEmissionArrayName("E");
  expect("3 emissions for 125 cells", "'E' has 3 tuples", "5x5x5 cells need 125");
  mapper->SetOpticalModelToTransferFunction();

  mapper->SetInputData(Box(4));
  errors.Errors = 0;
  win->Render();
  mapper->GetFloatImage()->GetDimensions(dims);
  const bool again = errors.Errors == 0 && dims[0] == W && DrawnPixels(win) > 0;
  std::printf("%s: good input renders again\n", again ? "ok" : "FAIL");
  return ok && again ? EXIT_SUCCESS : EXIT_FAILURE;
}
