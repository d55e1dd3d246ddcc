// protocols/hid/descriptor_writer.h: emits HID report descriptor items.
//
// The device side of the grammar that report_descriptor.h parses: each call
// appends one short item with the smallest data size that holds its value
// (signed items sign-extend, unsigned ones zero-extend). Used by the virtual
// puppet and by tests that need a descriptor of their own.
#pragma once

#include <cstdint>
#include <vector>

namespace pb {

class DescriptorWriter {
 public:
  DescriptorWriter& UsagePage(uint16_t page) { return Unsigned(0x04, page); }
  DescriptorWriter& Usage(uint16_t usage) { return Unsigned(0x08, usage); }
  DescriptorWriter& UsageMinimum(uint16_t usage) { return Unsigned(0x18, usage); }
  DescriptorWriter& UsageMaximum(uint16_t usage) { return Unsigned(0x28, usage); }
  DescriptorWriter& StringIndex(uint8_t index) { return Unsigned(0x78, index); }
  DescriptorWriter& LogicalMinimum(int32_t v) { return Signed(0x14, v); }
  DescriptorWriter& LogicalMaximum(int32_t v) { return Signed(0x24, v); }
  // A non-negative maximum (e.g. 65535 with a minimum of 0), written in an
  // item size whose sign bit is clear, so that parsers which read every
  // maximum as signed still see a positive value (0xFFFF takes 4 bytes).
  DescriptorWriter& LogicalMaximumUnsigned(uint32_t v) {
    return Data(0x24, v, v <= 0x7F ? 1 : v <= 0x7FFF ? 2 : 4);
  }
  DescriptorWriter& PhysicalMinimum(int32_t v) { return Signed(0x34, v); }
  DescriptorWriter& PhysicalMaximum(int32_t v) { return Signed(0x44, v); }
  // HID 1.11 §6.2.2.7: a 4-bit two's complement exponent.
  DescriptorWriter& UnitExponent(int exponent) {
    return Unsigned(0x54, static_cast<uint32_t>(exponent) & 0xF);
  }
  DescriptorWriter& Unit(uint32_t unit) { return Unsigned(0x64, unit); }
  DescriptorWriter& ReportSize(uint32_t bits) { return Unsigned(0x74, bits); }
  DescriptorWriter& ReportId(uint8_t id) { return Unsigned(0x84, id); }
  DescriptorWriter& ReportCount(uint32_t n) { return Unsigned(0x94, n); }
  DescriptorWriter& Push() { return Raw(0xA4); }
  DescriptorWriter& Pop() { return Raw(0xB4); }
  DescriptorWriter& Input(uint32_t flags) { return Unsigned(0x80, flags); }
  DescriptorWriter& Output(uint32_t flags) { return Unsigned(0x90, flags); }
  DescriptorWriter& Feature(uint32_t flags) { return Unsigned(0xB0, flags); }
  DescriptorWriter& Collection(uint8_t type) { return Unsigned(0xA0, type); }
  DescriptorWriter& EndCollection() { return Raw(0xC0); }

  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  DescriptorWriter& Raw(uint8_t prefix) {
    bytes_.push_back(prefix);
    return *this;
  }
  DescriptorWriter& Data(uint8_t tag_type, uint32_t v, int size) {
    const uint8_t size_code = size == 1 ? 1 : size == 2 ? 2 : 3;
    bytes_.push_back(static_cast<uint8_t>(tag_type | size_code));
    for (int i = 0; i < size; ++i) {
      bytes_.push_back(static_cast<uint8_t>((v >> (8 * i)) & 0xFF));
    }
    return *this;
  }
  DescriptorWriter& Unsigned(uint8_t tag_type, uint32_t v) {
    return Data(tag_type, v, v <= 0xFF ? 1 : v <= 0xFFFF ? 2 : 4);
  }
  DescriptorWriter& Signed(uint8_t tag_type, int32_t v) {
    const int size = (v >= -128 && v <= 127) ? 1 : (v >= -32768 && v <= 32767) ? 2 : 4;
    return Data(tag_type, static_cast<uint32_t>(v), size);
  }

  std::vector<uint8_t> bytes_;
};

}  // namespace pb
