// Touch gestures -> IK targets and camera moves, with scripted touch frames
// and ground truth from the camera and forward kinematics.
#include "devices/touch_gestures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/ik_analytic_arm.h"
#include "core/kinematics/pose_handles.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Pt {
  double x = 0.0, y = 0.0;
};

double Dist(Pt a, Pt b) { return std::hypot(a.x - b.x, a.y - b.y); }

// A skeleton, a pose on a screen, a camera and a mapper: feeds frames and
// applies the commands, as the CLI and the studio do.
class Session {
 public:
  explicit Session(TouchGestureConfig config = DefaultTouchGestureConfig())
      : skeleton_(DefaultHumanoid()) {
    pose_ = Pose::Rest(skeleton_);
    // Both forearms forward and a little in, elbows bent: a pose whose
    // hands, elbows and swivels are all on show from the front.
    const Vec3 ls = Model(*skeleton_.FindJoint("l_shoulder"));
    const Vec3 rs = Model(*skeleton_.FindJoint("r_shoulder"));
    PoseCommand start;
    start.ik_targets.push_back(Target("l_arm", ls + Vec3(0.02, -0.32, 0.28)));
    start.ik_targets.push_back(Target("r_arm", rs + Vec3(-0.02, -0.32, 0.28)));
    auto applied = ApplyPoseCommand(skeleton_, pose_, start, nullptr);
    EXPECT_TRUE(applied && applied->reached);
    if (applied) pose_ = applied->pose;
    camera_ = Camera::Framing(Vec3(-0.6, 0.0, -0.3), Vec3(0.6, 1.8, 0.5), 400.0, 250.0, 0.9);
    auto mapper = TouchGestureMapper::Create(skeleton_, std::move(config));
    EXPECT_TRUE(mapper) << mapper.error().ToString();
    mapper_.emplace(std::move(*mapper));
  }

  static IkTarget Target(const std::string& chain, const Vec3& p) {
    IkTarget t;
    t.chain = chain;
    t.position_m = p;
    return t;
  }

  // One frame with these fingers down (id, x, y); applies the command.
  GestureOutput Frame(std::vector<TouchPoint> touches) {
    t_us_ += 10000;
    auto out = mapper_->Update(touches, t_us_, pose_, camera_);
    EXPECT_TRUE(out) << out.error().ToString();
    if (!out) return {};
    auto applied = ApplyPoseCommand(skeleton_, pose_, out->command, &camera_);
    EXPECT_TRUE(applied) << applied.error().ToString();
    if (applied) {
      pose_ = applied->pose;
      last_reached_ = applied->reached;
    }
    for (const GestureEvent& e : out->events) events_.push_back(e);
    return *out;
  }

  Vec3 Model(int joint) const {
    std::vector<Transform> models(static_cast<size_t>(skeleton_.num_joints()));
    EXPECT_TRUE(LocalToModel(skeleton_, pose_, models));
    return models[static_cast<size_t>(joint)].translation_m;
  }
  Quat ModelRotation(const std::string& joint) const {
    std::vector<Transform> models(static_cast<size_t>(skeleton_.num_joints()));
    EXPECT_TRUE(LocalToModel(skeleton_, pose_, models));
    return models[static_cast<size_t>(*skeleton_.FindJoint(joint))].rotation;
  }
  Vec3 Joint(const std::string& name) const { return Model(*skeleton_.FindJoint(name)); }
  Vec3 Effector(const std::string& chain) const {
    return EffectorPosition(skeleton_, *skeleton_.FindChain(chain), pose_);
  }
  Pt OnScreen(const Vec3& p) const {
    auto s = camera_.Project(p);
    EXPECT_TRUE(s);
    return s ? Pt{s->x_mm, s->y_mm} : Pt{};
  }
  double Depth(const Vec3& p) const { return camera_.Depth(p); }
  double Swivel(const std::string& chain) const {
    auto s = GetSwivel(skeleton_, pose_, chain);
    EXPECT_TRUE(s);
    return s ? *s : 0.0;
  }

  const Skeleton& skeleton() const { return skeleton_; }
  const Pose& pose() const { return pose_; }
  Pose& pose() { return pose_; }
  Camera& camera() { return camera_; }
  const std::vector<GestureEvent>& events() const { return events_; }
  bool last_reached() const { return last_reached_; }

  // The events of one kind, in order.
  std::vector<GestureEvent> Events(GestureKind kind) const {
    std::vector<GestureEvent> out;
    for (const GestureEvent& e : events_) {
      if (e.kind == kind) out.push_back(e);
    }
    return out;
  }

 private:
  Skeleton skeleton_;
  Pose pose_;
  Camera camera_;
  std::optional<TouchGestureMapper> mapper_;
  std::vector<GestureEvent> events_;
  int64_t t_us_ = 0;
  bool last_reached_ = false;
};

TouchPoint Touch(int64_t id, Pt p) { return TouchPoint{id, p.x, p.y}; }

bool SameRotations(const Pose& a, const Pose& b, const std::vector<std::string>& joints,
                   const Skeleton& s) {
  for (const std::string& j : joints) {
    const auto u = static_cast<size_t>(*s.FindJoint(j));
    if (AngleBetween(a.local_rotations[u], b.local_rotations[u]) > 1e-12) return false;
  }
  return true;
}

