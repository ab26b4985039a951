// gen:shell (the paper's twisted shell, 3 bands, written by `phx export`) in absorption-
// only mode (no sort) and in emission + absorption (MPVO order), both against the CPU
// reference; the absorption frame is also the PNG baseline.
#include "phxTestUtilities.h"

#include "vtkNew.h"
#include "vtkRegressionTestImage.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include "phx_xml_reader.h"

int TestShellAbsorption(int argc, char* argv[])
{
  const std::string spec = "gen:shell?twist=30&bands=3";
  const std::string vts = phxtest::ExportGrid(spec, "shell.vts");
  if (vts.empty())
  {
    return EXIT_FAILURE;
  }
  // Expat's reparse deferral off (phx_xml_reader.h).
  vtkSmartPointer<vtkXMLStructuredGridReader> reader = phx_xml_structured_grid_reader();
  reader->SetFileName(vts.c_str());
  vtkNew<vtkProjectedHexahedraMapper> mapper;
  mapper->SetInputConnection(reader->GetOutputPort());
  mapper->SetOpticalModelToAbsorptionOnly();
  mapper->SetExtinctionArrayName("kappa");
  phxtest::ErrorObserver errors(mapper);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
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
  win->Render();
  phx_image ref;
  if (errors.Errors ||
    !phxtest::Reference(ref, spec, " --model xray --quantity optical-depth" + phxtest::CameraArgs(ren),
      "shell_xray"))
  {
    std::printf("FAIL: %s\n", errors.Last.c_str());
    return EXIT_FAILURE;
  }
  // Fans are exact on planar faces only: the twisted faces' error is the paper's.
  // Measured: rmse 0.0050 (fans), 0.0046 (exact), max 0.29 on the twisted rim.
  bool ok = phxtest::Compare(mapper, "OpticalDepth", ref, 0.02, 0.6, "shell absorption, fans");
  mapper->SetThicknessModeToFragmentExact();
  win->Render();
  ok = phxtest::Compare(mapper, "OpticalDepth", ref, 0.015, 0.6, "shell absorption, exact") && ok;
  ok = ok && std::string(phxtest::StatString(mapper, "sort_mode")) == "none";
  phx_image_free(&ref);

  mapper->SetOpticalModelToEmissionAbsorption();
  mapper->SetEmissionArrayName("emission");
  win->Render();
  if (errors.Errors ||
    !phxtest::Reference(ref, spec, " --model emission" + phxtest::CameraArgs(ren), "shell_emission"))
  {
    std::printf("FAIL: %s\n", errors.Last.c_str());
    return EXIT_FAILURE;
  }
  ok = phxtest::Compare(mapper, "Radiance", ref, 0.01, 0.45, "shell emission, exact") && ok;
  phx_image_free(&ref);
  std::printf("sort %s, layers %g\n",
    phxtest::StatString(mapper, "sort_mode").c_str(),
    phxtest::Stat(mapper, "layers"));

  mapper->SetOpticalModelToAbsorptionOnly();
  mapper->SetThicknessModeToFans();
  win->Render();
  const int image = vtkRegressionTestImage(win);
  return ok && image != vtkTesting::FAILED ? EXIT_SUCCESS : EXIT_FAILURE;
}
