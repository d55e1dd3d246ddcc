// Conformance: the touch gesture mapper (devices/touch_gestures.h) on real
// touchscreen recordings from ../shared/data/recordings (SOURCES.md), fed
// the way `posebridge replay --gestures` feeds it: evemu events ->
// MtFrameAssembler -> TouchGestureMapper::Update -> ApplyPoseCommand.
// Expectations come from the recordings' raw contact positions, computed
// here without the assembler or the mapper.
#include <gtest/gtest.h>
#include <linux/input.h>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "core/kinematics/forward_kinematics.h"
#include "core/math/angles.h"
#include "core/skeleton/default_humanoid.h"
#include "devices/touch_gestures.h"
#include "protocols/evdev/evemu_recording.h"
#include "protocols/evdev/mt_frame_assembler.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// The angle of a screen vector in device units, counter-clockwise as seen
// on the screen positive: evdev y grows downward, so it is negated.
double ScreenAngle(double dx, double dy) { return std::atan2(-dy, dx); }

// What the raw events of a two-slot protocol-B recording show, frame by
// frame (one entry per SYN_REPORT), read slot by slot from the events alone.
struct TwoFingerTrack {
  std::vector<bool> both_down;      // per frame: slots 0 and 1 both hold a contact
  std::vector<double> line_turn_rad;  // per frame: the unwrapped turn of the
                                      // slot 0 -> slot 1 line since the first
                                      // frame with both down (0 before)
  std::vector<double> distance;     // per frame: the fingers' distance, device units
  double first_dx = 0.0, first_dy = 0.0, last_dx = 0.0, last_dy = 0.0;
  double max_step_rad = 0.0;        // largest turn between two frames
  double midpoint_sweep_rad = 0.0;  // the fingers' midpoint about its path's centre
  int frames_both = 0;
};

TwoFingerTrack TrackTwoSlots(const EvemuRecording& rec) {
  struct Slot {
    int64_t tracking_id = -1;
    int32_t x = 0, y = 0;
  };
  Slot slots[2];
  int current = 0;
  if (const EvdevAbsInfo* s = rec.device.Abs(ABS_MT_SLOT)) current = s->value;
  TwoFingerTrack t;
  std::optional<double> prev_angle;
  double turn = 0.0;
  std::vector<double> mx, my;  // midpoints of the frames with both down
  for (const EvdevEvent& e : rec.events) {
    if (e.type == EV_ABS && e.code == ABS_MT_SLOT) {
      current = e.value;
    } else if (e.type == EV_ABS && current >= 0 && current < 2) {
      Slot& s = slots[current];
      if (e.code == ABS_MT_TRACKING_ID) s.tracking_id = e.value;
      if (e.code == ABS_MT_POSITION_X) s.x = e.value;
      if (e.code == ABS_MT_POSITION_Y) s.y = e.value;
    } else if (e.type == EV_SYN && e.code == SYN_REPORT) {
      const bool both = slots[0].tracking_id >= 0 && slots[1].tracking_id >= 0;
      double d = 0.0;
      if (both) {
        const double dx = slots[1].x - slots[0].x, dy = slots[1].y - slots[0].y;
        const double angle = ScreenAngle(dx, dy);
        if (prev_angle) {
          const double step = WrapPi(angle - *prev_angle);
          t.max_step_rad = std::max(t.max_step_rad, std::abs(step));
          turn += step;
        } else {
          t.first_dx = dx;
          t.first_dy = dy;
        }
        prev_angle = angle;
        t.last_dx = dx;
        t.last_dy = dy;
        d = std::hypot(dx, dy);
        mx.push_back(0.5 * (slots[0].x + slots[1].x));
        my.push_back(0.5 * (slots[0].y + slots[1].y));
        ++t.frames_both;
      }
      t.both_down.push_back(both);
      t.line_turn_rad.push_back(turn);
      t.distance.push_back(d);
    }
  }
  if (!mx.empty()) {
    double cx = 0.0, cy = 0.0;
    for (size_t i = 0; i < mx.size(); ++i) {
      cx += mx[i];
      cy += my[i];
    }
    cx /= static_cast<double>(mx.size());
    cy /= static_cast<double>(my.size());
    for (size_t i = 1; i < mx.size(); ++i) {
      t.midpoint_sweep_rad += WrapPi(ScreenAngle(mx[i] - cx, my[i] - cy) -
                                     ScreenAngle(mx[i - 1] - cx, my[i - 1] - cy));
    }
  }
  return t;
}

