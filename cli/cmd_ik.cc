// The `ik` subcommand: solve one chain's inverse kinematics from the rest
// pose and print the joint rotations (core/kinematics/ik_solver.h,
// core/kinematics/ik_analytic_arm.h).
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "cli/cli.h"
#include "cli/common.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/ik_analytic_arm.h"
#include "core/kinematics/ik_solver.h"

namespace pb::cli {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

constexpr const char* kIkHelp = R"(usage: posebridge ik --chain C --target X,Y,Z [--skeleton S] [--swivel DEG]
         [--orientation W,X,Y,Z] [--solver analytic|ccd|fabrik|dls] [--json]

Solves the inverse kinematics of chain C (e.g. l_arm, r_arm, l_leg) of the
skeleton (--skeleton, default: the built-in 'default' humanoid), starting
from its rest pose, so that the chain's end effector (for the arms the
middle of the hand, 8 cm past the wrist) reaches the model-space target
X,Y,Z: metres, Y up, the figure facing +Z (its left is +X).

  --swivel DEG        the elbow's swivel angle about the shoulder->wrist
                      axis (analytic solver): 0 puts the elbow down when
                      the arm reaches forward and back when it hangs;
                      positive turns it right-handed about shoulder->wrist.
                      Default: the start pose's swivel. A swivel the joint
                      limits do not allow becomes the nearest allowed one.
  --orientation Q     also the hand's model-space rotation, a w,x,y,z
                      quaternion (normalised)
  --solver NAME       analytic (default for arm-shaped chains: shoulder,
                      hinge elbow, wrist), or ccd, fabrik, dls (default
                      for other chains)

Prints the chain's local joint rotations (w,x,y,z), the effector position
reached, its distance to the target (error), the solver's iterations and its
note (e.g. how far out of reach the target is). Joint limits always hold.
The exit status is 0 also for a target out of reach (then "reached" is
false), 1 when the skeleton, chain or solver cannot be used, 2 for usage
errors.
)";

int Usage(std::ostream& err, const std::string& m) {
  err << "posebridge ik: " << m << " (see: posebridge ik --help)\n";
  return kExitUsage;
}

int Failure(std::ostream& err, const std::string& m) {
  err << "posebridge ik: " << m << '\n';
  return kExitFailure;
}

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

