// protocols/evdev/mt_frame_assembler.h: evdev events -> touch frames.
//
// The kernel's multitouch protocol (Documentation/input/multi-touch-
// protocol.rst) sends contacts as a stream of small changes; a TouchFrame is
// the whole state at one SYN_REPORT:
//   - Protocol B (ABS_MT_SLOT): per-slot state, ABS_MT_* events apply to
//     the current slot and only changed values are sent; a tracking ID >= 0
//     starts a contact in the slot, -1 lifts it; a new ID in an occupied
//     slot ends the old contact and starts another. The slot starts at the
//     ABS_MT_SLOT value of the description (usually 0, so a first contact
//     may come without any ABS_MT_SLOT event).
//   - Protocol A (no ABS_MT_SLOT): each SYN_MT_REPORT closes one contact,
//     the SYN_REPORT closes the frame, and every frame repeats every contact.
//     Contacts keep their ABS_MT_TRACKING_ID when the device sends one;
//     otherwise identities come from matching each frame's contacts to the
//     previous frame's, nearest first.
//   - BTN_TOUCH and BTN_TOOL_FINGER..QUINTTAP are kept per frame.
//   - A contact whose ABS_MT_TOOL_TYPE is MT_TOOL_PALM is a palm: it is
//     never in `contacts`, and a finger that becomes a palm ends.
//   - Pressure (ABS_MT_PRESSURE), touch size (ABS_MT_TOUCH_MAJOR/MINOR) and
//     orientation are kept when the device has them.
//   - SYN_DROPPED: the kernel's buffer overflowed; every event up to and
//     including the next SYN_REPORT is discarded (the kernel's rule), and no
//     frame is made from them. On a real device the backend then feeds the
//     state difference libevdev's sync mode computes, so the next frame is
//     right again; `resynced` marks it.
// Frames are stamped with their SYN_REPORT's time. The assembler is a pure
// function of the description and the event stream: the evdev backend and
// the replay share it.
//
// Thread safety: one assembler per stream; not shared.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "protocols/evdev/evdev_device.h"

namespace pb {

struct TouchContact {
  int64_t id = 0;  // stable while the finger is down, never reused in a stream
  int slot = -1;   // protocol B slot, -1 for protocol A
  int32_t x = 0, y = 0;  // device units (ABS_MT_POSITION_X/Y)
  std::optional<int32_t> pressure, touch_major, touch_minor, orientation;

  friend bool operator==(const TouchContact&, const TouchContact&) = default;
};

struct TouchFrame {
  int64_t time_us = 0;  // the SYN_REPORT's time
  int64_t index = 0;    // frames made so far, from 0
  std::vector<TouchContact> contacts;  // fingers down, by slot (B) or order (A)
  std::vector<int64_t> began, ended;   // contact ids that started / ended here
  bool btn_touch = false;
  int tool_fingers = 0;  // from BTN_TOOL_FINGER (1) .. BTN_TOOL_QUINTTAP (5), 0 if none
  bool resynced = false;  // the first frame after a SYN_DROPPED
};

// How a device's axes relate to the screen: contact positions in mm when
// the device gives a resolution, else only normalized.
struct TouchAxes {
  EvdevAbsInfo x, y;
  bool direct = false;  // INPUT_PROP_DIRECT: a touchscreen, not a touchpad

  double XMm(int32_t v) const { return x.resolution > 0 ? double(v - x.minimum) / x.resolution : 0.0; }
  double YMm(int32_t v) const { return y.resolution > 0 ? double(v - y.minimum) / y.resolution : 0.0; }
  bool has_mm() const { return x.resolution > 0 && y.resolution > 0; }
  // 0..1 across the axis range.
  double XNorm(int32_t v) const;
  double YNorm(int32_t v) const;
};

struct MtStats {
  int64_t events = 0, frames = 0;
  int64_t contacts = 0;       // contacts begun
  int max_concurrent = 0;
  int64_t syn_dropped = 0;    // SYN_DROPPED events seen
  int64_t events_dropped = 0; // events discarded after them
  int64_t bad_slots = 0;      // ABS_MT_SLOT values outside the slot range (ignored)
  int64_t palms = 0;          // palm contacts seen
};

class MtFrameAssembler {
 public:
  explicit MtFrameAssembler(const EvdevDeviceInfo& device);

  // True when the device reports multitouch positions (ABS_MT_POSITION_X/Y).
  bool is_multitouch() const { return multitouch_; }
  bool protocol_b() const { return protocol_b_; }
  int slots() const { return static_cast<int>(slots_.size()); }
  const TouchAxes& axes() const { return axes_; }

  // Feeds one event; returns the frame its SYN_REPORT completes.
  std::optional<TouchFrame> Feed(const EvdevEvent& event);

  // For a backend that resynchronises itself (libevdev's sync mode, which
  // has already discarded the kernel's events up to the SYN_REPORT): counts
  // a SYN_DROPPED, forgets a half-reported protocol A frame, and marks the
  // next frame `resynced`. The events that follow (the state difference)
  // are fed as usual; nothing is discarded.
  void SyncedByBackend();

  const MtStats& stats() const { return stats_; }

 private:
  struct Values {
    int64_t tracking_id = -1;  // -1: no contact
    int32_t x = 0, y = 0;
    std::optional<int32_t> pressure, touch_major, touch_minor, orientation;
    int32_t tool = 0;  // MT_TOOL_*
    bool any = false;  // protocol A: some value arrived since the last SYN_MT_REPORT
    bool palm_counted = false;  // protocol B: this contact was counted as a palm
  };

  void SetValue(Values* v, uint16_t code, int32_t value);
  static TouchContact ContactFrom(const Values& v, int64_t id, int slot);
  TouchFrame Commit(int64_t time_us);
  std::vector<TouchContact> MatchProtocolA();

  bool multitouch_ = false, protocol_b_ = false;
  TouchAxes axes_;
  std::vector<Values> slots_;   // protocol B
  std::vector<int64_t> slot_ids_;  // our contact id per slot, -1 when empty
  int current_slot_ = 0;
  Values pending_;               // protocol A: the contact being reported
  std::vector<Values> reported_; // protocol A: contacts of this frame
  std::vector<TouchContact> last_contacts_;
  std::vector<std::pair<int64_t, int64_t>> a_tracking_;  // protocol A: tracking id -> our id
  bool btn_touch_ = false;
  int tool_fingers_ = 0;
  bool dropping_ = false, resynced_ = false;
  int64_t next_id_ = 0;
  MtStats stats_;
};

}  // namespace pb
