// phx_io.cxx - structured-grid files into phx_block arrays through VTK's IO readers.
// The adapter only copies points and data arrays out of VTK objects; it holds no geometry.
#include "phx_io.h"
#include "phx_io_internal.h"
#include "phx_xml_reader.h"

#include <vtkAlgorithm.h>
#include <vtkBase64Utilities.h>
#include <vtkCGNSReader.h>
#include <vtkCallbackCommand.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkCompositeDataIterator.h>
#include <vtkCompositeDataSet.h>
#include <vtkDataArray.h>
#include <vtkDataObject.h>
#include <vtkDataObjectTypes.h>
#include <vtkDataSet.h>
#include <vtkDataSetAttributes.h>
#include <vtkDataSetReader.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkInformation.h>
#include <vtkLogger.h>
#include <vtkMultiBlockPLOT3DReader.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOutputWindow.h>
#include <vtkPlot3DMetaReader.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkSmartPointer.h>
#include <vtkStreamingDemandDrivenPipeline.h>
#include <vtkStructuredGrid.h>
#include <vtkStructuredGridReader.h>
#include <vtkType.h>
#include <vtkXMLStructuredGridWriter.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#ifdef PHX_HAVE_ZLIB
#include <zlib.h>
#endif

namespace {

// ------------------------------------------------------------------ messages

// What a reader says may quote the file's bytes (vtkDataReader echoes the token it did not
// understand, e.g. "Unsupported data type: ..."), so a hostile file could put control
// sequences or a megabyte on the terminal. Every captured message goes through here: bytes
// outside printable ASCII become \xNN, and the text is cut at kMaxMessage characters
// (ending in "...").
constexpr size_t kMaxMessage = 200;
constexpr size_t kMaxExplanation = 400; // a whole error's text after "FILE: "

std::string Printable(const std::string &text) {
  std::string out;
  size_t cut = 0; // the longest prefix of whole characters that leaves room for "..."
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    char piece[8];
    if (c >= 0x20 && c < 0x7f) {
      piece[0] = static_cast<char>(c);
      piece[1] = 0;
    } else {
      std::snprintf(piece, sizeof(piece), "\\x%02x", c);
    }
    out += piece;
    if (out.size() <= kMaxMessage - 3) {
      cut = out.size();
    } else if (out.size() > kMaxMessage) {
      return out.substr(0, cut) + "...";
    }
  }
  return out;
}

// VTK messages arrive as "ERROR: In file.cxx, line N\nvtkClass (0x...): text\n\n", with
// some readers adding more lines. Keep the text on one line, without the source location
// and the object prefix.
std::string OneLine(const char *text) {
  std::string out;
  const char *p = text ? text : "";
  while (*p) {
    const char *e = std::strchr(p, '\n');
    std::string line = e ? std::string(p, e) : std::string(p);
    p = e ? e + 1 : p + line.size();
    for (char &c : line) {
      if (c == '\r' || c == '\t' || c == '\f' || c == '\v') {
        c = ' ';
      }
    }
    size_t b = line.find_first_not_of(' ');
    if (b == std::string::npos) {
      continue;
    }
    line.erase(0, b);
    line.erase(line.find_last_not_of(' ') + 1);
    static const char *const kHeaders[] = {"ERROR: In ", "Warning: In ", "Generic Warning: In ",
                                           "Debug: In "};
    bool header = false;
    for (const char *h : kHeaders) {
      header = header || line.compare(0, std::strlen(h), h) == 0;
    }
    if (header) {
      continue;
    }
    // "vtkSomeClass (0x55d0c1a0): " or "(nullptr): "
    size_t open = line.find(" (0x");
    size_t close = line.find("): ");
    if (open != std::string::npos && close != std::string::npos && open < close &&
        line.find(' ') == open) {
      line.erase(0, close + 3);
    } else if (line.compare(0, 11, "(nullptr): ") == 0) {
      line.erase(0, 11);
    }
    if (!out.empty()) {
      out += ' ';
    }
    out += line;
  }
  return Printable(out);
}

// Some readers report a failed read only as a warning, e.g. vtkDataReader's "Error reading
// ascii data. Possible mismatch of datasize with declaration." on a truncated file.
bool IsErrorLike(const std::string &line) {
  static const char *const kWords[] = {"error",   "Error",   "ERROR",    "premature", "Premature",
                                       "corrupt", "truncat", "mismatch", "Mismatch"};
  for (const char *w : kWords) {
    if (line.find(w) != std::string::npos) {
      return true;
    }
  }
  return false;
}

struct Messages {
  std::vector<std::string> reader;   // errors the reader itself raised
  std::vector<std::string> errors;   // errors from any VTK object
  std::vector<std::string> warnings; // warnings from any VTK object

  void Clear() {
    reader.clear();
    errors.clear();
    warnings.clear();
  }
  bool AnyError() const { return !reader.empty() || !errors.empty(); }

  // The most telling line: the reader's own first error, else the first error that is
  // not the executive's "returned failure for request" echo, else the first warning.
  std::string First() const {
    if (!reader.empty()) {
      return reader.front();
    }
    for (const std::string &e : errors) {
      if (e.find("returned failure for request") == std::string::npos) {
        return e;
      }
    }
    if (!errors.empty()) {
      return errors.front();
    }
    if (!warnings.empty()) {
      return warnings.front();
    }
    return std::string();
  }
};

// An output window that records messages and prints nothing.
class CaptureWindow : public vtkOutputWindow {
public:
  static CaptureWindow *New();
  vtkTypeMacro(CaptureWindow, vtkOutputWindow);

  void DisplayText(const char *) override {}
  void DisplayErrorText(const char *text) override {
    if (this->Sink) {
      this->Sink->errors.push_back(OneLine(text));
    }
  }
  void DisplayWarningText(const char *text) override {
    if (this->Sink) {
      std::string line = OneLine(text);
      (IsErrorLike(line) ? this->Sink->errors : this->Sink->warnings).push_back(line);
    }
  }
  void DisplayGenericWarningText(const char *text) override { this->DisplayWarningText(text); }
  void DisplayDebugText(const char *) override {}

  Messages *Sink = nullptr;

protected:
  CaptureWindow() = default;
  ~CaptureWindow() override = default;

private:
  CaptureWindow(const CaptureWindow &) = delete;
  void operator=(const CaptureWindow &) = delete;
};
vtkStandardNewMacro(CaptureWindow);

// For the duration of a read: VTK's messages go to a CaptureWindow, and vtkLogger (which
// prints every error to stderr itself, before the output window sees it) is silenced.
class QuietVTK {
public:
  explicit QuietVTK(Messages *sink) {
    this->Previous = vtkOutputWindow::GetInstance();
    vtkNew<CaptureWindow> window;
    window->Sink = sink;
    vtkOutputWindow::SetInstance(window);
    // vtkLogger has no getter for the stderr level; with no log files or callbacks, the
    // current cutoff is that level.
    this->Verbosity = vtkLogger::GetCurrentVerbosityCutoff();
    vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
  }
  ~QuietVTK() {
    vtkLogger::SetStderrVerbosity(this->Verbosity);
    vtkOutputWindow::SetInstance(this->Previous);
  }

private:
  vtkSmartPointer<vtkOutputWindow> Previous;
  vtkLogger::Verbosity Verbosity;
  QuietVTK(const QuietVTK &) = delete;
  void operator=(const QuietVTK &) = delete;
};

// A reader that aborts (Debian builds VTK with its assertions on, and a damaged PLOT3D
// file fails one in vtkMultiBlockPLOT3DReader::ReadMesh) would end the process with
// SIGABRT and its message lost in the captured stderr. While a read runs, SIGABRT instead
// prints one line, the file and the captured message, to the real stderr and exits with
// status 2. Only async-signal-safe calls (pread, write, _exit) run in the handler.
namespace abort_guard {
bool enabled = true; // phx_io_set_abort_guard
volatile sig_atomic_t captured = -1, saved = -1;
char prefix[600];
size_t prefixLength = 0;

void Put(int fd, const char *text, size_t n) {
  while (n > 0) {
    const ssize_t w = write(fd, text, n);
    if (w <= 0) {
      return;
    }
    text += w;
    n -= static_cast<size_t>(w);
  }
}

extern "C" void OnAbort(int) {
  const int out = saved >= 0 ? saved : 2;
  Put(out, prefix, prefixLength);
  char buf[300];
  const ssize_t n = captured >= 0 ? pread(captured, buf, sizeof buf, 0) : 0;
  size_t len = 0;
  while (n > 0 && len < static_cast<size_t>(n) && buf[len] != '\n') {
    buf[len] = buf[len] >= 32 && buf[len] < 127 ? buf[len] : '?';
    ++len;
  }
  if (len == 0) {
    static const char kNone[] = "it printed nothing";
    Put(out, kNone, sizeof kNone - 1);
  } else {
    Put(out, buf, len);
  }
  Put(out, "\n", 1);
  _exit(2);
}
} // namespace abort_guard

// Libraries under the readers (the CGNS library's ADF core, HDF5) print to stderr
// themselves. For the read, file descriptor 2 goes to a temporary file, whose first line
// is kept for the message; an abort meanwhile is reported from it (abort_guard).
class StderrCapture {
public:
  explicit StderrCapture(const std::string &path) {
    std::fflush(stderr);
    this->File = std::tmpfile();
    if (!this->File) {
      return;
    }
    this->Saved = dup(2);
    if (this->Saved >= 0 && dup2(fileno(this->File), 2) < 0) {
      close(this->Saved);
      this->Saved = -1;
    }
    const std::string text = "phx: " + path + ": the file's reader aborted (a damaged file?): ";
    abort_guard::prefixLength = std::min(text.size(), sizeof abort_guard::prefix);
    std::memcpy(abort_guard::prefix, text.data(), abort_guard::prefixLength);
    abort_guard::captured = fileno(this->File);
    abort_guard::saved = this->Saved;
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = abort_guard::OnAbort;
    sigemptyset(&sa.sa_mask);
    this->Guarded = abort_guard::enabled && sigaction(SIGABRT, &sa, &this->Previous) == 0;
  }
  ~StderrCapture() { this->Finish(); }

  // Restores stderr and returns the first non-empty line written to it meanwhile.
  std::string Finish() {
    std::string first;
    if (this->Guarded) {
      sigaction(SIGABRT, &this->Previous, nullptr);
      this->Guarded = false;
      abort_guard::captured = abort_guard::saved = -1;
    }
    if (this->Saved >= 0) {
      std::fflush(stderr);
      dup2(this->Saved, 2);
      close(this->Saved);
      this->Saved = -1;
      std::rewind(this->File);
      char line[1024];
      while (first.empty() && std::fgets(line, sizeof(line), this->File)) {
        first = OneLine(line);
      }
    }
    if (this->File) {
      std::fclose(this->File);
      this->File = nullptr;
    }
    return first;
  }

private:
  FILE *File = nullptr;
  int Saved = -1;
  bool Guarded = false;
  struct sigaction Previous;
  StderrCapture(const StderrCapture &) = delete;
  void operator=(const StderrCapture &) = delete;
};

void OnReaderMessage(vtkObject *, unsigned long event, void *clientData, void *callData) {
  Messages *m = static_cast<Messages *>(clientData);
  std::string line = OneLine(static_cast<const char *>(callData));
  if (event == vtkCommand::ErrorEvent || IsErrorLike(line)) {
    m->reader.push_back(line);
  } else {
    m->warnings.push_back(line);
  }
}

// Runs the information pass, then (unless it reported an error) the data pass. Stopping
// after a failed information pass matters: vtkMultiBlockPLOT3DReader reports a failed
// format detection there but would go on to read with half-detected settings.
// between: optional set-up that needs the information pass (e.g. CGNS base selection).
bool RunReader(vtkAlgorithm *reader, Messages &m, const std::function<void()> &between) {
  vtkNew<vtkCallbackCommand> cb;
  cb->SetCallback(OnReaderMessage);
  cb->SetClientData(&m);
  unsigned long e = reader->AddObserver(vtkCommand::ErrorEvent, cb);
  unsigned long w = reader->AddObserver(vtkCommand::WarningEvent, cb);
  m.Clear();
  reader->UpdateInformation();
  if (!m.AnyError()) {
    if (between) {
      between();
    }
    reader->Update();
  }
  reader->RemoveObserver(e);
  reader->RemoveObserver(w);
  return !m.AnyError();
}

// ------------------------------------------------------------------- results

// One data array as kept: the grid's phx_grid_array entries point into these.
struct ArrayData {
  std::string name;
  int association = PHX_POINT_DATA;
  int components = 1;
  std::vector<double> values;
};

struct Storage {
  std::vector<std::vector<double>> xyz;
  std::vector<phx_block> blocks;
  std::vector<std::vector<ArrayData>> data;        // data[b]: block b's arrays
  std::vector<std::vector<phx_grid_array>> arrays; // the views handed out, per block
  std::vector<phx_grid_array *> arrayPtrs;         // phx_grid::arrays
  std::vector<size_t> arrayCounts;                 // phx_grid::narrays
};

struct Failure {
  int status = PHX_OK;
  std::string where; // the file to name
  std::string what;
};

Failure Fail(int status, const std::string &where, const std::string &what) {
  Failure f;
  f.status = status;
  f.where = where;
  f.what = what.empty() ? std::string("VTK could not read the file") : what;
  return f;
}

