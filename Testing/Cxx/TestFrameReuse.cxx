// Reuse across frames: a transfer-function edit with the camera still redraws the last
// frame's order and fans (reused_geometry 1), or composites the segments the redraw
// before it kept (resolved_segments 1), and gives the image a new mapper renders afresh
// with the new function; an edit that makes culled cells visible, and a camera
// move, sort and classify again (reused_geometry 0).
#include "phxTestUtilities.h"

#include "vtkColorTransferFunction.h"
#include "vtkMultiBlockPLOT3DReader.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

namespace
{
// A fresh render of prop by a new mapper (mapper's thickness and cell modes) and volume in
// the same renderer and camera, the first volume hidden meanwhile: the independent image
// of the same frame.
bool SameAsFresh(vtkRenderWindow* win, vtkRenderer* ren, vtkVolume* first,
  vtkProjectedHexahedraMapper* mapper, vtkAlgorithmOutput* input, vtkVolumeProperty* prop,
  const char* what)
{
  vtkNew<vtkImageData> kept;
  kept->DeepCopy(mapper->GetFloatImage());
  vtkNew<vtkProjectedHexahedraMapper> fresh;
  fresh->SetInputConnection(input);
  fresh->SetScalarModeToUsePointFieldData();
  fresh->SelectScalarArray("Density");
  fresh->SetThicknessMode(mapper->GetThicknessMode());
  fresh->SetCellMode(mapper->GetCellMode());
  vtkNew<vtkVolume> volume;
  volume->SetMapper(fresh);
  volume->SetProperty(prop);
  first->VisibilityOff();
  ren->AddVolume(volume);
  win->Render();
  ren->RemoveVolume(volume);
  first->VisibilityOn();
  double maxAbs = 0;
  const double rmse = phxtest::ImageRmse(kept, fresh->GetFloatImage(), "Radiance", maxAbs);
  const bool ok = maxAbs <= 1e-6 && phxtest::Stat(fresh, "reused_geometry") == 0;
  std::printf("%s: %s: reused frame vs a fresh mapper: rmse %.3g, max %.3g (limit 1e-6)\n",
    ok ? "ok" : "FAIL", what, rmse, maxAbs);
  return ok;
}

bool Reused(vtkProjectedHexahedraMapper* m, double want, const char* what)
{
  const double r = phxtest::Stat(m, "reused_geometry");
  const bool ok = r == want && (want == 0 || phxtest::Stat(m, "classify_seconds") == 0);
  std::printf("%s: %s: reused_geometry %g (want %g), classify %g s, sort %g s\n", ok ? "ok" : "FAIL",
    what, r, want, phxtest::Stat(m, "classify_seconds"), phxtest::Stat(m, "sort_seconds"));
  return ok;
}
} // namespace

