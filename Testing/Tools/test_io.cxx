// test_io: phx_vtkio's readers against the real files of shared/data (figures from its
// README.md) and against bad inputs written to a temporary directory under /tmp.
// Usage: test_io DATA_DIR. Exit 0 on success, 1 on failure, 77 (skip) without the data.
#include "phx_io.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace {

int g_checks = 0, g_failures = 0;

// Stays on in every build type, unlike assert.
#define CHECK(cond)                                                                                \
  do {                                                                                             \
    ++g_checks;                                                                                    \
    if (!(cond)) {                                                                                 \
      ++g_failures;                                                                                \
      std::printf("%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);                         \
      std::fflush(stdout);                                                                         \
    }                                                                                              \
  } while (0)

std::string g_data, g_tmp;

bool Exists(const std::string &p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0;
}

// Reads with stderr redirected into a file, and reports how many bytes VTK (or anything
// else) wrote there: the reader must stay silent.
int ReadQuiet(phx_grid *g, const std::string &path, const char *q, char *err, size_t errlen,
              long *stderrBytes) {
  std::string capture = g_tmp + "/stderr.txt";
  std::fflush(stderr);
  int saved = dup(2);
  int fd = open(capture.c_str(), O_CREAT | O_TRUNC | O_WRONLY, 0600);
  dup2(fd, 2);
  int status = phx_grid_read(g, path.c_str(), q, err, errlen);
  std::fflush(stderr);
  dup2(saved, 2);
  close(saved);
  struct stat st;
  fstat(fd, &st);
  close(fd);
  *stderrBytes = static_cast<long>(st.st_size);
  if (st.st_size > 0) {
    std::printf("  unexpected stderr output while reading %s:\n", path.c_str());
    FILE *fp = std::fopen(capture.c_str(), "r");
    char line[512];
    for (int i = 0; fp && i < 5 && std::fgets(line, sizeof(line), fp); ++i) {
      std::printf("    %s", line);
    }
    if (fp) {
      std::fclose(fp);
    }
  }
  unlink(capture.c_str());
  return status;
}

// The data arrays of any grid that read: one list per block, well-formed entries, each
// found again by name and association.
void CheckArrayInvariants(const phx_grid &g) {
  CHECK(g.arrays != nullptr && g.narrays != nullptr);
  if (!g.arrays || !g.narrays) {
    return;
  }
  for (size_t b = 0; b < g.nblocks; ++b) {
    CHECK((g.narrays[b] == 0) == (g.arrays[b] == nullptr));
    for (size_t i = 0; i < g.narrays[b]; ++i) {
      const phx_grid_array &a = g.arrays[b][i];
      CHECK(a.name != nullptr && a.name[0] != '\0');
      CHECK(a.association == PHX_POINT_DATA || a.association == PHX_CELL_DATA);
      CHECK(a.components >= 1);
      CHECK(a.values != nullptr);
      const phx_grid_array *f = phx_grid_find_array(&g, b, a.name, a.association);
      CHECK(f != nullptr && std::strcmp(f->name, a.name) == 0 && f->association == a.association);
      CHECK(phx_grid_find_array(&g, b, a.name, PHX_ANY_DATA) != nullptr);
    }
  }
}

// Min and max of component c (finite values only) of the array `name` of `association`
// over every block that has it; returns the number of blocks that have it.
size_t ArrayRange(const phx_grid &g, const char *name, int association, int c, double *lo,
                  double *hi, int *components) {
  size_t found = 0;
  *lo = HUGE_VAL;
  *hi = -HUGE_VAL;
  *components = 0;
  for (size_t b = 0; b < g.nblocks; ++b) {
    const phx_grid_array *a = phx_grid_find_array(&g, b, name, association);
    if (!a) {
      continue;
    }
    ++found;
    const phx_block &blk = g.blocks[b];
    const int64_t tuples = association == PHX_POINT_DATA
                               ? blk.dims[0] * blk.dims[1] * blk.dims[2]
                               : (blk.dims[0] - 1) * (blk.dims[1] - 1) * (blk.dims[2] - 1);
    *components = a->components;
    for (int64_t t = 0; c < a->components && t < tuples; ++t) {
      const double v = a->values[t * a->components + c];
      if (std::isfinite(v)) {
        *lo = v < *lo ? v : *lo;
        *hi = v > *hi ? v : *hi;
      }
    }
  }
  return found;
}

// The array is on `blocks` blocks with `components` components and component c spans
// lo..hi to within tol.
void CheckRange(const phx_grid &g, const char *file, const char *name, int association, int c,
                int components, size_t blocks, double lo, double hi, double tol) {
  double l = 0, h = 0;
  int nc = 0;
  size_t found = ArrayRange(g, name, association, c, &l, &h, &nc);
  const bool ok =
      found == blocks && nc == components && std::fabs(l - lo) <= tol && std::fabs(h - hi) <= tol;
  std::printf("%-4s %s %s %s[%d]: %zu block(s), %d comp(s), %.4g..%.4g (want %.4g..%.4g)\n",
              ok ? "ok" : "FAIL", file, association == PHX_POINT_DATA ? "point" : "cell", name, c,
              found, nc, l, h, lo, hi);
  CHECK(found == blocks);
  CHECK(nc == components);
  CHECK(std::fabs(l - lo) <= tol);
  CHECK(std::fabs(h - hi) <= tol);
}

struct Expect {
  const char *file; // relative to the data directory
  const char *q;    // optional Q file, relative too
  size_t blocks;
  int64_t cells;
  int64_t dims0[3]; // the first block's dimensions
};

void CheckGood(const Expect &e) {
  std::string path = g_data + "/" + e.file;
  std::string q = e.q ? g_data + "/" + e.q : std::string();
  if (!Exists(path)) {
    std::printf("FAIL %s: missing from the data directory\n", e.file);
    ++g_failures;
    return;
  }
  phx_grid g;
  std::memset(&g, 0, sizeof(g));
  char err[512];
  long noise = 0;
  int status = ReadQuiet(&g, path, e.q ? q.c_str() : nullptr, err, sizeof(err), &noise);
  std::printf("%-4s %-55s %s\n", status == PHX_OK ? "ok" : "FAIL", e.file,
              status == PHX_OK ? "" : err);
  CHECK(status == PHX_OK);
  CHECK(noise == 0);
  if (status != PHX_OK) {
    return;
  }
  std::printf("     %zu block(s), %lld points, %lld cells, first %lldx%lldx%lld\n", g.nblocks,
              static_cast<long long>(g.total_points), static_cast<long long>(g.total_cells),
              static_cast<long long>(g.blocks[0].dims[0]),
              static_cast<long long>(g.blocks[0].dims[1]),
              static_cast<long long>(g.blocks[0].dims[2]));
  CHECK(g.nblocks == e.blocks);
  CHECK(g.total_cells == e.cells);
  CHECK(g.blocks[0].dims[0] == e.dims0[0]);
  CHECK(g.blocks[0].dims[1] == e.dims0[1]);
  CHECK(g.blocks[0].dims[2] == e.dims0[2]);
  int64_t offset = 0, cells = 0;
  for (size_t b = 0; b < g.nblocks; ++b) {
    const phx_block &blk = g.blocks[b];
    CHECK(blk.xyz != nullptr);
    CHECK(blk.id_offset == offset);
    CHECK(blk.dims[0] >= 2 && blk.dims[1] >= 2 && blk.dims[2] >= 2);
    offset += blk.dims[0] * blk.dims[1] * blk.dims[2];
    cells += (blk.dims[0] - 1) * (blk.dims[1] - 1) * (blk.dims[2] - 1);
  }
  CHECK(g.total_points == offset);
  CHECK(g.total_cells == cells);
  double bounds[6];
  CHECK(phx_grid_bounds(&g, bounds) == PHX_OK);
  CHECK(bounds[0] < bounds[1] && bounds[2] < bounds[3] && bounds[4] < bounds[5]);
  CheckArrayInvariants(g);
  char names[512];
  CHECK(phx_grid_array_names(&g, names, sizeof(names), PHX_POINT_DATA) >= 0);
  std::printf("     point arrays: %s\n", names[0] ? names : "-");
  CHECK(phx_grid_array_names(&g, names, sizeof(names), PHX_CELL_DATA) >= 0);
  std::printf("     cell arrays: %s\n", names[0] ? names : "-");
  phx_grid_free(&g);
  CHECK(g.nblocks == 0 && g.blocks == nullptr && g.internal_ == nullptr);
  CHECK(g.arrays == nullptr && g.narrays == nullptr);
}

// A read that must fail: negative status, one line naming the file, no stderr output.
void CheckBad(const char *what, const std::string &path, const char *q, int expectStatus,
              const char *mustContain, const std::string &named) {
  phx_grid g;
  std::memset(&g, 0, sizeof(g));
  char err[512];
  std::memset(err, 'x', sizeof(err));
  long noise = 0;
  int status = ReadQuiet(&g, path, q, err, sizeof(err), &noise);
  std::printf("%-4s %-28s -> %d \"%s\"\n",
              status < 0 && (expectStatus == 0 || status == expectStatus) ? "ok" : "FAIL", what,
              status, std::memchr(err, '\0', sizeof(err)) ? err : "(not terminated)");
  CHECK(status < 0);
  if (expectStatus != 0) {
    CHECK(status == expectStatus);
  }
  CHECK(std::memchr(err, '\0', sizeof(err)) != nullptr);
  std::string msg(err, strnlen(err, sizeof(err)));
  CHECK(!msg.empty());
  CHECK(msg.find('\n') == std::string::npos);
  CHECK(msg.compare(0, named.size() + 2, named + ": ") == 0);
  if (mustContain) {
    CHECK(msg.find(mustContain) != std::string::npos);
  }
  CHECK(noise == 0);
  CHECK(g.nblocks == 0 && g.blocks == nullptr && g.internal_ == nullptr);
  phx_grid_free(&g);
}

void WriteFile(const std::string &path, const void *data, size_t n) {
  FILE *fp = std::fopen(path.c_str(), "wb");
  if (fp) {
    std::fwrite(data, 1, n, fp);
    std::fclose(fp);
  }
}

std::vector<char> Slurp(const std::string &path) {
  std::vector<char> buf;
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return buf;
  }
  char tmp[65536];
  size_t n;
  while ((n = std::fread(tmp, 1, sizeof(tmp), fp)) > 0) {
    buf.insert(buf.end(), tmp, tmp + n);
  }
  std::fclose(fp);
  return buf;
}

// A copy of the first `fraction` of a data file, in the temporary directory.
std::string Truncated(const char *rel, const char *name, double fraction) {
  std::vector<char> buf = Slurp(g_data + "/" + rel);
  std::string out = g_tmp + "/" + name;
  WriteFile(out, buf.data(), static_cast<size_t>(buf.size() * fraction));
  return out;
}

void PutBE32(std::string &s, float v) {
  uint32_t u;
  std::memcpy(&u, &v, 4);
  for (int i = 3; i >= 0; --i) {
    s.push_back(static_cast<char>((u >> (8 * i)) & 0xff));
  }
}

// NaN and Inf coordinates pass through unchanged; bounds skip them.
void CheckNonFinite() {
  std::string s = "# vtk DataFile Version 3.0\nnonfinite\nBINARY\nDATASET STRUCTURED_GRID\n"
                  "DIMENSIONS 2 2 2\nPOINTS 8 float\n";
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 2; ++i) {
        float x = static_cast<float>(i), y = static_cast<float>(j), z = static_cast<float>(k);
        if (i == 1 && j == 1 && k == 1) {
          x = std::nanf("");
        }
        if (i == 0 && j == 1 && k == 1) {
          z = HUGE_VALF;
        }
        PutBE32(s, x);
        PutBE32(s, y);
        PutBE32(s, z);
      }
    }
  }
  s += "\n";
  // Data arrays with NaN and Inf: a cell array (NaN) and a point array (Inf at point 2).
  s += "CELL_DATA 1\nSCALARS kappa float 1\nLOOKUP_TABLE default\n";
  PutBE32(s, std::nanf(""));
  s += "\nPOINT_DATA 8\nSCALARS p float 1\nLOOKUP_TABLE default\n";
  for (int i = 0; i < 8; ++i) {
    PutBE32(s, i == 2 ? HUGE_VALF : static_cast<float>(i));
  }
  s += "\n";
  std::string path = g_tmp + "/nonfinite.vtk";
  WriteFile(path, s.data(), s.size());
  phx_grid g;
  std::memset(&g, 0, sizeof(g));
  char err[256];
  long noise = 0;
  int status = ReadQuiet(&g, path, nullptr, err, sizeof(err), &noise);
  std::printf("%-4s %-55s %s\n", status == PHX_OK ? "ok" : "FAIL", "nonfinite.vtk (NaN, Inf)",
              status == PHX_OK ? "" : err);
  CHECK(status == PHX_OK);
  CHECK(noise == 0);
  if (status != PHX_OK) {
    return;
  }
  CHECK(g.nblocks == 1 && g.total_points == 8 && g.total_cells == 1);
  CHECK(std::isnan(g.blocks[0].xyz[3 * 7 + 0]));
  CHECK(std::isinf(g.blocks[0].xyz[3 * 6 + 2]));
  CHECK(g.blocks[0].xyz[3 * 5 + 0] == 1.0 && g.blocks[0].xyz[3 * 5 + 2] == 1.0);
  double b[6];
  CHECK(phx_grid_bounds(&g, b) == PHX_OK);
  CHECK(b[0] == 0 && b[1] == 1 && b[2] == 0 && b[3] == 1 && b[4] == 0 && b[5] == 1);
  const phx_grid_array *k = phx_grid_find_array(&g, 0, "kappa", PHX_CELL_DATA);
  CHECK(k && k->components == 1 && std::isnan(k->values[0]));
  const phx_grid_array *p = phx_grid_find_array(&g, 0, "p", PHX_POINT_DATA);
  CHECK(p && p->values[1] == 1.0 && std::isinf(p->values[2]) && p->values[7] == 7.0);
  phx_grid_free(&g);
}

