#include "protocols/mapping/mapped_hid_decoder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <string>
#include <utility>

namespace pb {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

tl::unexpected<Error> Corrupt(std::string message) {
  return Fail(ErrorCode::kCorrupt, "mapped HID report: " + std::move(message));
}

// d folded into [-turn/2, turn/2): the shortest signed step on a circle of
// `turn` logical units.
int64_t FoldSteps(int64_t d, int64_t turn) {
  int64_t r = d % turn;
  if (r < 0) r += turn;
  if (r >= turn - turn / 2) r -= turn;
  return r;
}

struct Candidate {
  size_t field = 0;
  uint32_t index = 0;
};

uint32_t UsageAt(const HidField& f, uint32_t i) {
  if (f.usages.empty()) return 0;
  return i < f.usages.size() ? f.usages[i] : f.usages.back();
}

bool IsMappableInput(const HidField& f) {
  return f.type == HidReportType::kInput && !f.is_constant() && f.is_variable() &&
         f.bit_size > 0;
}

std::vector<Candidate> FindInputs(const ReportDescriptor& desc, const MappingUsage& u) {
  std::vector<Candidate> out;
  for (size_t fi = 0; fi < desc.fields.size(); ++fi) {
    const HidField& f = desc.fields[fi];
    if (!IsMappableInput(f)) continue;
    if (u.report_id && f.report_id != *u.report_id) continue;
    for (uint32_t i = 0; i < f.count; ++i) {
      if (UsageAt(f, i) == u.usage) out.push_back({fi, i});
    }
  }
  return out;
}

// "generic-desktop:x (0x01:0x30), ..." : every input value the device has.
std::string ListInputs(const ReportDescriptor& desc) {
  std::vector<std::string> seen;
  for (const HidField& f : desc.fields) {
    if (!IsMappableInput(f)) continue;
    for (uint32_t i = 0; i < f.count; ++i) {
      std::string d = DescribeUsage(UsageAt(f, i));
      if (desc.uses_report_ids) d += " in report " + std::to_string(f.report_id);
      if (std::find(seen.begin(), seen.end(), d) == seen.end()) seen.push_back(std::move(d));
    }
  }
  if (seen.empty()) return "none";
  std::string out;
  const size_t shown = std::min<size_t>(seen.size(), 24);
  for (size_t i = 0; i < shown; ++i) out += (i ? ", " : "") + seen[i];
  if (shown < seen.size()) out += ", ... (" + std::to_string(seen.size() - shown) + " more)";
  return out;
}

Result<Candidate> Bind(const DeviceMapping& m, const ReportDescriptor& desc,
                       const MappingUsage& u) {
  const std::vector<Candidate> found = FindInputs(desc, u);
  const std::string what =
      "usage " + DescribeUsage(u.usage) +
      (u.report_id ? " in report " + std::to_string(*u.report_id) : std::string());
  if (found.empty()) {
    return Fail(m.ErrorAt(ErrorCode::kNotFound, u.pos,
                          what + " is not an input of this device (its inputs: " +
                              ListInputs(desc) + ")"));
  }
  if (u.instance > 0) {
    if (static_cast<size_t>(u.instance) > found.size()) {
      return Fail(m.ErrorAt(ErrorCode::kNotFound, u.pos,
                            what + " occurs " + std::to_string(found.size()) +
                                " time(s) in the descriptor, so there is no instance " +
                                std::to_string(u.instance)));
    }
    return found[static_cast<size_t>(u.instance - 1)];
  }
  if (found.size() > 1) {
    std::string reports;
    std::set<uint8_t> ids;
    for (const Candidate& c : found) ids.insert(desc.fields[c.field].report_id);
    for (uint8_t id : ids) reports += (reports.empty() ? "" : ", ") + std::to_string(id);
    return Fail(m.ErrorAt(ErrorCode::kInvalidArgument, u.pos,
                          what + " occurs " + std::to_string(found.size()) +
                              " times in the descriptor (report IDs " + reports +
                              "); say which with 'report = N' or 'instance = N'"));
  }
  return found[0];
}

}  // namespace

double MappedHidDecoder::RawDegrees(const Axis& a, int64_t logical) const {
  if (a.scale_deg_per_unit) return static_cast<double>(logical) * *a.scale_deg_per_unit;
  // Checked at Create: the field has a rotation unit.
  return RotationToRadians(a.in.field.unit, ToPhysical(a.in.field, logical)).value_or(0.0) /
         kRadPerDeg;
}

