/* compositor.c - the GL compositor (phx_gl.h). */
#include "phx_gl.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <GL/glcorearb.h>

/* The shaders, embedded from the GLSL files of shaders/ at build time (cmake/phx_embed.cmake). */
extern const char phx_shader_fan_vert[], phx_shader_fan_frag[];
extern const char phx_shader_composite_vert[], phx_shader_composite_frag[];

typedef struct gl_api {
#define PHX_GL_FUNC(ret, name, args) ret(APIENTRY *name) args;
#include "gl_funcs.h"
#include "gl_funcs_segments.h"
#undef PHX_GL_FUNC
} gl_api;

#define PHX_GL_PSI_SIZE 256

#define PHX_GL_VARIANTS 96 /* 3 models x 2 thicknesses x 4 integrations x 2 projections x 2 clips */
/* Resolve variants (fan.frag.glsl, PHX_RESOLVE): the lists' longest length, rounded up to
 * 16 << 2k, k < PHX_GL_DEPTH_CLASSES; a pixel with more than the last (4096) keeps no
 * segments. */
#define PHX_GL_DEPTH_CLASSES 5

/* Kept segments: each fragment of a recorded frame as a node of 6 words (fan.frag.glsl). */
#define PHX_GL_NODE_BYTES 24

struct phx_gl {
  gl_api f;
  char renderer[128], version[128];
  GLint max_tbo, max_size, subpixel_bits;
  /* GL_MAX_TEXTURE_SIZE (lowered by phx_gl_set_texture_limit), which bounds the points
   * texture at max_tex^2 / 8 cells. */
  GLint max_tex;
  GLuint variants[PHX_GL_VARIANTS];
  /* Kept segments (phx_gl_frame.keep): the recording variants, the resolving ones, their
   * uniforms, the three buffers (heads, nodes, counters) and what the record holds. */
  int segments_ok; /* GL 4.3 and its entry points */
  GLuint record_variants[PHX_GL_VARIANTS], resolve_variants[PHX_GL_DEPTH_CLASSES][4 * 3];
  GLint u_width, u_nodes_cap, u_rank_base, u_clear;
  GLuint seg_buf[3];
  size_t seg_pixels, seg_nodes; /* allocated */
  struct {
    uint64_t tag;   /* 0: none */
    int width, height, model, depth_class;
    uint64_t nodes;
    float *depth;   /* the scene depth it was clipped to, or NULL */
    size_t depth_cap;
    int clipped, region;
    double region_box[6];
  } kept;
  /* The fragments the last full frame drew (its GL_SAMPLES_PASSED): a record's size. */
  uint64_t last_fragments;
  GLuint program, cells_buf, cells_tex, points_tex, fbo, target;
  /* The vertex chunks' ring (render_frame): PHX_GL_RING buffers, each with its vertex
   * array, allocated once at ring_bytes and refilled in turn. */
  GLuint vao[PHX_GL_RING], vbo[PHX_GL_RING];
  size_t ring_bytes;
  GLint u_ndc, u_cells, u_points, u_points_row, u_pixel;
  GLint u_eye, u_eye_lo, u_right, u_up, u_forward, u_scene_depth;
  GLint u_region, u_region_lo, u_region_hi, u_region_open_lo, u_region_open_hi;
  GLuint depth_tex, scalars_buf, scalars_tex, tf_tex;
  /* Compact points (phx_gl_set_point_ids): when compact, the npoint_ids sorted ids (none
   * at all, maybe) of the cells in points_tex; else every cell is at its own id. */
  GLuint point_ids_buf, point_ids_tex;
  size_t npoint_ids;
  int compact;
  GLint u_point_ids, u_point_ids_count;
  GLint u_scalars, u_tf, u_tf_range, u_tf_scale, u_tf_offset, u_tf_samples, u_tf_tolerance;
  GLint u_psi, u_psi_scale, u_psi_offset;
  GLuint psi_tex;
  int tf_n;
  float tf_lo, tf_hi;
  size_t nscalar_cells;
  float *rows; /* images flipped between row 0 at the top and GL's order */
  size_t rows_cap;
  /* The composite over a host's framebuffer, and the host's depth read back. */
  GLuint composite, composite_vao, tau_tex, sums_tex, depth_fbo, depth_rb;
  GLint uc_image, uc_tau, uc_origin, uc_source, uc_pass, uc_gray;
  GLenum depth_format;
  int depth_w, depth_h;
  phx_gl_model last_model;
  int have_frame;
  GLuint queries[2];
  int width, height; /* of the target */
  size_t ncells, cells_alloc; /* cell data filled (phx_gl_put_cells) and allocated */
  /* The points texture (phx_gl_alloc_points): cells it holds, cells per row, and how many
   * of them phx_gl_put_points has filled, in order from the first. */
  size_t points_alloc, points_row, npoints_cells;
};

static void set_err(char *err, size_t errlen, const char *fmt, ...) {
  if (!err || !errlen) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(err, errlen, fmt, ap);
  va_end(ap);
}

/* PHX_OK, or PHX_E_GL naming the pass and the first pending GL error. */
static int check(phx_gl *gl, char *err, size_t errlen, const char *pass) {
  const GLenum e = gl->f.GetError();
  if (e == GL_NO_ERROR) return PHX_OK;
  while (gl->f.GetError() != GL_NO_ERROR) {
  }
  set_err(err, errlen, "GL error 0x%04x in %s", (unsigned)e, pass);
  return PHX_E_GL;
}

static GLuint compile(phx_gl *gl, char *err, size_t errlen, GLenum type, const char *version,
                      const char *defines, const char *src, const char *name) {
  const GLchar *parts[3] = {version, defines, src};
  const GLuint s = gl->f.CreateShader(type);
  gl->f.ShaderSource(s, 3, parts, NULL);
  gl->f.CompileShader(s);
  GLint ok = 0;
  gl->f.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[512] = "";
    gl->f.GetShaderInfoLog(s, sizeof log, NULL, log);
    for (char *c = log; *c; ++c)
      if (*c == '\n') *c = ' ';
    set_err(err, errlen, "shader %s does not compile: %s", name, log);
    gl->f.DeleteShader(s);
    return 0;
  }
  return s;
}

/* x as hi + lo, two floats (about 48 bits), hi the nearest float. hi goes through a
 * volatile: GCC 12 at -O3 vectorises (double)(float)x into x (found here: the lo parts
 * came out 0), which would silently drop the low half. */
static void split_float(double x, float *hi, float *lo) {
  volatile float h = (float)x;
  const float rounded = h;
  *hi = rounded;
  *lo = (float)(x - (double)rounded);
}

/* Compiles and links a program of two embedded shaders, GLSL 3.30 (4.30 with glsl430);
 * 0 with err set on failure. */
static GLuint link_program(phx_gl *gl, char *err, size_t errlen, int glsl430,
                           const char *defines, const char *vsrc, const char *fsrc,
                           const char *name) {
  const char *version = glsl430 ? "#version 430 core\n" : "#version 330 core\n";
  const GLuint vs = compile(gl, err, errlen, GL_VERTEX_SHADER, version, defines, vsrc, name);
  if (!vs) return 0;
  const GLuint fs = compile(gl, err, errlen, GL_FRAGMENT_SHADER, version, defines, fsrc, name);
  if (!fs) {
    gl->f.DeleteShader(vs);
    return 0;
  }
  const GLuint prog = gl->f.CreateProgram();
  gl->f.AttachShader(prog, vs);
  gl->f.AttachShader(prog, fs);
  gl->f.LinkProgram(prog);
  gl->f.DeleteShader(vs);
  gl->f.DeleteShader(fs);
  GLint ok = 0;
  gl->f.GetProgramiv(prog, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[512] = "";
    gl->f.GetProgramInfoLog(prog, sizeof log, NULL, log);
    set_err(err, errlen, "the %s program does not link: %s", name, log);
    gl->f.DeleteProgram(prog);
    return 0;
  }
  return prog;
}

/* The fan program's variant for a frame: the model, thickness, integration, projection
 * and clipping are compile-time constants of each variant (fan.frag.glsl), so that no
 * fragment pays for another variant's branches: a CPU rasteriser (llvmpipe) runs both
 * sides of a branch under a mask. Integration only varies for transfer functions. */
static int variant_key(int model, int exact, int integration, int perspective, int clip) {
  return model + 3 * (exact + 2 * ((model == PHX_GL_TF ? integration : 0) +
                                   4 * (perspective + 2 * clip)));
}

/* The passes of the fan program: a draw, a draw that also records its segments, and the
 * resolve of a record (compositor.c, "Kept segments"). */
enum { PASS_DRAW = 0, PASS_RECORD = 1, PASS_RESOLVE = 2 };

/* Makes the variant current (compiling it on first use) and looks up its uniforms. A
 * resolve variant (pass PASS_RESOLVE, depth_class its lists' length class) takes only the
 * model and integration of key: 3 x 4 of them a class. */
static int use_variant(phx_gl *gl, char *err, size_t errlen, int key, int pass,
                       int depth_class) {
  const int model = key % 3, exact = key / 3 % 2, integration = key / 6 % 4;
  const int perspective = key / 24 % 2, clip = key / 48;
  GLuint *slot = pass == PASS_DRAW     ? &gl->variants[key]
                 : pass == PASS_RECORD ? &gl->record_variants[key]
                                       : &gl->resolve_variants[depth_class][model + 3 * integration];
  if (!*slot) {
    char defines[224], name[64];
    int n = snprintf(defines, sizeof defines,
                     "#define PHX_MODEL %d\n#define PHX_THICKNESS %d\n#define PHX_TF_INTEGRATION %d\n"
                     "#define PHX_PERSPECTIVE %d\n#define PHX_CLIP %d\n",
                     model, pass == PASS_RESOLVE ? 0 : exact, integration,
                     pass == PASS_RESOLVE ? 0 : perspective, pass == PASS_RESOLVE ? 0 : clip);
    if (pass == PASS_RECORD) snprintf(defines + n, sizeof defines - (size_t)n, "#define PHX_RECORD 1\n");
    if (pass == PASS_RESOLVE)
      snprintf(defines + n, sizeof defines - (size_t)n, "#define PHX_RESOLVE %d\n",
               16 << (2 * depth_class));
    snprintf(name, sizeof name, "fan (variant %d%s)", key,
             pass == PASS_RECORD ? ", recording" : pass == PASS_RESOLVE ? ", resolve" : "");
    *slot = link_program(gl, err, errlen, pass != PASS_DRAW, defines,
                         pass == PASS_RESOLVE ? phx_shader_composite_vert : phx_shader_fan_vert,
                         phx_shader_fan_frag, name);
    if (!*slot) return PHX_E_GL;
  }
  gl->program = *slot;
  gl->f.UseProgram(gl->program);
  gl->u_width = gl->f.GetUniformLocation(gl->program, "u_width");
  gl->u_nodes_cap = gl->f.GetUniformLocation(gl->program, "u_nodes_cap");
  gl->u_rank_base = gl->f.GetUniformLocation(gl->program, "u_rank_base");
  gl->u_clear = gl->f.GetUniformLocation(gl->program, "u_clear");
  gl->u_ndc = gl->f.GetUniformLocation(gl->program, "u_ndc");
  gl->u_cells = gl->f.GetUniformLocation(gl->program, "u_cells");
  gl->u_points = gl->f.GetUniformLocation(gl->program, "u_points");
  gl->u_points_row = gl->f.GetUniformLocation(gl->program, "u_points_row");
  gl->u_point_ids = gl->f.GetUniformLocation(gl->program, "u_point_ids");
  gl->u_point_ids_count = gl->f.GetUniformLocation(gl->program, "u_point_ids_count");
  gl->u_pixel = gl->f.GetUniformLocation(gl->program, "u_pixel");
  gl->u_eye = gl->f.GetUniformLocation(gl->program, "u_eye");
  gl->u_eye_lo = gl->f.GetUniformLocation(gl->program, "u_eye_lo");
  gl->u_right = gl->f.GetUniformLocation(gl->program, "u_right");
  gl->u_up = gl->f.GetUniformLocation(gl->program, "u_up");
  gl->u_forward = gl->f.GetUniformLocation(gl->program, "u_forward");
  gl->u_scene_depth = gl->f.GetUniformLocation(gl->program, "u_scene_depth");
  gl->u_region = gl->f.GetUniformLocation(gl->program, "u_region");
  gl->u_region_lo = gl->f.GetUniformLocation(gl->program, "u_region_lo");
  gl->u_region_hi = gl->f.GetUniformLocation(gl->program, "u_region_hi");
  gl->u_region_open_lo = gl->f.GetUniformLocation(gl->program, "u_region_open_lo");
  gl->u_region_open_hi = gl->f.GetUniformLocation(gl->program, "u_region_open_hi");
  gl->u_scalars = gl->f.GetUniformLocation(gl->program, "u_scalars");
  gl->u_tf = gl->f.GetUniformLocation(gl->program, "u_tf");
  gl->u_tf_range = gl->f.GetUniformLocation(gl->program, "u_tf_range");
  gl->u_tf_scale = gl->f.GetUniformLocation(gl->program, "u_tf_scale");
  gl->u_tf_offset = gl->f.GetUniformLocation(gl->program, "u_tf_offset");
  gl->u_tf_samples = gl->f.GetUniformLocation(gl->program, "u_tf_samples");
  gl->u_tf_tolerance = gl->f.GetUniformLocation(gl->program, "u_tf_tolerance");
  gl->u_psi = gl->f.GetUniformLocation(gl->program, "u_psi");
  gl->u_psi_scale = gl->f.GetUniformLocation(gl->program, "u_psi_scale");
  gl->u_psi_offset = gl->f.GetUniformLocation(gl->program, "u_psi_offset");
  return PHX_OK;
}

