#include "protocols/evdev/evdev_device.h"

#include <iterator>

namespace pb {
namespace {

bool BitSet(const std::vector<uint8_t>& bits, unsigned bit) {
  const size_t byte = bit / 8;
  return byte < bits.size() && ((static_cast<unsigned>(bits[byte]) >> (bit % 8)) & 1u) != 0;
}

void TrimTrailingZeros(std::vector<uint8_t>* bits) {
  while (!bits->empty() && bits->back() == 0) bits->pop_back();
}

}  // namespace

EvdevDeviceInfo CanonicalBitmasks(EvdevDeviceInfo info) {
  TrimTrailingZeros(&info.properties);
  for (auto it = info.codes.begin(); it != info.codes.end();) {
    TrimTrailingZeros(&it->second);
    it = it->second.empty() ? info.codes.erase(it) : std::next(it);
  }
  return info;
}

bool EvdevDeviceInfo::HasProperty(unsigned property) const {
  return BitSet(properties, property);
}

bool EvdevDeviceInfo::HasCode(uint16_t type, uint16_t code) const {
  auto it = codes.find(type);
  return it != codes.end() && BitSet(it->second, code);
}

const EvdevAbsInfo* EvdevDeviceInfo::Abs(uint16_t code) const {
  auto it = abs.find(code);
  return it == abs.end() ? nullptr : &it->second;
}

}  // namespace pb
