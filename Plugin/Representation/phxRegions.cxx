#include "phxRegions.h"

#include "vtkCommunicator.h"
#include "vtkCompositeDataIterator.h"
#include "vtkCompositeDataSet.h"
#include "vtkMultiBlockDataSet.h"
#include "vtkMultiProcessController.h"
#include "vtkPoints.h"
#include "vtkStructuredGrid.h"
#include "vtkTimerLog.h"

#include "phx.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <vector>

namespace phxregions
{
namespace
{
// Cells a tile side: the halo is sent per tile, as the range of the tile's cells that meet
// a region, so a rank holds at most those ranges' slack beyond the cells that meet it.
const int TILE = 8;
// Cell centres sampled per rank for the kd-tree: the shares are balanced to about
// 1 / sqrt of this.
const double SAMPLES_PER_RANK = 4096;

void Leaves(vtkDataObject* d, std::vector<vtkStructuredGrid*>& out)
{
  auto take = [&](vtkDataObject* o) {
    auto g = vtkStructuredGrid::SafeDownCast(o);
    int dims[3];
    if (g && g->GetNumberOfPoints() > 0)
    {
      g->GetDimensions(dims);
      if (dims[0] > 1 && dims[1] > 1 && dims[2] > 1)
      {
        out.push_back(g);
      }
    }
  };
  if (auto cd = vtkCompositeDataSet::SafeDownCast(d))
  {
    vtkSmartPointer<vtkCompositeDataIterator> it;
    it.TakeReference(cd->NewIterator());
    for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem())
    {
      take(it->GetCurrentDataObject());
    }
  }
  else if (d)
  {
    take(d);
  }
}

// The point id of corner v (0..7, i fastest) of cell (i, j, k) of a grid of dims points.
vtkIdType CornerId(const int dims[3], int i, int j, int k, int v)
{
  return (i + (v & 1)) +
    dims[0] * ((j + (v >> 1 & 1)) + static_cast<vtkIdType>(dims[1]) * (k + (v >> 2)));
}

// The centre (mean of the 8 corners) of cell (i, j, k) of a grid of dims points.
void Centre(vtkPoints* pts, const int dims[3], int i, int j, int k, double c[3])
{
  c[0] = c[1] = c[2] = 0;
  for (int v = 0; v < 8; ++v)
  {
    double p[3];
    pts->GetPoint(CornerId(dims, i, j, k, v), p);
    for (int a = 0; a < 3; ++a)
    {
      c[a] += 0.125 * p[a];
    }
  }
}

// [lo, hi) on each side, except a side at infinity (the grid's bounds), which is closed.
bool Holds(const double box[6], const double p[3])
{
  for (int a = 0; a < 3; ++a)
  {
    if (!(p[a] >= box[2 * a] && (p[a] < box[2 * a + 1] || std::isinf(box[2 * a + 1]))))
    {
      return false;
    }
  }
  return true;
}

// The tiles of one grid: their cell ranges and the bounds of their points.
struct Tiles
{
  int n[3];                 // tiles per axis
  int cells[3];             // cells per axis
  std::vector<double> box;  // 6 per tile, i fastest
};

Tiles MakeTiles(vtkStructuredGrid* g)
{
  Tiles t;
  int dims[3];
  g->GetDimensions(dims);
  for (int a = 0; a < 3; ++a)
  {
    t.cells[a] = dims[a] - 1;
    t.n[a] = (t.cells[a] + TILE - 1) / TILE;
  }
  const double inf = std::numeric_limits<double>::infinity();
  t.box.assign(static_cast<size_t>(6) * t.n[0] * t.n[1] * t.n[2], inf);
  for (size_t b = 0; b < t.box.size(); b += 2)
  {
    t.box[b + 1] = -inf;
  }
  vtkPoints* pts = g->GetPoints();
  // A point on a tile's boundary belongs to the tiles on both sides.
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i)
      {
        double p[3];
        pts->GetPoint(i + dims[0] * (j + static_cast<vtkIdType>(dims[1]) * k), p);
        const int ijk[3] = { i, j, k };
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a)
        {
          hi[a] = std::min(ijk[a] / TILE, t.n[a] - 1);
          lo[a] = ijk[a] % TILE == 0 && ijk[a] > 0 ? ijk[a] / TILE - 1 : hi[a];
        }
        for (int tk = lo[2]; tk <= hi[2]; ++tk)
          for (int tj = lo[1]; tj <= hi[1]; ++tj)
            for (int ti = lo[0]; ti <= hi[0]; ++ti)
            {
              double* b = &t.box[6 * (ti + t.n[0] * (tj + static_cast<size_t>(t.n[1]) * tk))];
              for (int a = 0; a < 3; ++a)
              {
                b[2 * a] = std::min(b[2 * a], p[a]);
                b[2 * a + 1] = std::max(b[2 * a + 1], p[a]);
              }
            }
      }
  return t;
}

