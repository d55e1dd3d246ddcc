#include "gui/osmesa_context.h"

#include <GL/osmesa.h>

#include <string>

namespace pb::gui {

Result<std::unique_ptr<OsMesaContext>> OsMesaContext::Create(int width, int height) {
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide) {
    return Fail(ErrorCode::kInvalidArgument,
                "an image of " + std::to_string(width) + " x " + std::to_string(height) +
                    " pixels (each side must be 1 to " + std::to_string(kMaxSide) + ")");
  }
  const int attributes[] = {OSMESA_FORMAT,
                            OSMESA_RGBA,
                            OSMESA_DEPTH_BITS,
                            24,
                            OSMESA_STENCIL_BITS,
                            0,
                            OSMESA_ACCUM_BITS,
                            0,
                            OSMESA_PROFILE,
                            OSMESA_COMPAT_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION,
                            3,
                            OSMESA_CONTEXT_MINOR_VERSION,
                            3,
                            0};
  OSMesaContext context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (context == nullptr) {
    return Fail(ErrorCode::kUnsupported,
                "OSMesa could not create an OpenGL 3.3 context (is Mesa's llvmpipe installed?)");
  }
  std::unique_ptr<OsMesaContext> out(new OsMesaContext(context, width, height));
  if (auto current = out->MakeCurrent(); !current) return Fail(current.error());
  return out;
}

OsMesaContext::OsMesaContext(void* context, int width, int height)
    : context_(context),
      width_(width),
      height_(height),
      buffer_(4 * static_cast<size_t>(width) * static_cast<size_t>(height)) {}

OsMesaContext::~OsMesaContext() {
  // Released first, so that the thread is not left current on a destroyed
  // context.
  if (OSMesaGetCurrentContext() == static_cast<OSMesaContext>(context_)) {
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  }
  OSMesaDestroyContext(static_cast<OSMesaContext>(context_));
}

Result<void> OsMesaContext::MakeCurrent() {
  if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(context_), buffer_.data(), GL_UNSIGNED_BYTE,
                         width_, height_)) {
    return Fail(ErrorCode::kUnsupported, "OSMesa could not make its context current");
  }
  return {};
}

GlProc OsMesaContext::GetProc(const char* name) const { return OSMesaGetProcAddress(name); }

}  // namespace pb::gui
