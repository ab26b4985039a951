// The VTK state contract: the compositor's raw GL is bracketed by vtkOpenGLState, so
// opaque and translucent actors drawn after the volume (a second renderer layer in the
// same frame, and the next frame) look exactly as without the volume. Checked bitwise
// outside the volume's footprint against the same scene with the volume hidden, over two
// frames, and against a PNG baseline.
#include "phxTestUtilities.h"

#include "vtkActor.h"
#include "vtkConeSource.h"
#include "vtkNew.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRegressionTestImage.h"
#include "vtkSphereSource.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkWindowToImageFilter.h"

#include "phx_xml_reader.h"

namespace
{
vtkSmartPointer<vtkUnsignedCharArray> Grab(vtkRenderWindow* win)
{
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(win);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  return vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
}
}

int TestStateAfterVolume(int argc, char* argv[])
{
  const std::string vts = phxtest::ExportGrid("gen:shell?bands=3", "shell_state.vts");
  if (vts.empty())
  {
    return EXIT_FAILURE;
  }
  // Expat's reparse deferral off (phx_xml_reader.h).
  vtkSmartPointer<vtkXMLStructuredGridReader> reader = phx_xml_structured_grid_reader();
  reader->SetFileName(vts.c_str());
  vtkNew<vtkProjectedHexahedraMapper> mapper;
  mapper->SetInputConnection(reader->GetOutputPort());
  mapper->SetOpticalModelToEmissionAbsorption();
  mapper->SetExtinctionArrayName("kappa");
  mapper->SetEmissionArrayName("emission");
  phxtest::ErrorObserver errors(mapper);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);

  // Layer 0: the volume beside an opaque cone and a translucent sphere; layer 1, drawn
  // after it in the same frame: another opaque cone and translucent sphere.
  auto actor = [](vtkPolyDataAlgorithm* src, double r, double g, double b, double opacity) {
    vtkNew<vtkPolyDataMapper> m;
    m->SetInputConnection(src->GetOutputPort());
    vtkSmartPointer<vtkActor> a = vtkSmartPointer<vtkActor>::New();
    a->SetMapper(m);
    a->GetProperty()->SetColor(r, g, b);
    a->GetProperty()->SetOpacity(opacity);
    return a;
  };
  vtkNew<vtkConeSource> cone0, cone1;
  cone0->SetCenter(-2.2, 0.3, 0.5);
  cone0->SetResolution(32);
  cone1->SetCenter(2.2, 0.3, 0.8);
  cone1->SetResolution(32);
  vtkNew<vtkSphereSource> ball0, ball1;
  ball0->SetCenter(-2.0, 0.3, -0.6);
  ball0->SetRadius(0.5);
  ball1->SetCenter(2.0, 0.3, -0.4);
  ball1->SetRadius(0.5);
  vtkNew<vtkRenderer> ren0, ren1;
  ren0->AddVolume(volume);
  ren0->AddActor(actor(cone0, 0.9, 0.3, 0.2, 1.0));
  ren0->AddActor(actor(ball0, 0.2, 0.5, 0.9, 0.5));
  ren1->AddActor(actor(cone1, 0.3, 0.9, 0.2, 1.0));
  ren1->AddActor(actor(ball1, 0.9, 0.9, 0.2, 0.5));
  ren1->SetLayer(1);
  ren1->SetActiveCamera(ren0->GetActiveCamera());
  vtkNew<vtkRenderWindow> win;
  win->SetNumberOfLayers(2);
  win->SetSize(300, 200);
  win->AddRenderer(ren0);
  win->AddRenderer(ren1);
  vtkCamera* cam = ren0->GetActiveCamera();
  cam->SetPosition(0, -7, 1.5);
  cam->SetFocalPoint(0, 0.3, 0.2);
  cam->SetViewUp(0, 0, 1);
  ren0->ResetCameraClippingRange();
  ren1->ResetCameraClippingRange();
  if (phxtest::Unsupported(mapper, win))
  {
    return phxtest::SKIP;
  }
  volume->VisibilityOff();
  win->Render();
  vtkSmartPointer<vtkUnsignedCharArray> without = Grab(win);
  volume->VisibilityOn();
  bool ok = true;
  for (int frame = 0; frame < 2; ++frame)
  {
    win->Render();
    vtkSmartPointer<vtkUnsignedCharArray> with = Grab(win);
    vtkDataArray* rad = mapper->GetFloatImage()->GetPointData()->GetArray("Radiance");
    vtkDataArray* tau = mapper->GetFloatImage()->GetPointData()->GetArray("OpticalDepth");
    if (!rad || !tau || errors.Errors)
    {
      std::printf("FAIL: no float image (%s)\n", errors.Last.c_str());
      return EXIT_FAILURE;
    }
    long outside = 0, differ = 0, inside = 0;
    for (vtkIdType p = 0; p < with->GetNumberOfTuples(); ++p)
    {
      bool covered = false;
      for (int k = 0; k < 3; ++k)
      {
        covered = covered || tau->GetComponent(p, k) > 0 || rad->GetComponent(p, k) > 0;
      }
      if (covered)
      {
        ++inside;
        continue;
      }
      ++outside;
      for (int k = 0; k < 3; ++k)
      {
        if (with->GetComponent(p, k) != without->GetComponent(p, k))
        {
          ++differ;
          break;
        }
      }
    }
    std::printf("frame %d: %ld pixels covered by the volume; of the %ld others, %ld differ "
                "from the scene without it\n",
      frame, inside, outside, differ);
    ok = ok && inside > 1000 && differ == 0;
  }
  const int image = vtkRegressionTestImage(win);
  return ok && image != vtkTesting::FAILED ? EXIT_SUCCESS : EXIT_FAILURE;
}
