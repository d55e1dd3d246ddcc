#include "devices/touch_gestures.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/io/file.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/ik_analytic_arm.h"
#include "core/math/angles.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

Error ConfigError(ErrorCode code, std::string message, const std::string& file,
                  std::string path) {
  Error e{code, std::move(message), file, 0, 0, -1, std::move(path)};
  return e;
}

// Screen angle of (dx, dy) with y down, counter-clockwise positive.
double ScreenAngle(double dx, double dy) { return std::atan2(-dy, dx); }

double DistanceToSegment(double px, double py, double ax, double ay, double bx, double by) {
  const double vx = bx - ax, vy = by - ay;
  const double len2 = vx * vx + vy * vy;
  double t = len2 > 0.0 ? ((px - ax) * vx + (py - ay) * vy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(px - (ax + t * vx), py - (ay + t * vy));
}

struct NumberKey {
  const char* key;
  double TouchGestureConfig::*field;
  double min;      // inclusive lower bound (-inf: any)
  bool positive;   // strictly > 0
};

constexpr double kAny = -std::numeric_limits<double>::infinity();

const NumberKey kNumberKeys[] = {
    {"hit_radius_mm", &TouchGestureConfig::hit_radius_mm, 0.0, true},
    {"second_finger_radius_mm", &TouchGestureConfig::second_finger_radius_mm, 0.0, false},
    {"pinch_depth_gain_m_per_mm", &TouchGestureConfig::pinch_depth_gain_m_per_mm, kAny, false},
    {"pinch_start_mm", &TouchGestureConfig::pinch_start_mm, 0.0, false},
    {"rotate_start_deg", &TouchGestureConfig::rotate_start_deg, 0.0, false},
    {"wrist_roll_gain", &TouchGestureConfig::wrist_roll_gain, kAny, false},
    {"swivel_gain_rad_per_mm", &TouchGestureConfig::swivel_gain_rad_per_mm, kAny, false},
    {"orbit_gain_rad_per_mm", &TouchGestureConfig::orbit_gain_rad_per_mm, kAny, false},
    {"pan_gain", &TouchGestureConfig::pan_gain, kAny, false},
    {"zoom_gain", &TouchGestureConfig::zoom_gain, kAny, false},
};

// Checks one number of a config; empty when fine, else what is wrong.
std::string CheckNumber(const NumberKey& k, double v) {
  if (!std::isfinite(v)) return std::string(k.key) + " must be a finite number";
  if (k.positive && !(v > 0.0)) return std::string(k.key) + " must be > 0";
  if (v < k.min) return std::string(k.key) + " must be >= 0";
  return {};
}

}  // namespace

// --- configuration ---------------------------------------------------------

TouchGestureConfig DefaultTouchGestureConfig() {
  TouchGestureConfig c;
  c.handles = {
      {"l_wrist", "l_arm", HandleRole::kEffector},
      {"l_elbow", "l_arm", HandleRole::kSwivel},
      {"r_wrist", "r_arm", HandleRole::kEffector},
      {"r_elbow", "r_arm", HandleRole::kSwivel},
  };
  return c;
}

