/*
 * test_realdata.c - the core's properties on every cell of real grids (shared/data):
 *  - office (axis-aligned, so every view along an axis or a body diagonal is degenerate):
 *    every cell drawn as fans with exact thickness, in parallel and perspective views;
 *  - combustor, blunt fin (degenerate wedges), LOX post, S-duct (axis collapse): every
 *    accepted cell tiles its silhouette, the counts add up, degenerate cells are counted
 *    and get tets, and the batch path agrees with the per-cell path.
 * Usage: test_realdata DATA_DIR. Exit 0 on success, 1 on failure, 77 (skip) without data.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "phx_io.h"


static int read_grid(phx_grid *g, const char *dir, const char *file, const char *q) {
  char path[4096], qpath[4096], err[1024];
  snprintf(path, sizeof path, "%s/%s", dir, file);
  if (q) snprintf(qpath, sizeof qpath, "%s/%s", dir, q);
  memset(g, 0, sizeof *g);
  const int s = phx_grid_read(g, path, q ? qpath : NULL, err, sizeof err);
  CHECK(s == PHX_OK, "%s", err);
  return s == PHX_OK;
}

/* A camera looking along dir at the grid's centre, from 3 radii away. */
static phx_view view_for(const double b[6], const double dir[3], int parallel) {
  phx_camera_desc d;
  check_camera_along(&d, b, dir, parallel);
  phx_view v;
  CHECK(phx_view_init(&v, &d) == PHX_OK, "camera");
  return v;
}

typedef struct sweep {
  long cells, fans, fallback, degenerate, bad_tiling, bad_thickness, bad_finite;
  double worst_thick, worst_volume;
} sweep;

static void check_grid(sweep *s, const phx_grid *g, const phx_view *view, int planar,
                       phx_rng *rng) {
  for (size_t b = 0; b < g->nblocks; ++b) {
    const phx_block *blk = &g->blocks[b];
    for (int64_t k = 0; k + 1 < blk->dims[2]; ++k)
      for (int64_t j = 0; j + 1 < blk->dims[1]; ++j)
        for (int64_t i = 0; i + 1 < blk->dims[0]; ++i) {
          double xyz[8][3], p[8][3];
          int64_t ids[8];
          phx_block_cell(xyz, ids, blk, i, j, k);
          ++s->cells;
          if (phx_view_project(&p[0][0], view, &xyz[0][0], 8, 3)) {
            ++s->degenerate;
            continue;
          }
          check_result r;
          check_cell(&r, (const double(*)[3])p, ids, view, planar, 8, rng);
          if (r.kase == PHX_CASE_DEGENERATE) ++s->degenerate;
          if (!r.drawn) {
            ++s->fallback;
            uint8_t tets[PHX_MAX_TETS][4];
            const int nt = phx_split_tets(tets, (const double(*)[3])xyz, ids);
            CHECK(nt > 0, "block %zu cell (%lld,%lld,%lld): fallback without tets", b,
                  (long long)i, (long long)j, (long long)k);
            continue;
          }
          ++s->fans;
          s->bad_tiling += !r.tiling_ok;
          s->bad_finite += !r.finite;
          if (planar) {
            s->bad_thickness += r.thick_err > 1e-9;
            if (r.thick_err > s->worst_thick) s->worst_thick = r.thick_err;
            if (r.volume_rel_err > s->worst_volume) s->worst_volume = r.volume_rel_err;
          }
        }
  }
}

