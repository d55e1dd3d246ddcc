#include "simulators/virtual_puppet.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kTurn = 2.0 * std::numbers::pi;
constexpr int kButtonHoldFrames = 3;

bool IsFullTurn(const PuppetDofSpec& d) { return d.max_deg - d.min_deg == 360; }

}  // namespace

Result<std::vector<double>> EvaluatePuppetScript(const PuppetSpec& spec,
                                                 const PuppetScript& script,
                                                 double t_s) {
  // Per-key DOF vectors, then linear interpolation.
  auto key_vector = [&](const PuppetScriptKey& k) -> Result<std::vector<double>> {
    std::vector<double> v;
    for (const auto& entry : k.angles_rad) {
      // Named references, not a structured binding: Clang 14 (Debian 12)
      // cannot capture a binding in the lambda below.
      const auto& name = entry.first;
      const auto& angles = entry.second;
      auto it = std::find_if(spec.joints.begin(), spec.joints.end(),
                             [&](const PuppetJointSpec& j) { return j.name == name; });
      if (it == spec.joints.end()) {
        return Fail(ErrorCode::kInvalidArgument,
                    "puppet script: unknown joint '" + name + "'");
      }
      if (angles.size() != it->dofs.size()) {
        return Fail(ErrorCode::kInvalidArgument,
                    "puppet script: joint '" + name + "' has " +
                        std::to_string(it->dofs.size()) + " DOFs, the key gives " +
                        std::to_string(angles.size()));
      }
    }
    for (const PuppetJointSpec& j : spec.joints) {
      auto it = k.angles_rad.find(j.name);
      for (size_t d = 0; d < j.dofs.size(); ++d) {
        v.push_back(it == k.angles_rad.end() ? 0.0 : it->second[d]);
      }
    }
    return v;
  };
  if (script.keys.empty()) {
    return Fail(ErrorCode::kInvalidArgument, "puppet script has no key");
  }
  size_t hi = 0;
  while (hi < script.keys.size() && script.keys[hi].t_s < t_s) ++hi;
  std::vector<double> out;
  if (hi == 0 || hi == script.keys.size()) {
    auto v = key_vector(script.keys[hi == 0 ? 0 : hi - 1]);
    if (!v) return v;
    out = std::move(*v);
  } else {
    auto a = key_vector(script.keys[hi - 1]);
    if (!a) return a;
    auto b = key_vector(script.keys[hi]);
    if (!b) return b;
    const double t0 = script.keys[hi - 1].t_s, t1 = script.keys[hi].t_s;
    const double u = (t_s - t0) / (t1 - t0);
    out.resize(a->size());
    for (size_t i = 0; i < out.size(); ++i) out[i] = (*a)[i] + u * ((*b)[i] - (*a)[i]);
  }
  size_t i = 0;
  for (const PuppetJointSpec& j : spec.joints) {
    for (const PuppetDofSpec& d : j.dofs) {
      if (!IsFullTurn(d)) out[i] = std::clamp(out[i], d.min_deg * kDeg, d.max_deg * kDeg);
      ++i;
    }
  }
  return out;
}

std::vector<Quat> PuppetModelOrientations(const PuppetSpec& spec,
                                          std::span<const double> angles_rad) {
  std::vector<Quat> model(spec.joints.size(), Quat::Identity());
  size_t d = 0;
  for (size_t j = 0; j < spec.joints.size(); ++j) {
    const PuppetJointSpec& joint = spec.joints[j];
    Quat q = joint.parent < 0 ? Quat::Identity() : model[static_cast<size_t>(joint.parent)];
    for (const PuppetDofSpec& dof : joint.dofs) {
      const Vec3 axis = dof.axis == DofAxis::kX   ? Vec3::UnitX()
                        : dof.axis == DofAxis::kY ? Vec3::UnitY()
                                                  : Vec3::UnitZ();
      q = q * AxisAngle(axis, d < angles_rad.size() ? angles_rad[d] : 0.0);
      ++d;
    }
    model[j] = q.normalized();
  }
  return model;
}

