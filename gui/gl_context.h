// gui/gl_context.h: an OpenGL context the renderer draws into.
//
// Two kinds exist by design (../shared/DESIGN.md): an offscreen OSMesa
// context for headless rendering (gui/osmesa_context.h, what `posebridge
// render` and the render tests use) and a GLFW window for the pose studio.
// The renderer sees only this interface: the size of the default
// framebuffer and the context's own entry points.
//
// Thread safety: a context is current on one thread at a time; call
// MakeCurrent on the thread that draws.
#pragma once

#include "core/result.h"
#include "gui/gl_functions.h"

namespace pb::gui {

class GlContext {
 public:
  virtual ~GlContext() = default;

  // The default framebuffer, pixels.
  virtual int width() const = 0;
  virtual int height() const = 0;

  // Makes the context current on the calling thread.
  virtual Result<void> MakeCurrent() = 0;

  // The context's entry point `name`, or null when it has none.
  virtual GlProc GetProc(const char* name) const = 0;

  GlLoader Loader() const {
    return [this](const char* name) { return GetProc(name); };
  }
};

}  // namespace pb::gui
