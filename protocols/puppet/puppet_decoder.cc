#include "protocols/puppet/puppet_decoder.h"

#include <algorithm>
#include <string>

namespace pb {
namespace {

tl::unexpected<Error> Corrupt(std::string message) {
  return Fail(ErrorCode::kCorrupt, "puppet report: " + std::move(message));
}

}  // namespace

PuppetDecoder::PuppetDecoder(PuppetLayout layout) : layout_(std::move(layout)) {
  parts_seen_.assign(layout_.parts.size(), false);
  pending_.dof_angles_rad.assign(layout_.dofs.size(), 0.0);
}

Result<PuppetDecoder> PuppetDecoder::Create(
    std::span<const uint8_t> report_descriptor) {
  auto desc = ParseReportDescriptor(report_descriptor);
  if (!desc) return Fail(desc.error());
  auto layout = PuppetLayoutFromDescriptor(*desc);
  if (!layout) return Fail(layout.error());
  return PuppetDecoder(std::move(*layout));
}

Result<std::optional<PuppetFrame>> PuppetDecoder::FeedDirectory(
    std::span<const uint8_t> report) {
  ++stats_.directory_reports;
  if (report.size() != 1 + puppet::kReportPayloadBytes) {
    ++stats_.malformed_reports;
    return Corrupt("directory report of " + std::to_string(report.size()) +
                   " bytes, expected 64");
  }
  const size_t page = report[1], pages = report[2];
  if (pages == 0 || page >= pages) {
    ++stats_.malformed_reports;
    return Corrupt("directory page " + std::to_string(page) + " of " +
                   std::to_string(pages));
  }
  // Pages collect into a staged directory that replaces the current one
  // only when every page has arrived: page 0 (or a new page count) starts
  // a new one, and the old names serve until it is complete.
  if (page == 0 || staged_pages_.size() != pages) {
    staged_pages_.assign(pages, false);
    staged_.assign(layout_.joints.size(), {});
  }
  // Validate the whole page before applying any of it.
  struct Entry { size_t ordinal; int parent; std::string name; };
  std::vector<Entry> entries;
  size_t pos = 3;
  while (pos + 3 <= report.size()) {
    const size_t ordinal = report[pos];
    const uint8_t parent = report[pos + 1];
    const size_t len = report[pos + 2];
    if (len == 0) break;  // zero padding ends the page
    if (pos + 3 + len > report.size()) {
      ++stats_.malformed_reports;
      return Corrupt("directory entry at byte " + std::to_string(pos) +
                     " runs past the report");
    }
    if (ordinal >= layout_.joints.size() ||
        (parent != puppet::kNoParent && parent >= ordinal)) {
      ++stats_.malformed_reports;
      return Corrupt("directory entry for joint " + std::to_string(ordinal) +
                     " (parent " + std::to_string(parent) + ") does not match the " +
                     std::to_string(layout_.joints.size()) + " joints of the descriptor");
    }
    entries.push_back({ordinal, parent == puppet::kNoParent ? -1 : parent,
                       std::string(reinterpret_cast<const char*>(report.data() + pos + 3), len)});
    pos += 3 + len;
  }
  for (Entry& e : entries) {
    staged_[e.ordinal].name = std::move(e.name);
    staged_[e.ordinal].parent = e.parent;
  }
  staged_pages_[page] = true;
  if (!std::all_of(staged_pages_.begin(), staged_pages_.end(), [](bool b) { return b; })) {
    return std::nullopt;
  }
  staged_pages_.clear();
  if (!std::all_of(staged_.begin(), staged_.end(),
                   [](const StagedJoint& j) { return !j.name.empty(); })) {
    ++stats_.malformed_reports;
    return Corrupt("the joint directory does not name every joint of the descriptor");
  }
  for (size_t j = 0; j < staged_.size(); ++j) {
    layout_.joints[j].name = std::move(staged_[j].name);
    layout_.joints[j].parent = staged_[j].parent;
  }
  directory_complete_ = true;
  ++directory_generation_;
  return std::nullopt;
}

Result<std::optional<PuppetFrame>> PuppetDecoder::Feed(
    std::span<const uint8_t> report) {
  ++stats_.reports;
  if (report.empty()) {
    ++stats_.malformed_reports;
    return Corrupt("empty report");
  }
  const uint8_t id = report[0];
  if (id == puppet::kDirectoryReportId) return FeedDirectory(report);
  const size_t part = static_cast<size_t>(id) - puppet::kFirstPoseReportId;
  if (id < puppet::kFirstPoseReportId || part >= layout_.parts.size()) {
    ++stats_.unknown_reports;
    return Corrupt("unknown report ID " + std::to_string(id));
  }
  const PuppetPartLayout& pl = layout_.parts[part];
  if (report.size() != pl.wire_size) {
    ++stats_.malformed_reports;
    return Corrupt("report " + std::to_string(id) + " has " +
                   std::to_string(report.size()) + " bytes, the descriptor says " +
                   std::to_string(pl.wire_size));
  }
  const std::span<const uint8_t> payload = report.subspan(1);
  const auto counter = static_cast<uint16_t>(*ExtractField(pl.frame_counter, payload));

  // Decode into a scratch copy first so a corrupt part leaves the pending
  // frame as it was.
  std::vector<std::pair<size_t, double>> values;
  for (size_t d = 0; d < layout_.dofs.size(); ++d) {
    const PuppetDofLayout& dof = layout_.dofs[d];
    if (dof.field.report_id != id) continue;
    const auto raw = ExtractField(dof.field, payload);
    if (!raw || *raw < dof.field.logical_min || *raw > dof.field.logical_max) {
      ++stats_.out_of_range;
      return Corrupt("report " + std::to_string(id) + " frame " + std::to_string(counter) +
                     ": DOF " + std::to_string(d) + " value " +
                     (raw ? std::to_string(*raw) : std::string("missing")) +
                     " is outside its logical range");
    }
    const double rad = *RotationToRadians(dof.field.unit, ToPhysical(dof.field, *raw));
    values.emplace_back(d, rad);
  }
  uint32_t buttons = 0;
  const bool has_buttons = layout_.has_buttons && layout_.buttons.report_id == id;
  if (has_buttons) {
    for (uint32_t b = 0; b < layout_.buttons.count && b < 32; ++b) {
      if (ExtractField(layout_.buttons, payload, b).value_or(0) != 0) buttons |= 1u << b;
    }
  }

  // Forward distance on the 16-bit counter; >= 0x8000 means "older".
  auto ahead = [](uint16_t from, uint16_t to) {
    return static_cast<uint16_t>(to - from);
  };
  if (last_completed_ && (counter == *last_completed_ ||
                          ahead(*last_completed_, counter) >= 0x8000)) {
    if (counter == *last_completed_) {
      ++stats_.duplicate_reports;
    } else {
      ++stats_.stale_reports;
    }
    return std::nullopt;
  }
  if (pending_counter_ && ahead(*pending_counter_, counter) >= 0x8000) {
    ++stats_.stale_reports;
    return std::nullopt;
  }
  if (pending_counter_ && *pending_counter_ != counter) {
    if (std::any_of(parts_seen_.begin(), parts_seen_.end(), [](bool b) { return b; })) {
      ++stats_.incomplete_frames;
    }
    std::fill(parts_seen_.begin(), parts_seen_.end(), false);
  }
  pending_counter_ = counter;
  // The same part twice for one counter keeps the newer values.
  parts_seen_[part] = true;
  for (auto [d, rad] : values) pending_.dof_angles_rad[d] = rad;
  if (has_buttons) pending_.buttons = buttons;
  if (!std::all_of(parts_seen_.begin(), parts_seen_.end(), [](bool b) { return b; })) {
    return std::nullopt;
  }
  std::fill(parts_seen_.begin(), parts_seen_.end(), false);
  pending_counter_.reset();
  if (last_completed_) {
    const uint16_t gap = static_cast<uint16_t>(ahead(*last_completed_, counter) - 1);
    if (gap != 0) {
      ++stats_.counter_jumps;
      stats_.frames_missing += gap;
    }
  }
  last_completed_ = counter;
  if (!directory_complete_) {
    ++stats_.before_directory;
    return std::nullopt;
  }
  pending_.frame_counter = counter;
  ++stats_.frames;
  return pending_;
}

}  // namespace pb
