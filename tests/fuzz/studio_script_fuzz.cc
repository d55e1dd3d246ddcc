// tests/fuzz/studio_script_fuzz.cc: libFuzzer target for the pose studio's
// --script files (gui::ParseStudioScript), and for applying what parses to
// a studio with no annotation open (nothing is saved).
//
// A script that fails names a line of it, with a message; one that reads
// holds actions on lines of the text, in order, and applying each either
// works or fails with a message.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "core/skeleton/default_humanoid.h"
#include "gui/studio_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  int64_t lines = 1;
  for (const char c : text) lines += c == '\n' ? 1 : 0;
  const auto script = pb::gui::ParseStudioScript(text, "fuzz.txt");
  if (!script) {
    const pb::Error& e = script.error();
    if (e.message.empty() || e.file != "fuzz.txt" || e.line < 1 || e.line > lines) std::abort();
    return 0;
  }
  static pb::gui::StudioModel model(pb::DefaultHumanoid());
  int64_t previous = 0;
  for (const pb::gui::StudioAction& a : *script) {
    if (a.line <= previous || a.line > lines) std::abort();
    previous = a.line;
    const pb::Result<void> applied = pb::gui::ApplyStudioAction(a, 640, 480, &model);
    if (!applied && applied.error().message.empty()) std::abort();
  }
  return 0;
}