bool Meets(const double* a, const double* b)
{
  for (int k = 0; k < 3; ++k)
  {
    if (a[2 * k + 1] < b[2 * k] || b[2 * k + 1] < a[2 * k])
    {
      return false;
    }
  }
  return true;
}

// The sub-grid of g's cells [lo, hi) (cell indices from the extent's start).
vtkSmartPointer<vtkStructuredGrid> SubGrid(vtkStructuredGrid* g, const int lo[3], const int hi[3])
{
  int ext[6], crop[6];
  g->GetExtent(ext);
  for (int a = 0; a < 3; ++a)
  {
    crop[2 * a] = ext[2 * a] + lo[a];
    crop[2 * a + 1] = ext[2 * a] + hi[a];
  }
  auto sub = vtkSmartPointer<vtkStructuredGrid>::New();
  sub->ShallowCopy(g);
  if (!std::equal(crop, crop + 6, ext))
  {
    sub->Crop(crop);
  }
  return sub;
}

// The cells of g that meet box, as sub-grids: in each tile whose points' box meets it, the
// cell range spanning the cells whose own points' box meets it; tiles next to each other
// along i with the same j and k ranges are sent as one.
void AddCells(vtkStructuredGrid* g, const Tiles& t, const double box[6], vtkMultiBlockDataSet* out)
{
  int dims[3];
  g->GetDimensions(dims);
  vtkPoints* pts = g->GetPoints();
  const double inf = std::numeric_limits<double>::infinity();
  for (int tk = 0; tk < t.n[2]; ++tk)
    for (int tj = 0; tj < t.n[1]; ++tj)
    {
      int run_lo[3] = { 0, 0, 0 }, run_hi[3] = { -1, -1, -1 }; // the pending run (none)
      auto flush = [&]() {
        if (run_hi[0] >= 0)
        {
          out->SetBlock(out->GetNumberOfBlocks(), SubGrid(g, run_lo, run_hi));
        }
        run_hi[0] = -1;
      };
      for (int ti = 0; ti < t.n[0]; ++ti)
      {
        if (!Meets(&t.box[6 * (ti + t.n[0] * (tj + static_cast<size_t>(t.n[1]) * tk))], box))
        {
          flush();
          continue;
        }
        const int tile[3] = { ti, tj, tk };
        int lo[3] = { INT_MAX, INT_MAX, INT_MAX }, hi[3] = { -1, -1, -1 };
        int c0[3], c1[3];
        for (int a = 0; a < 3; ++a)
        {
          c0[a] = tile[a] * TILE;
          c1[a] = std::min(c0[a] + TILE, t.cells[a]);
        }
        for (int k = c0[2]; k < c1[2]; ++k)
          for (int j = c0[1]; j < c1[1]; ++j)
            for (int i = c0[0]; i < c1[0]; ++i)
            {
              double b[6] = { inf, -inf, inf, -inf, inf, -inf };
              for (int v = 0; v < 8; ++v)
              {
                double p[3];
                pts->GetPoint(CornerId(dims, i, j, k, v), p);
                for (int a = 0; a < 3; ++a)
                {
                  b[2 * a] = std::min(b[2 * a], p[a]);
                  b[2 * a + 1] = std::max(b[2 * a + 1], p[a]);
                }
              }
              if (Meets(b, box))
              {
                const int ijk[3] = { i, j, k };
                for (int a = 0; a < 3; ++a)
                {
                  lo[a] = std::min(lo[a], ijk[a]);
                  hi[a] = std::max(hi[a], ijk[a] + 1);
                }
              }
            }
        if (hi[0] < 0)
        {
          flush();
          continue;
        }
        const bool extends = run_hi[0] == lo[0] && run_lo[1] == lo[1] && run_hi[1] == hi[1] &&
          run_lo[2] == lo[2] && run_hi[2] == hi[2];
        if (extends)
        {
          run_hi[0] = hi[0];
        }
        else
        {
          flush();
          std::copy(lo, lo + 3, run_lo);
          std::copy(hi, hi + 3, run_hi);
        }
      }
      flush();
    }
}
} // namespace

