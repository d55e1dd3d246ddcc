// bench/kinematics_bench.cc: posebridge's IK solvers beside Orocos KDL, and
// the key-pose interpolators over an hour of 60 fps sampling.
//
//   pb_kinematics_bench [--targets=N] [--repeats=R] [--seed=S]
//                       [--sampling-seconds=S] [--markdown=FILE] [--no-gbench]
//                       [--benchmark_...]
// (--sampling-seconds shortens the hour, e.g. for a smoke run under ASan.)
//
// 1. Builds the bench arm twice (bench/bench_arm.h, bench/kdl_arm.h) and
//    aborts unless posebridge FK and KDL FK agree to 1e-12 on random joint
//    vectors.
// 2. Draws N (default 10,000) position targets: FK of random joint vectors
//    inside the joint limits (uniform in the revolute boxes, kept when the
//    pose is within every JointLimit).
// 3. Solves every target from the rest pose with each solver MakeIkSolver
//    knows ("ccd", "fabrik", "dls", "analytic"; those it does not know, or
//    that reject the arm, are skipped with a note) and with KDL's LMA and
//    NR_JL, timing each solve alone with steady_clock (R passes, default 3;
//    a target's fastest counts). Each solution is checked by posebridge FK
//    (error to the target) and by the JointLimits.
// 4. Samples a 60 fps hour (216,000 poses) of a 20-joint key-pose track with
//    each interpolator of core/animation/interpolation.h (SLERP alone where
//    that header does not exist yet), through KeyPoseTrack::Sample and
//    through PoseSampler.
// 5. Runs the same cases as Google Benchmark benchmarks (unless
//    --no-gbench), and writes the Markdown tables to FILE (or stdout).
#include <benchmark/benchmark.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "bench/bench_arm.h"
#include "bench/kdl_arm.h"
#include "bench/report.h"
#include "bench/stats.h"
#include "core/animation/key_pose_track.h"
#include "core/animation/pose.h"
#include "core/kinematics/joint_limits.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#if PB_BENCH_HAVE_IK_SOLVERS
#include "core/kinematics/ik_solver.h"
#endif
#if __has_include("core/animation/interpolation.h")
#include "core/animation/interpolation.h"
#define PB_BENCH_HAVE_INTERPOLATION_H 1
#else
#define PB_BENCH_HAVE_INTERPOLATION_H 0
#endif

namespace pb::bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kSuccessError_m = 1e-4;  // the 0.1 mm
constexpr double kSameKinematicsTolerance = 1e-12;
constexpr double kFps = 60.0;
constexpr int kInterpolationJoints = 20;
constexpr double kKeySpacing_s = 1.0;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// A Google Benchmark name for a table name: "KDL LMA" -> "kdl_lma".
std::string BenchmarkId(std::string_view name) {
  std::string id;
  for (const char c : name) {
    id += c == ' ' ? '_' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return id;
}

// ---------------------------------------------------------------------------
// Command line

struct Options {
  int targets = 10000;
  int repeats = 3;  // timing passes per target (the fastest counts)
  double sampling_s = 3600.0;  // the sampled track's length: an hour
  uint64_t seed = 1;
  std::string markdown;  // empty: stdout
  bool gbench = true;
};

bool ParseOptions(int argc, char** argv, Options* options) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value = [&](std::string_view flag) -> std::optional<std::string> {
      if (arg.substr(0, flag.size()) == flag && arg.size() > flag.size() &&
          arg[flag.size()] == '=') {
        return std::string(arg.substr(flag.size() + 1));
      }
      return std::nullopt;
    };
    if (auto v = value("--targets")) {
      options->targets = std::atoi(v->c_str());
      if (options->targets < 1) {
        std::cerr << "pb_kinematics_bench: --targets needs a positive count\n";
        return false;
      }
    } else if (auto r = value("--repeats")) {
      options->repeats = std::atoi(r->c_str());
      if (options->repeats < 1) {
        std::cerr << "pb_kinematics_bench: --repeats needs a positive count\n";
        return false;
      }
    } else if (auto d = value("--sampling-seconds")) {
      options->sampling_s = std::atof(d->c_str());
      if (!(options->sampling_s >= kKeySpacing_s)) {
        std::cerr << "pb_kinematics_bench: --sampling-seconds needs at least "
                  << kKeySpacing_s << "\n";
        return false;
      }
    } else if (auto s = value("--seed")) {
      options->seed = std::strtoull(s->c_str(), nullptr, 10);
    } else if (auto m = value("--markdown")) {
      options->markdown = *m;
    } else if (arg == "--no-gbench") {
      options->gbench = false;
    } else {
      std::cerr << "pb_kinematics_bench: unknown argument '" << arg << "'\n";
      return false;
    }
  }
  return true;
}

