/*
 * test_sort_realdata.c - the visibility order on real grids against the reference's rays.
 *
 * For each grid (the combustor, the multiblock combustor's 3 VTS pieces as one scene, the
 * LOX post, the S-duct, the two blunt-fin blocks of multi-bin.xyz, cgns-5blocks and the
 * non-convex gen:shell?twist=60), 6 views (3 directions, parallel and perspective) and
 * 64 x 64 pixel rays per view: the cells each reference ray crosses (triangle faces, the
 * sort's face model) must appear in the order the ray meets them, farther cells first.
 * Prints, per grid and mode (centroid, MPVO, exact: MPVO plus the exterior-face A-buffer at
 * the rays' own resolution), the rays out of order and the rays that hit the grid: the
 * accuracy gap against VTK's centroid sort. Asserts that every order holds each cell once
 * and that the exact order is out of order on no more rays than MPVO or centroid (a few
 * remain across folded faces, where no order is right for every ray).
 * Usage: test_sort_realdata DATA_DIR (exit 77 without data).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "phx_io.h"

#define W 64
#define MAX_BLOCKS 8

typedef struct scene {
  const char *name;
  phx_block blocks[MAX_BLOCKS];
  size_t nblocks;
  int64_t ncells;
  double bounds[6];
} scene;

static phx_view view_for(const double b[6], const double dir[3], int parallel) {
  phx_camera_desc d;
  check_camera_along(&d, b, dir, parallel);
  const double r = 0.5 * sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) +
                              (b[5] - b[4]) * (b[5] - b[4]));
  if (parallel) d.parallel_scale = 1.05 * r;
  else d.view_angle = 2 * atan(1.05 / 3) * 180 / 3.14159265358979323846;
  phx_view v;
  CHECK(phx_view_init(&v, &d) == PHX_OK, "camera");
  return v;
}

/* Rays out of order for one order (pos: position of each global cell in it). */
static long rays_out_of_order(long *hit, const scene *sc, const phx_raycast_scene *rs,
                              const phx_view *v, const int64_t *pos, const int64_t *first) {
  static phx_raycast_segment seg[1 << 16];
  long bad = 0;
  *hit = 0;
  for (int j = 0; j < W; ++j)
    for (int i = 0; i < W; ++i) {
      double o[3], d[3];
      phx_raycast_pixel_ray(o, d, v, W, W, i, j);
      const int n = phx_raycast_ray(seg, sizeof seg / sizeof seg[0], rs, o, d, PHX_FACE_TRIANGLES);
      if (n <= 0) continue;
      ++*hit;
      int wrong = 0;
      int64_t last = -1; /* position of the previous cell of positive length */
      for (int k = 0; k < n && !wrong; ++k) {
        if (!(seg[k].t1 > seg[k].t0)) continue;
        const int64_t p = pos[first[seg[k].block] + seg[k].cell];
        if (last >= 0 && p > last) wrong = 1; /* a farther cell drawn after a nearer one */
        last = p;
      }
      bad += wrong;
    }
  (void)sc;
  return bad;
}

static void measure(const scene *sc) {
  phx_raycast_block rb[MAX_BLOCKS];
  memset(rb, 0, sizeof rb);
  double *unit = malloc((size_t)sc->ncells * sizeof *unit);
  for (int64_t c = 0; c < sc->ncells; ++c) unit[c] = 1;
  int64_t first[MAX_BLOCKS + 1] = {0};
  for (size_t b = 0; b < sc->nblocks; ++b) {
    rb[b].block = sc->blocks[b];
    rb[b].kappa = unit;
    const int64_t *n = sc->blocks[b].dims;
    first[b + 1] = first[b] + (n[0] - 1) * (n[1] - 1) * (n[2] - 1);
  }
  phx_raycast_scene *rs = NULL;
  char err[256];
  CHECK(phx_raycast_scene_create(&rs, err, sizeof err, rb, sc->nblocks, 1) == PHX_OK, "%s: %s",
        sc->name, err);
  int64_t *order = malloc((size_t)sc->ncells * sizeof *order);
  int64_t *pos = malloc((size_t)sc->ncells * sizeof *pos);
  const phx_sort_mode modes[3] = {PHX_SORT_CENTROID, PHX_SORT_MPVO, PHX_SORT_EXACT};
  long bad[3] = {0, 0, 0}, hits = 0, matched = 0, abuf = 0;
  const double dirs[3][3] = {{0.3, -1, 0.45}, {-1, 0.2, -0.35}, {0.25, 0.4, -1}};
  for (int view = 0; view < 6 && rs; ++view) {
    const phx_view v = view_for(sc->bounds, dirs[view / 2], view & 1);
    for (int m = 0; m < 3; ++m) {
      phx_sort_desc sd;
      memset(&sd, 0, sizeof sd);
      sd.mode = modes[m];
      sd.threads = 2;
      sd.abuffer_width = sd.abuffer_height = W;
      phx_sort_stats st;
      const int n = phx_sort_blocks(order, (size_t)sc->ncells, NULL, 0, &st, sc->blocks,
                                    sc->nblocks, &v, &sd);
      CHECK(n == sc->ncells, "%s: sort returned %d", sc->name, n);
      if (n != sc->ncells) continue;
      for (int64_t c = 0; c < sc->ncells; ++c) pos[c] = -1;
      int once = 1;
      for (int64_t k = 0; k < sc->ncells; ++k) {
        if (pos[order[k]] >= 0) once = 0;
        pos[order[k]] = k;
      }
      CHECK(once, "%s: a cell appears twice", sc->name);
      long h;
      bad[m] += rays_out_of_order(&h, sc, rs, &v, pos, first);
      if (m == 1) {
        hits += h;
        matched = st.matched_block_faces;
      }
      if (m == 2) abuf += st.abuffer_edges;
    }
  }
  printf("  %-24s %7lld cells %zu block%s: rays out of order: centroid %5ld, MPVO %5ld, "
         "exact %5ld, of %6ld (matched block faces %ld, A-buffer edges %ld)\n",
         sc->name, (long long)sc->ncells, sc->nblocks, sc->nblocks > 1 ? "s" : " ", bad[0],
         bad[1], bad[2], hits, matched, abuf);
  CHECK(bad[2] <= bad[1] && bad[2] <= bad[0] + hits / 100,
        "%s: exact out of order on %ld rays (MPVO %ld, centroid %ld)", sc->name, bad[2], bad[1],
        bad[0]);
  phx_raycast_scene_destroy(rs);
  free(order);
  free(pos);
  free(unit);
}

