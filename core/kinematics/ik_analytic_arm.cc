#include "core/kinematics/ik_analytic_arm.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include "core/kinematics/joint_limits.h"
#include "core/math/angles.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDeg = std::numbers::pi / 180.0;
// A joint whose limit margin (radians, below) is at least this counts as
// within its limit. WithinLimit()'s default tolerance is 1e-9, so every such
// rotation passes it.
constexpr double kMarginTol = -1e-10;
// Coarse and fine scan steps over the swivel circle.
constexpr int kCoarseSteps = 72;   // 5 degrees
constexpr int kFineSteps = 720;    // 0.5 degrees
// Wrist swing grids, tried when the start wrist cannot reach: (2n+1) values
// per swing axis, a coarse grid first, then a fine one.
constexpr int kCoarseGridA = 4, kCoarseGridB = 3;
constexpr int kFineGridA = 12, kFineGridB = 8;
// The fine grid runs when the best coarse wrist missed the limits by less.
constexpr double kFineGridMargin = 0.35;  // rad, 20 degrees

// Signed angle of `q` about unit `axis`, for a q that turns about it.
double AngleAbout(const Quat& q, const Vec3& axis) {
  const Quat c = Canonicalize(q);
  return 2.0 * std::atan2(c.vec().dot(axis), c.w());
}

Vec3 AnyPerpendicular(const Vec3& n) {
  const Vec3 t = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return n.cross(t).normalized();
}

// A ball limit's coordinates of `delta`: swing rotation-vector components
// along a and b = twist x a, and the twist angle, as JointLimit defines them.
void BallCoords(const JointLimit& l, const Quat& delta, double* sa, double* sb, double* ta) {
  Quat swing, twist;
  SwingTwist(delta, l.twist_axis, &swing, &twist);
  *ta = AngleAbout(twist, l.twist_axis);
  const Quat c = Canonicalize(swing);
  const double s = c.vec().norm();
  if (s < 1e-300) {
    *sa = *sb = 0.0;
    return;
  }
  const Vec3 rv = c.vec() / s * (2.0 * std::atan2(s, c.w()));
  *sa = rv.dot(l.swing_axis_a);
  *sb = rv.dot(l.twist_axis.cross(l.swing_axis_a));
}

Quat FromBallCoords(const JointLimit& l, double sa, double sb, double ta) {
  const Vec3 rv = sa * l.swing_axis_a + sb * l.twist_axis.cross(l.swing_axis_a);
  const double angle = rv.norm();
  const Quat swing = angle < 1e-300 ? Quat::Identity() : AxisAngle(rv / angle, angle);
  return swing * AxisAngle(l.twist_axis, ta);
}

// How far inside its limit `delta` is, in radians: positive inside, negative
// outside, continuous. For a ball: the smaller of the twist's distance to
// its bounds and the swing's distance to the ellipse boundary along its ray.
double LimitMargin(const JointLimit& l, const Quat& delta) {
  switch (l.type) {
    case JointType::kFree:
      return kPi;
    case JointType::kHinge: {
      Quat swing, twist;
      SwingTwist(delta, l.hinge_axis, &swing, &twist);
      const double a = AngleAbout(twist, l.hinge_axis);
      return std::min(a - l.min_rad, l.max_rad - a) - AngleBetween(swing, Quat::Identity());
    }
    case JointType::kBall: {
      double sa, sb, ta;
      BallCoords(l, delta, &sa, &sb, &ta);
      const double twist_margin = std::min(ta - l.twist_min_rad, l.twist_max_rad - ta);
      const double ra = sa >= 0.0 ? l.swing_a_pos_rad : l.swing_a_neg_rad;
      const double rb = sb >= 0.0 ? l.swing_b_pos_rad : l.swing_b_neg_rad;
      const double r = std::sqrt(sa * sa + sb * sb);  // (not hypot: this is hot)
      double swing_margin;
      if (r == 0.0) {
        swing_margin = std::min(ra, rb);
      } else if ((ra <= 0.0 && sa != 0.0) || (rb <= 0.0 && sb != 0.0)) {
        swing_margin = -r;
      } else {
        const double ea = ra > 0.0 ? sa / ra : 0.0, eb = rb > 0.0 ? sb / rb : 0.0;
        const double e = std::sqrt(ea * ea + eb * eb);
        swing_margin = r / e - r;
      }
      return std::min(twist_margin, swing_margin);
    }
  }
  return kPi;
}

// True when some x + 2 pi k lies in [lo, hi].
bool ContainsAngle(double lo, double hi, double x) {
  const double k = std::ceil((lo - x) / kTwoPi);
  return x + kTwoPi * k <= hi;
}

// The fixed geometry of an arm chain.
struct Arm {
  ArmChain ids;
  Vec3 t_s, t_e, t_w, o;  // rest translations (parent frames) and effector offset, m
  Quat rest_s, rest_e, rest_w;
  const JointLimit* ls = nullptr;
  const JointLimit* le = nullptr;
  const JointLimit* lw = nullptr;
  Vec3 h;          // elbow hinge axis, elbow delta frame
  Vec3 h_s;        // the same axis in the shoulder's frame: rest_e * h
  Vec3 a;          // rest_e^-1 * t_e
  Vec3 fwd, down;  // swivel references in the shoulder's parent frame
};

Arm MakeArm(const Skeleton& sk, const ArmChain& ids) {
  Arm arm;
  arm.ids = ids;
  const auto rest = sk.rest_locals();
  const auto lim = sk.limits();
  auto at = [](int j) { return static_cast<size_t>(j); };
  arm.t_s = rest[at(ids.shoulder)].translation_m;
  arm.t_e = rest[at(ids.elbow)].translation_m;
  arm.t_w = rest[at(ids.wrist)].translation_m;
  arm.o = ids.chain->effector_offset_m;
  arm.rest_s = rest[at(ids.shoulder)].rotation;
  arm.rest_e = rest[at(ids.elbow)].rotation;
  arm.rest_w = rest[at(ids.wrist)].rotation;
  arm.ls = &lim[at(ids.shoulder)];
  arm.le = &lim[at(ids.elbow)];
  arm.lw = &lim[at(ids.wrist)];
  arm.h = arm.le->hinge_axis;
  arm.h_s = arm.rest_e * arm.h;
  arm.a = arm.rest_e.conjugate() * arm.t_e;
  Quat parent_rest = Quat::Identity();
  for (int j = sk.parent(ids.shoulder); j != Skeleton::kNoParent; j = sk.parent(j)) {
    parent_rest = rest[at(j)].rotation * parent_rest;
  }
  arm.fwd = parent_rest.conjugate() * Vec3::UnitZ();
  arm.down = parent_rest.conjugate() * -Vec3::UnitY();
  return arm;
}