Result<TouchGestureConfig> ParseTouchGestureConfig(std::string_view text, std::string_view file) {
  const std::string f(file);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    const size_t col = what.find("column ");
    const size_t colon = col == std::string::npos ? what.find("] ") : what.find(": ", col);
    if (colon != std::string::npos) what = what.substr(colon + 2);
    Error err{ErrorCode::kParse, "not JSON: " + what, f, 0, 0, -1, {}};
    const auto offset = static_cast<int64_t>(e.byte > 0 ? e.byte - 1 : 0);
    err.byte_offset = std::min<int64_t>(offset, static_cast<int64_t>(text.size()));
    LineColumnAt(text, err.byte_offset, &err.line, &err.column);
    return Fail(std::move(err));
  }
  auto fail = [&](std::string message, std::string path) {
    return Fail(ConfigError(ErrorCode::kInvalidArgument, std::move(message), f, std::move(path)));
  };
  if (!doc.is_object()) return fail("the config must be a JSON object", "/");
  TouchGestureConfig config = DefaultTouchGestureConfig();
  config.source = f;
  if (!doc.contains("version")) return fail("missing \"version\": 1", "/version");
  for (const auto& [key, value] : doc.items()) {
    const std::string path = "/" + key;
    if (key == "version") {
      if (!value.is_number_integer() || value.get<int64_t>() != 1) {
        return fail("version must be 1 (the only version there is)", path);
      }
      continue;
    }
    if (key == "handles") {
      if (!value.is_array()) return fail("handles must be an array of objects", path);
      config.handles.clear();
      for (size_t i = 0; i < value.size(); ++i) {
        const auto& h = value[i];
        const std::string hp = path + "/" + std::to_string(i);
        if (!h.is_object()) return fail("a handle must be an object {joint, chain, role}", hp);
        GestureHandle handle;
        bool has_joint = false, has_chain = false, has_role = false;
        for (const auto& [hk, hv] : h.items()) {
          const std::string kp = hp + "/" + hk;
          if (hk != "joint" && hk != "chain" && hk != "role") {
            return fail("unknown handle key \"" + hk + "\" (known: joint, chain, role)", kp);
          }
          if (!hv.is_string() || hv.get<std::string>().empty()) {
            return fail(hk + " must be a non-empty string", kp);
          }
          const std::string s = hv.get<std::string>();
          if (hk == "joint") {
            handle.joint = s;
            has_joint = true;
          } else if (hk == "chain") {
            handle.chain = s;
            has_chain = true;
          } else {
            if (s == "effector") {
              handle.role = HandleRole::kEffector;
            } else if (s == "swivel") {
              handle.role = HandleRole::kSwivel;
            } else {
              return fail("unknown role \"" + s + "\" (known: effector, swivel)", kp);
            }
            has_role = true;
          }
        }
        if (!has_joint) return fail("missing \"joint\"", hp + "/joint");
        if (!has_chain) return fail("missing \"chain\"", hp + "/chain");
        if (!has_role) return fail("missing \"role\"", hp + "/role");
        for (const GestureHandle& other : config.handles) {
          if (other.joint == handle.joint) {
            return fail("joint \"" + handle.joint + "\" has two handles", hp + "/joint");
          }
        }
        config.handles.push_back(std::move(handle));
      }
      continue;
    }
    const NumberKey* nk = nullptr;
    for (const NumberKey& k : kNumberKeys) {
      if (key == k.key) nk = &k;
    }
    if (nk == nullptr) {
      std::string known = "version, handles";
      for (const NumberKey& k : kNumberKeys) known += std::string(", ") + k.key;
      return fail("unknown key \"" + key + "\" (known: " + known + ")", path);
    }
    if (!value.is_number()) return fail(key + " must be a number", path);
    const double v = value.get<double>();
    if (std::string why = CheckNumber(*nk, v); !why.empty()) return fail(why, path);
    config.*(nk->field) = v;
  }
  return config;
}

Result<TouchGestureConfig> LoadTouchGestureConfig(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return Fail(text.error());
  return ParseTouchGestureConfig(*text, path);
}

// --- events ----------------------------------------------------------------

std::string_view GestureKindName(GestureKind kind) {
  switch (kind) {
    case GestureKind::kHandDrag: return "hand_drag";
    case GestureKind::kHandPinch: return "hand_pinch";
    case GestureKind::kHandRotate: return "hand_rotate";
    case GestureKind::kElbowSwivel: return "elbow_swivel";
    case GestureKind::kCameraOrbit: return "camera_orbit";
    case GestureKind::kCameraPan: return "camera_pan";
    case GestureKind::kCameraZoom: return "camera_zoom";
  }
  return "unknown";
}

std::string_view GesturePhaseName(GesturePhase phase) {
  switch (phase) {
    case GesturePhase::kBegan: return "began";
    case GesturePhase::kChanged: return "changed";
    case GesturePhase::kEnded: return "ended";
  }
  return "unknown";
}

// --- the mapper ------------------------------------------------------------

TouchGestureMapper::TouchGestureMapper(const Skeleton& skeleton, TouchGestureConfig config,
                                       std::vector<BoundHandle> handles)
    : skeleton_(&skeleton),
      config_(std::move(config)),
      handles_(std::move(handles)),
      models_(static_cast<size_t>(skeleton.num_joints())) {}

Result<TouchGestureMapper> TouchGestureMapper::Create(const Skeleton& skeleton,
                                                      TouchGestureConfig config) {
  const std::string& f = config.source;
  for (const NumberKey& k : kNumberKeys) {
    if (std::string why = CheckNumber(k, config.*(k.field)); !why.empty()) {
      return Fail(ConfigError(ErrorCode::kInvalidArgument, why, f, std::string("/") + k.key));
    }
  }
  std::vector<BoundHandle> bound;
  for (size_t i = 0; i < config.handles.size(); ++i) {
    const GestureHandle& h = config.handles[i];
    const std::string hp = "/handles/" + std::to_string(i);
    BoundHandle b;
    b.handle = h;
    b.chain = skeleton.FindChain(h.chain);
    if (b.chain == nullptr || b.chain->joints.empty()) {
      return Fail(ConfigError(ErrorCode::kNotFound, "the skeleton has no chain \"" + h.chain + "\"",
                              f, hp + "/chain"));
    }
    auto joint = skeleton.FindJoint(h.joint);
    if (!joint) {
      return Fail(ConfigError(ErrorCode::kNotFound, "the skeleton has no joint \"" + h.joint + "\"",
                              f, hp + "/joint"));
    }
    b.joint = *joint;
    const auto& js = b.chain->joints;
    if (std::find(js.begin(), js.end(), b.joint) == js.end()) {
      return Fail(ConfigError(ErrorCode::kInvalidArgument,
                              "joint \"" + h.joint + "\" is not in chain \"" + h.chain + "\"", f,
                              hp + "/joint"));
    }
    auto arm = FindArmChain(skeleton, h.chain);
    if (arm) {
      b.shoulder = arm->shoulder;
      b.elbow = arm->elbow;
      b.wrist = arm->wrist;
    } else if (h.role == HandleRole::kSwivel) {
      return Fail(ConfigError(ErrorCode::kInvalidArgument,
                              "a swivel handle needs an arm chain: " + arm.error().message, f,
                              hp + "/chain"));
    } else if (js.size() >= 2) {
      b.elbow = js[js.size() - 2];
      b.wrist = js.back();
    }
    bound.push_back(std::move(b));
  }
  return TouchGestureMapper(skeleton, std::move(config), std::move(bound));
}

