// The One Euro filter: convergence, smoothing, and its latency cost,
// computed (not timed) at the defaults. The measured numbers are printed
// and recorded as test properties; docs/devices/mapping-file.md quotes them.
#include "devices/one_euro_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRateHz = 100.0;  // a typical board's report rate
constexpr double kDt = 1.0 / kRateHz;
constexpr double kStepRad = 2.0 * kPi / 4096;  // one 12-bit encoder count

// The smoothing factor of a first-order low-pass, written out again here
// (independently of the implementation) for the analytic expectations.
double AlphaFor(double cutoff_hz, double dt_s) {
  const double tau = 1.0 / (2.0 * kPi * cutoff_hz);
  return 1.0 / (1.0 + tau / dt_s);
}

// Steady-state lag, seconds, behind a ramp of `v` rad/s (5 s of ramp).
double RampLagS(const OneEuroParams& p, double v) {
  OneEuroFilter f(p);
  double t = 0.0, y = 0.0;
  for (int k = 0; k <= static_cast<int>(5 * kRateHz); ++k) {
    t = k * kDt;
    y = f.Filter(v * t, t);
  }
  return (v * t - y) / v;
}

// Samples after a step of `size` rad until the output reaches 90% of it.
int StepSamplesTo90(const OneEuroParams& p, double size) {
  OneEuroFilter f(p);
  f.Filter(0.0, 0.0);
  for (int k = 1; k < 100000; ++k) {
    if (f.Filter(size, k * kDt) >= 0.9 * size) return k;
  }
  return -1;
}

void Report(const char* key, double value, const char* unit) {
  ::testing::Test::RecordProperty(key, std::to_string(value));
  std::printf("[ measured ] %s = %.4g %s\n", key, value, unit);
}

TEST(OneEuroFilter, TheFirstSamplePassesThrough) {
  OneEuroFilter f;
  EXPECT_EQ(f.Filter(1.25, 10.0), 1.25);
  f.Reset();
  EXPECT_EQ(f.Filter(-3.0, 11.0), -3.0);
}

TEST(OneEuroFilter, ConvergesToAConstantWithoutOvershoot) {
  OneEuroFilter f;
  f.Filter(0.0, 0.0);
  double y = 0.0;
  for (int k = 1; k <= static_cast<int>(3 * kRateHz); ++k) {
    const double prev = y;
    y = f.Filter(1.0, k * kDt);
    ASSERT_LE(y, 1.0) << "a first-order low-pass never overshoots (sample " << k << ")";
    ASSERT_GE(y, prev) << "and approaches monotonically";
  }
  EXPECT_NEAR(y, 1.0, 1e-6) << "within 1e-6 rad 3 s after a 1 rad step";
}

TEST(OneEuroFilter, SmoothsEncoderNoiseAtRest) {
  // A joint held still at 0.3 rad, read by a 12-bit encoder with 0.7 counts
  // of Gaussian noise, quantised to whole counts.
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.7 * kStepRad);
  OneEuroFilter f;
  std::vector<double> in, out;
  for (int k = 0; k < 3000; ++k) {
    const double x = std::round((0.3 + noise(rng)) / kStepRad) * kStepRad;
    const double y = f.Filter(x, k * kDt);
    if (k >= 500) {  // past the start-up
      in.push_back(x);
      out.push_back(y);
    }
  }
  auto variance = [](const std::vector<double>& v) {
    double mean = 0.0, sq = 0.0;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    for (double x : v) sq += (x - mean) * (x - mean);
    return sq / static_cast<double>(v.size());
  };
  const double ratio = variance(out) / variance(in);
  Report("rest_variance_ratio", ratio, "(output / input variance)");
  Report("rest_output_sd_counts", std::sqrt(variance(out)) / kStepRad, "encoder counts");
  // A fixed 1 Hz low-pass at 100 Hz passes alpha / (2 - alpha) of white
  // noise's variance; speed noise may raise the cutoff a little, not much.
  const double alpha = AlphaFor(OneEuroParams{}.min_cutoff_hz, kDt);
  EXPECT_LT(ratio, 2.0 * alpha / (2.0 - alpha));
  EXPECT_LT(ratio, 0.1) << "at least a tenfold variance reduction";
}

