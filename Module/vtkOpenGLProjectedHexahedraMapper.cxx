#include "vtkOpenGLProjectedHexahedraMapper.h"

#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkCompositeDataIterator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkMath.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkStringArray.h"
#include "vtkStructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWeakPointer.h"

#include "phx_gl_scene.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

vtkStandardNewMacro(vtkOpenGLProjectedHexahedraMapper);

namespace
{
// GL entry points from the loader of the window's context kind: GLX, EGL or OSMesa.
using Loader = void* (*)(const char*);
struct ProcSource
{
  Loader Load = nullptr;
};

phx_gl_proc GetProc(void* user, const char* name)
{
  const ProcSource* src = static_cast<const ProcSource*>(user);
  void* p = src->Load ? src->Load(name) : nullptr;
  if (!p)
  {
    p = dlsym(RTLD_DEFAULT, name);
  }
  phx_gl_proc f = nullptr;
  std::memcpy(&f, &p, sizeof p);
  return f;
}

ProcSource ProcSourceFor(vtkRenderWindow* win)
{
  ProcSource s;
  const std::string cls = win ? win->GetClassName() : "";
  const char* sym = cls.find("OSOpenGL") != std::string::npos ? "OSMesaGetProcAddress"
    : cls.find("EGL") != std::string::npos                    ? "eglGetProcAddress"
                                                               : "glXGetProcAddressARB";
  void* p = dlsym(RTLD_DEFAULT, sym);
  std::memcpy(&s.Load, &p, sizeof p);
  return s;
}

// One structured block as the core sees it: points in world coordinates (the volume's
// matrix applied) and its data, converted to double.
struct Block
{
  std::vector<double> XYZ, Kappa, Emission, Scalars;
  int Dims[3];
  bool CellScalars = false;
};

// A transfer function's nodes, copied out of VTK's functions (phx_tf points at them).
struct TransferFunction
{
  std::vector<double> Color, Opacity;
  phx_tf TF;
};
} // namespace

class vtkOpenGLProjectedHexahedraMapper::vtkInternals
{
public:
  phx_gl_scene* Scene = nullptr;
  vtkWeakPointer<vtkRenderWindow> Window; // the context the scene lives in
  ProcSource Procs;
  bool Unsupported = false;

  std::vector<Block> Blocks;
  int NBands = 0;
  std::string DataKey;     // what Blocks were gathered from
  std::string UploadedKey; // what the scene holds
  std::string TFKey;       // what the scene's transfer function was made from
  std::string LastWarning; // the last frame's phx_gl_scene_warning, said once
  TransferFunction TF;
  std::vector<float> Depth, Image, Tau;
  bool WarnedCamera = false;

  // Level of detail: the coarse lattices of the input's blocks (each keyed by its fine
  // grid and that grid's MTime), and the last time of a frame at level 1, 2, 4 (0:
  // none yet), its one-off gather and upload left out.
  struct Coarse
  {
    vtkStructuredGrid* Fine;
    vtkMTimeType MTime;
    int Level;
    vtkSmartPointer<vtkStructuredGrid> Grid;
  };
  std::vector<Coarse> CoarseGrids;
  double LevelSeconds[5] = { 0, 0, 0, 0, 0 };

  // The finest level whose estimated time fits allocated seconds (the coarsest when none
  // does); full detail until a full frame was timed.
  int ChooseLevel(double allocated) const
  {
    if (!(allocated > 0) || this->LevelSeconds[1] <= 0)
    {
      return 1;
    }
    for (int level = 1; level <= 4; level *= 2)
    {
      const double estimate = this->LevelSeconds[level] > 0
        ? this->LevelSeconds[level]
        : this->LevelSeconds[1] / (level * level * level);
      if (estimate <= allocated)
      {
        return level;
      }
    }
    return 4;
  }

  void Drop()
  {
    this->Scene = nullptr;
    this->Window = nullptr;
    this->UploadedKey.clear();
    this->TFKey.clear();
  }
};

vtkOpenGLProjectedHexahedraMapper::vtkOpenGLProjectedHexahedraMapper()
  : Internals(new vtkInternals)
{
}

vtkOpenGLProjectedHexahedraMapper::~vtkOpenGLProjectedHexahedraMapper()
{
  if (this->Internals->Scene)
  {
    this->ReleaseGraphicsResources(nullptr);
  }
  delete this->Internals;
}

void vtkOpenGLProjectedHexahedraMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  vtkInternals* in = this->Internals;
  if (in->Scene && (!window || window == in->Window))
  {
    vtkOpenGLRenderWindow* w = vtkOpenGLRenderWindow::SafeDownCast(in->Window);
    if (w)
    {
      w->MakeCurrent();
      vtkOpenGLState* st = w->GetState();
      st->Reset();
      st->Push();
      phx_gl_scene_destroy(in->Scene);
      st->Reset();
      st->Pop();
    }
    else
    {
      // The window, and its context with the GL objects, is gone: free the rest.
      phx_gl_scene_forget(in->Scene);
    }
    in->Drop();
  }
  this->Superclass::ReleaseGraphicsResources(window);
}

bool vtkOpenGLProjectedHexahedraMapper::IsRenderSupported(vtkRenderWindow* window)
{
  vtkOpenGLRenderWindow* w = vtkOpenGLRenderWindow::SafeDownCast(window);
  if (!w)
  {
    this->SetUnsupportedReason("not an OpenGL render window");
    return false;
  }
  vtkInternals* in = this->Internals;
  if (in->Scene && in->Window == window)
  {
    return true;
  }
  if (w->GetNeverRendered())
  {
    w->Render(); // creates the context (and draws the scene once)
  }
  w->MakeCurrent();
  vtkOpenGLState* st = w->GetState();
  st->Reset();
  st->Push();
  char err[512] = "";
  const ProcSource procs = ProcSourceFor(w);
  phx_gl_scene* scene = nullptr;
  const int s = phx_gl_scene_create(&scene, err, sizeof err, GetProc, const_cast<ProcSource*>(&procs));
  phx_gl_scene_destroy(scene);
  st->Reset();
  st->Pop();
  if (s != PHX_OK)
  {
    this->SetUnsupportedReason(err);
    return false;
  }
  this->SetUnsupportedReason(nullptr);
  return true;
}