void ReplaceAll(std::string &s, const std::string &from, const std::string &to) {
  if (from.empty()) {
    return;
  }
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) {
    s.replace(at, from.size(), to);
  }
}

void WriteError(char *err, size_t errlen, const std::string &where, const std::string &what) {
  if (!err || errlen == 0) {
    return;
  }
  // One printable line: a reader's message may quote the damaged file's own bytes (control
  // characters, bytes of no encoding), which would garble a terminal; the file name is the
  // user's and is kept as given, but for line breaks.
  std::string said = what;
  for (char &c : said) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '\n' || c == '\r' || c == '\t') {
      c = ' ';
    } else if (u < 0x20 || u >= 0x7f) {
      c = '?';
    }
  }
  // Bounded, whatever a file made the message quote (a name, an attribute's text).
  if (said.size() > kMaxExplanation) {
    said = said.substr(0, kMaxExplanation - 3) + "...";
  }
  std::string line = where + ": " + said;
  for (char &c : line) {
    if (c == '\n' || c == '\r' || c == '\t') {
      c = ' ';
    }
  }
  std::snprintf(err, errlen, "%s", line.c_str());
}

// ---------------------------------------------------------------- file checks

std::string Lower(std::string s) {
  for (char &c : s) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return s;
}

bool EndsWith(const std::string &s, const char *suffix) {
  size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

// The extension of the file name part, lower case, with its dot ("" when none).
std::string Extension(const std::string &path) {
  size_t slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  size_t dot = name.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? std::string() : Lower(name.substr(dot));
}

bool CheckFile(const std::string &path, Failure &f) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) {
    f = Fail(PHX_E_IO, path, std::strerror(errno));
    return false;
  }
  if (S_ISDIR(st.st_mode)) {
    f = Fail(PHX_E_IO, path, "is a directory");
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    f = Fail(PHX_E_IO, path, "not a regular file");
    return false;
  }
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    f = Fail(PHX_E_IO, path, std::strerror(errno));
    return false;
  }
  std::fclose(fp);
  if (st.st_size == 0) {
    f = Fail(PHX_E_FORMAT, path, "empty file");
    return false;
  }
  return true;
}

// True when the first 4 KiB are printable ASCII and white space, as in a formatted PLOT3D
// file; binary PLOT3D starts with small integers, hence zero bytes.
bool LooksLikeText(const std::string &path) {
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return false;
  }
  unsigned char buf[4096];
  size_t n = std::fread(buf, 1, sizeof(buf), fp);
  std::fclose(fp);
  for (size_t i = 0; i < n; ++i) {
    unsigned char c = buf[i];
    if (!(c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v' || (c >= 32 && c < 127))) {
      return false;
    }
  }
  return n > 0;
}

// A temporary file that is removed when this goes out of scope.
struct TempFile {
  std::string path;
  ~TempFile() {
    if (!path.empty()) {
      unlink(path.c_str());
    }
  }
};

// Unpacks a gzip file into a new temporary file whose name ends like the original minus
// ".gz", so the format can still be chosen by extension.
bool Gunzip(const std::string &path, TempFile &tmp, Failure &f) {
#ifdef PHX_HAVE_ZLIB
  std::string inner = path.substr(0, path.size() - 3);
  std::string ext = Extension(inner);
  const char *dir = std::getenv("TMPDIR");
  std::string templ = std::string(dir && *dir ? dir : "/tmp") + "/phx-XXXXXX" + ext;
  std::vector<char> name(templ.begin(), templ.end());
  name.push_back('\0');
  int fd = mkstemps(name.data(), static_cast<int>(ext.size()));
  if (fd < 0) {
    f = Fail(PHX_E_IO, path,
             std::string("cannot create a temporary file to unpack into: ") + std::strerror(errno));
    return false;
  }
  tmp.path = name.data();
  gzFile gz = gzopen(path.c_str(), "rb");
  if (!gz) {
    close(fd);
    f = Fail(PHX_E_IO, path, "cannot open for gzip decompression");
    return false;
  }
  std::vector<char> buf(1 << 16);
  for (;;) {
    int n = gzread(gz, buf.data(), static_cast<unsigned>(buf.size()));
    if (n < 0) {
      int code = 0;
      const char *msg = gzerror(gz, &code);
      f = Fail(code == Z_ERRNO ? PHX_E_IO : PHX_E_FORMAT, path,
               std::string("gzip decompression failed: ") + (msg ? msg : "unknown error"));
      gzclose(gz);
      close(fd);
      return false;
    }
    if (n == 0) {
      break;
    }
    for (ssize_t done = 0; done < n;) {
      ssize_t w = write(fd, buf.data() + done, static_cast<size_t>(n - done));
      if (w < 0) {
        f = Fail(PHX_E_IO, path,
                 std::string("cannot write the unpacked copy: ") + std::strerror(errno));
        gzclose(gz);
        close(fd);
        return false;
      }
      done += w;
    }
  }
  int code = Z_OK;
  const char *msg = gzerror(gz, &code);
  if (code != Z_OK) {
    // zlib reports a truncated stream only here, after returning what it could.
    std::string text = msg && *msg ? msg : "unknown error";
    if (text.compare(0, path.size() + 2, path + ": ") == 0) {
      text.erase(0, path.size() + 2);
    }
    f = Fail(PHX_E_FORMAT, path, "gzip decompression failed: " + text);
    gzclose(gz);
    close(fd);
    return false;
  }
  gzclose(gz);
  if (close(fd) != 0) {
    f = Fail(PHX_E_IO, path,
             std::string("cannot write the unpacked copy: ") + std::strerror(errno));
    return false;
  }
  struct stat st;
  if (stat(tmp.path.c_str(), &st) != 0 || st.st_size == 0) {
    f = Fail(PHX_E_FORMAT, path, "gzip file unpacks to nothing");
    return false;
  }
  return true;
#else
  (void)tmp;
  f = Fail(PHX_E_FORMAT, path, "gzip-compressed; unpack it with gzip -dc");
  return false;
#endif
}

// ------------------------------------------------------------ header claims
//
// VTK's readers allocate what a file's header claims before reading a value, and abort
// (uncaught bad_alloc or length_error) or crawl through gigabytes of zeros when the claim
// is absurd. So the header is read here first and compared with what the file can hold:
// its size for raw data, and at most kZlibRatio times its size for zlib-compressed data
// (deflate's ceiling: a 258-byte match per 2 bits gives about 1032:1). A file that passes
// still has its claim checked against the memory budget.

const double kZlibRatio = 1032.0;

// "19 KB", "1.0 GB": decimal units, 2 significant digits are enough to see the gap.
std::string Bytes(double b) {
  static const char *const kUnit[] = {"bytes", "KB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (b >= 1000.0 && u < 6) {
    b /= 1000.0;
    ++u;
  }
  char s[64];
  std::snprintf(s, sizeof s, u == 0 ? "%.0f %s" : b < 10 ? "%.1f %s" : "%.0f %s", b, kUnit[u]);
  return s;
}

std::string Count(double n) {
  char s[64];
  std::snprintf(s, sizeof s, n < 1e6 ? "%.0f" : "%.2g", n);
  return s;
}

// What a file's header claims, once parsed: memory is the loader's lower estimate of the
// bytes the read takes (VTK's copy plus the grid's doubles).
struct Claim {
  double memory = 0;
};

// The bytes of a VTK type name ("Float32", "float", "unsigned_char", ...); 0 if unknown.
int TypeBytes(std::string t) {
  t = Lower(t);
  static const struct {
    const char *name;
    int bytes;
  } kTypes[] = {{"int8", 1},          {"uint8", 1},     {"char", 1},
                {"unsigned_char", 1}, {"bit", 1},       {"int16", 2},
                {"uint16", 2},        {"short", 2},     {"unsigned_short", 2},
                {"int32", 4},         {"uint32", 4},    {"int", 4},
                {"unsigned_int", 4},  {"float32", 4},   {"float", 4},
                {"int64", 8},         {"uint64", 8},    {"long", 8},
                {"unsigned_long", 8}, {"vtkidtype", 8}, {"vtktypeint64", 8},
                {"vtktypeuint64", 8}, {"float64", 8},   {"double", 8}};
  for (const auto &k : kTypes) {
    if (t == k.name) {
      return k.bytes;
    }
  }
  return 0;
}

// The value of attribute `name` in the text of one XML start tag (between '<' and '>'),
// or "" when absent. Tolerant: either quote, any spacing, no entity decoding (the
// attributes read here are numbers and words).
std::string Attribute(const std::string &tag, const char *name) {
  const size_t n = std::strlen(name);
  for (size_t at = tag.find(name); at != std::string::npos; at = tag.find(name, at + 1)) {
    if (at == 0 || !std::isspace(static_cast<unsigned char>(tag[at - 1]))) {
      continue;
    }
    size_t p = at + n;
    while (p < tag.size() && std::isspace(static_cast<unsigned char>(tag[p]))) ++p;
    if (p >= tag.size() || tag[p] != '=') {
      continue;
    }
    ++p;
    while (p < tag.size() && std::isspace(static_cast<unsigned char>(tag[p]))) ++p;
    if (p >= tag.size() || (tag[p] != '"' && tag[p] != '\'')) {
      continue;
    }
    const size_t end = tag.find(tag[p], p + 1);
    return end == std::string::npos ? tag.substr(p + 1) : tag.substr(p + 1, end - p - 1);
  }
  return std::string();
}

// "x0 x1 y0 y1 z0 z1" into points per axis. False when it is not six integers; a range
// outside VTK's int is reported in why.
bool ParseExtent(const std::string &text, long long e[6], double n[3], std::string &why) {
  const char *p = text.c_str();
  for (int k = 0; k < 6; ++k) {
    char *end;
    errno = 0;
    e[k] = std::strtoll(p, &end, 10);
    if (end == p) {
      return false;
    }
    if (errno == ERANGE || e[k] > INT32_MAX || e[k] < INT32_MIN) {
      why = "the extent \"" + Printable(text) + "\" is outside the range of VTK's int indices";
      return false;
    }
    p = end;
  }
  for (int a = 0; a < 3; ++a) {
    n[a] = e[2 * a + 1] >= e[2 * a] ? double(e[2 * a + 1] - e[2 * a] + 1) : 0.0;
  }
  return true;
}

std::string ExtentText(const long long e[6]) {
  char s[160];
  std::snprintf(s, sizeof s, "%lld..%lld x %lld..%lld x %lld..%lld", e[0], e[1], e[2], e[3], e[4],
                e[5]);
  return s;
}

// The block count that opens a zlib-compressed array's header (header_type, 4 or 8 bytes,
// little- or big-endian), from raw bytes or base64 text; -1 when there are too few. VTK
// allocates the header's block sizes from it before it reads them.
double CompressedBlocks(const std::string &bytes, bool base64, int intBytes, bool big) {
  unsigned char b[12] = {0};
  size_t n = 0;
  if (base64) {
    // The header is encoded on its own; its first int is in the first 8 or 12 characters.
    std::string chars;
    for (size_t k = 0; k < bytes.size() && chars.size() < 16; ++k) {
      if (!std::isspace(static_cast<unsigned char>(bytes[k]))) {
        chars += bytes[k];
      }
    }
    n = vtkBase64Utilities::DecodeSafely(reinterpret_cast<const unsigned char *>(chars.data()),
                                         chars.size() / 4 * 4, b, sizeof b);
  } else {
    n = std::min(bytes.size(), sizeof b);
    std::memcpy(b, bytes.data(), n);
  }
  if (n < size_t(intBytes)) {
    return -1;
  }
  double v = 0;
  for (int k = 0; k < intBytes; ++k) {
    v = v * 256 + b[big ? k : intBytes - 1 - k];
  }
  return v;
}