// The shoulder's parent frame in model space for a pose ("body frame").
struct Body {
  Vec3 s;  // shoulder position, model space, m
  Quat g;  // the shoulder's parent's model rotation
};

Body BodyOf(const Skeleton& sk, const Arm& arm, const Pose& pose) {
  Transform m = Transform::Identity();
  const auto rest = sk.rest_locals();
  for (int j = sk.parent(arm.ids.shoulder); j != Skeleton::kNoParent; j = sk.parent(j)) {
    const auto u = static_cast<size_t>(j);
    const Transform local{j == 0 ? pose.root_translation_m : rest[u].translation_m,
                          pose.local_rotations[u]};
    m = local * m;
  }
  const Vec3 t = arm.ids.shoulder == 0 ? pose.root_translation_m : arm.t_s;
  return {m.Apply(t), m.rotation};
}

double ElbowAngle(const Arm& arm, const Quat& elbow_local) {
  Quat swing, twist;
  SwingTwist(arm.rest_e.conjugate() * elbow_local, arm.h, &swing, &twist);
  return AngleAbout(twist, arm.h);
}

// z0(n): the swivel's zero direction for the unit shoulder->wrist axis n
// (body frame): `down` carried by the shortest rotation taking `fwd` to n.
Vec3 ZeroDirection(const Arm& arm, const Vec3& n) {
  const double c = arm.fwd.dot(n);
  Vec3 z;
  if (c > -1.0 + 1e-12) {
    const Vec3 k = arm.fwd.cross(n);
    z = arm.down * c + k.cross(arm.down) + k * (k.dot(arm.down) / (1.0 + c));
  } else {
    z = -arm.down;  // the singular direction n = -fwd
  }
  z -= z.dot(n) * n;
  const double len = z.norm();
  return len < 1e-12 ? AnyPerpendicular(n) : Vec3(z / len);
}

// Where the elbow points, for shoulder local rotation `rs` and unit
// shoulder->wrist axis n: (hinge axis, perpendicular to n) x n.
Vec3 ElbowDirection(const Arm& arm, const Quat& rs, const Vec3& n) {
  const Vec3 hb = rs * arm.h_s;
  const Vec3 hp = hb - hb.dot(n) * n;
  const double len = hp.norm();
  return len < 1e-12 ? AnyPerpendicular(n) : Vec3((hp / len).cross(n));
}

double SwivelAbout(const Arm& arm, const Quat& rs, const Vec3& n) {
  const Vec3 z0 = ZeroDirection(arm, n);
  const Vec3 m = ElbowDirection(arm, rs, n);
  return std::atan2(z0.cross(m).dot(n), z0.dot(m));
}

// The swivel of an arm with shoulder and elbow local rotations rs, re.
double SwivelOf(const Arm& arm, const Quat& rs, const Quat& re) {
  const Vec3 w = rs * (arm.t_e + re * arm.t_w);
  const double len = w.norm();
  return SwivelAbout(arm, rs, len < 1e-12 ? Vec3(-arm.down) : Vec3(w / len));
}

// The shoulder-elbow-point triangle for a point u in the elbow frame (the
// wrist, or the effector with the wrist rotation fixed). The shoulder-point
// distance is d(theta)^2 = base2 + 2 (c0 + amp cos(theta - phase)).
struct Link {
  Vec3 u;
  double base2 = 0.0, c0 = 0.0, amp = 0.0, phase = 0.0;
  double lo = -kPi, hi = kPi;          // allowed elbow hinge angles
  double cmin = -1.0, cmax = 1.0;      // range of cos(theta - phase) on [lo, hi]
  double dmin = 0.0, dmax = 0.0;       // reachable shoulder-point distances, m
};

Link MakeLink(const Arm& arm, const Vec3& u, bool limits) {
  Link k;
  k.u = u;
  const Vec3 u_par = u.dot(arm.h) * arm.h;
  const Vec3 u_perp = u - u_par;
  k.base2 = arm.t_e.squaredNorm() + u.squaredNorm();
  k.c0 = arm.a.dot(u_par);
  const double ac = arm.a.dot(u_perp), as = arm.a.dot(arm.h.cross(u_perp));
  k.amp = std::sqrt(ac * ac + as * as);
  k.phase = std::atan2(as, ac);
  if (limits) {
    k.lo = arm.le->min_rad;
    k.hi = arm.le->max_rad;
  }
  const double x0 = k.lo - k.phase, x1 = k.hi - k.phase;
  k.cmax = ContainsAngle(x0, x1, 0.0) ? 1.0 : std::max(std::cos(x0), std::cos(x1));
  k.cmin = ContainsAngle(x0, x1, kPi) ? -1.0 : std::min(std::cos(x0), std::cos(x1));
  k.dmin = std::sqrt(std::max(0.0, k.base2 + 2.0 * (k.c0 + k.amp * k.cmin)));
  k.dmax = std::sqrt(std::max(0.0, k.base2 + 2.0 * (k.c0 + k.amp * k.cmax)));
  return k;
}

// The elbow angles in [lo, hi] that put the point at distance d (clamped to
// the reachable range), nearest `theta_cur` first; ties go to the angle
// farther from its limits.
int ElbowRoots(const Link& k, double d, double theta_cur, std::array<double, 4>* out) {
  const double f = 0.5 * (d * d - k.base2) - k.c0;
  const double ratio = k.amp > 1e-12 ? f / k.amp : 1.0;
  const double c = std::clamp(ratio, std::max(-1.0, k.cmin), std::min(1.0, k.cmax));
  const double alpha = std::acos(c);
  int n = 0;
  constexpr double kEps = 1e-12;
  for (double x : {k.phase - alpha, k.phase + alpha}) {
    for (double t = x + kTwoPi * std::ceil((k.lo - kEps - x) / kTwoPi);
         t <= k.hi + kEps && n < 4; t += kTwoPi) {
      const double tc = std::clamp(t, k.lo, k.hi);
      bool dup = false;
      for (int i = 0; i < n; ++i) dup = dup || std::abs((*out)[static_cast<size_t>(i)] - tc) < 1e-12;
      if (!dup) (*out)[static_cast<size_t>(n++)] = tc;
    }
  }
  if (n == 0) {
    // Rounding at a limit-bounded extreme: the bound nearest a root.
    auto gap = [&](double t) {
      return std::min(std::abs(WrapPi(t - (k.phase - alpha))), std::abs(WrapPi(t - (k.phase + alpha))));
    };
    (*out)[0] = gap(k.lo) <= gap(k.hi) ? k.lo : k.hi;
    n = 1;
  }
  auto centrality = [&](double t) { return std::min(t - k.lo, k.hi - t); };
  auto before = [&](double p, double q) {
    const double dp = std::abs(p - theta_cur), dq = std::abs(q - theta_cur);
    if (std::abs(dp - dq) > 1e-9) return dp < dq;
    return centrality(p) > centrality(q);
  };
  for (size_t i = 1; i < static_cast<size_t>(n); ++i) {  // insertion sort, n <= 4
    for (size_t j = i; j > 0 && before((*out)[j], (*out)[j - 1]); --j) {
      std::swap((*out)[j], (*out)[j - 1]);
    }
  }
  return n;
}