int TestFrameReuse(int, char*[])
{
  const std::string data = phxtest::Env("PHX_DATA_DIR") + "/combustor/";
  vtkNew<vtkMultiBlockPLOT3DReader> reader;
  reader->SetXYZFileName((data + "combxyz.bin").c_str());
  reader->SetQFileName((data + "combq.bin").c_str());
  reader->SetAutoDetectFormat(1);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.198, 0.231, 0.298, 0.753);
  color->AddRGBPoint(0.45, 0.865, 0.865, 0.865);
  color->AddRGBPoint(0.71, 0.706, 0.016, 0.150);
  // Zero opacity below 0.3: the cells of lower density are culled.
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.198, 0.0);
  opacity->AddPoint(0.30, 0.0);
  opacity->AddPoint(0.50, 0.35);
  opacity->AddPoint(0.71, 0.9);
  vtkNew<vtkVolumeProperty> prop;
  prop->SetColor(color);
  prop->SetScalarOpacity(opacity);
  prop->SetScalarOpacityUnitDistance(0.5);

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
  win->SetSize(160, 128);
  win->AddRenderer(ren);
  phxtest::TurnCamera(ren, 40, 25);
  if (phxtest::Unsupported(mapper, win))
  {
    return phxtest::SKIP;
  }
  // (Unsupported may have rendered a frame already: the camera turns first.)
  ren->GetActiveCamera()->Azimuth(1);
  win->Render();
  bool ok = Reused(mapper, 0, "a new camera");
  win->Render();
  ok = Reused(mapper, 1, "the same frame again") && ok;

  // Colours, opacity values (their zeros kept) and the unit distance: nothing culled
  // becomes visible, so the fans and order are redrawn with the new table.
  color->AddRGBPoint(0.45, 0.2, 0.9, 0.3);
  opacity->AddPoint(0.50, 0.6);
  prop->SetScalarOpacityUnitDistance(0.3);
  // The redraw before kept its segments (GL 4.3): the edit composites them without
  // drawing, and must still be the fresh mapper's image.
  const double kept = phxtest::Stat(mapper, "kept_segments");
  win->Render();
  ok = Reused(mapper, 1, "colour, opacity and unit distance edited") && ok;
  const double resolved = phxtest::Stat(mapper, "resolved_segments");
  std::printf("%s: the redraw kept %g segments; the edit resolved them: %g\n",
    kept > 0 && resolved != 1 ? "FAIL" : "ok", kept, resolved);
  ok = !(kept > 0 && resolved != 1) && ok;
  ok = SameAsFresh(win, ren, volume, mapper, reader->GetOutputPort(), prop, "edited TF") && ok;

  // Opacity above zero where cells were culled: new fans.
  opacity->AddPoint(0.198, 0.02);
  opacity->AddPoint(0.30, 0.05);
  win->Render();
  ok = Reused(mapper, 0, "culled cells made visible") && ok;
  ok = SameAsFresh(win, ren, volume, mapper, reader->GetOutputPort(), prop, "revealing TF") && ok;
  win->Render();
  ok = Reused(mapper, 1, "unchanged after the fresh mapper's frame") && ok;

  // Any camera move sorts and classifies again.
  ren->GetActiveCamera()->Azimuth(0.5);
  win->Render();
  ok = Reused(mapper, 0, "camera moved") && ok;
  mapper->SetThicknessModeToFragmentExact();
  win->Render();
  ok = Reused(mapper, 0, "thickness mode changed") && ok;
  // KeepSegments off: redraws only, nothing kept or resolved.
  mapper->KeepSegmentsOff();
  for (int k = 0; k < 2; ++k)
  {
    win->Render();
    ok = Reused(mapper, 1, "redrawn with KeepSegments off") && ok;
    const bool none = phxtest::Stat(mapper, "resolved_segments") == 0 &&
      phxtest::Stat(mapper, "kept_segments") == 0;
    std::printf("%s: KeepSegments off: nothing kept or resolved\n", none ? "ok" : "FAIL");
    ok = none && ok;
  }
  // KeepSegments on move: a camera move's frame keeps (where the context keeps at all, as
  // the redraw above showed), and the first edit after it composites, still the fresh
  // mapper's image.
  mapper->SetKeepSegmentsToOnMove();
  ren->GetActiveCamera()->Azimuth(0.5);
  win->Render();
  ok = Reused(mapper, 0, "camera moved, keeping on moves") && ok;
  const double keptOnMove = phxtest::Stat(mapper, "kept_segments");
  color->AddRGBPoint(0.55, 0.9, 0.1, 0.3);
  win->Render();
  ok = Reused(mapper, 1, "edited after the move") && ok;
  const double resolvedAfterMove = phxtest::Stat(mapper, "resolved_segments");
  const bool onMove = kept > 0 ? keptOnMove > 0 && resolvedAfterMove == 1 : keptOnMove == 0;
  std::printf("%s: KeepSegments on move: the move kept %g segments; the first edit resolved "
              "them: %g\n", onMove ? "ok" : "FAIL", keptOnMove, resolvedAfterMove);
  ok = onMove && ok;
  ok = SameAsFresh(win, ren, volume, mapper, reader->GetOutputPort(), prop, "edited after a move") && ok;
  if (errors.Errors)
  {
    std::printf("FAIL: the mapper reported: %s\n", errors.Last.c_str());
    ok = false;
  }
  return ok ? EXIT_SUCCESS : EXIT_FAILURE;
}
