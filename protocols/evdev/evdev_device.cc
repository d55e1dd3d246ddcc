#include "protocols/evdev/evdev_device.h"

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
  std::vector<uint8_t> types;
  if (auto it = info.codes.find(0); it != info.codes.end()) types = it->second;
  for (auto it = info.codes.begin(); it != info.codes.end();) {
    TrimTrailingZeros(&it->second);
    if (it->second.empty()) {
      it = info.codes.erase(it);
      continue;
    }
    if (it->first != 0) {
      const size_t byte = it->first / 8u;
      if (types.size() <= byte) types.resize(byte + 1, 0);
      types[byte] = static_cast<uint8_t>(types[byte] | (1u << (it->first % 8u)));
    }
    ++it;
  }
  TrimTrailingZeros(&types);
  if (types.empty()) {
    info.codes.erase(0);
  } else {
    info.codes[0] = std::move(types);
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
