// protocols/tuio/tuio_decoder.h: TUIO 1.1 cursor messages -> touch frames.
//
// A TUIO tracker (a camera table, a touch-to-TUIO bridge, a phone app)
// sends one OSC bundle per frame for the 2D cursor profile:
//   /tuio/2Dcur source  "name@address"      optional, TUIO 1.1
//   /tuio/2Dcur alive   s_id s_id ...        every cursor now down
//   /tuio/2Dcur set     s_id x y X Y m       one per cursor that moved
//   /tuio/2Dcur fseq    f_id                 ends the frame
// x and y are 0..1 across the surface (y down), X Y a velocity and m an
// acceleration (both ignored). Every bundle repeats the whole alive set, so
// a cursor's lifetime comes from successive alive sets: a lost packet loses
// positions, never a lift (a cursor missing from the next alive set ends
// there). A frame with an fseq lower than the last one (by at most 100) is a
// late, reordered packet and is dropped whole, as the reference client does;
// fseq -1 (and 0) marks a frame that is never late. A cursor named alive
// before any set gave its position starts at its first set.
//
// Sources: each TUIO source (the `source` message; without one, the sender's
// address) is its own stream, with its own frames and fseq. Contact ids are
// unique across all of them and never reused. A source not heard for
// kTuioIdleSourceUs gives way to a new one when kTuioMaxSources are
// known: its cursors end in a last frame of its own. TuioFrame::merged has
// every source's cursors on one surface, for a consumer (the gestures)
// that wants one stream.
//
// Frames are TouchFrames (protocols/evdev/mt_frame_assembler.h), so the
// gestures take them as they take a touchscreen's; axes() gives their
// range. When the surface's size in millimetres is known, positions are in
// micrometres across it (resolution 1000 units per mm); otherwise they are
// 0..kTuioUnits, normalized only. Messages of other profiles
// (/tuio/2Dobj, /tuio/2Dblb, ...) are counted and ignored. A malformed 2Dcur
// message is counted and described in stats().last_error (the decoder
// carries on with the next message: a network source is not a file to
// reject).
//
// Pure: time comes with each packet; no clock, no I/O. Thread safety: one
// decoder per listener; not shared.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocols/evdev/mt_frame_assembler.h"
#include "protocols/tuio/osc_packet.h"

namespace pb {

// TUIO positions 0..1 become 0..kTuioUnits in TouchContact::x/y when the
// surface size is not known.
inline constexpr int32_t kTuioUnits = 1 << 20;
// Units per mm when it is: micrometres. Sizes are limited to kTuioMaxSurfaceMm.
inline constexpr int32_t kTuioUnitsPerMm = 1000;
inline constexpr double kTuioMaxSurfaceMm = 100000.0;
// Bounds against a hostile or broken sender: sources beyond the first
// kTuioMaxSources, and cursors beyond kTuioMaxCursors in one alive set, are
// bad messages.
inline constexpr size_t kTuioMaxSources = 64;
inline constexpr size_t kTuioMaxCursors = 256;
inline constexpr int64_t kTuioIdleSourceUs = 5'000'000;

struct TuioFrame {
  std::string source;  // the source message's "name@address", else the sender
  int32_t fseq = 0;
  TouchFrame frame;    // index counts this source's frames
  // The same moment on one surface: this frame's began and ended, and the
  // cursors every source had down then, by id; index counts all frames.
  // For a consumer (the gestures) that wants one stream of every source.
  TouchFrame merged;
};

struct TuioStats {
  int64_t packets = 0;
  int64_t messages = 0;
  int64_t frames = 0;
  int64_t late_frames = 0;       // dropped for an fseq behind the last one
  int64_t other_messages = 0;    // other profiles and commands, ignored
  int64_t bad_messages = 0;      // malformed 2Dcur messages, skipped
  int64_t contacts = 0;          // cursors begun
  int64_t sources_dropped = 0;   // idle sources that gave way to new ones
  int max_concurrent = 0;
  std::string last_error;        // what the last bad message was
};

class TuioDecoder {
 public:
  // `surface_mm`: the surface's width and height in mm, when known (each
  // in (0, kTuioMaxSurfaceMm]; others are ignored as unknown).
  explicit TuioDecoder(std::optional<std::pair<double, double>> surface_mm = std::nullopt);

  // The range of the frames' positions: 0..kTuioUnits on both axes, with a
  // resolution (units per mm) when the surface size is known. `direct`: a
  // TUIO surface is a display the fingers are on.
  const TouchAxes& axes() const { return axes_; }

  // Feeds the messages of one packet, received from `sender` at `time_us`;
  // returns the frames its fseq messages completed (usually one).
  std::vector<TuioFrame> FeedPacket(std::span<const OscMessage> messages,
                                    std::string_view sender, int64_t time_us);

  const TuioStats& stats() const { return stats_; }
  // The sources known now, in the order they were first heard.
  std::vector<std::string> sources() const;

 private:
  struct Cursor {
    int64_t id = 0;
    int32_t x = 0, y = 0;
  };
  struct Source {
    std::string name;
    int64_t order = 0;  // when first heard
    std::map<int32_t, Cursor> cursors;             // by session id, down now
    std::optional<std::vector<int32_t>> alive;     // this frame's alive set
    std::map<int32_t, std::pair<int32_t, int32_t>> sets;  // this frame's positions
    int32_t last_fseq = 0;
    int64_t frames = 0;
    int64_t last_heard_us = 0;
    std::vector<TouchContact> last_contacts;  // its latest frame's
  };

  void Feed(const OscMessage& m, Source** current, std::string_view sender, int64_t time_us,
            std::vector<TuioFrame>* out);
  Source& SourceNamed(std::string_view name);
  bool EvictIdleSource(int64_t time_us, std::vector<TuioFrame>* out);
  void Merge(TuioFrame* frame);
  void Bad(const OscMessage& m, const std::string& what);
  std::optional<TuioFrame> Commit(Source& s, int32_t fseq, int64_t time_us);
  static int32_t Scale(double v, int32_t maximum);

  TouchAxes axes_;
  std::map<std::string, Source, std::less<>> sources_;
  int64_t next_id_ = 0;
  int64_t merged_frames_ = 0;
  int64_t next_order_ = 0;
  bool rejected_ = false;  // this packet's source message was refused
  TuioStats stats_;
};

}  // namespace pb
