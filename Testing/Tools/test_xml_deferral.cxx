// test_xml_deferral: .vts files with appended data read under the expat of this process,
// which may have reparse deferral (expat 2.6 or a backport) or not: through
// phx_xml_structured_grid_reader (the VTK C++ tests' reader), phx_grid_read (phx_vtkio) and
// `phx stats` (a child process, same environment). With deferral, VTK's stock reader must
// fail on the file (the bug the workaround is for); without, both readers must agree.
// `phx export`'s files must have no appended data and open in VTK's stock reader.
// Usage: test_xml_deferral DATA_DIR PHX_TOOL [--require-deferral]. --require-deferral
// fails when the loaded expat has no deferral (LD_LIBRARY_PATH did not take).
// Exit 0 on success, 1 on failure, 77 (skip) without the data.
#include "check.h"
#include "phx_io.h"
#include "phx_xml_reader.h"

#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkLogger.h>
#include <vtkNew.h>
#include <vtkOutputWindow.h>
#include <vtkPointData.h>
#include <vtkStructuredGrid.h>
#include <vtkVersionMacros.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <dlfcn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

namespace {

// CHECK (counted, never aborting) is check.h's, shared with the other tests.

// The file's WholeExtent, read as text: an independent reference for the dimensions.
bool WholeExtent(const std::string &path, int ext[6]) {
  std::ifstream in(path, std::ios::binary);
  std::string head(4096, '\0');
  in.read(&head[0], static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  const size_t at = head.find("WholeExtent=\"");
  if (at == std::string::npos) {
    return false;
  }
  std::istringstream s(head.substr(at + 13));
  for (int i = 0; i < 6; ++i) {
    s >> ext[i];
  }
  return !s.fail();
}

// Counts the errors an object reports (the parser's go to VTK's output window).
struct Errors {
  int n = 0;
  std::string last;
  vtkNew<vtkCallbackCommand> cb;
  explicit Errors(vtkObject *o) {
    cb->SetClientData(this);
    cb->SetCallback([](vtkObject *, unsigned long, void *self, void *data) {
      Errors *e = static_cast<Errors *>(self);
      ++e->n;
      e->last = data ? static_cast<const char *>(data) : "";
    });
    o->AddObserver(vtkCommand::ErrorEvent, cb);
  }
};

vtkSmartPointer<vtkStructuredGrid> Read(vtkXMLStructuredGridReader *r, const std::string &path,
                                        int *errors, std::string *last) {
  Errors e(r);
  r->SetFileName(path.c_str());
  r->Update();
  *errors = e.n;
  *last = e.last;
  return e.n ? nullptr : vtkSmartPointer<vtkStructuredGrid>(r->GetOutput());
}

} // namespace

int main(int argc, char **argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: test_xml_deferral DATA_DIR PHX_TOOL [--require-deferral]\n");
    return 2;
  }
  const std::string data = argv[1], phx = argv[2];
  const bool require = argc > 3 && std::strcmp(argv[3], "--require-deferral") == 0;
  // Appended, base64, zlib: a file that VTK 9.1/9.2 cannot read with deferral on.
  const std::string vts = data + "/combustor-multiblock-vts/multicomb_0.vts";
  struct stat st;
  if (stat(vts.c_str(), &st) != 0) {
    std::printf("skip: no %s\n", vts.c_str());
    return 77;
  }
  vtkOutputWindow::GetInstance()->SetDisplayModeToNever(); // errors are counted, not shown

  typedef const char *(*VersionFn)();
  VersionFn version = reinterpret_cast<VersionFn>(dlsym(RTLD_DEFAULT, "XML_ExpatVersion"));
  Dl_info where;
  std::memset(&where, 0, sizeof where);
  if (version) {
    dladdr(reinterpret_cast<void *>(version), &where);
  }
  const bool deferral = phx_xml_expat_has_reparse_deferral() != 0;
  std::printf("expat: %s from %s\n", version ? version() : "(not found)",
              where.dli_fname ? where.dli_fname : "?");
  std::printf(deferral ? "this expat has reparse deferral; the workaround is active\n"
                       : "this expat has no reparse deferral; the workaround is inactive\n");
  CHECK(deferral || !require, "--require-deferral: the loaded expat has no reparse deferral");

  int ext[6];
  CHECK(WholeExtent(vts, ext), "no WholeExtent in %s", vts.c_str());
  const long nx = ext[1] - ext[0] + 1, ny = ext[3] - ext[2] + 1, nz = ext[5] - ext[4] + 1;