static int build_program(phx_gl *gl, char *err, size_t errlen) {
  gl->composite = link_program(gl, err, errlen, 0, "", phx_shader_composite_vert,
                               phx_shader_composite_frag, "composite");
  if (!gl->composite) return PHX_E_GL;
  gl->uc_image = gl->f.GetUniformLocation(gl->composite, "u_image");
  gl->uc_tau = gl->f.GetUniformLocation(gl->composite, "u_tau");
  gl->uc_origin = gl->f.GetUniformLocation(gl->composite, "u_origin");
  gl->uc_source = gl->f.GetUniformLocation(gl->composite, "u_source");
  gl->uc_pass = gl->f.GetUniformLocation(gl->composite, "u_pass");
  gl->uc_gray = gl->f.GetUniformLocation(gl->composite, "u_gray");
  /* One variant now, so that a shader that does not compile is reported at creation. */
  const int s = use_variant(gl, err, errlen, variant_key(PHX_GL_ABSORPTION, 0, 0, 0, 0),
                            PASS_DRAW, 0);
  gl->f.UseProgram(0);
  return s;
}

int phx_gl_create(phx_gl **out, char *err, size_t errlen, phx_gl_getproc_fn getproc,
                  void *user) {
  if (err && errlen) err[0] = '\0';
  if (!out || !getproc) {
    set_err(err, errlen, "phx_gl_create: no output or no getproc");
    return PHX_E_INVALID;
  }
  *out = NULL;
  phx_gl *gl = (phx_gl *)calloc(1, sizeof *gl);
  if (!gl) {
    set_err(err, errlen, "phx_gl_create: out of memory");
    return PHX_E_NOMEM;
  }
  /* Fill the table; a missing entry point is named. */
#define PHX_GL_FUNC(ret, name, args)                                                       \
  {                                                                                        \
    const phx_gl_proc p = getproc(user, "gl" #name);                                       \
    if (!p) {                                                                              \
      set_err(err, errlen, "the GL context has no gl" #name " (needs GL 3.3 core)");      \
      free(gl);                                                                            \
      return PHX_E_GL;                                                                     \
    }                                                                                      \
    memcpy(&gl->f.name, &p, sizeof p);                                                     \
  }
#include "gl_funcs.h"
#undef PHX_GL_FUNC
  /* The kept segments' entry points: optional (segments_ok below). */
  int have_segment_funcs = 1;
#define PHX_GL_FUNC(ret, name, args)                                                       \
  {                                                                                        \
    const phx_gl_proc p = getproc(user, "gl" #name);                                       \
    have_segment_funcs &= p != NULL;                                                       \
    if (p) memcpy(&gl->f.name, &p, sizeof p);                                              \
  }
#include "gl_funcs_segments.h"
#undef PHX_GL_FUNC
  const char *ren = (const char *)gl->f.GetString(GL_RENDERER);
  const char *ver = (const char *)gl->f.GetString(GL_VERSION);
  snprintf(gl->renderer, sizeof gl->renderer, "%s", ren ? ren : "?");
  snprintf(gl->version, sizeof gl->version, "%s", ver ? ver : "?");
  GLint major = 0, minor = 0, dual = 0;
  gl->f.GetIntegerv(GL_MAJOR_VERSION, &major);
  gl->f.GetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33) {
    set_err(err, errlen, "GL %d.%d context (%s): the compositor needs GL 3.3 core", major,
            minor, gl->renderer);
    free(gl);
    return PHX_E_GL;
  }
  gl->f.GetIntegerv(GL_MAX_DUAL_SOURCE_DRAW_BUFFERS, &dual);
  gl->f.GetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &gl->max_tbo);
  gl->f.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &gl->max_size);
  gl->f.GetIntegerv(GL_MAX_TEXTURE_SIZE, &gl->max_tex);
  gl->f.GetIntegerv(GL_SUBPIXEL_BITS, &gl->subpixel_bits);
  gl->segments_ok = have_segment_funcs && major * 10 + minor >= 43;
  if (dual < 1) {
    set_err(err, errlen, "%s has no dual-source blending (GL_MAX_DUAL_SOURCE_DRAW_BUFFERS %d)",
            gl->renderer, dual);
    free(gl);
    return PHX_E_GL;
  }
  int s = build_program(gl, err, errlen);
  if (s == PHX_OK) {
    gl->f.GenVertexArrays(PHX_GL_RING, gl->vao);
    gl->f.GenBuffers(PHX_GL_RING, gl->vbo);
    gl->f.GenBuffers(1, &gl->cells_buf);
    gl->f.GenTextures(1, &gl->cells_tex);
    gl->f.GenTextures(1, &gl->points_tex);
    gl->f.GenTextures(1, &gl->depth_tex);
    gl->f.GenBuffers(1, &gl->scalars_buf);
    gl->f.GenTextures(1, &gl->scalars_tex);
    gl->f.GenBuffers(1, &gl->point_ids_buf);
    gl->f.GenTextures(1, &gl->point_ids_tex);
    gl->f.GenTextures(1, &gl->tf_tex);
    gl->f.GenTextures(1, &gl->psi_tex);
    gl->f.GenFramebuffers(1, &gl->fbo);
    gl->f.GenTextures(1, &gl->target);
    gl->f.GenQueries(2, gl->queries);
    gl->f.GenVertexArrays(1, &gl->composite_vao);
    gl->f.GenTextures(1, &gl->tau_tex);
    gl->f.GenTextures(1, &gl->sums_tex);
    gl->f.GenFramebuffers(1, &gl->depth_fbo);
    gl->f.GenRenderbuffers(1, &gl->depth_rb);
    gl->f.GenBuffers(3, gl->seg_buf);
    for (int k = 0; k < PHX_GL_RING; ++k) {
      gl->f.BindVertexArray(gl->vao[k]);
      gl->f.BindBuffer(GL_ARRAY_BUFFER, gl->vbo[k]);
      gl->f.EnableVertexAttribArray(0);
      gl->f.VertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(phx_gpu_vertex), (void *)0);
      gl->f.EnableVertexAttribArray(1);
      gl->f.VertexAttribIPointer(1, 1, GL_UNSIGNED_INT, sizeof(phx_gpu_vertex),
                                 (void *)offsetof(phx_gpu_vertex, cell));
      gl->f.EnableVertexAttribArray(2);
      gl->f.VertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(phx_gpu_vertex),
                                (void *)offsetof(phx_gpu_vertex, sfront));
    }
    gl->f.BindVertexArray(0);
    s = check(gl, err, errlen, "setup");
  }
  if (s == PHX_OK) {
    /* The partial pre-integration table: independent of the transfer function. */
    float *psi = (float *)malloc(PHX_GL_PSI_SIZE * PHX_GL_PSI_SIZE * sizeof *psi);
    if (!psi) {
      set_err(err, errlen, "phx_gl_create: out of memory");
      s = PHX_E_NOMEM;
    } else {
      phx_tf_psi_table(psi, PHX_GL_PSI_SIZE);
      gl->f.BindTexture(GL_TEXTURE_2D, gl->psi_tex);
      gl->f.TexImage2D(GL_TEXTURE_2D, 0, GL_R32F, PHX_GL_PSI_SIZE, PHX_GL_PSI_SIZE, 0, GL_RED,
                       GL_FLOAT, psi);
      gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
      gl->f.BindTexture(GL_TEXTURE_2D, 0);
      free(psi);
      s = check(gl, err, errlen, "uploading the pre-integration table");
    }
  }
  if (s != PHX_OK) {
    phx_gl_destroy(gl);
    return s;
  }
  *out = gl;
  return PHX_OK;
}

void phx_gl_forget(phx_gl *gl) {
  if (!gl) return;
  free(gl->rows);
  free(gl->kept.depth);
  free(gl);
}

