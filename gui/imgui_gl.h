// gui/imgui_gl.h: the OpenGL declarations ImGui's OpenGL 3 backend compiles
// against (forced into its sources by gui/CMakeLists.txt, with
// IMGUI_IMPL_OPENGL_LOADER_CUSTOM).
//
// The backend's own loader in Debian's ImGui 1.86
// (imgui_impl_opengl3_loader.h) names 54 entry points for a table of 53 and
// writes one past its end at start-up (UBSan reports it). So the backend
// calls libGL's exported functions instead, which GLFW's GLX context serves.
#pragma once

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