namespace
{
// The leaves of the input: structured grids (others are an error), in traversal order.
bool CollectGrids(vtkDataObject* input, std::vector<vtkStructuredGrid*>& grids, int& skipped,
  std::string& error)
{
  std::vector<vtkDataObject*> leaves;
  if (vtkCompositeDataSet* cd = vtkCompositeDataSet::SafeDownCast(input))
  {
    vtkSmartPointer<vtkCompositeDataIterator> it;
    it.TakeReference(cd->NewIterator());
    for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem())
    {
      leaves.push_back(it->GetCurrentDataObject());
    }
  }
  else if (input)
  {
    leaves.push_back(input);
  }
  for (vtkDataObject* d : leaves)
  {
    vtkStructuredGrid* g = vtkStructuredGrid::SafeDownCast(d);
    if (!g)
    {
      error = std::string("the input must be a vtkStructuredGrid or a composite dataset of "
                          "them; it holds a ") +
        (d ? d->GetClassName() : "null");
      return false;
    }
    int dims[3];
    g->GetDimensions(dims);
    if (dims[0] < 2 || dims[1] < 2 || dims[2] < 2 || !g->GetPoints())
    {
      ++skipped; // no hexahedra (empty, 1D or 2D)
      continue;
    }
    grids.push_back(g);
  }
  if (grids.empty())
  {
    error = "the input has no 3D structured block (no hexahedra to draw)";
    return false;
  }
  return true;
}

// The cell array `name` of 1..4 components (as many as comps when that is set), found but
// not read: its counts are checked against the grid before anything is copied.
vtkDataArray* FindCellArray(vtkStructuredGrid* g, const char* name, const char* what, size_t b,
  int& comps, std::string& error)
{
  vtkDataArray* a = g->GetCellData()->GetArray(name);
  if (!a)
  {
    error = std::string("block ") + std::to_string(b) + " has no cell array '" + name +
      "' (the " + what + " array)";
    return nullptr;
  }
  const int c = a->GetNumberOfComponents();
  if (c < 1 || c > 4 || (comps && c != comps))
  {
    error = std::string("the ") + what + " array '" + name + "' of block " + std::to_string(b) +
      " has " + std::to_string(c) + " components; it needs 1 to 4" +
      (comps ? ", as many as the extinction's (" + std::to_string(comps) + ")" : "");
    return nullptr;
  }
  comps = c;
  return a;
}

// What an array holds, for phx_check_block_counts.
phx_array_extent Extent(vtkDataArray* a, bool onCells)
{
  phx_array_extent e;
  e.name = a->GetName();
  e.on_cells = onCells;
  e.tuples = static_cast<size_t>(a->GetNumberOfTuples());
  e.components = a->GetNumberOfComponents();
  return e;
}

// Copies a checked array's tuples into doubles.
void CopyArray(vtkDataArray* a, std::vector<double>& out)
{
  const int c = a->GetNumberOfComponents();
  const vtkIdType n = a->GetNumberOfTuples();
  out.resize(static_cast<size_t>(n) * c);
  for (vtkIdType t = 0; t < n; ++t)
  {
    for (int k = 0; k < c; ++k)
    {
      out[static_cast<size_t>(t) * c + k] = a->GetComponent(t, k);
    }
  }
}

// The VTK transfer functions as the core's model: exact nodes when they are plain RGB
// piecewise-linear functions, else sampled (midpoints, sharpness, other colour spaces).
bool BuildTF(TransferFunction& out, vtkVolumeProperty* p, std::string& error)
{
  const int samples = 1024;
  out.Color.clear();
  out.Opacity.clear();
  vtkPiecewiseFunction* op = p->GetScalarOpacity(0);
  if (!op || op->GetSize() < 1)
  {
    error = "the volume property has no scalar-opacity transfer function (no nodes)";
    return false;
  }
  bool plain = true;
  for (int i = 0; i < op->GetSize(); ++i)
  {
    double v[4];
    op->GetNodeValue(i, v);
    plain = plain && v[2] == 0.5 && v[3] == 0.0;
    out.Opacity.insert(out.Opacity.end(), { v[0], v[1] });
  }
  double r[2];
  op->GetRange(r);
  if (!plain && r[1] > r[0])
  {
    std::vector<double> t(samples);
    op->GetTable(r[0], r[1], samples, t.data());
    out.Opacity.clear();
    for (int i = 0; i < samples; ++i)
    {
      out.Opacity.insert(out.Opacity.end(), { r[0] + (r[1] - r[0]) * i / (samples - 1), t[i] });
    }
  }
  if (p->GetColorChannels(0) == 1)
  {
    vtkPiecewiseFunction* gray = p->GetGrayTransferFunction(0);
    if (!gray || gray->GetSize() < 1)
    {
      error = "the volume property has no colour (gray) transfer function (no nodes)";
      return false;
    }
    for (int i = 0; i < gray->GetSize(); ++i)
    {
      double v[4];
      gray->GetNodeValue(i, v);
      out.Color.insert(out.Color.end(), { v[0], v[1], v[1], v[1] });
    }
  }
  else
  {
    vtkColorTransferFunction* c = p->GetRGBTransferFunction(0);
    if (!c || c->GetSize() < 1)
    {
      error = "the volume property has no colour transfer function (no nodes)";
      return false;
    }
    plain = c->GetColorSpace() == VTK_CTF_RGB;
    for (int i = 0; i < c->GetSize(); ++i)
    {
      double v[6];
      c->GetNodeValue(i, v);
      plain = plain && v[4] == 0.5 && v[5] == 0.0;
      out.Color.insert(out.Color.end(), { v[0], v[1], v[2], v[3] });
    }
    double cr[2];
    c->GetRange(cr);
    if (!plain && cr[1] > cr[0])
    {
      std::vector<double> t(3 * samples);
      c->GetTable(cr[0], cr[1], samples, t.data());
      out.Color.clear();
      for (int i = 0; i < samples; ++i)
      {
        out.Color.insert(out.Color.end(),
          { cr[0] + (cr[1] - cr[0]) * i / (samples - 1), t[3 * i], t[3 * i + 1], t[3 * i + 2] });
      }
    }
  }
  out.TF.color = out.Color.data();
  out.TF.opacity = out.Opacity.data();
  out.TF.ncolor = static_cast<int>(out.Color.size() / 4);
  out.TF.nopacity = static_cast<int>(out.Opacity.size() / 2);
  out.TF.unit_distance = p->GetScalarOpacityUnitDistance(0);
  char err[256] = "";
  if (phx_tf_check(&out.TF, err, sizeof err) != PHX_OK)
  {
    error = std::string("the volume property's transfer function: ") + err;
    return false;
  }
  return true;
}

