#include "devices/one_euro_filter.h"

#include <cassert>
#include <cmath>
#include <numbers>

namespace pb {
namespace {

// Smoothing factor of a first-order low-pass with cutoff `fc_hz` sampled
// `dt_s` apart: alpha = 1 / (1 + tau / dt), tau = 1 / (2 pi fc).
double Alpha(double fc_hz, double dt_s) {
  const double tau_s = 1.0 / (2.0 * std::numbers::pi * fc_hz);
  return 1.0 / (1.0 + tau_s / dt_s);
}

}  // namespace

Result<void> ValidateOneEuroParams(const OneEuroParams& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(p.min_cutoff_hz)) {
    return Fail(ErrorCode::kInvalidArgument, "One Euro min_cutoff_hz must be > 0");
  }
  if (!positive(p.d_cutoff_hz)) {
    return Fail(ErrorCode::kInvalidArgument, "One Euro d_cutoff_hz must be > 0");
  }
  if (!std::isfinite(p.beta) || p.beta < 0.0) {
    return Fail(ErrorCode::kInvalidArgument, "One Euro beta must be >= 0");
  }
  return {};
}

OneEuroFilter::OneEuroFilter(OneEuroParams params) : params_(params) {
  assert(ValidateOneEuroParams(params_).has_value());
}

void OneEuroFilter::Reset() { started_ = false; }

double OneEuroFilter::Filter(double x, double t_s) {
  if (started_ && t_s == t_s_) return x_hat_;
  if (!started_ || t_s < t_s_) {
    started_ = true;
    t_s_ = t_s;
    x_raw_ = x_hat_ = x;
    dx_hat_ = 0.0;
    return x;
  }
  const double dt_s = t_s - t_s_;
  const double dx = (x - x_raw_) / dt_s;
  dx_hat_ += Alpha(params_.d_cutoff_hz, dt_s) * (dx - dx_hat_);
  const double cutoff_hz = params_.min_cutoff_hz + params_.beta * std::abs(dx_hat_);
  x_hat_ += Alpha(cutoff_hz, dt_s) * (x - x_hat_);
  x_raw_ = x;
  t_s_ = t_s;
  return x_hat_;
}

DofFilterBank::DofFilterBank(OneEuroParams params) : params_(params) {
  assert(ValidateOneEuroParams(params_).has_value());
}

void DofFilterBank::Apply(double t_s, std::span<double> angles_rad) {
  if (filters_.size() != angles_rad.size()) {
    filters_.assign(angles_rad.size(), OneEuroFilter(params_));
  }
  for (size_t i = 0; i < angles_rad.size(); ++i) {
    angles_rad[i] = filters_[i].Filter(angles_rad[i], t_s);
  }
}

void DofFilterBank::Reset() {
  for (OneEuroFilter& f : filters_) f.Reset();
}

}  // namespace pb