// The pose of tests/devices/touch_gestures_test.cc: both forearms forward
// and a little in, elbows bent, so the hands are on show from the front;
// here the left hand a little higher, so that the circle the recording
// drags it along stays within the arm's reach.
Pose ForearmsForward(const Skeleton& skeleton) {
  Pose pose = Pose::Rest(skeleton);
  std::vector<Transform> models(static_cast<size_t>(skeleton.num_joints()));
  EXPECT_TRUE(LocalToModel(skeleton, pose, models));
  auto at = [&](const char* joint) {
    return models[static_cast<size_t>(*skeleton.FindJoint(joint))].translation_m;
  };
  PoseCommand start;
  IkTarget l, r;
  l.chain = "l_arm";
  l.position_m = at("l_shoulder") + Vec3(0.02, -0.15, 0.35);
  r.chain = "r_arm";
  r.position_m = at("r_shoulder") + Vec3(-0.02, -0.32, 0.28);
  start.ik_targets = {l, r};
  auto applied = ApplyPoseCommand(skeleton, pose, start, nullptr);
  EXPECT_TRUE(applied && applied->reached);
  return applied ? applied->pose : pose;
}

// The Wacom ISDv4 E6 "double-center-circle" recording (SOURCES.md: "two
// fingers circling around the centre, i.e. a rotate gesture"; 129 frames,
// 1.48 s, slots 0-1, both fingers down in the first frame).
//
// What the data show (computed below from the raw ABS_MT_* events, and
// printed): the two fingers stay about 20 mm apart (174-205 device units)
// and move *together* round a circle of about 30 mm radius near the
// screen's centre: top, right, bottom, left and back past the top, i.e.
// clockwise on the screen, about 1.2 turns (their midpoint sweeps about
// -428 degrees about the path's centre). That is mostly a circular
// two-finger drag. The line between the fingers, which is what a rotate
// gesture measures, turns far less: from (-150, +128) device units (slot 0
// to slot 1: left and down, since evdev y grows downward; -139.5 degrees
// counter-clockwise from +x on the screen) to (-168, +45) (left and a little
// down, -165.0 degrees) in the last frame with both down, unwrapped -25.5
// degrees, at most 4.6 degrees a frame, and never half a turn,
// so the unwrapped turn equals the direct angle between the first and the
// last line. The sign is negative because the line swings from pointing
// down-left toward pointing left, which on a screen seen the right way up
// is clockwise (on the clock face: from about half past seven toward half
// past eight), the same sense as the fingers' circle. So: a clockwise
// rotation of about 25 degrees, beyond rotate_start_deg (4), recognised as
// hand_rotate with a value of about -25.5 and a negative (right-handed,
// about elbow -> wrist) wrist roll. The fingers' distance changes by less
// than pinch_start_mm, so no pinch.
//
// The description has no resolution, so TouchGestureMapper::Update(frame,
// axes, ...) scales each axis' normalized range to the camera's screen. A
// screen with the axes' aspect ratio, 2776 x 1569 units at 0.1 mm a unit
// (277.6 x 156.9 mm, about the 12.5" 16:9 panel of the X220t class the
// source names), scales x and y alike, so screen angles are the angles in
// device units computed here (another aspect ratio would shear them).
//
// To make the mapper see a hand under the first finger, the test places the
// figure with the camera alone (Camera::Pan, the public orbit-camera API):
// the left hand's effector is panned under slot 0's first position, and
// zoomed so that the second finger, 20 mm away, lands on no other handle
// and joins that hand. No mapper API or gesture semantics change for it.
TEST(TouchRecordings, WacomDoubleCenterCircleIsAClockwiseWristRoll) {
  const std::string dir = "recordings/evemu/";
  const std::string events_file = dir + "Wacom_ISDv4_E6_Finger.double-center-circle.events";
  const std::string desc_file = dir + "Wacom_ISDv4_E6_Finger.desc";
  PB_REQUIRE_SHARED_DATA(events_file);
  PB_REQUIRE_SHARED_DATA(desc_file);
  auto events = LoadEvemu(testing::SharedDataPath(events_file));
  ASSERT_TRUE(events) << events.error().ToString();
  auto desc = LoadEvemu(testing::SharedDataPath(desc_file));
  ASSERT_TRUE(desc) << desc.error().ToString();
  auto rec = MergeEvemu(std::move(*desc), std::move(*events));
  ASSERT_TRUE(rec) << rec.error().message;

  // 1. The data alone.
  const TwoFingerTrack track = TrackTwoSlots(*rec);
  ASSERT_GT(track.frames_both, 2);
  const double line_turn_deg = track.line_turn_rad.back() / kDeg;
  const double direct_deg =
      std::atan2(track.first_dx * -track.last_dy - -track.first_dy * track.last_dx,
                 track.first_dx * track.last_dx + track.first_dy * track.last_dy) /
      kDeg;
  std::cout << "[measured] Wacom double-center-circle: " << track.frames_both
            << " frames with both fingers down; the line between them turns "
            << line_turn_deg << " deg unwrapped (first to last line directly: " << direct_deg
            << " deg; largest step " << track.max_step_rad / kDeg
            << " deg a frame); their midpoint sweeps " << track.midpoint_sweep_rad / kDeg
            << " deg (" << track.midpoint_sweep_rad / (2.0 * kPi) << " turns)\n";
  EXPECT_LT(track.max_step_rad, 30.0 * kDeg) << "frames close enough to unwrap";
  EXPECT_NEAR(line_turn_deg, direct_deg, 1e-9) << "less than half a turn in all";
  const TouchGestureConfig config = DefaultTouchGestureConfig();
  EXPECT_LT(line_turn_deg, -config.rotate_start_deg) << "clockwise, past the rotate threshold";
  EXPECT_LT(track.midpoint_sweep_rad, -2.0 * kPi) << "the pair circles clockwise, over a turn";

  // 2. The screen: the axes' aspect ratio at 0.1 mm a unit (see above).
  const EvdevAbsInfo* ax = rec->device.Abs(ABS_MT_POSITION_X);
  const EvdevAbsInfo* ay = rec->device.Abs(ABS_MT_POSITION_Y);
  ASSERT_NE(ax, nullptr);
  ASSERT_NE(ay, nullptr);
  ASSERT_EQ(ax->resolution, 0) << "the test's screen size assumes no resolution";
  constexpr double kMmPerUnit = 0.1;
  const double width_mm = (ax->maximum - ax->minimum) * kMmPerUnit;
  const double height_mm = (ay->maximum - ay->minimum) * kMmPerUnit;
  double max_dd_mm = 0.0;
  const double d0 = [&] {
    for (size_t i = 0; i < track.both_down.size(); ++i) {
      if (track.both_down[i]) return track.distance[i];
    }
    return 0.0;
  }();
  for (size_t i = 0; i < track.both_down.size(); ++i) {
    if (track.both_down[i]) {
      max_dd_mm = std::max(max_dd_mm, std::abs(track.distance[i] - d0) * kMmPerUnit);
    }
  }

  // 3. The figure, and the camera placing its left hand under slot 0.
  const Skeleton skeleton = DefaultHumanoid();
  Pose pose = ForearmsForward(skeleton);
  Camera camera = GestureCamera(skeleton, pose, width_mm, height_mm);
  camera.Zoom(3.0);
  const Chain& l_arm = *skeleton.FindChain("l_arm");
  MtFrameAssembler assembler(rec->device);
  ASSERT_TRUE(assembler.protocol_b());
  ASSERT_FALSE(assembler.axes().has_mm());
  std::optional<TouchFrame> first;
  {
    MtFrameAssembler probe(rec->device);
    for (size_t i = 0; i < rec->events.size() && !first; ++i) first = probe.Feed(rec->events[i]);
  }
  ASSERT_TRUE(first);
  ASSERT_EQ(first->contacts.size(), 2u) << "both fingers come down in the first frame";
  ASSERT_EQ(first->contacts[0].slot, 0);
  const double ax_mm = assembler.axes().XNorm(first->contacts[0].x) * width_mm;
  const double ay_mm = assembler.axes().YNorm(first->contacts[0].y) * height_mm;
  for (int i = 0; i < 3; ++i) {
    // Pan moves what lies at the target's depth by its argument; a point at
    // depth d moves distance_m / d times as far (perspective).
    auto p = camera.Project(EffectorPosition(skeleton, l_arm, pose));
    ASSERT_TRUE(p);
    const double k = p->depth_m / camera.distance_m;
    camera.Pan((ax_mm - p->x_mm) * k, (ay_mm - p->y_mm) * k);
  }
  {
    auto p = camera.Project(EffectorPosition(skeleton, l_arm, pose));
    ASSERT_TRUE(p);
    ASSERT_LT(std::hypot(p->x_mm - ax_mm, p->y_mm - ay_mm), 0.01) << "the hand under slot 0";
  }
  std::cout << "[measured] screen " << width_mm << " x " << height_mm
            << " mm; the left hand placed at " << ax_mm << ", " << ay_mm << " mm\n";

  // 4. The recording through the pipeline.
  auto mapper = TouchGestureMapper::Create(skeleton, config);
  ASSERT_TRUE(mapper) << mapper.error().ToString();
  const int64_t id_a = first->contacts[0].id, id_b = first->contacts[1].id;
  std::vector<GestureEvent> all;
  std::optional<Quat> began_orientation, last_orientation;
  std::optional<Vec3> forearm_at_begin;
  double worst_vs_data_deg = 0.0;
  int rotate_frames = 0;
  for (const EvdevEvent& e : rec->events) {
    auto frame = assembler.Feed(e);
    if (!frame) continue;
    const Camera view = camera;
    auto out = mapper->Update(*frame, assembler.axes(), pose, view);
    ASSERT_TRUE(out) << out.error().ToString();
    std::vector<Transform> models(static_cast<size_t>(skeleton.num_joints()));
    ASSERT_TRUE(LocalToModel(skeleton, pose, models));
    for (const GestureEvent& ge : out->events) {
      all.push_back(ge);
      if (ge.kind != GestureKind::kHandRotate) continue;
      // The mapper's rotation so far against the data's at this frame.
      const auto f = static_cast<size_t>(frame->index);
      ASSERT_LT(f, track.line_turn_rad.size());
      worst_vs_data_deg =
          std::max(worst_vs_data_deg, std::abs(ge.value - track.line_turn_rad[f] / kDeg));
      ++rotate_frames;
      if (ge.phase == GesturePhase::kBegan) {
        const Vec3 elbow = models[static_cast<size_t>(*skeleton.FindJoint("l_elbow"))].translation_m;
        const Vec3 wrist = models[static_cast<size_t>(*skeleton.FindJoint("l_wrist"))].translation_m;
        forearm_at_begin = (wrist - elbow).normalized();
      }
    }
    for (const IkTarget& t : out->command.ik_targets) {
      if (t.chain != "l_arm" || !t.orientation) continue;
      if (!began_orientation) began_orientation = t.orientation;
      last_orientation = t.orientation;
    }
    auto applied = ApplyPoseCommand(skeleton, pose, out->command, &camera);
    ASSERT_TRUE(applied) << applied.error().ToString();
    pose = applied->pose;
  }

  // 5. Recognised as one rotation of the left hand by both fingers.
  auto of_kind = [&](GestureKind kind) {
    std::vector<GestureEvent> v;
    for (const GestureEvent& ge : all) {
      if (ge.kind == kind) v.push_back(ge);
    }
    return v;
  };
  const auto drags = of_kind(GestureKind::kHandDrag);
  ASSERT_FALSE(drags.empty());
  EXPECT_EQ(drags.front().phase, GesturePhase::kBegan);
  EXPECT_EQ(drags.front().handle, "l_wrist") << "the first finger lands on the left hand";
  EXPECT_EQ(drags.front().fingers, std::vector<int64_t>{id_a});
  const auto rotations = of_kind(GestureKind::kHandRotate);
  ASSERT_GE(rotations.size(), 2u) << "the rotation is recognised";
  EXPECT_EQ(rotations.front().phase, GesturePhase::kBegan);
  EXPECT_EQ(rotations.back().phase, GesturePhase::kEnded);
  int begins = 0;
  for (const GestureEvent& r : rotations) {
    begins += r.phase == GesturePhase::kBegan;
    EXPECT_EQ(r.handle, "l_wrist");
    EXPECT_EQ(r.fingers, (std::vector<int64_t>{id_a, id_b}));
  }
  EXPECT_EQ(begins, 1) << "one rotation, not several";
  EXPECT_TRUE(of_kind(GestureKind::kCameraOrbit).empty()) << "no finger on empty space";
  EXPECT_TRUE(of_kind(GestureKind::kCameraPan).empty());
  EXPECT_TRUE(of_kind(GestureKind::kCameraZoom).empty());
  EXPECT_TRUE(of_kind(GestureKind::kElbowSwivel).empty());
  EXPECT_EQ(of_kind(GestureKind::kHandPinch).empty(), max_dd_mm < config.pinch_start_mm)
      << "the distance changed by at most " << max_dd_mm << " mm";

  // 6. The angle and its sign: the mapper's total (its last value, in the
  // kEnded event) is the data's, counter-clockwise positive, here negative.
  const double mapper_deg = rotations.back().value;
  std::cout << "[measured] hand_rotate: " << mapper_deg << " deg (data " << line_turn_deg
            << " deg), worst frame " << worst_vs_data_deg << " deg off over " << rotate_frames
            << " events\n";
  EXPECT_NEAR(mapper_deg, line_turn_deg, 1.0);
  EXPECT_LT(worst_vs_data_deg, 1.0) << "frame by frame too";
  EXPECT_LT(mapper_deg, 0.0) << "clockwise on the screen";

  // 7. The wrist roll it asked for: right-handed about elbow -> wrist by
  // wrist_roll_gain times the turn since the rotation was recognised, so a
  // clockwise turn rolls it negatively.
  ASSERT_TRUE(began_orientation && last_orientation && forearm_at_begin);
  const Eigen::AngleAxisd roll(*last_orientation * began_orientation->conjugate());
  const double signed_roll_deg =
      roll.angle() / kDeg * (roll.axis().dot(*forearm_at_begin) >= 0.0 ? 1.0 : -1.0);
  const double began_deg = rotations.front().value;
  EXPECT_NEAR(signed_roll_deg, config.wrist_roll_gain * (mapper_deg - began_deg), 1e-6);
  EXPECT_GT(std::abs(roll.axis().dot(*forearm_at_begin)), 1.0 - 1e-9) << "about the forearm";
  EXPECT_LT(signed_roll_deg, 0.0);
}

}  // namespace
}  // namespace pb
