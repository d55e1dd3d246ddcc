// gui/osmesa_context.h: an offscreen OpenGL context in main memory (Mesa's
// OSMesa, rasterised on the CPU by llvmpipe), for rendering without a
// display: `posebridge render`, the render tests, CI.
//
// The context renders into a width x height RGBA buffer that it owns, with a
// 24-bit depth buffer, and asks for OpenGL 3.3 or later (Mesa 22 gives 4.5,
// compatibility profile). Create fails with kUnsupported when OSMesa cannot
// make such a context.
//
// Thread safety: one thread at a time (see GlContext).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "gui/gl_context.h"

namespace pb::gui {

class OsMesaContext final : public GlContext {
 public:
  // The largest side Create takes (pixels).
  static constexpr int kMaxSide = 8192;

  // A context with a width x height framebuffer, made current on the
  // calling thread. Fails (kInvalidArgument) for a side outside
  // 1..kMaxSide, (kUnsupported) when OSMesa refuses.
  static Result<std::unique_ptr<OsMesaContext>> Create(int width, int height);

  ~OsMesaContext() override;
  OsMesaContext(const OsMesaContext&) = delete;
  OsMesaContext& operator=(const OsMesaContext&) = delete;

  int width() const override { return width_; }
  int height() const override { return height_; }
  Result<void> MakeCurrent() override;
  GlProc GetProc(const char* name) const override;

 private:
  OsMesaContext(void* context, int width, int height);

  void* context_;  // OSMesaContext (kept out of this header)
  int width_;
  int height_;
  std::vector<uint8_t> buffer_;  // what the context renders into
};

}  // namespace pb::gui