// Formatted PLOT3D: multi-ascii.xyz holds multi-bin.xyz's values to 6 decimals; a
// single-grid formatted file written here from block 0 reads back the same.
void CheckFormattedPlot3D() {
  phx_grid bin, ascii;
  std::memset(&bin, 0, sizeof(bin));
  std::memset(&ascii, 0, sizeof(ascii));
  char err[512];
  int sb = phx_grid_read(&bin, (g_data + "/plot3d-multiblock-bluntfin/multi-bin.xyz").c_str(),
                         nullptr, err, sizeof(err));
  int sa = phx_grid_read(&ascii, (g_data + "/plot3d-multiblock-bluntfin/multi-ascii.xyz").c_str(),
                         nullptr, err, sizeof(err));
  CHECK(sb == PHX_OK && sa == PHX_OK);
  if (sb != PHX_OK || sa != PHX_OK) {
    return;
  }
  double worst = 0;
  for (size_t b = 0; b < 2 && b < bin.nblocks && b < ascii.nblocks; ++b) {
    for (int64_t i = 0; i < 3 * 8 * 12 * 12; ++i) {
      double d = std::fabs(bin.blocks[b].xyz[i] - ascii.blocks[b].xyz[i]);
      worst = d > worst ? d : worst;
    }
  }
  // The formatted file has 6 decimals (error 5e-7), read as float32 (coordinates < 15).
  std::printf("%-4s %-55s max diff %.3g\n", worst < 5e-6 ? "ok" : "FAIL",
              "multi-ascii.xyz == multi-bin.xyz", worst);
  CHECK(worst < 5e-6);

  // Single-grid formatted file: "ni nj nk", then all x, all y, all z.
  const phx_block &blk = bin.blocks[0];
  const int64_t n = blk.dims[0] * blk.dims[1] * blk.dims[2];
  std::string text = std::to_string(blk.dims[0]) + " " + std::to_string(blk.dims[1]) + " " +
                     std::to_string(blk.dims[2]) + "\n";
  char num[64];
  for (int a = 0; a < 3; ++a) {
    for (int64_t i = 0; i < n; ++i) {
      std::snprintf(num, sizeof(num), "%.9g%c", blk.xyz[3 * i + a], i % 6 == 5 ? '\n' : ' ');
      text += num;
    }
    text += "\n";
  }
  const std::string single = g_tmp + "/single-ascii.xyz";
  WriteFile(single, text.data(), text.size());
  phx_grid g;
  std::memset(&g, 0, sizeof(g));
  long noise = 0;
  int status = ReadQuiet(&g, single, nullptr, err, sizeof(err), &noise);
  std::printf("%-4s %-55s %s\n", status == PHX_OK ? "ok" : "FAIL", "single-grid formatted PLOT3D",
              status == PHX_OK ? "" : err);
  CHECK(status == PHX_OK);
  CHECK(noise == 0);
  if (status == PHX_OK) {
    CHECK(g.nblocks == 1 && g.blocks[0].dims[0] == 8 && g.blocks[0].dims[1] == 12 &&
          g.blocks[0].dims[2] == 12);
    double w = 0;
    for (int64_t i = 0; i < 3 * n; ++i) {
      double d = std::fabs(g.blocks[0].xyz[i] - blk.xyz[i]);
      w = d > w ? d : w;
    }
    CHECK(w < 1e-5);
  }
  phx_grid_free(&g);

  // The same file cut short must fail, not be read as some smaller grid.
  const std::string cut = g_tmp + "/single-ascii-cut.xyz";
  WriteFile(cut, text.data(), text.size() / 2);
  CheckBad("truncated formatted PLOT3D", cut, nullptr, PHX_E_FORMAT, nullptr, cut);

  // A text file whose leading integers announce a huge grid must fail before VTK
  // allocates for it.
  const char huge[] = "1\n100000 100000 100000\n0.0 1.0 2.0\n";
  const std::string big = g_tmp + "/huge-ascii.xyz";
  WriteFile(big, huge, sizeof(huge) - 1);
  CheckBad("formatted PLOT3D, huge dims", big, nullptr, PHX_E_FORMAT, nullptr, big);

  phx_grid_free(&bin);
  phx_grid_free(&ascii);
}