// ---------------------------------------------------------------------------
// Targets

struct ArmTarget {
  ArmJoints q{};                   // the joint vector it came from
  Vec3 position_m = Vec3::Zero();  // model space, by posebridge FK
};

std::vector<ArmTarget> DrawTargets(const BenchArm& arm, int count, uint64_t seed,
                                   int64_t* drawn) {
  std::mt19937_64 rng(seed);
  std::vector<Transform> models(static_cast<size_t>(arm.skeleton.num_joints()));
  std::vector<ArmTarget> targets;
  targets.reserve(static_cast<size_t>(count));
  *drawn = 0;
  while (targets.size() < static_cast<size_t>(count)) {
    ArmTarget t;
    for (size_t i = 0; i < kArmDofs; ++i) {
      t.q[i] = std::uniform_real_distribution<double>(arm.min_rad[i], arm.max_rad[i])(rng);
    }
    ++*drawn;
    const Pose pose = ArmPose(arm, t.q);
    if (!ArmWithinLimits(arm, pose)) continue;
    t.position_m = ArmEffector(arm, pose, models);
    targets.push_back(t);
  }
  return targets;
}

// ---------------------------------------------------------------------------
// Solvers under test

// One IK solver set up for the bench arm. Run() is what gets timed: only
// the solve itself. Solution() converts the last solve into a Pose.
class Contender {
 public:
  virtual ~Contender() = default;
  virtual const std::string& name() const = 0;
  virtual void Run(const Vec3& target_m) = 0;
  virtual Pose Solution() const = 0;
  // False when the last Run() returned an error instead of a pose.
  virtual bool HasSolution() const { return true; }
  // How the solver itself judged the last Run() (e.g. "converged").
  virtual std::string Outcome() const = 0;
};

#if PB_BENCH_HAVE_IK_SOLVERS
class PbContender : public Contender {
 public:
  PbContender(std::string name, std::unique_ptr<IkSolver> solver, const BenchArm& arm)
      : name_(std::move(name)),
        solver_(std::move(solver)),
        arm_(arm),
        start_(Pose::Rest(arm.skeleton)) {
    target_.chain = arm.chain->name;
  }
  const std::string& name() const override { return name_; }
  void Run(const Vec3& target_m) override {
    target_.position_m = target_m;
    last_ = solver_->Solve(arm_.skeleton, start_, std::span<const IkTarget>(&target_, 1),
                           options_);
  }
  Pose Solution() const override { return last_ ? last_->pose : start_; }
  bool HasSolution() const override { return last_.has_value(); }
  std::string Outcome() const override {
    if (!last_) return "error (" + std::string(ErrorCodeName(last_.error().code)) + ")";
    return last_->converged ? "converged" : "not converged";
  }
  std::string LastError() const { return last_ ? std::string() : last_.error().ToString(); }

 private:
  std::string name_;
  std::unique_ptr<IkSolver> solver_;
  const BenchArm& arm_;
  Pose start_;
  IkTarget target_;
  IkOptions options_;  // defaults: 100 iterations, 1e-5 m, limits respected
  Result<IkResult> last_ = Fail(ErrorCode::kNotFound, "not run yet");
};
#endif

class KdlContender : public Contender {
 public:
  enum class Kind { kLma, kNrJl };
  KdlContender(Kind kind, const BenchArm& arm, KdlArm& kdl)
      : name_(kind == Kind::kLma ? "KDL LMA" : "KDL NR_JL"),
        kind_(kind),
        arm_(arm),
        kdl_(kdl),
        q_init_(kArmDofs),
        q_out_(kArmDofs) {}
  const std::string& name() const override { return name_; }
  void Run(const Vec3& target_m) override {
    const KDL::Frame target(KDL::Vector(target_m.x(), target_m.y(), target_m.z()));
    last_rc_ = kind_ == Kind::kLma ? kdl_.SolveLma(q_init_, target, &q_out_)
                                   : kdl_.SolveNrJl(q_init_, target, &q_out_);
  }
  Pose Solution() const override { return ArmPose(arm_, FromKdl(q_out_)); }
  std::string Outcome() const override {
    return kind_ == Kind::kLma ? kdl_.LmaError(last_rc_) : kdl_.NrJlError(last_rc_);
  }

