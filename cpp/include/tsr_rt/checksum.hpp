// Checksums of the snapshot (snapshot.cpp): a CRC-32 over its bytes, and a fingerprint of the
// parameters an instance was created with.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tsr_rt/types.hpp"

namespace tsr_rt {

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, as zlib's crc32) of size bytes at data
// (in), continuing from crc (0 to start). Detects every single-bit and every burst error up to
// 32 bits. Allocates nothing.
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0) noexcept;

// FNV-1a over every field's values of p (in), in the schema's order (padding never enters).
// Allocates nothing.
std::uint32_t params_fingerprint(const Params& p) noexcept;

}  // namespace tsr_rt