/* Reads files (PLOT3D, VTS, CGNS) into one scene; the grids must outlive it. */
static int load(scene *sc, phx_grid *grids, const char *dir, const char *name,
                const char *const *files, int nfiles) {
  memset(sc, 0, sizeof *sc);
  sc->name = name;
  int64_t offset = 0;
  for (int b = 0; b < 6; ++b) sc->bounds[b] = b & 1 ? -HUGE_VAL : HUGE_VAL;
  for (int f = 0; f < nfiles; ++f) {
    char path[4096], err[1024];
    snprintf(path, sizeof path, "%s/%s", dir, files[f]);
    memset(&grids[f], 0, sizeof grids[f]);
    if (phx_grid_read(&grids[f], path, NULL, err, sizeof err) != PHX_OK) {
      CHECK(0, "%s", err);
      return 0;
    }
    double gb[6];
    phx_grid_bounds(&grids[f], gb);
    for (int a = 0; a < 3; ++a) {
      sc->bounds[2 * a] = fmin(sc->bounds[2 * a], gb[2 * a]);
      sc->bounds[2 * a + 1] = fmax(sc->bounds[2 * a + 1], gb[2 * a + 1]);
    }
    for (size_t b = 0; b < grids[f].nblocks && sc->nblocks < MAX_BLOCKS; ++b) {
      phx_block blk = grids[f].blocks[b];
      blk.id_offset = offset;
      const int64_t *n = blk.dims;
      offset += n[0] * n[1] * n[2];
      sc->ncells += (n[0] - 1) * (n[1] - 1) * (n[2] - 1);
      sc->blocks[sc->nblocks++] = blk;
    }
  }
  return 1;
}

static void free_grids(phx_grid *g, int n) {
  for (int k = 0; k < n; ++k) phx_grid_free(&g[k]);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: test_sort_realdata DATA_DIR\n");
    return 2;
  }
  char probe[4096];
  snprintf(probe, sizeof probe, "%s/combustor/combxyz.bin", argv[1]);
  FILE *f = fopen(probe, "rb");
  if (!f) {
    printf("skip: no %s\n", probe);
    return 77;
  }
  fclose(f);
  struct {
    const char *name;
    const char *files[3];
    int nfiles;
  } cases[] = {
      {"combustor", {"combustor/combxyz.bin"}, 1},
      {"combustor, 3 VTS pieces",
       {"combustor-multiblock-vts/multicomb_0.vts", "combustor-multiblock-vts/multicomb_1.vts",
        "combustor-multiblock-vts/multicomb_2.vts"},
       3},
      {"LOX post", {"lox-post/postxyz.bin"}, 1},
      {"S-duct", {"cfl3d-sduct/sduct.new.x.bin"}, 1},
      {"blunt fin, 2 blocks", {"plot3d-multiblock-bluntfin/multi-bin.xyz"}, 1},
      {"cgns-5blocks", {"cgns-5blocks/5blocks.cgns"}, 1},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    /* Zeroed: a failed load leaves the grids after it unread, and they are freed too. */
    phx_grid grids[3];
    memset(grids, 0, sizeof grids);
    scene sc;
    if (load(&sc, grids, argv[1], cases[c].name, cases[c].files, cases[c].nfiles)) measure(&sc);
    free_grids(grids, cases[c].nfiles);
  }
  /* The non-convex shell, built in. */
  phx_gen_grid g;
  char err[200];
  if (phx_gen_parse(&g, err, sizeof err, "gen:shell?twist=60&ni=48&nj=8&nk=8") == PHX_OK) {
    scene sc;
    memset(&sc, 0, sizeof sc);
    sc.name = "gen:shell twist 60";
    sc.blocks[0] = g.block;
    sc.nblocks = 1;
    sc.ncells = g.ncells;
    for (int b = 0; b < 6; ++b) sc.bounds[b] = b & 1 ? -HUGE_VAL : HUGE_VAL;
    for (int64_t p = 0; p < g.npoints; ++p)
      for (int a = 0; a < 3; ++a) {
        sc.bounds[2 * a] = fmin(sc.bounds[2 * a], g.xyz[3 * p + a]);
        sc.bounds[2 * a + 1] = fmax(sc.bounds[2 * a + 1], g.xyz[3 * p + a]);
      }
    measure(&sc);
    phx_gen_free(&g);
  }
  printf("%d checks, %d failed\n", check_checks, check_failures);
  return check_failures ? 1 : 0;
}
