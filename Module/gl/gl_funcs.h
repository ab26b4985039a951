/*
 * gl_funcs.h - every GL 3.3 core entry point the compositor calls, as an X-macro list:
 * PHX_GL_FUNC(return type, name, parameters). compositor.c expands it into a table of
 * function pointers filled through the caller's getproc, so no GL symbol is linked.
 * Types and enums come from Khronos' GL/glcorearb.h.
 */
PHX_GL_FUNC(GLenum, GetError, (void))
PHX_GL_FUNC(const GLubyte *, GetString, (GLenum name))
PHX_GL_FUNC(void, GetIntegerv, (GLenum pname, GLint *data))
PHX_GL_FUNC(void, Viewport, (GLint x, GLint y, GLsizei w, GLsizei h))
PHX_GL_FUNC(void, ClearColor, (GLfloat r, GLfloat g, GLfloat b, GLfloat a))
PHX_GL_FUNC(void, Clear, (GLbitfield mask))
PHX_GL_FUNC(void, Enable, (GLenum cap))
PHX_GL_FUNC(void, Disable, (GLenum cap))
PHX_GL_FUNC(void, BlendFunc, (GLenum sfactor, GLenum dfactor))
PHX_GL_FUNC(void, BlendEquation, (GLenum mode))
PHX_GL_FUNC(void, DepthMask, (GLboolean flag))
PHX_GL_FUNC(void, ColorMask, (GLboolean r, GLboolean g, GLboolean b, GLboolean a))
PHX_GL_FUNC(void, Finish, (void))
PHX_GL_FUNC(void, PixelStorei, (GLenum pname, GLint param))
PHX_GL_FUNC(void, ReadBuffer, (GLenum src))
PHX_GL_FUNC(void, ReadPixels, (GLint x, GLint y, GLsizei w, GLsizei h, GLenum format,
                               GLenum type, void *pixels))
PHX_GL_FUNC(void, DrawBuffers, (GLsizei n, const GLenum *bufs))
PHX_GL_FUNC(void, GenFramebuffers, (GLsizei n, GLuint *ids))
PHX_GL_FUNC(void, DeleteFramebuffers, (GLsizei n, const GLuint *ids))
PHX_GL_FUNC(void, BindFramebuffer, (GLenum target, GLuint fb))
PHX_GL_FUNC(void, FramebufferTexture2D, (GLenum target, GLenum attachment, GLenum textarget,
                                         GLuint texture, GLint level))
PHX_GL_FUNC(GLenum, CheckFramebufferStatus, (GLenum target))
PHX_GL_FUNC(void, GenTextures, (GLsizei n, GLuint *ids))
PHX_GL_FUNC(void, DeleteTextures, (GLsizei n, const GLuint *ids))
PHX_GL_FUNC(void, BindTexture, (GLenum target, GLuint texture))
PHX_GL_FUNC(void, ActiveTexture, (GLenum texture))
PHX_GL_FUNC(void, TexImage2D, (GLenum target, GLint level, GLint internalformat, GLsizei w,
                               GLsizei h, GLint border, GLenum format, GLenum type,
                               const void *pixels))
PHX_GL_FUNC(void, TexSubImage2D, (GLenum target, GLint level, GLint x, GLint y, GLsizei w,
                                  GLsizei h, GLenum format, GLenum type, const void *pixels))
PHX_GL_FUNC(void, TexImage1D, (GLenum target, GLint level, GLint internalformat, GLsizei w,
                               GLint border, GLenum format, GLenum type, const void *pixels))
PHX_GL_FUNC(void, TexParameteri, (GLenum target, GLenum pname, GLint param))
PHX_GL_FUNC(void, TexBuffer, (GLenum target, GLenum internalformat, GLuint buffer))
PHX_GL_FUNC(void, GenBuffers, (GLsizei n, GLuint *ids))
PHX_GL_FUNC(void, DeleteBuffers, (GLsizei n, const GLuint *ids))
PHX_GL_FUNC(void, BindBuffer, (GLenum target, GLuint buffer))
PHX_GL_FUNC(void, BufferData, (GLenum target, GLsizeiptr size, const void *data, GLenum usage))
PHX_GL_FUNC(void, GenVertexArrays, (GLsizei n, GLuint *ids))
PHX_GL_FUNC(void, DeleteVertexArrays, (GLsizei n, const GLuint *ids))
PHX_GL_FUNC(void, BindVertexArray, (GLuint array))
PHX_GL_FUNC(void, EnableVertexAttribArray, (GLuint index))
PHX_GL_FUNC(void, VertexAttribPointer, (GLuint index, GLint size, GLenum type,
                                        GLboolean normalized, GLsizei stride,
                                        const void *pointer))