void CheckBadInputs() {
  const std::string missing = g_tmp + "/no-such-file.bin";
  CheckBad("missing file", missing, nullptr, PHX_E_IO, nullptr, missing);

  CheckBad("directory", g_tmp, nullptr, PHX_E_IO, nullptr, g_tmp);

  const std::string empty = g_tmp + "/empty.bin";
  WriteFile(empty, "", 0);
  CheckBad("empty file", empty, nullptr, PHX_E_FORMAT, "empty", empty);

  const std::string trunc = Truncated("combustor/combxyz.bin", "combxyz-truncated.bin", 0.5);
  CheckBad("truncated PLOT3D xyz", trunc, nullptr, PHX_E_FORMAT, nullptr, trunc);

  const std::string q = Truncated("combustor/combq.bin", "combq-truncated.bin", 0.5);
  const std::string comb = g_data + "/combustor/combxyz.bin";
  CheckBad("truncated PLOT3D q", comb, q.c_str(), PHX_E_FORMAT, nullptr, q);

  const char text[] = "hello, this is not a grid\n";
  const std::string vts = g_tmp + "/x.vts";
  WriteFile(vts, text, sizeof(text) - 1);
  CheckBad("text file named x.vts", vts, nullptr, PHX_E_FORMAT, nullptr, vts);

  const std::string xyz = g_tmp + "/x.xyz";
  WriteFile(xyz, text, sizeof(text) - 1);
  CheckBad("text file as PLOT3D", xyz, nullptr, PHX_E_FORMAT, nullptr, xyz);

  const std::string noise = g_tmp + "/noise.bin";
  std::string bytes;
  for (int i = 0; i < 5000; ++i) {
    bytes.push_back(static_cast<char>((i * 7919 + 13) & 0xff));
  }
  WriteFile(noise, bytes.data(), bytes.size());
  CheckBad("binary noise as PLOT3D", noise, nullptr, PHX_E_FORMAT, nullptr, noise);

  const std::string tvts =
      Truncated("combustor-multiblock-vts/multicomb_0.vts", "multicomb-truncated.vts", 0.5);
  CheckBad("truncated .vts", tvts, nullptr, PHX_E_FORMAT, nullptr, tvts);

  const std::string tvtk =
      Truncated("sample-struct-grid-vtk/SampleStructGrid.vtk", "sample-truncated.vtk", 0.3);
  CheckBad("truncated legacy .vtk", tvtk, nullptr, PHX_E_FORMAT, nullptr, tvtk);

  const std::string tbin = Truncated("office-vtk/office.binary.vtk", "office-truncated.vtk", 0.5);
  CheckBad("truncated binary .vtk", tbin, nullptr, PHX_E_FORMAT, nullptr, tbin);

  const std::string tcgns =
      Truncated("cgns-constricting-channel/sqnz_s.adf.cgns", "sqnz-truncated.cgns", 0.5);
  CheckBad("truncated .cgns", tcgns, nullptr, PHX_E_FORMAT, nullptr, tcgns);

  const std::string tcgns2 = g_tmp + "/text.cgns";
  WriteFile(tcgns2, text, sizeof(text) - 1);
  CheckBad("text file named x.cgns", tcgns2, nullptr, PHX_E_FORMAT, nullptr, tcgns2);

  const std::string tgz =
      Truncated("cgns-delta-wing/delta_vertex.cgns.gz", "delta-truncated.cgns.gz", 0.5);
  CheckBad("truncated .cgns.gz", tgz, nullptr, PHX_E_FORMAT, nullptr, tgz);

  const char ugrid[] = "# vtk DataFile Version 3.0\nu\nASCII\nDATASET UNSTRUCTURED_GRID\n"
                       "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\n"
                       "CELL_TYPES 1\n10\n";
  const std::string uvtk = g_tmp + "/unstructured.vtk";
  WriteFile(uvtk, ugrid, sizeof(ugrid) - 1);
  CheckBad("unstructured legacy .vtk", uvtk, nullptr, PHX_E_FORMAT, "STRUCTURED_GRID", uvtk);

  const char nopts[] = "# vtk DataFile Version 3.0\nz\nASCII\nDATASET STRUCTURED_GRID\n"
                       "DIMENSIONS 0 0 0\nPOINTS 0 float\n";
  const std::string zvtk = g_tmp + "/nopoints.vtk";
  WriteFile(zvtk, nopts, sizeof(nopts) - 1);
  CheckBad("structured grid, no points", zvtk, nullptr, PHX_E_FORMAT, nullptr, zvtk);

  const std::string twod = g_data + "/plot3d-multiblock-bluntfin/multi-bin-2D.xyz";
  CheckBad("2D PLOT3D", twod, nullptr, PHX_E_FORMAT, "no 3D", twod);

  const std::string vtsOk = g_data + "/combustor-multiblock-vts/multicomb_0.vts";
  CheckBad("Q file with a .vts", vtsOk, comb.c_str(), PHX_E_INVALID, nullptr, vtsOk);

  // A short buffer still gets a terminated prefix of the message.
  phx_grid g;
  std::memset(&g, 0, sizeof(g));
  char small[12];
  std::memset(small, 'x', sizeof(small));
  CHECK(phx_grid_read(&g, missing.c_str(), nullptr, small, sizeof(small)) == PHX_E_IO);
  CHECK(small[sizeof(small) - 1] == '\0' && std::strlen(small) == sizeof(small) - 1);
  CHECK(phx_grid_read(&g, missing.c_str(), nullptr, nullptr, 0) == PHX_E_IO);
  CHECK(phx_grid_read(nullptr, missing.c_str(), nullptr, small, sizeof(small)) == PHX_E_INVALID);
  CHECK(phx_grid_read(&g, nullptr, nullptr, small, sizeof(small)) == PHX_E_INVALID);

  // Zeroed grids.
  phx_grid z;
  std::memset(&z, 0, sizeof(z));
  double b[6];
  CHECK(phx_grid_bounds(&z, b) == PHX_E_INVALID);
  CHECK(phx_grid_bounds(nullptr, b) == PHX_E_INVALID);
  phx_grid_free(&z);
  phx_grid_free(nullptr);
}

