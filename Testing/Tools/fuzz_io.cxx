/*
 * fuzz_io.cxx - libFuzzer entry for the phx tool's file loader (phx_grid_read_limited), one
 * format per run, named by the environment variable PHX_FUZZ_IO_FORMAT:
 *   xyz   a PLOT3D xyz file (binary or formatted, any layout)
 *   xyzq  a PLOT3D xyz file and its Q file
 *   p3d   a PLOT3D JSON meta file and the xyz file it names, grid.xyz
 *   vts   a VTK XML structured grid
 *   vtk   a legacy VTK file
 *   cgns  a CGNS file (HDF5 or ADF)
 * Input: byte 0 holds flags (1: gzip the first file and give it a .gz name; 2: the same
 * for the second file of xyzq; 4: cut the last 4 bytes off every gzip stream, its length
 * field, so that zlib sees a truncated stream). For the two-file formats bytes 1-2 are the
 * first file's length (little-endian, cut to what is there) and the rest is the second
 * file; else the rest is the file. The files are written to a directory of their own,
 * which is also TMPDIR for the loader's unpacked copies, and read with a 64 MB budget.
 * Properties, any violation aborts: the read returns PHX_OK, PHX_E_FORMAT or PHX_E_NOMEM;
 * a failure leaves the grid zeroed and one printable line "FILE: problem" naming one of
 * the input files; a grid that reads has consistent counts (blocks of 2+ points per axis,
 * point and cell totals, id offsets, arrays of valid association and components), and
 * every coordinate and array value is read (ASan checks the lengths). The abort guard is
 * off (phx_io_internal.h), so an abort inside a VTK reader is a crash with its input.
 */
#include "phx_io.h"
#include "phx_io_internal.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

namespace {

#define REQUIRE(c)                                                                          \
  do {                                                                                      \
    if (!(c)) {                                                                             \
      std::fprintf(stderr, "fuzz_io: %s:%d: property failed: %s\n", __FILE__, __LINE__, #c);  \
      std::abort();                                                                         \
    }                                                                                       \
  } while (0)

struct Format {
  const char *name;
  const char *first;  // the first file's name in the work directory
  const char *second; // the second file's, or nullptr
  bool secondIsQ;     // the second file is the Q file (else the .p3d names it)
};

const Format kFormats[] = {
    {"xyz", "in.xyz", nullptr, false},  {"xyzq", "in.xyz", "in.q", true},
    {"p3d", "in.p3d", "grid.xyz", false}, {"vts", "in.vts", nullptr, false},
    {"vtk", "in.vtk", nullptr, false},  {"cgns", "in.cgns", nullptr, false},
};

const Format *format = nullptr;
volatile double sink; // keeps the reads of every value
std::string dir;

// Writes bytes to dir/name (name + ".gz", gzipped, with gz); returns the path.
std::string Put(const char *name, const uint8_t *data, size_t n, bool gz, bool cut) {
  std::string path = dir + "/" + name + (gz ? ".gz" : "");
  if (gz) {
    gzFile f = gzopen(path.c_str(), "wb1");
    REQUIRE(f);
    REQUIRE(n == 0 || gzwrite(f, data, static_cast<unsigned>(n)) == static_cast<int>(n));
    REQUIRE(gzclose(f) == Z_OK);
    struct stat st;
    REQUIRE(stat(path.c_str(), &st) == 0);
    REQUIRE(!cut || truncate(path.c_str(), st.st_size - 4) == 0);
  } else {
    FILE *f = std::fopen(path.c_str(), "wb");
    REQUIRE(f);
    REQUIRE(n == 0 || std::fwrite(data, 1, n, f) == n);
    REQUIRE(std::fclose(f) == 0);
  }
  return path;
}

bool Printable(const char *s) {
  for (; *s; ++s) {
    const unsigned char c = static_cast<unsigned char>(*s);
    if (c < 0x20 || c >= 0x7f) {
      return false;
    }
  }
  return true;
}

bool StartsWith(const char *s, const std::string &prefix) {
  return std::strncmp(s, prefix.c_str(), prefix.size()) == 0;
}

void RemoveWorkDir() {
  for (const Format &f : kFormats) {
    for (const char *name : {f.first, f.second}) {
      if (name) {
        unlink((dir + "/" + name).c_str());
        unlink((dir + "/" + name + ".gz").c_str());
      }
    }
  }
  rmdir(dir.c_str());
}

} // namespace

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  const char *want = std::getenv("PHX_FUZZ_IO_FORMAT");
  for (const Format &f : kFormats) {
    if (want && std::strcmp(want, f.name) == 0) {
      format = &f;
    }
  }
  if (!format) {
    std::fprintf(stderr, "fuzz_io: set PHX_FUZZ_IO_FORMAT to xyz, xyzq, p3d, vts, vtk or cgns\n");
    std::exit(2);
  }
  const char *tmp = std::getenv("TMPDIR");
  std::string templ = std::string(tmp && *tmp ? tmp : "/tmp") + "/phx-fuzz-io-XXXXXX";
  if (!mkdtemp(&templ[0])) {
    std::perror("fuzz_io: mkdtemp");
    std::exit(2);
  }
  dir = templ;
  // The loader unpacks .gz files under TMPDIR: kept in the work directory, removed with it.
  setenv("TMPDIR", dir.c_str(), 1);
  std::atexit(RemoveWorkDir);
  phx_io_set_abort_guard(0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) {
    return 0;
  }
  const uint8_t flags = data[0];
  const bool cut = (flags & 4) != 0;
  ++data, --size;
  size_t firstLength = size;
  if (format->second) {
    if (size < 2) {
      return 0;
    }
    firstLength = std::min<size_t>(data[0] | size_t(data[1]) << 8, size - 2);
    data += 2, size -= 2;
  }
  const std::string first = Put(format->first, data, firstLength, flags & 1, cut);
  std::string second;
  if (format->second) {
    second = Put(format->second, data + firstLength, size - firstLength,
                 format->secondIsQ && (flags & 2), cut);
  }