 private:
  std::string name_;
  Kind kind_;
  const BenchArm& arm_;
  KdlArm& kdl_;
  KDL::JntArray q_init_;  // the rest pose: all zeros
  KDL::JntArray q_out_;
  int last_rc_ = 0;
};

struct IkRow {
  std::string name;
  TimeSummary time;
  int64_t solves = 0;
  int64_t successes = 0;      // posebridge-FK error < 0.1 mm
  int64_t within_limits = 0;  // every joint within its JointLimit
  std::map<std::string, int64_t> outcomes;  // Contender::Outcome() counts
  double max_success_error_m = 0.0;
  std::optional<GbenchTimes> gbench;  // per solve
};

// Solves every target `repeats` times, in passes over all targets. A
// target's time is its fastest pass, so that a solve the scheduler
// preempted on a busy machine does not count; the checks use the first pass
// (the solvers are deterministic).
IkRow Measure(Contender& c, const BenchArm& arm, const std::vector<ArmTarget>& targets,
              int repeats) {
  IkRow row;
  row.name = c.name();
  std::vector<double> times(targets.size(), std::numeric_limits<double>::infinity());
  std::vector<Transform> models(static_cast<size_t>(arm.skeleton.num_joints()));
  for (int pass = 0; pass < repeats; ++pass) {
    for (size_t i = 0; i < targets.size(); ++i) {
      const Vec3& target_m = targets[i].position_m;
      const Clock::time_point t0 = Clock::now();
      c.Run(target_m);
      const Clock::time_point t1 = Clock::now();
      times[i] = std::min(times[i], Seconds(t1 - t0));
      if (pass != 0) continue;
      ++row.solves;
      ++row.outcomes[c.Outcome()];
      if (!c.HasSolution()) continue;
      const Pose pose = c.Solution();
      const double error_m = (ArmEffector(arm, pose, models) - target_m).norm();
      if (error_m < kSuccessError_m) {
        ++row.successes;
        row.max_success_error_m = std::max(row.max_success_error_m, error_m);
      }
      if (ArmWithinLimits(arm, pose)) ++row.within_limits;
    }
  }
  row.time = Summarize(std::move(times));
  return row;
}

// ---------------------------------------------------------------------------
// Interpolation

RawJoint* FindRaw(std::vector<RawJoint>& joints, std::string_view name) {
  for (RawJoint& j : joints) {
    if (j.name == name) return &j;
    if (RawJoint* found = FindRaw(j.children, name)) return found;
  }
  return nullptr;
}

void AddLeaf(RawSkeleton* raw, std::string_view parent, std::string name, const Vec3& at_m) {
  RawJoint* p = FindRaw(raw->roots, parent);
  if (p == nullptr) std::abort();
  RawJoint leaf;
  leaf.name = std::move(name);
  leaf.rest_local.translation_m = at_m;
  p->children.push_back(std::move(leaf));
}

// The default humanoid (17 joints) plus three H-Anim leaves: 20 joints.
Skeleton TwentyJointSkeleton() {
  RawSkeleton raw = DefaultHumanoidRaw();
  AddLeaf(&raw, "l_ankle", "l_midtarsal", Vec3(0.0, -0.05, 0.10));
  AddLeaf(&raw, "r_ankle", "r_midtarsal", Vec3(0.0, -0.05, 0.10));
  AddLeaf(&raw, "head", "skull_tip", Vec3(0.0, 0.12, 0.0));
  Result<Skeleton> built = BuildSkeleton(raw);
  if (!built || built->num_joints() != kInterpolationJoints) std::abort();
  return std::move(built).value();
}

Quat RandomRotation(std::mt19937_64& rng) {
  // Shoemake's uniform unit quaternion.
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double u1 = u(rng), u2 = 2.0 * std::numbers::pi * u(rng),
               u3 = 2.0 * std::numbers::pi * u(rng);
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return QuatFromWxyz(b * std::cos(u3), a * std::sin(u2), a * std::cos(u2), b * std::sin(u3));
}

