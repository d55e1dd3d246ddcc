#include "protocols/evdev/mt_frame_assembler.h"

#include <linux/input.h>

#include <algorithm>
#include <tuple>

namespace pb {
namespace {

// More slots than any real panel has (the widest in our recordings has 10);
// a description claiming more is clamped, and events for the rest counted as
// bad slots.
constexpr int kMaxSlots = 256;

double Norm(const EvdevAbsInfo& a, int32_t v) {
  return a.maximum > a.minimum ? (double(v) - a.minimum) / (double(a.maximum) - a.minimum) : 0.0;
}

}  // namespace

double TouchAxes::XNorm(int32_t v) const { return Norm(x, v); }
double TouchAxes::YNorm(int32_t v) const { return Norm(y, v); }

MtFrameAssembler::MtFrameAssembler(const EvdevDeviceInfo& device) {
  const EvdevAbsInfo* mx = device.Abs(ABS_MT_POSITION_X);
  const EvdevAbsInfo* my = device.Abs(ABS_MT_POSITION_Y);
  multitouch_ = mx != nullptr && my != nullptr;
  if (multitouch_) {
    axes_.x = *mx;
    axes_.y = *my;
  } else if (device.Abs(ABS_X) && device.Abs(ABS_Y)) {
    axes_.x = *device.Abs(ABS_X);
    axes_.y = *device.Abs(ABS_Y);
  }
  axes_.direct = device.HasProperty(INPUT_PROP_DIRECT);
  if (const EvdevAbsInfo* slot = device.Abs(ABS_MT_SLOT); slot && multitouch_) {
    protocol_b_ = true;
    const int64_t n = std::clamp<int64_t>(int64_t{slot->maximum} + 1, 1, kMaxSlots);
    slots_.resize(static_cast<size_t>(n));
    slot_ids_.assign(static_cast<size_t>(n), -1);
    current_slot_ = std::clamp(slot->value, 0, static_cast<int>(n) - 1);
  }
}

void MtFrameAssembler::SetValue(Values* v, uint16_t code, int32_t value) {
  switch (code) {
    case ABS_MT_POSITION_X: v->x = value; break;
    case ABS_MT_POSITION_Y: v->y = value; break;
    case ABS_MT_PRESSURE: v->pressure = value; break;
    case ABS_MT_TOUCH_MAJOR: v->touch_major = value; break;
    case ABS_MT_TOUCH_MINOR: v->touch_minor = value; break;
    case ABS_MT_ORIENTATION: v->orientation = value; break;
    case ABS_MT_TOOL_TYPE: v->tool = value; break;
    case ABS_MT_TRACKING_ID: v->tracking_id = value < 0 ? -1 : value; break;
    default: return;  // distance, blob id, ...: not used
  }
  v->any = true;
}

void MtFrameAssembler::SyncedByBackend() {
  ++stats_.syn_dropped;
  dropping_ = false;
  resynced_ = true;
  pending_ = Values{};
  reported_.clear();
}

std::optional<TouchFrame> MtFrameAssembler::Feed(const EvdevEvent& e) {
  ++stats_.events;
  if (dropping_) {
    ++stats_.events_dropped;
    if (e.type == EV_SYN && e.code == SYN_REPORT) {
      dropping_ = false;
      resynced_ = true;
    }
    return std::nullopt;
  }
  switch (e.type) {
    case EV_SYN:
      if (e.code == SYN_REPORT) return Commit(e.time_us);
      if (e.code == SYN_MT_REPORT && !protocol_b_) {
        if (pending_.any) reported_.push_back(pending_);
        pending_ = Values{};
      } else if (e.code == SYN_DROPPED) {
        ++stats_.syn_dropped;
        dropping_ = true;
        pending_ = Values{};
        reported_.clear();
      }
      return std::nullopt;
    case EV_KEY:
      if (e.code == BTN_TOUCH) {
        btn_touch_ = e.value != 0;
      } else {
        static constexpr std::pair<uint16_t, int> kTools[] = {
            {BTN_TOOL_FINGER, 1}, {BTN_TOOL_DOUBLETAP, 2}, {BTN_TOOL_TRIPLETAP, 3},
            {BTN_TOOL_QUADTAP, 4}, {BTN_TOOL_QUINTTAP, 5}};
        for (auto [code, n] : kTools) {
          if (e.code != code) continue;
          if (e.value != 0) {
            tool_fingers_ = n;
          } else if (tool_fingers_ == n) {
            tool_fingers_ = 0;
          }
        }
      }
      return std::nullopt;
    case EV_ABS:
      if (!multitouch_ || e.code < ABS_MT_SLOT) return std::nullopt;  // ABS_X etc.
      if (!protocol_b_) {
        SetValue(&pending_, e.code, e.value);
        return std::nullopt;
      }
      if (e.code == ABS_MT_SLOT) {
        if (e.value < 0 || e.value >= slots()) {
          ++stats_.bad_slots;
          current_slot_ = -1;  // ignore this slot's values until the next ABS_MT_SLOT
        } else {
          current_slot_ = e.value;
        }
        return std::nullopt;
      }
      if (current_slot_ >= 0) {
        Values& v = slots_[static_cast<size_t>(current_slot_)];
        const int64_t before = v.tracking_id;
        SetValue(&v, e.code, e.value);
        if (e.code == ABS_MT_TRACKING_ID && v.tracking_id != before) {
          // A lift, or a new contact replacing the old one in this slot.
          slot_ids_[static_cast<size_t>(current_slot_)] = -1;
          v.palm_counted = false;
        }
      }
      return std::nullopt;
    default:
      return std::nullopt;
  }
}

TouchContact MtFrameAssembler::ContactFrom(const Values& v, int64_t id, int slot) {
  TouchContact c;
  c.id = id;
  c.slot = slot;
  c.x = v.x;
  c.y = v.y;
  c.pressure = v.pressure;
  c.touch_major = v.touch_major;
  c.touch_minor = v.touch_minor;
  c.orientation = v.orientation;
  return c;
}

std::vector<TouchContact> MtFrameAssembler::MatchProtocolA() {
  std::vector<TouchContact> now;
  std::vector<int64_t> tracking;
  for (const Values& v : reported_) {
    if (v.tool == MT_TOOL_PALM) {
      ++stats_.palms;
      continue;
    }
    now.push_back(ContactFrom(v, -1, -1));
    tracking.push_back(v.tracking_id);
  }
  // Devices that send ABS_MT_TRACKING_ID with protocol A name their contacts.
  const bool tracked = !now.empty() && std::all_of(tracking.begin(), tracking.end(),
                                                   [](int64_t t) { return t >= 0; });
  if (tracked) {
    std::vector<std::pair<int64_t, int64_t>> next;
    for (size_t i = 0; i < now.size(); ++i) {
      for (const auto& [t, id] : a_tracking_) {
        if (t == tracking[i]) now[i].id = id;
      }
      if (now[i].id < 0) now[i].id = next_id_++;
      next.emplace_back(tracking[i], now[i].id);
    }
    a_tracking_ = std::move(next);
    reported_.clear();
    pending_ = Values{};
    return now;
  }
  a_tracking_.clear();
  // Nearest pairs first: each previous contact continues as at most one
  // current contact (the kernel's input_mt_assign_slots does the same job
  // with an optimal assignment; for the few fingers of a screen the greedy
  // nearest-first order gives the same pairs unless fingers cross).
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t i = 0; i < now.size(); ++i) {
    for (size_t j = 0; j < last_contacts_.size(); ++j) {
      const double dx = double(now[i].x) - last_contacts_[j].x;
      const double dy = double(now[i].y) - last_contacts_[j].y;
      pairs.emplace_back(dx * dx + dy * dy, i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> used(last_contacts_.size(), false);
  for (const auto& [d2, i, j] : pairs) {
    if (now[i].id >= 0 || used[j]) continue;
    now[i].id = last_contacts_[j].id;
    used[j] = true;
  }
  for (TouchContact& c : now) {
    if (c.id < 0) c.id = next_id_++;
  }
  reported_.clear();
  pending_ = Values{};
  return now;
}

TouchFrame MtFrameAssembler::Commit(int64_t time_us) {
  TouchFrame f;
  f.time_us = time_us;
  f.index = stats_.frames++;
  f.btn_touch = btn_touch_;
  f.tool_fingers = tool_fingers_;
  f.resynced = resynced_;
  resynced_ = false;
  if (protocol_b_) {
    for (size_t s = 0; s < slots_.size(); ++s) {
      Values& v = slots_[s];
      const bool down = v.tracking_id >= 0;
      if (down && v.tool == MT_TOOL_PALM) {
        if (!v.palm_counted) ++stats_.palms;
        v.palm_counted = true;
        slot_ids_[s] = -1;
        continue;
      }
      if (!down) {
        slot_ids_[s] = -1;
        continue;
      }
      if (slot_ids_[s] < 0) slot_ids_[s] = next_id_++;
      f.contacts.push_back(ContactFrom(v, slot_ids_[s], static_cast<int>(s)));
    }
  } else if (multitouch_) {
    f.contacts = MatchProtocolA();
  }
  for (const TouchContact& c : f.contacts) {
    const bool old = std::any_of(last_contacts_.begin(), last_contacts_.end(),
                                 [&](const TouchContact& l) { return l.id == c.id; });
    if (!old) f.began.push_back(c.id);
  }
  for (const TouchContact& l : last_contacts_) {
    const bool still = std::any_of(f.contacts.begin(), f.contacts.end(),
                                   [&](const TouchContact& c) { return c.id == l.id; });
    if (!still) f.ended.push_back(l.id);
  }
  stats_.contacts += static_cast<int64_t>(f.began.size());
  stats_.max_concurrent = std::max(stats_.max_concurrent, static_cast<int>(f.contacts.size()));
  last_contacts_ = f.contacts;
  return f;
}

}  // namespace pb
