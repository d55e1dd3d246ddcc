// gui/glfw_window.h: a window with an OpenGL 3.3 context, through GLFW: the
// pose studio's screen.
//
// Create initialises GLFW (once per process) and opens the window; it fails
// with kUnsupported when there is no display (no $DISPLAY or Wayland
// socket) or no OpenGL 3.3. The window's framebuffer may differ from its
// size in screen coordinates (HiDPI): width()/height() are the framebuffer's.
//
// Thread safety: GLFW's rules: create, poll and destroy on the main thread.
#pragma once

#include <memory>
#include <string>

#include "gui/gl_context.h"

struct GLFWwindow;

namespace pb::gui {

class GlfwWindow final : public GlContext {
 public:
  static Result<std::unique_ptr<GlfwWindow>> Create(const std::string& title, int width,
                                                    int height);
  ~GlfwWindow() override;
  GlfwWindow(const GlfwWindow&) = delete;
  GlfwWindow& operator=(const GlfwWindow&) = delete;

  int width() const override;
  int height() const override;
  Result<void> MakeCurrent() override;
  GlProc GetProc(const char* name) const override;

  GLFWwindow* window() const { return window_; }
  bool ShouldClose() const;
  void SwapBuffers();

 private:
  explicit GlfwWindow(GLFWwindow* window) : window_(window) {}
  GLFWwindow* window_;
};

}  // namespace pb::gui