const std::vector<std::string> kRightArm = {"r_shoulder", "r_elbow", "r_wrist"};
const std::vector<std::string> kLeftArm = {"l_shoulder", "l_elbow", "l_wrist"};

TEST(TouchGestures, OneFingerDragsAHandInTheScreenPlane) {
  Session s;
  const Pose start = s.pose();
  const Pt hand0 = s.OnScreen(s.Effector("l_arm"));
  const double depth0 = s.Depth(s.Effector("l_arm"));
  // The left hand is on the screen's right (the figure faces the viewer).
  EXPECT_GT(hand0.x, 200.0);
  s.Frame({Touch(7, hand0)});
  double worst = 0.0;
  Pt finger = hand0;
  for (int i = 1; i <= 10; ++i) {
    finger = Pt{hand0.x + 2.5 * i, hand0.y - 3.0 * i};
    s.Frame({Touch(7, finger)});
    ASSERT_TRUE(s.last_reached()) << i;
    const Vec3 e = s.Effector("l_arm");
    worst = std::max(worst, Dist(s.OnScreen(e), finger));
    EXPECT_NEAR(s.Depth(e), depth0, 1e-6) << "stays in the plane parallel to the screen";
  }
  EXPECT_LT(worst, 0.5) << "the hand sits under the finger";
  std::cout << "[measured] drag: hand vs finger on screen, worst " << worst << " mm\n";
  EXPECT_TRUE(SameRotations(start, s.pose(), kRightArm, s.skeleton())) << "the other arm stays";

  const auto drags = s.Events(GestureKind::kHandDrag);
  ASSERT_GE(drags.size(), 2u);
  EXPECT_EQ(drags.front().phase, GesturePhase::kBegan);
  EXPECT_EQ(drags.front().handle, "l_wrist");
  EXPECT_EQ(drags.front().chain, "l_arm");
  EXPECT_EQ(drags.back().phase, GesturePhase::kChanged);
  EXPECT_NEAR(drags.back().x_mm, finger.x, 1e-9);
  EXPECT_NEAR(drags.back().y_mm, finger.y, 1e-9);
  EXPECT_NEAR(drags.back().value, std::hypot(25.0, 30.0), 1e-9);

  // Lifting the finger ends the drag; the arm then stays where it is.
  const Pose held = s.pose();
  auto out = s.Frame({});
  EXPECT_TRUE(out.command.ik_targets.empty());
  ASSERT_EQ(out.events.size(), 1u);
  EXPECT_EQ(out.events[0].kind, GestureKind::kHandDrag);
  EXPECT_EQ(out.events[0].phase, GesturePhase::kEnded);
  EXPECT_EQ(out.events[0].fingers, std::vector<int64_t>{7});
  EXPECT_NEAR(out.events[0].x_mm, finger.x, 1e-9);
  EXPECT_TRUE(SameRotations(held, s.pose(), kLeftArm, s.skeleton()));
  EXPECT_TRUE(s.Frame({}).events.empty());
}

TEST(TouchGestures, AnUnreachableTargetLeavesTheHandAsCloseAsItGets) {
  Session s;
  const Pt hand0 = s.OnScreen(s.Effector("l_arm"));
  s.Frame({Touch(1, hand0)});
  const Pt far{hand0.x + 150.0, hand0.y - 60.0};  // well beyond the arm's reach
  auto out = s.Frame({Touch(1, far)});
  ASSERT_EQ(out.command.ik_targets.size(), 1u);
  EXPECT_LT(Dist(s.OnScreen(out.command.ik_targets[0].position_m), far), 1e-6)
      << "the target is under the finger";
  EXPECT_FALSE(s.last_reached());
  const Pt now = s.OnScreen(s.Effector("l_arm"));
  EXPECT_GT(now.x, hand0.x + 10.0) << "the hand reaches toward the finger";
  // Coming back into reach puts the hand under the finger again.
  const Pt near{hand0.x + 10.0, hand0.y - 20.0};
  s.Frame({Touch(1, near)});
  EXPECT_TRUE(s.last_reached());
  EXPECT_LT(Dist(s.OnScreen(s.Effector("l_arm")), near), 0.5);
}

TEST(TouchGestures, DragsWorkFromAnyViewAndInOrthographic) {
  for (bool ortho : {false, true}) {
    Session s;
    s.camera().yaw_rad = 35.0 * kDeg;
    s.camera().pitch_rad = 20.0 * kDeg;
    if (ortho) {
      s.camera().projection = Projection::kOrthographic;
      s.camera().ortho_height_m = 2.2;
    }
    const Pt h0 = s.OnScreen(s.Effector("r_arm"));
    const double depth0 = s.Depth(s.Effector("r_arm"));
    s.Frame({Touch(1, h0)});
    const Pt f{h0.x - 12.0, h0.y - 9.0};
    auto out = s.Frame({Touch(1, f)});
    ASSERT_EQ(out.command.ik_targets.size(), 1u) << ortho;
    EXPECT_EQ(out.command.ik_targets[0].chain, "r_arm");
    ASSERT_TRUE(s.last_reached()) << ortho;
    EXPECT_LT(Dist(s.OnScreen(s.Effector("r_arm")), f), 0.5) << ortho;
    EXPECT_NEAR(s.Depth(s.Effector("r_arm")), depth0, 1e-6) << ortho;
  }
}