Result<std::vector<double>> SensorReadings(const PuppetSpec& spec,
                                           const VirtualPuppetSensors& sensors,
                                           std::vector<double> angles) {
  size_t i = 0;
  for (const PuppetJointSpec& j : spec.joints) {
    for (const PuppetDofSpec& d : j.dofs) {
      if (i >= angles.size()) break;
      double r = angles[i];
      if (!sensors.mounts.empty() && i < sensors.mounts.size()) {
        const SensorMount& m = sensors.mounts[i];
        r = (m.reversed ? -r : r) + m.offset_rad;
      }
      const double lo = d.min_deg * kDeg;
      if (IsFullTurn(d)) {
        r = lo + std::fmod(std::fmod(r - lo, kTurn) + kTurn, kTurn);
        if (r >= lo + kTurn) r = lo;  // fmod's rounding at the seam
      } else {
        r = std::clamp(r, lo, d.max_deg * kDeg);
      }
      angles[i++] = r;
    }
  }
  if (i != angles.size() || (!sensors.mounts.empty() && sensors.mounts.size() != i)) {
    return Fail(ErrorCode::kInvalidArgument,
                "virtual puppet: " + std::to_string(angles.size()) + " angles and " +
                    std::to_string(sensors.mounts.size()) + " sensor mounts for a spec of " +
                    std::to_string(i) + " DOFs");
  }
  return angles;
}

uint32_t ScriptButtonsAt(const PuppetScript& script, double t_s) {
  const double hold = kButtonHoldFrames / script.rate_hz;
  // Half a frame of slack so a press scheduled on a frame time lands on it.
  const double eps = 0.5 / script.rate_hz;
  auto held = [&](const std::vector<double>& presses) {
    return std::any_of(presses.begin(), presses.end(), [&](double press) {
      return t_s >= press - eps && t_s < press + hold - eps;
    });
  };
  uint32_t buttons = 0;
  if (held(script.capture_presses_s)) buttons |= puppet::kButtonCapture;
  if (held(script.undo_presses_s)) buttons |= puppet::kButtonUndo;
  return buttons;
}

