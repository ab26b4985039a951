/* osmesa.c - the headless GL context (phx_gl_osmesa.h). */
#include "phx_gl_osmesa.h"

#include <stdio.h>
#include <stdlib.h>

#include <GL/osmesa.h>

struct phx_osmesa {
  OSMesaContext ctx;
  unsigned char buffer[16 * 16 * 4]; /* the compositor draws into its own float target */
};

int phx_osmesa_open(phx_osmesa **out, char *err, size_t errlen) {
  static const int versions[2][2] = {{4, 5}, {3, 3}};
  *out = NULL;
  phx_osmesa *m = (phx_osmesa *)calloc(1, sizeof *m);
  if (!m) {
    if (err && errlen) snprintf(err, errlen, "OSMesa: out of memory");
    return PHX_E_NOMEM;
  }
  for (int v = 0; v < 2 && !m->ctx; ++v) {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0,
                           OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, versions[v][0],
                           OSMESA_CONTEXT_MINOR_VERSION, versions[v][1], 0};
    m->ctx = OSMesaCreateContextAttribs(attribs, NULL);
  }
  if (!m->ctx) {
    if (err && errlen) snprintf(err, errlen, "OSMesa: cannot create a GL 3.3 core context");
    free(m);
    return PHX_E_GL;
  }
  if (!OSMesaMakeCurrent(m->ctx, m->buffer, GL_UNSIGNED_BYTE, 16, 16)) {
    if (err && errlen) snprintf(err, errlen, "OSMesa: cannot make the context current");
    OSMesaDestroyContext(m->ctx);
    free(m);
    return PHX_E_GL;
  }
  *out = m;
  return PHX_OK;
}

void phx_osmesa_close(phx_osmesa *m) {
  if (!m) return;
  OSMesaDestroyContext(m->ctx);
  free(m);
}

phx_gl_proc phx_osmesa_getproc(void *user, const char *name) {
  (void)user;
  return (phx_gl_proc)OSMesaGetProcAddress(name);
}