void phx_gl_destroy(phx_gl *gl) {
  if (!gl) return;
  for (int k = 0; k < PHX_GL_VARIANTS; ++k) {
    if (gl->variants[k]) gl->f.DeleteProgram(gl->variants[k]);
    if (gl->record_variants[k]) gl->f.DeleteProgram(gl->record_variants[k]);
  }
  for (int c = 0; c < PHX_GL_DEPTH_CLASSES; ++c)
    for (int k = 0; k < 12; ++k)
      if (gl->resolve_variants[c][k]) gl->f.DeleteProgram(gl->resolve_variants[c][k]);
  if (gl->seg_buf[0]) gl->f.DeleteBuffers(3, gl->seg_buf);
  free(gl->kept.depth);
  if (gl->composite) gl->f.DeleteProgram(gl->composite);
  if (gl->composite_vao) gl->f.DeleteVertexArrays(1, &gl->composite_vao);
  if (gl->tau_tex) gl->f.DeleteTextures(1, &gl->tau_tex);
  if (gl->sums_tex) gl->f.DeleteTextures(1, &gl->sums_tex);
  if (gl->depth_fbo) gl->f.DeleteFramebuffers(1, &gl->depth_fbo);
  if (gl->depth_rb) gl->f.DeleteRenderbuffers(1, &gl->depth_rb);
  if (gl->vao[0]) gl->f.DeleteVertexArrays(PHX_GL_RING, gl->vao);
  if (gl->vbo[0]) gl->f.DeleteBuffers(PHX_GL_RING, gl->vbo);
  if (gl->cells_buf) gl->f.DeleteBuffers(1, &gl->cells_buf);
  if (gl->cells_tex) gl->f.DeleteTextures(1, &gl->cells_tex);
  if (gl->points_tex) gl->f.DeleteTextures(1, &gl->points_tex);
  if (gl->depth_tex) gl->f.DeleteTextures(1, &gl->depth_tex);
  if (gl->scalars_buf) gl->f.DeleteBuffers(1, &gl->scalars_buf);
  if (gl->scalars_tex) gl->f.DeleteTextures(1, &gl->scalars_tex);
  if (gl->point_ids_buf) gl->f.DeleteBuffers(1, &gl->point_ids_buf);
  if (gl->point_ids_tex) gl->f.DeleteTextures(1, &gl->point_ids_tex);
  if (gl->tf_tex) gl->f.DeleteTextures(1, &gl->tf_tex);
  if (gl->psi_tex) gl->f.DeleteTextures(1, &gl->psi_tex);
  free(gl->rows);
  if (gl->target) gl->f.DeleteTextures(1, &gl->target);
  if (gl->fbo) gl->f.DeleteFramebuffers(1, &gl->fbo);
  if (gl->queries[0]) gl->f.DeleteQueries(2, gl->queries);
  free(gl);
}

const char *phx_gl_renderer(const phx_gl *gl) { return gl ? gl->renderer : ""; }
const char *phx_gl_version(const phx_gl *gl) { return gl ? gl->version : ""; }

/* Uploads texels RGBA32F texels into a texture buffer. */
static int upload_tbo_as(phx_gl *gl, char *err, size_t errlen, GLuint buf, GLuint tex,
                         GLenum format, size_t texel_bytes, const void *data, size_t texels,
                         const char *what) {
  if (texels > (size_t)gl->max_tbo) {
    set_err(err, errlen, "%s: %zu texels exceed the texture-buffer limit of %s "
            "(GL_MAX_TEXTURE_BUFFER_SIZE %d)", what, texels, gl->renderer, gl->max_tbo);
    return PHX_E_GL;
  }
  gl->f.BindBuffer(GL_TEXTURE_BUFFER, buf);
  gl->f.BufferData(GL_TEXTURE_BUFFER, (GLsizeiptr)((texels ? texels : 1) * texel_bytes), data,
                   GL_STATIC_DRAW);
  gl->f.BindTexture(GL_TEXTURE_BUFFER, tex);
  gl->f.TexBuffer(GL_TEXTURE_BUFFER, format, buf);
  gl->f.BindBuffer(GL_TEXTURE_BUFFER, 0);
  const GLenum e = gl->f.GetError();
  if (e == GL_OUT_OF_MEMORY) {
    set_err(err, errlen, "out of GL memory for %s (%zu texels)", what, texels);
    return PHX_E_GL;
  }
  if (e != GL_NO_ERROR) {
    set_err(err, errlen, "GL error 0x%04x uploading %s", (unsigned)e, what);
    return PHX_E_GL;
  }
  return PHX_OK;
}

/* A texture buffer of RGBA32F texels. */
static int upload_tbo(phx_gl *gl, char *err, size_t errlen, GLuint buf, GLuint tex,
                      const float *data, size_t texels, const char *what) {
  return upload_tbo_as(gl, err, errlen, buf, tex, GL_RGBA32F, 4 * sizeof(float), data, texels,
                       what);
}

int phx_gl_set_point_ids(phx_gl *gl, char *err, size_t errlen, const uint32_t *ids, size_t n) {
  if (!gl || (!ids && n)) return PHX_E_INVALID;
  gl->npoint_ids = 0;
  gl->compact = 0;
  const int s = upload_tbo_as(gl, err, errlen, gl->point_ids_buf, gl->point_ids_tex, GL_R32UI,
                              sizeof(uint32_t), ids, n, "the compact points' cell ids");
  if (s == PHX_OK) {
    gl->npoint_ids = n;
    gl->compact = ids != NULL;
  }
  return s;
}

/* Whether the points hold every cell that a flagged triangle may name: all of them, or the
 * compact set of phx_gl_set_point_ids (whose ids the caller chose). */
static int points_ready(const phx_gl *gl) {
  return gl->compact ? gl->npoints_cells == gl->npoint_ids : gl->npoints_cells >= gl->ncells;
}

int phx_gl_alloc_cells(phx_gl *gl, char *err, size_t errlen, size_t ncells) {
  if (!gl) return PHX_E_INVALID;
  gl->ncells = gl->cells_alloc = 0;
  const int s = upload_tbo(gl, err, errlen, gl->cells_buf, gl->cells_tex, NULL, 2 * ncells,
                           "the cell data");
  if (s == PHX_OK) gl->cells_alloc = ncells;
  return s;
}

int phx_gl_put_cells(phx_gl *gl, char *err, size_t errlen, const float *data, size_t first,
                     size_t n) {
  if (!gl || (!data && n) || first != gl->ncells || n > gl->cells_alloc - first) {
    set_err(err, errlen, "phx_gl_put_cells: cells %zu .. %zu after %zu filled of %zu", first,
            first + n, gl ? gl->ncells : 0, gl ? gl->cells_alloc : 0);
    return PHX_E_INVALID;
  }
  gl->f.BindBuffer(GL_TEXTURE_BUFFER, gl->cells_buf);
  gl->f.BufferSubData(GL_TEXTURE_BUFFER, (GLintptr)(first * 8 * sizeof(float)),
                      (GLsizeiptr)(n * 8 * sizeof(float)), data);
  gl->f.BindBuffer(GL_TEXTURE_BUFFER, 0);
  const int s = check(gl, err, errlen, "uploading the cell data");
  if (s == PHX_OK) gl->ncells = first + n;
  return s;
}

int phx_gl_set_cells(phx_gl *gl, char *err, size_t errlen, const float *data, size_t ncells) {
  if (!gl || (!data && ncells)) return PHX_E_INVALID;
  const int s = phx_gl_alloc_cells(gl, err, errlen, ncells);
  return s == PHX_OK ? phx_gl_put_cells(gl, err, errlen, data, 0, ncells) : s;
}

/* The points texture: a 2D RGBA32F texture, 8 texels (one cell) after another along rows
 * of points_row cells, cell c at texel (8 (c % points_row) + v, c / points_row). A texture
 * buffer would be simpler, but GL_MAX_TEXTURE_BUFFER_SIZE is 2^27 texels on NVIDIA's
 * drivers and llvmpipe alike (16.7 M cells at 8 texels), while a 2D texture holds
 * GL_MAX_TEXTURE_SIZE^2 texels (16384^2 / 8 = 33.5 M cells at the common 16384, 134 M at
 * 32768), read with texelFetch as on every GL 3.3 context. Rows as wide as the context
 * allows (a multiple of 8 texels, so a cell never straddles two), no wider than the data. */
int phx_gl_alloc_points(phx_gl *gl, char *err, size_t errlen, size_t ncells) {
  if (!gl) return PHX_E_INVALID;
  gl->points_alloc = gl->npoints_cells = gl->npoint_ids = 0;
  gl->compact = 0;
  const size_t row_max = (size_t)(gl->max_tex > 0 ? gl->max_tex : 0) / 8;
  const size_t row = ncells < row_max ? ncells : row_max;
  const size_t rows = row ? (ncells + row - 1) / row : 0;
  if (ncells && (!row || rows > (size_t)gl->max_tex)) {
    set_err(err, errlen, "the cell points: %zu cells exceed the 2D texture limit of %s "
            "(GL_MAX_TEXTURE_SIZE %d: %zu cells at 8 texels each)", ncells, gl->renderer,
            gl->max_tex, row_max * (size_t)gl->max_tex);
    return PHX_E_GL;
  }
  gl->f.ActiveTexture(GL_TEXTURE1);
  gl->f.BindTexture(GL_TEXTURE_2D, gl->points_tex);
  /* 0 x 0 frees the storage of a previous grid's points (no points: nothing is kept). */
  gl->f.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, (GLsizei)(8 * row), (GLsizei)rows, 0, GL_RGBA,
                   GL_FLOAT, NULL);
  gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  gl->f.ActiveTexture(GL_TEXTURE0);
  const GLenum e = gl->f.GetError();
  if (e == GL_OUT_OF_MEMORY) {
    set_err(err, errlen,
            "out of GL memory for the cell points (%zu cells, one texture of %zu MB)", ncells,
            ncells * 128 >> 20);
    return PHX_E_GL;
  }
  if (e != GL_NO_ERROR) {
    set_err(err, errlen, "GL error 0x%04x allocating the cell points (%zu x %zu texels)",
            (unsigned)e, 8 * row, rows);
    return PHX_E_GL;
  }
  gl->points_alloc = ncells;
  gl->points_row = row;
  return PHX_OK;
}

int phx_gl_put_points(phx_gl *gl, char *err, size_t errlen, const float *points, size_t first,
                      size_t n) {
  if (!gl || (!points && n) || first != gl->npoints_cells || n > gl->points_alloc - first) {
    set_err(err, errlen, "phx_gl_put_points: cells %zu .. %zu after %zu filled of %zu", first,
            first + n, gl ? gl->npoints_cells : 0, gl ? gl->points_alloc : 0);
    return PHX_E_INVALID;
  }
  const size_t R = gl->points_row, end = first + n;
  gl->f.ActiveTexture(GL_TEXTURE1);
  gl->f.BindTexture(GL_TEXTURE_2D, gl->points_tex);
  gl->f.PixelStorei(GL_UNPACK_ALIGNMENT, 4);
  gl->f.PixelStorei(GL_UNPACK_ROW_LENGTH, 0); /* a host may have set it */
  gl->f.PixelStorei(GL_UNPACK_SKIP_ROWS, 0);
  gl->f.PixelStorei(GL_UNPACK_SKIP_PIXELS, 0);
  /* Whole rows in one call, partial ones at either end. */
  for (size_t c = first; c < end;) {
    const size_t x = c % R, y = c / R;
    size_t rows = 1, m = R - x < end - c ? R - x : end - c;
    if (x == 0 && end - c >= R) {
      rows = (end - c) / R;
      m = R;
    }
    gl->f.TexSubImage2D(GL_TEXTURE_2D, 0, (GLint)(8 * x), (GLint)y, (GLsizei)(8 * m),
                        (GLsizei)rows, GL_RGBA, GL_FLOAT, points + 32 * (c - first));
    c += m * rows;
  }
  gl->f.ActiveTexture(GL_TEXTURE0);
  const int s = check(gl, err, errlen, "uploading the cell points");
  if (s == PHX_OK) gl->npoints_cells = end;
  return s;
}

int phx_gl_set_points(phx_gl *gl, char *err, size_t errlen, const float *points, size_t ncells) {
  if (!gl || (!points && ncells)) return PHX_E_INVALID;
  const int s = phx_gl_alloc_points(gl, err, errlen, ncells);
  return s == PHX_OK ? phx_gl_put_points(gl, err, errlen, points, 0, ncells) : s;
}

size_t phx_gl_points_cells(const phx_gl *gl) { return gl ? gl->npoints_cells : 0; }

void phx_gl_set_texture_limit(phx_gl *gl, int size) {
  if (!gl) return;
  GLint max = 0;
  gl->f.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max);
  gl->max_tex = size >= 8 && size < max ? size : max;
}

