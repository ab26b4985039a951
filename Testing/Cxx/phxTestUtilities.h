// phxTestUtilities.h - what the VTK C++ tests share: the skip rule, an error observer,
// the reference render through the phx tool (an independent process reading the same
// data), and the comparison of GetFloatImage() with it.
#ifndef phxTestUtilities_h
#define phxTestUtilities_h

#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkPointData.h"
#include "vtkProjectedHexahedraMapper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"

#include "phx_image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace phxtest
{
// The skip code of VTK's tests.
const int SKIP = 125;

// Counts the errors (and warnings) an object reports, and keeps the last message.
class ErrorObserver
{
public:
  explicit ErrorObserver(vtkObject* o)
  {
    this->Command->SetClientData(this);
    this->Command->SetCallback(&ErrorObserver::Callback);
    o->AddObserver(vtkCommand::ErrorEvent, this->Command);
    o->AddObserver(vtkCommand::WarningEvent, this->Command);
  }
  int Errors = 0, Warnings = 0;
  std::string Last;

private:
  static void Callback(vtkObject*, unsigned long event, void* self, void* data)
  {
    ErrorObserver* me = static_cast<ErrorObserver*>(self);
    (event == vtkCommand::ErrorEvent ? me->Errors : me->Warnings)++;
    me->Last = data ? static_cast<const char*>(data) : "";
  }
  vtkNew<vtkCallbackCommand> Command;
};

// The phx tool and the data folder, from the environment the CTest registration sets.
inline std::string Env(const char* name)
{
  const char* v = std::getenv(name);
  return v ? v : "";
}

// True (with the reason printed) when the window's context cannot run the mapper: the
// test then returns SKIP.
inline bool Unsupported(vtkProjectedHexahedraMapper* mapper, vtkRenderWindow* window)
{
  if (mapper->IsRenderSupported(window))
  {
    return false;
  }
  std::printf("SKIP: %s\n", mapper->GetUnsupportedReason());
  return true;
}

// Writes a built-in grid (gen:...) to PHX_TEMP/name with `phx export`; the path, or ""
// (with FAIL printed) when the tool failed.
inline std::string ExportGrid(const std::string& spec, const std::string& name)
{
  const std::string vts = Env("PHX_TEMP") + "/" + name;
  if (std::system(("'" + Env("PHX_TOOL") + "' export '" + spec + "' -o '" + vts + "'").c_str()))
  {
    std::printf("FAIL: phx export '%s'\n", spec.c_str());
    return "";
  }
  return vts;
}

// After ResetCamera: turned by azimuth and elevation degrees, view-up orthogonalised.
inline void TurnCamera(vtkRenderer* ren, double azimuth, double elevation)
{
  ren->ResetCamera();
  ren->GetActiveCamera()->Azimuth(azimuth);
  ren->GetActiveCamera()->Elevation(elevation);
  ren->GetActiveCamera()->OrthogonalizeViewUp();
  ren->ResetCameraClippingRange();
}

// The view of gen:shell that `make demo` renders.
inline void ShellCamera(vtkRenderer* ren)
{
  vtkCamera* cam = ren->GetActiveCamera();
  cam->SetPosition(2.2, -2.6, 2.4);
  cam->SetFocalPoint(0, 0.3, 0.5);
  cam->SetViewUp(0, 0, 1);
  ren->ResetCameraClippingRange();
}

// The phx render options of the renderer's active camera and its window's size.
inline std::string CameraArgs(vtkRenderer* ren)
{
  vtkCamera* c = ren->GetActiveCamera();
  const int* size = ren->GetSize();
  std::ostringstream s;
  s.precision(17);
  const double* p = c->GetPosition();
  const double* f = c->GetFocalPoint();
  const double* u = c->GetViewUp();
  s << " --position " << p[0] << ',' << p[1] << ',' << p[2] << " --focal-point " << f[0] << ','
    << f[1] << ',' << f[2] << " --view-up " << u[0] << ',' << u[1] << ',' << u[2];
  if (c->GetParallelProjection())
  {
    s << " --parallel-scale " << c->GetParallelScale();
  }
  else
  {
    s << " --view-angle " << c->GetViewAngle();
  }
  s << " --size " << size[0] << 'x' << size[1];
  return s.str();
}

// Runs `phx render INPUT ARGS -o TMP.pfm --method reference` and reads the image.
inline bool Reference(phx_image& out, const std::string& input, const std::string& args,
  const std::string& name)
{
  const std::string tool = Env("PHX_TOOL"), tmp = Env("PHX_TEMP");
  const std::string file = (tmp.empty() ? std::string(".") : tmp) + "/" + name + ".ref.pfm";
  const std::string cmd = "'" + tool + "' render '" + input + "' --method reference --quiet" +
    args + " -o '" + file + "'";
  std::printf("reference: %s\n", cmd.c_str());
  if (tool.empty() || std::system(cmd.c_str()) != 0)
  {
    std::printf("FAIL: the reference render failed\n");
    return false;
  }
  char err[512];
  if (phx_image_read(&out, file.c_str(), err, sizeof err) != PHX_OK)
  {
    std::printf("FAIL: %s\n", err);
    return false;
  }
  return true;
}

// GetFloatImage()'s array against the reference: RMSE and max error over every pixel and
// band, printed; false when the sizes differ or a threshold is exceeded.
inline bool Compare(vtkProjectedHexahedraMapper* mapper, const char* array, const phx_image& ref,
  double maxRmse, double maxAbs, const char* what)
{
  vtkImageData* img = mapper->GetFloatImage();
  vtkDataArray* a = img->GetPointData()->GetArray(array);
  int dims[3];
  img->GetDimensions(dims);
  if (!a || dims[0] != ref.width || dims[1] != ref.height ||
    a->GetNumberOfComponents() != ref.bands)
  {
    std::printf("FAIL: %s: float image %dx%d with %d bands of %s, reference %dx%dx%d\n", what,
      dims[0], dims[1], a ? a->GetNumberOfComponents() : 0, array, ref.width, ref.height,
      ref.bands);
    return false;
  }
  phx_image ours;
  phx_image_alloc(&ours, ref.width, ref.height, ref.bands);
  for (int j = 0; j < ref.height; ++j) // VTK's row 0 is the bottom, the tool's the top
  {
    for (int i = 0; i < ref.width; ++i)
    {
      for (int k = 0; k < ref.bands; ++k)
      {
        ours.data[(static_cast<size_t>(ref.height - 1 - j) * ref.width + i) * ref.bands + k] =
          static_cast<float>(a->GetComponent(static_cast<vtkIdType>(j) * ref.width + i, k));
      }
    }
  }
  phx_image_diff d;
  phx_image_compare(&d, &ours, &ref, 0);
  phx_image_free(&ours);
  const bool ok = d.rmse <= maxRmse && d.max_abs <= maxAbs;
  std::printf("%s: %s vs reference: rmse %.3g (limit %.3g), max %.3g (limit %.3g) at pixel "
              "(%d, %d), mean %.4g vs %.4g\n",
    ok ? "ok" : "FAIL", what, d.rmse, maxRmse, d.max_abs, maxAbs, d.max_i, d.max_j, d.mean_a,
    d.mean_b);
  return ok;
}

// Two float images' array (same size and components: else +inf) compared over every pixel
// and component: the RMSE, and the largest difference in max_abs.
inline double ImageRmse(vtkImageData* a, vtkImageData* b, const char* array, double& max_abs)
{
  vtkDataArray* x = a->GetPointData()->GetArray(array);
  vtkDataArray* y = b->GetPointData()->GetArray(array);
  max_abs = INFINITY;
  if (!x || !y || x->GetNumberOfTuples() != y->GetNumberOfTuples() ||
    x->GetNumberOfComponents() != y->GetNumberOfComponents() || x->GetNumberOfTuples() == 0)
  {
    return INFINITY;
  }
  double sum = 0;
  max_abs = 0;
  const int c = x->GetNumberOfComponents();
  for (vtkIdType t = 0; t < x->GetNumberOfTuples(); ++t)
  {
    for (int k = 0; k < c; ++k)
    {
      const double d = x->GetComponent(t, k) - y->GetComponent(t, k);
      sum += d * d;
      max_abs = std::max(max_abs, std::fabs(d));
    }
  }
  return std::sqrt(sum / (static_cast<double>(x->GetNumberOfTuples()) * c));
}

// The statistics' case counts add up to the cells classified.
inline double Stat(vtkProjectedHexahedraMapper* m, const char* name)
{
  vtkDataArray* a = vtkDataArray::SafeDownCast(m->GetLastRenderStatistics()->GetAbstractArray(name));
  return a ? a->GetTuple1(0) : NAN;
}
// A string statistic of the last frame (sort_mode).
inline std::string StatString(vtkProjectedHexahedraMapper* m, const char* name)
{
  vtkAbstractArray* a = m->GetLastRenderStatistics()->GetAbstractArray(name);
  return a ? a->GetVariantValue(0).ToString() : std::string();
}

// The cells the last frame classified: the sum of its case counts.
inline double CaseSum(vtkProjectedHexahedraMapper* m)
{
  double sum = 0;
  for (int k = 0; k < PHX_CASE_COUNT_; ++k)
  {
    sum += Stat(m, phx_case_name(static_cast<phx_case>(k)));
  }
  return sum;
}
} // namespace phxtest

#endif
