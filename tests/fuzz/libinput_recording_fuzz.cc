// tests/fuzz/libinput_recording_fuzz.cc: libFuzzer target for the
// libinput-record YAML reader (and yaml-cpp under it) and the multitouch
// frame assembler behind it.
//
// Any input may fail, but never crash, hang or throw (yaml-cpp's exceptions
// must stay inside the reader); errors point into the input. Whatever
// parses is written back and must parse to the same recording, picking
// the same device by index; its events assemble into frames whose contacts
// are consistent.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string_view>

#include "devices/evdev_touch_device.h"
#include "protocols/evdev/libinput_recording.h"
#include "protocols/evdev/mt_frame_assembler.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto rec = pb::ParseLibinputRecording(text, "fuzz.yml");
  if (!rec) {
    const pb::Error& e = rec.error();
    if (e.file != "fuzz.yml" || e.line < 1 || e.column < 1 || e.byte_offset < 0 ||
        static_cast<size_t>(e.byte_offset) > size) {
      std::abort();
    }
    return 0;
  }
  if (rec->device_index >= rec->device_count || !rec->recording.has_description) std::abort();
  if (pb::CanonicalBitmasks(rec->recording.device) != rec->recording.device) std::abort();
  // Every device parses on its own when asked for by index.
  for (size_t i = 0; i < rec->device_count && i < 4; ++i) {
    if (!pb::ParseLibinputRecording(text, "fuzz.yml", i)) std::abort();
  }
  if (pb::ParseLibinputRecording(text, "fuzz.yml", rec->device_count)) std::abort();

  auto back = pb::ParseLibinputRecording(
      pb::SerializeLibinputRecording(rec->recording, rec->node), "rewritten.yml");
  if (!back || back->recording.device != rec->recording.device ||
      back->recording.events != rec->recording.events || back->node != rec->node) {
    std::abort();
  }

  (void)pb::ThroughLibevdev(rec->recording.device);  // as the replay describes it
  pb::MtFrameAssembler assembler(rec->recording.device);
  std::set<int64_t> down;
  int64_t frames = 0;
  for (const pb::EvdevEvent& e : rec->recording.events) {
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