  phx_grid grid;
  std::memset(&grid, 0, sizeof grid);
  char err[512];
  const int rc = phx_grid_read_limited(&grid, first.c_str(),
                                       format->secondIsQ ? second.c_str() : nullptr,
                                       uint64_t(64) << 20, err, sizeof err);
  unlink(first.c_str());
  if (!second.empty()) {
    unlink(second.c_str());
  }
  REQUIRE(rc == PHX_OK || rc == PHX_E_FORMAT || rc == PHX_E_NOMEM);
  if (rc != PHX_OK) {
    phx_grid zero;
    std::memset(&zero, 0, sizeof zero);
    REQUIRE(std::memcmp(&grid, &zero, sizeof grid) == 0);
    REQUIRE(std::strlen(err) > 0 && std::strlen(err) < sizeof err - 1);
    REQUIRE(Printable(err));
    REQUIRE(StartsWith(err, first + ": ") ||
            (format->secondIsQ && StartsWith(err, second + ": ")));
    return 0;
  }
  REQUIRE(grid.nblocks >= 1 && grid.blocks && grid.arrays && grid.narrays);
  int64_t points = 0, cells = 0;
  double sum = 0; // every value read once, so ASan sees any short array
  for (size_t b = 0; b < grid.nblocks; ++b) {
    const phx_block &blk = grid.blocks[b];
    REQUIRE(blk.dims[0] >= 2 && blk.dims[1] >= 2 && blk.dims[2] >= 2);
    REQUIRE(blk.id_offset == points);
    const int64_t n = blk.dims[0] * blk.dims[1] * blk.dims[2];
    const int64_t c = (blk.dims[0] - 1) * (blk.dims[1] - 1) * (blk.dims[2] - 1);
    for (int64_t i = 0; i < 3 * n; ++i) {
      sum += blk.xyz[i];
    }
    for (size_t a = 0; a < grid.narrays[b]; ++a) {
      const phx_grid_array &arr = grid.arrays[b][a];
      REQUIRE(arr.name && *arr.name && arr.components >= 1 && arr.values);
      REQUIRE(arr.association == PHX_POINT_DATA || arr.association == PHX_CELL_DATA);
      const int64_t values = (arr.association == PHX_POINT_DATA ? n : c) * arr.components;
      for (int64_t i = 0; i < values; ++i) {
        sum += arr.values[i];
      }
    }
    points += n;
    cells += c;
  }
  REQUIRE(grid.total_points == points && grid.total_cells == cells);
  double bounds[6];
  (void)phx_grid_bounds(&grid, bounds);
  char names[256];
  REQUIRE(phx_grid_array_names(&grid, names, sizeof names, PHX_ANY_DATA) >= 0);
  phx_grid_free(&grid);
  REQUIRE(grid.nblocks == 0 && grid.blocks == nullptr);
  sink = sum;
  return 0;
}