// The volume of a hexahedron (VTK_HEXAHEDRON order) bounded by its faces split into
// triangles (divergence theorem), relative to point 0 for precision: the weight of a fine
// cell in its coarse cell's average.
double HexVolume(vtkPoints* pts, const vtkIdType ids[8])
{
  static const int faces[6][4] = { { 0, 4, 7, 3 }, { 1, 2, 6, 5 }, { 0, 1, 5, 4 }, { 3, 7, 6, 2 },
    { 0, 3, 2, 1 }, { 4, 5, 6, 7 } };
  double p[8][3], o[3];
  pts->GetPoint(ids[0], o);
  for (int v = 0; v < 8; ++v)
  {
    pts->GetPoint(ids[v], p[v]);
    for (int a = 0; a < 3; ++a)
    {
      p[v][a] -= o[a];
    }
  }
  double sum = 0;
  for (const auto& f : faces)
  {
    for (int t = 1; t < 3; ++t)
    {
      double c[3];
      vtkMath::Cross(p[f[t]], p[f[t + 1]], c);
      sum += vtkMath::Dot(p[f[0]], c);
    }
  }
  return std::fabs(sum) / 6.0;
}

// The least-squares fit of a field sampled at every grid line (n of them along one axis)
// by the piecewise-linear hat functions on the kept lines `keep` (m of them, ascending, the
// first 0 and the last n - 1): the coarse lattice's trilinear interpolation is this basis
// along each axis, so fitting axis after axis gives the tensor product's least-squares fit
// of the fine points' values (the pseudo-inverse of a Kronecker product is the product of
// the pseudo-inverses). The normal equations are tridiagonal, symmetric and diagonally
// dominant (a mass matrix), solved by elimination without pivoting.
class AxisFit
{
public:
  AxisFit(int n, const std::vector<int>& keep)
    : Interval(static_cast<size_t>(n))
    , T(static_cast<size_t>(n))
  {
    const size_t m = keep.size();
    std::vector<double> diag(m, 0.0);
    this->Off.assign(m, 0.0);
    for (size_t c = 0; c + 1 < m; ++c)
    {
      for (int i = keep[c]; i <= keep[c + 1]; ++i)
      {
        const double t = static_cast<double>(i - keep[c]) / (keep[c + 1] - keep[c]);
        if (i < keep[c + 1] || c + 2 == m)
        {
          this->Interval[i] = c;
          this->T[i] = t;
          diag[c] += (1 - t) * (1 - t);
          diag[c + 1] += t * t;
          this->Off[c] += (1 - t) * t;
        }
      }
    }
    // Forward elimination, kept: Up[c] = M(c, c + 1) / Pivot[c].
    this->Pivot.resize(m);
    this->Up.resize(m);
    for (size_t c = 0; c < m; ++c)
    {
      this->Pivot[c] = diag[c] - (c ? this->Off[c - 1] * this->Up[c - 1] : 0.0);
      this->Up[c] = c + 1 < m ? this->Off[c] / this->Pivot[c] : 0.0;
    }
  }

  // The m coefficients fitting f[0], f[stride], ..., f[(n - 1) stride], into x (m of them).
  void Fit(const double* f, size_t stride, double* x) const
  {
    const size_t m = this->Pivot.size();
    if (m == 1)
    {
      x[0] = f[0]; // one line, n == 1
      return;
    }
    std::fill(x, x + m, 0.0);
    for (size_t i = 0; i < this->T.size(); ++i)
    {
      const double v = f[i * stride], t = this->T[i];
      x[this->Interval[i]] += (1 - t) * v;
      x[this->Interval[i] + 1] += t * v;
    }
    for (size_t c = 0; c < m; ++c)
    {
      x[c] = (x[c] - (c ? this->Off[c - 1] * x[c - 1] : 0.0)) / this->Pivot[c];
    }
    for (size_t c = m - 1; c-- > 0;)
    {
      x[c] -= this->Up[c] * x[c + 1];
    }
  }

private:
  std::vector<size_t> Interval; // fine line i lies in [keep[Interval[i]], keep[Interval[i] + 1]]
  std::vector<double> T;        // at that interval's parameter T[i]
  std::vector<double> Off; // M(c, c + 1) = M(c + 1, c)
  std::vector<double> Pivot, Up;
};

// The floating-point point arrays of the coarse lattice `out` (copied from g at the kept
// points): each becomes the least-squares fit of g's points by the coarse lattice's
// trilinear field (AxisFit, one axis after the other), clamped to the fine array's range
// per component (the fit overshoots a little at steep features; a transfer function's
// range is the data's). Sampling alone aliases the field, and averaging the kept points
// with their neighbours flattens its peaks: on the combustor's density (radiance RMSE
// against the full frame, the worst of 8 views, Testing/Benchmarks/lod_fits.py) level 4
// is 0.065 sampled, 0.053 averaged (weights 1/4, 1/2, 1/4), 0.041 fitted; level 2 0.024
// sampled, 0.018 fitted. Integer arrays (flags, ids) and the ghost array stay sampled.
void FitPointData(vtkStructuredGrid* g, vtkStructuredGrid* out, const std::vector<int> (&keep)[3])
{
  int d[3];
  g->GetDimensions(d);
  const AxisFit fit[3] = { AxisFit(d[0], keep[0]), AxisFit(d[1], keep[1]), AxisFit(d[2], keep[2]) };
  const size_t m[3] = { keep[0].size(), keep[1].size(), keep[2].size() };
  vtkPointData* pd = out->GetPointData();
  for (int n = 0; n < pd->GetNumberOfArrays(); ++n)
  {
    vtkDataArray* arr = pd->GetArray(n);
    vtkDataArray* src = arr && arr->GetName() ? g->GetPointData()->GetArray(arr->GetName()) : nullptr;
    if (!src || (arr->GetDataType() != VTK_FLOAT && arr->GetDataType() != VTK_DOUBLE) ||
      std::strcmp(arr->GetName(), vtkDataSetAttributes::GhostArrayName()) == 0)
    {
      continue;
    }
    for (int comp = 0; comp < arr->GetNumberOfComponents(); ++comp)
    {
      // f: the fine values, i fastest; then (m0, d1, d2), (m0, m1, d2), (m0, m1, m2).
      const size_t n0 = static_cast<size_t>(d[0]), n1 = static_cast<size_t>(d[1]),
                   n2 = static_cast<size_t>(d[2]);
      std::vector<double> f(n0 * n1 * n2);
      for (size_t p = 0; p < f.size(); ++p)
      {
        f[p] = src->GetComponent(static_cast<vtkIdType>(p), comp);
      }
      double range[2];
      src->GetRange(range, comp);
      std::vector<double> a(m[0] * n1 * n2), b(m[0] * m[1] * n2), c(m[0] * m[1] * m[2]);
      std::vector<double> x(std::max(m[1], m[2]));
      for (size_t jk = 0; jk < n1 * n2; ++jk)
      {
        fit[0].Fit(&f[jk * n0], 1, &a[jk * m[0]]);
      }
      for (size_t k = 0; k < n2; ++k)
      {
        for (size_t i = 0; i < m[0]; ++i)
        {
          fit[1].Fit(&a[k * n1 * m[0] + i], m[0], x.data());
          for (size_t j = 0; j < m[1]; ++j)
          {
            b[(k * m[1] + j) * m[0] + i] = x[j];
          }
        }
      }
      for (size_t ji = 0; ji < m[1] * m[0]; ++ji)
      {
        fit[2].Fit(&b[ji], m[1] * m[0], x.data());
        for (size_t k = 0; k < m[2]; ++k)
        {
          c[k * m[1] * m[0] + ji] = x[k];
        }
      }
      for (size_t q = 0; q < c.size(); ++q)
      {
        arr->SetComponent(static_cast<vtkIdType>(q), comp, std::min(std::max(c[q], range[0]), range[1]));
      }
    }
  }
}