  // The workaround's reader: the grid, with its arrays.
  int errors = 0;
  std::string last;
  vtkSmartPointer<vtkXMLStructuredGridReader> fixed = phx_xml_structured_grid_reader();
  vtkSmartPointer<vtkStructuredGrid> got = Read(fixed, vts, &errors, &last);
  CHECK(got && errors == 0, "phx_xml_structured_grid_reader: %d errors (%s)", errors, last.c_str());
  if (got) {
    int dims[3];
    got->GetDimensions(dims);
    CHECK(dims[0] == nx && dims[1] == ny && dims[2] == nz,
          "dimensions %dx%dx%d, the file's WholeExtent says %ldx%ldx%ld", dims[0], dims[1], dims[2],
          nx, ny, nz);
    vtkDataArray *density = got->GetPointData()->GetArray("Density");
    CHECK(density && density->GetNumberOfTuples() == nx * ny * nz,
          "point array Density with one value per point");
    CHECK(got->GetNumberOfPoints() == nx * ny * nz, "%lld points",
          static_cast<long long>(got->GetNumberOfPoints()));
  }

  // VTK's stock reader: the bug under deferral (VTK fixed it after 9.2), else the same grid.
  vtkNew<vtkXMLStructuredGridReader> stock;
  const vtkLogger::Verbosity verbosity = vtkLogger::GetCurrentVerbosityCutoff();
  vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF); // its expected errors
  vtkSmartPointer<vtkStructuredGrid> plain = Read(stock, vts, &errors, &last);
  vtkLogger::SetStderrVerbosity(verbosity);
  const size_t colon = last.rfind("): ");
  last = colon == std::string::npos ? last : last.substr(colon + 3);
  last.erase(last.find_last_not_of('\n') + 1);
  if (deferral && VTK_VERSION_NUMBER < VTK_VERSION_CHECK(9, 3, 0)) {
    CHECK(!plain,
          "VTK %s's stock reader read the file under reparse deferral: this file no "
          "longer shows the bug, so this test proves nothing",
          VTK_VERSION);
    std::printf("stock vtkXMLStructuredGridReader: %s\n",
                plain ? "read the file" : ("fails: " + last).c_str());
  } else {
    CHECK(plain, "the stock reader fails without deferral: %s", last.c_str());
    if (plain && got) {
      vtkDataArray *a = got->GetPoints()->GetData(), *b = plain->GetPoints()->GetData();
      bool same = a->GetNumberOfValues() == b->GetNumberOfValues();
      for (vtkIdType i = 0; same && i < a->GetNumberOfValues(); ++i) {
        same = a->GetVariantValue(i) == b->GetVariantValue(i);
      }
      CHECK(same, "the two readers' points differ");
    }
  }

  // phx_grid_read (phx_vtkio, the phx tool's loader).
  phx_grid grid;
  std::memset(&grid, 0, sizeof grid);
  char err[1024] = "";
  const int status = phx_grid_read(&grid, vts.c_str(), nullptr, err, sizeof err);
  CHECK(status == PHX_OK, "phx_grid_read: %s", err);
  if (status == PHX_OK) {
    CHECK(grid.nblocks == 1 && grid.blocks[0].dims[0] == nx && grid.blocks[0].dims[1] == ny &&
              grid.blocks[0].dims[2] == nz,
          "phx_grid_read: %zu blocks, not one of %ldx%ldx%ld", grid.nblocks, nx, ny, nz);
  }
  phx_grid_free(&grid);

  // `phx stats` in a child process: its cell count.
  const std::string cmd = "'" + phx + "' stats '" + vts + "' 2>&1";
  std::string out;
  if (FILE *p = popen(cmd.c_str(), "r")) {
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) {
      out.append(buf, n);
    }
    const int rc = pclose(p);
    CHECK(WIFEXITED(rc) && WEXITSTATUS(rc) == 0, "phx stats exits %d: %s", rc, out.c_str());
  } else {
    CHECK(false, "cannot run %s", cmd.c_str());
  }
  const long cells = (nx - 1) * (ny - 1) * (nz - 1);
  const size_t at = out.find("\"total\":");
  CHECK(at != std::string::npos && std::atol(out.c_str() + at + 8) == cells,
        "phx stats: total is not %ld cells", cells);

  // `phx export` writes inline data, which VTK's stock reader takes under any expat (so do
  // ParaView 5.11 and the ParaView tests, which read such files with ParaView's reader).
  char tmpl[] = "/tmp/phx-xml-deferral-XXXXXX";
  if (mkdtemp(tmpl)) {
    const std::string shell = std::string(tmpl) + "/shell.vts";
    const std::string exp = "'" + phx + "' export gen:shell -o '" + shell + "'";
    CHECK(std::system(exp.c_str()) == 0, "%s failed", exp.c_str());
    std::ifstream in(shell, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(!text.empty() && text.find("<AppendedData") == std::string::npos,
          "phx export wrote appended data (or nothing) to %s", shell.c_str());
    vtkNew<vtkXMLStructuredGridReader> stock2;
    vtkSmartPointer<vtkStructuredGrid> exported = Read(stock2, shell, &errors, &last);
    CHECK(exported && exported->GetNumberOfCells() > 0,
          "VTK's stock reader cannot read phx export's file: %s", last.c_str());
    std::remove(shell.c_str());
    rmdir(tmpl);
  } else {
    CHECK(false, "cannot make a directory under /tmp");
  }

  std::printf("%d checks, %d failed\n", check_checks, check_failures);
  return check_failures ? 1 : 0;
}