// Reads a data file quietly; false (and a failed check) when it does not read.
bool ReadData(phx_grid *g, const char *rel, const char *qrel) {
  std::memset(g, 0, sizeof(*g));
  std::string q = qrel ? g_data + "/" + qrel : std::string();
  char err[512];
  long noise = 0;
  int status =
      ReadQuiet(g, g_data + "/" + rel, qrel ? q.c_str() : nullptr, err, sizeof(err), &noise);
  CHECK(status == PHX_OK);
  CHECK(noise == 0);
  if (status != PHX_OK) {
    std::printf("FAIL %s: %s\n", rel, err);
    return false;
  }
  return true;
}

// The data arrays of real files, against the figures of shared/data/README.md.
void CheckArrays() {
  phx_grid g;
  char names[512];

  // Combustor with its Q file: point arrays, Momentum with 3 components.
  const char *comb = "combustor/combxyz.bin";
  if (ReadData(&g, comb, "combustor/combq.bin")) {
    CheckRange(g, comb, "Density", PHX_POINT_DATA, 0, 1, 1, 0.198, 0.710, 1e-3);
    CheckRange(g, comb, "Momentum", PHX_POINT_DATA, 0, 3, 1, -368.5, 368.4, 0.1);
    CheckRange(g, comb, "Momentum", PHX_POINT_DATA, 1, 3, 1, -392.3, 380.3, 0.1);
    CheckRange(g, comb, "Momentum", PHX_POINT_DATA, 2, 3, 1, -287.3, 297.9, 0.1);
    CheckRange(g, comb, "StagnationEnergy", PHX_POINT_DATA, 0, 1, 1, 0, 0, 0);
    CHECK(phx_grid_find_array(&g, 0, "Density", PHX_CELL_DATA) == nullptr);
    CHECK(phx_grid_find_array(&g, 0, "Density", PHX_ANY_DATA) ==
          phx_grid_find_array(&g, 0, "Density", PHX_POINT_DATA));
    CHECK(phx_grid_find_array(&g, 0, "density", PHX_ANY_DATA) == nullptr);
    CHECK(phx_grid_find_array(&g, 1, "Density", PHX_ANY_DATA) == nullptr);
    CHECK(phx_grid_find_array(&g, 0, nullptr, PHX_ANY_DATA) == nullptr);
    CHECK(phx_grid_find_array(nullptr, 0, "Density", PHX_ANY_DATA) == nullptr);
    const int n = phx_grid_array_names(&g, names, sizeof(names), PHX_POINT_DATA);
    std::printf("     %s point arrays (%d): %s\n", comb, n, names);
    CHECK(n >= 3);
    const std::string list = std::string(", ") + names + ", ";
    CHECK(list.find(", Density, ") != std::string::npos);
    CHECK(list.find(", Momentum, ") != std::string::npos);
    CHECK(list.find(", StagnationEnergy, ") != std::string::npos);
    CHECK(phx_grid_array_names(&g, names, sizeof(names), PHX_CELL_DATA) == 0 && !names[0]);
    CHECK(phx_grid_array_names(&g, names, sizeof(names), PHX_ANY_DATA) == n);
    // A short buffer: a terminated prefix, the full count.
    char small[10];
    std::memset(small, 'x', sizeof(small));
    CHECK(phx_grid_array_names(&g, small, sizeof(small), PHX_POINT_DATA) == n);
    CHECK(small[sizeof(small) - 1] == '\0' && std::strncmp(small, names, sizeof(small) - 1) == 0);
    CHECK(phx_grid_array_names(&g, nullptr, 0, PHX_POINT_DATA) == n);
    CHECK(phx_grid_array_names(&g, nullptr, 4, PHX_POINT_DATA) == PHX_E_INVALID);
    CHECK(phx_grid_array_names(nullptr, names, sizeof(names), PHX_ANY_DATA) == PHX_E_INVALID);
    // Values follow the block's point order: the Q file has Density at the first point.
    const phx_grid_array *d = phx_grid_find_array(&g, 0, "Density", PHX_POINT_DATA);
    CHECK(d && d->values[0] > 0.1 && d->values[0] < 1.0);
    phx_grid_free(&g);
    CHECK(g.arrays == nullptr && g.narrays == nullptr && g.nblocks == 0);
  }

  // Without the Q file: no arrays at all.
  if (ReadData(&g, comb, nullptr)) {
    CHECK(g.nblocks == 1 && g.narrays != nullptr && g.narrays[0] == 0 && g.arrays[0] == nullptr);
    CHECK(phx_grid_array_names(&g, names, sizeof(names), PHX_ANY_DATA) == 0 && !names[0]);
    CHECK(phx_grid_find_array(&g, 0, "Density", PHX_ANY_DATA) == nullptr);
    std::printf("%-4s %s without Q: no arrays\n", g.narrays[0] == 0 ? "ok" : "FAIL", comb);
    phx_grid_free(&g);
  }
  // A grid-only CGNS file: no arrays on any block.
  if (ReadData(&g, "cgns-5blocks/5blocks.cgns", nullptr)) {
    size_t total = 0;
    for (size_t b = 0; b < g.nblocks; ++b) {
      total += g.narrays[b];
    }
    std::printf("%-4s 5blocks.cgns: %zu arrays\n", total == 0 ? "ok" : "FAIL", total);
    CHECK(total == 0);
    phx_grid_free(&g);
  }

  // Legacy VTK: point and cell "scalars" under the same name.
  const char *sample = "sample-struct-grid-vtk/SampleStructGrid.vtk";
  if (ReadData(&g, sample, nullptr)) {
    CheckRange(g, sample, "scalars", PHX_POINT_DATA, 0, 1, 1, 0, 1.305, 1e-3);
    CheckRange(g, sample, "scalars", PHX_CELL_DATA, 0, 1, 1, -0.263, 1.0, 1e-3);
    const phx_grid_array *p = phx_grid_find_array(&g, 0, "scalars", PHX_POINT_DATA);
    const phx_grid_array *c = phx_grid_find_array(&g, 0, "scalars", PHX_CELL_DATA);
    CHECK(p && c && p != c && p->association == PHX_POINT_DATA && c->association == PHX_CELL_DATA);
    CHECK(phx_grid_find_array(&g, 0, "scalars", PHX_ANY_DATA) == p); // points first
    CHECK(phx_grid_array_names(&g, names, sizeof(names), PHX_ANY_DATA) == 1 &&
          std::strcmp(names, "scalars") == 0);
    CHECK(phx_grid_array_names(&g, names, sizeof(names), PHX_CELL_DATA) == 1 &&
          std::strcmp(names, "scalars") == 0);
    phx_grid_free(&g);
  }

  // CGNS cell-centred solution with rind, 4 zones: cell arrays only.
  const char *airfoil = "cgns-multi-airfoil/multi.cgns";
  if (ReadData(&g, airfoil, nullptr)) {
    CheckRange(g, airfoil, "Density", PHX_CELL_DATA, 0, 1, 4, 0.706, 1.020, 1e-3);
    CheckRange(g, airfoil, "TurbulentDistance", PHX_CELL_DATA, 0, 1, 4, 0, 12.5, 0.05);
    CHECK(phx_grid_find_array(&g, 0, "Momentum", PHX_CELL_DATA) != nullptr &&
          phx_grid_find_array(&g, 0, "Momentum", PHX_CELL_DATA)->components == 3);
    CHECK(phx_grid_find_array(&g, 3, "Density", PHX_POINT_DATA) == nullptr);
    CHECK(phx_grid_find_array(&g, 3, "Density", PHX_ANY_DATA) ==
          phx_grid_find_array(&g, 3, "Density", PHX_CELL_DATA));
    CHECK(phx_grid_find_array(&g, 4, "Density", PHX_ANY_DATA) == nullptr);
    const int n = phx_grid_array_names(&g, names, sizeof(names), PHX_CELL_DATA);
    std::printf("     %s cell arrays (%d): %s\n", airfoil, n, names);
    CHECK(n >= 6);
    CHECK(std::strstr(names, "Density") != nullptr);
    CHECK(std::strstr(names, "ViscosityEddy") != nullptr);
    CHECK(phx_grid_array_names(&g, names, sizeof(names), PHX_POINT_DATA) == 0);
    phx_grid_free(&g);
  }

  // CGNS vertex solution (gzipped): point arrays.
  const char *delta = "cgns-delta-wing/delta_vertex.cgns.gz";
  if (ReadData(&g, delta, nullptr)) {
    CheckRange(g, delta, "Density", PHX_POINT_DATA, 0, 1, 1, 0.864, 1.016, 1e-3);
    phx_grid_free(&g);
  }

  // PLOT3D with iblank: IBlank is an ordinary point array.
  const char *lox = "lox-post/postxyz.bin";
  if (ReadData(&g, lox, "lox-post/postq.bin")) {
    CheckRange(g, lox, "IBlank", PHX_POINT_DATA, 0, 1, 1, -1, 1, 0);
    CheckRange(g, lox, "Density", PHX_POINT_DATA, 0, 1, 1, 1, 1, 1e-6);
    phx_grid_free(&g);
  }

  // Multi-block PLOT3D: the arrays of both blocks.
  const char *mb = "plot3d-multiblock-bluntfin/multi-bin.xyz";
  if (ReadData(&g, mb, "plot3d-multiblock-bluntfin/multi-bin.q")) {
    CheckRange(g, mb, "Density", PHX_POINT_DATA, 0, 1, 2, 0.199, 4.83, 5e-3);
    CheckRange(g, mb, "StagnationEnergy", PHX_POINT_DATA, 0, 1, 2, 0.789, 24.08, 5e-3);
    phx_grid_free(&g);
  }
  const char *vts = "combustor-multiblock-vts/multicomb_0.vts";
  if (ReadData(&g, vts, nullptr)) {
    const phx_grid_array *m = phx_grid_find_array(&g, 0, "Momentum", PHX_POINT_DATA);
    CHECK(m != nullptr && m->components == 3);
    CHECK(phx_grid_find_array(&g, 0, "Density", PHX_POINT_DATA) != nullptr);
    phx_grid_free(&g);
  }
}