TEST(OneEuroFilter, RampLagMatchesTheAdaptedCutoff) {
  const OneEuroParams p;  // the defaults
  for (double v : {0.25, 1.0, 4.0}) {
    const double lag = RampLagS(p, v);
    const double expected = 1.0 / (2.0 * kPi * (p.min_cutoff_hz + p.beta * v));
    EXPECT_NEAR(lag, expected, 0.01 * expected) << "v = " << v << " rad/s";
    char key[64];
    std::snprintf(key, sizeof key, "ramp_lag_ms_at_%.2f_rad_per_s", v);
    Report(key, lag * 1e3, "ms");
  }
  // Without the speed term it is a plain low-pass at min_cutoff_hz.
  OneEuroParams fixed = p;
  fixed.beta = 0.0;
  EXPECT_NEAR(RampLagS(fixed, 1.0), 1.0 / (2.0 * kPi * p.min_cutoff_hz), 1e-3);
}

TEST(OneEuroFilter, StepResponseIsFasterThanTheRestCutoffAlone) {
  const OneEuroParams p;
  OneEuroParams fixed = p;
  fixed.beta = 0.0;
  const double step = 10.0 * kPi / 180.0;
  // A fixed low-pass reaches 90% after ceil(ln 0.1 / ln(1 - alpha)) samples.
  const int fixed_expected = static_cast<int>(
      std::ceil(std::log(0.1) / std::log(1.0 - AlphaFor(p.min_cutoff_hz, kDt))));
  EXPECT_EQ(StepSamplesTo90(fixed, step), fixed_expected);
  const int n10 = StepSamplesTo90(p, step);
  const int n45 = StepSamplesTo90(p, 45.0 * kPi / 180.0);
  Report("step90_ms_10deg", n10 * kDt * 1e3, "ms");
  Report("step90_ms_45deg", n45 * kDt * 1e3, "ms");
  Report("step90_ms_10deg_beta0", fixed_expected * kDt * 1e3, "ms");
  EXPECT_GT(n10, 1);
  EXPECT_LT(n10, fixed_expected) << "the speed term shortens the response";
  EXPECT_LE(n45, n10) << "bigger, faster moves raise the cutoff further";
}

TEST(OneEuroFilter, RepeatedTimesHoldAndEarlierTimesRestart) {
  OneEuroFilter f;
  f.Filter(0.0, 1.0);
  const double y = f.Filter(1.0, 1.01);
  EXPECT_GT(y, 0.0);
  EXPECT_EQ(f.Filter(5.0, 1.01), y) << "same time: the previous output, state unchanged";
  EXPECT_EQ(f.Filter(1.0, 1.02), [&] {
    OneEuroFilter g;
    g.Filter(0.0, 1.0);
    g.Filter(1.0, 1.01);
    return g.Filter(1.0, 1.02);
  }()) << "the repeated sample left no trace";
  EXPECT_EQ(f.Filter(7.0, 0.5), 7.0) << "time went back: a new stream";
}

TEST(OneEuroFilter, ParametersAreValidated) {
  EXPECT_TRUE(ValidateOneEuroParams({}).has_value());
  EXPECT_TRUE(ValidateOneEuroParams({1.0, 0.0, 1.0}).has_value());
  EXPECT_FALSE(ValidateOneEuroParams({0.0, 4.0, 1.0}).has_value());
  EXPECT_FALSE(ValidateOneEuroParams({1.0, -1.0, 1.0}).has_value());
  EXPECT_FALSE(ValidateOneEuroParams({1.0, 4.0, 0.0}).has_value());
  EXPECT_FALSE(ValidateOneEuroParams({std::nan(""), 4.0, 1.0}).has_value());
  EXPECT_FALSE(ValidateOneEuroParams({1.0, INFINITY, 1.0}).has_value());
}

TEST(DofFilterBank, FiltersEachDofOnItsOwnAndResetsOnANewSize) {
  DofFilterBank bank;
  OneEuroFilter a, b;
  for (int k = 0; k < 50; ++k) {
    const double t = k * kDt;
    std::vector<double> angles = {std::sin(t * 3), 0.5 * t};
    const double ea = a.Filter(angles[0], t), eb = b.Filter(angles[1], t);
    bank.Apply(t, angles);
    EXPECT_EQ(angles[0], ea);
    EXPECT_EQ(angles[1], eb);
  }
  std::vector<double> three = {1.0, 2.0, 3.0};
  bank.Apply(1.0, three);
  EXPECT_EQ(three, (std::vector<double>{1.0, 2.0, 3.0})) << "new layout: passes through";
}

}  // namespace
}  // namespace pb