TEST(TouchGestures, TheGrabOffsetIsKept) {
  Session s;
  const Pt hand0 = s.OnScreen(s.Effector("l_arm"));
  const Pt grab{hand0.x + 4.0, hand0.y + 3.0};  // on the hand, off its centre
  s.Frame({Touch(1, grab)});
  s.Frame({Touch(1, Pt{grab.x - 15.0, grab.y + 10.0})});
  const Pt now = s.OnScreen(s.Effector("l_arm"));
  EXPECT_LT(Dist(now, Pt{hand0.x - 15.0, hand0.y + 10.0}), 0.5);
}

TEST(TouchGestures, PinchMovesTheHandInDepth) {
  Session s;
  const Pt a = s.OnScreen(s.Effector("l_arm"));
  const double depth0 = s.Depth(s.Effector("l_arm"));
  const Pt b{a.x + 30.0, a.y - 25.0};  // empty space near the hand
  s.Frame({Touch(1, a)});
  s.Frame({Touch(1, a), Touch(2, b)});
  EXPECT_TRUE(s.Events(GestureKind::kHandPinch).empty());
  // Spread the fingers from 39.05 mm to 1.4 times that.
  const double d0 = std::hypot(30.0, 25.0);
  for (int i = 1; i <= 8; ++i) {
    const double k = 1.0 + 0.05 * i;
    s.Frame({Touch(1, a), Touch(2, Pt{a.x + 30.0 * k, a.y - 25.0 * k})});
  }
  ASSERT_TRUE(s.last_reached());
  const Vec3 e = s.Effector("l_arm");
  const double want_depth = depth0 - 0.005 * (1.4 * d0 - d0);  // spreading brings it closer
  EXPECT_NEAR(s.Depth(e), want_depth, 1e-4);
  EXPECT_LT(Dist(s.OnScreen(e), a), 0.5) << "the hand stays under the first finger";
  const auto pinches = s.Events(GestureKind::kHandPinch);
  ASSERT_FALSE(pinches.empty());
  EXPECT_EQ(pinches.front().phase, GesturePhase::kBegan);
  EXPECT_EQ((pinches.front().fingers), (std::vector<int64_t>{1, 2}));
  EXPECT_NEAR(pinches.back().value, 1.4, 0.02 * 1.4);
  std::cout << "[measured] pinch scale " << pinches.back().value << " (want 1.4), depth "
            << s.Depth(e) - depth0 << " m (want " << want_depth - depth0 << ")\n";
  EXPECT_TRUE(s.Events(GestureKind::kHandRotate).empty()) << "no rotation in a straight pinch";
  EXPECT_TRUE(s.Events(GestureKind::kCameraZoom).empty());

  // The second finger lifts: the pinch ends, the hand stays at its depth and
  // the first finger drags on.
  auto out = s.Frame({Touch(1, a)});
  ASSERT_FALSE(out.events.empty());
  EXPECT_EQ(out.events[0].kind, GestureKind::kHandPinch);
  EXPECT_EQ(out.events[0].phase, GesturePhase::kEnded);
  s.Frame({Touch(1, Pt{a.x - 10.0, a.y})});
  EXPECT_NEAR(s.Depth(s.Effector("l_arm")), want_depth, 1e-4);
  EXPECT_LT(Dist(s.OnScreen(s.Effector("l_arm")), Pt{a.x - 10.0, a.y}), 0.5);

  // Pinching in pushes the hand away.
  Session p;
  const Pt pa = p.OnScreen(p.Effector("l_arm"));
  const double pd0 = p.Depth(p.Effector("l_arm"));
  p.Frame({Touch(1, pa)});
  p.Frame({Touch(1, pa), Touch(2, Pt{pa.x + 40.0, pa.y})});
  p.Frame({Touch(1, pa), Touch(2, Pt{pa.x + 28.0, pa.y})});
  EXPECT_NEAR(p.Depth(p.Effector("l_arm")) - pd0, 0.005 * 12.0, 1e-4);
  EXPECT_NEAR(p.Events(GestureKind::kHandPinch).back().value, 0.7, 0.7 * 0.02);
}

TEST(TouchGestures, ASecondFingerOnTheHandItselfJoinsIt) {
  TouchGestureConfig config = DefaultTouchGestureConfig();
  config.second_finger_radius_mm = 0.0;  // only a hit on the hand joins it
  Session s(config);
  const Pt a = s.OnScreen(s.Effector("l_arm"));
  const double depth0 = s.Depth(s.Effector("l_arm"));
  s.Frame({Touch(1, a)});
  s.Frame({Touch(1, a), Touch(2, Pt{a.x + 8.0, a.y})});  // within hit_radius_mm
  s.Frame({Touch(1, a), Touch(2, Pt{a.x + 24.0, a.y})});  // spread to 3x
  ASSERT_FALSE(s.Events(GestureKind::kHandPinch).empty());
  EXPECT_NEAR(s.Events(GestureKind::kHandPinch).back().value, 3.0, 0.06);
  EXPECT_NEAR(s.Depth(s.Effector("l_arm")) - depth0, -0.005 * 16.0, 1e-4);
  EXPECT_TRUE(s.Events(GestureKind::kCameraOrbit).empty());

  // Far from the hand, with second_finger_radius_mm 0, the finger orbits.
  Session o(config);
  const Pt oa = o.OnScreen(o.Effector("l_arm"));
  o.Frame({Touch(1, oa)});
  o.Frame({Touch(1, oa), Touch(2, Pt{oa.x + 30.0, oa.y})});
  EXPECT_EQ(o.Events(GestureKind::kCameraOrbit).size(), 1u);
}