Result<HidRecording> RecordVirtualPuppet(const PuppetSpec& spec,
                                         const PuppetScript& script,
                                         const VirtualPuppetSensors& sensors) {
  if (!(script.rate_hz > 0.0) || !std::isfinite(script.rate_hz)) {
    return Fail(ErrorCode::kInvalidArgument, "puppet script rate must be > 0");
  }
  auto descriptor = BuildPuppetDescriptor(spec);
  if (!descriptor) return Fail(descriptor.error());
  auto parsed = ParseReportDescriptor(*descriptor);
  if (!parsed) return Fail(parsed.error());
  auto layout = PuppetLayoutFromDescriptor(*parsed);
  if (!layout) return Fail(layout.error());
  auto directory = EncodeDirectoryReports(spec);
  if (!directory) return Fail(directory.error());
  // The attach state as time goes on: `live` is the spec, and `layout`
  // mirrors it so EncodePoseReports zeroes the detached DOFs.
  PuppetSpec live = spec;
  auto sync_layout = [&] {
    for (size_t j = 0; j < live.joints.size(); ++j) {
      layout->joints[j].attached = live.joints[j].attached;
    }
  };
  sync_layout();
  for (size_t i = 0; i < script.segment_changes.size(); ++i) {
    const SegmentChange& c = script.segment_changes[i];
    if (!std::isfinite(c.t_s) || (i > 0 && c.t_s < script.segment_changes[i - 1].t_s)) {
      return Fail(ErrorCode::kInvalidArgument,
                  "puppet script: segment change " + std::to_string(i) +
                      " is not in time order (or not a finite time)");
    }
    if (std::none_of(spec.joints.begin(), spec.joints.end(),
                     [&](const PuppetJointSpec& j) { return j.name == c.joint; })) {
      return Fail(ErrorCode::kInvalidArgument,
                  "puppet script: segment change " + std::to_string(i) +
                      " names no joint of the puppet: '" + c.joint + "'");
    }
  }
  size_t next_change = 0;

  HidRecordedDevice dev;
  dev.device_number = 0;
  dev.name = spec.product;
  dev.phys = "virtual/posebridge-puppet/" + spec.serial;
  dev.bus = 3;
  dev.vendor_id = spec.vendor_id;
  dev.product_id = spec.product_id;
  dev.report_descriptor = *descriptor;
  for (auto& page : *directory) dev.reports.push_back({0, std::move(page)});
  const auto frames = static_cast<int64_t>(std::floor(script.duration_s * script.rate_hz + 1e-9));
  for (int64_t k = 0; k <= frames; ++k) {
    const double t = static_cast<double>(k) / script.rate_hz;
    const auto t_us = static_cast<int64_t>(std::llround(t * 1e6));
    bool changed = false;
    for (; next_change < script.segment_changes.size() &&
           script.segment_changes[next_change].t_s <= t + 1e-9;
         ++next_change) {
      const SegmentChange& c = script.segment_changes[next_change];
      // The joint and everything below it (parents come first).
      std::vector<bool> below(live.joints.size(), false);
      for (size_t j = 0; j < live.joints.size(); ++j) {
        const int parent = live.joints[j].parent;
        below[j] = live.joints[j].name == c.joint ||
                   (parent >= 0 && below[static_cast<size_t>(parent)]);
        if (below[j]) live.joints[j].attached = c.attached;
      }
      changed = true;
    }
    if (changed) {
      auto pages = EncodeDirectoryReports(live);
      if (!pages) return Fail(pages.error());
      for (auto& page : *pages) dev.reports.push_back({t_us, std::move(page)});
      sync_layout();
    }
    auto angles = EvaluatePuppetScript(spec, script, t);
    if (!angles) return Fail(angles.error());
    // IMUs measure the true orientation; encoders read through their mounts.
    const std::vector<Quat> model = PuppetModelOrientations(spec, *angles);
    auto readings = SensorReadings(spec, sensors, std::move(*angles));
    if (!readings) return Fail(readings.error());
    std::vector<double> sent;
    std::vector<Quat> orientations;
    for (size_t j = 0, d = 0; j < spec.joints.size(); ++j) {
      const size_t n = spec.joints[j].dofs.size();
      if (spec.joints[j].imu) {
        orientations.push_back(model[j]);
      } else {
        sent.insert(sent.end(), readings->begin() + static_cast<std::ptrdiff_t>(d),
                    readings->begin() + static_cast<std::ptrdiff_t>(d + n));
      }
      d += n;
    }
    auto reports = EncodePoseReports(*layout, static_cast<uint16_t>(k & 0xFFFF),
                                     ScriptButtonsAt(script, t), sent, orientations);
    if (!reports) return Fail(reports.error());
    for (auto& r : *reports) dev.reports.push_back({t_us, std::move(r)});
  }
  HidRecording rec;
  rec.devices.push_back(std::move(dev));
  return rec;
}