int phx_gl_set_scalars(phx_gl *gl, char *err, size_t errlen, const float *scalars,
                       size_t ncells) {
  if (!gl || (!scalars && ncells)) return PHX_E_INVALID;
  const int s = upload_tbo(gl, err, errlen, gl->scalars_buf, gl->scalars_tex, scalars,
                           2 * ncells, "the point scalars");
  gl->nscalar_cells = s == PHX_OK ? ncells : 0;
  return s;
}

int phx_gl_set_tf(phx_gl *gl, char *err, size_t errlen, const float *table, int n, double lo,
                  double hi) {
  if (!gl || !table || n < 2 || !(hi > lo)) {
    set_err(err, errlen, "phx_gl_set_tf: needs 2 or more texels and lo < hi");
    return PHX_E_INVALID;
  }
  GLint max = 0;
  gl->f.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max);
  if (n > max) {
    set_err(err, errlen, "a transfer-function table of %d texels exceeds GL_MAX_TEXTURE_SIZE %d",
            n, max);
    return PHX_E_GL;
  }
  gl->f.ActiveTexture(GL_TEXTURE3);
  gl->f.BindTexture(GL_TEXTURE_1D, gl->tf_tex);
  gl->f.TexImage1D(GL_TEXTURE_1D, 0, GL_RGBA32F, n, 0, GL_RGBA, GL_FLOAT, table);
  gl->f.TexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  gl->f.TexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl->f.TexParameteri(GL_TEXTURE_1D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl->f.ActiveTexture(GL_TEXTURE0);
  gl->tf_n = n;
  gl->tf_lo = (float)lo;
  gl->tf_hi = (float)hi;
  return check(gl, err, errlen, "uploading the transfer function");
}

/* Keeps the rows scratch at least n floats. */
static int rows_reserve(phx_gl *gl, size_t n) {
  if (gl->rows_cap >= n) return PHX_OK;
  float *p = (float *)realloc(gl->rows, n * sizeof *p);
  if (!p) return PHX_E_NOMEM;
  gl->rows = p;
  gl->rows_cap = n;
  return PHX_OK;
}

/* Uploads an image of comps floats a pixel, row 0 at the top, into a nearest-filtered 2D
 * texture on the active unit (GL's row 0 is the bottom). */
static int upload_image(phx_gl *gl, char *err, size_t errlen, GLuint tex, GLint internal,
                        GLenum format, int comps, const float *img, int w, int h,
                        const char *what) {
  const size_t W = (size_t)w, H = (size_t)h, row = W * (size_t)comps;
  if (rows_reserve(gl, row * H) != PHX_OK) {
    set_err(err, errlen, "out of memory for %s", what);
    return PHX_E_NOMEM;
  }
  for (size_t j = 0; j < H; ++j)
    memcpy(gl->rows + (H - 1 - j) * row, img + j * row, row * sizeof(float));
  gl->f.BindTexture(GL_TEXTURE_2D, tex);
  gl->f.PixelStorei(GL_UNPACK_ALIGNMENT, 4);
  gl->f.TexImage2D(GL_TEXTURE_2D, 0, internal, w, h, 0, format, GL_FLOAT, gl->rows);
  gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  char pass[96];
  snprintf(pass, sizeof pass, "uploading %s", what);
  return check(gl, err, errlen, pass);
}

/* The host's framebuffer bindings, restored after a pass that binds the compositor's. */
typedef struct fb_bindings {
  GLint draw, read;
} fb_bindings;

static fb_bindings save_fbs(phx_gl *gl) {
  fb_bindings b = {0, 0};
  gl->f.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &b.draw);
  gl->f.GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &b.read);
  return b;
}

static void restore_fbs(phx_gl *gl, fb_bindings b) {
  gl->f.BindFramebuffer(GL_DRAW_FRAMEBUFFER, (GLuint)b.draw);
  gl->f.BindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)b.read);
}

/* The RGBA32F target of the frame's size, attached to the framebuffer. */
static int ensure_target(phx_gl *gl, char *err, size_t errlen, int w, int h) {
  gl->f.BindFramebuffer(GL_FRAMEBUFFER, gl->fbo);
  if (w == gl->width && h == gl->height) return PHX_OK;
  gl->f.BindTexture(GL_TEXTURE_2D, gl->target);
  gl->f.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, NULL);
  gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl->f.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl->target, 0);
  const GLenum st = gl->f.CheckFramebufferStatus(GL_FRAMEBUFFER);
  if (st != GL_FRAMEBUFFER_COMPLETE) {
    set_err(err, errlen, "%s cannot render to a %dx%d RGBA32F target (framebuffer status 0x%04x)",
            gl->renderer, w, h, (unsigned)st);
    gl->width = gl->height = 0;
    return PHX_E_GL;
  }
  const int s = check(gl, err, errlen, "allocating the float target");
  if (s != PHX_OK) return s;
  gl->width = w;
  gl->height = h;
  return PHX_OK;
}

/* The target of the frame's size (ensure_target), drawn over whole: its attachment the
 * draw buffer, the viewport its size, and no depth or cull test, scissor or colour mask of
 * the host's in the way (blending is the caller's). Set before any clear, so that a clear
 * covers the whole target whatever the host left enabled. */
static int bind_target(phx_gl *gl, char *err, size_t errlen, int w, int h) {
  const int s = ensure_target(gl, err, errlen, w, h);
  if (s != PHX_OK) return s;
  const GLenum draw = GL_COLOR_ATTACHMENT0;
  gl->f.DrawBuffers(1, &draw);
  gl->f.Viewport(0, 0, w, h);
  gl->f.Disable(GL_DEPTH_TEST);
  gl->f.Disable(GL_CULL_FACE);
  gl->f.Disable(GL_SCISSOR_TEST);
  gl->f.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  return PHX_OK;
}

/* Whether a transfer-function frame has what it reads (every cell's point scalars and a
 * table): PHX_OK, or PHX_E_INVALID with err set. */
static int tf_ready(phx_gl *gl, char *err, size_t errlen, const phx_gl_frame *frame) {
  if (frame->model == PHX_GL_TF && (gl->nscalar_cells < gl->ncells || gl->tf_n < 2)) {
    set_err(err, errlen, "the transfer-function model needs the point scalars of every cell "
            "and a table (phx_gl_set_scalars, phx_gl_set_tf)");
    return PHX_E_INVALID;
  }
  return PHX_OK;
}

/* Makes the frame's program variant (exact or fans thickness) current and sets its
 * uniforms; they stay with the program, so a frame can switch between two such programs
 * with UseProgram alone. */
static int set_program(phx_gl *gl, char *err, size_t errlen, const phx_gl_frame *frame,
                       int exact, int pass, int depth_class) {
  const phx_view *v = frame->view;
  const double aspect = (double)frame->width / frame->height;
  const double half = v->parallel ? v->parallel_scale : v->tan_half_angle;
  const int s = use_variant(gl, err, errlen,
                            variant_key((int)frame->model, exact, (int)frame->tf_integration,
                                        !v->parallel, frame->scene_depth != NULL),
                            pass, depth_class);
  if (s != PHX_OK) return s;
  gl->f.Uniform1i(gl->u_width, frame->width);
  gl->f.Uniform2f(gl->u_ndc, (float)(1.0 / (half * aspect)), (float)(1.0 / half));
  gl->f.Uniform1i(gl->u_scalars, 4);
  gl->f.Uniform1i(gl->u_tf, 3);
  gl->f.Uniform2f(gl->u_tf_range, gl->tf_lo, gl->tf_hi);
  /* Texel k's centre is at (k + 0.5) / n: map [lo, hi] onto the first and last centres. */
  gl->f.Uniform1f(gl->u_tf_scale, gl->tf_n > 1 ? (float)(gl->tf_n - 1) / (float)gl->tf_n : 1.0f);
  gl->f.Uniform1f(gl->u_tf_offset, gl->tf_n > 1 ? 0.5f / (float)gl->tf_n : 0.5f);
  gl->f.Uniform1i(gl->u_tf_samples, frame->tf_samples > 0 ? frame->tf_samples : 8);
  gl->f.Uniform1f(gl->u_tf_tolerance, (float)frame->tf_tolerance);
  gl->f.Uniform1i(gl->u_psi, 5);
  gl->f.Uniform1f(gl->u_psi_scale, (float)(PHX_GL_PSI_SIZE - 1) / PHX_GL_PSI_SIZE);
  gl->f.Uniform1f(gl->u_psi_offset, 0.5f / PHX_GL_PSI_SIZE);
  gl->f.ActiveTexture(GL_TEXTURE5);
  gl->f.BindTexture(GL_TEXTURE_2D, gl->psi_tex);
  gl->f.ActiveTexture(GL_TEXTURE4);
  gl->f.BindTexture(GL_TEXTURE_BUFFER, gl->scalars_tex);
  gl->f.ActiveTexture(GL_TEXTURE3);
  gl->f.BindTexture(GL_TEXTURE_1D, gl->tf_tex);
  gl->f.Uniform2f(gl->u_pixel, 2.0f / (float)frame->width, 2.0f / (float)frame->height);
  /* The eye as float pairs (hi, lo), like each cell's origin (phx_gl_cell_points): the
   * shader subtracts them pairwise, so the cell's position relative to the eye keeps
   * about 48 bits however far both are from the world's origin. */
  float eye_hi[3], eye_lo[3];
  for (int a = 0; a < 3; ++a) split_float(v->eye[a], &eye_hi[a], &eye_lo[a]);
  gl->f.Uniform3f(gl->u_eye, eye_hi[0], eye_hi[1], eye_hi[2]);
  gl->f.Uniform3f(gl->u_eye_lo, eye_lo[0], eye_lo[1], eye_lo[2]);
  gl->f.Uniform3f(gl->u_right, (float)v->right[0], (float)v->right[1], (float)v->right[2]);
  gl->f.Uniform3f(gl->u_up, (float)v->up[0], (float)v->up[1], (float)v->up[2]);
  gl->f.Uniform3f(gl->u_forward, (float)v->forward[0], (float)v->forward[1],
                  (float)v->forward[2]);
  /* The region's corners less the eye, formed in double: every box sharing a face with
   * it gets the same float for that face (fan.frag.glsl, plane_depth). */
  gl->f.Uniform1i(gl->u_region, frame->region != NULL);
  if (frame->region) {
    float lo[3], hi[3], open_lo[3], open_hi[3];
    for (int a = 0; a < 3; ++a) {
      const double l = frame->region[2 * a], h = frame->region[2 * a + 1];
      open_lo[a] = isinf(l) ? 1.0f : 0.0f;
      open_hi[a] = isinf(h) ? 1.0f : 0.0f;
      lo[a] = isinf(l) ? 0.0f : (float)(l - v->eye[a]);
      hi[a] = isinf(h) ? 0.0f : (float)(h - v->eye[a]);
    }
    gl->f.Uniform3f(gl->u_region_lo, lo[0], lo[1], lo[2]);
    gl->f.Uniform3f(gl->u_region_hi, hi[0], hi[1], hi[2]);
    gl->f.Uniform3f(gl->u_region_open_lo, open_lo[0], open_lo[1], open_lo[2]);
    gl->f.Uniform3f(gl->u_region_open_hi, open_hi[0], open_hi[1], open_hi[2]);
  }
  gl->f.Uniform1i(gl->u_scene_depth, 2);
  gl->f.Uniform1i(gl->u_cells, 0);
  gl->f.Uniform1i(gl->u_points, 1);
  gl->f.Uniform1i(gl->u_points_row, (GLint)(gl->points_row ? gl->points_row : 1));
  gl->f.Uniform1i(gl->u_point_ids, 6);
  gl->f.Uniform1i(gl->u_point_ids_count, gl->compact ? (GLint)gl->npoint_ids : -1);
  gl->f.ActiveTexture(GL_TEXTURE6);
  gl->f.BindTexture(GL_TEXTURE_BUFFER, gl->point_ids_tex);
  gl->f.ActiveTexture(GL_TEXTURE0);
  return PHX_OK;
}