TEST(TouchGestures, TwoFingersRotatingRollTheWristAboutTheForearm) {
  Session s;
  const Pt a = s.OnScreen(s.Effector("l_arm"));
  const Vec3 e0 = s.Effector("l_arm");
  const Vec3 forearm = (s.Joint("l_wrist") - s.Joint("l_elbow")).normalized();
  const Quat hand0 = s.ModelRotation("l_wrist");
  auto b_at = [&](double deg) {
    // 35 mm from the first finger, turning counter-clockwise on the screen.
    return Pt{a.x + 35.0 * std::cos(deg * kDeg), a.y - 35.0 * std::sin(deg * kDeg)};
  };
  s.Frame({Touch(1, a)});
  s.Frame({Touch(1, a), Touch(2, b_at(20.0))});
  for (int deg = 25; deg <= 50; deg += 5) s.Frame({Touch(1, a), Touch(2, b_at(deg))});
  ASSERT_TRUE(s.last_reached());
  // 30 degrees counter-clockwise -> 30 degrees right-handed about elbow->wrist.
  const Quat rel = s.ModelRotation("l_wrist") * hand0.conjugate();
  const Eigen::AngleAxisd aa(rel);
  const double roll_deg = aa.angle() / kDeg * (aa.axis().dot(forearm) >= 0 ? 1.0 : -1.0);
  EXPECT_NEAR(roll_deg, 30.0, 1.0);
  EXPECT_GT(std::abs(aa.axis().dot(forearm)), 0.999) << "about the forearm";
  const auto rotations = s.Events(GestureKind::kHandRotate);
  ASSERT_FALSE(rotations.empty());
  EXPECT_EQ(rotations.front().phase, GesturePhase::kBegan);
  EXPECT_NEAR(rotations.back().value, 30.0, 1.0);
  std::cout << "[measured] rotate event " << rotations.back().value << " deg, hand roll "
            << roll_deg << " deg (want 30)\n";
  EXPECT_TRUE(s.Events(GestureKind::kHandPinch).empty()) << "the distance did not change";
  EXPECT_LT((s.Effector("l_arm") - e0).norm(), 1e-6) << "rolling does not move the hand";

  // Clockwise turns it back the other way.
  for (int deg = 45; deg >= -10; deg -= 5) s.Frame({Touch(1, a), Touch(2, b_at(deg))});
  const Eigen::AngleAxisd back(s.ModelRotation("l_wrist") * hand0.conjugate());
  EXPECT_NEAR(back.angle() / kDeg * (back.axis().dot(forearm) >= 0 ? 1.0 : -1.0), -30.0, 1.0);

  // A lifted second finger ends the rotation; the hand keeps its roll.
  const Quat rolled = s.ModelRotation("l_wrist");
  auto out = s.Frame({Touch(1, a)});
  ASSERT_FALSE(out.events.empty());
  EXPECT_EQ(out.events[0].kind, GestureKind::kHandRotate);
  EXPECT_EQ(out.events[0].phase, GesturePhase::kEnded);
  EXPECT_FALSE(out.command.ik_targets.at(0).orientation.has_value());
  EXPECT_LE(AngleBetween(rolled, s.ModelRotation("l_wrist")), 1e-6);
}

// Real panels move the other finger in the frame one finger lifts (the
// Wacom ISDv4 recording of touch_recordings_test.cc does): the lifted
// finger has no new position, so that frame makes no pinch or turn, and the
// gestures end with the values they had.
TEST(TouchGestures, AFingerLiftingWhileItsPartnerMovesAddsNoPinchOrTurn) {
  // The first finger lifts while the second closes in on where it was.
  Session s;
  const Pt a = s.OnScreen(s.Effector("l_arm"));
  const double depth0 = s.Depth(s.Effector("l_arm"));
  const Pt b{a.x + 30.0, a.y - 20.0};
  s.Frame({Touch(1, a)});
  s.Frame({Touch(1, a), Touch(2, b)});
  s.Frame({Touch(1, a), Touch(2, Pt{b.x + 1.0, b.y})});  // below both thresholds
  s.Frame({Touch(2, Pt{b.x - 12.0, b.y + 8.0})});       // 1 lifts, 2 moves 14 mm
  EXPECT_TRUE(s.Events(GestureKind::kHandPinch).empty()) << "no pinch, not even an end";
  EXPECT_TRUE(s.Events(GestureKind::kHandRotate).empty());
  EXPECT_NEAR(s.Depth(s.Effector("l_arm")), depth0, 1e-6) << "the hand keeps its depth";
  // The second finger drags on from there.
  const Pt held = s.OnScreen(s.Effector("l_arm"));
  s.Frame({Touch(2, Pt{b.x - 7.0, b.y + 8.0})});
  EXPECT_LT(Dist(s.OnScreen(s.Effector("l_arm")), Pt{held.x + 5.0, held.y}), 0.5);

  // A rotation: the second finger lifts while the first moves toward it.
  Session r;
  const Pt ra = r.OnScreen(r.Effector("l_arm"));
  auto b_at = [&](double deg) {
    return Pt{ra.x + 35.0 * std::cos(deg * kDeg), ra.y - 35.0 * std::sin(deg * kDeg)};
  };
  r.Frame({Touch(1, ra)});
  r.Frame({Touch(1, ra), Touch(2, b_at(0.0))});
  for (int deg = 5; deg <= 20; deg += 5) r.Frame({Touch(1, ra), Touch(2, b_at(deg))});
  const double depth1 = r.Depth(r.Effector("l_arm"));
  const Pt moved{ra.x + 10.0, ra.y - 8.0};
  r.Frame({Touch(1, moved)});  // 2 lifts, 1 moves 13 mm
  const auto rotations = r.Events(GestureKind::kHandRotate);
  ASSERT_GE(rotations.size(), 2u);
  EXPECT_EQ(rotations.back().phase, GesturePhase::kEnded);
  EXPECT_NEAR(rotations.back().value, 20.0, 1e-9) << "ends at the last turn the fingers made";
  EXPECT_TRUE(r.Events(GestureKind::kHandPinch).empty());
  EXPECT_NEAR(r.Depth(r.Effector("l_arm")), depth1, 1e-6);
  EXPECT_LT(Dist(r.OnScreen(r.Effector("l_arm")), moved), 0.5) << "the first finger drags on";
}