PuppetScript CalibrationScript(const PuppetSpec& spec, double bend_rad, double sweep_rad,
                               const std::vector<std::string>& multi_turn) {
  struct Dof {
    size_t joint;
    size_t index;
    const PuppetDofSpec* spec;
  };
  std::vector<Dof> dofs;
  for (size_t j = 0; j < spec.joints.size(); ++j) {
    for (size_t d = 0; d < spec.joints[j].dofs.size(); ++d) {
      dofs.push_back({j, d, &spec.joints[j].dofs[d]});
    }
  }
  PuppetScript s;
  s.rate_hz = 50.0;
  // One key: every DOF at 0 but those given.
  auto key = [&](double t, const std::vector<double>& v) {
    PuppetScriptKey k;
    k.t_s = t;
    for (size_t i = 0; i < dofs.size(); ++i) {
      auto& angles = k.angles_rad[spec.joints[dofs[i].joint].name];
      angles.resize(spec.joints[dofs[i].joint].dofs.size(), 0.0);
      angles[dofs[i].index] = v.empty() ? 0.0 : v[i];
    }
    s.keys.push_back(std::move(k));
  };
  const std::vector<double> zero(dofs.size(), 0.0);
  constexpr double kMove = 0.2, kHold = 0.5, kMargin = 2.0 * kDeg;
  double t = 0.0;
  key(t, zero);
  t += kHold;
  key(t, zero);
  s.capture_presses_s.push_back(t);
  for (size_t i = 0; i < dofs.size(); ++i) {
    const PuppetDofSpec& d = *dofs[i].spec;
    const bool negative = d.min_deg + d.max_deg < 0;
    const double room = (negative ? -d.min_deg : d.max_deg) * kDeg - kMargin;
    std::vector<double> bent = zero;
    bent[i] = (negative ? -1.0 : 1.0) * std::min(bend_rad, room);
    t += kMove;
    key(t, bent);
    t += kHold;
    key(t, bent);
    s.capture_presses_s.push_back(t);
    t += kMove;
    key(t, zero);
  }
  std::vector<double> low = zero, high = zero, turned = zero;
  for (size_t i = 0; i < dofs.size(); ++i) {
    const PuppetDofSpec& d = *dofs[i].spec;
    const std::string name =
        spec.joints[dofs[i].joint].name + "[" + std::to_string(dofs[i].index + 1) + "]";
    low[i] = -std::min(sweep_rad, -d.min_deg * kDeg - kMargin);
    high[i] = std::min(sweep_rad, d.max_deg * kDeg - kMargin);
    const bool multi = IsFullTurn(d) && std::find(multi_turn.begin(), multi_turn.end(), name) !=
                                            multi_turn.end();
    turned[i] = multi ? 1.5 * kTurn : high[i];
    if (multi) high[i] = 0.5 * kTurn;  // on the way to a turn and a half
  }
  t += 1.0;
  key(t, low);
  t += 1.0;
  key(t, high);
  t += 1.0;
  key(t, turned);
  t += 2.0;
  key(t, zero);
  t += kHold;
  key(t, zero);
  s.capture_presses_s.push_back(t);
  s.duration_s = t + kHold;
  return s;
}

PuppetSpec CalibrationPuppetSpec() {
  PuppetSpec s = DefaultPuppetSpec();
  s.product = "posebridge virtual puppet (uncalibrated)";
  s.serial = "VP-CAL-0001";
  s.bits_per_dof = 14;
  return s;
}

VirtualPuppetSensors CalibrationPuppetSensors(const PuppetSpec& spec) {
  VirtualPuppetSensors sensors;
  int full = 0, i = 0;
  for (const PuppetJointSpec& j : spec.joints) {
    for (const PuppetDofSpec& d : j.dofs) {
      SensorMount m;
      if (IsFullTurn(d)) {
        m.offset_rad = static_cast<double>((full * 37) % 61 - 30) * kDeg;
        m.reversed = full % 4 == 1;
        ++full;
      } else {
        m.offset_rad = static_cast<double>(i % 7 - 3) * kDeg;
      }
      sensors.mounts.push_back(m);
      ++i;
    }
  }
  return sensors;
}

PuppetScript CalibrationPuppetScript(const PuppetSpec& spec) {
  return CalibrationScript(spec, 30.0 * kDeg, 90.0 * kDeg, {"l_wrist[3]"});
}

PuppetScript WaveScript() {
  PuppetScript s;
  s.rate_hz = 50.0;
  s.duration_s = 4.0;
  auto key = [](double t, double sh_z, double sh_x, double elbow, double head_y,
                double waist_y) {
    PuppetScriptKey k;
    k.t_s = t;
    // Ball joints list Z, Y, X (DefaultPuppetSpec).
    k.angles_rad["l_shoulder"] = {sh_z * kDeg, 0.0, sh_x * kDeg};
    k.angles_rad["l_elbow"] = {elbow * kDeg};
    k.angles_rad["head"] = {0.0, head_y * kDeg, 0.0};
    k.angles_rad["waist"] = {0.0, waist_y * kDeg, 0.0};
    k.angles_rad["r_shoulder"] = {-8.0 * kDeg, 0.0, 0.0};
    return k;
  };
  s.keys = {
      key(0.0, 0, 0, 0, 0, 0),
      key(1.0, 95, -10, -30, 15, 5),
      key(1.8, 120, -20, -80, 25, 10),
      key(2.6, 100, -15, -40, 10, 5),
      key(3.4, 130, -25, -95, -10, -5),
      key(4.0, 20, 0, -10, 0, 0),
  };
  s.capture_presses_s = {1.0, 1.8, 2.6, 3.4};
  return s;
}

}  // namespace pb