// The lattice of every level-th grid line of g (and its last line, so the extent stays):
// the kept points with their point data fitted by the coarse trilinear field (FitPointData),
// and each coarse cell's cell data the average of its fine cells weighted by volume (by
// count where they have none). Arrays other than numeric ones, and the ghost array (whose
// flags do not average), are left out of the cell data.
vtkSmartPointer<vtkStructuredGrid> Coarsen(vtkStructuredGrid* g, int level)
{
  int d[3];
  g->GetDimensions(d);
  std::vector<int> keep[3];
  int nd[3];
  for (int a = 0; a < 3; ++a)
  {
    for (int i = 0; i < d[a] - 1; i += level)
    {
      keep[a].push_back(i);
    }
    keep[a].push_back(d[a] - 1);
    nd[a] = static_cast<int>(keep[a].size());
  }
  auto pid = [&](int i, int j, int k) {
    return static_cast<vtkIdType>(i) + static_cast<vtkIdType>(d[0]) * (j + static_cast<vtkIdType>(d[1]) * k);
  };
  auto out = vtkSmartPointer<vtkStructuredGrid>::New();
  out->SetDimensions(nd);
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  const vtkIdType np = static_cast<vtkIdType>(nd[0]) * nd[1] * nd[2];
  pts->SetNumberOfPoints(np);
  vtkPointData* pd = out->GetPointData();
  pd->CopyAllocate(g->GetPointData(), np);
  vtkPoints* fine = g->GetPoints();
  vtkIdType q = 0;
  for (int k = 0; k < nd[2]; ++k)
  {
    for (int j = 0; j < nd[1]; ++j)
    {
      for (int i = 0; i < nd[0]; ++i, ++q)
      {
        const vtkIdType p = pid(keep[0][i], keep[1][j], keep[2][k]);
        pts->SetPoint(q, fine->GetPoint(p));
        pd->CopyData(g->GetPointData(), p, q);
      }
    }
  }
  out->SetPoints(pts);
  FitPointData(g, out, keep);

  vtkCellData* fcd = g->GetCellData();
  std::vector<vtkDataArray*> arrays;
  for (int a = 0; a < fcd->GetNumberOfArrays(); ++a)
  {
    vtkDataArray* arr = fcd->GetArray(a);
    if (arr && arr->GetName() &&
      std::strcmp(arr->GetName(), vtkDataSetAttributes::GhostArrayName()) != 0)
    {
      arrays.push_back(arr);
    }
  }
  if (arrays.empty())
  {
    return out;
  }
  const vtkIdType nc = static_cast<vtkIdType>(nd[0] - 1) * (nd[1] - 1) * (nd[2] - 1);
  std::vector<vtkSmartPointer<vtkDoubleArray>> avg;
  for (vtkDataArray* arr : arrays)
  {
    auto x = vtkSmartPointer<vtkDoubleArray>::New();
    x->SetName(arr->GetName());
    x->SetNumberOfComponents(arr->GetNumberOfComponents());
    x->SetNumberOfTuples(nc);
    avg.push_back(x);
    out->GetCellData()->AddArray(x);
  }
  for (int t = 0; t < vtkDataSetAttributes::NUM_ATTRIBUTES; ++t)
  {
    vtkDataArray* act = fcd->GetAttribute(t);
    if (act && act->GetName())
    {
      out->GetCellData()->SetActiveAttribute(act->GetName(), t);
    }
  }
  const int fc[2] = { d[0] - 1, d[1] - 1 };
  std::vector<double> sum;
  vtkIdType c = 0;
  for (int k = 0; k + 1 < nd[2]; ++k)
  {
    for (int j = 0; j + 1 < nd[1]; ++j)
    {
      for (int i = 0; i + 1 < nd[0]; ++i, ++c)
      {
        for (size_t a = 0; a < arrays.size(); ++a)
        {
          const int nco = arrays[a]->GetNumberOfComponents();
          sum.assign(static_cast<size_t>(nco) * 2, 0.0); // weighted sums, then counted ones
          double w = 0;
          vtkIdType n = 0;
          for (int kk = keep[2][k]; kk < keep[2][k + 1]; ++kk)
          {
            for (int jj = keep[1][j]; jj < keep[1][j + 1]; ++jj)
            {
              for (int ii = keep[0][i]; ii < keep[0][i + 1]; ++ii, ++n)
              {
                const vtkIdType ids[8] = { pid(ii, jj, kk), pid(ii + 1, jj, kk), pid(ii + 1, jj + 1, kk),
                  pid(ii, jj + 1, kk), pid(ii, jj, kk + 1), pid(ii + 1, jj, kk + 1),
                  pid(ii + 1, jj + 1, kk + 1), pid(ii, jj + 1, kk + 1) };
                const double v = HexVolume(fine, ids);
                const vtkIdType fcell = ii + static_cast<vtkIdType>(fc[0]) * (jj + static_cast<vtkIdType>(fc[1]) * kk);
                w += v;
                for (int m = 0; m < nco; ++m)
                {
                  const double x = arrays[a]->GetComponent(fcell, m);
                  sum[m] += v * x;
                  sum[nco + m] += x;
                }
              }
            }
          }
          for (int m = 0; m < nco; ++m)
          {
            avg[a]->SetComponent(c, m, w > 0 ? sum[m] / w : sum[nco + m] / static_cast<double>(n));
          }
        }
      }
    }
  }
  return out;
}

