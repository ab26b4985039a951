// The combustor (PLOT3D, 43,008 hexahedra) with a transfer function on Density, through
// the multiblock output of vtkMultiBlockPLOT3DReader: GetFloatImage() against the CPU
// reference ray caster (phx render --method reference, same camera and preset), and a
// PNG baseline for the on-screen look.
#include "phxTestUtilities.h"

#include "vtkColorTransferFunction.h"
#include "vtkMultiBlockPLOT3DReader.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkRegressionTestImage.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <fstream>

int TestCombustorTransferFunction(int argc, char* argv[])
{
  const std::string data = phxtest::Env("PHX_DATA_DIR") + "/combustor/";
  vtkNew<vtkMultiBlockPLOT3DReader> reader;
  reader->SetXYZFileName((data + "combxyz.bin").c_str());
  reader->SetQFileName((data + "combq.bin").c_str());
  reader->SetAutoDetectFormat(1);

  // One transfer function for both renderers: VTK's here, the same nodes as a ParaView
  // preset for the tool.
  const double rgb[][4] = { { 0.198, 0.231, 0.298, 0.753 }, { 0.40, 0.865, 0.865, 0.865 },
    { 0.55, 0.95, 0.75, 0.25 }, { 0.71, 0.706, 0.016, 0.150 } };
  const double alpha[][2] = { { 0.198, 0.0 }, { 0.30, 0.05 }, { 0.50, 0.35 }, { 0.71, 0.9 } };
  const double unit = 0.5;
  vtkNew<vtkColorTransferFunction> color;
  vtkNew<vtkPiecewiseFunction> opacity;
  const std::string preset = phxtest::Env("PHX_TEMP") + "/combustor_tf.json";
  std::ofstream js(preset);
  js.precision(17);
  js << "[{\"Name\": \"test\", \"ColorSpace\": \"RGB\", \"RGBPoints\": [";
  for (int i = 0; i < 4; ++i)
  {
    color->AddRGBPoint(rgb[i][0], rgb[i][1], rgb[i][2], rgb[i][3]);
    js << (i ? ", " : "") << rgb[i][0] << ", " << rgb[i][1] << ", " << rgb[i][2] << ", "
       << rgb[i][3];
  }
  js << "], \"Points\": [";
  for (int i = 0; i < 4; ++i)
  {
    opacity->AddPoint(alpha[i][0], alpha[i][1]);
    js << (i ? ", " : "") << alpha[i][0] << ", " << alpha[i][1] << ", 0.5, 0.0";
  }
  js << "], \"ScalarOpacityUnitDistance\": " << unit << "}]\n";
  js.close();
  vtkNew<vtkVolumeProperty> prop;
  prop->SetColor(color);
  prop->SetScalarOpacity(opacity);
  prop->SetScalarOpacityUnitDistance(unit);

  vtkNew<vtkProjectedHexahedraMapper> mapper;
  mapper->SetInputConnection(reader->GetOutputPort());
  mapper->SetScalarModeToUsePointFieldData();
  mapper->SelectScalarArray("Density");
  phxtest::ErrorObserver errors(mapper);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(prop);

  vtkNew<vtkRenderer> ren;
  ren->AddVolume(volume);
  vtkNew<vtkRenderWindow> win;
  win->SetSize(200, 160);
  win->AddRenderer(ren);
  phxtest::TurnCamera(ren, 40, 25);
  if (phxtest::Unsupported(mapper, win))
  {
    return phxtest::SKIP;
  }
  win->Render();
  if (errors.Errors)
  {
    std::printf("FAIL: the mapper reported: %s\n", errors.Last.c_str());
    return EXIT_FAILURE;
  }
  phx_image ref;
  if (!phxtest::Reference(ref, data + "combxyz.bin",
        " --q '" + data + "combq.bin' --model tf --scalars Density --tf '" + preset +
          "' --tf-tolerance 1e-4" + phxtest::CameraArgs(ren),
        "combustor_tf"))
  {
    return EXIT_FAILURE;
  }
  bool ok = phxtest::Compare(mapper, "Radiance", ref, 0.01, 0.25, "combustor, fans");
  mapper->SetThicknessModeToFragmentExact();
  win->Render();
  ok = phxtest::Compare(mapper, "Radiance", ref, 0.01, 0.25, "combustor, exact") && ok;
  phx_image_free(&ref);
  const double cases = phxtest::CaseSum(mapper);
  const double culled = phxtest::Stat(mapper, "culled_empty") +
    phxtest::Stat(mapper, "culled_frustum") + phxtest::Stat(mapper, "subpixel_culled") +
    phxtest::Stat(mapper, "centre_cells");
  std::printf("cells %g = classified %g + culled %g\n", phxtest::Stat(mapper, "cells"), cases, culled);
  ok = ok && cases + culled == phxtest::Stat(mapper, "cells") && cases > 0;
  mapper->SetThicknessModeToFans();
  win->Render();
  const int image = vtkRegressionTestImage(win);
  return ok && image != vtkTesting::FAILED ? EXIT_SUCCESS : EXIT_FAILURE;
}
