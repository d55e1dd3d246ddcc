// core/time.h: the injected clock.
//
// Nothing in posebridge reads the system clock directly. Code that paces or
// stamps events takes a Clock&: SteadyClock (devices/steady_clock.h) in
// production, FakeClock in tests and fast replays, where sleeping advances
// time instantly and deterministically.
//
// Thread safety: a Clock is used by one thread (the reader that owns it).
#pragma once

#include <algorithm>

namespace pb {

class Clock {
 public:
  virtual ~Clock() = default;
  // Monotonic seconds since an arbitrary origin.
  virtual double NowS() = 0;
  // Blocks until NowS() >= t_s (returns at once if it already is).
  virtual void SleepUntilS(double t_s) = 0;
};

// Time moves only when told to; SleepUntilS jumps to the requested time.
class FakeClock final : public Clock {
 public:
  explicit FakeClock(double start_s = 0.0) : now_s_(start_s) {}
  double NowS() override { return now_s_; }
  void SleepUntilS(double t_s) override { now_s_ = std::max(now_s_, t_s); }
  void AdvanceS(double dt_s) { now_s_ += dt_s; }

 private:
  double now_s_;
};

}  // namespace pb
