// tests/fuzz/evemu_fuzz.cc: libFuzzer target for the evemu reader and the
// multitouch frame assembler behind it.
//
// Any input may fail, but never crash or hang; errors point into the input.
// Whatever parses is written back and must parse to the same recording, and
// its events assemble into frames whose contacts are consistent.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string_view>

#include "devices/evdev_touch_device.h"
#include "protocols/evdev/evemu_recording.h"
#include "protocols/evdev/mt_frame_assembler.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto rec = pb::ParseEvemu(text, "fuzz.evemu");
  if (!rec) {
    const pb::Error& e = rec.error();
    if (e.file != "fuzz.evemu" || e.line < 1 || e.byte_offset < 0 ||
        static_cast<size_t>(e.byte_offset) > size) {
      std::abort();
    }
    return 0;
  }
  auto back = pb::ParseEvemu(pb::SerializeEvemu(*rec), "rewritten.evemu");
  if (!back || back->device != rec->device || back->events != rec->events) std::abort();

  // The description as the evdev backend reads it: through libevdev, which
  // must not be handed a range it cannot hold.
  (void)pb::ThroughLibevdev(rec->device);

  pb::MtFrameAssembler assembler(rec->device);
  std::set<int64_t> down;
  int64_t frames = 0;
  for (const pb::EvdevEvent& e : rec->events) {
    auto f = assembler.Feed(e);
    if (!f) continue;
    if (f->index != frames++) std::abort();
    for (int64_t id : f->ended) {
      if (down.erase(id) != 1) std::abort();  // only a contact that was down ends
    }
    for (int64_t id : f->began) {
      if (!down.insert(id).second) std::abort();
    }
    if (down.size() != f->contacts.size()) std::abort();
    for (const pb::TouchContact& c : f->contacts) {
      if (down.count(c.id) != 1) std::abort();
    }
  }
  if (assembler.stats().frames != frames) std::abort();
  return 0;
}
