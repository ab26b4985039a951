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
  phx_grid_free(&g);
  CHECK(g.nblocks == 0 && g.blocks == nullptr && g.internal_ == nullptr);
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
  CheckFormattedPlot3D();
  CheckBadInputs();

  RemoveTree(g_tmp);
  std::printf("%d checks, %d failed\n", g_checks, g_failures);
  return g_failures == 0 ? 0 : 1;
}
