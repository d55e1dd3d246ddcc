// devices/steady_clock.h: the real monotonic clock (std::chrono::steady_clock).
#pragma once

#include <chrono>
#include <thread>

#include "core/time.h"

namespace pb {

class SteadyClock final : public Clock {
 public:
  double NowS() override {
    return std::chrono::duration<double>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  void SleepUntilS(double t_s) override {
    const double dt = t_s - NowS();
    if (dt > 0) std::this_thread::sleep_for(std::chrono::duration<double>(dt));
  }
};

}  // namespace pb
