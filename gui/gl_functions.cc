#include "gui/gl_functions.h"

#include <string>

namespace pb::gui {

Result<GlFunctions> GlFunctions::Load(const GlLoader& loader) {
  GlFunctions gl;
  // A GlProc is cast to the entry point's own type: how every GL loader
  // (glad, GLEW, GLFW's examples) turns a looked-up address into a call.
#define PB_GL_LOAD(type, member, name)                                                     \
  gl.member = reinterpret_cast<type>(loader(name));                                        \
  if (gl.member == nullptr) {                                                              \
    return Fail(ErrorCode::kUnsupported, std::string("the OpenGL context lacks ") + name + \
                                             " (the renderer needs "                       \
                                             "OpenGL 3.3)");                               \
  }
  PB_GL_FUNCTIONS(PB_GL_LOAD)
#undef PB_GL_LOAD
  return gl;
}

}  // namespace pb::gui