// Checks a .vts file's claims: the WholeExtent and Piece extents against the bytes their
// points' coordinates take at the least, and the arrays declared in the first kScan bytes
// (or up to <AppendedData>, where binary starts). Arrays declared later are left out, so
// the estimate stays a lower bound. A zlib-compressed array's block count (the first int
// of its header, inline or appended) must fit in the file: VTK allocates the blocks'
// sizes from it before reading them. A file that is not XML is left to VTK's message.
bool CheckVtsClaims(const std::string &path, double size, Claim &c, std::string &why) {
  const size_t kScan = 1 << 20;
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return true;
  }
  std::unique_ptr<FILE, int (*)(FILE *)> closer(fp, std::fclose);
  std::string text(kScan, '\0');
  text.resize(std::fread(&text[0], 1, kScan, fp));
  const size_t appended = text.find("<AppendedData");
  double dataAt = -1; // the file offset of the appended data, after its '_'
  bool appendedBase64 = false;
  if (appended != std::string::npos) {
    const size_t mark = text.find('_', appended);
    const size_t close = text.find('>', appended);
    if (mark != std::string::npos && close < mark) {
      dataAt = double(mark + 1);
      appendedBase64 =
          Lower(Attribute(text.substr(appended + 1, close - appended - 1), "encoding")) == "base64";
    }
    text.resize(appended);
  }
  // 64 bytes of the appended data from offset at (fewer at the file's end).
  auto appendedBytes = [&](double at) {
    std::string bytes(64, '\0');
    const double from = dataAt + at;
    if (dataAt < 0 || !(at >= 0) || from >= size ||
        fseeko(fp, static_cast<off_t>(from), SEEK_SET) != 0) {
      return std::string();
    }
    bytes.resize(std::fread(&bytes[0], 1, bytes.size(), fp));
    return bytes;
  };
  bool compressed = false, haveWhole = false, big = false;
  int intBytes = 4; // header_type
  // A compressed array's block count: VTK allocates its block sizes (intBytes each)
  // before it reads them, so the count must fit in the file.
  auto blocksFit = [&](double blocks, const std::string &name) {
    if (blocks * intBytes <= size) {
      return true;
    }
    why = "the compressed array " + (name.empty() ? "" : Printable(name) + " ") + "claims " +
          Count(blocks) + " blocks, whose sizes alone take " + Bytes(blocks * intBytes) +
          "; the file holds " + Bytes(size);
    return false;
  };
  long long whole[6] = {0, 0, 0, 0, 0, 0};
  double wholeN[3] = {0, 0, 0};
  double piecePoints = 0, pieceCells = 0; // the current piece
  double fileMin = 0;                     // bytes the declared data takes at the least
  double coordMin = 0;                    // of which the points' coordinates
  double memory = 0;                      // the read's estimate over the whole extent
  int pieces = 0;
  int section = 0; // 0 none, 1 Points, 2 PointData, 3 CellData
  for (size_t lt = text.find('<'); lt != std::string::npos; lt = text.find('<', lt + 1)) {
    const size_t gt = text.find('>', lt);
    if (gt == std::string::npos) {
      break;
    }
    const std::string tag = text.substr(lt + 1, gt - lt - 1);
    size_t nameEnd = 0;
    while (nameEnd < tag.size() && !std::isspace(static_cast<unsigned char>(tag[nameEnd])) &&
           tag[nameEnd] != '/') {
      ++nameEnd;
    }
    const std::string name = tag.substr(0, nameEnd);
    if (name == "VTKFile") {
      compressed = !Attribute(tag, "compressor").empty();
      intBytes = Lower(Attribute(tag, "header_type")) == "uint64" ? 8 : 4;
      big = Lower(Attribute(tag, "byte_order")) == "bigendian";
    } else if (name == "StructuredGrid") {
      const std::string we = Attribute(tag, "WholeExtent");
      if (!we.empty() && !(haveWhole = ParseExtent(we, whole, wholeN, why)) && !why.empty()) {
        return false;
      }
    } else if (name == "Piece") {
      long long e[6];
      double n[3];
      const std::string pe = Attribute(tag, "Extent");
      if (pe.empty() || !ParseExtent(pe, e, n, why)) {
        if (!why.empty()) {
          return false;
        }
        continue;
      }
      piecePoints = n[0] * n[1] * n[2];
      pieceCells = std::max(n[0] - 1, 1.0) * std::max(n[1] - 1, 1.0) * std::max(n[2] - 1, 1.0);
      ++pieces;
      if (!haveWhole) {
        std::memcpy(whole, e, sizeof whole);
        std::memcpy(wholeN, n, sizeof wholeN);
        haveWhole = true;
      }
    } else if (name == "Points") {
      section = 1;
    } else if (name == "PointData") {
      section = 2;
    } else if (name == "CellData") {
      section = 3;
    } else if (name == "/Points" || name == "/PointData" || name == "/CellData") {
      section = 0;
    } else if (name == "DataArray" && section != 0 && pieces > 0) {
      const std::string nc = Attribute(tag, "NumberOfComponents");
      const double comps =
          nc.empty() ? (section == 1 ? 3.0 : 1.0) : std::strtod(nc.c_str(), nullptr);
      const int tb = TypeBytes(Attribute(tag, "type"));
      const std::string format = Lower(Attribute(tag, "format"));
      const double typeBytes = tb > 0 ? tb : 1;
      // The fewest bytes one value takes in the file: "0 " in ascii; base64 grows binary
      // by 4/3; raw appended data is the type's size; zlib divides by at most kZlibRatio.
      double perValue = format == "ascii"    ? 2.0
                        : format == "binary" ? typeBytes * 4 / 3
                                             : typeBytes;
      if (compressed && format != "ascii") {
        perValue /= kZlibRatio;
      }
      const double tuples = section == 3 ? pieceCells : piecePoints;
      const double wholeTuples = section == 3
                                     ? std::max(wholeN[0] - 1, 1.0) * std::max(wholeN[1] - 1, 1.0) *
                                           std::max(wholeN[2] - 1, 1.0)
                                     : wholeN[0] * wholeN[1] * wholeN[2];
      if (!(comps >= 1)) {
        continue; // VTK's own message
      }
      if (section == 1) {
        // The output's points span the whole extent, read or not: the file must hold them.
        const double pts = std::max(wholeTuples, tuples);
        coordMin += pts * comps * perValue;
        const double bound = compressed ? size * kZlibRatio : size;
        if (coordMin > size) {
          why = "the extent " + ExtentText(whole) + " claims " + Count(pts) + " points of " +
                Count(comps) + " components (" + Bytes(pts * comps * typeBytes) +
                " of coordinates); a " + Bytes(size) + " file holds at most " + Bytes(bound);
          return false;
        }
      }
      if (compressed && (format == "binary" || format == "appended")) {
        const std::string arrayName = Attribute(tag, "Name");
        double blocks = -1;
        if (format == "binary") {
          blocks = CompressedBlocks(text.substr(gt + 1, 64), true, intBytes, big);
        } else {
          blocks = CompressedBlocks(
              appendedBytes(std::strtod(Attribute(tag, "offset").c_str(), nullptr)), appendedBase64,
              intBytes, big);
        }
        if (blocks >= 0 && !blocksFit(blocks, arrayName)) {
          return false;
        }
      }
      fileMin += tuples * comps * perValue;
      memory += wholeTuples * comps * (typeBytes + 8.0);
    }
  }
  if (fileMin > size) {
    why = "the arrays declared take at least " +
          Bytes(compressed ? fileMin * kZlibRatio : fileMin) + (compressed ? " uncompressed" : "") +
          "; a " + Bytes(size) + " file holds at most " +
          Bytes(compressed ? size * kZlibRatio : size);
    return false;
  }
  c.memory = memory;
  return true;
}

// Checks a legacy .vtk file's DIMENSIONS and POINTS n type against the bytes after the
// POINTS line: ascii values take at least 2 bytes ("0 "), binary ones exactly their type's
// size. The header is read from the first 64 KiB; a file without one is left to VTK.
bool CheckLegacyClaims(const std::string &path, double size, Claim &c, std::string &why) {
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return true;
  }
  std::string text(1 << 16, '\0');
  text.resize(std::fread(&text[0], 1, text.size(), fp));
  std::fclose(fp);
  bool binary = false;
  double dims = -1, points = -1, dataStart = 0;
  std::string type;
  long long d[3] = {0, 0, 0};
  size_t at = 0;
  for (int line = 0; at < text.size() && points < 0; ++line) {
    size_t end = text.find('\n', at);
    if (end == std::string::npos && double(text.size()) < size) {
      break;
    }
    end = std::min(end, text.size()); // the file's last line may have no newline
    const std::string l = text.substr(at, end - at);
    at = end + 1;
    if (line < 2) {
      continue; // the version line and the title, which may hold any words
    }
    char word[32] = {0}, t[32] = {0};
    long long a = 0, b = 0, e = 0;
    if (std::sscanf(l.c_str(), "%31s", word) != 1) {
      continue;
    }
    const std::string w = Lower(word);
    if (w == "binary") {
      binary = true;
    } else if (w == "dimensions" && std::sscanf(l.c_str(), "%*s %lld %lld %lld", &a, &b, &e) == 3) {
      d[0] = a, d[1] = b, d[2] = e;
      dims = a > 0 && b > 0 && e > 0 ? double(a) * double(b) * double(e) : 0;
    } else if (w == "points" && std::sscanf(l.c_str(), "%*s %lld %31s", &a, t) == 2) {
      points = a > 0 ? double(a) : 0;
      type = t;
      dataStart = double(at);
    }
  }
  if (points < 0) {
    return true;
  }
  const int tb = TypeBytes(type);
  if (binary && tb <= 0) {
    return true; // an unknown type: VTK's reader says so (its message made printable)
  }
  const double typeBytes = tb > 0 ? tb : 4;
  const double perValue = binary ? typeBytes : 2.0;
  const double room = size - dataStart + (binary ? 0 : 1); // n ascii values: 2n - 1 bytes
  const char *mode = binary ? "binary" : "ascii";
  if (dims > 0 && dims * 3 * perValue > room) {
    char s[96];
    std::snprintf(s, sizeof s, "%lld x %lld x %lld", d[0], d[1], d[2]);
    why = std::string("DIMENSIONS ") + s + " claims " + Count(dims) + " points, whose " + mode +
          " coordinates take at least " + Bytes(dims * 3 * perValue) + "; the file holds " +
          Bytes(std::max(room, 0.0)) + " after its POINTS line";
    return false;
  }
  if (points * 3 * perValue > room) {
    why = "POINTS claims " + Count(points) + " points, whose " + mode +
          " coordinates take at least " + Bytes(points * 3 * perValue) + "; the file holds " +
          Bytes(std::max(room, 0.0)) + " after its POINTS line";
    return false;
  }
  c.memory = std::max(points, dims) * 3 * (typeBytes + 8.0);
  return true;
}

// A 4-byte int of a binary PLOT3D file in either byte order.
int32_t Int32(const unsigned char b[4], bool big) {
  return static_cast<int32_t>(
      big ? uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 | uint32_t(b[2]) << 8 | b[3]
          : uint32_t(b[3]) << 24 | uint32_t(b[2]) << 16 | uint32_t(b[1]) << 8 | b[0]);
}

// One layout of a binary PLOT3D xyz file, as VTK's auto-detection understands them:
// Fortran record markers or none, either byte order, one grid or a grid count, 2D or 3D.
struct Plot3DLayout {
  bool markers, bigEndian, multi, threeD;
};

bool Plot3DHasMarkers(const std::string &path, double size, bool &big);

// The one layout VTK's auto-detection reads a binary xyz file as: 1 with L set, or -1
// (the problem in why) where it would take a layout that the file does not hold, or finds
// none. The latter is refused too: vtkPlot3DMetaReader then goes on to read the file with
// its default or the .p3d's layout, whatever the header claims (and a .p3d whose layout
// differs from the detected one is refused by VTK). With Fortran record markers: the byte
// order and markers from the first record, a grid count when that record is 4 bytes, 3D
// when the dimensions record holds 3 ints per grid (plus 2, as VTK allows), else 2D.
// Without (vtkMultiBlockPLOT3DReaderInternals::CheckCFile): the first of one grid, then a
// grid count; float, then double; without, then with iblank; 2D, then 3D, whose size
// equals the file's, summed as VTK sums it, in 64-bit unsigned integers from the header's
// ints. The same sum in doubles tells a true match from one that wrapped around (negative
// or huge dimensions, which VTK then allocates). VTK reads the grid count's dimensions
// into memory first, so a count the file cannot hold is refused too.
int Plot3DVtkLayout(const std::string &path, double size, Plot3DLayout &L, std::string &why) {
  bool big = false; // VTK's rule too: big-endian when the first byte is 0 and the 4th not
  const bool markers = Plot3DHasMarkers(path, size, big);
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return 0;
  }
  std::vector<unsigned char> head(static_cast<size_t>(std::min(size, double(1 << 16))));
  head.resize(std::fread(head.data(), 1, head.size(), fp));
  auto intAt = [&](size_t k, long long &v) { // the k-th 4-byte int
    unsigned char b[4];
    if (4 * k + 4 <= head.size()) {
      std::memcpy(b, &head[4 * k], 4);
    } else if (std::fseek(fp, static_cast<long>(4 * k), SEEK_SET) != 0 ||
               std::fread(b, 1, 4, fp) != 4) {
      return false;
    }
    v = Int32(b, big);
    return true;
  };
  long long first = 0;
  int result = 0;
  if (size < 12 || !intAt(0, first)) {
    why = "the file holds " + Bytes(size) + ", less than a PLOT3D header";
    result = -1;
  } else if (markers) {
    L.markers = true, L.bigEndian = big, L.multi = first == 4;
    long long grids = 1, dimsMarker = first;
    if (L.multi && !(intAt(1, grids) && intAt(3, dimsMarker))) {
      dimsMarker = -1;
    }
    L.threeD = dimsMarker == grids * 12 || dimsMarker == grids * 12 + 8;
    result = 1;
  } else {
    L.markers = false, L.bigEndian = big;
    for (int multi = 0; multi < 2 && result == 0; ++multi) {
      long long grids = 1;
      if (multi && (!intAt(0, grids) || grids < 1 || 4 + 12.0 * double(grids) > size)) {
        why = "the header claims " + std::to_string(grids) +
              " grids, whose dimensions alone take " + Bytes(12.0 * double(grids)) +
              "; the file holds " + Bytes(size);
        result = -1;
        break;
      }
      std::vector<long long> dims(static_cast<size_t>(3 * grids));
      for (size_t k = 0; k < dims.size(); ++k) {
        if (!intAt(k + multi, dims[k])) {
          dims.clear();
          break;
        }
      }
      if (dims.empty()) {
        why = "the file ends inside the header's dimensions";
        result = -1;
        break;
      }
      for (int prec = 4; prec <= 8 && result == 0; prec += 4) {
        for (int blank = 0; blank < 2 && result == 0; ++blank) {
          for (int ndim = 2; ndim <= 3 && result == 0; ++ndim) {
            uint64_t wrapped = (multi ? 4 : 0) + uint64_t(grids) * ndim * 4;
            double exact = double(wrapped);
            for (long long g = 0; g < grids; ++g) {
              uint64_t n = 1;
              double nd = 1;
              for (int a = 0; a < ndim; ++a) {
                n *= static_cast<uint64_t>(static_cast<int64_t>(dims[size_t(g * ndim + a)]));
                nd *= double(dims[size_t(g * ndim + a)]);
              }
              wrapped += n * ndim * prec + (blank ? n * 4 : 0);
              exact += nd * (ndim * prec + (blank ? 4 : 0));
            }
            if (double(wrapped) != size) {
              continue;
            }
            L.multi = multi != 0, L.threeD = ndim == 3;
            result = 1;
            if (exact != size) {
              why = "the header's dimensions, read as VTK reads them (" +
                    std::string(multi ? "a grid count, " : "one grid, ") + std::to_string(ndim) +
                    "D), claim " + Count(std::fabs(exact)) + " bytes, not the file's " +
                    Count(size);
              result = -1;
            }
          }
        }
      }
    }
  }
  std::fclose(fp);
  if (result == 0) {
    why = "no layout of one grid or a grid count, float or double, with or without iblank, 2D "
          "or 3D, has the file's size";
    result = -1;
  }
  return result;
}