// A written legacy file: point and cell values keep their order, and string arrays and
// arrays of the wrong length (both reach VTK's cell data) are skipped without an error.
// VTK's ASCII reader does not take "nan"; CheckNonFinite passes NaN in a binary file.
void CheckArrayEdgeCases() {
  const char text[] = "# vtk DataFile Version 3.0\narrays\nASCII\nDATASET STRUCTURED_GRID\n"
                      "DIMENSIONS 3 2 2\nPOINTS 12 float\n"
                      "0 0 0 1 0 0 2 0 0 0 1 0 1 1 0 2 1 0\n"
                      "0 0 1 1 0 1 2 0 1 0 1 1 1 1 1 2 1 1\n"
                      "CELL_DATA 2\nSCALARS kappa double 1\nLOOKUP_TABLE default\n0.5 0.25\n"
                      "FIELD extra 2\nlabel 1 2 string\nleft\nright\n"
                      "short 1 1 float\n7\n"
                      "POINT_DATA 12\nSCALARS id int 1\nLOOKUP_TABLE default\n"
                      "0 1 2 3 4 5 6 7 8 9 10 11\n"
                      "VECTORS v float\n"
                      "0 0 0 1 0 0 2 0 0 0 1 0 1 1 0 2 1 0\n"
                      "0 0 1 1 0 1 2 0 1 0 1 1 1 1 1 2 1 1\n";
  const std::string path = g_tmp + "/arrays.vtk";
  WriteFile(path, text, sizeof(text) - 1);
  phx_grid g;
  std::memset(&g, 0, sizeof(g));
  char err[512];
  long noise = 0;
  int status = ReadQuiet(&g, path, nullptr, err, sizeof(err), &noise);
  std::printf("%-4s %-55s %s\n", status == PHX_OK ? "ok" : "FAIL",
              "arrays.vtk (string, short arrays)", status == PHX_OK ? "" : err);
  CHECK(status == PHX_OK);
  CHECK(noise == 0);
  if (status != PHX_OK) {
    return;
  }
  CheckArrayInvariants(g);
  char names[256];
  phx_grid_array_names(&g, names, sizeof(names), PHX_ANY_DATA);
  std::printf("     arrays: %s\n", names);
  CHECK(g.nblocks == 1 && g.total_cells == 2);
  const phx_grid_array *k = phx_grid_find_array(&g, 0, "kappa", PHX_CELL_DATA);
  CHECK(k && k->components == 1 && k->values[0] == 0.5 && k->values[1] == 0.25);
  const phx_grid_array *id = phx_grid_find_array(&g, 0, "id", PHX_POINT_DATA);
  CHECK(id && id->components == 1);
  for (int i = 0; id && i < 12; ++i) {
    CHECK(id->values[i] == i);
  }
  const phx_grid_array *v = phx_grid_find_array(&g, 0, "v", PHX_POINT_DATA);
  CHECK(v && v->components == 3);
  for (int i = 0; v && i < 36; ++i) {
    CHECK(v->values[i] == g.blocks[0].xyz[i]);
  }
  CHECK(phx_grid_find_array(&g, 0, "label", PHX_ANY_DATA) == nullptr);
  CHECK(phx_grid_find_array(&g, 0, "short", PHX_ANY_DATA) == nullptr);
  CHECK(phx_grid_array_names(&g, names, sizeof(names), PHX_ANY_DATA) == 3);
  CHECK(std::strcmp(names, "id, v, kappa") == 0);
  phx_grid_free(&g);
}

