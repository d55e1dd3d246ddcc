// devices/one_euro_filter.h: the One Euro filter (Casiez, Roussel and Vogel,
// CHI 2012), per DOF.
//
// A first-order low-pass whose cutoff rises with speed: at rest the cutoff
// is min_cutoff_hz and encoder jitter is smoothed away; when the puppet
// moves, the cutoff grows by beta Hz per rad/s of (low-passed) speed, so
// the lag shrinks. Per sample, with dt the time since the previous one:
//   alpha(fc) = 1 / (1 + 1 / (2 pi fc dt))
//   dx  = (x - x_previous) / dt           (raw previous sample, as in the
//                                           reference implementation)
//   dx^ = dx^ + alpha(d_cutoff_hz) (dx - dx^)
//   fc  = min_cutoff_hz + beta |dx^|
//   x^  = x^ + alpha(fc) (x - x^)
// The first sample passes through unchanged (dx^ = 0).
//
// Latency at the defaults (tests/devices/one_euro_filter_test.cc measures
// these at 100 Hz; docs/devices/mapping-file.md lists them): on a ramp of
// v rad/s the output lags by 1 / (2 pi (min_cutoff_hz + beta v)) seconds,
// 32 ms at 1 rad/s; a 10 degree step reaches 90% after about 0.1 s.
//
// Times are explicit (t_s, seconds, from the device's frames); the filter
// never reads a clock. A sample at the same time as the previous one
// returns the previous output and changes nothing; a sample earlier than
// the previous one starts the filter again (a new stream).
//
// Angles are filtered as numbers: an angle that jumps by a turn (a DOF
// folded into [-180, 180) crossing its ends) sweeps back through the range.
// Use multi-turn unwrapping for DOFs that cross it.
//
// Thread safety: values; one thread at a time per filter.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "core/result.h"

namespace pb {

struct OneEuroParams {
  // Cutoff at rest, Hz. Lower: less jitter, more lag when moving slowly.
  double min_cutoff_hz = 1.0;
  // Cutoff increase per unit of speed, Hz per rad/s. Higher: less lag
  // when moving fast. Suits angles in radians moved by hand.
  double beta = 4.0;
  // Cutoff of the speed estimate, Hz.
  double d_cutoff_hz = 1.0;
};

// kInvalidArgument unless both cutoffs are finite and > 0 and beta is
// finite and >= 0.
Result<void> ValidateOneEuroParams(const OneEuroParams& params);

class OneEuroFilter {
 public:
  // Precondition: ValidateOneEuroParams(params) succeeds (asserted).
  explicit OneEuroFilter(OneEuroParams params = {});

  // Filters sample `x` taken at `t_s` and returns the filtered value.
  double Filter(double x, double t_s);

  // Forgets all history; the next sample passes through.
  void Reset();

  const OneEuroParams& params() const { return params_; }

 private:
  OneEuroParams params_;
  bool started_ = false;
  double t_s_ = 0.0;
  double x_raw_ = 0.0;   // previous sample
  double x_hat_ = 0.0;   // previous output
  double dx_hat_ = 0.0;  // filtered speed, units per second
};

// One filter per DOF of a joint frame, all with the same parameters.
class DofFilterBank {
 public:
  explicit DofFilterBank(OneEuroParams params = {});

  // Filters `angles_rad` (one per DOF) in place. A different number of DOFs
  // than last time resets every filter first.
  void Apply(double t_s, std::span<double> angles_rad);
  void Reset();

 private:
  OneEuroParams params_;
  std::vector<OneEuroFilter> filters_;
};

}  // namespace pb
