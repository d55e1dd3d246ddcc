// The table behind gui/imgui_gl.h.
#include "gui/imgui_gl.h"

PbImguiGlTable& PbImguiGl() {
  static PbImguiGlTable table;
  return table;
}

const char* LoadImguiGl(void (*(*get_proc)(const char*))()) {
  PbImguiGlTable& t = PbImguiGl();
  // A looked-up address is cast to the entry point's own type, as every GL
  // loader does.
#define PB_IMGUI_GL_LOAD(name, optional)                        \
  t.name = reinterpret_cast<decltype(t.name)>(get_proc(#name)); \
  if (t.name == nullptr && !(optional)) return #name;
  PB_IMGUI_GL_FUNCTIONS(PB_IMGUI_GL_LOAD)
#undef PB_IMGUI_GL_LOAD
  return nullptr;
}
