/*
 * gl_funcs_segments.h - the GL 4.3 entry points of the kept segments (compositor.c, "Kept
 * segments"), as gl_funcs.h's X-macro list. They are optional: a context without any of
 * them (or below GL 4.3) draws every frame, as it did.
 */
PHX_GL_FUNC(void, BindBufferBase, (GLenum target, GLuint index, GLuint buffer))
PHX_GL_FUNC(void, ClearBufferData, (GLenum target, GLenum internalformat, GLenum format,
                                    GLenum type, const void *data))
PHX_GL_FUNC(void, MemoryBarrier, (GLbitfield barriers))
PHX_GL_FUNC(void, GetBufferSubData, (GLenum target, GLintptr offset, GLsizeiptr size,
                                     void *data))
PHX_GL_FUNC(void, Uniform1ui, (GLint location, GLuint v0))
PHX_GL_FUNC(void, Uniform4f, (GLint location, GLfloat v0, GLfloat v1, GLfloat v2, GLfloat v3))