// Checks a binary PLOT3D xyz file's claims under the layout VTK reads it as
// (Plot3DVtkLayout), one of the 16 below. It fits when its grid count is at least 1, the
// dimensions it announces (count * 3 * 4 bytes) fit in the file, and so do float
// coordinates for every point (points * 3 * 4 bytes, the least any precision takes).
bool CheckPlot3DClaims(const std::string &path, double size, bool withQ, Claim &c,
                       std::string &why) {
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return true;
  }
  auto readInt = [&](double at, bool big, long long &v) {
    unsigned char b[4];
    if (at < 0 || at + 4 > size || std::fseek(fp, static_cast<long>(at), SEEK_SET) != 0 ||
        std::fread(b, 1, 4, fp) != 4) {
      return false;
    }
    v = Int32(b, big);
    return true;
  };
  bool anyFits = false;
  double fewestPoints = -1;
  std::string firstWhy, markedWhy;
  Plot3DLayout vtkLayout;
  const int chosen = Plot3DVtkLayout(path, size, vtkLayout, why);
  if (chosen < 0) {
    std::fclose(fp);
    why += " (not a PLOT3D file, or damaged)";
    return false;
  }
  const bool fixed = chosen == 1;
  for (int k = 0; k < 16; ++k) {
    const Plot3DLayout L = {(k & 1) != 0, (k & 2) != 0, (k & 4) == 0, (k & 8) == 0};
    if (fixed && (L.markers != vtkLayout.markers || L.bigEndian != vtkLayout.bigEndian ||
                  L.multi != vtkLayout.multi || L.threeD != vtkLayout.threeD)) {
      continue;
    }
    const int ndim = L.threeD ? 3 : 2;
    const double m = L.markers ? 4 : 0;
    long long grids = 1, v = 0;
    double at = 0;
    bool marked = true; // the record markers agree with this layout
    if (L.multi) {
      if (L.markers) {
        marked = readInt(0, L.bigEndian, v) && v == 4;
      }
      if (!readInt(m, L.bigEndian, grids)) {
        continue;
      }
      at = m + 4 + m;
    }
    std::string w;
    const double dimBytes = double(grids) * ndim * 4;
    if (L.markers && L.multi) {
      marked = marked && readInt(8, L.bigEndian, v) && v == 4;
    } else if (L.markers) {
      marked = readInt(0, L.bigEndian, v) && double(v) == dimBytes;
    }
    if (grids < 1) {
      w = "the grid count " + std::to_string(grids) + " is not positive";
    } else if (at + m + dimBytes > size) {
      w = "the header claims " + std::to_string(grids) + " grids, whose dimensions alone take " +
          Bytes(dimBytes) + "; the file holds " + Bytes(size);
    } else {
      at += m;
      double points = 0;
      for (long long g = 0; g < grids && w.empty(); ++g) {
        double n = 1;
        for (int a = 0; a < ndim; ++a) {
          if (!readInt(at, L.bigEndian, v) || v < 1) {
            w = "grid " + std::to_string(g) + " has a dimension of " + std::to_string(v);
            break;
          }
          n *= double(v);
          at += 4;
        }
        points += n;
      }
      at += m;
      const double coordBytes = points * ndim * 4;
      if (w.empty() && at + coordBytes > size) {
        w = "the header's " + std::to_string(grids) + " grid(s) claim " + Count(points) +
            " points, whose coordinates take at least " + Bytes(coordBytes) +
            " (float); the file holds " + Bytes(size);
      }
      if (w.empty()) {
        anyFits = true;
        fewestPoints = fewestPoints < 0 ? points : std::min(fewestPoints, points);
      }
    }
    if (!w.empty()) {
      if (firstWhy.empty()) {
        firstWhy = w;
      }
      if (L.markers && marked && markedWhy.empty()) {
        markedWhy = w;
      }
    }
  }
  std::fclose(fp);
  if (!anyFits) {
    why = (markedWhy.empty() ? firstWhy : markedWhy) + " (not a PLOT3D file, or damaged)";
    return false;
  }
  // VTK's float points and the grid's doubles; a Q file adds 5 values per point.
  c.memory = fewestPoints * (3 + (withQ ? 5 : 0)) * (4 + 8.0);
  return true;
}

double FileSize(const std::string &path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
}

// VTK's PLOT3D reader decides that a binary file has Fortran record markers as its
// CheckByteCount does: the first int, in the byte order its CheckByteOrder picks (big-endian
// when the first byte is 0 and the fourth is not), found again right after that many bytes.
// It then trusts every marker (the Q file's too, read with the xyz file's settings), and a
// marker that does not fit fails an assertion in ReadMesh or sends its reads past their
// buffers. So a file read with markers must be a chain of whole records up to its end:
// leading marker, that many bytes, the same trailing marker (gfortran's sub-records of
// long records carry a sign, hence the absolute values).
bool Plot3DHasMarkers(const std::string &path, double size, bool &big) {
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return false;
  }
  unsigned char b[4], c[4];
  bool found = false;
  if (std::fread(b, 1, 4, fp) == 4) {
    big = b[0] == 0 && b[3] != 0;
    const int32_t first = Int32(b, big);
    found = first >= 0 && 8.0 + first <= size && std::fseek(fp, 4L + first, SEEK_SET) == 0 &&
            std::fread(c, 1, 4, fp) == 4 && std::memcmp(b, c, 4) == 0;
  }
  std::fclose(fp);
  return found;
}

bool CheckPlot3DRecords(const std::string &path, double size, bool big, std::string &why) {
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return true;
  }
  auto marker = [&](double at, long long &v) {
    unsigned char b[4];
    if (std::fseek(fp, static_cast<long>(at), SEEK_SET) != 0 || std::fread(b, 1, 4, fp) != 4) {
      return false;
    }
    v = Int32(b, big);
    return true;
  };
  double at = 0;
  for (int n = 0; at < size && why.empty(); ++n) {
    long long lead = 0, trail = 0;
    const double len = at + 4 <= size && marker(at, lead) ? double(std::llabs(lead)) : -1;
    char where[160];
    std::snprintf(where, sizeof where, "Fortran record %d (at byte %.0f)", n + 1, at);
    if (len < 0) {
      why = std::string(where) + " has no complete record marker";
    } else if (at + 8 + len > size) {
      why = std::string(where) + " claims " + Bytes(len) + "; the file holds " +
            Bytes(size - at - 4) + " after its marker";
    } else if (!marker(at + 4 + len, trail) || std::llabs(trail) != std::llabs(lead)) {
      why = std::string(where) + " starts with marker " + std::to_string(lead) + " but ends with " +
            std::to_string(trail);
    }
    at += 8 + len;
  }
  std::fclose(fp);
  if (!why.empty()) {
    why = "the file has Fortran record markers, but " + why + " (damaged file)";
  }
  return why.empty();
}

// The 4-byte ints of a file from byte at, in byte order big; false past its end.
bool Plot3DInts(const std::string &path, double at, size_t n, bool big, std::vector<long long> &v) {
  v.assign(n, 0);
  FILE *fp = std::fopen(path.c_str(), "rb");
  bool ok = fp && std::fseek(fp, static_cast<long>(at), SEEK_SET) == 0;
  for (size_t k = 0; ok && k < n; ++k) {
    unsigned char b[4];
    ok = std::fread(b, 1, 4, fp) == 4;
    v[k] = ok ? Int32(b, big) : 0;
  }
  if (fp) {
    std::fclose(fp);
  }
  return ok;
}

// The records VTK reads of a binary xyz file with record markers, and of its Q file, in
// the xyz file's layout L (CheckPlot3DClaims has checked the xyz header): VTK asserts
// that each record ends where its read does, and where a read runs past the end of the
// file its record-marker skip closes the file that its caller closes again (a double
// free). xyz: per grid one coordinate record of 3 (2D: 2) values per point, in the
// precision and with the iblank ints that the first one's length shows, as VTK detects
// them. Q: the xyz header's grid count and dimensions (VTK's information pass reads the
// Q header with its own count, unchecked), then, unless the header has Overflow's 2
// extra ints, per grid a record of 4 values (Mach number, angle of attack, Reynolds
// number, time) and one of 5 values per point. Without markers only the Q header is
// checked. Returns false with the problem in why; blameQ: the Q file's.
bool CheckPlot3DLayoutRecords(const std::string &xyz, double size, const std::string &q,
                              const Plot3DLayout &L, std::string &why, bool &blameQ) {
  const int ndim = L.threeD ? 3 : 2;
  const double m = L.markers ? 4 : 0;
  std::vector<long long> xg, qg, xd, qd, marker;
  long long grids = 1;
  if (L.multi && Plot3DInts(xyz, m, 1, L.bigEndian, xg)) {
    grids = xg[0];
  }
  const double at = L.multi ? m + 4 + m : 0; // the dimensions record
  const double headerEnd = at + m + double(grids) * ndim * 4 + m;
  if (!Plot3DInts(xyz, at + m, size_t(grids) * ndim, L.bigEndian, xd)) {
    return true; // CheckPlot3DClaims has said so
  }
  auto points = [&](long long g) {
    double n = 1;
    for (int a = 0; a < ndim; ++a) {
      n *= double(xd[size_t(g * ndim + a)]);
    }
    return n;
  };
  // Walks records of the given lengths from byte r of path.
  auto records = [&](const std::string &path, double psize, double r,
                     const std::vector<double> &lengths, const char *what) {
    for (size_t k = 0; k < lengths.size(); ++k) {
      if (!Plot3DInts(path, r, 1, L.bigEndian, marker) || double(marker[0]) != lengths[k] ||
          r + 8 + lengths[k] > psize) {
        why = std::string(what) + " record at byte " + Count(r) + " is not the " +
              Count(lengths[k]) + " bytes VTK reads there";
        return false;
      }
      r += 8 + lengths[k];
    }
    return true;
  };
  int prec = 4;
  if (L.markers) {
    if (!Plot3DInts(xyz, headerEnd, 1, L.bigEndian, marker)) {
      return true; // CheckPlot3DRecords has said so
    }
    const double perPoint = double(marker[0]) / points(0);
    prec = perPoint == ndim * 8 || perPoint == ndim * 8 + 4 ? 8 : 4;
    const bool blank = perPoint == ndim * prec + 4;
    std::vector<double> lengths;
    for (long long g = 0; g < grids; ++g) {
      lengths.push_back(points(g) * (ndim * prec + (blank ? 4 : 0)));
    }
    if (!records(xyz, size, headerEnd, lengths, "the xyz file's coordinate")) {
      return false;
    }
  }
  if (q.empty()) {
    return true;
  }
  blameQ = true;
  const double qsize = FileSize(q);
  if (L.multi) {
    if (!Plot3DInts(q, m, 1, L.bigEndian, qg)) {
      why = "the Q file ends before its grid count";
      return false;
    }
    if (qg[0] != grids) {
      why = "the Q file counts " + std::to_string(qg[0]) + " grids, the xyz file " +
            std::to_string(grids);
      return false;
    }
  }
  if (headerEnd > qsize || !Plot3DInts(q, at + m, size_t(grids) * ndim, L.bigEndian, qd)) {
    why = "the Q file ends inside the dimensions of its " + std::to_string(grids) + " grid(s)";
    return false;
  }
  for (size_t k = 0; k < qd.size(); ++k) {
    if (qd[k] != xd[k]) {
      why = "the Q file's grid " + std::to_string(k / ndim + 1) + " has dimension " +
            std::to_string(qd[k]) + " where the xyz file's has " + std::to_string(xd[k]);
      return false;
    }
  }
  if (!L.markers || !Plot3DInts(q, at, 1, L.bigEndian, marker) || marker[0] != grids * ndim * 4) {
    return true; // no markers, or Overflow's header, whose records VTK reads otherwise
  }
  std::vector<double> lengths;
  for (long long g = 0; g < grids; ++g) {
    lengths.push_back(4.0 * prec);
    lengths.push_back(5.0 * points(g) * prec);
  }
  if (!records(q, qsize, headerEnd, lengths, "the Q file's")) {
    return false;
  }
  blameQ = false;
  return true;
}