double MappedHidDecoder::AngleRad(const Axis& a, int64_t unwrapped) const {
  double deg = static_cast<double>(a.sign) *
                   (RawDegrees(a, unwrapped) - (a.zero ? RawDegrees(a, *a.zero) : 0.0)) +
               a.offset_deg;
  if (a.wrap == MappingWrap::kFold180) deg -= 360.0 * std::floor((deg + 180.0) / 360.0);
  return deg * kRadPerDeg;
}

Result<MappedHidDecoder> MappedHidDecoder::Create(std::span<const uint8_t> report_descriptor,
                                                  const DeviceMapping& mapping) {
  auto desc = ParseReportDescriptor(report_descriptor);
  if (!desc) return Fail(desc.error());
  MappedHidDecoder d;
  d.uses_report_ids_ = desc->uses_report_ids;
  for (const HidReportInfo& r : desc->reports) {
    if (r.type == HidReportType::kInput) d.reports_.push_back(r);
  }
  std::set<std::pair<size_t, uint32_t>> bound;
  auto bind = [&](const MappingUsage& u) -> Result<Input> {
    auto c = Bind(mapping, *desc, u);
    if (!c) return Fail(c.error());
    if (!bound.insert({c->field, c->index}).second) {
      return Fail(mapping.ErrorAt(ErrorCode::kInvalidArgument, u.pos,
                                  "usage " + u.text +
                                      " reads an input value that another section already maps"));
    }
    const uint8_t id = desc->fields[c->field].report_id;
    if (std::find(d.mapped_reports_.begin(), d.mapped_reports_.end(), id) ==
        d.mapped_reports_.end()) {
      d.mapped_reports_.push_back(id);
    }
    return Input{desc->fields[c->field], c->index};
  };

  // Joints in order of first mention; each joint's DOFs in file order.
  std::vector<std::string> joint_names;
  for (const AxisMapping& a : mapping.axes) {
    if (std::find(joint_names.begin(), joint_names.end(), a.joint) == joint_names.end()) {
      joint_names.push_back(a.joint);
    }
  }
  for (const std::string& name : joint_names) {
    PuppetJointLayout j;
    j.name = name;
    d.layout_.joints.push_back(std::move(j));
  }
  for (size_t jn = 0; jn < joint_names.size(); ++jn) {
    for (const AxisMapping& a : mapping.axes) {
      if (a.joint != joint_names[jn]) continue;
      auto in = bind(a.usage);
      if (!in) return Fail(in.error());
      const HidField& f = in->field;
      if (f.logical_max <= f.logical_min) {
        return Fail(mapping.ErrorAt(
            ErrorCode::kInvalidArgument, a.usage.pos,
            "usage " + a.usage.text + " has an empty logical range (" +
                std::to_string(f.logical_min) + ".." + std::to_string(f.logical_max) +
                ") in the descriptor"));
      }
      if (!a.scale_deg_per_unit && !RotationToRadians(f.unit, 0.0)) {
        return Fail(mapping.ErrorAt(
            ErrorCode::kInvalidArgument, a.scale_pos,
            "'scale = physical' needs a rotation unit (degrees or radians) on usage " +
                a.usage.text + ", and the descriptor gives none; give degrees per logical "
                "unit instead (e.g. 360/4096 for a 12-bit encoder)"));
      }
      Axis ax;
      ax.in = std::move(*in);
      ax.dof = d.layout_.dofs.size();
      ax.sign = a.sign;
      ax.zero = a.zero;
      ax.offset_deg = a.offset_deg;
      ax.scale_deg_per_unit = a.scale_deg_per_unit;
      ax.wrap = a.wrap;
      ax.turn = f.logical_max - f.logical_min + 1;

      PuppetDofLayout dof;
      dof.joint = static_cast<int>(jn);
      dof.axis = a.axis;
      dof.field = ax.in.field;
      switch (a.wrap) {
        case MappingWrap::kNone: {
          const double lo = d.AngleRad(ax, f.logical_min), hi = d.AngleRad(ax, f.logical_max);
          dof.min_rad = std::min(lo, hi);
          dof.max_rad = std::max(lo, hi);
          break;
        }
        case MappingWrap::kFold180:
          dof.min_rad = -std::numbers::pi;
          dof.max_rad = std::numbers::pi;
          break;
        case MappingWrap::kUnwrap:  // multi-turn: unbounded
          dof.min_rad = -std::numeric_limits<double>::infinity();
          dof.max_rad = std::numeric_limits<double>::infinity();
          break;
      }
      d.layout_.joints[jn].dofs.push_back(static_cast<int>(d.layout_.dofs.size()));
      d.layout_.dofs.push_back(std::move(dof));
      d.axes_.push_back(std::move(ax));
    }
  }
  for (const ButtonMapping& b : mapping.buttons) {
    auto in = bind(b.usage);
    if (!in) return Fail(in.error());
    d.buttons_.push_back(Button{std::move(*in), b.button_bit, false});
  }
  d.seen_.assign(d.mapped_reports_.size(), false);
  d.frame_.dof_angles_rad.assign(d.layout_.dofs.size(), 0.0);
  return d;
}

