// Snapshot and restore of a Controller: the object's bytes and its buffers' bytes, behind a
// header that ties them to what can read them, and a CRC-32 over both.
//
// Why bytes: every member the next controls depend on is in them (the plan, both QPs' warm
// starts, the prepared linearisation and QP, the tension tracker, the estimator), so nothing
// can be left out of a list. The one thing a byte copy does not carry over is where the
// buffers are: a restored instance keeps its own block and moves every pointer into the
// buffers by the distance between the two blocks (relocate()). The layout of the buffers is a
// function of the parameters alone, so it is the same in every instance that the fingerprint
// admits.
#include <cstring>
#include <type_traits>

#include "tsr_rt/checksum.hpp"
#include "tsr_rt/controller.hpp"
#include "tsr_rt/format.hpp"

#ifndef TSR_RT_VERSION_STRING
#define TSR_RT_VERSION_STRING "unknown"
#endif

namespace tsr_rt {

namespace {

constexpr char kMagic[8] = {'T', 'S', 'R', 'S', 'N', 'A', 'P', '\0'};
// Raised whenever what the bytes mean changes (the Controller's members or their order).
constexpr std::uint32_t kFormatVersion = 1;

// Fixed-width fields only, so its size and layout do not depend on the target beyond
// endianness and the object's own size (both recorded).
struct Header {
  char magic[8];
  char library[16];            // TSR_RT_VERSION_STRING, NUL-padded
  std::uint32_t format;        // kFormatVersion
  std::uint32_t layout;        // TSR_RT_PARAMS_LAYOUT
  std::uint32_t params;        // params_fingerprint of the parameters as created
  std::uint32_t object_bytes;  // sizeof(Controller)
  std::uint64_t buffer_bytes;  // the buffers' bytes
  std::uint64_t buffers_at;    // the buffers' address when taken
};
static_assert(sizeof(Header) == 56, "the snapshot header has no padding");

void library_name(char out[16]) noexcept {
  std::memset(out, 0, 16);
  std::strncpy(out, TSR_RT_VERSION_STRING, 15);
}

}  // namespace

std::size_t Controller::snapshot_size() const noexcept {
  return sizeof(Header) + sizeof(Controller) + buffer_bytes_ + sizeof(std::uint32_t);
}

bool Controller::snapshot(void* out, std::size_t size) const noexcept {
  if (out == nullptr || size < snapshot_size()) return false;
  Header h;
  std::memset(&h, 0, sizeof h);
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  library_name(h.library);
  h.format = kFormatVersion;
  h.layout = TSR_RT_PARAMS_LAYOUT;
  h.params = params_hash_;
  h.object_bytes = static_cast<std::uint32_t>(sizeof(Controller));
  h.buffer_bytes = buffer_bytes_;
  h.buffers_at = reinterpret_cast<std::uintptr_t>(buffers_);
  auto* b = static_cast<unsigned char*>(out);
  std::memcpy(b, &h, sizeof h);
  std::memcpy(b + sizeof h, static_cast<const void*>(this), sizeof(Controller));
  std::memcpy(b + sizeof h + sizeof(Controller), buffers_, buffer_bytes_);
  const std::size_t body = sizeof h + sizeof(Controller) + buffer_bytes_;
  const std::uint32_t crc = crc32(b, body);
  std::memcpy(b + body, &crc, sizeof crc);
  return true;
}

bool Controller::restore(const void* in, std::size_t size, char* msg, std::size_t len) noexcept {
  // Every check before anything is written: a refused snapshot leaves the instance as it was.
  if (in == nullptr) return fail_message(msg, len, "the snapshot is NULL");
  if (size < sizeof(Header) + sizeof(std::uint32_t))
    return fail_message(msg, len, "the snapshot is truncated: %zu bytes, no header", size);
  const auto* b = static_cast<const unsigned char*>(in);
  Header h;
  std::memcpy(&h, b, sizeof h);
  if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0)
    return fail_message(msg, len, "not a tsr_rt snapshot (no magic)");
  if (size != snapshot_size())
    return fail_message(msg, len, "the snapshot has %zu bytes, this instance's have %zu (truncated, or another "
                  "horizon or QP path)", size, snapshot_size());
  const std::size_t body = size - sizeof(std::uint32_t);
  std::uint32_t stored = 0;
  std::memcpy(&stored, b + body, sizeof stored);
  if (crc32(b, body) != stored) return fail_message(msg, len, "the snapshot is corrupt (CRC-32 mismatch)");
  if (h.format != kFormatVersion)
    return fail_message(msg, len, "snapshot format %u, this library reads %u", static_cast<unsigned>(h.format),
                  static_cast<unsigned>(kFormatVersion));
  char lib[16];
  library_name(lib);
  if (std::memcmp(h.library, lib, sizeof lib) != 0) {
    char theirs[sizeof h.library + 1];
    std::memcpy(theirs, h.library, sizeof h.library);
    theirs[sizeof h.library] = '\0';
    return fail_message(msg, len, "snapshot of tsr_rt %s, this is %s", theirs, lib);
  }
  if (h.layout != TSR_RT_PARAMS_LAYOUT)
    return fail_message(msg, len, "snapshot of parameter layout 0x%08x, this library's is 0x%08x", static_cast<unsigned>(h.layout),
                  static_cast<unsigned>(TSR_RT_PARAMS_LAYOUT));
  if (h.object_bytes != sizeof(Controller) || h.buffer_bytes != buffer_bytes_)
    return fail_message(msg, len, "snapshot of another build (object %u and buffers %zu bytes, here %zu and %zu)",
                  static_cast<unsigned>(h.object_bytes), static_cast<std::size_t>(h.buffer_bytes), sizeof(Controller),
                  buffer_bytes_);
  if (h.params != params_hash_)
    return fail_message(msg, len, "snapshot of other parameters (fingerprint 0x%08x, this instance's 0x%08x)",
                  static_cast<unsigned>(h.params), static_cast<unsigned>(params_hash_));
  // This instance's own: where its buffers are, and (hosted) the block that holds them.
  unsigned char* const mine = buffers_;
#if TSR_RT_EXCEPTIONS
  unsigned char owned[sizeof(HeapBlock)];
  std::memcpy(owned, static_cast<const void*>(&owned_), sizeof owned);
#endif
  std::memcpy(static_cast<void*>(this), b + sizeof h, sizeof(Controller));
#if TSR_RT_EXCEPTIONS
  std::memcpy(static_cast<void*>(&owned_), owned, sizeof owned);
#endif
  buffers_ = mine;
  std::memcpy(buffers_, b + sizeof h + sizeof(Controller), buffer_bytes_);
  relocate(reinterpret_cast<std::intptr_t>(mine) - static_cast<std::intptr_t>(h.buffers_at));
  copy_message(msg, len, "");
  return true;
}

void Controller::relocate(std::ptrdiff_t delta) noexcept {
  if (delta == 0) return;
  xbar_.relocate(delta);
  ubar_.relocate(delta);
  A_.relocate(delta);
  B_.relocate(delta);
  dz_.relocate(delta);
  condensed_qp_.relocate(delta);
  stagewise_qp_.relocate(delta);
}

}  // namespace tsr_rt
