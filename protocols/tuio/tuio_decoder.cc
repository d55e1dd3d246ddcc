#include "protocols/tuio/tuio_decoder.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace pb {
namespace {

constexpr std::string_view kCursorProfile = "/tuio/2Dcur";

// The reference client's rule: a frame behind the last by at most this much
// is late; further behind, the source restarted its count.
constexpr int32_t kLateWindow = 100;

std::string ArgWhat(const OscMessage& m, size_t k, std::string_view name, std::string_view want) {
  std::string s = "argument " + std::to_string(k + 1) + " (" + std::string(name) + ") ";
  if (k >= m.args.size()) return s + "is missing";
  return s + "is type '" + std::string(1, m.args[k].type) + "', not " + std::string(want);
}

}  // namespace

TuioDecoder::TuioDecoder(std::optional<std::pair<double, double>> surface_mm) {
  axes_.x.minimum = axes_.y.minimum = 0;
  axes_.x.maximum = axes_.y.maximum = kTuioUnits;
  axes_.direct = true;
  const auto valid = [](double mm) { return mm > 0.0 && mm <= kTuioMaxSurfaceMm; };
  if (surface_mm && valid(surface_mm->first) && valid(surface_mm->second)) {
    axes_.x.maximum = static_cast<int32_t>(std::lround(surface_mm->first * kTuioUnitsPerMm));
    axes_.y.maximum = static_cast<int32_t>(std::lround(surface_mm->second * kTuioUnitsPerMm));
    axes_.x.resolution = axes_.y.resolution = kTuioUnitsPerMm;
  }
}

std::vector<std::string> TuioDecoder::sources() const {
  std::vector<const Source*> by_order;
  for (const auto& [name, s] : sources_) by_order.push_back(&s);
  std::sort(by_order.begin(), by_order.end(),
            [](const Source* a, const Source* b) { return a->order < b->order; });
  std::vector<std::string> out;
  for (const Source* s : by_order) out.push_back(s->name);
  return out;
}

int32_t TuioDecoder::Scale(double v, int32_t maximum) {
  const double clamped = std::clamp(v, 0.0, 1.0);
  return static_cast<int32_t>(std::lround(clamped * maximum));
}

void TuioDecoder::Bad(const OscMessage& m, const std::string& what) {
  ++stats_.bad_messages;
  std::string cmd = !m.args.empty() && m.args[0].is_string() ? " " + m.args[0].s : "";
  stats_.last_error = m.path + cmd + " (packet byte " + std::to_string(m.byte_offset) + "): " + what;
}

bool TuioDecoder::EvictIdleSource(int64_t time_us, std::vector<TuioFrame>* out) {
  auto idle = sources_.end();
  for (auto it = sources_.begin(); it != sources_.end(); ++it) {
    if (time_us - it->second.last_heard_us < kTuioIdleSourceUs) continue;
    if (idle == sources_.end() || it->second.last_heard_us < idle->second.last_heard_us) idle = it;
  }
  if (idle == sources_.end()) return false;
  Source& s = idle->second;
  if (!s.cursors.empty()) {
    // Its cursors end, in a last frame of its own.
    TuioFrame last;
    last.source = s.name;
    last.fseq = s.last_fseq;
    last.frame.time_us = time_us;
    last.frame.index = s.frames;
    for (const auto& [sid, c] : s.cursors) last.frame.ended.push_back(c.id);
    ++stats_.frames;
    s.last_contacts.clear();
    Merge(&last);
    out->push_back(std::move(last));
  }
  ++stats_.sources_dropped;
  sources_.erase(idle);
  return true;
}

void TuioDecoder::Merge(TuioFrame* frame) {
  TouchFrame& m = frame->merged;
  m.time_us = frame->frame.time_us;
  m.index = merged_frames_++;
  m.began = frame->frame.began;
  m.ended = frame->frame.ended;
  m.contacts.clear();
  for (const auto& [name, s] : sources_) {
    m.contacts.insert(m.contacts.end(), s.last_contacts.begin(), s.last_contacts.end());
  }
  std::sort(m.contacts.begin(), m.contacts.end(),
            [](const TouchContact& a, const TouchContact& b) { return a.id < b.id; });
  m.btn_touch = !m.contacts.empty();
}

