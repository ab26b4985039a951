/*
 * phx_io_internal.h - the one hook of phx_vtkio that its fuzz target needs; not for the tool.
 */
#ifndef PHX_IO_INTERNAL_H
#define PHX_IO_INTERNAL_H

#ifdef __cplusplus
extern "C" {
#endif

/* Whether phx_grid_read turns a SIGABRT during a VTK read into one line and exit status 2
 * (on: the default, what the phx tool needs). The loader's fuzz target turns it off, so
 * that an abort inside a reader is a crash that libFuzzer reports and saves the input of,
 * not a quiet _exit. */
void phx_io_set_abort_guard(int on);

#ifdef __cplusplus
}
#endif

#endif /* PHX_IO_INTERNAL_H */