// What VTK's PLOT3D reader reads of an xyz file and its optional Q file, before it reads:
// the header's claims (CheckPlot3DClaims) and, when it will trust record markers, the
// chain of records of both files, and the records VTK reads in them
// (CheckPlot3DLayoutRecords). blameQ: the Q file is at fault.
bool CheckPlot3DFiles(const std::string &xyz, const std::string &q, Claim &c, std::string &why,
                      bool &blameQ) {
  const double size = FileSize(xyz);
  if (!CheckPlot3DClaims(xyz, size, !q.empty(), c, why)) {
    return false;
  }
  bool big = false;
  const bool markers = Plot3DHasMarkers(xyz, size, big);
  if (markers && !CheckPlot3DRecords(xyz, size, big, why)) {
    return false;
  }
  // (a Q file that looks like text is read in binary too, as its xyz file)
  Plot3DLayout L; // the layout CheckPlot3DClaims has passed
  if (Plot3DVtkLayout(xyz, size, L, why) != 1 ||
      !CheckPlot3DLayoutRecords(xyz, size, q, L, why, blameQ)) {
    return false;
  }
  if (!q.empty() && markers && !CheckPlot3DRecords(q, FileSize(q), big, why)) {
    blameQ = true;
    return false;
  }
  return true;
}

// The file names a .p3d meta file holds: the string values of its "xyz", "q" and
// "function" keys, in order, with where each value's text lies. The JSON is only scanned
// for those keys; a name with escapes is left out (and to VTK).
struct MetaName {
  std::string key, name;
  size_t begin = 0, end = 0; // the value between its quotes: text[begin, end)
};

std::vector<MetaName> Plot3DMetaNames(const std::string &text) {
  std::vector<MetaName> names;
  for (size_t at = text.find('"'); at != std::string::npos; at = text.find('"', at + 1)) {
    const size_t end = text.find('"', at + 1);
    if (end == std::string::npos) {
      break;
    }
    MetaName n;
    n.key = text.substr(at + 1, end - at - 1);
    size_t p = end + 1;
    while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
    at = end;
    if ((n.key != "xyz" && n.key != "q" && n.key != "function") || p >= text.size() ||
        text[p] != ':') {
      continue;
    }
    ++p;
    while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
    const size_t vend =
        p < text.size() && text[p] == '"' ? text.find('"', p + 1) : std::string::npos;
    if (vend == std::string::npos) {
      continue;
    }
    n.begin = p + 1, n.end = vend;
    n.name = text.substr(n.begin, n.end - n.begin);
    at = vend;
    if (!n.name.empty() && n.name.find('\\') == std::string::npos) {
      names.push_back(n);
    }
  }
  return names;
}

// The folder a .p3d's relative names are read from: its own, "." for a bare name.
std::string MetaFolder(const std::string &meta) {
  const size_t slash = meta.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : meta.substr(0, slash);
}

std::string ReadHead(const std::string &path, size_t most) {
  std::string text;
  if (FILE *fp = std::fopen(path.c_str(), "rb")) {
    text.resize(most);
    text.resize(std::fread(&text[0], 1, text.size(), fp));
    std::fclose(fp);
  }
  return text;
}

// An unpacked .p3d.gz lies in the temporary folder, where vtkPlot3DMetaReader would look
// for the files it names: its relative names are rewritten, in place, to start with the
// folder of the .p3d.gz, made absolute (JSON-escaped). Returns false with the problem in why.
bool AnchorMetaNames(const std::string &unpacked, const std::string &folder, std::string &why) {
  std::string text = ReadHead(unpacked, static_cast<size_t>(FileSize(unpacked)));
  std::string anchor = folder;
  if (anchor[0] != '/') { // relative to the current folder, not the temporary one
    std::vector<char> cwd(4096);
    if (!getcwd(cwd.data(), cwd.size())) {
      why = std::string("cannot name the current folder: ") + std::strerror(errno);
      return false;
    }
    anchor = std::string(cwd.data()) + "/" + anchor;
  }
  std::string escaped;
  for (const char ch : anchor + "/") {
    char u[8];
    if (ch == '"' || ch == '\\') {
      escaped += '\\', escaped += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      std::snprintf(u, sizeof u, "\\u%04x", static_cast<unsigned char>(ch));
      escaped += u;
    } else {
      escaped += ch;
    }
  }
  const std::vector<MetaName> names = Plot3DMetaNames(text);
  for (auto n = names.rbegin(); n != names.rend(); ++n) { // from the back: offsets stay valid
    if (n->name[0] != '/') {
      text.insert(n->begin, escaped);
    }
  }
  FILE *fp = std::fopen(unpacked.c_str(), "wb");
  bool ok = fp && std::fwrite(text.data(), 1, text.size(), fp) == text.size();
  ok = fp && std::fclose(fp) == 0 && ok;
  if (!ok) {
    why = std::string("cannot rewrite the unpacked copy: ") + std::strerror(errno);
  }
  return ok;
}

// The PLOT3D files a .p3d meta file names ("xyz" and "q" values of its "filenames"
// entries), checked as the xyz and Q files of a plain PLOT3D read (CheckPlot3DFiles)
// before vtkPlot3DMetaReader hands them to the same VTK reader. Relative names are
// resolved as the meta reader does, against the meta file's folder. Files that are missing
// or formatted are left to VTK's message.
bool CheckPlot3DMetaFiles(const std::string &meta, std::string &why) {
  const std::string text = ReadHead(meta, size_t(1) << 20);
  const std::string dir = MetaFolder(meta);
  std::string xyz;
  std::vector<std::pair<std::string, std::string>> pairs; // (xyz, q or "")
  for (const MetaName &n : Plot3DMetaNames(text)) {
    const std::string name = n.name[0] == '/' ? n.name : dir + "/" + n.name;
    if (n.key == "xyz") {
      xyz = name;
      pairs.emplace_back(xyz, std::string());
    } else if (n.key == "q" && !xyz.empty()) {
      pairs.emplace_back(xyz, name);
    }
  }
  for (const auto &pq : pairs) {
    struct stat st;
    const std::string &shown = pq.second.empty() ? pq.first : pq.second;
    if (stat(pq.first.c_str(), &st) != 0 || LooksLikeText(pq.first) ||
        (!pq.second.empty() && stat(pq.second.c_str(), &st) != 0)) {
      continue;
    }
    Claim c;
    bool blameQ = false;
    std::string w;
    if (!CheckPlot3DFiles(pq.first, pq.second, c, w, blameQ)) {
      // The name as the .p3d gives it may be anything: made printable and cut short.
      why = "the file it names, " + Printable(blameQ ? shown : pq.first) + ": " + w;
      return false;
    }
  }
  return true;
}

std::string BudgetText(double need, double budget, const char *what) {
  return "needs " + Bytes(need) + " for " + what + "; the memory budget is " + Bytes(budget) +
         " (--max-memory)";
}

// ------------------------------------------------------------------- readers

// A read attempt's outcome: the output, or the failure message.
struct Output {
  vtkSmartPointer<vtkDataObject> data;
  std::string why;
};

bool HasPoints(vtkDataObject *d) {
  if (!d) {
    return false;
  }
  if (vtkCompositeDataSet *cd = vtkCompositeDataSet::SafeDownCast(d)) {
    return cd->GetNumberOfPoints() > 0;
  }
  vtkDataSet *ds = vtkDataSet::SafeDownCast(d);
  return ds && ds->GetNumberOfPoints() > 0;
}

// Runs a reader; on success out holds its output, else out.why the first message.
bool Run(vtkAlgorithm *reader, Messages &m, Output &out,
         const std::function<void()> &between = std::function<void()>()) {
  if (!RunReader(reader, m, between)) {
    out.why = m.First();
    return false;
  }
  out.data = reader->GetOutputDataObject(0);
  return true;
}

enum Plot3DMode { P3D_AUTO, P3D_ASCII_MULTI, P3D_ASCII_SINGLE };

bool ReadPlot3DOnce(const std::string &xyz, const char *q, Plot3DMode mode, Messages &m,
                    Output &out) {
  vtkNew<vtkMultiBlockPLOT3DReader> r;
  r->SetFileName(xyz.c_str());
  if (q) {
    r->SetQFileName(q);
  }
  if (mode == P3D_AUTO) {
    r->AutoDetectFormatOn();
  } else {
    r->AutoDetectFormatOff();
    r->BinaryFileOff();
    r->SetMultiGrid(mode == P3D_ASCII_MULTI ? 1 : 0);
  }
  if (!Run(r, m, out)) {
    return false;
  }
  if (!HasPoints(out.data)) {
    out.data = nullptr;
    out.why = m.warnings.empty() ? std::string("no grid points read (not a PLOT3D file?)")
                                 : m.warnings.front();
    return false;
  }
  return true;
}

// A guard, not a reader: VTK's formatted (ASCII) PLOT3D mode trusts the dimensions at the
// top of the file and allocates for them before reading a value, so a text file whose
// leading integers are not PLOT3D dimensions can exhaust memory and abort. Read those
// integers as VTK would (multi-grid: the grid count first) and check that the rest of the
// file holds exactly 3 (x, y, z) or 4 (and iblank) values per point they announce. This
// also tells a multi-grid file from a single-grid one.
// Returns 2 when the file fits, 1 when the header is plausible but the value count is not
// (the likely layout, damaged), 0 when the header is not one of this layout.
int AsciiHeaderFits(const std::string &path, bool multi, std::string &why) {
  FILE *fp = std::fopen(path.c_str(), "r");
  if (!fp) {
    why = std::strerror(errno);
    return 0;
  }
  long long grids = 1;
  bool ok = !multi || std::fscanf(fp, "%lld", &grids) == 1;
  if (!ok || grids < 1 || grids > (1LL << 24)) {
    std::fclose(fp);
    why = "not a formatted PLOT3D file (no plausible grid count)";
    return 0;
  }
  long long points = 0;
  for (long long g = 0; g < grids; ++g) {
    long long n = 1;
    for (int a = 0; a < 3; ++a) {
      long long d = 0;
      if (std::fscanf(fp, "%lld", &d) != 1 || d < 1 || d > (1LL << 24)) {
        std::fclose(fp);
        why = "not a formatted PLOT3D file (no plausible grid dimensions)";
        return 0;
      }
      if (n > (1LL << 40) / d) { // n * d would pass 2^40 (tested before it can overflow)
        std::fclose(fp);
        why = "not a formatted PLOT3D file (grid dimensions too large)";
        return 0;
      }
      n *= d;
    }
    points += n;
    if (points > (1LL << 40)) {
      std::fclose(fp);
      why = "not a formatted PLOT3D file (grid dimensions too large)";
      return 0;
    }
  }
  long long numbers = 0;
  bool inToken = false;
  for (int c = std::getc(fp); c != EOF; c = std::getc(fp)) {
    bool space = std::isspace(c) != 0;
    numbers += (!space && !inToken) ? 1 : 0;
    inToken = !space;
  }
  std::fclose(fp);
  // x, y, z per point, or x, y, z and iblank.
  if (numbers != 3 * points && numbers != 4 * points) {
    why = std::string(multi ? "multi-grid" : "single-grid") +
          " formatted PLOT3D header announces " + std::to_string(points) +
          " points, but the file holds " + std::to_string(numbers) +
          " further values, not 3 or 4 per point (truncated?)";
    return 1;
  }
  return 2;
}

// A formatted Q file's header against its formatted xyz file's: the grid count (multi)
// and every grid's 3 dimensions the same. VTK reads the Q file's grid count unchecked and
// allocates for it. Returns false with the problem in why.
bool AsciiQHeaderMatches(const std::string &xyz, const std::string &q, bool multi,
                         std::string &why) {
  FILE *fx = std::fopen(xyz.c_str(), "r"), *fq = std::fopen(q.c_str(), "r");
  long long grids = 1, a = 0, b = 0;
  bool ok = fx && fq;
  for (long long k = 0; ok && k < (multi ? 1 : 0) + 3 * grids; ++k) {
    ok = std::fscanf(fx, "%lld", &a) == 1;
    if (ok && std::fscanf(fq, "%lld", &b) != 1) {
      why = "the Q file's header ends after " + std::to_string(k) + " of its integers";
      ok = false;
    } else if (ok && a != b) {
      why = "the Q file's header integer " + std::to_string(k + 1) + " is " + std::to_string(b) +
            ", the xyz file's " + std::to_string(a);
      ok = false;
    }
    grids = multi && k == 0 && ok ? a : grids; // AsciiHeaderFits has bounded it
  }
  if (fx) {
    std::fclose(fx);
  }
  if (fq) {
    std::fclose(fq);
  }
  return ok || why.empty();
}