TuioDecoder::Source& TuioDecoder::SourceNamed(std::string_view name) {
  auto it = sources_.find(name);
  if (it != sources_.end()) return it->second;
  Source& s = sources_[std::string(name)];
  s.name = std::string(name);
  s.order = next_order_++;
  return s;
}

std::vector<TuioFrame> TuioDecoder::FeedPacket(std::span<const OscMessage> messages,
                                               std::string_view sender, int64_t time_us) {
  ++stats_.packets;
  std::vector<TuioFrame> out;
  // A source message names the source of the rest of its bundle only.
  Source* current = nullptr;
  rejected_ = false;
  for (const OscMessage& m : messages) Feed(m, &current, sender, time_us, &out);
  return out;
}

void TuioDecoder::Feed(const OscMessage& m, Source** current, std::string_view sender,
                       int64_t time_us, std::vector<TuioFrame>* out) {
  ++stats_.messages;
  if (m.path != kCursorProfile) {
    ++stats_.other_messages;
    return;
  }
  if (m.args.empty() || !m.args[0].is_string()) {
    Bad(m, "the first argument must be the command string (source, alive, set or fseq)");
    return;
  }
  const std::string& cmd = m.args[0].s;
  const std::string_view name =
      cmd == "source" && m.args.size() >= 2 && m.args[1].is_string() ? std::string_view(m.args[1].s)
      : *current ? std::string_view((*current)->name)
                 : sender;
  if (!sources_.contains(name) && sources_.size() >= kTuioMaxSources &&
      !EvictIdleSource(time_us, out)) {
    Bad(m, "more than " + std::to_string(kTuioMaxSources) + " TUIO sources heard within " +
               std::to_string(kTuioIdleSourceUs / 1000000) + " s; '" + std::string(name) +
               "' is ignored");
    if (cmd == "source") {
      *current = nullptr;
      rejected_ = true;
    }
    return;
  }
  if (cmd != "source" && rejected_ && !*current) {
    // The rest of a bundle whose source was refused: not the sender's.
    ++stats_.bad_messages;
    return;
  }
  if (cmd == "source") {
    if (m.args.size() < 2 || !m.args[1].is_string()) {
      Bad(m, ArgWhat(m, 1, "name@address", "a string"));
      return;
    }
    *current = &SourceNamed(name);
    (*current)->last_heard_us = time_us;
    return;
  }
  Source& s = SourceNamed(name);
  *current = &s;
  s.last_heard_us = time_us;
  if (cmd == "alive") {
    if (m.args.size() - 1 > kTuioMaxCursors) {
      Bad(m, std::to_string(m.args.size() - 1) + " cursors alive, more than the " +
                 std::to_string(kTuioMaxCursors) + " accepted");
      return;
    }
    std::vector<int32_t> ids;
    for (size_t k = 1; k < m.args.size(); ++k) {
      const OscArg& a = m.args[k];
      if (!a.is_int() || a.i < INT32_MIN || a.i > INT32_MAX) {
        Bad(m, ArgWhat(m, k, "session id", "an int32"));
        return;
      }
      ids.push_back(static_cast<int32_t>(a.i));
    }
    s.alive = std::move(ids);
    return;
  }
  if (cmd == "set") {
    if (m.args.size() < 2 || !m.args[1].is_int() || m.args[1].i < INT32_MIN ||
        m.args[1].i > INT32_MAX) {
      Bad(m, ArgWhat(m, 1, "session id", "an int32"));
      return;
    }
    for (size_t k : {size_t{2}, size_t{3}}) {
      if (k >= m.args.size() || !m.args[k].is_real() || !std::isfinite(m.args[k].d)) {
        Bad(m, k < m.args.size() && m.args[k].is_real()
                   ? "argument " + std::to_string(k + 1) + " (" + (k == 2 ? "x" : "y") +
                         ") is not finite"
                   : ArgWhat(m, k, k == 2 ? "x" : "y", "a float"));
        return;
      }
    }
    if (s.sets.size() >= kTuioMaxCursors && !s.sets.contains(static_cast<int32_t>(m.args[1].i))) {
      Bad(m, "more than " + std::to_string(kTuioMaxCursors) + " cursors set in one frame");
      return;
    }
    // X, Y (velocity) and m (acceleration) are not needed: the gestures
    // differentiate positions themselves.
    s.sets[static_cast<int32_t>(m.args[1].i)] = {Scale(m.args[2].d, axes_.x.maximum),
                                                   Scale(m.args[3].d, axes_.y.maximum)};
    return;
  }
  if (cmd == "fseq") {
    if (m.args.size() < 2 || !m.args[1].is_int() || m.args[1].i < INT32_MIN ||
        m.args[1].i > INT32_MAX) {
      Bad(m, ArgWhat(m, 1, "frame id", "an int32"));
      return;
    }
    if (auto frame = Commit(s, static_cast<int32_t>(m.args[1].i), time_us)) {
      out->push_back(std::move(*frame));
    }
    return;
  }
  ++stats_.other_messages;  // a command of a later profile version
}

