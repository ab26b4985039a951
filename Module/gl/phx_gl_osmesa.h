/*
 * phx_gl_osmesa.h - a headless GL context for the compositor: OSMesa (Mesa's off-screen
 * GL, llvmpipe here), core profile 4.5 or else 3.3, no X server. A separate library
 * (phx_gl_osmesa) so that phx_gl itself links no GL.
 */
#ifndef PHX_GL_OSMESA_H
#define PHX_GL_OSMESA_H

#include <stddef.h>

#include "phx_gl.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct phx_osmesa phx_osmesa;

/* Creates the context and makes it current on this thread. Returns PHX_OK, or PHX_E_GL
 * with a one-line message in err. */
int phx_osmesa_open(phx_osmesa **out, char *err, size_t errlen);
void phx_osmesa_close(phx_osmesa *m);

/* A phx_gl_getproc_fn for phx_gl_create (user is ignored). */
phx_gl_proc phx_osmesa_getproc(void *user, const char *name);

#ifdef __cplusplus
}
#endif

#endif