/* ------------------------------------------------------------ kept segments */

/*
 * Kept segments. A frame drawn with phx_gl_frame.keep set records every fragment's
 * segment as it composites it: its cell, the scalars at its ends, its length (what the
 * fan shader computed from the fans or the exact intersection, clipped to the opaque
 * geometry and the region) and its rank in the drawing order, as a node of a per-pixel
 * list (fan.frag.glsl, PHX_RECORD; a GL 4.3 atomic counter hands out the nodes).
 * phx_gl_resolve then draws a frame of the same camera and geometry without its
 * triangles: one full-screen pass sorts each pixel's list by rank and composites it
 * through the same shade() as the draw, with the transfer function, cell data and
 * background of its own frame. What a draw costs per triangle (vertices, set-up,
 * rasterisation) is not paid again, nor what the fans cost per fragment.
 */

/* The value the target is cleared to: the radiance behind the volume and, for transfer
 * functions, the transmittance 1 in A. */
static void clear_value(const phx_gl_frame *frame, float c[4]) {
  const float *bg = frame->background;
  if (frame->model == PHX_GL_TF) {
    c[0] = bg[0], c[1] = bg[1], c[2] = bg[2], c[3] = 1.0f;
  } else if (frame->model != PHX_GL_ABSORPTION) {
    c[0] = bg[0], c[1] = bg[1], c[2] = bg[2], c[3] = bg[3];
  } else {
    c[0] = c[1] = c[2] = c[3] = 0.0f;
  }
}

/* Grows buffer k of the segments to at least bytes (contents undefined). */
static int segments_reserve(phx_gl *gl, int k, size_t bytes, size_t *have) {
  gl->f.BindBuffer(GL_SHADER_STORAGE_BUFFER, gl->seg_buf[k]);
  if (*have < bytes) {
    gl->f.BufferData(GL_SHADER_STORAGE_BUFFER, (GLsizeiptr)bytes, NULL, GL_DYNAMIC_COPY);
    if (gl->f.GetError() == GL_OUT_OF_MEMORY) {
      *have = 0;
      return 0;
    }
    *have = bytes;
  }
  return 1;
}

/* Makes room for a record of the frame: the nodes for its fragments (the last frame's
 * count, a sixteenth more), within the budget; clears the heads and counters and binds
 * the buffers. Returns the node capacity, or 0 with st->keep set to why not. */
static size_t segments_begin(phx_gl *gl, const phx_gl_frame *frame, phx_gl_stats *st) {
  const size_t pixels = (size_t)frame->width * (size_t)frame->height;
  const size_t budget = frame->keep_max_bytes ? frame->keep_max_bytes : PHX_GL_KEEP_MAX_BYTES;
  size_t want = (size_t)gl->last_fragments + (size_t)(gl->last_fragments / 16) + 1024;
  const size_t fixed = pixels * 2 * sizeof(GLuint) + 2 * sizeof(GLuint);
  if (budget <= fixed || want > (budget - fixed) / PHX_GL_NODE_BYTES) {
    st->keep = PHX_GL_KEEP_TOO_LARGE;
    return 0;
  }
  size_t have_heads = gl->seg_pixels * sizeof(GLuint), have_counts = gl->seg_pixels ? have_heads + 8 : 0;
  size_t have_nodes = gl->seg_nodes * PHX_GL_NODE_BYTES;
  if (have_nodes / PHX_GL_NODE_BYTES > want && have_nodes <= budget - fixed)
    want = have_nodes / PHX_GL_NODE_BYTES; /* keep a larger allocation */
  if (!segments_reserve(gl, 0, pixels * sizeof(GLuint), &have_heads) ||
      !segments_reserve(gl, 2, pixels * sizeof(GLuint) + 8, &have_counts) ||
      !segments_reserve(gl, 1, want * PHX_GL_NODE_BYTES, &have_nodes)) {
    gl->seg_pixels = gl->seg_nodes = 0;
    st->keep = PHX_GL_KEEP_TOO_LARGE;
    return 0;
  }
  gl->seg_pixels = have_heads / sizeof(GLuint);
  gl->seg_nodes = have_nodes / PHX_GL_NODE_BYTES;
  const GLuint none = 0xffffffffu, zero = 0;
  gl->f.BindBuffer(GL_SHADER_STORAGE_BUFFER, gl->seg_buf[0]);
  gl->f.ClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &none);
  gl->f.BindBuffer(GL_SHADER_STORAGE_BUFFER, gl->seg_buf[2]);
  gl->f.ClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  gl->f.BindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  for (int k = 0; k < 3; ++k) gl->f.BindBufferBase(GL_SHADER_STORAGE_BUFFER, (GLuint)k, gl->seg_buf[k]);
  return gl->seg_nodes;
}

/* Leaves the host no buffers of ours at the storage bindings (VTK's state tracking does
 * not cover them). */
static void segments_unbind(phx_gl *gl) {
  for (int k = 0; k < 3; ++k) gl->f.BindBufferBase(GL_SHADER_STORAGE_BUFFER, (GLuint)k, 0);
}

/* After a recording frame's draws: whether its record holds (every fragment got a node,
 * no list longer than the last resolve class), kept in gl->kept under the frame's tag. */
static void segments_end(phx_gl *gl, const phx_gl_frame *frame, phx_gl_stats *st, size_t cap) {
  GLuint counts[2] = {0, 0};
  gl->f.MemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
  gl->f.BindBuffer(GL_SHADER_STORAGE_BUFFER, gl->seg_buf[2]);
  gl->f.GetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, sizeof counts, counts);
  gl->f.BindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  if (counts[0] > cap) {
    st->keep = PHX_GL_KEEP_GREW;
    return;
  }
  int depth_class = 0;
  while (depth_class < PHX_GL_DEPTH_CLASSES && (GLuint)(16 << (2 * depth_class)) < counts[1])
    ++depth_class;
  if (depth_class == PHX_GL_DEPTH_CLASSES) {
    st->keep = PHX_GL_KEEP_TOO_DEEP;
    return;
  }
  const size_t pixels = (size_t)frame->width * (size_t)frame->height;
  if (frame->scene_depth) {
    if (gl->kept.depth_cap < pixels) {
      float *d = (float *)realloc(gl->kept.depth, pixels * sizeof *d);
      if (!d) {
        st->keep = PHX_GL_KEEP_TOO_LARGE;
        return;
      }
      gl->kept.depth = d;
      gl->kept.depth_cap = pixels;
    }
    memcpy(gl->kept.depth, frame->scene_depth, pixels * sizeof(float));
  }
  gl->kept.tag = frame->keep;
  gl->kept.width = frame->width;
  gl->kept.height = frame->height;
  gl->kept.model = (int)frame->model;
  gl->kept.depth_class = depth_class;
  gl->kept.nodes = counts[0];
  gl->kept.clipped = frame->scene_depth != NULL;
  gl->kept.region = frame->region != NULL;
  if (frame->region) memcpy(gl->kept.region_box, frame->region, sizeof gl->kept.region_box);
  st->keep = PHX_GL_KEEP_KEPT;
  st->kept_segments = counts[0];
  st->longest_list = counts[1];
}

