// phx_xml_reader.cxx - see phx_xml_reader.h.
// Expat's reparse deferral (2.6, backported as a CVE fix) delays the start-tag callback by
// which vtkXMLDataParser (VTK 9.1, 9.2) stops at AppendedData, so expat goes on into the
// data and fails (VTK issue 19258); VTK's own fix (after 9.2) turns deferral off for each
// parser, as NoDeferralParser does from outside.
#include "phx_xml_reader.h"

#include <vtkObjectFactory.h>
#include <vtkXMLDataParser.h>
#include <vtk_expat.h>

#include <dlfcn.h>

namespace {

typedef XML_Bool (*SetReparseDeferralFn)(XML_Parser, XML_Bool);

// Looked up at run time: older expat builds lack the symbol, and one binary must run on both.
SetReparseDeferralFn SetReparseDeferral() {
#if VTK_MODULE_USE_EXTERNAL_vtkexpat
  static const SetReparseDeferralFn fn =
      reinterpret_cast<SetReparseDeferralFn>(dlsym(RTLD_DEFAULT, "XML_SetReparseDeferralEnabled"));
  return fn;
#else
  // VTK's bundled expat (with mangled names) predates reparse deferral in 9.1 and 9.2,
  // and the system's function must never be handed its parser.
  return nullptr;
#endif
}

class NoDeferralParser : public vtkXMLDataParser {
public:
  static NoDeferralParser *New();
  vtkTypeMacro(NoDeferralParser, vtkXMLDataParser);

protected:
  // Where both Parse() and InitializeParser() get their expat parser in VTK 9.1 and 9.2.
  int CreateParser() override {
    const int ok = this->Superclass::CreateParser();
    SetReparseDeferralFn set = SetReparseDeferral();
    if (ok && set && this->Parser) {
      set(static_cast<XML_Parser>(this->Parser), XML_FALSE);
    }
    return ok;
  }
};
vtkStandardNewMacro(NoDeferralParser);

class NoDeferralReader : public vtkXMLStructuredGridReader {
public:
  static NoDeferralReader *New();
  vtkTypeMacro(NoDeferralReader, vtkXMLStructuredGridReader);

protected:
  void CreateXMLParser() override {
    if (this->XMLParser) {
      this->DestroyXMLParser();
    }
    this->XMLParser = NoDeferralParser::New();
  }
};
vtkStandardNewMacro(NoDeferralReader);

} // namespace

vtkSmartPointer<vtkXMLStructuredGridReader> phx_xml_structured_grid_reader() {
  return vtkSmartPointer<vtkXMLStructuredGridReader>::Take(NoDeferralReader::New());
}

int phx_xml_expat_has_reparse_deferral() { return SetReparseDeferral() != nullptr; }