// `duration_s` of key poses, one every kKeySpacing_s, each joint a random
// rotation clamped to its limit.
KeyPoseTrack HourTrack(const Skeleton& skeleton, uint64_t seed, double duration_s) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> offset(-0.2, 0.2);
  KeyPoseTrack track;
  const auto keys = static_cast<int64_t>(std::ceil(duration_s / kKeySpacing_s));
  for (int64_t k = 0; k <= keys; ++k) {
    KeyPose key;
    key.time_s = static_cast<double>(k) * kKeySpacing_s;
    key.frame = static_cast<int64_t>(std::llround(key.time_s * kFps));
    key.pose = Pose::Rest(skeleton);
    for (size_t j = 0; j < key.pose.local_rotations.size(); ++j) {
      key.pose.local_rotations[j] =
          ClampToLimit(skeleton.limits()[j], RandomRotation(rng)).normalized();
    }
    key.pose.root_translation_m += Vec3(offset(rng), 0.0, offset(rng));
    if (!track.Insert(skeleton, std::move(key))) std::abort();
  }
  return track;
}

// The interpolators to measure and their names: those of interpolation.h
// once it exists, SLERP alone before.
#if PB_BENCH_HAVE_INTERPOLATION_H
std::span<const Interpolation> Interpolations() { return kAllInterpolations; }
std::string Label(Interpolation interpolation) {
  return std::string(InterpolationName(interpolation));
}
#else
std::span<const Interpolation> Interpolations() {
  static constexpr Interpolation kSlerpOnly[] = {Interpolation::kSlerp};
  return kSlerpOnly;
}
std::string Label(Interpolation) { return "slerp"; }
#endif

// How the frames are sampled: one KeyPoseTrack::Sample() call per frame (each
// independent, returning a fresh Pose), or one PoseSampler streaming into a
// reused Pose (interpolation.h, once it exists).
enum class SampleApi { kTrackSample, kPoseSampler };

std::vector<SampleApi> SampleApis() {
#if PB_BENCH_HAVE_INTERPOLATION_H
  return {SampleApi::kTrackSample, SampleApi::kPoseSampler};
#else
  return {SampleApi::kTrackSample};
#endif
}

std::string ApiLabel(SampleApi api) {
  return api == SampleApi::kTrackSample ? "KeyPoseTrack::Sample" : "PoseSampler";
}

struct SampleRow {
  std::string name;  // the interpolator
  Interpolation interpolation = Interpolation::kSlerp;
  SampleApi api = SampleApi::kTrackSample;
  int64_t poses = 0;
  double all_s = 0.0;  // one pass over all the frames, not timed per pose
  TimeSummary per_pose;
  std::optional<GbenchTimes> gbench;  // per pass over all the frames
};

// The frames of `track` at 60 fps, from 0 to its last key (exclusive).
int64_t Frames(const KeyPoseTrack& track) {
  return static_cast<int64_t>(std::llround(track.keys().back().time_s * kFps));
}

// Samples every frame of `track` at 60 fps, timing each pose into `per_pose_s` unless it
// is null; returns a checksum so that nothing is optimized out.
double SampleHour(const Skeleton& skeleton, const KeyPoseTrack& track,
                  Interpolation interpolation, SampleApi api, std::vector<double>* per_pose_s) {
  const int64_t frames = Frames(track);
  double sum = 0.0;
  const auto run = [&](auto&& sample) {
    for (int64_t f = 0; f < frames; ++f) {
      const double t = static_cast<double>(f) / kFps;
      Clock::time_point t0;
      if (per_pose_s != nullptr) t0 = Clock::now();
      const Pose& pose = sample(t);
      if (per_pose_s != nullptr) per_pose_s->push_back(Seconds(Clock::now() - t0));
      sum += pose.local_rotations.back().w();
    }
  };
  if (api == SampleApi::kTrackSample) {
    Result<Pose> pose;
    run([&](double t) -> const Pose& {
      pose = track.Sample(skeleton, t, interpolation);
      return *pose;
    });
  } else {
#if PB_BENCH_HAVE_INTERPOLATION_H
    Result<PoseSampler> sampler = PoseSampler::Create(skeleton, track, interpolation);
    if (!sampler) std::abort();
    Pose pose;
    run([&](double t) -> const Pose& {
      if (!sampler->Sample(t, &pose)) std::abort();
      return pose;
    });
#else
    std::abort();
#endif
  }
  return sum;
}