TEST(TouchGestures, AFingerOnTheElbowDragsTheSwivel) {
  Session s;
  const Vec3 hand_pos = s.Effector("l_arm");
  const Quat hand_rot = s.ModelRotation("l_wrist");
  const double swivel0 = s.Swivel("l_arm");
  const Pt elbow = s.OnScreen(s.Joint("l_elbow"));
  // Ground truth for the direction: where the elbow goes on screen when the
  // swivel grows a little.
  auto nudged = SetSwivel(s.skeleton(), s.pose(), "l_arm", swivel0 + 0.02);
  ASSERT_TRUE(nudged);
  std::vector<Transform> models(static_cast<size_t>(s.skeleton().num_joints()));
  ASSERT_TRUE(LocalToModel(s.skeleton(), nudged->pose, models));
  const Pt moved = s.OnScreen(models[static_cast<size_t>(*s.skeleton().FindJoint("l_elbow"))]
                                  .translation_m);
  const double len = Dist(moved, elbow);
  ASSERT_GT(len, 0.05);
  const Pt dir{(moved.x - elbow.x) / len, (moved.y - elbow.y) / len};

  s.Frame({Touch(3, elbow)});
  for (int i = 1; i <= 5; ++i) {
    s.Frame({Touch(3, Pt{elbow.x + dir.x * 2.0 * i, elbow.y + dir.y * 2.0 * i})});
  }
  // 10 mm at 0.02 rad/mm: +0.2 rad.
  const double swivel1 = s.Swivel("l_arm");
  EXPECT_NEAR(swivel1 - swivel0, 0.2, 1.0 * kDeg);
  std::cout << "[measured] swivel change " << (swivel1 - swivel0) / kDeg << " deg (want "
            << 0.2 / kDeg << ")\n";
  EXPECT_LT((s.Effector("l_arm") - hand_pos).norm(), 1e-5) << "the hand stays put";
  EXPECT_LE(AngleBetween(hand_rot, s.ModelRotation("l_wrist")), 1e-4);
  const Pt elbow1 = s.OnScreen(s.Joint("l_elbow"));
  EXPECT_GT((elbow1.x - elbow.x) * dir.x + (elbow1.y - elbow.y) * dir.y, 2.0)
      << "the elbow follows the finger";
  const auto swivels = s.Events(GestureKind::kElbowSwivel);
  ASSERT_GE(swivels.size(), 2u);
  EXPECT_EQ(swivels.front().handle, "l_elbow");
  EXPECT_NEAR(swivels.back().value, 0.2 / kDeg, 0.05);
  EXPECT_TRUE(s.Events(GestureKind::kHandDrag).empty());

  // The other way decreases it.
  for (int i = 4; i >= -5; --i) {
    s.Frame({Touch(3, Pt{elbow.x + dir.x * 2.0 * i, elbow.y + dir.y * 2.0 * i})});
  }
  EXPECT_NEAR(s.Swivel("l_arm") - swivel0, -0.2, 1.0 * kDeg);
  auto out = s.Frame({});
  ASSERT_EQ(out.events.size(), 1u);
  EXPECT_EQ(out.events[0].phase, GesturePhase::kEnded);
  EXPECT_TRUE(out.command.ik_targets.empty());
}

