// An opaque sphere inside gen:shell and a translucent plane in the same scene. The
// volume is clipped at the opaque geometry through VTK's (multisampled) depth buffer:
// GetFloatImage() is compared with the CPU reference clipped at the analytic sphere
// (ray-sphere distance per pixel), an independent depth. The translucent plane writes
// no depth, so it must not clip the volume. Then a grid of cells about a pixel wide, whose
// centres' optical depths the CPU sums, cut at the same depth buffer.
#include "phxTestUtilities.h"

#include "vtkActor.h"
#include "vtkNew.h"
#include "vtkPlaneSource.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRegressionTestImage.h"
#include "vtkSphereSource.h"
#include "vtkVolume.h"

#include "phx.h"
#include "phx_xml_reader.h"

#include <cstring>

int TestOpaqueGeometry(int argc, char* argv[])
{
  const std::string spec = "gen:shell?twist=30&bands=3";
  const std::string vts = phxtest::ExportGrid(spec, "shell_opaque.vts");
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
  mapper->SetThicknessModeToFragmentExact();
  phxtest::ErrorObserver errors(mapper);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);

  const double centre[3] = { 0.55, 0.35, 0.5 }, radius = 0.3;
  vtkNew<vtkSphereSource> sphere;
  sphere->SetCenter(centre[0], centre[1], centre[2]);
  sphere->SetRadius(radius);
  sphere->SetThetaResolution(256);
  sphere->SetPhiResolution(128);
  vtkNew<vtkPolyDataMapper> sm;
  sm->SetInputConnection(sphere->GetOutputPort());
  vtkNew<vtkActor> ball;
  ball->SetMapper(sm);
  ball->GetProperty()->SetColor(0.9, 0.6, 0.2);
  vtkNew<vtkPlaneSource> plane;
  plane->SetOrigin(-1, -0.2, 0.2);
  plane->SetPoint1(1, -0.2, 0.2);
  plane->SetPoint2(-1, 0.8, 0.9);
  vtkNew<vtkPolyDataMapper> pm;
  pm->SetInputConnection(plane->GetOutputPort());
  vtkNew<vtkActor> glass;
  glass->SetMapper(pm);
  glass->GetProperty()->SetColor(0.2, 0.9, 0.3);
  glass->GetProperty()->SetOpacity(0.35);

  vtkNew<vtkRenderer> ren;
  ren->AddActor(ball);
  ren->AddActor(glass);
  ren->AddVolume(volume);
  vtkNew<vtkRenderWindow> win;
  win->SetSize(240, 180);
  win->SetMultiSamples(4); // the depth is resolved from a multisampled buffer
  win->AddRenderer(ren);
  phxtest::ShellCamera(ren);
  if (phxtest::Unsupported(mapper, win))
  {
    return phxtest::SKIP;
  }
  win->Render();
  if (errors.Errors)
  {
    std::printf("FAIL: %s\n", errors.Last.c_str());
    return EXIT_FAILURE;
  }

  // The analytic sphere's eye depth per pixel (row 0 at the top), for the reference.
  vtkCamera* cam = ren->GetActiveCamera();
  phx_camera_desc cd;
  std::memset(&cd, 0, sizeof cd);
  cam->GetPosition(cd.position);
  cam->GetFocalPoint(cd.focal_point);
  cam->GetViewUp(cd.view_up);
  cd.view_angle = cam->GetViewAngle();
  phx_view view;
  phx_view_init(&view, &cd);
  const int W = 240, H = 180;
  std::vector<double> depth(static_cast<size_t>(W) * H);
  int hits = 0;
  for (int j = 0; j < H; ++j)
  {
    for (int i = 0; i < W; ++i)
    {
      double o[3], d[3];
      phx_raycast_pixel_ray(o, d, &view, W, H, i, j);
      // |o + t d - c|^2 = r^2 with |d| = 1; eye depth = t (d . forward).
      double oc[3] = { o[0] - centre[0], o[1] - centre[1], o[2] - centre[2] };
      const double b = oc[0] * d[0] + oc[1] * d[1] + oc[2] * d[2];
      const double c = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - radius * radius;
      const double disc = b * b - c;
      double z = INFINITY;
      if (disc >= 0)
      {
        const double t = -b - std::sqrt(disc);
        z = t * (d[0] * view.forward[0] + d[1] * view.forward[1] + d[2] * view.forward[2]);
        ++hits;
      }
      depth[static_cast<size_t>(j) * W + i] = z;
    }
  }
  std::printf("%d pixels see the sphere\n", hits);
  // The reference, in process: the same built-in grid, rays stopped at the true sphere.
  auto reference = [&](const std::string& grid, phx_image* ref) -> bool
  {
    phx_gen_grid g;
    char err[256];
    if (phx_gen_parse(&g, err, sizeof err, grid.c_str()) != PHX_OK)
    {
      std::printf("FAIL: %s\n", err);
      return false;
    }
    phx_raycast_block rb;
    std::memset(&rb, 0, sizeof rb);
    rb.block = g.block;
    rb.kappa = g.kappa;
    phx_raycast_scene* scene = nullptr;
    phx_raycast_desc rd;
    std::memset(&rd, 0, sizeof rd);
    rd.width = W;
    rd.height = H;
    rd.threads = 2;
    rd.clip_depth = depth.data();
    std::vector<double> image(static_cast<size_t>(W) * H * 3);
    const bool made = phx_raycast_scene_create(&scene, err, sizeof err, &rb, 1, 3) == PHX_OK &&
      phx_raycast_image(image.data(), image.size(), nullptr, scene, &view, &rd) >= 0;
    phx_raycast_scene_destroy(scene);
    phx_gen_free(&g);
    phx_image_alloc(ref, W, H, 3);
    for (size_t k = 0; k < image.size(); ++k)
    {
      ref->data[k] = static_cast<float>(image[k]);
    }
    return made;
  };
  phx_image ref;
  bool ok = reference(spec, &ref);
  // The tessellated sphere lies inside the true one (by up to 1e-4 of its radius) and
  // its silhouette differs by up to a pixel, and the resolved depth is one of the 4
  // samples: the largest errors are on the rim (measured: rmse 0.031, max 1.6 there;
  // mean 0.2101 vs 0.2097).
  ok = ok && hits > 1000 &&
    phxtest::Compare(mapper, "OpticalDepth", ref, 0.06, 2.5, "shell clipped at the sphere");
  phx_image_free(&ref);
  const int result = vtkRegressionTestImage(win);

  // A grid of cells about a pixel wide (166 K cells): most are drawn by their centres,
  // whose optical depths the CPU sums, cut at the sphere's depth as VTK's depth buffer
  // gives it, and adds to the frame as one image (summed_centres).
  const std::string fine = "gen:shell?twist=30&bands=3&ni=144&nj=48&nk=24";
  const std::string fine_vts = phxtest::ExportGrid(fine, "shell_opaque_fine.vts");
  ok = ok && !fine_vts.empty();
  if (ok)
  {
    reader->SetFileName(fine_vts.c_str());
    win->Render();
    const double summed = phxtest::Stat(mapper, "summed_centres");
    std::printf("fine shell: %.0f centres of %.0f cells drawn by their centres summed on the CPU\n",
      summed, phxtest::Stat(mapper, "centre_cells"));
    // Measured: rmse 0.030, max 1.6, on the sphere's rim as above; the sums not cut at
    // the sphere give rmse 0.24.
    ok = !errors.Errors && summed > 10.0 * W * H / 4;
    if (ok)
    {
      ok = reference(fine, &ref) &&
        phxtest::Compare(mapper, "OpticalDepth", ref, 0.06, 2.5, "fine shell clipped at the sphere");
      phx_image_free(&ref);
    }
  }
  return ok && result != vtkTesting::FAILED ? EXIT_SUCCESS : EXIT_FAILURE;
}
