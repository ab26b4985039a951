/* status.c - status strings. */
#include "phx.h"

const char *phx_status_string(int status) {
  switch (status) {
  case PHX_OK: return "ok";
  case PHX_E_INVALID: return "invalid argument";
  case PHX_E_NOMEM: return "out of memory";
  case PHX_E_RANGE: return "buffer too small";
  case PHX_E_IO: return "input/output error";
  case PHX_E_FORMAT: return "malformed input";
  case PHX_E_THREAD: return "could not start a thread";
  default: return status > 0 ? "ok (count)" : "unknown error";
  }
}
