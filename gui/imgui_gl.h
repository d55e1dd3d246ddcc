// gui/imgui_gl.h: the OpenGL entry points of ImGui's OpenGL 3 backend,
// loaded from the window's own context (glfwGetProcAddress).
//
// gui/CMakeLists.txt forces this header into the backend's source with
// IMGUI_IMPL_OPENGL_LOADER_CUSTOM, so that the backend neither uses its
// bundled loader nor calls the exported gl* functions of whatever library
// the link line names first:
// - the bundled loader in Debian's ImGui 1.86 (imgui_impl_opengl3_loader.h)
//   names 54 entry points for a table of 53, and writes one past its end at
//   start-up (UBSan reports it);
// - the exported functions of libOSMesa, which the studio links for
//   `render`, would take the calls away from the window's GLX context.
// Every gl* call of the backend becomes a call through PbImguiGl(), which
// LoadImguiGl fills once the window's context is current.
#pragma once

#define GL_GLEXT_PROTOTYPES 1  // declarations only, for the types below
#include <GL/gl.h>
#include <GL/glext.h>

// (name, optional): glClipControl is OpenGL 4.5's, and the backend calls it
// only when the context has it.
#define PB_IMGUI_GL_FUNCTIONS(X) \
  X(glActiveTexture, 0) \
  X(glAttachShader, 0) \
  X(glBindBuffer, 0) \
  X(glBindSampler, 0) \
  X(glBindTexture, 0) \
  X(glBindVertexArray, 0) \
  X(glBlendEquation, 0) \
  X(glBlendEquationSeparate, 0) \
  X(glBlendFuncSeparate, 0) \
  X(glBufferData, 0) \
  X(glBufferSubData, 0) \
  X(glClipControl, 1) \
  X(glCompileShader, 0) \
  X(glCreateProgram, 0) \
  X(glCreateShader, 0) \
  X(glDeleteBuffers, 0) \
  X(glDeleteProgram, 0) \
  X(glDeleteShader, 0) \
  X(glDeleteTextures, 0) \
  X(glDeleteVertexArrays, 0) \
  X(glDetachShader, 0) \
  X(glDisable, 0) \
  X(glDrawElements, 0) \
  X(glDrawElementsBaseVertex, 0) \
  X(glEnable, 0) \
  X(glEnableVertexAttribArray, 0) \
  X(glGenBuffers, 0) \
  X(glGenTextures, 0) \
  X(glGenVertexArrays, 0) \
  X(glGetAttribLocation, 0) \
  X(glGetIntegerv, 0) \
  X(glGetProgramInfoLog, 0) \
  X(glGetProgramiv, 0) \
  X(glGetShaderInfoLog, 0) \
  X(glGetShaderiv, 0) \
  X(glGetString, 0) \
  X(glGetStringi, 0) \
  X(glGetUniformLocation, 0) \
  X(glIsEnabled, 0) \
  X(glLinkProgram, 0) \
  X(glPixelStorei, 0) \
  X(glPolygonMode, 0) \
  X(glScissor, 0) \
  X(glShaderSource, 0) \
  X(glTexImage2D, 0) \
  X(glTexParameteri, 0) \
  X(glUniform1i, 0) \
  X(glUniformMatrix4fv, 0) \
  X(glUseProgram, 0) \
  X(glVertexAttribPointer, 0) \
  X(glViewport, 0)

struct PbImguiGlTable {
#define PB_IMGUI_GL_MEMBER(name, optional) decltype(&::name) name = nullptr;
  PB_IMGUI_GL_FUNCTIONS(PB_IMGUI_GL_MEMBER)
#undef PB_IMGUI_GL_MEMBER
};

PbImguiGlTable& PbImguiGl();

// Fills the table from `get_proc` (glfwGetProcAddress). Returns the name of
// the first required entry point the context lacks, or null when all load.
const char* LoadImguiGl(void (*(*get_proc)(const char*))());

#ifdef PB_IMGUI_GL_REDIRECT
#define glActiveTexture PbImguiGl().glActiveTexture
#define glAttachShader PbImguiGl().glAttachShader
#define glBindBuffer PbImguiGl().glBindBuffer
#define glBindSampler PbImguiGl().glBindSampler
#define glBindTexture PbImguiGl().glBindTexture
#define glBindVertexArray PbImguiGl().glBindVertexArray
#define glBlendEquation PbImguiGl().glBlendEquation
#define glBlendEquationSeparate PbImguiGl().glBlendEquationSeparate
#define glBlendFuncSeparate PbImguiGl().glBlendFuncSeparate
#define glBufferData PbImguiGl().glBufferData
#define glBufferSubData PbImguiGl().glBufferSubData
#define glClipControl PbImguiGl().glClipControl
#define glCompileShader PbImguiGl().glCompileShader
#define glCreateProgram PbImguiGl().glCreateProgram
#define glCreateShader PbImguiGl().glCreateShader
#define glDeleteBuffers PbImguiGl().glDeleteBuffers
#define glDeleteProgram PbImguiGl().glDeleteProgram
#define glDeleteShader PbImguiGl().glDeleteShader
#define glDeleteTextures PbImguiGl().glDeleteTextures
#define glDeleteVertexArrays PbImguiGl().glDeleteVertexArrays
#define glDetachShader PbImguiGl().glDetachShader
#define glDisable PbImguiGl().glDisable
#define glDrawElements PbImguiGl().glDrawElements
#define glDrawElementsBaseVertex PbImguiGl().glDrawElementsBaseVertex
#define glEnable PbImguiGl().glEnable
#define glEnableVertexAttribArray PbImguiGl().glEnableVertexAttribArray
#define glGenBuffers PbImguiGl().glGenBuffers
#define glGenTextures PbImguiGl().glGenTextures
#define glGenVertexArrays PbImguiGl().glGenVertexArrays
#define glGetAttribLocation PbImguiGl().glGetAttribLocation
#define glGetIntegerv PbImguiGl().glGetIntegerv
#define glGetProgramInfoLog PbImguiGl().glGetProgramInfoLog
#define glGetProgramiv PbImguiGl().glGetProgramiv
#define glGetShaderInfoLog PbImguiGl().glGetShaderInfoLog
#define glGetShaderiv PbImguiGl().glGetShaderiv
#define glGetString PbImguiGl().glGetString
#define glGetStringi PbImguiGl().glGetStringi
#define glGetUniformLocation PbImguiGl().glGetUniformLocation
#define glIsEnabled PbImguiGl().glIsEnabled
#define glLinkProgram PbImguiGl().glLinkProgram
#define glPixelStorei PbImguiGl().glPixelStorei
#define glPolygonMode PbImguiGl().glPolygonMode
#define glScissor PbImguiGl().glScissor
#define glShaderSource PbImguiGl().glShaderSource
#define glTexImage2D PbImguiGl().glTexImage2D
#define glTexParameteri PbImguiGl().glTexParameteri
#define glUniform1i PbImguiGl().glUniform1i
#define glUniformMatrix4fv PbImguiGl().glUniformMatrix4fv
#define glUseProgram PbImguiGl().glUseProgram
#define glVertexAttribPointer PbImguiGl().glVertexAttribPointer
#define glViewport PbImguiGl().glViewport
#endif