PHX_GL_FUNC(void, VertexAttribIPointer, (GLuint index, GLint size, GLenum type, GLsizei stride,
                                         const void *pointer))
PHX_GL_FUNC(void, DrawArrays, (GLenum mode, GLint first, GLsizei count))
PHX_GL_FUNC(GLuint, CreateShader, (GLenum type))
PHX_GL_FUNC(void, ShaderSource, (GLuint shader, GLsizei count, const GLchar *const *string,
                                 const GLint *length))
PHX_GL_FUNC(void, CompileShader, (GLuint shader))
PHX_GL_FUNC(void, GetShaderiv, (GLuint shader, GLenum pname, GLint *params))
PHX_GL_FUNC(void, GetShaderInfoLog, (GLuint shader, GLsizei size, GLsizei *length,
                                     GLchar *log))
PHX_GL_FUNC(void, DeleteShader, (GLuint shader))
PHX_GL_FUNC(GLuint, CreateProgram, (void))
PHX_GL_FUNC(void, AttachShader, (GLuint program, GLuint shader))
PHX_GL_FUNC(void, LinkProgram, (GLuint program))
PHX_GL_FUNC(void, GetProgramiv, (GLuint program, GLenum pname, GLint *params))
PHX_GL_FUNC(void, GetProgramInfoLog, (GLuint program, GLsizei size, GLsizei *length,
                                      GLchar *log))
PHX_GL_FUNC(void, UseProgram, (GLuint program))
PHX_GL_FUNC(void, DeleteProgram, (GLuint program))
PHX_GL_FUNC(GLint, GetUniformLocation, (GLuint program, const GLchar *name))
PHX_GL_FUNC(void, Uniform1i, (GLint location, GLint v0))
PHX_GL_FUNC(void, Uniform1f, (GLint location, GLfloat v0))
PHX_GL_FUNC(void, Uniform2f, (GLint location, GLfloat v0, GLfloat v1))
PHX_GL_FUNC(void, Uniform3f, (GLint location, GLfloat v0, GLfloat v1, GLfloat v2))
PHX_GL_FUNC(void, GenQueries, (GLsizei n, GLuint *ids))
PHX_GL_FUNC(void, DeleteQueries, (GLsizei n, const GLuint *ids))
PHX_GL_FUNC(void, BeginQuery, (GLenum target, GLuint id))
PHX_GL_FUNC(void, EndQuery, (GLenum target))
PHX_GL_FUNC(void, GetQueryObjectui64v, (GLuint id, GLenum pname, GLuint64 *params))
PHX_GL_FUNC(void, GetFramebufferAttachmentParameteriv, (GLenum target, GLenum attachment,
                                                        GLenum pname, GLint *params))
PHX_GL_FUNC(void, BlitFramebuffer, (GLint sx0, GLint sy0, GLint sx1, GLint sy1, GLint dx0,
                                    GLint dy0, GLint dx1, GLint dy1, GLbitfield mask,
                                    GLenum filter))
PHX_GL_FUNC(void, GenRenderbuffers, (GLsizei n, GLuint *ids))
PHX_GL_FUNC(void, DeleteRenderbuffers, (GLsizei n, const GLuint *ids))
PHX_GL_FUNC(void, BindRenderbuffer, (GLenum target, GLuint rb))
PHX_GL_FUNC(void, RenderbufferStorage, (GLenum target, GLenum internalformat, GLsizei w,
                                        GLsizei h))
PHX_GL_FUNC(void, FramebufferRenderbuffer, (GLenum target, GLenum attachment,
                                            GLenum rbtarget, GLuint rb))
PHX_GL_FUNC(void, Uniform2i, (GLint location, GLint v0, GLint v1))
PHX_GL_FUNC(void, BufferSubData, (GLenum target, GLintptr offset, GLsizeiptr size,
                                  const void *data))