void RemoveTree(const std::string &dir) {
  if (DIR *d = opendir(dir.c_str())) {
    while (struct dirent *e = readdir(d)) {
      if (std::strcmp(e->d_name, ".") != 0 && std::strcmp(e->d_name, "..") != 0) {
        unlink((dir + "/" + e->d_name).c_str());
      }
    }
    closedir(d);
  }
  rmdir(dir.c_str());
}

} // namespace

int main(int argc, char **argv) {
  // Unbuffered, so that the log survives a crash inside a reader.
  std::setvbuf(stdout, nullptr, _IONBF, 0);
  if (argc < 2 || !Exists(argv[1])) {
    std::printf("SKIP: data directory %s not found (usage: test_io DATA_DIR)\n",
                argc < 2 ? "(none given)" : argv[1]);
    return 77;
  }
  g_data = argv[1];
  char templ[] = "/tmp/phx-test-io-XXXXXX";
  if (!mkdtemp(templ)) {
    std::printf("FAIL: cannot create a temporary directory under /tmp\n");
    return 1;
  }
  g_tmp = templ;

  static const Expect kGood[] = {
      {"combustor/combxyz.bin", "combustor/combq.bin", 1, 43008, {57, 33, 25}},
      {"combustor/combxyz.bin", nullptr, 1, 43008, {57, 33, 25}},
      {"blunt-fin/bluntfinxyz.bin", "blunt-fin/bluntfinq.bin", 1, 37479, {40, 32, 32}},
      {"lox-post/postxyz.bin", "lox-post/postq.bin", 1, 102675, {38, 76, 38}},
      {"plot3d-multiblock-bluntfin/multi-bin.xyz",
       "plot3d-multiblock-bluntfin/multi-bin.q",
       2,
       1694,
       {8, 12, 12}},
      {"plot3d-multiblock-bluntfin/multi-bin-C.xyz",
       "plot3d-multiblock-bluntfin/multi-bin-C.q",
       2,
       1694,
       {8, 12, 12}},
      {"plot3d-multiblock-bluntfin/multi-bin.xyz",
       "plot3d-multiblock-bluntfin/multi-bin-oflow.q",
       2,
       1694,
       {8, 12, 12}},
      {"plot3d-multiblock-bluntfin/multi-ascii.xyz",
       "plot3d-multiblock-bluntfin/multi-ascii.q",
       2,
       1694,
       {8, 12, 12}},
      {"plot3d-multiblock-bluntfin/multi-ascii.xyz", nullptr, 2, 1694, {8, 12, 12}},
      {"plot3d-multiblock-bluntfin/multi.p3d", nullptr, 2, 1694, {8, 12, 12}},
      {"cfl3d-sduct/sduct.new.x.bin", nullptr, 2, 87600, {25, 31, 21}},
      {"combustor-multiblock-vts/multicomb_0.vts", nullptr, 1, 440, {6, 12, 9}},
      {"combustor-multiblock-vts/multicomb_1.vts", nullptr, 1, 616, {8, 12, 9}},
      {"combustor-multiblock-vts/multicomb_2.vts", nullptr, 1, 704, {9, 12, 9}},
      {"sample-struct-grid-vtk/SampleStructGrid.vtk", nullptr, 1, 21489, {20, 30, 40}},
      {"office-vtk/office.binary.vtk", nullptr, 1, 7220, {21, 20, 20}},
      {"cgns-constricting-channel/sqnz_s.adf.cgns", nullptr, 12, 11264, {15, 9, 9}},
      {"cgns-constricting-channel/sqnz_s.hdf.cgns", nullptr, 12, 11264, {15, 9, 9}},
      {"cgns-5blocks/5blocks.cgns", nullptr, 5, 1809, {4, 4, 10}},
      {"cgns-717-wing/717_wl_L2.cgns", nullptr, 5, 15120, {19, 19, 21}},
      {"cgns-multi-airfoil/multi.cgns", nullptr, 4, 28168, {2, 123, 25}},
      {"cgns-delta-wing/delta_vertex.cgns.gz", nullptr, 1, 147456, {37, 65, 65}},
  };
  for (const Expect &e : kGood) {
    CheckGood(e);
  }

  // The S-duct's second block and the multi-block id offsets, in detail.
  {
    phx_grid g;
    std::memset(&g, 0, sizeof(g));
    char err[256];
    if (phx_grid_read(&g, (g_data + "/cfl3d-sduct/sduct.new.x.bin").c_str(), nullptr, err,
                      sizeof(err)) == PHX_OK) {
      CHECK(g.nblocks == 2);
      CHECK(g.blocks[1].dims[0] == 123 && g.blocks[1].dims[1] == 31 && g.blocks[1].dims[2] == 21);
      CHECK(g.blocks[1].id_offset == 16275);
      CHECK(g.total_points == 16275 + 80073);
      phx_grid_free(&g);
    } else {
      CHECK(!"sduct.new.x.bin reads");
    }
    if (phx_grid_read(&g, (g_data + "/plot3d-multiblock-bluntfin/multi-bin.xyz").c_str(), nullptr,
                      err, sizeof(err)) == PHX_OK) {
      CHECK(g.blocks[1].id_offset == 1152 && g.total_points == 2304);
      phx_grid_free(&g);
    } else {
      CHECK(!"multi-bin.xyz reads");
    }
  }

  CheckNonFinite();
  CheckArrays();
  CheckArrayEdgeCases();
  CheckFormattedPlot3D();
  CheckBadInputs();

  RemoveTree(g_tmp);
  std::printf("%d checks, %d failed\n", g_checks, g_failures);
  return g_failures == 0 ? 0 : 1;
}