static void test_office(const char *dir) {
  phx_grid g;
  if (!read_grid(&g, dir, "office-vtk/office.binary.vtk", NULL)) return;
  double b[6];
  phx_grid_bounds(&g, b);
  phx_rng rng;
  phx_rng_seed(&rng, 7);
  static const double dirs[][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0},
                                   {0, 0, 1}, {0, 0, -1}, {1, 1, 1}, {-1, -1, -1},
                                   {1, -1, 1}, {-1, 1, -1}};
  for (size_t d = 0; d < sizeof dirs / sizeof dirs[0]; ++d)
    for (int par = 1; par >= 0; --par) {
      const phx_view v = view_for(b, dirs[d], par);
      sweep s;
      memset(&s, 0, sizeof s);
      check_grid(&s, &g, &v, 1, &rng);
      printf("office along (%g,%g,%g) %-11s: %ld cells, %ld fans, %ld to tets, worst "
             "thickness %.2e, volume %.2e\n",
             dirs[d][0], dirs[d][1], dirs[d][2], par ? "parallel" : "perspective", s.cells,
             s.fans, s.fallback, s.worst_thick, s.worst_volume);
      CHECK(s.cells == 7220 && s.fans == s.cells, "office: every box is drawn as fans (%ld/%ld)",
            s.fans, s.cells);
      CHECK(s.bad_tiling == 0 && s.bad_finite == 0 && s.bad_thickness == 0,
            "office: %ld bad tilings, %ld non-finite, %ld wrong-thickness cells", s.bad_tiling,
            s.bad_finite, s.bad_thickness);
    }
  phx_grid_free(&g);
}

static void test_curvilinear(const char *dir, const char *name, const char *file,
                             const char *q, long want_cells, long want_degenerate) {
  phx_grid g;
  if (!read_grid(&g, dir, file, q)) return;
  double b[6];
  phx_grid_bounds(&g, b);
  phx_rng rng;
  phx_rng_seed(&rng, 9);
  static const double dirs[][3] = {{0, 0, -1}, {1, 0, 0}, {0.3, -0.5, -1}, {1, 1, 1}};
  for (size_t d = 0; d < sizeof dirs / sizeof dirs[0]; ++d) {
    const phx_view v = view_for(b, dirs[d], d & 1);
    sweep s;
    memset(&s, 0, sizeof s);
    check_grid(&s, &g, &v, 0, &rng);
    printf("%-10s along (%g,%g,%g): %ld cells, %ld fans, %ld to tets (%ld degenerate)\n", name,
           dirs[d][0], dirs[d][1], dirs[d][2], s.cells, s.fans, s.fallback, s.degenerate);
    CHECK(s.cells == want_cells, "%s: %ld cells, want %ld", name, s.cells, want_cells);
    CHECK(s.degenerate == want_degenerate, "%s: %ld degenerate, want %ld", name, s.degenerate,
          want_degenerate);
    CHECK(s.bad_tiling == 0 && s.bad_finite == 0, "%s: %ld bad tilings, %ld non-finite", name,
          s.bad_tiling, s.bad_finite);
    /* The batch path (what phx stats and the renderer run) counts the same. */
    phx_stats st;
    memset(&st, 0, sizeof st);
    const phx_batch_desc bd = {.threads = 2, .emit = 1};
    for (size_t k = 0; k < g.nblocks; ++k)
      CHECK(phx_classify_block(&st, &g.blocks[k], &v, &bd) == PHX_OK, "batch");
    CHECK((long)phx_stats_total(&st) == want_cells &&
              (long)st.count[PHX_CASE_DEGENERATE] == want_degenerate &&
              (long)(st.count[PHX_CASE_DEGENERATE] + st.count[PHX_CASE_NONCONVEX] +
                     st.count[PHX_CASE_UNCLASSIFIED] + st.fan_fallbacks) == s.fallback,
          "%s: batch counts differ", name);
  }
  phx_grid_free(&g);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: test_realdata DATA_DIR\n");
    return 2;
  }
  char probe[4096];
  snprintf(probe, sizeof probe, "%s/README.md", argv[1]);
  FILE *f = fopen(probe, "r");
  if (!f) {
    printf("SKIP: no data directory %s (code 77)\n", argv[1]);
    return 77;
  }
  fclose(f);
  test_office(argv[1]);
  test_curvilinear(argv[1], "combustor", "combustor/combxyz.bin", "combustor/combq.bin", 43008, 0);
  test_curvilinear(argv[1], "blunt fin", "blunt-fin/bluntfinxyz.bin", "blunt-fin/bluntfinq.bin",
                   37479, 39);
  test_curvilinear(argv[1], "LOX post", "lox-post/postxyz.bin", "lox-post/postq.bin", 102675, 0);
  test_curvilinear(argv[1], "S-duct", "cfl3d-sduct/sduct.new.x.bin", NULL, 87600, 2280);
  printf("%d checks, %d failed\n", check_checks, check_failures);
  return check_failures ? 1 : 0;
}