std::optional<TuioFrame> TuioDecoder::Commit(Source& s, int32_t fseq, int64_t time_us) {
  std::optional<std::vector<int32_t>> alive = std::move(s.alive);
  std::map<int32_t, std::pair<int32_t, int32_t>> sets = std::move(s.sets);
  s.alive.reset();
  s.sets.clear();
  if (fseq > 0) {
    const int64_t behind = int64_t{s.last_fseq} - fseq;
    if (behind > 0 && behind <= kLateWindow) {
      ++stats_.late_frames;
      return std::nullopt;
    }
    s.last_fseq = fseq;
  }
  TuioFrame out;
  out.source = s.name;
  out.fseq = fseq;
  TouchFrame& f = out.frame;
  f.time_us = time_us;
  f.index = s.frames++;
  if (!alive) {
    // No alive message: nothing lifted; the sets name the cursors, up to
    // kTuioMaxCursors down at once.
    alive.emplace();
    for (const auto& [sid, c] : s.cursors) alive->push_back(sid);
    for (const auto& [sid, p] : sets) {
      if (s.cursors.contains(sid)) continue;
      if (alive->size() >= kTuioMaxCursors) {
        ++stats_.bad_messages;
        stats_.last_error = "/tuio/2Dcur set: source '" + s.name + "' would have more than " +
                            std::to_string(kTuioMaxCursors) + " cursors down; new ones ignored";
        break;
      }
      alive->push_back(sid);
    }
  }
  const std::set<int32_t> alive_set(alive->begin(), alive->end());
  for (auto it = s.cursors.begin(); it != s.cursors.end();) {
    if (!alive_set.contains(it->first)) {
      f.ended.push_back(it->second.id);
      it = s.cursors.erase(it);
    } else {
      ++it;
    }
  }
  std::set<int32_t> listed;
  for (int32_t sid : *alive) {
    auto set = sets.find(sid);
    auto cur = s.cursors.find(sid);
    if (cur == s.cursors.end()) {
      if (set == sets.end()) continue;  // alive, but no position yet
      cur = s.cursors.emplace(sid, Cursor{next_id_++, 0, 0}).first;
      f.began.push_back(cur->second.id);
      ++stats_.contacts;
    }
    if (set != sets.end()) {
      cur->second.x = set->second.first;
      cur->second.y = set->second.second;
    }
    if (!listed.insert(sid).second) continue;  // a session id listed twice
    TouchContact c;
    c.id = cur->second.id;
    c.x = cur->second.x;
    c.y = cur->second.y;
    f.contacts.push_back(c);
  }
  f.btn_touch = !f.contacts.empty();
  s.last_contacts = f.contacts;
  ++stats_.frames;
  stats_.max_concurrent = std::max(stats_.max_concurrent, static_cast<int>(f.contacts.size()));
  Merge(&out);
  return out;
}

}  // namespace pb