TEST(TouchGestures, BothHandsAtOnceAreIndependent) {
  Session s;
  const Pt l0 = s.OnScreen(s.Effector("l_arm"));
  const Pt r0 = s.OnScreen(s.Effector("r_arm"));
  const double ld = s.Depth(s.Effector("l_arm")), rd = s.Depth(s.Effector("r_arm"));
  s.Frame({Touch(10, l0), Touch(11, r0)});
  double worst = 0.0;
  for (int i = 1; i <= 8; ++i) {
    const Pt l{l0.x + 3.0 * i, l0.y - 2.0 * i};
    const Pt r{r0.x - 1.0 * i, r0.y + 2.5 * i};
    auto out = s.Frame({Touch(10, l), Touch(11, r)});
    ASSERT_EQ(out.command.ik_targets.size(), 2u);
    EXPECT_TRUE(out.command.camera.empty());
    ASSERT_TRUE(s.last_reached());
    worst = std::max({worst, Dist(s.OnScreen(s.Effector("l_arm")), l),
                      Dist(s.OnScreen(s.Effector("r_arm")), r)});
  }
  EXPECT_LT(worst, 0.5);
  std::cout << "[measured] bimanual drag: worst " << worst << " mm\n";
  EXPECT_NEAR(s.Depth(s.Effector("l_arm")), ld, 1e-6);
  EXPECT_NEAR(s.Depth(s.Effector("r_arm")), rd, 1e-6);
  // The right hand lifts; the left one carries on alone.
  const Pose before = s.pose();
  auto out = s.Frame({Touch(10, Pt{l0.x, l0.y})});
  ASSERT_EQ(out.command.ik_targets.size(), 1u);
  EXPECT_EQ(out.command.ik_targets[0].chain, "l_arm");
  EXPECT_TRUE(SameRotations(before, s.pose(), kRightArm, s.skeleton()));
  EXPECT_LT(Dist(s.OnScreen(s.Effector("l_arm")), l0), 0.5);
  int ends = 0;
  for (const GestureEvent& e : out.events) {
    if (e.phase == GesturePhase::kEnded) {
      ++ends;
      EXPECT_EQ(e.handle, "r_wrist");
    }
  }
  EXPECT_EQ(ends, 1);
}

TEST(TouchGestures, AHandAndItsElbowCombineIntoOneTarget) {
  Session s;
  const Pt hand = s.OnScreen(s.Effector("l_arm"));
  const Pt elbow = s.OnScreen(s.Joint("l_elbow"));
  const double swivel0 = s.Swivel("l_arm");
  s.Frame({Touch(1, hand), Touch(2, elbow)});
  auto out = s.Frame({Touch(1, Pt{hand.x + 5.0, hand.y}), Touch(2, Pt{elbow.x + 8.0, elbow.y})});
  ASSERT_EQ(out.command.ik_targets.size(), 1u);
  EXPECT_TRUE(out.command.ik_targets[0].swivel_rad.has_value());
  EXPECT_LT(Dist(s.OnScreen(s.Effector("l_arm")), Pt{hand.x + 5.0, hand.y}), 0.5);
  EXPECT_GT(std::abs(s.Swivel("l_arm") - swivel0), 0.5 * kDeg);
  // The hand finger lifts, the elbow stays held: the hand stays where the
  // finger left it.
  const Pt left = s.OnScreen(s.Effector("l_arm"));
  s.Frame({Touch(2, Pt{elbow.x + 8.0, elbow.y})});
  s.Frame({Touch(2, Pt{elbow.x + 9.0, elbow.y})});
  EXPECT_LT(Dist(s.OnScreen(s.Effector("l_arm")), left), 0.5);
  EXPECT_GT(Dist(left, hand), 4.0) << "so a snap back would show";
}

TEST(TouchGestures, OneFingerOnEmptySpaceOrbitsTheCamera) {
  Session s;
  const Pose start = s.pose();
  const Camera cam0 = s.camera();
  const Pt p{20.0, 20.0};  // the top-left corner: no handle
  s.Frame({Touch(5, p)});
  for (int i = 1; i <= 5; ++i) {
    auto out = s.Frame({Touch(5, Pt{p.x + 10.0 * i, p.y + 4.0 * i})});
    EXPECT_TRUE(out.command.ik_targets.empty());
  }
  // 50 mm right, 20 mm down at 0.01 rad/mm: yaw -0.5, pitch +0.2.
  EXPECT_NEAR(s.camera().yaw_rad - cam0.yaw_rad, -0.5, 1e-9);
  EXPECT_NEAR(s.camera().pitch_rad - cam0.pitch_rad, 0.2, 1e-9);
  EXPECT_VEC3_NEAR(cam0.target_m, s.camera().target_m, 1e-12);
  EXPECT_TRUE(SameRotations(start, s.pose(), kLeftArm, s.skeleton()));
  EXPECT_TRUE(SameRotations(start, s.pose(), kRightArm, s.skeleton()));
  const auto orbits = s.Events(GestureKind::kCameraOrbit);
  ASSERT_EQ(orbits.size(), 6u);
  EXPECT_EQ(orbits.front().phase, GesturePhase::kBegan);
  EXPECT_TRUE(orbits.front().handle.empty());
  EXPECT_NEAR(orbits.back().value, std::hypot(50.0, 20.0), 1e-9);
  // Lifting ends it: the camera stops.
  auto out = s.Frame({});
  ASSERT_EQ(out.events.size(), 1u);
  EXPECT_EQ(out.events[0].phase, GesturePhase::kEnded);
  EXPECT_TRUE(out.command.empty());
}