// PLOT3D xyz (+ Q). Auto-detection only understands binary files: on a formatted file it
// reads garbage without an error. The ASCII settings on a binary file are no better (they
// fscanf dimensions out of binary data), so the file's look picks one family of settings.
bool ReadPlot3D(const std::string &xyz, const char *q, const std::string &qShown, Messages &m,
                Output &out, bool &blameQ) {
  std::vector<Plot3DMode> modes;
  if (LooksLikeText(xyz)) {
    modes.push_back(P3D_ASCII_MULTI);
    modes.push_back(P3D_ASCII_SINGLE);
  } else {
    modes.push_back(P3D_AUTO);
  }
  // Report the failure of the most plausible layout: a VTK read error (3) over a header
  // that fits with the wrong value count (1) over a header that does not fit at all (0).
  std::string best;
  int bestLevel = -1;
  for (Plot3DMode mode : modes) {
    Output o;
    int level = 3;
    if (mode != P3D_AUTO && (level = AsciiHeaderFits(xyz, mode == P3D_ASCII_MULTI, o.why)) < 2) {
      if (level > bestLevel) {
        best = o.why;
        bestLevel = level;
      }
      continue;
    }
    if (q && mode != P3D_AUTO && !AsciiQHeaderMatches(xyz, q, mode == P3D_ASCII_MULTI, o.why)) {
      blameQ = true;
      out.why = o.why;
      return false;
    }
    level = 3;
    if (ReadPlot3DOnce(xyz, q, mode, m, o)) {
      out = o;
      return true;
    }
    if (q) {
      // Does the xyz file read without the Q file? Then the Q file is at fault.
      Output alone;
      if (ReadPlot3DOnce(xyz, nullptr, mode, m, alone)) {
        blameQ = true;
        out.why = o.why.empty() ? "cannot read the Q file " + qShown : o.why;
        return false;
      }
    }
    if (level > bestLevel) {
      best = o.why;
      bestLevel = level;
    }
  }
  out.why = best;
  return false;
}

bool ReadPlot3DMeta(const std::string &path, Messages &m, Output &out) {
  vtkNew<vtkPlot3DMetaReader> r;
  r->SetFileName(path.c_str());
  return Run(r, m, out);
}

// CGNS files are ADF ("ADF Database Version" after a 4-byte tag) or HDF5 (its signature
// at 0, 512, 1024, ...). Other files must not reach the CGNS library: after a failed read
// its ADF core can abort() on the next unrecognised file.
bool HasCGNSSignature(const std::string &path) {
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return false;
  }
  static const char kADF[] = "ADF Database Version";
  static const unsigned char kHDF5[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  char head[32] = {0};
  bool found = std::fread(head, 1, sizeof(head), fp) >= 4 + sizeof(kADF) - 1 &&
               std::memcmp(head + 4, kADF, sizeof(kADF) - 1) == 0;
  for (long at = 0; !found && at < (1L << 30); at = at ? 2 * at : 512) {
    unsigned char sig[8];
    if (std::fseek(fp, at, SEEK_SET) != 0 || std::fread(sig, 1, 8, fp) != 8) {
      break;
    }
    found = std::memcmp(sig, kHDF5, 8) == 0;
  }
  std::fclose(fp);
  return found;
}

bool ReadCGNS(const std::string &path, Messages &m, Output &out) {
  vtkNew<vtkCGNSReader> r;
  m.Clear();
  if (!HasCGNSSignature(path)) {
    out.why = "not a CGNS file (neither ADF nor HDF5)";
    return false;
  }
  if (!r->CanReadFile(path.c_str())) {
    out.why = m.First().empty() ? std::string("not a CGNS file") : m.First();
    return false;
  }
  r->SetFileName(path.c_str());
  vtkCGNSReader *cgns = r;
  std::function<void()> select = [cgns]() {
    cgns->EnableAllBases();
    cgns->EnableAllFamilies();
    // The solution arrays are kept too (vertex solutions as point data, cell-centred
    // ones as cell data).
    cgns->EnableAllPointArrays();
    cgns->EnableAllCellArrays();
  };
  return Run(r, m, out, select);
}

bool ReadXML(const std::string &path, Messages &m, Output &out) {
  vtkSmartPointer<vtkXMLStructuredGridReader> r = phx_xml_structured_grid_reader();
  m.Clear();
  if (!r->CanReadFile(path.c_str())) {
    out.why = m.First().empty() ? std::string("not a VTK XML StructuredGrid file") : m.First();
    return false;
  }
  r->SetFileName(path.c_str());
  return Run(r, m, out);
}

// The whole file in text; false if it cannot be read.
bool ReadWhole(const std::string &path, std::string &text) {
  FILE *fp = std::fopen(path.c_str(), "rb");
  if (!fp) {
    return false;
  }
  char buf[1 << 16];
  size_t n;
  text.clear();
  while ((n = std::fread(buf, 1, sizeof buf, fp)) > 0) {
    text.append(buf, n);
  }
  std::fclose(fp);
  return true;
}

// Whether a line of text starts with word (lower case; the line's case ignored).
bool HasLineStarting(const std::string &text, const char *word) {
  const size_t len = std::strlen(word);
  for (size_t at = 0; at < text.size();) {
    size_t k = 0;
    while (k < len && at + k < text.size() &&
           std::tolower(static_cast<unsigned char>(text[at + k])) == word[k]) {
      ++k;
    }
    if (k == len) {
      return true;
    }
    const size_t nl = text.find('\n', at);
    if (nl == std::string::npos) {
      break;
    }
    at = nl + 1;
  }
  return false;
}

// The legacy file without its METADATA blocks: each from its METADATA line to the empty
// line that ends it (kept), or to the end of the file.
std::string StripLegacyMetadata(const std::string &text) {
  std::string out;
  out.reserve(text.size());
  bool skipping = false;
  for (size_t at = 0; at < text.size();) {
    size_t nl = text.find('\n', at);
    const size_t end = nl == std::string::npos ? text.size() : nl + 1;
    std::string line = text.substr(at, end - at);
    std::string word = Lower(line.substr(0, 8));
    const bool empty = line.find_first_not_of(" \t\r\n") == std::string::npos;
    if (!skipping && word == "metadata") {
      skipping = true;
    } else if (skipping && empty) {
      skipping = false;
      out += line;
    } else if (!skipping) {
      out += line;
    }
    at = end;
  }
  return out;
}

// VTK's legacy structured-grid reader with both of its passes replaced, because VTK 9.2's
// call ReadFieldData on a word starting with "field" and dereference the result unchecked
// (SIGSEGV on a FIELD block that does not parse). Its information pass reads every word to
// the end of the file, so a point-data array named field_1 in a valid file crashes it; its
// mesh pass ignores a failed read of the points and, the stream's error cleared by the
// array reader's look for METADATA, goes on from the word that failed. Here both passes
// stop at the first failure with an error: the information pass once it has the extent
// (DIMENSIONS or EXTENT), the mesh pass at the first error any read raises. The sections
// are read here too (POINTS, FIELD, POINT_DATA, CELL_DATA and their arrays), each array
// by VTK's ReadArray after its claim is checked against the bytes left in the file:
// ReadArray allocates what a declaration claims before it reads a value, and aborted on
// a FIELD array of 2e14 tuples that fuzz_io wrote. Lookup tables are read (and checked)
// and dropped. BLANKING, a keyword of files before version 4, is not read.
class LegacyGridReader : public vtkStructuredGridReader {
public:
  static LegacyGridReader *New();
  vtkTypeMacro(LegacyGridReader, vtkStructuredGridReader);

  int ReadMetaDataSimple(const std::string &fname, vtkInformation *metadata) override {
    return this->Scan(fname, nullptr, metadata);
  }
  int ReadMeshSimple(const std::string &fname, vtkDataObject *output) override {
    vtkStructuredGrid *grid = vtkStructuredGrid::SafeDownCast(output);
    return grid ? this->Scan(fname, grid, nullptr) : 0;
  }

  Messages *Sink = nullptr; // where RunReader collects this reader's errors

protected:
  LegacyGridReader() = default;
  ~LegacyGridReader() override = default;

  // One pass: with grid null the information pass (the extent into metadata), else the
  // mesh pass. Returns 1, or 0 after an error message.
  int Scan(const std::string &fname, vtkStructuredGrid *grid, vtkInformation *metadata) {
    if (!this->OpenVTKFile(fname.c_str()) || !this->ReadHeader(fname.c_str())) {
      return 0; // VTK has said why
    }
    std::istream *is = this->GetIStream();
    const std::streampos here = is->tellg();
    is->seekg(0, std::ios::end);
    this->Size = double(is->tellg());
    is->seekg(here);
    if (!(this->Size >= 0) || here < 0) {
      this->Size = HUGE_VAL; // a stream that cannot tell: no claim is checked
    }
    char line[256];
    if (!this->ReadString(line) || std::strncmp(this->LowerCase(line), "dataset", 7) != 0 ||
        !this->ReadString(line) ||
        std::strncmp(this->LowerCase(line), "structured_grid", 15) != 0) {
      return this->Fail("not a legacy STRUCTURED_GRID file");
    }
    bool dimsRead = false;
    vtkIdType points = -1;
    bool more = this->ReadString(line) != 0; // line holds the next keyword
    while (more) {
      const std::string word = this->LowerCase(line);
      bool next = false; // the section read ends at the next keyword, in line
      if (word.compare(0, 5, "field") == 0) {
        vtkNew<vtkFieldData> fd;
        if (!this->ReadField(fd)) {
          return this->Fail("the dataset's FIELD block does not parse");
        }
        if (grid) {
          grid->SetFieldData(fd);
        }
      } else if (word.compare(0, 10, "dimensions") == 0 || word.compare(0, 6, "extent") == 0) {
        const bool dims = word[0] == 'd';
        int e[6];
        for (int k = 0; k < (dims ? 3 : 6); ++k) {
          if (!this->Read(e + k)) {
            return this->Fail(dims ? "DIMENSIONS is not followed by three integers"
                                   : "EXTENT is not followed by six integers");
          }
        }
        if (dims) {
          e[5] = e[2] - 1, e[4] = 0, e[3] = e[1] - 1, e[2] = 0, e[1] = e[0] - 1, e[0] = 0;
        }
        dimsRead = true;
        if (!grid) {
          metadata->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), e, 6);
          break;
        }
        grid->SetExtent(e);
      } else if (!grid) {
        break; // the grid's data before its size: the mesh pass says so
      } else if (word.compare(0, 6, "points") == 0) {
        char type[256];
        vtkSmartPointer<vtkAbstractArray> a;
        if (!this->Read(&points) || points < 0 || !this->ReadString(type) ||
            !(a = this->Values(type, points, 3, "POINTS")) || !vtkDataArray::SafeDownCast(a)) {
          return this->Fail("cannot read the POINTS section");
        }
        vtkNew<vtkPoints> pts;
        pts->SetData(vtkDataArray::SafeDownCast(a));
        grid->SetPoints(pts);
      } else if (word.compare(0, 9, "cell_data") == 0 || word.compare(0, 10, "point_data") == 0) {
        const bool cells = word[0] == 'c';
        vtkIdType n = -1;
        const char *section = cells ? "CELL_DATA" : "POINT_DATA";
        if (!this->Read(&n) || n != (cells ? grid->GetNumberOfCells() : points)) {
          return this->Fail(std::string(section) + " does not give the grid's number of " +
                            (cells ? "cells" : "points"));
        }
        vtkDataSetAttributes *attrs =
            cells ? static_cast<vtkDataSetAttributes *>(grid->GetCellData()) : grid->GetPointData();
        if (!this->ReadAttributes(attrs, n, section, line, next)) {
          return 0;
        }
      } else {
        return this->Fail("unknown keyword " + Printable(word.substr(0, 40)));
      }
      more = next || this->ReadString(line) != 0;
    }
    this->CloseVTKFile();
    if (!dimsRead) {
      vtkErrorMacro(<< "no DIMENSIONS before the grid's data");
      return 0;
    }
    if (grid && points < 0) {
      vtkErrorMacro(<< "no POINTS section");
      return 0;
    }
    return 1;
  }

