#include "tsr_rt/checksum.hpp"

#include <array>

namespace tsr_rt {

namespace {

constexpr std::array<std::uint32_t, 256> crc_table() noexcept {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

constexpr std::array<std::uint32_t, 256> kCrcTable = crc_table();

struct Fnv {
  std::uint32_t h = 0x811C9DC5u;
  void bytes(const void* data, std::size_t n) noexcept {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x01000193u;
  }
  void add(Real v) noexcept { bytes(&v, sizeof v); }
  void add(int v) noexcept { bytes(&v, sizeof v); }
  void add(bool v) noexcept {
    const unsigned char b = v ? 1 : 0;
    bytes(&b, 1);
  }
  template <class M>
  void add(const M& m) noexcept {
    bytes(m.data(), static_cast<std::size_t>(m.size()) * sizeof(Real));
  }
};

}  // namespace

std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) noexcept {
  const auto* b = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = kCrcTable[(crc ^ b[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

std::uint32_t params_fingerprint(const Params& p) noexcept {
  Fnv f;
#define TSR_RT_FINGERPRINT_FIELD(name, index) f.add(p.name);
  TSR_RT_PARAMS_FIELDS(TSR_RT_FINGERPRINT_FIELD)
#undef TSR_RT_FINGERPRINT_FIELD
  return f.h;
}

}  // namespace tsr_rt