// The one-parameter family of shoulder rotations that put the link's point
// on the axis n at the link's length: Shoulder(psi) turns the arm by psi
// about n from the member whose elbow points along z0(n).
struct Family {
  Vec3 n;
  Quat base;
  double theta = 0.0;
  Quat re;  // elbow local rotation
  Quat Shoulder(double psi) const { return AxisAngle(n, psi) * base; }
};

Family MakeFamily(const Arm& arm, const Link& k, const Vec3& n, double theta) {
  Family f;
  f.n = n;
  f.theta = theta;
  f.re = arm.rest_e * AxisAngle(arm.h, theta);
  const Vec3 v = arm.t_e + f.re * k.u;
  const Vec3 x1 = v.norm() > 1e-12 ? Vec3(v.normalized()) : n;  // folded onto the shoulder
  const Vec3 hp = arm.h_s - arm.h_s.dot(x1) * x1;
  const Vec3 y1 = hp.norm() < 1e-12 ? AnyPerpendicular(x1) : Vec3(hp.normalized().cross(x1));
  const Vec3 y2 = ZeroDirection(arm, n);
  Eigen::Matrix3d m1, m2;
  m1.col(0) = x1;
  m1.col(1) = y1;
  m1.col(2) = x1.cross(y1);
  m2.col(0) = n;
  m2.col(1) = y2;
  m2.col(2) = n.cross(y2);
  f.base = Quat(Eigen::Matrix3d(m2 * m1.transpose())).normalized();
  return f;
}

// The family parameter psi whose swivel (about shoulder->wrist) is `phi`.
// When the family's point is the wrist, psi is phi; otherwise the wrist
// circles the shoulder->effector axis and a few secant steps on the smooth,
// monotonic psi -> swivel map find it.
double PsiForSwivel(const Arm& arm, const Family& f, bool point_is_wrist, double phi) {
  if (point_is_wrist) return WrapPi(phi);
  // SwivelOf(arm, f.Shoulder(psi), f.re) with the psi-independent parts
  // hoisted: the wrist and the hinge axis of the psi = 0 member, turned
  // about n by Rodrigues' formula (this loop is most of a typical solve).
  const Vec3 w0 = f.base * (arm.t_e + f.re * arm.t_w);
  const Vec3 h0 = f.base * arm.h_s;
  const Vec3 nw = f.n.cross(w0), nh = f.n.cross(h0);
  const Vec3 pw = f.n.dot(w0) * f.n, ph = f.n.dot(h0) * f.n;
  auto g = [&](double psi) {
    const double c = std::cos(psi), s = std::sin(psi);
    const Vec3 w = pw + c * (w0 - pw) + s * nw;
    const Vec3 hb = ph + c * (h0 - ph) + s * nh;
    const double len = w.norm();
    const Vec3 axis = len < 1e-12 ? Vec3(-arm.down) : Vec3(w / len);
    // SwivelAbout without its normalizations: the angle from z0 to m about
    // the axis needs neither unit length nor the parts along the axis, so
    // z0 is the carried `down` before projection and m is hb x axis.
    const double c0 = arm.fwd.dot(axis);
    const Vec3 m = hb.cross(axis);
    if (c0 <= -1.0 + 1e-12 || m.squaredNorm() < 1e-24) {  // SwivelAbout's special cases
      return WrapPi(SwivelAbout(arm, AxisAngle(f.n, psi) * f.base, axis) - phi);
    }
    const Vec3 k = arm.fwd.cross(axis);
    const Vec3 z0 = arm.down * c0 + k.cross(arm.down) + k * (k.dot(arm.down) / (1.0 + c0));
    return WrapPi(std::atan2(z0.cross(m).dot(axis), z0.dot(m)) - phi);
  };
  // psi and the swivel differ only by how far the wrist axis is from n, so
  // psi = phi is a close first guess.
  double p0 = WrapPi(phi), g0 = g(p0);
  double p1 = p0 - g0, g1 = g(p1);
  for (int i = 0; i < 12 && std::abs(g1) > 1e-11; ++i) {
    const double den = g1 - g0;
    double p2 = std::abs(den) > 1e-300 ? p1 - g1 * (p1 - p0) / den : p1 - g1;
    if (!std::isfinite(p2)) p2 = p1 - g1;
    p0 = p1;
    g0 = g1;
    p1 = p2;
    g1 = g(p1);
  }
  return WrapPi(p1);
}

// A root of margin() between `bad` (< 0) and `good` (>= 0), returned on the
// good side (Illinois regula falsi).
template <typename Margin>
double RefineBoundary(const Margin& margin, double bad, double good) {
  double fa = margin(bad), fb = margin(good);
  int side = 0;
  for (int i = 0; i < 80 && std::abs(good - bad) > 1e-13; ++i) {
    double c = fb - fa != 0.0 ? (bad * fb - good * fa) / (fb - fa) : 0.5 * (bad + good);
    const double lo = std::min(bad, good), hi = std::max(bad, good);
    if (!(c > lo && c < hi)) c = 0.5 * (bad + good);
    const double fc = margin(c);
    if (fc >= 0.0) {
      good = c;
      fb = fc;
      if (side == 1) fa *= 0.5;
      side = 1;
    } else {
      bad = c;
      fa = fc;
      if (side == -1) fb *= 0.5;
      side = -1;
    }
  }
  return good;
}

struct SwivelPick {
  double psi = 0.0;
  double margin = 0.0;
  bool moved = false;  // psi is not the requested one
};

