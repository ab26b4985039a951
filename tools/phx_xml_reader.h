// phx_xml_reader.h - VTK's .vts reader with expat's reparse deferral turned off, for the
// phx tool's readers (phx_io.cxx) and the VTK C++ tests: the one home of that workaround.
#ifndef phx_xml_reader_h
#define phx_xml_reader_h

#include <vtkSmartPointer.h>
#include <vtkXMLStructuredGridReader.h>

// A new vtkXMLStructuredGridReader whose XML parser turns off expat's reparse deferral
// when the expat in this process has it (expat 2.6, or a backport such as Debian
// bookworm's libexpat1 2.5.0-1+deb12u2). With deferral on, VTK 9.1 and 9.2 fail on .vts
// files with appended data ("not well-formed (invalid token)"). Use it as the stock reader.
vtkSmartPointer<vtkXMLStructuredGridReader> phx_xml_structured_grid_reader();

// 1 when the expat loaded in this process has reparse deferral (it exports
// XML_SetReparseDeferralEnabled), so that phx_xml_structured_grid_reader's workaround is
// active; 0 when it has none (the workaround is then inactive and not needed).
int phx_xml_expat_has_reparse_deferral();

#endif
