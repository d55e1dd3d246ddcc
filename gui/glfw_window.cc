#include "gui/glfw_window.h"

#include <GLFW/glfw3.h>

#include <string>

namespace pb::gui {
namespace {

std::string g_last_glfw_error;

void OnGlfwError(int code, const char* description) {
  g_last_glfw_error = "GLFW error " + std::to_string(code) + ": " + description;
}

}  // namespace

Result<std::unique_ptr<GlfwWindow>> GlfwWindow::Create(const std::string& title, int width,
                                                       int height) {
  glfwSetErrorCallback(OnGlfwError);
  if (!glfwInit()) {
    return Fail(ErrorCode::kUnsupported, "no display to open a window on (" + g_last_glfw_error +
                                             "); without one, use 'posebridge render'");
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_DEPTH_BITS, 24);
  GLFWwindow* window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (window == nullptr) {
    const std::string why = g_last_glfw_error;
    glfwTerminate();
    return Fail(ErrorCode::kUnsupported, "could not open an OpenGL 3.3 window (" + why + ")");
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(1);
  return std::unique_ptr<GlfwWindow>(new GlfwWindow(window));
}

GlfwWindow::~GlfwWindow() {
  glfwDestroyWindow(window_);
  glfwTerminate();
}

int GlfwWindow::width() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  return w;
}

int GlfwWindow::height() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  return h;
}

Result<void> GlfwWindow::MakeCurrent() {
  glfwMakeContextCurrent(window_);
  return {};
}

GlProc GlfwWindow::GetProc(const char* name) const { return glfwGetProcAddress(name); }

bool GlfwWindow::ShouldClose() const { return glfwWindowShouldClose(window_) != 0; }

void GlfwWindow::SwapBuffers() { glfwSwapBuffers(window_); }

}  // namespace pb::gui