// The allowed family parameter nearest `psi_req` (allowed: margin >= 0).
// `fine`: scan again at the fine step when the coarse scan finds nothing.
template <typename Margin>
SwivelPick PickSwivel(const Margin& margin, double psi_req, bool fine) {
  const double m_req = margin(psi_req);
  if (m_req >= kMarginTol) return {psi_req, m_req, false};
  SwivelPick least{psi_req, m_req, true};
  for (int steps : {kCoarseSteps, kFineSteps}) {
    if (steps == kFineSteps && !fine) break;
    const double step = kTwoPi / steps;
    for (int i = 1; i <= steps / 2; ++i) {
      const double pf = psi_req + i * step, pb = psi_req - i * step;
      const double mf = margin(pf), mb = margin(pb);
      if (mf > least.margin) least = {WrapPi(pf), mf, true};
      if (mb > least.margin) least = {WrapPi(pb), mb, true};
      if (mf < 0.0 && mb < 0.0) continue;
      SwivelPick best{0.0, 0.0, true};
      double best_gap = 1e300;
      if (mf >= 0.0) {
        const double p = RefineBoundary(margin, pf - step, pf);
        best = {WrapPi(p), margin(p), true};
        best_gap = p - psi_req;
      }
      if (mb >= 0.0) {
        const double p = RefineBoundary(margin, pb + step, pb);
        if (psi_req - p < best_gap) best = {WrapPi(p), margin(p), true};
      }
      return best;
    }
  }
  return least;
}

// Appends [lo, hi] (lo in (-pi, pi], hi >= lo), split at +-pi.
void AddInterval(double lo, double hi, std::vector<SwivelInterval>* out) {
  const double lo_w = WrapPi(lo);
  const double hi_w = lo_w + (hi - lo);
  if (hi_w > kPi) {
    out->push_back({lo_w, kPi});
    out->push_back({-kPi, hi_w - kTwoPi});
  } else {
    out->push_back({lo_w, hi_w});
  }
}

// The allowed intervals of margin() over the circle, split at +-pi. A
// `seed` known to be allowed (the pose's own swivel) always gets its
// interval, however narrow.
template <typename Margin>
std::vector<SwivelInterval> ScanIntervals(const Margin& margin, std::optional<double> seed) {
  std::vector<SwivelInterval> out;
  if (seed && margin(*seed) >= 0.0) {
    const double step = kTwoPi / kFineSteps;
    double ends[2];
    bool whole = true;
    for (int side = 0; side < 2; ++side) {
      const double dir = side == 0 ? -1.0 : 1.0;
      double good = *seed;
      for (int i = 1; i <= kFineSteps; ++i) {
        const double x = *seed + dir * i * step;
        if (margin(x) < 0.0) {
          good = RefineBoundary(margin, x, good);
          whole = false;
          break;
        }
        good = x;
      }
      ends[side] = good;
      if (whole) break;
    }
    if (whole) return {{-kPi, kPi}};
    AddInterval(ends[0], ends[1], &out);
  }
  for (int steps : {kCoarseSteps, kFineSteps}) {
    const double step = kTwoPi / steps;
    std::vector<double> m(static_cast<size_t>(steps));
    bool any = false, all = true;
    for (int i = 0; i < steps; ++i) {
      m[static_cast<size_t>(i)] = margin(-kPi + i * step);
      any = any || m[static_cast<size_t>(i)] >= 0.0;
      all = all && m[static_cast<size_t>(i)] >= 0.0;
    }
    if (all) return {{-kPi, kPi}};
    if (!any) continue;
    auto ok = [&](int i) { return m[static_cast<size_t>(((i % steps) + steps) % steps)] >= 0.0; };
    auto at = [&](int i) { return -kPi + i * step; };
    int first_bad = 0;
    while (ok(first_bad)) ++first_bad;
    // Walk one lap from a disallowed sample; each run of allowed samples is
    // one interval, bounded by refined roots on either side.
    for (int i = first_bad + 1; i <= first_bad + steps; ++i) {
      if (!ok(i) || ok(i - 1)) continue;
      int j = i;
      while (ok(j + 1)) ++j;
      AddInterval(RefineBoundary(margin, at(i - 1), at(i)),
                  RefineBoundary(margin, at(j + 1), at(j)), &out);
      i = j;
    }
    break;
  }
  return out;
}

std::string Deg(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f deg", rad / kDeg);
  return buf;
}

std::string Metres(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g m", m);
  return buf;
}

void AddNote(std::string* note, const std::string& text) {
  if (!note->empty()) *note += "; ";
  *note += text;
}

// One arm's solution.
struct ArmAnswer {
  bool in_reach = false;   // the point's distance was reachable
  bool feasible = false;   // ... and some swivel keeps the limits
  Quat rs = Quat::Identity(), re = Quat::Identity(), rw = Quat::Identity();
  double swivel = 0.0;     // achieved swivel, rad
  bool swivel_moved = false;
  std::string blocked;     // which limits excluded the requested swivel
  double margin = 0.0;
  int evaluations = 0;
};

class ArmProblem {
 public:
  ArmProblem(const Skeleton& sk, const ArmChain& ids, const Pose& start, bool limits)
      : ArmProblem(sk, MakeArm(sk, ids), start, limits) {}
  ArmProblem(const Skeleton& sk, const Arm& arm, const Pose& start, bool limits)
      : arm_(arm), body_(BodyOf(sk, arm_, start)), limits_(limits) {
    const ArmChain& ids = arm_.ids;
    const auto& r = start.local_rotations;
    rs_cur_ = r[static_cast<size_t>(ids.shoulder)];
    re_cur_ = r[static_cast<size_t>(ids.elbow)];
    rw_cur_ = r[static_cast<size_t>(ids.wrist)];
    theta_cur_ = ElbowAngle(arm_, re_cur_);
  }

  const Arm& arm() const { return arm_; }
  const Body& body() const { return body_; }
  double CurrentSwivel() const { return SwivelOf(arm_, rs_cur_, re_cur_); }
  const Quat& CurrentWrist() const { return rw_cur_; }

  Vec3 ToBody(const Vec3& model_point) const {
    return body_.g.conjugate() * (model_point - body_.s);
  }

  double ShoulderMargin(const Quat& rs) const {
    return limits_ ? LimitMargin(*arm_.ls, arm_.rest_s.conjugate() * rs) : kPi;
  }
  double WristMargin(const Quat& rw) const {
    return limits_ ? LimitMargin(*arm_.lw, arm_.rest_w.conjugate() * rw) : kPi;
  }

  // The effector for local rotations rs, re, rw, model space.
  Vec3 Effector(const Quat& rs, const Quat& re, const Quat& rw) const {
    return body_.s + body_.g * (rs * (arm_.t_e + re * (arm_.t_w + rw * arm_.o)));
  }

  // The wrist local rotation nearest `rw` within its limit.
  Quat ClampWrist(const Quat& rw) const {
    if (!limits_) return rw;
    return arm_.rest_w * ClampToLimit(*arm_.lw, arm_.rest_w.conjugate() * rw);
  }