SampleRow MeasureSampling(const Skeleton& skeleton, const KeyPoseTrack& track,
                          Interpolation interpolation, SampleApi api) {
  SampleRow row;
  row.name = Label(interpolation);
  row.interpolation = interpolation;
  row.api = api;
  row.poses = Frames(track);
  const Clock::time_point t0 = Clock::now();
  benchmark::DoNotOptimize(SampleHour(skeleton, track, interpolation, api, nullptr));
  row.all_s = Seconds(Clock::now() - t0);
  std::vector<double> per_pose;
  per_pose.reserve(static_cast<size_t>(row.poses));
  benchmark::DoNotOptimize(SampleHour(skeleton, track, interpolation, api, &per_pose));
  row.per_pose = Summarize(std::move(per_pose));
  return row;
}

// ---------------------------------------------------------------------------
// Google Benchmark

std::string SampleBenchmarkId(const SampleRow& row) {
  return "sample_hour/" + BenchmarkId(row.name) +
         (row.api == SampleApi::kTrackSample ? "/track_sample" : "/pose_sampler");
}

// ---------------------------------------------------------------------------
// Report

std::string Percent(int64_t part, int64_t whole) {
  return whole == 0 ? "n/a"
                    : Fixed(100.0 * static_cast<double>(part) / static_cast<double>(whole), 2) + " %";
}

struct Report {
  std::string cpu, load_before, load_after;
  int64_t targets = 0, drawn = 0;
  uint64_t seed = 0;
  int repeats = 1;
  std::vector<IkRow> ik;
  std::vector<std::string> skipped;
  std::vector<SampleRow> sampling;
  int64_t keys = 0;
};

const IkRow* Find(const Report& r, std::string_view name) {
  for (const IkRow& row : r.ik) {
    if (row.name == name) return &row;
  }
  return nullptr;
}

double Ratio(int64_t part, int64_t whole) {
  return whole == 0 ? 0.0 : static_cast<double>(part) / static_cast<double>(whole);
}