TEST(TouchGestures, TwoFingersOnEmptySpacePanAndZoom) {
  Session s;
  const Vec3 target0 = s.camera().target_m;
  const Pt t0 = s.OnScreen(target0);
  const Pt a{30.0, 30.0}, b{70.0, 30.0};
  s.Frame({Touch(1, a), Touch(2, b)});
  for (int i = 1; i <= 4; ++i) {
    s.Frame({Touch(1, Pt{a.x + 5.0 * i, a.y + 2.5 * i}), Touch(2, Pt{b.x + 5.0 * i, b.y + 2.5 * i})});
  }
  // The scene at the target's depth followed the fingers: 20 mm right, 10 down.
  const Pt t1 = s.OnScreen(target0);
  EXPECT_NEAR(t1.x - t0.x, 20.0, 1e-6);
  EXPECT_NEAR(t1.y - t0.y, 10.0, 1e-6);
  EXPECT_TRUE(s.Events(GestureKind::kCameraZoom).empty());
  EXPECT_FALSE(s.Events(GestureKind::kCameraPan).empty());

  // Spread from 40 mm to 60 mm about the midpoint: zoom in by 1.5.
  const double dist0 = s.camera().distance_m;
  const Pt m{70.0, 40.0};
  for (int i = 0; i <= 5; ++i) {
    const double half = 20.0 + 2.0 * i;
    s.Frame({Touch(1, Pt{m.x - half, m.y}), Touch(2, Pt{m.x + half, m.y})});
  }
  const double zoom = dist0 / s.camera().distance_m;
  EXPECT_NEAR(zoom, 1.5, 0.02 * 1.5);
  const auto zooms = s.Events(GestureKind::kCameraZoom);
  ASSERT_FALSE(zooms.empty());
  EXPECT_EQ(zooms.front().phase, GesturePhase::kBegan);
  EXPECT_NEAR(zooms.back().value, 1.5, 0.02 * 1.5);
  std::cout << "[measured] camera zoom " << zoom << " (want 1.5), pan " << t1.x - t0.x << ", "
            << t1.y - t0.y << " mm (want 20, 10)\n";
  for (const GestureEvent& e : s.events()) EXPECT_TRUE(e.chain.empty());
}

TEST(TouchGestures, APanFingerLiftingWhileTheOtherMovesMovesNoCamera) {
  Session s;
  const Pt a{30.0, 30.0}, b{70.0, 30.0};
  s.Frame({Touch(1, a), Touch(2, b)});
  s.Frame({Touch(1, Pt{a.x + 2, a.y}), Touch(2, Pt{b.x + 2, b.y})});
  const Camera before = s.camera();
  // 1 lifts while 2 jumps 15 mm toward it: no pan by the half-jump, no zoom.
  auto out = s.Frame({Touch(2, Pt{b.x - 13, b.y})});
  EXPECT_EQ(out.command.camera.pan_x_mm, 0.0);
  EXPECT_EQ(out.command.camera.zoom_factor, 1.0);
  EXPECT_EQ(s.camera().target_m, before.target_m);
  EXPECT_EQ(s.camera().distance_m, before.distance_m);
  EXPECT_TRUE(s.Events(GestureKind::kCameraZoom).empty());
  // The remaining finger orbits from where it is now.
  out = s.Frame({Touch(2, Pt{b.x - 3, b.y})});
  EXPECT_NEAR(out.command.camera.orbit_yaw_rad,
              -DefaultTouchGestureConfig().orbit_gain_rad_per_mm * 10.0, 1e-12);
}

TEST(TouchGestures, BothPanFingersLiftingAtOnceEndThePanAndBeginNothing) {
  Session s;
  const Pt a{30.0, 30.0}, b{70.0, 30.0};
  s.Frame({Touch(1, a), Touch(2, b)});
  s.Frame({Touch(1, Pt{a.x + 10, a.y}), Touch(2, Pt{b.x + 10, b.y})});
  const auto out = s.Frame({});
  ASSERT_FALSE(out.events.empty());
  for (const GestureEvent& e : out.events) {
    EXPECT_EQ(e.phase, GesturePhase::kEnded) << "no gesture begins on a lifted finger";
  }
  EXPECT_TRUE(s.Frame({}).events.empty());
  // Every gesture that began has ended.
  int open = 0;
  for (const GestureEvent& e : s.events()) {
    open += e.phase == GesturePhase::kBegan ? 1 : e.phase == GesturePhase::kEnded ? -1 : 0;
  }
  EXPECT_EQ(open, 0);
}

TEST(TouchGestures, AThirdFingerOnEmptySpaceIsIgnored) {
  Session s;
  const Camera cam0 = s.camera();
  s.Frame({Touch(1, Pt{20, 20}), Touch(2, Pt{60, 20}), Touch(3, Pt{20, 200})});
  auto out = s.Frame({Touch(1, Pt{20, 20}), Touch(2, Pt{60, 20}), Touch(3, Pt{80, 220})});
  EXPECT_TRUE(out.command.empty());
  EXPECT_EQ(s.camera().yaw_rad, cam0.yaw_rad);
}

TEST(TouchGestures, FramesFromTheAssemblerUseTheDeviceMillimetres) {
  Session s;
  auto mapper = TouchGestureMapper::Create(s.skeleton(), DefaultTouchGestureConfig());
  ASSERT_TRUE(mapper);
  TouchAxes axes;
  axes.x = EvdevAbsInfo{};
  axes.y = EvdevAbsInfo{};
  axes.x.maximum = 4000;
  axes.x.resolution = 10;
  axes.y.maximum = 2500;
  axes.y.resolution = 10;
  const Pt hand = s.OnScreen(s.Effector("l_arm"));
  TouchFrame f;
  TouchContact c;
  c.id = 4;
  c.x = static_cast<int32_t>(std::lround(hand.x * 10.0));
  c.y = static_cast<int32_t>(std::lround(hand.y * 10.0));
  f.contacts.push_back(c);
  auto out = mapper->Update(f, axes, s.pose(), s.camera());
  ASSERT_TRUE(out);
  ASSERT_EQ(out->events.size(), 1u);
  EXPECT_EQ(out->events[0].kind, GestureKind::kHandDrag);
  EXPECT_NEAR(out->events[0].x_mm, hand.x, 0.1);
}