  // `rw` without its swing: the hand straight along the forearm, keeping the
  // forearm twist.
  Quat StraightWrist(const Quat& rw) const {
    const JointLimit& l = *arm_.lw;
    const Vec3 axis = l.type == JointType::kBall ? l.twist_axis
                      : arm_.o.norm() > 0.0  ? Vec3(arm_.o.normalized())
                                             : Vec3(-Vec3::UnitY());
    Quat swing, twist;
    SwingTwist(arm_.rest_w.conjugate() * rw, axis, &swing, &twist);
    return ClampWrist(arm_.rest_w * twist);
  }

  // Places the point p (body frame) with the hand orientation qh (body
  // frame), the wrist being the point: the wrist takes qh at every swivel.
  ArmAnswer SolveWristPoint(const Vec3& p, const Quat& qh, double phi_req) const {
    const Link k = MakeLink(arm_, arm_.t_w, limits_);
    return SolveLink(k, p, &qh, phi_req, true, true);
  }

  // Places the effector at p (body frame) with the wrist local rotation rw.
  // `clamp_reach`: for a p out of reach, solve for the nearest reachable
  // distance (else return at once, infeasible); `fine`: see PickSwivel.
  ArmAnswer SolveFixedWrist(const Vec3& p, const Quat& rw, double phi_req, bool clamp_reach,
                            bool fine) const {
    const Link k = MakeLink(arm_, arm_.t_w + rw * arm_.o, limits_);
    ArmAnswer a = SolveLink(k, p, nullptr, phi_req, clamp_reach, fine);
    a.rw = rw;
    return a;
  }

  // The wrist rotation (within its limit) that points the hand along the
  // stretched arm, from rw's twist: the effector's farthest reach.
  Quat ReachingWrist(const Quat& rw) const {
    const Quat straight = StraightWrist(rw);
    if (arm_.o.norm() == 0.0) return straight;
    const Link k = MakeLink(arm_, arm_.t_w, limits_);
    std::array<double, 4> roots{};
    ElbowRoots(k, k.dmax, theta_cur_, &roots);
    const Quat re = arm_.rest_e * AxisAngle(arm_.h, roots[0]);
    const Vec3 v = re.conjugate() * arm_.t_e + arm_.t_w;  // the arm, elbow frame
    return ClampWrist(Quat::FromTwoVectors(straight * arm_.o, v) * straight);
  }

  // Bounds on the effector's distance from the shoulder over every wrist
  // rotation (the wrist's reach range -+ the effector offset), m.
  void ReachBounds(double* lo, double* hi) const {
    const Link k = MakeLink(arm_, arm_.t_w, limits_);
    *lo = std::max(0.0, k.dmin - arm_.o.norm());
    *hi = k.dmax + arm_.o.norm();
  }

  // The farthest the effector gets with wrist rotation rw, m.
  double Reach(const Quat& rw) const {
    return MakeLink(arm_, arm_.t_w + rw * arm_.o, limits_).dmax;
  }

  // Climbs from rw toward the wrist swing of farthest reach (a compass
  // search over the swing, within the limit) until the reach is `want`:
  // the reach's maximum on the swing ellipse has no closed form. Returns the
  // farthest wrist found. `fold`: toward the nearest fold instead (the
  // smallest effector distance), until it is -want.
  Quat StretchWrist(const Quat& rw, double want, bool fold = false) const {
    const JointLimit grid = SwingGrid();
    double sa, sb, ta;
    BallCoords(grid, arm_.rest_w.conjugate() * rw, &sa, &sb, &ta);
    auto score = [&](const Quat& q) {
      const Link k = MakeLink(arm_, arm_.t_w + q * arm_.o, limits_);
      return fold ? -k.dmin : k.dmax;
    };
    Quat best = rw;
    double reach = score(rw);
    const int directions = TwistMovesEffector() ? 10 : 8;
    // Until the step is below 1e-5 degrees (20 halvings) or 600 trial wrists.
    int trials = 0;
    for (double step = 8.0 * kDeg; step > 1e-5 * kDeg && reach < want && trials < 600;) {
      bool improved = false;
      for (int k = 0; k < directions && !improved; ++k) {
        const double angle = k * kPi / 4.0;
        const double dt = k < 8 ? 0.0 : (k == 8 ? step : -step);
        const double ds = k < 8 ? step : 0.0;
        const Quat q = ClampWrist(arm_.rest_w * FromBallCoords(grid, sa + ds * std::cos(angle),
                                                               sb + ds * std::sin(angle), ta + dt));
        const double r = score(q);
        ++trials;
        if (r > reach) {
          reach = r;
          best = q;
          BallCoords(grid, arm_.rest_w.conjugate() * q, &sa, &sb, &ta);
          improved = true;
        }
      }
      if (!improved) step *= 0.5;
    }
    return best;
  }

  // True when the forearm twist moves the effector (an effector offset off
  // the wrist's twist axis); then candidates vary the twist too.
  bool TwistMovesEffector() const {
    const Vec3 axis = SwingGrid().twist_axis;
    return arm_.o.cross(axis).norm() > 1e-9 * std::max(1.0, arm_.o.norm());
  }

  // Candidate wrist rotations for reaching p, nearest the start's swing
  // first: a grid of (2 na + 1) x (2 nb + 1) swings over the wrist's range,
  // with the start's twist (and, when the twist moves the effector, with
  // na + 1 twists over its range as well).
  std::vector<Quat> WristCandidates(const Quat& rw_start, int na, int nb) const {
    std::vector<std::pair<double, Quat>> c;
    const JointLimit grid = SwingGrid();
    double sa0, sb0, ta0;
    BallCoords(grid, arm_.rest_w.conjugate() * rw_start, &sa0, &sb0, &ta0);
    std::vector<double> twists{ta0};
    if (TwistMovesEffector()) {
      for (int t = 0; t <= na; ++t) {
        twists.push_back(grid.twist_min_rad + (grid.twist_max_rad - grid.twist_min_rad) * t / na);
      }
    }
    for (double ta : twists) {
      for (int i = -na; i <= na; ++i) {
        for (int j = -nb; j <= nb; ++j) {
          const double sa = (i < 0 ? grid.swing_a_neg_rad : grid.swing_a_pos_rad) * i / na;
          const double sb = (j < 0 ? grid.swing_b_neg_rad : grid.swing_b_pos_rad) * j / nb;
          const Quat delta = FromBallCoords(grid, sa, sb, ta);
          if (limits_ && WristMargin(arm_.rest_w * delta) < 0.0) continue;
          c.emplace_back(std::hypot(std::hypot(sa - sa0, sb - sb0), ta - ta0),
                         arm_.rest_w * delta);
        }
      }
    }
    std::stable_sort(c.begin(), c.end(),
                     [](const auto& p, const auto& q) { return p.first < q.first; });
    std::vector<Quat> out;
    out.reserve(c.size());
    for (auto& [gap, q] : c) out.push_back(q);
    return out;
  }