void WriteMarkdown(const Report& r, std::ostream& out) {
  out << "Machine: " << r.cpu << ", " << std::thread::hardware_concurrency()
      << " hardware threads (nproc); load average (1 / 5 / 15 min) " << r.load_before
      << " before and " << r.load_after << " after the run. Build: " PB_BENCH_BUILD_INFO
      << ", Orocos KDL " PB_BENCH_KDL_VERSION ".\n\n";

  out << "### IK: the 7-DOF bench arm, " << WithThousands(r.targets)
      << " position targets, each solved from the rest pose\n\n"
      << "Targets: FK of random joint vectors inside the joint limits (seed " << r.seed << ", "
      << WithThousands(r.drawn) << " vectors drawn in the revolute boxes, "
      << WithThousands(r.targets) << " kept inside the JointLimits). Times: each solve timed "
      << "alone, " << r.repeats << " passes over the targets, a target's fastest pass counts. "
      << "Success: posebridge-FK error < 0.1 mm. Within limits: every joint within its "
      << "JointLimit (1e-9 rad).\n\n";
  const IkRow* lma = Find(r, "KDL LMA");
  out << "| solver | median (µs) | p99 (µs) | success | within limits | "
         "speed-up vs KDL LMA (median) | Google Benchmark mean, real / CPU (µs) |\n"
      << "|---|---:|---:|---:|---:|---:|---:|\n";
  for (const IkRow& row : r.ik) {
    out << "| " << row.name << " | " << Fixed(row.time.median_s * 1e6, 2) << " | "
        << Fixed(row.time.p99_s * 1e6, 2) << " | " << Percent(row.successes, row.solves)
        << " | " << Percent(row.within_limits, row.solves) << " | "
        << (lma != nullptr && row.time.median_s > 0.0
                ? Fixed(lma->time.median_s / row.time.median_s, 1) + "×"
                : std::string("n/a"))
        << " | "
        << (row.gbench ? Fixed(row.gbench->real_ns * 1e-3, 2) + " / " +
                             Fixed(row.gbench->cpu_ns * 1e-3, 2)
                       : std::string("—"))
        << " |\n";
  }
  out << "\n";
  for (const IkRow& row : r.ik) {
    out << "- " << row.name << ", as the solver reports it:";
    const char* separator = " ";
    for (const auto& [outcome, count] : row.outcomes) {
      out << separator << outcome << " " << WithThousands(count);
      separator = ", ";
    }
    out << ".\n";
  }
  for (const std::string& s : r.skipped) out << "- Skipped: " << s << "\n";

  // The acceptance targets.
  out << "\nIssue targets:\n\n";
  const IkRow* analytic = Find(r, "analytic");
  const auto verdict = [](bool met) { return met ? "met" : "**not met**"; };
  if (analytic == nullptr) {
    out << "- analytic: not measured (the solver is not available).\n";
  } else {
    const double speedup =
        lma != nullptr && analytic->time.median_s > 0 ? lma->time.median_s / analytic->time.median_s
                                                     : 0.0;
    const double success = Ratio(analytic->successes, analytic->solves);
    const double within = Ratio(analytic->within_limits, analytic->solves);
    out << "- analytic at least 20× faster than KDL LMA at median: " << Fixed(speedup, 1) + "×"
        << ", " << verdict(speedup >= 20.0) << ".\n"
        << "- analytic succeeds on at least 99.9 %: " << Percent(analytic->successes, analytic->solves)
        << ", " << verdict(success >= 0.999) << ".\n"
        << "- analytic 100 % within limits: " << Percent(analytic->within_limits, analytic->solves)
        << ", " << verdict(within >= 1.0) << ".\n";
  }
  for (const char* name : {"ccd", "fabrik"}) {
    const IkRow* row = Find(r, name);
    if (row == nullptr) {
      out << "- " << name << " (limits on): not measured (the solver is not available).\n";
    } else {
      out << "- " << name << " (limits on) succeeds on at least 99 %: "
          << Percent(row->successes, row->solves) << ", "
          << verdict(Ratio(row->successes, row->solves) >= 0.99) << ".\n";
    }
  }

  const int64_t poses = r.sampling.empty() ? 0 : r.sampling[0].poses;
  const bool hour = poses == static_cast<int64_t>(3600 * kFps);
  out << "\n### Sampling " << (hour ? "a 60 fps hour" : "60 fps, shortened") << ": "
      << WithThousands(poses) << " poses of a " << kInterpolationJoints << "-joint skeleton\n\n"
      << "Track: " << WithThousands(r.keys) << " key poses " << Fixed(kKeySpacing_s, 0)
      << " s apart, each joint a random rotation clamped to its limit; sampled at t = frame / 60 "
         "through KeyPoseTrack::Sample (one call per frame, each returning a new Pose)"
      << (SampleApis().size() > 1 ? " and through PoseSampler (streaming into one reused Pose)"
                                  : "")
      << ".\n\n"
      << "| interpolator | through | all poses (ms) | per pose median (µs) | per pose p99 (µs) | "
         "Google Benchmark mean for all poses, real / CPU (ms) |\n"
      << "|---|---|---:|---:|---:|---:|\n";
  for (const SampleRow& row : r.sampling) {
    out << "| " << row.name << " | " << ApiLabel(row.api) << " | " << Fixed(row.all_s * 1e3, 1) << " | "
        << Fixed(row.per_pose.median_s * 1e6, 3) << " | "
        << Fixed(row.per_pose.p99_s * 1e6, 3) << " | "
        << (row.gbench ? Fixed(row.gbench->real_ns * 1e-6, 1) + " / " +
                             Fixed(row.gbench->cpu_ns * 1e-6, 1)
                       : std::string("—"))
        << " |\n";
  }
}

int Main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);  // takes the --benchmark_* flags
  Options options;
  if (!ParseOptions(argc, argv, &options)) return 2;

  Report report;
  report.cpu = FirstLine("/proc/cpuinfo", "model name");
  report.load_before = LoadAverage();
  report.seed = options.seed;
  report.repeats = options.repeats;

  // 1. The same kinematics on both sides, or nothing is worth measuring.
  const BenchArm arm = MakeBenchArm();
  KdlArm kdl(arm, KdlOptions{});
  if (const std::string diff = CheckSameKinematics(arm, kdl, 1000, kSameKinematicsTolerance);
      !diff.empty()) {
    std::cerr << "pb_kinematics_bench: posebridge and KDL FK disagree beyond "
              << kSameKinematicsTolerance << ": " << diff << "\n";
    std::abort();
  }
  std::cerr << "FK check: posebridge and KDL agree to " << kSameKinematicsTolerance
            << " on 1001 joint vectors\n";

  // 2. Targets.
  const std::vector<ArmTarget> targets =
      DrawTargets(arm, options.targets, options.seed, &report.drawn);
  report.targets = static_cast<int64_t>(targets.size());

  // 3. Solvers.
  std::vector<std::unique_ptr<Contender>> contenders;