static int render_frame(phx_gl *gl, phx_gl_stats *stats, char *err, size_t errlen,
                        const phx_gl_frame *frame, phx_gl_vertex_source next, void *user,
                        size_t nverts) {
  phx_gl_stats st;
  memset(&st, 0, sizeof st);
  if (err && errlen) err[0] = '\0';
  if (!gl || !frame || !frame->view || (!next && nverts) || nverts % 3 ||
      frame->chunk_vertices % 3 ||
      (frame->model != PHX_GL_ABSORPTION && frame->model != PHX_GL_EMISSION &&
       frame->model != PHX_GL_TF) ||
      frame->tf_samples < 0 || frame->tf_samples > 64 ||
      (unsigned)frame->tf_integration > PHX_GL_TF_AUTO ||
      (frame->tf_integration == PHX_GL_TF_AUTO && !(frame->tf_tolerance > 0)) ||
      (frame->thickness != PHX_GL_FANS && frame->thickness != PHX_GL_EXACT)) {
    set_err(err, errlen, "phx_gl_render: bad arguments");
    return PHX_E_INVALID;
  }
  if (frame->region) {
    for (int a = 0; a < 3; ++a)
      if (!(frame->region[2 * a] < frame->region[2 * a + 1]) ||
          frame->region[2 * a] == HUGE_VAL || frame->region[2 * a + 1] == -HUGE_VAL) {
        set_err(err, errlen, "region: axis %d is [%g, %g]; each axis needs min < max", a,
                frame->region[2 * a], frame->region[2 * a + 1]);
        return PHX_E_INVALID;
      }
  }
  if (frame->width < 1 || frame->height < 1 || frame->width > gl->max_size ||
      frame->height > gl->max_size) {
    set_err(err, errlen, "image %dx%d: the context allows 1 to %d pixels a side", frame->width,
            frame->height, gl->max_size);
    return PHX_E_INVALID;
  }
  if (frame->accumulate && (!gl->have_frame || gl->width != frame->width ||
                            gl->height != frame->height || gl->last_model != frame->model)) {
    set_err(err, errlen, "phx_gl_render: accumulating needs a last frame of the same size and "
            "model");
    return PHX_E_INVALID;
  }
  int s = bind_target(gl, err, errlen, frame->width, frame->height);
  if (s != PHX_OK) return s;
  float clear[4];
  clear_value(frame, clear);
  gl->f.ClearColor(clear[0], clear[1], clear[2], clear[3]);
  if (!frame->accumulate) gl->f.Clear(GL_COLOR_BUFFER_BIT);
  gl->kept.tag = 0; /* the target is drawn again: any record is void */
  gl->f.Enable(GL_BLEND);
  gl->f.BlendEquation(GL_FUNC_ADD);
  if (frame->model != PHX_GL_ABSORPTION)
    gl->f.BlendFunc(GL_ONE, GL_SRC1_COLOR);
  else
    gl->f.BlendFunc(GL_ONE, GL_ONE);
  if ((s = check(gl, err, errlen, "clear")) != PHX_OK) return s;
  const int exact = frame->thickness == PHX_GL_EXACT;
  /* The points are read only by the exact variant (exact thickness, flagged triangles),
   * checked where it is first made current; fans with a transfer function take their
   * scalars from the vertices. */
  if ((s = tf_ready(gl, err, errlen, frame)) != PHX_OK) return s;
  if (exact && !points_ready(gl)) {
    set_err(err, errlen, "exact thickness needs the cell points (phx_gl_set_points) of all "
            "%zu cells or of the compact set's %zu, has %zu", gl->ncells, gl->npoint_ids,
            gl->npoints_cells);
    return PHX_E_INVALID;
  }

  if (frame->scene_depth && !frame->accumulate) {
    gl->f.ActiveTexture(GL_TEXTURE2);
    if ((s = upload_image(gl, err, errlen, gl->depth_tex, GL_R32F, GL_RED, 1, frame->scene_depth,
                          frame->width, frame->height, "the scene depth")) != PHX_OK)
      return s;
  }
  /* Triangles flagged PHX_GPU_EXACT_BIT (window covers, fans with unreliable depths) are
   * drawn with the exact variant in every mode, in runs between the others, so that the
   * fans variant has no branch to the exact segment (llvmpipe runs a branch's body for
   * every fragment: 5x the draw on the combustor). That variant is made current when the
   * first flagged triangle comes: the frame is streamed, not scanned first. */
  GLuint programs[2] = {0, 0}; /* [0] the mode's, [1] for flagged triangles */
  /* Kept segments: recorded by the recording variants, each draw call told its first
   * triangle's rank (u_rank_base, per program). */
  size_t cap = 0;
  if (frame->keep && !frame->accumulate) {
    if (!gl->segments_ok) st.keep = PHX_GL_KEEP_UNSUPPORTED;
    else cap = segments_begin(gl, frame, &st);
  }
  int pass = cap ? PASS_RECORD : PASS_DRAW;
  GLint rank_loc[2] = {-1, -1};
  s = set_program(gl, err, errlen, frame, exact, pass, 0);
  if (s == PHX_E_GL && pass == PASS_RECORD) {
    /* A driver that cannot build the recording variant draws as before, without
     * keeping, from now on. */
    gl->segments_ok = 0;
    st.keep = PHX_GL_KEEP_UNSUPPORTED;
    segments_unbind(gl);
    cap = 0;
    pass = PASS_DRAW;
    s = set_program(gl, err, errlen, frame, exact, pass, 0);
    if (s == PHX_OK && err && errlen) err[0] = '\0';
  }
  if (s != PHX_OK) return s;
  programs[0] = gl->program;
  rank_loc[0] = rank_loc[1] = gl->u_rank_base;
  if (cap) gl->f.Uniform1ui(gl->u_nodes_cap, (GLuint)cap);
  if (exact) programs[1] = programs[0];
  gl->f.ActiveTexture(GL_TEXTURE1);
  gl->f.BindTexture(GL_TEXTURE_2D, gl->points_tex);
  gl->f.ActiveTexture(GL_TEXTURE0);
  gl->f.BindTexture(GL_TEXTURE_BUFFER, gl->cells_tex);
  gl->f.Finish(); /* the clear and state changes are not the draw's time */
  const double t_draw = phx_seconds();
  gl->f.BeginQuery(GL_SAMPLES_PASSED, gl->queries[0]);
  gl->f.BeginQuery(GL_TIME_ELAPSED, gl->queries[1]);
  const size_t chunk = frame->chunk_vertices ? frame->chunk_vertices : PHX_GL_CHUNK_VERTICES;
  /* Streamed in chunks of a fixed size through a ring of PHX_GL_RING buffers, allocated
   * once and refilled with BufferSubData when their turn comes: a copy waits at most for
   * the draw of the chunks PHX_GL_RING - 1 before (long done on a GPU), and GL holds the
   * ring, not the frame. Orphaning a buffer for every chunk (BufferData NULL) instead made
   * the driver allocate fresh storage each time: on llvmpipe that storage comes from the
   * C library's allocator, whose page faults made the upload of a many-chunk frame 2 to 5
   * times slower. Chunks are drawn in the order they come, the compositing order. */
  const size_t chunk_bytes = chunk * sizeof(phx_gpu_vertex);
  if (gl->ring_bytes != chunk_bytes) {
    for (int k = 0; k < PHX_GL_RING; ++k) {
      gl->f.BindBuffer(GL_ARRAY_BUFFER, gl->vbo[k]);
      gl->f.BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)chunk_bytes, NULL, GL_STREAM_DRAW);
    }
    gl->ring_bytes = chunk_bytes;
  }
  size_t drawn = 0, turn = 0;
  s = PHX_OK;
  while (drawn < nverts) {
    size_t n = 0;
    const double t0 = phx_seconds();
    const phx_gpu_vertex *verts = next(user, chunk < nverts - drawn ? chunk : nverts - drawn, &n);
    if (!verts || !n || n % 3 || n > nverts - drawn) {
      set_err(err, errlen, "the frame's vertices ended after %zu of %zu (out of memory?)", drawn,
              nverts);
      s = PHX_E_NOMEM;
      break;
    }
    /* A frame's first chunk orphans buffer 0 (fresh storage: it never waits on the last
     * frame's draw, and a frame of one chunk, the common small one, costs no more than
     * orphaning did: on llvmpipe refilling it measured 40% slower draws); the others
     * cycle through buffers 1 .. PHX_GL_RING - 1 without orphaning. */
    const size_t k = turn == 0 ? 0 : 1 + (turn - 1) % (PHX_GL_RING - 1);
    ++turn;
    gl->f.BindVertexArray(gl->vao[k]);
    gl->f.BindBuffer(GL_ARRAY_BUFFER, gl->vbo[k]);
    if (k == 0) gl->f.BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)chunk_bytes, NULL, GL_STREAM_DRAW);
    gl->f.BufferSubData(GL_ARRAY_BUFFER, 0, (GLsizeiptr)(n * sizeof *verts), verts);
    st.upload_seconds += phx_seconds() - t0;
    if (gl->f.GetError() == GL_OUT_OF_MEMORY) {
      set_err(err, errlen, "out of GL memory for a chunk of %zu vertices", n);
      s = PHX_E_GL;
      break;
    }
    /* Runs of triangles of one kind, each with its program. */
    for (size_t r = 0; r < n && s == PHX_OK;) {
      const int kind = (verts[r].cell & PHX_GPU_EXACT_BIT) != 0;
      size_t e = programs[0] == programs[1] ? n : r + 3;
      while (e < n && ((verts[e].cell & PHX_GPU_EXACT_BIT) != 0) == kind) e += 3;
      if (kind && !programs[1]) {
        if (!points_ready(gl)) {
          set_err(err, errlen, "cells measured per fragment need the cell points "
                  "(phx_gl_set_points) of all %zu cells or of the compact set's %zu, has %zu",
                  gl->ncells, gl->npoint_ids, gl->npoints_cells);
          s = PHX_E_INVALID;
          break;
        }
        if ((s = set_program(gl, err, errlen, frame, 1, pass, 0)) != PHX_OK) break;
        programs[1] = gl->program;
        rank_loc[1] = gl->u_rank_base;
        if (cap) gl->f.Uniform1ui(gl->u_nodes_cap, (GLuint)cap);
        e = r + 3; /* the run's end, now that the two programs differ */
        while (e < n && ((verts[e].cell & PHX_GPU_EXACT_BIT) != 0) == kind) e += 3;
      }
      if (programs[0] != programs[1]) gl->f.UseProgram(programs[kind]);
      if (cap) gl->f.Uniform1ui(rank_loc[kind], (GLuint)((drawn + r) / 3));
      gl->f.DrawArrays(GL_TRIANGLES, (GLint)r, (GLsizei)(e - r));
      ++st.draws;
      r = e;
    }
    if (s != PHX_OK) break;
    drawn += n;
  }
  if (s != PHX_OK) {
    gl->f.EndQuery(GL_TIME_ELAPSED);
    gl->f.EndQuery(GL_SAMPLES_PASSED);
    gl->f.BindVertexArray(0);
    gl->f.Disable(GL_BLEND);
    gl->f.UseProgram(0);
    if (cap) segments_unbind(gl);
    return s;
  }
  gl->f.EndQuery(GL_TIME_ELAPSED);
  gl->f.EndQuery(GL_SAMPLES_PASSED);
  if (cap) {
    segments_end(gl, frame, &st, cap);
    segments_unbind(gl);
  }
  gl->f.Finish();
  st.draw_seconds = phx_seconds() - t_draw - st.upload_seconds;
  gl->f.BindVertexArray(0);
  gl->f.Disable(GL_BLEND);
  gl->f.UseProgram(0);
  if ((s = check(gl, err, errlen, "draw")) != PHX_OK) return s;
  GLuint64 samples = 0, ns = 0;
  gl->f.GetQueryObjectui64v(gl->queries[0], GL_QUERY_RESULT, &samples);
  gl->f.GetQueryObjectui64v(gl->queries[1], GL_QUERY_RESULT, &ns);
  st.vertices = nverts;
  st.triangles = nverts / 3;
  st.fragments = samples;
  st.gpu_seconds = 1e-9 * (double)ns;
  /* A record's size next time: the frame's fragments, over its accumulated parts. */
  gl->last_fragments = (frame->accumulate ? gl->last_fragments : 0) + samples;
  if (stats) *stats = st;
  return check(gl, err, errlen, "queries");
}

/* An array as a vertex source: windows of it in turn. */
typedef struct array_source {
  const phx_gpu_vertex *v;
  size_t at;
} array_source;

static const phx_gpu_vertex *array_next(void *user, size_t max, size_t *n) {
  array_source *a = (array_source *)user;
  const phx_gpu_vertex *p = a->v + a->at;
  a->at += max;
  *n = max;
  return p;
}

int phx_gl_render(phx_gl *gl, phx_gl_stats *stats, char *err, size_t errlen,
                  const phx_gl_frame *frame, const phx_gpu_vertex *verts, size_t nverts) {
  array_source a = {verts, 0};
  return phx_gl_render_stream(gl, stats, err, errlen, frame, verts ? array_next : NULL, &a,
                              nverts);
}

int phx_gl_render_stream(phx_gl *gl, phx_gl_stats *stats, char *err, size_t errlen,
                         const phx_gl_frame *frame, phx_gl_vertex_source next, void *user,
                         size_t nverts) {
  if (!gl) {
    set_err(err, errlen, "phx_gl_render: no compositor");
    return PHX_E_INVALID;
  }
  const fb_bindings b = save_fbs(gl);
  const int s = render_frame(gl, stats, err, errlen, frame, next, user, nverts);
  restore_fbs(gl, b);
  gl->last_model = s == PHX_OK ? frame->model : gl->last_model;
  gl->have_frame = s == PHX_OK;
  return s;
}

/* Whether the record holds the segments of frame: its tag, size and model, and the same
 * opaque depths and region it was clipped to. */
static int kept_matches(const phx_gl *gl, const phx_gl_frame *frame) {
  const size_t pixels = (size_t)frame->width * (size_t)frame->height;
  if (!frame->keep || gl->kept.tag != frame->keep || gl->kept.width != frame->width ||
      gl->kept.height != frame->height || gl->kept.model != (int)frame->model ||
      gl->width != frame->width || gl->height != frame->height ||
      gl->kept.clipped != (frame->scene_depth != NULL) || gl->kept.region != (frame->region != NULL))
    return 0;
  if (frame->scene_depth && memcmp(gl->kept.depth, frame->scene_depth, pixels * sizeof(float)))
    return 0;
  return !frame->region ||
         !memcmp(gl->kept.region_box, frame->region, sizeof gl->kept.region_box);
}