void MappedHidDecoder::Reset() {
  for (Axis& a : axes_) {
    a.last_raw.reset();
    a.unwrapped = 0;
  }
  for (Button& b : buttons_) b.held = false;
  frame_.buttons = 0;
  std::fill(seen_.begin(), seen_.end(), false);
}

Result<std::optional<PuppetFrame>> MappedHidDecoder::Feed(std::span<const uint8_t> report) {
  ++stats_.reports;
  if (report.empty() || (uses_report_ids_ && report.size() < 2)) {
    ++stats_.malformed_reports;
    return Corrupt("empty report");
  }
  const uint8_t id = uses_report_ids_ ? report[0] : 0;
  const std::span<const uint8_t> payload = uses_report_ids_ ? report.subspan(1) : report;
  const auto info = std::find_if(reports_.begin(), reports_.end(),
                                 [&](const HidReportInfo& r) { return r.report_id == id; });
  if (info == reports_.end()) {
    ++stats_.unknown_reports;
    return Corrupt("unknown report ID " + std::to_string(id));
  }
  if (payload.size() < (info->size_bits + 7) / 8) {
    ++stats_.malformed_reports;
    return Corrupt("report " + std::to_string(id) + " has " + std::to_string(report.size()) +
                   " bytes, the descriptor says " +
                   std::to_string(info->wire_size(uses_report_ids_)));
  }
  const auto mapped = std::find(mapped_reports_.begin(), mapped_reports_.end(), id);
  if (mapped == mapped_reports_.end()) return std::nullopt;  // nothing we read

  // Extract everything first, so a bad value leaves all state as it was.
  auto read = [&](const Input& in) -> std::optional<int64_t> {
    const auto v = ExtractField(in.field, payload, in.index);
    if (!v || *v < in.field.logical_min || *v > in.field.logical_max) return std::nullopt;
    return v;
  };
  std::vector<std::pair<size_t, int64_t>> axis_values, button_values;
  for (size_t i = 0; i < axes_.size(); ++i) {
    if (axes_[i].in.field.report_id != id) continue;
    const auto v = read(axes_[i].in);
    if (!v) {
      ++stats_.out_of_range;
      return Corrupt("report " + std::to_string(id) + ": DOF " + std::to_string(axes_[i].dof) +
                     " is outside its logical range " +
                     std::to_string(axes_[i].in.field.logical_min) + ".." +
                     std::to_string(axes_[i].in.field.logical_max));
    }
    axis_values.emplace_back(i, *v);
  }
  for (size_t i = 0; i < buttons_.size(); ++i) {
    if (buttons_[i].in.field.report_id != id) continue;
    const auto v = ExtractField(buttons_[i].in.field, payload, buttons_[i].in.index);
    button_values.emplace_back(i, v.value_or(0));
  }

  for (auto [i, raw] : axis_values) {
    Axis& a = axes_[i];
    int64_t u = raw;
    if (a.wrap == MappingWrap::kUnwrap) {
      if (!a.last_raw) {
        if (a.zero) u = *a.zero + FoldSteps(raw - *a.zero, a.turn);
      } else {
        u = a.unwrapped + FoldSteps(raw - *a.last_raw, a.turn);
      }
      a.last_raw = raw;
      a.unwrapped = u;
    }
    frame_.dof_angles_rad[a.dof] = AngleRad(a, u);
  }
  for (auto [i, v] : button_values) buttons_[i].held = v != 0;
  if (!button_values.empty()) {
    // Several inputs may share an action: it is held while any of them is.
    frame_.buttons = 0;
    for (const Button& b : buttons_) {
      if (b.held) frame_.buttons |= b.bit;
    }
  }
  seen_[static_cast<size_t>(mapped - mapped_reports_.begin())] = true;
  if (!std::all_of(seen_.begin(), seen_.end(), [](bool b) { return b; })) return std::nullopt;
  frame_.frame_counter = static_cast<uint16_t>(stats_.frames & 0xFFFF);
  ++stats_.frames;
  return frame_;
}

}  // namespace pb