 private:
  // The wrist's swing coordinates: its ball limit, or for a free wrist a
  // ball of +-90 degree swings about the effector direction.
  JointLimit SwingGrid() const {
    if (arm_.lw->type == JointType::kBall) return *arm_.lw;
    const Vec3 axis = arm_.o.norm() > 0.0 ? Vec3(arm_.o.normalized()) : Vec3(-Vec3::UnitY());
    return JointLimit::Ball(axis, AnyPerpendicular(axis), kPi / 2, kPi / 2, kPi / 2, kPi / 2,
                            -kPi, kPi);
  }

  // The shared closed form: elbow roots by the law of cosines, then the
  // swivel family about the shoulder->point axis for each root, and the
  // allowed swivel nearest the requested one. `qh` set: the point is the
  // wrist and the wrist takes that hand orientation.
  ArmAnswer SolveLink(const Link& k, const Vec3& p, const Quat* qh, double phi_req,
                      bool clamp_reach, bool fine) const {
    ArmAnswer best;
    bool have = false, best_ok = false;
    int evaluations = 0;
    const double d = p.norm();
    const bool in_reach = d >= k.dmin - 1e-12 && d <= k.dmax + 1e-12;
    if (!in_reach && !clamp_reach) {
      best.margin = -kPi;
      return best;
    }
    Vec3 n;
    if (d > 1e-12) {
      n = p / d;
    } else {
      const Vec3 w = rs_cur_ * (arm_.t_e + re_cur_ * k.u);
      n = w.norm() > 1e-12 ? Vec3(w.normalized()) : Vec3(arm_.down);
    }
    std::array<double, 4> roots{};
    const int nroots = ElbowRoots(k, std::clamp(d, k.dmin, k.dmax), theta_cur_, &roots);
    double best_gap = 1e300;
    for (int r = 0; r < nroots; ++r) {
      const Family f = MakeFamily(arm_, k, n, roots[static_cast<size_t>(r)]);
      const double psi_req = PsiForSwivel(arm_, f, qh != nullptr, phi_req);
      auto shoulder = [&](double psi) { return ShoulderMargin(f.Shoulder(psi)); };
      auto wrist = [&](double psi) {
        return WristMargin((f.Shoulder(psi) * f.re).conjugate() * *qh);
      };
      auto margin = [&](double psi) {
        const double m = shoulder(psi);
        return qh == nullptr ? m : std::min(m, wrist(psi));
      };
      const SwivelPick pick = PickSwivel(margin, psi_req, fine);
      ++evaluations;
      const bool feasible = pick.margin >= kMarginTol;
      const double gap = pick.moved ? std::abs(WrapPi(pick.psi - psi_req)) : 0.0;
      const bool better = !have || (feasible && !best_ok) ||
                          (feasible == best_ok &&
                           (feasible ? gap < best_gap - 1e-12 : pick.margin > best.margin));
      if (!better) continue;
      have = true;
      best_ok = feasible;
      best = ArmAnswer{};
      best_gap = gap;
      best.in_reach = in_reach;
      best.feasible = in_reach && feasible;
      best.margin = pick.margin;
      best.rs = f.Shoulder(pick.psi);
      best.re = f.re;
      best.rw = qh != nullptr ? Quat((best.rs * best.re).conjugate() * *qh) : rw_cur_;
      best.swivel = qh != nullptr ? pick.psi
                    : pick.moved  ? SwivelOf(arm_, best.rs, best.re)
                                  : WrapPi(phi_req);  // reached to 1e-11 rad by PsiForSwivel
      best.swivel_moved = pick.moved;
      if (pick.moved) {
        const bool s = shoulder(psi_req) < kMarginTol;
        const bool w = qh != nullptr && wrist(psi_req) < kMarginTol;
        best.blocked = s && w ? "shoulder and wrist limits" : s ? "shoulder limit" : "wrist limit";
      }
    }
    best.evaluations = evaluations;
    return best;
  }

  Arm arm_;
  Body body_;
  bool limits_;
  Quat rs_cur_, re_cur_, rw_cur_;
  double theta_cur_ = 0.0;
};

