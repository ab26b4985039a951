/*
 * phx_classify.c - the installed C targets without VTK: the core classifies a unit cube
 * in three views whose case group DESIGN.md's table predicts from the faces in front, and
 * the compositor (phx_gl) is linked and refuses a context without GL entry points.
 * Exit 0 when every check holds, 1 otherwise.
 */
#include <stdio.h>
#include <string.h>

#include "phx.h"
#include "phx_gl.h"

/* VTK_HEXAHEDRON's numbering: 0-1-2-3 the face z = 0, 4-5-6-7 the face z = 1 above it. */
static const double cube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                  {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

static int failures = 0;

/* Classifies the cell seen from position (looking at the cube's centre) and checks that
 * the case is one of the expected ones (want, PHX_CASE_COUNT_-terminated). */
static void check(const char *what, const double xyz[8][3], const double position[3], int parallel,
                  const phx_case *want) {
  phx_camera_desc desc;
  memset(&desc, 0, sizeof desc);
  memcpy(desc.position, position, sizeof desc.position);
  desc.focal_point[0] = desc.focal_point[1] = desc.focal_point[2] = 0.5;
  desc.view_up[1] = 1;
  desc.parallel = parallel;
  phx_view view;
  if (phx_view_init(&view, &desc) != PHX_OK) {
    printf("FAIL %s: phx_view_init\n", what);
    failures++;
    return;
  }
  double p[8][3];
  if (phx_view_project(&p[0][0], &view, &xyz[0][0], 8, 3) != 0) {
    printf("FAIL %s: a vertex behind the eye\n", what);
    failures++;
    return;
  }
  phx_hex_class c;
  const int kase = phx_classify_hex(&c, (const double(*)[3])p);
  int ok = 0;
  for (const phx_case *w = want; *w != PHX_CASE_COUNT_; ++w) ok |= kase == (int)*w;
  printf("%s %s: %s\n", ok ? "ok" : "FAIL", what, phx_case_name((phx_case)kase));
  failures += !ok;
}

static phx_gl_proc no_gl(void *user, const char *name) {
  (void)user;
  (void)name;
  return NULL;
}

int main(void) {
  /* Straight at the face z = 1 in perspective: one face in front, the far face projects
   * inside it: count 4. */
  const double above[3] = {0.5, 0.5, 4};
  const phx_case count4[] = {PHX_CASE_COUNT4, PHX_CASE_COUNT_};
  check("face-on perspective", cube, above, 0, count4);

  /* Towards a corner: three faces sharing vertex 6 in front: standard, A or B. */
  const double corner[3] = {3.1, 2.3, 4.7};
  const phx_case count1[] = {PHX_CASE_STANDARD, PHX_CASE_A, PHX_CASE_B, PHX_CASE_COUNT_};
  check("corner parallel", cube, corner, 1, count1);

  /* Vertex 6 moved onto vertex 7: coincident vertices, always degenerate. */
  double squashed[8][3];
  memcpy(squashed, cube, sizeof squashed);
  memcpy(squashed[6], cube[7], sizeof squashed[6]);
  const phx_case degenerate[] = {PHX_CASE_DEGENERATE, PHX_CASE_COUNT_};
  check("coincident vertices", squashed, corner, 1, degenerate);

  /* The compositor: no context, so no entry points; it must say so, not crash. */
  phx_gl *gl = NULL;
  char err[256];
  const int st = phx_gl_create(&gl, err, sizeof err, no_gl, NULL);
  const int gl_ok = st == PHX_E_GL && gl == NULL && err[0] != '\0';
  printf("%s phx_gl_create without GL: %s (%s)\n", gl_ok ? "ok" : "FAIL", phx_status_string(st),
         err);
  failures += !gl_ok;
  return failures ? 1 : 0;
}