int CmdIk(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--skeleton", "--chain", "--target", "--swivel", "--orientation", "--solver"},
                  {"--json", "--help"},
                  0};
  auto args = Args::Parse("ik", argv, spec);
  if (!args) {
    err << "posebridge ik: " << args.error().message << '\n';
    return kExitUsage;
  }
  if (args->Has("--help")) {
    out << kIkHelp;
    return kExitOk;
  }
  if (!args->Has("--chain") || !args->Has("--target")) {
    return Usage(err, "needs --chain C and --target X,Y,Z");
  }
  auto target = ParseDoubleList("--target", *args->Get("--target"));
  if (!target) return Usage(err, target.error().message);
  if (target->size() != 3) return Usage(err, "--target takes three numbers, X,Y,Z in metres");
  auto swivel_deg = args->GetDouble("--swivel");
  if (!swivel_deg) return Usage(err, swivel_deg.error().message);
  std::optional<Quat> orientation;
  if (args->Has("--orientation")) {
    auto q = ParseDoubleList("--orientation", *args->Get("--orientation"));
    if (!q) return Usage(err, q.error().message);
    if (q->size() != 4) return Usage(err, "--orientation takes four numbers, W,X,Y,Z");
    const Quat r = QuatFromWxyz((*q)[0], (*q)[1], (*q)[2], (*q)[3]);
    if (!(r.norm() > 1e-9)) return Usage(err, "--orientation must not be all zero");
    orientation = r.normalized();
  }

  const std::string skeleton_name = args->GetOr("--skeleton", "default");
  auto skel = LoadSkeleton(skeleton_name);
  if (!skel) return Failure(err, skel.error().ToString());
  const Skeleton& s = *skel;
  const std::string chain_name = *args->Get("--chain");
  const Chain* chain = s.FindChain(chain_name);
  if (chain == nullptr) {
    std::string known;
    for (const Chain& c : s.chains()) known += (known.empty() ? "" : ", ") + c.name;
    return Failure(err, "no chain '" + chain_name + "' in skeleton '" + skeleton_name +
                            "' (chains: " + (known.empty() ? "none" : known) + ")");
  }
  const bool arm = FindArmChain(s, chain_name).has_value();
  const std::string solver_name = args->GetOr("--solver", arm ? "analytic" : "dls");
  if (swivel_deg->has_value() && solver_name != "analytic") {
    return Usage(err, "--swivel needs the analytic solver");
  }
  auto solver = MakeIkSolver(solver_name);
  if (!solver) return Usage(err, solver.error().message);

  IkTarget t;
  t.chain = chain_name;
  t.position_m = Vec3((*target)[0], (*target)[1], (*target)[2]);
  t.orientation = orientation;
  if (swivel_deg->has_value()) t.swivel_rad = **swivel_deg * kDeg;
  const Pose rest = Pose::Rest(s);
  auto result = (*solver)->Solve(s, rest, std::span<const IkTarget>(&t, 1), IkOptions{});
  if (!result) return Failure(err, result.error().ToString());

  std::vector<Transform> models(static_cast<size_t>(s.num_joints()));
  (void)LocalToModel(s, result->pose, models);
  const Vec3 effector =
      models[static_cast<size_t>(chain->joints.back())].Apply(chain->effector_offset_m);
  std::optional<double> swivel;
  if (arm) {
    if (auto sw = GetSwivel(s, result->pose, chain_name)) swivel = *sw;
  }

  if (args->Has("--json")) {
    Json j;
    j["skeleton"] = skeleton_name;
    j["chain"] = chain_name;
    j["solver"] = solver_name;
    j["target"] = {t.position_m.x(), t.position_m.y(), t.position_m.z()};
    j["reached"] = result->reached;
    j["converged"] = result->converged;
    j["error_m"] = result->error_m;
    j["iterations"] = result->iterations;
    j["effector"] = {effector.x(), effector.y(), effector.z()};
    j["swivel_deg"] = swivel ? Json(*swivel / kDeg) : Json(nullptr);
    Json joints = Json::object();
    for (int jt : chain->joints) {
      const Quat& q = result->pose.local_rotations[static_cast<size_t>(jt)];
      joints[s.name(jt)] = {q.w(), q.x(), q.y(), q.z()};
    }
    j["joints"] = std::move(joints);
    j["note"] = result->note;
    out << j.dump(2) << '\n';
    return kExitOk;
  }
  out << "chain " << chain_name << " of skeleton '" << skeleton_name << "', solver "
      << solver_name << ": " << (result->reached ? "reached" : "NOT reached") << ", error "
      << result->error_m << " m, " << result->iterations
      << (result->iterations == 1 ? " iteration\n" : " iterations\n");
  out << "  target    " << Fixed(t.position_m.x(), 4) << ' ' << Fixed(t.position_m.y(), 4) << ' '
      << Fixed(t.position_m.z(), 4) << " m\n";
  out << "  effector  " << Fixed(effector.x(), 4) << ' ' << Fixed(effector.y(), 4) << ' '
      << Fixed(effector.z(), 4) << " m\n";
  if (swivel) {
    const double deg = *swivel / kDeg;
    out << "  swivel    " << Fixed(std::abs(deg) < 0.05 ? 0.0 : deg, 1) << " deg\n";
  }
  out << "  local joint rotations (w, x, y, z):\n";
  char line[160];
  for (int jt : chain->joints) {
    const Quat& q = result->pose.local_rotations[static_cast<size_t>(jt)];
    std::snprintf(line, sizeof line, "    %-12s %9.6f %9.6f %9.6f %9.6f\n", s.name(jt).c_str(),
                  q.w(), q.x(), q.y(), q.z());
    out << line;
  }
  if (!result->note.empty()) out << "  note: " << result->note << '\n';
  return kExitOk;
}

}  // namespace pb::cli