// Solves one target on its arm, writing the chain's joints into `pose`.
// Returns the effector error, m.
double SolveTarget(const Skeleton& sk, const Arm& geometry, const IkTarget& target,
                   const std::optional<Quat>& orientation, bool limits, bool name_chain,
                   Pose* pose, std::string* note, int* evaluations) {
  const ArmProblem prob(sk, geometry, *pose, limits);
  const ArmChain& ids = geometry.ids;
  const double phi_req =
      target.swivel_rad ? WrapPi(*target.swivel_rad) : prob.CurrentSwivel();
  const Vec3 p = prob.ToBody(target.position_m);
  const Quat rw_clamped = prob.ClampWrist(prob.CurrentWrist());
  Quat rw_start = rw_clamped;
  ArmAnswer ans;
  bool done = false;
  std::string local_note;
  if (orientation) {
    const Quat qh = prob.body().g.conjugate() * *orientation;
    ans = prob.SolveWristPoint(p - qh * prob.arm().o, qh, phi_req);
    *evaluations += ans.evaluations;
    done = ans.feasible;
    if (!done) {
      // Keep the hand orientation as near as the wrist allows, and still
      // reach the position with it when possible.
      rw_start = prob.ClampWrist(ans.rw);
      AddNote(&local_note, ans.in_reach ? "hand orientation outside the wrist limits"
                                        : "the wrist point of this orientation is out of reach");
    }
  }
  if (!done) {
    ans = prob.SolveFixedWrist(p, rw_start, phi_req, false, true);
    *evaluations += ans.evaluations;
    done = ans.feasible;
  }
  // Bend the wrist: the hand along the stretched arm, then coarse and fine
  // grids of wrist swings, each solved in closed form (with the coarse
  // swivel scan only), nearest the start's first. The triangle inequality
  // bounds the effector's distance over all wrist rotations; the fine grid
  // runs only when some coarse wrist came within kFineGridMargin of the
  // limits (or none reached that distance).
  // (Nothing of this runs in the common case, where the kept wrist reached.)
  const double d = p.norm();
  double bound_lo = 0.0, bound_hi = 0.0, far_reach = 0.0;
  Quat far_wrist = rw_start;
  if (!done) {
    prob.ReachBounds(&bound_lo, &bound_hi);
    far_wrist = prob.ReachingWrist(rw_start);
    far_reach = prob.Reach(far_wrist);
  }
  const bool maybe = !done && d >= bound_lo - 1e-12 && d <= bound_hi + 1e-12;
  if (maybe) {
    ans = prob.SolveFixedWrist(p, far_wrist, phi_req, false, false);
    *evaluations += ans.evaluations;
    done = ans.feasible;
    if (done) AddNote(&local_note, "wrist bent to reach the target");
  }
  double coarse_margin = -kPi;
  bool coarse_reach = false;
  for (int pass = 0; pass < 2 && maybe && !done; ++pass) {
    if (pass == 1 && coarse_reach && coarse_margin < -kFineGridMargin) break;
    const std::vector<Quat> grid = pass == 0 ? prob.WristCandidates(rw_start, kCoarseGridA, kCoarseGridB)
                                             : prob.WristCandidates(rw_start, kFineGridA, kFineGridB);
    for (const Quat& rw : grid) {
      if (const double r = prob.Reach(rw); r > far_reach) {
        far_reach = r;
        far_wrist = rw;
      }
      ArmAnswer c = prob.SolveFixedWrist(p, rw, phi_req, false, false);
      *evaluations += c.evaluations;
      if (c.in_reach && pass == 0) {
        coarse_reach = true;
        coarse_margin = std::max(coarse_margin, c.margin);
      }
      if (c.feasible) {
        ans = c;
        done = true;
        AddNote(&local_note, "wrist bent to reach the target");
        break;
      }
    }
  }
  if (!done && d > far_reach && far_reach < bound_hi - 1e-12) {
    // Past every tried wrist's reach: climb to the wrist swing that reaches
    // (a little beyond, then as far as it goes, to leave the swivel room).
    for (double want : {d + 1e-6, bound_hi}) {
      const Quat rw = prob.StretchWrist(far_wrist, want);
      far_wrist = rw;
      far_reach = prob.Reach(rw);
      if (far_reach < d || !maybe) break;
      ans = prob.SolveFixedWrist(p, rw, phi_req, false, true);
      *evaluations += ans.evaluations;
      if ((done = ans.feasible)) {
        AddNote(&local_note, "wrist bent to reach the target");
        break;
      }
    }
  }
  if (!done && d > far_reach + 1e-12) {
    // Beyond reach: the arm stretched toward the target.
    ans = prob.SolveFixedWrist(p, far_wrist, phi_req, true, true);
    *evaluations += ans.evaluations;
    AddNote(&local_note, "target beyond reach by " + Metres(d - far_reach));
  } else if (!done) {
    ans = prob.SolveFixedWrist(p, rw_start, phi_req, true, true);
    *evaluations += ans.evaluations;
    if (!ans.in_reach && d < bound_hi) {
      // Too close: fold the wrist as far as it goes toward the shoulder.
      ans = prob.SolveFixedWrist(p, prob.StretchWrist(rw_start, -d, true), phi_req, true, true);
      *evaluations += ans.evaluations;
    }
    AddNote(&local_note, ans.in_reach ? "target not reachable within the joint limits"
                                      : "target closer to the shoulder than the arm folds");
  }
  if (ans.swivel_moved && ans.margin >= kMarginTol) {
    AddNote(&local_note, std::string(target.swivel_rad ? "swivel " : "kept swivel ") +
                             Deg(phi_req) + " not allowed by the " + ans.blocked + "; used " +
                             Deg(ans.swivel));
  }
  // Write the joints, each within its limit.
  const Arm& arm = prob.arm();
  // (The elbow needs no check: it is always rest * AxisAngle(hinge, theta)
  // with theta clamped to the hinge range by ElbowRoots. Nor does a wrist
  // that is still the clamped start wrist, as in the common case.)
  auto put = [&](int j, const Quat& rest, const JointLimit& l, Quat q, bool check = true) {
    q.normalize();
    if (check && limits && !WithinLimit(l, rest.conjugate() * q)) {
      q = rest * ClampToLimit(l, rest.conjugate() * q);
    }
    pose->local_rotations[static_cast<size_t>(j)] = q;
    return q;
  };
  const Quat rs = put(ids.shoulder, arm.rest_s, *arm.ls, ans.rs);
  const Quat re = put(ids.elbow, arm.rest_e, *arm.le, ans.re, false);
  const Quat rw = put(ids.wrist, arm.rest_w, *arm.lw, ans.rw,
                      !(ans.rw.coeffs() == rw_clamped.coeffs()));
  const double error = (prob.Effector(rs, re, rw) - target.position_m).norm();
  if (orientation) {
    const double off = AngleBetween(prob.body().g * rs * re * rw, *orientation);
    if (off > 1e-9) AddNote(&local_note, "hand orientation off by " + Deg(off));
  }
  if (!local_note.empty()) {
    AddNote(note, name_chain ? ids.chain->name + ": " + local_note : local_note);
  }
  return error;
}

Result<ArmChain> CheckArmChain(const Skeleton& skeleton, std::string_view chain, Arm* geometry);

class AnalyticArmSolver final : public IkSolver {
 public:
  std::string_view name() const override { return "analytic"; }

  Result<IkResult> Solve(const Skeleton& skeleton, const Pose& start,
                         std::span<const IkTarget> targets,
                         const IkOptions& options) const override {
    const auto n = static_cast<size_t>(skeleton.num_joints());
    if (start.local_rotations.size() != n) {
      return Fail(ErrorCode::kInvalidArgument,
                  "start pose has " + std::to_string(start.local_rotations.size()) +
                      " joint rotations; the skeleton has " + std::to_string(n));
    }
    for (size_t j = 0; j < n; ++j) {
      if (!IsUnit(start.local_rotations[j])) {
        return Fail(ErrorCode::kInvalidArgument, "start pose rotation of joint '" +
                                                     skeleton.name(static_cast<int>(j)) +
                                                     "' is not a unit quaternion");
      }
    }
    if (!start.root_translation_m.allFinite()) {
      return Fail(ErrorCode::kInvalidArgument, "start pose root translation is not finite");
    }
    struct Prepared {
      Arm geometry;
      std::optional<Quat> orientation;
    };
    std::vector<Prepared> arms;
    arms.reserve(targets.size());
    for (const IkTarget& t : targets) {
      Arm geometry;
      auto arm = CheckArmChain(skeleton, t.chain, &geometry);
      if (!arm) return Fail(arm.error());
      if (!t.position_m.allFinite()) {
        return Fail(ErrorCode::kInvalidArgument, "target for '" + t.chain + "' is not finite");
      }
      if (t.swivel_rad && !std::isfinite(*t.swivel_rad)) {
        return Fail(ErrorCode::kInvalidArgument, "swivel for '" + t.chain + "' is not finite");
      }
      std::optional<Quat> q;
      if (t.orientation && t.orientation->coeffs().squaredNorm() != 0.0) {
        if (!IsUnit(*t.orientation)) {
          return Fail(ErrorCode::kInvalidArgument,
                      "orientation for '" + t.chain + "' is not a unit quaternion");
        }
        q = t.orientation->normalized();
      }
      for (const Prepared& prepared : arms) {
        const ArmChain& other = prepared.geometry.ids;
        for (int a : {arm->shoulder, arm->elbow, arm->wrist}) {
          if (a == other.shoulder || a == other.elbow || a == other.wrist) {
            return Fail(ErrorCode::kInvalidArgument,
                        "targets for '" + t.chain + "' and '" + other.chain->name +
                            "' move the same joints");
          }
        }
      }
      arms.push_back({geometry, q});
    }
    IkResult result;
    result.pose = start;
    for (size_t i = 0; i < targets.size(); ++i) {
      const double e = SolveTarget(skeleton, arms[i].geometry, targets[i], arms[i].orientation,
                                   options.respect_limits, targets.size() > 1, &result.pose,
                                   &result.note,
                                   &result.iterations);
      result.error_m = std::max(result.error_m, e);
    }
    result.converged = result.error_m <= options.tolerance_m;
    result.reached = result.converged;
    return result;
  }
};

}  // namespace