private:
  int Fail(const std::string &why) {
    vtkErrorMacro(<< why);
    this->CloseVTKFile();
    return 0;
  }

  size_t Errors() const {
    return this->Sink ? this->Sink->reader.size() + this->Sink->errors.size() : 0;
  }

  // n tuples of comps values of `type`, read by VTK's ReadArray once the bytes left in the
  // stream can hold them: ascii values take at least 2 bytes (" 0"), binary ones their
  // type's size (bits an eighth), strings 1 (a newline, or a length). Null after an error
  // message, VTK's or the claim's, the array's read having raised any.
  vtkSmartPointer<vtkAbstractArray> Values(const char *type, vtkIdType n, vtkIdType comps,
                                           const std::string &what) {
    const double values = double(n) * double(comps);
    const bool bits = Lower(type) == "bit", binary = this->GetFileType() == VTK_BINARY;
    const int tb = bits ? 0 : TypeBytes(type);
    const bool strings = tb == 0 && !bits;
    const double need = strings   ? values
                        : !binary ? 2 * values
                        : bits    ? std::ceil(values / 8)
                                  : values * tb;
    const std::streampos at = this->GetIStream()->tellg();
    const double left = at < 0 ? HUGE_VAL : std::max(this->Size - double(at), 0.0);
    if (need > left) {
      vtkErrorMacro(<< what << " claims " << Count(n) << " tuples of " << comps
                    << (strings      ? " strings"
                        : comps == 1 ? " value"
                                     : " values")
                    << ", which take at least " << Bytes(need) << " in "
                    << (binary ? "binary" : "ascii") << "; the file holds " << Bytes(left)
                    << " after its declaration");
      return nullptr;
    }
    const size_t before = this->Errors();
    vtkSmartPointer<vtkAbstractArray> a;
    a.TakeReference(this->ReadArray(type, n, comps));
    return this->Errors() > before ? nullptr : a;
  }

  // An array named by the file (its name as vtkWriter encodes it) into fd.
  bool Named(vtkFieldData *fd, vtkAbstractArray *a, const char *encoded) {
    if (!a) {
      return false;
    }
    std::vector<char> name(std::strlen(encoded) + 1);
    this->DecodeString(name.data(), encoded);
    a->SetName(name.data());
    fd->AddArray(a);
    return true;
  }

  // A FIELD block after its keyword: its name, its array count, and per array "name
  // components tuples type" and the values (NULL_ARRAY: none).
  bool ReadField(vtkFieldData *fd) {
    char name[256], type[256];
    int arrays = 0;
    if (!this->ReadString(name) || !this->Read(&arrays) || arrays < 0) {
      return false;
    }
    for (int k = 0; k < arrays; ++k) {
      int comps = 0;
      vtkIdType tuples = 0;
      if (!this->ReadString(name)) {
        return false;
      }
      if (std::strcmp(name, "NULL_ARRAY") == 0) {
        continue;
      }
      if (!this->Read(&comps) || !this->Read(&tuples) || !this->ReadString(type) || comps < 1 ||
          tuples < 0 ||
          !this->Named(
              fd,
              this->Values(type, tuples, comps,
                           "the FIELD array " + Printable(std::string(name).substr(0, 40))),
              name)) {
        return false;
      }
    }
    return true;
  }

  // The arrays of a POINT_DATA or CELL_DATA section of n tuples, to the end of the file
  // or to the next section (its keyword left in line, and more set).
  bool ReadAttributes(vtkDataSetAttributes *attrs, vtkIdType n, const char *section,
                      char (&line)[256], bool &more) {
    const bool binary = this->GetFileType() == VTK_BINARY;
    const char *bytes = binary ? "unsigned_char" : "float"; // colours and lookup tables
    char name[256], type[256], key[256];
    while (this->ReadString(line)) {
      const std::string w = this->LowerCase(line);
      auto starts = [&w](const char *k) { return w.compare(0, std::strlen(k), k) == 0; };
      std::string what = std::string(section) + " " + Printable(w.substr(0, 40));
      for (auto &c : what) {
        c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      }
      if (starts("point_data") || starts("cell_data")) {
        more = true;
        return true;
      } else if (starts("field")) {
        if (!this->ReadField(attrs)) {
          this->Fail(std::string("cannot read a FIELD block of the ") + section);
          return false;
        }
        continue;
      }
      bool ok = false;
      if (starts("scalars")) {
        int comps = 1;
        ok = this->ReadString(name) && this->ReadString(type) && this->ReadString(key);
        if (ok && std::strcmp(this->LowerCase(key), "lookup_table") != 0) {
          comps = std::atoi(key);
          ok = comps >= 1 && this->ReadString(key);
        }
        ok = ok && std::strcmp(this->LowerCase(key), "lookup_table") == 0 &&
             this->ReadString(key) && this->Named(attrs, this->Values(type, n, comps, what), name);
      } else if (starts("color_scalars")) {
        int comps = 0;
        ok = this->ReadString(name) && this->Read(&comps) && comps >= 1 &&
             this->Named(attrs, this->Values(bytes, n, comps, what), name);
      } else if (starts("lookup_table")) {
        int size = 0;
        ok = this->ReadString(name) && this->Read(&size) && size >= 0 &&
             this->Values(bytes, size, 4, what) != nullptr;
      } else if (starts("texture_coordinates")) {
        int dim = 0;
        ok = this->ReadString(name) && this->Read(&dim) && dim >= 1 && dim <= 3 &&
             this->ReadString(type) && this->Named(attrs, this->Values(type, n, dim, what), name);
      } else {
        static const struct {
          const char *key;
          int comps;
        } kFixed[] = {{"vectors", 3},    {"normals", 3},      {"tensors6", 6},  {"tensors", 9},
                      {"global_ids", 1}, {"pedigree_ids", 1}, {"edge_flags", 1}};
        int comps = 0;
        for (const auto &f : kFixed) {
          if (comps == 0 && starts(f.key)) {
            comps = f.comps;
          }
        }
        if (comps == 0) {
          this->Fail(std::string("unknown keyword ") + Printable(w.substr(0, 40)) + " in the " +
                     section);
          return false;
        }
        ok = this->ReadString(name) && this->ReadString(type) &&
             this->Named(attrs, this->Values(type, n, comps, what), name);
      }
      if (!ok) {
        this->Fail("cannot read the " + what);
        return false;
      }
    }
    return true;
  }

  double Size = HUGE_VAL; // the stream's bytes
};
vtkStandardNewMacro(LegacyGridReader);

bool ReadLegacy(const std::string &path, Messages &m, Output &out) {
  vtkNew<vtkDataSetReader> r;
  r->SetFileName(path.c_str());
  m.Clear();
  int type = r->ReadOutputType();
  if (type < 0 || m.AnyError()) {
    out.why = m.First().empty() ? std::string("not a legacy VTK file") : m.First();
    return false;
  }
  if (type != VTK_STRUCTURED_GRID) {
    const char *name = vtkDataObjectTypes::GetClassNameFromTypeId(type);
    out.why = std::string("legacy VTK dataset is ") + (name ? name : "of an unknown type") +
              ", not a STRUCTURED_GRID";
    return false;
  }
  vtkNew<LegacyGridReader> grid;
  grid->SetFileName(path.c_str());
  grid->Sink = &m;
  // VTK 9.2's METADATA parser (vtkDataReader::ReadInformation) loops without end on a
  // damaged INFORMATION block (found by fuzz_io: a 582-byte file hung phx). The blocks
  // hold only component names and information keys, which phx does not use: they are
  // left out, from a METADATA line to the empty line that ends it (or the file's end),
  // and VTK reads the rest from memory.
  std::string text;
  if (ReadWhole(path, text) && HasLineStarting(text, "metadata")) {
    grid->ReadFromInputStringOn();
    grid->SetInputString(StripLegacyMetadata(text));
  }
  return Run(grid, m, out);
}

// ------------------------------------------------------------------ conversion

struct Leaves {
  std::vector<vtkStructuredGrid *> grids;
  size_t other = 0; // leaves with points that are not structured grids
};

void CollectLeaves(vtkDataObject *d, Leaves &leaves) {
  if (!d) {
    return;
  }
  if (vtkCompositeDataSet *cd = vtkCompositeDataSet::SafeDownCast(d)) {
    vtkSmartPointer<vtkCompositeDataIterator> it;
    it.TakeReference(cd->NewIterator());
    it->SkipEmptyNodesOn();
    for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem()) {
      CollectLeaves(it->GetCurrentDataObject(), leaves);
    }
    return;
  }
  if (vtkStructuredGrid *sg = vtkStructuredGrid::SafeDownCast(d)) {
    leaves.grids.push_back(sg);
  } else if (vtkDataSet *ds = vtkDataSet::SafeDownCast(d)) {
    leaves.other += ds->GetNumberOfPoints() > 0 ? 1 : 0;
  }
}

template <typename T> void CopyPoints(double *dst, const T *src, vtkIdType n) {
  for (vtkIdType i = 0; i < 3 * n; ++i) {
    dst[i] = static_cast<double>(src[i]);
  }
}

// Copies the named numeric arrays of attrs whose tuple count is `tuples` into out.
// Skips string and other abstract arrays, unnamed arrays, VTK's ghost (blanking) array
// and arrays of any other length.
void CopyArrays(vtkDataSetAttributes *attrs, int association, vtkIdType tuples,
                std::vector<ArrayData> &out) {
  if (!attrs) {
    return;
  }
  const char *ghost = vtkDataSetAttributes::GhostArrayName();
  for (int a = 0; a < attrs->GetNumberOfArrays(); ++a) {
    vtkDataArray *arr = vtkDataArray::SafeDownCast(attrs->GetAbstractArray(a));
    if (!arr) {
      continue;
    }
    const char *name = arr->GetName();
    const int nc = arr->GetNumberOfComponents();
    if (!name || !*name || (ghost && std::strcmp(name, ghost) == 0) || nc < 1 ||
        arr->GetNumberOfTuples() != tuples) {
      continue;
    }
    ArrayData d;
    d.name = name;
    d.association = association;
    d.components = nc;
    d.values.resize(static_cast<size_t>(tuples) * static_cast<size_t>(nc));
    double *dst = d.values.data();
    if (vtkDoubleArray *da = vtkDoubleArray::SafeDownCast(arr)) {
      std::memcpy(dst, da->GetPointer(0), d.values.size() * sizeof(double));
    } else if (vtkFloatArray *fa = vtkFloatArray::SafeDownCast(arr)) {
      const float *src = fa->GetPointer(0);
      for (size_t i = 0; i < d.values.size(); ++i) {
        dst[i] = static_cast<double>(src[i]);
      }
    } else {
      for (vtkIdType t = 0; t < tuples; ++t) {
        for (int c = 0; c < nc; ++c) {
          dst[static_cast<size_t>(t) * nc + c] = arr->GetComponent(t, c);
        }
      }
    }
    out.push_back(std::move(d));
  }
}

// Fills storage and grid from the structured-grid leaves. Returns PHX_OK or a status with
// the problem in why.
int Convert(vtkDataObject *data, Storage &s, phx_grid &g, double budget, std::string &why) {
  Leaves leaves;
  CollectLeaves(data, leaves);
  // The budget, for every format (CGNS and .p3d have no header check before VTK): what
  // VTK holds now plus the doubles copied next, before they are allocated.
  double copy = 0;
  for (vtkStructuredGrid *sg : leaves.grids) {
    copy += 24.0 * double(sg->GetNumberOfPoints());
    for (vtkDataSetAttributes *attrs : {static_cast<vtkDataSetAttributes *>(sg->GetPointData()),
                                        static_cast<vtkDataSetAttributes *>(sg->GetCellData())}) {
      for (int a = 0; attrs && a < attrs->GetNumberOfArrays(); ++a) {
        if (vtkDataArray *arr = vtkDataArray::SafeDownCast(attrs->GetAbstractArray(a))) {
          copy += 8.0 * double(arr->GetNumberOfValues());
        }
      }
    }
  }
  const double held = 1024.0 * double(data ? data->GetActualMemorySize() : 0);
  if (held + copy > budget) {
    why = BudgetText(held + copy, budget, "the grid (VTK's copy and phx's)");
    return PHX_E_NOMEM;
  }
  int64_t offset = 0, cells = 0;
  size_t skipped = 0;
  for (vtkStructuredGrid *sg : leaves.grids) {
    int d[3];
    sg->GetDimensions(d);
    vtkPoints *pts = sg->GetPoints();
    vtkIdType n = pts ? pts->GetNumberOfPoints() : 0;
    if (n == 0) {
      continue;
    }
    if (d[0] < 2 || d[1] < 2 || d[2] < 2) {
      ++skipped;
      continue;
    }
    // The core's one counting rule, before anything is read: the points against the
    // dimensions. The block's number is the one it gets in grid.blocks, as in every other
    // message of phx and the mapper (from 0, counting only the 3D blocks kept). Arrays of another
    // length are not read at all (CopyArrays skips them: a legacy FIELD in CELL_DATA may hold any
    // length).
    const int64_t dims[3] = {d[0], d[1], d[2]};
    char counts[256];
    if (phx_check_block_counts(counts, sizeof counts, s.blocks.size(), dims, static_cast<size_t>(n),
                               nullptr, 0) != PHX_OK) {
      why = counts;
      return PHX_E_FORMAT;
    }
    const int64_t expect = static_cast<int64_t>(n);
    s.xyz.emplace_back(static_cast<size_t>(3 * n));
    double *dst = s.xyz.back().data();
    vtkDataArray *arr = pts->GetData();
    vtkFloatArray *fa = vtkFloatArray::SafeDownCast(arr);
    vtkDoubleArray *da = vtkDoubleArray::SafeDownCast(arr);
    if (fa && fa->GetNumberOfComponents() == 3) {
      CopyPoints(dst, fa->GetPointer(0), n);
    } else if (da && da->GetNumberOfComponents() == 3) {
      CopyPoints(dst, da->GetPointer(0), n);
    } else {
      for (vtkIdType i = 0; i < n; ++i) {
        pts->GetPoint(i, dst + 3 * i);
      }
    }
    phx_block b;
    b.xyz = dst;
    b.dims[0] = d[0];
    b.dims[1] = d[1];
    b.dims[2] = d[2];
    b.id_offset = offset;
    s.blocks.push_back(b);
    const int64_t ncells = static_cast<int64_t>(d[0] - 1) * (d[1] - 1) * (d[2] - 1);
    s.data.emplace_back();
    CopyArrays(sg->GetPointData(), PHX_POINT_DATA, static_cast<vtkIdType>(expect), s.data.back());
    CopyArrays(sg->GetCellData(), PHX_CELL_DATA, static_cast<vtkIdType>(ncells), s.data.back());
    offset += expect;
    cells += ncells;
  }
  if (s.blocks.empty()) {
    if (skipped > 0) {
      why = "no 3D structured blocks (2D grid?): " + std::to_string(skipped) +
            " block(s) one point thick along some axis";
    } else if (leaves.other > 0) {
      why = "no structured-grid blocks (the file holds " + std::to_string(leaves.other) +
            " dataset(s) of other types)";
    } else {
      why = "no grid points (empty dataset)";
    }
    return PHX_E_FORMAT;
  }
  // The views: no vector of s.data grows after this, so the pointers stay valid.
  const size_t nb = s.blocks.size();
  s.arrays.resize(nb);
  s.arrayPtrs.assign(nb, nullptr);
  s.arrayCounts.assign(nb, 0);
  for (size_t k = 0; k < nb; ++k) {
    for (const ArrayData &a : s.data[k]) {
      phx_grid_array v;
      v.name = a.name.c_str();
      v.association = a.association;
      v.components = a.components;
      v.values = a.values.data();
      s.arrays[k].push_back(v);
    }
    s.arrayCounts[k] = s.arrays[k].size();
    s.arrayPtrs[k] = s.arrays[k].empty() ? nullptr : s.arrays[k].data();
  }
  g.nblocks = nb;
  g.blocks = s.blocks.data();
  g.arrays = s.arrayPtrs.data();
  g.narrays = s.arrayCounts.data();
  g.total_points = offset;
  g.total_cells = cells;
  g.skipped_2d = skipped;
  return PHX_OK;
}