#if PB_BENCH_HAVE_IK_SOLVERS
  for (const char* name : {"analytic", "ccd", "fabrik", "dls"}) {
    Result<std::unique_ptr<IkSolver>> solver = MakeIkSolver(name);
    if (!solver) {
      report.skipped.push_back(std::string(name) + " (MakeIkSolver: " +
                               solver.error().ToString() + ")");
      continue;
    }
    auto c = std::make_unique<PbContender>(name, std::move(solver).value(), arm);
    c->Run(targets.front().position_m);
    if (!c->HasSolution()) {
      report.skipped.push_back(std::string(name) + " (Solve: " + c->LastError() + ")");
      continue;
    }
    contenders.push_back(std::move(c));
  }
#else
  report.skipped.push_back(
      "posebridge's solvers (pb_core has no MakeIkSolver yet: re-run bench/run.sh when "
      "core/kinematics/ik_solver.h is implemented)");
#endif
  contenders.push_back(std::make_unique<KdlContender>(KdlContender::Kind::kLma, arm, kdl));
  contenders.push_back(std::make_unique<KdlContender>(KdlContender::Kind::kNrJl, arm, kdl));
  for (const std::string& s : report.skipped) std::cerr << "skipped: " << s << "\n";
  for (auto& c : contenders) {
    std::cerr << "solving " << targets.size() << " targets with " << c->name() << "\n";
    report.ik.push_back(Measure(*c, arm, targets, options.repeats));
  }

  // 4. Interpolation.
  const Skeleton twenty = TwentyJointSkeleton();
  const KeyPoseTrack track = HourTrack(twenty, options.seed, options.sampling_s);
  report.keys = static_cast<int64_t>(track.size());
  const std::span<const Interpolation> interpolations = Interpolations();
  for (const Interpolation interpolation : interpolations) {
    for (const SampleApi api : SampleApis()) {
      std::cerr << "sampling an hour with " << Label(interpolation) << " through "
                << ApiLabel(api) << "\n";
      report.sampling.push_back(MeasureSampling(twenty, track, interpolation, api));
    }
  }

  // 5. Google Benchmark, on the same objects.
  if (options.gbench) {
    for (auto& c : contenders) {
      Contender* contender = c.get();
      benchmark::RegisterBenchmark(("ik/" + BenchmarkId(c->name())).c_str(),
                                   [contender, &targets](benchmark::State& state) {
                                     size_t i = 0;
                                     for (auto _ : state) {
                                       contender->Run(targets[i].position_m);
                                       i = i + 1 == targets.size() ? 0 : i + 1;
                                     }
                                   })
          ->Unit(benchmark::kMicrosecond);
    }
    for (const SampleRow& row : report.sampling) {
      const Interpolation interpolation = row.interpolation;
      const SampleApi api = row.api;
      benchmark::RegisterBenchmark(SampleBenchmarkId(row).c_str(),
                                   [&twenty, &track, interpolation, api](benchmark::State& state) {
                                     for (auto _ : state) {
                                       benchmark::DoNotOptimize(
                                           SampleHour(twenty, track, interpolation, api, nullptr));
                                     }
                                   })
          ->Unit(benchmark::kMillisecond);
    }
    RecordingReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    for (IkRow& row : report.ik) {
      const auto it = reporter.times.find("ik/" + BenchmarkId(row.name));
      if (it != reporter.times.end()) row.gbench = it->second;
    }
    for (SampleRow& row : report.sampling) {
      const auto it = reporter.times.find(SampleBenchmarkId(row));
      if (it != reporter.times.end()) row.gbench = it->second;
    }
  }
  benchmark::Shutdown();

  report.load_after = LoadAverage();
  return WriteMarkdownTo(options.markdown, "pb_kinematics_bench",
                         [&](std::ostream& out) { WriteMarkdown(report, out); });
}

}  // namespace
}  // namespace pb::bench

int main(int argc, char** argv) { return pb::bench::Main(argc, argv); }
