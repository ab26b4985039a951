// Finite input that fp32 cannot carry as it is: the GPU methods draw it right (a finite
// image that matches the CPU reference) or refuse it with one clear error, in the mapper
// and in the phx tool alike, never a NaN, an Inf or an empty image. The cases:
//  - kappa and emission 1e300: opaque cells whose E / kappa is 1 (kappa is clamped to
//    what stays opaque, the emission with it): drawn;
//  - emission 1e300 with kappa 1: a radiance beyond fp32: refused by the emission model;
//  - coordinates of 1e37, and of 1e-40 (denormal in fp32): refused;
//  - coordinates of 1e32 and 1e-30 (within the limits), kappa and emission scaled to keep
//    an optical depth of order 1: drawn.
// Each grid is built here and written to a .vts for the tool; the reference is the tool's
// CPU ray caster in double.
#include "phxTestUtilities.h"

#include "vtkCellData.h"
#include "vtkDoubleArray.h"
#include "vtkNew.h"
#include "vtkPoints.h"
#include "vtkStructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkXMLStructuredGridWriter.h"

#include <cstring>
#include <fstream>

#include <sys/wait.h>

namespace
{
// A box of n^3 cells of size `scale`, its interior points slightly moved (so that cells
// are not all alike), with constant cell arrays kappa and E.
vtkSmartPointer<vtkStructuredGrid> Box(int n, double scale, double kappa, double e)
{
  auto g = vtkSmartPointer<vtkStructuredGrid>::New();
  g->SetDimensions(n + 1, n + 1, n + 1);
  vtkNew<vtkPoints> p;
  p->SetDataTypeToDouble();
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
      {
        const bool inside = i > 0 && i < n && j > 0 && j < n && k > 0 && k < n;
        const double d = inside ? 0.1 * ((i + 2 * j + 3 * k) % 3 - 1) : 0.0;
        p->InsertNextPoint(scale * (i + d), scale * (j - d), scale * (k + d));
      }
  g->SetPoints(p);
  for (const char* name : { "kappa", "E" })
  {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    a->SetNumberOfTuples(static_cast<vtkIdType>(n) * n * n);
    a->FillValue(name[0] == 'k' ? kappa : e);
    g->GetCellData()->AddArray(a);
  }
  return g;
}

// A view of the box of size 3 scale from a generic direction, set by hand: vtkRenderer's
// ResetCamera does not scale to 1e-30 (it keeps a minimum radius).
void Look(vtkRenderer* ren, double scale)
{
  vtkCamera* cam = ren->GetActiveCamera();
  cam->SetFocalPoint(1.5 * scale, 1.5 * scale, 1.5 * scale);
  cam->SetPosition(7.5 * scale, 5.5 * scale, 10.5 * scale);
  cam->SetViewUp(0, 1, 0);
  cam->SetViewAngle(30);
  cam->OrthogonalizeViewUp();
  cam->SetClippingRange(1 * scale, 30 * scale);
}

// Every value of every array of the float image is finite (and there is an image).
bool AllFinite(vtkProjectedHexahedraMapper* m)
{
  vtkPointData* pd = m->GetFloatImage()->GetPointData();
  if (pd->GetNumberOfArrays() == 0)
  {
    return false;
  }
  for (int a = 0; a < pd->GetNumberOfArrays(); ++a)
  {
    vtkDataArray* arr = pd->GetArray(a);
    for (vtkIdType v = 0; v < arr->GetNumberOfValues(); ++v)
    {
      if (!std::isfinite(arr->GetComponent(v / arr->GetNumberOfComponents(),
            static_cast<int>(v % arr->GetNumberOfComponents()))))
      {
        return false;
      }
    }
  }
  return true;
}

// The whole of a small text file.
std::string Slurp(const std::string& path)
{
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

struct Case
{
  const char* name;
  double scale, kappa, e;
  const char* refused; // the error's text when the GPU must refuse it, else null
  const char* refused2;
};
}

int TestHostileValues(int, char*[])
{
  const std::string tool = phxtest::Env("PHX_TOOL"), tmp = phxtest::Env("PHX_TEMP");
  vtkNew<vtkProjectedHexahedraMapper> mapper;
  phxtest::ErrorObserver errors(mapper);
  mapper->SetOpticalModelToEmissionAbsorption();
  mapper->SetExtinctionArrayName("kappa");
  mapper->SetEmissionArrayName("E");
  vtkNew<vtkVolumeProperty> prop;
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(prop);
  vtkNew<vtkRenderer> ren;
  ren->AddVolume(volume);
  vtkNew<vtkRenderWindow> win;
  win->SetSize(48, 48);
  win->AddRenderer(ren);
  mapper->SetInputData(Box(3, 1, 1, 1));
  ren->ResetCamera();
  if (phxtest::Unsupported(mapper, win))
  {
    return phxtest::SKIP;
  }

  const Case cases[] = {
    { "opaque", 1, 1e300, 1e300, nullptr, nullptr },
    { "bright", 1, 1, 1e300, "emission[band 0] 1e+300", "fp32" },
    { "huge", 1e37, 1e-37, 1e-37, "coordinate", "2^110" },
    { "denormal", 1e-40, 1e40, 1e40, "extent", "2^-100" },
    { "big", 1e32, 1e-32, 1e-32, nullptr, nullptr },
    { "small", 1e-30, 1e30, 1e30, nullptr, nullptr },
  };
  bool ok = true;
  for (const Case& c : cases)
  {
    vtkSmartPointer<vtkStructuredGrid> grid = Box(3, c.scale, c.kappa, c.e);
    const std::string vts = tmp + "/hostile_" + c.name + ".vts";
    vtkNew<vtkXMLStructuredGridWriter> w;
    w->SetFileName(vts.c_str());
    w->SetInputData(grid);
    if (!w->Write())
    {
      std::printf("FAIL: %s: cannot write %s\n", c.name, vts.c_str());
      return EXIT_FAILURE;
    }
    mapper->SetInputData(grid);
    Look(ren, c.scale);
    errors.Errors = 0;
    errors.Last.clear();
    win->Render();
    const std::string cam = phxtest::CameraArgs(ren);
    const std::string opts = " --model emission --extinction-array kappa --emission-array E";

    // The tool's GPU method (fans), its exit status and its stderr.
    const std::string out = tmp + "/hostile_" + c.name + ".pfm";
    const std::string errFile = tmp + "/hostile_" + c.name + ".err";
    std::remove(out.c_str());
    const std::string cmd = "'" + tool + "' render '" + vts + "' --method hex --quiet" + opts +
      cam + " -o '" + out + "' 2> '" + errFile + "'";
    const int sys = std::system(cmd.c_str());
    const int rc = WIFEXITED(sys) ? WEXITSTATUS(sys) : 128;
    const std::string msg = Slurp(errFile);

    if (c.refused)
    {
      int dims[3];
      mapper->GetFloatImage()->GetDimensions(dims);
      const size_t nl = errors.Last.find('\n');
      const bool mapperOk = errors.Errors == 1 && errors.Last.find(c.refused) != std::string::npos &&
        errors.Last.find(c.refused2) != std::string::npos && dims[0] == 0;
      std::printf("%s: %s: the mapper refuses it (%d error(s), image %dx%d): %s", mapperOk ? "ok" : "FAIL",
        c.name, errors.Errors, dims[0], dims[1],
        nl == std::string::npos ? "\n" : errors.Last.c_str() + nl + 1);
      const bool oneLine = !msg.empty() && msg.find('\n') == msg.size() - 1;
      const bool toolOk = rc >= 1 && rc <= 125 && oneLine && msg.find(c.refused) != std::string::npos &&
        msg.find(c.refused2) != std::string::npos;
      std::printf("%s: %s: the tool refuses it (exit %d): %s", toolOk ? "ok" : "FAIL", c.name, rc,
        msg.c_str());
      ok = ok && mapperOk && toolOk;
      continue;
    }

    // Drawn: no error, finite, and as the reference.
    phx_image ref;
    std::memset(&ref, 0, sizeof ref);
    if (!phxtest::Reference(ref, vts, opts + cam, std::string("hostile_") + c.name))
    {
      return EXIT_FAILURE;
    }
    const bool finite = errors.Errors == 0 && AllFinite(mapper);
    std::printf("%s: %s: the mapper draws it, %d error(s), every value finite: %s\n",
      finite ? "ok" : "FAIL", c.name, errors.Errors, finite ? "yes" : "no");
    ok = ok && finite && phxtest::Compare(mapper, "Radiance", ref, 0.01, 0.1, c.name);
    phx_image gpu;
    std::memset(&gpu, 0, sizeof gpu);
    char err[512] = "";
    const bool read = rc == 0 && phx_image_read(&gpu, out.c_str(), err, sizeof err) == PHX_OK;
    phx_image_diff d;
    std::memset(&d, 0, sizeof d);
    if (read)
    {
      phx_image_compare(&d, &gpu, &ref, 0);
    }
    // NaN fails every comparison; an empty image has mean 0 against the reference's.
    const bool toolOk = read && d.rmse <= 0.01 && d.max_abs <= 0.1 && d.mean_a > 0.5 * d.mean_b;
    std::printf("%s: %s: the tool's GPU method (exit %d%s%s) vs reference: rmse %.3g, max %.3g, "
                "mean %.4g vs %.4g\n",
      toolOk ? "ok" : "FAIL", c.name, rc, msg.empty() ? "" : ", ", msg.c_str(), d.rmse,
      d.max_abs, d.mean_a, d.mean_b);
    ok = ok && toolOk;
    phx_image_free(&gpu);
    phx_image_free(&ref);
  }
  return ok ? EXIT_SUCCESS : EXIT_FAILURE;
}
