// libFuzzer harness for the map database's cell blob decoder (store/cell_codec.hpp).
// Contract under test: decode_cell returns a consistent cloud or throws wiln::Error; any other exception (a
// bad_alloc from a size read off the blob, a length_error), a crash or a sanitizer report is a bug. A cloud that
// decodes is encoded again and must decode bit for bit to the same cloud.
// Two inputs per run: the fuzzer's bytes as a blob, and the same bytes as the *uncompressed payload* of a blob
// whose header, zlib stream and CRC are rebuilt around them (counts from the first bytes): a random blob almost
// never passes the CRC, and this way the fuzzer reaches the descriptor-record parser behind it.
#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "harness.hpp"
#include "wiln/core/error.hpp"
#include "wiln/store/cell_codec.hpp"

namespace {

using wiln::fuzz::bug;

void decode_and_check(std::span<const std::uint8_t> blob) {
  wiln::PointCloud c;
  try {
    c = wiln::store::decode_cell(blob);
  } catch (const wiln::Error&) {
    return;  // refused with a message: the contract
  }
  for (const auto& d : c.descriptors())
    if (d.data.cols() != c.size() || d.dim() <= 0) bug("descriptor size differs from the cloud size");
  std::vector<std::uint8_t> again;
  try {
    again = wiln::store::encode_cell(c);
  } catch (const wiln::Error& e) {
    std::fprintf(stderr, "encode_cell: %s\n", e.what());
    bug("a decoded cell does not encode");
  }
  if (!wiln::store::bitwise_equal(wiln::store::decode_cell(again), c)) bug("re-encoded cell differs");
  ++wiln::fuzz::accepted;
}

void put16(std::vector<std::uint8_t>& b, std::size_t at, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put64(std::vector<std::uint8_t>& b, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// A blob with a valid header and CRC around `payload` (points, descriptors and flags from `control`).
std::vector<std::uint8_t> envelope(const std::uint8_t* control, std::span<const std::uint8_t> payload) {
  const std::uint32_t points = (control[0] | (control[1] << 8)) % 2048;
  const std::uint32_t descriptors = control[2] % 12;
  const std::uint16_t flags = control[3] & 1;
  uLongf bound = compressBound(static_cast<uLong>(payload.size()));
  std::vector<std::uint8_t> z(bound);
  if (compress2(z.data(), &bound, payload.data(), static_cast<uLong>(payload.size()), 1) != Z_OK) return {};
  z.resize(bound);
  std::vector<std::uint8_t> blob(wiln::store::kCellHeaderBytes + z.size(), 0);
  std::memcpy(blob.data(), "WLNC", 4);
  put16(blob, 4, wiln::store::kCellBlobVersion);
  put16(blob, 6, flags);
  put32(blob, 8, points);
  put32(blob, 12, descriptors);
  put64(blob, 16, payload.size());
  put64(blob, 24, z.size());
  put32(blob, 32, 0);
  std::uint32_t crc = wiln::store::crc32(std::span<const std::uint8_t>(blob.data(), 36));
  crc = wiln::store::crc32(payload, crc);
  put32(blob, 36, crc);
  std::memcpy(blob.data() + wiln::store::kCellHeaderBytes, z.data(), z.size());
  return blob;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  decode_and_check(std::span<const std::uint8_t>(data, size));
  if (size >= 4) {
    const auto blob = envelope(data, std::span<const std::uint8_t>(data + 4, size - 4));
    if (!blob.empty()) decode_and_check(blob);
  }
  return 0;
}