// --- configuration ----------------------------------------------------------

TEST(TouchGestureConfig, TheShippedExampleIsTheBuiltInDefault) {
  const std::string path = std::string(PB_SOURCE_DIR) + "/examples/touch-gestures.json";
  auto c = LoadTouchGestureConfig(path);
  ASSERT_TRUE(c) << c.error().ToString();
  TouchGestureConfig want = DefaultTouchGestureConfig();
  want.source = path;
  EXPECT_EQ(*c, want);
  EXPECT_EQ(c->handles.size(), 4u);
  EXPECT_EQ(c->handles[1].role, HandleRole::kSwivel);
}

TEST(TouchGestureConfig, KeysOverrideTheDefaults) {
  auto c = ParseTouchGestureConfig(R"({"version": 1, "hit_radius_mm": 20,
      "handles": [{"joint": "r_wrist", "chain": "r_arm", "role": "effector"}]})");
  ASSERT_TRUE(c) << c.error().ToString();
  EXPECT_EQ(c->hit_radius_mm, 20.0);
  EXPECT_EQ(c->swivel_gain_rad_per_mm, DefaultTouchGestureConfig().swivel_gain_rad_per_mm);
  ASSERT_EQ(c->handles.size(), 1u);
  EXPECT_EQ(c->handles[0].joint, "r_wrist");
  // Only the right hand is a handle now: the left hand is empty space.
  Session s(*c);
  s.Frame({Touch(1, s.OnScreen(s.Effector("l_arm")))});
  EXPECT_EQ(s.Events(GestureKind::kCameraOrbit).size(), 1u);
}

TEST(TouchGestureConfig, ErrorsSayWhereAndWhat) {
  auto bad_json = ParseTouchGestureConfig("{\n  \"version\": 1,\n  \"hit_radius_mm\": ,\n}", "g.json");
  ASSERT_FALSE(bad_json);
  EXPECT_EQ(bad_json.error().code, ErrorCode::kParse);
  EXPECT_EQ(bad_json.error().line, 3);
  EXPECT_EQ(bad_json.error().ToString().rfind("g.json:3:", 0), 0u) << bad_json.error().ToString();

  auto role = ParseTouchGestureConfig(
      R"({"version": 1, "handles": [{"joint": "l_wrist", "chain": "l_arm", "role": "effector"},
          {"joint": "l_elbow", "chain": "l_arm", "role": "twist"}]})",
      "g.json");
  ASSERT_FALSE(role);
  EXPECT_EQ(role.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(role.error().element_path, "/handles/1/role");
  EXPECT_EQ(role.error().ToString(),
            "g.json: unknown role \"twist\" (known: effector, swivel) (element /handles/1/role)");

  auto key = ParseTouchGestureConfig(R"({"version": 1, "hit_radius": 3})");
  ASSERT_FALSE(key);
  EXPECT_EQ(key.error().element_path, "/hit_radius");
  EXPECT_NE(key.error().message.find("unknown key \"hit_radius\""), std::string::npos);

  auto type = ParseTouchGestureConfig(R"({"version": 1, "pan_gain": "1"})");
  ASSERT_FALSE(type);
  EXPECT_EQ(type.error().element_path, "/pan_gain");
  auto negative = ParseTouchGestureConfig(R"({"version": 1, "hit_radius_mm": -1})");
  ASSERT_FALSE(negative);
  EXPECT_EQ(negative.error().message, "hit_radius_mm must be > 0");
  auto version = ParseTouchGestureConfig(R"({"hit_radius_mm": 1})");
  ASSERT_FALSE(version);
  EXPECT_EQ(version.error().element_path, "/version");
  auto missing = ParseTouchGestureConfig(R"({"version": 1, "handles": [{"joint": "l_wrist"}]})");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().element_path, "/handles/0/chain");
  EXPECT_FALSE(LoadTouchGestureConfig("/nonexistent/touch.json"));

  // Binding to the skeleton: located in the config too.
  const Skeleton skel = DefaultHumanoid();
  auto unknown = ParseTouchGestureConfig(
      R"({"version": 1, "handles": [{"joint": "l_hand", "chain": "l_arm", "role": "effector"}]})",
      "g.json");
  ASSERT_TRUE(unknown);
  auto m = TouchGestureMapper::Create(skel, *unknown);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(m.error().ToString(),
            "g.json: the skeleton has no joint \"l_hand\" (element /handles/0/joint)");
  auto outside = ParseTouchGestureConfig(
      R"({"version": 1, "handles": [{"joint": "l_knee", "chain": "l_arm", "role": "swivel"}]})");
  ASSERT_TRUE(outside);
  auto m2 = TouchGestureMapper::Create(skel, *outside);
  ASSERT_FALSE(m2);
  EXPECT_EQ(m2.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(m2.error().element_path, "/handles/0/joint");
}

}  // namespace
}  // namespace pb