// -------------------------------------------------------------------- driver

int Read(phx_grid *grid, const char *path_c, const char *q_c, double budget, Failure &f) {
  const std::string path = path_c;
  const bool gz = EndsWith(Lower(path), ".gz");
  const std::string ext = Extension(gz ? path.substr(0, path.size() - 3) : path);
  const bool plot3d = ext != ".vts" && ext != ".vtk" && ext != ".cgns" && ext != ".p3d";
  if (q_c && !plot3d) {
    f = Fail(PHX_E_INVALID, path, "a Q file only goes with a PLOT3D xyz file");
    return f.status;
  }
  if (!CheckFile(path, f) || (q_c && !CheckFile(q_c, f))) {
    return f.status;
  }

  // Unpack .gz files; the format is then chosen from the name without ".gz".
  TempFile tmpMain, tmpQ;
  std::string readPath = path, readQ = q_c ? q_c : "";
  if (gz) {
    if (!Gunzip(path, tmpMain, f)) {
      return f.status;
    }
    readPath = tmpMain.path;
    std::string why;
    if (ext == ".p3d" && !AnchorMetaNames(readPath, MetaFolder(path), why)) {
      f = Fail(PHX_E_IO, path, why);
      return f.status;
    }
  } else if (ext == ".p3d" && path.find('/') == std::string::npos) {
    readPath = "./" + path; // VTK's meta reader would look for a bare name's files under "/"
  }
  if (q_c && EndsWith(Lower(readQ), ".gz")) {
    if (!Gunzip(q_c, tmpQ, f)) {
      return f.status;
    }
    readQ = tmpQ.path;
  }

  // What the header claims, against the file's size and the budget, before VTK allocates.
  bool blameQ = false;
  {
    Claim claim;
    std::string why;
    const double size = FileSize(readPath);
    bool fits = true;
    if (ext == ".vts") {
      fits = CheckVtsClaims(readPath, size, claim, why);
    } else if (ext == ".vtk") {
      fits = CheckLegacyClaims(readPath, size, claim, why);
    } else if (ext == ".p3d") {
      fits = CheckPlot3DMetaFiles(readPath, why);
    } else if (plot3d && !LooksLikeText(readPath)) {
      fits = CheckPlot3DFiles(readPath, q_c ? readQ : std::string(), claim, why, blameQ);
    }
    if (!fits) {
      f = Fail(PHX_E_FORMAT, blameQ ? std::string(q_c) : path, why);
      return f.status;
    }
    if (claim.memory > budget) {
      f = Fail(PHX_E_NOMEM, path, BudgetText(claim.memory, budget, "the grid"));
      return f.status;
    }
  }

  Messages m;
  Output out;
  bool ok = false;
  std::string printed;
  {
    StderrCapture capture(path);
    QuietVTK quiet(&m);
    if (ext == ".vts") {
      ok = ReadXML(readPath, m, out);
    } else if (ext == ".vtk") {
      ok = ReadLegacy(readPath, m, out);
    } else if (ext == ".cgns") {
      ok = ReadCGNS(readPath, m, out);
    } else if (ext == ".p3d") {
      ok = ReadPlot3DMeta(readPath, m, out);
    } else {
      ok = ReadPlot3D(readPath, q_c ? readQ.c_str() : nullptr, q_c ? q_c : "", m, out, blameQ);
    }
    printed = capture.Finish();
  }
  if (!ok) {
    std::string why = out.why;
    if (why.empty()) {
      why = printed;
    } else if (!printed.empty() && why.find(printed) == std::string::npos) {
      why += " (" + printed + ")";
    }
    ReplaceAll(why, tmpMain.path, path);
    if (q_c) {
      ReplaceAll(why, tmpQ.path, q_c);
    }
    f = Fail(PHX_E_FORMAT, blameQ ? std::string(q_c) : path, why);
    return f.status;
  }

  std::unique_ptr<Storage> s(new Storage);
  phx_grid g;
  std::memset(&g, 0, sizeof(g));
  std::string why;
  int status = Convert(out.data, *s, g, budget, why);
  if (status != PHX_OK) {
    f = Fail(status, path, why);
    return status;
  }
  g.internal_ = s.release();
  *grid = g;
  return PHX_OK;
}

} // namespace

extern "C" void phx_io_set_abort_guard(int on) { abort_guard::enabled = on != 0; }

extern "C" uint64_t phx_grid_memory_budget(uint64_t max_bytes) {
  if (max_bytes > 0) {
    return max_bytes;
  }
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  // Unknown: 4 GiB, a budget any machine that renders grids has.
  return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) / 2 : uint64_t(4) << 30;
}

extern "C" int phx_grid_memory_check(char *err, size_t errlen, double need, uint64_t max_bytes,
                                     const char *what) {
  const double budget = double(phx_grid_memory_budget(max_bytes));
  if (need <= budget) {
    return PHX_OK;
  }
  if (err && errlen > 0) {
    std::snprintf(err, errlen, "%s", BudgetText(need, budget, what).c_str());
  }
  return PHX_E_NOMEM;
}

extern "C" int phx_grid_read(phx_grid *grid, const char *path, const char *q_path, char *err,
                             size_t errlen) {
  return phx_grid_read_limited(grid, path, q_path, 0, err, errlen);
}

extern "C" int phx_grid_read_limited(phx_grid *grid, const char *path, const char *q_path,
                                     uint64_t max_bytes, char *err, size_t errlen) {
  if (err && errlen > 0) {
    err[0] = '\0';
  }
  if (!grid || !path || !*path) {
    WriteError(err, errlen, path && *path ? path : "(no path)",
               grid ? "no file name given" : "no grid to read into");
    if (grid) {
      std::memset(grid, 0, sizeof(*grid));
    }
    return PHX_E_INVALID;
  }
  std::memset(grid, 0, sizeof(*grid));
  Failure f;
  int status;
  try {
    status = Read(grid, path, q_path, double(phx_grid_memory_budget(max_bytes)), f);
  } catch (const std::bad_alloc &) {
    f = Fail(PHX_E_NOMEM, path, "out of memory");
    status = PHX_E_NOMEM;
  } catch (const std::exception &e) {
    f = Fail(PHX_E_FORMAT, path, e.what());
    status = PHX_E_FORMAT;
  } catch (...) {
    f = Fail(PHX_E_FORMAT, path, "unexpected exception while reading");
    status = PHX_E_FORMAT;
  }
  if (status != PHX_OK) {
    std::memset(grid, 0, sizeof(*grid));
    WriteError(err, errlen, f.where, f.what);
  }
  return status;
}

extern "C" void phx_grid_free(phx_grid *grid) {
  if (!grid) {
    return;
  }
  delete static_cast<Storage *>(grid->internal_);
  std::memset(grid, 0, sizeof(*grid));
}

extern "C" const phx_grid_array *phx_grid_find_array(const phx_grid *grid, size_t block,
                                                     const char *name, int association) {
  if (!grid || !name || block >= grid->nblocks || !grid->arrays || !grid->narrays) {
    return nullptr;
  }
  const phx_grid_array *list = grid->arrays[block];
  for (size_t i = 0; list && i < grid->narrays[block]; ++i) {
    if ((association == PHX_ANY_DATA || list[i].association == association) && list[i].name &&
        std::strcmp(list[i].name, name) == 0) {
      return &list[i];
    }
  }
  return nullptr;
}

extern "C" int phx_grid_array_names(const phx_grid *grid, char *out, size_t outlen,
                                    int association) {
  if (!grid || (!out && outlen > 0)) {
    return PHX_E_INVALID;
  }
  std::vector<const char *> names;
  for (size_t b = 0; grid->arrays && grid->narrays && b < grid->nblocks; ++b) {
    for (size_t i = 0; grid->arrays[b] && i < grid->narrays[b]; ++i) {
      const phx_grid_array &a = grid->arrays[b][i];
      if (!a.name || (association != PHX_ANY_DATA && a.association != association)) {
        continue;
      }
      bool seen = false;
      for (const char *n : names) {
        seen = seen || std::strcmp(n, a.name) == 0;
      }
      if (!seen) {
        names.push_back(a.name);
      }
    }
  }
  if (outlen > 0) {
    size_t at = 0;
    out[0] = '\0';
    for (size_t i = 0; i < names.size() && at + 1 < outlen; ++i) {
      int w = std::snprintf(out + at, outlen - at, "%s%s", i ? ", " : "", names[i]);
      if (w < 0) {
        break;
      }
      at += static_cast<size_t>(w);
    }
  }
  return names.size() > static_cast<size_t>(INT32_MAX) ? INT32_MAX : static_cast<int>(names.size());
}

extern "C" int phx_grid_bounds(const phx_grid *grid, double bounds[6]) {
  if (!grid || !bounds) {
    return PHX_E_INVALID;
  }
  double b[6] = {HUGE_VAL, -HUGE_VAL, HUGE_VAL, -HUGE_VAL, HUGE_VAL, -HUGE_VAL};
  bool any = false;
  for (size_t k = 0; k < grid->nblocks; ++k) {
    const phx_block &blk = grid->blocks[k];
    if (!blk.xyz) {
      continue;
    }
    const int64_t n = blk.dims[0] * blk.dims[1] * blk.dims[2];
    for (int64_t i = 0; i < n; ++i) {
      const double *p = blk.xyz + 3 * i;
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        continue;
      }
      any = true;
      for (int a = 0; a < 3; ++a) {
        b[2 * a] = p[a] < b[2 * a] ? p[a] : b[2 * a];
        b[2 * a + 1] = p[a] > b[2 * a + 1] ? p[a] : b[2 * a + 1];
      }
    }
  }
  if (!any) {
    return PHX_E_INVALID;
  }
  std::memcpy(bounds, b, sizeof(b));
  return PHX_OK;
}

extern "C" int phx_gen_write_vts(const phx_gen_grid *g, const char *path, char *err,
                                 size_t errlen) {
  if (!g || !g->xyz || !path) {
    WriteError(err, errlen, "phx export", "no grid or no output path");
    return PHX_E_INVALID;
  }
  vtkNew<vtkStructuredGrid> sg;
  sg->SetDimensions(static_cast<int>(g->block.dims[0]), static_cast<int>(g->block.dims[1]),
                    static_cast<int>(g->block.dims[2]));
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(g->npoints);
  for (vtkIdType p = 0; p < g->npoints; ++p) pts->SetPoint(p, g->xyz + 3 * p);
  sg->SetPoints(pts);
  // The generator's fields under the names phx render uses for built-in grids.
  auto add = [&](vtkDataSetAttributes *attrs, const char *name, const double *v, vtkIdType n,
                 int comps) {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    a->SetNumberOfComponents(comps);
    a->SetNumberOfTuples(n);
    std::copy(v, v + n * comps, a->GetPointer(0));
    attrs->AddArray(a);
  };
  add(sg->GetPointData(), "density", g->density, g->npoints, 1);
  add(sg->GetCellData(), "kappa", g->kappa, g->ncells, g->nbands);
  add(sg->GetCellData(), "emission", g->emission, g->ncells, g->nbands);
  sg->GetPointData()->SetActiveScalars("density");
  vtkNew<vtkXMLStructuredGridWriter> w;
  w->SetFileName(path);
  w->SetInputData(sg);
  // Inline (base64) rather than appended data: VTK up to 9.2, ParaView 5.11's included,
  // cannot read appended data under an expat with reparse deferral (phx_xml_reader.h), and
  // these files are for any VTK.
  w->SetDataModeToBinary();
  w->SetCompressorTypeToZLib();
  // Opening the file first gives the system's reason (VTK's own message has none); VTK
  // prints a failed write as several log lines, so its messages are kept quiet and the
  // writer's error code decides.
  if (FILE *probe = std::fopen(path, "wb")) {
    std::fclose(probe);
  } else {
    WriteError(err, errlen, path, std::string("cannot write: ") + std::strerror(errno));
    return PHX_E_IO;
  }
  Messages m;
  int ok, code;
  {
    QuietVTK quiet(&m);
    ok = w->Write();
    code = static_cast<int>(w->GetErrorCode());
  }
  if (!ok || code != vtkErrorCode::NoError || m.AnyError()) {
    const std::string why = code == vtkErrorCode::OutOfDiskSpaceError ? "out of disk space"
                            : !m.First().empty()                      ? m.First()
                                                                      : "cannot be written";
    WriteError(err, errlen, path, "write failed: " + why);
    std::remove(path); // no partial file
    return PHX_E_IO;
  }
  return PHX_OK;
}