int phx_gl_resolve(phx_gl *gl, phx_gl_stats *stats, char *err, size_t errlen,
                   const phx_gl_frame *frame) {
  if (err && errlen) err[0] = '\0';
  if (!gl || !frame || !frame->view || frame->width < 1 || frame->height < 1 ||
      (unsigned)frame->model > PHX_GL_TF || (unsigned)frame->tf_integration > PHX_GL_TF_AUTO) {
    set_err(err, errlen, "phx_gl_resolve: bad arguments");
    return PHX_E_INVALID;
  }
  if (!gl->segments_ok || !kept_matches(gl, frame)) return 0;
  const int ready = tf_ready(gl, err, errlen, frame);
  if (ready != PHX_OK) return ready;
  phx_gl_stats st;
  memset(&st, 0, sizeof st);
  const fb_bindings b = save_fbs(gl);
  int s = bind_target(gl, err, errlen, frame->width, frame->height);
  if (s == PHX_OK) {
    gl->f.Disable(GL_BLEND);
    s = set_program(gl, err, errlen, frame, 0, PASS_RESOLVE, gl->kept.depth_class);
    if (s == PHX_E_GL) {
      /* A driver that cannot build the resolve (its local arrays, say): the caller draws,
       * and nothing is kept from now on. */
      gl->segments_ok = 0;
      gl->kept.tag = 0;
      restore_fbs(gl, b);
      if (err && errlen) err[0] = '\0';
      return 0;
    }
  }
  if (s == PHX_OK) {
    float clear[4];
    clear_value(frame, clear);
    gl->f.Uniform4f(gl->u_clear, clear[0], clear[1], clear[2], clear[3]);
    gl->f.ActiveTexture(GL_TEXTURE0);
    gl->f.BindTexture(GL_TEXTURE_BUFFER, gl->cells_tex);
    for (int k = 0; k < 2; ++k)
      gl->f.BindBufferBase(GL_SHADER_STORAGE_BUFFER, (GLuint)k, gl->seg_buf[k]);
    gl->f.Finish();
    const double t0 = phx_seconds();
    gl->f.BindVertexArray(gl->composite_vao);
    gl->f.DrawArrays(GL_TRIANGLES, 0, 3);
    gl->f.BindVertexArray(0);
    segments_unbind(gl);
    gl->f.Finish();
    st.draw_seconds = phx_seconds() - t0;
    gl->f.UseProgram(0);
    st.draws = 1;
    st.keep = PHX_GL_KEEP_RESOLVED;
    st.kept_segments = gl->kept.nodes;
    st.fragments = gl->kept.nodes;
    s = check(gl, err, errlen, "resolving the kept segments");
  }
  restore_fbs(gl, b);
  if (s != PHX_OK) {
    gl->kept.tag = 0;
    gl->have_frame = 0;
    return s;
  }
  gl->last_model = frame->model;
  gl->have_frame = 1;
  if (stats) *stats = st;
  return 1;
}

int phx_gl_read(phx_gl *gl, float *image, size_t count, phx_gl_stats *stats) {
  if (!gl || !image || gl->width < 1) return PHX_E_INVALID;
  const size_t W = (size_t)gl->width, H = (size_t)gl->height, row = W * 4;
  if (count < W * H * 4) return PHX_E_RANGE;
  const double t0 = phx_seconds();
  const fb_bindings b = save_fbs(gl);
  gl->f.BindFramebuffer(GL_READ_FRAMEBUFFER, gl->fbo);
  gl->f.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl->f.PixelStorei(GL_PACK_ALIGNMENT, 4);
  gl->f.ReadPixels(0, 0, gl->width, gl->height, GL_RGBA, GL_FLOAT, image);
  restore_fbs(gl, b);
  if (gl->f.GetError() != GL_NO_ERROR) return PHX_E_GL;
  /* GL's row 0 is the bottom: flip to row 0 at the top. */
  for (size_t j = 0; j < H / 2; ++j) {
    float *a = image + j * row, *b = image + (H - 1 - j) * row;
    for (size_t k = 0; k < row; ++k) {
      const float t = a[k];
      a[k] = b[k];
      b[k] = t;
    }
  }
  if (stats) stats->read_seconds = phx_seconds() - t0;
  return PHX_OK;
}

int phx_gl_add_image(phx_gl *gl, phx_gl_stats *stats, char *err, size_t errlen,
                     const float *image, int bands) {
  if (!gl || !gl->have_frame || gl->last_model != PHX_GL_ABSORPTION || !image || bands < 1 ||
      bands > 4) {
    set_err(err, errlen, "phx_gl_add_image: no absorption frame, or bands %d (1 to 4)", bands);
    return PHX_E_INVALID;
  }
  static const GLenum format[4] = {GL_RED, GL_RG, GL_RGB, GL_RGBA};
  const double t0 = phx_seconds();
  gl->f.ActiveTexture(GL_TEXTURE0);
  int s = upload_image(gl, err, errlen, gl->sums_tex, GL_RGBA32F, format[bands - 1], bands,
                       image, gl->width, gl->height, "the image to add");
  if (s != PHX_OK) return s;
  const double t1 = phx_seconds();
  const fb_bindings b = save_fbs(gl);
  s = bind_target(gl, err, errlen, gl->width, gl->height);
  if (s == PHX_OK) {
    /* The bands in r, g, b, a: GL reads a missing alpha as 1, which must not be added. */
    gl->f.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, bands == 4 ? GL_TRUE : GL_FALSE);
    gl->f.Enable(GL_BLEND);
    gl->f.BlendEquation(GL_FUNC_ADD);
    gl->f.BlendFunc(GL_ONE, GL_ONE);
    gl->f.UseProgram(gl->composite);
    gl->f.Uniform1i(gl->uc_image, 0);
    gl->f.Uniform2i(gl->uc_origin, 0, 0);
    gl->f.Uniform1i(gl->uc_gray, 0);
    gl->f.Uniform1i(gl->uc_source, 3);
    gl->f.Uniform1i(gl->uc_pass, 1);
    gl->f.BindVertexArray(gl->composite_vao);
    gl->f.DrawArrays(GL_TRIANGLES, 0, 3);
    gl->f.BindVertexArray(0);
    gl->f.UseProgram(0);
    gl->f.Disable(GL_BLEND);
    gl->f.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    s = check(gl, err, errlen, "adding an image to the frame");
  }
  restore_fbs(gl, b);
  if (stats) {
    stats->upload_seconds += t1 - t0;
    stats->draw_seconds += phx_seconds() - t1;
    stats->draws += 1;
  }
  return s;
}

int phx_gl_subpixel_bits(const phx_gl *gl) { return gl ? gl->subpixel_bits : 0; }

/* The rotation (a unit quaternion x, y, z, w) as the matrix whose columns are the rotated
 * axes: the shader's cell_frame builds the same one from the stored floats. */
static void quat_matrix(double m[3][3], const double q[4]) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  m[0][0] = 1 - 2 * (y * y + z * z), m[0][1] = 2 * (x * y - z * w), m[0][2] = 2 * (x * z + y * w);
  m[1][0] = 2 * (x * y + z * w), m[1][1] = 1 - 2 * (x * x + z * z), m[1][2] = 2 * (y * z - x * w);
  m[2][0] = 2 * (x * z - y * w), m[2][1] = 2 * (y * z + x * w), m[2][2] = 1 - 2 * (x * x + y * y);
}

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/*
 * A cell's own axes (phx_gl_cell_points), as a unit quaternion q: the third axis normal to
 * the cell's two longest mean edges, the first along the longest, so that a thin cell's
 * thin coordinate is one coordinate of the frame. Of the 24 frames those axes give up to
 * signs and order, the one nearest the world's (the largest trace), so that a cell whose
 * axes are the world's gets the identity, exactly. Returns 0 (q the identity) when the
 * cell has no two independent edges.
 */
