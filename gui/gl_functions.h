// gui/gl_functions.h: the OpenGL entry points the renderer calls, loaded by
// name from whichever context is current.
//
// The renderer links no OpenGL library: an OSMesa context
// (gui/osmesa_context.h) and a GLFW window each hand out their own entry
// points (OSMesaGetProcAddress, glfwGetProcAddress). A call to an exported
// gl* symbol would go to whichever library the link line names first
// (libOSMesa exports them too), not to the current context. GlFunctions::Load asks a loader for
// every function below and fails, naming the first missing one, when the
// context lacks any: the renderer needs OpenGL 3.3 (shaders, vertex arrays).
//
// Thread safety: the table is a plain value; calling through it needs the
// context that loaded it to be current on the calling thread.
#pragma once

#include <GL/gl.h>
#include <GL/glext.h>

#include <functional>

#include "core/result.h"

namespace pb::gui {

using GlProc = void (*)();
using GlLoader = std::function<GlProc(const char* name)>;

// (type, member, name): OpenGL 1.1's entry points take their types from
// <GL/gl.h>'s declarations (only used in decltype, never linked).
#define PB_GL_FUNCTIONS(X)                                                                  \
  X(decltype(&::glGetString), GetString, "glGetString")                                     \
  X(decltype(&::glGetError), GetError, "glGetError")                                        \
  X(decltype(&::glViewport), Viewport, "glViewport")                                        \
  X(decltype(&::glClearColor), ClearColor, "glClearColor")                                  \
  X(decltype(&::glClear), Clear, "glClear")                                                 \
  X(decltype(&::glEnable), Enable, "glEnable")                                              \
  X(decltype(&::glDisable), Disable, "glDisable")                                           \
  X(decltype(&::glDepthFunc), DepthFunc, "glDepthFunc")                                     \
  X(decltype(&::glDrawArrays), DrawArrays, "glDrawArrays")                                  \
  X(decltype(&::glFinish), Finish, "glFinish")                                              \
  X(decltype(&::glReadPixels), ReadPixels, "glReadPixels")                                  \
  X(decltype(&::glPixelStorei), PixelStorei, "glPixelStorei")                               \
  X(PFNGLCREATESHADERPROC, CreateShader, "glCreateShader")                                  \
  X(PFNGLSHADERSOURCEPROC, ShaderSource, "glShaderSource")                                  \
  X(PFNGLCOMPILESHADERPROC, CompileShader, "glCompileShader")                               \
  X(PFNGLGETSHADERIVPROC, GetShaderiv, "glGetShaderiv")                                     \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog, "glGetShaderInfoLog")                      \
  X(PFNGLDELETESHADERPROC, DeleteShader, "glDeleteShader")                                  \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram, "glCreateProgram")                               \
  X(PFNGLATTACHSHADERPROC, AttachShader, "glAttachShader")                                  \
  X(PFNGLBINDATTRIBLOCATIONPROC, BindAttribLocation, "glBindAttribLocation")                \
  X(PFNGLLINKPROGRAMPROC, LinkProgram, "glLinkProgram")                                     \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv, "glGetProgramiv")                                  \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog, "glGetProgramInfoLog")                   \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram, "glDeleteProgram")                               \
  X(PFNGLUSEPROGRAMPROC, UseProgram, "glUseProgram")                                        \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation, "glGetUniformLocation")                \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv, "glUniformMatrix4fv")                      \
  X(PFNGLUNIFORM3FVPROC, Uniform3fv, "glUniform3fv")                                        \
  X(PFNGLGENBUFFERSPROC, GenBuffers, "glGenBuffers")                                        \
  X(PFNGLBINDBUFFERPROC, BindBuffer, "glBindBuffer")                                        \
  X(PFNGLBUFFERDATAPROC, BufferData, "glBufferData")                                        \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers, "glDeleteBuffers")                               \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays, "glGenVertexArrays")                         \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray, "glBindVertexArray")                         \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays, "glDeleteVertexArrays")                \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray, "glEnableVertexAttribArray") \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer, "glVertexAttribPointer")

struct GlFunctions {
#define PB_GL_MEMBER(type, member, name) type member = nullptr;
  PB_GL_FUNCTIONS(PB_GL_MEMBER)
#undef PB_GL_MEMBER

  // Fails (kUnsupported) naming the first entry point `loader` lacks.
  static Result<GlFunctions> Load(const GlLoader& loader);
};

}  // namespace pb::gui