const TouchGestureMapper::Finger* TouchGestureMapper::FindFinger(int64_t id) const {
  for (const Finger& f : fingers_) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

// Starts (or restarts, after a finger change) the one-finger drag of a hand
// from its last target.
void TouchGestureMapper::BeginHand(Hand* hand, const Camera& camera) {
  const Finger* a = FindFinger(hand->a);
  auto s = camera.Project(hand->target_m);
  if (a != nullptr && s) {
    hand->offset_x_mm = a->x_mm - s->x_mm;
    hand->offset_y_mm = a->y_mm - s->y_mm;
    hand->depth_m = s->depth_m;
  }
  hand->b.reset();
  hand->pinching = hand->rotating = false;
  hand->pinch_depth_m = 0.0;
  hand->orientation.reset();
}

void TouchGestureMapper::BeginTwoFinger(Hand* hand) {
  const Finger* a = FindFinger(hand->a);
  const Finger* b = hand->b ? FindFinger(*hand->b) : nullptr;
  if (a == nullptr || b == nullptr) return;
  hand->d0_mm = std::hypot(b->x_mm - a->x_mm, b->y_mm - a->y_mm);
  hand->angle_rad = 0.0;
  hand->prev_angle_rad = ScreenAngle(b->x_mm - a->x_mm, b->y_mm - a->y_mm);
  hand->pinching = hand->rotating = false;
  hand->pinch_depth_m = 0.0;
  hand->orientation.reset();
}

void TouchGestureMapper::BeginCamera() {
  CameraGrip& g = camera_;
  g.zooming = false;
  if (g.fingers.empty()) return;
  const Finger* a = FindFinger(g.fingers[0]);
  if (a == nullptr) return;
  if (g.fingers.size() == 1) {
    g.x0_mm = g.px_mm = a->x_mm;
    g.y0_mm = g.py_mm = a->y_mm;
    return;
  }
  const Finger* b = FindFinger(g.fingers[1]);
  if (b == nullptr) return;
  g.x0_mm = g.px_mm = 0.5 * (a->x_mm + b->x_mm);
  g.y0_mm = g.py_mm = 0.5 * (a->y_mm + b->y_mm);
  g.d0_mm = g.prev_d_mm = std::hypot(b->x_mm - a->x_mm, b->y_mm - a->y_mm);
}

void TouchGestureMapper::EmitHandEvents(const Hand& hand, GesturePhase phase,
                                        std::vector<GestureEvent>* out) const {
  const BoundHandle& h = handles_[static_cast<size_t>(hand.handle)];
  const Finger* a = FindFinger(hand.a);
  const Finger* b = hand.b ? FindFinger(*hand.b) : nullptr;
  GestureEvent e;
  e.handle = h.handle.joint;
  e.chain = h.handle.chain;
  e.phase = phase;
  e.fingers = {hand.a};
  e.kind = GestureKind::kHandDrag;
  if (a != nullptr) {
    e.x_mm = a->x_mm - hand.offset_x_mm;
    e.y_mm = a->y_mm - hand.offset_y_mm;
    e.value = std::hypot(e.x_mm - hand.start_x_mm, e.y_mm - hand.start_y_mm);
  }
  out->push_back(e);
  if (a == nullptr || b == nullptr) return;
  e.fingers = {hand.a, *hand.b};
  e.x_mm = 0.5 * (a->x_mm + b->x_mm);
  e.y_mm = 0.5 * (a->y_mm + b->y_mm);
  if (hand.pinching) {
    e.kind = GestureKind::kHandPinch;
    const double d = std::hypot(b->x_mm - a->x_mm, b->y_mm - a->y_mm);
    e.value = hand.d0_mm > 1e-9 ? d / hand.d0_mm : 1.0;
    out->push_back(e);
  }
  if (hand.rotating) {
    e.kind = GestureKind::kHandRotate;
    e.value = hand.angle_rad / kDeg;
    out->push_back(e);
  }
}

void TouchGestureMapper::EmitCameraEvents(GesturePhase phase,
                                          std::vector<GestureEvent>* out) const {
  const CameraGrip& g = camera_;
  if (g.fingers.empty()) return;
  const Finger* a = FindFinger(g.fingers[0]);
  if (a == nullptr) return;
  GestureEvent e;
  e.phase = phase;
  e.fingers = g.fingers;
  if (g.fingers.size() == 1) {
    e.kind = GestureKind::kCameraOrbit;
    e.x_mm = a->x_mm;
    e.y_mm = a->y_mm;
    e.value = std::hypot(a->x_mm - g.x0_mm, a->y_mm - g.y0_mm);
    out->push_back(e);
    return;
  }
  const Finger* b = FindFinger(g.fingers[1]);
  if (b == nullptr) return;
  e.kind = GestureKind::kCameraPan;
  e.x_mm = 0.5 * (a->x_mm + b->x_mm);
  e.y_mm = 0.5 * (a->y_mm + b->y_mm);
  e.value = std::hypot(e.x_mm - g.x0_mm, e.y_mm - g.y0_mm);
  out->push_back(e);
  if (g.zooming) {
    e.kind = GestureKind::kCameraZoom;
    const double d = std::hypot(b->x_mm - a->x_mm, b->y_mm - a->y_mm);
    e.value = g.d0_mm > 1e-9 ? d / g.d0_mm : 1.0;
    out->push_back(e);
  }
}

Result<GestureOutput> TouchGestureMapper::Update(const TouchFrame& frame, const TouchAxes& axes,
                                                 const Pose& pose, const Camera& camera) {
  std::vector<TouchPoint> points;
  points.reserve(frame.contacts.size());
  for (const TouchContact& c : frame.contacts) {
    TouchPoint p;
    p.id = c.id;
    if (axes.has_mm()) {
      p.x_mm = axes.XMm(c.x);
      p.y_mm = axes.YMm(c.y);
    } else {
      p.x_mm = axes.XNorm(c.x) * camera.width_mm;
      p.y_mm = axes.YNorm(c.y) * camera.height_mm;
    }
    points.push_back(p);
  }
  return Update(points, frame.time_us, pose, camera);
}

Result<GestureOutput> TouchGestureMapper::Update(std::span<const TouchPoint> touches,
                                                 int64_t time_us, const Pose& pose,
                                                 const Camera& camera) {
  const Skeleton& skel = *skeleton_;
  if (pose.local_rotations.size() != static_cast<size_t>(skel.num_joints())) {
    return Fail(ErrorCode::kInvalidArgument, "the pose does not fit the skeleton");
  }
  if (!camera.IsValid()) return Fail(ErrorCode::kInvalidArgument, "the camera is not valid");
  if (!LocalToModel(skel, pose, models_)) {
    return Fail(ErrorCode::kInvalidArgument, "the pose does not fit the skeleton");
  }
  auto model_pos = [&](int j) { return models_[static_cast<size_t>(j)].translation_m; };
  auto effector = [&](const BoundHandle& h) {
    return models_[static_cast<size_t>(h.chain->joints.back())].Apply(h.chain->effector_offset_m);
  };

  GestureOutput out;
  out.command.time_us = time_us;
  std::vector<GestureEvent> ended, changed, began;
  const TouchGestureConfig& cfg = config_;

  // 1. Move the known fingers; find the lifted ones.
  std::vector<int64_t> lifted;
  for (Finger& f : fingers_) {
    auto it = std::find_if(touches.begin(), touches.end(),
                           [&](const TouchPoint& t) { return t.id == f.id; });
    if (it == touches.end()) {
      lifted.push_back(f.id);
    } else {
      f.x_mm = it->x_mm;
      f.y_mm = it->y_mm;
    }
  }

  // 2. Update every gesture with the fingers' new positions. A hand's
  // finger lifted in this frame has none (it keeps its last one until step
  // 3), so it moves nothing: paired with its partner's new position it
  // would make a pinch or a turn that no finger made (real panels move the
  // other finger in the frame one lifts), and the hand would keep it.
  const auto lifted_now = [&](int64_t id) {
    return std::find(lifted.begin(), lifted.end(), id) != lifted.end();
  };
  for (Hand& hand : hands_) {
    hand.pinch_new = hand.rotate_new = false;
    const Finger* a = FindFinger(hand.a);
    const Finger* b = hand.b && !lifted_now(*hand.b) ? FindFinger(*hand.b) : nullptr;
    if (a == nullptr || lifted_now(hand.a)) continue;
    const BoundHandle& h = handles_[static_cast<size_t>(hand.handle)];
    if (b != nullptr) {
      const double vx = b->x_mm - a->x_mm, vy = b->y_mm - a->y_mm;
      const double d = std::hypot(vx, vy);
      const double angle = ScreenAngle(vx, vy);
      hand.angle_rad += WrapPi(angle - hand.prev_angle_rad);
      hand.prev_angle_rad = angle;
      if (!hand.pinching && std::abs(d - hand.d0_mm) >= cfg.pinch_start_mm &&
          d != hand.d0_mm) {
        hand.pinching = hand.pinch_new = true;
      }
      if (hand.pinching) hand.pinch_depth_m = -cfg.pinch_depth_gain_m_per_mm * (d - hand.d0_mm);
      if (!hand.rotating && std::abs(hand.angle_rad) >= cfg.rotate_start_deg * kDeg &&
          hand.angle_rad != 0.0 && h.elbow >= 0) {
        hand.rotating = hand.rotate_new = true;
        hand.hand0 = models_[static_cast<size_t>(h.wrist)].rotation;
        const Vec3 axis = model_pos(h.wrist) - model_pos(h.elbow);
        hand.forearm_axis = axis.norm() > 1e-12 ? Vec3(axis.normalized()) : Vec3(Vec3::UnitY());
      }
      if (hand.rotating) {
        hand.orientation =
            (AxisAngle(hand.forearm_axis, cfg.wrist_roll_gain * hand.angle_rad) * hand.hand0)
                .normalized();
      }
    }
    const double depth = std::max(hand.depth_m + hand.pinch_depth_m, 1e-3);
    const Ray ray = camera.Unproject(a->x_mm - hand.offset_x_mm, a->y_mm - hand.offset_y_mm);
    if (auto p = camera.IntersectDepth(ray, depth)) hand.target_m = *p;
  }
  for (Elbow& elbow : elbows_) {
    const Finger* f = FindFinger(elbow.finger);
    if (f == nullptr) continue;
    const double travel = (f->x_mm - elbow.x0_mm) * elbow.dir_x + (f->y_mm - elbow.y0_mm) * elbow.dir_y;
    elbow.swivel_rad = WrapPi(elbow.swivel0_rad + cfg.swivel_gain_rad_per_mm * travel);
  }
  camera_.zoom_new = false;
  // As for hands: a camera finger lifted in this frame moves nothing, else
  // the pan and zoom would jump by however far the other finger moved.
  if (!camera_.fingers.empty() &&
      std::none_of(camera_.fingers.begin(), camera_.fingers.end(), lifted_now)) {
    CameraGrip& g = camera_;
    const Finger* a = FindFinger(g.fingers[0]);
    const Finger* b = g.fingers.size() > 1 ? FindFinger(g.fingers[1]) : nullptr;
    if (a != nullptr && b == nullptr) {
      out.command.camera.orbit_yaw_rad = -cfg.orbit_gain_rad_per_mm * (a->x_mm - g.px_mm);
      out.command.camera.orbit_pitch_rad = cfg.orbit_gain_rad_per_mm * (a->y_mm - g.py_mm);
      g.px_mm = a->x_mm;
      g.py_mm = a->y_mm;
    } else if (a != nullptr) {
      const double mx = 0.5 * (a->x_mm + b->x_mm), my = 0.5 * (a->y_mm + b->y_mm);
      out.command.camera.pan_x_mm = cfg.pan_gain * (mx - g.px_mm);
      out.command.camera.pan_y_mm = cfg.pan_gain * (my - g.py_mm);
      g.px_mm = mx;
      g.py_mm = my;
      const double d = std::hypot(b->x_mm - a->x_mm, b->y_mm - a->y_mm);
      if (!g.zooming && std::abs(d - g.d0_mm) >= cfg.pinch_start_mm && d != g.d0_mm &&
          g.d0_mm > 1e-9) {
        g.zooming = g.zoom_new = true;
        g.prev_d_mm = g.d0_mm;
      }
      if (g.zooming && g.prev_d_mm > 1e-9 && d > 1e-9) {
        out.command.camera.zoom_factor = std::pow(d / g.prev_d_mm, cfg.zoom_gain);
      }
      g.prev_d_mm = d;
    }
  }

  // Events for the updated gestures (the new recognitions count as began).
  for (const Hand& hand : hands_) {
    std::vector<GestureEvent> evs;
    EmitHandEvents(hand, GesturePhase::kChanged, &evs);
    for (GestureEvent& e : evs) {
      if ((e.kind == GestureKind::kHandPinch && hand.pinch_new) ||
          (e.kind == GestureKind::kHandRotate && hand.rotate_new)) {
        e.phase = GesturePhase::kBegan;
        began.push_back(std::move(e));
      } else {
        changed.push_back(std::move(e));
      }
    }
  }
  for (const Elbow& elbow : elbows_) {
    const BoundHandle& h = handles_[static_cast<size_t>(elbow.handle)];
    const Finger* f = FindFinger(elbow.finger);
    changed.push_back({GestureKind::kElbowSwivel, GesturePhase::kChanged, {elbow.finger},
                       h.handle.joint, h.handle.chain,
                       WrapPi(elbow.swivel_rad - elbow.swivel0_rad) / kDeg, f ? f->x_mm : 0.0,
                       f ? f->y_mm : 0.0});
  }
  {
    std::vector<GestureEvent> evs;
    EmitCameraEvents(GesturePhase::kChanged, &evs);
    for (GestureEvent& e : evs) {
      if (e.kind == GestureKind::kCameraZoom && camera_.zoom_new) {
        e.phase = GesturePhase::kBegan;
        began.push_back(std::move(e));
      } else {
        changed.push_back(std::move(e));
      }
    }
  }

  // 3. Lifted fingers end their gestures.
  for (int64_t id : lifted) {
    for (size_t i = 0; i < hands_.size(); ++i) {
      Hand& hand = hands_[i];
      if (hand.a != id && hand.b != id) continue;
      if (hand.b) {
        // Two fingers -> one: the pinch and rotate end, the drag goes on
        // with the remaining finger from the last target.
        std::vector<GestureEvent> evs;
        EmitHandEvents(hand, GesturePhase::kEnded, &evs);
        for (GestureEvent& e : evs) {
          if (e.kind != GestureKind::kHandDrag) ended.push_back(e);
        }
        if (hand.a == id) hand.a = *hand.b;
        hand.depth_m += hand.pinch_depth_m;
        BeginHand(&hand, camera);
      } else {
        std::vector<GestureEvent> evs;
        EmitHandEvents(hand, GesturePhase::kEnded, &evs);
        ended.insert(ended.end(), evs.begin(), evs.end());
        // An elbow still held on the same arm keeps the hand where this
        // finger left it, not where it was when the elbow was touched.
        const BoundHandle& hh = handles_[static_cast<size_t>(hand.handle)];
        for (Elbow& elbow : elbows_) {
          if (handles_[static_cast<size_t>(elbow.handle)].chain != hh.chain) continue;
          elbow.position_m = hand.target_m;
          elbow.hand = hand.orientation ? *hand.orientation
                                        : models_[static_cast<size_t>(hh.wrist)].rotation;
        }
        hands_.erase(hands_.begin() + static_cast<std::ptrdiff_t>(i));
      }
      break;
    }
    for (size_t i = 0; i < elbows_.size(); ++i) {
      const Elbow& elbow = elbows_[i];
      if (elbow.finger != id) continue;
      const BoundHandle& h = handles_[static_cast<size_t>(elbow.handle)];
      const Finger* f = FindFinger(id);
      ended.push_back({GestureKind::kElbowSwivel, GesturePhase::kEnded, {id}, h.handle.joint,
                       h.handle.chain, WrapPi(elbow.swivel_rad - elbow.swivel0_rad) / kDeg,
                       f ? f->x_mm : 0.0, f ? f->y_mm : 0.0});
      elbows_.erase(elbows_.begin() + static_cast<std::ptrdiff_t>(i));
      break;
    }
    auto& cf = camera_.fingers;
    if (std::find(cf.begin(), cf.end(), id) != cf.end()) {
      EmitCameraEvents(GesturePhase::kEnded, &ended);
      // Every finger lifted in this frame leaves the grip at once, so the
      // gesture that goes on (an orbit after a pan) never starts on a
      // finger that is already gone.
      cf.erase(std::remove_if(cf.begin(), cf.end(),
                              [&](int64_t f) {
                                return std::find(lifted.begin(), lifted.end(), f) !=
                                       lifted.end();
                              }),
               cf.end());
      BeginCamera();
      if (!cf.empty()) EmitCameraEvents(GesturePhase::kBegan, &began);
    }
    fingers_.erase(std::find_if(fingers_.begin(), fingers_.end(),
                                [&](const Finger& f) { return f.id == id; }));
  }

  // 4. New fingers: hit-test the handles, else join a hand, else the camera.
  for (const TouchPoint& t : touches) {
    if (FindFinger(t.id) != nullptr) continue;
    fingers_.push_back({t.id, t.x_mm, t.y_mm});
    int best = -1;
    double best_d = cfg.hit_radius_mm;
    for (size_t i = 0; i < handles_.size(); ++i) {
      const BoundHandle& h = handles_[i];
      const int hi = static_cast<int>(i);
      double d = std::numeric_limits<double>::infinity();
      if (h.handle.role == HandleRole::kEffector) {
        auto held = std::find_if(hands_.begin(), hands_.end(),
                                 [&](const Hand& x) { return x.handle == hi; });
        if (held != hands_.end() && held->b) continue;
        auto pj = camera.Project(model_pos(h.joint));
        auto pe = camera.Project(effector(h));
        if (pj && pe) {
          d = DistanceToSegment(t.x_mm, t.y_mm, pj->x_mm, pj->y_mm, pe->x_mm, pe->y_mm);
        } else if (pe) {
          d = std::hypot(t.x_mm - pe->x_mm, t.y_mm - pe->y_mm);
        }
      } else {
        if (std::any_of(elbows_.begin(), elbows_.end(),
                        [&](const Elbow& x) { return x.handle == hi; })) {
          continue;
        }
        if (auto pj = camera.Project(model_pos(h.joint))) {
          d = std::hypot(t.x_mm - pj->x_mm, t.y_mm - pj->y_mm);
        }
      }
      if (d <= best_d) {
        best_d = d;
        best = hi;
      }
    }
    Hand* join = nullptr;
    if (best >= 0 && handles_[static_cast<size_t>(best)].handle.role == HandleRole::kEffector) {
      for (Hand& hand : hands_) {
        if (hand.handle == best) join = &hand;
      }
      if (join == nullptr) {
        const BoundHandle& h = handles_[static_cast<size_t>(best)];
        Hand hand;
        hand.handle = best;
        hand.a = t.id;
        hand.target_m = effector(h);
        BeginHand(&hand, camera);
        hand.start_x_mm = t.x_mm - hand.offset_x_mm;
        hand.start_y_mm = t.y_mm - hand.offset_y_mm;
        hands_.push_back(hand);
        EmitHandEvents(hands_.back(), GesturePhase::kBegan, &began);
        continue;
      }
    } else if (best >= 0) {
      const BoundHandle& h = handles_[static_cast<size_t>(best)];
      Elbow elbow;
      elbow.handle = best;
      elbow.finger = t.id;
      elbow.x0_mm = t.x_mm;
      elbow.y0_mm = t.y_mm;
      if (auto sw = GetSwivel(skel, pose, h.handle.chain)) elbow.swivel0_rad = *sw;
      elbow.swivel_rad = elbow.swivel0_rad;
      elbow.position_m = effector(h);
      elbow.hand = models_[static_cast<size_t>(h.wrist)].rotation;
      // The screen direction in which the elbow moves as the swivel grows:
      // right-handed about n = shoulder->wrist, at the elbow's offset r from
      // that axis (for a straight arm, where the elbow points when it
      // flexes: hinge axis x n).
      const Vec3 s = model_pos(h.shoulder), e = model_pos(h.elbow), w = model_pos(h.wrist);
      Vec3 n = w - s;
      if (n.norm() > 1e-12) {
        n.normalize();
        Vec3 r = (e - s) - n * (e - s).dot(n);
        if (r.norm() < 1e-4) {
          const JointLimit& lim = skel.limits()[static_cast<size_t>(h.elbow)];
          r = (models_[static_cast<size_t>(h.elbow)].rotation * lim.hinge_axis).cross(n);
        }
        if (r.norm() > 1e-12) {
          const Vec3 tangent = n.cross(r.normalized());
          auto p0 = camera.Project(e);
          auto p1 = camera.Project(e + 0.01 * tangent);
          if (p0 && p1) {
            const double dx = p1->x_mm - p0->x_mm, dy = p1->y_mm - p0->y_mm;
            const double len = std::hypot(dx, dy);
            if (len > 1e-6) {
              elbow.dir_x = dx / len;
              elbow.dir_y = dy / len;
            }
          }
        }
      }
      elbows_.push_back(elbow);
      began.push_back({GestureKind::kElbowSwivel, GesturePhase::kBegan, {t.id}, h.handle.joint,
                       h.handle.chain, 0.0, t.x_mm, t.y_mm});
      continue;
    }
    if (join == nullptr) {
      // Empty space: the second finger of the nearest one-finger hand ...
      double nearest = cfg.second_finger_radius_mm;
      for (Hand& hand : hands_) {
        if (hand.b) continue;
        const Finger* a = FindFinger(hand.a);
        if (a == nullptr) continue;
        const double d = std::hypot(t.x_mm - a->x_mm, t.y_mm - a->y_mm);
        if (d <= nearest) {
          nearest = d;
          join = &hand;
        }
      }
    }
    if (join != nullptr) {
      join->b = t.id;
      BeginTwoFinger(join);
      continue;
    }
    // ... else the camera (two fingers at most).
    if (camera_.fingers.size() < 2) {
      EmitCameraEvents(GesturePhase::kEnded, &ended);
      camera_.fingers.push_back(t.id);
      BeginCamera();
      EmitCameraEvents(GesturePhase::kBegan, &began);
    }
  }

  // 5. The command: one target per chain, hands and elbows merged.
  for (const BoundHandle& h : handles_) {
    const Chain* chain = h.chain;
    bool seen = false;
    for (const IkTarget& t : out.command.ik_targets) seen = seen || t.chain == chain->name;
    if (seen) continue;
    const Hand* hand = nullptr;
    const Elbow* elbow = nullptr;
    for (const Hand& x : hands_) {
      if (handles_[static_cast<size_t>(x.handle)].chain == chain) hand = &x;
    }
    for (const Elbow& x : elbows_) {
      if (handles_[static_cast<size_t>(x.handle)].chain == chain) elbow = &x;
    }
    if (hand == nullptr && elbow == nullptr) continue;
    IkTarget target;
    target.chain = chain->name;
    if (hand != nullptr) {
      target.position_m = hand->target_m;
      target.orientation = hand->orientation;
    } else {
      target.position_m = elbow->position_m;
      target.orientation = elbow->hand;
    }
    if (elbow != nullptr) target.swivel_rad = elbow->swivel_rad;
    out.command.ik_targets.push_back(std::move(target));
  }

  // A gesture whose finger lifted in this frame reports only its end.
  auto lifted_in = [&](const GestureEvent& e) {
    return std::any_of(e.fingers.begin(), e.fingers.end(), [&](int64_t id) {
      return std::find(lifted.begin(), lifted.end(), id) != lifted.end();
    });
  };
  changed.erase(std::remove_if(changed.begin(), changed.end(), lifted_in), changed.end());
  began.erase(std::remove_if(began.begin(), began.end(), lifted_in), began.end());
  out.events = std::move(ended);
  out.events.insert(out.events.end(), changed.begin(), changed.end());
  out.events.insert(out.events.end(), began.begin(), began.end());
  return out;
}

std::vector<GestureEvent> TouchGestureMapper::Reset() {
  std::vector<GestureEvent> ended;
  for (const Hand& hand : hands_) EmitHandEvents(hand, GesturePhase::kEnded, &ended);
  for (const Elbow& elbow : elbows_) {
    const BoundHandle& h = handles_[static_cast<size_t>(elbow.handle)];
    ended.push_back({GestureKind::kElbowSwivel, GesturePhase::kEnded, {elbow.finger},
                     h.handle.joint, h.handle.chain,
                     WrapPi(elbow.swivel_rad - elbow.swivel0_rad) / kDeg, 0.0, 0.0});
  }
  EmitCameraEvents(GesturePhase::kEnded, &ended);
  hands_.clear();
  elbows_.clear();
  camera_ = CameraGrip{};
  fingers_.clear();
  return ended;
}

Camera GestureCamera(const Skeleton& skeleton, const Pose& pose, double width_mm,
                     double height_mm) {
  std::vector<Transform> models(static_cast<size_t>(skeleton.num_joints()));
  const bool ok = LocalToModel(skeleton, pose, models);
  assert(ok);
  (void)ok;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  auto grow = [&](const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const Transform& m : models) grow(m.translation_m);
  for (const Chain& c : skeleton.chains()) {
    if (!c.joints.empty()) grow(EffectorPosition(skeleton, c, pose));
  }
  if (models.empty()) lo = hi = Vec3::Zero();
  const Vec3 margin = Vec3::Constant(0.1);
  return Camera::Framing(lo - margin, hi + margin, width_mm, height_mm, 0.9);
}

// --- applying a command ----------------------------------------------------

void ApplyCameraChange(const CameraChange& change, Camera* camera) {
  if (camera == nullptr) return;
  camera->Orbit(change.orbit_yaw_rad, change.orbit_pitch_rad);
  camera->Pan(change.pan_x_mm, change.pan_y_mm);
  camera->Zoom(change.zoom_factor);
}

Result<AppliedCommand> ApplyPoseCommand(const Skeleton& skeleton, const Pose& pose,
                                        const PoseCommand& command, Camera* camera) {
  AppliedCommand out;
  out.pose = pose;
  std::vector<IkTarget> arms, others;
  for (const IkTarget& t : command.ik_targets) {
    (FindArmChain(skeleton, t.chain) ? arms : others).push_back(t);
  }
  auto run = [&](std::string_view name, const std::vector<IkTarget>& targets) -> Result<void> {
    auto solver = MakeIkSolver(name);
    if (!solver) return Fail(solver.error());
    auto r = (*solver)->Solve(skeleton, out.pose, targets, IkOptions{});
    if (!r) return Fail(r.error());
    out.pose = std::move(r->pose);
    out.reached = out.reached && r->reached;
    out.error_m = std::max(out.error_m, r->error_m);
    if (!r->note.empty()) out.note += (out.note.empty() ? "" : "; ") + r->note;
    return {};
  };
  if (!arms.empty()) {
    if (MakeIkSolver("analytic")) {
      if (auto r = run("analytic", arms); !r) return Fail(r.error());
    } else {
      others.insert(others.end(), arms.begin(), arms.end());
    }
  }
  if (!others.empty()) {
    if (auto r = run("dls", others); !r) return Fail(r.error());
  }
  ApplyCameraChange(command.camera, camera);
  return out;
}

}  // namespace pb