std::unique_ptr<IkSolver> MakeAnalyticArmSolver() {
  return std::make_unique<AnalyticArmSolver>();
}

namespace {

// FindArmChain, also giving the arm's geometry (which the check builds).
Result<ArmChain> CheckArmChain(const Skeleton& skeleton, std::string_view chain, Arm* geometry) {
  const Chain* c = skeleton.FindChain(chain);
  if (c == nullptr) {
    return Fail(ErrorCode::kNotFound, "no chain '" + std::string(chain) + "' in the skeleton");
  }
  auto unsupported = [&](const std::string& why) {
    return Fail(ErrorCode::kUnsupported,
                "chain '" + c->name + "' is not an arm for the analytic solver: " + why);
  };
  if (c->joints.size() != 3) return unsupported("it needs 3 joints (shoulder, elbow, wrist)");
  ArmChain arm{c, c->joints[0], c->joints[1], c->joints[2]};
  if (skeleton.parent(arm.elbow) != arm.shoulder || skeleton.parent(arm.wrist) != arm.elbow) {
    return unsupported("its joints must be parent and child");
  }
  const auto lim = skeleton.limits();
  if (lim[static_cast<size_t>(arm.elbow)].type != JointType::kHinge) {
    return unsupported("the elbow must have a hinge limit");
  }
  if (lim[static_cast<size_t>(arm.shoulder)].type == JointType::kHinge ||
      lim[static_cast<size_t>(arm.wrist)].type == JointType::kHinge) {
    return unsupported("shoulder and wrist must be ball or free joints");
  }
  *geometry = MakeArm(skeleton, arm);
  if (MakeLink(*geometry, geometry->t_w, false).amp < 1e-9) {
    return unsupported("the elbow does not change the shoulder-wrist distance");
  }
  return arm;
}

}  // namespace

Result<ArmChain> FindArmChain(const Skeleton& skeleton, std::string_view chain) {
  Arm geometry;
  return CheckArmChain(skeleton, chain, &geometry);
}

Result<double> GetSwivel(const Skeleton& skeleton, const Pose& pose, std::string_view chain) {
  auto arm = FindArmChain(skeleton, chain);
  if (!arm) return Fail(arm.error());
  if (pose.local_rotations.size() != static_cast<size_t>(skeleton.num_joints())) {
    return Fail(ErrorCode::kInvalidArgument, "pose does not fit the skeleton");
  }
  const Arm geometry = MakeArm(skeleton, *arm);
  return SwivelOf(geometry, pose.local_rotations[static_cast<size_t>(arm->shoulder)],
                  pose.local_rotations[static_cast<size_t>(arm->elbow)]);
}

Result<std::vector<SwivelInterval>> AllowedSwivelIntervals(const Skeleton& skeleton,
                                                           const Pose& pose,
                                                           std::string_view chain) {
  auto ids = FindArmChain(skeleton, chain);
  if (!ids) return Fail(ids.error());
  if (pose.local_rotations.size() != static_cast<size_t>(skeleton.num_joints())) {
    return Fail(ErrorCode::kInvalidArgument, "pose does not fit the skeleton");
  }
  const ArmProblem prob(skeleton, *ids, pose, true);
  const Arm& arm = prob.arm();
  const Quat rs = pose.local_rotations[static_cast<size_t>(ids->shoulder)];
  const Quat re = pose.local_rotations[static_cast<size_t>(ids->elbow)];
  const Quat qh = rs * re * pose.local_rotations[static_cast<size_t>(ids->wrist)];
  const Vec3 w = rs * (arm.t_e + re * arm.t_w);
  const Link k = MakeLink(arm, arm.t_w, true);
  // The pose's own elbow angle, and the other root for the same distance
  // (a nearly straight elbow can also bend the other way): the solver takes
  // either, so the allowed swivels are the union of both families'.
  const double theta = ElbowAngle(arm, re);
  std::array<double, 4> roots{};
  const int n = ElbowRoots(k, w.norm(), theta, &roots);
  std::vector<SwivelInterval> all;
  for (int r = -1; r < n; ++r) {
    const double t = r < 0 ? theta : roots[static_cast<size_t>(r)];
    if (r >= 0 && std::abs(t - theta) < 1e-7) continue;
    const Family f = MakeFamily(arm, k, w.normalized(), t);
    auto margin = [&](double psi) {
      const Quat s = f.Shoulder(psi);
      return std::min(prob.ShoulderMargin(s), prob.WristMargin((s * f.re).conjugate() * qh));
    };
    const std::vector<SwivelInterval> some =
        ScanIntervals(margin, r < 0 ? std::optional<double>(SwivelOf(arm, rs, re)) : std::nullopt);
    all.insert(all.end(), some.begin(), some.end());
  }
  std::sort(all.begin(), all.end(),
            [](const SwivelInterval& a, const SwivelInterval& b) { return a.lo_rad < b.lo_rad; });
  std::vector<SwivelInterval> merged;
  for (const SwivelInterval& v : all) {
    if (!merged.empty() && v.lo_rad <= merged.back().hi_rad + 1e-12) {
      merged.back().hi_rad = std::max(merged.back().hi_rad, v.hi_rad);
    } else {
      merged.push_back(v);
    }
  }
  return merged;
}

}  // namespace pb