static int cell_rotation(double q[4], const double xyz[8][3]) {
  /* The mean edge along i, j and k (VTK_HEXAHEDRON order). */
  static const int pairs[3][4][2] = {{{0, 1}, {3, 2}, {4, 5}, {7, 6}},
                                     {{0, 3}, {1, 2}, {4, 7}, {5, 6}},
                                     {{0, 4}, {1, 5}, {2, 6}, {3, 7}}};
  double e[3][3] = {{0}}, len[3];
  for (int d = 0; d < 3; ++d) {
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) e[d][a] += xyz[pairs[d][k][1]][a] - xyz[pairs[d][k][0]][a];
    len[d] = norm3(e[d]);
  }
  q[0] = q[1] = q[2] = 0, q[3] = 1;
  /* a and b: the longest and second longest mean edges (the shortest left out). */
  int shortest = 0;
  for (int d = 1; d < 3; ++d) shortest = len[d] < len[shortest] ? d : shortest;
  int l0 = shortest == 0 ? 1 : 0, l1 = shortest == 2 ? 1 : 2;
  if (len[l1] > len[l0]) {
    const int t = l0;
    l0 = l1;
    l1 = t;
  }
  double f[3][3]; /* the frame's axes, as rows */
  const double *a = e[l0], *b = e[l1];
  double n[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  const double nn = norm3(n), la = len[l0];
  if (!(nn > 0) || !(la > 0) || !isfinite(nn) || !isfinite(la)) return 0;
  for (int c = 0; c < 3; ++c) f[2][c] = n[c] / nn, f[0][c] = a[c] / la;
  /* a is normal to n already (n = a x b); f[1] = f[2] x f[0]. */
  f[1][0] = f[2][1] * f[0][2] - f[2][2] * f[0][1];
  f[1][1] = f[2][2] * f[0][0] - f[2][0] * f[0][2];
  f[1][2] = f[2][0] * f[0][1] - f[2][1] * f[0][0];
  /* The proper signed permutation of the rows whose matrix G (columns: local axes in world
   * coordinates) has the largest trace. */
  static const int perm[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  double best = -HUGE_VAL, g[3][3] = {{0}};
  for (int p = 0; p < 6; ++p)
    for (int sgn = 0; sgn < 8; ++sgn) {
      /* det of the permutation times the signs' product must be +1. */
      const int odd = p >= 3, neg = (sgn & 1) + ((sgn >> 1) & 1) + ((sgn >> 2) & 1);
      if ((odd + neg) & 1) continue;
      double t = 0;
      for (int c = 0; c < 3; ++c) t += ((sgn >> c) & 1 ? -1 : 1) * f[perm[p][c]][c];
      if (t > best) {
        best = t;
        for (int c = 0; c < 3; ++c)
          for (int r = 0; r < 3; ++r) g[r][c] = ((sgn >> c) & 1 ? -1 : 1) * f[perm[p][c]][r];
      }
    }
  /* The quaternion of G (Shepperd's method: the largest of the four squares first). */
  const double tr = g[0][0] + g[1][1] + g[2][2];
  if (tr >= g[0][0] && tr >= g[1][1] && tr >= g[2][2]) {
    const double s = 2 * sqrt(1 + tr);
    q[3] = s / 4, q[0] = (g[2][1] - g[1][2]) / s, q[1] = (g[0][2] - g[2][0]) / s,
    q[2] = (g[1][0] - g[0][1]) / s;
  } else if (g[0][0] >= g[1][1] && g[0][0] >= g[2][2]) {
    const double s = 2 * sqrt(1 + g[0][0] - g[1][1] - g[2][2]);
    q[0] = s / 4, q[3] = (g[2][1] - g[1][2]) / s, q[1] = (g[0][1] + g[1][0]) / s,
    q[2] = (g[0][2] + g[2][0]) / s;
  } else if (g[1][1] >= g[2][2]) {
    const double s = 2 * sqrt(1 + g[1][1] - g[0][0] - g[2][2]);
    q[1] = s / 4, q[3] = (g[0][2] - g[2][0]) / s, q[0] = (g[0][1] + g[1][0]) / s,
    q[2] = (g[1][2] + g[2][1]) / s;
  } else {
    const double s = 2 * sqrt(1 + g[2][2] - g[0][0] - g[1][1]);
    q[2] = s / 4, q[3] = (g[1][0] - g[0][1]) / s, q[0] = (g[0][2] + g[2][0]) / s,
    q[1] = (g[1][2] + g[2][1]) / s;
  }
  if (q[3] < 0)
    for (int c = 0; c < 4; ++c) q[c] = -q[c];
  return 1;
}

void phx_gl_cell_points(float out[32], const double xyz[8][3], const int64_t ids[8]) {
  uint32_t ranks = 0;
  for (int v = 0; v < 8; ++v) {
    uint32_t r = 0;
    for (int u = 0; u < 8; ++u) r += ids[u] < ids[v] || (ids[u] == ids[v] && u < v);
    ranks |= r << (3 * v);
  }
  /* Point 0 is the cell's origin, as a float pair (hi, lo): the shader forms its offset
   * from the eye pairwise (compositor: u_eye, u_eye_lo). Points 1..7 are offsets from it,
   * subtracted in double and rotated into the cell's own axes (cell_rotation): fp32 keeps
   * each coordinate to 24 bits of the cell's size along it, so a cell 1e-9 wide at 1e7
   * from the origin keeps its shape, and so does a thin cell at an angle to the world's
   * axes, whose thin coordinate would otherwise be mixed into long ones. The rotation is
   * stored rounded to float, and the points rotated by what the shader rebuilds from it,
   * so the two agree to fp32's rounding of the matrix, a rotation of the whole cell by
   * about 1e-7 that changes no length. */
  double qd[4], m[3][3];
  cell_rotation(qd, xyz);
  float qf[4];
  double norm = 0;
  for (int c = 0; c < 4; ++c) qf[c] = (float)qd[c], norm += (double)qf[c] * qf[c];
  for (int c = 0; c < 4; ++c) qd[c] = qf[c] / sqrt(norm);
  quat_matrix(m, qd);
  for (int a = 0; a < 3; ++a) split_float(xyz[0][a], &out[a], &out[4 * (a + 1) + 3]);
  out[3] = (float)ranks; /* 24 bits: exact in a float */
  for (int v = 1; v < 8; ++v) {
    const double d[3] = {xyz[v][0] - xyz[0][0], xyz[v][1] - xyz[0][1], xyz[v][2] - xyz[0][2]};
    for (int a = 0; a < 3; ++a) /* the local coordinate a: column a of m dotted with d */
      out[4 * v + a] = (float)(m[0][a] * d[0] + m[1][a] * d[1] + m[2][a] * d[2]);
  }
  for (int v = 4; v < 8; ++v) out[4 * v + 3] = qf[v - 4];
}

/* The depth renderbuffer format matching the host's depth attachment, or 0. */
static GLenum depth_format(phx_gl *gl, GLuint fb) {
  const GLenum target = GL_READ_FRAMEBUFFER;
  GLenum att = fb ? GL_DEPTH_ATTACHMENT : GL_DEPTH;
  GLint type = GL_NONE, bits = 0, stencil = 0, comp = 0;
  gl->f.GetFramebufferAttachmentParameteriv(target, att, GL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE,
                                            &type);
  if (type == GL_NONE && fb) {
    att = GL_DEPTH_STENCIL_ATTACHMENT;
    gl->f.GetFramebufferAttachmentParameteriv(target, att, GL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE,
                                              &type);
  }
  if (type == GL_NONE) return 0;
  gl->f.GetFramebufferAttachmentParameteriv(target, att, GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE,
                                            &bits);
  gl->f.GetFramebufferAttachmentParameteriv(target, att,
                                            GL_FRAMEBUFFER_ATTACHMENT_COMPONENT_TYPE, &comp);
  /* The stencil size of the depth attachment (a packed depth-stencil format). */
  gl->f.GetFramebufferAttachmentParameteriv(target, att, GL_FRAMEBUFFER_ATTACHMENT_STENCIL_SIZE,
                                            &stencil);
  if (comp == GL_FLOAT) return stencil ? GL_DEPTH32F_STENCIL8 : GL_DEPTH_COMPONENT32F;
  if (bits == 16) return GL_DEPTH_COMPONENT16;
  if (bits == 24) return stencil ? GL_DEPTH24_STENCIL8 : GL_DEPTH_COMPONENT24;
  if (bits == 32) return GL_DEPTH_COMPONENT32;
  return 0;
}

int phx_gl_read_depth(phx_gl *gl, char *err, size_t errlen, float *depth, int x, int y,
                      int width, int height, double znear, double zfar, int parallel) {
  if (!gl || !depth || width < 1 || height < 1 || x < 0 || y < 0 || !(znear > 0 || parallel) ||
      !(zfar > znear)) {
    set_err(err, errlen, "phx_gl_read_depth: bad arguments");
    return PHX_E_INVALID;
  }
  const size_t W = (size_t)width, H = (size_t)height;
  while (gl->f.GetError() != GL_NO_ERROR) {
  }
  const fb_bindings b = save_fbs(gl);
  const GLenum fmt = depth_format(gl, (GLuint)b.read);
  if (!fmt) {
    /* No depth buffer: nothing opaque to clip against. */
    for (size_t p = 0; p < W * H; ++p) depth[p] = INFINITY;
    return check(gl, err, errlen, "querying the host's depth buffer");
  }
  /* Resolve (and copy) through a single-sample renderbuffer of the same format: a depth
   * blit needs matching formats, and a multisampled buffer cannot be read directly. */
  const int need_w = x + width, need_h = y + height;
  gl->f.BindFramebuffer(GL_DRAW_FRAMEBUFFER, gl->depth_fbo);
  if (fmt != gl->depth_format || need_w > gl->depth_w || need_h > gl->depth_h) {
    gl->f.BindRenderbuffer(GL_RENDERBUFFER, gl->depth_rb);
    gl->f.RenderbufferStorage(GL_RENDERBUFFER, fmt, need_w, need_h);
    gl->f.BindRenderbuffer(GL_RENDERBUFFER, 0);
    const int stencil = fmt == GL_DEPTH24_STENCIL8 || fmt == GL_DEPTH32F_STENCIL8;
    /* Detach first: a depth-stencil attachment also occupies the stencil point. */
    gl->f.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT,
                                  GL_RENDERBUFFER, 0);
    gl->f.FramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER,
                                  stencil ? GL_DEPTH_STENCIL_ATTACHMENT : GL_DEPTH_ATTACHMENT,
                                  GL_RENDERBUFFER, gl->depth_rb);
    gl->depth_format = fmt;
    gl->depth_w = need_w;
    gl->depth_h = need_h;
  }
  const GLenum none = GL_NONE;
  gl->f.DrawBuffers(1, &none);
  const GLenum complete = gl->f.CheckFramebufferStatus(GL_DRAW_FRAMEBUFFER);
  if (complete != GL_FRAMEBUFFER_COMPLETE) {
    restore_fbs(gl, b);
    set_err(err, errlen, "cannot copy the host's depth (format 0x%04x): framebuffer status 0x%04x",
            (unsigned)fmt, (unsigned)complete);
    return PHX_E_GL;
  }
  gl->f.BlitFramebuffer(x, y, need_w, need_h, x, y, need_w, need_h, GL_DEPTH_BUFFER_BIT,
                        GL_NEAREST);
  int s = check(gl, err, errlen, "copying the host's depth buffer");
  if (s == PHX_OK && rows_reserve(gl, W * H) != PHX_OK) {
    set_err(err, errlen, "out of memory for the scene depth");
    s = PHX_E_NOMEM;
  }
  if (s == PHX_OK) {
    gl->f.BindFramebuffer(GL_READ_FRAMEBUFFER, gl->depth_fbo);
    gl->f.PixelStorei(GL_PACK_ALIGNMENT, 4);
    gl->f.ReadPixels(x, y, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, gl->rows);
    s = check(gl, err, errlen, "reading the host's depth buffer");
  }
  restore_fbs(gl, b);
  if (s != PHX_OK) return s;
  /* Window depth z in [0, 1] to eye depth: the inverse of the standard projections. */
  for (size_t j = 0; j < H; ++j)
    for (size_t i = 0; i < W; ++i) {
      const double z = gl->rows[(H - 1 - j) * W + i];
      double d;
      if (z >= 1.0)
        d = INFINITY;
      else if (parallel)
        d = znear + z * (zfar - znear);
      else
        d = 2.0 * znear * zfar / ((zfar + znear) - (2.0 * z - 1.0) * (zfar - znear));
      depth[j * W + i] = (float)d;
    }
  return PHX_OK;
}

int phx_gl_composite(phx_gl *gl, char *err, size_t errlen, int x, int y, int bands,
                     const float *tau) {
  if (!gl || !gl->have_frame) {
    set_err(err, errlen, "phx_gl_composite: no frame rendered");
    return PHX_E_INVALID;
  }
  if (bands < 1 || bands > 4) {
    set_err(err, errlen, "phx_gl_composite: bands %d (1 to 4)", bands);
    return PHX_E_INVALID;
  }
  if (gl->last_model == PHX_GL_EMISSION && !tau) {
    set_err(err, errlen, "phx_gl_composite: emission needs the optical depth image");
    return PHX_E_INVALID;
  }
  int s = PHX_OK;
  if (gl->last_model == PHX_GL_EMISSION) {
    gl->f.ActiveTexture(GL_TEXTURE1);
    s = upload_image(gl, err, errlen, gl->tau_tex, GL_RGBA32F, GL_RGBA, 4, tau, gl->width,
                     gl->height, "the optical depth");
    if (s != PHX_OK) return s;
  }
  gl->f.ActiveTexture(GL_TEXTURE0);
  gl->f.BindTexture(GL_TEXTURE_2D, gl->target);
  gl->f.Viewport(x, y, gl->width, gl->height);
  gl->f.Disable(GL_DEPTH_TEST);
  gl->f.Disable(GL_CULL_FACE);
  gl->f.Disable(GL_SCISSOR_TEST);
  gl->f.DepthMask(GL_FALSE);
  gl->f.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  gl->f.Enable(GL_BLEND);
  gl->f.BlendEquation(GL_FUNC_ADD);
  gl->f.UseProgram(gl->composite);
  gl->f.Uniform1i(gl->uc_image, 0);
  gl->f.Uniform1i(gl->uc_tau, 1);
  gl->f.Uniform2i(gl->uc_origin, x, y);
  gl->f.Uniform1i(gl->uc_gray, gl->last_model != PHX_GL_TF && bands == 1);
  gl->f.Uniform1i(gl->uc_source, gl->last_model == PHX_GL_ABSORPTION ? 0
                                 : gl->last_model == PHX_GL_EMISSION ? 1 : 2);
  gl->f.BindVertexArray(gl->composite_vao);
  for (int pass = 0; pass < 2; ++pass) {
    gl->f.Uniform1i(gl->uc_pass, pass);
    if (pass == 0)
      gl->f.BlendFunc(GL_ZERO, GL_SRC_COLOR);
    else
      gl->f.BlendFunc(GL_ONE, GL_ONE);
    gl->f.DrawArrays(GL_TRIANGLES, 0, 3);
  }
  gl->f.BindVertexArray(0);
  gl->f.UseProgram(0);
  gl->f.Disable(GL_BLEND);
  return check(gl, err, errlen, "compositing over the framebuffer");
}