bool Redistribute(vtkDataObject* pieces, vtkMultiProcessController* c, Result& out)
{
  const int n = c->GetNumberOfProcesses(), rank = c->GetLocalProcessId();
  std::vector<vtkStructuredGrid*> grids;
  Leaves(pieces, grids);
  // The cells and the bounds of all ranks.
  double mine[7] = { 0, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL };
  for (vtkStructuredGrid* g : grids)
  {
    mine[0] += static_cast<double>(g->GetNumberOfCells());
    double b[6];
    g->GetPoints()->GetBounds(b);
    for (int a = 0; a < 3; ++a)
    {
      mine[1 + 2 * a] = std::max(mine[1 + 2 * a], -b[2 * a]); // minima as negated maxima
      mine[2 + 2 * a] = std::max(mine[2 + 2 * a], b[2 * a + 1]);
    }
  }
  double total = 0, all[6];
  c->AllReduce(mine, &total, 1, vtkCommunicator::SUM_OP);
  c->AllReduce(mine + 1, all, 6, vtkCommunicator::MAX_OP);
  // Timed from here: the first reduction waits for the slowest rank's pipeline.
  const double start = vtkTimerLog::GetUniversalTime();
  double root[6];
  for (int a = 0; a < 3; ++a)
  {
    root[2 * a] = -all[2 * a];
    root[2 * a + 1] = all[2 * a + 1];
  }
  bool flat = !(total > 0);
  for (int a = 0; a < 3 && !flat; ++a)
  {
    flat = !(root[2 * a] < root[2 * a + 1]) || !std::isfinite(root[2 * a]) ||
      !std::isfinite(root[2 * a + 1]);
  }
  if (flat)
  {
    return false;
  }
  // A sample of the cell centres, every stride-th cell of every rank, gathered everywhere
  // in rank order: every rank builds the same tree from it.
  const long long stride =
    std::max(1LL, static_cast<long long>(std::ceil(total / (SAMPLES_PER_RANK * n))));
  std::vector<double> sample;
  long long at = 0;
  for (vtkStructuredGrid* g : grids)
  {
    int dims[3];
    g->GetDimensions(dims);
    const long long cells = g->GetNumberOfCells();
    for (long long id = (stride - at % stride) % stride; id < cells; id += stride)
    {
      const int i = static_cast<int>(id % (dims[0] - 1));
      const int j = static_cast<int>(id / (dims[0] - 1) % (dims[1] - 1));
      const int k = static_cast<int>(id / (static_cast<long long>(dims[0] - 1) * (dims[1] - 1)));
      double p[3];
      Centre(g->GetPoints(), dims, i, j, k, p);
      sample.insert(sample.end(), p, p + 3);
    }
    at += cells;
  }
  vtkIdType count = static_cast<vtkIdType>(sample.size());
  std::vector<vtkIdType> counts(n), offsets(n);
  c->AllGather(&count, counts.data(), 1);
  vtkIdType sum = 0;
  for (int r = 0; r < n; ++r)
  {
    offsets[r] = sum;
    sum += counts[r];
  }
  std::vector<double> gathered(static_cast<size_t>(sum) + 1);
  c->AllGatherV(sample.data(), gathered.data(), count, counts.data(), offsets.data());
  std::vector<double> boxes(static_cast<size_t>(6) * n);
  if (phx_kd_regions(boxes.data(), gathered.data(), static_cast<size_t>(sum / 3), n, root) !=
    PHX_OK)
  {
    return false;
  }
  std::copy(&boxes[6 * rank], &boxes[6 * rank] + 6, out.Region);
  // The sides on the grid's bounds open: a fan of a cell at the silhouette may reach a
  // little past the points' bounds, and no other region would take that part.
  std::vector<double> crops(boxes);
  for (int r = 0; r < n; ++r)
  {
    for (int a = 0; a < 6; ++a)
    {
      if (crops[6 * r + a] == root[a])
      {
        crops[6 * r + a] = a % 2 ? HUGE_VAL : -HUGE_VAL;
      }
    }
  }
  std::copy(&crops[6 * rank], &crops[6 * rank] + 6, out.Crop);
  // The halo: to each rank, the runs of this rank's tiles that meet its region; one
  // collective gather per receiving rank.
  std::vector<Tiles> tiles;
  for (vtkStructuredGrid* g : grids)
  {
    tiles.push_back(MakeTiles(g));
  }
  out.Cells = vtkSmartPointer<vtkMultiBlockDataSet>::New();
  for (int r = 0; r < n; ++r)
  {
    auto send = vtkSmartPointer<vtkMultiBlockDataSet>::New();
    for (size_t b = 0; b < grids.size(); ++b)
    {
      AddCells(grids[b], tiles[b], &boxes[6 * r], send);
    }
    std::vector<vtkSmartPointer<vtkDataObject>> received;
    c->Gather(send, received, r);
    if (r != rank)
    {
      continue;
    }
    for (auto& d : received)
    {
      std::vector<vtkStructuredGrid*> got;
      Leaves(d, got);
      for (vtkStructuredGrid* g : got)
      {
        out.Cells->SetBlock(out.Cells->GetNumberOfBlocks(), g);
      }
    }
  }
  // What this rank holds: its share (the cells whose centre lies in its region) and the
  // halo.
  out.Held = out.Share = 0;
  std::vector<vtkStructuredGrid*> held;
  Leaves(out.Cells, held);
  for (vtkStructuredGrid* g : held)
  {
    int dims[3];
    g->GetDimensions(dims);
    out.Held += g->GetNumberOfCells();
    for (int k = 0; k + 1 < dims[2]; ++k)
      for (int j = 0; j + 1 < dims[1]; ++j)
        for (int i = 0; i + 1 < dims[0]; ++i)
        {
          double p[3];
          Centre(g->GetPoints(), dims, i, j, k, p);
          out.Share += Holds(out.Crop, p);
        }
  }
  out.Blocks = static_cast<long long>(held.size());
  out.Seconds = vtkTimerLog::GetUniversalTime() - start;
  return true;
}
}