void SetStat(vtkFieldData* fd, const char* name, double value)
{
  vtkDataArray* a = fd->GetArray(name);
  if (!a)
  {
    vtkNew<vtkDoubleArray> d;
    d->SetName(name);
    d->SetNumberOfTuples(1);
    fd->AddArray(d);
    a = d;
  }
  a->SetTuple1(0, value);
}

void SetStat(vtkFieldData* fd, const char* name, const char* value)
{
  vtkStringArray* a = vtkStringArray::SafeDownCast(fd->GetAbstractArray(name));
  if (!a)
  {
    vtkNew<vtkStringArray> s;
    s->SetName(name);
    s->SetNumberOfValues(1);
    fd->AddArray(s);
    a = s;
  }
  a->SetValue(0, value);
}

// Copies n pixels (row 0 at the top, stride 4 floats) into a VTK array of comps
// components (row 0 at the bottom), from band first on.
void ToVTK(vtkFloatArray* a, const char* name, const std::vector<float>& img, int w, int h,
  int first, int comps)
{
  a->SetName(name);
  a->SetNumberOfComponents(comps);
  a->SetNumberOfTuples(static_cast<vtkIdType>(w) * h);
  float* dst = a->GetPointer(0);
  for (int j = 0; j < h; ++j)
  {
    const float* src = img.data() + static_cast<size_t>(h - 1 - j) * w * 4;
    for (int i = 0; i < w; ++i)
    {
      for (int k = 0; k < comps; ++k)
      {
        dst[(static_cast<size_t>(j) * w + i) * comps + k] = src[4 * i + first + k];
      }
    }
  }
}
} // namespace

void vtkOpenGLProjectedHexahedraMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  this->InvokeEvent(vtkCommand::StartEvent, nullptr);
  this->UpdateProgress(0.0);
  vtkInternals* in = this->Internals;
  const double t_start = phx_seconds();
  vtkFieldData* stats = this->LastRenderStatistics;

  // 1. The data, gathered when the input, the selection or the matrix changed.
  if (this->GetNumberOfInputConnections(0) > 0)
  {
    this->GetInputAlgorithm()->Update();
  }
  vtkDataObject* input = this->GetDataObjectInput();
  vtkOpenGLRenderWindow* win = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
  // Every way out of a render ends its progress and its EndEvent.
  auto finish = [&]() {
    this->UpdateProgress(1.0);
    this->InvokeEvent(vtkCommand::EndEvent, nullptr);
  };
  auto fail = [&](const std::string& why) {
    vtkErrorMacro(<< why);
    this->FloatImage->Initialize();
    stats->Initialize(); // no statistics of a frame that was not drawn
    finish();
  };
  if (!input)
  {
    fail("no input");
    return;
  }
  if (!win)
  {
    fail("the render window is not an OpenGL one");
    return;
  }
  if (in->Unsupported && in->Window == win)
  {
    finish(); // said once already; draw nothing
    return;
  }
  const bool tfm = this->OpticalModel == TRANSFER_FUNCTION;
  const double allocated = vol->GetAllocatedRenderTime();
  const int level =
    this->AutoAdjustLevelOfDetail ? in->ChooseLevel(allocated) : this->LevelOfDetail;
  vtkMatrix4x4* m = vol->GetMatrix();
  std::ostringstream key;
  key.precision(17); // the matrix exactly
  key << input << ' ' << input->GetMTime() << ' ' << level << ' ' << this->OpticalModel << ' '
      << this->ScalarMode << ' ' << this->ArrayAccessMode << ' ' << this->ArrayId << ' '
      << (this->ArrayName ? this->ArrayName : "") << ' ' << this->VectorMode << ' '
      << this->VectorComponent << ' '
      << (this->ExtinctionArrayName ? this->ExtinctionArrayName : "") << ' '
      << (this->EmissionArrayName ? this->EmissionArrayName : "");
  for (int e = 0; e < 16; ++e)
  {
    key << ' ' << m->GetElement(e / 4, e % 4);
  }
  const double t_gather = phx_seconds();
  std::vector<phx_raycast_block> rb;
  if (key.str() != in->DataKey)
  {
    in->DataKey.clear();
    in->Blocks.clear();
    std::vector<vtkStructuredGrid*> grids;
    int skipped = 0;
    std::string error;
    if (!CollectGrids(input, grids, skipped, error))
    {
      fail(error);
      return;
    }
    // A coarser level draws each block's coarse lattice, built once per modification of
    // its grid; lattices of grids no longer in the input go.
    std::vector<vtkInternals::Coarse> kept;
    for (vtkInternals::Coarse& c : in->CoarseGrids)
    {
      if (std::find(grids.begin(), grids.end(), c.Fine) != grids.end() &&
        c.Fine->GetMTime() == c.MTime)
      {
        kept.push_back(c);
      }
    }
    in->CoarseGrids.swap(kept);
    for (vtkStructuredGrid*& g : grids)
    {
      if (level == 1)
      {
        continue;
      }
      vtkStructuredGrid* coarse = nullptr;
      for (vtkInternals::Coarse& c : in->CoarseGrids)
      {
        coarse = c.Fine == g && c.Level == level ? c.Grid.GetPointer() : coarse;
      }
      if (!coarse)
      {
        in->CoarseGrids.push_back({ g, g->GetMTime(), level, Coarsen(g, level) });
        coarse = in->CoarseGrids.back().Grid;
      }
      g = coarse;
    }
    int comps = 0;
    in->Blocks.resize(grids.size());
    const bool identity = m->IsIdentity() != 0;
    for (size_t b = 0; b < grids.size(); ++b)
    {
      vtkStructuredGrid* g = grids[b];
      Block& blk = in->Blocks[b];
      g->GetDimensions(blk.Dims);
      // The arrays this model uses, found (not read) first: every count is checked
      // against the dimensions before a value is read, here or in the core.
      vtkDataArray* s = nullptr;
      vtkDataArray* kappa = nullptr;
      vtkDataArray* emission = nullptr;
      std::vector<phx_array_extent> extents;
      if (tfm)
      {
        int cellFlag = 0;
        s = vtkDataArray::SafeDownCast(vtkAbstractMapper::GetAbstractScalars(g,
          this->ScalarMode, this->ArrayAccessMode, this->ArrayId, this->ArrayName, cellFlag));
        if (!s || cellFlag == 2)
        {
          fail("block " + std::to_string(b) + " has no " +
            (this->ArrayName && *this->ArrayName ? std::string("scalar array '") +
                  this->ArrayName + "'"
                                                  : std::string("scalars")) +
            (cellFlag == 2 ? " on its points or cells (field data cannot be drawn)" : ""));
          return;
        }
        blk.CellScalars = cellFlag == 1;
        const int c = s->GetNumberOfComponents();
        if (this->VectorMode == COMPONENT && this->VectorComponent >= c)
        {
          fail("the scalar array '" + std::string(s->GetName() ? s->GetName() : "") + "' has " +
            std::to_string(c) + " components; VectorComponent is " +
            std::to_string(this->VectorComponent));
          return;
        }
        extents.push_back(Extent(s, blk.CellScalars));
      }
      else
      {
        if (!this->ExtinctionArrayName || !*this->ExtinctionArrayName)
        {
          fail("the absorption and emission models need an extinction cell array "
               "(SetExtinctionArrayName)");
          return;
        }
        std::string error2;
        kappa = FindCellArray(g, this->ExtinctionArrayName, "extinction", b, comps, error2);
        if (!kappa)
        {
          fail(error2);
          return;
        }
        extents.push_back(Extent(kappa, true));
        if (this->EmissionArrayName && *this->EmissionArrayName)
        {
          emission = FindCellArray(g, this->EmissionArrayName, "emission", b, comps, error2);
          if (!emission)
          {
            fail(error2);
            return;
          }
          extents.push_back(Extent(emission, true));
        }
        else if (this->OpticalModel == EMISSION_ABSORPTION)
        {
          fail("the emission + absorption model needs an emission cell array "
               "(SetEmissionArrayName)");
          return;
        }
      }
      const int64_t dims[3] = { blk.Dims[0], blk.Dims[1], blk.Dims[2] };
      const vtkIdType np = g->GetNumberOfPoints();
      char counts[256] = "";
      if (phx_check_block_counts(counts, sizeof counts, b, dims, static_cast<size_t>(np),
            extents.data(), extents.size()) != PHX_OK)
      {
        fail(counts);
        return;
      }

      blk.XYZ.resize(static_cast<size_t>(np) * 3);
      for (vtkIdType p = 0; p < np; ++p)
      {
        double x[4] = { 0, 0, 0, 1 };
        g->GetPoint(p, x);
        if (!identity)
        {
          m->MultiplyPoint(x, x);
          for (int a = 0; a < 3; ++a)
          {
            x[a] /= x[3];
          }
        }
        std::copy(x, x + 3, blk.XYZ.begin() + 3 * p);
      }
      if (s)
      {
        const int c = s->GetNumberOfComponents();
        const vtkIdType n = s->GetNumberOfTuples();
        blk.Scalars.resize(static_cast<size_t>(n));
        for (vtkIdType t = 0; t < n; ++t)
        {
          double v = 0;
          if (c == 1 || this->VectorMode == COMPONENT)
          {
            v = s->GetComponent(t, c == 1 ? 0 : this->VectorComponent);
          }
          else
          {
            for (int k = 0; k < c; ++k)
            {
              const double q = s->GetComponent(t, k);
              v += q * q;
            }
            v = std::sqrt(v);
          }
          blk.Scalars[static_cast<size_t>(t)] = v;
        }
      }
      if (kappa)
      {
        CopyArray(kappa, blk.Kappa);
      }
      if (emission)
      {
        CopyArray(emission, blk.Emission);
      }
    }
    in->NBands = tfm ? 1 : comps;
    in->DataKey = key.str();
    SetStat(stats, "skipped_blocks", skipped);
  }
  int64_t offset = 0;
  for (Block& blk : in->Blocks)
  {
    phx_raycast_block r;
    std::memset(&r, 0, sizeof r);
    r.block.xyz = blk.XYZ.data();
    for (int a = 0; a < 3; ++a)
    {
      r.block.dims[a] = blk.Dims[a];
    }
    r.block.id_offset = offset;
    offset += static_cast<int64_t>(blk.XYZ.size() / 3);
    r.kappa = blk.Kappa.empty() ? nullptr : blk.Kappa.data();
    r.emission = blk.Emission.empty() ? nullptr : blk.Emission.data();
    r.scalars = blk.Scalars.empty() ? nullptr : blk.Scalars.data();
    r.scalars_on_cells = blk.CellScalars;
    rb.push_back(r);
  }
  const double gather_seconds = phx_seconds() - t_gather;
  this->UpdateProgress(0.1);

  // 2. The transfer function (model TF), rebuilt when the property changed.
  vtkVolumeProperty* prop = vol->GetProperty();
  std::string tfKey;
  if (tfm)
  {
    std::ostringstream k;
    k << prop << ' ' << prop->GetMTime() << ' ' << this->TransferFunctionTableSize;
    tfKey = k.str();
    if (tfKey != in->TFKey)
    {
      std::string error;
      in->TFKey.clear();
      if (!BuildTF(in->TF, prop, error))
      {
        fail(error);
        return;
      }
    }
  }

  // 3. GL, inside VTK's state bracket.
  int width = 0, height = 0, x0 = 0, y0 = 0;
  ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
  if (width < 1 || height < 1)
  {
    finish();
    return;
  }
  win->MakeCurrent();
  vtkOpenGLState* st = win->GetState();
  st->Reset();
  st->Push();
  std::string error;
  char err[512] = "";
  auto popState = [&]() {
    st->Reset();
    st->Pop();
    win->GetShaderCache()->ReleaseCurrentShader();
  };
  if (in->Scene && in->Window != win)
  {
    // Another window: free the scene in its own context first.
    popState();
    this->ReleaseGraphicsResources(nullptr);
    win->MakeCurrent();
    st->Reset();
    st->Push();
  }
  if (!in->Scene)
  {
    in->Procs = ProcSourceFor(win);
    if (phx_gl_scene_create(&in->Scene, err, sizeof err, GetProc, &in->Procs) != PHX_OK)
    {
      popState();
      in->Unsupported = true;
      in->Window = win;
      this->SetUnsupportedReason(err);
      fail(std::string("this OpenGL context cannot run the projected-hexahedra compositor: ") +
        err);
      return;
    }
    in->Window = win;
  }
  const double t_upload = phx_seconds();
  double blocks_seconds = 0; // uploading the blocks: one-off, not the level's frame time
  if (in->UploadedKey != in->DataKey)
  {
    if (phx_gl_scene_set_blocks(in->Scene, err, sizeof err, rb.data(), rb.size(),
          in->NBands) != PHX_OK)
    {
      popState();
      in->UploadedKey.clear();
      fail(std::string("bad input: ") + err);
      return;
    }
    in->UploadedKey = in->DataKey;
    in->TFKey.clear();
    blocks_seconds = phx_seconds() - t_upload;
  }
  if (tfm && tfKey != in->TFKey)
  {
    if (phx_gl_scene_set_tf(in->Scene, err, sizeof err, &in->TF.TF,
          this->TransferFunctionTableSize) != PHX_OK)
    {
      popState();
      fail(std::string("the transfer function: ") + err);
      return;
    }
    in->TFKey = tfKey;
  }
  const double upload_seconds = phx_seconds() - t_upload;
  this->UpdateProgress(0.2);

  // The camera.
  vtkCamera* cam = ren->GetActiveCamera();
  phx_camera_desc cd;
  std::memset(&cd, 0, sizeof cd);
  cam->GetPosition(cd.position);
  cam->GetFocalPoint(cd.focal_point);
  cam->GetViewUp(cd.view_up);
  cd.parallel = cam->GetParallelProjection();
  cd.parallel_scale = cam->GetParallelScale();
  cd.view_angle = cam->GetViewAngle();
  if (cam->GetUseHorizontalViewAngle())
  {
    const double a = static_cast<double>(width) / height;
    cd.view_angle = 2.0 *
      vtkMath::DegreesFromRadians(std::atan(std::tan(vtkMath::RadiansFromDegrees(cd.view_angle) / 2) / a));
  }
  const double* wc = cam->GetWindowCenter();
  if ((wc[0] != 0 || wc[1] != 0 || cam->GetUseOffAxisProjection()) && !in->WarnedCamera)
  {
    in->WarnedCamera = true;
    vtkWarningMacro("the camera's window center and off-axis projection are not supported; "
                    "the volume is drawn for a centred projection");
  }
  phx_view view;
  if (phx_view_init(&view, &cd) != PHX_OK)
  {
    popState();
    fail("the camera is degenerate (position at the focal point, or view-up along the view)");
    return;
  }
  double clip[2];
  cam->GetClippingRange(clip);

  // 4. The opaque geometry's depth, the frame(s), the read back and the composite.
  const size_t npx = static_cast<size_t>(width) * height;
  in->Depth.resize(npx);
  in->Image.resize(npx * 4);
  int s = phx_gl_read_depth(phx_gl_scene_gl(in->Scene), err, sizeof err, in->Depth.data(), x0, y0,
    width, height, clip[0], clip[1], cd.parallel);
  phx_gl_scene_desc sd;
  std::memset(&sd, 0, sizeof sd);
  sd.width = width;
  sd.height = height;
  sd.threads = this->NumberOfThreads > 0
    ? this->NumberOfThreads
    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  sd.thickness = this->ThicknessMode == FRAGMENT_EXACT ? PHX_GL_EXACT : PHX_GL_FANS;
  sd.auto_thickness = this->ThicknessMode == AUTO;
  sd.tolerance = this->Tolerance;
  sd.no_keep = this->KeepSegments == KEEP_SEGMENTS_OFF;
  sd.keep_on_build = this->KeepSegments == KEEP_SEGMENTS_ON_MOVE && level == 1;
  sd.tets = this->CellMode == TETRAHEDRA;
  static const phx_sort_mode sorts[] = { PHX_SORT_AUTO, PHX_SORT_NONE, PHX_SORT_CENTROID,
    PHX_SORT_MPVO, PHX_SORT_EXACT };
  sd.sort = sorts[this->SortMode];
  sd.tf_integration = this->TransferFunctionIntegration;
  sd.tf_samples = this->TransferFunctionSamples;
  sd.scene_depth = in->Depth.data();
  sd.region = this->Cropping ? this->CroppingRegionPlanes : nullptr;
  phx_gl_scene_report rep, absorb;
  std::memset(&rep, 0, sizeof rep);
  std::memset(&absorb, 0, sizeof absorb);
  double read_seconds = 0;
  phx_gl* gl = phx_gl_scene_gl(in->Scene);
  if (s == PHX_OK && this->OpticalModel == EMISSION_ABSORPTION)
  {
    // The transmittance for the composite: an unsorted absorption pass of the same view.
    sd.model = PHX_GL_ABSORPTION;
    in->Tau.resize(npx * 4);
    s = phx_gl_scene_render(in->Scene, &absorb, err, sizeof err, &view, &sd);
    if (s == PHX_OK)
    {
      s = phx_gl_read(gl, in->Tau.data(), in->Tau.size(), &absorb.gl);
    }
  }
  this->UpdateProgress(0.3);
  if (s == PHX_OK)
  {
    sd.model = tfm ? PHX_GL_TF
      : this->OpticalModel == EMISSION_ABSORPTION ? PHX_GL_EMISSION
                                                   : PHX_GL_ABSORPTION;
    s = phx_gl_scene_render(in->Scene, &rep, err, sizeof err, &view, &sd);
  }
  this->UpdateProgress(0.8);
  if (s == PHX_OK)
  {
    s = phx_gl_read(gl, in->Image.data(), in->Image.size(), &rep.gl);
    read_seconds = rep.gl.read_seconds + absorb.gl.read_seconds;
  }
  const double t_comp = phx_seconds();
  if (s == PHX_OK)
  {
    // Onto VTK's framebuffer, bound for drawing (the compositor restored its bindings).
    s = phx_gl_composite(gl, err, sizeof err, x0, y0, tfm ? 3 : in->NBands,
      this->OpticalModel == EMISSION_ABSORPTION ? in->Tau.data() : nullptr);
  }
  const double composite_seconds = phx_seconds() - t_comp;
  popState();
  if (s != PHX_OK)
  {
    fail(std::string("rendering failed: ") + (*err ? err : phx_status_string(s)));
    return;
  }

  // 5. The float image and the statistics.
  vtkImageData* img = this->FloatImage;
  img->Initialize();
  img->SetDimensions(width, height, 1);
  vtkNew<vtkFloatArray> main;
  if (tfm)
  {
    ToVTK(main, "Radiance", in->Image, width, height, 0, 3);
    vtkNew<vtkFloatArray> t;
    ToVTK(t, "Transmittance", in->Image, width, height, 3, 1);
    img->GetPointData()->SetScalars(main);
    img->GetPointData()->AddArray(t);
  }
  else if (this->OpticalModel == EMISSION_ABSORPTION)
  {
    ToVTK(main, "Radiance", in->Image, width, height, 0, in->NBands);
    vtkNew<vtkFloatArray> t;
    ToVTK(t, "OpticalDepth", in->Tau, width, height, 0, in->NBands);
    img->GetPointData()->SetScalars(main);
    img->GetPointData()->AddArray(t);
  }
  else
  {
    ToVTK(main, "OpticalDepth", in->Image, width, height, 0, in->NBands);
    img->GetPointData()->SetScalars(main);
  }
  for (int k = 0; k < PHX_CASE_COUNT_; ++k)
  {
    SetStat(stats, phx_case_name(static_cast<phx_case>(k)), static_cast<double>(rep.cases.count[k]));
  }
  SetStat(stats, "cells", static_cast<double>(rep.cells));
  SetStat(stats, "culled_empty", static_cast<double>(rep.cases.culled_empty));
  SetStat(stats, "culled_frustum", static_cast<double>(rep.cases.culled_frustum));
  SetStat(stats, "subpixel_culled", static_cast<double>(rep.cases.subpixel_culled));
  SetStat(stats, "centre_cells", static_cast<double>(rep.cases.centre_cells));
  SetStat(stats, "summed_centres", static_cast<double>(rep.cases.summed_centres));
  SetStat(stats, "sliver_cells", static_cast<double>(rep.cases.sliver_cells));
  SetStat(stats, "sliver_fan_cells", static_cast<double>(rep.cases.sliver_fan_cells));
  SetStat(stats, "behind_eye", static_cast<double>(rep.cases.behind_eye_cells));
  SetStat(stats, "eye_plane_covers", static_cast<double>(rep.cases.eye_plane_covers));
  SetStat(stats, "tie_cells", static_cast<double>(rep.cases.tie_cells));
  SetStat(stats, "tie_covers", static_cast<double>(rep.cases.tie_covers));
  SetStat(stats, "auto_fans_cells", static_cast<double>(rep.cases.auto_fans_cells));
  SetStat(stats, "auto_exact_cells", static_cast<double>(rep.cases.auto_exact_cells));
  SetStat(stats, "auto_tets_cells", static_cast<double>(rep.cases.auto_tets_cells));
  SetStat(stats, "auto_exact_triangles", static_cast<double>(rep.cases.auto_exact_triangles));
  SetStat(stats, "tf_whole_cells", static_cast<double>(rep.tf_whole_cells));
  SetStat(stats, "tf_cut_cells", static_cast<double>(rep.tf_cut_cells));
  {
    // What the frame approximated: once per distinct sentence, not every frame.
    char warning[PHX_GL_WARNING_BYTES];
    phx_gl_scene_warning(warning, sizeof warning, &rep, sd.model);
    if (warning[0] && in->LastWarning != warning)
    {
      vtkWarningMacro(<< warning);
    }
    in->LastWarning = warning;
  }
  SetStat(stats, "fan_fallbacks", static_cast<double>(rep.cases.fan_fallbacks));
  SetStat(stats, "tets_emitted", static_cast<double>(rep.cases.tets_emitted));
  SetStat(stats, "triangles", static_cast<double>(rep.gl.triangles + absorb.gl.triangles));
  SetStat(stats, "fragments", static_cast<double>(rep.gl.fragments + absorb.gl.fragments));
  // 1 when the frame redrew the last frame's order and fans (the camera, the image and
  // the geometry unchanged: a transfer-function edit), 0 when it sorted and classified.
  SetStat(stats, "reused_geometry", rep.reused ? 1.0 : 0.0);
  // 1 when such a frame was composited from the segments the redraw before it kept,
  // without drawing (phx_gl_resolve); kept_segments, the record's fragments.
  SetStat(stats, "resolved_segments", rep.resolved ? 1.0 : 0.0);
  SetStat(stats, "kept_segments", static_cast<double>(rep.gl.kept_segments));
  SetStat(stats, "sort_mode", rep.sorted ? phx_sort_mode_name(rep.sort) : "none");
  SetStat(stats, "layers", static_cast<double>(rep.sort_stats.layers));
  SetStat(stats, "cycles_broken", static_cast<double>(rep.sort_stats.cycles_broken));
  SetStat(stats, "edges", static_cast<double>(rep.sort_stats.edges));
  SetStat(stats, "abuffer_edges", static_cast<double>(rep.sort_stats.abuffer_edges));
  SetStat(stats, "gather_seconds", gather_seconds);
  SetStat(stats, "upload_seconds", upload_seconds + rep.gl.upload_seconds + absorb.gl.upload_seconds);
  SetStat(stats, "sort_seconds", rep.sort_seconds);
  SetStat(stats, "classify_seconds", rep.classify_seconds + absorb.classify_seconds);
  SetStat(stats, "draw_seconds", rep.gl.draw_seconds + absorb.gl.draw_seconds);
  SetStat(stats, "read_seconds", read_seconds);
  SetStat(stats, "composite_seconds", composite_seconds);
  const double total = phx_seconds() - t_start;
  SetStat(stats, "total_seconds", total);
  SetStat(stats, "level_of_detail", level);
  SetStat(stats, "allocated_render_time", allocated);
  if (!rep.reused)
  {
    // What a frame of this level costs when the camera moves (a redraw costs less).
    in->LevelSeconds[level] = std::max(total - gather_seconds - blocks_seconds, 1e-9);
  }
  finish();
}

void vtkOpenGLProjectedHexahedraMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Compositor: "
     << (this->Internals->Scene ? phx_gl_renderer(phx_gl_scene_gl(this->Internals->Scene))
                                : "(not created)")
     << "\n";
}
